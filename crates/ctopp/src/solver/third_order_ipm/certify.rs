//! What the interior point's answer must pass before it is returned: the profile it gives,
//! every row of the program met at that profile to the solver's accuracy, and ctopp's
//! certificate (primal objective, the Lagrangian as the dual objective, residuals).

use crate::solver::interface::Certificate;
use crate::solver::profile::Profile;
use crate::solver::third_order_ipm::newton::{Eval, Side, State};
use crate::solver::third_order_ipm::program::{Boundary, Program};

/// A row may exceed its bound (normalised to 1) by this much, a relation its zero likewise.
pub(super) const ROW_SLACK: f64 = 1e-7;

/// The profile of the scaled variables `x`: `b ≥ 0`, the ends pinned as the program fixes them.
pub(super) fn profile_of(
    p: &Program,
    x: &[f64],
    s: &[f64],
    scale: f64,
    ends: Boundary,
) -> crate::error::Result<Profile> {
    let n = p.n;
    let mut b: Vec<f64> = (0..=n).map(|k| (scale * x[2 * k]).max(0.0)).collect();
    let mut a: Vec<f64> = (0..=n).map(|k| scale * x[2 * k + 1]).collect();
    b[0] = ends.b_start;
    b[n] = ends.b_end;
    if ends.start_arc() {
        a[0] = 0.0;
    }
    if ends.end_arc() {
        a[n] = 0.0;
    }
    Profile::continuous(s.to_vec(), b, a)
}

/// The scaled variables of a profile (the inverse of [`profile_of`]).
pub(super) fn variables_of(profile: &Profile, scale: f64) -> Vec<f64> {
    let a = profile.a_points().unwrap_or(profile.a());
    let mut x = Vec::with_capacity(2 * profile.b().len());
    for (k, b) in profile.b().iter().enumerate() {
        x.push(b / scale);
        x.push(a.get(k).copied().unwrap_or(0.0) / scale);
    }
    x
}

/// The largest excess of any row over its bound at `x`, and of any relation over 0.
pub(super) fn worst_row(p: &Program, sides: &[Side], x: &[f64]) -> f64 {
    let zeros = State {
        x: x.to_vec(),
        y: vec![0.0; p.n],
        s: vec![0.0; sides.len()],
        z: vec![0.0; sides.len()],
        sq: vec![0.0; p.quadratic.len()],
        zq: vec![0.0; p.quadratic.len()],
    };
    let Some(ev) = Eval::at(p, sides, &zeros) else {
        return f64::INFINITY;
    };
    let relation = ev.rp.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    ev.g.iter().chain(&ev.gq).fold(relation, |m, &g| m.max(g))
}

/// ctopp's certificate at the final iterate: the Lagrangian `f + yᵀAx + zᵀg` is the dual
/// objective (the dual function's value where `∇L = 0`, which the dual residual measures).
pub(super) fn certificate(ev: &Eval, st: &State) -> Certificate {
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let dual = ev.f + dot(&st.y, &ev.rp) + dot(&st.z, &ev.g) + dot(&st.zq, &ev.gq);
    let inf = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let pres =
        ev.g.iter()
            .chain(&ev.gq)
            .fold(inf(&ev.rp), |m, &g| m.max(g));
    Certificate {
        primal_objective: ev.f,
        dual_objective: dual,
        relative_gap: (ev.f - dual).abs() / ev.f.abs().max(1.0),
        primal_residual: pres.max(0.0) / 2.0,
        dual_residual: dual_residual(ev),
    }
}

/// The dual residual, each component relative to `1 +` the largest term it sums (near an end at
/// rest `∂f/∂b` and the multipliers are large, and an absolute measure would ask more than
/// double precision gives).
pub(super) fn dual_residual(ev: &Eval) -> f64 {
    ev.rd
        .iter()
        .zip(&ev.terms)
        .fold(0.0f64, |m, (r, g)| m.max(r.abs() / (1.0 + g.abs())))
}
