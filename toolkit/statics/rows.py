"""The rows an allocation keeps, ``lower ≤ R τ ≤ upper``: the effort limits, then the effort
constraints' rows, with the numbers they hold now."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..ik.limits import LinearJointLimit

if TYPE_CHECKING:
    from ..robot import Robot


@dataclass(frozen=True)
class EffortRows:
    """``lower ≤ R τ ≤ upper`` [N·m or N], the effort limits first (R = I, ±τ_max).

    Attributes:
        R: (k, n) rows. lower, upper: (k,) bounds (±inf allowed).
        limit: (n,) the effort limits. scale: (k,) each row's size (its largest finite bound,
            else the largest limit). identity: no constraint rows (R = I).
        values: The compiled functions' ``rows`` input: lower, upper, then R column by column.
    """

    R: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    limit: np.ndarray
    scale: np.ndarray
    identity: bool
    values: np.ndarray

    @classmethod
    def of(cls, robot: Robot, constraints: Sequence[LinearJointLimit]) -> EffortRows:
        n = robot.dof
        limit = np.asarray(robot.effort_limit, dtype=float)
        R = np.vstack([np.eye(n)] + [c.G for c in constraints])
        lower = np.concatenate([-limit] + [c.lower for c in constraints])
        upper = np.concatenate([limit] + [c.upper for c in constraints])
        scale = np.maximum(
            np.abs(np.where(np.isfinite(lower), lower, 0)), np.abs(np.where(np.isfinite(upper), upper, 0))
        )
        scale[scale == 0] = float(limit.max())
        values = np.concatenate([lower, upper, R.ravel(order="F")])
        return cls(R, lower, upper, limit, scale, not constraints, values)

    @property
    def k(self) -> int:
        return self.R.shape[0]

    @property
    def scale_max(self) -> float:
        return float(self.scale.max())

    def rows(self, tau: np.ndarray) -> np.ndarray:
        """R τ: τ itself when the rows are the effort limits alone (R = I, the same values)."""
        return tau if self.identity else self.R @ tau

    def excess(self, tau: np.ndarray) -> float:
        """The largest excess of a row at τ, relative to its scale (≤ 0 inside)."""
        r = self.rows(tau)
        return float((np.maximum(self.lower - r, r - self.upper) / self.scale).max())

    def shape_key(self) -> tuple:
        return (self.R.shape,)


def effort_constraints(
    robot: Robot, constraints: Sequence[LinearJointLimit] | None
) -> list[LinearJointLimit]:
    """``constraints`` as LinearJointLimit rows on τ, bound to ``robot``, or an InputError."""
    if constraints is None:
        return []
    out = list(constraints)
    for k, c in enumerate(out):
        if not isinstance(c, LinearJointLimit):
            raise InputError(
                f"expected LinearJointLimit rows on τ, got {c!r}", field=f"effort_constraints[{k}]"
            )
        c.bind(robot)
    return out
