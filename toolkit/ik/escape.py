"""Leaving an exact singularity of a position task along its null motion.

At an exact singularity the position error along the lost direction has no gradient, and a
damped step stalls there. At q with σ_min ≤ ``sigma_ratio`` · σ_max, let u be the lost
direction and n a null motion. Along n the point moves to second order only:
p(q + s n) ≈ p + ½ s² c, c = ∂²p/∂s². If the error e = target − p is mostly along u
(|uᵀe| ≥ ``lost_share`` ‖e‖) and uᵀe · uᵀc > 0, moving by |s| = √(2 uᵀe / uᵀc) along ±n
removes it; the sign is the one with room enough in the joint limits (the larger room if
neither).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..robot import Robot


def escape_motion(
    robot: Robot,
    q: np.ndarray,
    target: np.ndarray,
    sigma_ratio: float = 1e-3,
    lost_share: float = 0.5,
    position: Callable[[np.ndarray], np.ndarray] | None = None,
    jacobian: Callable[[np.ndarray], np.ndarray] | None = None,
) -> tuple[np.ndarray, float] | None:
    """The null motion that leaves a singularity towards ``target``, or None.

    Args:
        robot: The arm (its joint limits bound the motion).
        q: Joint values.
        target: The point the task wants [m, world].
        sigma_ratio: σ_min/σ_max at or below which q counts as singular.
        lost_share: Share of the error that must lie along the lost direction.
        position: p(q) of the task's point (default: the tool point).
        jacobian: Its 3 × dof Jacobian (default: the tool's).

    Returns:
        (unit null motion n with its sign, the needed |s|) or None when no escape applies.
    """
    position = position or robot.position
    jacobian = jacobian or robot.jacobian
    J = jacobian(q)
    if _clearly_regular(J, sigma_ratio):
        return None
    p = position(q)
    U, sigma, Vt = np.linalg.svd(J)
    if sigma[-1] > sigma_ratio * sigma[0]:
        return None
    u = U[:, len(sigma) - 1]
    error = target - p
    along = float(u @ error)
    if abs(along) < lost_share * np.linalg.norm(error) or abs(along) < 1e-15:
        return None
    candidates = Vt[len(sigma) - 1 :]
    best = None
    for n in candidates:
        h = CURVATURE_STEP
        curvature = (position(q + h * n) - 2 * p + position(q - h * n)) / h**2
        uc = float(u @ curvature)
        if along * uc <= 0:
            continue
        needed = np.sqrt(2 * along / uc)
        for sign in (1.0, -1.0):
            d = sign * n
            room = float(_room(robot, q, d))
            score = (room >= needed, room)
            if best is None or score > best[0]:
                best = (score, d, needed)
    if best is None or best[0][1] <= 1e-12:
        return None
    return best[1], best[2]


def escape_motions(
    robot: Robot,
    q: np.ndarray,
    targets: np.ndarray,
    position_rows: Callable[[np.ndarray], np.ndarray],
    jacobians: np.ndarray,
    sigma_ratio: float = 1e-3,
    lost_share: float = 0.5,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`escape_motion` for many rows at once (the same steps on arrays; the same answers
    up to round-off, where the task point is the same function).

    Args:
        robot: The arm.
        q: Joint values (k, dof).
        targets: The points the task wants (k, 3) [m, world].
        position_rows: The task point at each row of a (m, dof) array, (m, 3) [m, world].
        jacobians: The task point's Jacobians at q (k, 3, dof).
        sigma_ratio, lost_share: As :func:`escape_motion`.

    Returns:
        ``(directions (k, dof), needed (k,), found (k,))``: where ``found``, the unit null
        motion with its sign and the needed |s|; elsewhere no escape applies.
    """
    k, dof = q.shape
    directions, needed, found = np.zeros((k, dof)), np.zeros(k), np.zeros(k, bool)
    rows = np.flatnonzero(~clearly_regular(jacobians, sigma_ratio))
    if not len(rows):
        return directions, needed, found
    U, sigma, Vt = np.linalg.svd(jacobians[rows])
    singular = sigma[:, -1] <= sigma_ratio * sigma[:, 0]
    rows, U, Vt = rows[singular], U[singular], Vt[singular]
    m = sigma.shape[1]
    u = U[:, :, m - 1]
    here = q[rows]
    p = position_rows(here)
    error = targets[rows] - p
    along = np.einsum("ki,ki->k", u, error)
    lost = (np.abs(along) >= lost_share * np.linalg.norm(error, axis=1)) & (np.abs(along) >= 1e-15)
    rows, u, Vt, here, p, along = rows[lost], u[lost], Vt[lost], here[lost], p[lost], along[lost]
    if not len(rows):
        return directions, needed, found
    h = CURVATURE_STEP
    best = np.zeros(len(rows), bool)  # a candidate found yet
    best_fits, best_room = np.zeros(len(rows), bool), np.full(len(rows), -np.inf)
    best_d, best_needed = np.zeros((len(rows), dof)), np.zeros(len(rows))
    for c in range(m - 1, Vt.shape[1]):  # the null motions
        n = Vt[:, c, :]
        curvature = (position_rows(here + h * n) - 2 * p + position_rows(here - h * n)) / h**2
        uc = np.einsum("ki,ki->k", u, curvature)
        valid = along * uc > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            need = np.sqrt(2 * along / uc)
        for sign in (1.0, -1.0):
            d = sign * n
            room = _room(robot, here, d)
            fits = room >= need
            better = valid & (~best | (fits & ~best_fits) | ((fits == best_fits) & (room > best_room)))
            best |= better
            best_fits[better], best_room[better] = fits[better], room[better]
            best_d[better], best_needed[better] = d[better], need[better]
    ok = best & (best_room > 1e-12)
    directions[rows[ok]], needed[rows[ok]], found[rows[ok]] = best_d[ok], best_needed[ok], True
    return directions, needed, found


CURVATURE_STEP = 1e-4
"""The step s of the central difference that gives the curvature ∂²p/∂s² along a null motion."""


def _room(robot: Robot, q: np.ndarray, d: np.ndarray):
    """How far q may move along d within the joint limits (q, d: (dof,) or (k, dof)): the s at
    which the first joint reaches its limit (inf if none moves), per row."""
    with np.errstate(divide="ignore", invalid="ignore"):
        up = np.where(d > 1e-12, (robot.upper - q) / d, np.inf)
        down = np.where(d < -1e-12, (robot.lower - q) / d, np.inf)
    return np.minimum(up, down).min(axis=-1)


def _clearly_regular(J: np.ndarray, sigma_ratio: float) -> bool:
    """Whether σ_min/σ_max of the 3 × n J is surely above ``sigma_ratio`` (no SVD): see
    :func:`clearly_regular`. False when unsure (then the SVD decides)."""
    if J.shape[0] != 3:
        return False
    g = (J @ J.T).tolist()
    trace = g[0][0] + g[1][1] + g[2][2]
    det = (
        g[0][0] * (g[1][1] * g[2][2] - g[1][2] * g[2][1])
        - g[0][1] * (g[1][0] * g[2][2] - g[1][2] * g[2][0])
        + g[0][2] * (g[1][0] * g[2][1] - g[1][1] * g[2][0])
    )
    return trace > 0 and 4 * det > REGULAR_MARGIN * sigma_ratio**2 * trace**3


REGULAR_MARGIN = 2.0
"""Factor over the bound of :func:`clearly_regular`: round-off in det G never passes a
singular J as regular, and the SVD agrees with every J the bound passes."""


def clearly_regular(J: np.ndarray, sigma_ratio: float = 1e-3) -> np.ndarray:
    """For a stack of 3 × n Jacobians (k, 3, n): whether each one's σ_min/σ_max is surely above
    ``sigma_ratio``, from its Gram matrix G = J Jᵀ: λ_max ≤ tr G and λ_mid λ_max ≤ (tr G / 2)²,
    so λ_min/λ_max ≥ 4 det G / (tr G)³ (σ² = λ). Where it says so, :func:`escape_motion`
    returns None (no escape applies)."""
    G = np.einsum("kij,klj->kil", J, J)
    trace = np.trace(G, axis1=1, axis2=2)
    det = np.linalg.det(G)
    return (trace > 0) & (4 * det > REGULAR_MARGIN * sigma_ratio**2 * trace**3)
