//! One error type for the library. Every variant says *where* (which `s`, which joint, which
//! field) and, where it can, what to change.

use std::fmt;

/// Which kind of limit a constraint row or a bound comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum LimitKind {
    /// Joint torque (force) limits.
    Torque,
    /// Joint velocity limits.
    Velocity,
    /// Joint acceleration limits.
    Acceleration,
    /// The path speeds at the two ends.
    Boundary,
    /// A motor's torque–speed line `|τ| ≤ S (1 − |q̇|/ω₀)`.
    TorqueSpeed,
    /// A drive's power limit `|τ q̇| ≤ P`.
    Power,
    /// `‖ṗ‖` of the tool (tip origin).
    ToolSpeed,
    /// `‖ω‖` of the tool frame.
    ToolAngularSpeed,
    /// `‖p̈‖` of the tool (tip origin).
    ToolAcceleration,
    /// Joint jerk limits `|q⃛| ≤ J` (formulation §8).
    Jerk,
    /// Joint torque-rate limits `|τ̇| ≤ R` (formulation §8).
    TorqueRate,
}

/// What a limit kind bounds: each joint, the tool, or the path speed itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LimitScope {
    /// One component per joint.
    Joint,
    /// One component: the tool (tip).
    Tool,
    /// The path speed at the ends.
    Path,
}

/// Everything that describes a kind outside the rows, in one place: every match here is
/// exhaustive, so a new kind is labelled everywhere once it is labelled here.
impl LimitKind {
    /// The kind's name in messages ("torque", "tool speed").
    pub fn name(self) -> &'static str {
        match self {
            LimitKind::Torque => "torque",
            LimitKind::Velocity => "velocity",
            LimitKind::Acceleration => "acceleration",
            LimitKind::Boundary => "boundary speed",
            LimitKind::TorqueSpeed => "torque–speed",
            LimitKind::Power => "power",
            LimitKind::ToolSpeed => "tool speed",
            LimitKind::ToolAngularSpeed => "tool angular speed",
            LimitKind::ToolAcceleration => "tool acceleration",
            LimitKind::Jerk => "jerk",
            LimitKind::TorqueRate => "torque rate",
        }
    }

    /// Whether the kind bounds each joint, the tool or the path speed.
    pub fn scope(self) -> LimitScope {
        match self {
            LimitKind::Torque
            | LimitKind::Velocity
            | LimitKind::Acceleration
            | LimitKind::TorqueSpeed
            | LimitKind::Power
            | LimitKind::Jerk
            | LimitKind::TorqueRate => LimitScope::Joint,
            LimitKind::ToolSpeed | LimitKind::ToolAngularSpeed | LimitKind::ToolAcceleration => {
                LimitScope::Tool
            }
            LimitKind::Boundary => LimitScope::Path,
        }
    }

    /// Whether the kind bounds the tool (one component) rather than each joint.
    pub fn is_tool(self) -> bool {
        self.scope() == LimitScope::Tool
    }

    /// The limited quantity as a symbol (`|τ|`, `‖ṗ‖`), for ratio labels.
    pub fn symbol(self) -> &'static str {
        match self {
            LimitKind::Torque => "|τ|",
            LimitKind::Velocity => "|q̇|",
            LimitKind::Acceleration => "|q̈|",
            LimitKind::Boundary => "ṡ",
            LimitKind::TorqueSpeed => "|τ|+(S/ω₀)|q̇|",
            LimitKind::Power => "|τ q̇|",
            LimitKind::ToolSpeed => "‖ṗ‖",
            LimitKind::ToolAngularSpeed => "‖ω‖",
            LimitKind::ToolAcceleration => "‖p̈‖",
            LimitKind::Jerk => "|q⃛|",
            LimitKind::TorqueRate => "|τ̇|",
        }
    }

    /// The unit of the limited value, for a revolute joint or (`prismatic`) a prismatic one;
    /// tool and path kinds have one unit.
    pub fn unit(self, prismatic: bool) -> &'static str {
        match (self, prismatic) {
            (LimitKind::Torque | LimitKind::TorqueSpeed, false) => "N·m",
            (LimitKind::Torque | LimitKind::TorqueSpeed, true) => "N",
            (LimitKind::Velocity, false) => "rad/s",
            (LimitKind::Velocity, true) => "m/s",
            (LimitKind::Acceleration, false) => "rad/s²",
            (LimitKind::Acceleration, true) => "m/s²",
            (LimitKind::Power, _) => "W",
            (LimitKind::Boundary, _) => "1/s",
            (LimitKind::ToolSpeed, _) => "m/s",
            (LimitKind::ToolAngularSpeed, _) => "rad/s",
            (LimitKind::ToolAcceleration, _) => "m/s²",
            (LimitKind::Jerk, false) => "rad/s³",
            (LimitKind::Jerk, true) => "m/s³",
            (LimitKind::TorqueRate, false) => "N·m/s",
            (LimitKind::TorqueRate, true) => "N/s",
        }
    }

    /// The unit in words for a joint of either type ("N·m (N for prismatic joints)").
    pub fn units(self) -> String {
        let (revolute, prismatic) = (self.unit(false), self.unit(true));
        if revolute == prismatic {
            revolute.to_string()
        } else {
            format!("{revolute} ({prismatic} for prismatic joints)")
        }
    }

    /// The problem-file field that sets the kind (`limits.torque`, `limits.tool_speed`;
    /// `boundary` for the end speeds).
    pub fn field(self) -> &'static str {
        match self {
            LimitKind::Torque => "limits.torque",
            LimitKind::Velocity => "limits.velocity",
            LimitKind::Acceleration => "limits.acceleration",
            LimitKind::Boundary => "boundary",
            LimitKind::TorqueSpeed => "limits.torque_speed.stall",
            LimitKind::Power => "limits.power",
            LimitKind::ToolSpeed => "limits.tool_speed",
            LimitKind::ToolAngularSpeed => "limits.tool_angular_speed",
            LimitKind::ToolAcceleration => "limits.tool_acceleration",
            LimitKind::Jerk => "limits.jerk",
            LimitKind::TorqueRate => "limits.torque_rate",
        }
    }

    /// The field of component `i` (`limits.torque[2]`; the field itself for a tool or path
    /// kind).
    pub fn field_at(self, i: usize) -> String {
        match self.scope() {
            LimitScope::Joint => format!("{}[{i}]", self.field()),
            LimitScope::Tool | LimitScope::Path => self.field().to_string(),
        }
    }

    /// Component `i` in messages: "joint i+1", "the tool" or "the path".
    pub fn component_name(self, i: usize) -> String {
        match self.scope() {
            LimitScope::Joint => format!("joint {}", i + 1),
            LimitScope::Tool => "the tool".into(),
            LimitScope::Path => "the path".into(),
        }
    }
}

impl fmt::Display for LimitKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How the inverse kinematics of a tool pose path failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IkFailure {
    /// No joint position reaches the pose (the closest one found is named).
    Unreachable,
    /// Newton's method did not reach the pose within its iteration budget.
    NotConverged,
    /// The task Jacobian is (nearly) rank deficient there.
    Singular,
    /// A joint leaves its position limits.
    PositionLimit,
    /// The joint solution jumped to another IK branch between neighbouring samples.
    BranchJump,
}

impl fmt::Display for IkFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            IkFailure::Unreachable => "is unreachable",
            IkFailure::NotConverged => "was not reached: the inverse kinematics did not converge",
            IkFailure::Singular => "is at a singular configuration",
            IkFailure::PositionLimit => "takes a joint beyond its position limits",
            IkFailure::BranchJump => "makes the inverse kinematics jump to another branch",
        })
    }
}

/// Where on the path and on which joint an infeasibility was found.
#[derive(Debug, Clone, PartialEq)]
pub struct InfeasibleAt {
    /// Path parameter where no speed is feasible (first such point).
    pub s: f64,
    /// The joint (or component) whose limit binds there (0-based), if one can be named.
    pub joint: Option<usize>,
    /// The kind of limit that binds.
    pub limit: LimitKind,
    /// A human explanation, including the limit that would make it feasible where computable.
    pub detail: String,
    /// Where the start speed is what fails: the bound the rows allow on it.
    pub start_speed: Option<StartSpeedBound>,
}

/// A start speed outside what the limits allow from `s = 0`, and the bound to set instead.
#[derive(Debug, Clone, PartialEq)]
pub struct StartSpeedBound {
    /// The start speed given.
    pub given: f64,
    /// The largest (too high) or smallest (too low) start speed allowed, rounded to 6 decimals
    /// towards the feasible side, so that the printed value itself is allowed.
    pub bound: f64,
    /// Whether the given speed is above the bound.
    pub too_high: bool,
    /// The joint (0-based) and limit kind that set the bound on the first interval, if known.
    pub binding: Option<(usize, LimitKind)>,
    /// Whether a solve from `bound` in the mode that was run succeeded.
    pub verified: bool,
}

impl StartSpeedBound {
    /// The bound for a given start speed from the exact bound on `ṡ₀` (rounded here).
    pub fn new(
        given: f64,
        exact: f64,
        too_high: bool,
        binding: Option<(usize, LimitKind)>,
    ) -> Self {
        let scaled = exact.max(0.0) * 1e6;
        let rounded = if too_high {
            scaled.floor()
        } else {
            scaled.ceil()
        };
        StartSpeedBound {
            given,
            bound: rounded / 1e6,
            too_high,
            binding,
            verified: false,
        }
    }

    /// The explanation for [`InfeasibleAt::detail`].
    pub fn detail(&self) -> String {
        let by = match self.binding {
            Some((joint, kind)) => format!(
                " (bound by joint {}'s {kind} limit on the first interval)",
                joint + 1
            ),
            None => String::new(),
        };
        let checked = if self.verified {
            "; a solve from it in this mode succeeds"
        } else {
            ""
        };
        format!(
            "the start speed ṡ₀ = {:.6} is too {}: the path can be followed only from ṡ₀ {} {:.6}{by}{checked}; set the start speed accordingly",
            self.given,
            if self.too_high { "high" } else { "low" },
            if self.too_high { "≤" } else { "≥" },
            self.bound
        )
    }
}

/// How an iterative solver stopped without a certified solution (Clarabel's statuses).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Termination {
    /// A certificate of primal infeasibility: no profile satisfies the rows.
    PrimalInfeasible,
    /// Primal infeasibility to reduced accuracy.
    AlmostPrimalInfeasible,
    /// A certificate of dual infeasibility (unbounded objective).
    DualInfeasible,
    /// Dual infeasibility to reduced accuracy.
    AlmostDualInfeasible,
    /// The iteration limit was reached.
    MaxIterations,
    /// The time limit was reached.
    MaxTime,
    /// A numerical error (e.g. a failed factorization).
    NumericalError,
    /// The iterates stopped making progress.
    InsufficientProgress,
    /// Any other stop (not solved).
    Unsolved,
}

impl Termination {
    /// Whether this status certifies (perhaps to reduced accuracy) that the problem is infeasible.
    pub fn is_infeasible(self) -> bool {
        matches!(
            self,
            Termination::PrimalInfeasible | Termination::AlmostPrimalInfeasible
        )
    }
}

impl fmt::Display for Termination {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Termination::PrimalInfeasible => "primal infeasible",
            Termination::AlmostPrimalInfeasible => "primal infeasible (reduced accuracy)",
            Termination::DualInfeasible => "dual infeasible",
            Termination::AlmostDualInfeasible => "dual infeasible (reduced accuracy)",
            Termination::MaxIterations => "the iteration limit",
            Termination::MaxTime => "the time limit",
            Termination::NumericalError => "a numerical error",
            Termination::InsufficientProgress => "insufficient progress",
            Termination::Unsolved => "unsolved",
        })
    }
}

/// The stage of the pipeline where a numerical failure happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Stage {
    /// Timing a profile (`Δt_k` from `b`).
    Timing,
    /// The reachability solver's forward pass.
    Reachability,
    /// Setting up the conic program for the interior-point solver.
    ConicSetup,
    /// Integrating the robot's motion (simulation).
    Simulation,
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Stage::Timing => "timing the profile",
            Stage::Reachability => "the reachability forward pass",
            Stage::ConicSetup => "the conic program's setup",
            Stage::Simulation => "the simulation",
        })
    }
}

/// The algorithm behind a solve: which one ran, in reports and errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum SolverKind {
    /// Reachability analysis (formulation §2.3).
    Reachability,
    /// ctopp's interior point on the banded path form of the SOCP (formulation §2.5).
    PathIpm,
    /// ctopp's interior point on the general conic program.
    ConicIpm,
    /// Clarabel on the same conic program.
    Clarabel,
    /// ctopp's banded interior point on a program of the third-order iteration (formulation §8).
    ThirdOrderIpm,
}

impl SolverKind {
    /// Whether this is ctopp's own interior point (path or conic form).
    pub fn is_interior_point(self) -> bool {
        matches!(
            self,
            SolverKind::PathIpm | SolverKind::ConicIpm | SolverKind::ThirdOrderIpm
        )
    }
}

impl fmt::Display for SolverKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SolverKind::Reachability => "reachability",
            SolverKind::PathIpm => "interior-point (path form)",
            SolverKind::ConicIpm => "interior-point (conic)",
            SolverKind::Clarabel => "Clarabel",
            SolverKind::ThirdOrderIpm => "interior-point (third-order, banded)",
        })
    }
}

/// One solve that ran, and why its answer was kept or left: the fallbacks are visible.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Attempt {
    /// The algorithm.
    pub solver: SolverKind,
    /// Whether its answer is the one returned.
    pub kept: bool,
    /// Why it was left for the next one (empty when kept).
    pub why: String,
    /// The guaranteed mode's round it belongs to (0: the first solve, and outside that mode).
    pub round: usize,
}

/// The largest excess over a limit: where, which limit and component, and by how much.
#[derive(Debug, Clone, PartialEq)]
pub struct Excess {
    /// Path parameter.
    pub s: f64,
    /// The kind of limit.
    pub limit: LimitKind,
    /// Its component (the joint, for joint limits).
    pub component: usize,
    /// A name for the component ("joint 2", "the tool").
    pub name: String,
    /// `value/limit`.
    pub ratio: f64,
}

impl fmt::Display for Excess {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} {} reaches {:.4} × its limit at s = {:.6}",
            self.name, self.limit, self.ratio, self.s
        )
    }
}

/// What ran out in the guaranteed mode, with the settings
/// ([`LimitGuarantee`](crate::strategy::guarantee::LimitGuarantee)'s fields) to raise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GuaranteeBudget {
    /// The next refinement would pass `max_points`.
    GridPoints {
        /// Points of the last grid.
        points: usize,
        /// The `max_points` setting.
        max_points: usize,
    },
    /// `max_rounds` solves were not enough.
    Rounds {
        /// The `max_rounds` setting.
        max_rounds: usize,
        /// Points of the grid as given.
        initial_points: usize,
    },
}

impl fmt::Display for GuaranteeBudget {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GuaranteeBudget::GridPoints { points, max_points } => write!(
                f,
                "the grid reached {points} points and the next refinement would pass max_points = {max_points}"
            ),
            GuaranteeBudget::Rounds {
                max_rounds,
                initial_points,
            } => write!(
                f,
                "{max_rounds} solves (max_rounds) were not enough from a grid of {initial_points} points"
            ),
        }
    }
}

/// Whether the guaranteed mode's last resort, tightened rows, ran and how it went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TighteningOutcome {
    /// Not tried (no round was left for it).
    NotTried,
    /// Tried; the limit still does not hold.
    NotEnough,
    /// The tightened rows were infeasible.
    Infeasible,
}

impl TighteningOutcome {
    fn suffix(&self) -> &'static str {
        match self {
            TighteningOutcome::NotTried => "",
            TighteningOutcome::NotEnough => ", even after tightening the rows",
            TighteningOutcome::Infeasible => ", and tightening the rows made them infeasible",
        }
    }
}

/// Errors of the ctopp library.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter or input value is out of its domain (NaN, negative mass, wrong length...).
    /// `field` is the library's name for it, e.g. `limits.velocity[2]` (a field of [`Problem`](crate::Problem)).
    #[error("invalid {field}: {why}")]
    InvalidInput {
        /// The field, as a path into the library's types.
        field: String,
        /// What is wrong and what would be accepted.
        why: String,
    },

    /// The tool pose at `s` cannot be reached by the robot.
    #[error("the path point at s = {s:.6} (x = {x:.4}, y = {y:.4}, z = {z:.4}, yaw = {yaw:.4}) is unreachable: {why}; move or shrink the path to stay inside the robot's workspace", x = point[0], y = point[1], z = point[2], yaw = point[3])]
    Unreachable {
        /// Path parameter.
        s: f64,
        /// The tool pose `(x, y, z, yaw)`.
        point: [f64; 4],
        /// Why the inverse kinematics fails there.
        why: String,
    },

    /// The robot is singular at `s`: the path derivatives `q'`, `q''` do not exist there.
    #[error("the path passes through a singular configuration at s = {s:.6} (x = {x:.4}, y = {y:.4}, z = {z:.4}, yaw = {yaw:.4}): {why}; move the path away from it (e.g. keep the arm from stretching out or folding fully)", x = point[0], y = point[1], z = point[2], yaw = point[3])]
    Singular {
        /// Path parameter.
        s: f64,
        /// The tool pose `(x, y, z, yaw)`.
        point: [f64; 4],
        /// The singularity measure found.
        why: String,
    },

    /// The inverse kinematics of a tool pose path (URDF arms) fails at `s`.
    #[error("the tool pose at s = {s:.6} (position [{:.4}, {:.4}, {:.4}] m, rpy [{:.4}, {:.4}, {:.4}] rad) {failure}: {why}", position[0], position[1], position[2], rpy[0], rpy[1], rpy[2])]
    ToolPose {
        /// Path parameter.
        s: f64,
        /// The target tip position in the base frame (m).
        position: [f64; 3],
        /// The target orientation as URDF roll-pitch-yaw (rad).
        rpy: [f64; 3],
        /// What went wrong.
        failure: IkFailure,
        /// Details: the residual, the measure or the joint concerned.
        why: String,
    },

    /// No trajectory satisfies the limits.
    #[error("{}", infeasible_message(.0))]
    Infeasible(InfeasibleAt),

    /// The solve was cancelled through its [`Cancel`](crate::cancel::Cancel) token.
    #[error("the solve was cancelled")]
    Cancelled,

    /// The problem is infeasible but the solver cannot say where.
    #[error("the problem is infeasible (the {solver} solver found it {status}); no timing of this path satisfies all limits — relax the limits or the boundary speeds")]
    InfeasibleUnlocated {
        /// The solver that found it.
        solver: SolverKind,
        /// Its status.
        status: Termination,
    },

    /// A URDF file (or an element of it, named in `at`) that cannot be used as given.
    #[error("URDF {at}: {why}")]
    Urdf {
        /// The file and element.
        at: String,
        /// What is wrong.
        why: String,
    },

    /// The numerical solver stopped without a certificate either way.
    #[error("the {solver} solver stopped without a certified solution: {status} after {iterations} iterations{}", likely_cause.as_ref().map_or(String::new(), |c| format!("; likely cause: {c}")))]
    SolverFailed {
        /// The solver.
        solver: SolverKind,
        /// How it stopped.
        status: Termination,
        /// Iterations done.
        iterations: u32,
        /// What in the problem likely made it fail (scaling, grid size), where known.
        likely_cause: Option<String>,
    },

    /// The guaranteed mode could not bring every sampled limit within its tolerance: which limit,
    /// where and by how much, what ran out, and the settings to change.
    #[error("the limits do not hold within the tolerance on the sampled trajectory: {} (tolerance {} %){}: {ran_out}; raise that setting, allow a larger tolerance, or take the plain grid solution", worst.as_ref().map_or("a limit is exceeded".to_string(), |w| w.to_string()), tolerance * 100.0, tightening.suffix())]
    LimitsNotHeld {
        /// The largest excess found, if located.
        worst: Option<Excess>,
        /// The guaranteed mode's tolerance.
        tolerance: f64,
        /// The budget that ran out.
        ran_out: GuaranteeBudget,
        /// Whether rows were tightened as the last resort, and how that went.
        tightening: TighteningOutcome,
    },

    /// The chosen solver cannot take this problem (an objective or a limit kind it lacks).
    #[error("the {solver} solver cannot solve this problem: {why}")]
    Unsupported {
        /// The solver.
        solver: SolverKind,
        /// What it lacks and which solver to use instead.
        why: String,
    },

    /// A computation failed numerically at `stage`.
    #[error("numerical failure in {stage}: {why}")]
    Numerical {
        /// Where.
        stage: Stage,
        /// What happened.
        why: String,
    },

    /// A solver's result that does not hold up against its own rows, the limits or its
    /// certificate, or a grid that does not resolve the path ([`crate::solver::check`]).
    #[error(transparent)]
    Unreliable(#[from] CheckFailure),

    /// A file could not be read. (The operating system's error is part of the message, not a
    /// `source`, so an error chain does not print it twice.)
    #[error("cannot read {}: {reason}", path.display())]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The operating system's error.
        reason: std::io::Error,
    },
}

fn infeasible_message(at: &InfeasibleAt) -> String {
    // "on joint 2" for a joint's limit; a tool limit has one component, the tool itself.
    let joint = match (at.joint, at.limit.scope()) {
        (Some(j), LimitScope::Joint) => format!(" on joint {}", j + 1),
        (_, LimitScope::Tool) => " of the tool".to_string(),
        _ => String::new(),
    };
    format!(
        "infeasible: from s = {:.6} on, no speed satisfies the {} limit{}: {}",
        at.s, at.limit, joint, at.detail
    )
}

impl Error {
    /// Shorthand for [`Error::InvalidInput`].
    pub fn invalid(field: impl Into<String>, why: impl Into<String>) -> Self {
        Error::InvalidInput {
            field: field.into(),
            why: why.into(),
        }
    }
}

/// Result alias of the library.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Checks that every value is finite, naming the field and index of the first one that is not.
pub fn check_finite(field: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::invalid(
            format!("{field}[{i}]"),
            format!("must be a finite number, got {}", values[i]),
        )),
    }
}

/// Checks that every value is finite and strictly positive.
pub fn check_positive(field: &str, values: &[f64]) -> Result<()> {
    check_finite(field, values)?;
    match values.iter().position(|v| *v <= 0.0) {
        None => Ok(()),
        Some(i) => Err(Error::invalid(
            format!("{field}[{i}]"),
            format!("must be greater than zero, got {}", values[i]),
        )),
    }
}

/// Checks a vector's length against the robot's number of joints.
pub fn check_len(field: &str, values: &[f64], dof: usize) -> Result<()> {
    if values.len() == dof {
        Ok(())
    } else {
        Err(Error::invalid(
            field,
            format!(
                "has {} values but the robot has {dof} joints: give one value per joint",
                values.len()
            ),
        ))
    }
}

/// A solver result that does not hold up, with where and what to change.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckFailure {
    /// Path parameter of the offending interval's start (or grid point).
    pub s: f64,
    /// Interval (or grid point) index.
    pub interval: usize,
    /// The joint whose limit is broken, where one is.
    pub joint: Option<usize>,
    /// The kind of limit (or [`LimitKind::Boundary`] for the certificate / boundary speeds).
    pub limit: LimitKind,
    /// What was found, in words with the numbers.
    pub what: String,
    /// What to change.
    pub advice: String,
}

impl std::fmt::Display for CheckFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}; {}", self.what, self.advice)
    }
}

impl std::error::Error for CheckFailure {}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [LimitKind; 9] = [
        LimitKind::Torque,
        LimitKind::Velocity,
        LimitKind::Acceleration,
        LimitKind::Boundary,
        LimitKind::TorqueSpeed,
        LimitKind::Power,
        LimitKind::ToolSpeed,
        LimitKind::ToolAngularSpeed,
        LimitKind::ToolAcceleration,
    ];

    #[test]
    fn every_limit_kind_names_its_own_field_unit_and_component() {
        for kind in ALL {
            let field = kind.field_at(2);
            match kind.scope() {
                LimitScope::Joint => {
                    assert!(
                        field.starts_with("limits.") && field.ends_with("[2]"),
                        "{field}"
                    );
                    assert_eq!(kind.component_name(2), "joint 3");
                }
                LimitScope::Tool => {
                    assert!(field.starts_with("limits.tool_"), "{field}");
                    assert_eq!(kind.component_name(0), "the tool");
                }
                LimitScope::Path => assert_eq!(field, "boundary"),
            }
            assert!(!kind.unit(false).is_empty() && !kind.unit(true).is_empty());
        }
        // the fields of distinct kinds differ (the old fallback named torque–speed and power
        // "boundary")
        let fields: std::collections::BTreeSet<_> = ALL.iter().map(|k| k.field()).collect();
        assert_eq!(fields.len(), ALL.len());
        assert_eq!(LimitKind::Power.units(), "W");
        assert_eq!(LimitKind::Torque.units(), "N·m (N for prismatic joints)");
    }

    #[test]
    fn an_infeasible_tool_limit_is_not_put_on_a_joint() {
        for kind in ALL {
            let at = InfeasibleAt {
                start_speed: None,
                s: 0.5,
                joint: Some(0),
                limit: kind,
                detail: String::new(),
            };
            let text = Error::Infeasible(at).to_string();
            match kind.scope() {
                LimitScope::Joint => assert!(text.contains("on joint 1"), "{text}"),
                LimitScope::Tool => {
                    assert!(
                        !text.contains("joint") && text.contains("of the tool"),
                        "{text}"
                    )
                }
                LimitScope::Path => assert!(!text.contains("joint"), "{text}"),
            }
        }
    }
}
