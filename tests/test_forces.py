"""Force allocation: exact when feasible; within limits and optimal (KKT) when not."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import nnls

import toolkit

from .conftest import random_q
from .exact_projection import project


def test_feasible_force_is_exact_against_closed_forms(robot):
    cf, P = robot.closed_form, robot.params
    rng = np.random.default_rng(0)
    for q in random_q(robot, 50):
        F = rng.normal(0, 0.2, 3)
        expected = cf.jacobian(P, q).T @ F + cf.gravity(P, q)
        result = toolkit.allocate_force(robot, q, F)
        if np.all(np.abs(expected) <= robot.effort_limit):
            assert not result.saturated
            np.testing.assert_allclose(result.tau, expected, atol=1e-12)
            np.testing.assert_allclose(result.force, F)


def _kkt_holds(robot, q, F, result, W):
    """Stationarity W(F* − F) + Σ μ_k s_k J_k = 0 with μ ≥ 0 over the active effort rows."""
    J, g = robot.jacobian(q), robot.gravity(q)
    tau = J.T @ result.force + g
    assert np.all(np.abs(tau) <= robot.effort_limit * (1 + 1e-9))
    active = np.flatnonzero(np.abs(np.abs(tau) - robot.effort_limit) < 1e-7 * robot.effort_limit)
    assert active.size > 0
    A = np.array([np.sign(tau[k]) * J[:, k] for k in active]).T  # outward normals of the active rows
    mu, residual = nnls(A, -W @ (result.force - F))
    return residual < 1e-6 * max(1.0, np.linalg.norm(W @ (result.force - F)))


@pytest.mark.parametrize("weights", [None, [1.0, 1.0, 10.0]])
def test_saturated_force_is_the_nearest_achievable(phantom, weights):
    rng = np.random.default_rng(1)
    W = np.eye(3) if weights is None else np.diag(weights)
    checked = 0
    for q in random_q(phantom, 60, seed=3):
        F = rng.normal(0, 5.0, 3)
        result = toolkit.allocate_force(phantom, q, F, weights=weights)
        if not result.saturated:
            continue
        checked += 1
        assert result.within_limits
        assert np.all(np.abs(result.tau) <= phantom.effort_limit)
        np.testing.assert_allclose(
            result.tau, phantom.jacobian(q).T @ result.force + phantom.gravity(q), atol=1e-8
        )
        assert _kkt_holds(phantom, q, F, result, W)
    assert checked > 20


def test_seed_statics_free_force_costs_no_torque(phantom):
    """Sheet Q4: at θ = 0, F ∝ (L1, −(L2+L3), 0) is carried by the structure."""
    P = phantom.params
    F = 50.0 * np.array([P["L1"], -(P["L2"] + P["L3"]), 0.0])  # far beyond the device's force
    result = toolkit.allocate_force(phantom, [0, 0, 0], F)
    assert not result.saturated
    np.testing.assert_allclose(result.tau, phantom.gravity([0, 0, 0]), atol=1e-12)
    np.testing.assert_allclose(result.free_force, F, atol=1e-9)


def test_seed_statics_at_zero_by_the_sheet_formulas(phantom):
    P = phantom.params
    L1, L2, L3 = P["L1"], P["L2"], P["L3"]
    F = np.array([0.3, -0.2, 0.5])
    tau = toolkit.allocate_force(phantom, [0, 0, 0], F).tau - phantom.gravity([0, 0, 0])
    np.testing.assert_allclose(tau, [-(L2 + L3) * F[0] - L1 * F[1], (L2 + L3) * F[2], L3 * F[2]], atol=1e-15)


def test_contact_form_is_the_same_law(rrpr):
    """Sheet RRPR Q11: τ = τ_gravity − Jᵀ F_env→robot."""
    for q in random_q(rrpr, 20):
        F_env = np.array([2.0, -1.0, 3.0])
        tau = toolkit.contact_torques(rrpr, q, F_env)
        np.testing.assert_allclose(
            tau,
            rrpr.closed_form.gravity(rrpr.params, q) - rrpr.closed_form.jacobian(rrpr.params, q).T @ F_env,
            atol=1e-12,
        )
        np.testing.assert_allclose(
            toolkit.allocate_force(rrpr, q, F_env, force_on="robot").tau, tau, atol=1e-12
        )


def test_gravity_compensation(robot):
    for q in random_q(robot, 20):
        result = toolkit.gravity_compensation(robot, q)
        np.testing.assert_allclose(result.tau, robot.closed_form.gravity(robot.params, q), atol=1e-12)


def test_gravity_beyond_limits_is_reported():
    heavy = toolkit.load_robot("rrpr", params={"m3": 200.0})
    result = toolkit.allocate_force(heavy, [0.0, 0.0, 0.2, 0.0], [0.0, 0.0, 0.0])
    assert result.saturated
    assert np.all(np.abs(result.tau) <= heavy.effort_limit + 1e-9) or not result.within_limits


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"F": [1, 2]}, "F"),
        ({"F": [1, np.nan, 2]}, "F"),
        ({"F": [1, 2, 3], "weights": [1, 0, 1]}, "weights"),
        ({"F": [1, 2, 3], "force_on": "hand"}, "force_on"),
        ({"F": [1, 2, 3], "solver": "gurobi"}, "solver"),
    ],
)
def test_bad_arguments(phantom, kwargs, field):
    with pytest.raises(toolkit.ToolkitError, match=f"^{field}: "):
        toolkit.allocate_force(phantom, [0.1, 0.2, 0.3], **kwargs)


@pytest.mark.parametrize("solver", ["casadi", "proxqp"])
@pytest.mark.slow
def test_near_singular_saturated_allocations_stay_within_limits(phantom, solver):
    """Regression: a warm-started ProxSuite once declared these QPs infeasible near θ3 = 0."""
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(3000):
        q = rng.uniform(phantom.lower, phantom.upper)
        q[2] = rng.normal(0, 1e-3)
        F = rng.normal(0, 8.0, 3)
        result = toolkit.allocate_force(phantom, q, F, solver=solver)
        assert np.all(np.abs(result.tau) <= phantom.effort_limit)
        tau = phantom.jacobian(q).T @ result.force + phantom.gravity(q)
        assert np.all(np.abs(tau) <= phantom.effort_limit + 1e-9)
        if result.saturated and checked < 200:
            checked += 1
            assert _kkt_holds(phantom, q, F, result, np.eye(3))
    assert checked == 200


@pytest.mark.parametrize("name", ["phantom", "rrpr"])
def test_both_saturated_solvers_agree_and_are_optimal(name):
    """The compiled active-set enumeration and ProxSuite give the same nearest force (KKT holds)."""
    robot = toolkit.load_robot(name)
    rng = np.random.default_rng(7)
    scale = 8.0 if name == "phantom" else 500.0
    compared = 0
    for q in random_q(robot, 300, seed=21):
        F = rng.normal(0, scale, 3)
        a = toolkit.allocate_force(robot, q, F)
        b = toolkit.allocate_force(robot, q, F, solver="proxqp")
        assert a.saturated == b.saturated
        if a.saturated and a.within_limits:
            compared += 1
            np.testing.assert_allclose(a.force, b.force, atol=1e-6 * scale)
            if compared <= 60:
                assert _kkt_holds(robot, q, F, a, np.eye(3))
    assert compared > 100


@pytest.mark.slow
def test_the_nearest_force_is_the_exact_projection_also_from_far_away(phantom):
    """The saturated nearest force against an exact rational projection of the same floats
    (tests/exact_projection.py), for requests of 10 N to 10⁶ N: within 1e-12 ‖F‖ (round-off
    of a projection from that far). It used to pick a wrong vertex by up to 270 N for a 1 kN
    request at a near-singular configuration (a sign test on multipliers of order 10⁵)."""
    rng = np.random.default_rng(7)
    lim = phantom.effort_limit
    for _ in range(25):
        q = rng.uniform(phantom.lower, phantom.upper)
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        J, g = phantom.jacobian(q), phantom.gravity(q)
        for magnitude in (10.0, 1e3, 1e6):
            exact = project([1, 1, 1], magnitude * d, list(J.T), list(-lim - g), list(lim - g))
            for solver in ("auto", "proxqp"):
                force = toolkit.allocate_force(phantom, q, magnitude * d, solver=solver).force
                assert np.abs(force - exact).max() <= 1e-12 * magnitude + 1e-9, (solver, magnitude)


def test_forces_beyond_the_documented_range_are_refused(phantom):
    """Above MAX_FORCE (1e9 N a component): an InputError naming F (it used to clip τ and
    report a force of 1e156 N or inf)."""
    assert toolkit.forces.MAX_FORCE == 1e9
    toolkit.allocate_force(phantom, [0.1, 0.5, 0.3], [1e9, 0, 0])
    for F in ([1.01e9, 0, 0], [0, 0, -1e230], [1e300, 1e300, 1e300]):
        with pytest.raises(toolkit.InputError, match="F: a component of"):
            toolkit.allocate_force(phantom, [0.1, 0.5, 0.3], F)
