//! The thesis's 4-DOF SCARA (RRRP), SPEC §3: closed-form kinematics and Lagrange dynamics.

use nalgebra::{Matrix4, Vector4};

use super::{JointInfo, JointKind, Robot, ToolKinematics, ToolPose};
use crate::error::{check_finite, check_positive, Error, Result};

/// SCARA parameters; [`ScaraParams::default`] is the seed SCARA of SPEC §3.
#[derive(Debug, Clone, PartialEq)]
pub struct ScaraParams {
    /// Link lengths `L₁, L₂` (m).
    pub lengths: [f64; 2],
    /// Height `l₀` of the tool at `θ₄ = 0` (m).
    pub l0: f64,
    /// Masses `m₁ … m₄` (kg).
    pub masses: [f64; 4],
    /// Inertias `I₁ … I₄` about the vertical axis through each COM (kg·m²).
    pub inertias: [f64; 4],
    /// Gravity magnitude (m/s²), acting along −z.
    pub gravity: f64,
    /// Elbow branch σ = ±1 of the inverse kinematics.
    pub elbow: f64,
    /// Range of the prismatic joint θ₄ (m).
    pub stroke: (f64, f64),
    /// Effort limits of the model (N·m, N), used where a problem gives none.
    pub effort: [f64; 4],
}

impl Default for ScaraParams {
    fn default() -> Self {
        let lengths = [0.3, 0.2];
        let masses = [2.0, 1.5, 0.3, 0.5];
        ScaraParams {
            lengths,
            l0: 0.1,
            masses,
            inertias: Self::default_inertias(lengths, masses),
            gravity: 9.81,
            elbow: 1.0,
            stroke: (-0.1, 0.2),
            effort: [8.0, 4.0, 1.0, 15.0],
        }
    }
}

impl ScaraParams {
    /// SPEC defaults for the inertias: slender rods for links 1–2, fixed small values for 3–4.
    pub fn default_inertias(lengths: [f64; 2], masses: [f64; 4]) -> [f64; 4] {
        [
            masses[0] * lengths[0] * lengths[0] / 12.0,
            masses[1] * lengths[1] * lengths[1] / 12.0,
            0.001,
            0.0005,
        ]
    }
}

/// The SCARA model.
#[derive(Debug, Clone)]
pub struct Scara {
    p: ScaraParams,
    /// Lumped inertial constants of SPEC §3: `a₁, a₂, β, I₃₄`.
    a1: f64,
    a2: f64,
    beta: f64,
    i34: f64,
}

impl Scara {
    /// Builds the model, refusing non-physical parameters.
    pub fn new(p: ScaraParams) -> Result<Self> {
        check_positive("robot.lengths", &p.lengths)?;
        check_finite("robot.l0", &[p.l0])?;
        check_positive("robot.masses", &p.masses)?;
        check_positive("robot.inertias", &p.inertias)?;
        check_finite("robot.gravity", &[p.gravity])?;
        if p.gravity < 0.0 {
            return Err(Error::invalid(
                "robot.gravity",
                format!(
                    "is the magnitude of gravity along −z and must be ≥ 0, got {}",
                    p.gravity
                ),
            ));
        }
        if p.elbow != 1.0 && p.elbow != -1.0 {
            return Err(Error::invalid(
                "robot.elbow",
                format!("must be +1 or -1, got {}", p.elbow),
            ));
        }
        check_finite("robot.stroke", &[p.stroke.0, p.stroke.1])?;
        if p.stroke.0 >= p.stroke.1 {
            return Err(Error::invalid(
                "robot.stroke",
                "lower end must be below upper end",
            ));
        }
        let [l1, l2] = p.lengths;
        let [m1, m2, m3, m4] = p.masses;
        let [i1, i2, i3, i4] = p.inertias;
        Ok(Scara {
            a1: (m1 / 4.0 + m2 + m3 + m4) * l1 * l1 + i1,
            a2: (m2 / 4.0 + m3 + m4) * l2 * l2 + i2,
            beta: (m2 / 2.0 + m3 + m4) * l1 * l2,
            i34: i3 + i4,
            p,
        })
    }

    /// The seed SCARA of SPEC §3.
    pub fn seed() -> Self {
        Self::new(ScaraParams::default()).expect("the SPEC defaults are valid")
    }

    /// The parameters of this model.
    pub fn params(&self) -> &ScaraParams {
        &self.p
    }

    /// Mass matrix `M(θ)` of SPEC §3.
    pub fn mass_matrix4(&self, q: &[f64]) -> Matrix4<f64> {
        let c2 = q[1].cos();
        let (a1, a2, b, i34, m4) = (self.a1, self.a2, self.beta, self.i34, self.p.masses[3]);
        Matrix4::new(
            a1 + a2 + i34 + 2.0 * b * c2,
            a2 + i34 + b * c2,
            i34,
            0.0,
            a2 + i34 + b * c2,
            a2 + i34,
            i34,
            0.0,
            i34,
            i34,
            i34,
            0.0,
            0.0,
            0.0,
            0.0,
            m4,
        )
    }

    /// Coriolis/centrifugal vector `C(θ, θ̇) θ̇` of SPEC §3.
    pub fn coriolis(&self, q: &[f64], qd: &[f64]) -> Vector4<f64> {
        let bs2 = self.beta * q[1].sin();
        Vector4::new(
            -bs2 * qd[1] * (2.0 * qd[0] + qd[1]),
            bs2 * qd[0] * qd[0],
            0.0,
            0.0,
        )
    }

    /// Gravity vector `G(θ)`.
    pub fn gravity_vector(&self) -> Vector4<f64> {
        Vector4::new(0.0, 0.0, 0.0, self.p.masses[3] * self.p.gravity)
    }
}

impl Robot for Scara {
    fn dof(&self) -> usize {
        4
    }

    fn joints(&self) -> Vec<JointInfo> {
        let revolute = |i: usize| JointInfo {
            name: format!("joint{}", i + 1),
            kind: JointKind::Revolute,
            position: None,
            effort: Some(self.p.effort[i]),
            velocity: None,
        };
        vec![
            revolute(0),
            revolute(1),
            revolute(2),
            JointInfo {
                name: "joint4".into(),
                kind: JointKind::Prismatic,
                position: Some(self.p.stroke),
                effort: Some(self.p.effort[3]),
                velocity: None,
            },
        ]
    }

    fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        let t = self.mass_matrix4(q) * Vector4::from_column_slice(qdd)
            + self.coriolis(q, qd)
            + self.gravity_vector();
        tau.copy_from_slice(t.as_slice());
    }

    fn mass_matrix(&self, q: &[f64]) -> nalgebra::DMatrix<f64> {
        let m = self.mass_matrix4(q);
        nalgebra::DMatrix::from_fn(4, 4, |i, j| m[(i, j)])
    }

    fn tool_kinematics(&self) -> Option<&dyn ToolKinematics> {
        Some(self)
    }
}

impl ToolKinematics for Scara {
    fn forward_kinematics(&self, q: &Vector4<f64>) -> ToolPose {
        let [l1, l2] = self.p.lengths;
        let (t1, t12) = (q[0], q[0] + q[1]);
        Vector4::new(
            -l1 * t1.sin() - l2 * t12.sin(),
            l1 * t1.cos() + l2 * t12.cos(),
            self.p.l0 + q[3],
            q[0] + q[1] + q[2],
        )
    }

    fn jacobian(&self, q: &Vector4<f64>) -> Matrix4<f64> {
        let [l1, l2] = self.p.lengths;
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        Matrix4::new(
            -l1 * c1 - l2 * c12,
            -l2 * c12,
            0.0,
            0.0,
            -l1 * s1 - l2 * s12,
            -l2 * s12,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            1.0,
            1.0,
            1.0,
            1.0,
            0.0,
        )
    }

    fn jacobian_dot_qdot(&self, q: &Vector4<f64>, qd: &Vector4<f64>) -> Vector4<f64> {
        let [l1, l2] = self.p.lengths;
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let (w1, w12) = (qd[0], qd[0] + qd[1]);
        Vector4::new(
            l1 * s1 * w1 * w1 + l2 * s12 * w12 * w12,
            -l1 * c1 * w1 * w1 - l2 * c12 * w12 * w12,
            0.0,
            0.0,
        )
    }

    fn inverse_kinematics(&self, pose: &ToolPose) -> std::result::Result<Vector4<f64>, String> {
        let [l1, l2] = self.p.lengths;
        let (x, y, z, yaw) = (pose[0], pose[1], pose[2], pose[3]);
        let r2 = x * x + y * y;
        let c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if !c2.is_finite() || c2.abs() > 1.0 + 1e-12 {
            return Err(format!(
                "its horizontal distance from the base axis, {:.4} m, is outside the arm's reach [{:.4}, {:.4}] m (L₁ = {l1}, L₂ = {l2})",
                r2.sqrt(),
                (l1 - l2).abs(),
                l1 + l2
            ));
        }
        let t4 = z - self.p.l0;
        let (lo, hi) = self.p.stroke;
        if t4 < lo - 1e-12 || t4 > hi + 1e-12 {
            return Err(format!(
                "its height needs θ₄ = {t4:.4} m, outside the prismatic stroke [{lo}, {hi}] m (z must lie in [{:.4}, {:.4}])",
                self.p.l0 + lo,
                self.p.l0 + hi
            ));
        }
        let t2 = self.p.elbow * c2.clamp(-1.0, 1.0).acos();
        let t1 = (-x).atan2(y) - (l2 * t2.sin()).atan2(l1 + l2 * t2.cos());
        Ok(Vector4::new(t1, t2, yaw - t1 - t2, t4))
    }

    fn manipulability(&self, q: &Vector4<f64>) -> f64 {
        // det J = ±L₁L₂ sin θ₂, normalised to its largest value.
        q[1].sin().abs()
    }

    fn periodic_joints(&self) -> [bool; 4] {
        [true, true, true, false]
    }
}
