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

/// Path state `(s, ṡ, s̈)` at time `t` within interval k (SPEC §2: exact for linear `b`).
fn state_in_interval(profile: &Profile, times: &[f64], k: usize, t: f64) -> (f64, f64, f64) {
    let tau = (t - times[k]).max(0.0);
    let (v0, a) = (profile.b[k].sqrt(), profile.a[k]);
    let s = profile.s[k] + v0 * tau + 0.5 * a * tau * tau;
    let sd = (v0 + a * tau).max(0.0);
    (s.clamp(profile.s[k], profile.s[k + 1]), sd, a)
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
        let times = profile.times()?;
        let duration = times[times.len() - 1];
        let count = (duration * rate_hz).floor() as usize;
        if count > 50_000_000 {
            return Err(Error::invalid(
                "output.rate_hz",
                format!(
                    "{count} samples for a {duration:.3} s trajectory is too many; lower the rate"
                ),
            ));
        }
        let mut sample_times: Vec<f64> = (0..=count).map(|j| j as f64 / rate_hz).collect();
        if duration - sample_times[count] > 1e-9 {
            sample_times.push(duration);
        }
        let n = robot.dof();
        let mut out = Trajectory {
            dof: n,
            t: Vec::with_capacity(sample_times.len()),
            s: Vec::with_capacity(sample_times.len()),
            sd: Vec::with_capacity(sample_times.len()),
            sdd: Vec::with_capacity(sample_times.len()),
            q: Vec::with_capacity(sample_times.len() * n),
            qd: Vec::with_capacity(sample_times.len() * n),
            qdd: Vec::with_capacity(sample_times.len() * n),
            tau: Vec::with_capacity(sample_times.len() * n),
        };
        let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut qd, mut qdd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut k = 0;
        for &t in &sample_times {
            while k + 1 < profile.a.len() && times[k + 1] <= t {
                k += 1;
            }
            let (s, sd, sdd) = state_in_interval(profile, &times, k, t);
            path.eval(s, &mut q, &mut dq, &mut ddq)?;
            for i in 0..n {
                qd[i] = dq[i] * sd;
                qdd[i] = dq[i] * sdd + ddq[i] * sd * sd;
            }
            robot.inverse_dynamics(&q, &qd, &qdd, &mut tau);
            out.t.push(t);
            out.s.push(s);
            out.sd.push(sd);
            out.sdd.push(sdd);
            out.q.extend_from_slice(&q);
            out.qd.extend_from_slice(&qd);
            out.qdd.extend_from_slice(&qdd);
            out.tau.extend_from_slice(&tau);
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
