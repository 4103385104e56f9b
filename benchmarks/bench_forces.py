"""allocate_force against a bare Pinocchio forward kinematics + frame Jacobian call.

Run: ``make bench`` or ``.venv/bin/python benchmarks/bench_forces.py``.
"""

from __future__ import annotations

import os

os.environ.setdefault("TOOLKIT_COMPILE", "sync")  # warm figures: the compiled code, built before timing

import numpy as np
import pinocchio as pin
from peers import median_us

import toolkit


def main() -> dict:
    robot = toolkit.load_robot("phantom")
    model = robot.pinocchio()
    data = model.createData()
    fid = model.getFrameId("tool")
    rng = np.random.default_rng(0)
    qs = rng.uniform(robot.lower, robot.upper, (1000, 3))
    feasible = [rng.normal(0, 0.3, 3) for _ in qs]
    saturating = [rng.normal(0, 8.0, 3) for _ in qs]
    state = {"k": 0}

    def cycle(fn, forces):
        def call():
            k = state["k"] = (state["k"] + 1) % len(qs)
            fn(qs[k], forces[k])

        return call

    def pinocchio_fk_jacobian(q, _):
        pin.framesForwardKinematics(model, data, q)
        pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)

    def pinocchio_statics(q, F):
        pin.framesForwardKinematics(model, data, q)
        J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
        return J.T @ F + pin.computeGeneralizedGravity(model, data, q)

    sat = sum(toolkit.allocate_force(robot, q, F).saturated for q, F in zip(qs, saturating))
    rows = {
        "Pinocchio FK + frame Jacobian": cycle(pinocchio_fk_jacobian, feasible),
        "Pinocchio FK + Jacobian + gravity, Jᵀ F + g": cycle(pinocchio_statics, feasible),
        "toolkit allocate_force (within limits)": cycle(
            lambda q, F: toolkit.allocate_force(robot, q, F), feasible
        ),
        f"toolkit allocate_force (saturating: {sat / 10:.0f} % of calls)": cycle(
            lambda q, F: toolkit.allocate_force(robot, q, F), saturating
        ),
        "toolkit allocate_force (saturating, solver='proxqp')": cycle(
            lambda q, F: toolkit.allocate_force(robot, q, F, solver="proxqp"), saturating
        ),
    }
    results = {name: median_us(fn) for name, fn in rows.items()}
    reference = results["Pinocchio FK + frame Jacobian"]
    print("force allocation, PHANTOM, random configurations:")
    for name, us in results.items():
        print(f"  {name:<52} {us:8.2f} µs   this/Pinocchio FK+J = {us / reference:5.1f}×")
    return {"allocate_force_us": results}


if __name__ == "__main__":
    main()
