//! A UR5 cubic Hermite path (issue 21): `q''` jumps at its knots, and joints 3 and 6 share a
//! turning point to within a rounding. It used to fail "the solver's answer does not hold up"
//! on a sliver interval: the two turning points became grid points 1.1e-16 apart, and at the
//! knots the checks read `q''` from above on the interval ending there, so the refinement kept
//! halving towards them. Now it solves near the plain optimum of a fine grid, with the limits
//! held at 20 kHz.

use std::path::Path;

use ctopp::model::grid::Grid;
use ctopp::model::problem::Problem;
use ctopp::pipeline::{run, SolveOptions};
use ctopp::SolverSettings;

const CASE: &str = r#"
[robot]
urdf = "urdf/ur5.urdf"
base_link = "base_link"
tip_link = "tool0"
gravity = [0.0, 0.0, -9.81]

[path]
kind = "waypoints"
waypoints = [[0,-1.2,1.4,-1.8,-1.57,0],[0.5,-1.0,1.2,-1.6,-1.4,0.3],[0.9,-1.3,1.5,-1.7,-1.2,0.6],[0.4,-1.1,1.3,-1.5,-1.3,0.2]]
knots = [0, 1, 3, 4]
velocities = [[0,0,0,0,0,0],[0.2,0.2,0.2,0.2,0.2,0.2],[-0.1,-0.1,-0.1,-0.1,-0.1,-0.1],[0,0,0,0,0,0]]

[grid]
points = 1001
"#;

fn problem() -> Problem {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    ctopp_cli::problem_file::parse(CASE, &examples)
        .unwrap()
        .problem
}

/// Turning points a rounding apart share one grid point: no sliver interval is left.
#[test]
fn coincident_turning_points_get_one_grid_point() {
    let p = problem().with_features_on_grid(100_001).unwrap();
    let narrowest = p
        .grid
        .points()
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    assert!(narrowest > 1e-5, "an interval {narrowest:e} wide");
}

/// The default mode solves within 5e-4 of the plain optimum on a 16× finer grid (the knots on
/// it), and the exact dynamics keep every limit within the tolerance at 20 kHz.
#[test]
fn the_ur5_hermite_path_solves_near_the_fine_optimum() {
    let p = problem();
    let solved = run(&p, &SolveOptions::default()).unwrap();
    let t = solved.solution.terms().duration;
    let tolerance = solved.solution.guarantee().unwrap().tolerance;
    let dense = solved.solution.trajectory(20_000.0).unwrap();
    let ratio = solved.solution.limit_ratios(&dense).max();
    assert!(ratio <= 1.0 + tolerance, "ratio {ratio} at 20 kHz");

    let fine = 16_001;
    let mut points: Vec<f64> = (0..fine).map(|k| k as f64 / (fine - 1) as f64).collect();
    for x in [0.25, 0.75] {
        points[(x * (fine - 1) as f64).round() as usize] = x;
    }
    let fine = Problem {
        grid: Grid::from_points(points).unwrap(),
        ..p
    };
    let optimum = run(&fine, &SolveOptions::plain(SolverSettings::default()))
        .unwrap()
        .solution
        .terms()
        .duration;
    assert!(
        t <= optimum * (1.0 + 5e-4) && t >= optimum * (1.0 - 1e-3),
        "default {t} vs plain {optimum} on the fine grid"
    );
}
