"""The sheet's force-servo law and the motors' torque loop it drives (PHANTOM Q6).

Every servo period the law computes the desired efforts ``τ_d = Jᵀ F_d + g(q)`` (gravity
compensated), through :func:`toolkit.allocate_force`: beyond the effort limits, the nearest
achievable force is rendered instead, and the period is counted as force-saturated. The
amplifier turns them into the motor voltage ``u = k (τ_d − τ_measured)``, clipped to the
supply voltage, with ``τ_measured = gear ratio × torque constant × current`` (robot file).
This torque loop closes in the amplifier, continuously (an electrical time constant of a
tenth of a millisecond would make it unstable if it were sampled at 1 kHz with a gain above
1); the servo updates τ_d once per period. The motors' circuit is
``L di/dt = u − R i − k_t N q̇``, integrated exactly over a step
(:meth:`ForceServo.current_step`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np

from ..errors import InputError
from ..forces import allocate_force
from ..robot import Robot
from ..validation import as_positive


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
        self.torque_loop_gain = as_positive(torque_loop_gain, "torque_loop_gain")
        self.gain = self.torque_loop_gain * self.motor.resistance / self.torque_per_amp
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
        u: np.ndarray = np.clip(self.gain * (tau_desired - self.torque_per_amp * current), -v, v)
        return u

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
