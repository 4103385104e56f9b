"""Full IK with constraints whose rows need per-iteration inputs: :class:`CollisionAvoidance`.

coal cannot run inside a compiled CasADi loop, so :func:`toolkit.solve_ik` solves such problems
here, one compiled call per iteration: coal's distances and witness points at q are written into
the constraint's per-step inputs (:mod:`toolkit.ik.avoidance`), then one Levenberg–Marquardt
iteration of the full IK's QP (:mod:`toolkit.ik.formulation`, displacement form) runs with the
rows linearised at q — re-linearised at every iteration, as the other rows are.

- Each iteration's displacement is bounded by ``GEOMETRY_TRUST`` (a smaller trust region than
  the full IK's: a linearised distance holds over a short step only).
- The run stops when every task is within its tolerance and every pair is at least
  ``min_distance − CONSTRAINT_TOL`` apart by coal at that q; a stall (``STALL_WINDOW``
  iterations without cutting the merit by 10 %) restarts from the next spread start that holds
  the pairs (:func:`~toolkit.ik.solve.strategies.spread_starts`).
- The answer is the best iterate that holds every constraint (to ``CONSTRAINT_TOL``), else the
  least violating one: a run that does not converge still returns a collision-free q when one
  of its iterates was.

Closed-form restarts and the singular escape of the plain full IK do not apply (the closed
forms know no obstacles).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, cast

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ...aliases import Target
from ...cache import ENGINES, compile_function
from ...errors import InputError, SolverError
from ...fast import BufferedFunction, PerThread
from ...qp.solvers import FALLBACK, IN_GRAPH, is_auto
from ...reach import reach_shell
from ...robot import Robot
from ...validation import as_vector
from ..formulation import Formulation, Problem
from ..limits import Constraint, LinearJointLimit, default_constraints
from ..qp import CONSTRAINT_TOL, RESIDUAL_TOL, PythonQP, chunk_function, in_graph_solver, qp_data
from ..tasks import PoseTask, PositionTask, Task
from .engine import STALL_RATIO, ik_settings
from .result import IKResult
from .strategies import spread_starts

GEOMETRY_TRUST = 0.25
"""Bound on each |Δq| of an iteration [rad or m]."""
STALL_WINDOW = 24
"""Iterations over which the merit must fall by 10 % (else: a stall, and a restart)."""


def has_live_rows(constraints: Sequence[Constraint] | None) -> bool:
    """Whether any constraint takes per-step inputs (then :func:`solve_geometric` solves)."""
    return constraints is not None and any(getattr(c, "live_size", 0) for c in constraints)


class GeometryEngine:
    """One iteration compiled (q, targets, params → q_next, the tasks' errors there, the KKT
    residual of its solve), the QP-data function for the Python-side fallback (DAQP), and each
    thread's buffers of them."""

    def __init__(self, problem: Problem, solver: str, mode: str | None) -> None:
        form = self.form = Formulation(problem)
        if solver not in IN_GRAPH:
            raise InputError(
                f"solve_ik with CollisionAvoidance needs an in-graph solver ({', '.join(IN_GRAPH)})",
                field="solver",
            )
        kind = in_graph_solver(form) if is_auto(solver) else solver
        chunk = chunk_function(form, kind, 1, None, "ik_geometry")
        q, targets = ca.MX.sym("q", form.n), ca.MX.sym("targets", form.target_size)
        params = ca.MX.sym("params", form.param_size)
        q_next, residual = chunk(q, targets, params)
        errors = form.error_expressions(q_next, targets, params)
        f = ca.Function("ik_geometry", [q, targets, params], [q_next, errors, residual])
        q0, t0 = problem.sample()
        self.iteration = compile_function(f, mode, [q0, t0, problem.values()])
        data_sample = [q0, t0, np.ones(1), np.zeros(form.n), np.zeros(1), problem.values()]
        self.data = compile_function(qp_data(form), mode, data_sample)
        self._threads = PerThread(lambda: _Buffers(self))

    def buffers(self) -> _Buffers:
        """This thread's buffers."""
        return self._threads.get()


def geometry_engine(problem: Problem, solver: str, compiled: bool) -> GeometryEngine:
    """The :class:`GeometryEngine` of ``problem``'s shape, built once (bounded cache)."""
    mode = None if compiled else "off"
    key = ("ik_geometry", problem.shape_key(), solver, compiled)
    return ENGINES.get(key, lambda: GeometryEngine(problem, solver, mode))


class _Buffers:
    """One thread's buffers of a :class:`GeometryEngine`."""

    def __init__(self, engine: GeometryEngine) -> None:
        self.f = BufferedFunction(engine.iteration)
        self.data = BufferedFunction(engine.data)
        self.qp = PythonQP(engine.form.n, engine.form.k, FALLBACK)


@dataclass
class _Run:
    """One call's problem, state and record."""

    robot: Robot
    problem: Problem
    engine: GeometryEngine
    targets: np.ndarray
    tolerances: np.ndarray
    params: np.ndarray
    live: list[tuple[Any, np.ndarray]]
    """(constraint with per-step inputs, e.g. CollisionAvoidance: its rows in ``params``)."""
    others: list[Constraint]
    max_iterations: int
    iterations: int = 0
    best: tuple | None = None
    path: list[np.ndarray] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    restarts: int = 0

    def refresh(self, q: np.ndarray) -> float:
        """Write the per-step inputs at q; the largest constraint violation at q [m or rad]."""
        worst = 0.0
        for c, rows in self.live:
            c.fill(self.robot, q, rows)
            distances = rows[rows[:, 12] > 0, 9]
            if len(distances):
                worst = max(worst, c.min_distance - float(distances.min()))
        for c in self.others:
            worst = max(worst, c.violation(self.robot, q))
        return worst

    def merit(self, errors: np.ndarray) -> float:
        return float(np.max(errors / self.tolerances)) if len(errors) else 0.0

    def consider(self, q: np.ndarray, errors: np.ndarray, violation: float) -> bool:
        """Keep q if it beats the best so far (holding the constraints first); True when it
        solves the problem."""
        merit = self.merit(errors)
        holds = violation <= CONSTRAINT_TOL
        key = (0, merit) if holds else (1, violation)
        if self.best is None or key < self.best[0]:
            self.best = (key, q.copy(), errors.copy(), violation)
        return holds and merit <= 1

    def iterate(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One iteration from q (its per-step inputs written): (q_next, the tasks' errors there)."""
        b = self.engine.buffers()
        f = b.f
        f.flat_inputs[0][:] = q
        f.flat_inputs[1][:] = self.targets
        f.flat_inputs[2][:] = self.params
        f.flat_outputs[2][0] = np.nan  # not written if the compiled function fails
        f.evaluate()
        q_next, errors, residual = f.flat_outputs
        if residual[0] <= RESIDUAL_TOL:
            return q_next.copy(), errors.copy()
        return self._python_iteration(b, q)

    def _python_iteration(self, b: _Buffers, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The iteration with the QP solved by DAQP (the compiled solve failed its check)."""
        data = b.data
        for k, value in enumerate((q, self.targets, 1.0, 0.0, 0.0, self.params)):
            data.flat_inputs[k][:] = value
        data.evaluate()
        H, g, A, lA, uA, lb, ub = data.outputs[:7]
        try:
            delta, _ = b.qp.solve(H, g.ravel(), A, lA.ravel(), uA.ravel(), lb.ravel(), ub.ravel())
        except SolverError:
            delta = np.zeros(len(q))
        q_next = np.clip(q + delta, self.robot.lower, self.robot.upper)
        for c in self.others:
            if isinstance(c, LinearJointLimit):
                q_next = np.clip(c.pull_inside_values(q_next), self.robot.lower, self.robot.upper)
        return q_next, np.asarray(data.outputs[7]).ravel() * np.nan

    def descend(self, q: np.ndarray) -> bool:
        """Iterate from q until the problem is solved (True), a stall, or the budget ends."""
        violation = self.refresh(q)
        self.path.append(q.copy())
        history: list[float] = []
        while self.iterations < self.max_iterations:
            q, errors = self.iterate(q)
            self.iterations += 1
            violation = self.refresh(q)  # the next iteration's rows, and the check of this q
            self.path.append(q.copy())
            if not np.all(np.isfinite(errors)):  # the fallback's: measured at the next call
                continue
            if self.consider(q, errors, violation):
                return True
            history.append(max(self.merit(errors), violation / CONSTRAINT_TOL))
            if len(history) > STALL_WINDOW and history[-1] > STALL_RATIO * history[-1 - STALL_WINDOW]:
                return False
        return False


def _tasks(target: Target, tasks: Sequence[Task] | None) -> list[Task]:
    """The tasks given, or the tool's position (a 3-vector target) or pose (4 × 4) task."""
    if tasks is not None:
        if isinstance(tasks, (str, bytes)) or not isinstance(tasks, Sequence):
            raise InputError(f"expected a list of tasks, got {tasks!r}", field="tasks")
        return list(tasks)
    point_or_pose = cast("ArrayLike", target)  # without tasks, the tool's: one point or transform
    return [PoseTask("tool")] if np.shape(point_or_pose) == (4, 4) else [PositionTask("tool")]


def _run(
    robot: Robot,
    target: Target,
    tasks: Sequence[Task] | None,
    constraints: Sequence[Constraint] | None,
    o,  # the call's IKOptions (toolkit.ik.solve.driver, which imports this module)
) -> _Run:
    """One call's problem, its engine and buffers, parsed and checked."""
    constraints = default_constraints(robot) if constraints is None else list(constraints)
    problem = Problem(robot, _tasks(target, tasks), constraints, ik_settings(robot, trust=GEOMETRY_TRUST))
    engine = geometry_engine(problem, o.solver, o.compiled)
    targets = np.empty(problem.target_size)
    problem.write_targets(target, targets)
    parts = engine.form.error_parts
    tolerances = np.array(
        [{"position": o.tol, "rotation": o.tol_rotation}.get(kind, math.inf) for _, kind in parts]
    )
    params = problem.values().copy()
    live = [(c, params[s].reshape(c.row_count, -1)) for c, s in problem.live_slices()]
    live_objects = {id(c) for c, _ in live}
    others = [c for c in problem.constraints if id(c) not in live_objects]
    return _Run(robot, problem, engine, targets, tolerances, params, live, others, o.max_iterations)


def solve_geometric(
    robot: Robot,
    target: Target,
    q0: ArrayLike | None,
    tasks: Sequence[Task] | None,
    constraints: Sequence[Constraint] | None,
    o,  # the call's IKOptions (toolkit.ik.solve.driver, which imports this module)
) -> IKResult:
    """:func:`toolkit.solve_ik` for constraints with per-iteration inputs (see the module
    docstring); ``o`` holds the call's checked options (``toolkit.ik.solve.driver.IKOptions``)."""
    run = _run(robot, target, tasks, constraints, o)
    start = (robot.lower + robot.upper) / 2 if q0 is None else as_vector(q0, robot.dof, "q0")
    q = np.clip(start, robot.lower, robot.upper)
    projected = bool(np.any(q != start))
    solved = run.descend(q)
    pending = None
    while not solved and run.iterations < run.max_iterations:
        if pending is None:
            pending = spread_starts(robot, o.restarts, run.problem.constraints)
        if not pending:
            break
        q = pending.pop(0).copy()
        run.restarts += 1
        run.notes.append(
            f"stall at iteration {run.iterations}: restart from {np.array2string(q, precision=4)}"
        )
        solved = run.descend(q)
    return _result(run, solved, projected)


def _result(run: _Run, solved: bool, projected: bool) -> IKResult:
    """The :class:`IKResult` of the best iterate."""
    if run.best is None:  # no iteration measured its errors (every solve fell back): the last iterate
        q = run.path[-1]
        errors, violation = np.full(len(run.engine.form.error_parts), math.inf), run.refresh(q)
    else:
        _, q, errors, violation = run.best
    robot, parts = run.robot, run.engine.form.error_parts
    first = {kind: errors[i] for i, (k, kind) in reversed(list(enumerate(parts))) if k == 0}
    error = first.get("position", errors[0])
    position = robot.position(q)
    status = "converged" if solved else "not_found"
    task = run.problem.tasks[0]
    if not solved and isinstance(task, PositionTask) and task.frame == "tool":
        if reach_shell(robot).excludes(run.targets[:3], margin=float(run.tolerances[0])):
            status = "unreachable"
    near = [
        n
        for n, x, lo, hi in zip(robot.joint_names, q, robot.lower, robot.upper)
        if x <= lo + 1e-9 or x >= hi - 1e-9
    ]
    return IKResult(
        q=q,
        converged=solved,
        iterations=run.iterations,
        error=float(error),
        status=status,
        position=position,
        active_limits=near,
        escapes=run.notes,
        nearest_point=None if solved else position,
        projected_start=projected,
        restarts=run.restarts,
        orientation_error=float(first["rotation"]) if "rotation" in first else None,
        violation=float(max(violation, 0.0)),
        path=np.array(run.path),
    )
