//! How a solution was obtained: the reports of the strategies that produced it (sequential
//! convex programming, the guaranteed mode), carried by the [`Solution`](super::solution::Solution).

use std::time::Duration;

use crate::error::{Attempt, LimitKind};
use crate::outcome::finite_differences::DifferenceRatios;
use crate::outcome::trajectory::LimitRatios;

/// What the SCP did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ScpReport {
    /// Subproblems solved and accepted (the iterates).
    pub iterations: usize,
    /// Duration of each accepted iterate (non-increasing for a time-only objective).
    pub durations: Vec<f64>,
    /// Objective (`T + γ₁·energy + γ₂·variation`, friction torque included) of each accepted
    /// iterate (non-increasing; the durations for a time-only objective).
    pub objectives: Vec<f64>,
    /// Relative change of the objective in the last iteration, `(J_{j−1} − J_j)/J_j` (negative
    /// when the last subproblem came back worse, by its solver's tolerance or gap, and was not
    /// accepted).
    pub final_change: f64,
    /// Whether the relative change fell to the tolerance.
    pub converged: bool,
    /// Why it stopped: `"converged"`, `"iteration cap"`, `"no decrease …"` or
    /// `"subproblem failed: …"` (the last accepted iterate stands, feasible).
    pub stop: String,
    /// Largest `value/limit − 1` of the true (nonlinear) limits at the interval midpoints over
    /// every accepted iterate (≤ 0: all hold).
    pub max_violation: f64,
    /// Times the first reference was shrunk towards rest before the first subproblem was
    /// feasible.
    pub start_shrinks: usize,
    /// Time of the whole SCP.
    #[serde(skip)]
    pub solve_time: Duration,
}

/// The largest checked value: where, which limit, and its `value/limit`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Worst {
    /// Path parameter.
    pub s: f64,
    /// The kind of limit.
    pub limit: LimitKind,
    /// Its component (the joint, for joint limits).
    pub component: usize,
    /// A name for the component ("joint 2").
    pub name: String,
    /// `value/limit`.
    pub ratio: f64,
}

/// What the guaranteed-limits mode did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GuaranteeReport {
    /// The tolerance asked for.
    pub tolerance: f64,
    /// Every solve that ran, round by round (each [`Attempt::round`]), fallbacks included.
    pub solves: Vec<Attempt>,
    /// Re-solves done after the first solve.
    pub rounds: usize,
    /// Grid points of the problem as given.
    pub initial_points: usize,
    /// Grid points of the final solution.
    pub grid_points: usize,
    /// Exact end-point rows added by the refinement.
    pub end_point_rows: usize,
    /// Whether rows had to be tightened (the refinement budget ran out).
    pub tightened: bool,
    /// Whether tightened rows became infeasible (the solution before stands).
    pub tightened_infeasible: bool,
    /// Largest `value/limit − 1` per limit and component over grid points and samples
    /// (≤ 0: within).
    pub max_violation: LimitRatios,
    /// Per joint, the largest use of the velocity and acceleration limits by the backward
    /// differences of the output samples' positions (what a position controller computes;
    /// 1 = on the limit; windows reaching past an end with a non-zero speed left out).
    pub differences: DifferenceRatios,
    /// The largest checked value.
    pub worst: Option<Worst>,
    /// Relative change of the duration in the last round: an estimate of the distance to the
    /// converged optimum (0 after a single solve).
    pub last_change: f64,
    /// Time of the first solve, including its checks.
    #[serde(skip)]
    pub plain_time: Duration,
    /// Time of the whole guaranteed run.
    #[serde(skip)]
    pub total_time: Duration,
}

/// What the third-order solve did (jerk and torque-rate limits, formulation §8): the
/// sequential convex programming on each grid, and the limits on the samples.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ThirdOrderReport {
    /// Programs solved and accepted over all rounds (the feasible start included).
    pub iterations: usize,
    /// Accepted iterates of each round (the first round's first is the feasible start).
    pub iterations_per_round: Vec<usize>,
    /// The program's objective at each accepted iterate of the last round (non-increasing).
    pub objectives: Vec<f64>,
    /// Relative change of the objective at the last iterate.
    pub final_change: f64,
    /// Whether the last round's change fell to the tolerance (1e-7).
    pub converged: bool,
    /// Why the last round stopped.
    pub stop: String,
    /// Duration of the second-order optimum on the first grid (no jerk or torque-rate limit):
    /// what the third-order limits cost.
    pub second_order_duration: f64,
    /// Largest `|q⃛ᵢ|/Jᵢ` per joint over the samples and the checked points (empty without).
    pub jerk_ratio: Vec<f64>,
    /// Largest `|τ̇ᵢ|/Rᵢ` per joint (empty without).
    pub torque_rate_ratio: Vec<f64>,
    /// Largest use of the velocity, acceleration and jerk limits by the backward differences
    /// of the sampled positions, as a position controller computes them.
    pub differences: DifferenceRatios,
    /// Time of the whole third-order solve.
    #[serde(skip)]
    pub solve_time: Duration,
}
