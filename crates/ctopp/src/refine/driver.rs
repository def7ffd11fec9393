//! The refine-first loop: solve, check the exact dynamics, refine where it fails, re-solve.
//!
//! Each round solves on the current grid, then evaluates the exact model on both sides of every
//! grid point (where `s̈` jumps) and at every output sample. A grid point exceeded on the side
//! of interval k gets that interval's exact end-point rows ([`super::end_point_rows`]); an
//! interval exceeded at a sample in its interior is split ([`super::Marks::split`]). Path ends
//! where `q' = 0` are graded from the start (the first interval there loses time in
//! proportion to its width). The loop ends when every checked value is within
//! `tolerance / 2`, or when the next grid would pass `max_points`.

use std::collections::BTreeSet;
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::{at_rest, end_point_rows, refine, resample, with_rows, End, GridCoefficients, Marks};
use crate::constraints::{Constraints, Row};
use crate::error::{LimitKind, Result};
use crate::problem::{Limits, Problem};
use crate::samples::PathSamples;
use crate::solve::SolverSettings;
use crate::trajectory::{torque_ratio, LimitRatios, Trajectory};
use crate::{solve_rows, Solution};

/// Settings of the refine-first loop.
#[derive(Debug, Clone, PartialEq)]
pub struct RefineSettings {
    /// Allowed relative excess over a limit (0.001 = 0.1 %).
    pub tolerance: f64,
    /// The grid never grows beyond this many points.
    pub max_points: usize,
    /// Solves at most (the first included).
    pub max_rounds: usize,
    /// Width of the first and last interval where the path starts or ends with `q' = 0`,
    /// relative to the initial one.
    pub end_grading: f64,
}

impl Default for RefineSettings {
    fn default() -> Self {
        RefineSettings {
            tolerance: 1e-3,
            max_points: 100_001,
            max_rounds: 8,
            end_grading: 1.0 / 64.0,
        }
    }
}

/// The worst checked value: where, which joint and limit, and its `value/limit`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Worst {
    pub s: f64,
    pub joint: usize,
    pub limit: LimitKind,
    pub ratio: f64,
}

/// What the loop did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RefineReport {
    /// Every checked value within the tolerance.
    pub satisfied: bool,
    pub tolerance: f64,
    /// Solves done (1: the first grid was enough).
    pub rounds: usize,
    pub initial_points: usize,
    pub final_points: usize,
    /// Exact end-point rows added.
    pub end_point_rows: usize,
    /// Largest `value/limit` per joint over both sides of every grid point and the samples.
    pub ratios: LimitRatios,
    /// The largest of those.
    pub worst: Option<Worst>,
    /// Relative duration change of the last round (an estimate of the distance to the
    /// converged optimum); 0 after one round.
    pub last_change: f64,
    /// Duration after the first solve.
    pub first_duration: f64,
    #[serde(skip)]
    pub first_time: Duration,
    #[serde(skip)]
    pub total_time: Duration,
}

/// Where the current solution is exceeded.
struct Findings {
    ratios: LimitRatios,
    worst: Option<Worst>,
    /// Limits near or over their bound at a grid point, as `(interval, end, kind, joint)`.
    rows: Vec<RowKey>,
    /// Intervals to split (their interior exceeds a limit), with the largest excess.
    splits: Vec<(usize, f64)>,
    /// Per interval, the largest excess at its two ends.
    end_excess: Vec<f64>,
}

/// An exact row: grid point (its `s` as bits, kept exactly by refinement), side, kind, joint.
type RowKey = (u64, End, u8, usize);

/// End-point rows are added where a limit is used beyond `1 − ROW_MARGIN` at a grid point.
const ROW_MARGIN: f64 = 2e-3;
/// ... and allow this fraction of the tolerance (the rest is left for the interiors).
const ROW_ALLOWANCE: f64 = 0.75;
/// Grid-point excesses beyond this many tolerances split their interval (in the first round,
/// and while the duration still changes by more than [`CONVERGED`] per round).
const SAW_TOOTH: f64 = 8.0;
/// A relative duration change per round below which the grid counts as converged.
const CONVERGED: f64 = 1e-3;

/// Interior excesses beyond this fraction of the tolerance split their interval.
const SPLIT_AT: f64 = 0.9;

/// Solves `problem` with the grid refined until the exact dynamics keep every limit within
/// `settings.tolerance` at both sides of every grid point and at every sample at `rate_hz`.
/// Returns the last solution, its trajectory and a report (`satisfied` false when the
/// budget ran out first).
pub fn solve_refined(
    problem: &Problem,
    solver: &SolverSettings,
    settings: &RefineSettings,
    rate_hz: f64,
) -> Result<(Solution, Trajectory, RefineReport)> {
    problem.validate()?;
    let started = Instant::now();
    let (robot, path) = (problem.robot.as_ref(), problem.path.as_ref());
    let initial = PathSamples::evaluate(robot, path, &problem.grid)?;
    if std::env::var("CTOPP_REFINE_DEBUG").is_ok() {
        eprintln!("  initial eval {:?}", started.elapsed());
    }
    let initial_points = initial.s.len();
    let mut exact: BTreeSet<RowKey> = BTreeSet::new();
    let mut samples = grade_rest_ends(initial, problem, settings, &mut exact)?;
    let mut coefficients: Option<GridCoefficients> = None;
    let mut rounds = 0;
    let mut durations = Vec::new();
    let mut first_time = Duration::ZERO;
    let tol = settings.tolerance;
    let debug = std::env::var("CTOPP_REFINE_DEBUG").is_ok();
    let mut prev_dt: Option<Vec<f64>> = None;
    loop {
        let build = Instant::now();
        let base = Constraints::build(&samples, &problem.limits, &problem.boundary)?;
        let t1 = build.elapsed();
        coefficients = GridCoefficients::evaluate(robot, &samples, coefficients.as_ref()).into();
        let Some(coeffs) = coefficients.as_ref() else {
            unreachable!()
        };
        let extra = exact_rows(problem, &samples, coeffs, &exact, ROW_ALLOWANCE * tol);
        let t2 = build.elapsed();
        let cons = with_rows(&base, &extra);
        let t3 = build.elapsed();
        let solution = solve_rows(problem, Arc::new(samples), cons, solver, build.elapsed())?;
        let t4 = build.elapsed();
        if debug {
            eprintln!(
                "  build {t1:?} exact {:?} merge {:?} solve {:?}",
                t2 - t1,
                t3 - t2,
                t4 - t3
            );
        }
        rounds += 1;
        durations.push(solution.terms.duration);
        if rounds == 1 {
            first_time = started.elapsed();
        }
        let s = &solution.samples.s;
        let t5 = Instant::now();
        let mut found = check_grid(problem, &solution, coeffs);
        if debug {
            eprintln!("  check grid {:?}", t5.elapsed());
        }
        let mut new_rows = 0;
        for key in &found.rows {
            new_rows += exact.insert(*key) as usize;
        }
        let last_round = rounds >= settings.max_rounds;
        // sample only once the grid points hold: that is the costlier check
        let grid_holds = found.worst.is_none_or(|w| w.ratio <= 1.0 + SPLIT_AT * tol);
        let _ = new_rows;
        let trajectory = if grid_holds || last_round {
            let t6 = Instant::now();
            let tr = solution.trajectory(problem, rate_hz)?;
            let t7 = t6.elapsed();
            check_samples(problem, &solution, &tr, tol, &mut found);
            if debug {
                eprintln!("  sample {t7:?} check {:?}", t6.elapsed() - t7);
            }
            Some(tr)
        } else {
            None
        };
        let mut marks = Marks::new(solution.profile.a.len());
        for &(k, excess) in &found.splits {
            marks.split(k, excess, tol / 8.0);
        }
        // the saw-tooth of a piecewise-constant s̈ costs time where its end-point rows bind:
        // halve it where it is large, in the first round, and again while the duration still
        // moves (a grid too coarse to have converged)
        let moving = durations.len() > 1 && relative_change(&durations).abs() > CONVERGED;
        if rounds == 1 || moving {
            for (k, e) in found.end_excess.iter().enumerate() {
                if *e > SAW_TOOTH * tol {
                    let pieces = (e / (SAW_TOOTH * tol)).ceil().clamp(2.0, 4.0) as u32;
                    marks.cut(k, pieces);
                }
            }
        }
        let next = marks.any().then(|| refine(s, &marks));
        if let Some(points) = &next {
            inherit_rows(&mut exact, s, points);
        }
        if debug {
            eprintln!(
                "round {rounds} at {:?}: T {:.7} points {} worst {:?} rows {} (new {new_rows}) splits {} next {:?}",
                started.elapsed(),
                solution.terms.duration,
                s.len(),
                found.worst.map(|w| (w.s, w.joint, w.limit, w.ratio)),
                exact.len(),
                found.splits.len(),
                next.as_ref().map(|p| p.len())
            );
        }
        if debug {
            let dt = solution.profile.interval_times()?;
            if let Some(prev) = prev_dt.as_ref().filter(|p: &&Vec<f64>| p.len() == dt.len()) {
                let mut bins = [0.0f64; 20];
                for k in 0..dt.len() {
                    bins[((s[k] * 20.0) as usize).min(19)] += dt[k] - prev[k];
                }
                eprintln!(
                    "  dt increase by s/20 (ms): {:?}",
                    bins.map(|b| (b * 1e5).round() / 100.0)
                );
            }
            prev_dt = Some(dt);
        }
        if false {
            eprintln!(
                "round {rounds}: T {:.7} points {} worst {:?} rows {} (new {new_rows}) splits {} next {:?}",
                solution.terms.duration,
                s.len(),
                found.worst.map(|w| (w.s, w.joint, w.limit, w.ratio)),
                exact.len(),
                found.splits.len(),
                next.as_ref().map(|p| p.len())
            );
        }
        let over_budget = next.as_ref().is_some_and(|p| p.len() > settings.max_points);
        if let Some(trajectory) = trajectory.filter(|_| next.is_none() || over_budget || last_round)
        {
            let max = found.worst.map_or(0.0, |w| w.ratio);
            let report = RefineReport {
                satisfied: max <= 1.0 + tol,
                tolerance: tol,
                rounds,
                initial_points,
                final_points: s.len(),
                end_point_rows: exact.len(),
                ratios: found.ratios,
                worst: found.worst,
                last_change: relative_change(&durations),
                first_duration: durations[0],
                first_time,
                total_time: started.elapsed(),
            };
            return Ok((solution, trajectory, report));
        }
        let old = Arc::clone(&solution.samples);
        samples = match next.filter(|_| !over_budget) {
            Some(points) => resample(&old, &points, robot, path)?,
            None => (*old).clone(),
        };
    }
}

/// The relative change of the last duration against the one before (0 with one).
fn relative_change(durations: &[f64]) -> f64 {
    match durations {
        [.., before, last] => (last - before) / before,
        _ => 0.0,
    }
}

/// The initial samples, with the grid graded toward a path end where `q' = 0` (a
/// zero-inertia end: the speed can jump there, and the first interval's width sets how
/// much time the discretization loses).
///
/// Every limit gets its end-point rows in the graded zone from the start: the exact values
/// there are O(1) off the midpoint ones whatever the width, so they would bind anyway.
fn grade_rest_ends(
    samples: PathSamples,
    problem: &Problem,
    settings: &RefineSettings,
    exact: &mut BTreeSet<RowKey>,
) -> Result<PathSamples> {
    let s = &samples.s;
    let last = s.len() - 1;
    let mut marks = Marks::new(last);
    let mut zones = Vec::new();
    for (k, width) in [(0, s[1] - s[0]), (last, s[last] - s[last - 1])] {
        if at_rest(&samples, k) {
            marks.focus(s[k], width * settings.end_grading);
            zones.push(if k == 0 {
                (s[0], s[1])
            } else {
                (s[last - 1], s[last])
            });
        }
    }
    if !marks.any() {
        return Ok(samples);
    }
    let points = refine(s, &marks);
    let kinds = row_kinds(&problem.limits);
    for &x in points
        .iter()
        .filter(|x| zones.iter().any(|z| z.0 <= **x && **x <= z.1))
    {
        for &(kind, joint) in &kinds {
            for end in [End::Start, End::Finish] {
                exact.insert((x.to_bits(), end, kind, joint));
            }
        }
    }
    resample(
        &samples,
        &points,
        problem.robot.as_ref(),
        problem.path.as_ref(),
    )
}

/// Every `(kind, joint)` that has rows (torque, and acceleration when limited).
fn row_kinds(limits: &Limits) -> Vec<(u8, usize)> {
    let n = limits.torque_max.len();
    let mut out: Vec<(u8, usize)> = (0..n).map(|i| (LimitKind::Torque as u8, i)).collect();
    if limits.acceleration.is_some() {
        out.extend((0..n).map(|i| (LimitKind::Acceleration as u8, i)));
    }
    out
}

/// New points of a split interval get, on both sides, the rows its end points have (the
/// limits that bind at its ends bind inside it too), so that splitting needs no extra round.
fn inherit_rows(exact: &mut BTreeSet<RowKey>, old: &[f64], new: &[f64]) {
    let mut kinds: std::collections::HashMap<u64, Vec<(u8, usize)>> = Default::default();
    for &(bits, _, kind, joint) in exact.iter() {
        kinds.entry(bits).or_default().push((kind, joint));
    }
    let mut j = 0;
    let mut added = Vec::new();
    for &x in new {
        while j + 1 < old.len() && old[j + 1] <= x {
            j += 1;
        }
        if old[j] == x || j + 1 >= old.len() {
            continue;
        }
        let parents = [old[j].to_bits(), old[j + 1].to_bits()];
        for (kind, joint) in parents.iter().filter_map(|b| kinds.get(b)).flatten() {
            for end in [End::Start, End::Finish] {
                added.push((x.to_bits(), end, *kind, *joint));
            }
        }
    }
    exact.extend(added);
}

/// The end-point rows of `exact` on the current grid (one model evaluation per grid side).
fn exact_rows(
    problem: &Problem,
    samples: &PathSamples,
    coefficients: &GridCoefficients,
    exact: &BTreeSet<RowKey>,
    allowance: f64,
) -> Vec<(usize, Row)> {
    let s = &samples.s;
    let mut out = Vec::new();
    let keys: Vec<&RowKey> = exact.iter().collect();
    for group in keys.chunk_by(|a, b| (a.0, a.1) == (b.0, b.1)) {
        let (bits, end) = (group[0].0, group[0].1);
        let at = f64::from_bits(bits);
        let Ok(p) = s.binary_search_by(|x| x.total_cmp(&at)) else {
            continue;
        };
        let k = match end {
            End::Start if p < s.len() - 1 => p,
            End::Finish if p > 0 => p - 1,
            _ => continue,
        };
        let wanted =
            |kind: LimitKind, joint: usize| group.iter().any(|g| g.2 == kind as u8 && g.3 == joint);
        let rows = end_point_rows(
            samples,
            coefficients,
            &problem.limits,
            (k, end),
            allowance,
            wanted,
        );
        out.extend(rows.into_iter().map(|r| (k, r)));
    }
    out
}

/// The exact model on both sides of every grid point: rows where a limit is near or over
/// its bound.
fn check_grid(problem: &Problem, sol: &Solution, coefficients: &GridCoefficients) -> Findings {
    let limits = &problem.limits;
    let n = problem.robot.dof();
    let (p, samples) = (&sol.profile, &sol.samples);
    let intervals = p.a.len();
    let mut found = Findings {
        ratios: zero_ratios(limits),
        worst: None,
        rows: Vec::new(),
        splits: Vec::new(),
        end_excess: vec![0.0; intervals],
    };
    let (mut qd, mut qdd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut rows = Vec::new();
    let mut end_excess = vec![0.0f64; intervals];
    for k in 0..=intervals {
        let (dq, ddq) = (samples.at(&samples.dq, k), samples.at(&samples.ddq, k));
        let (m, c, g) = coefficients.at(k);
        let b = p.b[k];
        let sides = [
            (k.checked_sub(1), End::Finish),
            ((k < intervals).then_some(k), End::Start),
        ];
        for (side, end) in sides {
            let Some(side) = side else { continue };
            let a = p.a[side];
            for i in 0..n {
                qd[i] = dq[i] * b.sqrt();
                qdd[i] = dq[i] * a + ddq[i] * b;
                tau[i] = m[i] * a + c[i] * b + g[i];
            }
            let bits = p.s[k].to_bits();
            record(
                &mut found,
                limits,
                p.s[k],
                (&tau, &qd, &qdd),
                |kind, joint, r| {
                    if r > 1.0 - ROW_MARGIN && kind != LimitKind::Velocity {
                        rows.push((bits, end, kind as u8, joint));
                    }
                    end_excess[side] = end_excess[side].max(r - 1.0);
                },
            );
        }
    }
    found.rows = rows;
    found.end_excess = end_excess;
    found
}

/// The exact model at every sample: intervals whose interior exceeds a limit are split.
fn check_samples(
    problem: &Problem,
    sol: &Solution,
    tr: &Trajectory,
    tolerance: f64,
    found: &mut Findings,
) {
    let n = problem.robot.dof();
    let p = &sol.profile;
    let intervals = p.a.len();
    let mut excess = vec![0.0f64; intervals];
    for j in 0..tr.len() {
        let k = p.s.partition_point(|&s| s <= tr.s[j]).clamp(1, intervals) - 1;
        let at = j * n..(j + 1) * n;
        let values = (&tr.tau[at.clone()], &tr.qd[at.clone()], &tr.qdd[at]);
        record(found, &problem.limits, tr.s[j], values, |_, _, r| {
            excess[k] = excess[k].max(r - 1.0);
        });
    }
    let trigger = SPLIT_AT * tolerance;
    found
        .splits
        .extend(excess.into_iter().enumerate().filter(|(_, e)| *e > trigger));
}

/// Adds one checked point's `(τ, q̇, q̈)` to the per-joint maxima and the worst value, and
/// passes each `(kind, joint, ratio)` to `each`.
fn record(
    found: &mut Findings,
    l: &Limits,
    s: f64,
    (tau, qd, qdd): (&[f64], &[f64], &[f64]),
    mut each: impl FnMut(LimitKind, usize, f64),
) {
    let mut note = |found: &mut Findings, limit: LimitKind, joint: usize, ratio: f64| {
        each(limit, joint, ratio);
        if found.worst.is_none_or(|w| ratio > w.ratio) {
            found.worst = Some(Worst {
                s,
                joint,
                limit,
                ratio,
            });
        }
    };
    for i in 0..tau.len() {
        let t = torque_ratio(tau[i], l.torque_min[i], l.torque_max[i]);
        found.ratios.torque[i] = found.ratios.torque[i].max(t);
        note(found, LimitKind::Torque, i, t);
        if let Some(v) = &l.velocity {
            let r = qd[i].abs() / v[i];
            if let Some(rv) = found.ratios.velocity.as_mut() {
                rv[i] = rv[i].max(r);
            }
            note(found, LimitKind::Velocity, i, r);
        }
        if let Some(a) = &l.acceleration {
            let r = qdd[i].abs() / a[i];
            if let Some(ra) = found.ratios.acceleration.as_mut() {
                ra[i] = ra[i].max(r);
            }
            note(found, LimitKind::Acceleration, i, r);
        }
    }
}

fn zero_ratios(l: &Limits) -> LimitRatios {
    let n = l.torque_max.len();
    LimitRatios {
        torque: vec![0.0; n],
        velocity: l.velocity.as_ref().map(|_| vec![0.0; n]),
        acceleration: l.acceleration.as_ref().map(|_| vec![0.0; n]),
    }
}
