"""The haptic loop fails safe: whatever ends a run, the device's last command is zero torque.

Each test drives the real loop, the simulated PHANTOM (Pinocchio ABA, the motors' circuit) and
a real proxy; a thin wrapper records every command the device receives and can inject a bad
reading. Ctrl-C and interpreter exit run in a subprocess, as a user's program would.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import toolkit
from toolkit.haptics import HapticLoop, Plane, Scene, SimulatedDevice, Sphere, UserHand

ROOT = Path(__file__).resolve().parent.parent
Q_NOMINAL = np.array([0.1, 0.6, 0.4])


class RecordingDevice:
    """A simulated device whose commands are all kept; ``bad_reading`` replaces a reading."""

    def __init__(self, robot, q0=Q_NOMINAL, hand=None, bad_reading=None) -> None:
        self.sim = SimulatedDevice(robot, q0, hand=UserHand() if hand is None else hand)
        self.robot = robot
        self.commands: list[np.ndarray] = []
        self.reads = 0
        self.bad_reading = bad_reading  # (read index, function (q, dq) -> (q, dq))
        self.zero_seen = threading.Event()

    @property
    def t(self) -> float:
        return self.sim.t

    def read(self):
        q, dq = self.sim.read()
        self.reads += 1
        if self.bad_reading is not None and self.reads == self.bad_reading[0]:
            return self.bad_reading[1](q, dq)
        return q, dq

    def command(self, tau) -> None:
        tau = np.array(tau, dtype=float)
        self.commands.append(tau)
        if not np.any(tau):
            self.zero_seen.set()
        self.sim.command(tau)

    def advance(self, dt: float) -> None:
        self.sim.advance(dt)

    def close(self) -> None:
        self.sim.close()


def floor_above(device: RecordingDevice, depth: float = 0.003, stiffness: float = 500.0) -> Scene:
    """A floor ``depth`` [m] above the stylus: the loop pushes from its first tick."""
    top = device.sim.tool_position()[2] + depth
    return Scene([Plane([0, 0, 1], top, stiffness=stiffness)])


@pytest.mark.parametrize(
    "error", [RuntimeError("user code"), SystemExit(3), KeyboardInterrupt(), GeneratorExit()]
)
def test_a_callback_that_raises_anything_ends_in_zero_with_the_ticks(phantom, error):
    """Any exception in the callback (SystemExit, KeyboardInterrupt, GeneratorExit included):
    the device's last command is zero, the run raises HapticFault carrying the ticks recorded
    before it and the exception as its cause, and the loop is latched."""
    device = RecordingDevice(phantom)

    def callback(state):
        if state.tick == 25:
            raise error

    loop = HapticLoop(device, floor_above(device), callback=callback)
    with pytest.raises(toolkit.HapticFault) as caught:
        loop.run(0.2, realtime=False)
    fault = caught.value
    assert fault.reason == "callback" and fault.__cause__ is error
    assert len(fault.run.t) == 25 and np.all(np.linalg.norm(fault.run.forces, axis=1) > 0)
    assert np.any(device.commands[-2]) and not np.any(device.commands[-1])  # pushing, then zero
    assert not loop.running and loop.fault is fault and loop.last_run is fault.run
    with pytest.raises(toolkit.InputError, match="clear_fault"):
        loop.run(0.01, realtime=False)
    loop.clear_fault()
    assert len(loop.run(0.01, realtime=False).t) == 10


def test_the_watchdog_zeroes_a_blocked_tick_before_it_returns(phantom):
    """A callback that blocks: the watchdog's thread sends zero torque while the callback is
    still blocked (it waits for that zero, for up to 30 s), the blocked tick's own command is
    never sent, and the run raises a watchdog fault."""
    device = RecordingDevice(phantom)
    released_while_blocked = []

    def callback(state):
        if state.tick == 40:
            released_while_blocked.append(device.zero_seen.wait(timeout=30.0))

    # 200 periods: a loaded machine misses shorter deadlines before the blocking tick (seen: 39 ms)
    loop = HapticLoop(device, floor_above(device), callback=callback, watchdog=200)
    with pytest.raises(toolkit.HapticFault) as caught:
        loop.run(2.0, realtime=True)
    assert caught.value.reason == "watchdog" and "watchdog" in str(caught.value)
    deadline = time.monotonic() + 30.0  # run() raised at once; the blocked tick ends after
    while loop.running and time.monotonic() < deadline:
        time.sleep(0.01)
    assert released_while_blocked == [True] and not loop.running
    first_zero = next(k for k, tau in enumerate(device.commands) if not np.any(tau))
    assert all(not np.any(tau) for tau in device.commands[first_zero:])  # nothing pushed after it
    assert first_zero >= 40 and len(caught.value.run.t) <= 40


class StuckDriver(RecordingDevice):
    """A driver whose ``command`` blocks from its 41st call until ``unplug`` is set (a USB link
    gone mid-run): the zero command cannot get through either."""

    def __init__(self, robot) -> None:
        super().__init__(robot)
        self.unplug = threading.Event()

    def command(self, tau) -> None:
        if len(self.commands) >= 40:
            self.unplug.wait(timeout=60.0)
        super().command(tau)


def test_a_driver_whose_command_blocks_ends_the_run_with_a_fault_that_says_so(phantom):
    """The watchdog's zero cannot reach a device whose ``command`` blocks: run() still ends, in
    a watchdog fault saying zero torque is not confirmed (before, run() never returned)."""
    device = StuckDriver(phantom)
    loop = HapticLoop(device, floor_above(device), watchdog=200)
    try:
        with pytest.raises(toolkit.HapticFault) as caught:
            loop.run(2.0, realtime=True)
        assert caught.value.reason == "watchdog" and "NOT confirmed" in str(caught.value)
    finally:
        device.unplug.set()  # the link back: the blocked tick and the zero go through
    deadline = time.monotonic() + 30.0
    while loop.running and time.monotonic() < deadline:
        time.sleep(0.01)
    assert not loop.running and not np.any(device.commands[-1])


def test_stop_during_a_blocked_tick_cannot_outlast_the_watchdog(phantom):
    """stop() cannot end a blocked tick, but the watchdog zeroes the device meanwhile."""
    device = RecordingDevice(phantom)
    entered = threading.Event()

    def callback(state):
        if state.tick == 5:
            entered.set()
            device.zero_seen.wait(timeout=30.0)

    loop = HapticLoop(device, floor_above(device), callback=callback, watchdog=200)
    loop.start(5.0, realtime=True)
    assert entered.wait(timeout=30.0)
    loop.stop()
    with pytest.raises(toolkit.HapticFault, match="watchdog"):
        loop.join()
    assert device.zero_seen.is_set() and not np.any(device.commands[-1])


@pytest.mark.parametrize(
    "bad, what",
    [
        (lambda q, dq: (q * np.nan, dq), "not finite"),
        (lambda q, dq: (q, dq + np.inf), "not finite"),
        (lambda q, dq: (q + np.array([0.0, 1.0, 0.0]), dq), "jumped"),
        (lambda q, dq: (q[:2], dq[:2]), "expected 3"),
        (lambda q, dq: (q, dq + np.array([1e300, 0.0, 0.0])), r"read a speed of 1e\+300/s"),
    ],
)
def test_implausible_readings_are_faults_never_rendered(phantom, bad, what):
    """NaN, inf, a wrong length, or a jump of 1 rad in a millisecond (1000 rad/s, 20× the
    plausible speed): zero torque and a reading fault; no force computed from it."""
    device = RecordingDevice(
        phantom, bad_reading=(33, bad)
    )  # tick 30: the loop and its warm-up read twice first
    loop = HapticLoop(device, floor_above(device))
    with pytest.raises(toolkit.HapticFault, match=what) as caught:
        loop.run(0.2, realtime=False)
    assert caught.value.reason == "reading" and len(caught.value.run.t) == 30
    assert len(device.commands) == 31 and not np.any(device.commands[-1]) and np.any(device.commands[-2])


def test_a_run_that_starts_inside_a_shape_ramps_its_force_in(phantom):
    """The stylus 3 mm inside a sphere at the first tick: the force rises as (k+1)/n over
    ``ramp_in`` (n = 100 ticks here) instead of the full spring at once; started outside, the
    same contact gets no ramp."""
    forces = {}
    for ramp_in in (0.1, 0.0):
        device = RecordingDevice(phantom, hand=UserHand(stiffness=0.0, damping=0.0, mass=0.0))
        p = device.sim.tool_position()
        scene = Scene([Sphere(p + [0.0, 0.0, 0.017], 0.02, stiffness=300.0)])  # 3 mm deep
        forces[ramp_in] = HapticLoop(device, scene, ramp_in=ramp_in).run(0.2, realtime=False)
    ramped, kicked = forces[0.1], forces[0.0]
    assert np.linalg.norm(kicked.forces[0]) > 0.8  # K δ = 300 N/m × 3 mm: the kick
    np.testing.assert_allclose(ramped.ramp[:100], np.arange(1, 101) / 100, rtol=0, atol=1e-15)
    assert np.all(ramped.ramp[100:] == 1) and np.all(kicked.ramp == 1)
    ratio = np.linalg.norm(ramped.forces[:5], axis=1) / np.linalg.norm(ramped.force_desired[:5], axis=1)
    np.testing.assert_allclose(ratio, np.arange(1, 6) / 100, rtol=1e-12)
    np.testing.assert_allclose(ramped.forces[0], kicked.forces[0] / 100, rtol=1e-12)


def test_running_is_true_while_the_thread_lives_and_a_second_start_is_refused(phantom):
    device = RecordingDevice(phantom)
    loop = HapticLoop(device, Scene([]), watchdog=None)
    loop.start(5.0, realtime=True)
    assert loop.running
    with pytest.raises(toolkit.InputError, match="already running"):
        loop.start(0.1)
    loop.stop()
    assert loop.join().stopped and not loop.running
    assert not [t for t in threading.enumerate() if t.name.startswith("haptic-")]


@pytest.mark.slow
def test_the_device_refuses_two_threads_advancing_it(phantom):
    """Two threads advancing one simulated device: a DeviceError, not a mixed simulation."""
    device = SimulatedDevice(phantom, Q_NOMINAL)
    errors: list[BaseException] = []
    barrier = threading.Barrier(2)

    def advance_many():
        barrier.wait()
        try:
            for _ in range(3000):
                device.advance(1e-3)
        except toolkit.DeviceError as exc:
            errors.append(exc)

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # switch threads often, so that two advances overlap
    try:
        threads = [threading.Thread(target=advance_many) for _ in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(interval)
    assert errors and "two threads" in str(errors[0])


SCRIPT = """
import atexit, os, signal, sys, threading, time
import numpy as np
last = {}
atexit.register(lambda: print("LAST", last.get("tau"), flush=True))  # runs after toolkit's hooks
import toolkit
from toolkit.haptics import HapticLoop, Plane, Scene, SimulatedDevice

class Logged(SimulatedDevice):
    def command(self, tau):
        last["tau"] = np.array(tau, dtype=float).round(6).tolist()
        super().command(tau)

r = toolkit.load_robot("phantom")
device = Logged(r, np.array([0.1, 0.6, 0.4]))
top = device.tool_position()[2] + 0.003
loop = HapticLoop(device, Scene([Plane([0, 0, 1], top, stiffness=500.0)]), watchdog=None)
"""


def run_script(body: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", SCRIPT + textwrap.dedent(body)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=300,
    )


@pytest.mark.slow
def test_ctrl_c_during_run_sends_zero_before_it_raises():
    """SIGINT while run() waits: KeyboardInterrupt is raised only after the zero command, the
    loop says it is not running, and a new run can start (one thread per device)."""
    done = run_script(
        """
        threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
        try:
            loop.run(20.0)
        except KeyboardInterrupt:
            print("INTERRUPTED", last["tau"], loop.running, len(loop.last_run.t) > 0, flush=True)
        print("THREADS", [t.name for t in threading.enumerate() if t.name.startswith("haptic")])
        loop.run(0.05, realtime=False)
        """
    )
    assert done.returncode == 0, done.stderr
    assert "INTERRUPTED [0.0, 0.0, 0.0] False True" in done.stdout
    assert "THREADS []" in done.stdout and "LAST [0.0, 0.0, 0.0]" in done.stdout


@pytest.mark.slow
def test_ctrl_c_that_ends_the_program_leaves_zero_torque():
    """SIGINT, not caught: the program exits on KeyboardInterrupt with the device at zero."""
    done = run_script(
        """
        threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
        loop.run(20.0)
        """
    )
    assert done.returncode != 0 and "KeyboardInterrupt" in done.stderr
    assert "LAST [0.0, 0.0, 0.0]" in done.stdout


@pytest.mark.slow
def test_the_end_of_the_main_thread_stops_a_started_loop_with_zero():
    """start() then the script ends (or raises): the loop notices within a tick, sends zero,
    and the interpreter exits instead of pushing on for the 20 s asked."""
    for ending in ("pass", "raise RuntimeError('the program failed')"):
        done = run_script(
            f"""
            loop.start(20.0)
            time.sleep(0.2)
            assert any(last["tau"]), "the loop should push on the floor"
            {ending}
            """
        )
        assert "LAST [0.0, 0.0, 0.0]" in done.stdout, done.stdout + done.stderr
