//! The state of the interior point, its residuals and one Newton step, solved through the
//! banded matrix of [`Banded`].
//!
//! With `gᵢ(x) + sᵢ = 0`, `s, z ≥ 0`, the relations `A x = 0` (multipliers `y`) and the
//! complementarity target `s∘z = σμ`, eliminating `Δs` and `Δz` leaves
//! `[H + ∇gᵀ(Z/S)∇g  Aᵀ; A  0] [Δx; Δy] = r`, with `H = ∇²f + Σ zᵢ∇²gᵢ`. Every term lives on
//! one interval's `(b_k, a_k, b_{k+1}, a_{k+1})`, and with the unknowns interleaved as
//! `(b_k, a_k, y_k)` the matrix has bandwidth 4: each step is O(N) (banded `LU`).

// Kernels index several arrays by the same row; index loops say that more plainly.
#![allow(clippy::needless_range_loop)]

use crate::solver::third_order_ipm::band::{BandLu, Banded};
use crate::solver::third_order_ipm::objective::derivatives;
use crate::solver::third_order_ipm::program::{Local, Program};

/// Refinement steps of each solve.
const REFINE_STEPS: usize = 2;

/// One side of a linear row: `sign (c·x − bound) ≤ 0`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Side {
    pub(super) row: usize,
    pub(super) sign: f64,
    pub(super) bound: f64,
}

/// The sides of every linear row with a finite bound.
pub(super) fn sides(program: &Program) -> Vec<Side> {
    let mut out = Vec::with_capacity(2 * program.linear.len());
    for (row, r) in program.linear.iter().enumerate() {
        if r.hi.is_finite() {
            out.push(Side {
                row,
                sign: 1.0,
                bound: r.hi,
            });
        }
        if r.lo.is_finite() {
            out.push(Side {
                row,
                sign: -1.0,
                bound: r.lo,
            });
        }
    }
    out
}

/// The primal–dual iterate: `x = (b_k, a_k)` scaled, relation multipliers `y`, slacks and
/// multipliers of the linear sides and of the quadratic rows.
#[derive(Debug, Clone)]
pub(super) struct State {
    pub(super) x: Vec<f64>,
    pub(super) y: Vec<f64>,
    pub(super) s: Vec<f64>,
    pub(super) z: Vec<f64>,
    pub(super) sq: Vec<f64>,
    pub(super) zq: Vec<f64>,
}

/// The four local variables of interval `k`.
#[inline]
pub(super) fn local(x: &[f64], k: usize) -> Local {
    [x[2 * k], x[2 * k + 1], x[2 * k + 2], x[2 * k + 3]]
}

#[inline]
fn dot4(a: &Local, b: &Local) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// Row values and gradients at `x`, the objective's value, and the residuals.
pub(super) struct Eval {
    /// `g` per linear side.
    pub(super) g: Vec<f64>,
    /// `t = e·x + e₀` and `g` per quadratic row.
    pub(super) tq: Vec<f64>,
    pub(super) gq: Vec<f64>,
    pub(super) f: f64,
    /// The largest size of the terms summed in each component of the dual residual (`∇f`,
    /// `Aᵀy`, each row's `zᵢ∇gᵢ`): the scale its round-off is relative to.
    pub(super) terms: Vec<f64>,
    /// Dual residual `∇f + Aᵀy + ∇gᵀz` (zero at fixed variables), relations `A x`.
    pub(super) rd: Vec<f64>,
    pub(super) rp: Vec<f64>,
}

impl Eval {
    /// Everything at `st`; `None` outside the objective's domain.
    pub(super) fn at(p: &Program, sides: &[Side], st: &State) -> Option<Eval> {
        let x = &st.x;
        let v: Vec<f64> = p
            .linear
            .iter()
            .map(|r| dot4(&r.c, &local(x, r.k)))
            .collect();
        let g: Vec<f64> = sides
            .iter()
            .map(|s| s.sign * (v[s.row] - s.bound))
            .collect();
        let mut tq = Vec::with_capacity(p.quadratic.len());
        let mut gq = Vec::with_capacity(p.quadratic.len());
        for q in &p.quadratic {
            let xl = local(x, q.k);
            let t = dot4(&q.e, &xl) + q.e0;
            tq.push(t);
            gq.push(t * t + dot4(&q.c, &xl) + q.d);
        }
        let mut rd = vec![0.0; x.len()];
        let mut f = 0.0;
        let mut grad_f = vec![0.0; x.len()];
        for term in &p.terms {
            let d = derivatives(term, &local(x, term.k))?;
            f += d.value;
            for j in 0..4 {
                grad_f[2 * term.k + j] += d.grad[j];
            }
        }
        rd.copy_from_slice(&grad_f);
        let mut terms: Vec<f64> = grad_f.iter().map(|g| g.abs()).collect();
        let mut add = |v: usize, x: f64| {
            rd[v] += x;
            terms[v] = terms[v].max(x.abs());
        };
        for (k, a) in p.relations.iter().enumerate() {
            for j in 0..4 {
                add(2 * k + j, a[j] * st.y[k]);
            }
        }
        for (side, z) in sides.iter().zip(&st.z) {
            let r = &p.linear[side.row];
            for j in 0..4 {
                add(2 * r.k + j, side.sign * z * r.c[j]);
            }
        }
        for ((q, t), z) in p.quadratic.iter().zip(&tq).zip(&st.zq) {
            for j in 0..4 {
                add(2 * q.k + j, z * (2.0 * t * q.e[j] + q.c[j]));
            }
        }
        for (r, fixed) in rd.iter_mut().zip(&p.fixed) {
            if fixed.is_some() {
                *r = 0.0;
            }
        }
        let rp = p
            .relations
            .iter()
            .enumerate()
            .map(|(k, a)| dot4(a, &local(x, k)))
            .collect();
        Some(Eval {
            g,
            tq,
            gq,
            f,
            terms,
            rd,
            rp,
        })
    }
}

/// Position of variable `v = 2p + t` (`t` = 0 for `b`, 1 for `a`) in the interleaved order.
#[inline]
fn pos(v: usize) -> usize {
    3 * (v / 2) + v % 2
}

/// The factored Newton matrix of one iteration, and the unregularized one for refinement.
pub(super) struct Kkt {
    exact: Banded,
    factor: BandLu,
}

/// A direction.
pub(super) struct Step {
    pub(super) x: Vec<f64>,
    pub(super) y: Vec<f64>,
    pub(super) s: Vec<f64>,
    pub(super) z: Vec<f64>,
    pub(super) sq: Vec<f64>,
    pub(super) zq: Vec<f64>,
}

impl Kkt {
    /// Builds and factors the matrix at `st`; `None` when it is singular.
    /// `proximal` is added to the primal diagonal.
    pub(super) fn new(
        p: &Program,
        sides: &[Side],
        st: &State,
        ev: &Eval,
        proximal: f64,
    ) -> Option<Kkt> {
        let nv = p.fixed.len();

        let dim = 3 * (p.n + 1);
        let mut blocks = vec![[[0.0f64; 4]; 4]; p.n];
        for term in &p.terms {
            let d = derivatives(term, &local(&st.x, term.k))?;
            add_upper(&mut blocks[term.k], &d.hess, 1.0);
        }
        let ws: Vec<f64> = st.s.iter().zip(&st.z).map(|(s, z)| z / s).collect();
        let mut row_w = vec![0.0; p.linear.len()];
        for (side, w) in sides.iter().zip(&ws) {
            row_w[side.row] += w;
        }
        for (r, w) in p.linear.iter().zip(&row_w) {
            add_outer(&mut blocks[r.k], &r.c, *w);
        }
        let wq: Vec<f64> = st.sq.iter().zip(&st.zq).map(|(s, z)| z / s).collect();
        for (i, q) in p.quadratic.iter().enumerate() {
            add_outer(&mut blocks[q.k], &q.e, 2.0 * st.zq[i]);
            let grad = grad_q(&q.e, &q.c, ev.tq[i]);
            add_outer(&mut blocks[q.k], &grad, wq[i]);
        }
        let mut m = Banded::zeros(dim);
        for (k, b) in blocks.iter().enumerate() {
            for i in 0..4 {
                for j in i..4 {
                    let (vi, vj) = (2 * k + i, 2 * k + j);
                    if p.fixed[vi].is_none() && p.fixed[vj].is_none() {
                        m.add(pos(vi), pos(vj), b[i][j]);
                    }
                }
            }
        }
        for (k, a) in p.relations.iter().enumerate() {
            for j in 0..4 {
                if p.fixed[2 * k + j].is_none() && a[j] != 0.0 {
                    m.add(pos(2 * k + j), 3 * k + 2, a[j]);
                }
            }
        }
        for v in 0..nv {
            if p.fixed[v].is_some() {
                m.add(pos(v), pos(v), 1.0);
            }
        }
        // the padding multiplier of the last point
        m.add(dim - 1, dim - 1, -1.0);
        // a proximal term (see `PROXIMAL` in the module `mod`)
        for (j, row) in m.band.iter_mut().enumerate() {
            if j % 3 != 2 {
                row[0] += proximal;
            }
        }
        let factor = BandLu::new(&m)?;
        Some(Kkt { exact: m, factor })
    }

    /// The direction for the complementarity residuals `rc` (sides) and `rcq` (quadratic
    /// rows): `z Δs + s Δz = −rc`.
    pub(super) fn direction(
        &self,
        p: &Program,
        sides: &[Side],
        st: &State,
        ev: &Eval,
        (rc, rcq): (&[f64], &[f64]),
    ) -> Step {
        let dim = 3 * (p.n + 1);
        // t = (−rc + z r_g)/s, r_g = g + s
        let t: Vec<f64> = (0..sides.len())
            .map(|i| (-rc[i] + st.z[i] * (ev.g[i] + st.s[i])) / st.s[i])
            .collect();
        let tq: Vec<f64> = (0..p.quadratic.len())
            .map(|i| (-rcq[i] + st.zq[i] * (ev.gq[i] + st.sq[i])) / st.sq[i])
            .collect();
        let mut rhs = vec![0.0; dim];
        for v in 0..p.fixed.len() {
            rhs[pos(v)] = -ev.rd[v];
        }
        for (side, ti) in sides.iter().zip(&t) {
            let r = &p.linear[side.row];
            for j in 0..4 {
                rhs[pos(2 * r.k + j)] -= side.sign * ti * r.c[j];
            }
        }
        for (i, q) in p.quadratic.iter().enumerate() {
            let grad = grad_q(&q.e, &q.c, ev.tq[i]);
            for j in 0..4 {
                rhs[pos(2 * q.k + j)] -= tq[i] * grad[j];
            }
        }
        for v in 0..p.fixed.len() {
            if p.fixed[v].is_some() {
                rhs[pos(v)] = 0.0;
            }
        }
        for (k, r) in ev.rp.iter().enumerate() {
            rhs[3 * k + 2] = -r;
        }
        let sol = self.refined(&rhs);
        let dx: Vec<f64> = (0..p.fixed.len()).map(|v| sol[pos(v)]).collect();
        let dy: Vec<f64> = (0..p.n).map(|k| sol[3 * k + 2]).collect();
        // Δs = −r_g − ∇g Δx, Δz = (−rc − z Δs)/s
        let mut ds = vec![0.0; sides.len()];
        let mut dz = vec![0.0; sides.len()];
        for (i, side) in sides.iter().enumerate() {
            let r = &p.linear[side.row];
            let dv = dot4(&r.c, &local(&dx, r.k));
            ds[i] = -(ev.g[i] + st.s[i]) - side.sign * dv;
            dz[i] = (-rc[i] - st.z[i] * ds[i]) / st.s[i];
        }
        let mut dsq = vec![0.0; p.quadratic.len()];
        let mut dzq = vec![0.0; p.quadratic.len()];
        for (i, q) in p.quadratic.iter().enumerate() {
            let grad = grad_q(&q.e, &q.c, ev.tq[i]);
            dsq[i] = -(ev.gq[i] + st.sq[i]) - dot4(&grad, &local(&dx, q.k));
            dzq[i] = (-rcq[i] - st.zq[i] * dsq[i]) / st.sq[i];
        }
        Step {
            x: dx,
            y: dy,
            s: ds,
            z: dz,
            sq: dsq,
            zq: dzq,
        }
    }

    /// Solves with the factors, refined.
    fn refined(&self, rhs: &[f64]) -> Vec<f64> {
        let mut sol = rhs.to_vec();
        self.factor.solve(&mut sol);
        let mut back = vec![0.0; rhs.len()];
        for _ in 0..REFINE_STEPS {
            self.exact.mul(&sol, &mut back);
            let mut r: Vec<f64> = rhs.iter().zip(&back).map(|(a, b)| a - b).collect();
            let size = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let scale = rhs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if size <= 1e-15 * scale.max(f64::MIN_POSITIVE) {
                break;
            }
            self.factor.solve(&mut r);
            sol.iter_mut().zip(&r).for_each(|(s, c)| *s += c);
        }
        sol
    }
}

/// `∇g = 2 t e + c` of a quadratic row.
#[inline]
pub(super) fn grad_q(e: &Local, c: &Local, t: f64) -> Local {
    [
        2.0 * t * e[0] + c[0],
        2.0 * t * e[1] + c[1],
        2.0 * t * e[2] + c[2],
        2.0 * t * e[3] + c[3],
    ]
}

/// `B += w a aᵀ` (upper triangle).
#[inline]
fn add_outer(b: &mut [[f64; 4]; 4], a: &Local, w: f64) {
    for i in 0..4 {
        let wa = w * a[i];
        for j in i..4 {
            b[i][j] += wa * a[j];
        }
    }
}

/// `B += f H` (upper triangle).
fn add_upper(b: &mut [[f64; 4]; 4], h: &[[f64; 4]; 4], f: f64) {
    for i in 0..4 {
        for j in i..4 {
            b[i][j] += f * h[i][j];
        }
    }
}
