"""Solve a few hundred random paths on a Dask `distributed` cluster.

The problems are made here, pickled to the workers in chunks, solved there by
``ctopp.solve_many`` (each chunk on the worker's threads, the GIL released), and their
solutions pickled back. A ``LocalCluster`` stands in for a real cluster: give ``--scheduler``
the address of one (``dask scheduler`` / ``dask worker`` on the machines, with ctopp installed
on each) and the same code runs there.

    python dask_batch.py                  # 300 random SCARA paths, 2 local worker processes
    python dask_batch.py --count 2000 --workers 8 --chunk 50
    python dask_batch.py --scheduler tcp://10.0.0.5:8786
"""

import argparse
import time

import numpy as np

import ctopp

SEED_TORQUE = [8.0, 4.0, 1.0, 15.0]


def random_problem(seed, grid_points=301):
    """A random joint-space path for the seed SCARA: five waypoints, a C² spline."""
    rng = np.random.default_rng(seed)
    waypoints = np.cumsum(rng.uniform(-0.5, 0.5, size=(5, 4)), axis=0)
    waypoints[:, 3] = rng.uniform(-0.03, 0.12, size=5)  # inside the prismatic joint's stroke
    path = ctopp.JointSpline(waypoints)
    return ctopp.Problem(ctopp.Robot.scara(), path, torque=SEED_TORQUE,
                         grid_points=grid_points, solver="reachability")


def chunks(items, size):
    return [items[i:i + size] for i in range(0, len(items), size)]


def run(count=300, workers=2, chunk=25, scheduler=None, grid_points=301):
    """Makes `count` random problems, solves them on a cluster, returns (problems, results)."""
    from dask.distributed import Client, LocalCluster

    problems = [random_problem(seed, grid_points) for seed in range(count)]
    if scheduler:
        client, cluster = Client(scheduler), None
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        futures = client.map(solve_chunk, chunks(problems, chunk), pure=False)
        results = [r for part in client.gather(futures) for r in part]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return problems, results


def solve_chunk(problems):
    """What one task does on a worker: one solve_many call, errors returned in place."""
    return ctopp.solve_many(problems, workers=1, errors="return")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=300)
    parser.add_argument("--workers", type=int, default=2, help="local worker processes")
    parser.add_argument("--chunk", type=int, default=25, help="problems per task")
    parser.add_argument("--grid-points", type=int, default=301)
    parser.add_argument("--scheduler", help="address of an existing Dask scheduler")
    args = parser.parse_args()
    started = time.perf_counter()
    problems, results = run(args.count, args.workers, args.chunk, args.scheduler,
                            args.grid_points)
    elapsed = time.perf_counter() - started
    solved = [r for r in results if isinstance(r, ctopp.Solution)]
    failed = [r for r in results if not isinstance(r, ctopp.Solution)]
    durations = np.array([s.duration for s in solved])
    print(f"{len(problems)} problems: {len(solved)} solved, {len(failed)} failed, "
          f"in {elapsed:.2f} s (cluster start-up included)")
    if len(durations):
        print(f"durations: min {durations.min():.4f} s, median {np.median(durations):.4f} s, "
              f"max {durations.max():.4f} s")
    for err in failed[:3]:
        print(f"  {type(err).__name__}: {err}")


if __name__ == "__main__":
    main()
