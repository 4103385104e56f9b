"""Fast evaluation of CasADi functions for the hot paths (1 kHz loops).

A :class:`BufferedFunction` binds preallocated numpy arrays to a CasADi
``Function`` through ``Function.buffer()``: a call copies nothing and allocates
nothing, it only triggers the evaluation. :func:`compiled` optionally turns a
function into C with ``Function.generate``, compiles it with the machine's C
compiler into a cache and loads it back with ``casadi.external``; with no
compiler (or when compilation fails) it returns the function unchanged and says
why in ``CompileInfo``.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np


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


def compiled(function: ca.Function, enabled: bool = True) -> tuple[ca.Function, CompileInfo]:
    """``function`` as compiled C code when a C compiler is found, else unchanged.

    The shared library is cached under :func:`cache_dir` by a hash of the generated
    source, so each function is compiled once per machine.
    """
    if not enabled:
        return function, CompileInfo(False, "compilation disabled")
    compiler = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        return function, CompileInfo(False, "no C compiler found: interpreted")
    name = function.name()
    with tempfile.TemporaryDirectory() as tmp:
        source = Path(tmp) / f"{name}.c"
        cwd = os.getcwd()
        try:
            os.chdir(tmp)
            function.generate(f"{name}.c", {"main": False})
        finally:
            os.chdir(cwd)
        code = source.read_bytes()
        digest = hashlib.sha256(code + ca.__version__.encode()).hexdigest()[:16]
        target = cache_dir() / f"{name}_{digest}.so"
        if not target.exists():
            try:
                target.parent.mkdir(parents=True, exist_ok=True)
                partial = target.with_suffix(f".{os.getpid()}.tmp")
                subprocess.run(
                    [compiler, "-O3", "-fPIC", "-shared", str(source), "-o", str(partial), "-lm"],
                    check=True,
                    capture_output=True,
                    timeout=120,
                )
                partial.replace(target)
            except (OSError, subprocess.SubprocessError) as exc:
                return function, CompileInfo(False, f"compilation failed ({type(exc).__name__}): interpreted")
    try:
        return ca.external(name, str(target)), CompileInfo(True, str(target))
    except RuntimeError as exc:
        return function, CompileInfo(False, f"loading {target} failed ({exc}): interpreted")


class BufferedFunction:
    """A CasADi ``Function`` bound to preallocated numpy inputs and outputs.

    Write the inputs into ``self.inputs[k]`` (or pass them to :meth:`__call__`), call,
    and read ``self.outputs[k]``: dense arrays, in the function's own shapes
    (column-major for matrices, as CasADi stores them).
    """

    def __init__(self, function: ca.Function) -> None:
        self.function = function
        self.inputs = [np.zeros(function.size_in(i), order="F") for i in range(function.n_in())]
        self.outputs = [np.zeros(function.size_out(i), order="F") for i in range(function.n_out())]
        for i in range(function.n_out()):
            if not function.sparsity_out(i).is_dense():
                raise ValueError(f"output {function.name_out(i)} of {function.name()} must be dense")
        self._buffer, self._trigger = function.buffer()
        for i, array in enumerate(self.inputs):
            self._buffer.set_arg(i, memoryview(array.reshape(-1, order="F")))
        for i, array in enumerate(self.outputs):
            self._buffer.set_res(i, memoryview(array.reshape(-1, order="F")))

    def __call__(self, *args: np.ndarray) -> list[np.ndarray]:
        for target, value in zip(self.inputs, args):
            target.reshape(-1, order="F")[:] = np.ravel(value, order="F")
        self._trigger()
        return self.outputs
