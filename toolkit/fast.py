"""Fast evaluation of CasADi functions for the hot paths (1 kHz loops), safe across threads.

A :class:`BufferedFunction` binds preallocated numpy arrays to a CasADi ``Function``
through ``Function.buffer()``: a call copies nothing and allocates nothing, it only
evaluates. One such object belongs to one thread; :class:`PerThread` gives each thread
its own (built on first use), so that objects shared by a servo thread and a GUI thread
give each the single-threaded answer.

:func:`compiled` optionally turns a function into C (CasADi's code generator), compiles it
with the machine's C compiler into a cache and loads it back with ``casadi.external``; with
no compiler (or when compilation fails) it returns the function unchanged and says why in
``CompileInfo``. The cache is safe to share between threads and processes: each build
happens in a private temporary directory (absolute paths, the working directory is never
changed), entries are written under a temporary name and renamed into place, and each
library is loaded only after its size and SHA-256 match the record written beside it; a
damaged entry is rebuilt.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import tempfile
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Generic, TypeVar

import casadi as ca
import numpy as np

T = TypeVar("T")

_BUILD_LOCK = threading.RLock()
"""Held while CasADi objects are built (function buffers, code generation): CasADi's
construction paths are not documented as thread-safe, and they are rare (once per thread)."""


@dataclass(frozen=True)
class CompileInfo:
    """How a function is evaluated: ``compiled`` C code (with its library path) or interpreted."""

    compiled: bool
    detail: str


def cache_dir() -> Path:
    """Where compiled functions are kept: ``$TOOLKIT_CACHE``, else ``$XDG_CACHE_HOME/toolkit``."""
    root = os.environ.get("TOOLKIT_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME", os.path.expanduser("~/.cache")), "toolkit"
    )
    return Path(root)


def _file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _entry_valid(library: Path, record: Path) -> bool:
    """Whether ``library`` is whole: its size and SHA-256 are those written in ``record``."""
    try:
        expected = json.loads(record.read_text())
        return library.stat().st_size == expected["size"] and _file_digest(library) == expected["sha256"]
    except (OSError, ValueError, KeyError, TypeError):
        return False


def _atomic_write(target: Path, data: bytes, directory: Path) -> None:
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _build(source_code: str, name: str, compiler: str, library: Path, record: Path) -> None:
    """Compile ``source_code`` into ``library`` and write its ``record``, each atomically."""
    library.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=library.parent, prefix=".build-") as tmp:
        source = Path(tmp) / f"{name}.c"
        source.write_text(source_code)
        built = Path(tmp) / f"{name}.so"
        subprocess.run(
            [compiler, "-O3", "-fPIC", "-shared", str(source), "-o", str(built), "-lm"],
            check=True,
            capture_output=True,
            timeout=300,
        )
        size, digest = built.stat().st_size, _file_digest(built)
        os.replace(built, library)  # same file system: atomic; a reader sees all or nothing
    _atomic_write(record, json.dumps({"size": size, "sha256": digest}).encode(), library.parent)


def compiled(function: ca.Function, enabled: bool = True) -> tuple[ca.Function, CompileInfo]:
    """``function`` as compiled C code when a C compiler is found, else unchanged.

    The shared library is cached under :func:`cache_dir` by a hash of the generated
    source (and of the CasADi version), so each function is compiled once per machine.
    Thread- and process-safe (see the module docstring).
    """
    if not enabled:
        return function, CompileInfo(False, "compilation disabled")
    compiler = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        return function, CompileInfo(False, "no C compiler found: interpreted")
    name = function.name()
    with _BUILD_LOCK:
        generator = ca.CodeGenerator(f"{name}.c", {"main": False})
        generator.add(function)
        code = generator.dump()
    digest = hashlib.sha256((code + ca.__version__).encode()).hexdigest()[:16]
    library = cache_dir() / f"{name}_{digest}.so"
    record = library.with_suffix(".json")
    if not _entry_valid(library, record):
        try:
            _build(code, name, compiler, library, record)
        except (OSError, subprocess.SubprocessError) as exc:
            return function, CompileInfo(False, f"compilation failed ({type(exc).__name__}): interpreted")
        if not _entry_valid(library, record):  # another process replaced it meanwhile: use ours next time
            return function, CompileInfo(False, f"cache entry {library} changed while loading: interpreted")
    try:
        with _BUILD_LOCK:
            return ca.external(name, str(library)), CompileInfo(True, str(library))
    except RuntimeError as exc:
        return function, CompileInfo(False, f"loading {library} failed ({exc}): interpreted")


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
    """

    def __init__(self, function: ca.Function, inputs_of: BufferedFunction | None = None) -> None:
        """``inputs_of``: another function's buffers of the same inputs, to read them from (one
        write serves both)."""
        self.function = function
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
        with _BUILD_LOCK:
            self._buffer, self._trigger = function.buffer()
        self.evaluate = self._trigger  # the method below, without its Python frame (hot paths)
        for i, array in enumerate(self.inputs):
            self._buffer.set_arg(i, memoryview(array.reshape(-1, order="F")))
        for i, array in enumerate(self.outputs):
            self._buffer.set_res(i, memoryview(array.reshape(-1, order="F")))
        self.flat_inputs = [a.reshape(-1, order="F") for a in self.inputs]
        """Flat views of the inputs (write ``flat_inputs[k][:] = values``)."""
        self.flat_outputs = [a.reshape(-1, order="F") for a in self.outputs]
        """Flat views of the outputs."""

    def evaluate(self) -> None:
        """Evaluate the function on the current inputs, into the outputs."""
        self._trigger()

    def __call__(self, *args: np.ndarray) -> list[np.ndarray]:
        for target, value in zip(self.flat_inputs, args):
            target[:] = np.ravel(value, order="F")
        self._trigger()
        return self.outputs


class PerThread(Generic[T]):
    """One value per thread, made by ``factory()`` on the thread's first :meth:`get`.

    The hot paths keep their preallocated buffers in one of these: a thread never sees
    another thread's intermediate results, and no lock is taken per call.
    """

    def __init__(self, factory: Callable[[], T]) -> None:
        self._factory = factory
        self._local = threading.local()

    def get(self) -> T:
        try:
            return self._local.value
        except AttributeError:
            value = self._local.value = self._factory()
            return value


class PerThreadFunction(PerThread[BufferedFunction]):
    """A CasADi ``Function`` with a :class:`BufferedFunction` for each thread that calls it."""

    def __init__(self, function: ca.Function) -> None:
        super().__init__(lambda: BufferedFunction(function))
        self.function = function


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
