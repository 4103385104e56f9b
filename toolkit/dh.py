"""Denavit–Hartenberg rows, standard and modified, as special cases of the general chain.

- **Standard DH** (distal): ``T(i-1, i) = Rz(θi) · Tz(di) · Tx(ai) · Rx(αi)``.
- **Modified DH** (Craig, proximal): ``T(i-1, i) = Rx(α_(i−1)) · Tx(a_(i−1)) · Rz(θi) · Tz(di)``;
  row i of a file holds α_(i−1), a_(i−1), θi, di.

A revolute row varies θ, a prismatic row varies d; the joint value adds to the row's
constant. :mod:`toolkit.chain` says how either becomes placements before z-axis joints
(:func:`row_steps`). The functions here work on 4 × 4 nested lists whose entries are floats,
CasADi ``SX`` scalars or SymPy expressions alike.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from .chain import Matrix, Step, cos_sin, matmul, transform_point

__all__ = ["CONVENTIONS", "chain", "cos_sin", "dh_transform", "matmul", "row_steps", "transform_point"]

CONVENTIONS = ("dh", "mdh")
"""``dh``: standard (distal) DH; ``mdh``: modified DH (Craig)."""


def dh_transform(cos_theta: Any, sin_theta: Any, d: Any, a: Any, cos_alpha: Any, sin_alpha: Any) -> Matrix:
    """``Rz(θ) · Tz(d) · Tx(a) · Rx(α)`` from the cosines and sines of θ and α."""
    ct, st, ca, sa = cos_theta, sin_theta, cos_alpha, sin_alpha
    return [
        [ct, -st * ca, st * sa, a * ct],
        [st, ct * ca, -ct * sa, a * st],
        [ct * 0, sa + ct * 0, ca + ct * 0, d + ct * 0],
        [ct * 0, ct * 0, ct * 0, ct * 0 + 1],
    ]


def row_steps(convention: str, theta: Any, d: Any, a: Any, alpha: Any) -> tuple[Step, ...]:
    """The constant part of one row as placement steps (see :mod:`toolkit.chain`).

    Standard DH: ``Rz(θ) Tz(d) Tx(a) Rx(α)``, which *follows* the row's joint (the joint's
    motion Rz(q) or Tz(q) comes first). Modified DH: ``Rx(α) Tx(a) Rz(θ) Tz(d)``, which
    *precedes* it.
    """
    if convention == "dh":
        return (("Rz", theta), ("Tz", d), ("Tx", a), ("Rx", alpha))
    if convention == "mdh":
        return (("Rx", alpha), ("Tx", a), ("Rz", theta), ("Tz", d))
    raise ValueError(f"unknown DH convention {convention!r} (use one of {', '.join(CONVENTIONS)})")


def chain(base: Matrix, rows: Sequence[Matrix]) -> list[Matrix]:
    """Frames 0..n in world: ``base``, ``base·A1``, ``base·A1·A2``, …"""
    frames = [base]
    for row in rows:
        frames.append(matmul(frames[-1], row))
    return frames
