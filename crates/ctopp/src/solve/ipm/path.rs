//! The path-space interior point: the SOCP of formulation §2 with its cones eliminated, solved
//! over the interior speeds² `β` alone, whose Newton matrix is tridiagonal.
//!
//! At the optimum every cone of the program is tight (`γ_k = √β_k`, `ν_k ε_k = 1 + γ₁‖τ̃_k‖²`),
//! so the program is `min f(β)  s.t.  Gβ + s = h, s ≥ 0` with the smooth convex
//! `f(β) = Σ_k 2Δs_k (1 + γ₁‖τ̃_k‖²)/(√(σ_k β_k) + √(σ_{k+1} β_{k+1}))` ([`PathForm`]) and `G`
//! the program's nonnegative rows, each on two neighbouring `β`. A primal–dual Newton step
//! solves `(∇²f + Gᵀ Z S⁻¹ G) Δβ = r`, tridiagonal, in O(N) with a small constant — one pass
//! over the rows, not the dozens over the cones' rows the conic method needs.
//! Mehrotra's predictor–corrector, with a backtracking on the residual for the nonlinear `f`.
//!
//! The answer is certified on the conic program itself: the conic primal is rebuilt from `β`
//! (cones tight), the conic dual from the row multipliers, each cone's multiplier fixed by the
//! stationarity of its own variables (`ν_k`, then `γ_k`), and [`ConicProgram::certificate`]
//! computes gap and residuals as for any solver. Anything short of a certified optimum returns
//! `None`, and the caller uses the conic interior point.

// Kernels index several arrays by the same row; index loops say that more plainly.
#![allow(clippy::needless_range_loop)]

use super::kkt::Csr;
use crate::solve::socp::{ConicProgram, PathForm};
use crate::solve::Certificate;

/// Fraction of the step to the boundary.
const STEP_FRACTION: f64 = 0.99;
/// Regularization of the Newton matrix's diagonal, relative to each entry.
const REGULARIZATION: f64 = 1e-14;
/// Iterative-refinement steps per Newton solve.
const REFINE_STEPS: usize = 3;
/// Stop when the complementarity gap, relative to `f`, is below this fraction of the
/// requested tolerance (the conic certificate's gap then meets it).
const GAP_MARGIN: f64 = 0.05;

/// A row `s = h − (a₀ β_j + a₁ β_{j+1}) ≥ 0` (`a₁ = 0` for a row on one `β`).
#[derive(Debug, Clone, Copy)]
struct Row {
    j: usize,
    a: [f64; 2],
    h: f64,
}

/// The program in path form, with the positivity rows `β ≥ 0` appended.
struct PathProgram<'a> {
    form: &'a PathForm,
    rows: Vec<Row>,
    n: usize,
}

/// Primal–dual iterate.
#[derive(Clone)]
struct State {
    x: Vec<f64>,
    s: Vec<f64>,
    z: Vec<f64>,
}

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
/// not have the two-neighbour shape, or when the method does not reach a certified optimum
/// within `tolerance` (gap and residuals, as in [`Certificate`]).
pub(crate) fn solve(
    program: &ConicProgram,
    rows: &Csr,
    tolerance: f64,
    max_iterations: u32,
    verbose: bool,
) -> Option<PathSolution> {
    let form = program.path_form.as_ref()?;
    let path = PathProgram::new(form, program, rows)?;
    let (state, iterations) = path.iterate(tolerance, max_iterations, verbose)?;
    let (x, s, z) = conic_pair(program, rows, form, &state)?;
    let certificate = program.certificate(&x, &s, &z);
    if verbose {
        eprintln!("path ipm: {iterations} iterations, {certificate:?}");
    }
    let ok = certificate.relative_gap <= tolerance
        && certificate.primal_residual <= tolerance
        && certificate.dual_residual <= tolerance;
    ok.then_some(PathSolution {
        x,
        certificate,
        iterations,
    })
}

impl<'a> PathProgram<'a> {
    fn new(form: &'a PathForm, program: &ConicProgram, a: &Csr) -> Option<Self> {
        let n = form.intervals.checked_sub(1)?;
        if n == 0 || form.nonneg == 0 {
            return None;
        }
        let mut rows = Vec::with_capacity(form.nonneg + n);
        for r in 0..form.nonneg {
            let range = a.rowptr[r]..a.rowptr[r + 1];
            let (cols, vals) = (&a.colval[range.clone()], &a.nzval[range]);
            let row = match (cols, vals) {
                ([], []) => continue,
                ([j], [v]) => Row {
                    j: *j,
                    a: [*v, 0.0],
                    h: program.b[r],
                },
                ([j0, j1], [v0, v1]) if *j1 == *j0 + 1 => Row {
                    j: *j0,
                    a: [*v0, *v1],
                    h: program.b[r],
                },
                _ => return None,
            };
            if row.j >= n || (row.a[1] != 0.0 && row.j + 1 >= n) {
                return None;
            }
            rows.push(row);
        }
        // β ≥ 0, as s = β
        rows.extend((0..n).map(|j| Row {
            j,
            a: [-1.0, 0.0],
            h: 0.0,
        }));
        // an empty row was skipped: then its multiplier is 0 and the mapping below needs the
        // one-to-one order, so refuse
        (rows.len() == form.nonneg + n).then_some(PathProgram { form, rows, n })
    }

    #[inline]
    fn row_value(&self, r: &Row, x: &[f64]) -> f64 {
        let mut v = r.a[0] * x[r.j];
        if r.a[1] != 0.0 {
            v += r.a[1] * x[r.j + 1];
        }
        v
    }

    /// `β_k` with the fixed ends (`β ≡ 1` there, its `σ` being the end value).
    #[inline]
    fn beta(&self, x: &[f64], k: usize) -> f64 {
        if k == 0 || k == self.form.intervals {
            1.0
        } else {
            x[k - 1]
        }
    }

    /// `f`, its gradient and its tridiagonal Hessian (`diag`, `off[j]` = entry `(j, j+1)`);
    /// `None` outside the domain.
    fn objective(
        &self,
        x: &[f64],
        grad: &mut [f64],
        diag: &mut [f64],
        off: &mut [f64],
    ) -> Option<f64> {
        grad.iter_mut().for_each(|v| *v = 0.0);
        diag.iter_mut().for_each(|v| *v = 0.0);
        off.iter_mut().for_each(|v| *v = 0.0);
        let f = self.form;
        let mut total = 0.0;
        for k in 0..f.intervals {
            let (b0, b1) = (self.beta(x, k), self.beta(x, k + 1));
            if !(b0 >= 0.0 && b1 >= 0.0) {
                return None;
            }
            let (r0, r1) = (f.root[k], f.root[k + 1]);
            let (q0, q1) = (b0.sqrt(), b1.sqrt());
            let d = r0 * q0 + r1 * q1;
            if d.is_nan() || d <= 0.0 {
                return None;
            }
            // ∂D/∂β and ∂²D/∂β² (no cross term); only for free β (q > 0 there)
            let free = [k > 0, k + 1 < f.intervals];
            let dd = [
                if free[0] { 0.5 * r0 / q0 } else { 0.0 },
                if free[1] { 0.5 * r1 / q1 } else { 0.0 },
            ];
            let d2 = [
                if free[0] { -0.25 * r0 / (q0 * b0) } else { 0.0 },
                if free[1] { -0.25 * r1 / (q1 * b1) } else { 0.0 },
            ];
            // E = 1 + γ₁‖τ̃‖², ∇E, ∇²E
            let (mut e, mut de, mut d2e) = (1.0, [0.0; 2], [0.0; 3]);
            if f.energy > 0.0 {
                for t in &f.torque[k * f.dof..(k + 1) * f.dof] {
                    let tau = t[0] * b0 + t[1] * b1 + t[2];
                    e += f.energy * tau * tau;
                    de[0] += 2.0 * f.energy * tau * t[0];
                    de[1] += 2.0 * f.energy * tau * t[1];
                    d2e[0] += 2.0 * f.energy * t[0] * t[0];
                    d2e[1] += 2.0 * f.energy * t[0] * t[1];
                    d2e[2] += 2.0 * f.energy * t[1] * t[1];
                }
            }
            let c = f.two_ds[k];
            total += c * e / d;
            // f_k = c E / D
            let g = [
                c * (de[0] / d - e * dd[0] / (d * d)),
                c * (de[1] / d - e * dd[1] / (d * d)),
            ];
            let hess = |p: usize, q: usize, e2: f64| {
                let d2pq = if p == q { d2[p] } else { 0.0 };
                c * (e2 / d - (de[p] * dd[q] + dd[p] * de[q]) / (d * d) - e * d2pq / (d * d)
                    + 2.0 * e * dd[p] * dd[q] / (d * d * d))
            };
            let h00 = hess(0, 0, d2e[0]);
            let h01 = hess(0, 1, d2e[1]);
            let h11 = hess(1, 1, d2e[2]);
            if free[0] {
                grad[k - 1] += g[0];
                diag[k - 1] += h00;
            }
            if free[1] {
                grad[k] += g[1];
                diag[k] += h11;
            }
            if free[0] && free[1] {
                off[k - 1] += h01;
            }
        }
        Some(total)
    }

    /// The interior point; the final state and the iterations, or `None` without convergence.
    fn iterate(&self, tol: f64, max_iterations: u32, verbose: bool) -> Option<(State, u32)> {
        let (n, m) = (self.n, self.rows.len());
        let mut st = self.initial_point()?;
        let (mut grad, mut diag, mut off) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let norm_h = 1.0 + self.rows.iter().fold(0.0f64, |a, r| a.max(r.h.abs()));
        let mut w = Work::new(n, m);
        let target = GAP_MARGIN * tol;
        // the best iterate with the gap and the primal residual met, by dual residual
        let mut best: Option<(f64, State, u32)> = None;
        for iter in 0..=max_iterations {
            let fx = self.objective(&st.x, &mut grad, &mut diag, &mut off)?;
            let (pres, dres) = self.residuals(&st, &grad, &mut w);
            let mu = dot(&st.s, &st.z) / m as f64;
            let gap = mu * m as f64 / fx.abs().max(1e-12);
            let norm_g = 1.0 + grad.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let (pres, dres) = (pres / norm_h, dres / norm_g);
            if verbose {
                eprintln!(
                    "path ipm {iter:3}  f {fx:+.10e}  gap {gap:.2e}  pres {pres:.2e}  dres {dres:.2e}"
                );
            }
            if gap <= target && pres <= target {
                if dres <= target {
                    return Some((st, iter));
                }
                if best.as_ref().is_none_or(|b| dres < b.0) {
                    best = Some((dres, st.clone(), iter));
                }
                // pushing the gap further only loses accuracy
                if gap <= 1e-4 * target {
                    break;
                }
            }
            if iter == max_iterations {
                break;
            }
            w.h_diag.copy_from_slice(&diag);
            w.h_off.copy_from_slice(&off);
            // Newton matrix ∇²f + Gᵀ D G, D = z/s
            for (r, row) in self.rows.iter().enumerate() {
                let dr = st.z[r] / st.s[r];
                diag[row.j] += dr * row.a[0] * row.a[0];
                if row.a[1] != 0.0 {
                    diag[row.j + 1] += dr * row.a[1] * row.a[1];
                    off[row.j] += dr * row.a[0] * row.a[1];
                }
            }
            // relative to each entry: one active row's huge z/s must not freeze the others
            diag.iter_mut()
                .for_each(|v| *v += REGULARIZATION * v.abs() + f64::MIN_POSITIVE);
            let ldl = Tridiagonal::factor(&diag, &off)?;
            // predictor
            for r in 0..m {
                w.rc[r] = st.s[r] * st.z[r];
            }
            self.direction(&st, &ldl, &mut w);
            let alpha_aff = max_step(&st, &w, 1.0);
            let mu_aff = (0..m)
                .map(|r| (st.s[r] + alpha_aff * w.ds[r]) * (st.z[r] + alpha_aff * w.dz[r]))
                .sum::<f64>()
                / m as f64;
            let sigma = (mu_aff / mu).clamp(0.0, 1.0).powi(3);
            // corrector
            for r in 0..m {
                w.rc[r] = st.s[r] * st.z[r] + w.ds[r] * w.dz[r] - sigma * mu;
            }
            self.direction(&st, &ldl, &mut w);
            let mut alpha = (STEP_FRACTION * max_step(&st, &w, f64::INFINITY)).min(1.0);
            // backtrack while f leaves its domain (β ≥ 0 is a row, so this is rare)
            let mut next = st.clone();
            loop {
                for j in 0..n {
                    next.x[j] = st.x[j] + alpha * w.dx[j];
                }
                for r in 0..m {
                    next.s[r] = st.s[r] + alpha * w.ds[r];
                    next.z[r] = st.z[r] + alpha * w.dz[r];
                }
                if self
                    .objective(&next.x, &mut grad, &mut diag, &mut off)
                    .is_some()
                {
                    break;
                }
                alpha *= 0.5;
                if alpha < 1e-12 {
                    return None;
                }
            }
            st = next;
        }
        best.map(|(_, st, iter)| (st, iter))
    }

    /// Infeasible start: `β = 0.9` (near the reference profile), slacks of at least 0.1,
    /// `z = μ₀/s` with `μ₀` making the gap equal to `f`.
    fn initial_point(&self) -> Option<State> {
        let n = self.n;
        let x = vec![0.9; n];
        let (mut g, mut d, mut o) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let fx = self.objective(&x, &mut g, &mut d, &mut o)?;
        let s: Vec<f64> = self
            .rows
            .iter()
            .map(|r| (r.h - self.row_value(r, &x)).max(0.1))
            .collect();
        let m = s.len() as f64;
        let mu0 = fx.abs().max(1e-6) / m;
        let z = s.iter().map(|s| mu0 / s).collect();
        Some(State { x, s, z })
    }

    /// Fills `w.rp = Gx + s − h`, `w.rd = ∇f + Gᵀz`; returns their ∞-norms.
    fn residuals(&self, st: &State, grad: &[f64], w: &mut Work) -> (f64, f64) {
        w.rd.copy_from_slice(grad);
        let mut pres = 0.0f64;
        for (r, row) in self.rows.iter().enumerate() {
            // s = h − a·x: G = a in Gx + s = h
            let rp = self.row_value(row, &st.x) + st.s[r] - row.h;
            w.rp[r] = rp;
            pres = pres.max(rp.abs());
            w.rd[row.j] += row.a[0] * st.z[r];
            if row.a[1] != 0.0 {
                w.rd[row.j + 1] += row.a[1] * st.z[r];
            }
        }
        let dres = w.rd.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        (pres, dres)
    }

    /// The Newton direction for the residuals in `w` and the complementarity right-hand side
    /// `w.rc`, refined on the unreduced system (the reduction multiplies rounding by
    /// `z/s`, huge on active rows).
    fn direction(&self, st: &State, ldl: &Tridiagonal, w: &mut Work) {
        let m = self.rows.len();
        self.newton(
            st, ldl, &w.rd, &w.rp, &w.rc, &mut w.dx, &mut w.ds, &mut w.dz,
        );
        for _ in 0..REFINE_STEPS {
            // e = the right-hand sides minus the system applied to the direction
            let (ed, ep, ec) = (&mut w.ed, &mut w.ep, &mut w.ec);
            for j in 0..self.n {
                let mut hx = w.h_diag[j] * w.dx[j];
                if j > 0 {
                    hx += w.h_off[j - 1] * w.dx[j - 1];
                }
                if j + 1 < self.n {
                    hx += w.h_off[j] * w.dx[j + 1];
                }
                ed[j] = -w.rd[j] - hx;
            }
            for (r, row) in self.rows.iter().enumerate() {
                ed[row.j] -= row.a[0] * w.dz[r];
                if row.a[1] != 0.0 {
                    ed[row.j + 1] -= row.a[1] * w.dz[r];
                }
                ep[r] = -w.rp[r] - self.row_value(row, &w.dx) - w.ds[r];
                ec[r] = -w.rc[r] - st.z[r] * w.ds[r] - st.s[r] * w.dz[r];
            }
            // the correction solves the system with right-hand sides e, i.e. residuals −e
            ed.iter_mut().for_each(|v| *v = -*v);
            ep.iter_mut().for_each(|v| *v = -*v);
            ec.iter_mut().for_each(|v| *v = -*v);
            let (mut cx, mut cs, mut cz) = (
                std::mem::take(&mut w.cx),
                std::mem::take(&mut w.cs),
                std::mem::take(&mut w.cz),
            );
            self.newton(st, ldl, &w.ed, &w.ep, &w.ec, &mut cx, &mut cs, &mut cz);
            for j in 0..self.n {
                w.dx[j] += cx[j];
            }
            for r in 0..m {
                w.ds[r] += cs[r];
                w.dz[r] += cz[r];
            }
            (w.cx, w.cs, w.cz) = (cx, cs, cz);
        }
    }

    /// Solves `H Δx + GᵀΔz = −r_d`, `GΔx + Δs = −r_p`, `ZΔs + SΔz = −r_c` by the reduction
    /// `(H + GᵀDG) Δx = −r_d − Gᵀ(D r_p − r_c/s)`, `Δz = D(GΔx + r_p) − r_c/s`,
    /// `Δs = −r_p − GΔx` (`G = a` per row, `D = z/s`).
    #[allow(clippy::too_many_arguments)]
    fn newton(
        &self,
        st: &State,
        ldl: &Tridiagonal,
        rd: &[f64],
        rp: &[f64],
        rc: &[f64],
        dx: &mut [f64],
        ds: &mut [f64],
        dz: &mut [f64],
    ) {
        for j in 0..self.n {
            dx[j] = -rd[j];
        }
        for (r, row) in self.rows.iter().enumerate() {
            let t = (st.z[r] * rp[r] - rc[r]) / st.s[r];
            dx[row.j] -= row.a[0] * t;
            if row.a[1] != 0.0 {
                dx[row.j + 1] -= row.a[1] * t;
            }
        }
        ldl.solve(dx);
        for (r, row) in self.rows.iter().enumerate() {
            let gdx = self.row_value(row, dx);
            dz[r] = (st.z[r] * (gdx + rp[r]) - rc[r]) / st.s[r];
            ds[r] = -rp[r] - gdx;
        }
    }
}

/// Largest `α ≤ cap` keeping `s + αΔs ≥ 0` and `z + αΔz ≥ 0`.
fn max_step(st: &State, w: &Work, cap: f64) -> f64 {
    let mut alpha = cap;
    for r in 0..st.s.len() {
        if w.ds[r] < 0.0 {
            alpha = alpha.min(-st.s[r] / w.ds[r]);
        }
        if w.dz[r] < 0.0 {
            alpha = alpha.min(-st.z[r] / w.dz[r]);
        }
    }
    alpha
}

/// Scratch of the iteration.
struct Work {
    rd: Vec<f64>,
    rp: Vec<f64>,
    rc: Vec<f64>,
    dx: Vec<f64>,
    ds: Vec<f64>,
    dz: Vec<f64>,
    /// `∇²f` alone (for the refinement's residual).
    h_diag: Vec<f64>,
    h_off: Vec<f64>,
    /// Refinement residuals and correction.
    ed: Vec<f64>,
    ep: Vec<f64>,
    ec: Vec<f64>,
    cx: Vec<f64>,
    cs: Vec<f64>,
    cz: Vec<f64>,
}

impl Work {
    fn new(n: usize, m: usize) -> Self {
        let (vn, vm) = (|| vec![0.0; n], || vec![0.0; m]);
        Work {
            rd: vn(),
            rp: vm(),
            rc: vm(),
            dx: vn(),
            ds: vm(),
            dz: vm(),
            h_diag: vn(),
            h_off: vn(),
            ed: vn(),
            ep: vm(),
            ec: vm(),
            cx: vn(),
            cs: vm(),
            cz: vm(),
        }
    }
}

/// `LDLᵀ` of a symmetric tridiagonal matrix.
struct Tridiagonal {
    d: Vec<f64>,
    l: Vec<f64>,
}

impl Tridiagonal {
    /// `None` when a pivot is not positive (the matrix is positive definite in exact
    /// arithmetic: `∇²f ⪰ 0`, `D > 0`, plus the regularization).
    fn factor(diag: &[f64], off: &[f64]) -> Option<Self> {
        let n = diag.len();
        let (mut d, mut l) = (vec![0.0; n], vec![0.0; n]);
        d[0] = diag[0];
        for j in 1..n {
            if d[j - 1].is_nan() || d[j - 1] <= 0.0 {
                return None;
            }
            l[j] = off[j - 1] / d[j - 1];
            d[j] = diag[j] - l[j] * off[j - 1];
        }
        (d[n - 1] > 0.0 && d.iter().all(|v| v.is_finite())).then_some(Tridiagonal { d, l })
    }

    fn solve(&self, x: &mut [f64]) {
        let n = x.len();
        for j in 1..n {
            x[j] -= self.l[j] * x[j - 1];
        }
        for j in 0..n {
            x[j] /= self.d[j];
        }
        for j in (0..n - 1).rev() {
            x[j] -= self.l[j + 1] * x[j + 1];
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The conic program's primal–dual pair from the path-form solution: `x` with the cones
/// tight, `s = b − Ax`, `z` = the row multipliers on the nonnegative block and, on each cone,
/// `θ J s` (complementary to its slack on the boundary) with `θ` from the stationarity of the
/// cone's own variables.
fn conic_pair(
    program: &ConicProgram,
    rows: &Csr,
    form: &PathForm,
    st: &State,
) -> Option<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let nb = form.intervals - 1;
    let mut x = vec![0.0; program.n_vars];
    x[..nb].copy_from_slice(&st.x);
    for k in 1..form.intervals {
        x[form.gamma(k)] = st.x[k - 1].max(0.0).sqrt();
    }
    let gamma = |k: usize| {
        if k == 0 || k == form.intervals {
            1.0
        } else {
            st.x[k - 1].max(0.0).sqrt()
        }
    };
    let beta = |k: usize| {
        if k == 0 || k == form.intervals {
            1.0
        } else {
            st.x[k - 1]
        }
    };
    for k in 0..form.intervals {
        let eps = (form.root[k] * gamma(k) + form.root[k + 1] * gamma(k + 1)) / form.e_ref[k];
        let mut e = 1.0;
        for t in &form.torque[k * form.dof..(k + 1) * form.dof] {
            let tau = t[0] * beta(k) + t[1] * beta(k + 1) + t[2];
            e += form.energy * tau * tau;
        }
        x[form.nu(k)] = e / eps;
    }
    let m = program.b.len();
    let mut s = program.b.clone();
    for r in 0..m {
        for p in rows.rowptr[r]..rows.rowptr[r + 1] {
            s[r] -= rows.nzval[p] * x[rows.colval[p]];
        }
    }
    let mut z = vec![0.0; m];
    z[..form.nonneg].copy_from_slice(&st.z[..form.nonneg]);
    cone_multipliers(program, rows, nb, &s, &mut z)?;
    Some((x, s, z))
}

/// A second-order cone's first row, dimension and `Aᵢᵀ J sᵢ` as `(column, value)` pairs.
type ConeColumns = (usize, usize, Vec<(usize, f64)>);

/// Sets each second-order cone's `z = θ J s` so that `(Aᵀz + q)_j = 0` on the columns past
/// `first_free` (the cones' own variables), peeling columns touched by one unknown cone.
fn cone_multipliers(
    program: &ConicProgram,
    rows: &Csr,
    first_free: usize,
    s: &[f64],
    z: &mut [f64],
) -> Option<()> {
    use clarabel::solver::SupportedConeT;
    let n = program.n_vars;
    // known part of Aᵀz + q
    let mut known = program.q.clone();
    for r in 0..z.len() {
        if z[r] != 0.0 {
            for p in rows.rowptr[r]..rows.rowptr[r + 1] {
                known[rows.colval[p]] += rows.nzval[p] * z[r];
            }
        }
    }
    // per cone: its first row, dimension and column vector c = Aᵢᵀ J sᵢ (sparse)
    let mut cones: Vec<ConeColumns> = Vec::new();
    let mut start = 0;
    for cone in &program.cones {
        match cone {
            SupportedConeT::NonnegativeConeT(d) => start += d,
            SupportedConeT::SecondOrderConeT(d) => {
                let mut c: Vec<(usize, f64)> = Vec::new();
                for r in start..start + d {
                    let js = if r == start { s[r] } else { -s[r] };
                    for p in rows.rowptr[r]..rows.rowptr[r + 1] {
                        let (j, v) = (rows.colval[p], rows.nzval[p] * js);
                        match c.iter_mut().find(|e| e.0 == j) {
                            Some(e) => e.1 += v,
                            None => c.push((j, v)),
                        }
                    }
                }
                cones.push((start, *d, c));
                start += d;
            }
            _ => return None,
        }
    }
    // columns ≥ first_free: the cones touching them
    let mut touching: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, (_, _, c)) in cones.iter().enumerate() {
        for &(j, v) in c {
            if j >= first_free && v != 0.0 {
                touching[j].push(i);
            }
        }
    }
    let mut unknown: Vec<usize> = touching.iter().map(|t| t.len()).collect();
    let mut theta: Vec<Option<f64>> = vec![None; cones.len()];
    let mut queue: Vec<usize> = (first_free..n).filter(|&j| unknown[j] == 1).collect();
    while let Some(j) = queue.pop() {
        let Some(&i) = touching[j].iter().find(|&&i| theta[i].is_none()) else {
            continue;
        };
        let cij = cones[i].2.iter().find(|e| e.0 == j).map_or(0.0, |e| e.1);
        if cij == 0.0 {
            return None;
        }
        let t = (-known[j] / cij).max(0.0);
        theta[i] = Some(t);
        for &(jj, v) in &cones[i].2 {
            known[jj] += t * v;
            if jj >= first_free && v != 0.0 {
                unknown[jj] -= 1;
                if unknown[jj] == 1 {
                    queue.push(jj);
                }
            }
        }
    }
    for (i, (start, d, _)) in cones.iter().enumerate() {
        let t = theta[i]?;
        for r in *start..start + d {
            z[r] = t * if r == *start { s[r] } else { -s[r] };
        }
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A path form of 5 intervals, 2 joints, rest at the start, moving at the end.
    fn form() -> PathForm {
        PathForm {
            intervals: 5,
            nonneg: 0,
            two_ds: vec![0.4, 0.3, 0.5, 0.4, 0.2],
            root: vec![0.0, 1.1, 0.9, 1.3, 0.7, 0.5],
            e_ref: vec![1.0; 5],
            energy: 0.7,
            dof: 2,
            torque: (0..10)
                .map(|i| {
                    let f = i as f64;
                    [0.3 - 0.05 * f, 0.1 * f - 0.2, 0.05 * f]
                })
                .collect(),
        }
    }

    #[test]
    fn gradient_and_hessian_match_finite_differences() {
        let form = form();
        let path = PathProgram {
            form: &form,
            rows: Vec::new(),
            n: 4,
        };
        let x = vec![0.8, 1.3, 0.6, 1.1];
        let (mut g, mut d, mut o) = (vec![0.0; 4], vec![0.0; 4], vec![0.0; 4]);
        path.objective(&x, &mut g, &mut d, &mut o).unwrap();
        let h = 1e-6;
        let eval = |x: &[f64]| {
            let (mut g, mut d, mut o) = (vec![0.0; 4], vec![0.0; 4], vec![0.0; 4]);
            let f = path.objective(x, &mut g, &mut d, &mut o).unwrap();
            (f, g)
        };
        for j in 0..4 {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[j] += h;
            xm[j] -= h;
            let ((fp, gp), (fm, gm)) = (eval(&xp), eval(&xm));
            let fd = (fp - fm) / (2.0 * h);
            assert!((fd - g[j]).abs() < 1e-7, "∂f/∂β{j}: {fd} vs {}", g[j]);
            let hjj = (gp[j] - gm[j]) / (2.0 * h);
            assert!((hjj - d[j]).abs() < 1e-6, "H{j}{j}: {hjj} vs {}", d[j]);
            if j + 1 < 4 {
                let hj1 = (gp[j + 1] - gm[j + 1]) / (2.0 * h);
                assert!(
                    (hj1 - o[j]).abs() < 1e-6,
                    "H{j}{}: {hj1} vs {}",
                    j + 1,
                    o[j]
                );
            }
        }
    }

    #[test]
    fn tridiagonal_solve_inverts_the_matrix() {
        let diag = [4.0, 5.0, 3.0, 6.0];
        let off = [1.0, -2.0, 0.5, 0.0];
        let ldl = Tridiagonal::factor(&diag, &off).unwrap();
        let mut x = vec![1.0, 2.0, 3.0, 4.0];
        ldl.solve(&mut x);
        let mul = |j: usize| {
            let mut v = diag[j] * x[j];
            if j > 0 {
                v += off[j - 1] * x[j - 1];
            }
            if j + 1 < 4 {
                v += off[j] * x[j + 1];
            }
            v
        };
        for (j, b) in [1.0, 2.0, 3.0, 4.0].iter().enumerate() {
            assert!((mul(j) - b).abs() < 1e-12);
        }
    }
}
