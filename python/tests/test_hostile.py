"""Hostile and mistaken input to the Python API (issue 21): bounded resources, no data loss,
messages that say what is wrong."""

import numpy as np
import pytest

import ctopp
from conftest import seed_problem


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_devices_are_refused_with_a_message_not_errno_0(device):
    for read in (ctopp.Problem.from_toml, ctopp.Robot.urdf):
        with pytest.raises(OSError) as caught:
            read(device)
        assert "[Errno 0]" not in str(caught.value)
        assert caught.value.errno is None
        assert "larger than the 16 MiB" in str(caught.value)
        assert device in str(caught.value)


def test_a_binary_problem_file_says_it_is_not_text(tmp_path):
    file = tmp_path / "p.toml"
    file.write_bytes(bytes(range(128, 256)) * 4)
    with pytest.raises(OSError) as caught:
        ctopp.Problem.from_toml(file)
    assert "not UTF-8" in str(caught.value) and "[Errno 0]" not in str(caught.value)


def test_write_into_an_empty_folder_name_is_an_error(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    solution = seed_problem(grid_points=101, guarantee=False).solve()
    with pytest.raises(ctopp.Error, match="folder.*is empty"):
        solution.write("")
    assert list(tmp_path.iterdir()) == []


def test_a_trajectory_from_float32_or_lists_is_float64():
    n = 5
    t = np.linspace(0, 1, n, dtype=np.float32)
    q = np.zeros((n, 2), dtype=np.float32)
    tr = ctopp.Trajectory(t, list(t), t, t, q, q, q.tolist(), q)
    assert tr.t.dtype == np.float64 and tr.q.dtype == np.float64
    assert tr.duration == pytest.approx(1.0)
    with pytest.raises(ctopp.Error, match="Trajectory.q.*2-D"):
        ctopp.Trajectory(t, t, t, t, "no", q, q, q)
    with pytest.raises(ctopp.Error, match="shape"):
        ctopp.Trajectory(t, t[:3], t, t, q, q, q, q)


def test_many_workers_are_capped_to_the_problems_and_cores():
    problems = [seed_problem(grid_points=101 + 50 * k, guarantee=False) for k in range(3)]
    # 100 000 threads would take minutes to start and gigabytes of stacks: capped.
    got = ctopp.solve_many(problems, workers=100_000)
    assert [s.duration for s in got] == [p.solve().duration for p in problems]
    with pytest.raises(ctopp.Error, match="at least 1"):
        ctopp.solve_many(problems, workers=0)


def test_sampling_is_bounded_by_the_clis_budget_before_any_sample_is_taken():
    # Slow joints: a motion of tens of seconds, so that 10⁷ samples are within the 1 MHz rate cap.
    solution = seed_problem(grid_points=201, guarantee=False, velocity=[0.05] * 4).solve()
    assert solution.duration > 10.0
    # 10⁷ samples: under the old 224-B-a-sample budget (which took 2× that with the arrays),
    # over the memory and CSV budget now (5.5e6 samples for 4 joints).
    rate = 1e7 / solution.duration
    with pytest.raises(ctopp.Error, match="do not fit the 4.0 GiB"):
        solution.sample(rate_hz=rate)
    assert len(solution.sample(rate_hz=1000.0).t) > 0


def test_a_constant_torque_callback_is_blamed_not_the_path():
    from conftest import scara_spline
    robot = ctopp.Robot.from_inverse_dynamics(lambda q, qd, qdd: np.ones(4), 4,
                                              effort=[8.0, 4.0, 1.0, 15.0])
    with pytest.raises(ctopp.Error, match="robot.function.*do not change with qdd") as caught:
        ctopp.Problem(robot, scara_spline()).solve()
    assert "invalid path" not in str(caught.value)


def test_a_line_shorter_than_a_nanometre_without_a_turn_is_refused_like_the_cli():
    start = [0.3, 0.2, 0.1]
    end = [0.3 + 1e-11, 0.2, 0.1]
    for urdf in [{}, {"rpy": [3.1, 0.0, -1.5]}]:
        with pytest.raises(ctopp.Error) as e:
            ctopp.ToolPath.line(start, end, **urdf)
        assert e.value.field == "path.end" and "shorter than 1e-9 m" in str(e.value), str(e.value)
    # a turn of the tool is a motion of its own: accepted, as in the problem file
    assert ctopp.ToolPath.line(start, end, yaw=0.0, end_yaw=0.1).kind == "line"
    assert ctopp.ToolPath.line(start, [0.3 + 1e-6, 0.2, 0.1]).kind == "line"


def test_the_ur5_through_three_waypoints_solves_within_its_limits():
    # issue 21: once "the solver's answer does not hold up: on [0.450047, 0.450047]"
    from conftest import URDF

    waypoints = [[0, -1.2, 1.4, -1.8, -1.57, 0], [0.5, -1.0, 1.2, -1.6, -1.4, 0.3],
                 [0.9, -1.3, 1.5, -1.7, -1.2, 0.6]]
    robot = ctopp.Robot.urdf(URDF / "ur5.urdf", base_link="base_link", tip_link="tool0")
    for ends in ["natural", "clamped", "not-a-knot"]:
        sol = ctopp.Problem(robot, ctopp.JointSpline(waypoints, ends=ends)).solve()
        tau = sol.sample(1000.0).tau
        effort = np.array(robot.effort, dtype=float)
        assert np.max(np.abs(tau) / effort) <= 1.0 + 1e-3, ends
