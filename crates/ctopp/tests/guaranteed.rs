//! The guaranteed-limits mode: the trajectory sampled at the output rate keeps every limit
//! within 0.1 %, where the plain grid solution does not.

mod common;

use ctopp::{demo_problem, solve, LimitGuarantee, Limits, SolveOptions, SolverSettings};

fn vel_acc() -> Limits {
    // the limits of the toppra fixture's velocity/acceleration case (they bind)
    Limits::symmetric(&[8.0, 4.0, 1.0, 15.0])
        .with_velocity(&[5.2, 4.4, 100.0, 0.45])
        .with_acceleration(&[33.0, 60.0, 1000.0, 26.0])
}

fn check(limits: Option<Limits>, rate_hz: f64) {
    let mut problem = demo_problem(1001).unwrap();
    if let Some(l) = limits {
        problem.limits = l;
    }
    let settings = SolverSettings::default();
    let plain = solve(&problem, &SolveOptions::plain(settings.clone())).unwrap();
    let plain_ratios = plain.limit_ratios(&plain.trajectory(rate_hz).unwrap());
    let options = SolveOptions {
        solver: settings,
        guarantee: Some(LimitGuarantee::default()),
        rate_hz,
        ..SolveOptions::default()
    };
    let sol = solve(&problem, &options).unwrap();
    let report = sol.guarantee().unwrap().clone();
    let tr = sol.trajectory(rate_hz).unwrap();
    let ratios = sol.limit_ratios(&tr);
    println!(
        "plain {:?}\nguaranteed {:?}\nrounds {}, duration {} → {}, time {:?} vs plain {:?}",
        plain_ratios,
        ratios,
        report.rounds,
        plain.terms().duration,
        sol.terms().duration,
        report.total_time,
        report.plain_time
    );
    common::assert_limits_held(&sol, &tr, "demo");
    let all = |r: &ctopp::LimitRatios| -> Vec<f64> {
        r.iter().flat_map(|(_, v)| v.iter().copied()).collect()
    };
    let kinds = ratios.iter().count();
    assert_eq!(kinds, 1 + 2 * problem.limits.velocity.is_some() as usize);
    assert!(
        all(&plain_ratios).iter().any(|r| *r > 1.001),
        "the plain solution violates (else this test proves nothing)"
    );
    for r in all(&ratios) {
        assert!(r <= 1.001, "sampled ratio {r}");
    }
    for v in all(&report.max_violation) {
        assert!(v <= 1e-3);
    }
    // the price in time is small: limits hold with a trajectory barely slower
    assert!(sol.terms().duration >= plain.terms().duration);
    assert!(sol.terms().duration < plain.terms().duration * 1.01);
}

#[test]
fn demo_torques_hold_at_the_control_rate() {
    check(None, 1000.0);
}

#[test]
fn velocity_and_acceleration_limits_hold_at_the_control_rate() {
    check(Some(vel_acc()), 1000.0);
}

#[test]
fn limits_hold_at_another_rate_too() {
    check(Some(vel_acc()), 4000.0);
}
