"""Fast evaluation of CasADi functions for the hot paths (1 kHz loops), safe across threads.

A :class:`BufferedFunction` binds preallocated numpy arrays to a CasADi ``Function``
through ``Function.buffer()``: a call copies nothing and allocates nothing, it only
evaluates. One such object belongs to one thread; :class:`PerThread` gives each thread
its own (built on first use), so that objects shared by a servo thread and a GUI thread
give each the single-threaded answer.

Given a :class:`toolkit.cache.CompiledFunction` (interpreted until its C code is built in
the background), a :class:`BufferedFunction` evaluates whatever the handle holds when it is
made, and :meth:`BufferedFunction.rebind` moves it, on the same arrays, to the compiled code
once it is swapped in. :class:`PerThread` does that for its thread's value whenever the
process's swap count (:func:`toolkit.cache.epoch`) has moved since: one integer compare per
call, so the hot paths pick the compiled code up at their next call.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Generic, TypeVar

import casadi as ca
import numpy as np

from . import cache
from .cache import CompiledFunction, CompileInfo, cache_dir, compiled  # noqa: F401 - re-exported

T = TypeVar("T")

_BUILD_LOCK = cache.LOCK
"""Held while CasADi objects are built (function buffers, code generation): CasADi's
construction paths are not documented as thread-safe, and they are rare (once per thread)."""
_COUNTERS = cache.COUNTERS


def function_buffer(function: ca.Function):
    """``function.buffer()`` (a CasADi ``FunctionBuffer`` and its trigger), made under the lock
    that guards CasADi's construction paths. One buffer belongs to one thread."""
    with _BUILD_LOCK:
        return function.buffer()


class BufferedFunction:
    """A CasADi ``Function`` bound to preallocated numpy inputs and outputs, for one thread.

    Write the inputs into ``self.inputs[k]`` (or pass them to :meth:`__call__`), call
    :meth:`evaluate`, and read ``self.outputs[k]``: dense arrays, in the function's own
    shapes (column-major for matrices, as CasADi stores them). Not thread-safe by itself:
    use :class:`PerThread` to give each thread its own.

    ``function`` may be a :class:`toolkit.cache.CompiledFunction`: see :meth:`rebind`.
    """

    def __init__(
        self, function: ca.Function | CompiledFunction, inputs_of: BufferedFunction | None = None
    ) -> None:
        """``inputs_of``: another function's buffers of the same inputs, to read them from (one
        write serves both)."""
        self.handle = function if isinstance(function, CompiledFunction) else None
        self.version = 0 if self.handle is None else self.handle.version
        function = function.function if isinstance(function, CompiledFunction) else function
        self.function: ca.Function = function
        self.inputs: list[np.ndarray]
        if inputs_of is not None:
            shapes = [function.size_in(i) for i in range(function.n_in())]
            if shapes != [a.shape for a in inputs_of.inputs]:
                raise ValueError(
                    f"{function.name()}: inputs {shapes} differ from {inputs_of.function.name()}'s"
                )
            self.inputs = inputs_of.inputs
        else:
            self.inputs = [np.zeros(function.size_in(i), order="F") for i in range(function.n_in())]
        self.outputs = [np.zeros(function.size_out(i), order="F") for i in range(function.n_out())]
        for i in range(function.n_out()):
            if not function.sparsity_out(i).is_dense():
                raise ValueError(f"output {function.name_out(i)} of {function.name()} must be dense")
        self.flat_inputs = [a.reshape(-1, order="F") for a in self.inputs]
        """Flat views of the inputs (write ``flat_inputs[k][:] = values``)."""
        self.flat_outputs = [a.reshape(-1, order="F") for a in self.outputs]
        """Flat views of the outputs."""
        self._bind(function)

    def _bind(self, function: ca.Function) -> None:
        with _BUILD_LOCK:
            buffer, trigger = function.buffer()
        # casadi's Python signature lists a size; its typemap takes it from the buffer
        for i, array in enumerate(self.flat_inputs):
            buffer.set_arg(i, array.data)  # type: ignore[call-arg]
        for i, array in enumerate(self.flat_outputs):
            buffer.set_res(i, array.data)  # type: ignore[call-arg]
        self._buffer, self._trigger, self.function = buffer, trigger, function
        self.evaluate = trigger  # the trigger itself, without a Python frame (hot paths)

    def rebind(self) -> bool:
        """Evaluate the handle's function now (the compiled one, once swapped in), on the same
        arrays; True if it changed. (A caller that kept ``evaluate`` in a local keeps the
        function it had: the same answers, to 1e-9, slower.)"""
        handle = self.handle
        if handle is None or handle.version == self.version:
            return False
        self.version = handle.version
        self._bind(handle.function)
        return True

    evaluate: Callable[[], None]
    """Evaluate the function on the current inputs, into the outputs (the buffer's trigger)."""

    def __call__(self, *args: np.ndarray) -> list[np.ndarray]:
        for target, value in zip(self.flat_inputs, args):
            target[:] = np.ravel(value, order="F")
        self._trigger()
        return self.outputs


def rebind_all(value: object) -> None:
    """Rebind ``value`` if it has a ``rebind`` method (a :class:`BufferedFunction`), else each
    of its attributes that has one (one level: a workspace of buffers)."""
    rebind = getattr(value, "rebind", None)
    if callable(rebind):
        rebind()
        return
    for item in list(getattr(value, "__dict__", {}).values()):
        rebind = getattr(item, "rebind", None)
        if callable(rebind):
            rebind()


class PerThread(Generic[T]):
    """One value per thread, made by ``factory()`` on the thread's first :meth:`get`.

    The hot paths keep their preallocated buffers in one of these: a thread never sees
    another thread's intermediate results, and no lock is taken per call.
    """

    def __init__(self, factory: Callable[[], T]) -> None:
        self._factory = factory
        self._local = threading.local()

    def get(self) -> T:
        local = self._local
        try:
            if local.epoch == _COUNTERS.epoch:
                return local.value
        except AttributeError:
            local.epoch = _COUNTERS.epoch
            value = local.value = self._factory()
            return value
        local.epoch = _COUNTERS.epoch  # a function was swapped for its compiled code since
        rebind_all(local.value)
        return local.value


class PerThreadFunction(PerThread[BufferedFunction]):
    """A CasADi ``Function`` (or a compiled-function handle) with a :class:`BufferedFunction`
    for each thread that calls it."""

    def __init__(self, function: ca.Function | CompiledFunction) -> None:
        super().__init__(lambda: BufferedFunction(function))
        self.source = function

    @property
    def function(self) -> ca.Function:
        """The function evaluated now (a handle's compiled one once swapped in)."""
        source = self.source
        return source.function if isinstance(source, CompiledFunction) else source


class Memo:
    """A thread-safe memo of objects built once (solver engines, compiled functions) by key.

    Two threads asking for the same key at once wait for one build; different keys build
    in parallel.
    """

    def __init__(self) -> None:
        self._values: dict[object, object] = {}
        self._locks: dict[object, threading.Lock] = {}
        self._guard = threading.Lock()

    def get(self, key: object, factory: Callable[[], T]) -> T:
        try:
            return self._values[key]  # type: ignore[return-value]
        except KeyError:
            pass
        with self._guard:
            lock = self._locks.setdefault(key, threading.Lock())
        with lock:
            if key not in self._values:
                self._values[key] = factory()
            return self._values[key]  # type: ignore[return-value]
