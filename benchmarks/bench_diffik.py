"""DifferentialIK.step against pink's solve_ik, same PHANTOM, same moving target.

Run: ``make bench`` or ``.venv/bin/python benchmarks/bench_diffik.py``.
"""

from __future__ import annotations

import os

os.environ.setdefault("TOOLKIT_COMPILE", "sync")  # warm figures: the compiled code, built before timing

import json
import logging
import sys

import numpy as np
from peers import Pink, median_us

import toolkit


def main() -> dict:
    logging.disable(logging.WARNING)  # pink logs each step that leaves a joint limit
    robot = toolkit.load_robot("phantom")
    q0 = np.array([0.1, 0.7, 0.9])
    centre = robot.position(q0)
    targets = [centre + 0.02 * np.array([np.cos(a), np.sin(a), 0.0]) for a in np.linspace(0, 2 * np.pi, 1000)]
    dt = 1e-3

    def loop(step):
        state = {"k": 0, "q": q0.copy()}

        def call():
            state["k"] = (state["k"] + 1) % len(targets)
            state["q"] = step(state["q"], targets[state["k"]], dt)

        return call

    ours = toolkit.DifferentialIK(robot)
    ours_prox = toolkit.DifferentialIK(robot, solver="proxqp")
    rows = {
        "toolkit DifferentialIK.step (casadi, compiled)": loop(lambda q, p, dt: ours.step(q, p, dt).q),
        "toolkit DifferentialIK.step_fast (casadi, compiled)": loop(
            lambda q, p, dt: ours.step_fast(q, p, dt).copy()
        ),
        "toolkit DifferentialIK.step (proxqp)": loop(lambda q, p, dt: ours_prox.step(q, p, dt).q),
    }
    for solver in ("proxqp", "daqp"):
        pink = Pink(robot, solver)
        rows[f"pink solve_ik ({solver})"] = loop(pink.step)
    results = {name: median_us(fn) for name, fn in rows.items()}
    reference = results["pink solve_ik (proxqp)"]
    print(f"DIK step, PHANTOM, 20 mm circle, dt = 1 ms ({ours.compile_info.detail}):")
    for name, us in results.items():
        print(f"  {name:<52} {us:8.2f} µs   pink(proxqp)/this = {reference / us:6.1f}×")
    return {"diffik_step_us": results}


if __name__ == "__main__":
    out = main()
    if len(sys.argv) > 1:
        with open(sys.argv[1], "w") as f:
            json.dump(out, f, indent=2)
