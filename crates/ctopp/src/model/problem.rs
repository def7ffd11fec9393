//! The problem: robot, path, limits, objective, boundary speeds and grid (formulation §1–2).

use std::sync::Arc;

use crate::error::{check_finite, check_len, check_positive, Error, Result};
use crate::model::boundary::Boundary;
use crate::model::grid::Grid;
use crate::model::path::JointPath;
use crate::model::robot::Robot;

/// Actuator and joint limits. Torque limits are required for a robot with dynamics and absent
/// (empty) for one without ([`Robot::has_dynamics`]); the others are optional.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// Lower torque (force) bound per joint; empty for a robot without dynamics.
    pub torque_min: Vec<f64>,
    /// Upper torque (force) bound per joint; empty for a robot without dynamics.
    pub torque_max: Vec<f64>,
    /// Joint velocity range `minᵢ ≤ q̇ᵢ ≤ maxᵢ`.
    pub velocity: Option<JointRange>,
    /// Joint acceleration range `minᵢ ≤ q̈ᵢ ≤ maxᵢ`.
    pub acceleration: Option<JointRange>,
    /// Motor torque–speed lines `|τᵢ| ≤ Sᵢ (1 − |q̇ᵢ|/ωᵢ)`.
    pub torque_speed: Option<TorqueSpeedLine>,
    /// Drive power limits `|τᵢ q̇ᵢ| ≤ Pᵢ` (W).
    pub power: Option<Vec<f64>>,
    /// Tool-space limits (robots with tool kinematics only).
    pub tool: ToolLimits,
    /// Joint jerk limits `|q⃛ᵢ| ≤ Jᵢ` (rad/s³ or m/s³); with it `s̈` is continuous
    /// (formulation §8).
    pub jerk: Option<Vec<f64>>,
    /// Joint torque-rate limits `|τ̇ᵢ| ≤ Rᵢ` (N·m/s or N/s; robots with dynamics only).
    pub torque_rate: Option<Vec<f64>>,
}

/// A per-joint range `minᵢ ≤ xᵢ ≤ maxᵢ` containing 0 (a joint velocity or acceleration): `min`
/// may differ from `−max` (e.g. a joint that lowers faster than it lifts).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct JointRange {
    /// Lower bounds, each ≤ 0.
    pub min: Vec<f64>,
    /// Upper bounds, each ≥ 0.
    pub max: Vec<f64>,
}

impl JointRange {
    /// `−limitᵢ ≤ xᵢ ≤ limitᵢ`.
    pub fn symmetric(limit: &[f64]) -> Self {
        JointRange {
            min: limit.iter().map(|v| -v).collect(),
            max: limit.to_vec(),
        }
    }

    /// Whether every `minᵢ = −maxᵢ` (the range was, or could have been, given as one limit).
    pub fn is_symmetric(&self) -> bool {
        self.min.iter().zip(&self.max).all(|(lo, hi)| *lo == -hi)
    }

    /// The largest `|bound|` of joint `i`.
    pub fn magnitude(&self, i: usize) -> f64 {
        self.min[i].abs().max(self.max[i].abs())
    }

    /// Checks one finite pair per joint with `min ≤ 0 ≤ max`, naming `key` (symmetric form) or
    /// `key_min` / `key_max` in errors. Zero bounds are allowed here; a joint whose path moves
    /// against a zero bound is refused with the path samples (`discrete::constraints`).
    fn validate(&self, key: &str, dof: usize) -> Result<()> {
        let symmetric = self.is_symmetric();
        let (lo_key, hi_key) = if symmetric {
            (key.to_string(), key.to_string())
        } else {
            (format!("{key}_min"), format!("{key}_max"))
        };
        check_len(&lo_key, &self.min, dof)?;
        check_len(&hi_key, &self.max, dof)?;
        check_finite(&lo_key, &self.min)?;
        check_finite(&hi_key, &self.max)?;
        for i in 0..dof {
            let (lo, hi) = (self.min[i], self.max[i]);
            if symmetric && hi < 0.0 {
                return Err(Error::invalid(
                    format!("{key}[{i}]"),
                    format!("must be zero (for a joint whose path does not move) or greater than zero, got {hi}"),
                ));
            }
            if lo > 0.0 {
                return Err(Error::invalid(
                    format!("{lo_key}[{i}]"),
                    format!("must be ≤ 0 (the joint starts and stops at rest), got {lo}"),
                ));
            }
            if hi < 0.0 {
                return Err(Error::invalid(
                    format!("{hi_key}[{i}]"),
                    format!("must be ≥ 0 (the joint starts and stops at rest), got {hi}"),
                ));
            }
        }
        Ok(())
    }
}

/// Path derivatives `|q'|` at most this (relative to the largest at the point, plus one) count as
/// a joint that does not move there.
pub(crate) const STILL: f64 = 1e-12;

/// Which limit a [`JointRange`] is, for its checks against the path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RangeKind {
    /// Joint velocity: only the side a joint moves towards matters.
    Velocity,
    /// Joint acceleration: a moving joint needs both sides.
    Acceleration,
}

impl RangeKind {
    /// The problem-file key of the symmetric form.
    fn key(self) -> &'static str {
        match self {
            RangeKind::Velocity => "limits.velocity",
            RangeKind::Acceleration => "limits.acceleration",
        }
    }
}

impl JointRange {
    /// Whether any bound is zero (then [`JointRange::check_motion`] has something to refuse).
    pub fn has_zero_bound(&self) -> bool {
        self.min.iter().chain(&self.max).any(|v| *v == 0.0)
    }

    /// Refuses a zero bound that its joint moves against, naming the field and the joint, from
    /// `(s, q'(s))` at points of the path: a zero velocity bound in the direction the joint moves
    /// (it would pin `ṡ = 0`), or either zero acceleration bound of a joint that moves at all.
    pub fn check_motion<'a>(
        &self,
        kind: RangeKind,
        points: impl IntoIterator<Item = (f64, &'a [f64])>,
    ) -> Result<()> {
        if !self.has_zero_bound() {
            return Ok(());
        }
        // the first point where each joint moves forwards and backwards
        let n = self.max.len();
        let mut first: Vec<[Option<(f64, f64)>; 2]> = vec![[None, None]; n];
        for (s, dq) in points {
            let scale = dq.iter().fold(0.0_f64, |m, d| m.max(d.abs()));
            for (i, &d) in dq.iter().enumerate().take(n) {
                if d.abs() > STILL * (1.0 + scale) {
                    let side = &mut first[i][usize::from(d < 0.0)];
                    side.get_or_insert((s, d));
                }
            }
        }
        for (i, [forwards, backwards]) in first.into_iter().enumerate() {
            let any = forwards.or(backwards);
            let sides = match kind {
                RangeKind::Velocity => [
                    (self.max[i], "max", forwards),
                    (self.min[i], "min", backwards),
                ],
                RangeKind::Acceleration => [(self.max[i], "max", any), (self.min[i], "min", any)],
            };
            for (bound, side, motion) in sides {
                if let (0.0, Some((s, d))) = (bound, motion) {
                    return Err(self.zero_bound(kind, side, i, s, d));
                }
            }
        }
        Ok(())
    }

    /// The error for joint `i` moving (`q' = d` at `s`) against its zero `side` bound.
    fn zero_bound(&self, kind: RangeKind, side: &str, i: usize, s: f64, d: f64) -> Error {
        let field = if self.is_symmetric() {
            format!("{}[{i}]", kind.key())
        } else {
            format!("{}_{side}[{i}]", kind.key())
        };
        let why = match kind {
            RangeKind::Velocity => "the path cannot be followed at any speed",
            RangeKind::Acceleration => "a moving joint must speed up and slow down",
        };
        Error::invalid(
            field,
            format!(
                "is 0, but joint {} moves along the path (q' = {d:.6} at s = {s:.6}): {why}; a zero limit is only for a joint whose path does not move",
                i + 1
            ),
        )
    }
}

/// A motor's torque–speed line per joint: stall torque `Sᵢ` at rest, falling linearly to zero
/// at the no-load speed `ωᵢ`.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueSpeedLine {
    /// Stall torques `Sᵢ > 0` (N·m, N).
    pub stall: Vec<f64>,
    /// No-load speeds `ωᵢ > 0` (rad/s, m/s).
    pub no_load_speed: Vec<f64>,
}

/// Limits on the tool's motion, for robots with tool kinematics ([`Robot::tool_motion`]): the
/// tip origin's speed and acceleration and the tip frame's angular speed, each a norm bound.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct ToolLimits {
    /// `‖ṗ‖ ≤ v` (m/s): a cap on `b` at every grid point.
    pub speed: Option<f64>,
    /// `‖ω‖ ≤ w` (rad/s): a cap on `b` at every grid point.
    pub angular_speed: Option<f64>,
    /// `‖p̈‖ ≤ A` (m/s²): a second-order cone per interval (SOCP only).
    pub acceleration: Option<f64>,
}

impl ToolLimits {
    /// Each set limit with its problem-file key.
    pub fn named(&self) -> [(&'static str, Option<f64>); 3] {
        [
            ("limits.tool_speed", self.speed),
            ("limits.tool_angular_speed", self.angular_speed),
            ("limits.tool_acceleration", self.acceleration),
        ]
    }

    /// Whether any tool limit is set.
    pub fn any(&self) -> bool {
        self.named().iter().any(|(_, v)| v.is_some())
    }
}

impl Limits {
    /// Symmetric torque limits `−τᵢ ≤ τ ≤ τᵢ`, no velocity or acceleration limits.
    pub fn symmetric(torque: &[f64]) -> Self {
        Limits {
            torque_min: torque.iter().map(|t| -t).collect(),
            torque_max: torque.to_vec(),
            velocity: None,
            acceleration: None,
            torque_speed: None,
            power: None,
            tool: ToolLimits::default(),
            jerk: None,
            torque_rate: None,
        }
    }

    /// No limits at all, not even torque: the start for a robot without dynamics
    /// ([`Robot::has_dynamics`]), to which joint velocity and acceleration limits are added.
    pub fn kinematic() -> Self {
        Self::symmetric(&[])
    }

    /// Whether a third-order limit (jerk or torque rate) is set: then `s̈` is continuous and the
    /// problem is solved by [`crate::strategy::third_order`] (formulation §8).
    pub fn has_third_order(&self) -> bool {
        self.jerk.is_some() || self.torque_rate.is_some()
    }

    /// Whether torque limits are given (they are absent for a robot without dynamics).
    pub fn has_torque(&self) -> bool {
        !(self.torque_min.is_empty() && self.torque_max.is_empty())
    }

    /// Adds motor torque–speed lines (stall torques and no-load speeds, one per joint).
    pub fn with_torque_speed(mut self, stall: &[f64], no_load_speed: &[f64]) -> Self {
        self.torque_speed = Some(TorqueSpeedLine {
            stall: stall.to_vec(),
            no_load_speed: no_load_speed.to_vec(),
        });
        self
    }

    /// Adds drive power limits (W, one per joint).
    pub fn with_power(mut self, power: &[f64]) -> Self {
        self.power = Some(power.to_vec());
        self
    }

    /// Adds symmetric joint velocity limits `|q̇ᵢ| ≤ vᵢ`.
    pub fn with_velocity(mut self, v: &[f64]) -> Self {
        self.velocity = Some(JointRange::symmetric(v));
        self
    }

    /// Adds joint velocity ranges `minᵢ ≤ q̇ᵢ ≤ maxᵢ`.
    pub fn with_velocity_range(mut self, min: &[f64], max: &[f64]) -> Self {
        self.velocity = Some(JointRange {
            min: min.to_vec(),
            max: max.to_vec(),
        });
        self
    }

    /// Adds symmetric joint acceleration limits `|q̈ᵢ| ≤ αᵢ`.
    pub fn with_acceleration(mut self, a: &[f64]) -> Self {
        self.acceleration = Some(JointRange::symmetric(a));
        self
    }

    /// Adds joint acceleration ranges `minᵢ ≤ q̈ᵢ ≤ maxᵢ`.
    pub fn with_acceleration_range(mut self, min: &[f64], max: &[f64]) -> Self {
        self.acceleration = Some(JointRange {
            min: min.to_vec(),
            max: max.to_vec(),
        });
        self
    }

    /// Checks lengths against `dof` and that every limit is finite and makes sense, for a robot
    /// with dynamics (torque limits required).
    pub fn validate(&self, dof: usize) -> Result<()> {
        self.validate_joint_ranges(dof)?;
        if !self.has_torque() {
            return Err(Error::invalid(
                "limits.torque",
                "is required for a robot with dynamics: give `torque` (symmetric) or `torque_min` and `torque_max`",
            ));
        }
        self.validate_torque_kinds(dof)
    }

    /// Checks the limits for a robot without dynamics: joint velocity and acceleration only;
    /// every torque-type limit is refused, saying why.
    pub fn validate_kinematic(&self, dof: usize) -> Result<()> {
        self.validate_joint_ranges(dof)?;
        let torque_kinds = [
            ("limits.torque", self.has_torque()),
            ("limits.torque_speed", self.torque_speed.is_some()),
            ("limits.power", self.power.is_some()),
            ("limits.torque_rate", self.torque_rate.is_some()),
        ];
        if let Some((field, _)) = torque_kinds.into_iter().find(|(_, set)| *set) {
            return Err(Error::invalid(field, NO_DYNAMICS));
        }
        if let Some((field, _)) = self.tool.named().into_iter().find(|(_, v)| v.is_some()) {
            return Err(Error::invalid(
                field,
                "needs tool kinematics, and the kinematic robot has joints only; use a URDF robot or the built-in SCARA for tool limits",
            ));
        }
        Ok(())
    }

    fn validate_joint_ranges(&self, dof: usize) -> Result<()> {
        if let Some(j) = &self.jerk {
            check_len("limits.jerk", j, dof)?;
            check_positive("limits.jerk", j)?;
        }
        if let Some(v) = &self.velocity {
            v.validate("limits.velocity", dof)?;
        }
        if let Some(a) = &self.acceleration {
            a.validate("limits.acceleration", dof)?;
        }
        Ok(())
    }

    /// The torque-type limits (torque, torque–speed, power) and the tool limits.
    fn validate_torque_kinds(&self, dof: usize) -> Result<()> {
        check_len("limits.torque_min", &self.torque_min, dof)?;
        check_len("limits.torque_max", &self.torque_max, dof)?;
        check_finite("limits.torque_min", &self.torque_min)?;
        check_finite("limits.torque_max", &self.torque_max)?;
        for i in 0..dof {
            if self.torque_min[i] >= self.torque_max[i] {
                return Err(Error::invalid(
                    format!("limits.torque[{i}]"),
                    format!(
                        "the torque range of joint {} is empty: min {} ≥ max {} (give a positive symmetric limit, or torque_min < torque_max)",
                        i + 1,
                        self.torque_min[i],
                        self.torque_max[i]
                    ),
                ));
            }
        }
        if let Some(line) = &self.torque_speed {
            check_len("limits.torque_speed.stall", &line.stall, dof)?;
            check_positive("limits.torque_speed.stall", &line.stall)?;
            check_len(
                "limits.torque_speed.no_load_speed",
                &line.no_load_speed,
                dof,
            )?;
            check_positive("limits.torque_speed.no_load_speed", &line.no_load_speed)?;
        }
        if let Some(p) = &self.power {
            check_len("limits.power", p, dof)?;
            check_positive("limits.power", p)?;
        }
        if let Some(r) = &self.torque_rate {
            check_len("limits.torque_rate", r, dof)?;
            check_positive("limits.torque_rate", r)?;
        }
        for (field, v) in self.tool.named() {
            if let Some(v) = v {
                check_positive(field, &[v])?;
            }
        }
        Ok(())
    }
}

/// Why a torque-type limit or objective is refused for a robot without dynamics.
const NO_DYNAMICS: &str = "needs a dynamics model, and the kinematic robot has none (it knows joint velocity and acceleration limits only); use a URDF robot or the built-in SCARA for torque, torque-speed, power, friction and tool limits";

/// Objective weights of formulation §1: time + γ₁·thermal energy + γ₂·torque variation.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Objective {
    /// γ₁, weight of `∫ Σᵢ τᵢ²/τ̄ᵢ² dt`.
    pub energy: f64,
    /// γ₂, weight of `∫ Σᵢ |τ̇ᵢ|/τ̄ᵢ dt`.
    pub torque_variation: f64,
    /// τ̄, the torque normalisation; default `max(|τ_min|, |τ_max|)` per joint.
    pub torque_scale: Option<Vec<f64>>,
}

impl Objective {
    /// Minimum time only.
    pub fn time_only() -> Self {
        Self::default()
    }

    /// True when the objective is the duration alone.
    pub fn is_time_only(&self) -> bool {
        self.energy == 0.0 && self.torque_variation == 0.0
    }

    /// The torque scale τ̄ in force for `limits`.
    pub fn scale(&self, limits: &Limits) -> Vec<f64> {
        match &self.torque_scale {
            Some(s) => s.clone(),
            None => limits
                .torque_min
                .iter()
                .zip(&limits.torque_max)
                .map(|(lo, hi)| lo.abs().max(hi.abs()))
                .collect(),
        }
    }

    /// Checks the weights and the scale.
    pub fn validate(&self, dof: usize) -> Result<()> {
        for (field, w) in [
            ("objective.energy", self.energy),
            ("objective.torque_variation", self.torque_variation),
        ] {
            if !w.is_finite() || w < 0.0 {
                return Err(Error::invalid(
                    field,
                    format!("must be a finite weight ≥ 0, got {w}"),
                ));
            }
        }
        if let Some(s) = &self.torque_scale {
            check_len("objective.torque_scale", s, dof)?;
            check_positive("objective.torque_scale", s)?;
        }
        Ok(())
    }
}

/// Everything needed to compute a trajectory.
#[derive(Clone)]
pub struct Problem {
    /// The robot model.
    pub robot: Arc<dyn Robot>,
    /// The path in joint space, `q(s)` for `s ∈ [0, 1]`.
    pub path: Arc<dyn JointPath>,
    /// Actuator and joint limits.
    pub limits: Limits,
    /// Objective weights.
    pub objective: Objective,
    /// Path speeds at the ends.
    pub boundary: Boundary,
    /// The discretization grid.
    pub grid: Grid,
}

impl std::fmt::Debug for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Problem")
            .field("dof", &self.robot.dof())
            .field("limits", &self.limits)
            .field("objective", &self.objective)
            .field("boundary", &self.boundary)
            .field("grid_points", &self.grid.points().len())
            .finish()
    }
}

impl Problem {
    /// This problem with a grid point on every feature of its path ([`Grid::with_features`]):
    /// what the first solve needs to see the path (formulation §2.6).
    pub fn with_features_on_grid(&self, budget: usize) -> Result<Problem> {
        let grid = self.grid.with_features(&self.path.features(), budget)?;
        Ok(Problem {
            grid,
            ..self.clone()
        })
    }

    /// Checks every part against the robot's number of joints.
    pub fn validate(&self) -> Result<()> {
        let dof = self.robot.dof();
        if self.path.dof() != dof {
            return Err(Error::invalid(
                "path",
                format!("has {} joints but the robot has {dof}", self.path.dof()),
            ));
        }
        if !self.robot.has_dynamics() {
            self.validate_kinematic(dof)?;
        } else {
            self.validate_dynamic(dof)?;
        }
        self.validate_boundary_accelerations()?;
        self.check_zero_bounds()
    }

    /// Boundary accelerations are a third-order setting: without a jerk or torque-rate limit
    /// `s̈` is piecewise constant and the solver chooses it at the ends.
    fn validate_boundary_accelerations(&self) -> Result<()> {
        let b = &self.boundary;
        let given = [
            ("boundary.start_acceleration", b.start_acceleration),
            ("boundary.end_acceleration", b.end_acceleration),
        ];
        if let Some((field, _)) = given.into_iter().find(|(_, a)| a.is_some()) {
            if !self.limits.has_third_order() {
                return Err(Error::invalid(
                    field,
                    "applies with a jerk or torque-rate limit (`limits.jerk`, `limits.torque_rate`), which make s̈ continuous; without one the solver picks s̈ at the ends",
                ));
            }
        }
        let at_rest = [(b.start_speed, "start"), (b.end_speed, "end")];
        for ((field, a), (speed, end)) in given.into_iter().zip(at_rest) {
            if let Some(a) = a.filter(|a| *a != 0.0 && speed == 0.0) {
                return Err(Error::invalid(
                    field,
                    format!("a motion at rest at its {end} moves off with s̈ = 0 under a jerk limit (an acceleration step is what a jerk limit forbids); give a non-zero boundary speed with it, or drop it (got {a})"),
                ));
            }
        }
        Ok(())
    }

    /// Refuses, before any solving, a zero velocity or acceleration bound that its joint moves
    /// against on the grid (the path is sampled only when some bound is zero).
    fn check_zero_bounds(&self) -> Result<()> {
        let ranges = [
            (RangeKind::Velocity, &self.limits.velocity),
            (RangeKind::Acceleration, &self.limits.acceleration),
        ];
        if !ranges
            .iter()
            .any(|(_, r)| r.as_ref().is_some_and(JointRange::has_zero_bound))
        {
            return Ok(());
        }
        let n = self.robot.dof();
        let (mut q, mut ddq) = (vec![0.0; n], vec![0.0; n]);
        let mut points = Vec::with_capacity(self.grid.points().len());
        for &s in self.grid.points() {
            let mut dq = vec![0.0; n];
            self.path.eval(s, &mut q, &mut dq, &mut ddq)?;
            points.push((s, dq));
        }
        for (kind, range) in ranges {
            if let Some(range) = range {
                range.check_motion(kind, points.iter().map(|(s, d)| (*s, d.as_slice())))?;
            }
        }
        Ok(())
    }

    /// [`Problem::validate`] for a robot with dynamics.
    fn validate_dynamic(&self, dof: usize) -> Result<()> {
        self.limits.validate(dof)?;
        if self.limits.tool.any() {
            let zeros = vec![0.0; dof];
            if self.robot.tool_motion(&zeros, &zeros, &zeros).is_none() {
                let field = self
                    .limits
                    .tool
                    .named()
                    .into_iter()
                    .find(|(_, v)| v.is_some());
                return Err(Error::invalid(
                    field.map_or("limits", |(f, _)| f),
                    "needs a robot with tool kinematics (a URDF arm or the built-in SCARA)",
                ));
            }
        }
        self.objective.validate(dof)?;
        self.boundary.validate()
    }

    /// [`Problem::validate`] for a robot without dynamics: no torque-type limit, no objective
    /// term that weighs torques.
    fn validate_kinematic(&self, dof: usize) -> Result<()> {
        self.limits.validate_kinematic(dof)?;
        let o = &self.objective;
        let torque_terms = [
            ("objective.energy", o.energy != 0.0),
            ("objective.torque_variation", o.torque_variation != 0.0),
            ("objective.torque_scale", o.torque_scale.is_some()),
        ];
        if let Some((field, _)) = torque_terms.into_iter().find(|(_, set)| *set) {
            return Err(Error::invalid(field, NO_DYNAMICS));
        }
        self.boundary.validate()
    }
}
