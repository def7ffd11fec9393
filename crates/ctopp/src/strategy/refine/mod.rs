//! Grid refinement: where the exact trajectory leaves a limit, make the grid finer there.
//!
//! The discretization of formulation §2 holds torque and acceleration limits at interval midpoints
//! (where the exact trajectory has `ṡ² = b̂_k`, so the midpoint row is exact) and velocity limits
//! at grid points. Inside an interval `s̈ = a_k` is constant, so the exact torque is a smooth
//! function of `s` there: its excess over the value at the midpoint is O(Δs²) in the interior
//! and O(Δs) at the two ends — except where the excess does not shrink with Δs at all: at
//! zero-inertia points (some `m_i = (M q')_i` crosses zero, e.g. a clamped spline end with
//! `q' = 0`), `a_k` itself grows like 1/Δs, so `m_i(s_k) a_k` stays O(1).
//!
//! Two remedies, both exact (neither tightens a limit):
//! - **splitting**: an interval whose interior exceeds a limit is cut into equal pieces; the
//!   piece count follows the O(Δs²) model of the excess. Neighbours are cut too so that adjacent
//!   widths differ by at most 2× ([`refine`]), which also grades the grid toward the cuts;
//!   [`Marks::focus`] grades it toward chosen points (path ends, zero-inertia points).
//! - **end-point rows**: where a grid point itself is exceeded (on the side of interval k), the
//!   exact value there, `m(s_p) a_k + c(s_p) b_p + g(s_p)` with `b_p = b̂_k ∓ Δs_k a_k`, is linear
//!   in `(a_k, b̂_k)` and becomes one more row of interval k ([`end_point_rows`], for every
//!   kind of limit with linear rows). Kinds with `√b` terms (viscous friction, torque–speed,
//!   power) are linear in `b_p` but for `√b_p`: their end-point rows are tangents and chords in
//!   `b_p` about the reference, exact there, rebuilt at every SCP iterate ([`ExactRowSource`]).
//!
//! Refined grids keep every old point, so [`resample`] evaluates the path and the model only at
//! the new points.

use std::sync::Arc;

use crate::discrete::constraints::sqrt_rows::{widened, PointModel, SqrtArgument, SqrtSide};
use crate::discrete::constraints::{LimitSet, Row, State};
use crate::discrete::samples::PathSamples;
use crate::error::Result;
use crate::model::path::JointPath;
use crate::model::robot::{PathCoefficients, Robot};
use crate::series::JointSeries;

mod end_rows;

pub use end_rows::{
    end_point_rows, End, EndPointRows, ExactRowSource, GridCoefficients, Motion, PointValues,
};

/// Most pieces one interval is cut into in one round.
pub const MAX_PIECES: u32 = 64;

/// Adjacent intervals of a refined grid differ in width by at most this factor.
pub const GRADING: f64 = 2.0;

/// What to refine on the current grid: per interval, into how many equal pieces it is to be
/// cut (1 = kept), and points to grade the grid toward, each with the width wanted there.
#[derive(Debug, Clone, PartialEq)]
pub struct Marks {
    pieces: Vec<u32>,
    focus: Vec<(f64, f64)>,
}

impl Marks {
    /// No interval marked, on a grid of `intervals` intervals.
    pub fn new(intervals: usize) -> Self {
        Marks {
            pieces: vec![1; intervals],
            focus: Vec::new(),
        }
    }

    /// The piece count per interval.
    pub fn pieces(&self) -> &[u32] {
        &self.pieces
    }

    /// True when something is to be refined.
    pub fn any(&self) -> bool {
        !self.focus.is_empty() || self.pieces.iter().any(|&p| p > 1)
    }

    /// Marks interval k, whose interior exceeds a limit by the relative `excess`, to be cut
    /// into enough pieces to bring it to `target` (both as `value/limit − 1`) if the excess
    /// falls like Δs²: a power of two, `2^⌈log₄(excess/target)⌉`, at least 2, at most
    /// [`MAX_PIECES`].
    pub fn split(&mut self, k: usize, excess: f64, target: f64) {
        let factor = if target > 0.0 && excess.is_finite() {
            (excess / target).max(1.0)
        } else {
            f64::INFINITY
        };
        let halvings = (0.5 * factor.log2())
            .ceil()
            .clamp(1.0, MAX_PIECES.ilog2() as f64);
        self.cut(k, 1 << halvings as u32);
    }

    /// Cuts interval k into at least `pieces` equal pieces.
    pub fn cut(&mut self, k: usize, pieces: u32) {
        if let Some(p) = self.pieces.get_mut(k) {
            *p = (*p).max(pieces.clamp(1, MAX_PIECES));
        }
    }

    /// Grades the grid toward `s`: the interval(s) there get widths `width` at `s`, doubling
    /// away from it (at most up to their own width or their piece width).
    pub fn focus(&mut self, s: f64, width: f64) {
        if s.is_finite() && width.is_finite() && width > 0.0 {
            self.focus.push((s, width));
        }
    }
}

/// The refined grid: every marked interval cut into its pieces, graded toward the focus
/// points, and then more intervals cut until adjacent widths differ by at most [`GRADING`]×
/// (where the old grid already does). Every old point is kept, exactly.
pub fn refine(points: &[f64], marks: &Marks) -> Vec<f64> {
    let mut focus = marks.focus.clone();
    focus.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = Vec::with_capacity(points.len() + 16);
    let mut f = 0;
    for (k, w) in points.windows(2).enumerate() {
        let (x0, x1) = (w[0], w[1]);
        let cap = (x1 - x0) / marks.pieces[k] as f64;
        while f < focus.len() && focus[f].0 < x0 {
            f += 1;
        }
        // focus points in [x0, x1], with the smallest width asked for at each
        let mut here: Vec<(f64, f64)> = Vec::new();
        let mut g = f;
        while g < focus.len() && focus[g].0 <= x1 {
            match here.last_mut() {
                Some(last) if last.0 == focus[g].0 => last.1 = last.1.min(focus[g].1),
                _ => here.push(focus[g]),
            }
            g += 1;
        }
        let width_at = |x: f64| here.iter().find(|p| p.0 == x).map(|p| p.1);
        let mut breaks = vec![x0];
        breaks.extend(here.iter().map(|p| p.0).filter(|&s| s > x0 && s < x1));
        breaks.push(x1);
        out.push(x0);
        for b in breaks.windows(2) {
            subdivide(b[0], b[1], width_at(b[0]), width_at(b[1]), cap, &mut out);
            out.push(b[1]);
        }
        out.pop();
    }
    out.push(points[points.len() - 1]);
    balance(out)
}

/// Interior points of `[a, b]`: graded from `ha` at `a` and/or `hb` at `b` (widths doubling,
/// at most `cap`), or `⌈(b − a)/cap⌉` equal pieces when neither end is a focus point.
fn subdivide(a: f64, b: f64, ha: Option<f64>, hb: Option<f64>, cap: f64, out: &mut Vec<f64>) {
    match (ha, hb) {
        (None, None) => {
            let p = ((b - a) / cap * (1.0 - 1e-12)).ceil().max(1.0) as u64;
            let h = (b - a) / p as f64;
            // the middle point exactly as the interval's midpoint, whose samples are reused
            out.extend((1..p).map(|j| match 2 * j == p {
                true => 0.5 * (a + b),
                false => a + j as f64 * h,
            }));
        }
        (Some(h), None) => march(a, b, h, cap, out),
        (None, Some(h)) => {
            let start = out.len();
            march(b, a, h, cap, out);
            out[start..].reverse();
        }
        (Some(h0), Some(h1)) => {
            let mid = 0.5 * (a + b);
            march(a, mid, h0, cap, out);
            out.push(mid);
            let start = out.len();
            march(b, mid, h1, cap, out);
            out[start..].reverse();
        }
    }
}

/// Points strictly between `from` and `to` (either order) with widths starting at `h`, each
/// at most twice the one before and at most `cap`; the remainder is taken whole once it fits,
/// or in two equal halves once two fit (so the last pieces are as wide as allowed).
fn march(from: f64, to: f64, h: f64, cap: f64, out: &mut Vec<f64>) {
    let dir = if to >= from { 1.0 } else { -1.0 };
    let length = (to - from).abs();
    let mut done = 0.0;
    let mut next = h.min(cap);
    loop {
        let rest = length - done;
        if rest <= next * (1.0 + 1e-12) {
            return;
        }
        if rest <= 2.0 * next {
            out.push(from + dir * (done + 0.5 * rest));
            return;
        }
        done += next;
        out.push(from + dir * done);
        next = (2.0 * next).min(cap);
    }
}

/// Grades every interval wider than [`GRADING`]× a neighbour from that side (widths doubling
/// away from it) until none is. Widths only shrink and the smallest never does, so this ends.
fn balance(mut points: Vec<f64>) -> Vec<f64> {
    loop {
        let n = points.len() - 1;
        let w: Vec<f64> = points.windows(2).map(|p| p[1] - p[0]).collect();
        let mut out = Vec::with_capacity(points.len());
        let mut changed = false;
        for k in 0..n {
            let too_wide = |nb: f64| (w[k] > GRADING * nb * (1.0 + 1e-9)).then_some(GRADING * nb);
            let left = k.checked_sub(1).and_then(|j| too_wide(w[j]));
            let right = w.get(k + 1).and_then(|&nb| too_wide(nb));
            out.push(points[k]);
            if left.is_some() || right.is_some() {
                subdivide(points[k], points[k + 1], left, right, w[k], &mut out);
                changed = true;
            }
        }
        out.push(points[n]);
        points = out;
        if !changed {
            return points;
        }
    }
}

/// Where some component of `m = M q'` changes sign between consecutive midpoints (linear
/// interpolation of the crossing), plus an end of the path where `q' = 0`: the zero-inertia
/// points, where the discretization error does not shrink with Δs.
pub fn zero_inertia_points(samples: &PathSamples) -> Vec<f64> {
    let mut out = Vec::new();
    let points = samples.s.len();
    if at_rest(samples, 0) {
        out.push(samples.s[0]);
    }
    for k in 1..samples.intervals() {
        let (m0, m1) = (samples.m.at(k - 1), samples.m.at(k));
        for (a, b) in m0.iter().zip(m1) {
            if a * b < 0.0 || (*a == 0.0 && *b != 0.0) {
                let t = a / (a - b);
                let (s0, s1) = (samples.s_mid[k - 1], samples.s_mid[k]);
                out.push(s0 + t * (s1 - s0));
            }
        }
    }
    if at_rest(samples, points - 1) {
        out.push(samples.s[points - 1]);
    }
    out.sort_by(f64::total_cmp);
    out.dedup();
    out
}

/// True when `q'` at grid point k is zero (relative to the largest `|q'|` on the grid), as at a
/// clamped spline end.
pub fn at_rest(samples: &PathSamples, k: usize) -> bool {
    let top = samples
        .dq
        .as_slice()
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    samples.dq.at(k).iter().all(|v| v.abs() <= 1e-9 * top)
}

/// Samples on a refined grid `points` that contains every point of `old.s`: grid-point and
/// midpoint data are copied where they exist and evaluated (path and model) only where new.
pub fn resample(
    old: &PathSamples,
    points: &[f64],
    robot: &dyn Robot,
    path: &dyn JointPath,
) -> Result<PathSamples> {
    let n = old.dof;
    let np = points.len();
    let nm = np - 1;
    let mut out = PathSamples {
        dof: n,
        s: points.to_vec(),
        q: JointSeries::zeros(np, n),
        dq: JointSeries::zeros(np, n),
        ddq: JointSeries::zeros(np, n),
        s_mid: points.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect(),
        mid_q: JointSeries::zeros(nm, n),
        mid_dq: JointSeries::zeros(nm, n),
        mid_ddq: JointSeries::zeros(nm, n),
        m: JointSeries::zeros(nm, n),
        c: JointSeries::zeros(nm, n),
        g: JointSeries::zeros(nm, n),
        d: old.d.as_ref().map(|_| JointSeries::zeros(nm, n)),
        before: Vec::new(),
    };
    // `j` walks the old grid: old point j is the largest one ≤ the current new point.
    let mut j = 0;
    for k in 0..np {
        while j + 1 < old.s.len() && old.s[j + 1] <= points[k] {
            j += 1;
        }
        let from = if old.s[j] == points[k] {
            Some((&old.q, &old.dq, &old.ddq))
        } else if old.s_mid.get(j) == Some(&points[k]) {
            Some((&old.mid_q, &old.mid_dq, &old.mid_ddq))
        } else {
            None
        };
        match from {
            Some((q, dq, ddq)) => {
                out.q.at_mut(k).copy_from_slice(q.at(j));
                out.dq.at_mut(k).copy_from_slice(dq.at(j));
                out.ddq.at_mut(k).copy_from_slice(ddq.at(j));
            }
            None => out.evaluate_point(path, k)?,
        }
        if k + 1 == np {
            break;
        }
        let kept = old.s[j] == points[k] && old.s.get(j + 1) == Some(&points[k + 1]);
        if kept {
            for (to, from) in [
                (&mut out.mid_q, &old.mid_q),
                (&mut out.mid_dq, &old.mid_dq),
                (&mut out.mid_ddq, &old.mid_ddq),
                (&mut out.m, &old.m),
                (&mut out.c, &old.c),
                (&mut out.g, &old.g),
            ] {
                to.at_mut(k).copy_from_slice(from.at(j));
            }
            if let (Some(to), Some(from)) = (out.d.as_mut(), old.d.as_ref()) {
                to.at_mut(k).copy_from_slice(from.at(j));
            }
            continue;
        }
        out.evaluate_midpoint(robot, path, k)?;
    }
    out.evaluate_below(path)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::LimitKind;
    use crate::model::demo::demo_problem;
    use crate::model::grid::Grid;
    use crate::model::problem::Limits;

    fn uniform(n: usize) -> Vec<f64> {
        (0..n).map(|k| k as f64 / (n - 1) as f64).collect()
    }

    fn widths(points: &[f64]) -> Vec<f64> {
        points.windows(2).map(|w| w[1] - w[0]).collect()
    }

    fn graded(points: &[f64]) -> bool {
        widths(points)
            .windows(2)
            .all(|w| w[0] <= GRADING * w[1] * (1.0 + 1e-9) && w[1] <= GRADING * w[0] * (1.0 + 1e-9))
    }

    #[test]
    fn unmarked_grid_is_unchanged() {
        let g = uniform(11);
        assert_eq!(refine(&g, &Marks::new(10)), g);
    }

    #[test]
    fn split_keeps_old_points_and_grades_neighbours() {
        let g = uniform(11);
        let mut marks = Marks::new(10);
        marks.cut(5, 16);
        let r = refine(&g, &marks);
        for p in &g {
            assert!(r.contains(p), "old point {p} lost");
        }
        assert!(r.windows(2).all(|w| w[1] > w[0]));
        assert!(graded(&r), "{:?}", widths(&r));
        // interval 5 in 16 pieces, neighbours graded 8, 4, 2 down to the uncut ones
        let w = widths(&r);
        let smallest = w.iter().copied().fold(f64::INFINITY, f64::min);
        assert!((smallest - 0.1 / 16.0).abs() < 1e-12);
        // graded geometrically: a few points per neighbour, not 8, 4, 2 uniform pieces
        assert!(r.len() < 11 + 15 + 2 * (7 + 3 + 1), "{}", r.len());
    }

    #[test]
    fn focus_grades_toward_the_ends() {
        let g = uniform(101);
        let mut marks = Marks::new(100);
        marks.focus(0.0, 0.01 / 64.0);
        marks.focus(1.0, 0.01 / 64.0);
        let r = refine(&g, &marks);
        let w = widths(&r);
        assert!((w[0] - 0.01 / 64.0).abs() < 1e-15);
        assert!((w[w.len() - 1] - 0.01 / 64.0).abs() < 1e-15);
        assert!(graded(&r));
        // geometric: a handful of extra points per end, not a uniform refinement
        assert!(r.len() < 101 + 2 * 16, "{}", r.len());
    }

    #[test]
    fn focus_on_a_grid_point_grades_both_sides() {
        let g = uniform(5);
        let mut marks = Marks::new(4);
        marks.focus(0.5, 0.25 / 8.0);
        let r = refine(&g, &marks);
        let w = widths(&r);
        let at = r.iter().position(|&s| s == 0.5).unwrap();
        assert!((w[at - 1] - 0.25 / 8.0).abs() < 1e-15 && (w[at] - 0.25 / 8.0).abs() < 1e-15);
        assert!(graded(&r), "{w:?}");
        // widths symmetric about 0.5
        for j in 0..at {
            assert!((w[at - 1 - j] - w[at + j]).abs() < 1e-12);
        }
    }

    #[test]
    fn focus_inside_an_interval_grades_toward_it() {
        let g = uniform(3);
        let mut marks = Marks::new(2);
        marks.focus(0.3, 1e-4);
        let r = refine(&g, &marks);
        assert!(r.contains(&0.3));
        let w = widths(&r);
        let at = r.iter().position(|&s| s == 0.3).unwrap();
        assert!(w[at - 1] <= 1e-4 * (1.0 + 1e-9) && w[at] <= 1e-4 * (1.0 + 1e-9));
        assert!(graded(&r), "{w:?}");
        assert!(r.len() < 3 + 2 * 14, "{}", r.len());
    }

    #[test]
    fn split_count_follows_the_quadratic_model() {
        let mut marks = Marks::new(3);
        marks.split(0, 0.0011, 0.001); // just over: halve
        marks.split(1, 0.016, 0.001); // 16× over: 4 pieces (4² = 16)
        marks.split(2, 1e9, 0.001); // far over: the cap
        assert_eq!(marks.pieces(), &[2, 4, MAX_PIECES]);
    }

    #[test]
    fn grading_holds_on_random_non_uniform_grids() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        for _ in 0..200 {
            let n = rng.random_range(2..40);
            // a graded random grid: widths 1..2 (ratios ≤ 2), normalised
            let w: Vec<f64> = (0..n).map(|_| rng.random_range(1.0..2.0)).collect();
            let total: f64 = w.iter().sum();
            let mut g = vec![0.0];
            for x in &w {
                g.push(g[g.len() - 1] + x / total);
            }
            let last = g.len() - 1;
            g[last] = 1.0;
            let mut marks = Marks::new(n);
            for _ in 0..rng.random_range(0..4) {
                marks.cut(rng.random_range(0..n), 1 << rng.random_range(0..7));
            }
            for _ in 0..rng.random_range(0..3) {
                marks.focus(
                    rng.random_range(0.0..=1.0),
                    10f64.powf(rng.random_range(-6.0..-1.0)),
                );
            }
            if rng.random_bool(0.3) {
                marks.focus(g[rng.random_range(0..=n)], 1e-4);
            }
            let r = refine(&g, &marks);
            assert!(graded(&r), "{:?}", widths(&r));
            assert!(r.windows(2).all(|w| w[1] > w[0]));
            assert_eq!(r[0], 0.0);
            assert_eq!(r[r.len() - 1], 1.0);
            for p in &g {
                assert!(r.contains(p));
            }
        }
    }

    #[test]
    fn resample_equals_a_fresh_evaluation() {
        let problem = demo_problem(21).unwrap();
        let (robot, path) = (problem.robot.as_ref(), problem.path.as_ref());
        let old = PathSamples::evaluate(robot, path, &problem.grid).unwrap();
        let mut marks = Marks::new(20);
        marks.cut(3, 4);
        marks.focus(0.5, 0.05 / 8.0);
        let points = refine(&old.s, &marks);
        assert!(
            points.contains(&old.s_mid[3]),
            "a midpoint reused as a grid point"
        );
        let fresh = PathSamples::evaluate(robot, path, &Grid::from_points(points.clone()).unwrap())
            .unwrap();
        let reused = resample(&old, &points, robot, path).unwrap();
        assert_eq!(reused.s, fresh.s);
        assert_eq!(reused.s_mid, fresh.s_mid);
        for (a, b) in [
            (&reused.q, &fresh.q),
            (&reused.dq, &fresh.dq),
            (&reused.ddq, &fresh.ddq),
            (&reused.mid_dq, &fresh.mid_dq),
            (&reused.mid_ddq, &fresh.mid_ddq),
            (&reused.m, &fresh.m),
            (&reused.c, &fresh.c),
            (&reused.g, &fresh.g),
        ] {
            assert_eq!(a, b);
        }
    }

    /// At a Hermite knot (`q''` jumps) the interval ending there sees `q''(s⁻)`: its end-point
    /// rows and [`GridCoefficients::motion`] from below match the inverse dynamics with the
    /// path evaluated from below, and differ from the values above.
    #[test]
    fn a_hermite_knot_is_read_from_below_by_the_interval_ending_there() {
        use crate::model::path::JointSplinePath;
        let mut problem = demo_problem(11).unwrap();
        problem.limits = Limits::symmetric(&[8.0, 4.0, 1.0, 15.0]).with_acceleration(&[1.0; 4]);
        let waypoints = vec![
            vec![0.0, 0.2, 0.1, 0.0],
            vec![0.5, -0.3, 0.15, 0.4],
            vec![0.2, 0.4, 0.12, -0.2],
        ];
        let velocities = vec![vec![0.0; 4], vec![0.3, -0.6, 0.0, 0.5], vec![0.0; 4]];
        let path = JointSplinePath::hermite(&waypoints, &[0.0, 0.4, 1.0], &velocities).unwrap();
        problem.grid = Grid::from_points(vec![0.0, 0.2, 0.4, 0.7, 1.0]).unwrap();
        let (robot, path) = (problem.robot.as_ref(), &path as &dyn JointPath);
        let samples = PathSamples::evaluate(robot, path, &problem.grid).unwrap();
        assert_eq!(
            samples.before.len(),
            1,
            "the knot at s = 0.4 is grid point 2"
        );
        let coefficients = GridCoefficients::evaluate(robot, &samples, None);
        let set = LimitSet::of_problem(&problem);
        let (k, p, a, b) = (1, 2, 0.3, 0.8f64);
        let (mut q, mut dq, mut ddq) = (vec![0.0; 4], vec![0.0; 4], vec![0.0; 4]);
        path.eval_before(0.4, &mut q, &mut dq, &mut ddq).unwrap();
        assert!((0..4).any(|i| (ddq[i] - samples.ddq.at(p)[i]).abs() > 1e-3));
        let qd: Vec<f64> = dq.iter().map(|d| d * b.sqrt()).collect();
        let qdd: Vec<f64> = (0..4).map(|i| dq[i] * a + ddq[i] * b).collect();
        let mut tau = vec![0.0; 4];
        robot.inverse_dynamics(&q, &qd, &qdd, &mut tau);
        let mut motion = Motion::new(4);
        coefficients.motion(&samples, (p, true), a, b, &mut motion);
        for i in 0..4 {
            assert!((motion.qdd[i] - qdd[i]).abs() < 1e-9 * (1.0 + qdd[i].abs()));
            assert!((motion.tau[i] - tau[i]).abs() < 1e-9 * (1.0 + tau[i].abs()));
        }
        let mut rows = Vec::new();
        let finish = (k, End::Finish);
        end_point_rows(
            &samples,
            &coefficients,
            &set,
            finish,
            0.0,
            |_, _| true,
            &mut rows,
        );
        let ds = samples.s[k + 1] - samples.s[k];
        let b_hat = b - ds * a; // b at the interval's end is b̂ + Δs a
        for (_, row) in rows {
            let value = row.alpha * a + row.beta * b_hat + row.offset;
            let exact = match row.kind {
                LimitKind::Torque => tau[row.component],
                _ => qdd[row.component],
            };
            assert!(
                (value - exact).abs() < 1e-9 * (1.0 + exact.abs()),
                "{:?} joint {}: {value} vs {exact}",
                row.kind,
                row.component
            );
        }
    }

    #[test]
    fn end_point_rows_give_the_exact_values_at_the_ends() {
        let mut problem = demo_problem(11).unwrap();
        problem.limits = Limits::symmetric(&[8.0, 4.0, 1.0, 15.0]).with_acceleration(&[1.0; 4]);
        let (robot, path) = (problem.robot.as_ref(), problem.path.as_ref());
        let samples = PathSamples::evaluate(robot, path, &problem.grid).unwrap();
        let coefficients = GridCoefficients::evaluate(robot, &samples, None);
        let k = 4;
        let (b0, b1) = (0.7, 1.3);
        let ds = samples.s[k + 1] - samples.s[k];
        let a = (b1 - b0) / (2.0 * ds);
        let b_hat = 0.5 * (b0 + b1);
        let set = LimitSet::of_problem(&problem);
        for (end, p, b) in [(End::Start, k, b0), (End::Finish, k + 1, b1)] {
            let mut rows = Vec::new();
            end_point_rows(
                &samples,
                &coefficients,
                &set,
                (k, end),
                0.0,
                |_, _| true,
                &mut rows,
            );
            assert_eq!(rows.len(), 8, "torque and acceleration rows for 4 joints");
            let (q, dq, ddq) = (samples.q.at(p), samples.dq.at(p), samples.ddq.at(p));
            let qd: Vec<f64> = dq.iter().map(|d| d * b.sqrt()).collect();
            let qdd: Vec<f64> = (0..4).map(|i| dq[i] * a + ddq[i] * b).collect();
            let mut tau = vec![0.0; 4];
            robot.inverse_dynamics(q, &qd, &qdd, &mut tau);
            for (kk, row) in rows {
                assert_eq!(kk, k);
                let value = row.alpha * a + row.beta * b_hat + row.offset;
                let exact = match row.kind {
                    LimitKind::Torque => tau[row.component],
                    _ => qdd[row.component],
                };
                assert!(
                    (value - exact).abs() < 1e-9 * (1.0 + exact.abs()),
                    "{end:?} {:?} joint {}: {value} vs {exact}",
                    row.kind,
                    row.component
                );
                // the bounds are the limit's, shifted by the offset
                let (lo, hi) = set.get(row.source).bounds(row.component);
                assert!(
                    (row.hi + row.offset - hi).abs() < 1e-12
                        && (row.lo + row.offset - lo).abs() < 1e-12
                );
            }
        }
    }

    #[test]
    fn widened_bounds_have_the_allowed_ratio() {
        use crate::discrete::constraints::range_ratio;
        for (lo, hi) in [(-2.0, 3.0), (1.0, 4.0), (-5.0, -1.0)] {
            let (l, h) = widened(lo, hi, 0.01);
            assert!((range_ratio(h, lo, hi) - 1.01).abs() < 1e-12);
            assert!((range_ratio(l, lo, hi) - 1.01).abs() < 1e-12);
        }
    }

    #[test]
    fn grid_coefficients_reused_equal_fresh() {
        let problem = demo_problem(21).unwrap();
        let (robot, path) = (problem.robot.as_ref(), problem.path.as_ref());
        let old = PathSamples::evaluate(robot, path, &problem.grid).unwrap();
        let old_c = GridCoefficients::evaluate(robot, &old, None);
        let mut marks = Marks::new(20);
        marks.cut(7, 3);
        marks.cut(14, 4); // its middle new point is the old midpoint, whose model is reused
        let points = refine(&old.s, &marks);
        assert!(points.contains(&old.s_mid[14]));
        let new = resample(&old, &points, robot, path).unwrap();
        let fresh = GridCoefficients::evaluate(robot, &new, None);
        assert_eq!(GridCoefficients::evaluate(robot, &new, Some(&old_c)), fresh);
        assert_eq!(GridCoefficients::refined(robot, &new, &old_c, &old), fresh);
    }

    #[test]
    fn zero_inertia_points_of_the_demo_include_its_middle() {
        // the seed SCARA's ellipse turns joint 1 around at s = 0.5 (formulation §3)
        let problem = demo_problem(1001).unwrap();
        let samples =
            PathSamples::evaluate(problem.robot.as_ref(), problem.path.as_ref(), &problem.grid)
                .unwrap();
        let z = zero_inertia_points(&samples);
        assert!(z.iter().any(|s| (s - 0.5).abs() < 1e-3), "{z:?}");
    }

    #[test]
    fn extra_rows_land_in_their_intervals() {
        let problem = demo_problem(11).unwrap();
        let discrete = crate::discrete::problem::DiscreteProblem::from_problem(&problem).unwrap();
        let base = discrete.constraints();
        let row = base.interval_rows(0)[0];
        let extra = vec![(7, row), (2, row), (7, row)];
        let out = base.with_rows(&extra);
        for k in 0..base.intervals() {
            let added = out.interval_rows(k).len() - base.interval_rows(k).len();
            assert_eq!(added, [0, 0, 1, 0, 0, 0, 0, 2, 0, 0][k]);
            assert_eq!(
                &out.interval_rows(k)[..base.interval_rows(k).len()],
                base.interval_rows(k)
            );
        }
    }
}
