//! The short soak (10⁴ closed-loop steps of the `paper` preset with the
//! `prune-a` planner): every state stays finite, every covariance
//! symmetric positive definite, and the memory flat after warm-up (the
//! loop keeps summaries, not step records). The 10⁶-step run is in
//! BENCHMARKS.md (`cargo run --release -p uavtrack-report --example soak`).

use uavtrack_report::experiments::{config, paper_problem};
use uavtrack_report::soak::{SoakSettings, soak};

#[test]
fn ten_thousand_steps_stay_finite_spd_and_flat() {
    let problem = paper_problem(6).unwrap();
    let mut planner = config("prune-a", 1).build().unwrap();
    let settings = SoakSettings {
        steps: 10_000,
        every: 1_000,
        ..SoakSettings::default()
    };
    let res = soak(&problem, planner.as_mut(), &settings, &mut |_| {}).unwrap();
    assert_eq!(res.checkpoints.len(), 10);
    for c in &res.checkpoints {
        assert!(c.finite, "step {}: a non-finite state", c.step);
        assert!(
            c.max_asymmetry <= 1e-9,
            "step {}: |P - P^T| = {}",
            c.step,
            c.max_asymmetry
        );
        assert!(
            c.min_eigenvalue > 0.0,
            "step {}: min eig {}",
            c.step,
            c.min_eigenvalue
        );
        assert!(c.mean_error.is_finite() && c.error.is_finite());
    }
    // A step record is several hundred bytes: keeping 9 000 of them would
    // add megabytes between the second checkpoint and the last.
    let rss: Vec<u64> = res.checkpoints.iter().filter_map(|c| c.rss_kib).collect();
    if rss.len() == res.checkpoints.len() {
        let growth = rss[rss.len() - 1] as i64 - rss[1] as i64;
        assert!(
            growth < 1024,
            "RSS grew by {growth} KiB after warm-up: {rss:?}"
        );
    }
}
