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
//! assert!(solution.guarantee().is_some_and(|g| g.satisfied));
//! ```

pub mod budget;
pub mod constraints;
pub mod discrete;
pub mod error;
pub mod guarantee;
pub mod input;
pub mod objective;
pub mod path;
pub mod problem;
pub mod profile;
pub mod refine;
pub mod robot;
pub mod samples;
pub mod scp;
pub mod series;
pub mod simulate;
pub mod solution;
pub mod solve;
pub mod trajectory;

use std::sync::Arc;

pub use constraints::{Constraint, Constraints, LimitSet, Row};
pub use discrete::DiscreteProblem;
pub use error::{Error, InfeasibleAt, LimitKind, Result};
pub use guarantee::{solve_by_tightening, solve_within_limits, GuaranteeReport, LimitGuarantee};
pub use objective::ObjectiveTerms;
pub use path::{EllipticArc, IkPath, JointPath, Line, ToolPath};
pub use path::{JointSplinePath, LimitPolicy, PositionViolation, SplineEnds};
pub use problem::{Boundary, Grid, Limits, Objective, Problem, ToolLimits, TorqueSpeedLine};
pub use profile::Profile;
pub use robot::{Robot, Scara, ScaraParams};
pub use robot::{UrdfOptions, UrdfRobot};
pub use samples::PathSamples;
pub use series::JointSeries;
pub use solution::Solution;
pub use solve::{
    solve, SolveOptions, SolveStatus, Solver, SolverChoice, SolverReport, SolverSettings,
};
pub use trajectory::{LimitRatios, Trajectory};

/// The seed problem of formulation §3: the SCARA on its ellipse under the default torque limits.
pub fn demo_problem(grid_points: usize) -> Result<Problem> {
    let robot: Arc<dyn Robot> = Arc::new(Scara::seed());
    let tool = EllipticArc::ellipse([0.0, 0.3, 0.2], [0.35, 0.0, 0.0], [0.0, 0.0, 0.1], 0.0)?;
    let path = IkPath::new(robot.clone(), Arc::new(tool))?;
    Ok(Problem {
        robot,
        path: Arc::new(path),
        limits: Limits::symmetric(&[8.0, 4.0, 1.0, 15.0]),
        objective: Objective::time_only(),
        boundary: Boundary::default(),
        grid: Grid::uniform(grid_points)?,
    })
}
