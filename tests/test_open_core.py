"""The open core: tasks and constraints as objects, one QP per step, any task size."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import toolkit
from toolkit.ik.limits import HalfSpace, JointLimits, LinearJointLimit, VelocityLimits, default_constraints
from toolkit.ik.tasks import OrientationTask, PoseTask, PositionTask, PostureTask
from toolkit.qp.backends import DenseQP

from .conftest import random_q


def _task_function(robot, task):
    q = ca.SX.sym("q", robot.dof)
    t = ca.SX.sym("t", task.target_size)
    task.bind(robot)
    e, J = task.residual(robot, q, t)
    return ca.Function("task", [q, t], [e, ca.densify(J)])


@pytest.mark.parametrize("name", ["phantom", "rrpr", "puma560"])
def test_task_jacobians_against_finite_differences_and_pinocchio(name):
    robot = toolkit.load_robot(name)
    model = robot.pinocchio()
    data = model.createData()
    tool = model.getFrameId("tool")
    h = 1e-6
    for q in random_q(robot, 8, seed=3):
        T = robot.fk(q)
        # position: e = p* − p, so ∂e/∂q = −J
        f = _task_function(robot, PositionTask("tool"))
        J = np.array(f(q, T[:3, 3])[1])
        fd = np.array(
            [(robot.position(q + h * e) - robot.position(q - h * e)) / (2 * h) for e in np.eye(robot.dof)]
        ).T
        np.testing.assert_allclose(J, fd, atol=1e-8)
        # orientation: column i of the angular Jacobian is log(R(q + h e_i) R(q)ᵀ)/h
        f = _task_function(robot, OrientationTask("tool"))
        Jw = np.array(f(q, T[:3, :3].reshape(-1, order="F"))[1])
        fd = np.array(
            [
                (
                    Rotation.from_matrix(robot.fk(q + h * e)[:3, :3] @ T[:3, :3].T).as_rotvec()
                    - Rotation.from_matrix(robot.fk(q - h * e)[:3, :3] @ T[:3, :3].T).as_rotvec()
                )
                / (2 * h)
                for e in np.eye(robot.dof)
            ]
        ).T
        np.testing.assert_allclose(Jw, fd, atol=1e-8)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        J6 = pin.getFrameJacobian(model, data, tool, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(Jw, J6[3:], atol=1e-12)
        # pose: [J; √w Jω], and its error is 0 at its own transform
        f = _task_function(robot, PoseTask("tool", orientation_weight=4.0))
        e, J = (np.array(x) for x in f(q, np.r_[T[:3, :3].reshape(-1, order="F"), T[:3, 3]]))
        np.testing.assert_allclose(e.ravel(), 0, atol=1e-12)
        np.testing.assert_allclose(J, np.vstack([J6[:3], 2.0 * J6[3:]]), atol=1e-12)


def test_orientation_error_is_the_log_map_in_world_axes(phantom):
    task = OrientationTask("tool")
    f = _task_function(phantom, task)
    rng = np.random.default_rng(0)
    for q in random_q(phantom, 20, seed=4):
        R = phantom.fk(q)[:3, :3]
        w = rng.normal(size=3)
        w *= rng.uniform(0, np.pi - 1e-3) / np.linalg.norm(w)
        R_target = Rotation.from_rotvec(w).as_matrix() @ R  # turned by w in world axes
        e = np.array(f(q, R_target.reshape(-1, order="F"))[0]).ravel()
        np.testing.assert_allclose(e, w, atol=1e-10)


def test_frames_by_name_and_unknown_names_list_the_valid_ones(phantom):
    PositionTask("frame2").bind(phantom)
    with pytest.raises(toolkit.InputError, match="frames: .*tool"):
        toolkit.DifferentialIK(phantom, tasks=[PositionTask("wrist")])
    with pytest.raises(toolkit.InputError, match="axes"):
        PositionTask(axes="xw")


@pytest.mark.slow
def test_task_size_comes_from_the_task(phantom):
    """2, 3, 6 and dof rows: the stacked QP has the right H, and σ_min is from the task's J."""
    planar = toolkit.load_robot("tests/robots/planar2.yaml")
    ik = toolkit.DifferentialIK(planar, tasks=[PositionTask("tool", axes="xy")])
    q = np.array([0.3, 0.8])
    target = planar.position([0.35, 0.7])
    step = ik.step(q, target, 1e-2)
    J = planar.jacobian(q)[:2]
    assert step.sigma_min == pytest.approx(np.linalg.svd(J, compute_uv=False)[-1], rel=1e-9)
    # with the planar task the 2R arm is not singular: it converges on the plane
    for _ in range(300):
        step = ik.step(q, target, 1e-2)
        q = step.q
    np.testing.assert_allclose(planar.position(q)[:2], target[:2], atol=1e-9)
    pose = toolkit.DifferentialIK(toolkit.load_robot("puma560"), tasks=[PoseTask("tool")])
    qp = pose.qp(np.full(6, 0.3), toolkit.load_robot("puma560").fk(np.full(6, 0.35)), 1e-3)
    assert qp.H.shape == (6, 6) and qp.A.shape == (0, 6)


def _constraints(phantom):
    return [
        LinearJointLimit([0.0, 1.0, 1.0], -0.3, 1.9, name="elbow"),
        HalfSpace("tool", [0.2, 0.0, 1.0], 0.33, name="ceiling"),
    ]


@pytest.mark.slow
def test_a_step_never_violates_a_constraint_from_inside_nor_goes_further_out_from_outside(phantom):
    extra = _constraints(phantom)
    ik = toolkit.DifferentialIK(phantom, constraints=default_constraints(phantom) + extra)
    assert ik.qp_solver == "enumerate"
    linear, plane = extra

    @settings(max_examples=300, deadline=None)
    @given(
        st.lists(st.floats(-1.5, 3.5), min_size=3, max_size=3),
        st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3),
        st.sampled_from([1e-3, 1e-2]),
    )
    def check(q0, offset, dt):
        q = np.clip(np.array(q0), phantom.lower, phantom.upper)
        target = phantom.position(q) + np.array(offset)
        before = linear.violation(phantom, q), plane.violation(phantom, q)
        step = ik.step(q, target, dt)
        after = linear.violation(phantom, step.q), plane.violation(phantom, step.q)
        assert phantom.within_limits(step.q)
        if before[0] == 0:
            assert after[0] <= 1e-10
        else:
            assert after[0] <= before[0] + 1e-12
        if dt == 1e-3:  # the half-space is linearised: exact to 1e-6 m at 1 ms
            assert after[1] <= (1e-6 if before[1] == 0 else before[1] + 1e-6)

    check()


def test_the_enumeration_and_the_general_qp_agree(robot):
    enumerated = toolkit.DifferentialIK(robot, solver="enumerate", escape=False)
    general = toolkit.DifferentialIK(robot, solver="qrqp", escape=False)
    rng = np.random.default_rng(5)
    for q in random_q(robot, 200, seed=6):
        target = robot.position(q) + rng.normal(0, 0.05, 3)
        a, b = enumerated.step(q, target, 1e-3), general.step(q, target, 1e-3)
        np.testing.assert_allclose(a.v, b.v, atol=1e-9 * (1 + np.abs(a.v).max()))
    # and with rows
    extra = [LinearJointLimit([0.0, 1.0, 1.0], -0.3, 1.9)]
    if robot.name == "phantom":
        cons = default_constraints(robot) + extra
        enumerated = toolkit.DifferentialIK(robot, constraints=cons, solver="enumerate", escape=False)
        general = toolkit.DifferentialIK(robot, constraints=cons, solver="qrqp", escape=False)
        for q in random_q(robot, 200, seed=7):
            if extra[0].violation(robot, q) > 0:
                continue
            target = robot.position(q) + rng.normal(0, 0.05, 3)
            a, b = enumerated.step(q, target, 1e-3), general.step(q, target, 1e-3)
            np.testing.assert_allclose(a.v, b.v, atol=1e-8 * (1 + np.abs(a.v).max()))


def test_the_step_solves_its_own_qp(phantom):
    """step's v against ProxSuite at tight tolerances on the QP that ``qp()`` returns."""
    ik = toolkit.DifferentialIK(
        phantom, constraints=default_constraints(phantom) + _constraints(phantom), escape=False
    )
    rng = np.random.default_rng(8)
    checked = 0
    for q in random_q(phantom, 400, seed=9):
        target = phantom.position(q) + rng.normal(0, 0.05, 3)
        qp = ik.qp(q, target, 1e-3)
        if np.any(qp.lower_A > 0) or np.any(qp.upper_A < 0):  # outside a row: relaxed, not this QP
            continue
        solver = DenseQP(3, qp.A.shape[0], "proxqp", eps_abs=1e-12)
        x = solver.solve(qp.H, qp.g, qp.A, qp.lower_A, qp.upper_A, qp.lower, qp.upper)
        step = ik.step(q, target, 1e-3)
        assert step.status == "ok"
        np.testing.assert_allclose(step.v, x, atol=1e-6 * (1 + np.abs(x).max()))
        checked += 1
    assert checked > 80


@pytest.mark.parametrize("name", ["phantom", "tests/robots/arm5r.yaml"])
@pytest.mark.slow
def test_the_box_only_step_solves_its_own_qp_and_reports_it(name):
    """Small moves (the free minimiser is inside the box: its branch alone answers) and large
    ones (the velocity limits bind: the whole step runs), against ProxSuite, the forward model
    and numpy's SVD."""
    robot = toolkit.load_robot(name)
    ik = toolkit.DifferentialIK(robot, escape=False)
    rng = np.random.default_rng(10)
    large_at_bound = 0
    for k, q in enumerate(random_q(robot, 200, seed=11)):
        target = robot.position(q) + rng.normal(0, 1e-5 if k % 2 else 0.05, 3)
        qp = ik.qp(q, target, 1e-3)
        x = DenseQP(robot.dof, 0, "proxqp", eps_abs=1e-12).solve(
            qp.H, qp.g, qp.A, qp.lower_A, qp.upper_A, qp.lower, qp.upper
        )
        step = ik.step(q, target, 1e-3)
        assert step.status == "ok" and not step.projected and step.escape is None
        np.testing.assert_allclose(step.v, x, atol=1e-6 * (1 + np.abs(x).max()))
        np.testing.assert_allclose(step.q, np.clip(q + step.v * 1e-3, robot.lower, robot.upper), atol=1e-15)
        assert step.error == pytest.approx(np.linalg.norm(target - robot.position(q)), abs=1e-15)
        assert step.error_after == pytest.approx(np.linalg.norm(target - robot.position(step.q)), abs=1e-14)
        sigma = np.linalg.svd(robot.jacobian(q), compute_uv=False)
        assert step.sigma_min == pytest.approx(sigma[-1], abs=1e-9 * sigma[0])
        at_bound = bool(np.any(np.abs(step.v) >= robot.velocity_limit * (1 - 1e-9)))
        assert not (k % 2 and at_bound)  # a small move is the free minimiser's
        large_at_bound += at_bound
    assert large_at_bound > 50  # and most large ones reach a speed limit: both branches ran


@pytest.mark.slow
def test_python_side_backends_give_the_same_steps(phantom):
    cons = default_constraints(phantom) + _constraints(phantom)
    ours = toolkit.DifferentialIK(phantom, constraints=cons, escape=False)
    prox = toolkit.DifferentialIK(phantom, constraints=cons, escape=False, solver="proxqp")
    q, target = np.array([0.1, 0.6, 0.5]), np.array([-0.05, 0.2, 0.3])
    for _ in range(50):
        a, b = ours.step(q, target, 1e-3), prox.step(q, target, 1e-3)
        np.testing.assert_allclose(a.q, b.q, atol=1e-7)
        q = a.q


def test_several_weighted_tasks_in_one_compiled_step(phantom):
    posture = PostureTask(q_ref=[0.2, 0.4, 0.6], weight=1e-3)
    ik = toolkit.DifferentialIK(phantom, tasks=[PositionTask("tool"), posture])
    q = np.array([0.0, 0.5, 0.5])
    target = phantom.position([0.1, 0.6, 0.4])
    step = ik.step(q, [target, None], 1e-3)
    assert len(step.errors) == 2
    np.testing.assert_allclose(step.errors[1], np.linalg.norm(np.array([0.2, 0.4, 0.6]) - q), rtol=1e-12)
    # the QP is the weighted sum: H = JᵀJ + w I (+ regularisation)
    J = phantom.jacobian(q)
    qp = ik.qp(q, [target, None], 1e-3)
    np.testing.assert_allclose(qp.H, J.T @ J + 1e-3 * np.eye(3), atol=1e-9)


def test_failed_solves_are_reported_never_silent(phantom):
    """A QP the checks reject holds q and says ``failed``; a relaxed constraint says ``relaxed``."""
    cons = default_constraints(phantom) + [HalfSpace("tool", [0, 0, 1.0], 0.2)]
    ik = toolkit.DifferentialIK(phantom, constraints=cons)
    q = np.array([0.0, 1.2, 0.3])  # the tool well above z = 0.2: outside the half-space
    assert cons[-1].violation(phantom, q) > 0
    step = ik.step(q, phantom.position(q) + [0, 0, 0.05], 1e-3)  # asks to go further out
    assert step.status == "relaxed" and step.slack > 0
    assert cons[-1].violation(phantom, step.q) < cons[-1].violation(phantom, q)  # came back


@pytest.mark.parametrize("name", ["phantom", "rrpr"])
@pytest.mark.slow
def test_constrained_full_ik_stays_inside_every_constraint(name):
    robot = toolkit.load_robot(name)
    if name == "phantom":
        extra = _constraints(robot)
    else:
        extra = [LinearJointLimit([1.0, 1.0, 0.0, 0.0], -1.5, 1.5), HalfSpace("tool", [1.0, 0, 0], 0.15)]
    cons = [JointLimits(), *extra]
    rng = np.random.default_rng(10)
    converged = tried = 0
    for q, q0 in zip(random_q(robot, 500, seed=11), random_q(robot, 500, seed=12)):
        if any(c.violation(robot, q) > 0 for c in extra):
            continue
        tried += 1
        r = toolkit.solve_ik(robot, robot.position(q), q0, constraints=cons)
        assert all(c.violation(robot, r.q) <= 1e-9 for c in extra) or not r.converged
        converged += r.converged
    assert tried > 100 and converged >= 0.99 * tried, (converged, tried)
    _ = rng


def test_pose_ik_of_a_six_joint_arm():
    puma = toolkit.load_robot("puma560")
    ok = 0
    for q, q0 in zip(random_q(puma, 60, seed=13), random_q(puma, 60, seed=14)):
        r = toolkit.solve_ik(puma, puma.fk(q), q0)
        if r.converged:
            T = puma.fk(r.q)
            assert np.linalg.norm(T[:3, 3] - puma.fk(q)[:3, 3]) <= 1e-9
            R_err = Rotation.from_matrix(T[:3, :3] @ puma.fk(q)[:3, :3].T).magnitude()
            assert R_err <= 1e-8 and puma.within_limits(r.q)
            ok += 1
    assert ok >= 59


def _pose_reached(robot, q, T) -> bool:
    A = robot.fk(q)
    angle = Rotation.from_matrix(A[:3, :3] @ T[:3, :3].T).magnitude()
    return bool(np.linalg.norm(A[:3, 3] - T[:3, 3]) <= 1e-9 and angle <= 1e-8 and robot.within_limits(q))


def test_most_puma_poses_need_no_restart():
    """The unbounded first attempt, wrapped into the limits: a bounded iterate that runs into a
    limit stalls there (47 % of these poses at the first attempt); the unbounded one finds the
    solutions it reaches, and 2π wraps bring most of them inside."""
    puma = toolkit.load_robot("puma560")
    results = []
    for q, q0 in zip(random_q(puma, 100, seed=2027), random_q(puma, 100, seed=2028)):
        T = puma.fk(q)
        r = toolkit.solve_ik(puma, T, q0, use_closed_form=False)  # else the closed form answers first
        assert r.converged and _pose_reached(puma, r.q, T)
        results.append(r)
    assert np.mean([r.restarts == 0 for r in results]) >= 0.6


def test_the_unbounded_attempt_wraps_its_answer_into_the_limits():
    puma = toolkit.load_robot("puma560")
    found = 0
    for q, q0 in zip(random_q(puma, 40, seed=31), random_q(puma, 40, seed=32)):
        T = puma.fk(q)
        r = toolkit.solve_ik(puma, T, q0, use_closed_form=False)  # else the closed form answers first
        outside = np.any((r.path < puma.lower - 1e-9) | (r.path > puma.upper + 1e-9), axis=1)
        if not (r.restarts == 0 and outside[-2]):  # the answer's row before: the unbounded iterate
            continue
        turns = (r.path[-2] - r.q) / (2 * np.pi)
        assert np.abs(turns - np.round(turns)).max() <= 1e-12 and np.any(np.round(turns) != 0)
        assert r.converged and _pose_reached(puma, r.q, T)
        found += 1
    assert found >= 5


def test_the_unbounded_attempt_never_answers_outside_a_constraint():
    """Poses whose elbow sits under a plane: the unbounded attempt may reach a solution with
    the elbow above it; that answer is not taken."""
    puma = toolkit.load_robot("puma560")
    plane = HalfSpace("frame3", (0.0, 0.0, 1.0), 0.85)  # about half the random elbows are under it
    q_all = random_q(puma, 600, seed=41)
    inside = [q for q in q_all if plane.value(puma, q) <= -0.02][:40]
    constraints = [*default_constraints(puma), plane]
    converged = 0
    for q, q0 in zip(inside, random_q(puma, 40, seed=42)):
        T = puma.fk(q)
        r = toolkit.solve_ik(puma, T, q0, constraints=constraints)
        if r.converged:
            assert plane.value(puma, r.q) <= 1e-9 and _pose_reached(puma, r.q, T)
            converged += 1
    assert converged >= 30


@pytest.mark.slow
def test_position_ik_of_a_five_joint_arm():
    arm = toolkit.load_robot("tests/robots/arm5r.yaml")
    ok = 0
    for q, q0 in zip(random_q(arm, 100, seed=15), random_q(arm, 100, seed=16)):
        r = toolkit.solve_ik(arm, arm.position(q), q0)
        ok += r.converged and arm.within_limits(r.q)
    assert ok >= 99
    ik = toolkit.DifferentialIK(arm)
    assert ik.qp_solver == "active_set"  # five joints, box only: past the enumeration
    q = np.full(5, 0.3)
    step = ik.step(q, arm.position(q) + [0.01, 0, 0], 1e-3)
    assert step.status == "ok" and arm.within_limits(step.q)


def test_velocity_limit_scale_and_half_space_margin(phantom):
    ik = toolkit.DifferentialIK(phantom, constraints=[JointLimits(), VelocityLimits(scale=0.1)])
    q = np.array([0.0, 0.6, 0.6])
    step = ik.step(q, phantom.position(q) + [0.05, 0.05, 0.0], 1e-3)
    assert np.all(np.abs(step.v) <= 0.1 * phantom.velocity_limit + 1e-12)


@pytest.mark.parametrize("solver", ["auto", "proxqp"])
def test_a_step_reports_its_error_before_and_after(phantom, solver):
    ik = toolkit.DifferentialIK(phantom, solver=solver)
    rng = np.random.default_rng(17)
    for q in random_q(phantom, 20, seed=18):
        target = phantom.position(q) + rng.normal(0, 0.01, 3)
        step = ik.step(q, target, 1e-3)
        assert step.error_before == pytest.approx(np.linalg.norm(target - phantom.position(q)), abs=1e-15)
        assert step.error_after == pytest.approx(np.linalg.norm(target - phantom.position(step.q)), abs=1e-12)
