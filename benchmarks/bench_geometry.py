"""Collision geometry (issue 23): the UR5's pose step with 8 collision pairs active against pink's
with its collision barrier, collision-free tracking on the UR5 and the Panda, and the haptic mesh.

Run on a quiet machine: ``.venv/bin/python benchmarks/bench_geometry.py [runs]``.

- **step**: one differential-IK step of a pose task on the UR5's tool (joint and velocity
  limits on), its position moved on a 20 mm circle at 1 kHz, with the 8 capsules of
  ``tests/robots/ur5_capsules.yaml`` kept from a sphere 0.25 m below the tool: 8 rows, all
  active (detection distance 10 m). The toolkit's ``step`` and ``step_fast`` (coal's distances
  at q, then the compiled step) against pink's ``solve_ik`` (DAQP) with a FrameTask and a
  ``SelfCollisionBarrier`` of dimension 8 on the same Pinocchio model and the same geometry
  model (the 8 link–sphere pairs). mink (``CollisionAvoidanceLimit`` on MuJoCo) is the issue's
  first anchor; it is used when ``mink`` and ``mujoco`` import, which they do not in this venv.
- **tracking**: the runs of ``tests/test_avoidance.py`` (40 steps at dt = 2 ms from a
  collision-free start toward a target behind a sphere or a capsule 1–3 cm beyond the tool's
  shapes), ``runs`` per arm: a run succeeds when no step fails and no step ends with a pair
  closer than ``min_distance − 1e-6 m``; violations count the steps that do.
- **haptic mesh**: the haptic loop at 1 kHz (realtime, ``HAPTIC_SECONDS``) on the simulated
  Omni, its hand pressing 8 mm into a 5,000-triangle torus (``tests/meshes/make_torus.py``,
  100 × 25 quads) and sliding along it: the tick's work p50 and p99 (read, proxy, allocation,
  command, and the simulated arm's own integration), the overruns (no watchdog: a busy
  machine's late ticks are counted, not fatal); then the same loop on the plane tangent to
  the tube there, for the share of the tick that is not the mesh's.
"""

from __future__ import annotations

import os

os.environ.setdefault("TOOLKIT_COMPILE", "sync")  # warm figures: the compiled code, built before timing

import importlib.util
import json
import logging
import statistics
import sys
from pathlib import Path

import numpy as np
from bench_arms import circle, loop
from peers import median_us

import toolkit
from toolkit.geometry import Capsule, Sphere
from toolkit.haptics import HapticLoop, Mesh, Plane, Scene, SimulatedDevice, UserHand
from toolkit.ik.limits import default_constraints
from toolkit.ik.tasks import PoseTask

ROBOTS = Path(__file__).resolve().parent.parent / "tests" / "robots"
DT = 1e-3
Q_UR5 = np.array([0.1, -1.2, 1.5, -0.8, 1.4, 0.3])
D_MIN = 0.01
ROUNDS = 3
HAPTIC_SECONDS = 10.0


class PinkBarrier:
    """pink's solve_ik: a FrameTask and a SelfCollisionBarrier over the scene's geometry model."""

    def __init__(self, robot: toolkit.Robot, scene) -> None:
        import pink
        from pink.barriers import SelfCollisionBarrier
        from pink.tasks import FrameTask

        self.pink = pink
        self.model = robot.pinocchio()
        geometry = scene.geometry_model.copy()
        self.task = FrameTask("tool", position_cost=1.0, orientation_cost=1.0)
        self.barrier = SelfCollisionBarrier(len(scene.pairs), gain=1.0, d_min=D_MIN)
        self.conf = pink.Configuration(
            self.model, self.model.createData(), Q_UR5.copy(), collision_model=geometry
        )

    def step(self, q: np.ndarray, T: np.ndarray) -> np.ndarray:
        import pinocchio as pin

        self.conf.update(q)
        self.task.set_target(pin.SE3(T[:3, :3].copy(), T[:3, 3].copy()))
        v = self.pink.solve_ik(
            self.conf, [self.task], DT, solver="daqp", barriers=[self.barrier], safety_break=False
        )
        return q + v * DT


def steps() -> dict[str, float]:
    """Median step times [µs] on the UR5 with 8 active pairs, interleaved over ROUNDS rounds."""
    robot = toolkit.load_robot(ROBOTS / "ur5_capsules.yaml")
    targets = circle(robot.fk(Q_UR5))
    ball = Sphere(0.05, robot.position(Q_UR5) + [0.0, 0.0, -0.25])
    avoid = toolkit.CollisionAvoidance([("robot", ball)], D_MIN, detection_distance=10.0, max_pairs=8)
    ik = toolkit.DifferentialIK(robot, [PoseTask("tool")], [*default_constraints(robot), avoid])
    plain = toolkit.DifferentialIK(robot, [PoseTask("tool")])
    scene = avoid.scene(robot)
    assert len(scene.pairs) == 8 and scene.distances(Q_UR5).distance.min() > D_MIN
    rows = {
        "toolkit step, 8 pairs": loop(lambda q, T: ik.step(q, T, DT).q, Q_UR5, targets),
        "toolkit step_fast, 8 pairs": loop(lambda q, T: ik.step_fast(q, T, DT).copy(), Q_UR5, targets),
        "toolkit step_fast, no pairs": loop(lambda q, T: plain.step_fast(q, T, DT).copy(), Q_UR5, targets),
        "coal distances alone (8)": lambda: scene.query(Q_UR5),
    }
    try:
        rows["pink solve_ik + barrier (daqp)"] = loop(PinkBarrier(robot, scene).step, Q_UR5, targets)
    except ImportError:
        print("  (pin-pink not installed)")
    results: dict[str, list[float]] = {label: [] for label in rows}
    for _ in range(ROUNDS):
        for label, call in rows.items():
            results[label].append(median_us(call, calls=2000))
    return {label: statistics.median(values) for label, values in results.items()}


def _start(robot, scene, rng, ball, bar, run: int) -> tuple[np.ndarray, np.ndarray]:
    """A collision-free start and a target behind the near obstacle (the test's setting)."""
    while True:
        q = rng.uniform(robot.lower, robot.upper) * 0.9
        p, u = robot.position(q), rng.normal(size=3)
        u /= np.linalg.norm(u)
        radius, gap = rng.uniform(0.03, 0.08), rng.uniform(0.012, 0.03)
        near, far = (ball, bar) if run % 2 == 0 else (bar, ball)
        if near is ball:
            ball.radius = radius
        near.pose = p + u * (0.05 + radius + gap)
        far.pose = p - u * 2.0
        if scene.closest(q) > 0.012:
            return q, p + u * (0.1 + 2 * radius + gap)


def tracking(name: str, runs: int, steps_per_run: int = 40) -> dict[str, float]:
    """Success rate, violating steps and the worst distance of ``runs`` tracking runs."""
    robot = toolkit.load_robot(ROBOTS / f"{name}_capsules.yaml")
    rng = np.random.default_rng(2023)
    ball, bar = Sphere(0.05, (1.0, 1.0, 1.0)), Capsule(0.03, 0.15, (1.0, -1.0, 1.0))
    avoid = toolkit.CollisionAvoidance([("robot", [ball, bar])], D_MIN, detection_distance=0.05)
    ik = toolkit.DifferentialIK(robot, constraints=[*default_constraints(robot), avoid])
    scene = avoid.scene(robot)
    good, violations, failed, worst = 0, 0, 0, np.inf
    for run in range(runs):
        q, target = _start(robot, scene, rng, ball, bar, run)
        ok = True
        for _ in range(steps_per_run):
            step = ik.step(q, target, 2e-3)
            q, d = step.q, scene.closest(step.q)
            worst = min(worst, d)
            bad = d < D_MIN - 1e-6
            violations += bad
            failed += step.status == "failed"
            ok = ok and not bad and step.status != "failed"
        good += ok
    return {"success": good / runs, "violations": violations, "failed": failed, "worst_m": worst}


def haptic_mesh(seconds: float = HAPTIC_SECONDS, shape: str = "mesh") -> dict[str, float]:
    """The haptic loop's tick work [µs] on the simulated Omni pressing a 5,000-triangle torus
    (``shape="plane"``: the plane tangent to the tube's top there, the same hand path)."""
    sys.path.insert(0, str(ROBOTS.parent / "meshes"))
    from make_torus import torus

    robot = toolkit.load_robot("omni")
    q0 = np.array([0.0, 0.6, 0.4])
    path = [(0.0, 0.0, 0.0, 0.0)]
    for k in range(int(seconds) + 1):  # press in, slide 2 cm along the tube and back, again
        path += [(k + 0.3, 0.0, 0.0, -0.008), (k + 0.6, 0.0, 0.02, -0.008), (k + 1.0, 0.0, 0.0, 0.0)]
    device = SimulatedDevice(robot, q0, hand=UserHand(path=tuple(path)), velocity_cutoff=50.0)
    p0 = device.tool_position()
    vertices, faces = torus(0.06, 0.02, 100, 25)
    centre = p0 - [0.06, 0.0, 0.02 + 0.002]  # the tube's top 2 mm under the tool, along y there
    if shape == "mesh":
        solid = Mesh((vertices, faces), stiffness=500.0, friction=0.3, pose=centre)
        assert len(solid.faces) == 5000
    else:
        solid = Plane((0.0, 0.0, 1.0), p0[2] - 0.002, stiffness=500.0, friction=0.3)
    result = HapticLoop(device, Scene([solid]), rate=1000.0, watchdog=None).run(seconds, realtime=True)
    t = result.timing
    contact = float(np.mean(np.linalg.norm(result.forces, axis=1) > 0))
    return {
        "work_p50_us": t.work_p50 * 1e6,
        "work_p99_us": t.work_p99 * 1e6,
        "p99_us": t.p99 * 1e6,
        "overruns": t.overruns,
        "ticks": t.ticks,
        "in_contact": contact,
    }


def main(runs: int = 1000) -> dict:
    logging.disable(logging.WARNING)  # pink logs each step that leaves a joint limit
    results: dict = {"geometry_step_us": steps(), "geometry_tracking": {}}
    for name in ("ur5", "panda"):
        results["geometry_tracking"][name] = tracking(name, runs)
    results["geometry_haptic_mesh"] = haptic_mesh()
    results["geometry_haptic_plane"] = haptic_mesh(shape="plane")
    results["mink"] = all(importlib.util.find_spec(m) for m in ("mink", "mujoco"))
    print_table(results, runs)
    return results


def print_table(results: dict, runs: int) -> None:
    """The issue's table, then the details."""
    us = results["geometry_step_us"]
    anchor = us.get("pink solve_ik + barrier (daqp)")
    ours = us["toolkit step, 8 pairs"]
    track = results["geometry_tracking"]
    success = min(r["success"] for r in track.values())
    violations = sum(r["violations"] for r in track.values())
    print("| metric | anchor | goal | measured |")
    print("|---|---|---|---|")
    anchor_text = f"pink + SelfCollisionBarrier {anchor:.1f} µs" if anchor else "none installed"
    ratio = f" ({ours / anchor:.2f} × the anchor)" if anchor else ""
    print(f"| UR5 pose step, 8 pairs active | {anchor_text} | ≤ ½ anchor | {ours:.1f} µs{ratio} |")
    print(
        f"| collision-free IK success ({runs} runs per arm) | – | 100 %, zero violations | "
        f"{100 * success:.1f} %, {violations} violations |"
    )
    h = results["geometry_haptic_mesh"]
    print(
        f"| haptic tick, 5,000-triangle mesh, 1 kHz | CHAI3D | work p99 ≤ 150 µs | "
        f"work p99 {h['work_p99_us']:.0f} µs (p50 {h['work_p50_us']:.0f}) |"
    )
    print("\nUR5 step, 20 mm circle, dt = 1 ms (medians of 3 × 2000 calls, µs)")
    for label, value in us.items():
        print(f"  {label:<32} {value:8.1f}")
    print(f"tracking: {runs} runs of 40 steps per arm, dt = 2 ms, min_distance {D_MIN} m")
    for name, r in track.items():
        print(
            f"  {name:6} success {100 * r['success']:5.1f} %  violating steps {r['violations']}  "
            f"failed steps {r['failed']}  worst distance {r['worst_m'] * 1e3:.4f} mm"
        )
    print(
        f"haptic mesh: {h['ticks']} ticks at 1 kHz, {100 * h['in_contact']:.0f} % in contact, "
        f"tick p99 {h['p99_us']:.0f} µs, {h['overruns']} overruns"
    )
    b = results["geometry_haptic_plane"]
    print(
        f"  the same loop on a plane (the simulated arm's own share): work p50 {b['work_p50_us']:.0f} µs, "
        f"p99 {b['work_p99_us']:.0f} µs, {b['overruns']} overruns"
    )
    if not results["mink"]:
        print("  (mink and mujoco are not installed here: pink is the anchor)")


if __name__ == "__main__":
    print(json.dumps(main(int(sys.argv[1]) if len(sys.argv) > 1 else 1000), indent=2))
