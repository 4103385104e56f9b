"""The haptic servo loop: a dedicated thread, a fixed rate, its timing measured, and failing safe.

Each tick (period T = 1/rate):

1. ``q, dq = device.read()``, checked (:class:`toolkit.haptics.safety.ReadingCheck`: finite,
   and no jump faster than the joints can move); the tool point p and its velocity
   ``v = J dq`` (one compiled call for p and J);
2. the proxy moves and gives the force on the hand (:class:`toolkit.haptics.proxy.Proxy`);
3. optionally the passivity controller adds its damper (:mod:`toolkit.haptics.passivity`);
4. the user's ``callback(state)`` runs, and may change ``state.force``;
5. when the run started with the device inside a shape, the force is ramped in linearly
   over ``ramp_in`` seconds (no full-force kick at the first tick);
6. ``allocate_force(robot, q, F, keep_direction=True)``: the efforts ``τ = Jᵀ (α F) + g(q)``
   with the largest α ∈ [0, 1] within the effort limits (the force keeps its direction
   when it saturates; gravity compensated), and ``device.command(τ)``;
7. ``device.advance(T)`` (a simulated device integrates one period; a real one waits).

**Failing safe.** Whatever ends a run — its last tick, :meth:`HapticLoop.stop`, an exception
of any kind in the callback or the device, an implausible reading, Ctrl-C in the caller's
thread, the end of the main thread (interpreter exit) — the last command the device
receives is zero torque, sent before :meth:`HapticLoop.run` returns or raises. A fault
raises :class:`toolkit.HapticFault` with the ticks recorded before it as ``.run`` (the
original exception as its ``__cause__``) and *latches* the loop: it runs again only after
:meth:`HapticLoop.clear_fault`. Ctrl-C re-raises ``KeyboardInterrupt`` once the zero is sent
(the ticks are in :attr:`HapticLoop.last_run`). The loop's thread is not a daemon and ends
within a tick when the main thread ends, so interpreter exit waits for its zero command; an
``atexit`` hook commands zero to the device of any loop still armed. Only ``os._exit`` or a
signal that kills the process (SIGKILL; SIGTERM without a handler) leave a command in
place: a real device must then rely on its amplifiers' own watchdog.

**Watchdog** (realtime runs, ``watchdog`` periods, 3 by default): when no tick has completed
for that long, a separate thread commands zero torque, and the run ends with a
``HapticFault`` (``reason="watchdog"``) as soon as the watchdog has fired, even while the
loop's thread is still blocked; the blocked tick's own command is then never sent. When the
device's own ``command`` is what blocks, the zero cannot get through either: the fault then
says "zero torque NOT confirmed" (after 2 s), and the amplifiers' watchdog must act. A tick
blocked for ever (in the callback or the driver) also keeps the interpreter from exiting, its
zero sent: a second Ctrl-C ends it.

**Timing policy** (``realtime=True``): absolute deadlines ``t0 + k T`` on
``time.perf_counter()``, reached by spinning (busy-waiting) on it, not by ``time.sleep``,
whose wake-ups are late by tens to hundreds of µs. A tick that ends after the next deadline
is an *overrun*; the loop then skips to the next deadline still ahead (it never runs a burst
of late ticks to catch up). The result gives the period between tick starts (p50, p99,
max), the overruns, and the work per tick. Process-wide settings (signal handlers, the
interpreter's switch interval, priorities) are left alone; the compile cache's background
builder is held during a realtime run (:class:`toolkit.cache.hold_builds`: code generation
holds the GIL for milliseconds).

``realtime=False`` runs the same ticks as fast as they go (a simulated device's time still
advances T per tick): the same forces, deterministic, for tests and problem files; its
watchdog is off (no wall-clock deadline applies to simulated time).
"""

from __future__ import annotations

import atexit
import contextlib
import math
import threading
import time
import weakref
from collections.abc import Callable
from typing import cast

import numpy as np

from .. import cache
from ..errors import HapticFault, InputError
from ..fast import PerThreadFunction
from ..forces import allocate_force
from ..validation import as_positive
from .device import Device
from .passivity import PassivityController
from .proxy import Proxy
from .record import LoopResult, LoopTiming, Recording, TickState
from .safety import ReadingCheck, Watchdog, plausible_speed, ramp_ticks
from .shapes import Scene

__all__ = ["HapticLoop", "LoopResult", "LoopTiming", "TickState"]

MAX_RATE = 20_000.0
"""Highest loop rate accepted [Hz]."""
MAX_SECONDS = 600.0
"""Longest run accepted [s]."""
MAX_TICKS = 2_500_000
"""Most ticks one run may record (600 s at about 4 kHz)."""
DEFAULT_RAMP_IN = 0.5
"""Time over which a run that starts inside a shape ramps its force in [s]."""
RELEASE_WAIT = 1.0
"""Longest wait [s] for the loop's thread to send its zero command after Ctrl-C, before the
caller's thread sends it itself."""

_ARMED: weakref.WeakSet[HapticLoop] = weakref.WeakSet()
"""Loops whose run has started and not yet sent its zero command (for the atexit hook)."""


@atexit.register
def _release_all() -> None:
    for loop in list(_ARMED):
        loop._send_zero()


def _kinematics_function(robot) -> PerThreadFunction:
    return robot.memo.get(("haptics_kinematics",), lambda: PerThreadFunction(robot.casadi.kinematics))


class _Tripped(Exception):
    """The watchdog fired while this tick ran: its command must not be sent."""


def _check_options(rate: float, callback, passivity, watchdog, ramp_in: float):
    """The loop's numeric options, checked: (rate, passivity, watchdog periods or None, ramp_in)."""
    rate = as_positive(rate, "rate")
    if not 1.0 <= rate <= MAX_RATE:
        raise InputError(f"must be between 1 and {MAX_RATE:g} Hz, got {rate:g}", field="rate")
    if callback is not None and not callable(callback):
        raise InputError(f"expected a callable, got {callback!r}", field="callback")
    if passivity is True:
        passivity = PassivityController(1.0 / rate)
    elif passivity is False:
        passivity = None
    if passivity is not None and not isinstance(passivity, PassivityController):
        raise InputError(
            f"expected a PassivityController, True or None, got {passivity!r}", field="passivity"
        )
    if watchdog is not None:
        watchdog = as_positive(watchdog, "watchdog")
        if not 1.0 <= watchdog <= 10_000:
            raise InputError(
                f"must be between 1 and 10,000 periods (or None), got {watchdog:g}", field="watchdog"
            )
    ramp_in = as_positive(ramp_in, "ramp_in", allow_zero=True)
    if ramp_in > MAX_SECONDS:
        raise InputError(f"must be at most {MAX_SECONDS:g} s, got {ramp_in:g}", field="ramp_in")
    return rate, passivity, watchdog, ramp_in


class HapticLoop:
    """The servo loop of a device rendering a scene (see the module docstring).

    Args:
        device: A :class:`Device` (e.g. :class:`SimulatedDevice`).
        scene: The :class:`Scene` to render.
        rate: Ticks per second [Hz] (1 to 20,000).
        callback: ``callback(state: TickState)``, called each tick before the force is sent.
        passivity: A :class:`PassivityController`, True for one at this rate, or None.
        gravity_compensation: Add g(q) to the efforts.
        proxy_iterations: The proxy's re-linearisations per tick.
        watchdog: Deadline of a realtime tick, in periods (1 to 10,000), or None for no watchdog.
        max_joint_speed: Plausible joint speed [rad/s or m/s] (a number or one per joint; inf
            for no jump check); default 5 × the robot file's velocity limits.
        ramp_in: Time [s] over which a run that starts with the device inside a shape ramps its
            force in (0: no ramp).

    A loop runs one run at a time; its device and proxy are its own (not shared). The
    device's ``command`` may be called from the watchdog's thread and at interpreter exit.
    """

    def __init__(
        self,
        device: Device,
        scene: Scene,
        rate: float = 1000.0,
        callback: Callable[[TickState], None] | None = None,
        passivity: PassivityController | bool | None = None,
        gravity_compensation: bool = True,
        proxy_iterations: int = 4,
        *,
        watchdog: float | None = 3.0,
        max_joint_speed: object = None,
        ramp_in: float = DEFAULT_RAMP_IN,
    ) -> None:
        if not isinstance(device, Device):
            raise InputError(
                f"expected a Device (read, command, advance, close), got {device!r}", field="device"
            )
        if not isinstance(scene, Scene):
            raise InputError(f"expected a haptics.Scene, got {scene!r}", field="scene")
        rate, self.passivity, self.watchdog, self.ramp_in = _check_options(
            rate, callback, passivity, watchdog, ramp_in
        )
        self.device, self.scene, self.rate, self.callback = device, scene, rate, callback
        self.period = 1.0 / rate
        self.gravity_compensation = bool(gravity_compensation)
        self.robot = device.robot
        self.max_joint_speed = plausible_speed(self.robot, max_joint_speed)
        self.proxy = Proxy(scene, self._tool_point(device.read()[0]), iterations=proxy_iterations)
        self.last_run: LoopResult | None = None
        """The ticks of the last run that ended (also after Ctrl-C or a fault)."""
        self._lock = threading.Lock()  # one command at a time: the loop's or the watchdog's zero
        self._outcome_lock = threading.Lock()
        self._stop, self._ended = threading.Event(), threading.Event()
        self._thread: threading.Thread | None = None
        self._alive = False
        self._tripped = False
        self._fault: HapticFault | None = None
        self._outcome: LoopResult | HapticFault | None = None
        self._recording: Recording | None = None

    def _tool_point(self, q: np.ndarray) -> np.ndarray:
        f = _kinematics_function(self.robot).get()
        f.flat_inputs[0][:] = q
        f.evaluate()
        return f.flat_outputs[0].copy()

    # -- running -------------------------------------------------------------------------
    def run(self, seconds: float, realtime: bool = True) -> LoopResult:
        """Run ``seconds × rate`` ticks in the loop's thread and wait for them.

        Returns:
            The :class:`LoopResult` (``stopped`` if :meth:`stop` ended it early).

        Raises:
            InputError: for a bad duration (at most 600 s and 2,500,000 ticks), or a loop that
                is running or latched after a fault.
            HapticFault: the run ended on a fault (zero torque already sent); ``.run`` holds
                the ticks recorded.
            KeyboardInterrupt: Ctrl-C, once the zero torque is sent.
        """
        self.start(seconds, realtime)
        return self.join()

    def start(self, seconds: float, realtime: bool = True) -> None:
        """Start a run in the loop's thread and return at once (:meth:`join` waits for it)."""
        seconds = as_positive(seconds, "seconds")
        if seconds > MAX_SECONDS:
            raise InputError(f"must be at most {MAX_SECONDS:g} s, got {seconds:g}", field="seconds")
        ticks = max(1, round(seconds * self.rate))
        if ticks > MAX_TICKS:
            raise InputError(
                f"asks for {ticks:,} ticks; at most {MAX_TICKS:,} (shorten it or lower the rate)",
                field="seconds",
            )
        if self._alive:
            raise InputError("this loop is already running (one run at a time)", field="loop")
        if self._fault is not None:
            raise InputError(
                f"the last run ended on a fault ({self._fault.reason}: {self._fault.message}); "
                "call clear_fault() to run again",
                field="loop",
            )
        self._stop.clear()
        self._ended.clear()
        self._tripped, self._outcome, self._recording = False, None, None
        self._alive = True
        _ARMED.add(self)
        self._thread = threading.Thread(target=self._main, args=(ticks, bool(realtime)), name="haptic-loop")
        try:
            self._thread.start()
        except BaseException:
            self._alive = False
            _ARMED.discard(self)
            raise

    def stop(self) -> None:
        """Ask the running loop to stop after its current tick."""
        self._stop.set()

    @property
    def running(self) -> bool:
        """True while the loop's thread lives (from :meth:`start` to its zero command)."""
        return self._alive

    @property
    def fault(self) -> HapticFault | None:
        """The fault that latched the loop, or None."""
        return self._fault

    def clear_fault(self) -> None:
        """Unlatch the loop after a fault (the explicit call a restart needs)."""
        if self._alive:
            raise InputError("the loop's thread is still running (blocked in a tick?)", field="loop")
        self._fault = None

    def join(self) -> LoopResult:
        """Wait for the run to end and return its result (see :meth:`run`)."""
        if self._thread is None:
            raise InputError("the loop has not been started", field="loop")
        try:
            self._ended.wait()  # our own event: an interrupted Thread.join() would lie about the thread
        except KeyboardInterrupt:
            self._release_after_interrupt()
            raise
        outcome = self._outcome
        if not self._tripped:  # the thread is past its zero command: let it end
            try:
                self._thread.join(timeout=RELEASE_WAIT)
            except KeyboardInterrupt:
                self._release_after_interrupt()
                raise
        if isinstance(outcome, HapticFault):
            self._fault = outcome
            raise outcome
        assert outcome is not None  # _ended is set after _finish
        return outcome

    # -- safety --------------------------------------------------------------------------
    def _send_zero(self) -> None:
        """Command zero torque under the command lock (a failing device is tried once more).

        Should the lock stay held for ``RELEASE_WAIT`` (a tick blocked inside the device's own
        ``command``), the zero is sent without it: nothing is sent after it either way, since
        the blocked tick was the last."""
        zero = np.zeros(self.robot.dof)
        locked = self._lock.acquire(timeout=RELEASE_WAIT)
        try:
            for _ in range(2):
                try:
                    self.device.command(zero)
                    return
                except Exception:  # noqa: BLE001 - nothing better to do than try again
                    continue
        finally:
            if locked:
                self._lock.release()

    def _release_after_interrupt(self) -> None:
        """Ctrl-C in the caller's thread: stop the loop and wait (bounded, further Ctrl-C
        ignored) for its zero command; send it from here if the loop's thread is stuck."""
        self.stop()
        deadline = time.monotonic() + max(RELEASE_WAIT, 20 * self.period)
        while not self._ended.is_set() and time.monotonic() < deadline:
            try:
                self._ended.wait(0.05)
            except KeyboardInterrupt:
                continue
        if not self._ended.is_set():
            self._tripped = True  # the stuck tick must not command after this
            self._send_zero()
        if isinstance(self._outcome, LoopResult):
            self.last_run = self._outcome

    def _zero_within(self, timeout: float) -> bool:
        """:meth:`_send_zero` from a thread of its own, waited for ``timeout`` [s]: whether the
        device took the zero command (False when its ``command`` blocks, as the tick's did)."""
        sent = threading.Event()

        def send() -> None:
            self._send_zero()
            sent.set()

        threading.Thread(target=send, name="haptic-zero", daemon=True).start()
        return sent.wait(timeout)

    def _on_watchdog(self, late: float) -> None:
        """The watchdog's thread: no tick completed for ``late`` [s]."""
        self._tripped = True  # read under the lock by the tick about to command
        confirmed = self._zero_within(2 * RELEASE_WAIT)  # the lock's wait, then a blocked command
        recording = self._recording
        self._finish(
            HapticFault(
                f"no tick completed for {late * 1e3:.1f} ms (watchdog at {self.watchdog:g} periods "
                f"of {self.period * 1e3:g} ms)"
                + ("" if confirmed else "; the device's command() did not return: zero torque NOT confirmed"),
                reason="watchdog",
                run=None if recording is None else recording.result(),
            )
        )
        self.stop()

    def _finish(self, outcome: LoopResult | HapticFault) -> None:
        """The run's outcome, set once (the watchdog's fault wins over the stuck tick's end)."""
        with self._outcome_lock:
            if self._outcome is None:
                self._outcome = outcome
                self.last_run = outcome if isinstance(outcome, LoopResult) else cast(LoopResult, outcome.run)
        self._ended.set()

    def _main(self, ticks: int, realtime: bool) -> None:
        watchdog = None
        try:
            if realtime and self.watchdog is not None:
                watchdog = Watchdog(self.watchdog * self.period, self._on_watchdog)
            with cache.hold_builds() if realtime else contextlib.nullcontext():  # no GIL-bound builds
                outcome: LoopResult | HapticFault = _Run(self, ticks, realtime, watchdog).ticks()
        except HapticFault as fault:
            if fault.run is None:
                fault.run = self._partial()
            outcome = fault
        except BaseException as exc:  # noqa: BLE001 - any failure must end in zero torque
            outcome = HapticFault(f"the loop failed: {exc!r}", reason="loop", run=self._partial())
            outcome.__cause__ = exc
        finally:
            self._send_zero()
            if watchdog is not None:
                watchdog.stop()
        self._finish(outcome)
        _ARMED.discard(self)
        self._alive = False

    def _partial(self) -> LoopResult | None:
        return None if self._recording is None else self._recording.result()


class _Run:
    """One run's ticks, in the loop's thread (its buffers are that thread's own)."""

    def __init__(self, loop: HapticLoop, n: int, realtime: bool, watchdog: Watchdog | None) -> None:
        self.loop, self.n, self.realtime, self.watchdog = loop, n, realtime, watchdog
        robot = loop.robot
        self.recording = loop._recording = Recording(n, robot.dof)
        self.kin = _kinematics_function(robot).get()
        self.q_in, self.p_out, self.J_out = (
            self.kin.flat_inputs[0],
            self.kin.flat_outputs[0],
            self.kin.outputs[1],
        )
        self.check = ReadingCheck(robot.dof, loop.max_joint_speed)
        self.ramp = 0  # ticks of the start-up ramp (decided at the first tick)
        self.p_last: np.ndarray | None = None
        self.main = threading.main_thread()

    def ticks(self) -> LoopResult:
        """Run the ticks (see the module docstring); returns the result or raises HapticFault."""
        loop, rec, T = self.loop, self.recording, self.loop.period
        starts, ends = rec.arrays["start"], rec.arrays["end"]
        clock, stopping, main_alive = time.perf_counter, loop._stop.is_set, self.main.is_alive
        self.warm_up()
        start = clock()
        self.deadline, self.overruns, last_read = start, 0, start
        watchdog = self.watchdog
        if watchdog is not None:
            watchdog.start()
        for k in range(self.n):
            if stopping() or not main_alive():
                break
            now = self.wait() if self.realtime else clock()
            starts[k] = now
            elapsed = max(now - last_read, T) if self.realtime else T
            last_read = now
            try:
                self.tick(k, elapsed)
            except _Tripped:
                break
            rec.done = k + 1
            if watchdog is not None:
                watchdog.kick()
            if self.realtime:
                ends[k] = self.schedule(clock())
        duration = clock() - start
        if watchdog is not None:
            watchdog.stop()
        loop._send_zero()  # before the result's arithmetic, not after
        return rec.result(rec.timing(self.overruns, loop.rate, duration) if self.realtime else None)

    def wait(self) -> float:
        """Spin to the next deadline; the time it is reached [s, perf_counter]."""
        clock, deadline = time.perf_counter, self.deadline
        now = clock()
        while now < deadline:
            now = clock()
        return now

    def schedule(self, end: float) -> float:
        """The next deadline after a tick that ended at ``end``: one period on, or, after an
        overrun, the next one still ahead (no burst of late ticks). Returns ``end``."""
        T = self.loop.period
        self.deadline += T
        if end > self.deadline:
            self.overruns += 1
            self.deadline += math.ceil((end - self.deadline) / T) * T
        return end

    def warm_up(self) -> None:
        """Build this thread's buffers of the statics (nothing is sent), so that the first
        tick costs what the others do and the watchdog's first deadline is a fair one."""
        q = self.device_call("read", self.loop.device.read)[0]
        self.allocate(q, np.zeros(3))

    def tick(self, k: int, elapsed: float) -> None:
        """One tick: read, render, command, record, advance (``elapsed`` [s] since the last read)."""
        loop, device = self.loop, self.loop.device
        q, dq = self.device_call("read", device.read)
        self.check.check(q, dq, elapsed)
        self.q_in[:] = q
        self.kin.evaluate()
        p = self.p_out.copy()
        v = self.J_out @ dq
        contact = loop.proxy.update(p, v)
        F = contact.force
        if loop.passivity is not None:
            F = loop.passivity.step(F, v, p - (p if self.p_last is None else self.p_last))
        t = getattr(device, "t", k * loop.period)
        if loop.callback is not None:
            F = self.call_back(TickState(k, t, q, dq, p, v, contact, F))
        ramp = self.ramp_factor(k, contact.penetration)
        result = self.allocate(q, F if ramp == 1.0 else ramp * F)
        self.command(result.tau if loop.gravity_compensation else result.tau - result.gravity)
        if loop.passivity is not None:
            loop.passivity.record(result.force)
        self.write(k, t, F, result, contact, p, v, q, ramp)
        self.p_last = p
        self.device_call("advance", device.advance, loop.period)

    def device_call(self, name: str, method: Callable, *args: object):
        try:
            return method(*args)
        except BaseException as exc:  # noqa: BLE001 - a driver's failure of any kind is a fault
            raise HapticFault(f"the device's {name}() raised {exc!r}", reason="device") from exc

    def call_back(self, state: TickState) -> np.ndarray:
        """The user's callback; its force, checked (a fault if it raised or left a bad force)."""
        try:
            cast(Callable, self.loop.callback)(state)  # called only when there is one
            F = np.asarray(state.force, dtype=float)
        except BaseException as exc:  # noqa: BLE001 - SystemExit, KeyboardInterrupt included
            raise HapticFault(f"the callback raised {exc!r}", reason="callback") from exc
        if F.shape != (3,) or not np.all(np.isfinite(F)):
            raise HapticFault(
                f"the callback set a force that is not a finite 3-vector: {F}",
                reason="callback",
                field="force",
            )
        return F

    def ramp_factor(self, k: int, penetration: float) -> float:
        """The start-up ramp's factor at tick k: (k + 1)/n over the first n ticks of a run that
        started inside a shape, else 1."""
        if k == 0 and penetration > 0.0 and self.loop.ramp_in > 0:
            self.ramp = ramp_ticks(self.loop.ramp_in, self.loop.rate)
        return (k + 1) / self.ramp if k < self.ramp else 1.0

    def allocate(self, q: np.ndarray, F: np.ndarray):
        try:
            return allocate_force(self.loop.robot, q, F, keep_direction=True)
        except Exception as exc:  # noqa: BLE001 - efforts that cannot be sent end the run
            raise HapticFault(f"no efforts to send: {exc}", reason="command") from exc

    def command(self, tau: np.ndarray) -> None:
        """Send τ unless the watchdog fired meanwhile (then the run ends, its zero stands)."""
        loop = self.loop
        with loop._lock:
            if loop._tripped:
                raise _Tripped
            self.device_call("command", loop.device.command, tau)

    def write(self, k: int, t: float, F, result, contact, p, v, q, ramp: float) -> None:
        """Tick k's row of the recording."""
        a, pc = self.recording.arrays, self.loop.passivity
        a["t"][k] = t
        a["forces"][k], a["force_desired"][k] = result.force, F
        a["proxy"][k], a["position"][k], a["velocity"][k], a["q"][k] = contact.proxy, p, v, q
        a["penetration"][k] = contact.penetration
        a["scale"][k] = 1.0 if result.scale is None else result.scale
        a["contacts"][k] = len(contact.shapes)
        a["ramp"][k] = ramp
        if pc is not None:
            a["energy"][k], a["pc_damping"][k] = pc.energy, pc.damping
