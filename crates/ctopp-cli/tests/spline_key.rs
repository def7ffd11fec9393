//! `[path] spline = "cubic" | "quintic"`: the quintic through the waypoints (and through a
//! path file's samples) has a continuous `q'''`, the combinations that make no sense are
//! refused naming the key, and a quintic problem solves end to end.

use std::path::Path;

use ctopp::model::path::{Side, SplineKind};
use ctopp::JointPath;
use ctopp_cli::problem_file::{spline_from_section, PathSection};

mod common;
use common::*;

fn section(text: &str) -> PathSection {
    toml::from_str(text).unwrap()
}

/// The error's text (the located field first) of a section that must fail.
fn refused(text: &str) -> String {
    let e = spline_from_section(&section(text), Path::new("")).unwrap_err();
    format!("{e:#}")
}

const WAYPOINTS: &str =
    "kind = \"waypoints\"\nwaypoints = [[0.0, 0.0], [0.5, -0.3], [1.2, 0.4], [0.9, 1.0]]\n";

#[test]
fn quintic_waypoints_have_a_continuous_third_derivative() {
    let cubic = spline_from_section(&section(WAYPOINTS), Path::new("")).unwrap();
    let text = format!("{WAYPOINTS}spline = \"quintic\"\n");
    let quintic = spline_from_section(&section(&text), Path::new("")).unwrap();
    assert_eq!(
        (cubic.kind(), quintic.kind()),
        (SplineKind::Cubic, SplineKind::Quintic)
    );
    let jump = |p: &dyn JointPath, s: f64| {
        let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
        p.third_derivative(s, Side::Before, &mut a).unwrap();
        p.third_derivative(s, Side::After, &mut b).unwrap();
        (a[0] - b[0]).abs().max((a[1] - b[1]).abs())
    };
    let knot = quintic.knots()[1];
    assert!(jump(&quintic, knot) < 1e-8, "{}", jump(&quintic, knot));
    assert!(jump(&cubic, knot) > 1e-3, "the cubic's q''' jumps");
    let clamped = format!("{text}ends = \"clamped\"\n");
    let p = spline_from_section(&section(&clamped), Path::new("")).unwrap();
    let (mut q, mut dq, mut ddq) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    p.eval(0.0, &mut q, &mut dq, &mut ddq).unwrap();
    assert!(
        dq.iter().chain(&ddq).all(|v| v.abs() < 1e-12),
        "{dq:?} {ddq:?}"
    );
}

#[test]
fn a_path_file_takes_the_quintic_too() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("q.csv"),
        "s,q1\n0,0\n0.3,0.4\n0.6,0.1\n1,0.8\n",
    )
    .unwrap();
    let text = "kind = \"waypoints\"\nfile = \"q.csv\"\nspline = \"quintic\"\n";
    let p = spline_from_section(&section(text), dir.path()).unwrap();
    assert_eq!(p.kind(), SplineKind::Quintic);
    let e = spline_from_section(
        &section(&format!("{text}ends = \"not-a-knot\"\n")),
        dir.path(),
    )
    .unwrap_err();
    assert!(format!("{e:#}").contains("path.ends"), "{e:#}");
}

#[test]
fn combinations_that_make_no_sense_are_refused_naming_the_key() {
    let e = refused(&format!("{WAYPOINTS}spline = \"septic\"\n"));
    assert!(e.contains("path.spline") && e.contains("quintic"), "{e}");
    let e = refused(&format!(
        "{WAYPOINTS}spline = \"quintic\"\nends = \"not-a-knot\"\n"
    ));
    assert!(e.contains("path.ends") && e.contains("natural"), "{e}");
    let hermite = format!(
        "{WAYPOINTS}knots = [0, 1, 2, 3]\nvelocities = [[0, 0], [1, 1], [1, 1], [0, 0]]\nspline = \"quintic\"\n"
    );
    let e = refused(&hermite);
    assert!(e.contains("path.spline") && e.contains("Hermite"), "{e}");
}

#[test]
fn a_quintic_problem_solves_end_to_end() {
    // as tests/paths_cli.rs: no gravity, torques that never bind, v = 1, a = 2
    let problem = "[robot]\nurdf = \"URDF_DIR/ur5.urdf\"\ntip_link = \"tool0\"\ngravity = [0.0, 0.0, 0.0]\n[path]\nkind = \"waypoints\"\nspline = \"quintic\"\nwaypoints = [[0, -1.2, 1.4, -1.8, -1.57, 0], [0.4, -1.0, 1.1, -1.5, -1.4, 0.3], [0.7, -1.3, 1.5, -1.6, -1.2, 0.5], [1.0, -1.1, 1.2, -1.9, -1.0, 0.2]]\n[limits]\ntorque = [1e9, 1e9, 1e9, 1e9, 1e9, 1e9]\nvelocity = [1, 1, 1, 1, 1, 1]\nacceleration = [2, 2, 2, 2, 2, 2]\n";
    let out = solve_text(problem);
    assert!(out.status.success(), "{}", stderr(&out));
    let problem = problem.replace(
        "kind = \"waypoints\"\n",
        "kind = \"line\"\nstart = [0.4, 0.1, 0.4]\nend = [0.4, 0.3, 0.4]\nrpy = [0.0, 3.14, 0.0]\n",
    );
    let problem = problem
        .lines()
        .filter(|l| !l.starts_with("waypoints"))
        .collect::<Vec<_>>()
        .join("\n");
    let out = solve_text(&problem);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("path.spline"), "{}", stderr(&out));
}

/// A clamped quintic stands still to second order at its ends: without a jerk limit the
/// default mode cannot hold the limits next to them, and the error says why and what helps
/// (not "raise max_rounds"); the plain grid solution and the jerk-limited run solve.
#[test]
fn a_clamped_quintic_without_jerk_limits_says_why_the_default_mode_fails() {
    let text = std::fs::read_to_string(examples().join("panda_franka.toml")).unwrap();
    let second_order: String = text
        .lines()
        .filter(|l| !l.starts_with("jerk") && !l.starts_with("torque_rate"))
        .map(|l| format!("{l}\n"))
        .collect::<String>()
        .replace("urdf/panda.urdf", "URDF_DIR/panda.urdf");
    let out = solve_text(&second_order);
    assert!(!out.status.success(), "must not exit 0");
    let e = stderr(&out);
    assert!(e.contains("path.ends"), "{e}");
    assert!(e.contains("next to the end at s = 1"), "{e}");
    assert!(e.contains("stands still to second order there"), "{e}");
    assert!(e.contains("add jerk limits"), "{e}");
    assert!(!e.contains("raise that setting"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let urdf = examples().join("urdf");
    let plain = second_order.replace("URDF_DIR", urdf.to_str().unwrap());
    std::fs::write(dir.path().join("p.toml"), plain).unwrap();
    let out = ctopp(
        &[
            "solve",
            "p.toml",
            "--out",
            "out",
            "--no-plots",
            "--no-report",
            "--plain",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
}
