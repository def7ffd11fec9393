//! One interval's objective term `W (1 + Σ tᵢ²)/y` (formulation §8.2: the time
//! `2Δs/(√b_k + √b_{k+1})`, `3Δs/√b` on an end arc, times the energy factor with `tᵢ` the scaled
//! midpoint torques), its gradient and Hessian in the interval's four variables. It is convex:
//! `(1 + ‖t‖²)/y` is convex and decreasing in `y > 0`, `y` concave, `t` affine.

use crate::solver::third_order_ipm::program::{Local, Speeds, Term};

/// Value, gradient and upper-triangle Hessian of a term.
pub(super) struct Derivatives {
    pub(super) value: f64,
    pub(super) grad: Local,
    pub(super) hess: [[f64; 4]; 4],
}

/// `y` and which local variables it depends on.
fn speeds(term: &Term, x: &Local) -> Option<(f64, Local, Local)> {
    let (mut y, mut dy, mut ddy) = (0.0, [0.0; 4], [0.0; 4]);
    let used: &[usize] = match term.speeds {
        Speeds::Both => &[0, 2],
        Speeds::Next => &[2],
        Speeds::This => &[0],
    };
    for &j in used {
        let b = x[j];
        if b.is_nan() || b <= 0.0 {
            return None;
        }
        let r = b.sqrt();
        y += r;
        dy[j] = 0.5 / r;
        ddy[j] = -0.25 / (b * r);
    }
    Some((y, dy, ddy))
}

/// The term at the local variables `x`; `None` outside its domain (a `b ≤ 0` it divides by).
pub(super) fn derivatives(term: &Term, x: &Local) -> Option<Derivatives> {
    let (y, dy, ddy) = speeds(term, x)?;
    let (mut num, mut dnum, mut ddnum) = (1.0, [0.0; 4], [[0.0; 4]; 4]);
    for (e, e0) in &term.energy {
        let t = e.iter().zip(x).map(|(a, b)| a * b).sum::<f64>() + e0;
        num += t * t;
        for i in 0..4 {
            dnum[i] += 2.0 * t * e[i];
            for j in i..4 {
                ddnum[i][j] += 2.0 * e[i] * e[j];
            }
        }
    }
    let w = term.weight;
    let mut grad = [0.0; 4];
    let mut hess = [[0.0; 4]; 4];
    for i in 0..4 {
        grad[i] = w * (dnum[i] / y - num * dy[i] / (y * y));
        for j in i..4 {
            hess[i][j] = w
                * (ddnum[i][j] / y - (dnum[i] * dy[j] + dy[i] * dnum[j]) / (y * y)
                    + 2.0 * num * dy[i] * dy[j] / (y * y * y));
        }
        hess[i][i] -= w * num * ddy[i] / (y * y);
    }
    Some(Derivatives {
        value: w * num / y,
        grad,
        hess,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gradient and Hessian agree with central differences, with and without energy.
    #[test]
    fn derivatives_match_finite_differences() {
        let x = [0.7, 0.3, 1.3, -0.4];
        for (speeds, energy) in [
            (Speeds::Both, vec![]),
            (
                Speeds::Both,
                vec![([0.2, 0.5, -0.1, 0.3], 0.4), ([0.1, 0.0, 0.3, -0.7], -0.2)],
            ),
            (Speeds::Next, vec![([0.0, 0.0, 0.3, 0.9], 0.1)]),
            (Speeds::This, vec![]),
        ] {
            let term = Term {
                k: 0,
                weight: 1.7,
                speeds,
                energy,
            };
            let d = derivatives(&term, &x).expect("inside the domain");
            let h = 1e-5;
            for i in 0..4 {
                let (mut xp, mut xm) = (x, x);
                xp[i] += h;
                xm[i] -= h;
                let (p, m) = (
                    derivatives(&term, &xp).expect("domain"),
                    derivatives(&term, &xm).expect("domain"),
                );
                let g = (p.value - m.value) / (2.0 * h);
                assert!(
                    (g - d.grad[i]).abs() < 1e-7,
                    "{speeds:?} grad {i}: {g} vs {}",
                    d.grad[i]
                );
                for j in i..4 {
                    let hj = (p.grad[j] - m.grad[j]) / (2.0 * h);
                    assert!(
                        (hj - d.hess[i][j]).abs() < 1e-6,
                        "{speeds:?} hess {i}{j}: {hj} vs {}",
                        d.hess[i][j]
                    );
                }
            }
        }
    }
}
