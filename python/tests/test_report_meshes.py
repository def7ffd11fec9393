"""sol.write()'s report.html draws a URDF robot's meshes (the CLI's code): a binary STL found
by package://, a box, and a note naming the missing file; a pickled solution writes the same."""

import json
import pickle
import struct

import ctopp
from conftest import seed_problem

INERTIAL = ('<inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" '
            'iyz="0" izz="0.01"/></inertial>')

URDF_TEXT = f"""<?xml version="1.0"?>
<robot name="py_mesh_arm">
  <link name="base_link"><visual><geometry><box size="0.2 0.2 0.05"/></geometry></visual></link>
  <link name="link1">{INERTIAL}
    <visual><geometry><mesh filename="package://py_arm/meshes/link1.stl"/></geometry></visual>
  </link>
  <link name="link2">{INERTIAL}
    <visual><geometry><mesh filename="../meshes/missing.dae"/></geometry></visual>
  </link>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="50" velocity="2"/>
  </joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="0.2 0 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="50" velocity="2"/>
  </joint>
</robot>
"""


def binary_stl(triangles):
    out = bytearray(80) + struct.pack("<I", len(triangles))
    for t in triangles:
        out += bytes(12) + b"".join(struct.pack("<3f", *v) for v in t) + bytes(2)
    return bytes(out)


def write_arm(root):
    pkg = root / "py_arm"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes").mkdir()
    tetra = [(0.2, 0, 0), (0, 0.05, 0), (0, -0.05, 0), (0, 0, 0.08)]
    faces = [(0, 1, 2), (0, 1, 3), (1, 2, 3), (0, 2, 3)]
    (pkg / "meshes" / "link1.stl").write_bytes(binary_stl([[tetra[i] for i in f] for f in faces]))
    urdf = pkg / "urdf" / "arm.urdf"
    urdf.write_text(URDF_TEXT)
    return urdf


def robot_view(html):
    key = '<script type="application/json" id="ctopp-figures">'
    start = html.index(key) + len(key)
    figures = json.loads(html[start:html.index("</script>", start)].replace("<\\/", "</"))
    return next(f["figure"] for f in figures if f["id"] == "robot-view")


def mesh_names(html):
    return [t["name"] for t in robot_view(html)["data"] if t["type"] == "mesh3d"]


def test_write_draws_the_urdf_meshes_and_notes_the_missing_file(tmp_path):
    robot = ctopp.Robot.urdf(write_arm(tmp_path), base_link="base_link", tip_link="link2")
    sol = ctopp.Problem(robot, ctopp.JointSpline([[-0.5, -0.3], [0.6, 0.4]])).solve()
    sol.write(tmp_path / "out", plots=False)
    html = (tmp_path / "out" / "report.html").read_text()
    assert mesh_names(html) == ["URDF meshes", "mesh link1"]
    assert "meshes: 1 of 2 files not found: ../meshes/missing.dae" in html
    link1 = next(t for t in robot_view(html)["data"] if t.get("name") == "mesh link1")
    assert len(link1["i"]) == 4
    pickle.loads(pickle.dumps(sol)).write(tmp_path / "again", plots=False)
    again = (tmp_path / "again" / "report.html").read_text()
    assert mesh_names(again) == mesh_names(html)


def test_a_robot_without_meshes_says_why(tmp_path):
    seed_problem().solve().write(tmp_path / "out", plots=False)
    html = (tmp_path / "out" / "report.html").read_text()
    assert "meshes: none (the model is not a URDF" in html
    assert mesh_names(html) == []
