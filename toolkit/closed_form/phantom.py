"""PHANTOM (3R haptic interface): closed forms of the sheet, corrected (docs/tutorials/sheet.md, the PHANTOM).

Parameters: ``L0`` (shoulder height), ``L1`` (offset along the shoulder axis),
``L2``, ``L3`` (arm lengths) [m]; masses ``m2``, ``m3`` [kg], centre-of-mass
distances ``d2``, ``d3`` [m], ``g`` [m/s²]. Joint values θ1, θ2, θ3 [rad].
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

name = "phantom"
parameters = ("L0", "L1", "L2", "L3", "m2", "m3", "d2", "d3", "g")
"""The parameters the formulas read."""


def arm_reach(P: Mapping[str, float], q: Sequence[float] | np.ndarray) -> tuple[float, float]:
    """(A, B) [m]: the arm's reach from the shoulder along and across the waist's plane (the
    sheet's A = L2 cos θ2 + L3 cos(θ2 + θ3), B = L2 sin θ2 + L3 sin(θ2 + θ3))."""
    t2, t3 = q[1], q[2]
    A = P["L2"] * np.cos(t2) + P["L3"] * np.cos(t2 + t3)
    B = P["L2"] * np.sin(t2) + P["L3"] * np.sin(t2 + t3)
    return A, B


def position(P: Mapping[str, float], q: Sequence[float] | np.ndarray) -> np.ndarray:
    """Tool point O3 in the world frame R'0 [m] (the sheet's forward model)."""
    A, B = arm_reach(P, q)
    c1, s1 = np.cos(q[0]), np.sin(q[0])
    return np.array([-P["L1"] * c1 - A * s1, -P["L1"] * s1 + A * c1, P["L0"] + B])


def position_vector_loop(P: Mapping[str, float], q: Sequence[float] | np.ndarray) -> np.ndarray:
    """The sheet's "1re méthode" (Chasles): ``O'0O3 = L0 z0 − L1 z1 + L2 x2 + L3 x3``.

    Unit vectors in R'0: z0 = (0, 0, 1); z1 = (c1, s1, 0) (the shoulder axis);
    x1 = (−s1, c1, 0); x2 = c2 x1 + s2 z0; x3 = c23 x1 + s23 z0.
    """
    t1, t2, t3 = q
    z0 = np.array([0.0, 0.0, 1.0])
    z1 = np.array([np.cos(t1), np.sin(t1), 0.0])
    x1 = np.array([-np.sin(t1), np.cos(t1), 0.0])
    x2 = np.cos(t2) * x1 + np.sin(t2) * z0
    x3 = np.cos(t2 + t3) * x1 + np.sin(t2 + t3) * z0
    return P["L0"] * z0 - P["L1"] * z1 + P["L2"] * x2 + P["L3"] * x3


def jacobian(P: Mapping[str, float], q: Sequence[float] | np.ndarray) -> np.ndarray:
    """Position Jacobian ∂p/∂θ in world axes (3 × 3) [m/rad]."""
    A, B = arm_reach(P, q)
    c1, s1 = np.cos(q[0]), np.sin(q[0])
    s23, c23 = np.sin(q[1] + q[2]), np.cos(q[1] + q[2])
    L1, L3 = P["L1"], P["L3"]
    return np.array(
        [
            [L1 * s1 - A * c1, B * s1, L3 * s23 * s1],
            [-L1 * c1 - A * s1, -B * c1, -L3 * s23 * c1],
            [0.0, A, L3 * c23],
        ]
    )


def det_jacobian(P: Mapping[str, float], q: Sequence[float] | np.ndarray) -> float:
    """``det J = −L2 L3 sin θ3 (L2 cos θ2 + L3 cos(θ2 + θ3))`` [m³]."""
    A, _ = arm_reach(P, q)
    return -P["L2"] * P["L3"] * np.sin(q[2]) * A


def gravity(P: Mapping[str, float], q: Sequence[float] | np.ndarray) -> np.ndarray:
    """Gravity torques ∂V/∂θ [N·m] (sheet Q5, corrected)."""
    g, c2, c23 = P["g"], np.cos(q[1]), np.cos(q[1] + q[2])
    tau3 = P["m3"] * g * P["d3"] * c23
    return np.array([0.0, g * (P["m2"] * P["d2"] + P["m3"] * P["L2"]) * c2 + tau3, tau3])


def solve(
    P: Mapping[str, float], p: np.ndarray, q_hint: np.ndarray | None = None, tol: float = 1e-9
) -> list[np.ndarray]:
    """Every (θ1, θ2, θ3) with ``position = p``, limits not applied: up to four.

    Two shoulder branches ``A = ±√(x² + y² − L1²)``, two elbows ``θ3 = ±acos(...)``.
    Points within ``tol`` [m²-relative] of a boundary are snapped onto it.
    """
    x, y, z = (float(v) for v in p)
    L1, L2, L3 = P["L1"], P["L2"], P["L3"]
    Z = z - P["L0"]
    scale = (abs(L1) + L2 + L3) ** 2
    rr = x * x + y * y - L1 * L1
    if rr < -tol * scale:
        return []
    a_abs = math.sqrt(max(rr, 0.0))
    out = []
    for A in {a_abs, -a_abs}:
        if x * x + y * y < 1e-24 and L1 == 0.0:
            t1 = 0.0 if q_hint is None else float(q_hint[0])
        else:
            t1 = math.atan2(y, x) - math.atan2(A, -L1)
        c3 = (A * A + Z * Z - L2 * L2 - L3 * L3) / (2 * L2 * L3)
        if abs(c3) > 1 + tol * scale / (2 * L2 * L3):
            continue
        base3 = math.acos(min(max(c3, -1.0), 1.0))
        for t3 in {base3, -base3}:
            t2 = math.atan2(Z, A) - math.atan2(L3 * math.sin(t3), L2 + L3 * math.cos(t3))
            out.append(np.array([t1, t2, t3]))
    return out


def solve_rows(P: Mapping[str, float], p: np.ndarray, q_hint: np.ndarray | None = None, tol: float = 1e-9):
    """:func:`solve` for many points at once.

    Args:
        P: The parameters.
        p: Points (N, 3) [m, world].
        q_hint: (N, 3) hints, or None.
        tol: As :func:`solve`.

    Returns:
        ``(Q, ok)``: candidates (N, 4, 3) [rad] and where each is one (N, 4); the candidates of
        row i are those of ``solve(P, p[i], q_hint[i])`` (a boundary one twice; the order may differ).
    """
    p = np.asarray(p, dtype=float)
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    L1, L2, L3 = P["L1"], P["L2"], P["L3"]
    Z = z - P["L0"]
    scale = (abs(L1) + L2 + L3) ** 2
    rr = x * x + y * y - L1 * L1
    reachable = rr >= -tol * scale
    a_abs = np.sqrt(np.maximum(rr, 0.0))
    on_axis = (x * x + y * y < 1e-24) & (L1 == 0.0)
    hint = np.zeros(len(p)) if q_hint is None else np.asarray(q_hint, dtype=float)[:, 0]
    Q = np.empty((len(p), 4, 3))
    ok = np.empty((len(p), 4), bool)
    for i, A in enumerate((a_abs, -a_abs)):
        Q[:, 2 * i : 2 * i + 2, 0] = np.where(on_axis, hint, np.arctan2(y, x) - np.arctan2(A, -L1))[:, None]
        c3 = (A * A + Z * Z - L2 * L2 - L3 * L3) / (2 * L2 * L3)
        ok[:, 2 * i : 2 * i + 2] = (reachable & (np.abs(c3) <= 1 + tol * scale / (2 * L2 * L3)))[:, None]
        base3 = np.arccos(np.clip(c3, -1.0, 1.0))
        for j, t3 in enumerate((base3, -base3)):
            Q[:, 2 * i + j, 2] = t3
            Q[:, 2 * i + j, 1] = np.arctan2(Z, A) - np.arctan2(L3 * np.sin(t3), L2 + L3 * np.cos(t3))
    return Q, ok


# Factors of det J, each with what it means (docs/tutorials/sheet.md, Q3); matched against the symbolic
# singular set by value, up to a constant factor.
singular_factors = (
    (
        "sin(theta3) = 0",
        lambda P, q: np.sin(q[2]),
        "θ3 = 0 or π: the elbow stretched or folded; columns 2 and 3 colinear; the tool is on "
        "the boundary of the reachable domain and cannot move along the arm (the sheet's answer, Q3)",
    ),
    (
        "L2 cos(theta2) + L3 cos(theta2 + theta3) = 0",
        lambda P, q: arm_reach(P, q)[0],
        "A = 0: the tool point is on the vertical line through the foot of the shoulder axis "
        "(distance L1 from the axis of joint 1); the three columns lie in the arm's plane and the "
        "direction along the shoulder axis is lost (not in the sheet)",
    ),
)


ik = solve
"""Alias of :func:`solve`."""
