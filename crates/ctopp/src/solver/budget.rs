//! Memory estimates, checked before anything large is allocated, so that a grid or an output
//! rate the validation accepts cannot exhaust the machine: the problem is refused with the
//! estimate, the budget and what to change.
//!
//! The estimates are per grid point and joint, measured on the demo (peak resident memory of
//! `ctopp solve --plain` at 10⁵ and 4·10⁵ points) and rounded up: the SOCP's interior-point
//! factorization dominates; the reachability solver keeps a few copies of the rows.

use crate::discrete::problem::DiscreteProblem;
use crate::error::{Error, LimitKind, Result};
use crate::model::problem::{Objective, Problem};
use crate::solver::profile::Profile;
use crate::solver::settings::{SolverChoice, SolverSettings};

/// Memory ctopp allows one solve (or one sampled trajectory) to take: 4 GiB.
pub const MEMORY_BUDGET: u64 = 4 << 30;

/// Bytes per grid point and joint: reachability (samples, rows, their tightened copies).
const REACH_BYTES: u64 = 400;
/// Bytes per grid point and joint: the SOCP with the time objective (measured ≈ 2 400).
const SOCP_BYTES: u64 = 2_600;
/// Bytes per grid point and joint: the SOCP with energy or torque-variation terms (≈ 3 400).
const SOCP_WEIGHTED_BYTES: u64 = 3_600;

/// Estimated peak memory of solving `problem` with `settings` (bytes).
pub fn solve_bytes(problem: &Problem, settings: &SolverSettings) -> u64 {
    let points = problem.grid.points().len() as u64;
    let dof = problem.robot.dof().max(1) as u64;
    let time_only = problem.objective.is_time_only();
    let per = match settings.solver {
        SolverChoice::Reachability => REACH_BYTES,
        _ if !time_only => SOCP_WEIGHTED_BYTES,
        SolverChoice::Socp | SolverChoice::Clarabel => SOCP_BYTES,
        // Auto runs reachability and the SOCP only when its gap is too large: budget both.
        SolverChoice::Auto => REACH_BYTES + SOCP_BYTES,
    };
    points.saturating_mul(dof).saturating_mul(per)
}

/// Refuses a problem whose estimated memory exceeds [`MEMORY_BUDGET`], saying how many grid
/// points would fit.
pub fn check_problem_size(problem: &Problem, settings: &SolverSettings) -> Result<()> {
    let need = solve_bytes(problem, settings);
    if need <= MEMORY_BUDGET {
        return Ok(());
    }
    let points = problem.grid.points().len() as u64;
    let fit = points * MEMORY_BUDGET / need.max(1);
    Err(Error::invalid(
        "grid.points",
        format!(
            "{points} points for {} joints with the {} solver need about {} of memory, more than the {} budget ctopp allows a solve; use at most {fit} points{}",
            problem.robot.dof(),
            solver_name(problem, settings),
            gib(need),
            gib(MEMORY_BUDGET),
            if matches!(settings.solver, SolverChoice::Reachability) || !problem.objective.is_time_only() {
                ""
            } else {
                " (or the reachability solver, which needs about a sixth of the memory)"
            }
        ),
    ))
}

/// Values of one trajectory sample: `t, s, ṡ, s̈, s⃛` and `q, q̇, q̈, τ, q⃛, τ̇` per joint.
fn sample_values(dof: usize) -> u64 {
    5 + 6 * dof as u64
}

/// Values of one tool sample (`tool.csv`, a Cartesian path): `t`, position, quaternion and
/// the three speeds.
const TOOL_VALUES: u64 = 11;

/// Peak memory per trajectory sample: the samples, one copy of them (Python's arrays, or the
/// CLI's thinned plot copy and buffers) and the tool's records. Measured: `ctopp solve
/// examples/ur5_circle.toml --plain` at 10⁵ Hz (151 442 samples, 6 joints) peaked at 308 B a
/// sample above the same run at 1 Hz before `q⃛` and `τ̇` were added (the bound has them).
pub fn sample_bytes(dof: usize) -> u64 {
    8 * (2 * sample_values(dof) + TOOL_VALUES)
}

/// Most trajectory samples of a `dof`-joint robot: those that fit [`MEMORY_BUDGET`] and whose
/// CSV files (with `tool.csv`) fit [`OUTPUT_BUDGET`], so that a run that samples also writes.
pub fn max_samples(dof: usize) -> u64 {
    (MEMORY_BUDGET / sample_bytes(dof)).min(OUTPUT_BUDGET / written_sample_bytes(dof, true))
}

/// Most bytes the CSV files of one run take: 4 GiB.
pub const OUTPUT_BUDGET: u64 = MEMORY_BUDGET;

/// Most characters one number takes in the CSV files: the shortest round-trip form (at most
/// 24 characters, e.g. `-1.2345678901234567e-308`) and its separator.
pub const CSV_NUMBER_BYTES: u64 = 25;

/// Most bytes one sample takes in the CSV files: `trajectory.csv`'s row and, for a robot that
/// knows its tool, `tool.csv`'s. (Measured on `examples/ur5_circle.toml` at 10⁵ Hz before the
/// jerk and torque-rate columns: 543 + 206 B a sample, under the bound.)
pub fn written_sample_bytes(dof: usize, tool: bool) -> u64 {
    let values = sample_values(dof) + if tool { TOOL_VALUES } else { 0 };
    values * CSV_NUMBER_BYTES
}

/// Refuses to write `samples` trajectory samples (of a `duration`-second trajectory at
/// `rate_hz`) when the CSV files would exceed [`OUTPUT_BUDGET`], with the size they would
/// take and the rate that fits.
pub fn check_output_size(
    samples: usize,
    dof: usize,
    tool: bool,
    duration: f64,
    rate_hz: f64,
) -> Result<()> {
    let per = written_sample_bytes(dof, tool);
    let need = (samples as u64).saturating_mul(per);
    if need <= OUTPUT_BUDGET {
        return Ok(());
    }
    let fit_rate = (OUTPUT_BUDGET / per) as f64 / duration.max(f64::MIN_POSITIVE);
    Err(Error::invalid(
        "rate_hz",
        format!(
            "the trajectory lasts {duration:.4e} s: its {samples} samples at {rate_hz} Hz would write up to {} of CSV ({per} B a sample), more than the {} ctopp writes; lower the rate to at most {fit_rate:.4e} Hz, or find why the motion is so long (a tiny limit, a large objective weight)",
            gib(need),
            gib(OUTPUT_BUDGET)
        ),
    ))
}

fn solver_name(problem: &Problem, settings: &SolverSettings) -> &'static str {
    match settings.solver {
        SolverChoice::Reachability => "reachability",
        SolverChoice::Socp => "SOCP",
        SolverChoice::Clarabel => "Clarabel SOCP",
        SolverChoice::Auto if problem.objective.is_time_only() => "auto (reachability + SOCP)",
        SolverChoice::Auto => "SOCP",
    }
}

/// `bytes` in GiB, for messages.
pub fn gib(bytes: u64) -> String {
    format!("{:.1} GiB", bytes as f64 / f64::from(1u32 << 30))
}

/// Refuses to sample `profile` (a solution of `discrete`) at `rate_hz` when the samples would not fit
/// [`MEMORY_BUDGET`], naming what makes the trajectory so long where it is slowest (a tiny
/// limit, or a path that moves a joint enormously there) rather than the rate.
pub fn check_sample_count(
    discrete: &DiscreteProblem,
    profile: &Profile,
    rate_hz: f64,
) -> Result<()> {
    let dof = discrete.problem().robot.dof();
    let times = profile.interval_times()?;
    let duration: f64 = times.iter().sum();
    let count = duration * rate_hz;
    let max = max_samples(dof) as f64;
    if count <= max {
        return Ok(());
    }
    // The slowest interval away from the ends: starting or stopping at rest makes the end
    // intervals long whatever limits the motion in between.
    let inner = match times.len() {
        n if n > 2 => 1..n - 1,
        n => 0..n,
    };
    let slowest = inner
        .max_by(|&a, &b| times[a].total_cmp(&times[b]))
        .unwrap_or(0);
    let (field, cause) = slow_cause(discrete, profile, slowest);
    let need = |per: u64| gib((count * per as f64).min(u64::MAX as f64) as u64);
    Err(Error::invalid(
        field,
        format!(
            "the trajectory lasts {duration:.3e} s, so sampling it at {rate_hz} Hz gives {count:.2e} samples, which would take about {} of memory and write up to {} of CSV, more than the {max:.2e} samples that fit ctopp's budgets ({} of each); {cause}",
            need(sample_bytes(dof)),
            need(written_sample_bytes(dof, true)),
            gib(MEMORY_BUDGET)
        ),
    ))
}

/// Why the profile is slow on interval `k`: the limit that holds the speed down there, and
/// the path's largest joint derivative, with the field to change.
fn slow_cause(discrete: &DiscreteProblem, p: &Profile, k: usize) -> (String, String) {
    let c = discrete.constraints();
    let samples = discrete.samples();
    let limits = &discrete.problem().limits;
    let b_hat = p.b_mid(k);
    let (big_joint, big_dq) = samples
        .mid_dq
        .at(k)
        .iter()
        .enumerate()
        .map(|(i, v)| (i, v.abs()))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((0, 0.0));
    let path = format!(
        "the path's largest derivative there is |q'| = {big_dq:.3e} (joint {}) per unit of s",
        big_joint + 1
    );
    let speed = format!(
        "the path speed is lowest around s = {:.6} (ṡ = {:.3e})",
        samples.s_mid[k],
        b_hat.sqrt()
    );
    let capped = [k, k + 1]
        .into_iter()
        .find(|&j| c.b_max()[j].is_finite() && p.b()[j] >= c.b_max()[j] * (1.0 - 1e-6));
    if let Some(source) = capped.and_then(|j| c.b_max_source(j)) {
        let i = source.component;
        let value = match (source.kind, &limits.velocity) {
            (LimitKind::Velocity, Some(v)) => format!(" [{:.3e}, {:.3e}]", v.min[i], v.max[i]),
            _ => String::new(),
        };
        return (
            source.kind.field_at(i),
            format!(
                "{speed}, held down by {}'s {} limit{value}; {path}. Check that limit's units, or the path there",
                source.kind.component_name(i),
                source.kind
            ),
        );
    }
    let a = p.a()[k];
    // How much faster the motion could go there before each limit binds: time-scaling by c
    // multiplies a and b̂ (so each row's speed-dependent part, and each cone's norm) by c²;
    // the limit with the least room (λ = c²) holds the speed down. (A static load near its
    // limit does not: it does not grow with the speed.)
    let room = |d: f64, lo: f64, hi: f64| match d {
        d if d > 0.0 => (hi / d).max(0.0),
        d if d < 0.0 => (lo / d).max(0.0),
        _ => f64::INFINITY,
    };
    let row = c
        .interval_rows(k)
        .iter()
        .map(|r| (room(r.value(a, b_hat), r.lo, r.hi), r.kind, r.component));
    let cone = c.interval_cones(k).iter().map(|r| {
        let norm = r.norm(a, b_hat);
        (room(norm, -r.limit, r.limit), r.kind, r.component)
    });
    let tightest = row.chain(cone).min_by(|x, y| x.0.total_cmp(&y.0));
    // No limit near its bound there: the objective's weights chose to go slowly.
    let objective = &discrete.problem().objective;
    if !objective.is_time_only() && tightest.is_none_or(|t| t.0 > 1.0 + WEIGHT_SLACK) {
        return weight_cause(objective, &speed);
    }
    match tightest {
        Some((lambda, kind, i)) => {
            let value = match (kind, &limits.acceleration) {
                (LimitKind::Acceleration, Some(acc)) => {
                    format!(" [{:.3e}, {:.3e}]", acc.min[i], acc.max[i])
                }
                (LimitKind::Torque, _) => format!(
                    " {:.3e}",
                    limits.torque_max[i].abs().max(limits.torque_min[i].abs())
                ),
                _ => String::new(),
            };
            let held = match lambda {
                l if l <= 1.0 + WEIGHT_SLACK => "held down by".to_string(),
                l => format!(
                    "where no limit is at its bound (this solution is slower than the limits need there: {:.2}× the speed would still hold them); the nearest is",
                    l.sqrt()
                ),
            };
            (
                kind.field_at(i),
                format!(
                    "{speed}, {held} {}'s {kind} limit{value}; {path}. Check that limit and its units, or the path there (a waypoint far off?)",
                    kind.component_name(i),
                ),
            )
        }
        None => (
            "rate_hz".to_string(),
            format!("{speed}; {path}. Lower the sampling rate, or check the path"),
        ),
    }
}

/// Relative room above which no limit is taken to hold the speed down (so a weight does).
const WEIGHT_SLACK: f64 = 1e-3;

/// The objective weight that makes the motion long: the larger of energy and torque variation.
fn weight_cause(objective: &Objective, speed: &str) -> (String, String) {
    let (key, value) = if objective.torque_variation >= objective.energy {
        ("torque_variation", objective.torque_variation)
    } else {
        ("energy", objective.energy)
    };
    (
        format!("objective.{key}"),
        format!(
            "{speed}, where no limit is near its bound: the objective's {key} = {value:e} makes the motion this slow (each unit of the weighted term is worth {value:e} s of motion). Lower objective.{key} (weights of about 0.01–10 trade seconds for smoothness), or output.rate_hz"
        ),
    )
}
