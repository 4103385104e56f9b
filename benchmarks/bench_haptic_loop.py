"""The haptic loop's timing: a sphere and a wall on the simulated PHANTOM, realtime, per rate.

Run on a quiet machine (the loop spins on one core; other processes preempt it):
``.venv/bin/python benchmarks/bench_haptic_loop.py --seconds 60 --rates 1000 4000``.
Goals (issue 12): 1 kHz with p99 within 5 µs of the period and no overrun; 4 kHz with at most
0.1 % overruns. Each tick: encoder read, proxy, allocate_force(keep_direction=True) with gravity
compensation, command, and the device's own simulation over the period (ABA substeps).
"""

from __future__ import annotations

import os

os.environ.setdefault("TOOLKIT_COMPILE", "sync")  # warm figures: the compiled code, built before timing

import argparse
import json
import platform
from pathlib import Path

import numpy as np

import toolkit
from toolkit.haptics import HapticLoop, Plane, Scene, SimulatedDevice, Sphere, UserHand


def run(rate: float, seconds: float) -> dict:
    robot = toolkit.load_robot("phantom")
    q0 = np.array([0.0, 0.6, 0.7])
    # the hand presses on the sphere and slides off it onto the wall, again and again
    path = [(0.0, 0.0, 0.0, 0.0)]
    for k in range(int(seconds) + 1):
        path += [(k + 0.4, 0.0, 0.004, -0.01), (k + 0.8, 0.0, -0.004, -0.012), (k + 1.0, 0.0, 0.0, 0.0)]
    device = SimulatedDevice(robot, q0, hand=UserHand(path=tuple(path)), velocity_cutoff=50.0)
    p0 = device.tool_position()
    scene = Scene([Sphere(p0 + [0, 0.005, -0.025], 0.02), Plane([0, 0, 1], p0[2] - 0.008, stiffness=700)])
    result = HapticLoop(device, scene, rate=rate).run(seconds, realtime=True)
    t = result.timing
    print(t.table())
    return {
        "rate": rate,
        "seconds": seconds,
        "p50_us": t.p50 * 1e6,
        "p99_us": t.p99 * 1e6,
        "max_us": t.max * 1e6,
        "overruns": t.overruns,
        "ticks": t.ticks,
        "work_p50_us": t.work_p50 * 1e6,
        "work_p99_us": t.work_p99 * 1e6,
    }


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="seconds per rate (default 60)")
    parser.add_argument("--rates", type=float, nargs="+", default=[1000.0, 4000.0], help="rates [Hz]")
    parser.add_argument("--json", help="also write the results there")
    args = parser.parse_args(argv)
    results = {"machine": platform.platform(), "runs": [run(r, args.seconds) for r in args.rates]}
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2))
    return results


if __name__ == "__main__":
    main()
