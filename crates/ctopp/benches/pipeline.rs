//! Criterion benches of the pipeline stages on the demo problem (SPEC §3):
//! path evaluation, constraint build, reachability, SOCP time-only and time + energy (γ₁ = 0.1).
//!
//!     cargo bench -p ctopp --bench pipeline

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use ctopp::solve::{reach, socp};
use ctopp::{demo_problem, Constraints, Objective, PathSamples, Problem, SolverSettings};

fn prepared(points: usize) -> (Problem, PathSamples, Constraints) {
    let problem = demo_problem(points).expect("demo problem");
    let samples =
        PathSamples::evaluate(problem.robot.as_ref(), problem.path.as_ref(), &problem.grid)
            .expect("path evaluates");
    let cons =
        Constraints::build(&samples, &problem.limits, &problem.boundary).expect("rows build");
    (problem, samples, cons)
}

fn fast_stages(c: &mut Criterion) {
    let mut group = c.benchmark_group("fast");
    for points in [101, 1001, 10001, 100001] {
        let (problem, samples, cons) = prepared(points);
        group.bench_with_input(BenchmarkId::new("path_eval", points), &problem, |b, p| {
            b.iter(|| PathSamples::evaluate(p.robot.as_ref(), p.path.as_ref(), &p.grid))
        });
        group.bench_with_input(BenchmarkId::new("build", points), &samples, |b, s| {
            b.iter(|| Constraints::build(s, &problem.limits, &problem.boundary))
        });
        group.bench_with_input(BenchmarkId::new("reachability", points), &cons, |b, c| {
            b.iter(|| reach::solve(c))
        });
    }
    group.finish();
}

fn socp_stages(c: &mut Criterion) {
    let mut group = c.benchmark_group("socp");
    group.sample_size(10);
    let settings = SolverSettings::default();
    let energy = Objective {
        energy: 0.1,
        ..Objective::default()
    };
    for points in [101, 1001, 10001] {
        let (problem, samples, cons) = prepared(points);
        for (name, objective) in [
            ("time", Objective::time_only()),
            ("time_energy", energy.clone()),
        ] {
            group.bench_with_input(BenchmarkId::new(name, points), &cons, |b, c| {
                b.iter(|| socp::solve(&samples, c, &objective, &problem.limits, &settings))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, fast_stages, socp_stages);
criterion_main!(benches);
