//! `ctopp bench`: the library's pipeline timing ([`ctopp::bench::run`]) on the demo problem, and
//! the default (guaranteed-limits) solve against the plain one, as a ratio measured in one run.

use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Result;
use ctopp::{demo_problem, DiscreteProblem, LimitGuarantee, Solution, SolverSettings};

/// Prints one row per grid size: path evaluation, build, reachability, SOCP time-only and
/// time + energy medians, peak memory, and the growth exponents; then, per grid size, the
/// whole default solve against the plain solve on the same initial grid.
pub fn run(sizes: &[usize], repeats: usize) -> Result<()> {
    println!("demo problem (seed SCARA ellipse), medians over {repeats} runs");
    ctopp::bench::run(sizes, repeats.max(1), &mut std::io::stdout())?;
    println!();
    println!("default (limits held on the samples, refined grid) vs plain, both with path evaluation, rows, solve and one 1 kHz sampling:");
    println!("     N+1        plain      default   ratio   final grid   re-solves");
    for &points in sizes {
        guaranteed_row(points, repeats.max(1))?;
    }
    Ok(())
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

/// Interleaved runs of the plain and the default solve of the demo at `points`.
fn guaranteed_row(points: usize, repeats: usize) -> Result<()> {
    let problem = Arc::new(demo_problem(points)?);
    let solver = SolverSettings::default().solver();
    let guarantee = LimitGuarantee::default();
    let (mut plain, mut default) = (Vec::new(), Vec::new());
    let mut last = None;
    for _ in 0..repeats {
        let started = Instant::now();
        let discrete = Arc::new(DiscreteProblem::new(problem.clone())?);
        let solution = Solution::solve(discrete, solver.as_ref(), None)?;
        solution.trajectory(guarantee.rate_hz)?;
        plain.push(started.elapsed());
        let started = Instant::now();
        let discrete = Arc::new(DiscreteProblem::new(problem.clone())?);
        let (solution, _) = ctopp::solve_within_limits(discrete, solver.as_ref(), &guarantee)?;
        default.push(started.elapsed());
        last = solution.guarantee().cloned();
    }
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
