"""How far toppra's *output trajectory* (the cubic spline compute_trajectory returns) strays
outside the torque limits on the formulation's demo problem.

Writes crates/ctopp/tests/fixtures/toppra_spline_violation.json.  Developer tool.

    /work/peers-venv/bin/python tools/peers/toppra_spline_violation.py

toppra (collocation, 1001 uniform gridpoints, torque limits only, exact analytic path) gives
sd at the gridpoints; compute_trajectory (default parametrizer ParametrizeSpline) fits a
scipy CubicSpline through (t_i, q(s_i)) with clamped end velocities.  We sample that spline,
its first and second time derivatives at 1000 Hz, t_j = j * 1 ms, j = 0 .. floor(T / 1 ms),
and feed them to the exact SCARA inverse dynamics (scara.inv_dyn).  For comparison, the same
sd profile timed with toppra's ParametrizeConstAccel (constant sdd on each interval, the
exact path q(s(t)) -- the motion formulation §2 describes) is sampled the same way.
"""
import datetime
import json
import os
import sys
from importlib.metadata import version

import numpy as np
import toppra.parametrizer as tparam

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scara as S  # noqa: E402
import toppra_scara as TS  # noqa: E402

RATE = 1000.0
N_POINTS = 1001


def ratios(q, qd, qdd):
    tau = S.inv_dyn(q, qd, qdd)
    r = np.abs(tau) / S.TAU_LIM
    return tau, r


def main():
    date = datetime.date.today().isoformat()
    vers = {p: version(p) for p in ("toppra", "numpy", "scipy")}
    vers["python"] = sys.version.split()[0]

    inst, traj = TS.solve(N_POINTS, TS.COLLOC)
    T = float(traj.duration)
    gp = inst.problem_data.gridpoints
    sd = inst.problem_data.sd_vec
    nsam = int(np.floor(T * RATE + 1e-9)) + 1
    ts = np.arange(nsam) / RATE

    # the spline toppra returns
    q = traj(ts, 0)
    qd = traj(ts, 1)
    qdd = traj(ts, 2)
    tau, r = ratios(q, qd, qdd)
    worst = np.argmax(r, axis=0)
    X = S.fk(q)
    yaw_dev = float(np.max(np.abs(X[:, 3])))

    # same sd profile, exact path, constant sdd per interval
    ca = tparam.ParametrizeConstAccel(TS.AnalyticScaraPath(), gp, sd)
    q_ca = ca(ts, 0)
    tau_ca, r_ca = ratios(q_ca, ca(ts, 1), ca(ts, 2))
    # tool-position deviation of the spline from the exact path point at the same time
    pos_dev = float(np.max(np.linalg.norm(S.fk(q)[:, :3] - S.fk(q_ca)[:, :3], axis=1)))

    max_ratio = r.max(axis=0)

    # sensitivity to the sampling rate: same spline at 100 kHz
    ts_d = np.arange(int(np.floor(T * 1e5 + 1e-9)) + 1) / 1e5
    _, r_d = ratios(traj(ts_d, 0), traj(ts_d, 1), traj(ts_d, 2))
    _, r_cad = ratios(ca(ts_d, 0), ca(ts_d, 1), ca(ts_d, 2))
    print("100 kHz: spline", r_d.max(axis=0), "const-accel", r_cad.max(axis=0))
    print("duration", T, "samples", nsam)
    print("spline: max |tau_i|/limit_i =", max_ratio, "at t =", ts[worst])
    print("const-accel exact path: max ratio =", r_ca.max(axis=0))
    print("spline yaw deviation", yaw_dev, "tool position deviation", pos_dev)
    print("claim 'exceeds 1.10 for some joint':", bool(np.any(max_ratio > 1.10)))

    note = (
        f"Made by tools/peers/toppra_spline_violation.py on {date} with toppra {vers['toppra']}, "
        f"numpy {vers['numpy']}, scipy {vers['scipy']}, Python {vers['python']}. "
        "Problem: docs/formulation.md demo (seed SCARA, ellipse x=0.35cos(2 pi s), y=0.3, "
        "z=0.1sin(2 pi s)+0.2, yaw 0, torque limits +-8, +-4, +-1 N m, +-15 N, sd(0)=sd(1)=0). "
        "toppra TOPPRA, JointTorqueConstraint collocation, 1001 uniform gridpoints, seidel, exact "
        "analytic path (see toppra_scara.py). The trajectory returned by compute_trajectory(0,0) "
        "(ParametrizeSpline: scipy CubicSpline through (t_i, q(s_i)), t_i from "
        "dt = 2 ds/(sd_i+sd_i+1), clamped end velocities q'(s) sd = 0) is sampled at 1000 Hz, "
        "t_j = j/1000 s, j = 0..floor(T*1000); q, qd, qdd from the spline and its derivatives; "
        "torque = exact inverse dynamics M qdd + C(q,qd) qd + G of formulation §3. ratio_i = "
        "max_j |tau_i(t_j)| / limit_i. 'const_accel_exact_path' = same sd profile through "
        "toppra's ParametrizeConstAccel on the exact path (no spline), sampled identically."
    )
    out = {
        "note": note,
        "versions": vers,
        "date": date,
        "problem": {"robot": S.PARAMS, "gridpoints": N_POINTS, "discretization": "collocation",
                    "solver_wrapper": TS.SOLVER},
        "sampling": {"rate_hz": RATE, "dt": 1.0 / RATE, "t_first": 0.0, "t_last": float(ts[-1]),
                     "n_samples": int(nsam), "includes_t_equals_T": bool(abs(ts[-1] - T) < 1e-12),
                     "trajectory_duration": T,
                     "derivatives": "analytic derivatives of toppra's returned CubicSpline (order 1, 2)"},
        "tau_limits": S.TAU_LIM.tolist(),
        "spline": {
            "max_ratio": max_ratio.tolist(),
            "t_at_max": ts[worst].tolist(),
            "tau_at_max": [float(tau[worst[i], i]) for i in range(4)],
            "exceeds_1_10": bool(np.any(max_ratio > 1.10)),
            "max_abs_yaw_rad": yaw_dev,
            "max_tool_position_deviation_m": pos_dev,
            "max_ratio_at_100kHz": r_d.max(axis=0).tolist(),
        },
        "const_accel_exact_path": {
            "max_ratio": r_ca.max(axis=0).tolist(),
            "t_at_max": ts[np.argmax(r_ca, axis=0)].tolist(),
            "max_ratio_at_100kHz": r_cad.max(axis=0).tolist(),
        },
    }
    path = os.path.join(TS.FIXTURES, "toppra_spline_violation.json")
    with open(path, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    print("wrote", path)


if __name__ == "__main__":
    main()
