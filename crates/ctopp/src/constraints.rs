//! Constraint rows: every limit becomes linear rows in `(a_k, b̂_k)` per interval, with
//! `b̂_k = (b_k + b_{k+1})/2`, plus upper bounds `b_k ≤ b̄_k` at grid points (SPEC §2).

use crate::error::{Error, InfeasibleAt, LimitKind, Result};
use crate::problem::{Boundary, Limits};
use crate::samples::PathSamples;

/// Coefficients below this size (relative to the row's scale) are treated as zero.
const ZERO_COEFF: f64 = 1e-12;

/// One row `lo ≤ alpha·a_k + beta·b̂_k ≤ hi` of interval k.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    pub alpha: f64,
    pub beta: f64,
    pub lo: f64,
    pub hi: f64,
    pub kind: LimitKind,
    pub joint: usize,
}

/// All constraints of the discretized problem.
#[derive(Debug, Clone)]
pub struct Constraints {
    /// Grid points `s_k`.
    pub s: Vec<f64>,
    /// Interval widths `Δs_k`.
    pub ds: Vec<f64>,
    /// Rows of all intervals; interval k owns `rows[row_start[k]..row_start[k + 1]]`.
    pub rows: Vec<Row>,
    pub row_start: Vec<usize>,
    /// Upper bound `b̄_k` on `b_k` (∞ where none), and the joint whose velocity limit sets it.
    pub b_max: Vec<f64>,
    pub b_max_joint: Vec<Option<usize>>,
    /// `b_0 = ṡ₀²` and `b_N = ṡ_T²`.
    pub b_start: f64,
    pub b_end: f64,
}

impl Constraints {
    /// Turns limits and boundary speeds into rows on the samples' grid.
    pub fn build(samples: &PathSamples, limits: &Limits, boundary: &Boundary) -> Result<Self> {
        let n = samples.dof;
        let intervals = samples.intervals();
        let per_interval = n * (1 + limits.acceleration.is_some() as usize);
        let mut rows = Vec::with_capacity(intervals * per_interval);
        let mut row_start = Vec::with_capacity(intervals + 1);
        for k in 0..intervals {
            row_start.push(rows.len());
            let (m, c, g) = (
                samples.at(&samples.m, k),
                samples.at(&samples.c, k),
                samples.at(&samples.g, k),
            );
            for i in 0..n {
                let row = Row {
                    alpha: m[i],
                    beta: c[i],
                    lo: limits.torque_min[i] - g[i],
                    hi: limits.torque_max[i] - g[i],
                    kind: LimitKind::Torque,
                    joint: i,
                };
                push_row(&mut rows, row, samples.s_mid[k], g[i], limits)?;
            }
            if let Some(acc) = &limits.acceleration {
                let (dq, ddq) = (
                    samples.at(&samples.mid_dq, k),
                    samples.at(&samples.mid_ddq, k),
                );
                for i in 0..n {
                    let row = Row {
                        alpha: dq[i],
                        beta: ddq[i],
                        lo: -acc[i],
                        hi: acc[i],
                        kind: LimitKind::Acceleration,
                        joint: i,
                    };
                    push_row(&mut rows, row, samples.s_mid[k], 0.0, limits)?;
                }
            }
        }
        row_start.push(rows.len());
        let (b_max, b_max_joint) = velocity_bounds(samples, limits);
        let out = Constraints {
            s: samples.s.clone(),
            ds: samples.ds(),
            rows,
            row_start,
            b_max,
            b_max_joint,
            b_start: boundary.start_speed * boundary.start_speed,
            b_end: boundary.end_speed * boundary.end_speed,
        };
        out.check_boundary_speeds()?;
        Ok(out)
    }

    /// Number of intervals N.
    pub fn intervals(&self) -> usize {
        self.ds.len()
    }

    /// Rows of interval k.
    pub fn interval_rows(&self, k: usize) -> &[Row] {
        &self.rows[self.row_start[k]..self.row_start[k + 1]]
    }

    /// The maximum-velocity curve: per interval, the largest `b̂` for which some `a` satisfies
    /// every row (∞ where the rows never bind), found by bisection on the feasible `a`-interval.
    pub fn max_speed_curve(&self) -> Vec<f64> {
        (0..self.intervals())
            .map(|k| max_feasible_b(self.interval_rows(k)))
            .collect()
    }

    fn check_boundary_speeds(&self) -> Result<()> {
        let last = self.b_max.len() - 1;
        for (k, b, name) in [(0, self.b_start, "start"), (last, self.b_end, "end")] {
            if b > self.b_max[k] * (1.0 + 1e-12) {
                return Err(Error::Infeasible(InfeasibleAt {
                    s: self.s[k],
                    joint: self.b_max_joint[k],
                    limit: LimitKind::Velocity,
                    detail: format!(
                        "the {name} speed ṡ = {:.6} exceeds the largest speed the velocity limits allow there, ṡ = {:.6}; lower boundary.{name}_speed to at most that",
                        b.sqrt(),
                        self.b_max[k].sqrt()
                    ),
                }));
            }
        }
        Ok(())
    }
}

/// The `a`-interval allowed by `rows` at `b̂ = b`, or `None` when empty.
fn a_interval(rows: &[Row], b: f64) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for r in rows {
        let (l, h) = (r.lo - r.beta * b, r.hi - r.beta * b);
        if r.alpha.abs() <= ZERO_COEFF {
            if l > 0.0 || h < 0.0 {
                return None;
            }
        } else if r.alpha > 0.0 {
            lo = lo.max(l / r.alpha);
            hi = hi.min(h / r.alpha);
        } else {
            lo = lo.max(h / r.alpha);
            hi = hi.min(l / r.alpha);
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// Largest `b ≥ 0` with a non-empty `a`-interval (the feasible set in `b` is an interval
/// containing 0 when any motion is possible, so bisection applies).
fn max_feasible_b(rows: &[Row]) -> f64 {
    if a_interval(rows, 0.0).is_none() {
        return 0.0;
    }
    let mut hi = 1.0;
    while a_interval(rows, hi).is_some() {
        hi *= 4.0;
        if hi > 1e12 {
            return f64::INFINITY;
        }
    }
    let mut lo = 0.0;
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if a_interval(rows, mid).is_some() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// Adds a row unless it does not depend on `(a, b)`; such a row must hold as it stands
/// (e.g. a torque limit against the gravity load where the joint does not move).
fn push_row(rows: &mut Vec<Row>, row: Row, s: f64, load: f64, limits: &Limits) -> Result<()> {
    let scale = 1.0 + row.lo.abs().max(row.hi.abs());
    if row.alpha.abs() > ZERO_COEFF * scale || row.beta.abs() > ZERO_COEFF * scale {
        rows.push(row);
        return Ok(());
    }
    if row.lo <= 0.0 && 0.0 <= row.hi {
        return Ok(());
    }
    let i = row.joint;
    Err(Error::Infeasible(InfeasibleAt {
        s,
        joint: Some(i),
        limit: row.kind,
        detail: format!(
            "the static load {load:.6} (gravity/friction) lies outside the torque range [{}, {}] whatever the speed; widen joint {}'s torque limit to include {load:.6}",
            limits.torque_min[i],
            limits.torque_max[i],
            i + 1
        ),
    }))
}

/// `b̄_k = minᵢ vᵢ² / q'ᵢ(s_k)²` (SPEC §1), ∞ without velocity limits.
fn velocity_bounds(samples: &PathSamples, limits: &Limits) -> (Vec<f64>, Vec<Option<usize>>) {
    let points = samples.s.len();
    let mut b_max = vec![f64::INFINITY; points];
    let mut joint = vec![None; points];
    if let Some(v) = &limits.velocity {
        for k in 0..points {
            for (i, dq) in samples.at(&samples.dq, k).iter().enumerate() {
                let bound = v[i] * v[i] / (dq * dq);
                if bound < b_max[k] {
                    b_max[k] = bound;
                    joint[k] = Some(i);
                }
            }
        }
    }
    (b_max, joint)
}
