"""PlaCo's differential IK step on the same PHANTOM (its URDF exported by the toolkit).

PlaCo 0.10 needs pin 3.8, so this runs in a venv of its own (``benchmarks/.venv-placo``):

    python3 -m venv benchmarks/.venv-placo
    benchmarks/.venv-placo/bin/pip install "pin==3.8.*" placo==0.10.2
    .venv/bin/toolkit export-urdf phantom -o benchmarks/results/phantom.urdf
    benchmarks/.venv-placo/bin/python benchmarks/bench_placo.py benchmarks/results/phantom.urdf

It times what one 1 kHz step costs in PlaCo: set q, update kinematics, move the position
target, solve (joint and velocity limits on), on the same 20 mm circle as bench_diffik.py.

``bench_placo.py URDF --pose FRAME q1,q2,…`` times a frame (pose) task instead, from the given
joint values, the frame's position moved on the 20 mm circle of ``bench_arms.py``.
"""

from __future__ import annotations

import sys
import time

import numpy as np
import placo


def main(urdf: str, calls: int = 3000) -> float:
    robot = placo.RobotWrapper(urdf, placo.Flags.ignore_collisions)
    solver = placo.KinematicsSolver(robot)
    solver.mask_fbase(True)
    solver.enable_joint_limits(True)
    solver.enable_velocity_limits(True)
    solver.dt = 1e-3
    names = ["theta1", "theta2", "theta3"]
    q0 = np.array([0.1, 0.7, 0.9])
    for name, value in zip(names, q0):
        robot.set_joint(name, value)
    robot.update_kinematics()
    centre = robot.get_T_world_frame("tool")[:3, 3].copy()
    task = solver.add_position_task("tool", centre)
    targets = [centre + 0.02 * np.array([np.cos(a), np.sin(a), 0.0]) for a in np.linspace(0, 2 * np.pi, 1000)]
    state_q = robot.state.q.copy()
    times = np.empty(calls)
    for k in range(calls + 50):
        t = time.perf_counter()
        robot.state.q = state_q
        robot.update_kinematics()
        task.target_world = targets[k % len(targets)]
        solver.solve(True)
        state_q = robot.state.q
        if k >= 50:
            times[k - 50] = time.perf_counter() - t
    us = float(np.median(times) * 1e6)
    print(f"  PlaCo 0.10 step (set q, update kinematics, solve)        {us:8.2f} µs")
    return us


def pose(urdf: str, frame: str, q0: list[float], calls: int = 3000) -> float:
    """The median time [µs] of one frame-task step (joint and velocity limits on)."""
    robot = placo.RobotWrapper(urdf, placo.Flags.ignore_collisions)
    solver = placo.KinematicsSolver(robot)
    solver.mask_fbase(True)
    solver.enable_joint_limits(True)
    solver.enable_velocity_limits(True)
    solver.dt = 1e-3
    for name, value in zip(list(robot.joint_names())[: len(q0)], q0):
        robot.set_joint(name, value)
    robot.update_kinematics()
    start = robot.get_T_world_frame(frame).copy()
    task = solver.add_frame_task(frame, start)
    task.configure(frame, "soft", 1.0, 1.0)
    targets = []
    for a in np.linspace(0, 2 * np.pi, 1000):
        T = start.copy()
        T[:3, 3] += 0.02 * np.array([np.cos(a) - 1, np.sin(a), 0.0])
        targets.append(T)
    state_q = robot.state.q.copy()
    times = np.empty(calls)
    for k in range(calls + 50):
        t = time.perf_counter()
        robot.state.q = state_q
        robot.update_kinematics()
        task.T_world_frame = targets[k % len(targets)]
        solver.solve(True)
        state_q = robot.state.q
        if k >= 50:
            times[k - 50] = time.perf_counter() - t
    return float(np.median(times) * 1e6)


if __name__ == "__main__":
    if "--pose" in sys.argv:
        at = sys.argv.index("--pose")
        print(pose(sys.argv[1], sys.argv[at + 1], [float(x) for x in sys.argv[at + 2].split(",")]))
    else:
        main(sys.argv[1])
