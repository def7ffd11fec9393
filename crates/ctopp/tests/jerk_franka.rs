//! The Franka example of issue 20 (`examples/panda_franka.toml`: a clamped quintic through
//! five waypoints under libfranka's limits, jerk and torque rate included): the third-order
//! SCP reaches a relative change of 1e-7 on the fine grid with its objectives never rising, the
//! default mode solves on coarse grids, and the second-order optimum the report compares with
//! is the certified one on every grid.

use std::sync::Arc;

use ctopp::model::path::SplineKind;
use ctopp::pipeline::{run, Run, SolveOptions};
use ctopp::{
    Grid, JointPath, JointRange, JointSplinePath, Limits, Objective, Problem, SolveStatus,
    SolverSettings, SplineEnds, UrdfOptions, UrdfRobot,
};

/// `examples/panda_franka.toml` on a uniform grid of `points`.
fn franka(points: usize) -> Problem {
    let options = UrdfOptions {
        base_link: Some("panda_link0".into()),
        tip_link: Some("panda_hand_tcp".into()),
        ..UrdfOptions::default()
    };
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/urdf/panda.urdf"
    );
    let robot = UrdfRobot::from_file(urdf, &options).unwrap();
    let mut limits = Limits::symmetric(&[87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]);
    limits.velocity = Some(JointRange::symmetric(&[
        2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61,
    ]));
    limits.acceleration = Some(JointRange::symmetric(&[
        15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0,
    ]));
    limits.jerk = Some(vec![
        7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0,
    ]);
    limits.torque_rate = Some(vec![1000.0; 7]);
    Problem {
        robot: Arc::new(robot),
        path: Arc::new(path()),
        limits,
        objective: Objective::time_only(),
        boundary: Default::default(),
        grid: Grid::uniform(points).unwrap(),
    }
}

fn path() -> JointSplinePath {
    let waypoints = vec![
        vec![0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
        vec![0.8, -0.3, 0.2, -1.9, 0.3, 1.9, 1.2],
        vec![1.4, 0.2, -0.2, -1.5, -0.3, 2.3, 0.4],
        vec![0.6, 0.4, 0.5, -1.2, 0.6, 2.0, -0.3],
        vec![-0.2, 0.1, 0.3, -1.6, 0.2, 1.7, 0.5],
    ];
    JointSplinePath::through_kind(&waypoints, None, SplineEnds::Clamped, SplineKind::Quintic)
        .unwrap()
}

/// The last grid's SCP converged to 1e-7, its objectives never rose, the answer is optimal.
fn assert_converged(out: &Run, what: &str) {
    let report = out.solution.third_order().unwrap();
    assert!(
        report.converged && report.final_change.abs() <= 1e-7,
        "{what}: {} (final change {})",
        report.stop,
        report.final_change
    );
    for w in report.objectives.windows(2) {
        assert!(
            w[1] <= w[0] * (1.0 + 1e-9),
            "{what}: objective rose {:?}",
            report.objectives
        );
    }
    let status = out.solution.report().status;
    assert!(
        matches!(status, SolveStatus::Optimal | SolveStatus::AlmostOptimal),
        "{what}: {status:?}"
    );
}

/// A clamped end (`q' = q'' = 0`) has no turning point next to it: the round-off roots of `q'`
/// there used to become grid points 3·10⁻⁹ from the ends, and the fine grid's SCP stalled.
#[test]
fn a_clamped_quintic_has_no_turning_point_at_its_ends() {
    for f in path().features() {
        assert!(f.s > 1e-6 && f.s < 1.0 - 1e-6, "{f}");
    }
}

/// The default mode on the example's 1001 points: the fine grid's SCP converges (it stopped
/// after one iterate with "no decrease" before).
#[test]
fn the_default_mode_converges_on_the_fine_grid() {
    let out = run(&franka(1001), &SolveOptions::default()).unwrap();
    assert_converged(&out, "1001 points, default mode");
    let report = out.solution.third_order().unwrap();
    let duration = out.solution.profile().duration().unwrap();
    assert!(
        duration > report.second_order_duration && duration < 1.03 * report.second_order_duration,
        "{duration} vs the second-order {}",
        report.second_order_duration
    );
}

/// The default mode solves on 101 and 201 points (Clarabel ended "insufficient progress").
#[test]
fn the_default_mode_solves_on_coarse_grids() {
    for points in [101, 201] {
        let out = run(&franka(points), &SolveOptions::default()).unwrap();
        assert_converged(&out, &format!("{points} points, default mode"));
    }
}

/// The second-order optimum the report compares with is the same (to the grid's resolution)
/// on a grid that misses the knots as on one that has them, and plain mode converges on both:
/// reachability alone gave 18.3 s for 2.04 s on 1000 points.
#[test]
fn the_second_order_optimum_does_not_depend_on_the_knots() {
    let plain = SolveOptions::plain(SolverSettings::default());
    let missing = run(&franka(1000), &plain).unwrap();
    assert_converged(&missing, "1000 points, plain");
    let knots = path().knots().to_vec();
    let mut points: Vec<f64> = Grid::uniform(1000).unwrap().points().to_vec();
    assert!(knots[1..knots.len() - 1]
        .iter()
        .all(|k| !points.contains(k)));
    points.extend(&knots[1..knots.len() - 1]);
    points.sort_by(f64::total_cmp);
    let with_knots = Problem {
        grid: Grid::from_points(points).unwrap(),
        ..franka(1000)
    };
    let having = run(&with_knots, &plain).unwrap();
    let (a, b) = (
        missing
            .solution
            .third_order()
            .unwrap()
            .second_order_duration,
        having.solution.third_order().unwrap().second_order_duration,
    );
    assert!((a - b).abs() < 2e-3 * b, "{a} vs {b}");
    let jerk_limited = missing.solution.profile().duration().unwrap();
    assert!(
        a < jerk_limited && jerk_limited < 1.03 * a,
        "{a} vs {jerk_limited}"
    );
}
