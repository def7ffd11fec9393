"""Peer figures from toppra (TOPP-RA, PyPI package `toppra`) on the formulation's demo problem.

Writes crates/ctopp/tests/fixtures/toppra_scara.json.  Developer tool; CI never runs it.

    /work/peers-venv/bin/python tools/peers/toppra_scara.py

The path handed to toppra is a user-defined AbstractGeometricPath that evaluates the
*analytic* q(s), q'(s), q''(s) of scara.py (IK + Jacobian), so no spline approximation
of the geometric path enters.  Torque limits go through toppra's JointTorqueConstraint
with scara.inv_dyn as the inverse dynamics (toppra derives m, c, g from it exactly as
formulation §1 does).  Solver wrapper: "seidel" (toppra's default LP solver).
"""
import datetime
import json
import os
import sys
from importlib.metadata import version

import numpy as np
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as tc

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scara as S  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
FIXTURES = os.path.normpath(os.path.join(HERE, "..", "..", "crates", "ctopp", "tests", "fixtures"))

COLLOC = tc.DiscretizationType.Collocation
INTERP = tc.DiscretizationType.Interpolation
SOLVER = "seidel"

# Joint velocity / acceleration limits of the second case: ~65 % of the peaks of the
# torque-only solution (1001 points, collocation) for joints 1, 2, 4, rounded to two
# significant digits; joint 3 loose.  Peaks (printed by this script):
#   |qd|max  = 8.04, 6.76, 8.22, 0.688      |qdd|max = 50.3, 141, 116, 39.8
# Exception: joint 2's acceleration limit.  At 65 % (92 rad/s^2) it does not bind once the
# velocity limits are in (max |qdd_2| = 0.89 x 92); 60 rad/s^2 (43 %) makes it active.
VEL_LIM = np.array([5.2, 4.4, 1.0e2, 0.45])
ACC_LIM = np.array([33.0, 60.0, 1.0e3, 26.0])


class AnalyticScaraPath(ta.interpolator.AbstractGeometricPath):
    """Exact joint-space path q(s) of the formulation's ellipse (scara.path_q)."""

    def __call__(self, path_positions, order=0):
        ss = np.asarray(path_positions, dtype=float)
        scalar = ss.ndim == 0
        if order not in (0, 1, 2):
            raise ValueError("order must be 0, 1 or 2")
        out = S.path_q(np.atleast_1d(ss))[order]
        return out[0] if scalar else out

    @property
    def dof(self):
        return 4

    @property
    def path_interval(self):
        return np.array([0.0, 1.0])


def torque_constraint(scheme=COLLOC):
    lim = np.stack([-S.TAU_LIM, S.TAU_LIM], axis=1)
    return tc.JointTorqueConstraint(S.inv_dyn, lim, np.zeros(4), discretization_scheme=scheme)


def solve(n_points, scheme=COLLOC, vel=None, acc=None):
    """Run TOPPRA on a uniform grid of n_points; returns (instance, trajectory)."""
    path = AnalyticScaraPath()
    cons = [torque_constraint(scheme)]
    if vel is not None:
        cons.append(tc.JointVelocityConstraint(np.stack([-vel, vel], axis=1)))
    if acc is not None:
        cons.append(tc.JointAccelerationConstraint(np.stack([-acc, acc], axis=1),
                                                   discretization_scheme=scheme))
    gp = np.linspace(0.0, 1.0, n_points)
    inst = algo.TOPPRA(cons, path, gridpoints=gp, solver_wrapper=SOLVER)
    traj = inst.compute_trajectory(0.0, 0.0)
    rc = inst.problem_data.return_code
    if traj is None or rc != algo.ParameterizationReturnCode.Ok:
        raise RuntimeError(f"toppra failed: {rc}")
    return inst, traj


def joint_rates(gp, sd, sdd):
    """q̇ at gridpoints; q̈ two ways: at gridpoints the way toppra's collocation imposes it
    (q'(s_i) u_i + q''(s_i) x_i, i < N) and at midpoints the formulation way (a_k, b_{k+1/2})."""
    _, qp, qpp = S.path_q(gp)
    qd = qp * sd[:, None]
    qdd_grid = qp[:-1] * sdd[:, None] + qpp[:-1] * (sd[:-1] ** 2)[:, None]
    b = sd ** 2
    a = np.diff(b) / (2 * np.diff(gp))
    _, qpm, qppm = S.path_q(0.5 * (gp[1:] + gp[:-1]))
    qdd_mid = qpm * a[:, None] + qppm * (0.5 * (b[1:] + b[:-1]))[:, None]
    return qd, qdd_grid, qdd_mid


def torque_grid(gp, sd, sdd):
    """Torques as toppra's collocation imposes them: at s_i with (u_i, x_i), i < N."""
    m, c, g = S.path_coeffs(gp[:-1])
    return m * sdd[:, None] + c * (sd[:-1] ** 2)[:, None] + g


def case_record(inst, traj, scheme_name):
    gp = inst.problem_data.gridpoints
    sd = inst.problem_data.sd_vec
    return {
        "gridpoints": int(len(gp)),
        "discretization": scheme_name,
        "duration_toppra": float(traj.duration),
        "duration_recomputed": S.duration_from_b(gp, sd ** 2),
    }


def main():
    date = datetime.date.today().isoformat()
    vers = {p: version(p) for p in ("toppra", "numpy", "scipy")}
    vers["python"] = sys.version.split()[0]

    # ---- case 1: torque limits only ----
    torque_cases = []
    interp_cases = []
    for n in (101, 1001, 10001):
        inst, traj = solve(n, COLLOC)
        rec = case_record(inst, traj, "collocation")
        torque_cases.append(rec)
        print("torque only, collocation  ", rec)
        if n == 1001:
            inst1001, traj1001 = inst, traj
        inst_i, traj_i = solve(n, INTERP)
        rec_i = case_record(inst_i, traj_i, "interpolation")
        interp_cases.append(rec_i)
        print("torque only, interpolation", rec_i)

    gp = inst1001.problem_data.gridpoints
    sd = inst1001.problem_data.sd_vec
    sdd = inst1001.problem_data.sdd_vec
    qd, qdd_grid, qdd_mid = joint_rates(gp, sd, sdd)
    tau_g = torque_grid(gp, sd, sdd)
    tau_m, _, _ = S.torque_from_b(gp, sd ** 2)
    peaks = {
        "qd_abs_max_at_gridpoints": np.max(np.abs(qd), axis=0).tolist(),
        "qdd_abs_max_collocation_gridpoints": np.max(np.abs(qdd_grid), axis=0).tolist(),
        "qdd_abs_max_spec_midpoints": np.max(np.abs(qdd_mid), axis=0).tolist(),
        "tau_over_limit_max_collocation_gridpoints": (np.max(np.abs(tau_g), axis=0) / S.TAU_LIM).tolist(),
        "tau_over_limit_max_spec_midpoints": (np.max(np.abs(tau_m), axis=0) / S.TAU_LIM).tolist(),
    }
    print("peaks (1001, torque only):", peaks)

    # ---- case 2: + joint velocity and acceleration limits ----
    va_cases = []
    for n in (101, 1001, 10001):
        inst, traj = solve(n, COLLOC, vel=VEL_LIM, acc=ACC_LIM)
        rec = case_record(inst, traj, "collocation")
        va_cases.append(rec)
        print("vel+acc, collocation", rec)
        if n == 1001:
            inst_va, traj_va = inst, traj
    gpv = inst_va.problem_data.gridpoints
    sdv = inst_va.problem_data.sd_vec
    sddv = inst_va.problem_data.sdd_vec
    qdv, qddv_grid, qddv_mid = joint_rates(gpv, sdv, sddv)
    tauv_g = torque_grid(gpv, sdv, sddv)
    tauv_m, _, _ = S.torque_from_b(gpv, sdv ** 2)
    binding = {
        "qd_over_limit_max_at_gridpoints": (np.max(np.abs(qdv), axis=0) / VEL_LIM).tolist(),
        "qdd_over_limit_max_collocation_gridpoints": (np.max(np.abs(qddv_grid), axis=0) / ACC_LIM).tolist(),
        "qdd_over_limit_max_spec_midpoints": (np.max(np.abs(qddv_mid), axis=0) / ACC_LIM).tolist(),
        "tau_over_limit_max_collocation_gridpoints": (np.max(np.abs(tauv_g), axis=0) / S.TAU_LIM).tolist(),
        "tau_over_limit_max_spec_midpoints": (np.max(np.abs(tauv_m), axis=0) / S.TAU_LIM).tolist(),
    }
    print("binding (1001, vel+acc):", binding)

    note = (
        f"Made by tools/peers/toppra_scara.py on {date} with toppra {vers['toppra']}, "
        f"numpy {vers['numpy']}, scipy {vers['scipy']}, Python {vers['python']}. "
        "Problem: docs/formulation.md demo -- seed SCARA (formulation §3 defaults, elbow +1), path "
        "x=0.35cos(2 pi s), y=0.3, z=0.1sin(2 pi s)+0.2, yaw 0, s in [0,1], torque limits "
        "+-8, +-4, +-1 N m, +-15 N, sd(0)=sd(1)=0, uniform gridpoints. toppra got a custom "
        "AbstractGeometricPath evaluating the analytic q, q', q'' (IK + Jacobian, scara.py), "
        "JointTorqueConstraint(inv_dyn=scara.inv_dyn, fs_coef=0), solver_wrapper='seidel'. "
        "'collocation' = toppra DiscretizationType.Collocation: constraints imposed at each "
        "gridpoint s_i with (u_i, x_i) where u_i is the constant sdd on [s_i, s_i+1] "
        "(not formulation's midpoint scheme); 'interpolation' = DiscretizationType.Interpolation. "
        "duration_toppra = compute_trajectory(0,0).duration; duration_recomputed = "
        "sum 2 ds/(sd_k + sd_k+1) from the returned sd profile (formulation formula with b = sd^2). "
        "Profiles: s = gridpoints, sd = path speed sdot at gridpoints, sdd = toppra's "
        "piecewise-constant path acceleration on each interval."
    )
    out = {
        "note": note,
        "versions": vers,
        "date": date,
        "problem": {
            "robot": S.PARAMS,
            "path": "x=0.35cos(2 pi s), y=0.3, z=0.1 sin(2 pi s)+0.2, yaw=0, s in [0,1]",
            "sd_start": 0.0, "sd_end": 0.0,
            "grid": "uniform, np.linspace(0, 1, gridpoints)",
        },
        "toppra_settings": {"solver_wrapper": SOLVER, "path": "AnalyticScaraPath (exact q, q', q'')",
                            "friction": 0.0},
        "torque_only": {
            "cases": torque_cases,
            "cases_interpolation_scheme": interp_cases,
            "profile_1001": {"discretization": "collocation", "s": gp.tolist(), "sd": sd.tolist(),
                             "sdd": sdd.tolist()},
            "peaks_1001": peaks,
        },
        "vel_acc": {
            "vel_limits": VEL_LIM.tolist(),
            "acc_limits": ACC_LIM.tolist(),
            "limit_choice": "~65% of torque-only peaks (peaks_1001) for joints 1,2,4, rounded to 2 "
                            "significant digits, except joint 2 acceleration: 60 rad/s^2 (~43%), since "
                            "92 (65%) does not bind once the velocity limits are in (T would be "
                            "1.40526 s at 1001 points with 92, max |qdd_2| = 0.89*92); joint 3 loose "
                            "(100 rad/s, 1000 rad/s^2). "
                            "Symmetric: -v <= qd <= v, -alpha <= qdd <= alpha. Torque limits as above.",
            "constraints": "JointTorqueConstraint (collocation) + JointVelocityConstraint (x bound at "
                           "gridpoints) + JointAccelerationConstraint (collocation)",
            "cases": va_cases,
            "profile_1001": {"discretization": "collocation", "s": gpv.tolist(), "sd": sdv.tolist(),
                             "sdd": sddv.tolist()},
            "binding_1001": binding,
        },
    }
    os.makedirs(FIXTURES, exist_ok=True)
    path = os.path.join(FIXTURES, "toppra_scara.json")
    with open(path, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    print("wrote", path)


if __name__ == "__main__":
    main()
