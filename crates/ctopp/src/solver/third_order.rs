//! One convex program of the third-order sequential convex programming (formulation §8.2–8.3),
//! built on the checked points and solved by Clarabel: `s̈` continuous (linear in `s` on each
//! interval, constant-path-jerk arcs at ends at rest), the second-order rows and speed caps at
//! every checked point, and each jerk / torque-rate row either linear (the feasible start,
//! `|L| ≤ R/√B`, `b ≤ B`) or the conservative cone `(λ₀L² + b/λ₀)/2 ≤ R` about a reference.
//!
//! Variables, scaled by `B` (the largest `b` of the second-order optimum): `b = B b̃`, `a = B ã`
//! and `c = √B c̃ ≤ √b` at the grid points, and one cost `ν̃_k` per interval.

use std::collections::HashSet;
use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT};

use crate::discrete::third_order::{CheckedPoint, CheckedPoints, RateForm};
use crate::error::{Attempt, Error, Result, SolverKind, Stage};
use crate::model::problem::Problem;
use crate::solver::clarabel::solved_status;
use crate::solver::interface::SolverReport;
use crate::solver::profile::Profile;
use crate::solver::settings::{SolverChoice, SolverSettings};
use crate::solver::socp::ConicProgram;
use crate::solver::third_order_ipm;
use crate::solver::working_set::{grow, near_bound, RowId, CAP, MAX_PASSES, RATE, SCREEN};

/// Floor on a reference `b₀` at a checked point, relative to `B` (keeps `λ₀ > 0`).
const REFERENCE_FLOOR: f64 = 1e-4;

/// A row whose reference value is below this fraction of its limit is written linearly,
/// `|L| ≤ R/√(2b₀)` with `b ≤ 2b₀` (conservative, and the reference meets it below `1/√2`):
/// far cheaper than a cone, and the cone's own `b ≤ 2b₀` bound is the same.
const LINEAR_BELOW: f64 = 0.6;

/// Where no limit bounds the path speed (a path standing still at an end, `q' = q'' = 0`), `b`
/// stays below this multiple of the scale `B` (ṡ within 100× its typical value): the time
/// spent there is negligible either way, and the program stays well scaled.
const SPEED_CAP: f64 = 1e4;
/// How the jerk and torque-rate rows are written.
#[derive(Debug, Clone, Copy)]
pub enum RateRows<'a> {
    /// The feasible start: `b ≤ B_p` and `|L| ≤ R/√B_p` at each checked point (`caps`, one
    /// per point of [`CheckedPoints`]); the second-order rows are screened about the profile
    /// given (the second-order optimum).
    Start(&'a [f64], &'a Profile),
    /// The conservative cones about this reference profile.
    About(&'a Profile),
}

/// The ends of the motion: an arc at an end at rest, else the given `s̈` (or a free one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ends {
    /// `b` at the start.
    pub b_start: f64,
    /// `b` at the end.
    pub b_end: f64,
    /// `s̈` at the start, when given (`None`: free, or 0 on an arc).
    pub a_start: Option<f64>,
    /// `s̈` at the end, when given.
    pub a_end: Option<f64>,
}

impl Ends {
    /// The problem's boundary.
    pub fn of(problem: &Problem) -> Self {
        let b = &problem.boundary;
        Ends {
            b_start: b.start_speed * b.start_speed,
            b_end: b.end_speed * b.end_speed,
            a_start: b.start_acceleration,
            a_end: b.end_acceleration,
        }
    }

    fn start_arc(&self) -> bool {
        self.b_start == 0.0
    }

    fn end_arc(&self) -> bool {
        self.b_end == 0.0
    }
}

/// A solved program: the profile and the program's objective (the approximate time of §8.2,
/// plus the energy term), which never increases over the iterates.
#[derive(Debug, Clone)]
pub struct Iterate {
    /// The profile, `s̈` continuous.
    pub profile: Profile,
    /// The program's objective at it.
    pub objective: f64,
    /// What Clarabel did.
    pub report: SolverReport,
}

/// A linear expression `Σ coef · x[var]`.
type Expr = Vec<(usize, f64)>;

/// Indices of the variables.
#[derive(Debug, Clone, Copy)]
struct Layout {
    n: usize,
}

impl Layout {
    fn b(&self, k: usize) -> usize {
        k
    }
    fn a(&self, k: usize) -> usize {
        self.n + 1 + k
    }
    fn c(&self, k: usize) -> usize {
        2 * (self.n + 1) + k
    }
    fn nu(&self, k: usize) -> usize {
        3 * (self.n + 1) + k
    }
    fn vars(&self) -> usize {
        3 * (self.n + 1) + self.n
    }
}

/// `a`, `b` and `a'` at a checked point as expressions in the scaled variables.
struct PointExpr {
    a: Expr,
    b: Expr,
    da: Expr,
}

/// Rows collected by cone type (Clarabel wants them in cone order).
#[derive(Default)]
struct Rows {
    zero: Vec<(Expr, f64)>,
    nonneg: Vec<(Expr, f64)>,
    soc: Vec<Vec<(Expr, f64)>>,
}

/// The program's builder: the points, the ends, the scale.
struct Builder<'a> {
    points: &'a CheckedPoints,
    ends: Ends,
    layout: Layout,
    scale: f64,
    energy: Option<(f64, Vec<f64>)>,
    rows: Rows,
    /// Rows kept whatever the screening (`None`: every row).
    working: Option<&'a HashSet<RowId>>,
}

/// Builds and solves one program of the iteration: ctopp's banded interior point first
/// (`solver::third_order_ipm`, the same program and working set), Clarabel when that refuses
/// (the refusal recorded in the report's attempts) or when Clarabel is the choice.
pub fn solve_iterate(
    problem: &Problem,
    points: &CheckedPoints,
    scale: f64,
    rates: RateRows<'_>,
    settings: &SolverSettings,
) -> Result<Iterate> {
    let refusal = match settings.solver {
        SolverChoice::Clarabel => None,
        _ => match banded(problem, points, scale, rates, settings) {
            Ok(iterate) => return Ok(iterate),
            Err(refusal) => Some(refusal),
        },
    };
    let mut iterate = solve_iterate_clarabel(problem, points, scale, rates, settings)?;
    if let Some(refusal) = refusal {
        iterate.report.attempts.insert(
            0,
            Attempt {
                solver: SolverKind::ThirdOrderIpm,
                kept: false,
                why: refusal.to_string(),
                round: 0,
            },
        );
    }
    Ok(iterate)
}

/// The program solved by ctopp's banded interior point.
fn banded(
    problem: &Problem,
    points: &CheckedPoints,
    scale: f64,
    rates: RateRows<'_>,
    settings: &SolverSettings,
) -> std::result::Result<Iterate, third_order_ipm::Refusal> {
    let e = Ends::of(problem);
    let (rates, guess) = match rates {
        RateRows::Start(caps, second) => (third_order_ipm::Rates::Start(caps), second),
        RateRows::About(r) => (third_order_ipm::Rates::About(r), r),
    };
    let request = third_order_ipm::Request {
        problem,
        points,
        scale,
        rates,
        ends: third_order_ipm::Boundary {
            b_start: e.b_start,
            b_end: e.b_end,
            a_start: e.a_start,
            a_end: e.a_end,
        },
        guess,
    };
    let answer = third_order_ipm::solve(&request, settings)?;
    Ok(Iterate {
        profile: answer.profile,
        objective: answer.objective,
        report: answer.report,
    })
}

/// Builds and solves one program of the iteration with Clarabel.
pub fn solve_iterate_clarabel(
    problem: &Problem,
    points: &CheckedPoints,
    scale: f64,
    rates: RateRows<'_>,
    settings: &SolverSettings,
) -> Result<Iterate> {
    let n = points.intervals();
    let energy = (problem.objective.energy > 0.0).then(|| {
        (
            problem.objective.energy,
            problem.objective.scale(&problem.limits),
        )
    });
    let mut forced = HashSet::new();
    for pass in 0..MAX_PASSES {
        let screened = pass + 1 < MAX_PASSES;
        let mut builder = Builder {
            points,
            ends: Ends::of(problem),
            layout: Layout { n },
            scale,
            energy: energy.clone(),
            rows: Rows::default(),
            working: screened.then_some(&forced),
        };
        builder.relations();
        builder.time_cones(problem);
        builder.point_rows(rates);
        let (program, cost) = builder.assemble();
        let (layout, ends) = (builder.layout, builder.ends);
        let iterate = solve(&program, &cost, points, layout, scale, ends, settings);
        let iterate = iterate?;
        if !screened {
            return Ok(iterate);
        }
        if !grow(&mut forced, points, &iterate.profile) {
            return Ok(iterate);
        }
    }
    unreachable!("the last pass takes every row")
}

impl Builder<'_> {
    fn ds(&self, k: usize) -> f64 {
        self.points.s[k + 1] - self.points.s[k]
    }

    /// The interval relations, the ends, `b ≥ 0` via the cones, and `b ≤ SPEED_CAP · B`.
    fn relations(&mut self) {
        let (l, n, e, scale) = (self.layout, self.layout.n, self.ends, self.scale);
        self.rows
            .zero
            .push((vec![(l.b(0), 1.0)], -e.b_start / scale));
        self.rows.zero.push((vec![(l.b(n), 1.0)], -e.b_end / scale));
        for k in 0..n {
            let ds = self.ds(k);
            let row = if k == 0 && e.start_arc() {
                vec![(l.b(1), 1.0), (l.a(1), -1.5 * ds)]
            } else if k == n - 1 && e.end_arc() {
                vec![(l.b(n - 1), 1.0), (l.a(n - 1), 1.5 * ds)]
            } else {
                vec![
                    (l.b(k + 1), 1.0),
                    (l.b(k), -1.0),
                    (l.a(k), -ds),
                    (l.a(k + 1), -ds),
                ]
            };
            self.rows.zero.push((row, 0.0));
        }
        let a0 = if e.start_arc() { Some(0.0) } else { e.a_start };
        let an = if e.end_arc() { Some(0.0) } else { e.a_end };
        for (k, a) in [(0, a0), (n, an)] {
            if let Some(a) = a {
                self.rows.zero.push((vec![(l.a(k), 1.0)], -a / scale));
            }
        }
        for k in 0..=n {
            self.rows
                .nonneg
                .push((vec![(l.b(k), -1.0 / SPEED_CAP)], 1.0));
        }
        if e.start_arc() {
            self.rows.nonneg.push((vec![(l.a(1), 1.0)], 0.0));
        }
        if e.end_arc() {
            self.rows.nonneg.push((vec![(l.a(n - 1), -1.0)], 0.0));
        }
    }

    /// `c̃_k² ≤ b̃_k` and each interval's cost cone (time, plus the energy term).
    fn time_cones(&mut self, problem: &Problem) {
        let (l, n) = (self.layout, self.layout.n);
        for k in 0..=n {
            self.rows.soc.push(vec![
                (vec![(l.b(k), 1.0)], 1.0),
                (vec![(l.b(k), 1.0)], -1.0),
                (vec![(l.c(k), 2.0)], 0.0),
            ]);
        }
        for k in 0..n {
            let arc = (k == 0 && self.ends.start_arc()) || (k == n - 1 && self.ends.end_arc());
            // ν̃ y ≥ w (1 + γ‖τ̃‖²): w = 1 on an ordinary interval (y = c̃_k + c̃_{k+1}),
            // 1.5 on an arc (y = c̃ at its moving end), formulation §8.2
            let (y, w): (Expr, f64) = if !arc {
                (vec![(l.c(k), 1.0), (l.c(k + 1), 1.0)], 1.0)
            } else if k == 0 {
                (vec![(l.c(1), 1.0)], 1.5)
            } else {
                (vec![(l.c(n - 1), 1.0)], 1.5)
            };
            let mut plus = y.clone();
            plus.push((l.nu(k), 1.0));
            let mut minus: Expr = y.iter().map(|&(j, v)| (j, -v)).collect();
            minus.push((l.nu(k), 1.0));
            let mut cone = vec![(plus, 0.0), (minus, 0.0), (Vec::new(), 2.0 * w.sqrt())];
            if let Some((gamma, tau_scale)) = &self.energy {
                let mid = self.points.at(k, 1);
                for (expr, constant) in self.midpoint_torques(problem, mid, tau_scale) {
                    let f = 2.0 * (w * gamma).sqrt();
                    cone.push((
                        expr.iter().map(|&(j, v)| (j, f * v)).collect(),
                        f * constant,
                    ));
                }
            }
            self.rows.soc.push(cone);
        }
    }

    /// `τ_i/τ̄_i = (m a + c b + g)/τ̄_i` at a midpoint, per joint.
    fn midpoint_torques(
        &self,
        problem: &Problem,
        mid: &CheckedPoint,
        tau_scale: &[f64],
    ) -> Vec<(Expr, f64)> {
        let robot = problem.robot.as_ref();
        let n = robot.dof();
        let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        if problem.path.eval(mid.s, &mut q, &mut dq, &mut ddq).is_err() {
            return Vec::new();
        }
        let (mut m, mut c, mut g) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        robot.path_coefficients(
            &q,
            &dq,
            &ddq,
            &mut crate::model::robot::PathCoefficients {
                m: &mut m,
                c: &mut c,
                g: &mut g,
            },
        );
        let e = self.point_expr(mid);
        (0..n)
            .map(|i| {
                let f = self.scale / tau_scale[i];
                let mut expr: Expr = e.a.iter().map(|&(j, v)| (j, f * m[i] * v)).collect();
                expr.extend(e.b.iter().map(|&(j, v)| (j, f * c[i] * v)));
                (expr, g[i] / tau_scale[i])
            })
            .collect()
    }

    /// `a`, `b`, `a'` at a point (formulation §8.2; the arcs' powers of the distance to rest).
    fn point_expr(&self, p: &CheckedPoint) -> PointExpr {
        let (l, n, k) = (self.layout, self.layout.n, p.interval);
        let ds = self.ds(k);
        if k == 0 && self.ends.start_arc() {
            let x = p.sigma / ds;
            return PointExpr {
                a: vec![(l.a(1), x.cbrt())],
                b: vec![(l.a(1), 1.5 * ds * x * x.cbrt())],
                da: Vec::new(),
            };
        }
        if k == n - 1 && self.ends.end_arc() {
            let x = (ds - p.sigma) / ds;
            return PointExpr {
                a: vec![(l.a(n - 1), x.cbrt())],
                b: vec![(l.a(n - 1), -1.5 * ds * x * x.cbrt())],
                da: Vec::new(),
            };
        }
        let x = p.sigma / ds;
        PointExpr {
            a: vec![(l.a(k), 1.0 - x), (l.a(k + 1), x)],
            b: vec![
                (l.b(k), 1.0),
                (l.a(k), 2.0 * p.sigma - p.sigma * x),
                (l.a(k + 1), p.sigma * x),
            ],
            da: vec![(l.a(k), -1.0 / ds), (l.a(k + 1), 1.0 / ds)],
        }
    }

    fn is_arc(&self, k: usize) -> bool {
        (k == 0 && self.ends.start_arc()) || (k == self.layout.n - 1 && self.ends.end_arc())
    }

    /// Every checked point's second-order rows, speed cap and third-order rows.
    fn point_rows(&mut self, rates: RateRows<'_>) {
        for (index, p) in self.points.points.iter().enumerate() {
            let e = self.point_expr(p);
            let reference = match rates {
                RateRows::About(r) | RateRows::Start(_, r) => {
                    Some(r.point_state(p.interval, p.sigma))
                }
            };
            let keep = |id: RowId, near: bool| match (self.working, reference) {
                (Some(w), Some(_)) => near || w.contains(&id),
                _ => true,
            };
            let arc = self.is_arc(p.interval);
            for (i, row) in p.rows.iter().enumerate() {
                let near = reference
                    .is_none_or(|r| near_bound(row.alpha * r.a + row.beta * r.b, row.lo, row.hi));
                if !(arc || keep((index, i), near)) {
                    continue;
                }
                let expr = combine(&[(&e.a, row.alpha), (&e.b, row.beta)], self.scale);
                push_range(&mut self.rows.nonneg, &expr, row.lo, row.hi);
            }
            let cap_near = reference.is_none_or(|r| r.b > SCREEN * p.cap);
            if p.cap.is_finite() && (arc || keep((index, CAP), cap_near)) {
                let norm = (p.cap / self.scale).max(1e-300);
                let expr: Expr = e.b.iter().map(|&(j, v)| (j, -v / norm)).collect();
                self.rows.nonneg.push((expr, p.cap / self.scale / norm));
            }
            if self.is_arc(p.interval) {
                self.arc_rows(p);
                continue;
            }
            self.rate_rows(p, &e, rates, index);
        }
    }

    /// The jerk and torque-rate rows of an ordinary point: the start's linear rows, or about
    /// the reference a cone for each row near its limit and a linear row with the trust
    /// region `b ≤ 2b₀` for the others ([`LINEAR_BELOW`]).
    fn rate_rows(&mut self, p: &CheckedPoint, e: &PointExpr, rates: RateRows<'_>, index: usize) {
        let reference = match rates {
            RateRows::Start(..) => None,
            RateRows::About(r) => Some(r.point_state(p.interval, p.sigma)),
        };
        let mut trust_region = false;
        for (j, form) in p.rates.iter().enumerate() {
            if let (Some(w), Some(r)) = (self.working, reference) {
                let near = form.value(r.da, r.a, r.b).abs() >= SCREEN * form.limit;
                if !near && !w.contains(&(index, RATE + j)) {
                    continue;
                }
            }
            let l = combine(
                &[(&e.da, form.u), (&e.a, form.v), (&e.b, form.w)],
                self.scale,
            );
            match (rates, reference) {
                (RateRows::Start(caps, _), _) => self.start_row(e, &l, form, caps[index]),
                (_, Some(r))
                    if r.b >= REFERENCE_FLOOR * self.scale
                        && form.value(r.da, r.a, r.b).abs() < LINEAR_BELOW * form.limit =>
                {
                    let b0 = r.b.max(REFERENCE_FLOOR * self.scale);
                    let bound = form.limit / (2.0 * b0).sqrt();
                    push_range(&mut self.rows.nonneg, &l, -bound - form.r, bound - form.r);
                    trust_region = true;
                }
                (_, Some(r)) => {
                    let b0 = cone_reference(form.l(r.da, r.a, r.b), r.b, form.limit, self.scale);
                    self.cone_row(e, &l, form, b0);
                }
                (_, None) => {}
            }
        }
        if let (true, Some(r)) = (trust_region, reference) {
            let cap = 2.0 * r.b.max(REFERENCE_FLOOR * self.scale);
            let expr: Expr =
                e.b.iter()
                    .map(|&(j, v)| (j, -v * self.scale / cap))
                    .collect();
            self.rows.nonneg.push((expr, 1.0));
        }
    }

    /// `|L| ≤ R/√B` and `b ≤ B` (conservative for any `B`, formulation §8.3).
    fn start_row(&mut self, e: &PointExpr, l: &Expr, form: &RateForm, cap: f64) {
        let cap = cap.max(REFERENCE_FLOOR * self.scale);
        let bound = form.limit / cap.sqrt();
        push_range(&mut self.rows.nonneg, l, -bound - form.r, bound - form.r);
        let expr: Expr =
            e.b.iter()
                .map(|&(j, v)| (j, -v * self.scale / cap))
                .collect();
        self.rows.nonneg.push((expr, 1.0));
    }

    /// `ℓ² ≤ 2 − b/b₀` with `ℓ = L √b₀/R`: the cone `(λ₀L² + b/λ₀)/2 ≤ R`, `λ₀ = b₀/R`
    /// (`b₀` from [`cone_reference`]).
    fn cone_row(&mut self, e: &PointExpr, l: &Expr, form: &RateForm, b0: f64) {
        let f = b0.sqrt() / form.limit;
        let ell: Expr = l.iter().map(|&(j, v)| (j, f * v)).collect();
        let beta: Expr = e.b.iter().map(|&(j, v)| (j, v * self.scale / b0)).collect();
        // y = 2 − β; the cone [(y + 1)/2, (y − 1)/2, ℓ]
        let half_neg: Expr = beta.iter().map(|&(j, v)| (j, -0.5 * v)).collect();
        self.rows.soc.push(vec![
            (half_neg.clone(), 1.5),
            (half_neg, 0.5),
            (ell, f * form.r),
        ]);
    }

    /// On an arc every value is `j A + j^{1/3} C` in the arc's path jerk `j`, so each row is
    /// an exact bound on the arc's end acceleration (formulation §8.3).
    fn arc_rows(&mut self, p: &CheckedPoint) {
        let (l, n, k) = (self.layout, self.layout.n, p.interval);
        let ds = self.ds(k);
        let (r, sign, var) = if k == 0 && self.ends.start_arc() {
            (p.sigma, 1.0, l.a(1))
        } else {
            (ds - p.sigma, -1.0, l.a(n - 1))
        };
        for form in &p.rates {
            if let Some(bound) = form.arc_acceleration_bound(r, sign, ds) {
                let a_max = bound / self.scale;
                self.rows
                    .nonneg
                    .push((vec![(var, -sign / a_max.max(1e-300))], 1.0));
            }
        }
    }

    /// The conic program and its cost vector.
    fn assemble(&mut self) -> (ConicProgram, Vec<f64>) {
        let l = self.layout;
        let mut program = ConicProgram::with_vars(l.vars());
        let rows = std::mem::take(&mut self.rows);
        let before = program.b.len();
        for (expr, constant) in &rows.zero {
            program.push(expr, *constant);
        }
        program.push_cone(SupportedConeT::ZeroConeT(0), before);
        let before = program.b.len();
        for (expr, constant) in &rows.nonneg {
            program.push(expr, *constant);
        }
        program.push_cone(SupportedConeT::NonnegativeConeT(0), before);
        for cone in &rows.soc {
            let before = program.b.len();
            for (expr, constant) in cone {
                program.push(expr, *constant);
            }
            program.push_cone(SupportedConeT::SecondOrderConeT(cone.len()), before);
        }
        let mut cost = vec![0.0; l.vars()];
        for k in 0..l.n {
            cost[l.nu(k)] = 2.0 * self.ds(k) / self.scale.sqrt();
        }
        program.q = cost.clone();
        (program, cost)
    }
}

/// The `b₀` of a cone row about a reference `(L₀, b₀)`: `b₀` itself, floored at
/// [`REFERENCE_FLOOR`]` · B` for the program's scaling, but never above the largest `λR` whose
/// cone the reference still meets, `λ₊R = R (R + √(R² − b₀L₀²))/L₀²` (the larger root of
/// `L₀²λ² − 2Rλ + b₀ = 0`): a floor alone could put the reference outside its own row, and the
/// next objective could then rise (formulation §8.3).
fn cone_reference(l0: f64, b0: f64, limit: f64, scale: f64) -> f64 {
    let floored = b0.max(REFERENCE_FLOOR * scale);
    let room = limit * limit - b0 * l0 * l0;
    if floored == b0 || l0 == 0.0 || room < 0.0 {
        return floored;
    }
    floored.min(limit * (limit + room.sqrt()) / (l0 * l0))
}

/// `scale · Σ f · expr` over the given parts.
fn combine(parts: &[(&Expr, f64)], scale: f64) -> Expr {
    let mut out = Expr::new();
    for (expr, f) in parts {
        if *f != 0.0 {
            out.extend(expr.iter().map(|&(j, v)| (j, scale * f * v)));
        }
    }
    out
}

/// `lo ≤ expr ≤ hi` as up to two nonnegative rows, each scaled to O(1).
fn push_range(rows: &mut Vec<(Expr, f64)>, expr: &Expr, lo: f64, hi: f64) {
    let norm = [lo, hi]
        .iter()
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(1e-300);
    if hi.is_finite() {
        rows.push((
            expr.iter().map(|&(j, v)| (j, -v / norm)).collect(),
            hi / norm,
        ));
    }
    if lo.is_finite() {
        rows.push((
            expr.iter().map(|&(j, v)| (j, v / norm)).collect(),
            -lo / norm,
        ));
    }
}

fn solve(
    program: &ConicProgram,
    cost: &[f64],
    points: &CheckedPoints,
    layout: Layout,
    scale: f64,
    ends: Ends,
    settings: &SolverSettings,
) -> Result<Iterate> {
    let a = program.matrix();
    let p = CscMatrix::zeros((program.n_vars, program.n_vars));
    let clarabel_settings = DefaultSettingsBuilder::default()
        .verbose(settings.verbose)
        .max_iter(settings.max_iterations)
        .tol_gap_abs(settings.tolerance * 1e-1)
        .tol_gap_rel(settings.tolerance * 1e-1)
        .tol_feas(settings.tolerance * 1e-1)
        .build()
        .map_err(|e| Error::Numerical {
            stage: Stage::ConicSetup,
            why: format!("the interior-point settings are not accepted: {e}"),
        })?;
    let started = Instant::now();
    let mut solver =
        DefaultSolver::new(&p, cost, &a, &program.b, &program.cones, clarabel_settings).map_err(
            |e| Error::Numerical {
                stage: Stage::ConicSetup,
                why: e.to_string(),
            },
        )?;
    solver.solve();
    let sol = &solver.solution;
    let status = solved_status(sol.status, sol.iterations)?;
    let n = layout.n;
    let mut b: Vec<f64> = (0..=n)
        .map(|k| (scale * sol.x[layout.b(k)]).max(0.0))
        .collect();
    let mut a: Vec<f64> = (0..=n).map(|k| scale * sol.x[layout.a(k)]).collect();
    b[0] = ends.b_start;
    b[n] = ends.b_end;
    if ends.start_arc() {
        a[0] = 0.0;
    }
    if ends.end_arc() {
        a[n] = 0.0;
    }
    let certificate = program.certificate(&sol.x, &sol.s, &sol.z);
    let profile = Profile::continuous(points.s.clone(), b, a)?;
    Ok(Iterate {
        profile,
        objective: sol.obj_val,
        report: SolverReport::single(
            SolverKind::Clarabel,
            status,
            sol.iterations,
            Some(certificate),
            started.elapsed(),
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference meets its own cone row `(λL₀² + b₀/λ)/2 ≤ R`, `λ = b̂/R`, however small
    /// its `b₀`, and `b̂` is the floor where that allows.
    #[test]
    fn a_cone_row_keeps_its_reference_inside() {
        let (limit, scale) = (2.0, 1.0);
        for (l0, b0) in [
            (1e3, 1e-7),
            (10.0, 1e-6),
            (0.0, 1e-9),
            (1.0, 1.0),
            (1e2, 3.9e-4),
        ] {
            let b = cone_reference(l0, b0, limit, scale);
            let lambda = b / limit;
            let row = (lambda * l0 * l0 + b0 / lambda) / 2.0;
            assert!(row <= limit * (1.0 + 1e-12), "{l0} {b0}: {row}");
            assert!(b >= b0, "{l0} {b0}: {b}");
        }
        assert_eq!(cone_reference(0.0, 1e-9, limit, scale), REFERENCE_FLOOR);
        assert_eq!(cone_reference(1.0, 0.5, limit, scale), 0.5);
    }
}
