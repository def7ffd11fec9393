//! Reachability solver (TOPP-RA style) for time-only objectives, on the SOCP's discretization.
//!
//! Interval k couples `x = b_k` and `y = b_{k+1}`: with `a_k = (y − x)/(2Δs_k)` and
//! `b̂_k = (x + y)/2` (SPEC §2) every row `lo ≤ α a_k + β b̂_k ≤ hi` is a pair of half-planes in
//! `(x, y)`. The backward pass computes the controllable sets `K_k = [lo_k, hi_k]` (speeds at `s_k`
//! from which the end can be reached) by projecting each interval's polygon onto `x`; the forward
//! pass takes the largest `b_{k+1}` reachable from `b_k`. Projections are exact 2-variable LPs
//! (Fourier–Motzkin over pairs of half-planes, no allocation).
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
//! whose duration is a lower bound on the optimal time: the report's certificate is the gap
//! between the two (zero where the map is monotone).

mod diagnose;

use std::time::Instant;

use super::{Certificate, SolveStatus, SolverReport};
use crate::constraints::{Constraints, Row};
use crate::error::{Error, InfeasibleAt, LimitKind, Result};
use crate::profile::Profile;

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
    /// Loosens the half-plane by the relative amount `eps` (valid for `x, y ≥ 0`).
    fn relaxed(self, eps: f64) -> Self {
        HalfPlane {
            nx: self.nx - eps * self.nx.abs(),
            ny: self.ny - eps * self.ny.abs(),
            r: self.r + eps * self.r.abs(),
            ..self
        }
    }
}

/// A closed interval `[lo, hi]`; empty when `lo > hi`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub lo: f64,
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
        let half_inv = 0.5 / cons.ds[k];
        for (index, row) in cons.interval_rows(k).iter().enumerate() {
            let (p, q) = row_in_xy(row, half_inv);
            for (upper, sign, bound) in [(true, 1.0, row.hi), (false, -1.0, -row.lo)] {
                if bound.is_finite() {
                    let origin = Origin::Row { index, upper };
                    let plane = HalfPlane {
                        nx: sign * p,
                        ny: sign * q,
                        r: bound,
                        origin,
                    };
                    self.planes.push(plane.relaxed(eps));
                }
            }
        }
        let origin = Origin::SpeedBox;
        self.planes.push(HalfPlane {
            nx: -1.0,
            ny: 0.0,
            r: 0.0,
            origin,
        });
        if cons.b_max[k].is_finite() {
            let r = cons.b_max[k] * (1.0 + eps);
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

/// One interval's half-planes sorted for the hot loops: `y`-lower (`n_y < 0`), `y`-upper
/// (`n_y > 0`) as `(n_x, n_y, r)`, and the `x`-only ones folded into bounds.
struct Split {
    lower: Vec<[f64; 3]>,
    upper: Vec<[f64; 3]>,
    x_only: Bounds,
}

impl Split {
    fn new(cons: &Constraints) -> Self {
        let widest = (0..cons.intervals())
            .map(|k| cons.interval_rows(k).len())
            .max()
            .unwrap_or(0);
        Split {
            lower: Vec::with_capacity(widest + 1),
            upper: Vec::with_capacity(widest + 1),
            x_only: Bounds::default(),
        }
    }

    fn add(&mut self, nx: f64, ny: f64, r: f64) {
        if ny > 0.0 {
            self.upper.push([nx, ny, r]);
        } else if ny < 0.0 {
            self.lower.push([nx, ny, r]);
        } else {
            self.x_only.tighten(nx, r);
        }
    }

    /// Interval k's rows relaxed by `eps`, `0 ≤ x ≤ b̄_k` and `y ∈ next` (SPEC §2 rows).
    fn load(&mut self, cons: &Constraints, k: usize, eps: f64, next: Interval) {
        self.lower.clear();
        self.upper.clear();
        self.x_only = Bounds::default();
        let half_inv = 0.5 / cons.ds[k];
        let (lo_eps, hi_eps) = (1.0 - eps, 1.0 + eps);
        let loosen = |c: f64| if c > 0.0 { c * lo_eps } else { c * hi_eps };
        for row in cons.interval_rows(k) {
            let (p, q) = row_in_xy(row, half_inv);
            let (rp, rq, mp, mq) = (loosen(p), loosen(q), loosen(-p), loosen(-q));
            if row.hi.is_finite() {
                self.add(rp, rq, row.hi + eps * row.hi.abs());
            }
            if row.lo.is_finite() {
                self.add(mp, mq, -row.lo + eps * row.lo.abs());
            }
        }
        self.x_only.tighten(-1.0, 0.0);
        if cons.b_max[k].is_finite() {
            self.x_only.tighten(1.0, cons.b_max[k] * hi_eps);
        }
        self.lower.push([0.0, -1.0, -next.lo]);
        if next.hi.is_finite() {
            self.upper.push([0.0, 1.0, next.hi]);
        }
    }

    /// Range of `x` over the polygon (Fourier–Motzkin elimination of `y`).
    fn project_x(&self) -> Interval {
        let mut out = self.x_only;
        for l in &self.lower {
            for u in &self.upper {
                out.tighten(l[0] * u[1] - u[0] * l[1], l[2] * u[1] - u[2] * l[1]);
            }
        }
        out.interval()
    }

    /// Range of `y` at fixed `x` and the left slope of `x ↦ max y` there.
    fn step(&self, x: f64) -> (Interval, f64) {
        let mut out = Bounds::default();
        for p in self.lower.iter().chain(&self.upper) {
            out.tighten(p[1], p[2] - p[0] * x);
        }
        let range = out.interval();
        let tol = 1e-12 * (1.0 + range.hi.abs());
        let mut slope = f64::NEG_INFINITY;
        for p in &self.upper {
            if ((p[2] - p[0] * x) - range.hi * p[1]).abs() <= tol * p[1] {
                slope = slope.max(-p[0] / p[1]);
            }
        }
        (range, slope)
    }

    /// Largest `y` over the polygon with `x ∈ [x_lo, x_hi]` (elimination of `x`).
    fn max_y(&self, x_lo: f64, x_hi: f64) -> f64 {
        let mut all: Vec<HalfPlane> = Vec::with_capacity(self.lower.len() + self.upper.len() + 2);
        let origin = Origin::SpeedBox;
        for p in self.lower.iter().chain(&self.upper) {
            all.push(HalfPlane {
                nx: p[1],
                ny: p[0],
                r: p[2],
                origin,
            });
        }
        all.push(HalfPlane {
            nx: 0.0,
            ny: 1.0,
            r: x_hi,
            origin,
        });
        all.push(HalfPlane {
            nx: 0.0,
            ny: -1.0,
            r: -x_lo,
            origin,
        });
        project_x(&all).hi
    }
}

/// The controllable sets `K_0 … K_N`, or where the backward pass found an empty one.
pub fn controllable_sets(cons: &Constraints) -> Result<Vec<Interval>> {
    let n = cons.intervals();
    let mut sets = vec![Interval { lo: 0.0, hi: 0.0 }; n + 1];
    sets[n] = Interval {
        lo: cons.b_end,
        hi: cons.b_end,
    };
    let mut split = Split::new(cons);
    for k in (0..n).rev() {
        split.load(cons, k, EPS_BACKWARD, sets[k + 1]);
        let set = split.project_x();
        if set.is_empty() {
            return Err(Error::Infeasible(diagnose::empty_set(cons, k, sets[k + 1])));
        }
        if !set.hi.is_finite() {
            return Err(unbounded_speed(cons, k));
        }
        sets[k] = Interval {
            lo: set.lo.max(0.0),
            hi: set.hi,
        };
    }
    check_start(cons, &sets)?;
    Ok(sets)
}

/// The greedy forward pass: the profile and the upper bounds `ū_k` on any feasible `b_k`.
fn forward(cons: &Constraints, sets: &[Interval]) -> Result<(Vec<f64>, Vec<f64>)> {
    let n = cons.intervals();
    let mut b = vec![0.0; n + 1];
    let mut bound = vec![0.0; n + 1];
    b[0] = cons.b_start.clamp(sets[0].lo, sets[0].hi);
    bound[0] = b[0];
    let mut split = Split::new(cons);
    for k in 0..n {
        split.load(cons, k, EPS_FORWARD, sets[k + 1]);
        let (range, slope) = split.step(b[k]);
        b[k + 1] = greedy_step(cons, k, b[k], range, sets[k + 1])?;
        bound[k + 1] = if bound[k] == b[k] && (slope >= 0.0 || b[k] <= sets[k].lo) {
            b[k + 1]
        } else {
            bound_step(&split, sets[k], bound[k], b[k + 1])
        };
    }
    b[n] = cons.b_end;
    bound[n] = cons.b_end;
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
        return Err(Error::SolverFailed {
            solver: "reachability".into(),
            status: format!(
                "forward pass: no admissible speed at s = {} from b = {x} (step range [{}, {}]); please report this problem",
                cons.s[k + 1], range.lo, range.hi
            ),
            iterations: 0,
        });
    }
    Ok(range.hi.min(next.hi).max(next.lo))
}

/// `ū_{k+1}`: the largest `y` over `x ∈ [lo_k, ū_k]`, cheap where the step map is monotone.
fn bound_step(split: &Split, set: Interval, bound: f64, greedy: f64) -> f64 {
    let (range, slope) = split.step(bound);
    if bound <= set.lo || slope >= 0.0 {
        return range.hi.max(greedy);
    }
    split.max_y(set.lo, bound).max(greedy)
}

/// The speed is unbounded on interval k: the path does not move there.
fn unbounded_speed(cons: &Constraints, k: usize) -> Error {
    Error::invalid(
        "path",
        format!(
            "no limit bounds the speed between s = {:.6} and s = {:.6}: the path does not move there (every joint's q' and q'' vanish); remove the standstill from the path",
            cons.s[k],
            cons.s[k + 1]
        ),
    )
}

/// The start speed must lie in `K_0`.
fn check_start(cons: &Constraints, sets: &[Interval]) -> Result<()> {
    let k0 = sets[0];
    let slack = 1e-9 * (1.0 + k0.hi);
    if cons.b_start > k0.hi + slack || cons.b_start < k0.lo - slack {
        return Err(Error::Infeasible(diagnose::start_speed(cons, sets)));
    }
    Ok(())
}

/// Solves the time-optimal problem by reachability (see the module doc).
pub fn solve(cons: &Constraints) -> Result<(Profile, SolverReport)> {
    let started = Instant::now();
    let sets = controllable_sets(cons)?;
    let (b, bound) = forward(cons, &sets)?;
    check_traversable(cons, &b)?;
    let profile = Profile::from_b(cons.s.clone(), b);
    let duration = profile.duration()?;
    let lower = Profile::from_b(cons.s.clone(), bound).duration()?;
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
        SolverReport {
            solver: "reachability",
            status,
            iterations: 0,
            certificate: Some(certificate),
            solve_time,
        },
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
            s: cons.s[k],
            joint: None,
            limit: LimitKind::Torque,
            detail: format!(
                "only zero speed is feasible on [{:.6}, {:.6}], so it is never traversed; relax the limits there",
                cons.s[k],
                cons.s[k + 1]
            ),
        })),
    }
}

/// Largest violation of a row or bound, relative to the row's bound (`0` when feasible).
pub fn max_violation(cons: &Constraints, profile: &Profile) -> f64 {
    let mut worst = 0.0f64;
    for k in 0..cons.intervals() {
        let b_mid = 0.5 * (profile.b[k] + profile.b[k + 1]);
        for row in cons.interval_rows(k) {
            let v = row.alpha * profile.a[k] + row.beta * b_mid;
            let scale = 1.0 + row.lo.abs().max(row.hi.abs());
            worst = worst.max((v - row.hi) / scale).max((row.lo - v) / scale);
        }
    }
    for (b, max) in profile.b.iter().zip(&cons.b_max) {
        if max.is_finite() {
            worst = worst.max((b - max) / (1.0 + max));
        }
    }
    worst
}
