//! Limits that hold on the sampled trajectory, not only at the grid.
//!
//! The discretization of SPEC §2 imposes torque and acceleration limits at interval midpoints
//! and velocity limits at grid points; in between, the exact trajectory can exceed them by
//! O(Δs). This module measures the excess with the exact model on both sides of every grid
//! point (where `s̈` jumps) and at every output sample, tightens the rows of the offending
//! intervals by that excess, and re-solves, for a bounded number of rounds.

use std::time::{Duration, Instant};

use crate::constraints::Constraints;
use crate::error::{LimitKind, Result};
use crate::problem::{Limits, Problem};
use crate::solve::SolverSettings;
use crate::trajectory::{LimitRatios, Trajectory};
use crate::{solve, solve_rows, Solution};

/// Settings of the guaranteed-limits mode.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitGuarantee {
    /// Allowed relative excess over a limit (0.001 = 0.1 %).
    pub tolerance: f64,
    /// Re-solves at most.
    pub max_rounds: usize,
}

impl Default for LimitGuarantee {
    fn default() -> Self {
        LimitGuarantee {
            tolerance: 1e-3,
            max_rounds: 6,
        }
    }
}

/// What the guaranteed-limits mode did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GuaranteeReport {
    /// Whether every limit holds within the tolerance at the grid points and samples.
    pub satisfied: bool,
    pub tolerance: f64,
    /// Re-solves done (0: the plain solution already satisfied the limits).
    pub rounds: usize,
    pub grid_points: usize,
    /// Largest `value/limit − 1` per joint over grid points and samples (≤ 0: within).
    pub max_violation: LimitRatios,
    /// Time of the plain solve and of the whole guaranteed run, including sampling.
    #[serde(skip)]
    pub plain_time: Duration,
    #[serde(skip)]
    pub total_time: Duration,
}

/// How much to take off each row, from the deviations measured so far (kept as maxima
/// across rounds, so the tightening never loosens).
#[derive(Debug, Clone)]
struct Backoff {
    /// Per interval and joint: deviation of a violating check point above / below the row's
    /// midpoint value, for torque and acceleration rows.
    torque: Vec<(f64, f64)>,
    acceleration: Vec<(f64, f64)>,
    /// Per grid point: a cap on `b` that keeps every checked joint velocity within its limit.
    b_cap: Vec<f64>,
}

impl Backoff {
    fn new(intervals: usize, dof: usize) -> Self {
        Backoff {
            torque: vec![(0.0, 0.0); intervals * dof],
            acceleration: vec![(0.0, 0.0); intervals * dof],
            b_cap: vec![f64::INFINITY; intervals + 1],
        }
    }
}

/// Solves, then tightens and re-solves until the sampled trajectory keeps every limit within
/// `guarantee.tolerance`; returns the solution, its trajectory at `rate_hz`, and a report.
pub fn solve_within_limits(
    problem: &Problem,
    settings: &SolverSettings,
    guarantee: &LimitGuarantee,
    rate_hz: f64,
) -> Result<(Solution, Trajectory, GuaranteeReport)> {
    let started = Instant::now();
    let mut solution = solve(problem, settings)?;
    let plain_solve = started.elapsed();
    let ctx = Context {
        problem,
        settings,
        base: solution.constraints.clone(),
        tolerance: guarantee.tolerance,
    };
    let mut backoff = Backoff::new(ctx.base.intervals(), problem.robot.dof());
    let within = |r: &LimitRatios| max_ratio(r) <= 1.0 + guarantee.tolerance;
    let mut rounds = 0;
    let mut stuck = false;
    // The grid check of the current solution, when it has had one.
    let mut grid_ratios: Option<LimitRatios> = None;
    // The grid phase: both sides of every grid point, where `s̈` jumps and the excess peaks;
    // the geometry is already known there, so a check costs inverse dynamics only.
    while rounds < guarantee.max_rounds {
        let mut ratios = empty_ratios(&problem.limits);
        check_grid_points(problem, &solution, &mut backoff, &mut ratios);
        if within(&ratios) {
            grid_ratios = Some(ratios);
            break;
        }
        match resolve(&ctx, &solution, &backoff) {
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
    let mut trajectory = solution.trajectory(problem, rate_hz)?;
    let sampling = sampling_started.elapsed();
    let ratios = loop {
        let mut ratios = trajectory.limit_ratios(&problem.limits);
        check_samples(problem, &solution, &trajectory, &mut backoff);
        let grid = grid_ratios.take().unwrap_or_else(|| {
            let mut g = empty_ratios(&problem.limits);
            check_grid_points(problem, &solution, &mut backoff, &mut g);
            g
        });
        merge_max(&mut ratios, &grid);
        if within(&ratios) || stuck || rounds >= guarantee.max_rounds {
            break ratios;
        }
        match resolve(&ctx, &solution, &backoff) {
            Some(next) => solution = next,
            None => {
                stuck = true;
                continue;
            }
        }
        trajectory = solution.trajectory(problem, rate_hz)?;
        rounds += 1;
    };
    let report = GuaranteeReport {
        satisfied: within(&ratios),
        tolerance: guarantee.tolerance,
        rounds,
        grid_points: solution.profile.s.len(),
        max_violation: LimitRatios {
            torque: ratios.torque.iter().map(|r| r - 1.0).collect(),
            velocity: ratios.velocity.map(|v| v.iter().map(|r| r - 1.0).collect()),
            acceleration: ratios
                .acceleration
                .map(|v| v.iter().map(|r| r - 1.0).collect()),
        },
        plain_time: plain_solve + sampling,
        total_time: started.elapsed(),
    };
    Ok((solution, trajectory, report))
}

/// What every re-solve needs: the problem, the settings and the untightened rows.
struct Context<'a> {
    problem: &'a Problem,
    settings: &'a SolverSettings,
    base: Constraints,
    tolerance: f64,
}

/// Re-solves with the back-off applied to the base rows; `None` if that is infeasible (then
/// the last solution stands, reported as not within the tolerance).
fn resolve(ctx: &Context<'_>, last: &Solution, backoff: &Backoff) -> Option<Solution> {
    let tightened = tighten(&ctx.base, backoff, &ctx.problem.limits, ctx.tolerance);
    let samples = last.samples.clone();
    let mut next = solve_rows(
        ctx.problem,
        samples,
        tightened,
        ctx.settings,
        last.build_time,
    )
    .ok()?;
    // a re-solve on an SCP's last (linear, conservative) rows keeps its report
    next.scp.clone_from(&last.scp);
    Some(next)
}

/// Elementwise maximum of two sets of ratios over the same limits.
fn merge_max(into: &mut LimitRatios, other: &LimitRatios) {
    let max_into =
        |a: &mut Vec<f64>, b: &[f64]| a.iter_mut().zip(b).for_each(|(x, y)| *x = x.max(*y));
    max_into(&mut into.torque, &other.torque);
    if let (Some(a), Some(b)) = (into.velocity.as_mut(), other.velocity.as_ref()) {
        max_into(a, b);
    }
    if let (Some(a), Some(b)) = (into.acceleration.as_mut(), other.acceleration.as_ref()) {
        max_into(a, b);
    }
}

fn empty_ratios(l: &Limits) -> LimitRatios {
    let n = l.torque_max.len();
    LimitRatios {
        torque: vec![0.0; n],
        velocity: l.velocity.as_ref().map(|_| vec![0.0; n]),
        acceleration: l.acceleration.as_ref().map(|_| vec![0.0; n]),
    }
}

fn max_ratio(r: &LimitRatios) -> f64 {
    let mut all = r.torque.clone();
    all.extend(r.velocity.iter().flatten());
    all.extend(r.acceleration.iter().flatten());
    all.into_iter().fold(0.0, f64::max)
}

/// Violations at the output samples add to `backoff`.
fn check_samples(problem: &Problem, sol: &Solution, tr: &Trajectory, backoff: &mut Backoff) {
    let n = problem.robot.dof();
    let p = &sol.profile;
    let intervals = p.a.len();
    let mid = Midpoints::of(sol);
    for j in 0..tr.len() {
        let k = p.s.partition_point(|&s| s <= tr.s[j]).clamp(1, intervals) - 1;
        let at = j * n..(j + 1) * n;
        let point = Point {
            b: tr.sd[j] * tr.sd[j],
            qd: &tr.qd[at.clone()],
            qdd: &tr.qdd[at.clone()],
            tau: &tr.tau[at],
        };
        record(backoff, &problem.limits, &mid, k, &point);
    }
}

/// Exact torque, velocity and acceleration on both sides of each grid point (the end of
/// interval k−1 and the start of interval k); violations add to `backoff`, ratios to `ratios`.
fn check_grid_points(
    problem: &Problem,
    sol: &Solution,
    backoff: &mut Backoff,
    ratios: &mut LimitRatios,
) {
    let n = problem.robot.dof();
    let (p, samples, limits) = (&sol.profile, &sol.samples, &problem.limits);
    let intervals = p.a.len();
    let mid = Midpoints::of(sol);
    let (mut qd, mut qdd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for k in 0..=intervals {
        let (q, dq, ddq) = (
            samples.at(&samples.q, k),
            samples.at(&samples.dq, k),
            samples.at(&samples.ddq, k),
        );
        let b = p.b[k];
        for side in [k.checked_sub(1), (k < intervals).then_some(k)]
            .into_iter()
            .flatten()
        {
            let a = p.a[side];
            for i in 0..n {
                qd[i] = dq[i] * b.sqrt();
                qdd[i] = dq[i] * a + ddq[i] * b;
            }
            problem.robot.inverse_dynamics(q, &qd, &qdd, &mut tau);
            let point = Point {
                b,
                qd: &qd,
                qdd: &qdd,
                tau: &tau,
            };
            record(backoff, limits, &mid, side, &point);
            update_ratios(ratios, limits, &point);
        }
    }
}

/// Torque and acceleration at the interval midpoints, where the rows hold them.
struct Midpoints {
    dof: usize,
    tau: Vec<f64>,
    qdd: Vec<f64>,
}

impl Midpoints {
    fn of(sol: &Solution) -> Self {
        let (p, s) = (&sol.profile, &sol.samples);
        let n = s.dof;
        let qdd = (0..s.mid_dq.len())
            .map(|x| {
                let k = x / n;
                s.mid_dq[x] * p.a[k] + s.mid_ddq[x] * 0.5 * (p.b[k] + p.b[k + 1])
            })
            .collect();
        Midpoints {
            dof: n,
            tau: crate::objective::midpoint_torques(p, s),
            qdd,
        }
    }
}

/// Path speed squared, joint velocity, acceleration and torque at one checked point.
struct Point<'a> {
    b: f64,
    qd: &'a [f64],
    qdd: &'a [f64],
    tau: &'a [f64],
}

fn record(bo: &mut Backoff, l: &Limits, mid: &Midpoints, k: usize, pt: &Point<'_>) {
    for i in 0..mid.dof {
        let x = k * mid.dof + i;
        let t = &mut bo.torque[x];
        if pt.tau[i] > l.torque_max[i] {
            t.0 = t.0.max(pt.tau[i] - mid.tau[x]);
        }
        if pt.tau[i] < l.torque_min[i] {
            t.1 = t.1.max(mid.tau[x] - pt.tau[i]);
        }
        if let Some(acc) = &l.acceleration {
            let a = &mut bo.acceleration[x];
            if pt.qdd[i] > acc[i] {
                a.0 = a.0.max(pt.qdd[i] - mid.qdd[x]);
            }
            if pt.qdd[i] < -acc[i] {
                a.1 = a.1.max(mid.qdd[x] - pt.qdd[i]);
            }
        }
        if let Some(v) = &l.velocity {
            if pt.qd[i].abs() > v[i] {
                // b is linear on the interval: capping both ends caps b at this point
                let cap = pt.b * (v[i] / pt.qd[i]).powi(2);
                for g in [k, k + 1] {
                    bo.b_cap[g] = bo.b_cap[g].min(cap);
                }
            }
        }
    }
}

fn update_ratios(r: &mut LimitRatios, l: &Limits, pt: &Point<'_>) {
    for i in 0..pt.tau.len() {
        let t = crate::trajectory::torque_ratio(pt.tau[i], l.torque_min[i], l.torque_max[i]);
        r.torque[i] = r.torque[i].max(t);
        if let (Some(rv), Some(v)) = (r.velocity.as_mut(), &l.velocity) {
            rv[i] = rv[i].max(pt.qd[i].abs() / v[i]);
        }
        if let (Some(ra), Some(a)) = (r.acceleration.as_mut(), &l.acceleration) {
            ra[i] = ra[i].max(pt.qdd[i].abs() / a[i]);
        }
    }
}

/// The base rows with the back-off (plus half the tolerance, to land inside) taken off.
fn tighten(base: &Constraints, bo: &Backoff, l: &Limits, tolerance: f64) -> Constraints {
    let mut out = base.clone();
    let n = l.torque_max.len();
    for k in 0..out.intervals() {
        let rows = out.row_start[k]..out.row_start[k + 1];
        for r in out.rows[rows].iter_mut() {
            let (dev, limit) = match (r.kind, &l.acceleration) {
                (LimitKind::Torque, _) => (
                    bo.torque[k * n + r.joint],
                    l.torque_max[r.joint].abs().max(l.torque_min[r.joint].abs()),
                ),
                (LimitKind::Acceleration, Some(a)) => {
                    (bo.acceleration[k * n + r.joint], a[r.joint])
                }
                _ => continue,
            };
            let margin = 0.5 * tolerance * limit;
            if dev.0 > 0.0 {
                r.hi -= dev.0 + margin;
            }
            if dev.1 > 0.0 {
                r.lo += dev.1 + margin;
            }
            if r.lo > r.hi {
                let centre = 0.5 * (r.lo + r.hi);
                (r.lo, r.hi) = (centre, centre);
            }
        }
    }
    for (k, cap) in bo.b_cap.iter().enumerate() {
        out.b_max[k] = out.b_max[k].min(cap * (1.0 - 0.5 * tolerance));
    }
    out
}
