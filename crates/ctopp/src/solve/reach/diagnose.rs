//! Explaining infeasibility found by the backward pass: which limit of which joint binds where,
//! and by how much it would have to move (each limit tried alone, all others kept).

use super::{project_x, swap_axes, HalfPlane, Interval, Origin, Scratch, EPS_BACKWARD};
use crate::constraints::{Constraints, Row};
use crate::error::{InfeasibleAt, LimitKind};

/// One limit that, moved by `change` (in its own units), would make interval k feasible.
struct Culprit {
    joint: Option<usize>,
    kind: LimitKind,
    /// What to change, in words, with the value.
    advice: String,
    /// Relative size of the change, to pick the smallest.
    relative: f64,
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
    let by = match binding {
        Some(row) => format!(
            " (bound by joint {}'s {} limit on the first interval)",
            row.component + 1,
            row.kind
        ),
        None => String::new(),
    };
    InfeasibleAt {
        s: cons.s()[0],
        joint: binding.map(|r| r.component),
        limit: LimitKind::Boundary,
        detail: format!(
            "the start speed ṡ₀ = {:.6} is too {}: the path can be followed only from ṡ₀ {} {:.6}{by}; set the start speed accordingly",
            cons.b_start().sqrt(),
            if too_fast { "high" } else { "low" },
            if too_fast { "≤" } else { "≥" },
            bound.max(0.0).sqrt()
        ),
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
    let unit = match row.kind {
        LimitKind::Torque => "N·m (N for prismatic joints)",
        LimitKind::Acceleration => "rad/s² (m/s² for prismatic joints)",
        _ => "",
    };
    Some(Culprit {
        joint: Some(row.component),
        kind: row.kind,
        advice: format!(
            "joint {}'s {} limit binds: its {side} bound would have to move outwards by at least {change:.6} {unit} there",
            row.component + 1,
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
