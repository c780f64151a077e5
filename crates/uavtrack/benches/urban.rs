//! The environment on `urban` (H = 6, 2 UAVs, 2 targets, wind, five
//! obstacles, a separation): J and J + ∇J with occlusion, the constraint
//! evaluation of a plan (violation), and the exact tree search — each also
//! on the same problem without the environment (`urban-blind`), to see what
//! wind, occlusion and constraints cost.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;
use uavtrack::search::ActionTree;
use uavtrack::search::exact::{self, ExactSettings};
use uavtrack::{NboObjective, Parametrization, Plan, Problem, Scenario};

/// The plan of `benches/core.rs`: gentle turns and speed changes.
fn plan(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            if i % 2 == 0 {
                0.5 * ((i as f64) * 0.7).sin()
            } else {
                0.04 * ((i as f64) * 0.3).cos()
            }
        })
        .collect()
}

fn urban(c: &mut Criterion) {
    let mut group = c.benchmark_group("urban");
    group
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    let aware: Problem = Scenario::preset("urban").unwrap().problem;
    let blind = aware.without_environment();
    for (name, p) in [("urban", &aware), ("urban-blind", &blind)] {
        let mut obj = NboObjective::new(p);
        let x = plan(obj.dim());
        let mut g = vec![0.0; obj.dim()];
        group.bench_function(format!("J/{name}"), |b| {
            b.iter(|| obj.value(black_box(&x), Parametrization::Controls))
        });
        group.bench_function(format!("J+grad/{name}"), |b| {
            b.iter(|| obj.value_and_gradient(black_box(&x), Parametrization::Controls, &mut g))
        });
        let pl = Plan::from_flat(&x, p.uavs.len());
        group.bench_function(format!("violation/{name}"), |b| {
            b.iter(|| p.violation(black_box(&pl)))
        });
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

criterion_group!(benches, urban);
criterion_main!(benches);
