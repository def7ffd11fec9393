//! Tool pose path → joint path for URDF chains, by Newton's method on the chain's forward
//! kinematics, continued along `s` from a seed.
//!
//! The task is the full pose (6 rows), the tip position (3) or position and heading (4). With as
//! many joints as task rows the joint path is the IK solution on the seed's branch and
//! `q' = J⁻¹ x'`, `q'' = J⁻¹ (x'' − J̇ q')` exactly. A redundant arm (more joints than rows)
//! follows the *minimum joint-speed* resolution: `q(s)` is the solution of the ODE
//! `q' = J⁺(q) x'(s)` (`J⁺ = Jᵀ (J Jᵀ)⁻¹`) from the IK point nearest the seed at `s = 0`,
//! integrated by classical Runge–Kutta between checkpoints and projected back onto the pose by
//! minimum-norm Newton steps (which only removes the integration error). Its derivatives are
//! those of that ODE: `q' = J⁺ x'`, `q'' = J⁺ (x'' − J̇ q') + (I − J⁺J) J̇ᵀ (J Jᵀ)⁻¹ x'`.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector, Isometry3, Matrix6xX, UnitQuaternion, Vector3};

use super::pose::{rotation_rpy, PosePath};
use super::{JointPath, LimitPolicy, Side};
use crate::error::{check_finite, check_len, Error, IkFailure, Result};
use crate::model::robot::rates::{central_derivative, curve_scale, taylor};
use crate::model::robot::rnea::Chain;
use crate::model::robot::PoseSample;
use crate::model::robot::{JointInfo, Robot, UrdfRobot};

/// Which part of the tool pose the joints must follow.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IkTask {
    /// Position and orientation of the tip frame (6 rows): arms with 6 or more joints.
    Pose,
    /// Position of the tip origin only (3 rows).
    Position,
    /// Position and the heading `atan2(x_y, x_x)` of the tip's x axis about the base z axis (4
    /// rows), e.g. a SCARA.
    PositionYaw,
}

impl IkTask {
    /// Number of task rows.
    pub fn rows(self) -> usize {
        match self {
            IkTask::Pose => 6,
            IkTask::Position => 3,
            IkTask::PositionYaw => 4,
        }
    }

    /// The task for an arm of `dof` joints: `task`, or the full pose when not given — an error
    /// naming `path.task` when the arm has fewer joints than the task has rows.
    pub fn for_arm(task: Option<IkTask>, dof: usize) -> Result<Self> {
        resolve_task(task, dof)
    }

    /// `"pose"`, `"position"` or `"position_yaw"`.
    pub fn parse(text: &str) -> Result<Self> {
        match text {
            "pose" => Ok(IkTask::Pose),
            "position" => Ok(IkTask::Position),
            "position_yaw" => Ok(IkTask::PositionYaw),
            other => Err(Error::invalid(
                "path.task",
                format!("must be \"pose\", \"position\" or \"position_yaw\", got \"{other}\""),
            )),
        }
    }
}

/// Settings of the inverse kinematics along a pose path.
#[derive(Debug, Clone)]
pub struct ChainIkOptions {
    /// The task; `None` means the full pose, which needs at least 6 joints.
    pub task: Option<IkTask>,
    /// Joint position at (or near) the start pose: picks the IK branch.
    pub seed: Vec<f64>,
    /// What a joint beyond its URDF position limits is: an error or a warning.
    pub position_limits: LimitPolicy,
    /// Smallest accepted inverse condition number `σ_min/σ_max` of the task Jacobian, its
    /// linear rows divided by the chain's reach (so the measure is free of units and scale).
    pub singularity_threshold: f64,
    /// Largest change of any joint (rad or m) between neighbouring reference samples; a larger
    /// one is reported as a branch jump.
    pub max_joint_step: f64,
    /// Number of reference intervals along `s` (IK continuation points / ODE checkpoints).
    pub reference_intervals: usize,
    /// Newton iterations allowed per IK solve.
    pub newton_iterations: usize,
}

impl ChainIkOptions {
    /// Defaults for the seed `seed`: full pose, position limits are errors, threshold 1e-4,
    /// joint step 0.2 per reference interval, 1024 intervals, 100 Newton iterations.
    pub fn new(seed: Vec<f64>) -> Self {
        ChainIkOptions {
            task: None,
            seed,
            position_limits: LimitPolicy::Error,
            singularity_threshold: 1e-4,
            max_joint_step: 0.2,
            reference_intervals: 1024,
            newton_iterations: 100,
        }
    }
}

/// A joint beyond its position limits somewhere on the path (with `position_limits = warn`).
#[derive(Debug, Clone, PartialEq)]
pub struct LimitExcursion {
    /// Joint index (0-based).
    pub joint: usize,
    /// Joint name.
    pub name: String,
    /// Path parameter of the worst excursion at the reference samples.
    pub s: f64,
    /// Joint value there.
    pub value: f64,
    /// The bound that is exceeded.
    pub bound: f64,
}

impl std::fmt::Display for LimitExcursion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "joint {} ({}) reaches {:.6} at s = {:.6}, beyond its limit {}",
            self.joint + 1,
            self.name,
            self.value,
            self.s,
            self.bound
        )
    }
}

/// The accepted IK residual (m / reach, rad).
const NEWTON_TOLERANCE: f64 = 1e-13;
/// A residual no Newton step can improve is accepted below this (rounding of the kinematics).
const STALLED_TOLERANCE: f64 = 1e-11;
/// Tolerance on URDF position limits (rounding in the file).
const POSITION_TOLERANCE: f64 = 1e-9;
/// Below this `ρ² = x_x² + x_y²` of the tip's x axis its heading is undefined.
const HEADING_EPSILON: f64 = 1e-8;

/// A joint path following a [`PosePath`] by the inverse kinematics of a URDF chain.
pub struct ChainIkPath {
    chain: Chain,
    joints: Vec<JointInfo>,
    pose: Arc<dyn PosePath>,
    task: IkTask,
    options: ChainIkOptions,
    /// Chain reach: divides the linear task rows for conditioning and tolerances.
    reach: f64,
    /// Joint positions and `q'` at the reference samples `s_k = k / K`.
    reference: Vec<(DVector<f64>, DVector<f64>)>,
    excursions: Vec<LimitExcursion>,
}

/// The chain's tip state at one joint position.
struct TipState {
    pose: Isometry3<f64>,
    jac: Matrix6xX<f64>,
}

impl ChainIkPath {
    /// Solves the IK along `pose` for `robot`'s chain, from `options.seed` at `s = 0`; refuses
    /// unreachable, singular and out-of-limit points and branch jumps, naming `s` and the pose.
    pub fn new(
        robot: &UrdfRobot,
        pose: Arc<dyn PosePath>,
        options: ChainIkOptions,
    ) -> Result<Self> {
        let chain = robot.chain().clone();
        let n = chain.dof();
        let task = resolve_task(options.task, n)?;
        check_len("path.ik_seed", &options.seed, n)?;
        check_finite("path.ik_seed", &options.seed)?;
        if !(options.singularity_threshold > 0.0 && options.singularity_threshold < 1.0) {
            return Err(Error::invalid(
                "path.singularity_threshold",
                format!("must be in (0, 1), got {}", options.singularity_threshold),
            ));
        }
        if !(options.max_joint_step.is_finite() && options.max_joint_step > 0.0) {
            return Err(Error::invalid(
                "path.max_joint_step",
                format!(
                    "must be a finite number > 0, got {}",
                    options.max_joint_step
                ),
            ));
        }
        if !(2..=1 << 16).contains(&options.reference_intervals) {
            return Err(Error::invalid(
                "path.reference_intervals",
                format!(
                    "must be in 2 ..= 65536, got {}",
                    options.reference_intervals
                ),
            ));
        }
        let mut path = ChainIkPath {
            reach: chain.reach(),
            chain,
            joints: robot.joints(),
            pose,
            task,
            options,
            reference: Vec::new(),
            excursions: Vec::new(),
        };
        path.build_reference()?;
        Ok(path)
    }

    /// The task being followed.
    pub fn task(&self) -> IkTask {
        self.task
    }

    /// Whether the arm is redundant for the task (minimum joint-speed resolution).
    pub fn is_redundant(&self) -> bool {
        self.chain.dof() > self.task.rows()
    }

    /// Joints beyond their position limits (only with [`LimitPolicy::Warn`]), worst per joint.
    pub fn limit_excursions(&self) -> &[LimitExcursion] {
        &self.excursions
    }

    /// The tool pose path.
    pub fn pose_path(&self) -> &dyn PosePath {
        self.pose.as_ref()
    }

    fn intervals(&self) -> usize {
        self.options.reference_intervals
    }

    /// IK continuation (square) or ODE integration (redundant) over the reference samples.
    fn build_reference(&mut self) -> Result<()> {
        let k_max = self.intervals();
        let h = 1.0 / k_max as f64;
        let target = self.pose.sample(0.0);
        let q0 = self.solve(
            &DVector::from_column_slice(&self.options.seed),
            &target,
            0.0,
        )?;
        let dq0 = self.derivatives(&q0, &target, 0.0)?.0;
        self.check_limits(&q0, &target, 0.0)?;
        let mut reference = Vec::with_capacity(k_max + 1);
        reference.push((q0, dq0));
        for k in 1..=k_max {
            let s = (k as f64 * h).min(1.0);
            let target = self.pose.sample(s);
            let (prev, dprev) = &reference[k - 1];
            let q = if self.is_redundant() {
                let moved = self.runge_kutta(prev, (k - 1) as f64 * h, h)?;
                self.solve(&moved, &target, s)?
            } else {
                self.solve(&(prev + dprev * h), &target, s)?
            };
            self.check_step(prev, &q, &target, s)?;
            let dq = self.derivatives(&q, &target, s)?.0;
            self.check_limits(&q, &target, s)?;
            reference.push((q, dq));
        }
        self.reference = reference;
        Ok(())
    }

    /// `q(s)` on the reference branch.
    fn position_at(&self, s: f64, target: &PoseSample) -> Result<DVector<f64>> {
        let k_max = self.intervals();
        let h = 1.0 / k_max as f64;
        let k = ((s / h).floor().max(0.0) as usize).min(k_max - 1);
        let t = s - k as f64 * h;
        let (q0, dq0) = &self.reference[k];
        if self.is_redundant() {
            let moved = self.runge_kutta(q0, k as f64 * h, t)?;
            return self.solve(&moved, target, s);
        }
        let (q1, dq1) = &self.reference[k + 1];
        let start = hermite(q0, dq0, q1, dq1, t / h, h);
        let q = self.solve(&start, target, s)?;
        self.check_step(&start, &q, target, s)?;
        Ok(q)
    }

    /// One classical Runge–Kutta step of `q' = J⁺(q) x'(s)` from `(s, q)` over `h`.
    fn runge_kutta(&self, q: &DVector<f64>, s: f64, h: f64) -> Result<DVector<f64>> {
        if h == 0.0 {
            return Ok(q.clone());
        }
        let f = |s: f64, q: &DVector<f64>| -> Result<DVector<f64>> {
            let target = self.pose.sample(s.clamp(0.0, 1.0));
            let state = self.tip_state(q);
            let jt = self
                .task_jacobian(&state)
                .map_err(|why| self.fail(&target, s, IkFailure::Singular, why))?;
            let (x1, _) = self.task_rates(&target, s)?;
            minimum_norm(&jt, &x1).map(|(dq, _)| dq).ok_or_else(|| {
                self.fail(
                    &target,
                    s,
                    IkFailure::Singular,
                    "the task Jacobian has lost rank".into(),
                )
            })
        };
        let k1 = f(s, q)?;
        let k2 = f(s + h / 2.0, &(q + &k1 * (h / 2.0)))?;
        let k3 = f(s + h / 2.0, &(q + &k2 * (h / 2.0)))?;
        let k4 = f(s + h, &(q + &k3 * h))?;
        Ok(q + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0))
    }

    fn tip_state(&self, q: &DVector<f64>) -> TipState {
        TipState {
            pose: self.chain.forward_kinematics(q.as_slice()),
            jac: self.chain.jacobian(q.as_slice()),
        }
    }

    /// Task residual `x_d − x(q)`, linear rows divided by the reach.
    fn scaled_error(&self, target: &PoseSample, pose: &Isometry3<f64>) -> DVector<f64> {
        let lin = (target.position - pose.translation.vector) / self.reach;
        match self.task {
            IkTask::Position => DVector::from_column_slice(lin.as_slice()),
            IkTask::Pose => {
                let rot = (target.rotation * pose.rotation.inverse()).scaled_axis();
                DVector::from_iterator(6, lin.iter().chain(rot.iter()).copied())
            }
            IkTask::PositionYaw => {
                let d = heading_angle(&target.rotation) - heading_angle(&pose.rotation);
                let d = (d + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
                    - std::f64::consts::PI;
                DVector::from_iterator(4, lin.iter().copied().chain([d]))
            }
        }
    }

    /// Task Jacobian (unscaled rows): the task rows of the geometric Jacobian, or for the
    /// heading `gᵀ J_ω` with `ψ̇ = gᵀ ω`.
    fn task_jacobian(&self, state: &TipState) -> std::result::Result<DMatrix<f64>, String> {
        let n = self.chain.dof();
        let jac = &state.jac;
        Ok(match self.task {
            IkTask::Pose => DMatrix::from_fn(6, n, |i, j| jac[(i, j)]),
            IkTask::Position => DMatrix::from_fn(3, n, |i, j| jac[(i, j)]),
            IkTask::PositionYaw => {
                let (g, _) = heading_gradient(&state.pose.rotation, &Vector3::zeros())?;
                let yaw = g.transpose() * jac.fixed_rows::<3>(3);
                DMatrix::from_fn(4, n, |i, j| if i < 3 { jac[(i, j)] } else { yaw[j] })
            }
        })
    }

    /// The task Jacobian's rate `J̇_T` along `q'`.
    fn task_jacobian_rate(
        &self,
        q: &DVector<f64>,
        dq: &DVector<f64>,
    ) -> std::result::Result<DMatrix<f64>, String> {
        let n = self.chain.dof();
        let (pose, jac, rate) = self.chain.jacobian_rate(q.as_slice(), dq.as_slice());
        Ok(match self.task {
            IkTask::Pose => DMatrix::from_fn(6, n, |i, j| rate[(i, j)]),
            IkTask::Position => DMatrix::from_fn(3, n, |i, j| rate[(i, j)]),
            IkTask::PositionYaw => {
                let omega = jac.fixed_rows::<3>(3) * dq;
                let (g, dg) = heading_gradient(&pose.rotation, &omega)?;
                let yaw = dg.transpose() * jac.fixed_rows::<3>(3)
                    + g.transpose() * rate.fixed_rows::<3>(3);
                DMatrix::from_fn(4, n, |i, j| if i < 3 { rate[(i, j)] } else { yaw[j] })
            }
        })
    }

    /// Task-space path derivatives `x'`, `x''` at a target pose.
    fn task_rates(&self, t: &PoseSample, s: f64) -> Result<(DVector<f64>, DVector<f64>)> {
        let cat = |a: &Vector3<f64>, b: &[f64]| {
            DVector::from_iterator(3 + b.len(), a.iter().chain(b.iter()).copied())
        };
        Ok(match self.task {
            IkTask::Pose => (
                cat(&t.dp, t.omega.as_slice()),
                cat(&t.ddp, t.domega.as_slice()),
            ),
            IkTask::Position => (cat(&t.dp, &[]), cat(&t.ddp, &[])),
            IkTask::PositionYaw => {
                let (g, dg) = heading_gradient(&t.rotation, &t.omega)
                    .map_err(|why| self.fail(t, s, IkFailure::Singular, why))?;
                (
                    cat(&t.dp, &[g.dot(&t.omega)]),
                    cat(&t.ddp, &[g.dot(&t.domega) + dg.dot(&t.omega)]),
                )
            }
        })
    }

    /// Damped Newton (Levenberg–Marquardt) from `start` onto `target`; minimum-norm steps.
    fn solve(&self, start: &DVector<f64>, target: &PoseSample, s: f64) -> Result<DVector<f64>> {
        let mut q = start.clone();
        let mut state = self.tip_state(&q);
        let mut error = self.scaled_error(target, &state.pose);
        let mut damping = 0.0;
        for _ in 0..self.options.newton_iterations {
            let norm = error.norm();
            if norm <= NEWTON_TOLERANCE {
                return Ok(q);
            }
            let jt = self
                .task_jacobian(&state)
                .map_err(|why| self.fail(target, s, IkFailure::Singular, why))?;
            let jt = self.scale_rows(jt);
            loop {
                let improved = damped_step(&jt, &error, damping).and_then(|step| {
                    let trial = &q + step;
                    let trial_state = self.tip_state(&trial);
                    let trial_error = self.scaled_error(target, &trial_state.pose);
                    (trial_error.norm() < norm).then_some((trial, trial_state, trial_error))
                });
                if let Some(better) = improved {
                    (q, state, error) = better;
                    damping = if damping < 1e-12 { 0.0 } else { damping / 10.0 };
                    break;
                }
                damping = (damping * 10.0).max(1e-9);
                if damping > 1e9 {
                    // No step improves: converged to rounding, or stuck away from the pose.
                    if norm <= STALLED_TOLERANCE {
                        return Ok(q);
                    }
                    return Err(self.unreachable(target, s, &error, &q));
                }
            }
        }
        Err(self.fail(
            target,
            s,
            IkFailure::NotConverged,
            format!(
                "{} Newton steps left a residual of {:.2e} (scaled); give an ik_seed nearer the start pose or shorten the path",
                self.options.newton_iterations,
                error.norm()
            ),
        ))
    }

    fn unreachable(&self, t: &PoseSample, s: f64, error: &DVector<f64>, q: &DVector<f64>) -> Error {
        let lin = error.rows(0, 3).norm() * self.reach;
        let ang = if error.len() > 3 {
            error.rows(3, error.len() - 3).norm()
        } else {
            0.0
        };
        self.fail(
            t,
            s,
            IkFailure::Unreachable,
            format!(
                "the closest pose found (joints {:?}) is {lin:.3e} m and {ang:.3e} rad away; move the path inside the arm's workspace or change ik_seed",
                rounded(q)
            ),
        )
    }

    /// Divides the linear rows by the reach.
    fn scale_rows(&self, mut jt: DMatrix<f64>) -> DMatrix<f64> {
        jt.rows_mut(0, 3).scale_mut(1.0 / self.reach);
        jt
    }

    /// `q'`, `q''` at joint position `q` on the path at `s`, refusing singular points.
    fn derivatives(
        &self,
        q: &DVector<f64>,
        target: &PoseSample,
        s: f64,
    ) -> Result<(DVector<f64>, DVector<f64>)> {
        let singular = |why: String| self.fail(target, s, IkFailure::Singular, why);
        let state = self.tip_state(q);
        let jt = self.task_jacobian(&state).map_err(singular)?;
        let conditioning = inverse_condition(&self.scale_rows(jt.clone()));
        if conditioning < self.options.singularity_threshold {
            return Err(singular(format!(
                "the task Jacobian's inverse condition number (linear rows per {:.3} m of reach) is {conditioning:.2e}, below {:.0e}, at joints {:?}; keep the path away from stretched-out or aligned-axis configurations",
                self.reach, self.options.singularity_threshold, rounded(q)
            )));
        }
        let (x1, x2) = self.task_rates(target, s)?;
        let lost = || singular("the task Jacobian cannot be inverted".into());
        if self.is_redundant() {
            let (dq, y) = minimum_norm(&jt, &x1).ok_or_else(lost)?;
            let rate = self.task_jacobian_rate(q, &dq).map_err(singular)?;
            let (range, _) = minimum_norm(&jt, &(x2 - &rate * &dq)).ok_or_else(lost)?;
            let v = rate.transpose() * y;
            let (back, _) = minimum_norm(&jt, &(&jt * &v)).ok_or_else(lost)?;
            Ok((dq, range + v - back))
        } else {
            let lu = jt.lu();
            let dq = lu.solve(&x1).ok_or_else(lost)?;
            let rate = self.task_jacobian_rate(q, &dq).map_err(singular)?;
            let ddq = lu.solve(&(x2 - rate * &dq)).ok_or_else(lost)?;
            Ok((dq, ddq))
        }
    }

    /// A joint change between neighbouring samples beyond `max_joint_step` is a branch jump.
    fn check_step(
        &self,
        from: &DVector<f64>,
        to: &DVector<f64>,
        target: &PoseSample,
        s: f64,
    ) -> Result<()> {
        let (joint, step) =
            (to - from)
                .iter()
                .map(|d| d.abs())
                .enumerate()
                .fold(
                    (0, 0.0),
                    |best, (j, d)| if d > best.1 { (j, d) } else { best },
                );
        if step > self.options.max_joint_step {
            let k_max = self.intervals();
            let turn = step_turn(target, 1.0 / k_max as f64);
            let why = if turn >= FAST_TURN {
                format!(
                    "each of the {k_max} reference steps turns the tool by about {turn:.4} rad, too far for the steps to follow one IK branch — use more reference points (reference_intervals) or split the path into shorter pieces"
                )
            } else {
                "the path passes near a singularity or a joint wraps — change the path or ik_seed"
                    .to_string()
            };
            return Err(self.fail(
                target,
                s,
                IkFailure::BranchJump,
                format!(
                    "joint {} ({}) moves by {step:.4} between neighbouring samples (more than max_joint_step = {}); {why}",
                    joint + 1,
                    self.joints[joint].name,
                    self.options.max_joint_step
                ),
            ));
        }
        Ok(())
    }

    /// URDF position limits at a reference sample: an error, or a recorded excursion.
    fn check_limits(&mut self, q: &DVector<f64>, target: &PoseSample, s: f64) -> Result<()> {
        for (j, v, bound) in limit_violations(&self.joints, q) {
            let name = self.joints[j].name.clone();
            if self.options.position_limits == LimitPolicy::Error {
                return Err(self.fail(
                    target,
                    s,
                    IkFailure::PositionLimit,
                    format!(
                        "joint {} ({name}) reaches {v:.6}, beyond its limit {bound}; change the path or ik_seed, or set position_limits = \"warn\"",
                        j + 1
                    ),
                ));
            }
            let excess = (v - bound).abs();
            match self.excursions.iter_mut().find(|e| e.joint == j) {
                Some(e) if (e.value - e.bound).abs() >= excess => {}
                Some(e) => (e.s, e.value, e.bound) = (s, v, bound),
                None => self.excursions.push(LimitExcursion {
                    joint: j,
                    name,
                    s,
                    value: v,
                    bound,
                }),
            }
        }
        Ok(())
    }

    fn fail(&self, t: &PoseSample, s: f64, failure: IkFailure, why: String) -> Error {
        Error::ToolPose {
            s,
            position: t.position.into(),
            rpy: rotation_rpy(&t.rotation),
            failure,
            why,
        }
    }
}

impl JointPath for ChainIkPath {
    fn kind_name(&self) -> &'static str {
        "a URDF Cartesian path"
    }

    fn dof(&self) -> usize {
        self.chain.dof()
    }

    fn eval(&self, s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) -> Result<()> {
        let s = s.clamp(0.0, 1.0);
        let target = self.pose.sample(s);
        let qv = self.position_at(s, &target)?;
        let (dqv, ddqv) = self.derivatives(&qv, &target, s)?;
        q.copy_from_slice(qv.as_slice());
        dq.copy_from_slice(dqv.as_slice());
        ddq.copy_from_slice(ddqv.as_slice());
        Ok(())
    }

    fn pose_path(&self) -> Option<&dyn PosePath> {
        Some(self.pose.as_ref())
    }

    /// `q'''`: the s-derivative of the exact `q'' = H(s, q)` of the IK relation (square arms) or
    /// of the minimum joint-speed ODE (redundant arms) — a function of `s` and `q` alone —
    /// along `σ ↦ (s + σ, q + σq' + σ²q''/2)`, whose derivative at 0 is the path's (formulation
    /// §8.1), by an eighth-order central difference. The pose paths are smooth: both sides agree.
    fn third_derivative(&self, s: f64, _side: Side, dddq: &mut [f64]) -> Result<()> {
        let s = s.clamp(0.0, 1.0);
        let target = self.pose.sample(s);
        let q = self.position_at(s, &target)?;
        let (dq, ddq) = self.derivatives(&q, &target, s)?;
        let zero = vec![0.0; q.len()];
        let curve = [q.as_slice(), dq.as_slice(), ddq.as_slice(), &zero];
        let (mut p, mut dp, mut ddp) = (zero.clone(), zero.clone(), zero.clone());
        let mut failure = None;
        let second = |sigma: f64, out: &mut [f64]| {
            taylor(sigma, curve, &mut p, &mut dp, &mut ddp);
            let t = s + sigma;
            match self.derivatives(&DVector::from_column_slice(&p), &self.pose.sample(t), t) {
                Ok((_, h)) => out.copy_from_slice(h.as_slice()),
                Err(e) => {
                    out.fill(f64::NAN);
                    failure.get_or_insert(e);
                }
            }
        };
        // the pose path moves on the scale of s itself, the joints on that of q', q''
        let scale = curve_scale(curve[1], curve[2], &zero).max(1.0);
        central_derivative(scale, second, dddq);
        failure.map_or(Ok(()), Err)
    }
}

/// The task, or an error naming `path.task` when the arm has too few joints for it.
fn resolve_task(task: Option<IkTask>, dof: usize) -> Result<IkTask> {
    match task {
        None if dof >= 6 => Ok(IkTask::Pose),
        None => Err(Error::invalid(
            "path.task",
            format!("is required: this arm has {dof} joints, fewer than the 6 a full tool pose needs; set task = \"position\" (tip position only) or \"position_yaw\" (position and heading)"),
        )),
        Some(t) if t.rows() > dof => Err(Error::invalid(
            "path.task",
            format!("\"{t:?}\" has {} rows but the arm has only {dof} joints; choose a smaller task", t.rows()),
        )),
        Some(t) => Ok(t),
    }
}

/// `(joint, value, bound)` of every joint of `q` beyond its position limits.
fn limit_violations(joints: &[JointInfo], q: &DVector<f64>) -> Vec<(usize, f64, f64)> {
    joints
        .iter()
        .enumerate()
        .filter_map(|(j, info)| {
            let (lo, hi) = info.position?;
            let v = q[j];
            let inside = v >= lo - POSITION_TOLERANCE && v <= hi + POSITION_TOLERANCE;
            (!inside).then_some((j, v, if v < lo { lo } else { hi }))
        })
        .collect()
}

/// Heading `ψ = atan2(x_y, x_x)` of the frame's x axis.
fn heading_angle(r: &UnitQuaternion<f64>) -> f64 {
    let x = r * Vector3::x();
    x.y.atan2(x.x)
}

/// `g` with `ψ̇ = gᵀ ω`, and `ġ` when the frame turns at `ω`:
/// `g = (−x_z x_x / ρ², −x_z x_y / ρ², 1)`, `ρ² = x_x² + x_y²`, `ẋ = ω × x`.
fn heading_gradient(
    r: &UnitQuaternion<f64>,
    omega: &Vector3<f64>,
) -> std::result::Result<(Vector3<f64>, Vector3<f64>), String> {
    let x = r * Vector3::x();
    let rho2 = x.x * x.x + x.y * x.y;
    if rho2 < HEADING_EPSILON {
        return Err(
            "the tip's x axis is vertical, so its heading (the yaw task) is undefined".into(),
        );
    }
    let dx = omega.cross(&x);
    let (a, b) = (x.z * x.x, x.z * x.y);
    let (da, db) = (dx.z * x.x + x.z * dx.x, dx.z * x.y + x.z * dx.y);
    let drho2 = 2.0 * (x.x * dx.x + x.y * dx.y);
    let g = Vector3::new(-a / rho2, -b / rho2, 1.0);
    let dg = Vector3::new(
        -(da * rho2 - a * drho2) / (rho2 * rho2),
        -(db * rho2 - b * drho2) / (rho2 * rho2),
        0.0,
    );
    Ok((g, dg))
}

/// `Jᵀ (J Jᵀ + λ I)⁻¹ e`: the minimum-norm Newton step, damped by `λ`.
fn damped_step(jt: &DMatrix<f64>, e: &DVector<f64>, lambda: f64) -> Option<DVector<f64>> {
    let m = jt.nrows();
    let a = jt * jt.transpose() + DMatrix::identity(m, m) * lambda;
    Some(jt.transpose() * a.cholesky()?.solve(e))
}

/// `(Jᵀ y, y)` with `y = (J Jᵀ)⁻¹ x`: the minimum-norm solution of `J q = x`.
fn minimum_norm(jt: &DMatrix<f64>, x: &DVector<f64>) -> Option<(DVector<f64>, DVector<f64>)> {
    let y = (jt * jt.transpose()).cholesky()?.solve(x);
    Some((jt.transpose() * &y, y))
}

/// `σ_min / σ_max` of a wide or square matrix, from the eigenvalues of `J Jᵀ`.
fn inverse_condition(jt: &DMatrix<f64>) -> f64 {
    let eig = (jt * jt.transpose()).symmetric_eigenvalues();
    let max = eig.max();
    let min = eig.min().max(0.0);
    if max <= 0.0 {
        0.0
    } else {
        (min / max).sqrt()
    }
}

/// Cubic Hermite interpolation at `t ∈ [0, 1]` of an interval of length `h`.
fn hermite(
    q0: &DVector<f64>,
    dq0: &DVector<f64>,
    q1: &DVector<f64>,
    dq1: &DVector<f64>,
    t: f64,
    h: f64,
) -> DVector<f64> {
    let (t2, t3) = (t * t, t * t * t);
    q0 * (2.0 * t3 - 3.0 * t2 + 1.0)
        + dq0 * ((t3 - 2.0 * t2 + t) * h)
        + q1 * (-2.0 * t3 + 3.0 * t2)
        + dq1 * ((t3 - t2) * h)
}

fn rounded(q: &DVector<f64>) -> Vec<f64> {
    q.iter().map(|v| (v * 1e4).round() / 1e4).collect()
}

/// A reference step that turns the tool by this much (rad) is too coarse for the continuation
/// to follow one branch: a joint step beyond `max_joint_step` then means "more steps", not a
/// singularity.
const FAST_TURN: f64 = 0.1;

/// How far (rad) one reference step of length `h` in `s` turns the tool: the larger of the
/// turn of its path's tangent, `|p' × p''| / |p'|² · h`, and of its orientation, `|ω'| · h`.
fn step_turn(target: &PoseSample, h: f64) -> f64 {
    let speed2 = target.dp.norm_squared();
    let tangent = if speed2 > 0.0 {
        target.dp.cross(&target.ddp).norm() / speed2
    } else {
        0.0
    };
    tangent.max(target.omega.norm()) * h
}
