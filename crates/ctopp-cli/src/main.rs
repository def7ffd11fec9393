//! `ctopp`: time-optimal trajectories along a path, from the command line.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use ctopp::outcome::simulate::{simulate, Controller, SimulationReport, SimulationSettings};
use ctopp::{SolverSettings, Trajectory};

use ctopp_cli::problem_file::{self, LoadedProblem, RunOptions};
use ctopp_cli::{bench, output};

#[derive(Parser)]
#[command(
    name = "ctopp",
    version,
    about = "Time-optimal, dynamics-aware trajectories along a path, by convex optimization"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Where and how a solving command writes.
#[derive(clap::Args)]
struct OutputArgs {
    /// Output folder.
    #[arg(long, default_value = "ctopp-out")]
    out: PathBuf,
    /// Skip the plots.
    #[arg(long)]
    no_plots: bool,
    /// Skip report.html (the interactive page with the summary, plots and the robot in 3-D).
    #[arg(long)]
    no_report: bool,
    /// The plain grid solution: skip the refinement that makes the sampled trajectory keep the limits.
    #[arg(long)]
    plain: bool,
}

impl OutputArgs {
    fn flags(&self, verify: Option<(f64, f64)>) -> Flags {
        Flags {
            no_plots: self.no_plots,
            no_report: self.no_report,
            plain: self.plain,
            verify,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Solve the built-in example: the seed SCARA following its ellipse (formulation §3).
    Demo {
        #[command(flatten)]
        output: OutputArgs,
    },
    /// Solve a problem file (TOML; `ctopp example` prints one).
    Solve {
        /// The problem file.
        problem: PathBuf,
        #[command(flatten)]
        output: OutputArgs,
    },
    /// Solve, then simulate the robot driven by the computed torques (open loop and with a
    /// computed-torque PD controller) and report how far it leaves the path.
    Verify {
        /// The problem file (default: the demo).
        problem: Option<PathBuf>,
        #[command(flatten)]
        output: OutputArgs,
        /// RK4 integration step (s); steps also end on every grid time.
        #[arg(long, default_value_t = 1e-4)]
        step: f64,
        /// Natural frequency of the tracking controller's error dynamics (rad/s).
        #[arg(long, default_value_t = 30.0)]
        omega: f64,
    },
    /// Print a commented problem file: the demo's, or with --urdf one for your own arm.
    Example {
        /// A URDF file: print a problem for that arm (its chain, the URDF's limits, a
        /// joint-space path inside its position limits) that `ctopp solve` takes as it is.
        #[arg(long)]
        urdf: Option<PathBuf>,
        /// First link of the chain (default: the URDF's root link).
        #[arg(long, requires = "urdf")]
        base_link: Option<String>,
        /// Last link of the chain (default: down from the base to where the tree branches).
        #[arg(long, requires = "urdf")]
        tip_link: Option<String>,
    },
    /// Time path evaluation, problem build and the solvers on the demo problem.
    Bench {
        /// Grid sizes N+1 to time (`--sizes 101,1001` or `--sizes 101 1001`).
        #[arg(long, num_args = 1.., value_delimiter = ',', default_values_t = [101usize, 1001, 10001])]
        sizes: Vec<usize>,
        /// Repetitions per measurement (the median is reported).
        #[arg(long, default_value_t = 20)]
        repeats: usize,
        /// Print the medians as one JSON object instead of the tables.
        #[arg(long)]
        json: bool,
    },
}

/// Most RK4 steps one simulation of `ctopp verify` may take (about a minute of work).
const MAX_SIMULATION_STEPS: f64 = 5e6;
/// Largest `--omega × --step`: RK4 resolves the controller's error dynamics well below its
/// stability limit of about 2.8.
const MAX_OMEGA_STEP: f64 = 0.5;
/// Most repetitions `ctopp bench` takes per measurement.
const MAX_BENCH_REPEATS: usize = 1000;

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        // The reader went away (`ctopp demo | head -1`): the files are written, stop quietly.
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "error: {}", render_error(&e));
            ExitCode::FAILURE
        }
    }
}

/// True when the error comes from writing to a closed pipe.
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// The error chain, outermost context first, as one paragraph, with long numbers shortened.
fn render_error(e: &anyhow::Error) -> String {
    let text = e
        .chain()
        .map(|c| c.to_string())
        .collect::<Vec<_>>()
        .join(": ");
    shorten_numbers(&text)
}

/// Rewrites every number written with more than 12 digits (`1e300` printed in full,
/// `0.000000000000001`) in scientific notation.
fn shorten_numbers(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find(|c: char| c.is_ascii_digit()) {
        let (before, from) = rest.split_at(start);
        let len = from
            .find(|c: char| !(c.is_ascii_digit() || c == '.'))
            .unwrap_or(from.len());
        let (number, after) = from.split_at(len);
        let digits = number.chars().filter(char::is_ascii_digit).count();
        let glued = before.ends_with(|c: char| c.is_alphanumeric() || c == '_');
        out.push_str(before);
        match number.parse::<f64>() {
            Ok(v) if digits > 12 && !glued => out.push_str(&format!("{v:e}")),
            _ => out.push_str(number),
        }
        rest = after;
    }
    out.push_str(rest);
    out
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Demo { output } => {
            let loaded = problem_file::parse(problem_file::EXAMPLE, Path::new("."))?;
            let what = "the demo (seed SCARA, ellipse)";
            solve_and_write(loaded, &output.out, output.flags(None), what)
        }
        Command::Solve { problem, output } => {
            let loaded = problem_file::load(&problem)?;
            let what = problem.display().to_string();
            solve_and_write(loaded, &output.out, output.flags(None), &what)
        }
        Command::Verify {
            problem,
            output,
            step,
            omega,
        } => {
            check_simulation_flags(step, omega)?;
            let (loaded, what) = match &problem {
                Some(p) => (problem_file::load(p)?, p.display().to_string()),
                None => (
                    problem_file::parse(problem_file::EXAMPLE, Path::new("."))?,
                    "the demo (seed SCARA, ellipse)".to_string(),
                ),
            };
            let flags = output.flags(Some((step, omega)));
            solve_and_write(loaded, &output.out, flags, &what)
        }
        Command::Example {
            urdf,
            base_link,
            tip_link,
        } => {
            let text = match &urdf {
                Some(file) => ctopp_cli::example::urdf_example(
                    file,
                    base_link.as_deref(),
                    tip_link.as_deref(),
                )?,
                None => problem_file::EXAMPLE.to_string(),
            };
            let mut stdout = std::io::stdout().lock();
            stdout
                .write_all(text.as_bytes())
                .and_then(|()| stdout.flush())
                .context("cannot write to standard output")
        }
        Command::Bench {
            sizes,
            repeats,
            json,
        } => {
            check_bench(&sizes, repeats)?;
            bench::print(&sizes, repeats, json)
        }
    }
}

/// `--step` and `--omega` of `ctopp verify`: positive, and `ω·h` small enough for RK4 to
/// follow the controller (a larger product makes the simulation blow up, not the robot).
fn check_simulation_flags(step: f64, omega: f64) -> Result<()> {
    if !(step.is_finite() && step > 0.0 && omega.is_finite() && omega > 0.0) {
        bail!("--step and --omega must be positive numbers (got {step}, {omega})");
    }
    if omega * step > MAX_OMEGA_STEP {
        bail!(
            "--omega {omega} with --step {step} gives ω·h = {:.3e}, above the {MAX_OMEGA_STEP} at which RK4 still resolves the controller's error dynamics (its stability limit is about 2.8): lower --omega to at most {:.3e}, or --step to at most {:.3e}",
            omega * step,
            MAX_OMEGA_STEP / step,
            MAX_OMEGA_STEP / omega
        );
    }
    Ok(())
}

/// `ctopp bench`: a bounded number of repeats, and grid sizes whose SOCP fits the memory budget.
fn check_bench(sizes: &[usize], repeats: usize) -> Result<()> {
    if repeats > MAX_BENCH_REPEATS {
        bail!("--repeats {repeats} is more than the {MAX_BENCH_REPEATS} ctopp bench takes; the median of 20 is steady");
    }
    for &points in sizes {
        let problem = ctopp::demo_problem(points)?;
        let settings = SolverSettings {
            solver: ctopp::SolverChoice::Socp,
            ..SolverSettings::default()
        };
        let mut weighted = problem.clone();
        weighted.objective.energy = 0.1;
        ctopp::solver::budget::check_problem_size(&weighted, &settings)
            .with_context(|| format!("--sizes {points} (bench runs the SOCP at every size)"))?;
    }
    Ok(())
}

/// The number of RK4 steps a simulation of `solution` takes at `step`, refused above
/// [`MAX_SIMULATION_STEPS`].
fn check_simulation_steps(solution: &ctopp::Solution, step: f64) -> Result<()> {
    let times = solution.profile().interval_times()?;
    let steps: f64 = times.iter().map(|dt| (dt / step).ceil().max(1.0)).sum();
    let records = times.iter().sum::<f64>() / 1e-3;
    if steps > MAX_SIMULATION_STEPS || records > MAX_SIMULATION_STEPS {
        let duration: f64 = times.iter().sum();
        bail!(
            "simulating the {duration:.3e} s trajectory with --step {step} takes {steps:.3e} RK4 steps (and {records:.3e} records), more than the {MAX_SIMULATION_STEPS:e} ctopp verify allows: use --step ≥ {:.3e}{}",
            duration / (MAX_SIMULATION_STEPS - times.len() as f64).max(1.0),
            if records > MAX_SIMULATION_STEPS { ", and a shorter trajectory" } else { "" }
        );
    }
    Ok(())
}

/// Command-line switches that override the problem file.
struct Flags {
    no_plots: bool,
    no_report: bool,
    plain: bool,
    /// Simulate after solving: RK4 step and controller frequency.
    verify: Option<(f64, f64)>,
}

fn solve_and_write(loaded: LoadedProblem, out: &Path, flags: Flags, what: &str) -> Result<()> {
    let LoadedProblem { problem, options } = loaded;
    output::folder::check_writable(out)?;
    output::folder::check_inputs_safe(out, &options.inputs)?;
    let cancel = ctopp::Cancel::new();
    output::folder::install_signal_cleanup(&cancel)?;
    let run_options = ctopp::SolveOptions {
        solver: SolverSettings {
            solver: options.solver,
            ..SolverSettings::default()
        },
        guarantee: options.guarantee.clone().filter(|_| !flags.plain),
        rate_hz: options.rate_hz,
        cancel,
    };
    let ctopp::pipeline::Run {
        solution,
        trajectory,
    } = ctopp::pipeline::run(&problem, &run_options)
        .map_err(anyhow::Error::from)
        .map_err(|e| problem_file::locate_library_error(e, &options.source))?;
    output::csv_files::check_output_size(&problem, &trajectory, options.rate_hz)
        .map_err(|e| problem_file::locate_library_error(e, &options.source))?;
    let mut summary = output::summary::Summary::new(
        &problem,
        &solution,
        &trajectory,
        options.rate_hz,
        &options.limit_sources,
    );
    summary.guarantee = solution
        .guarantee()
        .map(output::summary::GuaranteeSummary::from);
    summary.solver_reason = output::summary::solver_reason(options.solver, &problem, &solution);
    let simulations = match flags.verify {
        Some((step, omega)) => {
            check_simulation_steps(&solution, step)?;
            simulate_both(&problem, &solution, step, omega)?
        }
        None => Vec::new(),
    };
    summary.simulation = simulations
        .iter()
        .map(output::summary::SimulationSummary::from)
        .collect();
    summary.warnings = options.warnings.clone();
    for w in &summary.warnings {
        let _ = writeln!(std::io::stderr(), "ctopp: warning: {w}");
    }
    let written = output::write_all_with(
        out,
        &output::Outputs {
            problem: &problem,
            solution: &solution,
            trajectory: &trajectory,
            summary: &summary,
            plots: options.plots && !flags.no_plots,
            simulations: &simulations,
            inputs: &options.inputs,
        },
        !flags.no_report,
    )?;
    if !written.removed.is_empty() {
        let _ = writeln!(
            std::io::stderr(),
            "ctopp: removed {} of an earlier run from {}/ (this run did not write them)",
            written.removed.join(" "),
            out.display()
        );
    }
    let mut stdout = std::io::stdout().lock();
    print_summary(&mut stdout, what, &summary, &trajectory, &options, out, &written.names)
        .and_then(|()| stdout.flush())
        .with_context(|| {
            format!(
                "the results are complete in {}/, but the summary could not be printed to standard output",
                out.display()
            )
        })
}

fn simulate_both(
    problem: &ctopp::Problem,
    solution: &ctopp::Solution,
    step: f64,
    omega: f64,
) -> Result<Vec<SimulationReport>> {
    [Controller::OpenLoop, Controller::computed_torque(omega)]
        .into_iter()
        .map(|controller| {
            let settings = SimulationSettings {
                step,
                record_every: 1e-3,
                controller,
            };
            Ok(simulate(problem, solution.profile(), &settings)?)
        })
        .collect()
}

fn print_summary(
    w: &mut dyn Write,
    what: &str,
    s: &output::summary::Summary,
    tr: &Trajectory,
    options: &RunOptions,
    out: &Path,
    files: &[String],
) -> std::io::Result<()> {
    print_solve(w, what, s)?;
    print_ratios(w, s, tr, options)?;
    print_scp(w, s)?;
    print_third_order(w, s)?;
    print_guarantee(w, s)?;
    print_simulations(w, s)?;
    writeln!(w, "  wrote         {}/ {}", out.display(), files.join(" "))?;
    Ok(())
}

/// The duration, status and solver lines, with every solver that was left.
fn print_solve(w: &mut dyn Write, what: &str, s: &output::summary::Summary) -> std::io::Result<()> {
    writeln!(w, "ctopp: {what}")?;
    writeln!(
        w,
        "  duration      {:.6} s   (objective {:.6})",
        s.duration, s.objective
    )?;
    let gap = s
        .certificate
        .map(|c| format!(", duality gap {:.1e}", c.relative_gap))
        .unwrap_or_default();
    let meaning = match s.status.as_str() {
        "optimal" => "a certified optimum",
        _ => "feasible, within the certified gap of the optimum",
    };
    writeln!(
        w,
        "  status        {} ({meaning}; {} solver, {} iterations{gap})",
        s.status, s.solver, s.iterations
    )?;
    for left in s.solves.iter().filter(|a| !a.kept) {
        writeln!(
            w,
            "  fallback      round {}: the {} solver was left: {}",
            left.round, left.solver, left.why
        )?;
    }
    writeln!(
        w,
        "  time          solve {:.2} ms, build {:.2} ms, {} grid points",
        s.solve_time_ms, s.build_time_ms, s.grid_points
    )?;
    writeln!(w, "  solver        {}", s.solver_reason)?;
    if let Some(g) = &s.grid_check {
        writeln!(
            w,
            "  grid rows     hold to {:.0e} of each row's scale (largest excess {:.1e})",
            g.tolerance, g.max_relative_excess
        )?;
    }
    Ok(())
}

/// Each limit's largest ratio per joint over the samples.
fn print_ratios(
    w: &mut dyn Write,
    s: &output::summary::Summary,
    tr: &Trajectory,
    options: &RunOptions,
) -> std::io::Result<()> {
    let ratios = |kind: ctopp::LimitKind, r: &[f64]| {
        if kind.is_tool() {
            return r
                .iter()
                .map(|v| format!("{v:.4}"))
                .collect::<Vec<_>>()
                .join(", ");
        }
        r.iter()
            .zip(&s.joint_names)
            .map(|(v, n)| format!("{n} {v:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    for (i, (kind, values)) in s.max_ratio.iter().enumerate() {
        let sampled = format!(
            "   (sampled at {} Hz, {} samples)",
            options.rate_hz,
            tr.len()
        );
        writeln!(
            w,
            "  {:<13} {}{}",
            output::summary::ratio_label(kind),
            ratios(kind, values),
            if i == 0 { sampled.as_str() } else { "" }
        )?;
    }
    Ok(())
}

/// The sequential convex programming run, for speed-dependent limits.
fn print_scp(w: &mut dyn Write, s: &output::summary::Summary) -> std::io::Result<()> {
    if let Some(scp) = &s.scp {
        let durations: Vec<String> = scp.durations.iter().map(|t| format!("{t:.6}")).collect();
        writeln!(
            w,
            "  scp           {} iterations ({}), duration {} s, final change {:.1e}",
            scp.iterations,
            scp.stop,
            durations.join(" → "),
            scp.final_change
        )?;
    }
    Ok(())
}

/// The third-order solve: its iterates, what the limits cost, and their use on the samples
/// and in the controller's finite differences.
fn print_third_order(w: &mut dyn Write, s: &output::summary::Summary) -> std::io::Result<()> {
    let Some(t) = &s.third_order else {
        return Ok(());
    };
    let cost = (s.duration / t.second_order_duration - 1.0) * 100.0;
    writeln!(
        w,
        "  third order   {} SCP iterates ({} per grid; {}, final change {:.1e}); {:+.1} % on the second-order optimum {:.6} s",
        t.iterations,
        t.iterations_per_round.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(", "),
        t.stop,
        t.final_change,
        cost,
        t.second_order_duration
    )?;
    let names = &s.joint_names;
    let line = |label: &str, values: &[f64]| -> String {
        let parts: Vec<String> = values
            .iter()
            .enumerate()
            .map(|(i, r)| format!("{} {r:.4}", names.get(i).map_or("?", String::as_str)))
            .collect();
        format!("  {label:<13} {}", parts.join(", "))
    };
    if !t.jerk_ratio.is_empty() {
        writeln!(w, "{}", line("max |q⃛|/limit", &t.jerk_ratio))?;
    }
    if !t.torque_rate_ratio.is_empty() {
        writeln!(w, "{}", line("max |τ̇|/limit", &t.torque_rate_ratio))?;
    }
    let d = &t.differences;
    let given = [
        ("velocity", s.limits.velocity_max.is_some(), &d.velocity),
        (
            "acceleration",
            s.limits.acceleration_max.is_some(),
            &d.acceleration,
        ),
        ("jerk", s.limits.jerk.is_some(), &d.jerk),
    ];
    let uses: Vec<String> = given
        .iter()
        .filter(|(_, set, _)| *set)
        .map(|(name, _, v)| {
            format!(
                "{:.4} of the {name}",
                v.iter().fold(0.0f64, |m, x| m.max(*x))
            )
        })
        .collect();
    if !uses.is_empty() {
        writeln!(
            w,
            "  differences   a {:.0} Hz controller's finite differences of q use at most {} limits",
            s.rate_hz,
            uses.join(", ")
        )?;
    }
    Ok(())
}

/// What the guaranteed mode did, or that the solution is the plain grid one.
fn print_guarantee(w: &mut dyn Write, s: &output::summary::Summary) -> std::io::Result<()> {
    match &s.guarantee {
        Some(g) => {
            let how = if g.tightened {
                "rows tightened after the refinement budget ran out"
            } else {
                "by refinement, no row tightened"
            };
            writeln!(
                w,
                "  limits        hold on the samples and both sides of every grid point within {} % ({how})",
                g.tolerance * 100.0
            )?;
            writeln!(
                w,
                "  refinement    grid {} → {} points, {} re-solve{}, {} end-point rows; last round changed the duration by {:+.1e}; {:.1} ms in all vs {:.1} ms for the first solve",
                g.initial_grid_points,
                g.grid_points,
                g.rounds,
                if g.rounds == 1 { "" } else { "s" },
                g.end_point_rows,
                g.last_round_duration_change,
                g.total_time_ms,
                g.first_solve_time_ms
            )?;
            if let Some(worst) = &g.worst {
                writeln!(
                    w,
                    "  largest       {} {} at {:.4} of its limit (s = {:.4})",
                    worst.name, worst.limit, worst.ratio, worst.s
                )?;
            }
        }
        None => writeln!(w, "  limits        plain grid solution (`--plain` or `[guarantee] enabled = false`): limits hold at the grid, not necessarily between")?,
    }
    Ok(())
}

/// The open- and closed-loop simulations of `verify`.
fn print_simulations(w: &mut dyn Write, s: &output::summary::Summary) -> std::io::Result<()> {
    for sim in &s.simulation {
        let tool = sim
            .max_tool_error
            .map(|e| format!(", tool {e:.2e} m"))
            .unwrap_or_default();
        writeln!(
        w,
            "  simulation    {:<15} max deviation {:.2e} rad/m{tool}; at the end {:.2e} (position), {:.2e} (velocity)",
            sim.controller, sim.max_joint_error, sim.end_position_error, sim.end_velocity_error
        )?;
    }
    Ok(())
}
