"""The haptic servo loop: a dedicated thread, a fixed rate, its timing measured.

Each tick (period T = 1/rate):

1. ``q, dq = device.read()``; the tool point p and its velocity ``v = J dq`` (one compiled
   call for p and J);
2. the proxy moves and gives the force on the hand (:class:`toolkit.haptics.proxy.Proxy`);
3. optionally the passivity controller adds its damper (:mod:`toolkit.haptics.passivity`);
4. the user's ``callback(state)`` runs, and may change ``state.force``;
5. ``allocate_force(robot, q, F, keep_direction=True)``: the efforts ``τ = Jᵀ (α F) + g(q)``
   with the largest α ∈ [0, 1] within the effort limits (the force keeps its direction
   when it saturates; gravity compensated), and ``device.command(τ)``;
6. ``device.advance(T)`` (a simulated device integrates one period; a real one waits).

**Timing policy** (``realtime=True``): absolute deadlines ``t0 + k T`` on
``time.perf_counter()``, reached by spinning (busy-waiting) on it, not by ``time.sleep``,
whose wake-ups are late by tens to hundreds of µs. A tick that ends after the next deadline
is an *overrun*; the loop then skips to the next deadline still ahead (it never runs a burst
of late ticks to catch up). The result gives the period between tick starts (p50, p99,
max), the overruns, and the work per tick. The loop runs in its own thread (``daemon``),
stops after its ticks, on :meth:`HapticLoop.stop`, or when the calling thread is
interrupted (Ctrl-C), and leaves nothing running; the device is then commanded zero torque.
Process-wide settings (the interpreter's switch interval, priorities) are left alone.

``realtime=False`` runs the same ticks as fast as they go (a simulated device's time still
advances T per tick): the same forces, deterministic, for tests and problem files.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, ToolkitError
from ..fast import PerThreadFunction
from ..forces import allocate_force
from ..validation import as_positive
from .device import Device
from .passivity import PassivityController
from .proxy import Contact, Proxy
from .shapes import Scene

MAX_RATE = 20_000.0
"""Highest loop rate accepted [Hz]."""
MAX_SECONDS = 600.0
"""Longest run accepted [s]."""
MAX_TICKS = 2_500_000
"""Most ticks one run may record (600 s at about 4 kHz)."""


@dataclass
class TickState:
    """What the callback sees each tick (it may change ``force``).

    Attributes:
        tick: Index of the tick. t: The device's time at the tick [s].
        q, dq: Measured joint values [rad] and speeds [rad/s].
        position, velocity: Tool point [m] and velocity [m/s], world axes.
        contact: The proxy's update (proxy position, active shapes, penetration).
        force: The force on the hand about to be rendered [N, world]; write a new 3-vector
            to change it (it is then saturated like any other).
    """

    tick: int
    t: float
    q: np.ndarray
    dq: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    contact: Contact
    force: np.ndarray


@dataclass
class LoopTiming:
    """Timing of a realtime run; periods between tick starts [s].

    Attributes:
        p50, p99, max: Of the period [s]. overruns: Ticks that ended after the next deadline.
        work_p50, work_p99, work_max: Time spent in a tick's work [s].
        ticks: Ticks run. rate: Asked rate [Hz]. duration: Wall time of the run [s].
    """

    p50: float
    p99: float
    max: float
    overruns: int
    work_p50: float
    work_p99: float
    work_max: float
    ticks: int
    rate: float
    duration: float
    policy: str = "spin-wait on time.perf_counter() to absolute deadlines; late ticks skip ahead"

    def table(self) -> str:
        """The timing as a small table (µs)."""
        us = 1e6
        return "\n".join(
            [
                f"loop at {self.rate:g} Hz (period {us / self.rate:.1f} µs): {self.ticks:,} ticks in "
                f"{self.duration:.2f} s; {self.policy}",
                f"  {'':12} {'p50':>10} {'p99':>10} {'max':>10}",
                f"  {'period [µs]':12} {self.p50 * us:10.1f} {self.p99 * us:10.1f} {self.max * us:10.1f}",
                f"  {'work [µs]':12} {self.work_p50 * us:10.1f} {self.work_p99 * us:10.1f} "
                f"{self.work_max * us:10.1f}",
                f"  overruns: {self.overruns} ({100 * self.overruns / max(self.ticks, 1):.3f} % of ticks)",
            ]
        )

    def __str__(self) -> str:
        return self.table()


@dataclass
class LoopResult:
    """What a run recorded, one row per tick.

    Attributes:
        t: The device's time at each tick [s].
        forces: (k, 3) force rendered on the hand, after saturation [N, world].
        force_desired: (k, 3) the force asked for (proxy, passivity controller, callback) [N].
        proxy: (k, 3) the proxy [m]. position: (k, 3) the measured tool point [m].
        velocity: (k, 3) its velocity [m/s]. penetration: (k,) ‖x_f − x_d‖ [m].
        scale: (k,) α of the saturation (1: not saturated). contacts: (k,) active shapes.
        energy: (k,) the passivity observer's W [J] (0 without a controller).
        pc_damping: (k,) the controller's α [N·s/m]. q: (k, dof) measured joint values [rad].
        timing: :class:`LoopTiming` of a realtime run, else None.
        stopped: The run was stopped before its last tick.
    """

    t: np.ndarray
    forces: np.ndarray
    force_desired: np.ndarray
    proxy: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    penetration: np.ndarray
    scale: np.ndarray
    contacts: np.ndarray
    energy: np.ndarray
    pc_damping: np.ndarray
    q: np.ndarray
    timing: LoopTiming | None = None
    stopped: bool = False

    def __str__(self) -> str:
        k = len(self.t)
        s = (
            f"{k:,} ticks: max penetration {1e3 * float(np.max(self.penetration, initial=0)):.3f} mm, "
            f"max force {float(np.max(np.linalg.norm(self.forces, axis=1), initial=0)):.3f} N, "
            f"saturated ticks {int(np.sum(self.scale < 1))}"
        )
        return s + ("\n" + self.timing.table() if self.timing is not None else "")


@dataclass
class _Record:
    n: int
    dof: int
    arrays: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = self.n
        for name in ("forces", "force_desired", "proxy", "position", "velocity"):
            self.arrays[name] = np.zeros((n, 3))
        for name in ("t", "penetration", "energy", "pc_damping", "start", "end"):
            self.arrays[name] = np.zeros(n)
        self.arrays["scale"] = np.ones(n)
        self.arrays["q"] = np.zeros((n, self.dof))
        self.arrays["contacts"] = np.zeros(n, dtype=int)


def _kinematics_function(robot) -> PerThreadFunction:
    return robot.memo.get(("haptics_kinematics",), lambda: PerThreadFunction(robot.casadi.kinematics))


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

    A loop runs one run at a time; its device and proxy are its own (not shared).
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
    ) -> None:
        if not isinstance(device, Device):
            raise InputError(
                f"expected a Device (read, command, advance, close), got {device!r}", field="device"
            )
        if not isinstance(scene, Scene):
            raise InputError(f"expected a haptics.Scene, got {scene!r}", field="scene")
        rate = as_positive(rate, "rate")
        if not 1.0 <= rate <= MAX_RATE:
            raise InputError(f"must be between 1 and {MAX_RATE:g} Hz, got {rate:g}", field="rate")
        if callback is not None and not callable(callback):
            raise InputError(f"expected a callable, got {callback!r}", field="callback")
        self.device, self.scene, self.rate, self.callback = device, scene, rate, callback
        self.period = 1.0 / rate
        if passivity is True:
            passivity = PassivityController(self.period)
        elif passivity is False:
            passivity = None
        if passivity is not None and not isinstance(passivity, PassivityController):
            raise InputError(
                f"expected a PassivityController, True or None, got {passivity!r}", field="passivity"
            )
        self.passivity = passivity
        self.gravity_compensation = bool(gravity_compensation)
        self.robot = device.robot
        self.proxy = Proxy(scene, self._tool(device.read()[0])[0], iterations=proxy_iterations)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._result: LoopResult | None = None
        self._error: BaseException | None = None

    def _tool(self, q: np.ndarray):
        f = _kinematics_function(self.robot).get()
        f.flat_inputs[0][:] = q
        f.evaluate()
        return f.flat_outputs[0].copy(), f.outputs[1].copy()

    # -- running -------------------------------------------------------------------------
    def run(self, seconds: float, realtime: bool = True) -> LoopResult:
        """Run ``seconds × rate`` ticks in the loop's thread and wait for them.

        Raises:
            InputError: for a bad duration (at most 600 s and 2,500,000 ticks).
            ToolkitError: what a tick raised (a callback's error, a diverging simulation).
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
        if self._thread is not None and self._thread.is_alive():
            raise InputError("this loop is already running", field="loop")
        self._stop.clear()
        self._result, self._error = None, None
        self._thread = threading.Thread(
            target=self._main, args=(ticks, bool(realtime)), name="haptic-loop", daemon=True
        )
        self._thread.start()

    def stop(self) -> None:
        """Ask the running loop to stop after its current tick."""
        self._stop.set()

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def join(self) -> LoopResult:
        """Wait for the run to end (Ctrl-C stops it) and return its result."""
        thread = self._thread
        if thread is None:
            raise InputError("the loop has not been started", field="loop")
        try:
            thread.join()  # interruptible by signals on POSIX (no polling: no wake-ups to disturb the loop)
        except KeyboardInterrupt:
            self.stop()
            thread.join()
            raise
        if self._error is not None:
            error, self._error = self._error, None
            raise error
        return self._result

    def _main(self, ticks: int, realtime: bool) -> None:
        try:
            self._result = self._ticks(ticks, realtime)
        except ToolkitError as exc:
            self._error = exc
        except Exception as exc:  # a callback's own error: carried to the caller's thread
            self._error = exc
        finally:
            try:
                self.device.command(np.zeros(self.robot.dof))
            except Exception:  # noqa: BLE001 - the run's own error matters more
                pass

    def _ticks(self, n: int, realtime: bool) -> LoopResult:
        robot = self.robot
        record = _Record(n, robot.dof)
        a = record.arrays
        device, proxy, pc, callback = self.device, self.proxy, self.passivity, self.callback
        T = self.period
        clock = time.perf_counter
        kin = _kinematics_function(robot).get()
        q_in, p_out, J_out = kin.flat_inputs[0], kin.flat_outputs[0], kin.outputs[1]
        gravity = self.gravity_compensation
        # the record's arrays as locals: one row written per tick, nothing allocated for it
        t_rec, forces, desired, proxy_rec = a["t"], a["forces"], a["force_desired"], a["proxy"]
        position, velocity, penetration, scale = a["position"], a["velocity"], a["penetration"], a["scale"]
        contacts, energy, pc_damping, q_rec = a["contacts"], a["energy"], a["pc_damping"], a["q"]
        starts, ends = a["start"], a["end"]
        update, command, advance, stopping = proxy.update, device.command, device.advance, self._stop.is_set
        overruns = 0
        start = clock()
        deadline = start
        done = 0
        p_last = None
        for k in range(n):
            if stopping():
                break
            if realtime:
                now = clock()
                while now < deadline:
                    now = clock()
                starts[k] = now
            q, dq = device.read()
            q_in[:] = q
            kin.evaluate()
            p = p_out.copy()
            v = J_out @ dq
            contact = update(p, v)
            F = contact.force
            if pc is not None:
                F = pc.step(F, v, p - (p if p_last is None else p_last))
            t = getattr(device, "t", k * T)
            if callback is not None:
                state = TickState(k, t, q, dq, p, v, contact, F)
                callback(state)
                F = np.asarray(state.force, dtype=float)
                if F.shape != (3,) or not np.all(np.isfinite(F)):
                    raise InputError(
                        f"the callback set a force that is not a finite 3-vector: {F}", field="force"
                    )
            result = allocate_force(robot, q, F, keep_direction=True)
            command(result.tau if gravity else result.tau - result.gravity)
            if pc is not None:
                pc.record(result.force)
                energy[k], pc_damping[k] = pc.energy, pc.damping
            t_rec[k] = t
            forces[k], desired[k] = result.force, F
            proxy_rec[k], position[k], velocity[k], q_rec[k] = contact.proxy, p, v, q
            penetration[k] = contact.penetration
            scale[k] = 1.0 if result.scale is None else result.scale
            contacts[k] = len(contact.shapes)
            p_last = p
            advance(T)
            done = k + 1
            if realtime:
                end = ends[k] = clock()
                deadline += T
                if end > deadline:  # the next tick starts late: skip to the next deadline ahead
                    overruns += 1
                    deadline += math.ceil((end - deadline) / T) * T
        duration = clock() - start
        keep = {name: array[:done] for name, array in a.items()}
        timing = None
        if realtime and done > 1:
            periods = np.diff(keep["start"])
            work = keep["end"] - keep["start"]
            timing = LoopTiming(
                float(np.percentile(periods, 50)),
                float(np.percentile(periods, 99)),
                float(periods.max()),
                overruns,
                float(np.percentile(work, 50)),
                float(np.percentile(work, 99)),
                float(work.max()),
                done,
                self.rate,
                duration,
            )
        return LoopResult(
            keep["t"],
            keep["forces"],
            keep["force_desired"],
            keep["proxy"],
            keep["position"],
            keep["velocity"],
            keep["penetration"],
            keep["scale"],
            keep["contacts"],
            keep["energy"],
            keep["pc_damping"],
            keep["q"],
            timing,
            stopped=done < n,
        )
