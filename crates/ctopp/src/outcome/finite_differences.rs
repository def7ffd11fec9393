//! TEMPORARY stand-in (replaced by the trust branch's version at merge).

use crate::model::problem::JointRange;
use crate::series::JointSeries;

/// Largest use per joint by backward differences of positions every `h` seconds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DifferenceRatios {
    /// Velocity.
    pub velocity: Vec<f64>,
    /// Acceleration.
    pub acceleration: Vec<f64>,
    /// Jerk.
    pub jerk: Vec<f64>,
}

/// See the struct.
pub fn difference_ratios(
    q: &JointSeries,
    h: f64,
    velocity: Option<&JointRange>,
    acceleration: Option<&JointRange>,
    jerk: Option<&[f64]>,
) -> DifferenceRatios {
    let m = q.len();
    let n = if m > 0 { q.at(0).len() } else { 0 };
    let at = |j: isize, i: usize| q.at(j.clamp(0, m as isize - 1) as usize)[i];
    let mut out = DifferenceRatios {
        velocity: vec![0.0; if velocity.is_some() { n } else { 0 }],
        acceleration: vec![0.0; if acceleration.is_some() { n } else { 0 }],
        jerk: vec![0.0; if jerk.is_some() { n } else { 0 }],
    };
    for j in 0..(m as isize + 3) {
        for i in 0..n {
            let d1 = (at(j, i) - at(j - 1, i)) / h;
            let d2 = (at(j, i) - 2.0 * at(j - 1, i) + at(j - 2, i)) / (h * h);
            let d3 =
                (at(j, i) - 3.0 * at(j - 1, i) + 3.0 * at(j - 2, i) - at(j - 3, i)) / (h * h * h);
            if let Some(v) = velocity {
                out.velocity[i] = out.velocity[i].max(crate::discrete::constraints::range_ratio(
                    d1, v.min[i], v.max[i],
                ));
            }
            if let Some(a) = acceleration {
                out.acceleration[i] = out.acceleration[i].max(
                    crate::discrete::constraints::range_ratio(d2, a.min[i], a.max[i]),
                );
            }
            if let Some(l) = jerk {
                out.jerk[i] = out.jerk[i].max(d3.abs() / l[i]);
            }
        }
    }
    out
}
