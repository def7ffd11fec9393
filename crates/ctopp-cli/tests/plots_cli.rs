//! The PNG/SVG plots of the demo, read back from their SVG: legends right of the data area,
//! tick labels without "-0", units per joint from its type, the clipped speed cap said to be
//! clipped, and each curve drawn (the sampled phase curve under the grid points' curve).

mod common;

use common::{ctopp, stderr};

/// Each `<text>` of an SVG: its x position and its content.
fn texts(svg: &str) -> Vec<(f64, String)> {
    svg.split("<text ")
        .skip(1)
        .filter_map(|chunk| {
            let x = chunk
                .split("x=\"")
                .nth(1)?
                .split('"')
                .next()?
                .parse()
                .ok()?;
            let body = chunk.split_once('>')?.1.split("</text>").next()?;
            Some((x, body.trim().to_string()))
        })
        .collect()
}

/// The demo's plots, as SVG text by name.
fn demo_svgs() -> Vec<(String, String)> {
    let dir = tempfile::tempdir().unwrap();
    let o = ctopp(&["demo", "--out", "out", "--no-report"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    ["joints", "torques", "phase", "tool"]
        .iter()
        .map(|n| {
            let svg = std::fs::read_to_string(dir.path().join(format!("out/{n}.svg"))).unwrap();
            (n.to_string(), svg)
        })
        .collect()
}

#[test]
fn legends_sit_right_of_the_data_and_ticks_have_no_negative_zero() {
    for (name, svg) in demo_svgs() {
        let all = texts(&svg);
        assert!(all.len() > 10, "{name}: {} texts", all.len());
        for (_, t) in &all {
            let negative_zero = t.starts_with('-') && t.parse::<f64>() == Ok(0.0);
            assert!(!negative_zero, "{name}: tick label {t}");
        }
        // the data area ends 250 px before the right edge (1100 px): legend labels start after
        let labels = ["limits", "joint1 (rad)", "x", "ṡ at the grid points"];
        for (x, t) in all.iter().filter(|(_, t)| labels.contains(&t.as_str())) {
            assert!(*x > 850.0, "{name}: legend `{t}` at x = {x}, over the data");
        }
    }
}

#[test]
fn units_follow_each_joints_type_and_a_clipped_curve_says_so() {
    let svgs = demo_svgs();
    let get = |n: &str| texts(&svgs.iter().find(|(k, _)| k == n).unwrap().1);
    let torques: Vec<String> = get("torques").into_iter().map(|(_, t)| t).collect();
    // three revolute joints in N·m, the prismatic fourth in N
    assert_eq!(torques.iter().filter(|t| *t == "N·m").count(), 3);
    assert_eq!(torques.iter().filter(|t| *t == "N").count(), 1);
    assert!(torques.iter().any(|t| t == "force of joint4"));
    let joints: Vec<String> = get("joints").into_iter().map(|(_, t)| t).collect();
    assert!(joints.iter().any(|t| t == "joint4 (m/s)"));
    assert!(joints.iter().any(|t| t == "rad/s or m/s"));
    let phase: Vec<String> = get("phase").into_iter().map(|(_, t)| t).collect();
    assert!(phase.iter().any(|t| t.contains("clipped")), "{phase:?}");
    assert!(phase.iter().any(|t| t == "ṡ(s), sampled trajectory"));
}

/// The plots of the Franka example (jerk and torque-rate limits), solved on the plain grid.
fn franka_svgs() -> (String, String) {
    let dir = tempfile::tempdir().unwrap();
    let problem = common::examples().join("panda_franka.toml");
    let args = [
        "solve",
        problem.to_str().unwrap(),
        "--plain",
        "--out",
        "out",
    ];
    let o = ctopp(&[&args[..], &["--no-report"]].concat(), dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    // every file written is one ctopp knows as its own (and so removes when stale)
    for entry in std::fs::read_dir(dir.path().join("out")).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        let known = ctopp_cli::output::folder::OUTPUT_NAMES.contains(&name.as_str());
        assert!(known, "{name} is not in OUTPUT_NAMES");
    }
    let read = |n: &str| std::fs::read_to_string(dir.path().join(format!("out/{n}.svg"))).unwrap();
    (read("joints"), read("torque_rates"))
}

#[test]
fn the_jerk_panel_and_torque_rate_plot_show_their_limits() {
    let (joints, rates) = franka_svgs();
    for (name, svg, title, unit) in [
        ("joints", &joints, "joint jerks d³q/dt³", "rad/s³"),
        ("torque_rates", &rates, "torque rates τ̇", "N·m/s"),
    ] {
        let all = texts(svg);
        assert!(all.iter().any(|(_, t)| t == title), "{name}: no `{title}`");
        assert!(all.iter().any(|(_, t)| t == unit), "{name}: no unit {unit}");
        let legend = all
            .iter()
            .find(|(_, t)| t == "limits ±Lᵢ (joint colours)")
            .unwrap_or_else(|| panic!("{name}: no limits legend"));
        assert!(legend.0 > 850.0, "{name}: limits legend over the data");
    }
    // the largest jerk limit (10 000 rad/s³, joints 6 and 7) is inside the panel's y range:
    // its tick is labelled on both sides
    let ticks: Vec<String> = texts(&joints).into_iter().map(|(_, t)| t).collect();
    assert!(ticks.iter().any(|t| t == "10000") && ticks.iter().any(|t| t == "-10000"));
}

#[test]
fn the_demo_has_a_jerk_panel_without_limit_lines_and_no_torque_rate_plot() {
    let dir = tempfile::tempdir().unwrap();
    let o = ctopp(&["demo", "--out", "out", "--no-report"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(dir.path().join("out/joints.svg")).unwrap();
    let all: Vec<String> = texts(&svg).into_iter().map(|(_, t)| t).collect();
    // no third-order limit: the title says the jumps of q̈ at grid points are not drawn
    let title =
        "joint jerks d³q/dt³ within grid intervals (no jerk limit: q̈ may jump at grid points)";
    assert!(all.iter().any(|t| t == title), "{all:?}");
    assert!(!all.iter().any(|t| t.starts_with("limits ±")));
    assert!(!dir.path().join("out/torque_rates.svg").exists());
}
