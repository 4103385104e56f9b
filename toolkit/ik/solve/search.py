"""The state of one :func:`toolkit.solve_ik` call: what it solves (fixed at the start) and where
it stands (changed by the strategies of :mod:`.strategies`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...robot import Robot
from ..formulation import Problem
from .engine import IKEngine, Iterate


@dataclass
class Search:
    """What one call solves: the engine and problem, the flat targets, the problem's numbers, the
    tolerance of each error, the start, the tool point target (None unless the problem is a
    point for the tool), the options of the call and the tool pose target (None unless the
    problem is a pose for the tool)."""

    robot: Robot
    engine: IKEngine
    problem: Problem
    targets: np.ndarray
    params: np.ndarray
    tolerances: tuple[float, ...]
    start: np.ndarray
    tool_target: np.ndarray | None
    max_iterations: int
    restarts: int
    use_closed_form: bool
    tool_pose: np.ndarray | None = None

    @property
    def closed_form_target(self) -> np.ndarray | None:
        """What the robot's closed form solves for, when the problem is that: the tool point (a
        family of the point, ``Robot.ik(p)``) or the tool pose (a family of the pose,
        ``Robot.ik(T)``); else None."""
        kind = self.robot.closed_form_target
        if kind == "position":
            return self.tool_target
        return self.tool_pose if kind == "pose" else None

    def measured(self, q: np.ndarray) -> Iterate:
        """q as an :class:`Iterate` of this problem."""
        return self.engine.measured(q, self.targets, self.tolerances, self.params)


@dataclass
class State:
    """Where the search stands: the current iterate, the best one reached by the iterations,
    the work spent and the record of what was done."""

    now: Iterate
    best: Iterate
    iterations: int = 0
    stalled: bool = False
    projected: bool = False
    leading_path: np.ndarray | None = None
    path: list[np.ndarray] = field(default_factory=list)
    escapes: list[str] = field(default_factory=list)
    null_escapes: int = 0
    restarts_tried: int = 0
    tried_closed_form: bool = False
    unreachable: bool = False
    """The closed form proved the target out of reach within the limits."""
    pending: list[np.ndarray] | None = None
    """The spread starts left (made at the first spread restart)."""

    def running(self, search: Search) -> bool:
        """Iterations are still to make: a stall to escape, or neither converged nor out of budget."""
        return self.stalled or (self.now.merit > 1 and self.iterations < search.max_iterations)

    def move(self, search: Search, q: np.ndarray, note: str) -> None:
        """Jump to q (an escape or a restart), said in ``note``."""
        self.escapes.append(note)
        self.now = search.measured(q)
        self.path.append(q)

    def final(self) -> Iterate:
        """The answer: the best iterate of the iterations if it beats the last one, else the last."""
        return self.best if self.best.merit < self.now.merit else self.now
