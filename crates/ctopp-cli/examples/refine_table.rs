//! The default (refine-first) mode against the plain solve on problem files: duration, the
//! sampled ratios at 1 and 4 kHz, grid sizes and time, medians over repeated runs.
//! `cargo run --release -p ctopp-cli --example refine_table -- FILE.toml... [--tstar T...]`
use std::time::{Duration, Instant};

use anyhow::Result;
use ctopp::refine::{solve_refined, RefineSettings};
use ctopp::{LimitRatios, SolverSettings};

fn max_ratio(r: &LimitRatios) -> f64 {
    let mut all = r.torque.clone();
    all.extend(r.velocity.iter().flatten());
    all.extend(r.acceleration.iter().flatten());
    all.into_iter().fold(0.0, f64::max)
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let split = args
        .iter()
        .position(|a| a == "--tstar")
        .unwrap_or(args.len());
    let files = &args[..split];
    let tstar: Vec<f64> = args[split..]
        .iter()
        .skip(1)
        .map(|v| v.parse())
        .collect::<Result<_, _>>()?;
    let repeats: usize = std::env::var("REPEATS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(11);
    println!("| problem | points | plain T | guaranteed T | vs T* | sampled max ratio 1 kHz / 4 kHz | rounds, grid | time vs plain |");
    println!("|---|---|---|---|---|---|---|---|");
    for (f, file) in files.iter().enumerate() {
        let loaded = ctopp_cli::problem_file::load(std::path::Path::new(file))?;
        let problem = loaded.problem;
        let solver = SolverSettings {
            solver: loaded.options.solver,
            ..SolverSettings::default()
        };
        let settings = RefineSettings::default();
        let (mut plain_t, mut refined_t) = (Vec::new(), Vec::new());
        let mut last = None;
        let mut plain_duration = 0.0;
        for _ in 0..repeats {
            let t = Instant::now();
            let plain = ctopp::solve(&problem, &solver)?;
            let _tr = plain.trajectory(&problem, 1000.0)?;
            plain_t.push(t.elapsed());
            plain_duration = plain.terms.duration;
            let t = Instant::now();
            let out = solve_refined(&problem, &solver, &settings, 1000.0)?;
            refined_t.push(t.elapsed());
            last = Some(out);
        }
        let Some((sol, tr, report)) = last else {
            continue;
        };
        let r1 = max_ratio(&tr.limit_ratios(&problem.limits));
        let r4 = max_ratio(
            &sol.trajectory(&problem, 4000.0)?
                .limit_ratios(&problem.limits),
        );
        let t = sol.terms.duration;
        let vs = tstar
            .get(f)
            .map(|ts| format!("{:+.4} %", (t / ts - 1.0) * 100.0))
            .unwrap_or_default();
        let (p, g) = (median(plain_t), median(refined_t));
        println!(
            "| {file} | {} | {plain_duration:.6} | {t:.6} | {vs} | {r1:.5} / {r4:.5} | {}, {} → {} (+{} end rows){} | {:.2} ms vs {:.2} ms = {:.2}× |",
            problem.grid.points().len(),
            report.rounds,
            report.initial_points,
            report.final_points,
            report.end_point_rows,
            if report.satisfied { "" } else { " NOT SATISFIED" },
            g.as_secs_f64() * 1e3,
            p.as_secs_f64() * 1e3,
            g.as_secs_f64() / p.as_secs_f64()
        );
        if let Some(w) = report.worst {
            eprintln!("  worst {:?}, last change {:.2e}", w, report.last_change);
        }
    }
    Ok(())
}
