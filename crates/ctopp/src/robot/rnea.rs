//! Recursive Newton–Euler inverse dynamics, forward kinematics and the tip Jacobian of a
//! serial chain of revolute and prismatic joints, in body coordinates.
//!
//! Conventions: body `i` is the child link of joint `i` with fixed descendants merged; its frame
//! is the joint frame (URDF: the child link frame). A twist is `(ω, v)` with `v` the velocity of
//! the body-frame origin, both in body coordinates. Nothing here allocates: per-call state
//! lives in stack arrays of [`MAX_DOF`] entries, so calls are reentrant across threads with no
//! thread-local lookup or lock.

use nalgebra::{Isometry3, Matrix3, Matrix6xX, Rotation3, Translation3, Unit, Vector3};

use super::JointKind;

/// Most joints a chain may have (the size of the stack workspace).
pub const MAX_DOF: usize = 16;

/// Mass, centre of mass and rotational inertia about the centre of mass, in some frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyInertia {
    pub mass: f64,
    pub com: Vector3<f64>,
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
    pub kind: JointKind,
    /// Pose of the joint frame at `q = 0` in the parent body's frame.
    pub origin: Isometry3<f64>,
    /// Unit joint axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Inertia of the moved body in the joint frame.
    pub body: BodyInertia,
    /// Cached: origin rotation, first moment `m c` and inertia about the frame origin.
    rot: Matrix3<f64>,
    h: Vector3<f64>,
    i_origin: Matrix3<f64>,
}

impl ChainJoint {
    /// A joint; caches the spatial-inertia form of `body`.
    pub fn new(
        kind: JointKind,
        origin: Isometry3<f64>,
        axis: Unit<Vector3<f64>>,
        body: BodyInertia,
    ) -> Self {
        let c = body.com.cross_matrix();
        ChainJoint {
            kind,
            origin,
            axis,
            rot: *origin.rotation.to_rotation_matrix().matrix(),
            h: body.com * body.mass,
            i_origin: body.inertia_com - c * c * body.mass,
            body,
        }
    }

    /// Rotation and translation of this body's frame in the parent frame at position `q`.
    fn placement(&self, q: f64) -> (Matrix3<f64>, Vector3<f64>) {
        let p = self.origin.translation.vector;
        match self.kind {
            JointKind::Revolute => {
                let rq = Rotation3::from_axis_angle(&self.axis, q);
                (self.rot * rq.matrix(), p)
            }
            JointKind::Prismatic => (self.rot, p + self.rot * (self.axis.into_inner() * q)),
        }
    }
}

/// A serial chain fixed at its base, with a tip frame on the last body.
#[derive(Debug, Clone)]
pub struct Chain {
    pub joints: Vec<ChainJoint>,
    /// Pose of the tip frame in the last body's frame (in the base frame if no joint).
    pub tip: Isometry3<f64>,
    /// Gravity acceleration in the base frame.
    pub gravity: Vector3<f64>,
}

/// Body placements relative to their parents at one joint position.
struct Placements {
    rot: [Matrix3<f64>; MAX_DOF],
    pos: [Vector3<f64>; MAX_DOF],
}

/// Per-body spatial force `(n, f)` accumulated by the backward pass.
type Wrenches = [(Vector3<f64>, Vector3<f64>); MAX_DOF];

impl Chain {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    fn placements(&self, q: &[f64]) -> Placements {
        let mut p = Placements {
            rot: [Matrix3::identity(); MAX_DOF],
            pos: [Vector3::zeros(); MAX_DOF],
        };
        for (i, joint) in self.joints.iter().enumerate() {
            (p.rot[i], p.pos[i]) = joint.placement(q[i]);
        }
        p
    }

    /// `τ = M(q) q̈ + C(q, q̇) q̇ + G(q)` (no friction) into `tau`.
    pub fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        let p = self.placements(q);
        let mut sweep = Sweep::<true>::new(qd, qdd, -self.gravity);
        for (i, joint) in self.joints.iter().enumerate() {
            sweep.forward(i, joint, &p);
        }
        for (i, joint) in self.joints.iter().enumerate().rev() {
            tau[i] = sweep.backward(i, joint, &p);
        }
    }

    /// The three path coefficients `m = M q'`, `c = M q'' + C(q, q') q'`, `g = G(q)`: one
    /// evaluation of the body placements, three sweeps interleaved in one loop (they are
    /// independent, so the CPU overlaps them), the two at rest without velocity terms.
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
        let zero = [0.0; MAX_DOF];
        let zero = &zero[..self.dof()];
        let mut sg = Sweep::<false>::new(zero, zero, -self.gravity);
        let mut sm = Sweep::<false>::new(zero, dq, Vector3::zeros());
        let mut sc = Sweep::<true>::new(dq, ddq, Vector3::zeros());
        for (i, joint) in self.joints.iter().enumerate() {
            sg.forward(i, joint, &p);
            sm.forward(i, joint, &p);
            sc.forward(i, joint, &p);
        }
        for (i, joint) in self.joints.iter().enumerate().rev() {
            g[i] = sg.backward(i, joint, &p);
            m[i] = sm.backward(i, joint, &p);
            c[i] = sc.backward(i, joint, &p);
        }
    }

    /// Pose of the tip frame in the base frame.
    pub fn forward_kinematics(&self, q: &[f64]) -> Isometry3<f64> {
        let mut pose = Isometry3::identity();
        for (i, joint) in self.joints.iter().enumerate() {
            pose *= joint_pose(joint, q[i]);
        }
        pose * self.tip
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

impl ChainJoint {
    /// `I a + v ×* I v` for the body with twist `(w, v)` and acceleration `(dw, dv)`.
    fn body_wrench<const MOVING: bool>(
        &self,
        w: &Vector3<f64>,
        v: &Vector3<f64>,
        dw: &Vector3<f64>,
        dv: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let (m, h, io) = (self.body.mass, self.h, &self.i_origin);
        let n_a = io * dw + h.cross(dv);
        let f_a = dv * m - h.cross(dw);
        if !MOVING {
            return (n_a, f_a);
        }
        let n_v = io * w + h.cross(v);
        let f_v = v * m - h.cross(w);
        (n_a + w.cross(&n_v) + v.cross(&f_v), f_a + w.cross(&f_v))
    }
}

/// One Newton–Euler sweep: the current body's twist `(w, v)` and acceleration `(dw, dv)`, and
/// the body wrenches. `MOVING = false` means zero velocity (`qd` unused, no velocity terms).
struct Sweep<'a, const MOVING: bool> {
    qd: &'a [f64],
    qdd: &'a [f64],
    w: Vector3<f64>,
    v: Vector3<f64>,
    dw: Vector3<f64>,
    dv: Vector3<f64>,
    wrench: Wrenches,
}

impl<'a, const MOVING: bool> Sweep<'a, MOVING> {
    /// A sweep from a base at rest with linear acceleration `base_accel` (−g for gravity).
    fn new(qd: &'a [f64], qdd: &'a [f64], base_accel: Vector3<f64>) -> Self {
        let z = Vector3::zeros();
        Sweep {
            qd,
            qdd,
            w: z,
            v: z,
            dw: z,
            dv: base_accel,
            wrench: [(z, z); MAX_DOF],
        }
    }

    /// Outward step to body `i`: its twist, acceleration and `I a + v ×* I v`.
    fn forward(&mut self, i: usize, joint: &ChainJoint, p: &Placements) {
        let (rot, r) = (&p.rot[i], p.pos[i]);
        let s = joint.axis.into_inner();
        self.dv = rot.tr_mul(&(self.dv + self.dw.cross(&r)));
        self.dw = rot.tr_mul(&self.dw);
        if MOVING {
            self.v = rot.tr_mul(&(self.v + self.w.cross(&r)));
            self.w = rot.tr_mul(&self.w);
            let ds = s * self.qd[i];
            match joint.kind {
                JointKind::Revolute => {
                    self.w += ds;
                    self.dw += self.w.cross(&ds);
                    self.dv += self.v.cross(&ds);
                }
                JointKind::Prismatic => {
                    self.v += ds;
                    self.dv += self.w.cross(&ds);
                }
            }
        }
        match joint.kind {
            JointKind::Revolute => self.dw += s * self.qdd[i],
            JointKind::Prismatic => self.dv += s * self.qdd[i],
        }
        self.wrench[i] = joint.body_wrench::<MOVING>(&self.w, &self.v, &self.dw, &self.dv);
    }

    /// Inward step from body `i`: its joint torque; its wrench passed on to the parent.
    fn backward(&mut self, i: usize, joint: &ChainJoint, p: &Placements) -> f64 {
        let (n, f) = self.wrench[i];
        if i > 0 {
            let (rf, r) = (p.rot[i] * f, p.pos[i]);
            self.wrench[i - 1].0 += p.rot[i] * n + r.cross(&rf);
            self.wrench[i - 1].1 += rf;
        }
        match joint.kind {
            JointKind::Revolute => joint.axis.dot(&n),
            JointKind::Prismatic => joint.axis.dot(&f),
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
