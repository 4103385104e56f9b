"""What every example shares: quick mode and the folder its figures go to (never the checkout)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

QUICK = os.environ.get("TOOLKIT_EXAMPLE_QUICK") == "1"
"""``TOOLKIT_EXAMPLE_QUICK=1``: shorter runs and fewer samples (the tests set it)."""


def out_dir() -> Path:
    """``TOOLKIT_EXAMPLE_OUT`` if set, else a new temporary folder; figures are saved there."""
    folder = os.environ.get("TOOLKIT_EXAMPLE_OUT") or tempfile.mkdtemp(prefix="toolkit-example-")
    Path(folder).mkdir(parents=True, exist_ok=True)
    return Path(folder)


def save(fig, name: str) -> Path:
    """Save a matplotlib figure as ``name`` in :func:`out_dir` and say where."""
    path = out_dir() / name
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    print(f"figure: {path}")
    return path
