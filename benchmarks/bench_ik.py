"""solve_ik against pink iterated, IKPy and the Robotics Toolbox, on the same 1,000 PHANTOM targets.

Targets are tool points of random configurations within the limits; starts are other random
configurations within the limits. Success: within 1e-9 m of the target and within the limits.
"Elbow change" targets are those whose θ3 has the other sign than the start's (the path
crosses the θ3 = 0 singularity).

Run: ``make bench`` or ``.venv/bin/python benchmarks/bench_ik.py [N]``.
"""

from __future__ import annotations

import os

os.environ.setdefault("TOOLKIT_COMPILE", "sync")  # warm figures: the compiled code, built before timing

import json
import logging
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from peers import Pink, ikpy_chain, rtb_robot

import toolkit

TOL = 1e-9


def _run(name, solve, robot, targets, starts, elbow):
    ok = np.zeros(len(targets), bool)
    loose = np.zeros(len(targets), bool)
    times = np.zeros(len(targets))
    for k, (p, q0) in enumerate(zip(targets, starts)):
        t = time.perf_counter()
        q = solve(p, q0)
        times[k] = time.perf_counter() - t
        inside = q is not None and bool(np.all(np.isfinite(q))) and robot.within_limits(q, tol=1e-12)
        error = np.linalg.norm(robot.position(q) - p) if inside else np.inf
        ok[k], loose[k] = error <= TOL, error <= 1e-6
    row = {
        "success": float(ok.mean()),
        "success_1e-6": float(loose.mean()),
        "median_us": float(np.median(times) * 1e6),
        "success_elbow_change": float(ok[elbow].mean()) if elbow.any() else None,
    }
    print(
        f"  {name:<44} {100 * row['success']:6.1f} %  ({100 * row['success_1e-6']:5.1f} % at 1e-6 m)"
        f"  {row['median_us']:9.1f} µs   elbow change: {100 * row['success_elbow_change']:5.1f} % "
        f"of {int(elbow.sum())}"
    )
    return row


def main(n: int = 1000) -> dict:
    logging.disable(logging.WARNING)
    robot = toolkit.load_robot("phantom")
    rng = np.random.default_rng(2026)
    q_targets = rng.uniform(robot.lower, robot.upper, (n, 3))
    starts = rng.uniform(robot.lower, robot.upper, (n, 3))
    targets = [robot.position(q) for q in q_targets]
    elbow = np.sign(q_targets[:, 2]) != np.sign(starts[:, 2])
    toolkit.solve_ik(robot, targets[0])  # build and compile once
    toolkit.solve_ik(robot, targets[0], use_closed_form=False)

    def ours(p, q0):
        return toolkit.solve_ik(robot, p, q0, tol=TOL).q

    def ours_no_cf(p, q0):
        return toolkit.solve_ik(robot, p, q0, tol=TOL, use_closed_form=False).q

    pink = Pink(robot, "proxqp")

    def pink_iterated(p, q0, steps=200, dt=1.0):
        from pink.exceptions import NoSolutionFound

        q = q0.copy()
        for _ in range(steps):
            try:
                q = pink.step(q, p, dt)
            except NoSolutionFound:  # pink's QP failed: counted as a miss
                return None
            if np.linalg.norm(robot.position(q) - p) <= TOL:
                break
        return q

    rtb = rtb_robot(robot)
    ets = rtb.ets()
    mask = np.array([1, 1, 1, 0, 0, 0], float)

    def pose(p):
        T = np.eye(4)
        T[:3, 3] = p
        return T

    def rtb_cpp(p, q0, slimit=100):
        sol = ets.ik_LM(pose(p), q0=q0, mask=mask, joint_limits=True, tol=1e-20, ilimit=30, slimit=slimit)
        return np.asarray(sol[0])

    def rtb_python(p, q0):
        return np.asarray(rtb.ikine_LM(pose(p), q0=q0, mask=mask, joint_limits=True, tol=1e-20).q)

    with tempfile.TemporaryDirectory() as tmp:
        chain = ikpy_chain(robot, Path(tmp))

    def ikpy(p, q0):
        full = np.zeros(len(chain.links))
        full[np.array(chain.active_links_mask)] = q0
        out = chain.inverse_kinematics(p, initial_position=full)
        return out[np.array(chain.active_links_mask)]

    print(f"full IK on {n} random reachable PHANTOM targets, success within {TOL:g} m and the limits:")
    results = {
        "toolkit solve_ik": _run("toolkit solve_ik", ours, robot, targets, starts, elbow),
        "toolkit solve_ik (no closed-form restart)": _run(
            "toolkit solve_ik (no closed-form restart)", ours_no_cf, robot, targets, starts, elbow
        ),
        "RTB ETS.ik_LM (C++, 100 restarts)": _run(
            "RTB ETS.ik_LM (C++, 100 restarts)", rtb_cpp, robot, targets, starts, elbow
        ),
        "RTB ETS.ik_LM (C++, no restarts)": _run(
            "RTB ETS.ik_LM (C++, no restarts)",
            lambda p, q0: rtb_cpp(p, q0, slimit=1),
            robot,
            targets,
            starts,
            elbow,
        ),
    }
    m = min(n, 200)  # the slow peers on the first targets only
    results[f"pink iterated (proxqp), first {m}"] = _run(
        f"pink iterated (proxqp), first {m}", pink_iterated, robot, targets[:m], starts[:m], elbow[:m]
    )
    results[f"RTB ikine_LM (Python), first {m}"] = _run(
        f"RTB ikine_LM (Python), first {m}", rtb_python, robot, targets[:m], starts[:m], elbow[:m]
    )
    results[f"IKPy, first {m}"] = _run(f"IKPy, first {m}", ikpy, robot, targets[:m], starts[:m], elbow[:m])
    return {"ik": results}


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 and sys.argv[1].isdigit() else 1000
    out = main(n)
    if len(sys.argv) > 2:
        Path(sys.argv[2]).write_text(json.dumps(out, indent=2))
