//! Tool angular speed limit `‖ω‖ ≤ w` of the tip frame, for robots with tool kinematics: with
//! `ω = ω' ṡ`, a cap `b_k ≤ w² / ‖ω'(s_k)‖²` at every grid point (exact for every solver).

use std::fmt;
use std::sync::Arc;

use super::{Constraint, State, Tightening};
use crate::error::LimitKind;
use crate::robot::Robot;
use crate::samples::PathSamples;

/// `‖ω‖ ≤ w` (rad/s) for the tip frame of `robot`'s tool.
#[derive(Clone)]
pub struct ToolAngularSpeed {
    robot: Arc<dyn Robot>,
    max: f64,
}

impl ToolAngularSpeed {
    /// The limit `max > 0` on `robot`'s tool angular speed.
    pub fn new(robot: Arc<dyn Robot>, max: f64) -> Self {
        ToolAngularSpeed { robot, max }
    }
}

impl fmt::Debug for ToolAngularSpeed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ToolAngularSpeed")
            .field("max", &self.max)
            .finish()
    }
}

impl Constraint for ToolAngularSpeed {
    fn kind(&self) -> LimitKind {
        LimitKind::ToolAngularSpeed
    }

    fn components(&self) -> usize {
        1
    }

    fn tightening(&self) -> Tightening {
        Tightening::SpeedCap
    }

    fn speed_cap(&self, samples: &PathSamples, k: usize) -> Option<(f64, usize)> {
        let m = self
            .robot
            .tool_motion(samples.q.at(k), samples.dq.at(k), samples.ddq.at(k))?;
        let rate = m.omega.norm_squared();
        (rate > 0.0).then(|| (self.max * self.max / rate, 0))
    }

    /// `‖ω‖` from the tool motion at `(q, q̇, q̈)`.
    fn values(&self, state: &State<'_>, out: &mut [f64]) {
        out[0] = self
            .robot
            .tool_motion(state.q, state.qd, state.qdd)
            .map_or(0.0, |m| m.omega.norm());
    }

    fn bounds(&self, _i: usize) -> (f64, f64) {
        (-self.max, self.max)
    }

    fn component_name(&self, _i: usize) -> String {
        "the tool".into()
    }
}
