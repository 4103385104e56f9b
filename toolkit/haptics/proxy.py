"""Proxy (god-object) rendering of a scene of convex solids (Zilles & Salisbury 1995; Ruspini,
Kolarov & Khatib 1997).

The proxy is a point that follows the device's tool point ``x_d`` but never enters a shape;
the spring between them is the force felt. Each servo tick, from the proxy's last position
``x``:

1. each shape near enough to matter gives its supporting plane at ``x`` (:meth:`Shape.support`:
   closest surface point c, outward normal n); the shape lies behind it, so the polyhedron
   ``{y : n_i · (y − c_i) ≥ skin}`` holds no point of any shape and contains the straight
   path from ``x`` to any of its points: the proxy cannot tunnel through a thin shape;
2. the proxy goes to the point of that polyhedron nearest ``x_d``: the projection onto at
   most three active planes (a face, an edge where two shapes meet, a corner of three),
   found exactly by trying the active sets in order of size and checking the KKT
   conditions;
3. the planes are taken again at the new point and 2 repeated (up to ``iterations`` times)
   so that the proxy slides round curved shapes;
4. Coulomb friction (the friction cone, Salisbury et al. 1995): the proxy stays where it
   touched (the previous proxy, or where the path to ``x_d`` first met the surface) while
   the tangential offset is within μ × the depth; beyond, it slides until the offset is
   μ × depth, then step 1–3 make it outside again.

A last check keeps the previous (outside) position should round-off ever put the new one
inside a shape, so the invariant holds by induction: **the proxy is never inside a shape**.

The force on the hand [N, world] is the spring of each active contact along its normal with
that shape's stiffness and damping, ``Σ max(K_i λ_i − B_i n_i · v, 0) n_i``, plus the
friction's tangential spring ``K r`` (K the smallest active stiffness), where
``x_f − x_d = Σ λ_i n_i`` (x_f the frictionless proxy) and ``r = proxy − x_f``: for a single
shape, or shapes of one stiffness, without damping, ``F = K (proxy − x_d)``. The fixtures'
pulls are added.
"""

from __future__ import annotations

import itertools
import math
from typing import TYPE_CHECKING, cast

import daqp
import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..validation import as_count, as_positive, as_vector
from .shapes import Scene

if TYPE_CHECKING:
    from .mesh import Mesh

SKIN = 1e-9
"""Clearance the proxy keeps from every surface [m]."""
PUSH_OUT_STEPS = 16
"""Attempts to move a start point out of overlapping shapes."""

Vector = tuple[float, float, float]
"""A point or direction in plain floats (the hot path works on these, not numpy arrays)."""


class Contact:
    """What one proxy update found (vectors are numpy arrays, made when read).

    Attributes:
        proxy: The proxy's new position [m, world].
        frictionless: Where it would be without friction, x_f [m].
        goal: The device's tool point, x_d [m].
        shapes: Indices (into ``scene.shapes``) of the active contacts.
        normals: (k, 3) their outward normals.
        depths: (k,) λ_i, the spring's extension along each normal [m].
        force: The force on the hand [N, world] (springs, dampers, friction, fixtures).
        sticking: Friction holds the proxy.
        path: The proxy's way this tick, from its last position to ``proxy``: straight
            segments, each outside every shape.
        penetration: How far the device is behind the surface, ``‖x_f − x_d‖`` [m] (0 in
            free space).
    """

    __slots__ = (
        "_proxy",
        "_frictionless",
        "_goal",
        "shapes",
        "_normals",
        "_depths",
        "_force",
        "sticking",
        "_path",
    )

    def __init__(
        self,
        proxy: Vector,
        frictionless: Vector,
        goal: Vector,
        shapes: tuple[int, ...],
        normals: tuple[Vector, ...],
        depths: tuple[float, ...],
        force: Vector,
        sticking: bool = False,
        path: list[Vector] | None = None,
    ) -> None:
        self._proxy, self._frictionless, self._goal = proxy, frictionless, goal
        self.shapes, self._normals, self._depths, self._force = shapes, normals, depths, force
        self.sticking = sticking
        self._path = [] if path is None else path

    proxy = property(lambda self: np.array(self._proxy), doc="The proxy's new position [m, world].")
    frictionless = property(lambda self: np.array(self._frictionless), doc="x_f [m].")
    goal = property(lambda self: np.array(self._goal), doc="The device's tool point x_d [m].")
    normals = property(lambda self: np.array(self._normals).reshape(-1, 3), doc="(k, 3) outward normals.")
    depths = property(lambda self: np.array(self._depths, dtype=float), doc="(k,) λ_i [m].")
    force = property(lambda self: np.array(self._force), doc="The force on the hand [N, world].")
    path = property(lambda self: [np.array(x) for x in self._path], doc="The proxy's way this tick [m].")

    @property
    def penetration(self) -> float:
        """How far the device is behind the surface, ``‖x_f − x_d‖`` [m] (0 in free space)."""
        (a0, a1, a2), (b0, b1, b2) = self._frictionless, self._goal
        return math.sqrt((a0 - b0) ** 2 + (a1 - b1) ** 2 + (a2 - b2) ** 2)

    def __repr__(self) -> str:
        return (
            f"Contact(proxy={self._proxy}, shapes={self.shapes}, depths={self._depths}, "
            f"force={self._force}, sticking={self.sticking})"
        )


MANY_PLANES = 4
"""Above this many planes (a mesh's faces), :func:`_project` uses the active-set method."""


def _project(goal: Vector, N: list[Vector], h: list[float], start: Vector | None = None):
    """The point y of ``{y : N y ≥ h}`` nearest ``goal`` and its multipliers: (y, active, λ),
    or None if no active set passes the KKT test (round-off at a degenerate corner).

    The optimum's active set holds a constraint that ``goal`` violates; sets of one, two and
    three planes are tried in that order (the unit normals make one plane's λ its violation).
    One plane and two (an edge) in plain floats, three (a corner) with numpy. More than
    ``MANY_PLANES`` planes (a mesh's faces) and a ``start`` that holds them: :func:`_active_set`,
    and :func:`_dual_projection` where that meets planes that round-off makes dependent.
    """
    if len(h) > MANY_PLANES and start is not None:
        solved = _active_set(goal, start, N, h)
        return solved if solved is not None else _dual_projection(goal, N, h)
    return _project_few(goal, N, h)


def _dual_projection(goal: Vector, N: list[Vector], h: list[float]):
    """:func:`_project` by DAQP's dual active-set method, where the primal one met planes that
    round-off makes dependent (faces round one edge of a mesh): (y, active, λ) when y holds
    every plane to round-off, else None."""
    A, h_a = np.array(N, dtype=float), np.array(h, dtype=float)
    y, _, flag, info = daqp.solve(np.eye(3), -np.array(goal), A, np.full(len(h), 1e30), h_a, primal_tol=1e-13)
    if flag < 1 or not np.all(np.isfinite(y)):
        return None
    y = tuple(float(v) for v in y)
    if not _inside(y, N, h, -1e-12 * (1.0 + float(np.abs(h_a).max()))):
        return None
    lam = -np.asarray(info["lam"], dtype=float)
    active = tuple(int(i) for i in np.flatnonzero(lam > 0))
    return y, active, tuple(float(lam[i]) for i in active)


def _project_few(goal: Vector, N: list[Vector], h: list[float]):
    """:func:`_project` by trying the active sets of one, two and three planes."""
    m = len(h)
    if m == 0:
        return goal, (), ()
    g0, g1, g2 = goal
    if m == 1:  # the common case, one plane: λ is its violation
        ((n0, n1, n2),) = N
        r = n0 * g0 + n1 * g1 + n2 * g2 - h[0]
        if not r < 0:
            return goal, (), ()
        return (g0 - r * n0, g1 - r * n1, g2 - r * n2), (0,), (-r,)
    residual = [n0 * g0 + n1 * g1 + n2 * g2 - hi for (n0, n1, n2), hi in zip(N, h)]
    violated = [i for i, r in enumerate(residual) if r < 0]
    if not violated:
        return goal, (), ()
    tol = -1e-12 * (1.0 + max(map(abs, h)))
    for i in violated:
        r, (n0, n1, n2) = residual[i], N[i]
        y = (g0 - r * n0, g1 - r * n1, g2 - r * n2)
        if _inside(y, N, h, tol):
            return y, (i,), (-r,)
    for S in itertools.combinations(range(m), 2):
        if S[0] in violated or S[1] in violated:
            solved = _on_edge(goal, N[S[0]], N[S[1]], residual[S[0]], residual[S[1]])
            if solved is not None and _inside(solved[0], N, h, tol):
                return solved[0], S, solved[1]
    if m < 3:
        return None
    Na, ha, ga = np.array(N), np.array(h), np.array(goal)
    for S3 in itertools.combinations(range(m), 3):
        if not any(i in violated for i in S3):
            continue
        NS = Na[list(S3)]
        G = NS @ NS.T
        if abs(np.linalg.det(G)) < 1e-12:
            continue
        lam = np.linalg.solve(G, ha[list(S3)] - NS @ ga)
        if float(lam.min()) < -1e-15:
            continue
        y = ga + NS.T @ lam
        if float(np.min(Na @ y - ha)) >= tol:
            return tuple(y.tolist()), S3, tuple(np.maximum(lam, 0.0).tolist())
    return None


def _active_set(goal: Vector, start: Vector, N: list[Vector], h: list[float]):
    """:func:`_project` over many planes, from a point ``start`` that holds them (the proxy):
    the primal active-set method (Nocedal & Wright, §16.5). Each pass projects ``goal`` onto
    the working planes as equalities, walks there until a plane blocks (it joins the set) or,
    there already, drops the plane of most negative multiplier; the set never exceeds three
    planes in 3-D. None at a degenerate corner (planes that round-off makes dependent: then
    :func:`_dual_projection` answers)."""
    tol = 1e-12 * (1.0 + max(map(abs, h)))
    y = start
    work: list[int] = []
    same: set[int] = set()
    for _ in range(4 * len(h) + 8):
        solved = _on_planes(goal, [N[i] for i in work], [h[i] for i in work])
        if solved is None:
            return None
        target, lam = solved
        d0, d1, d2 = target[0] - y[0], target[1] - y[1], target[2] - y[2]
        length = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        if length <= tol:
            if not work or min(lam) >= -1e-15:
                return target, tuple(work), tuple(max(v, 0.0) for v in lam)
            del work[lam.index(min(lam))]
            continue
        t, block = _ratio_test(y, (d0, d1, d2), length, N, h, work, same)
        y = (y[0] + t * d0, y[1] + t * d1, y[2] + t * d2)
        if block >= 0:
            b0, b1, b2 = N[block]
            if any(b0 * N[i][0] + b1 * N[i][1] + b2 * N[i][2] > 1 - 1e-12 for i in work):
                same.add(block)  # the plane of one held (a flat mesh's faces): nothing new
            elif len(work) == 3:
                return None
            else:
                work.append(block)
    return None


def _ratio_test(
    y: Vector, d: Vector, length: float, N: list[Vector], h: list[float], work: list[int], same: set[int]
):
    """How far along d from y (t ≤ 1) before a plane outside the working set blocks, and which
    (−1: none); rates within round-off of 0 (a plane along d) do not block."""
    t, block = 1.0, -1
    d0, d1, d2 = d
    floor = -1e-12 * length
    for i, ((n0, n1, n2), hi) in enumerate(zip(N, h)):
        rate = n0 * d0 + n1 * d1 + n2 * d2
        if rate < floor and i not in work and i not in same:
            step = max(0.0, (hi - (n0 * y[0] + n1 * y[1] + n2 * y[2])) / rate)
            if step < t:
                t, block = step, i
    return t, block


def _on_planes(goal: Vector, N: list[Vector], h: list[float]):
    """The point nearest ``goal`` on the planes ``N y = h`` (0 to 3 of them) and its
    multipliers, of any sign: (y, λ) with ``y = goal + Σ λ_i n_i``; None if they are dependent
    (a Gram determinant under 1e-12). In plain floats: the Gram system by Cramer's rule."""
    if not N:
        return goal, []
    r = [n[0] * goal[0] + n[1] * goal[1] + n[2] * goal[2] - hi for n, hi in zip(N, h)]
    if len(N) == 1:
        (n0, n1, n2), r0 = N[0], r[0]
        return (goal[0] - r0 * n0, goal[1] - r0 * n1, goal[2] - r0 * n2), [-r0]
    G = [[a[0] * b[0] + a[1] * b[1] + a[2] * b[2] for b in N] for a in N]
    lam = _solve_gram(G, [-v for v in r])
    if lam is None:
        return None
    y = tuple(goal[k] + sum(m * n[k] for m, n in zip(lam, N)) for k in range(3))
    return y, lam


def _solve_gram(G: list[list[float]], b: list[float]) -> list[float] | None:
    """x with G x = b for a symmetric 2 × 2 or 3 × 3 G (Cramer's rule); None if |det G| < 1e-12."""
    if len(b) == 2:
        (p, q), (_, s) = G
        det = p * s - q * q
        if abs(det) < 1e-12:
            return None
        return [(s * b[0] - q * b[1]) / det, (p * b[1] - q * b[0]) / det]
    (a, d, e), (_, b2, f), (_, _, c) = G
    cof = [b2 * c - f * f, e * f - d * c, d * f - e * b2, a * c - e * e, d * e - a * f, a * b2 - d * d]
    det = a * cof[0] + d * cof[1] + e * cof[2]
    if abs(det) < 1e-12:
        return None
    inverse = [[cof[0], cof[1], cof[2]], [cof[1], cof[3], cof[4]], [cof[2], cof[4], cof[5]]]
    return [(row[0] * b[0] + row[1] * b[1] + row[2] * b[2]) / det for row in inverse]


def _inside(y: Vector, N: list[Vector], h: list[float], tol: float) -> bool:
    """Whether ``N y − h ≥ tol`` row by row (NaN fails)."""
    y0, y1, y2 = y
    for (a, b, c), hi in zip(N, h):
        if not a * y0 + b * y1 + c * y2 - hi >= tol:
            return False
    return True


def _on_edge(goal: Vector, a: Vector, b: Vector, r_a: float, r_b: float):
    """The point nearest ``goal`` on both planes ``a · y = h_a``, ``b · y = h_b`` (r the
    residuals ``n · goal − h``) and its multipliers λ ≥ 0, or None (parallel planes, or a
    negative λ): ``y = goal + λ_a a + λ_b b`` with the 2 × 2 Gram system solved by Cramer's rule."""
    aa = a[0] * a[0] + a[1] * a[1] + a[2] * a[2]
    ab = a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    bb = b[0] * b[0] + b[1] * b[1] + b[2] * b[2]
    det = aa * bb - ab * ab
    if abs(det) < 1e-12:
        return None
    la, lb = (-r_a * bb + ab * r_b) / det, (-r_b * aa + ab * r_a) / det
    if la < -1e-15 or lb < -1e-15:
        return None
    y = (goal[0] + la * a[0] + lb * b[0], goal[1] + la * a[1] + lb * b[1], goal[2] + la * a[2] + lb * b[2])
    return y, (max(la, 0.0), max(lb, 0.0))


def _distance(a: Vector, b: Vector) -> float:
    return math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2)


def _as_point(value: ArrayLike, name: str) -> Vector:
    if type(value) is np.ndarray and value.shape == (3,) and value.dtype == np.float64:
        x = tuple(value.tolist())
        if math.isfinite(x[0] + x[1] + x[2]):
            return x
    return tuple(as_vector(value, 3, name).tolist())


class Proxy:
    """The god-object of a scene (see the module docstring); one per servo loop.

    Args:
        scene: The shapes and fixtures.
        position: Start point [m, world]; moved out of the shapes if inside one.
        iterations: Re-linearisations per update (1..32).
        skin: Clearance from the surfaces [m].

    Attributes:
        position: The proxy [m, world] (read-only; :meth:`reset` moves it).
        in_contact: The last update had an active contact.

    Raises:
        InputError: when the start point cannot be moved out of the shapes (inside where
            several overlap).
    """

    def __init__(self, scene: Scene, position: ArrayLike, iterations: int = 4, skin: float = SKIN) -> None:
        if not isinstance(scene, Scene):
            raise InputError(f"expected a haptics.Scene, got {scene!r}", field="scene")
        self.scene = scene
        self.iterations = as_count(iterations, "iterations", minimum=1, maximum=32)
        self.skin = as_positive(skin, "skin", allow_zero=True)
        self._x = self._outside(_as_point(position, "position"))
        self.in_contact = False
        self._faceted = any(shape.faceted for shape in scene.shapes)
        self._free: Vector | None = None

    @property
    def position(self) -> np.ndarray:
        """The proxy [m, world]."""
        return np.array(self._x)

    def _outside(self, x: Vector) -> Vector:
        skin = self.skin
        for _ in range(PUSH_OUT_STEPS):
            worst = None
            for shape in self.scene.shapes:
                c, n, d = shape.support_values(x)
                if d < skin and (worst is None or d < worst[2]):
                    worst = (c, n, d)
            if worst is None:
                return x
            (c0, c1, c2), (n0, n1, n2), _ = worst
            x = (c0 + 2 * skin * n0, c1 + 2 * skin * n1, c2 + 2 * skin * n2)
        raise InputError(
            "the start point is inside overlapping shapes: start the device outside them", field="position"
        )

    def reset(self, position: ArrayLike) -> None:
        """Put the proxy at ``position`` (moved out of the shapes), out of contact."""
        self._x = self._outside(_as_point(position, "position"))
        self.in_contact = False
        self._free = None

    def _planes(self, x: Vector, reach: float) -> tuple[list[Vector], list[float], list[int], float]:
        """The supporting planes at x of the shapes within ``reach`` (rows n_i, offsets, shape
        indices) and how far from x a move may go with them (inf, or a mesh's reach)."""
        rows, offsets, which = [], [], []
        skin = self.skin
        near = reach + 2 * skin
        limit = math.inf
        for k, shape in enumerate(self.scene.shapes):
            if shape.faceted:  # a mesh: the plane of each face near x (toolkit.haptics.mesh)
                mesh = cast("Mesh", shape)
                radius = min(near, mesh.reach)
                if radius < near:
                    limit = min(limit, radius - 2 * skin)
                N, h = mesh.planes(x, radius)
                rows += N
                offsets += [v + skin for v in h]
                which += [k] * len(N)
                continue
            c, n, d = shape.support_values(x)
            if d <= near:
                rows.append(n)
                offsets.append(n[0] * c[0] + n[1] * c[1] + n[2] * c[2] + skin)
                which.append(k)
        return rows, offsets, which, limit

    def _slide(self, start: Vector, goal: Vector, path: list):
        """Steps 1–3 from ``start`` towards ``goal``: (position, shape indices, normals, λ); the
        points it goes through are appended to ``path``."""
        x = start
        shapes = self.scene.shapes
        active: tuple[int, ...] = ()
        normals: tuple[Vector, ...] = ()
        lam: tuple[float, ...] = ()
        for _ in range(self.iterations):
            N, h, which, limit = self._planes(x, _distance(goal, x))
            solved = _project(goal, N, h, x)
            if solved is None:
                break
            y, S, lam = solved
            moved = _distance(y, x)
            if moved > limit:  # beyond a mesh's reach: go that far (still outside), look again
                f = limit / moved
                x = (x[0] + f * (y[0] - x[0]), x[1] + f * (y[1] - x[1]), x[2] + f * (y[2] - x[2]))
                path.append(x)
                active, normals, lam = (), (), ()
                continue
            if len(S) == 1:
                active, normals = (which[S[0]],), (N[S[0]],)
                flat = shapes[active[0]].flat
            else:
                active, normals = tuple(which[i] for i in S), tuple(N[i] for i in S)
                flat = all(shapes[i].flat for i in active)
            x = y
            path.append(y)
            if not S or moved < 1e-12 or flat:
                break  # free, still, or on planes only (their linearisation is exact)
        return x, active, normals, lam

    def _frictionless(self, previous: Vector, goal: Vector, path: list):
        """x_f and its contact (:meth:`_slide`). With a mesh, in contact, x_f slides on from
        the last x_f (the proxy may stick far from it, beyond the mesh's reach); out of contact
        then, it slides again from the proxy, so that ``path`` is the proxy's own way."""
        start = self._free if self._faceted and self.in_contact and self._free is not None else previous
        found = self._slide(start, goal, path)
        if start is not previous and not found[1]:
            del path[1:]
            found = self._slide(previous, goal, path)
        self._free = found[0]
        return found

    def _first_touch(self, start: Vector, goal: Vector) -> Vector:
        """Where the straight path from ``start`` to ``goal`` first meets the planes at ``start``."""
        d0, d1, d2 = goal[0] - start[0], goal[1] - start[1], goal[2] - start[2]
        length = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        N, h, _, limit = self._planes(start, length)
        t = 1.0 if length <= limit else limit / length
        for (n0, n1, n2), hi in zip(N, h):
            rate = n0 * d0 + n1 * d1 + n2 * d2
            if rate < 0:
                t = min(t, max(0.0, (hi - (n0 * start[0] + n1 * start[1] + n2 * start[2])) / rate))
        return (start[0] + t * d0, start[1] + t * d1, start[2] + t * d2)

    def update(self, goal: ArrayLike, velocity: ArrayLike | None = None) -> Contact:
        """Move the proxy for the device's tool point ``goal`` [m] (velocity [m/s] for the
        dampers and fixtures, default 0) and return the contact and the force on the hand."""
        goal = _as_point(goal, "goal")
        v = (0.0, 0.0, 0.0) if velocity is None else _as_point(velocity, "velocity")
        previous = self._x
        path = [previous]
        x_f, active, normals, lam = self._frictionless(previous, goal, path)
        shapes = self.scene.shapes
        proxy, sticking = x_f, False
        if active:
            mu = min(shapes[i].friction for i in active)
            if mu > 0:
                depth = _distance(goal, x_f)
                anchor = previous if self.in_contact else self._first_touch(previous, goal)
                o0, o1, o2 = anchor[0] - x_f[0], anchor[1] - x_f[1], anchor[2] - x_f[2]
                distance = math.sqrt(o0 * o0 + o1 * o1 + o2 * o2)
                path = [previous] if anchor is previous else [previous, anchor]  # x_f was a trial
                if distance <= mu * depth:
                    proxy, sticking = anchor, True
                else:
                    f = mu * depth / distance
                    target = (x_f[0] + o0 * f, x_f[1] + o1 * f, x_f[2] + o2 * f)
                    proxy = self._slide(anchor, target, path)[0]
            # outside by construction (planes with a skin of 1e-9 m against round-off of 1e-16);
            # should that ever fail, keep the previous position, which is outside
            if any(s.behind(proxy) for s in shapes):
                proxy, sticking = previous, True
                path.append(previous)
        self._x = proxy
        self.in_contact = bool(active)
        force = self._force(proxy, x_f, goal, v, active, normals, lam)
        return Contact(proxy, x_f, goal, active, normals, lam, force, sticking, path)

    def _force(
        self,
        proxy: Vector,
        x_f: Vector,
        goal: Vector,
        v: Vector,
        active: tuple[int, ...],
        normals: tuple[Vector, ...],
        lam: tuple[float, ...],
    ) -> Vector:
        shapes = self.scene.shapes
        F0 = F1 = F2 = 0.0
        if active:
            # x_f − x_d = Σ λ_i n_i: each shape's spring along its normal, never pulling
            v0, v1, v2 = v
            for i, (n0, n1, n2), depth in zip(active, normals, lam):
                s = shapes[i]
                f = max(s.stiffness * depth - s.damping * (n0 * v0 + n1 * v1 + n2 * v2), 0.0)
                F0, F1, F2 = F0 + f * n0, F1 + f * n1, F2 + f * n2
            K = min(shapes[i].stiffness for i in active)
            F0, F1, F2 = (
                F0 + K * (proxy[0] - x_f[0]),
                F1 + K * (proxy[1] - x_f[1]),
                F2 + K * (proxy[2] - x_f[2]),
            )
        if self.scene.fixtures:
            x, u = np.array(goal), np.array(v)
            F = np.array([F0, F1, F2])
            for fixture in self.scene.fixtures:
                F += fixture.force(x, u)
            F0, F1, F2 = F.tolist()
        return (F0, F1, F2)
