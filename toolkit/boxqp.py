"""An exact box-constrained QP for a handful of variables, as straight-line CasADi code.

``min ½ xᵀHx + gᵀx  s.t.  lb ≤ x ≤ ub`` with H positive definite has one solution, and
one active set: each variable free, at its lower bound or at its upper bound. For n ≤ 4
all 3ⁿ active sets (27 for n = 3, 81 for n = 4) can be tried: for each, the free variables
solve ``H_ff x_f = −g_f − H_fa x_a``, and the KKT conditions are measured (free variables
within their bounds, gradient ``Hx + g`` ≥ 0 at lower bounds and ≤ 0 at upper ones). The
set that violates them least is the solution, exactly (to round-off): no iterations, no
tolerances, no branches, so the whole differential-IK step compiles to a few microseconds
of C. Larger problems use CasADi's active-set ``qrqp`` instead (:func:`box_qp`).
"""

from __future__ import annotations

from itertools import product

import casadi as ca

MAX_ENUMERATED = 4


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
    best_x, best_score = None, None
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
        score = ca.mmax(ca.vertcat(*terms, 0))
        if best_x is None:
            best_x, best_score = xv, score
        else:
            better = score < best_score
            best_x = ca.if_else(better, xv, best_x)
            best_score = ca.if_else(better, score, best_score)
    return best_x


def box_qp(H, g, lb, ub):
    """Solution of the box QP: enumerated for n ≤ 4 (exact), CasADi's qrqp otherwise (MX only)."""
    n = H.shape[0]
    if n <= MAX_ENUMERATED:
        return enumerated_box_qp(H, g, lb, ub)
    from .qp_backends import QRQP_OPTIONS

    qp = ca.conic("qp", "qrqp", {"h": ca.Sparsity.dense(n, n), "a": ca.Sparsity(0, n)}, QRQP_OPTIONS)
    return qp(h=H, g=g, lbx=lb, ubx=ub)["x"]
