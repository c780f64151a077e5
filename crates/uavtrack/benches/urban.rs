//! The environment on `urban` (H = 6, 2 UAVs, 2 targets, wind, five
//! obstacles, a separation): J and J + ∇J with occlusion, the constraint
//! evaluation of a plan (violation), and the exact tree search — each also
//! on the same problem without the environment (`urban-blind`), to see what
//! wind, occlusion and constraints cost; the working objective of the
//! continuous solvers' staged solve (smoothed occlusion and the
//! augmented-Lagrangian penalty) at the same plan; and one staged local
//! solve against the same solve without the environment.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;
use uavtrack::objective::constraints::Penalty;
use uavtrack::search::ActionTree;
use uavtrack::search::exact::{self, ExactSettings};
use uavtrack::solver::{Algorithm, LocalSettings, LocalSolver};
use uavtrack::{NboObjective, Parametrization, Plan, Problem, Scenario};

mod common;

use common::{bench_objective, plan};

fn urban(c: &mut Criterion) {
    let mut group = c.benchmark_group("urban");
    group
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    let aware: Problem = Scenario::preset("urban").unwrap().problem;
    let blind = aware.without_environment();
    for (name, p) in [("urban", &aware), ("urban-blind", &blind)] {
        let mut obj = NboObjective::new(p);
        let x = bench_objective(&mut group, name, &mut obj);
        let mut g = vec![0.0; obj.dim()];
        let pl = Plan::from_flat(&x, p.uavs.len());
        group.bench_function(format!("violation/{name}"), |b| {
            b.iter(|| p.violation(black_box(&pl)))
        });
        if name == "urban" {
            // The working objective of a smoothing stage with multipliers.
            let nc = obj.constraints().len();
            obj.set_smoothing(Some(1.0 / 2.5));
            obj.set_penalty(Some(Penalty {
                rho: 1.0,
                margin: 1e-3,
                lambda: vec![0.5; nc],
            }));
            group.bench_function("working-J/urban", |b| {
                b.iter(|| obj.value(black_box(&x), Parametrization::Controls))
            });
            group.bench_function("working-J+grad/urban", |b| {
                b.iter(|| obj.value_and_gradient(black_box(&x), Parametrization::Controls, &mut g))
            });
        }
        let tree = ActionTree::new(p).unwrap();
        group.bench_function(format!("tree-bnb/{name}"), |b| {
            b.iter(|| {
                exact::solve(black_box(&tree), &ExactSettings::default())
                    .unwrap()
                    .objective
            })
        });
    }
    group.finish();
}

fn staged_local(c: &mut Criterion) {
    let mut group = c.benchmark_group("urban_local");
    group
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_secs(1))
        .sample_size(20);
    let aware = Scenario::preset("urban").unwrap().problem;
    let blind = aware.without_environment();
    let x = plan(aware.dim());
    for alg in [Algorithm::Pqn, Algorithm::Panoc] {
        for (name, p) in [("urban", &aware), ("urban-blind", &blind)] {
            let mut solver = LocalSolver::new(
                p,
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

criterion_group!(benches, urban, staged_local);
criterion_main!(benches);
