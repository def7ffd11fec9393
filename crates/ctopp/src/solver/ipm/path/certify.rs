//! The certificate of a path-form answer on the conic program itself: the conic primal rebuilt
//! from `β` (cones tight), the conic dual from the row multipliers, each cone's multiplier from
//! the stationarity of its own variables.

// Kernels index several arrays by the same row; index loops say that more plainly.
#![allow(clippy::needless_range_loop)]

use crate::solver::ipm::kkt::Csr;
use crate::solver::ipm::path::layout::{PathProgram, State, NONE};
use crate::solver::socp::ConicProgram;

impl PathProgram<'_> {
    /// The conic program's primal–dual pair from the path-form solution: `x` with the cones
    /// tight, `s = b − Ax`, `z` = the row multipliers on the nonnegative block and, on each
    /// cone, `θ J s` (complementary to its slack on the boundary) with `θ` from the
    /// stationarity of the cone's own variables.
    pub(super) fn conic_pair(
        &self,
        program: &ConicProgram,
        rows: &Csr,
        st: &State,
    ) -> Option<(Vec<f64>, Vec<f64>, Vec<f64>)> {
        let form = self.form;
        let nb = self.n;
        let mut x = vec![0.0; program.n_vars];
        x[..nb].copy_from_slice(&st.x[..nb]);
        let u = form.variation_start..form.variation_start + form.variation_count;
        x[u].copy_from_slice(&st.x[self.u_offset()..]);
        for k in 1..form.intervals {
            x[form.gamma(k)] = st.x[k - 1].max(0.0).sqrt();
        }
        let gamma = |k: usize| self.beta(&st.x, k).max(0.0).sqrt();
        for k in 0..form.intervals {
            let eps = (form.root[k] * gamma(k) + form.root[k + 1] * gamma(k + 1)) / form.e_ref[k];
            let mut e = form.unit;
            for t in &form.torque[k * form.dof..(k + 1) * form.dof] {
                let tau = t[0] * self.beta(&st.x, k) + t[1] * self.beta(&st.x, k + 1) + t[2];
                e += form.energy * tau * tau;
            }
            x[form.nu(k)] = e / eps;
        }
        let m = program.b.len();
        let mut s = program.b.clone();
        for r in 0..m {
            for p in rows.rowptr[r]..rows.rowptr[r + 1] {
                s[r] -= rows.nzval[p] * x[rows.colval[p]];
            }
        }
        let mut z = vec![0.0; m];
        for (&o, &zr) in self.origin.iter().zip(&st.z) {
            if o != NONE {
                z[o as usize] = zr;
            }
        }
        cone_multipliers(program, rows, nb, &s, &mut z)?;
        Some((x, s, z))
    }
}

/// Sets each second-order cone's `z = θ J s` so that `(Aᵀz + q)_j = 0` on the columns past
/// `first_free` (the cones' own variables), peeling columns touched by one unknown cone.
fn cone_multipliers(
    program: &ConicProgram,
    rows: &Csr,
    first_free: usize,
    s: &[f64],
    z: &mut [f64],
) -> Option<()> {
    use clarabel::solver::SupportedConeT;
    let n = program.n_vars;
    // known part of Aᵀz + q
    let mut known = program.q.clone();
    for r in 0..z.len() {
        if z[r] != 0.0 {
            for p in rows.rowptr[r]..rows.rowptr[r + 1] {
                known[rows.colval[p]] += rows.nzval[p] * z[r];
            }
        }
    }
    // per cone: its first row and dimension, and c = Aᵢᵀ J sᵢ as (column, value), flat
    let mut cones: Vec<(usize, usize)> = Vec::new();
    let (mut c_ptr, mut c_col, mut c_val) = (vec![0usize], Vec::new(), Vec::new());
    let mut start = 0;
    for cone in &program.cones {
        match cone {
            SupportedConeT::NonnegativeConeT(d) => start += d,
            SupportedConeT::SecondOrderConeT(d) => {
                let first = c_col.len();
                for r in start..start + d {
                    let js = if r == start { s[r] } else { -s[r] };
                    for p in rows.rowptr[r]..rows.rowptr[r + 1] {
                        let (j, v) = (rows.colval[p], rows.nzval[p] * js);
                        match c_col[first..].iter().position(|&c| c == j) {
                            Some(e) => c_val[first + e] += v,
                            None => {
                                c_col.push(j);
                                c_val.push(v);
                            }
                        }
                    }
                }
                c_ptr.push(c_col.len());
                cones.push((start, *d));
                start += d;
            }
            _ => return None,
        }
    }
    let entries = |i: usize| (c_ptr[i]..c_ptr[i + 1]).map(|e| (c_col[e], c_val[e]));
    // columns ≥ first_free: the cones touching them, compressed by column
    let mut t_ptr = vec![0usize; n + 1];
    for i in 0..cones.len() {
        for (j, v) in entries(i) {
            if j >= first_free && v != 0.0 {
                t_ptr[j + 1] += 1;
            }
        }
    }
    for j in 0..n {
        t_ptr[j + 1] += t_ptr[j];
    }
    let mut next = t_ptr.clone();
    let mut t_cone = vec![0usize; t_ptr[n]];
    for i in 0..cones.len() {
        for (j, v) in entries(i) {
            if j >= first_free && v != 0.0 {
                t_cone[next[j]] = i;
                next[j] += 1;
            }
        }
    }
    let mut unknown: Vec<usize> = (0..n).map(|j| t_ptr[j + 1] - t_ptr[j]).collect();
    let mut theta: Vec<Option<f64>> = vec![None; cones.len()];
    let mut queue: Vec<usize> = (first_free..n).filter(|&j| unknown[j] == 1).collect();
    while let Some(j) = queue.pop() {
        let Some(&i) = t_cone[t_ptr[j]..t_ptr[j + 1]]
            .iter()
            .find(|&&i| theta[i].is_none())
        else {
            continue;
        };
        let cij = entries(i).find(|e| e.0 == j).map_or(0.0, |e| e.1);
        if cij == 0.0 {
            return None;
        }
        let t = (-known[j] / cij).max(0.0);
        theta[i] = Some(t);
        for (jj, v) in entries(i) {
            known[jj] += t * v;
            if jj >= first_free && v != 0.0 {
                unknown[jj] -= 1;
                if unknown[jj] == 1 {
                    queue.push(jj);
                }
            }
        }
    }
    for (i, &(start, d)) in cones.iter().enumerate() {
        let t = theta[i]?;
        for r in start..start + d {
            z[r] = t * if r == start { s[r] } else { -s[r] };
        }
    }
    Some(())
}
