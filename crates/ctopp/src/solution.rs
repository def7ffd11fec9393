//! A solved problem: the profile, how it was obtained, its objective terms, and the
//! discretized problem it solves (shared), so that its trajectory is always of that problem.

use std::sync::Arc;
use std::time::Duration;

use crate::constraints::{Constraints, LimitSet};
use crate::discrete::DiscreteProblem;
use crate::error::Result;
use crate::guarantee::GuaranteeReport;
use crate::objective::{self, ObjectiveTerms};
use crate::problem::Problem;
use crate::profile::Profile;
use crate::samples::PathSamples;
use crate::scp::{self, ScpReport};
use crate::solve::{check, Solver, SolverReport};
use crate::trajectory::{LimitRatios, Trajectory};

/// The profile of a [`DiscreteProblem`], with the solver's report and the objective's terms.
#[derive(Debug, Clone)]
pub struct Solution {
    problem: Arc<DiscreteProblem>,
    profile: Profile,
    report: SolverReport,
    terms: ObjectiveTerms,
    guarantee: Option<GuaranteeReport>,
    scp: Option<ScpReport>,
}

impl Solution {
    /// Runs `solver` on `problem` (scaled or warm-started by `reference` if given), pins the
    /// boundary speeds exactly and evaluates the objective.
    pub fn solve(
        problem: Arc<DiscreteProblem>,
        solver: &dyn Solver,
        reference: Option<&Profile>,
    ) -> Result<Self> {
        if problem.limits().needs_reference() && !problem.is_linearized() {
            return Self::solve_sequential(&problem, solver, reference);
        }
        let (profile, report) = solver.solve(&problem, reference)?;
        Self::of_profile(problem, profile, report)
    }

    /// Limits with `√b` terms: the sequential convex programming of [`crate::scp`]; the
    /// solution owns its last subproblem (linear, conservative rows, which the guaranteed
    /// mode tightens) and carries its report. A `reference` on the same grid is the SCP's
    /// first linearization point (the refinement passes its last round's profile).
    fn solve_sequential(
        problem: &DiscreteProblem,
        solver: &dyn Solver,
        reference: Option<&Profile>,
    ) -> Result<Self> {
        let settings = scp::ScpSettings::default();
        let out = scp::solve_scp_from(problem, solver, &settings, reference)?;
        let solution = Self::of_profile(Arc::new(out.problem), out.profile, out.report)?;
        Ok(solution.with_scp(Some(out.scp)))
    }

    /// The solution of `problem` given by `profile` (its ends pinned to the boundary speeds).
    fn of_profile(
        problem: Arc<DiscreteProblem>,
        mut profile: Profile,
        report: SolverReport,
    ) -> Result<Self> {
        let cons = problem.constraints();
        profile.pin_ends(cons.b_start(), cons.b_end());
        check::check_solution(&problem, &profile, &report, check::ROW_TOLERANCE)?;
        let p = problem.problem();
        let terms = objective::evaluate(&profile, problem.samples(), &p.objective, &p.limits)?;
        Ok(Solution {
            problem,
            profile,
            report,
            terms,
            guarantee: None,
            scp: None,
        })
    }

    /// The same solution with the guaranteed mode's report attached.
    pub(crate) fn with_guarantee(self, report: GuaranteeReport) -> Self {
        Solution {
            guarantee: Some(report),
            ..self
        }
    }

    /// The same solution with the report of the sequential convex programming that led to
    /// its rows (limits with `√b` terms).
    pub(crate) fn with_scp(self, report: Option<ScpReport>) -> Self {
        Solution {
            scp: report,
            ..self
        }
    }

    /// The sequential convex programming run, for limits with `√b` terms (viscous friction,
    /// torque–speed lines, power): iterations, duration per iteration, final change.
    pub fn scp(&self) -> Option<&ScpReport> {
        self.scp.as_ref()
    }

    /// The trajectory sampled at `rate_hz` with exact dynamics at every sample.
    pub fn trajectory(&self, rate_hz: f64) -> Result<Trajectory> {
        crate::budget::check_sample_count(self, rate_hz)?;
        let p = self.problem();
        Trajectory::sample(p.robot.as_ref(), p.path.as_ref(), &self.profile, rate_hz)
    }

    /// Largest use of each limit over `trajectory`'s samples (1 = on the limit).
    pub fn limit_ratios(&self, trajectory: &Trajectory) -> LimitRatios {
        trajectory.limit_ratios(self.limits())
    }

    /// The speed profile.
    pub fn profile(&self) -> &Profile {
        &self.profile
    }

    /// What the solver did.
    pub fn report(&self) -> &SolverReport {
        &self.report
    }

    /// The objective's terms at the profile.
    pub fn terms(&self) -> ObjectiveTerms {
        self.terms
    }

    /// The guaranteed mode's report, when the solution comes from it.
    pub fn guarantee(&self) -> Option<&GuaranteeReport> {
        self.guarantee.as_ref()
    }

    /// The discretized problem solved (with the rows actually used, tightened or not).
    pub fn discrete(&self) -> &Arc<DiscreteProblem> {
        &self.problem
    }

    /// The continuous problem solved.
    pub fn problem(&self) -> &Problem {
        self.problem.problem()
    }

    /// The path samples.
    pub fn samples(&self) -> &PathSamples {
        self.problem.samples()
    }

    /// The rows the solver saw.
    pub fn constraints(&self) -> &Constraints {
        self.problem.constraints()
    }

    /// The problem's limits.
    pub fn limits(&self) -> &LimitSet {
        self.problem.limits()
    }

    /// Path evaluation and constraint building.
    pub fn build_time(&self) -> Duration {
        self.problem.build_time()
    }
}
