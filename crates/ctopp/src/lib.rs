//! # ctopp — time-optimal trajectories along a path by convex optimization
//!
//! Data flows one way (see `SPEC.md` for the math):
//! robot + path → [`PathSamples`] → [`Constraints`] → solver → [`Profile`] → [`Trajectory`].
//!
//! ```
//! use ctopp::{demo_problem, solve, SolverSettings};
//! let problem = demo_problem(101).unwrap();
//! let solution = solve(&problem, &SolverSettings::default()).unwrap();
//! assert!(solution.terms.duration > 1.0 && solution.terms.duration < 1.2);
//! ```

pub mod bench;
pub mod constraints;
pub mod error;
pub mod guarantee;
pub mod objective;
pub mod path;
pub mod problem;
pub mod profile;
pub mod refine;
pub mod robot;
pub mod samples;
pub mod simulate;
pub mod solve;
pub mod trajectory;

use std::sync::Arc;
use std::time::{Duration, Instant};

pub use constraints::{Constraints, Row};
pub use error::{Error, InfeasibleAt, LimitKind, Result};
pub use guarantee::{solve_within_limits, GuaranteeReport, LimitGuarantee};
pub use objective::ObjectiveTerms;
pub use path::{EllipticArc, IkPath, JointPath, Line, ToolPath};
pub use path::{JointSplinePath, LimitPolicy, PositionViolation, SplineEnds};
pub use problem::{Boundary, Grid, Limits, Objective, Problem};
pub use profile::Profile;
pub use robot::{Robot, Scara, ScaraParams};
pub use robot::{UrdfOptions, UrdfRobot};
pub use samples::PathSamples;
pub use solve::{SolveStatus, SolverChoice, SolverReport, SolverSettings};
pub use trajectory::{LimitRatios, Trajectory};

/// A solved problem: the profile, how it was obtained, and its objective terms.
#[derive(Debug, Clone)]
pub struct Solution {
    pub profile: Profile,
    pub report: SolverReport,
    pub terms: ObjectiveTerms,
    /// Shared, so that re-solves on tightened rows (guaranteed mode) need not copy it.
    pub samples: Arc<PathSamples>,
    pub constraints: Constraints,
    /// Path evaluation and constraint building.
    pub build_time: Duration,
}

/// Solves `problem`: samples the path, builds the rows, runs the solver.
pub fn solve(problem: &Problem, settings: &SolverSettings) -> Result<Solution> {
    problem.validate()?;
    let started = Instant::now();
    let samples =
        PathSamples::evaluate(problem.robot.as_ref(), problem.path.as_ref(), &problem.grid)?;
    let constraints = Constraints::build(&samples, &problem.limits, &problem.boundary)?;
    let build_time = started.elapsed();
    solve_rows(
        problem,
        Arc::new(samples),
        constraints,
        settings,
        build_time,
    )
}

/// The solver stage alone, on given samples and rows (used again when rows are tightened).
pub(crate) fn solve_rows(
    problem: &Problem,
    samples: Arc<PathSamples>,
    constraints: Constraints,
    settings: &SolverSettings,
    build_time: Duration,
) -> Result<Solution> {
    let (mut profile, report) = solve::solve_profile(
        &samples,
        &constraints,
        &problem.objective,
        &problem.limits,
        settings,
    )?;
    profile.pin_ends(constraints.b_start, constraints.b_end);
    let terms = objective::evaluate(&profile, &samples, &problem.objective, &problem.limits)?;
    Ok(Solution {
        profile,
        report,
        terms,
        samples,
        constraints,
        build_time,
    })
}

impl Solution {
    /// The trajectory sampled at `rate_hz` with exact dynamics at every sample.
    pub fn trajectory(&self, problem: &Problem, rate_hz: f64) -> Result<Trajectory> {
        Trajectory::sample(
            problem.robot.as_ref(),
            problem.path.as_ref(),
            &self.profile,
            rate_hz,
        )
    }
}

/// The seed problem of SPEC §3: the SCARA on its ellipse under the default torque limits.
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
