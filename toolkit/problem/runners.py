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

from ..errors import InputError, ProblemFileError
from ..expressions import MATH_FUNCTIONS, ExpressionError, evaluate
from ..forces import allocate_force
from ..ik import DifferentialIK, solve_ik
from ..ik.diffik import MIN_DT
from ..ik.limits import HalfSpace, LinearJointLimit, default_constraints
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
    if r.closed_form_target == "position":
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
            if r.closed_form_target != "position" or r.ik(p + offset * d, q_hint=q):
                return p + offset * d
    return p + offset * (inward if spec.side == "inward" else -inward)


def _bound(c: Context, value, where: str) -> float:
    """A bound of a constraint row: a number, an expression, or ±inf (``.inf``, ``"inf"``)."""
    if isinstance(value, float) and np.isinf(value):
        return value
    if isinstance(value, str) and value.strip() in ("inf", "+inf", "-inf"):
        return -np.inf if value.strip().startswith("-") else np.inf
    return c.scalar(value, where)


def _file_constraints(c: Context) -> list:
    """The robot's own limits (``default_constraints``) and the file's ``options.constraints``."""
    made = []
    for k, spec in enumerate(c.options.constraints):
        where = f"options.constraints[{k}]"
        if spec.type == "linear_joint_limit":
            G = c.vector(spec.coefficients, c.robot.dof, f"{where}.coefficients")
            lower, upper = _bound(c, spec.lower, f"{where}.lower"), _bound(c, spec.upper, f"{where}.upper")
            made.append(LinearJointLimit(G, lower, upper, name=spec.name or f"constraints[{k}]"))
        else:
            normal = c.unit(spec.normal, f"{where}.normal")
            offset = c.scalar(spec.offset, f"{where}.offset")
            made.append(HalfSpace(spec.frame, normal, offset, name=spec.name or f"constraints[{k}]"))
    return default_constraints(c.robot) + made


def _constraint_rows(c: Context, constraints, qs: np.ndarray, dt: float | None = None) -> list[tuple]:
    """Each row constraint (the robot file's ``joint_constraints``, then the problem file's
    ``options.constraints``) with, over the iterates qs (k, dof), its violation per iterate and
    whether it is on its boundary (within 1e-6 of it; for a half-space in the differential IK,
    within twice the margin the step keeps from it): (constraint, violation, on) each."""
    rows = []
    for con in constraints:
        if isinstance(con, LinearJointLimit):
            values = qs @ con.G.T
            gap = np.maximum(con.lower - values, values - con.upper).max(axis=1)
            near = np.min(np.abs(np.concatenate([values - con.lower, values - con.upper], axis=1)), axis=1)
        elif isinstance(con, HalfSpace):
            values = np.array([con.value(c.robot, q) for q in qs])
            band = 1e-6 + (0.0 if dt is None else 2 * HalfSpace.margin(c.robot, dt))
            gap, near = values, np.abs(values) / band * 1e-6
        else:
            continue
        rows.append((con, gap, near <= 1e-6))
    return rows


def _constraint_results(c: Context, constraints, qs: np.ndarray, dt: float | None = None) -> dict:
    """For checks: the largest violation of each row constraint over the iterates qs and the
    fraction of them on its boundary (:func:`_constraint_rows`)."""
    rows = _constraint_rows(c, constraints, qs, dt)
    if not rows:
        return {}
    return {
        "constraint_violation": [float(max(gap.max(), 0.0)) for _, gap, _ in rows],
        "constraint_active_fraction": [float(np.mean(on)) for _, _, on in rows],
    }


def _ik_qp(c: Context) -> Outcome:
    r, i, o = c.robot, c.inputs, c.options
    if sum(x is not None for x in (i.p, i.T, i.target)) != 1:
        raise ProblemFileError("give exactly one of p, T or target", file=c.file, field="inputs")
    if i.T is not None:
        rows = [c.vector(row, 4, f"inputs.T[{k}]") for k, row in enumerate(i.T)]
        if len(rows) != 4:
            raise ProblemFileError(f"expected 4 rows, got {len(rows)}", file=c.file, field="inputs.T")
        p = np.array(rows)
    else:
        p = c.vector(i.p, 3, "inputs.p") if i.p is not None else _target_along_lost_direction(c, i.target)
    q0 = None if i.q0 is None else c.q(i.q0, "inputs.q0")
    constraints = _file_constraints(c)
    res = solve_ik(
        r,
        p,
        q0,
        tol=o.tol,
        tol_rotation=o.tol_rotation,
        solver=o.solver,
        use_closed_form=o.use_closed_form,
        restarts=o.restarts,
        max_iterations=o.max_iterations,
        nearest_closed_form=True,
        constraints=constraints,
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
        **_constraint_results(c, constraints, res.q[None, :]),
    }
    units = {
        "target": "m",
        "error": "m",
        "nearest_point": "m",
        "q": joint_unit(r),
        "closed_form": joint_unit(r),
    }
    if res.orientation_error is not None:
        results["orientation_error"] = res.orientation_error
        results["pose"] = r.fk(res.q)
        units.update({"orientation_error": "rad", "pose": "m"})
    target_point = p[:3, 3] if p.shape == (4, 4) else p
    return Outcome(results, units, {"q": res.path, "target": target_point[None, :]})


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
    constraints = _file_constraints(c)
    ik = DifferentialIK(
        r,
        constraints=constraints,
        solver=o.solver,
        gain=o.gain,
        damping=o.damping,
        sigma_threshold=o.sigma_threshold,
        escape=o.escape,
    )
    steps = int(round(duration / dt))
    t = np.arange(steps) * dt
    targets = centre + radius * (
        np.cos(2 * np.pi * t / period)[:, None] * e1 + np.sin(2 * np.pi * t / period)[:, None] * e2
    )
    qs, errors, sigmas = np.zeros((steps, r.dof)), np.zeros(steps), np.zeros(steps)
    statuses: dict[str, int] = {}
    for k in range(steps):
        if k % 200 == 0:
            c.progress(k / steps)
        step = ik.step(q, targets[k], dt)
        q = step.q
        qs[k] = q
        errors[k] = np.linalg.norm(r.position(q) - targets[k])
        sigmas[k] = step.sigma_min
        statuses[step.status] = statuses.get(step.status, 0) + 1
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
        "failed_steps": statuses.get("failed", 0),
        "relaxed_steps": statuses.get("relaxed", 0),
        **_constraint_results(c, constraints, qs, dt),
        "start_error": float(np.linalg.norm(r.position(c.q(i.q0, "inputs.q0")) - targets[0])),
    }
    series = {"t": t, "q": qs, "error": errors, "target": targets, "sigma_min": sigmas, "at_limit": at_limit}
    series.update(_binding(c, constraints, qs, dt), sigma_threshold=ik.form.settings.sigma_threshold)
    units = {"max_error": "m", "rms_error": "m", "final_error": "m", "min_sigma": "m/rad", "start_error": "m"}
    return Outcome(results, units, series)


def _binding(c: Context, constraints, qs: np.ndarray, dt: float) -> dict:
    """For the figure: each row constraint and, per step, whether it binds."""
    rows = _constraint_rows(c, constraints, qs, dt)
    return {"constraints": [con for con, _, _ in rows], "constraint_active": [on for _, _, on in rows]}


def _statics(c: Context) -> Outcome:
    r, i, o = c.robot, c.inputs, c.options
    q, F = c.q(i.q, "inputs.q"), c.vector(i.F, 3, "inputs.F")
    weights = None if o.weights is None else c.vector(o.weights, 3, "options.weights")
    res = allocate_force(
        r, q, F, weights=weights, force_on=o.force_on, keep_direction=o.keep_direction, solver=o.solver
    )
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
    if res.scale is not None:
        results["scale"] = res.scale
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
    if r.closed_form_target == "position":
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
    h = i.hand
    try:
        wall = VirtualWall(
            point,
            normal,
            c.scalar(w.stiffness, "inputs.wall.stiffness"),
            c.scalar(w.damping, "inputs.wall.damping"),
        )
        hand = Hand(
            c.scalar(h.stiffness, "inputs.hand.stiffness"),
            c.scalar(h.damping, "inputs.hand.damping"),
            tuple(c.vector(h.push, 3, "inputs.hand.push")),
            c.scalar(h.push_time, "inputs.hand.push_time"),
        )
    except InputError as exc:  # a spring's bad number: name the file's field
        raise ProblemFileError(
            exc.message, file=c.file, field=f"inputs.{exc.field}", value=exc.value
        ) from None
    for k, stiffness in enumerate([] if o.sweep is None else o.sweep):
        try:
            VirtualWall(point, normal, c.scalar(stiffness, f"options.sweep[{k}]"), wall.damping)
        except InputError as exc:
            raise ProblemFileError(
                exc.message, file=c.file, field=f"options.sweep[{k}]", value=stiffness
            ) from None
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
    reachable = [
        bool(r.ik(p)) if r.closed_form_target == "position" else solve_ik(r, p).converged for p in probes
    ]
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
    if r.closed_form_target != "position":
        raise ProblemFileError(
            f"robot {r.name!r} has no closed form of the tool point to test boundary points with",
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


MAX_HAPTIC_TICKS = 200_000
"""Most servo ticks a haptic problem may simulate, sweep included (200 s at 1 kHz)."""


def _force_capability(c: Context) -> Outcome:
    """:func:`toolkit.force_capability` at q: the polytope (vertices, half-spaces), the largest
    force along each of ``directions`` (``max_force``, in order; 1e300 stands for unbounded,
    along a lost direction), the isotropic and (when bounded) peak forces,
    the force ellipsoid's radii; with ``slice``, the isotropic force's map (its largest and
    smallest value over the reachable points, and the reachable fraction). Variables: the
    joint names."""
    from ..haptics import capability_map, force_capability

    r, i = c.robot, c.inputs
    q = c.q(i.q, "inputs.q")
    cap = force_capability(r, q)
    directions = [c.unit(d, f"inputs.directions[{k}]") for k, d in enumerate(i.directions)]
    finite = lambda x: float(x) if np.isfinite(x) else 1e300  # noqa: E731 - JSON has no inf: 1e300 is ∞
    results = {
        "isotropic": cap.isotropic,
        "bounded": cap.bounded,
        "vertex_count": len(cap.vertices),
        "vertices": cap.vertices,
        "halfspace_A": cap.halfspaces[0],
        "halfspace_b": cap.halfspaces[1],
        "max_force": np.array([finite(cap.max_force(d)) for d in directions]),
        "lost_directions": cap.lost_directions,
        "ellipsoid_radii": np.array([finite(x) for x in cap.ellipsoid.radii]),
        "holds_itself": cap.holds_itself,
        "gravity": cap.gravity,
        "tau_max": cap.tau_max,
        "position": r.position(q),
    }
    if cap.bounded:  # the farthest vertex; an unbounded set has none
        results["peak"] = cap.peak
    units = {k: "N" for k in ("isotropic", "peak", "vertices", "max_force", "ellipsoid_radii")}
    units.update({"gravity": effort_unit(r), "tau_max": effort_unit(r), "position": "m"})
    series = {"q": q[None, :], "capability_vertices": cap.vertices, "capability_position": r.position(q)}
    if i.slice is not None:
        sl = i.slice
        where = "inputs.slice"
        m = capability_map(
            r,
            r.position(q) + c.vector(sl.offset, 3, f"{where}.offset"),
            c.unit(sl.axis_u, f"{where}.axis_u"),
            c.unit(sl.axis_v, f"{where}.axis_v"),
            c.scalar(sl.extent, f"{where}.extent"),
            sl.resolution,
            q_ref=q,
        )
        reach = m.reachable
        results.update(
            {
                "map_isotropic_max": float(m.isotropic[reach].max()) if reach.any() else 0.0,
                "map_isotropic_min": float(m.isotropic[reach].min()) if reach.any() else 0.0,
                "map_reachable_fraction": float(reach.mean()),
            }
        )
        units.update({"map_isotropic_max": "N", "map_isotropic_min": "N"})
        series["capability_map"] = m
    return Outcome(results, units, series, c.joint_variables(q))


def _haptic_items(c: Context, start: np.ndarray) -> tuple[list, list]:
    """The scene's items from the file (positions from the start tool point), and the open-core
    half-spaces among them (for the violation check)."""
    items, half_spaces = [], []
    for k, spec in enumerate(c.inputs.scene):
        where = f"inputs.scene[{k}]"
        try:
            _haptic_item(c, spec, where, k, start, items, half_spaces)
        except InputError as exc:
            raise ProblemFileError(
                exc.message, file=c.file, field=f"{where}.{exc.field}", value=exc.value
            ) from None
    return items, half_spaces


def _haptic_item(c: Context, spec, where: str, k: int, start, items: list, half_spaces: list) -> None:
    """One scene item from the file, appended to ``items`` (and ``half_spaces``)."""
    from ..haptics import Box, GuidanceLine, GuidancePath, Plane, Sphere
    from ..ik.limits import HalfSpace

    def need(name: str, length: int | None = 3, spec=spec, where=where):
        value = getattr(spec, name)
        if value is None:
            raise ProblemFileError(f"a {spec.type} needs {name}", file=c.file, field=f"{where}.{name}")
        return c.vector(value, length, f"{where}.{name}") if length else c.scalar(value, f"{where}.{name}")

    material = {
        "stiffness": c.scalar(spec.stiffness, f"{where}.stiffness"),
        "damping": c.scalar(spec.damping, f"{where}.damping"),
    }
    name = {"name": spec.name or f"{spec.type} {k}"}
    t = spec.type
    if t in ("plane", "half_space"):
        normal = c.unit(need("normal"), f"{where}.normal")
        point = start + (c.vector(spec.offset, 3, f"{where}.offset") if spec.offset is not None else 0.0)
        friction = c.scalar(spec.friction, f"{where}.friction")
        if t == "plane":
            items.append(Plane(normal, float(normal @ point), friction=friction, **material, **name))
        else:
            h = HalfSpace("tool", normal, float(normal @ point), name=name["name"])
            half_spaces.append(h)
            items.append(Plane.from_half_space(h, friction=friction, **material))
    elif t == "sphere":
        items.append(
            Sphere(
                start + need("centre"),
                need("radius", None),
                friction=c.scalar(spec.friction, f"{where}.friction"),
                **material,
                **name,
            )
        )
    elif t == "box":
        items.append(
            Box(
                start + need("centre"),
                need("half_sizes"),
                friction=c.scalar(spec.friction, f"{where}.friction"),
                **material,
                **name,
            )
        )
    elif t == "guidance_line":
        cap = c.scalar(spec.max_force, f"{where}.max_force")
        items.append(
            GuidanceLine(start + need("point"), need("direction"), max_force=cap, **material, **name)
        )
    else:
        if not spec.points:
            raise ProblemFileError("a guidance_path needs points", file=c.file, field=f"{where}.points")
        points = [start + c.vector(p, 3, f"{where}.points[{j}]") for j, p in enumerate(spec.points)]
        cap = c.scalar(spec.max_force, f"{where}.max_force")
        items.append(GuidancePath(points, max_force=cap, **material, **name))


def build_haptic_loop(c: Context, rate: float | None = None, watchdog: float | None = 3.0):
    """The device, scene and loop a ``haptic_rendering`` problem describes: (loop, half-spaces).
    ``watchdog``: the loop's deadline in periods (None: none).

    Raises:
        ProblemFileError: naming the field of a bad shape, hand or option.
    """
    from ..haptics import HapticLoop, PassivityController, Scene, SimulatedDevice, UserHand

    r, i, o = c.robot, c.inputs, c.options
    q0 = c.q(i.q0, "inputs.q0")
    start = r.position(q0)
    h = i.hand
    path = tuple(tuple(c.vector(w, 4, f"inputs.hand.path[{k}]")) for k, w in enumerate(h.path))
    try:
        hand = UserHand(
            c.scalar(h.mass, "inputs.hand.mass"),
            c.scalar(h.stiffness, "inputs.hand.stiffness"),
            c.scalar(h.damping, "inputs.hand.damping"),
            path,
        )
        items, half_spaces = _haptic_items(c, start)
        device = SimulatedDevice(
            r,
            q0,
            hand=hand,
            encoder_counts=o.encoder_counts,
            velocity_cutoff=o.velocity_cutoff,
            substep=o.substep,
        )
        rate = o.rate if rate is None else rate
        pc = PassivityController(1.0 / rate, max_damping=o.max_damping) if o.passivity else None
        loop = HapticLoop(device, Scene(items), rate=rate, passivity=pc, watchdog=watchdog)
    except InputError as exc:
        field_name = exc.field or ""
        where = "inputs.hand" if field_name.startswith("hand") else "inputs.scene"
        raise ProblemFileError(
            exc.message, file=c.file, field=f"{where}: {field_name}", value=exc.value
        ) from None
    return loop, half_spaces


def _haptic_rendering(c: Context) -> Outcome:
    """The scene rendered for ``duration`` (non-realtime: deterministic), and with
    ``options.sweep`` the largest stable wall without and with the passivity controller.

    Results: ``proxy_min_distance`` (the proxy's smallest distance from any shape over the run
    [m]; ≥ 0: never inside), ``max_penetration`` [m], ``max_contacts`` (shapes touched at once:
    2 on an edge between shapes, 3 in a corner), ``touched`` (their names), ``spring_law_error``
    (over the ticks touching one undamped, frictionless shape, without a passivity controller, the largest
    ‖F − K (proxy − device)‖ [N]; ``spring_law_ticks`` of them), ``half_space_violation``
    (largest ``normal · proxy − offset`` of the open-core half-spaces [m]; ≤ 0: kept),
    ``fixture_distance`` (the device's final distance from the nearest guidance curve [m]),
    ``final_force`` [N], ``max_force`` [N], ``saturated_ticks``, ``energy_min`` [J] (the
    passivity observer, with ``passivity``), ``ticks``."""
    r, i, o = c.robot, c.inputs, c.options
    duration = c.scalar(i.duration, "inputs.duration")
    ticks = round(duration * o.rate)
    sweep_ks = None if o.sweep is None else c.vector(o.sweep, None, "options.sweep")
    total = ticks + (0 if sweep_ks is None else 2 * len(sweep_ks) * round(1.5 * o.rate))
    if duration <= 0 or total > MAX_HAPTIC_TICKS:
        raise ProblemFileError(
            f"asks for {total:,} servo ticks (duration × rate, and 1.5 s twice per swept stiffness); "
            f"between 1 and {MAX_HAPTIC_TICKS:,} are allowed",
            file=c.file,
            field="inputs.duration",
            value=i.duration,
        )
    loop, half_spaces = build_haptic_loop(c)
    scene = loop.scene
    run = loop.run(duration, realtime=False)
    shapes = scene.shapes
    distances = np.array([min((s.support(x)[2] for s in shapes), default=np.inf) for x in run.proxy])
    touched: set[str] = set()
    errors = []
    plain = loop.passivity is None  # the spring law holds for the proxy's own force
    proxy = loop.proxy
    # the active shapes per tick, again from the recorded proxy (the loop records only their count)
    for k in range(len(run.t)):
        if run.contacts[k] == 0:
            continue
        near = [s for s in shapes if s.support(run.proxy[k])[2] <= 10 * proxy.skin]
        touched.update(s.name for s in near)
        if len(near) == 1 and near[0].damping == 0 and near[0].friction == 0 and not scene.fixtures and plain:
            law = near[0].stiffness * (run.proxy[k] - run.position[k])
            errors.append(float(np.linalg.norm(run.force_desired[k] - law)))
    results = {
        "proxy_min_distance": float(distances.min()) if shapes else 0.0,
        "max_penetration": float(run.penetration.max()),
        "max_contacts": int(run.contacts.max()),
        "touched": sorted(touched),
        "spring_law_error": max(errors, default=0.0),
        "spring_law_ticks": len(errors),
        "final_force": run.forces[-1],
        "max_force": float(np.linalg.norm(run.forces, axis=1).max()),
        "saturated_ticks": int(np.sum(run.scale < 1)),
        "ticks": len(run.t),
    }
    units = {
        "proxy_min_distance": "m",
        "max_penetration": "m",
        "spring_law_error": "N",
        "final_force": "N",
        "max_force": "N",
    }
    if half_spaces:
        results["half_space_violation"] = max(
            float(np.max(run.proxy @ h.normal - h.offset)) for h in half_spaces
        )
        units["half_space_violation"] = "m"
    if scene.fixtures:
        p = run.position[-1]
        results["fixture_distance"] = min(float(np.linalg.norm(f.nearest(p)[0] - p)) for f in scene.fixtures)
        units["fixture_distance"] = "m"
    if loop.passivity is not None:
        results["energy_min"] = float(run.energy.min())
        results["pc_max_damping"] = float(run.pc_damping.max())
        units.update({"energy_min": "J", "pc_max_damping": "N·s/m"})
    series = {
        "t": run.t,
        "q": run.q[:: max(1, len(run.t) // 200)],
        "haptic_scene": scene,
        "proxy_path": run.proxy,
        "device_path": run.position,
        "haptic_force": run.force_desired,
        "haptic_penetration": run.penetration,
        "haptic_contacts": run.contacts,
    }
    if sweep_ks is not None:
        from ..haptics import UserHand, stiffness_sweep

        sweep = stiffness_sweep(
            r,
            c.q(i.q0, "inputs.q0"),
            sweep_ks,
            rate=o.rate,
            hand=UserHand(
                c.scalar(i.hand.mass, "inputs.hand.mass"),
                c.scalar(i.hand.stiffness, "inputs.hand.stiffness"),
                c.scalar(i.hand.damping, "inputs.hand.damping"),
            ),
            max_damping=o.max_damping,
            encoder_counts=o.encoder_counts,
            velocity_cutoff=o.velocity_cutoff,
            substep=o.substep,
            progress=c.progress,
        )
        results.update(
            {
                "sweep_stiffness": sweep.stiffness,
                "sweep_stable": [bool(x) for x in sweep.stable],
                "sweep_stable_with_pc": [bool(x) for x in sweep.stable_with_pc],
                "largest_stable_stiffness": sweep.largest_stable,
                "largest_stable_stiffness_with_pc": sweep.largest_stable_with_pc,
                "passivity_bound": sweep.passivity_bound,
            }
        )
        units.update(
            {
                "sweep_stiffness": "N/m",
                "largest_stable_stiffness": "N/m",
                "largest_stable_stiffness_with_pc": "N/m",
                "passivity_bound": "N/m",
            }
        )
        series["sweep"] = sweep
    return Outcome(results, units, series, c.joint_variables(run.q[0]))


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
    "force_capability": _force_capability,
    "haptic_rendering": _haptic_rendering,
}
