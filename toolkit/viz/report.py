"""The report of ``make demo``: every bundled problem run, its answer, its checks and plots.

Writes ``OUT/index.html`` (self-contained: figures and scene thumbnails embedded; open it in
a browser), ``OUT/index.md`` (the same in Markdown, figures linked), the figures and one
meshcat scene page per problem in ``OUT/figures/`` (linked from both; the pages share one copy
of meshcat's viewer script there), and ``OUT/results.json`` (the same JSON as ``toolkit run
--json``). Problems come in the sheet's order (:func:`sheet_order`).
"""

from __future__ import annotations

import base64
import html
import json
import subprocess
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import ToolkitError
from ..problem import JSON_VERSION, load_problem, problem_files, run_problem
from ..problem.order import sheet_order
from . import plots
from .problem_scenes import problem_scene
from .scene import MESHCAT_JS, Scene, meshcat_script
from .screenshot import chromium, screenshot

if TYPE_CHECKING:
    from ..problem.results import ProblemResult

_STYLE = """
body {font: 15px/1.45 system-ui, sans-serif; max-width: 1100px; margin: 2em auto; padding: 0 1em;
  color: #222;}
table {border-collapse: collapse; font-size: 13px;} td, th {border: 1px solid #ccc; padding: 3px 7px;}
th {background: #f1f3f5;} pre {background: #f6f8fa; padding: 8px; overflow-x: auto; font-size: 12px;}
blockquote {border-left: 4px solid #ccd; margin: 0.5em 0; padding: 0 0.8em; color: #444;}
img {max-width: 100%; border: 1px solid #ddd;} .scene img {max-width: 640px;}
.ok {color: #1a7f37;} .failed {color: #cf222e; font-weight: bold;} h2 {margin-top: 2em;}
"""
THUMBNAIL = (640, 480)
"""Size of a scene's screenshot in the report [px] (rendered at 1200 × 900, then reduced)."""


def _thumbnail(png: Path) -> Path:
    """The screenshot reduced to :data:`THUMBNAIL` as a JPEG (a sixth of the PNG's bytes)."""
    from PIL import Image  # noqa: PLC0415 - matplotlib's own dependency; loaded on use

    jpg = png.with_suffix(".jpg")
    with Image.open(png) as image:
        image.convert("RGB").resize(THUMBNAIL, Image.Resampling.LANCZOS).save(jpg, quality=75, optimize=True)
    png.unlink()
    return jpg


def _scene_files(result: ProblemResult, figures: Path, scene: Scene, shots: bool) -> tuple[Path, Path | None]:
    """The problem's meshcat scene (drawn in ``scene``, cleared first) as a page linked to the
    folder's copy of meshcat's script and, when ``shots``, a thumbnail of its screenshot."""
    stem = Path(result.problem.file).stem
    page = figures / f"{stem}_scene.html"
    problem_scene(result, scene=scene)
    page.write_text(scene.linked_page())
    if not shots:
        return page, None
    try:
        return page, _thumbnail(screenshot(scene, figures / f"{stem}_scene.png"))
    except (OSError, subprocess.SubprocessError):
        return page, None


def _data_uri(image: Path) -> str:
    kind = "jpeg" if image.suffix == ".jpg" else "png"
    return f"data:image/{kind};base64," + base64.b64encode(image.read_bytes()).decode("ascii")


def _checks_summary(result: ProblemResult) -> str:
    if not result.checks:
        return "ran, no checks"
    return f"{sum(c.passed for c in result.checks)}/{len(result.checks)}"


def write_report(
    problems_path: str | Path,
    output: str | Path,
    progress: Callable[[int, str], Any] | None = None,
    screenshots: bool | None = None,
    results: list | None = None,
) -> tuple[Path, int, int]:
    """Run every problem under ``problems_path`` and write the report to ``output``.

    Args:
        screenshots: screenshot every scene in headless Chromium (about 4 s each); default:
            when Chromium is installed.
        results: the problems' results, already run (then ``problems_path`` is not read).

    Returns:
        (path of index.html, problems passed, problems run).
    """
    out = Path(output)
    figures = out / "figures"
    try:
        figures.mkdir(parents=True, exist_ok=True)
        (figures / MESHCAT_JS).write_text(meshcat_script())
    except OSError as exc:
        raise ToolkitError(f"cannot write the report there: {exc.strerror or exc}", file=str(out)) from None
    shots = chromium() is not None if screenshots is None else screenshots
    if results is None:
        problems = [load_problem(f) for f in problem_files(problems_path)]
    else:
        problems = [r.problem for r in results]
    bar = progress(len(problems), "report") if progress else None
    written = _answer_all(problems, results, figures, shots, bar)
    if bar:
        bar.close()
    passed = sum(r.passed for r, *_ in written)
    _write_markdown(out, written, passed)
    _write_html(out, written, passed)
    payload = {
        "version": JSON_VERSION,
        "problems": [r.to_json() for r, *_ in written],
        "summary": {"passed": passed, "failed": len(written) - passed},
    }
    compact = json.dumps(payload, separators=(",", ":"), ensure_ascii=False)  # half the bytes of indent=2
    (out / "results.json").write_text(compact)
    return out / "index.html", passed, len(written)


def _answer_all(problems: list, results: list | None, figures: Path, shots: bool, bar: Any) -> list[tuple]:
    """Each problem run (or its result taken from ``results``), its figures and its scene
    written, in the sheet's order: (result, figures, scene page, thumbnail or None) each."""
    written = []
    with Scene() as scene:  # one server; each problem drawn after a clear() that empties it all
        for k in sorted(range(len(problems)), key=lambda k: sheet_order(problems[k])):
            name = Path(problems[k].file).name
            if results is None:
                result = run_problem(problems[k], progress=bar.partial(name) if bar else None)
            else:
                result = results[k]
            pngs = plots.for_result(result, figures)
            page, shot = _scene_files(result, figures, scene, shots)
            written.append((result, pngs, page, shot))
            if bar:
                bar.step(name)
    return written


INTRO = (
    "Each section quotes the question, prints what `toolkit run` prints, and lists the checks (expected "
    "values derived from the sheet's formulas, corrected where the sheet is wrong), then the figures and "
    "the meshcat scene (its page is interactive: drag to turn, scroll to zoom, the replay button plays the "
    "motion again)."
)


def _write_markdown(out: Path, results: list[tuple], passed: int) -> None:
    lines = [
        "# toolkit report: the exercise sheet, answered by running files",
        "",
        f"{passed} of {len(results)} problems passed. {INTRO}",
        "",
        "| problem | source | kind | checks | status |",
        "|---|---|---|---|---|",
    ]
    for r, *_ in results:
        p = r.problem
        status = "✅ passed" if r.passed else "❌ FAILED"
        lines.append(
            f"| [{p.spec.title}](#{Path(p.file).stem}) | {p.spec.source} | {p.kind} | {_checks_summary(r)} | "
            f"{status} |"
        )
    for r, pngs, page, shot in results:
        p = r.problem
        lines += [
            "",
            f'<a id="{Path(p.file).stem}"></a>',
            f"## {p.spec.title}",
            "",
            f"`{Path(p.file).name}` — {p.spec.source}, robot `{p.robot.name}`, kind `{p.kind}`",
            "",
        ]
        if p.spec.question:
            lines += [f"> {' '.join(p.spec.question.split())}", ""]
        lines += ["```", str(r), "```"]
        for png in pngs:
            lines += ["", f"![{p.spec.title}](figures/{png.name})"]
        if shot is not None:
            lines += ["", f"[![the meshcat scene](figures/{shot.name})](figures/{page.name})"]
        lines += ["", f"[the meshcat scene, interactive](figures/{page.name})"]
    (out / "index.md").write_text("\n".join(lines) + "\n")


def _write_html(out: Path, results: list[tuple], passed: int) -> None:
    e = html.escape
    body = [
        "<h1>toolkit report: the exercise sheet, answered by running files</h1>",
        f"<p>{passed} of {len(results)} problems passed. "
        + e(INTRO).replace("`toolkit run`", "<code>toolkit run</code>")
        + "</p>",
        "<table><tr><th>problem</th><th>source</th><th>kind</th><th>checks</th><th>status</th></tr>",
    ]
    for r, *_ in results:
        p = r.problem
        status = '<span class="ok">passed</span>' if r.passed else '<span class="failed">FAILED</span>'
        body.append(
            f'<tr><td><a href="#{Path(p.file).stem}">{e(p.spec.title)}</a></td><td>{e(p.spec.source)}</td>'
            f"<td>{p.kind}</td><td>{_checks_summary(r)}</td><td>{status}</td></tr>"
        )
    body.append("</table>")
    for r, pngs, page, shot in results:
        p = r.problem
        body += [
            f'<h2 id="{Path(p.file).stem}">{e(p.spec.title)}</h2>',
            f"<p><code>{e(Path(p.file).name)}</code> — {e(p.spec.source)}, "
            f"robot <code>{e(p.robot.name)}</code>, kind <code>{p.kind}</code></p>",
        ]
        if p.spec.question:
            body.append(f"<blockquote>{e(' '.join(p.spec.question.split()))}</blockquote>")
        body.append(f"<pre>{e(str(r))}</pre>")
        for png in pngs:
            body.append(f'<p><img src="{_data_uri(png)}" alt="{e(p.spec.title)}"></p>')
        link = f"figures/{page.name}"
        if shot is not None:
            image = f'<img src="{_data_uri(shot)}" alt="the meshcat scene">'
            body.append(f'<p class="scene"><a href="{link}">{image}</a></p>')
        body.append(f'<p><a href="{link}">the meshcat scene, interactive</a></p>')
    page = (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>toolkit report</title>'
        f"<style>{_STYLE}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n"
    )
    (out / "index.html").write_text(page)
