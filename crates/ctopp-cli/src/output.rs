//! Output files: `trajectory.csv`, `profile.csv`, `summary.json` and the plots, written into a
//! staging folder on the target's file system and moved into place only once all are complete.
//!
//! The staging folder is registered so that SIGINT/SIGTERM/SIGHUP remove it
//! ([`install_signal_cleanup`]); no input file is ever overwritten ([`check_inputs_safe`]); files
//! of an earlier run that this run did not write again are removed ([`Written::removed`]).

use std::borrow::Cow;
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, PoisonError};

use anyhow::{anyhow, Context, Result};
use ctopp::outcome::simulate::{Controller, SimulationReport};
use ctopp::{JointSeries, LimitKind, LimitRatios, Problem, Solution, Trajectory};
use serde::Serialize;

use crate::plots;

/// The machine-readable summary of a run (`summary.json`).
#[derive(Debug, Serialize)]
pub struct Summary {
    /// Duration of the trajectory (s).
    pub duration: f64,
    /// Value of the objective of formulation §2 at the solution.
    pub objective: f64,
    pub objective_terms: ctopp::ObjectiveTerms,
    pub objective_weights: Weights,
    pub status: String,
    pub solver: ctopp::error::SolverKind,
    /// Every solve that ran, round by round in the guaranteed mode, fallbacks included.
    pub solves: Vec<ctopp::error::Attempt>,
    /// Why this solver ran (the `auto` choice explained; see [`solver_reason`]).
    pub solver_reason: String,
    pub iterations: u32,
    pub certificate: Option<ctopp::solver::Certificate>,
    pub solve_time_ms: f64,
    pub build_time_ms: f64,
    pub grid_points: usize,
    pub rate_hz: f64,
    pub samples: usize,
    pub joint_names: Vec<String>,
    /// Per limit kind and component, max value/limit over the sampled trajectory.
    pub max_ratio: LimitRatios,
    /// Per joint, max |τᵢ|/limit over the sampled trajectory (also in `max_ratio`).
    pub max_torque_ratio: Vec<f64>,
    /// Per joint, max |q̇ᵢ|/limit, where velocity limits are set.
    pub max_velocity_ratio: Option<Vec<f64>>,
    /// Per joint, max |q̈ᵢ|/limit, where acceleration limits are set.
    pub max_acceleration_ratio: Option<Vec<f64>>,
    /// Per joint, the torque ratio at the grid's midpoints (what the optimizer constrains).
    pub max_torque_ratio_grid: Vec<f64>,
    /// How well the profile keeps its rows at the grid: the largest excess of any row, cap or
    /// limit relative to its own scale, and the tolerance a result must meet to be reported.
    pub grid_check: Option<ctopp::solver::check::RowCheck>,
    pub limits: LimitsUsed,
    /// The guaranteed-limits mode's report; absent for the plain grid solution.
    pub guarantee: Option<GuaranteeSummary>,
    /// The sequential convex programming run (limits with `√b` terms: viscous friction,
    /// torque–speed, power): iterations, duration per iteration, final relative change.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scp: Option<ctopp::outcome::report::ScpReport>,
    /// The third-order solve (jerk and torque-rate limits): SCP iterates, the second-order
    /// optimum, the jerk and torque-rate ratios and the finite differences' use of the limits.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub third_order: Option<ctopp::ThirdOrderReport>,
    /// Simulation checks (`ctopp verify`): open loop, then closed loop.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub simulation: Vec<SimulationSummary>,
    /// Warnings about the problem (e.g. the path leaving joint position limits).
    pub warnings: Vec<String>,
}

/// Tracking figures of one simulation, for `summary.json` and the terminal.
#[derive(Debug, Serialize)]
pub struct SimulationSummary {
    /// `"open loop"` or `"computed torque"`.
    pub controller: String,
    pub kp: Option<f64>,
    pub kd: Option<f64>,
    pub step: f64,
    pub max_joint_error: f64,
    pub max_tool_error: Option<f64>,
    pub end_position_error: f64,
    pub end_velocity_error: f64,
}

impl From<&SimulationReport> for SimulationSummary {
    fn from(r: &SimulationReport) -> Self {
        let (controller, kp, kd) = match r.controller {
            Controller::OpenLoop => ("open loop", None, None),
            Controller::ComputedTorque { kp, kd } => ("computed torque", Some(kp), Some(kd)),
        };
        SimulationSummary {
            controller: controller.into(),
            kp,
            kd,
            step: r.step,
            max_joint_error: r.max_joint_error,
            max_tool_error: r.max_tool_error,
            end_position_error: r.end_position_error,
            end_velocity_error: r.end_velocity_error,
        }
    }
}

/// `t,joint_error_open_loop,joint_error_closed_loop[,tool_error_...]` at the record times.
pub fn tracking_csv(sims: &[SimulationReport]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let names = ["open_loop", "closed_loop"];
    let tool = sims.iter().all(|s| s.tool_error.is_some());
    let mut header = vec!["t".to_string()];
    header.extend(
        names
            .iter()
            .take(sims.len())
            .map(|n| format!("joint_error_{n}")),
    );
    if tool {
        header.extend(
            names
                .iter()
                .take(sims.len())
                .map(|n| format!("tool_error_{n}")),
        );
    }
    w.write_record(&header)?;
    let rows = sims.iter().map(|s| s.t.len()).min().unwrap_or(0);
    for j in 0..rows {
        let mut row = vec![sims[0].t[j].to_string()];
        row.extend(sims.iter().map(|s| s.joint_error[j].to_string()));
        if tool {
            row.extend(
                sims.iter()
                    .filter_map(|s| s.tool_error.as_ref())
                    .map(|e| e[j].to_string()),
            );
        }
        w.write_record(&row)?;
    }
    w.into_inner()
        .map_err(|e| anyhow!("writing tracking.csv: {e}"))
}

/// What the guaranteed-limits mode did, for `summary.json`.
#[derive(Debug, Serialize)]
pub struct GuaranteeSummary {
    pub tolerance: f64,
    /// Re-solves after the first solve.
    pub rounds: usize,
    /// Grid points given (`[grid] points`) and of the final, refined grid.
    pub initial_grid_points: usize,
    pub grid_points: usize,
    /// Exact end-point rows the refinement added.
    pub end_point_rows: usize,
    /// Whether rows had to be tightened (the refinement budget ran out).
    pub tightened: bool,
    /// Per limit and joint, max `value/limit − 1` over the samples and both sides of every
    /// grid point.
    pub max_violation: LimitRatios,
    /// The largest checked value: where, which limit, its ratio.
    pub worst: Option<ctopp::outcome::report::Worst>,
    /// Relative duration change in the last round: an estimate of the distance to the
    /// converged optimum.
    pub last_round_duration_change: f64,
    pub first_solve_time_ms: f64,
    pub total_time_ms: f64,
}

impl From<&ctopp::GuaranteeReport> for GuaranteeSummary {
    fn from(r: &ctopp::GuaranteeReport) -> Self {
        GuaranteeSummary {
            tolerance: r.tolerance,
            rounds: r.rounds,
            initial_grid_points: r.initial_points,
            grid_points: r.grid_points,
            end_point_rows: r.end_point_rows,
            tightened: r.tightened,
            max_violation: r.max_violation.clone(),
            worst: r.worst.clone(),
            last_round_duration_change: r.last_change,
            first_solve_time_ms: r.plain_time.as_secs_f64() * 1e3,
            total_time_ms: r.total_time.as_secs_f64() * 1e3,
        }
    }
}

#[derive(Debug, Serialize)]
pub struct Weights {
    pub energy: f64,
    pub torque_variation: f64,
    pub torque_scale: Vec<f64>,
}

#[derive(Debug, Serialize)]
pub struct LimitsUsed {
    /// Empty for a robot without dynamics (no torque limits).
    pub torque_min: Vec<f64>,
    pub torque_max: Vec<f64>,
    /// The joint velocity range (`null` where not set).
    pub velocity_min: Option<Vec<f64>>,
    pub velocity_max: Option<Vec<f64>>,
    /// The joint acceleration range (`null` where not set).
    pub acceleration_min: Option<Vec<f64>>,
    pub acceleration_max: Option<Vec<f64>>,
    /// Tool-space limits (`null` where not set).
    pub tool: ctopp::ToolLimits,
    /// Joint jerk limits (`null` where not set).
    pub jerk: Option<Vec<f64>>,
    /// Joint torque-rate limits (`null` where not set).
    pub torque_rate: Option<Vec<f64>>,
    /// Where each kind of limit came from: the problem file or the robot model.
    pub sources: std::collections::BTreeMap<String, String>,
}

impl Summary {
    /// Collects the summary of a solved and sampled problem.
    pub fn new(
        problem: &Problem,
        solution: &Solution,
        trajectory: &Trajectory,
        rate_hz: f64,
        limit_sources: &[(String, String)],
    ) -> Self {
        let ratios: LimitRatios = solution.limit_ratios(trajectory);
        let l = &problem.limits;
        let (report, terms) = (solution.report(), solution.terms());
        let of = |kind| ratios.get(kind).map(<[f64]>::to_vec);
        Summary {
            duration: terms.duration,
            objective: terms.total,
            objective_terms: terms,
            objective_weights: Weights {
                energy: problem.objective.energy,
                torque_variation: problem.objective.torque_variation,
                torque_scale: problem.objective.scale(l),
            },
            status: report.status.to_string(),
            solver: report.solver,
            solves: solution
                .guarantee()
                .map_or_else(|| report.attempts.clone(), |g| g.solves.clone()),
            solver_reason: String::new(),
            iterations: report.iterations,
            certificate: report.certificate,
            solve_time_ms: report.solve_time.as_secs_f64() * 1e3,
            build_time_ms: solution.build_time().as_secs_f64() * 1e3,
            grid_points: solution.profile().s().len(),
            rate_hz,
            samples: trajectory.len(),
            joint_names: problem.robot.joints().into_iter().map(|j| j.name).collect(),
            max_torque_ratio: of(LimitKind::Torque).unwrap_or_default(),
            max_velocity_ratio: of(LimitKind::Velocity),
            max_acceleration_ratio: of(LimitKind::Acceleration),
            max_torque_ratio_grid: grid_torque_ratios(problem, solution),
            // the third-order program's rows sit at other points (its own checks report them)
            grid_check: solution
                .third_order()
                .is_none()
                .then(|| {
                    ctopp::solver::check::check_solution(
                        solution.discrete(),
                        solution.profile(),
                        report,
                        ctopp::solver::check::ROW_TOLERANCE,
                    )
                    .ok()
                })
                .flatten(),
            max_ratio: ratios,
            limits: LimitsUsed {
                torque_min: l.torque_min.clone(),
                torque_max: l.torque_max.clone(),
                velocity_min: l.velocity.as_ref().map(|r| r.min.clone()),
                velocity_max: l.velocity.as_ref().map(|r| r.max.clone()),
                acceleration_min: l.acceleration.as_ref().map(|r| r.min.clone()),
                acceleration_max: l.acceleration.as_ref().map(|r| r.max.clone()),
                tool: l.tool,
                jerk: l.jerk.clone(),
                torque_rate: l.torque_rate.clone(),
                sources: limit_sources.iter().cloned().collect(),
            },
            guarantee: None,
            scp: solution.scp().cloned(),
            third_order: solution.third_order().cloned(),
            simulation: Vec::new(),
            warnings: Vec::new(),
        }
    }
}

/// Per joint, the largest torque ratio at the midpoints; empty without torque limits.
fn grid_torque_ratios(problem: &Problem, solution: &Solution) -> Vec<f64> {
    if !problem.limits.has_torque() {
        return Vec::new();
    }
    let tau = ctopp::outcome::objective::midpoint_torques(solution.profile(), solution.samples());
    let l = &problem.limits;
    (0..problem.robot.dof())
        .map(|i| {
            tau.joint(i)
                .into_iter()
                .map(|t| {
                    ctopp::discrete::constraints::range_ratio(t, l.torque_min[i], l.torque_max[i])
                })
                .fold(0.0, f64::max)
        })
        .collect()
}

/// `t,s,sd,sdd,q1..qn,qd1..qdn,qdd1..qddn,tau1..taun,qddd1..qdddn,taud1..taudn` (jerk and
/// torque rate last), one row per sample; without the `tau` and `taud` columns when `torques`
/// is false (a robot without dynamics knows no torques).
pub fn trajectory_csv(tr: &Trajectory, torques: bool) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    write_trajectory_csv(tr, torques, &mut bytes)?;
    Ok(bytes)
}

/// [`trajectory_csv`] streamed into `to` (the file can be far larger than the samples).
pub fn write_trajectory_csv(tr: &Trajectory, torques: bool, to: impl Write) -> Result<()> {
    let n = tr.dof;
    let mut w = csv::Writer::from_writer(to);
    let mut header: Vec<String> = ["t", "s", "sd", "sdd"].map(String::from).to_vec();
    let mut columns: Vec<(&str, &JointSeries)> =
        vec![("q", &tr.q), ("qd", &tr.qd), ("qdd", &tr.qdd)];
    if torques {
        columns.push(("tau", &tr.tau));
    }
    columns.push(("qddd", &tr.qddd));
    if torques {
        columns.push(("taud", &tr.tau_rate));
    }
    for (prefix, _) in &columns {
        header.extend((1..=n).map(|i| format!("{prefix}{i}")));
    }
    w.write_record(&header)?;
    let mut row = Row::default();
    for j in 0..tr.len() {
        row.clear();
        row.extend([tr.t[j], tr.s[j], tr.sd[j], tr.sdd[j]]);
        for (_, values) in &columns {
            row.extend(values.at(j).iter().copied());
        }
        w.write_record(row.fields())?;
    }
    w.flush()?;
    Ok(())
}

/// One CSV row of numbers, each in its shortest round-trip form (at most 24 characters:
/// `ctopp::solver::budget::CSV_NUMBER_BYTES` counts on it), without an allocation per value.
#[derive(Default)]
struct Row {
    text: String,
    ends: Vec<usize>,
}

impl Row {
    fn clear(&mut self) {
        self.text.clear();
        self.ends.clear();
    }

    fn extend(&mut self, values: impl IntoIterator<Item = f64>) {
        let mut buffer = ryu::Buffer::new();
        for v in values {
            // ryu writes NaN and ±inf as "NaN", "inf", "-inf" (as `Display` did).
            self.text.push_str(buffer.format(v));
            self.ends.push(self.text.len());
        }
    }

    fn fields(&self) -> impl Iterator<Item = &str> {
        let starts = std::iter::once(0).chain(self.ends.iter().copied());
        starts.zip(&self.ends).map(|(a, &b)| &self.text[a..b])
    }
}

/// True when the robot reports the tool's motion, so that `tool.csv` is written.
fn has_tool(problem: &Problem, tr: &Trajectory) -> bool {
    !tr.is_empty()
        && problem
            .robot
            .tool_motion(tr.q.at(0), tr.qd.at(0), tr.qdd.at(0))
            .is_some()
}

/// Refuses a trajectory whose CSV files would exceed the output budget, before anything is
/// written (`ctopp::solver::budget::check_output_size`).
pub fn check_output_size(problem: &Problem, tr: &Trajectory, rate_hz: f64) -> Result<()> {
    let duration = tr.t.last().copied().unwrap_or(0.0);
    ctopp::solver::budget::check_output_size(
        tr.len(),
        tr.dof,
        has_tool(problem, tr),
        duration,
        rate_hz,
    )?;
    Ok(())
}

/// `t,x,y,z,qw,qx,qy,qz,speed,angular_speed,acceleration`: the tip pose (base frame, unit
/// quaternion) and its linear speed, angular speed and linear acceleration magnitude.
pub fn tool_csv(
    tr: &Trajectory,
    tool: &[ctopp::outcome::tool_motion::ToolRecord],
) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    write_tool_csv(tr, tool, &mut bytes)?;
    Ok(bytes)
}

/// [`tool_csv`] streamed into `to`.
pub fn write_tool_csv(
    tr: &Trajectory,
    tool: &[ctopp::outcome::tool_motion::ToolRecord],
    to: impl Write,
) -> Result<()> {
    let mut w = csv::Writer::from_writer(to);
    w.write_record([
        "t",
        "x",
        "y",
        "z",
        "qw",
        "qx",
        "qy",
        "qz",
        "speed",
        "angular_speed",
        "acceleration",
    ])?;
    let mut row = Row::default();
    for (t, r) in tr.t.iter().zip(tool) {
        row.clear();
        row.extend(
            [*t].into_iter()
                .chain(r.position)
                .chain(r.quaternion)
                .chain([r.speed, r.angular_speed, r.acceleration]),
        );
        w.write_record(row.fields())?;
    }
    w.flush()?;
    Ok(())
}

/// `k,s,t,b,sd,a`: grid points with `b = ṡ²`, and `a = s̈` on the interval that starts there
/// (empty on the last point).
pub fn profile_csv(solution: &Solution) -> Result<Vec<u8>> {
    let p = solution.profile();
    let times = p.times()?;
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["k", "s", "t", "b", "sd", "a"])?;
    for (k, t) in times.iter().enumerate() {
        let a = p.a().get(k).map(|a| a.to_string()).unwrap_or_default();
        w.write_record([
            k.to_string(),
            p.s()[k].to_string(),
            t.to_string(),
            p.b()[k].to_string(),
            p.b()[k].sqrt().to_string(),
            a,
        ])?;
    }
    w.into_inner()
        .map_err(|e| anyhow!("writing profile.csv: {e}"))
}

/// Every file name ctopp writes into an output folder (and the only ones it ever removes).
pub const OUTPUT_NAMES: &[&str] = &[
    "trajectory.csv",
    "profile.csv",
    "summary.json",
    "tracking.csv",
    "tool.csv",
    "joints.svg",
    "joints.png",
    "torques.svg",
    "torques.png",
    "torque_rates.svg",
    "torque_rates.png",
    "phase.svg",
    "phase.png",
    "tool.svg",
    "tool.png",
    "tracking.svg",
    "tracking.png",
    "report.html",
];

/// Plots draw at most this many samples (a thinned copy of a longer trajectory).
pub const MAX_PLOT_SAMPLES: usize = 20_000;

/// Fails early, before any solving, if `dir` cannot be created or written.
pub fn check_writable(dir: &Path) -> Result<()> {
    let parent = staging_parent(dir);
    let probe = tempfile::Builder::new()
        .prefix(".ctopp-write-check-")
        .tempfile_in(&parent)
        .map_err(|e| unwritable(dir, &e.kind()))?;
    drop(probe);
    if dir.exists() && !dir.is_dir() {
        return Err(anyhow!(
            "the output path {} exists and is not a folder; choose another with --out",
            dir.display()
        ));
    }
    Ok(())
}

/// Refuses an output folder in which a file ctopp writes is one of the run's inputs (the
/// problem file, the URDF, the path CSV), before anything is solved or written.
pub fn check_inputs_safe(dir: &Path, inputs: &[PathBuf]) -> Result<()> {
    for name in OUTPUT_NAMES {
        let target = dir.join(name);
        if let Some(input) = inputs.iter().find(|i| same_file(i, &target)) {
            return Err(anyhow!(
                "the output folder {} holds the input file {} as `{name}`, which this run would overwrite; choose another folder with --out, or rename the input",
                dir.display(),
                input.display()
            ));
        }
    }
    Ok(())
}

/// True when both paths exist and name the same file (through links, `..` and the like).
fn same_file(a: &Path, b: &Path) -> bool {
    match (fs::canonicalize(a), fs::canonicalize(b)) {
        (Ok(x), Ok(y)) if x == y => true,
        _ => same_inode(a, b),
    }
}

#[cfg(unix)]
fn same_inode(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (fs::metadata(a), fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_inode(_: &Path, _: &Path) -> bool {
    false
}

fn unwritable(dir: &Path, e: &dyn std::fmt::Display) -> anyhow::Error {
    anyhow!(
        "cannot write the output folder {}: {e}. Choose a writable location with --out DIR.",
        dir.display()
    )
}

/// The existing folder the staging area goes into: the target itself when it exists (so the
/// final moves never cross a file system, even when the target is a mount point or a link to
/// another device), else the target's nearest existing ancestor.
fn staging_parent(dir: &Path) -> PathBuf {
    if dir.is_dir() {
        return dir.to_path_buf();
    }
    let mut p = dir.parent().map(Path::to_path_buf).unwrap_or_default();
    if p.as_os_str().is_empty() {
        p = PathBuf::from(".");
    }
    while !p.exists() {
        match p.parent() {
            Some(up) if !up.as_os_str().is_empty() => p = up.to_path_buf(),
            _ => return PathBuf::from("."),
        }
    }
    p
}

/// Staging folders that exist right now, removed by the signal handler.
static STAGING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// On SIGINT, SIGTERM or SIGHUP: remove every registered staging folder, say so, and exit
/// with 128 + the signal number. A move into place holds the registry, so the handler waits
/// for it: the target then has either all the new files or none.
pub fn install_signal_cleanup() -> Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])
        .context("installing the signal handler")?;
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            let staged = STAGING.lock().unwrap_or_else(PoisonError::into_inner);
            let mut removed = Vec::new();
            let mut left = Vec::new();
            for dir in staged.iter() {
                match remove_racing_writer(dir) {
                    true => removed.push(dir.display().to_string()),
                    false => left.push(dir.display().to_string()),
                }
            }
            let what = if !left.is_empty() {
                format!("could not remove the unfinished output {}", left.join(", "))
            } else if removed.is_empty() {
                "no unfinished output is left behind".to_string()
            } else {
                format!(
                    "removed the unfinished output {}: nothing is left behind",
                    removed.join(", ")
                )
            };
            let _ = writeln!(
                std::io::stderr(),
                "ctopp: stopped by signal {signal}; {what}"
            );
            std::process::exit(128 + signal);
        }
    });
    Ok(())
}

/// Removes `dir` while the main thread may still be writing into it (a plot): renamed first,
/// so that no file can be created through its old path any more (a file created during a
/// plain `remove_dir_all` made its final `rmdir` fail and stayed behind), then removed,
/// retrying a few times. True when nothing is left.
fn remove_racing_writer(dir: &Path) -> bool {
    let mut doomed = dir.as_os_str().to_owned();
    doomed.push(".removing");
    let doomed = PathBuf::from(doomed);
    let target = match fs::rename(dir, &doomed) {
        Ok(()) => doomed.as_path(),
        Err(_) => dir,
    };
    for _ in 0..100 {
        match fs::remove_dir_all(target) {
            Ok(()) => break,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => break,
            Err(_) => std::thread::sleep(std::time::Duration::from_millis(5)),
        }
    }
    !dir.exists() && !doomed.exists()
}

/// A registered staging folder; dropping it (on an error) removes it.
struct Staging {
    dir: Option<tempfile::TempDir>,
    path: PathBuf,
}

impl Staging {
    fn new(target: &Path) -> Result<Self> {
        let mut registry = STAGING.lock().unwrap_or_else(PoisonError::into_inner);
        let dir = tempfile::Builder::new()
            .prefix(".ctopp-out-")
            .tempdir_in(staging_parent(target))
            .map_err(|e| unwritable(target, &e.kind()))?;
        let path = dir.path().to_path_buf();
        registry.push(path.clone());
        Ok(Staging {
            dir: Some(dir),
            path,
        })
    }

    /// Moves `names` into `target` (holding the registry, see [`install_signal_cleanup`]),
    /// then removes the staging folder.
    fn commit(mut self, target: &Path, names: &[String]) -> Result<()> {
        let mut registry = STAGING.lock().unwrap_or_else(PoisonError::into_inner);
        fs::create_dir_all(target).map_err(|e| unwritable(target, &e))?;
        for name in names {
            move_file(&self.path.join(name), &target.join(name))
                .map_err(|e| unwritable(target, &e))?;
        }
        registry.retain(|p| p != &self.path);
        drop(self.dir.take());
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if let Some(dir) = self.dir.take() {
            let mut registry = STAGING.lock().unwrap_or_else(PoisonError::into_inner);
            registry.retain(|p| p != &self.path);
            drop(dir);
        }
    }
}

/// Renames `from` to `to`, copying (then removing `from`) when they are on different file
/// systems (`EXDEV`).
pub fn move_file(from: &Path, to: &Path) -> std::io::Result<()> {
    match fs::rename(from, to) {
        Err(e) if e.kind() == std::io::ErrorKind::CrossesDevices => {
            fs::copy(from, to)?;
            fs::remove_file(from)
        }
        other => other,
    }
}

/// Everything a run writes.
pub struct Outputs<'a> {
    pub problem: &'a Problem,
    pub solution: &'a Solution,
    pub trajectory: &'a Trajectory,
    pub summary: &'a Summary,
    pub plots: bool,
    /// Simulation checks to write (`tracking.csv`, `tracking.svg/png`); empty for none.
    pub simulations: &'a [SimulationReport],
    /// The run's input files, never removed as stale outputs.
    pub inputs: &'a [PathBuf],
}

/// What [`write_all`] did.
pub struct Written {
    /// Files written, in order.
    pub names: Vec<String>,
    /// Files of an earlier run in the folder that this run did not write again (stale plots
    /// after `--no-plots`, `tracking.*` after a `solve`), removed.
    pub removed: Vec<String>,
}

/// Writes all files, `report.html` included, into a staging folder, then moves each into `dir`
/// and removes the outputs of an earlier run that this run did not write.
pub fn write_all(dir: &Path, out: &Outputs<'_>) -> Result<Written> {
    write_all_with(dir, out, true)
}

/// [`write_all`], with `report.html` only when `report` is set (`--no-report`).
pub fn write_all_with(dir: &Path, out: &Outputs<'_>, report: bool) -> Result<Written> {
    check_output_size(out.problem, out.trajectory, out.summary.rate_hz)?;
    let staging = Staging::new(dir)?;
    let stage = staging.path.clone();
    let mut names = Vec::new();
    let mut put = |name: &str, write: &dyn Fn(&mut dyn Write) -> Result<()>| -> Result<()> {
        let path = stage.join(name);
        let file = fs::File::create(&path).with_context(|| format!("writing {name}"))?;
        let mut w = BufWriter::new(file);
        write(&mut w)
            .and_then(|()| Ok(w.flush()?))
            .with_context(|| format!("writing {name}"))?;
        names.push(name.to_string());
        Ok(())
    };
    put("trajectory.csv", &|w| {
        write_trajectory_csv(out.trajectory, out.problem.robot.has_dynamics(), w)
    })?;
    put("profile.csv", &|w| {
        Ok(w.write_all(&profile_csv(out.solution)?)?)
    })?;
    put("summary.json", &|w| {
        Ok(serde_json::to_writer_pretty(w, out.summary)?)
    })?;
    if !out.simulations.is_empty() {
        put("tracking.csv", &|w| {
            Ok(w.write_all(&tracking_csv(out.simulations)?)?)
        })?;
    }
    if let Some(tool) = ctopp::outcome::tool_motion::tool_samples(out.problem, out.trajectory) {
        put("tool.csv", &|w| write_tool_csv(out.trajectory, &tool, w))?;
    }
    if report {
        let shown = thinned(out.trajectory, crate::report::MAX_REPORT_SAMPLES);
        let summary = serde_json::to_value(out.summary)?;
        let input = crate::report::ReportInput {
            problem: out.problem,
            solution: out.solution,
            trajectory: &shown,
            summary: &summary,
        };
        put("report.html", &|w| crate::report::write_report(w, &input))?;
    }
    if out.plots {
        let shown = thinned(out.trajectory, MAX_PLOT_SAMPLES);
        match plots::write_all(&stage, out.problem, out.solution, &shown, out.simulations) {
            Ok(plot_names) => names.extend(plot_names),
            Err(e) => eprintln!("warning: plots skipped ({e}); the data files are complete"),
        }
    }
    staging.commit(dir, &names)?;
    let removed = remove_stale(dir, &names, out.inputs);
    Ok(Written { names, removed })
}

/// Removes ctopp's own output names in `dir` that this run did not write (never an input).
fn remove_stale(dir: &Path, written: &[String], inputs: &[PathBuf]) -> Vec<String> {
    OUTPUT_NAMES
        .iter()
        .filter(|name| !written.iter().any(|w| w == *name))
        .filter(|name| {
            let path = dir.join(name);
            path.is_file()
                && !inputs.iter().any(|i| same_file(i, &path))
                && fs::remove_file(&path).is_ok()
        })
        .map(|name| name.to_string())
        .collect()
}

/// The trajectory itself, or every k-th sample (and the last) when it has more than `max`.
fn thinned(tr: &Trajectory, max: usize) -> Cow<'_, Trajectory> {
    if tr.len() <= max {
        return Cow::Borrowed(tr);
    }
    let stride = tr.len().div_ceil(max);
    let mut keep: Vec<usize> = (0..tr.len()).step_by(stride).collect();
    if keep.last() != Some(&(tr.len() - 1)) {
        keep.push(tr.len() - 1);
    }
    let n = tr.dof;
    let pick = |v: &[f64]| keep.iter().map(|&j| v[j]).collect::<Vec<_>>();
    let rows = |v: &JointSeries| {
        let mut out = JointSeries::with_capacity(keep.len(), n);
        keep.iter().for_each(|&j| out.push(v.at(j)));
        out
    };
    Cow::Owned(Trajectory {
        dof: n,
        t: pick(&tr.t),
        s: pick(&tr.s),
        sd: pick(&tr.sd),
        sdd: pick(&tr.sdd),
        sddd: pick(&tr.sddd),
        q: rows(&tr.q),
        qd: rows(&tr.qd),
        qdd: rows(&tr.qdd),
        qddd: rows(&tr.qddd),
        tau: rows(&tr.tau),
        tau_rate: rows(&tr.tau_rate),
    })
}

/// Why the solver that produced `solution` ran: the problem file's choice, or what made `auto`
/// pick it (a cone limit and a non-time objective need the SOCP; otherwise reachability, kept
/// when its certified gap is small).
pub fn solver_reason(
    choice: ctopp::SolverChoice,
    problem: &Problem,
    solution: &Solution,
) -> String {
    let ran = solution.report().solver;
    if solution.third_order().is_some() {
        return format!(
            "jerk / torque-rate limits: {ran} on the third-order program's convex iterates (formulation §8; ctopp's banded interior point, Clarabel where it refuses or is chosen)"
        );
    }
    if choice != ctopp::SolverChoice::Auto {
        return format!("{ran}: chosen in the problem file");
    }
    let cones: Vec<String> = solution
        .limits()
        .iter()
        .filter(|c| c.has_cones())
        .map(|c| c.kind().to_string())
        .collect();
    let time_only = problem.objective.energy == 0.0 && problem.objective.torque_variation == 0.0;
    if !cones.is_empty() {
        format!(
            "auto chose the SOCP: the {} limit is a second-order cone in (s̈, ṡ²), which the reachability solver cannot take",
            cones.join(" and ")
        )
    } else if !time_only {
        "auto chose the SOCP: the objective has energy or torque-variation terms, which the reachability solver cannot take".into()
    } else if ran == ctopp::error::SolverKind::Reachability {
        "auto chose reachability: a time-only objective with linear rows and speed caps only (kept as its certified gap is within 0.1 %)".into()
    } else {
        "auto chose the SOCP: the reachability profile's certified gap exceeded 0.1 %".into()
    }
}

/// The terminal's label for a limit kind's ratio (`max |τ|/limit` for torque).
pub fn ratio_label(kind: LimitKind) -> String {
    format!("max {}/limit", kind.symbol())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer creating files as fast as it can while the signal handler removes the folder.
    #[test]
    fn a_folder_being_written_is_removed_whole() {
        for _ in 0..20 {
            let parent = tempfile::tempdir().unwrap();
            let dir = parent.path().join(".ctopp-out-test");
            fs::create_dir(&dir).unwrap();
            let writer = {
                let dir = dir.clone();
                std::thread::spawn(move || {
                    let mut k = 0;
                    while fs::write(dir.join(format!("plot{k}.svg")), b"<svg/>").is_ok() {
                        k += 1;
                    }
                })
            };
            while fs::read_dir(&dir).unwrap().count() < 50 {
                std::thread::yield_now();
            }
            assert!(remove_racing_writer(&dir));
            writer.join().unwrap();
            let left: Vec<_> = fs::read_dir(parent.path()).unwrap().collect();
            assert!(left.is_empty(), "{left:?}");
        }
    }
}
