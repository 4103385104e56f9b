"""Bounds of the reachable set that prove a target out of reach.

The tool point is ``p = O0 + Σ_i (O_i − O_{i−1})`` (O_i the origin of DH frame i, O0 fixed in
the world). For a standard-DH row the vector ``O_{i−1}O_i`` is ``(a cos θ, a sin θ, d)`` in
frame i−1, of length ``ℓ_i = √(a_i² + d_i²)``: constant for a revolute joint, within
``[ℓ_min, ℓ_max]`` for a prismatic one over its stroke. By the triangle inequality every
reachable point satisfies

    max(0, max_k (ℓ_k,min − Σ_{j≠k} ℓ_j,max))  ≤  |p − O0|  ≤  Σ_i ℓ_i,max

so a target outside this spherical shell is unreachable, whatever the joint limits: a
proof, which :func:`toolkit.solve_ik` needs before it answers ``unreachable``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .robot import Robot


@dataclass(frozen=True)
class ReachShell:
    """``r_min ≤ |p − centre| ≤ r_max`` holds for every reachable tool point p [m, world]."""

    centre: np.ndarray
    r_min: float
    r_max: float

    def excludes(self, p: np.ndarray, margin: float = 0.0) -> bool:
        """Whether ``p`` lies outside the shell by more than ``margin`` [m]: provably unreachable."""
        r = float(np.linalg.norm(np.asarray(p, dtype=float) - self.centre))
        return r > self.r_max + margin or r < self.r_min - margin


def _length_range(a: float, d_low: float, d_high: float) -> tuple[float, float]:
    """Range of √(a² + d²) for d in [d_low, d_high]."""
    nearest = 0.0 if d_low <= 0.0 <= d_high else min(abs(d_low), abs(d_high))
    farthest = max(abs(d_low), abs(d_high))
    return math.hypot(a, nearest), math.hypot(a, farthest)


def reach_shell(robot: Robot) -> ReachShell:
    """The spherical shell about the origin of DH frame 0 that holds every reachable tool point
    (computed once per robot)."""
    return robot.memo.get(("reach_shell",), lambda: _reach_shell(robot))


def _reach_shell(robot: Robot) -> ReachShell:
    lows, highs = [], []
    for joint in robot.description.joints:
        if joint.revolute:
            length = math.hypot(joint.a, joint.d)
            low = high = length
        else:
            low, high = _length_range(joint.a, joint.d + joint.lower, joint.d + joint.upper)
        lows.append(low)
        highs.append(high)
    total = float(sum(highs))
    inner = max([0.0] + [lows[k] - (total - highs[k]) for k in range(len(lows))])
    return ReachShell(centre=np.array(robot.description.base[:3, 3], dtype=float), r_min=inner, r_max=total)
