//! Robots from URDF files: a serial chain from a base link to a tip link, with inverse
//! dynamics by recursive Newton–Euler ([`super::rnea`]).
//!
//! Joints on the chain may be `revolute`, `continuous`, `prismatic` or `fixed`; fixed joints
//! merge their child into the parent body. Links hanging off the chain (and below the tip) are
//! merged into the body they hang from, with any movable joint among them locked at zero.
//! Visual and collision elements, meshes, `transmission` and `gazebo` elements are ignored by
//! the dynamics; every link's frame is kept ([`Robot::links`]) for front ends that draw meshes.
//! Coulomb friction comes from `<dynamics friction=…>`, viscous friction from
//! `<dynamics damping=…>` (dropped when [`UrdfOptions::ignore_damping`] is set).

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Matrix6xX, Translation3, Unit, UnitQuaternion, Vector3};

use super::rnea::{BodyInertia, Chain, ChainJoint, MAX_DOF};
use super::{sign, JointInfo, JointKind, PathCoefficients, Robot};
use crate::error::{Error, Result};
use crate::input::{read_text, MAX_URDF_BYTES};
use crate::model::robot::xml_depth::check_xml_depth;
use crate::model::robot::LinkPlacement;
use crate::model::robot::PoseSample;

/// How to cut a chain out of a URDF tree, and the gravity it moves in.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfOptions {
    /// First link of the chain (fixed to the ground); default: the tree's root.
    pub base_link: Option<String>,
    /// Last link; default: the only leaf below the base (an error if there are several).
    pub tip_link: Option<String>,
    /// Gravity acceleration in the base-link frame (m/s²).
    pub gravity: [f64; 3],
    /// Drop the URDF's viscous `damping` (an explicit opt-out: it is loaded by default).
    pub ignore_damping: bool,
}

impl Default for UrdfOptions {
    fn default() -> Self {
        UrdfOptions {
            base_link: None,
            tip_link: None,
            gravity: [0.0, 0.0, -9.81],
            ignore_damping: false,
        }
    }
}

/// A fixed-base serial arm read from a URDF.
#[derive(Debug, Clone)]
pub struct UrdfRobot {
    name: String,
    base: String,
    tip: String,
    chain: Chain,
    joints: Vec<JointInfo>,
    friction: Option<Vec<f64>>,
    viscous: Option<Vec<f64>>,
    /// Every link below the base, placed on the chain's bodies.
    links: Vec<LinkPlacement>,
    /// The file it was read from, if any.
    source: Option<PathBuf>,
}

fn urdf_err(at: impl Into<String>, why: impl Into<String>) -> Error {
    Error::Urdf {
        at: at.into(),
        why: why.into(),
    }
}

impl UrdfRobot {
    /// Reads and loads the URDF file at `path`; errors name the file.
    pub fn from_file(path: impl AsRef<Path>, options: &UrdfOptions) -> Result<Self> {
        let path = path.as_ref();
        let shown = path.display().to_string();
        let text = read_text(path, MAX_URDF_BYTES).map_err(|reason| Error::Io {
            path: path.to_path_buf(),
            reason,
        })?;
        let robot = Self::from_urdf_str(&text, options).map_err(|e| match e {
            Error::Urdf { at, why } => urdf_err(format!("{shown}, {at}"), why),
            other => other,
        })?;
        Ok(robot.with_source_file(path))
    }

    /// Records `path` as the file the URDF text came from (its meshes are looked up from it).
    pub fn with_source_file(mut self, path: impl Into<PathBuf>) -> Self {
        self.source = Some(path.into());
        self
    }

    /// Loads a URDF given as text.
    pub fn from_urdf_str(text: &str, options: &UrdfOptions) -> Result<Self> {
        check_xml_depth(text)?;
        let model = urdf_rs::read_from_string(text)
            .map_err(|e| urdf_err("file", format!("is not valid URDF XML: {e}")))?;
        let gravity = Vector3::from(options.gravity);
        if !gravity.iter().all(|g| g.is_finite()) {
            return Err(Error::invalid(
                "robot.gravity",
                format!("must be finite, got {:?}", options.gravity),
            ));
        }
        let tree = Tree::new(&model)?;
        let base = match &options.base_link {
            Some(b) => tree.link(b, "base_link")?,
            None => tree.root()?,
        };
        let tip = match &options.tip_link {
            Some(t) => tree.link(t, "tip_link")?,
            None => tree.only_leaf(base)?,
        };
        let path = tree.chain(base, tip)?;
        let built = build_chain(&tree, base, &path, gravity, options)?;
        if built.joints.is_empty() {
            return Err(no_joints(&tree, base, tip));
        }
        let links = link_placements(&tree, base, &path)?;
        Ok(UrdfRobot {
            links,
            source: None,
            name: model.name.clone(),
            base: tree.links[base].name.clone(),
            tip: tree.links[tip].name.clone(),
            chain: built.chain,
            joints: built.joints,
            friction: built.friction,
            viscous: built.viscous,
        })
    }

    /// Replaces the URDF's viscous damping by `viscous` (one coefficient ≥ 0 per joint;
    /// all zeros removes it), as `[robot] viscous = [...]` does.
    pub fn with_viscous_friction(mut self, viscous: &[f64]) -> Result<Self> {
        super::check_viscous("robot.viscous", viscous, self.chain.dof())?;
        self.viscous = viscous.iter().any(|v| *v > 0.0).then(|| viscous.to_vec());
        Ok(self)
    }

    /// The URDF robot name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Base and tip link names of the chain.
    pub fn base_link(&self) -> &str {
        &self.base
    }

    /// The tip link name.
    pub fn tip_link(&self) -> &str {
        &self.tip
    }

    /// Gravity in the base frame.
    pub fn gravity(&self) -> [f64; 3] {
        self.chain.gravity().into()
    }

    /// Pose of the tip link frame in the base link frame.
    pub fn forward_kinematics(&self, q: &[f64]) -> Isometry3<f64> {
        self.chain.forward_kinematics(q)
    }

    /// Geometric Jacobian of the tip frame: rows 0–2 the linear velocity of the tip origin,
    /// rows 3–5 the angular velocity, in base coordinates (Pinocchio's `LOCAL_WORLD_ALIGNED`).
    pub fn jacobian(&self, q: &[f64]) -> Matrix6xX<f64> {
        self.chain.jacobian(q)
    }

    /// The underlying chain (joint origins, axes, merged body inertias).
    pub fn chain(&self) -> &Chain {
        &self.chain
    }
}

impl Robot for UrdfRobot {
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    fn joints(&self) -> Vec<JointInfo> {
        self.joints.clone()
    }

    fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
        self.chain.inverse_dynamics(q, qd, qdd, tau);
        if let Some(friction) = &self.friction {
            for i in 0..tau.len() {
                tau[i] += friction[i] * sign(qd[i]);
            }
        }
        if let Some(viscous) = &self.viscous {
            for i in 0..tau.len() {
                tau[i] += viscous[i] * qd[i];
            }
        }
    }

    fn coulomb_friction(&self) -> Option<&[f64]> {
        self.friction.as_deref()
    }

    fn viscous_friction(&self) -> Option<&[f64]> {
        self.viscous.as_deref()
    }

    fn frame_origins(&self, q: &[f64]) -> Option<Vec<[f64; 3]>> {
        (q.len() == self.chain.dof()).then(|| self.chain.frame_origins(q))
    }

    fn source_file(&self) -> Option<&Path> {
        self.source.as_deref()
    }

    fn links(&self) -> &[LinkPlacement] {
        &self.links
    }

    fn link_poses(&self, q: &[f64]) -> Option<Vec<Isometry3<f64>>> {
        if q.len() != self.chain.dof() {
            return None;
        }
        let bodies = self.chain.body_poses(q);
        self.links
            .iter()
            .map(|l| match l.body {
                None => Some(l.offset),
                Some(b) => bodies.get(b).map(|pose| pose * l.offset),
            })
            .collect()
    }

    /// The tip frame's motion from the geometric Jacobian: `(p', ω') = J q'`,
    /// `(p'', ω'') = J q'' + J̇ q'`.
    fn tool_motion(&self, q: &[f64], dq: &[f64], ddq: &[f64]) -> Option<PoseSample> {
        let (pose, jac, rate) = self.chain.jacobian_rate(q, dq);
        let dq = nalgebra::DVector::from_column_slice(dq);
        let d = &jac * &dq;
        let dd = &jac * nalgebra::DVector::from_column_slice(ddq) + &rate * &dq;
        Some(PoseSample {
            position: pose.translation.vector,
            rotation: pose.rotation,
            dp: d.fixed_rows::<3>(0).into(),
            ddp: dd.fixed_rows::<3>(0).into(),
            omega: d.fixed_rows::<3>(3).into(),
            domega: dd.fixed_rows::<3>(3).into(),
        })
    }

    /// One placement evaluation shared by the three sweeps; Coulomb friction goes into `g` as
    /// in the trait's default (the chain's sweeps have no viscous term to take out).
    fn path_coefficients(
        &self,
        q: &[f64],
        dq: &[f64],
        ddq: &[f64],
        coeffs: &mut PathCoefficients<'_>,
    ) {
        self.chain
            .path_coefficients(q, dq, ddq, coeffs.m, coeffs.c, coeffs.g);
        if let Some(friction) = &self.friction {
            for i in 0..dq.len() {
                coeffs.g[i] += friction[i] * sign(dq[i]);
            }
        }
    }
}

/// Links and joints indexed by name, with parent/child relations checked.
struct Tree<'a> {
    links: &'a [urdf_rs::Link],
    joints: &'a [urdf_rs::Joint],
    by_name: HashMap<&'a str, usize>,
    /// Joint whose child is each link.
    parent: Vec<Option<usize>>,
    /// Joints whose parent is each link.
    children: Vec<Vec<usize>>,
}

impl<'a> Tree<'a> {
    fn new(model: &'a urdf_rs::Robot) -> Result<Self> {
        let mut by_name = HashMap::new();
        for (i, link) in model.links.iter().enumerate() {
            if by_name.insert(link.name.as_str(), i).is_some() {
                return Err(urdf_err(
                    format!("link `{}`", link.name),
                    "is defined twice: link names must be unique",
                ));
            }
        }
        let mut joint_names = HashSet::new();
        for joint in &model.joints {
            if !joint_names.insert(joint.name.as_str()) {
                return Err(urdf_err(
                    format!("joint `{}`", joint.name),
                    "is defined twice: joint names must be unique (rename one of them)",
                ));
            }
        }
        let n = model.links.len();
        let mut tree = Tree {
            links: &model.links,
            joints: &model.joints,
            by_name,
            parent: vec![None; n],
            children: vec![Vec::new(); n],
        };
        for (j, joint) in model.joints.iter().enumerate() {
            let at = || format!("joint `{}`", joint.name);
            let find = |name: &str, role: &str| {
                tree.by_name.get(name).copied().ok_or_else(|| {
                    urdf_err(
                        at(),
                        format!("names {role} link `{name}`, which is not defined in the file"),
                    )
                })
            };
            let (p, c) = (
                find(&joint.parent.link, "parent")?,
                find(&joint.child.link, "child")?,
            );
            if let Some(other) = tree.parent[c] {
                return Err(urdf_err(at(), format!(
                    "has child link `{}`, which is already the child of joint `{}`: a URDF must be a tree",
                    joint.child.link, model.joints[other].name
                )));
            }
            tree.parent[c] = Some(j);
            tree.children[p].push(j);
        }
        Ok(tree)
    }

    fn link(&self, name: &str, option: &str) -> Result<usize> {
        self.by_name.get(name).copied().ok_or_else(|| {
            let names: Vec<&str> = self.links.iter().map(|l| l.name.as_str()).collect();
            urdf_err(
                format!("{option} `{name}`"),
                format!("no link of that name; the links are: {}", names.join(", ")),
            )
        })
    }

    fn root(&self) -> Result<usize> {
        let roots: Vec<usize> = (0..self.links.len())
            .filter(|&i| self.parent[i].is_none())
            .collect();
        match roots.as_slice() {
            [r] => Ok(*r),
            [] => Err(urdf_err(
                "file",
                "has no root link (no links, or the joints form a cycle)",
            )),
            _ => Err(urdf_err(
                "file",
                format!(
                    "has several root links ({}): set base_link",
                    self.names(&roots)
                ),
            )),
        }
    }

    fn names(&self, links: &[usize]) -> String {
        links
            .iter()
            .map(|&l| format!("`{}`", self.links[l].name))
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn only_leaf(&self, base: usize) -> Result<usize> {
        let mut leaves = Vec::new();
        let mut stack = vec![base];
        let mut seen = vec![false; self.links.len()];
        while let Some(l) = stack.pop() {
            if std::mem::replace(&mut seen[l], true) {
                return Err(self.cycle_at(l));
            }
            if self.children[l].is_empty() {
                leaves.push(l);
            }
            stack.extend(self.children[l].iter().map(|&j| self.child(j)));
        }
        match leaves.as_slice() {
            [leaf] => Ok(*leaf),
            _ => Err(urdf_err(
                format!("link `{}`", self.links[base].name),
                format!(
                    "has several leaf links below it ({}): set tip_link to choose the chain",
                    self.names(&leaves)
                ),
            )),
        }
    }

    fn child(&self, joint: usize) -> usize {
        self.by_name[self.joints[joint].child.link.as_str()]
    }

    /// The joints form a cycle through link `l`.
    fn cycle_at(&self, l: usize) -> Error {
        urdf_err(
            format!("link `{}`", self.links[l].name),
            "lies on a cycle of joints: a URDF must be a tree (each link the child of at most one joint, no loops)",
        )
    }

    /// Joints from `base` down to `tip`, in order.
    fn chain(&self, base: usize, tip: usize) -> Result<Vec<usize>> {
        let mut path = Vec::new();
        let mut link = tip;
        while link != base {
            if path.len() > self.joints.len() {
                return Err(self.cycle_at(link));
            }
            let Some(j) = self.parent[link] else {
                return Err(urdf_err(
                    format!("tip_link `{}`", self.links[tip].name),
                    format!(
                        "is not below base_link `{}`: there is no chain between them (the root above the tip is `{}`)",
                        self.links[base].name, self.links[link].name
                    ),
                ));
            };
            path.push(j);
            link = self.by_name[self.joints[j].parent.link.as_str()];
        }
        path.reverse();
        Ok(path)
    }
}

/// Every link below `base` (the chain's, side branches' and those below the tip) on the body
/// that moves it: a movable chain joint starts a body, any other joint (fixed, or off the chain
/// and locked at zero as the dynamics take it) adds its origin to the offset.
fn link_placements(tree: &Tree, base: usize, path: &[usize]) -> Result<Vec<LinkPlacement>> {
    let mut body_of = HashMap::new();
    for &j in path {
        if joint_kind(&tree.joints[j])?.is_some() {
            let next = body_of.len();
            body_of.insert(j, next);
        }
    }
    let mut out = Vec::new();
    let mut stack = vec![(base, None, Isometry3::identity())];
    while let Some((link, body, offset)) = stack.pop() {
        if out.len() > tree.links.len() {
            return Err(tree.cycle_at(link));
        }
        out.push(LinkPlacement {
            name: tree.links[link].name.clone(),
            body,
            offset,
        });
        for &j in &tree.children[link] {
            let child = tree.child(j);
            match body_of.get(&j) {
                Some(&b) => stack.push((child, Some(b), Isometry3::identity())),
                None => stack.push((child, body, offset * joint_origin(&tree.joints[j])?)),
            }
        }
    }
    Ok(out)
}

/// What the chain builder produces: the chain, the joint infos, Coulomb and viscous friction
/// (each only if some joint has it).
struct Built {
    chain: Chain,
    joints: Vec<JointInfo>,
    friction: Option<Vec<f64>>,
    viscous: Option<Vec<f64>>,
}

fn build_chain(
    tree: &Tree,
    base: usize,
    path: &[usize],
    gravity: Vector3<f64>,
    options: &UrdfOptions,
) -> Result<Built> {
    let on_path: Vec<usize> = path.to_vec();
    let mut joints: Vec<ChainJoint> = Vec::new();
    let mut infos = Vec::new();
    let mut friction = Vec::new();
    let mut viscous = Vec::new();
    // Pose of the current link in the current body's frame; the body so far.
    let mut pose = Isometry3::identity();
    let mut body = BodyInertia::zero();
    let mut body_link = base;
    let mut link = base;
    for &j in path {
        merge_side(tree, link, &pose, &on_path, &mut body)?;
        let joint = &tree.joints[j];
        let origin = pose * joint_origin(joint)?;
        match joint_kind(joint)? {
            None => pose = origin,
            Some(kind) => {
                if let Some(last) = joints.last_mut() {
                    finish_body(last, &body, tree, body_link, path)?;
                }
                check_mimic(joint)?;
                joints.push(ChainJoint::new(
                    kind,
                    origin,
                    joint_axis(joint)?,
                    BodyInertia::zero(),
                ));
                infos.push(joint_info(joint, kind)?);
                let (coulomb, damping) = joint_friction(joint, options)?;
                friction.push(coulomb);
                viscous.push(damping);
                pose = Isometry3::identity();
                body = BodyInertia::zero();
                body_link = tree.child(j);
            }
        }
        link = tree.child(j);
        body = body.merged(&link_inertia(&tree.links[link])?.transformed(&pose));
    }
    merge_side(tree, link, &pose, &on_path, &mut body)?;
    if let Some(last) = joints.last_mut() {
        finish_body(last, &body, tree, body_link, path)?;
    }
    if joints.len() > MAX_DOF {
        return Err(urdf_err(
            format!("link `{}`", tree.links[link].name),
            format!(
                "the chain has {} joints; at most {MAX_DOF} are supported",
                joints.len()
            ),
        ));
    }
    let nonzero = |v: Vec<f64>| v.iter().any(|f| *f > 0.0).then_some(v);
    Ok(Built {
        chain: Chain::new(joints, pose, gravity),
        joints: infos,
        friction: nonzero(friction),
        viscous: nonzero(viscous),
    })
}

/// Sets the finished body's inertia on its joint, refusing a body with no mass.
fn finish_body(
    joint: &mut ChainJoint,
    body: &BodyInertia,
    tree: &Tree,
    link: usize,
    path: &[usize],
) -> Result<()> {
    if body.mass <= 0.0 {
        let name = &tree.links[link].name;
        let j = path
            .iter()
            .find(|&&j| tree.child(j) == link)
            .map_or("?", |&j| tree.joints[j].name.as_str());
        return Err(urdf_err(
            format!("link `{name}`"),
            format!("is moved by joint `{j}` but it and the links fixed to it have zero total mass: give it an <inertial> with a mass > 0"),
        ));
    }
    *joint = ChainJoint::new(joint.kind, joint.origin, joint.axis, *body);
    Ok(())
}

/// Merges every link hanging from `link` off the chain (joints locked at zero) into `body`
/// (an explicit stack: a long side branch must not overflow the call stack).
fn merge_side(
    tree: &Tree,
    link: usize,
    pose: &Isometry3<f64>,
    on_path: &[usize],
    body: &mut BodyInertia,
) -> Result<()> {
    let mut stack = vec![(link, *pose)];
    let mut merged = 0usize;
    while let Some((from, from_pose)) = stack.pop() {
        for &j in &tree.children[from] {
            if on_path.contains(&j) {
                continue;
            }
            merged += 1;
            if merged > tree.joints.len() {
                return Err(tree.cycle_at(from));
            }
            let joint = &tree.joints[j];
            joint_kind(joint)?;
            let child_pose = from_pose * joint_origin(joint)?;
            let child = tree.child(j);
            *body = body.merged(&link_inertia(&tree.links[child])?.transformed(&child_pose));
            stack.push((child, child_pose));
        }
    }
    Ok(())
}

/// `None` for a fixed joint; an error for floating and planar joints.
fn joint_kind(joint: &urdf_rs::Joint) -> Result<Option<JointKind>> {
    use urdf_rs::JointType as T;
    match joint.joint_type {
        T::Fixed => Ok(None),
        T::Revolute | T::Continuous => Ok(Some(JointKind::Revolute)),
        T::Prismatic => Ok(Some(JointKind::Prismatic)),
        T::Floating | T::Planar | T::Spherical => Err(urdf_err(
            format!("joint `{}`", joint.name),
            format!("is of type {:?}; only revolute, continuous, prismatic and fixed joints are supported (ctopp handles fixed-base serial arms)", joint.joint_type).to_lowercase(),
        )),
    }
}

fn check_mimic(joint: &urdf_rs::Joint) -> Result<()> {
    match &joint.mimic {
        None => Ok(()),
        Some(m) => Err(urdf_err(
            format!("joint `{}`", joint.name),
            format!("mimics joint `{}`; mimic joints on the chain are not supported (make it an independent joint or cut the chain before it)", m.joint),
        )),
    }
}

fn finite3(v: &[f64; 3], at: &str, what: &str) -> Result<Vector3<f64>> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vector3::from(*v))
    } else {
        Err(urdf_err(
            at,
            format!("{what} must be finite numbers, got {v:?}"),
        ))
    }
}

fn pose_of(pose: &urdf_rs::Pose, at: &str) -> Result<Isometry3<f64>> {
    let xyz = finite3(&pose.xyz, at, "origin xyz")?;
    let rpy = finite3(&pose.rpy, at, "origin rpy")?;
    Ok(Isometry3::from_parts(
        Translation3::from(xyz),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    ))
}

fn joint_origin(joint: &urdf_rs::Joint) -> Result<Isometry3<f64>> {
    pose_of(&joint.origin, &format!("joint `{}`", joint.name))
}

fn joint_axis(joint: &urdf_rs::Joint) -> Result<Unit<Vector3<f64>>> {
    let at = format!("joint `{}`", joint.name);
    let axis = finite3(&joint.axis.xyz, &at, "axis xyz")?;
    Unit::try_new(axis, 1e-9)
        .ok_or_else(|| urdf_err(at, "has a zero axis: give a non-zero <axis xyz=…>"))
}

/// The joint's name, kind and limits, refusing limits that are NaN, negative or inverted
/// (the waypoint and effort checks would otherwise be silently disabled).
fn joint_info(joint: &urdf_rs::Joint, kind: JointKind) -> Result<JointInfo> {
    let l = &joint.limit;
    let at = || format!("joint `{}` <limit>", joint.name);
    for (what, v) in [("effort", l.effort), ("velocity", l.velocity)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(urdf_err(
                at(),
                format!("{what}=\"{v}\" must be a finite number ≥ 0 (0 or absent: no {what} limit from the URDF)"),
            ));
        }
    }
    let continuous = joint.joint_type == urdf_rs::JointType::Continuous;
    if !continuous {
        if !(l.lower.is_finite() && l.upper.is_finite()) {
            return Err(urdf_err(
                at(),
                format!(
                    "position limits lower=\"{}\" upper=\"{}\" must be finite numbers (use type=\"continuous\" for a joint without position limits)",
                    l.lower, l.upper
                ),
            ));
        }
        if l.lower > l.upper {
            return Err(urdf_err(
                at(),
                format!(
                    "lower=\"{}\" is above upper=\"{}\": the position range is empty (swap them?)",
                    l.lower, l.upper
                ),
            ));
        }
    }
    let positive = |v: f64| (v > 0.0).then_some(v);
    let ranged = !continuous && l.lower < l.upper;
    Ok(JointInfo {
        name: joint.name.clone(),
        kind,
        position: ranged.then_some((l.lower, l.upper)),
        effort: positive(l.effort),
        velocity: positive(l.velocity),
    })
}

/// The joint's Coulomb friction and viscous damping (0 where absent; damping 0 when ignored).
fn joint_friction(joint: &urdf_rs::Joint, options: &UrdfOptions) -> Result<(f64, f64)> {
    let Some(d) = &joint.dynamics else {
        return Ok((0.0, 0.0));
    };
    let at = || format!("joint `{}`", joint.name);
    if !(d.friction.is_finite() && d.friction >= 0.0) {
        return Err(urdf_err(
            at(),
            format!(
                "<dynamics friction> must be a finite number ≥ 0, got {}",
                d.friction
            ),
        ));
    }
    if !(d.damping.is_finite() && d.damping >= 0.0) {
        return Err(urdf_err(
            at(),
            format!(
                "<dynamics damping> must be a finite number ≥ 0, got {}",
                d.damping
            ),
        ));
    }
    let damping = if options.ignore_damping {
        0.0
    } else {
        d.damping
    };
    Ok((d.friction, damping))
}

/// Whether a symmetric inertia tensor has no negative principal moment (beyond rounding of
/// the file's digits, relative to the largest). Singular tensors are physical: a point mass
/// (all zero, as vendor files write sensor or flange masses) or a thin rod.
fn is_positive_semidefinite(m: &Matrix3<f64>) -> bool {
    let moments = m.symmetric_eigenvalues();
    let largest = moments.amax();
    moments.iter().all(|&l| l >= -1e-9 * largest)
}

/// A link's inertia in its own frame; massless links and point masses (zero inertia tensor)
/// are allowed.
fn link_inertia(link: &urdf_rs::Link) -> Result<BodyInertia> {
    let at = format!("link `{}`", link.name);
    let inertial = &link.inertial;
    let mass = inertial.mass.value;
    if !mass.is_finite() || mass < 0.0 {
        return Err(urdf_err(
            at,
            format!("has mass {mass}; a mass must be a finite number ≥ 0"),
        ));
    }
    let i = &inertial.inertia;
    let m = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    if !m.iter().all(|x| x.is_finite()) {
        return Err(urdf_err(at, "has a non-finite inertia entry"));
    }
    if !is_positive_semidefinite(&m) {
        return Err(urdf_err(at, format!(
            "has an inertia tensor that is not positive semi-definite (ixx={}, ixy={}, ixz={}, iyy={}, iyz={}, izz={}); check signs and units",
            i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz
        )));
    }
    let origin = pose_of(&inertial.origin, &format!("{at} <inertial>"))?;
    let local = BodyInertia {
        mass,
        com: Vector3::zeros(),
        inertia_com: m,
    };
    Ok(local.transformed(&origin))
}

/// The chain from `base` to `tip` has no movable joint.
fn no_joints(tree: &Tree, base: usize, tip: usize) -> Error {
    let (b, t) = (&tree.links[base].name, &tree.links[tip].name);
    let below: Vec<usize> = tree.children[base].iter().map(|&j| tree.child(j)).collect();
    let hint = if below.is_empty() {
        String::new()
    } else {
        format!(" (links below `{b}`: {})", tree.names(&below))
    };
    if base == tip {
        urdf_err(
            format!("base_link `{b}`"),
            format!("is also the tip_link: the chain has no joints; set tip_link to a link further down the arm{hint}"),
        )
    } else {
        urdf_err(
            format!("tip_link `{t}`"),
            format!("is joined to base_link `{b}` by fixed joints only: there is no joint to move; choose links with a revolute or prismatic joint between them{hint}"),
        )
    }
}
