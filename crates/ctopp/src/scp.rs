//! Sequential convex programming for limits with `√b` terms (Debrouwere et al., "Time-optimal
//! path following for robots with convex–concave constraints using sequential convex
//! programming", IEEE TRO 2013).
//!
//! Viscous friction ([`ViscousTorque`](crate::constraints::ViscousTorque)), motor torque–speed
//! lines ([`TorqueSpeed`](crate::constraints::TorqueSpeed)) and power limits
//! ([`Power`](crate::constraints::Power)) put `ṡ = √b` into the limits. On interval k, with
//! `b̂ = (b_k + b_{k+1})/2` and `a = a_k`, each side of such a limit is one [`SqrtSide`]
//!
//! ```text
//!     α a + β b̂ + e √b̂ + h / √b̂ ≤ r,        h ≤ 0,
//! ```
//!
//! `α a + β b̂` linear, `h/√b̂` concave (`h ≤ 0`), `e √b̂` concave for `e ≥ 0` and convex for
//! `e < 0`. Each subproblem replaces the side by linear rows that imply it (conservative) and
//! that are exact at the reference's `b̂₀`:
//!
//! - `e ≥ 0`: `√b̂ ≤ √b̂₀/2 + b̂/(2√b̂₀)` (the tangent of a concave function bounds it above);
//! - `h < 0`: `1/√b̂ ≥ (3b̂₀ − b̂)/(2 b̂₀^{3/2})` (the tangent of a convex function bounds it below);
//! - `e < 0`: `√b̂ ≥ φ(b̂)`, `φ` the piecewise-linear interpolant of `√` on nodes around `b̂₀`
//!   (`b̂₀` itself among them), flat at `√β_J` beyond the last node `β_J`: concave, so `e φ ≥ e √`
//!   becomes one linear row per segment. Exact at `b̂₀`, valid for every `b̂ ≥ 0`.
//!
//! So every subproblem's rows are linear in `(a, b̂)` and any [`Solver`] takes them:
//! reachability for time-only problems, the SOCP otherwise. With energy or torque-variation
//! weights the objective's torque has the friction term too: the SOCP takes it by its
//! tangent at the reference ([`crate::solve::socp::build`]), and the SCP accepts an iterate
//! only while the true objective decreases. Every iterate satisfies the true
//! limits, and the previous iterate is feasible for the next subproblem, so the duration never
//! increases (up to the subproblem solver's own optimality gap). Without a reference (the first
//! build) the kinds give their rows without the `√b` terms: that problem's optimum is the first
//! reference, shrunk towards rest while the first subproblem is infeasible.

use std::time::{Duration, Instant};

use crate::constraints::{Row, State};
use crate::discrete::DiscreteProblem;
use crate::error::{Error, LimitKind, Result};
use crate::profile::Profile;
use crate::samples::PathSamples;
use crate::solve::{Solver, SolverReport};

/// One side of a limit with `√b` terms on one interval: `α a + β b̂ + e √b̂ + h / √b̂ ≤ r`
/// (`h ≤ 0`), and how the limited value relates to it (see [`SqrtSide::push_rows`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SqrtSide {
    /// Coefficient of `a`.
    pub alpha: f64,
    /// Coefficient of `b̂`.
    pub beta: f64,
    /// Coefficient of `√b̂`.
    pub e: f64,
    /// Coefficient of `1/√b̂` (≤ 0).
    pub h: f64,
    /// Right-hand side.
    pub r: f64,
    /// `+1` when the side bounds the limited value from above (at `bound`), `−1` from below.
    pub sign: f64,
    /// The limit's bound on this side (in the limited value's units).
    pub bound: f64,
    /// For a power side, `|q'|`: the value (`τ q̇`) is the side times `|q'|√b̂`, taken at `b̂₀`.
    pub power_speed: Option<f64>,
}

/// How the `√` argument of a [`SqrtSide`] enters its linear rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SqrtArgument {
    /// No reference yet (the first build): the side without its `√b` terms.
    Dropped,
    /// Linearized about the reference's value (tangents and chords, exact there).
    About(f64),
    /// The argument is fixed (a grid point whose speed the boundary pins): its `√` terms are
    /// constants and the side is exact.
    Fixed(f64),
}

/// The model at one point of the path, from which the kinds with `√b` terms build their
/// [`SqrtSide`]s: `τ = m a + c b + g + d √b` and `q̇ = q' √b` there.
#[derive(Debug, Clone, Copy)]
pub struct PointModel<'a> {
    /// Path coefficient `m = M q'`.
    pub m: &'a [f64],
    /// Path coefficient `c`.
    pub c: &'a [f64],
    /// Path coefficient `g` (gravity, Coulomb friction).
    pub g: &'a [f64],
    /// Viscous coefficient `d = D q'`, if the robot has viscous friction.
    pub d: Option<&'a [f64]>,
    /// `q'`.
    pub dq: &'a [f64],
}

impl<'a> PointModel<'a> {
    /// The model at interval k's midpoint of `samples`.
    pub fn midpoint(samples: &'a PathSamples, k: usize) -> Self {
        PointModel {
            m: samples.m.at(k),
            c: samples.c.at(k),
            g: samples.g.at(k),
            d: samples.d.as_ref().map(|d| d.at(k)),
            dq: samples.mid_dq.at(k),
        }
    }
}

/// Multiples of `b̂₀` where the convex side's interpolant of `√` has its nodes (with 0): dense
/// next to `b̂₀`, so that its kink there is small, sparse further out.
const NODES: [f64; 12] = [
    0.3, 0.6, 0.85, 0.97, 0.999, 1.0, 1.001, 1.03, 1.15, 1.5, 2.5, 6.0,
];

/// Smallest linearization point (tangents need `b̂₀ > 0`; a tiny one is valid, only cautious).
const MIN_REFERENCE: f64 = 1e-14;

/// `b̂₀` of interval k of a reference `b` at the grid points.
pub fn reference_mid(reference: &[f64], k: usize) -> f64 {
    (0.5 * (reference[k] + reference[k + 1])).max(MIN_REFERENCE)
}

/// `b₀` at grid point p of a reference `b` at the grid points.
pub fn reference_at(reference: &[f64], p: usize) -> f64 {
    reference[p].max(MIN_REFERENCE)
}

/// `[lo, hi]` widened by the relative `allowance` as the refinement's end-point rows are
/// ([`crate::refine::widened`]); unchanged (exactly) for 0.
pub fn widened(lo: f64, hi: f64, allowance: f64) -> (f64, f64) {
    if allowance == 0.0 {
        (lo, hi)
    } else {
        crate::refine::widened(lo, hi, allowance)
    }
}

impl SqrtSide {
    /// `α a + β b̂ + e √b̂ + h/√b̂ − r` at `(a, b̂)`: ≤ 0 where the side holds.
    pub fn excess(&self, a: f64, b_mid: f64) -> f64 {
        let root = b_mid.max(0.0).sqrt();
        let inverse = match (self.h == 0.0, root > 0.0) {
            (true, _) => 0.0,
            (false, true) => self.h / root,
            (false, false) => f64::NEG_INFINITY,
        };
        self.alpha * a + self.beta * b_mid + self.e * root + inverse - self.r
    }

    /// The linear rows `α a + β' x ≤ r'` that imply the side in its `√` argument `x`, exact at
    /// the reference (module docs); without one, the side with its `√b` terms dropped (none
    /// for a power side); for a fixed argument, the side with its `√` terms as constants.
    fn linearized(&self, argument: SqrtArgument, out: &mut Vec<(f64, f64)>) {
        let b0 = match argument {
            SqrtArgument::Dropped => {
                if self.h == 0.0 {
                    out.push((self.beta, self.r));
                }
                return;
            }
            SqrtArgument::Fixed(x) => {
                let root = x.max(0.0).sqrt();
                match (self.h < 0.0, root > 0.0) {
                    // h/√x → −∞: a power side at rest holds whatever a is
                    (true, false) => {}
                    (true, true) => out.push((self.beta, self.r - self.e * root - self.h / root)),
                    (false, _) => out.push((self.beta, self.r - self.e * root)),
                }
                return;
            }
            SqrtArgument::About(b0) => b0,
        };
        let (mut beta, mut r) = (self.beta, self.r);
        let root = b0.sqrt();
        if self.h < 0.0 {
            // h/√b̂ ≤ h (3b̂₀ − b̂)/(2 b̂₀^{3/2})
            beta -= self.h / (2.0 * b0 * root);
            r -= 1.5 * self.h / root;
        }
        if self.e >= 0.0 {
            // e √b̂ ≤ e (√b̂₀/2 + b̂/(2√b̂₀))
            out.push((beta + self.e / (2.0 * root), r - 0.5 * self.e * root));
            return;
        }
        // e √b̂ ≤ e φ(b̂) = max over the segments of e (p_j + q_j b̂), and e √β_J beyond
        let (mut x0, mut y0) = (0.0, 0.0);
        for f in NODES {
            let x1 = f * b0;
            let y1 = x1.sqrt();
            let slope = (y1 - y0) / (x1 - x0);
            out.push((beta + self.e * slope, r - self.e * (y0 - slope * x0)));
            (x0, y0) = (x1, y1);
        }
        out.push((beta, r - self.e * y0));
    }

    /// Appends the side's linear rows for `reference` (`b` at the grid points, or `None`) as
    /// rows of the limited value: `value ≈ α' a + β' b̂ + offset` with the limit's bound on
    /// this side, so that the guaranteed mode's back-off (measured in the value's units from
    /// the row's midpoint value) applies to them as to any row.
    pub fn push_rows(
        &self,
        kind: LimitKind,
        component: usize,
        k: usize,
        reference: Option<&[f64]>,
        out: &mut Vec<Row>,
    ) {
        let argument = match reference {
            Some(b) => SqrtArgument::About(reference_mid(b, k)),
            None => SqrtArgument::Dropped,
        };
        self.push_rows_in(kind, component, argument, 0.0, out);
    }

    /// [`SqrtSide::push_rows`] for a side whose `√` argument is `x = b̂ + shift · a` rather
    /// than `b̂` (at an end point of an interval, `b_p = b̂ ∓ Δs a`), linearized as `argument`
    /// says: the rows are linear in `x`, hence in `(a, b̂)`.
    pub fn push_rows_in(
        &self,
        kind: LimitKind,
        component: usize,
        argument: SqrtArgument,
        shift: f64,
        out: &mut Vec<Row>,
    ) {
        let weight = match (self.power_speed, argument) {
            (Some(speed), SqrtArgument::About(x0) | SqrtArgument::Fixed(x0)) => {
                speed * x0.max(0.0).sqrt()
            }
            _ => 1.0,
        };
        let mut linear = Vec::with_capacity(NODES.len() + 1);
        self.linearized(argument, &mut linear);
        for (beta, r) in linear {
            let alpha = if shift == 0.0 {
                self.alpha
            } else {
                self.alpha + shift * beta
            };
            let (alpha, beta, r) = (weight * alpha, weight * beta, weight * r);
            out.push(if self.sign > 0.0 {
                Row::new(kind, component, [alpha, beta], [f64::NEG_INFINITY, r])
                    .with_offset(self.bound - r)
            } else {
                Row::new(kind, component, [-alpha, -beta], [-r, f64::INFINITY])
                    .with_offset(self.bound + r)
            });
        }
    }
}

/// SCP settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ScpSettings {
    /// Stop when the relative duration change of one iteration is at most this.
    pub tolerance: f64,
    /// Subproblems solved at most (the first, conservative one included).
    pub max_iterations: usize,
}

impl Default for ScpSettings {
    fn default() -> Self {
        ScpSettings {
            tolerance: 1e-7,
            max_iterations: 50,
        }
    }
}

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

/// The SCP result: the last subproblem (its rows linearized about the last-but-one iterate)
/// and its solution, the report, and every iterate.
#[derive(Debug, Clone)]
pub struct ScpOutcome {
    /// The last accepted subproblem: linear, conservative rows for the guaranteed mode to
    /// tighten and the solution to own.
    pub problem: DiscreteProblem,
    /// The last accepted iterate.
    pub profile: Profile,
    /// The solver's report on the last accepted iterate.
    pub report: SolverReport,
    /// What the SCP did.
    pub scp: ScpReport,
    /// Every accepted iterate, first to last (at most [`ScpSettings::max_iterations`]).
    pub iterates: Vec<Profile>,
}

/// Runs the SCP on `discrete` (built without a reference) with `solver` for the subproblems;
/// each subproblem's solver is given the previous iterate as its reference (the SOCP scales by
/// it).
pub fn solve_scp(
    discrete: &DiscreteProblem,
    solver: &dyn Solver,
    settings: &ScpSettings,
) -> Result<ScpOutcome> {
    solve_scp_from(discrete, solver, settings, None)
}

/// [`solve_scp`] linearized first about `start` (a profile on the same grid, e.g. the previous
/// refinement round's, interpolated): its first subproblem is then near the fixed point. If
/// that subproblem is infeasible, or `start` is on another grid, the SCP starts as
/// [`solve_scp`] does.
pub fn solve_scp_from(
    discrete: &DiscreteProblem,
    solver: &dyn Solver,
    settings: &ScpSettings,
    start: Option<&Profile>,
) -> Result<ScpOutcome> {
    let started = Instant::now();
    let solve = |dp: &DiscreteProblem, reference: Option<&Profile>| {
        let (mut p, r) = solver.solve(dp, reference)?;
        p.pin_ends(dp.constraints().b_start(), dp.constraints().b_end());
        Ok::<_, Error>((p, r))
    };
    let warm = match start.filter(|p| p.s() == discrete.constraints().s()) {
        Some(start) => {
            let lin = discrete.relinearized(start)?;
            match solve(&lin, Some(start)) {
                Ok((p, r)) => Some((lin, p, r)),
                Err(Error::Infeasible(_) | Error::InfeasibleUnlocated { .. }) => None,
                Err(e) => return Err(e),
            }
        }
        None => None,
    };
    let mut shrinks = 0;
    let (mut problem, mut profile, mut report) = match warm {
        Some(first) => first,
        None => cold_start(discrete, &solve, &mut shrinks)?,
    };

    let objective = &discrete.problem().objective;
    let merit = |p: &Profile| -> Result<f64> {
        if objective.is_time_only() {
            p.duration()
        } else {
            let limits = &discrete.problem().limits;
            Ok(crate::objective::evaluate(p, discrete.samples(), objective, limits)?.total)
        }
    };
    let mut value = merit(&profile)?;
    let mut out = ScpReport {
        iterations: 1,
        durations: vec![profile.duration()?],
        objectives: vec![value],
        final_change: f64::INFINITY,
        converged: false,
        stop: "iteration cap".into(),
        max_violation: max_violation(discrete, &profile),
        start_shrinks: shrinks,
        solve_time: Duration::ZERO,
    };
    let mut iterates = vec![profile.clone()];
    while out.iterations < settings.max_iterations {
        let next = discrete
            .relinearized(&profile)
            .and_then(|lin| solve(&lin, Some(&profile)).map(|solved| (lin, solved)));
        let (lin, (next, next_report)) = match next {
            Ok(step) => step,
            Err(e) => {
                out.stop = format!("subproblem failed: {e}");
                break;
            }
        };
        let next_value = merit(&next)?;
        let change = (value - next_value) / next_value;
        out.final_change = change;
        if change < 0.0 {
            // the subproblem solver's tolerance or gap (or, with energy or torque-variation
            // weights, the objective's linearized friction torque): keep the better iterate
            out.converged = -change <= settings.tolerance;
            out.stop = match (out.converged, objective.is_time_only()) {
                (true, _) => "converged".into(),
                (false, true) => format!("no decrease (next {next_value:.12} s)"),
                (false, false) => format!("no decrease (next objective {next_value:.12})"),
            };
            break;
        }
        out.iterations += 1;
        out.durations.push(next.duration()?);
        out.objectives.push(next_value);
        out.max_violation = out.max_violation.max(max_violation(discrete, &next));
        iterates.push(next.clone());
        (problem, profile, report, value) = (lin, next, next_report, next_value);
        if change <= settings.tolerance {
            out.converged = true;
            out.stop = "converged".into();
            break;
        }
    }
    out.solve_time = started.elapsed();
    Ok(ScpOutcome {
        problem,
        profile,
        report,
        scp: out,
        iterates,
    })
}

/// One subproblem's solve: its profile (ends pinned) and the solver's report.
type SubproblemSolve<'a> =
    dyn Fn(&DiscreteProblem, Option<&Profile>) -> Result<(Profile, SolverReport)> + 'a;

/// The first iterate without a start: the optimum without the `√b` terms, shrunk towards rest
/// (counted in `shrinks`) while the subproblem linearized about it is infeasible.
fn cold_start(
    discrete: &DiscreteProblem,
    solve: &SubproblemSolve<'_>,
    shrinks: &mut usize,
) -> Result<(DiscreteProblem, Profile, SolverReport)> {
    let (mut start, _) = solve(discrete, None)?;
    loop {
        let lin = discrete.relinearized(&start)?;
        match solve(&lin, Some(&start)) {
            Ok((p, r)) => return Ok((lin, p, r)),
            Err(Error::Infeasible(_) | Error::InfeasibleUnlocated { .. }) if *shrinks < 8 => {
                *shrinks += 1;
                let b = start.b().iter().map(|b| 0.25 * b).collect();
                start = Profile::from_b(start.s().to_vec(), b)?;
            }
            Err(e) => return Err(e),
        }
    }
}

/// Largest `value/limit − 1` of the limits with `√b` terms of `discrete` (those imposed at the
/// interval midpoints) at the midpoints of `profile`, the torques from the exact model
/// (inverse dynamics, friction included); −1 without such limits.
pub fn max_violation(discrete: &DiscreteProblem, profile: &Profile) -> f64 {
    let samples = discrete.samples();
    let robot = discrete.problem().robot.as_ref();
    let n = samples.dof;
    let (mut qd, mut qdd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut worst: f64 = 0.0;
    for k in 0..samples.intervals() {
        let (b, a) = (profile.b_mid(k), profile.a()[k]);
        let (q, dq, ddq) = (
            samples.mid_q.at(k),
            samples.mid_dq.at(k),
            samples.mid_ddq.at(k),
        );
        for i in 0..n {
            qd[i] = dq[i] * b.sqrt();
            qdd[i] = dq[i] * a + ddq[i] * b;
        }
        robot.inverse_dynamics(q, &qd, &qdd, &mut tau);
        let state = State {
            s: samples.s_mid[k],
            b,
            sd: b.sqrt(),
            sdd: a,
            q,
            qd: &qd,
            qdd: &qdd,
            tau: &tau,
        };
        let limits = discrete.limits();
        for (c, ratios) in limits.iter().zip(limits.ratios(&state)) {
            if c.needs_reference() {
                worst = ratios.into_iter().fold(worst, f64::max);
            }
        }
    }
    worst - 1.0
}

/// Joint-space waypoints of the UR5 example (`examples/ur5_damping.toml`, rad), shared with the
/// SCP tests and the peer script.
pub const UR5_WAYPOINTS: [[f64; 6]; 5] = [
    [0.0, -1.57, 1.57, -1.57, -1.57, 0.0],
    [0.8, -1.2, 1.2, -1.0, -1.2, 0.5],
    [1.5, -0.8, 0.6, -0.8, -0.8, 1.0],
    [0.9, -1.4, 1.6, -1.8, -1.5, 0.3],
    [0.2, -1.0, 1.0, -1.2, -1.4, -0.4],
];
