//! `ctopp.Problem`: robot, path, limits, objective, boundary speeds, grid and solve settings;
//! `Problem.solve()` and `ctopp.solve_many`.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use ctopp::{Boundary, Grid, IkPath, JointPath, LimitGuarantee, Objective, Problem, SolverChoice};
use ctopp_cli::problem_file::{self, LimitsSection, PathSection, TorqueSpeedSection};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{optional_vector, vector};
use crate::errors::{anyhow_to_py, invalid, to_py, warn_all};
use crate::options::{check_rate, RunOptions};
use crate::path::{PyJointSpline, PyToolPath};
use crate::robot::PyRobot;
use crate::solution::{self, PySolution};
use crate::solve::{self, Prepared, Preparer};

/// What a problem was made from: kept to pickle it.
enum Origin {
    /// `Problem(robot, path, **kwargs)`.
    Arguments {
        robot: Py<PyRobot>,
        path: Py<PyAny>,
        kwargs: Py<PyDict>,
    },
    /// `Problem.from_toml`: the file's text and the folder its relative paths start from.
    Toml {
        text: String,
        base: PathBuf,
        /// The problem file itself, which `Solution.write` must not overwrite.
        file: Option<PathBuf>,
        guarantee: Option<bool>,
    },
}

/// A time-optimal trajectory problem: a robot, a path, limits, an objective, boundary speeds,
/// a grid and the solve settings.
///
/// - robot: a `Robot`; path: a `JointSpline` or a `ToolPath` (tool paths need a robot with
///   tool kinematics, i.e. the SCARA).
/// - torque: symmetric limits |τᵢ| ≤ torqueᵢ; or torque_min and torque_max. Default: the
///   model's effort limits (the SCARA's, the URDF's `effort`).
/// - velocity: |q̇ᵢ| ≤ velocityᵢ; default: the model's velocity limits where it has them for
///   every joint (a URDF's), else none. acceleration: |q̈ᵢ| ≤ accelerationᵢ (default none).
/// - tool_speed (m/s), tool_angular_speed (rad/s), tool_acceleration (m/s²): norm bounds on
///   the tool's motion (robots with tool kinematics); torque_speed={"stall": [...],
///   "no_load_speed": [...]}: |τᵢ| ≤ stallᵢ (1 − |q̇ᵢ|/no_load_speedᵢ); power: |τᵢ q̇ᵢ| ≤ powerᵢ
///   (W); jerk (rad/s³ or m/s³), torque_rate (N·m/s or N/s): third-order limits, which make
///   s̈ continuous. Each is the problem file's `[limits]` key of that name, checked the same way.
/// - energy, torque_variation: objective weights (time + energy·∫Σ τᵢ²/τ̄ᵢ² dt +
///   torque_variation·∫Σ |τ̇ᵢ|/τ̄ᵢ dt); torque_scale: τ̄ (default max(|τ_min|, |τ_max|)).
/// - start_speed, end_speed: path speeds ṡ at the ends (default 0: start and stop at rest);
///   start_acceleration, end_acceleration: s̈ at the ends with a third-order limit (default 0
///   at rest, free otherwise).
/// - grid_points: N + 1 points of the discretization.
/// - solver: "auto" (reachability for time-only objectives, else the SOCP), "socp" (ctopp's
///   interior point), "clarabel" (the same program by Clarabel), "reachability".
/// - guarantee: True (default) re-solves until every limit holds within `tolerance` on the
///   trajectory sampled at `rate_hz` and on both sides of every grid point (at most
///   `max_rounds` solves; None: the library's and the problem file's default, 8); False
///   gives the plain grid solution.
/// - position_limits: "error" (default) or "warn" for a path outside the robot's position
///   limits, where the path (a JointSpline, a URDF arm's ToolPath) gives none itself.
///
/// `Problem.from_toml(file)` reads the CLI's problem files. Problems are immutable and pickle.
#[pyclass(module = "ctopp", name = "Problem", frozen)]
pub struct PyProblem {
    pub(crate) problem: Problem,
    /// The robot object when it is a callback robot, remade per solve.
    callback_robot: Option<Py<PyRobot>>,
    pub(crate) options: Arc<RunOptions>,
    origin: Origin,
}

#[pymethods]
impl PyProblem {
    #[new]
    #[pyo3(signature = (robot, path, *, torque=None, torque_min=None, torque_max=None, velocity=None, velocity_min=None, velocity_max=None, acceleration=None, acceleration_min=None, acceleration_max=None, tool_speed=None, tool_angular_speed=None, tool_acceleration=None, torque_speed=None, power=None, jerk=None, torque_rate=None, energy=0.0, torque_variation=0.0, torque_scale=None, start_speed=0.0, end_speed=0.0, start_acceleration=None, end_acceleration=None, grid_points=1001, solver="auto", guarantee=true, tolerance=1e-3, max_rounds=None, rate_hz=1000.0, position_limits=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        robot: Bound<'_, PyRobot>,
        path: Bound<'_, PyAny>,
        torque: Option<Bound<'_, PyAny>>,
        torque_min: Option<Bound<'_, PyAny>>,
        torque_max: Option<Bound<'_, PyAny>>,
        velocity: Option<Bound<'_, PyAny>>,
        velocity_min: Option<Bound<'_, PyAny>>,
        velocity_max: Option<Bound<'_, PyAny>>,
        acceleration: Option<Bound<'_, PyAny>>,
        acceleration_min: Option<Bound<'_, PyAny>>,
        acceleration_max: Option<Bound<'_, PyAny>>,
        tool_speed: Option<f64>,
        tool_angular_speed: Option<f64>,
        tool_acceleration: Option<f64>,
        torque_speed: Option<Bound<'_, PyAny>>,
        power: Option<Bound<'_, PyAny>>,
        jerk: Option<Bound<'_, PyAny>>,
        torque_rate: Option<Bound<'_, PyAny>>,
        energy: f64,
        torque_variation: f64,
        torque_scale: Option<Bound<'_, PyAny>>,
        start_speed: f64,
        end_speed: f64,
        start_acceleration: Option<f64>,
        end_acceleration: Option<f64>,
        grid_points: i64,
        solver: &str,
        guarantee: bool,
        tolerance: f64,
        max_rounds: Option<usize>,
        rate_hz: f64,
        position_limits: Option<String>,
    ) -> PyResult<Self> {
        // The library's default, as the problem file's `[guarantee] max_rounds`.
        let max_rounds = max_rounds.unwrap_or(LimitGuarantee::default().max_rounds);
        let r = robot.get();
        let (model, _) = r.model(py);
        let mut warnings = Vec::new();
        let (joint_path, already_warned) = joint_path(
            py,
            r,
            model.clone(),
            &path,
            position_limits.as_deref(),
            &mut warnings,
        )?;
        let explicit = LimitsSection {
            torque: optional_vector(torque.as_ref(), "limits.torque")?,
            torque_min: optional_vector(torque_min.as_ref(), "limits.torque_min")?,
            torque_max: optional_vector(torque_max.as_ref(), "limits.torque_max")?,
            velocity: optional_vector(velocity.as_ref(), "limits.velocity")?,
            velocity_min: optional_vector(velocity_min.as_ref(), "limits.velocity_min")?,
            velocity_max: optional_vector(velocity_max.as_ref(), "limits.velocity_max")?,
            acceleration: optional_vector(acceleration.as_ref(), "limits.acceleration")?,
            acceleration_min: optional_vector(
                acceleration_min.as_ref(),
                "limits.acceleration_min",
            )?,
            acceleration_max: optional_vector(
                acceleration_max.as_ref(),
                "limits.acceleration_max",
            )?,
            tool_speed,
            tool_angular_speed,
            tool_acceleration,
            torque_speed: torque_speed_arg(torque_speed.as_ref())?,
            power: optional_vector(power.as_ref(), "limits.power")?,
            jerk: optional_vector(jerk.as_ref(), "limits.jerk")?,
            torque_rate: optional_vector(torque_rate.as_ref(), "limits.torque_rate")?,
        };
        let model_label = if r.is_urdf() { "URDF" } else { "robot model" };
        let (limits, limit_sources) = ctopp_cli::problem_file::build_limits(
            &explicit,
            model.as_ref(),
            model_label,
            "Problem argument",
        )
        .map_err(|e| anyhow_to_py(py, &e))?;
        let torque_scale = optional_vector(torque_scale.as_ref(), "objective.torque_scale")?;
        let points = usize::try_from(grid_points).map_err(|_| {
            invalid(
                "grid.points",
                format!("must be a positive count, got {grid_points}"),
            )
        })?;
        let problem = Problem {
            robot: model,
            path: joint_path,
            limits,
            objective: Objective {
                energy,
                torque_variation,
                torque_scale: torque_scale.clone(),
            },
            boundary: Boundary {
                start_speed,
                end_speed,
                start_acceleration,
                end_acceleration,
            },
            grid: Grid::uniform(points).map_err(|e| to_py(py, &e))?,
        };
        problem.validate().map_err(|e| to_py(py, &e))?;
        let options = RunOptions {
            solver: parse_solver(solver)?,
            guarantee: guarantee_settings(guarantee, tolerance, max_rounds)?,
            rate_hz: check_rate(rate_hz)?,
            plots: true,
            limit_sources,
            warnings,
            inputs: r.urdf_file().into_iter().collect(),
        };
        let fresh: Vec<String> = (options.warnings.iter())
            .filter(|w| !already_warned.contains(w))
            .cloned()
            .collect();
        warn_all(py, &fresh)?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("torque", explicit.torque)?;
        kwargs.set_item("torque_min", explicit.torque_min)?;
        kwargs.set_item("torque_max", explicit.torque_max)?;
        kwargs.set_item("velocity", explicit.velocity)?;
        kwargs.set_item("acceleration", explicit.acceleration)?;
        kwargs.set_item("velocity_min", explicit.velocity_min)?;
        kwargs.set_item("velocity_max", explicit.velocity_max)?;
        kwargs.set_item("acceleration_min", explicit.acceleration_min)?;
        kwargs.set_item("acceleration_max", explicit.acceleration_max)?;
        kwargs.set_item("tool_speed", tool_speed)?;
        kwargs.set_item("tool_angular_speed", tool_angular_speed)?;
        kwargs.set_item("tool_acceleration", tool_acceleration)?;
        if let Some(line) = &explicit.torque_speed {
            let d = PyDict::new(py);
            d.set_item("stall", line.stall.clone())?;
            d.set_item("no_load_speed", line.no_load_speed.clone())?;
            kwargs.set_item("torque_speed", d)?;
        }
        kwargs.set_item("power", explicit.power)?;
        kwargs.set_item("jerk", explicit.jerk)?;
        kwargs.set_item("torque_rate", explicit.torque_rate)?;
        kwargs.set_item("energy", energy)?;
        kwargs.set_item("torque_variation", torque_variation)?;
        kwargs.set_item("torque_scale", torque_scale)?;
        kwargs.set_item("start_speed", start_speed)?;
        kwargs.set_item("end_speed", end_speed)?;
        kwargs.set_item("start_acceleration", start_acceleration)?;
        kwargs.set_item("end_acceleration", end_acceleration)?;
        kwargs.set_item("grid_points", grid_points)?;
        kwargs.set_item("solver", solver)?;
        kwargs.set_item("guarantee", guarantee)?;
        kwargs.set_item("tolerance", tolerance)?;
        kwargs.set_item("max_rounds", max_rounds)?;
        kwargs.set_item("rate_hz", rate_hz)?;
        kwargs.set_item("position_limits", position_limits)?;
        let callback_robot = r.is_callback().then(|| robot.clone().unbind());
        Ok(PyProblem {
            problem,
            callback_robot,
            options: Arc::new(options),
            origin: Origin::Arguments {
                robot: robot.unbind(),
                path: path.unbind(),
                kwargs: kwargs.unbind(),
            },
        })
    }

    /// Reads a problem file of the `ctopp` CLI (TOML): robot, path, limits, objective,
    /// boundary, grid, solver, guarantee and output sections, with the CLI's defaults and its
    /// located error messages. Relative paths in the file start from the file's folder.
    /// `guarantee=False` gives the plain grid solution (the CLI's `--plain`), whatever the
    /// file says.
    #[staticmethod]
    #[pyo3(signature = (file, *, guarantee=None))]
    fn from_toml(py: Python<'_>, file: PathBuf, guarantee: Option<bool>) -> PyResult<Self> {
        // The CLI's bounded read: a device such as /dev/zero is refused after 16 MiB.
        let cap = ctopp_cli::problem_file::MAX_PROBLEM_BYTES;
        let text = ctopp::input::read_text(&file, cap).map_err(|e| {
            crate::errors::io_error(
                &file,
                &e,
                format!(
                    "cannot read the problem file {}: {e}. Check the path; `ctopp example > problem.toml` writes a starting point.",
                    file.display()
                ),
            )
        })?;
        let base = file.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_toml_text(py, text, base, Some(&file), guarantee)
    }

    /// The same as `from_toml`, from the file's text; relative paths start from `base`.
    #[staticmethod]
    #[pyo3(signature = (text, base=None, *, guarantee=None))]
    fn from_toml_str(
        py: Python<'_>,
        text: String,
        base: Option<PathBuf>,
        guarantee: Option<bool>,
    ) -> PyResult<Self> {
        let base = base.unwrap_or_else(|| PathBuf::from("."));
        Self::from_toml_text(py, text, base, None, guarantee)
    }

    /// Solves: returns a `Solution`, or raises `InfeasibleError` (with .s, .joint, .limit),
    /// `PathError`, `SolverError`, or the exception a callback robot's function raised.
    /// The GIL is released while the library works.
    pub(crate) fn solve(slf: Bound<'_, Self>) -> PyResult<PySolution> {
        let py = slf.py();
        let prepared = slf.get().prepare(py);
        let (prepared, outcome) = solve::run_interruptible(py, prepared)?;
        solution::finish(py, &slf, preparer(&slf), prepared, outcome)
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.problem.robot.dof()
    }

    /// Number of grid points (N + 1).
    #[getter]
    fn grid_points(&self) -> usize {
        self.problem.grid.points().len()
    }

    /// The robot's joint names.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.problem
            .robot
            .joints()
            .into_iter()
            .map(|j| j.name)
            .collect()
    }

    /// The limits used, as a dict (torque_min, torque_max, velocity, acceleration, sources).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let l = &self.problem.limits;
        let d = PyDict::new(py);
        d.set_item("torque_min", l.torque_min.clone())?;
        d.set_item("torque_max", l.torque_max.clone())?;
        // the upper bounds (the limits, for the symmetric ranges Python gives) and the lower ones
        d.set_item("velocity", l.velocity.as_ref().map(|r| r.max.clone()))?;
        d.set_item("velocity_min", l.velocity.as_ref().map(|r| r.min.clone()))?;
        d.set_item(
            "acceleration",
            l.acceleration.as_ref().map(|r| r.max.clone()),
        )?;
        d.set_item(
            "acceleration_min",
            l.acceleration.as_ref().map(|r| r.min.clone()),
        )?;
        let sources = PyDict::new(py);
        for (k, v) in &self.options.limit_sources {
            sources.set_item(k, v)?;
        }
        d.set_item("sources", sources)?;
        Ok(d)
    }

    /// Warnings found while building the problem (also issued with `warnings.warn`).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.options.warnings.clone()
    }

    /// (q, q', q'') of the joint path at path parameter s, as numpy arrays.
    fn path_eval<'py>(&self, py: Python<'py>, s: f64) -> PyResult<crate::convert::Triple<'py>> {
        crate::path::eval_joint_path(py, self.problem.path.as_ref(), s)
    }

    fn __repr__(&self) -> String {
        format!(
            "Problem(<{} joints>, grid_points={}, solver={:?}, guarantee={})",
            self.problem.robot.dof(),
            self.problem.grid.points().len(),
            self.options.solver,
            self.options.guarantee.is_some()
        )
    }

    /// Pickles as the construction arguments, or as the problem file's text and folder (files
    /// the problem file names, such as a URDF, must exist where it is unpickled).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let ctopp_module = py.import("ctopp")?;
        match &self.origin {
            Origin::Arguments {
                robot,
                path,
                kwargs,
            } => {
                let restore = ctopp_module.getattr("_restore_problem")?;
                let args = PyTuple::new(
                    py,
                    [
                        robot.bind(py).clone().into_any(),
                        path.bind(py).clone(),
                        kwargs.bind(py).clone().into_any(),
                    ],
                )?;
                PyTuple::new(py, [restore, args.into_any()])
            }
            Origin::Toml {
                text,
                base,
                file,
                guarantee,
            } => {
                let restore = ctopp_module.getattr("_restore_toml_problem")?;
                let args = PyTuple::new(
                    py,
                    [
                        text.clone().into_pyobject(py)?.into_any(),
                        base.clone().into_pyobject(py)?.into_any(),
                        guarantee.into_pyobject(py)?.into_any(),
                        file.clone().into_pyobject(py)?.into_any(),
                    ],
                )?;
                PyTuple::new(py, [restore, args.into_any()])
            }
        }
    }
}

/// Restores a problem read from a file (see `ctopp._restore_toml_problem`): its text, folder
/// and file, which stays an input that `Solution.write` refuses to overwrite.
#[pyfunction]
#[pyo3(signature = (text, base, file, guarantee))]
pub fn _toml_problem(
    py: Python<'_>,
    text: String,
    base: PathBuf,
    file: Option<PathBuf>,
    guarantee: Option<bool>,
) -> PyResult<PyProblem> {
    PyProblem::from_toml_text(py, text, base, file.as_deref(), guarantee)
}

impl PyProblem {
    fn from_toml_text(
        py: Python<'_>,
        text: String,
        base: PathBuf,
        file: Option<&Path>,
        guarantee: Option<bool>,
    ) -> PyResult<Self> {
        let parsed = ctopp_cli::problem_file::parse(&text, &base);
        let loaded = match file {
            Some(f) => {
                use anyhow::Context;
                parsed.with_context(|| format!("in problem file {}", f.display()))
            }
            None => parsed,
        }
        .map_err(|e| anyhow_to_py(py, &e))?;
        let o = loaded.options;
        let mut inputs = o.inputs;
        // As the CLI's `problem_file::load`: the problem file is an input `write` never replaces.
        inputs.extend(file.map(Path::to_path_buf));
        let options = RunOptions {
            solver: o.solver,
            guarantee: o.guarantee.filter(|_| guarantee != Some(false)),
            rate_hz: o.rate_hz,
            plots: o.plots,
            limit_sources: o.limit_sources,
            warnings: o.warnings,
            inputs,
        };
        warn_all(py, &options.warnings)?;
        Ok(PyProblem {
            problem: loaded.problem,
            callback_robot: None,
            options: Arc::new(options),
            origin: Origin::Toml {
                text,
                base,
                file: file.map(Path::to_path_buf),
                guarantee,
            },
        })
    }

    /// The library problem to solve now, with a fresh callback robot where there is one.
    pub(crate) fn prepare(&self, py: Python<'_>) -> Prepared {
        let mut problem = self.problem.clone();
        let callback = self.callback_robot.as_ref().and_then(|r| {
            let (model, callback) = r.get().model(py);
            problem.robot = model;
            callback
        });
        Prepared {
            problem,
            callback,
            options: self.options.clone(),
        }
    }
}

/// How a solution of `problem` prepares it again (to sample or to re-solve after unpickling).
pub(crate) fn preparer(problem: &Bound<'_, PyProblem>) -> Preparer {
    let handle = problem.clone().unbind();
    Arc::new(move |py| handle.get().prepare(py))
}

/// Rebuilds a pickled solution of `problem` (see `Solution.__reduce__`).
#[pyfunction]
pub fn _restore_solution(
    problem: Bound<'_, PyProblem>,
    state: Bound<'_, PyDict>,
) -> PyResult<PySolution> {
    PySolution::restored(&problem, preparer(&problem), &state)
}

/// The joint path of `path` (a JointSpline, or a ToolPath through the robot's IK), checked
/// against the robot by the problem file's builders; `position_limits` applies where the path
/// itself gives none. Also returns the warnings the path issued when it was made.
fn joint_path(
    py: Python<'_>,
    robot: &PyRobot,
    model: Arc<dyn ctopp::Robot>,
    path: &Bound<'_, PyAny>,
    position_limits: Option<&str>,
    warnings: &mut Vec<String>,
) -> PyResult<(Arc<dyn JointPath>, Vec<String>)> {
    let with_policy = |section: &PathSection| {
        let mut section = section.clone();
        if section.position_limits.is_none() {
            section.position_limits = position_limits.map(str::to_string);
        }
        section
    };
    if let Ok(spline) = path.cast::<PyJointSpline>() {
        let spline = spline.get();
        let section = with_policy(&spline.section);
        problem_file::check_spline(&section, &spline.path, model.as_ref(), warnings)
            .map_err(|e| anyhow_to_py(py, &e))?;
        return Ok((spline.path.clone(), spline.path.notes().to_vec()));
    }
    if let Ok(tool) = path.cast::<PyToolPath>() {
        let tool = tool.get();
        let section = with_policy(&tool.section);
        let joint_path: Arc<dyn JointPath> = match robot.urdf_model() {
            Some(urdf) => Arc::new(
                problem_file::build_pose_path(&section, &urdf, warnings)
                    .map_err(|e| anyhow_to_py(py, &e))?,
            ),
            None => {
                let tool_path = match &tool.path {
                    Some(p) => p.clone(),
                    // URDF keywords on another robot: the problem file's error for them.
                    None => problem_file::build_tool_path(&tool.section)
                        .map_err(|e| anyhow_to_py(py, &e))?,
                };
                Arc::new(IkPath::new(model, tool_path).map_err(|e| to_py(py, &e))?)
            }
        };
        return Ok((joint_path, Vec::new()));
    }
    Err(invalid(
        "path",
        "must be a ctopp.JointSpline or a ctopp.ToolPath",
    ))
}
/// `torque_speed={"stall": [...], "no_load_speed": [...]}`, with the problem file's keys and
/// nothing else.
fn torque_speed_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<TorqueSpeedSection>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    const FORM: &str =
        "is a dict {\"stall\": [...], \"no_load_speed\": [...]} (N·m or N, rad/s or m/s)";
    let d = obj
        .cast::<PyDict>()
        .map_err(|_| invalid("limits.torque_speed", FORM))?;
    for key in d.keys() {
        let name = key.extract::<String>().unwrap_or_else(|_| key.to_string());
        if name != "stall" && name != "no_load_speed" {
            return Err(invalid(
                &format!("limits.torque_speed.{name}"),
                format!("is not a key of torque_speed, which {FORM}"),
            ));
        }
    }
    let part = |key: &str| -> PyResult<Vec<f64>> {
        let field = format!("limits.torque_speed.{key}");
        match d.get_item(key)? {
            Some(v) => vector(&v, &field),
            None => Err(invalid(&field, format!("is missing: torque_speed {FORM}"))),
        }
    };
    Ok(Some(TorqueSpeedSection {
        stall: part("stall")?,
        no_load_speed: part("no_load_speed")?,
    }))
}

fn parse_solver(name: &str) -> PyResult<SolverChoice> {
    match name {
        "auto" => Ok(SolverChoice::Auto),
        "socp" => Ok(SolverChoice::Socp),
        "reachability" => Ok(SolverChoice::Reachability),
        "clarabel" => Ok(SolverChoice::Clarabel),
        other => Err(invalid(
            "solver",
            format!("unknown solver \"{other}\"; use \"auto\", \"socp\", \"clarabel\" or \"reachability\""),
        )),
    }
}

/// The guaranteed mode's settings, checked as the problem file's `[guarantee]` is.
fn guarantee_settings(
    enabled: bool,
    tolerance: f64,
    max_rounds: usize,
) -> PyResult<Option<LimitGuarantee>> {
    use ctopp_cli::problem_file::{MAX_GUARANTEE_ROUNDS, MIN_GUARANTEE_TOLERANCE};
    if !(1..=MAX_GUARANTEE_ROUNDS).contains(&max_rounds) {
        return Err(invalid(
            "guarantee.max_rounds",
            format!("is the number of solves (refinement and tightening), at least 1 and at most {MAX_GUARANTEE_ROUNDS}; got {max_rounds}"),
        ));
    }
    if !(tolerance.is_finite() && (MIN_GUARANTEE_TOLERANCE..0.5).contains(&tolerance)) {
        return Err(invalid(
            "guarantee.tolerance",
            format!("is the allowed relative excess over a limit, in [{MIN_GUARANTEE_TOLERANCE:e}, 0.5) (below that the dynamics' round-off is as large); got {tolerance}"),
        ));
    }
    Ok(enabled.then_some(LimitGuarantee {
        tolerance,
        max_rounds,
        ..LimitGuarantee::default()
    }))
}
