"""The open core: constrained steps against pink's box-only step, where each QP solver wins, pose IK
of the Puma 560 against the Robotics Toolbox, constrained full IK, and what thread safety costs.

Run: ``make bench`` or ``.venv/bin/python benchmarks/bench_open_core.py [N_POSES]``.
"""

from __future__ import annotations

import os

os.environ.setdefault("TOOLKIT_COMPILE", "sync")  # warm figures: the compiled code, built before timing

import json
import logging
import sys
import threading
import time
from pathlib import Path

import numpy as np
from peers import Pink, median_us
from scipy.spatial.transform import Rotation

import toolkit
from toolkit.fast import PerThread
from toolkit.ik.limits import HalfSpace, LinearJointLimit, default_constraints

ROOT = Path(__file__).resolve().parent.parent


def _loop(step, q0, targets, dt=1e-3):
    state = {"k": 0, "q": q0.copy()}

    def call():
        state["k"] = (state["k"] + 1) % len(targets)
        state["q"] = step(state["q"], targets[state["k"]], dt)

    return call


def steps() -> dict:
    """The PHANTOM's step: box only, and with a coupled limit and a keep-out plane, vs pink."""
    logging.disable(logging.WARNING)
    robot = toolkit.load_robot("phantom")
    q0 = np.array([0.0, 0.6, 0.7])
    centre = robot.position(q0)
    targets = [centre + 0.02 * np.array([np.cos(a), 0.0, np.sin(a)]) for a in np.linspace(0, 2 * np.pi, 1000)]
    rows = [
        LinearJointLimit([0, 1, 1], -np.inf, 1.35, name="parallelogram"),
        HalfSpace("tool", [0, 0, 1], 0.34),
    ]
    box = toolkit.DifferentialIK(robot)
    constrained = toolkit.DifferentialIK(robot, constraints=default_constraints(robot) + rows)
    calls = {
        "step, box only (enumeration)": _loop(lambda q, p, dt: box.step(q, p, dt).q, q0, targets),
        "step_fast, box only": _loop(lambda q, p, dt: box.step_fast(q, p, dt).copy(), q0, targets),
        "step, + LinearJointLimit + HalfSpace": _loop(
            lambda q, p, dt: constrained.step(q, p, dt).q, q0, targets
        ),
        "step_fast, + LinearJointLimit + HalfSpace": _loop(
            lambda q, p, dt: constrained.step_fast(q, p, dt).copy(), q0, targets
        ),
    }
    for solver in ("proxqp", "daqp"):
        calls[f"pink solve_ik, box only ({solver})"] = _loop(Pink(robot, solver).step, q0, targets)
    out = {name: median_us(fn) for name, fn in calls.items()}
    pink = min(out["pink solve_ik, box only (proxqp)"], out["pink solve_ik, box only (daqp)"])
    print(f"PHANTOM steps, 2 cm circle at 1 kHz ({constrained.qp_solver} with the rows):")
    for name, us in out.items():
        print(f"  {name:<46} {us:8.2f} µs   best pink / this = {pink / us:6.1f}×")
    return out


def crossover() -> dict:
    """step_fast with each in-graph solver, by number of joints (position task, box only)."""
    arms = {
        "phantom (3)": toolkit.load_robot("phantom"),
        "rrpr (4)": toolkit.load_robot("rrpr"),
        "arm5r (5)": toolkit.load_robot(ROOT / "tests" / "robots" / "arm5r.yaml"),
        "puma560 (6)": toolkit.load_robot("puma560"),
    }
    out: dict[str, dict[str, float]] = {}
    print("step_fast by in-graph solver (position task, joint and velocity limits):")
    for name, robot in arms.items():
        rng = np.random.default_rng(1)
        q0 = (robot.lower + robot.upper) / 2
        targets = [robot.position(q0) + rng.normal(0, 0.01, 3) for _ in range(200)]
        out[name] = {}
        for solver in ("enumerate", "active_set", "qrqp"):
            try:
                ik = toolkit.DifferentialIK(robot, solver=solver, escape=False)
            except toolkit.ToolkitError:
                continue
            out[name][solver] = median_us(
                _loop(lambda q, p, dt, ik=ik: ik.step_fast(q, p, dt).copy(), q0, targets)
            )
        print(f"  {name:<14} " + "   ".join(f"{k} {v:7.2f} µs" for k, v in out[name].items()))
    return out


def puma_pose_ik(n: int = 200) -> dict:
    """Pose IK of the Puma 560 on n random reachable poses from random starts, vs RTB's C++ ik_LM."""
    puma = toolkit.load_robot("puma560")
    rng = np.random.default_rng(2027)
    qs = rng.uniform(puma.lower, puma.upper, (n, 6))
    starts = rng.uniform(puma.lower, puma.upper, (n, 6))
    poses = [puma.fk(q) for q in qs]

    def good(T, q) -> bool:
        if q is None or not np.all(np.isfinite(q)) or not puma.within_limits(q, tol=1e-12):
            return False
        A = puma.fk(q)
        angle = Rotation.from_matrix(A[:3, :3] @ T[:3, :3].T).magnitude()
        return np.linalg.norm(A[:3, 3] - T[:3, 3]) <= 1e-9 and angle <= 1e-8

    def run(solve):
        ok, times = [], []
        for T, q0 in zip(poses, starts):
            t = time.perf_counter()
            q = solve(T, q0)
            times.append(time.perf_counter() - t)
            ok.append(good(T, q))
        return float(np.mean(ok)), float(np.median(times) * 1e6), float(np.mean(times) * 1e6)

    toolkit.solve_ik(puma, poses[0], starts[0])  # build and compile once
    rows = {"toolkit solve_ik": run(lambda T, q0: toolkit.solve_ik(puma, T, q0).q)}
    try:
        import roboticstoolbox as rtb

        ets = rtb.models.DH.Puma560().ets()
        for label, slimit in (("with 100 restarts", 100), ("without restarts", 1)):

            def rtb_solve(T, q0, slimit=slimit):
                sol = ets.ik_LM(T, q0=q0, ilimit=100, slimit=slimit, tol=1e-20, joint_limits=True)
                return np.asarray(sol.q) if sol.success or sol.residual < 1e-9 else np.asarray(sol.q)

            rows[f"RTB C++ ik_LM, {label}"] = run(rtb_solve)
    except ImportError:
        print("  (roboticstoolbox-python not installed: make bench)")
    print(f"Puma 560 pose IK, {n} random reachable poses from random starts (1e-9 m, 1e-8 rad, limits):")
    for name, (ok, med, mean) in rows.items():
        print(f"  {name:<34} {100 * ok:6.1f} %   median {med:8.1f} µs   mean {mean:8.1f} µs")
    return {
        name: {"success": ok, "median_us": med, "mean_us": mean} for name, (ok, med, mean) in rows.items()
    }


def constrained_ik(n: int = 1000) -> dict:
    """Full IK of the PHANTOM inside θ2 + θ3 ≤ 1.35 and under z ≤ 0.34 m, targets inside both."""
    robot = toolkit.load_robot("phantom")
    rows = [LinearJointLimit([0, 1, 1], -np.inf, 1.35), HalfSpace("tool", [0, 0, 1], 0.34)]
    cons = default_constraints(robot) + rows
    rng = np.random.default_rng(7)
    targets, starts = [], []
    while len(targets) < n:
        q = rng.uniform(robot.lower, robot.upper)
        if all(c.violation(robot, q) <= 0 for c in rows):
            targets.append(robot.position(q))
            starts.append(rng.uniform(robot.lower, robot.upper))
    ok, outside, times = 0, 0, []
    toolkit.solve_ik(robot, targets[0], starts[0], constraints=cons)
    for p, q0 in zip(targets, starts):
        t = time.perf_counter()
        r = toolkit.solve_ik(robot, p, q0, constraints=cons)
        times.append(time.perf_counter() - t)
        ok += r.converged
        outside += r.converged and any(c.violation(robot, r.q) > 1e-9 for c in rows)
    median = np.median(times) * 1e6
    print(
        f"PHANTOM full IK inside a coupled limit and under a plane, {n} targets inside both: "
        f"{100 * ok / n:.1f} % converged, {outside} outside a constraint, median {median:.1f} µs"
    )
    return {"success": ok / n, "outside": outside, "median_us": float(np.median(times) * 1e6)}


def thread_safety() -> dict:
    """What each way of sharing a step between threads costs per call, and the step itself."""
    local = PerThread(lambda: object())
    lock = threading.Lock()

    def with_lock():
        with lock:
            pass

    out = {
        "PerThread.get() (this toolkit)": median_us(local.get, 20000),
        "a Lock around the call": median_us(with_lock, 20000),
    }
    print("thread safety, per call: " + ", ".join(f"{k} {v * 1e3:.0f} ns" for k, v in out.items()))
    return out


def main(n: int = 200) -> dict:
    return {
        "open_core_steps_us": steps(),
        "solver_crossover_us": crossover(),
        "puma_pose_ik": puma_pose_ik(n),
        "constrained_ik": constrained_ik(),
        "thread_safety_us": thread_safety(),
    }


if __name__ == "__main__":
    out = main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
    if len(sys.argv) > 2:
        Path(sys.argv[2]).write_text(json.dumps(out, indent=2))
