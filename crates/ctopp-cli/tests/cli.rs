//! The `ctopp` binary end to end: the demo's files, the example file, and bad input.

use std::path::{Path, PathBuf};
use std::process::Output;

use serde_json::Value;

mod common;
use common::*;

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// Writes the example with `edit` applied, runs `solve` on it, and returns the run.
fn solve_edited(edit: impl Fn(String) -> String) -> (tempfile::TempDir, Output) {
    let dir = tempfile::tempdir().unwrap();
    let example = ctopp(&["example"], dir.path());
    let text = edit(String::from_utf8(example.stdout).unwrap());
    std::fs::write(dir.path().join("p.toml"), text).unwrap();
    let out = ctopp(
        &["solve", "p.toml", "--out", "out", "--no-plots"],
        dir.path(),
    );
    (dir, out)
}

/// Line (1-based) of the example file that starts with `prefix`.
fn example_line(prefix: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let text = String::from_utf8(ctopp(&["example"], dir.path()).stdout).unwrap();
    let n = text.lines().position(|l| l.starts_with(prefix)).unwrap() + 1;
    format!("line {n}")
}

/// A failing run must exit non-zero, say `needles`, and leave no output folder behind.
fn assert_refused(edit: impl Fn(String) -> String, needles: &[&str]) {
    let (dir, out) = solve_edited(edit);
    let msg = stderr(&out);
    assert!(
        !out.status.success(),
        "expected failure, got success; stderr: {msg}"
    );
    for n in needles {
        assert!(msg.contains(n), "message lacks {n:?}:\n{msg}");
    }
    assert!(
        !dir.path().join("out").exists(),
        "nothing may be written on failure"
    );
    let leftovers: Vec<PathBuf> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with(".ctopp")
        })
        .collect();
    assert!(leftovers.is_empty(), "staging left behind: {leftovers:?}");
}

#[test]
fn demo_writes_every_file_with_the_documented_header() {
    let dir = tempfile::tempdir().unwrap();
    let out = ctopp(&["demo", "--out", "res"], dir.path());
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("duration") && text.contains("optimal") && text.contains("res"),
        "{text}"
    );
    let res = dir.path().join("res");
    for f in [
        "trajectory.csv",
        "profile.csv",
        "summary.json",
        "joints.svg",
        "joints.png",
        "torques.svg",
        "torques.png",
        "phase.svg",
        "phase.png",
        "tool.svg",
        "tool.png",
        "tool.csv",
    ] {
        let meta = std::fs::metadata(res.join(f)).unwrap_or_else(|_| panic!("{f} missing"));
        assert!(meta.len() > 100, "{f} is empty");
    }
    let csv = std::fs::read_to_string(res.join("trajectory.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        "t,s,sd,sdd,q1,q2,q3,q4,qd1,qd2,qd3,qd4,qdd1,qdd2,qdd3,qdd4,tau1,tau2,tau3,tau4,qddd1,qddd2,qddd3,qddd4,taud1,taud2,taud3,taud4"
    );
    let rows: Vec<&str> = csv.lines().collect();
    assert!(rows.len() > 1000, "1 kHz over ~1.1 s");
    let s = summary(&res);
    for key in [
        "duration",
        "objective",
        "status",
        "solver",
        "iterations",
        "solve_time_ms",
        "build_time_ms",
        "grid_points",
        "max_torque_ratio",
    ] {
        assert!(!s[key].is_null(), "summary lacks {key}");
    }
    let duration = s["duration"].as_f64().unwrap();
    assert!((duration - 1.0955).abs() / 1.0955 < 0.005, "{duration}");
    // the guaranteed mode refines the 1001-point grid; profile.csv lists the final one
    assert_eq!(s["guarantee"]["initial_grid_points"], 1001);
    let points = s["grid_points"].as_u64().unwrap() as usize;
    assert!(points >= 1001, "{points}");
    assert_eq!(s["guarantee"]["grid_points"], s["grid_points"]);
    assert_eq!(s["max_torque_ratio"].as_array().unwrap().len(), 4);
    let tool = std::fs::read_to_string(res.join("tool.csv")).unwrap();
    assert_eq!(
        tool.lines().next().unwrap(),
        "t,x,y,z,qw,qx,qy,qz,speed,angular_speed,acceleration"
    );
    assert_eq!(tool.lines().count(), rows.len());
    let profile = std::fs::read_to_string(res.join("profile.csv")).unwrap();
    assert!(profile.starts_with("k,s,t,b,sd,a\n"));
    assert_eq!(profile.lines().count(), points + 1);
}

#[test]
fn example_file_solves_to_the_demo() {
    let dir = tempfile::tempdir().unwrap();
    let demo = ctopp(&["demo", "--out", "d", "--no-plots"], dir.path());
    assert!(demo.status.success());
    let (edited, out) = solve_edited(|t| t);
    assert!(out.status.success(), "{}", stderr(&out));
    let (a, b) = (
        summary(&dir.path().join("d")),
        summary(&edited.path().join("out")),
    );
    assert_eq!(a["duration"], b["duration"]);
    assert_eq!(a["objective"], b["objective"]);
}

#[test]
fn solve_honours_the_file_settings() {
    let (dir, out) = solve_edited(|t| {
        t.replace("points = 1001", "points = 201")
            .replace("energy = 0.0", "energy = 0.5")
            .replace("rate_hz = 1000.0", "rate_hz = 250.0")
    });
    assert!(out.status.success(), "{}", stderr(&out));
    let s = summary(&dir.path().join("out"));
    assert_eq!(s["guarantee"]["initial_grid_points"], 201);
    assert_eq!(s["rate_hz"], 250.0);
    assert!(s["duration"].as_f64().unwrap() > 1.1);
    assert!(
        s["solver"] == "path_ipm" || s["solver"] == "conic_ipm",
        "ctopp's interior point answered: {}",
        s["solver"]
    );
}

#[test]
fn missing_problem_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let out = ctopp(&["solve", "nope.toml", "--out", "o"], dir.path());
    assert!(!out.status.success());
    assert!(stderr(&out).contains("nope.toml"), "{}", stderr(&out));
    assert!(!dir.path().join("o").exists());
}

#[test]
fn toml_syntax_error_gives_line_and_column() {
    let line = example_line("yaw = 0.0");
    assert_refused(
        |t| t.replace("yaw = 0.0 ", "yaw = = 0.0 "),
        &[line.as_str(), "column"],
    );
}

#[test]
fn unknown_key_suggests_the_nearest() {
    assert_refused(
        |t| t.replace("center =", "centre ="),
        &["unknown field `centre`", "did you mean `center`"],
    );
    assert_refused(
        |t| t.replace("[boundary]", "[boundry]"),
        &["boundry", "did you mean `boundary`"],
    );
}

#[test]
fn wrong_vector_length_names_key_and_line() {
    let line = example_line("torque =");
    assert_refused(
        |t| t.replace("torque = [8.0, 4.0, 1.0, 15.0]", "torque = [8.0, 4.0, 1.0]"),
        &["limits.torque", "4 joints", line.as_str()],
    );
}

#[test]
fn bad_numbers_are_refused() {
    assert_refused(
        |t| {
            t.replace(
                "torque = [8.0, 4.0, 1.0, 15.0]",
                "torque = [8.0, nan, 1.0, 15.0]",
            )
        },
        &["limits.torque[1]", "finite"],
    );
    assert_refused(
        |t| {
            t.replace(
                "torque = [8.0, 4.0, 1.0, 15.0]",
                "torque = [8.0, 0.0, 1.0, 15.0]",
            )
        },
        &["limits.torque[1]", "> 0"],
    );
    assert_refused(
        |t| {
            t.replace(
                "# masses   = [2.0, 1.5, 0.3, 0.5]",
                "masses = [2.0, -1.5, 0.3, 0.5]",
            )
        },
        &["robot.masses[1]", "greater than zero"],
    );
    assert_refused(
        |t| {
            t.replace(
                "# velocity = [5.0, 5.0, 10.0, 0.5]",
                "velocity = [5.0, inf, 10.0, 0.5]",
            )
        },
        &["limits.velocity[1]", "finite"],
    );
    assert_refused(
        |t| t.replace("energy = 0.0", "energy = -1.0"),
        &["objective.energy", "≥ 0"],
    );
    assert_refused(
        |t| t.replace("start_speed = 0.0", "start_speed = -0.5"),
        &["boundary.start_speed"],
    );
}

#[test]
fn grid_sizes_out_of_range_are_refused() {
    assert_refused(
        |t| t.replace("points = 1001", "points = 1"),
        &["grid.points", "at least 2"],
    );
    assert_refused(
        |t| t.replace("points = 1001", "points = 100000000000"),
        &["grid.points", "more than"],
    );
    assert_refused(
        |t| t.replace("points = 1001", "points = -5"),
        &["grid.points"],
    );
}

#[test]
fn unreachable_path_names_s_and_point() {
    assert_refused(
        |t| t.replace("u = [0.35, 0.0, 0.0]", "u = [0.45, 0.0, 0.0]"),
        &["unreachable", "s = 0.0", "reach"],
    );
}

#[test]
fn singular_path_is_refused() {
    assert_refused(
        |t| {
            t.replace(
                "kind = \"ellipse\"                # \"ellipse\", \"arc\" or \"line\"",
                "kind = \"line\"\nstart = [0.0, 0.3, 0.2]\nend = [0.0, 0.5, 0.2]",
            )
            .replace("center = [0.0, 0.3, 0.2]", "")
            .replace("u = [0.35, 0.0, 0.0]", "")
            .replace("v = [0.0, 0.0, 0.1]", "")
        },
        &["singular", "s = 1.0"],
    );
}

#[test]
fn keys_of_another_path_kind_are_refused() {
    assert_refused(
        |t| t.replace("yaw = 0.0 ", "end_yaw = 1.0\nyaw = 0.0 "),
        &["path.end_yaw", "does not apply"],
    );
}

#[test]
fn torque_below_gravity_is_infeasible() {
    assert_refused(
        |t| {
            t.replace(
                "torque = [8.0, 4.0, 1.0, 15.0]",
                "torque = [8.0, 4.0, 1.0, 4.0]",
            )
        },
        &["infeasible"],
    );
}

#[test]
fn unwritable_output_folder_is_refused_before_solving() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("afile"), "x").unwrap();
    let out = ctopp(&["demo", "--out", "afile/sub"], dir.path());
    assert!(!out.status.success());
    assert!(stderr(&out).contains("afile/sub"), "{}", stderr(&out));
    let out = ctopp(&["demo", "--out", "afile"], dir.path());
    assert!(!out.status.success());
    assert!(stderr(&out).contains("not a folder"), "{}", stderr(&out));
}

#[test]
fn verify_reports_tracking_figures_and_writes_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = ctopp(&["verify", "--out", "v"], dir.path());
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("open loop") && text.contains("computed torque"),
        "{text}"
    );
    let s = summary(&dir.path().join("v"));
    let sims = s["simulation"].as_array().unwrap();
    assert_eq!(sims.len(), 2);
    for sim in sims {
        assert!(sim["max_tool_error"].as_f64().unwrap() < 1e-9, "{sim}");
    }
    let csv = std::fs::read_to_string(dir.path().join("v/tracking.csv")).unwrap();
    assert!(csv.starts_with("t,joint_error_open_loop,joint_error_closed_loop,tool_error_open_loop,tool_error_closed_loop\n"));
    assert!(dir.path().join("v/tracking.png").exists());
}

#[test]
fn guaranteed_mode_is_the_default_and_plain_turns_it_off() {
    let dir = tempfile::tempdir().unwrap();
    assert!(ctopp(&["demo", "--out", "g", "--no-plots"], dir.path())
        .status
        .success());
    assert!(
        ctopp(&["demo", "--out", "p", "--no-plots", "--plain"], dir.path())
            .status
            .success()
    );
    let (g, p) = (
        summary(&dir.path().join("g")),
        summary(&dir.path().join("p")),
    );
    common::assert_guarantee_held(&dir.path().join("g"));
    assert!(p["guarantee"].is_null());
    let worst = |s: &Value| {
        s["max_torque_ratio"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .fold(0.0, f64::max)
    };
    assert!(worst(&g) <= 1.001, "guaranteed {}", worst(&g));
    assert!(worst(&p) > 1.001, "plain {}", worst(&p));
}

// ---- URDF robots and joint-space paths ----

/// Runs `ctopp solve` on a file of `examples/` and returns its summary.
fn solve_example(name: &str, extra: &[&str]) -> Value {
    let dir = tempfile::tempdir().unwrap();
    let file = examples().join(name);
    let out = dir.path().join("out");
    let mut args = vec![
        "solve",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
    ];
    args.extend_from_slice(extra);
    let run = ctopp(&args, dir.path());
    assert!(run.status.success(), "{}", stderr(&run));
    summary(&out)
}

#[test]
fn scara_urdf_example_solves_like_the_demo() {
    let s = solve_example("scara_urdf.toml", &["--plain"]);
    let t = s["duration"].as_f64().unwrap();
    // The demo's plain 1001-point duration; the path here is a spline of 401 IK samples.
    assert!((t - 1.0955256).abs() < 1e-4 * 1.0955256, "{t}");
    assert_eq!(
        s["joint_names"],
        serde_json::json!(["joint1", "joint2", "joint3", "joint4"])
    );
    assert_eq!(s["limits"]["sources"]["torque"], "URDF effort");
    assert_eq!(s["limits"]["sources"]["velocity"], "URDF velocity");
    assert_eq!(
        s["limits"]["torque_max"],
        serde_json::json!([8.0, 4.0, 1.0, 15.0])
    );
}

#[test]
fn panda_waypoints_example_solves_end_to_end() {
    let s = solve_example("panda_waypoints.toml", &[]);
    assert_eq!(s["joint_names"][6], "panda_joint7");
    assert_eq!(s["limits"]["velocity_max"][0], 2.175);
    assert_eq!(s["limits"]["velocity_min"][0], -2.175);
    common::assert_guarantee_recorded(&s);
    let t = s["duration"].as_f64().unwrap();
    assert!(t > 1.0 && t < 3.0, "{t}");
}

#[test]
fn urdf_problem_errors_are_clear() {
    let robot = "[robot]\nurdf = \"URDF_DIR/panda.urdf\"\ntip_link = \"panda_hand_tcp\"\n";
    let wp7 = "[[0,-0.7,0,-2.3,0,1.5,0.7],[0.5,-0.3,0.2,-1.9,0.3,1.9,1.2]]";
    let cases: Vec<(String, Vec<&str>)> = vec![
        (
            format!("{robot}[path]\nkind = \"ellipse\"\ncenter=[0,0.3,0.2]\nu=[0.3,0,0]\nv=[0,0,0.1]\n"),
            vec!["path.rpy", "roll-pitch-yaw"],
        ),
        (
            format!("{robot}model = \"scara\"\n[path]\nkind = \"waypoints\"\nwaypoints = {wp7}\n"),
            vec!["robot.urdf", "not both"],
        ),
        (
            format!("{robot}[path]\nkind = \"waypoints\"\nwaypoints = [[0,0,0],[1,1,1]]\n"),
            vec!["path.waypoints", "7 joints"],
        ),
        (
            format!("{robot}[path]\nkind = \"waypoints\"\nwaypoints = [[0,-0.7,0,-2.3,0,1.5,0.7],[0.5,-0.3,0.2,0.5,0.3,1.9,1.2]]\n"),
            vec!["path.waypoints[1][3]", "panda_joint4", "position limits"],
        ),
        (
            "[robot]\nurdf = \"URDF_DIR/ur5.urdf\"\n[path]\nkind = \"waypoints\"\nwaypoints = [[0]]\n".to_string(),
            vec!["tip_link", "`tool0`", "`ee_link`"],
        ),
        (
            format!("{robot}gravity = 9.81\n[path]\nkind = \"waypoints\"\nwaypoints = {wp7}\n"),
            vec!["robot.gravity", "vector"],
        ),
        (
            format!("{robot}[path]\nkind = \"waypoints\"\nfile = \"missing.csv\"\n"),
            vec!["path file", "missing.csv"],
        ),
    ];
    for (text, needles) in cases {
        let out = solve_text(&text);
        let msg = stderr(&out);
        assert!(!out.status.success(), "expected failure for:\n{text}");
        for n in needles {
            assert!(msg.contains(n), "message lacks {n:?}:\n{msg}");
        }
    }
}

#[test]
fn waypoints_outside_limits_can_be_a_warning() {
    let text = "[robot]\nurdf = \"URDF_DIR/panda.urdf\"\ntip_link = \"panda_hand_tcp\"\n[path]\nkind = \"waypoints\"\nposition_limits = \"warn\"\nwaypoints = [[0,-0.7,0,-2.3,0,1.5,0.7],[0.5,-0.3,0.2,0.05,0.3,1.9,1.2]]\n[grid]\npoints = 101\n";
    let out = solve_text(text);
    let msg = stderr(&out);
    assert!(out.status.success(), "{msg}");
    assert!(
        msg.contains("warning") && msg.contains("panda_joint4"),
        "{msg}"
    );
}

/// Largest `value/limit` in a summary's `guarantee.max_violation`, plus 1.
fn worst_ratio(s: &Value) -> f64 {
    let v = &s["guarantee"]["max_violation"];
    let mut worst = f64::NEG_INFINITY;
    for kind in ["torque", "velocity", "acceleration"] {
        for x in v[kind].as_array().into_iter().flatten() {
            worst = worst.max(x.as_f64().unwrap());
        }
    }
    1.0 + worst
}

/// Coarse grids (issue 14: `points = 9` used to exit 0 at 2.7× the limit): the default mode
/// refines until the limits hold, or fails with a message saying what to change.
#[test]
fn coarse_grids_hold_the_limits_or_fail() {
    for points in [3, 5, 9, 20, 50] {
        let (dir, out) =
            solve_edited(|t| t.replace("points = 1001", &format!("points = {points}")));
        if !out.status.success() {
            let e = stderr(&out);
            let actionable = ["max_points", "max_rounds", "more grid points"];
            assert!(actionable.iter().any(|a| e.contains(a)), "{points}: {e}");
            continue;
        }
        let s = summary(&dir.path().join("out"));
        let sampled = s["max_torque_ratio"].as_array().unwrap();
        for r in sampled {
            assert!(
                r.as_f64().unwrap() <= 1.001,
                "points {points}: sampled ratio {r}"
            );
        }
        assert!(worst_ratio(&s) <= 1.001, "points {points}");
        assert!(s["grid_points"].as_u64().unwrap() > points, "refined");
    }
}

/// A spent grid budget ends in tightened rows that hold the limits (and the summary says so).
#[test]
fn a_spent_grid_budget_ends_in_tightening() {
    let (dir, out) = solve_edited(|t| {
        t.replace("points = 1001", "points = 50")
            .replace("# max_points = 100001", "max_points = 52")
    });
    assert!(out.status.success(), "{}", stderr(&out));
    let s = summary(&dir.path().join("out"));
    let g = &s["guarantee"];
    assert_eq!(g["initial_grid_points"], 50, "{g}");
    assert_eq!(s["grid_points"], g["grid_points"], "{s}");
    assert!(g["grid_points"].as_u64().unwrap() <= 52, "{g}");
    assert_eq!(g["tightened"], true, "{g}");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("rows tightened"), "{text}");
    assert!(worst_ratio(&s) <= 1.001);
    common::assert_guarantee_held(&dir.path().join("out"));
    // the budget is what bound: with the default one the same grid refines past 52 points
    // and holds the limits without tightening
    let (free_dir, free) = solve_edited(|t| t.replace("points = 1001", "points = 50"));
    assert!(free.status.success(), "{}", stderr(&free));
    let f = summary(&free_dir.path().join("out"));
    assert!(
        f["grid_points"].as_u64().unwrap() > 52,
        "{}",
        f["guarantee"]
    );
    assert_eq!(f["guarantee"]["tightened"], false, "{}", f["guarantee"]);
}

/// Limits that still do not hold when the rounds are spent are an error that says where and
/// what to change, not a trajectory over the limits.
#[test]
fn limits_not_held_are_an_error() {
    let (dir, out) = solve_edited(|t| {
        t.replace("points = 1001", "points = 9")
            .replace("max_rounds = 8", "max_rounds = 1")
    });
    assert!(!out.status.success(), "must not exit 0");
    let e = stderr(&out);
    // either this mode's own message or the solution check's (both say where and what to do)
    if e.contains("limits do not hold") {
        assert!(e.contains("its limit at s ="), "names where: {e}");
        assert!(
            e.contains("max_points") || e.contains("max_rounds"),
            "says what to change: {e}"
        );
        assert!(
            e.starts_with("error: the limits do not hold"),
            "the reason comes first, the advice after it: {e}"
        );
    } else {
        assert!(e.contains("more grid points"), "{e}");
    }
    assert!(!dir.path().join("out").exists(), "nothing written");
}

#[test]
fn max_points_below_points_is_rejected() {
    let (_dir, out) = solve_edited(|t| t.replace("# max_points = 100001", "max_points = 10"));
    assert!(!out.status.success());
    assert!(stderr(&out).contains("grid.max_points"), "{}", stderr(&out));
}
