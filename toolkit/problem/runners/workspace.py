"""The runner of the workspace and its boundary."""

from __future__ import annotations

from typing import Any

import numpy as np

from ...errors import ProblemFileError
from ...ik import solve_ik
from .context import Context, Outcome


def run_workspace(c: Context) -> Outcome:
    r, i = c.robot, c.inputs
    centre = c.vector(i.centre, 3, "inputs.centre")
    rng = np.random.default_rng(c.options.seed)
    qs = rng.uniform(r.lower, r.upper, size=(i.samples, r.dof))
    points = np.zeros((len(qs), 3))
    for k, q in enumerate(qs):
        if k % 2000 == 0:
            c.progress(k, len(qs))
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
    family: Any = r.closed_form  # the workspace kind needs a family of the tool point
    for k, values in enumerate(i.boundary_q):
        p = r.position(c.q(values, f"inputs.boundary_q[{k}]"))
        d = float(np.linalg.norm(p - centre))
        u = (p - centre) / d
        distance.append(d)
        farther.append(bool(family.ik(r.params, centre + (d + step) * u)))
        nearer.append(bool(family.ik(r.params, centre + (d - step) * u)))
    return {"boundary_distance": np.array(distance), "farther_reachable": farther, "nearer_reachable": nearer}
