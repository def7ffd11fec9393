//! Limits that hold between the output samples (formulation §5.1–5.2): default-mode solutions
//! of random problems (the analytic SCARA and the example URDFs, random joint splines, random
//! and asymmetric limits, both solvers) sampled at 20× the output rate keep every limit within
//! the tolerance, and so do the backward differences of their output samples' positions
//! (computed here from the positions alone, and compared with the report's). Before the interval
//! bound, seed 21 gave a torque of 1.0014 × its limit at 20 kHz (case 11, both solvers).

use std::path::PathBuf;
use std::sync::Arc;

use ctopp::outcome::finite_differences::difference_ratios;
use ctopp::pipeline::run;
use ctopp::{
    Boundary, Error, Grid, JointRange, JointSplinePath, LimitGuarantee, Limits, Objective, Problem,
    Robot, Scara, ScaraParams, SolveOptions, SolverChoice, SolverSettings, SplineEnds, UrdfOptions,
    UrdfRobot,
};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// The output rate the mode holds the limits at, and the dense rate they are checked at here.
const RATE: f64 = 1000.0;
const DENSE: f64 = 20.0 * RATE;
const TOLERANCE: f64 = 1e-3;

fn urdf(name: &str, tip: &str) -> Arc<dyn Robot> {
    let file =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../examples/urdf/{name}.urdf"));
    let options = UrdfOptions {
        base_link: Some("world".into()),
        tip_link: Some(tip.into()),
        ..UrdfOptions::default()
    };
    Arc::new(UrdfRobot::from_file(file, &options).unwrap())
}

/// A robot of the examples, or an analytic SCARA with random lengths and masses.
fn robot(rng: &mut StdRng) -> Arc<dyn Robot> {
    match rng.random_range(0..5) {
        0 => urdf("ur5", "tool0"),
        1 => urdf("ur5_damping", "tool0"),
        2 => urdf("panda", "panda_hand_tcp"),
        3 => urdf("scara", "tool0"),
        _ => {
            let l1 = rng.random_range(0.2..0.4);
            let lengths = [l1, l1 * rng.random_range(0.3..0.9)];
            let masses = [
                rng.random_range(1.0..3.0),
                rng.random_range(0.5..2.0),
                0.3,
                rng.random_range(0.1..1.0),
            ];
            let params = ScaraParams {
                lengths,
                masses,
                inertias: ScaraParams::default_inertias(lengths, masses),
                ..ScaraParams::default()
            };
            Arc::new(Scara::new(params).unwrap())
        }
    }
}

/// A joint spline through 3 … 5 random waypoints inside the joints' position ranges.
fn path(rng: &mut StdRng, robot: &dyn Robot) -> JointSplinePath {
    let joints = robot.joints();
    let points = rng.random_range(3..6);
    let waypoints: Vec<Vec<f64>> = (0..points)
        .map(|_| {
            joints
                .iter()
                .map(|j| {
                    let (lo, hi) = j.position.unwrap_or((-1.5, 1.5));
                    let (lo, hi) = (lo.max(-1.5), hi.min(1.5));
                    let mid = 0.5 * (lo + hi);
                    mid + 0.8 * (hi - lo) * 0.5 * rng.random_range(-1.0..1.0)
                })
                .collect()
        })
        .collect();
    let ends = [
        SplineEnds::Natural,
        SplineEnds::Clamped,
        SplineEnds::NotAKnot,
    ][rng.random_range(0..3)];
    let spline = JointSplinePath::through(&waypoints, None, ends).unwrap();
    if rng.random_bool(0.5) {
        return spline;
    }
    // the same path given as samples, as a path file would give it (every sample a knot)
    let count = rng.random_range(300..2000);
    let s: Vec<f64> = (0..count).map(|k| k as f64 / (count - 1) as f64).collect();
    JointSplinePath::from_samples(&s, &positions(&spline, &s), SplineEnds::Natural).unwrap()
}

/// `q(s)` of `path` at every `s`.
fn positions(path: &dyn ctopp::JointPath, s: &[f64]) -> Vec<Vec<f64>> {
    let n = path.dof();
    s.iter()
        .map(|&x| {
            let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            path.eval(x, &mut q, &mut dq, &mut ddq).unwrap();
            q
        })
        .collect()
}

/// Torque limits above the static load along the path, and random (asymmetric) velocity and
/// acceleration ranges on some problems.
fn limits(rng: &mut StdRng, robot: &dyn Robot, path: &JointSplinePath) -> Limits {
    use ctopp::JointPath;
    let n = robot.dof();
    let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (zero, mut tau) = (vec![0.0; n], vec![0.0; n]);
    let mut load = vec![0.0f64; n];
    for k in 0..=100 {
        path.eval(k as f64 / 100.0, &mut q, &mut dq, &mut ddq)
            .unwrap();
        robot.inverse_dynamics(&q, &zero, &zero, &mut tau);
        for (l, t) in load.iter_mut().zip(&tau) {
            *l = l.max(t.abs());
        }
    }
    let joints = robot.joints();
    let torque: Vec<f64> = (0..n)
        .map(|i| {
            let effort = joints[i].effort.unwrap_or(10.0).min(100.0);
            1.2 * load[i] + effort * rng.random_range(0.05..0.5)
        })
        .collect();
    let mut limits = Limits::symmetric(&torque);
    if rng.random_bool(0.6) {
        let range = |rng: &mut StdRng, scale: f64| JointRange {
            min: (0..n)
                .map(|_| -scale * rng.random_range(0.5..2.0))
                .collect(),
            max: (0..n).map(|_| scale * rng.random_range(0.5..2.0)).collect(),
        };
        limits.velocity = Some(range(rng, 1.5));
        limits.acceleration = Some(range(rng, 8.0));
    }
    limits
}

/// What one random problem showed: solved (and checked), or refused with an error.
enum Outcome {
    Held,
    Refused(String),
}

/// Solves `problem` in the default mode with `choice`; when it succeeds, checks every limit at
/// 20× the output rate and the differences of the output samples, panicking with `context`.
fn check(problem: &Problem, choice: SolverChoice, context: &str) -> Outcome {
    let options = SolveOptions {
        solver: SolverSettings {
            solver: choice,
            ..SolverSettings::default()
        },
        guarantee: Some(LimitGuarantee::default()),
        rate_hz: RATE,
        ..SolveOptions::default()
    };
    let solved = match run(problem, &options) {
        Ok(solved) => solved,
        Err(
            e @ (Error::LimitsNotHeld { .. }
            | Error::Infeasible(_)
            | Error::InfeasibleUnlocated { .. }),
        ) => return Outcome::Refused(e.to_string()),
        Err(e) => return Outcome::Refused(format!("other: {e}")),
    };
    let sol = &solved.solution;
    let dense = sol.trajectory(DENSE).unwrap();
    for (kind, ratios) in sol.limit_ratios(&dense).iter() {
        for (i, r) in ratios.iter().enumerate() {
            assert!(
                *r <= 1.0 + TOLERANCE,
                "{context}: {kind:?} of joint {} at {DENSE} Hz reaches {r}",
                i + 1
            );
        }
    }
    let l = &problem.limits;
    let d = difference_ratios(
        &solved.trajectory.q,
        1.0 / RATE,
        l.velocity.as_ref(),
        l.acceleration.as_ref(),
        None,
    );
    for (what, ratios) in [("velocity", &d.velocity), ("acceleration", &d.acceleration)] {
        for (i, r) in ratios.iter().enumerate() {
            assert!(
                *r <= 1.0 + TOLERANCE,
                "{context}: the {what} difference of joint {} reaches {r}",
                i + 1
            );
        }
    }
    let reported = &sol.guarantee().unwrap().differences;
    assert_eq!(reported, &d, "{context}: the report's differences");
    Outcome::Held
}

fn random_problem(rng: &mut StdRng) -> Problem {
    let robot = robot(rng);
    let path = path(rng, robot.as_ref());
    let limits = limits(rng, robot.as_ref(), &path);
    Problem {
        robot,
        path: Arc::new(path),
        limits,
        objective: Objective::time_only(),
        boundary: Boundary::default(),
        grid: Grid::uniform([201, 1001, 2001, 5001][rng.random_range(0..4)]).unwrap(),
    }
}

#[test]
fn random_problems_hold_every_limit_at_20x_the_output_rate() {
    let mut rng = StdRng::seed_from_u64(21);
    let mut refused = Vec::new();
    let cases = 20;
    for case in 0..cases {
        let problem = random_problem(&mut rng);
        for choice in [SolverChoice::Auto, SolverChoice::Socp] {
            let context = format!("case {case} ({choice:?}, {} joints)", problem.robot.dof());
            if let Outcome::Refused(why) = check(&problem, choice, &context) {
                refused.push(format!("{context}: {why}"));
            }
        }
    }
    println!(
        "{} of {} runs refused: {refused:#?}",
        refused.len(),
        2 * cases
    );
    // refusals are allowed (an error is not a wrong answer), but the test must test something
    assert!(refused.len() <= cases / 2, "{refused:#?}");
}

/// One vertical prismatic joint (a 2 kg carriage lifted against gravity), as Drake's Toppra
/// tests drive a prismatic joint.
const SLIDER: &str = r#"<robot name="slider">
  <link name="base"/>
  <link name="carriage">
    <inertial><origin xyz="0 0 0"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="lift" type="prismatic">
    <parent link="base"/><child link="carriage"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="100" velocity="1"/>
  </joint>
</robot>"#;

/// Issue 21's case: a prismatic path given as samples (Drake's clamped cubic
/// `q = 0.5 (3s² − 2s³)` as 1001 and 5001 samples, every one a knot), solved at grid 5001.
/// Before the interval bound (formulation §5.1) the solution sampled at 20 kHz reached 1.0034
/// (1001 samples) and 1.0013 (5001) of the acceleration limit, where 1 kHz showed 1.00075.
#[test]
fn a_prismatic_path_given_as_samples_holds_its_limits_between_the_samples() {
    let robot: Arc<dyn Robot> =
        Arc::new(UrdfRobot::from_urdf_str(SLIDER, &UrdfOptions::default()).unwrap());
    let kinematic: Arc<dyn Robot> = Arc::new(ctopp::KinematicRobot::new(1).unwrap());
    let cases = [
        (
            robot,
            Limits::symmetric(&[40.0])
                .with_velocity(&[0.8])
                .with_acceleration(&[3.0]),
        ),
        (
            kinematic,
            Limits::kinematic()
                .with_velocity(&[1.0])
                .with_acceleration(&[2.0]),
        ),
    ];
    for (robot, limits) in cases {
        for count in [1001usize, 5001] {
            let s: Vec<f64> = (0..count).map(|k| k as f64 / (count - 1) as f64).collect();
            let q: Vec<Vec<f64>> = s
                .iter()
                .map(|s| vec![0.5 * s * s * (3.0 - 2.0 * s)])
                .collect();
            let path = JointSplinePath::from_samples(&s, &q, SplineEnds::Natural).unwrap();
            let problem = Problem {
                robot: robot.clone(),
                path: Arc::new(path),
                limits: limits.clone(),
                objective: Objective::time_only(),
                boundary: Boundary::default(),
                grid: Grid::uniform(5001).unwrap(),
            };
            let context = format!(
                "{} samples, {} joint torque limits",
                count,
                problem.limits.torque_max.len()
            );
            for choice in [SolverChoice::Auto, SolverChoice::Socp] {
                let outcome = check(&problem, choice, &context);
                assert!(matches!(outcome, Outcome::Held), "{context}: refused");
            }
        }
    }
}
