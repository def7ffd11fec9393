//! Helpers shared by the CLI test files: run the `ctopp` binary, read its output.

#![allow(dead_code)] // each test file uses its own subset

pub mod mesh_arm;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository's `examples/` folder.
pub fn examples() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

/// Runs the binary with `args` in `dir`.
pub fn ctopp(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ctopp"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

/// The run's standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Writes `problem` (with `URDF_DIR` pointing at the repo's example URDFs) as `p.toml` in a
/// fresh folder and solves it into `out/` without plots.
pub fn solve_text(problem: &str) -> Output {
    let dir = tempfile::tempdir().unwrap();
    let urdf = examples().join("urdf");
    let text = problem.replace("URDF_DIR", urdf.to_str().unwrap());
    std::fs::write(dir.path().join("p.toml"), text).unwrap();
    ctopp(
        &["solve", "p.toml", "--out", "out", "--no-plots"],
        dir.path(),
    )
}

/// The numbers of a JSON array (empty for `null`).
fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .into_iter()
        .flatten()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

/// A guaranteed run's claim, from its `summary.json` alone: the recorded excess
/// `value/limit − 1` of every limit is within `guarantee.tolerance`, and so are the sampled
/// ratios of `max_ratio`.
pub fn assert_guarantee_recorded(s: &serde_json::Value) {
    let g = &s["guarantee"];
    let tolerance = g["tolerance"].as_f64().expect("a guarantee block");
    let recorded = g["max_violation"].as_object().expect("max_violation");
    for (kind, excess) in recorded {
        for e in numbers(excess) {
            assert!(
                e <= tolerance,
                "recorded {kind} excess {e} over {tolerance}"
            );
        }
    }
    let sampled = s["max_ratio"].as_object().expect("max_ratio");
    assert_eq!(sampled.len(), recorded.len(), "{s}");
    for (kind, ratios) in sampled {
        for r in numbers(ratios) {
            assert!(r <= 1.0 + tolerance, "sampled {kind} ratio {r}");
        }
    }
}

/// `value/limit` of `v` against `[lo, hi]` (`lo ≤ 0 ≤ hi`).
fn range_ratio(v: f64, lo: f64, hi: f64) -> f64 {
    if v > 0.0 {
        v / hi
    } else if v < 0.0 {
        v / lo
    } else {
        0.0
    }
}

/// The guaranteed run in `out/` checked against its samples: every `tauᵢ`, `qdᵢ` and `qddᵢ` of
/// `trajectory.csv` within `summary.json`'s limits times `1 + tolerance` (and the recorded
/// claim, [`assert_guarantee_recorded`]). Returns the largest ratio seen.
pub fn assert_guarantee_held(out: &Path) -> f64 {
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_guarantee_recorded(&s);
    let tolerance = s["guarantee"]["tolerance"].as_f64().unwrap();
    let limits = &s["limits"];
    let ranges = [
        ("tau", "torque_min", "torque_max"),
        ("qd", "velocity_min", "velocity_max"),
        ("qdd", "acceleration_min", "acceleration_max"),
    ]
    .map(|(col, lo, hi)| (col, numbers(&limits[lo]), numbers(&limits[hi])));
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let mut worst = 0.0f64;
    for line in lines {
        let row: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        for (col, lo, hi) in &ranges {
            for i in 0..hi.len() {
                let name = format!("{col}{}", i + 1);
                let c = header.iter().position(|h| *h == name).expect("the column");
                let r = range_ratio(row[c], lo[i], hi[i]);
                assert!(
                    r <= 1.0 + tolerance,
                    "{name} = {} at t = {}: ratio {r}",
                    row[c],
                    row[0]
                );
                worst = worst.max(r);
            }
        }
    }
    worst
}
