"""Robustness: shared objects across threads, the compile cache, extreme forces, honest statuses,
the viewer's server, and bad inputs that must give one-line errors instead of tracebacks or hangs."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import toolkit
from toolkit import haptics
from toolkit.forces import round_off_tolerance
from toolkit.reach import reach_shell

from .conftest import random_q

pytestmark = pytest.mark.slow  # subprocesses, browsers, compiles or long runs

ROOT = Path(__file__).resolve().parent.parent
TEST_ROBOTS = Path(__file__).parent / "robots"
THREADS = 4
CALLS = 10_000


@pytest.fixture
def fast_switching():
    """Make the interpreter switch threads every microsecond, so that races show."""
    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    yield
    sys.setswitchinterval(old)


def _threaded(fn, inputs: list) -> list:
    """``fn`` over ``inputs`` split between THREADS threads started together."""
    results: list = [None] * len(inputs)
    errors: list = []
    barrier = threading.Barrier(THREADS)

    def work(indices):
        barrier.wait()
        try:
            for i in indices:
                results[i] = fn(inputs[i])
        except Exception as exc:  # noqa: BLE001 (reported below)
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(range(k, len(inputs), THREADS),)) for k in range(THREADS)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors[:3]
    return results


def settled() -> None:
    """Let the background builds end, so that serial and threaded runs use the same code."""
    assert toolkit.cache.wait_for_builds(900)


def test_shared_differential_ik_gives_the_single_threaded_steps(phantom, fast_switching):
    ik = toolkit.DifferentialIK(phantom)
    ik.step(np.zeros(3), phantom.position(np.zeros(3)), 1e-3)
    settled()
    rng = np.random.default_rng(0)
    qs = random_q(phantom, THREADS * CALLS, seed=11)
    targets = [phantom.position(q) + rng.normal(0, 0.02, 3) for q in qs[:200]] * (len(qs) // 200)
    inputs = list(zip(qs, targets))

    def step(x):
        return ik.step(x[0], x[1], 1e-3).q

    serial = [step(x) for x in inputs]
    threaded = _threaded(step, inputs)
    differ = sum(not np.array_equal(a, b) for a, b in zip(serial, threaded))
    assert differ == 0, f"{differ} of {len(inputs)} threaded steps differ from the serial ones"

    def fast(x):  # no escape: compared with itself, serial
        return ik.step_fast(x[0], x[1], 1e-3).copy()

    serial = [fast(x) for x in inputs]
    assert all(np.array_equal(a, b) for a, b in zip(serial, _threaded(fast, inputs)))


def test_shared_omni_steps_are_history_free_with_their_fallbacks(fast_switching):
    """Omni steps from outside its parallelogram row (the compiled QP fails there and ProxSuite
    answers) mixed with ordinary ones: threads give the serial answers bit for bit, whatever
    each thread solved before (ProxSuite's warm start made them differ by 2e-14)."""
    omni = toolkit.load_robot("omni")
    ik = toolkit.DifferentialIK(omni)
    rng = np.random.default_rng(4)
    qs = rng.uniform(omni.lower, omni.upper, (2000, 3))
    targets = [omni.position(q) + rng.normal(0, 0.03, 3) for q in qs]
    inputs = list(zip(qs, targets))
    outside = sum(omni.joint_constraints[0].violation(omni, q) > 0 for q in qs)
    assert outside > 200
    ik.step(qs[0], targets[0], 0.01)
    settled()

    def step(x):
        return ik.step(x[0], x[1], 0.01).q

    serial = [step(x) for x in inputs]
    reversed_order = [step(x) for x in inputs[::-1]][::-1]  # another history, one thread
    assert all(np.array_equal(a, b) for a, b in zip(serial, reversed_order))
    assert all(np.array_equal(a, b) for a, b in zip(serial, _threaded(step, inputs)))


def test_shared_allocate_force_and_kinematics_give_the_single_threaded_answers(phantom, fast_switching):
    toolkit.allocate_force(phantom, np.zeros(3), np.full(3, 100.0))
    settled()
    rng = np.random.default_rng(1)
    qs = random_q(phantom, THREADS * CALLS, seed=12)
    forces = rng.normal(0, 3.0, (len(qs), 3))  # about half of them saturate
    inputs = list(zip(qs, forces))

    def allocate(x):
        r = toolkit.allocate_force(phantom, x[0], x[1])
        return np.r_[r.tau, r.force]

    serial = [allocate(x) for x in inputs]
    assert 0.2 < np.mean([toolkit.allocate_force(phantom, q, F).saturated for q, F in inputs[:500]]) < 0.9
    assert all(np.array_equal(a, b) for a, b in zip(serial, _threaded(allocate, inputs)))

    def kinematics(q):
        return np.r_[phantom.position(q), phantom.jacobian(q).ravel(), phantom.gravity(q)]

    serial = [kinematics(q) for q in qs]
    assert all(np.array_equal(a, b) for a, b in zip(serial, _threaded(kinematics, list(qs))))


def test_shared_solve_ik_gives_the_single_threaded_answers(robot, fast_switching):
    toolkit.solve_ik(robot, robot.position(robot.lower))
    settled()
    qs = random_q(robot, 4 * 150, seed=13)
    starts = random_q(robot, 4 * 150, seed=14)
    inputs = [(robot.position(q), q0) for q, q0 in zip(qs, starts)]

    def solve(x):
        r = toolkit.solve_ik(robot, x[0], x[1])
        return r.q, r.status, r.error

    serial = [solve(x) for x in inputs]
    for (q1, s1, e1), (q2, s2, e2) in zip(serial, _threaded(solve, inputs)):
        assert np.array_equal(q1, q2) and s1 == s2 and e1 == e2


def test_objects_built_from_threads_compile_without_touching_the_working_directory(tmp_path, monkeypatch):
    """Four threads build DifferentialIKs of one shape with four gains at once: one engine for
    all (the gain is an input), compiled, the working directory untouched, no build folder left;
    each step equals the interpreted one."""
    monkeypatch.setenv("TOOLKIT_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("TOOLKIT_COMPILE", "sync")  # built before each constructor returns
    robot = toolkit.load_robot("phantom")
    cwd = os.getcwd()
    built = _threaded(lambda k: toolkit.DifferentialIK(robot, gain=0.5 + 0.1 * k), list(range(THREADS)))
    assert os.getcwd() == cwd
    assert len({id(ik.engine) for ik in built}) == 1
    compiled = [ik.compile_info.compiled for ik in built]
    if any(compiled):  # a C compiler exists here
        assert all(compiled), [ik.compile_info.detail for ik in built]
        assert not list((tmp_path / "cache").glob(".build-*")), "a build directory was left behind"
    q, p = np.array([0.1, 0.5, 0.3]), robot.position([0.12, 0.5, 0.31])
    for k, ik in enumerate(built):
        serial = toolkit.DifferentialIK(robot, gain=0.5 + 0.1 * k, compiled=False).step(q, p, 1e-3).q
        np.testing.assert_allclose(ik.step(q, p, 1e-3).q, serial, rtol=0, atol=1e-15)


@pytest.mark.parametrize("solver", ["casadi", "proxqp"])
def test_any_finite_force_gets_efforts_within_the_limits(phantom, solver):
    rng = np.random.default_rng(2)
    qs = random_q(phantom, 1500, seed=15)
    for k, q in enumerate(qs):
        magnitude = 10.0 ** (-12 + 21 * k / (len(qs) - 1))  # 1e-12 … 1e9 N (MAX_FORCE)
        d = rng.normal(size=3)
        F = magnitude * d / np.linalg.norm(d)
        r = toolkit.allocate_force(phantom, q, F, solver=solver)
        J, g = phantom.jacobian(q), phantom.gravity(q)
        needed = J.T @ F + g
        assert np.all(np.abs(r.tau) <= phantom.effort_limit), (q, F, r)
        assert r.saturated == bool(np.any(np.abs(needed) > phantom.effort_limit)), (q, F)
        if r.saturated:  # what it returns is what it produces, to the problem's round-off
            tol = round_off_tolerance(J, g, r.force, phantom.effort_limit)
            assert np.max(np.abs(J.T @ r.force + g - r.tau)) <= tol
    assert toolkit.allocate_force(phantom, [0.1, 0.5, 0.3], [1000, 0, 0]).saturated  # issue 9's case


def test_keep_direction_gives_the_largest_achievable_multiple(phantom):
    rng = np.random.default_rng(3)
    checked = 0
    for q in random_q(phantom, 300, seed=16):
        F = rng.normal(0, 4.0, 3)
        r = toolkit.allocate_force(phantom, q, F, keep_direction=True)
        if not r.saturated:
            assert r.scale == 1.0 and np.array_equal(r.force, F)
            continue
        checked += 1
        J, g, limit = phantom.jacobian(q), phantom.gravity(q), phantom.effort_limit
        assert 0 <= r.scale < 1
        np.testing.assert_allclose(r.force, r.scale * F, rtol=0, atol=1e-15 * np.linalg.norm(F))
        assert np.all(np.abs(J.T @ r.force + g) <= limit * (1 + 1e-12))
        # maximal: a slightly larger multiple leaves the limits
        assert np.any(np.abs(J.T @ ((r.scale + 1e-9) * F) + g) > limit)
    assert checked > 50
    # the example: the nearest force flips the y component, the scaled one keeps it
    nearest = toolkit.allocate_force(phantom, [0.1, 0.5, 0.3], [3.0, 2.0, -5.0])
    scaled = toolkit.allocate_force(phantom, [0.1, 0.5, 0.3], [3.0, 2.0, -5.0], keep_direction=True)
    assert nearest.force[1] < 0 < scaled.force[1]


@pytest.mark.parametrize("name", ["puma3r", "offset3r"])
def test_unreachable_only_with_a_proof(name):
    robot = toolkit.load_robot(TEST_ROBOTS / f"{name}.yaml")
    assert robot.closed_form is None
    for q, q0 in zip(random_q(robot, 300, seed=17), random_q(robot, 300, seed=18)):
        result = toolkit.solve_ik(robot, robot.position(q), q0)
        assert result.status in ("converged", "not_found"), result  # reachable: never "unreachable"
    shell = reach_shell(robot)
    far = shell.centre + (shell.r_max + 0.01) * np.array([0.6, 0.0, 0.8])
    result = toolkit.solve_ik(robot, far)
    assert result.status == "unreachable" and result.nearest_point is not None
    # the shell's radius is the sum of the DH lengths √(a² + d²)
    lengths = [np.hypot(j.a, j.d) for j in robot.description.joints]
    assert shell.r_max == pytest.approx(sum(lengths))
    for q in random_q(robot, 200, seed=19):
        assert not shell.excludes(robot.position(q), margin=1e-12)


def _listening_inodes(pid: int) -> set[str]:
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            link = os.readlink(fd)
        except OSError:
            continue
        if link.startswith("socket:["):
            inodes.add(link[8:-1])
    return inodes


def _listeners() -> dict[str, tuple[str, int]]:
    """Listening TCP sockets by inode: (local address hex, port)."""
    found = {}
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A":  # LISTEN
                address, port = fields[1].split(":")
                found[fields[9]] = (address, int(port, 16))
    return found


def _server_children(parent: int) -> list[int]:
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                cmdline = (entry / "cmdline").read_bytes().split(b"\0")
            except OSError:
                continue
            if b"toolkit.viz.meshcat_server" in cmdline and str(parent).encode() in cmdline:
                pids.append(int(entry.name))
    return pids


@pytest.mark.parametrize("stop", [signal.SIGTERM, signal.SIGINT, signal.SIGKILL])
def test_viewer_listens_on_loopback_only_and_leaves_nothing_behind(stop):
    view = subprocess.Popen(
        [sys.executable, "-m", "toolkit", "view", "problems/phantom_4_statics.yaml"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = view.stdout.readline()
        assert "http://127.0.0.1:" in line, line + view.stderr.read()
        children = _server_children(view.pid)
        assert len(children) == 1
        listeners = _listeners()
        inodes = [i for i in _listening_inodes(children[0]) if i in listeners]
        mine = [listeners[i] for i in inodes]
        assert len(mine) == 2  # the web page and the ZeroMQ socket
        assert all(address == "0100007F" for address, _ in mine), mine  # 127.0.0.1, never 0.0.0.0 or ::
        view.send_signal(stop)
        view.wait(timeout=20)
        deadline = time.monotonic() + 10  # an exiting process drops its cmdline before its sockets

        def alive() -> bool:
            return bool(_server_children(view.pid)) or bool(set(inodes) & set(_listeners()))

        while alive() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _server_children(view.pid), "the meshcat server outlived toolkit view"
        assert not set(inodes) & set(_listeners()), "its sockets still listen"
    finally:
        if view.poll() is None:
            view.kill()


def _cli(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "toolkit", *args], cwd=cwd, capture_output=True, text=True, timeout=120
    )


def _one_line_exit_2(result: subprocess.CompletedProcess, *needles: str) -> None:
    assert result.returncode == 2, result.stdout + result.stderr
    assert "Traceback" not in result.stderr and result.stderr.count("\n") == 1, result.stderr
    for needle in needles:
        assert needle in result.stderr, result.stderr


def test_oversized_and_deeply_nested_files_are_refused(tmp_path):
    nested = tmp_path / "nested.yaml"
    header = "title: t\nrobot: phantom\nkind: jacobian\n"
    nested.write_text(header + "inputs: {q: " + "[" * 1500 + "]" * 1500 + "}\n")
    _one_line_exit_2(_cli("run", str(nested)), str(nested), "nested deeper than 64 levels")
    big = tmp_path / "big.yaml"
    big.write_text(header + "inputs: {q: [0, 0, 0]}\n" + "# x\n" * 13_000_000)  # 52 MB
    _one_line_exit_2(_cli("run", str(big)), str(big), "file too large")
    robot = tmp_path / "robot.yaml"
    robot.write_text((ROOT / "robots" / "phantom.yaml").read_text().replace("L2: 0.134", "L2: 1.0e308"))
    _one_line_exit_2(_cli("check", str(robot)), str(robot), "params.L2")


def test_cli_mistakes_exit_2_in_one_line(tmp_path):
    _one_line_exit_2(_cli("check", "phantom", "--samples", "0"), "--samples")
    _one_line_exit_2(_cli("report", "problems", "-o", "/proc/x"), "/proc/x")


def test_api_mistakes_raise_one_line_value_errors(phantom):
    with pytest.raises(ValueError, match="restarts"):
        toolkit.solve_ik(phantom, [0, 0.2, 0.3], restarts=2.5)
    with pytest.raises(ValueError, match="restarts"):
        toolkit.solve_ik(phantom, [0, 0.2, 0.3], restarts=10**9)
    with pytest.raises(ValueError, match="tol"):
        toolkit.allocate_force(phantom, [0, 0.5, 0.5], [1, 0, 0], tol=float("nan"))
    ik = toolkit.DifferentialIK(phantom)
    q, p = np.array([0.1, 0.5, 0.3]), phantom.position([0.12, 0.5, 0.31])
    for dt in (1e-310, 0.0, -1e-3, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="dt"):
            ik.step(q, p, dt)
    with pytest.raises(ValueError, match="q"):
        ik.step([np.nan, 0.5, 0.3], p, 1e-3)
    # step_fast checks nothing, but a NaN never comes back as a valid-looking q
    assert np.all(np.isnan(ik.step_fast(np.array([np.nan, 0.5, 0.3]), p, 1e-3)))
    assert np.all(np.isnan(ik.step_fast(q, np.array([np.inf, 0, 0]), 1e-3)))
    assert np.all(np.isfinite(ik.step_fast(q, p, 1e-3)))
    with pytest.raises(ValueError, match="period"):
        haptics.simulate_wall(phantom, haptics.Plane([0, 0, 1.0], p[2], stiffness=400.0), q, period=1e-300)


def test_a_robot_that_evaluates_to_nan_is_refused_at_load(tmp_path):
    text = (ROOT / "robots" / "rrpr.yaml").read_text()
    huge = tmp_path / "huge.yaml"
    huge.write_text(text.replace("upper: 0.40", "upper: 1.0e308", 1))
    with pytest.raises(toolkit.RobotFileError, match="within ±1e"):
        toolkit.load_robot(huge)
    with pytest.raises(toolkit.RobotFileError, match="closed forms need the parameters L1"):
        toolkit.load_robot(TEST_ROBOTS / "phantom_without_L1.yaml")


def test_absurd_but_finite_inputs_are_refused_not_answered(phantom, rrpr):
    """Finite inputs whose model values overflow: an InputError naming the row or argument,
    never a NaN answer marked converged or a raw numpy error."""
    p = phantom.position((phantom.lower + phantom.upper) / 2)
    with pytest.raises(toolkit.InputError, match="targets: row 1: IK produced a non-finite result"):
        toolkit.solve_ik_batch(phantom, [p, [1e300, 0, 0]], workers=1)
    assert rrpr.ik([1e300, 0, 0]) == []  # the closed form overflows: no solution, no ValueError
    ik = toolkit.DifferentialIK(phantom)
    middle = (phantom.lower + phantom.upper) / 2
    assert np.isnan(ik.step_fast(middle, np.array([1e300, 0.0, 0.0]), 0.01)).all()
    with pytest.raises(toolkit.InputError, match="target"):
        ik.qp(middle, np.array([np.nan, 0.0, 0.0]), 0.01)
    with pytest.raises(toolkit.InputError, match="dt: must be at least"):
        ik.qp(middle, p, 1e-300)


def test_malformed_options_are_refused_in_one_line(phantom):
    from toolkit.batch import kinematics_batch
    from toolkit.ik.limits import HalfSpace, LinearJointLimit

    p = phantom.position((phantom.lower + phantom.upper) / 2)
    for tasks in ("tool", ["tool"]):
        with pytest.raises(toolkit.InputError, match="tasks"):
            toolkit.solve_ik(phantom, p, tasks=tasks)
    for outputs in (("position", "position"), None):
        with pytest.raises(toolkit.InputError, match="outputs"):
            kinematics_batch(phantom, np.zeros((2, 3)), outputs)
    with pytest.raises(toolkit.InputError, match="q: expected an array of numbers"):
        kinematics_batch(phantom, [["0.1", "0.1", "0.1"]])
    for make, field in (
        (lambda: HalfSpace(offset="abc"), "offset"),
        (lambda: HalfSpace(offset=1j), "offset"),
        (lambda: HalfSpace(frame=3), "frame"),
        (lambda: LinearJointLimit("ab", [0], [1]), "G"),
        (lambda: LinearJointLimit([[1, 1, 0]], "a", [1]), "lower"),
    ):
        with pytest.raises(toolkit.InputError, match=field):
            make()


def test_no_restarts_is_a_valid_choice(phantom):
    result = toolkit.solve_ik(phantom, [5.0, 5.0, 5.0], restarts=0)  # out of reach: stalls at once
    assert result.status == "unreachable" and result.restarts == 0


def test_a_failed_compiled_solve_falls_back_instead_of_passing_stale_buffers():
    """From outside the Omni's parallelogram row the compiled qrqp call fails: the step must
    then solve the slack form from Python, as the default solver does (before, it read the
    residual left in its buffer, and step_fast returned that buffer's zeros)."""
    omni = toolkit.load_robot("omni")
    q = np.array([-0.03535243, 0.59975431, -1.56279615])  # breaks the row
    target = np.array([-0.0235292, 0.16667543, 0.07500094])
    reference = toolkit.DifferentialIK(omni).step(q, target, 0.05)
    ik = toolkit.DifferentialIK(omni, solver="qrqp")
    step = ik.step(q, target, 0.05)
    assert step.status in ("ok", "relaxed") and reference.status in ("ok", "relaxed")
    assert np.abs(step.q - reference.q).max() <= 1e-6
    assert np.abs(ik.step_fast(q, target, 0.05) - reference.q).max() <= 1e-6
