"""Type aliases of the package's annotations: CasADi expressions, the box-QP solvers that the
in-graph QPs are built with, and the targets the solvers take."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TypeAlias, TypeVar

import casadi as ca
from numpy.typing import ArrayLike

Expr = TypeVar("Expr", ca.SX, ca.MX)
"""A CasADi symbolic expression: SX (straight-line code) or MX (calls, switches), the same
kind throughout one call."""

BoxSolver: TypeAlias = Callable[[Expr, Expr, Expr, Expr], tuple[Expr, Expr]]
"""An in-graph box-QP solver: H, g, lb, ub → (x, its KKT measure or residual)."""

Target: TypeAlias = ArrayLike | Sequence[ArrayLike | None]
"""What a solver is given to reach: the first task's target (a point (3,) [m], a transform
(4, 4), a rotation (3, 3), joint values), or a list with one entry per task (None: the task's
default)."""
