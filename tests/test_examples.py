"""Every script of examples/ runs in quick mode and prints something; the notebook executes."""

from __future__ import annotations

import os
import runpy
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import toolkit
from toolkit.problem import load_problem, run_problem

pytestmark = pytest.mark.slow  # subprocesses, browsers, compiles or long runs

ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = sorted((ROOT / "examples").glob("[0-9]*.py"))


def test_there_are_enough_short_examples():
    assert len(SCRIPTS) >= 8
    for script in SCRIPTS:
        lines = script.read_text().splitlines()
        assert len(lines) <= 60, f"{script.name}: {len(lines)} lines"
        assert lines[0].startswith('"""'), f"{script.name}: says what it shows in its docstring"


SAYS = {
    "14_batch_ik.py": "on a 2-worker LocalCluster",
    "12_force_capability.py": "points out of reach, left blank",
}
"""What quick mode must still print (the path a full run takes: Dask's cluster, the masked map)."""


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.name for s in SCRIPTS])
def test_example_runs_quickly(tmp_path, script):
    env = {**os.environ, "TOOLKIT_EXAMPLE_QUICK": "1", "TOOLKIT_EXAMPLE_OUT": str(tmp_path)}
    result = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert len(result.stdout.strip().splitlines()) >= 1 and "Traceback" not in result.stderr
    assert SAYS.get(script.name, "") in result.stdout
    if script.name == "14_batch_ik.py":
        assert "the same answers: True" in result.stdout
    for line in result.stdout.splitlines():  # the figures it names exist, in the folder it was given
        if line.startswith("figure: "):
            figure = Path(line.removeprefix("figure: "))
            assert figure.parent == tmp_path and figure.stat().st_size > 10_000
    assert not list((ROOT / "examples").glob("*.png")), "a figure was written into the checkout"


def test_capability_example_draws_y_across_z_up_and_blanks_what_is_out_of_reach(tmp_path, monkeypatch):
    """The picture as drawn (rows along its vertical axis): the Omni's isotropic force on the
    plane x = 0 through its waist axis depends on the distance from that axis (the horizontal
    y), not on the height (the waist's torque over its lever arm): constant down each column,
    changing along each row; out of reach is NaN, not 0 N."""
    monkeypatch.setenv("TOOLKIT_EXAMPLE_QUICK", "1")
    monkeypatch.setenv("TOOLKIT_EXAMPLE_OUT", str(tmp_path))
    monkeypatch.syspath_prepend(str(ROOT / "examples"))
    run = runpy.run_path(str(ROOT / "examples" / "12_force_capability.py"))
    drawn = np.ma.filled(np.ma.asarray(run["image"].get_array(), dtype=float), np.nan)
    assert "y" in run["ax"].get_xlabel() and "z" in run["ax"].get_ylabel()
    reachable = np.isfinite(drawn)
    assert 0 < reachable.sum() < drawn.size and not np.any(drawn[reachable] == 0)
    for column in drawn.T:
        values = column[np.isfinite(column)]
        assert len(values) == 0 or np.ptp(values) < 1e-9, "down a column: the same height-independent force"
    rows = [row[np.isfinite(row)] for row in drawn]
    assert min(np.ptp(r) for r in rows if len(r) > 1) > 0.05, "along a row the lever arm changes"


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
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    line = next(x for x in text.splitlines() if "the sheet's Q4" in x)
    tau = np.array([float(v) for v in line.split("[")[1].split("]")[0].split()])
    P, (Fx, Fy, Fz) = toolkit.load_robot("phantom").params, (0.3, -0.2, 0.5)
    sheet = [-(P["L2"] + P["L3"]) * Fx - P["L1"] * Fy, (P["L2"] + P["L3"]) * Fz, P["L3"] * Fz]
    problem = run_problem(load_problem(ROOT / "problems" / "phantom_4_statics.yaml"))
    np.testing.assert_allclose(tau, sheet, atol=1e-5)  # printed to 5 decimals
    np.testing.assert_allclose(tau, problem.outcome.results["tau"][0], atol=1e-5)
