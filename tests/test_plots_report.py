"""Plots are drawn (not blank) and the report answers every bundled problem."""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest

from toolkit.problem import load_problem, problem_files, run_problem
from toolkit.viz import plots
from toolkit.viz.report import write_report

pytestmark = pytest.mark.slow  # subprocesses, browsers, compiles or long runs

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


BUDGET = 10_000_000
"""The report with its figures [bytes]."""
THUMBNAIL_BYTES = 30_000
"""Most bytes a scene's thumbnail may take (each counted twice: embedded and beside)."""


def test_report_lists_every_problem_in_the_sheet_order_within_its_budget(tmp_path, bundled_results):
    index, passed, total = write_report(
        ROOT / "problems", tmp_path / "report", screenshots=False, results=bundled_results
    )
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
        assert '<script src="meshcat.min.js">' in scene.read_text(), "the pages share one copy of meshcat"
    sources = re.findall(r"^`[^`]+` — (.+?), robot", text, flags=re.M)
    sheet = [s for s in sources if s.startswith("sheet ")]
    assert sources[: len(sheet)] == sheet, "the sheet's questions first"
    questions = [(s.split()[1], int(re.search(r"Q(\d+)", s).group(1))) for s in sheet]
    assert questions == sorted(questions, key=lambda aq: (aq[0] != "PHANTOM", aq[1]))
    assert questions[0] == ("PHANTOM", 1) and questions[-1] == ("RRPR", 11)
    size = sum(f.stat().st_size for f in (tmp_path / "report").rglob("*") if f.is_file())
    with_thumbnails = size + total * THUMBNAIL_BYTES * 2.4  # each embedded (base64: 4/3) and beside
    assert with_thumbnails < BUDGET, f"{size:,} bytes, {with_thumbnails:,.0f} with the thumbnails"


def test_report_screenshots_its_scenes(tmp_path, bundled_results):
    from toolkit.viz.screenshot import chromium

    if chromium() is None:
        import pytest

        pytest.skip("chromium not installed")
    chosen = [
        r
        for r in bundled_results
        if Path(r.problem.file).stem in ("phantom_4_free_force", "rrpr_7_singularity_d3_zero")
    ]
    index, passed, total = write_report(None, tmp_path / "report", results=chosen)
    shots = sorted((tmp_path / "report" / "figures").glob("*_scene.jpg"))
    assert passed == total == 2 and len(shots) == 2
    for shot in shots:
        image = mpimg.imread(shot)
        assert image.shape[:2] == (480, 640) and np.std(image / 255) > 0.02
        assert 5_000 < shot.stat().st_size < THUMBNAIL_BYTES, shot.stat().st_size
    assert index.read_text().count('src="data:image/jpeg;base64,') == 2


def test_tracking_figures_shade_what_explains_the_error(bundled_results):
    """The spans shaded: where the keep-out plane binds (as often as the check counts it), and
    the stretched-arm span of the boundary circle, where σ_min is below the IK's threshold (5 %
    of the arm's size) and the error grows to centimetres."""
    by_name = {Path(r.problem.file).stem: r for r in bundled_results}
    plane = by_name["phantom_keep_out_plane"]
    spans = {label: on for on, label, _ in plots._tracking_spans(plane.outcome.series, plane.problem.robot)}
    on = spans["on the constraint 'ceiling'"]
    assert np.isclose(on.mean(), plane.outcome.results["constraint_active_fraction"][0])
    boundary = by_name["phantom_tracking_circle_boundary"]
    s, robot = boundary.outcome.series, boundary.problem.robot
    near = next(on for on, label, _ in plots._tracking_spans(s, robot) if label.startswith("near-singular"))
    late = s["t"] > 1.2
    assert near[late].all() and s["error"][late].max() > 0.01
    assert np.all(np.asarray(s["sigma_min"])[near] < 0.05 * robot.characteristic_length)
