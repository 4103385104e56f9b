"""Real arms: the UR5 and the Panda of example-robot-data (tests/robots/, meshes removed), the
toolkit against PlaCo (its own venv: ``make bench-placo``) and pink, in one run.

Run: ``.venv/bin/python benchmarks/bench_arms.py`` (``make bench`` runs it too).

- **step**: one differential-IK step of a pose task on the tool frame, joint and velocity
  limits on, the frame's position moved on a 20 mm circle at 1 kHz; the toolkit's public
  ``step`` and ``step_fast``, PlaCo's frame task (set q, update kinematics, solve) and pink's
  ``solve_ik`` (DAQP). The PlaCo figure is the median of ``PLACO_RUNS`` runs of its own, made
  between the toolkit's.
- **pose IK**: ``solve_ik`` at its default tolerances against the Robotics Toolbox's C++
  ``ik_LM`` with its default searches (100, joint limits on) and ``tol=1e-13`` (its default,
  1e-6 on ½|e|², stops 1.4 mm away) on the same URDF, poses of random
  configurations within the limits from random starts; an answer counts when Pinocchio's FK of
  it is within 1e-6 m and 1e-5 rad of the pose and it is within the limits.
"""

from __future__ import annotations

import os

os.environ.setdefault("TOOLKIT_COMPILE", "sync")  # warm figures: the compiled code, built before timing

import argparse
import json
import logging
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from peers import median_us

import toolkit
from toolkit.batch import kinematics_batch, solve_ik_batch
from toolkit.ik.tasks import PoseTask

HERE = Path(__file__).resolve().parent
ROBOTS = HERE.parent / "tests" / "robots"
ARMS = {
    "ur5": ("tool0", [0.1, -1.2, 1.5, -0.8, 1.4, 0.3]),
    "panda": ("panda_hand", [0.1, -0.4, 0.1, -2.0, 0.1, 1.8, 0.5]),
}
PLACO_RUNS = 3
DT = 1e-3


def circle(T0: np.ndarray, n: int = 1000) -> list[np.ndarray]:
    """Poses of T0's orientation, their origins on a 20 mm circle through T0's."""
    out = []
    for a in np.linspace(0, 2 * np.pi, n):
        T = T0.copy()
        T[:3, 3] += 0.02 * np.array([np.cos(a) - 1, np.sin(a), 0.0])
        out.append(T)
    return out


def loop(step, q0: np.ndarray, targets: list[np.ndarray]):
    """A call that makes the next step along the circle from the last q."""
    state = {"k": 0, "q": q0.copy()}

    def call():
        state["k"] = (state["k"] + 1) % len(targets)
        state["q"] = step(state["q"], targets[state["k"]])

    return call


def placo_step(name: str, frame: str, q0: list[float]) -> float | None:
    """PlaCo's frame-task step [µs] in its venv, or None without it."""
    python = HERE / ".venv-placo" / "bin" / "python"
    if not python.exists():
        return None
    command = [str(python), str(HERE / "bench_placo.py"), str(ROBOTS / f"{name}.urdf"), "--pose", frame]
    done = subprocess.run([*command, ",".join(map(str, q0))], capture_output=True, text=True, timeout=600)
    return float(done.stdout.split()[-1]) if done.returncode == 0 else None


class PinkPose:
    """pink's solve_ik with a FrameTask (position and orientation cost 1) on the same URDF."""

    def __init__(self, robot: toolkit.Robot, frame: str) -> None:
        import pink
        from pink.tasks import FrameTask

        self.pink, self.frame = pink, frame
        self.model = robot.pinocchio()
        self.task = FrameTask("tool", position_cost=1.0, orientation_cost=1.0)
        self.conf = pink.Configuration(self.model, self.model.createData(), np.zeros(robot.dof))

    def step(self, q: np.ndarray, T: np.ndarray) -> np.ndarray:
        import pinocchio as pin

        self.conf.update(q)
        self.task.set_target(pin.SE3(T[:3, :3].copy(), T[:3, 3].copy()))
        v = self.pink.solve_ik(self.conf, [self.task], DT, solver="daqp", safety_break=False)
        return q + v * DT


def steps(name: str) -> dict[str, float]:
    """The step times [µs] of one arm."""
    frame, q0 = ARMS[name]
    robot = toolkit.load_robot(ROBOTS / f"{name}.urdf", tool=frame)
    q = np.array(q0)
    targets = circle(robot.fk(q))
    ik = toolkit.DifferentialIK(robot, [PoseTask("tool")])
    rows = {
        "toolkit step": loop(lambda q, T: ik.step(q, T, DT).q, q, targets),
        "toolkit step_fast": loop(lambda q, T: ik.step_fast(q, T, DT).copy(), q, targets),
    }
    try:
        rows["pink solve_ik (daqp)"] = loop(PinkPose(robot, frame).step, q, targets)
    except ImportError:
        pass
    results: dict[str, list[float]] = {label: [] for label in rows}
    placo: list[float] = []
    for _ in range(PLACO_RUNS):  # interleaved: the machine's drift hits both alike
        for label, call in rows.items():
            results[label].append(median_us(call, calls=2000))
        found = placo_step(name, frame, q0)
        if found is not None:
            placo.append(found)
    out = {label: statistics.median(values) for label, values in results.items()}
    if placo:
        out["PlaCo frame task"] = statistics.median(placo)
    return out


class Checker:
    """Whether an answer reaches a pose: Pinocchio's FK of the same URDF, 1e-6 m and 1e-5 rad,
    within the limits."""

    def __init__(self, robot: toolkit.Robot, name: str, frame: str) -> None:
        import pinocchio as pin

        self.pin, self.robot = pin, robot
        self.model = pin.buildModelFromUrdf(str(ROBOTS / f"{name}.urdf"))
        self.data, self.fid = self.model.createData(), self.model.getFrameId(frame)
        self.index = [self.model.joints[self.model.getJointId(j)].idx_q for j in robot.joint_names]

    def __call__(self, q, T: np.ndarray) -> bool:
        if q is None or not np.all(np.isfinite(q)) or not self.robot.within_limits(q, tol=1e-12):
            return False
        full = self.pin.neutral(self.model)
        full[self.index] = q
        self.pin.framesForwardKinematics(self.model, self.data, full)
        A = self.data.oMf[self.fid]
        angle = np.linalg.norm(self.pin.log3(A.rotation.T @ T[:3, :3]))
        return bool(np.linalg.norm(A.translation - T[:3, 3]) <= 1e-6 and angle <= 1e-5)


def pose_ik(name: str, n: int) -> dict[str, dict[str, float]]:
    """Success and median, mean and p95 times [µs] of the toolkit's and the Toolbox's pose IK."""
    frame, _ = ARMS[name]
    robot = toolkit.load_robot(ROBOTS / f"{name}.urdf", tool=frame)
    rng = np.random.default_rng(2028)
    poses = [robot.fk(q) for q in rng.uniform(robot.lower, robot.upper, (n, robot.dof))]
    starts = rng.uniform(robot.lower, robot.upper, (n, robot.dof))
    good = Checker(robot, name, frame)
    solvers = {"toolkit solve_ik": lambda T, q0: toolkit.solve_ik(robot, T, q0).q}
    try:
        import roboticstoolbox as rtb

        ets = rtb.Robot.URDF(str(ROBOTS / f"{name}.urdf")).ets(end=frame)
        solvers["Toolbox C++ ik_LM"] = lambda T, q0: np.asarray(  # E = ½|e|² ≤ 1e-13: |e| ≤ 4.5e-7
            ets.ik_LM(T, q0=q0, joint_limits=True, tol=1e-13)[0]
        )
    except ImportError:
        print("  (roboticstoolbox-python not installed: make bench)")
    solvers["toolkit solve_ik"](poses[0], starts[0])  # build and compile once
    out = {}
    for label, solve in solvers.items():
        ok, times = [], []
        for T, q0 in zip(poses, starts):
            t = time.perf_counter()
            q = solve(T, q0)
            times.append(time.perf_counter() - t)
            ok.append(good(q, T))
        us = np.array(times) * 1e6
        out[label] = {
            "success": float(np.mean(ok)),
            "median_us": float(np.median(us)),
            "mean_us": float(np.mean(us)),
            "p95_us": float(np.percentile(us, 95)),
        }
    return out


def batch_vs_loop(name: str, n: int) -> dict[str, dict[str, float]]:
    """``solve_ik_batch`` against the loop of ``solve_ik`` on n poses and on their n tool points,
    from the same random starts: µs per target, the ratio and how far the answers differ."""
    frame, _ = ARMS[name]
    robot = toolkit.load_robot(ROBOTS / f"{name}.urdf", tool=frame)
    rng = np.random.default_rng(2029)
    poses = kinematics_batch(robot, rng.uniform(robot.lower, robot.upper, (n, robot.dof)), "fk")["fk"]
    starts = rng.uniform(robot.lower, robot.upper, (n, robot.dof))
    out = {}
    for kind, targets in (("poses", poses), ("positions", np.ascontiguousarray(poses[:, :3, 3]))):
        solve_ik_batch(robot, targets[:136], starts[:136])  # build and compile once: chunks of 128 and 8
        t = time.perf_counter()
        batch = solve_ik_batch(robot, targets, starts)
        batch_s = time.perf_counter() - t
        t = time.perf_counter()
        loop = [toolkit.solve_ik(robot, target, q0) for target, q0 in zip(targets, starts)]
        loop_s = time.perf_counter() - t
        statuses = batch.status_names()
        differ = sum(
            (b != r.status) or (i != r.iterations) for b, i, r in zip(statuses, batch.iterations, loop)
        )
        out[kind] = {
            "batch_us": batch_s / n * 1e6,
            "loop_us": loop_s / n * 1e6,
            "speedup": loop_s / batch_s,
            "converged": float(batch.converged.mean()),
            "max_dq": max(float(np.abs(batch.q[k] - r.q).max()) for k, r in enumerate(loop)),
            "rows_differing": int(differ),
        }
    return out


def closed_form(name: str, n: int) -> dict[str, float] | None:
    """``robot.ik(T)`` on n poses of random configurations: median and mean time [µs], the mean,
    least and most solutions, and how often the configuration is among them (modulo 2π); None
    without a closed form of the pose."""
    frame, _ = ARMS[name]
    robot = toolkit.load_robot(ROBOTS / f"{name}.urdf", tool=frame)
    if robot.closed_form_target != "pose":
        return None
    rng = np.random.default_rng(2030)
    qs = rng.uniform(robot.lower, robot.upper, (n, robot.dof))
    poses = kinematics_batch(robot, qs, "fk")["fk"]
    robot.ik(poses[0])  # build and compile once
    times, counts, found = [], [], 0
    for q, T in zip(qs, poses):
        t = time.perf_counter()
        solutions = robot.ik(T)
        times.append(time.perf_counter() - t)
        counts.append(len(solutions))
        found += any(float(np.abs((s - q + np.pi) % (2 * np.pi) - np.pi).max()) <= 1e-9 for s in solutions)
    us = np.array(times) * 1e6
    return {
        "median_us": float(np.median(us)),
        "mean_us": float(np.mean(us)),
        "solutions_mean": float(np.mean(counts)),
        "solutions_min": int(min(counts)),
        "solutions_max": int(max(counts)),
        "configuration_found": found / n,
    }


PARTS = ("step", "pose-ik", "batch", "closed-form")


def _print_steps(results: dict) -> None:
    print("real arms: pose-task step, 20 mm circle, dt = 1 ms (medians, µs)")
    for name in ARMS:
        found = steps(name)
        results["arms_step_us"][name] = found
        placo = found.get("PlaCo frame task")
        for label, us in found.items():
            ratio = f"   PlaCo/this = {placo / us:5.2f}×" if placo else ""
            print(f"  {name:6} {label:<24} {us:8.2f} µs{ratio}")


def _print_pose_ik(results: dict, n: int) -> None:
    print(f"real arms: pose IK, {n} poses of random configurations from random starts (1e-6 m, 1e-5 rad)")
    for name in ARMS:
        found = pose_ik(name, n)
        results["arms_pose_ik"][name] = found
        for label, row in found.items():
            print(
                f"  {name:6} {label:<20} {100 * row['success']:6.1f} %   median {row['median_us']:8.1f}"
                f"   mean {row['mean_us']:8.1f}   p95 {row['p95_us']:9.1f} µs"
            )


def _print_batch(results: dict, n: int) -> None:
    print(f"real arms: solve_ik_batch against the loop of solve_ik, {n} targets from random starts")
    for name in ARMS:
        found = batch_vs_loop(name, n)
        results["arms_batch"][name] = found
        for kind, row in found.items():
            print(
                f"  {name:6} {kind:<10} batch {row['batch_us']:8.1f} µs   loop {row['loop_us']:8.1f} µs"
                f"   {row['speedup']:5.2f}×   {100 * row['converged']:6.2f} % converged   max |Δq| "
                f"{row['max_dq']:.1e}, {row['rows_differing']} rows differing"
            )


def _print_closed_form(results: dict, n: int) -> None:
    print(f"real arms: closed-form pose IK robot.ik(T), {n} poses of random configurations")
    for name in ARMS:
        row = closed_form(name, n)
        results["arms_closed_form"][name] = row
        if row is None:
            print(f"  {name:6} no closed form of the pose (not a 6R arm of a known class)")
            continue
        print(
            f"  {name:6} median {row['median_us']:7.1f} µs   mean {row['mean_us']:7.1f} µs   solutions "
            f"{row['solutions_mean']:.2f} ({row['solutions_min']}–{row['solutions_max']})   "
            f"configuration among them {100 * row['configuration_found']:.2f} %"
        )


def main(n: int = 500, batch: int = 2000, closed: int = 1000, parts: tuple[str, ...] = PARTS) -> dict:
    """Run the ``parts`` (of PARTS) with n pose-IK poses, ``batch`` batch targets and ``closed``
    closed-form poses per arm; print each table and return the results."""
    logging.disable(logging.WARNING)  # pink logs each step that leaves a joint limit
    results: dict[str, dict] = {
        "arms_step_us": {},
        "arms_pose_ik": {},
        "arms_batch": {},
        "arms_closed_form": {},
    }
    if "step" in parts:
        _print_steps(results)
    if "pose-ik" in parts:
        _print_pose_ik(results, n)
    if "batch" in parts:
        _print_batch(results, batch)
    if "closed-form" in parts:
        _print_closed_form(results, closed)
    return results


def _arguments() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--poses", type=int, default=500, help="pose-IK poses per arm (default 500)")
    parser.add_argument(
        "--batch", type=int, default=2000, help="batch targets per arm and kind (default 2000)"
    )
    parser.add_argument("--closed-form", type=int, default=1000, help="closed-form poses (default 1000)")
    parser.add_argument("--parts", default=",".join(PARTS), help=f"comma-separated, of {', '.join(PARTS)}")
    parser.add_argument("--json", metavar="OUT", help="also write the results to OUT")
    return parser.parse_args()


if __name__ == "__main__":
    args = _arguments()
    unknown = set(args.parts.split(",")) - set(PARTS)
    if unknown:
        sys.exit(f"bench_arms: error: --parts: unknown {', '.join(sorted(unknown))} (of {', '.join(PARTS)})")
    found = main(args.poses, args.batch, args.closed_form, tuple(args.parts.split(",")))
    if args.json:
        Path(args.json).write_text(json.dumps(found, indent=2))
