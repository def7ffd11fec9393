//! Sequential convex programming for limits with `√b` terms: the fixed point against an
//! independent SCP (cvxpy + Clarabel + Pinocchio, `tools/peers/scp_peer.py`), monotone decrease,
//! feasibility of every iterate under the true (nonlinear) limits evaluated by inverse
//! dynamics, and damping → 0 giving back the frictionless optimum.

use std::path::PathBuf;
use std::sync::Arc;

use ctopp::scp::{self, ScpOutcome, ScpSettings, SpeedDependentLimits, UR5_WAYPOINTS};
use ctopp::{
    Boundary, Constraints, Grid, JointSplinePath, Limits, Objective, PathSamples, Problem, Profile,
    Robot, SolverChoice, SolverSettings, SplineEnds, UrdfOptions, UrdfRobot,
};
use serde_json::Value;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn peer_case(name: &str) -> Value {
    let text =
        std::fs::read_to_string(repo().join("crates/ctopp/tests/fixtures/scp_peer.json")).unwrap();
    let fx: Value = serde_json::from_str(&text).unwrap();
    fx["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap()
        .clone()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn ur5(file: &str) -> UrdfRobot {
    let options = UrdfOptions {
        base_link: Some("world".into()),
        tip_link: Some("tool0".into()),
        ..UrdfOptions::default()
    };
    UrdfRobot::from_file(repo().join("examples/urdf").join(file), &options).unwrap()
}

/// The UR5 waypoint spline (natural ends) under the URDF's effort and velocity limits.
fn ur5_problem(robot: UrdfRobot, points: usize) -> Problem {
    let effort: Vec<f64> = robot.joints().iter().map(|j| j.effort.unwrap()).collect();
    let velocity: Vec<f64> = robot.joints().iter().map(|j| j.velocity.unwrap()).collect();
    let waypoints: Vec<Vec<f64>> = UR5_WAYPOINTS.iter().map(|w| w.to_vec()).collect();
    let path = JointSplinePath::through(&waypoints, None, SplineEnds::Natural).unwrap();
    Problem {
        robot: Arc::new(robot),
        path: Arc::new(path),
        limits: Limits::symmetric(&effort).with_velocity(&velocity),
        objective: Objective::time_only(),
        boundary: Boundary::default(),
        grid: Grid::uniform(points).unwrap(),
    }
}

fn damped_scara_problem(viscous: [f64; 4], points: usize) -> Problem {
    let scara = ctopp::Scara::new(ctopp::ScaraParams {
        viscous,
        ..ctopp::ScaraParams::default()
    })
    .unwrap();
    let mut problem = ctopp::demo_problem(points).unwrap();
    let robot: Arc<dyn Robot> = Arc::new(scara);
    let tool = ctopp::EllipticArc::ellipse([0.0, 0.3, 0.2], [0.35, 0.0, 0.0], [0.0, 0.0, 0.1], 0.0)
        .unwrap();
    problem.path = Arc::new(ctopp::IkPath::new(robot.clone(), Arc::new(tool)).unwrap());
    problem.robot = robot;
    problem
}

fn settings(solver: SolverChoice) -> SolverSettings {
    SolverSettings {
        solver,
        ..SolverSettings::default()
    }
}

/// Runs the SCP directly, keeping every iterate.
fn run_scp(
    problem: &Problem,
    extra: &SpeedDependentLimits,
    solver: SolverChoice,
) -> (PathSamples, ScpOutcome) {
    let samples =
        PathSamples::evaluate(problem.robot.as_ref(), problem.path.as_ref(), &problem.grid)
            .unwrap();
    let plain = Constraints::build(&samples, &problem.limits, &problem.boundary).unwrap();
    let rows = scp::sqrt_rows(&samples, &problem.limits, extra);
    let outcome = scp::solve_scp(
        &samples,
        &plain,
        &rows,
        &problem.objective,
        &problem.limits,
        &settings(solver),
        &ScpSettings::default(),
    )
    .unwrap();
    (samples, outcome)
}

/// Largest relative excess of the true limits on `profile`, from inverse dynamics at the
/// midpoints (`q̇ = q'√b̂`, `q̈ = q'a + q''b̂`), independent of the rows the SCP builds.
fn true_excess(
    problem: &Problem,
    samples: &PathSamples,
    profile: &Profile,
    extra: &SpeedDependentLimits,
) -> f64 {
    let n = samples.dof;
    let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut qd, mut qdd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut worst = f64::NEG_INFINITY;
    for k in 0..samples.intervals() {
        problem
            .path
            .eval(samples.s_mid[k], &mut q, &mut dq, &mut ddq)
            .unwrap();
        let b = 0.5 * (profile.b[k] + profile.b[k + 1]);
        let a = profile.a[k];
        for i in 0..n {
            qd[i] = dq[i] * b.sqrt();
            qdd[i] = dq[i] * a + ddq[i] * b;
        }
        problem.robot.inverse_dynamics(&q, &qd, &qdd, &mut tau);
        for i in 0..n {
            let limit = problem.limits.torque_max[i];
            worst = worst.max(tau[i].abs() / limit - 1.0);
            if let Some((stall, no_load)) = &extra.torque_speed {
                let bound = stall[i] * (1.0 - qd[i].abs() / no_load[i]);
                worst = worst.max((tau[i].abs() - bound) / stall[i]);
            }
            if let Some(power) = &extra.power {
                worst = worst.max((tau[i] * qd[i]).abs() / power[i] - 1.0);
            }
        }
    }
    worst
}

fn check_iterates(
    problem: &Problem,
    samples: &PathSamples,
    out: &ScpOutcome,
    extra: &SpeedDependentLimits,
) {
    let durations: Vec<f64> = out.iterates.iter().map(|p| p.duration().unwrap()).collect();
    assert_eq!(durations, out.scp.durations);
    for w in durations.windows(2) {
        assert!(w[1] <= w[0], "duration rose: {durations:?}");
    }
    for (j, p) in out.iterates.iter().enumerate() {
        let excess = true_excess(problem, samples, p, extra);
        assert!(
            excess < 1e-7,
            "iterate {j} exceeds a true limit by {excess:e}"
        );
    }
    assert!(out.scp.converged, "{:?}", out.scp);
    assert!(out.scp.final_change <= 1e-7);
}

#[test]
fn damped_ur5_matches_the_peer_scp_and_every_iterate_is_feasible() {
    let peer = peer_case("ur5_damping");
    let problem = ur5_problem(ur5("ur5_damping.urdf"), 1001);
    let extra = SpeedDependentLimits::default();
    let (samples, out) = run_scp(&problem, &extra, SolverChoice::Reachability);
    check_iterates(&problem, &samples, &out, &extra);
    let (t, t_peer) = (
        out.scp.durations[out.scp.iterations - 1],
        peer["best_duration"].as_f64().unwrap(),
    );
    println!(
        "ur5 damping: {} iterations {:?}, peer {t_peer}",
        out.scp.iterations, out.scp.durations
    );
    assert!(out.scp.iterations <= 8);
    assert!((t - t_peer).abs() / t_peer < 1e-5, "{t} vs peer {t_peer}");
    // through the public solve: the same SCP, and its sampled torques include D q̇
    let solution = ctopp::solve(&problem, &settings(SolverChoice::Reachability)).unwrap();
    assert!((solution.terms.duration - t).abs() < 1e-12);
    assert_eq!(
        solution.scp.as_ref().unwrap().iterations,
        out.scp.iterations
    );
}

#[test]
fn torque_speed_and_power_match_the_peer_scp_within_the_certificate() {
    let peer = peer_case("ur5_damping_torque_speed_power");
    let problem = ur5_problem(ur5("ur5_damping.urdf"), 1001);
    let extra = SpeedDependentLimits {
        torque_speed: Some((
            floats(&peer["torque_speed"]["stall"]),
            floats(&peer["torque_speed"]["no_load_speed"]),
        )),
        power: Some(floats(&peer["power"])),
    };
    let (samples, out) = run_scp(&problem, &extra, SolverChoice::Auto);
    check_iterates(&problem, &samples, &out, &extra);
    let t = out.scp.durations[out.scp.iterations - 1];
    let t_peer = peer["best_duration"].as_f64().unwrap();
    let gap = out.report.certificate.unwrap().relative_gap;
    println!(
        "ur5 torque-speed + power: {:?} ({}, gap {gap:.1e}), peer {t_peer}",
        out.scp.durations, out.report.solver
    );
    // the greedy reachability profile is within its certified gap of the subproblem's optimum
    let excess = (t - t_peer) / t_peer;
    assert!(
        excess > -1e-6 && excess <= gap + 1e-6,
        "{t} vs peer {t_peer}"
    );
    assert!(excess < 1e-3);
}

#[test]
fn damped_scara_matches_the_peer_scp_with_both_solvers() {
    let peer = peer_case("scara_damping");
    let viscous: Vec<f64> = floats(&peer["viscous"]);
    let problem = damped_scara_problem(viscous.clone().try_into().unwrap(), 1001);
    let extra = SpeedDependentLimits::default();
    let t_peer = peer["best_duration"].as_f64().unwrap();
    for solver in [SolverChoice::Reachability, SolverChoice::Socp] {
        let (samples, out) = run_scp(&problem, &extra, solver);
        check_iterates(&problem, &samples, &out, &extra);
        let t = out.scp.durations[out.scp.iterations - 1];
        println!(
            "scara damping {solver:?}: {:?}, peer {t_peer}",
            out.scp.durations
        );
        assert!(
            (t - t_peer).abs() / t_peer < 1e-5,
            "{solver:?}: {t} vs peer {t_peer}"
        );
    }
}

#[test]
fn vanishing_damping_recovers_the_frictionless_optimum() {
    let frictionless = ctopp::solve(
        &ctopp::demo_problem(501).unwrap(),
        &settings(SolverChoice::Reachability),
    )
    .unwrap();
    let mut previous_gap = f64::INFINITY;
    for scale in [1e-1, 1e-3, 1e-6] {
        let problem =
            damped_scara_problem([0.4 * scale, 0.2 * scale, 0.01 * scale, 5.0 * scale], 501);
        let damped = ctopp::solve(&problem, &settings(SolverChoice::Reachability)).unwrap();
        let gap = damped.terms.duration - frictionless.terms.duration;
        println!("damping × {scale}: T − T₀ = {gap:e}");
        // friction on this path costs time, and less the smaller it is
        assert!(
            gap >= -1e-9 && gap < previous_gap,
            "{gap} after {previous_gap}"
        );
        previous_gap = gap;
    }
    assert!(previous_gap / frictionless.terms.duration < 1e-6);
}

#[test]
fn vendor_style_panda_with_damping_solves_within_its_limits() {
    let options = UrdfOptions {
        base_link: Some("panda_link0".into()),
        tip_link: Some("panda_hand_tcp".into()),
        ..UrdfOptions::default()
    };
    let robot = UrdfRobot::from_file(
        repo().join("crates/ctopp/tests/fixtures/panda_damping.urdf"),
        &options,
    )
    .unwrap();
    let effort: Vec<f64> = robot.joints().iter().map(|j| j.effort.unwrap()).collect();
    let velocity: Vec<f64> = robot.joints().iter().map(|j| j.velocity.unwrap()).collect();
    let waypoints = vec![
        vec![0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
        vec![0.8, -0.3, 0.2, -1.9, 0.3, 1.9, 1.2],
        vec![1.4, 0.2, -0.2, -1.5, -0.3, 2.3, 0.4],
    ];
    let path = JointSplinePath::through(&waypoints, None, SplineEnds::Clamped).unwrap();
    let problem = Problem {
        robot: Arc::new(robot),
        path: Arc::new(path),
        limits: Limits::symmetric(&effort).with_velocity(&velocity),
        objective: Objective::time_only(),
        boundary: Boundary::default(),
        grid: Grid::uniform(401).unwrap(),
    };
    let extra = SpeedDependentLimits::default();
    let (samples, out) = run_scp(&problem, &extra, SolverChoice::Reachability);
    check_iterates(&problem, &samples, &out, &extra);
}
