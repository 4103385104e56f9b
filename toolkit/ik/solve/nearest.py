"""``solve_ik(..., redundancy="nearest")``: of a redundant arm's answers, the one nearest q0.

A 7-joint arm reaching a pose (or a 6-joint one reaching a point) has a family of answers.
By default :func:`toolkit.solve_ik` returns the first one its damped steps reach from q0:
near q0, but not the nearest. :func:`nearest_answer` goes on from that answer to the nearest
one, locally: it solves

    minimise ½ ‖q − q_ref‖²  subject to  e(q) = 0  and  lower ≤ q ≤ upper

by a walk along the answers: each step is the one nearest ``q_ref − q`` that keeps the
linearised task, ``J Δ = 0``, within the joint limits (solved exactly by DAQP), scaled to at
most a trust length; Gauss–Newton steps take it back onto the answers, and it is kept only if it
came nearer (else the length is halved). e is the task error: the tool point's offset [m] for
a point, that and the rotation error ``log(R R*ᵀ)`` [rad, world] for a pose, with the tool's
world-aligned Jacobian. The walk ends when the step vanishes: then ``q − q_ref`` is normal to
the answers there, up to the limits that hold (the KKT conditions).
The answer is kept only if it still meets the call's tolerances and is nearer than the
first; otherwise the first stands.
"""

from __future__ import annotations

import math

import daqp
import numpy as np

from ...robot import Robot

STEPS = 200
"""Most steps along the answers."""
PROJECTION_STEPS = 8
"""Most Gauss–Newton steps back onto the answers after one along them."""
TRUST = 0.2
"""Largest move of one joint in one step [rad or m]."""
STEP_TOL = 1e-9
"""A step shorter than this [rad or m] ends the walk."""
_EQUALITY = 5
"""DAQP's sense flag of a row held as an equality (active and immutable)."""


def task_error(robot: Robot, q: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The task error at q and its Jacobian: a point target (3,) [m] gives ``p(q) − p*`` with
    the position Jacobian; a pose (4 × 4) adds ``log(R R*ᵀ)`` [rad, world], with the tool's
    world-aligned Jacobian (6, dof)."""
    if target.shape == (3,):
        return robot.position(q) - target, robot.jacobian(q)
    T = robot.fk(q)
    rotation = rotation_vector(T[:3, :3] @ target[:3, :3].T)
    return np.concatenate([T[:3, 3] - target[:3, 3], rotation]), robot.jacobian_pose(q)


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """log(R) as a rotation vector [rad]: the axis times the angle θ = atan2(sin θ, cos θ), from
    the skew part (sin θ · axis) and the trace (exact for θ < π; the walk's errors are small)."""
    skew = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    sine = float(np.linalg.norm(skew))
    if sine == 0.0:
        return skew
    return skew * (math.atan2(sine, 0.5 * (np.trace(R) - 1.0)) / sine)


def _least_step(robot: Robot, q: np.ndarray, toward: np.ndarray, e: np.ndarray, J: np.ndarray):
    """Δ nearest ``toward`` with ``J Δ = −e`` and q + Δ within the limits (DAQP), or None."""
    n = len(q)
    sense = np.zeros(n + len(e), dtype=np.int32)
    sense[n:] = _EQUALITY
    delta, _, flag, _ = daqp.solve(
        np.eye(n),
        -toward,
        np.ascontiguousarray(J),
        np.concatenate([robot.upper - q, -e]),
        np.concatenate([robot.lower - q, -e]),
        sense,
    )
    if flag < 1 or not np.all(np.isfinite(delta)):
        return None
    return np.asarray(delta, dtype=float)


def _within(e: np.ndarray, tolerances: tuple[float, float]) -> bool:
    """Whether a task error meets the tolerances [m, rad]."""
    position, rotation = tolerances
    return float(np.linalg.norm(e[:3])) <= position and (
        len(e) == 3 or float(np.linalg.norm(e[3:])) <= rotation
    )


def _onto_answers(robot: Robot, q: np.ndarray, target: np.ndarray, tolerances: tuple[float, float]):
    """q moved back onto the answers (Gauss–Newton, the shortest step each time, within the
    limits) until the error stops falling; None unless it then meets the tolerances."""
    error, e = np.inf, None
    for _ in range(PROJECTION_STEPS):
        e, J = task_error(robot, q, target)
        size = float(np.linalg.norm(e))
        if size >= error or size == 0.0:
            break
        error = size
        delta = _least_step(robot, q, np.zeros(len(q)), e, J)
        if delta is None:
            return None
        q = np.clip(q + delta, robot.lower, robot.upper)
        e = None
    if e is None:
        e, _ = task_error(robot, q, target)
    return q if _within(e, tolerances) else None


def _walk(
    robot: Robot, target: np.ndarray, q: np.ndarray, q_ref: np.ndarray, tolerances: tuple[float, float]
) -> tuple[np.ndarray, int]:
    """The walk of :func:`nearest_answer`: steps along the answers towards ``q_ref`` (the
    nearest step with ``J Δ = 0``, within the limits), each taken back onto them and kept only
    if it comes nearer (else halved)."""
    length, steps = TRUST, 0
    while steps < STEPS and length > STEP_TOL:
        steps += 1
        e, J = task_error(robot, q, target)
        delta = _least_step(robot, q, q_ref - q, np.zeros(len(e)), J)
        if delta is None:
            break
        largest = float(np.abs(delta).max())
        if largest <= STEP_TOL:
            break  # q − q_ref is normal to the answers, or pressed on a limit: the KKT point
        moved = _onto_answers(robot, q + delta * min(1.0, length / largest), target, tolerances)
        if moved is not None and np.linalg.norm(moved - q_ref) < np.linalg.norm(q - q_ref):
            q, length = moved, min(2 * length, TRUST)
        else:
            length /= 2
    return q, steps


def nearest_answer(
    robot: Robot, target: np.ndarray, q: np.ndarray, q_ref: np.ndarray, tol: float, tol_rotation: float
) -> tuple[np.ndarray, np.ndarray, int] | None:
    """From an answer q of ``target`` (a point (3,) or a pose (4, 4)), the answer nearest
    ``q_ref`` locally (see the module docstring), its task error (:func:`task_error`) and the
    steps it took; None when it is not found nearer within the tolerances [m, rad] (then q
    stands)."""
    tolerances = (tol, tol_rotation)
    found, steps = _walk(robot, target, q, q_ref, tolerances)
    error = task_error(robot, found, target)[0]
    if not _within(error, tolerances):
        return None
    if float(np.linalg.norm(found - q_ref)) >= float(np.linalg.norm(q - q_ref)):
        return None
    return found, error, steps
