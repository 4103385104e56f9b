"""The runner of the 1 kHz force servo against a virtual wall."""

from __future__ import annotations

import math

import numpy as np

from ...errors import InputError, ProblemFileError
from ...haptics import (
    ForceServo,
    Plane,
    ServoTrial,
    UserHand,
    passivity_bound,
    simulate_wall,
    stiffness_sweep,
)
from ...haptics.device import MAX_SUBSTEP
from ...progress import part
from .context import Context, Outcome


def run_force_servo(c: Context) -> Outcome:
    """The 1 kHz wall (:func:`toolkit.haptics.simulate_wall`), its summary, and its signals.

    Variables for the checks, one row per servo tick (the servo's own records):
    ``t`` [s], ``penetration`` [m], ``F_desired`` [N], ``q_measured`` and the joint names
    (its columns) [rad], ``J`` [m/rad], ``gravity`` [N·m], ``tau_desired`` [N·m],
    ``current`` [A], ``tau_measured`` [N·m], ``voltage`` [V]; constants: ``gear_ratio``
    and ``torque_constant`` [N·m/A] (per joint, from the robot file), ``resistance`` [Ω]
    and ``supply_voltage`` [V] (the motor model), ``torque_loop_gain`` (options),
    ``wall_stiffness`` [N/m], ``wall_damping`` [N·s/m], ``hand_stiffness`` [N/m],
    ``hand_damping`` [N·s/m] (inputs). Expressions over them may use ``transpose(A)`` and
    ``matvec(A, x)`` (per tick), ``max``, ``min`` and ``norm``.
    """
    r, i, o = c.robot, c.inputs, c.options
    q0 = c.q(i.q0, "inputs.q0")
    wall, point, hand = _wall_and_hand(c, r.position(q0))
    duration = c.scalar(i.duration, "inputs.duration")
    servo = ForceServo(r, torque_loop_gain=o.torque_loop_gain)
    substeps = max(10, math.ceil(o.period / MAX_SUBSTEP))  # at most MAX_SUBSTEP a step
    kwargs = dict(
        duration=duration,
        period=o.period,
        substeps=substeps,
        hand=hand,
        servo=servo,
        encoder_counts=o.encoder_counts,
    )
    parts = 2 if o.sweep is not None else 1
    sim = simulate_wall(r, wall, q0, progress=part(c.progress, 0, parts), **kwargs)
    n = wall.normal
    ticks = len(sim.t)
    results = {
        "stable": sim.stable,
        **sim.summary,
        "passivity_bound": passivity_bound(r, q0, n, o.period, wall.damping),
        "force_saturated_periods": sim.force_saturated,
        "voltage_saturated_periods": sim.voltage_saturated,
        "current_limited_periods": sim.current_limited,
        "ticks": ticks,
        "servo_rate": (ticks - 1) / (sim.t[-1] - sim.t[0]) if ticks > 1 else 0.0,
    }
    series = {
        "t": sim.t,
        "q": sim.q,
        "penetration": sim.penetration,
        "force_desired": sim.force_desired @ n,
        "force_produced": sim.force_produced @ n,
        "wall_point": point,
        "wall_normal": n,
        "force_vectors": np.array([sim.force_desired[-1], sim.force_produced[-1]]),
    }
    units = dict(SERVO_UNITS)
    if o.sweep is not None:
        _sweep(c, q0, ServoTrial(wall, kwargs), results, units, series)
    return Outcome(results, units, series, _servo_variables(c, sim, servo, wall, hand))


SERVO_UNITS = {
    "max_penetration": "m",
    "final_penetration": "m",
    "final_force": "N",
    "final_force_desired": "N",
    "force_error_rms": "N",
    "penetration_swing_last_0.3s": "m",
    "passivity_bound": "N/m",
    "servo_rate": "Hz",
}
"""Units of the servo's summary results."""

SWEEP_UNITS = {
    "sweep_stiffness": "N/m",
    "largest_stable_stiffness": "N/m",
    "nominal_maximum": "N/m",
    "tool_damping": "N·s/m",
}
"""Units of the stiffness sweep's results."""


def _field_error(c: Context, exc: InputError, field: str) -> ProblemFileError:
    """A spring's bad number as the problem file's error, naming its field."""
    return ProblemFileError(exc.message, file=c.file, field=field, value=exc.value)


def _wall_and_hand(c: Context, tool: np.ndarray) -> tuple[Plane, np.ndarray, UserHand]:
    """The file's wall (through the start tool point ``tool`` [m] plus its offset, that point
    [m] too) and hand (no mass, its reference pushed by ``push`` over ``push_time``); each
    stiffness of ``options.sweep`` is checked as a wall's too."""
    w, h, sweep = c.inputs.wall, c.inputs.hand, c.options.sweep
    normal = c.unit(w.normal, "inputs.wall.normal")
    point = tool + c.vector(w.offset, 3, "inputs.wall.offset")
    damping = c.scalar(w.damping, "inputs.wall.damping")
    try:
        wall = Plane(
            normal,
            float(normal @ point),
            c.scalar(w.stiffness, "inputs.wall.stiffness"),
            damping,
            name="wall",
        )
    except InputError as exc:
        raise _field_error(c, exc, f"inputs.wall.{exc.field}") from None
    push_time = c.scalar(h.push_time, "inputs.hand.push_time")
    dx, dy, dz = (float(x) for x in c.vector(h.push, 3, "inputs.hand.push"))
    try:
        hand = UserHand(
            0.0,
            c.scalar(h.stiffness, "inputs.hand.stiffness"),
            c.scalar(h.damping, "inputs.hand.damping"),
            ((0.0, 0.0, 0.0, 0.0), (push_time, dx, dy, dz)),
        )
    except InputError as exc:
        where = "push_time" if exc.field == "hand.path" else str(exc.field).removeprefix("hand.")
        raise _field_error(c, exc, f"inputs.hand.{where}") from None
    for k, stiffness in enumerate([] if sweep is None else sweep):
        try:
            Plane(normal, wall.offset, c.scalar(stiffness, f"options.sweep[{k}]"), damping)
        except InputError as exc:
            raise _field_error(c, exc, f"options.sweep[{k}]") from None
    return wall, point, hand


def _servo_variables(c: Context, sim, servo: ForceServo, wall: Plane, hand: UserHand) -> dict:
    """The names a check may use: the servo's signals (a row per tick) and its constants."""
    joints, sig = c.robot.description.joints, sim.signals
    named = {
        "t": sim.t,
        "penetration": sim.penetration,
        "F_desired": sim.force_desired,
        "q_measured": sig["q_measured"],
        "J": sig["jacobian"],
        "gravity": sig["gravity"],
        "tau_desired": sig["tau_desired"],
        "current": sig["current"],
        "tau_measured": sig["tau_measured"],
        "voltage": sig["voltage"],
        "gear_ratio": np.array([j.gear_ratio for j in joints]),
        "torque_constant": np.array([j.torque_constant for j in joints]),
        "resistance": servo.motor.resistance,
        "supply_voltage": servo.motor.supply_voltage,
        "torque_loop_gain": c.options.torque_loop_gain,
        "wall_stiffness": wall.stiffness,
        "wall_damping": wall.damping,
        "hand_stiffness": hand.stiffness,
        "hand_damping": hand.damping,
    }
    return {
        **c.joint_variables(sig["q_measured"]),
        **c.bind(list(named), list(named.values()), "the servo's signal names"),
    }


def _sweep(c: Context, q0, trial: ServoTrial, results: dict, units: dict, series: dict) -> None:
    """``options.sweep``: the same run at each wall stiffness, its results added in place."""
    o = c.options
    ks = c.vector(o.sweep, None, "options.sweep")
    sweep = stiffness_sweep(c.robot, q0, ks, trial, progress=part(c.progress, 1, 2))
    results.update(
        {
            "sweep_stiffness": sweep.stiffness,
            "sweep_stable": sweep.stable,
            "largest_stable_stiffness": sweep.largest_stable,
            "nominal_maximum": o.nominal_maximum,
            "tool_damping": sweep.tool_damping,
        }
    )
    units.update(SWEEP_UNITS)
    series["sweep_stiffness"], series["sweep_stable"] = sweep.stiffness, sweep.stable
