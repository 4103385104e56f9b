"""The compile cache: what it loads is what was asked for, builds leave nothing behind, the
background swap keeps the answers, and the disk stays within its budget.

Runs real builds with the machine's C compiler (skipped where there is none) in a private
cache folder, most in subprocesses, as a user's program would meet them.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import toolkit
from toolkit import cache

pytestmark = pytest.mark.slow  # subprocesses, browsers, compiles or long runs

ROOT = Path(__file__).resolve().parent.parent
HAS_CC = cache.compiler_command() is not None
needs_cc = pytest.mark.skipif(not HAS_CC, reason="no C compiler on this machine")

STATICS = """
import json, sys, numpy as np, toolkit
r = toolkit.load_robot(sys.argv[1])
res = toolkit.allocate_force(r, np.linspace(0.1, 0.3, r.dof), np.array([0.2, -0.1, 0.3]))
from toolkit.statics.compiled import allocator
from toolkit.statics.rows import EffortRows
info = allocator(r, EffortRows.of(r, [])).statics.info
print(json.dumps({"tau": res.tau.tolist(), "info": info.detail, "compiled": info.compiled}))
"""


def run(code: str, cache_dir: Path, *args: str, mode: str = "sync", timeout: float = 300, **env):
    environment = {**os.environ, "TOOLKIT_CACHE": str(cache_dir), "TOOLKIT_COMPILE": mode, **env}
    return subprocess.run(
        [sys.executable, "-c", code, *args],
        capture_output=True,
        text=True,
        env=environment,
        cwd=ROOT,
        timeout=timeout,
    )


def statics(cache_dir: Path, robot: str, **env) -> dict:
    done = run(STATICS, cache_dir, robot, **env)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def expected_tau(robot: str) -> np.ndarray:
    """τ = Jᵀ F + g by Pinocchio, for the request of STATICS (within the limits)."""
    r = toolkit.load_robot(robot)
    model = r.pinocchio()
    data = model.createData()
    q, F = np.linspace(0.1, 0.3, r.dof), np.array([0.2, -0.1, 0.3])
    J = pin.computeFrameJacobian(model, data, q, model.getFrameId("tool"), pin.LOCAL_WORLD_ALIGNED)[:3]
    return J.T @ F + pin.computeGeneralizedGravity(model, data, q)


@needs_cc
def test_a_foreign_entry_under_our_name_is_refused_and_rebuilt(tmp_path):
    """The Omni's statics library and record copied under the PHANTOM's names: the PHANTOM's
    torques come out (its record names another function), not the Omni's."""
    omni_cache, phantom_cache = tmp_path / "omni", tmp_path / "phantom"
    statics(omni_cache, "omni")
    first = statics(phantom_cache, "phantom")
    assert first["compiled"]
    np.testing.assert_allclose(first["tau"], expected_tau("phantom"), rtol=0, atol=1e-12)
    ours = Path(first["info"])
    theirs = next(omni_cache.glob("statics_*.so"))
    shutil.copyfile(theirs, ours)
    shutil.copyfile(theirs.with_suffix(".json"), ours.with_suffix(".json"))
    again = statics(phantom_cache, "phantom")
    assert again["compiled"]
    np.testing.assert_allclose(again["tau"], expected_tau("phantom"), rtol=0, atol=1e-12)
    record = json.loads(ours.with_suffix(".json").read_text())
    assert record["sha256"] != json.loads(theirs.with_suffix(".json").read_text())["sha256"]


@needs_cc
@pytest.mark.parametrize(
    "damage", ["fifo record", "fifo library", "folder library", "garbage with its record"]
)
def test_damaged_entries_never_hang_and_are_rebuilt(tmp_path, damage):
    """A record that is a named pipe (it used to hang the process), a library that is a pipe or
    a folder, and a library that fails to load although its record matches it (it used to stay
    interpreted for good): each is removed and rebuilt."""
    first = statics(tmp_path, "phantom")
    library = Path(first["info"])
    record = library.with_suffix(".json")
    if damage == "fifo record":
        record.unlink()
        os.mkfifo(record)
    elif damage == "fifo library":
        library.unlink()
        os.mkfifo(library)
    elif damage == "folder library":
        library.unlink()
        library.mkdir()
    else:
        garbage = b"\x7fELF not really" * 100
        library.write_bytes(garbage)
        entry = json.loads(record.read_text())
        entry.update(size=len(garbage), sha256=cache._file_digest(library))
        record.write_text(json.dumps(entry))
    again = statics(tmp_path, "phantom")
    assert again["compiled"] and again["info"] == first["info"], again
    np.testing.assert_allclose(again["tau"], expected_tau("phantom"), rtol=0, atol=1e-12)
    assert library.is_file() and not library.is_symlink()


@needs_cc
def test_truncated_or_lost_entries_are_rebuilt(tmp_path):
    first = statics(tmp_path, "phantom")
    library = Path(first["info"])
    intact = library.read_bytes()
    for damage in (
        lambda: library.write_bytes(intact[: len(intact) // 2]),
        lambda: library.write_bytes(b""),
        lambda: library.with_suffix(".json").unlink(),
        lambda: library.with_suffix(".json").write_text("{not json"),
    ):
        damage()
        again = statics(tmp_path, "phantom")
        assert again["compiled"] and again["tau"] == first["tau"]


SLOW_BUILD = """
import casadi as ca, sys
from toolkit import cache
x = ca.SX.sym("x", 40)
y = x
for k in range(3000):  # a long straight-line function: seconds of compiling
    y = ca.sin(y * 1.0001 + k)
print("building", flush=True)
cache.compile_function(ca.Function("slow_build_test", [x], [ca.sum1(y)]), "sync")
"""


def _processes_mentioning(text: str) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if text.encode() in (entry / "cmdline").read_bytes():
                    found.append(int(entry.name))
            except OSError:
                continue
    return found


@needs_cc
@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
def test_kill_9_during_a_build_leaves_no_compiler_and_no_build_folder(tmp_path):
    environment = {**os.environ, "TOOLKIT_CACHE": str(tmp_path), "TOOLKIT_COMPILE": "sync"}
    process = subprocess.Popen(
        [sys.executable, "-c", SLOW_BUILD], env=environment, cwd=ROOT, stdout=subprocess.PIPE
    )
    assert process.stdout.readline().strip() == b"building"
    deadline = time.monotonic() + 120
    while not _processes_mentioning(str(tmp_path) + "/.build-") and time.monotonic() < deadline:
        time.sleep(0.05)
    compilers = _processes_mentioning(str(tmp_path) + "/.build-")
    assert compilers, "the compiler never started"
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    deadline = time.monotonic() + 60
    while (
        _processes_mentioning(str(tmp_path)) or list(tmp_path.glob(".build-*"))
    ) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _processes_mentioning(str(tmp_path)), "a compiler outlived the process"
    assert not list(tmp_path.glob(".build-*")), "a build folder was left behind"


@needs_cc
def test_debris_of_dead_processes_is_removed_before_a_build(tmp_path):
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    pid = int(dead.stdout)
    (tmp_path / f".build-{pid}-abc").mkdir(parents=True)
    (tmp_path / f".statics_x.json.{pid}.qwerty.tmp").write_text("half")
    (tmp_path / f".build-{os.getpid()}-alive").mkdir()  # a live process's build: kept
    statics(tmp_path, "phantom")
    names = {p.name for p in tmp_path.iterdir()}
    assert f".build-{pid}-abc" not in names and f".statics_x.json.{pid}.qwerty.tmp" not in names
    assert f".build-{os.getpid()}-alive" in names


@needs_cc
def test_a_compiler_command_with_flags_works_and_a_bad_one_is_reported(tmp_path):
    cc = cache.compiler_command()[0]
    with_flags = statics(tmp_path / "flags", "phantom", CC=f"{cc} -O0 -g")
    assert with_flags["compiled"], with_flags
    record = json.loads(Path(with_flags["info"]).with_suffix(".json").read_text())
    assert record["command"] == [cc, "-O0", "-g"]
    failing = run(STATICS, tmp_path / "failing", "phantom", CC="false")  # a compiler that fails
    assert failing.returncode == 0 and not json.loads(failing.stdout.splitlines()[-1])["compiled"]
    assert failing.stderr.count("RuntimeWarning: toolkit: compiling failed; running interpreted") == 1
    missing = run(STATICS, tmp_path / "missing", "phantom", CC="no-such-compiler-anywhere -O2")
    assert missing.returncode != 0 and "CC: names no program on the PATH" in missing.stderr
    bad = run(
        "import toolkit, numpy as np; toolkit.allocate_force(toolkit.load_robot('phantom'), "
        "np.zeros(3), np.zeros(3))",
        tmp_path,
        CC='gcc "unclosed',
    )
    assert bad.returncode != 0 and "CC: cannot be split" in bad.stderr


SWAP = """
import json, numpy as np, toolkit
from toolkit import cache
rng = np.random.default_rng(5)
cases = []
for name in ("phantom", "omni"):
    r = toolkit.load_robot(name)
    ik = toolkit.DifferentialIK(r)
    qs = rng.uniform(r.lower, r.upper, (40, r.dof))
    cases.append((ik, qs, [r.position(q) + rng.normal(0, 0.01, 3) for q in qs]))
puma = toolkit.load_robot("puma560")
poses = [puma.fk(q) for q in rng.uniform(puma.lower, puma.upper, (10, 6))]
was = [ik.compile_info.compiled for ik, _, _ in cases]
before = [[ik.step(q, t, 1e-3).q for q, t in zip(qs, ts)] for ik, qs, ts in cases]
before_ik = [toolkit.solve_ik(puma, T).q for T in poses]
done = cache.wait_for_builds(600)
now = [ik.compile_info.compiled for ik, _, _ in cases]
after = [[ik.step(q, t, 1e-3).q for q, t in zip(qs, ts)] for ik, qs, ts in cases]
after_ik = [toolkit.solve_ik(puma, T).q for T in poses]
pairs = zip(before + [before_ik], after + [after_ik])
gaps = [float(np.abs(np.array(a) - np.array(b)).max()) for a, b in pairs]
print(json.dumps({"was": was, "now": now, "done": done, "gaps": gaps}))
"""


@needs_cc
def test_background_swap_keeps_every_answer(tmp_path):
    """Steps and solves made interpreted (before the C code is ready) and compiled (after the
    swap, picked up by the same objects) agree to 1e-12: position steps of the PHANTOM, the
    Omni's steps against its parallelogram row (qrqp), Puma pose IK; in a fresh process with
    an empty cache."""
    done = run(SWAP, tmp_path, mode="background", timeout=900)
    assert done.returncode == 0, done.stderr[-2000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["was"] == [False, False] and out["now"] == [True, True] and out["done"], out
    assert max(out["gaps"]) <= 1e-12, out["gaps"]


@needs_cc
def test_the_disk_cache_stays_within_its_budget(tmp_path):
    for robot in ("phantom", "omni", "rrpr"):
        statics(tmp_path, robot, TOOLKIT_CACHE_BYTES="1")
        entries, size = cache.disk_info(tmp_path)
        assert entries == 1, "each build keeps only itself within a 1-byte budget"
    statics(tmp_path, "phantom", TOOLKIT_CACHE_BYTES=str(10**9))
    statics(tmp_path, "omni", TOOLKIT_CACHE_BYTES=str(10**9))
    assert cache.disk_info(tmp_path)[0] == 3  # rrpr kept, phantom and omni again


def test_bad_settings_are_refused_in_one_line(tmp_path):
    for env, field in (
        (dict(TOOLKIT_COMPILE="fast"), "TOOLKIT_COMPILE"),
        (dict(TOOLKIT_CACHE_BYTES="-3"), "TOOLKIT_CACHE_BYTES"),
    ):
        done = subprocess.run(
            [sys.executable, "-m", "toolkit", "run", "problems/phantom_4_statics.yaml"],
            capture_output=True,
            text=True,
            cwd=ROOT,
            env={**os.environ, "TOOLKIT_CACHE": str(tmp_path), **env},
            timeout=300,
        )
        assert (
            done.returncode == 2
            and f"toolkit: error: {field}:" in done.stderr
            and "Traceback" not in done.stderr
        )


def test_cache_info_and_the_cli(tmp_path):
    environment = {**os.environ, "TOOLKIT_CACHE": str(tmp_path), "TOOLKIT_COMPILE": "sync"}
    if HAS_CC:
        statics(tmp_path, "phantom")
    info = subprocess.run(
        [sys.executable, "-m", "toolkit", "cache", "info"],
        capture_output=True,
        text=True,
        env=environment,
        cwd=ROOT,
    )
    assert info.returncode == 0 and str(tmp_path) in info.stdout
    entries, size = cache.disk_info(tmp_path)
    assert f"{entries} libraries" in info.stdout and (size > 0) == HAS_CC
    cleared = subprocess.run(
        [sys.executable, "-m", "toolkit", "cache", "clear"],
        capture_output=True,
        text=True,
        env=environment,
        cwd=ROOT,
    )
    assert cleared.returncode == 0 and cache.disk_info(tmp_path) == (0, 0)
    report = toolkit.cache_info()
    assert report.disk_budget == cache.DEFAULT_BUDGET and report.mode in cache.MODES


QRQP_STEP = """
import json, sys, numpy as np, toolkit
r = toolkit.load_robot("tests/robots/ur5.urdf", tool="tool0")
plane = toolkit.HalfSpace("tool", (0, 0, 1), 0.5)
limits = [toolkit.JointLimits(), toolkit.VelocityLimits(), plane]
ik = toolkit.DifferentialIK(r, [toolkit.PoseTask("tool")], limits)
q = np.array([0.1, -1.2, 1.5, -0.8, 1.4, 0.3])
T = r.fk(q)
T[:3, 3] += [0.0, 0.0, 0.05]
info = ik.compile_info
print(json.dumps({"kind": ik.qp_solver, "compiled": info.compiled, "detail": info.detail,
                  "q": ik.step(q, T, 1e-3).q.tolist()}))
"""


@needs_cc
def test_a_step_with_a_qp_solver_inside_is_checked_where_it_is_well_posed_and_compiled(tmp_path):
    """A 6-joint step with a row (qrqp inside): its library is checked at the problem's sample
    (q in the middle of the limits, example targets; random inputs cross the joint limits, a QP
    qrqp refuses), so it is taken, and steps as the interpreted one does (to 1e-12)."""
    done = run(QRQP_STEP, tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["kind"] == "qrqp" and out["compiled"], out["detail"]
    interpreted = run(QRQP_STEP, tmp_path, mode="off")
    q_off = json.loads(interpreted.stdout.strip().splitlines()[-1])["q"]
    np.testing.assert_allclose(out["q"], q_off, rtol=0, atol=1e-12)
