//! `ctopp bench`: medians of path evaluation, problem build and solve on the demo problem.

use std::time::{Duration, Instant};

use anyhow::Result;
use ctopp::{Constraints, PathSamples, SolverSettings};

fn median(mut times: Vec<Duration>) -> Duration {
    times.sort();
    times[times.len() / 2]
}

fn time<T>(repeats: usize, mut f: impl FnMut() -> Result<T>) -> Result<Duration> {
    let mut times = Vec::with_capacity(repeats);
    for _ in 0..repeats.max(1) {
        let started = Instant::now();
        f()?;
        times.push(started.elapsed());
    }
    Ok(median(times))
}

/// Prints one row per grid size: path evaluation, constraint build and SOCP solve (ms).
pub fn run(sizes: &[usize], repeats: usize) -> Result<()> {
    println!("demo problem (seed SCARA ellipse), medians over {repeats} runs, in ms");
    println!(
        "{:>8} {:>12} {:>12} {:>12}",
        "N+1", "path eval", "build", "socp solve"
    );
    for &n in sizes {
        let problem = ctopp::demo_problem(n)?;
        let eval = || {
            PathSamples::evaluate(problem.robot.as_ref(), problem.path.as_ref(), &problem.grid)
                .map_err(anyhow::Error::from)
        };
        let samples = eval()?;
        let t_eval = time(repeats, eval)?;
        let t_build = time(repeats, || {
            Constraints::build(&samples, &problem.limits, &problem.boundary).map_err(Into::into)
        })?;
        let t_solve = time(repeats.min(5), || {
            ctopp::solve(&problem, &SolverSettings::default())
                .map(|s| s.report.solve_time)
                .map_err(Into::into)
        })?;
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        println!(
            "{n:>8} {:>12.3} {:>12.3} {:>12.3}",
            ms(t_eval),
            ms(t_build),
            ms(t_solve)
        );
    }
    Ok(())
}
