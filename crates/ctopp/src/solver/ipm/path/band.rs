//! The banded (bandwidth 2) symmetric matrix of the path form's Newton step and its `LDLᵀ`:
//! one pass to factor, three to solve (forward, diagonal, backward), O(N) each.

// Kernels index several arrays by the same row; index loops say that more plainly.
#![allow(clippy::needless_range_loop)]

/// A pivot that cancellation leaves below this fraction of its diagonal entry is raised to it.
/// Only such pivots: regularizing every entry by 1e-14 perturbed those carrying an active
/// variation pair's `z/s` (~1e12) by ~1e-2, far above `∇²f ∝ Δs` beside them, and refinement
/// then stalled with the dual residual at 4e-10 on the 10 001-point demo (the conic gap at
/// 2.4e-7).
pub(super) const PIVOT_FLOOR: f64 = 1e-14;

/// A symmetric matrix of bandwidth 2 (`band[j] = [A_jj, A_j,j+1, A_j,j+2]`) and, once
/// factored, its `LDLᵀ` (`[d_j, L_j+1,j, L_j+2,j]`).
pub(super) struct Banded {
    pub(super) band: Vec<[f64; 3]>,
}

impl Banded {
    pub(super) fn from_tridiagonal(diag: &[f64], off: &[f64]) -> Self {
        Banded {
            band: diag.iter().zip(off).map(|(&d, &o)| [d, o, 0.0]).collect(),
        }
    }

    /// The tridiagonal matrix with two rows of the identity appended (the padding of `β`).
    pub(super) fn padded(diag: &[f64], off: &[f64]) -> Self {
        let mut m = Self::from_tridiagonal(diag, off);
        m.band.extend([[1.0, 0.0, 0.0]; 2]);
        m
    }

    /// `A += w · a aᵀ` for `a` on the three entries from `j`.
    #[inline]
    pub(super) fn add_outer(&mut self, j: usize, a: &[f64; 3], w: f64) {
        let (wa0, wa1, wa2) = (w * a[0], w * a[1], w * a[2]);
        let b = &mut self.band[j..j + 3];
        b[0][0] += wa0 * a[0];
        b[0][1] += wa0 * a[1];
        b[0][2] += wa0 * a[2];
        b[1][0] += wa1 * a[1];
        b[1][1] += wa1 * a[2];
        b[2][0] += wa2 * a[2];
    }

    /// `LDLᵀ` in place, a pivot lost to cancellation raised to [`PIVOT_FLOOR`] of its entry
    /// (one active row's huge `z/s` must not swamp the others); `None` when a diagonal entry
    /// is not positive or a value not finite (the matrix is positive definite in exact
    /// arithmetic: `∇²f ⪰ 0`, `D > 0`).
    pub(super) fn factor(mut self) -> Option<Self> {
        let n = self.band.len();
        for j in 0..n {
            let ajj = self.band[j][0];
            let mut d = ajj;
            let mut a1 = if j + 1 < n { self.band[j][1] } else { 0.0 };
            if j >= 1 {
                let [d1, l11, l12] = self.band[j - 1];
                d -= l11 * l11 * d1;
                // L_{j+1,j−1} L_{j,j−1} d_{j−1}
                a1 -= l12 * l11 * d1;
            }
            if j >= 2 {
                let [d2, _, l22] = self.band[j - 2];
                d -= l22 * l22 * d2;
            }
            if !(d.is_finite() && ajj.is_finite() && ajj > 0.0) {
                return None;
            }
            let d = d.max(PIVOT_FLOOR * ajj + f64::MIN_POSITIVE);
            let a2 = if j + 2 < n { self.band[j][2] } else { 0.0 };
            self.band[j] = [d, a1 / d, a2 / d];
        }
        Some(self)
    }

    pub(super) fn solve(&self, x: &mut [f64]) {
        let n = x.len();
        for j in 0..n {
            if j >= 1 {
                x[j] -= self.band[j - 1][1] * x[j - 1];
            }
            if j >= 2 {
                x[j] -= self.band[j - 2][2] * x[j - 2];
            }
        }
        for j in 0..n {
            x[j] /= self.band[j][0];
        }
        for j in (0..n).rev() {
            if j + 1 < n {
                x[j] -= self.band[j][1] * x[j + 1];
            }
            if j + 2 < n {
                x[j] -= self.band[j][2] * x[j + 2];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn banded_solve_inverts_a_pentadiagonal_matrix() {
        let n = 6;
        let mut m = Banded::from_tridiagonal(
            &[6.0, 7.0, 5.0, 8.0, 6.0, 9.0],
            &[1.0, -2.0, 0.5, 1.5, -1.0, 0.0],
        );
        m.add_outer(1, &[1.0, -0.5, 2.0], 0.7);
        m.add_outer(3, &[0.3, 1.0, -1.0], 1.3);
        let dense = |i: usize, j: usize| {
            let (i, j) = (i.min(j), i.max(j));
            if j - i > 2 {
                0.0
            } else {
                m.band[i][j - i]
            }
        };
        let a: Vec<Vec<f64>> = (0..n)
            .map(|i| (0..n).map(|j| dense(i, j)).collect())
            .collect();
        let b = [1.0, -2.0, 3.0, 0.5, 4.0, -1.0];
        let ldl = Banded {
            band: m.band.clone(),
        }
        .factor()
        .unwrap();
        let mut x = b.to_vec();
        ldl.solve(&mut x);
        for i in 0..n {
            let ax: f64 = (0..n).map(|j| a[i][j] * x[j]).sum();
            assert!((ax - b[i]).abs() < 1e-12, "row {i}: {ax} vs {}", b[i]);
        }
    }
}
