//! Solvers behind one interface, [`Solver`]: each turns a [`DiscreteProblem`] (samples, rows,
//! objective) into a [`Profile`] with a [`SolverReport`]. [`Auto`] combines reachability and
//! the SOCP; [`solve`] is the library's entry point (guaranteed limits by default).

pub mod check;
pub mod ipm;
pub mod reach;
pub mod socp;

use std::sync::Arc;
use std::time::Duration;

use crate::constraints::Constraints;
use crate::discrete::DiscreteProblem;
use crate::error::{Error, Result};
use crate::guarantee::{self, LimitGuarantee};
use crate::problem::Problem;
use crate::profile::Profile;
use crate::solution::Solution;

pub use ipm::{Clarabel, Ipm};
pub use reach::Reachability;
pub use socp::Socp;

/// One solver of the discretized problem.
///
/// `reference` is an optional profile of the same grid: the SOCP scales its variables by it
/// (under [`Auto`] it is the reachability profile, so reachability does not run twice), an
/// interior-point method may warm-start from it; solvers that need none ignore it.
pub trait Solver: Send + Sync {
    /// The solver's name in reports (`"reachability"`, `"socp"`, …).
    fn name(&self) -> &'static str;

    /// Why this solver cannot take `problem` (an objective or a cone row it does not handle).
    fn check(&self, problem: &DiscreteProblem) -> Result<()>;

    /// Solves `problem`; infeasibility and failures are errors.
    fn solve(
        &self,
        problem: &DiscreteProblem,
        reference: Option<&Profile>,
    ) -> Result<(Profile, SolverReport)>;
}

/// Which solver to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum SolverChoice {
    /// The reachability solver for time-only objectives without cone rows, the SOCP otherwise.
    #[default]
    Auto,
    /// The convex program of formulation §2 solved by ctopp's interior point [`Ipm`] (any
    /// objective; Clarabel as its fallback).
    Socp,
    /// The same program solved by Clarabel (the reference).
    Clarabel,
    /// Reachability analysis (time-only objectives, linear rows).
    Reachability,
}

/// Solver settings, with defaults that suit the problems ctopp builds.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverSettings {
    /// Which solver.
    pub solver: SolverChoice,
    /// Interior-point iteration limit (SOCP).
    pub max_iterations: u32,
    /// Relative duality-gap and feasibility tolerance (SOCP).
    pub tolerance: f64,
    /// Print the interior-point log.
    pub verbose: bool,
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            solver: SolverChoice::Auto,
            max_iterations: 200,
            tolerance: 1e-8,
            verbose: false,
        }
    }
}

impl SolverSettings {
    /// The solver these settings choose.
    pub fn solver(&self) -> Box<dyn Solver> {
        match self.solver {
            SolverChoice::Auto => Box::new(Auto::new(self.clone())),
            SolverChoice::Socp => Box::new(Ipm::new(self.clone())),
            SolverChoice::Clarabel => Box::new(Clarabel::new(self.clone())),
            SolverChoice::Reachability => Box::new(Reachability),
        }
    }
}

/// How a solve ended; failures are errors, so a profile always comes with one of these.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum SolveStatus {
    /// Solved to the requested tolerance: a certified global optimum.
    Optimal,
    /// Feasible, and within the certificate's gap of the optimum, but not to the requested
    /// tolerance: the SOCP's reduced-accuracy stop, or a reachability profile whose certified
    /// lower bound is not tight (the certificate says by how much at most).
    AlmostOptimal,
}

impl std::fmt::Display for SolveStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SolveStatus::Optimal => "optimal",
            SolveStatus::AlmostOptimal => "near-optimal (feasible, within the certified gap)",
        })
    }
}

/// A certificate of optimality: primal and dual objectives and residuals, as computed by
/// ctopp from the solver's primal and dual vectors.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Certificate {
    /// The objective at the primal solution.
    pub primal_objective: f64,
    /// The dual objective (a lower bound on the optimum).
    pub dual_objective: f64,
    /// `|primal − dual| / max(1, |primal|)`.
    pub relative_gap: f64,
    /// `‖A x + s − b‖∞ / (1 + ‖b‖∞)`.
    pub primal_residual: f64,
    /// `‖Aᵀ z + q‖∞ / (1 + ‖q‖∞)`.
    pub dual_residual: f64,
}

/// What the solver did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SolverReport {
    /// `"socp"` (ctopp's interior point), `"clarabel"` (Clarabel, chosen or as the interior
    /// point's fallback) or `"reachability"`. For reachability the certificate's "dual"
    /// objective is a lower bound on the optimal duration and `dual_residual` is 0.
    pub solver: &'static str,
    /// How it ended.
    pub status: SolveStatus,
    /// Interior-point iterations (0 for reachability).
    pub iterations: u32,
    /// The optimality certificate, computed by ctopp.
    pub certificate: Option<Certificate>,
    /// Time in the solver alone.
    #[serde(skip)]
    pub solve_time: Duration,
}

/// Under [`Auto`], the reachability result is kept when its certified relative gap (duration
/// over a lower bound on the optimum, see [`reach`]) is at most this; otherwise the SOCP runs.
pub const AUTO_MAX_GAP: f64 = 1e-3;

/// Reachability for time-only objectives without cone rows, kept when its certified gap is at
/// most [`AUTO_MAX_GAP`]; otherwise the SOCP, scaled by the reachability profile when there is
/// one (so reachability runs once per solve).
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
    fn name(&self) -> &'static str {
        "auto"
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
        let (profile, report) = Reachability.solve(problem, None)?;
        let gap = report.certificate.map_or(f64::INFINITY, |c| c.relative_gap);
        if gap <= AUTO_MAX_GAP {
            Ok((profile, report))
        } else {
            self.socp.solve(problem, Some(&profile))
        }
    }
}

/// Turns [`Error::InfeasibleUnlocated`] into a located [`Error::Infeasible`] where the
/// reachability backward pass finds the empty controllable set; other errors pass through.
pub fn locate_infeasibility(error: Error, constraints: &Constraints) -> Error {
    match error {
        Error::InfeasibleUnlocated { .. } => match reach::locate_infeasibility(constraints) {
            Some(at) => Error::Infeasible(at),
            None => error,
        },
        other => other,
    }
}

/// What [`solve`] does: which solver, and whether the limits must hold on the sampled
/// trajectory (the default) or only at the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveOptions {
    /// The solver and its settings.
    pub solver: SolverSettings,
    /// `Some`: tighten and re-solve until the sampled trajectory keeps every limit (the CLI's
    /// default too); `None`: the plain grid solution.
    pub guarantee: Option<LimitGuarantee>,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            solver: SolverSettings::default(),
            guarantee: Some(LimitGuarantee::default()),
        }
    }
}

impl SolveOptions {
    /// The plain grid solution with these solver settings: limits hold at the grid only.
    pub fn plain(solver: SolverSettings) -> Self {
        SolveOptions {
            solver,
            guarantee: None,
        }
    }

    /// Guaranteed limits with these solver settings and the default [`LimitGuarantee`].
    pub fn guaranteed(solver: SolverSettings) -> Self {
        SolveOptions {
            solver,
            guarantee: Some(LimitGuarantee::default()),
        }
    }
}

/// Solves `problem`: discretizes it, runs the chosen solver and, unless `options.guarantee`
/// is `None`, tightens and re-solves until the sampled trajectory keeps every limit.
pub fn solve(problem: &Problem, options: &SolveOptions) -> Result<Solution> {
    crate::budget::check_problem_size(problem, &options.solver)?;
    let discrete = Arc::new(problem.discretize()?);
    check::check_resolution(discrete.samples())?;
    let solver = options.solver.solver();
    match &options.guarantee {
        None => Solution::solve(discrete, solver.as_ref(), None),
        Some(g) => Ok(guarantee::solve_within_limits(discrete, solver.as_ref(), g)?.0),
    }
}
