"""The Python layer's overhead against the library, measured in one run.

For each problem: the best time of `problem.solve()` called from Python against the best of
the same solve run in a loop inside Rust (`ctopp._ctopp._native_solve_seconds`: the
library's solve, the trajectory at the problem's rate and the summary, exactly what
`Problem.solve` runs with the GIL released). Then `solve_many` against a Python loop, and a
numpy inverse-dynamics callback against the built-in model.

    python overhead.py [--repeats 30] [--batch 200]
"""

import argparse
import os
import sys
import time

import numpy as np

import ctopp

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
import scara_dynamics  # noqa: E402  (the formulation's SCARA in numpy, from the test suite)

SEED_TORQUE = [8.0, 4.0, 1.0, 15.0]


def best_seconds(fn, repeats):
    """The fastest of `repeats` runs (the least disturbed by other load on the machine)."""
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        fn()
        times.append(time.perf_counter() - started)
    return min(times)


def seed_problem(**kwargs):
    path = ctopp.ToolPath.ellipse(center=[0, 0.3, 0.2], u=[0.35, 0, 0], v=[0, 0, 0.1])
    return ctopp.Problem(ctopp.Robot.scara(), path, torque=SEED_TORQUE, **kwargs)


def spline():
    return ctopp.JointSpline([[0.0, 0.9, 0.0, 0.0], [0.4, 1.2, -0.3, 0.05],
                              [0.9, 0.8, -0.5, 0.12], [0.5, 0.3, 0.2, 0.08]])


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--batch", type=int, default=200, help="problems for solve_many")
    args = parser.parse_args()
    r = args.repeats
    print(f"ctopp {ctopp.__version__}, best of {r} runs each\n")
    print(f"{'problem':44} {'library':>10} {'Python':>10} {'overhead':>10}")
    cases = [
        ("seed SCARA ellipse, 1001 pts, guaranteed", seed_problem()),
        ("seed SCARA ellipse, 1001 pts, plain", seed_problem(guarantee=False)),
        ("seed SCARA ellipse, 1001 pts, plain, SOCP", seed_problem(guarantee=False, solver="socp")),
        ("Panda spline (examples/), guaranteed",
         ctopp.Problem.from_toml(os.path.join(os.path.dirname(__file__), "..", "..", "examples",
                                              "panda_waypoints.toml"))),
    ]
    for name, problem in cases:
        problem.solve()  # warm up
        native = min(ctopp._ctopp._native_solve_seconds(problem, 1) for _ in range(r))
        python = best_seconds(problem.solve, r)
        print(f"{name:44} {native * 1e3:8.3f} ms {python * 1e3:8.3f} ms "
              f"{(python - native) * 1e6:7.1f} µs ({(python / native - 1) * 100:+.1f} %)")

    batch = [seed_problem(guarantee=False) for _ in range(args.batch)]
    loop = best_seconds(lambda: [p.solve() for p in batch], max(3, r // 10))
    many = best_seconds(lambda: ctopp.solve_many(batch), max(3, r // 10))
    one = best_seconds(lambda: ctopp.solve_many(batch, workers=1), max(3, r // 10))
    print(f"\n{args.batch} seed problems (1001 pts, plain): Python loop {loop * 1e3:.1f} ms, "
          f"solve_many(workers=1) {one * 1e3:.1f} ms, solve_many() {many * 1e3:.1f} ms "
          f"({os.cpu_count()} cores: {loop / many:.2f}× the loop)")

    built_in = ctopp.Problem(ctopp.Robot.scara(), spline(), torque=SEED_TORQUE, guarantee=False)
    callback = ctopp.Problem(
        ctopp.Robot.from_inverse_dynamics(scara_dynamics.inverse_dynamics, 4), spline(),
        torque=SEED_TORQUE, guarantee=False)
    a = best_seconds(built_in.solve, max(3, r // 3))
    b = best_seconds(callback.solve, max(3, r // 3))
    print(f"SCARA spline, 1001 pts, plain: built-in model {a * 1e3:.2f} ms, numpy callback "
          f"{b * 1e3:.1f} ms ({b / a:.0f}×; same duration: "
          f"{built_in.solve().duration:.9f} vs {callback.solve().duration:.9f} s)")


if __name__ == "__main__":
    main()
