//! `crates/workspace-hack` keeps one feature set per shared dependency: the CLI's build, the
//! library's examples (`cargo run --release -p ctopp --example demo`), the Python package and the
//! whole workspace's tests need only feature sets of the shared crates that the CLI's build has
//! compiled, so none recompiles what `cargo build --release` built. Read from `cargo tree`
//! (offline, from Cargo.lock).

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// Each package of the build `args` selects, with the feature sets it is built with.
fn resolved(args: &[&str]) -> BTreeMap<String, BTreeSet<String>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "tree",
            "--offline",
            "--locked",
            "--prefix",
            "none",
            "-f",
            "{p}|{f}",
        ])
        .args(args)
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut all: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let Some((package, features)) = line.split_once('|') else {
            continue;
        };
        let package = package.split(" (").next().unwrap_or(package).trim();
        let features = features.trim_end_matches("(*)").trim();
        all.entry(package.to_string())
            .or_default()
            .insert(features.to_string());
    }
    all
}

#[test]
fn every_build_resolves_shared_dependencies_with_the_same_features() {
    // target dependencies and proc-macros (build scripts' own dependencies resolve apart)
    let cli = resolved(&["-p", "ctopp-cli", "-e", "normal"]);
    let others = [
        (
            "-p ctopp --example",
            resolved(&["-p", "ctopp", "-e", "normal,dev"]),
        ),
        (
            "-p ctopp-python",
            resolved(&["-p", "ctopp-python", "-e", "normal"]),
        ),
        (
            "--workspace tests",
            resolved(&["--workspace", "-e", "normal,dev"]),
        ),
    ];
    assert!(cli.len() > 50, "{} packages in the CLI's build", cli.len());
    for (build, other) in &others {
        for (package, features) in other {
            // a package the CLI builds twice (for build scripts and for the binary) shows two
            // sets; every set another build needs must be one the CLI's build has compiled
            if let Some(ours) = cli.get(package) {
                let missing: Vec<&String> = features.difference(ours).collect();
                assert!(
                    missing.is_empty(),
                    "{package}: `{build}` needs features {missing:?}, the CLI's build has \
                     {ours:?}; add the union to crates/workspace-hack/Cargo.toml"
                );
            }
        }
    }
}
