//! ctopp's own primal–dual interior point for the path SOCP (the [`ConicProgram`] that
//! [`crate::solver::socp::build`] makes), with O(N) work per iteration.
//!
//! The method is the one of ECOS and Clarabel, specialised to a linear objective and to the
//! nonnegative and second-order cones: a homogeneous self-dual embedding
//! (`Aᵀz + qτ = 0`, `Ax + s = bτ`, `qᵀx + bᵀz + κ = 0`, `s, z ∈ K`, `τ, κ ≥ 0`) so that an
//! infeasible program ends with a Farkas certificate instead of diverging; Nesterov–Todd
//! scaling; Mehrotra's predictor–corrector with `σ = (1 − α_aff)³`. Each iteration factors
//! the normal matrix `Aᵀ W⁻² A` once and solves with it three times (the embedding's constant
//! column, the predictor, the corrector); see the `kkt` module for why that factorization is linear in
//! the number of grid points.

mod cones;
mod kkt;
mod path;

use std::time::Instant;

pub use kkt::FactorStats;
pub use path::PathSolution;

use self::cones::{dot, Cones};
use self::kkt::{inf_norm, mul_a, mul_at, Normal};
use crate::discrete::constraints::Constraints;
use crate::error::{Error, Result, SolverKind, Stage, Termination};
use crate::solver::interface::{SolveStatus, SolverReport};
use crate::solver::profile::Profile;
use crate::solver::settings::SolverSettings;
use crate::solver::socp::ConicProgram;

/// With torque variation the path form is tried up to this many intervals: it certifies the
/// 10 001-point demo (gap 1.9e-9), but at 20 001, 50 001 and 100 001 points it does not
/// within [`PATH_FORM_MAX_ITERATIONS`], and the conic method would run after it.
const PATH_FORM_VARIATION_MAX_INTERVALS: usize = 10_000;
/// The path form gives up after this many iterations (it certifies in 8–40; an infeasible
/// program then goes to the conic method, which detects it).
const PATH_FORM_MAX_ITERATIONS: u32 = 80;
/// Fraction of the step to the cone boundary taken each iteration.
const STEP_FRACTION: f64 = 0.99;
/// Farkas certificates are accepted at this relative accuracy.
const INFEASIBILITY_TOLERANCE: f64 = 1e-8;
/// Reduced-accuracy stop (as Clarabel's defaults): gap and feasibility.
const REDUCED_GAP: f64 = 5e-5;
const REDUCED_FEASIBILITY: f64 = 1e-4;
/// The relative gap is taken relative to `max(|primal|, GAP_FLOOR)`.
const GAP_FLOOR: f64 = 1e-6;
/// A step shorter than this means no progress.
const MIN_STEP: f64 = 1e-10;
/// The Newton solves are iteratively refined once the relative gap is below this, or after a
/// step shorter than [`SHORT_STEP`]: early iterations need no more accuracy than the
/// factorization gives, and refinement costs two passes over `A` per step.
const REFINE_BELOW_GAP: f64 = 1e-3;
const SHORT_STEP: f64 = 0.3;

/// Settings of the interior point.
#[derive(Debug, Clone, PartialEq)]
pub struct IpmSettings {
    /// Iteration limit.
    pub max_iterations: u32,
    /// Tolerance on the gap relative to the objective and on the scaled residuals of ctopp's
    /// certificate.
    pub tolerance: f64,
    /// Print one line per iteration to standard error.
    pub verbose: bool,
}

impl From<&SolverSettings> for IpmSettings {
    fn from(s: &SolverSettings) -> Self {
        IpmSettings {
            max_iterations: s.max_iterations,
            tolerance: s.tolerance,
            verbose: s.verbose,
        }
    }
}

impl Default for IpmSettings {
    fn default() -> Self {
        IpmSettings::from(&SolverSettings::default())
    }
}

/// How the interior point ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IpmStatus {
    /// Gap and residuals within the tolerance.
    Solved,
    /// Stopped early (no progress or iteration limit) within the reduced tolerances.
    AlmostSolved,
    /// `z` is a Farkas certificate: `Aᵀz = 0`, `bᵀz < 0`, `z ∈ K*`.
    PrimalInfeasible,
    /// `x` is a certificate of unboundedness: `Ax + s = 0`, `qᵀx < 0`.
    DualInfeasible,
    /// The iteration limit without a reduced-accuracy solution.
    MaxIterations,
    /// The iterates left the cone or the factorization broke down.
    NumericalError,
}

/// The interior point's result: for `Solved`/`AlmostSolved` a primal–dual pair of the
/// program, for `PrimalInfeasible` the certificate in `z` (normalised to `bᵀz = −1`).
#[derive(Debug, Clone)]
pub struct IpmSolution {
    /// Primal variables.
    pub x: Vec<f64>,
    /// Primal slacks (`A x + s = b`, `s` in the cones).
    pub s: Vec<f64>,
    /// Dual variables (in the dual cones).
    pub z: Vec<f64>,
    /// How the iteration ended.
    pub status: IpmStatus,
    /// Interior-point iterations taken.
    pub iterations: u32,
    /// Size of the normal matrix and of its LDLᵀ factor.
    pub factor: FactorStats,
}

/// The iterate of the embedding.
#[derive(Clone)]
struct Iterate {
    x: Vec<f64>,
    s: Vec<f64>,
    z: Vec<f64>,
    tau: f64,
    kappa: f64,
}

/// A search direction.
struct Direction {
    x: Vec<f64>,
    s: Vec<f64>,
    z: Vec<f64>,
    tau: f64,
    kappa: f64,
}

impl Direction {
    fn zeros(n: usize, m: usize) -> Self {
        Direction {
            x: vec![0.0; n],
            s: vec![0.0; m],
            z: vec![0.0; m],
            tau: 0.0,
            kappa: 0.0,
        }
    }
}

/// Residuals of the embedding at an iterate.
struct Residuals {
    /// `Aᵀz + qτ`.
    x: Vec<f64>,
    /// `Ax + s − bτ`.
    z: Vec<f64>,
    /// `qᵀx + bᵀz + κ`.
    tau: f64,
    qx: f64,
    bz: f64,
    /// `Aᵀz` and `Ax + s` (for the infeasibility tests).
    atz: Vec<f64>,
    ax_s: Vec<f64>,
}

/// Solves `min qᵀx  s.t.  Ax + s = b, s ∈ K` for nonnegative and second-order cones.
///
/// Errors only when the program has a cone kind not handled here or its normal matrix cannot
/// be set up; every other outcome is an [`IpmStatus`].
pub fn solve_program(program: &ConicProgram, settings: &IpmSettings) -> Result<IpmSolution> {
    let fail = |why: String| Error::Numerical {
        stage: Stage::ConicSetup,
        why: format!("ctopp's interior point: {why}"),
    };
    let a = program.matrix();
    let (n, m) = (a.n, a.m);
    let mut cones =
        Cones::new(&program.cones).map_err(|c| fail(format!("unsupported cone {}", c.0)))?;
    if cones.rows != m || program.b.len() != m || program.q.len() != n {
        return Err(fail("inconsistent program dimensions".into()));
    }
    let mut kkt = Normal::new(&a, &cones).map_err(|e| fail(e.0))?;
    let (q, b) = (&program.q, &program.b);
    let mut it = initial_point(&mut kkt, &mut cones, q, b).map_err(|e| fail(e.0))?;
    let tol = settings.tolerance;
    let (norm_b, norm_q) = (1.0 + inf_norm(b), 1.0 + inf_norm(q));
    if settings.verbose {
        eprintln!(
            "ipm: {n} variables, {m} rows, {} cones, ‖b‖∞ {:.2e}, ‖q‖∞ {:.2e}; normal matrix {:?}",
            program.cones.len(),
            inf_norm(b),
            norm_q - 1.0,
            kkt.stats()
        );
    }

    let mut d = Direction::zeros(n, m);
    let mut constant = Direction::zeros(n, m);
    let mut work = Work::new(q, m);
    let mut status = IpmStatus::MaxIterations;
    let mut iterations = 0;
    // the best iterate within the reduced tolerances, for a stop without full accuracy
    let mut best: Option<(Quality, Iterate)> = None;
    let mut last_step = 1.0;
    for iter in 0..=settings.max_iterations {
        crate::cancel::checkpoint()?;
        iterations = iter;
        let r = residuals(&kkt, &it, q, b);
        let quality = Quality::of(&it, &r, norm_b, norm_q);
        if settings.verbose {
            eprintln!(
                "ipm {iter:3}  pobj {:+.9e}  dobj {:+.9e}  gap {:.2e}  pres {:.2e}  dres {:.2e}  τ {:.2e}  κ {:.2e}",
                quality.primal, quality.dual, quality.gap, quality.pres, quality.dres, it.tau, it.kappa
            );
        }
        if quality.within(REDUCED_GAP, REDUCED_FEASIBILITY)
            && best
                .as_ref()
                .is_none_or(|(q, _)| quality.worst_of() < q.worst_of())
        {
            best = Some((quality, it.clone()));
        }
        if quality.within(tol, tol) {
            status = IpmStatus::Solved;
            break;
        }
        if r.bz < 0.0 && inf_norm(&r.atz) <= INFEASIBILITY_TOLERANCE * -r.bz {
            status = IpmStatus::PrimalInfeasible;
            break;
        }
        if r.qx < 0.0 && inf_norm(&r.ax_s) <= INFEASIBILITY_TOLERANCE * -r.qx {
            status = IpmStatus::DualInfeasible;
            break;
        }
        if iter == settings.max_iterations {
            break;
        }
        if !cones.update_scaling(&it.s, &it.z) || kkt.factor(&cones).is_err() {
            status = IpmStatus::NumericalError;
            break;
        }
        let refine = quality.gap < REFINE_BELOW_GAP || last_step < SHORT_STEP;
        let alpha = step(
            &mut kkt,
            &cones,
            &it,
            &r,
            (q, b),
            refine,
            &mut d,
            &mut constant,
            &mut work,
        );
        last_step = alpha;
        if alpha.is_nan() || alpha < MIN_STEP {
            status = IpmStatus::NumericalError;
            break;
        }
        it.advance(&d, alpha);
    }
    if matches!(status, IpmStatus::MaxIterations | IpmStatus::NumericalError) {
        if let Some((quality, saved)) = best {
            it = saved;
            status = if quality.within(tol, tol) {
                IpmStatus::Solved
            } else {
                IpmStatus::AlmostSolved
            };
        }
    }
    let bz = dot(b, &it.z);
    Ok(finish(it, status, iterations, bz, kkt.stats()))
}

/// Scales the embedding's iterate back to the program's variables: by `1/τ`, or for a Farkas
/// certificate by `1/|bᵀz|`.
fn finish(
    mut it: Iterate,
    status: IpmStatus,
    iterations: u32,
    bz: f64,
    factor: FactorStats,
) -> IpmSolution {
    let f = match status {
        IpmStatus::PrimalInfeasible => 1.0 / bz.abs(),
        _ => 1.0 / it.tau,
    };
    for v in it.x.iter_mut().chain(&mut it.s).chain(&mut it.z) {
        *v *= f;
    }
    IpmSolution {
        x: it.x,
        s: it.s,
        z: it.z,
        status,
        iterations,
        factor,
    }
}

/// ctopp's certificate figures at the normalised iterate `(x, s, z)/τ` (the gap relative to
/// the objective, which implies the certificate's).
#[derive(Debug, Clone, Copy)]
struct Quality {
    primal: f64,
    dual: f64,
    gap: f64,
    pres: f64,
    dres: f64,
}

impl Quality {
    fn of(it: &Iterate, r: &Residuals, norm_b: f64, norm_q: f64) -> Self {
        let (primal, dual) = (r.qx / it.tau, -r.bz / it.tau);
        Quality {
            primal,
            dual,
            // relative to the objective itself, not to max(1, |primal|) as in ctopp's
            // certificate (which this implies): a tiny motion's duration is ≪ 1
            gap: (primal - dual).abs() / primal.abs().max(GAP_FLOOR),
            pres: inf_norm(&r.z) / it.tau / norm_b,
            dres: inf_norm(&r.x) / it.tau / norm_q,
        }
    }

    /// The largest of the three measures.
    fn worst_of(&self) -> f64 {
        self.gap.max(self.pres).max(self.dres)
    }

    fn within(&self, gap: f64, feasibility: f64) -> bool {
        self.gap <= gap && self.pres <= feasibility && self.dres <= feasibility
    }
}

fn residuals(kkt: &Normal, it: &Iterate, q: &[f64], b: &[f64]) -> Residuals {
    let (n, m) = (q.len(), b.len());
    let mut atz = vec![0.0; n];
    mul_at(kkt.columns(), &it.z, &mut atz);
    let mut ax_s = vec![0.0; m];
    mul_a(kkt.rows(), &it.x, &mut ax_s);
    ax_s.iter_mut().zip(&it.s).for_each(|(a, s)| *a += s);
    let x: Vec<f64> = atz.iter().zip(q).map(|(a, q)| a + q * it.tau).collect();
    let z: Vec<f64> = ax_s.iter().zip(b).map(|(a, b)| a - b * it.tau).collect();
    let (qx, bz) = (dot(q, &it.x), dot(b, &it.z));
    Residuals {
        x,
        z,
        tau: qx + bz + it.kappa,
        qx,
        bz,
        atz,
        ax_s,
    }
}

/// The initial point of ECOS/Clarabel: `x, s` from `min ‖s‖` with `Ax + s = b`, `z` from
/// `min ‖z‖` with `Aᵀz = −q`, both shifted into the cone; `τ = κ = 1`.
fn initial_point(
    kkt: &mut Normal,
    cones: &mut Cones,
    q: &[f64],
    b: &[f64],
) -> std::result::Result<Iterate, kkt::FactorError> {
    let (n, m) = (q.len(), b.len());
    cones.set_identity();
    kkt.factor(cones)?;
    let (mut x, mut s, mut z, mut scratch) =
        (vec![0.0; n], vec![0.0; m], vec![0.0; m], vec![0.0; n]);
    // [0 Aᵀ; A −I] [x; −s] = [0; b]
    kkt.solve(cones, &vec![0.0; n], b, &mut x, &mut s, true);
    s.iter_mut().for_each(|v| *v = -*v);
    // [0 Aᵀ; A −I] [·; z] = [−q; 0]
    let minus_q: Vec<f64> = q.iter().map(|v| -v).collect();
    kkt.solve(cones, &minus_q, &vec![0.0; m], &mut scratch, &mut z, true);
    cones.shift_inside(&mut s);
    cones.shift_inside(&mut z);
    Ok(Iterate {
        x,
        s,
        z,
        tau: 1.0,
        kappa: 1.0,
    })
}

/// Scratch of one iteration.
struct Work {
    rx: Vec<f64>,
    rz: Vec<f64>,
    m1: Vec<f64>,
    m2: Vec<f64>,
    /// Complementarity right-hand side and the corrector's cross term.
    ds: Vec<f64>,
    cross: Vec<f64>,
    minus_q: Vec<f64>,
}

impl Work {
    fn new(q: &[f64], m: usize) -> Self {
        Work {
            rx: vec![0.0; q.len()],
            rz: vec![0.0; m],
            m1: vec![0.0; m],
            m2: vec![0.0; m],
            ds: vec![0.0; m],
            cross: vec![0.0; m],
            minus_q: q.iter().map(|v| -v).collect(),
        }
    }
}

/// One predictor–corrector step: fills `d` with the combined direction and returns the step.
#[allow(clippy::too_many_arguments)]
fn step(
    kkt: &mut Normal,
    cones: &Cones,
    it: &Iterate,
    r: &Residuals,
    (q, b): (&[f64], &[f64]),
    refine: bool,
    d: &mut Direction,
    constant: &mut Direction,
    w: &mut Work,
) -> f64 {
    let mu = (dot(&it.s, &it.z) + it.tau * it.kappa) / (cones.degree as f64 + 1.0);
    // the embedding's constant column: K [x₂; z₂] = [−q; b]
    // With `refine`, refinement is checked on this solve; the two directions are refined only
    // when this one needed it (late iterations, when W is ill-conditioned).
    let accurate = kkt.solve(
        cones,
        &w.minus_q,
        b,
        &mut constant.x,
        &mut constant.z,
        refine,
    );
    let denominator = dot(q, &constant.x) + dot(b, &constant.z) - it.kappa / it.tau;
    let mut ds = std::mem::take(&mut w.ds);

    // predictor: d_s = −λ∘λ, d_κ = −τκ
    cones.lambda_squared(&mut ds);
    ds.iter_mut().for_each(|v| *v = -*v);
    let d_kappa = -it.tau * it.kappa;
    let system = System {
        it,
        r,
        q,
        b,
        constant,
        denominator,
        refine: !accurate,
    };
    direction(kkt, cones, &system, 1.0, &ds, d_kappa, d, w);
    let alpha_aff = max_step(cones, it, d, 1.0);
    let sigma = (1.0 - alpha_aff).powi(3);

    // corrector: d_s = −λ∘λ − (W⁻¹Δs_a)∘(WΔz_a) + σμe, d_κ = −τκ − Δτ_a Δκ_a + σμ
    cones.scaled_product(&d.s, &d.z, &mut w.cross, &mut w.m1);
    for (v, c) in ds.iter_mut().zip(&w.cross) {
        *v -= c;
    }
    cones.add_identity(&mut ds, sigma * mu);
    let d_kappa = d_kappa - d.tau * d.kappa + sigma * mu;
    direction(kkt, cones, &system, 1.0 - sigma, &ds, d_kappa, d, w);
    w.ds = ds;
    (STEP_FRACTION * max_step(cones, it, d, f64::INFINITY)).min(1.0)
}

/// What the Newton systems of one iteration share.
struct System<'a> {
    it: &'a Iterate,
    r: &'a Residuals,
    q: &'a [f64],
    b: &'a [f64],
    /// Solution for the embedding's constant column and `qᵀx₂ + bᵀz₂ − κ/τ`.
    constant: &'a Direction,
    denominator: f64,
    /// Whether the direction solves are refined.
    refine: bool,
}

/// Solves the Newton system of the embedding for residual weight `eta` and complementarity
/// right-hand sides `d_s`, `d_κ`.
#[allow(clippy::too_many_arguments)]
fn direction(
    kkt: &mut Normal,
    cones: &Cones,
    sys: &System,
    eta: f64,
    ds: &[f64],
    d_kappa: f64,
    d: &mut Direction,
    w: &mut Work,
) {
    let (it, r, constant) = (sys.it, sys.r, sys.constant);
    // W(λ \ d_s) in m2
    cones.w_lambda_solve(ds, &mut w.m2);
    for (v, rx) in w.rx.iter_mut().zip(&r.x) {
        *v = -eta * rx;
    }
    for ((v, rz), wl) in w.rz.iter_mut().zip(&r.z).zip(&w.m2) {
        *v = -eta * rz - wl;
    }
    kkt.solve(cones, &w.rx, &w.rz, &mut d.x, &mut d.z, sys.refine);
    let d_tau =
        (-eta * r.tau - d_kappa / it.tau - dot(sys.q, &d.x) - dot(sys.b, &d.z)) / sys.denominator;
    for (v, c) in d.x.iter_mut().zip(&constant.x) {
        *v += d_tau * c;
    }
    for (v, c) in d.z.iter_mut().zip(&constant.z) {
        *v += d_tau * c;
    }
    // Δs = W(λ \ d_s) − W² Δz
    cones.minus_w2(&w.m2, &d.z, &mut d.s);
    d.tau = d_tau;
    d.kappa = (d_kappa - it.kappa * d_tau) / it.tau;
}

/// Largest step `≤ cap` keeping `s, z, τ, κ` in their cones.
fn max_step(cones: &Cones, it: &Iterate, d: &Direction, cap: f64) -> f64 {
    let mut alpha = cones.max_step_pair(&it.s, &d.s, &it.z, &d.z, cap);
    for (v, dv) in [(it.tau, d.tau), (it.kappa, d.kappa)] {
        if dv < 0.0 {
            alpha = alpha.min(-v / dv);
        }
    }
    alpha
}

impl Iterate {
    fn advance(&mut self, d: &Direction, alpha: f64) {
        for (v, dv) in self.x.iter_mut().zip(&d.x) {
            *v += alpha * dv;
        }
        for (v, dv) in self.s.iter_mut().zip(&d.s) {
            *v += alpha * dv;
        }
        for (v, dv) in self.z.iter_mut().zip(&d.z) {
            *v += alpha * dv;
        }
        self.tau += alpha * d.tau;
        self.kappa += alpha * d.kappa;
    }
}

/// Solves a program that has a path form (nonnegative rows, no cone rows of the limits; see the
/// `path` module) over the speeds alone, with a banded Newton matrix; `None` when it
/// has no path form or the method does not end with a certified optimum (the conic
/// [`solve_program`] is then the way).
pub fn solve_path_form(program: &ConicProgram, settings: &IpmSettings) -> Option<PathSolution> {
    program.path_form.as_ref()?;
    let rows = kkt::Csr::from_csc(&program.matrix());
    path::solve(
        program,
        &rows,
        settings.tolerance,
        settings.max_iterations.min(PATH_FORM_MAX_ITERATIONS),
        settings.verbose,
    )
}

/// Whether the path form is worth trying on `program`: it has one, and with torque variation
/// it has at most [`PATH_FORM_VARIATION_MAX_INTERVALS`] intervals.
pub fn path_form_applies(program: &ConicProgram) -> bool {
    program
        .path_form
        .as_ref()
        .is_some_and(|f| f.variation_count == 0 || f.intervals <= PATH_FORM_VARIATION_MAX_INTERVALS)
}

/// The path form's answer as a profile and report ([`SolverKind::PathIpm`]); `None` when it
/// does not end with a certified optimum.
pub fn solve_path_profile(
    program: &ConicProgram,
    cons: &Constraints,
    settings: &SolverSettings,
) -> Option<Result<(Profile, SolverReport)>> {
    let started = Instant::now();
    let sol = solve_path_form(program, &IpmSettings::from(settings))?;
    let report = SolverReport::single(
        SolverKind::PathIpm,
        SolveStatus::Optimal,
        sol.iterations,
        Some(sol.certificate),
        started.elapsed(),
    );
    Some(profile_of(program, cons, &sol.x).map(|p| (p, report)))
}

/// The conic interior point on a built program ([`SolverKind::ConicIpm`]): the profile,
/// ctopp's certificate, infeasibility as [`Error::InfeasibleUnlocated`], other stops as
/// [`Error::SolverFailed`].
pub fn solve_conic_profile(
    program: &ConicProgram,
    cons: &Constraints,
    settings: &SolverSettings,
) -> Result<(Profile, SolverReport)> {
    let started = Instant::now();
    let sol = solve_program(program, &IpmSettings::from(settings))?;
    let solve_time = started.elapsed();
    let status = match sol.status {
        IpmStatus::Solved => SolveStatus::Optimal,
        IpmStatus::AlmostSolved => SolveStatus::AlmostOptimal,
        IpmStatus::PrimalInfeasible => {
            return Err(Error::InfeasibleUnlocated {
                solver: SolverKind::ConicIpm,
                status: Termination::PrimalInfeasible,
            })
        }
        other => {
            return Err(Error::SolverFailed {
                solver: SolverKind::ConicIpm,
                status: match other {
                    IpmStatus::DualInfeasible => Termination::DualInfeasible,
                    IpmStatus::MaxIterations => Termination::MaxIterations,
                    _ => Termination::NumericalError,
                },
                iterations: sol.iterations,
                likely_cause: None,
            })
        }
    };
    let report = SolverReport::single(
        SolverKind::ConicIpm,
        status,
        sol.iterations,
        Some(program.certificate(&sol.x, &sol.s, &sol.z)),
        solve_time,
    );
    Ok((profile_of(program, cons, &sol.x)?, report))
}

/// The profile of the program's solution `x` on the constraints' grid.
fn profile_of(program: &ConicProgram, cons: &Constraints, x: &[f64]) -> Result<Profile> {
    Profile::from_b(cons.s().to_vec(), program.squared_speeds(x))
}
