"""The arm in a :class:`~toolkit.viz.scene.Scene`: its parts, the ground under it, the camera.

:func:`draw_robot` draws one configuration (pedestal, joints, yellow joint axes, grey links, a
prismatic joint as a blue carriage on a light rail, the tool frame), :func:`set_configuration`
moves it, :func:`animate` plays it along a path. :func:`ground` adds a base plate, a grid and a
scale bar of the same round length (near a fifth of the arm's size) and the world axes at the
origin; :func:`frame_camera` aims the camera so that the arm and what is drawn around it are in
view. :func:`robot_scene` (and :func:`show`) is the scene of one configuration.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..robot import Robot
from .scene import (
    BLUE,
    CARRIAGE,
    DARK,
    FOV,
    GREEN,
    GREY,
    GRID,
    PLATE,
    RAIL,
    RED,
    VIEW,
    YELLOW,
    Scene,
    lambert_material,
    length_text,
    round_below,
    translation,
)
from .scene_math import align_y, segment_transform


@dataclass
class ArmPart:
    """One rigid piece of the drawn arm: constant geometry, pose ``T`` at a configuration."""

    name: str
    T: np.ndarray
    shape: str  # "cylinder" (length, radius), "sphere" (radius), "box" (sizes), "triad" (size)
    size: tuple
    color: int = GREY
    opacity: float = 1.0


def arm_scale(robot: Robot) -> float:
    """The arm's size for drawing [m]: its characteristic length (DH |a| + |d| + strokes)."""
    return max(0.05, robot.characteristic_length)


def link_radius(robot: Robot) -> float:
    return 0.02 * arm_scale(robot)


AXIS_HALF_LENGTH = 0.12
"""Half length of a drawn joint axis, as a fraction of the arm's size."""
TARGET_SIZE, ITERATE_SIZE = 1.5, 0.8
"""Radii of the target ball (translucent: the tool point shows inside) and of the solver's
iterate dots, in link radii (the link radius is 2 % of the arm's size)."""


def _with(q: np.ndarray, k: int, value: float) -> np.ndarray:
    q = np.array(q, float)
    q[k] = value
    return q


def arm_parts(robot: Robot, q: ArrayLike) -> list[ArmPart]:
    """The arm at q as rigid parts: pedestal, joints, axes, links (a prismatic joint as a rail
    fixed to the link before it and a carriage that slides on it), and the tool frame; a part
    of no length (a base on the floor) is left out."""
    parts = _all_parts(robot, q)
    return [p for p in parts if not (p.shape == "cylinder" and p.size[0] < 1e-9)]


def _all_parts(robot: Robot, q: ArrayLike) -> list[ArmPart]:
    """Every part of :func:`arm_parts`, those of no length included."""
    q = np.asarray(q, float)
    frames = robot.frames(q)
    origins = [f[:3, 3] for f in frames]
    scale, radius = arm_scale(robot), link_radius(robot)
    half = AXIS_HALF_LENGTH * scale
    base = origins[0]
    parts = [
        ArmPart(
            "pedestal",
            segment_transform(base * [1, 1, 0], base),
            "cylinder",
            (abs(base[2]), 1.6 * radius),
            DARK,
        )
    ]
    for k in range(robot.dof):
        a, b = origins[k], origins[k + 1]
        z = frames[k][:3, 2]
        parts.append(ArmPart(f"joint{k + 1}", translation(a), "sphere", (1.5 * radius,), DARK))
        parts.append(
            ArmPart(
                f"axis{k + 1}",
                segment_transform(a - z * half, a + z * half),
                "cylinder",
                (2 * half, 0.35 * radius),
                YELLOW,
            )
        )
        if robot.description.joints[k].revolute:
            if np.linalg.norm(b - a) > 1e-9:
                parts.append(
                    ArmPart(
                        f"link{k + 1}",
                        segment_transform(a, b),
                        "cylinder",
                        (float(np.linalg.norm(b - a)), radius),
                        GREY,
                    )
                )
            continue
        parts += _slider(robot, q, k, radius)
    parts.append(ArmPart("tool", frames[-1], "triad", (0.12 * scale,)))
    return parts


def _slider(robot: Robot, q: np.ndarray, k: int, radius: float) -> list[ArmPart]:
    """Prismatic joint k: the point it moves (the next frame's origin, or its own frame's for a
    chain whose frame k slides) runs on a rail over the stroke; a bracket ties the rail to the
    link before the joint, a carriage rides on it."""
    lo, hi = robot.lower[k], robot.upper[k]
    own = [f[:3, 3] for f in robot.frames(_with(q, k, lo))], [f[:3, 3] for f in robot.frames(_with(q, k, hi))]
    moves_own = np.linalg.norm(own[0][k] - own[1][k]) > 1e-12
    i = k if moves_own else k + 1  # the origin that slides
    start, end = own[0][i], own[1][i]
    fixed = robot.frames(q)[i - 1][:3, 3]  # the origin before it, on the link that holds the rail
    moving = robot.frames(q)[i][:3, 3]
    u = (end - start) / max(np.linalg.norm(end - start), 1e-12)
    parts = [
        ArmPart(
            f"rail{k + 1}",
            segment_transform(start, end),
            "cylinder",
            (float(np.linalg.norm(end - start)), 1.7 * radius),
            RAIL,
            0.55,
        )
    ]
    if np.linalg.norm(start - fixed) > 1e-9:
        parts.append(
            ArmPart(
                f"bracket{k + 1}",
                segment_transform(fixed, start),
                "cylinder",
                (float(np.linalg.norm(start - fixed)), radius),
                GREY,
            )
        )
    T = np.eye(4)
    T[:3, :3] = align_y(u)
    T[:3, 3] = moving
    parts.append(ArmPart(f"carriage{k + 1}", T, "box", (3.2 * radius, 5 * radius, 3.2 * radius), CARRIAGE))
    return parts


def draw_robot(scene: Scene, robot: Robot, q: ArrayLike, prefix: str = "robot", opacity: float = 1.0) -> None:
    """Draw the arm at ``q`` under ``prefix`` (see :func:`arm_parts`); :func:`set_configuration`
    moves it afterwards. ``opacity`` < 1 draws a ghost (a start configuration)."""
    import meshcat.geometry as g  # noqa: PLC0415 - meshcat on use

    scene.arms[prefix] = np.array(q, float)
    for part in arm_parts(robot, q):
        if opacity < 1:
            if part.shape == "triad":
                continue
            part.opacity = min(part.opacity, opacity)
        node = scene.node(f"{prefix}/{part.name}")
        material = lambert_material(part.color, part.opacity)
        if part.shape == "cylinder":
            node.set_object(g.Cylinder(part.size[0], part.size[1]), material)
        elif part.shape == "sphere":
            node.set_object(g.Sphere(part.size[0]), material)
        elif part.shape == "box":
            node.set_object(g.Box(list(part.size)), material)
        else:
            node.set_object(g.triad(part.size[0]))
        node.set_transform(part.T)
    if opacity < 1:
        return
    scene.add_legend("links", GREY, "links (grey), joint axes (yellow), tool frame x/y/z red/green/blue")
    if any(not j.revolute for j in robot.description.joints):
        scene.add_legend("slider", CARRIAGE, "prismatic joint: carriage (blue) on its rail over the stroke")


def set_configuration(scene: Scene, robot: Robot, q: ArrayLike, prefix: str = "robot") -> None:
    """Move the drawn arm to ``q`` (live scenes: sliders, loops)."""
    for part in arm_parts(robot, q):
        scene.node(f"{prefix}/{part.name}").set_transform(part.T)


def ground(scene: Scene, robot: Robot, points: np.ndarray) -> np.ndarray:
    """Base plate under the arm's base, a grid at the arm's scale, a scale bar (a round length
    near a fifth of the arm's size) and the world axes at the origin, at z = 0 (or under the
    lowest point drawn). Returns points that the camera should see (the bar, the plate's edge,
    the axes)."""
    import meshcat.geometry as g  # noqa: PLC0415 - meshcat on use

    base = robot.frames((robot.lower + robot.upper) / 2)[0][:3, 3]
    floor = min(0.0, float(points[:, 2].min()) - 0.01 * arm_scale(robot))
    bar = step = scale_bar_length(robot)  # the grid's squares are the bar's length too
    lo = np.floor((points[:, :2].min(axis=0) - step) / step) * step
    hi = np.ceil((points[:, :2].max(axis=0) + step) / step) * step
    lines = []
    for x in np.arange(lo[0], hi[0] + step / 2, step):
        lines += [[x, lo[1], floor], [x, hi[1], floor]]
    for y in np.arange(lo[1], hi[1] + step / 2, step):
        lines += [[lo[0], y, floor], [hi[0], y, floor]]
    scene.polyline("ground/grid", np.array(lines), GRID, segments=True)
    plate = 0.2 * arm_scale(robot)
    T = np.eye(4)
    T[:3, :3] = align_y(np.array([0.0, 0, 1]))
    T[:3, 3] = [base[0], base[1], floor - 0.002]
    scene.node("ground/plate").set_object(g.Cylinder(0.004, plate), lambert_material(PLATE, 1.0))
    scene.node("ground/plate").set_transform(T)
    thick = 0.05 * bar
    corner = np.array([base[0] + 1.1 * plate, base[1] - 1.1 * plate, floor + thick / 2])
    scene.box("ground/scale_bar", translation(corner + [bar / 2, 0, 0]), [bar, thick, thick], 0x000000)
    for end in (0, bar):
        scene.box(
            f"ground/scale_tick{int(end > 0)}",
            translation(corner + [end, 0, thick]),
            [thick / 2, thick, 3 * thick],
            0x000000,
        )
    origin = np.array([0.0, 0.0, floor + 0.004])  # on the plate
    arrow = 1.6 * plate  # out beyond the plate's edge
    for name, axis, color in zip("xyz", np.eye(3), (RED, GREEN, BLUE)):
        scene.arrow(f"ground/world_axis_{name}", origin, arrow * axis, color, 0.3 * link_radius(robot))
    scene.add_legend(
        "ground",
        0x000000,
        f"black bar and grid squares {length_text(bar)}; world axes x/y/z "
        "red/green/blue arrows from the origin; plate under the base",
    )
    rim = [
        base * [1, 1, 0] + [plate * np.cos(a), plate * np.sin(a), floor] for a in np.linspace(0, 2 * np.pi, 9)
    ]
    edges = [corner, corner + [bar, 0, 0], *rim]
    return np.array(edges + [origin + arrow * axis for axis in np.eye(3)])


def scale_bar_length(robot: Robot) -> float:
    """The scale bar's length [m]: a round length near a fifth of the arm's size."""
    return round_below(arm_scale(robot) / 5)


def frame_camera(scene: Scene, points: np.ndarray, direction: ArrayLike = VIEW, aspect: float = 1.0) -> None:
    """Aim the camera at the centre of the points' bounding box, along ``direction``, from the
    nearest distance at which every point is in the view (with a margin) of a window at least
    ``aspect`` times as wide as tall."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = (lo + hi) / 2
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    right = np.cross([0.0, 0, 1], d)
    right = right / np.linalg.norm(right) if np.linalg.norm(right) > 1e-9 else np.array([1.0, 0, 0])
    up = np.cross(d, right)
    tan_v = np.tan(np.radians(FOV / 2))
    rel = points - centre
    depth = rel @ d
    need = np.maximum(np.abs(rel @ right) / (tan_v * aspect), np.abs(rel @ up) / tan_v) + depth
    distance = max(1.25 * float(need.max()), 0.05)
    # aim above the middle, the scene low in the view: the legend covers the top left of the page
    scene.look_at(centre + 0.15 * distance * tan_v * up, distance, d)


def _turned(direction: np.ndarray, degrees: float) -> np.ndarray:
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ direction


def _view_azimuth(segments: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """The default view turned about the vertical (15° steps) to see the segments (the arm's
    links, the target's path) least foreshortened: the largest total length on the image, ties
    to the nearest turn (a link pointing at the camera looks steeper or shorter than it is)."""
    base = VIEW / np.linalg.norm(VIEW)
    vectors = np.array([b - a for a, b in segments]).reshape(-1, 3)
    best, best_score = base, -np.inf
    for degrees in sorted(range(-180, 180, 15), key=abs):
        d = _turned(base, degrees)
        seen = np.linalg.norm(vectors - np.outer(vectors @ d, d), axis=1).sum()
        if seen > best_score * (1 + 1e-3):  # a turn must gain more than round-off
            best, best_score = d, seen
    return best


def camera_direction(
    normals: list[np.ndarray], segments: Sequence[tuple[np.ndarray, np.ndarray]] = ()
) -> np.ndarray:
    """The view that sees the segments best (:func:`_view_azimuth`), tilted until it sees every
    plane (normal) at 35° or more."""
    start = _view_azimuth(list(segments)) if len(segments) else VIEW / np.linalg.norm(VIEW)
    d = start
    for n in normals:
        n = n / np.linalg.norm(n)
        side = 1.0 if d @ n >= 0 else -1.0
        t = 0.0
        while abs(d @ n) < np.sin(np.radians(35)) and t < 5:
            t += 0.1
            d = start + t * side * n
            d /= np.linalg.norm(d)
    return d


def arm_links(robot: Robot, q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The arm's links at q, as segments between consecutive frame origins."""
    origins = [f[:3, 3] for f in robot.frames(q)]
    return list(zip(origins[:-1], origins[1:]))


def _part_points(part: ArmPart) -> list[np.ndarray]:
    """Points on the outside of a drawn part (for the camera to take in)."""
    T = part.T
    if part.shape == "cylinder":
        half, radius = part.size[0] / 2, part.size[1]
        local = [[0, s * half, 0] for s in (-1, 1)] + [[s * radius, 0, 0] for s in (-1, 1)]
    elif part.shape == "sphere":
        local = [list(s * part.size[0] * e) for e in np.eye(3) for s in (-1, 1)]
    elif part.shape == "triad":
        local = [[0, 0, 0]] + [list(part.size[0] * e) for e in np.eye(3)]
    else:
        local = [[sx * part.size[0] / 2, sy * part.size[1] / 2, 0] for sx in (-1, 1) for sy in (-1, 1)]
    return [T[:3, :3] @ np.asarray(p, float) + T[:3, 3] for p in local]


def arm_points(robot: Robot, qs: Iterable[np.ndarray]) -> list[np.ndarray]:
    """The outside of the arm drawn at each configuration of ``qs``: its links, joints, axes and
    tool frame."""
    return [p for q in qs for part in arm_parts(robot, q) for p in _part_points(part)]


def robot_scene(robot: Robot, q: ArrayLike, title: str | None = None) -> Scene:
    """A scene with the arm at ``q`` (ground, grid, scale bar), the camera framing it."""
    q = robot.checked_q(q)
    scene = Scene(title or f"{robot.name} at q = {np.array2string(q, precision=3)}")
    draw_robot(scene, robot, q)
    points = np.array(arm_points(robot, [q, robot.lower, robot.upper]))
    seen = ground(scene, robot, points)
    frame_camera(scene, np.vstack([arm_points(robot, [q]), seen]), camera_direction([], arm_links(robot, q)))
    return scene


def show(robot: Robot, q: ArrayLike | None = None) -> Scene:
    """The arm at ``q`` (default: mid-range) in a live scene: open ``scene.url()`` in a browser,
    or leave the scene as a notebook cell's last value to see it inline. ``scene.close()`` ends
    its server (it ends with the process anyway)."""
    return robot_scene(robot, (robot.lower + robot.upper) / 2 if q is None else q)


def animate(scene: Scene, robot: Robot, qs: np.ndarray, fps: int = 30) -> None:
    """Animate the arm along the joint-space path ``qs`` (one frame per row), played once, then
    held at its end; the page's replay button plays it again."""
    from meshcat.animation import Animation  # noqa: PLC0415 - meshcat on use

    anim = Animation(default_framerate=fps)
    for k, q in enumerate(qs):
        with anim.at_frame(scene.vis, k) as frame:
            for part in arm_parts(robot, q):
                frame[f"world/robot/{part.name}"].set_transform(part.T)
    scene.vis.set_animation(anim, play=True, repetitions=1)
    scene.animated = True
    scene.publish()  # the live page's replay button
