"""How stiff a wall renders stably: a sweep of the simulated device, with and without the
passivity controller.

Each run: the :class:`SimulatedDevice` starts at rest ``gap`` [m] above a horizontal
:class:`Plane` (normal +z); the hand's reference moves down ``push`` [m] over ``push_time``
[s] (past the plane) and holds; the :class:`HapticLoop` renders the plane (non-realtime) for
``duration`` [s]. The contact is **stable** when, over the last ``tail`` seconds, the device
stayed behind the surface at every tick (no bouncing off), no tick saturated, and the force's
peak-to-peak stayed below its mean (no sustained oscillation as large as the force itself):
quantisation chatter of an encoder count or two passes, a limit cycle does not.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..robot import Robot
from ..validation import as_finite, as_positive, as_vector
from .device import SimulatedDevice, UserHand
from .loop import HapticLoop, LoopResult
from .passivity import PassivityController, passivity_bound
from .shapes import Plane, Scene

MAX_SWEEP = 64
"""Most stiffnesses one sweep may try."""


@dataclass
class StiffnessSweep:
    """Stability of the wall at each stiffness, with and without the passivity controller.

    Attributes:
        stiffness: Stiffnesses tried [N/m], increasing.
        stable, stable_with_pc: Whether each rendered stably, without / with the controller.
        largest_stable, largest_stable_with_pc: The largest K below which every K tried is
            stable [N/m] (0 if the first is not).
        passivity_bound: Colgate's 2b/T for the device alone [N/m].
        runs: Per stiffness, the summary of each run (dicts: force mean, peak-to-peak,
            saturated ticks, contact lost, energy).
    """

    stiffness: np.ndarray
    stable: np.ndarray
    stable_with_pc: np.ndarray
    largest_stable: float
    largest_stable_with_pc: float
    passivity_bound: float
    runs: list = field(default_factory=list)

    def __str__(self) -> str:
        rows = "\n".join(
            f"  K = {k:9.1f} N/m: {'stable' if a else 'UNSTABLE':8}  with the controller: "
            f"{'stable' if b else 'UNSTABLE'}"
            for k, a, b in zip(self.stiffness, self.stable, self.stable_with_pc)
        )
        return (
            f"wall stiffness sweep:\n{rows}\nlargest stable K: {self.largest_stable:g} N/m without the "
            f"passivity controller, {self.largest_stable_with_pc:g} N/m with it; Colgate's bound for the "
            f"device alone 2b/T = {self.passivity_bound:.1f} N/m"
        )


def contact_summary(result: LoopResult, tail: float) -> dict:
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
    q0,
    stiffness: float,
    passivity: bool,
    gap: float = 0.005,
    push: float = 0.008,
    push_time: float = 0.3,
    duration: float = 1.5,
    rate: float = 1000.0,
    hand: UserHand | None = None,
    max_damping: float = 5.0,
    **device_options,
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


def stiffness_sweep(
    robot: Robot,
    q0,
    stiffnesses,
    tail: float = 0.3,
    progress=None,
    **options,
) -> StiffnessSweep:
    """The wall at each stiffness [N/m], without and with the passivity controller.

    Args:
        robot: The arm (with actuator data).
        q0: Start configuration [rad].
        stiffnesses: The stiffnesses to try (at most 64).
        tail: Seconds at the end of each run judged for stability.
        progress: Called with the fraction done (0..1).
        **options: For :func:`wall_run` (gap, push, duration, rate, hand, max_damping, and the
            :class:`SimulatedDevice`'s encoder_counts, velocity_cutoff, substep, ...).
    """
    q0 = as_vector(q0, robot.dof, "q0")
    ks = np.sort(as_vector(stiffnesses, None, "stiffnesses"))
    if not 1 <= len(ks) <= MAX_SWEEP:
        raise InputError(f"give between 1 and {MAX_SWEEP} stiffnesses, got {len(ks)}", field="stiffnesses")
    tail = as_positive(tail, "tail")
    runs: list = []
    flags: dict[bool, list] = {False: [], True: []}
    for k, K in enumerate(ks):
        row = {}
        for pc in (False, True):
            summary = contact_summary(wall_run(robot, q0, float(K), pc, **options), tail)
            row["with_pc" if pc else "without_pc"] = summary
            flags[pc].append(summary["stable"])
            if progress is not None:
                progress((2 * k + 1 + pc) / (2 * len(ks)))
        runs.append(row)

    def largest(stable: list[bool]) -> float:
        best = 0.0
        for K, ok in zip(ks, stable):
            if not ok:
                break
            best = float(K)
        return best

    rate = float(options.get("rate", 1000.0))
    bound = passivity_bound(robot, q0, [0.0, 0.0, 1.0], 1.0 / rate)
    return StiffnessSweep(
        ks,
        np.array(flags[False]),
        np.array(flags[True]),
        largest(flags[False]),
        largest(flags[True]),
        bound,
        runs,
    )
