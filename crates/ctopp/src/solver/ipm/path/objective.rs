//! The path form's objective `f(β)` with its gradient and tridiagonal Hessian (formulation §2.5).

// Kernels index several arrays by the same row; index loops say that more plainly.
#![allow(clippy::needless_range_loop)]

use crate::solver::ipm::path::layout::PathProgram;

impl PathProgram<'_> {
    /// `f`, its gradient and its tridiagonal Hessian (`diag`, `off[j]` = entry `(j, j+1)`);
    /// `None` outside the domain.
    pub(super) fn objective(
        &self,
        x: &[f64],
        grad: &mut [f64],
        diag: &mut [f64],
        off: &mut [f64],
    ) -> Option<f64> {
        grad.iter_mut().for_each(|v| *v = 0.0);
        diag.iter_mut().for_each(|v| *v = 0.0);
        off.iter_mut().for_each(|v| *v = 0.0);
        let f = self.form;
        let mut total = 0.0;
        for k in 0..f.intervals {
            let (b0, b1) = (self.beta(x, k), self.beta(x, k + 1));
            if !(b0 >= 0.0 && b1 >= 0.0) {
                return None;
            }
            let (r0, r1) = (f.root[k], f.root[k + 1]);
            let (q0, q1) = (b0.sqrt(), b1.sqrt());
            let d = r0 * q0 + r1 * q1;
            if d.is_nan() || d <= 0.0 {
                return None;
            }
            // ∂D/∂β and ∂²D/∂β² (no cross term); only for free β (q > 0 there)
            let free = [k > 0, k + 1 < f.intervals];
            let dd = [
                if free[0] { 0.5 * r0 / q0 } else { 0.0 },
                if free[1] { 0.5 * r1 / q1 } else { 0.0 },
            ];
            let d2 = [
                if free[0] { -0.25 * r0 / (q0 * b0) } else { 0.0 },
                if free[1] { -0.25 * r1 / (q1 * b1) } else { 0.0 },
            ];
            // E = (1 + γ₁‖τ̃‖²)/W, ∇E, ∇²E (socp.rs: `unit` = 1/W, `energy` = γ₁/W)
            let (mut e, mut de, mut d2e) = (f.unit, [0.0; 2], [0.0; 3]);
            if f.energy > 0.0 {
                for t in &f.torque[k * f.dof..(k + 1) * f.dof] {
                    let tau = t[0] * b0 + t[1] * b1 + t[2];
                    e += f.energy * tau * tau;
                    de[0] += 2.0 * f.energy * tau * t[0];
                    de[1] += 2.0 * f.energy * tau * t[1];
                    d2e[0] += 2.0 * f.energy * t[0] * t[0];
                    d2e[1] += 2.0 * f.energy * t[0] * t[1];
                    d2e[2] += 2.0 * f.energy * t[1] * t[1];
                }
            }
            let c = f.two_ds[k];
            total += c * e / d;
            // f_k = c E / D
            let g = [
                c * (de[0] / d - e * dd[0] / (d * d)),
                c * (de[1] / d - e * dd[1] / (d * d)),
            ];
            let hess = |p: usize, q: usize, e2: f64| {
                let d2pq = if p == q { d2[p] } else { 0.0 };
                c * (e2 / d - (de[p] * dd[q] + dd[p] * de[q]) / (d * d) - e * d2pq / (d * d)
                    + 2.0 * e * dd[p] * dd[q] / (d * d * d))
            };
            let h00 = hess(0, 0, d2e[0]);
            let h01 = hess(0, 1, d2e[1]);
            let h11 = hess(1, 1, d2e[2]);
            if free[0] {
                grad[k - 1] += g[0];
                diag[k - 1] += h00;
            }
            if free[1] {
                grad[k] += g[1];
                diag[k] += h11;
            }
            if free[0] && free[1] {
                off[k - 1] += h01;
            }
        }
        Some(total)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::socp::PathForm;

    /// A path form of 5 intervals, 2 joints, rest at the start, moving at the end.
    fn form() -> PathForm {
        PathForm {
            intervals: 5,
            nonneg: 0,
            two_ds: vec![0.4, 0.3, 0.5, 0.4, 0.2],
            root: vec![0.0, 1.1, 0.9, 1.3, 0.7, 0.5],
            e_ref: vec![1.0; 5],
            unit: 0.8,
            energy: 0.7,
            dof: 2,
            variation_start: 0,
            variation_count: 0,
            torque: (0..10)
                .map(|i| {
                    let f = i as f64;
                    [0.3 - 0.05 * f, 0.1 * f - 0.2, 0.05 * f]
                })
                .collect(),
        }
    }

    #[test]
    fn gradient_and_hessian_match_finite_differences() {
        let form = form();
        let path = PathProgram {
            form: &form,
            rows: Vec::new(),
            ranges: Vec::new(),
            pairs: Vec::new(),
            origin: Vec::new(),
            u_cost: Vec::new(),
            n: 4,
        };
        let x = vec![0.8, 1.3, 0.6, 1.1];
        let (mut g, mut d, mut o) = (vec![0.0; 4], vec![0.0; 4], vec![0.0; 4]);
        path.objective(&x, &mut g, &mut d, &mut o).unwrap();
        let h = 1e-6;
        let eval = |x: &[f64]| {
            let (mut g, mut d, mut o) = (vec![0.0; 4], vec![0.0; 4], vec![0.0; 4]);
            let f = path.objective(x, &mut g, &mut d, &mut o).unwrap();
            (f, g)
        };
        for j in 0..4 {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[j] += h;
            xm[j] -= h;
            let ((fp, gp), (fm, gm)) = (eval(&xp), eval(&xm));
            let fd = (fp - fm) / (2.0 * h);
            assert!((fd - g[j]).abs() < 1e-7, "∂f/∂β{j}: {fd} vs {}", g[j]);
            let hjj = (gp[j] - gm[j]) / (2.0 * h);
            assert!((hjj - d[j]).abs() < 1e-6, "H{j}{j}: {hjj} vs {}", d[j]);
            if j + 1 < 4 {
                let hj1 = (gp[j + 1] - gm[j + 1]) / (2.0 * h);
                assert!(
                    (hj1 - o[j]).abs() < 1e-6,
                    "H{j}{}: {hj1} vs {}",
                    j + 1,
                    o[j]
                );
            }
        }
    }
}
