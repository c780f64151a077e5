//! Objective benchmarks: J and J + ∇J on the built-in presets (H = 10),
//! and on "team" with and without sensing footprints (spec §10): the exact
//! J of the footprints and the smoothed working objective of the
//! gradient-based solvers.

use criterion::{Criterion, criterion_group, criterion_main};
use std::time::Duration;
use uavtrack::{NboObjective, Scenario};

mod common;

use common::bench_objective;

fn objective(c: &mut Criterion) {
    let mut group = c.benchmark_group("objective");
    group
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    for name in ["paper", "team"] {
        let s = Scenario::preset(name).unwrap();
        bench_objective(&mut group, name, &mut NboObjective::new(&s.problem));
    }
    group.finish();
}

/// "team" without footprints, and with a ±30° forward sector of 70 m on
/// the first UAV and a left-looking 90° sector of 130 m on the second
/// (Pd 0.9): exact J, and the smoothed coverage of width 10 m.
fn objective_footprints(c: &mut Criterion) {
    let mut group = c.benchmark_group("objective_footprints");
    group
        .measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(500));
    let plain = Scenario::preset("team").unwrap().problem;
    let mut feet = plain.clone();
    for (u, (range, fov, center)) in feet
        .uavs
        .iter_mut()
        .zip([(70.0, 60.0, 0.0), (130.0, 90.0, 90.0)])
    {
        let f = &mut u.sensor.footprint;
        f.max_range = range;
        f.fov = f64::to_radians(fov);
        f.fov_center = f64::to_radians(center);
        u.sensor.detection_probability = 0.9;
    }
    let cases = [
        ("none", &plain, None),
        ("exact", &feet, None),
        ("smoothed", &feet, Some(0.1)),
    ];
    for (name, p, beta) in cases {
        let mut obj = NboObjective::new(p);
        obj.set_smoothing(beta);
        bench_objective(&mut group, name, &mut obj);
    }
    group.finish();
}

criterion_group!(benches, objective, objective_footprints);
criterion_main!(benches);
