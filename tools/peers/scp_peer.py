"""Peer SCP for limits with sqrt(b) terms (viscous friction, torque-speed lines, power limits).

Writes crates/ctopp/tests/fixtures/scp_peer.json.  Developer tool; CI never runs it.

    /work/peers-venv/bin/python tools/peers/scp_peer.py          # every case
    /work/peers-venv/bin/python tools/peers/scp_peer.py energy   # only the energy case, merged

Method (Debrouwere et al., IEEE TRO 2013), written from the maths, not from ctopp's code: on the
formulation §2 grid (b at grid points, a and the torque at midpoints with bm = (b_k + b_k+1)/2),
the torque is tau = m a + c bm + g + d sqrt(bm) with d = D q'.  Every limit side has the form
    lin(a, bm) + e sqrt(bm) + h / sqrt(bm) <= r,   h <= 0.
Each iteration solves, with cvxpy + Clarabel, the convex program that keeps the convex parts
exactly (e < 0: e * cp.sqrt(bm), a cone) and replaces the concave parts by their tangents at the
previous iterate's bm0 (e > 0: sqrt(bm) <= sqrt(bm0)/2 + bm/(2 sqrt(bm0)); h < 0:
1/sqrt(bm) >= (3 bm0 - bm)/(2 bm0^1.5)).  The first reference is the optimum without friction,
torque-speed or power terms (shrunk by 4 while the first subproblem is infeasible).  Stops when
the relative duration change is <= 1e-9 or after 60 iterations (every iterate is feasible,
so the fixture's best_duration is the smallest of those Clarabel solved to full accuracy).

Dynamics: the UR5 from Pinocchio (pin.rnea on examples/urdf/ur5_damping.urdf, its damping read by
Pinocchio's URDF parser as model.damping and added as D qd), the spline as scipy CubicSpline with
chord-length knots and natural ends; the SCARA from tools/peers/scara.py (formulation §3) with
the ellipse of the demo.  Durations are recomputed from b alone: T = sum 2 ds/(sqrt b_k + sqrt b_k+1).
"""
import datetime
import json
import os
import sys
import time
from importlib.metadata import version

import cvxpy as cp
import numpy as np
import pinocchio as pin
from scipy.interpolate import CubicSpline

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import scara as S  # noqa: E402

ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
FIXTURE = os.path.join(ROOT, "crates", "ctopp", "tests", "fixtures", "scp_peer.json")

UR5_WAYPOINTS = np.array([
    [0.0, -1.57, 1.57, -1.57, -1.57, 0.0],
    [0.8, -1.2, 1.2, -1.0, -1.2, 0.5],
    [1.5, -0.8, 0.6, -0.8, -0.8, 1.0],
    [0.9, -1.4, 1.6, -1.8, -1.5, 0.3],
    [0.2, -1.0, 1.0, -1.2, -1.4, -0.4],
])
SCARA_VISCOUS = np.array([0.4, 0.2, 0.01, 5.0])
TOL = 1e-9
MAX_IT = 60


def chord_knots(w):
    d = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(w, axis=0), axis=1))])
    k = d / d[-1]
    k[-1] = 1.0
    return k


def ur5_data(n_points):
    model = pin.buildModelFromUrdf(os.path.join(ROOT, "examples", "urdf", "ur5_damping.urdf"))
    model.gravity.linear = np.array([0.0, 0.0, -9.81])
    data = model.createData()
    spline = CubicSpline(chord_knots(UR5_WAYPOINTS), UR5_WAYPOINTS, bc_type="natural")
    s = np.linspace(0.0, 1.0, n_points)
    smid = 0.5 * (s[1:] + s[:-1])
    q, qp, qpp = spline(smid), spline(smid, 1), spline(smid, 2)
    zero = np.zeros(6)
    m, c, g = (np.zeros((len(smid), 6)) for _ in range(3))
    for k in range(len(smid)):
        g[k] = pin.rnea(model, data, q[k], zero, zero)
        m[k] = pin.rnea(model, data, q[k], zero, qp[k]) - g[k]
        c[k] = pin.rnea(model, data, q[k], qp[k], qpp[k]) - g[k]
    damping = np.array(model.damping)
    return {
        "s": s, "qp_mid": qp, "qp_grid": spline(s, 1), "m": m, "c": c, "g": g,
        "d": damping * qp, "damping": damping,
        "torque": np.array(model.effortLimit), "velocity": np.array(model.velocityLimit),
    }


def scara_data(n_points, viscous):
    s = np.linspace(0.0, 1.0, n_points)
    smid = 0.5 * (s[1:] + s[:-1])
    m, c, g = S.path_coeffs(smid)
    _, qp, _ = S.path_q(smid)
    return {
        "s": s, "qp_mid": qp, "qp_grid": None, "m": m, "c": c, "g": g, "d": viscous * qp,
        "damping": viscous, "torque": np.array(S.TAU_LIM), "velocity": None,
    }


def limit_sides(P, torque_speed=None, power=None):
    """Every side as (A, B, E, H, R) arrays (N, n): A a + B bm + E sqrt(bm) + H/sqrt(bm) <= R."""
    m, c, g, d = P["m"], P["c"], P["g"], P["d"]
    lim = np.tile(P["torque"], (m.shape[0], 1))
    z = np.zeros_like(m)
    sides = [(m, c, d, z, lim - g), (-m, -c, -d, z, lim + g)]
    if torque_speed is not None:
        stall, no_load = torque_speed
        slope = stall / no_load * np.abs(P["qp_mid"])
        st = np.tile(stall, (m.shape[0], 1))
        sides += [(m, c, d + slope, z, st - g), (-m, -c, -d + slope, z, st + g)]
    if power is not None:
        speed = np.abs(P["qp_mid"])
        # a power row binds only where |q'| sqrt(bm) > P / tau_max; bm is bounded by the
        # velocity limits at the interval's ends and, with torque-speed lines, by the no-load
        # speeds at the midpoint: rows that cannot bind are left out (and keep Clarabel sane)
        cap = np.full(m.shape[0], np.inf)
        if P["velocity"] is not None:
            with np.errstate(divide="ignore"):
                bbar = np.min((P["velocity"] / np.abs(P["qp_grid"])) ** 2, axis=1)
            cap = np.maximum(bbar[1:], bbar[:-1])
        tau_max = P["torque"]
        if torque_speed is not None:
            with np.errstate(divide="ignore"):
                cap = np.minimum(cap, np.min((torque_speed[1] / speed) ** 2, axis=1))
            tau_max = np.minimum(tau_max, torque_speed[0])
        binds = speed * np.sqrt(cap)[:, None] * tau_max > power
        h = np.where(binds, -np.tile(power, (m.shape[0], 1)) / np.maximum(speed, 1e-300), 0.0)
        sides += [(m * binds, c * binds, d * binds, h, -g * binds),
                  (-m * binds, -c * binds, -d * binds, h, g * binds)]
    return sides


def solve(P, sides, bm0, exact_sqrt=True, energy=0.0):
    """One convex subproblem linearized at bm0 (None: drop every sqrt(b) term).

    With an energy weight the cost is sum_k dt_k (1 + energy * sum_i (tau_ik / tau_bar_i)^2),
    dt_k = 2 ds_k / (sqrt b_k + sqrt b_k+1), as 2 ds_k quad_over_lin([1, sqrt(energy) tau~_k],
    cc_k + cc_k+1), tau~ = tau / tau_bar with the friction term d sqrt(bm) replaced by its
    tangent at bm0 (dropped without bm0)."""
    s = P["s"]
    N = len(s) - 1
    ds = np.diff(s)
    b = cp.Variable(N + 1)
    cc = cp.Variable(N + 1)
    w = cp.Variable(N)
    a = cp.multiply(1.0 / (2 * ds), b[1:] - b[:-1])
    bm = 0.5 * (b[1:] + b[:-1])
    col = lambda v: cp.reshape(v, (N, 1), order="C")  # noqa: E731
    cons = [b[0] == 0, b[N] == 0, b >= 0, cc <= cp.sqrt(b), cc[0] <= 0, cc[N] <= 0,
            w >= cp.inv_pos(cc[1:] + cc[:-1])]
    if P["velocity"] is not None:
        with np.errstate(divide="ignore"):
            bbar = np.min(np.where(np.abs(P["qp_grid"]) > 0,
                                   (P["velocity"] / np.abs(P["qp_grid"])) ** 2, np.inf), axis=1)
        fin = np.isfinite(bbar)
        cons.append(b[fin] <= bbar[fin])
    unit = 1.0 / np.tile(P["torque"], (N, 1))  # rows in units of the torque limit
    for A, B, E, H, R in sides:
        if bm0 is None and np.any(H < 0):
            continue  # the reference has no power rows
        if bm0 is not None and np.any(H < 0):
            # power rows in units of their bound P/(|q'| sqrt(bm0)) at the reference
            u = np.where(H < 0, np.sqrt(bm0)[:, None] / np.maximum(-H, 1e-300), 1.0)
        else:
            u = unit
        A, B, E, H, R = (u * X for X in (A, B, E, H, R))
        expr = cp.multiply(A, col(a)) + cp.multiply(B, col(bm))
        rhs = R.copy()
        if bm0 is not None:
            r0 = np.sqrt(bm0)[:, None]
            Ep, En = np.maximum(E, 0.0), np.minimum(E, 0.0)
            expr = expr + cp.multiply(Ep / (2 * r0), col(bm))       # tangent of sqrt
            rhs = rhs - Ep * r0 / 2
            if exact_sqrt and np.any(En < 0):
                expr = expr + cp.multiply(En, col(cp.sqrt(bm)))     # convex part kept
            Hn = np.minimum(H, 0.0)
            expr = expr - cp.multiply(Hn / (2 * r0 ** 3), col(bm))  # tangent of 1/sqrt
            rhs = rhs - 1.5 * Hn / r0
        cons.append(expr <= rhs)
    if energy > 0.0:
        tau_bar = np.tile(P["torque"], (N, 1))
        cm, gm = P["c"], P["g"]
        if bm0 is not None:
            r0 = np.sqrt(bm0)[:, None]
            cm, gm = cm + P["d"] / (2 * r0), gm + P["d"] * r0 / 2
        tau = (cp.multiply(P["m"] / tau_bar, col(a)) + cp.multiply(cm / tau_bar, col(bm))
               + gm / tau_bar)
        ones = np.ones((N, 1))
        stacked = cp.hstack([ones, np.sqrt(energy) * tau])
        cost = sum(2 * ds[k] * cp.quad_over_lin(stacked[k, :], cc[k] + cc[k + 1])
                   for k in range(N))
        prob = cp.Problem(cp.Minimize(cost), cons)
    else:
        prob = cp.Problem(cp.Minimize(cp.sum(2 * cp.multiply(ds, w))), cons)
    # tight tolerances first; Clarabel's defaults (1e-8) where those fail numerically
    for opts in (dict(tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10, max_iter=400), {}):
        try:
            prob.solve(solver="CLARABEL", **opts)
        except cp.error.SolverError as e:
            status = str(e)
            continue
        status = prob.status
        if status in ("optimal", "optimal_inaccurate"):
            break
    if prob.status not in ("optimal", "optimal_inaccurate") or b.value is None:
        return None, status
    return np.maximum(np.array(b.value), 0.0), prob.status


def duration(s, b):
    return float(np.sum(2 * np.diff(s) / (np.sqrt(b[1:]) + np.sqrt(b[:-1]))))


def max_violation(P, sides, b):
    """Largest relative excess of the true (nonlinear) rows on b."""
    s = P["s"]
    ds = np.diff(s)
    a = (b[1:] - b[:-1]) / (2 * ds)
    bm = 0.5 * (b[1:] + b[:-1])
    r = np.sqrt(bm)[:, None]
    worst = 0.0
    for A, B, E, H, R in sides:
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = np.where(H < 0, H / np.maximum(r, 1e-300), 0.0)
        ex = A * a[:, None] + B * bm[:, None] + E * r + inv - R
        scale = np.where(H < 0, -H / np.maximum(r, 1e-300), np.abs(R) + 1.0)
        scale = np.where(H < 0, scale, np.tile(P["torque"], (len(bm), 1)))
        worst = max(worst, float(np.max(ex / scale)))
    return worst


def objective(P, b, energy):
    """Duration + energy * sum_k dt_k sum_i (tau_ik / tau_bar_i)^2, tau with d sqrt(bm)."""
    s = P["s"]
    ds = np.diff(s)
    dt = 2 * ds / (np.sqrt(b[1:]) + np.sqrt(b[:-1]))
    a = (b[1:] - b[:-1]) / (2 * ds)
    bm = 0.5 * (b[1:] + b[:-1])
    tau = P["m"] * a[:, None] + P["c"] * bm[:, None] + P["g"] + P["d"] * np.sqrt(bm)[:, None]
    return float(np.sum(dt) + energy * np.sum(dt[:, None] * (tau / P["torque"]) ** 2))


def scp_energy(P, sides, energy):
    """The SCP with an energy weight: accepted while the true objective decreases."""
    ref, status = solve(P, sides, None, energy=energy)
    if ref is None:
        raise RuntimeError(f"frictionless reference: {status}")
    s = P["s"]
    b = ref
    values, durations = [], []
    change = float("inf")
    while len(values) < MAX_IT:
        bm0 = np.maximum(0.5 * (b[1:] + b[:-1]), 1e-12 * np.max(b))
        nb, status = solve(P, sides, bm0, energy=energy)
        if nb is None:
            break
        J = objective(P, nb, energy)
        if values:
            change = (values[-1] - J) / J
            if change < 0:
                break
        b = nb
        values.append(J)
        durations.append(duration(s, b))
        print(f"  it {len(values)}: J = {J:.10f}  T = {durations[-1]:.10f}  change {change:.2e}")
        if abs(change) <= TOL:
            break
    return {
        "best_objective": values[-1],
        "duration": durations[-1],
        "objectives": values,
        "durations": durations,
        "final_change": change,
        "iterations": len(values),
        "max_violation": max_violation(P, sides, b),
        "b": b.tolist(),
    }


def energy_case():
    """The UR5 damping case on 201 points with energy weight 1 (merged into the fixture)."""
    n, gamma = 201, 1.0
    P = ur5_data(n)
    res = scp_energy(P, limit_sides(P), gamma)
    res.update({"name": "ur5_damping_energy", "grid_points": n, "energy": gamma,
                "viscous": P["damping"].tolist(),
                "description": "ur5_damping on 201 points, objective T + 1.0 * sum dt "
                               "(tau/effort)^2 with tau including D qd; SCP with the "
                               "objective's friction term by its tangent at the previous "
                               "iterate, accepted while the true objective decreases"})
    with open(FIXTURE) as f:
        out = json.load(f)
    out["cases"] = [c for c in out["cases"] if c["name"] != res["name"]] + [res]
    out["energy_note"] = (
        f"ur5_damping_energy added by `scp_peer.py energy` on {datetime.date.today().isoformat()}"
        " (the other cases untouched)")
    with open(FIXTURE, "w", encoding="utf-8") as f:
        json.dump(out, f, indent=1, ensure_ascii=False)
        f.write("\n")
    print("merged", res["name"], "into", FIXTURE)


def scp(P, sides):
    ref, status = solve(P, sides, None)
    if ref is None:
        raise RuntimeError(f"frictionless reference: {status}")
    s = P["s"]
    bm0 = np.maximum(0.5 * (ref[1:] + ref[:-1]), 1e-12 * np.max(ref))
    shrinks = 0
    while True:
        b, status = solve(P, sides, bm0)
        if b is not None:
            break
        shrinks += 1
        if shrinks > 8:
            raise RuntimeError(f"no feasible start: {status}")
        bm0 = bm0 / 4
    durations = [duration(s, b)]
    statuses = [status]
    violations = [max_violation(P, sides, b)]
    change = float("inf")
    t0 = time.time()
    while len(durations) < MAX_IT:
        bm0 = np.maximum(0.5 * (b[1:] + b[:-1]), 1e-12 * np.max(b))
        nb, status = solve(P, sides, bm0)
        if nb is None:
            break
        T = duration(s, nb)
        change = (durations[-1] - T) / T
        b = nb
        durations.append(T)
        statuses.append(status)
        violations.append(max_violation(P, sides, b))
        print(f"  it {len(durations)}: T = {T:.10f}  change {change:.2e}  "
              f"viol {violations[-1]:.1e} {status}")
        if abs(change) <= TOL:
            break
    # Clarabel's reduced-accuracy stops ("optimal_inaccurate") land ~8e-7 above the optimal ones
    optimal = [i for i, st in enumerate(statuses) if st == "optimal"] or list(range(len(durations)))
    best = min(optimal, key=lambda i: durations[i])
    return {
        "best_iteration": best + 1,
        "best_duration": durations[best],
        "frictionless_duration": duration(s, ref),
        "durations": durations,
        "statuses": statuses,
        "duration": durations[-1],
        "final_change": change,
        "iterations": len(durations),
        "start_shrinks": shrinks,
        "max_violation": max(violations),
        "b": b.tolist(),
        "wall_s": time.time() - t0,
    }


def main():
    cases = []
    n = 1001
    ur5 = ur5_data(n)
    ts = (np.array([150.0, 150.0, 150.0, 28.0, 28.0, 28.0]), np.array([6.0, 6.0, 6.0, 6.4, 6.4, 6.4]))
    pw = np.array([200.0, 200.0, 200.0, 40.0, 40.0, 40.0])
    scara = scara_data(n, SCARA_VISCOUS)
    for name, P, kw, desc in [
        ("ur5_damping", ur5, {}, "UR5 damping 40,40,40,8,8,8; URDF effort and velocity limits"),
        ("ur5_damping_torque_speed_power", ur5, {"torque_speed": ts, "power": pw},
         "as ur5_damping plus torque_speed stall = effort, no_load_speed = 6, 6, 6, 6.4, 6.4, "
         "6.4 rad/s and power 200, 200, 200, 40, 40, 40 W"),
        ("scara_damping", scara, {}, "demo SCARA + ellipse, viscous 0.4, 0.2, 0.01, 5.0, "
         "torque limits 8, 4, 1, 15"),
    ]:
        print(name)
        sides = limit_sides(P, **kw)
        res = scp(P, sides)
        res.update({"name": name, "description": desc, "grid_points": n})
        if "torque_speed" in kw:
            res["torque_speed"] = {"stall": kw["torque_speed"][0].tolist(),
                                   "no_load_speed": kw["torque_speed"][1].tolist()}
            res["power"] = kw["power"].tolist()
        res["viscous"] = P["damping"].tolist()
        cases.append(res)
        print(f"  T = {res['duration']:.10f} ({res['iterations']} it), frictionless "
              f"{res['frictionless_duration']:.10f}")
    date = datetime.date.today().isoformat()
    vers = {p: version(p) for p in ("cvxpy", "clarabel", "pin", "numpy", "scipy")}
    vers["python"] = sys.version.split()[0]
    out = {
        "note": (
            f"Made by tools/peers/scp_peer.py on {date} with cvxpy {vers['cvxpy']}, clarabel "
            f"{vers['clarabel']}, pin {vers['pin']}, numpy {vers['numpy']}, scipy {vers['scipy']}, "
            f"Python {vers['python']}. SCP (Debrouwere 2013) on the formulation §2 grid: convex "
            "sqrt terms kept as cones, concave ones replaced by tangents at the previous iterate, "
            "first reference the frictionless optimum; stop at |relative change| <= 1e-9. "
            "UR5 from Pinocchio on examples/urdf/ur5_damping.urdf (tau = rnea + D qd), waypoints "
            "below, chord-length knots, natural cubic spline; SCARA from tools/peers/scara.py. "
            "b at the grid points; durations recomputed from b."
        ),
        "versions": vers,
        "date": date,
        "ur5_waypoints": UR5_WAYPOINTS.tolist(),
        "cases": cases,
    }
    with open(FIXTURE, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    print("wrote", FIXTURE)


if __name__ == "__main__":
    if sys.argv[1:] == ["energy"]:
        energy_case()
    else:
        main()
