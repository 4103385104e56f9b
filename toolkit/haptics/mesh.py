"""A triangle mesh as a haptic solid: :class:`Mesh` (an STL or OBJ file, or arrays), touched by
the god-object of :mod:`toolkit.haptics.proxy` through its faces near the proxy.

A triangle is convex, so the proxy treats the mesh as the triangles near it, each a convex
piece (CHAI3D's god-object on a mesh does the same with the faces its AABB tree finds): for
the proxy at x, every triangle within ``radius`` of x (found in coal's BVH by a sphere query)
gives its supporting plane at the point c of it nearest x, normal ``(x − c)/|x − c|``. The
triangle lies behind that plane, so the polyhedron of these planes holds no point of any
triangle within ``radius``: a move of the proxy inside it and no longer than ``radius``
crosses no face. The proxy caps its moves at the mesh's ``reach`` (the query radius) to keep
the query small, and looks again from where it got to: a hand that jumps more than
``iterations`` reaches in one tick (8 mm at the defaults, 8 m/s at 1 kHz) is caught up with over
the next ticks, without force until the proxy is on the surface again.

Where c lies inside the face, or on an edge or vertex all of whose faces lie in one plane
(a flat region cut in triangles), the plane is the face's own plane, with its exact normal:
a flat mesh renders as a plane does. Elsewhere (a real edge or corner) the normal is the
direction from c to x, so the proxy rounds the edge as it rounds a box's.

Each tick's per-face work (nearest points, planes, sides) is one compiled call over the faces
of the last BVH query (:mod:`toolkit.haptics.mesh_kernel`); until its C code is built, the
same arithmetic runs face by face in Python.

The signed distance (:meth:`Mesh.support_values`: negative inside) takes its sign from the
angle-weighted pseudo-normal of the nearest feature (Bærentzen & Aanæs 2005): exact for a
closed mesh whose faces turn anticlockwise seen from outside. An open mesh (a plate) has no
inside; its sign then says on which side of the nearest face x is.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..geometry.obstacles import as_pose, mesh_arrays, read_mesh
from ..validation import as_positive
from .mesh_kernel import FaceTable, face_columns, kernel
from .shapes import Shape, material

FLAT_TOL = 1e-12
"""Largest difference of two unit face normals that are one plane's."""
DEFAULT_REACH = 0.002
"""Radius of the faces' query about the proxy [m] (its moves are capped to it)."""
MIN_REACH = 1e-6
"""Smallest ``reach`` [m]: far above the proxy's skin (1e-9 m), whose double is taken off it."""
QUERY_MARGIN = 0.5
"""A face query looks this many reaches farther than asked, for the next ones to reuse it."""
KEPT_QUERIES = 3
"""Face queries kept per thread (the proxy and its frictionless point may be apart)."""
BEHIND_RADIUS = 1e-6
"""How near a face :meth:`Mesh.behind` looks [m]: round-off puts the proxy no farther behind."""
MAX_FACES = 2_000_000
Vector = tuple[float, float, float]
PointLike = Sequence[float] | np.ndarray
"""A point [m]: 3 floats or a (3,) array."""


def closest_points(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray):
    """The points of triangles (a, b, c) (each (k, 3)) nearest p (3,) and where they lie:
    (points (k, 3), feature (k,): 0 inside the face, 1–3 the vertices a, b, c, 4–6 the edges
    ab, bc, ca). Ericson, *Real-Time Collision Detection* (2005), §5.1.5, for k triangles at once."""
    ab, ac, ap, bp, cp = b - a, c - a, p - a, p - b, p - c
    d1, d2 = np.einsum("ij,ij->i", ab, ap), np.einsum("ij,ij->i", ac, ap)
    d3, d4 = np.einsum("ij,ij->i", ab, bp), np.einsum("ij,ij->i", ac, bp)
    d5, d6 = np.einsum("ij,ij->i", ab, cp), np.einsum("ij,ij->i", ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        t_ab = d1 / (d1 - d3)
        t_ac = d2 / (d2 - d6)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        total = va + vb + vc
        v, w = vb / total, vc / total
    conditions = [
        (d1 <= 0) & (d2 <= 0),
        (d3 >= 0) & (d4 <= d3),
        (vc <= 0) & (d1 >= 0) & (d3 <= 0),
        (d6 >= 0) & (d5 <= d6),
        (vb <= 0) & (d2 >= 0) & (d6 <= 0),
        (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0),
    ]
    feature = np.select(conditions, [1, 2, 4, 3, 6, 5], default=0)
    points = a + ab * v[:, None] + ac * w[:, None]
    for code, value in (
        (1, a),
        (2, b),
        (3, c),
        (4, a + ab * t_ab[:, None]),
        (5, b + (c - b) * t_bc[:, None]),
        (6, a + ac * t_ac[:, None]),
    ):
        points = np.where((feature == code)[:, None], value, points)
    return points, feature


def closest_point(p: PointLike, a: Vector, b: Vector, c: Vector) -> tuple[Vector, int]:
    """:func:`closest_points` of one triangle in plain floats (the proxy's hot path)."""
    p0, p1, p2 = p
    a0, a1, a2 = a
    ab0, ab1, ab2 = b[0] - a0, b[1] - a1, b[2] - a2
    ac0, ac1, ac2 = c[0] - a0, c[1] - a1, c[2] - a2
    ap0, ap1, ap2 = p0 - a0, p1 - a1, p2 - a2
    d1, d2 = ab0 * ap0 + ab1 * ap1 + ab2 * ap2, ac0 * ap0 + ac1 * ap1 + ac2 * ap2
    if d1 <= 0 and d2 <= 0:
        return a, 1
    bp0, bp1, bp2 = p0 - b[0], p1 - b[1], p2 - b[2]
    d3, d4 = ab0 * bp0 + ab1 * bp1 + ab2 * bp2, ac0 * bp0 + ac1 * bp1 + ac2 * bp2
    if d3 >= 0 and d4 <= d3:
        return b, 2
    vc = d1 * d4 - d3 * d2
    if vc <= 0 and d1 >= 0 and d3 <= 0:
        t = d1 / (d1 - d3)
        return (a0 + t * ab0, a1 + t * ab1, a2 + t * ab2), 4
    cp0, cp1, cp2 = p0 - c[0], p1 - c[1], p2 - c[2]
    d5, d6 = ab0 * cp0 + ab1 * cp1 + ab2 * cp2, ac0 * cp0 + ac1 * cp1 + ac2 * cp2
    if d6 >= 0 and d5 <= d6:
        return c, 3
    vb = d5 * d2 - d1 * d6
    if vb <= 0 and d2 >= 0 and d6 <= 0:
        t = d2 / (d2 - d6)
        return (a0 + t * ac0, a1 + t * ac1, a2 + t * ac2), 6
    va = d3 * d6 - d5 * d4
    if va <= 0 and d4 - d3 >= 0 and d5 - d6 >= 0:
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return (b[0] + t * (c[0] - b[0]), b[1] + t * (c[1] - b[1]), b[2] + t * (c[2] - b[2])), 5
    total = va + vb + vc
    v, w = vb / total, vc / total
    return (a0 + v * ab0 + w * ac0, a1 + v * ab1 + w * ac1, a2 + v * ab2 + w * ac2), 0


def _edge_features(faces: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per face and edge (ab, bc, ca): the edge's pseudo-normal (its faces' normals summed,
    unit) and whether it is flat (two faces, one plane). (k, 3, 3) and (k, 3)."""
    k = len(faces)
    ends = np.stack([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]], axis=1).reshape(-1, 2)
    keys = np.sort(ends, axis=1)
    _, edge, count = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    edge = edge.ravel()
    sums = np.zeros((count.size, 3))
    np.add.at(sums, edge, np.repeat(normals, 3, axis=0))
    spread = np.zeros(count.size)
    mine = np.repeat(normals, 3, axis=0)
    np.maximum.at(spread, edge, np.linalg.norm(mine - sums[edge] / count[edge, None], axis=1))
    pseudo = sums[edge] / np.maximum(np.linalg.norm(sums[edge], axis=1), 1e-300)[:, None]
    flat = (count[edge] == 2) & (spread[edge] <= FLAT_TOL)
    return pseudo.reshape(k, 3, 3), flat.reshape(k, 3)


def _vertex_features(
    vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray, edge_flat: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Per face and vertex (a, b, c): the vertex's angle-weighted pseudo-normal and whether it
    is flat (every face round it in one plane, every edge from it between two faces)."""
    k, m = len(faces), len(vertices)
    corners = vertices[faces]  # (k, 3, 3)
    angles = np.empty((k, 3))
    for i in range(3):
        u = corners[:, (i + 1) % 3] - corners[:, i]
        w = corners[:, (i + 2) % 3] - corners[:, i]
        cos = np.einsum("ij,ij->i", u, w) / (np.linalg.norm(u, axis=1) * np.linalg.norm(w, axis=1))
        angles[:, i] = np.arccos(np.clip(cos, -1.0, 1.0))
    sums = np.zeros((m, 3))
    np.add.at(sums, faces.ravel(), (angles[:, :, None] * normals[:, None, :]).reshape(-1, 3))
    pseudo = sums / np.maximum(np.linalg.norm(sums, axis=1), 1e-300)[:, None]
    spread = np.zeros(m)
    np.maximum.at(
        spread, faces.ravel(), np.linalg.norm(np.repeat(normals, 3, axis=0) - pseudo[faces.ravel()], axis=1)
    )
    open_edge = np.zeros(m, dtype=bool)  # a vertex on a boundary or real edge is no flat vertex
    for i, (p, q) in enumerate(((0, 1), (1, 2), (2, 0))):
        bent = ~edge_flat[:, i]
        open_edge[faces[bent, p]] = True
        open_edge[faces[bent, q]] = True
    flat = (spread <= FLAT_TOL) & ~open_edge
    return pseudo[faces], flat[faces]


@dataclass
class _Query:
    """One thread's BVH query of a mesh: the faces within ``reach`` [m] of ``centre``, sorted,
    and their columns of the compiled kernel once made."""

    centre: Vector
    reach: float
    faces: list[int]
    columns: np.ndarray | None = None


@dataclass(frozen=True, eq=False, init=False)
class Mesh(Shape):
    """A triangle mesh [m, world], a solid for the proxy (see the module docstring).

    Args:
        source: An STL or OBJ file (read by coal's loader), or ``(vertices (m, 3), faces (k, 3))``.
        stiffness, damping, friction: As for the other shapes [N/m, N·s/m, –].
        pose: World ← mesh transform (4 × 4) or a translation [m], applied to the vertices.
        scale: Factor on the coordinates (1e-3 for a file in mm).
        reach: Radius of the faces' query about the proxy [m], ≥ MIN_REACH (1e-6 m).
        name: A label.

    Raises:
        InputError: naming ``source`` (no such file, unreadable), ``vertices`` or ``faces``
            (shapes, indices, a face of zero area), ``pose``, ``scale`` or ``reach``.
    """

    vertices: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    faces: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), dtype=np.int64))
    reach: float = DEFAULT_REACH
    faceted = True
    if TYPE_CHECKING:  # set by _prepare (the dataclass is frozen: through object.__setattr__)
        _a: np.ndarray = field(init=False, repr=False)
        _b: np.ndarray = field(init=False, repr=False)
        _c: np.ndarray = field(init=False, repr=False)
        _normals: np.ndarray = field(init=False, repr=False)
        _pseudo: np.ndarray = field(init=False, repr=False)
        _flat: np.ndarray = field(init=False, repr=False)
        _flat_rows: list[list[bool]] = field(init=False, repr=False)
        _corners: list[tuple[Vector, Vector, Vector]] = field(init=False, repr=False)
        _normal_tuples: list[Vector] = field(init=False, repr=False)
        _balls: list[tuple[float, float, float, float]] = field(init=False, repr=False)
        _kernel: Any = field(init=False, repr=False)
        _bvh: Any = field(init=False, repr=False)
        _request: Any = field(init=False, repr=False)
        _identity: Any = field(init=False, repr=False)
        _coal: Any = field(init=False, repr=False)
        _queries: threading.local = field(init=False, repr=False)

    def __init__(
        self,
        source: str | Path | tuple[ArrayLike, ArrayLike],
        stiffness: float = 700.0,
        damping: float = 0.0,
        friction: float = 0.0,
        pose: ArrayLike | None = None,
        scale: float = 1.0,
        reach: float = DEFAULT_REACH,
        name: str | None = None,
    ) -> None:
        scale = as_positive(scale, "scale")
        if isinstance(source, (str, Path)):
            V, F = read_mesh(source, scale)
            name = name or Path(source).stem
        elif isinstance(source, (tuple, list)) and len(source) == 2:
            V, F = mesh_arrays(*source)
            V = V * scale
        else:
            raise InputError("expected an STL or OBJ file, or (vertices, faces)", field="source")
        if len(F) > MAX_FACES:
            raise InputError(f"at most {MAX_FACES} faces, got {len(F)}", field="faces")
        T = np.eye(4) if pose is None else as_pose(pose, "pose")
        V = V @ T[:3, :3].T + T[:3, 3]
        self._set("vertices", V)
        self._set("faces", F)
        reach = as_positive(reach, "reach")
        if reach < MIN_REACH:  # the proxy's moves are capped at reach − 2 skin: it must stay > 0
            raise InputError(f"must be at least {MIN_REACH:g} m, got {reach:g}", field="reach")
        object.__setattr__(self, "reach", reach)
        for key, value in zip(("stiffness", "damping", "friction"), material(stiffness, damping, friction)):
            object.__setattr__(self, key, value)
        object.__setattr__(self, "name", str(name or "mesh"))
        self._prepare()

    def _set(self, key: str, value: np.ndarray) -> None:
        value = np.array(value)
        value.setflags(write=False)
        object.__setattr__(self, key, value)

    def _prepare(self) -> None:
        """Corners, unit normals, the features' pseudo-normals and flat flags, and coal's BVH."""
        import coal  # noqa: PLC0415 - coal on use: `import toolkit.haptics` stays light

        V, F = self.vertices, self.faces
        a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
        cross = np.cross(b - a, c - a)
        area = np.linalg.norm(cross, axis=1)
        if np.any(area <= 1e-18 * max(1.0, float(np.abs(V).max()) ** 2)):
            raise InputError(f"face {int(np.argmin(area))} has zero area", field="faces")
        normals = cross / area[:, None]
        edge_normal, edge_flat = _edge_features(F, normals)
        vertex_normal, vertex_flat = _vertex_features(V, F, normals, edge_flat)
        pseudo = np.concatenate([normals[:, None, :], vertex_normal, edge_normal], axis=1)  # (k, 7, 3)
        flat = np.concatenate([np.ones((len(F), 1), bool), vertex_flat, edge_flat], axis=1)  # (k, 7)
        model = coal.BVHModelOBBRSS()
        model.beginModel(len(F), len(V))
        model.addVertices(np.asarray(V, dtype=float))
        model.addTriangles(np.asarray(F))
        model.endModel()
        request = coal.CollisionRequest()
        request.num_max_contacts = len(F)
        request.enable_contact = False
        for key, value in (("_a", a), ("_b", b), ("_c", c), ("_normals", normals), ("_pseudo", pseudo)):
            object.__setattr__(self, key, value)
        object.__setattr__(self, "_flat", flat)
        object.__setattr__(self, "_flat_rows", flat.tolist())
        object.__setattr__(self, "_corners", [tuple(map(tuple, t)) for t in np.stack([a, b, c], 1).tolist()])
        object.__setattr__(self, "_normal_tuples", [tuple(n) for n in normals.tolist()])
        centroid = (a + b + c) / 3
        spread = np.max([np.linalg.norm(v - centroid, axis=1) for v in (a, b, c)], axis=0) * (1 + 1e-12)
        object.__setattr__(self, "_balls", [(*m, r) for m, r in zip(centroid.tolist(), spread.tolist())])
        object.__setattr__(self, "_kernel", kernel())
        object.__setattr__(self, "_bvh", model)
        object.__setattr__(self, "_request", request)
        object.__setattr__(self, "_identity", coal.Transform3s())
        object.__setattr__(self, "_coal", coal)
        object.__setattr__(self, "_queries", threading.local())

    # -- queries --------------------------------------------------------------------------
    def near(self, x: PointLike, radius: float) -> list[int]:
        """Indices of the faces within ``radius`` [m] of x (coal's BVH, a sphere query), sorted."""
        query = self._queries.__dict__
        if "ball" not in query:  # this thread's coal objects, made once
            coal = self._coal
            query.update(ball=coal.Sphere(radius), at=coal.Transform3s(), result=coal.CollisionResult())
        ball, at, result = query["ball"], query["at"], query["result"]
        ball.radius = radius
        at.setTranslation(np.array(x, dtype=float))
        result.clear()
        self._coal.collide(ball, at, self._bvh, self._identity, self._request, result)
        return sorted({contact.b2 for contact in result.getContacts()})

    def _query(self, x: PointLike, radius: float) -> _Query:
        """A face query whose faces hold all those within ``radius`` of x: one of this
        thread's last ``KEPT_QUERIES`` when its ball holds this one (a face within r of x is
        within r + |x − x'| of x'), else a new one with ``QUERY_MARGIN`` × reach to spare."""
        state = self._queries.__dict__
        kept = state.setdefault("kept", [])
        for query in kept:
            l0, l1, l2 = query.centre
            if math.sqrt((x[0] - l0) ** 2 + (x[1] - l1) ** 2 + (x[2] - l2) ** 2) + radius <= query.reach:
                return query
        reach = radius + QUERY_MARGIN * self.reach
        query = _Query((float(x[0]), float(x[1]), float(x[2])), reach, self.near(x, reach))
        kept.insert(0, query)
        del kept[KEPT_QUERIES:]
        return query

    def _candidates(self, x: PointLike, radius: float) -> list[int]:
        """The faces of :meth:`_query`: all those within ``radius`` of x are among them."""
        return self._query(x, radius).faces

    def _compiled_rows(self, x: PointLike, radius: float) -> list[list[float]] | None:
        """The compiled per-face outputs (:mod:`toolkit.haptics.mesh_kernel`) of the faces of
        :meth:`_query` at x, or None until the C code is built."""
        if self._kernel.version == 0:
            return None
        query = self._query(x, radius)
        state = self._queries.__dict__
        table = state.get("table")
        if table is None:
            table = state["table"] = FaceTable(self._kernel)
        if table.owner is not query:
            if query.columns is None:  # the kernel's columns of these faces, made once per query
                f = query.faces
                a, b, c = self._a[f], self._b[f], self._c[f]
                query.columns = face_columns(a, b, c, self._normals[f], self._flat[f], self._pseudo[f])
            table.load(query.columns, query)
        return table.rows(x)

    def planes(self, x: PointLike, radius: float) -> tuple[list, list]:
        """The supporting planes of the faces within ``radius`` of x: (unit normals n_i as
        3-tuples, offsets n_i · c_i [m]) with c_i the face's point nearest x."""
        out = self._compiled_rows(x, radius)
        if out is None:
            return self._planes_python(x, radius)
        rows, offsets = [], []
        for n0, n1, n2, h, d, _ in out:
            if 0 < d <= radius:
                rows.append((n0, n1, n2))
                offsets.append(h)
        return rows, offsets

    def _planes_python(self, x: PointLike, radius: float) -> tuple[list, list]:
        """:meth:`planes` face by face in plain floats (before the compiled code is ready)."""
        rows, offsets = [], []
        x0, x1, x2 = x
        corners, normals, flat, balls = self._corners, self._normal_tuples, self._flat_rows, self._balls
        for f in self._candidates(x, radius):
            b0, b1, b2, r = balls[f]
            reach = radius + r
            if (x0 - b0) ** 2 + (x1 - b1) ** 2 + (x2 - b2) ** 2 > reach * reach:
                continue  # the face's bounding ball is out of reach: so is the face
            a, b, c = corners[f]
            (c0, c1, c2), feature = closest_point(x, a, b, c)
            g0, g1, g2 = x0 - c0, x1 - c1, x2 - c2
            d = math.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
            if not 0 < d <= radius:
                continue
            if flat[f][feature]:  # inside the face, or a flat edge or vertex: the face's plane
                n0, n1, n2 = normals[f]
                if n0 * g0 + n1 * g1 + n2 * g2 < 0:
                    n0, n1, n2 = -n0, -n1, -n2
            else:
                n0, n1, n2 = g0 / d, g1 / d, g2 / d
            rows.append((n0, n1, n2))
            offsets.append(n0 * c0 + n1 * c1 + n2 * c2)
        return rows, offsets

    def support_values(self, x: PointLike):
        coal = self._coal
        p = np.asarray(x, dtype=float)
        request, result = coal.DistanceRequest(), coal.DistanceResult()
        request.gjk_tolerance = 1e-12
        point = coal.Transform3s(np.eye(3), p)
        d = coal.distance(coal.Sphere(1e-12), point, self._bvh, self._identity, request, result)
        faces = np.array(self.near(p, d * (1 + 1e-6) + 1e-9) if d > 0 else [], dtype=np.int64)
        if faces.size == 0:  # on the surface (or coal's answer off by round-off): every face
            faces = np.arange(len(self.faces))
        c, feature = closest_points(p, self._a[faces], self._b[faces], self._c[faces])
        gap = p - c
        distance = np.sqrt(np.einsum("ij,ij->i", gap, gap))
        i = int(np.argmin(distance))
        pseudo = self._pseudo[faces[i], feature[i]]
        outside = float(pseudo @ gap[i]) >= 0
        n = gap[i] / distance[i] if distance[i] > 0 else pseudo
        if not outside:
            n = -n
        return tuple(c[i].tolist()), tuple(n.tolist()), float(distance[i] if outside else -distance[i])

    def behind(self, x: PointLike) -> bool:
        """Whether x is behind the nearest face within ``BEHIND_RADIUS`` (by its feature's
        pseudo-normal): the proxy's check against round-off, which only a face that near can
        put it behind (its moves cross no face)."""
        out = self._compiled_rows(x, BEHIND_RADIUS)
        if out is None:
            return self._behind_python(x)
        best, sign = math.inf, 0.0
        for *_, d, value in out:
            if d < best and d <= BEHIND_RADIUS:
                best, sign = d, value
        return sign < 0

    def _behind_python(self, x: PointLike) -> bool:
        """:meth:`behind` face by face in plain floats (before the compiled code is ready)."""
        best, sign = math.inf, 0.0
        balls = self._balls
        for f in self._candidates(x, BEHIND_RADIUS):
            b0, b1, b2, r = balls[f]
            if (x[0] - b0) ** 2 + (x[1] - b1) ** 2 + (x[2] - b2) ** 2 > (BEHIND_RADIUS + r) ** 2:
                continue  # the face's bounding ball is out of reach: so is the face
            (c0, c1, c2), feature = closest_point(x, *self._corners[f])
            g = (x[0] - c0, x[1] - c1, x[2] - c2)
            d = g[0] * g[0] + g[1] * g[1] + g[2] * g[2]
            if d < best and d <= BEHIND_RADIUS * BEHIND_RADIUS:
                best, sign = d, float(self._pseudo[f, feature] @ g)
        return sign < 0

    @property
    def triangle_count(self) -> int:
        return len(self.faces)

    def __repr__(self) -> str:
        return f"Mesh({self.name!r}, {len(self.faces)} faces, reach {self.reach:g} m)"
