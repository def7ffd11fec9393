"""Jerk limits from Python: the same answer as the problem file through the CLI's pipeline, and
a sampled trajectory whose jerk (and a 1 kHz controller's differences) stay within the limits,
checked here with numpy."""

import numpy as np
import pytest

import ctopp

WAYPOINTS = [[0.0, 0.0, 0.0], [0.6, -0.3, 0.2], [0.9, 0.2, 0.5], [1.2, 0.4, 0.3]]
LIMITS = dict(velocity=[1.0, 1.2, 1.5], acceleration=[3.0, 3.0, 4.0], jerk=[10.0, 12.0, 15.0])


def problem(**extra):
    path = ctopp.JointSpline(WAYPOINTS, knots=[0.0, 1 / 3, 2 / 3, 1.0], ends="natural")
    return ctopp.Problem(ctopp.Robot.kinematic(3), path, grid_points=301, **{**LIMITS, **extra})


def test_python_and_the_problem_file_agree(tmp_path):
    sol = problem().solve()
    toml = tmp_path / "p.toml"
    toml.write_text(
        "[robot]\nmodel = \"kinematic\"\njoints = 3\n\n[path]\nkind = \"waypoints\"\n"
        f"waypoints = {WAYPOINTS}\nknots = [0.0, {1 / 3!r}, {2 / 3!r}, 1.0]\nends = \"natural\"\n\n"
        f"[limits]\nvelocity = {LIMITS['velocity']}\nacceleration = {LIMITS['acceleration']}\n"
        f"jerk = {LIMITS['jerk']}\n\n[grid]\npoints = 301\n"
    )
    other = ctopp.Problem.from_toml(str(toml)).solve()
    assert sol.duration == pytest.approx(other.duration, rel=1e-12)
    third = sol.summary["third_order"]
    assert third["converged"]
    assert sol.duration > third["second_order_duration"]


def test_sampled_jerk_and_differences_hold():
    sol = problem().solve()
    tr = sol.sample(1000.0)
    jerk = np.array(LIMITS["jerk"])
    assert np.all(np.abs(tr.qddd) <= jerk * 1.001)
    # a position controller's third difference, at rest before and after
    q = np.vstack([np.repeat(tr.q[:1], 3, axis=0), tr.q, np.repeat(tr.q[-1:], 3, axis=0)])
    d3 = np.diff(q, n=3, axis=0) / 1e-3**3
    assert np.all(np.abs(d3) <= jerk * 1.001)
    assert tr.sdd[0] == 0.0 and tr.sd[0] == 0.0


def test_bad_jerk_is_refused_by_key():
    with pytest.raises(ValueError, match="limits.jerk"):
        problem(jerk=[0.0, 1.0, 1.0])
