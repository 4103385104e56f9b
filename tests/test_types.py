"""The package type-checks: mypy at 0 errors over every module, with no module exempted (the
ratchet list of ``[[tool.mypy.overrides]]`` with ``ignore_errors`` is gone, and stays gone)."""

from __future__ import annotations

import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MYPY = shutil.which("mypy", path=str(Path(sys.executable).parent))
RATCHET_START = 0
"""Modules exempted from mypy at most (40 when mypy was added, 25 before the list was emptied)."""


@pytest.mark.slow
@pytest.mark.skipif(MYPY is None, reason="mypy not installed (pip install -e '.[test]')")
def test_mypy_passes(tmp_path):
    result = subprocess.run(
        [MYPY, "--cache-dir", str(tmp_path / "mypy")], cwd=ROOT, capture_output=True, text=True
    )
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-2000:]


def test_the_ratchet_only_shrinks():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mypy"]
    ratchets = [o for o in config.get("overrides", []) if o.get("ignore_errors")]
    modules = [
        name for o in ratchets for name in ([o["module"]] if isinstance(o["module"], str) else o["module"])
    ]
    assert len(modules) <= RATCHET_START and len(set(modules)) == len(modules)
    for name in modules:  # each names a module that exists
        path = ROOT / Path(*name.split("."))
        assert path.with_suffix(".py").exists() or (path / "__init__.py").exists(), name
