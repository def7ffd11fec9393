"""The Python layer gives the CLI's numbers: the same durations (to 1e-12) and the same
summary for the same problem, whether read from the problem file or built in Python."""

import tomllib

import numpy as np
import pytest

import ctopp
from conftest import SEED_TORQUE, cli_summary, seed_ellipse, seed_problem

EXAMPLES = ["scara_ellipse.toml", "scara_urdf.toml", "panda_waypoints.toml"]


@pytest.mark.parametrize("name", EXAMPLES)
@pytest.mark.parametrize("plain", [False, True])
def test_from_toml_matches_the_cli(examples, tmp_path, name, plain):
    flags = ["--plain"] if plain else []
    expected = cli_summary(examples / name, tmp_path, *flags)
    problem = ctopp.Problem.from_toml(examples / name, guarantee=False if plain else None)
    sol = problem.solve()
    assert sol.duration == pytest.approx(expected["duration"], rel=1e-12, abs=0)
    assert sol.objective == pytest.approx(expected["objective"], rel=1e-12, abs=0)
    got = sol.summary
    for key in ["status", "solver", "iterations", "grid_points", "samples", "joint_names",
                "limits", "warnings", "objective_terms"]:
        assert got[key] == expected[key], key
    assert np.allclose(got["max_torque_ratio"], expected["max_torque_ratio"], rtol=1e-12)
    assert (got["guarantee"] is None) == plain


def test_python_built_seed_problem_equals_the_problem_file(examples):
    from_file = ctopp.Problem.from_toml(examples / "scara_ellipse.toml").solve()
    built = seed_problem().solve()
    assert built.duration == from_file.duration
    assert np.array_equal(built.b, from_file.b)


def test_python_built_panda_spline_equals_the_problem_file(examples, tmp_path):
    spec = tomllib.loads((examples / "panda_waypoints.toml").read_text())
    robot = ctopp.Robot.urdf(examples / "urdf" / "panda.urdf", base_link="panda_link0",
                             tip_link="panda_hand_tcp", gravity=[0.0, 0.0, -9.81])
    path = ctopp.JointSpline(np.array(spec["path"]["waypoints"]), ends="clamped")
    built = ctopp.Problem(robot, path).solve()
    expected = cli_summary(examples / "panda_waypoints.toml", tmp_path)
    assert built.duration == pytest.approx(expected["duration"], rel=1e-12, abs=0)
    assert built.summary["limits"]["sources"] == expected["limits"]["sources"]


def test_infeasible_message_is_the_clis(examples, tmp_path):
    from conftest import run_cli
    text = (examples / "scara_ellipse.toml").read_text()
    text = text.replace("torque = [8.0, 4.0, 1.0, 15.0]", "torque = [8.0, 4.0, 1.0, 4.0]")
    assert "4.0, 1.0, 4.0" in text
    (tmp_path / "p.toml").write_text(text)
    code, _, err = run_cli(["solve", str(tmp_path / "p.toml"), "--out", str(tmp_path / "o")])
    assert code != 0
    with pytest.raises(ctopp.InfeasibleError) as e:
        ctopp.Problem.from_toml(tmp_path / "p.toml").solve()
    assert str(e.value) in err
    assert e.value.limit == "torque" and e.value.joint == 3
    with pytest.raises(ctopp.InfeasibleError) as built:
        ctopp.Problem(ctopp.Robot.scara(), seed_ellipse(), torque=SEED_TORQUE[:3] + [4.0]).solve()
    assert str(built.value) == str(e.value)
