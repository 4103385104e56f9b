"""The closed-form IK of many tool points or poses at once, and ``solve_ik``'s closed-form
restart decision for many stalled targets.

:meth:`toolkit.Robot.ik` and :func:`toolkit.ik.solve.closed_form_restart` work one target at a
time in plain floats. Here the same steps run on arrays: for a family of the tool point, its
candidates (its ``solve_rows`` when it has one, else its ``solve`` target by target), wrapped
into the limits (:meth:`Robot.wrap_into_limits_rows`), checked by the forward model to 1e-9 m
(the compiled map) and against the joint constraints, coincident ones kept once; for a family of
the pose, ``Robot.ik``'s own compiled function (:attr:`Robot.pose_ik_function`) mapped over the
poses, then the joint constraints. Then the one holding every constraint nearest to the start.
The answers are those of one target at a time, up to the round-off of numpy's array functions
against Python's ``math``.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np

from ..cache import CompiledFunction
from ..ik.limits import Constraint
from ..ik.qp import CONSTRAINT_TOL
from ..robot import LIMIT_SNAP, Robot
from .chunks import mapped
from .kinematics import evaluate_rows

REACHED_TOL = 1e-9
"""Largest distance from the target of a solution's tool point [m] (as :meth:`Robot.ik`)."""
SAME_TOL = 1e-9
"""Largest joint difference of two solutions counted as one [rad or m] (as :meth:`Robot.ik`)."""


def closed_form_rows(
    robot: Robot, points: np.ndarray, hints: np.ndarray, compiled: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Every closed-form solution within the limits of each tool point.

    Args:
        robot: An arm with a closed form (``robot.closed_form``).
        points: Tool points (N, 3) [m, world].
        hints: (N, dof) values for free joints, as ``Robot.ik``'s ``q_hint``.
        compiled: Use the compiled forward model.

    Returns:
        ``(Q, ok)``: candidates (N, K, dof) and whether each is a solution (N, K); row i's
        solutions are ``robot.ik(points[i], q_hint=hints[i])``'s (each once).
    """
    if robot.closed_form_target == "pose":
        return pose_rows(robot, points, hints, compiled)
    family, params = robot.closed_form, robot.description.params
    assert family is not None, "closed_form_rows needs a robot with a closed form"
    n = len(points)
    solve_rows = getattr(family, "solve_rows", None)
    with np.errstate(all="ignore"):  # an overflowing candidate is dropped below, not warned of
        if solve_rows is not None:
            Q, ok = solve_rows(params, points, hints)
        else:  # target by target
            Q, ok = _padded([family.solve(params, points[i], hints[i]) for i in range(n)], robot.dof)
    Q, inside = robot.wrap_into_limits_rows(Q)
    ok &= inside
    rows, cols = np.nonzero(ok)
    if len(rows):
        (reached,) = evaluate_rows(robot, ("position",), Q[rows, cols], compiled)
        good = np.linalg.norm(reached.reshape(-1, 3) - points[rows], axis=1) <= REACHED_TOL
        for constraint in robot.joint_constraints:
            good &= constraint.violations(robot, Q[rows, cols]) <= LIMIT_SNAP
        ok[rows[~good], cols[~good]] = False
    for k in range(1, Q.shape[1]):  # a solution met again (on a boundary) counts once
        for j in range(k):
            same = ok[:, j] & (np.abs(Q[:, k] - Q[:, j]).max(axis=1) <= SAME_TOL)
            ok[:, k] &= ~same
    return Q, ok


POSE_CHUNKS = (128, 8)
"""Poses per compiled call of the mapped pose IK: full chunks of the first size, the rest in the
second."""


def pose_rows(
    robot: Robot, poses: np.ndarray, hints: np.ndarray, compiled: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`Robot.ik` of many poses (N, 4, 4) with hints (N, dof): candidates (N, 8, dof) and
    whether each is a solution (N, 8), row i's solutions ``robot.ik(poses[i], q_hint=hints[i])``."""
    n = len(poses)
    Q, ok = np.zeros((n, 8, robot.dof)), np.zeros((n, 8), bool)

    def interpreted() -> ca.Function:
        source = robot.pose_ik_function.source
        return source.interpreted if isinstance(source, CompiledFunction) else source

    big, small = (mapped(robot, ("pose_ik",), interpreted, c, compiled) for c in POSE_CHUNKS)
    cut = n - n % big.chunk
    spans = [(a, big) for a in range(0, cut, big.chunk)] + [(a, small) for a in range(cut, n, small.chunk)]
    for a, f in spans:
        b = min(a + f.chunk, n)
        _, _, found, good = f(poses[a:b], hints[a:b], np.ones((b - a, 1)))
        Q[a:b], ok[a:b] = np.swapaxes(found, 1, 2), good > 0
    rows, cols = np.nonzero(ok)
    good = np.ones(len(rows), bool)
    for constraint in robot.joint_constraints:
        good &= constraint.violations(robot, Q[rows, cols]) <= LIMIT_SNAP
    ok[rows[~good], cols[~good]] = False
    return Q, ok


def _padded(found: list[list[np.ndarray]], dof: int) -> tuple[np.ndarray, np.ndarray]:
    """Lists of candidates as (N, K, dof) (NaN where a row has fewer) and their mask (N, K)."""
    k = max([len(f) for f in found] + [1])
    Q, ok = np.full((len(found), k, dof), np.nan), np.zeros((len(found), k), bool)
    for i, f in enumerate(found):
        if f:
            Q[i, : len(f)], ok[i, : len(f)] = f, True
    return Q, ok


def closed_form_restarts(
    robot: Robot,
    targets: np.ndarray,
    starts: np.ndarray,
    constraints: Sequence[Constraint],
    compiled: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`toolkit.ik.solve.closed_form_restart` for many targets: the closed-form solution
    holding every constraint that lies nearest to each start.

    Returns:
        ``(q, found)``: (N, dof) and (N,); q is meaningless where ``found`` is False.
    """
    Q, ok = closed_form_rows(robot, targets, starts, compiled)
    rows, cols = np.nonzero(ok)
    if len(rows):
        good = np.ones(len(rows), bool)
        for constraint in constraints:
            good &= constraint.violations(robot, Q[rows, cols]) <= CONSTRAINT_TOL
        ok[rows[~good], cols[~good]] = False
    distance = np.linalg.norm(Q - starts[:, None, :], axis=2)
    distance[~ok] = np.inf
    best = np.argmin(distance, axis=1)
    return Q[np.arange(len(Q)), best], np.asarray(ok.any(axis=1))
