//! The report's 3-D view draws the URDF's meshes on the link frames: a fixture arm whose
//! meshes come by `package://` and relative paths gives one Mesh3d trace per drawn link with
//! the file's vertices, placed by the forward kinematics at frame 0; a missing file gives a
//! note, not an error; a mesh far over the budget is decimated under it.

mod common;

use std::path::Path;

use common::mesh_arm::{plate, tetra_faces, write_arm, JOINT1_Z, TETRA, VISUAL1_Z};
use common::{ctopp, stderr};
use serde_json::Value;

/// Prints `ctopp example --urdf` for the arm and solves it into `dir/out`; the report's text.
fn solved_report(urdf: &Path, dir: &Path) -> String {
    let o = ctopp(&["example", "--urdf", urdf.to_str().unwrap()], dir);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(dir.join("problem.toml"), &o.stdout).unwrap();
    let o = ctopp(
        &["solve", "problem.toml", "--out", "out", "--no-plots"],
        dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::read_to_string(dir.join("out/report.html")).unwrap()
}

/// The 3-D view's plotly figure from the page's figure data.
fn robot_view(html: &str) -> Value {
    let key = "<script type=\"application/json\" id=\"ctopp-figures\">";
    let from = html.find(key).expect("figure data") + key.len();
    let json = &html[from..from + html[from..].find("</script>").unwrap()];
    let figures: Value = serde_json::from_str(&json.replace("<\\/", "</")).unwrap();
    figures
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["id"] == "robot-view")
        .expect("a 3-D view")["figure"]
        .clone()
}

fn meshes(view: &Value) -> Vec<&Value> {
    let data = view["data"].as_array().unwrap();
    data.iter().filter(|t| t["type"] == "mesh3d").collect()
}

fn column(t: &Value, axis: &str) -> Vec<f64> {
    t[axis]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

/// The first sample's joint positions from `trajectory.csv`.
fn first_q(dir: &Path) -> Vec<f64> {
    let csv = std::fs::read_to_string(dir.join("out/trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    ["q1", "q2"]
        .iter()
        .map(|name| {
            let at = header
                .iter()
                .position(|h| h == name)
                .unwrap_or_else(|| panic!("no {name} in {header:?}"));
            row[at].parse().unwrap()
        })
        .collect()
}

#[test]
fn the_arm_report_draws_its_meshes_on_the_link_frames() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = write_arm(dir.path(), &tetra_faces());
    let html = solved_report(&urdf, dir.path());
    let view = robot_view(&html);
    let traces = meshes(&view);
    let names: Vec<&str> = traces.iter().map(|t| t["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        ["URDF meshes", "mesh link1", "mesh link2", "mesh tool"],
        "the box, the STL, the OBJ and the collision fallback"
    );
    // the note names the missing files and the fallback; the run did not fail
    assert!(html.contains("meshes: 2 of 4 files not found: package://pkg_arm/meshes/gone.dae, ../meshes/tool_visual.dae"), "{}", &html[..2000.min(html.len())]);
    assert!(html.contains("1 link drawn from its collision mesh"));
    // link 1: the STL's vertices (mesh-loader keeps each face's three), placed by joint 1
    let link1 = traces[1];
    let x = column(link1, "x");
    let (y, z) = (column(link1, "y"), column(link1, "z"));
    let triangles = link1["i"].as_array().unwrap().len();
    assert_eq!(triangles, 4);
    assert!(x.len() == 12 || x.len() == 4, "{} vertices", x.len());
    let q = first_q(dir.path());
    assert!(
        q[0].abs() > 0.1,
        "frame 0 turns joint 1 (q = {q:?}): the check sees the rotation"
    );
    for v in TETRA {
        // joint 1 at (0, 0, JOINT1_Z) turns about z; the visual sits VISUAL1_Z above it
        let (c, s) = (q[0].cos(), q[0].sin());
        let (vx, vy) = (v[0] as f64, v[1] as f64);
        let want = [
            c * vx - s * vy,
            s * vx + c * vy,
            JOINT1_Z + VISUAL1_Z + v[2] as f64,
        ];
        let found = (0..x.len()).any(|k| {
            (x[k] - want[0]).abs() < 1e-3
                && (y[k] - want[1]).abs() < 1e-3
                && (z[k] - want[2]).abs() < 1e-3
        });
        assert!(found, "vertex {v:?} not at {want:?} (q1 = {})", q[0]);
    }
    // every animation frame moves each mesh, and carries coordinates only
    let frames = view["frames"].as_array().unwrap();
    assert!(
        (2..=ctopp_cli::robot_view::MAX_MESH_FRAMES).contains(&frames.len()),
        "{} frames",
        frames.len()
    );
    let last = &frames[frames.len() - 1]["data"].as_array().unwrap()[3];
    assert_eq!(last["type"], "mesh3d");
    assert!(last.get("i").is_none(), "frames repeat no triangles");
    assert_eq!(column(last, "x").len(), x.len());
}

#[test]
fn a_mesh_far_over_the_budget_is_decimated_under_it() {
    let dir = tempfile::tempdir().unwrap();
    let big = plate(150);
    let urdf = write_arm(dir.path(), &big);
    let html = solved_report(&urdf, dir.path());
    let view = robot_view(&html);
    let vertices: usize = meshes(&view).iter().map(|t| column(t, "x").len()).sum();
    let triangles: usize = meshes(&view)
        .iter()
        .map(|t| t["i"].as_array().unwrap().len())
        .sum();
    assert!(
        vertices <= ctopp_cli::meshes::MAX_MESH_VERTICES,
        "{vertices} vertices"
    );
    assert!(
        triangles <= ctopp_cli::meshes::MAX_MESH_TRIANGLES,
        "{triangles} triangles"
    );
    assert!(vertices > 500, "decimated, not emptied: {vertices}");
    assert!(html.contains("decimated from"), "the note says so");
    assert!(html.len() < 10 << 20, "report.html is {} bytes", html.len());
}

#[test]
fn a_robot_without_mesh_files_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let o = ctopp(&["demo", "--out", "out", "--no-plots"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let html = std::fs::read_to_string(dir.path().join("out/report.html")).unwrap();
    assert!(html.contains("meshes: none (the model is not a URDF"));
    assert!(meshes(&robot_view(&html)).is_empty());
}
