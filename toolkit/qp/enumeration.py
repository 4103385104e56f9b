"""Exact QPs for a handful of variables, as straight-line CasADi code.

``min ½ xᵀHx + gᵀx  s.t.  lb ≤ x ≤ ub`` with H positive definite has one solution, and
one active set: each variable free, at its lower bound or at its upper bound. For n ≤ 4
all 3ⁿ active sets (27 for n = 3, 81 for n = 4) can be tried: for each, the free variables
solve ``H_ff x_f = −g_f − H_fa x_a``, and the KKT conditions are measured (free variables
within their bounds, gradient ``Hx + g`` ≥ 0 at lower bounds and ≤ 0 at upper ones). The
set that violates them least is the solution, exactly (to round-off): no iterations, no
tolerances, no branches, so the whole differential-IK step compiles to a few microseconds
of C. Larger problems use CasADi's active-set ``qrqp`` instead (:mod:`toolkit.ik.qp`).
"""

from __future__ import annotations

from itertools import combinations, product
from math import comb
from typing import Any

import casadi as ca

from ..aliases import Expr

MAX_ENUMERATED = 4
_EPS = 2.220446049250313e-16
"""Machine epsilon of float64."""


def _keep_best(best: tuple[Expr, Expr] | None, x: Expr, score: Expr):
    """(x, score) of the candidate with the smaller KKT violation, as a branch-free expression.
    A candidate with a NaN or an infinity in x (a singular system) scores +inf: it never wins
    (CasADi's fmax ignores NaN, so its score alone would not say so)."""
    score = ca.if_else(ca.fabs(ca.sum1(x)) < ca.inf, score, ca.inf)
    if best is None:
        return x, score
    better = score < best[1]
    return ca.if_else(better, x, best[0]), ca.if_else(better, score, best[1])


def _solve_candidate(H: Expr, g: Expr, lb: Expr, ub: Expr, pattern: tuple[int, ...]):
    n = len(pattern)
    free = [i for i, s in enumerate(pattern) if s == 0]
    x: list[Any] = [None] * n  # each entry an expression once the loops below ran
    for i, s in enumerate(pattern):
        if s < 0:
            x[i] = lb[i]
        elif s > 0:
            x[i] = ub[i]
    if free:
        bound = [i for i in range(n) if pattern[i] != 0]
        Hff = ca.vertcat(*[ca.horzcat(*[H[i, j] for j in free]) for i in free])
        rhs = ca.vertcat(*[-g[i] - sum((H[i, j] * x[j] for j in bound), 0) for i in free])
        xf = ca.solve(Hff, rhs)
        for k, i in enumerate(free):
            x[i] = xf[k]
    return x


def enumerated_box_qp(H: Expr, g: Expr, lb: Expr, ub: Expr):
    """The exact solution of the box QP (SX or MX arguments, n ≤ 4), see the module docstring."""
    n = H.shape[0]
    if n > MAX_ENUMERATED:
        raise ValueError(f"enumeration is for n ≤ {MAX_ENUMERATED}, got {n}")
    scale = 1.0 / ca.fmax(ca.trace(H), 1e-300)
    best = None
    for pattern in product((0, -1, 1), repeat=n):
        x = _solve_candidate(H, g, lb, ub, pattern)
        xv = ca.vertcat(*x)
        grad = H @ xv + g
        terms = []
        for i, s in enumerate(pattern):
            if s == 0:
                terms += [lb[i] - x[i], x[i] - ub[i]]
            elif s < 0:
                terms.append(-grad[i] * scale)
            else:
                terms.append(grad[i] * scale)
        best = _keep_best(best, xv, ca.mmax(ca.vertcat(*terms, 0)))
    assert best is not None  # 3ⁿ ≥ 1 candidates
    return best[0]


def enumerated_qp_size(n: int, k: int) -> int:
    """How many active sets :func:`enumerated_qp` tries for n variables and k rows."""

    return sum(
        comb(n, f) * 2 ** (n - f) * sum(comb(k, s) * 2**s for s in range(min(f, k) + 1)) for f in range(n + 1)
    )


def enumerated_qp(
    H: Expr,
    g: Expr,
    lb: Expr,
    ub: Expr,
    C: Expr,
    lo: Expr,
    hi: Expr,
    eps: float = 1e-12,
    min_rows: int = 0,
    free_only: bool = False,
):
    """The exact solution of ``min ½ xᵀHx + gᵀx  s.t.  lb ≤ x ≤ ub,  lo ≤ C x ≤ hi`` (SX or MX
    arguments; H positive definite, n ≤ 4 variables, a few rows), and its KKT measure.

    Every active set is tried: each variable free, at its lower or its upper bound, and as many
    rows as there are free variables, each at its lower or upper bound. For each, the free
    variables solve the equality-constrained QP by its Schur complement, ``x_f = −H_ff⁻¹ (r +
    C_Sᵀ μ)`` with ``(C_S H_ff⁻¹ C_Sᵀ) μ = −b_S − C_S H_ff⁻¹ r`` (``eps`` regularises dependent
    rows so that no candidate is NaN); the KKT conditions are measured (primal: free
    variables within their box, inactive rows within their bounds; dual: μ ≥ 0 at an upper
    bound, ≤ 0 at a lower one, and the box multipliers' signs), in units of x. The set that
    violates them least is returned with its measure: ~0 (round-off) when the QP is feasible,
    positive when it is not (then the answer is no solution and the caller must relax).

    ``min_rows=1`` skips the active sets without a row: for a caller that knows the box-only
    solution breaks a row (then some row is active at the solution). ``free_only`` tries only
    the active sets with every variable free (its measure is ~0 when the solution has no
    variable at a bound: a cheap first try).

    Returns:
        (x, measure).
    """
    n, k = H.shape[0], C.shape[0]
    if n > MAX_ENUMERATED:
        raise ValueError(f"enumeration is for n ≤ {MAX_ENUMERATED}, got {n}")
    scale = 1.0 / ca.fmax(ca.trace(H), 1e-300)
    row_norm = [ca.norm_2(C[r, :]) + 1e-300 for r in range(k)]
    qp, best = (H, g, lb, ub, C, lo, hi), None
    for active_set in _active_sets(n, k, min_rows, free_only):
        found = _candidate(qp, eps, active_set)
        if found is None:
            continue
        x, mu = found
        xv = ca.vertcat(*x)
        terms = _kkt_terms(qp, active_set, x, xv, mu, scale, row_norm)
        best = _keep_best(best, xv, ca.mmax(ca.vertcat(*terms, 0)))
    return best


def _active_sets(n: int, k: int, min_rows: int, free_only: bool):
    """Every active set of :func:`enumerated_qp`: (pattern, rows, sides), the pattern one of
    0 (free), −1 (at lb), 1 (at ub) per variable, and as many rows as free variables at most,
    each at its lower (−1) or upper (1) bound."""
    for pattern in [(0,) * n] if free_only else product((0, -1, 1), repeat=n):
        free = pattern.count(0)
        for size in range(min_rows, min(free, k) + 1):
            for rows in combinations(range(k), size):
                for sides in product((-1, 1), repeat=size):
                    yield pattern, rows, sides


def _candidate(qp: tuple, eps: float, active_set: tuple):
    """The stationary point of one active set of the QP ``(H, g, lb, ub, C, lo, hi)``: (x as a
    list of n expressions, the active rows' multipliers μ), or None for rows with no free
    variable to move."""
    H, g, lb, ub, C, lo, hi = qp
    pattern, rows, sides = active_set
    n, size = H.shape[0], len(rows)
    free = [i for i, s in enumerate(pattern) if s == 0]
    bound = [i for i in range(n) if pattern[i] != 0]
    xa = {i: (lb[i] if pattern[i] < 0 else ub[i]) for i in bound}
    x: list = [None] * n
    for i in bound:
        x[i] = xa[i]
    if not free:
        return None if size else (x, [])
    mu = []
    Hff = ca.vertcat(*[ca.horzcat(*[H[i, j] for j in free]) for i in free])
    r = ca.vertcat(*[g[i] + sum((H[i, j] * xa[j] for j in bound), 0) for i in free])
    if size:
        Cs = ca.vertcat(*[ca.horzcat(*[C[row, j] for j in free]) for row in rows])
        b = ca.vertcat(
            *[
                (hi[row] if side > 0 else lo[row]) - sum((C[row, j] * xa[j] for j in bound), 0)
                for row, side in zip(rows, sides)
            ]
        )
        Hinv_r = ca.solve(Hff, r)
        Hinv_Ct = ca.solve(Hff, Cs.T)
        M = Cs @ Hinv_Ct
        # regularised; a row with no free variable (M = 0) gets a huge μ
        reg = eps * ca.trace(M) + 1e-300
        mu_v = ca.solve(M + reg * ca.DM.eye(size), -b - Cs @ Hinv_r)
        xf = -Hinv_r - Hinv_Ct @ mu_v
        mu = [mu_v[j] for j in range(size)]
    else:
        xf = -ca.solve(Hff, r)
    for m, i in enumerate(free):
        x[i] = xf[m]
    return x, mu


def _kkt_terms(
    qp: tuple, active_set: tuple, x: list, xv: Expr, mu: list, scale: Expr, row_norm: list
) -> list:
    """The KKT violations of a candidate, in units of x: free variables outside their box, box
    multipliers of the wrong sign, rows outside their bounds (or off the bound they are active
    at), row multipliers of the wrong sign. Their max is ~0 at the solution."""
    H, g, lb, ub, C, lo, hi = qp
    pattern, rows, sides = active_set
    stationary = H @ xv + g
    for row, m in zip(rows, mu):
        stationary = stationary + C[row, :].T * m
    terms = []
    for i, s in enumerate(pattern):
        if s == 0:
            terms += [lb[i] - x[i], x[i] - ub[i]]
        elif s < 0:
            terms.append(-stationary[i] * scale)
        else:
            terms.append(stationary[i] * scale)
    cx = C @ xv
    active = dict(zip(rows, sides))
    for row in range(C.shape[0]):
        if row in active:
            target = hi[row] if active[row] > 0 else lo[row]
            terms.append(ca.fabs(cx[row] - target) / row_norm[row])
        else:
            terms += [(lo[row] - cx[row]) / row_norm[row], (cx[row] - hi[row]) / row_norm[row]]
    for (row, side), m in zip(active.items(), mu):
        terms.append(-side * m * row_norm[row] * scale)
    return terms


def enumerated_projection_qp(w: Expr, x0: Expr, A: Expr, lower: Expr, upper: Expr, tolerance: float = 1e-10):
    """The exact weighted projection ``min ½ (x − x0)ᵀ diag(w) (x − x0)  s.t.  lower ≤ Aᵀ x ≤ upper``
    for x of size m ≤ 3 (SX or MX arguments; ``A`` is m × k, one column per two-sided row).

    Every active set of at most m rows, each at its upper or its lower bound, gives a candidate
    ``x = x0 − W⁻¹ A_S λ`` with ``(A_Sᵀ W⁻¹ A_S) λ = A_Sᵀ x0 − b_S``. The projection is the
    candidate *within the rows* (to their round-off) *nearest x0*: every candidate within the
    rows is a point of the set, and the projection is one of them. A candidate's own active
    rows hold by construction; only the others are measured. This choice needs no test
    of the multipliers' signs, whose round-off grows with ‖x0‖: for a far x0 (a force of 10⁶ N
    against limits of 0.2 N·m) a sign test picks a wrong face by O(1); distances compare
    reliably, to ``ε ‖x0‖``, the precision of x0 itself. "Within the rows" allows ``tolerance``
    relative to each row's bound, plus the round-off of ``Aᵀx`` (64 ε ‖A_i‖ (‖x0‖ + ‖x‖)).
    Dependent rows (a singular configuration) give a NaN candidate, which is never chosen.
    When no candidate is within the rows (an infeasible problem; the caller should know it
    feasible — here the zero force is, when gravity alone is within the limits), the one
    violating them least is returned.
    """
    m, k = A.shape
    winv = 1 / w
    lo = ca.vertcat(*[lower[i] for i in range(k)])
    hi = ca.vertcat(*[upper[i] for i in range(k)])
    row_norm = ca.vertcat(*[ca.norm_2(A[:, i]) for i in range(k)])
    rows_scale = 1 / ca.fmax(ca.fmax(ca.fabs(lo), ca.fabs(hi)), 1e-300)
    reach = ca.norm_inf(x0)
    best = None
    for size in range(0, min(m, k) + 1):
        for rows in combinations(range(k), size):
            for signs in product((1, -1), repeat=size):
                if size == 0:
                    x = x0
                else:
                    As = ca.horzcat(*[A[:, r] for r in rows])
                    b = ca.vertcat(*[hi[r] if s > 0 else lo[r] for r, s in zip(rows, signs)])
                    WA = ca.diag(winv) @ As
                    M = As.T @ WA
                    lam = ca.solve(M, As.T @ x0 - b)  # dependent rows: NaN or inf, never chosen
                    x = x0 - WA @ lam
                tau = A.T @ x
                # round-off of Aᵀx for an x found from x0, relative to each row's bound
                slack = tolerance + 64 * _EPS * row_norm * (reach + ca.norm_inf(x)) * rows_scale
                excess = ca.fmax((tau - hi) * rows_scale, (lo - tau) * rows_scale) - slack
                # the active rows hold by construction, to the solve's own round-off: only the
                # others are measured (an ill-conditioned set is not refused for its round-off)
                violation = ca.mmax(ca.vertcat(*[excess[i] for i in range(k) if i not in rows], 0))
                distance = ca.dot(w * x, x) - 2 * ca.dot(w * x0, x)  # ‖x − x0‖²_W − ‖x0‖²_W
                best = _keep_nearest(best, x, violation, distance)
    assert best is not None  # the empty active set (size 0) is always a candidate
    return best[0]


def _keep_nearest(best: tuple[Expr, Expr, Expr] | None, x: Expr, violation: Expr, distance: Expr):
    """(x, violation, distance) of the better candidate, branch-free: within the rows
    (violation 0) beats outside; between two within, the nearer; between two outside, the one
    violating less. A candidate with a NaN or an infinity in x never wins."""
    violation = ca.if_else(ca.fabs(ca.sum1(x)) < ca.inf, violation, ca.inf)
    if best is None:
        return x, violation, distance
    x_best, v_best, d_best = best
    better = ca.if_else(ca.logic_and(violation == 0, v_best == 0), distance < d_best, violation < v_best)
    return (
        ca.if_else(better, x, x_best),
        ca.if_else(better, violation, v_best),
        ca.if_else(better, distance, d_best),
    )


def spd_solve(M: Expr, b: Expr):
    """``M⁻¹ b`` for a symmetric positive definite M (SX or MX), by an unrolled LDLᵀ
    factorisation: about n³/6 products, no square roots, branch-free."""
    n = M.shape[0]
    L: list[list[Any]] = [[None] * n for _ in range(n)]  # expressions, filled below
    D: list[Any] = [None] * n
    for j in range(n):
        d = M[j, j] - sum((L[j][k] * L[j][k] * D[k] for k in range(j)), 0)
        D[j] = d
        for i in range(j + 1, n):
            L[i][j] = (M[i, j] - sum((L[i][k] * L[j][k] * D[k] for k in range(j)), 0)) / d
    y: list[Any] = [None] * n
    for i in range(n):
        y[i] = b[i] - sum((L[i][k] * y[k] for k in range(i)), 0)
    z = [y[i] / D[i] for i in range(n)]
    x: list[Any] = [None] * n
    for i in reversed(range(n)):
        x[i] = z[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), 0)
    return ca.vertcat(*x)


def active_set_box_qp(H: Expr, g: Expr, lb: Expr, ub: Expr, passes: int | None = None):
    """``min ½ xᵀHx + gᵀx  s.t.  lb ≤ x ≤ ub`` for H positive definite of any size, by a fixed
    number of primal-dual active-set passes (Hintermüller, Ito & Kunisch 2002) as straight-line
    code, and its KKT measure (as in :func:`enumerated_qp`: ~0 when x is the solution).

    Each pass guesses the active bounds from the last x and the gradient ν = Hx + g
    (``x − c ν`` below lb: at lb; above ub: at ub; else free, c = n / trace H), then solves for
    the free variables with the others on their bounds. The guess is exact after a few passes
    for the QPs of an IK step (default ``n + 2`` passes); when it is not, the measure says so.

    Returns:
        (x, measure).
    """
    n = H.shape[0]
    passes = n + 2 if passes is None else passes
    c = n / ca.fmax(ca.trace(H), 1e-300)
    scale = 1.0 / ca.fmax(ca.trace(H), 1e-300)
    x = ca.fmin(ca.fmax(-spd_solve(H, g), lb), ub)
    for _ in range(passes):
        nu = H @ x + g
        trial = x - c * nu
        at_lb = trial <= lb
        at_ub = trial >= ub
        bound = ca.fmax(at_lb, at_ub)
        free = 1 - bound
        xa = at_lb * lb + at_ub * ub
        M = ca.diag(free) @ H @ ca.diag(free) + ca.diag(bound)
        rhs = free * (-g - H @ xa) + xa
        x = spd_solve(M, rhs)
    nu = H @ x + g
    lower_gap, upper_gap = x - lb, ub - x
    # each variable: free with ν = 0, or at lb with ν ≥ 0, or at ub with ν ≤ 0 (in units of x)
    dual = ca.fmin(
        ca.fabs(nu) * scale,
        ca.fmin(lower_gap + ca.fmax(-nu, 0) * scale, upper_gap + ca.fmax(nu, 0) * scale),
    )
    measure = ca.mmax(ca.vertcat(-lower_gap, -upper_gap, dual, 0))
    return x, measure
