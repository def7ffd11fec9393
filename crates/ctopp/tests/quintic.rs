//! `spline = "quintic"`: the C⁴ quintic spline through the waypoints — interpolation, continuity
//! of `q'''` and `q''''` at the knots from both sides, its end conditions, scipy's
//! `make_interp_spline(k=5)` (fixture from tools/peers/scipy_splines.py), its turning points,
//! and the combinations it refuses. Also the cubic fixture cases' `q'''` against scipy's.

use std::path::PathBuf;

use ctopp::model::path::features::FeatureKind;
use ctopp::model::path::{Side, SplineKind};
use ctopp::{Error, JointPath, JointSplinePath, SplineEnds};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde_json::Value;

fn fixture() -> Value {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/scipy_splines.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn rows(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// `[q, q', q'', q''']` at `s` (`q'''` on `side`).
fn derivatives(p: &dyn JointPath, s: f64, side: Side) -> [Vec<f64>; 4] {
    let n = p.dof();
    let (mut q, mut dq, mut ddq, mut dddq) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    p.eval(s, &mut q, &mut dq, &mut ddq).unwrap();
    p.third_derivative(s, side, &mut dddq).unwrap();
    [q, dq, ddq, dddq]
}

/// `q''''` on `side` of `s`: the one-sided second-order difference of `q'''`, exact for the
/// quadratic `q'''` of a quintic segment (up to round-off).
fn fourth(p: &dyn JointPath, s: f64, side: Side, h: f64) -> Vec<f64> {
    let sign = if side == Side::After { 1.0 } else { -1.0 };
    let f = |x: f64| derivatives(p, x, side)[3].clone();
    let (a, b, c) = (f(s), f(s + sign * h), f(s + 2.0 * sign * h));
    (0..a.len())
        .map(|j| sign * (-3.0 * a[j] + 4.0 * b[j] - c[j]) / (2.0 * h))
        .collect()
}

fn quintic(w: &[Vec<f64>], knots: Option<&[f64]>, ends: SplineEnds) -> JointSplinePath {
    JointSplinePath::through_kind(w, knots, ends, SplineKind::Quintic).unwrap()
}

fn random_waypoints(rng: &mut StdRng, k: usize, dof: usize) -> Vec<Vec<f64>> {
    (0..k)
        .map(|_| (0..dof).map(|_| rng.random_range(-2.0..2.0)).collect())
        .collect()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

/// Every quintic case of the fixture: ctopp at `s = (x − x₀)/span` against scipy at `x`, the
/// k-th derivative scaled by `span^k`.
#[test]
fn the_quintic_spline_matches_scipys_make_interp_spline() {
    let fx = fixture();
    let cases = fx["quintic"].as_array().unwrap();
    assert_eq!(cases.len(), 7);
    for case in cases {
        let (w, knots) = (rows(&case["waypoints"]), floats(&case["knots"]));
        let ends = SplineEnds::parse(case["ends"].as_str().unwrap()).unwrap();
        let path = quintic(&w, Some(&knots), ends);
        let (x0, span) = (knots[0], knots[knots.len() - 1] - knots[0]);
        let expect = ["q", "dq", "ddq", "dddq"].map(|k| rows(&case[k]));
        for (i, x) in floats(&case["x"]).into_iter().enumerate() {
            let got = derivatives(&path, (x - x0) / span, Side::After);
            for (order, tol) in [1e-11, 1e-10, 1e-9, 1e-8].into_iter().enumerate() {
                for j in 0..w[0].len() {
                    let ours = got[order][j] / span.powi(order as i32);
                    let theirs = expect[order][i][j];
                    assert!(
                        close(ours, theirs, tol),
                        "{} n={} x={x} joint {j} derivative {order}: {ours} vs scipy {theirs}",
                        case["ends"],
                        w.len()
                    );
                }
            }
        }
    }
}

/// The cubic cases' `q'''` (scipy's third derivative; at a knot scipy takes the segment after).
#[test]
fn the_cubic_splines_third_derivative_matches_scipy() {
    let fx = fixture();
    for case in fx["cases"].as_array().unwrap() {
        let (w, knots) = (rows(&case["waypoints"]), floats(&case["knots"]));
        let path = match case["kind"].as_str().unwrap() {
            "hermite" => JointSplinePath::hermite(&w, &knots, &rows(&case["velocities"])).unwrap(),
            _ => {
                let ends = SplineEnds::parse(case["ends"].as_str().unwrap()).unwrap();
                JointSplinePath::through(&w, Some(&knots), ends).unwrap()
            }
        };
        let (x0, span) = (knots[0], knots[knots.len() - 1] - knots[0]);
        let expect = rows(&case["dddq"]);
        for (i, x) in floats(&case["x"]).into_iter().enumerate() {
            let got = derivatives(&path, (x - x0) / span, Side::After)[3].clone();
            for j in 0..w[0].len() {
                let ours = got[j] / span.powi(3);
                assert!(
                    close(ours, expect[i][j], 1e-8),
                    "{} x={x}: {ours} vs {}",
                    case["kind"],
                    expect[i][j]
                );
            }
        }
    }
}

#[test]
fn passes_through_the_waypoints_and_is_c4_at_every_knot() {
    let mut rng = StdRng::seed_from_u64(5);
    for trial in 0..12 {
        let k = rng.random_range(2..12);
        let w = random_waypoints(&mut rng, k, 3);
        let ends = if trial % 2 == 0 {
            SplineEnds::Natural
        } else {
            SplineEnds::Clamped
        };
        let path = quintic(&w, None, ends);
        assert_eq!(path.kind(), SplineKind::Quintic);
        let knots = path.knots().to_vec();
        for (i, s) in knots.iter().enumerate() {
            let q = derivatives(&path, *s, Side::After)[0].clone();
            for j in 0..3 {
                assert!(
                    close(q[j], w[i][j], 1e-12),
                    "trial {trial}: waypoint {i} joint {j}"
                );
            }
        }
        for i in 1..knots.len() - 1 {
            let s = knots[i];
            let h = 1e-3 * (knots[i + 1] - s).min(s - knots[i - 1]);
            let (before, after) = (
                derivatives(&path, s, Side::Before),
                derivatives(&path, s, Side::After),
            );
            let scale = before[3].iter().fold(1.0_f64, |m, x| m.max(x.abs()));
            for j in 0..3 {
                let jump = (before[3][j] - after[3][j]).abs();
                assert!(
                    jump <= 1e-9 * scale,
                    "trial {trial}: q''' jumps by {jump} at knot {i}"
                );
            }
            let (b4, a4) = (
                fourth(&path, s, Side::Before, h),
                fourth(&path, s, Side::After, h),
            );
            let scale4 = b4.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
            for j in 0..3 {
                let jump = (b4[j] - a4[j]).abs();
                assert!(
                    jump <= 1e-6 * scale4,
                    "trial {trial}: q'''' jumps by {jump} at knot {i}: {b4:?} vs {a4:?}"
                );
            }
        }
        // the end conditions
        for s in [0.0, 1.0] {
            let side = if s == 0.0 { Side::After } else { Side::Before };
            let d = derivatives(&path, s, side);
            let h =
                1e-3 * (knots[1] - knots[0]).min(knots[knots.len() - 1] - knots[knots.len() - 2]);
            let d4 = fourth(&path, s, side, h);
            for j in 0..3 {
                let (a, b) = match ends {
                    SplineEnds::Natural => (d[3][j], d4[j]),
                    _ => (d[1][j], d[2][j]),
                };
                assert!(
                    a.abs() < 1e-8 && b.abs() < 1e-5,
                    "trial {trial} {ends:?} at s = {s}: {a}, {b}"
                );
            }
        }
    }
}

/// The cubic spline through the same waypoints does jump in `q'''` (so the check above can fail).
#[test]
fn the_cubic_through_the_same_points_jumps_in_q3() {
    let w = vec![vec![0.0], vec![1.0], vec![0.0], vec![2.0]];
    let cubic = JointSplinePath::through(&w, None, SplineEnds::Natural).unwrap();
    let s = cubic.knots()[1];
    let (b, a) = (
        derivatives(&cubic, s, Side::Before)[3][0],
        derivatives(&cubic, s, Side::After)[3][0],
    );
    assert!((a - b).abs() > 1.0, "{b} vs {a}");
}

/// `features()` lists exactly the sign changes of each joint's `q'` on a fine sampling.
#[test]
fn the_quintics_turning_points_are_where_q1_changes_sign() {
    let mut rng = StdRng::seed_from_u64(6);
    let w = random_waypoints(&mut rng, 8, 2);
    let path = quintic(&w, None, SplineEnds::Natural);
    let features = path.features();
    for j in 0..2 {
        let turns: Vec<f64> = features
            .iter()
            .filter(|f| f.kind == FeatureKind::TurningPoint { joint: j })
            .map(|f| f.s)
            .collect();
        for s in &turns {
            let dq = derivatives(&path, *s, Side::After)[1][j];
            assert!(dq.abs() < 1e-9, "joint {j} at s = {s}: q' = {dq}");
        }
        let samples = 20_000;
        let signs: Vec<f64> = (0..=samples)
            .map(|i| derivatives(&path, i as f64 / samples as f64, Side::After)[1][j])
            .collect();
        let changes = signs.windows(2).filter(|p| p[0] * p[1] < 0.0).count();
        assert_eq!(changes, turns.len(), "joint {j}: {turns:?}");
        assert!(!turns.is_empty(), "random waypoints give turns");
    }
}

#[test]
fn refuses_what_a_quintic_cannot_do_naming_the_key() {
    let w = vec![vec![0.0], vec![1.0], vec![0.5]];
    let field = |e: Error| match e {
        Error::InvalidInput { field, why } => format!("{field}: {why}"),
        other => panic!("unexpected {other}"),
    };
    let e = JointSplinePath::through_kind(&w, None, SplineEnds::NotAKnot, SplineKind::Quintic)
        .unwrap_err();
    let text = field(e);
    assert!(
        text.starts_with("path.ends") && text.contains("natural") && text.contains("clamped"),
        "{text}"
    );
    let e = JointSplinePath::from_samples_kind(
        &[0.0, 0.5, 1.0],
        &w,
        SplineEnds::NotAKnot,
        SplineKind::Quintic,
    )
    .unwrap_err();
    assert!(field(e).starts_with("path.ends"));
    let e = SplineKind::parse("septic").unwrap_err();
    assert!(field(e).starts_with("path.spline"));
    assert_eq!(SplineKind::parse("quintic").unwrap(), SplineKind::Quintic);
}

/// Two waypoints: the natural quintic is the straight line, the clamped one the quintic
/// smoothstep `10u³ − 15u⁴ + 6u⁵` — exact closed forms.
#[test]
fn two_waypoints_give_the_closed_forms() {
    let w = vec![vec![1.0], vec![3.0]];
    let line = quintic(&w, None, SplineEnds::Natural);
    let step = quintic(&w, None, SplineEnds::Clamped);
    for i in 0..=10 {
        let u = i as f64 / 10.0;
        let a = derivatives(&line, u, Side::After);
        assert!(
            close(a[0][0], 1.0 + 2.0 * u, 1e-13) && close(a[1][0], 2.0, 1e-12),
            "{a:?}"
        );
        let b = derivatives(&step, u, Side::After);
        let smooth = 10.0 * u.powi(3) - 15.0 * u.powi(4) + 6.0 * u.powi(5);
        assert!(close(b[0][0], 1.0 + 2.0 * smooth, 1e-12), "{b:?}");
        let jerk = 2.0 * (60.0 - 360.0 * u + 360.0 * u * u);
        assert!(close(b[3][0], jerk, 1e-10), "{} vs {jerk}", b[3][0]);
    }
}
