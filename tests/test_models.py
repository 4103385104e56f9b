"""The CasADi model against finite differences, Pinocchio, URDF and the sheet's closed forms."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import toolkit
from toolkit.consistency import TOLERANCE

from .conftest import random_q

N = 300


def _fd_jacobian(f, q, h=1e-6):
    cols = [(f(q + h * e) - f(q - h * e)) / (2 * h) for e in np.eye(len(q))]
    return np.array(cols).T


@pytest.mark.parametrize("method", ["analytic", "geometric"])
def test_jacobian_matches_finite_differences(robot, method):
    for q in random_q(robot, 50):
        J = robot.jacobian(q, method=method)
        assert J.shape == (3, robot.dof)
        np.testing.assert_allclose(J, _fd_jacobian(robot.position, q), atol=1e-8)


def _heights_phantom(P, q):
    """Heights of the centres of mass (SPEC §3), written from the figure, not from the DH rows."""
    s2, s23 = np.sin(q[1]), np.sin(q[1] + q[2])
    return [P["L0"] - 0.03, P["L0"] + P["d2"] * s2, P["L0"] + P["L2"] * s2 + P["d3"] * s23]


def _heights_rrpr(P, q):
    c1, s1, c2, s2, d3 = np.cos(q[0]), np.sin(q[0]), np.cos(q[1]), np.sin(q[1]), q[2]
    top = P["L0"] + P["L2"] * s1 - P["L3"] * c1 * c2
    return [P["L0"], P["L0"] + P["lambda2"] * s1, top - (d3 - P["lambda3"]) * c1 * s2, top - d3 * c1 * s2]


def test_gravity_is_gradient_of_potential_from_the_figure(robot):
    P = robot.params
    heights = _heights_phantom if robot.name == "phantom" else _heights_rrpr
    masses = [b.mass for b in robot.description.bodies]

    def V(q):
        return np.array([P["g"] * sum(m * h for m, h in zip(masses, heights(P, q)))])

    for q in random_q(robot, 50):
        np.testing.assert_allclose(robot.gravity(q), _fd_jacobian(V, q)[0], atol=1e-8)


def test_casadi_against_pinocchio(robot):
    model = robot.pinocchio()
    data = model.createData()
    fid = model.getFrameId("tool")
    for q in random_q(robot, N):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
        np.testing.assert_allclose(robot.fk(q), data.oMf[fid].homogeneous, atol=TOLERANCE)
        np.testing.assert_allclose(robot.jacobian(q), J, atol=TOLERANCE)
        np.testing.assert_allclose(
            robot.gravity(q), pin.computeGeneralizedGravity(model, data, q), atol=TOLERANCE
        )


def test_casadi_against_closed_forms(robot):
    cf, P = robot.closed_form, robot.params
    for q in random_q(robot, N):
        np.testing.assert_allclose(robot.position(q), cf.position(P, q), atol=TOLERANCE)
        np.testing.assert_allclose(robot.jacobian(q), cf.jacobian(P, q), atol=TOLERANCE)
        np.testing.assert_allclose(robot.gravity(q), cf.gravity(P, q), atol=TOLERANCE)
        J3 = robot.jacobian(q)[:, :3]
        np.testing.assert_allclose(np.linalg.det(J3), cf.det_jacobian(P, q), atol=TOLERANCE)


def test_phantom_vector_loop_agrees_with_dh(phantom):
    for q in random_q(phantom, N):
        p = phantom.closed_form.position_vector_loop(phantom.params, q)
        np.testing.assert_allclose(phantom.position(q), p, atol=TOLERANCE)


def test_urdf_loads_in_pinocchio_with_same_kinematics_and_limits(robot, tmp_path):
    path = tmp_path / f"{robot.name}.urdf"
    path.write_text(robot.to_urdf())
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    assert model.existFrame("tool")
    fid = model.getFrameId("tool")
    np.testing.assert_array_equal(model.lowerPositionLimit, robot.lower)
    np.testing.assert_array_equal(model.upperPositionLimit, robot.upper)
    np.testing.assert_array_equal(model.velocityLimit, robot.velocity_limit)
    np.testing.assert_array_equal(model.effortLimit, robot.effort_limit)
    model.gravity.linear = np.array([0, 0, -robot.params["g"]])
    for q in random_q(robot, 100):
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(data.oMf[fid].homogeneous, robot.fk(q), atol=TOLERANCE)
        np.testing.assert_allclose(
            pin.computeGeneralizedGravity(model, data, q), robot.gravity(q), atol=TOLERANCE
        )


def test_frames_end_at_the_tool(robot):
    q = random_q(robot, 1)[0]
    frames = robot.frames(q)
    assert len(frames) == robot.dof + 1
    np.testing.assert_allclose(frames[0], robot.description.base)
    np.testing.assert_allclose(frames[-1], robot.fk(q))


def test_check_consistency_reports_all_gaps_below_tolerance(robot):
    report = toolkit.check_consistency(robot, samples=100)
    assert report.ok, str(report)
    assert len(report.gaps) >= 10
    assert "FAILED" not in str(report)


# -- the sheet's own results ------------------------------------------------------------


def test_seed_phantom_jacobian_at_zero(phantom):
    """Sheet Q4: J(0) = [[−L2−L3, 0, 0], [−L1, 0, 0], [0, L2+L3, L3]]."""
    P = phantom.params
    L1, L2, L3 = P["L1"], P["L2"], P["L3"]
    expected = np.array([[-L2 - L3, 0, 0], [-L1, 0, 0], [0, L2 + L3, L3]])
    for method in ("analytic", "geometric"):
        np.testing.assert_allclose(phantom.jacobian([0, 0, 0], method=method), expected, atol=1e-15)


def test_seed_phantom_figure_configuration(phantom):
    P = phantom.params
    np.testing.assert_allclose(
        phantom.position([0, 0, np.pi / 2]), [-P["L1"], P["L2"], P["L0"] + P["L3"]], atol=1e-15
    )


def test_seed_rrpr_bT4_at_the_figure(rrpr):
    """Sheet Q4: θ1 = 0, θ2 = π/2, θ4 = 0."""
    P = rrpr.params
    for d3 in (0.0, 0.1, 0.37):
        expected = np.array(
            [[1, 0, 0, -P["L3"] - P["L1"]], [0, -1, 0, P["L2"]], [0, 0, -1, P["L0"] - d3], [0, 0, 0, 1]]
        )
        np.testing.assert_allclose(rrpr.fk([0, np.pi / 2, d3, 0]), expected, atol=1e-15)


def test_seed_rrpr_rotation_b3(rrpr):
    for q in random_q(rrpr, 20):
        np.testing.assert_allclose(rrpr.frames(q)[3][:3, :3], rrpr.closed_form.rotation_b3(q), atol=1e-14)


def test_seed_rrpr_sphere_with_L1_L3_zero():
    """Sheet Q5-Q6: with L1 = L3 = 0, d3 = √(px² + py² + (pz − L0)² − L2²)."""
    r = toolkit.load_robot("rrpr", params={"L1": 0.0, "L3": 0.0})
    L0, L2 = r.params["L0"], r.params["L2"]
    for q in random_q(r, 50):
        px, py, pz = r.position(q)
        assert np.isclose(np.sqrt(px**2 + py**2 + (pz - L0) ** 2 - L2**2), q[2], atol=1e-12)
        assert any(np.isclose(s[2], q[2], atol=1e-12) for s in r.ik([px, py, pz], q_hint=q))
