""":func:`solve_ik`: parse the call, run the strategies of :mod:`.strategies` in their order, report.

The status is ``converged``; ``unreachable`` only with a proof (the closed form has no solution
within the limits, or the target lies outside the reach shell,
:func:`toolkit.reach.reach_shell`), the nearest point found reported; or ``not_found`` (the
iterations and restarts ran out: a solution may exist; the best point is reported).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike

from ...aliases import Target
from ...errors import InputError
from ...reach import reach_shell
from ...robot import Robot
from ...validation import as_count, as_positive, as_vector
from ..formulation import Problem
from ..limits import Constraint, default_constraints
from ..tasks import PoseTask, PositionTask, Task
from .engine import Iterate, default_problem, engine_for
from .geometric import has_live_rows, solve_geometric
from .nearest import nearest_answer
from .result import IKResult
from .search import Search, State
from .strategies import begin, escape, iterate

MAX_ITERATIONS = 100_000
MAX_RESTARTS = 1_000
"""Bounds on the work one call may ask for."""
DEFAULT_RESTARTS = 50
"""Restarts from spread configurations after a stall, by default (the Puma's pose IK needs up
to about 10 in 300 random targets; they cost nothing when not needed)."""
DEFAULT_MAX_ITERATIONS = 1000
"""QP iterations one call may spend by default, restarts included. The Panda's pose IK from
random starts needs more than 300 on 0.3 % of random poses (up to 492 in 2,000; 300 left
99.7 % converged); a call that converges stops early, so only the failures pay for it."""
_SHAPE3 = (3,)
REDUNDANCY = ("first", "nearest")
"""The values of ``solve_ik(redundancy=...)``."""


@dataclass(frozen=True)
class IKOptions:
    """The options of :func:`solve_ik`, checked (see its arguments)."""

    tol: float = 1e-9
    tol_rotation: float = 1e-8
    max_iterations: int = DEFAULT_MAX_ITERATIONS
    solver: str = "auto"
    use_closed_form: bool = True
    restarts: int = DEFAULT_RESTARTS
    nearest_closed_form: bool = False
    compiled: bool = True
    redundancy: str = "first"

    @classmethod
    def checked(cls, **options: Any) -> IKOptions:
        """The options, each checked in plain Python where it is already right (the hot path)."""
        o = cls(**options)
        tol, tol_rotation, iterations, restarts = o.tol, o.tol_rotation, o.max_iterations, o.restarts
        if not (type(tol) is float and 0 < tol < math.inf):
            tol = as_positive(tol, "tol")
        if not (type(tol_rotation) is float and 0 < tol_rotation < math.inf):
            tol_rotation = as_positive(tol_rotation, "tol_rotation")
        if not (type(iterations) is int and 1 <= iterations <= MAX_ITERATIONS):
            iterations = as_count(iterations, "max_iterations", minimum=1, maximum=MAX_ITERATIONS)
        if not (type(restarts) is int and 0 <= restarts <= MAX_RESTARTS):
            restarts = as_count(restarts, "restarts", maximum=MAX_RESTARTS)
        if o.redundancy not in REDUNDANCY:
            raise InputError(
                f"expected one of {', '.join(REDUNDANCY)}, got {o.redundancy!r}", field="redundancy"
            )
        if (tol, tol_rotation, iterations, restarts) == (o.tol, o.tol_rotation, o.max_iterations, o.restarts):
            return o
        return cls(
            tol,
            tol_rotation,
            iterations,
            o.solver,
            o.use_closed_form,
            restarts,
            o.nearest_closed_form,
            o.compiled,
            o.redundancy,
        )


def _default_kind(target: ArrayLike) -> tuple[str, np.ndarray | None]:
    """("position", the point) for a 3-vector target, ("pose", None) for a 4 × 4 transform
    (checked when the problem reads it)."""
    if type(target) is np.ndarray:
        if target.shape == _SHAPE3 and target.dtype == np.float64 and math.isfinite(sum(target.tolist())):
            return "position", target  # the hot path: a finite point as it is
        shape = target.shape
    elif isinstance(target, str):
        raise InputError(f"expected a point or a 4 × 4 transform, got {target!r}", field="target")
    else:
        shape = np.shape(target)
    if shape == (4, 4):
        return "pose", None
    return "position", as_vector(target, 3, "target")


def _task_list(tasks: Sequence[Task]) -> list[Task]:
    """``tasks`` as a list of Task objects, or an InputError."""
    if isinstance(tasks, (str, bytes)) or not isinstance(tasks, Sequence):
        raise InputError(
            f"expected a list of tasks (PositionTask, PoseTask, …), got {tasks!r}", field="tasks"
        )
    for task in tasks:
        if not isinstance(task, Task):
            raise InputError(f"not a task: {task!r} (use PositionTask, PoseTask, …)", field="tasks")
    return list(tasks)


def _problem(
    robot: Robot, kind: str, tasks: Sequence[Task] | None, constraints: Sequence[Constraint] | None
) -> Problem:
    """The problem of this call: the robot's default one (made once) when no tasks or constraints
    are given, else a new one (of a known shape, its engine is found, not built)."""
    if tasks is None and constraints is None:
        return default_problem(robot, kind)
    default = default_problem(robot, "pose" if kind == "pose" else "position")
    task_list = default.tasks if tasks is None else _task_list(tasks)
    constraint_list = default_constraints(robot) if constraints is None else list(constraints)
    return Problem(robot, task_list, constraint_list, default.settings)


def _search(
    robot: Robot,
    target: Target,
    q0: ArrayLike | None,
    tasks: Sequence[Task] | None,
    constraints: Sequence[Constraint] | None,
    o: IKOptions,
) -> Search:
    """Everything one call solves, parsed and checked."""
    # without tasks, the target is the tool's: one point or one transform
    kind, tool_target = _default_kind(cast("ArrayLike", target)) if tasks is None else ("tasks", None)
    problem = _problem(robot, kind, tasks, constraints)
    if tasks is None and constraints is None:
        engine = robot.memo.get(
            ("ik_default_engine", kind, o.solver, o.compiled),
            lambda: engine_for(problem, o.solver, o.compiled),
        )
    else:
        engine = engine_for(problem, o.solver, o.compiled)
    if tool_target is not None and tasks is None:
        targets = tool_target  # the position task's target is the point itself
    else:
        if engine.no_target:
            raise InputError("no task has a target", field="tasks")
        targets = np.empty(problem.target_size)
        problem.write_targets(target, targets)
    if type(q0) is np.ndarray and q0.shape == engine.q_shape and q0.dtype == np.float64:
        start = q0 if math.isfinite(sum(q0.tolist())) else as_vector(q0, engine.n, "q0")
    else:
        start = (robot.lower + robot.upper) / 2 if q0 is None else as_vector(q0, engine.n, "q0")
    tolerances = engine.tolerances(o.tol, o.tol_rotation)
    return Search(
        robot,
        engine,
        problem,
        targets,
        problem.values(),
        tolerances,
        start,
        tool_target if tasks is None else None,
        o.max_iterations,
        o.restarts,
        o.use_closed_form,
        tool_pose=np.array(target, dtype=float) if kind == "pose" else None,
    )


def _status(search: Search, state: State, answer: Iterate, tol: float) -> str:
    """``converged``, ``unreachable`` (with a proof) or ``not_found``."""
    if answer.merit <= 1:
        return "converged"
    if state.unreachable:
        return "unreachable"
    first = search.problem.tasks[0]
    if isinstance(first, (PositionTask, PoseTask)) and first.frame == "tool":
        point = search.targets[9:12] if isinstance(first, PoseTask) else search.targets[:3]
        if reach_shell(search.robot).excludes(point, margin=tol):
            return "unreachable"
    return "not_found"


def _result(search: Search, state: State, o: IKOptions) -> IKResult:
    """The :class:`IKResult` of a finished search."""
    engine, answer = search.engine, state.final()
    q = answer.q  # the solver's own array (the path is copied into its own, below)
    position = engine.position(q).copy() if answer.position is None else answer.position
    errors = answer.errors.tolist()
    position_error = errors[engine.first_position] if engine.first_position is not None else None
    rotation_error = errors[engine.first_rotation] if engine.first_rotation is not None else None
    error = position_error if position_error is not None else errors[0]
    if not math.isfinite(error):
        raise InputError("IK produced a non-finite result", field="target")
    converged = answer.merit <= 1
    leading = state.leading_path
    assert leading is not None  # every strategy that begins a search sets it
    result = IKResult(
        q=q,
        converged=converged,
        iterations=state.iterations,
        error=error,
        status=_status(search, state, answer, o.tol),
        position=position,
        active_limits=engine.at_limits(q),
        escapes=state.escapes,
        nearest_point=None if converged else position,
        projected_start=state.projected,
        restarts=state.restarts_tried,
        orientation_error=rotation_error,
        violation=float(answer.violation),
        path=np.vstack([leading, *state.path]) if state.path else leading,
    )
    target = search.closed_form_target if o.nearest_closed_form else None
    if target is not None:
        solutions = search.robot.ik(target, q_hint=q)
        if solutions:
            result.closed_form = min(solutions, key=lambda s: float(np.linalg.norm(s - q)))
    return result


def solve_ik(
    robot: Robot,
    target: Target,
    q0: ArrayLike | None = None,
    *,
    tasks: Sequence[Task] | None = None,
    constraints: Sequence[Constraint] | None = None,
    tol: float = 1e-9,
    tol_rotation: float = 1e-8,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    solver: str = "auto",
    use_closed_form: bool = True,
    restarts: int = DEFAULT_RESTARTS,
    nearest_closed_form: bool = False,
    compiled: bool = True,
    redundancy: str = "first",
) -> IKResult:
    """Joint values within the limits and constraints that reach ``target``.

    Args:
        robot: The arm.
        target: A tool point [m, world] (a position task), a 4 × 4 world ← tool transform (a
            pose task), or with ``tasks``: the first task's target, or one per task (None for
            tasks without one).
        q0: Start (default: the middle of the limits); projected onto the limits if outside.
        tasks: The tasks (default: from ``target``); their numbers are inputs: a call with new
            weights on a known shape builds nothing.
        constraints: The constraints (default: the joint limits and the robot file's
            ``joint_constraints``).
        tol: Position tolerance [m].
        tol_rotation: Rotation tolerance [rad] of orientation and pose tasks.
        max_iterations: Budget of QP iterations, all restarts included.
        solver: ``"auto"`` (compiled; the exact enumeration for QPs of ≤ 4 joints, the
            active-set passes for larger box-only ones, else CasADi's qrqp), ``"enumerate"``,
            ``"active_set"``, ``"qrqp"``, ``"proxqp"`` or a qpsolvers name (one Python-side QP per
            iteration; ProxSuite's tolerance limits the final position error to about 1e-8 m,
            so use ``tol`` ≥ 1e-7 with it).
        use_closed_form: Allow the closed-form restart (arms with a closed form of the target's
            kind: a point, or a pose for the 6R arms whose closed form is found from the
            kinematics).
        restarts: Restarts from spread configurations after a stall.
        nearest_closed_form: Also report the closed-form solution nearest to the result (a
            point target with a family of the tool point, a pose target with one of the pose).
        compiled: Compile the iterations to C when a compiler exists (``TOOLKIT_COMPILE`` says
            whether in the background, the default).
        redundancy: Which of a redundant arm's answers (a 7-joint arm's pose, a 6-joint arm's
            point): ``"first"``, the one the steps from q0 reach first (near q0, the fastest),
            or ``"nearest"``, then on to the one nearest q0 within the limits, locally
            (:mod:`toolkit.ik.solve.nearest`; a point or pose target without ``tasks`` or
            ``constraints``, on an arm without coupled ``joint_constraints``).

    Returns:
        An :class:`IKResult`.

    Thread-safe: calls from several threads share the compiled engine of their problem's shape
    and each evaluate through their own buffers.

    Raises:
        InputError: for a bad target, start or option (``restarts`` and ``max_iterations``
            are bounded by ``MAX_RESTARTS`` and ``MAX_ITERATIONS``).
    """
    o = IKOptions.checked(
        tol=tol,
        tol_rotation=tol_rotation,
        max_iterations=max_iterations,
        solver=solver,
        use_closed_form=use_closed_form,
        restarts=restarts,
        nearest_closed_form=nearest_closed_form,
        compiled=compiled,
        redundancy=redundancy,
    )
    if o.redundancy == "nearest":
        _check_nearest(robot, tasks, constraints)
    if has_live_rows(constraints):  # coal's distances at each iteration: see toolkit.ik.solve.geometric
        return solve_geometric(robot, target, q0, tasks, constraints, o)
    search = _search(robot, target, q0, tasks, constraints, o)
    result = _result(search, _searched(search), o)
    return _nearest(search, result, o) if o.redundancy == "nearest" and result.converged else result


def _searched(search: Search) -> State:
    """The search run to its end: iterate, and escape each stall, in the strategies' order."""
    state = begin(search)
    while state.running(search):
        if state.stalled:  # the leading calls ended on a stall
            state.stalled = False
        elif not iterate(search, state):
            continue
        if not escape(search, state):
            break
    return state


def _check_nearest(robot: Robot, tasks: object, constraints: object) -> None:
    """``redundancy="nearest"`` walks within the joint box only: refused with tasks or
    constraints of one's own, or with the robot file's coupled ``joint_constraints``."""
    if tasks is not None or constraints is not None:
        raise InputError(
            "'nearest' takes a point or pose target without tasks or constraints", field="redundancy"
        )
    if robot.joint_constraints:
        raise InputError(
            f"'nearest' keeps the joint limits but not coupled ones: robot {robot.name!r} has "
            f"{len(robot.joint_constraints)} joint_constraints (use 'first')",
            field="redundancy",
        )


def _nearest(search: Search, result: IKResult, o: IKOptions) -> IKResult:
    """``result`` moved on to the answer nearest q0 (:func:`nearest_answer`), when found."""
    robot = search.robot
    target = search.tool_pose if search.tool_pose is not None else search.tool_target
    if target is None:
        return result
    q_ref = np.clip(search.start, robot.lower, robot.upper)
    found = nearest_answer(robot, target, result.q, q_ref, o.tol, o.tol_rotation)
    if found is None:
        return result
    q, e, steps = found
    result.q, result.position = q, robot.position(q)
    result.error = float(np.linalg.norm(e[:3]))
    if result.orientation_error is not None:
        result.orientation_error = float(np.linalg.norm(e[3:]))
    result.active_limits = search.engine.at_limits(q)
    result.escapes = [*result.escapes, f"nearest ({steps} steps)"]
    result.path = np.vstack([result.path, q]) if result.path is not None else None
    if result.closed_form is not None:  # nearest_closed_form: the solution nearest the new q
        solutions = robot.ik(target, q_hint=q)
        result.closed_form = min(solutions, key=lambda s: float(np.linalg.norm(s - q))) if solutions else None
    return result
