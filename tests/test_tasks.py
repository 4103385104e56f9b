"""Unit tests of the IK tasks (:mod:`toolkit.ik.tasks`): each residual and Jacobian, and the
refusals of their arguments and targets.

References: Pinocchio's model of the same file (frame placements, ``log3``, frame Jacobians in
``LOCAL_WORLD_ALIGNED``) and central finite differences of the residual the task builds.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

import toolkit
from toolkit.errors import InputError
from toolkit.ik.tasks import OrientationTask, PoseTask, PositionTask, PostureTask

H = 1e-6


@pytest.fixture(scope="module")
def puma() -> toolkit.Robot:
    return toolkit.load_robot("puma560")


def residual_function(task, robot) -> ca.Function:
    """The task's (e, J) as a function of (q, flat target), its parameters at their values."""
    q = ca.SX.sym("q", robot.dof)
    target = ca.SX.sym("t", task.target_size)
    e, J = task.residual(robot, q, target)
    return ca.Function("r", [q, target], [e, ca.densify(J)])


def evaluate(task, robot, q, target):
    e, J = residual_function(task, robot)(q, target)
    return np.array(e).ravel(), np.array(J)


def placement(robot, q, frame):
    model = robot.pinocchio()
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return model, data, model.getFrameId(frame)


def pin_jacobian(robot, q, frame) -> np.ndarray:
    model, data, fid = placement(robot, q, frame)
    return pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)


def fd(f, q) -> np.ndarray:
    return np.array([(f(q + H * e) - f(q - H * e)) / (2 * H) for e in np.eye(len(q))]).T


def some_q(robot, seed=2):
    return np.random.default_rng(seed).uniform(robot.lower, robot.upper)


# -- PositionTask -------------------------------------------------------------------------------
@pytest.mark.parametrize("frame", ["tool", "frame2"])
@pytest.mark.parametrize("axes", ["xyz", "xz", "y"])
def test_position_task_residual_and_jacobian(puma, frame, axes):
    task = PositionTask(frame, axes=axes)
    task.bind(puma)
    rows = ["xyz".index(a) for a in axes]
    q, target = some_q(puma), np.array([0.3, -0.2, 0.6])
    e, J = evaluate(task, puma, q, task.parse_target(puma, target, "target"))
    model, data, fid = placement(puma, q, frame)
    np.testing.assert_allclose(e, (target - data.oMf[fid].translation)[rows], atol=1e-12)
    np.testing.assert_allclose(J, pin_jacobian(puma, q, frame)[rows, :], atol=1e-12)
    # ė = −J q̇: J is minus the derivative of the error
    np.testing.assert_allclose(J, -fd(lambda x: evaluate(task, puma, x, target)[0], q), atol=1e-7)
    assert task.rows == len(axes)


@pytest.mark.parametrize("axes", ["", "xx", "xw", 3])
def test_position_task_refuses_bad_axes(axes):
    with pytest.raises(InputError) as info:
        PositionTask(axes=axes)
    assert info.value.field == "axes"


@pytest.mark.parametrize("value", [[0.1, 0.2], [0.1, 0.2, float("nan")], "abc"])
def test_position_task_target_refusals_name_the_field(puma, value):
    with pytest.raises(InputError) as info:
        PositionTask().parse_target(puma, value, "targets[0]")
    assert info.value.field == "targets[0]"


# -- OrientationTask ----------------------------------------------------------------------------
@pytest.mark.parametrize("frame", ["tool", "frame3"])
def test_orientation_task_residual_and_jacobian(puma, frame):
    task = OrientationTask(frame)
    task.bind(puma)
    q = some_q(puma)
    model, data, fid = placement(puma, q, frame)
    R = data.oMf[fid].rotation
    R_target = pin.exp3(np.array([0.3, -0.2, 0.5])) @ R
    e, J = evaluate(task, puma, q, task.parse_target(puma, R_target, "R"))
    np.testing.assert_allclose(e, pin.log3(R_target @ R.T), atol=1e-10)
    np.testing.assert_allclose(e, [0.3, -0.2, 0.5], atol=1e-10)
    np.testing.assert_allclose(J, pin_jacobian(puma, q, frame)[3:, :], atol=1e-10)
    # at the target (e = 0) the error's derivative is exactly −ω's Jacobian
    flat = task.parse_target(puma, R, "R")
    np.testing.assert_allclose(J, -fd(lambda x: evaluate(task, puma, x, flat)[0], q), atol=1e-6)


def test_orientation_target_is_flattened_column_by_column(puma):
    R = pin.exp3(np.array([0.1, 0.7, -0.4]))
    np.testing.assert_allclose(OrientationTask().parse_target(puma, R, "R"), R.ravel(order="F"))


@pytest.mark.parametrize(
    "value",
    [
        np.eye(4),
        2 * np.eye(3),
        np.diag([1.0, 1.0, -1.0]),  # orthogonal, det −1
        [[1, 0, 0], [0, 1, 0], [0, 0, float("nan")]],
        "eye",
    ],
)
def test_orientation_target_refusals_name_the_field(puma, value):
    with pytest.raises(InputError) as info:
        OrientationTask().parse_target(puma, value, "orientation")
    assert info.value.field == "orientation"


# -- PoseTask -----------------------------------------------------------------------------------
def test_pose_task_residual_and_jacobian(puma):
    w = 4.0
    task = PoseTask(orientation_weight=w)
    task.bind(puma)
    q = some_q(puma, seed=4)
    model, data, fid = placement(puma, q, "tool")
    M = data.oMf[fid]
    T = np.eye(4)
    T[:3, :3] = pin.exp3(np.array([-0.2, 0.1, 0.3])) @ M.rotation
    T[:3, 3] = M.translation + [0.01, -0.02, 0.03]
    e, J = evaluate(task, puma, q, task.parse_target(puma, T, "T"))
    np.testing.assert_allclose(e[:3], [0.01, -0.02, 0.03], atol=1e-12)
    np.testing.assert_allclose(e[3:], np.sqrt(w) * np.array([-0.2, 0.1, 0.3]), atol=1e-10)
    J_pin = pin_jacobian(puma, q, "tool")
    np.testing.assert_allclose(J[:3], J_pin[:3], atol=1e-12)
    np.testing.assert_allclose(J[3:], np.sqrt(w) * J_pin[3:], atol=1e-10)
    at = task.parse_target(puma, M.homogeneous, "T")
    np.testing.assert_allclose(J, -fd(lambda x: evaluate(task, puma, x, at)[0], q), atol=1e-6)
    norms = ca.Function("n", [], task.error_norms(ca.DM(e)))()
    assert float(norms["o0"]) == pytest.approx(np.linalg.norm(e[:3]))
    assert float(norms["o1"]) == pytest.approx(np.linalg.norm([-0.2, 0.1, 0.3]))


def test_pose_target_layout(puma):
    T = np.eye(4)
    T[:3, :3] = pin.exp3(np.array([0.2, 0.0, 0.1]))
    T[:3, 3] = [1.0, 2.0, 3.0]
    flat = PoseTask().parse_target(puma, T, "T")
    np.testing.assert_allclose(flat[:9], T[:3, :3].ravel(order="F"))
    np.testing.assert_allclose(flat[9:], [1.0, 2.0, 3.0])


def _bad_last_row() -> np.ndarray:
    T = np.eye(4)
    T[3, 0] = 0.5
    return T


def _inf_position() -> np.ndarray:
    T = np.eye(4)
    T[0, 3] = np.inf
    return T


def _not_rotation() -> np.ndarray:
    T = np.eye(4)
    T[0, 0] = 2.0
    return T


@pytest.mark.parametrize(
    "make", [lambda: np.eye(3), _bad_last_row, _inf_position, _not_rotation, lambda: "T"]
)
def test_pose_target_refusals_name_the_field(puma, make):
    with pytest.raises(InputError) as info:
        PoseTask().parse_target(puma, make(), "problem.target")
    assert info.value.field == "problem.target"


# -- PostureTask --------------------------------------------------------------------------------
def test_posture_task_residual_default_and_refusals(puma):
    task = PostureTask(weight=1e-3)
    task.bind(puma)
    assert task.rows == task.target_size == puma.dof
    q = some_q(puma)
    target = some_q(puma, seed=9)
    e, J = evaluate(task, puma, q, target)
    np.testing.assert_allclose(e, target - q, atol=1e-15)
    np.testing.assert_allclose(J, np.eye(puma.dof))
    np.testing.assert_allclose(task.default_target(puma), (puma.lower + puma.upper) / 2)
    with pytest.raises(InputError) as info:
        task.parse_target(puma, [0.0, 1.0], "q_target")
    assert info.value.field == "q_target"
    with pytest.raises(InputError) as info:
        task.bind(toolkit.load_robot("phantom"))
    assert info.value.field == "tasks"


def test_posture_q_ref_is_checked_against_the_arm(puma):
    task = PostureTask(q_ref=[0.0, 0.1, 0.2])
    with pytest.raises(InputError) as info:
        task.bind(puma)
    assert info.value.field == "q_ref"
    ref = np.arange(6) * 0.1
    task = PostureTask(q_ref=ref)
    task.bind(puma)
    np.testing.assert_allclose(task.default_target(puma), ref)


# -- parameters and frames ----------------------------------------------------------------------
@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: PositionTask(weight=-1.0), "weight"),
        (lambda: PositionTask(gain=0.0), "gain"),
        (lambda: PositionTask(gain=1.5), "gain"),
        (lambda: OrientationTask(weight=float("nan")), "weight"),
        (lambda: PoseTask(orientation_weight=0.0), "orientation_weight"),
        (lambda: PostureTask(gain=2.0), "gain"),
    ],
)
def test_bad_parameters_name_the_field(make, field):
    with pytest.raises(InputError) as info:
        make()
    assert info.value.field == field


def test_a_parameter_set_later_is_checked_and_used(puma):
    task = PositionTask()
    with pytest.raises(InputError) as info:
        task.gain = 3.0
    assert info.value.field == "gain"
    task = PoseTask(orientation_weight=1.0)
    task.orientation_weight = 9.0
    q = some_q(puma)
    T = puma.fk(q).copy()
    T[:3, :3] = pin.exp3(np.array([0.0, 0.0, 0.1])) @ T[:3, :3]
    e, _ = evaluate(task, puma, q, task.parse_target(puma, T, "T"))
    np.testing.assert_allclose(e[3:], [0.0, 0.0, 0.3], atol=1e-10)


@pytest.mark.parametrize("task", [PositionTask("hand"), OrientationTask("frame9"), PoseTask("world")])
def test_unknown_frame_is_refused_at_bind_listing_the_frames(puma, task):
    with pytest.raises(InputError) as info:
        task.bind(puma)
    assert info.value.field == "frame"
    assert "frame6" in str(info.value) and "tool" in str(info.value)
