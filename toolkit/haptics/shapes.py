"""The shapes of a haptic scene, and the guidance fixtures.

Shapes are solid, convex and rigid: a ``Plane`` (the half-space ``normal · p < offset``), a
``Sphere`` and a ``Box`` (axis-aligned, or turned by ``rotation``). Each renders a spring of
``stiffness`` K [N/m] and a damper ``damping`` B [N·s/m] along its contact normal, and
Coulomb ``friction`` μ on its surface, through the proxy (:mod:`toolkit.haptics.proxy`).
All positions are in world axes [m].

Every shape answers :meth:`Shape.support`: for a point x, the closest point c of its
surface, the outward unit normal n there, and the signed distance ``n · (x − c)`` (< 0
inside); :meth:`Shape.support_values` is the same in plain floats, for the proxy's tick.
Since the shape is convex it lies in the half-space ``n · (y − c) ≤ 0``: the proxy keeps to
the other side of these planes, so it never enters a shape.

Fixtures pull instead (guidance virtual fixtures, Rosenberg 1993; Abbott, Marayong & Okamura
2007): :class:`GuidanceLine` and :class:`GuidancePath` pull the device towards the nearest
point of a line or a polyline with a spring, a damper on the velocity across it and a force
cap. Forbidden regions are shapes: any shape, or the forbidden side of an open-core
:class:`toolkit.ik.limits.HalfSpace` (:meth:`Plane.from_half_space`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..ik.limits import HalfSpace
from ..materials import MAX_DAMPING, MAX_FRICTION, MAX_STIFFNESS
from ..validation import as_number_array, as_positive, as_vector, unit_vector

MAX_ITEMS = 256
"""Most shapes and fixtures in one scene."""


def material(stiffness: float, damping: float, friction: float) -> tuple[float, float, float]:
    """A shape's (stiffness [N/m], damping [N·s/m], friction [–]) checked: non-negative, finite and
    within the materials' bounds (:mod:`toolkit.materials`), else an InputError naming the field."""
    k = as_positive(stiffness, "stiffness", allow_zero=True)
    b = as_positive(damping, "damping", allow_zero=True)
    mu = as_positive(friction, "friction", allow_zero=True)
    for value, limit, name in ((k, MAX_STIFFNESS, "stiffness"), (b, MAX_DAMPING, "damping")):
        if value > limit:
            raise InputError(f"must be at most {limit:g}, got {value:g}", field=name)
    if mu > MAX_FRICTION:
        raise InputError(f"must be at most {MAX_FRICTION:g}, got {mu:g}", field="friction")
    return k, b, mu


def _unit(v: ArrayLike, name: str) -> np.ndarray:
    u = unit_vector(as_vector(v, 3, name))
    if u is None:
        raise InputError("must not be zero", field=name)
    return u


@dataclass(frozen=True, eq=False)
class Shape:
    """Base of the solid shapes: material and the support query."""

    stiffness: float
    damping: float
    friction: float
    name: str
    flat = False
    """Whether the shape is a single plane (its supporting plane never changes)."""
    faceted = False
    """Whether the proxy takes the shape's planes face by face (a :class:`toolkit.haptics.mesh.Mesh`)."""

    def support(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """(closest surface point c [m], outward unit normal n, signed distance [m]) for x."""
        c, n, distance = self.support_values(np.asarray(x, dtype=float).tolist())
        return np.array(c), np.array(n), distance

    def support_values(
        self, x: Sequence[float]
    ) -> tuple[tuple[float, float, float], tuple[float, float, float], float]:
        """:meth:`support` in plain floats, for the proxy's hot path: x [m] as 3 floats (a list
        or tuple), c [m] and n as 3-tuples, the signed distance [m]. A shape of one's own may
        define either method."""
        if type(self).support is Shape.support:
            raise NotImplementedError(f"{type(self).__name__} defines neither support nor support_values")
        c, n, distance = self.support(np.array(x, dtype=float))
        return (
            tuple(np.asarray(c, dtype=float).tolist()),
            tuple(np.asarray(n, dtype=float).tolist()),
            float(distance),
        )

    def signed_distance(self, x: ArrayLike) -> float:
        """Distance of x from the shape [m]; negative inside (minus the depth)."""
        return self.support(as_vector(x, 3, "x"))[2]

    def behind(self, x: Sequence[float]) -> bool:
        """Whether x (3 floats) is inside the solid: the proxy's last check of each tick."""
        return self.support_values(x)[2] < 0

    def contains(self, x: ArrayLike) -> bool:
        """Whether x is strictly inside the solid."""
        return self.signed_distance(x) < 0


@dataclass(frozen=True, eq=False, init=False)
class Plane(Shape):
    """The solid half-space ``normal · p < offset`` [m]; ``normal`` (normalised) points out of it."""

    normal: np.ndarray
    offset: float = 0.0
    flat = True

    if TYPE_CHECKING:  # set in __init__, not dataclass fields
        _normal: tuple[float, float, float] = field(init=False)

    def __init__(
        self,
        normal: ArrayLike,
        offset: float = 0.0,
        stiffness: float = 700.0,
        damping: float = 0.0,
        friction: float = 0.0,
        name: str = "plane",
    ) -> None:
        raw = as_vector(normal, 3, "normal")
        n = _unit(raw, "normal")
        d = float(as_vector([offset], 1, "offset")[0]) / float(raw @ n)  # ‖raw‖, without overflow
        object.__setattr__(self, "normal", n)
        object.__setattr__(self, "offset", d)
        object.__setattr__(self, "_normal", tuple(n.tolist()))
        for key, number in zip(("stiffness", "damping", "friction"), material(stiffness, damping, friction)):
            object.__setattr__(self, key, number)
        object.__setattr__(self, "name", str(name))
        n.setflags(write=False)

    @classmethod
    def from_half_space(cls, half_space: HalfSpace, **material: Any) -> Plane:
        """The forbidden side of an open-core ``HalfSpace`` (``normal · p > offset``) as a solid:
        the proxy stays where the half-space's constraint holds."""
        if not isinstance(half_space, HalfSpace):
            raise InputError(f"expected a HalfSpace, got {half_space!r}", field="half_space")
        if half_space.frame != "tool":
            raise InputError(f"a scene acts on the tool point, not {half_space.frame!r}", field="frame")
        material.setdefault("name", half_space.name)
        return cls(-half_space.normal, -half_space.offset, **material)

    def support_values(self, x: Sequence[float]):
        n0, n1, n2 = n = self._normal
        x0, x1, x2 = x
        distance = n0 * x0 + n1 * x1 + n2 * x2 - self.offset
        return (x0 - distance * n0, x1 - distance * n1, x2 - distance * n2), n, distance


@dataclass(frozen=True, eq=False, init=False)
class Sphere(Shape):
    """A solid ball: ``centre`` [m], ``radius`` [m]."""

    centre: np.ndarray
    radius: float = 0.0

    if TYPE_CHECKING:  # set in __init__, not dataclass fields
        _centre: tuple[float, float, float] = field(init=False)

    def __init__(
        self,
        centre: ArrayLike,
        radius: float,
        stiffness: float = 700.0,
        damping: float = 0.0,
        friction: float = 0.0,
        name: str = "sphere",
    ) -> None:
        c = as_vector(centre, 3, "centre").copy()
        c.setflags(write=False)
        object.__setattr__(self, "centre", c)
        object.__setattr__(self, "radius", as_positive(radius, "radius"))
        object.__setattr__(self, "_centre", tuple(c.tolist()))
        for key, number in zip(("stiffness", "damping", "friction"), material(stiffness, damping, friction)):
            object.__setattr__(self, key, number)
        object.__setattr__(self, "name", str(name))

    def support_values(self, x: Sequence[float]):
        c0, c1, c2 = self._centre
        d0, d1, d2 = x[0] - c0, x[1] - c1, x[2] - c2
        r = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        n0, n1, n2 = n = (d0 / r, d1 / r, d2 / r) if r > 0 else (0.0, 0.0, 1.0)
        radius = self.radius
        return (c0 + radius * n0, c1 + radius * n1, c2 + radius * n2), n, r - radius


@dataclass(frozen=True, eq=False, init=False)
class Box(Shape):
    """A solid box: ``centre`` [m], ``half_sizes`` [m] along its axes, the columns of
    ``rotation`` (world ← box; identity: axis-aligned)."""

    centre: np.ndarray
    half_sizes: np.ndarray
    rotation: np.ndarray

    if TYPE_CHECKING:  # set in __init__, not dataclass fields
        _half: tuple[float, float, float] = field(init=False)
        _centre: tuple[float, float, float] = field(init=False)
        _rows: tuple[tuple[float, float, float], ...] = field(init=False)

    def __init__(
        self,
        centre: ArrayLike,
        half_sizes: ArrayLike,
        stiffness: float = 700.0,
        damping: float = 0.0,
        friction: float = 0.0,
        rotation: ArrayLike | None = None,
        name: str = "box",
    ) -> None:
        c = as_vector(centre, 3, "centre").copy()
        h = as_vector(half_sizes, 3, "half_sizes").copy()
        if np.any(h <= 0):
            raise InputError(f"must be > 0, got {h.tolist()}", field="half_sizes")
        R = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
        if R.shape != (3, 3) or not np.all(np.isfinite(R)) or not np.allclose(R.T @ R, np.eye(3), atol=1e-9):
            raise InputError("must be a 3 × 3 rotation matrix", field="rotation")
        if np.linalg.det(R) < 0:
            raise InputError("must be a rotation (det +1), not a reflection", field="rotation")
        for key, value in (("centre", c), ("half_sizes", h), ("rotation", R.copy())):
            value.setflags(write=False)
            object.__setattr__(self, key, value)
        object.__setattr__(self, "_half", tuple(float(v) for v in h))
        object.__setattr__(self, "_centre", tuple(c.tolist()))
        object.__setattr__(self, "_rows", tuple(tuple(row) for row in R.tolist()))
        for key, number in zip(("stiffness", "damping", "friction"), material(stiffness, damping, friction)):
            object.__setattr__(self, key, number)
        object.__setattr__(self, "name", str(name))

    def support_values(self, x: Sequence[float]):
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = self._rows
        c0, c1, c2 = self._centre
        e0, e1, e2 = x[0] - c0, x[1] - c1, x[2] - c2
        local = [
            r00 * e0 + r10 * e1 + r20 * e2,
            r01 * e0 + r11 * e1 + r21 * e2,
            r02 * e0 + r12 * e1 + r22 * e2,
        ]
        hx, hy, hz = h = self._half
        nearest = [min(max(local[0], -hx), hx), min(max(local[1], -hy), hy), min(max(local[2], -hz), hz)]
        gap = [local[0] - nearest[0], local[1] - nearest[1], local[2] - nearest[2]]
        outside = math.sqrt(gap[0] ** 2 + gap[1] ** 2 + gap[2] ** 2)
        if outside > 0:
            g0, g1, g2 = gap[0] / outside, gap[1] / outside, gap[2] / outside
            n = (
                r00 * g0 + r01 * g1 + r02 * g2,
                r10 * g0 + r11 * g1 + r12 * g2,
                r20 * g0 + r21 * g1 + r22 * g2,
            )
            on_surface = nearest
            distance = outside
        else:  # inside: the nearest face
            depth = [hx - abs(local[0]), hy - abs(local[1]), hz - abs(local[2])]
            k = depth.index(min(depth))
            sign = 1.0 if local[k] >= 0 else -1.0
            n = (r00, r10, r20) if k == 0 else (r01, r11, r21) if k == 1 else (r02, r12, r22)
            n = (sign * n[0], sign * n[1], sign * n[2])
            on_surface = local
            on_surface[k] = sign * h[k]
            distance = -depth[k]
        a0, a1, a2 = on_surface
        c = (
            c0 + (r00 * a0 + r01 * a1 + r02 * a2),
            c1 + (r10 * a0 + r11 * a1 + r12 * a2),
            c2 + (r20 * a0 + r21 * a1 + r22 * a2),
        )
        return c, n, distance

    @property
    def corners(self) -> np.ndarray:
        """The 8 corners [m, world]."""
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
        return self.centre + (signs * self.half_sizes) @ self.rotation.T


@dataclass(frozen=True, eq=False)
class Fixture:
    """Base of the guidance fixtures: a pull towards the nearest point of a curve."""

    stiffness: float
    damping: float
    max_force: float
    name: str

    def nearest(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(nearest point of the curve [m], its unit tangent)."""
        raise NotImplementedError

    def force(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The force on the hand [N, world] at device position x [m] and velocity v [m/s]:
        ``K (c − x) − B v⊥`` (v⊥ the velocity across the curve), capped at ``max_force``."""
        c, t = self.nearest(x)
        across = v - (v @ t) * t
        F = self.stiffness * (c - x) - self.damping * across
        norm = math.sqrt(float(F @ F))
        return F * (self.max_force / norm) if norm > self.max_force else F


def _fixture_material(stiffness: float, damping: float, max_force: float) -> tuple[float, float, float]:
    k, b, _ = material(stiffness, damping, 0.0)
    cap = as_positive(max_force, "max_force")
    return k, b, cap


@dataclass(frozen=True, eq=False, init=False)
class GuidanceLine(Fixture):
    """Pulls towards the line through ``point`` [m] along ``direction``."""

    point: np.ndarray
    direction: np.ndarray

    def __init__(
        self,
        point: ArrayLike,
        direction: ArrayLike,
        stiffness: float = 200.0,
        damping: float = 0.0,
        max_force: float = 1.0,
        name: str = "guidance line",
    ) -> None:
        p = as_vector(point, 3, "point").copy()
        d = _unit(direction, "direction")
        for key, value in (("point", p), ("direction", d)):
            value.setflags(write=False)
            object.__setattr__(self, key, value)
        for key, number in zip(
            ("stiffness", "damping", "max_force"), _fixture_material(stiffness, damping, max_force)
        ):
            object.__setattr__(self, key, number)
        object.__setattr__(self, "name", str(name))

    def nearest(self, x: np.ndarray):
        t = self.direction
        return self.point + float((x - self.point) @ t) * t, t


@dataclass(frozen=True, eq=False, init=False)
class GuidancePath(Fixture):
    """Pulls towards the polyline through ``points`` ((k, 3), k ≥ 2) [m]."""

    points: np.ndarray

    def __init__(
        self,
        points: ArrayLike,
        stiffness: float = 200.0,
        damping: float = 0.0,
        max_force: float = 1.0,
        name: str = "guidance path",
    ) -> None:
        P = as_number_array(points, "points", "(k, 3) finite points, k ≥ 2")
        if P.ndim != 2 or P.shape[1] != 3 or len(P) < 2 or not np.all(np.isfinite(P)):
            raise InputError("expected (k, 3) finite points, k ≥ 2", field="points")
        if len(P) > 10_000:
            raise InputError(f"at most 10,000 points, got {len(P):,}", field="points")
        if np.any(np.linalg.norm(np.diff(P, axis=0), axis=1) == 0):
            raise InputError("two consecutive points are equal", field="points")
        P = P.copy()
        P.setflags(write=False)
        object.__setattr__(self, "points", P)
        for key, number in zip(
            ("stiffness", "damping", "max_force"), _fixture_material(stiffness, damping, max_force)
        ):
            object.__setattr__(self, key, number)
        object.__setattr__(self, "name", str(name))

    def nearest(self, x: np.ndarray):
        a, b = self.points[:-1], self.points[1:]
        ab = b - a
        s = np.clip(np.einsum("ij,ij->i", x - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
        candidates = a + s[:, None] * ab
        k = int(np.argmin(np.einsum("ij,ij->i", candidates - x, candidates - x)))
        return candidates[k], ab[k] / np.linalg.norm(ab[k])


class Scene:
    """The shapes and fixtures the proxy renders (immutable; may be shared by threads).

    Args:
        items: ``Plane``, ``Sphere``, ``Box`` (solids; forbidden regions) and ``GuidanceLine``,
            ``GuidancePath`` (fixtures), at most :data:`MAX_ITEMS`.
    """

    def __init__(self, items: Iterable[Shape | Fixture] = ()) -> None:
        items = list(items)
        if len(items) > MAX_ITEMS:
            raise InputError(f"at most {MAX_ITEMS} shapes and fixtures, got {len(items)}", field="items")
        for k, item in enumerate(items):
            if not isinstance(item, (Shape, Fixture)):
                raise InputError(f"expected a shape or a fixture, got {item!r}", field=f"items[{k}]")
        self.shapes: tuple[Shape, ...] = tuple(i for i in items if isinstance(i, Shape))
        self.fixtures: tuple[Fixture, ...] = tuple(i for i in items if isinstance(i, Fixture))

    def signed_distance(self, x: ArrayLike) -> float:
        """Distance of x from the nearest shape [m] (negative inside one; inf with no shapes)."""
        x = as_vector(x, 3, "x")
        return min((s.support(x)[2] for s in self.shapes), default=math.inf)

    def __len__(self) -> int:
        return len(self.shapes) + len(self.fixtures)

    def __repr__(self) -> str:
        names = [type(i).__name__ for i in (*self.shapes, *self.fixtures)]
        return f"Scene({names})"
