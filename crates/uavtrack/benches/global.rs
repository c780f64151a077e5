//! Global solver benchmarks: one box bound (the kernel of the search: the
//! first-order bound, the mean-value bound with its gradient enclosure,
//! the Taylor models of degree 1 and 2) and whole certified solves on
//! `paper` at small horizons, with every bound, with the Taylor models of
//! degree 1, without the Taylor model, and with the first-order bound
//! alone. The long runs of
//! docs/research/global-bound.md are measured with
//! `cargo run --release -p uavtrack --example global_sweep`.

mod common;

use common::{centre_box, preset};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;
use uavtrack::solver::global::{BoxBound, GlobalSettings, SlopeBound, TaylorBound, solve};

fn bound(c: &mut Criterion) {
    let mut group = c.benchmark_group("global-bound");
    group
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    for (name, h) in [("paper", 5), ("paper", 10), ("team", 6)] {
        let p = preset(name, h);
        let mut bb = BoxBound::new(&p);
        let (lo, hi) = p.control_bounds();
        let (lo2, hi2) = centre_box(&lo, &hi);
        let mut terms = vec![0.0; bb.n_terms()];
        group.bench_function(format!("{name}/H{h}"), |b| {
            b.iter(|| bb.bound(black_box(&lo2), black_box(&hi2), None, &mut terms))
        });
        // The mean-value bound of the same box (after its first-order bound,
        // whose discs and covariances it uses).
        let mut sb = SlopeBound::new(&p);
        bb.bound(&lo2, &hi2, None, &mut terms);
        group.bench_function(format!("{name}/H{h}/mean-value"), |b| {
            b.iter(|| sb.bound(&bb, black_box(&lo2), black_box(&hi2)))
        });
        // The Taylor model of the same box, with the first-order terms as
        // floors (as the search calls it).
        let tb = TaylorBound::new(&p);
        group.bench_function(format!("{name}/H{h}/taylor"), |b| {
            b.iter(|| tb.bound(black_box(&lo2), black_box(&hi2), Some(&terms)))
        });
        // Of degree 2 (quadratic models).
        let tb2 = TaylorBound::new(&p).with_degree(2);
        group.bench_function(format!("{name}/H{h}/taylor2"), |b| {
            b.iter(|| tb2.bound(black_box(&lo2), black_box(&hi2), Some(&terms)))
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
    for (h, gap, variant) in [
        (3, 1e-6, ""),
        (3, 1e-6, "/taylor1"),
        (3, 1e-6, "/no-taylor"),
        (3, 1e-6, "/first-order"),
        (4, 1e-4, ""),
        (4, 1e-4, "/taylor1"),
        (4, 1e-4, "/no-taylor"),
        (4, 1e-4, "/first-order"),
        (4, 1e-6, ""),
        (4, 1e-6, "/taylor1"),
        (4, 1e-6, "/no-taylor"),
    ] {
        let p = preset("paper", h);
        let s = GlobalSettings {
            gap,
            threads: 1,
            mean_value: variant != "/first-order",
            taylor: variant.is_empty() || variant == "/taylor1",
            taylor_degree: if variant == "/taylor1" { 1 } else { 2 },
            ..Default::default()
        };
        group.bench_function(format!("paper/H{h}/gap{gap:e}{variant}"), |b| {
            b.iter(|| solve(black_box(&p), &s, None, None).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bound, certify);
criterion_main!(benches);
