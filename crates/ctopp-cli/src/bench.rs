//! `ctopp bench`: timing of the library's pipeline on the demo problem (formulation §3).
//!
//! For each grid size it times, as medians over repeated runs: path evaluation
//! ([`PathSamples::evaluate`]), constraint build ([`Constraints::build`]), the reachability solve,
//! the time + energy SOCP (γ₁ = 1) by ctopp's interior point and by Clarabel, side by side, the
//! time + torque-variation SOCP (γ₂ = 0.01) by the interior point, and the whole plain and
//! default (limits held on the samples) pipelines. It also reports the process's peak resident
//! memory (`VmHWM`, Linux only) and, over all sizes, the growth exponent `p` of each stage's
//! median in `time ∝ N^p` (least squares in log–log). `--json` prints the same medians as one
//! JSON object (see [`JsonReport`]). At the sizes from [`JERK_MIN_POINTS`] to [`JERK_MAX_POINTS`]
//! it also times the default-mode solve of `examples/panda_franka.toml` (jerk and torque-rate
//! limits, formulation §8) and counts its SCP iterates.

use std::io::Write;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use ctopp::solver::{reach, Clarabel, Ipm, Solver, SolverChoice, SolverSettings};
use ctopp::{Constraints, Objective, PathSamples, Problem};

/// Above this many grid points the SOCP stages are skipped (they take seconds each).
pub const SOCP_MAX_POINTS: usize = 20_001;

/// Above this many grid points Clarabel is skipped (the interior point still runs).
pub const CLARABEL_MAX_POINTS: usize = 10_001;

/// Above this many grid points the plain and default pipelines are skipped.
pub const PIPELINE_MAX_POINTS: usize = 20_001;

/// The SOCP and pipeline stages run at most this many times per size.
pub const SOCP_MAX_REPEATS: usize = 5;

/// Energy weight γ₁ of the time + energy stages.
pub const ENERGY_WEIGHT: f64 = 1.0;

/// Torque-variation weight γ₂ of the time + variation stage.
pub const VARIATION_WEIGHT: f64 = 0.01;

/// The jerk section runs at the bench sizes from this many grid points…
pub const JERK_MIN_POINTS: usize = 1001;

/// …up to this many (a jerk-limited solve is an SCP of many Clarabel programs: at 10 001 points
/// it would take far longer than the rest of the bench).
pub const JERK_MAX_POINTS: usize = 1001;

/// The jerk-limited solve runs at most this many times per size.
pub const JERK_MAX_REPEATS: usize = 3;

/// Number of timed stages.
pub const STAGE_COUNT: usize = 6;

/// Stage names, in table order.
pub const STAGES: [&str; STAGE_COUNT] = [
    "path eval",
    "build",
    "reachability",
    "ipm time+energy",
    "clarabel time+energy",
    "ipm time+variation",
];

/// Medians of the whole pipeline at one size: path evaluation, rows, solve and one 1 kHz
/// sampling, plain and in the default (guaranteed-limits) mode.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PipelineResult {
    /// Median seconds of the plain pipeline.
    pub plain_s: f64,
    /// Median seconds of the default pipeline.
    pub default_s: f64,
    /// Grid points of the default mode's final solution.
    pub final_grid: usize,
    /// Re-solves of the default mode after its first solve.
    pub rounds: usize,
}

/// Medians of one grid size; `None` where a stage was skipped.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SizeResult {
    /// N + 1.
    pub points: usize,
    /// Median seconds per stage, in the order of [`STAGES`].
    pub median_s: [Option<f64>; STAGE_COUNT],
    /// The plain and default pipelines (skipped above [`PIPELINE_MAX_POINTS`]).
    pub pipeline: Option<PipelineResult>,
    /// Peak resident memory of the process so far (KiB), where the OS reports it.
    pub peak_rss_kib: Option<u64>,
    /// Duration found by reachability.
    pub duration_reachability: f64,
    /// Relative difference of the time + energy objectives of the interior point and
    /// Clarabel (they solve the same program).
    pub socp_agreement: Option<f64>,
}

/// The default-mode solve of the Franka example (jerk and torque-rate limits) at one size.
#[derive(Debug, Clone, serde::Serialize)]
pub struct JerkResult {
    /// N + 1 of the given grid.
    pub points: usize,
    /// Median seconds of `ctopp::pipeline::run` in the default mode (1 kHz trajectory).
    pub default_s: f64,
    /// SCP iterates (convex programs) over all rounds of the last run.
    pub iterations: usize,
    /// Grid points of the final solution.
    pub final_grid: usize,
    /// Duration `T` of the last run (s).
    pub duration: f64,
}

/// What [`run`] measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchReport {
    pub repeats: usize,
    pub sizes: Vec<SizeResult>,
    /// Growth exponent per stage (`None` with fewer than two measured sizes).
    pub exponents: [Option<f64>; STAGE_COUNT],
    /// The jerk-limited solves, one per size in the jerk range.
    pub jerk: Vec<JerkResult>,
}

/// The medians of one size as `ctopp bench --json` prints them (milliseconds; `null` where a
/// stage was skipped).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JsonSize {
    pub n: usize,
    pub path_eval_ms: Option<f64>,
    pub build_ms: Option<f64>,
    pub reachability_ms: Option<f64>,
    pub socp_time_energy_ms: Option<f64>,
    pub clarabel_time_energy_ms: Option<f64>,
    pub socp_time_variation_ms: Option<f64>,
    pub plain_pipeline_ms: Option<f64>,
    pub default_pipeline_ms: Option<f64>,
    pub peak_rss_mib: Option<f64>,
}

/// One jerk-limited size as `ctopp bench --json` prints it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JsonJerk {
    pub n: usize,
    pub default_ms: f64,
    pub scp_iterations: usize,
    pub final_grid: usize,
    pub duration_s: f64,
}

/// `ctopp bench --json`: `{"sizes": [...], "jerk": [...]}`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JsonReport {
    pub sizes: Vec<JsonSize>,
    /// The Franka example's default-mode solves (empty when no size is in the jerk range).
    #[serde(default)]
    pub jerk: Vec<JsonJerk>,
}

impl From<&SizeResult> for JsonSize {
    fn from(r: &SizeResult) -> Self {
        let ms = |i: usize| r.median_s[i].map(|s| s * 1e3);
        JsonSize {
            n: r.points,
            path_eval_ms: ms(0),
            build_ms: ms(1),
            reachability_ms: ms(2),
            socp_time_energy_ms: ms(3),
            clarabel_time_energy_ms: ms(4),
            socp_time_variation_ms: ms(5),
            plain_pipeline_ms: r.pipeline.as_ref().map(|p| p.plain_s * 1e3),
            default_pipeline_ms: r.pipeline.as_ref().map(|p| p.default_s * 1e3),
            peak_rss_mib: r.peak_rss_kib.map(|k| k as f64 / 1024.0),
        }
    }
}

impl From<&BenchReport> for JsonReport {
    fn from(report: &BenchReport) -> Self {
        JsonReport {
            sizes: report.sizes.iter().map(JsonSize::from).collect(),
            jerk: (report.jerk.iter())
                .map(|j| JsonJerk {
                    n: j.points,
                    default_ms: j.default_s * 1e3,
                    scp_iterations: j.iterations,
                    final_grid: j.final_grid,
                    duration_s: j.duration,
                })
                .collect(),
        }
    }
}

/// Times the pipeline on the demo problem at each of `sizes` (grid points N + 1, each ≥ 2),
/// `repeats` runs per stage (≥ 1); names each stage on `progress` as it starts.
pub fn run(sizes: &[usize], repeats: usize, progress: &mut dyn Write) -> Result<BenchReport> {
    if repeats == 0 || sizes.is_empty() {
        bail!("bench needs at least one size and one repeat");
    }
    let mut results = Vec::with_capacity(sizes.len());
    for &points in sizes {
        results.push(measure(points, repeats, progress)?);
    }
    let exponents = std::array::from_fn(|i| growth_exponent(&results, i));
    let mut jerk = Vec::new();
    for &points in sizes {
        if (JERK_MIN_POINTS..=JERK_MAX_POINTS).contains(&points) {
            announce(
                progress,
                points,
                "jerk-limited Franka example, default mode",
            );
            jerk.push(measure_jerk(&franka_file(), points, repeats)?);
        }
    }
    Ok(BenchReport {
        repeats,
        sizes: results,
        exponents,
        jerk,
    })
}

/// Writes the tables of `report` for people: the stages, the growth exponents, the pipelines.
pub fn write_tables(report: &BenchReport, out: &mut dyn Write) -> Result<()> {
    let io = "writing the bench table";
    writeln!(
        out,
        "demo problem (seed SCARA ellipse), medians over {} runs",
        report.repeats
    )
    .context(io)?;
    writeln!(out, "{}", header()).context(io)?;
    for r in &report.sizes {
        writeln!(out, "{}", table_row(r)).context(io)?;
    }
    let line: Vec<String> = report
        .exponents
        .iter()
        .map(|e| e.map_or("—".to_string(), |p| format!("{p:.2}")))
        .collect();
    writeln!(out, "growth exponent p (time ∝ N^p): {}", pairs(&line)).context(io)?;
    writeln!(out).context(io)?;
    writeln!(out, "default (limits held on the samples, refined grid) vs plain, both with path evaluation, rows, solve and one 1 kHz sampling:").context(io)?;
    writeln!(
        out,
        "     N+1        plain      default   ratio   final grid   re-solves"
    )
    .context(io)?;
    for r in &report.sizes {
        if let Some(p) = &r.pipeline {
            writeln!(
                out,
                "{:>8} {:>9.2} ms {:>9.2} ms {:>6.2}× {:>12} {:>11}",
                r.points,
                p.plain_s * 1e3,
                p.default_s * 1e3,
                p.default_s / p.plain_s,
                p.final_grid,
                p.rounds
            )
            .context(io)?;
        }
    }
    write_jerk_table(report, out)
}

/// The jerk section's table: one row per size.
fn write_jerk_table(report: &BenchReport, out: &mut dyn Write) -> Result<()> {
    let io = "writing the bench table";
    if report.jerk.is_empty() {
        return Ok(());
    }
    writeln!(out).context(io)?;
    writeln!(out, "jerk limits: examples/panda_franka.toml (velocity, acceleration, jerk, torque, torque rate), default mode with a 1 kHz trajectory, medians over {} runs:", report.repeats.min(JERK_MAX_REPEATS)).context(io)?;
    writeln!(
        out,
        "     N+1      default   SCP iterations   final grid        T (s)"
    )
    .context(io)?;
    for j in &report.jerk {
        writeln!(
            out,
            "{:>8} {:>12} {:>16} {:>12} {:>12.6}",
            j.points,
            format_seconds(j.default_s),
            j.iterations,
            j.final_grid,
            j.duration
        )
        .context(io)?;
    }
    Ok(())
}

/// The Franka example of the source tree this binary was built from.
pub fn franka_file() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/panda_franka.toml")
}

/// Median wall time of `repeats` (at most [`JERK_MAX_REPEATS`]) default-mode solves of the
/// problem file `file` on a uniform grid of `points`; the last run's SCP iterates, grid and `T`.
pub fn measure_jerk(file: &std::path::Path, points: usize, repeats: usize) -> Result<JerkResult> {
    let mut problem = crate::problem_file::load(file)
        .with_context(|| format!("bench: the jerk example {}", file.display()))?
        .problem;
    problem.grid = ctopp::Grid::uniform(points)?;
    if !problem.limits.has_third_order() {
        bail!("bench: {} has no jerk or torque-rate limit", file.display());
    }
    let options = ctopp::SolveOptions::default();
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..repeats.clamp(1, JERK_MAX_REPEATS) {
        let started = Instant::now();
        let run = ctopp::pipeline::run(&problem, &options)?;
        times.push(started.elapsed());
        last = Some(run.solution);
    }
    let solution = last.context("bench repeats must be ≥ 1")?;
    let third = (solution.third_order()).context("a jerk-limited solve without its SCP report")?;
    Ok(JerkResult {
        points,
        default_s: median(&mut times).as_secs_f64(),
        iterations: third.iterations,
        final_grid: solution.profile().s().len(),
        duration: solution.profile().duration()?,
    })
}

/// Writes `report` as one JSON object (see [`JsonReport`]) and a newline.
pub fn write_json(report: &BenchReport, out: &mut dyn Write) -> Result<()> {
    serde_json::to_writer(&mut *out, &JsonReport::from(report))
        .context("writing the bench JSON")?;
    writeln!(out).context("writing the bench JSON")
}

fn header() -> String {
    let mut line = format!("{:>8}", "N+1");
    for stage in STAGES {
        line += &format!(" {stage:>w$}", w = stage.len().max(10));
    }
    line + &format!(
        " {:>15} {:>10} {:>12}",
        "clarabel/ipm", "agreement", "peak RSS"
    )
}

fn table_row(r: &SizeResult) -> String {
    let cell = |v: Option<f64>| v.map_or("—".to_string(), format_seconds);
    let mut line = format!("{:>8}", r.points);
    for (stage, v) in STAGES.iter().zip(&r.median_s) {
        line += &format!(" {:>w$}", cell(*v), w = stage.len().max(10));
    }
    let ratio = match (r.median_s[3], r.median_s[4]) {
        (Some(ipm), Some(clarabel)) if ipm > 0.0 => format!("{:.1}×", clarabel / ipm),
        _ => "—".to_string(),
    };
    let agreement = r
        .socp_agreement
        .map_or("—".to_string(), |a| format!("{a:.1e}"));
    let rss = r.peak_rss_kib.map_or("—".to_string(), |k| {
        format!("{:.1} MiB", k as f64 / 1024.0)
    });
    line + &format!(" {ratio:>15} {agreement:>10} {rss:>12}")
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

/// Names a stage on the progress stream (a closed stream does not stop the bench).
fn announce(progress: &mut dyn Write, points: usize, stage: &str) {
    let _ = writeln!(progress, "bench: {points} points: {stage}");
}

/// All stages at one size.
fn measure(points: usize, repeats: usize, progress: &mut dyn Write) -> Result<SizeResult> {
    let problem = ctopp::demo_problem(points)?;
    announce(progress, points, STAGES[0]);
    let (path_eval, samples) = timed(repeats, || evaluate(&problem))?;
    let limits = ctopp::LimitSet::of_problem(&problem);
    announce(progress, points, STAGES[1]);
    let (build, cons) = timed(repeats, || {
        Constraints::build(&samples, &limits, &problem.boundary, None)
    })?;
    announce(progress, points, STAGES[2]);
    let (reach_time, (profile, _)) = timed(repeats, || reach::solve(&cons))?;
    let mut median_s = [None; STAGE_COUNT];
    median_s[..3].copy_from_slice(&[Some(path_eval), Some(build), Some(reach_time)]);
    let mut socp_agreement = None;
    if points <= SOCP_MAX_POINTS {
        socp_agreement = measure_socp(&problem, points, repeats, &mut median_s, progress)?;
    }
    let pipeline = if points <= PIPELINE_MAX_POINTS {
        announce(progress, points, "plain and default pipelines");
        Some(measure_pipelines(points, repeats.min(SOCP_MAX_REPEATS))?)
    } else {
        None
    };
    Ok(SizeResult {
        points,
        median_s,
        pipeline,
        peak_rss_kib: peak_rss_kib(),
        duration_reachability: profile.duration()?,
        socp_agreement,
    })
}

/// The three SOCP stages into `median_s[3..6]`; returns the relative difference of the two
/// solvers' time + energy objectives.
fn measure_socp(
    problem: &Problem,
    points: usize,
    repeats: usize,
    median_s: &mut [Option<f64>; STAGE_COUNT],
    progress: &mut dyn Write,
) -> Result<Option<f64>> {
    let settings = SolverSettings {
        solver: SolverChoice::Socp,
        ..SolverSettings::default()
    };
    let energy = Objective {
        energy: ENERGY_WEIGHT,
        ..Objective::default()
    };
    let variation = Objective {
        torque_variation: VARIATION_WEIGHT,
        ..Objective::default()
    };
    let discrete = ctopp::DiscreteProblem::from_problem(problem)?;
    let (ipm, clarabel) = (Ipm::new(settings.clone()), Clarabel::new(settings));
    let with_energy = discrete.with_objective(energy)?;
    let with_variation = discrete.with_objective(variation)?;
    let stages: [(usize, &dyn Solver, &ctopp::DiscreteProblem); 3] = [
        (3, &ipm, &with_energy),
        (4, &clarabel, &with_energy),
        (5, &ipm, &with_variation),
    ];
    let mut objectives = [None; STAGE_COUNT];
    for (slot, solver, discrete) in stages {
        if slot == 4 && points > CLARABEL_MAX_POINTS {
            continue;
        }
        announce(progress, points, STAGES[slot]);
        let timing = timed(repeats.min(SOCP_MAX_REPEATS), || {
            solver.solve(discrete, None)
        });
        match timing {
            Ok((t, (_, report))) => {
                median_s[slot] = Some(t);
                objectives[slot] = report.certificate.map(|c| c.primal_objective);
            }
            // the reference may fail where ctopp's solver does not (Clarabel on tiny grids)
            Err(e) if slot == 4 => {
                let _ = writeln!(progress, "bench: Clarabel at {points} points: {e:#}");
            }
            Err(e) => return Err(e),
        }
    }
    Ok(match (objectives[3], objectives[4]) {
        (Some(ours), Some(theirs)) => {
            Some((ours - theirs).abs() / theirs.abs().max(f64::MIN_POSITIVE))
        }
        _ => None,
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

/// `ctopp bench`: progress on stderr, then the tables (or, with `json`, one JSON object) on
/// stdout.
pub fn print(sizes: &[usize], repeats: usize, json: bool) -> Result<()> {
    let report = run(sizes, repeats.max(1), &mut std::io::stderr())?;
    let mut stdout = std::io::stdout().lock();
    if json {
        write_json(&report, &mut stdout)?;
    } else {
        write_tables(&report, &mut stdout)?;
    }
    stdout.flush().context("writing the bench report")
}

/// Interleaved runs of the plain and the default (guaranteed-limits) solve of the demo at
/// `points`; their medians, the default's final grid and re-solves.
fn measure_pipelines(points: usize, repeats: usize) -> Result<PipelineResult> {
    let problem = Arc::new(ctopp::demo_problem(points)?);
    let solver = SolverSettings::default().solver();
    let guarantee = ctopp::LimitGuarantee::default();
    let (mut plain, mut default) = (Vec::new(), Vec::new());
    let mut last = None;
    for _ in 0..repeats.max(1) {
        let started = Instant::now();
        let discrete = Arc::new(ctopp::DiscreteProblem::new(problem.clone())?);
        let solution = ctopp::strategy::scp::solve_discrete(discrete, solver.as_ref(), None)?;
        solution.trajectory(1000.0)?;
        plain.push(started.elapsed());
        let started = Instant::now();
        let discrete = Arc::new(ctopp::DiscreteProblem::new(problem.clone())?);
        let (solution, _) =
            ctopp::solve_within_limits(discrete, solver.as_ref(), &guarantee, 1000.0)?;
        default.push(started.elapsed());
        last = solution.guarantee().cloned();
    }
    let (final_grid, rounds) = last.map_or((0, 0), |g| (g.grid_points, g.rounds));
    Ok(PipelineResult {
        plain_s: median(&mut plain).as_secs_f64(),
        default_s: median(&mut default).as_secs_f64(),
        final_grid,
        rounds,
    })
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
                median_s: [
                    Some(((points - 1) as f64).powi(2)),
                    None,
                    None,
                    None,
                    None,
                    None,
                ],
                pipeline: None,
                peak_rss_kib: None,
                duration_reachability: 1.0,
                socp_agreement: None,
            })
            .collect();
        let p = growth_exponent(&results, 0).unwrap();
        assert!((p - 2.0).abs() < 1e-12);
        assert!(growth_exponent(&results, 1).is_none());
    }

    #[test]
    fn run_measures_every_stage_and_prints_a_row_per_size() {
        let mut progress = Vec::new();
        let report = run(&[11, 101], 1, &mut progress).unwrap();
        assert_eq!(report.sizes.len(), 2);
        let progress = String::from_utf8(progress).unwrap();
        assert!(progress.contains("bench: 101 points: ipm time+variation"));
        // both SOCP solvers ran on the same program and found the same optimum
        let agreement = report.sizes[1].socp_agreement.unwrap();
        assert!(agreement < 1e-6, "ipm vs clarabel: {agreement:e}");
        let mut out = Vec::new();
        write_tables(&report, &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        // heading, header, 2 rows, exponents, blank, heading, header, 2 pipeline rows
        assert_eq!(text.lines().count(), 10, "{text}");
        assert!(run(&[], 1, &mut Vec::new()).is_err());
    }

    #[test]
    fn json_holds_the_table_medians_in_milliseconds() {
        let report = run(&[101], 1, &mut std::io::sink()).unwrap();
        let mut out = Vec::new();
        write_json(&report, &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!(text.lines().count(), 1);
        let value: serde_json::Value = serde_json::from_str(&text).unwrap();
        let size = &value["sizes"][0];
        for key in [
            "n",
            "path_eval_ms",
            "build_ms",
            "reachability_ms",
            "socp_time_energy_ms",
            "socp_time_variation_ms",
            "plain_pipeline_ms",
            "default_pipeline_ms",
            "peak_rss_mib",
        ] {
            assert!(size.get(key).is_some(), "{key} missing in {text}");
        }
        let parsed: JsonReport = serde_json::from_value(value).unwrap();
        let r = &report.sizes[0];
        assert_eq!(parsed.sizes[0].n, 101);
        let close = |ms: Option<f64>, s: Option<f64>| match (ms, s) {
            (Some(ms), Some(s)) => (ms - s * 1e3).abs() <= 1e-9 * ms.abs().max(1.0),
            _ => false,
        };
        assert!(close(parsed.sizes[0].reachability_ms, r.median_s[2]));
        assert!(close(parsed.sizes[0].socp_time_variation_ms, r.median_s[5]));
        let plain = r.pipeline.as_ref().map(|p| p.plain_s);
        assert!(close(parsed.sizes[0].plain_pipeline_ms, plain));
    }

    #[test]
    fn jerk_section_is_in_the_table_and_the_json() {
        let mut report = run(&[11], 1, &mut std::io::sink()).unwrap();
        assert!(report.jerk.is_empty(), "11 points is below the jerk range");
        report.jerk.push(JerkResult {
            points: 1001,
            default_s: 0.25,
            iterations: 17,
            final_grid: 1040,
            duration: 2.5,
        });
        let mut out = Vec::new();
        write_tables(&report, &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        let row = text.lines().last().unwrap();
        let cells: Vec<&str> = row.split_whitespace().collect();
        assert_eq!(
            cells,
            ["1001", "250.00", "ms", "17", "1040", "2.500000"],
            "{text}"
        );
        let mut out = Vec::new();
        write_json(&report, &mut out).unwrap();
        let parsed: JsonReport = serde_json::from_slice(&out).unwrap();
        let jerk = &parsed.jerk[0];
        assert_eq!(
            (jerk.n, jerk.scp_iterations, jerk.final_grid),
            (1001, 17, 1040)
        );
        assert!((jerk.default_ms - 250.0).abs() < 1e-9 && jerk.duration_s == 2.5);
    }

    #[test]
    fn jerk_measurement_solves_the_franka_example_no_faster_than_its_velocity_limits_allow() {
        let file = franka_file();
        // the example's own grid: on 101 or 201 points the default mode stops with Clarabel's
        // "insufficient progress" (a library issue, reported with the figures in docs/performance.md)
        let jerk = measure_jerk(&file, 1001, 1).unwrap();
        assert_eq!(jerk.points, 1001);
        assert!(jerk.iterations >= 1 && jerk.final_grid >= 1001, "{jerk:?}");
        // independently: joint i travels at least Σ|Δ waypoint| at |q̇| ≤ v_i, so T ≥ that / v_i
        let problem = crate::problem_file::load(&file).unwrap().problem;
        let velocity = problem.limits.velocity.unwrap().max;
        let waypoints: [[f64; 7]; 5] = [
            [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
            [0.8, -0.3, 0.2, -1.9, 0.3, 1.9, 1.2],
            [1.4, 0.2, -0.2, -1.5, -0.3, 2.3, 0.4],
            [0.6, 0.4, 0.5, -1.2, 0.6, 2.0, -0.3],
            [-0.2, 0.1, 0.3, -1.6, 0.2, 1.7, 0.5],
        ];
        let bound = (0..7)
            .map(|i| {
                let travel: f64 = waypoints
                    .windows(2)
                    .map(|w| (w[1][i] - w[0][i]).abs())
                    .sum();
                travel / velocity[i]
            })
            .fold(0.0, f64::max);
        assert!(
            jerk.duration > bound && jerk.duration < 10.0 * bound,
            "{} vs {bound}",
            jerk.duration
        );
        // a file without jerk limits is refused, not timed as if it had them
        let plain = file.with_file_name("panda_waypoints.toml");
        let e = measure_jerk(&plain, 101, 1).unwrap_err();
        assert!(format!("{e:#}").contains("no jerk"), "{e:#}");
    }
}
