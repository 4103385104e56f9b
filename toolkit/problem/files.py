"""Where problem files are: a path, a directory of them, or a bundled problem's name."""

from __future__ import annotations

import re
from pathlib import Path

from ..bundled import bundled_problems, problems_dir
from ..errors import ProblemFileError
from ..suggest import did_you_mean
from ..validation import exists, is_dir, is_file
from ..yamlio import load_yaml


def _natural(path: Path) -> list:
    """Sort key putting rrpr_2 before rrpr_11."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", path.name)]


def resolve_problem(ref: str | Path) -> Path | None:
    """A path that exists, or the bundled problem of that name (``phantom_4_statics``, with or
    without ``.yaml``), or None."""

    path = Path(ref)
    if exists(path):
        return path
    if len(path.parts) == 1:
        bundled = problems_dir() / (path.name if path.suffix == ".yaml" else f"{path.name}.yaml")
        if is_file(bundled):
            return bundled
    return None


def is_problem_file(path: Path) -> bool:
    """Whether ``path`` is a YAML file whose top level has a ``kind`` (robot files have none)."""
    if not is_file(path) or path.suffix not in (".yaml", ".yml"):
        return False
    raw = load_yaml(path, ProblemFileError)
    return isinstance(raw, dict) and "kind" in raw


def problem_files(path: str | Path) -> list[Path]:
    """The problem files of a path: itself, every ``*.yaml`` of a directory (sorted), or the
    bundled problem of that name."""
    path = resolve_problem(path) or Path(path)
    if is_dir(path):
        files = sorted(path.glob("*.yaml"), key=_natural)
        if not files:
            raise ProblemFileError("no *.yaml problem files in this directory", file=str(path))
        return files
    if not exists(path):
        raise ProblemFileError("no such problem file or directory" + _near(path), file=str(path))
    return [path]


def _near(path: Path) -> str:
    """`` (did you mean 'phantom_4_statics'?)`` for a mistyped problem: the bundled names, or the
    files beside it; or ``""``."""

    if len(path.parts) == 1:
        hint = did_you_mean(path.stem, bundled_problems())
    elif path.parent.is_dir():
        hint = did_you_mean(path.name, [p.name for p in path.parent.glob("*.y*ml")])
    else:
        hint = ""
    return f" ({hint})" if hint else ""
