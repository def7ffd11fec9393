"""Peer fixtures from Pinocchio (PyPI package `pin`) for ctopp's URDF loader and RNEA.

Writes crates/ctopp/tests/fixtures/pinocchio_<robot>.json for examples/urdf/{ur5,panda}.urdf.
Developer tool; CI never runs it.

    /work/peers-venv/bin/pip install pin
    /work/peers-venv/bin/python tools/peers/pinocchio_fixtures.py

For each robot, at 20 random states (seeded; q uniform within the position limits, q̇ and q̈
uniform in [-2, 2]): inverse dynamics `pin.rnea` (gravity [0, 0, -9.81] in the root frame),
the placement of the tip frame `data.oMf[tip]` after `framesForwardKinematics`, and the tip
frame's geometric Jacobian `computeFrameJacobian(..., LOCAL_WORLD_ALIGNED)`: rows 0-2 the linear
velocity of the tip origin, rows 3-5 the angular velocity, both in root (world) coordinates.
Pinocchio's model is built by `buildModelFromUrdf` (fixed joints become frames, their child
inertias are merged into the parent body), rooted at the URDF root link (`world`).
"""
import datetime
import json
import os
import sys
from importlib.metadata import version

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
FIXTURES = os.path.join(ROOT, "crates", "ctopp", "tests", "fixtures")
ROBOTS = {"ur5": "tool0", "panda": "panda_hand_tcp"}
STATES = 20
GRAVITY = [0.0, 0.0, -9.81]


def fixture(name, tip, rng):
    urdf = os.path.join(ROOT, "examples", "urdf", f"{name}.urdf")
    model = pin.buildModelFromUrdf(urdf)
    model.gravity.linear = np.array(GRAVITY)
    data = model.createData()
    fid = model.getFrameId(tip)
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    states = []
    for _ in range(STATES):
        q = rng.uniform(lo, hi)
        qd = rng.uniform(-2.0, 2.0, model.nv)
        qdd = rng.uniform(-2.0, 2.0, model.nv)
        tau = pin.rnea(model, data, q, qd, qdd)
        pin.framesForwardKinematics(model, data, q)
        placement = data.oMf[fid]
        jac = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        states.append({
            "q": q.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist(), "tau": tau.tolist(),
            "tip_translation": placement.translation.tolist(),
            "tip_rotation_rows": placement.rotation.tolist(),
            "jacobian_rows": jac.tolist(),
        })
    return {
        "urdf": f"examples/urdf/{name}.urdf",
        "base_link": "world",
        "tip_link": tip,
        "joint_names": [model.names[i] for i in range(1, model.njoints)],
        "gravity": GRAVITY,
        "jacobian_frame": "LOCAL_WORLD_ALIGNED: rows (vx, vy, vz, wx, wy, wz) of the tip origin, world axes",
        "states": states,
    }


def main():
    date = datetime.date.today().isoformat()
    vers = {"pin": version("pin"), "numpy": version("numpy"), "python": sys.version.split()[0]}
    rng = np.random.default_rng(20240611)
    os.makedirs(FIXTURES, exist_ok=True)
    for name, tip in ROBOTS.items():
        out = {
            "note": (
                f"Made by tools/peers/pinocchio_fixtures.py on {date} with pin (Pinocchio) "
                f"{vers['pin']}, numpy {vers['numpy']}, Python {vers['python']}: pin.buildModelFromUrdf"
                f" of examples/urdf/{name}.urdf, {STATES} random states (numpy default_rng seed "
                "20240611; q uniform in the position limits, qd and qdd uniform in [-2, 2]); "
                "tau = pin.rnea with gravity [0,0,-9.81] in the root (world) frame; tip placement "
                "data.oMf[tip] after framesForwardKinematics; Jacobian computeFrameJacobian with "
                "LOCAL_WORLD_ALIGNED (linear rows first). Matrices are lists of rows."
            ),
            "versions": vers,
            "date": date,
        }
        out.update(fixture(name, tip, rng))
        path = os.path.join(FIXTURES, f"pinocchio_{name}.json")
        with open(path, "w") as f:
            json.dump(out, f, indent=1)
            f.write("\n")
        print("wrote", path)


if __name__ == "__main__":
    main()
