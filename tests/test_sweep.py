"""``toolkit sweep FILE`` end to end on a small grid, its numbers checked; bad files exit 2 in one line."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import toolkit
from toolkit.batch.sweep import box_points, load_sweep, run_sweep
from toolkit.bundled import data_dir

pytestmark = pytest.mark.slow  # subprocesses, browsers, compiles or long runs

SMALL = """
title: small
robot: phantom
parameters:
  L2: {from: 0.12, to: 0.15, steps: 3}
  L3: {values: [0.12, 0.1325]}
criterion:
  kind: isotropic_force
  box: {centre: [0.0, 0.10, 0.30], half_sizes: [0.02, 0.02, 0.02]}
  points: 2
"""


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "toolkit", *args], capture_output=True, text=True, timeout=300
    )


def _isotropic_over_box(robot, box, points) -> float:
    """The criterion by hand: every closed-form solution, (τ − |g|)/‖J_i‖ per joint."""
    worst = np.inf
    for p in box_points(box, points):
        forces = [
            min((robot.effort_limit - np.abs(robot.gravity(q))) / np.linalg.norm(robot.jacobian(q), axis=0))
            for q in robot.ik(p)
        ]
        worst = min(worst, max(forces) if forces else 0.0)
    return worst


def test_sweep_runs_end_to_end(tmp_path):
    f = tmp_path / "small.yaml"
    f.write_text(SMALL)
    out = tmp_path / "out"
    result = run("sweep", str(f), "-o", str(out), "--workers", "2")
    assert result.returncode == 0, result.stderr
    assert "best: L2 = " in result.stdout and result.stderr == ""  # no progress bar when piped
    rows = list(csv.DictReader((out / "small.csv").open()))
    assert len(rows) == 6 and list(rows[0]) == ["L2", "L3", "isotropic_force", "detail"]
    assert (out / "small.png").stat().st_size > 10_000
    box = ((0.0, 0.10, 0.30), (0.02, 0.02, 0.02))
    for row in rows[::2]:
        robot = toolkit.load_robot("phantom", params={"L2": float(row["L2"]), "L3": float(row["L3"])})
        assert float(row["isotropic_force"]) == pytest.approx(_isotropic_over_box(robot, box, 2), rel=1e-12)


def test_the_bundled_phantom_sweep_is_valid():
    sweep = load_sweep(data_dir() / "sweeps" / "phantom_l2_l3_isotropic_force.yaml")
    assert sweep.names == ("L2", "L3") and len(sweep.designs) == 17 * 17
    assert sweep.reference == (0.134, 0.1325)


def test_workspace_volume_and_joint_ranges(tmp_path):
    f = tmp_path / "v.yaml"
    f.write_text(
        "robot: phantom\nparameters: {theta3.upper: {values: [1.0, 3.0]}}\n"
        "criterion: {kind: workspace_volume, voxel: 0.01}\nsamples: 20000\n"
    )
    result = run_sweep(load_sweep(f), workers=1)
    assert result.criterion[1] > result.criterion[0] > 0  # a wider elbow range reaches more
    assert result.best == 1


BAD = [
    ("parameters: {L9: {values: [1]}}", "parameters.L9: unknown parameter (known: L0, L1"),
    ("parameters: {L2: {from: 0.2, to: 0.1, steps: 3}}", "parameters.L2: empty range"),
    ("parameters: {L2: {values: []}}", "parameters.L2.values: empty range"),
    ("parameters: {L2: {from: 0.1, to: 0.2, steps: 0}}", "parameters.L2.steps: must be between 1 and 1,000"),
    (
        "parameters: {L2: {values: [0.1]}}\nsamples: 1000000000000",
        "samples: must be between 1 and 10,000,000",
    ),
    ("parameters: {L2: {values: [0.1]}}\nsamples: 1e9", "samples: Input should be a valid integer"),
    ("parameters: {L2: {values: [x]}}", "parameters.L2.values[0]: expected a number, got 'x'"),
    ("parameters: {L2: {values: [0.1]}}\nspeed: 3", "speed: unknown key"),
    ("parameters: {theta3.lower: {values: [0.5, 4.0]}}", "parameters.theta3.lower: some designs would have"),
]


@pytest.mark.parametrize("body, message", BAD)
def test_bad_sweep_files_exit_2_in_one_line(tmp_path, body, message):
    f = tmp_path / "bad.yaml"
    criterion = "" if "criterion" in body else "\ncriterion: {kind: gci}"
    f.write_text(f"robot: phantom\n{body}{criterion}\n")
    result = run("sweep", str(f), "-o", str(tmp_path / "out"))
    assert result.returncode == 2, result.stdout + result.stderr
    assert result.stderr.startswith(f"toolkit: error: {f}: ") and message in result.stderr, result.stderr
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
    assert not (tmp_path / "out").exists()


def test_absurd_work_is_refused_with_the_bound(tmp_path):
    f = tmp_path / "big.yaml"
    f.write_text(
        "robot: phantom\nparameters: {L2: {from: 0.1, to: 0.2, steps: 1000},"
        " L3: {from: 0.1, to: 0.2, steps: 10}}\n"
        "criterion: {kind: gci}\nsamples: 1000000\n"
    )
    result = run("sweep", str(f))
    assert result.returncode == 2
    assert (
        "samples: 10,000 designs × 1,000,000 evaluations = 10,000,000,000: at most 1,000,000,000"
        in result.stderr
    )
    g = tmp_path / "nobox.yaml"
    g.write_text("robot: phantom\nparameters: {L2: {values: [0.1]}}\ncriterion: {kind: isotropic_force}\n")
    assert "criterion.box: isotropic_force needs a box" in run("sweep", str(g)).stderr
    assert "no such sweep file" in run("sweep", str(tmp_path / "missing.yaml")).stderr
    assert Path(tmp_path / "sweep").exists() is False
