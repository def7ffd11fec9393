//! Solves the seed SCARA ellipse of SPEC §3 and prints the duration and solver status.
fn main() -> Result<(), ctopp::Error> {
    let problem = ctopp::demo_problem(
        std::env::var("N")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(1001),
    )?;
    let solution = ctopp::solve(
        &problem,
        &ctopp::SolverSettings {
            verbose: std::env::var("VERBOSE").is_ok(),
            ..Default::default()
        },
    )?;
    let trajectory = solution.trajectory(&problem, 1000.0)?;
    let ratios = trajectory.limit_ratios(&problem.limits);
    println!(
        "duration {:.6} s, status {}, {} iterations, build {:?}, solve {:?}",
        solution.terms.duration,
        solution.report.status,
        solution.report.iterations,
        solution.build_time,
        solution.report.solve_time
    );
    println!("certificate {:?}", solution.report.certificate);
    println!(
        "max torque ratio per joint (sampled at 1 kHz): {:?}",
        ratios.torque
    );
    Ok(())
}
