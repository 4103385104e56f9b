"""Every script of examples/ runs in quick mode and prints something; the notebook executes."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = sorted((ROOT / "examples").glob("[0-9]*.py"))


def test_there_are_enough_short_examples():
    assert len(SCRIPTS) >= 8
    for script in SCRIPTS:
        lines = script.read_text().splitlines()
        assert len(lines) <= 60, f"{script.name}: {len(lines)} lines"
        assert lines[0].startswith('"""'), f"{script.name}: says what it shows in its docstring"


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.name for s in SCRIPTS])
def test_example_runs_quickly(tmp_path, script):
    env = {**os.environ, "TOOLKIT_EXAMPLE_QUICK": "1", "TOOLKIT_EXAMPLE_OUT": str(tmp_path)}
    result = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert len(result.stdout.strip().splitlines()) >= 1 and "Traceback" not in result.stderr
    for line in result.stdout.splitlines():  # the figures it names exist, in the folder it was given
        if line.startswith("figure: "):
            figure = Path(line.removeprefix("figure: "))
            assert figure.parent == tmp_path and figure.stat().st_size > 10_000
    assert not list((ROOT / "examples").glob("*.png")), "a figure was written into the checkout"


def test_notebook_executes_offline(tmp_path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    path = ROOT / "examples" / "sheet_walkthrough.ipynb"
    notebook = nbformat.read(path, as_version=4)
    assert all(not c.get("outputs") for c in notebook.cells if c.cell_type == "code"), "outputs are stripped"
    client = nbclient.NotebookClient(
        notebook, timeout=180, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()
    outputs = [o for c in notebook.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    html = [o["data"]["text/html"] for o in outputs if "text/html" in o.get("data", {})]
    assert any("<iframe" in h and "127.0.0.1" in h for h in html), "the scene is shown inline"
    widgets = [o for o in outputs if "application/vnd.jupyter.widget-view+json" in o.get("data", {})]
    assert widgets, "the joint sliders are there"
