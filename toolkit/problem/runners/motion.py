"""Runners of the QP IK and of tracking, and the constraint rows they report."""

from __future__ import annotations

from collections.abc import Sequence
from typing import cast

import numpy as np

from ...errors import ProblemFileError
from ...ik import DifferentialIK, solve_ik
from ...ik.diffik import MIN_DT
from ...ik.limits import Constraint, HalfSpace, LinearJointLimit, default_constraints
from ...singularity import singularity
from .context import Context, Outcome, joint_unit

MAX_TRACKING_STEPS = 1_000_000
"""Most steps a tracking problem may ask for (duration / dt)."""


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


def _bound(c: Context, value: str | float, where: str) -> float:
    """A bound of a constraint row: a number, an expression, or ±inf (``.inf``, ``"inf"``)."""
    if isinstance(value, float) and np.isinf(value):
        return value
    if isinstance(value, str) and value.strip() in ("inf", "+inf", "-inf"):
        return -np.inf if value.strip().startswith("-") else np.inf
    return c.scalar(value, where)


def _file_constraints(c: Context) -> list:
    """The robot's own limits (``default_constraints``) and the file's ``options.constraints``."""
    made: list[LinearJointLimit | HalfSpace] = []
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


def _constraint_rows(
    c: Context, constraints: Sequence[Constraint], qs: np.ndarray, dt: float | None = None
) -> list[tuple]:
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
            band = 1e-6 + (0.0 if dt is None else 2 * cast(float, HalfSpace.margin(c.robot, dt)))
            gap, near = values, np.abs(values) / band * 1e-6
        else:
            continue
        rows.append((con, gap, near <= 1e-6))
    return rows


def _constraint_results(
    c: Context, constraints: Sequence[Constraint], qs: np.ndarray, dt: float | None = None
) -> dict:
    """For checks: the largest violation of each row constraint over the iterates qs and the
    fraction of them on its boundary (:func:`_constraint_rows`)."""
    rows = _constraint_rows(c, constraints, qs, dt)
    if not rows:
        return {}
    return {
        "constraint_violation": [float(max(gap.max(), 0.0)) for _, gap, _ in rows],
        "constraint_active_fraction": [float(np.mean(on)) for _, _, on in rows],
    }


def run_ik_qp(c: Context) -> Outcome:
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


def _circle(c: Context, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """The file's circle, sampled: (t [s], tool targets (steps, 3) [m, world], dt [s]); it starts
    at the tool point of q unless ``centre_q`` places it."""
    r, i = c.robot, c.inputs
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
    steps = int(round(duration / dt))
    t = np.arange(steps) * dt
    targets = centre + radius * (
        np.cos(2 * np.pi * t / period)[:, None] * e1 + np.sin(2 * np.pi * t / period)[:, None] * e2
    )
    return t, targets, dt


def run_tracking(c: Context) -> Outcome:
    """The tool point along the file's circle by :class:`toolkit.DifferentialIK` steps, within the
    robot's and the file's constraints: its errors [m], limits, σ_min and constraint rows."""
    r, i, o = c.robot, c.inputs, c.options
    q = c.q(i.q0, "inputs.q0")
    t, targets, dt = _circle(c, q)
    steps, duration = len(t), float(c.scalar(i.duration, "inputs.duration"))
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
    qs, errors, sigmas = np.zeros((steps, r.dof)), np.zeros(steps), np.zeros(steps)
    statuses: dict[str, int] = {}
    for k in range(steps):
        if k % 200 == 0:
            c.progress(k, steps)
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


def _binding(c: Context, constraints: Sequence[Constraint], qs: np.ndarray, dt: float) -> dict:
    """For the figure: each row constraint and, per step, whether it binds."""
    rows = _constraint_rows(c, constraints, qs, dt)
    return {"constraints": [con for con, _, _ in rows], "constraint_active": [on for _, _, on in rows]}
