//! Sequential convex programming for limits with `√b` terms (Debrouwere et al., "Time-optimal
//! path following for robots with convex–concave constraints using sequential convex
//! programming", IEEE TRO 2013).
//!
//! Viscous friction, motor torque–speed lines and power limits put `ṡ = √b` into the limits.
//! On interval k, with `b̂ = (b_k + b_{k+1})/2` and `a = a_k`, each side of such a limit is one
//! [`SqrtRow`]
//!
//! ```text
//!     α a + β b̂ + e √b̂ + h / √b̂ ≤ r,        h ≤ 0,
//! ```
//!
//! `α a + β b̂` linear, `h/√b̂` concave (`h ≤ 0`), `e √b̂` concave for `e ≥ 0` and convex for
//! `e < 0`. Each subproblem replaces the row by linear rows that imply it (conservative) and
//! that are exact at the current iterate's `b̂₀`:
//!
//! - `e ≥ 0`: `√b̂ ≤ √b̂₀/2 + b̂/(2√b̂₀)` (the tangent of a concave function bounds it above);
//! - `h < 0`: `1/√b̂ ≥ (3b̂₀ − b̂)/(2 b̂₀^{3/2})` (the tangent of a convex function bounds it below);
//! - `e < 0`: `√b̂ ≥ φ(b̂)`, `φ` the piecewise-linear interpolant of `√` on nodes around `b̂₀`
//!   (node `b̂₀` itself included), flat at `√β_J` beyond the last node `β_J`: concave, so
//!   `e φ ≥ e √` becomes one linear row per segment. Exact at `b̂₀`, valid for every `b̂ ≥ 0`.
//!
//! Every subproblem's rows are therefore linear in `(a, b̂)`: the reachability solver serves
//! time-only problems and the SOCP the rest, unchanged. Every iterate satisfies the true rows,
//! and the previous iterate is feasible for the next subproblem, so the duration never
//! increases (up to the subproblem solver's own optimality gap). The first subproblem
//! linearizes at the optimum without the `√b` terms (shrunk towards rest while infeasible),
//! with `√b̂ ≥ 0` on the convex side.

use std::time::{Duration, Instant};

use crate::constraints::{Constraints, Row};
use crate::error::{Error, InfeasibleAt, LimitKind, Result};
use crate::problem::{Limits, Objective};
use crate::profile::Profile;
use crate::samples::PathSamples;
use crate::solve::{self, SolverReport, SolverSettings};

/// One side of a limit with `√b` terms on interval `k`:
/// `α a + β b̂ + e √b̂ + h / √b̂ ≤ r` with `h ≤ 0` (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SqrtRow {
    pub k: usize,
    pub alpha: f64,
    pub beta: f64,
    pub e: f64,
    pub h: f64,
    pub r: f64,
    /// The size of the limit (for relative violations; for power rows `P/|q'|`).
    pub scale: f64,
    pub kind: LimitKind,
    pub joint: usize,
    /// Whether the row bounds the torque from above (`+τ ≤ …`) or from below (`−τ ≤ …`): the
    /// linear rows keep that orientation, so that back-offs on torque rows apply to them.
    pub upper: bool,
}

impl SqrtRow {
    /// `α a + β b̂ + e √b̂ + h/√b̂ − r` at `(a, b̂)`: ≤ 0 where the row holds.
    pub fn excess(&self, a: f64, b_mid: f64) -> f64 {
        let b = b_mid.max(0.0);
        let root = b.sqrt();
        let inverse = if self.h == 0.0 {
            0.0
        } else if root > 0.0 {
            self.h / root
        } else {
            f64::NEG_INFINITY
        };
        self.alpha * a + self.beta * b + self.e * root + inverse - self.r
    }

    /// The excess relative to the limit: torque over `scale`, or for a power row (`h < 0`,
    /// `−h = P/|q'|`) power over `P`, i.e. `excess · √b̂ / (−h)`.
    pub fn relative_excess(&self, a: f64, b_mid: f64) -> f64 {
        let excess = self.excess(a, b_mid);
        if self.h < 0.0 {
            if b_mid <= 0.0 {
                return -1.0; // no power at rest
            }
            excess * b_mid.sqrt() / -self.h
        } else {
            excess / self.scale.max(f64::MIN_POSITIVE)
        }
    }
}

/// Actuator limits whose bounds depend on the joint speed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SpeedDependentLimits {
    /// The torque–speed line `|τᵢ| ≤ stallᵢ (1 − |q̇ᵢ|/no_loadᵢ)`: `(stall, no_load_speed)`.
    pub torque_speed: Option<(Vec<f64>, Vec<f64>)>,
    /// Power `|τᵢ q̇ᵢ| ≤ Pᵢ` (W).
    pub power: Option<Vec<f64>>,
}

impl SpeedDependentLimits {
    /// True when neither limit is set.
    pub fn is_empty(&self) -> bool {
        self.torque_speed.is_none() && self.power.is_none()
    }

    /// Checks lengths and signs against `dof`.
    pub fn validate(&self, dof: usize) -> Result<()> {
        use crate::error::{check_len, check_positive};
        if let Some((stall, no_load)) = &self.torque_speed {
            check_len("limits.torque_speed.stall", stall, dof)?;
            check_positive("limits.torque_speed.stall", stall)?;
            check_len("limits.torque_speed.no_load_speed", no_load, dof)?;
            check_positive("limits.torque_speed.no_load_speed", no_load)?;
        }
        if let Some(p) = &self.power {
            check_len("limits.power", p, dof)?;
            check_positive("limits.power", p)?;
        }
        Ok(())
    }
}

/// The two sides of the torque limit with viscous friction, `lo ≤ m a + c b̂ + g + d √b̂ ≤ hi`,
/// for every interval and joint; empty when the samples have no viscous term.
pub fn viscous_torque_rows(samples: &PathSamples, limits: &Limits) -> Vec<SqrtRow> {
    let Some(d) = &samples.d else {
        return Vec::new();
    };
    let n = samples.dof;
    let mut out = Vec::with_capacity(2 * d.len());
    for k in 0..samples.intervals() {
        for i in 0..n {
            let j = k * n + i;
            let (m, c, g, d) = (samples.m[j], samples.c[j], samples.g[j], d[j]);
            let (lo, hi) = (limits.torque_min[i], limits.torque_max[i]);
            let scale = lo.abs().max(hi.abs());
            let row = |sign: f64, r: f64| SqrtRow {
                k,
                alpha: sign * m,
                beta: sign * c,
                e: sign * d,
                h: 0.0,
                r,
                scale,
                kind: LimitKind::Torque,
                joint: i,
                upper: sign > 0.0,
            };
            out.push(row(1.0, hi - g));
            out.push(row(-1.0, g - lo));
        }
    }
    out
}

/// The torque–speed line `|τᵢ| ≤ Sᵢ − (Sᵢ/ωᵢ) |q'ᵢ| √b̂` with `τ` including viscous friction.
pub fn torque_speed_rows(samples: &PathSamples, stall: &[f64], no_load: &[f64]) -> Vec<SqrtRow> {
    let n = samples.dof;
    let mut out = Vec::with_capacity(2 * samples.m.len());
    for k in 0..samples.intervals() {
        for i in 0..n {
            let j = k * n + i;
            let (m, c, g) = (samples.m[j], samples.c[j], samples.g[j]);
            let d = samples.d.as_ref().map_or(0.0, |d| d[j]);
            let slope = stall[i] / no_load[i] * samples.mid_dq[j].abs();
            let row = |sign: f64| SqrtRow {
                k,
                alpha: sign * m,
                beta: sign * c,
                e: sign * d + slope,
                h: 0.0,
                r: stall[i] - sign * g,
                scale: stall[i],
                kind: LimitKind::Torque,
                joint: i,
                upper: sign > 0.0,
            };
            out.push(row(1.0));
            out.push(row(-1.0));
        }
    }
    out
}

/// The power limit `|τᵢ q̇ᵢ| ≤ Pᵢ` as `±τᵢ ≤ Pᵢ / (|q'ᵢ| √b̂)` (both sides of one form), with
/// `τ` including viscous friction. A row is left out where it cannot bind: where even at the
/// largest `b̂` allowed by `b_cap[k]` the bound `Pᵢ/(|q'ᵢ|√b̂)` stays above `torque[i]`, the
/// largest torque the other rows allow (joints at rest on the path, `q' = 0`, included).
pub fn power_rows(
    samples: &PathSamples,
    power: &[f64],
    torque: &[f64],
    b_cap: &[f64],
) -> Vec<SqrtRow> {
    let n = samples.dof;
    let mut out = Vec::with_capacity(2 * samples.m.len());
    for (k, cap) in b_cap.iter().enumerate().take(samples.intervals()) {
        for (i, &limit) in power.iter().enumerate().take(n) {
            let j = k * n + i;
            let speed = samples.mid_dq[j].abs();
            if speed * cap.sqrt() * torque[i] <= limit {
                continue;
            }
            let (m, c, g) = (samples.m[j], samples.c[j], samples.g[j]);
            let d = samples.d.as_ref().map_or(0.0, |d| d[j]);
            let row = |sign: f64| SqrtRow {
                k,
                alpha: sign * m,
                beta: sign * c,
                e: sign * d,
                h: -limit / speed,
                r: -sign * g,
                scale: limit / speed,
                kind: LimitKind::Torque,
                joint: i,
                upper: sign > 0.0,
            };
            out.push(row(1.0));
            out.push(row(-1.0));
        }
    }
    out
}

/// Multiples of `b̂₀` where the convex side's interpolant of `√` has its nodes (with 0): dense
/// next to `b̂₀`, so that its kink there is small, sparse further out.
const NODES: [f64; 12] = [
    0.3, 0.6, 0.85, 0.97, 0.999, 1.0, 1.001, 1.03, 1.15, 1.5, 2.5, 6.0,
];

/// Smallest linearization point, relative to the largest `b̂₀` (tangents need `b̂₀ > 0`).
const MIN_REFERENCE: f64 = 1e-12;

/// Appends linear rows that imply `row` and are exact at `b_ref` (`None`: the first step,
/// with the tangents at `first` and `√b̂ ≥ 0` on the convex side).
fn linearize(row: &SqrtRow, b_ref: f64, first: bool, out: &mut Vec<Row>) {
    let (mut beta, mut r) = (row.beta, row.r);
    let root = b_ref.sqrt();
    if row.h < 0.0 {
        // h/√b̂ ≤ h (3b̂₀ − b̂)/(2 b̂₀^{3/2})
        beta -= row.h / (2.0 * b_ref * root);
        r -= 1.5 * row.h / root;
    }
    let push = |beta: f64, r: f64, out: &mut Vec<Row>| {
        out.push(if row.upper {
            Row {
                alpha: row.alpha,
                beta,
                lo: f64::NEG_INFINITY,
                hi: r,
                kind: row.kind,
                joint: row.joint,
            }
        } else {
            Row {
                alpha: -row.alpha,
                beta: -beta,
                lo: -r,
                hi: f64::INFINITY,
                kind: row.kind,
                joint: row.joint,
            }
        })
    };
    if row.e >= 0.0 {
        // e √b̂ ≤ e (√b̂₀/2 + b̂/(2√b̂₀))
        push(beta + row.e / (2.0 * root), r - 0.5 * row.e * root, out);
    } else if first {
        // e √b̂ ≤ 0
        push(beta, r, out);
    } else {
        // e √b̂ ≤ e φ(b̂) = max over the segments of e (p_j + q_j b̂), and e √β_J beyond
        let (mut x0, mut y0) = (0.0, 0.0);
        for f in NODES {
            let x1 = f * b_ref;
            let y1 = x1.sqrt();
            let slope = (y1 - y0) / (x1 - x0);
            push(beta + row.e * slope, r - row.e * (y0 - slope * x0), out);
            (x0, y0) = (x1, y1);
        }
        push(beta, r - row.e * y0, out);
    }
}

/// The subproblem: `base`'s rows plus every [`SqrtRow`] linearized at `b_ref` (per interval).
pub fn linearized_constraints(
    base: &Constraints,
    rows: &[SqrtRow],
    b_ref: &[f64],
    first: bool,
) -> Result<Constraints> {
    let intervals = base.intervals();
    let mut order: Vec<usize> = (0..rows.len()).collect();
    order.sort_by_key(|&x| rows[x].k);
    let mut out = base.clone();
    out.rows = Vec::with_capacity(base.rows.len() + rows.len() * 2);
    out.row_start = Vec::with_capacity(intervals + 1);
    let mut next = 0;
    let mut linear = Vec::new();
    for (k, &reference) in b_ref.iter().enumerate().take(intervals) {
        out.row_start.push(out.rows.len());
        out.rows.extend_from_slice(base.interval_rows(k));
        while next < order.len() && rows[order[next]].k == k {
            let row = &rows[order[next]];
            linear.clear();
            linearize(row, reference, first, &mut linear);
            for lin in &linear {
                keep_row(&mut out.rows, *lin, row.scale, base.s[k])?;
            }
            next += 1;
        }
    }
    out.row_start.push(out.rows.len());
    Ok(out)
}

/// Adds a linear row unless it does not depend on `(a, b̂)` and holds; an error if it does not
/// depend on them and fails (a static load beyond the limit).
fn keep_row(rows: &mut Vec<Row>, row: Row, scale: f64, s: f64) -> Result<()> {
    let tiny = 1e-12 * (1.0 + scale);
    if row.alpha.abs() > tiny || row.beta.abs() > tiny {
        rows.push(row);
        return Ok(());
    }
    let excess = row.lo.max(-row.hi);
    if excess <= 0.0 {
        return Ok(());
    }
    Err(Error::Infeasible(InfeasibleAt {
        s,
        joint: Some(row.joint),
        limit: row.kind,
        detail: format!(
            "the static load exceeds joint {}'s torque limit with friction by {excess:.6} whatever the speed; widen the limit",
            row.joint + 1,
        ),
    }))
}

/// The rows with `√b` terms of `samples` under `limits` and `extra`: the viscous torque rows
/// (when the robot has viscous friction), the torque–speed and power rows (when set).
pub fn sqrt_rows(
    samples: &PathSamples,
    limits: &Limits,
    extra: &SpeedDependentLimits,
) -> Vec<SqrtRow> {
    let mut rows = viscous_torque_rows(samples, limits);
    if let Some((stall, no_load)) = &extra.torque_speed {
        rows.extend(torque_speed_rows(samples, stall, no_load));
    }
    if let Some(power) = &extra.power {
        let torque = largest_torques(limits, extra);
        let b_cap = midpoint_speed_caps(samples, limits, extra);
        rows.extend(power_rows(samples, power, &torque, &b_cap));
    }
    rows
}

/// Per joint, the largest `|τ|` the torque (and torque–speed) limits allow.
fn largest_torques(limits: &Limits, extra: &SpeedDependentLimits) -> Vec<f64> {
    (0..limits.torque_max.len())
        .map(|i| {
            let torque = limits.torque_max[i].abs().max(limits.torque_min[i].abs());
            match &extra.torque_speed {
                Some((stall, _)) => torque.min(stall[i]),
                None => torque,
            }
        })
        .collect()
}

/// Per interval, an upper bound on `b̂` that the other limits imply: the joint velocity limits
/// at both ends (`b̂ ≤ max(b̄_k, b̄_{k+1})`) and the no-load speeds at the midpoint (the two
/// torque–speed rows add up to `|q̇ᵢ| ≤ ωᵢ`); ∞ without either.
fn midpoint_speed_caps(
    samples: &PathSamples,
    limits: &Limits,
    extra: &SpeedDependentLimits,
) -> Vec<f64> {
    let n = samples.dof;
    let at_point = |k: usize| -> f64 {
        let Some(v) = &limits.velocity else {
            return f64::INFINITY;
        };
        let dq = samples.at(&samples.dq, k);
        (0..n)
            .map(|i| v[i] * v[i] / (dq[i] * dq[i]))
            .fold(f64::INFINITY, f64::min)
    };
    (0..samples.intervals())
        .map(|k| {
            let mut cap = at_point(k).max(at_point(k + 1));
            if let Some((_, no_load)) = &extra.torque_speed {
                let dq = samples.at(&samples.mid_dq, k);
                for i in 0..n {
                    cap = cap.min(no_load[i] * no_load[i] / (dq[i] * dq[i]));
                }
            }
            cap
        })
        .collect()
}

/// `plain` without its torque rows: with viscous friction they are among the [`SqrtRow`]s.
fn without_torque_rows(plain: &Constraints) -> Constraints {
    let mut out = plain.clone();
    out.rows.clear();
    out.row_start.clear();
    for k in 0..plain.intervals() {
        out.row_start.push(out.rows.len());
        out.rows.extend(
            plain
                .interval_rows(k)
                .iter()
                .filter(|r| r.kind != LimitKind::Torque),
        );
    }
    out.row_start.push(out.rows.len());
    out
}

/// Largest relative excess `max(0, excess/scale)` of `rows` on `profile` (0: all hold).
pub fn max_violation(rows: &[SqrtRow], profile: &Profile) -> f64 {
    rows.iter()
        .map(|row| {
            let b_mid = 0.5 * (profile.b[row.k] + profile.b[row.k + 1]);
            row.relative_excess(profile.a[row.k], b_mid)
        })
        .fold(0.0, f64::max)
}

/// SCP settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ScpSettings {
    /// Stop when the relative duration change of one iteration is at most this.
    pub tolerance: f64,
    /// Subproblems solved at most (the first, conservative one included).
    pub max_iterations: usize,
}

impl Default for ScpSettings {
    fn default() -> Self {
        ScpSettings {
            tolerance: 1e-7,
            max_iterations: 50,
        }
    }
}

/// What the SCP did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ScpReport {
    /// Subproblems solved (accepted iterates).
    pub iterations: usize,
    /// Duration after each accepted iterate (non-increasing).
    pub durations: Vec<f64>,
    /// Relative change of the last iteration, `(T_{j−1} − T_j)/T_j` (negative when the last
    /// subproblem came back slower, by its solver's tolerance, and was not accepted).
    pub final_change: f64,
    /// Whether the relative change reached the tolerance (else the iteration cap stopped it,
    /// or a subproblem failed to improve).
    pub converged: bool,
    /// Largest relative excess of the true (nonlinear) rows over every accepted iterate.
    pub max_violation: f64,
    /// Times the first linearization point was shrunk towards rest before a feasible start.
    pub start_shrinks: usize,
    /// Why the iteration stopped: `"converged"`, `"iteration cap"`, `"no decrease …"` (the
    /// subproblem solver's gap exceeded the progress) or `"subproblem failed: …"`.
    pub stop: String,
    #[serde(skip)]
    pub solve_time: Duration,
}

/// The SCP result: the last iterate, its solver report, and the SCP report.
#[derive(Debug, Clone)]
pub struct ScpOutcome {
    pub profile: Profile,
    pub report: SolverReport,
    pub constraints: Constraints,
    pub scp: ScpReport,
    /// Every accepted iterate, first to last (at most [`ScpSettings::max_iterations`]).
    pub iterates: Vec<Profile>,
}

/// Runs the SCP on `plain` (the rows of [`Constraints::build`], whose torque rows lack the
/// viscous term and give the first linearization point) plus `rows`, time-optimal or with the
/// objective's weights (any subproblem solver [`solve::solve_profile`] accepts).
pub fn solve_scp(
    samples: &PathSamples,
    plain: &Constraints,
    rows: &[SqrtRow],
    objective: &Objective,
    limits: &Limits,
    settings: &SolverSettings,
    scp: &ScpSettings,
) -> Result<ScpOutcome> {
    let started = Instant::now();
    let subproblem = |cons: &Constraints| -> Result<(Profile, SolverReport)> {
        let (mut profile, report) =
            solve::solve_profile(samples, cons, objective, limits, settings)?;
        profile.pin_ends(cons.b_start, cons.b_end);
        Ok((profile, report))
    };
    // The reference: the optimum without the √b terms.
    let (reference, _) = subproblem(plain)?;
    let stripped;
    let base = if samples.d.is_some() {
        stripped = without_torque_rows(plain);
        &stripped
    } else {
        plain
    };
    let mut b_ref = midpoint_speeds(&reference);
    let mut shrinks = 0;
    let (mut profile, mut report, mut cons) = loop {
        let cons = linearized_constraints(base, rows, &b_ref, true)?;
        match subproblem(&cons) {
            Ok((p, r)) => break (p, r, cons),
            Err(e @ (Error::Infeasible(_) | Error::InfeasibleUnlocated { .. })) => {
                if shrinks >= 8 {
                    return Err(e);
                }
                shrinks += 1;
                b_ref.iter_mut().for_each(|b| *b *= 0.25);
            }
            Err(e) => return Err(e),
        }
    };
    let mut duration = profile.duration()?;
    let mut iterates = vec![profile.clone()];
    let mut out = ScpReport {
        iterations: 1,
        durations: vec![duration],
        final_change: f64::INFINITY,
        converged: false,
        max_violation: max_violation(rows, &profile),
        start_shrinks: shrinks,
        stop: "iteration cap".into(),
        solve_time: Duration::ZERO,
    };
    while out.iterations < scp.max_iterations {
        let b_ref = midpoint_speeds(&profile);
        let next_cons = linearized_constraints(base, rows, &b_ref, false)?;
        let (next, next_report) = match subproblem(&next_cons) {
            Ok(solved) => solved,
            Err(e) => {
                // the last iterate stands (it is feasible); say why it is the last
                out.stop = format!("subproblem failed: {e}");
                break;
            }
        };
        let next_duration = next.duration()?;
        let change = (duration - next_duration) / next_duration;
        if change < 0.0 {
            // the subproblem solver's own tolerance or gap: keep the better iterate, and call
            // it converged when the rise is within the tolerance
            out.final_change = change;
            out.converged = -change <= scp.tolerance;
            out.stop = if out.converged {
                "converged".into()
            } else {
                format!("no decrease (next {next_duration:.12} s)")
            };
            break;
        }
        out.final_change = change;
        out.iterations += 1;
        out.durations.push(next_duration);
        out.max_violation = out.max_violation.max(max_violation(rows, &next));
        iterates.push(next.clone());
        (profile, report, cons, duration) = (next, next_report, next_cons, next_duration);
        if out.final_change <= scp.tolerance {
            out.converged = true;
            out.stop = "converged".into();
            break;
        }
    }
    out.solve_time = started.elapsed();
    Ok(ScpOutcome {
        profile,
        report,
        constraints: cons,
        scp: out,
        iterates,
    })
}

/// `b̂_k = (b_k + b_{k+1})/2`, floored at a tiny fraction of the largest (tangents need > 0).
fn midpoint_speeds(profile: &Profile) -> Vec<f64> {
    let mut mid: Vec<f64> = profile.b.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    let floor = MIN_REFERENCE * mid.iter().copied().fold(1.0, f64::max);
    mid.iter_mut().for_each(|b| *b = b.max(floor));
    mid
}

/// Joint-space waypoints of the UR5 example (`examples/ur5_damping.toml`, rad), shared with the
/// SCP tests and the peer script.
pub const UR5_WAYPOINTS: [[f64; 6]; 5] = [
    [0.0, -1.57, 1.57, -1.57, -1.57, 0.0],
    [0.8, -1.2, 1.2, -1.0, -1.2, 0.5],
    [1.5, -0.8, 0.6, -0.8, -0.8, 1.0],
    [0.9, -1.4, 1.6, -1.8, -1.5, 0.3],
    [0.2, -1.0, 1.0, -1.2, -1.4, -0.4],
];
