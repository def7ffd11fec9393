"""Checks a ctopp run on any URDF arm against Pinocchio: the torques in its trajectory.csv.

Developer tool for a user's (vendor) URDF; CI never runs it and it writes nothing.

    $PEERS_VENV/bin/python tools/peers/urdf_check.py PROBLEM.toml OUTDIR

PROBLEM.toml is the problem file that `ctopp solve PROBLEM.toml --out OUTDIR` ran; its [robot]
section gives the URDF, base_link, tip_link, gravity and ignore_damping. Pinocchio's model is
`buildModelFromUrdf` of the same file with every joint off the base-to-tip chain locked at its
neutral position (zero; a gripper's fingers, for example), gravity turned from the base-link
frame into the root frame. At every sample of trajectory.csv the script computes
`pin.rnea(q, q̇, q̈) + F sign(q̇) + D q̇` (F, D: the URDF's `<dynamics friction, damping>` of
the chain's joints; D = 0 with ignore_damping) and prints the largest difference from ctopp's
`tau` columns, with the largest |tau| for scale. Exit status 1 if it exceeds --tol (N·m or N).
"""
import argparse
import os
import sys
import tomllib
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin


def chain_joint_names(model, base, tip):
    """Names of the movable joints from the base frame to the tip frame, base first."""
    stop = model.frames[model.getFrameId(base)].parentJoint
    j = model.frames[model.getFrameId(tip)].parentJoint
    names = []
    while j not in (stop, 0):
        names.append(model.names[j])
        j = model.parents[j]
    return names[::-1]


def chain_model(urdf, base, tip, gravity_base):
    """The reduced model (off-chain joints locked at neutral) and its chain's joint names."""
    full = pin.buildModelFromUrdf(urdf)
    names = chain_joint_names(full, base, tip)
    locked = [i for i in range(1, full.njoints) if full.names[i] not in names]
    model = pin.buildReducedModel(full, locked, pin.neutral(full)) if locked else full
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    model.gravity.linear = data.oMf[model.getFrameId(base)].rotation @ np.asarray(gravity_base)
    return model, names


def joint_dynamics(urdf, names):
    """Per chain joint, the URDF's Coulomb friction and viscous damping (0 where absent)."""
    found = {}
    for joint in ET.parse(urdf).getroot().findall("joint"):
        d = joint.find("dynamics")
        get = (lambda k: float(d.get(k, 0.0))) if d is not None else (lambda k: 0.0)
        found[joint.get("name")] = (get("friction"), get("damping"))
    friction = np.array([found[n][0] for n in names])
    damping = np.array([found[n][1] for n in names])
    return friction, damping


def configuration(model, angles):
    """Pinocchio's q from one value per joint (continuous joints take cos, sin)."""
    q = pin.neutral(model)
    for i, value in zip(range(1, model.njoints), angles):
        k = model.idx_qs[i]
        if model.nqs[i] == 2:
            q[k], q[k + 1] = np.cos(value), np.sin(value)
        else:
            q[k] = value
    return q


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problem")
    ap.add_argument("outdir")
    ap.add_argument("--tol", type=float, default=1e-9)
    args = ap.parse_args()
    with open(args.problem, "rb") as f:
        robot = tomllib.load(f)["robot"]
    urdf = os.path.join(os.path.dirname(os.path.abspath(args.problem)), robot["urdf"])
    if "base_link" not in robot or "tip_link" not in robot:
        sys.exit("give base_link and tip_link in the problem file's [robot] section")
    gravity = robot.get("gravity", [0.0, 0.0, -9.81])
    model, names = chain_model(urdf, robot["base_link"], robot["tip_link"], gravity)
    friction, damping = joint_dynamics(urdf, names)
    if robot.get("ignore_damping", False):
        damping = np.zeros_like(damping)
    t = np.genfromtxt(os.path.join(args.outdir, "trajectory.csv"), delimiter=",", names=True)
    n = len(names)
    cols = lambda p: np.array([t[f"{p}{i + 1}"] for i in range(n)]).T
    data = model.createData()
    worst, scale = 0.0, 0.0
    for q, qd, qdd, tau in zip(cols("q"), cols("qd"), cols("qdd"), cols("tau")):
        ref = pin.rnea(model, data, configuration(model, q), qd, qdd)
        ref = ref + friction * np.sign(qd) + damping * qd
        worst = max(worst, float(np.abs(ref - tau).max()))
        scale = max(scale, float(np.abs(tau).max()))
    print(f"{len(t)} samples, joints {', '.join(names)}: max |Δτ| {worst:.2e} (max |τ| {scale:.3g})")
    sys.exit(0 if worst <= args.tol else 1)


if __name__ == "__main__":
    main()
