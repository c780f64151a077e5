//! The soak run of BENCHMARKS.md: a closed loop of many steps (default
//! 10⁶) on the `paper` preset, keeping summaries only, printing one
//! Markdown row per checkpoint.
//!
//! `cargo run --release -p uavtrack-report --example soak -- [STEPS] [EVERY] [SOLVER] [H]`
//! (defaults 1000000, 100000, prune-a, 6).

use uavtrack::Scenario;
use uavtrack_report::experiments::config;
use uavtrack_report::soak::{SoakSettings, soak};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let steps: usize = a.first().map_or(Ok(1_000_000), |s| s.parse())?;
    let every: usize = a.get(1).map_or(Ok(100_000), |s| s.parse())?;
    let solver = a.get(2).cloned().unwrap_or_else(|| "prune-a".into());
    let h: usize = a.get(3).map_or(Ok(6), |s| s.parse())?;
    let problem = Scenario::preset("paper")?.with_horizon(h)?.problem;
    let mut planner = config(&solver, 1).build()?;
    let settings = SoakSettings {
        steps,
        every,
        ..SoakSettings::default()
    };
    println!(
        "paper preset, H = {h}, planner {}, {steps} steps",
        planner.name()
    );
    println!(
        "| step | elapsed s | µs / step (interval) | RSS KiB | max abs(P − Pᵀ) | min eig P | mean error m | error m | finite |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let res = soak(&problem, planner.as_mut(), &settings, &mut |c| {
        println!(
            "| {} | {:.1} | {:.1} | {} | {:.3e} | {:.4e} | {:.3} | {:.3} | {} |",
            c.step,
            c.elapsed.as_secs_f64(),
            c.step_time.as_secs_f64() * 1e6,
            c.rss_kib.map_or("–".into(), |r| r.to_string()),
            c.max_asymmetry,
            c.min_eigenvalue,
            c.mean_error,
            c.error,
            c.finite
        );
    })?;
    println!("wall {:.1} s", res.wall_time.as_secs_f64());
    Ok(())
}
