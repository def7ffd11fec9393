//! The seed problem of formulation §3, the demo of the CLI, the examples and many tests.

use std::sync::Arc;

use crate::error::Result;
use crate::model::boundary::Boundary;
use crate::model::grid::Grid;
use crate::model::path::{EllipticArc, IkPath};
use crate::model::problem::{Limits, Objective, Problem};
use crate::model::robot::{Robot, Scara};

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
