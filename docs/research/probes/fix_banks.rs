//! The search over the sub-box of the controls where the first UAV's banks
//! of the given steps are fixed at their upper limit ([`solve_in_box`]):
//! what a proof that `J` decreases in those banks would buy, bank by bank
//! (docs/research/global-bound.md, "What the open targets need"). It certifies the
//! optimum of the sub-box only.
//!
//! `cargo run --release -p uavtrack --example fix_banks -- PRESET H STEPS [GAP] [LIMIT_S] [THREADS]`
//! with `STEPS` a comma-separated list of steps (`0` is the first).

use std::time::Duration;
use uavtrack::scenario::Scenario;
use uavtrack::solver::global::{GlobalSettings, solve_in_box};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let name = a.get(1).map_or("paper", |s| s.as_str());
    let h: usize = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(6);
    let steps: Vec<usize> = a
        .get(3)
        .map_or("", |s| s.as_str())
        .split(',')
        .filter_map(|s| s.parse().ok())
        .collect();
    let gap: f64 = a.get(4).and_then(|s| s.parse().ok()).unwrap_or(1e-4);
    let limit: f64 = a.get(5).and_then(|s| s.parse().ok()).unwrap_or(60.0);
    let threads: usize = a.get(6).and_then(|s| s.parse().ok()).unwrap_or(2);
    let p = Scenario::preset(name)
        .expect("preset")
        .with_horizon(h)
        .expect("horizon")
        .problem;
    let (mut lo, hi) = p.control_bounds();
    for &k in steps.iter().filter(|&&k| k < h) {
        lo[2 * k + 1] = hi[2 * k + 1];
    }
    let settings = GlobalSettings {
        gap,
        threads,
        time_limit: Some(Duration::from_secs_f64(limit)),
        ..Default::default()
    };
    let r = solve_in_box(&p, &settings, &lo, &hi, None, None).expect("solve");
    println!("preset,H,fixed_steps,status,objective,lower_bound,gap,boxes,time_s");
    println!(
        "{name},{h},{},{},{:.6},{:.6},{:.3e},{},{:.3}",
        steps
            .iter()
            .map(|k| k.to_string())
            .collect::<Vec<_>>()
            .join(" "),
        r.status.name(),
        r.objective,
        r.lower_bound,
        r.gap,
        r.stats.nodes_expanded,
        r.stats.time.as_secs_f64()
    );
}
