"""Compiled CasADi functions: C code built in the background, and a disk cache that checks what it
loads and keeps within a budget.

:func:`compile_function` gives a :class:`CompiledFunction` at once. Its ``function`` is the
CasADi function as given (evaluated by CasADi's virtual machine) until C code for it is ready;
then it is swapped, atomically, for the compiled one (``version`` counts the swaps, and
:func:`epoch` counts them over the process, so that per-thread buffers know to rebind). How,
by ``TOOLKIT_COMPILE``:

- ``background`` (the default): a cached library is loaded at once; otherwise one build
  thread compiles the function while the caller goes on, starting ``BUILD_DELAY`` (1 s) after
  it was asked for (a short run ends first, and starts no compiler);
- ``sync``: the caller waits for the build (benchmarks, tests);
- ``off``: never compiled.

The same function (the same serialised form) asked for twice is built once: one handle.

**The disk cache** (``$TOOLKIT_CACHE``, else ``$XDG_CACHE_HOME/toolkit``): an entry is a
shared library and a JSON record beside it, named by a digest of the function's serialised
form, the CasADi version and the compiler command. The record holds that digest, the command
and the library's size and SHA-256. An entry is loaded only when both are regular files, the
record names this function and this command, the library is the one recorded, and the loaded
code gives the interpreted function's answers at a pseudo-random input (to 1e-9): a copied,
damaged or foreign entry is removed and rebuilt. Every build runs in a private folder
(``.build-<pid>-…``) through :mod:`toolkit.build_worker`, which kills the compiler and
removes the folder if this process dies meanwhile; folders and temporary files left by dead
processes are removed before each build. After each build the oldest entries (by last use)
are removed until the cache is within ``$TOOLKIT_CACHE_BYTES`` (default 500 MB). Nothing
changes the working directory; the cache is safe to share between threads and processes
(entries are written under temporary names and renamed into place).

``CC`` may carry flags (``CC="gcc -O0"``: they come after the toolkit's own, so they win).
"""

from __future__ import annotations

import hashlib
import json
import os
import queue
import shlex
import shutil
import stat
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from collections import Counter, OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from .errors import ToolkitError

MODES = ("background", "sync", "off")
"""The values of ``TOOLKIT_COMPILE``."""
DEFAULT_BUDGET = 500 * 2**20
"""Bytes the disk cache may hold unless ``TOOLKIT_CACHE_BYTES`` says otherwise."""
MAX_RECORD_BYTES = 65_536
"""Largest record read (a record is a few hundred bytes)."""
BUILD_TIMEOUT = 900.0
"""Longest compile [s] before it is abandoned (the function stays interpreted)."""
BUILD_DELAY = 1.0
"""Seconds a background build waits after it is asked for: a short run (a command-line call, a
test) ends before it starts, and spends no compiler time on code it would not use."""
AGREEMENT = 1e-9
"""Relative gap between compiled and interpreted answers at the check input beyond which a
library is refused."""
MAX_HANDLES = 1024
"""Distinct functions whose handles a process keeps (one per problem shape and kind of call)."""
_WORKER = str(Path(__file__).with_name("build_worker.py"))
LOCK = threading.RLock()
"""Held while CasADi objects are built or libraries loaded (CasADi's construction paths are
not documented as thread-safe) and while the handle table changes."""


@dataclass(frozen=True)
class CompileInfo:
    """How a function is evaluated: ``compiled`` C code (``detail``: its library) or interpreted
    (``detail``: why)."""

    compiled: bool
    detail: str


@dataclass
class _Counters:
    disk_hits: int = 0
    disk_misses: int = 0
    builds: int = 0
    failures: int = 0
    refused: int = 0
    handle_hits: int = 0
    epoch: int = 0


COUNTERS = _Counters()
_HANDLES: dict[str, CompiledFunction] = {}


def _count(name: str) -> None:
    with LOCK:
        setattr(COUNTERS, name, getattr(COUNTERS, name) + 1)


class CompileSettingError(ToolkitError):
    """An environment setting of the compile cache has a bad value."""


def compile_mode() -> str:
    """``TOOLKIT_COMPILE`` (``background`` when unset)."""
    mode = os.environ.get("TOOLKIT_COMPILE", "background").strip() or "background"
    if mode not in MODES:
        raise CompileSettingError(f"must be one of {', '.join(MODES)}, got {mode!r}", field="TOOLKIT_COMPILE")
    return mode


def cache_dir() -> Path:
    """Where compiled functions are kept: ``$TOOLKIT_CACHE``, else ``$XDG_CACHE_HOME/toolkit``."""
    root = os.environ.get("TOOLKIT_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME", os.path.expanduser("~/.cache")), "toolkit"
    )
    return Path(root)


def cache_budget() -> int:
    """``TOOLKIT_CACHE_BYTES`` [bytes] (default 500 MB)."""
    text = os.environ.get("TOOLKIT_CACHE_BYTES", "").strip()
    if not text:
        return DEFAULT_BUDGET
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise CompileSettingError(
            f"expected a number of bytes ≥ 0, got {text!r}", field="TOOLKIT_CACHE_BYTES"
        )
    return value


def compiler_command() -> list[str] | None:
    """The C compiler command: ``$CC`` split as a shell would (flags allowed), else ``cc`` or
    ``gcc`` on the PATH; None when there is none.

    Raises:
        CompileSettingError: for a ``CC`` that is empty or does not parse.
    """
    cc = os.environ.get("CC")
    if cc is None:
        found = shutil.which("cc") or shutil.which("gcc")
        return None if found is None else [found]
    try:
        command = shlex.split(cc)
    except ValueError as exc:
        raise CompileSettingError(f"cannot be split into a command ({exc}): {cc!r}", field="CC") from None
    if not command:
        raise CompileSettingError("is empty (unset it, or name a C compiler)", field="CC")
    if shutil.which(command[0]) is None:
        raise CompileSettingError(f"names no program on the PATH: {cc!r}", field="CC")
    return command


def epoch() -> int:
    """How many compiled functions this process has swapped in (buffers made before a swap
    compare it to know that they may rebind)."""
    return COUNTERS.epoch


class CompiledFunction:
    """A CasADi function that is evaluated interpreted until its C code is ready.

    Attributes:
        function: The function to call now (the given one, then the compiled one).
        interpreted: The function as given.
        info: How ``function`` is evaluated (:class:`CompileInfo`).
        version: 0 before the swap, 1 after.
    """

    def __init__(self, function: ca.Function, info: CompileInfo) -> None:
        self.function = self.interpreted = function
        self.info = info
        self.version = 0
        self._settled = threading.Event()
        if not info.detail.startswith("compiling"):
            self._settled.set()

    def wait(self, timeout: float | None = None) -> CompileInfo:
        """Wait (at most ``timeout`` [s]) for the build to end; returns :attr:`info`."""
        self._settled.wait(timeout)
        return self.info

    def _settle(self, function: ca.Function | None, info: CompileInfo) -> None:
        if function is not None:
            self.function = function
            self.version += 1
            with LOCK:
                COUNTERS.epoch += 1
        self.info = info
        self._settled.set()

    def __repr__(self) -> str:
        return f"CompiledFunction({self.interpreted.name()!r}, {self.info})"


def _digest(function: ca.Function, command: list[str]) -> str:
    with LOCK:
        serial = function.serialize()
    text = json.dumps([serial, ca.__version__, command])  # type: ignore[attr-defined]  # set by casadi at import
    return hashlib.sha256(text.encode()).hexdigest()


def compile_function(
    function: ca.Function, mode: str | None = None, sample: list | None = None
) -> CompiledFunction:
    """``function`` as a :class:`CompiledFunction` (see the module docstring for ``mode``,
    default ``TOOLKIT_COMPILE``). Thread- and process-safe; never changes the working directory.

    ``sample``: one array per input where the function is well-posed (a QP inside needs bounds
    that do not cross, rotations that are rotations), the first point the library's check
    compares it with the interpreted function at (see :func:`same_answers`)."""
    mode = compile_mode() if mode is None else mode
    if mode == "off":
        return CompiledFunction(function, CompileInfo(False, "compilation disabled"))
    cache_budget()  # a bad setting is said here, in the caller's thread, not in the builder's
    command = compiler_command()
    if command is None:
        return CompiledFunction(function, CompileInfo(False, "no C compiler found: interpreted"))
    key = _digest(function, command)
    with LOCK:
        handle = _HANDLES.get(key)
        if handle is not None:
            COUNTERS.handle_hits += 1
            return handle
        if len(_HANDLES) >= MAX_HANDLES:  # forget the oldest (asked for again, it loads from disk)
            del _HANDLES[next(iter(_HANDLES))]
        handle = _HANDLES[key] = CompiledFunction(
            function, CompileInfo(False, "compiling: interpreted meanwhile")
        )
    job = _Job(handle, function, key, command, cache_dir(), sample)
    if job.load():
        return handle
    if mode == "sync":
        job.build_and_load()
    else:
        _builder().put(job)
    return handle


def compiled(function: ca.Function, enabled: bool = True) -> tuple[ca.Function, CompileInfo]:
    """``function`` compiled now (``sync``) when a C compiler is found and ``enabled``, else
    unchanged: for callers that need the final function at once (the others take the handle
    of :func:`compile_function`)."""
    if not enabled:
        return function, CompileInfo(False, "compilation disabled")
    mode = "off" if compile_mode() == "off" else "sync"
    handle = compile_function(function, mode)
    handle.wait()
    return handle.function, handle.info


@dataclass
class _Job:
    """One function's way into the cache: load its entry, or build it."""

    handle: CompiledFunction
    function: ca.Function
    key: str
    command: list[str]
    directory: Path
    sample: list | None = None
    name: str = field(init=False)
    queued: float = 0.0

    def __post_init__(self) -> None:
        self.name = self.function.name()

    @property
    def library(self) -> Path:
        return self.directory / f"{self.name}_{self.key[:20]}.so"

    @property
    def record(self) -> Path:
        return self.library.with_suffix(".json")

    def load(self) -> bool:
        """Load a valid entry (a damaged one is removed); True if the handle was swapped."""
        state = _entry_state(self.library, self.record, self.key, self.command)
        if state == "missing":
            _count("disk_misses")
            return False
        if state == "valid":
            loaded = self._load_checked()
            if loaded is not None:
                _count("disk_hits")
                _touch(self.library)
                self.handle._settle(loaded, CompileInfo(True, str(self.library)))
                return True
        _count("refused")
        _remove_entry(self.library, self.record)
        return False

    def _load_checked(self) -> ca.Function | None:
        try:
            with LOCK:
                external = ca.external(self.name, str(self.library))
        except RuntimeError:
            return None
        return external if same_answers(self.function, external, self.sample) else None

    def build_and_load(self, background: bool = False) -> None:
        """Build the entry (in this thread) and swap it in; on failure the handle says why. In
        the background, the library is loaded only once builds are not held."""
        try:
            _build(self.function, self.name, self.command, self.library, self.record, self.key)
        except (OSError, subprocess.SubprocessError, BuildError) as exc:
            _count("failures")
            _warn_once(f"compiling failed; running interpreted (slower): {exc}")
            self.handle._settle(None, CompileInfo(False, f"compilation failed ({exc}): interpreted"))
            return
        _count("builds")
        if background:
            _wait_until_quiet()
        loaded = self._load_checked()
        if loaded is None:
            _count("failures")
            _remove_entry(self.library, self.record)
            self.handle._settle(
                None, CompileInfo(False, f"the library built for {self.name} failed its check")
            )
            return
        self.handle._settle(loaded, CompileInfo(True, str(self.library)))
        enforce_budget(self.directory, cache_budget(), keep=self.library)


_WARNED: set[str] = set()


def _warn_once(message: str) -> None:
    """A RuntimeWarning the first time this process meets a build failure (the answers stay
    right, interpreted; :func:`cache_info` counts every failure)."""
    with LOCK:
        if _WARNED:
            return
        _WARNED.add(message)
    warnings.warn(f"toolkit: {message}", RuntimeWarning, stacklevel=2)


class BuildError(Exception):
    """The compiler failed (its messages attached)."""


_QUIET = threading.Condition(LOCK)
_HOLDS = [0]


class hold_builds:  # noqa: N801 - a context manager, used as ``with hold_builds():``
    """While held, the background builder starts no Python-side work (code generation, loading
    and checking a library: they hold the GIL for milliseconds), so that a realtime loop in this
    process keeps its deadlines; a compiler already running goes on in its own process."""

    def __enter__(self) -> hold_builds:
        with LOCK:
            _HOLDS[0] += 1
        return self

    def __exit__(self, *exc: object) -> None:
        with _QUIET:
            _HOLDS[0] -= 1
            _QUIET.notify_all()


def _wait_until_quiet() -> None:
    with _QUIET:
        while _HOLDS[0] > 0:
            _QUIET.wait(0.5)


class _Builder:
    """The one background thread that builds queued jobs, in order (never while builds are
    held: :class:`hold_builds`)."""

    def __init__(self) -> None:
        self.jobs: queue.Queue[_Job] = queue.Queue()
        self.pending = 0
        self.thread = threading.Thread(target=self._run, name="toolkit-compiler", daemon=True)
        self.thread.start()

    def put(self, job: _Job) -> None:
        with LOCK:
            self.pending += 1
        job.queued = time.monotonic()
        self.jobs.put(job)

    def _run(self) -> None:
        while True:
            job = self.jobs.get()
            try:
                time.sleep(max(0.0, job.queued + BUILD_DELAY - time.monotonic()))
                _wait_until_quiet()
                job.build_and_load(background=True)
            except Exception as exc:  # noqa: BLE001 - a build must never kill the builder
                job.handle._settle(None, CompileInfo(False, f"compilation failed ({exc!r}): interpreted"))
            finally:
                with LOCK:
                    self.pending -= 1


_BUILDER: _Builder | None = None


def _builder() -> _Builder:
    global _BUILDER
    with LOCK:
        if _BUILDER is None:
            _BUILDER = _Builder()
        return _BUILDER


def wait_for_builds(timeout: float | None = None) -> bool:
    """Wait until no background build is pending (at most ``timeout`` [s]); True if none is."""
    deadline = None if timeout is None else time.monotonic() + timeout
    while _BUILDER is not None and _BUILDER.pending:
        if deadline is not None and time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


# -- checks ---------------------------------------------------------------------------------
def _check_inputs(reference: ca.Function, sample: list | None = None) -> list[list[ca.DM]]:
    """The inputs :func:`same_answers` tries, in order: the caller's ``sample`` (one array per
    input, e.g. a solver's step at the middle of the limits), pseudo-random ones, then every
    entry 0.5 (random bounds may cross, an ill-posed QP its solver refuses)."""
    rng = np.random.default_rng(20261220)
    shapes = [(reference.sparsity_in(i), reference.nnz_in(i)) for i in range(reference.n_in())]
    inputs = [
        [ca.DM(sp, rng.uniform(0.1, 0.9, nnz)) for sp, nnz in shapes],
        [ca.DM(sp, np.full(nnz, 0.5)) for sp, nnz in shapes],
    ]
    if sample is not None:
        given = [ca.DM(sp, np.asarray(x, dtype=float).ravel(order="F")) for (sp, _), x in zip(shapes, sample)]
        inputs.insert(0, given)
    return inputs


def same_answers(reference: ca.Function, candidate: ca.Function, sample: list | None = None) -> bool:
    """Whether ``candidate`` has ``reference``'s signature and gives its outputs (to AGREEMENT,
    NaN where it gives NaN) at the first input of :func:`_check_inputs` that the reference
    evaluates (a QP solver inside refuses crossed bounds: compiled code does not say so)."""
    if (candidate.n_in(), candidate.n_out()) != (reference.n_in(), reference.n_out()):
        return False
    for i in range(reference.n_in()):
        if candidate.sparsity_in(i) != reference.sparsity_in(i):
            return False
    for args in _check_inputs(reference, sample):
        try:
            with np.errstate(all="ignore"):
                expected = [np.asarray(x, dtype=float) for x in reference.call(args)]
        except RuntimeError:
            continue  # ill-posed for the reference: try the next input
        break
    else:
        return False
    try:
        with np.errstate(all="ignore"):
            got = [np.asarray(x, dtype=float) for x in candidate.call(args)]
    except RuntimeError:
        return False
    for a, b in zip(expected, got):
        if a.shape != b.shape:
            return False
        scale = 1.0 + float(np.max(np.abs(a[np.isfinite(a)]), initial=0.0))  # infinite bounds: equal or not
        if not np.allclose(a, b, rtol=0.0, atol=AGREEMENT * scale, equal_nan=True):
            return False
    return True


def _regular(path: Path) -> bool | None:
    """True for a regular file, False for anything else there (a pipe, a folder, a link), None
    when nothing is."""
    try:
        return stat.S_ISREG(os.lstat(path).st_mode)
    except FileNotFoundError:
        return None
    except OSError:
        return False


def _read_record(path: Path) -> dict | None:
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0))
    except OSError:
        return None
    try:
        data = os.read(fd, MAX_RECORD_BYTES + 1)
    finally:
        os.close(fd)
    try:
        record = json.loads(data.decode()) if len(data) <= MAX_RECORD_BYTES else None
    except (UnicodeDecodeError, ValueError):
        return None
    return record if isinstance(record, dict) else None


def _file_digest(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _entry_state(library: Path, record_path: Path, key: str, command: list[str]) -> str:
    """``valid``, ``missing`` (neither file) or ``damaged`` (anything else)."""
    kinds = (_regular(library), _regular(record_path))
    if kinds == (None, None):
        return "missing"
    if kinds != (True, True):
        return "damaged"
    record = _read_record(record_path)
    if record is None or record.get("function") != key or record.get("command") != command:
        return "damaged"
    try:
        if library.stat().st_size != record.get("size") or _file_digest(library) != record.get("sha256"):
            return "damaged"
    except OSError:
        return "damaged"
    return "valid"


# -- building -------------------------------------------------------------------------------
def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_debris(directory: Path) -> int:
    """Remove the build folders and temporary files that dead processes left in ``directory``;
    returns how many."""
    removed = 0
    try:
        names = os.listdir(directory)
    except OSError:
        return 0
    for name in names:
        if not (name.startswith(".build-") or (name.startswith(".") and name.endswith(".tmp"))):
            continue
        parts = name.lstrip(".").split("-", 2) if name.startswith(".build-") else name.split(".")
        pids = [int(p) for p in parts if p.isdigit()]
        if pids and _alive(pids[0]):
            continue
        path = directory / name
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
        removed += 1
    return removed


def _atomic_write(target: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.{os.getpid()}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _generate(function: ca.Function, name: str) -> str:
    with LOCK:
        generator = ca.CodeGenerator(f"{name}.c", {"main": False})
        generator.add(function)
        return generator.dump()


def _compile(source_code: str, name: str, command: list[str], workdir: Path) -> Path:
    """Compile in ``workdir`` through the build worker; the library's path there."""
    source, built = workdir / f"{name}.c", workdir / f"{name}.so"
    source.write_text(source_code)
    argv = [command[0], "-O3", "-fPIC", "-shared", *command[1:], str(source), "-o", str(built), "-lm"]
    worker = subprocess.Popen(
        [sys.executable, "-I", _WORKER, str(workdir), *argv],
        stdin=subprocess.PIPE,  # held open: its end of file tells the worker we are gone
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        code = worker.wait(timeout=BUILD_TIMEOUT)
    except subprocess.TimeoutExpired:
        assert worker.stdin is not None  # a pipe: stdin=PIPE above
        worker.stdin.close()  # the worker kills the compiler's group and removes the folder
        worker.wait()
        raise BuildError(f"the compiler ran past {BUILD_TIMEOUT:g} s") from None
    finally:
        if worker.stdin and not worker.stdin.closed:
            worker.stdin.close()
    if code != 0 or not built.is_file():
        log = (
            (workdir / "compiler.log").read_text(errors="replace")[-400:]
            if (workdir / "compiler.log").exists()
            else ""
        )
        raise BuildError(f"{shlex.join(command)} exited with {code}: {log.strip() or 'no message'}")
    return built


def _build(
    function: ca.Function, name: str, command: list[str], library: Path, record: Path, key: str
) -> None:
    """Compile ``function`` into ``library`` and write its ``record``, each atomically."""
    library.parent.mkdir(parents=True, exist_ok=True)
    remove_debris(library.parent)
    code = _generate(function, name)
    with tempfile.TemporaryDirectory(dir=library.parent, prefix=f".build-{os.getpid()}-") as tmp:
        built = _compile(code, name, command, Path(tmp))
        size, digest = built.stat().st_size, _file_digest(built)
        os.replace(built, library)  # same file system: atomic; a reader sees all or nothing
    version = ca.__version__  # type: ignore[attr-defined]  # set by casadi at import
    entry = {"function": key, "command": command, "casadi": version, "size": size, "sha256": digest}
    _atomic_write(record, json.dumps(entry).encode())


# -- the budget and the report --------------------------------------------------------------
def _touch(path: Path) -> None:
    try:
        os.utime(path)  # last use: what the budget keeps
    except OSError:
        pass


def _remove_entry(library: Path, record: Path) -> None:
    for path in (library, record):
        try:
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path, ignore_errors=True)
            else:
                path.unlink(missing_ok=True)
        except OSError:
            pass


def _entries(directory: Path) -> list[tuple[float, int, Path]]:
    """(last use, bytes of library and record, library) of each entry."""
    out = []
    try:
        libraries = [p for p in directory.glob("*.so") if _regular(p)]
    except OSError:
        return []
    for lib in libraries:
        try:
            st = lib.stat()
            size = st.st_size + (
                lib.with_suffix(".json").stat().st_size if lib.with_suffix(".json").exists() else 0
            )
        except OSError:
            continue
        out.append((st.st_mtime, size, lib))
    return out


def enforce_budget(directory: Path, budget: int, keep: Path | None = None) -> int:
    """Remove the least recently used entries until the cache holds at most ``budget`` bytes
    (``keep`` is never removed); returns how many were removed."""
    entries = sorted(_entries(directory))
    total = sum(size for _, size, _ in entries)
    removed = 0
    for _, size, lib in entries:
        if total <= budget:
            break
        if keep is not None and lib == keep:
            continue
        _remove_entry(lib, lib.with_suffix(".json"))
        total -= size
        removed += 1
    return removed


@dataclass(frozen=True)
class CacheInfo:
    """The state of the compile cache (:func:`cache_info`).

    Attributes:
        directory: The disk cache. disk_bytes, disk_budget: Its size and budget [bytes].
        entries: Libraries in it. mode: ``TOOLKIT_COMPILE``.
        functions: Compiled functions this process holds (one per distinct function).
        disk_hits, disk_misses: Entries found (and loaded) or not, by this process.
        builds, failures, refused: Libraries built, builds that failed, entries refused
            (damaged or foreign: removed and rebuilt). pending: Builds queued or running.
        engines, engine_limit: Solver engines held by this process, and the most it keeps.
    """

    directory: str
    disk_bytes: int
    disk_budget: int
    entries: int
    mode: str
    functions: int
    disk_hits: int
    disk_misses: int
    builds: int
    failures: int
    refused: int
    pending: int
    engines: int = 0
    engine_limit: int = 0

    def __str__(self) -> str:
        mb = 2**20
        return "\n".join(
            [
                f"compile cache {self.directory} ({self.mode}): {self.entries} libraries, "
                f"{self.disk_bytes / mb:.1f} MB of {self.disk_budget / mb:.0f} MB",
                f"this process: {self.functions} compiled functions, {self.engines} of at most "
                f"{self.engine_limit} engines; disk hits {self.disk_hits}, misses {self.disk_misses}, "
                f"builds {self.builds} ({self.failures} failed, {self.pending} pending), "
                f"entries refused {self.refused}",
            ]
        )


def disk_info(directory: Path | None = None) -> tuple[int, int]:
    """(entries, bytes) of the disk cache."""
    entries = _entries(cache_dir() if directory is None else directory)
    return len(entries), sum(size for _, size, _ in entries)


def clear_disk(directory: Path | None = None) -> int:
    """Remove every entry (and any debris) of the disk cache; returns how many entries."""
    directory = cache_dir() if directory is None else directory
    entries = _entries(directory)
    for _, _, lib in entries:
        _remove_entry(lib, lib.with_suffix(".json"))
    for record in directory.glob("*.json") if directory.is_dir() else []:
        record.unlink(missing_ok=True)
    remove_debris(directory)
    return len(entries)


def function_info() -> dict[str, int]:
    """This process's counters (compiled functions held and the disk cache's hits and builds)."""
    c = COUNTERS
    return {
        "functions": sum(1 for h in list(_HANDLES.values()) if h.info.compiled),
        "disk_hits": c.disk_hits,
        "disk_misses": c.disk_misses,
        "builds": c.builds,
        "failures": c.failures,
        "refused": c.refused,
        "pending": 0 if _BUILDER is None else _BUILDER.pending,
    }


# -- engines held in memory -----------------------------------------------------------------
MAX_ENGINES = 64
"""Solver engines (one per robot, problem shape and solver) a process keeps, least recently
used first out; ``TOOLKIT_MAX_ENGINES`` overrides it."""


class EngineCache:
    """A process-wide LRU of solver engines by key: building one again costs its CasADi graphs
    (tens of ms), never a compile (the disk cache has those)."""

    def __init__(self) -> None:
        self._items: OrderedDict[object, object] = OrderedDict()
        self._building: dict[object, threading.Lock] = {}
        self.hits = self.misses = 0
        self.built: Counter[str] = Counter()
        """Engines built so far, by kind (a key's first entry: ``ik_compiled``, ``diffik``…)."""

    @property
    def limit(self) -> int:
        text = os.environ.get("TOOLKIT_MAX_ENGINES", "").strip()
        if not text:
            return MAX_ENGINES
        if not text.isdigit() or int(text) < 1:
            raise CompileSettingError(
                f"expected a whole number ≥ 1, got {text!r}", field="TOOLKIT_MAX_ENGINES"
            )
        return int(text)

    def get(self, key: object, factory: Callable[[], Any]):
        """The engine of ``key``, made by ``factory()`` if it is not held (two threads asking at
        once wait for one build)."""
        with LOCK:
            if key in self._items:
                self._items.move_to_end(key)
                self.hits += 1
                return self._items[key]
            lock = self._building.setdefault(key, threading.Lock())
        with lock:
            with LOCK:
                if key in self._items:
                    self.hits += 1
                    return self._items[key]
            value = factory()
            with LOCK:
                self.misses += 1
                self.built[str(key[0]) if isinstance(key, tuple) and key else "other"] += 1
                self._items[key] = value
                self._building.pop(key, None)
                while len(self._items) > self.limit:
                    self._items.popitem(last=False)
            return value

    def __len__(self) -> int:
        return len(self._items)

    def clear(self) -> None:
        with LOCK:
            self._items.clear()


ENGINES = EngineCache()


def cache_info() -> CacheInfo:
    """The compile cache and the engines this process holds (:class:`CacheInfo`)."""
    directory = cache_dir()
    entries, size = disk_info(directory)
    counts = function_info()
    return CacheInfo(
        directory=str(directory),
        disk_bytes=size,
        disk_budget=cache_budget(),
        entries=entries,
        mode=compile_mode(),
        functions=counts["functions"],
        disk_hits=counts["disk_hits"],
        disk_misses=counts["disk_misses"],
        builds=counts["builds"],
        failures=counts["failures"],
        refused=counts["refused"],
        pending=counts["pending"],
        engines=len(ENGINES),
        engine_limit=ENGINES.limit,
    )
