"""Full IK of many targets: ``solve_ik_batch``, whose answers are :func:`toolkit.solve_ik`'s.

``solve_ik`` begins (the closed form first for a pose of an arm with a closed form of the pose,
the unbounded first attempt for rotating tasks, the leading call), runs compiled calls of
ITERATIONS_PER_CALL LM-QP iterations until every tolerance holds, and escapes a stall (a call
that does not cut the merit by 10 %) by a null motion, the closed form or a spread restart. The
batch makes the same search on arrays (:class:`toolkit.batch.ik_loop.BatchSearch`): the same
compiled functions mapped over chunks of targets (one C call per chunk; threads run blocks at
once, the calls releasing the GIL), every row stepping, stalling and escaping exactly as
``solve_ik`` steps it, so its q, error, status and iteration count are ``solve_ik``'s. A row
whose QP solve fails its KKT check (``solve_ik`` then iterates with a Python-side QP) or whose
answer is not finite is solved again by ``solve_ik`` itself from its start.

The targets are split into blocks (one thread or Dask task each); with ``client=`` the blocks
run on a Dask cluster, each worker rebuilding the robot from its description.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..ik.solve import (
    DEFAULT_MAX_ITERATIONS,
    DEFAULT_RESTARTS,
    MAX_ITERATIONS,
    MAX_RESTARTS,
    default_problem,
    engine_for,
    solve_ik,
)
from ..qp.solvers import is_in_graph
from ..robot import Robot
from ..validation import as_count, as_positive
from .chunks import as_budget, as_rows, as_workers
from .ik_loop import STATUS_NAMES, BatchSearch
from .kinematics import row_map

STATUS_CODES = {name: code for code, name in enumerate(STATUS_NAMES)}
BLOCK = 4096
"""Most targets per task (one thread, or one Dask task); fewer when there are few targets, so that
every thread gets some (the answers do not depend on it)."""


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
        escaped: (N,) the target stalled and needed ``solve_ik``'s escapes (null motions,
            closed-form and spread restarts, made here on arrays), or was solved by ``solve_ik``
            itself (a compiled QP that failed its check).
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


def _stragglers(
    robot: Robot, targets: np.ndarray, q0: np.ndarray, options: dict, out: dict, rows: np.ndarray
) -> None:
    """``solve_ik`` itself for ``rows`` (same escapes, restarts and statuses), into ``out``."""
    keys = ("tol", "max_iterations", "solver", "use_closed_form", "restarts", "compiled", "tol_rotation")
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
    in_graph = is_in_graph(options["solver"])
    serial = np.ones(n, bool)
    if in_graph and n:
        search = BatchSearch(robot, targets, q0, options)
        search.run()
        serial = search.write(out)
    _stragglers(robot, targets, q0, options, out, serial)
    return out


def _shape(value: Any) -> tuple[int, ...]:
    """``np.shape(value)``, or () for a ragged or odd value (then refused by as_rows)."""
    try:
        return np.shape(value)
    except (TypeError, ValueError):
        return ()


def _as_targets(targets: ArrayLike, budget: int) -> np.ndarray:
    width = (4, 4) if len(_shape(targets)) == 3 else 3
    return as_rows(targets, width, "targets", budget)


def solve_ik_batch(
    robot: Robot,
    targets: ArrayLike,
    q0s: ArrayLike | None = None,
    client: object = None,
    *,
    tol: float = 1e-9,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    solver: str = "auto",
    use_closed_form: bool = True,
    restarts: int = DEFAULT_RESTARTS,
    compiled: bool = True,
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
        tol, max_iterations, solver, use_closed_form, restarts, compiled, tol_rotation: as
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
    options: dict[str, Any] = {
        "tol": as_positive(tol, "tol"),
        "tol_rotation": as_positive(tol_rotation, "tol_rotation"),
        "max_iterations": as_count(max_iterations, "max_iterations", minimum=1, maximum=MAX_ITERATIONS),
        "restarts": as_count(restarts, "restarts", maximum=MAX_RESTARTS),
        "solver": str(solver),
        "use_closed_form": bool(use_closed_form),
        "compiled": bool(compiled),
    }
    if n:  # a bad solver name fails here, in one line, before any work is shipped (the rows' engine)
        kind = "pose" if targets.ndim == 3 else "position"
        engine_for(default_problem(robot, kind), options["solver"], options["compiled"])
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


def _starts(robot: Robot, q0s: ArrayLike | None, n: int, budget: int) -> np.ndarray:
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


def _say_refused(
    robot: Robot, targets: np.ndarray, q0: np.ndarray, options: dict, refused: np.ndarray
) -> None:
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
