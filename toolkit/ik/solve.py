"""Full IK: iterated QP steps to a tolerance, with stall detection and escapes.

Each iteration solves the Levenberg–Marquardt QP of :mod:`toolkit.ik.qp` in its
displacement form: for the tasks' errors e_t and Jacobians J_t,

    min_Δ Σ_t w_t ‖J_t Δ − e_t‖² + (μ ‖e‖² + μ0) ‖Δ‖²
    s.t.  q_lower ≤ q + Δ ≤ q_upper,  |Δ| ≤ trust,  the constraints' rows

(the μ‖e‖² damping of Yamashita–Fukushima keeps quadratic convergence and vanishes at the
solution, so singular solutions on the boundary are reached too). Several iterations run
inside one compiled CasADi call. A 3-vector target is a position task of the tool, a 4 × 4
transform a pose task; ``tasks=`` gives any others, ``constraints=`` any constraints (by
default the robot's limits and its file's coupled limits).

When the error stops decreasing before the tolerance (a stall), in this order:

1. *null-motion escape* (a position task of the tool): at a singular configuration whose
   lost direction carries the error, move along the null motion to the side with room in
   the limits (:func:`toolkit.ik.escape.escape_motion`);
2. *closed-form restart* (arms with a closed form, position task of the tool): start again
   from the closed-form solution nearest to the start; if there is none within the limits,
   the target is unreachable;
3. *restarts* from spread configurations within the constraints (the best point of all
   runs is kept: for an unreachable target, the nearest point found).

The status is ``converged``; ``unreachable`` only with a proof (the closed form has no
solution within the limits, or the target lies outside the reach shell,
:func:`toolkit.reach.reach_shell`), the nearest point found reported; or ``not_found``
(the iterations and restarts ran out: a solution may exist; the best point is reported).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, SolverError
from ..fast import BufferedFunction, CompileInfo, PerThread, compiled
from ..reach import reach_shell
from ..robot import Robot
from ..validation import as_count, as_positive, as_vector
from .escape import escape_motion
from .limits import Constraint, default_constraints
from .qp import (
    RESIDUAL_TOL,
    Formulation,
    PythonQP,
    StepSettings,
    in_graph_solver,
    iterations_function,
    measure_function,
)
from .tasks import PoseTask, PositionTask, PostureTask, Task

ITERATIONS_PER_CALL = 6
MAX_NULL_ESCAPES = 2
MAX_ITERATIONS = 100_000
MAX_RESTARTS = 1_000
"""Bounds on the work one call may ask for."""
DEFAULT_RESTARTS = 50
"""Restarts from spread configurations after a stall, by default (the Puma's pose IK needs up
to about 10 in 300 random targets; they cost nothing when not needed)."""
STALL_RATIO = 0.9
"""A call of ITERATIONS_PER_CALL iterations that does not cut the error by 10 % is a stall."""
CONSTRAINT_TOL = 1e-10
"""Largest violation of a row constraint a solution may have [rad, m]."""
TRUST = 1.0
"""Bound on each |Δq| of an iteration [rad or m]."""
LEVENBERG_MARQUARDT = 0.1
"""μ of the damping μ ‖e‖² (Yamashita–Fukushima); 0.1 and a trust region of 1 rad beat 1 and 0.5
on the Puma's pose IK (more first-attempt successes, fewer iterations) and keep the PHANTOM's
and RRPR's 100 % (benchmarks/bench_ik.py)."""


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
            and restart, in order (for drawing the solver's real path).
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


class _Engine:
    """Compiled LM-QP iterations for one robot, tasks, constraints and solver, built once and
    shared (``robot.memo``); per-thread buffers."""

    def __init__(self, robot: Robot, tasks, constraints, solver: str, compile: bool) -> None:
        L = robot.characteristic_length
        settings = StepSettings(
            damping=0.0,
            sigma_threshold=1e-300,
            regularization=1e-9 * L * L,
            levenberg_marquardt=LEVENBERG_MARQUARDT,
            trust=TRUST,
            displacement=True,
        )
        form = Formulation(robot, list(tasks), list(constraints), settings)
        self.robot, self.form, self.solver = robot, form, solver
        self.parts = form.error_parts
        firsts = {kind: i for i, (k, kind) in reversed(list(enumerate(self.parts))) if k == 0}
        self.first_position: int | None = firsts.get("position")
        """Index, in the errors, of the first task's position error (None if it has none)."""
        self.first_rotation: int | None = firsts.get("rotation")
        tool_positions = all(isinstance(t, PositionTask) and t.frame == "tool" for t in form.tasks)
        moving = list(robot.moving_joints)  # the RRPR's θ4 does not move the tool: not in the QP
        variables = moving if tool_positions and len(moving) < form.n else None
        self.variables = variables
        """The joints the QP solves for (None: all), as the compiled iterations have them."""
        self.kind: str | None = None
        """The in-graph solver of the compiled iterations, or None for a Python-side one."""
        if solver in ("auto", "casadi", "enumerate", "active_set", "qrqp"):
            self.kind = in_graph_solver(form, variables) if solver in ("auto", "casadi") else solver
            f = self.iterations_function()
            f, self.compile_info = compiled(f, compile)
            self.iterations_per_call = ITERATIONS_PER_CALL
            python_qp = None
        else:
            PythonQP(form.n, form.k, solver)  # fail now if the backend is missing
            f, self.compile_info = None, CompileInfo(False, f"Python-side QP ({solver})")
            self.iterations_per_call = 1
            python_qp = solver
        evaluate, _ = compiled(measure_function(form), compile)
        position, _ = compiled(robot.casadi.position, compile)
        self._workspaces = PerThread(lambda: _EngineWorkspace(f, evaluate, position, python_qp, form))

    def iterations_function(self):
        """The (uncompiled) CasADi function of ITERATIONS_PER_CALL iterations that ``run`` calls:
        q, targets → q_next, errors, violation, residual (for batch forms of the same solve)."""
        return iterations_function(self.form, self.kind, ITERATIONS_PER_CALL, self.variables, "ik_iterations")

    def position(self, q: np.ndarray) -> np.ndarray:
        """p(q) of the tool [m], a view of this thread's buffer (overwritten by its next call)."""
        w = self._workspaces.get()
        w.p_in[:] = q
        w.position.evaluate()
        return w.p_out

    def measure(self, q: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, float]:
        """(the tasks' error norms, the largest constraint violation) at q."""
        w = self._workspaces.get()
        e = w.evaluate
        e.flat_inputs[0][:] = q
        e.flat_inputs[1][:] = targets
        e.evaluate()
        return e.flat_outputs[0].copy(), float(e.flat_outputs[1][0])

    def run(self, q: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """One call from q: (q after it, the errors there, the violation there)."""
        w = self._workspaces.get()
        if w.f is not None:
            f = w.f
            f.flat_inputs[0][:] = q
            f.flat_inputs[1][:] = targets
            f.flat_outputs[3][0] = np.nan  # not written if the compiled function fails
            f.evaluate()
            q_next, errors, violation, residual = f.flat_outputs
            if residual[0] <= RESIDUAL_TOL:
                return q_next.copy(), errors.copy(), float(violation[0])
            # the compiled solve failed its check (the enumeration finds the QP infeasible from
            # outside a row; qrqp did not converge): as many iterations by ProxSuite instead
        for _ in range(self.iterations_per_call):
            data = w.data
            data.flat_inputs[0][:] = q
            data.flat_inputs[1][:] = targets
            data.flat_inputs[2][0] = 1.0
            data.evaluate()
            H, g, A, lA, uA, lb, ub = data.outputs[:7]
            try:
                delta, _ = w.python_qp().solve(
                    H, g.ravel(), A, lA.ravel(), uA.ravel(), lb.ravel(), ub.ravel()
                )
            except SolverError:  # the backend's failure: no progress from it
                break
            q = np.clip(q + delta, self.robot.lower, self.robot.upper)
        return (q, *self.measure(q, targets))


class _EngineWorkspace:
    """One thread's buffers of an :class:`_Engine`."""

    def __init__(self, f, evaluate, position, solver: str | None, form: Formulation) -> None:
        self.f = None if f is None else BufferedFunction(f)
        self.evaluate = BufferedFunction(evaluate)
        self.position = BufferedFunction(position)
        self.p_in, self.p_out = self.position.flat_inputs[0], self.position.flat_outputs[0]
        self.form, self.solver = form, solver or "proxqp"
        self.qp = None if solver is None else PythonQP(form.n, form.k, solver)
        self._data: BufferedFunction | None = None

    @property
    def data(self) -> BufferedFunction:
        """The QP-data function's buffers (made on first use)."""
        if self._data is None:
            self._data = BufferedFunction(self.form.data())
        return self._data

    def python_qp(self) -> PythonQP:
        """The Python-side QP: the configured backend, or ProxSuite as the compiled one's fallback."""
        if self.qp is None:
            self.qp = PythonQP(self.form.n, self.form.k, self.solver)
        return self.qp


def _vec(v: np.ndarray) -> str:
    """A short print of a vector, round-off (|x| < 1e-12 of its largest entry) as 0."""
    big = float(np.abs(v).max()) if len(v) else 0.0
    return "[" + ", ".join(f"{0.0 if abs(x) < 1e-12 * big else x:.4g}" for x in v) + "]"


def _engine(robot: Robot, tasks, constraints, solver: str, compile: bool) -> _Engine:
    key = ("ik_engine", tuple(t.key() for t in tasks), tuple(c.key() for c in constraints), solver, compile)
    return robot.memo.get(key, lambda: _Engine(robot, tasks, constraints, solver, compile))


def _spread_starts(robot: Robot, count: int, constraints) -> list[np.ndarray]:
    """Deterministic starts spread over the limits, inside the constraints where a few draws
    find such points (uniform draws of a fixed seed), cached."""

    def draw() -> tuple[np.ndarray, ...]:
        rng = np.random.default_rng(12345)
        starts = []
        for q in rng.uniform(robot.lower, robot.upper, size=(20 * count + 20, robot.dof)):
            if all(c.violation(robot, q) <= 0 for c in constraints):
                starts.append(q)
            if len(starts) == count:
                break
        fill = rng.uniform(robot.lower, robot.upper, size=(count - len(starts), robot.dof))
        return tuple(starts) + tuple(fill)

    key = ("ik_starts", count, tuple(c.key() for c in constraints))
    return list(robot.memo.get(key, draw))


def _tasks_for(robot: Robot, target, tasks) -> tuple[list[Task], np.ndarray | None]:
    """(tasks, the tool position target if the first task is the tool's position task)."""
    if tasks is not None:
        tasks = list(tasks)
        return tasks, None
    if isinstance(target, str):
        raise InputError(f"expected a point or a 4 × 4 transform, got {target!r}", field="target")
    shape = np.shape(target)
    if shape == (4, 4):  # the same task objects each call: their cache keys are computed once
        return list(robot.memo.get(("default_tasks", "pose"), lambda: (PoseTask("tool"),))), None
    tasks = list(robot.memo.get(("default_tasks", "position"), lambda: (PositionTask("tool"),)))
    return tasks, as_vector(target, 3, "target")


def solve_ik(
    robot: Robot,
    target,
    q0=None,
    tol: float = 1e-9,
    max_iterations: int = 300,
    solver: str = "auto",
    use_closed_form: bool = True,
    restarts: int = DEFAULT_RESTARTS,
    nearest_closed_form: bool = False,
    compile: bool = True,
    tasks: Sequence[Task] | None = None,
    constraints: Sequence[Constraint] | None = None,
    tol_rotation: float = 1e-8,
) -> IKResult:
    """Joint values within the limits and constraints that reach ``p``.

    Args:
        robot: The arm.
        target: A tool point [m, world] (a position task), a 4 × 4 world ← tool
            transform (a pose task), or with ``tasks``: the first task's target, or one per
            task (None for tasks without one).
        q0: Start (default: the middle of the limits); projected onto the limits if outside.
        tol: Position tolerance [m].
        max_iterations: Budget of QP iterations, all restarts included.
        solver: ``"auto"`` (compiled; exact enumeration for box-only QPs of ≤ 4 joints, else
            CasADi's qrqp), ``"proxqp"`` or a qpsolvers name (one Python-side QP per
            iteration; ProxSuite's tolerance limits the final position error to about 1e-8 m,
            so use ``tol`` ≥ 1e-7 with it).
        use_closed_form: Allow the closed-form restart (arms with a closed form).
        restarts: Restarts from spread configurations after a stall.
        nearest_closed_form: Also report the closed-form solution nearest to the result.
        compile: Compile the iterations to C when a compiler exists.
        tasks: The tasks (default: from ``p``).
        constraints: The constraints (default: the joint limits and the robot file's
            ``joint_constraints``).
        tol_rotation: Rotation tolerance [rad] of orientation and pose tasks.

    Returns:
        An :class:`IKResult`.

    Thread-safe: calls from several threads on one robot share its compiled engine (built
    once per set of tasks and constraints) and each evaluate through their own buffers.

    Raises:
        InputError: for a bad target, start or option (``restarts`` and ``max_iterations``
            are bounded by ``MAX_RESTARTS`` and ``MAX_ITERATIONS``).
    """
    task_list, tool_target = _tasks_for(robot, target, tasks)
    tol = as_positive(tol, "tol")
    tol_rotation = as_positive(tol_rotation, "tol_rotation")
    if not (type(max_iterations) is int and 1 <= max_iterations <= MAX_ITERATIONS):
        max_iterations = as_count(max_iterations, "max_iterations", minimum=1, maximum=MAX_ITERATIONS)
    if not (type(restarts) is int and 0 <= restarts <= MAX_RESTARTS):
        restarts = as_count(restarts, "restarts", maximum=MAX_RESTARTS)
    constraint_list = default_constraints(robot) if constraints is None else list(constraints)
    if tasks is None and constraints is None:  # the default tasks and constraints: built once
        kind = "position" if tool_target is not None else "pose"
        key = ("ik_default_engine", kind, solver, compile)
        engine = robot.memo.get(key, lambda: _engine(robot, task_list, constraint_list, solver, compile))
    else:
        engine = _engine(robot, task_list, constraint_list, solver, compile)
    if tool_target is not None and tasks is None:
        targets = tool_target  # the position task's target is the point itself
    else:
        targets = _targets(engine.form, target, tasks is not None)
    tolerance_list = [
        {"position": tol, "rotation": tol_rotation}.get(kind, math.inf) for _, kind in engine.parts
    ]
    first_position = engine.form.tasks[0]
    position_target = None
    if isinstance(first_position, (PositionTask, PoseTask)) and first_position.frame == "tool":
        position_target = targets[9:12] if isinstance(first_position, PoseTask) else targets[:3]
    outside_shell = position_target is not None and reach_shell(robot).excludes(position_target, margin=tol)

    def merit(errors: np.ndarray, violation: float) -> float:
        """≤ 1 when every task is within its tolerance and every constraint holds."""
        worst = violation / CONSTRAINT_TOL
        for e, t in zip(errors.tolist(), tolerance_list):
            worst = max(worst, e / t)
        return worst

    start = (robot.lower + robot.upper) / 2 if q0 is None else as_vector(q0, robot.dof, "q0")
    q = np.clip(start, robot.lower, robot.upper)
    projected = not np.array_equal(q, start)
    escapes: list[str] = []
    errors, violation = engine.measure(q, targets)
    value = merit(errors, violation)
    path = [q.copy()]
    best = (value, q.copy(), errors, violation)
    iterations, null_escapes, restarts_tried = 0, 0, 0
    pending: list[np.ndarray] | None = None
    tried_closed_form = unreachable_by_closed_form = False
    escape_ok = tool_target is not None
    while value > 1 and iterations < max_iterations:
        q_new, errors, violation = engine.run(q, targets)
        iterations += engine.iterations_per_call
        new_value = merit(errors, violation)
        if new_value < best[0]:
            best = (new_value, q_new.copy(), errors, violation)
        progress = new_value < STALL_RATIO * value
        q, value = q_new, new_value
        path.append(q.copy())
        if value <= 1 or progress:
            continue
        # stalled: escape
        found = None
        if escape_ok and null_escapes < MAX_NULL_ESCAPES:
            found = escape_motion(robot, q, tool_target)
        if found is not None:
            null_escapes += 1
            direction, needed = found
            q = np.clip(q + needed * direction, robot.lower, robot.upper)
            escapes.append(
                f"singular stall at iteration {iterations}: moved {needed:.4g} along the null "
                f"motion {_vec(direction)}"
            )
            errors, violation = engine.measure(q, targets)
            value = merit(errors, violation)
            path.append(q.copy())
            continue
        if escape_ok and use_closed_form and robot.closed_form is not None and not tried_closed_form:
            tried_closed_form = True
            solutions = [s for s in robot.ik(tool_target, q_hint=start) if _holds(robot, s, constraint_list)]
            if not solutions:  # unreachable: go on only to find the nearest point
                unreachable_by_closed_form = True
                escapes.append(
                    "closed form: no solution within the joint limits; looking for the "
                    "nearest reachable point"
                )
                continue
            q = min(solutions, key=lambda s: float(np.linalg.norm(s - start)))
            escapes.append(
                f"stall at iteration {iterations}: restarted from the closed-form solution {_vec(q)}"
            )
            errors, violation = engine.measure(q, targets)
            value = merit(errors, violation)
            path.append(q.copy())
            continue
        if pending is None:
            pending = _spread_starts(robot, restarts, constraint_list)
        if not pending:
            break
        q = pending.pop(0)
        restarts_tried += 1
        escapes.append(f"stall at iteration {iterations}: restart from {_vec(q)}")
        errors, violation = engine.measure(q, targets)
        value = merit(errors, violation)
        path.append(q.copy())
    best_value, q, errors, violation = best if best[0] < value else (value, q, errors, violation)
    converged = best_value <= 1
    if converged:
        status = "converged"
    elif unreachable_by_closed_form or outside_shell:
        status = "unreachable"
    else:
        status = "not_found"
    at = (q <= robot.lower + 1e-9) | (q >= robot.upper - 1e-9)
    at_limit = [robot.joint_names[i] for i in np.flatnonzero(at)]
    position = engine.position(q).copy()
    first_position_error = errors[engine.first_position] if engine.first_position is not None else None
    first_rotation_error = errors[engine.first_rotation] if engine.first_rotation is not None else None
    result = IKResult(
        q=q,
        converged=converged,
        iterations=iterations,
        error=float(first_position_error if first_position_error is not None else errors[0]),
        status=status,
        position=position,
        active_limits=at_limit,
        escapes=escapes,
        nearest_point=None if converged else position,
        projected_start=projected,
        restarts=restarts_tried,
        orientation_error=None if first_rotation_error is None else float(first_rotation_error),
        violation=float(violation),
        path=np.array(path),
    )
    if nearest_closed_form and robot.closed_form is not None and tool_target is not None:
        solutions = robot.ik(tool_target, q_hint=q)
        if solutions:
            result.closed_form = min(solutions, key=lambda s: float(np.linalg.norm(s - q)))
    if not math.isfinite(result.error):
        raise InputError("IK produced a non-finite result", field="target")
    return result


def _holds(robot: Robot, q: np.ndarray, constraints) -> bool:
    return all(c.violation(robot, q) <= CONSTRAINT_TOL for c in constraints)


def _targets(form: Formulation, target, explicit_tasks: bool) -> np.ndarray:
    """The flat target vector of ``form``'s tasks from ``target`` (see :func:`solve_ik`)."""
    flat = form.default_targets()
    tasks = form.tasks
    per_task = (
        explicit_tasks
        and isinstance(target, (list, tuple))
        and len(target) == len(tasks)
        and all(t is None or not np.isscalar(t) for t in target)
        and len(tasks) > 1
    )
    entries = list(target) if per_task else [target] + [None] * (len(tasks) - 1)
    for k, (task, value, s) in enumerate(zip(tasks, entries, form.target_slices)):
        if value is None:
            if task.needs_target:
                raise InputError(f"task {k} ({task.label}) needs a target", field="target")
            continue
        flat[s] = task.parse_target(form.robot, value, "target" if not per_task else f"target[{k}]")
    if not any(t.needs_target for t in tasks) and not any(isinstance(t, PostureTask) for t in tasks):
        raise InputError("no task has a target", field="tasks")
    return flat


__all__ = ["IKResult", "solve_ik"]
