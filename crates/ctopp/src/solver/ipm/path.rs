//! The path-space interior point: the SOCP of formulation §2 with its cones eliminated, solved
//! over the interior speeds² `β` alone (and the torque-variation bounds `u`, eliminated from
//! each Newton step), whose Newton matrix is banded: tridiagonal, pentadiagonal with `u`.
//!
//! At the optimum every cone of the program is tight (`γ_k = √β_k`, `ν_k ε_k = 1 + γ₁‖τ̃_k‖²`),
//! so the program is `min f(β)  s.t.  Gβ + s = h, s ≥ 0` with the smooth convex
//! `f(β) = Σ_k 2Δs_k (1 + γ₁‖τ̃_k‖²)/(√(σ_k β_k) + √(σ_{k+1} β_{k+1}))` ([`PathForm`]) and `G`
//! the program's nonnegative rows, each on up to three neighbouring `β`; a torque-variation
//! bound `u` (objective `γ₂ u`) sits in exactly two rows, `u ∓ d(β) ≥ 0`. A primal–dual Newton
//! step solves `(∇²f + Gᵀ Z S⁻¹ G) Δ = r`; eliminating each `Δu` from its two rows leaves
//! `4 D₁D₂/(D₁ + D₂) ∇d ∇dᵀ` on `Δβ`, so the matrix is banded and the solve O(N) with a small
//! constant — a few passes over the rows, not the dozens over the cones' rows of the conic
//! method.
//! Mehrotra's predictor–corrector, with a backtracking on the residual for the nonlinear `f`.
//!
//! The answer is certified on the conic program itself: the conic primal is rebuilt from `β`
//! (cones tight), the conic dual from the row multipliers, each cone's multiplier fixed by the
//! stationarity of its own variables (`ν_k`, then `γ_k`), and [`ConicProgram::certificate`]
//! computes gap and residuals as for any solver. Anything short of a certified optimum returns
//! `None`, and the caller uses the conic interior point.

// Kernels index several arrays by the same row; index loops say that more plainly.
#![allow(clippy::needless_range_loop)]

mod band;
mod certify;
mod layout;
mod newton;
mod objective;

use crate::solver::interface::Certificate;
use crate::solver::ipm::kkt::Csr;
use crate::solver::ipm::path::layout::{dot, dot3, PathProgram, State};
use crate::solver::ipm::path::newton::Work;
use crate::solver::socp::ConicProgram;

/// Fraction of the step to the boundary.
const STEP_FRACTION: f64 = 0.99;
/// Refinement starts once the relative gap is below this.
const REFINE_BELOW_GAP: f64 = 1e-4;
/// The iterate is certified once its complementarity gap, relative to `f`, and its
/// residuals are below this fraction of the requested tolerance, the conic certificate's gap
/// being close to it; if that fails, again below the second, safer fraction.
/// Past these, each failed certification lowers the target 100-fold, up to
/// `CERTIFY_ATTEMPTS` tries in all.
const EARLY_MARGIN: f64 = 0.5;
const GAP_MARGIN: f64 = 0.05;
const CERTIFY_ATTEMPTS: u32 = 4;
/// After the first failed certification, at most this many more iterations (an iterate
/// whose dual residual has stalled above what the certificate needs does not recover).
const RETRY_ITERATIONS: u32 = 10;
/// The start puts each variation bound this many times its centring slack above what its
/// rows need.
const PAIR_SLACK: f64 = 4.0;

/// The path-form interior point's answer: the conic program's `x` (cones tight) and ctopp's
/// certificate of it on that program.
#[derive(Debug, Clone)]
pub struct PathSolution {
    /// The conic program's variables.
    pub x: Vec<f64>,
    /// Gap and residuals on the conic program.
    pub certificate: Certificate,
    /// Interior-point iterations.
    pub iterations: u32,
}

/// Solves `program` in path form when it has one; `None` when it has none, when the rows do
/// not have the banded shape, or when the method does not reach a certified optimum
/// within `tolerance` (gap and residuals, as in [`Certificate`]).
pub(crate) fn solve(
    program: &ConicProgram,
    rows: &Csr,
    tolerance: f64,
    max_iterations: u32,
    verbose: bool,
) -> Option<PathSolution> {
    let form = program.path_form.as_ref()?;
    let t0 = std::time::Instant::now();
    let path = PathProgram::new(form, program, rows)?;
    let t1 = t0.elapsed();
    let certify = |state: &State, iterations: u32| {
        let t2 = t0.elapsed();
        let (x, s, z) = path.conic_pair(program, rows, state)?;
        let certificate = program.certificate(&x, &s, &z);
        if verbose {
            eprintln!("path ipm: {iterations} iterations, {certificate:?}");
            eprintln!(
                "path ipm: set-up {t1:?}, iterations {:?}, certificate {:?}",
                t2 - t1,
                t0.elapsed() - t2
            );
        }
        let ok = certificate.relative_gap <= tolerance
            && certificate.primal_residual <= tolerance
            && certificate.dual_residual <= tolerance;
        ok.then_some(PathSolution {
            x,
            certificate,
            iterations,
        })
    };
    path.iterate(tolerance, max_iterations, verbose, certify)
}

impl PathProgram<'_> {
    /// The interior point, until `certify` accepts an iterate (given with its iteration
    /// count): first tried once the iterate meets `EARLY_MARGIN × tol`, then at
    /// `GAP_MARGIN × tol` and below; `None` without convergence.
    fn iterate<T>(
        &self,
        tol: f64,
        max_iterations: u32,
        verbose: bool,
        certify: impl Fn(&State, u32) -> Option<T>,
    ) -> Option<T> {
        let (n, m) = (self.n, self.slots());
        let mut st = self.initial_point()?;
        let mut w = Work::new(n, self.u_cost.len(), m);
        let norm_h = 1.0
            + self
                .rows
                .iter()
                .map(|r| r.h.abs())
                .chain(self.pairs.iter().flat_map(|p| p.h.map(f64::abs)))
                .fold(0.0f64, f64::max);
        // the certification targets: EARLY_MARGIN, GAP_MARGIN, then 100× lower each time
        let (mut target, mut attempts, mut give_up) = (EARLY_MARGIN * tol, 0, max_iterations);
        // the best iterate with the gap and the primal residual met, by dual residual
        let mut best: Option<(f64, State, u32)> = None;
        for iter in 0..=max_iterations {
            crate::cancel::checkpoint().ok()?; // the caller's fallback sees the token too
            let fx = self.objective(&st.x, &mut w.grad, &mut w.h_diag, &mut w.h_off)?
                + dot(&self.u_cost, &st.x[self.u_offset()..]);
            // one pass: residuals, s∘z (the predictor's right-hand side), the Newton matrix
            let (pres, dres, sz, mut matrix) = self.residuals_and_matrix(&st, &mut w);
            let mu = sz / m as f64;
            let gap = mu * m as f64 / fx.abs().max(1e-12);
            let norm_g = 1.0
                + w.grad
                    .iter()
                    .chain(&self.u_cost)
                    .fold(0.0f64, |a, v| a.max(v.abs()));
            let (pres, dres) = (pres / norm_h, dres / norm_g);
            if verbose {
                eprintln!(
                    "path ipm {iter:3}  f {fx:+.10e}  gap {gap:.2e}  pres {pres:.2e}  dres {dres:.2e}"
                );
            }
            if gap <= target && pres <= target {
                if dres <= target {
                    // the scratch is freed while certifying (the conic pair is as large), and
                    // rebuilt at this iterate if the iterations go on
                    w.release();
                    if let Some(answer) = certify(&st, iter) {
                        return Some(answer);
                    }
                    w = Work::new(n, self.u_cost.len(), m);
                    self.objective(&st.x, &mut w.grad, &mut w.h_diag, &mut w.h_off)?;
                    matrix = self.residuals_and_matrix(&st, &mut w).3;
                    attempts += 1;
                    if attempts == CERTIFY_ATTEMPTS {
                        return None;
                    }
                    target = (GAP_MARGIN * tol).min(1e-2 * target);
                    give_up = give_up.min(iter + RETRY_ITERATIONS);
                    best = None;
                } else {
                    if best.as_ref().is_none_or(|b| dres < b.0) {
                        best = Some((dres, st.clone(), iter));
                    }
                    // pushing the gap further only loses accuracy
                    if gap <= 1e-4 * target {
                        break;
                    }
                }
            }
            if iter >= give_up {
                break;
            }
            let band = matrix.factor()?;
            // refinement costs passes over the rows; early iterations do not need it
            let refine = gap <= REFINE_BELOW_GAP;
            // predictor (r_c = s∘z, set above)
            self.direction(&st, &band, false, 0.0, &mut w);
            let alpha_aff = max_step(&st, &w, 1.0);
            // one pass: μ after the affine step, and the corrector's s∘z + Δs_a∘Δz_a
            let mut mu_aff = 0.0;
            let (s, z, ds, dz, rc) = (
                &st.s[..m],
                &st.z[..m],
                &w.ds[..m],
                &w.dz[..m],
                &mut w.rc[..m],
            );
            for r in 0..m {
                mu_aff += (s[r] + alpha_aff * ds[r]) * (z[r] + alpha_aff * dz[r]);
                rc[r] = s[r] * z[r] + ds[r] * dz[r];
            }
            let sigma = (mu_aff / m as f64 / mu).clamp(0.0, 1.0).powi(3);
            // corrector: r_c − σμ
            self.direction(&st, &band, refine, sigma * mu, &mut w);
            let alpha = (STEP_FRACTION * max_step(&st, &w, f64::INFINITY)).min(1.0);
            // β ≥ 0 is a row, so f stays defined (checked at the next evaluation)
            for (x, d) in st.x.iter_mut().zip(&w.dx) {
                *x += alpha * d;
            }
            for (s, ds) in st.s.iter_mut().zip(&w.ds) {
                *s += alpha * ds;
            }
            for (z, dz) in st.z.iter_mut().zip(&w.dz) {
                *z += alpha * dz;
            }
        }
        drop(w);
        best.and_then(|(_, st, iter)| certify(&st, iter))
    }

    /// Infeasible start: `β = 0.9` (near the reference profile), slacks of at least 0.1,
    /// `z = μ₀/s` with `μ₀` making the gap equal to `f`; each `u` above what its rows need by
    /// `PAIR_SLACK` times the slack that centres the tighter one at `z = γ₂/2`, its slacks
    /// exact.
    fn initial_point(&self) -> Option<State> {
        let (n, uo, first) = (self.n, self.u_offset(), self.first_pair_row());
        let mut x = vec![0.9; uo + self.u_cost.len()];
        x[n..uo].fill(0.0);
        let (mut g, mut d, mut o) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let fx = self.objective(&x, &mut g, &mut d, &mut o)?;
        let mu0 = fx.abs().max(1e-6) / self.slots() as f64;
        let mut s = Vec::with_capacity(self.slots());
        let mut z = Vec::with_capacity(self.slots());
        for r in &self.rows {
            let sr = (r.h - dot3(&r.a, &x[r.j as usize..])).max(0.1);
            s.push(sr);
            z.push(mu0 / sr);
        }
        for range in &self.ranges {
            let gb = dot3(&range.g, &x[range.j as usize..]);
            for sr in [range.h[0] - gb, range.h[1] + gb] {
                let sr = sr.max(0.1);
                s.push(sr);
                z.push(mu0 / sr);
            }
        }
        debug_assert_eq!(s.len(), first);
        // a variation pair starts feasible at its own (small) scale, and dual feasible on u:
        // z₁ + z₂ = γ₂ (the slack floor above is in the speed rows' units, far too large here)
        for (p, (pair, cost)) in self.pairs.iter().zip(&self.u_cost).enumerate() {
            let alpha = -pair.a_u;
            let gb = dot3(&pair.g, &x[pair.j as usize..]);
            let need = ((gb - pair.h[0]) / alpha).max((-gb - pair.h[1]) / alpha);
            let u = need + PAIR_SLACK * 2.0 * mu0 / (cost * alpha).max(f64::MIN_POSITIVE);
            x[uo + p] = u;
            s.push(pair.h[0] - gb + alpha * u);
            s.push(pair.h[1] + gb + alpha * u);
            z.extend([0.5 * cost / alpha; 2]);
        }
        Some(State { x, s, z })
    }
}

/// Largest `α ≤ cap` keeping `s + αΔs ≥ 0` and `z + αΔz ≥ 0`.
fn max_step(st: &State, w: &Work, cap: f64) -> f64 {
    step_to_boundary(&st.s, &st.z, &w.ds, &w.dz, cap)
}

/// Largest `α ≤ cap` keeping `s + αΔs ≥ 0` and `z + αΔz ≥ 0`: `1/max(−Δv/v)`, over four
/// independent lanes (no loop-carried dependence between neighbouring entries).
fn step_to_boundary(s: &[f64], z: &[f64], ds: &[f64], dz: &[f64], cap: f64) -> f64 {
    fn worst(v: &[f64], dv: &[f64]) -> f64 {
        let mut lanes = [0.0f64; 4];
        let (vc, dc) = (v.chunks_exact(4), dv.chunks_exact(4));
        let tail = vc.remainder().iter().zip(dc.remainder());
        for (v, dv) in vc.zip(dc) {
            for k in 0..4 {
                let r = -dv[k] / v[k];
                if r > lanes[k] {
                    lanes[k] = r;
                }
            }
        }
        let tail = tail.fold(0.0f64, |m, (&v, &dv)| m.max(-dv / v));
        lanes.iter().fold(tail, |m, &r| m.max(r))
    }
    let w = worst(s, ds).max(worst(z, dz));
    if w > 0.0 {
        (1.0 / w).min(cap)
    } else {
        cap
    }
}
