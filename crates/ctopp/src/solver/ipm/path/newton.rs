//! One Newton step of the path form: residuals and the banded matrix in one pass over the rows,
//! the direction with each variation bound eliminated pair by pair, and its iterative
//! refinement on the unreduced system.

// Kernels index several arrays by the same row; index loops say that more plainly.
#![allow(clippy::needless_range_loop)]

use crate::solver::ipm::path::band::Banded;
use crate::solver::ipm::path::layout::{axpy3, dot3, PathProgram, State};

/// At most this many iterative-refinement steps per Newton solve; they stop once the
/// unreduced residual is below `REFINE_TOLERANCE` relative to the right-hand sides, or falls
/// by less than `REFINE_STALL` in a step (a factor that accurate needs no more; see
/// `band::PIVOT_FLOOR` for the one that was not).
pub(super) const REFINE_STEPS: usize = 3;
pub(super) const REFINE_STALL: f64 = 0.5;
pub(super) const REFINE_TOLERANCE: f64 = 1e-13;

impl PathProgram<'_> {
    /// In one pass over the rows: `w.rp = Gx + s − h`, `w.rd = [∇f; 0; γ₂] + Gᵀz` (from
    /// `w.grad`), `w.rc = s∘z`, `w.inv_s = 1/s`, and the Newton matrix on `Δβ` —
    /// `∇²f + Σ D aaᵀ` over the single rows, `(D₁ + D₂) g gᵀ` per two-sided row, and each
    /// pair with its `Δu` eliminated,
    /// `4 D₁D₂/(D₁ + D₂) g gᵀ` (`D = z/s`). Returns the ∞-norms of `r_p`, `r_d`, `sᵀz` and the
    /// matrix.
    pub(super) fn residuals_and_matrix(&self, st: &State, w: &mut Work) -> (f64, f64, f64, Banded) {
        let (n, uo, m) = (self.n, self.u_offset(), self.slots());
        let (singles, first) = (self.first_range_row(), self.first_pair_row());
        let (s, z) = (&st.s[..m], &st.z[..m]);
        let (rc, inv_s, d, rp) = (
            &mut w.rc[..m],
            &mut w.inv_s[..m],
            &mut w.d[..m],
            &mut w.rp[..m],
        );
        let mut sz = 0.0;
        for r in 0..m {
            rc[r] = s[r] * z[r];
            inv_s[r] = 1.0 / s[r];
            d[r] = z[r] * inv_s[r];
            sz += rc[r];
        }
        let rd = &mut w.rd;
        rd[..n].copy_from_slice(&w.grad);
        rd[n..uo].fill(0.0);
        rd[uo..].copy_from_slice(&self.u_cost);
        let mut matrix = Banded::padded(&w.h_diag, &w.h_off);
        let (x, u) = st.x.split_at(uo);
        let mut pres = 0.0f64;
        let rows = self.rows.iter().zip(&s[..singles]).zip(&z[..singles]);
        for (((row, &s), &z), (rp, &d)) in rows.zip(rp.iter_mut().zip(&d[..singles])) {
            let j = row.j as usize;
            // s = h − a·x: G = a in Gx + s = h
            *rp = dot3(&row.a, &x[j..]) + s - row.h;
            pres = pres.max(rp.abs());
            axpy3(z, &row.a, &mut rd[j..]);
            matrix.add_outer(j, &row.a, d);
        }
        let slots = s[singles..first]
            .chunks_exact(2)
            .zip(z[singles..first].chunks_exact(2))
            .zip(
                d[singles..first]
                    .chunks_exact(2)
                    .zip(rp[singles..first].chunks_exact_mut(2)),
            );
        for (range, ((s, z), (d, rp))) in self.ranges.iter().zip(slots) {
            let j = range.j as usize;
            let gb = dot3(&range.g, &x[j..]);
            rp[0] = gb + s[0] - range.h[0];
            rp[1] = -gb + s[1] - range.h[1];
            pres = pres.max(rp[0].abs()).max(rp[1].abs());
            axpy3(z[0] - z[1], &range.g, &mut rd[j..]);
            matrix.add_outer(j, &range.g, d[0] + d[1]);
        }
        let (rd_beta, rd_u) = rd.split_at_mut(uo);
        let slots = s[first..]
            .chunks_exact(2)
            .zip(z[first..].chunks_exact(2))
            .zip(
                d[first..]
                    .chunks_exact(2)
                    .zip(rp[first..].chunks_exact_mut(2)),
            );
        let pairs = self.pairs.iter().zip(u).zip(rd_u);
        for (((pair, &u), rd_u), ((s, z), (d, rp))) in pairs.zip(slots) {
            let j = pair.j as usize;
            let (gb, au) = (dot3(&pair.g, &x[j..]), pair.a_u * u);
            rp[0] = gb + au + s[0] - pair.h[0];
            rp[1] = -gb + au + s[1] - pair.h[1];
            pres = pres.max(rp[0].abs()).max(rp[1].abs());
            axpy3(z[0] - z[1], &pair.g, &mut rd_beta[j..]);
            *rd_u += pair.a_u * (z[0] + z[1]);
            matrix.add_outer(j, &pair.g, 4.0 * d[0] * d[1] / (d[0] + d[1]));
        }
        let dres = w.rd.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        (pres, dres, sz, matrix)
    }

    /// The Newton direction for the residuals in `w` and the complementarity right-hand side
    /// `w.rc − shift`; with `refine`, refined on the unreduced system (the reduction multiplies
    /// rounding by `z/s`, huge on active rows).
    pub(super) fn direction(
        &self,
        st: &State,
        band: &Banded,
        refine: bool,
        shift: f64,
        w: &mut Work,
    ) {
        let (n, uo, first) = (self.n, self.u_offset(), self.first_pair_row());
        let singles = self.first_range_row();
        let m = self.slots();
        let scaling = (&w.d[..], &w.inv_s[..]);
        self.newton(
            band, &w.rd, &w.rp, &w.rc, shift, scaling, &mut w.dx, &mut w.ds, &mut w.dz,
        );
        if !refine {
            return;
        }
        let inf = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let scale = [1.0 + inf(&w.rd), 1.0 + inf(&w.rp), 1.0 + inf(&w.rc) + shift];
        let mut last = f64::INFINITY;
        for _ in 0..REFINE_STEPS {
            // −e = the system applied to the direction minus the right-hand sides
            let (ed, ep, ec) = (&mut w.ed, &mut w.ep, &mut w.ec);
            let dx = &w.dx;
            for j in 0..n {
                let mut hx = w.h_diag[j] * dx[j];
                if j > 0 {
                    hx += w.h_off[j - 1] * dx[j - 1];
                }
                if j + 1 < n {
                    hx += w.h_off[j] * dx[j + 1];
                }
                ed[j] = w.rd[j] + hx;
            }
            ed[n..].copy_from_slice(&w.rd[n..]);
            for (r, row) in self.rows.iter().enumerate() {
                let j = row.j as usize;
                axpy3(w.dz[r], &row.a, &mut ed[j..]);
                ep[r] = w.rp[r] + dot3(&row.a, &dx[j..]) + w.ds[r];
            }
            for (q, range) in self.ranges.iter().enumerate() {
                let (r, j) = (singles + 2 * q, range.j as usize);
                axpy3(w.dz[r] - w.dz[r + 1], &range.g, &mut ed[j..]);
                let gdx = dot3(&range.g, &dx[j..]);
                ep[r] = w.rp[r] + gdx + w.ds[r];
                ep[r + 1] = w.rp[r + 1] - gdx + w.ds[r + 1];
            }
            for (p, pair) in self.pairs.iter().enumerate() {
                let (r, j) = (first + 2 * p, pair.j as usize);
                let (dz1, dz2) = (w.dz[r], w.dz[r + 1]);
                axpy3(dz1 - dz2, &pair.g, &mut ed[j..]);
                ed[uo + p] += pair.a_u * (dz1 + dz2);
                let (gdx, au) = (dot3(&pair.g, &dx[j..]), pair.a_u * dx[uo + p]);
                ep[r] = w.rp[r] + gdx + au + w.ds[r];
                ep[r + 1] = w.rp[r + 1] - gdx + au + w.ds[r + 1];
            }
            for r in 0..m {
                ec[r] = w.rc[r] - shift + st.z[r] * w.ds[r] + st.s[r] * w.dz[r];
            }
            let err = (inf(ed) / scale[0])
                .max(inf(ep) / scale[1])
                .max(inf(ec) / scale[2]);
            if err <= REFINE_TOLERANCE || err >= REFINE_STALL * last {
                break;
            }
            last = err;
            let (mut cx, mut cs, mut cz) = (
                std::mem::take(&mut w.cx),
                std::mem::take(&mut w.cs),
                std::mem::take(&mut w.cz),
            );
            let scaling = (&w.d[..], &w.inv_s[..]);
            self.newton(
                band, &w.ed, &w.ep, &w.ec, 0.0, scaling, &mut cx, &mut cs, &mut cz,
            );
            for (d, c) in w.dx.iter_mut().zip(&cx) {
                *d += c;
            }
            for r in 0..m {
                w.ds[r] += cs[r];
                w.dz[r] += cz[r];
            }
            (w.cx, w.cs, w.cz) = (cx, cs, cz);
        }
    }

    /// Solves `H Δx + GᵀΔz = −r_d`, `GΔx + Δs = −r_p`, `ZΔs + SΔz = −(r_c − shift)` (`H` = `∇²f`
    /// on `β`, 0 on `u`; `G = a` per row, `D = z/s`, `t = D r_p − r_c/s`): the right-hand side
    /// `−r_d − Gᵀt`, each `Δu` eliminated from its pair, the banded solve for `Δβ`, then
    /// `Δu`, `Δz = D GΔx + t`, `Δs = −r_p − GΔx`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn newton(
        &self,
        band: &Banded,
        rd: &[f64],
        rp: &[f64],
        rc: &[f64],
        shift: f64,
        scaling: (&[f64], &[f64]),
        dx: &mut [f64],
        ds: &mut [f64],
        dz: &mut [f64],
    ) {
        let (uo, first, m) = (self.u_offset(), self.first_pair_row(), self.slots());
        let singles = self.first_range_row();
        let (d, inv_s) = (&scaling.0[..m], &scaling.1[..m]);
        let (rp, rc, ds, dz) = (&rp[..m], &rc[..m], &mut ds[..m], &mut dz[..m]);
        for (d, r) in dx.iter_mut().zip(rd) {
            *d = -r;
        }
        // t, kept in dz until Δx is known
        for r in 0..m {
            dz[r] = d[r] * rp[r] - (rc[r] - shift) * inv_s[r];
        }
        let rows = &self.rows[..singles];
        for (row, &t) in rows.iter().zip(&dz[..singles]) {
            axpy3(-t, &row.a, &mut dx[row.j as usize..]);
        }
        // a two-sided row: rows g and −g
        for (range, t) in self.ranges.iter().zip(dz[singles..first].chunks_exact(2)) {
            axpy3(t[1] - t[0], &range.g, &mut dx[range.j as usize..]);
        }
        // pair (D₁, D₂), rows (g, α) and (−g, α): M_uu = α²(D₁ + D₂), M_βu = α(D₁ − D₂) g;
        // the right-hand side of Δu is complete once its pair is read, so it is eliminated
        // in the same pass
        let (t_pairs, d_pairs) = (&dz[first..], &d[first..]);
        let pairs = self
            .pairs
            .iter()
            .zip(t_pairs.chunks_exact(2).zip(d_pairs.chunks_exact(2)));
        let (dx_beta, rhs_u) = dx.split_at_mut(uo);
        for ((pair, (t, d)), rhs_u) in pairs.zip(rhs_u) {
            // (t₁ − t₂) + M_βu/M_uu·(r_u − α(t₁ + t₂)), with t₁, t₂ huge and opposite on an
            // active pair combined first: (2(D₂t₁ − D₁t₂) + (D₁ − D₂) r_u/α) / (D₁ + D₂)
            let (a, sum) = (pair.a_u, d[0] + d[1]);
            let coef = (2.0 * (d[1] * t[0] - d[0] * t[1]) + (d[0] - d[1]) * *rhs_u / a) / sum;
            *rhs_u -= a * (t[0] + t[1]);
            axpy3(-coef, &pair.g, &mut dx_beta[pair.j as usize..]);
        }
        band.solve(&mut dx[..uo]);
        for (r, row) in rows.iter().enumerate() {
            let gdx = dot3(&row.a, &dx[row.j as usize..]);
            dz[r] += d[r] * gdx;
            ds[r] = -rp[r] - gdx;
        }
        let slots = dz[singles..first]
            .chunks_exact_mut(2)
            .zip(ds[singles..first].chunks_exact_mut(2))
            .zip(
                d[singles..first]
                    .chunks_exact(2)
                    .zip(rp[singles..first].chunks_exact(2)),
            );
        for (range, ((dz, ds), (d, rp))) in self.ranges.iter().zip(slots) {
            let gdx = dot3(&range.g, &dx[range.j as usize..]);
            dz[0] += d[0] * gdx;
            ds[0] = -rp[0] - gdx;
            dz[1] -= d[1] * gdx;
            ds[1] = -rp[1] + gdx;
        }
        let (dx_beta, du) = dx.split_at_mut(uo);
        let slots = dz[first..]
            .chunks_exact_mut(2)
            .zip(ds[first..].chunks_exact_mut(2))
            .zip(d[first..].chunks_exact(2).zip(rp[first..].chunks_exact(2)));
        for ((pair, du), ((dz, ds), (d, rp))) in self.pairs.iter().zip(du).zip(slots) {
            let (a, sum) = (pair.a_u, d[0] + d[1]);
            let g_dx = dot3(&pair.g, &dx_beta[pair.j as usize..]);
            let r_u = *du / a;
            *du = (r_u - (d[0] - d[1]) * g_dx) / (a * sum);
            // ±gΔβ + αΔu in closed form: on an active pair the sum cancels, and D = z/s
            // (huge there) would multiply its rounding into Δz
            let gdx = [
                (2.0 * d[1] * g_dx + r_u) / sum,
                (-2.0 * d[0] * g_dx + r_u) / sum,
            ];
            for k in 0..2 {
                dz[k] += d[k] * gdx[k];
                ds[k] = -rp[k] - gdx[k];
            }
        }
    }
}

/// Scratch of the iteration (`n` entries of `β` and two of padding, `n_u` of `u`, `m` rows).
pub(super) struct Work {
    /// `∇f` and `∇²f` (tridiagonal) on `β`.
    pub(super) grad: Vec<f64>,
    pub(super) h_diag: Vec<f64>,
    pub(super) h_off: Vec<f64>,
    /// `1/s` and `D = z/s` at the iterate.
    pub(super) inv_s: Vec<f64>,
    pub(super) d: Vec<f64>,
    pub(super) rd: Vec<f64>,
    pub(super) rp: Vec<f64>,
    pub(super) rc: Vec<f64>,
    pub(super) dx: Vec<f64>,
    pub(super) ds: Vec<f64>,
    pub(super) dz: Vec<f64>,
    /// Refinement residuals and correction.
    pub(super) ed: Vec<f64>,
    pub(super) ep: Vec<f64>,
    pub(super) ec: Vec<f64>,
    pub(super) cx: Vec<f64>,
    pub(super) cs: Vec<f64>,
    pub(super) cz: Vec<f64>,
}

impl Work {
    /// Frees the vectors (they are all rewritten each iteration).
    pub(super) fn release(&mut self) {
        *self = Work::new(0, 0, 0);
    }

    pub(super) fn new(n: usize, n_u: usize, m: usize) -> Self {
        let (vn, vx, vm) = (|| vec![0.0; n], || vec![0.0; n + 2 + n_u], || vec![0.0; m]);
        Work {
            grad: vn(),
            h_diag: vn(),
            h_off: vn(),
            inv_s: vm(),
            d: vm(),
            rd: vx(),
            rp: vm(),
            rc: vm(),
            dx: vx(),
            ds: vm(),
            dz: vm(),
            ed: vx(),
            ep: vm(),
            ec: vm(),
            cx: vx(),
            cs: vm(),
            cz: vm(),
        }
    }
}
