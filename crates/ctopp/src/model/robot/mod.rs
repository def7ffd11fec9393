//! Robot models: the one trait the rest of ctopp talks to, and the built-in models.
//!
//! A robot provides inverse dynamics `τ = ID(q, q̇, q̈)`; everything else the solver needs
//! (the path coefficients `m`, `c`, `g` of formulation §1, the mass matrix for simulation) follows
//! from it, with default implementations a model may override with closed forms.
//!
//! Friction: Coulomb `F sign(q̇)` enters `g` (constant along a motion direction); viscous
//! `D q̇` is the one term linear in `ṡ = √b` rather than in `(a, b)`: along the path it is
//! `d(s) ṡ` with `d = D q'`, kept apart from `m, c, g` (see [`viscous_path_coefficient`]).

mod kinematic;
pub mod rates;
pub mod rnea;
mod scara;
mod urdf;
mod xml_depth;

pub use kinematic::{KinematicRobot, MAX_KINEMATIC_JOINTS};
pub use scara::{Scara, ScaraParams};
pub use urdf::{UrdfOptions, UrdfRobot};
pub use xml_depth::{check_xml_depth, MAX_XML_DEPTH};

use nalgebra::{DMatrix, DVector, Matrix4, UnitQuaternion, Vector3, Vector4};

use crate::model::robot::rates::{central_derivative, curve_scale, taylor};

/// Whether a joint rotates (units rad, N·m) or slides (m, N).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Rotates (rad, N·m).
    Revolute,
    /// Slides (m, N).
    Prismatic,
}

/// A tool pose and its first two derivatives in `s`: position `p`, `p'`, `p''`, orientation
/// `R`, and the angular velocity per unit `s` `ω'` (`R' = [ω']× R`, base frame) and its
/// derivative `ω''`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSample {
    /// Tip origin `p` (m).
    pub position: Vector3<f64>,
    /// Tip frame orientation `R`.
    pub rotation: UnitQuaternion<f64>,
    /// `p'`.
    pub dp: Vector3<f64>,
    /// `p''`.
    pub ddp: Vector3<f64>,
    /// `ω'`: `R' = [ω']× R`.
    pub omega: Vector3<f64>,
    /// `ω''`, the derivative of `ω'`.
    pub domega: Vector3<f64>,
}

/// A joint's name, kind and the limits its model carries (any may be absent).
#[derive(Debug, Clone, PartialEq)]
pub struct JointInfo {
    /// The joint's name in the model.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Position range `(lower, upper)`.
    pub position: Option<(f64, f64)>,
    /// Effort (torque or force) limit, symmetric.
    pub effort: Option<f64>,
    /// Velocity limit, symmetric.
    pub velocity: Option<f64>,
}

/// Where a model's link sits on the moving bodies, as a URDF's link frames do.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkPlacement {
    /// The link's name in the model file.
    pub name: String,
    /// The joint (an index into the joints) whose frame the link is fixed in; `None`: the base.
    pub body: Option<usize>,
    /// The link frame's pose in that frame.
    pub offset: nalgebra::Isometry3<f64>,
}

/// A rigid-body robot model.
pub trait Robot: Send + Sync {
    /// Number of joints.
    fn dof(&self) -> usize;

    /// Per-joint name, kind and model limits.
    fn joints(&self) -> Vec<JointInfo>;

    /// Whether the model has dynamics (masses, inertias). A model without ([`KinematicRobot`])
    /// knows no torques: its [`Robot::inverse_dynamics`] gives NaN, and a problem with a
    /// torque-type limit or a torque objective is refused for it.
    fn has_dynamics(&self) -> bool {
        true
    }

    /// Inverse dynamics `τ = M(q) q̈ + C(q, q̇) q̇ + G(q)` (+ Coulomb friction `F sign(q̇)` and
    /// viscous friction `D q̇` where the model has them), written into `tau`. All slices have
    /// length [`Robot::dof`].
    fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]);

    /// Coulomb friction magnitudes per joint, if the model has friction.
    fn coulomb_friction(&self) -> Option<&[f64]> {
        None
    }

    /// Viscous friction coefficients `D` per joint (N·m·s/rad, N·s/m), if the model has any:
    /// [`Robot::inverse_dynamics`] includes `D q̇`.
    fn viscous_friction(&self) -> Option<&[f64]> {
        None
    }

    /// Path coefficients of formulation §1 at a path point: `τ = m s̈ + c ṡ² + g (+ d ṡ)` for `ṡ > 0`,
    /// with `m = M q'`, `c = M q'' + C(q, q') q'`, `g = G(q) + F sign(q')`. The viscous term
    /// `d = D q'` is not among them (see [`viscous_path_coefficient`]).
    ///
    /// The default uses three inverse-dynamics calls; Coulomb friction (constant along the
    /// motion direction) goes into `g`, which keeps the problem convex; the viscous part of
    /// the third call is taken out of `c`.
    fn path_coefficients(
        &self,
        q: &[f64],
        dq: &[f64],
        ddq: &[f64],
        coeffs: &mut PathCoefficients<'_>,
    ) {
        let n = self.dof();
        let stack = [0.0; rnea::MAX_DOF];
        let heap;
        let zeros: &[f64] = if n <= rnea::MAX_DOF {
            &stack[..n]
        } else {
            heap = vec![0.0; n];
            &heap
        };
        self.inverse_dynamics(q, zeros, zeros, coeffs.g);
        self.inverse_dynamics(q, zeros, dq, coeffs.m);
        self.inverse_dynamics(q, dq, ddq, coeffs.c);
        for i in 0..n {
            coeffs.m[i] -= coeffs.g[i];
            coeffs.c[i] -= coeffs.g[i];
        }
        if let Some(friction) = self.coulomb_friction() {
            for i in 0..n {
                let f = friction[i] * sign(dq[i]);
                coeffs.c[i] -= f;
                coeffs.g[i] += f;
            }
        }
        if let Some(viscous) = self.viscous_friction() {
            for i in 0..n {
                coeffs.c[i] -= viscous[i] * dq[i];
            }
        }
    }

    /// `m', c', g'`: the s-derivatives of the path coefficients of `path_coefficients` at a path
    /// point where `q, q', q'', q'''` are given (formulation §8.1). Coulomb friction is constant
    /// along a motion direction, so `g'` is gravity's alone.
    ///
    /// The default differentiates [`Robot::path_coefficients`] along the cubic Taylor polynomial
    /// of the path (exact in principle: the rates depend on nothing beyond `q'''`) by an
    /// eighth-order central difference ([`rates`]), with the Coulomb term taken out at every
    /// stencil point, so a joint turning at the point (`q'ᵢ = 0`) adds no spurious jump. A robot
    /// without dynamics ([`Robot::has_dynamics`] false) gets zeros: it has no torque rows.
    fn path_coefficient_rates(
        &self,
        q: &[f64],
        dq: &[f64],
        ddq: &[f64],
        dddq: &[f64],
        rates: &mut PathCoefficients<'_>,
    ) {
        let n = self.dof();
        let mut out = vec![0.0; 3 * n];
        if self.has_dynamics() {
            let (mut p, mut dp, mut ddp) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let friction = self.coulomb_friction();
            let f = |sigma: f64, v: &mut [f64]| {
                taylor(sigma, [q, dq, ddq, dddq], &mut p, &mut dp, &mut ddp);
                let (m, rest) = v.split_at_mut(n);
                let (c, g) = rest.split_at_mut(n);
                self.path_coefficients(&p, &dp, &ddp, &mut PathCoefficients { m, c, g });
                // `c` has no Coulomb term; `g`'s is constant along a motion direction
                for (i, f) in friction.iter().flat_map(|f| f.iter()).enumerate() {
                    g[i] -= f * sign(dp[i]);
                }
            };
            central_derivative(curve_scale(dq, ddq, dddq), f, &mut out);
        }
        rates.m.copy_from_slice(&out[..n]);
        rates.c.copy_from_slice(&out[n..2 * n]);
        rates.g.copy_from_slice(&out[2 * n..]);
    }

    /// The torque rate `τ̇ = dτ/dt` of the inverse dynamics along a motion with joint positions,
    /// velocities, accelerations and jerks `q, q̇, q̈, q⃛` (viscous friction's `D q̈` included).
    ///
    /// The default differentiates [`Robot::inverse_dynamics`] along the motion's cubic Taylor
    /// polynomial in time as [`Robot::path_coefficient_rates`] does (Coulomb friction, constant
    /// between reversals, taken out at each stencil point). Zeros for a robot without dynamics.
    fn torque_rate(&self, q: &[f64], qd: &[f64], qdd: &[f64], qddd: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        if !self.has_dynamics() {
            return;
        }
        let n = self.dof();
        let (mut p, mut dp, mut ddp) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let friction = self.coulomb_friction();
        let f = |h: f64, tau: &mut [f64]| {
            taylor(h, [q, qd, qdd, qddd], &mut p, &mut dp, &mut ddp);
            self.inverse_dynamics(&p, &dp, &ddp, tau);
            for (i, f) in friction.iter().flat_map(|f| f.iter()).enumerate() {
                tau[i] -= f * sign(dp[i]);
            }
        };
        central_derivative(curve_scale(qd, qdd, qddd), f, out);
    }

    /// Joint-space mass matrix `M(q)`, by default column by column from inverse dynamics.
    fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64> {
        let n = self.dof();
        let zeros = vec![0.0; n];
        let mut gravity = vec![0.0; n];
        self.inverse_dynamics(q, &zeros, &zeros, &mut gravity);
        let mut unit = vec![0.0; n];
        let mut column = vec![0.0; n];
        let mut m = DMatrix::zeros(n, n);
        for j in 0..n {
            unit[j] = 1.0;
            self.inverse_dynamics(q, &zeros, &unit, &mut column);
            unit[j] = 0.0;
            for i in 0..n {
                m[(i, j)] = column[i] - gravity[i];
            }
        }
        m
    }

    /// Bias forces `h(q, q̇) = C(q, q̇) q̇ + G(q)` (+ friction), the torque at zero acceleration.
    fn bias_forces(&self, q: &[f64], qd: &[f64]) -> DVector<f64> {
        let n = self.dof();
        let zeros = vec![0.0; n];
        let mut h = vec![0.0; n];
        self.inverse_dynamics(q, qd, &zeros, &mut h);
        DVector::from_vec(h)
    }

    /// Joint-frame origins at `q` in the base frame (m): the base first, then each joint's
    /// frame, the tool last; for drawing the arm as segments. `None` for models without
    /// kinematics, or when `q` does not have [`Robot::dof`] values.
    fn frame_origins(&self, _q: &[f64]) -> Option<Vec<[f64; 3]>> {
        None
    }

    /// The file the model was read from (a URDF), for front ends that draw its meshes.
    fn source_file(&self) -> Option<&std::path::Path> {
        None
    }

    /// Every link the model places ([`Robot::link_poses`]), by name and where it hangs; empty
    /// for models without links of their own (the built-in robots).
    fn links(&self) -> &[LinkPlacement] {
        &[]
    }

    /// The pose of each of [`Robot::links`] at `q` in the base frame, in that order (for drawing
    /// meshes); `None` when `q` does not have [`Robot::dof`] values.
    fn link_poses(&self, _q: &[f64]) -> Option<Vec<nalgebra::Isometry3<f64>>> {
        None
    }

    /// The robot's tool kinematics in position + yaw, for models that have them.
    fn tool_kinematics(&self) -> Option<&dyn ToolKinematics> {
        None
    }

    /// Tool pose and its `s`-derivatives at a path point `(q, q', q'')`: position, `p'`, `p''`,
    /// orientation, angular velocity per unit `s` `ω'` and `ω''` (base frame), for robots with
    /// tool kinematics (tool-space limits and outputs). The default uses
    /// [`Robot::tool_kinematics`] (position + yaw, the tool turning about the base z axis).
    fn tool_motion(&self, q: &[f64], dq: &[f64], ddq: &[f64]) -> Option<PoseSample> {
        let kin = self.tool_kinematics()?;
        let (q, dq, ddq) = (
            Vector4::from_column_slice(q),
            Vector4::from_column_slice(dq),
            Vector4::from_column_slice(ddq),
        );
        let pose = kin.forward_kinematics(&q);
        let jac = kin.jacobian(&q);
        let d = jac * dq;
        let dd = jac * ddq + kin.jacobian_dot_qdot(&q, &dq);
        Some(PoseSample {
            position: pose.xyz(),
            rotation: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), pose[3]),
            dp: d.xyz(),
            ddp: dd.xyz(),
            omega: Vector3::z() * d[3],
            domega: Vector3::z() * dd[3],
        })
    }
}

/// Mutable views of the three path coefficient vectors at one path point.
pub struct PathCoefficients<'a> {
    /// Coefficient of `s̈`: `M q'`.
    pub m: &'a mut [f64],
    /// Coefficient of `ṡ²`: `M q'' + C(q, q') q'`.
    pub c: &'a mut [f64],
    /// Speed-independent load: gravity and Coulomb friction.
    pub g: &'a mut [f64],
}

/// A tool pose in position + yaw: `(x, y, z, yaw)`.
pub type ToolPose = Vector4<f64>;

/// Why inverse kinematics has no solution for a pose (which limit of the workspace it leaves).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{why}")]
pub struct OutOfReach {
    /// The workspace bound the pose violates, with the numbers.
    pub why: String,
}

/// Kinematics of a 4-DOF robot whose task is tool position and yaw (a SCARA): FK, IK,
/// the task Jacobian and `J̇ q̇`, used to map a tool path to a joint path (formulation §3).
pub trait ToolKinematics: Send + Sync {
    /// Tool pose `(x, y, z, yaw)` at joint position `q`.
    fn forward_kinematics(&self, q: &Vector4<f64>) -> ToolPose;
    /// Task Jacobian `∂(x, y, z, yaw)/∂q`.
    fn jacobian(&self, q: &Vector4<f64>) -> Matrix4<f64>;
    /// `J̇(q, q̇) q̇`, the velocity-product term of the task acceleration.
    fn jacobian_dot_qdot(&self, q: &Vector4<f64>, qd: &Vector4<f64>) -> Vector4<f64>;
    /// Joint position reaching `pose`; the error says why a pose is unreachable.
    fn inverse_kinematics(&self, pose: &ToolPose) -> std::result::Result<Vector4<f64>, OutOfReach>;
    /// A measure in `[0, 1]` of distance from singularity at `q` (0 = singular).
    fn manipulability(&self, q: &Vector4<f64>) -> f64;
    /// The periodic joints, whose values may be shifted by 2π without changing the pose.
    fn periodic_joints(&self) -> [bool; 4];

    /// Joint velocity and acceleration along a tool path through `q` with tool-pose derivatives
    /// `x'`, `x''`: `q' = J⁻¹ x'`, `q'' = J⁻¹ (x'' − J̇(q, q') q')`; `None` where `J` cannot be
    /// inverted. The default factors [`ToolKinematics::jacobian`] (LU); models may override it
    /// with a closed form.
    fn joint_derivatives(
        &self,
        q: &Vector4<f64>,
        d: &Vector4<f64>,
        dd: &Vector4<f64>,
    ) -> Option<(Vector4<f64>, Vector4<f64>)> {
        let lu = self.jacobian(q).lu();
        let dq = lu.solve(d)?;
        let ddq = lu.solve(&(dd - self.jacobian_dot_qdot(q, &dq)))?;
        Some((dq, ddq))
    }

    /// `x''' − J q'''` along a joint curve through `q` with `q'`, `q''`: the terms
    /// `2 J̇ q'' + J̈ q'` of the tool path's third derivative that do not involve `q'''`
    /// (formulation §8.1: one more s-derivative of `x'' = J q'' + J̇ q'`). The default is the
    /// third derivative at 0 of the forward kinematics along `p(σ) = q + σq' + σ²q''/2` (whose
    /// `q'''` is 0), an eighth-order central difference of its exact second derivative
    /// `J(p) p'' + J̇(p, p') p'`; models may override it with a closed form.
    fn jacobian_third_terms(
        &self,
        q: &Vector4<f64>,
        dq: &Vector4<f64>,
        ddq: &Vector4<f64>,
    ) -> Vector4<f64> {
        let zero = [0.0; 4];
        let (mut p, mut dp, mut ddp) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        let curve = [q.as_slice(), dq.as_slice(), ddq.as_slice(), &zero];
        let second = |sigma: f64, out: &mut [f64]| {
            taylor(sigma, curve, &mut p, &mut dp, &mut ddp);
            let (p, dp, ddp) = (Vector4::from(p), Vector4::from(dp), Vector4::from(ddp));
            let x2 = self.jacobian(&p) * ddp + self.jacobian_dot_qdot(&p, &dp);
            out.copy_from_slice(x2.as_slice());
        };
        let mut out = [0.0; 4];
        central_derivative(curve_scale(curve[1], curve[2], &zero), second, &mut out);
        Vector4::from(out)
    }

    /// `q''' = J⁻¹ (x''' − (2 J̇ q'' + J̈ q'))` along a tool path through `q` with `q'`, `q''`
    /// and tool-pose third derivative `x'''`; `None` where `J` cannot be inverted.
    fn joint_third_derivative(
        &self,
        q: &Vector4<f64>,
        dq: &Vector4<f64>,
        ddq: &Vector4<f64>,
        ddd: &Vector4<f64>,
    ) -> Option<Vector4<f64>> {
        let rest = ddd - self.jacobian_third_terms(q, dq, ddq);
        self.jacobian(q).lu().solve(&rest)
    }
}

/// The viscous path coefficient `d = D q'` of `τ = m s̈ + c ṡ² + g + d ṡ`, written into `d`;
/// `false` (and `d` untouched) when the robot has no viscous friction.
pub fn viscous_path_coefficient(robot: &dyn Robot, dq: &[f64], d: &mut [f64]) -> bool {
    let Some(viscous) = robot.viscous_friction() else {
        return false;
    };
    for ((d, v), dq) in d.iter_mut().zip(viscous).zip(dq) {
        *d = v * dq;
    }
    true
}

/// Checks a viscous friction vector: one finite coefficient ≥ 0 per joint.
pub(crate) fn check_viscous(field: &str, viscous: &[f64], dof: usize) -> crate::error::Result<()> {
    crate::error::check_len(field, viscous, dof)?;
    crate::error::check_finite(field, viscous)?;
    if let Some(i) = viscous.iter().position(|v| *v < 0.0) {
        return Err(crate::error::Error::invalid(
            format!("{field}[{i}]"),
            format!(
                "a viscous friction coefficient must be ≥ 0, got {}",
                viscous[i]
            ),
        ));
    }
    Ok(())
}

/// Sign with `sign(0) = 0`, as friction uses it.
pub(crate) fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}
