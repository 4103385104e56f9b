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
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..validation import as_count, as_vector
from .shapes import Scene

SKIN = 1e-9
"""Clearance the proxy keeps from every surface [m]."""
PUSH_OUT_STEPS = 16
"""Attempts to move a start point out of overlapping shapes."""


@dataclass
class Contact:
    """What one proxy update found.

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
    """

    proxy: np.ndarray
    frictionless: np.ndarray
    goal: np.ndarray
    shapes: tuple[int, ...]
    normals: np.ndarray
    depths: np.ndarray
    force: np.ndarray
    sticking: bool = False
    path: list = field(default_factory=list)

    @property
    def penetration(self) -> float:
        """How far the device is behind the surface, ``‖x_f − x_d‖`` [m] (0 in free space)."""
        return float(np.linalg.norm(self.frictionless - self.goal))


def _project(goal: np.ndarray, N: np.ndarray, h: np.ndarray):
    """The point y of ``{y : N y ≥ h}`` nearest ``goal`` and its multipliers: (y, active, λ),
    or None if no active set passes the KKT test (round-off at a degenerate corner).

    The optimum's active set holds a constraint that ``goal`` violates; sets of one, two and
    three planes are tried in that order (the unit normals make one plane's λ its violation).
    """
    m = len(h)
    if m == 0:
        return goal, (), _NONE
    residual = (N @ goal - h).tolist()
    violated = [i for i in range(m) if residual[i] < 0]
    if not violated:
        return goal, (), _NONE
    tol = 1e-12 * (1.0 + float(np.max(np.abs(h))))
    for i in violated:
        y = goal - residual[i] * N[i]
        if m == 1 or float(np.min(N @ y - h)) >= -tol:
            return y, (i,), np.array([-residual[i]])
    for size in (2, 3):
        for S in itertools.combinations(range(m), size):
            if not any(i in violated for i in S):
                continue
            NS = N[list(S)]
            G = NS @ NS.T
            if abs(np.linalg.det(G)) < 1e-12:
                continue
            lam = np.linalg.solve(G, h[list(S)] - NS @ goal)
            if float(lam.min()) < -1e-15:
                continue
            y = goal + NS.T @ lam
            if float(np.min(N @ y - h)) >= -tol:
                return y, S, np.maximum(lam, 0.0)
    return None


_NONE = np.zeros(0)


class Proxy:
    """The god-object of a scene (see the module docstring); one per servo loop.

    Args:
        scene: The shapes and fixtures.
        position: Start point [m, world]; moved out of the shapes if inside one.
        iterations: Re-linearisations per update (1..32).
        skin: Clearance from the surfaces [m].

    Raises:
        InputError: when the start point cannot be moved out of the shapes (inside where
            several overlap).
    """

    def __init__(self, scene: Scene, position, iterations: int = 4, skin: float = SKIN) -> None:
        if not isinstance(scene, Scene):
            raise InputError(f"expected a haptics.Scene, got {scene!r}", field="scene")
        self.scene = scene
        self.iterations = as_count(iterations, "iterations", minimum=1, maximum=32)
        self.skin = float(skin)
        self.position = self._outside(as_vector(position, 3, "position").copy())
        self.in_contact = False

    def _outside(self, x: np.ndarray) -> np.ndarray:
        for _ in range(PUSH_OUT_STEPS):
            worst = None
            for shape in self.scene.shapes:
                c, n, d = shape.support(x)
                if d < self.skin and (worst is None or d < worst[2]):
                    worst = (c, n, d)
            if worst is None:
                return x
            x = worst[0] + 2 * self.skin * worst[1]
        raise InputError(
            "the start point is inside overlapping shapes: start the device outside them", field="position"
        )

    def reset(self, position) -> None:
        """Put the proxy at ``position`` (moved out of the shapes), out of contact."""
        self.position = self._outside(as_vector(position, 3, "position").copy())
        self.in_contact = False

    def _planes(self, x: np.ndarray, reach: float):
        rows, offsets, which = [], [], []
        for k, shape in enumerate(self.scene.shapes):
            c, n, d = shape.support(x)
            if d <= reach + 2 * self.skin:
                rows.append(n)
                offsets.append(float(n @ c) + self.skin)
                which.append(k)
        if not rows:
            return np.zeros((0, 3)), np.zeros(0), []
        return np.array(rows), np.array(offsets), which

    def _slide(self, start: np.ndarray, goal: np.ndarray, path: list):
        """Steps 1–3 from ``start`` towards ``goal``: (position, shape indices, normals, λ); the
        points it goes through are appended to ``path``."""
        x = start
        shapes = self.scene.shapes
        active, normals, lam = (), np.zeros((0, 3)), np.zeros(0)
        for _ in range(self.iterations):
            reach = math.sqrt(float((goal - x) @ (goal - x)))
            N, h, which = self._planes(x, reach)
            solved = _project(goal, N, h)
            if solved is None:
                break
            y, S, lam = solved
            active, normals = tuple(which[i] for i in S), N[list(S)] if S else np.zeros((0, 3))
            moved = math.sqrt(float((y - x) @ (y - x)))
            x = y
            path.append(y)
            if not S or moved < 1e-12 or all(shapes[i].flat for i in active):
                break  # free, still, or on planes only (their linearisation is exact)
        return x, active, normals, lam

    def _first_touch(self, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Where the straight path from ``start`` to ``goal`` first meets the planes at ``start``."""
        d = goal - start
        N, h, _ = self._planes(start, math.sqrt(float(d @ d)))
        t = 1.0
        rate = N @ d
        for i in range(len(h)):
            if rate[i] < 0:
                t = min(t, max(0.0, (h[i] - float(N[i] @ start)) / rate[i]))
        return start + t * d

    def update(self, goal, velocity=None) -> Contact:
        """Move the proxy for the device's tool point ``goal`` [m] (velocity [m/s] for the
        dampers and fixtures, default 0) and return the contact and the force on the hand."""
        goal = as_vector(goal, 3, "goal")
        v = np.zeros(3) if velocity is None else as_vector(velocity, 3, "velocity")
        previous = self.position
        path = [previous]
        x_f, active, normals, lam = self._slide(previous, goal, path)
        shapes = self.scene.shapes
        proxy, sticking = x_f, False
        if active:
            mu = min(shapes[i].friction for i in active)
            if mu > 0:
                depth = math.sqrt(float((goal - x_f) @ (goal - x_f)))
                anchor = previous if self.in_contact else self._first_touch(previous, goal)
                offset = anchor - x_f
                distance = math.sqrt(float(offset @ offset))
                path = [previous] if anchor is previous else [previous, anchor]  # x_f was a trial
                if distance <= mu * depth:
                    proxy, sticking = anchor, True
                else:
                    target = x_f + offset * (mu * depth / distance)
                    proxy = self._slide(anchor, target, path)[0]
            # outside by construction (planes with a skin of 1e-9 m against round-off of 1e-16);
            # should that ever fail, keep the previous position, which is outside
            if any(s.support(proxy)[2] < 0 for s in shapes):
                proxy, sticking = previous, True
                path.append(previous)
        self.position = proxy
        self.in_contact = bool(active)
        force = self._force(proxy, x_f, goal, v, active, normals, lam)
        return Contact(proxy.copy(), x_f.copy(), goal.copy(), active, normals, lam, force, sticking, path)

    def _force(self, proxy, x_f, goal, v, active, normals, lam) -> np.ndarray:
        shapes = self.scene.shapes
        F = np.zeros(3)
        if active:
            # x_f − x_d = Σ λ_i n_i: each shape's spring along its normal, never pulling
            for i, n, depth in zip(active, normals, lam):
                s = shapes[i]
                F += max(s.stiffness * depth - s.damping * float(n @ v), 0.0) * n
            F += min(shapes[i].stiffness for i in active) * (proxy - x_f)
        for fixture in self.scene.fixtures:
            F += fixture.force(goal, v)
        return F
