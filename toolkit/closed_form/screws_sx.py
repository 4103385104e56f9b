"""The subproblems of :mod:`toolkit.closed_form.screws` as straight-line CasADi SX, for one pose.

The numpy forms in :mod:`.screws` work on arrays of rows and are the reference; these build the
same arithmetic, step for step, as SX expressions of one pose, so that a family's every branch
becomes one compiled function (:mod:`toolkit.closed_form.compiled`). A subproblem with two
solutions returns both as a list ``[(θ₊, ok₊), (θ₋, ok₋)]`` in the order of the numpy form's
rows (2i, 2i + 1); a masked choice (``np.where``) is an ``if_else`` of both values (the one not
taken may be NaN or inf: ``if_else`` selects, it does not multiply).

Vectors are SX columns (3 × 1), or numpy arrays for the chain's constant lines; the tolerances
are those of :mod:`.screws`.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .screws import BOUNDARY_TOL, FREE_TOL, POLISH_REACH, POLISHED, SNAP_TOL, ChainGeometry
from .screws import cross as constant_cross

Branch = tuple[ca.SX, ca.SX]
"""An angle [rad] and whether it exists (1 or 0)."""

DAMPING = 1e-15
"""The polishing step solves (JᵀJ + DAMPING · tr(JᵀJ) I) Δ = Jᵀ ξ: the Gauss–Newton step where J
is regular, and no drift along a (near-)null motion (numpy's pseudo-inverse with rcond 1e-10
drops those; the normal equations cannot resolve σ² below round-off, about 1e-16 tr)."""


def vector(x: ca.SX | np.ndarray) -> ca.SX:
    """x (3,) numpy or an SX column, as an SX column."""
    return x if isinstance(x, ca.SX) else ca.SX(ca.DM(np.asarray(x, dtype=float)))


def dot(a: ca.SX | np.ndarray, b: ca.SX | np.ndarray) -> ca.SX:
    """a · b (the sum in index order, as numpy's)."""
    a, b = vector(a), vector(b)
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a: ca.SX | np.ndarray, b: ca.SX | np.ndarray) -> ca.SX:
    """a × b, written out as :func:`toolkit.closed_form.screws.cross`."""
    a, b = vector(a), vector(b)
    return ca.vertcat(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def norm(x: ca.SX | np.ndarray) -> ca.SX:
    """|x| [the unit of x]."""
    return ca.sqrt(dot(x, x))


def across(axis: np.ndarray, x: ca.SX | np.ndarray) -> ca.SX:
    """x without its component along the unit ``axis``."""
    return vector(x) - dot(x, axis) * vector(axis)


def skew(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """[axis]× and its square (numpy constants)."""
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return K, K @ K


def rotation(axis: np.ndarray, angle: ca.SX) -> ca.SX:
    """The rotation by ``angle`` [rad] about the unit ``axis`` (3 × 3, Rodrigues)."""
    K, K2 = skew(axis)
    return ca.SX(ca.DM(np.eye(3))) + ca.sin(angle) * ca.SX(ca.DM(K)) + (1 - ca.cos(angle)) * ca.SX(ca.DM(K2))


def rotate(axis: np.ndarray, point: np.ndarray, angle: ca.SX, x: ca.SX | np.ndarray) -> ca.SX:
    """E(θ) x: x turned by ``angle`` about the line (point, axis)."""
    return vector(point) + ca.mtimes(rotation(axis, angle), vector(x) - vector(point))


def foot(point: np.ndarray, axis: np.ndarray, x: ca.SX | np.ndarray) -> ca.SX:
    """The foot of x on the line (point, axis)."""
    return vector(point) + dot(vector(x) - vector(point), axis) * vector(axis)


def motion(geometry: ChainGeometry, k: int, angle: ca.SX) -> ca.SX:
    """E_k(θ) (4 × 4): joint k's motion by ``angle`` as a world transform (revolute joints)."""
    R = rotation(geometry.axes[k], angle)
    t = vector(geometry.points[k]) - ca.mtimes(R, vector(geometry.points[k]))
    return ca.vertcat(ca.horzcat(R, t), ca.SX(ca.DM([[0.0, 0.0, 0.0, 1.0]])))


def rigid_inverse(E: ca.SX) -> ca.SX:
    """The inverse of a rigid transform E (4 × 4)."""
    Rt = E[:3, :3].T
    return ca.vertcat(ca.horzcat(Rt, -ca.mtimes(Rt, E[:3, 3])), ca.SX(ca.DM([[0.0, 0.0, 0.0, 1.0]])))


def angle_between(
    axis: np.ndarray, x: ca.SX | np.ndarray, y: ca.SX | np.ndarray, hint: ca.SX, scale: float | ca.SX = 1.0
) -> ca.SX:
    """Subproblem 1 (:func:`toolkit.closed_form.screws.angle_between`)."""
    xp, yp = across(axis, x), across(axis, y)
    theta = ca.atan2(dot(xp, cross(yp, axis)), dot(xp, yp))
    free = ca.fmin(dot(xp, xp), dot(yp, yp)) <= (FREE_TOL * scale) ** 2
    return ca.if_else(free, hint, theta)


def _pair(base: ca.SX, cosine: ca.SX, tol: float | ca.SX) -> list[Branch]:
    """``base ± acos(cosine)`` and whether |cosine| ≤ 1 + tol (:func:`.screws._pair`)."""
    snapped = ca.if_else(ca.fabs(cosine) >= 1.0 - SNAP_TOL, ca.sign(cosine), cosine)
    off = ca.acos(ca.fmin(ca.fmax(snapped, -1.0), 1.0))
    ok = ca.fabs(cosine) <= 1.0 + tol
    return [(base + off, ok), (base - off, ok)]


def plane_angles(
    axis: np.ndarray,
    h: np.ndarray,
    x: ca.SX | np.ndarray,
    d: float | ca.SX,
    hint: ca.SX,
    tol: float = BOUNDARY_TOL,
) -> list[Branch]:
    """Subproblem 4, ``h · R(axis, θ) x = d`` (:func:`toolkit.closed_form.screws.plane_angles`)."""
    x = vector(x)
    along = dot(x, axis)
    xp = x - along * vector(axis)
    A, B = dot(xp, h), dot(xp, constant_cross(h, axis))  # h · (axis × x) = x · (h × axis)
    C = d - along * float(h @ axis)
    rho = ca.hypot(A, B)
    size = ca.fmax(norm(x) + ca.fabs(d), 1e-300)
    free = rho <= FREE_TOL * size
    pair = _pair(ca.atan2(B, A), ca.if_else(free, 0.0, C / rho), tol)
    free_ok = ca.fabs(C) <= tol * size
    return [(ca.if_else(free, hint, t), ca.if_else(free, free_ok, ok)) for t, ok in pair]


def distance_angles(
    axis: np.ndarray,
    point: np.ndarray,
    x: ca.SX | np.ndarray,
    y: ca.SX | np.ndarray,
    delta: ca.SX,
    hint: ca.SX,
    tol: float = BOUNDARY_TOL,
) -> list[Branch]:
    """Subproblem 3, ``|E(θ) x − y| = δ`` (:func:`toolkit.closed_form.screws.distance_angles`)."""
    xr, yr = vector(x) - vector(point), vector(y) - vector(point)
    xp, yp = across(axis, xr), across(axis, yr)
    height = dot(xr - yr, axis)
    planar = delta * delta - height * height
    nx, ny = norm(xp), norm(yp)
    size = ca.fmax((nx + ny) * (nx + ny) + delta * delta, 1e-300)
    free = nx * ny <= FREE_TOL * size
    gap = nx * nx + ny * ny - planar
    cosine = ca.if_else(free, 0.0, gap / (2 * nx * ny))
    slack = tol * ca.if_else(free, 1.0, size / (2 * nx * ny))
    pair = _pair(angle_between(axis, xp, yp, hint), cosine, slack)
    free_ok = ca.fabs(gap) <= tol * size
    return [(ca.if_else(free, hint, t), ca.if_else(free, free_ok, ok)) for t, ok in pair]


def two_axes_angles(
    a: np.ndarray,
    b: np.ndarray,
    x: ca.SX | np.ndarray,
    y: ca.SX | np.ndarray,
    hint_a: ca.SX,
    hint_b: ca.SX,
    tol: float = BOUNDARY_TOL,
) -> list[tuple[ca.SX, ca.SX, ca.SX]]:
    """Subproblem 2, ``R(a, θa) R(b, θb) x = y``: [(θa, θb, ok)] for ±γ
    (:func:`toolkit.closed_form.screws.two_axes_angles`)."""
    ab = float(a @ b)
    den = 1.0 - ab * ab
    ay, bx = dot(y, a), dot(x, b)
    alpha, beta = (ay - ab * bx) / den, (bx - ab * ay) / den
    xx = dot(x, x)
    gamma2 = (xx - alpha * alpha - beta * beta - 2 * alpha * beta * ab) / den
    ok = gamma2 >= -tol * ca.fmax(xx, 1e-300)
    gamma = ca.sqrt(ca.if_else(gamma2 <= SNAP_TOL * xx, 0.0, gamma2))
    scale = ca.sqrt(xx)
    out = []
    for g in (gamma, -gamma):
        z = alpha * vector(a) + beta * vector(b) + g * vector(constant_cross(a, b))
        out.append((angle_between(a, z, y, hint_a, scale), angle_between(b, x, z, hint_b, scale), ok))
    return out


def wrist_angles(
    geometry: ChainGeometry, R_wrist: ca.SX, hint: ca.SX, first: int = 3
) -> list[tuple[list, ca.SX]]:
    """Joints first..first+2 (axes meeting in a point) making R_wrist: [([qa, qb, qc], ok)] for
    the two wrists (:meth:`toolkit.closed_form.screws.ScrewFamily.wrist_angles`)."""
    a, b, c = geometry.axes[first : first + 3]
    e = constant_cross(c, np.array([1.0, 0.0, 0.0] if abs(c[0]) < 0.9 else [0.0, 1.0, 0.0]))
    e /= np.linalg.norm(e)
    out = []
    for ta, tb, ok in two_axes_angles(a, b, c, ca.mtimes(R_wrist, vector(c)), hint[first], hint[first + 1]):
        Rab = ca.mtimes(rotation(a, ta), rotation(b, tb))
        seen = ca.mtimes(Rab.T, ca.mtimes(R_wrist, vector(e)))  # (R_a R_b)ᵀ R_wrist e
        out.append(([ta, tb, angle_between(c, e, seen, hint[first + 2])], ok))
    return out


# -- after the candidates --------------------------------------------------------------------


def motion_product(geometry: ChainGeometry, q: list) -> ca.SX:
    """E_1(q_1) ⋯ E_n(q_n) (4 × 4)."""
    T = ca.SX(ca.DM(np.eye(4)))
    for k in range(geometry.dof):
        T = ca.mtimes(T, motion(geometry, k, q[k]))
    return T


def space_jacobian(geometry: ChainGeometry, q: list) -> ca.SX:
    """The space Jacobian (6 × n) at q: column k (ω_k, p_k × ω_k) at q (revolute joints)."""
    T = ca.SX(ca.DM(np.eye(4)))
    columns = []
    for k in range(geometry.dof):
        axis = ca.mtimes(T[:3, :3], vector(geometry.axes[k]))
        point = ca.mtimes(T[:3, :3], vector(geometry.points[k])) + T[:3, 3]
        columns.append(ca.vertcat(axis, cross(point, axis)))
        T = ca.mtimes(T, motion(geometry, k, q[k]))
    return ca.horzcat(*columns)


def spd_solve(A: ca.SX, b: ca.SX) -> ca.SX:
    """x with A x = b for a symmetric positive definite A (n × n), by an unrolled Cholesky
    factorisation (pivots kept ≥ 1e-300: never a division by zero)."""
    n = A.shape[0]
    L: list[list[ca.SX]] = [[ca.SX(0)] * n for _ in range(n)]  # only j ≤ i is written and read
    for j in range(n):
        pivot = A[j, j] - sum((L[j][k] * L[j][k] for k in range(j)), ca.SX(0))
        L[j][j] = ca.sqrt(ca.fmax(pivot, 1e-300))
        for i in range(j + 1, n):
            L[i][j] = (A[i, j] - sum((L[i][k] * L[j][k] for k in range(j)), ca.SX(0))) / L[j][j]
    y: list[ca.SX] = []
    for i in range(n):
        y.append((b[i] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0))) / L[i][i])
    x: list[ca.SX] = [ca.SX(0)] * n  # each written before it is read
    for i in reversed(range(n)):
        x[i] = (y[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0))) / L[i][i]
    return ca.vertcat(*x)


def polish(geometry: ChainGeometry, G: ca.SX, q: list, ok: ca.SX) -> list:
    """q after one Gauss–Newton step towards the motion G when it is not there already and the
    step is short (:func:`toolkit.closed_form.screws.polish`; the damped normal equations stand
    for its pseudo-inverse, see :data:`DAMPING`)."""
    D = ca.mtimes(G, rigid_inverse(motion_product(geometry, q)))
    R = D[:3, :3]
    xi = ca.vertcat(0.5 * (R[2, 1] - R[1, 2]), 0.5 * (R[0, 2] - R[2, 0]), 0.5 * (R[1, 0] - R[0, 1]), D[:3, 3])
    size = ca.sqrt(ca.sumsqr(xi))
    reach = max(1.0, geometry.scale)
    todo = ca.logic_and(size > POLISHED * reach, size <= POLISH_REACH * reach)
    J = space_jacobian(geometry, q)
    JtJ = ca.mtimes(J.T, J)
    A = JtJ + DAMPING * ca.trace(JtJ) * ca.SX.eye(geometry.dof)
    step = spd_solve(A, ca.mtimes(J.T, xi))
    short = ca.mmax(ca.fabs(step)) <= POLISH_REACH
    take = ca.logic_and(ok, ca.logic_and(todo, short))
    return [ca.if_else(take, q[k] + step[k], q[k]) for k in range(geometry.dof)]


def finite(values: list) -> ca.SX:
    """1 where every value is finite (not NaN, not ±inf)."""
    out = ca.SX(1)
    for x in values:
        out = ca.logic_and(out, ca.fabs(x) < np.inf)
    return out
