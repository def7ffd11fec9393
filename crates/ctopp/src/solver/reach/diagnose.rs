//! Explaining infeasibility found by the backward pass: which limit of which joint cannot be
//! met, and what it would have to be.
//!
//! The blame is tested, not guessed: each candidate limit (gravity loads first: a joint whose
//! torque range does not contain its static load somewhere) is widened alone, by the smallest
//! factor found by bisection on the whole backward pass, and the one that makes the problem
//! feasible with the smallest change is named with the value that does. Only when no single
//! limit helps does the local explanation at the first empty set stand.

use super::{feasible, project_x, swap_axes, HalfPlane, Interval, Origin, Scratch, EPS_BACKWARD};
use crate::discrete::constraints::{Constraints, Row};
use crate::error::{InfeasibleAt, LimitKind, StartSpeedBound};

/// One limit that, moved by `change` (in its own units), would make interval k feasible.
struct Culprit {
    joint: Option<usize>,
    kind: LimitKind,
    /// What to change, in words, with the value.
    advice: String,
    /// Relative size of the change, to pick the smallest.
    relative: f64,
}

/// Largest factor a limit is widened by in the search (beyond it, "raise by 10⁴×" is no advice).
const MAX_FACTOR: f64 = 1e4;
/// Relative precision of the factor found by bisection.
const FACTOR_PRECISION: f64 = 1e-3;
/// Above this many rows the global search (tens of backward passes per candidate) is skipped.
const MAX_SEARCH_ROWS: usize = 400_000;

/// `K_k` is empty although `K_{k+1} = next` is not: the limit whose widening alone makes the
/// problem feasible (static loads first), else the local explanation at interval k.
pub(super) fn explain(cons: &Constraints, k: usize, next: Interval) -> InfeasibleAt {
    if k + 1 == cons.intervals() && cons.b_end() > 0.0 {
        return end_speed(cons, k);
    }
    let local = empty_set(cons, k, next);
    if cons.rows().len() > MAX_SEARCH_ROWS {
        return local;
    }
    let overloaded = overloaded_joints(cons);
    let candidates: Vec<Candidate> = if overloaded.is_empty() {
        candidates(cons)
    } else {
        overloaded
            .iter()
            .map(|o| Candidate::Rows(LimitKind::Torque, o.joint))
            .collect()
    };
    let best = candidates
        .into_iter()
        .filter_map(|c| smallest_factor(cons, c).map(|f| (c, f)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    match best {
        Some((c, factor)) => InfeasibleAt {
            start_speed: None,
            s: overloaded
                .iter()
                .find(|o| Candidate::Rows(LimitKind::Torque, o.joint) == c)
                .map_or(local.s, |o| o.s),
            joint: c.component().or(local.joint),
            limit: c.kind(local.limit),
            detail: advice(cons, c, factor, &overloaded, &local),
        },
        None if !overloaded.is_empty() => {
            let o = &overloaded[0];
            InfeasibleAt {
                start_speed: None,
                s: o.s,
                joint: Some(o.joint),
                limit: LimitKind::Torque,
                detail: format!(
                    "{}widen the range to contain {:.6} (widening any one limit alone does not make the problem feasible; at the first empty set: {})",
                    overload_text(o),
                    o.load,
                    local.detail
                ),
            }
        }
        None => local,
    }
}

/// A limit the search may widen.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Candidate {
    /// The rows of one kind and component (a joint's torque or acceleration range), widened
    /// about their centre.
    Rows(LimitKind, usize),
    /// Every speed cap `b̄` (it keeps only the smallest of the velocity and tool-speed limits,
    /// so they scale together).
    Caps,
}

impl Candidate {
    fn component(self) -> Option<usize> {
        match self {
            Candidate::Rows(_, i) => Some(i),
            Candidate::Caps => None,
        }
    }

    fn kind(self, caps: LimitKind) -> LimitKind {
        match self {
            Candidate::Rows(kind, _) => kind,
            Candidate::Caps => caps,
        }
    }

    /// The constraints with this candidate widened by `factor` (caps by `factor²`, as they
    /// are squared speeds).
    fn widened(self, cons: &Constraints, factor: f64) -> Constraints {
        match self {
            Candidate::Rows(kind, i) => cons.widened(Some((kind, i)), factor, 1.0),
            Candidate::Caps => cons.widened(None, 1.0, factor * factor),
        }
    }
}

/// A joint whose torque range misses its static load (the row at `a = b = 0`).
#[derive(Debug, Clone, Copy)]
struct Overload {
    joint: usize,
    s: f64,
    /// The static (gravity/friction) load `g` there: the row's offset.
    load: f64,
    /// The joint's own torque range `[τ_min, τ_max]` there (the row's bounds plus `g`).
    range: [f64; 2],
}

/// Per joint, the point where its static load lies farthest outside its torque range.
fn overloaded_joints(cons: &Constraints) -> Vec<Overload> {
    let mut worst: Vec<(f64, Overload)> = Vec::new();
    for k in 0..cons.intervals() {
        for row in cons.interval_rows(k) {
            // Rows are `τ_min − g ≤ α a + β b̂ ≤ τ_max − g`: `a = b = 0` is outside iff
            // `lo > 0` or `hi < 0`. One-sided torque rows are a side of a limit with `√b`
            // terms linearized about a reference: their bound is no static load.
            let two_sided = row.lo.is_finite() && row.hi.is_finite();
            if row.kind != LimitKind::Torque || !two_sided || !(row.lo > 0.0 || row.hi < 0.0) {
                continue;
            }
            let half = 0.5 * (row.hi - row.lo);
            let o = Overload {
                joint: row.component,
                s: cons.s()[k],
                load: row.offset,
                range: [row.lo + row.offset, row.hi + row.offset],
            };
            // How far outside, in half-ranges from the range's centre (the row's `−(lo+hi)/2`).
            let miss = (0.5 * (row.hi + row.lo)).abs() / half.max(f64::MIN_POSITIVE);
            match worst.iter_mut().find(|w| w.1.joint == row.component) {
                Some(w) if w.0 >= miss => {}
                Some(w) => *w = (miss, o),
                None => worst.push((miss, o)),
            }
        }
    }
    worst.sort_by_key(|w| w.1.joint);
    worst.into_iter().map(|w| w.1).collect()
}

/// Every (kind, component) present in the rows, and the speed caps if any is finite.
fn candidates(cons: &Constraints) -> Vec<Candidate> {
    let mut out: Vec<Candidate> = Vec::new();
    for row in cons.rows() {
        let c = Candidate::Rows(row.kind, row.component);
        if !out.contains(&c) {
            out.push(c);
        }
    }
    if cons.b_max().iter().any(|b| b.is_finite()) {
        out.push(Candidate::Caps);
    }
    out
}

/// The smallest factor (to [`FACTOR_PRECISION`], rounded up) by which widening `c` alone makes
/// the problem feasible, or `None` if not even [`MAX_FACTOR`] does.
fn smallest_factor(cons: &Constraints, c: Candidate) -> Option<f64> {
    if !feasible(&c.widened(cons, MAX_FACTOR)) {
        return None;
    }
    let (mut lo, mut hi) = (1.0f64, MAX_FACTOR);
    while hi / lo > 1.0 + FACTOR_PRECISION {
        let mid = (lo * hi).sqrt();
        if feasible(&c.widened(cons, mid)) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

/// "joint i cannot hold its static load", for messages.
fn overload_text(o: &Overload) -> String {
    format!(
        "joint {}'s static (gravity/friction) load {:.6} at s = {:.6} lies outside its torque range [{:.6}, {:.6}], so it cannot even hold the arm still there; ",
        o.joint + 1,
        o.load,
        o.s,
        o.range[0],
        o.range[1]
    )
}

/// The message for candidate `c`, widened by `factor`.
fn advice(
    cons: &Constraints,
    c: Candidate,
    factor: f64,
    overloaded: &[Overload],
    local: &InfeasibleAt,
) -> String {
    let tested = "(tested: with that change alone the problem is feasible)";
    match c {
        Candidate::Rows(kind, i) => {
            let row = cons
                .rows()
                .iter()
                .find(|r| r.kind == kind && r.component == i);
            let now = row.map_or(f64::NAN, |r| 0.5 * (r.hi - r.lo));
            // The limit's own centre (the row's bounds plus its offset): nonzero for asymmetric
            // ranges, which are widened about it.
            let centre = row.map_or(0.0, |r| 0.5 * (r.hi + r.lo) + r.offset);
            let load = overloaded
                .iter()
                .filter(|_| kind == LimitKind::Torque)
                .find(|o| o.joint == i)
                .map(overload_text)
                .unwrap_or_default();
            let range = if centre.abs() > 1e-9 * now.abs() {
                format!(
                    ", the range [{:.6}, {:.6}] about its centre {centre:.6}",
                    centre - now * factor,
                    centre + now * factor
                )
            } else {
                String::new()
            };
            format!(
                "{load}joint {}'s {kind} limit (half-range {now:.6}) would have to be at least {}{range} (×{factor:.4}) {tested}",
                i + 1,
                round_up(now * factor)
            )
        }
        Candidate::Caps => format!(
            "the {} limits{} would have to be at least {factor:.4} times larger {tested}; at the first empty set: {}",
            local.limit,
            local
                .joint
                .map_or(String::new(), |j| format!(" (joint {} binds first)", j + 1)),
            local.detail
        ),
    }
}

/// `v` rounded up to 4 significant digits, so that the advised value is on the feasible side.
fn round_up(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return format!("{v}");
    }
    let digits = 3 - v.log10().floor() as i32;
    let scale = 10f64.powi(digits);
    let up = (v * scale).ceil() / scale;
    if digits > 0 {
        format!("{up:.*}", digits as usize)
    } else {
        format!("{up:.0}")
    }
}

/// `K_k` is empty although `K_{k+1} = next` is not: name the limit that binds at interval k.
pub(super) fn empty_set(cons: &Constraints, k: usize, next: Interval) -> InfeasibleAt {
    if k + 1 == cons.intervals() && cons.b_end() > 0.0 {
        return end_speed(cons, k);
    }
    let mut scratch = Scratch::new(cons);
    scratch.load(cons, k, EPS_BACKWARD);
    scratch.push_continuation(next);
    let planes = scratch.planes.clone();
    let rows = cons.interval_rows(k);
    let half_inv = 0.5 / cons.ds()[k];
    let mut culprits: Vec<Culprit> = (0..rows.len())
        .filter_map(|i| row_culprit(&planes, &rows[i], i, half_inv))
        .collect();
    culprits.extend(velocity_culprit(cons, &planes, k));
    let reason = if project_x(&without(&planes, |o| o == Origin::Continuation)).is_empty() {
        "the limits of this interval contradict each other whatever the speed".to_string()
    } else {
        format!(
            "none of the speeds at s = {:.6} from which the rest of the path can still be followed (ṡ ∈ [{:.6}, {:.6}]) can be reached",
            cons.s()[k + 1],
            next.lo.max(0.0).sqrt(),
            next.hi.max(0.0).sqrt()
        )
    };
    let best = culprits
        .into_iter()
        .min_by(|a, b| a.relative.total_cmp(&b.relative));
    match best {
        Some(c) => InfeasibleAt {
            start_speed: None,
            s: cons.s()[k],
            joint: c.joint,
            limit: c.kind,
            detail: format!(
                "on [{:.6}, {:.6}] {reason}; {}",
                cons.s()[k],
                cons.s()[k + 1],
                c.advice
            ),
        },
        None => InfeasibleAt {
            start_speed: None,
            s: cons.s()[k],
            joint: rows.first().map(|r| r.component),
            limit: rows.first().map_or(LimitKind::Torque, |r| r.kind),
            detail: format!(
                "on [{:.6}, {:.6}] {reason}; several limits conflict there, relaxing any one of them alone does not help",
                cons.s()[k],
                cons.s()[k + 1]
            ),
        },
    }
}

/// The last interval cannot end at the requested end speed.
fn end_speed(cons: &Constraints, k: usize) -> InfeasibleAt {
    InfeasibleAt {
        start_speed: None,
        s: cons.s()[k],
        joint: None,
        limit: LimitKind::Boundary,
        detail: format!(
            "the end speed ṡ_T = {:.6} cannot be reached at s = 1 within the limits of the last interval; lower the end speed (0 stops at the end)",
            cons.b_end().sqrt()
        ),
    }
}

/// The start speed lies outside `K_0 = k0`: say which bound and which row limits it.
pub(super) fn start_speed(cons: &Constraints, sets: &[Interval]) -> InfeasibleAt {
    let k0 = sets[0];
    let too_fast = cons.b_start() > k0.hi;
    let bound = if too_fast { k0.hi } else { k0.lo };
    let binding = binding_row(cons, sets[1], too_fast);
    let bound = StartSpeedBound::new(
        cons.b_start().sqrt(),
        bound.max(0.0).sqrt(),
        too_fast,
        binding.map(|row| (row.component, row.kind)),
    );
    InfeasibleAt {
        s: cons.s()[0],
        joint: binding.map(|r| r.component),
        limit: LimitKind::Boundary,
        detail: bound.detail(),
        start_speed: Some(bound),
    }
}

/// The row of interval 0 whose removal moves the bound of `K_0` the most.
fn binding_row(cons: &Constraints, next: Interval, upper: bool) -> Option<Row> {
    let mut scratch = Scratch::new(cons);
    scratch.load(cons, 0, EPS_BACKWARD);
    scratch.push_continuation(next);
    let planes = scratch.planes.clone();
    let base = project_x(&planes);
    let rows = cons.interval_rows(0);
    let moved = |i: usize| {
        let set = project_x(&without(
            &planes,
            |o| matches!(o, Origin::Row { index, .. } if index == i),
        ));
        if upper {
            set.hi - base.hi
        } else {
            base.lo - set.lo
        }
    };
    (0..rows.len())
        .map(|i| (i, moved(i)))
        .filter(|(_, m)| *m > 1e-9 * (1.0 + base.hi.abs()))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| rows[i])
}

/// The planes minus those whose origin matches `drop`.
fn without(planes: &[HalfPlane], drop: impl Fn(Origin) -> bool) -> Vec<HalfPlane> {
    planes.iter().copied().filter(|p| !drop(p.origin)).collect()
}

/// If dropping row `index` makes the interval feasible, how far its bound must move.
fn row_culprit(planes: &[HalfPlane], row: &Row, index: usize, half_inv: f64) -> Option<Culprit> {
    let rest = without(
        planes,
        |o| matches!(o, Origin::Row { index: i, .. } if i == index),
    );
    if project_x(&rest).is_empty() {
        return None;
    }
    let (p, q) = super::row_in_xy(row, half_inv);
    let reach = row_value_range(&rest, p, q)?;
    let (side, change) = if reach.lo > row.hi {
        ("upper", reach.lo - row.hi)
    } else if reach.hi < row.lo {
        ("lower", row.lo - reach.hi)
    } else {
        return None;
    };
    let scale = row.lo.abs().max(row.hi.abs()).max(f64::MIN_POSITIVE);
    let unit = row.kind.units();
    Some(Culprit {
        joint: Some(row.component),
        kind: row.kind,
        advice: format!(
            "{}'s {} limit binds: its {side} bound would have to move outwards by at least {change:.6} {unit} there",
            row.kind.component_name(row.component),
            row.kind
        ),
        relative: change / scale,
    })
}

/// If dropping `b_k ≤ b̄_k` makes the interval feasible, the velocity-limit factor needed.
fn velocity_culprit(cons: &Constraints, planes: &[HalfPlane], k: usize) -> Option<Culprit> {
    let max = cons.b_max()[k];
    if !max.is_finite() {
        return None;
    }
    let rest = without(planes, |o| o == Origin::SpeedBox);
    let reach = project_x(&rest);
    if reach.is_empty() || reach.lo <= max {
        return None;
    }
    let factor = (reach.lo / max).sqrt();
    let source = cons.b_max_source(k);
    let joint = source.map(|c| c.component);
    let kind = source.map_or(LimitKind::Velocity, |c| c.kind);
    Some(Culprit {
        joint,
        kind,
        advice: format!(
            "the {kind} limit{} binds at s = {:.6}: it would have to be at least {factor:.6} times larger",
            joint.map_or(String::new(), |j| format!(" of joint {}", j + 1)),
            cons.s()[k]
        ),
        relative: factor - 1.0,
    })
}

/// Range of the row's value `p x + q y` over the polygon (exact, by a change of variables:
/// the value replaces whichever of `x`, `y` has the larger coefficient).
fn row_value_range(planes: &[HalfPlane], p: f64, q: f64) -> Option<Interval> {
    if p == 0.0 && q == 0.0 {
        return None;
    }
    let mut mapped: Vec<HalfPlane> = planes.to_vec();
    if q.abs() >= p.abs() {
        // y = (v − p x)/q: planes in (x, v), then v is put on the projected axis.
        for h in &mut mapped {
            let ny = h.ny;
            h.nx -= ny * p / q;
            h.ny = ny / q;
        }
        swap_axes(&mut mapped);
    } else {
        // x = (v − q y)/p: planes in (v, y).
        for h in &mut mapped {
            let nx = h.nx;
            h.nx = nx / p;
            h.ny -= nx * q / p;
        }
    }
    let range = project_x(&mapped);
    (!range.is_empty()).then_some(range)
}
