//! The objective of SPEC §1–2 evaluated on a profile: one formula for every solver.

use crate::error::Result;
use crate::problem::{Limits, Objective};
use crate::profile::Profile;
use crate::samples::PathSamples;

/// The three terms of the objective and their weighted sum.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ObjectiveTerms {
    /// `T = Σ Δt_k` (s).
    pub duration: f64,
    /// `Σ_k Δt_k Σᵢ τ_ik²/τ̄ᵢ²` (s).
    pub energy: f64,
    /// `Σ_{k≥1} Σᵢ |τ_ik − τ_i,k−1| / τ̄ᵢ`.
    pub variation: f64,
    /// `T + γ₁·energy + γ₂·variation`.
    pub total: f64,
}

/// Midpoint torques `τ_k = m a_k + c b̂_k + g (+ d √b̂_k)` of the profile, row-major.
pub fn midpoint_torques(profile: &Profile, samples: &PathSamples) -> Vec<f64> {
    let n = samples.dof;
    let mut tau = vec![0.0; samples.m.len()];
    for k in 0..samples.intervals() {
        let b_mid = 0.5 * (profile.b[k] + profile.b[k + 1]);
        for i in 0..n {
            let j = k * n + i;
            tau[j] = samples.m[j] * profile.a[k] + samples.c[j] * b_mid + samples.g[j];
        }
        if let Some(d) = &samples.d {
            let sd_mid = b_mid.max(0.0).sqrt();
            for j in k * n..(k + 1) * n {
                tau[j] += d[j] * sd_mid;
            }
        }
    }
    tau
}

/// Evaluates the objective of SPEC §2 on `profile`.
pub fn evaluate(
    profile: &Profile,
    samples: &PathSamples,
    objective: &Objective,
    limits: &Limits,
) -> Result<ObjectiveTerms> {
    let n = samples.dof;
    let scale = objective.scale(limits);
    let dt = profile.interval_times()?;
    let tau = midpoint_torques(profile, samples);
    let duration: f64 = dt.iter().sum();
    let mut energy = 0.0;
    let mut variation = 0.0;
    for k in 0..samples.intervals() {
        for i in 0..n {
            let t = tau[k * n + i] / scale[i];
            energy += dt[k] * t * t;
            if k > 0 {
                variation += (tau[k * n + i] - tau[(k - 1) * n + i]).abs() / scale[i];
            }
        }
    }
    Ok(ObjectiveTerms {
        duration,
        energy,
        variation,
        total: duration + objective.energy * energy + objective.torque_variation * variation,
    })
}
