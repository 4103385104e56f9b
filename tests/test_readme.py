"""The README's Python snippets print what the README shows (run as doctests, in order)."""

from __future__ import annotations

import doctest
import re
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # subprocesses, browsers, compiles or long runs

README = Path(__file__).resolve().parent.parent / "README.md"


def test_readme_snippets_print_what_the_readme_shows(monkeypatch):
    monkeypatch.chdir(README.parent)
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    text = "\n".join(b for b in blocks if ">>>" in b)
    assert text.count(">>>") > 20
    parser = doctest.DocTestParser()
    test = parser.get_doctest(text, {}, "README", str(README), 0)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
    runner.run(test)
    failed, attempted = runner.summarize(verbose=False)
    assert failed == 0, f"{failed} of {attempted} README examples differ"


def test_readme_shows_the_robot_template_that_check_passes(tmp_path):
    """The README's template is what `toolkit new robot NAME` writes, and it loads."""
    import toolkit
    from toolkit.templates import robot_template

    block = next(b for b in re.findall(r"```yaml\n(.*?)```", README.read_text(), flags=re.S) if "NAME" in b)
    assert block == robot_template("NAME")
    (tmp_path / "NAME.yaml").write_text(block)
    assert toolkit.load_robot(tmp_path / "NAME.yaml").dof == 3
