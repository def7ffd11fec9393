//! Time along an interval whose `b = ṡ²` is quadratic in `s` (a continuous, piecewise-linear
//! `s̈`, formulation §8.2): `t(σ) = ∫₀^σ du/√b(u)` by Gauss–Legendre quadrature on pieces over
//! which `b` varies by at most a factor of 2 (then 10 nodes are exact to round-off), and its
//! inverse.

/// Gauss–Legendre nodes on [−1, 1] (positive half) and weights, 10 points.
const NODES: [f64; 5] = [
    0.148_874_338_981_631_2,
    0.433_395_394_129_247_2,
    0.679_409_568_299_024_4,
    0.865_063_366_688_984_5,
    0.973_906_528_517_171_7,
];
const WEIGHTS: [f64; 5] = [
    0.295_524_224_714_752_9,
    0.269_266_719_309_996_3,
    0.219_086_362_515_982,
    0.149_451_349_150_580_6,
    0.066_671_344_308_688_1,
];

/// Deepest halving of a piece (a `b` ratio of `2^60` is beyond any profile).
const MAX_DEPTH: u32 = 60;

/// `b(u) = b0 + 2 a0 u + da u²` (`da = ds̈/ds`).
fn b_at(b0: f64, a0: f64, da: f64, u: f64) -> f64 {
    b0 + 2.0 * a0 * u + da * u * u
}

/// `∫₀^σ du/√(b0 + 2 a0 u + da u²)`; `+∞` when `b ≤ 0` somewhere on `[0, σ]`.
pub fn path_time(b0: f64, a0: f64, da: f64, sigma: f64) -> f64 {
    if sigma <= 0.0 {
        return 0.0;
    }
    piece(b0, a0, da, 0.0, sigma, 0)
}

fn piece(b0: f64, a0: f64, da: f64, lo: f64, hi: f64, depth: u32) -> f64 {
    let (blo, bhi) = (b_at(b0, a0, da, lo), b_at(b0, a0, da, hi));
    let (mut bmin, mut bmax) = (blo.min(bhi), blo.max(bhi));
    if da != 0.0 {
        let vertex = -a0 / da;
        if vertex > lo && vertex < hi {
            let bv = b_at(b0, a0, da, vertex);
            bmin = bmin.min(bv);
            bmax = bmax.max(bv);
        }
    }
    if bmin <= 0.0 {
        return f64::INFINITY;
    }
    if bmax > 2.0 * bmin && depth < MAX_DEPTH {
        let mid = 0.5 * (lo + hi);
        return piece(b0, a0, da, lo, mid, depth + 1) + piece(b0, a0, da, mid, hi, depth + 1);
    }
    let (c, h) = (0.5 * (lo + hi), 0.5 * (hi - lo));
    let f = |u: f64| 1.0 / b_at(b0, a0, da, u).sqrt();
    h * NODES
        .iter()
        .zip(WEIGHTS)
        .map(|(x, w)| w * (f(c - h * x) + f(c + h * x)))
        .sum::<f64>()
}

/// The `σ ∈ [0, ds]` with `path_time(σ) = elapsed` (Newton's method kept inside a bracket).
pub fn inverse_time(b0: f64, a0: f64, da: f64, ds: f64, elapsed: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, ds);
    let mut sigma = (b0.max(0.0).sqrt() * elapsed).clamp(0.0, ds);
    for _ in 0..60 {
        let f = path_time(b0, a0, da, sigma) - elapsed;
        if f > 0.0 {
            hi = sigma;
        } else {
            lo = sigma;
        }
        let b = b_at(b0, a0, da, sigma).max(0.0);
        let step = f * b.sqrt();
        if step.abs() <= 1e-15 * ds || hi - lo <= 1e-15 * ds {
            return sigma;
        }
        let next = sigma - step;
        sigma = if next > lo && next < hi {
            next
        } else {
            0.5 * (lo + hi)
        };
    }
    sigma
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the closed forms: `b` linear (`2√b/slope`) and a convex quadratic (`asinh`).
    #[test]
    fn matches_closed_forms() {
        let (b0, a0) = (0.3, 0.7);
        let linear = path_time(b0, a0, 0.0, 0.4);
        let exact = ((b0 + 2.0 * a0 * 0.4).sqrt() - b0.sqrt()) / a0;
        assert!((linear - exact).abs() < 1e-14 * exact, "{linear} {exact}");
        // b = 1 + u², ∫ du/√(1+u²) = asinh(u)
        let t = path_time(1.0, 0.0, 1.0, 2.0);
        assert!((t - 2.0f64.asinh()).abs() < 1e-13, "{t}");
        // b from near zero: b = 1e-9 + 2u, ∫ = √b(σ) − √b0
        let t = path_time(1e-9, 1.0, 0.0, 0.5);
        let exact = (1e-9f64 + 1.0).sqrt() - 1e-9f64.sqrt();
        assert!((t - exact).abs() < 1e-13, "{t} {exact}");
    }

    #[test]
    fn inverse_undoes_time() {
        for &(b0, a0, da) in &[(0.5, -0.2, 3.0), (2.0, 1.0, -1.5), (1e-6, 0.3, 0.0)] {
            let ds = 0.1;
            for x in [0.0, 0.1, 0.5, 0.93, 1.0] {
                let sigma = x * ds;
                let t = path_time(b0, a0, da, sigma);
                let back = inverse_time(b0, a0, da, ds, t);
                assert!(
                    (back - sigma).abs() < 1e-12,
                    "{b0} {a0} {da} {sigma} {back}"
                );
            }
        }
    }

    #[test]
    fn negative_speed_squared_is_infinite() {
        assert!(path_time(0.1, -1.0, 0.0, 1.0).is_infinite());
    }
}
