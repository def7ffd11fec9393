//! The controller's view (formulation §5.2): the backward differences of the output samples'
//! positions, what a position-controlled robot computes, against the velocity and
//! acceleration limits.

#[allow(unused_imports)]
use super::*;
use crate::error::LimitKind;
use crate::model::problem::JointRange;
use crate::outcome::finite_differences::{difference_ratios_with, each_ratio, History};
use crate::outcome::trajectory::Timing;

impl<'a> Run<'a> {
    /// Measures the differences of `tr`'s positions at the output rate; a window beyond the
    /// split trigger splits the intervals it spans, and the largest one competes for the worst.
    /// An end with a non-zero speed has no known history: its windows are left out.
    pub(super) fn check_differences(&self, sol: &Solution, tr: &Trajectory, found: &mut Findings) {
        let p = sol.profile();
        let history = History {
            start_at_rest: p.b()[0] == 0.0,
            end_at_rest: p.b()[p.intervals()] == 0.0,
        };
        let h = 1.0 / self.rate_hz;
        let limits = &self.base.problem().limits;
        let (velocity, acceleration) = (limits.velocity.as_ref(), limits.acceleration.as_ref());
        found.differences = difference_ratios_with(&tr.q, h, history, velocity, acceleration, None);
        let Ok(timing) = Timing::new(p) else {
            return;
        };
        let trigger = SPLIT_AT * self.guarantee.tolerance;
        let mut splits = Vec::new();
        let kinds = [
            (1, velocity, LimitKind::Velocity),
            (2, acceleration, LimitKind::Acceleration),
        ];
        for (order, range, kind) in kinds {
            let Some(range) = range else { continue };
            let mut worst: Option<(usize, usize, f64)> = None;
            each_ratio(&tr.q, h, order, history, range, |j, i, r| {
                if r - 1.0 > trigger {
                    let (from, to) = window_intervals(&timing, j, order, h);
                    splits.extend((from..=to).map(|k| (k, r - 1.0)));
                }
                if worst.is_none_or(|w| r > w.2) {
                    worst = Some((j, i, r));
                }
            });
            if let Some((j, i, r)) = worst {
                self.observe_difference(tr, (j, i, r), kind, range, found);
            }
        }
        interior::merge_splits(&mut found.splits, splits);
    }

    /// Makes the difference `(j, i, r)` of `kind` the worst if it is.
    fn observe_difference(
        &self,
        tr: &Trajectory,
        (j, i, r): (usize, usize, f64),
        kind: LimitKind,
        range: &JointRange,
        found: &mut Findings,
    ) {
        if found.worst.as_ref().is_some_and(|w| w.ratio >= r) {
            return;
        }
        let name = self
            .set()
            .iter()
            .find(|c| c.kind() == kind)
            .map_or_else(|| format!("joint {}", i + 1), |c| c.component_name(i));
        let (lo, hi) = (range.min[i], range.max[i]);
        found.worst = Some(Worst {
            s: tr.s[j.min(tr.len() - 1)],
            limit: kind,
            component: i,
            name: format!(
                "{name} (the backward difference of the positions at {} Hz, limits [{lo}, {hi}])",
                self.rate_hz
            ),
            ratio: r,
        });
    }
}

/// The intervals that the window of a difference of `order` ending at row `j` spans (times
/// `(j − order) h … j h`, within `[0, T]`).
fn window_intervals(timing: &Timing<'_>, j: usize, order: usize, h: f64) -> (usize, usize) {
    let end = timing.duration();
    let t0 = ((j as f64 - order as f64) * h).clamp(0.0, end);
    let t1 = (j as f64 * h).clamp(0.0, end);
    (timing.interval_at(t0), timing.interval_at(t1))
}
