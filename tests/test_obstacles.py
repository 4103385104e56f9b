"""Unit tests of the world's obstacles (:mod:`toolkit.geometry.obstacles`): ``as_pose``,
``mesh_arrays`` and ``read_mesh`` with their refusals, and each obstacle's shape and pose.

References: transforms and meshes built here with numpy (a tetrahedron written as an OBJ file,
its triangles compared as sets of coordinates), coal's distance between the obstacle's geometry
and a point-sized ball against closed-form distances.
"""

from __future__ import annotations

import math

import coal
import numpy as np
import pytest

from toolkit.errors import InputError
from toolkit.geometry.obstacles import Box, Capsule, Mesh, Plane, Sphere, as_pose, mesh_arrays, read_mesh

TET_V = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
TET_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def rotation(axis, angle) -> np.ndarray:
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def transform(R, t) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    return T


def distance_to_point(obstacle, x) -> float:
    """coal's distance from the obstacle (at its pose) to a point-sized ball at x [m]."""
    T = obstacle.world_pose()
    a = coal.CollisionObject(obstacle.coal_geometry(), coal.Transform3s(T[:3, :3], T[:3, 3]))
    b = coal.CollisionObject(coal.Sphere(1e-9), coal.Transform3s(np.eye(3), np.asarray(x, float)))
    result = coal.DistanceResult()
    coal.distance(a, b, coal.DistanceRequest(), result)
    return result.min_distance + 1e-9


def triangles(V, F) -> set:
    return {frozenset(tuple(np.round(V[i], 12)) for i in face) for face in F}


# -- as_pose ----------------------------------------------------------------------------------------
def test_as_pose_of_a_translation_and_of_a_transform():
    np.testing.assert_array_equal(as_pose([0.1, 0.2, 0.3]), transform(np.eye(3), [0.1, 0.2, 0.3]))
    T = transform(rotation([1.0, -1.0, 2.0], 0.8), [1.0, 0.0, -2.0])
    np.testing.assert_array_equal(as_pose(T), T)


def _bad_last_row():
    T = np.eye(4)
    T[3, 2] = 1.0
    return T


@pytest.mark.parametrize(
    "value",
    [
        [0.1, 0.2],
        np.eye(3),
        transform(2 * np.eye(3), [0, 0, 0]),  # not orthonormal
        transform(np.diag([1.0, -1.0, 1.0]), [0, 0, 0]),  # a reflection
        _bad_last_row(),
        transform(np.eye(3), [0.0, math.nan, 0.0]),
        [0.0, math.inf, 0.0],
        "origin",
        [[1, 2, 3], [4, 5]],
    ],
)
def test_as_pose_refusals_name_the_argument(value):
    with pytest.raises(InputError) as info:
        as_pose(value, "obstacles[2].pose")
    assert info.value.field == "obstacles[2].pose"


# -- shapes -----------------------------------------------------------------------------------------
def test_sphere_distance_and_pose():
    ball = Sphere(0.1, pose=[0.5, 0.0, 0.2])
    assert ball.bounding_radius == 0.1
    x = np.array([0.5, 0.3, 0.6])
    assert distance_to_point(ball, x) == pytest.approx(0.5 - 0.1, abs=1e-6)
    ball.pose = [0.5, 0.3, 0.2]  # a parameter: moved with nothing built
    assert distance_to_point(ball, x) == pytest.approx(0.4 - 0.1, abs=1e-6)


def test_box_geometry_and_distance_along_its_axes():
    R = rotation([0.0, 0.0, 1.0], math.pi / 2)  # the box's x along world y
    box = Box([0.3, 0.1, 0.2], pose=transform(R, [1.0, 0.0, 0.0]))
    np.testing.assert_allclose(box.coal_geometry().halfSide, [0.3, 0.1, 0.2])
    assert box.bounding_radius == pytest.approx(math.sqrt(0.09 + 0.01 + 0.04))
    # world y is the box's x (half 0.3); world x is the box's −y (half 0.1)
    assert distance_to_point(box, [1.0, 0.5, 0.0]) == pytest.approx(0.2, abs=1e-6)
    assert distance_to_point(box, [1.4, 0.0, 0.0]) == pytest.approx(0.3, abs=1e-6)


def test_capsule_geometry_and_distance():
    capsule = Capsule(0.05, 0.4, pose=transform(rotation([1.0, 0.0, 0.0], math.pi / 2), [0, 0, 0]))
    assert capsule.coal_geometry().halfLength == pytest.approx(0.2)
    assert capsule.bounding_radius == pytest.approx(0.25)
    # its z is world −y: the segment runs from y = −0.2 to 0.2
    assert distance_to_point(capsule, [0.0, 0.5, 0.0]) == pytest.approx(0.3 - 0.05, abs=1e-6)
    assert distance_to_point(capsule, [0.3, 0.1, 0.4]) == pytest.approx(0.5 - 0.05, abs=1e-6)


def test_plane_pose_from_normal_and_offset():
    plane = Plane([0.0, 3.0, 4.0], offset=1.0)  # unit normal (0, .6, .8), offset 1 / 5
    np.testing.assert_allclose(plane.normal, [0.0, 0.6, 0.8])
    assert plane.offset == pytest.approx(0.2)
    T = plane.pose
    np.testing.assert_allclose(T[:3, 2], [0.0, 0.6, 0.8], atol=1e-12)
    np.testing.assert_allclose(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-12)
    assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)
    np.testing.assert_allclose(T[:3, 3], 0.2 * np.array([0.0, 0.6, 0.8]), atol=1e-12)
    x = np.array([0.3, 1.0, 1.0])  # n · x − d = 1.4 − 0.2
    assert distance_to_point(plane, x) == pytest.approx(1.2, abs=1e-6)
    assert plane.bounding_radius == math.inf


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: Sphere(0.0), "radius"),
        (lambda: Sphere(-0.1), "radius"),
        (lambda: Sphere(0.1, pose=[0.0, 0.0]), "pose"),
        (lambda: Box([0.1, 0.0, 0.1]), "half_sizes"),
        (lambda: Box([0.1, 0.1]), "half_sizes"),
        (lambda: Capsule(0.1, -0.2), "length"),
        (lambda: Capsule(math.nan, 0.2), "radius"),
        (lambda: Plane([0.0, 0.0, 0.0]), "normal"),
        (lambda: Plane([0.0, 0.0, 1.0], offset=math.inf), "offset"),
        (lambda: Plane([0.0, 0.0, 1.0], offset="up"), "offset"),
    ],
)
def test_obstacle_refusals_name_the_field(make, field):
    with pytest.raises(InputError) as info:
        make()
    assert info.value.field == field


# -- meshes -----------------------------------------------------------------------------------------
def test_mesh_arrays_accept_a_tetrahedron():
    V, F = mesh_arrays(TET_V.tolist(), TET_F.astype(float))
    assert V.dtype == np.float64 and F.dtype == np.int64
    np.testing.assert_array_equal(V, TET_V)
    np.testing.assert_array_equal(F, TET_F)


@pytest.mark.parametrize(
    "V, F, field",
    [
        (TET_V[:2], TET_F, "vertices"),
        (TET_V[:, :2], TET_F, "vertices"),
        (np.vstack([TET_V, [0.0, math.nan, 0.0]]), TET_F, "vertices"),
        ("cube", TET_F, "vertices"),
        (TET_V, np.zeros((0, 3)), "faces"),
        (TET_V, TET_F[:, :2], "faces"),
        (TET_V, TET_F + 0.5, "faces"),
        (TET_V, TET_F + 1, "faces"),  # index 4 of 4 vertices (1-based by mistake)
        (TET_V, -TET_F, "faces"),
    ],
)
def test_mesh_arrays_refusals_name_the_field(V, F, field):
    with pytest.raises(InputError) as info:
        mesh_arrays(V, F)
    assert info.value.field == field


def test_read_mesh_reads_an_obj_with_its_scale(tmp_path):
    path = tmp_path / "tet.obj"
    lines = [f"v {x} {y} {z}" for x, y, z in TET_V] + [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in TET_F]
    path.write_text("\n".join(lines) + "\n")
    V, F = read_mesh(path, scale=0.5)
    assert len(F) == 4
    assert triangles(V, F) == triangles(0.5 * TET_V, TET_F)
    mesh = Mesh(str(path), pose=[0.0, 0.0, 1.0], scale=2.0)
    assert mesh.name == "tet" and triangles(mesh.vertices, mesh.faces) == triangles(2 * TET_V, TET_F)
    assert mesh.bounding_radius == pytest.approx(2.0)
    # the face x + y + z = 2 of the scaled tetrahedron, moved up by 1: the point (1, 1, 2) is √3/3 away
    assert distance_to_point(mesh, [1.0, 1.0, 2.0]) == pytest.approx(1 / math.sqrt(3), abs=1e-6)


def test_read_mesh_refusals_name_the_path(tmp_path):
    with pytest.raises(InputError) as info:
        read_mesh(tmp_path / "missing.stl")
    assert info.value.field == "path" and "missing.stl" in str(info.value)
    junk = tmp_path / "junk.stl"
    junk.write_text("hello world\n")
    with pytest.raises(InputError) as info:
        read_mesh(junk)
    assert info.value.field == "path" and "junk.stl" in str(info.value)
    with pytest.raises(InputError) as info:
        read_mesh(tmp_path)  # a directory
    assert info.value.field == "path"


def test_mesh_from_arrays_and_its_refusals():
    mesh = Mesh((TET_V, TET_F), scale=3.0)
    np.testing.assert_array_equal(mesh.vertices, 3.0 * TET_V)
    assert not mesh.vertices.flags.writeable
    with pytest.raises(InputError) as info:
        Mesh(TET_V)
    assert info.value.field == "source"
    with pytest.raises(InputError) as info:
        Mesh((TET_V, TET_F), scale=0.0)
    assert info.value.field == "scale"
