"""Every exception type, with the library's located messages and attributes."""

import pytest

import ctopp
from conftest import SEED_TORQUE, seed_ellipse, seed_problem


def test_hierarchy():
    assert issubclass(ctopp.Error, ValueError)
    for cls in [ctopp.InfeasibleError, ctopp.PathError, ctopp.UrdfError, ctopp.SolverError]:
        assert issubclass(cls, ctopp.Error)
        assert cls.__doc__


def test_invalid_input_names_the_field():
    with pytest.raises(ctopp.Error) as e:
        seed_problem(velocity=[1, 1, -1, 1])
    assert e.value.field == "limits.velocity[2]"
    assert "greater than zero" in str(e.value)
    with pytest.raises(ctopp.Error, match="has 3 values but the robot has 4 joints"):
        ctopp.Problem(ctopp.Robot.scara(), seed_ellipse(), torque=[8, 4, 1])
    with pytest.raises(ctopp.Error, match="not a mix"):
        ctopp.Problem(ctopp.Robot.scara(), seed_ellipse(), torque=SEED_TORQUE, torque_min=[-1] * 4)
    with pytest.raises(ctopp.Error, match="unknown solver"):
        seed_problem(solver="fastest")
    with pytest.raises(ctopp.Error, match="grid.points"):
        seed_problem(grid_points=1)
    with pytest.raises(ctopp.Error, match="grid.points"):
        seed_problem(grid_points=-5)
    with pytest.raises(ctopp.Error, match="tolerance"):
        seed_problem(tolerance=0.0)
    with pytest.raises(ctopp.Error, match="rate_hz"):
        seed_problem(rate_hz=float("nan"))
    with pytest.raises(ctopp.Error, match="boundary.start_speed"):
        seed_problem(start_speed=-1.0)
    with pytest.raises(ctopp.Error, match="reachability solver cannot solve this problem") as e:
        seed_problem(solver="reachability", energy=1.0).solve()
    assert e.value.solver == "reachability"
    with pytest.raises(ctopp.Error, match="JointSpline or a ctopp.ToolPath"):
        ctopp.Problem(ctopp.Robot.scara(), [[0, 0, 0, 0], [1, 1, 1, 1]], torque=SEED_TORQUE)


def test_infeasible_error_locates_the_binding_limit():
    with pytest.raises(ctopp.InfeasibleError) as e:
        seed_problem(torque=[8, 4, 1, 4]).solve()
    err = e.value
    assert err.limit == "torque" and err.joint == 3 and 0.0 <= err.s <= 1.0
    assert f"from s = {err.s:.6f} on" in str(err)
    assert "joint 4" in str(err) and err.detail in str(err)
    with pytest.raises(ctopp.InfeasibleError) as speed:
        seed_problem(start_speed=50.0).solve()
    assert speed.value.s == 0.0 and "ṡ₀ ≤" in str(speed.value)


def test_path_error_for_unreachable_and_singular_paths():
    with pytest.raises(ctopp.PathError, match="unreachable") as e:
        ctopp.Problem(ctopp.Robot.scara(),
                      ctopp.ToolPath.ellipse([0, 0.3, 0.2], [0.6, 0, 0], [0, 0, 0.1]),
                      torque=SEED_TORQUE)
    assert e.value.s == 0.0 and e.value.point == [0.6, 0.3, 0.2, 0.0]
    with pytest.raises(ctopp.PathError, match="singular"):
        ctopp.Problem(ctopp.Robot.scara(), ctopp.ToolPath.line([0, 0.5, 0.1], [0, 0.2, 0.1]),
                      torque=SEED_TORQUE)


def test_urdf_error_names_the_element(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='r'><link name='a'/><joint name='j' type='floating'>"
                   "<parent link='a'/><child link='b'/></joint><link name='b'/></robot>")
    with pytest.raises(ctopp.UrdfError) as e:
        ctopp.Robot.urdf(bad)
    assert e.value.at and "floating" in str(e.value)


def test_problem_file_errors_are_located(tmp_path):
    with pytest.raises(ctopp.Error, match=r"line 3.*did you mean `lengths`"):
        ctopp.Problem.from_toml_str('[robot]\nmodel = "scara"\nlenghts = [1, 2]\n[path]\nkind = "ellipse"')
    with pytest.raises(FileNotFoundError, match="cannot read the problem file") as missing:
        ctopp.Problem.from_toml(tmp_path / "missing.toml")
    assert missing.value.filename == str(tmp_path / "missing.toml")
    with pytest.raises(FileNotFoundError, match="x.urdf"):
        ctopp.Problem.from_toml_str('[robot]\nurdf = "x.urdf"\n[path]\nkind = "ellipse"')
    (tmp_path / "p.toml").write_text('[robot]\nmodel = "scara"\n[path]\nkind = "ellipse"\n'
                                     'center = [0, 0.3, 0.2]\nu = [0.35, 0, 0]\nv = [0, 0, 0.1]\n'
                                     '[limits]\nvelocity = [1, 1, 0, 1]\n')
    with pytest.raises(ctopp.Error, match=r"p\.toml.*limits\.velocity\[2\]") as e:
        ctopp.Problem.from_toml(tmp_path / "p.toml")
    assert e.value.field == "limits.velocity[2]"
