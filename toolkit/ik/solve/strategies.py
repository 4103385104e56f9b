"""The named steps of :func:`toolkit.solve_ik`: how it starts, how it iterates, and what it tries,
in order, when the error stops decreasing before the tolerance (a stall).

- :func:`begin`: for a pose target of an arm with a closed form of the pose, the *closed
  form first* (:func:`closed_form_first`: the solution nearest the start, taken when every
  tolerance holds there, else the iterations polish it); otherwise the *unbounded first
  attempt* (task sets with a rotation: the iterations without the joint limits or the
  constraints, the answer wrapped by 2π into the limits and taken if every tolerance and
  constraint holds there), then the *leading call* (the start projected onto the limits and
  the loop's first calls in one compiled call);
- :func:`iterate`: one call of ITERATIONS_PER_CALL bounded iterations; a call that does not
  cut the merit by STALL_RATIO is a stall;
- :data:`ESCAPES`, tried in this order at a stall, each saying whether it applied:
  :func:`null_motion_escape` (a position task of the tool at a singular configuration whose
  lost direction carries the error: move along the null motion, to the side with room in the
  limits), :func:`closed_form_restart` (arms with a closed form of the target, a point or a
  pose: start again from the solution nearest the start; none within the limits proves the
  target unreachable, for a pose when no candidate is singular), and
  :func:`spread_restart` (the next of ``restarts`` spread starts within the constraints, each
  with its own unbounded attempt).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from enum import Enum

import numpy as np

from ...robot import Robot
from ..escape import escape_motion
from ..limits import Constraint
from ..qp import CONSTRAINT_TOL
from .engine import STALL_RATIO, CallState
from .search import Search, State

MAX_NULL_ESCAPES = 2
"""Null-motion escapes one call may make."""


class Outcome(Enum):
    """What an escape did: not applicable (try the next), moved the search on, or ended it."""

    SKIPPED = "skipped"
    CONTINUE = "continue"
    STOP = "stop"


def _vec(v: np.ndarray) -> str:
    """A short print of a vector, round-off (|x| < 1e-12 of its largest entry) as 0."""
    big = float(np.abs(v).max()) if len(v) else 0.0
    return "[" + ", ".join(f"{0.0 if abs(x) < 1e-12 * big else x:.4g}" for x in v) + "]"


def closed_form_first(search: Search) -> State | None:
    """A pose target of an arm with a closed form of the pose (and ``use_closed_form``): the
    closed-form solution nearest the start within the constraints, measured; the search is done
    there when every tolerance holds (no iteration), else the leading call starts from it (the
    iterations polish it). None when the arm has no such closed form or it has no solution
    within the constraints (the iterations look then: at a singular pose a solution may lie
    off the candidates)."""
    robot, target = search.robot, search.tool_pose
    if target is None or not search.use_closed_form or robot.closed_form_target != "pose":
        return None
    q = nearest_closed_form_solution(robot, target, search.start, search.problem.constraints)
    if q is None:
        return None
    engine = search.engine
    start, projected = engine.into_limits(search.start)
    now = search.measured(q)
    if now.merit <= 1:
        state = State(now=now, best=now, projected=projected, tried_closed_form=True)
        state.leading_path = np.vstack([start, q])
        return state
    state = _lead(search, q, 0)
    state.projected, state.tried_closed_form = projected, True
    assert state.leading_path is not None  # _lead sets it
    state.leading_path = np.vstack([start, state.leading_path])
    return state


def begin(search: Search) -> State:
    """The closed form first (a pose of an arm with a closed form of the pose), or the unbounded
    first attempt (when the tasks rotate), then the leading call."""
    first = closed_form_first(search)
    if first is not None:
        return first
    engine, budget = search.engine, search.max_iterations
    attempt = None
    if engine.rotates:
        attempt = engine.free_attempt(search.start, search.targets, search.tolerances, search.params, budget)
        if attempt.answer is not None:  # its answer, wrapped into the limits, holds everything: done
            state = State(now=attempt.answer, best=attempt.answer, iterations=attempt.iterations)
            state.projected = engine.into_limits(search.start)[1]
            state.leading_path = np.vstack([attempt.path, attempt.answer.q])
            return state
    state = _lead(search, search.start, 0 if attempt is None else attempt.iterations)
    if attempt is not None and len(attempt.path):
        assert state.leading_path is not None  # _lead sets it
        state.leading_path = np.vstack([attempt.path, state.leading_path])
    return state


def _lead(search: Search, start: np.ndarray, spent: int) -> State:
    """The leading call from ``start``, ``spent`` iterations of the budget gone."""
    engine = search.engine
    lead = engine.lead(start, search.targets, search.tolerances, search.params, search.max_iterations - spent)
    if lead is None:  # no compiled leading call (a Python-side solver), or it failed
        q, projected = engine.into_limits(start)
        now = search.measured(q)
        return State(
            now=now, best=now, iterations=spent, projected=projected, leading_path=q.reshape(1, -1).copy()
        )
    # the start and the first calls, compiled in one: go on from where they stopped
    state = State(now=lead.now, best=lead.best, iterations=spent + lead.calls * engine.iterations_per_call)
    state.stalled, state.projected, state.leading_path = (
        lead.state == CallState.STALLED,
        lead.projected,
        lead.path,
    )
    return state


def iterate(search: Search, state: State) -> bool:
    """One compiled call from the current iterate; True when it stalled."""
    now = search.engine.run(state.now.q, search.targets, search.tolerances, search.params)
    state.iterations += search.engine.iterations_per_call
    if now.merit < state.best.merit:
        state.best = now
    progress = now.merit < STALL_RATIO * state.now.merit
    state.now = now
    state.path.append(now.q)
    return not (now.merit <= 1 or progress)


def null_motion_escape(search: Search, state: State) -> Outcome:
    """At a singular stall of the tool's position task: along the null motion, to the side with
    room in the limits (:func:`toolkit.ik.escape.escape_motion`)."""
    if search.tool_target is None or state.null_escapes >= MAX_NULL_ESCAPES:
        return Outcome.SKIPPED
    found = escape_motion(search.robot, state.now.q, search.tool_target)
    if found is None:
        return Outcome.SKIPPED
    state.null_escapes += 1
    direction, needed = found
    q = np.clip(state.now.q + needed * direction, search.robot.lower, search.robot.upper)
    note = f"singular stall at iteration {state.iterations}: moved {needed:.4g} along the null motion "
    state.move(search, q, note + _vec(direction))
    return Outcome.CONTINUE


def closed_form_restart(search: Search, state: State) -> Outcome:
    """Once: from the closed-form solution nearest the start; when there is none within the
    limits, the target is unreachable (the search goes on only for the nearest point) — for a
    pose, when that is a proof (:func:`closed_form_proves_unreachable`)."""
    target = search.closed_form_target
    if target is None or not search.use_closed_form or state.tried_closed_form:
        return Outcome.SKIPPED
    state.tried_closed_form = True
    robot = search.robot
    restart = nearest_closed_form_solution(robot, target, search.start, search.problem.constraints)
    if restart is None:
        if closed_form_proves_unreachable(robot, target, search.start):
            state.unreachable = True
            state.escapes.append(
                "closed form: no solution within the joint limits; looking for the nearest reachable point"
            )
        else:
            state.escapes.append("closed form: no solution within the joint limits at a singular pose")
        return Outcome.CONTINUE
    state.move(
        search,
        restart,
        f"stall at iteration {state.iterations}: restarted from the closed-form solution {_vec(restart)}",
    )
    return Outcome.CONTINUE


def spread_restart(search: Search, state: State) -> Outcome:
    """The next spread start (with its own unbounded attempt); the search ends when they run out."""
    if state.pending is None:
        state.pending = spread_starts(search.robot, search.restarts, search.problem.constraints)
    if not state.pending:
        return Outcome.STOP
    q = state.pending.pop(0).copy()
    state.restarts_tried += 1
    note = f"stall at iteration {state.iterations}: restart from {_vec(q)}"
    engine = search.engine
    if engine.rotates:  # the unbounded attempt from this start too
        budget = search.max_iterations - state.iterations
        attempt = engine.free_attempt(q, search.targets, search.tolerances, search.params, budget)
        state.iterations += attempt.iterations
        state.path.extend(attempt.path)
        if attempt.answer is not None:
            state.escapes.append(note)
            state.now = attempt.answer
            state.path.append(attempt.answer.q)
            return Outcome.CONTINUE
    state.move(search, q, note)
    return Outcome.CONTINUE


ESCAPES: tuple[Callable[[Search, State], Outcome], ...] = (
    null_motion_escape,
    closed_form_restart,
    spread_restart,
)
"""What a stall tries, in order: the first that applies moves the search on (or ends it)."""


def escape(search: Search, state: State) -> bool:
    """The first escape of :data:`ESCAPES` that applies; False when the search must end."""
    for strategy in ESCAPES:
        outcome = strategy(search, state)
        if outcome is not Outcome.SKIPPED:
            return outcome is Outcome.CONTINUE
    return False


def nearest_closed_form_solution(
    robot: Robot, target: np.ndarray, start: np.ndarray, constraints: Sequence[Constraint]
) -> np.ndarray | None:
    """The closed-form solution for ``target`` (the tool point, or the tool pose (4 × 4) for a
    family of the pose) that holds every constraint and lies nearest to ``start`` (where
    :func:`toolkit.solve_ik` restarts after a stall), or None."""
    reference = start.tolist()
    solutions = sorted(robot.ik(target, q_hint=start), key=lambda s: math.dist(s.tolist(), reference))
    return next((s for s in solutions if _holds(robot, s, constraints)), None)  # the nearest that holds


SINGULAR_RATIO = 1e-6
"""σ_min / σ_max of the pose Jacobian below this: a closed-form candidate may stand for a
continuum of solutions (a free joint took the hint)."""


def closed_form_proves_unreachable(robot: Robot, target: np.ndarray, start: np.ndarray) -> bool:
    """Whether "no closed-form solution within the constraints" proves ``target`` unreachable.

    For a point (the sheet's families), always: they give every solution. For a pose, when
    every candidate of the family (limits not applied) is regular: the solutions are then
    isolated and the family gives them all; at a singular pose a candidate stands for a
    continuum of solutions, of which it shows one (its free joint at the hint).
    """
    if target.shape != (4, 4):
        return True
    family = robot.closed_form
    assert family is not None  # asked only of an arm with a closed form
    with np.errstate(all="ignore"):
        candidates = family.solve(robot.description.params, target, start)
    for q in candidates:
        sigma = np.linalg.svd(robot.jacobian_pose(q), compute_uv=False)
        if not sigma[-1] > SINGULAR_RATIO * sigma[0]:
            return False
    return True


def _holds(robot: Robot, q: np.ndarray, constraints: Sequence[Constraint]) -> bool:
    return all(c.violation(robot, q) <= CONSTRAINT_TOL for c in constraints)


def spread_starts(robot: Robot, count: int, constraints: Sequence[Constraint]) -> list[np.ndarray]:
    """Deterministic starts spread over the limits, inside the constraints where a few draws
    find such points (uniform draws of a fixed seed), cached per robot and constraints."""

    def draw() -> tuple[np.ndarray, ...]:
        rng = np.random.default_rng(12345)
        starts: list[np.ndarray] = []
        for q in rng.uniform(robot.lower, robot.upper, size=(20 * count + 20, robot.dof)):
            if len(starts) == count:
                break
            if all(c.violation(robot, q) <= 0 for c in constraints):
                starts.append(q)
        fill = rng.uniform(robot.lower, robot.upper, size=(count - len(starts), robot.dof))
        return tuple(starts) + tuple(fill)

    key = ("ik_starts", count, tuple((c.shape_key(), c.parameter_values().tobytes()) for c in constraints))
    return list(robot.memo.get(key, draw))
