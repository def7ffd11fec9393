//! `ctopp`: time-optimal trajectories along a path, from the command line.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Result;
use clap::{Parser, Subcommand};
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

#[derive(Subcommand)]
enum Command {
    /// Solve the built-in example: the seed SCARA following its ellipse (SPEC §3).
    Demo {
        /// Output folder.
        #[arg(long, default_value = "ctopp-out")]
        out: PathBuf,
        /// Skip the plots.
        #[arg(long)]
        no_plots: bool,
    },
    /// Solve a problem file (TOML; `ctopp example` prints one).
    Solve {
        /// The problem file.
        problem: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "ctopp-out")]
        out: PathBuf,
        /// Skip the plots.
        #[arg(long)]
        no_plots: bool,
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
        Command::Demo { out, no_plots } => {
            let loaded = problem_file::parse(problem_file::EXAMPLE, Path::new("."))?;
            solve_and_write(loaded, &out, no_plots, "the demo (seed SCARA, ellipse)")
        }
        Command::Solve {
            problem,
            out,
            no_plots,
        } => {
            let loaded = problem_file::load(&problem)?;
            solve_and_write(loaded, &out, no_plots, &problem.display().to_string())
        }
        Command::Example => {
            print!("{}", problem_file::EXAMPLE);
            Ok(())
        }
        Command::Bench { sizes, repeats } => bench::run(&sizes, repeats),
    }
}

fn solve_and_write(loaded: LoadedProblem, out: &Path, no_plots: bool, what: &str) -> Result<()> {
    let LoadedProblem { problem, options } = loaded;
    output::check_writable(out)?;
    let settings = SolverSettings {
        solver: options.solver,
        ..SolverSettings::default()
    };
    let solution = ctopp::solve(&problem, &settings)?;
    let trajectory = solution.trajectory(&problem, options.rate_hz)?;
    let summary = output::Summary::new(
        &problem,
        &solution,
        &trajectory,
        options.rate_hz,
        &options.limit_sources,
    );
    let files = output::write_all(
        out,
        &output::Outputs {
            problem: &problem,
            solution: &solution,
            trajectory: &trajectory,
            summary: &summary,
            plots: options.plots && !no_plots,
        },
    )?;
    print_summary(what, &summary, &trajectory, &options, out, &files);
    Ok(())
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
    let ratios = |r: &[f64]| {
        r.iter()
            .zip(&s.joint_names)
            .map(|(v, n)| format!("{n} {v:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "  max |τ|/limit {}   (sampled at {} Hz, {} samples)",
        ratios(&s.max_torque_ratio),
        options.rate_hz,
        tr.len()
    );
    if let Some(v) = &s.max_velocity_ratio {
        println!("  max |q̇|/limit {}", ratios(v));
    }
    if let Some(a) = &s.max_acceleration_ratio {
        println!("  max |q̈|/limit {}", ratios(a));
    }
    println!("  wrote         {}/ {}", out.display(), files.join(" "));
}
