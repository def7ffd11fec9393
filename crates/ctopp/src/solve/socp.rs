//! The SOCP of SPEC §2 for Clarabel.
//!
//! Variables: `b_k` (k = 0…N), `a_k` (k < N), `c_k ≤ √b_k` (as `c_k² ≤ b_k`, interior k),
//! `d_k ≥ 1/(c_k + c_{k+1})`, and for the objective's extra terms `w_k` (energy of interval k)
//! and `u_ik ≥ |τ̃_ik − τ̃_i,k−1|`. Time is `Σ 2 Δs_k d_k`; the boundary `c_0, c_N` are the
//! constants `√b_0, √b_N`, which keeps every cone strictly feasible.

use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use super::{Certificate, SolveStatus, SolverReport, SolverSettings};
use crate::constraints::Constraints;
use crate::error::{Error, Result};
use crate::problem::{Limits, Objective};
use crate::profile::Profile;
use crate::samples::PathSamples;

/// A conic program `min qᵀx  s.t.  A x + s = b, s ∈ K` in triplet form.
#[derive(Debug, Default)]
pub struct ConicProgram {
    pub n_vars: usize,
    pub q: Vec<f64>,
    rows_i: Vec<usize>,
    rows_j: Vec<usize>,
    rows_v: Vec<f64>,
    pub b: Vec<f64>,
    pub cones: Vec<SupportedConeT<f64>>,
}

impl ConicProgram {
    /// Appends one row meaning `s = constant + Σ coef·x` (so `A = −coef`, `b = constant`).
    fn push(&mut self, terms: &[(usize, f64)], constant: f64) {
        let r = self.b.len();
        for &(j, v) in terms {
            if v != 0.0 {
                self.rows_i.push(r);
                self.rows_j.push(j);
                self.rows_v.push(-v);
            }
        }
        self.b.push(constant);
    }

    fn push_cone(&mut self, cone: SupportedConeT<f64>, rows_before: usize) {
        let dim = self.b.len() - rows_before;
        if dim > 0 {
            self.cones.push(match cone {
                SupportedConeT::ZeroConeT(_) => SupportedConeT::ZeroConeT(dim),
                SupportedConeT::NonnegativeConeT(_) => SupportedConeT::NonnegativeConeT(dim),
                other => other,
            });
        }
    }

    /// The constraint matrix in compressed-column form.
    pub fn matrix(&self) -> CscMatrix<f64> {
        CscMatrix::new_from_triplets(
            self.b.len(),
            self.n_vars,
            self.rows_i.clone(),
            self.rows_j.clone(),
            self.rows_v.clone(),
        )
    }

    /// Residuals and objectives of a primal-dual pair, computed here, not by the solver.
    pub fn certificate(&self, x: &[f64], s: &[f64], z: &[f64]) -> Certificate {
        let mut ax = vec![0.0; self.b.len()];
        let mut atz = vec![0.0; self.n_vars];
        for ((&i, &j), &v) in self.rows_i.iter().zip(&self.rows_j).zip(&self.rows_v) {
            ax[i] += v * x[j];
            atz[j] += v * z[i];
        }
        let inf_norm = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let primal_res: Vec<f64> = (0..self.b.len())
            .map(|i| ax[i] + s[i] - self.b[i])
            .collect();
        let dual_res: Vec<f64> = (0..self.n_vars).map(|j| atz[j] + self.q[j]).collect();
        let primal: f64 = self.q.iter().zip(x).map(|(q, x)| q * x).sum();
        let dual: f64 = -self.b.iter().zip(z).map(|(b, z)| b * z).sum::<f64>();
        Certificate {
            primal_objective: primal,
            dual_objective: dual,
            relative_gap: (primal - dual).abs() / primal.abs().max(1.0),
            primal_residual: inf_norm(&primal_res) / (1.0 + inf_norm(&self.b)),
            dual_residual: inf_norm(&dual_res) / (1.0 + inf_norm(&self.q)),
        }
    }
}

/// Indices of the variables in the SOCP's `x`.
struct Layout {
    n: usize,
    dof: usize,
    energy: bool,
    variation: bool,
}

impl Layout {
    fn b(&self, k: usize) -> usize {
        k
    }
    fn a(&self, k: usize) -> usize {
        self.n + 1 + k
    }
    /// `c_k` exists for interior points only (k = 1 … N−1).
    fn c(&self, k: usize) -> usize {
        2 * self.n + 1 + (k - 1)
    }
    fn d(&self, k: usize) -> usize {
        3 * self.n + k
    }
    fn w(&self, k: usize) -> usize {
        4 * self.n + k
    }
    fn u(&self, k: usize, i: usize) -> usize {
        let base = 4 * self.n + if self.energy { self.n } else { 0 };
        base + (k - 1) * self.dof + i
    }
    fn n_vars(&self) -> usize {
        let mut v = 4 * self.n;
        if self.energy {
            v += self.n;
        }
        if self.variation && self.n > 1 {
            v += (self.n - 1) * self.dof;
        }
        v
    }
}

/// Builds the SOCP of SPEC §2 for the given samples, constraints and objective.
pub fn build(
    samples: &PathSamples,
    cons: &Constraints,
    objective: &Objective,
    limits: &Limits,
) -> ConicProgram {
    let n = cons.intervals();
    let dof = samples.dof;
    let lay = Layout {
        n,
        dof,
        energy: objective.energy > 0.0,
        variation: objective.torque_variation > 0.0,
    };
    let scale = objective.scale(limits);
    let mut p = ConicProgram {
        n_vars: lay.n_vars(),
        q: vec![0.0; lay.n_vars()],
        ..Default::default()
    };
    for k in 0..n {
        p.q[lay.d(k)] = 2.0 * cons.ds[k];
        if lay.energy {
            p.q[lay.w(k)] = objective.energy;
        }
    }
    if lay.variation {
        for k in 1..n {
            for i in 0..dof {
                p.q[lay.u(k, i)] = objective.torque_variation;
            }
        }
    }
    // `√b_k` as an affine expression: a variable inside, a constant at the ends.
    let root = |k: usize| -> (Option<usize>, f64) {
        if k == 0 {
            (None, cons.b_start.sqrt())
        } else if k == n {
            (None, cons.b_end.sqrt())
        } else {
            (Some(lay.c(k)), 0.0)
        }
    };
    // e_k = c_k + c_{k+1}: terms with sign `sign`, and its constant part.
    let e_terms = |k: usize, sign: f64, terms: &mut Vec<(usize, f64)>| -> f64 {
        let mut constant = 0.0;
        for kk in [k, k + 1] {
            match root(kk) {
                (Some(j), _) => terms.push((j, sign)),
                (None, v) => constant += sign * v,
            }
        }
        constant
    };
    // Scaled midpoint torque τ̃_ik = (m a + c b̂ + g)/τ̄ as (terms, constant).
    let torque = |k: usize, i: usize, factor: f64| -> ([(usize, f64); 3], f64) {
        let j = k * dof + i;
        let f = factor / scale[i];
        (
            [
                (lay.a(k), f * samples.m[j]),
                (lay.b(k), f * 0.5 * samples.c[j]),
                (lay.b(k + 1), f * 0.5 * samples.c[j]),
            ],
            f * samples.g[j],
        )
    };

    // Zero cone: b_{k+1} − b_k − 2 Δs_k a_k = 0 and the boundary speeds.
    let start = p.b.len();
    for k in 0..n {
        p.push(
            &[
                (lay.b(k + 1), 1.0),
                (lay.b(k), -1.0),
                (lay.a(k), -2.0 * cons.ds[k]),
            ],
            0.0,
        );
    }
    p.push(&[(lay.b(0), 1.0)], -cons.b_start);
    p.push(&[(lay.b(n), 1.0)], -cons.b_end);
    p.push_cone(SupportedConeT::ZeroConeT(0), start);

    // Nonnegative cone: the rows, the velocity bounds, the variation bounds.
    let start = p.b.len();
    for k in 0..n {
        for row in cons.interval_rows(k) {
            let t = [
                (lay.a(k), row.alpha),
                (lay.b(k), 0.5 * row.beta),
                (lay.b(k + 1), 0.5 * row.beta),
            ];
            if row.hi.is_finite() {
                p.push(&t.map(|(j, v)| (j, -v)), row.hi);
            }
            if row.lo.is_finite() {
                p.push(&t, -row.lo);
            }
        }
    }
    for k in 0..=n {
        if cons.b_max[k].is_finite() && k != 0 && k != n {
            p.push(&[(lay.b(k), -1.0)], cons.b_max[k]);
        }
    }
    if lay.variation {
        for k in 1..n {
            for i in 0..dof {
                let (now, c_now) = torque(k, i, 1.0);
                let (before, c_before) = torque(k - 1, i, -1.0);
                let diff: Vec<(usize, f64)> = now.iter().chain(&before).copied().collect();
                let c = c_now + c_before;
                let mut plus = vec![(lay.u(k, i), 1.0)];
                plus.extend(diff.iter().map(|&(j, v)| (j, -v)));
                p.push(&plus, -c);
                let mut minus = vec![(lay.u(k, i), 1.0)];
                minus.extend(diff.iter().copied());
                p.push(&minus, c);
            }
        }
    }
    p.push_cone(SupportedConeT::NonnegativeConeT(0), start);

    // Second-order cones: c_k² ≤ b_k as ‖(b_k − 1, 2c_k)‖ ≤ b_k + 1.
    for k in 1..n {
        let start = p.b.len();
        p.push(&[(lay.b(k), 1.0)], 1.0);
        p.push(&[(lay.b(k), 1.0)], -1.0);
        p.push(&[(lay.c(k), 2.0)], 0.0);
        p.push_cone(SupportedConeT::SecondOrderConeT(3), start);
    }
    // d_k e_k ≥ 1 as ‖(d − e, 2)‖ ≤ d + e.
    for k in 0..n {
        let start = p.b.len();
        let mut t = vec![(lay.d(k), 1.0)];
        let c = e_terms(k, 1.0, &mut t);
        p.push(&t, c);
        let mut t = vec![(lay.d(k), 1.0)];
        let c = e_terms(k, -1.0, &mut t);
        p.push(&t, c);
        p.push(&[], 2.0);
        p.push_cone(SupportedConeT::SecondOrderConeT(3), start);
    }
    // w_k e_k ≥ 2 Δs_k ‖τ̃_k‖² as ‖(w − e, 2√(2Δs) τ̃)‖ ≤ w + e.
    if lay.energy {
        for k in 0..n {
            let start = p.b.len();
            let mut t = vec![(lay.w(k), 1.0)];
            let c = e_terms(k, 1.0, &mut t);
            p.push(&t, c);
            let mut t = vec![(lay.w(k), 1.0)];
            let c = e_terms(k, -1.0, &mut t);
            p.push(&t, c);
            let factor = 2.0 * (2.0 * cons.ds[k]).sqrt();
            for i in 0..dof {
                let (terms, c) = torque(k, i, factor);
                p.push(&terms, c);
            }
            p.push_cone(SupportedConeT::SecondOrderConeT(dof + 2), start);
        }
    }
    p
}

/// Builds and solves the SOCP; infeasible or failed solves are errors.
pub fn solve(
    samples: &PathSamples,
    cons: &Constraints,
    objective: &Objective,
    limits: &Limits,
    settings: &SolverSettings,
) -> Result<(Profile, SolverReport)> {
    let program = build(samples, cons, objective, limits);
    solve_program(&program, cons, settings)
}

/// Solves a built program (split out so the build can be timed apart).
pub fn solve_program(
    program: &ConicProgram,
    cons: &Constraints,
    settings: &SolverSettings,
) -> Result<(Profile, SolverReport)> {
    let n = cons.intervals();
    let a = program.matrix();
    let p = CscMatrix::zeros((program.n_vars, program.n_vars));
    let clarabel_settings = DefaultSettingsBuilder::default()
        .verbose(settings.verbose)
        .max_iter(settings.max_iterations)
        .tol_gap_abs(settings.tolerance)
        .tol_gap_rel(settings.tolerance)
        .tol_feas(settings.tolerance)
        .build()
        .map_err(|e| Error::invalid("solver settings", e.to_string()))?;
    let started = Instant::now();
    let mut solver = DefaultSolver::new(
        &p,
        &program.q,
        &a,
        &program.b,
        &program.cones,
        clarabel_settings,
    )
    .map_err(|e| Error::SolverFailed {
        solver: "socp".into(),
        status: format!("setup failed: {e}"),
        iterations: 0,
    })?;
    solver.solve();
    let solve_time = started.elapsed();
    let sol = &solver.solution;
    let status = match sol.status {
        SolverStatus::Solved => SolveStatus::Optimal,
        SolverStatus::AlmostSolved => SolveStatus::AlmostOptimal,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            return Err(Error::InfeasibleUnlocated {
                solver: "socp".into(),
                status: format!("{:?}", sol.status),
            })
        }
        other => {
            return Err(Error::SolverFailed {
                solver: "socp".into(),
                status: format!("{other:?}"),
                iterations: sol.iterations,
            })
        }
    };
    let certificate = program.certificate(&sol.x, &sol.s, &sol.z);
    let profile = Profile::from_b(cons.s.clone(), sol.x[..=n].to_vec());
    Ok((
        profile,
        SolverReport {
            solver: "socp",
            status,
            iterations: sol.iterations,
            certificate: Some(certificate),
            solve_time,
        },
    ))
}
