//! ctopp against the Rust crate `copp` (0.2, TOPP2-RA and COPP2-SOCP) on the formulation's demo problem
//! (seed SCARA, ellipse, torque limits only), timed in one process on the same machine.
//!
//!     cargo run --release -q -p ctopp --example copp_compare -- \
//!         [--sizes 101,1001,10001] [--repeats 15] [--socp-repeats 5] [--energy-weight 0.1] \
//!         [--json out.json] [--jerk] [--jerk-only] [--jerk-2001] [--copp-cap-s 30] \
//!         [--jerk-json jerk.json]
//!
//! A second part (`--jerk` adds it, `--jerk-only` runs it alone) compares jerk limits with copp's TOPP3-SOCP on
//! `examples/panda_franka.toml`'s path and velocity, acceleration and jerk limits — without its
//! torque and torque-rate limits, since copp's TOPP3 takes kinematic limits only — at 1001 points
//! (and 2001 with `--jerk-2001`): copp re-linearized from TOPP2-RA until `T` changes by less than
//! 1e-7 (capped at `--copp-cap-s` seconds and 200 programs), ctopp's plain and default jerk solves.
//!
//! Both libraries get the same data: copp's path evaluator hands back ctopp's own samples of
//! `q, q', q''` at the grid points (exact lookups, no re-evaluation), its inverse dynamics is
//! ctopp's SCARA model, and the torque limits are the same. The discretizations differ
//! (formulation §2 imposes torque at the interval midpoints with `b̂ = (b_k + b_{k+1})/2`; copp imposes
//! it at every grid point `s_k` with `ṡ²(s_k)` and the accelerations of *both* adjacent
//! intervals), so each profile is also checked against the other scheme's rows.
//!
//! Timed (medians; minima for the SOCP speed-ups): the solver call alone, on rows built
//! beforehand — ctopp `reach::solve`, the SOCP by Clarabel (`Socp`, "socp") and by ctopp's own
//! interior point (`Ipm`, "ipm") on the same program (both include assembling it),
//! copp `topp2_ra` / `copp2_socp` (same: problem assembly + Clarabel). The row setup of each
//! library (ctopp `Constraints::build` from `m, c, g`; copp `Robot::with_q_from_path_2nd` +
//! `with_axial_torque`, four inverse-dynamics calls per point) is timed apart. Every duration
//! is recomputed from the returned profile with one formula, `Profile::from_b(s, b).duration()`
//! (`T = Σ 2Δs/(√b_k + √b_{k+1})`), and the energy term with `ctopp::outcome::objective::evaluate`.

use std::sync::Arc;

use copp::diag::{PathError, RobotDynamicsError};
use copp::path::{Path, PathEvaluator2nd, PathEvaluator3rd};
use copp::robot::{Robot as CoppRobot, RobotBasic, RobotTorque};
use copp::solver::copp2_socp::{
    copp2_socp, ClarabelOptionsBuilder, Copp2ProblemBuilder, CoppObjective,
};
use copp::solver::topp2_ra::{topp2_ra, ReachSet2OptionsBuilder, Topp2ProblemBuilder};
use copp::solver::topp3_socp::{
    s_to_t_topp3, topp3_socp, ClarabelOptionsBuilder as Topp3Options, Topp3ProblemBuilder,
};
use ctopp::model::path::Side;
use ctopp::solver::{reach, Clarabel, Ipm, Solver};
use ctopp::{Constraints, Objective, PathSamples, Problem, Profile, SolverChoice, SolverSettings};

/// Default energy weight γ₁ of the time + energy runs (as in `ctopp bench`).
const ENERGY_WEIGHT: f64 = 0.1;
/// Torque-variation weight γ₂ of the ctopp-only time + variation runs.
const VARIATION_WEIGHT: f64 = 0.01;

/// ctopp's robot model as copp's inverse dynamics.
struct Dynamics(Arc<dyn ctopp::Robot>);

impl RobotBasic for Dynamics {
    fn dim(&self) -> usize {
        self.0.dof()
    }
}

impl RobotTorque for Dynamics {
    fn inverse_dynamics(
        &self,
        q: &[f64],
        dq: &[f64],
        ddq: &[f64],
        tau: &mut [f64],
    ) -> Result<(), RobotDynamicsError> {
        self.0.inverse_dynamics(q, dq, ddq, tau);
        Ok(())
    }
}

/// ctopp's samples of `q, q', q''` at the grid points, served to copp by exact lookup of `s`.
struct Samples {
    dof: usize,
    s: Vec<f64>,
    q: Vec<f64>,
    dq: Vec<f64>,
    ddq: Vec<f64>,
}

impl PathEvaluator2nd for Samples {
    fn dim(&self) -> usize {
        self.dof
    }

    fn evaluate_up_to_2nd(
        &self,
        s: &[f64],
        q: &mut [f64],
        dq: &mut [f64],
        ddq: &mut [f64],
    ) -> Result<(), PathError> {
        let n = self.dof;
        for (j, &sj) in s.iter().enumerate() {
            let k = self.s.binary_search_by(|x| x.total_cmp(&sj)).map_err(|_| {
                PathError::EvaluatorError {
                    message: format!("s = {sj} is not a grid point"),
                }
            })?;
            let (src, dst) = (k * n..(k + 1) * n, j * n..(j + 1) * n);
            q[dst.clone()].copy_from_slice(&self.q[src.clone()]);
            dq[dst.clone()].copy_from_slice(&self.dq[src.clone()]);
            ddq[dst].copy_from_slice(&self.ddq[src]);
        }
        Ok(())
    }
}

type AnyResult<T> = Result<T, Box<dyn std::error::Error>>;

mod common;
use common::{timed, timed_min};

/// One solver's figures at one size.
#[derive(serde::Serialize)]
struct Run {
    library: &'static str,
    solver: &'static str,
    objective: &'static str,
    median_solve_s: f64,
    min_solve_s: f64,
    /// `T` recomputed from the profile (formulation formula).
    duration: f64,
    /// Energy `Σ Δt_k Σ τ²/τ̄²` (formulation midpoint torques) and `T + γ₁ E`.
    energy: f64,
    objective_value: f64,
    /// Peak `τ_i/τ_max,i` (or `τ_i/τ_min,i`) over the formulation scheme's points: the midpoints, with
    /// `a_k` and `(b_k + b_{k+1})/2`. ≤ 1 when feasible in ctopp's discretization.
    peak_torque_ratio_midpoints: f64,
    /// The same over copp's scheme: every grid point `s_k` with `ṡ² = b_k` and the path
    /// acceleration of each adjacent interval. ≤ 1 when feasible in copp's discretization.
    peak_torque_ratio_grid: f64,
    /// The run's own objective (time, time + γ₁E or time + γ₂V) from the profile.
    own_objective: f64,
}

#[derive(serde::Serialize)]
struct Size {
    points: usize,
    repeats: usize,
    socp_repeats: usize,
    median_setup_ctopp_s: f64,
    median_setup_copp_s: f64,
    runs: Vec<Run>,
}

fn main() -> AnyResult<()> {
    let mut sizes = vec![101usize, 1001, 10001];
    let (mut repeats, mut socp_repeats, mut json) = (15usize, 5usize, None::<String>);
    let mut energy_weight = ENERGY_WEIGHT;
    let (mut jerk_only, mut jerk_sizes, mut copp_cap_s) = (false, Vec::new(), 30.0);
    let mut jerk_json = None::<String>;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = || args.next().ok_or(format!("{arg} needs a value"));
        match arg.as_str() {
            "--sizes" => {
                sizes = value()?
                    .split(',')
                    .map(str::parse)
                    .collect::<Result<_, _>>()?
            }
            "--repeats" => repeats = value()?.parse()?,
            "--socp-repeats" => socp_repeats = value()?.parse()?,
            "--energy-weight" => energy_weight = value()?.parse()?,
            "--json" => json = Some(value()?),
            "--jerk" => jerk_sizes.push(1001),
            "--jerk-only" => {
                jerk_only = true;
                jerk_sizes.push(1001);
            }
            "--jerk-2001" => jerk_sizes.extend([1001, 2001]),
            "--jerk-json" => jerk_json = Some(value()?),
            "--copp-cap-s" => copp_cap_s = value()?.parse()?,
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let mut out = Vec::new();
    let mut jerk_out = Vec::new();
    jerk_sizes.sort_unstable();
    jerk_sizes.dedup();
    for &points in &jerk_sizes {
        let case = measure_jerk(points, copp_cap_s)?;
        print_jerk(&case);
        jerk_out.push(case);
    }
    if jerk_only {
        sizes.clear();
    }
    if !sizes.is_empty() {
        println!(
            "\nctopp vs copp {} on the formulation's demo (seed SCARA ellipse, torque limits); medians over {repeats} runs ({socp_repeats} for SOCPs)",
            copp_version()
        );
    }
    for &points in &sizes {
        let size = measure(points, repeats, socp_repeats, energy_weight)?;
        print_size(&size);
        out.push(size);
    }
    if let Some(path) = json {
        std::fs::write(&path, serde_json::to_string_pretty(&out)?)?;
        println!("wrote {path}");
    }
    if let Some(path) = jerk_json {
        std::fs::write(&path, serde_json::to_string_pretty(&jerk_out)?)?;
        println!("wrote {path}");
    }
    Ok(())
}

fn copp_version() -> &'static str {
    "0.2"
}

fn measure(
    points: usize,
    repeats: usize,
    socp_repeats: usize,
    energy_weight: f64,
) -> AnyResult<Size> {
    let problem = ctopp::demo_problem(points)?;
    let discrete = ctopp::DiscreteProblem::from_problem(&problem)?;
    let samples = discrete.samples();
    let limits = ctopp::LimitSet::of_problem(&problem);
    let (setup_ctopp, cons) = timed(repeats, || {
        Ok(Constraints::build(
            samples,
            &limits,
            &problem.boundary,
            None,
        )?)
    })?;
    let (setup_copp, robot) = timed(repeats, || copp_robot(&problem, samples))?;
    let energy = Objective {
        energy: energy_weight,
        ..Objective::default()
    };
    let variation = Objective {
        torque_variation: VARIATION_WEIGHT,
        ..Objective::default()
    };
    let time = Objective::time_only();
    let check = |b: Vec<f64>, objective: &Objective| -> AnyResult<(Profile, [f64; 6])> {
        let profile = Profile::from_b(samples.s.clone(), b)?;
        let terms =
            ctopp::outcome::objective::evaluate(&profile, samples, objective, &problem.limits)?;
        let energy =
            ctopp::outcome::objective::evaluate(&profile, samples, &energy, &problem.limits)?;
        let figures = [
            terms.duration,
            energy.energy,
            energy.total,
            peak_ratio_midpoints(&problem, samples, &profile),
            peak_ratio_grid(&problem, samples, &profile),
            terms.total,
        ];
        Ok((profile, figures))
    };
    let mut runs = Vec::new();
    let mut push = |library, solver, objective, t: (f64, f64), figures: [f64; 6]| {
        runs.push(Run {
            library,
            solver,
            objective,
            median_solve_s: t.0,
            min_solve_s: t.1,
            duration: figures[0],
            energy: figures[1],
            objective_value: figures[2],
            peak_torque_ratio_midpoints: figures[3],
            peak_torque_ratio_grid: figures[4],
            own_objective: figures[5],
        })
    };

    // ctopp reachability and SOCP.
    let (t, t_min, (p, _)) = timed_min(repeats, || Ok(reach::solve(&cons)?))?;
    push(
        "ctopp",
        "reachability",
        "time",
        (t, t_min),
        check(p.b().to_vec(), &time)?.1,
    );
    let settings = SolverSettings {
        solver: SolverChoice::Socp,
        ..SolverSettings::default()
    };
    // Clarabel and ctopp's interior point on the same program (both figures include building it)
    let clarabel = Clarabel::new(settings.clone());
    let ipm = Ipm::new(settings);
    let objectives = [
        ("time", &time),
        ("time+energy", &energy),
        ("time+variation", &variation),
    ];
    for (name, objective) in objectives {
        let with_objective = discrete.with_objective(objective.clone())?;
        for (label, solver) in [("socp", &clarabel as &dyn Solver), ("ipm", &ipm)] {
            let (t, t_min, (p, _)) =
                timed_min(socp_repeats, || Ok(solver.solve(&with_objective, None)?))?;
            let figures = check(p.b().to_vec(), objective)?.1;
            push("ctopp", label, name, (t, t_min), figures);
        }
    }

    // copp TOPP2-RA and COPP2-SOCP.
    let n = points;
    let options = ReachSet2OptionsBuilder::new().build()?;
    let (t, t_min, a) = timed_min(repeats, || {
        let topp = Topp2ProblemBuilder::new(&robot, (0, n - 1), (0.0, 0.0)).build()?;
        Ok(topp2_ra(&topp, &options)?)
    })?;
    push("copp", "TOPP2-RA", "time", (t, t_min), check(a, &time)?.1);
    let nu: Vec<f64> = energy
        .scale(&problem.limits)
        .iter()
        .map(|t| 1.0 / t)
        .collect();
    let socp_options = ClarabelOptionsBuilder::new().build()?;
    for (name, weight, objective) in [
        ("time", 0.0, &time),
        ("time+energy", energy_weight, &energy),
    ] {
        let mut terms = vec![CoppObjective::Time(1.0)];
        if weight > 0.0 {
            terms.push(CoppObjective::ThermalEnergy(weight, &nu));
        }
        let (t, t_min, a) = timed_min(socp_repeats, || {
            let copp_problem =
                Copp2ProblemBuilder::new(&robot, (0, n - 1), (0.0, 0.0), &terms).build()?;
            Ok(copp2_socp(&copp_problem, &socp_options)?)
        })?;
        push(
            "copp",
            "COPP2-SOCP",
            name,
            (t, t_min),
            check(a, objective)?.1,
        );
    }
    Ok(Size {
        points,
        repeats,
        socp_repeats,
        median_setup_ctopp_s: setup_ctopp,
        median_setup_copp_s: setup_copp,
        runs,
    })
}

/// copp's robot on the same grid, path samples, dynamics and torque limits.
fn copp_robot(problem: &Problem, samples: &PathSamples) -> AnyResult<CoppRobot<Dynamics>> {
    let n = samples.s.len();
    let path = Path::from_evaluator_2nd(
        Samples {
            dof: samples.dof,
            s: samples.s.clone(),
            q: samples.q.as_slice().to_vec(),
            dq: samples.dq.as_slice().to_vec(),
            ddq: samples.ddq.as_slice().to_vec(),
        },
        0.0,
        1.0,
    )?;
    let mut robot = CoppRobot::with_capacity(Dynamics(problem.robot.clone()), n);
    let (hi, lo) = (&problem.limits.torque_max, &problem.limits.torque_min);
    robot
        .with_s(samples.s.as_slice())?
        .with_q_from_path_2nd(&path, 0, n)?
        .with_axial_torque((hi.as_slice(), n), (lo.as_slice(), n), 0)?;
    Ok(robot)
}

/// `τ/τ_max` for `τ ≥ 0`, `τ/τ_min` otherwise (1 on the limit).
fn ratio(problem: &Problem, i: usize, tau: f64) -> f64 {
    if tau >= 0.0 {
        tau / problem.limits.torque_max[i]
    } else {
        tau / problem.limits.torque_min[i]
    }
}

/// Peak torque ratio at the midpoints (formulation §2), from ctopp's own midpoint torques.
fn peak_ratio_midpoints(problem: &Problem, samples: &PathSamples, profile: &Profile) -> f64 {
    let tau = ctopp::outcome::objective::midpoint_torques(profile, samples);
    tau.iter()
        .flat_map(|point| point.iter().enumerate().map(|(i, &t)| ratio(problem, i, t)))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Peak torque ratio at the grid points with both adjacent accelerations (copp's TOPP2 rows),
/// by exact inverse dynamics: `q̇ = q'√b_k`, `q̈ = q' a_j + q'' b_k`, `j ∈ {k−1, k}`.
fn peak_ratio_grid(problem: &Problem, samples: &PathSamples, profile: &Profile) -> f64 {
    let n = samples.dof;
    let (mut qd, mut qdd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut peak = f64::NEG_INFINITY;
    for k in 0..samples.s.len() {
        let (q, dq, ddq) = (samples.q.at(k), samples.dq.at(k), samples.ddq.at(k));
        let b = profile.b()[k];
        for j in [k.wrapping_sub(1), k] {
            let Some(&a) = profile.a().get(j) else {
                continue;
            };
            for i in 0..n {
                qd[i] = dq[i] * b.sqrt();
                qdd[i] = dq[i] * a + ddq[i] * b;
            }
            problem.robot.inverse_dynamics(q, &qd, &qdd, &mut tau);
            for (i, &t) in tau.iter().enumerate() {
                peak = peak.max(ratio(problem, i, t));
            }
        }
    }
    peak
}

fn ms(s: f64) -> String {
    if s < 1e-3 {
        format!("{:.1} µs", s * 1e6)
    } else {
        format!("{:.3} ms", s * 1e3)
    }
}

fn print_size(size: &Size) {
    println!(
        "\nN+1 = {}: row setup ctopp {} (Constraints::build from m, c, g), copp {} (with_q + with_axial_torque)",
        size.points,
        ms(size.median_setup_ctopp_s),
        ms(size.median_setup_copp_s)
    );
    println!(
        "{:<30} {:>12} {:>12} {:>16} {:>14} {:>13} {:>13}",
        "solver", "solve", "min", "T (s, formulation)", "T+γ₁E", "τ/lim mid", "τ/lim grid"
    );
    for r in &size.runs {
        println!(
            "{:<30} {:>12} {:>12} {:>16.9} {:>14.9} {:>13.7} {:>13.7}",
            format!("{} {} {}", r.library, r.solver, r.objective),
            ms(r.median_solve_s),
            ms(r.min_solve_s),
            r.duration,
            r.objective_value,
            r.peak_torque_ratio_midpoints,
            r.peak_torque_ratio_grid
        );
    }
    let find = |lib: &str, solver: &str, obj: &str| {
        size.runs
            .iter()
            .find(|r| r.library == lib && r.solver == solver && r.objective == obj)
            .expect("run")
    };
    for (a, b) in [
        (("reachability", "time"), ("TOPP2-RA", "time")),
        (("socp", "time"), ("COPP2-SOCP", "time")),
        (("socp", "time+energy"), ("COPP2-SOCP", "time+energy")),
    ] {
        let (x, y) = (find("ctopp", a.0, a.1), find("copp", b.0, b.1));
        println!(
            "ratio ctopp/copp  {:<12} {:<11} time {:.3}   T {:+.3e} rel",
            a.0,
            a.1,
            x.median_solve_s / y.median_solve_s,
            (x.duration - y.duration) / y.duration
        );
    }
    // the SOCP targets of issue 12 compare minima
    for (a, b) in [
        (
            ("ctopp", "ipm", "time+energy"),
            ("copp", "COPP2-SOCP", "time+energy"),
        ),
        (
            ("ctopp", "ipm", "time+energy"),
            ("ctopp", "socp", "time+energy"),
        ),
        (
            ("ctopp", "ipm", "time+variation"),
            ("ctopp", "socp", "time+variation"),
        ),
        (("ctopp", "ipm", "time"), ("ctopp", "socp", "time")),
    ] {
        let (x, y) = (find(a.0, a.1, a.2), find(b.0, b.1, b.2));
        println!(
            "speed-up (min) {} {} over {} {} {}: {:.1}×   objective {:+.3e} rel",
            a.1,
            a.2,
            b.0,
            b.1,
            b.2,
            y.min_solve_s / x.min_solve_s,
            (x.own_objective - y.own_objective) / y.own_objective
        );
    }
}

// ---- Jerk limits: copp TOPP3-SOCP against ctopp's third-order solve (issue 20 item 5) ----

/// Relative change of copp's `T` between re-linearizations that counts as converged (ctopp's
/// SCP stops at the same relative change of its objective).
const COPP_TOLERANCE: f64 = 1e-7;
/// Most TOPP3 programs per run (with the wall-time cap, bounds copp's work).
const COPP_MAX_PROGRAMS: usize = 200;

/// The Franka example's path (quintic, clamped ends) and its velocity, acceleration and jerk
/// limits (`examples/panda_franka.toml`; no torque or torque rate, which TOPP3 does not take, so
/// the robot is kinematic).
fn franka_kinematic(points: usize) -> AnyResult<Problem> {
    // a joint-space path under kinematic limits needs no dynamics: the URDF's joints alone
    let robot = ctopp::KinematicRobot::new(7)?;
    let waypoints = vec![
        vec![0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
        vec![0.8, -0.3, 0.2, -1.9, 0.3, 1.9, 1.2],
        vec![1.4, 0.2, -0.2, -1.5, -0.3, 2.3, 0.4],
        vec![0.6, 0.4, 0.5, -1.2, 0.6, 2.0, -0.3],
        vec![-0.2, 0.1, 0.3, -1.6, 0.2, 1.7, 0.5],
    ];
    let path = ctopp::JointSplinePath::through_kind(
        &waypoints,
        None,
        ctopp::SplineEnds::Clamped,
        ctopp::model::path::spline_fit::SplineKind::Quintic,
    )?;
    let mut limits = ctopp::Limits::kinematic()
        .with_velocity(&[2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
        .with_acceleration(&[15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]);
    limits.jerk = Some(vec![
        7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0,
    ]);
    let problem = Problem {
        robot: Arc::new(robot),
        path: Arc::new(path),
        limits,
        objective: Objective::time_only(),
        boundary: ctopp::Boundary::default(),
        grid: ctopp::Grid::uniform(points)?,
    };
    problem.validate()?;
    Ok(problem)
}

/// ctopp's path as copp's third-order evaluator (`q'''` from the right, `s⁺`).
struct PathOf(Arc<dyn ctopp::JointPath>, usize);

impl PathEvaluator2nd for PathOf {
    fn dim(&self) -> usize {
        self.1
    }

    fn evaluate_up_to_2nd(
        &self,
        s: &[f64],
        q: &mut [f64],
        dq: &mut [f64],
        ddq: &mut [f64],
    ) -> Result<(), PathError> {
        let mut dddq = vec![0.0; q.len()];
        self.evaluate_up_to_3rd(s, q, dq, ddq, &mut dddq)
    }
}

impl PathEvaluator3rd for PathOf {
    fn evaluate_up_to_3rd(
        &self,
        s: &[f64],
        q: &mut [f64],
        dq: &mut [f64],
        ddq: &mut [f64],
        dddq: &mut [f64],
    ) -> Result<(), PathError> {
        let n = self.1;
        let fail = |e: ctopp::Error| PathError::EvaluatorError {
            message: e.to_string(),
        };
        for (j, &sj) in s.iter().enumerate() {
            let r = j * n..(j + 1) * n;
            let (q, dq, ddq) = (&mut q[r.clone()], &mut dq[r.clone()], &mut ddq[r.clone()]);
            self.0.eval(sj, q, dq, ddq).map_err(fail)?;
            let side = if sj >= 1.0 { Side::Before } else { Side::After };
            (self.0.third_derivative(sj, side, &mut dddq[r])).map_err(fail)?;
        }
        Ok(())
    }
}

/// One jerk-limited run.
#[derive(serde::Serialize)]
struct JerkRun {
    solver: &'static str,
    wall_s: f64,
    duration: f64,
    /// TOPP3 programs (copp) or SCP iterates over all rounds (ctopp).
    iterations: usize,
    converged: bool,
    /// ctopp's default mode: grid points of the final solution.
    final_grid: usize,
}

#[derive(serde::Serialize)]
struct JerkCase {
    points: usize,
    runs: Vec<JerkRun>,
}

fn measure_jerk(points: usize, copp_cap_s: f64) -> AnyResult<JerkCase> {
    let problem = franka_kinematic(points)?;
    let mut runs = vec![copp_topp3(&problem, points, copp_cap_s)?];
    for (solver, options) in [
        (
            "ctopp plain",
            ctopp::SolveOptions::plain(SolverSettings::default()),
        ),
        ("ctopp default", ctopp::SolveOptions::default()),
    ] {
        let started = std::time::Instant::now();
        let run = ctopp::pipeline::run(&problem, &options)?;
        let wall_s = started.elapsed().as_secs_f64();
        let third = run.solution.third_order().ok_or("no third-order report")?;
        runs.push(JerkRun {
            solver,
            wall_s,
            duration: run.solution.profile().duration()?,
            iterations: third.iterations,
            converged: third.converged,
            final_grid: run.solution.profile().s().len(),
        });
    }
    Ok(JerkCase { points, runs })
}

/// copp: TOPP2-RA for the first linearization, then TOPP3-SOCP re-linearized about each answer
/// until `T` changes by at most [`COPP_TOLERANCE`], within `cap_s` seconds (wall time includes
/// the row setup and every program).
fn copp_topp3(problem: &Problem, points: usize, cap_s: f64) -> AnyResult<JerkRun> {
    let started = std::time::Instant::now();
    let n = points;
    let dof = problem.robot.dof();
    let s: Vec<f64> = problem.grid.points().to_vec();
    let path = Path::from_evaluator_3rd(PathOf(problem.path.clone(), dof), 0.0, 1.0)?;
    let range = |r: &Option<ctopp::JointRange>| -> AnyResult<(Vec<f64>, Vec<f64>)> {
        let r = r.as_ref().ok_or("missing limit")?;
        Ok((r.max.clone(), r.min.clone()))
    };
    let (v_hi, v_lo) = range(&problem.limits.velocity)?;
    let (a_hi, a_lo) = range(&problem.limits.acceleration)?;
    let j_hi = problem.limits.jerk.clone().ok_or("missing jerk")?;
    let j_lo: Vec<f64> = j_hi.iter().map(|j| -j).collect();
    let mut robot = CoppRobot::with_capacity(dof, n);
    robot
        .with_s(s.as_slice())?
        .with_q_from_path_3rd(&path, 0, n)?
        .with_axial_velocity((v_hi.as_slice(), n), (v_lo.as_slice(), n), 0)?
        .with_axial_acceleration((a_hi.as_slice(), n), (a_lo.as_slice(), n), 0)?
        .with_axial_jerk((j_hi.as_slice(), n), (j_lo.as_slice(), n), 0)?;
    let mut reference = {
        let topp2 = Topp2ProblemBuilder::new(&robot, (0, n - 1), (0.0, 0.0)).build()?;
        topp2_ra(&topp2, &ReachSet2OptionsBuilder::new().build()?)?
    };
    robot.constraints.amax_substitute(&reference, 0)?;
    let options = Topp3Options::new().allow_almost_solved(true).build()?;
    let (mut duration, mut programs, mut converged) = (f64::INFINITY, 0, false);
    while programs < COPP_MAX_PROGRAMS && started.elapsed().as_secs_f64() < cap_s {
        let topp3 = Topp3ProblemBuilder::new(&mut robot, 0, &reference, (0.0, 0.0), (0.0, 0.0))
            .build_with_linearization()?;
        let profile = topp3_socp(&topp3, &options)?;
        programs += 1;
        let (t, _) = s_to_t_topp3(&s, profile.as_parts(), 0.0)?;
        let change = (duration - t).abs() / t;
        duration = t;
        reference = profile.a;
        if change <= COPP_TOLERANCE {
            converged = true;
            break;
        }
    }
    Ok(JerkRun {
        solver: "copp TOPP3-SOCP",
        wall_s: started.elapsed().as_secs_f64(),
        duration,
        iterations: programs,
        converged,
        final_grid: n,
    })
}

fn print_jerk(case: &JerkCase) {
    println!(
        "\nJerk limits, Franka example (velocity, acceleration, jerk; no torque: copp's TOPP3 is kinematic), N+1 = {}",
        case.points
    );
    println!(
        "{:<18} {:>12} {:>14} {:>11} {:>10} {:>11}",
        "solver", "wall", "T (s)", "iterations", "converged", "final grid"
    );
    for r in &case.runs {
        println!(
            "{:<18} {:>12} {:>14.9} {:>11} {:>10} {:>11}",
            r.solver,
            ms(r.wall_s),
            r.duration,
            r.iterations,
            r.converged,
            r.final_grid
        );
    }
    let copp = &case.runs[0];
    for r in &case.runs[1..] {
        println!(
            "ratio copp/{}: time {:.1}×   T {:+.3e} rel",
            r.solver,
            copp.wall_s / r.wall_s,
            (r.duration - copp.duration) / copp.duration
        );
    }
}
