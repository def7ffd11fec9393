//! Paths: the geometry `q(s)`, `q'(s)`, `q''(s)` (and `q'''(s)` on either [`Side`]) for
//! `s ∈ [0, 1]`.
//!
//! A [`JointPath`] is what the solver consumes. A tool path ([`ToolPath`]: position and yaw)
//! becomes a joint path through the robot's inverse kinematics ([`IkPath`]); a tool pose path
//! with orientation ([`PosePath`]) through a URDF chain's numerical IK ([`ChainIkPath`]).

mod chain_ik;
pub mod features;
mod ik;
mod pose;
pub mod position_limits;
pub mod quintic;
mod spline;
pub mod spline_fit;
mod tool;
pub mod waypoints;

pub use chain_ik::{ChainIkOptions, ChainIkPath, IkTask, LimitExcursion};
pub use features::{FeatureKind, PathFeature};
pub use ik::IkPath;
pub use pose::{rotation_rpy, rpy_rotation, CartesianPath, PosePath, Slerp};
pub use position_limits::{LimitPolicy, PositionViolation};
pub use spline::JointSplinePath;
pub use spline_fit::{chord_knots, SplineEnds, SplineKind};
pub use tool::{EllipticArc, Line, ToolPath, ToolSample};

use crate::error::{Error, Result};

/// Which side of a point a one-sided derivative is taken on (they differ at a spline knot).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The limit from below (`s⁻`).
    Before,
    /// The limit from above (`s⁺`).
    After,
}

/// A joint-space path with its first two derivatives in `s` (and a third where it has one).
pub trait JointPath: Send + Sync {
    /// Number of joints.
    fn dof(&self) -> usize;

    /// Writes `q(s)`, `q'(s)`, `q''(s)` into the three slices (each of length `dof`).
    /// Fails where the path is not defined at `s` (an unreachable or singular point).
    fn eval(&self, s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) -> Result<()>;

    /// `q, q', q''` as `s` is approached from below (`s⁻`): at a knot of a Hermite spline `q''`
    /// jumps, and the interval ending there sees this side. By default [`JointPath::eval`]
    /// (a path as smooth at `s` from both sides).
    fn eval_before(&self, s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) -> Result<()> {
        self.eval(s, q, dq, ddq)
    }

    /// A short name of the path kind for messages ("a joint spline", "a SCARA tool path", ...).
    fn kind_name(&self) -> &'static str {
        "this path"
    }

    /// `q'''(s)` on `side` of `s` (at a point that is not a knot both sides agree). By default an
    /// `Error::invalid("path", ...)` that names `kind_name()` and says jerk and torque-rate limits
    /// need a path with a third derivative.
    fn third_derivative(&self, s: f64, side: Side, dddq: &mut [f64]) -> Result<()> {
        let _ = (s, side, dddq);
        Err(no_third_derivative(
            self.kind_name(),
            "a joint spline (kind = \"waypoints\", cubic or quintic) or one of ctopp's tool paths",
        ))
    }

    /// Path parameters inside `(0, 1)` where the path is less smooth than elsewhere (a joint
    /// spline's knots, where `q'''` jumps and so the torque has a kink): the default mode puts
    /// grid points there, where the exact values are checked. None by default.
    fn breakpoints(&self) -> Vec<f64> {
        Vec::new()
    }

    /// What the grid must see before the first solve ([`PathFeature`], formulation §2.6), in
    /// order of `s`: by default the [`breakpoints`](JointPath::breakpoints) as kinks; joint
    /// splines add their knots and each joint's turning points.
    fn features(&self) -> Vec<PathFeature> {
        features::kinks(&self.breakpoints())
    }

    /// The tool path behind this joint path, if any (for plots of tool pose).
    fn tool_path(&self) -> Option<&dyn ToolPath> {
        None
    }

    /// The tool pose path behind this joint path, if any (URDF Cartesian paths).
    fn pose_path(&self) -> Option<&dyn PosePath> {
        None
    }
}

/// The error of a path kind without `q'''`: jerk and torque-rate limits need one; `instead`
/// says which path to use.
pub fn no_third_derivative(kind: &str, instead: &str) -> Error {
    Error::invalid(
        "path",
        format!("{kind} has no third derivative q''', which jerk and torque-rate limits need: use {instead}, or drop the jerk and torque_rate limits"),
    )
}
