//! A symmetric banded matrix (bandwidth [`WIDTH`]), the Newton matrix of the third-order
//! interior point in the interleaved order `(b_k, a_k, y_k)` per grid point, and its `LU`
//! factors with partial pivoting, O(N) to compute and to apply.

// Kernels index several arrays by the same row; index loops say that more plainly.
#![allow(clippy::needless_range_loop)]

/// Super-diagonals kept: `b_k` couples with `a_{k+1}`, four places on.
pub(super) const WIDTH: usize = 4;

/// Rows `j` of the upper band: `band[j][d] = A_{j, j+d}`; once factored `[D_j, L_{j+1,j}, …]`.
#[derive(Clone)]
pub(super) struct Banded {
    pub(super) band: Vec<[f64; WIDTH + 1]>,
}

impl Banded {
    /// The zero matrix of dimension `n`.
    pub(super) fn zeros(n: usize) -> Self {
        Banded {
            band: vec![[0.0; WIDTH + 1]; n],
        }
    }

    /// `A_{ij} += v` for `i ≤ j ≤ i + WIDTH` (the upper triangle).
    #[inline]
    pub(super) fn add(&mut self, i: usize, j: usize, v: f64) {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        self.band[i][j - i] += v;
    }

    /// `y = A x` with the symmetric matrix.
    pub(super) fn mul(&self, x: &[f64], y: &mut [f64]) {
        let n = self.band.len();
        y.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..n {
            y[i] += self.band[i][0] * x[i];
            for d in 1..=WIDTH.min(n - 1 - i) {
                let v = self.band[i][d];
                y[i] += v * x[i + d];
                y[i + d] += v * x[i];
            }
        }
    }
}

/// The `LU` factors with partial pivoting of a [`Banded`] matrix (as LAPACK's `gbtrf`): row
/// `i` after the swaps holds columns `i − WIDTH ..= i + 2 WIDTH` (the fill of `U`). Pivoting
/// keeps it stable whatever the scaling of the Newton matrix, whose entries range from 1e−12
/// to 1e12 late in the iteration; no regularization is needed.
pub(super) struct BandLu {
    rows: Vec<[f64; LU_WIDTH]>,
    pivots: Vec<usize>,
    /// The symmetric scaling `D` factored (`D A D`): each row's largest entry about 1, since
    /// the unknowns range from `b ~ 1e−4` to `s̈ ~ 1e6` and the weights `z/s` further.
    scale: Vec<f64>,
}

/// Stored entries of a row of the factors.
const LU_WIDTH: usize = 3 * WIDTH + 1;

/// Offset of column `c` in row `i` (for `i − WIDTH ≤ c ≤ i + 2 WIDTH`).
#[inline]
fn at(i: usize, c: usize) -> usize {
    c + WIDTH - i
}

impl BandLu {
    /// Factors `m`; `None` when a pivot column is zero or not finite.
    pub(super) fn new(m: &Banded) -> Option<BandLu> {
        let n = m.band.len();
        let mut largest = vec![0.0f64; n];
        for i in 0..n {
            for d in 0..=WIDTH.min(n - 1 - i) {
                let v = m.band[i][d].abs();
                largest[i] = largest[i].max(v);
                largest[i + d] = largest[i + d].max(v);
            }
        }
        let scale: Vec<f64> = largest
            .iter()
            .map(|&v| {
                if v > 0.0 && v.is_finite() {
                    1.0 / v.sqrt()
                } else {
                    1.0
                }
            })
            .collect();
        let mut rows = vec![[0.0; LU_WIDTH]; n];
        for i in 0..n {
            for d in 0..=WIDTH.min(n - 1 - i) {
                let v = m.band[i][d] * scale[i] * scale[i + d];
                rows[i][at(i, i + d)] = v;
                rows[i + d][at(i + d, i)] = v;
            }
        }
        let mut pivots = vec![0; n];
        for j in 0..n {
            let last = (j + WIDTH).min(n - 1);
            let p = (j..=last)
                .max_by(|&a, &b| rows[a][at(a, j)].abs().total_cmp(&rows[b][at(b, j)].abs()))
                .unwrap_or(j);
            let top = (j + 2 * WIDTH).min(n - 1);
            if p != j {
                for c in j..=top {
                    let (x, y) = (rows[j][at(j, c)], rows[p][at(p, c)]);
                    rows[j][at(j, c)] = y;
                    rows[p][at(p, c)] = x;
                }
            }
            pivots[j] = p;
            let d = rows[j][at(j, j)];
            if d == 0.0 || !d.is_finite() {
                return None;
            }
            for i in j + 1..=last {
                let l = rows[i][at(i, j)] / d;
                rows[i][at(i, j)] = l;
                if l != 0.0 {
                    for c in j + 1..=top {
                        rows[i][at(i, c)] -= l * rows[j][at(j, c)];
                    }
                }
            }
        }
        Some(BandLu {
            rows,
            pivots,
            scale,
        })
    }

    /// Solves `A x = rhs` in place.
    pub(super) fn solve(&self, x: &mut [f64]) {
        let n = x.len();
        x.iter_mut().zip(&self.scale).for_each(|(v, d)| *v *= d);
        for j in 0..n {
            x.swap(j, self.pivots[j]);
            let v = x[j];
            for i in j + 1..=(j + WIDTH).min(n - 1) {
                x[i] -= self.rows[i][at(i, j)] * v;
            }
        }
        for j in (0..n).rev() {
            let mut v = x[j];
            for c in j + 1..=(j + 2 * WIDTH).min(n - 1) {
                v -= self.rows[j][at(j, c)] * x[c];
            }
            x[j] = v / self.rows[j][at(j, j)];
        }
        x.iter_mut().zip(&self.scale).for_each(|(v, d)| *v *= d);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A symmetric indefinite band (every third unknown a multiplier, as the Newton matrix)
    /// is solved to round-off, even with a zero diagonal that needs pivoting.
    #[test]
    fn lu_solves_an_indefinite_band() {
        let n = 12;
        let mut m = Banded::zeros(n);
        let mut seed = 7u64;
        let mut rand = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 33) as f64) / (1u64 << 31) as f64 - 0.5
        };
        for i in 0..n {
            let negative = i % 3 == 2;
            m.add(i, i, if negative { 0.0 } else { 4.0 + rand() });
            for d in 1..=WIDTH.min(n - 1 - i) {
                if !(negative && (i + d) % 3 == 2) {
                    m.add(i, i + d, rand());
                }
            }
        }
        let rhs: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let f = BandLu::new(&m).expect("nonsingular");
        let mut x = rhs.clone();
        f.solve(&mut x);
        let mut back = vec![0.0; n];
        m.mul(&x, &mut back);
        for i in 0..n {
            assert!(
                (back[i] - rhs[i]).abs() < 1e-12,
                "row {i}: {} vs {}",
                back[i],
                rhs[i]
            );
        }
        assert!(
            BandLu::new(&Banded::zeros(5)).is_none(),
            "a singular matrix is refused"
        );
    }
}
