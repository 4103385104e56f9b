"""The code base passes ruff (lint and format), as configured in pyproject.toml."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
RUFF = shutil.which("ruff", path=str(Path(sys.executable).parent)) or shutil.which("ruff")


@pytest.mark.skipif(RUFF is None, reason="ruff not installed (pip install -e '.[test]')")
@pytest.mark.parametrize("command", [["check"], ["format", "--check"]])
def test_ruff(command):
    result = subprocess.run(
        [RUFF, *command, "toolkit", "tests", "benchmarks", "examples"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout + result.stderr


CORE = [
    "toolkit/ik",
    "toolkit/batch",
    "toolkit/statics",
    "toolkit/forces.py",
    "toolkit/cache.py",
    "toolkit/haptics/loop.py",
    "toolkit/geometry",
    "toolkit/haptics/mesh.py",
]
MAX_FUNCTION_LINES = 60


def _length(node) -> int:
    """A function's lines without its docstring."""
    import ast

    n = node.end_lineno - node.lineno + 1
    first = node.body[0] if node.body else None
    if isinstance(first, ast.Expr) and isinstance(getattr(first, "value", None), ast.Constant):
        if isinstance(first.value.value, str):
            n -= first.end_lineno - first.lineno + 1
    return n


def test_functions_of_the_solver_core_are_short():
    """Every function of the solver core is at most 60 lines (its docstring aside); ruff holds
    their complexity to 10 (pyproject.toml)."""
    import ast

    long = []
    for root in CORE:
        path = ROOT / root
        for file in sorted(path.rglob("*.py")) if path.is_dir() else [path]:
            for node in ast.walk(ast.parse(file.read_text())):
                if (
                    isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
                    and _length(node) > MAX_FUNCTION_LINES
                ):
                    long.append(f"{file.relative_to(ROOT)}:{node.lineno} {node.name} ({_length(node)} lines)")
    assert not long, "\n".join(long)
