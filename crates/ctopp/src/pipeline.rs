//! Layer 6, the one pipeline: [`run`] checks a problem's size and resolution, discretizes it,
//! runs the chosen solver (with its fallbacks) and, unless asked for the plain grid solution,
//! the guaranteed mode; it returns the solution and its trajectory at the output rate. The CLI
//! and the Python package both call it, so a problem gets the same answer, status and error
//! from either.

use std::sync::Arc;

use crate::cancel::Cancel;

use crate::discrete::problem::DiscreteProblem;
use crate::error::{Error, InfeasibleAt, Result, StartSpeedBound};
use crate::model::problem::Problem;
use crate::outcome::solution::Solution;
use crate::outcome::trajectory::Trajectory;
use crate::solver::budget::check_problem_size;
use crate::solver::check::{advice, check_resolution_at};
use crate::solver::settings::SolverSettings;
use crate::strategy::guarantee::{solve_within_limits, LimitGuarantee};
use crate::strategy::scp::solve_discrete;
use crate::strategy::third_order::solve_third_order;

/// Highest output rate accepted (a controller rate of 1 MHz already is an extreme).
pub const MAX_RATE_HZ: f64 = 1e6;

/// What [`run`] does: which solver, whether the limits must hold on the sampled trajectory
/// (the default) or only at the grid, and the rate of the trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveOptions {
    /// The solver and its settings.
    pub solver: SolverSettings,
    /// `Some`: refine (and as a last resort tighten) until the trajectory keeps every limit;
    /// `None`: the plain grid solution.
    pub guarantee: Option<LimitGuarantee>,
    /// Rate (Hz) of the trajectory returned; the guaranteed mode holds the limits on it.
    pub rate_hz: f64,
    /// Set from another thread, it makes the solve return [`Error::Cancelled`] at its next
    /// check (between rounds and iterations; [`crate::cancel`]).
    pub cancel: Cancel,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            solver: SolverSettings::default(),
            guarantee: Some(LimitGuarantee::default()),
            rate_hz: 1000.0,
            cancel: Cancel::default(),
        }
    }
}

impl SolveOptions {
    /// The plain grid solution with these solver settings: limits hold at the grid only.
    pub fn plain(solver: SolverSettings) -> Self {
        SolveOptions {
            solver,
            guarantee: None,
            ..SolveOptions::default()
        }
    }

    /// Guaranteed limits with these solver settings and the default [`LimitGuarantee`].
    pub fn guaranteed(solver: SolverSettings) -> Self {
        SolveOptions {
            solver,
            ..SolveOptions::default()
        }
    }
}

/// A solved problem: the solution and its trajectory sampled at [`SolveOptions::rate_hz`].
#[derive(Debug, Clone)]
pub struct Run {
    /// The solution (profile, reports, the discretized problem it solves).
    pub solution: Solution,
    /// Its trajectory at the output rate, with exact dynamics at every sample.
    pub trajectory: Trajectory,
}

/// Most solves spent checking a start-speed bound before it is suggested.
const START_SPEED_CHECKS: usize = 4;

/// Solves `problem` as `options` say; see the module doc. A start speed that the limits
/// refuse gets a bound that a solve from it in the same mode confirms
/// ([`checked_start_speed`]).
pub fn run(problem: &Problem, options: &SolveOptions) -> Result<Run> {
    let _installed = options.cancel.install();
    crate::cancel::checkpoint()?;
    match run_once(problem, options) {
        Err(Error::Infeasible(at)) if at.start_speed.is_some() => {
            Err(Error::Infeasible(checked_start_speed(problem, options, at)))
        }
        other => other,
    }
}

/// The start-speed bound of `at`, solved from in the same mode: the guaranteed mode's exact
/// end-point rows near `s = 0` can lower the plain grid's bound (and only a solve finds the
/// rows), so a failure from a tighter bound moves the suggestion there, up to
/// [`START_SPEED_CHECKS`] solves. The bound is marked verified once a solve from it succeeds.
fn checked_start_speed(
    problem: &Problem,
    options: &SolveOptions,
    mut at: InfeasibleAt,
) -> InfeasibleAt {
    let mut trial = problem.clone();
    for _ in 0..START_SPEED_CHECKS {
        let Some(mut bound) = at.start_speed.take() else {
            break;
        };
        trial.boundary.start_speed = bound.bound;
        let next = match run_once(&trial, options) {
            Ok(_) => {
                bound.verified = true;
                at.detail = bound.detail();
                at.start_speed = Some(bound);
                return at;
            }
            Err(Error::Infeasible(next)) => next,
            Err(Error::Cancelled) => return at_cancelled(at, bound),
            Err(_) => {
                at.start_speed = Some(bound);
                break;
            }
        };
        match next.start_speed {
            Some(tighter) if tighter.too_high == bound.too_high && tighter.bound != bound.bound => {
                bound = StartSpeedBound {
                    given: bound.given,
                    ..tighter
                };
                at.joint = next.joint;
                at.detail = bound.detail();
                at.start_speed = Some(bound);
            }
            _ => {
                at.start_speed = Some(bound);
                break;
            }
        }
    }
    at.detail
        .push_str(" (not confirmed: no solve from it in this mode succeeded)");
    at
}

/// `at` with its unchecked bound, when the check was cancelled.
fn at_cancelled(mut at: InfeasibleAt, bound: StartSpeedBound) -> InfeasibleAt {
    at.start_speed = Some(bound);
    at.detail
        .push_str(" (not confirmed: the check was cancelled)");
    at
}

/// [`run`] without the start-speed check.
fn run_once(problem: &Problem, options: &SolveOptions) -> Result<Run> {
    check_rate(options.rate_hz)?;
    let problem = &match &options.guarantee {
        Some(g) => problem.with_features_on_grid(g.max_points)?,
        None => problem.clone(), // the plain grid solution is the given grid's
    };
    check_problem_size(problem, &options.solver)?;
    if problem.limits.has_third_order() {
        let (solution, trajectory) = solve_third_order(
            problem,
            &options.solver,
            options.guarantee.as_ref(),
            options.rate_hz,
        )?;
        return Ok(Run {
            solution,
            trajectory,
        });
    }
    let discrete = Arc::new(DiscreteProblem::from_problem(problem)?);
    check_resolution_at(discrete.samples(), &problem.path.breakpoints())?;
    let solver = options.solver.solver();
    let solved = match &options.guarantee {
        Some(g) => solve_within_limits(discrete.clone(), solver.as_ref(), g, options.rate_hz),
        None => solve_discrete(discrete.clone(), solver.as_ref(), None).and_then(|solution| {
            let trajectory = solution.trajectory(options.rate_hz)?;
            Ok((solution, trajectory))
        }),
    };
    let (solution, trajectory) = solved
        .map_err(|e| with_likely_cause(e, &discrete))
        .map_err(|e| with_standstill_end(e, problem))?;
    Ok(Run {
        solution,
        trajectory,
    })
}

/// [`run`]'s solution alone.
pub fn solve(problem: &Problem, options: &SolveOptions) -> Result<Solution> {
    Ok(run(problem, options)?.solution)
}

/// A solver that stopped without a certificate says nothing about the input: add the likely
/// cause from the problem's rows (scaling, grid size).
fn with_likely_cause(e: Error, discrete: &DiscreteProblem) -> Error {
    match e {
        Error::SolverFailed {
            solver,
            status,
            iterations,
            likely_cause: None,
        } => Error::SolverFailed {
            solver,
            status,
            iterations,
            likely_cause: Some(advice(discrete.constraints())),
        },
        other => other,
    }
}

/// Worst excesses this close to an end are blamed on the end (in `s`).
const END_ZONE: f64 = 0.02;

/// Limits that cannot be held next to an end at rest where the path stands still to second
/// order (`q' = q'' = 0`, a clamped quintic's end): without a jerk limit the fastest `ṡ` grows
/// without bound towards it while `ṡ = 0` is imposed (docs/limits-and-guarantees.md), so no
/// grid or round helps. Says so, and what does.
fn with_standstill_end(e: Error, problem: &Problem) -> Error {
    let Error::LimitsNotHeld {
        worst: Some(worst), ..
    } = &e
    else {
        return e;
    };
    let b = &problem.boundary;
    let end = if worst.s <= END_ZONE && b.start_speed == 0.0 {
        0.0
    } else if worst.s >= 1.0 - END_ZONE && b.end_speed == 0.0 {
        1.0
    } else {
        return e;
    };
    if !stands_still_to_second_order(problem, end) {
        return e;
    }
    Error::invalid(
        "path.ends",
        format!(
            "the limits do not hold within the tolerance next to the end at s = {end} ({worst}), and more rounds or grid points would not help: the path stands still to second order there (q' = q'' = 0 for every joint, as at a clamped quintic's end), so without a jerk limit the fastest ṡ grows without bound towards it while ṡ = 0 is imposed; add jerk limits ([limits] jerk, which make s̈ continuous), use a cubic spline or other ends, or take the plain grid solution"
        ),
    )
}

/// Whether every joint's `q'` and `q''` vanish at `end` (against `q'` at mid-path).
fn stands_still_to_second_order(problem: &Problem, end: f64) -> bool {
    let n = problem.path.dof();
    let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    if problem.path.eval(0.5, &mut q, &mut dq, &mut ddq).is_err() {
        return false;
    }
    let scale = dq.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-12);
    if problem.path.eval(end, &mut q, &mut dq, &mut ddq).is_err() {
        return false;
    }
    let tiny = |v: &[f64]| v.iter().all(|x| x.abs() <= 1e-9 * scale);
    tiny(&dq) && tiny(&ddq)
}

fn check_rate(rate_hz: f64) -> Result<()> {
    if rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= MAX_RATE_HZ {
        return Ok(());
    }
    Err(Error::invalid(
        "rate_hz",
        format!(
            "the output rate must be a positive number of Hz up to {MAX_RATE_HZ:e}, got {rate_hz}"
        ),
    ))
}
