"""Runners of the forward model, the Jacobian and the closed-form IK."""

from __future__ import annotations

from typing import Any

import numpy as np

from ...errors import ProblemFileError
from ...singularity import DEFAULT_TOL, analyse
from .context import Context, Outcome, joint_unit


def _inverse(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid transform, ``[[Rᵀ, −Rᵀ p], [0, 1]]``."""
    out = np.eye(4)
    out[:3, :3] = T[:3, :3].T
    out[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return out


def run_forward_model(c: Context) -> Outcome:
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
    cf: Any = r.closed_form  # a family of the tool point where closed_form_target is "position"
    if r.closed_form_target == "position":
        results["closed_form_gap"] = float(np.max(np.abs(cf.position(r.params, q) - T[:3, 3])))
        units["closed_form_gap"] = "m"
        if hasattr(cf, "position_vector_loop"):
            results["vector_loop_position"] = cf.position_vector_loop(r.params, q)
            units["vector_loop_position"] = "m"
    return Outcome(results, units, {"q": q[None, :]}, c.joint_variables(q))


def run_jacobian(c: Context) -> Outcome:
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


def run_ik_closed_form(c: Context) -> Outcome:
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
