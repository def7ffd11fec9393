//! Solvers behind one interface: each turns constraint rows (and, for the SOCP, the
//! objective's torque data) into a [`Profile`] with a [`SolverReport`].

pub mod ipm;
pub mod reach;
pub mod socp;

use std::time::Duration;

use crate::constraints::Constraints;
use crate::error::{Error, Result};
use crate::problem::{Limits, Objective};
use crate::profile::Profile;
use crate::samples::PathSamples;

/// Which solver to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SolverChoice {
    /// The reachability solver for time-only objectives, the SOCP otherwise.
    #[default]
    Auto,
    /// The convex program of SPEC §2 solved by Clarabel (any objective).
    Socp,
    /// Reachability analysis (time-only objectives).
    Reachability,
}

/// Solver settings, with defaults that suit the problems ctopp builds.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverSettings {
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

/// How a solve ended; failures are errors, so a profile always comes with one of these.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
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
    pub primal_objective: f64,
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
    /// `"socp"` (Clarabel) or `"reachability"`. For reachability the certificate's "dual"
    /// objective is a lower bound on the optimal duration and `dual_residual` is 0.
    pub solver: &'static str,
    pub status: SolveStatus,
    pub iterations: u32,
    pub certificate: Option<Certificate>,
    #[serde(skip)]
    pub solve_time: Duration,
}

/// Under `Auto`, the reachability result is kept when its certified relative gap (duration over
/// a lower bound on the optimum, see [`reach`]) is at most this; otherwise the SOCP runs.
pub const AUTO_MAX_GAP: f64 = 1e-3;

/// Runs the chosen solver on the discretized problem.
///
/// `Auto` runs reachability for time-only objectives and falls back to the SOCP when the
/// reachability gap certificate exceeds [`AUTO_MAX_GAP`]; infeasibility reported by the SOCP
/// is located by the reachability backward pass.
pub fn solve_profile(
    samples: &PathSamples,
    constraints: &Constraints,
    objective: &Objective,
    limits: &Limits,
    settings: &SolverSettings,
) -> Result<(Profile, SolverReport)> {
    match settings.solver {
        SolverChoice::Socp => solve_socp(samples, constraints, objective, limits, settings),
        SolverChoice::Reachability if !objective.is_time_only() => Err(Error::invalid(
            "solver",
            "the reachability solver minimises time only; use solver \"socp\" (or \"auto\") for energy or torque-variation weights",
        )),
        SolverChoice::Reachability => reach::solve(constraints),
        SolverChoice::Auto if !objective.is_time_only() => {
            solve_socp(samples, constraints, objective, limits, settings)
        }
        SolverChoice::Auto => {
            let (profile, report) = reach::solve(constraints)?;
            let gap = report.certificate.map_or(f64::INFINITY, |c| c.relative_gap);
            if gap <= AUTO_MAX_GAP {
                Ok((profile, report))
            } else {
                solve_socp(samples, constraints, objective, limits, settings)
            }
        }
    }
}

/// The SOCP, with infeasibility located by the reachability backward pass.
fn solve_socp(
    samples: &PathSamples,
    constraints: &Constraints,
    objective: &Objective,
    limits: &Limits,
    settings: &SolverSettings,
) -> Result<(Profile, SolverReport)> {
    socp::solve(samples, constraints, objective, limits, settings)
        .map_err(|e| locate_infeasibility(e, constraints))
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
