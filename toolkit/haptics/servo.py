"""The sheet's 1 kHz force servo rendering a virtual wall on the simulated device (PHANTOM Q6).

Each servo period T (1 ms) the servo reads the encoders of a :class:`SimulatedDevice`, takes
the tool point and its velocity from the measured angles (speeds by differences), and asks
for the wall's force on the user's hand, ``F_d = (K δ − B v_n) n`` while penetrating
(δ > 0), else 0 (:func:`wall_force`, the wall a :class:`~toolkit.haptics.Plane`); the law
of :class:`ForceServo` turns it into ``τ_d = Jᵀ F_d + g(q)`` for the amplifiers' torque
loop. The device integrates the arm (Pinocchio's ABA, joint viscous damping), the motors'
circuit, the current limits and the user's hand (:class:`UserHand`, here pushing into the
wall and then holding) over the period, in ``substeps`` steps.

Colgate's passivity condition for a sampled wall, ``b > K T / 2 + |B|``, gives the bound
``K < 2 (b − |B|) / T`` (:func:`toolkit.haptics.passivity_bound`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import DeviceError, InputError
from ..progress import Progress
from ..robot import Robot
from ..validation import as_count, as_positive, as_vector
from .device import MAX_SUBSTEP, SimulatedDevice, UserHand
from .motor import ForceServo
from .shapes import Plane

MIN_PERIOD = 1e-6
"""Shortest servo period accepted [s] (1 MHz)."""
MAX_PERIOD = 1.0
"""Longest servo period accepted [s]."""
MAX_PERIODS = 1_000_000
"""Most servo periods one simulation may ask for (1,000 s at 1 kHz)."""
DIVERGED_SPEED = 1e3
"""Joint speed [rad/s] beyond which a run is stopped as diverged."""
PUSHING_HAND = UserHand(
    mass=0.0, stiffness=300.0, damping=3.0, path=((0.0, 0.0, 0.0, 0.0), (0.5, 0.0, 0.0, -0.015))
)
"""The default hand of :func:`simulate_wall`: no mass, its reference 15 mm down in 0.5 s, then held."""


def servo_periods(duration: float, period: float) -> int:
    """The number of servo periods in ``duration`` [s], checked against the bounds above."""
    if period < MIN_PERIOD:
        raise InputError(f"must be at least {MIN_PERIOD:g} s, got {period:g}", field="period")
    if period > MAX_PERIOD:
        raise InputError(f"must be at most {MAX_PERIOD:g} s, got {period:g}", field="period")
    steps = round(duration / period)
    if steps < 1:
        raise InputError(
            f"must be at least one servo period ({period:g} s), got {duration:g}", field="duration"
        )
    if steps > MAX_PERIODS:
        raise InputError(
            f"asks for {steps:,} servo periods; at most {MAX_PERIODS:,} (shorten it or lengthen the period)",
            field="duration",
        )
    return int(steps)


def wall_force(wall: Plane, p: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, float]:
    """The wall's force on the hand [N] and the penetration δ [m] (< 0: not touching) at the
    tool point p [m] moving at v [m/s]: ``(K δ − B v_n) n`` while δ > 0, never pulling."""
    n = wall.normal
    depth = float(wall.offset - n @ p)
    if depth <= 0:
        return np.zeros(3), depth
    magnitude = wall.stiffness * depth - wall.damping * float(n @ v)
    return max(magnitude, 0.0) * n, depth


@dataclass
class WallSimulation:
    """Time series of a virtual-wall simulation, one row per servo period.

    Attributes:
        t: Time [s]. q: Joint values [rad]. p: Tool point [m].
        penetration: δ [m] (negative: not touching). force_desired: F_d [N].
        force_produced: Force the motors actually make at the tool [N], ``J⁻ᵀ (τ_m − g)``.
        voltage_saturated, current_limited, force_saturated: Periods where u, i or the
            desired force hit their limits.
        stable: The contact settled (no growing or sustained oscillation, no divergence).
        signals: What the servo read, computed and commanded at each tick (the start of
            each period), one row per tick: ``q_measured`` (encoder angles [rad]),
            ``jacobian`` (J at q_measured, (ticks, 3, dof) [m/rad]), ``gravity`` (g at
            q_measured [N·m]), ``tau_desired`` (τ_d [N·m]), ``current`` (motor currents i
            [A]), ``tau_measured`` (N k_t i, the torque measured through the current
            [N·m]) and ``voltage`` (the command u = k (τ_d − τ_measured), clipped to the
            supply [V]).
    """

    t: np.ndarray
    q: np.ndarray
    p: np.ndarray
    penetration: np.ndarray
    force_desired: np.ndarray
    force_produced: np.ndarray
    voltage_saturated: int
    current_limited: int
    force_saturated: int
    stable: bool
    wall: Plane
    summary: dict[str, float] = field(default_factory=dict)
    signals: dict[str, np.ndarray] = field(default_factory=dict)

    def __str__(self) -> str:
        s = self.summary
        return (
            f"wall K = {self.wall.stiffness:g} N/m, B = {self.wall.damping:g} N·s/m: "
            f"{'stable' if self.stable else 'UNSTABLE'}; "
            f"max penetration {s['max_penetration'] * 1e3:.2f} mm, "
            f"final force {s['final_force']:.3f} N (desired {s['final_force_desired']:.3f} N), "
            f"force error RMS {s['force_error_rms']:.3f} N; "
            f"saturated periods: force {self.force_saturated}, voltage {self.voltage_saturated}, "
            f"current {self.current_limited}"
        )


_SIGNALS = ("q_measured", "jacobian", "gravity", "tau_desired", "current", "tau_measured", "voltage")
"""The servo's own records per tick (:attr:`WallSimulation.signals`)."""


def simulate_wall(
    robot: Robot,
    wall: Plane,
    q0: Any,
    *,
    duration: float = 1.5,
    period: float = 1e-3,
    substeps: int = 10,
    hand: UserHand | None = None,
    servo: ForceServo | None = None,
    encoder_counts: int | None = 15000,
    progress: Progress | None = None,
) -> WallSimulation:
    """Simulate the force servo rendering ``wall`` while the hand pushes into it.

    Args:
        robot: The arm (with actuator data).
        wall: The virtual wall: a :class:`~toolkit.haptics.Plane` (its stiffness K [N/m] and
            damping B [N·s/m]; no friction).
        q0: Start configuration (at rest) [rad].
        duration: Simulated time [s].
        period: Servo period T [s] (1 ms: 1 kHz).
        substeps: Plant integration steps per period.
        hand: The user's hand (default :data:`PUSHING_HAND`); its mass rides on the tool.
        servo: The controller (default :class:`ForceServo` with its defaults).
        encoder_counts: Counts per revolution of the joint encoders, or None for exact angles.
        progress: Called now and then with (servo periods done, servo periods).
    """
    _check_wall(wall)
    duration, period = as_positive(duration, "duration"), as_positive(period, "period")
    steps = servo_periods(duration, period)
    h = period / as_count(substeps, "substeps", minimum=1, maximum=1000)
    if h > MAX_SUBSTEP:
        raise InputError(f"period / substeps must be at most {MAX_SUBSTEP:g} s, got {h:g}", field="substeps")
    servo = ForceServo(robot) if servo is None else servo
    if not isinstance(servo, ForceServo):
        raise InputError(f"expected a ForceServo, got {servo!r}", field="servo")
    hand = PUSHING_HAND if hand is None else hand
    device = SimulatedDevice(
        robot,
        as_vector(q0, robot.dof, "q0"),
        hand=hand,
        encoder_counts=encoder_counts,
        substep=h,
        torque_loop_gain=servo.torque_loop_gain,
        motor=servo.motor,
    )
    rows: dict[str, list[Any]] = {k: [] for k in ("t", "q", "p", "depth", "Fd", "Fp", *_SIGNALS)}
    counts = {"u": 0, "i": 0, "f": 0}
    diverged = False
    for k in range(steps):
        if progress is not None and k % 100 == 0:
            progress(k, steps)
        if not _period(device, servo, wall, k * period, period, rows, counts):
            diverged = True
            break
    if progress is not None:
        progress(steps, steps)
    arrays = {k: np.array(v_) for k, v_ in rows.items()}
    return _summarise(arrays, wall, counts, diverged)


def _check_wall(wall: Plane) -> None:
    """The servo renders a plane's spring and damper, not its friction."""
    if not isinstance(wall, Plane):
        raise InputError(f"expected a toolkit.haptics.Plane, got {wall!r}", field="wall")
    if wall.friction != 0:
        raise InputError(
            f"the servo's wall renders no friction, got {wall.friction:g}", field="wall.friction"
        )


def _period(
    device: SimulatedDevice,
    servo: ForceServo,
    wall: Plane,
    t: float,
    period: float,
    rows: dict[str, list[Any]],
    counts: dict[str, int],
) -> bool:
    """One servo period from time ``t`` [s], recorded in ``rows``; False once the run diverged."""
    q_meas, v_meas = device.read()
    p_meas, J_meas = device.tool_kinematics(q_meas)
    F_d, depth = wall_force(wall, p_meas, J_meas @ v_meas)
    tau_d, force_saturated, g = servo.desired_torques(q_meas, F_d)
    tick = _servo_view(servo, q_meas, J_meas, g, tau_d, device.current)
    before = (device.voltage_saturated, device.current_limited)
    device.command(tau_d)
    try:
        device.advance(period)
        q_after, F_produced = device.q.copy(), _produced(servo, device.current, J_meas, g)
    except DeviceError:  # diverged within the period: recorded as not finite, the run ends
        q_after, F_produced = np.full(device.robot.dof, np.nan), np.full(3, np.nan)
    counts["u"] += device.voltage_saturated > before[0]
    counts["i"] += device.current_limited > before[1]
    counts["f"] += force_saturated
    for key, value in (("t", t), ("q", q_after), ("p", p_meas), ("depth", depth), ("Fd", F_d)):
        rows[key].append(value)
    rows["Fp"].append(F_produced)
    for key, value in tick.items():
        rows[key].append(value)
    return bool(np.max(np.abs(device.v)) <= DIVERGED_SPEED) and bool(np.all(np.isfinite(q_after)))


def _produced(servo: ForceServo, current: np.ndarray, J: np.ndarray, g: np.ndarray) -> np.ndarray:
    """The force the motors make at the tool [N]: ``J⁻ᵀ (N k_t i − g)`` (least squares)."""
    F: np.ndarray = np.linalg.lstsq(J.T, servo.torque_per_amp * current - g, rcond=None)[0]
    return F


def _servo_view(
    servo: ForceServo, q_meas: np.ndarray, J_meas: np.ndarray, g: np.ndarray, tau_d: np.ndarray, i: np.ndarray
) -> dict[str, np.ndarray]:
    """What the servo sees at a tick, recorded (copies; the physics does not use them)."""
    return {
        "q_measured": q_meas.copy(),
        "jacobian": J_meas.copy(),
        "gravity": g.copy(),
        "tau_desired": tau_d.copy(),
        "current": i.copy(),
        "tau_measured": servo.torque_per_amp * i,
        "voltage": servo.voltage(tau_d, i),
    }


def _summarise(
    a: dict[str, np.ndarray], wall: Plane, counts: dict[str, int], diverged: bool
) -> WallSimulation:
    """The run's summary; stable when, over the last 0.3 s, the penetration moved by less than a
    tenth of its mean, or 0.2 mm, and the run did not diverge."""
    signals = {k: a[k] for k in _SIGNALS}
    t, depth, Fd, Fp = a["t"], a["depth"], a["Fd"], a["Fp"]
    n = wall.normal
    fn_d, fn_p = Fd @ n, Fp @ n
    tail = t >= t[-1] - 0.3
    finite = bool(np.all(np.isfinite(a["q"])))
    swing = float(np.ptp(depth[tail])) if finite else np.inf
    mean_depth = float(np.mean(depth[tail])) if finite else np.inf
    stable = finite and not diverged and swing <= max(0.1 * abs(mean_depth), 2e-4)
    contact = depth > 0
    err = (fn_d - fn_p)[contact] if contact.any() else np.zeros(1)
    summary = {
        "max_penetration": float(np.max(depth)),
        "final_penetration": float(depth[-1]),
        "final_force": float(fn_p[-1]),
        "final_force_desired": float(fn_d[-1]),
        "force_error_rms": float(np.sqrt(np.mean(err**2))),
        "penetration_swing_last_0.3s": swing,
    }
    return WallSimulation(
        t,
        a["q"],
        a["p"],
        depth,
        Fd,
        Fp,
        counts["u"],
        counts["i"],
        counts["f"],
        stable,
        wall,
        summary,
        signals,
    )


@dataclass(frozen=True)
class ServoTrial:
    """The servo's wall for :func:`toolkit.haptics.stiffness_sweep`: ``wall`` at each swept
    stiffness, simulated by :func:`simulate_wall` with ``options`` (duration, period,
    substeps, hand, servo, encoder_counts); no passivity controller."""

    wall: Plane
    options: dict[str, Any] = field(default_factory=dict)
    conditions: tuple[bool, ...] = (False,)

    def __post_init__(self) -> None:
        _check_wall(self.wall)

    @property
    def normal(self) -> np.ndarray:
        return self.wall.normal

    @property
    def damping(self) -> float:
        return float(self.wall.damping)

    @property
    def period(self) -> float:
        return float(self.options.get("period", 1e-3))

    def __call__(self, robot: Robot, q0: np.ndarray, stiffness: float, passivity: bool) -> tuple[bool, Any]:
        w = self.wall
        wall = Plane(w.normal, w.offset, stiffness, w.damping, w.friction, w.name)
        sim = simulate_wall(robot, wall, q0, **self.options)
        return sim.stable, sim
