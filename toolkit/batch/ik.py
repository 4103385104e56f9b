"""Full IK of many targets: ``solve_ik_batch``, whose answers are :func:`toolkit.solve_ik`'s.

``solve_ik`` runs compiled calls of ITERATIONS_PER_CALL LM-QP iterations from the start
until every tolerance holds, and escapes a stall (a call that does not cut the merit by 10 %)
by a null motion, the closed form or restarts. The batch does the same in two parts:

0. *pose targets*: ``solve_ik``'s unbounded first attempt (the same iterations without the
   limits, the answer wrapped into them), mapped; a row it answers is finished.
1. *the common path, vectorised*: the same compiled functions, mapped over chunks of targets
   (one C call per chunk; threads run chunks at once, the calls releasing the GIL): the start
   and first calls of the loop (:func:`toolkit.ik.solve.leading_function`), then call after
   call for the targets still running, each target stepping exactly as ``solve_ik`` steps it,
   the merit computed by the same compiled code. A target done within its tolerance before
   any stall is finished: its q, error and iteration count are ``solve_ik``'s.
2. *a first stall*: where ``solve_ik`` restarts from the closed-form solution (a position
   task, a robot with a closed form, no null-motion escape), the batch makes the same
   decision and restart for all such targets at once (:mod:`toolkit.batch.restarts`), then
   goes on call by call, vectorised again.
3. *the stragglers*: a target that stalls otherwise or again, whose QP solve fails its KKT
   check, or that runs out of iterations is solved again by ``solve_ik`` itself from its
   start (same escapes, restarts and statuses), so its answer is ``solve_ik``'s by
   construction.

The targets are split into blocks (one thread or Dask task each); with ``client=`` the blocks
run on a Dask cluster, each worker rebuilding the robot from its description.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..ik.escape import escape_motions
from ..ik.qp import RESIDUAL_TOL
from ..ik.solve import (
    DEFAULT_RESTARTS,
    INFO,
    ITERATIONS_PER_CALL,
    MAX_ITERATIONS,
    MAX_RESTARTS,
    STALL_RATIO,
    CallState,
    default_problem,
    engine_for,
    solve_ik,
)
from ..robot import Robot
from ..validation import as_count, as_positive
from .chunks import as_budget, as_rows, as_workers, shared_mapped
from .kinematics import evaluate_rows, row_map
from .restarts import closed_form_restarts

STATUS_NAMES = ("converged", "not_found", "unreachable")
"""``status`` codes of :class:`IKBatchResult`: index into this tuple."""
STATUS_CODES = {name: code for code, name in enumerate(STATUS_NAMES)}
BLOCK = 4096
"""Most targets per task (one thread, or one Dask task); fewer when there are few targets, so that
every thread gets some (the answers do not depend on it)."""
CHUNKS = (128, 8)
"""Items per compiled call: full chunks of the first size, the rest in chunks of the second."""


@dataclass
class IKBatchResult:
    """Results of :func:`solve_ik_batch`, row k for target k.

    Attributes:
        q: Joint values found, (N, dof).
        converged: (N,) every tolerance held, within the limits and constraints.
        error: (N,) the position error ‖p(q) − p_target‖ [m].
        status: (N,) codes into ``STATUS_NAMES`` (converged, not_found, unreachable), as
            ``solve_ik``'s ``status``.
        iterations: (N,) QP iterations done.
        position: (N, 3) tool points at q [m, world].
        escaped: (N,) the target stalled and needed ``solve_ik``'s escapes (a closed-form restart
            made here, or ``solve_ik`` itself).
    """

    q: np.ndarray
    converged: np.ndarray
    error: np.ndarray
    status: np.ndarray
    iterations: np.ndarray
    position: np.ndarray
    escaped: np.ndarray

    def __len__(self) -> int:
        return int(self.q.shape[0])

    def status_names(self) -> list[str]:
        """``status`` as names."""
        return [STATUS_NAMES[c] for c in self.status]

    def __str__(self) -> str:
        n = len(self)
        counts = ", ".join(f"{int((self.status == c).sum()):,} {s}" for c, s in enumerate(STATUS_NAMES))
        worst = float(self.error[self.converged].max()) if self.converged.any() else float("nan")
        return (
            f"{n:,} targets: {counts} ({100 * self.converged.mean() if n else 0:.2f} % converged, worst "
            f"converged error {worst:.2e} m); {int(self.escaped.sum()):,} needed solve_ik's escapes"
        )


def _engine_and_functions(robot: Robot, pose: bool, solver: str, compile: bool):
    """The problem and engine ``solve_ik`` uses for these targets, and its leading, iteration
    and measure functions mapped over chunks (built as the engine builds them); and the unbounded
    first attempt's engine and leading function mapped, where ``solve_ik`` makes that attempt."""
    problem = default_problem(robot, "pose" if pose else "position")
    engine = engine_for(problem, solver, compile)
    key = ("ik_batch", problem.shape_key(), solver, engine.kind)  # robots of one structure share them
    leads = [shared_mapped(key + ("lead",), engine.leading_function, c, compile) for c in CHUNKS]
    runs = [shared_mapped(key + ("run",), engine.iterations_function, c, compile) for c in CHUNKS]
    measures = [shared_mapped(key + ("measure",), engine.measure_function, c, compile) for c in CHUNKS]
    free = engine.free() if engine.rotates else None
    frees = None
    if free is not None:
        frees = [shared_mapped(key + ("free_lead",), free.leading_function, c, compile) for c in CHUNKS]
    return problem, engine, leads, runs, measures, (free, frees)


def _ladder(functions, *inputs: np.ndarray) -> list[np.ndarray]:
    """Rows through full chunks of the larger map, the rest through the smaller (less padding)."""
    big, small = functions
    n = inputs[0].shape[0]
    cut = n - n % big.chunk
    parts = [big(*(x[a : a + big.chunk] for x in inputs)) for a in range(0, cut, big.chunk)]
    parts += [small(*(x[a : a + small.chunk] for x in inputs)) for a in range(cut, n, small.chunk)]
    return [np.concatenate(p) for p in zip(*parts)]


class _Calls:
    """``solve_ik``'s loop, call after call, on arrays of targets (updated in place): q,
    errors, merit, iterations and the tool position (NaN once q moved)."""

    def __init__(
        self, runs, flat, tolerances, params, max_iterations, q, errors, value, iterations, position
    ):
        self.runs, self.flat, self.tolerances, self.max_iterations = runs, flat, tolerances, max_iterations
        self.params = params
        self.q, self.errors, self.value, self.iterations, self.position = (
            q,
            errors,
            value,
            iterations,
            position,
        )

    def run(self, active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Calls for the ``active`` targets (none converged) until each converges, stalls, fails
        its solve's check or spends its budget. Returns (stalled, failed or spent) masks."""
        stalled = np.zeros_like(active)
        lost = active & (self.iterations >= self.max_iterations)  # no budget left
        active = active & ~lost
        while active.any():
            idx = np.flatnonzero(active)
            q_next, e_next, _, residual, new_value = _ladder(
                self.runs, self.q[idx], self.flat[idx], self.tolerances[idx], self.params[idx]
            )
            new_value = new_value[:, 0]
            self.iterations[idx] += ITERATIONS_PER_CALL
            failed = ~(residual[:, 0] <= RESIDUAL_TOL)
            progress = new_value < STALL_RATIO * self.value[idx]
            self.q[idx], self.errors[idx], self.value[idx] = q_next, e_next, new_value
            self.position[idx] = np.nan
            done = (new_value <= 1) & ~failed
            spent = self.iterations[idx] >= self.max_iterations
            stalled[idx[~done & ~failed & ~progress]] = True
            lost[idx[failed | (~done & progress & spent)]] = True
            active[:] = False
            active[idx[~done & ~failed & progress & ~spent]] = True
        return stalled, lost


class _Block:
    """One block of targets on ``solve_ik``'s common path, vectorised: its engine and mapped
    functions, the flat targets, tolerances, numbers and budgets per row, and the arrays the
    phases update (q, errors, merit, iterations, tool positions — NaN once q moved)."""

    def __init__(self, robot: Robot, targets: np.ndarray, q0: np.ndarray, options: dict) -> None:
        self.robot, self.targets, self.q0, self.options = robot, targets, q0, options
        self.pose, self.compile = targets.ndim == 3, options["compile"]
        n = self.n = targets.shape[0]
        self.problem, self.engine, self.leads, self.runs, self.measures, (self.free, self.frees) = (
            _engine_and_functions(robot, self.pose, options["solver"], self.compile)
        )
        self.flat = np.empty((n, self.problem.target_size)) if self.pose else targets
        for k in range(n) if self.pose else ():  # the targets vector, as solve_ik writes it
            self.problem.write_targets(targets[k], self.flat[k])
        self.tolerances = np.tile(self.engine.tolerances(options["tol"], options["tol_rotation"]), (n, 1))
        self.params = np.tile(self.problem.values(), (n, 1))
        self.budget = np.full((n, 1), float(options["max_iterations"]))

    def free_attempts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``IKEngine.free_attempt`` for every row: (accepted (N,), the accepted rows' q, errors and
        merit, iterations spent (N,))."""
        engine, free = self.engine, self.free
        (lead,) = _ladder(
            self.frees,
            self.q0,
            self.flat,
            self.tolerances,
            self.budget,
            self.params[:, : engine.free_param_size],
        )
        info, q = lead[:, free.layout.info], lead[:, free.layout.q_now]
        calls = info[:, INFO["calls"]]
        done = np.where(np.isfinite(calls), calls, 0.0)  # a failed call: none (as solve_ik)
        spent = done.astype(np.int32) * free.iterations_per_call
        wrapped, inside = self.robot.wrap_into_limits_rows(q)  # (the batch's constraints have the limits)
        accepted = (info[:, INFO["state"]] == CallState.CONVERGED) & inside
        idx = np.flatnonzero(accepted)
        errors, merit = np.zeros((0, len(engine.parts))), np.zeros(0)
        if len(idx):
            errors, _, merit = _ladder(
                self.measures, wrapped[idx], self.flat[idx], self.tolerances[idx], self.params[idx]
            )
            merit = merit[:, 0]
            good = merit <= 1
            accepted[idx[~good]] = False
            errors, merit = errors[good], merit[good]
        return accepted, wrapped[accepted], errors, merit, spent

    def leading(self) -> np.ndarray:
        """The unbounded attempts (where ``solve_ik`` makes them), then the start and the first
        calls of the loop; sets q, errors, position, merit and iterations; returns each row's
        :class:`CallState` (a converged row's answer is its last iterate)."""
        n, at = self.n, self.engine.layout
        accepted, spent = np.zeros(n, bool), np.zeros(n, np.int32)
        if self.free is not None:
            accepted, q_free, errors_free, merit_free, spent = self.free_attempts()
        lead = np.full((n, at.path.stop), np.nan)
        rest = np.flatnonzero(~accepted)
        if len(rest):
            budget = self.budget[rest] - spent[rest, None]
            (lead[rest],) = _ladder(
                self.leads, self.q0[rest], self.flat[rest], self.tolerances[rest], budget, self.params[rest]
            )
        info = lead[:, at.info]
        self.q, self.errors, self.position = lead[:, at.q_now], lead[:, at.errors], lead[:, at.position]
        state_at, calls_at, merit_at = INFO["state"], INFO["calls"], INFO["merit"]
        if accepted.any():  # answered by the unbounded attempt: converged there
            info[accepted, state_at], info[accepted, calls_at], info[accepted, merit_at] = (
                CallState.CONVERGED,
                0.0,
                merit_free,
            )
            self.q[accepted], self.errors[accepted] = q_free, errors_free
        self.value = info[:, merit_at]
        self.iterations = info[:, calls_at].astype(np.int32) * ITERATIONS_PER_CALL + spent
        return info[:, state_at]

    def calls(self) -> _Calls:
        return _Calls(
            self.runs,
            self.flat,
            self.tolerances,
            self.params,
            self.options["max_iterations"],
            self.q,
            self.errors,
            self.value,
            self.iterations,
            self.position,
        )

    def restart_stalled(self, stalled: np.ndarray) -> np.ndarray:
        """``solve_ik``'s first stall for all the ``stalled`` rows at once: where its null-motion
        escape does not apply, its closed-form restart; returns the rows restarted (their merit
        measured again), the others are left to ``solve_ik``."""
        restarted = np.zeros(self.n, bool)
        robot = self.robot
        if self.pose or not self.options["use_closed_form"] or robot.closed_form_target != "position":
            return restarted
        if not stalled.any():
            return restarted
        idx = np.flatnonzero(stalled)
        positions = lambda rows: evaluate_rows(robot, ("position",), rows, self.compile)[0]  # noqa: E731
        (J,) = evaluate_rows(robot, ("jacobian",), self.q[idx], self.compile)
        _, _, escapes = escape_motions(robot, self.q[idx], self.targets[idx], positions, J)
        idx = idx[~escapes]
        restart, found = closed_form_restarts(
            robot, self.targets[idx], self.q0[idx], self.problem.constraints, self.compile
        )
        self.q[idx[found]], restarted[idx[found]] = restart[found], True
        if restarted.any():
            idx = np.flatnonzero(restarted)
            self.errors[idx], _, merit = _ladder(
                self.measures, self.q[idx], self.flat[idx], self.tolerances[idx], self.params[idx]
            )
            self.value[idx], self.position[idx] = merit[:, 0], np.nan
        return restarted

    def write(self, out: dict, rows: np.ndarray) -> None:
        """The answers of ``rows`` (every tolerance held there) into ``out``."""
        parts = self.engine.parts
        first = next((i for i, (k, kind) in enumerate(parts) if k == 0 and kind == "position"), 0)
        out["q"][rows] = self.q[rows]
        out["converged"][rows] = True
        out["error"][rows] = self.errors[rows, first]
        out["iterations"][rows] = self.iterations[rows]
        out["position"][rows] = self.position[rows]
        unknown = rows & np.isnan(self.position[:, 0])
        if unknown.any():
            (out["position"][unknown],) = evaluate_rows(
                self.robot, ("position",), self.q[unknown], self.compile
            )


def _common_path(robot: Robot, targets: np.ndarray, q0: np.ndarray, options: dict, out: dict) -> np.ndarray:
    """The rows ``solve_ik`` solves without escapes (or with its first closed-form restart),
    vectorised and written into ``out``; returns the rows left to ``solve_ik`` itself."""
    block = _Block(robot, targets, q0, options)
    state = block.leading()
    calls = block.calls()
    straggler = state == CallState.FAILED
    stalled = state == CallState.STALLED
    new_stalls, lost = calls.run(state == CallState.RUNNING)  # the rows still running, call by call
    straggler |= lost
    stalled |= new_stalls
    restarted = block.restart_stalled(stalled)
    straggler |= stalled & ~restarted  # a null-motion escape, or no closed form: solve_ik does it all
    if restarted.any():
        new_stalls, lost = calls.run(restarted & (block.value > 1))
        straggler |= new_stalls | lost  # a second stall: solve_ik's further escapes
    out["escaped"] |= restarted
    # a row whose answer is not finite (an absurd target): solve_ik says what is wrong
    straggler |= ~(np.isfinite(block.q).all(axis=1) & np.isfinite(block.errors).all(axis=1))
    block.write(out, ~straggler)
    return straggler


def _stragglers(robot: Robot, targets: np.ndarray, q0: np.ndarray, options: dict, out: dict, rows) -> None:
    """``solve_ik`` itself for ``rows`` (same escapes, restarts and statuses), into ``out``."""
    keys = ("tol", "max_iterations", "solver", "use_closed_form", "restarts", "compile", "tol_rotation")
    for k in np.flatnonzero(rows):
        try:
            result = solve_ik(robot, targets[k], q0[k], **{key: options[key] for key in keys})
        except InputError:  # this row's own problem: reported with its index by the caller
            out["refused"][k] = True
            continue
        out["q"][k] = result.q
        out["converged"][k] = result.converged
        out["error"][k] = result.error
        out["status"][k] = STATUS_CODES[result.status]
        out["iterations"][k] = result.iterations
        out["position"][k] = result.position
        out["escaped"][k] = True


def _ik_task(robot: Robot, targets: np.ndarray, q0: np.ndarray, options: dict) -> dict:
    """Solve one block of targets (N, 3) or (N, 4, 4) from starts (N, dof)."""
    n = targets.shape[0]
    out = {
        "q": np.empty((n, robot.dof)),
        "converged": np.zeros(n, bool),
        "error": np.empty(n),
        "status": np.zeros(n, np.int8),
        "iterations": np.zeros(n, np.int32),
        "position": np.empty((n, 3)),
        "escaped": np.zeros(n, bool),
        "refused": np.zeros(n, bool),
    }
    in_graph = options["solver"] in ("auto", "casadi", "enumerate", "active_set", "qrqp")
    straggler = _common_path(robot, targets, q0, options, out) if in_graph and n else np.ones(n, bool)
    _stragglers(robot, targets, q0, options, out, straggler)
    return out


def _shape(value: object) -> tuple[int, ...]:
    """``np.shape(value)``, or () for a ragged or odd value (then refused by as_rows)."""
    try:
        return np.shape(value)
    except (TypeError, ValueError):
        return ()


def _as_targets(targets, budget: int) -> np.ndarray:
    width = (4, 4) if len(_shape(targets)) == 3 else 3
    return as_rows(targets, width, "targets", budget)


def solve_ik_batch(
    robot: Robot,
    targets,
    q0s=None,
    client: object = None,
    *,
    tol: float = 1e-9,
    max_iterations: int = 300,
    solver: str = "auto",
    use_closed_form: bool = True,
    restarts: int = DEFAULT_RESTARTS,
    compile: bool = True,
    tol_rotation: float = 1e-8,
    workers: int | None = None,
    memory_budget: int | None = None,
) -> IKBatchResult:
    """Full IK of many targets, each answer that of ``solve_ik(robot, targets[k], q0s[k], ...)``.

    Args:
        robot: The arm.
        targets: Tool points (N, 3) [m, world], or world ← tool transforms (N, 4, 4).
        q0s: Starts (N, dof), one start (dof,) for all, or None (the middle of the limits).
        client: None (threads of this process), a ``distributed.Client``, a scheduler address
            (``"tcp://host:8786"``) or ``"local"`` (a LocalCluster for this call).
        tol, max_iterations, solver, use_closed_form, restarts, compile, tol_rotation: as
            :func:`toolkit.solve_ik`.
        workers: In-process threads (default: one per core).
        memory_budget: Bytes the results may take [B] (default 512 MiB).

    Returns:
        An :class:`IKBatchResult` of arrays.

    Raises:
        InputError: for bad targets, starts or options (one line naming the argument).
    """
    budget = as_budget(memory_budget)
    targets = _as_targets(targets, budget)
    n = targets.shape[0]
    q0 = _starts(robot, q0s, n, budget)
    options = {
        "tol": as_positive(tol, "tol"),
        "tol_rotation": as_positive(tol_rotation, "tol_rotation"),
        "max_iterations": as_count(max_iterations, "max_iterations", minimum=1, maximum=MAX_ITERATIONS),
        "restarts": as_count(restarts, "restarts", maximum=MAX_RESTARTS),
        "solver": str(solver),
        "use_closed_form": bool(use_closed_form),
        "compile": bool(compile),
    }
    if n:  # a bad solver name fails here, in one line, before any work is shipped
        solve_ik(robot, targets[0], q0[0], **options)
    out = row_map(
        robot,
        _ik_task,
        [targets, q0],
        (options,),
        workers=workers,
        client=client,
        memory_budget=memory_budget,
        task_rows=max(64, min(BLOCK, -(-n // (2 * as_workers(workers))))),  # every thread gets work
        what="targets",
    )
    _say_refused(robot, targets, q0, options, out.pop("refused", np.zeros(0, bool)))
    return IKBatchResult(**out) if out else _empty(robot)


def _starts(robot: Robot, q0s, n: int, budget: int) -> np.ndarray:
    """The starts (n, dof): the middle of the limits, one start for all, or one per target (their
    row count checked against the memory budget before any copy)."""
    if q0s is None:
        return np.broadcast_to((robot.lower + robot.upper) / 2, (n, robot.dof)).copy()
    if len(_shape(q0s)) == 1:
        return np.broadcast_to(as_rows(q0s, robot.dof, "q0s")[0], (n, robot.dof)).copy()
    q0 = as_rows(q0s, robot.dof, "q0s", budget)
    if q0.shape[0] != n:
        raise InputError(f"expected {n} starts (one per target), got {q0.shape[0]}", field="q0s")
    return q0


def _say_refused(robot: Robot, targets, q0, options: dict, refused: np.ndarray) -> None:
    """For the first refused row, what solve_ik says of it, with the row's index."""
    if refused.any():
        k = int(np.flatnonzero(refused)[0])
        try:
            solve_ik(robot, targets[k], q0[k], **options)
        except InputError as exc:
            raise InputError(f"row {k}: {exc.message}", field="targets") from None


def _empty(robot: Robot) -> IKBatchResult:
    z = np.zeros(0)
    return IKBatchResult(
        np.zeros((0, robot.dof)),
        z.astype(bool),
        z,
        z.astype(np.int8),
        z.astype(np.int32),
        np.zeros((0, 3)),
        z.astype(bool),
    )
