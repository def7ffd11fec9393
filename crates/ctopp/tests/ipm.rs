//! ctopp's interior point against Clarabel on the same conic program (SPEC §2 as
//! `socp::build` makes it): same optimum, a valid certificate, infeasibility detected.

use ctopp::solve::ipm::{self, IpmSettings, IpmStatus};
use ctopp::solve::socp::{self, ConicProgram};
use ctopp::{demo_problem, Constraints, Limits, Objective, PathSamples, Problem, SolverSettings};

fn program_of(problem: &Problem) -> (ConicProgram, Constraints) {
    let samples =
        PathSamples::evaluate(problem.robot.as_ref(), problem.path.as_ref(), &problem.grid)
            .unwrap();
    let cons = Constraints::build(&samples, &problem.limits, &problem.boundary).unwrap();
    let program = socp::build(&samples, &cons, &problem.objective, &problem.limits);
    (program, cons)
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
    let (_, clarabel) = socp::solve_program(&program, &cons, &SolverSettings::default()).unwrap();
    let theirs = clarabel.certificate.unwrap();
    let rel = (ours.primal_objective - theirs.primal_objective).abs() / theirs.primal_objective;
    println!(
        "N+1 = {}: ipm {} its {:?}, clarabel {} its, rel {rel:.2e}, factor {:?}",
        cons.intervals() + 1,
        sol.iterations,
        ours,
        clarabel.iterations,
        sol.factor
    );
    assert!(ours.relative_gap <= 1e-8, "{ours:?}");
    assert!(
        ours.primal_residual <= 1e-8 && ours.dual_residual <= 1e-8,
        "{ours:?}"
    );
    assert!(rel <= tol, "ipm {ours:?} vs clarabel {theirs:?}");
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

#[test]
fn gravity_beyond_the_force_limit_is_detected_infeasible() {
    let mut problem = demo(201, 0.1, 0.0);
    problem.limits = Limits::symmetric(&[8.0, 4.0, 1.0, 4.0]);
    let (program, _) = program_of(&problem);
    let sol = ipm::solve_program(&program, &verbose()).unwrap();
    assert_eq!(sol.status, IpmStatus::PrimalInfeasible);
}
