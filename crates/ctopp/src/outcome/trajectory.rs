//! The trajectory: exact timing of a profile, sampled at a controller's rate with the model's
//! inverse dynamics at every sample, and the limit ratios measured on those samples.

use crate::discrete::constraints::{LimitSet, State};
use crate::error::{Error, LimitKind, Result};
use crate::model::path::{JointPath, Side};
use crate::model::robot::Robot;
use crate::series::JointSeries;
use crate::solver::profile::Profile;

/// Samples `t, s, ṡ, s̈, s⃛, q, q̇, q̈, q⃛, τ, τ̇` of a timed profile.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Number of joints.
    pub dof: usize,
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Path parameter.
    pub s: Vec<f64>,
    /// Path speed `ṡ`.
    pub sd: Vec<f64>,
    /// Path acceleration `s̈`.
    pub sdd: Vec<f64>,
    /// Path jerk `s⃛` (0 inside the intervals of a piecewise-constant `s̈`).
    pub sddd: Vec<f64>,
    /// Joint positions.
    pub q: JointSeries,
    /// Joint velocities.
    pub qd: JointSeries,
    /// Joint accelerations.
    pub qdd: JointSeries,
    /// Joint jerks `q⃛ = q' s⃛ + 3 q'' ṡ s̈ + q''' ṡ³` (formulation §8.1); NaN for a path
    /// without a third derivative.
    pub qddd: JointSeries,
    /// Joint torques (forces) from the exact model; NaN for a robot without dynamics
    /// ([`Robot::has_dynamics`](crate::model::robot::Robot::has_dynamics)), which knows none.
    pub tau: JointSeries,
    /// Torque rates `τ̇` from the exact model along the motion; NaN without dynamics or `q⃛`.
    pub tau_rate: JointSeries,
}

/// The path's motion `(s, ṡ, s̈, s⃛)` at one time, and the side of `s` its interval is on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathMotion {
    /// Path parameter.
    pub s: f64,
    /// `ṡ`.
    pub sd: f64,
    /// `s̈`.
    pub sdd: f64,
    /// `s⃛`.
    pub sddd: f64,
    /// `Side::Before` at the end point of its interval, else `Side::After` (for `q'''` at knots).
    pub side: Side,
}

/// The exact timing of a profile: `(s, ṡ, s̈)` at any time (formulation §2: within interval k,
/// `s(t) = s_k + √b_k (t − t_k) + ½ a_k (t − t_k)²`, exact for `b` linear in `s`).
#[derive(Debug, Clone)]
pub struct Timing<'a> {
    profile: &'a Profile,
    times: Vec<f64>,
}

impl<'a> Timing<'a> {
    /// Times the grid points of `profile`.
    pub fn new(profile: &'a Profile) -> Result<Self> {
        Ok(Timing {
            times: profile.times()?,
            profile,
        })
    }

    /// Total duration `T`.
    pub fn duration(&self) -> f64 {
        self.times[self.times.len() - 1]
    }

    /// The interval that contains time `t` (the last one for `t ≥ T`).
    pub fn interval_at(&self, t: f64) -> usize {
        let n = self.profile.intervals();
        self.times.partition_point(|&tk| tk <= t).clamp(1, n) - 1
    }

    /// `(s, ṡ, s̈)` at time `t` (clamped to `[0, T]`).
    pub fn state(&self, t: f64) -> (f64, f64, f64) {
        self.state_in(self.interval_at(t), t)
    }

    /// Time `t_k` of grid point k.
    pub fn time_of(&self, k: usize) -> f64 {
        self.times[k]
    }

    /// Number of intervals.
    pub fn intervals(&self) -> usize {
        self.profile.intervals()
    }

    /// `(s, ṡ, s̈)` at time `t` on interval k's motion (its `s̈` even at its end points).
    pub fn state_in(&self, k: usize, t: f64) -> (f64, f64, f64) {
        let m = self.motion_in(k, t);
        (m.s, m.sd, m.sdd)
    }

    /// The path's motion at time `t` (clamped to `[0, T]`).
    pub fn motion(&self, t: f64) -> PathMotion {
        self.motion_in(self.interval_at(t), t)
    }

    /// The path's motion at time `t` on interval k (its `s̈` even at its end points).
    pub fn motion_in(&self, k: usize, t: f64) -> PathMotion {
        let p = self.profile;
        let elapsed = (t.min(self.duration()) - self.times[k]).max(0.0);
        let ds = p.s()[k + 1] - p.s()[k];
        let sigma = p.offset_after(k, elapsed);
        let point = p.point_state(k, sigma);
        let sd = if p.a_points().is_some() {
            point.b.sqrt()
        } else {
            // exact in t for a constant s̈, without the round-off of √b near rest
            (p.b()[k].sqrt() + p.a()[k] * elapsed).max(0.0)
        };
        PathMotion {
            s: (p.s()[k] + sigma).clamp(p.s()[k], p.s()[k + 1]),
            sd,
            sdd: point.a,
            sddd: sd * point.da,
            side: if sigma >= ds {
                Side::Before
            } else {
                Side::After
            },
        }
    }
}

/// Joint position, velocity and acceleration along `path` for the path state `(s, ṡ, s̈)`.
pub fn joint_state(
    path: &dyn JointPath,
    (s, sd, sdd): (f64, f64, f64),
    q: &mut [f64],
    qd: &mut [f64],
    qdd: &mut [f64],
) -> Result<()> {
    let n = q.len();
    let (mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n]);
    path.eval(s, q, &mut dq, &mut ddq)?;
    for i in 0..n {
        qd[i] = dq[i] * sd;
        qdd[i] = dq[i] * sdd + ddq[i] * sd * sd;
    }
    Ok(())
}

/// Joint position, velocity, acceleration and jerk along `path` for the path's `motion`; the
/// jerk is NaN where the path gives no third derivative.
pub fn joint_motion(
    path: &dyn JointPath,
    motion: &PathMotion,
    q: &mut [f64],
    [qd, qdd, qddd]: [&mut [f64]; 3],
) -> Result<()> {
    let n = q.len();
    let (mut dq, mut ddq, mut dddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    path.eval(motion.s, q, &mut dq, &mut ddq)?;
    if path
        .third_derivative(motion.s, motion.side, &mut dddq)
        .is_err()
    {
        dddq.fill(f64::NAN);
    }
    let (sd, sdd, sddd) = (motion.sd, motion.sdd, motion.sddd);
    for i in 0..n {
        qd[i] = dq[i] * sd;
        qdd[i] = dq[i] * sdd + ddq[i] * sd * sd;
        qddd[i] = dq[i] * sddd + 3.0 * ddq[i] * sd * sdd + dddq[i] * sd * sd * sd;
    }
    Ok(())
}

impl Trajectory {
    /// Samples at `t_j = j / rate_hz` up to the duration, plus the exact end point at `T`
    /// (so the last step may be shorter than `1/rate_hz`).
    pub fn sample(
        robot: &dyn Robot,
        path: &dyn JointPath,
        profile: &Profile,
        rate_hz: f64,
    ) -> Result<Self> {
        if !rate_hz.is_finite() || rate_hz <= 0.0 {
            return Err(Error::invalid(
                "rate_hz",
                format!("must be a positive number of samples per second, got {rate_hz}"),
            ));
        }
        let timing = Timing::new(profile)?;
        let duration = timing.duration();
        let samples = (duration * rate_hz).floor();
        if samples.is_nan() || samples > crate::solver::budget::max_samples(robot.dof()) as f64 {
            return Err(Error::invalid(
                "rate_hz",
                format!(
                    "{samples:.2e} samples for a {duration:.3e} s trajectory do not fit the {} memory budget; lower the rate",
                    crate::solver::budget::gib(crate::solver::budget::MEMORY_BUDGET)
                ),
            ));
        }
        let count = samples as usize;
        let mut sample_times: Vec<f64> = (0..=count).map(|j| j as f64 / rate_hz).collect();
        if duration - sample_times[count] > 1e-9 {
            sample_times.push(duration);
        }
        let n = robot.dof();
        let m = sample_times.len();
        let mut out = Trajectory::with_room(n, m);
        for (j, &t) in sample_times.iter().enumerate() {
            out.push_motion(robot, path, j, t, &timing.motion(t))?;
        }
        Ok(out)
    }

    /// No samples yet, with room for `m` of a `dof`-joint robot (filled by
    /// [`Trajectory::push_motion`] in order).
    pub fn with_room(dof: usize, m: usize) -> Self {
        Trajectory {
            dof,
            t: Vec::with_capacity(m),
            s: Vec::with_capacity(m),
            sd: Vec::with_capacity(m),
            sdd: Vec::with_capacity(m),
            sddd: Vec::with_capacity(m),
            q: JointSeries::zeros(m, dof),
            qd: JointSeries::zeros(m, dof),
            qdd: JointSeries::zeros(m, dof),
            qddd: JointSeries::zeros(m, dof),
            tau: JointSeries::zeros(m, dof),
            tau_rate: JointSeries::zeros(m, dof),
        }
    }

    /// Fills sample `j` (the next one) at time `t` from the path's `motion`, with the model's
    /// torque and rate.
    pub fn push_motion(
        &mut self,
        robot: &dyn Robot,
        path: &dyn JointPath,
        j: usize,
        t: f64,
        motion: &PathMotion,
    ) -> Result<()> {
        let derivatives = [self.qd.at_mut(j), self.qdd.at_mut(j), self.qddd.at_mut(j)];
        joint_motion(path, motion, self.q.at_mut(j), derivatives)?;
        let (q, qd, qdd, qddd) = (self.q.at(j), self.qd.at(j), self.qdd.at(j), self.qddd.at(j));
        robot.inverse_dynamics(q, qd, qdd, self.tau.at_mut(j));
        if robot.has_dynamics() && qddd.iter().all(|x| x.is_finite()) {
            robot.torque_rate(q, qd, qdd, qddd, self.tau_rate.at_mut(j));
        } else {
            self.tau_rate.at_mut(j).fill(f64::NAN);
        }
        self.t.push(t);
        self.s.push(motion.s);
        self.sd.push(motion.sd);
        self.sdd.push(motion.sdd);
        self.sddd.push(motion.sddd);
        Ok(())
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The state at sample `j`, as the limits see it.
    pub fn state(&self, j: usize) -> State<'_> {
        State {
            s: self.s[j],
            b: self.sd[j] * self.sd[j],
            sd: self.sd[j],
            sdd: self.sdd[j],
            q: self.q.at(j),
            qd: self.qd.at(j),
            qdd: self.qdd.at(j),
            tau: self.tau.at(j),
        }
    }

    /// Largest use of each limit of `limits` over the samples (1 = on the limit).
    pub fn limit_ratios(&self, limits: &LimitSet) -> LimitRatios {
        let mut ratios = LimitRatios::zeros(limits);
        let mut values = Vec::new();
        for j in 0..self.len() {
            limits.values_into(&self.state(j), &mut values);
            ratios.observe_values(limits, &values);
        }
        ratios
    }
}

/// Per constraint of a [`LimitSet`] and per component, the largest `value/limit` seen
/// (see [`range_ratio`](crate::discrete::constraints::range_ratio)). Serialized as a map from the limit
/// kind to the per-component values.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitRatios {
    entries: Vec<(LimitKind, Vec<f64>)>,
}

impl LimitRatios {
    /// Zero for every component of every constraint in `limits`.
    pub fn zeros(limits: &LimitSet) -> Self {
        LimitRatios {
            entries: limits
                .iter()
                .map(|c| (c.kind(), vec![0.0; c.components()]))
                .collect(),
        }
    }

    /// Raises the maxima by the ratios at `state`.
    pub fn observe(&mut self, limits: &LimitSet, state: &State<'_>) {
        self.observe_values(limits, &limits.values(state));
    }

    /// Raises the maxima by the ratios of `values` ([`LimitSet::values`] at some state).
    pub fn observe_values(&mut self, limits: &LimitSet, values: &[Vec<f64>]) {
        for (((_, max), c), values) in self.entries.iter_mut().zip(limits.iter()).zip(values) {
            for (i, (m, v)) in max.iter_mut().zip(values).enumerate() {
                *m = m.max(c.ratio(*v, i));
            }
        }
    }

    /// Raises the maxima by ratios already computed (as [`LimitSet::ratios`] gives them).
    pub fn observe_ratios(&mut self, ratios: &[Vec<f64>]) {
        for ((_, max), ratios) in self.entries.iter_mut().zip(ratios) {
            for (m, r) in max.iter_mut().zip(ratios) {
                *m = m.max(*r);
            }
        }
    }

    /// The values of the first constraint of `kind`, if the set has one.
    pub fn get(&self, kind: LimitKind) -> Option<&[f64]> {
        self.entries
            .iter()
            .find(|(k, _)| *k == kind)
            .map(|(_, v)| v.as_slice())
    }

    /// `(kind, per-component values)` for every constraint, in the set's order.
    pub fn iter(&self) -> impl Iterator<Item = (LimitKind, &[f64])> {
        self.entries.iter().map(|(k, v)| (*k, v.as_slice()))
    }

    /// The largest value over all constraints and components (0 without any).
    pub fn max(&self) -> f64 {
        self.entries
            .iter()
            .flat_map(|(_, v)| v.iter())
            .fold(0.0, |m, v| m.max(*v))
    }

    /// Elementwise maximum with `other` (of the same set).
    pub fn merge_max(&mut self, other: &LimitRatios) {
        for ((_, a), (_, b)) in self.entries.iter_mut().zip(&other.entries) {
            a.iter_mut().zip(b).for_each(|(x, y)| *x = x.max(*y));
        }
    }

    /// Every value minus `offset` (e.g. 1, for the excess over the limits).
    pub fn shifted(&self, offset: f64) -> Self {
        LimitRatios {
            entries: self
                .entries
                .iter()
                .map(|(k, v)| (*k, v.iter().map(|x| x - offset).collect()))
                .collect(),
        }
    }
}

impl serde::Serialize for LimitRatios {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = serializer.serialize_map(Some(self.entries.len()))?;
        for (kind, values) in &self.entries {
            map.serialize_entry(kind, values)?;
        }
        map.end()
    }
}
