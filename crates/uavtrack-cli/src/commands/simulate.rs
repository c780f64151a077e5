//! `uavtrack simulate`: one receding-horizon closed-loop run (spec §5).
//!
//! Writes `DIR/steps.csv` (truth, estimate, covariance trace, error, UAV
//! states, controls, planning time per step) and `DIR/trajectory.png` /
//! `.svg`, then prints a summary.

use crate::args::{BlindArgs, PlannerArgs, ScenarioArgs, check_steps};
use serde_json::json;
use std::path::PathBuf;
use uavtrack::sim::{self, SimSettings};
use uavtrack_report::{ReportError, sim as report};

/// Arguments of `simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub planner: PlannerArgs,
    /// Number of closed-loop steps (at most 100000).
    #[arg(long, default_value_t = 100, value_name = "N")]
    pub steps: u64,
    /// Run index: the run's generator is seeded from (--seed, run), so run R
    /// here reproduces run R of `montecarlo` with the same seed.
    #[arg(long, default_value_t = 0, value_name = "R")]
    pub run: usize,
    /// Do not warm-start each solve with the shifted previous plan.
    #[arg(long)]
    pub no_warm_start: bool,
    #[command(flatten)]
    pub blind: BlindArgs,
    /// Output directory.
    #[arg(long, default_value = "results/simulate", value_name = "DIR")]
    pub out: PathBuf,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Maps a report-layer error to the CLI's error chain (library errors keep
/// their type, so bad input still exits with status 2).
pub fn lift(e: ReportError) -> anyhow::Error {
    match e {
        ReportError::Library(l) => l.into(),
        other => other.into(),
    }
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let scenario = args.scenario.load()?;
    let steps = check_steps(args.steps)?;
    let cfg = args.planner.settings()?;
    let mut planner = cfg.build()?;
    let seed = args.planner.seed;
    let settings = SimSettings {
        steps,
        warm_start: !args.no_warm_start,
        planner_view: args.blind.view(),
    };
    let result = sim::simulate(
        &scenario.problem,
        planner.as_mut(),
        &settings,
        seed,
        args.run,
    )?;
    let csv = args.out.join("steps.csv");
    report::run_table(&result, scenario.problem.dt)
        .write_csv(&csv)
        .map_err(lift)?;
    let title = format!(
        "Closed loop, {} (H = {})",
        planner.name(),
        scenario.problem.horizon
    );
    let name = planner.name();
    let [png, svg] = report::trajectory_chart(&title, &[(name.as_str(), &result)])
        .render(&args.out.join("trajectory"))
        .map_err(lift)?;
    let summary = json!({
        "scenario": scenario.name,
        "solver": planner.name(),
        "horizon": scenario.problem.horizon,
        "steps": args.steps,
        "seed": seed,
        "time_limit_s": cfg.time_limit().map(|t| t.as_secs_f64()),
        "steps_time_limit": result.records.iter().filter(|r| r.decision.as_ref().is_some_and(|d| d.status == uavtrack::SolveStatus::TimeLimit)).count(),
        "run": args.run,
        "run_seed": result.seed,
        "planner_view": args.blind.view().name(),
        "min_clearance_m": result.min_clearance(),
        "min_separation_margin_m": result.min_separation_margin(),
        "mean_error_m": result.mean_error(),
        "ospa_m": result.mean_ospa(),
        "swaps": result.swaps(),
        "missed_share": result.missed_share(),
        "false_updates": result.false_updates(),
        "final_error_m": result.final_error(),
        "mean_cov_trace": result.mean_cov_trace(),
        "mean_plan_time_s": result.mean_plan_time().as_secs_f64(),
        "max_plan_time_s": result.max_plan_time().as_secs_f64(),
        "wall_time_s": result.wall_time.as_secs_f64(),
        "files": [csv, png, svg],
    });
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "scenario   {} (H = {}), solver {}, {} steps, seed {} run {}",
            scenario.name,
            scenario.problem.horizon,
            planner.name(),
            args.steps,
            seed,
            args.run
        );
        println!(
            "mean error {:.3} m (final {:.3} m)",
            result.mean_error(),
            result.final_error()
        );
        println!(
            "planning   {:.2} ms per step on average, {:.2} ms at most; run took {:.2} s",
            result.mean_plan_time().as_secs_f64() * 1e3,
            result.max_plan_time().as_secs_f64() * 1e3,
            result.wall_time.as_secs_f64()
        );
        println!(
            "wrote      {}, {}, {}",
            csv.display(),
            png.display(),
            svg.display()
        );
    }
    Ok(())
}
