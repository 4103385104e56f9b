"""Kinematics over many configurations: tool points, Jacobians, gravity torques of (N, dof) arrays.

:func:`kinematics_batch` evaluates the robot's own CasADi expressions (``robot.casadi``)
through one compiled map per chunk of configurations: the numbers are those of
``robot.position(q)``, ``robot.jacobian(q)``, ``robot.gravity(q)`` one by one.

:func:`row_map` is the machinery every array-valued batch map uses: rows split into tasks,
tasks run on threads or on a Dask cluster (:mod:`toolkit.batch.distribute`), results written
into arrays allocated once, their size checked against the memory budget.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..robot import Robot
from .chunks import DEFAULT_CHUNK, as_budget, as_rows, as_workers, check_output_bytes, mapped, ordered
from .distribute import run_tasks

OUTPUTS = ("position", "jacobian", "jacobian_pose", "gravity", "fk")
"""What :func:`kinematics_batch` can give, each the ``robot.casadi`` function of that name."""
TASK_ROWS = 16 * DEFAULT_CHUNK
"""Configurations per task (one task: several compiled calls, one thread or one Dask task)."""


def _names(outputs: Sequence[str] | str) -> tuple[str, ...]:
    if not isinstance(outputs, (str, Sequence)):
        raise InputError(f"expected output names, got {outputs!r}", field="outputs")
    names = (outputs,) if isinstance(outputs, str) else tuple(outputs)
    if len(set(names)) != len(names):
        raise InputError(f"an output is named twice: {list(names)}", field="outputs")
    if not names:
        raise InputError("ask for at least one output", field="outputs")
    for name in names:
        if name not in OUTPUTS:
            raise InputError(f"unknown output {name!r} (use some of {', '.join(OUTPUTS)})", field="outputs")
    return names


def kinematics_function(robot: Robot, names: tuple[str, ...]) -> ca.Function:
    """One CasADi function of q giving each named ``robot.casadi`` output."""
    q = ca.SX.sym("q", robot.dof)
    return ca.Function(
        "batch_" + "_".join(names), [q], [robot.casadi[n](q) for n in names], ["q"], list(names)
    )


def evaluate_rows(
    robot: Robot, names: tuple[str, ...], q: np.ndarray, compiled: bool = True
) -> list[np.ndarray]:
    """The named outputs at each row of q, through the robot's compiled map (this thread)."""
    return _kinematics_map(robot, names, compiled).rows(q)


def _kinematics_map(robot: Robot, names: tuple[str, ...], compiled: bool):
    return mapped(
        robot, ("kinematics", names), lambda: kinematics_function(robot, names), DEFAULT_CHUNK, compiled
    )


def _kinematics_task(robot: Robot, q: np.ndarray, names: tuple[str, ...], compiled: bool) -> dict:
    return dict(zip(names, evaluate_rows(robot, names, q, compiled)))


def row_map(
    robot: Robot,
    task: Callable,
    rows: Sequence[np.ndarray],
    extra: tuple,
    *,
    workers: int | None,
    client: object,
    memory_budget: int | None,
    task_rows: int = TASK_ROWS,
    what: str = "q",
) -> dict[str, np.ndarray]:
    """``task(robot, *row_chunks, *extra)`` over row chunks; its dict of arrays, rows joined.

    Args:
        robot: The arm.
        task: A module-level function returning a dict of arrays with one row per input row.
        rows: Arrays with the same number of rows N, split together.
        extra: The task's other arguments (sent with every chunk).
        workers: In-process threads (default: one per core).
        client: None, or a Dask client (see :func:`toolkit.batch.distribute.dask_client`).
        memory_budget: Bytes the results may take [B].
        task_rows: Rows per task.
        what: The argument named when the results would exceed the budget.
    """
    budget = as_budget(memory_budget)
    workers = as_workers(workers)
    n = rows[0].shape[0]
    count = max(1, math.ceil(n / task_rows))

    def arguments(k: int) -> tuple:
        return (*(r[k * task_rows : (k + 1) * task_rows] for r in rows), *extra)

    out: dict[str, np.ndarray] = {}
    results = run_tasks(robot, task, count, arguments, client=client, workers=workers)
    for k, part in enumerate(results):
        if not out:
            per_row = sum(v[:1].nbytes for v in part.values())
            check_output_bytes(per_row * n, budget, what)
            out = {key: _like(v, n) for key, v in part.items()}
        for key, value in part.items():
            out[key][k * task_rows : k * task_rows + value.shape[0]] = value
    return out


def _like(value: np.ndarray, n: int) -> np.ndarray:
    """An array of n rows laid out as ``value`` (a matrix output is a view of (n, cols, rows))."""
    if value.ndim == 3 and not value.flags.c_contiguous:
        return np.swapaxes(np.empty((n, value.shape[2], value.shape[1]), dtype=value.dtype), 1, 2)
    return np.empty((n, *value.shape[1:]), dtype=value.dtype)


def kinematics_batch(
    robot: Robot,
    q: ArrayLike,
    outputs: Sequence[str] | str = ("position", "jacobian"),
    *,
    workers: int | None = None,
    client: object = None,
    memory_budget: int | None = None,
    compiled: bool = True,
) -> dict[str, np.ndarray]:
    """Kinematics at every row of ``q``, many configurations per compiled call.

    Args:
        robot: The arm.
        q: Joint values, (N, dof).
        outputs: Some of ``position`` (N, 3) [m], ``jacobian`` (N, 3, dof) [m/rad or m/m],
            ``jacobian_pose`` (N, 6, dof), ``gravity`` (N, dof) [N·m or N], ``fk`` (N, 4, 4).
        workers: Threads in-process (default: one per core).
        client: None (in-process), a ``distributed.Client``, a scheduler address or ``"local"``.
        memory_budget: Bytes the results may take [B] (default 512 MiB).
        compiled: Compile the map to C when a compiler exists.

    Returns:
        The named arrays, row k that of ``q[k]`` (equal to ``robot.position(q[k])`` etc.).

    Raises:
        InputError: for a bad q or output name, or results over the memory budget.
    """
    names = _names(outputs)
    budget = as_budget(memory_budget)
    if client is None:  # in-process: each thread writes its rows straight into the results
        f = _kinematics_map(robot, names, compiled)
        q = as_rows(q, robot.dof, "q", budget, row_bytes=8 * sum(r * c for r, c in f.out_shapes))
        n = q.shape[0]
        stored = f.stored(n)

        def work(k: int) -> None:
            a, b = k * TASK_ROWS, min(n, (k + 1) * TASK_ROWS)
            f.rows(q[a:b], out=[y[a:b] for y in stored])

        for _ in ordered(work, max(1, math.ceil(n / TASK_ROWS)), as_workers(workers)):
            pass
        shapes = f.out_shapes
        return {
            name: y[:, 0, :] if c == 1 else np.swapaxes(y, 1, 2)
            for name, y, (_, c) in zip(names, stored, shapes)
        }
    return row_map(
        robot,
        _kinematics_task,
        [as_rows(q, robot.dof, "q", budget)],
        (names, compiled),
        workers=workers,
        client=client,
        memory_budget=memory_budget,
    )


def positions(robot: Robot, q: ArrayLike, **options: Any) -> np.ndarray:
    """Tool points at every row of q, (N, 3) [m] (see :func:`kinematics_batch` for options)."""
    return kinematics_batch(robot, q, "position", **options)["position"]


def jacobians(robot: Robot, q: ArrayLike, **options: Any) -> np.ndarray:
    """Position Jacobians at every row of q, (N, 3, dof) (see :func:`kinematics_batch`)."""
    return kinematics_batch(robot, q, "jacobian", **options)["jacobian"]


def gravities(robot: Robot, q: ArrayLike, **options: Any) -> np.ndarray:
    """Gravity torques at every row of q, (N, dof) [N·m or N] (see :func:`kinematics_batch`)."""
    return kinematics_batch(robot, q, "gravity", **options)["gravity"]
