//! Clarabel on the conic program of formulation §2 ([`crate::solver::socp::build`]): the
//! reference solver, and the last fallback of ctopp's interior point.

use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus};

use crate::discrete::constraints::Constraints;
use crate::discrete::problem::DiscreteProblem;
use crate::error::{Error, Result, SolverKind, Stage, Termination};
use crate::solver::interface::{SolveStatus, Solver, SolverReport};
use crate::solver::profile::Profile;
use crate::solver::reach::located;
use crate::solver::settings::{SolverChoice, SolverSettings};
use crate::solver::socp::{build, ConicProgram};

/// The SOCP of formulation §2 solved by Clarabel, as a [`Solver`] (`SolverChoice::Clarabel`):
/// any objective, cone rows too; the reference ctopp's interior point is tested against.
#[derive(Debug, Clone)]
pub struct Clarabel {
    settings: SolverSettings,
}

impl Clarabel {
    /// Clarabel with these settings (iterations, tolerance, log).
    pub fn new(settings: SolverSettings) -> Self {
        Clarabel { settings }
    }
}

impl Solver for Clarabel {
    fn choice(&self) -> SolverChoice {
        SolverChoice::Clarabel
    }

    fn check(&self, _problem: &DiscreteProblem) -> Result<()> {
        Ok(())
    }

    /// Builds and solves the SOCP, scaled by `reference` (the reachability profile when
    /// `None`); infeasibility is located by the reachability backward pass where it can be.
    fn solve(
        &self,
        problem: &DiscreteProblem,
        reference: Option<&Profile>,
    ) -> Result<(Profile, SolverReport)> {
        let program = build(problem, reference);
        let cons = problem.constraints();
        solve_program(&program, cons, &self.settings).map_err(|e| located(e, cons))
    }
}

/// Solves a built program (split out so the build can be timed apart).
pub fn solve_program(
    program: &ConicProgram,
    cons: &Constraints,
    settings: &SolverSettings,
) -> Result<(Profile, SolverReport)> {
    let a = program.matrix();
    let p = CscMatrix::zeros((program.n_vars, program.n_vars));
    let mut builder = DefaultSettingsBuilder::default();
    builder
        .verbose(settings.verbose)
        .max_iter(settings.max_iterations)
        .tol_gap_abs(settings.tolerance)
        .tol_gap_rel(settings.tolerance)
        .tol_feas(settings.tolerance);
    // The variables and rows are already O(1) (see the module doc); Clarabel's own Ruiz
    // equilibration on top of that costs iterations (25 → 17 on the demo with energy). The
    // torque-variation rows are left to it.
    builder.equilibrate_enable(program.equilibrate);
    let clarabel_settings = builder.build().map_err(|e| Error::Numerical {
        stage: Stage::ConicSetup,
        why: format!("the interior-point settings are not accepted: {e}"),
    })?;
    let started = Instant::now();
    let mut solver = DefaultSolver::new(
        &p,
        &program.q,
        &a,
        &program.b,
        &program.cones,
        clarabel_settings,
    )
    .map_err(|e| Error::Numerical {
        stage: Stage::ConicSetup,
        why: e.to_string(),
    })?;
    solver.solve();
    let solve_time = started.elapsed();
    let sol = &solver.solution;
    let status = solved_status(sol.status, sol.iterations)?;
    let certificate = program.certificate(&sol.x, &sol.s, &sol.z);
    let profile = Profile::from_b(cons.s().to_vec(), program.squared_speeds(&sol.x))?;
    Ok((
        profile,
        SolverReport::single(
            SolverKind::Clarabel,
            status,
            sol.iterations,
            Some(certificate),
            solve_time,
        ),
    ))
}

/// Clarabel's final status as the library's: solved or almost, else the error (infeasible, or a
/// failure after `iterations`).
pub(crate) fn solved_status(status: SolverStatus, iterations: u32) -> Result<SolveStatus> {
    match status {
        SolverStatus::Solved => Ok(SolveStatus::Optimal),
        SolverStatus::AlmostSolved => Ok(SolveStatus::AlmostOptimal),
        other => {
            let status = termination(other);
            Err(if status.is_infeasible() {
                Error::InfeasibleUnlocated {
                    solver: SolverKind::Clarabel,
                    status,
                }
            } else {
                Error::SolverFailed {
                    solver: SolverKind::Clarabel,
                    status,
                    iterations,
                    likely_cause: None,
                }
            })
        }
    }
}

/// Clarabel's status as the library's [`Termination`].
pub(crate) fn termination(status: SolverStatus) -> Termination {
    match status {
        SolverStatus::PrimalInfeasible => Termination::PrimalInfeasible,
        SolverStatus::AlmostPrimalInfeasible => Termination::AlmostPrimalInfeasible,
        SolverStatus::DualInfeasible => Termination::DualInfeasible,
        SolverStatus::AlmostDualInfeasible => Termination::AlmostDualInfeasible,
        SolverStatus::MaxIterations => Termination::MaxIterations,
        SolverStatus::MaxTime => Termination::MaxTime,
        SolverStatus::NumericalError => Termination::NumericalError,
        SolverStatus::InsufficientProgress => Termination::InsufficientProgress,
        _ => Termination::Unsolved,
    }
}
