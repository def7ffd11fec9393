//! One error type for the library. Every variant says *where* (which `s`, which joint, which
//! field) and, where it can, what to change.

use std::fmt;

/// Which kind of limit a constraint row or a bound comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LimitKind {
    Torque,
    Velocity,
    Acceleration,
    Boundary,
}

impl fmt::Display for LimitKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            LimitKind::Torque => "torque",
            LimitKind::Velocity => "velocity",
            LimitKind::Acceleration => "acceleration",
            LimitKind::Boundary => "boundary speed",
        })
    }
}

/// Where on the path and on which joint an infeasibility was found.
#[derive(Debug, Clone, PartialEq)]
pub struct InfeasibleAt {
    /// Path parameter where no speed is feasible (first such point).
    pub s: f64,
    /// The joint whose limit binds there (0-based), if one can be named.
    pub joint: Option<usize>,
    /// The kind of limit that binds.
    pub limit: LimitKind,
    /// A human explanation, including the limit that would make it feasible where computable.
    pub detail: String,
}

/// Errors of the ctopp library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A parameter or input value is out of its domain (NaN, negative mass, wrong length...).
    #[error("invalid {field}: {why}")]
    InvalidInput { field: String, why: String },

    /// The tool pose at `s` cannot be reached by the robot.
    #[error("the path point at s = {s:.6} (x = {x:.4}, y = {y:.4}, z = {z:.4}, yaw = {yaw:.4}) is unreachable: {why}; move or shrink the path to stay inside the robot's workspace", x = point[0], y = point[1], z = point[2], yaw = point[3])]
    Unreachable {
        s: f64,
        point: [f64; 4],
        why: String,
    },

    /// The robot is singular at `s`: the path derivatives `q'`, `q''` do not exist there.
    #[error("the path passes through a singular configuration at s = {s:.6} (x = {x:.4}, y = {y:.4}, z = {z:.4}, yaw = {yaw:.4}): {why}; move the path away from it (e.g. keep the arm from stretching out or folding fully)", x = point[0], y = point[1], z = point[2], yaw = point[3])]
    Singular {
        s: f64,
        point: [f64; 4],
        why: String,
    },

    /// No trajectory satisfies the limits.
    #[error("{}", infeasible_message(.0))]
    Infeasible(InfeasibleAt),

    /// The problem is infeasible but the solver cannot say where.
    #[error("the problem is infeasible ({solver} reported {status}); no timing of this path satisfies all limits — relax the limits or the boundary speeds")]
    InfeasibleUnlocated { solver: String, status: String },

    /// A URDF file (or an element of it, named in `at`) that cannot be used as given.
    #[error("URDF {at}: {why}")]
    Urdf { at: String, why: String },

    /// The numerical solver failed without a certificate either way.
    #[error("the {solver} solver stopped without a certified solution: {status} after {iterations} iterations")]
    SolverFailed {
        solver: String,
        status: String,
        iterations: u32,
    },

    /// The guaranteed mode could not bring every sampled limit within its tolerance: `what`
    /// says which limit, where and by how much, and what to change.
    #[error("the limits do not hold within the tolerance on the sampled trajectory: {what}")]
    LimitsNotHeld { what: String },
}

fn infeasible_message(at: &InfeasibleAt) -> String {
    let joint = match at.joint {
        Some(j) => format!(" on joint {}", j + 1),
        None => String::new(),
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
