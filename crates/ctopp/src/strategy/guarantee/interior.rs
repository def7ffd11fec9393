//! Limits between the checked points (formulation §5.1): every interval's exact values at its
//! ends and midpoint and, where `b` is small against its change (near a stop), at three points
//! equally spaced in time, and a bound on what hides between them from their differences.

use super::checks::{midpoint_state, observe};
#[allow(unused_imports)]
use super::*;
use crate::model::path::JointPath;
use crate::model::robot::Robot;

/// Checked points per interval: both ends and three interior points, equally spaced in time
/// (`δ = Δt/4`). In time every value is smooth inside an interval (`s(t)` quadratic, `ṡ(t)`
/// linear), even where `b` starts from 0 and `√b` is not smooth in `s`.
const POINTS: usize = 5;

/// An interval is regular when `b` changes by at most `1/REGULAR` of its smaller end value on
/// it: then `√b` is smooth at the interval's scale and its values are checked in `s`, at the
/// ends and the midpoint (formulation §5.1).
const REGULAR: f64 = 10.0;

/// The ends of an irregular interval are sampled this fraction of its time inside it.
const INSIDE: f64 = 1e-6;

/// An interval whose ends and midpoint, with their curvature, keep every limit below
/// `1 −` this is not sampled further (formulation §5.1).
const SCREEN_MARGIN: f64 = 0.05;

/// Scratch for the exact state at one point inside an interval.
struct Probe {
    q: Vec<f64>,
    dq: Vec<f64>,
    ddq: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    tau: Vec<f64>,
}

impl Probe {
    fn new(dof: usize) -> Self {
        let zeros = || vec![0.0; dof];
        Probe {
            q: zeros(),
            dq: zeros(),
            ddq: zeros(),
            qd: zeros(),
            qdd: zeros(),
            tau: zeros(),
        }
    }

    /// The exact state at path state `(s, ṡ, s̈)`, as the trajectory's samples have it
    /// (inverse dynamics with the full model).
    fn state(
        &mut self,
        robot: &dyn Robot,
        path: &dyn JointPath,
        (s, sd, sdd): (f64, f64, f64),
    ) -> Result<State<'_>> {
        path.eval(s, &mut self.q, &mut self.dq, &mut self.ddq)?;
        for i in 0..self.q.len() {
            self.qd[i] = self.dq[i] * sd;
            self.qdd[i] = self.dq[i] * sdd + self.ddq[i] * sd * sd;
        }
        robot.inverse_dynamics(&self.q, &self.qd, &self.qdd, &mut self.tau);
        Ok(State {
            s,
            b: sd * sd,
            sd,
            sdd,
            q: &self.q,
            qd: &self.qd,
            qdd: &self.qdd,
            tau: &self.tau,
        })
    }
}

/// The largest ratio on an interval from its values at [`POINTS`] equally spaced points
/// (formulation §5.1): on each piece between neighbouring points, the larger end ratio plus
/// `max(0, −Δ²r)/8` for the most negative second difference centred at its ends (a function
/// whose second derivative is at least `−M` exceeds the chord between two points `δ` apart by
/// at most `M δ²/8`, and `Δ²r ≈ r'' δ²` there), plus `max |Δ³r|/4` for the error of that estimate (the
/// next order, `O(r''' δ³)`). Where the limited value changes side inside, `r` has a kink at its
/// minimum (convex), which adds nothing there: only the second differences count.
/// Returns the bound and the index of the largest checked ratio.
pub(super) fn interval_bound(ratios: &[f64; POINTS], sides: &[f64; POINTS]) -> (f64, usize) {
    let (mut top, mut at) = (ratios[0], 0);
    for (p, &r) in ratios.iter().enumerate() {
        if r > top {
            (top, at) = (r, p);
        }
    }
    if !top.is_finite() || top <= 0.0 {
        return (top, at);
    }
    let d: [f64; POINTS - 2] =
        std::array::from_fn(|p| ratios[p] - 2.0 * ratios[p + 1] + ratios[p + 2]);
    // per piece [x_p, x_{p+1}], the curvature of the second differences centred at its ends
    // (those that exist: `d[j − 1]` is centred at point j)
    let mut bound = top;
    for p in 0..POINTS - 1 {
        let curvature = [p, p + 1]
            .iter()
            .filter(|&&j| (1..POINTS - 1).contains(&j))
            .map(|&j| d[j - 1])
            .fold(f64::INFINITY, f64::min);
        let bulge = (-curvature).max(0.0) / 8.0;
        bound = bound.max(ratios[p].max(ratios[p + 1]) + bulge);
    }
    let one_side = sides.iter().all(|x| *x >= 0.0) || sides.iter().all(|x| *x <= 0.0);
    let third = if one_side {
        d.windows(2).fold(0.0f64, |m, w| m.max((w[1] - w[0]).abs())) / 4.0
    } else {
        0.0
    };
    (bound + third, at)
}

/// Which side of its range a value is on: its sign (or against the centre of a range that
/// does not contain 0), where the ratio's kink lies.
fn side(value: f64, (lo, hi): (f64, f64)) -> f64 {
    if lo < 0.0 && hi > 0.0 {
        value
    } else {
        value - 0.5 * (lo + hi)
    }
}

/// Per constraint and component, the values at the [`POINTS`] points of one interval.
struct IntervalValues {
    values: Vec<Vec<[f64; POINTS]>>,
    scratch: Vec<Vec<f64>>,
}

impl IntervalValues {
    fn new(set: &LimitSet) -> Self {
        IntervalValues {
            values: set
                .iter()
                .map(|c| vec![[0.0; POINTS]; c.components()])
                .collect(),
            scratch: set.iter().map(|c| vec![0.0; c.components()]).collect(),
        }
    }

    /// Records the values of every constraint of `set` at `state` as point `p`.
    fn record(&mut self, set: &LimitSet, p: usize, state: &State<'_>) {
        for ((c, out), buf) in set.iter().zip(&mut self.values).zip(&mut self.scratch) {
            c.values(state, buf);
            for (o, v) in out.iter_mut().zip(buf.iter()) {
                o[p] = *v;
            }
        }
    }
}

impl<'a> Run<'a> {
    /// Bounds every limit on every interval of `sol`: a regular one ([`REGULAR`]) from its ends
    /// and midpoint ([`three_point_bound`]), an irregular one from its ends and three interior
    /// points equally spaced in time ([`interval_bound`]) unless it is clearly within
    /// ([`screened`]). An interval whose bound exceeds the split trigger is split (merged into
    /// `found.splits`); the bounds count as checked values.
    pub(super) fn check_interiors(&self, sol: &Solution, found: &mut Findings) -> Result<()> {
        let set = self.base.limits();
        let problem = self.base.problem();
        let (robot, path) = (problem.robot.as_ref(), problem.path.as_ref());
        let p = sol.profile();
        let dt = p.interval_times()?;
        let mut motion = Motion::new(self.samples.dof);
        let mut probe = Probe::new(self.samples.dof);
        let mut values = IntervalValues::new(set);
        let mut bounds: Vec<Vec<f64>> = set.iter().map(|c| vec![0.0; c.components()]).collect();
        let trigger = SPLIT_AT * self.guarantee.tolerance;
        let mut splits = Vec::new();
        for (k, &span) in dt.iter().enumerate() {
            let a = p.a()[k];
            let mut where_ = [0.0; POINTS];
            for (point, end) in [(0, k), (POINTS - 1, k + 1)] {
                let b = p.b()[end];
                self.coefficients
                    .motion(&self.samples, (end, end > k), a, b, &mut motion);
                values.record(set, point, &motion.state(&self.samples, end, a, b));
                where_[point] = p.s()[end];
            }
            let mid = midpoint_state(&self.samples, k, a, p.b_mid(k), &mut motion);
            values.record(set, 2, &mid);
            let (b0, b1) = (p.b()[k], p.b()[k + 1]);
            let regular = REGULAR * (b1 - b0).abs() <= b0.min(b1);
            if regular || screened(set, &values.values) {
                // the three points in s: bounded between them if b is regular, else clearly
                // within at them
                let at = [p.s()[k], self.samples.s_mid[k], p.s()[k + 1]];
                let mut worst = (f64::NEG_INFINITY, at[1]);
                let all = set.iter().zip(&values.values).zip(&mut bounds);
                for (source, ((c, vals), out)) in all.enumerate() {
                    for (i, (v, o)) in vals.iter().zip(out.iter_mut()).enumerate() {
                        let r = [v[0], v[2], v[4]].map(|x| c.ratio(x, i));
                        let (bound, j) = three_point_bound(&r, regular);
                        *o = bound;
                        let value = [v[0], v[2], v[4]][j];
                        note_excess(found, (k, source, i), (value, r[j], bound), c.bounds(i));
                        if bound > worst.0 {
                            worst = (bound, at[j]);
                        }
                    }
                }
                conclude((k, worst), set, &bounds, found, (&mut splits, trigger));
                continue;
            }
            let (v0, s0) = (p.b()[k].max(0.0).sqrt(), p.s()[k]);
            for (point, at) in where_.iter_mut().enumerate() {
                // the ends just inside: a value may jump at a grid point where the motion
                // starts (Coulomb friction once q̇ ≠ 0); the ends themselves are checked exactly
                let u = (point as f64 / (POINTS - 1) as f64).clamp(INSIDE, 1.0 - INSIDE);
                let t = span * u;
                let x = (s0 + v0 * t + 0.5 * a * t * t).clamp(s0, p.s()[k + 1]);
                let state = probe.state(robot, path, (x, (v0 + a * t).max(0.0), a))?;
                values.record(set, point, &state);
                *at = x;
            }
            let mut worst = (f64::NEG_INFINITY, where_[2]);
            for ((c, vals), out) in set.iter().zip(&values.values).zip(&mut bounds) {
                for (i, (v, o)) in vals.iter().zip(out.iter_mut()).enumerate() {
                    let range = c.bounds(i);
                    let ratios = v.map(|x| c.ratio(x, i));
                    let (bound, at) = interval_bound(&ratios, &v.map(|x| side(x, range)));
                    *o = bound;
                    if bound > worst.0 {
                        worst = (bound, where_[at]);
                    }
                }
            }
            conclude((k, worst), set, &bounds, found, (&mut splits, trigger));
        }
        merge_splits(&mut found.splits, splits);
        Ok(())
    }
}

/// Records, for the tightening ([`super::tighten::record_bound_backoff`]), the value a regular
/// interval's bound beyond its limit stands for (irregular intervals' bounds carry the
/// third-difference term, an estimate too coarse to tighten rows by; their states count
/// through the samples and grid sides): the checked `value` (of ratio `ratio`) scaled out from the
/// range's centre (0 for a range about 0) to the ratio `bound`.
fn note_excess(
    found: &mut Findings,
    (k, source, component): (usize, usize, usize),
    (value, ratio, bound): (f64, f64, f64),
    (lo, hi): (f64, f64),
) {
    if bound <= 1.0 || ratio.is_nan() || ratio <= 0.0 || !bound.is_finite() {
        return;
    }
    let centre = if lo < 0.0 && hi > 0.0 {
        0.0
    } else {
        0.5 * (lo + hi)
    };
    let stands_for = centre + (value - centre) * bound / ratio;
    found.interior.push(InteriorExcess {
        k,
        source,
        component,
        value: stands_for,
        ratio: bound,
    });
}

/// Records interval k's `bounds` (its largest at `worst.1`) as checked values, and the
/// interval as one to split if its worst bound exceeds the trigger.
fn conclude(
    (k, worst): (usize, (f64, f64)),
    set: &LimitSet,
    bounds: &[Vec<f64>],
    found: &mut Findings,
    (splits, trigger): (&mut Vec<(usize, f64)>, f64),
) {
    let target = (&mut found.ratios, &mut found.worst);
    observe(target, set, worst.1, bounds, |_, _, _| {});
    if worst.0 - 1.0 > trigger {
        splits.push((k, worst.0 - 1.0));
    }
}

/// The largest of the ratios at an interval's ends and midpoint (`r`, `δ = Δs/2`), plus, if
/// `between`, the bulge `max(0, −Δ²r)/8` a smooth function can have between them (as in
/// [`interval_bound`]); and the index of the largest ratio.
fn three_point_bound(r: &[f64; 3], between: bool) -> (f64, usize) {
    let (mut top, mut at) = (r[0], 0);
    for (j, &x) in r.iter().enumerate() {
        if x > top {
            (top, at) = (x, j);
        }
    }
    if !between || !top.is_finite() {
        return (top, at);
    }
    (top + (-(r[0] - 2.0 * r[1] + r[2])).max(0.0) / 8.0, at)
}

/// Whether an interval needs no interior points: at its ends and midpoint (points 0, 2, 4 of
/// `values`) every ratio plus its curvature `|Δ²r|` there stays below `1 −` [`SCREEN_MARGIN`]
/// (with `δ = Δs/2`, a smooth bulge between is below `|Δ²r|/8`; the margin covers the rest).
fn screened(set: &LimitSet, values: &[Vec<[f64; POINTS]>]) -> bool {
    set.iter().zip(values).all(|(c, vals)| {
        vals.iter().enumerate().all(|(i, v)| {
            let r = [v[0], v[2], v[4]].map(|x| c.ratio(x, i));
            let top = r.iter().fold(0.0f64, |m, x| m.max(*x));
            top + (r[0] - 2.0 * r[1] + r[2]).abs() <= 1.0 - SCREEN_MARGIN
        })
    })
}

/// Adds `more` to the sorted `splits`, keeping per interval the largest excess.
pub(super) fn merge_splits(splits: &mut Vec<(usize, f64)>, more: Vec<(usize, f64)>) {
    splits.extend(more);
    splits.sort_by_key(|s| s.0);
    splits.dedup_by(|later, kept| {
        if later.0 == kept.0 {
            kept.1 = kept.1.max(later.1);
            true
        } else {
            false
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `f` at the five checked points of `[0, 1]`, and its true maximum there (dense).
    fn sampled(f: impl Fn(f64) -> f64) -> ([f64; POINTS], f64) {
        let r = std::array::from_fn(|p| f(p as f64 / 4.0));
        let top = (0..=10_000)
            .map(|j| f(j as f64 / 1e4))
            .fold(f64::MIN, f64::max);
        (r, top)
    }

    #[test]
    fn the_bound_covers_smooth_bulges_between_the_points() {
        // concave and shifted bumps, cubics, a sine over one period: the bound is above the
        // dense maximum, and close to it when the curvature is small
        let cases: Vec<Box<dyn Fn(f64) -> f64>> = vec![
            Box::new(|x| 1.0 - 0.3 * (x - 0.4).powi(2)),
            Box::new(|x| 0.9 + 0.2 * x - 0.5 * (x - 0.13).powi(2)),
            Box::new(|x| 0.5 + 0.4 * x * x * x - 0.6 * x * x),
            Box::new(|x| 0.8 + 0.15 * (6.0 * x).sin()),
            Box::new(|x| 0.7 + 0.25 * (x * 0.9).sqrt()),
        ];
        for (n, f) in cases.iter().enumerate() {
            let (r, top) = sampled(f);
            let (bound, _) = interval_bound(&r, &r);
            assert!(bound >= top - 1e-12, "case {n}: bound {bound} below {top}");
            let checked = r.iter().fold(f64::MIN, |m, x| m.max(*x));
            assert!(
                bound - top < 0.2 * (1.0 + top - checked),
                "case {n}: {bound} vs {top}"
            );
        }
        // a straight line needs nothing added, a convex curve neither
        let (r, _) = sampled(|x| 0.5 + 0.4 * x);
        assert!((interval_bound(&r, &r).0 - 0.9).abs() < 1e-12);
        let (r, _) = sampled(|x| 0.5 + 0.4 * x * x);
        assert!((interval_bound(&r, &r).0 - 0.9).abs() < 1e-12);
    }

    #[test]
    fn the_bound_falls_with_the_width_like_its_square() {
        // the same concave function on intervals 1/2, 1/4, … as wide around its peak: the
        // added bound falls by 4 per halving (the Δ³ term by 8)
        let f = |x: f64| 1.0 - 2.0 * (x - 0.3).powi(2) + 0.5 * (x - 0.3).powi(3);
        let mut last = f64::INFINITY;
        for level in 1..6 {
            let w = 0.5f64.powi(level);
            let r: [f64; POINTS] = std::array::from_fn(|p| f(0.3 - 0.37 * w + w * p as f64 / 4.0));
            let checked = r.iter().fold(f64::MIN, |m, x| m.max(*x));
            let added = interval_bound(&r, &r).0 - checked;
            assert!(
                added > 0.0 && added < last / 3.5,
                "level {level}: {added} after {last}"
            );
            last = added;
        }
    }

    #[test]
    fn three_points_bound_a_parabola_between_them() {
        // r = 1 − c (x − x₀)² on [0, 1] peaks between the points; the bound is exact for a
        // parabola whose peak is midway between two of them, and above the peak elsewhere
        for (c, x0) in [(0.2, 0.25), (0.05, 0.4), (0.3, 0.9), (0.1, 0.5)] {
            let f = |x: f64| 1.0 - c * (x - x0) * (x - x0);
            let r = [f(0.0), f(0.5), f(1.0)];
            let (bound, _) = three_point_bound(&r, true);
            assert!(bound >= 1.0 - 1e-12, "{c} {x0}: {bound}");
            assert!(bound <= 1.0 + c / 16.0 + 1e-12, "{c} {x0}: {bound}");
            assert_eq!(
                three_point_bound(&r, false).0,
                r.iter().fold(f64::MIN, |m, x| m.max(*x))
            );
        }
    }

    #[test]
    fn a_sign_change_is_a_kink_at_the_minimum() {
        // |v| for v crossing zero: the V adds nothing (the maximum is at an end)
        let v = [-0.4, -0.1, 0.2, 0.5, 0.8];
        let r = v.map(f64::abs);
        assert_eq!(interval_bound(&r, &v).0, 0.8);
        let mut splits = vec![(1, 0.1), (4, 0.3)];
        merge_splits(&mut splits, vec![(4, 0.2), (2, 0.5), (1, 0.4)]);
        assert_eq!(splits, vec![(1, 0.4), (2, 0.5), (4, 0.3)]);
    }
}
