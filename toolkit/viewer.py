"""meshcat scenes: the arm, its joint axes and tool frame, targets, paths, forces, lost directions.

:func:`robot_scene` draws one configuration; :func:`problem_scene` draws what a problem's
result says (the target and the IK path animated, the tracked circle, the desired and
achieved forces, the wall, and at a singular configuration the lost direction). A scene
is live in the browser (``scene.url()``) or a self-contained page (``scene.static_html()``).
Colours: links grey, joint axes yellow, target red, desired force red, achieved force
green, lost direction magenta, tool frame x/y/z red/green/blue.
"""

from __future__ import annotations

import numpy as np

from .robot import Robot
from .singularity import singularity

GREY, YELLOW, RED, GREEN, BLUE, MAGENTA, ORANGE = (
    0x9A9A9A,
    0xE0B000,
    0xD62828,
    0x2A9D3A,
    0x1F5FD0,
    0xC000C0,
    0xF08C00,
)


def _align_y(direction: np.ndarray) -> np.ndarray:
    """A rotation taking the y axis (meshcat cylinders' axis) to ``direction``."""
    y = np.array([0.0, 1.0, 0.0])
    d = direction / np.linalg.norm(direction)
    v, c = np.cross(y, d), float(y @ d)
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + K + K @ K / (1 + c)


def _segment_transform(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = _align_y(b - a)
    T[:3, 3] = (a + b) / 2
    return T


class Scene:
    """A meshcat visualizer holding one scene, with a server of its own that listens on
    127.0.0.1 only and ends with this process (:mod:`toolkit.meshcat_server`).

    Everything is drawn under the node ``world``, which :meth:`look_at` shifts so that the
    point looked at is at meshcat's origin: its orbit camera always looks at the origin.
    """

    def __init__(self) -> None:
        import contextlib
        import io

        import meshcat

        from .meshcat_server import start

        self.server = start()  # on 127.0.0.1 only; ends with this process
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL on connecting
            self.vis = meshcat.Visualizer(zmq_url=self.server.zmq_url)
        self.vis["/Background"].set_property("top_color", [0.97, 0.97, 0.97])
        self.vis["/Background"].set_property("bottom_color", [0.85, 0.87, 0.9])
        self.vis["/Axes"].set_property("visible", False)

    def url(self) -> str:
        return self.vis.url()

    def close(self) -> None:
        """Stop this scene's server."""
        self.server.stop()

    def static_html(self) -> str:
        return self.vis.static_html()

    # -- primitives --------------------------------------------------------------------
    def segment(self, name: str, a, b, radius: float, color: int) -> None:
        import meshcat.geometry as g

        a, b = np.asarray(a, float), np.asarray(b, float)
        length = float(np.linalg.norm(b - a))
        if length < 1e-9:
            return
        self.vis["world"][name].set_object(g.Cylinder(length, radius), g.MeshLambertMaterial(color=color))
        self.vis["world"][name].set_transform(_segment_transform(a, b))

    def sphere(self, name: str, centre, radius: float, color: int, opacity: float = 1.0) -> None:
        import meshcat.geometry as g

        self.vis["world"][name].set_object(
            g.Sphere(radius), g.MeshLambertMaterial(color=color, opacity=opacity, transparent=opacity < 1)
        )
        T = np.eye(4)
        T[:3, 3] = centre
        self.vis["world"][name].set_transform(T)

    def arrow(self, name: str, start, vector, color: int, radius: float = 0.003) -> None:
        import meshcat.geometry as g

        start, vector = np.asarray(start, float), np.asarray(vector, float)
        length = float(np.linalg.norm(vector))
        if length < 1e-9:
            return
        head = min(0.3 * length, 0.02)
        tip = start + vector
        neck = tip - head * vector / length
        self.segment(f"{name}/shaft", start, neck, radius, color)
        self.vis["world"][f"{name}/head"].set_object(
            g.Cylinder(head, radiusTop=0.0, radiusBottom=2.5 * radius), g.MeshLambertMaterial(color=color)
        )
        self.vis["world"][f"{name}/head"].set_transform(_segment_transform(neck, tip))

    def polyline(self, name: str, points: np.ndarray, color: int) -> None:
        import meshcat.geometry as g

        pts = np.asarray(points, float).T.astype(np.float32)
        self.vis["world"][name].set_object(
            g.Line(g.PointsGeometry(pts), g.LineBasicMaterial(color=color, linewidth=2))
        )

    def node(self, name: str):
        return self.vis["world"][name]

    def look_at(self, centre: np.ndarray, distance: float) -> None:
        """Aim the default camera at ``centre`` [m, world] from ``distance`` away."""
        T = np.eye(4)
        T[:3, 3] = -np.asarray(centre, float)
        self.vis["world"].set_transform(T)
        # the camera's own frame is y-up: (x, y, z) there is (x, z, −y) in the world
        d = distance
        self.vis["/Cameras/default/rotated/<object>"].set_property("position", [0.8 * d, 0.5 * d, 0.8 * d])


def draw_robot(scene: Scene, robot: Robot, q, prefix: str = "robot") -> None:
    """Links as cylinders between DH frame origins, joint axes, joints, and the tool frame."""
    import meshcat.geometry as g

    frames = robot.frames(q)
    origins = [f[:3, 3] for f in frames]
    scale = _scale(robot)
    radius = 0.02 * scale
    scene.segment(
        f"{prefix}/pedestal", origins[0] - [0, 0, origins[0][2]], origins[0], 1.6 * radius, 0x555555
    )
    for i in range(robot.dof):
        F = frames[i]
        scene.segment(f"{prefix}/link{i + 1}", origins[i], origins[i + 1], radius, GREY)
        axis = F[:3, 2] * AXIS_HALF_LENGTH * scale
        scene.segment(f"{prefix}/axis{i + 1}", origins[i] - axis, origins[i] + axis, 0.35 * radius, YELLOW)
        scene.sphere(f"{prefix}/joint{i + 1}", origins[i], 1.5 * radius, 0x333333)
    scene.node(f"{prefix}/tool").set_object(g.triad(0.12 * scale))
    scene.node(f"{prefix}/tool").set_transform(frames[-1])


AXIS_HALF_LENGTH = 0.12
"""Half length of a drawn joint axis, as a fraction of the arm's size."""


def _scale(robot: Robot) -> float:
    """The arm's size for drawing [m]: its characteristic length (DH |a| + |d| + strokes)."""
    return max(0.05, robot.characteristic_length)


def robot_scene(robot: Robot, q) -> Scene:
    """A scene with the arm at ``q``, the camera aimed at it."""
    scene = Scene()
    draw_robot(scene, robot, q)
    _aim(scene, robot, [q])
    return scene


def _aim(scene: Scene, robot: Robot, qs, extra=()) -> None:
    points = [f[:3, 3] for q in qs for f in robot.frames(q)] + [np.asarray(p) for p in extra]
    points = np.array(points)
    lo, hi = points.min(axis=0), points.max(axis=0)
    lo[2] = min(lo[2], 0.0)
    centre = (lo + hi) / 2
    scene.look_at(centre, 0.8 * max(float(np.linalg.norm(hi - lo)), 0.1))


def _animate(scene: Scene, robot: Robot, qs: np.ndarray) -> None:
    """Animate the arm along the joint-space path ``qs`` (one frame per row)."""
    from meshcat.animation import Animation

    anim = Animation(default_framerate=30)
    half = AXIS_HALF_LENGTH * _scale(robot)
    for k, q in enumerate(qs):
        frames = robot.frames(q)
        with anim.at_frame(scene.vis, k) as frame:
            for i in range(robot.dof):
                a, b = frames[i][:3, 3], frames[i + 1][:3, 3]
                if np.linalg.norm(b - a) > 1e-9:
                    frame[f"world/robot/link{i + 1}"].set_transform(_segment_transform(a, b))
                axis = frames[i][:3, 2] * half
                frame[f"world/robot/axis{i + 1}"].set_transform(_segment_transform(a - axis, a + axis))
                T = np.eye(4)
                T[:3, 3] = a
                frame[f"world/robot/joint{i + 1}"].set_transform(T)
            frame["world/robot/tool"].set_transform(frames[-1])
    scene.vis.set_animation(anim, play=True, repetitions=0)


def problem_scene(result, live: bool = False) -> Scene:
    """The scene of a problem's result (see the module docstring)."""
    robot = result.problem.robot
    series = result.outcome.series
    qs = np.asarray(series.get("q", np.zeros((0, robot.dof))))
    if qs.size == 0:
        qs = ((robot.lower + robot.upper) / 2)[None, :]
    q = qs[-1]
    scene = Scene()
    draw_robot(scene, robot, q)
    extra = []
    p_tool = robot.position(q)
    if "target" in series:
        targets = np.asarray(series["target"])
        if len(targets) > 1:
            scene.polyline("target/path", targets, RED)
        scene.sphere("target/point", targets[-1], 0.006, RED, opacity=0.8)
        extra += list(targets)
    if result.problem.kind == "tracking":
        path = np.array([robot.position(x) for x in qs[:: max(1, len(qs) // 400)]])
        scene.polyline("tool_path", path, BLUE)
    if len(qs) > 1:
        if result.problem.kind == "ik_qp":
            qs = np.linspace(qs[0], qs[-1], 60)
        _animate(scene, robot, qs[:: max(1, len(qs) // 120)])
    forces = [
        (k, series[k][-1])
        for k in ("force_desired", "force_achieved")
        if k in series and np.ndim(series[k]) == 2
    ]
    if forces:
        scale = 0.08 / max(1e-9, max(float(np.linalg.norm(f)) for _, f in forces))
        for (name, f), color in zip(forces, (RED, GREEN)):
            scene.arrow(f"forces/{name}", p_tool, scale * f, color)
            extra.append(p_tool + scale * f)
    if "wall_point" in series:
        import meshcat.geometry as g

        T = np.eye(4)
        T[:3, :3] = _align_y(series["wall_normal"]) @ np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
        T[:3, 3] = series["wall_point"]
        scene.node("wall").set_object(
            g.Box([0.12, 0.12, 0.002]), g.MeshLambertMaterial(color=ORANGE, opacity=0.5, transparent=True)
        )
        scene.node("wall").set_transform(T)
        desired, produced = series["force_vectors"]
        scale = 0.08 / max(1e-9, float(np.linalg.norm(desired)), float(np.linalg.norm(produced)))
        scene.arrow("forces/desired", p_tool, scale * desired, RED)
        scene.arrow("forces/produced", p_tool, scale * produced, GREEN)
    if result.problem.kind in ("haptic_rendering", "force_capability"):
        from .haptics.draw import draw_haptic_scene

        extra += draw_haptic_scene(scene, series)
    rep = singularity(robot, q)
    if rep.singular:
        for k, u in enumerate(rep.lost_directions):
            scene.arrow(f"lost_direction/{k}", p_tool, 0.08 * u, MAGENTA, radius=0.0025)
            scene.arrow(f"lost_direction/{k}_back", p_tool, -0.08 * u, MAGENTA, radius=0.0025)
            extra += [p_tool + 0.08 * u, p_tool - 0.08 * u]
    _aim(scene, robot, [qs[0], q], extra)
    return scene


def chromium() -> str | None:
    """Path of a Chromium binary (Debian's ``chromium``), or None."""
    import shutil

    return shutil.which("chromium") or shutil.which("chromium-browser")


def screenshot(html, png, width: int = 1200, height: int = 900, timeout: float = 40.0, attempts: int = 3):
    """Render a static scene page in headless Chromium (software WebGL) and save a PNG.

    A render takes a few seconds; headless Chromium now and then hangs on an animated page
    (seen here about once in twenty renders), so each attempt has ``timeout`` [s] and a new
    profile, and up to ``attempts`` are made.

    Raises:
        FileNotFoundError: when no Chromium is installed (``apt-get install -y chromium``).
        subprocess.SubprocessError: when every attempt failed or hung (the last error).
    """
    import subprocess
    import tempfile
    from pathlib import Path

    binary = chromium()
    if binary is None:
        raise FileNotFoundError("chromium is not installed (apt-get install -y chromium)")
    flags = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--use-gl=swiftshader",
        "--enable-unsafe-swiftshader",
        "--virtual-time-budget=5000",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        f"--window-size={width},{height}",
        f"--screenshot={Path(png).resolve()}",
    ]

    def render(profile: str) -> None:
        command = [binary, *flags, f"--user-data-dir={profile}", Path(html).resolve().as_uri()]
        subprocess.run(command, check=True, capture_output=True, timeout=timeout)

    for attempt in range(max(attempts, 1)):
        with tempfile.TemporaryDirectory() as profile:
            try:
                render(profile)
                return Path(png)
            except subprocess.SubprocessError:
                if attempt >= attempts - 1:
                    raise
    return Path(png)
