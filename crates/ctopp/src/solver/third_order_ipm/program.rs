//! The third-order convex program (formulation §8.2–8.3) written for the banded interior point:
//! every row and every objective term in the four scaled variables `(b_k, a_k, b_{k+1}, a_{k+1})`
//! of one interval, the same rows as the Clarabel program of `solver::third_order` (with the
//! same working set, `working`).

use std::collections::HashSet;

use crate::discrete::third_order::{CheckedPoint, CheckedPoints, RateForm};
use crate::model::problem::Problem;
use crate::model::robot::PathCoefficients;
use crate::solver::profile::Profile;
use crate::solver::working_set::{near_bound, RowId, CAP, RATE, SCREEN};

/// Floor on a reference `b₀` at a checked point, relative to `B` (as the Clarabel program).
const REFERENCE_FLOOR: f64 = 1e-4;
/// A row below this fraction of its limit at the reference is written linearly (as there).
const LINEAR_BELOW: f64 = 0.6;
/// `b ≤ SPEED_CAP · B` everywhere (as there).
const SPEED_CAP: f64 = 1e4;

/// The four local variables of an interval.
pub(super) type Local = [f64; 4];

/// How the jerk and torque-rate rows are written (the Clarabel program's `RateRows`).
#[derive(Debug, Clone, Copy)]
pub enum Rates<'a> {
    /// The feasible start: `b ≤ B_p`, `|L| ≤ R/√B_p` with these caps, one per checked point.
    Start(&'a [f64]),
    /// The conservative rows about this reference.
    About(&'a Profile),
}

/// The ends of the motion (the Clarabel program's `Ends`): `b` at both ends, and `s̈` where given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Boundary {
    /// `b` at the start; 0 makes the first interval an arc from rest.
    pub b_start: f64,
    /// `b` at the end; 0 makes the last interval an arc to rest.
    pub b_end: f64,
    /// `s̈` at the start when given.
    pub a_start: Option<f64>,
    /// `s̈` at the end when given.
    pub a_end: Option<f64>,
}

impl Boundary {
    pub(super) fn start_arc(&self) -> bool {
        self.b_start == 0.0
    }
    pub(super) fn end_arc(&self) -> bool {
        self.b_end == 0.0
    }
}

/// `lo ≤ c·x ≤ hi` on interval `k` (bounds normalised to at most 1 in size; one may be infinite).
#[derive(Debug, Clone, Copy)]
pub(super) struct LinearRow {
    pub(super) k: usize,
    pub(super) c: Local,
    pub(super) lo: f64,
    pub(super) hi: f64,
}

/// `(e·x + e₀)² + c·x + d ≤ 0` on interval `k`: a conservative jerk / torque-rate cone.
#[derive(Debug, Clone, Copy)]
pub(super) struct QuadraticRow {
    pub(super) k: usize,
    pub(super) e: Local,
    pub(super) e0: f64,
    pub(super) c: Local,
    pub(super) d: f64,
}

/// Which `√b` the time term of an interval divides by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Speeds {
    /// `√b_k + √b_{k+1}`.
    Both,
    /// `√b_{k+1}` alone (the start arc).
    Next,
    /// `√b_k` alone (the end arc).
    This,
}

/// `weight · (1 + Σ (eᵢ·x + e₀ᵢ)²) / y` on interval `k` (formulation §8.2: time, plus energy).
#[derive(Debug, Clone)]
pub(super) struct Term {
    pub(super) k: usize,
    pub(super) weight: f64,
    pub(super) speeds: Speeds,
    pub(super) energy: Vec<(Local, f64)>,
}

/// The program: `2(n+1)` variables `(b_k, a_k)`, some fixed; one relation per interval.
#[derive(Debug, Clone)]
pub(super) struct Program {
    pub(super) n: usize,
    pub(super) fixed: Vec<Option<f64>>,
    pub(super) relations: Vec<Local>,
    pub(super) linear: Vec<LinearRow>,
    pub(super) quadratic: Vec<QuadraticRow>,
    pub(super) terms: Vec<Term>,
    /// The first `domain` linear rows bound a free `b` below by 0: the objective's domain.
    pub(super) domain: usize,
}

/// `a`, `b`, `a'` at a checked point in the local variables.
struct PointExpr {
    a: Local,
    b: Local,
    da: Local,
}

/// What the program is built from.
pub(super) struct Inputs<'a> {
    pub(super) problem: &'a Problem,
    pub(super) points: &'a CheckedPoints,
    pub(super) scale: f64,
    pub(super) rates: Rates<'a>,
    pub(super) ends: Boundary,
    /// The profile the second-order rows and caps are screened about.
    pub(super) screen: &'a Profile,
    /// Rows kept whatever the screening (`None`: every row).
    pub(super) working: Option<&'a HashSet<RowId>>,
}

impl Program {
    /// The program of `inputs` (the rows of `Builder` in `solver::third_order`, every one).
    pub(super) fn build(inputs: &Inputs<'_>) -> Program {
        let n = inputs.points.intervals();
        let mut p = Program {
            n,
            fixed: vec![None; 2 * (n + 1)],
            relations: Vec::with_capacity(n),
            linear: Vec::with_capacity(40 * 3 * n),
            quadratic: Vec::new(),
            terms: Vec::with_capacity(n),
            domain: 0,
        };
        p.relations(inputs);
        p.terms(inputs);
        for (index, point) in inputs.points.points.iter().enumerate() {
            p.point_rows(inputs, index, point);
        }
        p
    }

    fn ds(inputs: &Inputs<'_>, k: usize) -> f64 {
        inputs.points.s[k + 1] - inputs.points.s[k]
    }

    fn is_arc(&self, ends: Boundary, k: usize) -> bool {
        (k == 0 && ends.start_arc()) || (k == self.n - 1 && ends.end_arc())
    }

    /// The interval relations, the fixed ends, `b ≥ 0` and `b ≤ SPEED_CAP · B`.
    fn relations(&mut self, inputs: &Inputs<'_>) {
        let (n, e, scale) = (self.n, inputs.ends, inputs.scale);
        self.fixed[0] = Some(e.b_start / scale);
        self.fixed[2 * n] = Some(e.b_end / scale);
        let a0 = if e.start_arc() { Some(0.0) } else { e.a_start };
        let an = if e.end_arc() { Some(0.0) } else { e.a_end };
        self.fixed[1] = a0.map(|a| a / scale);
        self.fixed[2 * n + 1] = an.map(|a| a / scale);
        for k in 0..n {
            let ds = Self::ds(inputs, k);
            self.relations.push(if k == 0 && e.start_arc() {
                [0.0, 0.0, 1.0, -1.5 * ds]
            } else if k == n - 1 && e.end_arc() {
                [1.0, 1.5 * ds, 0.0, 0.0]
            } else {
                [-1.0, -ds, 1.0, -ds]
            });
        }
        for k in 0..=n {
            if self.fixed[2 * k].is_none() {
                let (i, j) = if k < n { (k, 0) } else { (k - 1, 2) };
                let mut c = [0.0; 4];
                c[j] = 1.0 / SPEED_CAP;
                self.linear.push(LinearRow {
                    k: i,
                    c,
                    lo: 0.0,
                    hi: 1.0,
                });
                self.domain += 1;
            }
        }
        if e.start_arc() {
            self.linear.push(LinearRow {
                k: 0,
                c: [0.0, 0.0, 0.0, 1.0],
                lo: 0.0,
                hi: f64::INFINITY,
            });
        }
        if e.end_arc() {
            self.linear.push(LinearRow {
                k: n - 1,
                c: [0.0, 1.0, 0.0, 0.0],
                lo: f64::NEG_INFINITY,
                hi: 0.0,
            });
        }
    }

    /// Each interval's time term, with the energy of its midpoint torques (formulation §8.2).
    fn terms(&mut self, inputs: &Inputs<'_>) {
        let problem = inputs.problem;
        let energy = (problem.objective.energy > 0.0).then(|| {
            (
                problem.objective.energy,
                problem.objective.scale(&problem.limits),
            )
        });
        for k in 0..self.n {
            let arc = self.is_arc(inputs.ends, k);
            let (speeds, w) = match (arc, k) {
                (false, _) => (Speeds::Both, 1.0),
                (true, 0) => (Speeds::Next, 1.5),
                (true, _) => (Speeds::This, 1.5),
            };
            let energy = match &energy {
                Some((gamma, tau_scale)) => {
                    let mid = inputs.points.at(k, 1);
                    let e = self.point_expr(inputs, mid);
                    midpoint_torques(problem, mid, &e, inputs.scale, tau_scale)
                        .into_iter()
                        .map(|(c, c0)| (c.map(|v| v * gamma.sqrt()), c0 * gamma.sqrt()))
                        .collect()
                }
                None => Vec::new(),
            };
            self.terms.push(Term {
                k,
                weight: 2.0 * Self::ds(inputs, k) / inputs.scale.sqrt() * w,
                speeds,
                energy,
            });
        }
    }

    /// `a`, `b`, `a'` at a point (formulation §8.2; the arcs' powers of the distance to rest).
    fn point_expr(&self, inputs: &Inputs<'_>, p: &CheckedPoint) -> PointExpr {
        let (n, k, e) = (self.n, p.interval, inputs.ends);
        let ds = Self::ds(inputs, k);
        if k == 0 && e.start_arc() {
            let x = p.sigma / ds;
            return PointExpr {
                a: [0.0, 0.0, 0.0, x.cbrt()],
                b: [0.0, 0.0, 0.0, 1.5 * ds * x * x.cbrt()],
                da: [0.0; 4],
            };
        }
        if k == n - 1 && e.end_arc() {
            let x = (ds - p.sigma) / ds;
            return PointExpr {
                a: [0.0, x.cbrt(), 0.0, 0.0],
                b: [0.0, -1.5 * ds * x * x.cbrt(), 0.0, 0.0],
                da: [0.0; 4],
            };
        }
        let x = p.sigma / ds;
        PointExpr {
            a: [0.0, 1.0 - x, 0.0, x],
            b: [1.0, 2.0 * p.sigma - p.sigma * x, 0.0, p.sigma * x],
            da: [0.0, -1.0 / ds, 0.0, 1.0 / ds],
        }
    }

    /// A checked point's second-order rows, speed cap and third-order rows.
    fn point_rows(&mut self, inputs: &Inputs<'_>, index: usize, p: &CheckedPoint) {
        let e = self.point_expr(inputs, p);
        let (k, scale) = (p.interval, inputs.scale);
        let arc = self.is_arc(inputs.ends, k);
        let screen = inputs.screen.point_state(k, p.sigma);
        let keep =
            |id: RowId, near: bool| arc || near || inputs.working.is_none_or(|w| w.contains(&id));
        for (i, row) in p.rows.iter().enumerate() {
            let near = near_bound(row.alpha * screen.a + row.beta * screen.b, row.lo, row.hi);
            if keep((index, i), near) {
                let c = combine(&[(&e.a, row.alpha), (&e.b, row.beta)], scale);
                self.push_range(k, c, row.lo, row.hi);
            }
        }
        if p.cap.is_finite() && keep((index, CAP), screen.b > SCREEN * p.cap) {
            self.push_range(k, e.b, f64::NEG_INFINITY, p.cap / scale);
        }
        if arc {
            self.arc_rows(inputs, p);
            return;
        }
        let reference = match inputs.rates {
            Rates::Start(_) => None,
            Rates::About(r) => Some(r.point_state(k, p.sigma)),
        };
        let floor = REFERENCE_FLOOR * scale;
        let mut trust_region = None;
        for (j, form) in p.rates.iter().enumerate() {
            if let (Some(w), Some(r)) = (inputs.working, reference) {
                let near = form.value(r.da, r.a, r.b).abs() >= SCREEN * form.limit;
                if !near && !w.contains(&(index, RATE + j)) {
                    continue;
                }
            }
            let l = combine(&[(&e.da, form.u), (&e.a, form.v), (&e.b, form.w)], scale);
            match (inputs.rates, reference) {
                (Rates::Start(caps), _) => {
                    let cap = caps[index].max(floor);
                    let bound = form.limit / cap.sqrt();
                    self.push_range(k, l, -bound - form.r, bound - form.r);
                    self.push_range(k, e.b, f64::NEG_INFINITY, cap / scale);
                }
                (_, Some(r)) if form.value(r.da, r.a, r.b).abs() < LINEAR_BELOW * form.limit => {
                    let b0 = r.b.max(floor);
                    let bound = form.limit / (2.0 * b0).sqrt();
                    self.push_range(k, l, -bound - form.r, bound - form.r);
                    trust_region = Some(2.0 * b0);
                }
                (_, Some(r)) => self.cone_row(k, &e, &l, form, r.b.max(floor), scale),
                (_, None) => {}
            }
        }
        if let Some(cap) = trust_region {
            self.push_range(k, e.b, f64::NEG_INFINITY, cap / scale);
        }
    }

    /// `ℓ² ≤ 2 − b/b₀` with `ℓ = (L + r) √b₀/R` (formulation §8.3, `λ₀ = b₀/R`).
    fn cone_row(
        &mut self,
        k: usize,
        e: &PointExpr,
        l: &Local,
        form: &RateForm,
        b0: f64,
        scale: f64,
    ) {
        let f = b0.sqrt() / form.limit;
        self.quadratic.push(QuadraticRow {
            k,
            e: l.map(|v| f * v),
            e0: f * form.r,
            c: e.b.map(|v| v * scale / b0),
            d: -2.0,
        });
    }

    /// The exact end-arc rows: a bound on the arc's end acceleration (formulation §8.3).
    fn arc_rows(&mut self, inputs: &Inputs<'_>, p: &CheckedPoint) {
        let (n, k) = (self.n, p.interval);
        let ds = Self::ds(inputs, k);
        let (r, sign, var) = if k == 0 && inputs.ends.start_arc() {
            (p.sigma, 1.0, 3)
        } else {
            (ds - p.sigma, -1.0, 1)
        };
        debug_assert!(k == 0 || k == n - 1);
        for form in &p.rates {
            if let Some(bound) = form.arc_acceleration_bound(r, sign, ds) {
                let a_max = (bound / inputs.scale).max(1e-300);
                let mut c = [0.0; 4];
                c[var] = sign / a_max;
                self.linear.push(LinearRow {
                    k,
                    c,
                    lo: f64::NEG_INFINITY,
                    hi: 1.0,
                });
            }
        }
    }

    /// `lo ≤ c·x ≤ hi`, scaled so that the larger finite bound is 1 in size.
    fn push_range(&mut self, k: usize, c: Local, lo: f64, hi: f64) {
        let norm = [lo, hi]
            .iter()
            .filter(|v| v.is_finite())
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(1e-300);
        self.linear.push(LinearRow {
            k,
            c: c.map(|v| v / norm),
            lo: lo / norm,
            hi: hi / norm,
        });
    }
}

/// `scale · Σ f · expr`.
fn combine(parts: &[(&Local, f64)], scale: f64) -> Local {
    let mut out = [0.0; 4];
    for (expr, f) in parts {
        for (o, v) in out.iter_mut().zip(expr.iter()) {
            *o += scale * f * v;
        }
    }
    out
}

/// `τ_i/τ̄_i = (m a + c b + g)/τ̄_i` at a midpoint, per joint, in the local variables.
fn midpoint_torques(
    problem: &Problem,
    mid: &CheckedPoint,
    e: &PointExpr,
    scale: f64,
    tau_scale: &[f64],
) -> Vec<(Local, f64)> {
    let robot = problem.robot.as_ref();
    let n = robot.dof();
    let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    if problem.path.eval(mid.s, &mut q, &mut dq, &mut ddq).is_err() {
        return Vec::new();
    }
    let (mut m, mut c, mut g) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    robot.path_coefficients(
        &q,
        &dq,
        &ddq,
        &mut PathCoefficients {
            m: &mut m,
            c: &mut c,
            g: &mut g,
        },
    );
    (0..n)
        .map(|i| {
            let f = scale / tau_scale[i];
            let out: Local = std::array::from_fn(|j| f * (m[i] * e.a[j] + c[i] * e.b[j]));
            (out, g[i] / tau_scale[i])
        })
        .collect()
}
