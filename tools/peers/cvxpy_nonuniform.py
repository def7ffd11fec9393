"""The formulation §2 SOCP of cvxpy_scara.py on a NON-uniform grid (per-interval ds).

Writes crates/ctopp/tests/fixtures/cvxpy_scara_nonuniform.json.  Developer tool; CI never runs it.

    /work/peers-venv/bin/python tools/peers/cvxpy_nonuniform.py

Grid: a seeded random one, widths uniform in [0.25, 1] (ratios up to 4) normalised to sum 1, so
neighbouring intervals differ in width; the points are stored in the fixture and the Rust test
uses exactly those.  Cases: time only, with energy and torque variation, and the vel/acc limits.
"""
import datetime
import json
import os
import sys
from importlib.metadata import version

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cvxpy_scara as C  # noqa: E402
import scara as S  # noqa: E402

POINTS = 201
CASES = [(0.0, 0.0, False), (0.1, 0.01, False), (0.0, 0.0, True)]


def grid(points, seed=20261215):
    rng = np.random.default_rng(seed)
    w = rng.uniform(0.25, 1.0, size=points - 1)
    s = np.concatenate([[0.0], np.cumsum(w) / np.sum(w)])
    s[-1] = 1.0
    return s


def main():
    solver = C.pick_solver()
    s = grid(POINTS)
    cases = []
    for g1, g2, va in CASES:
        vel, acc = (C.VEL_LIM, C.ACC_LIM) if va else (None, None)
        _, b, prob, _ = C.build_and_solve(POINTS, g1, g2, solver, vel=vel, acc=acc, grid=s)
        terms = S.objective_terms(s, b, g1, g2)
        cases.append({"gamma1": g1, "gamma2": g2, "vel_acc": va, "status": prob.status,
                      "solver_objective": float(prob.value), "recomputed": terms,
                      "b": b.tolist()})
        print(f"g1={g1} g2={g2} vel_acc={va}: {prob.status} T={terms['T']:.9f} "
              f"obj={terms['objective']:.9f}")
    vers = {p: version(p) for p in ("cvxpy", "clarabel", "numpy")}
    note = (f"Made by tools/peers/cvxpy_nonuniform.py on {datetime.date.today().isoformat()} "
            f"with cvxpy {vers['cvxpy']}, clarabel {vers['clarabel']}, numpy {vers['numpy']}; "
            f"solver {solver} {C.SOLVER_OPTS.get(solver, {})}. The cvxpy_scara.py problem (formulation demo, "
            "formulation §2 scheme with per-interval ds) on the seeded random non-uniform grid 's' "
            f"({POINTS} points, widths uniform in [0.25, 1] normalised); vel/acc limits as in "
            "cvxpy_scara.json's extra case. 'recomputed' from b alone.")
    out = {"note": note, "versions": vers, "s": s.tolist(),
           "vel_limits": C.VEL_LIM.tolist(), "acc_limits": C.ACC_LIM.tolist(), "cases": cases}
    path = os.path.join(C.FIXTURES, "cvxpy_scara_nonuniform.json")
    with open(path, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    print("wrote", path)


if __name__ == "__main__":
    main()
