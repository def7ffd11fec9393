//! Jerk and torque-rate limits through the CLI: the Franka example's trajectory checked here
//! from `trajectory.csv` alone — the jerk columns, and the velocity, acceleration and jerk a
//! 1 kHz position controller computes by differences of the positions — and the refusals of
//! bad third-order inputs, each naming its key.

mod common;

use common::{ctopp, examples, solve_text, stderr};

fn column(header: &[&str], name: &str) -> usize {
    header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn franka_example_is_what_a_position_controller_takes() {
    let dir = tempfile::tempdir().unwrap();
    let problem = examples().join("panda_franka.toml");
    let out = ctopp(
        &[
            "solve",
            problem.to_str().unwrap(),
            "--out",
            "out",
            "--no-plots",
            "--no-report",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let out_dir = dir.path().join("out");
    common::assert_guarantee_held(&out_dir);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    let num = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (jerk, vel, acc, rate) = (
        num(&s["limits"]["jerk"]),
        num(&s["limits"]["velocity_max"]),
        num(&s["limits"]["acceleration_max"]),
        num(&s["limits"]["torque_rate"]),
    );
    let t = &s["third_order"];
    for r in num(&t["jerk_ratio"])
        .iter()
        .chain(&num(&t["torque_rate_ratio"]))
    {
        assert!(*r <= 1.001, "{t}");
    }
    assert!(t["iterations"].as_u64().unwrap() >= 2, "{t}");
    // the first grid's solve is timed (it was reported as 0 ms)
    let g = &s["guarantee"];
    let (first, total) = (
        g["first_solve_time_ms"].as_f64().unwrap(),
        g["total_time_ms"].as_f64().unwrap(),
    );
    assert!(first > 0.0 && first <= total, "{g}");
    let csv = std::fs::read_to_string(out_dir.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let tol = 1.001;
    for i in 0..7 {
        let (cq, cj, cr) = (
            column(&header, &format!("q{}", i + 1)),
            column(&header, &format!("qddd{}", i + 1)),
            column(&header, &format!("taud{}", i + 1)),
        );
        for r in &rows {
            assert!(
                r[cj].abs() <= jerk[i] * tol,
                "jerk {} at t = {}",
                r[cj],
                r[0]
            );
            assert!(
                r[cr].abs() <= rate[i] * tol,
                "torque rate {} at t = {}",
                r[cr],
                r[0]
            );
        }
        // the controller's differences at h = 1 ms, at rest before the start and after the
        // end (the last sample, at T, may come less than 1 ms after the one before)
        let h = 1e-3;
        let count = rows.len() - 1;
        let q_at = |j: i64| -> f64 { rows[j.clamp(0, count as i64) as usize][cq] };
        for j in 0..(count as i64 + 4) {
            let d1 = (q_at(j) - q_at(j - 1)) / h;
            let d2 = (q_at(j) - 2.0 * q_at(j - 1) + q_at(j - 2)) / (h * h);
            let d3 = (q_at(j) - 3.0 * q_at(j - 1) + 3.0 * q_at(j - 2) - q_at(j - 3)) / (h * h * h);
            assert!(
                d1.abs() <= vel[i] * tol,
                "velocity difference {d1} at sample {j}"
            );
            assert!(
                d2.abs() <= acc[i] * tol,
                "acceleration difference {d2} at sample {j}"
            );
            assert!(
                d3.abs() <= jerk[i] * tol,
                "jerk difference {d3} at sample {j}"
            );
        }
    }
}

/// Runs a SCARA line problem with the extra `[limits]` and `[boundary]` lines; the run must
/// fail naming `key`.
fn refused(limits: &str, boundary: &str, key: &str) {
    let problem = format!(
        "[robot]\nmodel = \"scara\"\n\n[path]\nkind = \"waypoints\"\nwaypoints = [[0.0, 0.3, 0.1, 0.0], [0.5, 0.8, 0.2, 0.1]]\n\n[limits]\n{limits}\n\n[boundary]\n{boundary}\n\n[grid]\npoints = 101\n"
    );
    let out = solve_text(&problem);
    let err = stderr(&out);
    assert!(!out.status.success(), "accepted:\n{problem}");
    assert!(err.contains(key), "{err}");
}

#[test]
fn bad_third_order_inputs_are_refused_by_key() {
    let j = "jerk = [50.0, 50.0, 5.0, 50.0]";
    refused("jerk = [0.0, 50.0, 5.0, 50.0]", "", "limits.jerk");
    refused("jerk = [-1.0, 50.0, 5.0, 50.0]", "", "limits.jerk");
    refused("jerk = [50.0, 50.0]", "", "limits.jerk");
    refused(
        "torque_rate = [1e3, 1e3, 1e3, nan]",
        "",
        "limits.torque_rate",
    );
    refused(
        "",
        "start_acceleration = 1.0\nstart_speed = 0.5",
        "boundary.start_acceleration",
    );
    refused(j, "start_acceleration = 1.0", "at rest at its start");
    // without a jerk limit the key does not apply, and the message says so (not "at rest")
    refused(
        "",
        "start_acceleration = 1.0",
        "applies with a jerk or torque-rate limit",
    );
    refused(
        j,
        "start_speed = 0.3\nstart_acceleration = 1e6",
        "cannot be met at s = 0",
    );
    refused(
        &format!("{j}\npower = [1e3, 1e3, 1e3, 1e3]"),
        "",
        "limits.power",
    );
    refused(
        &format!("{j}\ntool_acceleration = 1.0"),
        "",
        "limits.tool_acceleration",
    );
}

#[test]
fn a_jerk_limit_too_low_to_sample_names_the_duration() {
    let problem = "[robot]\nmodel = \"scara\"\n\n[path]\nkind = \"waypoints\"\nwaypoints = [[0.0, 0.3, 0.1, 0.0], [0.5, 0.8, 0.2, 0.1]]\n\n[limits]\njerk = [1e-12, 1e-12, 1e-12, 1e-12]\n\n[grid]\npoints = 101\n";
    let out = solve_text(problem);
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(
        err.contains("limits.jerk") && err.contains("lasts at least"),
        "{err}"
    );
}
