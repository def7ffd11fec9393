"""Shared fixtures: the repository's example files, the CLI, and the seed SCARA problems."""

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import ctopp

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
URDF = EXAMPLES / "urdf"
SEED_TORQUE = [8.0, 4.0, 1.0, 15.0]


@pytest.fixture(scope="session")
def examples():
    return EXAMPLES


def seed_ellipse():
    """The seed problem's path of formulation §3: a vertical ellipse at constant yaw."""
    return ctopp.ToolPath.ellipse(center=[0, 0.3, 0.2], u=[0.35, 0, 0], v=[0, 0, 0.1], yaw=0.0)


def seed_problem(**kwargs):
    kwargs.setdefault("torque", SEED_TORQUE)
    return ctopp.Problem(ctopp.Robot.scara(), seed_ellipse(), **kwargs)


def scara_spline():
    """A joint-space spline for the SCARA, through five waypoints inside its workspace."""
    waypoints = np.array([
        [0.0, 0.9, 0.0, 0.0],
        [0.4, 1.2, -0.3, 0.05],
        [0.9, 0.8, -0.5, 0.12],
        [0.5, 0.3, 0.2, 0.08],
        [-0.2, 0.6, 0.1, 0.02],
    ])
    return ctopp.JointSpline(waypoints, ends="clamped")


def cli_path():
    """The `ctopp` binary (set by run-tests.sh); None when it is not there."""
    exe = os.environ.get("CTOPP_CLI")
    if exe and pathlib.Path(exe).is_file():
        return exe
    return None


def run_cli(args, cwd=None):
    """Runs the CLI, returning (exit code, stdout, stderr)."""
    exe = cli_path()
    if exe is None:
        pytest.skip("the ctopp CLI binary is not built (run python/run-tests.sh)")
    done = subprocess.run([exe, *args], capture_output=True, text=True, cwd=cwd, timeout=300)
    return done.returncode, done.stdout, done.stderr


def cli_summary(problem_file, tmp_path, *flags):
    """summary.json of `ctopp solve problem_file --no-plots [flags]`."""
    out = tmp_path / "cli-out"
    code, _, err = run_cli(["solve", str(problem_file), "--out", str(out), "--no-plots", *flags])
    assert code == 0, err
    return json.loads((out / "summary.json").read_text())
