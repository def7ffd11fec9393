//! Third derivatives `q'''` of every path kind against one-sided finite differences of the `q''`
//! that `eval` gives (exact to round-off on a cubic's segments, where `q''` is linear), and the
//! default error of a path kind without one.

use ctopp::model::path::{Side, SplineEnds, SplineKind};
use ctopp::{JointPath, JointSplinePath};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// `q''` at `s`.
fn second(path: &dyn JointPath, s: f64) -> Vec<f64> {
    let n = path.dof();
    let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    path.eval(s, &mut q, &mut dq, &mut ddq).unwrap();
    ddq
}

fn third(path: &dyn JointPath, s: f64, side: Side) -> Vec<f64> {
    let mut out = vec![0.0; path.dof()];
    path.third_derivative(s, side, &mut out).unwrap();
    out
}

/// `q'''` on `side` of `s` by a difference of `q''` over `[s − 2h, s − h]` or `[s + h, s + 2h]`
/// (first order, so a point whose `q''` jumps, a Hermite knot, is never in the stencil), and
/// by the central difference when `s` is inside a segment.
fn differenced(path: &dyn JointPath, s: f64, side: Side, h: f64, central: bool) -> Vec<f64> {
    let (a, b) = if central {
        (s - h, s + h)
    } else {
        match side {
            Side::Before => (s - 2.0 * h, s - h),
            Side::After => (s + h, s + 2.0 * h),
        }
    };
    let (qa, qb) = (second(path, a), second(path, b));
    qa.iter().zip(&qb).map(|(x, y)| (y - x) / (b - a)).collect()
}

/// `|a − b| ≤ tol·max(1, |b|)` elementwise, with a located message.
fn assert_close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol * y.abs().max(1.0),
            "{what}: joint {i}: {x} vs {y} (finite differences)"
        );
    }
}

fn random_waypoints(rng: &mut StdRng, k: usize, dof: usize) -> Vec<Vec<f64>> {
    (0..k)
        .map(|_| (0..dof).map(|_| rng.random_range(-2.0..2.0)).collect())
        .collect()
}

#[test]
fn cubic_splines_give_their_piecewise_constant_third_derivative_on_each_side_of_a_knot() {
    let mut rng = StdRng::seed_from_u64(20);
    for trial in 0..20 {
        let k = rng.random_range(2..9);
        let w = random_waypoints(&mut rng, k, 3);
        let ends = [
            SplineEnds::Natural,
            SplineEnds::Clamped,
            SplineEnds::NotAKnot,
        ][trial % 3];
        let path = JointSplinePath::through(&w, None, ends).unwrap();
        let knots = path.knots().to_vec();
        for seg in 0..knots.len() - 1 {
            let (a, b) = (knots[seg], knots[seg + 1]);
            let h = 1e-4 * (b - a);
            let inside = a + rng.random_range(0.1..0.9) * (b - a);
            let expect = differenced(&path, inside, Side::After, h, true);
            for side in [Side::Before, Side::After] {
                let got = third(&path, inside, side);
                assert_close(&got, &expect, 1e-6, &format!("trial {trial} inside {seg}"));
            }
            let after = differenced(&path, a, Side::After, h, false);
            assert_close(&third(&path, a, Side::After), &after, 1e-6, "after a knot");
            let before = differenced(&path, b, Side::Before, h, false);
            assert_close(
                &third(&path, b, Side::Before),
                &before,
                1e-6,
                "before a knot",
            );
        }
        // at an interior knot the two sides are the two segments' different constants
        if knots.len() > 3 && ends == SplineEnds::Natural {
            let s = knots[1];
            assert_ne!(third(&path, s, Side::Before), third(&path, s, Side::After));
        }
    }
}

/// Random quintic splines (C⁴: `q''` is a cubic per segment): `q'''` against second-order
/// differences of `q''`, central inside segments and one-sided at the knots.
#[test]
fn quintic_splines_give_their_third_derivative_on_both_sides_of_a_knot() {
    let mut rng = StdRng::seed_from_u64(22);
    for trial in 0..12 {
        let k = rng.random_range(3..9);
        let w = random_waypoints(&mut rng, k, 3);
        let ends = [SplineEnds::Natural, SplineEnds::Clamped][trial % 2];
        let path = JointSplinePath::through_kind(&w, None, ends, SplineKind::Quintic).unwrap();
        let knots = path.knots().to_vec();
        let one_sided = |s: f64, side: Side, h: f64| {
            let sign = if side == Side::After { 1.0 } else { -1.0 };
            let (a, b, c) = (
                second(&path, s),
                second(&path, s + sign * h),
                second(&path, s + 2.0 * sign * h),
            );
            (0..3)
                .map(|j| sign * (-3.0 * a[j] + 4.0 * b[j] - c[j]) / (2.0 * h))
                .collect::<Vec<f64>>()
        };
        for seg in 0..knots.len() - 1 {
            let (a, b) = (knots[seg], knots[seg + 1]);
            let h = 1e-5 * (b - a);
            let inside = a + rng.random_range(0.1..0.9) * (b - a);
            let expect = differenced(&path, inside, Side::After, h, true);
            assert_close(&third(&path, inside, Side::After), &expect, 1e-6, "inside");
            let after = one_sided(a, Side::After, h);
            assert_close(&third(&path, a, Side::After), &after, 1e-6, "after a knot");
            let before = one_sided(b, Side::Before, h);
            assert_close(
                &third(&path, b, Side::Before),
                &before,
                1e-6,
                "before a knot",
            );
        }
    }
}

#[test]
fn hermite_splines_give_their_third_derivative_though_q2_jumps_at_knots() {
    let mut rng = StdRng::seed_from_u64(21);
    let w = random_waypoints(&mut rng, 5, 2);
    let v = random_waypoints(&mut rng, 5, 2);
    let knots = [0.0, 1.0, 2.5, 3.0, 4.0];
    let path = JointSplinePath::hermite(&w, &knots, &v).unwrap();
    let unit = path.knots().to_vec();
    for seg in 1..unit.len() - 1 {
        let h = 1e-4 * (unit[seg + 1] - unit[seg]).min(unit[seg] - unit[seg - 1]);
        for side in [Side::Before, Side::After] {
            let expect = differenced(&path, unit[seg], side, h, false);
            assert_close(&third(&path, unit[seg], side), &expect, 1e-6, "hermite");
        }
    }
}

/// A path kind that does not implement `q'''` gets the trait's default error, which names it.
#[test]
fn a_path_without_a_third_derivative_says_which_kind_and_what_to_use() {
    struct Straight;
    impl JointPath for Straight {
        fn dof(&self) -> usize {
            1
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
            (q[0], dq[0], ddq[0]) = (s, 1.0, 0.0);
            Ok(())
        }
    }
    let e = Straight
        .third_derivative(0.5, Side::After, &mut [0.0])
        .unwrap_err();
    let text = e.to_string();
    assert!(text.contains("a straight test path"), "{text}");
    assert!(
        text.contains("jerk") && text.contains("torque-rate"),
        "{text}"
    );
    assert!(matches!(e, ctopp::Error::InvalidInput { ref field, .. } if field == "path"));
}

/// Worst relative error over `s ∈ [0.01, 0.99]` of `q'''` against the central difference of
/// `q''` (step `h`, Richardson-extrapolated to fourth order) of a smooth (IK) path.
fn worst_smooth_error(path: &dyn JointPath) -> f64 {
    let h = 2e-4;
    let d = |s: f64, h: f64| differenced(path, s, Side::After, h, true);
    let mut worst = 0.0_f64;
    for k in 0..50 {
        let s = 0.01 + 0.98 * k as f64 / 49.0;
        let (coarse, fine) = (d(s, h), d(s, h / 2.0));
        let fd: Vec<f64> = coarse
            .iter()
            .zip(&fine)
            .map(|(c, f)| (4.0 * f - c) / 3.0)
            .collect();
        let scale = fd.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
        for side in [Side::Before, Side::After] {
            let got = third(path, s, side);
            let err = got
                .iter()
                .zip(&fd)
                .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
            worst = worst.max(err / scale);
        }
    }
    worst
}

mod ik_paths {
    use std::path::PathBuf;
    use std::sync::Arc;

    use ctopp::model::path::{
        rpy_rotation, CartesianPath, ChainIkOptions, ChainIkPath, IkTask, PosePath, Slerp,
    };
    use ctopp::{EllipticArc, IkPath, JointPath, Line, Robot, Scara, UrdfOptions, UrdfRobot};

    use super::worst_smooth_error;

    fn load(name: &str, base: &str, tip: &str) -> UrdfRobot {
        let options = UrdfOptions {
            base_link: Some(base.into()),
            tip_link: Some(tip.into()),
            ..UrdfOptions::default()
        };
        let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
        UrdfRobot::from_file(repo.join(format!("examples/urdf/{name}.urdf")), &options).unwrap()
    }

    fn chain(
        robot: &UrdfRobot,
        pose: Arc<dyn PosePath>,
        seed: &[f64],
        task: Option<IkTask>,
    ) -> ChainIkPath {
        let mut options = ChainIkOptions::new(seed.to_vec());
        options.task = task;
        ChainIkPath::new(robot, pose, options).unwrap()
    }

    #[test]
    fn the_scaras_tool_paths_give_the_exact_third_derivative() {
        let robot: Arc<dyn Robot> = Arc::new(Scara::seed());
        let ellipse =
            EllipticArc::ellipse([0.0, 0.3, 0.2], [0.35, 0.0, 0.0], [0.0, 0.0, 0.1], 0.0).unwrap();
        let arc = EllipticArc::circle_arc(
            [0.0, 0.3, 0.2],
            [0.1, 0.0, 0.0],
            [0.0, 0.1, 0.0],
            0.3,
            2.5,
            0.4,
        )
        .unwrap();
        let line = Line::new([0.3, 0.2, 0.15], [-0.2, 0.4, 0.25], 0.0, 1.2).unwrap();
        for (name, tool) in [
            ("ellipse", Arc::new(ellipse) as Arc<dyn ctopp::ToolPath>),
            ("arc", Arc::new(arc)),
            ("line", Arc::new(line)),
        ] {
            let path = IkPath::new(robot.clone(), tool).unwrap();
            assert_eq!(path.kind_name(), "a SCARA tool path (position + yaw)");
            let e = worst_smooth_error(&path);
            eprintln!("SCARA {name}: q''' within {e:.1e} of differences");
            assert!(e < 1e-6, "{name}: {e:e}");
        }
    }

    /// A tool path that gives no `x'''` (a user's own `ToolPath`): the IK path's error says so.
    #[test]
    fn a_tool_path_without_a_third_derivative_is_named() {
        struct Still;
        impl ctopp::ToolPath for Still {
            fn sample(&self, s: f64) -> ctopp::model::path::ToolSample {
                let line = Line::new([0.3, 0.2, 0.15], [-0.2, 0.4, 0.25], 0.0, 1.2).unwrap();
                ctopp::ToolPath::sample(&line, s)
            }
        }
        let path = IkPath::new(Arc::new(Scara::seed()), Arc::new(Still)).unwrap();
        let e = path
            .third_derivative(0.5, ctopp::model::path::Side::After, &mut [0.0; 4])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("this tool path") && e.contains("line, circle arc or ellipse"),
            "{e}"
        );
    }

    #[test]
    fn urdf_pose_paths_give_the_third_derivative_square_and_redundant() {
        let ur5 = load("ur5", "base_link", "tool0");
        let seed = [0.0, -1.2, 1.4, -1.8, -1.57, 0.0];
        let start = ur5.forward_kinematics(&seed);
        let p = start.translation.vector;
        let turning = CartesianPath::orientation_from_rpy(
            [-3.1124, 0.0008, -std::f64::consts::FRAC_PI_2],
            Some([-2.9, 0.2, -1.3]),
        )
        .unwrap();
        let line: Arc<dyn PosePath> = Arc::new(CartesianPath::new(
            Arc::new(Line::new(p.into(), [0.385, 0.459, 0.178], 0.0, 0.0).unwrap()),
            Slerp::between(start.rotation, rpy_rotation([-2.9, 0.2, -1.3])),
        ));
        let circle: Arc<dyn PosePath> = Arc::new(CartesianPath::new(
            Arc::new(
                EllipticArc::ellipse(
                    [p.x - 0.12, p.y, p.z],
                    [0.12, 0.0, 0.0],
                    [0.0, 0.096, 0.072],
                    0.0,
                )
                .unwrap(),
            ),
            turning,
        ));
        let panda = load("panda", "panda_link0", "panda_hand_tcp");
        let panda_seed = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
        let start = panda.forward_kinematics(&panda_seed);
        let c = start.translation.vector;
        let panda_circle: Arc<dyn PosePath> = Arc::new(CartesianPath::new(
            Arc::new(
                EllipticArc::ellipse([c.x, c.y, c.z - 0.1], [0.0, 0.0, 0.1], [0.0, 0.1, 0.0], 0.0)
                    .unwrap(),
            ),
            Slerp::fixed(start.rotation),
        ));
        let scara = load("scara", "world", "tool0");
        let scara_seed = [0.3, 1.2, 0.2, 0.05];
        let s0 = scara.forward_kinematics(&scara_seed).translation.vector;
        let scara_line: Arc<dyn PosePath> = Arc::new(CartesianPath::new(
            Arc::new(
                Line::new(
                    s0.into(),
                    [s0.x * 0.7 + 0.05, s0.y * 0.7, s0.z - 0.02],
                    0.0,
                    0.0,
                )
                .unwrap(),
            ),
            Slerp::yaw(0.4, 1.9),
        ));
        let cases = [
            ("UR5 line, turning", chain(&ur5, line, &seed, None)),
            ("UR5 ellipse, turning", chain(&ur5, circle, &seed, None)),
            (
                "Panda circle (redundant)",
                chain(&panda, panda_circle, &panda_seed, None),
            ),
            (
                "SCARA URDF position+yaw",
                chain(
                    &scara,
                    scara_line.clone(),
                    &scara_seed,
                    Some(IkTask::PositionYaw),
                ),
            ),
            (
                "SCARA URDF position (redundant)",
                chain(&scara, scara_line, &scara_seed, Some(IkTask::Position)),
            ),
        ];
        for (name, path) in &cases {
            assert_eq!(path.kind_name(), "a URDF Cartesian path");
            let e = worst_smooth_error(path);
            eprintln!("{name}: q''' within {e:.1e} of differences");
            assert!(e < 1e-5, "{name}: {e:e}");
        }
    }
}
