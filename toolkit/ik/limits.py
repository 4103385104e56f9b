"""Constraints of the IK QPs, as objects.

``LinearJointLimit(G, lower, upper)``: ``lower ≤ G q ≤ upper``, one row per coupled limit
(a parallelogram ties two joints of the PHANTOM Omni). A robot file's ``joint_constraints``
rows become these (``Robot.joint_constraints``); every solver honours them by default.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..validation import as_vector


class LinearJointLimit:
    """``lower ≤ G q ≤ upper`` on the joint values q [rad or m].

    Args:
        G: (k, dof) joint coefficients, one row per limit (a single row may be given flat).
        lower: (k,) lower bounds; ``-inf`` where there is none.
        upper: (k,) upper bounds; ``+inf`` where there is none.
        name: A label for reports and errors.
        source: Where the limit comes from (a citation), for robot files.
    """

    def __init__(self, G, lower, upper, name: str | None = None, source: str = "") -> None:
        G = np.atleast_2d(np.asarray(G, dtype=float))
        if G.ndim != 2 or G.size == 0 or not np.all(np.isfinite(G)):
            raise InputError("expected a (rows, dof) matrix of finite coefficients", field="G")
        k = G.shape[0]
        lower = np.array(as_vector(np.atleast_1d(np.asarray(lower, float)), k, "lower", check_finite=False))
        upper = np.array(as_vector(np.atleast_1d(np.asarray(upper, float)), k, "upper", check_finite=False))
        if np.any(np.isnan(lower)) or np.any(np.isnan(upper)):
            raise InputError("bounds must not be NaN (use ±inf for none)", field="lower")
        if np.any(lower > upper):
            bad = int(np.flatnonzero(lower > upper)[0])
            raise InputError(f"row {bad}: lower {lower[bad]} is above upper {upper[bad]}", field="lower")
        if np.any(lower == np.inf) or np.any(upper == -np.inf):
            raise InputError("a lower bound of +inf or an upper bound of -inf can never hold", field="lower")
        for array in (G, lower, upper):
            array.setflags(write=False)
        self.G, self.lower, self.upper = G, lower, upper
        self.name = name or "linear joint limit"
        self.source = source

    @property
    def dof(self) -> int:
        return self.G.shape[1]

    def values(self, q) -> np.ndarray:
        """``G q`` at joint values q."""
        return self.G @ np.asarray(q, dtype=float)

    def violation(self, q) -> float:
        """How far q is outside the limit (0 inside) [rad or m]."""
        v = self.values(q)
        return float(max(0.0, np.max(self.lower - v), np.max(v - self.upper)))

    def __repr__(self) -> str:
        return f"LinearJointLimit({self.name!r}, G={self.G.tolist()}, lower={self.lower}, upper={self.upper})"
