//! The continuous solvers in an environment (spec §9) on the `urban`
//! preset (two UAVs, two targets, occluding and no-fly discs, wind, a
//! separation): the working objective of the staged solve (smoothed
//! occlusion and the augmented-Lagrangian penalty) against the exact `J`,
//! and one staged local solve against the same solve with the environment
//! removed.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;
use uavtrack::objective::constraints::Penalty;
use uavtrack::solver::{Algorithm, LocalSettings, LocalSolver, MultistartSettings, start_points};
use uavtrack::{NboObjective, Parametrization, Scenario};

fn working_objective(c: &mut Criterion) {
    let mut group = c.benchmark_group("urban_objective");
    group
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    let problem = Scenario::preset("urban").unwrap().problem;
    let x = start_points(&problem, &MultistartSettings::default(), None)[1].clone();
    let mut grad = vec![0.0; x.len()];
    let mut obj = NboObjective::new(&problem);
    group.bench_function("exact/J", |b| {
        b.iter(|| obj.value(black_box(&x), Parametrization::Controls))
    });
    group.bench_function("exact/J+grad", |b| {
        b.iter(|| obj.value_and_gradient(black_box(&x), Parametrization::Controls, &mut grad))
    });
    let nc = obj.constraints().len();
    obj.set_smoothing(Some(1.0 / 2.5));
    obj.set_penalty(Some(Penalty {
        rho: 1.0,
        margin: 1e-3,
        lambda: vec![0.5; nc],
    }));
    group.bench_function("working/J", |b| {
        b.iter(|| obj.value(black_box(&x), Parametrization::Controls))
    });
    group.bench_function("working/J+grad", |b| {
        b.iter(|| obj.value_and_gradient(black_box(&x), Parametrization::Controls, &mut grad))
    });
    group.finish();
}

fn staged_local(c: &mut Criterion) {
    let mut group = c.benchmark_group("urban_local");
    group
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_secs(1))
        .sample_size(20);
    let urban = Scenario::preset("urban").unwrap().problem;
    let calm = urban.without_environment();
    let x = start_points(&urban, &MultistartSettings::default(), None)[1].clone();
    for alg in [Algorithm::Pqn, Algorithm::Panoc] {
        for (name, problem) in [("environment", &urban), ("no-environment", &calm)] {
            let mut solver = LocalSolver::new(
                problem,
                LocalSettings {
                    algorithm: alg,
                    ..Default::default()
                },
            );
            group.bench_function(format!("{alg}/{name}"), |b| {
                b.iter(|| solver.solve(black_box(&x)))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, working_objective, staged_local);
criterion_main!(benches);
