"""PHANTOM Omni (the real device, ``robots/omni.yaml``): the sheet's PHANTOM formulas in the
Omni URDF's joint values.

The URDF's tool point (the gimbal centre) is the sheet's tool point with L1 = 0 (the URDF's
two 7.5 mm offsets along the shoulder axis cancel there) and θ3 = elbow − ``elbow_offset``
(the URDF's elbow origin is turned by −1.5 rad); θ1 = waist, θ2 = shoulder. So the formulas
of :mod:`toolkit.closed_form.phantom` (docs/tutorials/sheet.md, the PHANTOM), written
independently of the URDF, check it.

Parameters: ``L0``, ``L2``, ``L3`` [m], ``elbow_offset`` [rad], ``m2``, ``m3`` [kg], ``d2``,
``d3`` [m], ``g`` [m/s²]. Joint values waist, shoulder, elbow [rad].
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike

from . import phantom as _sheet

name = "omni"
parameters = ("L0", "L2", "L3", "elbow_offset", "m2", "m3", "d2", "d3", "g")
"""The parameters the formulas read."""


def _sheet_params(P: Mapping[str, float]) -> dict[str, float]:
    return {**P, "L1": 0.0}


def to_sheet(P: Mapping[str, float], q: ArrayLike) -> np.ndarray:
    """The sheet's (θ1, θ2, θ3) of the Omni's (waist, shoulder, elbow) [rad]."""
    q = np.asarray(q, dtype=float)
    return np.array([q[0], q[1], q[2] - P["elbow_offset"]])


def from_sheet(P: Mapping[str, float], theta: ArrayLike) -> np.ndarray:
    """The Omni's (waist, shoulder, elbow) of the sheet's (θ1, θ2, θ3) [rad]."""
    theta = np.asarray(theta, dtype=float)
    return np.array([theta[0], theta[1], theta[2] + P["elbow_offset"]])


def position(P: Mapping[str, float], q: ArrayLike) -> np.ndarray:
    """Gimbal centre in the base frame [m]."""
    return _sheet.position(_sheet_params(P), to_sheet(P, q))


def jacobian(P: Mapping[str, float], q: ArrayLike) -> np.ndarray:
    """Position Jacobian (3 × 3) [m/rad]: the sheet's (∂θ3/∂elbow = 1)."""
    return _sheet.jacobian(_sheet_params(P), to_sheet(P, q))


def det_jacobian(P: Mapping[str, float], q: ArrayLike) -> float:
    """``−L2 L3 sin(elbow − offset) (L2 cos(shoulder) + L3 cos(shoulder + elbow − offset))`` [m³]."""
    return _sheet.det_jacobian(_sheet_params(P), to_sheet(P, q))


def gravity(P: Mapping[str, float], q: ArrayLike) -> np.ndarray:
    """Gravity torques ∂V/∂q [N·m], centres of mass on the links' lines (as the URDF's)."""
    return _sheet.gravity(_sheet_params(P), to_sheet(P, q))


def solve(
    P: Mapping[str, float], p: np.ndarray, q_hint: ArrayLike | None = None, tol: float = 1e-9
) -> list[np.ndarray]:
    """Every (waist, shoulder, elbow) with ``position = p``, limits not applied: up to four."""
    hint = None if q_hint is None else to_sheet(P, q_hint)
    return [from_sheet(P, theta) for theta in _sheet.solve(_sheet_params(P), p, hint, tol)]


def solve_rows(P: Mapping[str, float], p: np.ndarray, q_hint: np.ndarray | None = None, tol: float = 1e-9):
    """:func:`solve` for many points at once: candidates (N, 4, 3) and where each is one (N, 4)
    (see :func:`toolkit.closed_form.phantom.solve_rows`)."""
    hint = None
    if q_hint is not None:
        hint = np.array(q_hint, dtype=float)
        hint[:, 2] -= P["elbow_offset"]
    Q, ok = _sheet.solve_rows(_sheet_params(P), p, hint, tol)
    Q[..., 2] += P["elbow_offset"]
    return Q, ok


singular_factors = (
    (
        "sin(elbow - elbow_offset) = 0",
        lambda P, q: np.sin(q[2] - P["elbow_offset"]),
        "the elbow stretched or folded (elbow = 1.5 rad or 1.5 − π): columns 2 and 3 colinear, the "
        "boundary of the reachable domain (the sheet's θ3 = 0 or π)",
    ),
    (
        "L2 cos(shoulder) + L3 cos(shoulder + elbow - elbow_offset) = 0",
        lambda P, q: _sheet.arm_reach(_sheet_params(P), to_sheet(P, q))[0],
        "the gimbal centre is on the waist axis (the sheet's A = 0, with L1 = 0): the direction along "
        "the shoulder axis is lost",
    ),
)
