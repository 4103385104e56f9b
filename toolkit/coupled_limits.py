"""Whether a robot file's coupled joint limits leave any configuration within its joint limits.

A ``joint_constraints`` row is ``lower ≤ c · q ≤ upper``; the joint limits are the box
``l ≤ q ≤ u``. Over the box, ``c · q`` takes exactly the values of the interval
``[Σ min(c_j l_j, c_j u_j), Σ max(c_j l_j, c_j u_j)]``: a row whose bounds miss that interval
admits no configuration (an exact test, per row). Rows that share no joint are independent
(the box is a product), so the per-row test is then the whole answer. Rows that share joints
may each pass and still exclude each other (``θ1 + θ2 ≥ 2.5`` and ``θ1 − θ2 ≥ 0.5`` need
``θ1 ≥ 1.5``): for them the point of the box and rows nearest the middle of the box is found
by a strictly convex QP (DAQP, an exact active-set method, a dependency of the toolkit;
scipy's LP is not one), the rows loosened by :data:`FEASIBILITY_TOL` so that only a clear
conflict is refused, and a point the solver returns is checked against the rows itself.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

FEASIBILITY_TOL = 1e-9
"""Relative slack on the rows' bounds before a set of rows is called infeasible."""


def row_range(coefficients: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> tuple[float, float]:
    """The exact range of ``coefficients · q`` over the box ``lower ≤ q ≤ upper``."""
    a, b = coefficients * lower, coefficients * upper
    return float(np.minimum(a, b).sum()), float(np.maximum(a, b).sum())


def _slack(*values: float) -> float:
    finite = [abs(v) for v in values if np.isfinite(v)]
    return FEASIBILITY_TOL * (1.0 + max(finite, default=0.0))


def conflict(
    rows: Sequence[tuple[np.ndarray, float, float]], lower: np.ndarray, upper: np.ndarray
) -> tuple[list[int], str] | None:
    """The rows that no configuration of the box satisfies, and why; None when some does.

    Args:
        rows: ``(coefficients, lower, upper)`` of each row (bounds may be ±inf).
        lower, upper: The joint limits (finite).

    Returns:
        ``([i], reason)`` for a row infeasible on its own, ``(indices, reason)`` for rows that
        exclude each other, or None.
    """
    for i, (c, lo, hi) in enumerate(rows):
        low, high = row_range(c, lower, upper)
        tol = _slack(lo, hi, low, high)
        if high < lo - tol or low > hi + tol:
            return [i], f"over them it ranges over [{low:.6g}, {high:.6g}], outside [{lo:g}, {hi:g}]"
    coupled = _coupled(rows)
    if len(coupled) < 2:
        return None
    if _nearest_point(rows, coupled, lower, upper) is None:
        return coupled, "together (each alone can be met)"
    return None


def _coupled(rows: Sequence[tuple[np.ndarray, float, float]]) -> list[int]:
    """The rows that share a joint with another row."""
    support = [set(np.flatnonzero(c).tolist()) for c, _, _ in rows]
    return [i for i, s in enumerate(support) if any(s & t for k, t in enumerate(support) if k != i)]


def _nearest_point(
    rows: Sequence[tuple[np.ndarray, float, float]], which: list[int], lower: np.ndarray, upper: np.ndarray
) -> np.ndarray | None:
    """The configuration of the box and the rows ``which`` (loosened) nearest the box's middle."""
    import qpsolvers  # noqa: PLC0415 - here, to keep `import toolkit` light: most robot files have no coupled rows

    n = lower.shape[0]
    G, h = [], []
    for i in which:
        c, lo, hi = rows[i]
        tol = _slack(lo, hi)
        if np.isfinite(hi):
            G.append(c)
            h.append(hi + tol)
        if np.isfinite(lo):
            G.append(-c)
            h.append(-lo + tol)
    middle = (lower + upper) / 2
    if not G:
        return middle
    x = qpsolvers.solve_qp(np.eye(n), -middle, np.array(G), np.array(h), lb=lower, ub=upper, solver="daqp")
    if x is None or not np.all(np.array(G) @ x <= np.array(h) + _slack(*h)):
        return None
    return x
