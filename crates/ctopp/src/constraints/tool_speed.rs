//! Tool speed limit `‖ṗ‖ ≤ v` of the tip origin, for robots with tool kinematics: with
//! `ṗ = p' ṡ`, a cap `b_k ≤ v² / ‖p'(s_k)‖²` at every grid point (exact for every solver).

use std::fmt;
use std::sync::Arc;

use super::{Constraint, State, Tightening};
use crate::error::LimitKind;
use crate::robot::Robot;
use crate::samples::PathSamples;

/// `‖ṗ‖ ≤ v` (m/s) for the tip origin of `robot`'s tool.
#[derive(Clone)]
pub struct ToolSpeed {
    robot: Arc<dyn Robot>,
    max: f64,
}

impl ToolSpeed {
    /// The limit `max > 0` on `robot`'s tool speed.
    pub fn new(robot: Arc<dyn Robot>, max: f64) -> Self {
        ToolSpeed { robot, max }
    }
}

impl fmt::Debug for ToolSpeed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ToolSpeed").field("max", &self.max).finish()
    }
}

impl Constraint for ToolSpeed {
    fn kind(&self) -> LimitKind {
        LimitKind::ToolSpeed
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
        let rate = m.dp.norm_squared();
        (rate > 0.0).then(|| (self.max * self.max / rate, 0))
    }

    /// `‖ṗ‖` from the tool motion at `(q, q̇, q̈)`.
    fn values(&self, state: &State<'_>, out: &mut [f64]) {
        out[0] = self
            .robot
            .tool_motion(state.q, state.qd, state.qdd)
            .map_or(0.0, |m| m.dp.norm());
    }

    fn bounds(&self, _i: usize) -> (f64, f64) {
        (-self.max, self.max)
    }

    fn component_name(&self, _i: usize) -> String {
        "the tool".into()
    }
}
