//! Replays every input kept in `fuzz/regressions/<target>/` (crashes the fuzzer found, fixed,
//! and seed inputs): each must give a result or an error, never panic.

use std::path::Path;

#[test]
fn kept_fuzz_inputs_never_panic() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions/problem_file");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let bytes = std::fs::read(entry.unwrap().path()).unwrap();
        if let Ok(text) = std::str::from_utf8(&bytes) {
            let _ = ctopp_cli::problem_file::parse(text, Path::new("."));
        }
        count += 1;
    }
    assert!(count > 0, "no inputs in {}", dir.display());
}

#[test]
fn kept_urdf_fuzz_inputs_never_panic() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions/urdf");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let bytes = std::fs::read(entry.unwrap().path()).unwrap();
        if let Ok(text) = std::str::from_utf8(&bytes) {
            let _ = ctopp::UrdfRobot::from_urdf_str(text, &ctopp::UrdfOptions::default());
        }
        count += 1;
    }
    assert!(count > 0, "no inputs in {}", dir.display());
}
