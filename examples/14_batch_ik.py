"""Many IK solutions at once: solve_ik_batch in-process, then the same on a 2-worker Dask cluster.

The batch maps solve_ik's own compiled iterations over chunks of targets, and gives each target
solve_ik's answer. Dask's worker processes import this file again: the work stays under
`if __name__ == "__main__":`. Run: python examples/14_batch_ik.py
"""

import time

import numpy as np
from _common import QUICK

import toolkit


def main() -> None:
    robot = toolkit.load_robot("phantom")
    rng = np.random.default_rng(0)
    n = 200 if QUICK else 20_000
    targets = np.array([robot.position(q) for q in rng.uniform(robot.lower, robot.upper, (n, 3))])
    starts = rng.uniform(robot.lower, robot.upper, (n, 3))
    t = time.perf_counter()
    batch = toolkit.solve_ik_batch(robot, targets, starts)
    print(f"in-process: {batch} in {time.perf_counter() - t:.2f} s")
    from distributed import Client, LocalCluster

    with (
        LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        t = time.perf_counter()
        remote = toolkit.solve_ik_batch(robot, targets, starts, client=client)
        same = np.array_equal(remote.q, batch.q)
        print(f"on a 2-worker LocalCluster in {time.perf_counter() - t:.2f} s, the same answers: {same}")


if __name__ == "__main__":
    main()
