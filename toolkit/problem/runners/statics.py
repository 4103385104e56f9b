"""Runners of statics, gravity and the force capability."""

from __future__ import annotations

from typing import Any, cast

import numpy as np

from ...forces import allocate_force
from ...haptics import capability_slice, force_capability
from .context import Context, Outcome, effort_unit


def run_statics(c: Context) -> Outcome:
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


def run_gravity(c: Context) -> Outcome:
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
            np.max(np.abs(cast(Any, r.closed_form).gravity(r.params, q) - results["tau"]))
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


def run_force_capability(c: Context) -> Outcome:
    """:func:`toolkit.force_capability` at q: the polytope (vertices, half-spaces), the largest
    force along each of ``directions`` (``max_force``, in order; 1e300 stands for unbounded,
    along a lost direction), the isotropic and (when bounded) peak forces,
    the force ellipsoid's radii; with ``slice``, the isotropic force's map (its largest and
    smallest value over the reachable points, and the reachable fraction). Variables: the
    joint names."""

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
    series: dict[str, Any] = {
        "q": q[None, :],
        "capability_vertices": cap.vertices,
        "capability_position": r.position(q),
    }
    if i.slice is not None:
        sl = i.slice
        where = "inputs.slice"
        m = capability_slice(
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
        series["capability_slice"] = m
    return Outcome(results, units, series, c.joint_variables(q))
