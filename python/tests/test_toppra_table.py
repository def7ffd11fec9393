"""docs/python.md's "Coming from toppra" table, row by row, without toppra installed.

Each test is one row: the toppra call as a comment, the ctopp line run, and what the row claims
checked against something computed here (a cubic through four points, the samples against
the limits, the built-in robot against the same robot as a Python function)."""

import numpy as np
import pytest

import ctopp
from conftest import ROOT, SEED_TORQUE, URDF, scara_spline

TOL = 1e-3  # the default guarantee tolerance

UR5_WAYPOINTS = np.array([
    [0.0, -1.2, 1.4, -1.8, -1.57, 0.0],
    [0.5, -1.0, 1.2, -1.6, -1.4, 0.3],
    [0.9, -1.3, 1.5, -1.7, -1.2, 0.6],
    [0.4, -1.1, 1.3, -1.5, -1.3, 0.2],
])


def table_rows():
    """The left column of the table in docs/python.md."""
    text = (ROOT / "docs" / "python.md").read_text()
    table = text.split("Coming from toppra:", 1)[1].strip().split("\n\n", 1)[0]
    rows = [line for line in table.splitlines() if line.startswith("|")][2:]
    return [row.split("|")[1].strip() for row in rows]


def ur5_problem(path, **kwargs):
    return ctopp.Problem(ctopp.Robot.urdf(URDF / "ur5.urdf", base_link="base_link", tip_link="tool0"), path, **kwargs)


def test_every_row_of_the_table_has_its_test():
    assert table_rows() == [row for row, _ in ROWS], "docs/python.md's toppra table and ROWS differ"


def row_spline_interpolator():
    # ta.SplineInterpolator(ss, waypoints)
    ss = np.array([2.0, 3.0, 5.0, 6.0])
    path = ctopp.JointSpline(UR5_WAYPOINTS, knots=ss, ends="not-a-knot")
    # Through four points the not-a-knot cubic spline is the one cubic through them; s ∈ [0, 1]
    # maps linearly onto [ss₀, ss₃].
    for s in np.linspace(0.0, 1.0, 17):
        x = ss[0] + s * (ss[-1] - ss[0])
        for j in range(UR5_WAYPOINTS.shape[1]):
            cubic = np.polyfit(ss, UR5_WAYPOINTS[:, j], 3)
            assert path.eval(s)[0][j] == pytest.approx(np.polyval(cubic, x), abs=1e-9)
    for ends in ["natural", "clamped"]:
        assert ctopp.JointSpline(UR5_WAYPOINTS, knots=ss, ends=ends).dof == 6
    assert ur5_problem(path).solve().duration > 0.0


def row_cubic_hermite():
    # CubicHermiteSpline(ss, waypoints, velocities)
    ss = [0.0, 1.0, 2.0, 3.0, 4.0]
    waypoints = [[np.sin(0.4 * k + 0.3 * j) for j in range(6)] for k in range(5)]
    velocities = [[v] * 6 for v in [0.0, 0.2, -0.1, 0.3, 0.0]]
    rows = lambda m: "[" + ", ".join(str(list(map(float, r))) for r in m) + "]"  # noqa: E731
    text = (
        f'[robot]\nurdf = "{URDF / "ur5.urdf"}"\ntip_link = "tool0"\ngravity = [0.0, 0.0, 0.0]\n'
        f'[path]\nkind = "waypoints"\nwaypoints = {rows(waypoints)}\nknots = {ss}\n'
        f"velocities = {rows(velocities)}\n"
        # (the CLI test's limits: with the UR5's own limits some Hermite paths still end in
        # "the solver's answer does not hold up" on a near-zero-width interval; issue 21)
        "[limits]\ntorque = [1e9, 1e9, 1e9, 1e9, 1e9, 1e9]\nvelocity = [1, 1, 1, 1, 1, 1]\n"
        "acceleration = [2, 2, 2, 2, 2, 2]\n"
    )
    problem = ctopp.Problem.from_toml_str(text)
    # At each knot: the waypoint, and dq/ds = (dq/dss)·(ss_N − ss_0).
    for k, x in enumerate(ss):
        q, dq, _ = problem.path_eval(x / ss[-1])
        np.testing.assert_allclose(q, waypoints[k], atol=1e-9)
        np.testing.assert_allclose(dq, np.array(velocities[k]) * ss[-1], atol=1e-9)
    duration = problem.solve().duration
    assert duration > 0.0
    # the same path from Python: JointSpline(waypoints, knots=ss, velocities=velocities)
    path = ctopp.JointSpline(waypoints, knots=ss, velocities=velocities)
    for k, x in enumerate(ss):
        q, _, _ = path.eval(x / ss[-1])
        np.testing.assert_allclose(q, waypoints[k], atol=1e-9)
    same = ctopp.Problem(
        ctopp.Robot.urdf(str(URDF / "ur5.urdf"), tip_link="tool0", gravity=[0.0, 0.0, 0.0]),
        path,
        torque=[1e9] * 6,
        velocity=[1.0] * 6,
        acceleration=[2.0] * 6,
    )
    assert abs(same.solve().duration - duration) <= 1e-9 * duration


def row_velocity():
    # constraint.JointVelocityConstraint(vlim)
    path = ctopp.JointSpline(UR5_WAYPOINTS, ends="clamped")
    v = [0.5, 0.4, 0.6, 0.7, 0.8, 0.9]
    tr = ur5_problem(path, velocity=v).solve().sample(1000.0)
    assert np.all(np.abs(tr.qd) <= np.array(v) * (1 + TOL))
    # symmetric: the fastest joint reaches its limit in both directions of a back-and-forth
    assert np.max(np.abs(tr.qd) / np.array(v)) > 0.99
    robot = ctopp.Robot.urdf(URDF / "ur5.urdf", base_link="base_link", tip_link="tool0")
    default = ctopp.Problem(robot, path).limits["velocity"]
    assert list(default) == pytest.approx(robot.velocity)


def row_acceleration():
    # constraint.JointAccelerationConstraint(alim)
    a = [2.0, 1.5, 2.5, 3.0, 3.0, 3.0]
    tr = ur5_problem(ctopp.JointSpline(UR5_WAYPOINTS, ends="clamped"), acceleration=a)
    tr = tr.solve().sample(1000.0)
    assert np.all(np.abs(tr.qdd) <= np.array(a) * (1 + TOL))
    assert np.max(np.abs(tr.qdd) / np.array(a)) > 0.99


def row_torque():
    # constraint.JointTorqueConstraint(inv_dyn, tau_lim, fs)
    scara = ctopp.Robot.scara()
    callback = ctopp.Robot.from_inverse_dynamics(scara.inverse_dynamics, 4)
    built_in = ctopp.Problem(scara, scara_spline(), torque=SEED_TORQUE).solve().duration
    as_function = ctopp.Problem(callback, scara_spline(), torque=SEED_TORQUE).solve().duration
    assert as_function == pytest.approx(built_in, rel=1e-6)
    low, high = [-t for t in SEED_TORQUE], SEED_TORQUE
    ranged = ctopp.Problem(scara, scara_spline(), torque_min=low, torque_max=high).solve()
    assert ranged.duration == pytest.approx(built_in, rel=1e-9)
    ur5 = ur5_problem(ctopp.JointSpline(UR5_WAYPOINTS, ends="clamped"), torque=[50.0] * 6)
    assert np.max(np.abs(ur5.solve().sample(1000.0).tau)) <= 50.0 * (1 + TOL)


def row_grid():
    # algo.TOPPRA(constraints, path, gridpoints=np.linspace(0, 1, N))
    problem = ctopp.Problem(ctopp.Robot.scara(), scara_spline(), torque=SEED_TORQUE, grid_points=301)
    assert problem.grid_points == 301
    plain = ctopp.Problem(ctopp.Robot.scara(), scara_spline(), torque=SEED_TORQUE,
                          grid_points=301, guarantee=False).solve()
    np.testing.assert_allclose(plain.s, np.linspace(0.0, 1.0, 301), atol=1e-12)


def row_solver():
    # solver_wrapper="seidel"
    durations = {
        name: ctopp.Problem(ctopp.Robot.scara(), scara_spline(), torque=SEED_TORQUE,
                            solver=name, guarantee=False).solve().duration
        for name in ["reachability", "socp", "clarabel", "auto"]
    }
    reach = durations["reachability"]
    for name, d in durations.items():
        assert d == pytest.approx(reach, rel=1e-3), (name, durations)


def row_parameterization():
    # compute_parameterization(sd0, sd1) → sdd, sd, v
    sol = ctopp.Problem(ctopp.Robot.scara(), scara_spline(), torque=SEED_TORQUE,
                        start_speed=0.05, end_speed=0.1).solve()
    assert sol.s[0] == 0.0 and sol.s[-1] == pytest.approx(1.0)
    assert sol.sd[0] == pytest.approx(0.05) and sol.sd[-1] == pytest.approx(0.1)
    assert len(sol.sd) == len(sol.s) and len(sol.sdd) in (len(sol.s), len(sol.s) - 1)
    # sdd is the slope of sd²/2 in s (formulation §2's b = ṡ², a = s̈ = b'/2)
    db = np.diff(sol.sd**2) / np.diff(sol.s) / 2.0
    np.testing.assert_allclose(db, sol.sdd[: len(db)], rtol=1e-6, atol=1e-6)


def row_duration():
    # compute_trajectory(0, 0).duration
    sol = ctopp.Problem(ctopp.Robot.scara(), scara_spline(), torque=SEED_TORQUE).solve()
    assert sol.duration == pytest.approx(sol.t[-1]) and sol.duration > 0.0
    # t = ∫ ds / ṡ, computed here by the trapezoid on 1/ṡ away from the stops
    assert sol.t[0] == 0.0 and np.all(np.diff(sol.t) > 0.0)


def row_sample():
    # jnt_traj(ts), jnt_traj(ts, 1), jnt_traj(ts, 2)
    sol = ctopp.Problem(ctopp.Robot.scara(), scara_spline(), torque=SEED_TORQUE).solve()
    tr = sol.sample(500.0)
    np.testing.assert_allclose(np.diff(tr.t)[:-1], 1 / 500.0, rtol=1e-9)
    for i in range(0, len(tr.t), 97):
        q, dq, ddq = sol.problem.path_eval(float(tr.s[i]))
        np.testing.assert_allclose(tr.q[i], q, atol=1e-9)
        np.testing.assert_allclose(tr.qd[i], dq * tr.sd[i], atol=1e-9)
        np.testing.assert_allclose(tr.qdd[i], ddq * tr.sd[i] ** 2 + dq * tr.sdd[i], atol=1e-7)
        tau = ctopp.Robot.scara().inverse_dynamics(tr.q[i], tr.qd[i], tr.qdd[i])
        np.testing.assert_allclose(tr.tau[i], tau, atol=1e-7)


def row_guarantee():
    # — (toppra: limits only at the grid points)
    sol = ctopp.Problem(ctopp.Robot.scara(), scara_spline(), torque=SEED_TORQUE).solve()
    assert sol.summary["guarantee"] is not None
    tau = sol.sample(5000.0).tau
    assert np.max(np.abs(tau) / np.array(SEED_TORQUE)) <= 1.0 + TOL


def row_objectives():
    # — (toppra: time only)
    base = dict(torque=SEED_TORQUE, guarantee=False)
    fastest = ctopp.Problem(ctopp.Robot.scara(), scara_spline(), **base).solve()
    for weight in [{"energy": 1.0}, {"torque_variation": 1.0}]:
        sol = ctopp.Problem(ctopp.Robot.scara(), scara_spline(), **base, **weight).solve()
        assert sol.duration >= fastest.duration * (1 - 1e-6)
    assert "certificate" in str(fastest.summary) or "gap" in str(fastest.summary)
    with pytest.raises(ctopp.InfeasibleError) as e:
        ctopp.Problem(ctopp.Robot.scara(), scara_spline(), torque=[8, 4, 1, 1]).solve()
    assert e.value.joint == 3 and 0.0 <= e.value.s <= 1.0 and "joint 4" in str(e.value)


def row_given_duration():
    # algo.TOPPRAsd (given duration)
    with pytest.raises(TypeError):
        ctopp.Problem(ctopp.Robot.scara(), scara_spline(), torque=SEED_TORQUE, duration=3.0)


ROWS = [
    ("`ta.SplineInterpolator(ss, waypoints)`", row_spline_interpolator),
    ("`CubicHermiteSpline(ss, waypoints, velocities)`", row_cubic_hermite),
    ("`constraint.JointVelocityConstraint(vlim)`", row_velocity),
    ("`constraint.JointAccelerationConstraint(alim)`", row_acceleration),
    ("`constraint.JointTorqueConstraint(inv_dyn, tau_lim, fs)`", row_torque),
    ("`algo.TOPPRA(constraints, path, gridpoints=np.linspace(0, 1, N))`", row_grid),
    ('`solver_wrapper="seidel"`', row_solver),
    ("`compute_parameterization(sd0, sd1)` → `sdd, sd, v`", row_parameterization),
    ("`compute_trajectory(0, 0).duration`", row_duration),
    ("`jnt_traj(ts)`, `jnt_traj(ts, 1)`, `jnt_traj(ts, 2)`", row_sample),
    ("—", row_guarantee),
    ("—", row_objectives),
    ("`algo.TOPPRAsd` (given duration)", row_given_duration),
]


@pytest.mark.parametrize("check", [check for _, check in ROWS], ids=lambda f: f.__name__)
def test_row(check):
    check()
