"""An exact box-constrained QP for a handful of variables, as straight-line CasADi code.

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

from itertools import product

import casadi as ca

MAX_ENUMERATED = 4


def _keep_best(best, x, score):
    """(x, score) of the candidate with the smaller KKT violation, as a branch-free expression."""
    if best is None:
        return x, score
    better = score < best[1]
    return ca.if_else(better, x, best[0]), ca.if_else(better, score, best[1])


def _solve_candidate(H, g, lb, ub, pattern):
    n = len(pattern)
    free = [i for i, s in enumerate(pattern) if s == 0]
    x = [None] * n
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


def enumerated_box_qp(H, g, lb, ub):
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
    return best[0]


def enumerated_projection_qp(w, x0, A, lower, upper, eps: float = 1e-12):
    """The exact weighted projection ``min ½ (x − x0)ᵀ diag(w) (x − x0)  s.t.  lower ≤ Aᵀ x ≤ upper``
    for x of size m ≤ 3 (SX or MX arguments; ``A`` is m × k, one column per two-sided row).

    Every active set of at most m rows, each at its upper or its lower bound, is tried:
    ``x = x0 − W⁻¹ A_S λ`` with ``(A_Sᵀ W⁻¹ A_S) λ = A_Sᵀ x0 − b_S``; the KKT conditions (rows
    within their bounds, λ ≥ 0 at upper bounds and ≤ 0 at lower ones) are measured and the
    set violating them least is kept. ``eps`` regularises dependent rows (a singular
    configuration) so that no candidate is NaN; for them the measure then says "violated".
    The caller must know the problem feasible (here: the zero force is, when gravity alone
    is within the limits).
    """
    from itertools import combinations

    m, k = A.shape
    winv = 1 / w
    lo = ca.vertcat(*[lower[i] for i in range(k)])
    hi = ca.vertcat(*[upper[i] for i in range(k)])
    rows_scale = 1 / ca.fmax(ca.fmax(ca.fabs(lo), ca.fabs(hi)), 1e-300)
    best = None
    for size in range(0, min(m, k) + 1):
        for rows in combinations(range(k), size):
            for signs in product((1, -1), repeat=size):
                if size == 0:
                    x, dual = x0, []
                else:
                    As = ca.horzcat(*[A[:, r] for r in rows])
                    b = ca.vertcat(*[hi[r] if s > 0 else lo[r] for r, s in zip(rows, signs)])
                    WA = ca.diag(winv) @ As
                    M = As.T @ WA
                    lam = ca.solve(M + eps * ca.trace(M) * ca.DM.eye(size), As.T @ x0 - b)
                    x = x0 - WA @ lam
                    scale = ca.norm_2(x0 - x) + 1e-300
                    dual = [-s * lam[j] * ca.norm_2(As[:, j]) / scale for j, s in enumerate(signs)]
                tau = A.T @ x
                primal = [(tau[i] - hi[i]) * rows_scale[i] for i in range(k)]
                primal += [(lo[i] - tau[i]) * rows_scale[i] for i in range(k)]
                best = _keep_best(best, x, ca.mmax(ca.vertcat(*primal, *dual, 0)))
    return best[0]
