//! Sequential convex programming for limits with `√b` terms: the fixed point against an
//! independent SCP (cvxpy + Clarabel + Pinocchio, `tools/peers/scp_peer.py`), monotone decrease,
//! feasibility of every iterate under the true (nonlinear) limits evaluated by inverse
//! dynamics, and damping → 0 giving back the frictionless optimum.

mod common;

use std::path::PathBuf;
use std::sync::Arc;

use ctopp::strategy::scp::{self, ScpOutcome, ScpSettings, UR5_WAYPOINTS};
use ctopp::{
    Boundary, Grid, JointSplinePath, Limits, Objective, Problem, Profile, Robot, SolveOptions,
    SolverChoice, SolverSettings, SplineEnds, UrdfOptions, UrdfRobot,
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
fn run_scp(problem: &Problem, solver: SolverChoice) -> ScpOutcome {
    let discrete = ctopp::DiscreteProblem::from_problem(problem).unwrap();
    scp::solve_scp(
        &discrete,
        settings(solver).solver().as_ref(),
        &ScpSettings::default(),
    )
    .unwrap()
}

/// Joint state `(q, q̇, q̈)` at interval `k`'s midpoint: `q̇ = q'√b̂`, `q̈ = q'a + q''b̂`.
fn midpoint_state(
    problem: &Problem,
    profile: &Profile,
    k: usize,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = problem.robot.dof();
    let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let s_mid = 0.5 * (profile.s()[k] + profile.s()[k + 1]);
    problem.path.eval(s_mid, &mut q, &mut dq, &mut ddq).unwrap();
    let (b, a) = (profile.b_mid(k), profile.a()[k]);
    let qd = dq.iter().map(|d| d * b.sqrt()).collect();
    let qdd = dq.iter().zip(&ddq).map(|(d, dd)| d * a + dd * b).collect();
    (q, qd, qdd)
}

/// Largest relative excess of the true limits on `profile`, from inverse dynamics at the
/// midpoints (`q̇ = q'√b̂`, `q̈ = q'a + q''b̂`), independent of the rows the SCP builds.
fn true_excess(problem: &Problem, profile: &Profile) -> f64 {
    let n = problem.robot.dof();
    let mut tau = vec![0.0; n];
    let limits = &problem.limits;
    let mut worst = f64::NEG_INFINITY;
    for k in 0..profile.intervals() {
        let (q, qd, qdd) = midpoint_state(problem, profile, k);
        problem.robot.inverse_dynamics(&q, &qd, &qdd, &mut tau);
        for i in 0..n {
            worst = worst.max(tau[i].abs() / limits.torque_max[i] - 1.0);
            if let Some(line) = &limits.torque_speed {
                let bound = line.stall[i] * (1.0 - qd[i].abs() / line.no_load_speed[i]);
                worst = worst.max((tau[i].abs() - bound) / line.stall[i]);
            }
            if let Some(power) = &limits.power {
                worst = worst.max((tau[i] * qd[i]).abs() / power[i] - 1.0);
            }
        }
    }
    worst
}

fn check_iterates(problem: &Problem, out: &ScpOutcome) {
    let durations: Vec<f64> = out.iterates.iter().map(|p| p.duration().unwrap()).collect();
    assert_eq!(durations, out.scp.durations);
    for w in durations.windows(2) {
        assert!(w[1] <= w[0], "duration rose: {durations:?}");
    }
    // feasible within the subproblem solver's tolerance (reachability relaxes its rows by
    // 1e-10 relative; Clarabel's feasibility tolerance is 1e-8 on the scaled problem)
    for (j, p) in out.iterates.iter().enumerate() {
        let excess = true_excess(problem, p);
        assert!(
            excess < 1e-6,
            "iterate {j} exceeds a true limit by {excess:e}"
        );
    }
    assert!(out.scp.converged, "{:?}", out.scp);
    assert!(out.scp.final_change.abs() <= 1e-7);
    assert!(out.scp.max_violation < 1e-6, "{}", out.scp.max_violation);
}

fn last_duration(out: &ScpOutcome) -> f64 {
    out.scp.durations[out.scp.iterations - 1]
}

#[test]
fn damped_ur5_matches_the_peer_scp_and_every_iterate_is_feasible() {
    let peer = peer_case("ur5_damping");
    let problem = ur5_problem(ur5("ur5_damping.urdf"), 1001);
    let out = run_scp(&problem, SolverChoice::Reachability);
    check_iterates(&problem, &out);
    let (t, t_peer) = (last_duration(&out), peer["best_duration"].as_f64().unwrap());
    println!(
        "ur5 damping: {} iterations {:?}, peer {t_peer}",
        out.scp.iterations, out.scp.durations
    );
    assert!(out.scp.iterations <= 8);
    assert!((t - t_peer).abs() / t_peer < 1e-5, "{t} vs peer {t_peer}");
    // the public solve runs the same SCP, then solves its last subproblem once more
    let options = SolveOptions::plain(settings(SolverChoice::Reachability));
    let solution = ctopp::solve(&problem, &options).unwrap();
    assert!((solution.terms().duration - t).abs() < 1e-6 * t);
    assert_eq!(solution.scp().unwrap().iterations, out.scp.iterations);
    assert!(true_excess(&problem, solution.profile()) < 1e-7);
}

#[test]
fn torque_speed_and_power_match_the_peer_scp_within_the_certificate() {
    let peer = peer_case("ur5_damping_torque_speed_power");
    let mut problem = ur5_problem(ur5("ur5_damping.urdf"), 1001);
    problem.limits = problem
        .limits
        .with_torque_speed(
            &floats(&peer["torque_speed"]["stall"]),
            &floats(&peer["torque_speed"]["no_load_speed"]),
        )
        .with_power(&floats(&peer["power"]));
    let out = run_scp(&problem, SolverChoice::Auto);
    check_iterates(&problem, &out);
    let t = last_duration(&out);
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
    let t_peer = peer["best_duration"].as_f64().unwrap();
    for solver in [SolverChoice::Reachability, SolverChoice::Socp] {
        let out = run_scp(&problem, solver);
        check_iterates(&problem, &out);
        let t = last_duration(&out);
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
    let options = SolveOptions::plain(settings(SolverChoice::Reachability));
    let frictionless = ctopp::solve(&ctopp::demo_problem(501).unwrap(), &options).unwrap();
    let t0 = frictionless.terms().duration;
    let mut previous_gap = f64::INFINITY;
    for scale in [1e-1, 1e-3, 1e-6] {
        let problem =
            damped_scara_problem([0.4 * scale, 0.2 * scale, 0.01 * scale, 5.0 * scale], 501);
        let damped = ctopp::solve(&problem, &options).unwrap();
        let gap = damped.terms().duration - t0;
        println!("damping × {scale}: T − T₀ = {gap:e}");
        // friction on this path costs time, and less the smaller it is
        assert!(
            gap >= -1e-9 && gap < previous_gap,
            "{gap} after {previous_gap}"
        );
        previous_gap = gap;
    }
    assert!(previous_gap / t0 < 1e-6);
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
    let path = JointSplinePath::through(&waypoints, None, SplineEnds::Natural).unwrap();
    let problem = Problem {
        robot: Arc::new(robot),
        path: Arc::new(path),
        limits: Limits::symmetric(&effort).with_velocity(&velocity),
        objective: Objective::time_only(),
        boundary: Boundary::default(),
        grid: Grid::uniform(401).unwrap(),
    };
    let out = run_scp(&problem, SolverChoice::Reachability);
    check_iterates(&problem, &out);
    // and the default solve (guaranteed limits) keeps the sampled torques within 0.1 %
    let solution = ctopp::solve(&problem, &SolveOptions::default()).unwrap();
    common::assert_limits_held(&solution, &solution.trajectory(1000.0).unwrap(), "panda");
}

/// Largest `value/limit` over `trajectory`'s samples of every limit of `problem`, from the
/// exact model rebuilt here: the path at each sample's `s`, the rigid-body torque of the
/// undamped UR5 (`ur5.urdf`, same links) plus `D q̇` added by hand.
fn sampled_ratio(problem: &Problem, trajectory: &ctopp::Trajectory) -> f64 {
    let rigid = ur5("ur5.urdf");
    let n = rigid.dof();
    let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut qd, mut qdd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let limits = &problem.limits;
    let velocity = limits.velocity.as_ref().unwrap();
    let mut worst = 0.0f64;
    for j in 0..trajectory.len() {
        let (sd, sdd) = (trajectory.sd[j], trajectory.sdd[j]);
        problem
            .path
            .eval(trajectory.s[j], &mut q, &mut dq, &mut ddq)
            .unwrap();
        for i in 0..n {
            qd[i] = dq[i] * sd;
            qdd[i] = dq[i] * sdd + ddq[i] * sd * sd;
        }
        rigid.inverse_dynamics(&q, &qd, &qdd, &mut tau);
        for i in 0..n {
            let tau = tau[i] + UR5_DAMPING[i] * qd[i];
            worst = worst
                .max(tau.abs() / limits.torque_max[i])
                .max(qd[i].abs() / velocity.max[i]);
            if let Some(line) = &limits.torque_speed {
                let slope = line.stall[i] / line.no_load_speed[i];
                worst = worst.max((tau.abs() + slope * qd[i].abs()) / line.stall[i]);
            }
            if let Some(power) = &limits.power {
                worst = worst.max((tau * qd[i]).abs() / power[i]);
            }
        }
    }
    worst
}

const UR5_DAMPING: [f64; 6] = [40.0, 40.0, 40.0, 8.0, 8.0, 8.0];

/// The peer case's torque–speed line and power limits.
fn actuator_limits() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let peer = peer_case("ur5_damping_torque_speed_power");
    (
        floats(&peer["torque_speed"]["stall"]),
        floats(&peer["torque_speed"]["no_load_speed"]),
        floats(&peer["power"]),
    )
}

/// The default (refine-first) mode on `problem` at 1001 points, its guarantee checking the
/// samples at each of `rates` (Hz), against the plain SCP on a grid 4× finer (the converged
/// optimum to about 1e-5): limits held on the samples at 1 kHz and 4 kHz from the exact model,
/// no row tightened, duration within 0.05 %.
fn check_default_mode(name: &str, problem: Problem, rates: &[f64]) {
    let fine = Problem {
        grid: Grid::uniform(4001).unwrap(),
        ..problem.clone()
    };
    let plain = SolveOptions::plain(settings(SolverChoice::Reachability));
    let converged = ctopp::solve(&fine, &plain).unwrap().terms().duration;
    for &rate in rates {
        let options = SolveOptions {
            rate_hz: rate,
            ..SolveOptions::default()
        };
        let solution = ctopp::solve(&problem, &options).unwrap();
        let report = solution.guarantee().unwrap();
        let scp = solution.scp().unwrap();
        let t = solution.terms().duration;
        let ratios =
            [1000.0, 4000.0].map(|hz| sampled_ratio(&problem, &solution.trajectory(hz).unwrap()));
        let excess = (t - converged) / converged;
        println!(
            "{name}, checked at {rate} Hz: {t:.6} s vs {converged:.6} s on 4001 points ({:+.3} %), {} rounds, {} points, worst sampled ratio at 1 kHz {:.5}, at 4 kHz {:.5}, scp {:?}",
            100.0 * excess,
            report.rounds,
            report.grid_points,
            ratios[0],
            ratios[1],
            scp.durations
        );
        assert!(!report.tightened, "{report:?}");
        common::assert_limits_held(&solution, &solution.trajectory(rate).unwrap(), name);
        for ratio in ratios {
            assert!(ratio <= 1.001, "{name}: sampled ratio {ratio}");
        }
        assert!(excess.abs() <= 5e-4, "{name}: {t} vs {converged}");
        assert!(scp.converged, "{scp:?}");
        assert!(scp.durations.windows(2).all(|w| w[1] <= w[0]), "{scp:?}");
    }
}

#[test]
fn default_mode_with_damping_holds_the_limits_near_the_converged_optimum() {
    check_default_mode(
        "ur5 damping",
        ur5_problem(ur5("ur5_damping.urdf"), 1001),
        &[1000.0, 4000.0],
    );
}

#[test]
fn default_mode_with_a_torque_speed_line_holds_it_near_the_converged_optimum() {
    let (stall, no_load, _) = actuator_limits();
    let mut problem = ur5_problem(ur5("ur5_damping.urdf"), 1001);
    problem.limits = problem.limits.with_torque_speed(&stall, &no_load);
    check_default_mode("ur5 torque-speed", problem, &[1000.0]);
}

#[test]
fn default_mode_with_a_power_limit_holds_it_near_the_converged_optimum() {
    let (_, _, power) = actuator_limits();
    let mut problem = ur5_problem(ur5("ur5_damping.urdf"), 1001);
    problem.limits = problem.limits.with_power(&power);
    check_default_mode("ur5 power", problem, &[1000.0]);
}

#[test]
fn end_point_rows_with_sqrt_terms_are_exact_at_the_reference_and_conservative() {
    use ctopp::discrete::problem::ExtraRows;
    use ctopp::strategy::refine::{End, ExactRowSource, GridCoefficients, Motion};
    use rand::{RngExt, SeedableRng};
    let (stall, no_load, power) = actuator_limits();
    let mut problem = ur5_problem(ur5("ur5_damping.urdf"), 41);
    problem.limits = problem
        .limits
        .with_torque_speed(&stall, &no_load)
        .with_power(&power);
    // the reference: the converged SCP on this grid, so that limits bind near it
    let out = run_scp(&problem, SolverChoice::Reachability);
    let ref_profile = out.profile;
    let reference = ref_profile.b().to_vec();
    let discrete = ctopp::DiscreteProblem::from_problem(&problem).unwrap();
    let samples = Arc::new(discrete.samples().clone());
    let coefficients = GridCoefficients::evaluate(problem.robot.as_ref(), &samples, None);
    let set = discrete.limits().clone();
    let sqrt_sources: Vec<usize> = (0..set.len())
        .filter(|&j| set.get(j).needs_reference())
        .collect();
    assert_eq!(sqrt_sources.len(), 3, "viscous torque, torque–speed, power");
    let n = samples.s.len();
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    let mut motion = Motion::new(6);
    let (mut exact_checks, mut boundary_checks) = (0, 0);
    let mut closest = 0.0f64;
    for p in [0, 1, 9, 17, 30, n - 2, n - 1] {
        for end in [End::Start, End::Finish] {
            let k = match end {
                End::Start if p + 1 < n => p,
                End::Finish if p > 0 => p - 1,
                _ => continue,
            };
            let shift = if end == End::Start { -1.0 } else { 1.0 } * samples.ds()[k];
            for &source in &sqrt_sources {
                let c = set.get(source);
                for i in 0..6 {
                    let rows = ExactRowSource {
                        samples: samples.clone(),
                        coefficients: Arc::new(coefficients.clone()),
                        set: set.clone(),
                        points: vec![((samples.s[p].to_bits(), end), vec![(source, i)])],
                        allowance: 0.0,
                        pinned: (0.0, 0.0),
                    }
                    .rows(Some(&reference));
                    let mut exact = |a: f64, b_p: f64| {
                        coefficients.motion(&samples, (p, end == End::Finish), a, b_p, &mut motion);
                        let mut values = vec![0.0; c.components()];
                        c.values(&motion.state(&samples, p, a, b_p), &mut values);
                        // each side's own value: a torque–speed side is `τ ± (S/ω)|q̇|`
                        let speed = stall[i] / no_load[i] * motion.qd[i].abs();
                        let sides = match c.kind() {
                            ctopp::LimitKind::TorqueSpeed => {
                                [motion.tau[i] - speed, motion.tau[i] + speed]
                            }
                            _ => [values[i]; 2],
                        };
                        (c.ratio(values[i], i), sides)
                    };
                    // at the reference the rows' values (with their offsets) meet the exact ones
                    // (the tangent, or the two chords meeting there)
                    let (a0, b0) = (ref_profile.a()[k], ref_profile.b_mid(k));
                    let (_, sides) = exact(a0, reference[p]);
                    for (lo_side, v0) in [(true, sides[0]), (false, sides[1])] {
                        let values = rows
                            .iter()
                            .filter(|(_, r)| r.lo.is_finite() == lo_side)
                            .map(|(_, r)| r.value(a0, b0) + r.offset);
                        let tight = if lo_side {
                            values.fold(f64::INFINITY, f64::min)
                        } else {
                            values.fold(f64::NEG_INFINITY, f64::max)
                        };
                        if tight.is_finite() {
                            assert!(
                                (tight - v0).abs() <= 1e-9 * (1.0 + v0.abs()),
                                "{:?} joint {i} at point {p} {end:?}: rows give {tight}, exact {v0}",
                                c.kind()
                            );
                            exact_checks += 1;
                        }
                    }
                    // on the rows' boundary, along rays near the reference's (a, b_p) and
                    // random ones, the exact value is within its limit
                    let holds = |a: f64, b_p: f64| {
                        let b_hat = b_p - shift * a;
                        rows.iter()
                            .all(|(_, r)| r.lo <= r.value(a, b_hat) && r.value(a, b_hat) <= r.hi)
                    };
                    for trial in 0..60 {
                        let (da, db) = if trial < 30 {
                            let f = |rng: &mut rand::rngs::StdRng| rng.random_range(0.8..1.2);
                            (a0 * f(&mut rng), reference[p] * f(&mut rng))
                        } else {
                            (rng.random_range(-3.0..3.0), rng.random_range(0.0..2.0))
                        };
                        let db = if p == 0 || p == n - 1 { 0.0 } else { db };
                        if !holds(0.0, 0.0) || holds(1e3 * da, 1e3 * db) {
                            continue;
                        }
                        let (mut lo, mut hi) = (0.0, 1e3);
                        for _ in 0..80 {
                            let t = 0.5 * (lo + hi);
                            if holds(t * da, t * db) {
                                lo = t;
                            } else {
                                hi = t;
                            }
                        }
                        let (ratio, _) = exact(lo * da, lo * db);
                        assert!(
                            ratio <= 1.0 + 1e-9,
                            "{:?} joint {i} at point {p} {end:?}: rows hold at a = {}, b = {}, ratio {ratio}",
                            c.kind(),
                            lo * da,
                            lo * db
                        );
                        boundary_checks += 1;
                        closest = closest.max(ratio);
                    }
                }
            }
        }
    }
    println!(
        "{exact_checks} exact sides, {boundary_checks} boundary points, largest ratio {closest}"
    );
    assert!(exact_checks > 100 && boundary_checks > 1000);
    // the rows are tight near the reference: a boundary point there reaches the limit
    assert!(closest > 0.999, "{closest}");
}

/// `T + γ₁ Σ Δt_k Σᵢ (τ_ik/τ̄ᵢ)²` of `profile`, the midpoint torques rebuilt here from the
/// undamped UR5's inverse dynamics plus `D q̇` by hand (τ̄ = the effort limits).
fn energy_objective_by_hand(problem: &Problem, profile: &Profile, gamma: f64) -> f64 {
    let rigid = ur5("ur5.urdf");
    let n = rigid.dof();
    let mut tau = vec![0.0; n];
    let dt = profile.interval_times().unwrap();
    let mut total = 0.0;
    for (k, dt) in dt.iter().enumerate() {
        let (q, qd, qdd) = midpoint_state(problem, profile, k);
        rigid.inverse_dynamics(&q, &qd, &qdd, &mut tau);
        let load: f64 = (0..n)
            .map(|i| ((tau[i] + UR5_DAMPING[i] * qd[i]) / problem.limits.torque_max[i]).powi(2))
            .sum();
        total += dt * (1.0 + gamma * load);
    }
    total
}

#[test]
fn energy_weight_with_damping_matches_the_peer_scp_and_counts_the_friction_torque() {
    let peer = peer_case("ur5_damping_energy");
    let gamma = peer["energy"].as_f64().unwrap();
    let points = peer["grid_points"].as_u64().unwrap() as usize;
    let mut problem = ur5_problem(ur5("ur5_damping.urdf"), points);
    problem.objective = Objective {
        energy: gamma,
        ..Objective::time_only()
    };
    let out = run_scp(&problem, SolverChoice::Auto);
    let objectives = &out.scp.objectives;
    println!(
        "ur5 damping, energy {gamma}: objectives {objectives:?}, durations {:?}, {} ({}), peer {}",
        out.scp.durations, out.scp.stop, out.report.solver, peer["best_objective"]
    );
    assert!(out.scp.converged, "{:?}", out.scp);
    assert!(
        objectives.windows(2).all(|w| w[1] <= w[0]),
        "{objectives:?}"
    );
    for (j, p) in out.iterates.iter().enumerate() {
        let excess = true_excess(&problem, p);
        assert!(
            excess < 1e-6,
            "iterate {j} exceeds a true limit by {excess:e}"
        );
    }
    // the objective counts the friction torque: the same figure by hand
    let j = *objectives.last().unwrap();
    let by_hand = energy_objective_by_hand(&problem, &out.profile, gamma);
    assert!((j - by_hand).abs() < 1e-9 * j, "{j} vs by hand {by_hand}");
    // the fixed point is the peer's (cvxpy + Clarabel + Pinocchio)
    let j_peer = peer["best_objective"].as_f64().unwrap();
    assert!((j - j_peer).abs() < 1e-6 * j_peer, "{j} vs peer {j_peer}");
    // and it beats the time-optimal profile on this objective
    let fastest = run_scp(
        &Problem {
            objective: Objective::time_only(),
            ..problem.clone()
        },
        SolverChoice::Reachability,
    );
    let j_fastest = energy_objective_by_hand(&problem, &fastest.profile, gamma);
    assert!(j < j_fastest - 1e-5, "{j} vs time-optimal {j_fastest}");
}

#[test]
fn default_mode_with_damping_and_energy_or_variation_weights_holds_the_limits() {
    for (energy, torque_variation) in [(0.05, 0.0), (0.0, 0.01)] {
        let mut problem = ur5_problem(ur5("ur5_damping.urdf"), 201);
        problem.objective = Objective {
            energy,
            torque_variation,
            ..Objective::time_only()
        };
        let solution = ctopp::solve(&problem, &SolveOptions::default()).unwrap();
        let report = solution.guarantee().unwrap();
        let scp = solution.scp().unwrap();
        let ratio = sampled_ratio(&problem, &solution.trajectory(1000.0).unwrap());
        println!(
            "energy {energy}, variation {torque_variation}: {:?}, {} rounds, {} points, tightened {}, worst sampled ratio {ratio:.5}, scp {} ({})",
            solution.terms(), report.rounds, report.grid_points, report.tightened, scp.iterations, scp.stop
        );
        common::assert_limits_held(&solution, &solution.trajectory(1000.0).unwrap(), "ur5");
        assert!(ratio <= 1.001, "sampled ratio {ratio}");
        assert!(ratio > 0.999, "the limits bind: {ratio}");
        assert!(scp.objectives.windows(2).all(|w| w[1] <= w[0]), "{scp:?}");
        if energy > 0.0 {
            // holding the limits between the grid points costs little of the objective
            // (against the plain solution on a 4× finer grid; the discrete torque variation
            // is itself too grid-dependent for such a comparison)
            let fine = Problem {
                grid: Grid::uniform(801).unwrap(),
                ..problem.clone()
            };
            let plain =
                ctopp::solve(&fine, &SolveOptions::plain(SolverSettings::default())).unwrap();
            let (j, j_plain) = (solution.terms().total, plain.terms().total);
            println!("  plain on 801 points: {:?}", plain.terms());
            assert!(
                (j - j_plain).abs() / j_plain < 2e-3,
                "{j} vs plain {j_plain}"
            );
        }
    }
}
