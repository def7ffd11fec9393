//! Typed errors: a solver's stop is a [`Termination`], not a string; a missing file is an I/O
//! error with its path and source; an unsupported objective names the solver.

use ctopp::error::Termination;
use ctopp::{demo_problem, solve, Error, SolveOptions, SolverChoice, SolverSettings};
use ctopp::{UrdfOptions, UrdfRobot};

#[test]
fn an_iteration_limit_is_a_typed_status() {
    let problem = demo_problem(201).unwrap();
    let settings = SolverSettings {
        solver: SolverChoice::Socp,
        max_iterations: 2,
        ..SolverSettings::default()
    };
    let err = solve(&problem, &SolveOptions::plain(settings)).unwrap_err();
    match err {
        Error::SolverFailed {
            solver,
            status,
            iterations,
            likely_cause,
        } => {
            // every fallback of the interior point ran with the same cap; Clarabel was last
            assert_eq!(solver, ctopp::error::SolverKind::Clarabel);
            assert!(
                likely_cause.is_some(),
                "the pipeline says what likely caused it"
            );
            assert_eq!(status, Termination::MaxIterations);
            assert_eq!(iterations, 2);
        }
        other => panic!("expected a solver failure, got {other}"),
    }
}

#[test]
fn a_missing_urdf_is_an_io_error_with_its_path() {
    let path = std::env::temp_dir().join("ctopp-no-such-robot.urdf");
    let err = UrdfRobot::from_file(&path, &UrdfOptions::default()).unwrap_err();
    let Error::Io { path: p, reason } = &err else {
        panic!("expected an I/O error, got {err}")
    };
    assert_eq!(p, &path);
    assert_eq!(reason.kind(), std::io::ErrorKind::NotFound);
    assert!(err.to_string().contains("ctopp-no-such-robot.urdf"));
    // the OS error is in the message once, not also as a source an error chain would repeat
    assert!(std::error::Error::source(&err).is_none());
}

#[test]
fn reachability_with_an_energy_weight_is_unsupported() {
    let mut problem = demo_problem(101).unwrap();
    problem.objective.energy = 0.1;
    let settings = SolverSettings {
        solver: SolverChoice::Reachability,
        ..SolverSettings::default()
    };
    let err = solve(&problem, &SolveOptions::guaranteed(settings)).unwrap_err();
    assert!(
        matches!(
            err,
            Error::Unsupported {
                solver: ctopp::error::SolverKind::Reachability,
                ..
            }
        ),
        "{err}"
    );
}
