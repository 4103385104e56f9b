"""Stability of the rendering: Colgate's passivity bound and a time-domain passivity controller.

**The bound** (Colgate & Schenkel 1997, "Passivity of a class of sampled-data systems"): a
virtual wall of stiffness K and damping B rendered every T seconds by a device of physical
damping b is passive when ``b > K T / 2 + |B|``, so ``K < 2 (b − |B|) / T``; b is the
device's damping felt at the tool along the wall's normal (:func:`tool_damping`).
The bound is sufficient, not necessary: the user's hand adds damping of its own.

**The passivity observer and controller** (Hannaford & Ryu 2002, "Time-domain passivity
control of haptic interfaces", IEEE Trans. Robotics and Automation 18(1)) watch the energy
that the virtual environment exchanges with the hand through the port (F, v): F the force
on the hand [N], v the tool's velocity [m/s]. The observer sums, each tick n,

    W(n) = W(n − 1) − F(n − 1) · v(n) T          (energy the environment has absorbed [J])

pairing the force held over the last period with the velocity measured over it (encoder
differences: ``v(n) T`` is the displacement during that period), which is the energy the
zero-order hold really exchanged; pairing F(n) with v(n) instead would book the hold's
energy leak (Colgate's ``K Δx² / 2`` per tick) as dissipation and never see it. A passive
environment keeps ``W ≥ 0``. When W < 0 the controller adds a damper on the hand's motion
for the coming period, ``F ← F − α v`` with ``α(n) = −W / (T ‖v(n)‖²)``, the damping that
dissipates the deficit if the motion goes on. α is never negative (the controller only ever
takes energy out) and is capped (``max_damping``). The energy is counted with the force
actually rendered (after the device's saturation, :meth:`PassivityController.record`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..robot import Robot
from ..validation import as_finite, as_positive, as_vector, unit_vector


def tool_damping(robot: Robot, q, normal) -> float:
    """Physical damping of the device felt at the tool along ``normal`` [N·s/m]:
    ``nᵀ J⁻ᵀ diag(b) J⁻¹ n`` with b the joints' viscous damping from the robot file."""
    q = as_vector(q, robot.dof, "q")
    n = as_vector(normal, 3, "normal")
    J = robot.jacobian(q)
    b = np.array([j.damping for j in robot.description.joints])
    Jinv = np.linalg.pinv(J)
    return float(n @ (Jinv.T @ np.diag(b) @ Jinv) @ n)


def passivity_bound(robot: Robot, q, normal, period: float = 1e-3, damping: float = 0.0) -> float:
    """Colgate's bound ``K < 2 (b − |B|) / T`` [N/m] for a wall of normal ``normal`` at ``q``,
    with b the device's own damping at the tool along it [N·s/m] and B the wall's damping."""
    period = as_positive(period, "period")
    n = unit_vector(as_vector(normal, 3, "normal"))
    if n is None:
        raise InputError("must not be zero", field="normal")
    b = tool_damping(robot, q, n)
    return 2 * (b - abs(as_finite(damping, "damping"))) / period


@dataclass
class PassivityController:
    """Time-domain passivity observer and controller on the haptic port (see the module docstring).

    Args:
        period: Servo period T [s].
        enabled: False: observe only (W is computed, no damping added).
        max_damping: Cap on α [N·s/m]; default 5, the Omni's maximum damping (CHAI3D,
            ``CPhantomDevices.cpp``): with velocities from encoder differences a larger damper
            mostly amplifies the quantisation noise. With the cap, W may stay negative for a
            while and is made up afterwards.

    Attributes:
        energy: W, the observed energy [J] (≥ 0 while the environment is passive).
        damping: α of the last tick [N·s/m].
        dissipated: Energy the controller meant to take out so far [J] (Σ α ‖v‖² T, ≥ 0).
    """

    period: float = 1e-3
    enabled: bool = True
    max_damping: float = 5.0
    energy: float = 0.0
    damping: float = 0.0
    dissipated: float = 0.0

    def __post_init__(self) -> None:
        self.period = as_positive(self.period, "period")
        self.max_damping = as_positive(self.max_damping, "max_damping")

    def reset(self) -> None:
        self.energy = self.damping = self.dissipated = 0.0
        self._last = np.zeros(3)

    def step(
        self, force: np.ndarray, velocity: np.ndarray, displacement: np.ndarray | None = None
    ) -> np.ndarray:
        """Observe the last period's energy, then the force to render [N]: ``force`` plus the
        controller's damper when W < 0.

        Args:
            force: The environment's force on the hand this tick [N].
            velocity: The tool's velocity [m/s] (the damper acts along it; it may be filtered).
            displacement: How far the measured tool point moved over the last period [m]
                (default ``velocity × T``): the observer's energy is exact with the raw
                displacement, whatever filter smooths the velocity.
        """
        last = getattr(self, "_last", None)
        if last is not None:
            moved = velocity * self.period if displacement is None else displacement
            self.energy -= float(last @ moved)
        self.damping = 0.0
        speed2 = float(velocity @ velocity)
        if not self.enabled or self.energy >= 0 or speed2 == 0.0:
            return force
        self.damping = min(-self.energy / (self.period * speed2), self.max_damping)
        self.dissipated += self.damping * speed2 * self.period
        return force - self.damping * velocity

    def record(self, rendered: np.ndarray) -> None:
        """The force actually rendered this tick [N], held over the coming period."""
        if not np.all(np.isfinite(rendered)):
            raise InputError("the rendered force is not finite", field="force")
        self._last = np.array(rendered, dtype=float)
