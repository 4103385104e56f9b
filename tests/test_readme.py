"""The README: its Python snippets print what it shows (run as doctests, in order), it stays
short, and every link into the documentation leads to a page that exists."""

from __future__ import annotations

import doctest
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"

pytestmark = pytest.mark.slow  # the README's examples run the solvers


def test_readme_snippets_print_what_the_readme_shows(monkeypatch):
    monkeypatch.chdir(README.parent)
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    text = "\n".join(b for b in blocks if ">>>" in b)
    assert text.count(">>>") >= 8
    parser = doctest.DocTestParser()
    test = parser.get_doctest(text, {}, "README", str(README), 0)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
    runner.run(test)
    failed, attempted = runner.summarize(verbose=False)
    assert failed == 0, f"{failed} of {attempted} README examples differ"


def test_readme_is_short_and_its_links_resolve():
    """At most 150 lines; each relative link names a file of the repository (and an anchor of a
    Markdown page, a heading of it)."""
    text = README.read_text()
    assert len(text.splitlines()) <= 150
    links = re.findall(r"\]\(([^)#\s]+)(#[\w-]+)?\)", text)
    local = [(target, anchor) for target, anchor in links if not target.startswith(("http:", "https:"))]
    assert len(local) >= 20
    for target, anchor in local:
        path = ROOT / target
        assert path.is_file(), f"README links to {target}, which does not exist"
        if anchor:
            slugs = {
                re.sub(r"[^\w\- ]", "", h).strip().lower().replace(" ", "-")
                for h in re.findall(r"^#+ (.*)$", path.read_text(), flags=re.M)
            }
            assert anchor[1:] in slugs, f"README links to {target}{anchor}: no such heading"


def test_readme_links_every_page_of_the_tutorials_and_how_tos():
    """The sections the README dropped live in the docs: it links each tutorial and how-to."""
    text = README.read_text()
    pages = [p for d in ("tutorials", "howto") for p in (ROOT / "docs" / d).glob("*.md") if p.stem != "index"]
    missing = [str(p.relative_to(ROOT)) for p in pages if f"]({p.relative_to(ROOT)}" not in text]
    assert missing == []
