"""Symbolic linear algebra for the compiled steps (CasADi SX): branch-free, no iterations
to convergence, so that it compiles into straight-line code.

- :func:`extreme_eigenvalues`: smallest and largest eigenvalue of a symmetric matrix of any
  size (closed forms up to 3 × 3, cyclic Jacobi sweeps beyond);
- :func:`eigenvalue_bounds`: a lower bound of the smallest and an upper bound of the largest
  eigenvalue of a symmetric positive semi-definite matrix, for a few hundred operations (the
  Jacobi sweeps of a 6 × 6 take about 9,000): enough to know that a step needs no damping;
- :func:`rotation_log`: the rotation vector of a rotation matrix (the log map), robust at
  0 and at π;
- :func:`angular_jacobian`: the world-axes angular-velocity Jacobian of a rotation R(q).
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca

from .aliases import Expr

JACOBI_SWEEPS = 5
"""Cyclic Jacobi sweeps for matrices larger than 3 × 3 (quadratic convergence: five sweeps
reach round-off for the 4 × 4 to 6 × 6 Gram matrices of arm Jacobians)."""


def _sym2(M: Expr):
    a, b, d = M[0, 0], M[0, 1], M[1, 1]
    mean = (a + d) / 2
    radius = ca.sqrt(((a - d) / 2) ** 2 + b**2)
    return mean - radius, mean + radius


def _sym3(M: Expr):
    p1 = M[0, 1] ** 2 + M[0, 2] ** 2 + M[1, 2] ** 2
    q = (M[0, 0] + M[1, 1] + M[2, 2]) / 3
    p2 = (M[0, 0] - q) ** 2 + (M[1, 1] - q) ** 2 + (M[2, 2] - q) ** 2 + 2 * p1
    p = ca.sqrt(p2 / 6)
    safe_p = ca.if_else(p > 1e-300, p, 1.0)
    B = (M - q * ca.DM.eye(3)) / safe_p
    r = ca.fmin(ca.fmax(ca.det(B) / 2, -1.0), 1.0)
    phi = ca.acos(r) / 3
    smallest = ca.if_else(p > 1e-300, q + 2 * safe_p * ca.cos(phi + 2 * math.pi / 3), q)
    largest = ca.if_else(p > 1e-300, q + 2 * safe_p * ca.cos(phi), q)
    return smallest, largest


def _jacobi(M: Expr):
    n = M.shape[0]
    A = [[M[i, j] for j in range(n)] for i in range(n)]
    for _ in range(JACOBI_SWEEPS):
        for p in range(n - 1):
            for r in range(p + 1, n):
                apq = A[p][r]
                small = ca.fabs(apq) < 1e-300
                tau = (A[r][r] - A[p][p]) / (2 * ca.if_else(small, 1.0, apq))
                t = ca.sign(tau) / (ca.fabs(tau) + ca.sqrt(1 + tau**2))
                t = ca.if_else(small, 0.0, ca.if_else(tau == 0, 1.0, t))
                c = 1 / ca.sqrt(1 + t**2)
                s = t * c
                for k in range(n):  # columns p, r
                    akp, akr = A[k][p], A[k][r]
                    A[k][p], A[k][r] = c * akp - s * akr, s * akp + c * akr
                for k in range(n):  # rows p, r
                    apk, ark = A[p][k], A[r][k]
                    A[p][k], A[r][k] = c * apk - s * ark, s * apk + c * ark
    diagonal = ca.vertcat(*[A[i][i] for i in range(n)])
    return ca.mmin(diagonal), ca.mmax(diagonal)


def extreme_eigenvalues(M: Expr):
    """(smallest, largest) eigenvalue of a symmetric CasADi matrix of any size."""
    n = M.shape[0]
    if n == 1:
        return M[0, 0], M[0, 0]
    if n == 2:
        return _sym2(M)
    if n == 3:
        return _sym3(M)
    return _jacobi(M)


def eigenvalue_bounds(G: ca.SX):
    """(ℓ, u) with ℓ ≤ λ_min(G) and λ_max(G) ≤ u for a symmetric positive semi-definite G.

    ``u = tr G``; ``ℓ = 1/‖G⁻¹‖_F`` (‖G⁻¹‖₂ = 1/λ_min ≤ ‖G⁻¹‖_F ≤ √n/λ_min, so ℓ is within a
    factor √n of λ_min), G⁻¹ from its LDLᵀ factors; ℓ = 0 when a pivot is not positive (G
    singular to round-off)."""
    n = G.shape[0]
    L: list[list[Any]] = [[ca.SX(0.0)] * n for _ in range(n)]
    d: list[Any] = []
    for j in range(n):
        dj = G[j, j] - sum((L[j][k] ** 2 * d[k] for k in range(j)), ca.SX(0.0))
        d.append(dj)
        safe = ca.if_else(dj > 1e-300, dj, 1.0)
        for i in range(j + 1, n):
            L[i][j] = (G[i, j] - sum((L[i][k] * L[j][k] * d[k] for k in range(j)), ca.SX(0.0))) / safe
    Z = [[ca.SX(1.0 if i == j else 0.0) for j in range(n)] for i in range(n)]  # Z = L⁻¹ (unit lower)
    for i in range(n):
        for j in range(i):
            Z[i][j] = -sum((L[i][k] * Z[k][j] for k in range(j, i)), ca.SX(0.0))
    inv_d = [1.0 / ca.if_else(dk > 1e-300, dk, 1.0) for dk in d]
    frobenius2 = ca.SX(0.0)
    for i in range(n):  # (G⁻¹)_ij = Σ_k Z_ki Z_kj / d_k, k ≥ max(i, j)
        for j in range(i, n):
            entry = sum((Z[k][i] * Z[k][j] * inv_d[k] for k in range(j, n)), ca.SX(0.0))
            frobenius2 = frobenius2 + (1 if i == j else 2) * entry**2
    positive = d[0] > 1e-300
    for dk in d[1:]:
        positive = ca.logic_and(positive, dk > 1e-300)
    lower = ca.if_else(positive, 1.0 / ca.sqrt(ca.fmax(frobenius2, 1e-300)), 0.0)
    return lower, ca.trace(G)


def singular_value_bounds(J: ca.SX):
    """(ℓ, u) with ℓ ≤ σ_min(J) and σ_max(J) ≤ u (:func:`eigenvalue_bounds` of the Gram matrix)."""
    m, n = J.shape
    lower, upper = eigenvalue_bounds(J @ J.T if m <= n else J.T @ J)
    return ca.sqrt(lower), ca.sqrt(ca.fmax(upper, 0.0))


def singular_value_range(J: Expr):
    """(σ_min, σ_max) over the min(m, n) singular values of an m × n matrix (SX or MX)."""
    m, n = J.shape
    gram = J @ J.T if m <= n else J.T @ J
    smallest, largest = extreme_eigenvalues(gram)
    return ca.sqrt(ca.fmax(smallest, 0.0)), ca.sqrt(ca.fmax(largest, 0.0))


def vee(S: Expr):
    """The vector of the skew-symmetric part of a 3 × 3 matrix: ``(S − Sᵀ)/2 = [ω]×``."""
    return ca.vertcat(S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]) / 2


def rotation_log(M: Expr):
    """The rotation vector ω of a rotation matrix M (``M = exp([ω]×)``, |ω| ≤ π) [rad].

    ``θ = atan2(‖vee(M)‖, (tr M − 1)/2)`` and ω = θ/sin θ · vee(M), with the series
    θ/sin θ ≈ 1 + θ²/6 near 0; near π, where vee(M) vanishes, the axis comes from the
    symmetric part ``(M + Mᵀ)/2 = cos θ I + (1 − cos θ) a aᵀ``, its sign from vee(M).
    """
    s_vec = vee(M)
    s = ca.norm_2(s_vec)
    c = ca.fmin(ca.fmax((M[0, 0] + M[1, 1] + M[2, 2] - 1) / 2, -1.0), 1.0)
    theta = ca.atan2(s, c)
    ratio = ca.if_else(theta < 1e-4, 1 + theta**2 / 6, theta / ca.if_else(s > 1e-300, s, 1.0))
    regular = ratio * s_vec
    # near π: axis from the symmetric part, the largest diagonal entry first
    B = (M + M.T) / 2
    one_minus_c = ca.fmax(1 - c, 1e-300)
    squares = [ca.fmax((B[k, k] - c) / one_minus_c, 0.0) for k in range(3)]
    axes = []
    for k in range(3):
        ak = ca.sqrt(squares[k])
        safe = ca.if_else(ak > 1e-12, ak, 1.0)
        entries = [B[k, j] / (one_minus_c * safe) if j != k else ak for j in range(3)]
        axes.append(ca.vertcat(*entries))
    pick01 = ca.if_else(squares[0] >= squares[1], axes[0], axes[1])
    best01 = ca.fmax(squares[0], squares[1])
    axis = ca.if_else(best01 >= squares[2], pick01, axes[2])
    axis = ca.if_else(ca.dot(axis, s_vec) < 0, -axis, axis)
    near_pi = theta * axis
    return ca.if_else(c < -0.99, near_pi, regular)


def angular_jacobian(R: Expr, q: Expr):
    """World-axes angular-velocity Jacobian (3 × n) of a rotation R(q): column i is
    ``vee(∂R/∂q_i · Rᵀ)``."""
    n = q.shape[0]
    dR = ca.jacobian(ca.vec(R), q)
    columns = []
    for i in range(n):
        dRi = ca.reshape(dR[:, i], 3, 3)
        columns.append(vee(dRi @ R.T))
    return ca.horzcat(*columns)
