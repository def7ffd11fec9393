//! The trajectory: exact timing of a profile, sampled at a controller's rate with the model's
//! inverse dynamics at every sample, and the limit ratios measured on those samples.

use crate::error::{Error, Result};
use crate::path::JointPath;
use crate::problem::Limits;
use crate::profile::Profile;
use crate::robot::Robot;

/// Samples `t, s, ṡ, s̈, q, q̇, q̈, τ`, joint arrays row-major (`dof` per sample).
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub dof: usize,
    pub t: Vec<f64>,
    pub s: Vec<f64>,
    pub sd: Vec<f64>,
    pub sdd: Vec<f64>,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    pub tau: Vec<f64>,
}

/// The exact timing of a profile: `(s, ṡ, s̈)` at any time (SPEC §2: within interval k,
/// `s(t) = s_k + √b_k τ + ½ a_k τ²`, exact for `b` linear in `s`).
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
        let n = self.profile.a.len();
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
        self.profile.a.len()
    }

    /// `(s, ṡ, s̈)` at time `t` on interval k's motion (its `s̈` even at its end points).
    pub fn state_in(&self, k: usize, t: f64) -> (f64, f64, f64) {
        let p = self.profile;
        let tau = (t.min(self.duration()) - self.times[k]).max(0.0);
        let (v0, a) = (p.b[k].sqrt(), p.a[k]);
        let s = p.s[k] + v0 * tau + 0.5 * a * tau * tau;
        let sd = (v0 + a * tau).max(0.0);
        (s.clamp(p.s[k], p.s[k + 1]), sd, a)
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
                "output.rate_hz",
                format!("must be a positive number of samples per second, got {rate_hz}"),
            ));
        }
        let timing = Timing::new(profile)?;
        let duration = timing.duration();
        let samples = (duration * rate_hz).floor();
        if samples.is_nan() || samples > crate::budget::max_samples(robot.dof()) as f64 {
            return Err(Error::invalid(
                "output.rate_hz",
                format!(
                    "{samples:.2e} samples for a {duration:.3e} s trajectory do not fit the {} memory budget; lower the rate",
                    crate::budget::gib(crate::budget::MEMORY_BUDGET)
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
        let mut out = Trajectory {
            dof: n,
            t: Vec::with_capacity(m),
            s: Vec::with_capacity(m),
            sd: Vec::with_capacity(m),
            sdd: Vec::with_capacity(m),
            q: vec![0.0; m * n],
            qd: vec![0.0; m * n],
            qdd: vec![0.0; m * n],
            tau: vec![0.0; m * n],
        };
        for (j, &t) in sample_times.iter().enumerate() {
            let state = timing.state(t);
            let r = j * n..(j + 1) * n;
            joint_state(
                path,
                state,
                &mut out.q[r.clone()],
                &mut out.qd[r.clone()],
                &mut out.qdd[r.clone()],
            )?;
            robot.inverse_dynamics(
                &out.q[r.clone()],
                &out.qd[r.clone()],
                &out.qdd[r.clone()],
                &mut out.tau[r],
            );
            out.t.push(t);
            out.s.push(state.0);
            out.sd.push(state.1);
            out.sdd.push(state.2);
        }
        Ok(out)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Joint `i`'s column of a row-major array.
    pub fn column(&self, values: &[f64], i: usize) -> Vec<f64> {
        values.iter().skip(i).step_by(self.dof).copied().collect()
    }

    /// Largest use of each limit over the samples (1 = on the limit).
    pub fn limit_ratios(&self, limits: &Limits) -> LimitRatios {
        let n = self.dof;
        let mut torque = vec![0.0f64; n];
        let mut velocity = limits.velocity.as_ref().map(|_| vec![0.0f64; n]);
        let mut acceleration = limits.acceleration.as_ref().map(|_| vec![0.0f64; n]);
        for j in 0..self.len() {
            for i in 0..n {
                let x = j * n + i;
                torque[i] = torque[i].max(torque_ratio(
                    self.tau[x],
                    limits.torque_min[i],
                    limits.torque_max[i],
                ));
                if let (Some(r), Some(v)) = (velocity.as_mut(), limits.velocity.as_ref()) {
                    r[i] = r[i].max(self.qd[x].abs() / v[i]);
                }
                if let (Some(r), Some(a)) = (acceleration.as_mut(), limits.acceleration.as_ref()) {
                    r[i] = r[i].max(self.qdd[x].abs() / a[i]);
                }
            }
        }
        LimitRatios {
            torque,
            velocity,
            acceleration,
        }
    }
}

/// How much of a torque range `τ` uses (1 = on a bound, above 1 = outside): `τ/τ_max` above
/// zero and `τ/τ_min` below when the range contains zero (so `|τ|/limit` for symmetric limits),
/// otherwise the distance from the range's centre relative to its half-width.
pub fn torque_ratio(tau: f64, lo: f64, hi: f64) -> f64 {
    if lo < 0.0 && hi > 0.0 {
        if tau >= 0.0 {
            tau / hi
        } else {
            tau / lo
        }
    } else {
        (tau - 0.5 * (lo + hi)).abs() / (0.5 * (hi - lo))
    }
}

/// Per-joint maxima of `|τ|/limit`, `|q̇|/v`, `|q̈|/α` over a trajectory.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LimitRatios {
    pub torque: Vec<f64>,
    pub velocity: Option<Vec<f64>>,
    pub acceleration: Option<Vec<f64>>,
}
