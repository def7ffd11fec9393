//! A two-joint arm whose URDF has mesh files (a binary STL by `package://`, an OBJ by a
//! relative path), one missing file, a link drawn from its collision mesh and a box: the
//! report's meshes are tested on it.

use std::path::{Path, PathBuf};

/// Where joint 1 sits on the base (m) and where link 1's visual sits on link 1.
pub const JOINT1_Z: f64 = 0.1;
pub const VISUAL1_Z: f64 = 0.05;

/// The tetrahedron of link 1's STL, in the file's frame.
pub const TETRA: [[f32; 3]; 4] = [
    [0.2, 0.0, 0.0],
    [0.0, 0.05, 0.0],
    [0.0, -0.05, 0.0],
    [0.0, 0.0, 0.08],
];

/// Its four faces.
pub fn tetra_faces() -> Vec<[[f32; 3]; 3]> {
    [[0, 1, 2], [0, 1, 3], [1, 2, 3], [0, 2, 3]]
        .iter()
        .map(|f| f.map(|i| TETRA[i]))
        .collect()
}

/// A flat plate of `n`×`n` squares (2n² triangles) as STL triangles: a mesh far over budget.
pub fn plate(n: usize) -> Vec<[[f32; 3]; 3]> {
    let p = |i: usize, j: usize| [0.2 * i as f32 / n as f32, 0.2 * j as f32 / n as f32, 0.0];
    (0..n)
        .flat_map(|i| {
            (0..n).flat_map(move |j| {
                [
                    [p(i, j), p(i + 1, j), p(i + 1, j + 1)],
                    [p(i, j), p(i + 1, j + 1), p(i, j + 1)],
                ]
            })
        })
        .collect()
}

const OBJ: &str = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.3\nf 1 2 3\nf 1 2 4\nf 2 3 4\nf 1 3 4\n";

fn urdf() -> String {
    let inertial = r#"<inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#;
    format!(
        r#"<?xml version="1.0"?>
<robot name="mesh_arm">
  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
  <link name="base_link">
    <visual><geometry><box size="0.2 0.2 0.05"/></geometry></visual>
  </link>
  <link name="link1">{inertial}
    <visual><origin xyz="0 0 {VISUAL1_Z}" rpy="0 0 0"/><geometry><mesh filename="package://pkg_arm/meshes/link1.stl"/></geometry></visual>
  </link>
  <link name="link2">{inertial}
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><mesh filename="../meshes/link2.obj" scale="1 1 1"/></geometry><material name="grey"/></visual>
    <visual><geometry><mesh filename="package://pkg_arm/meshes/gone.dae"/></geometry></visual>
  </link>
  <link name="tool">
    <visual><geometry><mesh filename="../meshes/tool_visual.dae"/></geometry></visual>
    <collision><geometry><mesh filename="package://pkg_arm/meshes/link1.stl" scale="0.2 0.2 0.2"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 {JOINT1_Z}" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="50" velocity="2"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="2"/>
  </joint>
  <joint name="j_tool" type="fixed">
    <parent link="link2"/><child link="tool"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
  </joint>
</robot>
"#
    )
}

/// Writes the arm into `dir` (`ws/pkg_arm/urdf/arm.urdf`, its meshes beside); link 1's STL is
/// `link1` (triangles). Returns the URDF's path.
pub fn write_arm(dir: &Path, link1: &[[[f32; 3]; 3]]) -> PathBuf {
    let pkg = dir.join("ws/pkg_arm");
    std::fs::create_dir_all(pkg.join("urdf")).unwrap();
    std::fs::create_dir_all(pkg.join("meshes")).unwrap();
    std::fs::write(
        pkg.join("meshes/link1.stl"),
        ctopp_cli::meshes::read::binary_stl(link1),
    )
    .unwrap();
    std::fs::write(pkg.join("meshes/link2.obj"), OBJ).unwrap();
    let file = pkg.join("urdf/arm.urdf");
    std::fs::write(&file, urdf()).unwrap();
    file
}
