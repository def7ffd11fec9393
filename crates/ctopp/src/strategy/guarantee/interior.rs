//! Limits between the checked points (formulation §5.1): every interval's exact values at its
//! two ends, its quarter points and its midpoint, and a bound on what hides between them from
//! their second and third differences.

use super::checks::{midpoint_state, observe};
#[allow(unused_imports)]
use super::*;
use crate::model::path::JointPath;
use crate::model::robot::{PathCoefficients, Robot};
use crate::series::JointSeries;

/// Checked points per interval: both ends, the quarter points and the midpoint, equally
/// spaced in `s` (`δ = Δs/4`).
const POINTS: usize = 5;

/// The path and the model at the quarter points of every interval of one grid (rows `2k`
/// and `2k + 1`: `s_k + Δs/4` and `s_k + 3Δs/4`); they do not depend on the profile.
pub(super) struct Quarters {
    /// The grid they were evaluated on.
    grid: Vec<f64>,
    s: Vec<f64>,
    q: JointSeries,
    dq: JointSeries,
    ddq: JointSeries,
    m: JointSeries,
    c: JointSeries,
    g: JointSeries,
}

impl Quarters {
    /// Evaluates the quarter points of `grid`, copying those of `old`'s intervals that `grid`
    /// keeps (a refined grid keeps most of them).
    fn evaluate(
        grid: &[f64],
        robot: &dyn Robot,
        path: &dyn JointPath,
        old: Option<&Quarters>,
    ) -> Result<Self> {
        let n = robot.dof();
        let rows = 2 * (grid.len() - 1);
        let mut out = Quarters {
            grid: grid.to_vec(),
            s: Vec::with_capacity(rows),
            q: JointSeries::zeros(rows, n),
            dq: JointSeries::zeros(rows, n),
            ddq: JointSeries::zeros(rows, n),
            m: JointSeries::zeros(rows, n),
            c: JointSeries::zeros(rows, n),
            g: JointSeries::zeros(rows, n),
        };
        let mut j = 0;
        for k in 0..grid.len() - 1 {
            let (lo, hi) = (grid[k], grid[k + 1]);
            let kept = old.and_then(|o| {
                while j + 1 < o.grid.len() && o.grid[j + 1] <= lo {
                    j += 1;
                }
                (o.grid[j] == lo && o.grid.get(j + 1) == Some(&hi)).then_some((o, j))
            });
            for (r, x) in [
                (2 * k, 0.75 * lo + 0.25 * hi),
                (2 * k + 1, 0.25 * lo + 0.75 * hi),
            ] {
                out.s.push(x);
                match kept {
                    Some((o, j)) => out.copy_row(o, 2 * j + r - 2 * k, r),
                    None => out.evaluate_row(robot, path, r, x)?,
                }
            }
        }
        Ok(out)
    }

    fn copy_row(&mut self, from: &Quarters, src: usize, dst: usize) {
        for (to, from) in [
            (&mut self.q, &from.q),
            (&mut self.dq, &from.dq),
            (&mut self.ddq, &from.ddq),
            (&mut self.m, &from.m),
            (&mut self.c, &from.c),
            (&mut self.g, &from.g),
        ] {
            to.at_mut(dst).copy_from_slice(from.at(src));
        }
    }

    fn evaluate_row(
        &mut self,
        robot: &dyn Robot,
        path: &dyn JointPath,
        r: usize,
        s: f64,
    ) -> Result<()> {
        path.eval(s, self.q.at_mut(r), self.dq.at_mut(r), self.ddq.at_mut(r))?;
        robot.path_coefficients(
            self.q.at(r),
            self.dq.at(r),
            self.ddq.at(r),
            &mut PathCoefficients {
                m: self.m.at_mut(r),
                c: self.c.at_mut(r),
                g: self.g.at_mut(r),
            },
        );
        Ok(())
    }

    /// The exact state at quarter row `r` for the interval's `a` and the `b` there.
    fn state<'a>(
        &'a self,
        r: usize,
        (a, b): (f64, f64),
        viscous: Option<&[f64]>,
        motion: &'a mut Motion,
    ) -> State<'a> {
        let v = b.max(0.0).sqrt();
        let (dq, ddq) = (self.dq.at(r), self.ddq.at(r));
        let (m, c, g) = (self.m.at(r), self.c.at(r), self.g.at(r));
        for i in 0..dq.len() {
            motion.qd[i] = dq[i] * v;
            motion.qdd[i] = dq[i] * a + ddq[i] * b;
            motion.tau[i] = m[i] * a + c[i] * b + g[i];
            if let Some(d) = viscous {
                motion.tau[i] += d[i] * motion.qd[i];
            }
        }
        State {
            s: self.s[r],
            b,
            sd: v,
            sdd: a,
            q: self.q.at(r),
            qd: &motion.qd,
            qdd: &motion.qdd,
            tau: &motion.tau,
        }
    }
}

/// The largest ratio on an interval from its values at [`POINTS`] equally spaced points
/// (formulation §5.1): the largest checked ratio, plus `max(0, −min Δ²r)/8` (a function whose
/// second derivative is at least `−M` exceeds the chord between two points `δ` apart by at
/// most `M δ²/8`, and `Δ²r ≈ r'' δ²`), plus `max |Δ³r|/4` for the error of that estimate (the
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
    let bulge = (-d.iter().fold(f64::INFINITY, |m, x| m.min(*x))).max(0.0) / 8.0;
    let one_side = sides.iter().all(|x| *x >= 0.0) || sides.iter().all(|x| *x <= 0.0);
    let third = if one_side {
        d.windows(2).fold(0.0f64, |m, w| m.max((w[1] - w[0]).abs())) / 4.0
    } else {
        0.0
    };
    (top + bulge + third, at)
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
    /// The quarter points of the current grid, evaluated once per grid.
    fn update_quarters(&mut self) -> Result<()> {
        if self
            .quarters
            .as_ref()
            .is_some_and(|q| q.grid == self.samples.s)
        {
            return Ok(());
        }
        let p = self.base.problem();
        let old = self.quarters.take();
        let quarters = Quarters::evaluate(
            &self.samples.s,
            p.robot.as_ref(),
            p.path.as_ref(),
            old.as_ref(),
        )?;
        self.quarters = Some(quarters);
        Ok(())
    }

    /// Bounds every limit on every interval of `sol` from its five checked points
    /// ([`interval_bound`]); an interval whose bound exceeds the split trigger is split
    /// (merged into `found.splits`), and the bounds count as checked values.
    pub(super) fn check_interiors(&mut self, sol: &Solution, found: &mut Findings) -> Result<()> {
        self.update_quarters()?;
        let Some(quarters) = self.quarters.as_ref() else {
            return Ok(());
        };
        let set = self.base.limits();
        let p = sol.profile();
        let viscous = self.base.problem().robot.viscous_friction();
        let mut motion = Motion::new(self.samples.dof);
        let mut values = IntervalValues::new(set);
        let mut bounds: Vec<Vec<f64>> = set.iter().map(|c| vec![0.0; c.components()]).collect();
        let trigger = SPLIT_AT * self.guarantee.tolerance;
        let mut splits = Vec::new();
        for k in 0..p.intervals() {
            let (a, s) = (p.a()[k], p.s());
            let b_at = |x: f64| (p.b()[k] + 2.0 * a * (x - s[k])).max(0.0);
            let mut where_ = [0.0; POINTS];
            for (point, end) in [(0, k), (POINTS - 1, k + 1)] {
                let b = p.b()[end];
                self.coefficients
                    .motion(&self.samples, end, a, b, &mut motion);
                values.record(set, point, &motion.state(&self.samples, end, a, b));
                where_[point] = s[end];
            }
            for (point, r) in [(1, 2 * k), (3, 2 * k + 1)] {
                let b = b_at(quarters.s[r]);
                let state = quarters.state(r, (a, b), viscous, &mut motion);
                values.record(set, point, &state);
                where_[point] = quarters.s[r];
            }
            let mid = midpoint_state(&self.samples, k, a, p.b_mid(k), &mut motion);
            where_[2] = mid.s;
            values.record(set, 2, &mid);
            let mut worst = (f64::NEG_INFINITY, where_[2]);
            for ((c, vals), out) in set.iter().zip(&values.values).zip(&mut bounds) {
                for (i, (v, o)) in vals.iter().zip(out.iter_mut()).enumerate() {
                    let range = c.bounds(i);
                    let (bound, at) =
                        interval_bound(&v.map(|x| c.ratio(x, i)), &v.map(|x| side(x, range)));
                    *o = bound;
                    if bound > worst.0 {
                        worst = (bound, where_[at]);
                    }
                }
            }
            let target = (&mut found.ratios, &mut found.worst);
            observe(target, set, worst.1, &bounds, |_, _, _| {});
            if worst.0 - 1.0 > trigger {
                splits.push((k, worst.0 - 1.0));
            }
        }
        merge_splits(&mut found.splits, splits);
        Ok(())
    }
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
