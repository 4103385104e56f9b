"""The meshcat scene, rendered in a real browser (headless Chromium), shows the arm."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest

from toolkit.viewer import Scene, chromium, screenshot

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = chromium()

if CHROMIUM is None and os.environ.get("CI"):
    raise RuntimeError("chromium is missing: .ci/run installs it (apt-get install -y chromium)")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None, reason="chromium not installed (apt-get install -y chromium)"
)


def shot(html: Path, png: Path) -> np.ndarray:
    return mpimg.imread(screenshot(html, png))[..., :3]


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
    assert page.stat().st_size > 100_000 and "http" not in page.read_text()[:200]
    empty = tmp_path / "empty.html"
    empty.write_text(Scene().static_html())
    scene = shot(page, tmp_path / "scene.png")
    blank = shot(empty, tmp_path / "empty.png")
    assert scene.shape == blank.shape == (900, 1200, 3)
    differ = np.abs(scene - blank).max(axis=2) > 0.1
    assert differ.sum() > 2000, f"only {differ.sum()} pixels differ from an empty scene"
    # the arm is grey-to-dark and sits in the middle of the view
    middle = differ[200:700, 300:900]
    assert middle.sum() > 1000
