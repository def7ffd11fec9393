//! Feasible problems once called infeasible (issue 21, the solver cases), each a problem file
//! under `tests/fixtures/`: each must solve with its limits held on the samples, or fail with a
//! clear, located error where it truly is infeasible.

use std::path::{Path, PathBuf};

use serde_json::Value;

mod common;
use common::*;

/// `tests/fixtures/NAME`.
fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

/// Solves the fixture (plus `extra` arguments) into a fresh `out/`: the folder and summary,
/// or the failed run's standard error.
fn solve(name: &str, extra: &[&str]) -> Result<(tempfile::TempDir, Value), String> {
    let dir = tempfile::tempdir().unwrap();
    let file = fixture(name);
    let mut args = vec![
        "solve",
        file.to_str().unwrap(),
        "--out",
        "out",
        "--no-plots",
    ];
    args.extend(extra);
    let out = ctopp(&args, dir.path());
    if !out.status.success() {
        return Err(stderr(&out));
    }
    let text = std::fs::read_to_string(dir.path().join("out/summary.json")).unwrap();
    Ok((dir, serde_json::from_str(&text).unwrap()))
}

/// Solves the fixture, asserts every limit held on its samples, and returns the summary.
fn solves_within_limits(name: &str, extra: &[&str]) -> Value {
    let (dir, s) = solve(name, extra).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_guarantee_held(&dir.path().join("out"));
    s
}

/// The last `sd` of `trajectory.csv` in `out`.
fn end_speed(out: &Path) -> f64 {
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let last = csv.lines().last().unwrap();
    last.split(',').nth(2).unwrap().parse().unwrap()
}

#[test]
fn damped_ur5_with_power_limits_reaches_a_nonzero_end_speed() {
    // the SCP's cold start used to shrink its reference's end speed too, and the rows
    // linearized about it then excluded ṡ_T = 0.3 on the last interval
    let (dir, s) = solve("ur5_power_end_speed.toml", &[]).unwrap();
    assert_guarantee_held(&dir.path().join("out"));
    let sd = end_speed(&dir.path().join("out"));
    assert!((sd - 0.3).abs() < 1e-9, "end speed {sd}");
    // slower than without power limits (examples/ur5_damping.toml: 1.129 s)
    let t = s["duration"].as_f64().unwrap();
    assert!((1.2..3.0).contains(&t), "{t}");
}

/// Joint 1's path runs 0 → 1.5 → 0.2 rad: at a speed of at most `w` it takes at least
/// `2.8 / w` seconds (an independent lower bound on the duration).
const JOINT1_TRAVEL: f64 = 2.8;

#[test]
fn very_viscous_low_power_slow_motors_solve_as_slow_motions() {
    // viscous 5e4, 0.1 W, no-load speed 1e-3 rad/s: the reference without the speed-dependent
    // terms is 10⁶ times too fast, more than the cold start used to shrink it
    let s = solves_within_limits("ur5_viscous_5e4.toml", &[]);
    let t = s["duration"].as_f64().unwrap();
    assert!((JOINT1_TRAVEL / 1e-3..1e5).contains(&t), "{t}");
    assert!(s["scp"]["converged"].as_bool().unwrap(), "{}", s["scp"]);
}

#[test]
fn the_slowest_motors_solve_too() {
    // viscous 1e5, 0.01 W, no-load speed 1e-6 rad/s: weeks, still feasible
    let s = solves_within_limits("ur5_viscous_1e5.toml", &[]);
    let t = s["duration"].as_f64().unwrap();
    assert!((JOINT1_TRAVEL / 1e-6..1e8).contains(&t), "{t}");
}

/// The fixture's text with its URDF path made absolute (to be written elsewhere).
fn fixture_text(name: &str) -> String {
    let urdf = examples().join("urdf");
    std::fs::read_to_string(fixture(name))
        .unwrap()
        .replace("../../../../examples/urdf", urdf.to_str().unwrap())
}

/// Solves the fixture's text with `edit` applied, written into a fresh folder.
fn solve_edited(name: &str, edit: impl Fn(String) -> String, extra: &[&str]) -> Value {
    let dir = tempfile::tempdir().unwrap();
    let text = edit(fixture_text(name));
    std::fs::write(dir.path().join("p.toml"), text).unwrap();
    let mut args = vec!["solve", "p.toml", "--out", "out", "--no-plots"];
    args.extend(extra);
    let out = ctopp(&args, dir.path());
    assert!(out.status.success(), "{name}: {}", stderr(&out));
    assert_guarantee_held(&dir.path().join("out"));
    let text = std::fs::read_to_string(dir.path().join("out/summary.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn with_solver(name: &'static str) -> impl Fn(String) -> String {
    move |t| t.replacen("name = \"auto\"", &format!("name = \"{name}\""), 1)
}

fn duration(s: &Value) -> f64 {
    s["duration"].as_f64().unwrap()
}

#[test]
fn huge_energy_weights_solve_and_both_solvers_agree() {
    // with γ₁ ≥ 1e7 the optimum is energy's alone: the same motion whatever the weight
    let keep = |t: String| t;
    let big = solve_edited("scara_energy_1e12.toml", keep, &[]);
    assert_eq!(big["status"], "optimal", "{}", big["status"]);
    let clarabel = solve_edited("scara_energy_1e12.toml", with_solver("clarabel"), &[]);
    let socp = solve_edited("scara_energy_1e12.toml", with_solver("socp"), &[]);
    let smaller = solve_edited(
        "scara_energy_1e12.toml",
        |t| t.replacen("energy = 1e12", "energy = 1e7", 1),
        &[],
    );
    let t = duration(&big);
    for other in [&clarabel, &socp, &smaller] {
        assert!((duration(other) - t).abs() < 1e-4 * t, "{t} vs {other}");
    }
    // the objective is the weight times the energy, to round-off: 1e12/1e7 apart
    let ratio = big["objective"].as_f64().unwrap() / smaller["objective"].as_f64().unwrap();
    assert!((ratio / 1e5 - 1.0).abs() < 1e-3, "{ratio}");
}

#[test]
fn huge_torque_variation_weights_solve_as_the_cube_root_law_says() {
    // once torques vary little, the dynamic part of ∫|τ̇| falls like 1/T² (τ − g ∝ 1/T²,
    // varying once along the path), so T + γ₂ V is least at T ∝ γ₂^(1/3)
    let t11 = duration(&solve_edited(
        "scara_torque_variation_1e11.toml",
        |t| t,
        &[],
    ));
    let t9 = duration(&solve_edited(
        "scara_torque_variation_1e11.toml",
        |t| t.replacen("torque_variation = 1e11", "torque_variation = 1e9", 1),
        &[],
    ));
    let law = 100f64.powf(1.0 / 3.0);
    assert!((t11 / t9 / law - 1.0).abs() < 0.02, "{t11} / {t9} vs {law}");
}

#[test]
fn an_end_speed_the_cold_start_cannot_reach_is_located_not_called_infeasible() {
    // ṡ_T = 0.6 under the power limits: the SCP's conservative rows about a slowed start
    // exclude it, which says nothing certain about the true limits
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(fixture("ur5_power_end_speed.toml"))
        .unwrap()
        .replacen("end_speed = 0.3", "end_speed = 0.6", 1)
        .replacen(
            "../../../../examples/urdf",
            examples().join("urdf").to_str().unwrap(),
            1,
        );
    std::fs::write(dir.path().join("p.toml"), text).unwrap();
    let out = ctopp(
        &["solve", "p.toml", "--out", "out", "--no-plots"],
        dir.path(),
    );
    assert!(!out.status.success());
    let e = stderr(&out);
    assert!(!e.contains("infeasible") && !e.contains("inf "), "{e}");
    assert!(e.contains("found no start") && e.contains("s = 1"), "{e}");
    assert!(e.contains("lower the end speed"), "{e}");
    assert!(!dir.path().join("out").exists());
}

#[test]
fn damped_ur5_with_a_huge_energy_weight_solves_by_scp() {
    let big = solve_edited("ur5_damping_energy_1e12.toml", |t| t, &[]);
    assert_eq!(big["status"], "optimal", "{}", big["status"]);
    let smaller = solve_edited(
        "ur5_damping_energy_1e12.toml",
        |t| t.replacen("energy = 1e12", "energy = 1e7", 1),
        &[],
    );
    let t = duration(&big);
    assert!(
        (duration(&smaller) - t).abs() < 1e-4 * t,
        "{t} vs {smaller}"
    );
}

/// Clarabel alone stops "almost solved" on the huge torque-variation weight with a certified gap
/// of 0.14 (a motion 2.4× shorter than the optimum): such an answer is refused, naming the gap,
/// rather than exiting 0 as near-optimal.
#[test]
fn a_near_optimal_answer_with_a_large_gap_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let text = with_solver("clarabel")(fixture_text("scara_torque_variation_1e11.toml"));
    std::fs::write(dir.path().join("p.toml"), text).unwrap();
    let out = ctopp(
        &["solve", "p.toml", "--out", "out", "--no-plots", "--plain"],
        dir.path(),
    );
    let err = stderr(&out);
    if out.status.success() {
        // a Clarabel version that solves it must then be within the gap
        let s: Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("out/summary.json")).unwrap(),
        )
        .unwrap();
        let gap = s["certificate"]["relative_gap"].as_f64().unwrap();
        assert!(gap <= 1e-3, "exited 0 with a gap of {gap}");
    } else {
        assert!(err.contains("certified relative gap"), "{err}");
    }
}
