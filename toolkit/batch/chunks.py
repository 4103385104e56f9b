"""Many configurations per compiled call: CasADi functions mapped over fixed-size chunks.

:class:`MappedFunction` maps a per-configuration CasADi ``Function`` over ``chunk`` items
(``Function.map(chunk, "serial")``), turns the map into C with :func:`toolkit.fast.compiled`
(one library per function and chunk size, cached on disk) and evaluates it through a
per-thread buffer: one compiled call per chunk, the last chunk padded. Items are rows of
numpy arrays, ``(m, *item_shape)``.

Why a compiled serial map over a pool of Python threads, not ``map(N, "thread")``: the
compiled call releases the GIL (two threads run two chunks at once), and the map compiled as
one C loop costs 89 ns per PHANTOM position + Jacobian against 215 ns for CasADi's map of the
compiled single function (measured here, one core; ``benchmarks/bench_batch.py`` measures both).

Chunked, ordered evaluation: :func:`ordered` runs ``work(k)`` for k = 0..count−1 on a thread
pool with at most ``window`` chunks in flight, and yields the results in chunk order, so a
reduction over them is the same whatever the number of threads.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from typing import TYPE_CHECKING, TypeVar

import casadi as ca
import numpy as np

from ..cache import ENGINES, CompiledFunction, compile_function
from ..errors import InputError
from ..fast import PerThread, PerThreadFunction, function_buffer
from ..validation import as_count, as_number_array

if TYPE_CHECKING:
    from ..robot import Robot

T = TypeVar("T")

DEFAULT_CHUNK = 1024
"""Items per compiled call."""
DEFAULT_MEMORY_BUDGET = 512 * 2**20
"""Bytes the chunks in flight and the results of a batch call may hold [B]."""
MAX_ITEMS = 10**9
"""Most configurations, targets or samples one call may ask for."""


def default_workers() -> int:
    """Threads to use: the cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def as_workers(workers: int | None) -> int:
    """``workers`` checked (None: :func:`default_workers`)."""
    return default_workers() if workers is None else as_count(workers, "workers", minimum=1, maximum=256)


def as_budget(memory_budget: int | None) -> int:
    """``memory_budget`` checked [B] (None: DEFAULT_MEMORY_BUDGET)."""
    if memory_budget is None:
        return DEFAULT_MEMORY_BUDGET
    return as_count(memory_budget, "memory_budget", minimum=2**20, maximum=2**50)


def as_rows(
    value: object, width: int | tuple[int, ...], name: str, budget: int | None = None, row_bytes: int = 0
) -> np.ndarray:
    """``value`` as a finite float array (m, width), C-contiguous (``width`` a tuple: (m, *width)).

    The row count is checked before anything is copied: against MAX_ITEMS, and with a
    ``budget`` [B], the float copy of the rows and ``row_bytes`` of results per row against it
    (a zero-copy view of 10⁹ rows, ``np.broadcast_to``, is refused, not copied).

    Raises:
        InputError: naming ``name`` for another shape, a non-number, NaN or an infinity, too
            many rows, or rows and results over the budget.
    """
    item = width if isinstance(width, tuple) else (width,)
    shown_shape = "(N, " + ", ".join(map(str, item)) + ")"
    if isinstance(value, (str, bytes)):
        raise InputError(f"expected an array of shape {shown_shape}, got {value!r}", field=name)
    try:
        array = np.asarray(value)  # no copy of an array, nor of a view
    except (TypeError, ValueError):
        raise InputError(f"expected an array of numbers of shape {shown_shape}", field=name) from None
    if array.shape == item:
        array = array.reshape(1, *item)
    if array.ndim != 1 + len(item) or array.shape[1:] != item:
        raise InputError(f"expected shape {shown_shape}, got {array.shape}", field=name)
    if array.shape[0] > MAX_ITEMS:
        raise InputError(f"at most {MAX_ITEMS:,} rows, got {array.shape[0]:,}", field=name)
    n_bytes = array.shape[0] * (8 * math.prod(item) + row_bytes)
    if budget is not None and n_bytes > budget:
        raise InputError(
            f"{array.shape[0]:,} rows: their copy{' and results' if row_bytes else ''} would take "
            f"{n_bytes / 2**20:,.0f} MiB, more than the memory budget of {budget / 2**20:,.0f} MiB: "
            "ask in parts or raise memory_budget",
            field=name,
        )
    array = np.ascontiguousarray(as_number_array(array, name, f"an array of numbers of shape {shown_shape}"))
    if not np.all(np.isfinite(array)):
        row = int(np.flatnonzero(~np.all(np.isfinite(array.reshape(len(array), -1)), axis=1))[0])
        raise InputError(f"row {row} is not finite: {array[row]}", field=name)
    return array


def check_output_bytes(n_bytes: int, budget: int, what: str) -> None:
    """Refuse results larger than the memory budget (their size and the budget named).

    Raises:
        InputError: when ``n_bytes`` > ``budget``.
    """
    if n_bytes > budget:
        raise InputError(
            f"the results would take {n_bytes / 2**20:,.0f} MiB, more than the memory budget of "
            f"{budget / 2**20:,.0f} MiB: ask in parts, raise memory_budget, or use a streaming map "
            "(workspace_map)",
            field=what,
        )


class MappedFunction:
    """A per-item CasADi ``Function`` evaluated ``chunk`` items per compiled call.

    Args:
        function: The per-item function (inputs and outputs of any fixed shape).
        chunk: Items per call.
        compiled: Compile the map to C when a compiler exists (else CasADi interprets it).

    Thread-safe: each thread evaluates through its own buffer.
    """

    def __init__(self, function: ca.Function, chunk: int = DEFAULT_CHUNK, compiled: bool = True) -> None:
        self.item = function
        self.chunk = chunk
        self.handle = compile_function(function.map(chunk, "serial"), None if compiled else "off")
        self._in_shapes = [function.size_in(k) for k in range(function.n_in())]
        self._out_shapes = [function.size_out(k) for k in range(function.n_out())]
        self._buffers = PerThreadFunction(self.handle)
        self._raw = PerThread(lambda: _RawBuffer(self.handle))

    @property
    def function(self) -> ca.Function:
        """The mapped function evaluated now (compiled once its build is ready)."""
        return self.handle.function

    @property
    def compile_info(self):
        """How the map is evaluated now (:class:`toolkit.cache.CompileInfo`)."""
        return self.handle.info

    def __call__(self, *inputs: np.ndarray) -> list[np.ndarray]:
        """The outputs for up to ``chunk`` items.

        Args:
            inputs: One array per input, ``(m, rows)`` for a column input, ``(m, rows, cols)``
                for a matrix, the same m for all, 1 ≤ m ≤ chunk.

        Returns:
            One new array per output, ``(m, rows)`` or ``(m, rows, cols)``.
        """
        buffer = self._buffers.get()
        m = inputs[0].shape[0]
        for flat, value, (r, c) in zip(buffer.flat_inputs, inputs, self._in_shapes):
            items = value if c == 1 else np.swapaxes(value, 1, 2)  # CasADi stores columns first
            size = r * c
            flat[: m * size] = items.reshape(-1)
            if m < self.chunk:  # pad with the first item: a valid input, results unused
                flat[m * size :] = np.tile(flat[:size], self.chunk - m)
        buffer.evaluate()
        out = []
        for flat, (r, c) in zip(buffer.flat_outputs, self._out_shapes):
            items = flat[: m * r * c].reshape(m, c, r)
            out.append(items[:, 0, :].copy() if c == 1 else np.swapaxes(items, 1, 2).copy())
        return out

    @property
    def out_shapes(self) -> list[tuple[int, int]]:
        """(rows, cols) of each output of one item."""
        return list(self._out_shapes)

    def stored(self, n: int) -> list[np.ndarray]:
        """New arrays for n items' outputs in CasADi's layout, ``(n, cols, rows)`` (see
        :meth:`rows`)."""
        return [np.empty((n, c, r)) for r, c in self._out_shapes]

    def rows(self, *inputs: np.ndarray, out: list[np.ndarray] | None = None) -> list[np.ndarray]:
        """The outputs for any number of items, as :meth:`__call__` gives them.

        Full chunks of C-contiguous column inputs are evaluated in place: the compiled code
        reads the rows and writes the results where they end up (no copy); the rest goes
        through :meth:`__call__`. Matrix outputs are views ``(m, rows, cols)`` of arrays stored
        ``(m, cols, rows)``, CasADi's layout. ``out``: arrays of :meth:`stored`'s layout (and
        C-contiguous) to write into, instead of new ones.
        """
        n = inputs[0].shape[0]
        stored = self.stored(n) if out is None else out
        direct = all(c == 1 for _, c in self._in_shapes) and all(x.flags.c_contiguous for x in inputs)
        full = n - n % self.chunk if direct else 0
        if full:
            raw = self._raw.get()
            buffer, trigger = raw.buffer, raw.trigger
            for a in range(0, full, self.chunk):
                for k, x in enumerate(inputs):
                    buffer.set_arg(k, x[a : a + self.chunk].reshape(-1).data)
                for k, y in enumerate(stored):
                    buffer.set_res(k, y[a : a + self.chunk].reshape(-1).data)
                trigger()
        for a in range(full, n, self.chunk):
            parts = self(*(x[a : a + self.chunk] for x in inputs))
            for y, part, (r, c) in zip(stored, parts, self._out_shapes):
                y[a : a + part.shape[0]] = (
                    part.reshape(part.shape[0], r)[:, None, :] if c == 1 else np.swapaxes(part, 1, 2)
                )
        return [y[:, 0, :] if c == 1 else np.swapaxes(y, 1, 2) for y, (r, c) in zip(stored, self._out_shapes)]


class _RawBuffer:
    """A thread's bare CasADi buffer of a handle's function (its arguments set per call), made
    again when the compiled code is swapped in."""

    def __init__(self, handle: CompiledFunction) -> None:
        self.handle = handle
        self.version = handle.version
        self.buffer, self.trigger = function_buffer(handle.function)

    def rebind(self) -> None:
        if self.version != self.handle.version:
            self.version = self.handle.version
            self.buffer, self.trigger = function_buffer(self.handle.function)


def mapped(robot: Robot, key: object, function: Callable[[], ca.Function], chunk: int, compiled: bool):
    """The robot's :class:`MappedFunction` of ``function()`` by ``key``, built once (``robot.memo``)."""
    return robot.memo.get(
        ("batch_mapped", key, chunk, compiled), lambda: MappedFunction(function(), chunk, compiled)
    )


def shared_mapped(key: object, function: Callable[[], ca.Function], chunk: int, compiled: bool):
    """The :class:`MappedFunction` of ``function()`` by ``key``, built once for every robot: for
    functions whose robot numbers are inputs (``key`` then holds the problem's shape), kept in
    the bounded engine cache (``toolkit.cache.ENGINES``)."""
    build = lambda: MappedFunction(function(), chunk, compiled)  # noqa: E731
    return ENGINES.get(("batch_mapped", key, chunk, compiled), build)


def ordered(work: Callable[[int], T], count: int, workers: int, window: int | None = None) -> Iterator[T]:
    """``work(k)`` for k in 0..count−1 on ``workers`` threads, at most ``window`` in flight,
    yielded in the order of k (the pool is shut down when the iteration ends)."""
    if workers <= 1 or count <= 1:
        for k in range(count):
            yield work(k)
        return
    window = max(1, window or 2 * workers)
    pending: dict[int, Future] = {}
    with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="toolkit-batch") as pool:
        submitted = 0
        try:
            for k in range(count):
                while submitted < count and submitted < k + window:
                    pending[submitted] = pool.submit(work, submitted)
                    submitted += 1
                yield pending.pop(k).result()
        finally:
            for future in pending.values():
                future.cancel()


def chunk_counts(samples: int, chunk: int) -> list[int]:
    """Sizes of the chunks of ``samples`` draws, ``chunk`` each but the last."""
    full, rest = divmod(samples, chunk)
    return [chunk] * full + ([rest] if rest else [])
