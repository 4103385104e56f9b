"""Closed-form IK: round trips, every branch, boundaries, unreachable targets."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

import toolkit
from toolkit.bundled import robots_dir

from .conftest import random_q


def test_q_in_ik_of_fk(robot):
    for q in random_q(robot, 300, seed=7):
        solutions = robot.ik(robot.position(q), q_hint=q)
        assert solutions, q
        assert min(np.max(np.abs(s - q)) for s in solutions) < 1e-9
        for s in solutions:
            np.testing.assert_allclose(robot.position(s), robot.position(q), atol=1e-9)
            assert robot.within_limits(s)


def _wide_limits(tmp_path: Path, name: str) -> toolkit.Robot:
    data = yaml.safe_load((robots_dir() / f"{name}.yaml").read_text())
    for j in data["joints"]:
        if j["type"] == "revolute":
            j["limits"]["lower"], j["limits"]["upper"] = "-pi", "pi"
        else:
            j["limits"]["lower"] = -1.0
    path = tmp_path / f"{name}_wide.yaml"
    path.write_text(yaml.safe_dump(data))
    return toolkit.load_robot(path)


def test_phantom_has_four_solutions_without_limits(tmp_path):
    wide = _wide_limits(tmp_path, "phantom")
    q = np.array([0.4, 0.6, 0.9])
    solutions = wide.ik(wide.position(q))
    assert len(solutions) == 4
    # two shoulder branches (A = ±√(r² − L1²)) × two elbows (θ3 = ±)
    assert sorted(np.sign(s[2]) for s in solutions) == [-1, -1, 1, 1]
    for s in solutions:
        np.testing.assert_allclose(wide.position(s), wide.position(q), atol=1e-12)


def test_rrpr_general_case_has_four_solutions_with_signed_d3(tmp_path):
    wide = _wide_limits(tmp_path, "rrpr")
    q = np.array([0.4, 0.6, 0.3, 0.2])
    solutions = wide.ik(wide.position(q), q_hint=q)
    assert len(solutions) == 4
    assert all(s[3] == 0.2 for s in solutions)  # θ4 is free: kept from the hint


def test_theta4_defaults_to_zero(rrpr):
    p = rrpr.position([0.1, 0.2, 0.3, 1.0])
    assert all(s[3] == 0.0 for s in rrpr.ik(p))


def test_unreachable_targets_give_empty_lists(phantom, rrpr):
    assert phantom.ik([0.0, 1.0, 0.2]) == []
    P = rrpr.params
    assert rrpr.ik([-P["L1"], 0.0, P["L0"]]) == []  # inside the unreachable ball
    assert rrpr.ik([0.0, 2.0, 0.0]) == []  # beyond d3's upper limit


def test_boundaries_still_give_solutions(phantom, rrpr):
    stretched = phantom.position([0.2, 0.5, 0.0])
    solutions = phantom.ik(stretched)
    assert len(solutions) == 1  # θ3 = +0 and −0 coincide
    np.testing.assert_allclose(solutions[0], [0.2, 0.5, 0.0], atol=1e-7)
    at_zero = phantom.ik(phantom.position([0.0, 0.0, 0.0]))
    assert any(np.allclose(s, 0.0, atol=1e-7) for s in at_zero)
    retracted = rrpr.position([0.3, 0.8, 0.0, 0.0])
    solutions = rrpr.ik(retracted)
    assert solutions and all(s[2] == 0.0 for s in solutions)


@pytest.mark.parametrize("bad", [[0.1, 0.2], [0.1, "x", 0.2], [0.1, float("nan"), 0.2], "abc"])
def test_bad_targets_raise_naming_the_argument(phantom, bad):
    with pytest.raises(toolkit.InputError, match="^p: "):
        phantom.ik(bad)
