//! Global solver benchmarks: one box bound (the kernel of the search) and
//! whole certified solves on `paper` at small horizons. The long runs of
//! BENCHMARKS.md ("Certified global optimum") are measured with
//! `cargo run --release -p uavtrack --example global_sweep`.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;
use uavtrack::Scenario;
use uavtrack::solver::global::{BoxBound, GlobalSettings, solve};

fn bound(c: &mut Criterion) {
    let mut group = c.benchmark_group("global-bound");
    group
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    for (name, h) in [("paper", 10), ("team", 6)] {
        let p = Scenario::preset(name)
            .unwrap()
            .with_horizon(h)
            .unwrap()
            .problem;
        let mut bb = BoxBound::new(&p);
        let (lo, hi) = p.control_bounds();
        // A box a quarter of the control box wide around its centre.
        let lo2: Vec<f64> = lo
            .iter()
            .zip(&hi)
            .map(|(l, u)| 0.5 * (l + u) - 0.125 * (u - l))
            .collect();
        let hi2: Vec<f64> = lo
            .iter()
            .zip(&hi)
            .map(|(l, u)| 0.5 * (l + u) + 0.125 * (u - l))
            .collect();
        let mut terms = vec![0.0; bb.n_terms()];
        group.bench_function(format!("{name}/H{h}"), |b| {
            b.iter(|| bb.bound(black_box(&lo2), black_box(&hi2), None, &mut terms))
        });
    }
    group.finish();
}

fn certify(c: &mut Criterion) {
    let mut group = c.benchmark_group("global-solve");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_secs(1));
    for (h, gap) in [(3, 1e-6), (4, 1e-4)] {
        let p = Scenario::preset("paper")
            .unwrap()
            .with_horizon(h)
            .unwrap()
            .problem;
        let s = GlobalSettings {
            gap,
            threads: 1,
            ..Default::default()
        };
        group.bench_function(format!("paper/H{h}/gap{gap:e}"), |b| {
            b.iter(|| solve(black_box(&p), &s, None, None).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bound, certify);
criterion_main!(benches);
