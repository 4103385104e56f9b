"""Standard Denavit–Hartenberg chains, written once for any scalar algebra.

``T(i-1, i) = Rz(θi) · Tz(di) · Tx(ai) · Rx(αi)``. The functions here work on
4 × 4 nested lists whose entries are floats, CasADi ``SX`` scalars or SymPy
expressions alike: the CasADi model, the SymPy singular set and the Pinocchio
bridge all use this one definition.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

Matrix = list[list[Any]]


def dh_transform(cos_theta: Any, sin_theta: Any, d: Any, a: Any, cos_alpha: Any, sin_alpha: Any) -> Matrix:
    """``Rz(θ) · Tz(d) · Tx(a) · Rx(α)`` from the cosines and sines of θ and α."""
    ct, st, ca, sa = cos_theta, sin_theta, cos_alpha, sin_alpha
    return [
        [ct, -st * ca, st * sa, a * ct],
        [st, ct * ca, -ct * sa, a * st],
        [ct * 0, sa + ct * 0, ca + ct * 0, d + ct * 0],
        [ct * 0, ct * 0, ct * 0, ct * 0 + 1],
    ]


def matmul(left: Matrix, right: Matrix) -> Matrix:
    """Product of two 4 × 4 nested lists."""
    return [[sum(left[i][k] * right[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def transform_point(T: Matrix, point: Sequence[Any]) -> list[Any]:
    """``T · (point, 1)``, the first three coordinates."""
    return [T[i][0] * point[0] + T[i][1] * point[1] + T[i][2] * point[2] + T[i][3] for i in range(3)]


def chain(base: Matrix, rows: Sequence[Matrix]) -> list[Matrix]:
    """Frames 0..n in world: ``base``, ``base·A1``, ``base·A1·A2``, …"""
    frames = [base]
    for row in rows:
        frames.append(matmul(frames[-1], row))
    return frames


def cos_sin(angle: float) -> tuple[float, float]:
    """Cosine and sine of a constant angle [rad], exact at multiples of π/2.

    ``pi/2`` in a file is rounded to a double, whose cosine is 6e-17, not 0; a DH
    twist of a quarter turn must give exact zeros (the sheet's matrices have them).
    """
    quarter = angle / (np.pi / 2)
    k = round(quarter)
    if abs(quarter - k) < 1e-14:
        return ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[k % 4]
    return float(np.cos(angle)), float(np.sin(angle))
