//! Criterion benches of the pipeline stages on the demo problem (SPEC §3):
//! path evaluation, constraint build, reachability, SOCP time-only and time + energy (γ₁ = 0.1).
//!
//!     cargo bench -p ctopp --bench pipeline

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use ctopp::solve::{reach, Socp, Solver};
use ctopp::{
    demo_problem, Constraints, DiscreteProblem, Objective, PathSamples, Problem, SolverSettings,
};

fn prepared(points: usize) -> (Problem, DiscreteProblem) {
    let problem = demo_problem(points).expect("demo problem");
    let discrete = problem.discretize().expect("path evaluates, rows build");
    (problem, discrete)
}

fn fast_stages(c: &mut Criterion) {
    let mut group = c.benchmark_group("fast");
    for points in [101, 1001, 10001, 100001] {
        let (problem, discrete) = prepared(points);
        let limits = problem.limit_set();
        group.bench_with_input(BenchmarkId::new("path_eval", points), &problem, |b, p| {
            b.iter(|| PathSamples::evaluate(p.robot.as_ref(), p.path.as_ref(), &p.grid))
        });
        let samples = discrete.samples();
        group.bench_with_input(BenchmarkId::new("build", points), samples, |b, s| {
            b.iter(|| Constraints::build(s, &limits, &problem.boundary, None))
        });
        let cons = discrete.constraints();
        group.bench_with_input(BenchmarkId::new("reachability", points), cons, |b, c| {
            b.iter(|| reach::solve(c))
        });
    }
    group.finish();
}

fn socp_stages(c: &mut Criterion) {
    let mut group = c.benchmark_group("socp");
    group.sample_size(10);
    let socp = Socp::new(SolverSettings::default());
    let energy = Objective {
        energy: 0.1,
        ..Objective::default()
    };
    for points in [101, 1001, 10001] {
        let (_, discrete) = prepared(points);
        for (name, objective) in [
            ("time", Objective::time_only()),
            ("time_energy", energy.clone()),
        ] {
            let with_objective = discrete.with_objective(objective).expect("valid objective");
            group.bench_with_input(BenchmarkId::new(name, points), &with_objective, |b, d| {
                b.iter(|| socp.solve(d, None))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, fast_stages, socp_stages);
criterion_main!(benches);
