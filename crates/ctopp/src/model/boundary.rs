//! The path speeds (and, with jerk limits, the path accelerations) at the two ends of the motion.

use crate::error::{Error, Result};

/// Path speeds `ṡ` at the two ends (usually zero: start and stop at rest).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Boundary {
    /// `ṡ` at `s = 0`.
    pub start_speed: f64,
    /// `ṡ` at `s = 1`.
    pub end_speed: f64,
    /// `s̈` at `s = 0` with a third-order limit (formulation §8.2): `None` is 0 from rest and
    /// free otherwise; a value needs `start_speed > 0`.
    pub start_acceleration: Option<f64>,
    /// `s̈` at `s = 1`, as `start_acceleration`.
    pub end_acceleration: Option<f64>,
}

impl Boundary {
    /// Checks both speeds are finite and ≥ 0.
    pub fn validate(&self) -> Result<()> {
        for (field, v) in [
            ("boundary.start_speed", self.start_speed),
            ("boundary.end_speed", self.end_speed),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(Error::invalid(
                    field,
                    format!("is a path speed ṡ and must be finite and ≥ 0, got {v}"),
                ));
            }
        }
        for (field, a) in [
            ("boundary.start_acceleration", self.start_acceleration),
            ("boundary.end_acceleration", self.end_acceleration),
        ] {
            if let Some(a) = a.filter(|a| !a.is_finite()) {
                return Err(Error::invalid(
                    field,
                    format!("must be a finite s̈, got {a}"),
                ));
            }
        }
        Ok(())
    }
}
