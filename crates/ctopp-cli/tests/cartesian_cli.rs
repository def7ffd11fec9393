//! Cartesian paths on URDF arms through the `ctopp` binary: the examples as they are, and the
//! problem-file errors of the new keys.

use serde_json::Value;

mod common;
use common::*;

/// Runs `ctopp solve` on an example as it is (plus `extra` flags); returns the summary and the
/// tool.csv text.
fn solve_example(name: &str, extra: &[&str]) -> (Value, String) {
    let dir = tempfile::tempdir().unwrap();
    let file = examples().join(name);
    let mut args = vec![
        "solve",
        file.to_str().unwrap(),
        "--out",
        "out",
        "--no-plots",
    ];
    args.extend(extra);
    let out = ctopp(&args, dir.path());
    assert!(out.status.success(), "{name}: {}", stderr(&out));
    let read = |f: &str| std::fs::read_to_string(dir.path().join("out").join(f)).unwrap();
    (
        serde_json::from_str(&read("summary.json")).unwrap(),
        read("tool.csv"),
    )
}

/// The `i`-th column of a CSV text (header skipped).
fn column(csv: &str, i: usize) -> Vec<f64> {
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').nth(i).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn cartesian_examples_run_and_write_the_tool_motion() {
    let fixture: Value = serde_json::from_str(
        &std::fs::read_to_string(
            examples().join("../crates/ctopp/tests/fixtures/cartesian_peer.json"),
        )
        .unwrap(),
    )
    .unwrap();
    for (name, case, tool_speed) in [
        ("ur5_line_seam.toml", "ur5_line", Some(0.5)),
        ("ur5_circle.toml", "ur5_circle", Some(0.5)),
        ("panda_circle.toml", "panda_circle", None),
    ] {
        // The plain grid solution is the peer's discretization: durations agree to 0.1 %.
        let (plain, _) = solve_example(name, &["--plain"]);
        let peer = fixture["results"][case]["solves"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| {
                r["tool_speed"].as_f64() == tool_speed && r.get("tool_acceleration").is_none()
            })
            .unwrap()["duration"]
            .as_f64()
            .unwrap();
        let got = plain["duration"].as_f64().unwrap();
        assert!(
            (got - peer).abs() < 1e-6 * peer,
            "{name}: {got} vs peer {peer}"
        );
        let (summary, tool) = solve_example(name, &[]);
        assert_eq!(summary["status"], "optimal", "{name}");
        assert!(
            summary["solver_reason"]
                .as_str()
                .unwrap()
                .contains("reachability"),
            "{name}"
        );
        if let Some(v) = tool_speed {
            let ratio = summary["max_ratio"]["tool_speed"][0].as_f64().unwrap();
            assert!(ratio <= 1.0 + 1e-3 && ratio > 0.99, "{name}: {ratio}");
            assert_eq!(summary["limits"]["tool"]["speed"].as_f64(), Some(v));
            let speed = column(&tool, 8);
            assert!(speed.iter().all(|s| *s <= v * (1.0 + 1e-3)), "{name}");
        }
        // Unit quaternions, and a tool that starts and ends at rest.
        let norms: Vec<f64> = (4..8)
            .map(|i| column(&tool, i))
            .fold(vec![0.0; tool.lines().count() - 1], |acc, c| {
                acc.iter().zip(&c).map(|(a, v)| a + v * v).collect()
            });
        assert!(norms.iter().all(|n| (n - 1.0).abs() < 1e-12), "{name}");
        let speed = column(&tool, 8);
        assert!(
            speed[0] < 1e-9 && speed.iter().cloned().fold(0.0, f64::max) > 0.1,
            "{name}"
        );
    }
}

#[test]
fn a_tool_acceleration_limit_sends_auto_to_the_socp_and_says_why() {
    let text = std::fs::read_to_string(examples().join("ur5_line_seam.toml"))
        .unwrap()
        .replace("urdf/ur5.urdf", "URDF_DIR/ur5.urdf")
        .replace("# tool_acceleration = 3.0 ", "tool_acceleration = 3.0   ");
    let dir = tempfile::tempdir().unwrap();
    let urdf = examples().join("urdf");
    std::fs::write(
        dir.path().join("p.toml"),
        text.replace("URDF_DIR", urdf.to_str().unwrap()),
    )
    .unwrap();
    let out = ctopp(&["solve", "p.toml", "--out", "out"], dir.path());
    assert!(out.status.success(), "{}", stderr(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("interior-point") && stdout.contains("second-order cone"),
        "{stdout}"
    );
    assert!(
        stdout.contains("max ‖p̈‖/limit") && stdout.contains("max ‖ṗ‖/limit"),
        "{stdout}"
    );
    let summary: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("out/summary.json")).unwrap(),
    )
    .unwrap();
    assert!(
        summary["solver"] == "path_ipm" || summary["solver"] == "conic_ipm",
        "{}",
        summary["solver"]
    );
    let ratio = summary["max_ratio"]["tool_acceleration"][0]
        .as_f64()
        .unwrap();
    assert!(ratio <= 1.0 + 1e-3 && ratio > 0.99, "{ratio}");
    assert!(dir.path().join("out/tool.svg").exists());
}

#[test]
fn cartesian_problem_errors_are_clear() {
    let ur5 =
        "[robot]\nurdf = \"URDF_DIR/ur5.urdf\"\nbase_link = \"base_link\"\ntip_link = \"tool0\"\n";
    let scara = "[robot]\nurdf = \"URDF_DIR/scara.urdf\"\ntip_link = \"tool0\"\n";
    let line = "[path]\nkind = \"line\"\nstart = [0.635446, 0.109216, 0.327846]\nend = [0.385, 0.459, 0.178]\n";
    let rpy = "rpy = [-3.112389, 0.000796, -1.570773]\n";
    let seed = "ik_seed = [0.0, -1.2, 1.4, -1.8, -1.57, 0.0]\n";
    let cases: Vec<(String, Vec<&str>)> = vec![
        (
            format!("{ur5}{line}{rpy}{seed}[limits]\ntool_speed = 0.0\n"),
            vec!["limits.tool_speed", "greater than zero"],
        ),
        (format!("{ur5}{line}{rpy}"), vec!["path.ik_seed", "6 joint positions", "branch"]),
        (format!("{ur5}{line}{seed}"), vec!["path.rpy", "roll-pitch-yaw"]),
        (
            format!("{ur5}{line}{rpy}{seed}yaw = 0.3\n"),
            vec!["path.yaw", "does not apply"],
        ),
        (
            format!("{ur5}{line}{rpy}ik_seed = [0.0, 1.0]\n"),
            vec!["path.ik_seed", "2 values", "6 joints"],
        ),
        (
            format!("{ur5}{line}{rpy}{seed}task = \"full\"\n"),
            vec!["path.task", "\"position_yaw\""],
        ),
        (
            format!("{ur5}[path]\nkind = \"line\"\nstart = [0.635446, 0.109216, 0.327846]\nend = [1.9, 0.1, 0.3]\n{rpy}{seed}"),
            vec!["tool pose at s = ", "position ["],
        ),
        (
            format!("{scara}[path]\nkind = \"line\"\nstart = [0.3, 0.2, 0.1]\nend = [0.2, 0.3, 0.1]\nik_seed = [0.3, 1.2, 0.2, 0.05]\n"),
            vec!["path.task", "4 joints", "\"position_yaw\""],
        ),
        (
            format!("{scara}[path]\nkind = \"line\"\nstart = [0.3, 0.2, 0.1]\nend = [0.2, 0.3, 0.1]\nik_seed = [0.3, 1.2, 0.2, 0.05]\ntask = \"position_yaw\"\n{rpy}"),
            vec!["path.rpy", "does not apply"],
        ),
        (
            // 1000 rad of arc over the 1024 reference steps: each turns the tool ~0.977 rad
            format!("{ur5}[path]\nkind = \"arc\"\ncenter = [0.485446, 0.109216, 0.327846]\nu = [0.15, 0.0, 0.0]\nv = [0.0, 0.15, 0.0]\nstart_angle = 0.0\nend_angle = 1000.0\n{rpy}{seed}"),
            vec!["reference steps turns the tool by about 0.97", "more reference points", "split the path"],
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
