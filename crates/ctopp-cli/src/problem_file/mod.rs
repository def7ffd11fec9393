//! The problem file (TOML): its schema, and its translation into a library [`Problem`].
//!
//! Unknown keys are refused with the nearest valid key suggested; library errors that name a
//! field (`limits.velocity[2]`) are located at their line in the file.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{anyhow, bail, Context, Result};
use ctopp::model::path::{CartesianPath, ChainIkOptions, ChainIkPath, IkTask, Slerp};
use ctopp::model::robot::JointInfo;
use ctopp::{
    Boundary, EllipticArc, Grid, IkPath, JointPath, JointRange, JointSplinePath, KinematicRobot,
    LimitPolicy, Limits, Line, Objective, Problem, Robot, Scara, ScaraParams, SolverChoice,
    SplineEnds, ToolPath, UrdfOptions, UrdfRobot,
};
use serde::Deserialize;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

mod limits;
mod locate;
mod path;
mod robot;
mod schema;

pub use limits::build_limits;
#[allow(unused_imports)]
use limits::*;
#[allow(unused_imports)]
use locate::*;
pub use locate::{key_line, locate_library_error};
#[allow(unused_imports)]
use path::*;
pub use path::{
    build_pose_path, build_tool_path, check_spline, position_curve, position_policy,
    spline_from_section,
};
#[allow(unused_imports)]
use robot::*;
pub use robot::{build_kinematic, build_scara};
#[allow(unused_imports)]
use schema::*;
pub use schema::{Gravity, LimitsSection, PathSection, RobotSection, TorqueSpeedSection};

/// Largest problem file read (a file of 10⁵ waypoints of 7 joints is about 10 MB).
pub const MAX_PROBLEM_BYTES: u64 = 16 << 20;

/// Largest path CSV read (10⁶ samples of 7 joints are about 60 MB).
pub const MAX_PATH_CSV_BYTES: u64 = 128 << 20;

/// Most re-solves the guaranteed mode may be asked for (it converges in a few).
pub const MAX_GUARANTEE_ROUNDS: usize = 100;

/// Smallest guaranteed-mode tolerance: below it, round-off in the dynamics is as large.
pub const MIN_GUARANTEE_TOLERANCE: f64 = 1e-9;

/// Highest output rate accepted (a controller rate of 1 MHz already is an extreme).
pub const MAX_RATE_HZ: f64 = 1e6;

/// Longest key or value echoed in an error message.
const MAX_ECHO: usize = 60;

/// The commented problem file equal to the demo (`ctopp example` prints it).
pub const EXAMPLE: &str = include_str!("../../../../examples/scara_ellipse.toml");

/// What the CLI needs besides the library problem.
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub rate_hz: f64,
    pub plots: bool,
    pub solver: SolverChoice,
    /// Limits held on the sampled trajectory (the default), or `None` for the plain grid solution.
    pub guarantee: Option<ctopp::LimitGuarantee>,
    /// Where each limit came from (`"problem file"`, `"robot model"`, `"URDF effort"`…).
    pub limit_sources: Vec<(String, String)>,
    /// Things the user should know that do not stop the run (a path leaving position limits).
    pub warnings: Vec<String>,
    /// Files the problem was read from (problem file, URDF, path CSV): never to be overwritten.
    pub inputs: Vec<PathBuf>,
    /// The problem file's text, to locate errors found while solving ([`locate_library_error`]).
    pub source: String,
}

/// A parsed problem file: the library problem and the run options.
pub struct LoadedProblem {
    pub problem: Problem,
    pub options: RunOptions,
}

/// Reads and parses a problem file.
pub fn load(path: &Path) -> Result<LoadedProblem> {
    refuse_urdf(path)?;
    let text = ctopp::input::read_text(path, MAX_PROBLEM_BYTES).map_err(|e| {
        anyhow!(
            "cannot read the problem file {}: {e}. Check the path; `ctopp example > problem.toml` writes a starting point.",
            path.display()
        )
    })?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut loaded =
        parse(&text, &base).with_context(|| format!("in problem file {}", path.display()))?;
    loaded.options.inputs.push(path.to_path_buf());
    Ok(loaded)
}

/// A URDF (by its extension, or XML where TOML was expected) is a robot, not a problem: say
/// how to get a problem for it.
pub(crate) fn refuse_urdf(path: &Path) -> Result<()> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    let xml = ["urdf", "xacro", "xml"].contains(&ext.to_ascii_lowercase().as_str())
        || std::fs::File::open(path)
            .and_then(|f| {
                use std::io::Read;
                let mut head = [0u8; 64];
                let n = f.take(64).read(&mut head)?;
                Ok(String::from_utf8_lossy(&head[..n])
                    .trim_start()
                    .starts_with('<'))
            })
            .unwrap_or(false);
    if xml {
        bail!(
            "{} is a robot description (URDF), not a problem file: `ctopp example --urdf {} > problem.toml` writes a problem for that arm, then `ctopp solve problem.toml` solves it",
            path.display(),
            path.display()
        );
    }
    Ok(())
}

/// Parses problem-file text; relative paths in it are taken from `base`.
pub fn parse(text: &str, base: &Path) -> Result<LoadedProblem> {
    let file: ProblemFile = toml::from_str(text).map_err(|e| describe_toml_error(&e, text))?;
    let mut loaded = build(file, base).map_err(|e| locate_library_error(e, text))?;
    loaded.options.source = text.to_string();
    Ok(loaded)
}

pub(crate) fn build(file: ProblemFile, base: &Path) -> Result<LoadedProblem> {
    let (robot, model_label, urdf) = build_robot(&file.robot, base)?;
    let mut inputs: Vec<PathBuf> = file.robot.urdf.iter().map(|f| base.join(f)).collect();
    inputs.extend(file.path.file.iter().map(|f| base.join(f)));
    check_rate(file.output.rate_hz)?;
    let mut warnings = Vec::new();
    let path: Arc<dyn JointPath> = if file.path.kind == "waypoints" {
        Arc::new(build_spline(
            &file.path,
            robot.as_ref(),
            base,
            &mut warnings,
        )?)
    } else if let Some(urdf) = &urdf {
        Arc::new(build_pose_path(&file.path, urdf, &mut warnings)?)
    } else {
        Arc::new(IkPath::new(robot.clone(), build_tool_path(&file.path)?)?)
    };
    let (limits, limit_sources) =
        build_limits(&file.limits, robot.as_ref(), model_label, "problem file")?;
    let points = usize::try_from(file.grid.points).map_err(|_| {
        ctopp::Error::invalid(
            "grid.points",
            format!("must be a positive count, got {}", file.grid.points),
        )
    })?;
    let problem = Problem {
        robot,
        path,
        limits,
        objective: Objective {
            energy: file.objective.energy,
            torque_variation: file.objective.torque_variation,
            torque_scale: file.objective.torque_scale,
        },
        boundary: Boundary {
            start_speed: file.boundary.start_speed,
            end_speed: file.boundary.end_speed,
            start_acceleration: file.boundary.start_acceleration,
            end_acceleration: file.boundary.end_acceleration,
        },
        grid: Grid::uniform(points)?,
    };
    problem.validate()?;
    Ok(LoadedProblem {
        problem,
        options: RunOptions {
            rate_hz: file.output.rate_hz,
            plots: file.output.plots,
            solver: match file.solver.name {
                SolverName::Auto => SolverChoice::Auto,
                SolverName::Socp => SolverChoice::Socp,
                SolverName::Clarabel => SolverChoice::Clarabel,
                SolverName::Reachability => SolverChoice::Reachability,
            },
            guarantee: guarantee_settings(&file.guarantee, &file.grid, points)?,
            limit_sources,
            warnings,
            inputs,
            source: String::new(),
        },
    })
}

/// The refinement's grid budget: `[grid] max_points`, by default the larger of 100 001 and
/// 4 × `points` (within the supported maximum); never below `points`.
pub(crate) fn max_points(grid: &GridSection, points: usize) -> Result<usize> {
    let default = ctopp::LimitGuarantee::default().max_points;
    let Some(given) = grid.max_points else {
        return Ok(default
            .max(4 * points)
            .min(ctopp::model::grid::MAX_GRID_POINTS));
    };
    match usize::try_from(given) {
        Ok(m) if m >= points && m <= ctopp::model::grid::MAX_GRID_POINTS => Ok(m),
        _ => bail!(ctopp::Error::invalid(
            "grid.max_points",
            format!(
                "bounds the refined grid of the guaranteed mode: it must be at least grid.points ({points}) and at most {}, got {given}",
                ctopp::model::grid::MAX_GRID_POINTS
            )
        )),
    }
}

pub(crate) fn guarantee_settings(
    g: &GuaranteeSection,
    grid: &GridSection,
    points: usize,
) -> Result<Option<ctopp::LimitGuarantee>> {
    if !(1..=MAX_GUARANTEE_ROUNDS).contains(&g.max_rounds) {
        bail!(ctopp::Error::invalid(
            "guarantee.max_rounds",
            format!(
                "is the number of solves (refinement and tightening), at least 1 and at most {MAX_GUARANTEE_ROUNDS}; got {}",
                g.max_rounds
            )
        ));
    }
    if !(g.tolerance.is_finite() && g.tolerance >= MIN_GUARANTEE_TOLERANCE && g.tolerance < 0.5) {
        bail!(ctopp::Error::invalid(
            "guarantee.tolerance",
            format!(
                "is the allowed relative excess over a limit, in [{MIN_GUARANTEE_TOLERANCE:e}, 0.5) (below that the dynamics' round-off is as large); got {}",
                g.tolerance
            )
        ));
    }
    let max_points = max_points(grid, points)?;
    Ok(g.enabled.then_some(ctopp::LimitGuarantee {
        tolerance: g.tolerance,
        max_rounds: g.max_rounds,
        max_points,
    }))
}

/// `output.rate_hz`: a positive rate up to [`MAX_RATE_HZ`].
pub(crate) fn check_rate(rate_hz: f64) -> Result<()> {
    if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= MAX_RATE_HZ) {
        bail!(ctopp::Error::invalid(
            "output.rate_hz",
            format!(
                "is the sampling rate of trajectory.csv, in (0, {MAX_RATE_HZ:e}] Hz; got {rate_hz}"
            )
        ));
    }
    Ok(())
}
