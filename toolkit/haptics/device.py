"""Haptic devices: the interface a driver implements, a simulated PHANTOM, and an OpenHaptics stub.

A :class:`Device` is what the servo loop talks to: ``read() → q, dq`` (joint values [rad]
and speeds [rad/s] as the device measures them), ``command(tau)`` (joint torques [N·m],
held until the next command) and ``advance(dt)`` (let dt [s] of the device's time pass: a
simulation integrates its model, a real device has nothing to do, its time is the wall
clock). ``robot`` is the arm's model, for the Jacobian and gravity.

:class:`SimulatedDevice` is the PHANTOM (or any arm of a robot file with ``actuator`` data)
and its user:

- the arm: Pinocchio's ABA (``pinocchio.aba``) with the joints' viscous damping b from the
  robot file, integrated with semi-implicit Euler steps of at most ``substep`` [s];
- the motors and amplifiers: the sheet's torque loop (:class:`toolkit.haptics.ForceServo`:
  ``u = k (τ_d − N k_t i)`` with the supply voltage's saturation, the motors' circuit
  ``L di/dt = u − R i − N k_t q̇`` integrated exactly), each amplifier's current limit
  (the torque constants k_t, gear ratios N and current limits of the robot file); at rest
  the motors make ``G/(1+G)`` of the command (G the loop gain, 20 by default: 95 %);
- the encoders: ``encoder_counts`` per revolution (15,000 on the Omni: docs/explanation/sources.md), angles
  rounded to the count; speeds by differences of successive readings over the period,
  optionally low-passed (first order, ``velocity_cutoff`` [Hz]);
- the user's hand (:class:`UserHand`): a mass carried with the stylus and a spring–damper
  pulling it towards a reference path; the hand's weight is carried by the user's arm.
"""

from __future__ import annotations

import bisect
import math
import threading
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import casadi as ca
import numpy as np
import pinocchio as pin

from .. import cache
from ..cache import CompiledFunction, compile_function
from ..errors import DeviceError, InputError
from ..fast import BufferedFunction
from ..robot import Robot
from ..validation import as_count, as_positive, as_vector
from .motor import ForceServo, MotorModel

MAX_SUBSTEP = 1e-3
"""Longest integration step accepted [s]."""
MAX_ADVANCE = 1.0
"""Longest single ``advance`` [s] (a servo period is a millisecond)."""
MAX_WAYPOINTS = 10_000
"""Most waypoints a hand path may have."""


@runtime_checkable
class Device(Protocol):
    """What a haptic device driver provides to :class:`toolkit.haptics.HapticLoop`."""

    robot: Robot

    def read(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint values q [rad] and speeds dq [rad/s], as measured now."""
        ...

    def command(self, tau: np.ndarray) -> None:
        """Joint torques to apply [N·m], held until the next command."""
        ...

    def advance(self, dt: float) -> None:
        """Let ``dt`` [s] of the device's time pass (a no-op on a real device)."""
        ...

    def close(self) -> None:
        """Stop applying torques and release the device."""
        ...


@dataclass(frozen=True)
class UserHand:
    """The user's hand on the stylus: a mass-spring-damper (Hogan's impedance model of a limb,
    as in Colgate & Schenkel 1997's analysis of haptic passivity).

    The hand's ``mass`` [kg] moves with the tool point; a spring ``stiffness`` [N/m] and a
    damper ``damping`` [N·s/m] pull it towards a reference that follows ``path``: waypoints
    ``(t [s], dx, dy, dz [m])`` relative to where the tool starts, linear in between and held
    after the last (default: hold still). Values of the order of a relaxed grip (our choice).
    A hand pushing by ``push`` [m] over ``T`` [s] and then holding is
    ``path=((0, 0, 0, 0), (T, *push))``.
    """

    mass: float = 0.1
    stiffness: float = 300.0
    damping: float = 3.0
    path: tuple[tuple[float, float, float, float], ...] = ((0.0, 0.0, 0.0, 0.0),)
    _times: list = field(init=False, repr=False, compare=False)
    _offsets: list = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        as_positive(self.mass, "hand.mass", allow_zero=True)
        as_positive(self.stiffness, "hand.stiffness", allow_zero=True)
        as_positive(self.damping, "hand.damping", allow_zero=True)
        P = np.asarray(self.path, dtype=float)
        if P.ndim != 2 or P.shape[1] != 4 or len(P) == 0 or not np.all(np.isfinite(P)):
            raise InputError("expected waypoints (t, dx, dy, dz), finite", field="hand.path")
        if len(P) > MAX_WAYPOINTS:
            raise InputError(f"at most {MAX_WAYPOINTS:,} waypoints, got {len(P):,}", field="hand.path")
        if P[0, 0] < 0 or np.any(np.diff(P[:, 0]) <= 0):
            raise InputError("waypoint times must start at ≥ 0 and increase", field="hand.path")
        object.__setattr__(self, "_times", P[:, 0].tolist())  # plain floats: read every advance
        object.__setattr__(self, "_offsets", [tuple(row) for row in P[:, 1:].tolist()])

    def reference(self, start: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The reference position [m] and velocity [m/s] at time t [s]."""
        position, velocity = self.reference_values(np.asarray(start, dtype=float).tolist(), t)
        return np.array(position), np.array(velocity)

    def reference_values(self, start: list[float], t: float) -> tuple[list[float], list[float]]:
        """:meth:`reference` in plain floats (the simulation's hot path): ``start`` [m] as 3
        floats, the position [m] and velocity [m/s] as lists."""
        times, offsets = self._times, self._offsets
        if t <= times[0]:
            return [a + b for a, b in zip(start, offsets[0])], [0.0, 0.0, 0.0]
        if t >= times[-1]:
            return [a + b for a, b in zip(start, offsets[-1])], [0.0, 0.0, 0.0]
        k = bisect.bisect_right(times, t) - 1
        span = times[k + 1] - times[k]
        s = (t - times[k]) / span
        o0, o1 = offsets[k], offsets[k + 1]
        position = [a + b + s * (c - b) for a, b, c in zip(start, o0, o1)]
        return position, [(c - b) / span for b, c in zip(o0, o1)]


def _substep_function(robot: Robot) -> CompiledFunction:
    """One substep's currents and joint torques, compiled (built once per robot).

    Inputs: q, v (dof), i (the currents [A]), tau_d (the command [N·m]), pull (the hand's
    ``k_h p_ref + b_h v_ref + weight`` [N]), hand (k_h [N/m], b_h [N·s/m]), motor (per joint:
    N k_t, voltage gain k, r_loop = R + k N k_t, then R, V), limit (current limits [A]),
    decay (per joint: exp(−r_loop h / L), then exp(−R h / L)), b (joint damping).
    Outputs: i after the substep, τ on the arm, flags (voltage saturated, current limited).
    The same operations, in the same order, as :meth:`toolkit.haptics.ForceServo.current_step`
    and the spring–damper of :class:`UserHand`.
    """
    n = robot.dof
    q, v, i, tau_d = (ca.SX.sym(name, n) for name in ("q", "v", "i", "tau_d"))
    pull, hand = ca.SX.sym("pull", 3), ca.SX.sym("hand", 2)
    motor, limit, decay, b = (
        ca.SX.sym("motor", 3 * n + 2),
        ca.SX.sym("limit", n),
        ca.SX.sym("decay", 2 * n),
        ca.SX.sym("b", n),
    )
    kn, gain, r_loop = motor[:n], motor[n : 2 * n], motor[2 * n : 3 * n]
    resistance, supply = motor[3 * n], motor[3 * n + 1]
    back_emf = kn * v
    i_ss = (gain * tau_d - back_emf) / r_loop
    u_ss = gain * (tau_d - kn * i_ss)
    saturated = ca.fabs(u_ss) > supply
    i_ss = ca.if_else(saturated, (ca.sign(u_ss) * supply - back_emf) / resistance, i_ss)
    i_new = i_ss + (i - i_ss) * ca.if_else(saturated, decay[n:], decay[:n])
    limited = ca.fabs(i_new) - limit > 0
    i_new = ca.fmin(ca.fmax(i_new, -limit), limit)
    p, J = robot.casadi.kinematics(q)
    tau = kn * i_new - b * v
    tau = tau + J.T @ (pull - hand[0] * p - hand[1] * (J @ v))
    flags = ca.vertcat(ca.mmax(saturated), ca.mmax(limited))
    f = ca.Function(
        "device_substep",
        [q, v, i, tau_d, pull, hand, motor, limit, decay, b],
        [i_new, ca.densify(tau), flags],
        ["q", "v", "i", "tau_d", "pull", "hand", "motor", "limit", "decay", "b"],
        ["i_next", "tau", "flags"],
    )
    return compile_function(f)


class SimulatedDevice:
    """A simulated haptic arm and its user (see the module docstring); implements :class:`Device`.

    Args:
        robot: The arm; every joint needs ``actuator`` data in its file.
        q0: Start configuration [rad] (at rest); default the middle of the limits.
        hand: The user's hand (default :class:`UserHand`); None leaves the stylus free.
        encoder_counts: Counts per revolution, or None for exact angles.
        velocity_cutoff: Cut-off of the first-order filter on the speeds [Hz], or None for
            plain differences.
        substep: Longest integration step [s].
        torque_loop_gain, motor: The amplifiers' torque loop (:class:`toolkit.haptics.ForceServo`).
        gravity: Simulate gravity (the loop compensates it).

    Not shared by threads: a device belongs to one servo loop. ``read`` and ``command`` may
    be called from other threads (the loop's watchdog commands zero from its own), but two
    threads calling :meth:`advance` at once get a ``DeviceError``, not a mixed simulation.
    """

    def __init__(
        self,
        robot: Robot,
        q0=None,
        hand: UserHand | None = UserHand(),
        encoder_counts: int | None = 15000,
        velocity_cutoff: float | None = None,
        substep: float = 2.5e-4,
        torque_loop_gain: float = 20.0,
        motor: MotorModel | None = None,
        gravity: bool = True,
    ) -> None:
        self.robot = robot
        self.servo = ForceServo(robot, torque_loop_gain=torque_loop_gain, motor=motor)
        self.hand = hand
        if hand is not None and not isinstance(hand, UserHand):
            raise InputError(f"expected a UserHand or None, got {hand!r}", field="hand")
        self.counts = None
        if encoder_counts is not None:
            self.counts = as_count(encoder_counts, "encoder_counts", minimum=1, maximum=10**9)
        self.cutoff = None if velocity_cutoff is None else as_positive(velocity_cutoff, "velocity_cutoff")
        self.substep = as_positive(substep, "substep")
        if self.substep > MAX_SUBSTEP:
            raise InputError(f"must be at most {MAX_SUBSTEP:g} s, got {substep:g}", field="substep")
        self.model = robot.pinocchio()
        if not gravity:
            self.model.gravity.linear[:] = 0.0
        self.tool = self.model.getFrameId("tool")
        self.hand_mass = 0.0 if hand is None else float(hand.mass)
        if self.hand_mass > 0:  # the hand's mass rides on the tool point
            frame = self.model.frames[self.tool]
            joint = frame.parentJoint
            self.model.inertias[joint] = self.model.inertias[joint] + pin.Inertia(
                self.hand_mass, frame.placement.translation.copy(), np.zeros((3, 3))
            )
        self.data = self.model.createData()
        self._circuit: tuple[float, int, float] | None = None
        self.b = np.array([j.damping for j in robot.description.joints])
        self.weight = -self.hand_mass * np.asarray(self.model.gravity.linear)  # carried by the user
        self._weight = self.weight.tolist()
        self._substep = self._substep_buffers()
        self._epoch = cache.epoch()
        self._advancing = threading.Lock()  # held by the one thread integrating
        self.reset(q0)

    def _substep_buffers(self) -> BufferedFunction:
        """The compiled substep (:func:`_substep_function`) with this device's constants set."""
        robot, s, hand = self.robot, self.servo, self.hand
        f = BufferedFunction(robot.memo.get(("haptics_device_substep",), lambda: _substep_function(robot)))
        r_loop = s.motor.resistance + s.gain * s.torque_per_amp
        function: Any = f.function  # a CasADi Function, compiled or not: both have names
        self._in = dict(zip(function.name_in(), f.flat_inputs))
        self._out = dict(zip(function.name_out(), f.flat_outputs))
        self._in["pull"][:] = 0.0
        self._in["hand"][:] = (0.0, 0.0) if hand is None else (hand.stiffness, hand.damping)
        self._in["motor"][:] = np.concatenate(
            [s.torque_per_amp, s.gain, r_loop, [s.motor.resistance, s.motor.supply_voltage]]
        )
        self._in["limit"][:], self._in["b"][:] = s.current_limit, self.b
        return f

    # -- state ---------------------------------------------------------------------------
    def reset(self, q0=None) -> None:
        """At rest at ``q0`` (default the middle of the limits), time 0, no current, no command."""
        r = self.robot
        q = (r.lower + r.upper) / 2 if q0 is None else as_vector(q0, r.dof, "q0").copy()
        self.q = q.astype(float)
        self.v = np.zeros(r.dof)
        self.current = np.zeros(r.dof)
        self.tau_command = np.zeros(r.dof)
        self.t = 0.0
        self.start = self.tool_position()
        self._start = self.start.tolist()
        self.q_measured = self._quantise(self.q)
        self.dq_measured = np.zeros(r.dof)
        self.voltage_saturated = self.current_limited = 0

    def _quantise(self, q: np.ndarray) -> np.ndarray:
        return np.array(self._quantised(q.tolist()))

    def _quantised(self, q: list[float]) -> list[float]:
        """Angles [rad] rounded to the encoder's count (half to even, as ``np.round``)."""
        if self.counts is None:
            return q
        resolution = 2 * math.pi / self.counts
        return [round(x / resolution) * resolution for x in q]

    def tool_kinematics(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The tool point [m, world] and its position Jacobian (world axes) [m/rad] at ``q``,
        from the device's Pinocchio model (one forward pass)."""
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        J = pin.getFrameJacobian(model, data, self.tool, pin.LOCAL_WORLD_ALIGNED)[:3]
        return data.oMf[self.tool].translation.copy(), J

    def tool_position(self) -> np.ndarray:
        """The true tool point [m, world] (not quantised)."""
        return self.tool_kinematics(self.q)[0]

    # -- the Device interface ------------------------------------------------------------
    def read(self) -> tuple[np.ndarray, np.ndarray]:
        """Encoder angles [rad] and their speed by differences [rad/s] (filtered if asked)."""
        return self.q_measured.copy(), self.dq_measured.copy()

    def command(self, tau) -> None:
        """Joint torques [N·m] for the amplifiers' torque loop, held until the next command."""
        if type(tau) is np.ndarray and tau.shape == self.q.shape and tau.dtype == np.float64:
            tau = tau.copy()  # the servo's own array: only its finiteness to check
            if math.isfinite(sum(tau.tolist())):
                self.tau_command = tau
                return
        self.tau_command = as_vector(tau, self.robot.dof, "tau").copy()

    def advance(self, dt: float) -> None:
        """Integrate the arm, motors and hand over ``dt`` [s], then read the encoders.

        The hand's reference is taken at the middle of ``dt``; each substep updates the
        currents exactly (as :meth:`toolkit.haptics.ForceServo.current_step`, then clipped to
        the amplifiers' current limits) and the hand's force from the tool point and its
        velocity, in one compiled call (:func:`_substep_function`), then ABA and a
        semi-implicit Euler step.

        Raises:
            DeviceError: when the simulation diverges (speeds above 10⁴ rad/s), or when another
                thread is advancing this device at the same time.
        """
        if not (type(dt) is float and 0.0 < dt <= MAX_ADVANCE):
            dt = as_positive(dt, "dt")
            if dt > MAX_ADVANCE:
                raise InputError(f"must be at most {MAX_ADVANCE:g} s, got {dt:g}", field="dt")
        if not self._advancing.acquire(blocking=False):
            raise DeviceError(
                "advance() called from two threads at once: a device belongs to one servo loop",
                field="device",
            )
        try:
            self._integrate(dt)
        finally:
            self._advancing.release()

    def _integrate(self, dt: float) -> None:
        """:meth:`advance`'s integration (its caller holds the device)."""
        steps, h = self._steps(dt)
        if self._epoch != cache.epoch():  # a compiled function was swapped in: use it if ours
            self._epoch = cache.epoch()
            self._substep.rebind()
        f, inputs, outputs = self._substep, self._in, self._out
        q, v, i, tau_d, pull = inputs["q"], inputs["v"], inputs["i"], inputs["tau_d"], inputs["pull"]
        i_out, tau, flags = outputs["i_next"], outputs["tau"], outputs["flags"]
        q[:], v[:], i[:], tau_d[:] = self.q, self.v, self.current, self.tau_command
        hand = self.hand
        if hand is not None:
            p_ref, v_ref = hand.reference_values(self._start, self.t + dt / 2)
            k_h, b_h = hand.stiffness, hand.damping
            pull[:] = [k_h * p + b_h * u + w for p, u, w in zip(p_ref, v_ref, self._weight)]
        model, data, aba = self.model, self.data, pin.aba
        for _ in range(steps):
            f.evaluate()
            i[:] = i_out
            voltage, current = flags.tolist()
            if voltage or current:
                self.voltage_saturated += int(voltage)
                self.current_limited += int(current)
            v += h * aba(model, data, q, v, tau)
            q += h * v
        self.t += dt
        if not all(abs(x) < 1e4 for x in v.tolist()):  # NaN fails too
            raise DeviceError(f"the simulation diverged at t = {self.t:.4f} s (speeds {v})", field="device")
        self.q, self.v, self.current = q.copy(), v.copy(), i.copy()
        self._read_encoders(dt)

    def _read_encoders(self, dt: float) -> None:
        """The measured angles [rad] and speeds [rad/s] after ``dt`` [s] (plain floats: a few
        numbers, each operation as numpy's elementwise one)."""
        q_new = self._quantised(self.q.tolist())
        dq = [(a - b) / dt for a, b in zip(q_new, self.q_measured.tolist())]
        if self.cutoff is not None:
            alpha = 1.0 - math.exp(-2 * math.pi * self.cutoff * dt)
            dq = [m + alpha * (d - m) for m, d in zip(self.dq_measured.tolist(), dq)]
        self.q_measured, self.dq_measured = np.array(q_new), np.array(dq)

    def _steps(self, dt: float) -> tuple[int, float]:
        """The substeps of an advance of ``dt`` [s] and their length h [s]; the circuit's decay
        factors over h go into the substep's inputs (computed again only when dt changes)."""
        c = self._circuit
        if c is None or c[0] != dt:
            steps = max(1, math.ceil(dt / self.substep - 1e-9))
            h = dt / steps
            s = self.servo
            r_loop = s.motor.resistance + s.gain * s.torque_per_amp
            rate_saturated = np.full(self.robot.dof, s.motor.resistance) / s.motor.inductance
            self._in["decay"][:] = np.concatenate(
                [np.exp(-r_loop / s.motor.inductance * h), np.exp(-rate_saturated * h)]
            )
            c = self._circuit = (dt, steps, h)
        return c[1], c[2]

    def close(self) -> None:
        """Command zero torque."""
        self.tau_command = np.zeros(self.robot.dof)

    def __repr__(self) -> str:
        return f"SimulatedDevice({self.robot.name!r}, t = {self.t:.4f} s, encoder_counts={self.counts})"


class OpenHapticsDevice:
    """A PHANTOM driven through 3D Systems' OpenHaptics HD API: a stub, not available here.

    Plugging one in means implementing :class:`Device` on the HD API (OpenHaptics 3.x,
    ``HD/hd.h``), for example through a Python binding of it such as pyOpenHaptics:

    - open: ``hHD = hdInitDevice(HD_DEFAULT_DEVICE)``, ``hdEnable(HD_FORCE_OUTPUT)``,
      ``hdStartScheduler()``; the HD scheduler then runs its own 1 kHz servo thread;
    - ``read``: inside a frame (``hdBeginFrame(hHD)`` … ``hdEndFrame(hHD)``),
      ``hdGetDoublev(HD_CURRENT_JOINT_ANGLES, q)``; speeds by differences as here (or
      ``HD_CURRENT_VELOCITY``, Cartesian [mm/s], through J⁻¹). Map the angles to the robot
      file's q: for ``omni``, shoulder = joint 2 and elbow = joint 3 − joint 2 (OpenHaptics'
      joint 3 is the parallelogram's angle, see ``robots/omni.yaml``), waist = ± joint 1
      (check each sign on the device: a driver's notes flip joint 1 against the URDF);
    - ``command``: ``hdSetDoublev(HD_CURRENT_JOINT_TORQUE, tau)`` in **mN·m**, mapped back
      through the same change of variables (its transpose, for torques);
    - ``advance``: nothing (the device's time is the wall clock); with the HD scheduler,
      run the tick from an ``hdScheduleAsynchronous`` callback instead of
      :class:`HapticLoop`'s own thread, or disable the scheduler's force output and call
      ``hdBeginFrame``/``hdEndFrame`` from the loop's tick;
    - ``close``: ``hdStopScheduler()``, ``hdDisableDevice(hHD)``.

    OpenHaptics' own examples clamp the joint torques at 200/350/200 mN·m (the effort limits
    of ``robots/omni.yaml``); CHAI3D's ``CPhantomDevices.cpp`` gives the Omni's 3.3 N peak
    force, 700 N/m stiffness and 5 N·s/m damping.

    Raises:
        DeviceError: always here (no OpenHaptics runtime on this machine).
    """

    def __init__(self, robot: Robot, device_name: str = "Default Device") -> None:
        raise DeviceError(
            "OpenHaptics is not available here: install the OpenHaptics SDK and its device driver, "
            "then implement toolkit.haptics.Device on the HD API (see OpenHapticsDevice's docstring)",
            field="device",
        )
