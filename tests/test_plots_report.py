"""Plots are drawn (not blank) and the report answers every bundled problem."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image as mpimg
import numpy as np

from toolkit import plots
from toolkit.problem import load_problem, problem_files, run_problem
from toolkit.report import write_report

ROOT = Path(__file__).resolve().parent.parent


def _not_blank(png: Path) -> bool:
    image = mpimg.imread(png)[..., :3]
    return png.stat().st_size > 10_000 and float(np.std(image)) > 0.02


def test_each_kind_of_plot(tmp_path):
    for name in (
        "phantom_workspace",
        "rrpr_5_unreachable_ball",
        "phantom_tracking_circle_boundary",
        "phantom_6_force_servo",
    ):
        result = run_problem(load_problem(ROOT / "problems" / f"{name}.yaml"))
        (png,) = plots.for_result(result, tmp_path)
        assert _not_blank(png), png
    from toolkit import load_robot

    for robot in ("phantom", "rrpr"):
        assert _not_blank(plots.sigma_map(load_robot(robot), tmp_path / f"{robot}_sigma.png", resolution=40))


def test_report_lists_every_problem(tmp_path):
    index, passed, total = write_report(ROOT / "problems", tmp_path / "report", screenshots=False)
    assert index.name == "index.html"
    assert passed == total == len(problem_files(ROOT / "problems"))
    text = (tmp_path / "report" / "index.md").read_text()
    assert text.count("✅ passed") == total
    figures = tmp_path / "report" / "figures"
    for figure in figures.glob("*.png"):
        assert f"figures/{figure.name}" in text
    assert len(list(figures.glob("*.png"))) >= 6
    assert len(list(figures.glob("*_scene.html"))) == total, "a scene for every problem"
    page = index.read_text()
    assert page.count('src="data:image/png;base64,') == len(list(figures.glob("*.png")))
    assert 'src="figures/' not in page and page.count('href="figures/') >= total
    for scene in figures.glob("*_scene.html"):
        assert f'href="figures/{scene.name}"' in page


def test_report_screenshots_its_scenes(tmp_path):
    from toolkit.viewer import chromium

    if chromium() is None:
        import pytest

        pytest.skip("chromium not installed")
    problems = tmp_path / "problems"
    problems.mkdir()
    for name in ("phantom_4_free_force", "rrpr_7_singularity_d3_zero"):
        (problems / f"{name}.yaml").write_text((ROOT / "problems" / f"{name}.yaml").read_text())
    index, passed, total = write_report(problems, tmp_path / "report")
    shots = sorted((tmp_path / "report" / "figures").glob("*_scene.png"))
    assert passed == total == 2 and len(shots) == 2 and all(_not_blank(s) for s in shots)
    assert index.read_text().count('src="data:image/png;base64,') == 2
