"""The full IK's engine (toolkit.ik.solve.engine): its default problems and settings, one
engine per shape, and its leading call, iterations and measures, against toolkit.solve_ik's
own results and Pinocchio's forward kinematics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import toolkit
from toolkit.ik.formulation import Problem
from toolkit.ik.limits import JointLimits, VelocityLimits
from toolkit.ik.solve.engine import CallState, default_problem, engine_for, ik_settings
from toolkit.ik.tasks import PoseTask, PositionTask

BUDGET = 200


def pin_tool(robot, q: np.ndarray) -> pin.SE3:
    model = robot.pinocchio()
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.asarray(q, dtype=float))
    return data.oMf[model.getFrameId("tool")]


def reachable(robot, rng) -> tuple[np.ndarray, np.ndarray]:
    """(q, its tool point by Pinocchio), q well inside the limits."""
    lo, hi = robot.lower, robot.upper
    q = lo + (hi - lo) * rng.uniform(0.25, 0.75, robot.dof)
    return q, pin_tool(robot, q).translation.copy()


@pytest.fixture(scope="module")
def phantom():
    return toolkit.load_robot("phantom")


def test_default_problem_is_one_object_per_kind(phantom):
    position, pose = default_problem(phantom, "position"), default_problem(phantom, "pose")
    assert default_problem(phantom, "position") is position
    assert position is not pose
    assert [type(t) for t in position.tasks] == [PositionTask]
    assert [type(t) for t in pose.tasks] == [PoseTask]
    assert position.tasks[0].frame == "tool"
    kinds = [type(c) for c in position.constraints]
    assert kinds[:2] == [JointLimits, VelocityLimits]
    assert position.settings.displacement


def test_ik_settings_are_the_displacement_form(phantom):
    L = phantom.characteristic_length
    s = ik_settings(phantom, trust=0.3)
    assert s.displacement and s.trust == 0.3 and s.damping == 0.0
    assert s.levenberg_marquardt > 0
    assert 0 < s.regularization < 1e-6 * L * L
    assert ik_settings(phantom).trust > 0.3 - 1e-12  # a default trust region exists
    with pytest.raises(toolkit.ToolkitError):
        ik_settings(phantom, trust=-1.0)


def test_engine_for_gives_one_engine_per_shape(phantom):
    problem = default_problem(phantom, "position")
    engine = engine_for(problem, "auto", False)
    assert engine_for(problem, "auto", False) is engine
    same_shape = Problem(
        phantom, [PositionTask(weight=3.0)], [JointLimits(), VelocityLimits()], ik_settings(phantom)
    )
    assert engine_for(same_shape, "auto", False) is engine  # the numbers are inputs
    assert engine_for(problem, "qrqp", False) is not engine
    assert engine_for(default_problem(phantom, "pose"), "auto", False) is not engine
    assert engine.kind == "enumerate"
    assert engine.tolerances(1e-6, 1e-5) == (1e-6,)


def test_measured_errors_and_merit_against_pinocchio(phantom):
    rng = np.random.default_rng(2)
    problem = default_problem(phantom, "position")
    engine = engine_for(problem, "auto", False)
    tol = 1e-4
    tolerances = engine.tolerances(tol, 1e-3)
    for _ in range(5):
        q, p = reachable(phantom, rng)
        offset = rng.normal(0, 0.01, 3)
        it = engine.measured(q, p + offset, tolerances, problem.values())
        np.testing.assert_allclose(it.errors, [np.linalg.norm(offset)], rtol=1e-9)
        assert it.violation == 0.0
        assert it.merit == pytest.approx(np.linalg.norm(offset) / tol, rel=1e-9)
        np.testing.assert_allclose(engine.position(q), p, atol=1e-12)


def test_measured_pose_errors_against_pinocchio():
    robot = toolkit.load_robot("puma560")
    rng = np.random.default_rng(6)
    problem = default_problem(robot, "pose")
    engine = engine_for(problem, "auto", False)
    tolerances = engine.tolerances(1e-6, 1e-5)
    assert tolerances == (1e-6, 1e-5)
    q, _ = reachable(robot, rng)
    M = pin_tool(robot, q)
    shift, turn = np.array([0.01, -0.02, 0.0]), np.array([0.0, 0.03, 0.04])  # 0.05 rad
    T = np.eye(4)
    T[:3, :3] = M.rotation @ pin.exp3(turn)
    T[:3, 3] = M.translation + shift
    targets = np.zeros(problem.target_size)
    problem.write_targets(T, targets)
    it = engine.measured(q, targets, tolerances, problem.values())
    np.testing.assert_allclose(it.errors, [np.linalg.norm(shift), np.linalg.norm(turn)], rtol=1e-9)
    assert it.merit == pytest.approx(max(np.linalg.norm(shift) / 1e-6, 0.05 / 1e-5), rel=1e-9)


def test_the_leading_call_is_solve_iks_start(phantom):
    rng = np.random.default_rng(4)
    problem = default_problem(phantom, "position")
    engine = engine_for(problem, "auto", False)
    tol = 1e-9
    tolerances = engine.tolerances(tol, 1e-8)
    q0 = (phantom.lower + phantom.upper) / 2
    led = 0
    for _ in range(4):
        _, target = reachable(phantom, rng)
        result = toolkit.solve_ik(phantom, target, q0, tol=tol, compiled=False)
        lead = engine.lead(q0, target, tolerances, problem.values(), BUDGET)
        assert lead is not None and not lead.projected
        np.testing.assert_array_equal(lead.path[0], q0)
        # solve_ik's path starts with the same calls
        np.testing.assert_allclose(result.path[: lead.calls + 1], lead.path, rtol=0, atol=1e-12)
        if lead.state == CallState.CONVERGED:
            led += 1
            np.testing.assert_allclose(lead.now.q, result.q, rtol=0, atol=1e-12)
            assert np.linalg.norm(pin_tool(phantom, lead.now.q).translation - target) <= tol
            assert lead.now.merit <= 1
        assert np.all(lead.now.q >= phantom.lower) and np.all(lead.now.q <= phantom.upper)
    assert led > 0


def test_a_start_outside_the_limits_is_projected(phantom):
    problem = default_problem(phantom, "position")
    engine = engine_for(problem, "auto", False)
    q0 = (phantom.lower + phantom.upper) / 2
    q0[1] = phantom.upper[1] + 0.4
    target = pin_tool(phantom, (phantom.lower + phantom.upper) / 2).translation.copy()
    lead = engine.lead(q0, target, engine.tolerances(1e-9, 1e-8), problem.values(), BUDGET)
    assert lead is not None and lead.projected
    assert lead.path[0][1] == pytest.approx(phantom.upper[1])
    moved, clipped = engine.into_limits(q0)
    assert clipped and moved[1] == phantom.upper[1]
    np.testing.assert_array_equal(np.delete(moved, 1), np.delete(q0, 1))


@pytest.mark.parametrize("name", ["phantom", "puma560"])
def test_run_iterates_to_the_target(name):
    robot = toolkit.load_robot(name)
    rng = np.random.default_rng(7)
    trust = 0.05  # a small trust region: several calls to get there
    problem = Problem(robot, [PositionTask()], [JointLimits()], ik_settings(robot, trust=trust))
    engine = engine_for(problem, "auto", False)
    tol = 1e-9
    tolerances = engine.tolerances(tol, 1e-8)
    _, target = reachable(robot, rng)
    q = (robot.lower + robot.upper) / 2
    merits = []
    for _ in range(40):
        it = engine.run(q, target, tolerances, problem.values())
        error = np.linalg.norm(pin_tool(robot, it.q).translation - target)
        np.testing.assert_allclose(it.errors, [error], rtol=1e-8, atol=1e-14)  # measured at q_next
        assert it.merit == pytest.approx(max(error / tol, it.violation / 1e-10), rel=1e-8, abs=1e-6)
        assert np.all(it.q >= robot.lower) and np.all(it.q <= robot.upper)
        assert np.all(np.abs(it.q - q) <= engine.iterations_per_call * trust + 1e-12)
        merits.append(it.merit)
        q = it.q
        if it.merit <= 1:
            break
    assert len(merits) >= 2 and merits[-1] <= 1, merits
    assert np.linalg.norm(pin_tool(robot, q).translation - target) <= tol
    result = toolkit.solve_ik(robot, target, (robot.lower + robot.upper) / 2, tol=tol, compiled=False)
    assert result.converged and np.linalg.norm(pin_tool(robot, result.q).translation - target) <= tol


def test_every_solver_makes_the_same_iterations(phantom):
    rng = np.random.default_rng(12)
    problem = Problem(phantom, [PositionTask()], [JointLimits()], ik_settings(phantom, trust=0.1))
    engines = {s: engine_for(problem, s, False) for s in ("enumerate", "qrqp", "daqp")}
    daqp_engine = engines["daqp"]
    assert daqp_engine.kind is None and daqp_engine.iterations_per_call == 1
    tolerances = daqp_engine.tolerances(1e-9, 1e-8)
    _, target = reachable(phantom, rng)
    q0 = (phantom.lower + phantom.upper) / 2
    q0[0] = phantom.upper[0] - 0.02  # the limit and the trust region bind on the way
    assert daqp_engine.lead(q0, target, tolerances, problem.values(), BUDGET) is None  # no leading call
    ends = {}
    for name, engine in engines.items():
        q = q0
        for _ in range(6 // engine.iterations_per_call):  # six iterations each
            q = engine.run(q, target, tolerances, problem.values()).q
        ends[name] = q
    np.testing.assert_allclose(ends["qrqp"], ends["enumerate"], rtol=0, atol=1e-8)
    np.testing.assert_allclose(ends["daqp"], ends["enumerate"], rtol=0, atol=1e-8)
    assert np.abs(ends["enumerate"] - q0).max() > 0.1  # it moved more than one trust step
