//! Jerk and torque-rate limits (formulation §8): `s̈` continuous, the sequential convex
//! programming of [`scp`] from a feasible start, and — in the default mode — halving the
//! intervals where a sample or a quarter point exceeds a limit until every limit, the jerk and
//! torque rate, and the controller's finite differences hold within the tolerance.

pub mod checks;
pub mod scp;

use std::sync::Arc;
use std::time::Instant;

use crate::discrete::constraints::LimitSet;
use crate::discrete::problem::DiscreteProblem;
use crate::discrete::third_order::{refuse_unsupported, CheckedPoints, Zone};
use crate::error::{Attempt, Error, GuaranteeBudget, Result, SolverKind, TighteningOutcome};
use crate::model::grid::Grid;
use crate::model::problem::{Objective, Problem};
use crate::outcome::report::{GuaranteeReport, ThirdOrderReport, Worst};
use crate::outcome::solution::Solution;
use crate::outcome::trajectory::Trajectory;
use crate::solver::interface::SolveStatus;
use crate::solver::profile::Profile;
use crate::solver::settings::{SolverChoice, SolverSettings};
use crate::strategy::guarantee::LimitGuarantee;
use crate::strategy::scp::solve_discrete;
use crate::strategy::third_order::checks::{check, Checked};
use crate::strategy::third_order::scp::{iterate, Scp, Start};

/// Solves a problem with a jerk or torque-rate limit (see the module doc); `guarantee`
/// `None` gives the plain grid solution, whose limits hold at the checked points only.
pub fn solve_third_order(
    problem: &Problem,
    settings: &SolverSettings,
    guarantee: Option<&LimitGuarantee>,
    rate_hz: f64,
) -> Result<(Solution, Trajectory)> {
    let started = Instant::now();
    if settings.solver == SolverChoice::Reachability {
        return Err(Error::invalid(
            "solver.name",
            "reachability takes second-order limits only; jerk and torque-rate limits need a convex solver: use \"auto\" or \"clarabel\"",
        ));
    }
    let limits = LimitSet::of_problem(problem);
    refuse_unsupported(problem, &limits)?;
    check_jerk_duration(problem, rate_hz)?;
    let second = second_order(problem)?;
    let scale = typical_speed_squared(&second);
    let mut s = problem.grid.points().to_vec();
    if guarantee.is_some() {
        s = graded_ends(&s, problem)?;
    }
    let second_on_s = resampled_second(&second, &s)?;
    let (mut scp, coarse_iterations) =
        first_grid(problem, &limits, &s, &second_on_s, scale, settings)?;
    let first_solve = started.elapsed();
    let mut zones: Vec<Zone> = Vec::new();
    let mut run = Rounds {
        per_round: vec![scp.objectives.len() + coarse_iterations],
        durations: vec![scp.best.profile.duration()?],
    };
    loop {
        crate::cancel::checkpoint()?;
        let trajectory = Trajectory::sample(
            problem.robot.as_ref(),
            problem.path.as_ref(),
            &scp.best.profile,
            rate_hz,
        )?;
        let tolerance = guarantee.map_or(f64::INFINITY, |g| g.tolerance);
        let checked = check(
            problem,
            &limits,
            &scp.best.profile,
            &trajectory,
            rate_hz,
            tolerance,
        )?;
        let Some(g) = guarantee.filter(|g| checked.max() > 1.0 + g.tolerance) else {
            let summary = Summary {
                second_order_duration: second.duration()?,
                started,
                first_solve,
                initial_points: problem.grid.points().len(),
            };
            return finish(problem, &s, scp, &checked, &run, summary, guarantee)
                .map(|solution| (solution, trajectory));
        };
        let ran_out = if run.per_round.len() >= g.max_rounds {
            Some(GuaranteeBudget::Rounds {
                max_rounds: g.max_rounds,
                initial_points: problem.grid.points().len(),
            })
        } else if checked.exceeded.is_empty() || s.len() + checked.exceeded.len() > g.max_points {
            Some(GuaranteeBudget::GridPoints {
                points: s.len(),
                max_points: g.max_points,
            })
        } else {
            None
        };
        if let Some(ran_out) = ran_out {
            return Err(Error::LimitsNotHeld {
                worst: checked.worst,
                tolerance: g.tolerance,
                ran_out,
                tightening: TighteningOutcome::NotTried,
            });
        }
        zones.extend(narrowed(&s, &checked, g.tolerance));
        s = halved(&s, &checked.exceeded);
        let reference = resampled(&scp.best.profile, &s)?;
        let mut points = CheckedPoints::evaluate(problem, &limits, &s)?;
        points.tighten(&zones);
        scp = iterate(
            problem,
            &points,
            scale,
            Start::Reference(&reference),
            settings,
        )?;
        run.per_round.push(scp.objectives.len());
        run.durations.push(scp.best.profile.duration()?);
    }
}

/// Halvings of the first and last interval towards an end at rest in the default mode.
const END_HALVINGS: u32 = 2;

/// `s` with the interval at each end at rest where the path stands still (`q' = 0`, a clamped
/// spline) halved [`END_HALVINGS`] times towards it: there the joints barely move as the path
/// speed rises, the optimal `s̈(s)` is far from the start arc and linear pieces (formulation
/// §8.2), and the duration's error is first order in the end interval (the Franka example at
/// 1001 points: 2.0753 s uniform, 2.0682 s graded, about 2.0655 s converged). Where `q' ≠ 0`
/// the arc fits, and halving it made Clarabel stop ("insufficient progress") on a Panda path.
fn graded_ends(s: &[f64], problem: &Problem) -> Result<Vec<f64>> {
    let n = s.len();
    let mut out = s.to_vec();
    let (start, end) = (
        problem.boundary.start_speed == 0.0 && stands_still(problem, 0.0)?,
        problem.boundary.end_speed == 0.0 && stands_still(problem, 1.0)?,
    );
    for j in 1..=END_HALVINGS {
        let f = 0.5f64.powi(j as i32);
        if start {
            out.push(s[0] + f * (s[1] - s[0]));
        }
        if end {
            out.push(s[n - 1] - f * (s[n - 1] - s[n - 2]));
        }
    }
    out.sort_by(f64::total_cmp);
    out.dedup();
    Ok(out)
}

/// Whether every joint's `q'` is zero at `s` (to round-off of the path's own size).
fn stands_still(problem: &Problem, s: f64) -> Result<bool> {
    let n = problem.robot.dof();
    let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    problem.path.eval(s, &mut q, &mut dq, &mut ddq)?;
    let size = 1.0 + q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    Ok(dq.iter().all(|d| d.abs() <= 1e-9 * size))
}

/// Grids with more intervals than this are started from the solution on a coarser grid of
/// about this many intervals (every m-th point): its iterates are cheap, and the fine grid then
/// needs only a few.
const COARSE_INTERVALS: usize = 100;

/// The SCP on the given grid, from the feasible start — or, on a fine grid, from the solution
/// on a coarse one (the feasible start again if that fails); with the coarse iterates' count.
fn first_grid(
    problem: &Problem,
    limits: &LimitSet,
    s: &[f64],
    second: &Profile,
    scale: f64,
    settings: &SolverSettings,
) -> Result<(Scp, usize)> {
    let from_caps = |s: &[f64], second: &Profile| -> Result<Scp> {
        let points = CheckedPoints::evaluate(problem, limits, s)?;
        check_boundary_accelerations(problem, &points)?;
        let caps: Vec<f64> = (points.points.iter())
            .map(|p| second.point_state(p.interval, p.sigma).b)
            .collect();
        iterate(
            problem,
            &points,
            scale,
            Start::Caps(&caps, second),
            settings,
        )
    };
    let base = problem.grid.points();
    let stride = (base.len() - 1) / COARSE_INTERVALS;
    if stride < 2 {
        return Ok((from_caps(s, second)?, 0));
    }
    // every m-th point of the given grid, without the graded ends
    let mut coarse: Vec<f64> = base.iter().step_by(stride).copied().collect();
    if coarse.last() != base.last() {
        coarse.pop();
        coarse.push(base[base.len() - 1]);
    }
    let coarse_second = resampled_second(second, &coarse)?;
    let warm = from_caps(&coarse, &coarse_second).and_then(|c| {
        let reference = resampled(&c.best.profile, s)?;
        let points = CheckedPoints::evaluate(problem, limits, s)?;
        let fine = iterate(
            problem,
            &points,
            scale,
            Start::Reference(&reference),
            settings,
        )?;
        Ok((fine, c.objectives.len()))
    });
    match warm {
        Ok(found) => Ok(found),
        Err(_) => Ok((from_caps(s, second)?, 0)),
    }
}

/// The second-order profile's `b` at the points `s` (its `b` is linear on each of its
/// intervals), as a profile.
fn resampled_second(second: &Profile, s: &[f64]) -> Result<Profile> {
    let old = second.s();
    let b = s
        .iter()
        .map(|&x| {
            let k = old.partition_point(|&p| p <= x).clamp(1, old.len() - 1) - 1;
            second.point_state(k, x - old[k]).b
        })
        .collect();
    Profile::from_b(s.to_vec(), b)
}

/// The program's scale `B`: the median `b` of the second-order optimum (not its largest, which a
/// path standing still at an end, `q' = 0`, makes arbitrarily large).
fn typical_speed_squared(second: &Profile) -> f64 {
    let mut b: Vec<f64> = second.b().iter().copied().filter(|b| *b > 0.0).collect();
    b.sort_by(f64::total_cmp);
    b.get(b.len() / 2)
        .copied()
        .unwrap_or(1.0)
        .max(f64::MIN_POSITIVE)
}

/// Refuses a given boundary `s̈` that the second-order limits at that end forbid at the given
/// speed, with the range they allow and the limit that sets each side.
fn check_boundary_accelerations(problem: &Problem, points: &CheckedPoints) -> Result<()> {
    let b = &problem.boundary;
    let last = points.points.len() - 1;
    let ends = [
        (
            "boundary.start_acceleration",
            b.start_acceleration,
            b.start_speed,
            0,
            "s = 0",
        ),
        (
            "boundary.end_acceleration",
            b.end_acceleration,
            b.end_speed,
            last,
            "s = 1",
        ),
    ];
    for (field, a, speed, index, at) in ends {
        let Some(a) = a else { continue };
        let bb = speed * speed;
        let (mut lo, mut hi) = ((f64::NEG_INFINITY, None), (f64::INFINITY, None));
        for row in points.points[index].rows.iter().filter(|r| r.alpha != 0.0) {
            let (x, y) = (
                (row.lo - row.beta * bb) / row.alpha,
                (row.hi - row.beta * bb) / row.alpha,
            );
            let (from, to) = if row.alpha > 0.0 { (x, y) } else { (y, x) };
            if from > lo.0 {
                lo = (from, Some(row));
            }
            if to < hi.0 {
                hi = (to, Some(row));
            }
        }
        if a < lo.0 || a > hi.0 {
            let name = |r: Option<&crate::discrete::third_order::PointRow>| {
                r.map_or("nothing".to_string(), |r| {
                    format!("{} of {}", r.kind, r.kind.component_name(r.component))
                })
            };
            return Err(Error::invalid(
                field,
                format!(
                    "s̈ = {a} cannot be met at {at} with ṡ = {speed}: the limits there allow s̈ in [{:.6}, {:.6}] ({} bounds it from below, {} from above)",
                    lo.0,
                    hi.0,
                    name(lo.1),
                    name(hi.1)
                ),
            ));
        }
    }
    Ok(())
}

/// Refuses, before solving, jerk limits so low that the motion's samples would not fit the
/// budget: a joint moving `D` from rest to rest under `|q⃛| ≤ J` alone needs at least
/// `T = (32 D / J)^{1/3}` (jerk ±J in four equal phases).
fn check_jerk_duration(problem: &Problem, rate_hz: f64) -> Result<()> {
    let (Some(jerk), true) = (
        &problem.limits.jerk,
        problem.boundary.start_speed == 0.0 && problem.boundary.end_speed == 0.0,
    ) else {
        return Ok(());
    };
    let n = problem.robot.dof();
    let (mut q0, mut q1, mut d, mut dd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    problem.path.eval(0.0, &mut q0, &mut d, &mut dd)?;
    problem.path.eval(1.0, &mut q1, &mut d, &mut dd)?;
    let (joint, least) = (0..n)
        .map(|i| (i, (32.0 * (q1[i] - q0[i]).abs() / jerk[i]).cbrt()))
        .fold((0, 0.0), |best, x| if x.1 > best.1 { x } else { best });
    let samples = least * rate_hz;
    let budget = crate::solver::budget::max_samples(n) as f64;
    if samples > budget {
        return Err(Error::invalid(
            format!("limits.jerk[{joint}]"),
            format!(
                "with these jerk limits the motion lasts at least {least:.3e} s (joint {} moves {:.3} from rest to rest at |q⃛| ≤ {}): {samples:.2e} samples at {rate_hz} Hz, more than the {budget:.2e} the memory and output budget allow; raise the jerk limit or lower the output rate",
                joint + 1,
                (q1[joint] - q0[joint]).abs(),
                jerk[joint]
            ),
        ));
    }
    Ok(())
}

/// The iterates and durations of each grid.
struct Rounds {
    per_round: Vec<usize>,
    durations: Vec<f64>,
}

/// What the report needs beyond the last round.
struct Summary {
    second_order_duration: f64,
    started: Instant,
    /// From the start to the first grid's SCP answer (the second-order solve included).
    first_solve: std::time::Duration,
    initial_points: usize,
}

/// The time-optimal second-order profile on the given grid (no third-order limit): the caps
/// of the feasible start, the scale, and the cost of the jerk limits. The automatic choice,
/// not reachability alone: near a clamped end (`q' = q'' = 0`) the one-step map is not monotone
/// and reachability's greedy profile can be far from optimal (18.3 s for 2.04 s on the Franka
/// example at 1001 points, certified gap 0.89); the SOCP then runs.
fn second_order(problem: &Problem) -> Result<Profile> {
    let mut plain = problem.clone();
    plain.limits.jerk = None;
    plain.limits.torque_rate = None;
    plain.boundary.start_acceleration = None;
    plain.boundary.end_acceleration = None;
    plain.objective = Objective::default();
    let discrete = Arc::new(DiscreteProblem::from_problem(&plain)?);
    let solution = solve_discrete(discrete, SolverSettings::default().solver().as_ref(), None)?;
    Ok(solution.profile().clone())
}

/// Zones narrowing each exceeded limit on its interval and the neighbours by its excess (and
/// half the tolerance more): halving alone does not help where a value's shape between
/// checked points does not change with the interval's width (a start from rest).
fn narrowed(s: &[f64], checked: &Checked, tolerance: f64) -> Vec<Zone> {
    checked
        .excesses
        .iter()
        .map(|&(k, kind, component, ratio)| Zone {
            from: s[k.saturating_sub(1)],
            to: s[(k + 2).min(s.len() - 1)],
            kind,
            component,
            factor: (1.0 - 0.5 * tolerance) / ratio,
        })
        .collect()
}

/// `s` with every interval of `split` halved.
fn halved(s: &[f64], split: &[usize]) -> Vec<f64> {
    let mut out = Vec::with_capacity(s.len() + split.len());
    let mut next = split.iter().peekable();
    for k in 0..s.len() - 1 {
        out.push(s[k]);
        if next.peek() == Some(&&k) {
            out.push(0.5 * (s[k] + s[k + 1]));
            next.next();
        }
    }
    out.push(s[s.len() - 1]);
    out
}

/// `profile`'s `b` and `s̈` at the points `s` (a refinement of its grid).
fn resampled(profile: &Profile, s: &[f64]) -> Result<Profile> {
    let old = profile.s();
    let (mut b, mut a) = (Vec::with_capacity(s.len()), Vec::with_capacity(s.len()));
    for &x in s {
        let k = old.partition_point(|&p| p <= x).clamp(1, old.len() - 1) - 1;
        let state = profile.point_state(k, x - old[k]);
        b.push(state.b);
        a.push(state.a);
    }
    Profile::continuous(s.to_vec(), b, a)
}

fn finish(
    problem: &Problem,
    s: &[f64],
    scp: Scp,
    checked: &Checked,
    run: &Rounds,
    summary: Summary,
    guarantee: Option<&LimitGuarantee>,
) -> Result<Solution> {
    let solved = Problem {
        grid: Grid::from_points(s.to_vec())?,
        ..problem.clone()
    };
    let discrete = Arc::new(DiscreteProblem::from_problem(&solved)?);
    let mut report = scp.best.report.clone();
    report.checked = true;
    if !scp.converged {
        // the last program's certificate is not the iteration's: it stopped short of 1e-7
        report.status = SolveStatus::AlmostOptimal;
    }
    // the solve is every program of every round, not the last one alone
    report.solve_time = summary.started.elapsed();
    let third = ThirdOrderReport {
        iterations: run.per_round.iter().sum(),
        iterations_per_round: run.per_round.clone(),
        objectives: scp.objectives.clone(),
        final_change: scp.final_change,
        converged: scp.converged,
        stop: scp.stop.clone(),
        second_order_duration: summary.second_order_duration,
        jerk_ratio: checked.jerk.clone(),
        torque_rate_ratio: checked.torque_rate.clone(),
        differences: checked.differences.clone(),
        solve_time: summary.started.elapsed(),
    };
    let solution =
        Solution::of_profile(discrete, scp.best.profile, report)?.with_third_order(third);
    let Some(g) = guarantee else {
        return Ok(solution);
    };
    let rounds = run.per_round.len() - 1;
    let last_change = match run.durations.as_slice() {
        [.., before, last] => (before - last).abs() / last,
        _ => 0.0,
    };
    let solves = (0..=rounds)
        .map(|round| Attempt {
            solver: SolverKind::Clarabel,
            kept: true,
            why: String::new(),
            round,
        })
        .collect();
    let worst = checked.worst.as_ref().map(|w| Worst {
        s: w.s,
        limit: w.limit,
        component: w.component,
        name: w.name.clone(),
        ratio: w.ratio,
    });
    Ok(solution.with_guarantee(GuaranteeReport {
        tolerance: g.tolerance,
        solves,
        rounds,
        initial_points: summary.initial_points,
        grid_points: s.len(),
        end_point_rows: 0,
        tightened: false,
        tightened_infeasible: false,
        max_violation: checked.ratios.shifted(1.0),
        differences: checked.differences.clone(),
        worst,
        last_change,
        plain_time: summary.first_solve,
        total_time: summary.started.elapsed(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn graded_ends_halve_the_end_intervals_where_the_path_stands_still() {
        use crate::model::path::spline_fit::SplineEnds;
        use crate::model::path::JointSplinePath;
        let mut problem = crate::model::demo::demo_problem(11).unwrap();
        let s = [0.0, 0.25, 0.5, 1.0];
        // the demo's ellipse moves at both ends: no grading
        assert_eq!(graded_ends(&s, &problem).unwrap(), s.to_vec());
        let w = vec![vec![0.0; 4], vec![0.3, 0.2, 0.1, 0.05], vec![0.5; 4]];
        problem.path = Arc::new(JointSplinePath::through(&w, None, SplineEnds::Clamped).unwrap());
        assert_eq!(
            graded_ends(&s, &problem).unwrap(),
            vec![0.0, 0.0625, 0.125, 0.25, 0.5, 0.75, 0.875, 1.0]
        );
        problem.boundary.end_speed = 0.1;
        assert_eq!(
            graded_ends(&s, &problem).unwrap(),
            vec![0.0, 0.0625, 0.125, 0.25, 0.5, 1.0]
        );
    }

    #[test]
    fn halving_keeps_every_point() {
        let s = [0.0, 0.25, 0.5, 1.0];
        assert_eq!(halved(&s, &[0, 2]), vec![0.0, 0.125, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(halved(&s, &[]), s.to_vec());
    }
}
