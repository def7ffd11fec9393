//! Limits that hold on the sampled trajectory, not only at the grid: refine first, tighten last.
//!
//! The discretization of formulation §2 imposes torque and acceleration limits at interval midpoints
//! and caps at grid points; in between, the exact trajectory can exceed them. Each round solves
//! on the current grid and checks the exact model on both sides of every grid point (where `s̈`
//! jumps) and, once those hold, at every interval's midpoint (kinds capped only at grid
//! points) and every output sample:
//! - a limit used beyond `1 − ROW_MARGIN` on either side of a grid point gets the exact
//!   end-point rows of both sides ([`refine::end_point_rows`], allowing `ROW_ALLOWANCE` of the
//!   tolerance); the margin is wide so that the next solution mostly finds its rows there;
//! - an interval whose interior exceeds the tolerance is split by the O(Δs²) model of the
//!   excess;
//! - the saw-tooth of a piecewise-constant `s̈` costs time where the end-point rows bind: on
//!   the first solution, intervals are halved where that gains the most predicted time per
//!   added point, down to a predicted loss of `LOSS_BUDGET`; if the duration then grew by
//!   more than `LOSS_LIMIT`, the plan is continued once with the model scaled by the measured
//!   growth;
//! - path ends where `q' = 0` are graded from the start, zero-speed ends whose first interval
//!   is not held by its rows after the first solve, and the path's breakpoints (spline knots)
//!   become grid points ([`LimitGuarantee::max_points`] bounds the grid; refined grids keep
//!   every old point, and only new points are evaluated).
//!
//! When the grid budget or the rounds run out with a limit still exceeded, the rows of the last
//! grid are tightened by the measured excess ([`Constraints::tightened`](crate::discrete::constraints::Constraints::tightened)) as a last resort, and
//! the report says so; if even that fails the result is [`Error::LimitsNotHeld`], naming the
//! limit, where, and what to change.
//!
//! Contract: a [`DiscreteProblem`], a [`Solver`] and [`LimitGuarantee`] settings in; the
//! [`Solution`] (carrying its [`GuaranteeReport`]) and its trajectory at the guarantee's rate out.

use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::discrete::constraints::{range_ratio, Backoff, LimitSet, State, Tightening};
use crate::discrete::problem::DiscreteProblem;
use crate::discrete::samples::PathSamples;
use crate::error::{Attempt, Error, Result};
use crate::model::grid::Grid;
use crate::model::problem::Problem;
use crate::outcome::finite_differences::DifferenceRatios;
use crate::outcome::report::{GuaranteeReport, Worst};
use crate::outcome::solution::Solution;
use crate::outcome::trajectory::{LimitRatios, Trajectory};
use crate::solver::interface::Solver;
use crate::solver::profile::Profile;
use crate::strategy::refine::{self, at_rest, End, GridCoefficients, Marks, Motion};

mod checks;
mod differences;
mod interior;
mod regrid;
mod run;
mod tighten;

use tighten::{interpolated, not_held, relative_change};

/// Settings of the guaranteed-limits mode.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitGuarantee {
    /// Allowed relative excess over a limit (0.001 = 0.1 %).
    pub tolerance: f64,
    /// Solves at most, the first included: the refinement uses all but the last two, which are
    /// kept for tightening rows should the refinement not get within the tolerance.
    pub max_rounds: usize,
    /// The refined grid never has more points than this (`[grid] max_points`).
    pub max_points: usize,
}

impl Default for LimitGuarantee {
    fn default() -> Self {
        LimitGuarantee {
            tolerance: 1e-3,
            max_rounds: 8,
            max_points: 100_001,
        }
    }
}

/// End-point rows are added where a limit is used beyond `1 − ROW_MARGIN` at a grid point
/// (wide enough that the rows the next solution binds are mostly there already: each round
/// costs a solve).
const ROW_MARGIN: f64 = 1.5e-2;
/// ... and allow this fraction of the tolerance (the rest is left for the interiors).
const ROW_ALLOWANCE: f64 = 0.75;
/// Interior excesses beyond this fraction of the tolerance split their interval.
const SPLIT_AT: f64 = 0.9;
/// The saw-tooth splits aim at a predicted time loss below this fraction of the duration.
const LOSS_BUDGET: f64 = 4.5e-4;
/// Most pieces a saw-tooth split cuts an interval into in one round.
const MAX_SAW_PIECES: u32 = 8;
/// A duration growth since the first solve beyond this fraction re-plans the saw-tooth splits…
const LOSS_LIMIT: f64 = 4e-4;
/// … for a loss of this fraction, with the model scaled by the measured-to-predicted ratio.
const LOSS_RETRY: f64 = 2.5e-4;
/// Solves of `max_rounds` kept for the last resort, tightening.
const TIGHTENING_ROUNDS: usize = 2;
/// Path breakpoints get grid points if there is at most one per this many intervals.
const MAX_BREAKPOINTS_PER: usize = 4;
/// A breakpoint closer than this fraction of its interval's width to a grid point is left.
const BREAK_SNAP: f64 = 0.05;
/// A zero-speed path end whose interval's rows are all used below `1 −` this is graded.
const SLOW_END_MARGIN: f64 = 0.05;
/// The first and last interval at a path end with `q' = 0`, relative to their initial width.
const END_GRADING: f64 = 1.0 / 64.0;

/// Solves, refines (and as a last resort tightens) until the trajectory sampled at
/// `rate_hz` keeps every limit within `guarantee.tolerance`; returns the solution
/// (with its [`GuaranteeReport`], see [`Solution::guarantee`]) and that trajectory, or
/// [`Error::LimitsNotHeld`].
pub fn solve_within_limits(
    problem: Arc<DiscreteProblem>,
    solver: &dyn Solver,
    guarantee: &LimitGuarantee,
    rate_hz: f64,
) -> Result<(Solution, Trajectory)> {
    check_settings(guarantee)?;
    let started = Instant::now();
    let mut run = Run::new(problem, guarantee, rate_hz, true)?;
    let mut reference: Option<Profile> = None;
    let mut first_time = None;
    let (solution, trajectory, findings) = loop {
        crate::cancel::checkpoint()?;
        let discrete = run.discrete()?;
        let solution = solve_round(discrete, solver, reference.as_ref())?;
        run.record(&solution);
        let mut found = run.check_grid(solution.profile());
        let new_rows = run.add_rows(&mut found);
        let grid_holds = found.worst_ratio() <= 1.0 + SPLIT_AT * guarantee.tolerance;
        let last = run.durations.len() >= refine_rounds(guarantee);
        let trajectory = if grid_holds || last {
            let tr = solution.trajectory(run.rate_hz)?;
            run.check_all(&solution, &tr, &mut found)?;
            Some(tr)
        } else {
            None
        };
        first_time.get_or_insert_with(|| started.elapsed());
        let next = run.next_grid(&solution, &found);
        let over_budget = next
            .as_ref()
            .is_some_and(|p| p.len() > guarantee.max_points);
        run.budget_hit |= over_budget;
        match trajectory {
            Some(tr) if (next.is_none() && new_rows == 0) || over_budget || last => {
                break (solution, tr, found)
            }
            Some(tr) if next.is_none() && found.within(guarantee.tolerance) => {
                break (solution, tr, found)
            }
            _ => {}
        }
        reference = match &next {
            Some(points) => Some(interpolated(solution.profile(), points)?),
            None => Some(solution.profile().clone()),
        };
        run.advance(&solution, next)?;
    };
    let before = run.durations.len();
    let (solution, trajectory, findings) = run.tighten(solution, trajectory, findings, solver)?;
    let tightened = run.durations.len() > before;
    finish(
        &run, solution, trajectory, findings, tightened, first_time, started,
    )
}

/// The report, or [`Error::LimitsNotHeld`] if the last check failed.
fn finish(
    run: &Run<'_>,
    solution: Solution,
    trajectory: Trajectory,
    findings: Findings,
    tightened: bool,
    first_time: Option<Duration>,
    started: Instant,
) -> Result<(Solution, Trajectory)> {
    let g = run.guarantee;
    if !findings.within(g.tolerance) {
        return Err(not_held(run, &findings, tightened));
    }
    let report = GuaranteeReport {
        tolerance: g.tolerance,
        solves: run.solves.clone(),
        rounds: run.durations.len() - 1,
        initial_points: run.initial_points,
        grid_points: solution.profile().s().len(),
        end_point_rows: run.exact.rows,
        tightened,
        tightened_infeasible: run.tightened_infeasible,
        max_violation: findings.ratios.shifted(1.0),
        differences: findings.differences,
        worst: findings.worst,
        last_change: relative_change(&run.durations),
        plain_time: first_time.unwrap_or_default(),
        total_time: started.elapsed(),
    };
    Ok((solution.with_guarantee(report), trajectory))
}

/// The guaranteed mode as it was before refinement, for comparison: the rows of the given grid
/// tightened by the measured excess and re-solved, up to `max_rounds` solves.
pub fn solve_by_tightening(
    problem: Arc<DiscreteProblem>,
    solver: &dyn Solver,
    guarantee: &LimitGuarantee,
    rate_hz: f64,
) -> Result<(Solution, Trajectory)> {
    check_settings(guarantee)?;
    let started = Instant::now();
    let mut run = Run::new(problem, guarantee, rate_hz, false)?;
    let solution = crate::strategy::scp::solve_discrete(run.discrete()?, solver, None)?;
    run.record(&solution);
    let trajectory = solution.trajectory(run.rate_hz)?;
    let mut found = run.check_grid(solution.profile());
    run.check_all(&solution, &trajectory, &mut found)?;
    let first_time = Some(started.elapsed());
    let (solution, trajectory, found) = run.tighten(solution, trajectory, found, solver)?;
    let tightened = run.durations.len() > 1;
    finish(
        &run, solution, trajectory, found, tightened, first_time, started,
    )
}

/// One refinement round's solve, the previous round's profile as the reference (the solver's
/// fallbacks, [`crate::solver::fallback`], retry without it should it fail).
fn solve_round(
    discrete: Arc<DiscreteProblem>,
    solver: &dyn Solver,
    reference: Option<&Profile>,
) -> Result<Solution> {
    crate::strategy::scp::solve_discrete(discrete, solver, reference)
}

/// Solves the refinement may use: all but [`TIGHTENING_ROUNDS`] of `max_rounds` (at least one).
fn refine_rounds(g: &LimitGuarantee) -> usize {
    g.max_rounds.saturating_sub(TIGHTENING_ROUNDS).max(1)
}

fn check_settings(g: &LimitGuarantee) -> Result<()> {
    if !(g.tolerance.is_finite() && g.tolerance > 0.0 && g.tolerance < 0.5) {
        return Err(Error::invalid(
            "guarantee.tolerance",
            format!("must be in (0, 0.5), got {}", g.tolerance),
        ));
    }
    if g.max_rounds == 0 || g.max_rounds > 100 {
        return Err(Error::invalid(
            "guarantee.max_rounds",
            format!("must be 1 … 100, got {}", g.max_rounds),
        ));
    }
    if g.max_points > crate::model::grid::MAX_GRID_POINTS {
        return Err(Error::invalid(
            "grid.max_points",
            format!(
                "{} is more than the {} points supported",
                g.max_points,
                crate::model::grid::MAX_GRID_POINTS
            ),
        ));
    }
    Ok(())
}

/// An exact row component: grid point (its `s` as bits, kept exactly by refinement),
/// constraint index in the limit set, component. It gets a row on both sides of the point
/// (a limit that binds on one side of a grid point comes near it on the other side too).
type RowKey = (u64, usize, usize);

/// The exact row components, sorted and without duplicates (so the rows' order, and the
/// result, do not depend on the order they were found in).
#[derive(Debug, Default)]
struct ExactRows {
    keys: Vec<RowKey>,
    /// Rows built from them on the current grid (two per key but at the path ends).
    rows: usize,
}

/// The state of the refinement across rounds.
struct Run<'a> {
    base: Arc<DiscreteProblem>,
    guarantee: &'a LimitGuarantee,
    /// The rate (Hz) of the samples on which the limits must hold.
    rate_hz: f64,
    /// The current grid's samples and grid-point coefficients.
    samples: Arc<PathSamples>,
    coefficients: Arc<GridCoefficients>,
    /// Whether `samples` is still the given problem's (no refinement yet).
    original: bool,
    exact: ExactRows,
    durations: Vec<f64>,
    /// Every solve that ran, by round.
    solves: Vec<Attempt>,
    initial_points: usize,
    /// The discretized problem of the current round.
    current: Option<Arc<DiscreteProblem>>,
    /// Whether a refinement was refused for passing `max_points`.
    budget_hit: bool,
    /// Whether tightened rows became infeasible.
    tightened_infeasible: bool,
    /// Whether the path ends with `q' = 0` at its start and at its end.
    rest_ends: (bool, bool),
    /// The first round's saw-tooth splits, for a second, calibrated pass.
    saw: Option<SawPlan>,
}

/// The saw-tooth splits planned on the first round's solution: its grid, per interval the time,
/// the end excess and the piece count chosen, and the loss predicted for what is left.
struct SawPlan {
    /// The time lost per unit of relative load given up: ½ for values ∝ ṡ² (they come back
    /// by e when ṡ drops by e/2), 1 with a part ∝ ṡ (viscous friction, torque–speed, power).
    slow: f64,
    grid: Vec<f64>,
    dt: Vec<f64>,
    excess: Vec<f64>,
    skip: Vec<bool>,
    pieces: Vec<u32>,
    predicted: f64,
    /// Whether the calibrated second pass has been made.
    recalibrated: bool,
}

/// Where the current solution is exceeded.
struct Findings {
    ratios: LimitRatios,
    worst: Option<Worst>,
    /// Limits near or over their bound at a grid point.
    rows: Vec<RowKey>,
    /// Intervals whose interior exceeds a limit, with the largest excess.
    splits: Vec<(usize, f64)>,
    /// Per interval, the largest excess at its two ends.
    end_excess: Vec<f64>,
    /// The backward differences of the output samples' positions against the limits.
    differences: DifferenceRatios,
    /// Interval bounds beyond their limit, for the tightening.
    interior: Vec<InteriorExcess>,
}

/// An interval bound beyond its limit: interval, constraint index in the set, component, the
/// value the bound stands for, and the bound's ratio.
#[derive(Debug, Clone, Copy)]
struct InteriorExcess {
    k: usize,
    source: usize,
    component: usize,
    value: f64,
    ratio: f64,
}

/// Reusable buffers for the ratios of every constraint of a set at one state.
struct RatioBuffer {
    values: Vec<Vec<f64>>,
}

/// A loss, ordered for the heap (losses are finite and ≥ 0).
#[derive(Debug, Clone, Copy)]
struct Ordered(f64);
