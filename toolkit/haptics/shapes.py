"""The shapes of a haptic scene, and the guidance fixtures.

Shapes are solid, convex and rigid: a ``Plane`` (the half-space ``normal · p < offset``), a
``Sphere`` and a ``Box`` (axis-aligned, or turned by ``rotation``). Each renders a spring of
``stiffness`` K [N/m] and a damper ``damping`` B [N·s/m] along its contact normal, and
Coulomb ``friction`` μ on its surface, through the proxy (:mod:`toolkit.haptics.proxy`).
All positions are in world axes [m].

Every shape answers :meth:`Shape.support`: for a point x, the closest point c of its
surface, the outward unit normal n there, and the signed distance ``n · (x − c)`` (< 0
inside). Since the shape is convex it lies in the half-space ``n · (y − c) ≤ 0``: the proxy
keeps to the other side of these planes, so it never enters a shape.

Fixtures pull instead (guidance virtual fixtures, Rosenberg 1993; Abbott, Marayong & Okamura
2007): :class:`GuidanceLine` and :class:`GuidancePath` pull the device towards the nearest
point of a line or a polyline with a spring, a damper on the velocity across it and a force
cap. Forbidden regions are shapes: any shape, or the forbidden side of an open-core
:class:`toolkit.ik.limits.HalfSpace` (:meth:`Plane.from_half_space`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..ik.limits import HalfSpace
from ..validation import as_positive, as_vector

MAX_STIFFNESS = 1e6
"""Largest stiffness a shape or fixture accepts [N/m] (a thousand times the Omni's 700 N/m)."""
MAX_DAMPING = 1e4
"""Largest damping accepted [N·s/m]."""
MAX_FRICTION = 10.0
"""Largest Coulomb coefficient accepted."""
MAX_ITEMS = 256
"""Most shapes and fixtures in one scene."""


def _material(stiffness, damping, friction) -> tuple[float, float, float]:
    k = as_positive(stiffness, "stiffness", allow_zero=True)
    b = as_positive(damping, "damping", allow_zero=True)
    mu = as_positive(friction, "friction", allow_zero=True)
    for value, limit, name in ((k, MAX_STIFFNESS, "stiffness"), (b, MAX_DAMPING, "damping")):
        if value > limit:
            raise InputError(f"must be at most {limit:g}, got {value:g}", field=name)
    if mu > MAX_FRICTION:
        raise InputError(f"must be at most {MAX_FRICTION:g}, got {mu:g}", field="friction")
    return k, b, mu


def _unit(v, name: str) -> np.ndarray:
    v = as_vector(v, 3, name)
    norm = float(np.linalg.norm(v))
    if norm == 0:
        raise InputError("must not be zero", field=name)
    return v / norm


@dataclass(frozen=True, eq=False)
class Shape:
    """Base of the solid shapes: material and the support query."""

    stiffness: float
    damping: float
    friction: float
    name: str
    flat = False
    """Whether the shape is a single plane (its supporting plane never changes)."""

    def support(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """(closest surface point c [m], outward unit normal n, signed distance [m]) for x."""
        raise NotImplementedError

    def signed_distance(self, x) -> float:
        """Distance of x from the shape [m]; negative inside (minus the depth)."""
        return self.support(as_vector(x, 3, "x"))[2]

    def contains(self, x) -> bool:
        """Whether x is strictly inside the solid."""
        return self.signed_distance(x) < 0


@dataclass(frozen=True, eq=False, init=False)
class Plane(Shape):
    """The solid half-space ``normal · p < offset`` [m]; ``normal`` (normalised) points out of it."""

    normal: np.ndarray = field(default=None)
    offset: float = 0.0
    flat = True

    def __init__(
        self,
        normal,
        offset: float = 0.0,
        stiffness: float = 700.0,
        damping: float = 0.0,
        friction: float = 0.0,
        name: str = "plane",
    ) -> None:
        raw = as_vector(normal, 3, "normal")
        n = _unit(raw, "normal")
        d = float(as_vector([offset], 1, "offset")[0]) / float(np.linalg.norm(raw))
        object.__setattr__(self, "normal", n)
        object.__setattr__(self, "offset", d)
        for key, value in zip(("stiffness", "damping", "friction"), _material(stiffness, damping, friction)):
            object.__setattr__(self, key, value)
        object.__setattr__(self, "name", str(name))
        n.setflags(write=False)

    @classmethod
    def from_half_space(cls, half_space: HalfSpace, **material) -> Plane:
        """The forbidden side of an open-core ``HalfSpace`` (``normal · p > offset``) as a solid:
        the proxy stays where the half-space's constraint holds."""
        if not isinstance(half_space, HalfSpace):
            raise InputError(f"expected a HalfSpace, got {half_space!r}", field="half_space")
        if half_space.frame != "tool":
            raise InputError(f"a scene acts on the tool point, not {half_space.frame!r}", field="frame")
        material.setdefault("name", half_space.name)
        return cls(-half_space.normal, -half_space.offset, **material)

    def support(self, x):
        n = self.normal
        distance = float(n @ x) - self.offset
        return x - distance * n, n, distance


@dataclass(frozen=True, eq=False, init=False)
class Sphere(Shape):
    """A solid ball: ``centre`` [m], ``radius`` [m]."""

    centre: np.ndarray = field(default=None)
    radius: float = 0.0

    def __init__(
        self,
        centre,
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
        for key, value in zip(("stiffness", "damping", "friction"), _material(stiffness, damping, friction)):
            object.__setattr__(self, key, value)
        object.__setattr__(self, "name", str(name))

    def support(self, x):
        d = x - self.centre
        r = math.sqrt(float(d @ d))
        n = d / r if r > 0 else np.array([0.0, 0.0, 1.0])
        return self.centre + self.radius * n, n, r - self.radius


@dataclass(frozen=True, eq=False, init=False)
class Box(Shape):
    """A solid box: ``centre`` [m], ``half_sizes`` [m] along its axes, the columns of
    ``rotation`` (world ← box; identity: axis-aligned)."""

    centre: np.ndarray = field(default=None)
    half_sizes: np.ndarray = field(default=None)
    rotation: np.ndarray = field(default=None)

    def __init__(
        self,
        centre,
        half_sizes,
        stiffness: float = 700.0,
        damping: float = 0.0,
        friction: float = 0.0,
        rotation=None,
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
        for key, value in zip(("stiffness", "damping", "friction"), _material(stiffness, damping, friction)):
            object.__setattr__(self, key, value)
        object.__setattr__(self, "name", str(name))

    def support(self, x):
        R, h = self.rotation, self.half_sizes
        local = (R.T @ (x - self.centre)).tolist()
        hx, hy, hz = self._half
        nearest = [min(max(local[0], -hx), hx), min(max(local[1], -hy), hy), min(max(local[2], -hz), hz)]
        gap = [local[0] - nearest[0], local[1] - nearest[1], local[2] - nearest[2]]
        outside = math.sqrt(gap[0] ** 2 + gap[1] ** 2 + gap[2] ** 2)
        if outside > 0:
            n = R @ np.array([gap[0] / outside, gap[1] / outside, gap[2] / outside])
            return self.centre + R @ np.array(nearest), n, outside
        depth = [hx - abs(local[0]), hy - abs(local[1]), hz - abs(local[2])]  # inside: the nearest face
        k = depth.index(min(depth))
        n_local = np.zeros(3)
        n_local[k] = 1.0 if local[k] >= 0 else -1.0
        on_face = np.array(local)
        on_face[k] = n_local[k] * h[k]
        return self.centre + R @ on_face, R @ n_local, -depth[k]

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


def _fixture_material(stiffness, damping, max_force) -> tuple[float, float, float]:
    k, b, _ = _material(stiffness, damping, 0.0)
    cap = as_positive(max_force, "max_force")
    return k, b, cap


@dataclass(frozen=True, eq=False, init=False)
class GuidanceLine(Fixture):
    """Pulls towards the line through ``point`` [m] along ``direction``."""

    point: np.ndarray = field(default=None)
    direction: np.ndarray = field(default=None)

    def __init__(
        self,
        point,
        direction,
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
        for key, value in zip(
            ("stiffness", "damping", "max_force"), _fixture_material(stiffness, damping, max_force)
        ):
            object.__setattr__(self, key, value)
        object.__setattr__(self, "name", str(name))

    def nearest(self, x):
        t = self.direction
        return self.point + float((x - self.point) @ t) * t, t


@dataclass(frozen=True, eq=False, init=False)
class GuidancePath(Fixture):
    """Pulls towards the polyline through ``points`` ((k, 3), k ≥ 2) [m]."""

    points: np.ndarray = field(default=None)

    def __init__(
        self,
        points,
        stiffness: float = 200.0,
        damping: float = 0.0,
        max_force: float = 1.0,
        name: str = "guidance path",
    ) -> None:
        P = np.asarray(points, dtype=float)
        if P.ndim != 2 or P.shape[1] != 3 or len(P) < 2 or not np.all(np.isfinite(P)):
            raise InputError("expected (k, 3) finite points, k ≥ 2", field="points")
        if len(P) > 10_000:
            raise InputError(f"at most 10,000 points, got {len(P):,}", field="points")
        if np.any(np.linalg.norm(np.diff(P, axis=0), axis=1) == 0):
            raise InputError("two consecutive points are equal", field="points")
        P = P.copy()
        P.setflags(write=False)
        object.__setattr__(self, "points", P)
        for key, value in zip(
            ("stiffness", "damping", "max_force"), _fixture_material(stiffness, damping, max_force)
        ):
            object.__setattr__(self, key, value)
        object.__setattr__(self, "name", str(name))

    def nearest(self, x):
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

    def __init__(self, items=()) -> None:
        items = list(items)
        if len(items) > MAX_ITEMS:
            raise InputError(f"at most {MAX_ITEMS} shapes and fixtures, got {len(items)}", field="items")
        for k, item in enumerate(items):
            if not isinstance(item, (Shape, Fixture)):
                raise InputError(f"expected a shape or a fixture, got {item!r}", field=f"items[{k}]")
        self.shapes: tuple[Shape, ...] = tuple(i for i in items if isinstance(i, Shape))
        self.fixtures: tuple[Fixture, ...] = tuple(i for i in items if isinstance(i, Fixture))

    def signed_distance(self, x) -> float:
        """Distance of x from the nearest shape [m] (negative inside one; inf with no shapes)."""
        x = as_vector(x, 3, "x")
        return min((s.support(x)[2] for s in self.shapes), default=math.inf)

    def __len__(self) -> int:
        return len(self.shapes) + len(self.fixtures)

    def __repr__(self) -> str:
        names = [type(i).__name__ for i in (*self.shapes, *self.fixtures)]
        return f"Scene({names})"
