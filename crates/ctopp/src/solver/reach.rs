//! Reachability solver (TOPP-RA style) for time-only objectives, on the SOCP's discretization.
//!
//! Interval k couples `x = b_k` and `y = b_{k+1}`: with `a_k = (y − x)/(2Δs_k)` and
//! `b̂_k = (x + y)/2` (formulation §2) every row `lo ≤ α a_k + β b̂_k ≤ hi` is a pair of half-planes in
//! `(x, y)`. The backward pass computes the controllable sets `K_k = [lo_k, hi_k]` (speeds at `s_k`
//! from which the end can be reached) by projecting each interval's polygon onto `x`; the forward
//! pass takes the largest `b_{k+1}` reachable from `b_k`. Projections are exact 2-variable LPs
//! (Fourier–Motzkin over pairs of half-planes, no allocation). Each interval's half-planes are
//! built once, into one flat buffer that both passes read.
//!
//! Tolerances: every half-plane `n·(x, y) ≤ r` is relaxed *relatively*, each coefficient moved by
//! `ε|·|` in the loosening direction (`x, y ≥ 0`), i.e. a row may be exceeded by
//! `ε (|r| + |n_x| x + |n_y| y)`. The backward pass uses [`EPS_BACKWARD`], the forward pass twice
//! that, so a speed inside `K_k` always has a non-empty step set despite round-off (the classic
//! "forward pass fails at index 0" of TOPP-RA). Relative relaxation keeps this scale-free: tiny
//! motions (huge `b`) and `b ≈ 0` are treated alike.
//!
//! Optimality: the greedy profile is the pointwise largest feasible one — hence time-optimal —
//! where the one-step map `x ↦ max y` is non-decreasing. Alongside it the forward pass carries
//! an upper bound `ū_k` on every feasible `b_k` (`ū_{k+1}` = max `y` over `x ∈ [lo_k, ū_k]`),
//! from which a lower bound on the optimal time follows (per interval, the largest
//! `√b_k + √b_{k+1}` any feasible profile can have there; see `lower_bound`): the report's
//! certificate is the gap between the two (zero where the map is monotone).

mod diagnose;

use std::time::Instant;

use crate::discrete::constraints::{Constraints, Row};
use crate::discrete::problem::DiscreteProblem;
use crate::error::{Error, InfeasibleAt, LimitKind, Result, SolverKind, Stage};
use crate::solver::interface::{Certificate, SolveStatus, Solver, SolverReport};
use crate::solver::profile::Profile;
use crate::solver::settings::SolverChoice;

/// Relative relaxation of every constraint in the backward pass.
pub const EPS_BACKWARD: f64 = 1e-10;
/// Relative relaxation in the forward pass (larger, so that `K_k` is always enterable).
pub const EPS_FORWARD: f64 = 2.0 * EPS_BACKWARD;

/// `n_x x + n_y y ≤ r`, tagged with where it comes from.
#[derive(Debug, Clone, Copy)]
struct HalfPlane {
    nx: f64,
    ny: f64,
    r: f64,
    origin: Origin,
}

/// Which constraint a half-plane stands for.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Origin {
    /// Row `index` of the interval, upper (`hi`) or lower (`lo`) side.
    Row { index: usize, upper: bool },
    /// `b_k ≤ b̄_k` or `b_k ≥ 0`.
    SpeedBox,
    /// `b_{k+1} ∈ K_{k+1}` (the rest of the path).
    Continuation,
}

impl HalfPlane {
    /// The plane `p` tagged with `origin`.
    fn tagged([nx, ny, r]: Plane, origin: Origin) -> Self {
        HalfPlane { nx, ny, r, origin }
    }
}

/// A closed interval `[lo, hi]`; empty when `lo > hi`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    fn is_empty(&self) -> bool {
        self.lo.partial_cmp(&self.hi).is_none_or(|o| o.is_gt())
    }
}

/// The half-planes of one interval with their origins (for diagnosis; the passes use [`Split`]).
struct Scratch {
    planes: Vec<HalfPlane>,
}

impl Scratch {
    fn new(cons: &Constraints) -> Self {
        let widest = (0..cons.intervals())
            .map(|k| cons.interval_rows(k).len())
            .max()
            .unwrap_or(0);
        Scratch {
            planes: Vec::with_capacity(2 * widest + 4),
        }
    }

    /// Loads interval k's rows and `0 ≤ x ≤ b̄_k` (not the continuation), relaxed by `eps`.
    fn load(&mut self, cons: &Constraints, k: usize, eps: f64) {
        self.planes.clear();
        let half_inv = 0.5 / cons.ds()[k];
        for (index, row) in cons.interval_rows(k).iter().enumerate() {
            for (upper, plane) in row_planes(row, half_inv) {
                let origin = Origin::Row { index, upper };
                self.planes
                    .push(HalfPlane::tagged(loosen(plane, eps), origin));
            }
        }
        let origin = Origin::SpeedBox;
        self.planes.push(HalfPlane {
            nx: -1.0,
            ny: 0.0,
            r: 0.0,
            origin,
        });
        if cons.b_max()[k].is_finite() {
            let r = cons.b_max()[k] * (1.0 + eps);
            self.planes.push(HalfPlane {
                nx: 1.0,
                ny: 0.0,
                r,
                origin,
            });
        }
    }

    /// Adds `y ∈ next` (the continuation), unrelaxed: `next` comes from relaxed rows already.
    fn push_continuation(&mut self, next: Interval) {
        let origin = Origin::Continuation;
        self.planes.push(HalfPlane {
            nx: 0.0,
            ny: -1.0,
            r: -next.lo,
            origin,
        });
        if next.hi.is_finite() {
            self.planes.push(HalfPlane {
                nx: 0.0,
                ny: 1.0,
                r: next.hi,
                origin,
            });
        }
    }
}

/// The row's half-planes `±(p x + q y) ≤ ±bound` for its finite bounds, tagged upper (`hi`)
/// or lower (`lo`), unrelaxed.
fn row_planes(row: &Row, half_inv: f64) -> impl Iterator<Item = (bool, Plane)> {
    let (p, q) = row_in_xy(row, half_inv);
    [(true, 1.0, row.hi), (false, -1.0, -row.lo)]
        .into_iter()
        .filter(|(_, _, bound)| bound.is_finite())
        .map(move |(upper, sign, bound)| (upper, [sign * p, sign * q, bound]))
}

/// Coefficients `(p, q)` of a row as `p x + q y` (`half_inv = 1/(2Δs)`).
fn row_in_xy(row: &Row, half_inv: f64) -> (f64, f64) {
    let b = 0.5 * row.beta;
    let a = row.alpha * half_inv;
    (b - a, b + a)
}

/// Range of `x` over the polygon `planes` (exact, by Fourier–Motzkin elimination of `y`).
fn project_x(planes: &[HalfPlane]) -> Interval {
    let mut out = Bounds::default();
    for lower in planes {
        if lower.ny == 0.0 {
            out.tighten(lower.nx, lower.r);
            continue;
        }
        if lower.ny > 0.0 {
            continue;
        }
        for upper in planes.iter().filter(|u| u.ny > 0.0) {
            // lower·ny_u + upper·(−ny_l): y cancels, both multipliers positive.
            let coef = lower.nx * upper.ny - upper.nx * lower.ny;
            let rhs = lower.r * upper.ny - upper.r * lower.ny;
            out.tighten(coef, rhs);
        }
    }
    out.interval()
}

/// Bounds `lo ≤ x ≤ hi` kept as fractions `num/den` (`den ≥ 0`), so that tightening needs no
/// division; `den = 0` stands for an infinite bound.
#[derive(Debug, Clone, Copy)]
struct Bounds {
    lo: (f64, f64),
    hi: (f64, f64),
    empty: bool,
}

impl Default for Bounds {
    fn default() -> Self {
        Bounds {
            lo: (-1.0, 0.0),
            hi: (1.0, 0.0),
            empty: false,
        }
    }
}

impl Bounds {
    /// Applies `coef·x ≤ rhs`.
    #[inline]
    fn tighten(&mut self, coef: f64, rhs: f64) {
        if coef > 0.0 {
            if rhs * self.hi.1 < self.hi.0 * coef {
                self.hi = (rhs, coef);
            }
        } else if coef < 0.0 {
            if -rhs * self.lo.1 > self.lo.0 * -coef {
                self.lo = (-rhs, -coef);
            }
        } else if rhs < 0.0 {
            self.empty = true;
        }
    }

    fn interval(&self) -> Interval {
        if self.empty {
            return Interval {
                lo: f64::INFINITY,
                hi: f64::NEG_INFINITY,
            };
        }
        let value = |(num, den): (f64, f64)| {
            if den == 0.0 {
                num * f64::INFINITY
            } else {
                num / den
            }
        };
        Interval {
            lo: value(self.lo),
            hi: value(self.hi),
        }
    }
}

/// The same planes with `x` and `y` exchanged.
fn swap_axes(planes: &mut [HalfPlane]) {
    for p in planes {
        std::mem::swap(&mut p.nx, &mut p.ny);
    }
}

/// `(n_x, n_y, r)` of the half-plane `n_x x + n_y y ≤ r`.
type Plane = [f64; 3];

/// Loosens a half-plane by the relative amount `eps` (valid for `x, y ≥ 0`).
#[inline]
fn loosen(p: Plane, eps: f64) -> Plane {
    [
        p[0] - eps * p[0].abs(),
        p[1] - eps * p[1].abs(),
        p[2] + eps * p[2].abs(),
    ]
}

/// Every interval's half-planes, built once from the rows into flat buffers that both passes
/// read: interval k's `y`-lower planes (`n_y < 0`) are `planes[lower[k]..upper[k]]`, its
/// `y`-upper planes (`n_y > 0`) `planes[upper[k]..lower[k + 1]]`, relaxed by [`EPS_BACKWARD`]
/// for the backward pass; `forward` holds the same planes loosened once more by
/// `EPS_BACKWARD` (a total of `(1 ± ε)²`, i.e. [`EPS_FORWARD`] up to `ε²`) for the forward pass.
/// The `x`-only ones and `0 ≤ x ≤ b̄_k` are folded into `x_only[k]`.
struct Planes {
    planes: Vec<Plane>,
    forward: Vec<Plane>,
    lower: Vec<usize>,
    upper: Vec<usize>,
    x_only: Vec<Bounds>,
}

impl Planes {
    fn new(cons: &Constraints) -> Self {
        let n = cons.intervals();
        let eps = EPS_BACKWARD;
        let mut out = Planes {
            planes: Vec::with_capacity(2 * cons.rows().len()),
            forward: Vec::new(),
            lower: Vec::with_capacity(n + 1),
            upper: Vec::with_capacity(n),
            x_only: Vec::with_capacity(n),
        };
        let mut uppers: Vec<Plane> = Vec::new();
        for k in 0..n {
            let half_inv = 0.5 / cons.ds()[k];
            let mut x_only = Bounds::default();
            x_only.tighten(-1.0, 0.0);
            if cons.b_max()[k].is_finite() {
                x_only.tighten(1.0, cons.b_max()[k] * (1.0 + eps));
            }
            out.lower.push(out.planes.len());
            uppers.clear();
            for row in cons.interval_rows(k) {
                for (_, plane) in row_planes(row, half_inv) {
                    let plane = loosen(plane, eps);
                    if plane[1] < 0.0 {
                        out.planes.push(plane);
                    } else if plane[1] > 0.0 {
                        uppers.push(plane);
                    } else {
                        x_only.tighten(plane[0], plane[2]);
                    }
                }
            }
            out.upper.push(out.planes.len());
            out.planes.extend_from_slice(&uppers);
            out.x_only.push(x_only);
        }
        out.lower.push(out.planes.len());
        out.forward = out.planes.iter().map(|p| loosen(*p, eps)).collect();
        out
    }

    #[inline]
    fn lower(&self, k: usize) -> &[Plane] {
        &self.planes[self.lower[k]..self.upper[k]]
    }

    #[inline]
    fn upper(&self, k: usize) -> &[Plane] {
        &self.planes[self.upper[k]..self.lower[k + 1]]
    }

    /// Interval k's planes as the forward pass uses them (loosened once more).
    #[inline]
    fn forward(&self, k: usize) -> &[Plane] {
        &self.forward[self.lower[k]..self.lower[k + 1]]
    }

    /// The forward pass's `y`-upper planes of interval k.
    #[inline]
    fn forward_upper(&self, k: usize) -> &[Plane] {
        &self.forward[self.upper[k]..self.lower[k + 1]]
    }

    /// Range of `x` over interval k's polygon with `y ∈ next` (Fourier–Motzkin elimination of
    /// `y`; the continuation `y ≥ next.lo`, `y ≤ next.hi` is paired in closed form).
    fn project_x(&self, k: usize, next: Interval) -> Interval {
        let mut out = self.x_only[k];
        let (lower, upper) = (self.lower(k), self.upper(k));
        for u in upper {
            out.tighten(u[0], u[2] - next.lo * u[1]);
        }
        if next.hi.is_finite() {
            for l in lower {
                out.tighten(l[0], l[2] - next.hi * l[1]);
            }
            out.tighten(0.0, next.hi - next.lo);
        }
        for l in lower {
            for u in upper {
                out.tighten(l[0] * u[1] - u[0] * l[1], l[2] * u[1] - u[2] * l[1]);
            }
        }
        out.interval()
    }

    /// Range of `y` at fixed `x` on interval k (forward relaxation, `y ∈ next`) and the left
    /// slope of `x ↦ max y` there.
    fn step(&self, k: usize, x: f64, next: Interval) -> (Interval, f64) {
        let mut out = Bounds::default();
        for p in self.forward(k) {
            out.tighten(p[1], p[2] - p[0] * x);
        }
        out.tighten(-1.0, -next.lo);
        if next.hi.is_finite() {
            out.tighten(1.0, next.hi);
        }
        let range = out.interval();
        let tol = 1e-12 * (1.0 + range.hi.abs());
        let mut slope = f64::NEG_INFINITY;
        for p in self.forward_upper(k) {
            if ((p[2] - p[0] * x) - range.hi * p[1]).abs() <= tol * p[1] {
                slope = slope.max(-p[0] / p[1]);
            }
        }
        if next.hi.is_finite() && (next.hi - range.hi).abs() <= tol {
            slope = slope.max(0.0);
        }
        (range, slope)
    }

    /// Largest `y` over interval k's polygon (forward relaxation, `y ∈ next`) with
    /// `x ∈ [x_lo, x_hi]`, by Fourier–Motzkin elimination of `x`.
    fn max_y(&self, k: usize, x_lo: f64, x_hi: f64, next: Interval) -> f64 {
        let extra = [
            [1.0, 0.0, x_hi],
            [-1.0, 0.0, -x_lo],
            [0.0, -1.0, -next.lo],
            [0.0, 1.0, next.hi],
        ];
        let all = self
            .forward(k)
            .iter()
            .copied()
            .chain(extra.into_iter().filter(|p| p[2].is_finite()));
        let mut out = Bounds::default();
        for l in all.clone() {
            if l[0] == 0.0 {
                out.tighten(l[1], l[2]);
            } else if l[0] < 0.0 {
                for u in all.clone().filter(|u| u[0] > 0.0) {
                    out.tighten(l[1] * u[0] - u[1] * l[0], l[2] * u[0] - u[2] * l[0]);
                }
            }
        }
        out.interval().hi
    }

    /// An upper bound on `√x + √y` over interval k's polygon (forward relaxation) within the box
    /// `[x_lo, x_hi] × [y_lo, y_hi]`, or `None` if the clipped polygon comes out empty.
    ///
    /// The box is clipped by every plane (Sutherland–Hodgman); `√x + √y` is increasing in both
    /// coordinates, so its maximum lies on the boundary, and on each edge it is concave in the
    /// edge parameter: the edge maximum is at an end or at the stationary point
    /// `dx²·y = dy²·x` (edges with `dx·dy < 0`). `work` holds the two vertex buffers.
    fn max_speed_sum(
        &self,
        k: usize,
        (x_lo, x_hi): (f64, f64),
        (y_lo, y_hi): (f64, f64),
        work: &mut (Vec<[f64; 2]>, Vec<[f64; 2]>),
    ) -> Option<f64> {
        let (poly, next) = work;
        poly.clear();
        poly.extend([[x_lo, y_lo], [x_hi, y_lo], [x_hi, y_hi], [x_lo, y_hi]]);
        for p in self.forward(k) {
            next.clear();
            let side = |v: &[f64; 2]| p[0] * v[0] + p[1] * v[1] - p[2];
            for (i, a) in poly.iter().enumerate() {
                let b = &poly[(i + 1) % poly.len()];
                let (da, db) = (side(a), side(b));
                if da <= 0.0 {
                    next.push(*a);
                }
                if (da <= 0.0) != (db <= 0.0) {
                    let t = da / (da - db);
                    next.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
                }
            }
            std::mem::swap(poly, next);
            if poly.is_empty() {
                return None;
            }
        }
        let f = |x: f64, y: f64| x.max(0.0).sqrt() + y.max(0.0).sqrt();
        let mut best = f64::NEG_INFINITY;
        for (i, a) in poly.iter().enumerate() {
            let b = &poly[(i + 1) % poly.len()];
            best = best.max(f(a[0], a[1]));
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            if dx * dy < 0.0 {
                let t = (dy * dy * a[0] - dx * dx * a[1]) / (dx * dy * (dx - dy));
                let t = t.clamp(0.0, 1.0);
                best = best.max(f(a[0] + t * dx, a[1] + t * dy));
            }
        }
        Some(best)
    }
}

/// The controllable sets `K_0 … K_N`, or where the backward pass found an empty one.
pub fn controllable_sets(cons: &Constraints) -> Result<Vec<Interval>> {
    backward(cons, &Planes::new(cons))
}

/// The backward pass over prebuilt planes, with an empty set explained by [`diagnose`].
fn backward(cons: &Constraints, planes: &Planes) -> Result<Vec<Interval>> {
    match sweep(cons, planes) {
        Ok(sets) => {
            check_start(cons, &sets)?;
            Ok(sets)
        }
        Err(Stop::Empty { k, next }) => Err(Error::Infeasible(diagnose::explain(cons, k, next))),
        Err(Stop::Unbounded { k }) => Err(unbounded_speed(cons, k)),
    }
}

/// Why the backward sweep stopped.
enum Stop {
    /// `K_k` is empty although `K_{k+1} = next` is not.
    Empty { k: usize, next: Interval },
    /// Nothing bounds the speed on interval k.
    Unbounded { k: usize },
}

/// The controllable sets `K_0 … K_N` (without the start-speed check), or where they stop.
fn sweep(cons: &Constraints, planes: &Planes) -> std::result::Result<Vec<Interval>, Stop> {
    let n = cons.intervals();
    let mut sets = vec![Interval { lo: 0.0, hi: 0.0 }; n + 1];
    sets[n] = Interval {
        lo: cons.b_end(),
        hi: cons.b_end(),
    };
    for k in (0..n).rev() {
        let set = planes.project_x(k, sets[k + 1]);
        if set.is_empty() {
            return Err(Stop::Empty {
                k,
                next: sets[k + 1],
            });
        }
        if !set.hi.is_finite() {
            return Err(Stop::Unbounded { k });
        }
        sets[k] = Interval {
            lo: set.lo.max(0.0),
            hi: set.hi,
        };
    }
    Ok(sets)
}

/// Whether `cons` has a feasible profile: every controllable set non-empty and the start
/// speed inside `K_0` (no diagnosis: the diagnosis itself asks this).
fn feasible(cons: &Constraints) -> bool {
    match sweep(cons, &Planes::new(cons)) {
        Ok(sets) => check_start(cons, &sets).is_ok(),
        Err(_) => false,
    }
}

/// The greedy forward pass: the profile and the upper bounds `ū_k` on any feasible `b_k`.
fn forward(cons: &Constraints, planes: &Planes, sets: &[Interval]) -> Result<(Vec<f64>, Vec<f64>)> {
    let n = cons.intervals();
    let mut b = vec![0.0; n + 1];
    let mut bound = vec![0.0; n + 1];
    b[0] = cons.b_start().clamp(sets[0].lo, sets[0].hi);
    bound[0] = b[0];
    for k in 0..n {
        let next = sets[k + 1];
        let (range, slope) = planes.step(k, b[k], next);
        b[k + 1] = greedy_step(cons, k, b[k], range, next)?;
        bound[k + 1] = if bound[k] == b[k] && (slope >= 0.0 || b[k] <= sets[k].lo) {
            b[k + 1]
        } else {
            bound_step(planes, k, sets[k], bound[k], b[k + 1], next)
        };
    }
    b[n] = cons.b_end();
    bound[n] = cons.b_end();
    Ok((b, bound))
}

/// Largest `b_{k+1}` reachable from `x = b_k` (step range `range`) within `K_{k+1}`.
fn greedy_step(
    cons: &Constraints,
    k: usize,
    x: f64,
    range: Interval,
    next: Interval,
) -> Result<f64> {
    if range.is_empty() && range.lo - range.hi > 1e-9 * (1.0 + next.hi) {
        return Err(Error::Numerical {
            stage: Stage::Reachability,
            why: format!(
                "no admissible speed at s = {} from b = {x} (step range [{}, {}]); please report this problem",
                cons.s()[k + 1], range.lo, range.hi
            ),
        });
    }
    Ok(range.hi.min(next.hi).max(next.lo))
}

/// `ū_{k+1}`: the largest `y` over `x ∈ [lo_k, ū_k]`, cheap where the step map is monotone.
fn bound_step(
    planes: &Planes,
    k: usize,
    set: Interval,
    bound: f64,
    greedy: f64,
    next: Interval,
) -> f64 {
    let (range, slope) = planes.step(k, bound, next);
    if bound <= set.lo || slope >= 0.0 {
        return range.hi.max(greedy);
    }
    planes.max_y(k, set.lo, bound, next).max(greedy)
}

/// Below this relative excess of `√ū_k + √ū_{k+1}` over the greedy `√b_k + √b_{k+1}` an
/// interval keeps the plain bound (the polygon maximum would gain at most that much there).
const POLYGON_MIN_LOSS: f64 = 1e-4;

/// A lower bound on the duration of every feasible profile (the certificate's "dual" value).
///
/// Any feasible `b` has, on each interval k, `(b_k, b_{k+1})` in that interval's polygon (the
/// rows hold, relaxed only loosens them) with `b_k ∈ [lo_k, ū_k]` and
/// `b_{k+1} ∈ [lo_{k+1}, ū_{k+1}]` (`lo` from the controllable sets, `ū` the forward upper
/// bounds). So `√b_k + √b_{k+1} ≤ S_k`, the maximum of `√x + √y` over that clipped polygon, and
/// `Δt_k ≥ 2Δs_k / S_k`; summed, `T ≥ Σ 2Δs_k / S_k`. Where the step map is monotone
/// (`ū = b` at both ends) `S_k = √b_k + √b_{k+1}` and the interval contributes no gap. Elsewhere
/// the polygon maximum is used, which is tighter than the plain `√ū_k + √ū_{k+1}` because the
/// two ends cannot both be at their upper bounds where the map decreases; any `S_k` at least as
/// large as a valid one is valid too, so it is taken as
/// `max(√b_k + √b_{k+1}, min(S_poly (1 + 1e-12), √ū_k + √ū_{k+1}))` — the margin covers the
/// round-off of the clipping, far below the rows' relaxation.
fn lower_bound(
    cons: &Constraints,
    planes: &Planes,
    sets: &[Interval],
    b: &[f64],
    bound: &[f64],
) -> f64 {
    let mut work = (Vec::with_capacity(16), Vec::with_capacity(16));
    let mut total = 0.0;
    for k in 0..cons.intervals() {
        let greedy = b[k].sqrt() + b[k + 1].sqrt();
        let (u0, u1) = (bound[k].max(b[k]), bound[k + 1].max(b[k + 1]));
        let plain = u0.sqrt() + u1.sqrt();
        let sum = if plain <= greedy * (1.0 + POLYGON_MIN_LOSS) {
            plain
        } else {
            let xs = (sets[k].lo.min(b[k]), u0);
            let ys = (sets[k + 1].lo.min(b[k + 1]), u1);
            let tight = planes
                .max_speed_sum(k, xs, ys, &mut work)
                .map_or(plain, |m| (m * (1.0 + 1e-12)).min(plain));
            tight.max(greedy)
        };
        total += 2.0 * (cons.s()[k + 1] - cons.s()[k]) / sum;
    }
    total
}

/// The speed is unbounded on interval k: the path does not move there.
fn unbounded_speed(cons: &Constraints, k: usize) -> Error {
    Error::invalid(
        "path",
        format!(
            "no limit bounds the speed between s = {:.6} and s = {:.6}: the path's joint derivatives q', q'' there are below 1e-12 of the limits, so no speed can be derived from them — a standstill, or a path too short for the limits' scale (a line of 1e-11 m, waypoints 1e-12 apart); remove the standstill or make the path longer",
            cons.s()[k],
            cons.s()[k + 1]
        ),
    )
}

/// The start speed must lie in `K_0`.
fn check_start(cons: &Constraints, sets: &[Interval]) -> Result<()> {
    let k0 = sets[0];
    let slack = 1e-9 * (1.0 + k0.hi);
    if cons.b_start() > k0.hi + slack || cons.b_start() < k0.lo - slack {
        return Err(Error::Infeasible(diagnose::start_speed(cons, sets)));
    }
    Ok(())
}

/// The reachability solver as a [`Solver`]: time-only objectives, linear rows only.
#[derive(Debug, Clone, Copy, Default)]
pub struct Reachability;

impl Solver for Reachability {
    fn choice(&self) -> SolverChoice {
        SolverChoice::Reachability
    }

    fn check(&self, problem: &DiscreteProblem) -> Result<()> {
        if !problem.problem().objective.is_time_only() {
            return Err(Error::Unsupported {
                solver: SolverKind::Reachability,
                why: "it minimises time only; use the SOCP (or auto) for energy or torque-variation weights".into(),
            });
        }
        if problem.constraints().has_cones() {
            return Err(Error::Unsupported {
                solver: SolverKind::Reachability,
                why: "it takes linear rows only, and this problem has second-order-cone limits; use the SOCP (or auto)".into(),
            });
        }
        Ok(())
    }

    fn solve(
        &self,
        problem: &DiscreteProblem,
        _reference: Option<&Profile>,
    ) -> Result<(Profile, SolverReport)> {
        self.check(problem)?;
        solve(problem.constraints())
    }
}

/// Solves the time-optimal problem by reachability (see the module doc).
pub fn solve(cons: &Constraints) -> Result<(Profile, SolverReport)> {
    let started = Instant::now();
    crate::cancel::checkpoint()?;
    let planes = Planes::new(cons);
    let sets = backward(cons, &planes)?;
    crate::cancel::checkpoint()?;
    let (b, bound) = forward(cons, &planes, &sets)?;
    check_traversable(cons, &b)?;
    let profile = Profile::from_b(cons.s().to_vec(), b)?;
    let duration = profile.duration()?;
    let bound: Vec<f64> = bound.into_iter().map(|v| v.max(0.0)).collect();
    let lower = lower_bound(cons, &planes, &sets, profile.b(), &bound);
    let solve_time = started.elapsed();
    let gap = (duration - lower).max(0.0) / duration;
    let certificate = Certificate {
        primal_objective: duration,
        dual_objective: lower,
        relative_gap: gap,
        primal_residual: max_violation(cons, &profile),
        dual_residual: 0.0,
    };
    let status = if gap <= 1e-8 {
        SolveStatus::Optimal
    } else {
        SolveStatus::AlmostOptimal
    };
    Ok((
        profile,
        SolverReport::single(
            SolverKind::Reachability,
            status,
            0,
            Some(certificate),
            solve_time,
        ),
    ))
}

/// Runs the backward pass only and returns where it finds the problem infeasible, if it does.
pub fn locate_infeasibility(cons: &Constraints) -> Option<InfeasibleAt> {
    match controllable_sets(cons) {
        Err(Error::Infeasible(at)) => Some(at),
        _ => None,
    }
}

/// Two consecutive zero speeds: the interval would take forever.
fn check_traversable(cons: &Constraints, b: &[f64]) -> Result<()> {
    match b.windows(2).position(|w| w[0] <= 0.0 && w[1] <= 0.0) {
        None => Ok(()),
        Some(k) => Err(Error::Infeasible(InfeasibleAt {
            start_speed: None,
            s: cons.s()[k],
            joint: None,
            limit: LimitKind::Torque,
            detail: format!(
                "only zero speed is feasible on [{:.6}, {:.6}], so it is never traversed; relax the limits there",
                cons.s()[k],
                cons.s()[k + 1]
            ),
        })),
    }
}

/// Largest violation of a row or bound, relative to the row's bound (`0` when feasible).
pub fn max_violation(cons: &Constraints, profile: &Profile) -> f64 {
    let mut worst = 0.0f64;
    for k in 0..cons.intervals() {
        let b_mid = profile.b_mid(k);
        for row in cons.interval_rows(k) {
            let v = row.alpha * profile.a()[k] + row.beta * b_mid;
            let excess = (v - row.hi).max(row.lo - v);
            if excess > 0.0 {
                worst = worst.max(excess / (1.0 + row.lo.abs().max(row.hi.abs())));
            }
        }
    }
    for (b, max) in profile.b().iter().zip(cons.b_max()) {
        if max.is_finite() {
            worst = worst.max((b - max) / (1.0 + max));
        }
    }
    worst
}

/// Turns [`Error::InfeasibleUnlocated`] into a located [`Error::Infeasible`] where the
/// reachability backward pass finds the empty controllable set; other errors pass through.
pub fn located(error: Error, constraints: &Constraints) -> Error {
    match error {
        Error::InfeasibleUnlocated { .. } => match locate_infeasibility(constraints) {
            Some(at) => Error::Infeasible(at),
            None => error,
        },
        other => other,
    }
}
