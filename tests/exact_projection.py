"""An exact reference for the nearest-force QP: the weighted projection onto
``{x ∈ R³ : lo ≤ Aᵀx ≤ hi}`` computed in rational arithmetic (``fractions.Fraction``) from the
float data, by trying every active set and keeping the feasible KKT point nearest x0.

Independent of the toolkit's enumeration (exact arithmetic, exact sign and feasibility tests).
"""

from __future__ import annotations

from fractions import Fraction
from itertools import combinations, product

INF = float("inf")


def _solve(M: list[list[Fraction]], b: list[Fraction]) -> list[Fraction] | None:
    """M⁻¹ b by Gauss–Jordan elimination in exact arithmetic; None if M is singular."""
    n = len(b)
    rows = [row[:] + [b[i]] for i, row in enumerate(M)]
    for c in range(n):
        pivot = next((r for r in range(c, n) if rows[r][c] != 0), None)
        if pivot is None:
            return None
        rows[c], rows[pivot] = rows[pivot], rows[c]
        for r in range(n):
            if r != c and rows[r][c] != 0:
                f = rows[r][c] / rows[c][c]
                rows[r] = [a - f * p for a, p in zip(rows[r], rows[c])]
    return [rows[i][n] / rows[i][i] for i in range(n)]


def project(w, x0, columns, lo, hi) -> list[float]:
    """argmin Σ w_d (x_d − x0_d)² subject to lo_i ≤ columns[i] · x ≤ hi_i (±inf allowed)."""
    W = [Fraction(v) for v in w]
    X0 = [Fraction(v) for v in x0]
    cols = [[Fraction(v) for v in col] for col in columns]

    def feasible(x: list[Fraction]) -> bool:
        for i, col in enumerate(cols):
            t = sum(a * b for a, b in zip(col, x))
            if (lo[i] != -INF and t < Fraction(lo[i])) or (hi[i] != INF and t > Fraction(hi[i])):
                return False
        return True

    best = None
    for size in range(0, 4):
        for rows in combinations(range(len(cols)), size):
            for signs in product((1, -1), repeat=size):
                bounds = [hi[r] if s > 0 else lo[r] for r, s in zip(rows, signs)]
                if any(v in (INF, -INF) for v in bounds):
                    continue
                active = [cols[r] for r in rows]
                M = [[sum(a[d] * c[d] / W[d] for d in range(3)) for c in active] for a in active]
                rhs = [sum(a[d] * X0[d] for d in range(3)) - Fraction(v) for a, v in zip(active, bounds)]
                lam = _solve(M, rhs) if size else []
                if lam is None or any(m * s < 0 for m, s in zip(lam, signs)):
                    continue
                x = [X0[d] - sum(a[d] * m for a, m in zip(active, lam)) / W[d] for d in range(3)]
                if feasible(x):
                    distance = sum(wd * (a - b) ** 2 for wd, a, b in zip(W, x, X0))
                    if best is None or distance < best[0]:
                        best = (distance, x)
    assert best is not None, "infeasible"
    return [float(v) for v in best[1]]
