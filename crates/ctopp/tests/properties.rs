//! Property tests over random SCARAs, ellipses inside their workspace and random limits.

mod common;

use std::f64::consts::PI;
use std::sync::Arc;

use ctopp::{
    solve, Boundary, EllipticArc, Grid, IkPath, Limits, Objective, Problem, Robot, Scara,
    ScaraParams, SolveOptions, SolverChoice, SolverSettings,
};
use proptest::prelude::*;

/// A random SCARA, a random vertical ellipse well inside its workspace, random torque limits
/// (joint 4's above the tool's weight), optionally velocity/acceleration limits.
#[derive(Debug, Clone)]
struct Case {
    params: ScaraParams,
    /// Ellipse: distance of its centre from the base axis, azimuth, height, half-axes, yaw.
    radius: f64,
    azimuth: f64,
    height: f64,
    half_axes: (f64, f64),
    yaw: f64,
    torque_scale: [f64; 4],
    joint_limits: Option<(f64, f64)>,
    start_speed: f64,
}

fn cases() -> impl Strategy<Value = Case> {
    (
        (
            0.2..0.4f64,
            0.3..0.9f64,
            1.0..3.0f64,
            0.5..2.0f64,
            0.1..1.0f64,
        ),
        (0.0..1.0f64, -PI..PI, 0.0..1.0f64, 0.3..1.0f64, -1.0..1.0f64),
        (0.5..2.0f64, 0.5..2.0f64, 0.5..2.0f64, 1.5..3.0f64),
        prop::option::of((0.6..1.5f64, 0.6..1.5f64)),
        prop::sample::select(vec![0.0, 0.0, 0.2]),
    )
        .prop_map(
            |(
                (l1, ratio, m1, m2, m4),
                (r, azimuth, h, axes, yaw),
                (t1, t2, t3, t4),
                joint_limits,
                start_speed,
            )| {
                let l2 = l1 * ratio;
                let masses = [m1, m2, 0.3, m4];
                let params = ScaraParams {
                    lengths: [l1, l2],
                    masses,
                    inertias: ScaraParams::default_inertias([l1, l2], masses),
                    ..ScaraParams::default()
                };
                // reach [l1 − l2, l1 + l2]: keep the ellipse in its middle half
                let (inner, outer) = (l1 - l2, l1 + l2);
                let span = outer - inner;
                let centre = inner + span * (0.35 + 0.3 * r);
                let half_x = span * 0.2 * axes;
                let half_z = 0.1 * axes * 0.5;
                let height = params.l0 + params.stroke.0 + 0.1 + (0.1 * h);
                Case {
                    params,
                    radius: centre,
                    azimuth,
                    height,
                    half_axes: (half_x, half_z.min(0.04)),
                    yaw,
                    torque_scale: [t1, t2, t3, t4],
                    joint_limits,
                    start_speed,
                }
            },
        )
}

fn problem(case: &Case, limit_factor: f64, points: usize) -> Problem {
    let robot: Arc<dyn Robot> = Arc::new(Scara::new(case.params.clone()).unwrap());
    let (c, s) = (case.azimuth.cos(), case.azimuth.sin());
    // centre on a circle around the base; u tangent to it, v vertical
    let centre = [-s * case.radius, c * case.radius, case.height];
    let u = [c * case.half_axes.0, s * case.half_axes.0, 0.0];
    let v = [0.0, 0.0, case.half_axes.1];
    let tool = EllipticArc::ellipse(centre, u, v, case.yaw).unwrap();
    let path = IkPath::new(robot.clone(), Arc::new(tool)).unwrap();
    let gravity = case.params.masses[3] * case.params.gravity;
    let torque: Vec<f64> = [8.0, 4.0, 1.0, gravity]
        .iter()
        .zip(case.torque_scale)
        .map(|(t, k)| t * k * limit_factor)
        .collect();
    let mut limits = Limits::symmetric(&torque);
    if let Some((v, a)) = case.joint_limits {
        limits = limits
            .with_velocity(&[
                4.0 * v * limit_factor,
                4.0 * v * limit_factor,
                8.0 * limit_factor,
                0.5 * v * limit_factor,
            ])
            .with_acceleration(&[
                30.0 * a * limit_factor,
                60.0 * a * limit_factor,
                200.0 * limit_factor,
                10.0 * a * limit_factor,
            ]);
    }
    Problem {
        robot,
        path: Arc::new(path),
        limits,
        objective: Objective::time_only(),
        boundary: Boundary {
            start_speed: case.start_speed,
            end_speed: 0.0,
            ..Boundary::default()
        },
        grid: Grid::uniform(points).unwrap(),
    }
}

fn settings(solver: SolverChoice) -> SolverSettings {
    SolverSettings {
        solver,
        ..SolverSettings::default()
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn solutions_satisfy_their_constraints_at_the_grid(case in cases()) {
        let p = problem(&case, 1.0, 101);
        let sol = match solve(&p, &SolveOptions::plain(settings(SolverChoice::Socp))) {
            Ok(s) => s,
            // a start speed beyond what the limits allow at s = 0 is a legitimate refusal
            Err(ctopp::Error::Infeasible(at)) if case.start_speed > 0.0 => {
                prop_assert!(at.s == 0.0, "{at:?}");
                return Ok(());
            }
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
        };
        let (pr, cons) = (sol.profile(), sol.constraints());
        for k in 0..cons.intervals() {
            let b_mid = 0.5 * (pr.b()[k] + pr.b()[k + 1]);
            for r in cons.interval_rows(k) {
                let v = r.alpha * pr.a()[k] + r.beta * b_mid;
                let tol = 1e-6 * (1.0 + r.lo.abs().max(r.hi.abs()));
                prop_assert!(v >= r.lo - tol && v <= r.hi + tol, "interval {}: {:?} gives {}", k, r, v);
            }
            prop_assert!(pr.b()[k] <= cons.b_max()[k] * (1.0 + 1e-6) + 1e-12);
        }
        common::assert_boundary_speeds(&sol, &sol.trajectory(1000.0).unwrap(), case.start_speed, 0.0);
    }

    #[test]
    fn wider_limits_give_shorter_durations(case in cases()) {
        let case = Case { start_speed: 0.0, ..case };
        let tight = solve(&problem(&case, 1.0, 101), &SolveOptions::plain(settings(SolverChoice::Socp))).unwrap();
        let wide = solve(&problem(&case, 1.5, 101), &SolveOptions::plain(settings(SolverChoice::Socp))).unwrap();
        prop_assert!(
            wide.terms().duration < tight.terms().duration,
            "{} !< {}", wide.terms().duration, tight.terms().duration
        );
    }

    /// Both solvers solve the same discretized problem: the SOCP's optimum lies between the
    /// reachability profile's duration and its certified lower bound.
    #[test]
    fn reachability_and_socp_agree(case in cases()) {
        let p = problem(&case, 1.0, 201);
        let socp = solve(&p, &SolveOptions::plain(settings(SolverChoice::Socp)));
        let reach = solve(&p, &SolveOptions::plain(settings(SolverChoice::Reachability)));
        let (socp, reach) = match (socp, reach) {
            (Ok(a), Ok(b)) => (a, b),
            // both refuse, or neither: a start speed too fast to brake is the one refusal here
            (Err(_), Err(_)) if case.start_speed > 0.0 => return Ok(()),
            (a, b) => return Err(TestCaseError::fail(format!("one solver failed: socp {:?} / reach {:?}", a.err(), b.err()))),
        };
        let (ts, tr) = (socp.terms().duration, reach.terms().duration);
        let lower = reach.report().certificate.map(|c| c.dual_objective).unwrap_or(tr);
        prop_assert!(tr >= ts * (1.0 - 1e-6), "reachability {} below the SOCP optimum {}", tr, ts);
        prop_assert!(ts >= lower * (1.0 - 1e-6), "SOCP {} below the certified bound {}", ts, lower);
        prop_assert!((tr - ts) / ts < 2e-3, "gap {}", (tr - ts) / ts);
    }
}
