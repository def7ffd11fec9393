//! The last resort: rows tightened by the measured excess, and the error that names the
//! limit when even that does not hold.

#[allow(unused_imports)]
use super::*;
use crate::error::{Excess, GuaranteeBudget, TighteningOutcome};

impl<'a> Run<'a> {
    /// The last resort: the last grid's rows tightened by the measured excess, re-solved while
    /// rounds remain.
    pub(super) fn tighten(
        &mut self,
        mut solution: Solution,
        mut trajectory: Trajectory,
        mut found: Findings,
        solver: &dyn Solver,
    ) -> Result<(Solution, Trajectory, Findings)> {
        // the rows to tighten are those the solution solves: for limits with √b terms, the
        // last subproblem of the sequential convex programming, not the first build
        let base = if solution.discrete().is_linearized() {
            solution.discrete().clone()
        } else {
            match self.current.clone() {
                Some(base) => base,
                None => return Ok((solution, trajectory, found)),
            }
        };
        let scp = solution.scp().cloned();
        // the measured excess alone, and with the interval bounds: the bounds are tried first,
        // and dropped for good if the rows they tighten leave no feasible motion
        let mut backoff = Backoff::new(base.constraints());
        let mut bounded = Some(Backoff::new(base.constraints()));
        let tol = self.guarantee.tolerance;
        while !found.within(tol) && self.durations.len() < self.guarantee.max_rounds {
            self.back_off(&solution, &trajectory, &mut backoff);
            if let Some(b) = bounded.as_mut() {
                self.back_off(&solution, &trajectory, b);
                for excess in &found.interior {
                    record_bound_backoff(&solution, excess, b);
                }
            }
            let mut next = None;
            for with_bounds in [true, false] {
                let chosen = match (with_bounds, bounded.as_ref()) {
                    (true, Some(b)) => b,
                    (true, None) => continue,
                    (false, _) => &backoff,
                };
                let rows = base.constraints().tightened(chosen, self.set(), tol);
                let problem = Arc::new(base.with_constraints(rows));
                // tightened rows may be infeasible: the last solution stands (and is reported)
                match crate::strategy::scp::solve_discrete(
                    problem,
                    solver,
                    Some(solution.profile()),
                ) {
                    Ok(solved) => {
                        next = Some(solved);
                        break;
                    }
                    Err(Error::Infeasible(_) | Error::InfeasibleUnlocated { .. })
                        if with_bounds =>
                    {
                        bounded = None;
                    }
                    Err(Error::Infeasible(_) | Error::InfeasibleUnlocated { .. }) => break,
                    Err(e) => return Err(e),
                }
            }
            let Some(next) = next else {
                self.tightened_infeasible = true;
                break;
            };
            self.record(&next);
            trajectory = next.trajectory(self.rate_hz)?;
            solution = match next.scp() {
                Some(_) => next,
                None => next.with_scp(scp.clone()),
            };
            found = self.check_grid(solution.profile());
            self.check_all(&solution, &trajectory, &mut found)?;
        }
        Ok((solution, trajectory, found))
    }
    /// Adds the excess of every grid side and sample of `sol` to `backoff`.
    pub(super) fn back_off(&self, sol: &Solution, tr: &Trajectory, backoff: &mut Backoff) {
        let p = sol.profile();
        let intervals = p.intervals();
        let mut motion = Motion::new(self.samples.dof);
        for k in 0..=intervals {
            let b = p.b()[k];
            for side in [k.checked_sub(1), (k < intervals).then_some(k)]
                .into_iter()
                .flatten()
            {
                let a = p.a()[side];
                self.coefficients
                    .motion(&self.samples, (k, side < k), a, b, &mut motion);
                let state = motion.state(&self.samples, k, a, b);
                record_backoff(sol, side, &state, backoff);
            }
        }
        for j in 0..tr.len() {
            let k = p.s().partition_point(|&s| s <= tr.s[j]).clamp(1, intervals) - 1;
            record_backoff(sol, k, &tr.state(j), backoff);
        }
    }
}

/// What `state`, a point of interval k, needs taken off the rows of `sol`'s problem, for each
/// kind as its [`Tightening`] says.
pub(super) fn record_backoff(sol: &Solution, k: usize, state: &State<'_>, backoff: &mut Backoff) {
    let (limits, rows, p) = (sol.limits(), sol.constraints(), sol.profile());
    let values = limits.values(state);
    let (a, b_mid) = (p.a()[k], p.b_mid(k));
    for index in rows.interval_row_range(k) {
        let r = &rows.rows()[index];
        let v = values[r.source][r.component];
        let (lo, hi) = limits.get(r.source).bounds(r.component);
        let mid = r.value(a, b_mid) + r.offset;
        let above = if v > hi { v - mid } else { 0.0 };
        let below = if v < lo { mid - v } else { 0.0 };
        backoff.raise_row(index, above, below);
    }
    for index in rows.interval_cone_range(k) {
        let cone = &rows.interval_cones(k)[index - rows.interval_cone_range(k).start];
        let v = values[cone.source][cone.component];
        let (_, hi) = limits.get(cone.source).bounds(cone.component);
        if v > hi {
            backoff.raise_cone(index, v - cone.norm(a, b_mid));
        }
    }
    for (source, c) in limits.iter().enumerate() {
        if c.tightening() != Tightening::SpeedCap {
            continue;
        }
        for (i, &v) in values[source].iter().enumerate() {
            let (lo, hi) = c.bounds(i);
            if v > hi || v < lo {
                // b is linear on the interval: capping both ends caps b at this point
                let limit = if v > 0.0 { hi } else { lo };
                let cap = state.b * (limit / v).powi(2);
                backoff.cap_speed(k, cap);
                backoff.cap_speed(k + 1, cap);
            }
        }
    }
}

/// What an interval bound beyond its limit needs taken off the rows of `sol` on its interval:
/// as [`record_backoff`] for a state whose value is the one the bound stands for; a speed cap's
/// kind caps `b` at both ends by the bound's ratio squared (`b` is linear on the interval).
pub(super) fn record_bound_backoff(sol: &Solution, e: &InteriorExcess, backoff: &mut Backoff) {
    let (limits, rows, p) = (sol.limits(), sol.constraints(), sol.profile());
    if e.k >= p.intervals() || e.source >= limits.len() {
        return;
    }
    let c = limits.get(e.source);
    let (lo, hi) = c.bounds(e.component);
    let (a, b_mid) = (p.a()[e.k], p.b_mid(e.k));
    for index in rows.interval_row_range(e.k) {
        let r = &rows.rows()[index];
        if r.source != e.source || r.component != e.component {
            continue;
        }
        let mid = r.value(a, b_mid) + r.offset;
        let above = if e.value > hi { e.value - mid } else { 0.0 };
        let below = if e.value < lo { mid - e.value } else { 0.0 };
        backoff.raise_row(index, above, below);
    }
    if c.tightening() == Tightening::SpeedCap {
        let cap = p.b()[e.k].max(p.b()[e.k + 1]) / (e.ratio * e.ratio);
        backoff.cap_speed(e.k, cap);
        backoff.cap_speed(e.k + 1, cap);
    }
}

/// The relative change of the last duration against the one before (0 with one).
pub(super) fn relative_change(durations: &[f64]) -> f64 {
    match durations {
        [.., before, last] => (last - before) / before,
        _ => 0.0,
    }
}

/// `profile` on the finer grid `points` (b is linear in s on every old interval).
pub(super) fn interpolated(profile: &Profile, points: &[f64]) -> Result<Profile> {
    let (s, b) = (profile.s(), profile.b());
    let n = profile.intervals();
    let values = points
        .iter()
        .map(|&x| {
            let k = s.partition_point(|&v| v <= x).clamp(1, n) - 1;
            let t = (x - s[k]) / (s[k + 1] - s[k]);
            b[k] + t * (b[k + 1] - b[k])
        })
        .collect();
    Profile::from_b(points.to_vec(), values)
}

/// The error when the limits still do not hold: which, where, by how much, what to change.
pub(super) fn not_held(run: &Run<'_>, found: &Findings, tightened: bool) -> Error {
    let g = run.guarantee;
    let worst = found.worst.as_ref().map(|w| Excess {
        s: w.s,
        limit: w.limit,
        component: w.component,
        name: w.name.clone(),
        ratio: w.ratio,
    });
    let ran_out = if run.budget_hit {
        GuaranteeBudget::GridPoints {
            points: run.samples.s.len(),
            max_points: g.max_points,
        }
    } else {
        GuaranteeBudget::Rounds {
            max_rounds: g.max_rounds,
            initial_points: run.initial_points,
        }
    };
    let tightening = match (tightened, run.tightened_infeasible) {
        (_, true) => TighteningOutcome::Infeasible,
        (true, false) => TighteningOutcome::NotEnough,
        _ => TighteningOutcome::NotTried,
    };
    Error::LimitsNotHeld {
        worst,
        tolerance: g.tolerance,
        ran_out,
        tightening,
    }
}
