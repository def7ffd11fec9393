//! The fitting behind [`JointSplinePath`](crate::model::path::JointSplinePath): per-segment
//! cubic coefficients of a C² interpolating spline (natural, clamped or not-a-knot ends) or of
//! a C¹ cubic Hermite spline (given `q'` at the knots), and chord-length knots.

/// End conditions of the interpolating spline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SplineEnds {
    /// Zero second derivative at both ends (scipy's `bc_type="natural"`).
    #[default]
    Natural,
    /// Zero first derivative at both ends (scipy's `bc_type="clamped"`).
    Clamped,
    /// Continuous third derivative at the second and the second-to-last knot (scipy's and
    /// toppra's default, `bc_type="not-a-knot"`): a parabola through 3 points, a line through 2.
    NotAKnot,
}

/// Cubic `c0 + c1 t + c2 t² + c3 t³` in the local `t = s − s_k` of one segment.
pub type Cubic = [f64; 4];

/// Cumulative Euclidean chord length of the waypoints, normalised to end at 1.
pub fn chord_knots(points: &[Vec<f64>]) -> Vec<f64> {
    let mut knots = vec![0.0];
    for w in points.windows(2) {
        knots.push(knots[knots.len() - 1] + distance(&w[0], &w[1]));
    }
    let total = knots[knots.len() - 1];
    knots.iter_mut().for_each(|k| *k /= total);
    let n = knots.len();
    knots[n - 1] = 1.0;
    knots
}

/// Euclidean distance of two joint vectors.
pub fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The C² interpolating spline through `y` at knots `u`: one cubic per segment.
pub fn interpolating(u: &[f64], y: &[f64], ends: SplineEnds) -> Vec<Cubic> {
    let m = second_derivatives(u, y, ends);
    (0..u.len() - 1)
        .map(|k| {
            let h = u[k + 1] - u[k];
            [
                y[k],
                (y[k + 1] - y[k]) / h - h * (2.0 * m[k] + m[k + 1]) / 6.0,
                0.5 * m[k],
                (m[k + 1] - m[k]) / (6.0 * h),
            ]
        })
        .collect()
}

/// The cubic Hermite spline through `y` with slopes `d` at knots `u` (scipy's
/// `CubicHermiteSpline`): C¹, `q''` jumps at the knots.
pub fn hermite(u: &[f64], y: &[f64], d: &[f64]) -> Vec<Cubic> {
    (0..u.len() - 1)
        .map(|k| {
            let h = u[k + 1] - u[k];
            let slope = (y[k + 1] - y[k]) / h;
            [
                y[k],
                d[k],
                (3.0 * slope - 2.0 * d[k] - d[k + 1]) / h,
                (d[k] + d[k + 1] - 2.0 * slope) / (h * h),
            ]
        })
        .collect()
}

/// Second derivatives at the knots of the C² spline through `y` (a tridiagonal solve).
fn second_derivatives(u: &[f64], y: &[f64], ends: SplineEnds) -> Vec<f64> {
    let n = u.len();
    let h: Vec<f64> = u.windows(2).map(|w| w[1] - w[0]).collect();
    let slope: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
    if ends == SplineEnds::NotAKnot {
        return not_a_knot(&h, &slope);
    }
    let (mut sub, mut diag, mut sup, mut rhs) =
        (vec![0.0; n], vec![1.0; n], vec![0.0; n], vec![0.0; n]);
    for i in 1..n - 1 {
        (sub[i], diag[i], sup[i]) = (h[i - 1], 2.0 * (h[i - 1] + h[i]), h[i]);
        rhs[i] = 6.0 * (slope[i] - slope[i - 1]);
    }
    if ends == SplineEnds::Clamped {
        (diag[0], sup[0], rhs[0]) = (2.0 * h[0], h[0], 6.0 * slope[0]);
        (sub[n - 1], diag[n - 1], rhs[n - 1]) = (h[n - 2], 2.0 * h[n - 2], -6.0 * slope[n - 2]);
    }
    thomas(sub, diag, sup, rhs)
}

/// Not-a-knot second derivatives: `m₀` and `m_{n−1}` are eliminated with the end conditions
/// `h₁ m₀ − (h₀+h₁) m₁ + h₀ m₂ = 0` (and its mirror), which leaves a diagonally dominant
/// tridiagonal system in `m₁ … m_{n−2}`.
fn not_a_knot(h: &[f64], slope: &[f64]) -> Vec<f64> {
    let n = h.len() + 1;
    if n == 2 {
        return vec![0.0; 2];
    }
    if n == 3 {
        let m = 2.0 * (slope[1] - slope[0]) / (h[0] + h[1]);
        return vec![m; 3];
    }
    let r = n - 2; // unknowns m₁ … m_{n−2}
    let (mut sub, mut diag, mut sup, mut rhs) =
        (vec![0.0; r], vec![0.0; r], vec![0.0; r], vec![0.0; r]);
    for i in 1..n - 1 {
        let j = i - 1;
        (sub[j], diag[j], sup[j]) = (h[i - 1], 2.0 * (h[i - 1] + h[i]), h[i]);
        rhs[j] = 6.0 * (slope[i] - slope[i - 1]);
    }
    let (h0, h1) = (h[0], h[1]);
    diag[0] += h0 * (h0 + h1) / h1;
    sup[0] -= h0 * h0 / h1;
    let (a, b) = (h[n - 3], h[n - 2]);
    diag[r - 1] += b * (a + b) / a;
    sub[r - 1] -= b * b / a;
    let inner = thomas(sub, diag, sup, rhs);
    let mut m = Vec::with_capacity(n);
    m.push(((h0 + h1) * inner[0] - h0 * inner[1]) / h1);
    m.extend_from_slice(&inner);
    m.push(((a + b) * inner[r - 1] - b * inner[r - 2]) / a);
    m
}

/// Thomas algorithm for a diagonally dominant tridiagonal system.
fn thomas(sub: Vec<f64>, mut diag: Vec<f64>, sup: Vec<f64>, mut rhs: Vec<f64>) -> Vec<f64> {
    let n = diag.len();
    for i in 1..n {
        let w = sub[i] / diag[i - 1];
        diag[i] -= w * sup[i - 1];
        rhs[i] -= w * rhs[i - 1];
    }
    let mut m = vec![0.0; n];
    m[n - 1] = rhs[n - 1] / diag[n - 1];
    for i in (0..n - 1).rev() {
        m[i] = (rhs[i] - sup[i] * m[i + 1]) / diag[i];
    }
    m
}

/// `(q, q', q'')` of `c` at local `t`.
pub fn eval_cubic(c: &Cubic, t: f64) -> (f64, f64, f64) {
    (
        c[0] + t * (c[1] + t * (c[2] + t * c[3])),
        c[1] + t * (2.0 * c[2] + 3.0 * t * c[3]),
        2.0 * c[2] + 6.0 * c[3] * t,
    )
}

/// The roots of `q'(t) = c1 + 2 c2 t + 3 c3 t²` strictly inside `(0, h)` where `q'` changes sign.
pub fn turning_points(c: &Cubic, h: f64) -> Vec<f64> {
    let (a, b, k) = (3.0 * c[3], 2.0 * c[2], c[1]);
    let mut roots = Vec::new();
    let scale = a.abs() * h * h + b.abs() * h + k.abs();
    if scale == 0.0 {
        return roots;
    }
    if a.abs() * h * h > 1e-12 * scale {
        let disc = b * b - 4.0 * a * k;
        if disc > 0.0 {
            // the stable pair: q = −(b + sign(b)√disc)/2, roots q/a and k/q
            let q = -0.5 * (b + b.signum() * disc.sqrt());
            roots.extend([q / a, if q != 0.0 { k / q } else { f64::NAN }]);
        }
    } else if b.abs() * h > 1e-12 * scale {
        roots.push(-k / b);
    }
    roots.retain(|t| *t > 0.0 && *t < h);
    roots.sort_by(f64::total_cmp);
    roots
}

/// The interpolating spline's degree (`[path] spline`): the C² cubic, or the C⁴ quintic whose
/// `q'''` is continuous, so the jerk does not jump at the knots.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SplineKind {
    /// C² cubic pieces (`q'''` piecewise constant, jumping at knots).
    #[default]
    Cubic,
    /// C⁴ quintic pieces ([`quintic`](crate::model::path::quintic)).
    Quintic,
}
