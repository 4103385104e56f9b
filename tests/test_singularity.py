"""Singularity reports and the symbolic singular set, against the sheet and the closed forms."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import toolkit

from .conftest import random_q


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def test_seed_statics_at_theta_zero(phantom):
    """Sheet Q4: τ2, τ3 depend on F_z alone; F ∝ (L1, −(L2+L3), 0) costs no torque."""
    P = phantom.params
    L1, L2, L3 = P["L1"], P["L2"], P["L3"]
    report = toolkit.singularity(phantom, [0, 0, 0])
    assert report.singular and report.sigma_min < 1e-12 and abs(report.det) < 1e-15
    free = _unit([L1, -(L2 + L3), 0])
    assert report.free_forces.shape == (1, 3)
    assert abs(abs(report.free_forces[0] @ free) - 1) < 1e-12
    null = _unit([0, L3, -(L2 + L3)])
    assert abs(abs(report.null_motions[0] @ null) - 1) < 1e-12
    text = "\n".join(report.findings)
    assert "τ[theta2] = 0.2665·F_z: it depends on F_z alone" in text
    assert "τ[theta3] = 0.1325·F_z" in text
    # the sheet's own matrix: Jᵀ F = 0 for the free force
    J_seed = np.array([[-L2 - L3, 0, 0], [-L1, 0, 0], [0, L2 + L3, L3]])
    np.testing.assert_allclose(J_seed.T @ free, 0, atol=1e-15)


def test_regular_configuration(phantom):
    for q in random_q(phantom, 20):
        if abs(np.sin(q[2])) < 0.05:
            continue
        r = toolkit.singularity(phantom, q)
        assert not r.singular and r.null_motions.shape == (0, 3)
        assert np.isclose(r.det, phantom.closed_form.det_jacobian(phantom.params, q), atol=1e-14)
        assert np.isclose(r.manipulability, abs(r.det), atol=1e-14)


def test_rrpr_theta4_is_always_a_null_motion(rrpr):
    r = toolkit.singularity(rrpr, [0.2, 0.4, 0.2, 0.1])
    assert not r.singular
    np.testing.assert_allclose(np.abs(r.null_motions), [[0, 0, 0, 1]], atol=1e-12)
    r0 = toolkit.singularity(rrpr, [0.2, 0.4, 0.0, 0.1])
    assert r0.singular and r0.null_motions.shape == (2, 4)


def test_tolerance_is_configurable(phantom):
    q = [0.1, 0.4, 1e-4]
    assert not toolkit.singularity(phantom, q, tol=1e-6).singular
    assert toolkit.singularity(phantom, q, tol=1e-3).singular
    with pytest.raises(toolkit.InputError, match="tol"):
        toolkit.singularity(phantom, q, tol=-1)


def _factor_values(robot, factor, q):
    subs = {sp.Symbol(k, real=True): v for k, v in robot.params.items()}
    subs.update({sp.Symbol(n, real=True): x for n, x in zip(robot.joint_names, q)})
    return float(factor.expression.subs(subs))


@pytest.mark.slow
def test_phantom_singular_set_has_both_factors(phantom):
    s = toolkit.singular_set(phantom)
    equations = [f.equation for f in s.factors]
    assert equations == ["sin(theta3) = 0", "L2*cos(theta2) + L3*cos(theta2 + theta3) = 0"]
    assert "sheet's answer" in s.factors[0].meaning and "not in the sheet" in s.factors[1].meaning
    P = phantom.params
    # points on each factor make J singular (checked numerically, independently)
    for t2 in np.linspace(0.1, 1.5, 5):
        for t3 in (0.0, np.pi):
            assert abs(_factor_values(phantom, s.factors[0], [0.3, t2, t3])) < 1e-12
            assert np.linalg.svd(phantom.jacobian([0.3, t2, t3]))[1][-1] < 1e-12
        # A = 0: L2 c2 + L3 c23 = 0 -> θ3 = acos(−L2 c2 / L3) − θ2
        c = -P["L2"] * np.cos(t2) / P["L3"]
        if abs(c) <= 1:
            t3 = np.arccos(c) - t2
            assert abs(_factor_values(phantom, s.factors[1], [0.3, t2, t3])) < 1e-12
            assert np.linalg.svd(phantom.jacobian([0.3, t2, t3]))[1][-1] < 1e-12
    # the product of the factors is det J up to a constant
    ratios = []
    for q in random_q(phantom, 10):
        prod = np.prod([_factor_values(phantom, f, q) for f in s.factors])
        ratios.append(phantom.closed_form.det_jacobian(P, q) / prod)
    np.testing.assert_allclose(ratios, -P["L2"] * P["L3"], rtol=1e-10)


@pytest.mark.slow
def test_rrpr_singular_set_has_both_factors(rrpr):
    s = toolkit.singular_set(rrpr)
    assert [f.equation for f in s.factors] == ["d3 = 0", "L3*cos(theta2) + d3*sin(theta2) = 0"]
    assert s.factors[0].joints == ["d3"] and s.factors[1].joints == ["theta2", "d3"]
    for t2 in (0.5, 1.0, 2.0):
        d3 = -rrpr.params["L3"] / np.tan(t2)
        if 0 < d3 < 0.4:
            assert np.linalg.svd(rrpr.jacobian([0.2, t2, d3, 0.0]))[1][-1] < 1e-12


@pytest.mark.slow
def test_singular_set_of_an_arm_without_closed_form(tmp_path):
    """A 3R arm with no bundled meanings still gets its factors and a numeric meaning."""
    text = """
name: elbow3r
params: {a2: 0.3, a3: 0.25, g: 9.81}
base: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
joints:
  - {name: q1, type: revolute, theta: 0, d: 0.2, a: 0, alpha: pi/2,
     limits: {lower: -3, upper: 3, velocity: 1, effort: 5}}
  - {name: q2, type: revolute, theta: 0, d: 0, a: a2, alpha: 0,
     limits: {lower: -3, upper: 3, velocity: 1, effort: 5}}
  - {name: q3, type: revolute, theta: 0, d: 0, a: a3, alpha: 0,
     limits: {lower: -3, upper: 3, velocity: 1, effort: 5}}
bodies: [{mass: 1, com: [0, 0, 0]}, {mass: 1, com: [0, 0, 0]}, {mass: 1, com: [0, 0, 0]}]
"""
    path = tmp_path / "elbow3r.yaml"
    path.write_text(text)
    s = toolkit.singular_set(toolkit.load_robot(path))
    assert "sin(q3) = 0" in [f.equation for f in s.factors]
    assert all("null motion" in f.meaning for f in s.factors)


@pytest.mark.slow
def test_symbolic_determinant_agrees_with_the_casadi_model(robot):
    """The SymPy det J, at the file's parameter values, against det of the CasADi Jacobian."""
    s = toolkit.singular_set(robot)
    subs = {sp.Symbol(k, real=True): v for k, v in robot.params.items()}
    f = sp.lambdify([sp.Symbol(n, real=True) for n in robot.joint_names], s.determinant.subs(subs), "numpy")
    for q in random_q(robot, 30):
        J = robot.jacobian(q)[:, :3]
        assert np.isclose(float(f(*q)), np.linalg.det(J), atol=1e-14)


# -- naming the singularity at q -------------------------------------------------------------


def _meanings(report) -> list[str]:
    return [meaning.split(":")[0] for _, meaning in report.factors]


def test_pose_singularities_are_named(tmp_path):
    """At configurations written from the arms' tables (not from the code): the UR5's wrist at
    q5 = 0, elbow at q3 = 0, shoulder where a2 cos q2 + a3 cos(q2 + q3) + d5 sin(q2 + q3 + q4) = 0;
    the Puma's wrist at q5 = 0, elbow where d4 cos q3 + a3 sin q3 = 0."""
    from .test_any_arm import UR5

    path = tmp_path / "ur5.yaml"
    path.write_text(UR5)
    ur5, puma = toolkit.load_robot(path), toolkit.load_robot("puma560")
    q = np.array([0.3, -1.1, 1.2, 0.4, 0.9, 0.2])
    assert not toolkit.singularity(ur5, q, task="pose").singular
    assert toolkit.singularity(ur5, q, task="pose").factors == []
    wrist = toolkit.singularity(ur5, [0.3, -1.1, 1.2, 0.4, 0.0, 0.2], task="pose")
    assert wrist.singular and _meanings(wrist) == ["wrist"]
    assert any(f.startswith("on the singular set") and "wrist:" in f for f in wrist.findings)
    assert _meanings(toolkit.singularity(ur5, [0.3, -1.1, 0.0, 0.4, 0.9, 0.2], task="pose")) == ["elbow"]
    P = ur5.params
    q2, q3 = -1.5, -0.2  # q4 solving the shoulder factor: sin(q2 + q3 + q4) = −(a2 c2 + a3 c23) / d5
    q4 = np.arcsin(-(P["a2"] * np.cos(q2) + P["a3"] * np.cos(q2 + q3)) / P["d5"]) - q2 - q3
    shoulder = toolkit.singularity(ur5, [0.3, q2, q3, q4, 0.9, 0.2], task="pose")
    assert shoulder.singular and _meanings(shoulder) == ["shoulder"]
    both = toolkit.singularity(ur5, [0.3, -1.1, 0.0, 0.4, 0.0, 0.2], task="pose")
    assert sorted(_meanings(both)) == ["elbow", "wrist"]
    assert _meanings(toolkit.singularity(puma, [0.1, 0.5, -0.3, 0.4, 0.0, 0.2], task="pose")) == ["wrist"]
    Pp = puma.params
    elbow = toolkit.singularity(puma, [0.1, 0.5, np.arctan2(-Pp["d4"], Pp["a3"]), 0.4, 0.7, 0.2], task="pose")
    assert elbow.singular and _meanings(elbow) == ["elbow"]
    # the position Jacobian has its own factors: the pose family's are not named for it
    assert toolkit.singularity(ur5, [0.3, -1.1, 1.2, 0.4, 0.0, 0.2]).factors == []


def test_the_sheet_families_name_their_factors(phantom):
    report = toolkit.singularity(phantom, [0.2, 0.5, 0.0])
    assert report.singular and [eq for eq, _ in report.factors] == ["sin(theta3) = 0"]
    assert toolkit.singularity(phantom, [0.2, 0.5, 0.7]).factors == []
