"""Full IK: random reachable targets, singular starts, unreachable targets, statuses."""

from __future__ import annotations

import numpy as np
import pytest

import toolkit

from .conftest import random_q


@pytest.mark.parametrize("name", ["phantom", "rrpr"])
@pytest.mark.slow
def test_ten_thousand_random_reachable_targets(name):
    robot = toolkit.load_robot(name)
    targets, starts = random_q(robot, 10_000, seed=11), random_q(robot, 10_000, seed=12)
    failures = 0
    for qt, q0 in zip(targets, starts):
        p = robot.position(qt)
        result = toolkit.solve_ik(robot, p, q0)
        ok = (
            result.converged
            and robot.within_limits(result.q)
            and np.linalg.norm(robot.position(result.q) - p) <= 1e-9
        )
        failures += not ok
    assert failures == 0


def test_singular_starts_converge(phantom, rrpr):
    for robot, q0 in ((phantom, [0, 0, 0]), (phantom, [0.5, 1.0, 0.0]), (rrpr, [0.3, 0.2, 0.0, 0.0])):
        for qt in random_q(robot, 100, seed=4):
            result = toolkit.solve_ik(robot, robot.position(qt), q0)
            assert result.converged, result


def _lost_target(robot, q, distance=0.03):
    p = robot.position(q)
    u = toolkit.singularity(robot, q).lost_directions[0]
    shoulder = robot.frames(q)[1][:3, 3]
    if u @ (p - shoulder) > 0:
        u = -u  # towards the joint-2 axis
    return p + distance * u


def test_stretched_phantom_reaches_the_nearer_target_and_reports_the_escape(phantom):
    q0 = np.array([0.0, 0.8, 0.0])
    target = _lost_target(phantom, q0)
    for use_closed_form in (True, False):
        result = toolkit.solve_ik(phantom, target, q0, use_closed_form=use_closed_form)
        assert result.status == "converged" and result.error <= 1e-9
        assert any("null motion" in e for e in result.escapes)
        np.testing.assert_allclose(result.q, phantom.ik(target)[0], atol=1e-8)


def test_stretched_at_zero_the_limits_exclude_every_solution(phantom):
    """From θ = 0 the nearer point at the same height needs θ2 < 0 or θ3 < −0.81: unreachable, which
    only the closed form proves (the target is inside the reach shell); without it, not_found."""
    q0 = np.zeros(3)
    target = _lost_target(phantom, q0)
    assert phantom.ik(target) == []
    for use_closed_form in (True, False):
        result = toolkit.solve_ik(phantom, target, q0, use_closed_form=use_closed_form)
        assert result.status == ("unreachable" if use_closed_form else "not_found")
        assert not result.converged
        assert result.nearest_point is not None
        np.testing.assert_allclose(result.nearest_point, phantom.position(result.q), atol=1e-15)
        assert "theta3" in result.active_limits  # pinned at its lower limit
        # the nearest point found is a constrained local minimum (projected gradient ~ 0)
        grad = -phantom.jacobian(result.q).T @ (target - phantom.position(result.q))
        free = ~(np.isclose(result.q, phantom.lower) | np.isclose(result.q, phantom.upper))
        assert np.linalg.norm(grad[free]) < 1e-10


def test_far_target_is_unreachable_with_nearest_point(rrpr):
    result = toolkit.solve_ik(rrpr, [0.0, 3.0, 0.5])
    assert result.status == "unreachable"
    assert "d3" in result.active_limits


def test_start_outside_the_limits_is_projected(phantom):
    result = toolkit.solve_ik(phantom, phantom.position([0.1, 0.5, 0.5]), q0=[3.0, -1.0, 0.0])
    assert result.projected_start and result.converged


def test_nearest_closed_form_on_request(phantom):
    q = np.array([0.2, 0.6, 0.5])
    result = toolkit.solve_ik(phantom, phantom.position(q), q + 0.05, nearest_closed_form=True)
    np.testing.assert_allclose(result.closed_form, q, atol=1e-9)
    assert "nearest closed-form solution" in str(result)


@pytest.mark.parametrize("solver", ["proxqp", "daqp"])
def test_python_backends_converge(phantom, solver):
    for qt in random_q(phantom, 20, seed=9):
        result = toolkit.solve_ik(phantom, phantom.position(qt), solver=solver, tol=1e-7)
        assert result.converged


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"target": [0, 0]}, "target"),
        ({"target": [0, 0, "a"]}, "target"),
        ({"target": [0, 0, 0.2], "q0": [0, 0]}, "q0"),
        ({"target": [0, 0, 0.2], "tol": 0}, "tol"),
        ({"target": [0, 0, 0.2], "max_iterations": 0}, "max_iterations"),
    ],
)
def test_bad_arguments(phantom, kwargs, field):
    with pytest.raises(toolkit.InputError, match=f"^{field}: "):
        toolkit.solve_ik(phantom, **kwargs)


@pytest.mark.slow
def test_solve_ik_never_leaves_limits_or_returns_nan():
    from hypothesis import given, settings
    from hypothesis import strategies as st

    robots = {name: toolkit.load_robot(name) for name in ("phantom", "rrpr")}

    @settings(max_examples=150, deadline=None)
    @given(
        st.sampled_from(sorted(robots)),
        st.tuples(*[st.floats(-3.0, 3.0)] * 3),
        st.lists(st.floats(-4.0, 4.0), min_size=4, max_size=4),
    )
    def check(name, p, q0):
        robot = robots[name]
        result = toolkit.solve_ik(robot, np.array(p), np.array(q0[: robot.dof]), max_iterations=60)
        assert np.all(np.isfinite(result.q)) and robot.within_limits(result.q)
        assert result.status in ("converged", "unreachable", "not_found")
        assert np.isfinite(result.error) and result.error == pytest.approx(
            np.linalg.norm(robot.position(result.q) - np.array(p)), abs=1e-12
        )

    check()
