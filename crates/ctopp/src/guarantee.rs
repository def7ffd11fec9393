//! Limits that hold on the sampled trajectory, not only at the grid.
//!
//! The discretization of SPEC §2 imposes torque and acceleration limits at interval midpoints
//! and velocity limits at grid points; in between, the exact trajectory can exceed them by
//! O(Δs). This module measures the excess with the exact model on both sides of every grid
//! point (where `s̈` jumps) and at every output sample, tightens the rows of the offending
//! intervals by that excess (through [`Constraints::tightened`], for every kind of limit
//! alike), and re-solves, for a bounded number of rounds.
//!
//! Contract: a [`DiscreteProblem`], a [`Solver`] and [`LimitGuarantee`] settings in; the
//! [`Solution`] (carrying its [`GuaranteeReport`]) and its trajectory at the guarantee's rate out.

use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::constraints::{Backoff, Constraints, LimitSet, State, Tightening};
use crate::discrete::DiscreteProblem;
use crate::error::{Error, Result};
use crate::profile::Profile;
use crate::solution::Solution;
use crate::solve::Solver;
use crate::trajectory::{LimitRatios, Trajectory};

/// Settings of the guaranteed-limits mode.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitGuarantee {
    /// Allowed relative excess over a limit (0.001 = 0.1 %).
    pub tolerance: f64,
    /// Re-solves at most.
    pub max_rounds: usize,
    /// The rate (Hz) of the samples on which the limits must hold.
    pub rate_hz: f64,
}

impl Default for LimitGuarantee {
    fn default() -> Self {
        LimitGuarantee {
            tolerance: 1e-3,
            max_rounds: 6,
            rate_hz: 1000.0,
        }
    }
}

/// What the guaranteed-limits mode did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GuaranteeReport {
    /// Whether every limit holds within the tolerance at the grid points and samples.
    pub satisfied: bool,
    /// The tolerance asked for.
    pub tolerance: f64,
    /// Re-solves done (0: the plain solution already satisfied the limits).
    pub rounds: usize,
    /// Grid points of the final solution.
    pub grid_points: usize,
    /// Whether the rounds stopped because the tightened rows became infeasible (then the last
    /// feasible solution is returned, `satisfied` is false).
    pub tightened_infeasible: bool,
    /// Largest `value/limit − 1` per limit and component over grid points and samples
    /// (≤ 0: within).
    pub max_violation: LimitRatios,
    /// Time of the plain solve, including sampling.
    #[serde(skip)]
    pub plain_time: Duration,
    /// Time of the whole guaranteed run.
    #[serde(skip)]
    pub total_time: Duration,
}

/// Solves, then tightens and re-solves until the trajectory sampled at `guarantee.rate_hz`
/// keeps every limit within `guarantee.tolerance`; returns the solution (with its
/// [`GuaranteeReport`], see [`Solution::guarantee`]) and that trajectory.
pub fn solve_within_limits(
    problem: Arc<DiscreteProblem>,
    solver: &dyn Solver,
    guarantee: &LimitGuarantee,
) -> Result<(Solution, Trajectory)> {
    let started = Instant::now();
    let mut solution = Solution::solve(problem.clone(), solver, None)?;
    let plain_solve = started.elapsed();
    let ctx = Context {
        base: problem,
        solver,
        tolerance: guarantee.tolerance,
    };
    let limits = ctx.base.limits();
    let mut backoff = Backoff::new(ctx.base.constraints());
    let within = |r: &LimitRatios| r.max() <= 1.0 + guarantee.tolerance;
    let mut rounds = 0;
    let mut stuck = false;
    // The grid check of the current solution, when it has had one.
    let mut grid_ratios: Option<LimitRatios> = None;
    // The grid phase: both sides of every grid point, where `s̈` jumps and the excess peaks;
    // the geometry is already known there, so a check costs inverse dynamics only.
    while rounds < guarantee.max_rounds {
        let ratios = ctx.check_grid_points(&solution, &mut backoff);
        if within(&ratios) {
            grid_ratios = Some(ratios);
            break;
        }
        match ctx.resolve(&backoff)? {
            Some(next) => solution = next,
            None => {
                stuck = true;
                grid_ratios = Some(ratios);
                break;
            }
        }
        rounds += 1;
    }
    // The sample phase: the trajectory at the output rate, checked as the controller sees it.
    let sampling_started = Instant::now();
    let mut trajectory = solution.trajectory(guarantee.rate_hz)?;
    let sampling = sampling_started.elapsed();
    let ratios = loop {
        let mut ratios = trajectory.limit_ratios(limits);
        ctx.check_samples(&solution, &trajectory, &mut backoff);
        let grid = match grid_ratios.take() {
            Some(g) => g,
            None => ctx.check_grid_points(&solution, &mut backoff),
        };
        ratios.merge_max(&grid);
        if within(&ratios) || stuck || rounds >= guarantee.max_rounds {
            break ratios;
        }
        match ctx.resolve(&backoff)? {
            Some(next) => solution = next,
            None => {
                stuck = true;
                continue;
            }
        }
        trajectory = solution.trajectory(guarantee.rate_hz)?;
        rounds += 1;
    };
    let report = GuaranteeReport {
        satisfied: within(&ratios),
        tolerance: guarantee.tolerance,
        rounds,
        grid_points: solution.profile().s().len(),
        tightened_infeasible: stuck,
        max_violation: ratios.shifted(1.0),
        plain_time: plain_solve + sampling,
        total_time: started.elapsed(),
    };
    Ok((solution.with_guarantee(report), trajectory))
}

/// What every re-solve needs: the untightened problem, the solver and the tolerance.
struct Context<'a> {
    base: Arc<DiscreteProblem>,
    solver: &'a dyn Solver,
    tolerance: f64,
}

impl Context<'_> {
    fn limits(&self) -> &LimitSet {
        self.base.limits()
    }

    fn rows(&self) -> &Constraints {
        self.base.constraints()
    }

    /// Re-solves with the back-off applied to the base rows; `None` if the tightened rows are
    /// infeasible (then the last solution stands, reported as not within the tolerance).
    /// Other failures are errors.
    fn resolve(&self, backoff: &Backoff) -> Result<Option<Solution>> {
        let tightened = self
            .rows()
            .tightened(backoff, self.limits(), self.tolerance);
        let problem = Arc::new(self.base.with_constraints(tightened));
        match Solution::solve(problem, self.solver, None) {
            Ok(solution) => Ok(Some(solution)),
            Err(Error::Infeasible(_) | Error::InfeasibleUnlocated { .. }) => Ok(None),
            Err(e) => Err(e),
        }
    }

    /// Violations at the output samples add to `backoff`.
    fn check_samples(&self, sol: &Solution, tr: &Trajectory, backoff: &mut Backoff) {
        let p = sol.profile();
        let intervals = p.intervals();
        let mut values = Vec::new();
        for j in 0..tr.len() {
            let k = p.s().partition_point(|&s| s <= tr.s[j]).clamp(1, intervals) - 1;
            let state = tr.state(j);
            self.limits().values_into(&state, &mut values);
            self.record(backoff, p, k, &state, &values);
        }
    }

    /// Exact values on both sides of each grid point (the end of interval k−1 and the start of
    /// interval k); violations add to `backoff`. Returns the ratios seen there.
    fn check_grid_points(&self, sol: &Solution, backoff: &mut Backoff) -> LimitRatios {
        let mut ratios = LimitRatios::zeros(self.limits());
        let (p, samples) = (sol.profile(), sol.samples());
        let robot = sol.problem().robot.as_ref();
        let n = samples.dof;
        let intervals = p.intervals();
        let (mut qd, mut qdd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut values = Vec::new();
        for k in 0..=intervals {
            let (q, dq, ddq) = (samples.q.at(k), samples.dq.at(k), samples.ddq.at(k));
            let b = p.b()[k];
            for side in [k.checked_sub(1), (k < intervals).then_some(k)]
                .into_iter()
                .flatten()
            {
                let a = p.a()[side];
                for i in 0..n {
                    qd[i] = dq[i] * b.sqrt();
                    qdd[i] = dq[i] * a + ddq[i] * b;
                }
                robot.inverse_dynamics(q, &qd, &qdd, &mut tau);
                let state = State {
                    s: samples.s[k],
                    b,
                    sd: b.sqrt(),
                    sdd: a,
                    q,
                    qd: &qd,
                    qdd: &qdd,
                    tau: &tau,
                };
                self.limits().values_into(&state, &mut values);
                self.record(backoff, p, side, &state, &values);
                ratios.observe_values(self.limits(), &values);
            }
        }
        ratios
    }

    /// Adds what `state`, a point of interval k with the limited `values` there, needs taken
    /// off to `backoff`: for each kind as its [`Tightening`] says.
    fn record(
        &self,
        backoff: &mut Backoff,
        p: &Profile,
        k: usize,
        state: &State<'_>,
        values: &[Vec<f64>],
    ) {
        let (limits, rows) = (self.limits(), self.rows());
        let (a, b_mid) = (p.a()[k], p.b_mid(k));
        for index in rows.interval_row_range(k) {
            let r = &rows.rows()[index];
            let v = values[r.source][r.component];
            let (lo, hi) = limits.get(r.source).bounds(r.component);
            let mid = r.value(a, b_mid) + r.offset;
            let above = if v > hi { v - mid } else { 0.0 };
            let below = if v < lo { mid - v } else { 0.0 };
            backoff.raise_row(index, above, below);
        }
        for index in rows.interval_cone_range(k) {
            let cone = &rows.interval_cones(k)[index - rows.interval_cone_range(k).start];
            let v = values[cone.source][cone.component];
            let (_, hi) = limits.get(cone.source).bounds(cone.component);
            if v > hi {
                backoff.raise_cone(index, v - cone.norm(a, b_mid));
            }
        }
        for (source, c) in limits.iter().enumerate() {
            if c.tightening() != Tightening::SpeedCap {
                continue;
            }
            for (i, &v) in values[source].iter().enumerate() {
                let (lo, hi) = c.bounds(i);
                if v > hi || v < lo {
                    // b is linear on the interval: capping both ends caps b at this point
                    let limit = if v > 0.0 { hi } else { lo };
                    let cap = state.b * (limit / v).powi(2);
                    backoff.cap_speed(k, cap);
                    backoff.cap_speed(k + 1, cap);
                }
            }
        }
    }
}
