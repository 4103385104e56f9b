"""The nearest-force QP solved from Python: by a named backend (ProxSuite's answer polished on its
active set), and the slack form for when gravity alone breaks a row."""

from __future__ import annotations

import math

import numpy as np

from ..errors import SolverError
from ..qp.solvers import FALLBACK
from .compiled import Workspace
from .rows import EffortRows

SLACK_PENALTY = 1e6
"""ρ [N per N·m]: above any multiplier of the effort limits, so the slack is exact."""
_EPS = float(np.finfo(float).eps)


def nearest_python(
    ws: Workspace, rows: EffortRows, J: np.ndarray, g: np.ndarray, F: np.ndarray, w: np.ndarray, solver: str
) -> np.ndarray:
    """The nearest-force QP by a Python-side solver. Its cost is divided by
    ``max(1, ‖F‖/force_scale)`` so that the multipliers, and with them the stopping test, stay
    of the order of the feasible set's forces however far F is; ProxSuite's answer is polished
    on its active set. Where ProxSuite fails (rare, at singular configurations, reported by its
    status), the exact enumeration answers instead."""
    force_scale = float(rows.limit.max()) / max(float(np.linalg.norm(J)), 1e-300)  # ‖J‖_F ≥ ‖J‖₂
    c = 1.0 / max(1.0, float(np.linalg.norm(F)) / force_scale)
    C = rows.R @ J.T
    Rg = rows.R @ g
    qp = ws.qp("nearest", 3, rows.k, solver)
    inf = np.full(3, np.inf)
    try:
        x = qp.solve(np.diag(c * w), -c * w * F, C, rows.lower - Rg, rows.upper - Rg, -inf, inf)
    except SolverError:
        if solver != "proxqp":
            raise
        return ws.nearest(J, g, F, w, rows)
    if solver != "proxqp":
        return x
    return polish(C, rows.lower - Rg, rows.upper - Rg, F, w, x, qp.multipliers)


def nearest_with_slack(
    ws: Workspace, rows: EffortRows, J: np.ndarray, g: np.ndarray, F: np.ndarray, w: np.ndarray
) -> tuple[np.ndarray, float]:
    """When gravity alone breaks a row: the nearest compromise (DAQP, a slack per row at the
    exact penalty) and its largest slack."""
    k, m = rows.k, 3 + rows.k
    C = rows.R @ J.T
    Rg = rows.R @ g
    H = np.zeros((m, m))
    H[:3, :3] = np.diag(w)
    H[3:, 3:] = 1e-6 * np.eye(k)  # strictly convex (DAQP needs it well scaled); the cost is ρ s
    grad = np.r_[-w * F, np.full(k, SLACK_PENALTY)]
    A = np.block([[C, np.eye(k)], [C, -np.eye(k)]])
    lower_A = np.r_[rows.lower - Rg, np.full(k, -np.inf)]
    upper_A = np.r_[np.full(k, np.inf), rows.upper - Rg]
    lower = np.r_[np.full(3, -np.inf), np.zeros(k)]
    x = ws.qp("slack", m, 2 * k, FALLBACK).solve(H, grad, A, lower_A, upper_A, lower, np.full(m, np.inf))
    return x[:3].copy(), float(np.max(x[3:]))


def polish(
    C: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    F: np.ndarray,
    w: np.ndarray,
    x: np.ndarray,
    z: np.ndarray,
) -> np.ndarray:
    """The exact optimum on ProxSuite's active set (ProxSuite's own is 1e-7-accurate):
    ``F* = F − W⁻¹A (Aᵀ W⁻¹ A)⁻¹ (Aᵀ F − b)`` with A the active rows of C (as columns).

    Of F* and ProxSuite's answer, the one within the rows (to the round-off of ``C F`` from a
    far F) and nearer F is kept, as in
    :func:`toolkit.qp.enumeration.enumerated_projection_qp` (no test of the multipliers'
    signs, whose round-off grows with ‖F‖); when ProxSuite's is a little outside them (its
    tolerance), F* is kept if it is as near to within 1e-6 (1 + ‖x‖∞) — a wrong active set
    (a multiplier of round-off size taken as active) puts F* far off, and is refused."""
    active = np.flatnonzero(np.abs(z) > 1e-12 * max(1.0, float(np.abs(z).max())))
    if active.size == 0 or active.size > 3:
        return x
    A = C[active].T
    b = np.where(z[active] > 0, upper[active], lower[active])
    WA = A / w[:, None]
    try:
        lam = np.linalg.solve(A.T @ WA, A.T @ F - b)
    except np.linalg.LinAlgError:
        return x
    force = F - WA @ lam
    bound = np.maximum(
        np.abs(np.where(np.isfinite(lower), lower, 0)), np.abs(np.where(np.isfinite(upper), upper, 0))
    )
    reach = float(np.abs(F).max() + np.abs(force).max() + np.abs(x).max())
    slack = 1e-12 * bound + 64 * _EPS * np.linalg.norm(C, axis=1) * reach  # C F* from a far F

    def within(y: np.ndarray) -> bool:
        r = C @ y
        return bool(np.all((r >= lower - slack) & (r <= upper + slack)))

    if not within(force):
        return x
    distance = lambda y: math.sqrt(float((w * (y - F)) @ (y - F)))  # noqa: E731
    if within(x):
        return force if distance(force) <= distance(x) else x
    # ProxSuite's answer is a little outside (its tolerance): F* must be as near, to that tolerance
    return force if distance(force) <= distance(x) + 1e-6 * (1.0 + float(np.abs(x).max())) else x
