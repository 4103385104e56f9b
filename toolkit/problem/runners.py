"""One runner per kind of problem: inputs in, named results (with units) out.

A runner gets a :class:`Context` (the robot, the validated inputs and options, and a
resolver that turns numbers and expressions into floats, naming the field on error)
and returns a :class:`Outcome`: ``results`` (what checks may name), ``units``,
``series`` (time series and samples for plots, not printed) and ``variables`` (names that
a check's expected value may use, and that checks may name too, not printed):

- kinds with a configuration ``q``: the joint names (``theta1``, ``d3``, ...) [rad, m];
- ``statics``: also ``Fx, Fy, Fz`` [N], the force of the file;
- ``ik_closed_form``: ``px, py, pz`` [m], the target point;
- ``force_servo``: the servo's own signals, one row per servo tick (see
  :func:`_force_servo`), and its constants.

A configuration outside the robot's joint limits is refused (``ProblemFileError`` naming the
field and the joint) unless the file sets ``options: {outside_limits: true}``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import ProblemFileError
from ..expressions import MATH_FUNCTIONS, ExpressionError, evaluate
from ..forces import allocate_force
from ..ik import DifferentialIK, solve_ik
from ..ik.diffik import MIN_DT
from ..robot import Robot
from ..servo import ForceServo, Hand, VirtualWall, passivity_bound, simulate_wall, sweep_wall_stiffness
from ..singularity import DEFAULT_TOL, analyse, singular_set, singularity

MAX_TRACKING_STEPS = 1_000_000
"""Most steps a tracking problem may ask for (duration / dt)."""


@dataclass
class Context:
    robot: Robot
    inputs: object
    options: object
    file: str
    progress: Callable[[float], None] = lambda fraction: None
    """Called by long runners with the fraction done (0..1): the CLI's progress bar."""

    LIMIT_TOL = 1e-12
    """Slack on the joint limits [rad, m]: a limit written ``pi`` and a value written ``pi``."""

    def scalar(self, value, where: str) -> float:
        try:
            x = float(evaluate(value, self.robot.description.params, functions=MATH_FUNCTIONS))
        except (ExpressionError, ZeroDivisionError, OverflowError) as exc:
            raise ProblemFileError(str(exc), file=self.file, field=where, value=value) from None
        if not np.isfinite(x):
            raise ProblemFileError(f"must be finite, got {x}", file=self.file, field=where, value=value)
        return x

    def vector(self, values, length: int | None, where: str) -> np.ndarray:
        if length is not None and len(values) != length:
            raise ProblemFileError(
                f"expected {length} values, got {len(values)}", file=self.file, field=where, value=values
            )
        return np.array([self.scalar(v, f"{where}[{k}]") for k, v in enumerate(values)])

    def unit(self, values, where: str) -> np.ndarray:
        """A 3-vector, normalised; a zero vector is refused."""
        v = self.vector(values, 3, where)
        norm = float(np.linalg.norm(v))
        if norm == 0:
            raise ProblemFileError("must not be zero", file=self.file, field=where, value=values)
        return v / norm

    def q(self, values, where: str) -> np.ndarray:
        """A configuration, within the joint limits unless ``options.outside_limits``."""
        q = self.vector(values, self.robot.dof, where)
        if not getattr(self.options, "outside_limits", False):
            r = self.robot
            for k, name in enumerate(r.joint_names):
                if not r.lower[k] - self.LIMIT_TOL <= q[k] <= r.upper[k] + self.LIMIT_TOL:
                    raise ProblemFileError(
                        f"{name} = {q[k]:.6g} is outside its joint limits [{r.lower[k]:.6g}, "
                        f"{r.upper[k]:.6g}] of robot {r.name!r} (options: {{outside_limits: true}} "
                        "runs it anyway)",
                        file=self.file,
                        field=f"{where}[{k}]",
                        value=values[k],
                    )
        return q

    def bind(self, names: list[str], values, what: str) -> dict[str, object]:
        """Variables for the checks' expressions; a name that is also a parameter is refused."""
        clash = sorted(set(names) & set(self.robot.params))
        if clash:
            raise ProblemFileError(
                f"{what} {clash} are also parameter names of robot {self.robot.name!r}: an expected "
                "value could not tell them apart",
                file=self.file,
                field="expect",
            )
        return dict(zip(names, values))

    def joint_variables(self, q) -> dict[str, object]:
        """The joint names bound to q (floats, or arrays over servo ticks)."""
        q = np.asarray(q)
        return self.bind(self.robot.joint_names, [q[..., k] for k in range(self.robot.dof)], "joint names")


def effort_unit(robot: Robot) -> str:
    """Unit of the joint efforts: N·m, or N·m and N when some joints are prismatic."""
    return "N·m" if all(j.revolute for j in robot.description.joints) else "N·m (revolute), N (prismatic)"


def joint_unit(robot: Robot) -> str:
    return "rad" if all(j.revolute for j in robot.description.joints) else "rad (revolute), m (prismatic)"


@dataclass
class Outcome:
    results: dict[str, object]
    units: dict[str, str] = field(default_factory=dict)
    series: dict[str, np.ndarray] = field(default_factory=dict)
    variables: dict[str, object] = field(default_factory=dict)


def _inverse(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid transform, ``[[Rᵀ, −Rᵀ p], [0, 1]]``."""
    out = np.eye(4)
    out[:3, :3] = T[:3, :3].T
    out[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return out


def _forward_model(c: Context) -> Outcome:
    """Tool transform and every DH transform: ``T_world_0`` (the fixed base), ``T_{i-1}_{i}``
    (one per row), ``T_0_{i}`` and ``R_0_{i}`` (products from frame 0) [m]."""
    q = c.q(c.inputs.q, "inputs.q")
    r = c.robot
    T = r.fk(q)
    frames = r.frames(q)
    results = {"T": T, "position": T[:3, 3].copy(), "rotation": T[:3, :3].copy(), "frames": frames}
    results["T_world_0"] = frames[0]
    units = {"T": "m", "position": "m", "frames": "m", "T_world_0": "m"}
    to_0 = _inverse(frames[0])
    for i in range(1, r.dof + 1):
        results[f"T_{i - 1}_{i}"] = _inverse(frames[i - 1]) @ frames[i]
        T_0_i = to_0 @ frames[i]
        if i > 1:
            results[f"T_0_{i}"] = T_0_i
        results[f"R_0_{i}"] = T_0_i[:3, :3].copy()
        units[f"T_{i - 1}_{i}"] = units[f"T_0_{i}"] = "m"
    cf = r.closed_form
    if cf is not None:
        results["closed_form_gap"] = float(np.max(np.abs(cf.position(r.params, q) - T[:3, 3])))
        units["closed_form_gap"] = "m"
        if hasattr(cf, "position_vector_loop"):
            results["vector_loop_position"] = cf.position_vector_loop(r.params, q)
            units["vector_loop_position"] = "m"
    return Outcome(results, units, {"q": q[None, :]}, c.joint_variables(q))


def _jacobian(c: Context) -> Outcome:
    q = c.q(c.inputs.q, "inputs.q")
    J, Jg = c.robot.jacobian(q), c.robot.jacobian(q, "geometric")
    _, rank, _, _ = analyse(J, DEFAULT_TOL)
    results = {"J": J, "J_geometric": Jg, "methods_gap": float(np.max(np.abs(J - Jg))), "rank": rank}
    moving = list(c.robot.moving_joints)  # the joints that can move the tool point at all
    if len(moving) == 3:  # det of their columns (a 3 × 3 Jacobian; 0 where one vanishes)
        results["det"] = float(np.linalg.det(J[:, moving]))
    return Outcome(
        results,
        {"J": "m/rad, m/m", "J_geometric": "m/rad, m/m", "methods_gap": "m/rad", "det": "m³"},
        {"q": q[None, :]},
        c.joint_variables(q),
    )


def _singularity(c: Context) -> Outcome:
    q = c.q(c.inputs.q, "inputs.q")
    rep = singularity(c.robot, q, tol=c.options.tol)
    results = {
        "singular": rep.singular,
        "sigma": rep.sigma,
        "sigma_min": rep.sigma_min,
        "det": rep.det,
        "manipulability": rep.manipulability,
        "lost_directions": rep.lost_directions,
        "null_motions": rep.null_motions,
        "free_forces": rep.free_forces,
        "findings": rep.findings,
        "rank": rep.rank,
    }
    if len(rep.lost_directions):
        results["lost_direction"] = rep.lost_directions[0]
    if len(rep.null_motions):
        results["null_motion"] = rep.null_motions[0]
    return Outcome(
        results,
        {"sigma": "m/rad", "sigma_min": "m/rad", "det": "m³"},
        {"q": q[None, :]},
        c.joint_variables(q),
    )


def _singular_set(c: Context) -> Outcome:
    s = singular_set(c.robot)
    examples = [f.example for f in s.factors if f.example is not None]
    return Outcome(
        {
            "determinant": str(s.determinant),
            "of": s.of,
            "rank": s.rank,
            "factors": [f.equation for f in s.factors],
            "meanings": [f.meaning for f in s.factors],
            "examples": [None if f.example is None else f.example for f in s.factors],
            "parameter_factors": [str(p) for p in s.parameter_factors],
            "residual": s.residual,
        },
        {"examples": joint_unit(c.robot)},
        {"q": np.array(examples).reshape(-1, c.robot.dof)},
    )


def _ik_closed_form(c: Context) -> Outcome:
    r, i = c.robot, c.inputs
    if (i.p is None) == (i.q is None):
        raise ProblemFileError(
            "give exactly one of p (a point) or q (whose tool point is the target)",
            file=c.file,
            field="inputs",
        )
    q = None if i.q is None else c.q(i.q, "inputs.q")
    p = c.vector(i.p, 3, "inputs.p") if q is None else r.position(q)
    variables = c.bind(["px", "py", "pz"], p, "the target's px, py, pz")
    if q is not None:
        variables.update(c.joint_variables(q))
    hint = None if i.q_hint is None else c.q(i.q_hint, "inputs.q_hint")
    solutions = r.ik(p, q_hint=hint)
    gaps = [float(np.linalg.norm(r.position(s) - p)) for s in solutions]
    results = {
        "p": p,
        "solutions": solutions,
        "count": len(solutions),
        "reachable": bool(solutions),
        "max_gap": max(gaps, default=0.0),
    }
    series = {"q": np.array(solutions).reshape(-1, r.dof), "target": p[None, :]}
    return Outcome(results, {"p": "m", "max_gap": "m", "solutions": joint_unit(r)}, series, variables)


def _target_along_lost_direction(c: Context, spec) -> np.ndarray:
    r = c.robot
    q = c.q(spec.q, "inputs.target.q")
    offset = c.scalar(spec.offset, "inputs.target.offset")
    rep = singularity(r, q)
    if not len(rep.lost_directions):
        raise ProblemFileError(
            "the configuration is not singular: it has no lost direction",
            file=c.file,
            field="inputs.target.q",
            value=spec.q,
        )
    p, u = r.position(q), rep.lost_directions[0]
    origin = r.frames(q)[1][:3, 3]
    inward = -u if u @ (p - origin) > 0 else u
    if spec.side == "reachable":
        for d in (inward, -inward):
            if r.closed_form is None or r.ik(p + offset * d, q_hint=q):
                return p + offset * d
    return p + offset * (inward if spec.side == "inward" else -inward)


def _ik_qp(c: Context) -> Outcome:
    r, i, o = c.robot, c.inputs, c.options
    if (i.p is None) == (i.target is None):
        raise ProblemFileError("give exactly one of p or target", file=c.file, field="inputs")
    p = c.vector(i.p, 3, "inputs.p") if i.p is not None else _target_along_lost_direction(c, i.target)
    q0 = None if i.q0 is None else c.q(i.q0, "inputs.q0")
    res = solve_ik(
        r,
        p,
        q0,
        tol=o.tol,
        solver=o.solver,
        use_closed_form=o.use_closed_form,
        restarts=o.restarts,
        max_iterations=o.max_iterations,
        nearest_closed_form=True,
    )
    results = {
        "target": p,
        "status": res.status,
        "converged": res.converged,
        "q": res.q,
        "error": res.error,
        "iterations": res.iterations,
        "active_limits": res.active_limits,
        "escapes": res.escapes,
        "escaped": bool(res.escapes),
        "within_limits": r.within_limits(res.q),
        "nearest_point": res.nearest_point,
        "closed_form": res.closed_form,
    }
    path = res.path if res.path is not None else np.array([q0 if q0 is not None else res.q, res.q])
    return Outcome(
        results,
        {"target": "m", "error": "m", "nearest_point": "m", "q": joint_unit(r), "closed_form": joint_unit(r)},
        {"q": path, "target": p[None, :]},
    )


def _tracking(c: Context) -> Outcome:
    r, i, o = c.robot, c.inputs, c.options
    q = c.q(i.q0, "inputs.q0")
    circle = i.circle
    radius = c.scalar(circle.radius, "inputs.circle.radius")
    normal = c.unit(circle.normal, "inputs.circle.normal")
    e1 = np.cross(normal, [1.0, 0, 0] if abs(normal[0]) < 0.9 else [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    offset = c.vector(circle.offset, 3, "inputs.circle.offset")
    if circle.centre_q is None:  # the circle starts at the tool point of q0
        centre = r.position(q) - radius * e1 + offset
    else:
        centre = r.position(c.q(circle.centre_q, "inputs.circle.centre_q")) + offset
    period, duration = (
        c.scalar(circle.period, "inputs.circle.period"),
        c.scalar(i.duration, "inputs.duration"),
    )
    dt = c.scalar(i.dt, "inputs.dt")
    if dt <= 0 or duration <= 0 or period <= 0:
        raise ProblemFileError("dt, duration and period must be > 0", file=c.file, field="inputs")
    if dt < MIN_DT:
        raise ProblemFileError(f"must be at least {MIN_DT:g} s", file=c.file, field="inputs.dt", value=dt)
    if not 1 <= round(duration / dt) <= MAX_TRACKING_STEPS:
        raise ProblemFileError(
            f"gives {round(duration / dt):,} steps of dt; between 1 and {MAX_TRACKING_STEPS:,} are allowed",
            file=c.file,
            field="inputs.duration",
            value=duration,
        )
    ik = DifferentialIK(
        r, solver=o.solver, gain=o.gain, damping=o.damping, sigma_threshold=o.sigma_threshold, escape=o.escape
    )
    steps = int(round(duration / dt))
    t = np.arange(steps) * dt
    targets = centre + radius * (
        np.cos(2 * np.pi * t / period)[:, None] * e1 + np.sin(2 * np.pi * t / period)[:, None] * e2
    )
    qs, errors, sigmas = np.zeros((steps, r.dof)), np.zeros(steps), np.zeros(steps)
    for k in range(steps):
        if k % 200 == 0:
            c.progress(k / steps)
        step = ik.step(q, targets[k], dt)
        q = step.q
        qs[k] = q
        errors[k] = np.linalg.norm(r.position(q) - targets[k])
        sigmas[k] = step.sigma_min
    at_limit = np.any(np.isclose(qs, r.lower, atol=1e-9) | np.isclose(qs, r.upper, atol=1e-9), axis=1)
    settle = t >= min(0.25 * duration, 0.5)
    results = {
        "max_error": float(errors[settle].max()),
        "rms_error": float(np.sqrt(np.mean(errors[settle] ** 2))),
        "final_error": float(errors[-1]),
        "within_limits": bool(np.all((qs >= r.lower) & (qs <= r.upper))),
        "finite": bool(np.all(np.isfinite(qs))),
        "limits_active_fraction": float(at_limit.mean()),
        "min_sigma": float(sigmas.min()),
        "steps": steps,
        "start_error": float(np.linalg.norm(r.position(c.q(i.q0, "inputs.q0")) - targets[0])),
    }
    return Outcome(
        results,
        {"max_error": "m", "rms_error": "m", "final_error": "m", "min_sigma": "m/rad", "start_error": "m"},
        {"t": t, "q": qs, "error": errors, "target": targets, "sigma_min": sigmas, "at_limit": at_limit},
    )


def _statics(c: Context) -> Outcome:
    r, i, o = c.robot, c.inputs, c.options
    q, F = c.q(i.q, "inputs.q"), c.vector(i.F, 3, "inputs.F")
    weights = None if o.weights is None else c.vector(o.weights, 3, "options.weights")
    res = allocate_force(r, q, F, weights=weights, force_on=o.force_on)
    tau = res.tau if o.gravity else res.tau - res.gravity
    results = {
        "tau": tau,
        "tau_requested": res.tau_requested if o.gravity else res.tau_requested - res.gravity,
        "force_on_environment": res.force,
        "saturated": res.saturated,
        "free_force": res.free_force,
        "gravity": res.gravity,
        "within_limits": bool(np.all(np.abs(res.tau) <= r.effort_limit)),
    }
    return Outcome(
        results,
        {
            "tau": effort_unit(c.robot),
            "tau_requested": effort_unit(c.robot),
            "force_on_environment": "N",
            "free_force": "N",
            "gravity": effort_unit(c.robot),
        },
        {"q": q[None, :], "force_desired": F[None, :], "force_achieved": res.force[None, :]},
        {**c.joint_variables(q), **c.bind(["Fx", "Fy", "Fz"], F, "the force's Fx, Fy, Fz")},
    )


def _gravity(c: Context) -> Outcome:
    """g(q) = ∂V/∂q, V, and each body's centre of mass (``com_positions``, world) and its
    height ``com_heights`` (the sheet's hG1, hG2, ...) [m], from the chain's link frames and
    the file's centres of mass."""
    q = c.q(c.inputs.q, "inputs.q")
    r = c.robot
    coms = r.com_positions(q)
    results = {
        "tau": r.gravity(q),
        "potential": float(np.array(r.casadi.potential(q)).item()),
        "com_positions": coms,
        "com_heights": coms[:, 2].copy(),
    }
    if r.closed_form is not None:
        results["closed_form_gap"] = float(
            np.max(np.abs(r.closed_form.gravity(r.params, q) - results["tau"]))
        )
    return Outcome(
        results,
        {
            "tau": effort_unit(c.robot),
            "potential": "J",
            "closed_form_gap": effort_unit(c.robot),
            "com_positions": "m",
            "com_heights": "m",
        },
        {"q": q[None, :]},
        c.joint_variables(q),
    )


def _force_servo(c: Context) -> Outcome:
    """The 1 kHz wall (:func:`toolkit.simulate_wall`), its summary, and its signals.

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
    w = i.wall
    normal = c.unit(w.normal, "inputs.wall.normal")
    point = r.position(q0) + c.vector(w.offset, 3, "inputs.wall.offset")
    wall = VirtualWall(
        point,
        normal,
        c.scalar(w.stiffness, "inputs.wall.stiffness"),
        c.scalar(w.damping, "inputs.wall.damping"),
    )
    h = i.hand
    hand = Hand(
        c.scalar(h.stiffness, "inputs.hand.stiffness"),
        c.scalar(h.damping, "inputs.hand.damping"),
        tuple(c.vector(h.push, 3, "inputs.hand.push")),
        c.scalar(h.push_time, "inputs.hand.push_time"),
    )
    duration = c.scalar(i.duration, "inputs.duration")
    servo = ForceServo(r, torque_loop_gain=o.torque_loop_gain)
    kwargs = dict(duration=duration, period=o.period, hand=hand, servo=servo, encoder_counts=o.encoder_counts)
    share = 1.0 / (2 if o.sweep is not None else 1)
    sim = simulate_wall(r, wall, q0, progress=lambda f: c.progress(share * f), **kwargs)
    n = wall.normal
    ticks = len(sim.t)
    results = {
        "stable": sim.stable,
        **sim.summary,
        "passivity_bound": passivity_bound(r, q0, wall, o.period),
        "force_saturated_periods": sim.force_saturated,
        "voltage_saturated_periods": sim.voltage_saturated,
        "current_limited_periods": sim.current_limited,
        "ticks": ticks,
        "servo_rate": (ticks - 1) / (sim.t[-1] - sim.t[0]) if ticks > 1 else 0.0,
    }
    joints = r.description.joints
    sig = sim.signals
    variables = {
        **c.joint_variables(sig["q_measured"]),
        **c.bind(
            [
                "t",
                "penetration",
                "F_desired",
                "q_measured",
                "J",
                "gravity",
                "tau_desired",
                "current",
                "tau_measured",
                "voltage",
                "gear_ratio",
                "torque_constant",
                "resistance",
                "supply_voltage",
                "torque_loop_gain",
                "wall_stiffness",
                "wall_damping",
                "hand_stiffness",
                "hand_damping",
            ],
            [
                sim.t,
                sim.penetration,
                sim.force_desired,
                sig["q_measured"],
                sig["jacobian"],
                sig["gravity"],
                sig["tau_desired"],
                sig["current"],
                sig["tau_measured"],
                sig["voltage"],
                np.array([j.gear_ratio for j in joints]),
                np.array([j.torque_constant for j in joints]),
                servo.motor.resistance,
                servo.motor.supply_voltage,
                o.torque_loop_gain,
                wall.stiffness,
                wall.damping,
                hand.stiffness,
                hand.damping,
            ],
            "the servo's signal names",
        ),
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
    units = {
        "max_penetration": "m",
        "final_penetration": "m",
        "final_force": "N",
        "final_force_desired": "N",
        "force_error_rms": "N",
        "penetration_swing_last_0.3s": "m",
        "passivity_bound": "N/m",
        "servo_rate": "Hz",
    }
    if o.sweep is not None:
        ks = c.vector(o.sweep, None, "options.sweep")
        sweep = sweep_wall_stiffness(
            r,
            q0,
            ks,
            point,
            normal,
            damping=wall.damping,
            nominal_maximum=o.nominal_maximum,
            progress=lambda f: c.progress(0.5 + 0.5 * f),
            **kwargs,
        )
        results.update(
            {
                "sweep_stiffness": sweep.stiffness,
                "sweep_stable": sweep.stable,
                "largest_stable_stiffness": sweep.largest_stable,
                "nominal_maximum": sweep.nominal_maximum,
                "tool_damping": sweep.tool_damping,
            }
        )
        units.update(
            {
                "sweep_stiffness": "N/m",
                "largest_stable_stiffness": "N/m",
                "nominal_maximum": "N/m",
                "tool_damping": "N·s/m",
            }
        )
        series["sweep_stiffness"], series["sweep_stable"] = sweep.stiffness, sweep.stable
    return Outcome(results, units, series, variables)


def _workspace(c: Context) -> Outcome:
    r, i = c.robot, c.inputs
    centre = c.vector(i.centre, 3, "inputs.centre")
    rng = np.random.default_rng(c.options.seed)
    qs = rng.uniform(r.lower, r.upper, size=(i.samples, r.dof))
    points = np.zeros((len(qs), 3))
    for k, q in enumerate(qs):
        if k % 2000 == 0:
            c.progress(k / len(qs))
        points[k] = r.position(q)
    dist = np.linalg.norm(points - centre, axis=1)
    probes = [c.vector(p, 3, f"inputs.probes[{k}]") for k, p in enumerate(i.probes)]
    reachable = [bool(r.ik(p)) if r.closed_form is not None else solve_ik(r, p).converged for p in probes]
    results = {
        "reach_min": float(dist.min()),
        "reach_max": float(dist.max()),
        "probe_reachable": reachable,
        "samples": i.samples,
    }
    if i.boundary_q:
        results.update(_boundary(c, centre))
    return Outcome(
        results,
        {"reach_min": "m", "reach_max": "m"},
        {
            "points": points,
            "centre": centre,
            "probes": np.array(probes).reshape(-1, 3),
            "probe_reachable": np.array(reachable),
        },
    )


def _boundary(c: Context, centre: np.ndarray) -> dict[str, object]:
    """Distance of each ``boundary_q`` tool point from ``centre`` [m], and whether the points
    ``boundary_step`` farther and nearer along the radius have any closed-form solution (limits
    not applied: the model's own domain)."""
    r, i = c.robot, c.inputs
    if r.closed_form is None:
        raise ProblemFileError(
            f"robot {r.name!r} has no closed form to test boundary points with",
            file=c.file,
            field="inputs.boundary_q",
        )
    step = c.scalar(i.boundary_step, "inputs.boundary_step")
    if step <= 0:
        raise ProblemFileError("must be > 0", file=c.file, field="inputs.boundary_step", value=step)
    distance, farther, nearer = [], [], []
    for k, values in enumerate(i.boundary_q):
        p = r.position(c.q(values, f"inputs.boundary_q[{k}]"))
        d = float(np.linalg.norm(p - centre))
        u = (p - centre) / d
        distance.append(d)
        farther.append(bool(r.closed_form.ik(r.params, centre + (d + step) * u)))
        nearer.append(bool(r.closed_form.ik(r.params, centre + (d - step) * u)))
    return {"boundary_distance": np.array(distance), "farther_reachable": farther, "nearer_reachable": nearer}


RUNNERS: dict[str, Callable[[Context], Outcome]] = {
    "forward_model": _forward_model,
    "jacobian": _jacobian,
    "singularity": _singularity,
    "singular_set": _singular_set,
    "ik_closed_form": _ik_closed_form,
    "ik_qp": _ik_qp,
    "tracking": _tracking,
    "statics": _statics,
    "gravity": _gravity,
    "force_servo": _force_servo,
    "workspace": _workspace,
}
