"""The rows forms behind solve_ik_batch's stalls: closed-form solutions, restarts and null-motion
escapes for many targets at once, against the one-target functions they stand for."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import toolkit
from toolkit.batch import kinematics_batch
from toolkit.batch.restarts import closed_form_restarts, closed_form_rows
from toolkit.closed_form import phantom as phantom_family
from toolkit.ik.escape import escape_motion, escape_motions
from toolkit.ik.limits import HalfSpace, JointLimits, LinearJointLimit, VelocityLimits, default_constraints
from toolkit.ik.solve import closed_form_restart
from toolkit.ik.solve.strategies import nearest_closed_form_solution

from .conftest import random_q


@pytest.fixture(scope="module", params=["phantom", "omni", "rrpr"])
def arm(request) -> toolkit.Robot:
    return toolkit.load_robot(request.param)


def _points_and_hints(robot, n=600, seed=3):
    """Reachable points, points pushed off them (some out of reach), and the points of a
    stretched elbow (a solution met twice)."""
    rng = np.random.default_rng(seed)
    points = kinematics_batch(robot, random_q(robot, n, seed), "position")["position"]
    points[: n // 4] += rng.normal(0.0, 0.05, (n // 4, 3))
    hints = random_q(robot, n, seed + 1)
    return points, hints


def _same_sets(found, expected, tol=1e-12):
    assert len(found) == len(expected)
    for s in expected:
        assert np.abs(found - s).max(axis=1).min() <= tol


def test_closed_form_rows_are_robot_ik(arm):
    points, hints = _points_and_hints(arm)
    Q, ok = closed_form_rows(arm, points, hints)
    for i in range(len(points)):
        _same_sets(Q[i][ok[i]], arm.ik(points[i], q_hint=hints[i]))
    assert ok.any(axis=1).mean() > 0.3 and not ok.all()  # some points have none


def test_closed_form_rows_without_a_rows_form_loop_over_solve(phantom, monkeypatch):
    points, hints = _points_and_hints(phantom, n=100)
    monkeypatch.delattr(phantom_family, "solve_rows")
    Q, ok = closed_form_rows(phantom, points, hints)
    for i in range(len(points)):
        _same_sets(Q[i][ok[i]], phantom.ik(points[i], q_hint=hints[i]))


def test_a_solution_on_a_boundary_counts_once(phantom):
    q = np.array([[0.2, 0.6, 0.0]])  # the elbow stretched: both elbows give this q
    Q, ok = closed_form_rows(phantom, phantom.position(q[0])[None], q)
    assert ok.sum() == len(phantom.ik(phantom.position(q[0]), q_hint=q[0])) == 1
    assert np.abs(Q[0][ok[0]][0] - q[0]).max() <= 1e-7


def test_closed_form_restarts_are_solve_iks(arm):
    points, starts = _points_and_hints(arm, seed=7)
    constraints = default_constraints(arm)
    q, found = closed_form_restarts(arm, points, starts, constraints)
    for i in range(len(points)):
        expected = closed_form_restart(arm, points[i], starts[i], constraints)
        assert found[i] == (expected is not None), i
        if expected is not None:
            assert np.abs(q[i] - expected).max() <= 1e-12, i


def _reach_by_pinocchio(path: Path, robot, Q: np.ndarray, ok: np.ndarray, poses, generating) -> None:
    """Every solution found reaches its pose by Pinocchio's own FK of the URDF (1e-9 m and
    rad) within the limits; rows 60 on (poses of ``generating``) hold their configuration,
    modulo 2π. Independent of the closed form's code."""
    model = pin.buildModelFromUrdf(str(path))
    data, fid = model.createData(), model.getFrameId("tool0")
    for i in range(len(poses)):
        for q in Q[i][ok[i]]:
            assert robot.within_limits(q)
            pin.framesForwardKinematics(model, data, q)
            reached = data.oMf[fid]
            assert np.linalg.norm(reached.translation - poses[i][:3, 3]) <= 1e-9, i
            assert np.linalg.norm(pin.log3(reached.rotation.T @ poses[i][:3, :3])) <= 1e-9, i
        if i >= 60:
            turns = (Q[i][ok[i]] - generating[i] + np.pi) % (2 * np.pi) - np.pi
            assert np.abs(turns).max(axis=1).min() <= 1e-7, i


def test_closed_form_rows_of_poses_are_robot_ik():
    """UR5 poses (over one full compiled chunk and a padded rest, some pushed out of reach): each
    row's solutions are ``robot.ik``'s, the restart ``solve_ik``'s nearest solution."""
    path = Path(__file__).parent / "robots" / "ur5.urdf"
    ur5 = toolkit.load_robot(path, tool="tool0")
    rng = np.random.default_rng(9)
    generating = random_q(ur5, 300, seed=9)
    poses = kinematics_batch(ur5, generating, "fk")["fk"]
    poses[:60, :3, 3] += rng.normal(0.0, 0.4, (60, 3))
    hints = random_q(ur5, 300, seed=10)
    Q, ok = closed_form_rows(ur5, poses, hints)
    _reach_by_pinocchio(path, ur5, Q, ok, poses, generating)
    constraints = default_constraints(ur5)
    q, found = closed_form_restarts(ur5, poses, hints, constraints)
    for i in range(len(poses)):
        _same_sets(Q[i][ok[i]], ur5.ik(poses[i], q_hint=hints[i]))
        expected = nearest_closed_form_solution(ur5, poses[i], hints[i], constraints)
        assert found[i] == (expected is not None), i
        if expected is not None:
            assert np.abs(q[i] - expected).max() <= 1e-12, i
    assert ok[60:].any(axis=1).all() and not ok[:60].any(axis=1).all()


def test_wrap_into_limits_rows_wraps_by_two_pi_and_refuses_what_stays_outside(arm):
    q = random_q(arm, 50, seed=9)
    revolute = np.array([j.revolute for j in arm.description.joints])
    turns = np.random.default_rng(9).integers(-3, 4, q.shape) * revolute
    wrapped, inside = arm.wrap_into_limits_rows(q + 2 * np.pi * turns)
    assert inside.all() and np.abs(wrapped - q).max() <= 1e-12
    beyond = q.copy()
    beyond[:, 0] = arm.upper[0] + 0.05 if not revolute[0] or arm.upper[0] - arm.lower[0] < 6 else np.nan
    assert not arm.wrap_into_limits_rows(beyond)[1].any()


def test_rows_violations_are_each_rows_violation(phantom):
    q = np.random.default_rng(4).uniform(phantom.lower - 0.3, phantom.upper + 0.3, (200, 3))
    for c in (
        JointLimits(),
        VelocityLimits(),
        LinearJointLimit([[0.0, 1.0, 1.0], [1.0, 0.0, -0.5]], [-0.5, -1.0], [1.5, 0.4]),
        HalfSpace("tool", (0.0, 0.3, 1.0), 0.2),
    ):
        expected = [c.violation(phantom, row) for row in q]
        assert np.abs(c.violations(phantom, q) - expected).max() <= 1e-15, c
        assert np.any(c.violations(phantom, q) > 0) or isinstance(c, VelocityLimits)


def _singular_starts(robot, rng, n):
    """Starts on the singular sets (the PHANTOM's stretched or folded elbow and A = 0; the
    RRPR's d3 = 0), targets near them (some along the lost direction, some not)."""
    q = random_q(robot, n, seed=int(rng.integers(1 << 30)))
    if robot.name == "rrpr":
        q[:, 2] = 0.0
    else:
        q[: n // 2, 2] = 0.0 if robot.name == "phantom" else 1.5  # the elbow stretched
        L2, L3 = robot.description.params["L2"], robot.description.params["L3"]
        t3 = q[n // 2 :, 2] - (0.0 if robot.name == "phantom" else 1.5)
        # A = L2 cos θ2 + L3 cos(θ2 + θ3) = 0: θ2 from θ3 (where it has a solution in range)
        q[n // 2 :, 1] = np.arctan2(L2 + L3 * np.cos(t3), L3 * np.sin(t3))
    q = np.clip(q, robot.lower, robot.upper)
    p = kinematics_batch(robot, q, "position")["position"]
    targets = p + rng.normal(0.0, 0.01, p.shape)
    return q, targets


def test_escape_motions_are_escape_motion(arm):
    rng = np.random.default_rng(21)
    q, targets = _singular_starts(arm, rng, 300)
    J = np.array([arm.jacobian(row) for row in q])
    directions, needed, found = escape_motions(
        arm, q, targets, lambda rows: np.array([arm.position(r) for r in rows]), J
    )
    hits = 0
    for i in range(len(q)):
        expected = escape_motion(arm, q[i], targets[i])
        assert found[i] == (expected is not None), i
        if expected is not None:
            hits += 1
            assert np.abs(directions[i] - expected[0]).max() <= 1e-12, i
            assert abs(needed[i] - expected[1]) <= 1e-9 * expected[1], i
    assert 0 < hits < len(q)  # both answers occur
