//! The SOCP of formulation §2 for Clarabel, in scaled variables with `a` eliminated.
//!
//! `a_k = (b_{k+1} − b_k)/(2Δs_k)` is substituted into every row, and the boundary values
//! `b_0 = ṡ₀²`, `b_N = ṡ_T²` are constants, so there is no equality row. Each interior
//! `b_k = σ_k β_k` with a reference speed² `σ_k` (the reachability solver's time-optimal
//! profile, floored), so that `β_k ≈ 1` whatever the size of the motion. Variables:
//! - `β_k`, `γ_k` (k = 1…N−1) with `γ_k² ≤ β_k`, i.e. `c_k = √σ_k γ_k ≤ √b_k`;
//! - `ν_k` (k < N): interval k's cost (time, plus γ₁ × energy) in units of `2Δs_k/ē_k`,
//!   `ē_k = √σ_k + √σ_{k+1}`: with `ε_k = (c_k + c_{k+1})/ē_k` the one cone
//!   `ν_k ε_k ≥ 1 + γ₁ ‖τ̃_k‖²` states both `Δt_k ≥ 2Δs_k/(c_k + c_{k+1})` and the energy term;
//! - `u_ik ≥ |τ̃_ik − τ̃_i,k−1|` (k ≥ 1) for the torque-variation term.
//!
//! The objective `Σ (2Δs_k/ē_k) ν_k + (γ₂/W) Σ u_ik` is the original one divided by
//! `W = max(1, γ₁ + γ₂)` ([`objective_scale`]), and the cones read `ν_k ε_k ≥ (1 + γ₁‖τ̃_k‖²)/W`:
//! with weights of 1e12 the time term would otherwise be round-off against the others, and
//! the solvers misread the program as infeasible. The certificate is in the original units.

use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;

use crate::discrete::constraints::Constraints;
use crate::discrete::problem::DiscreteProblem;
use crate::discrete::samples::PathSamples;
use crate::model::problem::Objective;
use crate::series::JointSeries;
use crate::solver::interface::Certificate;
use crate::solver::profile::Profile;

/// Interior reference speeds² are at least this fraction of the largest one.
const SCALE_FLOOR: f64 = 1e-4;

/// A conic program `min qᵀx  s.t.  A x + s = b, s ∈ K` in triplet form.
#[derive(Debug, Default)]
pub struct ConicProgram {
    /// Number of variables.
    pub n_vars: usize,
    /// The linear objective `q`.
    pub q: Vec<f64>,
    rows_i: Vec<usize>,
    rows_j: Vec<usize>,
    rows_v: Vec<f64>,
    /// The right-hand side `b`.
    pub b: Vec<f64>,
    /// The cones `K`, in row order.
    pub cones: Vec<SupportedConeT<f64>>,
    /// `b_k = speed_scale[k] · x[k − 1]` for interior k; the ends are `b_start`, `b_end`.
    pub speed_scale: Vec<f64>,
    b_start: f64,
    b_end: f64,
    /// `W`: the original objective is `W` times this program's (see the module doc).
    pub objective_scale: f64,
    /// Whether Clarabel should equilibrate (the torque-variation rows are not pre-scaled).
    pub(crate) equilibrate: bool,
    /// The program in path form, for the path-space interior point (`None` with cone rows of
    /// the limits).
    pub(crate) path_form: Option<PathForm>,
}

/// The program with its cones eliminated: `min f(β)` over the interior `β` subject to the
/// first `nonneg` rows of the program, where (formulation §2) the cones are tight at the
/// optimum, `γ_k = √β_k`, `ε_k = (√σ_k γ_k + √σ_{k+1} γ_{k+1})/ē_k`, `ν_k = (1 + γ₁‖τ̃_k‖²)/ε_k`,
/// so `f(β) = Σ_k 2Δs_k (1 + γ₁‖τ̃_k‖²)/(√(σ_k β_k) + √(σ_{k+1} β_{k+1}))` with `β ≡ 1` at the
/// fixed ends.
#[derive(Debug, Clone, Default)]
pub(crate) struct PathForm {
    /// Intervals N (β has N − 1 entries, `x[k − 1] = β_k`).
    pub(crate) intervals: usize,
    /// Rows of the nonnegative block (the program's first rows), in `β` only.
    pub(crate) nonneg: usize,
    /// `2Δs_k` per interval.
    pub(crate) two_ds: Vec<f64>,
    /// `√σ_k` per grid point (`σ_0 = b_start`, `σ_N = b_end`).
    pub(crate) root: Vec<f64>,
    /// `ē_k` per interval.
    pub(crate) e_ref: Vec<f64>,
    /// `1/W`, the weight of time in `f` (see the module doc).
    pub(crate) unit: f64,
    /// `γ₁/W`.
    pub(crate) energy: f64,
    /// Joints.
    pub(crate) dof: usize,
    /// Scaled midpoint torque `τ̃_ik = p β_k + q β_{k+1} + r` per interval and joint (row-major
    /// by interval), with the ends' terms in `r`.
    pub(crate) torque: Vec<[f64; 3]>,
    /// First index and number of the torque-variation bounds `u` in `x` (0, 0 without).
    pub(crate) variation_start: usize,
    pub(crate) variation_count: usize,
}

impl PathForm {
    /// Index of `γ_k` and `ν_k` in the program's `x`.
    pub(crate) fn gamma(&self, k: usize) -> usize {
        self.intervals - 1 + k - 1
    }
    pub(crate) fn nu(&self, k: usize) -> usize {
        2 * (self.intervals - 1) + k
    }
}

impl ConicProgram {
    /// An empty program over `n_vars` variables (rows are pushed by the builder).
    pub(crate) fn with_vars(n_vars: usize) -> Self {
        ConicProgram {
            n_vars,
            ..ConicProgram::default()
        }
    }

    /// Appends one row meaning `s = constant + Σ coef·x` (so `A = −coef`, `b = constant`).
    pub(crate) fn push(&mut self, terms: &[(usize, f64)], constant: f64) {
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

    pub(crate) fn push_cone(&mut self, cone: SupportedConeT<f64>, rows_before: usize) {
        let dim = self.b.len() - rows_before;
        if dim > 0 {
            self.cones.push(match cone {
                SupportedConeT::ZeroConeT(_) => SupportedConeT::ZeroConeT(dim),
                SupportedConeT::NonnegativeConeT(_) => SupportedConeT::NonnegativeConeT(dim),
                other => other,
            });
        }
    }

    /// The constraint matrix in compressed-column form. The triplets are pushed row by row,
    /// so a counting sort by column keeps the rows sorted within each column (linear, no
    /// comparison sort); an entry repeated in a row is summed.
    pub fn matrix(&self) -> CscMatrix<f64> {
        let n = self.n_vars;
        let mut colptr = vec![0usize; n + 1];
        for &j in &self.rows_j {
            colptr[j + 1] += 1;
        }
        for j in 0..n {
            colptr[j + 1] += colptr[j];
        }
        let mut next = colptr.clone();
        let mut rowval = vec![0usize; self.rows_i.len()];
        let mut nzval = vec![0.0; self.rows_i.len()];
        for ((&i, &j), &v) in self.rows_i.iter().zip(&self.rows_j).zip(&self.rows_v) {
            rowval[next[j]] = i;
            nzval[next[j]] = v;
            next[j] += 1;
        }
        // merge repeats (adjacent, rows being sorted) in place
        let mut write = 0;
        let mut start = 0;
        for j in 0..n {
            let end = colptr[j + 1];
            colptr[j] = write;
            for p in start..end {
                if write > colptr[j] && rowval[write - 1] == rowval[p] {
                    nzval[write - 1] += nzval[p];
                } else {
                    rowval[write] = rowval[p];
                    nzval[write] = nzval[p];
                    write += 1;
                }
            }
            start = end;
        }
        colptr[n] = write;
        rowval.truncate(write);
        nzval.truncate(write);
        CscMatrix::new(self.b.len(), n, colptr, rowval, nzval)
    }

    /// `b_k = ṡ²` (squared path speed) at every grid point, from a solution `x`.
    pub fn squared_speeds(&self, x: &[f64]) -> Vec<f64> {
        let n = self.speed_scale.len() - 1;
        let mut b = Vec::with_capacity(n + 1);
        b.push(self.b_start);
        b.extend((1..n).map(|k| self.speed_scale[k] * x[k - 1]));
        b.push(self.b_end);
        b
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
        let w = self.objective_scale.max(1.0); // W ≥ 1; a default program (0) is unscaled
        let primal: f64 = w * self.q.iter().zip(x).map(|(q, x)| q * x).sum::<f64>();
        let dual: f64 = -w * self.b.iter().zip(z).map(|(b, z)| b * z).sum::<f64>();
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
    variation: bool,
}

impl Layout {
    /// Interior points k = 1 … N−1.
    fn interior(&self) -> usize {
        self.n.saturating_sub(1)
    }
    fn beta(&self, k: usize) -> usize {
        k - 1
    }
    fn gamma(&self, k: usize) -> usize {
        self.interior() + k - 1
    }
    fn nu(&self, k: usize) -> usize {
        2 * self.interior() + k
    }
    fn u(&self, k: usize, i: usize) -> usize {
        2 * self.interior() + self.n + (k - 1) * self.dof + i
    }
    fn n_vars(&self) -> usize {
        let mut v = 2 * self.interior() + self.n;
        if self.variation && self.n > 1 {
            v += (self.n - 1) * self.dof;
        }
        v
    }
}

/// An affine expression `Σ coef·x + constant` with at most a few terms.
#[derive(Clone, Copy, Default)]
struct Affine {
    terms: [(usize, f64); 3],
    len: usize,
    constant: f64,
}

impl Affine {
    fn add(&mut self, j: usize, v: f64) {
        if let Some(t) = self.terms[..self.len].iter_mut().find(|t| t.0 == j) {
            t.1 += v;
        } else {
            self.terms[self.len] = (j, v);
            self.len += 1;
        }
    }
    fn terms(&self) -> &[(usize, f64)] {
        &self.terms[..self.len]
    }
    fn scaled(mut self, f: f64) -> Self {
        for t in &mut self.terms[..self.len] {
            t.1 *= f;
        }
        self.constant *= f;
        self
    }
}

/// `W = max(1, γ₁ + γ₂)`: the program's objective is the original one divided by it, so that
/// its terms are of order one whatever the weights (module doc).
pub fn objective_scale(objective: &Objective) -> f64 {
    (objective.energy + objective.torque_variation).max(1.0)
}

/// Reference speeds² `σ_k`: the reference profile's `b` (by default the reachability solver's
/// time-optimal profile), floored, or 1 where there is none.
fn speed_scale(cons: &Constraints, reference: Option<&Profile>) -> Vec<f64> {
    let n = cons.intervals();
    let mut sigma = match reference {
        Some(profile) if profile.b().len() == n + 1 => profile.b().to_vec(),
        _ => match super::reach::solve(cons) {
            Ok((profile, _)) => profile.b().to_vec(),
            Err(_) => vec![1.0; n + 1],
        },
    };
    let top = sigma[1..n].iter().fold(0.0f64, |m, v| m.max(*v));
    let floor = if top > 0.0 && top.is_finite() {
        SCALE_FLOOR * top
    } else {
        1.0
    };
    for v in &mut sigma[1..n] {
        if !(v.is_finite() && *v >= floor) {
            *v = floor;
        }
    }
    sigma[0] = cons.b_start();
    sigma[n] = cons.b_end();
    sigma
}

/// Builds the SOCP of formulation §2 for `problem`, its variables scaled by `reference` (see
/// the module doc; the reachability profile when `None`).
pub fn build(problem: &DiscreteProblem, reference: Option<&Profile>) -> ConicProgram {
    let b = Builder::new(problem, reference);
    let mut p = b.program();
    b.push_nonnegative(&mut p);
    b.push_speed_cones(&mut p);
    b.push_limit_cones(&mut p);
    b.push_cost_cones(&mut p);
    if (0..b.n).all(|k| b.cons.interval_cones(k).is_empty()) {
        p.path_form = Some(b.path_form(&p));
    }
    p.speed_scale = b.sigma;
    p
}

/// What [`build`] needs at every row: the problem's parts, the variable layout and the scaling.
struct Builder<'a> {
    samples: &'a PathSamples,
    cons: &'a Constraints,
    objective: &'a Objective,
    n: usize,
    dof: usize,
    lay: Layout,
    energy: bool,
    /// `W` of [`objective_scale`].
    weight: f64,
    /// Torque scale per joint.
    scale: Vec<f64>,
    /// Reference speeds² `σ_k` and their roots.
    sigma: Vec<f64>,
    root: Vec<f64>,
    /// `ē_k`, the reference of `c_k + c_{k+1}` (positive: interior σ are, and N ≥ 2 or it is
    /// 0/0).
    e_ref: Vec<f64>,
    /// The viscous coefficients with the reference they are linearized about (SCP).
    viscous: Option<(&'a JointSeries, &'a Profile)>,
}

impl<'a> Builder<'a> {
    fn new(problem: &'a DiscreteProblem, reference: Option<&'a Profile>) -> Self {
        let (samples, cons) = (problem.samples(), problem.constraints());
        let (objective, limits) = (&problem.problem().objective, &problem.problem().limits);
        let n = cons.intervals();
        let sigma = speed_scale(cons, reference);
        let root: Vec<f64> = sigma.iter().map(|v| v.sqrt()).collect();
        let e_ref = (0..n)
            .map(|k| {
                let e = root[k] + root[k + 1];
                if e > 0.0 {
                    e
                } else {
                    1.0
                }
            })
            .collect();
        Builder {
            samples,
            cons,
            objective,
            n,
            dof: samples.dof,
            lay: Layout {
                n,
                dof: samples.dof,
                variation: objective.torque_variation > 0.0,
            },
            energy: objective.energy > 0.0,
            weight: objective_scale(objective),
            scale: objective.scale(limits),
            sigma,
            root,
            e_ref,
            viscous: samples
                .d
                .as_ref()
                .zip(reference.filter(|r| r.b().len() == n + 1)),
        }
    }

    /// The program with its objective and room reserved for its rows.
    fn program(&self) -> ConicProgram {
        let (n, dof, lay) = (self.n, self.dof, &self.lay);
        let mut p = ConicProgram {
            n_vars: lay.n_vars(),
            q: vec![0.0; lay.n_vars()],
            b_start: self.cons.b_start(),
            b_end: self.cons.b_end(),
            objective_scale: self.weight,
            equilibrate: lay.variation,
            ..Default::default()
        };
        // rows: two per interval row, a cap per point, 3 per γ cone, 3 + dof per interval cone,
        // 2 per variation bound (cone rows of the limits grow the vectors as needed)
        let rows_estimate = (0..n)
            .map(|k| 2 * self.cons.interval_rows(k).len())
            .sum::<usize>()
            + n * (7 + dof)
            + if lay.variation { 2 * n * dof } else { 0 };
        p.b.reserve(rows_estimate);
        for v in [&mut p.rows_i, &mut p.rows_j] {
            v.reserve(3 * rows_estimate);
        }
        p.rows_v.reserve(3 * rows_estimate);
        for (k, (ds, e)) in self.cons.ds().iter().zip(&self.e_ref).enumerate() {
            p.q[lay.nu(k)] = 2.0 * ds / e;
        }
        if lay.variation {
            for k in 1..n {
                for i in 0..dof {
                    p.q[lay.u(k, i)] = self.objective.torque_variation / self.weight;
                }
            }
        }
        p
    }

    /// `coef · b_k` added to `e`: a scaled variable inside, a constant at the ends.
    fn b_term(&self, e: &mut Affine, k: usize, coef: f64) {
        if k == 0 || k == self.n {
            e.constant += coef * self.sigma[k];
        } else {
            e.add(self.lay.beta(k), coef * self.sigma[k]);
        }
    }

    /// `alpha a_k + beta b̂_k + constant` with `a_k = (b_{k+1} − b_k)/(2Δs_k)`.
    fn row_expr(&self, k: usize, alpha: f64, beta: f64, constant: f64) -> Affine {
        let mut e = Affine {
            constant,
            ..Default::default()
        };
        let h = alpha / (2.0 * self.cons.ds()[k]);
        self.b_term(&mut e, k, 0.5 * beta - h);
        self.b_term(&mut e, k + 1, 0.5 * beta + h);
        e
    }

    /// Scaled midpoint torque `τ̃_ik = (m a + c b̂ + g + d √b̂)/τ̄`, the viscous term by its
    /// tangent at the reference's `b̂₀` (sequential convex programming), dropped without one.
    fn torque(&self, k: usize, i: usize) -> Affine {
        let s = self.samples;
        let (m, mut c, mut g) = (s.m.at(k)[i], s.c.at(k)[i], s.g.at(k)[i]);
        if let Some((d, r)) = self.viscous {
            let root = crate::discrete::constraints::sqrt_rows::reference_mid(r.b(), k).sqrt();
            c += d.at(k)[i] / (2.0 * root);
            g += 0.5 * d.at(k)[i] * root;
        }
        self.row_expr(k, m, c, g).scaled(1.0 / self.scale[i])
    }

    /// `ε_k = (c_k + c_{k+1})/ē_k`, times `sign`.
    fn eps(&self, k: usize, sign: f64) -> Affine {
        let mut e = Affine::default();
        for kk in [k, k + 1] {
            let f = sign * self.root[kk] / self.e_ref[k];
            if kk == 0 || kk == self.n {
                e.constant += f;
            } else {
                e.add(self.lay.gamma(kk), f);
            }
        }
        e
    }

    /// The nonnegative cone: the rows, the speed caps, the variation bounds.
    fn push_nonnegative(&self, p: &mut ConicProgram) {
        let start = p.b.len();
        for k in 0..self.n {
            for row in self.cons.interval_rows(k) {
                let e = self.row_expr(k, row.alpha, row.beta, 0.0);
                let norm = e.terms().iter().fold(0.0f64, |m, t| m.max(t.1.abs()));
                let e = if norm > 0.0 { e.scaled(1.0 / norm) } else { e };
                let f = if norm > 0.0 { 1.0 / norm } else { 1.0 };
                if row.hi.is_finite() {
                    p.push(e.scaled(-1.0).terms(), f * row.hi - e.constant);
                }
                if row.lo.is_finite() {
                    p.push(e.terms(), e.constant - f * row.lo);
                }
            }
        }
        let caps = self.cons.b_max().iter().zip(&self.sigma).enumerate();
        for (k, (b_max, sigma)) in caps.take(self.n).skip(1) {
            if b_max.is_finite() {
                p.push(&[(self.lay.beta(k), -1.0)], b_max / sigma);
            }
        }
        if self.lay.variation {
            self.push_variation_bounds(p);
        }
        p.push_cone(SupportedConeT::NonnegativeConeT(0), start);
    }

    /// `u_ik ≥ |τ̃_ik − τ̃_i,k−1|` as two rows.
    fn push_variation_bounds(&self, p: &mut ConicProgram) {
        for k in 1..self.n {
            for i in 0..self.dof {
                let (now, before) = (self.torque(k, i), self.torque(k - 1, i));
                let mut diff: Vec<(usize, f64)> = now.terms().to_vec();
                for &(j, v) in before.terms() {
                    match diff.iter_mut().find(|t| t.0 == j) {
                        Some(t) => t.1 -= v,
                        None => diff.push((j, -v)),
                    }
                }
                let c = now.constant - before.constant;
                let mut plus = vec![(self.lay.u(k, i), 1.0)];
                plus.extend(diff.iter().map(|&(j, v)| (j, -v)));
                p.push(&plus, -c);
                let mut minus = vec![(self.lay.u(k, i), 1.0)];
                minus.extend(diff.iter().copied());
                p.push(&minus, c);
            }
        }
    }

    /// `γ_k² ≤ β_k` as `‖(β_k − 1, 2γ_k)‖ ≤ β_k + 1`.
    fn push_speed_cones(&self, p: &mut ConicProgram) {
        for k in 1..self.n {
            let start = p.b.len();
            p.push(&[(self.lay.beta(k), 1.0)], 1.0);
            p.push(&[(self.lay.beta(k), 1.0)], -1.0);
            p.push(&[(self.lay.gamma(k), 2.0)], 0.0);
            p.push_cone(SupportedConeT::SecondOrderConeT(3), start);
        }
    }

    /// The limits' cone rows `‖P a_k + R b̂_k‖ ≤ L`, scaled by `L`.
    fn push_limit_cones(&self, p: &mut ConicProgram) {
        for k in 0..self.n {
            for cone in self.cons.interval_cones(k) {
                let start = p.b.len();
                let f = 1.0 / cone.limit.max(f64::MIN_POSITIVE);
                p.push(&[], 1.0);
                for (&pa, &rb) in cone.p.iter().zip(&cone.r) {
                    let e = self.row_expr(k, pa, rb, 0.0).scaled(f);
                    p.push(e.terms(), e.constant);
                }
                p.push_cone(SupportedConeT::SecondOrderConeT(p.b.len() - start), start);
            }
        }
    }

    /// `ν_k ε_k ≥ (1 + γ₁‖τ̃_k‖²)/W` as `‖(ν − ε, 2/√W, 2√(γ₁/W) τ̃)‖ ≤ ν + ε`.
    fn push_cost_cones(&self, p: &mut ConicProgram) {
        for k in 0..self.n {
            let start = p.b.len();
            for sign in [1.0, -1.0] {
                let mut e = self.eps(k, sign);
                e.add(self.lay.nu(k), 1.0);
                p.push(e.terms(), e.constant);
            }
            p.push(&[], 2.0 / self.weight.sqrt());
            if self.energy {
                let f = 2.0 * (self.objective.energy / self.weight).sqrt();
                for i in 0..self.dof {
                    let e = self.torque(k, i).scaled(f);
                    p.push(e.terms(), e.constant);
                }
            }
            let dim = p.b.len() - start;
            p.push_cone(SupportedConeT::SecondOrderConeT(dim), start);
        }
    }

    /// The banded form of the program over the speeds alone (no cone rows of the limits).
    fn path_form(&self, p: &ConicProgram) -> PathForm {
        let (n, dof, lay) = (self.n, self.dof, &self.lay);
        let mut torques = Vec::with_capacity(n * dof);
        for k in 0..n {
            for i in 0..dof {
                // without an energy term the torques do not enter (a robot without dynamics has none)
                let e = if self.energy {
                    self.torque(k, i)
                } else {
                    Affine::default()
                };
                let mut t = [0.0, 0.0, e.constant];
                for &(j, v) in e.terms() {
                    // β_k is x[k − 1], β_{k+1} is x[k]
                    t[if j + 1 == k { 0 } else { 1 }] += v;
                }
                torques.push(t);
            }
        }
        PathForm {
            intervals: n,
            nonneg: match p.cones.first() {
                Some(SupportedConeT::NonnegativeConeT(d)) => *d,
                _ => 0,
            },
            two_ds: self.cons.ds().iter().map(|d| 2.0 * d).collect(),
            root: self.root.clone(),
            e_ref: self.e_ref.clone(),
            unit: 1.0 / self.weight,
            energy: if self.energy {
                self.objective.energy / self.weight
            } else {
                0.0
            },
            dof,
            torque: torques,
            variation_start: if lay.variation { lay.u(1, 0) } else { 0 },
            variation_count: if lay.variation { (n - 1) * dof } else { 0 },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matrix_equals_clarabels_triplet_assembly_with_repeats_and_empty_columns() {
        let mut p = ConicProgram {
            n_vars: 5,
            ..Default::default()
        };
        p.push(&[(3, 1.0), (0, 2.0), (3, 0.5)], 1.0);
        p.push(&[], 2.0);
        p.push(&[(1, -1.0), (3, 4.0), (0, 0.0)], 0.0);
        p.push(&[(3, 1.5), (1, 2.5)], 0.0);
        let a = p.matrix();
        let reference = CscMatrix::new_from_triplets(
            p.b.len(),
            p.n_vars,
            p.rows_i.clone(),
            p.rows_j.clone(),
            p.rows_v.clone(),
        );
        assert_eq!(a.colptr, reference.colptr);
        assert_eq!(a.rowval, reference.rowval);
        assert_eq!(a.nzval, reference.nzval);
        assert_eq!(a.colptr, vec![0, 1, 3, 3, 6, 6]);
    }
}
