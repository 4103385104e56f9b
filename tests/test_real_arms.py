"""The UR5 and the Panda from example-robot-data (kinematic copies in tests/robots/, their
meshes removed): loaded as a user loads them, against Pinocchio's own reading of each file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import toolkit
from toolkit.ik.diffik import REGULARIZATION as MU0  # μ0 / L², the step's setting

from .conftest import random_q

ROBOTS = Path(__file__).parent / "robots"
ARMS = {"ur5": "tool0", "panda": "panda_hand"}
REGULAR = {  # configurations well away from singularities (σ_min 0.2 of the pose Jacobian)
    "ur5": [0.1, -1.2, 1.5, -0.8, 1.4, 0.3],
    "panda": [0.1, -0.4, 0.1, -2.0, 0.1, 1.8, 0.5],
}


@pytest.fixture(scope="module", params=sorted(ARMS))
def arm(request) -> tuple[toolkit.Robot, Path, str]:
    path = ROBOTS / f"{request.param}.urdf"
    return toolkit.load_robot(path, tool=ARMS[request.param]), path, ARMS[request.param]


def _full_q(model: pin.Model, robot: toolkit.Robot, q: np.ndarray) -> np.ndarray:
    """Pinocchio's configuration of its whole model: the chain's joints at q, the rest (the
    Panda's fingers) at their neutral values."""
    full = pin.neutral(model)
    for name, value in zip(robot.joint_names, q):
        full[model.joints[model.getJointId(name)].idx_q] = value
    return full


def test_kinematics_and_gravity_match_pinocchio_reading_the_file(arm):
    robot, path, tool = arm
    model = pin.buildModelFromUrdf(str(path))
    model.gravity.linear = np.array([0.0, 0.0, -robot.description.gravity])
    data = model.createData()
    fid = model.getFrameId(tool)
    columns = [model.joints[model.getJointId(n)].idx_v for n in robot.joint_names]
    for q in random_q(robot, 100):
        qf = _full_q(model, robot, q)
        pin.computeJointJacobians(model, data, qf)
        pin.framesForwardKinematics(model, data, qf)
        np.testing.assert_allclose(robot.fk(q), data.oMf[fid].homogeneous, atol=1e-12)
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:, columns]
        np.testing.assert_allclose(robot.jacobian(q), J[:3], atol=1e-12)
        g = pin.computeGeneralizedGravity(model, data, qf)[columns]
        np.testing.assert_allclose(robot.gravity(q), g, atol=1e-10)


@pytest.mark.slow
def test_pose_ik_reaches_poses_of_random_configurations(arm):
    """solve_ik on 40 poses of random configurations: each answer within the limits, reaching
    the pose by Pinocchio's FK to 1e-6 m and 1e-5 rad."""
    robot, path, tool = arm
    model = pin.buildModelFromUrdf(str(path))
    data, fid = model.createData(), model.getFrameId(tool)
    misses = 0
    for q in random_q(robot, 40, seed=7):
        T = robot.fk(q)
        result = toolkit.solve_ik(robot, T)
        if not result.converged:
            misses += 1
            continue
        assert robot.within_limits(result.q, tol=1e-12)
        pin.framesForwardKinematics(model, data, _full_q(model, robot, result.q))
        reached = data.oMf[fid]
        assert np.linalg.norm(reached.translation - T[:3, 3]) <= 1e-6
        assert np.linalg.norm(pin.log3(reached.rotation.T @ T[:3, :3])) <= 1e-5
    assert misses <= 1


def _pinocchio_pose(model, data, fid, robot, q):
    """(T, J): the tool frame's pose and its 6 × n Jacobian (linear, then angular; world axes)."""
    qf = _full_q(model, robot, q)
    pin.computeJointJacobians(model, data, qf)
    pin.framesForwardKinematics(model, data, qf)
    columns = [model.joints[model.getJointId(n)].idx_v for n in robot.joint_names]
    J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:, columns]
    return data.oMf[fid].homogeneous, J


@pytest.mark.slow
def test_a_pose_step_is_its_qp_written_out(arm):
    """Steps of a pose task along a 1 cm circle: v = (JᵀJ + μ0 I)⁻¹ Jᵀ e / dt with Pinocchio's J
    and e = (p* − p, log(R* Rᵀ)) where no limit binds and σ_min ≥ ε (no damping); σ_min is
    numpy's; step_fast gives the same q."""
    robot, path, tool = arm
    model = pin.buildModelFromUrdf(str(path))
    data, fid = model.createData(), model.getFrameId(tool)
    ik = toolkit.DifferentialIK(robot, [toolkit.PoseTask("tool")])
    L, dt = robot.characteristic_length, 1e-3
    q = np.array(REGULAR[robot.name])
    checked = 0
    for a in np.linspace(0.0, 2 * np.pi, 40):
        T, J = _pinocchio_pose(model, data, fid, robot, q)
        target = T.copy()
        target[:3, 3] += 2e-6 * np.array([np.cos(a), np.sin(a), 0.5])
        step = ik.step(q, target, dt)
        s = np.linalg.svd(J, compute_uv=False)
        np.testing.assert_allclose(step.sigma_min, s.min(), rtol=1e-10)
        e = np.concatenate([target[:3, 3] - T[:3, 3], pin.log3(target[:3, :3] @ T[:3, :3].T)])
        v = np.linalg.solve(J.T @ J + MU0 * L * L * np.eye(robot.dof), J.T @ e / dt)
        if s.min() >= ik.settings.sigma_threshold and np.all(np.abs(v) < robot.velocity_limit):
            np.testing.assert_allclose(step.v, v, rtol=0, atol=1e-9 * max(1.0, np.abs(v).max()))
            checked += 1
        np.testing.assert_array_equal(ik.step_fast(q, target, dt), step.q)
        q = step.q
    assert checked >= 30


def test_near_a_wrist_singularity_the_step_is_damped_and_its_sigma_exact():
    robot = toolkit.load_robot(ROBOTS / "ur5.urdf", tool="tool0")
    ik = toolkit.DifferentialIK(robot, [toolkit.PoseTask("tool")])
    q = np.array([0.1, -1.2, 1.5, -0.8, 1e-4, 0.3])  # θ5 ≈ 0: wrist axes 4 and 6 aligned
    T = robot.fk(q)
    T[:3, 3] += [1e-4, 0.0, 0.0]
    step = ik.step(q, T, 1e-3)
    J = np.vstack([robot.jacobian(q), np.asarray(robot.casadi.jacobian_pose(q))[3:]])
    sigma = np.linalg.svd(J, compute_uv=False).min()
    assert sigma < ik.settings.sigma_threshold and step.damping > 0
    np.testing.assert_allclose(step.sigma_min, sigma, rtol=0, atol=1e-10)  # from the Gram matrix: absolute


def test_pose_targets_that_are_not_transforms_are_refused(arm):
    robot, _, _ = arm
    ik = toolkit.DifferentialIK(robot, [toolkit.PoseTask("tool")])
    q = (robot.lower + robot.upper) / 2
    bad = robot.fk(q)
    bad[:3, :3] *= 1.001  # not a rotation
    with pytest.raises(toolkit.InputError, match="not a rotation"):
        ik.step(q, bad, 1e-3)
    assert np.isnan(ik.step_fast(q, bad, 1e-3)).all()  # step_fast checks nothing: NaN, never a q
    with pytest.raises(toolkit.InputError, match="4 × 4"):
        ik.step_fast(q, robot.fk(q)[:3], 1e-3)


def test_the_default_budget_reaches_a_panda_pose_that_300_iterations_miss():
    """A Panda pose whose search from this start stalls 8 times in 300 iterations: the default
    budget (DEFAULT_MAX_ITERATIONS) reaches it, by Pinocchio's FK to 1e-6 m and 1e-5 rad."""
    path = ROBOTS / "panda.urdf"
    robot = toolkit.load_robot(path, tool="panda_hand")
    q = [0.4812947474803435, 0.4638466748335017, 0.7181973195229459, -0.3282105584539279]
    q += [-0.005584444172318737, 3.349362233521082, 1.9620574053684678]
    start = [-2.786514583481876, 1.2636646676826926, 2.4115678485922873, -0.14016035489690326]
    start += [-0.9245897501329019, 0.516703373584137, -1.4596783313606536]
    T = robot.fk(q)
    assert not toolkit.solve_ik(robot, T, start, max_iterations=300).converged
    result = toolkit.solve_ik(robot, T, start)
    assert result.converged and 300 < result.iterations <= toolkit.ik.solve.DEFAULT_MAX_ITERATIONS
    assert robot.within_limits(result.q, tol=1e-12)
    model = pin.buildModelFromUrdf(str(path))
    data, fid = model.createData(), model.getFrameId("panda_hand")
    pin.framesForwardKinematics(model, data, _full_q(model, robot, result.q))
    assert np.linalg.norm(data.oMf[fid].translation - T[:3, 3]) <= 1e-6
    assert np.linalg.norm(pin.log3(data.oMf[fid].rotation.T @ T[:3, :3])) <= 1e-5


def _free_null_gap(J: np.ndarray, gap: np.ndarray, free: np.ndarray) -> float:
    """|N_F gap_F|: the part of ``gap`` on the free joints that moves along the answers (the
    null space of their Jacobian columns); 0 at a nearest answer (KKT, limits held fixed)."""
    JF = J[:, free]
    N = np.eye(JF.shape[1]) - np.linalg.pinv(JF) @ JF
    return float(np.linalg.norm(N @ gap[free]))


def test_the_nearest_answer_of_the_panda_is_the_nearest_to_q0():
    """``redundancy="nearest"`` on 16 Panda poses: the answer reaches the pose by Pinocchio's
    FK, lies within the limits, is no farther from q0 than the first answer, and meets the
    KKT conditions of min ‖q − q0‖ by Pinocchio's Jacobian: q − q0 has no part along the
    answers (the null space of the free joints' columns), at 1e-6 rad."""
    path = ROBOTS / "panda.urdf"
    robot = toolkit.load_robot(path, tool="panda_hand")
    model = pin.buildModelFromUrdf(str(path))
    data, fid = model.createData(), model.getFrameId("panda_hand")
    columns = [model.joints[model.getJointId(n)].idx_v for n in robot.joint_names]
    rng = np.random.default_rng(41)
    nearer = 0
    for q_true in random_q(robot, 16):
        T = robot.fk(q_true)
        q0 = np.clip(q_true + rng.normal(0, 0.4, robot.dof), robot.lower, robot.upper)
        first = toolkit.solve_ik(robot, T, q0)
        best = toolkit.solve_ik(robot, T, q0, redundancy="nearest")
        assert first.converged and best.converged
        assert robot.within_limits(best.q)
        qf = _full_q(model, robot, best.q)
        pin.computeJointJacobians(model, data, qf)
        pin.framesForwardKinematics(model, data, qf)
        reached = data.oMf[fid]
        assert np.linalg.norm(reached.translation - T[:3, 3]) <= 1e-9
        assert np.linalg.norm(pin.log3(reached.rotation.T @ T[:3, :3])) <= 1e-8
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:, columns]
        free = (best.q > robot.lower + 1e-9) & (best.q < robot.upper - 1e-9)
        assert _free_null_gap(J, best.q - q0, free) <= 1e-6
        gap_first, gap_best = np.linalg.norm(first.q - q0), np.linalg.norm(best.q - q0)
        assert gap_best <= gap_first + 1e-12
        nearer += gap_best < gap_first - 1e-6
    assert nearer >= 8  # the first answer is seldom the nearest


def test_nearest_is_refused_with_tasks_of_ones_own():
    robot = toolkit.load_robot(ROBOTS / "panda.urdf", tool="panda_hand")
    with pytest.raises(toolkit.InputError, match="without tasks") as info:
        toolkit.solve_ik(robot, robot.fk(np.zeros(7)), tasks=[toolkit.PoseTask()], redundancy="nearest")
    assert info.value.field == "redundancy"
    with pytest.raises(toolkit.InputError, match="first, nearest"):
        toolkit.solve_ik(robot, robot.fk(np.zeros(7)), redundancy="closest")


def test_nearest_is_refused_on_an_arm_with_coupled_limits():
    """The walk keeps the joint box only: an arm whose file has coupled joint_constraints (the
    bundled Omni) is refused in one line rather than answered outside them."""
    omni = toolkit.load_robot("omni")
    assert omni.joint_constraints
    with pytest.raises(toolkit.InputError, match="joint_constraints") as info:
        toolkit.solve_ik(omni, omni.position([0.0, 0.5, 0.5]), redundancy="nearest")
    assert info.value.field == "redundancy"
