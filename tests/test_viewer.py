"""The meshcat scene, rendered in a real browser (headless Chromium), shows the arm and what the
problem says; scenes of any robot; the page's legend and replay button."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest

import toolkit
from toolkit.problem import load_problem, run_problem
from toolkit.viz.problem_scenes import problem_scene
from toolkit.viz.robot_drawing import robot_scene, set_configuration
from toolkit.viz.scene import MAGENTA, Scene
from toolkit.viz.screenshot import chromium, screenshot

pytestmark = pytest.mark.slow  # subprocesses, browsers, compiles or long runs

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = chromium()

if CHROMIUM is None and os.environ.get("CI"):
    raise RuntimeError("chromium is missing: .ci/run installs it (apt-get install -y chromium)")
needs_chromium = pytest.mark.skipif(
    CHROMIUM is None, reason="chromium not installed (apt-get install -y chromium)"
)


def shot(html, png: Path) -> np.ndarray:
    return mpimg.imread(screenshot(html, png))[..., :3]


def colour_pixels(image: np.ndarray, rgb: int, tol: float = 0.12) -> int:
    """Pixels near a colour (shading darkens it: compare the hue, scaled to the brightest channel)."""
    target = np.array([(rgb >> 16) & 255, (rgb >> 8) & 255, rgb & 255]) / 255
    scaled = image / np.maximum(image.max(axis=2, keepdims=True), 1e-6)
    return int((np.abs(scaled - target / target.max()).max(axis=2) < tol).sum())


@needs_chromium
@pytest.mark.parametrize("problem", ["phantom_singular_start_ik", "rrpr_7_singularity_d3_zero"])
def test_static_page_shows_the_arm(tmp_path, problem):
    page = tmp_path / f"{problem}.html"
    result = subprocess.run(
        [sys.executable, "-m", "toolkit", "view", f"problems/{problem}.yaml", "--html", str(page)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    text = page.read_text()
    assert page.stat().st_size > 100_000 and "http" not in text[:200]
    assert 'id="toolkit-overlay"' in text and "lost direction" in text
    with Scene() as empty:
        blank = shot(empty, tmp_path / "empty.png")
    scene = shot(page, tmp_path / "scene.png")
    assert scene.shape == blank.shape == (900, 1200, 3)
    differ = np.abs(scene - blank).max(axis=2) > 0.1
    assert differ.sum() > 2000, f"only {differ.sum()} pixels differ from an empty scene"
    middle = differ[200:700, 300:900]  # the arm sits in the middle of the view
    assert middle.sum() > 1000
    assert colour_pixels(scene, MAGENTA) > 300, "the lost direction (magenta) is visible"


@needs_chromium
def test_pages_hide_the_control_bar_and_show_the_legend_live_too(tmp_path):
    result = run_problem(load_problem(ROOT / "problems" / "phantom_singular_start_ik.yaml"))
    with problem_scene(result) as scene:
        assert scene.animated and "replay" in scene.page()
        image = shot(scene, tmp_path / "scene.png")
        page = tmp_path / "page.html"
        page.write_text(scene.page())
        static = shot(page, tmp_path / "static.png")
        live = shot(scene.url(), tmp_path / "live.png")  # the live page gets its legend over the websocket
    bar = lambda im: (im[:20, 950:].max(axis=2) < 0.15).mean()  # noqa: E731  meshcat's black "Open Controls"
    assert bar(static) < 0.05 and bar(image) < 0.05 and bar(live) < 0.05
    text = lambda im: int((im[15:170, 15:580].max(axis=2) < 0.3).sum())  # noqa: E731  the legend's dark text
    assert text(live) > 1000 and abs(text(live) - text(static)) < 0.2 * text(static), (
        text(live),
        text(static),
    )


def test_a_robot_scene_by_name_and_q(tmp_path):
    page = tmp_path / "rrpr.html"
    command = [
        sys.executable,
        "-m",
        "toolkit",
        "view",
        "rrpr",
        "--q",
        "0.3",
        "0.9",
        "0.2",
        "0",
        "--html",
        page,
    ]
    result = subprocess.run(
        [str(c) for c in command], capture_output=True, text=True, cwd=tmp_path, timeout=120
    )
    assert result.returncode == 0, result.stderr
    assert "carriage" in page.read_text() and "black bar and grid squares 10 cm" in page.read_text()
    bad = subprocess.run(
        [sys.executable, "-m", "toolkit", "view", "rrpr", "--q", "0", "0"], capture_output=True, text=True
    )
    assert bad.returncode == 2 and bad.stderr == "toolkit: error: --q: expected 4 values, got 2\n"
    bad = subprocess.run(
        [sys.executable, "-m", "toolkit", "view", "problems/phantom_4_statics.yaml", "--q", "0", "0", "0"],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert bad.returncode == 2 and "--q" in bad.stderr and bad.stderr.count("\n") == 1


def test_show_is_live_on_loopback_and_closes(phantom):
    scene = toolkit.show(phantom, [0.0, 0.5, 0.5])
    try:
        assert scene.url().startswith("http://127.0.0.1:")
        assert "<iframe" in scene._repr_html_() and scene.url() in scene._repr_html_()
        assert repr(scene) == f"Scene({scene.title!r}, url={scene.url()!r})"  # in a REPL: where to look
        set_configuration(scene, phantom, [0.2, 0.6, 0.4])
    finally:
        scene.close()
    assert scene.server.process.poll() is not None


def _drawn_points(state) -> np.ndarray:
    """Both ends of every cylinder and the centre of every sphere drawn for the arm, in meshcat's
    coordinates (the world node's shift applied)."""
    shift = state.transforms["/meshcat/world"]
    points = []
    for path, obj in state.objects.items():
        if not path.startswith("/meshcat/world/robot/"):
            continue
        geometry, T = obj["geometries"][0], shift @ state.pose(path)
        ends = [[0, s * geometry.get("height", 0) / 2, 0, 1] for s in (-1, 1)]
        points += [(T @ e)[:3] for e in ends]
    return np.array(points)


def _inside_the_view(state, points: np.ndarray, aspect: float) -> np.ndarray:
    """Which points the default camera sees in a window ``aspect`` times as wide as tall."""
    camera = "/Cameras/default/rotated/<object>"
    x, y, z = state.properties[camera, "position"]  # the camera's frame is y-up
    eye = np.array([x, -z, y])
    tan = np.tan(np.radians(state.properties[camera, "fov"] / 2))
    forward = -eye / np.linalg.norm(eye)  # it looks at meshcat's origin
    right = np.cross(forward, [0.0, 0, 1])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    v = points - eye
    depth = v @ forward
    return (depth > 0) & (np.abs(v @ right) <= tan * aspect * depth) & (np.abs(v @ up) <= tan * depth)


def test_the_scene_frames_any_arm_with_a_bar_and_axes_at_its_scale(phantom, rrpr):
    for robot in (phantom, rrpr, toolkit.load_robot("puma560"), toolkit.load_robot("omni")):
        size = robot.characteristic_length
        with robot_scene(robot, (robot.lower + robot.upper) / 2) as scene:
            state = scene.state()
            bar = state.objects["/meshcat/world/ground/scale_bar"]["geometries"][0]["width"]
            mantissa = bar / 10 ** np.floor(np.log10(bar))
            assert size / 10 < bar <= size / 5 and np.isclose(mantissa, [1, 2, 5]).any(), (robot.name, bar)
            length = f"{100 * bar:g} cm" if bar < 1 else f"{bar:g} m"
            assert f"black bar and grid squares {length}" in scene.legend_text()
            for axis in "xyz":
                assert f"/meshcat/world/ground/world_axis_{axis}/shaft" in state.objects
            points = _drawn_points(state)
            assert len(points) > 4 * robot.dof
            assert _inside_the_view(state, points, aspect=1.0).all(), f"{robot.name}: a part is out of view"


def _same_state(a, b) -> bool:
    return (
        a.objects == b.objects
        and a.properties == b.properties
        and a.transforms.keys() == b.transforms.keys()
        and all(np.array_equal(a.transforms[k], b.transforms[k]) for k in a.transforms)
        and a.tracks.keys() == b.tracks.keys()
        and all(np.array_equal(x, y) for k in a.tracks for x, y in zip(a.tracks[k], b.tracks[k]))
    )


def test_a_problem_scene_is_the_same_alone_or_after_any_other(bundled_results):
    """One scene reused for every problem (as the report does) draws each as a new scene does:
    clear() leaves what a new scene holds, whatever was drawn before (animations included), and
    drawing in the sheet's order or in reverse (each problem after other ones) gives the same."""
    with Scene() as fresh:
        empty = fresh.state()
        by_name = {Path(r.problem.file).stem: r for r in bundled_results}
        problem_scene(by_name["phantom_4_free_force"], scene=fresh)
        alone = fresh.state()
    forward = {}
    with Scene() as reused:
        for result in bundled_results:
            problem_scene(result, scene=reused)
            forward[result.problem.file] = reused.state()
            reused.clear()
            assert _same_state(reused.state(), empty), f"clear() after {result.problem.file} left things"
        with Scene() as other:  # the case: a tracking problem's animation, then Q4
            problem_scene(by_name["phantom_tracking_circle_interior"], scene=other)
            problem_scene(by_name["phantom_4_free_force"], scene=other)
            assert not other.state().tracks and _same_state(other.state(), alone)
        for result in reversed(bundled_results):
            problem_scene(result, scene=reused)
            assert _same_state(reused.state(), forward[result.problem.file]), result.problem.file


def _file_q(problem) -> np.ndarray | None:
    """The configuration a problem file gives (its last configuration's q, else inputs.q), read
    from the YAML and evaluated with sympy over the robot's parameters; None if it gives none."""
    import sympy as sp
    import yaml

    raw = yaml.safe_load(Path(problem.file).read_text())
    runs = [{**raw.get("inputs", {}), **c} for c in raw.get("configurations", [])] or [raw.get("inputs", {})]
    q = runs[-1].get("q")
    if not isinstance(q, list):
        return None
    names = {n: sp.Float(v) for n, v in problem.robot.params.items()}
    return np.array([float(sp.sympify(str(v), locals=names).subs(names)) for v in q])


def _check_arm(state, robot, prefix: str, q: np.ndarray, where: str) -> None:
    """The drawn joints (spheres on the axes), their axes (yellow cylinders) and, for the solid
    arm, the tool frame, against Pinocchio's forward kinematics at q (1e-9 m)."""
    import pinocchio as pin

    model = robot.pinocchio()
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    for k in range(robot.dof):
        joint = state.pose(f"/meshcat/world/{prefix}/joint{k + 1}")
        placed = data.oMi[model.parents[k + 1]] * model.jointPlacements[k + 1]  # before its own motion
        np.testing.assert_allclose(joint[:3, 3], placed.translation, atol=1e-9, err_msg=f"{where}: {k + 1}")
        column = pin.getJointJacobian(model, data, k + 1, pin.ReferenceFrame.WORLD)[
            :, model.joints[k + 1].idx_v
        ]
        axis = column[3:] if robot.description.joints[k].revolute else column[:3]
        drawn = state.pose(f"/meshcat/world/{prefix}/axis{k + 1}")  # a cylinder along its y
        assert np.linalg.norm(np.cross(drawn[:3, 1], axis)) < 1e-9, f"{where}: axis {k + 1}"
        np.testing.assert_allclose(drawn[:3, 3], joint[:3, 3], atol=1e-9, err_msg=where)
    if prefix == "robot":
        tool = data.oMf[model.getFrameId("tool")].homogeneous
        np.testing.assert_allclose(state.pose("/meshcat/world/robot/tool"), tool, atol=1e-9, err_msg=where)


def test_every_problem_scene_draws_the_model_at_the_problem_configuration(bundled_results):
    """For each bundled problem: the arm drawn at the configuration the file gives, its joints,
    axes and tool frame where Pinocchio puts them, ghosts too; an animation only on the arm's
    own parts, ending where the arm is drawn (what a student sees once the motion has played);
    the camera sees the arm's links at 75 % of their length or more (the stretched PHANTOM of Q3
    seen from the default view was 56 %: it looked steep)."""
    with Scene() as scene:
        for result in bundled_results:
            problem, where = result.problem, Path(result.problem.file).name
            problem_scene(result, scene=scene)
            state = scene.state()
            given = _file_q(problem)
            if given is not None and problem.kind == "ik_closed_form":  # q makes the target: a solution
                assert any(np.allclose(q, given, atol=1e-9) for q in scene.arms.values()), where
            elif given is not None:
                np.testing.assert_allclose(scene.arms["robot"], given, atol=1e-12, err_msg=where)
            for prefix, q in scene.arms.items():
                _check_arm(state, problem.robot, prefix, q, where)
            stray = [
                p
                for p in state.animated_paths
                if not (p.startswith("/meshcat/world/robot/") and p in state.objects)
            ]
            assert not stray, f"{where}: animated but not drawn: {stray}"
            assert bool(state.tracks) == scene.animated, where
            x, y, z = state.properties["/Cameras/default/rotated/<object>", "position"]  # y-up
            view = np.array([x, -z, y]) / np.linalg.norm([x, y, z])
            links = np.diff([f[:3, 3] for f in problem.robot.frames(scene.arms["robot"])], axis=0)
            seen = np.linalg.norm(links - np.outer(links @ view, view), axis=1).sum()
            assert seen >= 0.75 * np.linalg.norm(links, axis=1).sum(), f"{where}: the arm seen end-on"
            for path in state.animated_paths:
                np.testing.assert_allclose(
                    state.pose(path, end=True), state.pose(path), atol=1e-9, err_msg=where
                )
