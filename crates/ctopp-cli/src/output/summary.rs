//! `summary.json`: the machine-readable summary of a run, and the solver and ratio wording
//! the terminal shares with it.

use ctopp::outcome::simulate::{Controller, SimulationReport};
use ctopp::{LimitKind, LimitRatios, Problem, Solution, Trajectory};
use serde::Serialize;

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
