//! ctopp's banded interior point for the third-order programs (`solver::third_order_ipm`)
//! against Clarabel on the same programs of the Franka example (`examples/panda_franka.toml`):
//! the start program and cone programs, 101 and 1001 points, with and without energy (see
//! `agree` for the tolerances), every row of the checked points holds (recomputed here from the
//! points alone), and an infeasible program is refused as such.

use std::path::PathBuf;
use std::sync::Arc;

use ctopp::discrete::third_order::CheckedPoints;
use ctopp::error::SolverKind;
use ctopp::model::path::spline_fit::SplineKind;
use ctopp::model::problem::Objective;
use ctopp::solver::third_order::{solve_iterate, Iterate, RateRows};
use ctopp::solver::third_order_ipm::{self, Boundary, Rates, Refusal, Request};
use ctopp::strategy::scp::solve_discrete;
use ctopp::{
    DiscreteProblem, Grid, JointRange, JointSplinePath, LimitSet, Limits, Problem, Profile,
    SolverChoice, SolverSettings, SplineEnds, UrdfOptions, UrdfRobot,
};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The Franka example: the Panda through five waypoints (quintic, clamped) under libfranka's
/// published limits.
fn franka(points: usize, energy: f64) -> Problem {
    let options = UrdfOptions {
        base_link: Some("panda_link0".into()),
        tip_link: Some("panda_hand_tcp".into()),
        gravity: [0.0, 0.0, -9.81],
        ..UrdfOptions::default()
    };
    let robot = UrdfRobot::from_file(repo().join("examples/urdf/panda.urdf"), &options).unwrap();
    let waypoints = vec![
        vec![0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
        vec![0.8, -0.3, 0.2, -1.9, 0.3, 1.9, 1.2],
        vec![1.4, 0.2, -0.2, -1.5, -0.3, 2.3, 0.4],
        vec![0.6, 0.4, 0.5, -1.2, 0.6, 2.0, -0.3],
        vec![-0.2, 0.1, 0.3, -1.6, 0.2, 1.7, 0.5],
    ];
    let path =
        JointSplinePath::through_kind(&waypoints, None, SplineEnds::Clamped, SplineKind::Quintic)
            .unwrap();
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
        path: Arc::new(path),
        limits,
        objective: Objective {
            energy,
            ..Objective::default()
        },
        boundary: Default::default(),
        grid: Grid::uniform(points).unwrap(),
    }
}

/// The second-order optimum (reachability, no third-order limits) as the iteration starts from.
fn second_order(problem: &Problem) -> Profile {
    let mut plain = problem.clone();
    plain.limits.jerk = None;
    plain.limits.torque_rate = None;
    plain.objective = Objective::default();
    let discrete = Arc::new(DiscreteProblem::from_problem(&plain).unwrap());
    let settings = SolverSettings {
        solver: SolverChoice::Reachability,
        ..SolverSettings::default()
    };
    solve_discrete(discrete, settings.solver().as_ref(), None)
        .unwrap()
        .profile()
        .clone()
}

/// The scale `B` as the iteration takes it: the median `b` of the second-order optimum.
fn median_b(second: &Profile) -> f64 {
    let mut b: Vec<f64> = second.b().iter().copied().filter(|b| *b > 0.0).collect();
    b.sort_by(f64::total_cmp);
    b[b.len() / 2]
}

fn settings(solver: SolverChoice) -> SolverSettings {
    SolverSettings {
        solver,
        ..SolverSettings::default()
    }
}

/// The worst relative excess of a profile over the true rows at the checked points: the
/// second-order rows and speed caps, and `√b |L|` of every jerk and torque-rate form.
fn worst_excess(points: &CheckedPoints, profile: &Profile) -> f64 {
    let mut worst = f64::NEG_INFINITY;
    for p in &points.points {
        let st = profile.point_state(p.interval, p.sigma);
        for r in &p.rows {
            let v = r.alpha * st.a + r.beta * st.b;
            let norm = [r.lo, r.hi]
                .iter()
                .filter(|v| v.is_finite())
                .fold(0.0f64, |m, v| m.max(v.abs()));
            worst = worst.max((v - r.hi) / norm).max((r.lo - v) / norm);
        }
        worst = worst.max(st.b / p.cap - 1.0);
        if profile.is_arc(p.interval) {
            continue;
        }
        for form in &p.rates {
            worst = worst.max(form.value(st.da, st.a, st.b).abs() / form.limit - 1.0);
        }
    }
    worst
}

/// The two solvers on one program; whether ours answered (else it refused and Clarabel's
/// answer is the one returned, the refusal recorded). Where Clarabel certifies its answer
/// (gap ≤ 1e-8) the objectives agree to 1e-7 and the profiles to 1e-5 of the largest `b` and
/// 1e-3 of the largest `|s̈|` (Clarabel's rows are met to its primal residual only, up to 7e-6
/// here, and `s̈ = Δb/Δs` amplifies a difference in `b`). Where it does not (with energy its gap
/// reaches 2e-5) the objectives agree to 1e-4 only: the working set grows from each solver's
/// own answers, so an inaccurate answer ends on another set of rows. Every row holds at ours.
fn agree(points: &CheckedPoints, ours: &Iterate, theirs: &Iterate, what: &str) -> bool {
    assert_eq!(theirs.report.solver, SolverKind::Clarabel, "{what}");
    if ours.report.solver != SolverKind::ThirdOrderIpm {
        let first = &ours.report.attempts[0];
        assert!(
            first.solver == SolverKind::ThirdOrderIpm && !first.kept,
            "{what}: {first:?}"
        );
        eprintln!("{what}: refused ({}), Clarabel's answer kept", first.why);
        assert!((ours.objective - theirs.objective).abs() <= 1e-12 * theirs.objective.abs());
        return false;
    }
    let cert = ours.report.certificate.expect("a certificate");
    assert!(
        cert.relative_gap <= 1e-8,
        "{what}: gap {:e}",
        cert.relative_gap
    );
    let clarabel = theirs.report.certificate.expect("Clarabel's certificate");
    let rel = (ours.objective - theirs.objective).abs() / theirs.objective.abs();
    let certified = clarabel.relative_gap <= 1e-8;
    if certified {
        assert!(
            rel <= 1e-7,
            "{what}: objective {} vs Clarabel {} ({rel:e})",
            ours.objective,
            theirs.objective
        );
    } else {
        assert!(
            rel <= 1e-4,
            "{what}: objective {} vs Clarabel {} ({rel:e})",
            ours.objective,
            theirs.objective
        );
    }
    let (ob, tb) = (ours.profile.b(), theirs.profile.b());
    let b_max = tb.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let db = ob
        .iter()
        .zip(tb)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / b_max;
    let (oa, ta) = (
        ours.profile.a_points().unwrap(),
        theirs.profile.a_points().unwrap(),
    );
    let a_max = ta.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let da = oa
        .iter()
        .zip(ta)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / a_max;
    eprintln!(
        "{what}: objective {rel:.1e}, b {db:.1e}, s̈ {da:.1e}; gap {:.1e} vs Clarabel's {:.1e} (primal residual {:.1e}); {} vs {} iterations",
        cert.relative_gap, clarabel.relative_gap, clarabel.primal_residual, ours.report.iterations, theirs.report.iterations
    );
    if certified {
        assert!(
            db <= 1e-5 && da <= 1e-3,
            "{what}: profiles differ by {db:e} in b, {da:e} in s̈"
        );
    }
    let excess = worst_excess(points, &ours.profile);
    assert!(excess <= 1e-6, "{what}: a row is broken by {excess:e}");
    true
}

/// Start program, then two cone programs, each solved by both; the references of the cone
/// programs are Clarabel's answers, so both solve the very same program.
fn compare(points: usize, energy: f64) {
    let problem = franka(points, energy);
    let second = second_order(&problem);
    let scale = median_b(&second);
    let limits = LimitSet::of_problem(&problem);
    let cp = CheckedPoints::evaluate(&problem, &limits, problem.grid.points()).unwrap();
    let caps: Vec<f64> = cp
        .points
        .iter()
        .map(|p| second.point_state(p.interval, p.sigma).b)
        .collect();
    let (ours_s, clarabel_s) = (
        settings(SolverChoice::Auto),
        settings(SolverChoice::Clarabel),
    );
    let start = RateRows::Start(&caps, &second);
    let ours = solve_iterate(&problem, &cp, scale, start, &ours_s).unwrap();
    let mut reference = solve_iterate(&problem, &cp, scale, start, &clarabel_s).unwrap();
    let what = format!("{points} points, energy {energy}");
    let mut answered = agree(&cp, &ours, &reference, &format!("{what}, start")) as usize;
    for round in 1..=2 {
        let rows = RateRows::About(&reference.profile);
        let ours = solve_iterate(&problem, &cp, scale, rows, &ours_s).unwrap();
        // Clarabel stops with "insufficient progress" on some of these (1001 points, energy)
        let Ok(theirs) = solve_iterate(&problem, &cp, scale, rows, &clarabel_s) else {
            assert_eq!(
                ours.report.solver,
                SolverKind::ThirdOrderIpm,
                "{what}, cones {round}"
            );
            assert!(
                worst_excess(&cp, &ours.profile) <= 1e-6,
                "{what}, cones {round}"
            );
            eprintln!("{what}, cones {round}: Clarabel fails, ours answers");
            answered += 1;
            break;
        };
        answered += agree(&cp, &ours, &theirs, &format!("{what}, cones {round}")) as usize;
        reference = theirs;
    }
    assert!(
        answered >= 2,
        "{what}: the interior point answered {answered} of 3 programs"
    );
}

#[test]
fn agrees_with_clarabel_at_101_points() {
    compare(101, 0.0);
}

#[test]
fn agrees_with_clarabel_at_101_points_with_energy() {
    compare(101, 0.5);
}

#[test]
fn agrees_with_clarabel_at_1001_points() {
    compare(1001, 0.0);
}

#[test]
fn agrees_with_clarabel_at_1001_points_with_energy() {
    compare(1001, 0.5);
}

/// A start speed far above every speed cap: no profile meets the rows. The interior point
/// refuses it as infeasible, and the program then goes to Clarabel, which decides.
#[test]
fn an_infeasible_program_is_refused_as_such() {
    let mut problem = franka(101, 0.0);
    let second = second_order(&problem);
    let scale = median_b(&second);
    let limits = LimitSet::of_problem(&problem);
    let cp = CheckedPoints::evaluate(&problem, &limits, problem.grid.points()).unwrap();
    let caps: Vec<f64> = cp
        .points
        .iter()
        .map(|p| second.point_state(p.interval, p.sigma).b)
        .collect();
    problem.boundary.start_speed = 10.0;
    let request = Request {
        problem: &problem,
        points: &cp,
        scale,
        rates: Rates::Start(&caps),
        ends: Boundary {
            b_start: 100.0,
            b_end: 0.0,
            a_start: None,
            a_end: None,
        },
        guess: &second,
    };
    let refusal = third_order_ipm::solve(&request, &settings(SolverChoice::Auto)).unwrap_err();
    assert!(matches!(refusal, Refusal::Infeasible(_)), "{refusal}");
    let start = RateRows::Start(&caps, &second);
    let err =
        solve_iterate(&problem, &cp, scale, start, &settings(SolverChoice::Auto)).unwrap_err();
    assert!(
        err.to_string().to_lowercase().contains("infeasible"),
        "{err}"
    );
}
