//! ctopp's interior point against Clarabel on the same conic program (formulation §2 as
//! `socp::build` makes it): same optimum, a valid certificate, infeasibility detected.

use std::f64::consts::PI;
use std::sync::Arc;

use ctopp::solver::ipm::{self, IpmSettings, IpmStatus};
use ctopp::solver::socp::{self, ConicProgram};
use ctopp::{
    demo_problem, Boundary, Constraints, EllipticArc, Grid, IkPath, Limits, Objective, Problem,
    Robot, Scara, ScaraParams, SolverSettings,
};
use proptest::prelude::*;

fn program_of(problem: &Problem) -> (ConicProgram, Constraints) {
    let discrete = ctopp::DiscreteProblem::from_problem(problem).unwrap();
    let program = socp::build(&discrete, None);
    (program, discrete.constraints().clone())
}

fn demo(points: usize, energy: f64, torque_variation: f64) -> Problem {
    let mut problem = demo_problem(points).unwrap();
    problem.objective = Objective {
        energy,
        torque_variation,
        torque_scale: None,
    };
    problem
}

/// Clarabel as the reference, to a tighter tolerance than the 1e-8 asked of the interior
/// point: at 1e-8 its objective can be 4e-7 off on torque-variation problems (its residuals
/// are small in its equilibrated scaling, not in ours; seen in the property test below).
fn reference() -> SolverSettings {
    SolverSettings {
        tolerance: 1e-10,
        ..SolverSettings::default()
    }
}

fn verbose() -> IpmSettings {
    IpmSettings {
        verbose: std::env::var_os("IPM_VERBOSE").is_some(),
        ..IpmSettings::default()
    }
}

/// Solves with both and checks the objectives agree within `tol` (relative).
fn agree(problem: &Problem, tol: f64) {
    let (program, cons) = program_of(problem);
    let sol = ipm::solve_program(&program, &verbose()).unwrap();
    assert_eq!(
        sol.status,
        IpmStatus::Solved,
        "{} iterations",
        sol.iterations
    );
    let ours = program.certificate(&sol.x, &sol.s, &sol.z);
    let (_, clarabel) =
        ctopp::solver::clarabel::solve_program(&program, &cons, &reference()).unwrap();
    let theirs = clarabel.certificate.unwrap();
    println!(
        "N+1 = {}: ipm {} its, clarabel {} its, factor {:?}",
        cons.intervals() + 1,
        sol.iterations,
        clarabel.iterations,
        sol.factor
    );
    assert_certified_near(&ours, &theirs, tol);
}

/// `ours` is certified to 1e-8 (gap and residuals) and its objective within `tol` (relative)
/// of the reference's.
fn assert_certified_near(
    ours: &ctopp::solver::Certificate,
    reference: &ctopp::solver::Certificate,
    tol: f64,
) {
    let rel = (ours.primal_objective - reference.primal_objective).abs()
        / reference.primal_objective.abs();
    println!("  ours {ours:?}, reference {reference:?}, rel {rel:.2e}");
    assert!(ours.relative_gap <= 1e-8, "{ours:?}");
    assert!(
        ours.primal_residual <= 1e-8 && ours.dual_residual <= 1e-8,
        "{ours:?}"
    );
    assert!(rel <= tol, "{ours:?} vs the reference {reference:?}");
}

#[test]
fn energy_agrees_with_clarabel() {
    for points in [101, 1001] {
        agree(&demo(points, 1.0, 0.0), 1e-7);
    }
}

#[test]
fn time_only_agrees_with_clarabel() {
    agree(&demo(1001, 0.0, 0.0), 1e-7);
}

#[test]
fn torque_variation_agrees_with_clarabel() {
    for points in [101, 1001] {
        agree(&demo(points, 0.0, 0.01), 1e-7);
    }
}

/// At 10 001 points, what `solver = "socp"` returns (the path form, with energy or torque
/// variation) is Clarabel's optimum, and its status says how well it is certified: optimal
/// only with gap and residuals ≤ 1e-8. (Clarabel's own certificate on the torque-variation
/// program has a gap of 2e-7.)
#[test]
fn socp_solver_agrees_with_clarabel_at_10001_points() {
    use ctopp::solver::{Clarabel, Ipm, SolveStatus, Solver};
    for (energy, variation) in [(1.0, 0.0), (0.0, 0.01)] {
        let discrete =
            ctopp::DiscreteProblem::from_problem(&demo(10001, energy, variation)).unwrap();
        let (_, ours) = Ipm::new(SolverSettings::default())
            .solve(&discrete, None)
            .unwrap();
        let (_, theirs) = Clarabel::new(reference()).solve(&discrete, None).unwrap();
        assert!(
            ours.solver.is_interior_point(),
            "ctopp's interior point answered"
        );
        let (c, r) = (ours.certificate.unwrap(), theirs.certificate.unwrap());
        let rel = (c.primal_objective - r.primal_objective).abs() / r.primal_objective.abs();
        println!("{:?} {c:?}, Clarabel {r:?}, rel {rel:.2e}", ours.status);
        assert!(rel <= 1e-7, "{c:?} vs Clarabel's {r:?}");
        let worst = c.relative_gap.max(c.primal_residual).max(c.dual_residual);
        match ours.status {
            SolveStatus::Optimal => assert!(worst <= 1e-8, "optimal with {c:?}"),
            SolveStatus::AlmostOptimal => assert!(worst <= 1e-7, "near-optimal with {c:?}"),
            other => panic!("{other:?}"),
        }
        if energy > 0.0 {
            assert_eq!(ours.status, SolveStatus::Optimal, "the path form certifies");
        }
    }
}

#[test]
fn gravity_beyond_the_force_limit_is_detected_infeasible() {
    let mut problem = demo(201, 0.1, 0.0);
    problem.limits = Limits::symmetric(&[8.0, 4.0, 1.0, 4.0]);
    let (program, _) = program_of(&problem);
    let sol = ipm::solve_program(&program, &verbose()).unwrap();
    assert_eq!(sol.status, IpmStatus::PrimalInfeasible);
}

/// A random problem: SCARA links and masses, a vertical ellipse inside its workspace (from
/// full size down to a tiny motion), torque limits from generous down to just above what
/// gravity needs (near-infeasible), optional joint velocity/acceleration limits, a start
/// speed, and random energy and torque-variation weights.
#[derive(Debug, Clone)]
pub struct Case {
    pub l1: f64,
    pub ratio: f64,
    pub masses: [f64; 4],
    pub radius: f64,
    pub azimuth: f64,
    pub size: f64,
    pub torque: [f64; 3],
    /// Joint 4's force limit over the tool's weight (1 + margin).
    pub force_margin: f64,
    pub joint_limits: Option<(f64, f64)>,
    pub start_speed: f64,
    pub energy: f64,
    pub variation: f64,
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
        (
            0.0..1.0f64,
            -PI..PI,
            prop::sample::select(vec![1.0, 0.3, 1e-2, 1e-3]),
        ),
        (0.3..2.0f64, 0.3..2.0f64, 0.3..2.0f64),
        prop::sample::select(vec![1.0, 0.2, 1e-2]),
        prop::option::of((0.6..1.5f64, 0.6..1.5f64)),
        prop::sample::select(vec![0.0, 0.0, 0.05]),
        (
            prop::sample::select(vec![0.0, 0.1, 1.0, 10.0]),
            prop::sample::select(vec![0.0, 0.0, 0.01, 0.1]),
        ),
    )
        .prop_map(
            |(
                (l1, ratio, m1, m2, m4),
                (radius, azimuth, size),
                (t1, t2, t3),
                force_margin,
                joint_limits,
                start_speed,
                (energy, variation),
            )| Case {
                l1,
                ratio,
                masses: [m1, m2, 0.3, m4],
                radius,
                azimuth,
                size,
                torque: [8.0 * t1, 4.0 * t2, 1.0 * t3],
                force_margin,
                joint_limits,
                start_speed,
                energy,
                variation,
            },
        )
}

pub fn random_problem(case: &Case, points: usize) -> Problem {
    let l2 = case.l1 * case.ratio;
    let params = ScaraParams {
        lengths: [case.l1, l2],
        masses: case.masses,
        inertias: ScaraParams::default_inertias([case.l1, l2], case.masses),
        ..ScaraParams::default()
    };
    let robot: Arc<dyn Robot> = Arc::new(Scara::new(params.clone()).unwrap());
    let (inner, outer) = (case.l1 - l2, case.l1 + l2);
    let span = outer - inner;
    let centre_r = inner + span * (0.35 + 0.3 * case.radius);
    let (c, s) = (case.azimuth.cos(), case.azimuth.sin());
    let height = params.l0 + params.stroke.0 + 0.15;
    let centre = [-s * centre_r, c * centre_r, height];
    let half_x = span * 0.2 * case.size;
    let half_z = 0.04 * case.size;
    let tool = EllipticArc::ellipse(
        centre,
        [c * half_x, s * half_x, 0.0],
        [0.0, 0.0, half_z],
        0.3,
    )
    .unwrap();
    let path = IkPath::new(robot.clone(), Arc::new(tool)).unwrap();
    let weight = case.masses[3] * params.gravity;
    let [t1, t2, t3] = case.torque;
    let mut limits = Limits::symmetric(&[t1, t2, t3, weight * (1.0 + case.force_margin)]);
    if let Some((v, a)) = case.joint_limits {
        limits = limits
            .with_velocity(&[4.0 * v, 4.0 * v, 8.0, 0.5 * v])
            .with_acceleration(&[30.0 * a, 60.0 * a, 200.0, 10.0 * a]);
    }
    Problem {
        robot,
        path: Arc::new(path),
        limits,
        objective: Objective {
            energy: case.energy,
            torque_variation: case.variation,
            torque_scale: None,
        },
        boundary: Boundary {
            start_speed: case.start_speed,
            end_speed: 0.0,
            ..Boundary::default()
        },
        grid: Grid::uniform(points).unwrap(),
    }
}

proptest! {
    // a fixed seed: CI runs the same 40 cases every time (the longer runs behind the
    // README's figures raise `cases` and drop the seed)
    #![proptest_config(ProptestConfig {
        cases: 40,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2026),
        ..ProptestConfig::default()
    })]

    /// On the same program, the interior point and Clarabel agree: both infeasible, or both
    /// optimal with the objective within 1e-7 of Clarabel's and the interior point's
    /// certificate within 1e-8 (1e-7 where it stops AlmostSolved).
    #[test]
    fn random_problems_agree_with_clarabel(case in cases()) {
        let problem = random_problem(&case, 101);
        let (program, cons) = program_of(&problem);
        let ours = ipm::solve_program(&program, &IpmSettings::default()).unwrap();
        // Clarabel at its default tolerance and tighter: at 1e-10 it is usually closer, but
        // on a few near-infeasible cases it stops early there with rows violated by 6e-8
        let runs: Vec<_> = [1e-8, 1e-10]
            .iter()
            .map(|&tolerance| {
                let settings = SolverSettings { tolerance, ..SolverSettings::default() };
                ctopp::solver::clarabel::solve_program(&program, &cons, &settings)
            })
            .collect();
        if runs.iter().all(|r| matches!(r, Err(ctopp::Error::InfeasibleUnlocated { .. }))) {
            prop_assert_eq!(ours.status, IpmStatus::PrimalInfeasible);
            return Ok(());
        }
        // Solved: certified to 1e-8. On rare hard cases (two in about a thousand random ones
        // seen) the primal residual stalls just above 1e-8 while the gap closes; the method
        // then stops AlmostSolved (reported as near-optimal), certified to 1e-7
        prop_assert!(
            matches!(ours.status, IpmStatus::Solved | IpmStatus::AlmostSolved),
            "{:?} after {} iterations", ours.status, ours.iterations
        );
        let certified = if ours.status == IpmStatus::Solved { 1e-8 } else { 1e-7 };
        let c = program.certificate(&ours.x, &ours.s, &ours.z);
        prop_assert!(c.relative_gap <= certified && c.primal_residual <= certified && c.dual_residual <= certified, "{:?}", c);
        // the profile satisfies every row (an independent check of primal feasibility)
        let p = ctopp::Profile::from_b(cons.s().to_vec(), program.squared_speeds(&ours.x)).unwrap();
        for k in 0..cons.intervals() {
            let b_mid = 0.5 * (p.b()[k] + p.b()[k + 1]);
            for r in cons.interval_rows(k) {
                let v = r.alpha * p.a()[k] + r.beta * b_mid;
                let tol = 1e-9 * (1.0 + r.lo.abs().max(r.hi.abs()).min(1e6));
                prop_assert!(v >= r.lo - tol && v <= r.hi + tol, "interval {}: {:?} gives {}", k, r, v);
            }
            prop_assert!(p.b()[k] <= cons.b_max()[k] * (1.0 + 1e-9) + 1e-12);
        }
        // within 1e-7 of a Clarabel run's certified interval [dual, primal] (≈ its optimum
        // where its gap is tight)
        let intervals: Vec<(f64, f64)> = runs
            .iter()
            .filter_map(|r| r.as_ref().ok())
            .filter_map(|(_, report)| report.certificate)
            .map(|c| (c.dual_objective, c.primal_objective))
            .collect();
        prop_assert!(!intervals.is_empty(), "clarabel failed: {:?}", runs.iter().map(|r| r.as_ref().err()).collect::<Vec<_>>());
        // below Clarabel's interval is accepted only with ctopp's own certificate tight: a
        // feasible point (rows checked above) with a lower objective and a valid lower bound
        // means Clarabel stopped short (seen once in about a thousand cases, by 1.0e-7)
        let tight = c.relative_gap <= 1e-8 && c.primal_residual <= 1e-8 && c.dual_residual <= 1e-8;
        let near = |&(lo, hi): &(f64, f64)| {
            let tol = 1e-7 * hi.abs();
            (c.primal_objective >= lo - tol || tight) && c.primal_objective <= hi + tol
        };
        prop_assert!(intervals.iter().any(near), "ipm {:?} vs clarabel {:?}", c, intervals);
        // where the path form certifies, it is the same optimum
        if let Some(path) = ipm::solve_path_form(&program, &IpmSettings::default()) {
            let pc = path.certificate;
            let rel = (pc.primal_objective - c.primal_objective).abs() / c.primal_objective.abs();
            prop_assert!(rel <= 1e-7, "path {:?} vs conic {:?}", pc, c);
        }
    }
}

/// The path-form interior point (over the speeds alone) certifies the same optimum as the
/// conic one, on the conic program's own certificate.
fn path_form_agrees(problem: &Problem, tol: f64) {
    let (program, cons) = program_of(problem);
    let path = ipm::solve_path_form(&program, &verbose()).expect("path form certifies");
    let conic = ipm::solve_program(&program, &verbose()).unwrap();
    let theirs = program.certificate(&conic.x, &conic.s, &conic.z);
    println!(
        "N+1 = {}: path {} its; conic {} its",
        cons.intervals() + 1,
        path.iterations,
        conic.iterations
    );
    assert_certified_near(&path.certificate, &theirs, tol);
}

#[test]
fn path_form_agrees_with_the_conic_interior_point() {
    for points in [11, 101, 1001] {
        for (energy, variation) in [(0.0, 0.0), (1.0, 0.0), (0.0, 0.01), (1.0, 0.01)] {
            path_form_agrees(&demo(points, energy, variation), 1e-7);
        }
    }
}

/// The path form is a fast path: on random feasible problems it certifies nearly always (the rest goes to the conic interior point), and every answer it
/// certifies is the conic interior point's optimum.
#[test]
fn path_form_certifies_random_problems_and_agrees() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let (mut solved, mut certified) = (0, 0);
    for _ in 0..120 {
        let case = cases().new_tree(&mut runner).unwrap().current();
        let (program, _) = program_of(&random_problem(&case, 101));
        let conic = ipm::solve_program(&program, &IpmSettings::default()).unwrap();
        if conic.status != IpmStatus::Solved {
            continue;
        }
        solved += 1;
        let Some(path) = ipm::solve_path_form(&program, &IpmSettings::default()) else {
            continue;
        };
        certified += 1;
        let c = program.certificate(&conic.x, &conic.s, &conic.z);
        let pc = path.certificate;
        let rel = (pc.primal_objective - c.primal_objective).abs() / c.primal_objective.abs();
        assert!(rel <= 1e-7, "{case:?}: path {pc:?} vs conic {c:?}");
        assert!(
            pc.relative_gap <= 1e-8 && pc.dual_residual <= 1e-8,
            "{pc:?}"
        );
    }
    println!("path form certified {certified} of {solved}");
    assert!(solved >= 100, "only {solved} feasible cases");
    assert!(
        certified * 10 >= solved * 9,
        "path form certified {certified} of {solved}"
    );
}

/// At 10 001 points with torque variation the path form answers, certified to 1e-8 on the
/// conic program (its dual residual used to stall at 4.3e-10, the gap at 2.4e-7, because the
/// band factor's relative regularization swamped `∇²f` beside active variation pairs; the size
/// gate kept it out), and its optimum is Clarabel's.
#[test]
fn path_form_answers_torque_variation_at_10001_points() {
    use ctopp::error::SolverKind;
    use ctopp::solver::{Clarabel, Ipm, SolveStatus, Solver};
    let discrete = ctopp::DiscreteProblem::from_problem(&demo(10001, 0.0, 0.01)).unwrap();
    let (_, ours) = Ipm::new(SolverSettings::default())
        .solve(&discrete, None)
        .unwrap();
    let (_, theirs) = Clarabel::new(reference()).solve(&discrete, None).unwrap();
    let (c, r) = (ours.certificate.unwrap(), theirs.certificate.unwrap());
    let rel = (c.primal_objective - r.primal_objective).abs() / r.primal_objective.abs();
    println!(
        "{:?} {:?} {c:?}, Clarabel {r:?}, rel {rel:.2e}",
        ours.solver, ours.status
    );
    assert_eq!(ours.solver, SolverKind::PathIpm, "the path form answers");
    assert_eq!(ours.status, SolveStatus::Optimal);
    assert!(c.relative_gap <= 1e-8, "{c:?}");
    assert!(
        c.primal_residual <= 1e-8 && c.dual_residual <= 1e-8,
        "{c:?}"
    );
    assert!(rel <= 1e-7, "{c:?} vs Clarabel's {r:?}");
}
