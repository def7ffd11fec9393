//! The working set of the third-order programs, shared by Clarabel's (`solver::third_order`) and
//! the banded interior point's (`solver::third_order_ipm`) so that both solve the same program: about the reference, a second-order row or cap with more
//! than 20 % of its range left and a third-order row below 80 % of its limit are left out; the
//! answer is checked against the true rows (`√b |L|`, not its convex row) at every checked
//! point, and the broken ones go back in with the same row at six points on either side. The
//! screened rows are checked exactly, not conservatively, so the working set also gives a lower
//! objective than taking every row; the last of [`MAX_PASSES`] takes every row.

use std::collections::HashSet;

use crate::discrete::third_order::CheckedPoints;
use crate::solver::profile::Profile;

/// Fraction of a range or limit below which a row is screened out.
pub const SCREEN: f64 = 0.8;
/// Solves of one program at most; the last takes every row.
pub const MAX_PASSES: usize = 12;
/// A broken row goes back in at this many checked points on either side too.
const NEIGHBOURS: usize = 6;
/// Relative slack of the check of an answer's rows (the solver's accuracy).
const CHECK_SLACK: f64 = 1e-7;

/// A row of a checked point: its index among the point's second-order rows, [`CAP`], or
/// [`RATE`] plus its index among the point's third-order forms.
pub type RowId = (usize, usize);
/// The [`RowId`] of a checked point's speed cap.
pub const CAP: usize = usize::MAX;
/// The [`RowId`] offset of a checked point's jerk and torque-rate rows.
pub const RATE: usize = 1 << 32;

/// The largest finite `|bound|` of a row.
pub fn range_norm(lo: f64, hi: f64) -> f64 {
    [lo, hi]
        .iter()
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Whether a row's value `v` at the reference is within [`SCREEN`] of its range of a bound.
pub fn near_bound(v: f64, lo: f64, hi: f64) -> bool {
    let norm = range_norm(lo, hi);
    (hi.is_finite() && v > hi - (1.0 - SCREEN) * norm)
        || (lo.is_finite() && v < lo + (1.0 - SCREEN) * norm)
}

/// The rows `profile` breaks at the checked points outside the end arcs.
fn broken_rows(points: &CheckedPoints, profile: &Profile) -> Vec<RowId> {
    let mut out = Vec::new();
    for (index, p) in points.points.iter().enumerate() {
        if profile.is_arc(p.interval) {
            continue;
        }
        let st = profile.point_state(p.interval, p.sigma);
        for (i, row) in p.rows.iter().enumerate() {
            let v = row.alpha * st.a + row.beta * st.b;
            let slack = CHECK_SLACK * range_norm(row.lo, row.hi);
            if v > row.hi + slack || v < row.lo - slack {
                out.push((index, i));
            }
        }
        if st.b > p.cap * (1.0 + CHECK_SLACK) {
            out.push((index, CAP));
        }
        for (j, form) in p.rates.iter().enumerate() {
            if form.value(st.da, st.a, st.b).abs() > form.limit * (1.0 + CHECK_SLACK) {
                out.push((index, RATE + j));
            }
        }
    }
    out
}

/// Puts the rows `profile` breaks, and their neighbours, into `forced`; whether any was new.
pub fn grow(forced: &mut HashSet<RowId>, points: &CheckedPoints, profile: &Profile) -> bool {
    let before = forced.len();
    let last = points.points.len() - 1;
    for (index, row) in broken_rows(points, profile) {
        let (lo, hi) = (
            index.saturating_sub(NEIGHBOURS),
            (index + NEIGHBOURS).min(last),
        );
        forced.extend((lo..=hi).map(|i| (i, row)));
    }
    forced.len() != before
}
