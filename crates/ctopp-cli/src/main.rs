//! `ctopp`: time-optimal trajectories along a path, from the command line.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::Result;
use clap::{Parser, Subcommand};
use ctopp::simulate::{simulate, Controller, SimulationReport, SimulationSettings};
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
    /// The plain grid solution: skip the refinement that makes the sampled trajectory keep the limits.
    #[arg(long)]
    plain: bool,
}

impl OutputArgs {
    fn flags(&self, verify: Option<(f64, f64)>) -> Flags {
        Flags {
            no_plots: self.no_plots,
            plain: self.plain,
            verify,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Solve the built-in example: the seed SCARA following its ellipse (SPEC §3).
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
    /// Print a commented problem file equal to the demo.
    Example,
    /// Time path evaluation, problem build and the solvers on the demo problem.
    Bench {
        /// Grid sizes N+1 to time.
        #[arg(long, value_delimiter = ',', default_values_t = [101usize, 1001, 10001])]
        sizes: Vec<usize>,
        /// Repetitions per measurement (the median is reported).
        #[arg(long, default_value_t = 20)]
        repeats: usize,
    },
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", render_error(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error chain, outermost context first, as one paragraph.
fn render_error(e: &anyhow::Error) -> String {
    e.chain()
        .map(|c| c.to_string())
        .collect::<Vec<_>>()
        .join(": ")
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
            let (loaded, what) = match &problem {
                Some(p) => (problem_file::load(p)?, p.display().to_string()),
                None => (
                    problem_file::parse(problem_file::EXAMPLE, Path::new("."))?,
                    "the demo (seed SCARA, ellipse)".to_string(),
                ),
            };
            if !(step.is_finite() && step > 0.0 && omega.is_finite() && omega > 0.0) {
                anyhow::bail!("--step and --omega must be positive numbers (got {step}, {omega})");
            }
            let flags = output.flags(Some((step, omega)));
            solve_and_write(loaded, &output.out, flags, &what)
        }
        Command::Example => {
            print!("{}", problem_file::EXAMPLE);
            Ok(())
        }
        Command::Bench { sizes, repeats } => bench::run(&sizes, repeats),
    }
}

/// Command-line switches that override the problem file.
struct Flags {
    no_plots: bool,
    plain: bool,
    /// Simulate after solving: RK4 step and controller frequency.
    verify: Option<(f64, f64)>,
}

fn solve_and_write(loaded: LoadedProblem, out: &Path, flags: Flags, what: &str) -> Result<()> {
    let LoadedProblem { problem, options } = loaded;
    output::check_writable(out)?;
    let settings = SolverSettings {
        solver: options.solver,
        ..SolverSettings::default()
    };
    let guarantee = options.guarantee.clone().filter(|_| !flags.plain);
    let discrete = Arc::new(problem.discretize()?);
    let solver = settings.solver();
    let (solution, trajectory) = match guarantee {
        Some(g) => {
            let g = ctopp::LimitGuarantee {
                rate_hz: options.rate_hz,
                ..g
            };
            ctopp::solve_within_limits(discrete, solver.as_ref(), &g)?
        }
        None => {
            let s = ctopp::Solution::solve(discrete, solver.as_ref(), None)?;
            let t = s.trajectory(options.rate_hz)?;
            (s, t)
        }
    };
    let mut summary = output::Summary::new(
        &problem,
        &solution,
        &trajectory,
        options.rate_hz,
        &options.limit_sources,
    );
    summary.guarantee = solution.guarantee().map(output::GuaranteeSummary::from);
    summary.solver_reason = output::solver_reason(options.solver, &problem, &solution);
    let simulations = match flags.verify {
        Some((step, omega)) => simulate_both(&problem, &solution, step, omega)?,
        None => Vec::new(),
    };
    summary.simulation = simulations
        .iter()
        .map(output::SimulationSummary::from)
        .collect();
    summary.warnings = options.warnings.clone();
    for w in &summary.warnings {
        eprintln!("ctopp: warning: {w}");
    }
    let files = output::write_all(
        out,
        &output::Outputs {
            problem: &problem,
            solution: &solution,
            trajectory: &trajectory,
            summary: &summary,
            plots: options.plots && !flags.no_plots,
            simulations: &simulations,
        },
    )?;
    print_summary(what, &summary, &trajectory, &options, out, &files);
    Ok(())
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
    what: &str,
    s: &output::Summary,
    tr: &Trajectory,
    options: &RunOptions,
    out: &Path,
    files: &[String],
) {
    println!("ctopp: {what}");
    println!(
        "  duration      {:.6} s   (objective {:.6})",
        s.duration, s.objective
    );
    let gap = s
        .certificate
        .map(|c| format!(", duality gap {:.1e}", c.relative_gap))
        .unwrap_or_default();
    println!(
        "  status        {} ({} solver, {} iterations{gap})",
        s.status, s.solver, s.iterations
    );
    println!(
        "  time          solve {:.2} ms, build {:.2} ms, {} grid points",
        s.solve_time_ms, s.build_time_ms, s.grid_points
    );
    println!("  solver        {}", s.solver_reason);
    let ratios = |kind: ctopp::LimitKind, r: &[f64]| {
        if output::is_tool_kind(kind) {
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
        println!(
            "  {:<13} {}{}",
            output::ratio_label(kind),
            ratios(kind, values),
            if i == 0 { sampled.as_str() } else { "" }
        );
    }
    match &s.guarantee {
        Some(g) => {
            let how = if g.tightened {
                "rows tightened after the refinement budget ran out"
            } else {
                "by refinement, no row tightened"
            };
            println!(
                "  limits        hold on the samples and both sides of every grid point within {} % ({how})",
                g.tolerance * 100.0
            );
            println!(
                "  refinement    grid {} → {} points, {} re-solves, {} end-point rows; last round changed the duration by {:+.1e}; {:.1} ms in all vs {:.1} ms for the first solve",
                g.initial_grid_points,
                g.grid_points,
                g.rounds,
                g.end_point_rows,
                g.last_round_duration_change,
                g.total_time_ms,
                g.first_solve_time_ms
            );
            if let Some(w) = &g.worst {
                println!(
                    "  largest       {} {} at {:.4} of its limit (s = {:.4})",
                    w.name, w.limit, w.ratio, w.s
                );
            }
        }
        None => println!("  limits        plain grid solution (--plain): limits hold at the grid, not necessarily between"),
    }
    for sim in &s.simulation {
        let tool = sim
            .max_tool_error
            .map(|e| format!(", tool {e:.2e} m"))
            .unwrap_or_default();
        println!(
            "  simulation    {:<15} max deviation {:.2e} rad/m{tool}; at the end {:.2e} (position), {:.2e} (velocity)",
            sim.controller, sim.max_joint_error, sim.end_position_error, sim.end_velocity_error
        );
    }
    println!("  wrote         {}/ {}", out.display(), files.join(" "));
}
