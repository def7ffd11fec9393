"""Writes crates/ctopp/tests/fixtures/scipy_splines.json: scipy's CubicSpline (not-a-knot,
natural, clamped) and CubicHermiteSpline on knots in a range other than [0, 1], evaluated with
their first three derivatives, for tests/spline_inputs.rs to compare JointSplinePath against;
and under "quintic" scipy's make_interp_spline(k=5) with the end conditions of ctopp's
spline = "quintic" (natural: third and fourth derivatives 0, clamped: first and second
derivatives 0 at both ends), for tests/quintic.rs.

Run from the repo root: $PEERS_VENV/bin/python tools/peers/scipy_splines.py (needs scipy only).
"""
import json
import pathlib

import numpy as np
import scipy
from scipy.interpolate import CubicHermiteSpline, CubicSpline, make_interp_spline

OUT = pathlib.Path("crates/ctopp/tests/fixtures/scipy_splines.json")

# ctopp's quintic end conditions as make_interp_spline's bc_type: (order, value) at each end
# (zero for each of the 3 joints)
def _zero_ends(orders):
    side = [(k, np.zeros(3)) for k in orders]
    return (side, side)


QUINTIC_ENDS = {"natural": _zero_ends([3, 4]), "clamped": _zero_ends([1, 2])}


def sample(spline, x):
    """Values and the first three derivatives at x (rows: points, columns: joints)."""
    return {
        "x": x.tolist(),
        "q": spline(x).tolist(),
        "dq": spline(x, 1).tolist(),
        "ddq": spline(x, 2).tolist(),
        "dddq": spline(x, 3).tolist(),
    }


def main():
    rng = np.random.default_rng(21)
    waypoints = np.array(
        [[0.0, 0.0, 0.1], [0.5, -0.3, 0.1], [1.2, 0.4, 0.0], [0.9, 1.0, -0.2], [0.2, 0.8, 0.3],
         [-0.4, 0.5, 0.6], [0.1, -0.2, 0.2]]
    )
    knots = np.array([2.0, 2.7, 3.1, 4.5, 5.0, 6.2, 8.0])  # toppra's ss: any increasing range
    x = np.sort(np.concatenate([knots, rng.uniform(knots[0], knots[-1], 40)]))
    cases = []
    for bc in ["not-a-knot", "natural", "clamped"]:
        for n in [7, 4, 3, 2]:
            spline = CubicSpline(knots[:n], waypoints[:n], bc_type=bc)
            xs = x[(x >= knots[0]) & (x <= knots[n - 1])]
            cases.append({"kind": "spline", "ends": bc, "knots": knots[:n].tolist(),
                          "waypoints": waypoints[:n].tolist(), **sample(spline, xs)})
    velocities = rng.uniform(-1.0, 1.0, waypoints.shape)
    hermite = CubicHermiteSpline(knots, waypoints, velocities)
    cases.append({"kind": "hermite", "knots": knots.tolist(), "waypoints": waypoints.tolist(),
                  "velocities": velocities.tolist(), **sample(hermite, x)})
    quintic = []
    for ends, bc in QUINTIC_ENDS.items():
        # two points with natural ends leave every quadratic: scipy's system is singular there
        for n in [7, 4, 3, 2] if ends == "clamped" else [7, 4, 3]:
            spline = make_interp_spline(knots[:n], waypoints[:n], k=5, bc_type=bc)
            xs = x[(x >= knots[0]) & (x <= knots[n - 1])]
            quintic.append({"kind": "quintic", "ends": ends, "knots": knots[:n].tolist(),
                            "waypoints": waypoints[:n].tolist(), **sample(spline, xs)})
    note = ("made by tools/peers/scipy_splines.py, run from the repo root with a venv from "
            "tools/peers/setup.sh (or any with numpy and scipy); do not edit by hand")
    fixture = {"note": note, "scipy": scipy.__version__, "cases": cases, "quintic": quintic}
    OUT.write_text(json.dumps(fixture, indent=1) + "\n")
    print(f"wrote {OUT} ({len(cases)} cubic and {len(quintic)} quintic cases, "
          f"scipy {scipy.__version__})")


if __name__ == "__main__":
    main()
