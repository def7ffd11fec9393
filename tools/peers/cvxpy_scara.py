"""The formulation §2 discretized SOCP written in cvxpy, solved with Clarabel, on the formulation's demo.

Writes crates/ctopp/tests/fixtures/cvxpy_scara.json.  Developer tool; CI never runs it.

    /work/peers-venv/bin/python tools/peers/cvxpy_scara.py

Formulation (uniform grid s_0..s_N, ds = 1/N):
  variables  b_k (k=0..N), a_k (k=0..N-1), c_k <= sqrt(b_k), d_k >= 1/(c_k + c_{k+1}),
             (c_0 <= 0 and c_N <= 0 are stated explicitly: implied by b_0 = b_N = 0, but with
             the solver's feasibility tolerance eps, c <= sqrt(b) alone lets c_0 reach sqrt(eps)
             ~ 1e-4 and the solver's objective then undercuts the recomputed T by ~2e-6 s)
             e_k >= ||tau_k / taubar||^2 / (c_k + c_{k+1})   (rotated second-order cone)
  tau_k    = m(s_{k+1/2}) a_k + c(s_{k+1/2}) (b_k + b_{k+1})/2 + g(s_{k+1/2})
  b_{k+1} - b_k = 2 a_k ds,  b_0 = b_N = 0,  b >= 0,  -taulim <= tau_k <= taulim
  minimise  T + gamma1 E + gamma2 V  with
             T = sum_k 2 ds d_k                     (= sum dt_k, dt_k = 2ds/(sqrt b_k + sqrt b_k+1))
             E = sum_k 2 ds e_k                     (= sum dt_k sum_i tau_ik^2/taubar_i^2)
             V = sum_{k>=1} sum_i |tau_ik - tau_i,k-1| / taubar_i
  taubar = torque limits (8, 4, 1, 15).
Reported terms are recomputed from the returned b alone (scara.objective_terms), never taken
from the solver.
"""
import datetime
import json
import os
import sys
import time
from importlib.metadata import version

import cvxpy as cp
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scara as S  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
FIXTURES = os.path.normpath(os.path.join(HERE, "..", "..", "crates", "ctopp", "tests", "fixtures"))

GAMMAS = [(0.0, 0.0), (0.1, 0.0), (1.0, 0.0), (0.0, 0.01), (0.1, 0.01)]
SIZES = [101, 1001]
# the vel/acc limits of toppra_scara.py, for an extra formulation-scheme cross-check
VEL_LIM = np.array([5.2, 4.4, 1.0e2, 0.45])
ACC_LIM = np.array([33.0, 60.0, 1.0e3, 26.0])


# Clarabel's default tolerances, stated explicitly.  Tighter ones (1e-9, 1e-10) end in
# "optimal_inaccurate" on some cases without changing the recomputed figures materially.
SOLVER_OPTS = {"CLARABEL": dict(tol_gap_abs=1e-8, tol_gap_rel=1e-8, tol_feas=1e-8, max_iter=500)}


def pick_solver():
    inst = cp.installed_solvers()
    for name in ("CLARABEL", "ECOS", "SCS"):
        if name in inst:
            return name
    raise RuntimeError("no conic solver")


def build_and_solve(n_points, gamma1, gamma2, solver, vel=None, acc=None, grid=None):
    """`grid`: explicit points s_0 = 0 < ... < s_N = 1 (default: uniform, n_points of them)."""
    s = np.linspace(0.0, 1.0, n_points) if grid is None else np.asarray(grid, dtype=float)
    N = len(s) - 1
    ds = np.diff(s)
    smid = 0.5 * (s[1:] + s[:-1])
    m, c, g = S.path_coeffs(smid)          # (N, 4) each
    taubar = S.TAU_LIM
    b = cp.Variable(N + 1)
    a = cp.Variable(N)
    cc = cp.Variable(N + 1)
    d = cp.Variable(N)
    bmid = 0.5 * (b[1:] + b[:-1])
    tau = cp.multiply(m, cp.reshape(a, (N, 1), order="C")) \
        + cp.multiply(c, cp.reshape(bmid, (N, 1), order="C")) + g   # (N, 4)
    w = cc[1:] + cc[:-1]
    cons = [
        b[1:] - b[:-1] == 2 * cp.multiply(ds, a),
        b[0] == 0.0, b[N] == 0.0, b >= 0,
        tau <= np.tile(taubar, (N, 1)), tau >= -np.tile(taubar, (N, 1)),
        cc <= cp.sqrt(b),
        cc[0] <= 0.0, cc[N] <= 0.0,   # implied by b_0 = b_N = 0; stated to avoid sqrt-at-0 slack
        d >= cp.inv_pos(w),
    ]
    obj = cp.sum(2 * cp.multiply(ds, d))
    if gamma1 > 0:
        e = cp.Variable(N)
        taun = tau / np.tile(taubar, (N, 1))          # (N, 4)
        # ||taun_k||^2 <= e_k w_k, e_k, w_k >= 0  <=>  ||(2 taun_k, e_k - w_k)|| <= e_k + w_k
        cons.append(cp.SOC(e + w, cp.hstack([2 * taun, cp.reshape(e - w, (N, 1), order="C")]),
                           axis=1))
        obj = obj + gamma1 * cp.sum(2 * cp.multiply(ds, e))
    if gamma2 > 0:
        obj = obj + gamma2 * cp.sum(cp.abs(tau[1:, :] - tau[:-1, :]) @ (1.0 / taubar))
    if vel is not None:
        _, qp, _ = S.path_q(s)
        with np.errstate(divide="ignore"):
            bbar = np.min(np.where(np.abs(qp) > 0, (vel / np.abs(qp)) ** 2, np.inf), axis=1)
        cons.append(b <= bbar)
    if acc is not None:
        _, qpm, qppm = S.path_q(smid)
        qdd = cp.multiply(qpm, cp.reshape(a, (N, 1), order="C")) \
            + cp.multiply(qppm, cp.reshape(bmid, (N, 1), order="C"))
        cons += [qdd <= np.tile(acc, (N, 1)), qdd >= -np.tile(acc, (N, 1))]
    prob = cp.Problem(cp.Minimize(obj), cons)
    t0 = time.time()
    opts = SOLVER_OPTS.get(solver, {})
    prob.solve(solver=solver, **opts)
    wall = time.time() - t0
    if prob.status not in ("optimal", "optimal_inaccurate"):
        raise RuntimeError(f"status {prob.status}")
    return s, np.array(b.value), prob, wall


def main():
    date = datetime.date.today().isoformat()
    solver = pick_solver()
    pkgs = ("cvxpy", "clarabel", "numpy", "scipy")
    vers = {p: version(p) for p in pkgs}
    vers["python"] = sys.version.split()[0]
    cases = []
    for n in SIZES:
        for g1, g2 in GAMMAS:
            s, b, prob, wall = build_and_solve(n, g1, g2, solver)
            terms = S.objective_terms(s, b, g1, g2)
            rec = {
                "gridpoints": n, "gamma1": g1, "gamma2": g2,
                "solver": solver, "status": prob.status,
                "solver_objective": float(prob.value),
                "recomputed": terms,
                "min_b": float(b.min()),
                "wall_time_s": wall,
            }
            if n == 101 or (n == 1001 and g1 == 0 and g2 == 0):
                rec["profile"] = {"s": s.tolist(), "b": b.tolist()}
            cases.append(rec)
            print(f"N+1={n:5d} g1={g1:<4} g2={g2:<5} status={prob.status} solver_obj="
                  f"{prob.value:.9f} T={terms['T']:.9f} E={terms['energy']:.6f} "
                  f"V={terms['variation']:.6f} obj={terms['objective']:.9f} "
                  f"tau/lim={np.round(terms['max_torque_ratio'], 6)} ({wall:.2f}s)")
    # extra: the toppra_scara.py velocity/acceleration case in the formulation scheme
    extra = []
    for n in SIZES:
        s, b, prob, wall = build_and_solve(n, 0.0, 0.0, solver, vel=VEL_LIM, acc=ACC_LIM)
        terms = S.objective_terms(s, b, 0.0, 0.0)
        extra.append({"gridpoints": n, "solver": solver, "status": prob.status,
                      "solver_objective": float(prob.value), "recomputed": terms})
        print(f"vel+acc N+1={n}: solver_obj={prob.value:.9f} T={terms['T']:.9f}")

    note = (
        f"Made by tools/peers/cvxpy_scara.py on {date} with cvxpy {vers['cvxpy']}, "
        f"clarabel {vers['clarabel']}, numpy {vers['numpy']}, scipy {vers['scipy']}, "
        f"Python {vers['python']}; solver {solver} with options {SOLVER_OPTS.get(solver, {})}. "
        "Problem: docs/formulation.md demo -- seed SCARA (formulation §3 defaults, elbow +1), path "
        "x=0.35cos(2 pi s), y=0.3, z=0.1sin(2 pi s)+0.2, yaw 0, s in [0,1], torque limits "
        "+-8, +-4, +-1 N m, +-15 N, b(0)=b(1)=0. formulation §2 discretization on a uniform grid: "
        "b at gridpoints, a and tau at midpoints with b_mid=(b_k+b_k+1)/2 and m, c, g evaluated at "
        "s_k+1/2; torque limits at midpoints; objective T + gamma1 E + gamma2 V, taubar = torque "
        "limits, T = sum dt_k, dt_k = 2 ds/(sqrt b_k + sqrt b_k+1) via cones c_k <= sqrt b_k, "
        "d_k >= 1/(c_k+c_k+1), plus c_0 <= 0, c_N <= 0 (implied by b_0=b_N=0, stated to stop the "
        "solver's feasibility slack at sqrt(0) from biasing its objective); E = sum dt_k sum_i tau_ik^2/taubar_i^2 via rotated cones "
        "e_k (c_k+c_k+1) >= ||tau_k/taubar||^2; V = sum_k>=1 sum_i |tau_ik - tau_i,k-1|/taubar_i. "
        "solver_objective = cvxpy's prob.value; 'recomputed' = T, energy, variation, objective "
        "and max |tau_i|/limit_i recomputed from the returned b profile only (b<0 clipped to 0 "
        "inside sqrt). Profiles (s, b) for all cases at 101 points and for (0,0) at 1001. "
        "'extra_vel_acc' adds the toppra_scara.json vel/acc limits in the formulation scheme "
        "(velocity b_k <= min_i v_i^2/q'_i(s_k)^2 at gridpoints, |q' a + q'' b_mid| <= alpha at "
        "midpoints), gamma = (0,0)."
    )
    out = {
        "note": note, "versions": vers, "date": date,
        "problem": {"robot": S.PARAMS,
                    "path": "x=0.35cos(2 pi s), y=0.3, z=0.1 sin(2 pi s)+0.2, yaw=0, s in [0,1]",
                    "b_start": 0.0, "b_end": 0.0, "grid": "uniform", "taubar": S.TAU_LIM.tolist()},
        "cases": cases,
        "extra_vel_acc": {"vel_limits": VEL_LIM.tolist(), "acc_limits": ACC_LIM.tolist(),
                          "cases": extra},
    }
    os.makedirs(FIXTURES, exist_ok=True)
    path = os.path.join(FIXTURES, "cvxpy_scara.json")
    with open(path, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    print("wrote", path)


if __name__ == "__main__":
    main()
