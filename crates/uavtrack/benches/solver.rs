//! Continuous-solver benchmarks on the built-in presets (H = 10): one local
//! solve per algorithm from a fixed start, the mean over the ten multi-start
//! starts, and multistart(10) on a two-thread pool.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;
use uavtrack::Scenario;
use uavtrack::solver::{
    Algorithm, LocalSettings, LocalSolver, MultistartSettings, multistart, start_points,
};

fn local(c: &mut Criterion) {
    let mut group = c.benchmark_group("local");
    group
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    for name in ["paper", "team"] {
        let problem = Scenario::preset(name).unwrap().problem;
        let starts = start_points(&problem, &MultistartSettings::default(), None);
        for alg in Algorithm::ALL {
            let mut solver = LocalSolver::new(
                &problem,
                LocalSettings {
                    algorithm: *alg,
                    ..Default::default()
                },
            );
            // Start 1: the first random start of seed 1.
            group.throughput(Throughput::Elements(1));
            group.bench_function(format!("{alg}/{name}/start1"), |b| {
                b.iter(|| solver.solve(black_box(&starts[1])))
            });
            // Every start of multistart(10) in turn (time per element = mean
            // time per solve).
            group.throughput(Throughput::Elements(starts.len() as u64));
            group.bench_function(format!("{alg}/{name}/10-starts"), |b| {
                b.iter(|| {
                    for x0 in &starts {
                        black_box(solver.solve(black_box(x0)));
                    }
                })
            });
        }
    }
    group.finish();
}

fn multi(c: &mut Criterion) {
    let mut group = c.benchmark_group("multistart10");
    group
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    for name in ["paper", "team"] {
        let problem = Scenario::preset(name).unwrap().problem;
        for alg in [Algorithm::Pqn, Algorithm::Panoc] {
            let ms = MultistartSettings {
                local: LocalSettings {
                    algorithm: alg,
                    ..Default::default()
                },
                ..Default::default()
            };
            group.bench_function(format!("{alg}/{name}/2-threads"), |b| {
                b.iter(|| pool.install(|| multistart(black_box(&problem), &ms, None)))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, local, multi);
criterion_main!(benches);
