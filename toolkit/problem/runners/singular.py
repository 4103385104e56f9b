"""Runners of the singularity at a configuration and of the singular set."""

from __future__ import annotations

import numpy as np

from ...singular_sets import singular_set
from ...singularity import singularity
from .context import Context, Outcome, joint_unit


def run_singularity(c: Context) -> Outcome:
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


def run_singular_set(c: Context) -> Outcome:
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
