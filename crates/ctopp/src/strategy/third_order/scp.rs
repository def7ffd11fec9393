//! The sequential convex programming of formulation §8.3 on one grid: a feasible start (or a
//! given reference), then conservative programs about each iterate until the objective's
//! relative change is at most [`TOLERANCE`]. An iterate is accepted only when the exact rows
//! hold at its checked points and its objective is no higher than the last one's.

use crate::discrete::third_order::CheckedPoints;
use crate::error::Result;
use crate::model::problem::Problem;
use crate::solver::profile::Profile;
use crate::solver::settings::SolverSettings;
use crate::solver::third_order::{solve_iterate, Iterate, RateRows};

/// Relative change of the objective that ends the iteration.
pub const TOLERANCE: f64 = 1e-7;
/// Programs solved at most on one grid.
pub const MAX_ITERATIONS: usize = 60;
/// Slack of an accepted iterate's exact third-order rows (the solver's accuracy).
const ROW_SLACK: f64 = 1e-6;

/// The iterates of one grid.
#[derive(Debug, Clone)]
pub struct Scp {
    /// The last accepted iterate.
    pub best: Iterate,
    /// Objectives of the accepted iterates.
    pub objectives: Vec<f64>,
    /// Relative change at the last accepted iterate.
    pub final_change: f64,
    /// Whether it reached [`TOLERANCE`].
    pub converged: bool,
    /// Why it stopped.
    pub stop: String,
}

/// Where the iteration starts.
pub enum Start<'a> {
    /// The linear program of §8.3 with these caps `B_p` (one per checked point), screened
    /// about the second-order optimum given.
    Caps(&'a [f64], &'a Profile),
    /// A reference profile (a coarser grid's solution): its cones are the first program.
    Reference(&'a Profile),
}

/// Runs the iteration on `points` (see the module doc).
pub fn iterate(
    problem: &Problem,
    points: &CheckedPoints,
    scale: f64,
    start: Start<'_>,
    settings: &SolverSettings,
) -> Result<Scp> {
    let first = match start {
        Start::Caps(caps, second) => solve_iterate(
            problem,
            points,
            scale,
            RateRows::Start(caps, second),
            settings,
        )?,
        Start::Reference(r) => solve_iterate(problem, points, scale, RateRows::About(r), settings)?,
    };
    let mut out = Scp {
        objectives: vec![first.objective],
        best: first,
        final_change: f64::INFINITY,
        converged: false,
        stop: "iteration cap".into(),
    };
    for _ in 1..MAX_ITERATIONS {
        crate::cancel::checkpoint()?;
        let next = match solve_iterate(
            problem,
            points,
            scale,
            RateRows::About(&out.best.profile),
            settings,
        ) {
            Ok(next) => next,
            Err(e) => {
                out.stop = format!("subproblem failed: {e}");
                break;
            }
        };
        let last = out.best.objective;
        let change = (last - next.objective) / next.objective.abs().max(f64::MIN_POSITIVE);
        if change < -ROW_SLACK || excess(points, &next.profile) > ROW_SLACK {
            out.stop = "no decrease: the last program's answer was not kept".into();
            break;
        }
        if change < 0.0 {
            // a rise within the solver's accuracy: the previous, lower iterate stays
            out.final_change = change;
            out.converged = -change <= TOLERANCE;
            out.stop = if out.converged {
                "converged".into()
            } else {
                format!("stalled: the next objective rose by {:.1e} (within the solver's accuracy, {ROW_SLACK:.0e}); the previous iterate is kept", -change)
            };
            break;
        }
        out.objectives.push(next.objective);
        out.best = next;
        out.final_change = change;
        if change.abs() <= TOLERANCE {
            out.converged = true;
            out.stop = "converged".into();
            break;
        }
    }
    Ok(out)
}

/// Largest relative excess of the exact jerk and torque-rate values over their limits at
/// the checked points outside the end arcs (whose rows are exact by construction).
pub fn excess(points: &CheckedPoints, profile: &Profile) -> f64 {
    let mut worst = f64::NEG_INFINITY;
    for p in &points.points {
        if profile.is_arc(p.interval) {
            continue;
        }
        let state = profile.point_state(p.interval, p.sigma);
        for form in &p.rates {
            let value = form.value(state.da, state.a, state.b);
            worst = worst.max(value.abs() / form.limit - 1.0);
        }
    }
    worst
}
