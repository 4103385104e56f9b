"""The meshcat scene of a problem's result: what the problem asked and what the solver did.

:func:`problem_scene` draws the arm (:mod:`toolkit.viz.robot_drawing`) and, by the problem's
kind, the target and the solver's real path (its iterates, animated), the tracked circle, the
desired and achieved forces, the wall, the keep-out planes, the other closed-form solutions, a
haptic scene, and at a singular start or end the lost direction.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..robot import Robot
from ..singularity import singularity
from .robot_drawing import (
    ITERATE_SIZE,
    TARGET_SIZE,
    animate,
    arm_links,
    arm_points,
    arm_scale,
    camera_direction,
    draw_robot,
    frame_camera,
    ground,
    link_radius,
)
from .scene import BLUE, DARK, GREEN, GREY, MAGENTA, ORANGE, PLANE_COLOR, RED, VIEW, Scene
from .scene_math import align_y

if TYPE_CHECKING:
    from ..problem.results import ProblemResult


def _every(qs: np.ndarray, frames: int) -> np.ndarray:
    """About ``frames`` rows of ``qs``, evenly spaced, the last row always among them (where the
    animation ends is the configuration drawn)."""
    rows = np.unique(np.r_[np.arange(0, len(qs), max(1, len(qs) // frames)), len(qs) - 1])
    return qs[rows]


def _resample(qs: np.ndarray, frames: int) -> np.ndarray:
    """A path of ``frames`` rows along ``qs``, evenly spaced in the joint-space path length, so
    that each iterate is passed through at the speed of its step."""
    if len(qs) < 2:
        return qs
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(qs, axis=0), axis=1))])
    if s[-1] <= 0:
        return qs[[0, -1]]
    t = np.linspace(0, s[-1], frames)
    return np.column_stack([np.interp(t, s, qs[:, j]) for j in range(qs.shape[1])])


def _offset_start(
    robot: Robot, q: np.ndarray, vector: np.ndarray, side: float = 1.0, view: np.ndarray = VIEW
) -> np.ndarray:
    """Where to start an arrow drawn at the tool point so that it is not hidden in the last
    link: when the arrow runs along the link (within 30°), moved off it across the view
    (``side`` ±1 picks the side, so that two such arrows do not overlap)."""
    frames = robot.frames(q)
    tool = frames[-1][:3, 3]
    link = tool - frames[-2][:3, 3]
    if np.linalg.norm(link) < 1e-9:
        return tool
    link = link / np.linalg.norm(link)
    v = vector / max(np.linalg.norm(vector), 1e-12)
    if np.linalg.norm(np.cross(link, v)) > 0.5:
        return tool
    across = np.cross(link, np.asarray(view, float))
    if np.linalg.norm(across) < 1e-6:
        across = np.cross(link, [0.0, 0, 1]) if abs(link[2]) < 0.9 else np.cross(link, [1.0, 0, 0])
    return tool + side * 0.08 * arm_scale(robot) * across / np.linalg.norm(across)


def _lost_directions(scene: Scene, robot: Robot, q: np.ndarray, name: str, extra: list) -> None:
    """At a singular q: its lost directions as magenta double arrows beside the tool point."""
    rep = singularity(robot, q)
    if not rep.singular:
        return
    length = 0.3 * arm_scale(robot)
    p = robot.position(q)
    for k, u in enumerate(rep.lost_directions):
        start = _offset_start(robot, q, u, side=-1.0)
        radius = 0.45 * link_radius(robot)
        scene.arrow(f"lost_direction/{name}{k}", start, length * u, MAGENTA, radius=radius)
        scene.arrow(f"lost_direction/{name}{k}_back", start, -length * u, MAGENTA, radius=radius)
        scene.segment(f"lost_direction/{name}{k}_tie", p, start, 0.2 * radius, MAGENTA)
        extra += [start + length * u, start - length * u]
    scene.add_legend(
        f"lost_{name}",
        MAGENTA,
        f"lost direction at the {name} configuration (singular: the tool cannot move so)",
    )


def _forces(
    scene: Scene, robot: Robot, q: np.ndarray, pairs: Sequence[tuple[str, ArrayLike, int, str]], extra: list
) -> None:
    """Force arrows at the tool point (off the last link), scaled to a third of the arm's size."""
    pairs = [(n, np.asarray(f, float), c, t) for n, f, c, t in pairs if np.linalg.norm(f) > 1e-12]
    if not pairs:
        return
    biggest = max(float(np.linalg.norm(f)) for _, f, _, _ in pairs)
    scale = 0.3 * arm_scale(robot) / biggest
    for name, f, color, text in pairs:
        start = _offset_start(robot, q, f, side=1.0)
        achieved = name in ("achieved", "produced")  # thin and solid, inside the desired one
        radius = (0.3 if achieved else 0.55) * link_radius(robot)
        scene.arrow(
            f"forces/{name}", start, scale * f, color, radius=radius, opacity=1.0 if achieved else 0.45
        )
        tool = robot.position(q)
        if np.linalg.norm(start - tool) > 1e-9:
            scene.segment(f"forces/{name}_tie", tool, start, 0.15 * link_radius(robot), color)
        extra += [start, start + scale * f]
        scene.add_legend(f"force_{name}", color, f"{text}: {np.linalg.norm(f):.3g} N")


def problem_scene(result: ProblemResult, live: bool = False, scene: Scene | None = None) -> Scene:
    """The scene of a problem's result (see the module docstring), in ``scene`` (cleared) if
    given, else in a new one."""
    problem = result.problem
    robot, kind, series = problem.robot, problem.kind, result.outcome.series
    qs = np.asarray(series.get("q", np.zeros((0, robot.dof))))
    if kind == "ik_qp" and series.get("path") is not None:
        qs = np.asarray(series["path"])
    if qs.size == 0:
        qs = ((robot.lower + robot.upper) / 2)[None, :]
    q = qs[-1]
    if scene is None:
        scene = Scene(problem.spec.title)
    else:
        scene.clear(problem.spec.title)
    draw_robot(scene, robot, q)
    moving = len(qs) > 1 and kind in ("ik_qp", "tracking", "force_servo")
    if not moving and kind != "ik_closed_form":
        qs = qs[-1:]  # several configurations of a file: the scene shows the last one
        runs = len(problem.runs)
        more = f" (the last of the file's {runs} configurations)" if runs > 1 else ""
        scene.add_legend("shown", DARK, f"the arm at q = {np.array2string(q, precision=3)}{more}")
    extra = [robot.position(x) for x in qs[:: max(1, len(qs) // 50)]]
    normals: list[np.ndarray] = []
    _draw_targets(scene, robot, series, extra)
    if moving:
        _draw_motion(scene, robot, kind, qs)
    if "force_desired" in series and np.ndim(series["force_desired"]) == 2:
        forces = [
            ("desired", series["force_desired"][-1], RED, "desired force"),
            ("achieved", series["force_achieved"][-1], GREEN, "achieved force"),
        ]
        _forces(scene, robot, q, forces, extra)
    _draw_wall(scene, robot, q, series, extra, normals)
    _draw_half_spaces(scene, robot, series, extra, normals)
    _draw_other_arms(scene, robot, kind, qs, extra)
    if kind in ("haptic_rendering", "force_capability"):
        from .haptics_draw import draw_haptic_scene  # noqa: PLC0415 - loads the haptics on use only

        extra += draw_haptic_scene(scene, series)
    _lost_directions(scene, robot, q, "final" if moving else "shown", extra)
    points = np.array(arm_points(robot, [qs[0], q]) + extra)
    seen = ground(scene, robot, np.vstack([points, arm_points(robot, [robot.lower, robot.upper])]))
    segments = arm_links(robot, q)
    if "target" in series and len(series["target"]) > 1:
        path = np.asarray(series["target"])[:: max(1, len(series["target"]) // 100)]
        segments += list(zip(path[:-1], path[1:]))
    frame_camera(scene, np.vstack([points, seen]), camera_direction(normals, segments))
    return scene


def _draw_targets(scene: Scene, robot: Robot, series: dict, extra: list) -> None:
    """The target point (a translucent red ball) and, for a circle, its path."""
    if "target" not in series:
        return
    targets = np.asarray(series["target"])
    if len(targets) > 1:
        scene.polyline("target/path", targets, RED)
    scene.sphere("target/point", targets[-1], TARGET_SIZE * link_radius(robot), RED, opacity=0.6)
    extra += list(targets)
    scene.add_legend("target", RED, "target" + (" circle" if len(targets) > 1 else " point"))


def _draw_motion(scene: Scene, robot: Robot, kind: str, qs: np.ndarray) -> None:
    """The tool's path along ``qs`` (and the full IK's iterates as dots), and the arm animated
    along it, ending on the configuration drawn."""
    path = np.array([robot.position(x) for x in _resample(qs, 200)])
    scene.polyline("tool_path", path, BLUE)
    text = "the tool's path"
    if kind == "ik_qp":
        for k, x in enumerate(qs):
            scene.sphere(f"iterates/{k}", robot.position(x), ITERATE_SIZE * link_radius(robot), BLUE)
        text = f"the tool's path through the solver's {len(qs)} iterates (dots), joints interpolated between"
    scene.add_legend("path", BLUE, text)
    animate(scene, robot, _resample(qs, 90) if kind == "ik_qp" else _every(qs, 150))


def _plane_box(
    scene: Scene, name: str, point: ArrayLike, normal: ArrayLike, side: float, color: int, opacity: float
) -> None:
    """A thin square of side ``side`` [m] centred at ``point`` in the plane of ``normal``."""
    T = np.eye(4)
    T[:3, :3] = align_y(np.asarray(normal, float)) @ np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
    T[:3, 3] = point
    scene.box(name, T, [side, side, 0.002], color, opacity=opacity)


def _draw_wall(scene: Scene, robot: Robot, q: np.ndarray, series: dict, extra: list, normals: list) -> None:
    """A force servo's virtual wall and its desired and produced forces."""
    if "wall_point" not in series:
        return
    normals.append(np.asarray(series["wall_normal"], float))
    side = 0.4 * arm_scale(robot)
    _plane_box(scene, "wall", series["wall_point"], series["wall_normal"], side, ORANGE, 0.5)
    extra += [series["wall_point"] + side / 2 * np.array(v) for v in ((1, 1, 0), (-1, -1, 0))]
    scene.add_legend("wall", ORANGE, "virtual wall (its surface)")
    desired, produced = series["force_vectors"]
    forces = [
        ("desired", desired, RED, "desired force K δ"),
        ("produced", produced, GREEN, "force the motors make"),
    ]
    _forces(scene, robot, q, forces, extra)


def _draw_half_spaces(scene: Scene, robot: Robot, series: dict, extra: list, normals: list) -> None:
    """Each keep-out plane of the tool (a tracking problem's half-space constraints), a
    translucent square about the target's path."""
    planes = [c for c in series.get("constraints", []) if hasattr(c, "normal") and c.frame == "tool"]
    around = np.asarray(series.get("target", [robot.position((robot.lower + robot.upper) / 2)])).mean(axis=0)
    for k, plane in enumerate(planes):
        point = around - (plane.normal @ around - plane.offset) * plane.normal  # the nearest on the plane
        side = 0.4 * arm_scale(robot)
        _plane_box(scene, f"keep_out/{k}", point, plane.normal, side, PLANE_COLOR, 0.35)
        normals.append(plane.normal)
        extra += [point + side / 2 * np.cross(plane.normal, e) for e in np.eye(3)]
        rule = half_space_text(plane.normal, plane.offset)
        scene.add_legend(f"keep_out{k}", PLANE_COLOR, f"keep-out plane {plane.name!r}: the tool keeps {rule}")


def half_space_text(normal: ArrayLike, offset: float) -> str:
    """``z ≤ 0.34 m`` for a half-space ``normal · p ≤ offset`` along an axis, else
    ``n·p ≤ 0.1 m, n = [...]``."""
    n = np.asarray(normal, float)
    axis = np.flatnonzero(np.isclose(np.abs(n), 1.0))
    if len(axis):
        k = int(axis[0])
        return f"{'xyz'[k]} {'≤' if n[k] > 0 else '≥'} {np.sign(n[k]) * offset:.3g} m"
    return f"n·p ≤ {offset:.3g} m, n = {np.round(n, 3).tolist()}"


def _draw_other_arms(scene: Scene, robot: Robot, kind: str, qs: np.ndarray, extra: list) -> None:
    """The start of a solver's path as a faint arm (its lost direction if singular), or the
    other closed-form solutions as faint arms."""
    q = qs[-1]
    if len(qs) > 1 and kind in ("ik_qp", "tracking") and np.linalg.norm(qs[0] - q) > 1e-6:
        draw_robot(scene, robot, qs[0], prefix="start", opacity=0.3)
        scene.add_legend("start", GREY, "the arm at the start (faint), at the end (solid)")
        _lost_directions(scene, robot, qs[0], "start", extra)
    if kind == "ik_closed_form" and len(qs) > 1:
        for k, other in enumerate(qs[:-1]):
            draw_robot(scene, robot, other, prefix=f"solution{k + 1}", opacity=0.3)
        scene.add_legend(
            "solutions", GREY, f"{len(qs)} closed-form solutions: the last solid, the others faint"
        )
