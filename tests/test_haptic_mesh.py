"""The haptic ``Mesh``: its distances against a box's closed form, a flat mesh rendering as the
plane does, and the proxy never inside a non-convex mesh (checked by winding numbers written
here, not by the code under test)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import toolkit
from toolkit.haptics import Box, Mesh, Plane, Proxy, Scene

from .conftest import in_threads
from .meshes.make_torus import torus

TORUS = Path(__file__).parent / "meshes" / "torus.stl"
BOX_FACES = np.array(
    [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1]]
    + [[2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
)


def box_mesh(half) -> tuple[np.ndarray, np.ndarray]:
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    return corners * half, BOX_FACES


def winding_numbers(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The generalised winding number of each point: the solid angles of the faces seen from
    it over 4π (Van Oosterom & Strackee 1983), 1 inside a closed outward mesh, 0 outside."""
    out = []
    for p in np.atleast_2d(points):
        a, b, c = (vertices[faces[:, k]] - p for k in range(3))
        la, lb, lc = (np.linalg.norm(v, axis=1) for v in (a, b, c))
        det = np.einsum("ij,ij->i", a, np.cross(b, c))
        den = la * lb * lc + lc * np.einsum("ij,ij->i", a, b)
        den += la * np.einsum("ij,ij->i", b, c) + lb * np.einsum("ij,ij->i", c, a)
        out.append(2 * np.arctan2(det, den).sum() / (4 * np.pi))
    return np.array(out)


def test_the_mesh_of_a_box_has_the_boxs_distances_and_normals():
    """12 triangles of a box: signed distance (inside too), nearest point and normal outside
    equal the Box shape's closed form to 1e-12, at 3,000 random points around and in it."""
    half = np.array([0.05, 0.04, 0.03])
    mesh, box = Mesh(box_mesh(half)), Box([0, 0, 0], half)
    rng = np.random.default_rng(4)
    for x in rng.uniform(-0.09, 0.09, (3000, 3)):
        c1, n1, d1 = mesh.support_values(x.tolist())
        c2, n2, d2 = box.support_values(x.tolist())
        assert abs(d1 - d2) <= 1e-12, (x, d1, d2)
        if d2 > 1e-9:
            np.testing.assert_allclose(c1, c2, atol=1e-12)
            np.testing.assert_allclose(n1, n2, atol=1e-9)


def plate(size: float = 0.08, cells: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """A flat square mesh on z = 0 of cells × cells squares (2 triangles each), normals +z."""
    s = np.linspace(-size, size, cells + 1)
    X, Y = np.meshgrid(s, s, indexing="ij")
    vertices = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    faces = []
    for i in range(cells):
        for j in range(cells):
            a, b, c, d = (
                i * (cells + 1) + j,
                (i + 1) * (cells + 1) + j,
                (i + 1) * (cells + 1) + j + 1,
                i * (cells + 1) + j + 1,
            )
            faces += [[a, b, c], [a, c, d]]
    return vertices, np.array(faces)


@pytest.mark.parametrize("friction", [0.0, 0.6])
def test_a_flat_mesh_renders_as_the_plane(friction):
    """128 coplanar triangles against Plane(z ≥ 0) with the same material: over 3,000 ticks of a
    hand pressing in up to 6 mm and sliding across the triangles' edges and vertices (steps
    under 0.6 mm), the proxies agree to 1e-12 m and the forces to 1e-9 N."""
    material = {"stiffness": 800.0, "damping": 2.0, "friction": friction}
    flat = Proxy(Scene([Mesh(plate(), **material)]), [0.0, 0.0, 0.01])
    plane = Proxy(Scene([Plane([0, 0, 1], 0.0, **material)]), [0.0, 0.0, 0.01])
    rng = np.random.default_rng(9)
    goal, worst, touching = np.array([0.0, 0.0, 0.01]), 0.0, 0
    for k in range(3000):
        aim = np.array([0.04 * np.sin(k / 170), 0.04 * np.cos(k / 230), -0.006 * (1 + np.sin(k / 90))])
        goal = goal + np.clip(0.05 * (aim - goal) + rng.normal(0, 2e-4, 3), -3e-4, 3e-4)
        velocity = rng.normal(0, 0.05, 3)
        a, b = flat.update(goal, velocity), plane.update(goal, velocity)
        np.testing.assert_allclose(a.proxy, b.proxy, rtol=0, atol=1e-12)
        worst = max(worst, float(np.abs(a.force - b.force).max()))
        touching += bool(b.shapes)
    assert worst <= 1e-9, worst
    assert touching > 1000  # in contact most of the time, the forces newtons


@pytest.mark.slow  # long simulations
@pytest.mark.parametrize("friction", [0.0, 0.5])
def test_the_proxy_never_ends_inside_the_torus(friction):
    """100 random hand paths of 50 ticks (5,000 ticks per friction) through the shipped torus
    (non-convex: its hole, its saddle): every point the proxy passes through has winding
    number 0 (outside); the hand goes well inside, and the force pushes out."""
    mesh = Mesh(TORUS, stiffness=600.0, friction=friction)
    vertices, faces = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    rng = np.random.default_rng(17 + int(10 * friction))
    deepest, pushed = 0.0, 0
    for _ in range(100):
        start = rng.normal(size=3)
        start = 0.09 * start / np.linalg.norm(start)
        proxy, goal = Proxy(Scene([mesh]), start), start.copy()
        aim = rng.uniform(-0.06, 0.06, 3) * [1.0, 1.0, 0.3]
        for _ in range(50):
            goal = goal + np.clip(0.15 * (aim - goal), -0.003, 0.003) + rng.normal(0, 0.0008, 3)
            contact = proxy.update(goal)
            points = np.array(contact.path)
            assert np.all(np.abs(winding_numbers(points, vertices, faces)) < 0.5), points
            if contact.shapes:
                deepest = max(deepest, contact.penetration)
                pushed += float(contact.force @ (contact.proxy - goal)) > 0
    assert deepest > 0.005 and pushed > 100


def test_the_shipped_torus_is_the_scripts_and_reads_as_its_arrays():
    """coal's loader reads the STL's 576 faces; the mesh from the script's arrays has the same
    triangles (to float32 rounding) and the same signed distances (1e-7 m)."""
    from_file = Mesh(TORUS)
    from_arrays = Mesh(torus())
    assert len(from_file.faces) == len(from_arrays.faces) == 576
    rng = np.random.default_rng(2)
    for x in rng.uniform(-0.07, 0.07, (200, 3)):
        assert abs(from_file.support_values(x.tolist())[2] - from_arrays.support_values(x.tolist())[2]) < 1e-7


def test_mesh_arrays_say_what_is_wrong_and_take_whole_float_indices():
    """Float faces holding whole numbers (as a loader may give) are indices; a fractional index
    and an infinite vertex are refused saying so, not blamed on the arrays' shapes."""
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    assert Mesh((V, np.array([[0.0, 1.0, 2.0]]))).triangle_count == 1
    with pytest.raises(toolkit.InputError, match="face 0 has indices that are not whole") as info:
        Mesh((V, np.array([[0.5, 1.0, 2.0]])))
    assert info.value.field == "faces"
    with pytest.raises(toolkit.InputError, match="vertex 1 is not finite") as info:
        Mesh((np.array([[0.0, 0, 0], [np.inf, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]])))
    assert info.value.field == "vertices"


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (("no/such/mesh.stl",), "path"),
        (((np.zeros((3, 3)), np.array([[0, 1, 5]])),), "faces"),
        (((np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]]), np.array([[0, 1, 2]])),), "faces"),
        ((box_mesh(0.1),), "reach"),
        (("a string that is not a file",), "path"),
        ((42,), "source"),
    ],
)
def test_bad_meshes_are_refused_naming_the_field(args, field):
    kwargs = {"reach": 0.0} if field == "reach" else {}
    with pytest.raises(toolkit.InputError) as info:
        Mesh(*args, **kwargs)
    assert info.value.field == field, str(info.value)


@pytest.mark.slow  # a meshcat server
def test_a_mesh_is_drawn_as_its_triangles():
    """The haptic scene's drawing of a mesh holds its vertices and faces (meshcat's buffers)."""
    from toolkit.viz.haptics_draw import draw_haptic_scene
    from toolkit.viz.scene import Scene as View

    vertices, faces = box_mesh(0.05)
    view = View("a box mesh")
    try:
        path = np.zeros((2, 3)) + 0.1
        draw_haptic_scene(
            view, {"haptic_scene": Scene([Mesh((vertices, faces))]), "proxy_path": path, "device_path": path}
        )
        data = view.state().objects["/meshcat/world/haptics/shape0"]["geometries"][0]["data"]
        drawn_vertices = np.frombuffer(
            data["attributes"]["position"]["array"].data, dtype=np.float32
        ).reshape(-1, 3)
        drawn_faces = np.frombuffer(data["index"]["array"].data, dtype=np.uint32).reshape(-1, 3)
        np.testing.assert_allclose(drawn_vertices, vertices, atol=1e-7)
        np.testing.assert_array_equal(drawn_faces, faces)
    finally:
        view.close()


def test_threads_sharing_a_mesh_render_as_one_thread_does():
    """Four proxies on one Mesh in four threads give the proxies one thread gives (each thread
    queries coal through its own objects)."""
    mesh = Mesh(TORUS, friction=0.3)
    rng = np.random.default_rng(5)
    paths = [np.cumsum(rng.normal(0, 0.002, (60, 3)), axis=0) + [0.04, 0.0, 0.03] for _ in range(4)]

    def render(path) -> np.ndarray:
        proxy = Proxy(Scene([mesh]), path[0])
        return np.array([proxy.update(goal).proxy for goal in path])

    alone = [render(path) for path in paths]
    together = in_threads(render, paths)
    for a, b in zip(alone, together):
        np.testing.assert_array_equal(a, b)


def test_a_reused_face_query_holds_every_face_a_new_one_finds():
    """Along a random walk over the torus, the faces the proxy's planes come from (a query
    reused while its ball holds the new one) include every face coal finds afresh."""
    mesh = Mesh(torus(0.04, 0.015, 60, 30))
    rng = np.random.default_rng(8)
    x, reused = np.array([0.04, 0.0, 0.0152]), 0
    for _ in range(2000):
        x = x + rng.normal(0, 0.0003, 3)
        radius = float(rng.uniform(1e-4, mesh.reach))
        before = mesh._queries.__dict__.get("kept", [None])[0]
        found = set(mesh._candidates(x, radius))
        reused += mesh._queries.__dict__["kept"][0] is before  # a new query goes first
        assert set(mesh.near(x, radius)) <= found
    assert reused > 500


def test_a_reach_too_small_for_the_skin_is_refused():
    """With reach ≤ 2 skin the proxy's move cap was negative: it walked away from the hand,
    tick after tick."""
    with pytest.raises(toolkit.InputError, match="at least 1e-06 m") as info:
        Mesh(box_mesh(0.1), reach=1e-9)
    assert info.value.field == "reach"


def compiled_mesh(source) -> Mesh:
    """A mesh whose compiled face kernel is built (skips where no C compiler is)."""
    mesh = Mesh(source)
    if not mesh._kernel.wait(120).compiled:
        pytest.skip(f"no compiled face kernel: {mesh._kernel.info.detail}")
    return mesh


def test_the_compiled_faces_give_the_planes_and_sides_of_the_python_ones():
    """At 3,000 points about the torus's surface (inside and out, radii up to the reach), the
    compiled per-face kernel gives the planes (normals, offsets) and the behind-or-not answer
    of the face-by-face Python version."""
    mesh = compiled_mesh(torus(0.04, 0.015, 60, 30))
    rng = np.random.default_rng(21)
    faces = rng.integers(len(mesh.faces), size=3000)
    centres = mesh.vertices[mesh.faces[faces]].mean(axis=1)
    a, b, c = (mesh.vertices[mesh.faces[faces, k]] for k in range(3))
    normals = np.cross(b - a, c - a)
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    points = centres + normals * rng.uniform(-0.003, 0.003, (3000, 1)) + rng.normal(0, 0.001, (3000, 3))
    planes_seen = sides = 0
    for x, radius in zip(points, rng.uniform(1e-4, mesh.reach, 3000)):
        x = tuple(x.tolist())
        (N, h), (N_py, h_py) = mesh.planes(x, radius), mesh._planes_python(x, radius)
        assert len(N) == len(N_py)
        if N:
            np.testing.assert_allclose(np.array(N), np.array(N_py, dtype=float), rtol=0, atol=1e-12)
            np.testing.assert_allclose(h, np.array(h_py, dtype=float), rtol=0, atol=1e-12)
        planes_seen += len(N)
        assert mesh.behind(x) == mesh._behind_python(x)
    assert planes_seen > 3000
    near_surface = centres[:200] + normals[:200] * rng.uniform(-5e-7, 5e-7, (200, 1))
    for x in near_surface:  # within BEHIND_RADIUS: both sides occur
        x = tuple(x.tolist())
        assert mesh.behind(x) == mesh._behind_python(x)
        sides += mesh.behind(x)
    assert 20 < sides < 180


def test_a_degenerate_corner_of_faces_is_projected_not_held():
    """Six planes the proxy met on the torus (two of one quad's faces all but parallel, and
    three whose normals round-off makes dependent): the primal active set gives up, and the
    projection still answers, with the KKT conditions of the nearest point checked here:
    feasible, y − goal = Σ λ_i n_i with λ ≥ 0 on planes that y touches."""
    from toolkit.haptics.proxy import _active_set, _project

    goal = (0.0002161587774665174, 0.2380661554662654, 0.13509877756117564)
    start = (0.00017076566523431365, 0.23835302215639015, 0.13509874293338645)
    N = [
        (-0.21141986451079053, 0.977384132208151, 0.00467963651991442),
        (-0.21141986451079053, 0.977384132208151, 0.00467963651991442),
        (-0.187760879177205, 0.982195198744128, 0.00620030762026766),
        (0.18295567279918137, 0.04089543806688283, 0.9822702199170638),
        (0.8070015963740907, 0.18038623021484215, 0.5623248450838245),
        (-0.06130845321779937, -0.01370406291963916, 0.9980247853753611),
    ]
    h = [0.2335584026040937, 0.2335584026040937, 0.23491461579888673]
    h += [0.1424822657345213, 0.11910279056891945, 0.1315550200091231]
    A, b = np.array(N), np.array(h)
    assert np.all(A @ np.array(start) - b >= -1e-9)  # the proxy's start: within its skin of them
    assert _active_set(goal, start, N, h) is None
    y, active, lam = _project(goal, N, h, start)
    y = np.array(y)
    assert np.all(A @ y - b >= -1e-12)
    assert len(active) >= 1 and min(lam) >= 0
    np.testing.assert_allclose(A[list(active)] @ y, b[list(active)], atol=1e-12)
    np.testing.assert_allclose(y - np.array(goal), A[list(active)].T @ np.array(lam), atol=1e-12)
    moved = np.linalg.norm(y - np.array(start))
    assert moved > 1e-6  # the proxy moves on (it held still, tick after tick, before)
