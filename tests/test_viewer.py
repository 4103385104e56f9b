"""The meshcat scene, rendered in a real browser (headless Chromium), shows the arm."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest

from toolkit.viewer import Scene

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

if CHROMIUM is None and os.environ.get("CI"):
    raise RuntimeError("chromium is missing: .ci/run installs it (apt-get install -y chromium)")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None, reason="chromium not installed (apt-get install -y chromium)"
)


def screenshot(html: Path, png: Path, profile: Path) -> np.ndarray:
    subprocess.run(
        [
            CHROMIUM,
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
            f"--user-data-dir={profile}",
            "--window-size=1200,900",
            f"--screenshot={png}",
            html.resolve().as_uri(),
        ],
        check=True,
        capture_output=True,
        timeout=120,
    )
    return mpimg.imread(png)[..., :3]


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
    shot = screenshot(page, tmp_path / "scene.png", tmp_path / "profile1")
    blank = screenshot(empty, tmp_path / "empty.png", tmp_path / "profile2")
    assert shot.shape == blank.shape == (900, 1200, 3)
    differ = np.abs(shot - blank).max(axis=2) > 0.1
    assert differ.sum() > 2000, f"only {differ.sum()} pixels differ from an empty scene"
    # the arm is grey-to-dark and sits in the middle of the view
    middle = differ[200:700, 300:900]
    assert middle.sum() > 1000
