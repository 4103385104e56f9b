"""A family of the tool pose as one compiled function: every branch, polished, wrapped into the
joint limits and checked by the robot's forward model, in straight-line C.

The numpy families (:mod:`.spherical_wrist`, :mod:`.parallel_axes`) solve many poses at once
but spend about a millisecond on one: a numpy call costs microseconds whatever its size, and
one pose makes hundreds. :meth:`toolkit.Robot.ik` solves one pose at a time, so it evaluates
this function instead: the family's ``symbolic_candidates`` (its 8 branches as CasADi SX,
:mod:`.screws_sx`), each then

1. marked invalid where a subproblem has no solution or a value is not finite;
2. polished by one Gauss–Newton step (:func:`.screws_sx.polish`);
3. wrapped by 2π into the joint limits, round-off snapped onto them, the nearest to the hint
   where a joint turns more than once (:meth:`toolkit.Robot.wrap_into_limits`);
4. verified by the robot's own forward model (its CasADi ``fk``): position within
   ``reached_tol``, every rotation entry within ``rotation_tol``;
5. kept once when an earlier branch gave the same solution (to SAME_TOL).

The function (:func:`pose_ik_function`) is compiled like the solvers' (:func:`toolkit.cache.
compile_function`: interpreted until its C code is ready). Its answers are the numpy family's
with :meth:`Robot.ik`'s checks, to round-off (1e-12; the tests hold them to it).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol

import casadi as ca
import numpy as np

from . import screws_sx as sx
from .screws import ChainGeometry

TWO_PI = 2 * math.pi
TURN_TIE = 1e-9
"""Half-turn ties [turns] go to the lower turn: an angle half a turn from the hint (the flipped
wrist of a hint that is itself a solution) rounds alike whatever the round-off of either path."""
SAME_TOL = 1e-9
"""Two solutions with every joint this close [rad or m] are one (as :meth:`toolkit.Robot.ik`)."""
JointRange = tuple[bool, float, float, float, float]
"""(revolute, lower, upper, lower − snap, upper + snap) of a joint [rad or m]."""


class SymbolicFamily(Protocol):
    """A family of the pose with its branches as CasADi SX (:class:`.spherical_wrist.
    SphericalWrist`, :class:`.parallel_axes.ParallelAxes`)."""

    geometry: ChainGeometry

    def symbolic_candidates(self, G: ca.SX, hint: ca.SX) -> list[tuple[list, ca.SX]]: ...


def wrap(q: list, hint: ca.SX, nearest: ca.SX, ranges: Sequence[JointRange]) -> tuple[list, ca.SX]:
    """q wrapped by 2π into the limits (the turn nearest ``hint`` where ``nearest`` is 1 and a
    joint spans more than a turn) and snapped onto them, and whether it is inside: the
    arithmetic of :meth:`toolkit.Robot.wrap_into_limits`."""
    out, inside = [], ca.SX(1)
    for k, (revolute, lower, upper, low, high) in enumerate(ranges):
        x = q[k]
        if revolute:
            x = x + TWO_PI * ca.ceil((low - x) / TWO_PI)
            nearest_turn = ca.floor((hint[k] - x) / TWO_PI + (0.5 - TURN_TIE))  # ties: the lower
            turns = ca.fmin(ca.fmax(nearest_turn, 0.0), ca.floor((high - x) / TWO_PI))
            x = ca.if_else(ca.logic_and(nearest, x + TWO_PI <= high), x + TWO_PI * turns, x)
        inside = ca.logic_and(inside, ca.logic_and(x >= low, x <= high))
        out.append(ca.fmin(ca.fmax(x, lower), upper))
    return out, inside


def first(Q: list, ok: list, same: float = SAME_TOL) -> list:
    """``ok`` without the columns met before: column k is dropped when an earlier column kept has
    every joint within ``same`` of it (a solution on a boundary, given by two branches)."""
    kept: list[ca.SX] = []
    for k in range(len(Q)):
        again = ca.SX(0)
        for j in range(k):
            close = ca.mmax(ca.fabs(Q[k] - Q[j])) <= same
            again = ca.logic_or(again, ca.logic_and(kept[j], close))
        kept.append(ca.logic_and(ok[k], ca.logic_not(again)))
    return kept


def pose_ik_function(
    family: SymbolicFamily,
    fk: ca.Function,
    ranges: Sequence[JointRange],
    reached_tol: float,
    rotation_tol: float,
    name: str = "pose_ik",
) -> ca.Function:
    """(T (4 × 4), hint (n), nearest (1)) → (Q_raw (n × 8), ok_raw (8), Q (n × 8), ok (8)).

    Column k is the family's k-th candidate for the world ← tool pose T: ``Q_raw`` polished
    (limits not applied) where ``ok_raw`` (the branch exists, finite); ``Q`` wrapped into the
    limits where ``ok`` (also inside, verified by ``fk`` of the wrapped q, and not met in an
    earlier column: :func:`first`). ``hint`` fills
    the joints a singular pose leaves free; with ``nearest`` 1 it also picks the turn of a
    joint that spans more than one (as ``Robot.ik``'s ``q_hint``).
    """
    geometry = family.geometry
    n = geometry.dof
    T, hint, nearest = ca.SX.sym("T", 4, 4), ca.SX.sym("hint", n), ca.SX.sym("nearest")
    G = ca.mtimes(T, ca.SX(ca.DM(np.linalg.inv(geometry.home))))
    raw, raw_ok, wrapped, wrapped_ok = [], [], [], []
    for q, ok in family.symbolic_candidates(G, hint):
        ok = ca.logic_and(ok, sx.finite(q))
        q = sx.polish(geometry, G, q, ok)
        inside_q, inside = wrap(q, hint, nearest, ranges)
        reached = fk(ca.vertcat(*inside_q))
        gap = ca.sqrt(ca.sumsqr(reached[:3, 3] - T[:3, 3]))
        turn = ca.mmax(ca.fabs(reached[:3, :3] - T[:3, :3]))
        good = ca.logic_and(ok, ca.logic_and(inside, ca.logic_and(gap <= reached_tol, turn <= rotation_tol)))
        raw.append(ca.vertcat(*q))
        raw_ok.append(ok)
        wrapped.append(ca.vertcat(*inside_q))
        wrapped_ok.append(good)
    outputs = [
        ca.horzcat(*raw),
        ca.vertcat(*raw_ok),
        ca.horzcat(*wrapped),
        ca.vertcat(*first(wrapped, wrapped_ok)),
    ]
    return ca.Function(
        name,
        [T, hint, nearest],
        [ca.densify(x) for x in outputs],
        ["T", "hint", "nearest"],
        ["Q_raw", "ok_raw", "Q", "ok"],
    )
