"""force_capability against pycapacity's force_polytope, same configurations, one run.

Run: ``make bench`` or ``.venv/bin/python benchmarks/bench_capability.py`` (pycapacity is in the
``bench`` extra; without it only the toolkit's time is printed).
"""

from __future__ import annotations

import os

os.environ.setdefault("TOOLKIT_COMPILE", "sync")  # warm figures: the compiled code, built before timing

import numpy as np
from peers import median_us

import toolkit


def main() -> dict:
    robot = toolkit.load_robot("phantom")
    rng = np.random.default_rng(0)
    qs = rng.uniform(robot.lower, robot.upper, (1000, 3))
    tau = np.array(robot.effort_limit)
    state = {"k": 0}

    def ours():
        k = state["k"] = (state["k"] + 1) % len(qs)
        toolkit.force_capability(robot, qs[k])

    results = {"toolkit force_capability (vertices, half-spaces, isotropic)": median_us(ours)}
    try:
        import pycapacity.robot as pyc

        statics = [(robot.jacobian(q), robot.gravity(q)) for q in qs]

        def theirs():
            k = state["k"] = (state["k"] + 1) % len(qs)
            J, g = statics[k]
            pyc.force_polytope(J, tau, -tau, g)

        results["pycapacity force_polytope (J, g given)"] = median_us(theirs, calls=1000)
    except ImportError:
        print("  (pycapacity not installed: pip install -e '.[bench]')")
    print("force capability, PHANTOM, random configurations:")
    reference = next(iter(results.values()))
    for name, us in results.items():
        print(f"  {name:<62} {us:8.2f} µs   {us / reference:6.1f}× the toolkit's")
    return {"force_capability_us": results}


if __name__ == "__main__":
    main()
