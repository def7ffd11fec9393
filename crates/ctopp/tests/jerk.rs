//! Jerk limits (formulation §8) against the independent third-order reference
//! `tools/peers/jerk_peer.py` (cvxpy SCP; `tests/fixtures/jerk_peer.json`), and the solution's
//! samples against every limit, checked here from the sampled values alone.

#![allow(clippy::needless_range_loop)]
use std::sync::Arc;

use ctopp::pipeline::{run, SolveOptions};
use ctopp::{
    Grid, JointRange, JointSplinePath, KinematicRobot, Limits, Objective, Problem, SolverSettings,
    SplineEnds,
};

fn peer() -> serde_json::Value {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/jerk_peer.json"
    ))
    .unwrap();
    serde_json::from_str(&text).unwrap()
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// The peer's problem: a kinematic robot on a natural spline, rest to rest.
fn peer_problem(points: usize) -> Problem {
    let p = peer();
    let problem = &p["problem"];
    let waypoints: Vec<Vec<f64>> = problem["waypoints"]
        .as_array()
        .unwrap()
        .iter()
        .map(floats)
        .collect();
    let knots = floats(&problem["knots"]);
    let path = JointSplinePath::through(&waypoints, Some(&knots), SplineEnds::Natural).unwrap();
    let mut limits = Limits::kinematic();
    limits.velocity = Some(JointRange::symmetric(&floats(&problem["velocity"])));
    limits.acceleration = Some(JointRange::symmetric(&floats(&problem["acceleration"])));
    limits.jerk = Some(floats(&problem["jerk"]));
    Problem {
        robot: Arc::new(KinematicRobot::new(3).unwrap()),
        path: Arc::new(path),
        limits,
        objective: Objective::time_only(),
        boundary: Default::default(),
        grid: Grid::uniform(points).unwrap(),
    }
}

/// On the peer's grid (151 points, plain mode) the program's optimum is the peer's to its
/// accuracy: the peer's accurate iterates end at 2.310888 and its inaccurate ones wander to
/// 2.30921; ctopp's iterates never increase and reach a relative change of 1e-7.
#[test]
fn matches_the_cvxpy_reference_on_its_grid() {
    let problem = peer_problem(151);
    let out = run(&problem, &SolveOptions::plain(SolverSettings::default())).unwrap();
    let report = out.solution.third_order().unwrap();
    let objectives = &report.objectives;
    for w in objectives.windows(2) {
        assert!(
            w[1] <= w[0] * (1.0 + 1e-9),
            "objective rose: {objectives:?}"
        );
    }
    assert!(report.converged, "{report:?}");
    let last = *objectives.last().unwrap();
    assert!(
        (2.3085..=2.3110).contains(&last),
        "program objective {last}"
    );
    let exact = out.solution.profile().duration().unwrap();
    let peer_exact = peer()["duration_exact"].as_f64().unwrap();
    assert!(
        (exact - peer_exact).abs() < 2e-3 * peer_exact,
        "{exact} vs {peer_exact}"
    );
    let second = report.second_order_duration;
    assert!((second - 1.883924073402506).abs() < 1e-3, "{second}");
    eprintln!(
        "iterations {} objective {last} exact {exact} {report:?}",
        report.iterations
    );
}

/// The default mode holds every limit on the 1 kHz samples (and the jerk of every sample is
/// recomputed here by central differences of the sampled accelerations).
#[test]
fn default_mode_holds_jerk_on_the_samples() {
    let problem = peer_problem(151);
    let out = run(&problem, &SolveOptions::default()).unwrap();
    let tr = &out.trajectory;
    let l = &problem.limits;
    let (v, a, j) = (
        l.velocity.as_ref().unwrap(),
        l.acceleration.as_ref().unwrap(),
        l.jerk.as_ref().unwrap(),
    );
    let tol = 1.0 + 1e-3;
    for k in 0..tr.len() {
        for i in 0..3 {
            assert!(tr.qd.at(k)[i].abs() <= v.max[i] * tol, "velocity at {k}");
            assert!(
                tr.qdd.at(k)[i].abs() <= a.max[i] * tol,
                "acceleration at {k}"
            );
            assert!(
                tr.qddd.at(k)[i].abs() <= j[i] * tol,
                "jerk at {k}: {}",
                tr.qddd.at(k)[i]
            );
        }
    }
    // the sampled acceleration is continuous: its differences are bounded by the jerk limit
    for k in 1..tr.len() {
        let dt = tr.t[k] - tr.t[k - 1];
        for i in 0..3 {
            let d = (tr.qdd.at(k)[i] - tr.qdd.at(k - 1)[i]) / dt;
            assert!(d.abs() <= j[i] * tol, "q̈ jumps at sample {k}: {d}");
        }
    }
    // starts and ends at rest with zero acceleration
    assert!(tr.sdd[0].abs() < 1e-12 && tr.sd[0] == 0.0);
    let last = tr.len() - 1;
    assert!(
        tr.sdd[last].abs() < 1e-9 && tr.sd[last].abs() < 1e-9,
        "{} {}",
        tr.sd[last],
        tr.sdd[last]
    );
    let report = out.solution.third_order().unwrap();
    let d = &report.differences;
    for r in d.velocity.iter().chain(&d.acceleration).chain(&d.jerk) {
        assert!(*r <= tol, "finite differences {d:?}");
    }
    eprintln!("{report:?}");
}

/// A Panda through waypoints under libfranka's joint limits and a torque-rate limit, on a coarse
/// grid in the default mode (the spline's knots are grid points): the SCP's objectives never
/// increase, the torque rate holds on the samples, and the sampled torque rate agrees with
/// central differences of the sampled torques (computed here) inside every interval.
#[test]
fn panda_torque_rate_iterates_never_increase_and_hold() {
    use ctopp::UrdfOptions;
    let options = UrdfOptions {
        base_link: Some("panda_link0".into()),
        tip_link: Some("panda_hand_tcp".into()),
        ..UrdfOptions::default()
    };
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/urdf/panda.urdf"
    );
    let robot = ctopp::UrdfRobot::from_file(urdf, &options).unwrap();
    let waypoints = vec![
        vec![0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
        vec![0.8, -0.3, 0.2, -1.9, 0.3, 1.9, 1.2],
        vec![1.4, 0.2, -0.2, -1.5, -0.3, 2.3, 0.4],
    ];
    let path = JointSplinePath::through(&waypoints, None, SplineEnds::Natural).unwrap();
    let mut limits = Limits::symmetric(&[87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]);
    limits.velocity = Some(JointRange::symmetric(&[
        2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61,
    ]));
    limits.acceleration = Some(JointRange::symmetric(&[
        15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0,
    ]));
    limits.torque_rate = Some(vec![300.0; 7]);
    let problem = Problem {
        robot: Arc::new(robot),
        path: Arc::new(path),
        limits,
        objective: Objective::time_only(),
        boundary: Default::default(),
        grid: Grid::uniform(201).unwrap(),
    };
    let out = run(&problem, &SolveOptions::default()).unwrap();
    let report = out.solution.third_order().unwrap();
    for w in report.objectives.windows(2) {
        assert!(w[1] <= w[0] * (1.0 + 1e-9), "{:?}", report.objectives);
    }
    assert!(out.solution.profile().duration().unwrap() > report.second_order_duration);
    let tr = &out.trajectory;
    let grid = out.solution.profile().s();
    let interval = |x: f64| grid.partition_point(|&p| p <= x);
    let mut worst: f64 = 0.0;
    for j in 1..tr.len() - 2 {
        // within one interval (the torque rate jumps at grid points with the path jerk)
        if interval(tr.s[j - 1]) != interval(tr.s[j + 1]) {
            continue;
        }
        let dt = tr.t[j + 1] - tr.t[j - 1];
        for i in 0..7 {
            let fd = (tr.tau.at(j + 1)[i] - tr.tau.at(j - 1)[i]) / dt;
            let scale = 1.0 + tr.tau_rate.at(j)[i].abs();
            let e = (fd - tr.tau_rate.at(j)[i]).abs() / scale;
            worst = worst.max(e);
        }
    }
    assert!(worst < 2e-2, "sampled τ̇ vs differences of τ: {worst}");
    let rates = &report.torque_rate_ratio;
    assert!(
        rates.iter().any(|r| *r > 0.99),
        "the torque rate binds: {rates:?}"
    );
    assert!(rates.iter().all(|r| *r <= 1.001), "{rates:?}");
}

/// A jerk limit on a path kind without `q'''` is refused by the solve, naming the kind.
#[test]
fn a_path_without_a_third_derivative_is_refused_by_the_solve() {
    struct Straight;
    impl ctopp::JointPath for Straight {
        fn dof(&self) -> usize {
            3
        }
        fn kind_name(&self) -> &'static str {
            "a straight test path"
        }
        fn eval(
            &self,
            s: f64,
            q: &mut [f64],
            dq: &mut [f64],
            ddq: &mut [f64],
        ) -> ctopp::Result<()> {
            for i in 0..3 {
                (q[i], dq[i], ddq[i]) = (s, 1.0, 0.0);
            }
            Ok(())
        }
    }
    let problem = Problem {
        path: Arc::new(Straight),
        ..peer_problem(51)
    };
    let e = run(&problem, &SolveOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("a straight test path") && e.contains("jerk"),
        "{e}"
    );
}
