"""Batch forms (issue 14): solve_ik_batch, kinematics maps, the same on a 2-worker LocalCluster,
and a streaming workspace map under a memory budget.

Run (full size, on a quiet machine)::

    .venv/bin/python benchmarks/bench_batch.py --ik 100000 --kinematics 10000000 \\
        --dask 1000000 --workspace 100000000 --budget-mib 256

Small sizes check that it runs (``--ik 2000 --kinematics 100000 --dask 100000 --workspace 1000000``).
Each part prints one line; ``--json OUT`` writes them. Peak memory of the workspace map (run first):
the peak of the arrays it allocates (tracemalloc), the process's resident peak (``ru_maxrss``)
before and after it, and the map's own bound (grid + chunks in flight).
"""

from __future__ import annotations

import os

os.environ.setdefault("TOOLKIT_COMPILE", "sync")  # warm figures: the compiled code, built before timing

import argparse
import json
import resource
import time
import tracemalloc

import numpy as np

import toolkit
from toolkit.batch import kinematics_batch, solve_ik_batch, workspace_map
from toolkit.batch.chunks import MappedFunction
from toolkit.fast import compiled

TOL = 1e-9


def _rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def bench_ik(robot, n: int, workers: int | None) -> dict:
    rng = np.random.default_rng(2026)
    q_targets = rng.uniform(robot.lower, robot.upper, (n, robot.dof))
    starts = rng.uniform(robot.lower, robot.upper, (n, robot.dof))
    targets = kinematics_batch(robot, q_targets, "position")["position"]
    solve_ik_batch(robot, targets[:50], starts[:50])  # build and compile once
    t = time.perf_counter()
    batch = solve_ik_batch(robot, targets, starts, workers=workers, tol=TOL)
    batch_s = time.perf_counter() - t
    m = min(n, 5000)  # the one-by-one loop on a sample of the same targets
    t = time.perf_counter()
    ref = [toolkit.solve_ik(robot, targets[k], starts[k], tol=TOL) for k in range(m)]
    loop_s = (time.perf_counter() - t) / m * n
    equal = max(float(np.abs(batch.q[k] - ref[k].q).max()) for k in range(m))
    row = {
        "targets": n,
        "batch_per_s": n / batch_s,
        "loop_per_s": n / loop_s,
        "speedup": loop_s / batch_s,
        "converged": float(batch.converged.mean()),
        "escaped": float(batch.escaped.mean()),
        "max_dq_vs_solve_ik": equal,
    }
    print(
        f"solve_ik_batch, {n:,} targets: {row['batch_per_s']:,.0f}/s, one by one {row['loop_per_s']:,.0f}/s "
        f"({row['speedup']:.1f}×), {100 * row['converged']:.3f} % converged at {TOL:g} m, "
        f"{100 * row['escaped']:.1f} % through solve_ik's escapes, max |Δq| vs solve_ik {equal:.1e}"
    )
    return row


def bench_kinematics(robot, n: int, workers: int | None) -> dict:
    q = np.random.default_rng(1).uniform(robot.lower, robot.upper, (n, robot.dof))
    kinematics_batch(robot, q[:10], ("position", "jacobian"))
    times = []
    for _ in range(4):  # the first call also has the kernel hand out the results' fresh pages
        t = time.perf_counter()
        kinematics_batch(robot, q, ("position", "jacobian"), workers=workers, memory_budget=2**34)
        times.append(time.perf_counter() - t)
    first, dt = times[0], float(np.median(times[1:]))
    # the alternatives, one core each: CasADi's map of the compiled single function (serial, thread)
    kin, _ = compiled(robot.casadi.kinematics)
    chunk = 4096
    alternatives = {}
    for name, f in (
        ("compiled map (ours)", MappedFunction(robot.casadi.kinematics, chunk).function),
        ("map of compiled, serial", kin.map(chunk, "serial")),
        ("map of compiled, thread x2", kin.map(chunk, "thread", 2)),
    ):
        qq = np.ascontiguousarray(q[:chunk])
        buffer, trigger = f.buffer()
        p, J = np.zeros((chunk, 3)), np.zeros((chunk, 3, robot.dof))
        buffer.set_arg(0, memoryview(qq.reshape(-1)))
        buffer.set_res(0, memoryview(p.reshape(-1)))
        buffer.set_res(1, memoryview(J.reshape(-1)))
        trigger()
        t = time.perf_counter()
        for _ in range(50):
            trigger()
        alternatives[name] = (time.perf_counter() - t) / (50 * chunk) * 1e9
    row = {
        "configurations": n,
        "per_s": n / dt,
        "first_call_per_s": n / first,
        "ns_per_configuration_one_call": alternatives,
    }
    alt = ", ".join(f"{k} {v:.0f} ns" for k, v in alternatives.items())
    print(
        f"position + Jacobian over {n:,} configurations: {n / dt:,.3g}/s (in-process threads, median "
        f"of 3 calls; the first call {n / first:,.3g}/s, with the page faults of its "
        f"{n * 8 * 3 * (1 + robot.dof) / 2**20:,.0f} MiB of new results); per call: {alt}"
    )
    return row


def bench_dask(robot, n: int) -> dict:
    from distributed import Client, LocalCluster

    q = np.random.default_rng(2).uniform(robot.lower, robot.upper, (n, robot.dof))
    t = time.perf_counter()
    local = kinematics_batch(robot, q, ("position", "jacobian"), memory_budget=2**34)
    local_s = time.perf_counter() - t
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            kinematics_batch(robot, q[:10], ("position", "jacobian"), client=client)  # workers build
            t = time.perf_counter()
            remote = kinematics_batch(robot, q, ("position", "jacobian"), client=client, memory_budget=2**34)
            remote_s = time.perf_counter() - t
            tiny = np.zeros((1, robot.dof))
            t = time.perf_counter()
            for _ in range(20):
                kinematics_batch(robot, tiny, "position", client=client)
            per_call = (time.perf_counter() - t) / 20
    equal = all(np.array_equal(local[k], remote[k]) for k in local)
    tasks = -(-n // (16 * 1024))
    row = {
        "configurations": n,
        "in_process_s": local_s,
        "cluster_s": remote_s,
        "equal": equal,
        "tasks": tasks,
        "overhead_per_chunk_s": max(0.0, remote_s - local_s) / tasks,
        "one_chunk_round_trip_s": per_call,
    }
    print(
        f"LocalCluster(2) vs in-process, {n:,} configurations: {remote_s:.2f} s vs {local_s:.2f} s, "
        f"arrays equal: {equal}; {tasks} chunks, overhead {1e3 * row['overhead_per_chunk_s']:.1f} ms per "
        f"chunk; a one-chunk call (scatter + submit + gather) {1e3 * per_call:.1f} ms"
    )
    return row


def bench_workspace(robot, n: int, budget_mib: int, workers: int | None) -> dict:
    workspace_map(robot, 10, voxel=0.005, workers=1)  # build and compile once
    before = _rss_mib()
    tracemalloc.start()  # numpy's arrays are traced: the map's own peak
    t = time.perf_counter()
    m = workspace_map(robot, n, voxel=0.005, memory_budget=budget_mib * 2**20, workers=workers)
    dt = time.perf_counter() - t
    traced = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    after = _rss_mib()
    row = {
        "samples": n,
        "seconds": dt,
        "per_s": n / dt,
        "volume_m3": m.volume,
        "budget_mib": budget_mib,
        "bound_mib": m.peak_bytes / 2**20,
        "traced_peak_mib": traced,
        "rss_peak_before_mib": before,
        "rss_peak_after_mib": after,
    }
    print(
        f"workspace map, {n:,} samples: {dt:.1f} s ({n / dt:,.3g}/s), volume {1e6 * m.volume:,.1f} cm³; "
        f"budget {budget_mib} MiB, bound {row['bound_mib']:.0f} MiB, peak of its arrays {traced:.0f} MiB "
        f"(tracemalloc), process peak RSS {before:.0f} → {after:.0f} MiB"
    )
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ik", type=int, default=2000, help="targets for solve_ik_batch")
    parser.add_argument("--kinematics", type=int, default=100_000, help="configurations for the maps")
    parser.add_argument(
        "--dask", type=int, default=100_000, help="configurations on the LocalCluster (0: skip)"
    )
    parser.add_argument("--workspace", type=int, default=1_000_000, help="samples of the workspace map")
    parser.add_argument(
        "--budget-mib", type=int, default=256, help="memory budget of the workspace map [MiB]"
    )
    parser.add_argument("--workers", type=int, default=None, help="in-process threads (default: cores)")
    parser.add_argument("--json", help="also write the results here")
    args = parser.parse_args()
    robot = toolkit.load_robot("phantom")
    results = {
        "workspace": bench_workspace(robot, args.workspace, args.budget_mib, args.workers)
    }  # first: RSS
    results |= {
        "ik": bench_ik(robot, args.ik, args.workers),
        "kinematics": bench_kinematics(robot, args.kinematics, args.workers),
    }
    if args.dask:
        results["dask"] = bench_dask(robot, args.dask)
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(results, handle, indent=2)


if __name__ == "__main__":
    main()
