//! `ctopp bench`: timing of the library's pipeline on the demo problem (formulation §3).
//!
//! For each grid size it times, as medians over repeated runs: path evaluation
//! ([`PathSamples::evaluate`]), constraint build ([`Constraints::build`]), the reachability solve,
//! and the SOCP with the time-only and the time + energy (γ₁ = 0.1) objectives. It also reports
//! the process's peak resident memory (`VmHWM`, Linux only) and, over all sizes, the growth
//! exponent `p` of each stage's median in `time ∝ N^p` (least squares in log–log).

use std::io::Write;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use ctopp::solve::{reach, Socp, Solver, SolverChoice, SolverSettings};
use ctopp::{Constraints, Objective, PathSamples, Problem};

/// Above this many grid points the SOCP stages are skipped (they take seconds each).
pub const SOCP_MAX_POINTS: usize = 20_001;

/// The SOCP stages run at most this many times per size.
pub const SOCP_MAX_REPEATS: usize = 5;

/// Energy weight γ₁ of the time + energy stage.
pub const ENERGY_WEIGHT: f64 = 0.1;

/// Stage names, in table order.
pub const STAGES: [&str; 5] = [
    "path eval",
    "build",
    "reachability",
    "socp time",
    "socp time+energy",
];

/// Medians of one grid size; `None` where a stage was skipped.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SizeResult {
    /// N + 1.
    pub points: usize,
    /// Median seconds per stage, in the order of [`STAGES`].
    pub median_s: [Option<f64>; 5],
    /// Peak resident memory of the process so far (KiB), where the OS reports it.
    pub peak_rss_kib: Option<u64>,
    /// Durations found by reachability and by the SOCP (time only), for a sanity check.
    pub duration_reachability: f64,
    pub duration_socp: Option<f64>,
}

/// What [`run`] measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchReport {
    pub repeats: usize,
    pub sizes: Vec<SizeResult>,
    /// Growth exponent per stage (`None` with fewer than two measured sizes).
    pub exponents: [Option<f64>; 5],
}

/// Times the pipeline on the demo problem at each of `sizes` (grid points N + 1, each ≥ 2),
/// `repeats` runs per stage (≥ 1), and prints a table to `out`.
pub fn run(sizes: &[usize], repeats: usize, out: &mut dyn Write) -> Result<BenchReport> {
    if repeats == 0 || sizes.is_empty() {
        bail!("bench needs at least one size and one repeat");
    }
    let io = "writing the bench table";
    writeln!(out, "{}", header()).context(io)?;
    let mut results = Vec::with_capacity(sizes.len());
    for &points in sizes {
        let result = measure(points, repeats)?;
        writeln!(out, "{}", table_row(&result)).context(io)?;
        results.push(result);
    }
    let exponents = std::array::from_fn(|i| growth_exponent(&results, i));
    let line: Vec<String> = exponents
        .iter()
        .map(|e| e.map_or("—".to_string(), |p| format!("{p:.2}")))
        .collect();
    writeln!(out, "growth exponent p (time ∝ N^p): {}", pairs(&line)).context(io)?;
    Ok(BenchReport {
        repeats,
        sizes: results,
        exponents,
    })
}

fn header() -> String {
    format!(
        "{:>8} {:>12} {:>12} {:>13} {:>12} {:>17} {:>12}",
        "N+1", "path eval", "build", "reachability", "socp time", "socp time+energy", "peak RSS"
    )
}

fn table_row(r: &SizeResult) -> String {
    let cell = |v: Option<f64>| v.map_or("—".to_string(), format_seconds);
    format!(
        "{:>8} {:>12} {:>12} {:>13} {:>12} {:>17} {:>12}",
        r.points,
        cell(r.median_s[0]),
        cell(r.median_s[1]),
        cell(r.median_s[2]),
        cell(r.median_s[3]),
        cell(r.median_s[4]),
        r.peak_rss_kib.map_or("—".to_string(), |k| format!(
            "{:.1} MiB",
            k as f64 / 1024.0
        ))
    )
}

fn pairs(values: &[String]) -> String {
    STAGES
        .iter()
        .zip(values)
        .map(|(s, v)| format!("{s} {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `1.23 ms`-style formatting.
fn format_seconds(s: f64) -> String {
    if s < 1e-3 {
        format!("{:.1} µs", s * 1e6)
    } else if s < 1.0 {
        format!("{:.2} ms", s * 1e3)
    } else {
        format!("{s:.2} s")
    }
}

/// All stages at one size.
fn measure(points: usize, repeats: usize) -> Result<SizeResult> {
    let problem = ctopp::demo_problem(points)?;
    let (path_eval, samples) = timed(repeats, || evaluate(&problem))?;
    let limits = problem.limit_set();
    let (build, cons) = timed(repeats, || {
        Constraints::build(&samples, &limits, &problem.boundary, None)
    })?;
    let (reach_time, (profile, _)) = timed(repeats, || reach::solve(&cons))?;
    let mut median_s = [Some(path_eval), Some(build), Some(reach_time), None, None];
    let mut duration_socp = None;
    if points <= SOCP_MAX_POINTS {
        let settings = SolverSettings {
            solver: SolverChoice::Socp,
            ..SolverSettings::default()
        };
        let energy = Objective {
            energy: ENERGY_WEIGHT,
            ..Objective::default()
        };
        let discrete = problem.discretize()?;
        let socp = Socp::new(settings);
        for (slot, objective) in [(3, Objective::time_only()), (4, energy)] {
            let with_objective = discrete.with_objective(objective)?;
            let (t, (p, _)) = timed(repeats.min(SOCP_MAX_REPEATS), || {
                socp.solve(&with_objective, None)
            })?;
            median_s[slot] = Some(t);
            if slot == 3 {
                duration_socp = Some(p.duration()?);
            }
        }
    }
    Ok(SizeResult {
        points,
        median_s,
        peak_rss_kib: peak_rss_kib(),
        duration_reachability: profile.duration()?,
        duration_socp,
    })
}

fn evaluate(problem: &Problem) -> ctopp::Result<PathSamples> {
    PathSamples::evaluate(problem.robot.as_ref(), problem.path.as_ref(), &problem.grid)
}

/// Median wall time of `repeats` calls, and the last call's value.
fn timed<T>(repeats: usize, mut f: impl FnMut() -> ctopp::Result<T>) -> Result<(f64, T)> {
    let mut times = Vec::with_capacity(repeats);
    let mut last = None;
    for _ in 0..repeats {
        let started = Instant::now();
        let value = f()?;
        times.push(started.elapsed());
        last = Some(value);
    }
    let value = last.context("bench repeats must be ≥ 1")?;
    Ok((median(&mut times).as_secs_f64(), value))
}

fn median(times: &mut [Duration]) -> Duration {
    times.sort();
    let n = times.len();
    if n % 2 == 1 {
        times[n / 2]
    } else {
        (times[n / 2 - 1] + times[n / 2]) / 2
    }
}

/// Peak resident set size (`VmHWM` of `/proc/self/status`), in KiB; `None` where the OS has no
/// such file (the table then shows "—").
pub fn peak_rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Least-squares slope of `log t` against `log N` for stage `i`, N = intervals.
pub fn growth_exponent(results: &[SizeResult], i: usize) -> Option<f64> {
    let points: Vec<(f64, f64)> = results
        .iter()
        .filter_map(|r| {
            let t = r.median_s[i]?;
            (t > 0.0 && r.points > 1).then(|| (((r.points - 1) as f64).ln(), t.ln()))
        })
        .collect();
    if points.len() < 2 {
        return None;
    }
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
    let sxx: f64 = points.iter().map(|(x, _)| (x - mx) * (x - mx)).sum();
    let sxy: f64 = points.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// `ctopp bench`: prints the heading and one row per grid size to stdout.
pub fn print(sizes: &[usize], repeats: usize) -> Result<()> {
    println!("demo problem (seed SCARA ellipse), medians over {repeats} runs");
    run(sizes, repeats.max(1), &mut std::io::stdout())?;
    println!();
    println!("default (limits held on the samples, refined grid) vs plain, both with path evaluation, rows, solve and one 1 kHz sampling:");
    println!("     N+1        plain      default   ratio   final grid   re-solves");
    for &points in sizes {
        guaranteed_row(points, repeats.max(1))?;
    }
    Ok(())
}

/// Interleaved runs of the plain and the default (guaranteed-limits) solve of the demo at
/// `points`; prints their medians and the ratio.
fn guaranteed_row(points: usize, repeats: usize) -> Result<()> {
    use std::sync::Arc;
    let problem = Arc::new(ctopp::demo_problem(points)?);
    let solver = SolverSettings::default().solver();
    let guarantee = ctopp::LimitGuarantee::default();
    let (mut plain, mut default) = (Vec::new(), Vec::new());
    let mut last = None;
    for _ in 0..repeats {
        let started = Instant::now();
        let discrete = Arc::new(ctopp::DiscreteProblem::new(problem.clone())?);
        let solution = ctopp::Solution::solve(discrete, solver.as_ref(), None)?;
        solution.trajectory(guarantee.rate_hz)?;
        plain.push(started.elapsed());
        let started = Instant::now();
        let discrete = Arc::new(ctopp::DiscreteProblem::new(problem.clone())?);
        let (solution, _) = ctopp::solve_within_limits(discrete, solver.as_ref(), &guarantee)?;
        default.push(started.elapsed());
        last = solution.guarantee().cloned();
    }
    let median = |mut v: Vec<Duration>| {
        v.sort();
        v[v.len() / 2]
    };
    let (p, d) = (median(plain), median(default));
    let (grid, rounds) = last.map_or((0, 0), |g| (g.grid_points, g.rounds));
    println!(
        "{points:>8} {:>9.2} ms {:>9.2} ms {:>6.2}× {grid:>12} {rounds:>11}",
        p.as_secs_f64() * 1e3,
        d.as_secs_f64() * 1e3,
        d.as_secs_f64() / p.as_secs_f64()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponent_of_a_power_law() {
        let results: Vec<SizeResult> = [101usize, 1001, 10001]
            .iter()
            .map(|&points| SizeResult {
                points,
                median_s: [Some(((points - 1) as f64).powi(2)), None, None, None, None],
                peak_rss_kib: None,
                duration_reachability: 1.0,
                duration_socp: None,
            })
            .collect();
        let p = growth_exponent(&results, 0).unwrap();
        assert!((p - 2.0).abs() < 1e-12);
        assert!(growth_exponent(&results, 1).is_none());
    }

    #[test]
    fn run_prints_a_row_per_size() {
        let mut out = Vec::new();
        let report = run(&[11, 21], 1, &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!(report.sizes.len(), 2);
        assert_eq!(text.lines().count(), 4);
        assert!(report.sizes[1].duration_socp.is_some());
        assert!(run(&[], 1, &mut Vec::new()).is_err());
    }
}
