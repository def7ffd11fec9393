//! The robot's rate coefficients (`path_coefficient_rates`, `torque_rate`) against independent
//! computations: central differences with a tiny step of `path_coefficients` along a real
//! spline path and of inverse dynamics along a sampled motion, on the SCARA's closed form and
//! the UR5 (with viscous and Coulomb friction, and without), and at a joint's turning point.

use std::path::PathBuf;

use ctopp::model::path::Side;
use ctopp::model::robot::PathCoefficients;
use ctopp::{JointPath, JointSplinePath, KinematicRobot, Robot, Scara, SplineEnds};
use ctopp::{UrdfOptions, UrdfRobot};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The UR5 with viscous damping 40 and Coulomb friction `coulomb` at every joint.
fn ur5(coulomb: f64) -> UrdfRobot {
    let text = std::fs::read_to_string(repo().join("examples/urdf/ur5_damping.urdf")).unwrap();
    let text = text.replace("friction=\"0.0\"", &format!("friction=\"{coulomb}\""));
    let options = UrdfOptions {
        base_link: Some("base_link".into()),
        tip_link: Some("tool0".into()),
        ..UrdfOptions::default()
    };
    UrdfRobot::from_urdf_str(&text, &options).unwrap()
}

/// `(q, q', q'', q''')` of `path` at `s` (inside a segment).
fn point(path: &dyn JointPath, s: f64) -> [Vec<f64>; 4] {
    let n = path.dof();
    let (mut q, mut dq, mut ddq, mut dddq) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    path.eval(s, &mut q, &mut dq, &mut ddq).unwrap();
    path.third_derivative(s, Side::After, &mut dddq).unwrap();
    [q, dq, ddq, dddq]
}

/// `(m, c, g)` stacked, at `s` on `path`.
fn coefficients(robot: &dyn Robot, path: &dyn JointPath, s: f64) -> Vec<f64> {
    let [q, dq, ddq, _] = point(path, s);
    let n = robot.dof();
    let mut v = vec![0.0; 3 * n];
    let (m, rest) = v.split_at_mut(n);
    let (c, g) = rest.split_at_mut(n);
    robot.path_coefficients(&q, &dq, &ddq, &mut PathCoefficients { m, c, g });
    v
}

fn rates(robot: &dyn Robot, p: &[Vec<f64>; 4]) -> Vec<f64> {
    let n = robot.dof();
    let mut v = vec![0.0; 3 * n];
    let (m, rest) = v.split_at_mut(n);
    let (c, g) = rest.split_at_mut(n);
    robot.path_coefficient_rates(
        &p[0],
        &p[1],
        &p[2],
        &p[3],
        &mut PathCoefficients { m, c, g },
    );
    v
}

fn torque_rate(robot: &dyn Robot, p: &[Vec<f64>; 4]) -> Vec<f64> {
    let mut out = vec![0.0; robot.dof()];
    robot.torque_rate(&p[0], &p[1], &p[2], &p[3], &mut out);
    out
}

/// The motion `q(t) = path(t)`: its inverse dynamics at `t`.
fn torque(robot: &dyn Robot, path: &dyn JointPath, t: f64) -> Vec<f64> {
    let [q, qd, qdd, _] = point(path, t);
    let mut tau = vec![0.0; robot.dof()];
    robot.inverse_dynamics(&q, &qd, &qdd, &mut tau);
    tau
}

/// Central difference of `f` at `s` with step `h`.
fn central(f: impl Fn(f64) -> Vec<f64>, s: f64, h: f64) -> Vec<f64> {
    let (a, b) = (f(s - h), f(s + h));
    a.iter().zip(&b).map(|(x, y)| (y - x) / (2.0 * h)).collect()
}

/// The largest `|a − b|` relative to the largest `|b|` (the rates' scale), with a message.
fn relative_error(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1e-12_f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// A random spline path of `dof` joints, and points inside its segments away from knots and
/// from any joint's turning point (where Coulomb friction would flip inside the difference).
fn random_path(rng: &mut StdRng, dof: usize, spread: f64) -> (JointSplinePath, Vec<f64>) {
    let w: Vec<Vec<f64>> = (0..6)
        .map(|_| {
            (0..dof)
                .map(|_| rng.random_range(-spread..spread))
                .collect()
        })
        .collect();
    let path = JointSplinePath::through(&w, None, SplineEnds::Natural).unwrap();
    let knots = path.knots().to_vec();
    let mut points = Vec::new();
    for seg in 0..knots.len() - 1 {
        for _ in 0..3 {
            let s = knots[seg] + rng.random_range(0.1..0.9) * (knots[seg + 1] - knots[seg]);
            if point(&path, s)[1].iter().all(|v| v.abs() > 1e-2) {
                points.push(s);
            }
        }
    }
    (path, points)
}

/// Both rates against tiny-step differences (step 1e-6, so the reference is good to ~1e-8 of
/// the scale), and `torque_rate` of the motion `s = t` against `c' + g' + D q''`.
fn check_robot(robot: &dyn Robot, seed: u64, spread: f64) -> (f64, f64) {
    let mut rng = StdRng::seed_from_u64(seed);
    let (mut worst_coeff, mut worst_tau) = (0.0_f64, 0.0_f64);
    for _ in 0..4 {
        let (path, points) = random_path(&mut rng, robot.dof(), spread);
        for &s in &points {
            let p = point(&path, s);
            let got = rates(robot, &p);
            let expect = central(|x| coefficients(robot, &path, x), s, 1e-6);
            worst_coeff = worst_coeff.max(relative_error(&got, &expect));
            let tau = torque_rate(robot, &p);
            let expect = central(|t| torque(robot, &path, t), s, 1e-6);
            worst_tau = worst_tau.max(relative_error(&tau, &expect));
            // τ̇ along ṡ = 1, s̈ = 0 is c' + g' + D q'' (τ = c + g + D q')
            let n = robot.dof();
            let viscous = robot.viscous_friction().map(<[f64]>::to_vec);
            let along: Vec<f64> = (0..n)
                .map(|i| {
                    got[n + i] + got[2 * n + i] + viscous.as_ref().map_or(0.0, |d| d[i] * p[2][i])
                })
                .collect();
            assert!(relative_error(&tau, &along) < 1e-8, "{tau:?} vs {along:?}");
        }
    }
    assert!(
        worst_coeff < 1e-6,
        "path coefficient rates off by {worst_coeff:e}"
    );
    assert!(worst_tau < 1e-6, "torque rate off by {worst_tau:e}");
    (worst_coeff, worst_tau)
}

#[test]
fn the_scaras_rates_match_differences_along_a_spline() {
    let (a, b) = check_robot(&Scara::seed(), 1, 1.5);
    eprintln!("SCARA: rates {a:.1e}, torque rate {b:.1e} (relative to their scale)");
}

#[test]
fn the_ur5s_rates_match_differences_with_and_without_friction() {
    for coulomb in [0.0, 3.0] {
        let (a, b) = check_robot(&ur5(coulomb), 2, 1.5);
        eprintln!("UR5 (Coulomb {coulomb}): rates {a:.1e}, torque rate {b:.1e}");
    }
}

#[test]
fn the_pandas_rates_match_differences() {
    let options = UrdfOptions {
        base_link: Some("panda_link0".into()),
        tip_link: Some("panda_hand_tcp".into()),
        ..UrdfOptions::default()
    };
    let panda = UrdfRobot::from_file(repo().join("examples/urdf/panda.urdf"), &options).unwrap();
    let (a, b) = check_robot(&panda, 3, 1.5);
    eprintln!("Panda: rates {a:.1e}, torque rate {b:.1e}");
}

/// At a joint's turning point (`q'ᵢ = 0`) the Coulomb sign must not flip inside the stencil:
/// with friction the rates equal those without (Coulomb adds nothing to `m'`, `c'`, `g'`).
#[test]
fn coulomb_friction_adds_no_rate_at_a_turning_point() {
    let (with, without) = (ur5(3.0), ur5(0.0));
    let mut rng = StdRng::seed_from_u64(4);
    for trial in 0..10 {
        let p: [Vec<f64>; 4] =
            std::array::from_fn(|_| (0..6).map(|_| rng.random_range(-1.5..1.5)).collect());
        let mut p = p;
        p[1][trial % 6] = 0.0; // the joint turns here
        let (a, b) = (rates(&with, &p), rates(&without, &p));
        assert!(
            relative_error(&a, &b) < 1e-9,
            "trial {trial}: {a:?} vs {b:?}"
        );
        let (a, b) = (torque_rate(&with, &p), torque_rate(&without, &p));
        assert!(
            relative_error(&a, &b) < 1e-9,
            "trial {trial}: {a:?} vs {b:?}"
        );
    }
}

/// A kinematic robot has no torques: its rates are zeros (never NaN), it has no torque rows.
#[test]
fn a_kinematic_robot_has_zero_rates() {
    let robot = KinematicRobot::new(2).unwrap();
    let p = [
        vec![0.1, 0.2],
        vec![1.0, 2.0],
        vec![3.0, 4.0],
        vec![5.0, 6.0],
    ];
    assert_eq!(rates(&robot, &p), vec![0.0; 6]);
    assert_eq!(torque_rate(&robot, &p), vec![0.0; 2]);
}

/// A point standing still to third order changes nothing: all rates are exactly zero.
#[test]
fn a_point_at_rest_has_zero_rates() {
    let robot = ur5(3.0);
    let z = vec![0.0; 6];
    let p = [vec![0.3; 6], z.clone(), z.clone(), z];
    assert_eq!(rates(&robot, &p), vec![0.0; 18]);
    assert_eq!(torque_rate(&robot, &p), vec![0.0; 6]);
}
