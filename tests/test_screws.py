"""Unit tests of the screw geometry and subproblems (:mod:`toolkit.closed_form.screws`).

References: Pinocchio (the Puma 560's forward model, its WORLD-frame Jacobian, joint placements,
``exp3`` and ``exp6``), numpy (``cross``, ``inv``, least squares) and the subproblems' defining
equations, each solved for a configuration drawn first (its angle must be among the answers).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import toolkit
from toolkit.closed_form import screws

RNG = np.random.default_rng(21)


def unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def wrap(a) -> np.ndarray:
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def rot(axis, angle) -> np.ndarray:
    return pin.exp3(np.asarray(axis, float) * angle)


@pytest.fixture(scope="module")
def puma() -> toolkit.Robot:
    return toolkit.load_robot("puma560")


@pytest.fixture(scope="module")
def geometry(puma) -> screws.ChainGeometry:
    return screws.chain_geometry(puma.description)


def configurations(robot, n=5) -> np.ndarray:
    return np.random.default_rng(4).uniform(robot.lower, robot.upper, (n, robot.dof))


# -- the chain's lines ------------------------------------------------------------------------------
def test_product_of_exponentials_is_pinocchios_forward_model(puma, geometry):
    model = puma.pinocchio()
    data = model.createData()
    fid = model.getFrameId("tool")
    Q = configurations(puma)
    T = screws.forward(geometry, Q)
    for q, Tq in zip(Q, T):
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(Tq, data.oMf[fid].homogeneous, atol=1e-12)
    np.testing.assert_allclose(geometry.home, pin_home(model, fid), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(geometry.axes, axis=1), 1.0)
    assert geometry.dof == 6 and geometry.revolute == (True,) * 6


def pin_home(model, fid) -> np.ndarray:
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.zeros(model.nq))
    return data.oMf[fid].homogeneous


def test_space_jacobian_is_pinocchios_world_jacobian(puma, geometry):
    model = puma.pinocchio()
    data = model.createData()
    fid = model.getFrameId("tool")
    Q = configurations(puma, 3)
    J = screws.space_jacobian(geometry, Q)
    for q, Jq in zip(Q, J):
        pin.framesForwardKinematics(model, data, q)
        expected = pin.computeFrameJacobian(model, data, q, fid, pin.WORLD)  # (v at the origin, ω)
        np.testing.assert_allclose(Jq[:3], expected[3:], atol=1e-12)
        np.testing.assert_allclose(Jq[3:], expected[:3], atol=1e-12)


def test_lines_at_follow_pinocchios_joints(puma, geometry):
    model = puma.pinocchio()
    data = model.createData()
    q = configurations(puma, 1)[0]
    axes, points = screws.lines_at(geometry, q)
    pin.forwardKinematics(model, data, q)
    for k in range(puma.dof):
        M = data.oMi[k + 1]
        world_axis = M.rotation @ np.array([0.0, 0.0, 1.0])  # the DH joints turn about their z
        assert abs(abs(axes[k] @ world_axis) - 1) < 1e-12
        assert np.linalg.norm(np.cross(points[k] - M.translation, world_axis)) < 1e-12


def test_motions_are_exponentials_of_the_joint_twists(geometry):
    angles = RNG.uniform(-3, 3, 4)
    for k in range(geometry.dof):
        w, p = geometry.axes[k], geometry.points[k]
        E = screws.motions(geometry, k, angles)
        for angle, Ek in zip(angles, E):
            twist = pin.Motion(-np.cross(w, p) * angle, w * angle)  # (v, ω) of a turn about (w, p)
            np.testing.assert_allclose(Ek, pin.exp6(twist).homogeneous, atol=1e-12)


def test_a_prismatic_motion_is_a_translation():
    rrpr = toolkit.load_robot("rrpr")
    g = screws.chain_geometry(rrpr.description)
    assert g.revolute == (True, True, False, True)
    E = screws.motions(g, 2, np.array([0.3]))[0]
    np.testing.assert_allclose(E[:3, :3], np.eye(3))
    np.testing.assert_allclose(E[:3, 3], 0.3 * g.axes[2], atol=1e-15)
    q = np.array([[0.4, -0.2, 0.25, 1.0]])
    np.testing.assert_allclose(screws.forward(g, q)[0], rrpr.fk(q[0]), atol=1e-12)


def test_rigid_inverse_and_rotations():
    axis = unit([1.0, -2.0, 0.5])
    angles = RNG.uniform(-4, 4, 5)
    R = screws.rotations(axis, angles)
    for angle, Rk in zip(angles, R):
        np.testing.assert_allclose(Rk, rot(axis, angle), atol=1e-14)
    E = np.zeros((5, 4, 4))
    E[:, :3, :3], E[:, :3, 3], E[:, 3, 3] = R, RNG.normal(size=(5, 3)), 1.0
    np.testing.assert_allclose(screws.rigid_inverse(E), np.linalg.inv(E), atol=1e-12)
    point, x = np.array([0.1, 0.2, -0.3]), RNG.normal(size=(5, 3))
    turned = screws.rotate(axis, point, angles, x)
    for k in range(5):
        np.testing.assert_allclose(turned[k], point + rot(axis, angles[k]) @ (x[k] - point), atol=1e-14)


def test_vector_helpers_against_numpy():
    a, b = RNG.normal(size=(6, 3)), RNG.normal(size=(6, 3))
    np.testing.assert_allclose(screws.cross(a, b), np.cross(a, b), atol=1e-15)
    np.testing.assert_allclose(screws.cross(a[0], b[0]), np.cross(a[0], b[0]), atol=1e-15)
    np.testing.assert_allclose(screws.dot(a, b), (a * b).sum(axis=1), atol=1e-15)
    np.testing.assert_array_equal(screws.twice(np.array([1, 2])), [1, 1, 2, 2])
    assert screws.parallel(unit([1, 1, 0]), -unit([1, 1, 0]))
    assert not screws.parallel(unit([1, 1, 0]), unit([1, 1, 1e-6]))


def test_meeting_point_and_foot():
    centre = np.array([0.3, -0.1, 0.5])
    axes = np.array([unit([1, 0, 0]), unit([0, 1, 1]), unit([1, 2, 3])])
    points = centre + np.array([2.0, -1.0, 0.5])[:, None] * axes  # a point of each line through centre
    np.testing.assert_allclose(screws.meeting_point(points, axes, 1.0), centre, atol=1e-12)
    skew_points = points + np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.01, 0.0, 0.0]])
    assert screws.meeting_point(skew_points, axes, 1.0) is None  # the third line misses by ~1 cm
    parallel_axes = np.array([axes[0], axes[0], axes[0]])
    assert screws.meeting_point(points, parallel_axes, 1.0) is None
    x = RNG.normal(size=(4, 3))
    f = screws.foot(points[2], axes[2], x)
    np.testing.assert_allclose((x - f) @ axes[2], 0.0, atol=1e-14)  # perpendicular to the line
    np.testing.assert_allclose(np.cross(f - centre, axes[2]), 0.0, atol=1e-14)  # on the line


# -- subproblems ------------------------------------------------------------------------------------
def test_subproblem_1_angle_between():
    axis = unit([0.2, -0.5, 1.0])
    theta = RNG.uniform(-3.1, 3.1, 8)
    x = RNG.normal(size=(8, 3))
    y = np.einsum("nij,nj->ni", np.array([rot(axis, t) for t in theta]), x)
    np.testing.assert_allclose(screws.angle_between(axis, x, y, np.zeros(8)), theta, atol=1e-12)
    # a vector on the axis: the angle is free, the hint is returned
    on_axis = np.array([2.0 * axis])
    assert screws.angle_between(axis, on_axis, on_axis, np.array([0.7]))[0] == 0.7


def test_subproblem_2_two_axes():
    a, b = unit([0.0, 0.0, 1.0]), unit([0.0, 1.0, 0.3])
    ta, tb = RNG.uniform(-3, 3, 6), RNG.uniform(-3, 3, 6)
    x = RNG.normal(size=(6, 3))
    y = np.array([rot(a, p) @ rot(b, r) @ v for p, r, v in zip(ta, tb, x)])
    za, zb, ok = screws.two_axes_angles(a, b, x, y, np.zeros(6), np.zeros(6))
    assert za.shape == zb.shape == ok.shape == (12,) and ok.all()
    for i in range(12):
        np.testing.assert_allclose(rot(a, za[i]) @ rot(b, zb[i]) @ x[i // 2], y[i // 2], atol=1e-10)
    for k in range(6):
        gaps = np.hypot(wrap(za[2 * k : 2 * k + 2] - ta[k]), wrap(zb[2 * k : 2 * k + 2] - tb[k]))
        assert gaps.min() < 1e-9
    # x = a to y = −a: the middle point would be −a (a · z = a · y) with b · z = b · x = a · b,
    # and −a · b ≠ a · b: no solution
    far = screws.two_axes_angles(a, b, np.array([a]), np.array([-a]), np.zeros(1), np.zeros(1))[2]
    assert not far.any()


def test_subproblem_3_distance():
    axis, point = unit([1.0, 1.0, 0.0]), np.array([0.0, 0.2, 0.1])
    theta = RNG.uniform(-3, 3, 6)
    x, y = RNG.normal(size=(6, 3)), RNG.normal(size=(6, 3))
    delta = np.array([np.linalg.norm(point + rot(axis, t) @ (v - point) - w) for t, v, w in zip(theta, x, y)])
    angles, ok = screws.distance_angles(axis, point, x, y, delta, np.zeros(6))
    assert ok.all()
    for i in range(12):
        moved = point + rot(axis, angles[i]) @ (x[i // 2] - point)
        assert np.linalg.norm(moved - y[i // 2]) == pytest.approx(delta[i // 2], abs=1e-9)
    for k in range(6):
        assert np.abs(wrap(angles[2 * k : 2 * k + 2] - theta[k])).min() < 1e-7
    # farther than any turn can bring x: no solution
    _, ok = screws.distance_angles(axis, point, x[:1], y[:1], np.array([100.0]), np.zeros(1))
    assert not ok.any()


def test_subproblem_4_plane():
    axis, h = unit([0.0, 0.3, 1.0]), unit([1.0, 0.0, 0.2])
    theta = RNG.uniform(-3, 3, 6)
    x = RNG.normal(size=(6, 3))
    d = np.array([h @ rot(axis, t) @ v for t, v in zip(theta, x)])
    angles, ok = screws.plane_angles(axis, h, x, d, np.zeros(6))
    assert ok.all()
    for i in range(12):
        assert h @ rot(axis, angles[i]) @ x[i // 2] == pytest.approx(d[i // 2], abs=1e-10)
    for k in range(6):
        assert np.abs(wrap(angles[2 * k : 2 * k + 2] - theta[k])).min() < 1e-7
    _, ok = screws.plane_angles(axis, h, x[:1], np.array([50.0]), np.zeros(1))
    assert not ok.any()
    # x along the axis: h · x does not depend on θ, the hint is taken where d matches
    angles, ok = screws.plane_angles(axis, h, np.array([axis]), np.array([h @ axis]), np.array([0.4]))
    assert ok.all() and np.allclose(angles, 0.4)


# -- polishing ----------------------------------------------------------------------------------
def test_polish_brings_a_perturbed_solution_onto_its_pose(puma, geometry):
    Q = configurations(puma, 3)
    G = screws.motion_product(geometry, Q)
    np.testing.assert_allclose(G @ geometry.home, screws.forward(geometry, Q), atol=1e-14)
    rough = Q + 1e-8 * RNG.normal(size=Q.shape)
    ok = np.ones((3, 1), bool)
    polished = screws.polish(geometry, G, rough[:, None, :], ok)[:, 0, :]
    before = np.abs(screws.motion_product(geometry, rough) - G).max()
    after = np.abs(screws.motion_product(geometry, polished) - G).max()
    assert before > 1e-9 and after < 1e-13
    # far candidates (1e-3 rad off) and unmarked ones are left as they are
    far = Q + 1e-3
    np.testing.assert_array_equal(screws.polish(geometry, G, far[:, None, :], ok)[:, 0, :], far)
    none = np.zeros((3, 1), bool)
    np.testing.assert_array_equal(screws.polish(geometry, G, rough[:, None, :], none)[:, 0, :], rough)
