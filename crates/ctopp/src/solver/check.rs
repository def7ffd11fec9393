//! Checking a solver's answer against its own rows, caps and certificate before it is called
//! optimal: a profile that breaks a row beyond round-off (an interior-point method on a badly
//! scaled or very large problem can stop "solved" with rows violated many times over) is an
//! error naming the interval, joint and limit, and what to change.
//!
//! Tolerances are relative to each row's own scale, `max(|lo|, |hi|, |α a| + |β b̂|)` over its
//! finite bounds: the size of the numbers that round-off acts on. That keeps the check
//! meaningful for limits of 1e-3 and of 1e12 alike.

use crate::discrete::constraints::{ConeRow, Constraints, LimitSet, Row};
use crate::discrete::problem::DiscreteProblem;
use crate::discrete::samples::PathSamples;
use crate::error::{CheckFailure, LimitKind, SolverKind};
use crate::solver::interface::{SolveStatus, SolverReport};
use crate::solver::profile::Profile;

/// Default relative tolerance of a row. Reachability relaxes each row by 2e-10 of its terms
/// in `(b_k, b_{k+1})`, which grow like `N`: at 2.5·10⁶ points that is 1e-6 of the limit.
pub const ROW_TOLERANCE: f64 = 1e-5;

/// Largest certified relative gap of a result called optimal.
pub const OPTIMAL_GAP: f64 = 1e-5;

/// Largest certified relative gap of a conic solver's result called near-optimal: beyond it the
/// duration may be far from the optimum (Clarabel stopping "almost solved" at a gap of 0.14 gave
/// a motion 2.4× too short against its limits' optimum), so the answer is refused.
pub const NEAR_OPTIMAL_GAP: f64 = 1e-3;

/// How well a profile keeps its rows: the largest relative excess found (≤ 0: all inside).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RowCheck {
    /// Largest `(value − bound)/scale` over rows and caps.
    pub max_relative_excess: f64,
    /// The tolerance the check used.
    pub tolerance: f64,
}

/// The whole check of a solver's result: its own rows, cones and caps ([`check_rows`]), the
/// problem's limits recomputed from the samples by every constraint of the set
/// ([`check_limits`], which also catches a row the build left out), and the certificate
/// ([`check_certificate`]).
pub fn check_solution(
    problem: &DiscreteProblem,
    profile: &Profile,
    report: &SolverReport,
    tolerance: f64,
) -> Result<RowCheck, CheckFailure> {
    let cons = problem.constraints();
    let rows = check_rows(cons, profile, tolerance)?;
    // Rows built without a reference leave out the `√b` terms: such a problem's answer is only
    // the SCP's starting reference, and its true limits are checked on the linearized ones.
    let limits = check_limits(
        problem.samples(),
        &problem
            .limits()
            .filtered(|c| problem.is_linearized() || !c.needs_reference()),
        cons,
        profile,
        tolerance,
    )?;
    check_certificate(cons, report)?;
    Ok(RowCheck {
        max_relative_excess: rows.max_relative_excess.max(limits.max_relative_excess),
        tolerance,
    })
}

/// Checks every constraint of `set` at every interval from the rows and cones it gives on the
/// samples (before the builder drops any), relative to each row's scale. `cons` only supplies
/// the advice.
pub fn check_limits(
    samples: &PathSamples,
    set: &LimitSet,
    cons: &Constraints,
    profile: &Profile,
    tolerance: f64,
) -> Result<RowCheck, CheckFailure> {
    let mut worst = f64::NEG_INFINITY;
    let (mut rows, mut cones) = (Vec::new(), Vec::new());
    for k in 0..samples.intervals() {
        let (a, b_hat) = (profile.a()[k], profile.b_mid(k));
        for c in set.iter() {
            rows.clear();
            cones.clear();
            let reference = c.needs_reference().then(|| profile.b());
            if c.rows(samples, k, reference, &mut rows).is_err()
                || c.cones(samples, k, &mut cones).is_err()
            {
                continue;
            }
            for row in &rows {
                let (excess, value, bound) = row_excess(row, a, b_hat);
                worst = worst.max(excess);
                if !within(excess, tolerance) {
                    return Err(CheckFailure {
                        s: samples.s_mid[k],
                        interval: k,
                        joint: Some(row.component),
                        limit: row.kind,
                        what: format!(
                            "the solver's answer does not hold up: at s = {:.6} {}'s {} is {:.6e} against its limit {:.6e}, outside by {:.2e} of the limit's scale (tolerance {tolerance:.0e})",
                            samples.s_mid[k],
                            c.component_name(row.component),
                            row.kind,
                            value + row.offset,
                            bound + row.offset,
                            excess.max(0.0)
                        ),
                        advice: advice(cons),
                    });
                }
            }
            for cone in &cones {
                let excess = cone_excess(cone, a, b_hat);
                worst = worst.max(excess);
                if !within(excess, tolerance) {
                    return Err(cone_failure(cons, cone, k, excess, tolerance));
                }
            }
        }
    }
    Ok(RowCheck {
        max_relative_excess: worst,
        tolerance,
    })
}

/// `(‖p a + r b̂‖ − limit)/scale` with the scale the larger of the limit and the terms.
fn cone_excess(cone: &ConeRow, a: f64, b_hat: f64) -> f64 {
    let norm = cone.norm(a, b_hat);
    let terms: f64 = cone
        .p
        .iter()
        .zip(&cone.r)
        .map(|(p, r)| (p * a).abs() + (r * b_hat).abs())
        .fold(0.0, f64::max);
    if !norm.is_finite() {
        return f64::INFINITY;
    }
    (norm - cone.limit) / cone.limit.abs().max(terms).max(f64::MIN_POSITIVE)
}

fn cone_failure(
    cons: &Constraints,
    cone: &ConeRow,
    k: usize,
    excess: f64,
    tolerance: f64,
) -> CheckFailure {
    CheckFailure {
        s: cons.s()[k],
        interval: k,
        joint: None,
        limit: cone.kind,
        what: format!(
            "the solver's answer does not hold up: on [{:.6}, {:.6}] the {} norm exceeds its limit {:.6e} by {excess:.2e} of its scale (tolerance {tolerance:.0e})",
            cons.s()[k],
            cons.s()[k + 1],
            cone.kind,
            cone.limit
        ),
        advice: advice(cons),
    }
}

/// Checks every row and cap of `cons` on `profile` to `tolerance` (relative to each row's
/// scale), and that `a` agrees with `b`.
pub fn check_rows(
    cons: &Constraints,
    profile: &Profile,
    tolerance: f64,
) -> Result<RowCheck, CheckFailure> {
    let mut worst = f64::NEG_INFINITY;
    let advice = || advice(cons);
    let (b, s) = (profile.b(), cons.s());
    for k in 0..cons.intervals() {
        let (a, b_hat) = (profile.a()[k], profile.b_mid(k));
        let slope = (b[k + 1] - b[k]) / (2.0 * cons.ds()[k]);
        let slope_scale = slope.abs().max(a.abs()).max(f64::MIN_POSITIVE);
        if !within((a - slope).abs(), tolerance * slope_scale) {
            return Err(CheckFailure {
                s: s[k],
                interval: k,
                joint: None,
                limit: LimitKind::Boundary,
                what: format!(
                    "the solver's answer does not hold up: on [{:.6}, {:.6}] the acceleration s̈ = {a:e} disagrees with the speeds (which give {slope:e})",
                    s[k],
                    s[k + 1]
                ),
                advice: advice(),
            });
        }
        for row in cons.interval_rows(k) {
            let (excess, value, bound) = row_excess(row, a, b_hat);
            worst = worst.max(excess);
            if !within(excess, tolerance) {
                return Err(CheckFailure {
                    s: s[k],
                    interval: k,
                    joint: Some(row.component),
                    limit: row.kind,
                    what: format!(
                        "the solver's answer does not hold up: on [{:.6}, {:.6}] the {} row of joint {} is {value:.6e} against its bound {bound:.6e}, outside by {:.2e} of the row's scale (tolerance {tolerance:.0e})",
                        s[k],
                        s[k + 1],
                        row.kind,
                        row.component + 1,
                        excess.max(0.0)
                    ),
                    advice: advice(),
                });
            }
        }
        for cone in cons.interval_cones(k) {
            let excess = cone_excess(cone, a, b_hat);
            worst = worst.max(excess);
            if !within(excess, tolerance) {
                return Err(cone_failure(cons, cone, k, excess, tolerance));
            }
        }
    }
    for (k, (&b, &cap)) in b.iter().zip(cons.b_max()).enumerate() {
        let excess = if cap.is_finite() {
            (b - cap) / cap.max(b).max(f64::MIN_POSITIVE)
        } else {
            f64::NEG_INFINITY
        };
        worst = worst.max(excess);
        if !(b.is_finite() && b >= 0.0 && excess <= tolerance) {
            let source = cons.b_max_source(k);
            return Err(CheckFailure {
                s: s[k],
                interval: k,
                joint: source.map(|c| c.component),
                limit: source.map_or(LimitKind::Velocity, |c| c.kind),
                what: format!(
                    "the solver's answer does not hold up: at s = {:.6} the squared speed b = {b:.6e} is outside [0, {cap:.6e}] (the speed limits' cap)",
                    s[k]
                ),
                advice: advice(),
            });
        }
    }
    Ok(RowCheck {
        max_relative_excess: worst,
        tolerance,
    })
}

/// Largest relative change of `q'` or `q''` inside one interval (midpoint against the mean of
/// its ends) that the grid is taken to resolve; beyond it the rows at the midpoints say
/// nothing reliable about the motion in between.
pub const RESOLUTION: f64 = 0.25;

/// Checks that the grid resolves the path's derivatives: on every interval, `q'` and `q''` at
/// the midpoint must agree with the mean of their values at the ends to [`RESOLUTION`] of
/// their size there. Near a singular configuration `q''` grows like `1/w³` (manipulability
/// `w`) and changes by orders of magnitude within one interval: the solution would hold the
/// limits at the midpoints while the trajectory exceeds them thousands of times over.
pub fn check_resolution(samples: &PathSamples) -> Result<(), CheckFailure> {
    check_resolution_at(samples, &[])
}

/// [`check_resolution`] on a grid with points on the path's `breakpoints` (sorted): where an
/// interval ends on one, its `q''` is not compared, as `q''` may jump there (a Hermite knot,
/// a seam) and the grid point's one-sided value belongs to the next interval.
pub fn check_resolution_at(samples: &PathSamples, breakpoints: &[f64]) -> Result<(), CheckFailure> {
    let n = samples.dof;
    let on_break = |s: f64| breakpoints.binary_search_by(|b| b.total_cmp(&s)).is_ok();
    let max_abs = |values: &[f64]| values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // q' and q'' share their unit (q per unit s): below 1e-9 of the larger, q'' is round-off
    // (a straight segment's q'' is noise of 1e-14, not a feature)
    let floor_d = 1e-9 * max_abs(samples.dq.as_slice());
    let floor_dd = floor_d.max(1e-9 * max_abs(samples.ddq.as_slice()));
    for k in 0..samples.intervals() {
        let jumps = on_break(samples.s[k]) || on_break(samples.s[k + 1]);
        for i in 0..n {
            for (name, ends, mid, floor) in [
                ("q'", &samples.dq, &samples.mid_dq, floor_d),
                ("q''", &samples.ddq, &samples.mid_ddq, floor_dd),
            ] {
                if jumps && name == "q''" {
                    continue;
                }
                let (x0, x1, xm) = (ends.at(k)[i], ends.at(k + 1)[i], mid.at(k)[i]);
                let size = x0.abs().max(x1.abs()).max(xm.abs()).max(floor);
                let change = (xm - 0.5 * (x0 + x1)).abs() / size.max(f64::MIN_POSITIVE);
                if !within(change, RESOLUTION) {
                    return Err(CheckFailure {
                        s: samples.s[k],
                        interval: k,
                        joint: Some(i),
                        limit: LimitKind::Torque,
                        what: format!(
                            "on [{:.6}, {:.6}] joint {}'s {name} is {x0:.3e} and {x1:.3e} at the ends but {xm:.3e} at the midpoint: the path changes faster than the grid of {} points resolves, so limits kept at the midpoints would not hold in between",
                            samples.s[k],
                            samples.s[k + 1],
                            i + 1,
                            samples.s.len()
                        ),
                        advice: "near a singular configuration (an arm stretched out or folded) the joint motion grows without bound: move the path away from it; otherwise use more grid points".into(),
                    });
                }
            }
        }
    }
    Ok(())
}

/// `x ≤ tolerance`, false for NaN (a NaN never passes a check).
fn within(x: f64, tolerance: f64) -> bool {
    x <= tolerance
}

/// `(excess, value, bound)` of a row at `(a, b̂)`: the excess over the nearer broken bound
/// relative to the row's scale (negative inside).
fn row_excess(row: &Row, a: f64, b_hat: f64) -> (f64, f64, f64) {
    let (ta, tb) = (row.alpha * a, row.beta * b_hat);
    let value = ta + tb;
    let mut scale = ta.abs() + tb.abs();
    for bound in [row.lo, row.hi] {
        if bound.is_finite() {
            scale = scale.max(bound.abs());
        }
    }
    let scale = scale.max(f64::MIN_POSITIVE);
    let over = (value - row.hi) / scale;
    let under = (row.lo - value) / scale;
    if !value.is_finite() {
        (f64::INFINITY, value, row.hi)
    } else if over >= under {
        (over, value, row.hi)
    } else {
        (under, value, row.lo)
    }
}

/// Checks the certificate against the status: finite numbers, and a gap within
/// [`OPTIMAL_GAP`] for a result reported optimal.
pub fn check_certificate(cons: &Constraints, report: &SolverReport) -> Result<(), CheckFailure> {
    let Some(c) = report.certificate else {
        return Ok(());
    };
    let numbers = [
        c.primal_objective,
        c.dual_objective,
        c.relative_gap,
        c.primal_residual,
        c.dual_residual,
    ];
    let broken = if !numbers.iter().all(|v| v.is_finite()) {
        Some(format!("its certificate is not finite ({numbers:?})"))
    } else if report.status == SolveStatus::Optimal && c.relative_gap > OPTIMAL_GAP {
        Some(format!(
            "it is reported optimal with a certified relative gap of {:.2e}, above {OPTIMAL_GAP:.0e}",
            c.relative_gap
        ))
    } else if report.status == SolveStatus::AlmostOptimal
        && report.solver != SolverKind::Reachability
        && c.relative_gap > NEAR_OPTIMAL_GAP
    {
        Some(format!(
            "it stopped near-optimal with a certified relative gap of {:.2e}, above {NEAR_OPTIMAL_GAP:.0e}: its objective may be far from the optimum",
            c.relative_gap
        ))
    } else {
        None
    };
    match broken {
        None => Ok(()),
        Some(what) => Err(CheckFailure {
            s: 0.0,
            interval: 0,
            joint: None,
            limit: LimitKind::Boundary,
            what: format!(
                "the solver's answer does not hold up: the {} solver's result: {what}",
                report.solver
            ),
            advice: advice(cons),
        }),
    }
}

/// What to change when a solver's answer fails the check or the solver stops without a
/// certificate (numerical trouble, the iteration limit): the likely cause first.
pub fn advice(cons: &Constraints) -> String {
    let points = cons.s().len();
    let spread = scale_spread(cons);
    let mut causes = Vec::new();
    if spread > 1e8 {
        causes.push(format!(
            "the rows' numbers span {spread:.1e} (limits far from the loads and motions they bound, e.g. torque limits of 1e12 on an arm whose gravity loads are a few N·m): give the limits in the robot's real range"
        ));
    }
    if points > 100_001 {
        causes.push(format!(
            "with {points} grid points the intervals are so short that round-off in s̈ = Δb/(2Δs) (and the interior-point solve) reaches the limits' scale: use fewer points (1001–10001 are plenty for most paths)"
        ));
    }
    if causes.is_empty() {
        causes.push("the problem is numerically delicate here: rescale the limits, change the number of grid points, or try the other solver (reachability for time-only objectives)".into());
    }
    causes.join("; ")
}

/// Ratio of the largest to the smallest non-zero magnitude among the rows' bounds and
/// coefficients (how badly the problem is scaled).
pub fn scale_spread(cons: &Constraints) -> f64 {
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    let mut see = |v: f64| {
        let v = v.abs();
        if v.is_finite() && v > 0.0 {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    };
    for r in cons.rows() {
        see(r.lo);
        see(r.hi);
        see(r.alpha.abs().max(r.beta.abs()));
    }
    if hi > 0.0 {
        hi / lo
    } else {
        1.0
    }
}
