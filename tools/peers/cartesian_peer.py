"""Peer cross-check of ctopp's Cartesian paths for URDF arms: Pinocchio IK along the path and a
cvxpy SOCP of the same discretization.

Writes crates/ctopp/tests/fixtures/cartesian_peer.json.  Developer tool; CI never runs it.

    /work/peers-venv/bin/python tools/peers/cartesian_peer.py [--ctopp target/release/ctopp]

Cases (the numbers of examples/ur5_line_seam.toml, examples/ur5_circle.toml and
examples/panda_circle.toml): a UR5 straight line and circle and a Panda circle, each at a fixed
tool orientation, under the URDF effort and velocity limits, without and with a 0.5 m/s limit on
the tip speed ||p'|| sdot, and with that speed limit and a 3 m/s^2 limit on the tip
acceleration ||p' sddot + p'' sdot^2|| (a second-order cone per interval midpoint).

What is independent of ctopp: the kinematics and dynamics (Pinocchio 4 from the same URDF), the
IK (Newton on Pinocchio's frame placement and LOCAL_WORLD_ALIGNED frame Jacobian, continued
along s), q' = J^-1 x', q'' = J^-1 (x'' - Jdot q') with Jdot q' Pinocchio's classical frame
acceleration at qdd = 0, the path coefficients (pin.rnea: m = ID(q, 0, q') - g,
c = ID(q, q', q'') - g, g = ID(q, 0, 0)) and the solver (cvxpy + Clarabel).  For the 7-DOF
Panda the same stated resolution as ctopp: q(s) solves the ODE q' = J^+ x' (scipy DOP853,
rtol 1e-12) from the min-norm Newton projection of ik_seed at s = 0, each point projected back
onto the pose by min-norm Newton steps; q'' = J^+ (x'' - Jdot q') + (I - J^+ J) Jdot^T (J J^T)^-1 x'
with Pinocchio's frame Jacobian time variation.

Discretization (ctopp's, formulation §2): uniform grid s_0..s_N, b = sdot^2 at the grid points,
a = sddot per interval, b_{k+1} - b_k = 2 a_k ds; torque rows at the midpoints
|m a_k + c (b_k + b_{k+1})/2 + g| <= effort; velocity caps b_k <= min_i (v_i / |q'_i(s_k)|)^2 and
tool-speed caps b_k <= (v_tool / ||p'(s_k)||)^2 at the grid points; b_0 = b_N = 0; minimise
T = sum 2 ds / (sqrt b_k + sqrt b_{k+1}) (epigraph form as in cvxpy_scara.py). T is recomputed
from the returned b.

With --ctopp BIN the script also runs `BIN solve` on each example and puts every sampled q of
trajectory.csv through Pinocchio's FK: the largest distance of the tip from the path
(position and orientation) goes into the fixture.
"""
import argparse
import datetime
import json
import os
import subprocess
import sys
import tempfile
import time
from importlib.metadata import version

import cvxpy as cp
import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, "..", ".."))
FIXTURE = os.path.join(REPO, "crates", "ctopp", "tests", "fixtures", "cartesian_peer.json")

UR5_RPY = [-3.112389, 0.000796, -1.570773]
UR5_SEED = [0.0, -1.2, 1.4, -1.8, -1.57, 0.0]
UR5_START = [0.635446, 0.109216, 0.327846]
CASES = {
    "ur5_line": dict(
        example="ur5_line_seam.toml", urdf="ur5.urdf", tip="tool0", kind="line",
        start=UR5_START, end=[0.385, 0.459, 0.178], rpy=UR5_RPY, seed=UR5_SEED),
    "ur5_circle": dict(
        example="ur5_circle.toml", urdf="ur5.urdf", tip="tool0", kind="ellipse",
        center=[0.515446, 0.109216, 0.327846], u=[0.12, 0.0, 0.0], v=[0.0, 0.096, 0.072],
        rpy=UR5_RPY, seed=UR5_SEED),
    "panda_circle": dict(
        example="panda_circle.toml", urdf="panda.urdf", tip="panda_hand_tcp", kind="ellipse",
        center=[0.30702, 0.0, 0.38687], u=[0.0, 0.0, 0.1], v=[0.0, 0.1, 0.0],
        rpy=[3.141593, 0.0, 0.000398],
        seed=[0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]),
}
TOOL_SPEEDS = [None, 0.5]
# An extra solve per case with the tool speed and a tool acceleration limit ||p''|| <= A,
# the second-order cone ||p'(s_k+1/2) a_k + p''(s_k+1/2) bhat_k|| <= A at the midpoints.
TOOL_ACCELERATION = 3.0
POINTS = 1001
SOLVER_OPTS = dict(tol_gap_abs=1e-8, tol_gap_rel=1e-8, tol_feas=1e-8, max_iter=500)
# Caps above this b (sdot = 1000 /unit s) are dropped: never binding, and huge values (a joint
# with q' near 0) would only hurt the solver's scaling.
CAP_CEILING = 1e6
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class Arm:
    """A Pinocchio model of the URDF with its tip frame; base frame = world (checked)."""

    def __init__(self, urdf, tip):
        self.model = pin.buildModelFromUrdf(os.path.join(REPO, "examples", "urdf", urdf))
        self.data = self.model.createData()
        self.fid = self.model.getFrameId(tip)
        self.n = self.model.nv
        self.effort = np.array(self.model.effortLimit)
        self.velocity = np.array(self.model.velocityLimit)

    def pose(self, q):
        pin.framesForwardKinematics(self.model, self.data, q)
        m = self.data.oMf[self.fid]
        return m.translation.copy(), m.rotation.copy()

    def jacobian(self, q):
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return pin.getFrameJacobian(self.model, self.data, self.fid, LWA)

    def jdot_qdot(self, q, dq):
        z = np.zeros(self.n)
        pin.forwardKinematics(self.model, self.data, q, dq, z)
        pin.updateFramePlacements(self.model, self.data)
        a = pin.getFrameClassicalAcceleration(self.model, self.data, self.fid, LWA)
        return np.concatenate([a.linear, a.angular])

    def jdot(self, q, dq):
        pin.computeJointJacobiansTimeVariation(self.model, self.data, q, dq)
        pin.updateFramePlacements(self.model, self.data)
        return pin.getFrameJacobianTimeVariation(self.model, self.data, self.fid, LWA)

    def rnea(self, q, v, a):
        return pin.rnea(self.model, self.data, q, v, a).copy()


def rpy_matrix(rpy):
    return pin.rpy.rpyToMatrix(*rpy)


def target(case, s):
    """Tip position, rotation and (p', w'), (p'', w'') at s; fixed orientation."""
    if case["kind"] == "line":
        a, b = np.array(case["start"]), np.array(case["end"])
        p, dp, ddp = a + (b - a) * s, b - a, np.zeros(3)
    else:
        c, u, v = (np.array(case[k]) for k in ("center", "u", "v"))
        th = 2 * np.pi * s
        p = c + u * np.cos(th) + v * np.sin(th)
        dp = (v * np.cos(th) - u * np.sin(th)) * 2 * np.pi
        ddp = -(u * np.cos(th) + v * np.sin(th)) * (2 * np.pi) ** 2
    z = np.zeros(3)
    return p, rpy_matrix(case["rpy"]), np.concatenate([dp, z]), np.concatenate([ddp, z])


def error(arm, q, p_d, r_d):
    p, r = arm.pose(q)
    return np.concatenate([p_d - p, pin.log3(r_d @ r.T)])


def newton(arm, q, p_d, r_d, tol=1e-14, iters=60):
    for _ in range(iters):
        e = error(arm, q, p_d, r_d)
        if np.linalg.norm(e) < tol:
            return q
        q = q + np.linalg.pinv(arm.jacobian(q)) @ e
    e = error(arm, q, p_d, r_d)
    if np.linalg.norm(e) > 1e-11:
        raise RuntimeError(f"Newton did not converge: residual {np.linalg.norm(e):.2e}")
    return q


def derivatives(arm, q, x1, x2):
    jac = arm.jacobian(q)
    if arm.n == 6:
        dq = np.linalg.solve(jac, x1)
        ddq = np.linalg.solve(jac, x2 - arm.jdot_qdot(q, dq))
        return dq, ddq
    a_inv = np.linalg.inv(jac @ jac.T)
    pinv = jac.T @ a_inv
    y = a_inv @ x1
    dq = jac.T @ y
    jd = arm.jdot(q, dq)
    assert np.allclose(jd @ dq, arm.jdot_qdot(q, dq), atol=1e-10), "Jdot q' mismatch"
    null = np.eye(arm.n) - pinv @ jac
    ddq = pinv @ (x2 - jd @ dq) + null @ jd.T @ y
    return dq, ddq


def joint_path(arm, case, s_all):
    """q, q', q'' at the increasing parameters s_all (grid points and midpoints)."""
    p0, r0, _, _ = target(case, 0.0)
    q0 = newton(arm, np.array(case["seed"], dtype=float), p0, r0)
    if arm.n == 6:
        qs, q = [], q0
        for s in s_all:
            p, r, _, _ = target(case, s)
            q = newton(arm, q, p, r)
            qs.append(q)
    else:
        def rhs(s, q):
            _, _, x1, _ = target(case, s)
            return np.linalg.pinv(arm.jacobian(q)) @ x1
        sol = solve_ivp(rhs, (0.0, 1.0), q0, method="DOP853", rtol=1e-12, atol=1e-13,
                        t_eval=s_all)
        if sol.status != 0:
            raise RuntimeError(sol.message)
        qs = []
        for k, s in enumerate(s_all):
            p, r, _, _ = target(case, s)
            qs.append(newton(arm, sol.y[:, k], p, r))
    out = []
    for s, q in zip(s_all, qs):
        _, _, x1, x2 = target(case, s)
        dq, ddq = derivatives(arm, q, x1, x2)
        out.append((q, dq, ddq))
    return out


def solve_socp(arm, grid, mids, tool_speed, tool_acceleration=None):
    n_int = len(mids)
    ds = 1.0 / n_int
    m = np.array([arm.rnea(q, np.zeros(arm.n), dq) for q, dq, _ in mids])
    c = np.array([arm.rnea(q, dq, ddq) for q, dq, ddq in mids])
    g = np.array([arm.rnea(q, np.zeros(arm.n), np.zeros(arm.n)) for q, _, _ in mids])
    m, c = m - g, c - g
    caps = []
    for q, dq, _ in grid:
        cap = np.min((arm.velocity / np.maximum(np.abs(dq), 1e-300)) ** 2)
        if tool_speed is not None:
            speed = np.linalg.norm(arm.jacobian(q)[:3] @ dq)
            cap = min(cap, (tool_speed / speed) ** 2)
        caps.append(min(cap, CAP_CEILING))
    caps = np.array(caps)
    b = cp.Variable(n_int + 1)
    a = cp.Variable(n_int)
    root = cp.Variable(n_int + 1)
    d = cp.Variable(n_int)
    bmid = 0.5 * (b[1:] + b[:-1])
    tau = cp.multiply(m, cp.reshape(a, (n_int, 1), order="C")) \
        + cp.multiply(c, cp.reshape(bmid, (n_int, 1), order="C")) + g
    lim = np.tile(arm.effort, (n_int, 1))
    cons = [b[1:] - b[:-1] == 2 * ds * a, b[0] == 0, b[-1] == 0, b >= 0, b <= caps,
            tau <= lim, tau >= -lim, root <= cp.sqrt(b), root[0] <= 0, root[-1] <= 0,
            d >= cp.inv_pos(root[1:] + root[:-1])]
    if tool_acceleration is not None:
        dp = np.array([arm.jacobian(q)[:3] @ dq for q, dq, _ in mids])
        ddp = np.array([arm.jacobian(q)[:3] @ ddq + arm.jdot_qdot(q, dq)[:3]
                        for q, dq, ddq in mids])
        acc = cp.multiply(dp, cp.reshape(a, (n_int, 1), order="C")) \
            + cp.multiply(ddp, cp.reshape(bmid, (n_int, 1), order="C"))
        cons.append(cp.norm(acc, 2, axis=1) <= tool_acceleration)
    prob = cp.Problem(cp.Minimize(cp.sum(2 * ds * d)), cons)
    t0 = time.time()
    prob.solve(solver="CLARABEL", **SOLVER_OPTS)
    wall = time.time() - t0
    if prob.status != "optimal":
        raise RuntimeError(f"SOCP status {prob.status}")
    bv = np.maximum(np.array(b.value), 0.0)
    duration = float(np.sum(2 * ds / (np.sqrt(bv[1:]) + np.sqrt(bv[:-1]))))
    return duration, float(prob.value), prob.status, wall


def ctopp_fk_check(binary, arm, case):
    """Runs ctopp on the example and measures the sampled tip's distance from the path."""
    problem = os.path.join(REPO, "examples", case["example"])
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([binary, "solve", problem, "--out", tmp, "--no-plots"], check=True,
                       capture_output=True, text=True)
        data = np.genfromtxt(os.path.join(tmp, "trajectory.csv"), delimiter=",", names=True)
    cols = [f"q{i + 1}" for i in range(arm.n)]
    worst_p, worst_r = 0.0, 0.0
    for row in data:
        q = np.array([row[c] for c in cols])
        p_d, r_d, _, _ = target(case, float(row["s"]))
        p, r = arm.pose(q)
        worst_p = max(worst_p, float(np.linalg.norm(p - p_d)))
        worst_r = max(worst_r, float(np.linalg.norm(pin.log3(r_d.T @ r))))
    return {"samples": int(len(data)), "max_position_error_m": worst_p,
            "max_rotation_error_rad": worst_r}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--ctopp", help="a ctopp binary: check its sampled q through Pinocchio FK")
    args = parser.parse_args()
    s = np.linspace(0.0, 1.0, POINTS)
    s_all = np.linspace(0.0, 1.0, 2 * POINTS - 1)
    out = {}
    for name, case in CASES.items():
        arm = Arm(case["urdf"], case["tip"])
        t0 = time.time()
        path = joint_path(arm, case, s_all)
        ik_time = time.time() - t0
        grid, mids = path[0::2], path[1::2]
        record = {"dof": arm.n, "grid_points": POINTS, "ik_time_s": ik_time,
                  "q_every_100": [grid[k][0].tolist() for k in range(0, POINTS, 100)],
                  "dq_every_100": [grid[k][1].tolist() for k in range(0, POINTS, 100)],
                  "ddq_every_100": [grid[k][2].tolist() for k in range(0, POINTS, 100)],
                  "solves": []}
        for v in TOOL_SPEEDS:
            duration, objective, status, wall = solve_socp(arm, grid, mids, v)
            record["solves"].append({"tool_speed": v, "duration": duration,
                                     "solver_objective": objective, "status": status,
                                     "wall_time_s": wall})
            print(f"{name:13s} tool_speed={v}: T = {duration:.9f} s ({status}, {wall:.1f} s)")
        duration, objective, status, wall = solve_socp(arm, grid, mids, TOOL_SPEEDS[-1],
                                                       TOOL_ACCELERATION)
        record["solves"].append({"tool_speed": TOOL_SPEEDS[-1],
                                 "tool_acceleration": TOOL_ACCELERATION, "duration": duration,
                                 "solver_objective": objective, "status": status,
                                 "wall_time_s": wall})
        print(f"{name:13s} tool_speed={TOOL_SPEEDS[-1]}, tool_acceleration={TOOL_ACCELERATION}: "
              f"T = {duration:.9f} s ({status}, {wall:.1f} s)")
        if args.ctopp:
            record["ctopp_fk_check"] = ctopp_fk_check(args.ctopp, arm, case)
            print(f"{name:13s} ctopp samples through Pinocchio FK: {record['ctopp_fk_check']}")
        out[name] = record
    vers = {p: version(p) for p in ("cvxpy", "clarabel", "numpy", "scipy", "pin")}
    vers["python"] = sys.version.split()[0]
    date = datetime.date.today().isoformat()
    fixture = {
        "note": (f"Made by tools/peers/cartesian_peer.py on {date} with Pinocchio {vers['pin']}, "
                 f"cvxpy {vers['cvxpy']}, clarabel {vers['clarabel']}, numpy {vers['numpy']}, "
                 f"scipy {vers['scipy']}, Python {vers['python']}; Clarabel options "
                 f"{SOLVER_OPTS}. See the script's docstring for the formulation."),
        "versions": vers, "date": date, "cases": CASES, "results": out,
    }
    with open(FIXTURE, "w") as f:
        json.dump(fixture, f, indent=1)
        f.write("\n")
    print(f"wrote {FIXTURE}")


if __name__ == "__main__":
    main()
