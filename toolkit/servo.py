"""The PHANTOM's force servo and a virtual wall, simulated at 1 kHz with Pinocchio's ABA.

Controller (sheet PHANTOM Q6), every servo period T (1 ms):

- desired force on the user's hand (the environment of the tool), from a virtual
  wall: ``F_d = (K δ − B v_n) n`` while penetrating (δ > 0), else 0;
- desired efforts ``τ_d = Jᵀ F_d + g(q)`` (gravity compensated), through
  :func:`toolkit.allocate_force`: beyond the effort limits, the nearest achievable
  force is rendered instead, and the period is counted as force-saturated;
- motor voltage ``u = k (τ_d − τ_measured)``, clipped to the supply voltage, with
  ``τ_measured = gear ratio × torque constant × current`` (robot file). This torque
  loop closes in the amplifier, continuously (an electrical time constant of a
  tenth of a millisecond would make it unstable if it were sampled at 1 kHz with
  a gain above 1); the servo updates τ_d once per period.

Plant, integrated with ``substeps`` steps per period: the arm (Pinocchio ABA, joint
viscous damping b from the robot file), the motors' electrical circuit
``L di/dt = u − R i − k_t N q̇`` under that loop (integrated exactly over each
substep, with or without voltage saturation), the current limit of each amplifier,
encoders quantised to ``encoder_counts`` per revolution, and the user's hand, a
spring–damper that pulls the tool towards a reference moving into the wall and
then holding still.

Colgate's passivity condition for a sampled wall, ``b > K T / 2 + |B|``, gives the
bound ``K < 2 (b − |B|) / T`` with b the device's physical damping felt at the tool
along the wall normal (:func:`tool_damping`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import cast

import numpy as np
import pinocchio as pin

from .errors import InputError
from .forces import allocate_force
from .materials import MAX_DAMPING, MAX_STIFFNESS
from .robot import Robot
from .validation import as_count, as_positive, as_vector, unit_vector

MIN_PERIOD = 1e-6
"""Shortest servo period accepted [s] (1 MHz)."""
MAX_PERIODS = 1_000_000
"""Most servo periods one simulation may ask for (1,000 s at 1 kHz)."""


def servo_periods(duration: float, period: float) -> int:
    """The number of servo periods in ``duration`` [s], checked against the bounds above."""
    if period < MIN_PERIOD:
        raise InputError(f"must be at least {MIN_PERIOD:g} s, got {period:g}", field="period")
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


def _check_spring(stiffness: float, damping: float, name: str) -> None:
    """A spring–damper's stiffness [N/m] and damping [N·s/m]: finite, ≥ 0 and within the
    haptic shapes' bounds (``MAX_STIFFNESS``, ``MAX_DAMPING`` of :mod:`toolkit.haptics.shapes`)."""
    k = as_positive(stiffness, f"{name}.stiffness", allow_zero=True)
    b = as_positive(damping, f"{name}.damping", allow_zero=True)
    for value, limit, what in ((k, MAX_STIFFNESS, "stiffness"), (b, MAX_DAMPING, "damping")):
        if value > limit:
            raise InputError(f"must be at most {limit:g}, got {value:g}", field=f"{name}.{what}")


@dataclass(frozen=True)
class VirtualWall:
    """A plane wall: ``point`` on it and outward ``normal`` [m, world]; stiffness K [N/m]
    and damping B [N·s/m] of the rendered spring–damper."""

    point: np.ndarray
    normal: np.ndarray
    stiffness: float
    damping: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", as_vector(self.point, 3, "wall.point"))
        object.__setattr__(self, "normal", as_vector(self.normal, 3, "wall.normal"))
        _check_spring(self.stiffness, self.damping, "wall")

    def force(self, p: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, float]:
        """Force the device must apply on the hand [N] and the penetration δ [m] at p, v."""
        depth = float(self.normal @ (self.point - p))
        if depth <= 0:
            return np.zeros(3), depth
        magnitude = self.stiffness * depth - self.damping * float(self.normal @ v)
        return max(magnitude, 0.0) * self.normal, depth


@dataclass(frozen=True)
class Hand:
    """The user's hand on the stylus: a spring K_h [N/m] and damper B_h [N·s/m] pulling the
    tool towards a reference that moves from the start by ``push`` [m, world] over
    ``push_time`` [s] and then stays. Values of the order of a relaxed grip (our choice)."""

    stiffness: float = 300.0
    damping: float = 3.0
    push: tuple[float, float, float] = (0.0, 0.0, -0.015)
    push_time: float = 0.5

    def __post_init__(self) -> None:
        _check_spring(self.stiffness, self.damping, "hand")
        as_vector(self.push, 3, "hand.push")
        as_positive(self.push_time, "hand.push_time")

    def reference(self, start: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        s = min(t / self.push_time, 1.0)
        push = np.asarray(self.push)
        return start + s * push, (push / self.push_time if s < 1.0 else np.zeros(3))


@dataclass(frozen=True)
class MotorModel:
    """Electrical model of the motors (the same for each joint): resistance [Ω], inductance [H],
    supply voltage [V]. Typical of a 24 V brushed DC motor of the RE25 class (our assumption)."""

    resistance: float = 2.0
    inductance: float = 0.24e-3
    supply_voltage: float = 24.0

    def __post_init__(self) -> None:
        for name in ("resistance", "inductance", "supply_voltage"):
            object.__setattr__(self, name, as_positive(getattr(self, name), name))


class ForceServo:
    """The sheet's force servo: ``u = k (τ_d − τ_measured)``, ``τ_d = Jᵀ F_d + g(q)``.

    Args:
        robot: The arm; every joint needs ``actuator`` data in its file.
        torque_loop_gain: Dimensionless loop gain G of the torque loop; the voltage gain of
            joint j is ``k_j = G R / (N_j k_t,j)`` [V/(N·m)].
        motor: The motors' electrical model.
        compensate_gravity: Add g(q) to τ_d.
    """

    def __init__(
        self,
        robot: Robot,
        torque_loop_gain: float = 20.0,
        motor: MotorModel | None = None,
        compensate_gravity: bool = True,
    ) -> None:
        joints = robot.description.joints
        missing = [j.name for j in joints if j.torque_constant is None]
        if missing:
            raise InputError(
                f"joints {missing} have no actuator data in {robot.description.source}", field="actuator"
            )
        self.robot = robot
        self.motor = motor or MotorModel()
        # an actuator block sets all three numbers (checked above through torque_constant)
        ratios = [cast(float, j.gear_ratio) * cast(float, j.torque_constant) for j in joints]
        self.torque_per_amp = np.array(ratios)  # N·m/A
        self.current_limit = np.array([j.current_limit for j in joints])
        self.gain = (
            as_positive(torque_loop_gain, "torque_loop_gain") * self.motor.resistance / self.torque_per_amp
        )
        self.compensate_gravity = compensate_gravity

    def desired_torques(self, q: np.ndarray, F_desired: np.ndarray) -> tuple[np.ndarray, bool, np.ndarray]:
        """τ_d = Jᵀ F_d (+ g(q)) [N·m] within the effort limits, whether F_d was saturated, and
        g(q) [N·m]."""
        result = allocate_force(self.robot, q, F_desired)
        tau = result.tau if self.compensate_gravity else result.tau - result.gravity
        return tau, result.saturated, result.gravity

    def voltage(self, tau_desired: np.ndarray, current: np.ndarray) -> np.ndarray:
        """Motor voltages ``u = k (τ_d − N k_t i)`` [V], clipped to the supply."""
        v = self.motor.supply_voltage
        return np.clip(self.gain * (tau_desired - self.torque_per_amp * current), -v, v)

    def current_step(
        self, tau_desired: np.ndarray, current: np.ndarray, speed: np.ndarray, h: float
    ) -> tuple[np.ndarray, bool]:
        """Currents after h [s] under the continuous loop, exactly; and whether u saturated.

        Unsaturated: ``L di/dt = k τ_d − (R + k N k_t) i − N k_t q̇``; where the voltage that
        this needs is beyond the supply, the saturated circuit ``L di/dt = ±V − R i − N k_t q̇``.
        """
        m, kn = self.motor, self.torque_per_amp
        back_emf = kn * speed
        r_loop = m.resistance + self.gain * kn
        i_ss = (self.gain * tau_desired - back_emf) / r_loop
        u_ss = self.gain * (tau_desired - kn * i_ss)
        saturated = np.abs(u_ss) > m.supply_voltage
        u_sat = np.sign(u_ss) * m.supply_voltage
        i_ss = np.where(saturated, (u_sat - back_emf) / m.resistance, i_ss)
        rate = np.where(saturated, m.resistance, r_loop) / m.inductance
        return i_ss + (current - i_ss) * np.exp(-rate * h), bool(saturated.any())


@dataclass
class WallSimulation:
    """Time series of a virtual-wall simulation, one row per servo period.

    Attributes:
        t: Time [s]. q: Joint values [rad]. p: Tool point [m].
        penetration: δ [m] (negative: not touching). force_desired: F_d [N].
        force_produced: Force the motors actually make at the tool [N], ``J⁻ᵀ (τ_m − g)``.
        voltage_saturated, current_limited, force_saturated: Periods where u, i or the
            desired force hit their limits.
        stable: The contact settled (no growing or sustained oscillation).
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
    wall: VirtualWall
    summary: dict = field(default_factory=dict)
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


def tool_damping(robot: Robot, q, normal) -> float:
    """Physical damping of the device felt at the tool along ``normal`` [N·s/m]:
    ``nᵀ J⁻ᵀ diag(b) J⁻¹ n`` with b the joints' viscous damping from the robot file."""
    q = as_vector(q, robot.dof, "q")
    n = as_vector(normal, 3, "normal")
    J = robot.jacobian(q)
    b = np.array([j.damping for j in robot.description.joints])
    Jinv = np.linalg.pinv(J)
    return float(n @ (Jinv.T @ np.diag(b) @ Jinv) @ n)


def passivity_bound(robot: Robot, q, wall: VirtualWall, period: float = 1e-3) -> float:
    """Colgate's bound on the wall stiffness, ``K < 2 (b − |B|) / T`` [N/m]."""
    return 2 * (tool_damping(robot, q, wall.normal) - abs(wall.damping)) / period


def simulate_wall(
    robot: Robot,
    wall: VirtualWall,
    q0,
    duration: float = 1.5,
    period: float = 1e-3,
    substeps: int = 10,
    hand: Hand | None = None,
    servo: ForceServo | None = None,
    encoder_counts: int | None = 15000,
    progress: Callable[[float], None] | None = None,
) -> WallSimulation:
    """Simulate the force servo rendering ``wall`` while the hand pushes into it.

    Args:
        robot: The arm (with actuator data).
        wall: The virtual wall.
        q0: Start configuration (at rest) [rad].
        duration: Simulated time [s].
        period: Servo period T [s] (1 ms: 1 kHz).
        substeps: Plant integration steps per period.
        hand: The user's hand model.
        servo: The controller (default :class:`ForceServo` with its defaults).
        encoder_counts: Counts per revolution of the joint encoders, or None for exact angles.
        progress: Called now and then with the fraction done (0..1).
    """
    q = as_vector(q0, robot.dof, "q0").copy()
    duration, period = as_positive(duration, "duration"), as_positive(period, "period")
    steps = servo_periods(duration, period)
    substeps = as_count(substeps, "substeps", minimum=1, maximum=1000)
    hand = hand or Hand()
    servo = servo or ForceServo(robot)
    resolution = _encoder_resolution(encoder_counts)
    plant = _Plant(robot, servo, hand, robot.position(q), period / substeps, substeps)
    model, data, fid, kt_n = plant.model, plant.data, plant.fid, servo.torque_per_amp
    v, i, q_meas_prev = np.zeros(robot.dof), np.zeros(robot.dof), q.copy()
    rows: dict[str, list] = {k: [] for k in _RECORDED}
    sat_u = sat_i = sat_f = 0
    for k in range(steps):
        if progress is not None and k % 100 == 0:
            progress(k / steps)
        t = k * period
        q_meas = q if resolution is None else np.round(q / resolution) * resolution
        v_meas = (q_meas - q_meas_prev) / period if k else np.zeros(robot.dof)
        q_meas_prev = q_meas
        p_meas, J_meas = _tool_kinematics(model, data, fid, q_meas)
        p_meas = p_meas.copy()
        F_d, depth = wall.force(p_meas, J_meas @ v_meas)
        tau_d, force_saturated, g = servo.desired_torques(q_meas, F_d)
        sat_f += force_saturated
        tick = _servo_view(servo, q_meas, J_meas, g, tau_d, i)
        q, v, i, limited, saturated = plant.period(q, v, i, tau_d, t)
        sat_i += limited
        sat_u += saturated
        F_produced = np.linalg.lstsq(J_meas.T, kt_n * i - g, rcond=None)[0]
        for key, value in (
            ("t", t),
            ("q", q.copy()),
            ("p", p_meas),
            ("depth", depth),
            ("Fd", F_d),
            ("Fp", F_produced),
            *tick.items(),
        ):
            rows[key].append(value)
        if not np.all(np.isfinite(q)) or np.max(np.abs(v)) > 1e3:
            break
    arrays = {k: np.array(v_) for k, v_ in rows.items()}
    return _summarise(arrays, wall, sat_u, sat_i, sat_f)


_RECORDED = ("t", "q", "p", "depth", "Fd", "Fp") + (
    "q_measured",
    "jacobian",
    "gravity",
    "tau_desired",
    "current",
    "tau_measured",
    "voltage",
)
"""The rows :func:`simulate_wall` records per servo period."""


def _encoder_resolution(encoder_counts: int | None) -> float | None:
    """One encoder count [rad], or None for exact angles."""
    if encoder_counts is None:
        return None
    return 2 * np.pi / as_count(encoder_counts, "encoder_counts", minimum=1, maximum=10**9)


def _servo_view(servo: ForceServo, q_meas, J_meas, g, tau_d, i) -> dict[str, np.ndarray]:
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


class _Plant:
    """The arm, its motors' current loop and the user's hand over one servo period: ``substeps``
    explicit Euler steps of ``h`` [s] of the forward dynamics (Pinocchio's ABA), the motor
    currents [A] driven by the servo's voltage law toward ``tau_d`` [N·m]."""

    def __init__(
        self, robot: Robot, servo: ForceServo, hand: Hand, start: np.ndarray, h: float, substeps: int
    ):
        self.model = robot.pinocchio()
        self.data = self.model.createData()
        self.fid = self.model.getFrameId("tool")
        self.damping = np.array([j.damping for j in robot.description.joints])
        self.servo, self.hand, self.start, self.h, self.substeps = servo, hand, start, h, substeps

    def period(self, q, v, i, tau_d, t: float):
        """One period from time ``t`` [s]: (q, v, i, whether a current was limited, whether the
        voltage saturated)."""
        servo, hand, h = self.servo, self.hand, self.h
        limited = saturated = False
        for sub in range(self.substeps):
            i, sat = servo.current_step(tau_d, i, v, h)
            saturated |= sat
            limited |= bool(np.any(np.abs(i) > servo.current_limit))
            i = np.clip(i, -servo.current_limit, servo.current_limit)
            p, J = _tool_kinematics(self.model, self.data, self.fid, q)
            p_ref, v_ref = hand.reference(self.start, t + sub * h)
            F_hand = hand.stiffness * (p_ref - p) + hand.damping * (v_ref - J @ v)
            tau = servo.torque_per_amp * i - self.damping * v + J.T @ F_hand
            v = v + h * pin.aba(self.model, self.data, q, v, tau)
            q = q + h * v
        return q, v, i, limited, saturated


def _tool_kinematics(model: pin.Model, data: pin.Data, fid: int, q: np.ndarray):
    """Tool point [m] and position Jacobian (world axes) at q, with one forward pass."""
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
    return data.oMf[fid].translation, J


def _summarise(a: dict, wall: VirtualWall, sat_u: int, sat_i: int, sat_f: int) -> WallSimulation:
    signals = {
        k: a[k]
        for k in ("q_measured", "jacobian", "gravity", "tau_desired", "current", "tau_measured", "voltage")
    }
    t, depth, Fd, Fp = a["t"], a["depth"], a["Fd"], a["Fp"]
    n = wall.normal
    fn_d, fn_p = Fd @ n, Fp @ n
    tail = t >= t[-1] - 0.3
    finite = bool(np.all(np.isfinite(a["q"])))
    swing = float(np.ptp(depth[tail])) if finite else np.inf
    mean_depth = float(np.mean(depth[tail])) if finite else np.inf
    # settled: in the last 0.3 s the penetration moves by less than a tenth of its mean, or 0.2 mm
    stable = finite and swing <= max(0.1 * abs(mean_depth), 2e-4)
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
        t, a["q"], a["p"], depth, Fd, Fp, sat_u, sat_i, sat_f, stable, wall, summary, signals
    )


@dataclass
class StiffnessSweep:
    """Largest stable wall stiffness found, against Colgate's bound and the device's nominal maximum."""

    stiffness: np.ndarray
    stable: np.ndarray
    largest_stable: float
    passivity_bound: float
    nominal_maximum: float
    tool_damping: float
    runs: list[WallSimulation]

    def __str__(self) -> str:
        rows = "\n".join(
            f"  K = {k:8.1f} N/m: {'stable' if s else 'UNSTABLE'}"
            f"{', force saturated' if r.force_saturated else ''}"
            for k, s, r in zip(self.stiffness, self.stable, self.runs)
        )
        return (
            f"wall stiffness sweep:\n{rows}\n"
            f"largest stable K: {self.largest_stable:.1f} N/m; passivity bound 2(b − |B|)/T = "
            f"{self.passivity_bound:.1f} N/m (b = {self.tool_damping:.4f} N·s/m at the tool); "
            f"nominal maximum {self.nominal_maximum:.0f} N/m"
        )


def sweep_wall_stiffness(
    robot: Robot,
    q0,
    stiffnesses,
    wall_point,
    wall_normal,
    damping: float = 0.0,
    nominal_maximum: float = 700.0,
    progress: Callable[[float], None] | None = None,
    **simulate_options,
) -> StiffnessSweep:
    """Simulate the wall at each stiffness [N/m] and report the largest stable one.

    ``progress``, if given, is called with the fraction of the sweep done (0..1).
    """
    q0 = as_vector(q0, robot.dof, "q0")
    ks = as_vector(stiffnesses, None, "stiffnesses")
    point = as_vector(wall_point, 3, "wall_point")
    normal = unit_vector(as_vector(wall_normal, 3, "wall_normal"))
    if normal is None:
        raise InputError("must not be zero", field="wall_normal")
    damping = as_positive(damping, "damping", allow_zero=True)
    nominal_maximum = as_positive(nominal_maximum, "nominal_maximum")

    def part(index: int) -> Callable[[float], None] | None:
        return None if progress is None else (lambda f: progress((index + f) / len(ks)))

    runs = [
        simulate_wall(
            robot, VirtualWall(point, normal, float(k), damping), q0, progress=part(i), **simulate_options
        )
        for i, k in enumerate(ks)
    ]
    stable = np.array([r.stable for r in runs])
    order = np.argsort(ks)
    largest = 0.0
    for k in order:  # the largest K below which every K tried is stable
        if not stable[k]:
            break
        largest = float(ks[k])
    wall = VirtualWall(point, normal, 0.0, damping)
    return StiffnessSweep(
        ks,
        stable,
        largest,
        passivity_bound(robot, q0, wall),
        nominal_maximum,
        tool_damping(robot, q0, normal),
        runs,
    )
