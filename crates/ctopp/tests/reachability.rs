//! Reachability against the SOCP on the same discretization (formulation §2), and located
//! infeasibility. Run with `--nocapture` to see the gap distribution of the random problems.

use std::sync::Arc;

use ctopp::solver::{reach, Clarabel, Solver, SolverReport};
use ctopp::{
    demo_problem, Boundary, Constraints, DiscreteProblem, EllipticArc, Error, IkPath, LimitKind,
    Limits, Objective, Problem, Profile, Robot, Scara, SolverChoice, SolverSettings,
};

fn built(problem: &Problem) -> (DiscreteProblem, Constraints) {
    let discrete =
        ctopp::DiscreteProblem::from_problem(problem).expect("path evaluates, rows build");
    let cons = discrete.constraints().clone();
    (discrete, cons)
}

/// The SOCP on `discrete` under `objective`.
fn socp_solve(
    discrete: &DiscreteProblem,
    objective: &Objective,
    settings: &SolverSettings,
) -> ctopp::Result<(Profile, SolverReport)> {
    Clarabel::new(settings.clone()).solve(&discrete.with_objective(objective.clone())?, None)
}

fn socp_profile(discrete: &DiscreteProblem) -> Profile {
    let objective = &discrete.problem().objective;
    socp_solve(discrete, objective, &SolverSettings::default())
        .expect("socp solves")
        .0
}

/// The solver `settings` choose, on `discrete` under `objective`.
fn dispatch(
    discrete: &DiscreteProblem,
    objective: &Objective,
    settings: &SolverSettings,
) -> ctopp::Result<(Profile, SolverReport)> {
    settings
        .solver()
        .solve(&discrete.with_objective(objective.clone())?, None)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Largest |b_reach − b_socp| / max(b) over the grid.
fn profile_gap(a: &Profile, b: &Profile) -> (f64, usize) {
    let scale = b.b().iter().fold(0.0f64, |m, v| m.max(*v));
    a.b()
        .iter()
        .zip(b.b())
        .enumerate()
        .map(|(k, (x, y))| ((x - y).abs() / scale, k))
        .fold((0.0, 0), |m, v| if v.0 > m.0 { v } else { m })
}

#[test]
fn demo_1001_agrees_with_socp() {
    let problem = demo_problem(1001).unwrap();
    let (discrete, cons) = built(&problem);
    let (rp, report) = reach::solve(&cons).unwrap();
    let sp = socp_profile(&discrete);
    let (tr, ts) = (rp.duration().unwrap(), sp.duration().unwrap());
    let cert = report.certificate.unwrap();
    println!(
        "demo 1001: reach {tr:.10} socp {ts:.10} rel {:.3e}; certified gap {:.3e}",
        rel(tr, ts),
        cert.relative_gap
    );
    assert!(rel(tr, ts) < 1e-5);
    // The certificate's lower bound really is below the SOCP optimum, and the greedy above it.
    assert!(cert.dual_objective <= ts * (1.0 + 1e-8) && tr >= ts * (1.0 - 1e-8));
    assert!(cert.primal_residual < 1e-7);
    // Profiles: within 1e-4 of max b away from s = 0.5, where joints 1–2 stop (q'₁ = q'₂ = 0) and
    // the step map is decreasing (see the tests below); there the greedy pass zig-zags.
    let (gap, k) = profile_gap(&rp, &sp);
    println!(
        "demo 1001: max profile gap {gap:.3e} at s = {}",
        cons.s()[k]
    );
    for k in (0..=1000).filter(|k| (*k as i64 - 500).abs() > 30) {
        assert!((rp.b()[k] - sp.b()[k]).abs() < 1e-4 * 4.2, "k = {k}");
    }
}

#[test]
fn monotone_problem_is_certified_optimal() {
    // Without the s = 0.5 stop of joints 1–2 (a line along y), the map is monotone: gap 0.
    let robot: Arc<dyn Robot> = Arc::new(Scara::seed());
    let tool = ctopp::Line::new([0.05, 0.25, 0.15], [0.05, 0.4, 0.25], 0.0, 0.0).unwrap();
    let path = IkPath::new(robot.clone(), Arc::new(tool)).unwrap();
    let problem = Problem {
        robot,
        path: Arc::new(path),
        limits: Limits::symmetric(&[8.0, 4.0, 1.0, 15.0]),
        objective: Objective::time_only(),
        boundary: Boundary::default(),
        grid: ctopp::Grid::uniform(501).unwrap(),
    };
    let (discrete, cons) = built(&problem);
    let (rp, report) = reach::solve(&cons).unwrap();
    let sp = socp_profile(&discrete);
    let cert = report.certificate.unwrap();
    println!(
        "line: gap {:.3e}, T reach {} socp {}",
        cert.relative_gap,
        rp.duration().unwrap(),
        sp.duration().unwrap()
    );
    assert!(cert.relative_gap < 1e-12);
    assert!(rel(rp.duration().unwrap(), sp.duration().unwrap()) < 1e-6);
}

#[test]
fn dispatch_follows_the_choice() {
    // At 1001 points the demo's certified gap (9.2e-5) is below AUTO_MAX_GAP; at 101 it is not.
    let mut problem = demo_problem(1001).unwrap();
    let (discrete, _) = built(&problem);
    let run = |choice, objective: &Objective| {
        let settings = SolverSettings {
            solver: choice,
            ..Default::default()
        };
        dispatch(&discrete, objective, &settings)
    };
    let time = Objective::time_only();
    assert_eq!(
        run(SolverChoice::Auto, &time).unwrap().1.solver,
        ctopp::error::SolverKind::Reachability
    );
    assert!(run(SolverChoice::Socp, &time)
        .unwrap()
        .1
        .solver
        .is_interior_point());
    problem.objective.energy = 0.1;
    let energy = problem.objective.clone();
    assert!(run(SolverChoice::Auto, &energy)
        .unwrap()
        .1
        .solver
        .is_interior_point());
    assert!(matches!(
        run(SolverChoice::Reachability, &energy),
        Err(Error::Unsupported { .. })
    ));
}

/// xorshift64*: a deterministic stream in [0, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// A random ellipse well inside the seed SCARA's annulus [0.1, 0.5] m, random limits.
fn random_problem(rng: &mut Rng, points: usize) -> Option<Problem> {
    let robot: Arc<dyn Robot> = Arc::new(Scara::seed());
    let (r, phi) = (rng.range(0.22, 0.36), rng.range(-1.0, 1.0));
    let center = [r * phi.sin(), r * phi.cos(), rng.range(0.12, 0.2)];
    let a = rng.range(0.03, 0.1);
    let th = rng.range(0.0, std::f64::consts::PI);
    let u = [a * th.cos(), a * th.sin(), 0.0];
    let v = [
        -rng.range(0.0, a) * th.sin(),
        rng.range(0.0, a) * th.cos(),
        rng.range(0.0, 0.05),
    ];
    let tool = EllipticArc::ellipse(center, u, v, rng.range(-0.5, 0.5)).ok()?;
    let path = IkPath::new(robot.clone(), Arc::new(tool)).ok()?;
    let torque = [
        rng.range(3.0, 10.0),
        rng.range(1.5, 5.0),
        rng.range(0.3, 1.5),
        rng.range(7.0, 20.0),
    ];
    let mut limits = Limits::symmetric(&torque);
    if rng.next() < 0.5 {
        limits = limits.with_velocity(&[
            rng.range(2.0, 6.0),
            rng.range(2.0, 6.0),
            rng.range(3.0, 10.0),
            rng.range(0.2, 0.6),
        ]);
    }
    if rng.next() < 0.5 {
        limits = limits.with_acceleration(&[
            rng.range(15.0, 60.0),
            rng.range(20.0, 90.0),
            rng.range(30.0, 200.0),
            rng.range(5.0, 30.0),
        ]);
    }
    let boundary = if rng.next() < 0.3 {
        Boundary {
            start_speed: rng.range(0.0, 0.5),
            end_speed: rng.range(0.0, 0.5),
            ..Boundary::default()
        }
    } else {
        Boundary::default()
    };
    Some(Problem {
        robot,
        path: Arc::new(path),
        limits,
        objective: Objective::time_only(),
        boundary,
        grid: ctopp::Grid::uniform(points).ok()?,
    })
}

#[test]
fn random_problems_agree_with_socp() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut gaps = Vec::new();
    let mut solved = 0;
    while solved < 40 {
        let Some(problem) = random_problem(&mut rng, 301) else {
            continue;
        };
        let (discrete, cons) = built(&problem);
        let socp = socp_solve(&discrete, &problem.objective, &SolverSettings::default());
        let reach = reach::solve(&cons);
        let (sp, (rp, report)) = match (socp, reach) {
            (Ok((sp, _)), Ok(r)) => (sp, r),
            (Err(_), Err(Error::Infeasible(_))) => continue, // both infeasible: agreement too
            (s, r) => panic!(
                "solvers disagree on feasibility: socp {:?} reach {:?}",
                s.err(),
                r.err()
            ),
        };
        solved += 1;
        let (tr, ts) = (rp.duration().unwrap(), sp.duration().unwrap());
        let cert = report.certificate.unwrap();
        let signed = (tr - ts) / ts;
        gaps.push((
            signed,
            cert.relative_gap,
            problem.limits.velocity.is_some(),
            problem.limits.acceleration.is_some(),
            problem.boundary.start_speed > 0.0,
        ));
        // The SOCP optimum lies between the certificate's bounds (up to the SOCP tolerance).
        assert!(
            cert.dual_objective <= ts * (1.0 + 1e-7),
            "lower bound above the optimum"
        );
        assert!(signed > -1e-7, "greedy below the optimum: {signed}");
        assert!(signed < 1e-3, "gap {signed}");
    }
    gaps.sort_by(|a, b| a.0.total_cmp(&b.0));
    let q = |f: f64| gaps[((gaps.len() - 1) as f64 * f) as usize].0;
    println!("random problems (N+1 = 301, {}): (T_reach − T_socp)/T_socp min {:.2e} median {:.2e} p90 {:.2e} max {:.2e}", gaps.len(), q(0.0), q(0.5), q(0.9), q(1.0));
    for g in gaps.iter().filter(|g| g.0 > 1e-4) {
        println!(
            "  gap {:.2e} (certified ≤ {:.2e}) vel {} acc {} boundary {}",
            g.0, g.1, g.2, g.3, g.4
        );
    }
}

fn with_limits(limits: Limits, boundary: Boundary) -> Problem {
    let mut p = demo_problem(501).unwrap();
    p.limits = limits;
    p.boundary = boundary;
    p
}

#[test]
fn gravity_above_the_torque_limit_is_located() {
    let problem = with_limits(
        Limits::symmetric(&[8.0, 4.0, 1.0, 4.0]),
        Boundary::default(),
    );
    let (discrete, cons) = built(&problem);
    let Err(Error::Infeasible(at)) = reach::solve(&cons) else {
        panic!("must be infeasible")
    };
    println!("{}", Error::Infeasible(at.clone()));
    assert_eq!(at.joint, Some(3));
    assert_eq!(at.limit, LimitKind::Torque);
    // The SOCP's unlocated verdict is located the same way.
    let settings = SolverSettings {
        solver: SolverChoice::Socp,
        ..Default::default()
    };
    let err = dispatch(&discrete, &problem.objective, &settings).unwrap_err();
    let Error::Infeasible(from_socp) = err else {
        panic!("socp infeasibility not located: {err}")
    };
    assert_eq!(from_socp, at);
}

#[test]
fn unbrakeable_start_speed_is_located() {
    let problem = with_limits(
        Limits::symmetric(&[8.0, 4.0, 1.0, 15.0]),
        Boundary {
            start_speed: 30.0,
            end_speed: 0.0,
            ..Boundary::default()
        },
    );
    let (_, cons) = built(&problem);
    let Err(Error::Infeasible(at)) = reach::solve(&cons) else {
        panic!("must be infeasible")
    };
    println!("{}", Error::Infeasible(at.clone()));
    assert_eq!(at.s, 0.0);
    assert_eq!(at.limit, LimitKind::Boundary);
    assert!(at.joint.is_some());
    assert!(at.detail.contains("too high"));
}

#[test]
fn unreachable_end_speed_is_located() {
    let problem = with_limits(
        Limits::symmetric(&[8.0, 4.0, 1.0, 15.0]),
        Boundary {
            start_speed: 0.0,
            end_speed: 30.0,
            ..Boundary::default()
        },
    );
    let (_, cons) = built(&problem);
    let Err(Error::Infeasible(at)) = reach::solve(&cons) else {
        panic!("must be infeasible")
    };
    println!("{}", Error::Infeasible(at.clone()));
    assert!(at.s > 0.5, "found at s = {}", at.s);
    assert_eq!(at.limit, ctopp::LimitKind::Boundary);
    assert!(at.detail.contains("end speed"), "{}", at.detail);
}

#[test]
fn tiny_motion_scales() {
    // A 0.1 mm ellipse: b is huge (~1e7) but the relative tolerances keep both passes exact.
    let robot: Arc<dyn Robot> = Arc::new(Scara::seed());
    let tool =
        EllipticArc::ellipse([0.0, 0.3, 0.2], [1e-4, 0.0, 0.0], [0.0, 0.0, 1e-4], 0.0).unwrap();
    let path = IkPath::new(robot.clone(), Arc::new(tool)).unwrap();
    let mut problem = demo_problem(201).unwrap();
    problem.robot = robot;
    problem.path = Arc::new(path);
    let (discrete, cons) = built(&problem);
    let (rp, report) = reach::solve(&cons).unwrap();
    let tr = rp.duration().unwrap();
    let cert = report.certificate.unwrap();
    let settings = SolverSettings::default();
    let (sp, sr) = socp_solve(&discrete, &problem.objective, &settings).unwrap();
    let ts = sp.duration().unwrap();
    println!(
        "tiny: reach {tr:.6e} (gap {:.1e}, violation {:.1e}) socp {ts:.6e} {:?} violation {:.1e}",
        cert.relative_gap,
        cert.primal_residual,
        sr.certificate,
        reach::max_violation(&cons, &sp)
    );
    // Both are feasible and agree: the SOCP scales b by the reachability profile, so a tiny
    // motion (b up to ~5e3) no longer leaves it short of the optimum; greedy reachability is
    // within its certified gap of it (measured 1.6e-5 apart).
    assert!(tr.is_finite() && tr > 0.0 && cert.primal_residual < 1e-7);
    assert!((tr - ts).abs() / tr < 1e-4, "reach {tr} vs socp {ts}");
    assert!(
        ts <= tr * (1.0 + 1e-9),
        "the SOCP optimum cannot be slower than a feasible profile"
    );
}
