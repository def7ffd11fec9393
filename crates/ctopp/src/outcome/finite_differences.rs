//! What a position-controlled robot computes from the positions alone: the backward
//! differences of the samples at its rate, and how much of each joint limit they use
//! (formulation §8.4: continuous bounds imply them, by their Peano kernels).

use crate::model::problem::JointRange;
use crate::series::JointSeries;

/// The largest use (1 = on the limit) per joint of each limit by the backward differences of
/// positions sampled every `h` seconds (`q` rows = samples at t_j = j h, the last possibly at T).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct DifferenceRatios {
    /// `(q_j − q_{j−1})/h` against the velocity range.
    pub velocity: Vec<f64>,
    /// `(q_j − 2q_{j−1} + q_{j−2})/h²` against the acceleration range.
    pub acceleration: Vec<f64>,
    /// `(q_j − 3q_{j−1} + 3q_{j−2} − q_{j−3})/h³` against the symmetric jerk limit.
    pub jerk: Vec<f64>,
}

impl DifferenceRatios {
    /// The largest ratio of any kind and joint (0 without limits).
    pub fn max(&self) -> f64 {
        self.velocity
            .iter()
            .chain(&self.acceleration)
            .chain(&self.jerk)
            .fold(0.0, |m, r| m.max(*r))
    }
}

/// What the controller's history is outside the samples: at rest at `q(0)` before the first
/// and at rest at `q(T)` after the last. An end not at rest (a non-zero boundary speed) has a
/// history the samples do not tell; the windows reaching past it are left out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct History {
    /// The controller held `q(0)` before `t = 0`.
    pub start_at_rest: bool,
    /// The controller holds `q(T)` after `T`.
    pub end_at_rest: bool,
}

impl History {
    /// At rest at both ends (the usual case: a motion from rest to rest).
    pub const AT_REST: History = History {
        start_at_rest: true,
        end_at_rest: true,
    };
}

/// Binomial coefficients with alternating signs of the backward differences of order 1 … 3.
const STENCILS: [&[f64]; 3] = [&[1.0, -1.0], &[1.0, -2.0, 1.0], &[1.0, -3.0, 3.0, -1.0]];

/// The largest use of each limit by the differences of `q`, the history at rest at both ends
/// (0 where no limit is given; the jerk limit is symmetric, `|x| ≤ jerkᵢ`).
pub fn difference_ratios(
    q: &JointSeries,
    h: f64,
    velocity: Option<&JointRange>,
    acceleration: Option<&JointRange>,
    jerk: Option<&[f64]>,
) -> DifferenceRatios {
    difference_ratios_with(q, h, History::AT_REST, velocity, acceleration, jerk)
}

/// [`difference_ratios`] with the given `history`.
pub fn difference_ratios_with(
    q: &JointSeries,
    h: f64,
    history: History,
    velocity: Option<&JointRange>,
    acceleration: Option<&JointRange>,
    jerk: Option<&[f64]>,
) -> DifferenceRatios {
    let n = q.dof();
    let symmetric = jerk.map(JointRange::symmetric);
    let ranges = [velocity, acceleration, symmetric.as_ref()];
    let mut out = [vec![0.0f64; n], vec![0.0; n], vec![0.0; n]];
    for (order, (range, max)) in (1..=3).zip(ranges.iter().zip(out.iter_mut())) {
        let Some(range) = range else { continue };
        each_ratio(q, h, order, history, range, |_, i, r| {
            max[i] = max[i].max(r)
        });
    }
    let [velocity, acceleration, jerk] = out;
    DifferenceRatios {
        velocity,
        acceleration,
        jerk,
    }
}

/// Calls `f(j, i, r)` with the use `r` of `range` by every difference of [`each_difference`].
pub fn each_ratio(
    q: &JointSeries,
    h: f64,
    order: usize,
    history: History,
    range: &JointRange,
    mut f: impl FnMut(usize, usize, f64),
) {
    let size = q.as_slice().iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let noise = 8.0 * f64::EPSILON * size / h.powi(order as i32);
    each_difference(q, h, order, history, |j, i, d| {
        f(j, i, difference_ratio(d, range.min[i], range.max[i], noise))
    });
}

/// Calls `f(j, i, d)` with the backward difference `d` of `order` (1 … 3) of joint `i` whose
/// window ends at row `j` (it spans the times `(j − order) h … j h`; rows before 0 and after
/// the last are the history's), for every window `history` defines that holds a real row.
pub fn each_difference(
    q: &JointSeries,
    h: f64,
    order: usize,
    history: History,
    mut f: impl FnMut(usize, usize, f64),
) {
    let len = q.len();
    if len == 0 || !(1..=3).contains(&order) || h.is_nan() || h <= 0.0 {
        return;
    }
    let stencil = STENCILS[order - 1];
    let scale = h.powi(order as i32);
    // row m of the extended sequence: the first row before 0, the last after len − 1
    let row = |m: isize| q.at(m.clamp(0, len as isize - 1) as usize);
    let first = if history.start_at_rest { 1 } else { order };
    let last = if history.end_at_rest {
        len - 1 + order - 1
    } else {
        len.saturating_sub(2)
    };
    for j in first..=last {
        for i in 0..q.dof() {
            let d: f64 = stencil
                .iter()
                .enumerate()
                .map(|(back, c)| c * row(j as isize - back as isize)[i])
                .sum();
            f(j, i, d / scale);
        }
    }
}

/// `value/max` above zero and `value/min` below; a difference within the round-off of the
/// positions uses none of the range (so a still joint with a zero bound is within), and one
/// beyond a zero bound is infinitely far out.
fn difference_ratio(value: f64, lo: f64, hi: f64, noise: f64) -> f64 {
    if value.abs() <= noise {
        0.0
    } else if value > 0.0 {
        if hi > 0.0 {
            value / hi
        } else {
            f64::INFINITY
        }
    } else if lo < 0.0 {
        value / lo
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One joint's positions as a series.
    fn series(values: &[f64]) -> JointSeries {
        let mut q = JointSeries::with_capacity(values.len(), 1);
        for v in values {
            q.push(&[*v]);
        }
        q
    }

    #[test]
    fn polynomials_give_their_derivatives() {
        // q = t³ sampled at h: the third difference is 6 exactly, inside the samples
        let h = 0.01;
        let q = series(&(0..50).map(|j| (j as f64 * h).powi(3)).collect::<Vec<_>>());
        let mut third = Vec::new();
        each_difference(&q, h, 3, History::AT_REST, |j, _, d| {
            if (3..50).contains(&j) {
                third.push(d)
            }
        });
        assert_eq!(third.len(), 47);
        for d in third {
            assert!((d - 6.0).abs() < 1e-6, "{d}");
        }
        // a line: first differences equal its slope, second differences 0 inside
        let q = series(
            &(0..10)
                .map(|j| 2.0 + 3.0 * j as f64 * h)
                .collect::<Vec<_>>(),
        );
        each_difference(&q, h, 1, History::AT_REST, |j, _, d| {
            if (1..10).contains(&j) {
                assert!((d - 3.0).abs() < 1e-9, "{d}");
            }
        });
        each_difference(&q, h, 2, History::AT_REST, |j, _, d| {
            if (2..10).contains(&j) {
                assert!(d.abs() < 1e-9, "{d}");
            }
        });
    }

    #[test]
    fn the_history_is_rest_at_both_ends() {
        // a jump from 0 to 1 in one step: the first window sees it, and with rest after the
        // end the second difference sees the stop
        let h = 0.5;
        let q = series(&[0.0, 1.0]);
        let mut seen = Vec::new();
        each_difference(&q, h, 2, History::AT_REST, |j, _, d| seen.push((j, d)));
        // windows end at rows 1 (0, 0, 1) and 2 (0, 1, 1)
        assert_eq!(seen, vec![(1, 4.0), (2, -4.0)]);
        seen.clear();
        let moving = History {
            start_at_rest: false,
            end_at_rest: false,
        };
        each_difference(&q, h, 1, moving, |j, _, d| seen.push((j, d)));
        assert!(
            seen.is_empty(),
            "{seen:?}: the window at row 1 holds the last row"
        );
        let q = series(&[0.0, 1.0, 2.0, 3.0]);
        each_difference(&q, h, 1, moving, |j, _, d| seen.push((j, d)));
        assert_eq!(seen, vec![(1, 2.0), (2, 2.0)]);
    }

    #[test]
    fn ratios_are_per_joint_and_asymmetric() {
        let h = 0.1;
        // joint 0 moves +0.1 then −0.2 per step, joint 1 does not move
        let mut q = JointSeries::with_capacity(3, 2);
        for row in [[0.0, 5.0], [0.1, 5.0], [-0.1, 5.0]] {
            q.push(&row);
        }
        let v = JointRange {
            min: vec![-4.0, 0.0],
            max: vec![2.0, 0.0],
        };
        let a = JointRange::symmetric(&[100.0, 0.0]);
        let r = difference_ratios(&q, h, Some(&v), Some(&a), Some(&[250.0, 1.0]));
        // velocity differences 1, −2: 1/2 and 2/4
        assert_eq!(r.velocity, vec![0.5, 0.0]);
        // accelerations 10, −30, 20 (at rest after): 30/100
        assert!(
            (r.acceleration[0] - 0.3).abs() < 1e-12,
            "{:?}",
            r.acceleration
        );
        assert_eq!(r.acceleration[1], 0.0);
        // jerks 0.1, −0.4, 0.5, −0.2 over h³ (at rest after the end): 500/250
        assert!((r.jerk[0] - 2.0).abs() < 1e-9, "{:?}", r.jerk);
        assert_eq!(r.jerk[1], 0.0, "a still joint uses none of a limit");
        assert!((r.max() - 2.0).abs() < 1e-9);
        let none = difference_ratios(&q, h, None, None, None);
        assert_eq!(none.velocity, vec![0.0, 0.0]);
        // a joint that moves against a zero bound is infinitely far out
        let zero = JointRange::symmetric(&[1.0, 0.0]);
        let mut moving = q.clone();
        moving.at_mut(2)[1] = 5.1;
        let r = difference_ratios(&moving, h, Some(&zero), None, None);
        assert_eq!(r.velocity[1], f64::INFINITY);
    }

    #[test]
    fn a_smooth_stop_keeps_the_differences_within_its_continuous_bounds() {
        // q(t) = t² (3 − 2t) on [0, 1] starts and ends at rest: |q̇| ≤ 1.5, |q̈| ≤ 6, |q⃛| = 12
        // after the steps at the ends; the differences are averages, so they stay within
        for rate in [7.0f64, 100.0, 1000.0] {
            let h = 1.0 / rate;
            let count = rate.floor() as usize;
            let mut t: Vec<f64> = (0..=count).map(|j| j as f64 * h).collect();
            if 1.0 - t[count] > 1e-9 {
                t.push(1.0);
            }
            let q = series(
                &t.iter()
                    .map(|t| t * t * (3.0 - 2.0 * t))
                    .collect::<Vec<_>>(),
            );
            let v = JointRange::symmetric(&[1.5]);
            let a = JointRange::symmetric(&[6.0]);
            let r = difference_ratios(&q, h, Some(&v), Some(&a), None);
            assert!(r.velocity[0] <= 1.0 + 1e-12, "{rate} Hz: {:?}", r.velocity);
            assert!(
                r.acceleration[0] <= 1.0 + 1e-9,
                "{rate} Hz: {:?}",
                r.acceleration
            );
            assert!(
                r.velocity[0] > 0.9 && r.acceleration[0] > 0.6,
                "{rate}: {r:?}"
            );
        }
    }
}
