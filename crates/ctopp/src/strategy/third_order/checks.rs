//! What the third-order solve checks on a solution (formulation §8.4): every limit at the
//! output samples and at the quarter points of every interval (between the program's checked
//! points), the jerk and torque rate with them, and the controller's finite differences of the
//! sampled positions.

use crate::discrete::constraints::LimitSet;
use crate::error::{Excess, LimitKind, Result};
use crate::model::path::Side;
use crate::model::problem::Problem;
use crate::outcome::finite_differences::{difference_ratios_with, DifferenceRatios, History};
use crate::outcome::trajectory::{LimitRatios, PathMotion, Trajectory};
use crate::solver::profile::Profile;

/// The largest use of every limit, and the intervals where one is exceeded.
#[derive(Debug, Clone)]
pub struct Checked {
    /// Per limit of the set, per component (1 = on the limit).
    pub ratios: LimitRatios,
    /// `|q⃛ᵢ|/Jᵢ` per joint (empty without a jerk limit).
    pub jerk: Vec<f64>,
    /// `|τ̇ᵢ|/Rᵢ` per joint (empty without a torque-rate limit).
    pub torque_rate: Vec<f64>,
    /// The finite differences of the sampled positions.
    pub differences: DifferenceRatios,
    /// Intervals with a value beyond `1 + tolerance` (sorted, unique).
    pub exceeded: Vec<usize>,
    /// Each excess: the interval, the limit, its component and the ratio.
    pub excesses: Vec<(usize, LimitKind, usize, f64)>,
    /// The largest value found.
    pub worst: Option<Excess>,
}

impl Checked {
    /// The largest ratio of every kind.
    pub fn max(&self) -> f64 {
        let third = self
            .jerk
            .iter()
            .chain(&self.torque_rate)
            .fold(0.0f64, |m, v| m.max(*v));
        self.ratios.max().max(third).max(self.differences.max())
    }
}

/// Checks `profile` of `problem` and its `trajectory` (see the module doc).
pub fn check(
    problem: &Problem,
    limits: &LimitSet,
    profile: &Profile,
    trajectory: &Trajectory,
    rate_hz: f64,
    tolerance: f64,
) -> Result<Checked> {
    let n = problem.robot.dof();
    let mut out = Checked {
        ratios: LimitRatios::zeros(limits),
        jerk: problem
            .limits
            .jerk
            .as_ref()
            .map_or(Vec::new(), |_| vec![0.0; n]),
        torque_rate: problem
            .limits
            .torque_rate
            .as_ref()
            .map_or(Vec::new(), |_| vec![0.0; n]),
        differences: DifferenceRatios::default(),
        exceeded: Vec::new(),
        excesses: Vec::new(),
        worst: None,
    };
    let interval_of = |s: f64| {
        let pts = profile.s();
        pts.partition_point(|&x| x <= s).clamp(1, pts.len() - 1) - 1
    };
    for j in 0..trajectory.len() {
        let k = interval_of(trajectory.s[j]);
        out.observe(problem, limits, trajectory, j, k, tolerance);
    }
    let extra = quarter_points(problem, profile)?;
    for (j, &k) in extra.1.iter().enumerate() {
        out.observe(problem, limits, &extra.0, j, k, tolerance);
    }
    let l = &problem.limits;
    let history = History {
        start_at_rest: problem.boundary.start_speed == 0.0,
        end_at_rest: problem.boundary.end_speed == 0.0,
    };
    out.differences = difference_ratios_with(
        &trajectory.q,
        1.0 / rate_hz,
        history,
        l.velocity.as_ref(),
        l.acceleration.as_ref(),
        l.jerk.as_deref(),
    );
    out.exceeded.sort_unstable();
    out.exceeded.dedup();
    Ok(out)
}

impl Checked {
    /// Raises the maxima by sample `j` of `trajectory`, which lies in interval k.
    fn observe(
        &mut self,
        problem: &Problem,
        limits: &LimitSet,
        trajectory: &Trajectory,
        j: usize,
        k: usize,
        tolerance: f64,
    ) {
        let state = trajectory.state(j);
        let values = limits.values(&state);
        let s = trajectory.s[j];
        let mut over = false;
        for (c, values) in limits.iter().zip(&values) {
            for (i, v) in values.iter().enumerate() {
                let r = c.ratio(*v, i);
                over |= self.note(k, c.kind(), i, r, s, tolerance);
            }
        }
        let mut ratios = LimitRatios::zeros(limits);
        ratios.observe_values(limits, &values);
        self.ratios.merge_max(&ratios);
        let third = [
            (
                LimitKind::Jerk,
                problem.limits.jerk.as_deref(),
                trajectory.qddd.at(j),
            ),
            (
                LimitKind::TorqueRate,
                problem.limits.torque_rate.as_deref(),
                trajectory.tau_rate.at(j),
            ),
        ];
        for (kind, limit, values) in third {
            let Some(limit) = limit else { continue };
            for i in 0..limit.len() {
                let r = values[i].abs() / limit[i];
                let slot = match kind {
                    LimitKind::Jerk => &mut self.jerk[i],
                    _ => &mut self.torque_rate[i],
                };
                *slot = slot.max(if r.is_nan() { f64::INFINITY } else { r });
                over |= self.note(k, kind, i, r, s, tolerance);
            }
        }
        if over {
            self.exceeded.push(k);
        }
    }

    /// Records a ratio as the worst if it is; whether it exceeds `1 + tolerance`.
    fn note(
        &mut self,
        k: usize,
        kind: LimitKind,
        i: usize,
        ratio: f64,
        s: f64,
        tolerance: f64,
    ) -> bool {
        let ratio = if ratio.is_nan() { f64::INFINITY } else { ratio };
        if ratio > 1.0 + tolerance {
            self.excesses.push((k, kind, i, ratio));
        }
        if self.worst.as_ref().is_none_or(|w| ratio > w.ratio) {
            self.worst = Some(Excess {
                s,
                limit: kind,
                component: i,
                name: kind.component_name(i),
                ratio,
            });
        }
        ratio > 1.0 + tolerance
    }
}

/// The motion at the quarter points `σ = Δs/4, 3Δs/4` of every interval, as trajectory
/// samples (times are not needed), with the interval of each.
fn quarter_points(problem: &Problem, profile: &Profile) -> Result<(Trajectory, Vec<usize>)> {
    let (robot, path) = (problem.robot.as_ref(), problem.path.as_ref());
    let n = robot.dof();
    let intervals = profile.intervals();
    let m = 2 * intervals;
    let mut t = Trajectory::with_room(n, m);
    let mut owner = Vec::with_capacity(m);
    for k in 0..intervals {
        let ds = profile.s()[k + 1] - profile.s()[k];
        for x in [0.25, 0.75] {
            let state = profile.point_state(k, x * ds);
            let sd = state.b.sqrt();
            let motion = PathMotion {
                s: profile.s()[k] + x * ds,
                sd,
                sdd: state.a,
                sddd: sd * state.da,
                side: Side::After,
            };
            t.push_motion(robot, path, owner.len(), 0.0, &motion)?;
            owner.push(k);
        }
    }
    Ok((t, owner))
}
