//! A start speed the limits refuse (issue 21): the suggested bound is the one of the mode that
//! was run. The default mode's exact end-point rows near `s = 0` lower the plain grid's bound
//! (the demo from `ṡ₀ = 50`: 1.174697 on the plain grid, 1.133971 with the rows), so the
//! printed value is solved from before it is suggested, and solving from it succeeds.

use ctopp::{demo_problem, solve, Error, SolveOptions, SolverSettings};

/// The bound in an error's text (`ṡ₀ ≤ x`), as a user would copy it.
fn printed_bound(e: &Error) -> f64 {
    let text = e.to_string();
    let tail = text
        .split("ṡ₀ ≤ ")
        .nth(1)
        .unwrap_or_else(|| panic!("{text}"));
    let number: String = tail
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == '.')
        .collect();
    number.parse().unwrap_or_else(|_| panic!("{text}"))
}

fn check(options: &SolveOptions) -> f64 {
    let mut problem = demo_problem(1001).unwrap();
    problem.boundary.start_speed = 50.0;
    let e = solve(&problem, options).unwrap_err();
    let Error::Infeasible(at) = &e else {
        panic!("{e}")
    };
    let bound = at.start_speed.as_ref().unwrap();
    assert!(bound.too_high && bound.verified, "{e}");
    let suggested = printed_bound(&e);
    assert_eq!(suggested, bound.bound);
    problem.boundary.start_speed = suggested;
    let solution = solve(&problem, options).unwrap_or_else(|e| panic!("from {suggested}: {e}"));
    assert!(solution.terms().duration > 0.0);
    // the bound is tight: 1e-5 above it fails
    problem.boundary.start_speed = suggested + 1e-5;
    assert!(matches!(
        solve(&problem, options),
        Err(Error::Infeasible(_))
    ));
    suggested
}

#[test]
fn the_default_modes_suggested_start_speed_solves() {
    let suggested = check(&SolveOptions::default());
    assert!((suggested - 1.133971).abs() < 2e-6, "{suggested}");
}

#[test]
fn the_plain_grids_suggested_start_speed_solves() {
    let suggested = check(&SolveOptions::plain(SolverSettings::default()));
    assert!((suggested - 1.174697).abs() < 2e-6, "{suggested}");
}
