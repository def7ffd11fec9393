"""Robots whose inverse dynamics is a Python function: agreement with the built-in and URDF
models, and errors inside the function surfacing as Python exceptions."""

import pickle

import numpy as np
import pytest

import ctopp
import scara_dynamics
from conftest import SEED_TORQUE, URDF, scara_spline


def callback_scara(**kwargs):
    return ctopp.Robot.from_inverse_dynamics(scara_dynamics.inverse_dynamics, 4, **kwargs)


def test_numpy_dynamics_equals_the_built_in_scara():
    rng = np.random.default_rng(7)
    built_in = ctopp.Robot.scara()
    callback = callback_scara()
    for _ in range(20):
        q, qd, qdd = rng.normal(size=(3, 4))
        expected = built_in.inverse_dynamics(q, qd, qdd)
        assert np.allclose(callback.inverse_dynamics(q, qd, qdd), expected, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("guarantee", [False, True])
def test_callback_robot_solves_like_the_built_in_scara(guarantee):
    path = scara_spline()
    built_in = ctopp.Problem(ctopp.Robot.scara(), path, torque=SEED_TORQUE, guarantee=guarantee)
    callback = ctopp.Problem(callback_scara(), path, torque=SEED_TORQUE, guarantee=guarantee)
    a, b = built_in.solve(), callback.solve()
    assert b.duration == pytest.approx(a.duration, rel=1e-9)
    assert np.allclose(b.sd, a.sd, rtol=1e-7, atol=1e-9)
    ta, tb = a.sample(500.0), b.sample(500.0)
    assert np.allclose(tb.tau, ta.tau, atol=1e-7)


def test_callback_robot_agrees_with_the_scara_urdf():
    """The SCARA's URDF (examples/urdf/scara.urdf) and the numpy formulation model: one robot."""
    urdf = ctopp.Robot.urdf(URDF / "scara.urdf", base_link="world", tip_link="tool0")
    path = scara_spline()
    a = ctopp.Problem(urdf, path, torque=SEED_TORQUE, guarantee=False).solve()
    b = ctopp.Problem(callback_scara(), path, torque=SEED_TORQUE, guarantee=False).solve()
    assert b.duration == pytest.approx(a.duration, rel=1e-9)


def test_callback_model_limits_are_the_defaults():
    robot = callback_scara(effort=SEED_TORQUE, joint_names=["a", "b", "c", "d"],
                           prismatic=[False, False, False, True])
    p = ctopp.Problem(robot, scara_spline())
    assert p.limits["torque_max"] == SEED_TORQUE
    assert p.joint_names == ["a", "b", "c", "d"]
    with pytest.raises(ctopp.Error, match="no effort limit"):
        ctopp.Problem(callback_scara(), scara_spline())
    with pytest.raises(ctopp.Error, match="3 values"):
        callback_scara(effort=[1, 2, 3])


def test_callback_robot_has_no_tool_kinematics():
    from conftest import seed_ellipse
    with pytest.raises(ctopp.Error, match="kinematics|tool"):
        ctopp.Problem(callback_scara(), seed_ellipse(), torque=SEED_TORQUE)


class Boom(Exception):
    pass


def test_an_exception_in_the_function_surfaces_as_itself():
    calls = []

    def failing(q, qd, qdd):
        calls.append(1)
        if len(calls) > 50:
            raise Boom("model broke")
        return scara_dynamics.inverse_dynamics(q, qd, qdd)

    robot = ctopp.Robot.from_inverse_dynamics(failing, 4)
    problem = ctopp.Problem(robot, scara_spline(), torque=SEED_TORQUE)
    with pytest.raises(Boom, match="model broke") as e:
        problem.solve()
    assert len(calls) == 51  # not called again after the failure
    notes = getattr(e.value, "__notes__", [])
    assert any("inverse-dynamics function" in n for n in notes)
    # The next solve starts afresh (each solve has its own error record).
    calls.clear()
    with pytest.raises(Boom):
        problem.solve()


def test_wrong_shapes_and_values_are_errors():
    def short(q, qd, qdd):
        return np.zeros(3)

    def nan(q, qd, qdd):
        return np.full(4, np.nan)

    def text(q, qd, qdd):
        return "tau"

    for fn, pattern in [(short, "returned 3 values"), (nan, "non-finite"), (text, "must return")]:
        robot = ctopp.Robot.from_inverse_dynamics(fn, 4)
        with pytest.raises(ctopp.Error, match=pattern):
            ctopp.Problem(robot, scara_spline(), torque=SEED_TORQUE).solve()
        with pytest.raises(ctopp.Error, match=pattern):
            robot.inverse_dynamics(np.zeros(4), np.zeros(4), np.zeros(4))


def test_lists_are_accepted_as_torques():
    robot = ctopp.Robot.from_inverse_dynamics(
        lambda q, qd, qdd: list(scara_dynamics.inverse_dynamics(q, qd, qdd)), 4)
    assert ctopp.Problem(robot, scara_spline(), torque=SEED_TORQUE, guarantee=False).solve()


def test_construction_errors():
    with pytest.raises(ctopp.Error, match="callable"):
        ctopp.Robot.from_inverse_dynamics(42, 4)
    with pytest.raises(ctopp.Error, match="robot.dof"):
        ctopp.Robot.from_inverse_dynamics(scara_dynamics.inverse_dynamics, 0)


def test_callback_robots_pickle_only_with_picklable_functions():
    robot = callback_scara(effort=SEED_TORQUE)
    again = pickle.loads(pickle.dumps(robot))
    assert again.effort == SEED_TORQUE
    q = np.array([0.1, 0.2, 0.3, 0.04])
    assert np.array_equal(again.inverse_dynamics(q, q, q), robot.inverse_dynamics(q, q, q))
    unpicklable = ctopp.Robot.from_inverse_dynamics(lambda q, qd, qdd: np.zeros(4), 4)
    with pytest.raises(TypeError, match="cannot be pickled"):
        pickle.dumps(unpicklable)


def test_pinocchio_rnea_callback_equals_the_urdf_model():
    pin = pytest.importorskip("pinocchio")
    file = str(URDF / "ur5.urdf")
    model = pin.buildModelFromUrdf(file)
    data = model.createData()
    urdf = ctopp.Robot.urdf(file, base_link="base_link", tip_link="tool0")
    assert model.nv == 6

    def rnea(q, qd, qdd):
        return pin.rnea(model, data, q, qd, qdd)

    rng = np.random.default_rng(3)
    for _ in range(5):
        q, qd, qdd = rng.normal(size=(3, 6))
        assert np.allclose(rnea(q, qd, qdd), urdf.inverse_dynamics(q, qd, qdd), atol=1e-9)
    path = ctopp.JointSpline(
        [[0, -1.2, 1.0, 0, 0, 0], [0.5, -1.0, 0.8, 0.2, 0.1, 0], [0.9, -0.6, 0.4, 0.5, 0.3, 0.2]],
        ends="clamped")
    callback = ctopp.Robot.from_inverse_dynamics(rnea, 6, effort=urdf.effort, velocity=urdf.velocity)
    a = ctopp.Problem(urdf, path).solve()
    b = ctopp.Problem(callback, path).solve()
    assert b.duration == pytest.approx(a.duration, rel=1e-9)
