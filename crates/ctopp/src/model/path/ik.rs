//! Tool path → joint path through inverse kinematics, with exact `q'`, `q''` from the Jacobian:
//! `q' = J⁻¹ x'`, `q'' = J⁻¹ (x'' − J̇ q')` (formulation §3).

use std::f64::consts::PI;
use std::sync::Arc;

use nalgebra::Vector4;

use super::{no_third_derivative, JointPath, Side, ToolPath};
use crate::error::{Error, Result};
use crate::model::robot::{Robot, ToolKinematics};

/// Below this manipulability (|sin θ₂| for the SCARA) the path is refused as singular.
pub const SINGULARITY_THRESHOLD: f64 = 1e-6;

/// Points of the reference used to keep periodic joints on one continuous branch.
const BRANCH_REFERENCE_POINTS: usize = 512;

/// A joint path obtained from a tool path by the robot's inverse kinematics.
pub struct IkPath {
    robot: Arc<dyn Robot>,
    tool: Arc<dyn ToolPath>,
    /// Unwrapped joint positions at a uniform reference grid, to choose the 2π branch at any `s`.
    reference: Vec<Vector4<f64>>,
}

impl IkPath {
    /// Maps `tool` through `robot`'s IK; checks reachability and singularity along the way.
    pub fn new(robot: Arc<dyn Robot>, tool: Arc<dyn ToolPath>) -> Result<Self> {
        let kin = kinematics(robot.as_ref())?;
        let mut reference: Vec<Vector4<f64>> = Vec::with_capacity(BRANCH_REFERENCE_POINTS + 1);
        for i in 0..=BRANCH_REFERENCE_POINTS {
            let s = i as f64 / BRANCH_REFERENCE_POINTS as f64;
            let mut q = solve_ik(kin, tool.as_ref(), s)?;
            if let Some(prev) = reference.last() {
                unwrap_towards(&mut q, prev, kin.periodic_joints());
            }
            reference.push(q);
        }
        Ok(IkPath {
            robot,
            tool,
            reference,
        })
    }

    /// `(q, q', q'')` at `s` on the reference branch, refusing unreachable and singular points.
    fn point(&self, s: f64) -> Result<(Vector4<f64>, Vector4<f64>, Vector4<f64>)> {
        let kin = kinematics(self.robot.as_ref())?;
        let x = self.tool.sample(s);
        let mut q = ik(kin, &x.pose, s)?;
        unwrap_towards(&mut q, &self.reference_at(s), kin.periodic_joints());
        check_singular(kin, &q, s, &x.pose)?;
        let (dq, ddq) = kin
            .joint_derivatives(&q, &x.d, &x.dd)
            .ok_or_else(|| self.singular(s))?;
        Ok((q, dq, ddq))
    }

    fn singular(&self, s: f64) -> Error {
        Error::Singular {
            s,
            point: self.tool.sample(s).pose.into(),
            why: "the Jacobian cannot be inverted".into(),
        }
    }

    fn reference_at(&self, s: f64) -> Vector4<f64> {
        let x = s.clamp(0.0, 1.0) * BRANCH_REFERENCE_POINTS as f64;
        let i = (x.floor() as usize).min(BRANCH_REFERENCE_POINTS - 1);
        let w = x - i as f64;
        self.reference[i] * (1.0 - w) + self.reference[i + 1] * w
    }
}

impl JointPath for IkPath {
    fn kind_name(&self) -> &'static str {
        "a SCARA tool path (position + yaw)"
    }

    fn dof(&self) -> usize {
        4
    }

    fn eval(&self, s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) -> Result<()> {
        let (qv, dqv, ddqv) = self.point(s)?;
        q.copy_from_slice(qv.as_slice());
        dq.copy_from_slice(dqv.as_slice());
        ddq.copy_from_slice(ddqv.as_slice());
        Ok(())
    }

    /// Exact: `q''' = J⁻¹ (x''' − 2 J̇ q'' − J̈ q')` with the tool path's `x'''` (formulation
    /// §8.1); the tool paths are smooth, so both sides agree.
    fn third_derivative(&self, s: f64, _side: Side, dddq: &mut [f64]) -> Result<()> {
        let kin = kinematics(self.robot.as_ref())?;
        let (q, dq, ddq) = self.point(s)?;
        let ddd = self.tool.third_derivative(s).ok_or_else(|| {
            no_third_derivative("this tool path", "a line, circle arc or ellipse")
        })?;
        let out = kin
            .joint_third_derivative(&q, &dq, &ddq, &ddd)
            .ok_or_else(|| self.singular(s))?;
        dddq.copy_from_slice(out.as_slice());
        Ok(())
    }

    fn tool_path(&self) -> Option<&dyn ToolPath> {
        Some(self.tool.as_ref())
    }
}

fn kinematics(robot: &dyn Robot) -> Result<&dyn ToolKinematics> {
    robot.tool_kinematics().ok_or_else(|| {
        Error::invalid(
            "path.kind",
            "this robot has no position+yaw tool kinematics: give a joint-space path instead",
        )
    })
}

/// IK of the tool path at `s`, refusing unreachable and singular points.
fn solve_ik(kin: &dyn ToolKinematics, tool: &dyn ToolPath, s: f64) -> Result<Vector4<f64>> {
    let pose = tool.sample(s).pose;
    let q = ik(kin, &pose, s)?;
    check_singular(kin, &q, s, &pose)?;
    Ok(q)
}

/// IK of `pose` (the path's pose at `s`), refusing unreachable poses.
fn ik(kin: &dyn ToolKinematics, pose: &Vector4<f64>, s: f64) -> Result<Vector4<f64>> {
    kin.inverse_kinematics(pose)
        .map_err(|e| Error::Unreachable {
            s,
            point: (*pose).into(),
            why: e.why,
        })
}

fn check_singular(
    kin: &dyn ToolKinematics,
    q: &Vector4<f64>,
    s: f64,
    pose: &Vector4<f64>,
) -> Result<()> {
    let w = kin.manipulability(q);
    if w < SINGULARITY_THRESHOLD {
        return Err(Error::Singular {
            s,
            point: (*pose).into(),
            why: format!("manipulability {w:.2e} is below {SINGULARITY_THRESHOLD:.0e} at joint position {:?}", q.as_slice()),
        });
    }
    Ok(())
}

/// Shifts periodic joints by multiples of 2π to lie nearest to `reference`.
fn unwrap_towards(q: &mut Vector4<f64>, reference: &Vector4<f64>, periodic: [bool; 4]) {
    for i in 0..4 {
        if periodic[i] {
            q[i] -= 2.0 * PI * ((q[i] - reference[i]) / (2.0 * PI)).round();
        }
    }
}
