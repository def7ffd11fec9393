//! Third derivatives `q'''` of every path kind against one-sided finite differences of the `q''`
//! that `eval` gives (exact to round-off on a cubic's segments, where `q''` is linear), and the
//! default error of a path kind without one.

use ctopp::model::path::{Side, SplineEnds};
use ctopp::{JointPath, JointSplinePath};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// `q''` at `s`.
fn second(path: &dyn JointPath, s: f64) -> Vec<f64> {
    let n = path.dof();
    let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    path.eval(s, &mut q, &mut dq, &mut ddq).unwrap();
    ddq
}

fn third(path: &dyn JointPath, s: f64, side: Side) -> Vec<f64> {
    let mut out = vec![0.0; path.dof()];
    path.third_derivative(s, side, &mut out).unwrap();
    out
}

/// `q'''` on `side` of `s` by a difference of `q''` over `[s − 2h, s − h]` or `[s + h, s + 2h]`
/// (first order, so a point whose `q''` jumps, a Hermite knot, is never in the stencil), and
/// by the central difference when `s` is inside a segment.
fn differenced(path: &dyn JointPath, s: f64, side: Side, h: f64, central: bool) -> Vec<f64> {
    let (a, b) = if central {
        (s - h, s + h)
    } else {
        match side {
            Side::Before => (s - 2.0 * h, s - h),
            Side::After => (s + h, s + 2.0 * h),
        }
    };
    let (qa, qb) = (second(path, a), second(path, b));
    qa.iter().zip(&qb).map(|(x, y)| (y - x) / (b - a)).collect()
}

/// `|a − b| ≤ tol·max(1, |b|)` elementwise, with a located message.
fn assert_close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol * y.abs().max(1.0),
            "{what}: joint {i}: {x} vs {y} (finite differences)"
        );
    }
}

fn random_waypoints(rng: &mut StdRng, k: usize, dof: usize) -> Vec<Vec<f64>> {
    (0..k)
        .map(|_| (0..dof).map(|_| rng.random_range(-2.0..2.0)).collect())
        .collect()
}

#[test]
fn cubic_splines_give_their_piecewise_constant_third_derivative_on_each_side_of_a_knot() {
    let mut rng = StdRng::seed_from_u64(20);
    for trial in 0..20 {
        let k = rng.random_range(2..9);
        let w = random_waypoints(&mut rng, k, 3);
        let ends = [
            SplineEnds::Natural,
            SplineEnds::Clamped,
            SplineEnds::NotAKnot,
        ][trial % 3];
        let path = JointSplinePath::through(&w, None, ends).unwrap();
        let knots = path.knots().to_vec();
        for seg in 0..knots.len() - 1 {
            let (a, b) = (knots[seg], knots[seg + 1]);
            let h = 1e-4 * (b - a);
            let inside = a + rng.random_range(0.1..0.9) * (b - a);
            let expect = differenced(&path, inside, Side::After, h, true);
            for side in [Side::Before, Side::After] {
                let got = third(&path, inside, side);
                assert_close(&got, &expect, 1e-6, &format!("trial {trial} inside {seg}"));
            }
            let after = differenced(&path, a, Side::After, h, false);
            assert_close(&third(&path, a, Side::After), &after, 1e-6, "after a knot");
            let before = differenced(&path, b, Side::Before, h, false);
            assert_close(
                &third(&path, b, Side::Before),
                &before,
                1e-6,
                "before a knot",
            );
        }
        // at an interior knot the two sides are the two segments' different constants
        if knots.len() > 3 && ends == SplineEnds::Natural {
            let s = knots[1];
            assert_ne!(third(&path, s, Side::Before), third(&path, s, Side::After));
        }
    }
}

#[test]
fn hermite_splines_give_their_third_derivative_though_q2_jumps_at_knots() {
    let mut rng = StdRng::seed_from_u64(21);
    let w = random_waypoints(&mut rng, 5, 2);
    let v = random_waypoints(&mut rng, 5, 2);
    let knots = [0.0, 1.0, 2.5, 3.0, 4.0];
    let path = JointSplinePath::hermite(&w, &knots, &v).unwrap();
    let unit = path.knots().to_vec();
    for seg in 1..unit.len() - 1 {
        let h = 1e-4 * (unit[seg + 1] - unit[seg]).min(unit[seg] - unit[seg - 1]);
        for side in [Side::Before, Side::After] {
            let expect = differenced(&path, unit[seg], side, h, false);
            assert_close(&third(&path, unit[seg], side), &expect, 1e-6, "hermite");
        }
    }
}

/// A path kind that does not implement `q'''` gets the trait's default error, which names it.
#[test]
fn a_path_without_a_third_derivative_says_which_kind_and_what_to_use() {
    struct Straight;
    impl JointPath for Straight {
        fn dof(&self) -> usize {
            1
        }
        fn kind_name(&self) -> &'static str {
            "a straight test path"
        }
        fn eval(
            &self,
            s: f64,
            q: &mut [f64],
            dq: &mut [f64],
            ddq: &mut [f64],
        ) -> ctopp::Result<()> {
            (q[0], dq[0], ddq[0]) = (s, 1.0, 0.0);
            Ok(())
        }
    }
    let e = Straight
        .third_derivative(0.5, Side::After, &mut [0.0])
        .unwrap_err();
    let text = e.to_string();
    assert!(text.contains("a straight test path"), "{text}");
    assert!(
        text.contains("jerk") && text.contains("torque-rate"),
        "{text}"
    );
    assert!(matches!(e, ctopp::Error::InvalidInput { ref field, .. } if field == "path"));
}
