"""What a haptic run records: one row per tick, preallocated, and the result made from it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .proxy import Contact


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
        stopped: The run was stopped (or faulted) before its last tick.
        ramp: (k,) the start-up ramp's factor on the force (1 once ramped in; see
            :class:`toolkit.haptics.HapticLoop`'s ``ramp_in``).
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
    ramp: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.t)

    def __str__(self) -> str:
        k = len(self.t)
        s = (
            f"{k:,} ticks: max penetration {1e3 * float(np.max(self.penetration, initial=0)):.3f} mm, "
            f"max force {float(np.max(np.linalg.norm(self.forces, axis=1), initial=0)):.3f} N, "
            f"saturated ticks {int(np.sum(self.scale < 1))}"
        )
        return s + ("\n" + self.timing.table() if self.timing is not None else "")


_VECTORS = ("forces", "force_desired", "proxy", "position", "velocity")
_SCALARS = ("t", "penetration", "energy", "pc_damping", "start", "end")


class Recording:
    """The preallocated rows of a run of ``n`` ticks (nothing is allocated per tick).

    ``arrays[name][k]`` is written by the loop's thread for tick k; ``done`` counts the
    ticks written whole. :meth:`result` reads the first ``done`` rows (copies), so it may be
    called from another thread (the watchdog's) while the loop thread is stuck.
    """

    def __init__(self, n: int, dof: int) -> None:
        self.n = n
        self.done = 0
        self.arrays: dict[str, np.ndarray] = {name: np.zeros((n, 3)) for name in _VECTORS}
        self.arrays.update({name: np.zeros(n) for name in _SCALARS})
        self.arrays["scale"] = np.ones(n)
        self.arrays["ramp"] = np.ones(n)
        self.arrays["q"] = np.zeros((n, dof))
        self.arrays["contacts"] = np.zeros(n, dtype=int)

    def timing(self, overruns: int, rate: float, duration: float) -> LoopTiming | None:
        """The timing of the ticks done (None for fewer than two)."""
        done = self.done
        if done < 2:
            return None
        starts, ends = self.arrays["start"][:done], self.arrays["end"][:done]
        periods, work = np.diff(starts), ends - starts
        return LoopTiming(
            float(np.percentile(periods, 50)),
            float(np.percentile(periods, 99)),
            float(periods.max()),
            overruns,
            float(np.percentile(work, 50)),
            float(np.percentile(work, 99)),
            float(work.max()),
            done,
            rate,
            duration,
        )

    def result(self, timing: LoopTiming | None = None) -> LoopResult:
        """The ticks done, as a :class:`LoopResult` (copies of the rows)."""
        done = self.done
        a = {name: array[:done].copy() for name, array in self.arrays.items()}
        return LoopResult(
            a["t"],
            a["forces"],
            a["force_desired"],
            a["proxy"],
            a["position"],
            a["velocity"],
            a["penetration"],
            a["scale"],
            a["contacts"],
            a["energy"],
            a["pc_damping"],
            a["q"],
            timing,
            stopped=done < self.n,
            ramp=a["ramp"],
        )
