"""What a user waits for: the import, the first answer on an empty cache, a new number on a known
shape — each against the goal of the "numbers are inputs" issue, in one run.

Run: ``.venv/bin/python benchmarks/bench_startup.py`` (``make bench`` runs it too). Cold figures
come from new processes with an empty ``TOOLKIT_CACHE`` (medians of ``REPEATS`` processes);
warm ones from this process.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
REPEATS = 3

IMPORT = "import time; t = time.perf_counter(); import toolkit; print(time.perf_counter() - t)"
FIRST_SOLVE = """
import sys, time
t = time.perf_counter()
import numpy as np, toolkit
name, tool = sys.argv[1], (sys.argv[2] if len(sys.argv) > 2 else None)
r = toolkit.load_robot(name, tool=tool) if tool else toolkit.load_robot(name)
q = (r.lower + r.upper) / 2 + 0.1
start = time.perf_counter()
result = toolkit.solve_ik(r, r.fk(q) if r.dof >= 6 else r.position(q))
print(time.perf_counter() - start, time.perf_counter() - t, result.status)
"""
FIRST_STEP = """
import time
import numpy as np, toolkit
r = toolkit.load_robot("phantom")
q = np.array([0.1, 0.5, 0.3])
start = time.perf_counter()
ik = toolkit.DifferentialIK(r)
ik.step(q, r.position([0.12, 0.5, 0.31]), 1e-3)
print(time.perf_counter() - start)
"""


def _cold(code: str, *args: str, repeats: int = REPEATS) -> list[list[str]]:
    """The printed words of ``code`` run in ``repeats`` new processes, each with an empty cache."""
    out = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, "TOOLKIT_CACHE": cache, "TOOLKIT_COMPILE": "background"}
            done = subprocess.run(
                [sys.executable, "-c", code, *args],
                capture_output=True,
                text=True,
                env=env,
                cwd=ROOT,
                timeout=600,
            )
            if done.returncode != 0:
                raise RuntimeError(done.stderr[-2000:])
            out.append(done.stdout.split())
    return out


def _median(rows: list[list[str]], column: int = 0) -> float:
    return statistics.median(float(r[column]) for r in rows)


def _warm_new_numbers() -> dict[str, float]:
    """In this process, on a shape already built: a new HalfSpace offset and a new task weight,
    as a new DifferentialIK and as a parameter set on the one held; engines after 1,000 offsets."""
    import numpy as np

    import toolkit
    from toolkit import cache
    from toolkit.ik.limits import HalfSpace, default_constraints
    from toolkit.ik.tasks import PositionTask

    r = toolkit.load_robot("phantom")
    q, target = np.array([0.1, 0.5, 0.3]), r.position([0.12, 0.5, 0.31])
    plane = HalfSpace("tool", (0, 0, 1), 0.3)
    ik = toolkit.DifferentialIK(r, constraints=[*default_constraints(r), plane])
    ik.step(q, target, 1e-3)
    cache.wait_for_builds(600)

    def timed(action, n=200) -> float:
        times = []
        for k in range(n):
            start = time.perf_counter()
            action(k)
            times.append(time.perf_counter() - start)
        return statistics.median(times)

    new_ik = timed(
        lambda k: toolkit.DifferentialIK(
            r, constraints=[*default_constraints(r), HalfSpace("tool", (0, 0, 1), 0.3 + 1e-4 * k)]
        ).step(q, target, 1e-3)
    )
    new_weight = timed(
        lambda k: toolkit.DifferentialIK(r, [PositionTask(weight=1.0 + k)]).step(q, target, 1e-3)
    )

    def move(k):
        plane.offset = 0.3 + 1e-4 * k
        ik.step(q, target, 1e-3)

    moved = timed(move)
    toolkit.solve_ik(r, target)
    cache.wait_for_builds(600)
    new_design = timed(  # a design sweep: the same file, another length each call
        lambda k: toolkit.solve_ik(
            d := toolkit.load_robot("phantom", params={"L2": 0.13 + 1e-4 * k}), d.position(q)
        ),
        n=50,
    )
    engines = len(cache.ENGINES)
    for k in range(1000):
        toolkit.DifferentialIK(
            r, constraints=[*default_constraints(r), HalfSpace("tool", (0, 0, 1), 0.2 + 1e-4 * k)]
        )
    return {
        "new_halfspace_offset_ik_s": new_ik,
        "new_task_weight_ik_s": new_weight,
        "plane_offset_set_and_step_s": moved,
        "new_link_length_load_and_solve_ik_s": new_design,
        "engines_added_by_1000_offsets": len(cache.ENGINES) - engines,
    }


def main() -> dict:
    print("startup and new numbers (goals of 'Numbers are inputs'; cold: new processes, empty cache)")
    results: dict[str, float | str] = {}
    results["import_s"] = _median(_cold(IMPORT, repeats=3 * REPEATS))  # short: more of them
    for name, args in (
        ("phantom", ("phantom",)),
        ("puma560", ("puma560",)),
        ("omni_urdf", ("robots/omni.urdf", "tip")),
    ):
        rows = _cold(FIRST_SOLVE, *args)
        results[f"first_solve_ik_{name}_s"] = _median(rows)
        results[f"first_solve_ik_{name}_with_load_s"] = _median(rows, 1)
    results["first_diffik_and_step_s"] = _median(_cold(FIRST_STEP))
    results.update(_warm_new_numbers())
    goals = [
        ("import toolkit", "import_s", 0.3, "s"),
        ("cold first solve_ik, PHANTOM", "first_solve_ik_phantom_s", 0.5, "s"),
        ("cold first solve_ik, Puma 560 (pose)", "first_solve_ik_puma560_s", 1.0, "s"),
        ("cold first solve_ik, Omni URDF", "first_solve_ik_omni_urdf_s", 1.0, "s"),
        ("cold DifferentialIK + first step", "first_diffik_and_step_s", 0.3, "s"),
        ("new HalfSpace offset: new DifferentialIK + step", "new_halfspace_offset_ik_s", 1e-3, "s"),
        ("new task weight: new DifferentialIK + step", "new_task_weight_ik_s", 1e-3, "s"),
        ("plane.offset = x, then step", "plane_offset_set_and_step_s", 1e-3, "s"),
        (
            "new L2: load_robot(params=…) + solve_ik (no build)",
            "new_link_length_load_and_solve_ik_s",
            0.1,
            "s",
        ),
        ("engines added by 1,000 offsets", "engines_added_by_1000_offsets", 1, ""),
    ]
    print(f"  {'metric':52} {'measured':>12} {'goal':>10}  met")
    for label, key, goal, unit in goals:
        value = float(results[key])
        shown = (
            f"{value * 1e3:.3f} ms"
            if unit == "s" and value < 0.1
            else (f"{value:.3f} s" if unit else f"{value:g}")
        )
        target = (
            f"≤ {goal * 1e3:g} ms"
            if unit == "s" and goal < 0.1
            else (f"≤ {goal:g} s" if unit else f"≤ {goal:g}")
        )
        print(f"  {label:52} {shown:>12} {target:>10}  {'yes' if value <= goal else 'NO'}")
    return {"startup": results}


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
