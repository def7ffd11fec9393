//! The thesis's 4-DOF SCARA (RRRP), formulation §3: closed-form kinematics and Lagrange dynamics.

use nalgebra::{Matrix4, Vector4};

use super::{JointInfo, JointKind, OutOfReach, PathCoefficients, Robot, ToolKinematics, ToolPose};
use crate::error::{check_finite, check_positive, Error, Result};

/// SCARA parameters; [`ScaraParams::default`] is the seed SCARA of formulation §3.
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
    /// Viscous friction `D` per joint (N·m·s/rad, N·s/m): `τ` gains `D q̇`. Default none.
    pub viscous: [f64; 4],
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
            viscous: [0.0; 4],
        }
    }
}

impl ScaraParams {
    /// formulation defaults for the inertias: slender rods for links 1–2, fixed small values for 3–4.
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
    /// Lumped inertial constants of formulation §3: `a₁, a₂, β, I₃₄`.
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
        super::check_viscous("robot.viscous", &p.viscous, 4)?;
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

    /// The seed SCARA of formulation §3.
    pub fn seed() -> Self {
        Self::new(ScaraParams::default()).expect("the formulation defaults are valid")
    }

    /// The parameters of this model.
    pub fn params(&self) -> &ScaraParams {
        &self.p
    }

    /// Mass matrix `M(θ)` of formulation §3.
    pub fn mass_matrix4(&self, q: &[f64]) -> Matrix4<f64> {
        self.mass_matrix_at(q[1].cos())
    }

    /// `M` as a function of `cos θ₂`.
    fn mass_matrix_at(&self, c2: f64) -> Matrix4<f64> {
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

    /// Coriolis/centrifugal vector `C(θ, θ̇) θ̇` of formulation §3.
    pub fn coriolis(&self, q: &[f64], qd: &[f64]) -> Vector4<f64> {
        self.coriolis_at(q[1].sin(), qd)
    }

    /// `C(θ, θ̇) θ̇` as a function of `sin θ₂`.
    fn coriolis_at(&self, s2: f64, qd: &[f64]) -> Vector4<f64> {
        let bs2 = self.beta * s2;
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
            + self.gravity_vector()
            + Vector4::from(self.p.viscous).component_mul(&Vector4::from_column_slice(qd));
        tau.copy_from_slice(t.as_slice());
    }

    fn viscous_friction(&self) -> Option<&[f64]> {
        self.p
            .viscous
            .iter()
            .any(|v| *v > 0.0)
            .then_some(&self.p.viscous[..])
    }

    /// Closed form of formulation §1: `m = M q'`, `c = M q'' + C(q, q') q'`, `g = G`, with one
    /// `sin_cos` of `θ₂` (the trait default makes three inverse-dynamics calls); the viscous
    /// term stays out, as in the default.
    fn path_coefficients(
        &self,
        q: &[f64],
        dq: &[f64],
        ddq: &[f64],
        coeffs: &mut PathCoefficients<'_>,
    ) {
        let (s2, c2) = q[1].sin_cos();
        let mass = self.mass_matrix_at(c2);
        let m = mass * Vector4::from_column_slice(dq);
        let c = mass * Vector4::from_column_slice(ddq) + self.coriolis_at(s2, dq);
        coeffs.m.copy_from_slice(m.as_slice());
        coeffs.c.copy_from_slice(c.as_slice());
        coeffs.g.copy_from_slice(self.gravity_vector().as_slice());
    }

    fn mass_matrix(&self, q: &[f64]) -> nalgebra::DMatrix<f64> {
        let m = self.mass_matrix4(q);
        nalgebra::DMatrix::from_fn(4, 4, |i, j| m[(i, j)])
    }

    fn tool_kinematics(&self) -> Option<&dyn ToolKinematics> {
        Some(self)
    }

    /// Base, shoulder (joint 1 at height `l₀`), elbow (joint 2), wrist (joints 3 and 4, the
    /// top of the stroke) and the tool at `l₀ + θ₄` (formulation §3).
    fn frame_origins(&self, q: &[f64]) -> Option<Vec<[f64; 3]>> {
        if q.len() != 4 {
            return None;
        }
        let [l1, l2] = self.p.lengths;
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let (ex, ey) = (-l1 * s1, l1 * c1);
        let (wx, wy) = (ex - l2 * s12, ey + l2 * c12);
        let h = self.p.l0;
        Some(vec![
            [0.0, 0.0, 0.0],
            [0.0, 0.0, h],
            [ex, ey, h],
            [wx, wy, h],
            [wx, wy, h + q[3]],
        ])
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

    fn inverse_kinematics(&self, pose: &ToolPose) -> std::result::Result<Vector4<f64>, OutOfReach> {
        let [l1, l2] = self.p.lengths;
        let (x, y, z, yaw) = (pose[0], pose[1], pose[2], pose[3]);
        let r2 = x * x + y * y;
        let c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if !c2.is_finite() || c2.abs() > 1.0 + 1e-12 {
            return Err(OutOfReach { why: format!(
                "its horizontal distance from the base axis, {:.4} m, is outside the arm's reach [{:.4}, {:.4}] m (L₁ = {l1}, L₂ = {l2})",
                r2.sqrt(),
                (l1 - l2).abs(),
                l1 + l2
            ) });
        }
        let t4 = z - self.p.l0;
        let (lo, hi) = self.p.stroke;
        if t4 < lo - 1e-12 || t4 > hi + 1e-12 {
            return Err(OutOfReach { why: format!(
                "its height needs θ₄ = {t4:.4} m, outside the prismatic stroke [{lo}, {hi}] m (z must lie in [{:.4}, {:.4}])",
                self.p.l0 + lo,
                self.p.l0 + hi
            ) });
        }
        // sin θ₂ and cos θ₂ without evaluating them at θ₂ = σ acos c₂.
        let c2 = c2.clamp(-1.0, 1.0);
        let t2 = self.p.elbow * c2.acos();
        let s2 = self.p.elbow * ((1.0 - c2) * (1.0 + c2)).sqrt();
        let t1 = (-x).atan2(y) - (l2 * s2).atan2(l1 + l2 * c2);
        Ok(Vector4::new(t1, t2, yaw - t1 - t2, t4))
    }

    fn manipulability(&self, q: &Vector4<f64>) -> f64 {
        // det J = ±L₁L₂ sin θ₂, normalised to its largest value.
        q[1].sin().abs()
    }

    fn periodic_joints(&self) -> [bool; 4] {
        [true, true, true, false]
    }

    /// Closed form through the block structure of `J`: the planar 2×2 block for `θ₁, θ₂`
    /// (determinant `L₁L₂ sin θ₂`), then `θ₄` from `z` and `θ₃` from the yaw.
    fn joint_derivatives(
        &self,
        q: &Vector4<f64>,
        d: &Vector4<f64>,
        dd: &Vector4<f64>,
    ) -> Option<(Vector4<f64>, Vector4<f64>)> {
        let [l1, l2] = self.p.lengths;
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        // Planar block [[a, b], [c, e]] of J and its determinant L₁L₂ sin θ₂.
        let (a, b) = (-l1 * c1 - l2 * c12, -l2 * c12);
        let (c, e) = (-l1 * s1 - l2 * s12, -l2 * s12);
        let det = l1 * l2 * (c1 * s12 - s1 * c12);
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let solve = |r0: f64, r1: f64, r2: f64, r3: f64| {
            let u1 = (e * r0 - b * r1) / det;
            let u2 = (a * r1 - c * r0) / det;
            Vector4::new(u1, u2, r3 - u1 - u2, r2)
        };
        let dq = solve(d[0], d[1], d[2], d[3]);
        // J̇ q̇ (see `jacobian_dot_qdot`): non-zero in x and y only.
        let (w1, w12) = (dq[0], dq[0] + dq[1]);
        let (w1s, w12s) = (w1 * w1, w12 * w12);
        let jx = l1 * s1 * w1s + l2 * s12 * w12s;
        let jy = -l1 * c1 * w1s - l2 * c12 * w12s;
        let ddq = solve(dd[0] - jx, dd[1] - jy, dd[2], dd[3]);
        Some((dq, ddq))
    }

    /// Closed form: `x = −L₁ sin θ₁ − L₂ sin θ₁₂`, `y = L₁ cos θ₁ + L₂ cos θ₁₂` differentiated
    /// three times (`ω = θ'`, `α = θ''`); `z` and the yaw are linear in `q`, so they add nothing.
    fn jacobian_third_terms(
        &self,
        q: &Vector4<f64>,
        dq: &Vector4<f64>,
        ddq: &Vector4<f64>,
    ) -> Vector4<f64> {
        let [l1, l2] = self.p.lengths;
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let (w1, w12) = (dq[0], dq[0] + dq[1]);
        let (a1, a12) = (ddq[0], ddq[0] + ddq[1]);
        let cube = |l: f64, s: f64, c: f64, w: f64, a: f64| {
            (
                l * (c * w * w * w + 3.0 * s * w * a),
                l * (s * w * w * w - 3.0 * c * w * a),
            )
        };
        let (x1, y1) = cube(l1, s1, c1, w1, a1);
        let (x2, y2) = cube(l2, s12, c12, w12, a12);
        Vector4::new(x1 + x2, y1 + y2, 0.0, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use rand::rngs::StdRng;
    use rand::{RngExt, SeedableRng};

    use super::*;

    /// `n` values uniform in `[-r, r]`.
    fn uniform(rng: &mut StdRng, n: usize, r: f64) -> Vec<f64> {
        (0..n).map(|_| rng.random_range(-r..=r)).collect()
    }

    /// The SCARA seen only through inverse dynamics and the required kinematics: every trait
    /// default (three-call `path_coefficients`, LU `joint_derivatives`) applies.
    struct Generic(Scara);

    impl Robot for Generic {
        fn dof(&self) -> usize {
            4
        }
        fn joints(&self) -> Vec<JointInfo> {
            self.0.joints()
        }
        fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
            self.0.inverse_dynamics(q, qd, qdd, tau)
        }
        fn viscous_friction(&self) -> Option<&[f64]> {
            self.0.viscous_friction()
        }
    }

    impl ToolKinematics for Generic {
        fn forward_kinematics(&self, q: &Vector4<f64>) -> ToolPose {
            self.0.forward_kinematics(q)
        }
        fn jacobian(&self, q: &Vector4<f64>) -> Matrix4<f64> {
            self.0.jacobian(q)
        }
        fn jacobian_dot_qdot(&self, q: &Vector4<f64>, qd: &Vector4<f64>) -> Vector4<f64> {
            self.0.jacobian_dot_qdot(q, qd)
        }
        fn inverse_kinematics(
            &self,
            pose: &ToolPose,
        ) -> std::result::Result<Vector4<f64>, OutOfReach> {
            self.0.inverse_kinematics(pose)
        }
        fn manipulability(&self, q: &Vector4<f64>) -> f64 {
            self.0.manipulability(q)
        }
        fn periodic_joints(&self) -> [bool; 4] {
            self.0.periodic_joints()
        }
    }

    fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
        a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= tol * (1.0 + y.abs()))
    }

    #[test]
    fn closed_form_path_coefficients_equal_the_three_call_default() {
        let damped = || {
            Scara::new(ScaraParams {
                viscous: [0.3, 0.2, 0.05, 1.5],
                ..ScaraParams::default()
            })
            .unwrap()
        };
        let (scara, generic) = (damped(), Generic(damped()));
        let mut rng = StdRng::seed_from_u64(7);
        for _ in 0..200 {
            let (q, dq, ddq) = (
                Vector4::from_vec(uniform(&mut rng, 4, 3.0)),
                Vector4::from_vec(uniform(&mut rng, 4, 3.0)),
                Vector4::from_vec(uniform(&mut rng, 4, 20.0)),
            );
            let mut a = [[0.0; 4]; 3];
            let mut b = [[0.0; 4]; 3];
            for (robot, out) in [
                (&scara as &dyn Robot, &mut a),
                (&generic as &dyn Robot, &mut b),
            ] {
                let [m, c, g] = out;
                robot.path_coefficients(
                    q.as_slice(),
                    dq.as_slice(),
                    ddq.as_slice(),
                    &mut PathCoefficients { m, c, g },
                );
            }
            for k in 0..3 {
                assert!(close(&a[k], &b[k], 1e-12), "{k}: {:?} vs {:?}", a[k], b[k]);
            }
        }
    }

    /// The closed-form `2 J̇ q'' + J̈ q'` against the trait's default (differences of the exact
    /// `J p'' + J̇ p'` along the Taylor curve): agreement to 1e-9 of the scale.
    #[test]
    fn closed_form_third_terms_equal_the_differenced_default() {
        let (scara, generic) = (Scara::seed(), Generic(Scara::seed()));
        let mut rng = StdRng::seed_from_u64(12);
        for _ in 0..200 {
            let (q, dq, ddq) = (
                Vector4::from_vec(uniform(&mut rng, 4, 3.0)),
                Vector4::from_vec(uniform(&mut rng, 4, 3.0)),
                Vector4::from_vec(uniform(&mut rng, 4, 20.0)),
            );
            let (a, b) = (
                scara.jacobian_third_terms(&q, &dq, &ddq),
                generic.jacobian_third_terms(&q, &dq, &ddq),
            );
            let scale = b.amax().max(1.0);
            assert!((a - b).amax() <= 1e-9 * scale, "{a} vs {b}");
        }
    }

    #[test]
    fn closed_form_joint_derivatives_equal_the_lu_default() {
        for elbow in [1.0, -1.0] {
            let p = ScaraParams {
                elbow,
                ..ScaraParams::default()
            };
            let (scara, generic) = (
                Scara::new(p.clone()).unwrap(),
                Generic(Scara::new(p).unwrap()),
            );
            let mut rng = StdRng::seed_from_u64(11);
            for _ in 0..200 {
                let mut q = Vector4::from_vec(uniform(&mut rng, 4, 3.0));
                if q[1].sin().abs() < 0.05 {
                    q[1] += 0.5;
                }
                let (d, dd) = (
                    Vector4::from_vec(uniform(&mut rng, 4, 1.0)),
                    Vector4::from_vec(uniform(&mut rng, 4, 5.0)),
                );
                let (dq_a, ddq_a) = scara.joint_derivatives(&q, &d, &dd).unwrap();
                let (dq_b, ddq_b) = generic.joint_derivatives(&q, &d, &dd).unwrap();
                // Relative to the size of the solution: J⁻¹ amplifies by up to 1/|sin θ₂|.
                let scale = 1.0 + dq_b.amax() + ddq_b.amax();
                assert!((dq_a - dq_b).amax() < 1e-12 * scale, "{dq_a} vs {dq_b}");
                assert!((ddq_a - ddq_b).amax() < 1e-12 * scale, "{ddq_a} vs {ddq_b}");
                // And the closed form inverts J.
                assert!((scara.jacobian(&q) * dq_a - d).amax() < 1e-12 * scale);
            }
        }
    }

    #[test]
    fn joint_derivatives_refuse_the_exact_singularity() {
        let scara = Scara::seed();
        let q = Vector4::new(0.3, 0.0, 0.1, 0.0);
        let d = Vector4::new(0.1, 0.2, 0.3, 0.4);
        assert!(scara.joint_derivatives(&q, &d, &d).is_none());
    }
}
