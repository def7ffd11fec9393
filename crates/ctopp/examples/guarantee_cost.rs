//! Time cost of the guaranteed-limits mode on the demo: medians of the plain solve plus one
//! sampling at 1 kHz, against `solve_within_limits`, in one run.
//! `cargo run --release -p ctopp --example guarantee_cost`
use std::time::{Duration, Instant};

use ctopp::{demo_problem, solve, solve_within_limits, LimitGuarantee, SolverSettings};

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn main() -> Result<(), ctopp::Error> {
    let problem = demo_problem(1001)?;
    let settings = SolverSettings::default();
    let guarantee = LimitGuarantee::default();
    let (mut plain, mut guaranteed) = (Vec::new(), Vec::new());
    let mut rounds = 0;
    for _ in 0..51 {
        let t = Instant::now();
        let solution = solve(&problem, &settings)?;
        let _trajectory = solution.trajectory(&problem, 1000.0)?;
        plain.push(t.elapsed());
        let t = Instant::now();
        let (_, _, report) = solve_within_limits(&problem, &settings, &guarantee, 1000.0)?;
        guaranteed.push(t.elapsed());
        rounds = report.rounds;
    }
    let (p, g) = (median(plain), median(guaranteed));
    println!(
        "plain solve + 1 kHz sampling {p:?}, guaranteed {g:?} ({rounds} re-solves): ratio {:.2}",
        g.as_secs_f64() / p.as_secs_f64()
    );
    Ok(())
}
