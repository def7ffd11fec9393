//! The kinematic robot and asymmetric joint ranges through the CLI: a joint spline with velocity
//! and acceleration limits against the bang-coast-bang closed form, what a run without dynamics
//! writes, and the refusals that say why.

use serde_json::Value;

mod common;
use common::*;

/// A straight joint-space line through three collinear waypoints (the natural spline is the
/// line itself), on a kinematic robot; `limits` is the `[limits]` table's body.
fn line_problem(robot_extra: &str, limits: &str) -> String {
    format!(
        r#"
[robot]
model = "kinematic"
joints = 3
{robot_extra}

[path]
kind = "waypoints"
waypoints = [[0.0, 0.0, 0.0], [0.5, -0.25, 0.125], [1.0, -0.5, 0.25]]

[limits]
{limits}

[grid]
points = 801
"#
    )
}

/// Solves `text` in a fresh folder (with plots when `plots`); the summary and the folder.
fn run(text: &str, plots: bool) -> Result<(Value, tempfile::TempDir), String> {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("p.toml"), text).unwrap();
    let mut args = vec!["solve", "p.toml", "--out", "out"];
    if !plots {
        args.push("--no-plots");
    }
    let out = ctopp(&args, dir.path());
    if !out.status.success() {
        return Err(stderr(&out));
    }
    let summary = std::fs::read_to_string(dir.path().join("out/summary.json")).unwrap();
    Ok((serde_json::from_str(&summary).unwrap(), dir))
}

fn refused(text: &str, words: &[&str]) {
    let e = run(text, false).expect_err("the run must fail");
    for w in words {
        assert!(e.contains(w), "`{w}` not in: {e}");
    }
}

#[test]
fn kinematic_spline_meets_the_bang_coast_bang_time() {
    // joint 1 limits: ṡ ≤ 1, s̈ ≤ 4 over a unit distance: T = 1/1 + 1/4 = 1.25 s (joints 2 and
    // 3 move half and a quarter as far with the same limits)
    let text = line_problem(
        r#"joint_names = ["lift", "swing", "wrist"]"#,
        "velocity = [1.0, 2.0, 2.0]\nacceleration = [4.0, 4.0, 4.0]",
    );
    let (s, dir) = run(&text, true).unwrap();
    let t = s["duration"].as_f64().unwrap();
    assert!((1.25 * (1.0 - 1e-6)..=1.25 * 1.002).contains(&t), "{t}");
    common::assert_guarantee_held(&dir.path().join("out"));
    assert_eq!(
        s["joint_names"],
        serde_json::json!(["lift", "swing", "wrist"])
    );
    assert_eq!(s["limits"]["torque_max"], serde_json::json!([]));
    assert_eq!(s["max_torque_ratio"], serde_json::json!([]));
    assert!(s["limits"]["sources"].get("torque").is_none());
    let csv = std::fs::read_to_string(dir.path().join("out/trajectory.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.ends_with("qdd1,qdd2,qdd3,qddd1,qddd2,qddd3"),
        "{header}"
    );
    assert!(
        !header.contains("tau"),
        "no torque columns without dynamics: {header}"
    );
    assert!(!csv.contains("NaN"));
    // the sampled accelerations, read back from the file, stay within the limits
    let qdd1 = header.split(',').position(|c| c == "qdd1").unwrap();
    let worst = csv
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .nth(qdd1)
                .unwrap()
                .parse::<f64>()
                .unwrap()
                .abs()
        })
        .fold(0.0, f64::max);
    assert!((4.0 * 0.99..=4.0 * 1.001).contains(&worst), "{worst}");
    let out = dir.path().join("out");
    assert!(out.join("joints.svg").exists());
    assert!(!out.join("torques.svg").exists(), "no torque figure");
}

#[test]
fn asymmetric_ranges_from_the_file() {
    // Δq = (1, −0.5, 0.25). Speed: joint 1 allows ṡ ≤ 1.5, joint 2 (moving down) ṡ ≤ 0.5/0.5 = 1
    // by its velocity_min, joint 3 ṡ ≤ 8. Acceleration: joint 1 gives s̈ ∈ [−4, 2], joint 2
    // (q̈₂ = −0.5 s̈ ∈ [−4, 0.25]) s̈ ∈ [−0.5, 8], so s̈ ∈ [−0.5, 2]. The ramps to ṡ = 1 would
    // need s = 1/4 + 1 > 1: no coast, peak ṡ² = 2·2·0.5/2.5 = 0.8, T = ṡ/2 + ṡ/0.5.
    let text = line_problem(
        "",
        "velocity_min = [-3.0, -0.5, -2.0]\nvelocity_max = [1.5, 3.0, 2.0]\n\
         acceleration_min = [-4.0, -4.0, -4.0]\nacceleration_max = [2.0, 0.25, 4.0]",
    );
    let (s, _dir) = run(&text, false).unwrap();
    let peak = 0.8f64.sqrt();
    let expected = peak / 2.0 + peak / 0.5;
    let t = s["duration"].as_f64().unwrap();
    assert!(
        t >= expected * (1.0 - 1e-6) && t <= expected * 1.002,
        "{t} against {expected}"
    );
    assert_eq!(s["limits"]["velocity_min"][1], -0.5);
    assert_eq!(s["limits"]["acceleration_max"][1], 0.25);
}

#[test]
fn kinematic_refusals_say_why() {
    let lim = "velocity = [1.0, 2.0, 2.0]";
    refused(
        &line_problem("", "torque = [1.0, 1.0, 1.0]\nvelocity = [1.0, 2.0, 2.0]"),
        &["limits.torque", "dynamics model", "URDF", "SCARA"],
    );
    refused(
        &line_problem("viscous = [0.1, 0.1, 0.1]", lim),
        &["robot.viscous", "no dynamics model"],
    );
    refused(
        &line_problem("", "power = [1.0, 1.0, 1.0]\nvelocity = [1.0, 2.0, 2.0]"),
        &["limits.power", "dynamics model"],
    );
    refused(
        &line_problem(r#"joint_names = ["a", "b"]"#, lim),
        &["robot.joint_names", "2 names", "joints = 3"],
    );
    refused(
        &line_problem(
            "",
            "velocity = [1.0, 2.0, 2.0]\nvelocity_max = [1.0, 2.0, 2.0]",
        ),
        &["limits.velocity", "not both forms"],
    );
    refused(
        &line_problem("", "acceleration_min = [-1.0, -1.0, -1.0]"),
        &["limits.acceleration_min", "acceleration_max"],
    );
    refused(
        &line_problem("", "velocity = [1.0, 0.0, 2.0]"),
        &["limits.velocity[1]", "joint 2 moves"],
    );
    refused(
        &line_problem(
            "",
            "velocity_min = [-1.0, -1.0, -1.0]\nvelocity_max = [1.0, 1.0, 0.0]",
        ),
        &["limits.velocity_max[2]", "joint 3 moves"],
    );
    let no_joints = line_problem("", lim).replace("joints = 3\n", "");
    refused(&no_joints, &["robot.joints", "required"]);
    let scara = "[robot]\nmodel = \"scara\"\njoints = 4\n\n[path]\nkind = \"waypoints\"\nwaypoints = [[0, 0, 0, 0.1], [0.5, 0.5, 0.5, 0.1]]\n";
    refused(scara, &["robot.joints", "kinematic robot only"]);
}
