"""Robots, paths, problems, solutions and trajectories pickle, and come back equal."""

import pickle

import numpy as np
import pytest

import ctopp
from conftest import SEED_TORQUE, URDF, scara_spline, seed_ellipse, seed_problem


def roundtrip(obj):
    return pickle.loads(pickle.dumps(obj))


def test_robots_and_paths_roundtrip():
    q = np.array([0.2, 0.5, -0.1, 0.03])
    for robot in [ctopp.Robot.scara(masses=[3, 1.5, 0.3, 0.5], gravity=9.0),
                  ctopp.Robot.urdf(URDF / "scara.urdf", base_link="world", tip_link="tool0")]:
        again = roundtrip(robot)
        assert again.kind == robot.kind and again.joint_names == robot.joint_names
        assert np.array_equal(again.inverse_dynamics(q, q, q), robot.inverse_dynamics(q, q, q))
    spline = scara_spline()
    assert np.array_equal(roundtrip(spline).eval(0.37)[2], spline.eval(0.37)[2])
    for path in [seed_ellipse(), ctopp.ToolPath.line([0, 0.3, 0], [0.1, 0.3, 0.1], end_yaw=0.3),
                 ctopp.ToolPath.arc([0, 0.3, 0.1], [0.1, 0, 0], [0, 0.1, 0], 0.0, 2.0)]:
        assert np.array_equal(roundtrip(path).sample(0.3)[1], path.sample(0.3)[1])


def test_urdf_robot_pickles_its_text_not_its_file(tmp_path):
    copy = tmp_path / "arm.urdf"
    copy.write_text((URDF / "ur5.urdf").read_text())
    robot = ctopp.Robot.urdf(copy, base_link="base_link", tip_link="tool0")
    data = pickle.dumps(robot)
    copy.unlink()
    assert pickle.loads(data).dof == 6


@pytest.mark.parametrize("make", [
    lambda: seed_problem(grid_points=301, energy=0.1),
    lambda: ctopp.Problem(ctopp.Robot.scara(), scara_spline(), torque=SEED_TORQUE,
                          velocity=[3, 3, 3, 1], guarantee=False),
])
def test_problems_roundtrip_and_solve_identically(make):
    problem = make()
    again = roundtrip(problem)
    assert again.limits == problem.limits
    assert again.solve().duration == problem.solve().duration


def test_toml_problems_roundtrip(examples):
    problem = ctopp.Problem.from_toml(examples / "panda_waypoints.toml", guarantee=False)
    again = roundtrip(problem)
    assert again.solve().duration == problem.solve().duration
    assert again.solve().summary["guarantee"] is None


def test_solutions_roundtrip_with_their_numbers(tmp_path):
    sol = seed_problem().solve()
    again = roundtrip(sol)
    for name in ["duration", "objective", "status", "solver", "iterations"]:
        assert getattr(again, name) == getattr(sol, name)
    for name in ["s", "sd", "sdd", "b", "t"]:
        assert np.array_equal(getattr(again, name), getattr(sol, name))
    assert again.summary == sol.summary
    assert np.array_equal(again.sample(1000.0).tau, sol.sample(1000.0).tau)
    assert np.array_equal(again.sample(300.0).q, sol.sample(300.0).q)
    # write() of an unpickled solution re-derives the library objects by solving again.
    names = again.write(tmp_path / "out", plots=False)
    assert "summary.json" in names


def test_trajectories_roundtrip():
    tr = seed_problem(grid_points=201).solve().sample(200.0)
    again = roundtrip(tr)
    assert len(again) == len(tr) and again.dof == tr.dof
    for name in ["t", "s", "sd", "sdd", "q", "qd", "qdd", "tau"]:
        assert np.array_equal(getattr(again, name), getattr(tr, name))
