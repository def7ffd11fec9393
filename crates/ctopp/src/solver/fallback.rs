//! Every fallback between solvers, in one place, and each solve that ran recorded in the
//! report's [`attempts`](crate::solver::interface::SolverReport::attempts):
//!
//! - `auto` ([`Auto`]): reachability, kept when its certified gap is at most [`AUTO_MAX_GAP`];
//!   otherwise the SOCP scaled by its profile, and should the SOCP fail, reachability's
//!   profile after all (feasible, near-optimal within its certified gap).
//! - `socp` ([`Ipm`], ctopp's interior point): the path form where it applies, then the conic
//!   interior point, then Clarabel; an answer is taken only once it passes
//!   [`check_solution`](crate::solver::check::check_solution). If every one fails with a
//!   reference scaling, they run once more without it. An infeasibility claim is taken only
//!   where reachability locates it (weights cannot change feasibility), otherwise the next
//!   solver runs.
//! - `clarabel` and `reachability` run alone.

use crate::discrete::problem::DiscreteProblem;
use crate::error::{Attempt, Error, Result, SolverKind};
use crate::solver::check;
use crate::solver::clarabel::{self, Clarabel};
use crate::solver::interface::{Solver, SolverReport};
use crate::solver::ipm;
use crate::solver::profile::Profile;
use crate::solver::reach::{self, Reachability};
use crate::solver::settings::{SolverChoice, SolverSettings};
use crate::solver::socp;

/// Under [`Auto`], the reachability result is kept when its certified relative gap (duration
/// over a lower bound on the optimum, see [`reach`]) is at most this; otherwise the SOCP runs.
pub const AUTO_MAX_GAP: f64 = 1e-3;

impl SolverSettings {
    /// The solver these settings choose, with its fallbacks.
    pub fn solver(&self) -> Box<dyn Solver> {
        match self.solver {
            SolverChoice::Auto => Box::new(Auto::new(self.clone())),
            SolverChoice::Socp => Box::new(Ipm::new(self.clone())),
            SolverChoice::Clarabel => Box::new(Clarabel::new(self.clone())),
            SolverChoice::Reachability => Box::new(Reachability),
        }
    }
}

/// Reachability where it applies and certifies its answer, the SOCP otherwise (see the module
/// doc); the SOCP is scaled by the reachability profile, so reachability runs once.
#[derive(Debug, Clone)]
pub struct Auto {
    socp: Ipm,
}

impl Auto {
    /// `auto` with these settings for its SOCP.
    pub fn new(settings: SolverSettings) -> Self {
        Auto {
            socp: Ipm::new(settings),
        }
    }
}

impl Solver for Auto {
    fn choice(&self) -> SolverChoice {
        SolverChoice::Auto
    }

    fn check(&self, problem: &DiscreteProblem) -> Result<()> {
        self.socp.check(problem)
    }

    fn solve(
        &self,
        problem: &DiscreteProblem,
        reference: Option<&Profile>,
    ) -> Result<(Profile, SolverReport)> {
        if Reachability.check(problem).is_err() {
            return self.socp.solve(problem, reference);
        }
        let (profile, mut report) = Reachability.solve(problem, None)?;
        let gap = report.certificate.map_or(f64::INFINITY, |c| c.relative_gap);
        if gap <= AUTO_MAX_GAP {
            return Ok((profile, report));
        }
        let mut attempts = vec![left(
            SolverKind::Reachability,
            format!("its certified gap {gap:.1e} is above {AUTO_MAX_GAP:.0e}: the SOCP runs"),
        )];
        match self
            .socp
            .solve_recorded(problem, Some(&profile), &mut attempts)
        {
            Ok((p, r)) => Ok((p, with_attempts(r, attempts))),
            Err(e) if is_certain_infeasibility(&e) => Err(e),
            Err(_) => {
                report.attempts = attempts.into_iter().chain(report.attempts).collect();
                Ok((profile, report))
            }
        }
    }
}

/// ctopp's interior point on the SOCP of formulation §2, with the fallbacks of the module doc.
#[derive(Debug, Clone)]
pub struct Ipm {
    settings: SolverSettings,
}

impl Ipm {
    /// The interior point with these settings (iterations, tolerance, log).
    pub fn new(settings: SolverSettings) -> Self {
        Ipm { settings }
    }

    /// [`Solver::solve`], pushing every solve that was left onto `attempts`.
    fn solve_recorded(
        &self,
        problem: &DiscreteProblem,
        reference: Option<&Profile>,
        attempts: &mut Vec<Attempt>,
    ) -> Result<(Profile, SolverReport)> {
        match self.solve_once(problem, reference, attempts) {
            Err(e) if reference.is_some() && !is_certain_infeasibility(&e) => {
                attempts.push(left(
                    attempts.last().map_or(SolverKind::Clarabel, |a| a.solver),
                    format!("{e}; every solver is tried again without the reference scaling"),
                ));
                self.solve_once(problem, None, attempts)
            }
            other => other,
        }
    }

    /// The path form, the conic interior point and Clarabel on the program scaled by
    /// `reference`, the first answer that passes the check kept.
    fn solve_once(
        &self,
        problem: &DiscreteProblem,
        reference: Option<&Profile>,
        attempts: &mut Vec<Attempt>,
    ) -> Result<(Profile, SolverReport)> {
        let program = socp::build(problem, reference);
        let cons = problem.constraints();
        if ipm::path_form_applies(&program) {
            let why = match ipm::solve_path_profile(&program, cons, &self.settings) {
                Some(Ok(answer)) => match checked(problem, answer) {
                    Ok(answer) => return Ok(answer),
                    Err(why) => why,
                },
                Some(Err(e)) => e.to_string(),
                None => "no certified optimum within its iteration cap".into(),
            };
            attempts.push(left(SolverKind::PathIpm, why));
        }
        crate::cancel::checkpoint()?;
        let why = match ipm::solve_conic_profile(&program, cons, &self.settings) {
            Ok(answer) => match checked(problem, answer) {
                Ok(answer) => return Ok(answer),
                Err(why) => why,
            },
            Err(e) => match reach::located(e, cons) {
                located @ (Error::Infeasible(_) | Error::Cancelled) => return Err(located),
                e => e.to_string(),
            },
        };
        attempts.push(left(SolverKind::ConicIpm, why));
        crate::cancel::checkpoint()?;
        let answer = clarabel::solve_program(&program, cons, &self.settings)
            .map_err(|e| reach::located(e, cons))?;
        let (profile, mut report) = answer;
        check::check_solution(problem, &profile, &report, check::ROW_TOLERANCE)?;
        report.checked = true;
        Ok((profile, report))
    }
}

impl Solver for Ipm {
    fn choice(&self) -> SolverChoice {
        SolverChoice::Socp
    }

    fn check(&self, _problem: &DiscreteProblem) -> Result<()> {
        Ok(())
    }

    fn solve(
        &self,
        problem: &DiscreteProblem,
        reference: Option<&Profile>,
    ) -> Result<(Profile, SolverReport)> {
        let mut attempts = Vec::new();
        let (profile, report) = self.solve_recorded(problem, reference, &mut attempts)?;
        Ok((profile, with_attempts(report, attempts)))
    }
}

/// The answer, marked checked, when it passes [`check::check_solution`]; otherwise why not.
fn checked(
    problem: &DiscreteProblem,
    (profile, mut report): (Profile, SolverReport),
) -> std::result::Result<(Profile, SolverReport), String> {
    check::check_solution(problem, &profile, &report, check::ROW_TOLERANCE)
        .map_err(|e| format!("its answer fails ctopp's check: {e}"))?;
    report.checked = true;
    Ok((profile, report))
}

fn left(solver: SolverKind, why: String) -> Attempt {
    Attempt {
        solver,
        kept: false,
        why,
        round: 0,
    }
}

/// `report` with the solves left before it (`earlier`) ahead of its own.
fn with_attempts(mut report: SolverReport, earlier: Vec<Attempt>) -> SolverReport {
    report.attempts = earlier.into_iter().chain(report.attempts).collect();
    report
}

/// Infeasibility located by reachability (no other solver can change it), or a cancelled
/// solve (no other solver is wanted).
fn is_certain_infeasibility(e: &Error) -> bool {
    matches!(e, Error::Infeasible(_) | Error::Cancelled)
}
