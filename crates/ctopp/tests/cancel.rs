//! Cancelling a solve (issue 21): a token set before the solve, or from another thread while a
//! large problem is being solved, makes the pipeline return `Error::Cancelled` (the solve
//! stops at its next check instead of running on in the background).

use std::thread;
use std::time::Duration;

use ctopp::{demo_problem, solve, Cancel, Error, SolveOptions, SolverChoice, SolverSettings};

#[test]
fn a_token_set_before_the_solve_cancels_it() {
    let problem = demo_problem(1001).unwrap();
    let options = SolveOptions::default();
    options.cancel.cancel();
    assert!(matches!(solve(&problem, &options), Err(Error::Cancelled)));
    // a fresh token solves the same problem
    let fresh = SolveOptions {
        cancel: Cancel::new(),
        ..options
    };
    assert!(solve(&problem, &fresh).is_ok());
}

/// A 100 001-point problem, the token set from another thread once the solve is under way
/// (about 0.2 s of building then 0.1 s of reachability with `auto`, 2.4 s of interior point
/// with `socp`): with each solver the solve returns `Cancelled`.
#[test]
fn a_token_set_while_solving_a_large_problem_cancels_it() {
    for (solver, after_ms) in [(SolverChoice::Auto, 20), (SolverChoice::Socp, 400)] {
        let problem = demo_problem(100_001).unwrap();
        let options = SolveOptions::guaranteed(SolverSettings {
            solver,
            ..SolverSettings::default()
        });
        let token = options.cancel.clone();
        let setter = thread::spawn(move || {
            thread::sleep(Duration::from_millis(after_ms));
            token.cancel();
        });
        let outcome = solve(&problem, &options);
        setter.join().unwrap();
        assert!(
            matches!(outcome, Err(Error::Cancelled)),
            "{solver:?}: {:?}",
            outcome.map(|s| s.terms().duration)
        );
    }
}
