"""solve_many: the same solutions as one-by-one solves, in order, whatever the thread count."""

import threading

import numpy as np
import pytest

import ctopp
import scara_dynamics
from conftest import SEED_TORQUE, seed_problem


def random_problems(count, seed=11, solver="reachability", **kwargs):
    rng = np.random.default_rng(seed)
    problems = []
    for _ in range(count):
        waypoints = np.cumsum(rng.uniform(-0.4, 0.4, size=(4, 4)), axis=0)
        waypoints[:, 3] = rng.uniform(-0.05, 0.15, size=4)
        path = ctopp.JointSpline(waypoints, ends="clamped")
        problems.append(ctopp.Problem(ctopp.Robot.scara(), path, torque=SEED_TORQUE,
                                      grid_points=301, solver=solver, **kwargs))
    return problems


@pytest.mark.parametrize("workers", [None, 1, 2, 3])
def test_solve_many_equals_sequential_solves(workers):
    problems = random_problems(6)
    sequential = [p.solve() for p in problems]
    parallel = ctopp.solve_many(problems, workers=workers)
    assert [s.duration for s in parallel] == [s.duration for s in sequential]
    for a, b in zip(parallel, sequential):
        assert np.array_equal(a.b, b.b) and a.summary["samples"] == b.summary["samples"]


def test_solve_many_accepts_any_iterable_and_empty():
    assert ctopp.solve_many([]) == []
    problems = random_problems(2)
    assert len(ctopp.solve_many(p for p in problems)) == 2


def test_solve_many_with_callback_robots():
    robot = ctopp.Robot.from_inverse_dynamics(scara_dynamics.inverse_dynamics, 4)
    problems = [ctopp.Problem(robot, p_path, torque=SEED_TORQUE, grid_points=201)
                for p_path in [ctopp.JointSpline([[0, 0.5, 0, 0], [0.5, 1.0, 0.2, 0.1]]),
                               ctopp.JointSpline([[0, 0.8, 0, 0], [-0.5, 0.4, 0.1, 0.05]])]]
    many = ctopp.solve_many(problems, workers=2)
    assert [s.duration for s in many] == [p.solve().duration for p in problems]


def test_solve_many_errors_raise_or_return():
    good = seed_problem(grid_points=201)
    bad = ctopp.Problem(ctopp.Robot.scara(), good_path(), torque=[8, 4, 1, 4])
    with pytest.raises(ctopp.InfeasibleError) as e:
        ctopp.solve_many([good, bad, good])
    assert any("problem 1" in n for n in getattr(e.value, "__notes__", [""]))
    out = ctopp.solve_many([good, bad, good], errors="return")
    assert isinstance(out[0], ctopp.Solution) and isinstance(out[2], ctopp.Solution)
    assert isinstance(out[1], ctopp.InfeasibleError) and out[1].joint == 3
    with pytest.raises(ctopp.Error, match="errors"):
        ctopp.solve_many([good], errors="ignore")
    with pytest.raises(ctopp.Error, match="workers"):
        ctopp.solve_many([good], workers=0)
    with pytest.raises(TypeError):
        ctopp.solve_many([good, "not a problem"])


def good_path():
    from conftest import seed_ellipse
    return seed_ellipse()


def test_the_gil_is_released_during_solves():
    """Another Python thread runs while solve_many works (it would be blocked otherwise)."""
    problems = random_problems(8)
    ticks = []
    done = threading.Event()

    def ticker():
        while not done.is_set():
            ticks.append(1)
            done.wait(0.0005)

    thread = threading.Thread(target=ticker)
    thread.start()
    try:
        while not ticks:
            done.wait(0.001)
        before = len(ticks)
        ctopp.solve_many(problems * 20, workers=1)
        during = len(ticks) - before
    finally:
        done.set()
        thread.join()
    assert during > 3
