"""The QP of one IK step (toolkit.ik.formulation), against numpy written out from Pinocchio.

Every expected H, g and box below is built from Pinocchio's own frame Jacobian and forward
kinematics of the bundled arms, by the formulas of the module docstring: H = Σ w JᵀJ +
(λ² + μ0) I + w_b I, g = −Σ w Jᵀ k e/dt − w_b v_b, the box from the speed and joint limits
clipped into each other, Chiaverini's λ² below ε, and the full IK's displacement form.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import toolkit
from toolkit.ik.formulation import Formulation, Problem, StepSettings
from toolkit.ik.limits import JointLimits, VelocityLimits
from toolkit.ik.tasks import PositionTask

ARMS = ["phantom", "puma560"]


@pytest.fixture(scope="module", params=ARMS)
def arm(request):
    return toolkit.load_robot(request.param)


def pin_point(robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(tool point [m, world], its 3 × n Jacobian) from Pinocchio alone."""
    model = robot.pinocchio()
    data = model.createData()
    fid = model.getFrameId("tool")
    pin.framesForwardKinematics(model, data, q)
    p = data.oMf[fid].translation.copy()
    J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
    return p, J


def inside(robot, rng) -> np.ndarray:
    """A configuration well inside the joint limits."""
    lo, hi = robot.lower, robot.upper
    return lo + (hi - lo) * rng.uniform(0.2, 0.8, robot.dof)


def regular(robot, rng, tasks_sigma) -> np.ndarray:
    """A configuration inside the limits where σ_min of the stacked Jacobian is not small."""
    L = robot.characteristic_length
    for _ in range(200):
        q = inside(robot, rng)
        if tasks_sigma(q) > 0.1 * L:
            return q
    raise AssertionError("no regular configuration found")


def sigma_min(J: np.ndarray) -> float:
    return float(np.linalg.svd(J, compute_uv=False)[-1])


def test_h_and_g_of_one_weighted_position_task(arm):
    rng = np.random.default_rng(11)
    L = arm.characteristic_length
    w, k, dt = 2.5, 0.6, 0.01
    ik = toolkit.DifferentialIK(
        arm,
        [PositionTask("tool", weight=w, gain=k)],
        [JointLimits(), VelocityLimits()],
        compiled=False,
        sigma_threshold=1e-6 * L,  # σ_min ≥ ε here: no damping
    )
    mu0 = ik.settings.regularization
    assert 0 < mu0 < 1e-6 * L * L
    for _ in range(5):
        q = regular(arm, rng, lambda q: sigma_min(np.sqrt(w) * pin_point(arm, q)[1]))
        p, J = pin_point(arm, q)
        target = p + rng.normal(0, 0.05 * L, 3)
        qp = ik.qp(q, target, dt)
        e = target - p
        np.testing.assert_allclose(qp.H, w * J.T @ J + mu0 * np.eye(arm.dof), rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(qp.g, -w * J.T @ (k * e / dt), rtol=1e-9, atol=1e-10)
        assert qp.A.shape == (0, arm.dof)


def test_two_tasks_sum_their_terms():
    robot = toolkit.load_robot("puma560")
    rng = np.random.default_rng(3)
    L = robot.characteristic_length
    tasks = [PositionTask("tool", weight=2.0, gain=0.5), PositionTask("tool", weight=3.0, gain=1.0, axes="z")]
    # ε = L: σ_min's round-off (a Gram matrix's: √ε_machine σ_max ≈ 1e-9) is nothing beside it
    ik = toolkit.DifferentialIK(robot, tasks, [JointLimits()], compiled=False, sigma_threshold=L)
    mu0 = ik.settings.regularization
    for _ in range(3):
        q = inside(robot, rng)
        p, J = pin_point(robot, q)
        t1, t2 = p + rng.normal(0, 0.05, 3), p + rng.normal(0, 0.05, 3)
        qp = ik.qp(q, [t1, t2], 0.02)
        Jz = J[2:3]
        H = 2.0 * J.T @ J + 3.0 * Jz.T @ Jz + mu0 * np.eye(6)
        g = -2.0 * J.T @ (0.5 * (t1 - p) / 0.02) - 3.0 * Jz.T @ ((t2 - p)[2:] / 0.02)
        stacked = np.vstack([np.sqrt(2.0) * J, np.sqrt(3.0) * Jz])
        # 4 × 6 of rank 3 (the z row twice): σ_min, the 4th singular value, is 0, so damped
        s, eps, lam_max = sigma_min(stacked), ik.sigma_threshold, ik.damping
        assert s < 1e-9 * L
        lam2 = lam_max**2 * (1 - (s / eps) ** 2)
        np.testing.assert_allclose(qp.H, H + lam2 * np.eye(6), rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(qp.g, g, rtol=1e-9, atol=1e-9)


def test_chiaverini_damping_below_the_threshold(arm):
    rng = np.random.default_rng(5)
    L = arm.characteristic_length
    w, lam_max, eps = 1.5, 0.2 * L, 10.0 * L  # ε far above every σ_min: always damped
    ik = toolkit.DifferentialIK(
        arm,
        [PositionTask("tool", weight=w)],
        [JointLimits()],
        compiled=False,
        damping=lam_max,
        sigma_threshold=eps,
    )
    mu0 = ik.settings.regularization
    for _ in range(5):
        q = inside(arm, rng)
        p, J = pin_point(arm, q)
        s = sigma_min(np.sqrt(w) * J)
        assert s < eps
        lam2 = lam_max**2 * (1 - (s / eps) ** 2)
        qp = ik.qp(q, p + 0.01, 0.01)
        np.testing.assert_allclose(qp.H, w * J.T @ J + (lam2 + mu0) * np.eye(arm.dof), rtol=1e-9, atol=1e-12)
        assert lam2 > 0.5 * lam_max**2  # the damping is there, and large


def test_damping_is_zero_at_and_above_the_threshold():
    robot = toolkit.load_robot("phantom")
    rng = np.random.default_rng(8)
    q = regular(robot, rng, lambda q: sigma_min(pin_point(robot, q)[1]))
    p, J = pin_point(robot, q)
    s = sigma_min(J)
    ik = toolkit.DifferentialIK(robot, [PositionTask()], [], compiled=False, damping=1.0, sigma_threshold=s)
    mu0 = ik.settings.regularization
    np.testing.assert_allclose(ik.qp(q, p, 0.01).H, J.T @ J + mu0 * np.eye(3), rtol=1e-9, atol=1e-12)
    ik.sigma_threshold = 1.01 * s  # just above: λ² = λ_max² (1 − (1/1.01)²)
    lam2 = 1.0 - (1 / 1.01) ** 2
    np.testing.assert_allclose(ik.qp(q, p, 0.01).H, J.T @ J + (lam2 + mu0) * np.eye(3), rtol=1e-7, atol=1e-12)


def test_bias_terms_add_to_h_and_g():
    robot = toolkit.load_robot("puma560")
    rng = np.random.default_rng(9)
    L = robot.characteristic_length
    ik = toolkit.DifferentialIK(
        robot, [PositionTask()], [JointLimits()], compiled=False, sigma_threshold=1e-6 * L
    )
    q = inside(robot, rng)
    p, J = pin_point(robot, q)
    target = p + np.array([0.01, -0.02, 0.03])
    targets = np.zeros(ik.problem.target_size)
    ik.problem.write_targets(target, targets)
    vb, wb, dt = rng.normal(size=6), 0.7, 0.01
    d = ik.form.expressions(q, dt, targets, vb, wb, ik.problem.values())
    mu0 = ik.settings.regularization
    H = J.T @ J + (mu0 + wb) * np.eye(6)
    g = -J.T @ ((target - p) / dt) - wb * vb
    np.testing.assert_allclose(np.array(d["H"]), H, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(np.array(d["g"]).ravel(), g, rtol=1e-9, atol=1e-9)


def test_box_from_speed_and_joint_limits(arm):
    rng = np.random.default_rng(13)
    scale, dt = 0.5, 0.05
    ik = toolkit.DifferentialIK(arm, [PositionTask()], [JointLimits(), VelocityLimits(scale)], compiled=False)
    vmax = scale * arm.velocity_limit
    lo, hi = arm.lower, arm.upper
    for _ in range(5):
        q = inside(arm, rng)
        q[0] = hi[0] - 0.3 * vmax[0] * dt  # near the upper limit: that bound binds before the speed
        qp = ik.qp(q, arm.position(q), dt)
        np.testing.assert_allclose(qp.lower, np.clip((lo - q) / dt, -vmax, vmax), rtol=1e-12)
        np.testing.assert_allclose(qp.upper, np.clip((hi - q) / dt, -vmax, vmax), rtol=1e-12)
        assert qp.upper[0] == pytest.approx(0.3 * vmax[0])
        assert np.all(qp.lower <= qp.upper)


def test_a_start_outside_its_limits_moves_back_at_full_speed(arm):
    dt = 0.01
    ik = toolkit.DifferentialIK(arm, [PositionTask()], [JointLimits(), VelocityLimits()], compiled=False)
    vmax = arm.velocity_limit
    q = (arm.lower + arm.upper) / 2
    q[0] = arm.upper[0] + 0.5  # far above: both bounds of the joint are below −vmax before clipping
    q[-1] = arm.lower[-1] - 0.5  # far below
    qp = ik.qp(q, arm.position(q), dt)
    assert qp.lower[0] == qp.upper[0] == pytest.approx(-vmax[0])
    assert qp.lower[-1] == qp.upper[-1] == pytest.approx(vmax[-1])
    step = ik.step(q, arm.position(q), dt)
    assert step.v[0] == pytest.approx(-vmax[0], rel=1e-6)
    assert step.v[-1] == pytest.approx(vmax[-1], rel=1e-6)


def test_box_with_one_kind_of_limit_only():
    robot = toolkit.load_robot("puma560")
    q, dt = np.full(6, 0.3), 0.02
    joints = toolkit.DifferentialIK(robot, [PositionTask()], [JointLimits()], compiled=False)
    qp = joints.qp(q, robot.position(q), dt)
    np.testing.assert_allclose(qp.lower, (robot.lower - q) / dt, rtol=1e-12)
    np.testing.assert_allclose(qp.upper, (robot.upper - q) / dt, rtol=1e-12)
    speeds = toolkit.DifferentialIK(robot, [PositionTask()], [VelocityLimits(0.25)], compiled=False)
    qp = speeds.qp(q, robot.position(q), dt)
    np.testing.assert_allclose(qp.lower, -0.25 * robot.velocity_limit, rtol=1e-12)
    np.testing.assert_allclose(qp.upper, 0.25 * robot.velocity_limit, rtol=1e-12)


def displacement_expressions(robot, q, target, *, mu, trust, mu0, weight=1.0, gain=1.0):
    settings = StepSettings(0.3, 0.1, mu0, levenberg_marquardt=mu, trust=trust, displacement=True)
    problem = Problem(
        robot, [PositionTask(weight=weight, gain=gain)], [JointLimits(), VelocityLimits()], settings
    )
    form = Formulation(problem)
    targets = np.zeros(problem.target_size)
    problem.write_targets(target, targets)
    d = form.expressions(q, 1.0, targets, np.zeros(robot.dof), 0.0, problem.values())
    return {key: np.array(value) for key, value in d.items()}


def test_displacement_form_levenberg_marquardt_and_trust_region(arm):
    rng = np.random.default_rng(21)
    mu, trust, mu0, w, k = 0.3, 0.05, 1e-9, 2.0, 0.8
    for _ in range(4):
        q = inside(arm, rng)
        q[0] = arm.upper[0] - 0.01  # the joint limit binds inside the trust region
        p, J = pin_point(arm, q)
        target = p + rng.normal(0, 0.1, 3)
        e = target - p
        d = displacement_expressions(arm, q, target, mu=mu, trust=trust, mu0=mu0, weight=w, gain=k)
        lam2 = mu * e @ e  # Levenberg–Marquardt, not Chiaverini (whose λ_max = 0.3, ε = 0.1)
        np.testing.assert_allclose(
            d["H"], w * J.T @ J + (lam2 + mu0) * np.eye(arm.dof), rtol=1e-9, atol=1e-12
        )
        np.testing.assert_allclose(d["g"].ravel(), -w * J.T @ (k * e), rtol=1e-9, atol=1e-12)
        lb = np.clip(arm.lower - q, -trust, trust)  # dt = 1 and the trust region, no speed limits
        ub = np.clip(arm.upper - q, -trust, trust)
        np.testing.assert_allclose(d["lb"].ravel(), lb, rtol=1e-12)
        np.testing.assert_allclose(d["ub"].ravel(), ub, rtol=1e-12)
        assert d["ub"].ravel()[0] == pytest.approx(0.01)
        np.testing.assert_allclose(d["damping"].ravel(), [lam2], rtol=1e-9)


def test_displacement_form_without_a_trust_region_is_the_joint_box():
    robot = toolkit.load_robot("phantom")
    q = np.array([0.1, 0.5, 0.4])
    d = displacement_expressions(robot, q, robot.position(q) + 0.01, mu=0.0, trust=np.inf, mu0=1e-9)
    np.testing.assert_allclose(d["lb"].ravel(), robot.lower - q, rtol=1e-12)
    np.testing.assert_allclose(d["ub"].ravel(), robot.upper - q, rtol=1e-12)
    _, J = pin_point(robot, q)
    np.testing.assert_allclose(d["H"], J.T @ J + 1e-9 * np.eye(3), rtol=1e-9, atol=1e-12)


def test_errors_and_outside_outputs():
    robot = toolkit.load_robot("puma560")
    q = np.full(6, 0.2)
    q[1] = robot.lower[1] - 0.25
    p, _ = pin_point(robot, q)
    target = p + np.array([0.03, 0.0, -0.04])
    d = displacement_expressions(robot, q, target, mu=0.0, trust=np.inf, mu0=1e-9)
    np.testing.assert_allclose(d["errors"].ravel(), [0.05], rtol=1e-9)
    np.testing.assert_allclose(d["outside"].ravel(), [0.25], rtol=1e-9)


@pytest.mark.parametrize("null_space", [False, True])
def test_posture_task_weighted_or_in_the_null_space(null_space):
    robot = toolkit.load_robot("puma560")
    rng = np.random.default_rng(17)
    L = robot.characteristic_length
    w, wp, kp, dt = 2.0, 0.05, 0.5, 0.01
    q_ref = rng.uniform(-0.5, 0.5, 6)
    tasks = [PositionTask(weight=w), toolkit.PostureTask(q_ref, weight=wp, gain=kp, null_space=null_space)]
    ik = toolkit.DifferentialIK(robot, tasks, [JointLimits()], compiled=False, sigma_threshold=1e-6 * L)
    mu0 = ik.settings.regularization
    q = regular(robot, rng, lambda q: sigma_min(np.sqrt(w) * pin_point(robot, q)[1]))
    p, J = pin_point(robot, q)
    target = p + np.array([0.02, 0.01, -0.01])
    qp = ik.qp(q, [target, None], dt)
    if null_space:  # N = I − J_sᵀ (J_s J_sᵀ + (1e-6 L)² I)⁻¹ J_s, J_s = √w J
        Js = np.sqrt(w) * J
        P = np.eye(6) - Js.T @ np.linalg.solve(Js @ Js.T + (1e-6 * L) ** 2 * np.eye(3), Js)
        np.testing.assert_allclose(P @ J.T, 0, atol=1e-9)  # a projector onto J's null space
    else:
        P = np.eye(6)
    H = w * J.T @ J + wp * P + mu0 * np.eye(6)
    g = -w * J.T @ ((target - p) / dt) - wp * P @ (kp * (q_ref - q) / dt)
    np.testing.assert_allclose(qp.H, H, rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(qp.g, g, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("displacement", [False, True])
def test_linear_rows(displacement):
    robot = toolkit.load_robot("phantom")
    G = np.array([[0.0, 1.0, 1.0], [1.0, -0.5, 0.0]])
    lower, upper = np.array([-0.5, -1.0]), np.array([2.0, 0.8])
    row = toolkit.LinearJointLimit(G, lower, upper)
    q, dt = np.array([0.2, 0.6, 0.9]), 0.02
    if displacement:
        settings = StepSettings(0.3, 0.1, 1e-9, levenberg_marquardt=0.1, trust=1.0, displacement=True)
        problem = Problem(robot, [PositionTask()], [JointLimits(), row], settings)
        form = Formulation(problem)
        targets = np.zeros(problem.target_size)
        problem.write_targets(robot.position(q), targets)
        problem_rows = form.expressions(q, 1.0, targets, np.zeros(3), 0.0, problem.values())
        A, lA, uA = (np.array(problem_rows[k]) for k in ("A", "lA", "uA"))
        step = 1.0
    else:
        ik = toolkit.DifferentialIK(robot, [PositionTask()], [JointLimits(), row], compiled=False)
        qp = ik.qp(q, robot.position(q), dt)
        A, lA, uA = qp.A, qp.lower_A, qp.upper_A
        step = dt
    np.testing.assert_allclose(A, G, rtol=1e-15)
    np.testing.assert_allclose(np.ravel(lA), (lower - G @ q) / step, rtol=1e-12)
    np.testing.assert_allclose(np.ravel(uA), (upper - G @ q) / step, rtol=1e-12)
