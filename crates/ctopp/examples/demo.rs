//! Solves the seed SCARA ellipse of formulation §3 (guaranteed limits, the default) and prints the
//! duration, the solver status and the sampled limit ratios.
fn main() -> Result<(), ctopp::Error> {
    let problem = ctopp::demo_problem(
        std::env::var("N")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(1001),
    )?;
    let options = ctopp::SolveOptions::guaranteed(ctopp::SolverSettings {
        verbose: std::env::var("VERBOSE").is_ok(),
        ..Default::default()
    });
    let solution = ctopp::solve(&problem, &options)?;
    let trajectory = solution.trajectory(1000.0)?;
    let ratios = solution.limit_ratios(&trajectory);
    let report = solution.report();
    println!(
        "duration {:.6} s, status {}, {} iterations, build {:?}, solve {:?}",
        solution.terms().duration,
        report.status,
        report.iterations,
        solution.build_time(),
        report.solve_time
    );
    println!("certificate {:?}", report.certificate);
    for (kind, values) in ratios.iter() {
        println!("max {kind} ratio per joint (sampled at 1 kHz): {values:?}");
    }
    Ok(())
}
