"""The result of :func:`toolkit.solve_ik`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..qp import CONSTRAINT_TOL


@dataclass
class IKResult:
    """Result of :func:`solve_ik`.

    Attributes:
        q: Joint values found, within the limits and the constraints (when converged).
        converged: every task error within its tolerance, every constraint held.
        iterations: QP iterations done.
        error: The first task's position error [m] (‖p(q) − p_target‖ for a position task).
        status: ``converged``; ``unreachable``, only with a proof (the closed form has no
            solution within the limits, or the target is outside the reach shell of
            :func:`toolkit.reach.reach_shell`); else ``not_found`` (a solution may exist: the
            iterations and restarts ran out).
        position: p(q) of the tool [m, world].
        active_limits: Names of the joints at a limit at the end.
        escapes: What was done to leave stalls, in order.
        nearest_point: Unless converged: the tool point found nearest to the target [m].
        closed_form: On request, the closed-form solution nearest to q (or None).
        projected_start: q0 was outside the limits and was projected onto them.
        restarts: Restarts from spread configurations tried.
        orientation_error: The first task's rotation error [rad] (orientation and pose
            tasks), else None.
        violation: The largest violation of a row constraint at q [rad or m].
        path: Every iterate, (k, dof): the start, then q after each compiled call, escape
            and restart, in order (for drawing the solver's real path); an unbounded attempt's
            iterates (outside the limits, maybe) come before the bounded ones from the same
            start, and its answer wrapped into the limits after them when it is taken.
    """

    q: np.ndarray
    converged: bool
    iterations: int
    error: float
    status: str
    position: np.ndarray
    active_limits: list[str] = field(default_factory=list)
    escapes: list[str] = field(default_factory=list)
    nearest_point: np.ndarray | None = None
    closed_form: np.ndarray | None = None
    projected_start: bool = False
    restarts: int = 0
    orientation_error: float | None = None
    violation: float = 0.0
    path: np.ndarray | None = None

    def __str__(self) -> str:
        rot = "" if self.orientation_error is None else f", {self.orientation_error:.3e} rad"
        lines = [
            f"{self.status}: q = {np.array2string(self.q, precision=6)} after {self.iterations} "
            f"iterations, error {self.error:.3e} m{rot}"
        ]
        if self.active_limits:
            lines.append(f"  at limits: {', '.join(self.active_limits)}")
        lines += [f"  {e}" for e in self.escapes]
        if self.violation > CONSTRAINT_TOL:
            lines.append(f"  a constraint is violated by {self.violation:.3e}")
        if self.nearest_point is not None:
            lines.append(
                f"  nearest reachable point found: {np.array2string(self.nearest_point, precision=6)}"
            )
        if self.closed_form is not None:
            lines.append(f"  nearest closed-form solution: {np.array2string(self.closed_form, precision=6)}")
        return "\n".join(lines)
