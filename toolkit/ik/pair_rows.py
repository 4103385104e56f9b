"""The layout of :class:`~toolkit.ik.avoidance.CollisionAvoidance`'s per-step rows, shared by the
constraint (which compiles them) and :mod:`toolkit.geometry.rows` (which fills them from coal),
a floor below both: each row is p_a (3), p_b (3), n (3), d, the chain links of a and b, and a
used flag, in world axes [m]."""

from __future__ import annotations

import numpy as np

LIVE = 13
"""Numbers per row of the per-step inputs: p_a (3), p_b (3), n (3), d, chain link of a, of b, used."""
UNUSED_DISTANCE = 1e6
"""The distance written in a row no pair fills this step [m]."""


def unused_rows(k: int) -> np.ndarray:
    """(k, LIVE) rows that no pair fills: far away, unused."""
    rows = np.zeros((k, LIVE))
    rows[:, 9] = UNUSED_DISTANCE
    return rows
