"""meshcat scenes: a :class:`Scene` (its own server, a legend, drawing primitives) and its pages.

A scene is live in the browser (``scene.url()``, or inline in a notebook) or a self-contained
page (``scene.page()``, or :meth:`Scene.linked_page` for a folder of pages sharing one copy of
meshcat's script); both show the legend over the scene and, when animated, a replay button
(meshcat's own controls behind a button). ``scene.state()`` reads back what it draws
(:mod:`toolkit.viz.scene_state`). The colours every drawing uses are named here: links grey,
joint axes yellow, target red, desired force red, achieved force green, lost direction magenta,
the tool's path blue, tool frame and world axes x/y/z red/green/blue.
"""

from __future__ import annotations

import base64
import contextlib
import html as html_module
import io
import zlib
from collections.abc import Sequence
from importlib import resources

import numpy as np
from numpy.typing import ArrayLike

from .meshcat_server import start
from .scene_math import segment_transform
from .scene_state import command_bytes, read_page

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


def translation(point: ArrayLike) -> np.ndarray:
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


def length_text(length: float) -> str:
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

        import meshcat  # noqa: PLC0415 - meshcat on use

        self.server = start()  # on 127.0.0.1 only; ends with this process
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL on connecting
            self.vis = meshcat.Visualizer(zmq_url=self.server.zmq_url)
        self.clear(title)

    def clear(self, title: str = "") -> None:
        """Empty the scene: every object, transform, property and the animation, on the server and
        in a browser showing it live (to draw another scene without starting another server)."""
        from meshcat.animation import Animation  # noqa: PLC0415 - meshcat on use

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
        self.publish()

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

    def publish(self) -> None:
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
        self.publish()

    # -- primitives --------------------------------------------------------------------
    def segment(
        self, name: str, a: ArrayLike, b: ArrayLike, radius: float, color: int, opacity: float = 1.0
    ) -> None:
        import meshcat.geometry as g  # noqa: PLC0415 - meshcat on use

        a, b = np.asarray(a, float), np.asarray(b, float)
        length = float(np.linalg.norm(b - a))
        if length < 1e-9:
            return
        self.vis["world"][name].set_object(g.Cylinder(length, radius), lambert_material(color, opacity))
        self.vis["world"][name].set_transform(segment_transform(a, b))

    def sphere(self, name: str, centre: ArrayLike, radius: float, color: int, opacity: float = 1.0) -> None:
        import meshcat.geometry as g  # noqa: PLC0415 - meshcat on use

        self.vis["world"][name].set_object(g.Sphere(radius), lambert_material(color, opacity))
        self.vis["world"][name].set_transform(translation(centre))

    def box(self, name: str, T: np.ndarray, sizes: Sequence[float], color: int, opacity: float = 1.0) -> None:
        import meshcat.geometry as g  # noqa: PLC0415 - meshcat on use

        self.vis["world"][name].set_object(g.Box(list(map(float, sizes))), lambert_material(color, opacity))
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
        import meshcat.geometry as g  # noqa: PLC0415 - meshcat on use

        start, vector = np.asarray(start, float), np.asarray(vector, float)
        length = float(np.linalg.norm(vector))
        if length < 1e-9:
            return
        head = min(0.3 * length, 6 * radius)
        tip = start + vector
        neck = tip - head * vector / length
        self.segment(f"{name}/shaft", start, neck, radius, color, opacity)
        self.vis["world"][f"{name}/head"].set_object(
            g.Cylinder(head, radiusTop=0.0, radiusBottom=2.5 * radius), lambert_material(color, opacity)
        )
        self.vis["world"][f"{name}/head"].set_transform(segment_transform(neck, tip))

    def polyline(self, name: str, points: np.ndarray, color: int, segments: bool = False) -> None:
        import meshcat.geometry as g  # noqa: PLC0415 - meshcat on use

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
        self.vis["world"].set_transform(translation(-np.asarray(centre, float)))
        d = distance * np.asarray(direction, float) / np.linalg.norm(direction)
        # the camera's own frame is y-up: world (x, y, z) is (x, z, −y) there
        camera = self.vis["/Cameras/default/rotated/<object>"]
        camera.set_property("position", [d[0], d[2], -d[1]])
        camera.set_property("fov", FOV)


def lambert_material(color: int, opacity: float):
    import meshcat.geometry as g  # noqa: PLC0415 - meshcat on use

    return g.MeshLambertMaterial(color=color, opacity=opacity, transparent=opacity < 1)
