//! Limits as constraints of the discretized problem (formulation §2).
//!
//! Every kind of limit is one [`Constraint`] implementation (one file in this folder) and one
//! line in the list of [`LimitSet::of_problem`]. Its [`Form`] says what it gives, from the
//! [`PathSamples`]:
//! - linear rows `lo ≤ α a_k + β b̂_k ≤ hi` per interval, with `b̂_k = (b_k + b_{k+1})/2`
//!   ([`LinearForm`]), or rows with `√b` terms re-linearized about a reference profile
//!   ([`SqrtForm`]);
//! - caps `b_k ≤ b̄_k` at grid points ([`CapForm`]);
//! - second-order-cone rows `‖P a_k + R b̂_k‖₂ ≤ L` ([`ConeForm`]), which only the SOCP
//!   solvers accept;
//!
//! and every kind gives the limited value and its bounds at any sampled state
//! ([`Constraint::values`], [`Constraint::bounds`]), from which the ratios of every report and
//! the guaranteed mode's back-off follow ([`Tightening`], derived from the form).
//!
//! [`Constraints`] holds the rows of all kinds, built by one loop over a [`LimitSet`]; the
//! guaranteed mode changes them only through [`Constraints::tightened`] with a [`Backoff`].

mod acceleration;
mod constraint;
mod joint_range;
mod power;
mod set;
pub mod sqrt_rows;
mod tool_acceleration;
mod tool_speed;
mod torque;
mod torque_speed;
mod velocity;
mod viscous_torque;

pub use acceleration::JointAcceleration;
pub use constraint::{CapForm, ConeForm, Constraint, Form, LinearForm, SqrtForm};
pub use power::Power;
pub use set::LimitSet;
pub use tool_acceleration::ToolAcceleration;
pub use tool_speed::{ToolRate, ToolSpeed};
pub use torque::JointTorque;
pub use torque_speed::TorqueSpeed;
pub use velocity::JointVelocity;
pub use viscous_torque::ViscousTorque;

use crate::discrete::samples::PathSamples;
use crate::error::{Error, InfeasibleAt, LimitKind, Result};
use crate::model::boundary::Boundary;

/// Coefficients below this size (relative to the row's scale) are treated as zero.
const ZERO_COEFF: f64 = 1e-12;

/// One row `lo ≤ alpha·a_k + beta·b̂_k ≤ hi` of interval k. The limited value itself is
/// `alpha·a_k + beta·b̂_k + offset` (e.g. the torque, `offset` being the gravity/friction load),
/// so the limit's own bounds are `lo + offset` and `hi + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Coefficient of `a_k = s̈`.
    pub alpha: f64,
    /// Coefficient of `b̂_k`.
    pub beta: f64,
    /// Lower bound (may be −∞).
    pub lo: f64,
    /// Upper bound (may be +∞).
    pub hi: f64,
    /// The speed-independent part of the limited value.
    pub offset: f64,
    /// The kind of limit the row comes from.
    pub kind: LimitKind,
    /// Which component of its constraint (the joint, for joint limits).
    pub component: usize,
    /// Index of its constraint in the [`LimitSet`] (set by [`Constraints::build`]).
    pub source: usize,
}

impl Row {
    /// A row of `kind` and `component`; `source` is filled in by [`Constraints::build`].
    pub fn new(
        kind: LimitKind,
        component: usize,
        [alpha, beta]: [f64; 2],
        [lo, hi]: [f64; 2],
    ) -> Self {
        Row {
            alpha,
            beta,
            lo,
            hi,
            offset: 0.0,
            kind,
            component,
            source: 0,
        }
    }

    /// The same row with the speed-independent part of its value set to `offset`.
    pub fn with_offset(self, offset: f64) -> Self {
        Row { offset, ..self }
    }

    /// The row's `alpha·a + beta·b̂` (without the offset).
    pub fn value(&self, a: f64, b_mid: f64) -> f64 {
        self.alpha * a + self.beta * b_mid
    }
}

/// One second-order-cone row `‖p·a_k + r·b̂_k‖₂ ≤ limit` of interval k (e.g. a tool
/// acceleration limit). Reachability cannot take these; the SOCP solvers can.
#[derive(Debug, Clone, PartialEq)]
pub struct ConeRow {
    /// Coefficients of `a_k`, one per component of the vector.
    pub p: Vec<f64>,
    /// Coefficients of `b̂_k`.
    pub r: Vec<f64>,
    /// The bound on the norm.
    pub limit: f64,
    /// The kind of limit.
    pub kind: LimitKind,
    /// Which component of its constraint's values is this norm.
    pub component: usize,
    /// Index of its constraint in the [`LimitSet`] (set by [`Constraints::build`]).
    pub source: usize,
}

impl ConeRow {
    /// `‖p·a + r·b̂‖₂`.
    pub fn norm(&self, a: f64, b_mid: f64) -> f64 {
        self.p
            .iter()
            .zip(&self.r)
            .map(|(p, r)| (p * a + r * b_mid).powi(2))
            .sum::<f64>()
            .sqrt()
    }
}

/// The state of the motion at one sampled instant, as the limits see it.
#[derive(Debug, Clone, Copy)]
pub struct State<'a> {
    /// Path parameter.
    pub s: f64,
    /// `b = ṡ²` (given as well as `ṡ`, so that grid-point checks use the solver's `b` exactly).
    pub b: f64,
    /// Path speed `ṡ`.
    pub sd: f64,
    /// Path acceleration `s̈`.
    pub sdd: f64,
    /// Joint positions, velocities, accelerations and torques.
    pub q: &'a [f64],
    /// `q̇`.
    pub qd: &'a [f64],
    /// `q̈`.
    pub qdd: &'a [f64],
    /// `τ` from the exact model (inverse dynamics, friction included).
    pub tau: &'a [f64],
}

/// How the guaranteed mode tightens a kind whose sampled value exceeds its bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Tightening {
    /// Move the bounds of the interval's linear rows inwards by the excess over the row's value
    /// at the midpoint (torque, acceleration).
    Rows,
    /// The value is proportional to `ṡ` (joint and tool speeds): cap `b` at both ends of the
    /// interval so the value at the checked point comes back to its bound.
    SpeedCap,
    /// Lower the cone's norm bound by the excess over its midpoint norm.
    Cone,
}

/// Interval k's rows of a kind with `√b` terms: its [`SqrtForm::sqrt_sides`] at the
/// midpoint, linearized about `reference`, for the components `keep` accepts.
pub(crate) fn midpoint_sqrt_rows<C: SqrtForm + ?Sized>(
    constraint: &C,
    samples: &PathSamples,
    k: usize,
    reference: Option<&[f64]>,
    keep: impl Fn(usize) -> bool,
    out: &mut Vec<Row>,
) {
    let mut sides = Vec::with_capacity(2 * constraint.components());
    constraint.sqrt_sides(
        &crate::discrete::constraints::sqrt_rows::PointModel::midpoint(samples, k),
        0.0,
        &mut sides,
    );
    for (i, side) in sides {
        if keep(i) {
            side.push_rows(constraint.kind(), i, k, reference, out);
        }
    }
}

/// How much of the range `[lo, hi]` the value uses (1 = on a bound, above 1 = outside):
/// `v/hi` above zero and `v/lo` below when the range contains zero (so `|v|/limit` for
/// symmetric limits), otherwise the distance from the range's centre relative to its half-width.
pub fn range_ratio(value: f64, lo: f64, hi: f64) -> f64 {
    if lo < 0.0 && hi > 0.0 {
        if value >= 0.0 {
            value / hi
        } else {
            value / lo
        }
    } else {
        (value - 0.5 * (lo + hi)).abs() / (0.5 * (hi - lo))
    }
}

/// All constraints of the discretized problem: rows per interval, caps per grid point.
#[derive(Debug, Clone)]
pub struct Constraints {
    s: Vec<f64>,
    ds: Vec<f64>,
    rows: Vec<Row>,
    row_start: Vec<usize>,
    cones: Vec<ConeRow>,
    cone_start: Vec<usize>,
    b_max: Vec<f64>,
    b_max_source: Vec<Option<CapSource>>,
    b_start: f64,
    b_end: f64,
}

/// Which limit sets a cap `b̄_k`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CapSource {
    /// The kind of limit.
    pub kind: LimitKind,
    /// Its component (the joint, for joint limits).
    pub component: usize,
}

impl Constraints {
    /// Builds every constraint of `set` on the samples' grid. `reference` is `b` at the grid
    /// points of a profile to linearize about (see [`SqrtForm::rows`]), `None` at first.
    pub fn build(
        samples: &PathSamples,
        set: &LimitSet,
        boundary: &Boundary,
        reference: Option<&[f64]>,
    ) -> Result<Self> {
        let intervals = samples.intervals();
        let mut rows = Vec::new();
        let mut row_start = Vec::with_capacity(intervals + 1);
        let (mut cones, mut cone_start) = (Vec::new(), Vec::with_capacity(intervals + 1));
        let with_cones: Vec<bool> = set.iter().map(|c| c.has_cones()).collect();
        for c in set.iter() {
            c.check_samples(samples)?;
        }
        for k in 0..intervals {
            row_start.push(rows.len());
            cone_start.push(cones.len());
            for (source, c) in set.iter().enumerate() {
                let before = rows.len();
                c.rows(samples, k, reference, &mut rows)?;
                keep_speed_dependent(&mut rows, before, source, c.as_ref(), samples.s_mid[k])?;
                if with_cones[source] {
                    let before = cones.len();
                    c.cones(samples, k, &mut cones)?;
                    cones[before..].iter_mut().for_each(|r| r.source = source);
                }
            }
            if k == 0 {
                // every interval has about as many rows as the first: allocate once
                rows.reserve(rows.len() * intervals);
            }
        }
        row_start.push(rows.len());
        cone_start.push(cones.len());
        let (b_max, b_max_source) = speed_caps(samples, set);
        let out = Constraints {
            s: samples.s.clone(),
            ds: samples.ds(),
            rows,
            row_start,
            cones,
            cone_start,
            b_max,
            b_max_source,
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

    /// Grid points `s_k`.
    pub fn s(&self) -> &[f64] {
        &self.s
    }

    /// Interval widths `Δs_k`.
    pub fn ds(&self) -> &[f64] {
        &self.ds
    }

    /// The rows of all intervals, interval after interval.
    pub fn rows(&self) -> &[Row] {
        &self.rows
    }

    /// Rows of interval k.
    pub fn interval_rows(&self, k: usize) -> &[Row] {
        &self.rows[self.row_start[k]..self.row_start[k + 1]]
    }

    /// Indices into [`Constraints::rows`] of interval k's rows.
    pub fn interval_row_range(&self, k: usize) -> std::ops::Range<usize> {
        self.row_start[k]..self.row_start[k + 1]
    }

    /// Cone rows of interval k.
    pub fn interval_cones(&self, k: usize) -> &[ConeRow] {
        &self.cones[self.cone_start[k]..self.cone_start[k + 1]]
    }

    /// Indices of interval k's cone rows.
    pub fn interval_cone_range(&self, k: usize) -> std::ops::Range<usize> {
        self.cone_start[k]..self.cone_start[k + 1]
    }

    /// Whether any interval has cone rows.
    pub fn has_cones(&self) -> bool {
        !self.cones.is_empty()
    }

    /// The caps `b̄_k` at every grid point (∞ where none).
    pub fn b_max(&self) -> &[f64] {
        &self.b_max
    }

    /// Which limit sets `b̄_k` (none where it is infinite).
    pub fn b_max_source(&self, k: usize) -> Option<CapSource> {
        self.b_max_source[k]
    }

    /// `b_0 = ṡ₀²`.
    pub fn b_start(&self) -> f64 {
        self.b_start
    }

    /// `b_N = ṡ_T²`.
    pub fn b_end(&self) -> f64 {
        self.b_end
    }

    /// The maximum-velocity curve: per interval, the largest `b̂` for which some `a` satisfies
    /// every row (∞ where the rows never bind), found by bisection on the feasible `a`-interval.
    pub fn max_speed_curve(&self) -> Vec<f64> {
        (0..self.intervals())
            .map(|k| max_feasible_b(self.interval_rows(k)))
            .collect()
    }

    /// These rows with `extra` rows added to their intervals (`(interval, row)` pairs in any
    /// order; each row's `source` must be set): the refinement's exact end-point rows.
    pub fn with_rows(&self, extra: &[(usize, Row)]) -> Constraints {
        if extra.is_empty() {
            return self.clone();
        }
        let mut sorted: Vec<&(usize, Row)> = extra.iter().collect();
        sorted.sort_by_key(|(k, _)| *k);
        let mut next = sorted.into_iter().peekable();
        let mut out = Constraints {
            rows: Vec::with_capacity(self.rows.len() + extra.len()),
            row_start: self.row_start.clone(),
            ..self.without_rows()
        };
        for k in 0..self.intervals() {
            out.row_start[k] = out.rows.len();
            out.rows.extend_from_slice(self.interval_rows(k));
            while let Some((_, row)) = next.next_if(|(kk, _)| *kk == k) {
                out.rows.push(*row);
            }
        }
        out.row_start[self.intervals()] = out.rows.len();
        out
    }

    /// A copy of everything but the rows (empty, and `row_start` too).
    fn without_rows(&self) -> Constraints {
        Constraints {
            s: self.s.clone(),
            ds: self.ds.clone(),
            rows: Vec::new(),
            row_start: Vec::new(),
            cones: self.cones.clone(),
            cone_start: self.cone_start.clone(),
            b_max: self.b_max.clone(),
            b_max_source: self.b_max_source.clone(),
            b_start: self.b_start,
            b_end: self.b_end,
        }
    }

    /// These rows with `backoff` taken off (plus half the tolerance of the limit's size, to
    /// land inside): the guaranteed mode's only way to change rows.
    pub fn tightened(&self, backoff: &Backoff, set: &LimitSet, tolerance: f64) -> Constraints {
        let mut out = self.clone();
        for (r, dev) in out.rows.iter_mut().zip(&backoff.rows) {
            let (lo, hi) = set.get(r.source).bounds(r.component);
            let margin = 0.5 * tolerance * hi.abs().max(lo.abs());
            if dev.0 > 0.0 {
                r.hi -= dev.0 + margin;
            }
            if dev.1 > 0.0 {
                r.lo += dev.1 + margin;
            }
            if r.lo > r.hi {
                let centre = 0.5 * (r.lo + r.hi);
                (r.lo, r.hi) = (centre, centre);
            }
        }
        for (c, dev) in out.cones.iter_mut().zip(&backoff.cones) {
            if *dev > 0.0 {
                c.limit = (c.limit - dev - 0.5 * tolerance * c.limit).max(0.0);
            }
        }
        for (k, cap) in backoff.b_cap.iter().enumerate() {
            out.b_max[k] = out.b_max[k].min(cap * (1.0 - 0.5 * tolerance));
        }
        out
    }

    /// A copy with the rows of `kind` and `component` widened by `factor` about their centre,
    /// and every speed cap by `caps` (a what-if of the infeasibility diagnosis: "would this
    /// limit, raised alone, make the problem feasible?").
    pub fn widened(&self, rows: Option<(LimitKind, usize)>, factor: f64, caps: f64) -> Constraints {
        let mut out = self.clone();
        for r in &mut out.rows {
            if rows == Some((r.kind, r.component)) {
                let grow = 0.5 * (factor - 1.0) * (r.hi - r.lo);
                if grow.is_finite() {
                    r.lo -= grow;
                    r.hi += grow;
                }
            }
        }
        for b in &mut out.b_max {
            *b *= caps;
        }
        out
    }

    fn check_boundary_speeds(&self) -> Result<()> {
        let last = self.b_max.len() - 1;
        for (k, b, name) in [(0, self.b_start, "start"), (last, self.b_end, "end")] {
            if b > self.b_max[k] * (1.0 + 1e-12) {
                let source = self.b_max_source[k];
                return Err(Error::Infeasible(InfeasibleAt {
                    start_speed: None,
                    s: self.s[k],
                    joint: source.map(|c| c.component),
                    limit: source.map_or(LimitKind::Velocity, |c| c.kind),
                    detail: format!(
                        "the {name} speed ṡ = {:.6} exceeds the largest speed the limits allow there, ṡ = {:.6}; lower the {name} speed to at most that",
                        b.sqrt(),
                        self.b_max[k].sqrt()
                    ),
                }));
            }
        }
        Ok(())
    }
}

/// What the guaranteed mode takes off the rows, kept as maxima so tightening never loosens.
#[derive(Debug, Clone)]
pub struct Backoff {
    /// Per row: excess of a checked value above the row's upper bound and below its lower bound,
    /// each measured from the row's value at the interval's midpoint.
    rows: Vec<(f64, f64)>,
    /// Per cone row: excess of a checked norm over the midpoint norm.
    cones: Vec<f64>,
    /// Per grid point: a cap on `b`.
    b_cap: Vec<f64>,
}

impl Backoff {
    /// No back-off for the rows of `cons`.
    pub fn new(cons: &Constraints) -> Self {
        Backoff {
            rows: vec![(0.0, 0.0); cons.rows.len()],
            cones: vec![0.0; cons.cones.len()],
            b_cap: vec![f64::INFINITY; cons.s.len()],
        }
    }

    /// Row `index` must come down by at least `above` at its upper and `below` at its lower bound.
    pub fn raise_row(&mut self, index: usize, above: f64, below: f64) {
        let d = &mut self.rows[index];
        d.0 = d.0.max(above);
        d.1 = d.1.max(below);
    }

    /// Cone row `index` must come down by at least `excess`.
    pub fn raise_cone(&mut self, index: usize, excess: f64) {
        self.cones[index] = self.cones[index].max(excess);
    }

    /// `b_k` must stay at most `cap`.
    pub fn cap_speed(&mut self, k: usize, cap: f64) {
        self.b_cap[k] = self.b_cap[k].min(cap);
    }
}

/// `a`-interval allowed by `rows` at `b̂ = b`, or `None` when empty.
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

/// Tags the rows `rows[before..]` with their `source` and drops those that do not depend on
/// `(a, b)`; such a row must hold as it stands (e.g. a torque limit against the gravity load
/// where the joint does not move), or the problem is infeasible at `s`.
fn keep_speed_dependent(
    rows: &mut Vec<Row>,
    before: usize,
    source: usize,
    c: &dyn Constraint,
    s: f64,
) -> Result<()> {
    let mut keep = before;
    for j in before..rows.len() {
        let mut row = rows[j];
        row.source = source;
        // one-sided rows (the linearized sides of √b limits) have an infinite bound
        let finite = |x: f64| if x.is_finite() { x.abs() } else { 0.0 };
        let scale = 1.0 + finite(row.lo).max(finite(row.hi));
        if row.alpha.abs() > ZERO_COEFF * scale || row.beta.abs() > ZERO_COEFF * scale {
            rows[keep] = row;
            keep += 1;
        } else if row.lo > 0.0 || 0.0 > row.hi {
            let (lo, hi) = c.bounds(row.component);
            let (load, name) = (row.offset, c.component_name(row.component));
            return Err(Error::Infeasible(InfeasibleAt {
                start_speed: None,
                s,
                joint: Some(row.component),
                limit: row.kind,
                detail: format!(
                    "the speed-independent load {load:.6} (gravity/friction) lies outside the {} range [{lo}, {hi}] whatever the speed; widen {name}'s {} limit to include {load:.6}",
                    row.kind, row.kind
                ),
            }));
        }
    }
    rows.truncate(keep);
    Ok(())
}

/// `b̄_k`: the smallest cap of any constraint at each grid point (∞ where none), and its source.
fn speed_caps(samples: &PathSamples, set: &LimitSet) -> (Vec<f64>, Vec<Option<CapSource>>) {
    let points = samples.s.len();
    let mut b_max = vec![f64::INFINITY; points];
    let mut source = vec![None; points];
    for c in set.iter() {
        for k in 0..points {
            if let Some((cap, component)) = c.speed_cap(samples, k) {
                if cap < b_max[k] {
                    b_max[k] = cap;
                    source[k] = Some(CapSource {
                        kind: c.kind(),
                        component,
                    });
                }
            }
        }
    }
    (b_max, source)
}
