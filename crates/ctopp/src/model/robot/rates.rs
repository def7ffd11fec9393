//! The numerics behind the default rates of [`Robot`](crate::model::robot::Robot)
//! (`path_coefficient_rates`, `torque_rate`): a quantity that depends on a curve's derivatives
//! up to third order is evaluated along the curve's cubic Taylor polynomial, whose first
//! derivative at 0 is the true one, and that derivative is taken by an eighth-order central
//! difference with a step scaled to the curve (formulation §8.1).

/// Weights `w_k` of the eighth-order central difference `f'(0) ≈ Σ w_k (f(kh) − f(−kh)) / h`.
const WEIGHTS: [f64; 4] = [4.0 / 5.0, -1.0 / 5.0, 4.0 / 105.0, -1.0 / 280.0];

/// The stencil's step in units of the curve's own scale: the curve moves by about this much
/// (rad or m) per step, so the widest point (4 steps) stays within 0.08 of the point. Measured
/// (tests `rates`): the rates of the SCARA, UR5 and Panda agree with central differences of
/// step 1e-6 along spline paths to 1e-10 … 6e-10 of their scale, the reference's own error.
const STEP: f64 = 0.02;

/// The curve's own scale `λ = max(‖x'‖∞, ‖x''‖∞^½, ‖x'''‖∞^⅓)`: `x(σ)` moves by about `λσ`
/// per unit of its parameter. Zero when the curve stands still to third order.
pub fn curve_scale(d1: &[f64], d2: &[f64], d3: &[f64]) -> f64 {
    let norm = |v: &[f64]| v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    norm(d1).max(norm(d2).sqrt()).max(norm(d3).cbrt())
}

/// The cubic Taylor polynomial of a curve at `σ` and its first two derivatives there:
/// `p = x + σx' + σ²x''/2 + σ³x'''/6`, `p' = x' + σx'' + σ²x'''/2`, `p'' = x'' + σx'''`.
pub fn taylor(sigma: f64, d: [&[f64]; 4], p: &mut [f64], dp: &mut [f64], ddp: &mut [f64]) {
    let [x, d1, d2, d3] = d;
    for i in 0..x.len() {
        p[i] = x[i] + sigma * (d1[i] + sigma * (d2[i] / 2.0 + sigma * d3[i] / 6.0));
        dp[i] = d1[i] + sigma * (d2[i] + sigma * d3[i] / 2.0);
        ddp[i] = d2[i] + sigma * d3[i];
    }
}

/// `f'(0)` of a vector function `f(σ, out)` (`out.len()` values) by the eighth-order central
/// difference with step `STEP / scale`; all zeros when `scale` is 0 or not finite (a curve
/// standing still: nothing changes along it).
pub fn central_derivative(scale: f64, mut f: impl FnMut(f64, &mut [f64]), out: &mut [f64]) {
    out.fill(0.0);
    if !(scale > 0.0 && scale.is_finite()) {
        return;
    }
    let h = STEP / scale;
    let n = out.len();
    let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
    for (k, w) in WEIGHTS.iter().enumerate() {
        let offset = (k + 1) as f64 * h;
        f(offset, &mut plus);
        f(-offset, &mut minus);
        for i in 0..n {
            out[i] += w * (plus[i] - minus[i]);
        }
    }
    out.iter_mut().for_each(|x| *x /= h);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stencil_differentiates_a_smooth_function_to_round_off() {
        // f(σ) = (sin(2 + 3σ), exp(σ)), f'(0) = (3 cos 2, 1)
        let mut out = [0.0; 2];
        central_derivative(
            3.0,
            |s, v| {
                v[0] = (2.0 + 3.0 * s).sin();
                v[1] = s.exp();
            },
            &mut out,
        );
        assert!((out[0] - 3.0 * 2.0_f64.cos()).abs() < 1e-12, "{out:?}");
        assert!((out[1] - 1.0).abs() < 1e-12, "{out:?}");
        central_derivative(0.0, |_, v| v.fill(1.0), &mut out);
        assert_eq!(out, [0.0, 0.0]);
    }

    #[test]
    fn the_taylor_polynomial_matches_its_derivatives() {
        let (x, d1, d2, d3) = ([1.0], [2.0], [3.0], [4.0]);
        let (mut p, mut dp, mut ddp) = ([0.0], [0.0], [0.0]);
        taylor(0.5, [&x, &d1, &d2, &d3], &mut p, &mut dp, &mut ddp);
        assert!((p[0] - (1.0 + 1.0 + 3.0 / 8.0 + 4.0 / 48.0)).abs() < 1e-15);
        assert!((dp[0] - (2.0 + 1.5 + 0.5)).abs() < 1e-15);
        assert!((ddp[0] - 5.0).abs() < 1e-15);
        assert_eq!(curve_scale(&d1, &d2, &[27.0]), 3.0);
    }
}
