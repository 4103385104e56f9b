"""QP differential IK: limits never left, no NaN, tracking, singular escape, backends agree."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import toolkit

from .conftest import random_q

ROBOTS = {name: toolkit.load_robot(name) for name in ("phantom", "rrpr")}
SOLVERS = {name: toolkit.DifferentialIK(robot) for name, robot in ROBOTS.items()}


def _lost_direction_target(robot, q, distance):
    """Target ``distance`` along the lost direction, on the side that has a closed-form solution."""
    p = robot.position(q)
    u = toolkit.singularity(robot, q).lost_directions[0]
    for sign in (1.0, -1.0):
        target = p + sign * distance * u
        if robot.ik(target, q_hint=q):
            return target
    raise AssertionError("no reachable target along the lost direction")


def configurations(robot, outside: bool):
    span = robot.upper - robot.lower
    lo, hi = (robot.lower - 0.5 * span, robot.upper + 0.5 * span) if outside else (robot.lower, robot.upper)
    return st.tuples(*[st.floats(float(a), float(b), allow_nan=False) for a, b in zip(lo, hi)]).map(np.array)


@pytest.mark.parametrize("name", ["phantom", "rrpr"])
@pytest.mark.parametrize("outside", [False, True])
@pytest.mark.slow
def test_step_never_leaves_limits_or_returns_nan(name, outside):
    robot, ik = ROBOTS[name], SOLVERS[name]
    target = st.tuples(*[st.floats(-2.0, 2.0)] * 3).map(np.array)

    @settings(max_examples=150, deadline=None)
    @given(configurations(robot, outside), target, st.sampled_from([1e-4, 1e-3, 1e-2, 1.0]))
    def check(q, p, dt):
        result = ik.step(q, p, dt)
        assert np.all(np.isfinite(result.q)) and np.all(np.isfinite(result.v))
        assert np.all(result.q >= robot.lower) and np.all(result.q <= robot.upper)
        assert result.projected == (not robot.within_limits(q))
        if not result.projected:
            assert np.all(np.abs(result.v) <= robot.velocity_limit * (1 + 1e-9) + 1e-12)

    check()


@pytest.mark.parametrize("name", ["phantom", "rrpr"])
def test_step_from_exact_singular_configurations(name):
    robot, ik = ROBOTS[name], SOLVERS[name]
    singular = (
        [np.array([0.0, 0.0, 0.0]), np.array([0.3, 0.8, 0.0]), np.array([0.1, 0.5, 1.25])]
        if name == "phantom"
        else [np.array([0.2, 0.4, 0.0, 0.0]), np.array([0.1, -0.2, 0.0, 3.0])]
    )
    rng = np.random.default_rng(3)
    for q in singular:
        for _ in range(50):
            result = ik.step(q, rng.uniform(-1, 1, 3), 1e-3)
            assert robot.within_limits(result.q) and np.all(np.isfinite(result.q))


@pytest.mark.slow
def test_tracking_converges_to_a_reachable_target(phantom):
    ik = SOLVERS["phantom"]
    for q0, qt in zip(random_q(phantom, 10, seed=5), random_q(phantom, 10, seed=6)):
        q, target = q0, phantom.position(qt)
        # targets next to a singularity (θ3 near 0 or π, inside the limits) converge more slowly
        # under the damping: iterate until converged, or stopped, within 20 s of steps
        for _ in range(20_000):
            q = ik.step(q, target, 1e-3).q
            if np.linalg.norm(phantom.position(q) - target) < 1e-9:
                break
        # reached, or stopped at a limit (the target's branch may be on the other side)
        err = np.linalg.norm(phantom.position(q) - target)
        assert err < 1e-9 or np.any(np.isclose(q, phantom.lower) | np.isclose(q, phantom.upper))


@pytest.mark.parametrize("solver", ["proxqp", "daqp"])
def test_backends_solve_the_same_qp(phantom, solver):
    other = toolkit.DifferentialIK(phantom, solver=solver)
    rng = np.random.default_rng(0)
    for q in random_q(phantom, 30):
        target = phantom.position(q) + rng.normal(0, 0.01, 3)
        a, b = SOLVERS["phantom"].step(q, target, 1e-2), other.step(q, target, 1e-2)
        np.testing.assert_allclose(a.q, b.q, atol=1e-7)


def test_unknown_backend_says_what_to_install(phantom):
    with pytest.raises(toolkit.SolverError, match="not installed.*pip install"):
        toolkit.DifferentialIK(phantom, solver="nosuchsolver")


def test_phantom_escapes_the_stretched_singularity():
    """From θ = (0, 0.8, 0), target 3 cm nearer along the lost direction: reached at θ ≈ (0, 0.32, 0.96)."""
    robot, ik = ROBOTS["phantom"], SOLVERS["phantom"]
    q = np.array([0.0, 0.8, 0.0])
    target = _lost_direction_target(robot, q, 0.03)
    expected = robot.ik(target)
    assert len(expected) == 1 and np.allclose(expected[0][1:], [0.32, 0.96], atol=0.01)
    escapes = 0
    for _ in range(2000):
        step = ik.step(q, target, 1e-3)
        q, escapes = step.q, escapes + (step.escape is not None)
    assert escapes >= 1
    np.testing.assert_allclose(q, expected[0], atol=1e-9)


def test_rrpr_escapes_d3_zero():
    robot, ik = ROBOTS["rrpr"], SOLVERS["rrpr"]
    q = np.array([0.3, 0.5, 0.0, 0.0])
    target = _lost_direction_target(robot, q, 0.03)
    for _ in range(3000):
        q = ik.step(q, target, 1e-3).q
    assert np.linalg.norm(robot.position(q) - target) < 1e-9
    assert q[2] > 0.01


def test_without_escape_the_step_goes_the_wrong_way(phantom):
    """The reason for the escape: round-off decides the first steps, the elbow bends the wrong
    way and stalls with θ3 at its lower limit, short of the target (as pink, PlaCo, IKPy do)."""
    ik = toolkit.DifferentialIK(phantom, escape=False)
    q = np.array([0.0, 0.8, 0.0])
    target = _lost_direction_target(phantom, q, 0.03)
    for _ in range(2000):
        q = ik.step(q, target, 1e-3).q
    assert np.linalg.norm(phantom.position(q) - target) > 5e-3
    assert q[2] == phantom.lower[2] or abs(q[2]) < 1e-6


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (([0, 0], [0, 0, 0], 1e-3), "q"),
        (([0, 0, np.nan], [0, 0, 0], 1e-3), "q"),
        (([0, 0, 0], [0, "x", 0], 1e-3), "target"),
        (([0, 0, 0], [0, 0, np.inf], 1e-3), "target"),
        (([0, 0, 0], [0, 0, 0], 0.0), "dt"),
        (([0, 0, 0], [0, 0, 0], float("nan")), "dt"),
    ],
)
def test_bad_arguments(args, field):
    with pytest.raises(toolkit.InputError, match=f"^{field}: "):
        SOLVERS["phantom"].step(*args)


def test_step_fast_matches_step(phantom):
    ik = SOLVERS["phantom"]
    q, target = np.array([0.1, 0.5, 0.3]), phantom.position([0.2, 0.6, 0.5])
    np.testing.assert_array_equal(ik.step_fast(q, target, 1e-3), ik.step(q, target, 1e-3).q)


def test_interpreted_step_matches_the_compiled_one(phantom):
    interpreted = toolkit.DifferentialIK(phantom, compiled=False)
    assert not interpreted.compile_info.compiled
    for q in random_q(phantom, 20, seed=8):
        target = phantom.position(q) + 0.01
        np.testing.assert_allclose(
            interpreted.step(q, target, 1e-3).q, SOLVERS["phantom"].step(q, target, 1e-3).q, atol=1e-12
        )


def test_a_failing_compiler_falls_back_cleanly_and_a_missing_one_is_refused(phantom, monkeypatch, tmp_path):
    from toolkit.cache import CompileSettingError
    from toolkit.fast import compiled

    failing = tmp_path / "failing-cc"
    failing.write_text("#!/bin/sh\nexit 1\n")
    failing.chmod(0o755)
    monkeypatch.setenv("CC", str(failing))
    monkeypatch.setenv("TOOLKIT_CACHE", str(tmp_path / "cache"))
    f, info = compiled(phantom.casadi.kinematics)
    assert not info.compiled and "compilation failed" in info.detail
    assert f is phantom.casadi.kinematics
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    with pytest.raises(CompileSettingError, match="names no program on the PATH"):
        compiled(phantom.casadi.kinematics)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_enumerated_box_qp_is_exact(n):
    """The active-set enumeration against daqp on random strictly convex box QPs."""
    import casadi as ca
    import qpsolvers

    from toolkit.qp.enumeration import enumerated_box_qp

    H, g, lb, ub = (
        ca.SX.sym(k, *s) for k, s in (("H", (n, n)), ("g", (n, 1)), ("lb", (n, 1)), ("ub", (n, 1)))
    )
    f = ca.Function("f", [H, g, lb, ub], [enumerated_box_qp(H, g, lb, ub)])
    rng = np.random.default_rng(n)
    for k in range(300):
        A = rng.normal(size=(n, n))
        Hn, gn = A @ A.T + 1e-3 * np.eye(n), 3 * rng.normal(size=n)
        lo, hi = -rng.uniform(0, 1, n), rng.uniform(0, 1, n)
        if k % 4 == 0:
            lo[0] = hi[0] = 0.3  # a pinned variable, as when q starts outside its limits
        x = np.array(f(Hn, gn, lo, hi)).ravel()
        np.testing.assert_allclose(x, qpsolvers.solve_qp(Hn, gn, lb=lo, ub=hi, solver="daqp"), atol=1e-9)


def test_five_joint_arm_uses_the_general_qp(tmp_path):
    """Beyond four joints the step's QP is CasADi's qrqp: it still tracks and keeps the limits."""
    rows = "\n".join(
        f"  - {{name: j{i}, type: revolute, theta: 0, d: {0.1 if i == 0 else 0}, a: {0 if i == 0 else 0.1}, "
        f"alpha: {'pi/2' if i == 0 else 0}, limits: {{lower: -2, upper: 2, velocity: 5, effort: 5}}}}"
        for i in range(5)
    )
    path = tmp_path / "arm5.yaml"
    path.write_text(
        "name: arm5\nparams: {g: 9.81}\nbase: [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]\n"
        f"joints:\n{rows}\nbodies:\n" + "  - {mass: 0.1, com: [0, 0, 0]}\n" * 5
    )
    robot = toolkit.load_robot(path)
    ik = toolkit.DifferentialIK(robot)
    q = np.array([0.1, 0.4, 0.3, 0.2, 0.1])
    target = robot.position([0.3, 0.6, 0.5, 0.1, 0.2])
    for _ in range(500):
        q = ik.step(q, target, 1e-2).q
        assert robot.within_limits(q)
    assert np.linalg.norm(robot.position(q) - target) < 1e-6
    result = toolkit.solve_ik(robot, target, q0=np.zeros(5))
    assert result.converged, result


def test_posture_acts_in_the_null_space_only(rrpr, phantom):
    """The RRPR's free θ4 drifts to the posture while the tool point tracks as without it."""
    tool = toolkit.PositionTask("tool")
    with_posture = toolkit.DifferentialIK(
        rrpr, tasks=[tool, toolkit.PostureTask([0.0, 0.0, 0.0, 1.0], weight=1e-2, null_space=True)]
    )
    q_a = q_b = np.array([0.3, 0.5, 0.2, 0.0])
    target = rrpr.position([0.35, 0.55, 0.25, 0.0])
    for _ in range(2000):
        q_a = with_posture.step(q_a, target, 1e-3).q
        q_b = SOLVERS["rrpr"].step(q_b, target, 1e-3).q
    assert abs(q_a[3] - 1.0) < 1e-6 and q_b[3] == 0.0
    np.testing.assert_allclose(q_a[:3], q_b[:3], atol=1e-9)
    # the PHANTOM has no null space away from singularities: the posture changes nothing
    posture = toolkit.PostureTask([0.5, 0.5, 0.5], weight=1.0, null_space=True)
    ph = toolkit.DifferentialIK(phantom, tasks=[toolkit.PositionTask("tool"), posture])
    q = np.array([0.1, 0.6, 0.7])
    target = phantom.position([0.12, 0.62, 0.68])
    np.testing.assert_allclose(
        ph.step(q, target, 1e-3).q, SOLVERS["phantom"].step(q, target, 1e-3).q, atol=1e-9
    )
