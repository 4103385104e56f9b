"""RRPR arm (sheet "Ex2"): closed forms of the sheet, corrected and generalised
(docs/tutorials/sheet.md, the RRPR arm).

Parameters: ``L0``..``L3`` [m], masses ``m2``, ``m3`` (and ``m4``, a point mass at O4,
if the file has it) [kg], ``lambda2``, ``lambda3`` [m], ``g``. Joint values θ1, θ2 [rad],
d3 [m], θ4 [rad]; the tool point O4 does not depend on θ4.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

name = "rrpr"
parameters = ("L0", "L1", "L2", "L3", "m2", "m3", "lambda2", "lambda3", "g")
"""The parameters the formulas read."""


def position(P: Mapping[str, float], q: Sequence[float] | np.ndarray) -> np.ndarray:
    """Tool point O4 in the base frame R_b [m] (sheet Q3)."""
    t1, t2, d3 = q[0], q[1], q[2]
    c1, s1, c2, s2 = np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2)
    w = P["L3"] * c2 + d3 * s2
    return np.array(
        [-P["L1"] - P["L3"] * s2 + d3 * c2, P["L2"] * c1 + s1 * w, P["L0"] + P["L2"] * s1 - c1 * w]
    )


def rotation_b3(q: Sequence[float] | np.ndarray) -> np.ndarray:
    """``bR3`` (sheet Q3)."""
    c1, s1, c2, s2 = np.cos(q[0]), np.sin(q[0]), np.cos(q[1]), np.sin(q[1])
    return np.array([[s2, 0.0, c2], [-s1 * c2, -c1, s1 * s2], [c1 * c2, -s1, -c1 * s2]])


def jacobian(P: Mapping[str, float], q: Sequence[float] | np.ndarray) -> np.ndarray:
    """Position Jacobian (3 × 4; columns θ1, θ2, d3, θ4), sheet Q7–Q8 corrected."""
    t1, t2, d3 = q[0], q[1], q[2]
    c1, s1, c2, s2 = np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2)
    L2, L3 = P["L2"], P["L3"]
    w = L3 * c2 + d3 * s2
    u = d3 * c2 - L3 * s2
    return np.array(
        [
            [0.0, -L3 * c2 - d3 * s2, c2, 0.0],
            [-L2 * s1 + w * c1, s1 * u, s1 * s2, 0.0],
            [L2 * c1 + w * s1, -c1 * u, -c1 * s2, 0.0],
        ]
    )


def det_jacobian(P: Mapping[str, float], q: Sequence[float] | np.ndarray) -> float:
    """det of the first three columns: ``−d3 (L3 cos θ2 + d3 sin θ2)`` [m²]."""
    return -q[2] * (P["L3"] * np.cos(q[1]) + q[2] * np.sin(q[1]))


def gravity(P: Mapping[str, float], q: Sequence[float] | np.ndarray) -> np.ndarray:
    """Gravity torques/forces ∂V/∂q [N·m, N·m, N, N·m] (sheet Q9–Q10 corrected).

    Adds the point mass ``m4`` at O4 when the file has one.
    """
    t1, t2, d3 = q[0], q[1], q[2]
    c1, s1, c2, s2 = np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2)
    g, L2, L3, m3 = P["g"], P["L2"], P["L3"], P["m3"]
    e = d3 - P["lambda3"]
    tau = np.array(
        [
            g * ((P["m2"] * P["lambda2"] + m3 * L2) * c1 + m3 * s1 * (L3 * c2 + e * s2)),
            m3 * g * c1 * (L3 * s2 - e * c2),
            -m3 * g * c1 * s2,
            0.0,
        ]
    )
    m4 = P.get("m4", 0.0)
    tau += m4 * g * np.array([L2 * c1 + s1 * (L3 * c2 + d3 * s2), c1 * (L3 * s2 - d3 * c2), -c1 * s2, 0.0])
    return tau


def solve(
    P: Mapping[str, float], p: np.ndarray, q_hint: np.ndarray | None = None, tol: float = 1e-9
) -> list[np.ndarray]:
    """Every (θ1, θ2, d3, θ4) with ``position = p``, limits not applied.

    ``X = px + L1, Y = py, Z = pz − L0``; ``d3 = ±√(X² + Y² + Z² − L2² − L3²)``;
    ``Y c1 + Z s1 = L2`` gives θ1 = atan2(Z, Y) ± acos(L2/√(Y² + Z²)); then
    ``[[d3, −L3], [L3, d3]] (c2, s2) = (X, Y s1 − Z c1)`` gives θ2. θ4 is free: it keeps
    ``q_hint[3]``, or 0. Where θ2 is free too (d3 = L3 = 0) it keeps ``q_hint[1]``, or 0.
    """
    L2, L3 = P["L2"], P["L3"]
    X, Y, Z = p[0] + P["L1"], p[1], p[2] - P["L0"]
    scale = (abs(P["L1"]) + L2 + L3 + np.sqrt(X * X + Y * Y + Z * Z)) ** 2
    d3_sq = X * X + Y * Y + Z * Z - L2 * L2 - L3 * L3
    rho = np.hypot(Y, Z)
    if d3_sq < -tol * scale or rho < abs(L2) * (1 - tol) - tol:
        return []
    d3_abs = np.sqrt(max(d3_sq, 0.0))
    t4 = 0.0 if q_hint is None else float(q_hint[3])
    if rho == 0.0:
        first = [0.0 if q_hint is None else float(q_hint[0])]
    else:
        spread = np.arccos(np.clip(L2 / rho, -1.0, 1.0))
        first = [np.arctan2(Z, Y) + spread, np.arctan2(Z, Y) - spread]
    out = []
    for t1 in first:
        w = Y * np.sin(t1) - Z * np.cos(t1)
        for d3 in {d3_abs, -d3_abs}:
            det = d3 * d3 + L3 * L3
            if det < 1e-24:
                t2 = 0.0 if q_hint is None else float(q_hint[1])
            else:
                t2 = np.arctan2((d3 * w - L3 * X) / det, (d3 * X + L3 * w) / det)
            out.append(np.array([t1, t2, d3, t4]))
    return out


def solve_rows(P: Mapping[str, float], p: np.ndarray, q_hint: np.ndarray | None = None, tol: float = 1e-9):
    """:func:`solve` for many points at once.

    Args:
        P: The parameters.
        p: Points (N, 3) [m, base frame].
        q_hint: (N, 4) hints, or None.
        tol: As :func:`solve`.

    Returns:
        ``(Q, ok)``: candidates (N, 4, 4) and where each is one (N, 4); the candidates of row
        i are those of ``solve(P, p[i], q_hint[i])`` (some twice where that gives fewer; the order
        may differ).
    """
    p = np.asarray(p, dtype=float)
    n = len(p)
    hint = np.zeros((n, 4)) if q_hint is None else np.asarray(q_hint, dtype=float)
    L2, L3 = P["L2"], P["L3"]
    X, Y, Z = p[:, 0] + P["L1"], p[:, 1], p[:, 2] - P["L0"]
    scale = (abs(P["L1"]) + L2 + L3 + np.sqrt(X * X + Y * Y + Z * Z)) ** 2
    d3_sq = X * X + Y * Y + Z * Z - L2 * L2 - L3 * L3
    rho = np.hypot(Y, Z)
    reachable = ~((d3_sq < -tol * scale) | (rho < abs(L2) * (1 - tol) - tol))
    d3_abs = np.sqrt(np.maximum(d3_sq, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        spread = np.arccos(np.clip(L2 / rho, -1.0, 1.0))
    Q = np.empty((n, 4, 4))
    Q[:, :, 3] = hint[:, 3:4]
    for i, sign in enumerate((1.0, -1.0)):
        t1 = np.where(rho == 0.0, hint[:, 0], np.arctan2(Z, Y) + sign * spread)
        w = Y * np.sin(t1) - Z * np.cos(t1)
        for j, d3 in enumerate((d3_abs, -d3_abs)):
            det = d3 * d3 + L3 * L3
            with np.errstate(divide="ignore", invalid="ignore"):
                t2 = np.arctan2((d3 * w - L3 * X) / det, (d3 * X + L3 * w) / det)
            Q[:, 2 * i + j, 0] = t1
            Q[:, 2 * i + j, 1] = np.where(det < 1e-24, hint[:, 1], t2)
            Q[:, 2 * i + j, 2] = d3
    return Q, np.repeat(reachable[:, None], 4, axis=1)


singular_factors = (
    (
        "d3 = 0",
        lambda P, q: q[2],
        "d3 = 0: joint 2 moves O4 along the prismatic axis, columns 2 and 3 colinear, one "
        "operational direction lost (with L3 = 0, O4 is on the axis of joint 2; the sheet's answer, Q7)",
    ),
    (
        "L3 cos(theta2) + d3 sin(theta2) = 0",
        lambda P, q: P["L3"] * np.cos(q[1]) + q[2] * np.sin(q[1]),
        "O4 is on the line through O2 parallel to the axis of joint 1; columns 1 and 2 colinear "
        "(with L3 = 0: θ2 = 0 or π, the prismatic axis parallel to the axis of joint 1; not in the sheet)",
    ),
)


ik = solve
"""Alias of :func:`solve`."""
