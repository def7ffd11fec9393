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
