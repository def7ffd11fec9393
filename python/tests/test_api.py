"""Every call of the API: robots, paths, problems, solutions, trajectories, files."""

import json
import math

import numpy as np
import pytest

import ctopp
from conftest import SEED_TORQUE, URDF, scara_spline, seed_ellipse, seed_problem


def finite_difference(f, s, h=1e-6):
    return (f(s + h) - f(s - h)) / (2 * h)


# --- robots -------------------------------------------------------------------------------

def test_scara_defaults_are_the_seed_scara():
    r = ctopp.Robot.scara()
    assert r.dof == 4 and r.kind == "scara"
    assert r.effort == SEED_TORQUE
    assert len(r.joint_names) == 4


def test_scara_keyword_overrides_change_the_dynamics():
    q, qd, qdd = np.array([0.1, 0.7, 0.0, 0.05]), np.zeros(4), np.array([1.0, 0.0, 0.0, 0.0])
    base = ctopp.Robot.scara().inverse_dynamics(q, qd, qdd)
    heavy = ctopp.Robot.scara(masses=[4.0, 1.5, 0.3, 0.5]).inverse_dynamics(q, qd, qdd)
    assert heavy[0] > base[0]
    # Gravity acts on the prismatic joint only: τ₄ = m₄ g at rest.
    still = ctopp.Robot.scara(gravity=3.0).inverse_dynamics(q, qd, np.zeros(4))
    assert still[3] == pytest.approx(0.5 * 3.0)
    assert ctopp.Robot.scara(effort=[1, 2, 3, 4]).effort == [1, 2, 3, 4]


def test_scara_refuses_non_physical_parameters():
    with pytest.raises(ctopp.Error, match="robot.masses") as e:
        ctopp.Robot.scara(masses=[1.0, -1.0, 0.3, 0.5])
    assert e.value.field.startswith("robot.masses")
    with pytest.raises(ctopp.Error, match="2 values"):
        ctopp.Robot.scara(lengths=[0.3, 0.2, 0.1])


def test_urdf_robot_reads_the_chain_and_model_limits():
    r = ctopp.Robot.urdf(URDF / "ur5.urdf", base_link="base_link", tip_link="tool0")
    assert r.dof == 6 and r.kind == "urdf"
    assert all(e is not None for e in r.effort)
    tau = r.inverse_dynamics(np.zeros(6), np.zeros(6), np.zeros(6))
    assert np.all(np.isfinite(tau)) and abs(tau[1]) > 1.0  # the shoulder holds the arm up
    no_gravity = ctopp.Robot.urdf(URDF / "ur5.urdf", base_link="base_link", tip_link="tool0",
                                gravity=[0, 0, 0])
    assert np.allclose(no_gravity.inverse_dynamics(np.zeros(6), np.zeros(6), np.zeros(6)), 0)


def test_urdf_errors_name_the_file_or_link():
    with pytest.raises(FileNotFoundError, match="cannot read the URDF file no/such/file.urdf"):
        ctopp.Robot.urdf("no/such/file.urdf")
    with pytest.raises(ctopp.UrdfError) as e:
        ctopp.Robot.urdf(URDF / "ur5.urdf", tip_link="no_such_link")
    assert "no_such_link" in str(e.value)


def test_inverse_dynamics_checks_lengths():
    with pytest.raises(ctopp.Error, match="4 joints"):
        ctopp.Robot.scara().inverse_dynamics([0, 0, 0], [0, 0, 0], [0, 0, 0])


# --- paths --------------------------------------------------------------------------------

def test_joint_spline_interpolates_and_differentiates():
    w = np.array([[0.0, 0.0], [1.0, 0.5], [1.5, -0.5], [2.0, 0.0]])
    path = ctopp.JointSpline(w, knots=[0.0, 0.3, 0.6, 1.0], ends="clamped")
    assert path.dof == 2
    assert np.allclose(path.knots, [0.0, 0.3, 0.6, 1.0])
    assert np.array_equal(path.waypoints, w)
    for k, s in enumerate(path.knots):
        assert np.allclose(path.eval(s)[0], w[k], atol=1e-12)
    assert np.allclose(path.eval(0.0)[1], 0.0, atol=1e-12)  # clamped ends
    for s in [0.1, 0.45, 0.8]:
        q, dq, ddq = path.eval(s)
        assert np.allclose(dq, finite_difference(lambda x: path.eval(x)[0], s), atol=1e-6)
        assert np.allclose(ddq, finite_difference(lambda x: path.eval(x)[1], s), atol=1e-5)


def test_quintic_joint_spline_is_smoother_and_refuses_not_a_knot():
    w = np.array([[0.0, 0.0], [1.0, 0.5], [1.5, -0.5], [2.0, 0.0]])
    path = ctopp.JointSpline(w, spline="quintic")
    assert "quintic" in repr(path)
    for k, s in enumerate(path.knots):
        assert np.allclose(path.eval(s)[0], w[k], atol=1e-12)
    # q'' is C²: its difference quotients agree from both sides of a knot
    s, h = path.knots[1], 1e-4
    left = (path.eval(s)[2] - path.eval(s - h)[2]) / h
    right = (path.eval(s + h)[2] - path.eval(s)[2]) / h
    assert np.allclose(left, right, rtol=1e-2, atol=1e-2)
    with pytest.raises(ctopp.Error, match="path.ends"):
        ctopp.JointSpline(w, spline="quintic", ends="not-a-knot")
    with pytest.raises(ctopp.Error, match="path.spline"):
        ctopp.JointSpline(w, spline="septic")


def test_joint_spline_accepts_lists_and_refuses_bad_waypoints():
    assert ctopp.JointSpline([[0, 0], [1, 1]]).dof == 2
    # A repeated waypoint is dropped with the problem file's warning; a dwell at given knots
    # is refused.
    with pytest.warns(UserWarning, match="repeat"):
        assert len(ctopp.JointSpline([[0, 0], [1, 1], [1, 1]]).waypoints) == 2
    with pytest.raises(ctopp.Error, match=r"path.waypoints\[2\]"):
        ctopp.JointSpline([[0, 0], [1, 1], [1, 1]], knots=[0, 0.5, 1])
    with pytest.raises(ctopp.Error, match="natural"):
        ctopp.JointSpline([[0, 0], [1, 1]], ends="periodic")
    with pytest.raises(ctopp.Error, match="2-D"):
        ctopp.JointSpline([0, 1, 2])


@pytest.mark.parametrize("make", [
    lambda: ctopp.ToolPath.ellipse(center=[0, 0.3, 0.2], u=[0.35, 0, 0], v=[0, 0, 0.1], yaw=0.2),
    lambda: ctopp.ToolPath.arc(center=[0, 0.3, 0.1], u=[0.1, 0, 0], v=[0, 0.1, 0],
                               start_angle=0.0, end_angle=math.pi, yaw=0.0),
    lambda: ctopp.ToolPath.line(start=[0.1, 0.3, 0.1], end=[-0.1, 0.35, 0.15], yaw=0.0, end_yaw=0.5),
])
def test_tool_paths_sample_with_exact_derivatives(make):
    path = make()
    for s in [0.2, 0.5, 0.9]:
        pose, d, dd = path.sample(s)
        assert pose.shape == (4,)
        assert np.allclose(d, finite_difference(lambda x: path.sample(x)[0], s), atol=1e-6)
        assert np.allclose(dd, finite_difference(lambda x: path.sample(x)[1], s), atol=1e-5)


def test_tool_path_errors():
    with pytest.raises(ctopp.Error, match="parallel"):
        ctopp.ToolPath.ellipse(center=[0, 0, 0], u=[1, 0, 0], v=[2, 0, 0])
    with pytest.raises(ctopp.Error, match="orthogonal|radius"):
        ctopp.ToolPath.arc(center=[0, 0, 0], u=[1, 0, 0], v=[0, 2, 0], start_angle=0, end_angle=1)
    with pytest.raises(ctopp.Error, match="no length"):
        ctopp.ToolPath.line(start=[0, 0, 0], end=[0, 0, 0])
    with pytest.raises(ctopp.Error, match="3 values"):
        ctopp.ToolPath.line(start=[0, 0], end=[0, 0, 1])


# --- problems and solutions ---------------------------------------------------------------

def test_seed_problem_solves_with_limits_held_on_the_samples():
    problem = seed_problem()
    assert problem.dof == 4 and problem.grid_points == 1001
    sol = problem.solve()
    assert 1.09 < sol.duration < 1.11
    assert sol.objective == pytest.approx(sol.duration)
    assert sol.status in ("optimal", "near-optimal")
    assert sol.solver == "reachability"
    # the guaranteed mode refines the 1001-point initial grid
    n = sol.summary["grid_points"]
    assert n >= problem.grid_points and sol.summary["guarantee"]["initial_grid_points"] == 1001
    assert sol.s.shape == (n,) and sol.sd.shape == (n,) and sol.b.shape == (n,)
    assert sol.sdd.shape == (n - 1,) and sol.t.shape == (n,)
    assert sol.t[-1] == pytest.approx(sol.duration, rel=1e-12)
    assert np.allclose(sol.sd ** 2, sol.b)
    # Exact profile relation b_{k+1} − b_k = 2 a_k Δs_k.
    assert np.allclose(np.diff(sol.b), 2 * sol.sdd * np.diff(sol.s), atol=1e-9)
    summary = sol.summary
    assert summary["duration"] == sol.duration
    guarantee = summary["guarantee"]
    tolerance = guarantee["tolerance"]
    for kind, excess in guarantee["max_violation"].items():
        assert max(excess) <= tolerance, kind
    assert max(summary["max_torque_ratio"]) <= 1.0 + tolerance
    # recomputed: the sampled torques by inverse dynamics against the limits
    tr = sol.sample(rate_hz=1000.0)
    robot = ctopp.Robot.scara()
    tau = np.array([robot.inverse_dynamics(tr.q[j], tr.qd[j], tr.qdd[j]) for j in range(len(tr))])
    assert np.max(np.abs(tau) / np.array(SEED_TORQUE)) <= 1.0 + tolerance


def test_trajectory_samples_are_exact_dynamics():
    problem = seed_problem()
    sol = problem.solve()
    tr = sol.sample(rate_hz=1000.0)
    n = len(tr)
    assert tr.dof == 4
    assert tr.t.shape == (n,) and tr.q.shape == (n, 4) and tr.tau.shape == (n, 4)
    assert tr.t[0] == 0.0 and tr.t[-1] == pytest.approx(sol.duration, rel=1e-12)
    assert np.allclose(np.diff(tr.t)[:-1], 1e-3)
    assert tr.duration == tr.t[-1]
    robot = ctopp.Robot.scara()
    for j in [0, n // 3, n // 2, n - 1]:
        assert np.allclose(robot.inverse_dynamics(tr.q[j], tr.qd[j], tr.qdd[j]), tr.tau[j], atol=1e-12)
    assert np.all(np.abs(tr.tau) <= np.array(SEED_TORQUE) * (1 + 1e-3))
    # Joint velocity is the path derivative times ṡ.
    q, dq, _ = problem.path_eval(tr.s[n // 2])
    assert np.allclose(tr.q[n // 2], q) and np.allclose(tr.qd[n // 2], dq * tr.sd[n // 2])
    coarse = sol.sample(rate_hz=100.0)
    assert len(coarse) < n and coarse.t[-1] == pytest.approx(sol.duration, rel=1e-12)
    with pytest.raises(ctopp.Error, match="rate_hz"):
        sol.sample(rate_hz=0.0)


def test_problem_keywords_all_take_effect():
    plain = seed_problem(guarantee=False).solve()
    guaranteed = seed_problem().solve()
    assert plain.duration < guaranteed.duration
    assert plain.summary["guarantee"] is None
    assert seed_problem(grid_points=201, guarantee=False).grid_points == 201
    socp = seed_problem(solver="socp", guarantee=False).solve()
    # the CLI's solver names (summary.json's "solver")
    assert socp.solver == "interior-point (path form)"
    assert socp.duration == pytest.approx(plain.duration, rel=1e-3)
    clarabel = seed_problem(solver="clarabel", guarantee=False).solve()
    assert clarabel.solver == "Clarabel"
    assert clarabel.duration == pytest.approx(socp.duration, rel=1e-6)
    energy = seed_problem(energy=0.5, guarantee=False).solve()
    assert energy.solver == "interior-point (path form)" and energy.objective > energy.duration > plain.duration
    smooth = seed_problem(torque_variation=0.1, guarantee=False).solve()
    assert smooth.duration > plain.duration
    slow = seed_problem(velocity=[1.0, 1.0, 1.0, 1.0], guarantee=False).solve()
    assert slow.duration > plain.duration
    assert np.all(np.abs(slow.sample(1000.0).qd) <= 1.0 * 1.02)
    gentle = seed_problem(acceleration=[5.0, 5.0, 5.0, 5.0], guarantee=False).solve()
    assert gentle.duration > plain.duration
    moving = seed_problem(start_speed=0.5, end_speed=0.5, guarantee=False).solve()
    assert moving.sd[0] == pytest.approx(0.5) and moving.sd[-1] == pytest.approx(0.5)
    asym = ctopp.Problem(ctopp.Robot.scara(), seed_ellipse(), torque_min=[-8, -4, -1, -15],
                         torque_max=[8, 4, 1, 15], guarantee=False).solve()
    assert asym.duration == plain.duration
    model_limits = ctopp.Problem(ctopp.Robot.scara(), seed_ellipse(), guarantee=False)
    assert model_limits.limits["torque_max"] == SEED_TORQUE
    assert model_limits.solve().duration == plain.duration
    scaled = seed_problem(energy=0.5, torque_scale=[16, 8, 2, 30], guarantee=False).solve()
    assert scaled.objective != energy.objective
    loose = seed_problem(tolerance=0.05, max_rounds=3).solve()
    assert loose.summary["guarantee"]["tolerance"] == 0.05
    assert seed_problem(rate_hz=250.0).solve().summary["rate_hz"] == 250.0


def test_problem_limits_report_their_sources():
    p = ctopp.Problem(ctopp.Robot.urdf(URDF / "ur5.urdf", base_link="base_link", tip_link="tool0"), ctopp.JointSpline(
        [[0, -1.2, 1.0, 0, 0, 0], [0.5, -1.0, 0.8, 0.2, 0.1, 0]]))
    limits = p.limits
    assert limits["sources"] == {"torque": "URDF effort", "velocity": "URDF velocity"}
    assert len(limits["velocity"]) == 6
    explicit = ctopp.Problem(ctopp.Robot.scara(), seed_ellipse(), torque=SEED_TORQUE)
    assert explicit.limits["sources"] == {"torque": "Problem argument"}


def test_spline_waypoints_outside_position_limits():
    urdf = ctopp.Robot.urdf(URDF / "panda.urdf", base_link="panda_link0", tip_link="panda_hand_tcp")
    outside = ctopp.JointSpline([[0, 0, 0, -2.0, 0, 1.5, 0], [0, 0, 0, 0.5, 0, 1.5, 0]])
    with pytest.raises(ctopp.Error, match=r"path.waypoints\[1\]\[3\]"):
        ctopp.Problem(urdf, outside)
    with pytest.warns(UserWarning, match="position limit"):
        p = ctopp.Problem(urdf, outside, position_limits="warn")
    # The path's own keyword, as the problem file's [path] position_limits.
    with pytest.warns(UserWarning, match="position limit"):
        q = ctopp.Problem(urdf, ctopp.JointSpline(outside.waypoints, position_limits="warn"))
    assert q.warnings == p.warnings
    assert p.warnings


def test_from_toml_reads_the_cli_problem_files(examples):
    p = ctopp.Problem.from_toml(examples / "scara_ellipse.toml")
    assert p.dof == 4 and p.grid_points == 1001
    text = (examples / "scara_ellipse.toml").read_text()
    q = ctopp.Problem.from_toml_str(text)
    assert q.solve().duration == p.solve().duration


def test_write_produces_the_cli_files(tmp_path):
    sol = seed_problem().solve()
    names = sol.write(tmp_path / "out", plots=False)
    assert {"trajectory.csv", "profile.csv", "summary.json"} <= set(names)
    assert not any(n.endswith((".svg", ".png")) for n in names)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary == sol.summary
    rows = (tmp_path / "out" / "trajectory.csv").read_text().splitlines()
    assert rows[0].startswith("t,s,sd,sdd,q1")
    assert len(rows) - 1 == len(sol.sample(1000.0))
    with_plots = sol.write(tmp_path / "plots")
    assert "torques.svg" in with_plots and (tmp_path / "plots" / "phase.png").is_file()


def test_write_refuses_an_unwritable_folder(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(ctopp.Error, match="not a folder"):
        seed_problem().solve().write(blocker, plots=False)


def test_reprs_and_docs():
    assert "Robot.scara" in repr(ctopp.Robot.scara())
    assert "JointSpline" in repr(scara_spline())
    sol = seed_problem(grid_points=101).solve()
    assert "duration=" in repr(sol) and "samples" in repr(sol.sample(100.0))
    for obj in [ctopp.Problem, ctopp.Robot, ctopp.Solution, ctopp.Trajectory, ctopp.JointSpline,
                ctopp.ToolPath, ctopp.solve_many, ctopp.Problem.solve, ctopp.Solution.sample]:
        assert obj.__doc__ and len(obj.__doc__) > 30, obj
    assert "torque_min" in ctopp.Problem.__text_signature__
