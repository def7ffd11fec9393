"""Peer duration from toppra + Pinocchio for the Panda-type arm example.

Writes crates/ctopp/tests/fixtures/toppra_panda.json.  Developer tool; CI never runs it.

    /work/peers-venv/bin/python tools/peers/toppra_arm.py

Problem: examples/panda_waypoints.toml -- examples/urdf/panda.urdf, the five waypoints below,
knots by normalised cumulative chord length (Euclidean in joint space, as ctopp), a C2 cubic
spline with clamped ends (toppra.SplineInterpolator = scipy CubicSpline(bc_type="clamped")),
torque limits = URDF effort, joint velocity limits = URDF velocity, sd(0) = sd(1) = 0.
Inverse dynamics: pinocchio.rnea (gravity [0, 0, -9.81] in the root frame).  toppra
JointTorqueConstraint + JointVelocityConstraint, collocation, solver wrapper seidel.
"""
import datetime
import json
import os
import sys
from importlib.metadata import version

import numpy as np
import pinocchio as pin
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as tc

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
FIXTURE = os.path.join(ROOT, "crates", "ctopp", "tests", "fixtures", "toppra_panda.json")

WAYPOINTS = np.array([
    [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
    [0.8, -0.3, 0.2, -1.9, 0.3, 1.9, 1.2],
    [1.4, 0.2, -0.2, -1.5, -0.3, 2.3, 0.4],
    [0.6, 0.4, 0.5, -1.2, 0.6, 2.0, -0.3],
    [-0.2, 0.1, 0.3, -1.6, 0.2, 1.7, 0.5],
])
BC = "clamped"


def chord_knots(w):
    d = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(w, axis=0), axis=1))])
    k = d / d[-1]
    k[-1] = 1.0
    return k


def main():
    model = pin.buildModelFromUrdf(os.path.join(ROOT, "examples", "urdf", "panda.urdf"))
    model.gravity.linear = np.array([0.0, 0.0, -9.81])
    data = model.createData()
    effort = np.array(model.effortLimit)
    vel = np.array(model.velocityLimit)
    knots = chord_knots(WAYPOINTS)
    path = ta.SplineInterpolator(knots, WAYPOINTS, bc_type=BC)

    def inv_dyn(q, qd, qdd):
        return pin.rnea(model, data, q, qd, qdd)

    cases = []
    for n in (1001, 4001):
        cons = [
            tc.JointTorqueConstraint(inv_dyn, np.stack([-effort, effort], axis=1), np.zeros(7),
                                     discretization_scheme=tc.DiscretizationType.Collocation),
            tc.JointVelocityConstraint(np.stack([-vel, vel], axis=1)),
        ]
        gp = np.linspace(0.0, 1.0, n)
        inst = algo.TOPPRA(cons, path, gridpoints=gp, solver_wrapper="seidel")
        traj = inst.compute_trajectory(0.0, 0.0)
        if traj is None or inst.problem_data.return_code != algo.ParameterizationReturnCode.Ok:
            raise RuntimeError(f"toppra failed at {n} points")
        sd = inst.problem_data.sd_vec
        recomputed = float(np.sum(2 * np.diff(gp) / (sd[1:] + sd[:-1])))
        cases.append({"gridpoints": n, "duration_toppra": float(traj.duration),
                      "duration_recomputed": recomputed})
        print(cases[-1])

    date = datetime.date.today().isoformat()
    vers = {p: version(p) for p in ("toppra", "pin", "numpy", "scipy")}
    vers["python"] = sys.version.split()[0]
    out = {
        "note": (
            f"Made by tools/peers/toppra_arm.py on {date} with toppra {vers['toppra']}, pin "
            f"(Pinocchio) {vers['pin']}, numpy {vers['numpy']}, scipy {vers['scipy']}, Python "
            f"{vers['python']}. Problem of examples/panda_waypoints.toml: examples/urdf/panda.urdf, "
            "the waypoints below, chord-length knots, cubic spline with clamped ends "
            "(toppra.SplineInterpolator, i.e. scipy CubicSpline), torque limits = URDF effort, "
            "velocity limits = URDF velocity, sd(0)=sd(1)=0, uniform gridpoints; "
            "JointTorqueConstraint(inv_dyn=pinocchio.rnea, collocation) + JointVelocityConstraint, "
            "solver_wrapper seidel. duration_recomputed = sum 2 ds/(sd_k + sd_k+1)."
        ),
        "versions": vers,
        "date": date,
        "urdf": "examples/urdf/panda.urdf",
        "base_link": "panda_link0",
        "tip_link": "panda_hand_tcp",
        "waypoints": WAYPOINTS.tolist(),
        "knots": knots.tolist(),
        "ends": BC,
        "torque_limits": effort.tolist(),
        "velocity_limits": vel.tolist(),
        "cases": cases,
    }
    with open(FIXTURE, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    print("wrote", FIXTURE)


if __name__ == "__main__":
    main()
