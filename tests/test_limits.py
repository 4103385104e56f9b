"""Constraints of the IK QPs: a step ends within the linear joint limits exactly, in the
check's own arithmetic, not to the QP's round-off."""

from __future__ import annotations

import numpy as np
import pytest

import toolkit
from toolkit.ik.limits import LinearJointLimit


@pytest.mark.parametrize("solver", ["auto", "qrqp", "proxqp"])
@pytest.mark.slow
def test_omni_steps_along_its_parallelogram_end_exactly_within_it(solver):
    """Steps that track targets beyond the Omni's parallelogram limit ride on the row; each ends
    with the row's violation exactly 0 and within the box (before: 1e-11 outside in a third
    of such steps, reported ok)."""
    omni = toolkit.load_robot("omni")
    row = omni.joint_constraints[0]
    ik = toolkit.DifferentialIK(omni, solver=solver)
    rng = np.random.default_rng(0)
    on_row = 0
    for _ in range(40):
        q = rng.uniform(omni.lower, omni.upper)
        if row.violation(omni, q) > 0:
            continue
        target = omni.position(rng.uniform(omni.lower, omni.upper))
        for _ in range(25):
            step = ik.step(q, target, 0.01)
            q = step.q
            assert row.violation(omni, q) == 0.0 and omni.within_limits(q), (q, row.values(q))
            on_row += bool(np.min(np.abs(np.r_[row.values(q) - row.lower, row.values(q) - row.upper])) < 1e-9)
    assert on_row > 50  # the row was active in many of them


def test_pull_inside_moves_round_off_crossings_only():
    limit = LinearJointLimit([[0.0, 1.0, 1.0]], [-0.81], [1.25])
    q = np.array([0.3, 0.75, 0.5 + 3e-12])  # 3e-12 above the upper bound
    pulled = limit.pull_inside_values(q)
    assert limit.violation(None, pulled) == 0.0 and np.abs(pulled - q).max() < 1e-11
    far = np.array([0.3, 0.75, 0.6])  # 0.1 above: a real violation, left for the QP's report
    np.testing.assert_array_equal(limit.pull_inside_values(far), far)
    inside = np.array([0.3, 0.2, 0.1])
    np.testing.assert_array_equal(limit.pull_inside_values(inside), inside)
