//! A solved problem: the profile, how it was obtained, its objective terms, and the
//! discretized problem it solves (shared), so that its trajectory is always of that problem.

use std::sync::Arc;
use std::time::Duration;

use crate::discrete::constraints::{Constraints, LimitSet};
use crate::discrete::problem::DiscreteProblem;
use crate::discrete::samples::PathSamples;
use crate::error::Result;
use crate::model::problem::Problem;
use crate::outcome::objective::{self, ObjectiveTerms};
use crate::outcome::report::{GuaranteeReport, ScpReport, ThirdOrderReport};
use crate::outcome::trajectory::{LimitRatios, Trajectory};
use crate::solver::check;
use crate::solver::interface::SolverReport;
use crate::solver::profile::Profile;

/// The profile of a [`DiscreteProblem`], with the solver's report and the objective's terms.
#[derive(Debug, Clone)]
pub struct Solution {
    problem: Arc<DiscreteProblem>,
    profile: Profile,
    report: SolverReport,
    terms: ObjectiveTerms,
    guarantee: Option<GuaranteeReport>,
    scp: Option<ScpReport>,
    third_order: Option<ThirdOrderReport>,
}

impl Solution {
    /// The solution of `problem` given by `profile` (its ends pinned to the boundary speeds),
    /// checked against its rows, limits and certificate, with the objective's terms.
    pub fn of_profile(
        problem: Arc<DiscreteProblem>,
        mut profile: Profile,
        report: SolverReport,
    ) -> Result<Self> {
        let cons = problem.constraints();
        profile.pin_ends(cons.b_start(), cons.b_end());
        if !report.checked {
            check::check_solution(&problem, &profile, &report, check::ROW_TOLERANCE)?;
        }
        let p = problem.problem();
        let terms = objective::evaluate(&profile, problem.samples(), &p.objective, &p.limits)?;
        Ok(Solution {
            problem,
            profile,
            report,
            terms,
            guarantee: None,
            scp: None,
            third_order: None,
        })
    }

    /// The same solution with the guaranteed mode's report attached.
    pub fn with_guarantee(self, report: GuaranteeReport) -> Self {
        Solution {
            guarantee: Some(report),
            ..self
        }
    }

    /// The same solution with the report of the sequential convex programming that led to
    /// its rows (limits with `√b` terms).
    pub fn with_scp(self, report: Option<ScpReport>) -> Self {
        Solution {
            scp: report,
            ..self
        }
    }

    /// The same solution with the third-order solve's report attached (jerk and torque-rate
    /// limits).
    pub fn with_third_order(self, report: ThirdOrderReport) -> Self {
        Solution {
            third_order: Some(report),
            ..self
        }
    }

    /// The third-order solve's report, when the problem has a jerk or torque-rate limit.
    pub fn third_order(&self) -> Option<&ThirdOrderReport> {
        self.third_order.as_ref()
    }

    /// The sequential convex programming run, for limits with `√b` terms (viscous friction,
    /// torque–speed lines, power): iterations, duration per iteration, final change.
    pub fn scp(&self) -> Option<&ScpReport> {
        self.scp.as_ref()
    }

    /// The trajectory sampled at `rate_hz` with exact dynamics at every sample.
    pub fn trajectory(&self, rate_hz: f64) -> Result<Trajectory> {
        crate::solver::budget::check_sample_count(&self.problem, &self.profile, rate_hz)?;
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
