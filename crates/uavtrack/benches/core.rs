//! Objective benchmarks: J and J + ∇J on the built-in presets (H = 10).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;
use uavtrack::{NboObjective, Parametrization, Scenario};

/// A fixed, non-trivial plan: gentle turns and speed changes.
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
