//! Objective benchmarks: J and J + ∇J on the built-in presets (H = 10).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;
use uavtrack::{NboObjective, Parametrization, Scenario};

mod common;

use common::plan;

fn objective(c: &mut Criterion) {
    let mut group = c.benchmark_group("objective");
    group
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    for name in ["paper", "team"] {
        let s = Scenario::preset(name).unwrap();
        let mut obj = NboObjective::new(&s.problem);
        let x = plan(obj.dim());
        let mut g = vec![0.0; obj.dim()];
        group.bench_function(format!("J/{name}"), |b| {
            b.iter(|| obj.value(black_box(&x), Parametrization::Controls))
        });
        group.bench_function(format!("J+grad/{name}"), |b| {
            b.iter(|| obj.value_and_gradient(black_box(&x), Parametrization::Controls, &mut g))
        });
    }
    group.finish();
}

criterion_group!(benches, objective);
criterion_main!(benches);
