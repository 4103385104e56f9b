"""The same chunked work in-process (threads) or on a Dask ``distributed`` cluster.

Every batch call is a list of chunk tasks ``task(robot, *arguments(k))``, ``task`` a
module-level function of :mod:`toolkit.batch`. With no client they run on a thread pool of
this process on the caller's ``robot``. With a client each worker receives the robot's
:class:`~toolkit.batch.payload.RobotPayload` once (``Client.scatter(..., broadcast=True)``),
rebuilds the robot (compiling its functions into its own cache on first use), and runs the
same task on its chunk; the results come back in chunk order, so the arrays equal the
in-process ones.

What crosses the network, per worker once: the payload (the robot file's text, a few kB);
per chunk: the chunk's inputs (for a map: its configurations, 8 B per number; for a
streaming map: only the seed and the chunk's index) and its results.

``client`` may be a ``distributed.Client`` (used as is, left open), a scheduler address
such as ``"tcp://10.0.0.5:8786"`` (a client is opened for the call and closed after), or
``"local"`` (a ``LocalCluster`` of one single-threaded worker process per core is started for
the call and closed after). Dask is an optional dependency: ``pip install 'dask[distributed]'``.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from typing import Any

from ..errors import ToolkitError
from ..progress import Progress
from ..robot import Robot
from .chunks import as_workers, default_workers, ordered
from .payload import RobotPayload, payload_of, robot_from


def _on_worker(task: Callable, payload: RobotPayload, *arguments: Any) -> Any:
    """Run on a worker: rebuild (or reuse) the robot, run the chunk's task."""
    return task(robot_from(payload), *arguments)


def _distributed():
    try:
        import distributed  # noqa: PLC0415 - Dask on use
    except ImportError:
        raise ToolkitError(
            "Dask is not installed: pip install 'dask[distributed]' (or the toolkit's [test] extra)",
            field="client",
        ) from None
    return distributed


@contextlib.contextmanager
def dask_client(client: object) -> Iterator[Any]:
    """A ``distributed.Client`` for ``client`` (see the module docstring); what it opens, it closes.

    Raises:
        ToolkitError: for a client of another type, or Dask missing.
    """
    distributed = _distributed()
    if isinstance(client, distributed.Client):
        yield client
        return
    if client == "local":
        with (
            distributed.LocalCluster(
                n_workers=default_workers(), threads_per_worker=1, processes=True, dashboard_address=None
            ) as cluster,
            distributed.Client(cluster) as opened,
        ):
            yield opened
        return
    if isinstance(client, str) and "://" in client:
        try:
            opened = distributed.Client(client, timeout=30)
        except (OSError, ValueError, TypeError) as exc:  # unreachable, or an unknown scheme
            raise ToolkitError(f"cannot reach the scheduler {client!r}: {exc}", field="client") from None
        with opened:
            yield opened
        return
    raise ToolkitError(
        f"expected a distributed.Client, a scheduler address ('tcp://host:8786') or 'local', got {client!r}",
        field="client",
    )


def run_tasks(
    robot: Robot,
    task: Callable,
    count: int,
    arguments: Callable[[int], tuple],
    *,
    client: object = None,
    workers: int | None = None,
    window: int | None = None,
    progress: Progress | None = None,
) -> Iterator[Any]:
    """The results of ``task(robot, *arguments(k))`` for k = 0..count−1, in order of k.

    Args:
        robot: The arm (in-process), or the one whose payload the workers rebuild.
        task: A module-level function (workers import it by name).
        count: Number of chunks.
        arguments: The arguments of chunk k (made when the chunk is submitted: streaming).
        client: None (threads of this process), or see :func:`dask_client`.
        workers: Threads in-process (default: one per core).
        window: Most chunks in flight (their inputs and results held at once).
        progress: Called with (chunks done, count) after each chunk.
    """
    if client is None:
        workers = as_workers(workers)
        results = ordered(lambda k: task(robot, *arguments(k)), count, workers, window)
        yield from _counted(results, count, progress)
        return
    with dask_client(client) as opened:
        yield from _counted(_on_dask(opened, robot, task, count, arguments, window), count, progress)


def _counted(
    results: Iterator[Any], count: int, progress: Callable[[int, int], None] | None
) -> Iterator[Any]:
    for done, result in enumerate(results, start=1):
        if progress is not None:
            progress(done, count)
        yield result


def _on_dask(
    client: Any,
    robot: Robot,
    task: Callable[..., Any],
    count: int,
    arguments: Callable[[int], tuple],
    window: int | None,
) -> Iterator[Any]:
    payload = client.scatter(payload_of(robot), broadcast=True)
    n_workers = max(1, len(client.scheduler_info().get("workers", {})))
    window = max(1, window or 2 * n_workers)
    pending: dict[int, Any] = {}
    submitted = 0
    try:
        for k in range(count):
            while submitted < count and submitted < k + window:
                pending[submitted] = client.submit(
                    _on_worker, task, payload, *arguments(submitted), pure=False
                )
                submitted += 1
            future = pending.pop(k)
            yield future.result()
            future.release()
    finally:
        for future in pending.values():
            future.cancel()
