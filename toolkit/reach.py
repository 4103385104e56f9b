"""Bounds of the reachable set that prove a target out of reach.

In the chain (:mod:`toolkit.chain`), joint k's frame is placed by a constant transform in the
link before it, and its motion turns about, or slides along, an axis through that frame's
origin O_k. The tool point is ``p = O_1 + Σ_k (O_{k+1} − O_k)`` (O_{n+1} the tool point, O_1
fixed in the world), and ``O_{k+1} − O_k`` is the next placement's offset t, turned by joint k
(a revolute joint: length |t|) or moved along its axis a by q_k (a prismatic joint: length
|q_k a + t| over its stroke). By the triangle inequality every reachable point satisfies

    max(0, max_k (ℓ_k,min − Σ_{j≠k} ℓ_j,max))  ≤  |p − O_1|  ≤  Σ_k ℓ_k,max

so a target outside this spherical shell is unreachable, whatever the joint limits: a
proof, which :func:`toolkit.solve_ik` needs before it answers ``unreachable``. (For a
standard-DH row, |t| = √(a² + d²).)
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
        d = (np.asarray(p, dtype=float) - self.centre).tolist()
        r = math.sqrt(sum(x * x for x in d))
        return r > self.r_max + margin or r < self.r_min - margin


def _length_range(axis: np.ndarray, offset: np.ndarray, low: float, high: float) -> tuple[float, float]:
    """Range of |q a + t| for q in [low, high] (a a unit axis): a convex function of q."""
    ends = [float(np.linalg.norm(q * axis + offset)) for q in (low, high) if np.isfinite(q)]
    if len(ends) < 2:
        return 0.0, np.inf
    q_star = float(np.clip(-axis @ offset, low, high))  # the nearest point of the line, in the stroke
    return float(np.linalg.norm(q_star * axis + offset)), max(ends)


def reach_shell(robot: Robot) -> ReachShell:
    """The spherical shell about the origin of DH frame 0 that holds every reachable tool point
    (computed once per robot)."""
    return robot.memo.get(("reach_shell",), lambda: _reach_shell(robot))


def _reach_shell(robot: Robot) -> ReachShell:
    desc = robot.description
    joints = desc.joints
    offsets = [j.placement.matrix[:3, 3] for j in joints[1:]] + [desc.tool_placement.matrix[:3, 3]]
    lows, highs = [], []
    for joint, t in zip(joints, offsets):
        if joint.revolute:
            low = high = float(np.linalg.norm(t))
        else:
            axis = np.asarray(joint.axis, dtype=float) / float(np.linalg.norm(joint.axis))
            low, high = _length_range(axis, np.asarray(t, dtype=float), joint.lower, joint.upper)
        lows.append(low)
        highs.append(high)
    total = float(sum(highs))
    inner = max([0.0] + [lows[k] - (total - highs[k]) for k in range(len(lows))])
    first = desc.base @ joints[0].placement.matrix
    return ReachShell(centre=np.array(first[:3, 3], dtype=float), r_min=inner, r_max=total)
