"""Unit tests of the haptic scene's shapes (:mod:`toolkit.haptics.shapes`).

References: closed forms worked here (a plane's ``n · x − d``, a ball's ``‖x − c‖ − r``, a box's
``‖max(|l| − h, 0)‖`` outside and ``max(|l| − h)`` inside in its own axes), brute-force nearest
points of sampled surfaces (numpy) and the materials' bounds of the spec.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from toolkit.errors import InputError
from toolkit.haptics.shapes import Box, GuidanceLine, GuidancePath, Plane, Scene, Sphere, material
from toolkit.ik.limits import HalfSpace

RNG = np.random.default_rng(11)
POINTS = RNG.uniform(-0.3, 0.3, (200, 3))


def rotation(axis, angle) -> np.ndarray:
    """Rodrigues' formula."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def box_distance(x, centre, half, R) -> float:
    local = R.T @ (np.asarray(x) - centre)
    excess = np.abs(local) - half
    outside = np.linalg.norm(np.maximum(excess, 0.0))
    return outside if outside > 0 else float(excess.max())


def check_support(shape, x, distance):
    c, n, d = shape.support(x)
    assert d == pytest.approx(distance, abs=1e-12)
    assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(x - c, d * n, atol=1e-12)  # x = c + d n
    assert shape.signed_distance(x) == pytest.approx(distance, abs=1e-12)
    assert shape.contains(x) == (distance < 0)
    values = shape.support_values(list(x))
    np.testing.assert_allclose(values[0], c, atol=0)
    np.testing.assert_allclose(values[1], n, atol=0)
    assert values[2] == d


# -- Plane ------------------------------------------------------------------------------------------
def test_plane_support_by_the_closed_form():
    plane = Plane([0.0, 3.0, 4.0], offset=0.5)  # unit normal (0, .6, .8), offset .5 / 5 = 0.1
    np.testing.assert_allclose(plane.normal, [0.0, 0.6, 0.8])
    assert plane.offset == pytest.approx(0.1)
    for x in POINTS[:50]:
        check_support(plane, x, 0.6 * x[1] + 0.8 * x[2] - 0.1)
    assert plane.contains([0.0, 0.0, 0.0]) and not plane.contains([0.0, 0.0, 0.2])


def test_plane_from_half_space_is_the_forbidden_side():
    # the half-space constraint n · p ≤ d keeps the tool below z = 0.2: the solid is above
    plane = Plane.from_half_space(HalfSpace(normal=[0.0, 0.0, 2.0], offset=0.4))
    assert plane.contains([0.1, 0.1, 0.3]) and not plane.contains([0.1, 0.1, 0.1])
    assert plane.signed_distance([0.0, 0.0, 0.5]) == pytest.approx(-0.3)
    with pytest.raises(InputError) as info:
        Plane.from_half_space("z < 0.2")
    assert info.value.field == "half_space"
    with pytest.raises(InputError) as info:
        Plane.from_half_space(HalfSpace(frame="frame2"))
    assert info.value.field == "frame"


@pytest.mark.parametrize("normal", [[0.0, 0.0, 0.0], [0.0, 1.0], [0.0, float("nan"), 1.0]])
def test_plane_refuses_a_bad_normal(normal):
    with pytest.raises(InputError) as info:
        Plane(normal)
    assert info.value.field == "normal"


# -- Sphere -----------------------------------------------------------------------------------------
def test_sphere_support_by_the_closed_form():
    centre, radius = np.array([0.05, -0.02, 0.1]), 0.12
    ball = Sphere(centre, radius)
    for x in POINTS[:50]:
        check_support(ball, x, float(np.linalg.norm(x - centre)) - radius)
    # at the centre: depth r, some unit normal
    c, n, d = ball.support(centre)
    assert d == pytest.approx(-radius) and np.linalg.norm(n) == pytest.approx(1.0)
    np.testing.assert_allclose(np.linalg.norm(c - centre), radius)


def test_sphere_nearest_point_against_a_sampled_surface():
    centre, radius = np.array([0.0, 0.1, 0.0]), 0.1
    ball = Sphere(centre, radius)
    u = RNG.normal(size=(20000, 3))
    surface = centre + radius * u / np.linalg.norm(u, axis=1, keepdims=True)
    x = np.array([0.25, 0.05, -0.1])
    c, _, _ = ball.support(x)
    brute = surface[np.argmin(np.linalg.norm(surface - x, axis=1))]
    assert np.linalg.norm(c - brute) < 5e-3  # the sample's spacing
    assert np.linalg.norm(x - c) <= np.linalg.norm(surface - x, axis=1).min() + 1e-12


@pytest.mark.parametrize("radius", [0.0, -0.1, float("inf"), "big"])
def test_sphere_refuses_a_bad_radius(radius):
    with pytest.raises(InputError) as info:
        Sphere([0.0, 0.0, 0.0], radius)
    assert info.value.field == "radius"


# -- Box --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("R", [np.eye(3), rotation([1.0, 2.0, 0.5], 0.7)])
def test_box_support_by_the_closed_form(R):
    centre, half = np.array([0.02, 0.01, -0.03]), np.array([0.1, 0.05, 0.15])
    box = Box(centre, half, rotation=R)
    for x in POINTS:
        check_support(box, x, box_distance(x, centre, half, R))
        c = box.support(x)[0]
        assert box_distance(c, centre, half, R) == pytest.approx(0.0, abs=1e-12)  # c on the surface


def test_box_normals_by_hand():
    box = Box([0.0, 0.0, 0.0], [0.1, 0.2, 0.3])
    c, n, d = box.support([0.0, 0.0, 0.25])  # inside, nearest the top face
    np.testing.assert_allclose(n, [0, 0, 1])
    np.testing.assert_allclose(c, [0, 0, 0.3])
    assert d == pytest.approx(-0.05)
    c, n, d = box.support([0.2, 0.3, 0.0])  # outside, beyond the edge x = .1, y = .2
    np.testing.assert_allclose(c, [0.1, 0.2, 0.0])
    np.testing.assert_allclose(n, [1 / math.sqrt(2), 1 / math.sqrt(2), 0.0])
    assert d == pytest.approx(math.hypot(0.1, 0.1))
    c, n, d = box.support([-0.3, 0.0, 0.0])  # outside the -x face
    np.testing.assert_allclose(n, [-1, 0, 0])
    np.testing.assert_allclose(c, [-0.1, 0, 0])


def test_box_corners():
    R = rotation([0.0, 0.0, 1.0], math.pi / 2)  # box x along world y
    box = Box([1.0, 0.0, 0.0], [0.3, 0.1, 0.2], rotation=R)
    corners = box.corners
    assert corners.shape == (8, 3)
    np.testing.assert_allclose(corners.min(axis=0), [0.9, -0.3, -0.2], atol=1e-12)
    np.testing.assert_allclose(corners.max(axis=0), [1.1, 0.3, 0.2], atol=1e-12)
    for corner in corners:
        assert box.signed_distance(corner) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"half_sizes": [0.1, 0.0, 0.1]}, "half_sizes"),
        ({"half_sizes": [0.1, 0.1]}, "half_sizes"),
        ({"rotation": 2 * np.eye(3)}, "rotation"),
        ({"rotation": np.diag([1.0, 1.0, -1.0])}, "rotation"),
        ({"rotation": np.eye(4)}, "rotation"),
        ({"centre": [0.0, float("inf"), 0.0]}, "centre"),
    ],
)
def test_box_refusals_name_the_field(kwargs, field):
    args = {"centre": [0.0, 0.0, 0.0], "half_sizes": [0.1, 0.1, 0.1], **kwargs}
    with pytest.raises(InputError) as info:
        Box(**args)
    assert info.value.field == field


# -- material ---------------------------------------------------------------------------------------
def test_material_accepts_the_bounds():
    assert material(0.0, 0.0, 0.0) == (0.0, 0.0, 0.0)
    assert material(1e6, 1e4, 10.0) == (1e6, 1e4, 10.0)


@pytest.mark.parametrize(
    "values, field",
    [
        ((-1.0, 0.0, 0.0), "stiffness"),
        ((2e6, 0.0, 0.0), "stiffness"),
        ((float("nan"), 0.0, 0.0), "stiffness"),
        ((700.0, -0.1, 0.0), "damping"),
        ((700.0, 2e4, 0.0), "damping"),
        ((700.0, 1.0, 11.0), "friction"),
        ((700.0, 1.0, float("inf")), "friction"),
        ((700.0, 1.0, "rough"), "friction"),
    ],
)
def test_material_refusals_name_the_field(values, field):
    with pytest.raises(InputError) as info:
        material(*values)
    assert info.value.field == field
    with pytest.raises(InputError) as info:  # every shape checks its material
        Sphere([0.0, 0.0, 0.0], 0.1, *values)
    assert info.value.field == field


# -- fixtures and the scene -------------------------------------------------------------------------
def test_guidance_line_force_by_hand():
    line = GuidanceLine([0.0, 0.0, 0.0], [0.0, 0.0, 2.0], stiffness=100.0, damping=2.0, max_force=5.0)
    # 1 cm off the z axis, moving along it and across: K (c − x) − B v⊥
    F = line.force(np.array([0.01, 0.0, 0.3]), np.array([0.1, 0.0, 0.5]))
    np.testing.assert_allclose(F, [-1.0 - 0.2, 0.0, 0.0], atol=1e-12)
    capped = line.force(np.array([1.0, 0.0, 0.0]), np.zeros(3))
    np.testing.assert_allclose(capped, [-5.0, 0.0, 0.0], atol=1e-12)


def test_guidance_path_nearest_against_dense_samples():
    points = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.1, 0.2, 0.0], [0.1, 0.2, 0.1]])
    path = GuidancePath(points)
    s = np.linspace(0.0, 1.0, 2001)[:, None]
    dense = np.concatenate([a + s * (b - a) for a, b in zip(points[:-1], points[1:])])
    for x in POINTS[:30]:
        c, t = path.nearest(x)
        assert np.linalg.norm(t) == pytest.approx(1.0)
        best = np.linalg.norm(dense - x, axis=1).min()
        assert np.linalg.norm(c - x) == pytest.approx(best, abs=2e-4)


@pytest.mark.parametrize(
    "points", [[[0.0, 0.0, 0.0]], [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]], [[0.0, 0.0], [1.0, 0.0]]]
)
def test_guidance_path_refuses_bad_points(points):
    with pytest.raises(InputError) as info:
        GuidancePath(points)
    assert info.value.field == "points"


def test_scene_distance_is_the_nearest_shape():
    ball, box = Sphere([0.0, 0.0, 0.0], 0.1), Box([0.5, 0.0, 0.0], [0.1, 0.1, 0.1])
    scene = Scene([ball, box, GuidanceLine([0, 0, 0], [1, 0, 0])])
    assert len(scene) == 3 and scene.shapes == (ball, box)
    assert scene.signed_distance([0.3, 0.0, 0.0]) == pytest.approx(0.1)
    assert scene.signed_distance([0.0, 0.0, 0.05]) == pytest.approx(-0.05)
    assert Scene().signed_distance([0.0, 0.0, 0.0]) == math.inf
    with pytest.raises(InputError) as info:
        Scene([ball, "wall"])
    assert info.value.field == "items[1]"
