"""The code base passes ruff (lint and format), as configured in pyproject.toml."""

from __future__ import annotations

import ast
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


MAX_FUNCTION_LINES = 60
LONG_FUNCTIONS = {
    "toolkit/urdf.py:read_urdf": "one branch per URDF element, each named in its error",
}
"""The functions allowed over MAX_FUNCTION_LINES (with ruff's C901 exceptions in pyproject.toml,
at most five in all), and why."""


def _length(node) -> int:
    """A function's lines without its docstring."""
    n = node.end_lineno - node.lineno + 1
    first = node.body[0] if node.body else None
    if isinstance(first, ast.Expr) and isinstance(getattr(first, "value", None), ast.Constant):
        if isinstance(first.value.value, str):
            n -= first.end_lineno - first.lineno + 1
    return n


@pytest.mark.slow
def test_functions_are_short():
    """Every function of the package is at most 60 lines (its docstring aside), but the few
    listed with their reason; ruff holds their complexity to 10 (pyproject.toml)."""
    long = []
    for file in sorted((ROOT / "toolkit").rglob("*.py")):
        for node in ast.walk(ast.parse(file.read_text())):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            name = f"{file.relative_to(ROOT).as_posix()}:{node.name}"
            if _length(node) > MAX_FUNCTION_LINES and name not in LONG_FUNCTIONS:
                long.append(f"{name} line {node.lineno} ({_length(node)} lines)")
    assert not long, "\n".join(long)


def test_few_listed_exceptions():
    """At most five places are exempt from the length or the complexity limit: the functions
    listed above and the files ruff's C901 ignores (pyproject.toml, each with its reason)."""
    lines = (ROOT / "pyproject.toml").read_text().splitlines()
    complex_files = {line.split("=")[0].strip().strip('"') for line in lines if '= ["C901"]' in line}
    exempt = {f for f in complex_files if f.startswith("toolkit/")} | {
        n.split(":")[0] for n in LONG_FUNCTIONS
    }
    assert len(exempt) <= 5 and len(LONG_FUNCTIONS) <= 5, sorted(exempt)


def _imports(root: Path) -> dict[str, set[str]]:
    """Each module of the package → the package modules it imports (at the top or inside a
    function)."""
    modules = {}
    for file in (root / "toolkit").rglob("*.py"):
        parts = file.relative_to(root).with_suffix("").parts
        modules[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = file
    edges: dict[str, set[str]] = {m: set() for m in modules}
    for name, file in modules.items():
        package = name.split(".") if file.name == "__init__.py" else name.split(".")[:-1]
        for node in ast.walk(ast.parse(file.read_text())):
            if isinstance(node, ast.ImportFrom):
                base = package[: len(package) - node.level + 1] if node.level else []
                target = ".".join(base + ([node.module] if node.module else []))
                found = [target] + [f"{target}.{alias.name}" for alias in node.names]
            elif isinstance(node, ast.Import):
                found = [alias.name for alias in node.names]
            else:
                continue
            edges[name] |= {f for f in found if f in modules and f != name}
    return edges


def test_no_two_modules_import_each_other():
    """No import cycle between two modules (a package and its own submodules aside), even
    through an import inside a function: the shared piece lives a floor below both."""
    edges = _imports(ROOT)
    related = lambda a, b: a.startswith(b + ".") or b.startswith(a + ".")  # noqa: E731
    pairs = sorted(
        {tuple(sorted((a, b))) for a in edges for b in edges[a] if a in edges[b] and not related(a, b)}
    )
    assert not pairs, pairs


def _is_viz(module: str) -> bool:
    return module == "toolkit.viz" or module.startswith("toolkit.viz.")


def test_core_never_imports_viz():
    """Only ``toolkit.viz`` itself and the CLI import ``toolkit.viz`` (at the top or inside a
    function): the core computes, the output package draws what the core returns."""
    edges = _imports(ROOT)
    assert "toolkit.viz.scene" in edges and "toolkit.viz.plots" in edges  # the scan sees the package
    allowed = lambda module: _is_viz(module) or module == "toolkit.cli"  # noqa: E731
    reach = sorted(f"{a} imports {b}" for a in edges if not allowed(a) for b in edges[a] if _is_viz(b))
    assert not reach, reach
    assert any(_is_viz(b) for b in edges["toolkit.cli"])  # the scan sees function-local imports
