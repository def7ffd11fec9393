#![warn(missing_docs)]
//! # ctopp — time-optimal trajectories along a path by convex optimization
//!
//! Data flows one way (see `docs/formulation.md` for the math), one module per stage:
//! [`Problem`] (`problem`) → [`DiscreteProblem`] (`discrete`: [`PathSamples`] from `samples`,
//! the [`LimitSet`] and its rows [`Constraints`] from `constraints`) → a [`Solver`] (`solve`)
//! → [`Solution`] (`solution`, holding the [`Profile`] of `profile`) → [`Trajectory`]
//! (`trajectory`). The guaranteed mode (`guarantee`) wraps a solver and changes rows only
//! through [`Constraints::tightened`].
//!
//! ```
//! use ctopp::{demo_problem, solve, SolveOptions};
//! let problem = demo_problem(101).unwrap();
//! let solution = solve(&problem, &SolveOptions::default()).unwrap();
//! assert!(solution.terms().duration > 1.0 && solution.terms().duration < 1.2);
//! let g = solution.guarantee().unwrap();
//! assert!(g.max_violation.max() <= g.tolerance);
//! ```

pub mod cancel;
pub mod discrete;
pub mod error;
pub mod input;
pub mod model;
pub mod outcome;
pub mod pipeline;
pub mod series;
pub mod solver;
pub mod strategy;

pub use cancel::Cancel;
pub use discrete::constraints::{Constraint, Constraints, LimitSet, Row};
pub use discrete::problem::DiscreteProblem;
pub use discrete::samples::PathSamples;
pub use error::{Error, InfeasibleAt, LimitKind, Result};
pub use model::boundary::Boundary;
pub use model::demo::demo_problem;
pub use model::grid::Grid;
pub use model::path::{EllipticArc, IkPath, JointPath, Line, ToolPath};
pub use model::path::{JointSplinePath, LimitPolicy, PositionViolation, SplineEnds};
pub use model::problem::{JointRange, Limits, Objective, Problem};
pub use model::problem::{ToolLimits, TorqueSpeedLine};
pub use model::robot::{KinematicRobot, LinkPlacement, Robot, Scara, ScaraParams};
pub use model::robot::{UrdfOptions, UrdfRobot};
pub use outcome::objective::ObjectiveTerms;
pub use outcome::report::{GuaranteeReport, ScpReport, ThirdOrderReport};
pub use outcome::solution::Solution;
pub use outcome::trajectory::{LimitRatios, Trajectory};
pub use pipeline::{solve, SolveOptions};
pub use series::JointSeries;
pub use solver::profile::Profile;
pub use solver::{SolveStatus, Solver, SolverChoice, SolverReport, SolverSettings};
pub use strategy::guarantee::{solve_by_tightening, solve_within_limits, LimitGuarantee};
