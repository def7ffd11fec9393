//! Hostile and mistaken inputs to the library: bounded reads, the URDF loader's checks,
//! and results that must be errors rather than wrong answers.

use std::path::PathBuf;

use ctopp::{Error, UrdfOptions, UrdfRobot};

const LINK_OK: &str = r#"<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#;

/// A two-joint arm `world → a → b`; `j2_limit` is joint j2's `<limit>` attributes.
fn two_joint(j2_name: &str, j2_limit: &str) -> String {
    format!(
        r#"<robot name="t">
  <link name="world"/>
  <link name="a">{LINK_OK}</link>
  <link name="b">{LINK_OK}</link>
  <joint name="j1" type="revolute"><parent link="world"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/></joint>
  <joint name="{j2_name}" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0.5 0"/>
    <axis xyz="0 1 0"/><limit {j2_limit}/></joint>
</robot>"#
    )
}

fn urdf_error(text: &str, options: &UrdfOptions) -> String {
    match UrdfRobot::from_urdf_str(text, options) {
        Err(e @ Error::Urdf { .. }) => e.to_string(),
        Err(e) => panic!("not a URDF error: {e}"),
        Ok(_) => panic!("loaded:\n{text}"),
    }
}

const J2_OK: &str = r#"lower="-1" upper="1" effort="5" velocity="3""#;

#[test]
fn the_hand_made_arm_loads() {
    assert!(UrdfRobot::from_urdf_str(&two_joint("j2", J2_OK), &UrdfOptions::default()).is_ok());
}

#[test]
fn inverted_or_nan_position_limits_are_refused_by_joint() {
    for (limit, needle) in [
        (
            r#"lower="1" upper="-1" effort="5" velocity="3""#,
            "above upper",
        ),
        (r#"lower="nan" upper="1" effort="5" velocity="3""#, "finite"),
        (r#"lower="-1" upper="1" effort="-5" velocity="3""#, "effort"),
        (
            r#"lower="-1" upper="1" effort="5" velocity="nan""#,
            "velocity",
        ),
    ] {
        let msg = urdf_error(&two_joint("j2", limit), &UrdfOptions::default());
        assert!(msg.contains("joint `j2`") && msg.contains(needle), "{msg}");
    }
}

#[test]
fn duplicate_joint_names_are_refused() {
    let msg = urdf_error(&two_joint("j1", J2_OK), &UrdfOptions::default());
    assert!(msg.contains("joint `j1`") && msg.contains("twice"), "{msg}");
}

#[test]
fn a_chain_without_joints_says_why() {
    let same = UrdfOptions {
        base_link: Some("a".into()),
        tip_link: Some("a".into()),
        ..UrdfOptions::default()
    };
    let msg = urdf_error(&two_joint("j2", J2_OK), &same);
    assert!(
        msg.contains("base_link `a`") && msg.contains("tip_link") && msg.contains("`b`"),
        "{msg}"
    );
    let fixed = two_joint("j2", J2_OK).replace(
        "</robot>",
        r#"<link name="c"/><joint name="jc" type="fixed"><parent link="b"/><child link="c"/></joint></robot>"#,
    );
    let options = UrdfOptions {
        base_link: Some("b".into()),
        tip_link: Some("c".into()),
        ..UrdfOptions::default()
    };
    let msg = urdf_error(&fixed, &options);
    assert!(msg.contains("fixed joints only"), "{msg}");
}

#[test]
fn deep_xml_nesting_is_refused_before_parsing() {
    let depth = 30_000;
    let text = format!(
        "<robot name=\"x\">{}{}</robot>",
        "<a>".repeat(depth),
        "</a>".repeat(depth)
    );
    let msg = urdf_error(&text, &UrdfOptions::default());
    assert!(msg.contains("levels deep"), "{msg}");
}

#[test]
fn a_long_side_branch_and_a_joint_cycle_do_not_recurse_or_hang() {
    // 20 000 fixed links hanging off link `a`: merged without recursion.
    let mut side = String::new();
    for i in 0..20_000 {
        let parent = if i == 0 {
            "a".to_string()
        } else {
            format!("s{}", i - 1)
        };
        side.push_str(&format!(
            r#"<link name="s{i}"/><joint name="f{i}" type="fixed"><parent link="{parent}"/><child link="s{i}"/></joint>"#
        ));
    }
    let text = two_joint("j2", J2_OK).replace("</robot>", &format!("{side}</robot>"));
    let options = UrdfOptions {
        tip_link: Some("b".into()),
        ..UrdfOptions::default()
    };
    assert!(UrdfRobot::from_urdf_str(&text, &options).is_ok());
    // A cycle c → d → c below an unrelated root: named, not an endless walk.
    let cycle = two_joint("j2", J2_OK).replace(
        "</robot>",
        r#"<link name="c"/><link name="d"/>
        <joint name="cd" type="fixed"><parent link="c"/><child link="d"/></joint>
        <joint name="dc" type="fixed"><parent link="d"/><child link="c"/></joint></robot>"#,
    );
    for (base, tip) in [(Some("c"), None), (None, Some("c"))] {
        let options = UrdfOptions {
            base_link: base.map(String::from),
            tip_link: tip.map(String::from),
            ..UrdfOptions::default()
        };
        assert!(UrdfRobot::from_urdf_str(&cycle, &options).is_err());
    }
}

#[test]
fn endless_or_binary_files_fail_fast() {
    for device in ["/dev/zero", "/dev/urandom"] {
        let e = UrdfRobot::from_file(device, &UrdfOptions::default()).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains(device), "{msg}");
        assert!(msg.contains("MiB") || msg.contains("UTF-8"), "{msg}");
    }
    let dir = tempfile_dir();
    let big = dir.join("big.txt");
    std::fs::write(&big, vec![b' '; 2048]).unwrap();
    let e = ctopp::input::read_text(&big, 1024).unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::FileTooLarge);
    assert_eq!(ctopp::input::read_text(&big, 2048).unwrap().len(), 2048);
}

fn tempfile_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ctopp-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

// ---- solver results checked against their own rows, the limits and the certificate ----

use ctopp::solver::check::{self, ROW_TOLERANCE};
use ctopp::{demo_problem, solve, Limits, SolveOptions, SolverChoice, SolverSettings};

/// The plain grid solution with `solver`.
fn settings(solver: SolverChoice) -> SolveOptions {
    SolveOptions::plain(SolverSettings {
        solver,
        ..SolverSettings::default()
    })
}

/// Largest `τ/limit` at the interval midpoints, the torques recomputed by inverse dynamics
/// from the profile alone: `q̇ = q' ṡ`, `q̈ = q'' ṡ² + q' s̈` with `ṡ² = (b_k + b_{k+1})/2`,
/// `s̈ = (b_{k+1} − b_k)/2Δs` (formulation §2), independent of the rows and the solver's check.
fn midpoint_torque_ratio(problem: &ctopp::Problem, profile: &ctopp::Profile) -> f64 {
    let n = problem.robot.dof();
    let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut qd, mut qdd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (s, b) = (profile.s(), profile.b());
    let mut worst = 0.0f64;
    for k in 0..s.len() - 1 {
        let (mid, b_mid) = (0.5 * (s[k] + s[k + 1]), 0.5 * (b[k] + b[k + 1]));
        let a = (b[k + 1] - b[k]) / (2.0 * (s[k + 1] - s[k]));
        problem.path.eval(mid, &mut q, &mut dq, &mut ddq).unwrap();
        for i in 0..n {
            qd[i] = dq[i] * b_mid.sqrt();
            qdd[i] = ddq[i] * b_mid + dq[i] * a;
        }
        problem.robot.inverse_dynamics(&q, &qd, &qdd, &mut tau);
        let limits = problem
            .limits
            .torque_min
            .iter()
            .zip(&problem.limits.torque_max);
        for (t, (lo, hi)) in tau.iter().zip(limits) {
            worst = worst.max(if *t >= 0.0 { t / hi } else { t / lo });
        }
    }
    worst
}

#[test]
fn good_results_keep_the_recomputed_midpoint_torques_with_a_stated_margin() {
    let problem = demo_problem(1001).unwrap();
    for solver in [SolverChoice::Reachability, SolverChoice::Socp] {
        let s = solve(&problem, &settings(solver)).unwrap();
        let worst = midpoint_torque_ratio(&problem, s.profile());
        // within the limits up to the row tolerance, and active at the optimum (~1, not inside)
        assert!(
            worst <= 1.0 + 1e-6,
            "{solver:?}: midpoint torque ratio {worst}"
        );
        assert!(
            worst > 1.0 - 1e-6,
            "{solver:?}: midpoint torque ratio {worst}"
        );
    }
}

#[test]
fn a_profile_over_a_limit_is_named_by_joint_interval_and_kind() {
    let problem = demo_problem(201).unwrap();
    let s = solve(&problem, &settings(SolverChoice::Reachability)).unwrap();
    // 1 % faster everywhere: some torque row breaks.
    let p = s.profile();
    let fast =
        ctopp::Profile::from_b(p.s().to_vec(), p.b().iter().map(|b| b * 1.01).collect()).unwrap();
    let e = check::check_rows(s.constraints(), &fast, ROW_TOLERANCE).unwrap_err();
    assert_eq!(e.limit, ctopp::LimitKind::Torque);
    assert!(e.joint.is_some() && e.interval < 200, "{e:?}");
    let msg = e.to_string();
    assert!(
        msg.contains(&format!("joint {}", e.joint.unwrap() + 1)),
        "{msg}"
    );
    let e = check::check_limits(
        s.samples(),
        s.limits(),
        s.constraints(),
        &fast,
        ROW_TOLERANCE,
    )
    .unwrap_err();
    assert_eq!(e.limit, ctopp::LimitKind::Torque);
    // Within round-off of the rows: passes.
    let nudged = ctopp::Profile::from_b(
        p.s().to_vec(),
        p.b().iter().map(|b| b * (1.0 + 1e-9)).collect(),
    )
    .unwrap();
    assert!(check::check_rows(s.constraints(), &nudged, ROW_TOLERANCE).is_ok());
}

#[test]
fn badly_scaled_limits_cannot_pass_as_optimal() {
    // Torque limits of 1e12 on an arm whose loads are a few N·m: joint 4's row is dropped as
    // "not depending on (a, b)" at that scale, and the SOCP stops "optimal" with joint 4 far
    // over its limit at the midpoints. The check names joint 4 and says to rescale.
    let mut problem = demo_problem(1001).unwrap();
    problem.limits = Limits::symmetric(&[1e12; 4]);
    let e = match solve(&problem, &settings(SolverChoice::Socp)) {
        Err(Error::Unreliable(e)) => e,
        other => panic!(
            "expected an unreliable result, got {:?}",
            other.map(|s| s.terms())
        ),
    };
    assert_eq!(
        (e.joint, e.limit),
        (Some(3), ctopp::LimitKind::Torque),
        "{e}"
    );
    assert!(e.to_string().contains("real range"), "{e}");
}

// ---- infeasibility names the limit that really cannot be met ----

/// Solves the demo with `torque` limits; the infeasibility it reports.
fn infeasible_with(torque: [f64; 4]) -> ctopp::InfeasibleAt {
    let mut problem = demo_problem(1001).unwrap();
    problem.limits = Limits::symmetric(&torque);
    match solve(&problem, &settings(SolverChoice::Auto)) {
        Err(Error::Infeasible(at)) => at,
        other => panic!("expected infeasible, got {:?}", other.map(|s| s.terms())),
    }
}

/// The value in "would have to be at least X".
fn advised_value(detail: &str) -> f64 {
    let rest = detail.split("at least ").nth(1).expect(detail);
    rest.split_whitespace()
        .next()
        .unwrap()
        .parse()
        .expect(detail)
}

#[test]
fn a_joint_that_cannot_hold_its_weight_is_blamed_first() {
    // Joint 4 (prismatic, 0.5 kg) needs 4.905 N to hold still; 1 N cannot, however large the
    // other limits are.
    let at = infeasible_with([10_000.0, 10_000.0, 10_000.0, 1.0]);
    assert_eq!(
        (at.joint, at.limit),
        (Some(3), ctopp::LimitKind::Torque),
        "{}",
        at.detail
    );
    assert!(at.detail.contains("4.905"), "{}", at.detail);
}

#[test]
fn an_unloaded_joint_outside_an_asymmetric_range_is_named_with_load_and_range() {
    // Joint 1 of the demo (a SCARA's base, its axis vertical) moves and carries no static
    // load; a range [1, 150] N·m does not contain 0: the message states the load and the
    // range, not a centred "load -75.5 vs limit 74.5".
    let mut problem = demo_problem(1001).unwrap();
    let mut limits = Limits::symmetric(&[10_000.0; 4]);
    limits.torque_min[0] = 1.0;
    limits.torque_max[0] = 150.0;
    problem.limits = limits;
    let at = match solve(&problem, &settings(SolverChoice::Auto)) {
        Err(Error::Infeasible(at)) => at,
        other => panic!("expected infeasible, got {:?}", other.map(|s| s.terms())),
    };
    assert_eq!(at.joint, Some(0), "{}", at.detail);
    assert!(
        at.detail.contains("load 0.000000 at s =")
            && at
                .detail
                .contains("outside its torque range [1.000000, 150.000000]"),
        "{}",
        at.detail
    );
    assert!(
        !at.detail.contains("load -75.5") && !at.detail.contains("limit 74.5"),
        "{}",
        at.detail
    );
}

#[test]
fn following_the_advice_makes_the_problem_feasible_and_less_does_not() {
    for torque in [[8.0, 4.0, 1.0, 1.0], [10_000.0, 10_000.0, 10_000.0, 1.0]] {
        let at = infeasible_with(torque);
        let joint = at.joint.unwrap();
        let value = advised_value(&at.detail);
        let mut problem = demo_problem(1001).unwrap();
        let mut raised = torque;
        raised[joint] = value;
        problem.limits = Limits::symmetric(&raised);
        let solved = solve(&problem, &settings(SolverChoice::Auto));
        assert!(
            solved.is_ok(),
            "advice {value} for joint {}: {:?}",
            joint + 1,
            solved.err()
        );
        raised[joint] = value * 0.99;
        problem.limits = Limits::symmetric(&raised);
        assert!(matches!(
            solve(&problem, &settings(SolverChoice::Auto)),
            Err(Error::Infeasible(_))
        ));
    }
}

// ---- the grid must resolve the path (near-singular paths) ----

use std::sync::Arc;

/// The demo SCARA on a line from `start` to `end` (a tool path), on `points` grid points.
fn line_problem(start: [f64; 3], end: [f64; 3], points: usize) -> ctopp::Result<ctopp::Problem> {
    let mut problem = demo_problem(points)?;
    let line = ctopp::Line::new(start, end, 0.0, 0.0)?;
    problem.path = Arc::new(ctopp::IkPath::new(problem.robot.clone(), Arc::new(line))?);
    Ok(problem)
}

fn samples_of(problem: &ctopp::Problem) -> ctopp::PathSamples {
    ctopp::PathSamples::evaluate(problem.robot.as_ref(), problem.path.as_ref(), &problem.grid)
        .unwrap()
}

#[test]
fn a_path_ending_just_short_of_full_stretch_is_not_resolved() {
    // Reach is 0.5 m: ending 1e-7 short passes the singularity threshold but q'' grows ~1e5×
    // over the last interval.
    let problem = line_problem([0.0, 0.3, 0.2], [0.0, 0.4999999, 0.2], 1001).unwrap();
    let e = check::check_resolution(&samples_of(&problem)).unwrap_err();
    assert!(e.s > 0.99, "{e}");
    assert!(e.to_string().contains("singular"), "{e}");
    assert!(matches!(
        solve(&problem, &SolveOptions::default()),
        Err(Error::Unreliable(_))
    ));
    // Away from the singularity the same line is resolved, as is the demo.
    let fine = line_problem([0.0, 0.3, 0.2], [0.0, 0.45, 0.2], 1001).unwrap();
    assert!(check::check_resolution(&samples_of(&fine)).is_ok());
    assert!(check::check_resolution(&samples_of(&demo_problem(1001).unwrap())).is_ok());
    // The demo's ellipse on 3 points is not resolved either (q'' ∝ cos 2πs).
    assert!(check::check_resolution(&samples_of(&demo_problem(3).unwrap())).is_err());
}

// ---- a small arc is not a degenerate one (issue 21) ----

#[test]
fn a_micrometre_arc_is_accepted_and_parallel_or_zero_axes_are_named() {
    use ctopp::EllipticArc;
    for r in [1e-3, 1e-6, 1e-9] {
        let arc =
            EllipticArc::ellipse([0.5, 0.0, 0.3], [r, 0.0, 0.0], [0.0, 0.8 * r, 0.6 * r], 0.0);
        assert!(arc.is_ok(), "radius {r}: {:?}", arc.err());
    }
    let parallel = EllipticArc::ellipse([0.5, 0.0, 0.3], [1e-6, 0.0, 0.0], [2e-6, 1e-18, 0.0], 0.0);
    let msg = parallel.unwrap_err().to_string();
    assert!(msg.contains("path.u") && msg.contains("parallel"), "{msg}");
    let zero = EllipticArc::ellipse([0.5, 0.0, 0.3], [1.0, 0.0, 0.0], [0.0; 3], 0.0);
    let msg = zero.unwrap_err().to_string();
    assert!(msg.contains("path.v") && msg.contains("is zero"), "{msg}");
}
