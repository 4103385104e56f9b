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
from toolkit.viewer import MAGENTA, Scene, chromium, problem_scene, robot_scene, screenshot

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
def test_screenshot_hides_the_control_bar_and_ends_the_motion(tmp_path):
    result = run_problem(load_problem(ROOT / "problems" / "phantom_singular_start_ik.yaml"))
    with problem_scene(result) as scene:
        assert scene.animated and "replay" in scene.page()
        image = shot(scene, tmp_path / "scene.png")
        page = tmp_path / "page.html"
        page.write_text(scene.page())
        raw = shot(page, tmp_path / "raw.png")
    bar = lambda im: (im[:20, 950:].max(axis=2) < 0.15).mean()  # noqa: E731  meshcat's black "Open Controls"
    assert bar(raw) > 0.5 and bar(image) < 0.05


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
    assert "carriage" in page.read_text() and "5 cm" in page.read_text()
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
        assert "<iframe" in scene._repr_html_() and "127.0.0.1" in scene._repr_html_()
        toolkit.viewer.set_configuration(scene, phantom, [0.2, 0.6, 0.4])
    finally:
        scene.close()
    assert scene.server.process.poll() is not None


def test_the_scene_fits_the_arm_and_sizes_the_grid(phantom, rrpr):
    for robot in (phantom, rrpr, toolkit.load_robot("puma560")):
        with robot_scene(robot, (robot.lower + robot.upper) / 2) as scene:
            assert "grid squares" in scene.legend_text() and "black bar 5 cm" in scene.legend_text()
    assert toolkit.viewer.nice_step(0.034) == 0.05 and toolkit.viewer.nice_step(0.3) == 0.5
