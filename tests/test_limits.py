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


def test_a_six_joint_step_with_rows_solves_its_qp_in_each_of_its_stages():
    """UR5 pose steps with two keep-out planes and a coupled limit (qrqp's three stages: the box
    QP where no row binds, the hard QP where rows bind, the slack QP from outside a plane): each
    step's v is DAQP's exact solution of the step's own QP (the slack form's from outside), to
    1e-8 [rad/s]; every stage was met."""
    import daqp

    from toolkit.ik.qp import _numpy_slack_qp

    robot = toolkit.load_robot("tests/robots/ur5.urdf", tool="tool0")
    tool = toolkit.HalfSpace("tool", (0.0, 0.0, 1.0), 0.0)
    wrist = toolkit.HalfSpace("wrist_1_link", (1.0, 0.0, 0.0), 0.0)
    row = LinearJointLimit([[0.0, 1.0, 1.0, 0.0, 0.0, 0.0]], [-2.5], [0.4])
    constraints = [toolkit.JointLimits(), toolkit.VelocityLimits(), row, tool, wrist]
    ik = toolkit.DifferentialIK(robot, [toolkit.PoseTask("tool")], constraints, solver="qrqp", compiled=False)
    rng = np.random.default_rng(4)
    seen = {"free": 0, "binding": 0, "relaxed": 0}
    for _ in range(60):
        q = rng.uniform(-2.0, 2.0, 6)
        T = robot.fk(q)
        tool.offset = T[2, 3] + rng.uniform(-0.01, 0.03)
        wrist.offset = robot.frame("wrist_1_link", q)[0, 3] + rng.uniform(-0.01, 0.03)
        T[:3, 3] += rng.normal(0, 0.05, 3)
        qp = ik.qp(q, T, 0.01)
        step = ik.step(q, T, 0.01)
        if step.status == "relaxed":
            seen["relaxed"] += 1
            Ha, ga, Aa, la, ua, lx, ux = _numpy_slack_qp(
                qp.H, qp.g, qp.A, qp.lower_A, qp.upper_A, qp.lower, qp.upper
            )
            x, *_ = daqp.solve(Ha, ga, Aa, np.r_[ux, ua], np.r_[lx, la])
            expected = x[:6]
        else:
            x, _, flag, _ = daqp.solve(
                qp.H, qp.g, qp.A, np.r_[qp.upper, qp.upper_A], np.r_[qp.lower, qp.lower_A]
            )
            assert flag >= 1
            expected = x
            binding = np.min(np.abs(np.r_[qp.A @ x - qp.lower_A, qp.upper_A - qp.A @ x])) < 1e-9
            seen["binding" if binding else "free"] += 1
        np.testing.assert_allclose(step.v, expected, rtol=0, atol=1e-8)
    assert min(seen.values()) > 0, seen
