//! The C⁴ quintic interpolating spline behind `[path] spline = "quintic"`: one quintic per
//! segment, through the waypoints, with `q'`…`q''''` continuous at every interior knot, so the
//! jerk `q'''` does not jump there. The unknowns are `q'` and `q''` at the knots (each segment is
//! then the quintic Hermite interpolant of its ends); continuity of `q'''` and `q''''` at the
//! interior knots and two conditions at each end give a banded system (3 sub-, 3
//! super-diagonals), solved by Gaussian elimination with partial pivoting in O(n).
//!
//! Ends: "natural" is `q''' = q'''' = 0` (the natural spline of degree 5, which minimises
//! `∫ q'''² ds` through the waypoints; through two waypoints, the straight line); "clamped" is
//! `q' = q'' = 0`.

use crate::error::{Error, Result};
use crate::model::path::spline_fit::SplineEnds;

/// Quintic `c0 + c1 t + … + c5 t⁵` in the local `t = s − s_k` of one segment.
pub type Quintic = [f64; 6];

/// The quintic spline's end conditions from the cubic's options: natural and clamped carry
/// over; not-a-knot (a cubic's continuity of `q'''`) is refused, naming `path.ends`.
pub fn check_ends(ends: SplineEnds) -> Result<()> {
    match ends {
        SplineEnds::Natural | SplineEnds::Clamped => Ok(()),
        SplineEnds::NotAKnot => Err(Error::invalid(
            "path.ends",
            "\"not-a-knot\" is a cubic spline's end condition; a quintic spline (spline = \"quintic\") takes \"natural\" (q''' = q'''' = 0, the default) or \"clamped\" (q' = q'' = 0)",
        )),
    }
}

/// The C⁴ quintic spline through `y` at knots `u` (strictly increasing, ≥ 2 of them).
pub fn interpolating(u: &[f64], y: &[f64], ends: SplineEnds) -> Result<Vec<Quintic>> {
    check_ends(ends)?;
    let n = u.len();
    let h: Vec<f64> = u.windows(2).map(|w| w[1] - w[0]).collect();
    if n == 2 && ends == SplineEnds::Natural {
        // q''' = q'''' = 0 at both ends leave every quadratic: take the line (q'' = 0 too)
        return Ok(vec![[y[0], (y[1] - y[0]) / h[0], 0.0, 0.0, 0.0, 0.0]]);
    }
    let mut band = Band::new(2 * n, 3, 3);
    let mut rhs = vec![0.0; 2 * n];
    // every row involves one segment's end derivatives (D3₀, D4₀, D3₁, D4₁), linear in its
    // unknowns (q'₀, q''₀, q'₁, q''₁) plus a part from the values
    let mut add = |row: usize, seg: usize, which: usize, weight: f64, band: &mut Band| {
        let constant = end_derivatives(h[seg], y[seg], y[seg + 1], [0.0; 4])[which];
        rhs[row] -= weight * constant;
        for k in 0..4 {
            let mut unit = [0.0; 4];
            unit[k] = 1.0;
            let value = end_derivatives(h[seg], 0.0, 0.0, unit)[which];
            band.add(row, 2 * seg + k, weight * value);
        }
    };
    for k in 1..n - 1 {
        let scale = 0.5 * (h[k - 1] + h[k]);
        for (d, row) in [(0, 2 * k), (1, 2 * k + 1)] {
            let w = scale.powi(3 + d as i32);
            add(row, k - 1, 2 + d, w, &mut band); // D3/D4 at the end of segment k − 1 …
            add(row, k, d, -w, &mut band); // … equal those at the start of segment k
        }
    }
    let last = 2 * n - 2;
    match ends {
        SplineEnds::Clamped => {
            for row in [0, 1, last, last + 1] {
                band.add(row, row, 1.0);
            }
        }
        _ => {
            let (first, end) = (h[0], h[n - 2]);
            add(0, 0, 0, first.powi(3), &mut band);
            add(1, 0, 1, first.powi(4), &mut band);
            add(last, n - 2, 2, end.powi(3), &mut band);
            add(last + 1, n - 2, 3, end.powi(4), &mut band);
        }
    }
    let x = band.solve(rhs).ok_or_else(|| {
        Error::invalid(
            "path.knots",
            "the quintic spline's system is singular for these knots: space the knots more evenly or use the cubic spline",
        )
    })?;
    let pieces: Vec<Quintic> = (0..n - 1)
        .map(|k| {
            hermite(
                h[k],
                y[k],
                y[k + 1],
                [x[2 * k], x[2 * k + 1], x[2 * k + 2], x[2 * k + 3]],
            )
        })
        .collect();
    check_continuity(&pieces, &h, y)?;
    Ok(pieces)
}

/// Relative size of a `q'''` or `q''''` jump at a knot that round-off explains.
const CONTINUITY_TOLERANCE: f64 = 1e-6;

/// Checks that `q'''` and `q''''` are continuous at every interior knot to round-off (the
/// scale: the two sides' values and the data's `range / hᵏ`), so badly conditioned knots give
/// an error instead of a spline whose jerk silently jumps.
fn check_continuity(pieces: &[Quintic], h: &[f64], y: &[f64]) -> Result<()> {
    let range = y
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    for k in 1..pieces.len() {
        let (left, right) = (
            eval_high(&pieces[k - 1], h[k - 1]),
            eval_high(&pieces[k], 0.0),
        );
        let hm = h[k - 1].min(h[k]);
        for order in 0..2 {
            let scale = left[order].abs() + right[order].abs() + range / hm.powi(3 + order as i32);
            if (left[order] - right[order]).abs() > CONTINUITY_TOLERANCE * scale {
                return Err(Error::invalid(
                    format!("path.knots[{k}]"),
                    format!("the quintic spline cannot be fitted accurately here (its derivative of order {} jumps by {:.2e}): the knots are too unevenly spaced; space them more evenly or use the cubic spline", order + 3, (left[order] - right[order]).abs()),
                ));
            }
        }
    }
    Ok(())
}

/// `(q''', q'''')` of a quintic at local `t`.
fn eval_high(c: &Quintic, t: f64) -> [f64; 2] {
    [
        6.0 * c[3] + t * (24.0 * c[4] + 60.0 * c[5] * t),
        24.0 * c[4] + 120.0 * c[5] * t,
    ]
}

/// The quintic Hermite interpolant on `[0, h]` of values `y0, y1` and `d = (q'₀, q''₀, q'₁, q''₁)`.
pub fn hermite(h: f64, y0: f64, y1: f64, d: [f64; 4]) -> Quintic {
    let [d10, d20, d11, d21] = d;
    let delta = y1 - y0 - d10 * h - 0.5 * d20 * h * h;
    let (e1, e2) = ((d11 - d10 - d20 * h) * h, (d21 - d20) * h * h);
    let a3 = 10.0 * delta - 4.0 * e1 + 0.5 * e2;
    let a4 = -15.0 * delta + 7.0 * e1 - e2;
    let a5 = 6.0 * delta - 3.0 * e1 + 0.5 * e2;
    [
        y0,
        d10,
        0.5 * d20,
        a3 / h.powi(3),
        a4 / h.powi(4),
        a5 / h.powi(5),
    ]
}

/// `(q'''(0), q''''(0), q'''(h), q''''(h))` of the quintic Hermite interpolant.
fn end_derivatives(h: f64, y0: f64, y1: f64, d: [f64; 4]) -> [f64; 4] {
    let c = hermite(h, y0, y1, d);
    [
        6.0 * c[3],
        24.0 * c[4],
        6.0 * c[3] + h * (24.0 * c[4] + 60.0 * c[5] * h),
        24.0 * c[4] + 120.0 * c[5] * h,
    ]
}

/// `(q, q', q'', q''')` of a polynomial of degree ≤ 5 at local `t`.
pub fn eval(c: &Quintic, t: f64) -> [f64; 4] {
    let mut out = [0.0; 4];
    for (k, slot) in out.iter_mut().enumerate() {
        // Horner on the k-th derivative: Σ_{i ≥ k} c_i i!/(i−k)! t^{i−k}
        *slot = (k..6)
            .rev()
            .fold(0.0, |acc, i| acc * t + c[i] * falling(i, k));
    }
    out
}

/// `i (i − 1) … (i − k + 1)`.
fn falling(i: usize, k: usize) -> f64 {
    (0..k).map(|m| (i - m) as f64).product()
}

/// The roots of the polynomial `c` (lowest degree first) strictly inside `(0, h)` where it
/// changes sign, in order: the interval is cut at the roots of the derivative (recursively) and
/// each monotone piece with a sign change is bisected to round-off.
pub fn sign_changes(c: &[f64], h: f64) -> Vec<f64> {
    let degree = c.iter().rposition(|x| *x != 0.0).unwrap_or(0);
    if degree == 0 {
        return Vec::new();
    }
    let value = |t: f64| c[..=degree].iter().rev().fold(0.0, |acc, x| acc * t + x);
    let derivative: Vec<f64> = (1..=degree).map(|i| c[i] * i as f64).collect();
    let mut cuts = vec![0.0];
    cuts.extend(sign_changes(&derivative, h));
    cuts.push(h);
    let mut roots = Vec::new();
    for w in cuts.windows(2) {
        let (mut a, mut b) = (w[0], w[1]);
        let (fa, fb) = (value(a), value(b));
        if fa == 0.0 || fb == 0.0 || fa.signum() == fb.signum() {
            continue;
        }
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if m <= a || m >= b {
                break;
            }
            if value(m).signum() == fa.signum() {
                a = m;
            } else {
                b = m;
            }
        }
        roots.push(0.5 * (a + b));
    }
    roots.retain(|t| *t > 0.0 && *t < h);
    roots
}

/// A banded matrix (`kl` sub- and `ku` super-diagonals, room for the fill-in of row pivoting).
struct Band {
    n: usize,
    kl: usize,
    ku: usize,
    width: usize,
    data: Vec<f64>,
}

impl Band {
    fn new(n: usize, kl: usize, ku: usize) -> Self {
        let width = 2 * kl + ku + 1;
        Band {
            n,
            kl,
            ku,
            width,
            data: vec![0.0; n * width],
        }
    }

    /// Storage index of `(i, j)`, for `i − kl ≤ j ≤ i + kl + ku`.
    fn at(&self, i: usize, j: usize) -> usize {
        i * self.width + (j + self.kl - i)
    }

    fn add(&mut self, i: usize, j: usize, v: f64) {
        let k = self.at(i, j);
        self.data[k] += v;
    }

    /// Solves `A x = rhs` by Gaussian elimination with partial pivoting; `None` if singular.
    fn solve(mut self, mut rhs: Vec<f64>) -> Option<Vec<f64>> {
        let (n, reach) = (self.n, self.kl + self.ku);
        for k in 0..n {
            let lower = (k + self.kl).min(n - 1);
            let pivot = (k..=lower).max_by(|&a, &b| {
                let (x, y) = (self.data[self.at(a, k)], self.data[self.at(b, k)]);
                x.abs().total_cmp(&y.abs())
            })?;
            let right = (k + reach).min(n - 1);
            if pivot != k {
                for j in k..=right {
                    let (a, b) = (self.at(k, j), self.at(pivot, j));
                    self.data.swap(a, b);
                }
                rhs.swap(k, pivot);
            }
            let diag = self.data[self.at(k, k)];
            if !(diag.abs() > 0.0 && diag.is_finite()) {
                return None;
            }
            for r in k + 1..=lower {
                let factor = self.data[self.at(r, k)] / diag;
                if factor == 0.0 {
                    continue;
                }
                for j in k..=right {
                    let v = self.data[self.at(k, j)];
                    let idx = self.at(r, j);
                    self.data[idx] -= factor * v;
                }
                rhs[r] -= factor * rhs[k];
            }
        }
        let mut x = vec![0.0; n];
        for i in (0..n).rev() {
            let right = (i + reach).min(n - 1);
            let sum: f64 = (i + 1..=right)
                .map(|j| self.data[self.at(i, j)] * x[j])
                .sum();
            x[i] = (rhs[i] - sum) / self.data[self.at(i, i)];
        }
        x.iter().all(|v| v.is_finite()).then_some(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hermite_quintic_meets_its_end_data() {
        let (h, y0, y1, d) = (0.7, 0.3, -1.1, [2.0, -3.0, 0.5, 4.0]);
        let c = hermite(h, y0, y1, d);
        let (a, b) = (eval(&c, 0.0), eval(&c, h));
        let close = |x: f64, y: f64| (x - y).abs() < 1e-12 * (1.0 + y.abs());
        assert!(close(a[0], y0) && close(a[1], d[0]) && close(a[2], d[1]));
        assert!(
            close(b[0], y1) && close(b[1], d[2]) && close(b[2], d[3]),
            "{b:?}"
        );
    }

    #[test]
    fn the_banded_solver_needs_its_pivoting() {
        // a zero leading entry: elimination without row swaps would divide by zero
        let mut band = Band::new(3, 1, 1);
        for (i, j, v) in [
            (0, 1, 1.0),
            (1, 0, 1.0),
            (1, 1, 1.0),
            (1, 2, 2.0),
            (2, 1, 1.0),
            (2, 2, 3.0),
        ] {
            band.add(i, j, v);
        }
        let x = band.solve(vec![2.0, 9.0, 11.0]).unwrap();
        // x1 = 2, x0 + 2 + 2x2 = 9, 2 + 3x2 = 11 → x2 = 3, x0 = 1
        for (a, b) in x.iter().zip([1.0, 2.0, 3.0]) {
            assert!((a - b).abs() < 1e-12, "{x:?}");
        }
    }

    /// Knots spaced from 1e-3 to 1 of their range still fit to round-off; the check exists
    /// for worse (it would report `path.knots[k]`).
    #[test]
    fn uneven_knots_fit_or_are_refused_never_silently_wrong() {
        let u = [0.0, 0.001, 0.002, 0.5, 0.9, 1.0];
        let y = [0.0, 0.3, -0.2, 1.0, 0.4, 0.8];
        for ends in [SplineEnds::Natural, SplineEnds::Clamped] {
            let pieces = interpolating(&u, &y, ends).unwrap();
            for (k, c) in pieces.iter().enumerate() {
                let h = u[k + 1] - u[k];
                assert!((eval(c, h)[0] - y[k + 1]).abs() < 1e-9, "{k}");
            }
        }
        let tiny = [0.0, 1e-8, 2e-8, 0.5, 1.0];
        let y = [0.0, 1.0, -1.0, 0.5, 0.2];
        match interpolating(&tiny, &y, SplineEnds::Natural) {
            Ok(pieces) => check_continuity(&pieces, &[1e-8, 1e-8, 0.5 - 2e-8, 0.5], &y).unwrap(),
            Err(e) => assert!(e.to_string().contains("path.knots"), "{e}"),
        }
    }

    #[test]
    fn sign_changes_of_a_quartic() {
        // (t − 0.2)(t − 0.5)(t − 0.9)(t + 1) on (0, 1): three roots; a double root is no change
        let c = [-0.09, 0.64, -0.87, -0.6, 1.0];
        let r = sign_changes(&c, 1.0);
        assert_eq!(r.len(), 3, "{r:?}");
        for (a, b) in r.iter().zip([0.2, 0.5, 0.9]) {
            assert!((a - b).abs() < 1e-12, "{r:?}");
        }
        assert!(sign_changes(&[0.25, -1.0, 1.0], 1.0).is_empty()); // (t − ½)²
    }
}
