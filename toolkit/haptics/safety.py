"""What keeps a haptic run safe: a watchdog thread, the plausibility of readings, the start-up ramp.

- :class:`Watchdog`: a thread that calls ``trip`` when no tick has completed for
  ``deadline`` seconds (a callback or a driver that blocks, a stalled interpreter). It waits
  on an event with a timeout, so it wakes about once per deadline and never spins; it runs
  as soon as the interpreter lets it (at once when the loop's thread is blocked, within the
  interpreter's switch interval, 5 ms by default, when that thread holds the GIL).
- :class:`ReadingCheck`: a reading is refused when it is not finite, of the wrong length,
  when its speed dq is above the joints' plausible speed, or when it moved further since the
  last one than that speed allows
  (``JUMP_FACTOR`` × the robot file's velocity limits unless given: what no motor and no hand
  makes, an encoder glitch or a lost count).
- :func:`ramp_ticks`: how many ticks a force is ramped in over when a run starts with the
  device inside a shape (instead of a full-force kick at the first tick).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from ..errors import HapticFault, InputError
from ..validation import as_vector

if TYPE_CHECKING:
    from ..robot import Robot

JUMP_FACTOR = 5.0
"""Default plausible joint speed, as a multiple of the robot file's velocity limit."""


class Watchdog:
    """Calls ``trip(late)`` (``late`` [s] since the last completed tick) from its own thread
    when :meth:`kick` has not been called for ``deadline`` [s]; then it ends.

    The loop calls :meth:`kick` at the end of every tick (one attribute write).
    """

    def __init__(self, deadline: float, trip: Callable[[float], None]) -> None:
        self.deadline = deadline
        self.last = 0.0
        self._trip = trip
        self._done = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        """Start watching (the deadline counts from now)."""
        self.last = time.perf_counter()
        self._done.clear()
        self._thread = threading.Thread(target=self._watch, name="haptic-watchdog", daemon=True)
        self._thread.start()

    def kick(self) -> None:
        """A tick has completed."""
        self.last = time.perf_counter()

    def stop(self) -> None:
        """Stop watching and wait for the thread (it never blocks for longer than a deadline)."""
        self._done.set()
        thread = self._thread
        if thread is not None and thread is not threading.current_thread():
            thread.join(timeout=max(1.0, 4 * self.deadline))

    def _watch(self) -> None:
        while not self._done.is_set():
            late = time.perf_counter() - self.last
            if late > self.deadline:
                self._trip(late)
                return
            self._done.wait(self.deadline - late)


class ReadingCheck:
    """Refuses implausible device readings (see the module docstring).

    Args:
        dof: Joints of the device.
        max_speed: Plausible joint speed [rad/s or m/s] per joint (inf: no speed or jump check).
    """

    def __init__(self, dof: int, max_speed: np.ndarray) -> None:
        self.dof = dof
        self.max_speed = max_speed.tolist()
        self.previous: list[float] | None = None

    def check(self, q: np.ndarray, dq: np.ndarray, elapsed: float) -> None:
        """Raise :class:`HapticFault` (``reason="reading"``) for an implausible reading.

        Args:
            q, dq: The reading [rad, rad/s]. elapsed: Time since the previous reading [s].
        """
        values, speeds = q.tolist(), dq.tolist()
        if len(values) != self.dof or len(speeds) != self.dof:
            raise HapticFault(
                f"the device read q of {len(values)} and dq of {len(speeds)} values, expected {self.dof}",
                reason="reading",
            )
        if not math.isfinite(sum(values) + sum(speeds)):
            raise HapticFault(
                f"the device read values that are not finite: q = {q}, dq = {dq}", reason="reading"
            )
        for j, (speed, limit) in enumerate(zip(speeds, self.max_speed)):
            if abs(speed) > limit:  # a finite but impossible speed (1e300 rad/s) is not rendered
                raise HapticFault(
                    f"joint {j} read a speed of {speed:.4g}/s, above the plausible {limit:.4g}/s",
                    reason="reading",
                )
        previous, self.previous = self.previous, values
        if previous is None:
            return
        for j, (a, b, limit) in enumerate(zip(values, previous, self.max_speed)):
            if abs(a - b) > limit * elapsed:
                raise HapticFault(
                    f"joint {j} jumped {a - b:+.4g} in {elapsed * 1e3:.3g} ms "
                    f"({abs(a - b) / elapsed:.4g}/s, above the plausible {limit:.4g}/s)",
                    reason="reading",
                )


def plausible_speed(robot: Robot, max_joint_speed: object) -> np.ndarray:
    """The per-joint plausible speed [rad/s or m/s]: ``max_joint_speed`` (a number or one per
    joint, > 0, inf allowed), or ``JUMP_FACTOR`` × the robot's velocity limits."""
    if max_joint_speed is None:
        return JUMP_FACTOR * np.asarray(robot.velocity_limit, dtype=float)
    if np.isscalar(max_joint_speed):
        max_joint_speed = [max_joint_speed] * robot.dof
    speed = as_vector(max_joint_speed, robot.dof, "max_joint_speed", check_finite=False)
    if np.any(np.isnan(speed)) or np.any(speed <= 0):
        raise InputError(f"must be > 0 (inf for no check), got {speed}", field="max_joint_speed")
    return speed


def ramp_ticks(ramp_in: float, rate: float) -> int:
    """Ticks of the start-up ramp of ``ramp_in`` [s] at ``rate`` [Hz] (at least one)."""
    return max(1, round(ramp_in * rate))
