"""``solve_ik``'s loop on arrays of targets: every row steps, stalls and escapes as
:func:`toolkit.solve_ik` does, the compiled functions mapped over the rows.

``solve_ik`` (:mod:`toolkit.ik.solve.strategies`) begins (the closed form first for a pose of an
arm with a closed form of the pose, else the unbounded first attempt for rotating tasks, then
the leading call), makes compiled calls until a call does not cut the merit by STALL_RATIO (a
stall), and escapes a stall by the first of: a null motion (a position task at a singular
configuration, at most MAX_NULL_ESCAPES), the closed-form restart (once), the next spread
restart (with its own unbounded attempt for rotating tasks); it ends when every tolerance
holds, the budget is spent or the restarts run out, and answers with the best iterate.

:class:`BatchSearch` keeps that state per row (the current and the best iterate, iterations,
escapes made, restarts tried, the closed form's verdict) and runs the same steps for all the
rows at each stage: one mapped call for every row that iterates, one escape for every row that
stalled. A row whose compiled solve fails its KKT check (``solve_ik`` then iterates with a
Python-side QP) or whose answer is not finite is left to ``solve_ik`` itself (``serial``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..ik.escape import escape_motions
from ..ik.formulation import Problem
from ..ik.qp import RESIDUAL_TOL
from ..ik.solve import INFO, ITERATIONS_PER_CALL, STALL_RATIO, CallState, default_problem, engine_for
from ..ik.solve.strategies import MAX_NULL_ESCAPES, closed_form_proves_unreachable, spread_starts
from ..ik.tasks import ROTATION_TOL, PoseTask
from ..reach import reach_shell
from ..robot import Robot
from .chunks import MappedFunction, shared_mapped
from .kinematics import evaluate_rows
from .restarts import closed_form_restarts

CHUNKS = (128, 8)
"""Items per compiled call: full chunks of the first size, the rest in chunks of the second."""
STATUS_NAMES = ("converged", "not_found", "unreachable")
"""``status`` codes of :class:`toolkit.batch.ik.IKBatchResult`: index into this tuple."""


def engine_and_functions(robot: Robot, pose: bool, solver: str, compiled: bool):
    """The problem and engine ``solve_ik`` uses for these targets, and its leading, iteration
    and measure functions mapped over chunks (built as the engine builds them); and the unbounded
    first attempt's engine and leading function mapped, where ``solve_ik`` makes that attempt."""
    problem = default_problem(robot, "pose" if pose else "position")
    engine = engine_for(problem, solver, compiled)
    key = ("ik_batch", problem.shape_key(), solver, engine.kind)  # robots of one structure share them
    leads = [shared_mapped(key + ("lead",), engine.leading_function, c, compiled) for c in CHUNKS]
    runs = [shared_mapped(key + ("run",), engine.iterations_function, c, compiled) for c in CHUNKS]
    measures = [shared_mapped(key + ("measure",), engine.measure_function, c, compiled) for c in CHUNKS]
    free = engine.free() if engine.rotates else None
    frees = None
    if free is not None:
        frees = [shared_mapped(key + ("free_lead",), free.leading_function, c, compiled) for c in CHUNKS]
    return problem, engine, leads, runs, measures, (free, frees)


def flat_targets(problem: Problem, poses: np.ndarray) -> np.ndarray:
    """The flat target vectors (N, target_size) of poses (N, 4, 4), as ``solve_ik`` writes each
    (:meth:`Problem.write_targets`): for a lone pose task its rotation by columns, then its
    origin, on arrays. A row not clearly a rotation (a gap over half of ROTATION_TOL, det R
    under ½, another last row) and any other task set go row by row through
    ``write_targets``, which decides and says what is wrong."""
    n = len(poses)
    flat = np.empty((n, problem.target_size))
    rows: Sequence[int] | np.ndarray = range(n)
    if len(problem.tasks) == 1 and isinstance(problem.tasks[0], PoseTask) and problem.target_size == 12:
        R = poses[:, :3, :3]
        flat[:, :9], flat[:, 9:] = R.transpose(0, 2, 1).reshape(n, 9), poses[:, :3, 3]
        with np.errstate(all="ignore"):  # NaN or huge rows: not clear, row by row
            gap = np.abs(np.einsum("nki,nkj->nij", R, R) - np.eye(3)).max(axis=(1, 2))
            clear = (gap <= ROTATION_TOL / 2) & (np.linalg.det(R) > 0.5)
        clear &= (poses[:, 3] == (0.0, 0.0, 0.0, 1.0)).all(axis=1) & np.isfinite(flat).all(axis=1)
        rows = np.flatnonzero(~clear)
    for k in rows:
        try:
            problem.write_targets(poses[k], flat[k])
        except InputError as exc:  # the row, as solve_ik_batch names a bad row
            raise InputError(f"row {k}: {exc.message}", field="targets") from None
    return flat


def ladder(functions: Sequence[MappedFunction], *inputs: np.ndarray) -> list[np.ndarray]:
    """Rows through full chunks of the larger map, the rest through the smaller (less padding)."""
    big, small = functions
    n = inputs[0].shape[0]
    cut = n - n % big.chunk
    parts = [big(*(x[a : a + big.chunk] for x in inputs)) for a in range(0, cut, big.chunk)]
    parts += [small(*(x[a : a + small.chunk] for x in inputs)) for a in range(cut, n, small.chunk)]
    return [np.concatenate(p) for p in zip(*parts)]


@dataclass
class Iterates:
    """One point of the search per row: q (N, n), the tasks' error norms (N, m), the merit (N,)
    and the tool point (N, 3) [m], NaN until known (as ``Iterate.position`` is None)."""

    q: np.ndarray
    errors: np.ndarray
    merit: np.ndarray
    position: np.ndarray

    @classmethod
    def empty(cls, n: int, dof: int, m: int) -> Iterates:
        nan = np.nan
        return cls(np.full((n, dof), nan), np.full((n, m), nan), np.full(n, np.inf), np.full((n, 3), nan))

    def set(
        self,
        rows: np.ndarray,
        q: np.ndarray,
        errors: np.ndarray,
        merit: np.ndarray,
        position: np.ndarray | None = None,
    ) -> None:
        """Rows ``rows`` become these points (their tool point unknown unless given)."""
        self.q[rows], self.errors[rows], self.merit[rows] = q, errors, merit
        self.position[rows] = np.nan if position is None else position

    def take(self, rows: np.ndarray, other: Iterates) -> None:
        """Rows ``rows`` become ``other``'s."""
        self.set(rows, other.q[rows], other.errors[rows], other.merit[rows], other.position[rows])


class BatchSearch:
    """``solve_ik``'s search for one block of targets (N, 3) or (N, 4, 4) from starts (N, dof),
    on arrays: see the module docstring. :meth:`run` makes the whole search; :meth:`write` puts
    the answers of the rows it finished into ``solve_ik_batch``'s arrays."""

    def __init__(self, robot: Robot, targets: np.ndarray, q0: np.ndarray, options: dict) -> None:
        self.robot, self.targets, self.q0, self.options = robot, targets, q0, options
        self.pose, self.compiled = targets.ndim == 3, options["compiled"]
        n = self.n = targets.shape[0]
        self.problem, self.engine, self.leads, self.runs, self.measures, (self.free, self.frees) = (
            engine_and_functions(robot, self.pose, options["solver"], self.compiled)
        )
        self.flat = flat_targets(self.problem, targets) if self.pose else targets
        self.tolerances = np.tile(self.engine.tolerances(options["tol"], options["tol_rotation"]), (n, 1))
        self.params = np.tile(self.problem.values(), (n, 1))
        self.max_iterations = options["max_iterations"]
        m = len(self.engine.parts)
        self.now, self.best = Iterates.empty(n, robot.dof, m), Iterates.empty(n, robot.dof, m)
        self.iterations = np.zeros(n, np.int64)
        self.null_escapes, self.restarts_tried = np.zeros(n, np.int64), np.zeros(n, np.int64)
        self.stalled, self.ended, self.serial = np.zeros(n, bool), np.zeros(n, bool), np.zeros(n, bool)
        self.escaped, self.tried_closed_form = np.zeros(n, bool), np.zeros(n, bool)
        self.unreachable = np.zeros(n, bool)

    # -- the search ----------------------------------------------------------------------
    def run(self) -> None:
        """The whole search: begin, then calls and escapes until every row has ended (or is
        left to ``solve_ik``)."""
        self.begin()
        while True:
            self.calls()
            if not self.stalled.any():
                return
            self.escape()

    def begin(self) -> None:
        """``begin`` for every row: the closed form first, the unbounded first attempts, the
        leading calls (from the closed-form solution where the closed form first did not end)."""
        start, skip_free, done = self.closed_form_first()
        spent = np.zeros(self.n, np.int64)
        rows = np.flatnonzero(~done & ~skip_free)
        if self.free is not None and len(rows):
            accepted, q, errors, merit, used = self.free_attempts(rows, start[rows])
            spent[rows] = used
            answered = rows[accepted]
            self.now.set(answered, q, errors, merit)
            self.best.take(answered, self.now)
            self.iterations[answered] = used[accepted]
            done[answered] = True
        rows = np.flatnonzero(~done)
        if len(rows):
            self.lead(rows, start[rows], spent[rows])

    def closed_form_first(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``closed_form_first`` for every row: (the leading call's starts (N, dof), the rows that
        skip the unbounded attempt (the closed form's solution is their start), the rows done)."""
        n, robot = self.n, self.robot
        start, skip, done = self.q0.copy(), np.zeros(n, bool), np.zeros(n, bool)
        if not (self.pose and self.options["use_closed_form"] and robot.closed_form_target == "pose"):
            return start, skip, done
        q, found = closed_form_restarts(robot, self.targets, self.q0, self.problem.constraints, self.compiled)
        rows = np.flatnonzero(found)
        self.tried_closed_form[rows] = True
        if len(rows):
            errors, _, merit = ladder(
                self.measures, q[rows], self.flat[rows], self.tolerances[rows], self.params[rows]
            )
            good = merit[:, 0] <= 1
            answered = rows[good]
            self.now.set(answered, q[answered], errors[good], merit[good, 0])
            self.best.take(answered, self.now)
            done[answered] = True
            start[rows[~good]], skip[rows[~good]] = q[rows[~good]], True
        return start, skip, done

    def free_attempts(self, rows: np.ndarray, starts: np.ndarray):
        """``IKEngine.free_attempt`` from ``starts`` for ``rows`` (their budget what is left):
        (accepted (k,), the accepted rows' q, errors and merit, iterations spent (k,))."""
        engine, free = self.engine, self.free
        budget = (self.max_iterations - self.iterations[rows]).astype(float)[:, None]
        flat, tolerances, params = self.flat[rows], self.tolerances[rows], self.params[rows]
        (lead,) = ladder(self.frees, starts, flat, tolerances, budget, params[:, : engine.free_param_size])
        info, q = lead[:, free.layout.info], lead[:, free.layout.q_now]
        calls = info[:, INFO["calls"]]
        spent = np.where(np.isfinite(calls), calls, 0.0).astype(np.int64) * free.iterations_per_call
        wrapped, inside = self.robot.wrap_into_limits_rows(q)  # (the batch's constraints have the limits)
        accepted = (info[:, INFO["state"]] == CallState.CONVERGED) & inside
        idx = np.flatnonzero(accepted)
        errors, merit = np.zeros((0, len(engine.parts))), np.zeros(0)
        if len(idx):
            errors, _, merit = ladder(self.measures, wrapped[idx], flat[idx], tolerances[idx], params[idx])
            good = merit[:, 0] <= 1
            accepted[idx[~good]] = False
            errors, merit = errors[good], merit[good, 0]
        return accepted, wrapped[accepted], errors, merit, spent

    def lead(self, rows: np.ndarray, starts: np.ndarray, spent: np.ndarray) -> None:
        """The leading calls of ``rows`` from ``starts`` (``spent`` iterations gone): their
        current and best iterates, iterations, stalls; a failed call goes to ``solve_ik``."""
        at = self.engine.layout
        budget = (self.max_iterations - spent).astype(float)[:, None]
        (lead,) = ladder(
            self.leads, starts, self.flat[rows], self.tolerances[rows], budget, self.params[rows]
        )
        info = lead[:, at.info]
        state = info[:, INFO["state"]]
        self.now.set(
            rows, lead[:, at.q_now], lead[:, at.errors], info[:, INFO["merit"]], lead[:, at.position]
        )
        self.best.set(
            rows,
            lead[:, at.best_q],
            lead[:, at.best_errors],
            info[:, INFO["best_merit"]],
            lead[:, at.best_position],
        )
        converged = rows[state == CallState.CONVERGED]  # the loop stopped at its first merit ≤ 1
        self.best.take(converged, self.now)
        calls = np.where(np.isfinite(info[:, INFO["calls"]]), info[:, INFO["calls"]], 0.0)
        self.iterations[rows] = spent + calls.astype(np.int64) * ITERATIONS_PER_CALL
        self.stalled[rows[state == CallState.STALLED]] = True
        self.serial[rows[~np.isin(state, (CallState.CONVERGED, CallState.STALLED, CallState.RUNNING))]] = True

    def calls(self) -> None:
        """Compiled calls for every row that iterates, until each converges, stalls or spends
        its budget."""
        while True:
            idle = ~(self.ended | self.serial | self.stalled)
            running = idle & (self.now.merit > 1) & (self.iterations < self.max_iterations)
            self.ended |= idle & ~running
            rows = np.flatnonzero(running)
            if not len(rows):
                return
            self.call(rows)

    def call(self, rows: np.ndarray) -> None:
        """One compiled call for ``rows`` (``iterate``)."""
        q, errors, _, residual, merit = ladder(
            self.runs, self.now.q[rows], self.flat[rows], self.tolerances[rows], self.params[rows]
        )
        merit = merit[:, 0]
        self.iterations[rows] += ITERATIONS_PER_CALL
        failed = ~(residual[:, 0] <= RESIDUAL_TOL)  # solve_ik iterates with a Python-side QP there
        self.serial[rows[failed]] = True
        keep = ~failed
        rows, q, errors, merit = rows[keep], q[keep], errors[keep], merit[keep]
        better = merit < self.best.merit[rows]
        progress = merit < STALL_RATIO * self.now.merit[rows]
        self.now.set(rows, q, errors, merit)
        self.best.take(rows[better], self.now)
        self.stalled[rows[~((merit <= 1) | progress)]] = True

    # -- the escapes ---------------------------------------------------------------------
    def escape(self) -> None:
        """One escape for every stalled row, the first of ``solve_ik``'s that applies."""
        rows = np.flatnonzero(self.stalled)
        self.stalled[rows] = False
        self.escaped[rows] = True
        rows = self.null_motion(rows)
        rows = self.closed_form_restart(rows)
        self.spread_restart(rows)

    def move(self, rows: np.ndarray, q: np.ndarray) -> None:
        """``State.move``: rows jump to q (measured; the best iterate unchanged)."""
        if len(rows):
            errors, _, merit = ladder(
                self.measures, q, self.flat[rows], self.tolerances[rows], self.params[rows]
            )
            self.now.set(rows, q, errors, merit[:, 0])

    def null_motion(self, rows: np.ndarray) -> np.ndarray:
        """``null_motion_escape`` for ``rows``; returns the rows it does not apply to."""
        if self.pose:
            return rows
        rows_ = rows[self.null_escapes[rows] < MAX_NULL_ESCAPES]
        if not len(rows_):
            return rows
        robot, q = self.robot, self.now.q[rows_]
        positions = lambda x: evaluate_rows(robot, ("position",), x, self.compiled)[0]  # noqa: E731
        (J,) = evaluate_rows(robot, ("jacobian",), q, self.compiled)
        directions, needed, found = escape_motions(robot, q, self.targets[rows_], positions, J)
        moved = rows_[found]
        self.null_escapes[moved] += 1
        self.move(
            moved, np.clip(q[found] + needed[found, None] * directions[found], robot.lower, robot.upper)
        )
        return np.setdiff1d(rows, moved)

    def closed_form_restart(self, rows: np.ndarray) -> np.ndarray:
        """``closed_form_restart`` for ``rows``; returns the rows it does not apply to."""
        kind = self.robot.closed_form_target
        if kind is None or (kind == "pose") != self.pose or not self.options["use_closed_form"]:
            return rows
        tried = rows[~self.tried_closed_form[rows]]
        self.tried_closed_form[tried] = True
        q, found = closed_form_restarts(
            self.robot, self.targets[tried], self.q0[tried], self.problem.constraints, self.compiled
        )
        self.move(tried[found], q[found])
        for k in tried[~found]:  # none within the limits: a proof of unreachability?
            self.unreachable[k] = closed_form_proves_unreachable(self.robot, self.targets[k], self.q0[k])
        return np.setdiff1d(rows, tried)

    def spread_restart(self, rows: np.ndarray) -> None:
        """``spread_restart`` for ``rows``: the next spread start (with its unbounded attempt when
        the tasks rotate); rows whose restarts ran out end."""
        starts = np.array(spread_starts(self.robot, self.options["restarts"], self.problem.constraints))
        left = rows[self.restarts_tried[rows] < len(starts)]
        self.ended[np.setdiff1d(rows, left)] = True
        if not len(left):
            return
        q = starts[self.restarts_tried[left]].reshape(len(left), -1)
        self.restarts_tried[left] += 1
        if self.free is not None:
            accepted, wrapped, errors, merit, spent = self.free_attempts(left, q)
            self.iterations[left] += spent
            self.now.set(left[accepted], wrapped, errors, merit)
            left, q = left[~accepted], q[~accepted]
        self.move(left, q)

    # -- the answers ---------------------------------------------------------------------
    def write(self, out: dict) -> np.ndarray:
        """The answers (the best iterate where it beats the last) of the rows not left to
        ``solve_ik`` into ``out``; returns the rows left to it (those and the non-finite ones)."""
        answer = Iterates(
            self.now.q.copy(), self.now.errors.copy(), self.now.merit.copy(), self.now.position.copy()
        )
        best = np.flatnonzero(self.best.merit < self.now.merit)
        answer.take(best, self.best)
        parts = self.engine.parts
        first = next((i for i, (k, kind) in enumerate(parts) if k == 0 and kind == "position"), 0)
        serial = self.serial | ~(np.isfinite(answer.q).all(axis=1) & np.isfinite(answer.errors).all(axis=1))
        rows = ~serial
        unknown = rows & np.isnan(answer.position[:, 0])
        if unknown.any():
            (answer.position[unknown],) = evaluate_rows(
                self.robot, ("position",), answer.q[unknown], self.compiled
            )
        converged = answer.merit <= 1
        out["q"][rows], out["converged"][rows] = answer.q[rows], converged[rows]
        out["error"][rows], out["iterations"][rows] = answer.errors[rows, first], self.iterations[rows]
        out["position"][rows], out["escaped"][rows] = answer.position[rows], self.escaped[rows]
        out["status"][rows] = STATUS_NAMES.index("converged")
        for k in np.flatnonzero(rows & ~converged):
            out["status"][k] = self._status(int(k))
        return serial

    def _status(self, k: int) -> int:
        """The status code of row k, not converged (``driver._status``)."""
        if self.unreachable[k]:
            return STATUS_NAMES.index("unreachable")
        point = self.flat[k, 9:12] if self.pose else self.flat[k, :3]
        excluded = reach_shell(self.robot).excludes(point, margin=self.options["tol"])
        return STATUS_NAMES.index("unreachable" if excluded else "not_found")
