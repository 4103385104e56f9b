"""How stiff a wall renders stably: a sweep of the wall's stiffness on the simulated device.

:func:`stiffness_sweep` runs a *trial* at each stiffness, in each of its conditions (without
and with the passivity controller), and reports the largest stable one against Colgate's
bound. Two trials: :class:`LoopTrial` (the haptic loop's protocol below, the default) and
:class:`toolkit.haptics.servo.ServoTrial` (the sheet's force servo and its wall,
:func:`toolkit.haptics.simulate_wall`).

Each run of :class:`LoopTrial`: the :class:`SimulatedDevice` starts at rest ``gap`` [m] above a horizontal
:class:`Plane` (normal +z); the hand's reference moves down ``push`` [m] over ``push_time``
[s] (past the plane) and holds; the :class:`HapticLoop` renders the plane (non-realtime) for
``duration`` [s]. The contact is **stable** when, over the last ``tail`` seconds, the device
stayed behind the surface at every tick (no bouncing off), no tick saturated, and the force's
peak-to-peak stayed below its mean (no sustained oscillation as large as the force itself):
quantisation chatter of an encoder count or two passes, a limit cycle does not.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from ..errors import InputError
from ..progress import Progress
from ..robot import Robot
from ..validation import as_finite, as_positive, as_vector
from .device import SimulatedDevice, UserHand
from .loop import HapticLoop, LoopResult
from .passivity import PassivityController, passivity_bound, tool_damping
from .shapes import Plane, Scene

MAX_SWEEP = 64
"""Most stiffnesses one sweep may try."""


class Trial(Protocol):
    """One wall run at a stiffness, for :func:`stiffness_sweep`.

    Attributes:
        normal: The wall's outward normal (world axes), for Colgate's bound.
        damping: The wall's damping B [N·s/m].
        period: The servo period T [s].
        conditions: Whether the passivity controller is on, for each run at a stiffness.
    """

    @property
    def normal(self) -> Any: ...

    @property
    def damping(self) -> float: ...

    @property
    def period(self) -> float: ...

    @property
    def conditions(self) -> tuple[bool, ...]: ...

    def __call__(self, robot: Robot, q0: np.ndarray, stiffness: float, passivity: bool) -> tuple[bool, Any]:
        """(whether the wall of ``stiffness`` [N/m] rendered stably, the run's record)."""
        ...


@dataclass
class StiffnessSweep:
    """Stability of the wall at each stiffness (and, when swept with it, with the passivity
    controller), against Colgate's bound.

    Attributes:
        stiffness: Stiffnesses tried [N/m], increasing.
        stable: Whether each rendered stably (without the controller).
        largest_stable: The largest K below which every K tried is stable [N/m] (0 if the
            first is not).
        passivity_bound: Colgate's ``2 (b − |B|) / T`` for the device alone [N/m].
        tool_damping: b, the device's damping at the tool along the wall's normal [N·s/m].
        stable_with_pc, largest_stable_with_pc: The same with the passivity controller, or
            None when the trial has no controller.
        runs: Per stiffness, the trial's record of each run, by condition
            (``"without_pc"``, ``"with_pc"``).
    """

    stiffness: np.ndarray
    stable: np.ndarray
    largest_stable: float
    passivity_bound: float
    tool_damping: float
    stable_with_pc: np.ndarray | None = None
    largest_stable_with_pc: float | None = None
    runs: list[dict[str, Any]] = field(default_factory=list)

    def __str__(self) -> str:
        with_pc = self.stable_with_pc
        rows = "\n".join(
            f"  K = {k:9.1f} N/m: {'stable' if a else 'UNSTABLE':8}"
            + ("" if with_pc is None else f"  with the controller: {'stable' if with_pc[n] else 'UNSTABLE'}")
            for n, (k, a) in enumerate(zip(self.stiffness, self.stable))
        )
        pc = "" if with_pc is None else f", {self.largest_stable_with_pc:g} N/m with the passivity controller"
        return (
            f"wall stiffness sweep:\n{rows}\nlargest stable K: {self.largest_stable:g} N/m{pc}; "
            f"Colgate's bound for the device alone 2(b − |B|)/T = {self.passivity_bound:.1f} N/m "
            f"(b = {self.tool_damping:.4f} N·s/m at the tool)"
        )


def contact_summary(result: LoopResult, tail: float) -> dict[str, Any]:
    """The last ``tail`` seconds of a wall run: force along z (mean, peak-to-peak) [N],
    saturated ticks, whether the contact was ever lost, the observer's final energy [J]."""
    keep = result.t >= result.t[-1] - tail
    fz = result.forces[keep, 2]
    lost = bool(np.any(result.contacts[keep] == 0))
    saturated = int(np.sum(result.scale[keep] < 1))
    mean, swing = float(np.mean(fz)), float(np.ptp(fz))
    return {
        "force_mean": mean,
        "force_ptp": swing,
        "saturated_ticks": saturated,
        "contact_lost": lost,
        "energy": float(result.energy[-1]),
        "stable": (not lost) and saturated == 0 and swing <= abs(mean),
    }


def wall_run(
    robot: Robot,
    q0: Any,
    stiffness: float,
    passivity: bool,
    gap: float = 0.005,
    push: float = 0.008,
    push_time: float = 0.3,
    duration: float = 1.5,
    rate: float = 1000.0,
    hand: UserHand | None = None,
    max_damping: float = 5.0,
    **device_options: Any,
) -> LoopResult:
    """One run of the protocol of the module docstring."""
    duration = as_positive(duration, "duration")
    gap, push = as_finite(gap, "gap"), as_finite(push, "push")
    push_time = as_positive(push_time, "push_time")
    base = hand or UserHand(damping=0.5)
    hand = UserHand(
        base.mass, base.stiffness, base.damping, ((0.0, 0.0, 0.0, 0.0), (push_time, 0.0, 0.0, -push))
    )
    device = SimulatedDevice(robot, q0, hand=hand, **device_options)
    top = device.tool_position()[2] - gap
    scene = Scene([Plane([0.0, 0.0, 1.0], top, stiffness=stiffness)])
    controller = PassivityController(1.0 / rate, enabled=passivity, max_damping=max_damping)
    return HapticLoop(device, scene, rate=rate, passivity=controller).run(duration, realtime=False)


@dataclass(frozen=True)
class LoopTrial:
    """The haptic loop's wall (the protocol of the module docstring) for
    :func:`stiffness_sweep`, without and with the passivity controller.

    Args:
        tail: Seconds at the end of each run judged for stability.
        options: For :func:`wall_run` (gap, push, push_time, duration, rate, hand,
            max_damping, and the :class:`SimulatedDevice`'s encoder_counts, velocity_cutoff,
            substep, ...).
    """

    tail: float = 0.3
    options: dict[str, Any] = field(default_factory=dict)
    conditions: tuple[bool, ...] = (False, True)
    normal = np.array([0.0, 0.0, 1.0])
    damping = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "tail", as_positive(self.tail, "tail"))
        if "rate" in self.options:  # the period is read before any run: a bad rate is said here
            as_positive(self.options["rate"], "rate")

    @property
    def period(self) -> float:
        return 1.0 / float(self.options.get("rate", 1000.0))

    def __call__(self, robot: Robot, q0: np.ndarray, stiffness: float, passivity: bool) -> tuple[bool, Any]:
        summary = contact_summary(wall_run(robot, q0, stiffness, passivity, **self.options), self.tail)
        return bool(summary["stable"]), summary


def stiffness_sweep(
    robot: Robot,
    q0: Any,
    stiffnesses: Any,
    trial: Trial | None = None,
    *,
    progress: Progress | None = None,
    **options: Any,
) -> StiffnessSweep:
    """The wall at each stiffness [N/m], in each of the trial's conditions.

    Args:
        robot: The arm (with actuator data).
        q0: Start configuration [rad].
        stiffnesses: The stiffnesses to try (at most 64).
        trial: What one run is (default :class:`LoopTrial`: the haptic loop without and with
            the passivity controller; :class:`toolkit.haptics.servo.ServoTrial`: the sheet's
            force servo and its wall).
        progress: Called with (runs done, runs).
        **options: Without a trial, for :class:`LoopTrial` (``tail`` and :func:`wall_run`'s).
    """
    if trial is None:
        tail = options.pop("tail", 0.3)
        trial = LoopTrial(tail, options)
    elif options:
        raise InputError(f"options {sorted(options)} go into the trial, not beside it", field="options")
    q0 = as_vector(q0, robot.dof, "q0")
    ks = np.sort(as_vector(stiffnesses, None, "stiffnesses"))
    if not 1 <= len(ks) <= MAX_SWEEP:
        raise InputError(f"give between 1 and {MAX_SWEEP} stiffnesses, got {len(ks)}", field="stiffnesses")
    bound = passivity_bound(robot, q0, trial.normal, trial.period, trial.damping)
    conditions = trial.conditions
    total = len(ks) * len(conditions)
    runs: list[dict[str, Any]] = []
    flags: dict[bool, list[bool]] = {pc: [] for pc in conditions}
    for k, K in enumerate(ks):
        row = {}
        for pc in conditions:
            ok, record = trial(robot, q0, float(K), pc)
            row["with_pc" if pc else "without_pc"] = record
            flags[pc].append(ok)
            if progress is not None:
                progress(len(conditions) * k + len(row), total)
        runs.append(row)
    stable = {pc: np.array(flags[pc]) for pc in conditions}
    return StiffnessSweep(
        ks,
        stable.get(False, np.zeros(len(ks), bool)),
        _largest(ks, flags.get(False, [])),
        bound,
        tool_damping(robot, q0, trial.normal),
        stable.get(True),
        _largest(ks, flags[True]) if True in flags else None,
        runs,
    )


def _largest(ks: np.ndarray, stable: list[bool]) -> float:
    """The largest K [N/m] below which every K tried (increasing) is stable; 0 if the first is not."""
    best = 0.0
    for K, ok in zip(ks, stable):
        if not ok:
            break
        best = float(K)
    return best
