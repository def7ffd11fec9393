//! The messages and figures `docs/` quotes are the program's: each case runs the command the
//! text describes and checks that the quoted fragment is both in the document (line breaks
//! taken as spaces) and in what the program prints. A changed message or figure fails here.

mod common;

use std::path::Path;

use common::{ctopp, examples, stderr};

/// A document of `docs/`, its line breaks and indentation folded into single spaces.
fn doc(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../docs")
        .join(name);
    let text = std::fs::read_to_string(path).unwrap();
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Runs `ctopp solve` on the demo's file edited by `edit`, in a fresh folder; all it printed.
fn demo_edited(edit: &dyn Fn(String) -> String) -> String {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(examples().join("scara_ellipse.toml")).unwrap();
    std::fs::write(dir.path().join("p.toml"), edit(text)).unwrap();
    let out = ctopp(
        &[
            "solve",
            "p.toml",
            "--out",
            "out",
            "--no-plots",
            "--no-report",
        ],
        dir.path(),
    );
    format!("{}{}", String::from_utf8_lossy(&out.stdout), stderr(&out))
}

/// Asserts that every fragment is quoted in `document` and printed in `printed`.
fn quoted_and_printed(document: &str, printed: &str, fragments: &[&str]) {
    let text = doc(document);
    for f in fragments {
        assert!(text.contains(f), "docs/{document} no longer quotes: {f}");
        assert!(
            printed.contains(f),
            "the program no longer prints what docs/{document} quotes: {f}\n--- printed:\n{printed}"
        );
    }
}

#[test]
fn the_start_speed_suggestion_is_the_programs() {
    let printed = demo_edited(&|t| t.replace("start_speed = 0.0", "start_speed = 50.0"));
    let fragment = "the path can be followed only from ṡ₀ ≤ 1.133971 (bound by joint 2's torque limit on the first interval); a solve from it in this mode succeeds";
    quoted_and_printed("solvers.md", &printed, &[fragment]);
    quoted_and_printed("limits-and-guarantees.md", &printed, &[fragment]);
}

#[test]
fn the_guarantee_failure_is_the_programs() {
    let printed = demo_edited(&|t| {
        t.replace("points = 1001", "points = 51")
            .replace("max_rounds = 8", "max_rounds = 1")
    });
    quoted_and_printed(
        "limits-and-guarantees.md",
        &printed,
        &[
            "the limits do not hold within the tolerance on the sampled trajectory: joint 2 torque reaches 2.0238 × its limit at s = 0.980000 (tolerance 0.1 %)",
            "1 solves (max_rounds) were not enough from a grid of 51 points; raise that setting, allow a larger tolerance, or take the plain grid solution",
        ],
    );
}

#[test]
fn the_memory_budget_message_is_the_programs() {
    let printed = demo_edited(&|t| t.replace("points = 1001", "points = 10000001"));
    quoted_and_printed(
        "limits-and-guarantees.md",
        &printed,
        &["10000001 points for 4 joints with the auto (reachability + SOCP) solver need about 111.8 GiB of memory, more than the 4.0 GiB budget", "use at most 357913 points (or the reachability solver,"],
    );
}

#[test]
fn the_gravity_load_message_is_the_programs() {
    let printed = demo_edited(&|t| {
        let line = t
            .lines()
            .find(|l| l.starts_with("torque = "))
            .unwrap()
            .to_string();
        t.replace(&line, "torque = [8.0, 4.0, 1.0, 1.0]")
    });
    quoted_and_printed(
        "limits-and-guarantees.md",
        &printed,
        &[
            "no speed satisfies the torque limit on joint 4: joint 4's static (gravity/friction) load 4.905000",
            "would have to be at least 4.906 (×4.9054) (tested: with that change alone the problem is feasible)",
        ],
    );
}

#[test]
fn the_verify_step_message_is_the_programs() {
    let dir = tempfile::tempdir().unwrap();
    let out = ctopp(&["verify", "--step", "1e-300"], dir.path());
    let printed = stderr(&out);
    quoted_and_printed(
        "limits-and-guarantees.md",
        &printed,
        &["takes 1.096e300 RK4 steps", "use --step ≥ 2.192e-7"],
    );
}

#[test]
fn the_damped_ur5_figures_are_the_programs() {
    let dir = tempfile::tempdir().unwrap();
    let out = ctopp(
        &[
            "solve",
            examples().join("ur5_damping.toml").to_str().unwrap(),
            "--out",
            "out",
            "--no-plots",
            "--no-report",
        ],
        dir.path(),
    );
    let printed = String::from_utf8_lossy(&out.stdout).into_owned();
    quoted_and_printed("solvers.md", &printed, &["1.129421 s"]);
    assert!(
        doc("solvers.md")
            .contains("default 1.129421 s (1012 → 1193 points, 2 re-solves, 1136 end-point rows"),
        "docs/solvers.md's damped UR5 sentence changed"
    );
    assert!(
        printed.contains("grid 1012 → 1193 points, 2 re-solves, 1136 end-point rows"),
        "{printed}"
    );
}

/// The check itself: a fragment the program does not print fails.
#[test]
#[should_panic(expected = "no longer prints")]
fn a_changed_figure_would_fail() {
    quoted_and_printed(
        "solvers.md",
        "the path can be followed only from ṡ₀ ≤ 1.133972",
        &["the path can be followed only from ṡ₀ ≤ 1.133971"],
    );
}
