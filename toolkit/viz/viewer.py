"""meshcat scenes: the arm, its joint axes and tool frame, targets, paths, forces, lost directions.

:func:`robot_scene` (and :func:`show`) draws one configuration; :func:`problem_scene` draws
what a problem's result says: the target and the solver's real path (its iterates, animated),
the tracked circle, the desired and achieved forces, the wall, and at a singular start or end
the lost direction. A scene is live in the browser (``scene.url()``, or inline in a notebook)
or a self-contained page (``scene.page()``); both show the legend over the scene and, when
animated, a replay button (meshcat's own controls behind a button). ``scene.state()`` reads
back what it draws (:mod:`toolkit.viz.scene_state`).

Every scene has a base plate, a grid and a scale bar of the same round length (near a fifth
of the arm's size), the world axes at the origin and a camera that frames the arm and what is
drawn around it. Colours: links grey, a prismatic joint a blue carriage on a light rail, joint
axes yellow, target red, desired force red, achieved force green, lost direction magenta, the
tool's path blue, tool frame and world axes x/y/z red/green/blue.
"""

from __future__ import annotations

import html as html_module
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..robot import Robot
from ..singularity import singularity
from .scene_math import align_y as _align_y
from .scene_math import segment_transform as _segment_transform

if TYPE_CHECKING:
    from pathlib import Path

    from ..problem.results import ProblemResult

GREY, YELLOW, RED, GREEN, BLUE, MAGENTA, ORANGE = (
    0x9A9A9A,
    0xE0B000,
    0xD62828,
    0x2A9D3A,
    0x1F5FD0,
    0xC000C0,
    0xF08C00,
)
DARK, RAIL, CARRIAGE, PLATE, GRID = 0x333333, 0xC8D0DC, 0x2F6FB0, 0x6B6B6B, 0xB0B4BA
PLANE_COLOR = 0x7A5AA0
"""Keep-out planes (translucent violet)."""
FOV = 45.0
"""Vertical field of view the scenes set on meshcat's camera [deg] (its default, 75°, distorts a
close arm)."""
VIEW = np.array([1.0, -1.15, 0.75])
"""Default direction from the point looked at to the camera (world axes): front right, above."""


def _at(point: ArrayLike) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = point
    return T


def round_below(length: float) -> float:
    """The largest 1, 2 or 5 × 10^k not above ``length`` [m] (the scale bar)."""
    k = np.floor(np.log10(length))
    for m in (5.0, 2.0, 1.0):
        if m * 10**k <= length * 1.001:
            return float(m * 10**k)
    return float(10 ** (k - 1) * 5)


def _length_text(length: float) -> str:
    """``5 cm``, ``20 cm``, ``1 m``, ``5 mm`` (a round length)."""
    if length >= 1:
        return f"{length:g} m"
    if length >= 0.01:
        return f"{100 * length:g} cm"
    return f"{1000 * length:g} mm"


_OVERLAY = """
<style>
  #toolkit-overlay {{position: absolute; left: 12px; top: 12px; max-width: 46%; font: 13px/1.35 sans-serif;
    color: #222; background: rgba(255, 255, 255, 0.88); border-radius: 6px; padding: 8px 10px;
    box-shadow: 0 1px 4px rgba(0, 0, 0, 0.25); z-index: 10;}}
  #toolkit-overlay b {{font-size: 14px;}}
  #toolkit-overlay .sw {{display: inline-block; width: 12px; height: 12px; margin-right: 6px;
    vertical-align: -2px; border-radius: 2px;}}
  #toolkit-overlay button {{margin-top: 6px; margin-right: 6px; font: 13px sans-serif; cursor: pointer;}}
  .dg.main {{display: none;}}  /* meshcat's "Open Controls" bar; the button below shows it */
  body.toolkit-controls .dg.main {{display: block;}}
  {shot_css}
</style>
<div id="toolkit-overlay"><b>{title}</b>{rows}<br>{button}<button
  onclick="document.body.classList.toggle('toolkit-controls')">meshcat controls</button></div>
<script>
  function toolkitReplay() {{ viewer.animator.reset(); viewer.animator.play(); }}
  {shot_js}
</script>
"""
MESHCAT_JS = "meshcat.min.js"
"""File name of meshcat's viewer script beside linked scene pages (:meth:`Scene.linked_page`)."""
_LINKED_PAGE = """<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{title}</title>
<style>body {{margin: 0;}} #meshcat-pane {{width: 100vw; height: 100vh; overflow: hidden;}}</style>
</head><body><div id="meshcat-pane"></div>
<script src="{script}"></script>
<script>
  var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  (async function () {{  // the scene's commands: deflated, each behind its length (4 bytes)
    const packed = Uint8Array.from(atob("{data}"), c => c.charCodeAt(0));
    const stream = new Blob([packed]).stream().pipeThrough(new DecompressionStream("deflate"));
    const bytes = new Uint8Array(await new Response(stream).arrayBuffer());
    const view = new DataView(bytes.buffer);
    for (let at = 0; at < bytes.length;) {{
      const n = view.getUint32(at, true);
      viewer.handle_command_bytearray(bytes.slice(at + 4, at + 4 + n));
      at += 4 + n;
    }}
  }})();
</script>
{overlay}
</body></html>
"""


def meshcat_script() -> str:
    """meshcat's viewer script (about 0.85 MB), for :meth:`Scene.linked_page`."""
    from importlib import resources

    return resources.files("meshcat").joinpath("viewer/dist/main.min.js").read_text()


_SHOT_CSS = ".dg {display: none !important;} #toolkit-overlay button {display: none;}"
_SHOT_JS = """
  var toolkitTries = 0;  // the page's commands arrive asynchronously: wait for the animation
  var toolkitSeek = setInterval(function () {
    toolkitTries += 1;
    if (viewer.animator.duration > 0) {
      viewer.animator.pause();
      viewer.animator.seek(viewer.animator.duration);
    }
    if (toolkitTries > 60) { clearInterval(toolkitSeek); }
  }, 50);
"""


class Scene:
    """A meshcat visualizer holding one scene, with a server of its own that listens on
    127.0.0.1 only and ends with this process (:mod:`toolkit.viz.meshcat_server`); :meth:`close`
    (or a ``with`` block) ends it sooner.

    Everything is drawn under the node ``world``, which :meth:`look_at` shifts so that the
    point looked at is at meshcat's origin: its orbit camera always looks at the origin.
    ``legend`` holds (colour, text) rows, shown on the page (static and live) and by
    :meth:`legend_text`; ``arms`` the configuration of each arm drawn (``"robot"``: the solid
    one; ghosts by their prefix).
    """

    def __init__(self, title: str = "") -> None:
        import contextlib
        import io

        import meshcat

        from .meshcat_server import start

        self.server = start()  # on 127.0.0.1 only; ends with this process
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL on connecting
            self.vis = meshcat.Visualizer(zmq_url=self.server.zmq_url)
        self.clear(title)

    def clear(self, title: str = "") -> None:
        """Empty the scene: every object, transform, property and the animation, on the server and
        in a browser showing it live (to draw another scene without starting another server)."""
        from meshcat.animation import Animation

        self.vis.delete()  # the drawing, in a live browser too
        self.vis.set_animation(Animation(), play=False)  # a live browser's animation
        self.vis["/"].delete()  # the server's whole tree, its animation too (a browser ignores it)
        self.vis["/Background"].set_property("top_color", [0.97, 0.97, 0.97])
        self.vis["/Background"].set_property("bottom_color", [0.85, 0.87, 0.9])
        self.vis["/Axes"].set_property("visible", False)  # drawn at the arm's scale instead
        self.vis["/Grid"].set_property("visible", False)  # 0.5 m squares: drawn at the arm's scale instead
        self.title = title
        self.legend: dict[str, tuple[int, str]] = {}
        self.arms: dict[str, np.ndarray] = {}
        self.animated = False
        self._publish()

    def __enter__(self) -> Scene:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Scene({self.title!r}, url={self.url()!r})"

    def url(self) -> str:
        """The live page (legend and replay button on it)."""
        return self.vis.url()

    def close(self) -> None:
        """Stop this scene's server (idempotent)."""
        self.server.stop()

    def static_html(self) -> str:
        """meshcat's own self-contained page of the scene (no legend)."""
        return self.vis.static_html()

    def state(self):
        """What the scene draws, read back from its page (:class:`toolkit.viz.scene_state.SceneState`)."""
        from .scene_state import read_page

        return read_page(self.static_html())

    def _overlay(self, screenshot: bool = False) -> str:
        swatch = '<br><span class="sw" style="background:#{:06x}"></span>{}'
        rows = "".join(swatch.format(c, html_module.escape(t)) for c, t in self.legend.values())
        replay = '<button onclick="toolkitReplay()">&#9654; replay the motion</button>'
        button = replay if self.animated else ""
        return _OVERLAY.format(
            title=html_module.escape(self.title),
            rows=rows,
            button=button,
            shot_css=_SHOT_CSS if screenshot else "",
            shot_js=_SHOT_JS if screenshot else "",
        )

    def _publish(self) -> None:
        """Send the legend to the live page (:mod:`toolkit.viz.meshcat_server` shows it there)."""
        self.server.set_overlay(self.vis, self._overlay())

    def page(self, screenshot: bool = False) -> str:
        """A self-contained page: the scene, a legend with the title and, when animated, a
        replay button (meshcat's controls behind a button). ``screenshot``: the motion shown at
        its end, the buttons and controls hidden."""
        page = self.static_html()
        title = f"<title>{html_module.escape(self.title or 'toolkit scene')}</title>"
        page = page.replace("<title>MeshCat</title>", title, 1)
        at = page.rfind("</body>")
        return page[:at] + self._overlay(screenshot) + page[at:]

    def linked_page(self, meshcat_js: str = MESHCAT_JS) -> str:
        """The page of :meth:`page` for a folder of scenes: meshcat's viewer loaded from
        ``meshcat_js`` (a URL relative to the page; :func:`meshcat_script` is its text, write it
        there once) and the scene's commands compressed (about a sixth of their size; the
        browser inflates them, as Chromium ≥ 80, Firefox ≥ 113 and Safari ≥ 16.4 do)."""
        import base64
        import zlib

        from .scene_state import command_bytes

        blobs = command_bytes(self.static_html())
        packed = b"".join(len(b).to_bytes(4, "little") + b for b in blobs)
        data = base64.b64encode(zlib.compress(packed, 9)).decode("ascii")
        return _LINKED_PAGE.format(
            title=html_module.escape(self.title or "toolkit scene"),
            script=html_module.escape(meshcat_js, quote=True),
            data=data,
            overlay=self._overlay(),
        )

    def legend_text(self) -> str:
        """The legend in one line (for a terminal)."""
        return "; ".join(t for _, t in self.legend.values())

    def _repr_html_(self) -> str:  # inline in a notebook: the live scene, its legend on it
        return (
            '<div style="height: 420px; width: 100%; resize: both; overflow: hidden">'
            f'<iframe src="{self.url()}" style="width: 100%; height: 100%; border: none"></iframe></div>'
        )

    def add_legend(self, key: str, color: int, text: str) -> None:
        self.legend[key] = (color, text)
        self._publish()

    # -- primitives --------------------------------------------------------------------
    def segment(
        self, name: str, a: ArrayLike, b: ArrayLike, radius: float, color: int, opacity: float = 1.0
    ) -> None:
        import meshcat.geometry as g

        a, b = np.asarray(a, float), np.asarray(b, float)
        length = float(np.linalg.norm(b - a))
        if length < 1e-9:
            return
        self.vis["world"][name].set_object(g.Cylinder(length, radius), _material(color, opacity))
        self.vis["world"][name].set_transform(_segment_transform(a, b))

    def sphere(self, name: str, centre: ArrayLike, radius: float, color: int, opacity: float = 1.0) -> None:
        import meshcat.geometry as g

        self.vis["world"][name].set_object(g.Sphere(radius), _material(color, opacity))
        self.vis["world"][name].set_transform(_at(centre))

    def box(self, name: str, T: np.ndarray, sizes: Sequence[float], color: int, opacity: float = 1.0) -> None:
        import meshcat.geometry as g

        self.vis["world"][name].set_object(g.Box(list(map(float, sizes))), _material(color, opacity))
        self.vis["world"][name].set_transform(np.asarray(T, float))

    def arrow(
        self,
        name: str,
        start: ArrayLike,
        vector: ArrayLike,
        color: int,
        radius: float = 0.003,
        opacity: float = 1.0,
    ) -> None:
        import meshcat.geometry as g

        start, vector = np.asarray(start, float), np.asarray(vector, float)
        length = float(np.linalg.norm(vector))
        if length < 1e-9:
            return
        head = min(0.3 * length, 6 * radius)
        tip = start + vector
        neck = tip - head * vector / length
        self.segment(f"{name}/shaft", start, neck, radius, color, opacity)
        self.vis["world"][f"{name}/head"].set_object(
            g.Cylinder(head, radiusTop=0.0, radiusBottom=2.5 * radius), _material(color, opacity)
        )
        self.vis["world"][f"{name}/head"].set_transform(_segment_transform(neck, tip))

    def polyline(self, name: str, points: np.ndarray, color: int, segments: bool = False) -> None:
        import meshcat.geometry as g

        pts = np.asarray(points, float).T.astype(np.float32)
        kind = g.LineSegments if segments else g.Line
        self.vis["world"][name].set_object(
            kind(g.PointsGeometry(pts), g.LineBasicMaterial(color=color, linewidth=2))
        )

    def node(self, name: str):
        return self.vis["world"][name]

    def look_at(self, centre: np.ndarray, distance: float, direction: np.ndarray = VIEW) -> None:
        """Aim the default camera at ``centre`` [m, world] from ``distance`` away, along
        ``direction`` (world axes, from the centre towards the camera)."""
        self.vis["world"].set_transform(_at(-np.asarray(centre, float)))
        d = distance * np.asarray(direction, float) / np.linalg.norm(direction)
        # the camera's own frame is y-up: world (x, y, z) is (x, z, −y) there
        camera = self.vis["/Cameras/default/rotated/<object>"]
        camera.set_property("position", [d[0], d[2], -d[1]])
        camera.set_property("fov", FOV)


def _material(color: int, opacity: float):
    import meshcat.geometry as g

    return g.MeshLambertMaterial(color=color, opacity=opacity, transparent=opacity < 1)


# -- the arm ----------------------------------------------------------------------------


@dataclass
class _Part:
    """One rigid piece of the drawn arm: constant geometry, pose ``T`` at a configuration."""

    name: str
    T: np.ndarray
    shape: str  # "cylinder" (length, radius), "sphere" (radius), "box" (sizes), "triad" (size)
    size: tuple
    color: int = GREY
    opacity: float = 1.0


def _scale(robot: Robot) -> float:
    """The arm's size for drawing [m]: its characteristic length (DH |a| + |d| + strokes)."""
    return max(0.05, robot.characteristic_length)


def _link_radius(robot: Robot) -> float:
    return 0.02 * _scale(robot)


AXIS_HALF_LENGTH = 0.12
"""Half length of a drawn joint axis, as a fraction of the arm's size."""
TARGET_SIZE, ITERATE_SIZE = 1.5, 0.8
"""Radii of the target ball (translucent: the tool point shows inside) and of the solver's
iterate dots, in link radii (the link radius is 2 % of the arm's size)."""


def _with(q: np.ndarray, k: int, value: float) -> np.ndarray:
    q = np.array(q, float)
    q[k] = value
    return q


def _parts(robot: Robot, q: ArrayLike) -> list[_Part]:
    """The arm at q as rigid parts: pedestal, joints, axes, links (a prismatic joint as a rail
    fixed to the link before it and a carriage that slides on it), and the tool frame; a part
    of no length (a base on the floor) is left out."""
    parts = _all_parts(robot, q)
    return [p for p in parts if not (p.shape == "cylinder" and p.size[0] < 1e-9)]


def _all_parts(robot: Robot, q: ArrayLike) -> list[_Part]:
    """Every part of :func:`_parts`, those of no length included."""
    q = np.asarray(q, float)
    frames = robot.frames(q)
    origins = [f[:3, 3] for f in frames]
    scale, radius = _scale(robot), _link_radius(robot)
    half = AXIS_HALF_LENGTH * scale
    base = origins[0]
    parts = [
        _Part(
            "pedestal",
            _segment_transform(base * [1, 1, 0], base),
            "cylinder",
            (abs(base[2]), 1.6 * radius),
            DARK,
        )
    ]
    for k in range(robot.dof):
        a, b = origins[k], origins[k + 1]
        z = frames[k][:3, 2]
        parts.append(_Part(f"joint{k + 1}", _at(a), "sphere", (1.5 * radius,), DARK))
        parts.append(
            _Part(
                f"axis{k + 1}",
                _segment_transform(a - z * half, a + z * half),
                "cylinder",
                (2 * half, 0.35 * radius),
                YELLOW,
            )
        )
        if robot.description.joints[k].revolute:
            if np.linalg.norm(b - a) > 1e-9:
                parts.append(
                    _Part(
                        f"link{k + 1}",
                        _segment_transform(a, b),
                        "cylinder",
                        (float(np.linalg.norm(b - a)), radius),
                        GREY,
                    )
                )
            continue
        parts += _slider(robot, q, k, radius)
    parts.append(_Part("tool", frames[-1], "triad", (0.12 * scale,)))
    return parts


def _slider(robot: Robot, q: np.ndarray, k: int, radius: float) -> list[_Part]:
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
        _Part(
            f"rail{k + 1}",
            _segment_transform(start, end),
            "cylinder",
            (float(np.linalg.norm(end - start)), 1.7 * radius),
            RAIL,
            0.55,
        )
    ]
    if np.linalg.norm(start - fixed) > 1e-9:
        parts.append(
            _Part(
                f"bracket{k + 1}",
                _segment_transform(fixed, start),
                "cylinder",
                (float(np.linalg.norm(start - fixed)), radius),
                GREY,
            )
        )
    T = np.eye(4)
    T[:3, :3] = _align_y(u)
    T[:3, 3] = moving
    parts.append(_Part(f"carriage{k + 1}", T, "box", (3.2 * radius, 5 * radius, 3.2 * radius), CARRIAGE))
    return parts


def draw_robot(scene: Scene, robot: Robot, q: ArrayLike, prefix: str = "robot", opacity: float = 1.0) -> None:
    """Draw the arm at ``q`` under ``prefix`` (see :func:`_parts`); :func:`set_configuration`
    moves it afterwards. ``opacity`` < 1 draws a ghost (a start configuration)."""
    import meshcat.geometry as g

    scene.arms[prefix] = np.array(q, float)
    for part in _parts(robot, q):
        if opacity < 1:
            if part.shape == "triad":
                continue
            part.opacity = min(part.opacity, opacity)
        node = scene.node(f"{prefix}/{part.name}")
        if part.shape == "cylinder":
            node.set_object(g.Cylinder(part.size[0], part.size[1]), _material(part.color, part.opacity))
        elif part.shape == "sphere":
            node.set_object(g.Sphere(part.size[0]), _material(part.color, part.opacity))
        elif part.shape == "box":
            node.set_object(g.Box(list(part.size)), _material(part.color, part.opacity))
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
    for part in _parts(robot, q):
        scene.node(f"{prefix}/{part.name}").set_transform(part.T)


def _ground(scene: Scene, robot: Robot, points: np.ndarray) -> np.ndarray:
    """Base plate under the arm's base, a grid at the arm's scale, a scale bar (a round length
    near a fifth of the arm's size) and the world axes at the origin, at z = 0 (or under the
    lowest point drawn). Returns points that the camera should see (the bar, the plate's edge,
    the axes)."""
    import meshcat.geometry as g

    base = robot.frames((robot.lower + robot.upper) / 2)[0][:3, 3]
    floor = min(0.0, float(points[:, 2].min()) - 0.01 * _scale(robot))
    bar = step = scale_bar_length(robot)  # the grid's squares are the bar's length too
    lo = np.floor((points[:, :2].min(axis=0) - step) / step) * step
    hi = np.ceil((points[:, :2].max(axis=0) + step) / step) * step
    lines = []
    for x in np.arange(lo[0], hi[0] + step / 2, step):
        lines += [[x, lo[1], floor], [x, hi[1], floor]]
    for y in np.arange(lo[1], hi[1] + step / 2, step):
        lines += [[lo[0], y, floor], [hi[0], y, floor]]
    scene.polyline("ground/grid", np.array(lines), GRID, segments=True)
    plate = 0.2 * _scale(robot)
    T = np.eye(4)
    T[:3, :3] = _align_y(np.array([0.0, 0, 1]))
    T[:3, 3] = [base[0], base[1], floor - 0.002]
    scene.node("ground/plate").set_object(g.Cylinder(0.004, plate), _material(PLATE, 1.0))
    scene.node("ground/plate").set_transform(T)
    thick = 0.05 * bar
    corner = np.array([base[0] + 1.1 * plate, base[1] - 1.1 * plate, floor + thick / 2])
    scene.box("ground/scale_bar", _at(corner + [bar / 2, 0, 0]), [bar, thick, thick], 0x000000)
    for end in (0, bar):
        scene.box(
            f"ground/scale_tick{int(end > 0)}",
            _at(corner + [end, 0, thick]),
            [thick / 2, thick, 3 * thick],
            0x000000,
        )
    origin = np.array([0.0, 0.0, floor + 0.004])  # on the plate
    arrow = 1.6 * plate  # out beyond the plate's edge
    for name, axis, color in zip("xyz", np.eye(3), (RED, GREEN, BLUE)):
        scene.arrow(f"ground/world_axis_{name}", origin, arrow * axis, color, 0.3 * _link_radius(robot))
    scene.add_legend(
        "ground",
        0x000000,
        f"black bar and grid squares {_length_text(bar)}; world axes x/y/z "
        "red/green/blue arrows from the origin; plate under the base",
    )
    rim = [
        base * [1, 1, 0] + [plate * np.cos(a), plate * np.sin(a), floor] for a in np.linspace(0, 2 * np.pi, 9)
    ]
    edges = [corner, corner + [bar, 0, 0], *rim]
    return np.array(edges + [origin + arrow * axis for axis in np.eye(3)])


def scale_bar_length(robot: Robot) -> float:
    """The scale bar's length [m]: a round length near a fifth of the arm's size."""
    return round_below(_scale(robot) / 5)


def _frame_camera(scene: Scene, points: np.ndarray, direction: ArrayLike = VIEW, aspect: float = 1.0) -> None:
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


def _view_direction(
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


def _links(robot: Robot, q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The arm's links at q, as segments between consecutive frame origins."""
    origins = [f[:3, 3] for f in robot.frames(q)]
    return list(zip(origins[:-1], origins[1:]))


def _part_points(part: _Part) -> list[np.ndarray]:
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


def _arm_points(robot: Robot, qs: Iterable[np.ndarray]) -> list[np.ndarray]:
    """The outside of the arm drawn at each configuration of ``qs``: its links, joints, axes and
    tool frame."""
    return [p for q in qs for part in _parts(robot, q) for p in _part_points(part)]


def robot_scene(robot: Robot, q: ArrayLike, title: str | None = None) -> Scene:
    """A scene with the arm at ``q`` (ground, grid, scale bar), the camera framing it."""
    q = robot._q(q)
    scene = Scene(title or f"{robot.name} at q = {np.array2string(q, precision=3)}")
    draw_robot(scene, robot, q)
    points = np.array(_arm_points(robot, [q, robot.lower, robot.upper]))
    seen = _ground(scene, robot, points)
    _frame_camera(scene, np.vstack([_arm_points(robot, [q]), seen]), _view_direction([], _links(robot, q)))
    return scene


def show(robot: Robot, q: ArrayLike | None = None) -> Scene:
    """The arm at ``q`` (default: mid-range) in a live scene: open ``scene.url()`` in a browser,
    or leave the scene as a notebook cell's last value to see it inline. ``scene.close()`` ends
    its server (it ends with the process anyway)."""
    return robot_scene(robot, (robot.lower + robot.upper) / 2 if q is None else q)


def _animate(scene: Scene, robot: Robot, qs: np.ndarray, fps: int = 30) -> None:
    """Animate the arm along the joint-space path ``qs`` (one frame per row), played once, then
    held at its end; the page's replay button plays it again."""
    from meshcat.animation import Animation

    anim = Animation(default_framerate=fps)
    for k, q in enumerate(qs):
        with anim.at_frame(scene.vis, k) as frame:
            for part in _parts(robot, q):
                frame[f"world/robot/{part.name}"].set_transform(part.T)
    scene.vis.set_animation(anim, play=True, repetitions=1)
    scene.animated = True
    scene._publish()  # the live page's replay button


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
    return tool + side * 0.08 * _scale(robot) * across / np.linalg.norm(across)


def _lost_directions(scene: Scene, robot: Robot, q: np.ndarray, name: str, extra: list) -> None:
    """At a singular q: its lost directions as magenta double arrows beside the tool point."""
    rep = singularity(robot, q)
    if not rep.singular:
        return
    length = 0.3 * _scale(robot)
    p = robot.position(q)
    for k, u in enumerate(rep.lost_directions):
        start = _offset_start(robot, q, u, side=-1.0)
        radius = 0.45 * _link_radius(robot)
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
    scale = 0.3 * _scale(robot) / biggest
    for name, f, color, text in pairs:
        start = _offset_start(robot, q, f, side=1.0)
        achieved = name in ("achieved", "produced")  # thin and solid, inside the desired one
        radius = (0.3 if achieved else 0.55) * _link_radius(robot)
        scene.arrow(
            f"forces/{name}", start, scale * f, color, radius=radius, opacity=1.0 if achieved else 0.45
        )
        tool = robot.position(q)
        if np.linalg.norm(start - tool) > 1e-9:
            scene.segment(f"forces/{name}_tie", tool, start, 0.15 * _link_radius(robot), color)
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
        from .haptics_draw import draw_haptic_scene  # matplotlib-free, but loads the haptics on use

        extra += draw_haptic_scene(scene, series)
    _lost_directions(scene, robot, q, "final" if moving else "shown", extra)
    points = np.array(_arm_points(robot, [qs[0], q]) + extra)
    seen = _ground(scene, robot, np.vstack([points, _arm_points(robot, [robot.lower, robot.upper])]))
    segments = _links(robot, q)
    if "target" in series and len(series["target"]) > 1:
        path = np.asarray(series["target"])[:: max(1, len(series["target"]) // 100)]
        segments += list(zip(path[:-1], path[1:]))
    _frame_camera(scene, np.vstack([points, seen]), _view_direction(normals, segments))
    return scene


def _draw_targets(scene: Scene, robot: Robot, series: dict, extra: list) -> None:
    """The target point (a translucent red ball) and, for a circle, its path."""
    if "target" not in series:
        return
    targets = np.asarray(series["target"])
    if len(targets) > 1:
        scene.polyline("target/path", targets, RED)
    scene.sphere("target/point", targets[-1], TARGET_SIZE * _link_radius(robot), RED, opacity=0.6)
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
            scene.sphere(f"iterates/{k}", robot.position(x), ITERATE_SIZE * _link_radius(robot), BLUE)
        text = f"the tool's path through the solver's {len(qs)} iterates (dots), joints interpolated between"
    scene.add_legend("path", BLUE, text)
    _animate(scene, robot, _resample(qs, 90) if kind == "ik_qp" else _every(qs, 150))


def _plane_box(
    scene: Scene, name: str, point: ArrayLike, normal: ArrayLike, side: float, color: int, opacity: float
) -> None:
    """A thin square of side ``side`` [m] centred at ``point`` in the plane of ``normal``."""
    T = np.eye(4)
    T[:3, :3] = _align_y(np.asarray(normal, float)) @ np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
    T[:3, 3] = point
    scene.box(name, T, [side, side, 0.002], color, opacity=opacity)


def _draw_wall(scene: Scene, robot: Robot, q: np.ndarray, series: dict, extra: list, normals: list) -> None:
    """A force servo's virtual wall and its desired and produced forces."""
    if "wall_point" not in series:
        return
    normals.append(np.asarray(series["wall_normal"], float))
    side = 0.4 * _scale(robot)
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
        side = 0.4 * _scale(robot)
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


def chromium() -> str | None:
    """Path of a Chromium binary (Debian's ``chromium``), or None."""
    import shutil

    return shutil.which("chromium") or shutil.which("chromium-browser")


def screenshot(
    html: str | Path | Scene,
    png: str | Path,
    width: int = 1200,
    height: int = 900,
    timeout: float = 40.0,
    attempts: int = 3,
):
    """Render a static scene page in headless Chromium (software WebGL) and save a PNG.

    ``html`` is a page's path, a live page's URL (``scene.url()``), or a :class:`Scene` (its
    :meth:`Scene.page` for a screenshot: the motion at its end, the buttons hidden).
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
        "--hide-scrollbars",
        f"--window-size={width},{height}",
        f"--screenshot={Path(png).resolve()}",
    ]

    def render(page: Path | str, profile: str) -> None:
        address = page if isinstance(page, str) else page.resolve().as_uri()
        command = [binary, *flags, f"--user-data-dir={profile}", address]
        subprocess.run(command, check=True, capture_output=True, timeout=timeout)

    with tempfile.TemporaryDirectory() as tmp:
        page: Path | str
        if isinstance(html, Scene):
            page = Path(tmp) / "scene.html"
            page.write_text(html.page(screenshot=True))
        elif isinstance(html, str) and html.startswith(("http://", "https://")):
            page = html
        else:
            page = Path(html)
        for attempt in range(max(attempts, 1)):
            # Chromium's helper processes may still write into the profile as the run ends:
            # its removal must not turn a finished screenshot into an error
            with tempfile.TemporaryDirectory(ignore_cleanup_errors=True) as profile:
                try:
                    render(page, profile)
                    return Path(png)
                except subprocess.SubprocessError:
                    if attempt >= attempts - 1:
                        raise
    return Path(png)
