"""The proxy (toolkit.haptics.proxy): its projections against a reference QP solve (DAQP called
directly, numpy's linear algebra, closed forms), and the Proxy's contracts on planes, spheres
and boxes: never inside, the spring force, the friction cone, reset, bad inputs."""

from __future__ import annotations

import math

import daqp
import numpy as np
import pytest
from scipy.optimize import minimize

from toolkit import InputError
from toolkit.haptics import Box, Plane, Proxy, Scene, Sphere
from toolkit.haptics.proxy import (
    SKIN,
    _active_set,
    _inside,
    _on_edge,
    _on_planes,
    _project,
    _project_few,
    _solve_gram,
)

K = 700.0


def _polyhedron(rng, m: int):
    """m random unit normals, offsets that leave a point p strictly inside ``N y ≥ h``."""
    N = rng.normal(size=(m, 3))
    N /= np.linalg.norm(N, axis=1)[:, None]
    p = rng.normal(size=3)
    h = N @ p - rng.uniform(0.05, 1.0, m)
    return N, h, p


def _nearest(goal, N, h):
    """The point of ``{y : N y ≥ h}`` nearest ``goal`` and its multipliers, by DAQP's dual
    active-set method (a different algorithm from the module's primal enumeration)."""
    y, _, flag, info = daqp.solve(np.eye(3), -np.asarray(goal), N, np.full(len(h), 1e30), h)
    assert flag == 1
    return y, -np.asarray(info["lam"])


def _rows(N):
    return [tuple(float(v) for v in n) for n in N]


# -- the projections ----------------------------------------------------------------------------


@pytest.mark.parametrize("m", [1, 2, 3, 4])
def test_project_few_is_the_nearest_point_of_the_polyhedron(m):
    """On 300 random polyhedra of m planes, the point and the multipliers equal DAQP's."""
    rng = np.random.default_rng(m)
    for _ in range(300):
        N, h, _ = _polyhedron(rng, m)
        goal = 2 * rng.normal(size=3)
        solved = _project_few(tuple(goal), _rows(N), list(h))
        assert solved is not None
        y, active, lam = solved
        y_ref, lam_ref = _nearest(goal, N, h)
        np.testing.assert_allclose(y, y_ref, atol=1e-9)
        full = np.zeros(m)
        full[list(active)] = lam
        np.testing.assert_allclose(full, lam_ref, atol=1e-9)
        assert set(np.flatnonzero(lam_ref > 1e-9)) <= set(active)


def test_project_few_free_goal_is_returned_as_is():
    """A goal that holds every plane is its own projection, with no active plane."""
    N = [(0.0, 0.0, 1.0), (1.0, 0.0, 0.0)]
    assert _project_few((0.5, 0.1, 0.2), N, [0.0, 0.0]) == ((0.5, 0.1, 0.2), (), ())
    assert _project_few((0.5, 0.1, 0.2), [], []) == ((0.5, 0.1, 0.2), (), ())
    assert _project_few((0.5, 0.1, 0.2), N[:1], [0.0]) == ((0.5, 0.1, 0.2), (), ())


def test_project_few_on_a_corner_by_hand():
    """The octant x, y, z ≥ 1: the goal (−1, 0, 3) goes to (1, 1, 3) (planes x and y active,
    λ = 2 and 1); the goal at the origin goes to the corner (1, 1, 1), λ = 1 each."""
    N = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]
    y, active, lam = _project_few((-1.0, 0.0, 3.0), N, [1.0, 1.0, 1.0])
    np.testing.assert_allclose(y, [1, 1, 3], atol=1e-15)
    assert active == (0, 1)
    np.testing.assert_allclose(lam, [2, 1], atol=1e-15)
    y, active, lam = _project_few((0.0, 0.0, 0.0), N, [1.0, 1.0, 1.0])
    np.testing.assert_allclose(y, [1, 1, 1], atol=1e-15)
    assert active == (0, 1, 2)
    np.testing.assert_allclose(lam, [1, 1, 1], atol=1e-15)


def test_project_few_agrees_with_scipy_on_an_obtuse_wedge():
    """Two planes at 120°, the goal in the wedge between their normals' cone and the edge:
    the answer equals scipy's SLSQP solve of the same QP."""
    a = (0.0, 0.0, 1.0)
    b = (math.sin(2.0), 0.0, math.cos(2.0))  # 2 rad ≈ 115° from a
    goal = np.array([-0.3, 0.4, -0.5])
    y, _, _ = _project_few(tuple(goal), [a, b], [0.0, 0.0])
    N = np.array([a, b])
    reference = minimize(
        lambda v: 0.5 * np.sum((v - goal) ** 2),
        np.array([5.0, 0.0, 5.0]),
        jac=lambda v: v - goal,
        constraints=[{"type": "ineq", "fun": lambda v: N @ v, "jac": lambda v: N}],
        method="SLSQP",
        options={"ftol": 1e-14},
    )
    np.testing.assert_allclose(y, reference.x, atol=1e-7)


@pytest.mark.parametrize("m", [5, 8, 12])
def test_active_set_is_the_nearest_point_of_many_planes(m):
    """The primal active-set method from a point inside: the same point and multipliers as
    DAQP on 300 random polyhedra of m planes."""
    rng = np.random.default_rng(10 + m)
    for _ in range(300):
        N, h, p = _polyhedron(rng, m)
        goal = 2 * rng.normal(size=3)
        solved = _active_set(tuple(goal), tuple(p), _rows(N), list(h))
        assert solved is not None
        y, active, lam = solved
        y_ref, lam_ref = _nearest(goal, N, h)
        np.testing.assert_allclose(y, y_ref, atol=1e-9)
        full = np.zeros(m)
        full[list(active)] = lam
        np.testing.assert_allclose(full, lam_ref, atol=1e-9)
        assert len(active) <= 3


def test_project_dispatches_to_either_method_with_the_same_answer():
    """Many planes with a start (active set) or without (enumeration): both DAQP's point."""
    rng = np.random.default_rng(7)
    for _ in range(100):
        N, h, p = _polyhedron(rng, 7)
        goal = 2 * rng.normal(size=3)
        y_ref, _ = _nearest(goal, N, h)
        with_start = _project(tuple(goal), _rows(N), list(h), tuple(p))
        np.testing.assert_allclose(with_start[0], y_ref, atol=1e-9)
        without = _project(tuple(goal), _rows(N), list(h))
        if without is not None:  # enumeration of up to three planes: may give up on 7
            np.testing.assert_allclose(without[0], y_ref, atol=1e-9)


def test_on_edge_is_the_nearest_point_of_the_line():
    """Two planes meeting at a line: the point equals the closed-form projection onto the
    line (a point on it plus the goal's component along a × b), λ ≥ 0 from the KKT test."""
    a = np.array([0.0, 0.0, 1.0])
    b = np.array([1.0, 0.0, 1.0]) / math.sqrt(2)
    h_a, h_b = 0.2, -0.1
    goal = np.array([-0.7, 0.3, -0.4])
    solved = _on_edge(tuple(goal), tuple(a), tuple(b), a @ goal - h_a, b @ goal - h_b)
    assert solved is not None
    y, (la, lb) = solved
    d = np.cross(a, b)
    p0 = np.linalg.lstsq(np.array([a, b]), np.array([h_a, h_b]), rcond=None)[0]
    expected = p0 + ((goal - p0) @ d) / (d @ d) * d
    np.testing.assert_allclose(y, expected, atol=1e-14)
    np.testing.assert_allclose(goal + la * a + lb * b, y, atol=1e-14)
    assert la >= 0 and lb >= 0


def test_on_edge_by_hand_and_its_refusals():
    """z ≥ 0 and x ≥ 0 from (−1, 2, −3): the point (0, 2, 0) with λ = (3, 1); None for
    parallel planes and where a multiplier would be negative (goal above z = 0)."""
    z, x = (0.0, 0.0, 1.0), (1.0, 0.0, 0.0)
    y, lam = _on_edge((-1.0, 2.0, -3.0), z, x, -3.0, -1.0)
    assert y == (0.0, 2.0, 0.0) and lam == (3.0, 1.0)
    assert _on_edge((-1.0, 2.0, -3.0), z, z, -3.0, -3.0) is None
    assert _on_edge((-1.0, 2.0, 3.0), z, x, 3.0, -1.0) is None


@pytest.mark.parametrize("k", [0, 1, 2, 3])
def test_on_planes_matches_numpy(k):
    """The nearest point on k random planes as equalities: numpy's Gram solve (and for three,
    the planes' single common point); multipliers of any sign."""
    rng = np.random.default_rng(20 + k)
    for _ in range(50):
        N = rng.normal(size=(k, 3))
        N /= np.linalg.norm(N, axis=1)[:, None] if k else 1
        h, goal = rng.normal(size=k), rng.normal(size=3)
        y, lam = _on_planes(tuple(goal), _rows(N), list(h))
        lam_ref = np.linalg.solve(N @ N.T, h - N @ goal) if k else np.zeros(0)
        np.testing.assert_allclose(lam, lam_ref, atol=1e-9)
        np.testing.assert_allclose(y, goal + N.T @ lam_ref, atol=1e-9)
        if k == 3:
            np.testing.assert_allclose(y, np.linalg.solve(N, h), atol=1e-9)


def test_on_planes_refuses_dependent_planes():
    """Two equal planes, or three through one line: None."""
    n = (0.0, 0.0, 1.0)
    assert _on_planes((0.0, 0.0, 0.0), [n, n], [1.0, 1.0]) is None
    s = 1 / math.sqrt(2)
    three = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (s, s, 0.0)]
    assert _on_planes((0.0, 0.0, 0.0), three, [1.0, 1.0, 2 * s]) is None


@pytest.mark.parametrize("size", [2, 3])
def test_solve_gram_matches_numpy(size):
    """Cramer's rule on random symmetric positive definite 2 × 2 and 3 × 3: numpy's solve;
    a singular one: None."""
    rng = np.random.default_rng(size)
    for _ in range(100):
        A = rng.normal(size=(size, size))
        G = A @ A.T + 0.1 * np.eye(size)
        b = rng.normal(size=size)
        np.testing.assert_allclose(_solve_gram(G.tolist(), b.tolist()), np.linalg.solve(G, b), rtol=1e-9)
    v = rng.normal(size=size)
    assert _solve_gram(np.outer(v, v).tolist(), b.tolist()) is None


def test_inside_is_row_by_row_and_nan_fails():
    N, h = [(0.0, 0.0, 1.0), (1.0, 0.0, 0.0)], [0.0, 1.0]
    assert _inside((1.0, 0.0, 0.0), N, h, 0.0)
    assert not _inside((0.999, 0.0, 0.0), N, h, 0.0)
    assert _inside((0.999, 0.0, 0.0), N, h, -0.01)
    assert not _inside((math.nan, 0.0, 0.0), N, h, -1.0)


# -- the Proxy on shapes -------------------------------------------------------------------------


def test_proxy_on_random_planes_is_the_qp_solution():
    """One update against 1–3 random frictionless planes from a free start: the proxy is the
    point of the free polyhedron (offsets + skin) nearest the goal, by DAQP; the force is
    K (proxy − goal)."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        m = int(rng.integers(1, 4))
        N = rng.normal(size=(m, 3))
        N /= np.linalg.norm(N, axis=1)[:, None]
        offsets = -rng.uniform(0.01, 0.05, m)
        proxy = Proxy(Scene([Plane(n, o, stiffness=K) for n, o in zip(N, offsets)]), [0.0, 0.0, 0.0])
        goal = 0.05 * rng.normal(size=3)
        contact = proxy.update(goal)
        y_ref, _ = _nearest(goal, N, offsets + SKIN)
        np.testing.assert_allclose(contact.proxy, y_ref, atol=1e-9)
        np.testing.assert_allclose(contact.force, K * (contact.proxy - goal), atol=1e-9)
        np.testing.assert_allclose(contact.penetration, np.linalg.norm(y_ref - goal), atol=1e-9)


def test_proxy_in_a_corner_of_three_walls():
    """Floor z ≥ 0, walls x ≥ 0 and y ≥ 0 (solids on the other sides): a goal behind all three
    puts the proxy in the corner (skin, skin, skin), three contacts, each λ its depth."""
    scene = Scene([Plane([0, 0, 1], 0.0), Plane([1, 0, 0], 0.0), Plane([0, 1, 0], 0.0)])
    proxy = Proxy(scene, [0.01, 0.01, 0.01])
    contact = proxy.update([-0.002, -0.003, -0.004])
    np.testing.assert_allclose(contact.proxy, [SKIN] * 3, atol=1e-15)
    assert sorted(contact.shapes) == [0, 1, 2]
    depth = {i: d for i, d in zip(contact.shapes, contact.depths)}
    np.testing.assert_allclose([depth[1], depth[2], depth[0]], np.array([0.002, 0.003, 0.004]) + SKIN)
    np.testing.assert_allclose(contact.force, K * (np.array([0.002, 0.003, 0.004]) + SKIN), rtol=1e-9)


def test_proxy_on_a_sphere_converges_to_the_radial_point():
    """A goal inside a ball of radius 2 cm, from a start above it: after a few ticks at the same
    goal the proxy is at the radial projection ``r (g − c)/‖g − c‖`` (+ skin), the force
    K (proxy − goal) pointing out along that radius."""
    proxy = Proxy(Scene([Sphere([0, 0, 0], 0.02, stiffness=K)]), [0.0, 0.0, 0.03])
    goal = np.array([0.005, 0.002, 0.012])
    for _ in range(6):
        contact = proxy.update(goal)
    radial = goal / np.linalg.norm(goal)
    np.testing.assert_allclose(contact.proxy, (0.02 + SKIN) * radial, atol=1e-8)
    np.testing.assert_allclose(contact.force, K * (contact.proxy - goal), atol=1e-12)
    np.testing.assert_allclose(contact.force / np.linalg.norm(contact.force), radial, atol=1e-6)


def test_proxy_does_not_pop_through_a_box():
    """A box 4 × 6 × 2 cm: entered from the side, the proxy stays on the side face though the
    goal is nearer the top face; entered from above, it stays on the top; a goal pushed
    through a thin plate leaves the proxy on the near side."""
    box = Box([0, 0, 0], [0.02, 0.03, 0.01], stiffness=K)
    side = Proxy(Scene([box]), [0.05, 0.0, 0.008])
    contact = side.update([0.015, 0.0, 0.008])
    np.testing.assert_allclose(contact.proxy, [0.02 + SKIN, 0.0, 0.008], atol=1e-12)
    np.testing.assert_allclose(contact.force, [K * (0.005 + SKIN), 0, 0], atol=1e-9)
    top = Proxy(Scene([box]), [0.015, 0.0, 0.05])
    np.testing.assert_allclose(top.update([0.015, 0.0, 0.008]).proxy, [0.015, 0.0, 0.01 + SKIN], atol=1e-12)
    plate = Proxy(Scene([Box([0, 0, 0], [0.05, 0.05, 0.0005])]), [0.0, 0.0, 0.01])
    through = plate.update([0.001, 0.0, -0.01])
    np.testing.assert_allclose(through.proxy, [0.001, 0.0, 0.0005 + SKIN], atol=1e-12)


def test_proxy_on_a_turned_box_face():
    """A box turned 30° about z: the goal pushed 3 mm into its +x face (world direction
    (cos 30°, sin 30°, 0)) from outside comes back to that face along its normal."""
    c, s = math.cos(math.pi / 6), math.sin(math.pi / 6)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    box = Box([0.1, 0, 0], [0.02, 0.03, 0.01], rotation=R)
    n, t = R[:, 0], R[:, 1]
    face = np.array([0.1, 0, 0]) + 0.02 * n
    proxy = Proxy(Scene([box]), face + 0.02 * n + 0.005 * t)
    contact = proxy.update(face - 0.003 * n + 0.005 * t)
    np.testing.assert_allclose(contact.proxy, face + SKIN * n + 0.005 * t, atol=1e-12)
    np.testing.assert_allclose(contact.normals[0], n, atol=1e-12)


@pytest.mark.parametrize("friction", [0.0, 0.5])
def test_proxy_never_enters_plane_sphere_and_box(friction):
    """The goal walks to random targets (1.5 mm steps, 600 ticks) among a floor, a ball and a turned box
    that touch: the proxy and every point of its path are outside every shape."""
    c, s = math.cos(0.4), math.sin(0.4)
    R = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    shapes = [
        Plane([0, 0, 1], 0.0, friction=friction),
        Sphere([0.02, 0, 0.015], 0.015, friction=friction),
        Box([-0.02, 0, 0.01], [0.01, 0.02, 0.01], rotation=R, friction=friction),
    ]
    proxy = Proxy(Scene(shapes), [0.0, 0.0, 0.06])
    rng = np.random.default_rng(5)
    goal, target = np.array([0.0, 0.0, 0.06]), np.zeros(3)
    touched = 0
    for _ in range(600):
        if np.linalg.norm(target - goal) < 0.002:
            target = rng.uniform([-0.04, -0.02, -0.01], [0.04, 0.02, 0.04])
        goal = goal + 0.0015 * (target - goal) / np.linalg.norm(target - goal)
        contact = proxy.update(goal)
        touched += bool(contact.shapes)
        for point in [contact.proxy, *contact.path]:
            assert min(shape.signed_distance(point) for shape in shapes) >= 0
        np.testing.assert_array_equal(contact.path[-1], contact.proxy)
    assert touched > 100  # the walk did press into the shapes


def test_friction_cone_sticks_then_slides_to_its_edge():
    """μ = 0.5 on a floor, the goal 4 mm deep: it sticks while the tangential offset is within
    μ × depth (1.9 mm < 2 mm) and, past it (3 mm), slides to where the offset is μ × depth,
    the force K (proxy − goal) throughout."""
    mu, depth = 0.5, 0.004
    proxy = Proxy(Scene([Plane([0, 0, 1], 0.0, stiffness=K, friction=mu)]), [0.0, 0.0, 0.001])
    proxy.update([0.0, 0.0, -depth])
    stick = proxy.update([0.0019, 0.0, -depth])
    assert stick.sticking
    np.testing.assert_allclose(stick.proxy, [0.0, 0.0, SKIN], atol=1e-12)
    np.testing.assert_allclose(stick.force, K * (stick.proxy - stick.goal), atol=1e-12)
    slide = proxy.update([0.003, 0.0, -depth])
    assert not slide.sticking
    np.testing.assert_allclose(slide.proxy, [0.003 - mu * (depth + SKIN), 0.0, SKIN], atol=1e-12)
    np.testing.assert_allclose(slide.force, K * (slide.proxy - slide.goal), atol=1e-12)


def test_friction_anchors_where_the_path_first_touches():
    """Out of contact, a diagonal move from (0, 0, 1 cm) to (2 mm, 0, −2 mm) meets the floor at
    x = 2 × 10/12 mm; the tangential offset from there, 1/3 mm, is within μ × 2 mm: it
    sticks at that first touch."""
    proxy = Proxy(Scene([Plane([0, 0, 1], 0.0, friction=0.5)]), [0.0, 0.0, 0.01])
    contact = proxy.update([0.002, 0.0, -0.002])
    assert contact.sticking
    t = (0.01 - SKIN) / 0.012
    np.testing.assert_allclose(contact.proxy, [0.002 * t, 0.0, SKIN], atol=1e-12)
    np.testing.assert_allclose(contact.frictionless, [0.002, 0.0, SKIN], atol=1e-12)


def test_damping_is_along_the_normal_and_never_pulls():
    """F = max(K λ − B n · v, 0) n: moving in at 0.1 m/s adds B × 0.1; moving out fast enough
    leaves no force (the spring does not pull the hand in)."""
    B = 2.0
    proxy = Proxy(Scene([Plane([0, 0, 1], 0.0, stiffness=K, damping=B)]), [0.0, 0.0, 0.01])
    inward = proxy.update([0.0, 0.0, -0.001], velocity=[0.0, 0.0, -0.1])
    np.testing.assert_allclose(inward.force, [0, 0, K * (0.001 + SKIN) + B * 0.1], rtol=1e-12)
    outward = proxy.update([0.0, 0.0, -0.001], velocity=[0.0, 0.0, 1.0])
    np.testing.assert_array_equal(outward.force, [0.0, 0.0, 0.0])


def test_free_space_and_contact_fields():
    """In free space the proxy is the goal, no force, no penetration; the path starts at the
    previous proxy."""
    proxy = Proxy(Scene([Plane([0, 0, 1], 0.0)]), [0.0, 0.0, 0.01])
    contact = proxy.update([0.01, 0.02, 0.03])
    np.testing.assert_array_equal(contact.proxy, [0.01, 0.02, 0.03])
    assert contact.shapes == () and contact.penetration == 0 and not proxy.in_contact
    np.testing.assert_array_equal(contact.force, [0, 0, 0])
    np.testing.assert_array_equal(contact.path[0], [0.0, 0.0, 0.01])
    assert contact.normals.shape == (0, 3)


def test_start_and_reset_are_moved_out_of_the_shapes():
    """A start 5 mm inside a ball is moved onto its surface; reset puts the proxy where told
    (out of contact) or, inside the box, just outside its nearest face."""
    ball = Sphere([0, 0, 0], 0.02)
    box = Box([0.1, 0, 0], [0.01, 0.01, 0.01])
    proxy = Proxy(Scene([ball, box]), [0.0, 0.0, 0.015])
    assert 0 <= ball.signed_distance(proxy.position) <= 3 * SKIN
    np.testing.assert_allclose(proxy.position[:2], [0, 0], atol=1e-15)
    proxy.update([0.0, 0.0, 0.0])
    assert proxy.in_contact
    proxy.reset([0.05, 0.0, 0.0])
    np.testing.assert_array_equal(proxy.position, [0.05, 0.0, 0.0])
    assert not proxy.in_contact
    proxy.reset([0.1, 0.0, 0.008])
    np.testing.assert_allclose(proxy.position, [0.1, 0.0, 0.01 + 2 * SKIN], atol=1e-15)


def test_a_start_inside_shapes_that_fill_space_is_an_input_error():
    """Two half-spaces z < 0 and z > 0 leave no free point: InputError naming ``position``."""
    scene = Scene([Plane([0, 0, 1], 0.0), Plane([0, 0, -1], 0.0)])
    with pytest.raises(InputError) as error:
        Proxy(scene, [0.0, 0.0, 0.0])
    assert error.value.field == "position"


@pytest.mark.parametrize(
    ("build", "field"),
    [
        (lambda s: Proxy([Plane([0, 0, 1])], [0, 0, 1]), "scene"),
        (lambda s: Proxy(s, [0, 0, 1], iterations=0), "iterations"),
        (lambda s: Proxy(s, [0, 0, 1], iterations=33), "iterations"),
        (lambda s: Proxy(s, [0, 0, 1], iterations=1.5), "iterations"),
        (lambda s: Proxy(s, [0, 0, 1], skin=-1e-9), "skin"),
        (lambda s: Proxy(s, [0, 0, float("nan")]), "position"),
        (lambda s: Proxy(s, [0, 1]), "position"),
        (lambda s: Proxy(s, [0, 0, 1]).update([0, 0, float("inf")]), "goal"),
        (lambda s: Proxy(s, [0, 0, 1]).update("abc"), "goal"),
        (lambda s: Proxy(s, [0, 0, 1]).update([0, 0, 0], velocity=[1, 2]), "velocity"),
        (lambda s: Proxy(s, [0, 0, 1]).reset(None), "position"),
    ],
)
def test_bad_inputs_name_their_field(build, field):
    scene = Scene([Plane([0, 0, 1], 0.0)])
    with pytest.raises(InputError) as error:
        build(scene)
    assert error.value.field == field
