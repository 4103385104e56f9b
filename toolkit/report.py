"""The report of ``make demo``: every bundled problem run, its answer, its checks and plots.

Writes ``OUT/index.md`` (a pass/fail table, then one section per problem with the question,
the printed result and the checks), the figures next to it, the σ_min maps of each robot,
and ``OUT/results.json`` (the same JSON as ``toolkit run --json``).
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

from . import plots
from .errors import ToolkitError
from .problem import JSON_VERSION, load_problem, problem_files, run_problem

SCENES = (
    "phantom_singular_start_ik",
    "phantom_6_force_servo",
    "phantom_tracking_circle_boundary",
    "rrpr_7_singularity_d3_zero",
)
"""Problems whose meshcat scene the report shows, rendered in headless Chromium when it is installed."""


def _scene_picture(result, figures: Path) -> list[Path]:
    """The problem's meshcat scene as a static page and, where Chromium is, a screenshot of it."""
    from .viewer import chromium, problem_scene, screenshot

    stem = Path(result.problem.file).stem
    page = figures / f"{stem}_scene.html"
    scene = problem_scene(result)
    try:
        page.write_text(scene.static_html())
    finally:
        scene.close()
    if chromium() is None:
        return []
    try:
        return [screenshot(page, figures / f"{stem}_scene.png")]
    except (OSError, subprocess.SubprocessError):
        return []


def write_report(problems_path: str | Path, output: str | Path, progress=None) -> tuple[Path, int, int]:
    """Run every problem under ``problems_path`` and write the report to ``output``.

    Returns:
        (path of index.md, problems passed, problems run).
    """
    out = Path(output)
    figures = out / "figures"
    try:
        figures.mkdir(parents=True, exist_ok=True)
        (out / ".write-test").write_text("")
        (out / ".write-test").unlink()
    except OSError as exc:
        raise ToolkitError(f"cannot write the report there: {exc.strerror or exc}", file=str(out)) from None
    problems = [load_problem(f) for f in problem_files(problems_path)]
    bar = progress(len(problems), "report") if progress else None
    results = []
    for problem in problems:
        result = run_problem(problem, progress=bar.partial(Path(problem.file).name) if bar else None)
        pngs = plots.for_result(result, figures)
        if Path(problem.file).stem in SCENES:
            pngs += _scene_picture(result, figures)
        results.append((result, pngs))
        if bar:
            bar.step(Path(problem.file).name)
    if bar:
        bar.close()
    passed = sum(r.passed for r, _ in results)
    lines = [
        "# toolkit report: the exercise sheet, answered by running files",
        "",
        f"{passed} of {len(results)} problems passed. Each section quotes the question, prints what "
        "`toolkit run` prints, and lists the checks (expected values derived from the sheet's formulas, "
        "corrected where the sheet is wrong).",
        "",
        "| problem | source | kind | checks | status |",
        "|---|---|---|---|---|",
    ]
    for r, _ in results:
        p = r.problem
        anchor = Path(p.file).stem
        ok = sum(c.passed for c in r.checks)
        lines.append(
            f"| [{p.spec.title}](#{anchor}) | {p.spec.source} | {p.kind} | {ok}/{len(r.checks)} | "
            f"{'✅ passed' if r.passed else '❌ FAILED'} |"
        )
    for r, pngs in results:
        p = r.problem
        lines += [
            "",
            f'<a id="{Path(p.file).stem}"></a>',
            f"## {p.spec.title}",
            "",
            f"`{p.file}` — {p.spec.source}, robot `{p.robot.name}`, kind `{p.kind}`",
            "",
        ]
        if p.spec.question:
            lines += [f"> {' '.join(p.spec.question.split())}", ""]
        lines += ["```", str(r), "```"]
        for png in pngs:
            lines += ["", f"![{p.spec.title}](figures/{png.name})"]
        page = figures / f"{Path(p.file).stem}_scene.html"
        if page.exists():
            lines += ["", f"[the meshcat scene, interactive](figures/{page.name})"]
    (out / "index.md").write_text("\n".join(lines) + "\n")
    payload = {
        "version": JSON_VERSION,
        "problems": [r.to_json() for r, _ in results],
        "summary": {"passed": passed, "failed": len(results) - passed},
    }
    (out / "results.json").write_text(json.dumps(payload, indent=2, ensure_ascii=False))
    return out / "index.md", passed, len(results)
