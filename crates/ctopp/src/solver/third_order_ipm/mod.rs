//! ctopp's own interior point for one convex program of the third-order iteration
//! (formulation §8.2–8.3), the same program as the Clarabel one of `solver::third_order`, with
//! the same working set (`working`): a primal–dual method (Mehrotra's predictor–corrector;
//! slacks for the inequalities; the conservative cones as smooth convex quadratic rows, whose
//! Hessian is rank one) whose Newton matrix is banded, so each step is O(N) (see `newton`).
//!
//! An answer is returned only when certified (gap and primal residual at a tenth of the
//! tolerance, as Clarabel is asked; the dual residual, relative to the terms it sums, at the
//! tolerance) and when its profile meets every row of the program to `certify::ROW_SLACK`;
//! anything else is a [`Refusal`], and the caller solves the program with Clarabel.

mod band;
mod certify;
mod newton;
mod objective;
mod program;

use std::collections::HashSet;
use std::fmt;
use std::time::Instant;

pub use program::{Boundary, Rates};

use crate::discrete::third_order::CheckedPoints;
use crate::error::{SolverKind, Termination};
use crate::model::problem::Problem;
use crate::solver::interface::{SolveStatus, SolverReport};
use crate::solver::profile::Profile;
use crate::solver::settings::SolverSettings;
use crate::solver::third_order_ipm::certify::{
    certificate, dual_residual, profile_of, variables_of, worst_row, ROW_SLACK,
};
use crate::solver::third_order_ipm::newton::{sides, Eval, Kkt, Side, State, Step};
use crate::solver::third_order_ipm::program::{Inputs, Program};
use crate::solver::working_set::{grow, MAX_PASSES};

/// Iterations at most (it certifies in 20–40).
const MAX_ITERATIONS: u32 = 100;
/// Fraction of the step to the boundary.
const STEP_FRACTION: f64 = 0.99;
/// Added to the primal diagonal of the Newton matrix (the variables are of order 1, `b/B`,
/// `s̈/B`): the `s̈` are tied to each other by the relations alone where the working set leaves
/// few rows, and the matrix can be singular to round-off there; the proximal steps converge to
/// the same point, more slowly. A pass that fails with it is tried once more without.
const PROXIMAL: f64 = 1e-9;
/// A step shorter than this is no progress.
const MIN_STEP: f64 = 1e-10;
/// Multipliers beyond this (the objective is of order 1) mean no feasible point:
/// the dual iterates run along a Farkas ray.
const DIVERGENCE: f64 = 1e10;
/// Initial slack floor and multiplier of a row (rows are normalised to bounds of size 1).
const INITIAL_SLACK: f64 = 0.1;
/// The complementarity aimed at is at least this fraction of what the gap tolerance allows.
const MU_FLOOR: f64 = 0.1;
/// The relative gap is taken relative to `max(|f|, GAP_FLOOR)`.
const GAP_FLOOR: f64 = 1e-6;

/// The program's solution: the profile, the objective, the report.
#[derive(Debug, Clone)]
pub struct Answer {
    /// The profile, `s̈` continuous.
    pub profile: Profile,
    /// The program's objective there.
    pub objective: f64,
    /// Kind [`SolverKind::ThirdOrderIpm`], iterations, certificate.
    pub report: SolverReport,
}

/// Why the interior point gives no answer (the caller then runs Clarabel).
#[derive(Debug, Clone, PartialEq)]
pub enum Refusal {
    /// The multipliers diverge while the rows stay broken: no feasible point, apparently.
    Infeasible(String),
    /// No certified answer (iteration cap, no progress, a broken factorization or row).
    Failed(Termination, String),
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Refusal::Infeasible(why) => write!(f, "the program looks infeasible: {why}"),
            Refusal::Failed(t, why) => write!(f, "no certified optimum ({t:?}): {why}"),
        }
    }
}

/// What one program is made of (the Clarabel program's inputs).
pub struct Request<'a> {
    /// The problem (its boundary and energy weight).
    pub problem: &'a Problem,
    /// The checked points and their rows.
    pub points: &'a CheckedPoints,
    /// The scale `B` of `b` and `s̈`.
    pub scale: f64,
    /// How the jerk and torque-rate rows are written.
    pub rates: Rates<'a>,
    /// The ends.
    pub ends: Boundary,
    /// A profile to start from (the reference, or the second-order optimum).
    pub guess: &'a Profile,
}

/// Solves the program of `request` (see the module doc), growing the working set as the
/// Clarabel program does (`working`); the iterations reported are every pass's.
pub fn solve(request: &Request<'_>, settings: &SolverSettings) -> Result<Answer, Refusal> {
    let started = Instant::now();
    let mut forced = HashSet::new();
    let mut iterations = 0;
    for pass in 0..MAX_PASSES {
        let screened = pass + 1 < MAX_PASSES;
        let inputs = Inputs {
            problem: request.problem,
            points: request.points,
            scale: request.scale,
            rates: request.rates,
            ends: request.ends,
            screen: request.guess,
            working: screened.then_some(&forced),
        };
        let program = Program::build(&inputs);
        let mut answer = solve_program(&program, request, settings, PROXIMAL)
            .or_else(|_| solve_program(&program, request, settings, 0.0))?;
        iterations += answer.report.iterations;
        if !screened || !grow(&mut forced, request.points, &answer.profile) {
            answer.report.iterations = iterations;
            answer.report.solve_time = started.elapsed();
            return Ok(answer);
        }
    }
    Err(failed(
        Termination::MaxIterations,
        "the working set did not settle",
    ))
}

/// Solves one program (one pass of the working set), with `proximal` in the factors.
fn solve_program(
    program: &Program,
    request: &Request<'_>,
    settings: &SolverSettings,
    proximal: f64,
) -> Result<Answer, Refusal> {
    let started = Instant::now();
    let sides = sides(program);
    let tol = 0.1 * settings.tolerance;
    let mut st = initial_state(program, &sides, request);
    let max_iterations = settings.max_iterations.min(MAX_ITERATIONS);
    let mut iterations = 0;
    let ev = loop {
        let Some(ev) = Eval::at(program, &sides, &st) else {
            return Err(failed(
                Termination::NumericalError,
                "an iterate left the objective's domain",
            ));
        };
        let m = measures(&ev, &st);
        if settings.verbose {
            eprintln!(
                "ipm3 {iterations:3}  f {:+.10e}  gap {:.2e}  pres {:.2e}  dres {:.2e}",
                ev.f, m.gap, m.pres, m.dres
            );
        }
        if m.gap <= tol && m.pres <= tol && m.dres <= settings.tolerance {
            break ev;
        }
        if m.multipliers > DIVERGENCE && m.pres > tol {
            return Err(Refusal::Infeasible(format!(
                "multipliers of size {:.1e} with rows broken by {:.1e} after {iterations} iterations",
                m.multipliers, m.pres
            )));
        }
        if iterations >= max_iterations {
            return Err(failed(
                Termination::MaxIterations,
                &format!(
                    "{iterations} iterations, gap {:.1e}, residuals {:.1e}, {:.1e}",
                    m.gap, m.pres, m.dres
                ),
            ));
        }
        let mu_floor =
            MU_FLOOR * tol * ev.f.abs().max(GAP_FLOOR) / (st.s.len() + st.sq.len()).max(1) as f64;
        let Some(kkt) = Kkt::new(program, &sides, &st, &ev, proximal) else {
            return Err(failed(
                Termination::NumericalError,
                "the Newton matrix is singular",
            ));
        };
        let alpha = predictor_corrector(program, &sides, &mut st, &ev, &kkt, mu_floor);
        if alpha.is_nan() || alpha < MIN_STEP {
            return Err(failed(
                Termination::NumericalError,
                &format!("step {alpha:.1e} at iteration {iterations}"),
            ));
        }
        iterations += 1;
    };
    let profile = profile_of(
        program,
        &st.x,
        &request.points.s,
        request.scale,
        request.ends,
    )
    .map_err(|e| failed(Termination::NumericalError, &e.to_string()))?;
    let worst = worst_row(program, &sides, &variables_of(&profile, request.scale));
    if worst.is_nan() || worst > ROW_SLACK {
        return Err(failed(
            Termination::NumericalError,
            &format!("its profile breaks a row by {worst:.1e}"),
        ));
    }
    let cert = certificate(&ev, &st);
    if cert.relative_gap.is_nan() || cert.relative_gap > settings.tolerance {
        return Err(failed(
            Termination::NumericalError,
            &format!("certified gap {:.1e}", cert.relative_gap),
        ));
    }
    Ok(Answer {
        profile,
        objective: ev.f,
        report: SolverReport::single(
            SolverKind::ThirdOrderIpm,
            SolveStatus::Optimal,
            iterations,
            Some(cert),
            started.elapsed(),
        ),
    })
}

fn failed(t: Termination, why: &str) -> Refusal {
    Refusal::Failed(t, why.to_string())
}

/// Gap, residuals and the multipliers' size at an iterate.
struct Measures {
    gap: f64,
    pres: f64,
    dres: f64,
    multipliers: f64,
}

fn measures(ev: &Eval, st: &State) -> Measures {
    let inf = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let dual = ev.f + dot(&st.y, &ev.rp) + dot(&st.z, &ev.g) + dot(&st.zq, &ev.gq);
    let mut pres = inf(&ev.rp);
    for (g, s) in ev.g.iter().zip(&st.s).chain(ev.gq.iter().zip(&st.sq)) {
        pres = pres.max((g + s).abs());
    }
    // the complementarity gap as well: the Lagrangian's gap can cancel
    let comp = dot(&st.s, &st.z) + dot(&st.sq, &st.zq);
    let scale = ev.f.abs().max(GAP_FLOOR);
    Measures {
        gap: ((ev.f - dual).abs().max(comp)) / scale,
        pres,
        dres: dual_residual(ev),
        multipliers: inf(&st.z).max(inf(&st.zq)).max(inf(&st.y)),
    }
}

/// The start: the guess (its `b` floored inside the domain), each slack the row's room or
/// [`INITIAL_SLACK`], whichever is larger (the domain rows' room exactly), `z = μ₀/s`.
fn initial_state(p: &Program, sides: &[Side], request: &Request<'_>) -> State {
    let mut x = variables_of(request.guess, request.scale);
    x.resize(p.fixed.len(), 0.0);
    if request.guess.a_points().is_none() {
        // a piecewise-constant s̈: its mean at each point
        let a = request.guess.a();
        for k in 0..=p.n {
            let (l, r) = (a[k.saturating_sub(1)], a[k.min(p.n - 1)]);
            x[2 * k + 1] = 0.5 * (l + r) / request.scale;
        }
    }
    for k in 0..=p.n {
        x[2 * k] = x[2 * k].max(1e-3);
    }
    for (v, fixed) in x.iter_mut().zip(&p.fixed) {
        if let Some(f) = fixed {
            *v = *f;
        }
    }
    let mut st = State {
        x,
        y: vec![0.0; p.n],
        s: vec![0.0; sides.len()],
        z: vec![0.0; sides.len()],
        sq: vec![0.0; p.quadratic.len()],
        zq: vec![0.0; p.quadratic.len()],
    };
    let zero_duals = st.clone();
    if let Some(ev) = Eval::at(p, sides, &zero_duals) {
        for (i, side) in sides.iter().enumerate() {
            let room = -ev.g[i];
            let domain = side.sign < 0.0 && side.row < p.domain;
            st.s[i] = if domain {
                room
            } else {
                room.max(INITIAL_SLACK)
            };
            st.z[i] = INITIAL_SLACK / st.s[i];
        }
        for (i, g) in ev.gq.iter().enumerate() {
            st.sq[i] = (-g).max(INITIAL_SLACK);
            st.zq[i] = INITIAL_SLACK / st.sq[i];
        }
    }
    st
}

/// Mehrotra's predictor–corrector: the affine direction, the target `σμ` with
/// `σ = (μ_aff/μ)³` (not below `mu_floor`), the corrected direction, and the step to
/// [`STEP_FRACTION`] of the boundary; returns the step taken.
fn predictor_corrector(
    p: &Program,
    sides: &[Side],
    st: &mut State,
    ev: &Eval,
    kkt: &Kkt,
    mu_floor: f64,
) -> f64 {
    let m = (st.s.len() + st.sq.len()).max(1) as f64;
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mu = (dot(&st.s, &st.z) + dot(&st.sq, &st.zq)) / m;
    let rc: Vec<f64> = st.s.iter().zip(&st.z).map(|(s, z)| s * z).collect();
    let rcq: Vec<f64> = st.sq.iter().zip(&st.zq).map(|(s, z)| s * z).collect();
    let aff = kkt.direction(p, sides, st, ev, (&rc, &rcq));
    let alpha = max_step(st, &aff).min(1.0);
    let after = |s: &[f64], ds: &[f64], z: &[f64], dz: &[f64]| -> f64 {
        (0..s.len())
            .map(|i| (s[i] + alpha * ds[i]) * (z[i] + alpha * dz[i]))
            .sum()
    };
    let mu_aff =
        (after(&st.s, &aff.s, &st.z, &aff.z) + after(&st.sq, &aff.sq, &st.zq, &aff.zq)) / m;
    let target = ((mu_aff / mu).clamp(0.0, 1.0).powi(3) * mu).max(mu_floor.min(mu));
    let rc: Vec<f64> = (0..rc.len())
        .map(|i| rc[i] + aff.s[i] * aff.z[i] - target)
        .collect();
    let rcq: Vec<f64> = (0..rcq.len())
        .map(|i| rcq[i] + aff.sq[i] * aff.zq[i] - target)
        .collect();
    let d = kkt.direction(p, sides, st, ev, (&rc, &rcq));
    let alpha = (STEP_FRACTION * max_step(st, &d)).min(1.0);
    advance(st, &d, alpha);
    alpha
}

/// The largest step keeping every slack and multiplier positive.
fn max_step(st: &State, d: &Step) -> f64 {
    let mut alpha = f64::INFINITY;
    for (v, dv) in [
        (&st.s, &d.s),
        (&st.z, &d.z),
        (&st.sq, &d.sq),
        (&st.zq, &d.zq),
    ] {
        for (x, dx) in v.iter().zip(dv.iter()) {
            if *dx < 0.0 {
                alpha = alpha.min(-x / dx);
            }
        }
    }
    alpha
}

fn advance(st: &mut State, d: &Step, alpha: f64) {
    let pairs: [(&mut Vec<f64>, &Vec<f64>); 6] = [
        (&mut st.x, &d.x),
        (&mut st.y, &d.y),
        (&mut st.s, &d.s),
        (&mut st.z, &d.z),
        (&mut st.sq, &d.sq),
        (&mut st.zq, &d.zq),
    ];
    for (v, dv) in pairs {
        v.iter_mut()
            .zip(dv.iter())
            .for_each(|(x, dx)| *x += alpha * dx);
    }
}
