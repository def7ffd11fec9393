//! The path and model at the checked points of the third-order program (formulation §8): both
//! ends and the midpoint of every interval, with `q'''` from the interval's own side, the
//! linear rows of the second-order limits there, the speed caps, and the jerk and torque-rate
//! forms `√b · L` with `L` linear in `(a, a', b)`.

use crate::discrete::constraints::{Form, LimitSet, State};
use crate::error::{Error, LimitKind, Result};
use crate::model::path::Side;
use crate::model::problem::Problem;
use crate::model::robot::{PathCoefficients, Robot};

/// A linear row `lo ≤ α a + β b ≤ hi` at a point (the speed-independent part moved into the
/// bounds), from a limit of linear form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointRow {
    /// Coefficient of `a = s̈`.
    pub alpha: f64,
    /// Coefficient of `b = ṡ²`.
    pub beta: f64,
    /// Lower bound (may be −∞).
    pub lo: f64,
    /// Upper bound (may be +∞).
    pub hi: f64,
    /// The speed-independent part moved into the bounds (`lo + offset` is the limit's bound).
    pub offset: f64,
    /// The limit it comes from.
    pub kind: LimitKind,
    /// Its component (joint).
    pub component: usize,
}

/// A third-order form `√b · (u a' + v a + w b + r)` bounded by `|·| ≤ limit` (the jerk of a
/// joint: `u = q'`, `v = 3q''`, `w = q'''`, `r = 0`; its torque rate: `u = m`, `v = m' + 2c`,
/// `w = c'`, `r = g'`; formulation §8.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateForm {
    /// Coefficient of `a' = ds̈/ds`.
    pub u: f64,
    /// Coefficient of `a`.
    pub v: f64,
    /// Coefficient of `b`.
    pub w: f64,
    /// Constant term.
    pub r: f64,
    /// The bound on `|√b L|`.
    pub limit: f64,
    /// Jerk or torque rate.
    pub kind: LimitKind,
    /// The joint.
    pub component: usize,
}

impl RateForm {
    /// `L` at `(a', a, b)`.
    pub fn l(&self, da: f64, a: f64, b: f64) -> f64 {
        self.u * da + self.v * a + self.w * b + self.r
    }

    /// The limited value `√b L`.
    pub fn value(&self, da: f64, a: f64, b: f64) -> f64 {
        b.max(0.0).sqrt() * self.l(da, a, b)
    }

    /// On an end arc of width `ds` (constant path jerk from rest, formulation §8.3), at
    /// distance `r` from the rest end (`sign` +1 at the start, −1 at the end): the largest
    /// `|s̈|` at the arc's moving end that keeps this row, `None` when nothing bounds it.
    pub fn arc_acceleration_bound(&self, r: f64, sign: f64, ds: f64) -> Option<f64> {
        let big = (self.u + sign * 3.0 * r * self.v + 4.5 * r * r * self.w).abs();
        let small = self.r.abs() * (6.0 * r).powf(2.0 / 3.0) / 2.0;
        let j = largest_jerk(big, small, self.limit);
        j.is_finite().then(|| j.powf(2.0 / 3.0) * (6.0 * ds).cbrt())
    }
}

/// The largest `j ≥ 0` with `A j + C j^{1/3} ≤ R` (bisection; `∞` when nothing bounds it).
fn largest_jerk(big: f64, small: f64, limit: f64) -> f64 {
    if big <= 0.0 && small <= 0.0 {
        return f64::INFINITY;
    }
    let f = |j: f64| big * j + small * j.cbrt() - limit;
    let mut hi = 1.0;
    while f(hi) < 0.0 && hi < 1e300 {
        hi *= 4.0;
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) <= 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-15 * hi {
            break;
        }
    }
    lo
}

/// One checked point: interval k at offset `σ` (0, `Δs/2` or `Δs`), on the interval's side.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedPoint {
    /// The interval.
    pub interval: usize,
    /// Offset into it.
    pub sigma: f64,
    /// Path parameter `s_k + σ`.
    pub s: f64,
    /// `q'` there.
    pub dq: Vec<f64>,
    /// `q''` there.
    pub ddq: Vec<f64>,
    /// `q'''` on the interval's side.
    pub dddq: Vec<f64>,
    /// Linear rows of the second-order limits (at the start and end points of an interval they
    /// repeat the neighbour's: `s̈` and `b` are continuous, and so is `q''`).
    pub rows: Vec<PointRow>,
    /// The cap on `b` from the speed limits (∞ without).
    pub cap: f64,
    /// The jerk and torque-rate forms.
    pub rates: Vec<RateForm>,
}

/// A stretch of the path where one limit's component is narrowed by `factor` (< 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Zone {
    /// Start of the stretch.
    pub from: f64,
    /// End of the stretch.
    pub to: f64,
    /// The limit.
    pub kind: LimitKind,
    /// Its component.
    pub component: usize,
    /// The factor on its bounds.
    pub factor: f64,
}

impl Zone {
    fn apply(&self, p: &mut CheckedPoint) {
        let f = self.factor;
        for r in p.rows.iter_mut() {
            if r.kind == self.kind && r.component == self.component {
                r.lo = (r.lo + r.offset) * f - r.offset;
                r.hi = (r.hi + r.offset) * f - r.offset;
            }
        }
        for form in p.rates.iter_mut() {
            if form.kind == self.kind && form.component == self.component {
                form.limit *= f;
            }
        }
        if matches!(
            self.kind,
            LimitKind::Velocity | LimitKind::ToolSpeed | LimitKind::ToolAngularSpeed
        ) {
            p.cap *= f * f;
        }
    }
}

/// Every checked point of a grid, in order of interval and offset.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedPoints {
    /// Grid points.
    pub s: Vec<f64>,
    /// The points, three per interval (start, midpoint, end).
    pub points: Vec<CheckedPoint>,
}

/// The kinds of limits the third-order program takes (formulation §8); the others are refused
/// with the limit's key by [`refuse_unsupported`].
fn supported(form: &Form<'_>) -> bool {
    matches!(form, Form::Linear(_) | Form::Cap(_))
}

/// Refuses limits the third-order program cannot take yet, naming the key.
pub fn refuse_unsupported(problem: &Problem, limits: &LimitSet) -> Result<()> {
    if let Some(c) = limits.iter().find(|c| !supported(&c.form())) {
        return Err(Error::invalid(
            c.kind().field(),
            "cannot be combined with jerk or torque-rate limits yet (the third-order program takes torque, joint velocity and acceleration, and tool speed limits); drop one of them",
        ));
    }
    if problem.robot.viscous_friction().is_some() && problem.limits.has_third_order() {
        return Err(Error::invalid(
            "robot.viscous",
            "viscous friction cannot be combined with jerk or torque-rate limits yet; drop one of them",
        ));
    }
    if problem.objective.torque_variation > 0.0 {
        return Err(Error::invalid(
            "objective.torque_variation",
            "cannot be combined with jerk or torque-rate limits yet (a torque-rate limit bounds the same quantity); use limits.torque_rate instead",
        ));
    }
    Ok(())
}

impl CheckedPoints {
    /// Evaluates path and model at both ends and the midpoint of every interval of `s`.
    pub fn evaluate(problem: &Problem, limits: &LimitSet, s: &[f64]) -> Result<Self> {
        let mut points = Vec::with_capacity(3 * s.len());
        for k in 0..s.len() - 1 {
            let ds = s[k + 1] - s[k];
            for (sigma, side) in [
                (0.0, Side::After),
                (0.5 * ds, Side::After),
                (ds, Side::Before),
            ] {
                points.push(point(problem, limits, k, s[k], sigma, side)?);
            }
        }
        Ok(CheckedPoints {
            s: s.to_vec(),
            points,
        })
    }

    /// Narrows the limits of each zone (formulation §8.4: where halving the intervals does not
    /// bring a value between checked points within the tolerance, as at a start from rest whose
    /// shape does not change with the interval's width).
    pub fn tighten(&mut self, zones: &[Zone]) {
        for z in zones {
            for p in self
                .points
                .iter_mut()
                .filter(|p| p.s >= z.from && p.s <= z.to)
            {
                z.apply(p);
            }
        }
    }

    /// The point at interval k's start (0), midpoint (1) or end (2).
    pub fn at(&self, k: usize, which: usize) -> &CheckedPoint {
        &self.points[3 * k + which]
    }

    /// Number of intervals.
    pub fn intervals(&self) -> usize {
        self.s.len() - 1
    }
}

fn point(
    problem: &Problem,
    limits: &LimitSet,
    k: usize,
    s_k: f64,
    sigma: f64,
    side: Side,
) -> Result<CheckedPoint> {
    let (robot, path) = (problem.robot.as_ref(), problem.path.as_ref());
    let n = robot.dof();
    let s = s_k + sigma;
    let (mut q, mut dq, mut ddq, mut dddq) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    path.eval(s, &mut q, &mut dq, &mut ddq)?;
    path.third_derivative(s, side, &mut dddq)?;
    let coeffs = robot
        .has_dynamics()
        .then(|| coefficients(robot, [&q, &dq, &ddq, &dddq]));
    let mut rates = Vec::new();
    if let Some(jerk) = &problem.limits.jerk {
        for i in 0..n {
            rates.push(RateForm {
                u: dq[i],
                v: 3.0 * ddq[i],
                w: dddq[i],
                r: 0.0,
                limit: jerk[i],
                kind: LimitKind::Jerk,
                component: i,
            });
        }
    }
    if let (Some(rate), Some([m, c, _g, dm, dc, dg])) = (&problem.limits.torque_rate, &coeffs) {
        for i in 0..n {
            rates.push(RateForm {
                u: m[i],
                v: dm[i] + 2.0 * c[i],
                w: dc[i],
                r: dg[i],
                limit: rate[i],
                kind: LimitKind::TorqueRate,
                component: i,
            });
        }
    }
    let probe = Probe {
        q: &q,
        dq: &dq,
        ddq: &ddq,
        mcg: coeffs.as_ref().map(|c| [&c[0][..], &c[1][..], &c[2][..]]),
        s,
    };
    let (rows, cap) = probe.rows(limits);
    Ok(CheckedPoint {
        interval: k,
        sigma,
        s,
        dq,
        ddq,
        dddq,
        rows,
        cap,
        rates,
    })
}

/// `m, c, g` and their s-derivatives `m', c', g'` at a point.
fn coefficients(robot: &dyn Robot, [q, dq, ddq, dddq]: [&[f64]; 4]) -> [Vec<f64>; 6] {
    let n = q.len();
    let mut out: [Vec<f64>; 6] = std::array::from_fn(|_| vec![0.0; n]);
    let [m, c, g, dm, dc, dg] = &mut out;
    robot.path_coefficients(q, dq, ddq, &mut PathCoefficients { m, c, g });
    robot.path_coefficient_rates(
        q,
        dq,
        ddq,
        dddq,
        &mut PathCoefficients {
            m: dm,
            c: dc,
            g: dg,
        },
    );
    out
}

/// The model at a point, to read each limit's value at chosen `(a, b)`: a linear kind's value
/// is `α a + β b + offset` and a speed cap's `v √b`, so three probes give their rows.
struct Probe<'a> {
    q: &'a [f64],
    dq: &'a [f64],
    ddq: &'a [f64],
    mcg: Option<[&'a [f64]; 3]>,
    s: f64,
}

impl Probe<'_> {
    /// Each limit's values at `(a, b)`.
    fn values(&self, limits: &LimitSet, a: f64, b: f64, out: &mut Vec<Vec<f64>>) {
        let n = self.q.len();
        let sd = b.sqrt();
        let qd: Vec<f64> = self.dq.iter().map(|d| d * sd).collect();
        let qdd: Vec<f64> = (0..n).map(|i| self.dq[i] * a + self.ddq[i] * b).collect();
        let tau: Vec<f64> = match self.mcg {
            Some([m, c, g]) => (0..n).map(|i| m[i] * a + c[i] * b + g[i]).collect(),
            None => vec![f64::NAN; n],
        };
        let state = State {
            s: self.s,
            b,
            sd,
            sdd: a,
            q: self.q,
            qd: &qd,
            qdd: &qdd,
            tau: &tau,
        };
        limits.values_into(&state, out);
    }

    /// The linear rows of the linear kinds and the smallest speed cap.
    fn rows(&self, limits: &LimitSet) -> (Vec<PointRow>, f64) {
        let (mut at0, mut at_a, mut at_b) = (Vec::new(), Vec::new(), Vec::new());
        self.values(limits, 0.0, 0.0, &mut at0);
        self.values(limits, 1.0, 0.0, &mut at_a);
        self.values(limits, 0.0, 1.0, &mut at_b);
        let (mut rows, mut cap) = (Vec::new(), f64::INFINITY);
        for (ci, c) in limits.iter().enumerate() {
            for i in 0..c.components() {
                let (lo, hi) = c.bounds(i);
                match c.form() {
                    Form::Linear(_) => {
                        let offset = at0[ci][i];
                        rows.push(PointRow {
                            alpha: at_a[ci][i] - offset,
                            beta: at_b[ci][i] - offset,
                            lo: lo - offset,
                            hi: hi - offset,
                            offset,
                            kind: c.kind(),
                            component: i,
                        });
                    }
                    Form::Cap(_) => {
                        let v = at_b[ci][i];
                        let bound = if v > 0.0 { hi } else { lo };
                        if v != 0.0 {
                            cap = cap.min((bound / v).powi(2));
                        }
                    }
                    Form::Sqrt(_) | Form::Cone(_) => {}
                }
            }
        }
        (rows, cap)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn largest_jerk_solves_its_equation() {
        let j = largest_jerk(2.0, 3.0, 10.0);
        assert!((2.0 * j + 3.0 * j.cbrt() - 10.0).abs() < 1e-12, "{j}");
        assert_eq!(largest_jerk(0.0, 0.0, 1.0), f64::INFINITY);
        assert!((largest_jerk(2.0, 0.0, 10.0) - 5.0).abs() < 1e-12);
    }
}
