//! Helpers shared by the CLI test files: run the `ctopp` binary, read its output.

#![allow(dead_code)] // each test file uses its own subset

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
