"""Times toppra (TOPP-RA, PyPI `toppra`) on the formulation's demo problem, for side-by-side ratios
with `ctopp bench` (see compare.sh).  Developer tool; CI never runs it.

    /work/peers-venv/bin/python tools/peers/toppra_bench.py [--repeats 9] [101 1001 10001]

Same setup as toppra_scara.py (analytic path, JointTorqueConstraint with the formulation inverse
dynamics, collocation, seidel).  Timed: constraint setup + `compute_parameterization(0, 0)`
(the controllable sets and the forward pass); the path evaluation that toppra does inside the
constraint setup is included, the spline fitting of `compute_trajectory` is not.  The duration
is recomputed from toppra's sd profile with the formulation's formula (never toppra's own value).
"""
import argparse
import os
import statistics
import sys
import time
from importlib.metadata import version

import numpy as np
import toppra as ta
import toppra.algorithm as algo

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scara as S  # noqa: E402
from toppra_scara import AnalyticScaraPath, torque_constraint, SOLVER  # noqa: E402


def solve_once(n_points):
    path = AnalyticScaraPath()
    inst = algo.TOPPRA([torque_constraint()], path, gridpoints=np.linspace(0.0, 1.0, n_points),
                       solver_wrapper=SOLVER)
    sdd, sd, _, _ = inst.compute_parameterization(0.0, 0.0, return_data=True)
    if sd is None:
        raise RuntimeError("toppra failed")
    return inst.problem_data.gridpoints, np.asarray(sd)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("sizes", nargs="*", type=int, default=[101, 1001, 10001])
    ap.add_argument("--repeats", type=int, default=9)
    args = ap.parse_args()
    ta.setup_logging("WARNING")
    print(f"toppra {version('toppra')}, collocation, seidel; medians over {args.repeats} runs")
    print(f"{'N+1':>8} {'toppra solve':>14} {'T (formulation formula)':>18}")
    for n in args.sizes:
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            gp, sd = solve_once(n)
            times.append(time.perf_counter() - t0)
        med = statistics.median(times)
        print(f"{n:>8} {med * 1e3:>11.3f} ms {S.duration_from_b(gp, sd ** 2):>18.7f}")


if __name__ == "__main__":
    main()
