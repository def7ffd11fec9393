//! The `ctopp` binary on hostile and mistaken input (issue 14): bounded resources, no data
//! loss, clear messages. Each test stands for one class of input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ctopp"))
}

fn ctopp(args: &[&str], dir: &Path) -> Output {
    bin()
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn example() -> String {
    let dir = tempfile::tempdir().unwrap();
    String::from_utf8(ctopp(&["example"], dir.path()).stdout).unwrap()
}

/// A failed run: non-zero exit (not a panic or an abort), every needle in the message.
fn assert_fails(out: &Output, needles: &[&str]) {
    let msg = stderr(out);
    assert_eq!(
        out.status.code(),
        Some(1),
        "expected exit 1, got {:?}: {msg}",
        out.status
    );
    assert!(!msg.contains("panicked"), "{msg}");
    for n in needles {
        assert!(msg.contains(n), "message lacks {n:?}:\n{msg}");
    }
}

/// Writes `text` as `p.toml` in a fresh folder and solves it into `out/`.
fn solve_text(text: &str, extra: &[&str]) -> (tempfile::TempDir, Output) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("p.toml"), text).unwrap();
    let mut args = vec!["solve", "p.toml", "--out", "out", "--no-plots"];
    args.extend_from_slice(extra);
    let out = ctopp(&args, dir.path());
    (dir, out)
}

fn urdf_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/urdf")
}

// ---- resources ----

#[test]
fn endless_or_binary_input_files_fail_fast() {
    let dir = tempfile::tempdir().unwrap();
    for device in ["/dev/zero", "/dev/urandom"] {
        let out = ctopp(&["solve", device, "--out", "o"], dir.path());
        assert_fails(&out, &[device]);
        assert!(stderr(&out).contains("MiB") || stderr(&out).contains("UTF-8"));
        let panda = urdf_dir().join("panda.urdf");
        let problems = [
            format!("[robot]\nurdf = \"{device}\"\n[path]\nkind = \"waypoints\"\nwaypoints = [[0],[1]]\n"),
            format!(
                "[robot]\nurdf = \"{}\"\ntip_link = \"panda_hand_tcp\"\n[path]\nkind = \"waypoints\"\nfile = \"{device}\"\n",
                panda.display()
            ),
        ];
        for text in problems {
            let (_dir, out) = solve_text(&text, &[]);
            assert_fails(&out, &[device]);
        }
    }
}

#[test]
fn a_deeply_nested_urdf_is_an_error_not_a_stack_overflow() {
    let dir = tempfile::tempdir().unwrap();
    let depth = 30_000;
    let urdf = format!(
        "<robot name=\"x\">{}{}</robot>",
        "<a>".repeat(depth),
        "</a>".repeat(depth)
    );
    std::fs::write(dir.path().join("deep.urdf"), urdf).unwrap();
    let text =
        "[robot]\nurdf = \"deep.urdf\"\n[path]\nkind = \"waypoints\"\nwaypoints = [[0],[1]]\n";
    std::fs::write(dir.path().join("p.toml"), text).unwrap();
    let out = ctopp(&["solve", "p.toml", "--out", "o"], dir.path());
    assert_fails(&out, &["deep.urdf", "levels deep"]);
}

#[test]
fn problems_too_large_for_memory_are_refused_before_solving() {
    let ex = example();
    let (_d, out) = solve_text(&ex.replace("points = 1001", "points = 10000001"), &[]);
    assert_fails(&out, &["grid.points", "GiB", "budget", "at most"]);
    let (_d, out) = solve_text(&ex.replace("rate_hz = 1000.0", "rate_hz = 1e7"), &[]);
    assert_fails(&out, &["output.rate_hz"]);
}

#[test]
fn a_tiny_limit_is_blamed_for_a_huge_sample_count_not_the_rate() {
    let ex = example();
    for (edit, key) in [
        (
            ex.replace(
                "# velocity = [5.0, 5.0, 10.0, 0.5]",
                "velocity = [1e-9, 5.0, 10.0, 0.5]",
            ),
            "limits.velocity[0]",
        ),
        (
            ex.replace(
                "# acceleration = [40.0, 80.0, 200.0, 20.0]",
                "acceleration = [1e-12, 80.0, 200.0, 20.0]",
            ),
            "limits.acceleration[0]",
        ),
    ] {
        let (_d, out) = solve_text(&edit, &[]);
        assert_fails(&out, &[key, "lasts", "lowest around s ="]);
        let msg = stderr(&out);
        assert!(
            !msg.contains("18446744073709551615") && !msg.contains("invalid output.rate_hz"),
            "{msg}"
        );
    }
}

#[test]
fn a_large_objective_weight_is_blamed_for_a_long_motion_before_sampling() {
    // torque_variation = 1e4 makes the demo last 65 s: 6.5e6 samples at 100 kHz, whose CSV
    // (31 B·25 a sample) would pass the 4 GiB output budget; refused before sampling.
    let ex = example()
        .replace("torque_variation = 0.0", "torque_variation = 1e4")
        .replace("rate_hz = 1000.0", "rate_hz = 1e5");
    let (d, out) = solve_text(&ex, &["--plain"]);
    assert_fails(
        &out,
        &[
            "(`objective.torque_variation`)",
            "torque_variation = 1e4 makes the motion this slow",
            "write up to",
            "of memory",
        ],
    );
    assert!(!d.path().join("out").exists());
}

#[test]
fn what_a_run_writes_per_sample_is_within_the_output_budget() {
    // The UR5 circle (6 joints and a tool: trajectory.csv and tool.csv) at 20 kHz.
    let dir = tempfile::tempdir().unwrap();
    let examples = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let text = std::fs::read_to_string(examples.join("ur5_circle.toml"))
        .unwrap()
        .replace(
            "urdf/ur5.urdf",
            &urdf_dir().join("ur5.urdf").display().to_string(),
        )
        + "[output]\nrate_hz = 2e4\n";
    std::fs::write(dir.path().join("p.toml"), text).unwrap();
    let out = ctopp(
        &[
            "solve",
            "p.toml",
            "--out",
            "out",
            "--plain",
            "--no-plots",
            "--no-report",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let read = |name: &str| std::fs::read_to_string(dir.path().join("out").join(name)).unwrap();
    let (trajectory, tool) = (read("trajectory.csv"), read("tool.csv"));
    let samples = trajectory.lines().count() - 1;
    assert!(samples > 10_000, "{samples}");
    assert_eq!(tool.lines().count() - 1, samples);
    let longest = trajectory
        .lines()
        .chain(tool.lines())
        .skip(1)
        .flat_map(|l| l.split(','))
        .map(str::len)
        .max()
        .unwrap();
    assert!(
        longest < ctopp::solver::budget::CSV_NUMBER_BYTES as usize,
        "{longest}"
    );
    let per_sample = (trajectory.len() + tool.len()) as f64 / samples as f64;
    let assumed = ctopp::solver::budget::written_sample_bytes(6, true) as f64;
    assert!(
        per_sample <= assumed,
        "{per_sample} B a sample written, {assumed} assumed"
    );
    // The bound is not loose by more than a third: it is what the budget refuses on.
    assert!(
        per_sample > 0.66 * assumed,
        "{per_sample} B a sample written, {assumed} assumed"
    );
}

#[test]
fn a_tiny_tool_acceleration_is_blamed_for_a_long_motion_not_a_torque() {
    // The UR5 circle with tool_acceleration = 1e-8 m/s²: hours of motion; the tool limit is
    // to blame (it was `limits.torque[1]`, a key the file does not have).
    let dir = tempfile::tempdir().unwrap();
    let examples = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let text = std::fs::read_to_string(examples.join("ur5_circle.toml"))
        .unwrap()
        .replace(
            "urdf/ur5.urdf",
            &urdf_dir().join("ur5.urdf").display().to_string(),
        )
        .replace("# tool_acceleration = 3.0", "tool_acceleration = 1e-8 #");
    std::fs::write(dir.path().join("p.toml"), text).unwrap();
    let out = ctopp(
        &["solve", "p.toml", "--out", "out", "--no-plots"],
        dir.path(),
    );
    assert_fails(
        &out,
        &["(`limits.tool_acceleration`)", "tool acceleration limit"],
    );
    assert!(!stderr(&out).contains("limits.torque"), "{}", stderr(&out));
}

#[test]
fn unbounded_work_is_refused() {
    let ex = example();
    let (_d, out) = solve_text(
        &ex.replace("max_rounds = 8", "max_rounds = 1000000000"),
        &[],
    );
    assert_fails(&out, &["guarantee.max_rounds", "at most"]);
    let (_d, out) = solve_text(&ex.replace("tolerance = 0.001", "tolerance = 1e-15"), &[]);
    assert_fails(&out, &["guarantee.tolerance", "1e-15"]);
    let dir = tempfile::tempdir().unwrap();
    let out = ctopp(
        &["verify", "--step", "1e-300", "--out", "v", "--no-plots"],
        dir.path(),
    );
    assert_fails(&out, &["--step", "RK4 steps", "use --step ≥"]);
    assert!(!dir.path().join("v").exists());
    let out = ctopp(&["verify", "--omega", "1e12", "--out", "v"], dir.path());
    assert_fails(&out, &["--omega", "RK4", "lower --omega"]);
    assert!(!stderr(&out).contains("mass matrix"));
    let out = ctopp(&["bench", "--sizes", "10000001"], dir.path());
    assert_fails(&out, &["--sizes 10000001", "budget"]);
    let out = ctopp(&["bench", "--repeats", "1000000000"], dir.path());
    assert_fails(&out, &["--repeats"]);
}

// ---- files ----

#[test]
fn an_input_inside_the_output_folder_is_never_overwritten() {
    let dir = tempfile::tempdir().unwrap();
    let samples = "s,q1,q2,q3,q4\n0,0,0.5,0,0\n0.5,0.2,0.6,0,0.01\n1,0.4,0.7,0,0.02\n";
    std::fs::write(dir.path().join("trajectory.csv"), samples).unwrap();
    let urdf = std::fs::read_to_string(urdf_dir().join("scara.urdf")).unwrap();
    std::fs::write(dir.path().join("summary.json"), &urdf).unwrap();
    let problems = [
        format!(
            "[robot]\nurdf = \"{}\"\n[path]\nkind = \"waypoints\"\nfile = \"trajectory.csv\"\n",
            urdf_dir().join("scara.urdf").display()
        ),
        "[robot]\nurdf = \"summary.json\"\n[path]\nkind = \"waypoints\"\nwaypoints = [[0,0.5,0,0],[0.3,0.8,0,0.01]]\n"
            .to_string(),
    ];
    for text in problems {
        std::fs::write(dir.path().join("p.toml"), text).unwrap();
        let out = ctopp(&["solve", "p.toml", "--out", ".", "--no-plots"], dir.path());
        assert_fails(&out, &["would overwrite", "--out"]);
    }
    // The problem file itself, named like an output.
    std::fs::write(dir.path().join("profile.csv"), example()).unwrap();
    let out = ctopp(&["solve", "profile.csv", "--out", "."], dir.path());
    assert_fails(&out, &["profile.csv", "would overwrite"]);
    assert_eq!(
        std::fs::read_to_string(dir.path().join("profile.csv")).unwrap(),
        example()
    );
    assert_eq!(
        std::fs::read_to_string(dir.path().join("trajectory.csv")).unwrap(),
        samples
    );
    assert_eq!(
        std::fs::read_to_string(dir.path().join("summary.json")).unwrap(),
        urdf
    );
}

#[test]
fn a_signal_during_a_run_leaves_nothing_behind() {
    // A long trajectory (1 MHz) so that the run is still writing when the signal comes.
    let dir = tempfile::tempdir().unwrap();
    let text = example().replace("rate_hz = 1000.0", "rate_hz = 1e6");
    std::fs::write(dir.path().join("p.toml"), text).unwrap();
    for signal in ["TERM", "INT"] {
        let mut child = bin()
            .args(["solve", "p.toml", "--out", "out", "--plain", "--no-plots"])
            .current_dir(dir.path())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let staging = |d: &Path| {
            std::fs::read_dir(d)
                .map(|entries| {
                    entries
                        .filter_map(|e| e.ok())
                        .any(|e| e.file_name().to_string_lossy().starts_with(".ctopp-out-"))
                })
                .unwrap_or(false)
        };
        let mut seen = false;
        while child.try_wait().unwrap().is_none() {
            if staging(dir.path()) {
                seen = true;
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        assert!(seen, "the run ended before it staged anything");
        let killed = Command::new("kill")
            .args([format!("-{signal}"), child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let out = child.wait_with_output().unwrap();
        let msg = stderr(&out);
        assert!(!out.status.success(), "{msg}");
        assert!(!staging(dir.path()), "staging left behind; {msg}");
        assert!(msg.contains("nothing is left behind"), "{msg}");
        assert!(!dir.path().join("out").exists(), "{msg}");
    }
}

#[test]
fn a_signal_while_plots_are_written_leaves_nothing_behind() {
    // The handler removes the staging folder while the main thread is still writing plots
    // into it; repeated, each time after one more plot file has appeared.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("p.toml"), example()).unwrap();
    let staged_plots = |d: &Path| -> usize {
        let Ok(entries) = std::fs::read_dir(d) else {
            return 0;
        };
        entries
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().starts_with(".ctopp-out-"))
            .filter_map(|e| std::fs::read_dir(e.path()).ok())
            .flat_map(|files| files.filter_map(|f| f.ok()))
            .filter(|f| {
                let name = f.file_name().to_string_lossy().into_owned();
                name.ends_with(".svg") || name.ends_with(".png")
            })
            .count()
    };
    let mut interrupted = 0;
    for round in 0..10 {
        let mut child = bin()
            .args(["solve", "p.toml", "--out", "out", "--plain", "--no-report"])
            .current_dir(dir.path())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        while child.try_wait().unwrap().is_none() && staged_plots(dir.path()) <= round % 4 {
            std::thread::yield_now();
        }
        let _ = Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status();
        let out = child.wait_with_output().unwrap();
        let msg = stderr(&out);
        if out.status.success() {
            // The run finished first: its outputs are complete; start afresh.
            std::fs::remove_dir_all(dir.path().join("out")).unwrap();
            continue;
        }
        interrupted += 1;
        assert!(msg.contains("nothing is left behind"), "{msg}");
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n != "p.toml")
            .collect();
        assert!(left.is_empty(), "round {round}: left {left:?}; {msg}");
    }
    assert!(
        interrupted >= 5,
        "only {interrupted} of 10 runs were interrupted"
    );
}

/// Device of a path (to find a second file system).
fn device(p: &Path) -> u64 {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(p).unwrap().dev()
}

#[test]
fn output_on_another_file_system_is_written() {
    let shm = Path::new("/dev/shm");
    let dir = tempfile::tempdir().unwrap();
    if !shm.is_dir() || device(shm) == device(dir.path()) {
        eprintln!("skipped: no second file system at /dev/shm");
        return;
    }
    let other = tempfile::tempdir_in(shm).unwrap();
    // A link to a folder on the other device, as the target.
    std::os::unix::fs::symlink(other.path(), dir.path().join("link")).unwrap();
    let out = ctopp(&["demo", "--out", "link", "--no-plots"], dir.path());
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(other.path().join("summary.json").is_file());
    // The fallback itself: a move across devices copies.
    let from = dir.path().join("a.txt");
    std::fs::write(&from, "x").unwrap();
    let to = other.path().join("a.txt");
    ctopp_cli::output::folder::move_file(&from, &to).unwrap();
    assert!(!from.exists());
    assert_eq!(std::fs::read_to_string(&to).unwrap(), "x");
}

#[test]
fn outputs_of_an_earlier_run_are_not_left_beside_new_ones() {
    let dir = tempfile::tempdir().unwrap();
    assert!(ctopp(&["verify", "--out", "o"], dir.path())
        .status
        .success());
    for f in ["joints.png", "tracking.csv", "tracking.svg"] {
        assert!(dir.path().join("o").join(f).exists(), "{f}");
    }
    std::fs::write(dir.path().join("o/mine.svg"), "keep").unwrap();
    let out = ctopp(&["demo", "--out", "o", "--no-plots"], dir.path());
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("removed"), "{}", stderr(&out));
    for f in [
        "joints.png",
        "joints.svg",
        "torques.svg",
        "phase.png",
        "tool.svg",
        "tracking.csv",
        "tracking.png",
    ] {
        assert!(!dir.path().join("o").join(f).exists(), "{f} is stale");
    }
    assert!(dir.path().join("o/trajectory.csv").exists());
    assert_eq!(
        std::fs::read_to_string(dir.path().join("o/mine.svg")).unwrap(),
        "keep"
    );
}

#[test]
fn a_closed_or_full_stdout_is_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    for args in [&["demo", "--out", "o", "--no-plots"][..], &["example"][..]] {
        // The reader closes at once, like `| head -0`.
        let mut child = bin()
            .args(args)
            .current_dir(dir.path())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        assert!(out.status.success(), "{:?}: {}", out.status, stderr(&out));
        assert!(!stderr(&out).contains("panicked"));
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = bin()
            .args(args)
            .current_dir(dir.path())
            .stdout(full)
            .output()
            .unwrap();
        assert_fails(&out, &["standard output", "No space left"]);
    }
}

// ---- messages ----

#[test]
fn gravity_of_the_wrong_shape_says_both_forms() {
    let ex = example().replace("# gravity  = 9.81", "gravity = [0, -9.81]");
    let (_d, out) = solve_text(&ex, &[]);
    assert_fails(&out, &["robot.gravity", "2 values", "[x, y, z]", "line 12"]);
    assert!(!stderr(&out).contains("untagged"));
}

#[test]
fn long_keys_and_long_numbers_are_not_echoed_in_full() {
    let key = "x".repeat(10_000_000);
    let (_d, out) = solve_text(
        &example().replace("[grid]", &format!("[grid]\n{key} = 1")),
        &[],
    );
    assert_fails(&out, &["unknown field", "10000000 characters"]);
    assert!(stderr(&out).len() < 2_000, "{} bytes", stderr(&out).len());
    let (_d, out) = solve_text(
        &example().replace(
            "torque = [8.0, 4.0, 1.0, 15.0]",
            "torque = [8.0, 4.0, 1.0, -1e300]",
        ),
        &[],
    );
    assert_fails(&out, &["limits.torque[3]", "-1e300"]);
    assert!(!stderr(&out).contains("0000000000000"), "{}", stderr(&out));
}

#[test]
fn errors_are_located_at_the_element_with_toml_spans() {
    // A multi-line array: the bad element's own line, not the key's.
    let ex = example().replace(
        "torque = [8.0, 4.0, 1.0, 15.0]",
        "torque = [8.0,\n  4.0,\n  -1.0,\n  15.0]",
    );
    let line = ex.lines().position(|l| l.trim() == "-1.0,").unwrap() + 1;
    let (_d, out) = solve_text(&ex, &[]);
    assert_fails(&out, &["limits.torque[2]", &format!("line {line} ")]);
    // A dotted key at the root is found as well.
    let dotted = example()
        .replace("[limits]\ntorque = [8.0, 4.0, 1.0, 15.0]", "")
        .replace("[robot]", "limits.torque = [8.0, 4.0, 1.0]\n[robot]");
    let line = dotted
        .lines()
        .position(|l| l.starts_with("limits.torque"))
        .unwrap()
        + 1;
    let (_d, out) = solve_text(&dotted, &[]);
    assert_fails(
        &out,
        &["limits.torque", "3 values", &format!("line {line} ")],
    );
}

#[test]
fn a_urdf_chain_without_joints_names_the_links() {
    let text = format!(
        "[robot]\nurdf = \"{}\"\nbase_link = \"panda_link0\"\ntip_link = \"panda_link0\"\n[path]\nkind = \"waypoints\"\nwaypoints = [[0],[1]]\n",
        urdf_dir().join("panda.urdf").display()
    );
    let (_d, out) = solve_text(&text, &[]);
    assert_fails(&out, &["base_link `panda_link0`", "tip_link"]);
    assert!(!stderr(&out).contains("0 joints"));
}

// ---- wrong answers with exit 0 become errors ----

/// The example with the ellipse replaced by a line from `start` to `end`.
fn line_example(start: &str, end: &str) -> String {
    example()
        .replace(
            "kind = \"ellipse\"",
            &format!("kind = \"line\"\nstart = {start}\nend = {end}\n#"),
        )
        .replace("center = [0.0, 0.3, 0.2]", "")
        .replace("u = [0.35, 0.0, 0.0]", "")
        .replace("v = [0.0, 0.0, 0.1]", "")
}

#[test]
fn a_near_singular_path_is_an_error_not_a_2493_fold_overrun() {
    for extra in [&[][..], &["--plain"][..]] {
        let (dir, out) = solve_text(
            &line_example("[0.0, 0.3, 0.2]", "[0.0, 0.4999999, 0.2]"),
            extra,
        );
        assert_fails(&out, &["singular", "grid", "[0.999000, 1.000000]"]);
        assert!(!dir.path().join("out").exists());
    }
    let (_d, out) = solve_text(&line_example("[0.0, 0.3, 0.2]", "[0.0, 0.45, 0.2]"), &[]);
    assert!(out.status.success(), "{}", stderr(&out));
}

#[test]
fn badly_scaled_limits_are_an_error_not_optimal() {
    let ex = example().replace(
        "torque = [8.0, 4.0, 1.0, 15.0]",
        "torque = [1e12, 1e12, 1e12, 1e12]",
    );
    for extra in [&[][..], &["--plain"][..]] {
        let (_d, out) = solve_text(&ex, extra);
        assert_fails(&out, &["does not hold up", "joint 4", "real range"]);
    }
}

#[test]
fn a_solver_stopping_without_a_certificate_names_the_likely_cause() {
    let ex = example()
        .replace(
            "torque = [8.0, 4.0, 1.0, 15.0]",
            "torque = [1e-9, 4.0, 1.0, 15.0]",
        )
        .replace("name = \"auto\"", "name = \"socp\"");
    let (_d, out) = solve_text(&ex, &["--plain"]);
    // Depending on Clarabel's build (features unified across the workspace) it stops "dual
    // infeasible" or returns a profile off its rows: either way an error naming the cause.
    assert_fails(&out, &["real range"]);
    let msg = stderr(&out);
    assert!(
        msg.contains("likely cause") || msg.contains("does not hold up"),
        "{msg}"
    );
}

#[test]
fn a_line_shorter_than_a_nanometre_is_refused_by_its_length() {
    // 1e-11 m: the solver's answer "did not hold up" (torques of 1e13), blamed on scaling.
    let (_d, out) = solve_text(
        &line_example("[0.0, 0.3, 0.2]", "[0.0, 0.30000000001, 0.2]"),
        &[],
    );
    assert_fails(
        &out,
        &["(`path.end`)", "1.0e-11 m from path.start", "1e-9 m"],
    );
    assert!(
        !stderr(&out).contains("does not hold up"),
        "{}",
        stderr(&out)
    );
    // A micrometre is a motion like any other.
    let (_d, out) = solve_text(
        &line_example("[0.0, 0.3, 0.2]", "[0.0, 0.300001, 0.2]"),
        &[],
    );
    assert!(out.status.success(), "{}", stderr(&out));
}
