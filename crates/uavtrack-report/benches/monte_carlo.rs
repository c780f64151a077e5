//! Closed-loop and Monte Carlo timings (the targets of BENCHMARKS.md):
//!
//! * one closed-loop run, `paper` preset, H = 6, 100 steps, multi-start
//!   n = 10;
//! * the 100-run Monte Carlo study of the same set-up on 2 threads
//!   (target: ≤ 60 s on 2 cores).
//!
//! Run with `cargo bench -p uavtrack-report --bench monte_carlo`.

use criterion::{Criterion, criterion_group, criterion_main};
use std::time::Duration;
use uavtrack::sim::{MonteCarloSettings, SimSettings, monte_carlo, simulate};
use uavtrack::{PlannerSettings, Scenario};

fn multistart(algorithm: &str) -> Box<dyn uavtrack::Planner> {
    PlannerSettings::default_for("multistart")
        .and_then(|s| Ok(s.with_algorithm(algorithm.parse()?).with_starts(10)))
        .and_then(|s| s.build())
        .expect("multistart planner")
}

fn bench(c: &mut Criterion) {
    let problem = Scenario::preset("paper")
        .unwrap()
        .with_horizon(6)
        .unwrap()
        .problem;
    let sim = SimSettings {
        steps: 100,
        warm_start: true,
        ..SimSettings::default()
    };
    let mut g = c.benchmark_group("closed_loop");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    for alg in ["pqn", "panoc"] {
        let mut p = multistart(alg);
        g.bench_function(format!("run_h6_100_steps_multistart10_{alg}"), |b| {
            b.iter(|| simulate(&problem, p.as_mut(), &sim, 1, 0).unwrap())
        });
    }
    g.finish();
    let mut g = c.benchmark_group("monte_carlo");
    g.sample_size(10).measurement_time(Duration::from_secs(60));
    let settings = MonteCarloSettings {
        runs: 100,
        sim,
        seed: 1,
        threads: 2,
    };
    let p = multistart("pqn");
    g.bench_function("100_runs_h6_100_steps_multistart10_pqn_2_threads", |b| {
        b.iter(|| monte_carlo(&problem, p.as_ref(), &settings, &|_| {}).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
