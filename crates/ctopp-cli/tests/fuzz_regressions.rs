//! Replays every input kept in `fuzz/regressions/<target>/` (crashes the fuzzer found, fixed,
//! and seed inputs): each must give a result or an error, never panic.

use std::path::Path;

/// Runs `check` on every UTF-8 input kept for `target`; returns how many files there were.
fn replay(target: &str, check: impl Fn(&str)) -> usize {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/regressions")
        .join(target);
    let entries = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let mut count = 0;
    for entry in entries {
        let bytes = std::fs::read(entry.unwrap().path()).unwrap();
        if let Ok(text) = std::str::from_utf8(&bytes) {
            check(text);
        }
        count += 1;
    }
    count
}

#[test]
fn kept_problem_file_inputs_never_panic() {
    let count = replay("problem_file", |text| {
        let _ = ctopp_cli::problem_file::parse(text, Path::new("."));
    });
    assert!(count > 0, "no kept inputs");
}

#[test]
fn kept_urdf_inputs_never_panic() {
    let count = replay("urdf", |text| {
        let _ = ctopp::UrdfRobot::from_urdf_str(text, &ctopp::UrdfOptions::default());
    });
    assert!(count > 0, "no kept inputs");
}
