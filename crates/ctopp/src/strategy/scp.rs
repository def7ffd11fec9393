//! Sequential convex programming for limits with `√b` terms (Debrouwere et al., "Time-optimal
//! path following for robots with convex–concave constraints using sequential convex
//! programming", IEEE TRO 2013).
//!
//! Viscous friction ([`ViscousTorque`](crate::discrete::constraints::ViscousTorque)), motor torque–speed
//! lines ([`TorqueSpeed`](crate::discrete::constraints::TorqueSpeed)) and power limits
//! ([`Power`](crate::discrete::constraints::Power)) put `ṡ = √b` into the limits. On interval k, with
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
//! tangent at the reference ([`crate::solver::socp::build`]), and the SCP accepts an iterate
//! only while the true objective decreases. Every iterate satisfies the true
//! limits, and the previous iterate is feasible for the next subproblem, so the duration never
//! increases (up to the subproblem solver's own optimality gap). Without a reference (the first
//! build) the kinds give their rows without the `√b` terms: that problem's optimum is the first
//! reference, shrunk towards rest while the first subproblem is infeasible.

use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::discrete::constraints::State;
use crate::discrete::problem::DiscreteProblem;
use crate::error::{CheckFailure, Error, InfeasibleAt, Result};
use crate::outcome::report::ScpReport;
use crate::outcome::solution::Solution;
use crate::solver::interface::{Solver, SolverReport};
use crate::solver::profile::Profile;

/// The solution of one discretized problem: by the sequential convex programming above when
/// its limits have `√b` terms and its rows are not yet linearized (the solution then owns its
/// last subproblem, whose conservative rows the guaranteed mode tightens, and carries the
/// report), by `solver` alone otherwise. `reference`, a profile on the same grid, scales or
/// warm-starts the solver, or is the SCP's first linearization point.
pub fn solve_discrete(
    problem: Arc<DiscreteProblem>,
    solver: &dyn Solver,
    reference: Option<&Profile>,
) -> Result<Solution> {
    if problem.limits().needs_reference() && !problem.is_linearized() {
        let out = solve_scp_from(&problem, solver, &ScpSettings::default(), reference)?;
        let solution = Solution::of_profile(Arc::new(out.problem), out.profile, out.report)?;
        return Ok(solution.with_scp(Some(out.scp)));
    }
    let (profile, report) = solver.solve(&problem, reference)?;
    Solution::of_profile(problem, profile, report)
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
            let lin = discrete.relinearized(start.b())?;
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
            Ok(
                crate::outcome::objective::evaluate(p, discrete.samples(), objective, limits)?
                    .total,
            )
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
        crate::cancel::checkpoint()?;
        let next = discrete
            .relinearized(profile.b())
            .and_then(|lin| solve(&lin, Some(&profile)).map(|solved| (lin, solved)));
        let (lin, (next, next_report)) = match next {
            Ok(step) => step,
            Err(Error::Cancelled) => return Err(Error::Cancelled),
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

/// Shrinks of the cold start at most: `4⁻⁴⁰ ≈ 1e-24` of the first reference's `b`, slower than
/// any motion the limits can ask for (viscous 1e5 with 0.01 W and no-load speeds of 1e-6 need
/// about `1e-12`).
const MAX_SHRINKS: usize = 40;

/// The first iterate without a start: the optimum without the `√b` terms, shrunk towards rest
/// ([`shrunk`], counted in `shrinks`) while the subproblem linearized about it is infeasible.
/// A reference that holds the true limits is feasible for its subproblem (the rows are exact
/// there), and slow motions hold them wherever the arm can be held still: only a problem that
/// cannot move slowly, or cannot reach its boundary speeds, runs out of shrinks.
fn cold_start(
    discrete: &DiscreteProblem,
    solve: &SubproblemSolve<'_>,
    shrinks: &mut usize,
) -> Result<(DiscreteProblem, Profile, SolverReport)> {
    let (mut start, _) = solve(discrete, None)?;
    loop {
        crate::cancel::checkpoint()?;
        let lin = discrete.relinearized(start.b())?;
        match solve(&lin, Some(&start)) {
            Ok((p, r)) => return Ok((lin, p, r)),
            Err(Error::Infeasible(_) | Error::InfeasibleUnlocated { .. })
                if *shrinks < MAX_SHRINKS =>
            {
                *shrinks += 1;
                start = shrunk(&start, discrete)?;
            }
            Err(Error::Infeasible(at)) => return Err(no_start(&lin, at).into()),
            Err(e) => return Err(e),
        }
    }
}

/// The cold start's failure at `at`, found on conservative rows (not the true limits, which
/// the relaxed first solve met): located, but no claim that the problem is infeasible.
fn no_start(lin: &DiscreteProblem, at: InfeasibleAt) -> CheckFailure {
    let s = lin.constraints().s();
    CheckFailure {
        s: at.s,
        interval: s.partition_point(|x| *x < at.s).min(s.len().saturating_sub(2)),
        joint: at.joint,
        limit: at.limit,
        what: format!(
            "the sequential convex programming found no start: with the speed-dependent limits (viscous friction, torque–speed lines, power) held by conservative rows about a start slowed down {MAX_SHRINKS} times by 4, {}",
            at.detail
        ),
        advice: "the true limits may still allow a motion (the rows are safe but not exact far from the start): lower the boundary speed there, or relax the limit named".into(),
    }
}

/// `profile` a quarter as fast (`b` times 1/4) inside, its ends kept at the boundary speeds:
/// slow motions are feasible wherever the arm can be held still, and linearizing about an end
/// speed other than the one the boundary pins would make the last interval's rows exclude it.
fn shrunk(profile: &Profile, discrete: &DiscreteProblem) -> Result<Profile> {
    let mut b: Vec<f64> = profile.b().iter().map(|b| 0.25 * b).collect();
    let last = b.len() - 1;
    b[0] = discrete.constraints().b_start();
    b[last] = discrete.constraints().b_end();
    Profile::from_b(profile.s().to_vec(), b)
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
