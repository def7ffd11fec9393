//! Recursive Newton–Euler inverse dynamics, forward kinematics and the tip Jacobian of a
//! serial chain of revolute and prismatic joints, in body coordinates.
//!
//! Conventions: body `i` is the child link of joint `i` with fixed descendants merged; its frame
//! is the joint frame (URDF: the child link frame). A twist is `(ω, v)` with `v` the velocity of
//! the body-frame origin, both in body coordinates. Nothing here allocates: per-call state
//! lives in stack arrays of [`MAX_DOF`] entries, so calls are reentrant across threads with no
//! thread-local lookup or lock.
//!
//! For the dynamics, [`Chain::new`] re-expresses every body in an *aligned* frame: the joint
//! frame turned by a constant rotation `Aᵢ` so that the joint axis is `z`. A joint's placement
//! in its parent's aligned frame is then `Fᵢ Rz(qᵢ)` with a constant `Fᵢ = Aᵢ₋₁ᵀ Rᵢ⁰ Aᵢ`, the
//! joint's motion subspace is `e_z` and its torque is the `z` component of the body wrench.
//! Forward kinematics and the Jacobian use the URDF frames directly.

use nalgebra::{Isometry3, Matrix3, Matrix6xX, Translation3, Unit, Vector3};

use super::JointKind;

/// Most joints a chain may have (the size of the stack workspace).
pub const MAX_DOF: usize = 16;

/// Mass, centre of mass and rotational inertia about the centre of mass, in some frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyInertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass.
    pub inertia_com: Matrix3<f64>,
}

impl BodyInertia {
    /// No mass.
    pub fn zero() -> Self {
        BodyInertia {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia_com: Matrix3::zeros(),
        }
    }

    /// The same body expressed in a frame where this body's frame has pose `pose`.
    pub fn transformed(&self, pose: &Isometry3<f64>) -> Self {
        let r = pose.rotation.to_rotation_matrix();
        BodyInertia {
            mass: self.mass,
            com: pose.transform_point(&self.com.into()).coords,
            inertia_com: r.matrix() * self.inertia_com * r.matrix().transpose(),
        }
    }

    /// The rigid union of two bodies expressed in the same frame (parallel-axis theorem).
    pub fn merged(&self, other: &BodyInertia) -> Self {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return BodyInertia {
                mass: 0.0,
                com: Vector3::zeros(),
                inertia_com: self.inertia_com + other.inertia_com,
            };
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shift = |b: &BodyInertia| {
            let d = b.com - com;
            b.inertia_com + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * b.mass
        };
        BodyInertia {
            mass,
            com,
            inertia_com: shift(self) + shift(other),
        }
    }
}

/// One joint of the chain and the body it moves.
#[derive(Debug, Clone)]
pub struct ChainJoint {
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Pose of the joint frame at `q = 0` in the parent body's frame.
    pub origin: Isometry3<f64>,
    /// Unit joint axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Inertia of the moved body in the joint frame.
    pub body: BodyInertia,
}

impl ChainJoint {
    /// A joint moving `body` about (revolute) or along (prismatic) `axis`.
    pub fn new(
        kind: JointKind,
        origin: Isometry3<f64>,
        axis: Unit<Vector3<f64>>,
        body: BodyInertia,
    ) -> Self {
        ChainJoint {
            kind,
            origin,
            axis,
            body,
        }
    }
}

/// A joint and its body in aligned frames (joint axis `z`), as the dynamics use them.
#[derive(Debug, Clone)]
struct Link {
    revolute: bool,
    /// `Fᵢ`: the aligned frame at `q = 0` in the parent's aligned frame.
    fixed: Matrix3<f64>,
    /// Origin of the joint frame in the parent's aligned frame.
    pos: Vector3<f64>,
    mass: f64,
    /// First moment `m c` and rotational inertia about the frame origin, aligned frame.
    h: Vector3<f64>,
    i_origin: Matrix3<f64>,
}

/// A serial chain fixed at its base, with a tip frame on the last body.
#[derive(Debug, Clone)]
pub struct Chain {
    joints: Vec<ChainJoint>,
    tip: Isometry3<f64>,
    gravity: Vector3<f64>,
    links: Vec<Link>,
}

/// A rotation taking `e_z` to `axis`, exact (entries 0, ±1) for coordinate axes.
fn aligning_rotation(axis: &Vector3<f64>) -> Matrix3<f64> {
    if *axis == Vector3::z() {
        return Matrix3::identity();
    }
    if *axis == -Vector3::z() {
        return Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0));
    }
    // The coordinate axis least aligned with `axis` gives a well-conditioned perpendicular.
    let least = (0..3)
        .min_by(|&i, &j| axis[i].abs().total_cmp(&axis[j].abs()))
        .unwrap_or(0);
    let x = Vector3::ith(least, 1.0).cross(axis).normalize();
    let y = axis.cross(&x);
    Matrix3::from_columns(&[x, y, *axis])
}

/// Body placements relative to their parents (aligned frames) at one joint position.
struct Placements {
    rot: [Matrix3<f64>; MAX_DOF],
    pos: [Vector3<f64>; MAX_DOF],
}

/// A spatial force `(n, f)`: moment about the frame origin and force.
type Wrench = (Vector3<f64>, Vector3<f64>);

/// `(w.y a, −w.x a, 0)`: the cross product `w × (a e_z)`.
#[inline(always)]
fn cross_z(w: &Vector3<f64>, a: f64) -> Vector3<f64> {
    Vector3::new(w.y * a, -w.x * a, 0.0)
}

impl Chain {
    /// A chain of `joints` (base to tip), the tip frame on the last body (on the base if there
    /// is no joint) and gravity in the base frame; precomputes the aligned frames.
    pub fn new(joints: Vec<ChainJoint>, tip: Isometry3<f64>, gravity: Vector3<f64>) -> Self {
        let mut parent_align = Matrix3::identity();
        let links = joints
            .iter()
            .map(|j| {
                let align = aligning_rotation(&j.axis);
                let rot0 = j.origin.rotation.to_rotation_matrix().into_inner();
                let b = &j.body;
                let com = align.tr_mul(&b.com);
                let inertia_com = align.transpose() * b.inertia_com * align;
                let c = com.cross_matrix();
                let link = Link {
                    revolute: j.kind == JointKind::Revolute,
                    fixed: parent_align.tr_mul(&rot0) * align,
                    pos: parent_align.tr_mul(&j.origin.translation.vector),
                    mass: b.mass,
                    h: com * b.mass,
                    i_origin: inertia_com - c * c * b.mass,
                };
                parent_align = align;
                link
            })
            .collect();
        Chain {
            joints,
            tip,
            gravity,
            links,
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The joints, base to tip.
    pub fn joints(&self) -> &[ChainJoint] {
        &self.joints
    }

    /// Pose of the tip frame in the last body's frame (in the base frame if no joint).
    pub fn tip(&self) -> &Isometry3<f64> {
        &self.tip
    }

    /// Gravity acceleration in the base frame.
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    fn placements(&self, q: &[f64]) -> Placements {
        let mut p = Placements {
            rot: [Matrix3::zeros(); MAX_DOF],
            pos: [Vector3::zeros(); MAX_DOF],
        };
        for (i, link) in self.links.iter().enumerate() {
            let f = &link.fixed;
            if link.revolute {
                // F Rz(q): the first two columns turn, the third (the axis) stays.
                let (s, c) = q[i].sin_cos();
                let (f0, f1) = (f.column(0), f.column(1));
                p.rot[i] =
                    Matrix3::from_columns(&[f0 * c + f1 * s, f1 * c - f0 * s, f.column(2).into()]);
                p.pos[i] = link.pos;
            } else {
                p.rot[i] = *f;
                p.pos[i] = link.pos + f.column(2) * q[i];
            }
        }
        p
    }

    /// `τ = M(q) q̈ + C(q, q̇) q̇ + G(q)` (no friction) into `tau`.
    pub fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        let p = self.placements(q);
        let mut s = Moving::new(-self.gravity);
        let mut wrench = [(Vector3::zeros(), Vector3::zeros()); MAX_DOF];
        for (i, link) in self.links.iter().enumerate() {
            wrench[i] = s.forward(link, &p.rot[i], &p.pos[i], qd[i], qdd[i]);
        }
        backward(&self.links, &p, &wrench, tau);
    }

    /// The three path coefficients `m = M q'`, `c = M q'' + C(q, q') q'`, `g = G(q)`: one
    /// evaluation of the body placements, three sweeps interleaved in one loop (they are
    /// independent, so the CPU overlaps them), the two at rest without velocity terms and the
    /// gravity sweep without angular terms.
    pub fn path_coefficients(
        &self,
        q: &[f64],
        dq: &[f64],
        ddq: &[f64],
        m: &mut [f64],
        c: &mut [f64],
        g: &mut [f64],
    ) {
        let p = self.placements(q);
        let z = Vector3::zeros();
        let (mut wg, mut wm, mut wc) = ([(z, z); MAX_DOF], [(z, z); MAX_DOF], [(z, z); MAX_DOF]);
        // Gravity sweep: at rest with no joint acceleration, only the linear acceleration
        // (−g turned into each body) is non-zero.
        let mut ag = -self.gravity;
        // Mass sweep: at rest, joint accelerations q'.
        let (mut dw, mut dv) = (z, z);
        let mut sc = Moving::new(z);
        for (i, link) in self.links.iter().enumerate() {
            let (rot, r) = (&p.rot[i], &p.pos[i]);
            ag = rot.tr_mul(&ag);
            wg[i] = (link.h.cross(&ag), ag * link.mass);

            dv = rot.tr_mul(&(dv + dw.cross(r)));
            dw = rot.tr_mul(&dw);
            if link.revolute {
                dw.z += dq[i];
            } else {
                dv.z += dq[i];
            }
            wm[i] = link.wrench_at_rest(&dw, &dv);

            wc[i] = sc.forward(link, rot, r, dq[i], ddq[i]);
        }
        backward3(&self.links, &p, [&wg, &wm, &wc], [g, m, c]);
    }

    /// Pose of the tip frame in the base frame.
    pub fn forward_kinematics(&self, q: &[f64]) -> Isometry3<f64> {
        let mut pose = Isometry3::identity();
        for (i, joint) in self.joints.iter().enumerate() {
            pose *= joint_pose(joint, q[i]);
        }
        pose * self.tip
    }

    /// The base origin, every joint frame's origin at `q` and the tip origin, in the base
    /// frame: the chain as a polyline (the last point is [`Chain::forward_kinematics`]'s).
    pub fn frame_origins(&self, q: &[f64]) -> Vec<[f64; 3]> {
        let mut pose = Isometry3::identity();
        let mut origins = Vec::with_capacity(self.dof() + 2);
        origins.push([0.0; 3]);
        for (joint, &qi) in self.joints.iter().zip(q) {
            pose *= joint_pose(joint, qi);
            origins.push(pose.translation.vector.into());
        }
        origins.push((pose * self.tip).translation.vector.into());
        origins
    }

    /// Each joint's frame (the body it moves) at `q` in the base frame, base to tip.
    pub fn body_poses(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        let mut pose = Isometry3::identity();
        self.joints
            .iter()
            .zip(q)
            .map(|(joint, &qi)| {
                pose *= joint_pose(joint, qi);
                pose
            })
            .collect()
    }

    /// Geometric Jacobian of the tip frame, rows `(v, ω)`: linear velocity of the tip origin and
    /// angular velocity, both in base coordinates (Pinocchio's `LOCAL_WORLD_ALIGNED`).
    pub fn jacobian(&self, q: &[f64]) -> Matrix6xX<f64> {
        let n = self.dof();
        let mut axes = [(Vector3::zeros(), Vector3::zeros()); MAX_DOF];
        let mut pose = Isometry3::identity();
        for (i, joint) in self.joints.iter().enumerate() {
            pose *= joint_pose(joint, q[i]);
            axes[i] = (
                pose.rotation * joint.axis.into_inner(),
                pose.translation.vector,
            );
        }
        let tip = (pose * self.tip).translation.vector;
        let mut jac = Matrix6xX::zeros(n);
        for (i, (z, o)) in axes.iter().take(n).enumerate() {
            let (lin, ang) = match self.joints[i].kind {
                JointKind::Revolute => (z.cross(&(tip - o)), *z),
                JointKind::Prismatic => (*z, Vector3::zeros()),
            };
            jac.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
            jac.fixed_view_mut::<3, 1>(3, i).copy_from(&ang);
        }
        jac
    }
}

impl Chain {
    /// Tip pose, geometric Jacobian `J(q)` (rows `(v, ω)` as [`Chain::jacobian`]) and its rate
    /// `J̇ = Σᵢ ∂J/∂qᵢ q̇ᵢ` for the chain moving at `qd`; `J̇ q̇` is the velocity-product part of
    /// the tip's spatial acceleration `(p̈, ω̇) = J q̈ + J̇ q̇`.
    ///
    /// Column `i` of `J` is `(zᵢ × (p − oᵢ), zᵢ)` (revolute) or `(zᵢ, 0)` (prismatic) with `zᵢ`,
    /// `oᵢ` the joint's world axis and origin; its rate follows from `żᵢ = ωᵢ × zᵢ` and the
    /// velocities `ṗ`, `ȯᵢ` of the points, with `ωᵢ` the angular velocity of joint `i`'s frame.
    pub fn jacobian_rate(
        &self,
        q: &[f64],
        qd: &[f64],
    ) -> (Isometry3<f64>, Matrix6xX<f64>, Matrix6xX<f64>) {
        let n = self.dof();
        let z3 = Vector3::zeros();
        let mut axes = [(z3, z3); MAX_DOF];
        let mut pose = Isometry3::identity();
        for (i, joint) in self.joints.iter().enumerate() {
            pose *= joint_pose(joint, q[i]);
            axes[i] = (
                pose.rotation * joint.axis.into_inner(),
                pose.translation.vector,
            );
        }
        let tip_pose = pose * self.tip;
        let tip = tip_pose.translation.vector;
        let revolute = |i: usize| self.joints[i].kind == JointKind::Revolute;
        // Velocity of the world point `x` due to joints `0..upto`.
        let point_velocity = |x: &Vector3<f64>, upto: usize| {
            (0..upto).fold(z3, |v, j| {
                let (z, o) = &axes[j];
                if revolute(j) {
                    v + z.cross(&(x - o)) * qd[j]
                } else {
                    v + z * qd[j]
                }
            })
        };
        let tip_velocity = point_velocity(&tip, n);
        let mut jac = Matrix6xX::zeros(n);
        let mut rate = Matrix6xX::zeros(n);
        let mut omega = z3;
        for i in 0..n {
            let (z, o) = &axes[i];
            let dz = omega.cross(z);
            let (lin, ang, dlin, dang) = if revolute(i) {
                let r = tip - o;
                let dr = tip_velocity - point_velocity(o, i);
                (z.cross(&r), *z, dz.cross(&r) + z.cross(&dr), dz)
            } else {
                (*z, z3, dz, z3)
            };
            jac.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
            jac.fixed_view_mut::<3, 1>(3, i).copy_from(&ang);
            rate.fixed_view_mut::<3, 1>(0, i).copy_from(&dlin);
            rate.fixed_view_mut::<3, 1>(3, i).copy_from(&dang);
            if revolute(i) {
                omega += z * qd[i];
            }
        }
        (tip_pose, jac, rate)
    }

    /// A length scale of the chain: the summed lengths of its joint offsets and the tip offset,
    /// an upper bound of its reach from the first joint (at least 1 mm).
    pub fn reach(&self) -> f64 {
        let offsets: f64 = self
            .joints
            .iter()
            .map(|j| j.origin.translation.vector.norm())
            .sum();
        (offsets + self.tip.translation.vector.norm()).max(1e-3)
    }
}

impl Link {
    /// `I a` for the body at rest with acceleration `(dw, dv)`.
    #[inline(always)]
    fn wrench_at_rest(&self, dw: &Vector3<f64>, dv: &Vector3<f64>) -> Wrench {
        (
            self.i_origin * dw + self.h.cross(dv),
            dv * self.mass - self.h.cross(dw),
        )
    }

    /// `I a + v ×* I v` for the body with twist `(w, v)` and acceleration `(dw, dv)`.
    #[inline(always)]
    fn wrench(
        &self,
        w: &Vector3<f64>,
        v: &Vector3<f64>,
        dw: &Vector3<f64>,
        dv: &Vector3<f64>,
    ) -> Wrench {
        let (n_a, f_a) = self.wrench_at_rest(dw, dv);
        let n_v = self.i_origin * w + self.h.cross(v);
        let f_v = v * self.mass - self.h.cross(w);
        (n_a + w.cross(&n_v) + v.cross(&f_v), f_a + w.cross(&f_v))
    }
}

/// The forward pass of a moving Newton–Euler sweep: the current body's twist `(w, v)` and
/// acceleration `(dw, dv)`.
struct Moving {
    w: Vector3<f64>,
    v: Vector3<f64>,
    dw: Vector3<f64>,
    dv: Vector3<f64>,
}

impl Moving {
    /// From a base at rest with linear acceleration `base_accel` (−g for gravity).
    fn new(base_accel: Vector3<f64>) -> Self {
        let z = Vector3::zeros();
        Moving {
            w: z,
            v: z,
            dw: z,
            dv: base_accel,
        }
    }

    /// Outward step to the body of `link` placed at `(rot, r)`: its twist, acceleration and
    /// wrench `I a + v ×* I v`.
    #[inline(always)]
    fn forward(
        &mut self,
        link: &Link,
        rot: &Matrix3<f64>,
        r: &Vector3<f64>,
        qd: f64,
        qdd: f64,
    ) -> Wrench {
        self.dv = rot.tr_mul(&(self.dv + self.dw.cross(r)));
        self.dw = rot.tr_mul(&self.dw);
        self.v = rot.tr_mul(&(self.v + self.w.cross(r)));
        self.w = rot.tr_mul(&self.w);
        if link.revolute {
            self.w.z += qd;
            self.dw += cross_z(&self.w, qd);
            self.dv += cross_z(&self.v, qd);
            self.dw.z += qdd;
        } else {
            self.v.z += qd;
            self.dv += cross_z(&self.w, qd);
            self.dv.z += qdd;
        }
        link.wrench(&self.w, &self.v, &self.dw, &self.dv)
    }
}

/// The joint force of `link` from its body's total wrench.
#[inline(always)]
fn joint_force(link: &Link, (n, f): &Wrench) -> f64 {
    if link.revolute {
        n.z
    } else {
        f.z
    }
}

/// A wrench on body `i` expressed in its parent's frame.
#[inline(always)]
fn to_parent(p: &Placements, i: usize, (n, f): &Wrench) -> Wrench {
    let rf = p.rot[i] * f;
    (p.rot[i] * n + p.pos[i].cross(&rf), rf)
}

/// Inward pass: each body's total wrench (its own plus its child's), whose axis component is
/// the joint force.
fn backward(links: &[Link], p: &Placements, own: &[Wrench; MAX_DOF], tau: &mut [f64]) {
    let z = Vector3::zeros();
    let mut child: Wrench = (z, z);
    for (i, link) in links.iter().enumerate().rev() {
        let total = (own[i].0 + child.0, own[i].1 + child.1);
        tau[i] = joint_force(link, &total);
        child = to_parent(p, i, &total);
    }
}

/// Three inward passes interleaved.
fn backward3(links: &[Link], p: &Placements, own: [&[Wrench; MAX_DOF]; 3], tau: [&mut [f64]; 3]) {
    let z = Vector3::zeros();
    let mut child: [Wrench; 3] = [(z, z); 3];
    let [t0, t1, t2] = tau;
    for (i, link) in links.iter().enumerate().rev() {
        for k in 0..3 {
            let total = (own[k][i].0 + child[k].0, own[k][i].1 + child[k].1);
            let t = joint_force(link, &total);
            match k {
                0 => t0[i] = t,
                1 => t1[i] = t,
                _ => t2[i] = t,
            }
            child[k] = to_parent(p, i, &total);
        }
    }
}

/// Pose of a joint's frame in its parent body's frame at position `q`.
fn joint_pose(joint: &ChainJoint, q: f64) -> Isometry3<f64> {
    match joint.kind {
        JointKind::Revolute => {
            joint.origin * nalgebra::UnitQuaternion::from_axis_angle(&joint.axis, q)
        }
        JointKind::Prismatic => joint.origin * Translation3::from(joint.axis.into_inner() * q),
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Rotation3, UnitQuaternion};

    use rand::rngs::StdRng;
    use rand::{RngExt, SeedableRng};

    use super::*;

    /// `n` values uniform in `[-r, r]`.
    fn uniform(rng: &mut StdRng, n: usize, r: f64) -> Vec<f64> {
        (0..n).map(|_| rng.random_range(-r..=r)).collect()
    }

    /// Newton–Euler in the unaligned joint frames, written plainly (the joint axis as given):
    /// the reference the aligned-frame sweeps must reproduce.
    fn reference_inverse_dynamics(chain: &Chain, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
        let n = chain.dof();
        let (mut w, mut v, mut dw, mut dv) = (
            Vector3::zeros(),
            Vector3::zeros(),
            Vector3::zeros(),
            -chain.gravity(),
        );
        let mut placed = Vec::new();
        let mut wrenches = Vec::new();
        for (i, j) in chain.joints().iter().enumerate() {
            let rot0 = j.origin.rotation.to_rotation_matrix().into_inner();
            let p = j.origin.translation.vector;
            let s = j.axis.into_inner();
            let (rot, r) = match j.kind {
                JointKind::Revolute => (
                    rot0 * Rotation3::from_axis_angle(&j.axis, q[i]).into_inner(),
                    p,
                ),
                JointKind::Prismatic => (rot0, p + rot0 * (s * q[i])),
            };
            dv = rot.tr_mul(&(dv + dw.cross(&r)));
            dw = rot.tr_mul(&dw);
            v = rot.tr_mul(&(v + w.cross(&r)));
            w = rot.tr_mul(&w);
            let ds = s * qd[i];
            match j.kind {
                JointKind::Revolute => {
                    w += ds;
                    dw += w.cross(&ds) + s * qdd[i];
                    dv += v.cross(&ds);
                }
                JointKind::Prismatic => {
                    v += ds;
                    dv += w.cross(&ds) + s * qdd[i];
                }
            }
            let (m, c) = (j.body.mass, j.body.com);
            let h = c * m;
            let io = j.body.inertia_com - c.cross_matrix() * c.cross_matrix() * m;
            let n_i = io * dw
                + h.cross(&dv)
                + w.cross(&(io * w + h.cross(&v)))
                + v.cross(&(v * m - h.cross(&w)));
            let f_i = dv * m - h.cross(&dw) + w.cross(&(v * m - h.cross(&w)));
            placed.push((rot, r));
            wrenches.push((n_i, f_i));
        }
        let mut tau = vec![0.0; n];
        for i in (0..n).rev() {
            let (nn, f) = wrenches[i];
            tau[i] = match chain.joints()[i].kind {
                JointKind::Revolute => chain.joints()[i].axis.dot(&nn),
                JointKind::Prismatic => chain.joints()[i].axis.dot(&f),
            };
            if i > 0 {
                let (rot, r) = placed[i];
                let rf = rot * f;
                wrenches[i - 1].0 += rot * nn + r.cross(&rf);
                wrenches[i - 1].1 += rf;
            }
        }
        tau
    }

    /// A chain with oblique and coordinate axes (±z among them), revolute and prismatic joints.
    fn random_chain(rng: &mut StdRng) -> Chain {
        let axes = [
            Vector3::z(),
            -Vector3::z(),
            Vector3::x(),
            -Vector3::y(),
            Vector3::new(0.3, -0.5, 0.8),
            Vector3::new(-0.9, 0.1, 0.05),
            Vector3::new(1e-3, 0.0, 1.0),
        ];
        let joints = axes
            .iter()
            .enumerate()
            .map(|(i, a)| {
                let origin = Isometry3::from_parts(
                    Translation3::from(Vector3::from_vec(uniform(rng, 3, 0.4))),
                    UnitQuaternion::from_euler_angles(
                        rng.random_range(-3.0..=3.0),
                        rng.random_range(-3.0..=3.0),
                        rng.random_range(-3.0..=3.0),
                    ),
                );
                let l = Vector3::from_vec(uniform(rng, 3, 1.0));
                let inertia = Matrix3::identity() * 0.05 + l * l.transpose() * 0.02;
                let body = BodyInertia {
                    mass: 0.5 + rng.random_range(-0.4..=0.4),
                    com: Vector3::from_vec(uniform(rng, 3, 0.2)),
                    inertia_com: inertia,
                };
                let kind = if i == 3 || i == 5 {
                    JointKind::Prismatic
                } else {
                    JointKind::Revolute
                };
                ChainJoint::new(kind, origin, Unit::new_normalize(*a), body)
            })
            .collect();
        Chain::new(
            joints,
            Isometry3::identity(),
            Vector3::new(0.3, -0.2, -9.81),
        )
    }

    #[test]
    fn aligned_frames_reproduce_the_plain_newton_euler() {
        let mut rng = StdRng::seed_from_u64(5);
        for _ in 0..20 {
            let chain = random_chain(&mut rng);
            let n = chain.dof();
            for _ in 0..10 {
                let (q, qd, qdd) = (
                    uniform(&mut rng, n, 3.0),
                    uniform(&mut rng, n, 2.0),
                    uniform(&mut rng, n, 5.0),
                );
                let expected = reference_inverse_dynamics(&chain, &q, &qd, &qdd);
                let mut tau = vec![0.0; n];
                chain.inverse_dynamics(&q, &qd, &qdd, &mut tau);
                for (a, b) in tau.iter().zip(&expected) {
                    assert!(
                        (a - b).abs() < 1e-12 * (1.0 + b.abs()),
                        "{tau:?} vs {expected:?}"
                    );
                }
                // The three interleaved sweeps against three plain calls.
                let zero = vec![0.0; n];
                let g0 = reference_inverse_dynamics(&chain, &q, &zero, &zero);
                let m0 = reference_inverse_dynamics(&chain, &q, &zero, &qd);
                let c0 = reference_inverse_dynamics(&chain, &q, &qd, &qdd);
                let (mut m, mut c, mut g) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                chain.path_coefficients(&q, &qd, &qdd, &mut m, &mut c, &mut g);
                for i in 0..n {
                    let tol = 1e-12 * (1.0 + g0[i].abs() + m0[i].abs() + c0[i].abs());
                    assert!((g[i] - g0[i]).abs() < tol, "g {i}: {} vs {}", g[i], g0[i]);
                    assert!((m[i] - (m0[i] - g0[i])).abs() < tol, "m {i}");
                    assert!((c[i] - (c0[i] - g0[i])).abs() < tol, "c {i}");
                }
            }
        }
    }
}
