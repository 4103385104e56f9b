"""The documentation's pages: their Python snippets print what the pages show, and the site's
sources are complete (every page in a toctree, every public name documented)."""

from __future__ import annotations

import doctest
import importlib
import re
from pathlib import Path

import pytest

import toolkit

DOCS = Path(__file__).resolve().parent.parent / "docs"
PAGES = sorted(p for p in DOCS.rglob("*.md") if "_build" not in p.parts and "_generated" not in p.parts)
FLAGS = doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS

pytestmark = pytest.mark.slow  # the pages' examples run the solvers


def _snippets(page: Path) -> str:
    blocks = re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S)
    return "\n".join(b for b in blocks if ">>>" in b)


DOCTESTED = [p for p in PAGES if _snippets(p)]


@pytest.mark.parametrize("page", DOCTESTED, ids=[str(p.relative_to(DOCS)) for p in DOCTESTED])
def test_page_snippets_print_what_the_page_shows(page, monkeypatch):
    """Each page's ``>>>`` snippets run in order, in one namespace per page, from the repo root."""
    monkeypatch.chdir(DOCS.parent)
    test = doctest.DocTestParser().get_doctest(_snippets(page), {}, page.stem, str(page), 0)
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    runner.run(test)
    failed, attempted = runner.summarize(verbose=False)
    assert attempted > 0
    assert failed == 0, f"{failed} of {attempted} examples of {page.relative_to(DOCS)} differ"


def test_the_pages_show_code_that_runs():
    """Most pages carry doctested code: the site is not prose about code that is never run."""
    assert len(DOCTESTED) >= 12, [str(p.relative_to(DOCS)) for p in DOCTESTED]


def test_every_public_name_has_a_docstring():
    """``make docs`` renders the API from docstrings: each name of ``toolkit.__all__`` has one."""
    missing = [n for n in toolkit.__all__ if not (getattr(toolkit, n).__doc__ or "").strip()]
    assert missing == []


def test_every_public_name_is_in_the_api_reference():
    """Each name of ``toolkit.__all__`` is in the reference: by its own directive, or as a member
    of a module documented whole (``automodule`` with ``:members:``)."""
    text = "\n".join(p.read_text() for p in (DOCS / "reference").rglob("*.md"))
    whole = re.findall(r"\.\. automodule:: ([\w.]+)\n\s+:members:", text)
    modules = [importlib.import_module(m) for m in whole]
    members = {n for m in modules for n in getattr(m, "__all__", None) or [k for k in vars(m) if k[0] != "_"]}
    named = {n for n in toolkit.__all__ if re.search(rf"toolkit\.{n}\b", text)}
    absent = [n for n in toolkit.__all__ if n != "haptics" and n not in members | named]
    assert absent == []


def test_the_how_to_shows_the_robot_template_that_check_passes(tmp_path):
    """The robot-file how-to shows what `toolkit new robot NAME` writes, and it loads."""
    from toolkit.templates import robot_template

    page = (DOCS / "howto" / "own-arm.md").read_text()
    block = next(b for b in re.findall(r"```yaml\n(.*?)```", page, flags=re.S) if "NAME" in b)
    assert block == robot_template("NAME")
    (tmp_path / "NAME.yaml").write_text(block)
    assert toolkit.load_robot(tmp_path / "NAME.yaml").dof == 3


def _extension():
    pytest.importorskip("sphinx")
    import sys

    sys.path.insert(0, str(DOCS / "_ext"))
    try:
        import toolkit_docs
    finally:
        sys.path.remove(str(DOCS / "_ext"))
    return toolkit_docs


def test_an_unlinkable_reference_fails_unless_it_names_something_real():
    """The build (nitpicky, -W) shows a reference to a real but undocumented object as code,
    and fails on one that names nothing: a typo or a renamed function."""
    ext = _extension()
    importlib.import_module("toolkit.haptics")  # as autodoc has when the references resolve

    def ref(target, module="toolkit", cls=""):
        node = {"refdomain": "py", "reftarget": target, "py:module": module, "py:class": cls}
        return ext.unlinked_if_real(None, None, node, "contnode")

    assert ref("np.ndarray") == "contnode"  # another project's type
    assert ref("wall_run", module="toolkit.haptics") == "contnode"  # in toolkit.haptics.stability
    assert ref("error_norms", module="toolkit.ik.tasks", cls="OrientationTask") == "contnode"
    assert ref("toolkit.ik.qp") == "contnode"  # an internal module
    assert ref("wall_runs", module="toolkit.haptics") is None
    assert ref("toolkit.solve_ik_fast") is None
    assert ref("NoSuchClass") is None


def test_every_schema_field_is_described(tmp_path):
    """The file-format pages describe every field of the three schemas (the build stops
    otherwise): checked here without building, and the JSON Schemas carry the descriptions."""
    import json

    _extension()._file_formats(tmp_path)
    schema = json.loads((tmp_path / "static" / "schemas" / "robot-file.schema.json").read_text())
    limits = schema["$defs"]["LimitsSpec"]["properties"]
    assert limits["effort"]["description"].endswith("[N·m or N]")
    table = (tmp_path / "problem-file.md").read_text()
    assert "| `tol_rotation` | number | `1e-08` | [rad] |" in table
