"""Numbers are inputs: a task's weight, a plane's offset, a limit's bounds, the damping — changed on
the objects a solver holds, the next step uses them with nothing built, and answers as an engine
built afresh with those numbers does."""

from __future__ import annotations

import daqp
import numpy as np
import pytest

import toolkit
from toolkit import cache
from toolkit.ik.diffik import REGULARIZATION as MU0  # μ0 / L², the step's setting
from toolkit.ik.limits import HalfSpace, JointLimits, LinearJointLimit, VelocityLimits, default_constraints
from toolkit.ik.tasks import PoseTask, PositionTask, PostureTask

from .conftest import random_q


def built() -> tuple[int, int]:
    """(engines built, compiled-function handles made) so far in this process."""
    return cache.ENGINES.misses, len(cache._HANDLES)


def fresh_step(robot, tasks, constraints, q, target, dt, **options):
    """A step by an engine built now, with the numbers given from the start (the engine cache
    emptied first: nothing is shared with the solver under test)."""
    cache.ENGINES.clear()
    ik = toolkit.DifferentialIK(robot, tasks, constraints, compiled=False, **options)
    return ik.step(q, target, dt).q


@pytest.mark.slow
def test_a_changed_number_acts_at_the_next_step_as_a_fresh_engine_would(phantom):
    """Weights, gains, the plane's normal and offset, a limit's bounds, the speed scale and the
    damping settings, each changed between two steps of one DifferentialIK: no engine and no
    function is built, and each step equals (to 1e-12) the step of an engine built afresh."""
    task = PositionTask("tool", weight=1.0, gain=1.0)
    posture = PostureTask([0.1, 0.7, 0.4], weight=1e-2)
    plane = HalfSpace("tool", (0.0, 0.0, 1.0), 0.30)
    row = LinearJointLimit([[0.0, 1.0, 1.0]], [-0.5], [1.6])
    speeds = VelocityLimits(1.0)
    ik = toolkit.DifferentialIK(phantom, [task, posture], [JointLimits(), speeds, row, plane], compiled=False)
    rng = np.random.default_rng(3)
    changes = [
        (task, "weight", 3.0),
        (task, "gain", 0.4),
        (posture, "weight", 0.2),
        (posture, "q_ref", np.array([0.0, 0.9, 0.2])),
        (plane, "offset", 0.25),
        (plane, "normal", np.array([0.0, 0.6, 0.8])),
        (row, "upper", np.array([1.1])),
        (speeds, "scale", 0.3),
        (ik.settings, "damping", 0.05),
        (ik.settings, "sigma_threshold", 0.1),
    ]
    for owner, name, value in changes:
        q = rng.uniform(phantom.lower, phantom.upper) * 0.8
        target = phantom.position(q) + rng.normal(0, 0.02, 3)
        ik.step(q, target, 1e-2)
        before = built()
        setattr(owner, name, value)
        step = ik.step(q, target, 1e-2).q
        assert built() == before, name
        # the same numbers in new objects, from the start
        t = PositionTask("tool", weight=task.weight, gain=task.gain)
        p = PostureTask(posture.q_ref, weight=posture.weight)
        h = HalfSpace("tool", plane.normal, plane.offset)
        r = LinearJointLimit(row.G, row.lower, row.upper)
        options = {"damping": ik.settings.damping, "sigma_threshold": ik.settings.sigma_threshold}
        expected = fresh_step(
            phantom, [t, p], [JointLimits(), VelocityLimits(speeds.scale), r, h], q, target, 1e-2, **options
        )
        np.testing.assert_allclose(step, expected, rtol=0, atol=1e-12, err_msg=name)


def test_the_weight_and_gain_act_as_the_qp_says(phantom):
    """The step against a QP written out here with DAQP (H = w JᵀJ + λ² I + μ0 I, g = −w Jᵀ k e / dt,
    the box of the joint and speed limits) for several weights and gains set on one task: the
    numbers really reach the compiled step."""
    task = PositionTask("tool")
    ik = toolkit.DifferentialIK(
        phantom, [task], [JointLimits(), VelocityLimits()], compiled=False, damping=0.0
    )
    q, dt = np.array([0.1, 0.5, 0.3]), 1e-2
    target = phantom.position([0.14, 0.55, 0.25])
    J, p = phantom.jacobian(q), phantom.position(q)
    L = phantom.characteristic_length
    for weight, gain in ((1.0, 1.0), (4.0, 0.5), (0.25, 0.2)):
        task.weight, task.gain = weight, gain
        H = weight * J.T @ J + MU0 * L * L * np.eye(3)
        g = -weight * J.T @ (gain * (target - p) / dt)
        vmax = phantom.velocity_limit
        lower = np.maximum((phantom.lower - q) / dt, -vmax)
        upper = np.minimum((phantom.upper - q) / dt, vmax)
        v, _, flag, _ = daqp.solve(H, g, np.zeros((0, 3)), upper, lower)
        assert flag == 1
        np.testing.assert_allclose(ik.step(q, target, dt).v, v, rtol=1e-9, atol=1e-9)


@pytest.mark.slow
def test_a_moving_plane_is_kept_out_of_at_every_step_with_one_engine(phantom):
    """1,000 steps toward a point 1 cm above the tool, each with the keep-out plane moved (a wall
    going up and down by 3 mm at 6 cm/s, the tool riding on it): after every step the tool is on
    its side (1e-6 m), it touches it most of the time, and no engine is added after the first."""
    plane = HalfSpace("tool", (0.0, 0.0, 1.0), 0.3)
    ik = toolkit.DifferentialIK(phantom, constraints=[*default_constraints(phantom), plane])
    q = np.array([0.0, 0.5, 0.4])
    ik.step(q, phantom.position(q), 1e-3)
    before = built()
    touching, z0 = 0, phantom.position(q)[2] + 0.002
    for k in range(1000):
        plane.offset = z0 + 0.003 * np.sin(k / 50.0)
        target = phantom.position(q) + np.array([0.0, 0.0, 0.01])  # pushes up into the plane
        q = ik.step(q, target, 1e-3).q
        assert plane.value(phantom, q) <= 1e-6
        touching += plane.value(phantom, q) > -2 * HalfSpace.margin(phantom, 1e-3)  # rides at its margin
    assert built() == before and touching > 500


def test_solve_ik_with_new_numbers_on_a_known_shape_builds_nothing(phantom):
    """solve_ik with a task and a keep-out plane of one shape but other numbers each call: one
    engine for all, each answer at its target and on the allowed side of its plane."""
    target = phantom.position([0.1, 0.6, 0.5])

    def solve(k: int):
        plane = HalfSpace("tool", (0.0, 0.0, -1.0), -(target[2] - 0.05 - 0.001 * k))  # z ≥ …
        tasks, constraints = [PositionTask(weight=0.5 + k)], [JointLimits(), plane]
        return toolkit.solve_ik(phantom, target, tasks=tasks, constraints=constraints), plane

    solve(0)
    before = built()
    for k in range(1, 30):
        result, plane = solve(k)
        assert result.converged and plane.violation(phantom, result.q) <= 1e-10
    assert built() == before


def test_bad_numbers_are_refused_and_the_old_ones_kept(phantom):
    task, plane, row = PositionTask(), HalfSpace(), LinearJointLimit([[0.0, 1.0, 1.0]], [-0.5], [1.6])
    for owner, name, value, field in (
        (task, "weight", -1.0, "weight"),
        (task, "gain", 2.0, "gain"),
        (plane, "offset", float("nan"), "offset"),
        (plane, "normal", (0.0, 0.0, 0.0), "normal"),
        (row, "upper", [-1.0], "upper"),  # below the lower bound
        (row, "upper", [1.0, 2.0], "upper"),  # another shape
        (row, "G", [[0.0, 1.0]], "G"),
    ):
        old = np.copy(getattr(owner, name))
        with pytest.raises(toolkit.InputError, match=field):
            setattr(owner, name, value)
        np.testing.assert_array_equal(getattr(owner, name), old)
    with pytest.raises(ValueError):
        plane.normal[0] = 1.0  # read-only: assign a new array instead
    row.set_bounds([2.0], [3.0])  # a range that does not overlap the old one, both at once
    assert row.lower[0] == 2.0 and row.upper[0] == 3.0


def test_shape_settings_are_fixed_when_made():
    task, plane = PositionTask("tool"), HalfSpace("tool")
    for owner, name, value in ((task, "frame", "frame2"), (task, "axes", "xy"), (plane, "frame", "frame1")):
        with pytest.raises(toolkit.InputError, match=f"{name}: is part of this"):
            setattr(owner, name, value)
    assert PositionTask("tool", weight=2.0).shape_key() == PositionTask("tool", weight=5.0).shape_key()
    assert PositionTask("tool").shape_key() != PositionTask("tool", axes="xy").shape_key()
    assert PoseTask("tool", orientation_weight=3.0).shape_key() == PoseTask("tool").shape_key()


@pytest.mark.slow
def test_engines_stay_within_their_bound(phantom, monkeypatch):
    """DifferentialIKs of many shapes (a growing number of planes): the engine cache holds at most
    its limit, the least recently used first out."""
    monkeypatch.setenv("TOOLKIT_MAX_ENGINES", "3")
    for planes in range(1, 7):
        cons = [
            *default_constraints(phantom),
            *[HalfSpace("tool", (0, 0, 1), 0.3 + k) for k in range(planes)],
        ]
        toolkit.DifferentialIK(phantom, constraints=cons, compiled=False)
        assert len(cache.ENGINES) <= 3
    assert toolkit.cache_info().engine_limit == 3


@pytest.mark.slow
def test_steps_from_random_numbers_stay_finite_and_within_the_limits(phantom):
    """Random weights, gains, scales and planes set between steps (a live tuning session): every
    step is finite and within the joint limits."""
    task, plane, speeds = PositionTask(), HalfSpace("tool", (0, 0, 1), 0.4), VelocityLimits()
    ik = toolkit.DifferentialIK(phantom, [task], [JointLimits(), speeds, plane])
    rng = np.random.default_rng(9)
    for q in random_q(phantom, 300, seed=21):
        task.weight, task.gain, speeds.scale = (
            rng.uniform(0.01, 10),
            rng.uniform(0.05, 1),
            rng.uniform(0.05, 2),
        )
        plane.offset = rng.uniform(0.0, 0.5)
        step = ik.step(q, phantom.position(q) + rng.normal(0, 0.05, 3), 1e-3)
        assert np.all(np.isfinite(step.q)) and phantom.within_limits(step.q, tol=1e-12)


def _pinocchio_statics(robot, q, F):
    """(p, J, τ = Jᵀ F + g) of the tool point by Pinocchio."""
    import pinocchio as pin

    model = robot.pinocchio()
    data, fid = model.createData(), model.getFrameId("tool")
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
    g = pin.computeGeneralizedGravity(model, data, q)
    return data.oMf[fid].translation.copy(), J, J.T @ F + g


@pytest.mark.slow
def test_robots_of_one_structure_share_their_compiled_code():
    """load_robot with other link lengths and masses (the same file's structure): after the first,
    no engine or function is built for solve_ik, DifferentialIK or allocate_force, and each answer
    is that robot's, checked against Pinocchio's model of it (not the first robot's)."""
    base = toolkit.load_robot("puma560")
    q0 = (base.lower + base.upper) / 2 + 0.2
    F = np.array([1.0, -2.0, 3.0])
    toolkit.solve_ik(base, base.position(q0 + 0.1), q0=q0)
    toolkit.DifferentialIK(base, compiled=False).step(q0, base.position(q0), 1e-3)
    toolkit.allocate_force(base, q0, F)
    shared = ("ik_compiled", "diffik", "allocator")  # the compiled code (the rest: per-robot wrappers)
    before = len(cache._HANDLES), [cache.ENGINES.built[kind] for kind in shared]
    rng = np.random.default_rng(5)
    for _ in range(4):
        params = {name: value * rng.uniform(0.8, 1.25) for name, value in base.params.items() if value}
        robot = toolkit.load_robot("puma560", params=params)
        assert robot.structure == base.structure
        p, J, tau = _pinocchio_statics(robot, q0, F)
        target = _pinocchio_statics(robot, np.clip(q0 + rng.normal(0, 0.2, 6), base.lower, base.upper), F)[0]
        result = toolkit.solve_ik(robot, target, q0=q0)
        assert result.converged
        np.testing.assert_allclose(_pinocchio_statics(robot, result.q, F)[0], target, atol=1e-8)
        nearby = p + 1e-5 * (target - p) / np.linalg.norm(target - p)  # within the speed limits
        step = toolkit.DifferentialIK(robot, compiled=False, damping=0.0).step(q0, nearby, 1e-3)
        H = J.T @ J + MU0 * robot.characteristic_length**2 * np.eye(6)  # inside every limit: no bound
        np.testing.assert_allclose(step.v, np.linalg.solve(H, J.T @ (nearby - p) / 1e-3), rtol=0, atol=1e-9)
        np.testing.assert_allclose(toolkit.allocate_force(robot, q0, F).tau, tau, rtol=0, atol=1e-10)
        assert (len(cache._HANDLES), [cache.ENGINES.built[kind] for kind in shared]) == before, params


def test_another_structure_builds_its_own_code(phantom):
    """A zero length removes a term of the chain (another structure); a joint range changes no
    expression (the same)."""
    assert toolkit.load_robot("phantom", params={"L1": 0.0}).structure != phantom.structure
    assert toolkit.load_robot("phantom", params={"L2": 0.2}).structure == phantom.structure
