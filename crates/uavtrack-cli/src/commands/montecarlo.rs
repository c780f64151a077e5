//! `uavtrack montecarlo`: independent closed-loop runs in parallel, for one
//! or several planners.
//!
//! Run `r` is seeded from (`--seed`, `r`), so the results are identical for
//! any `--threads`. Writes `DIR/runs.csv` (one row per planner and run) and
//! `DIR/cdf.png` / `.svg` (CDF of the runs' mean target-location errors),
//! then prints a summary per planner. A progress bar is drawn on stderr
//! when it is a terminal (never with `--quiet`).
//!
//! Resume: `DIR` is locked for the whole study (a second process on the
//! same `DIR` is refused, exit 2); the arguments are recorded in
//! `DIR/manifest.json` and every finished run is appended at once to
//! `DIR/runs.jsonl` ([`uavtrack_report::resume`]). After an interruption,
//! `--resume` with the same arguments runs only the missing runs; with
//! other arguments it is refused (exit 2) naming them; with no records it
//! starts afresh. Without `--resume`, a directory holding an unfinished
//! study is refused (exit 2) and a finished one is replaced.

use super::simulate::lift;
use crate::args::{BlindArgs, PlannerArgs, ScenarioArgs, check_runs, check_steps};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;
use std::collections::HashMap;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;
use uavtrack::sim::{
    MonteCarloResult, MonteCarloSettings, PlannerView, RunSummary, SimSettings, monte_carlo_runs,
};
use uavtrack::{Planner, Scenario};
use uavtrack_report::resume::{self, DirLock, Manifest, Mode, RunRecord};
use uavtrack_report::sim as report;

/// Arguments of `montecarlo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub planner: PlannerArgs,
    /// Compare several planners (comma-separated names; each takes the
    /// other planner options). Default: the one of --solver.
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    pub solvers: Vec<String>,
    /// Number of independent runs (at most 1000000).
    #[arg(long, default_value_t = 100, value_name = "R")]
    pub runs: u64,
    /// Closed-loop steps per run (at most 100000).
    #[arg(long, default_value_t = 100, value_name = "N")]
    pub steps: u64,
    /// Do not warm-start each solve with the shifted previous plan.
    #[arg(long)]
    pub no_warm_start: bool,
    #[command(flatten)]
    pub blind: BlindArgs,
    /// Output directory.
    #[arg(long, default_value = "results/montecarlo", value_name = "DIR")]
    pub out: PathBuf,
    /// Continue the study recorded in --out: run only the runs not yet
    /// recorded there (the arguments must be the same).
    #[arg(long)]
    pub resume: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// A progress bar on stderr, hidden when stderr is not a terminal or
/// `quiet` is set.
pub fn progress_bar(total: u64, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template(
        "{msg:28} [{bar:36}] {pos}/{len} {elapsed_precise} (eta {eta})",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let scenario = args.scenario.load()?;
    let runs = check_runs(args.runs)?;
    let steps = check_steps(args.steps)?;
    let seed = args.planner.seed;
    let time_limit = args.planner.time_limit()?;
    let names = if args.solvers.is_empty() {
        vec![args.planner.solver.clone()]
    } else {
        args.solvers.clone()
    };
    // Parse → validate: build every planner before any work.
    let planners = names
        .iter()
        .map(|n| Ok(args.planner.settings_for(n)?.build()?))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let settings = MonteCarloSettings {
        runs,
        sim: SimSettings {
            steps,
            warm_start: !args.no_warm_start,
            planner_view: args.blind.view(),
        },
        seed,
        threads: 0,
    };
    let _lock = DirLock::acquire(&args.out).map_err(lift)?;
    let manifest = manifest(args, &scenario, &planners);
    let mode = if args.resume {
        Mode::Resume
    } else {
        Mode::Fresh
    };
    let study =
        resume::open_study(&args.out, &manifest, runs * planners.len(), mode).map_err(lift)?;
    let mut done: HashMap<(String, usize), RunSummary> = study
        .done
        .into_iter()
        .map(|r| ((r.planner, r.summary.run), r.summary))
        .collect();
    let resumed = done.len();
    let bar = progress_bar((runs * planners.len()) as u64, args.quiet);
    bar.inc(resumed as u64);
    let mut results: Vec<(String, MonteCarloResult)> = Vec::new();
    for p in &planners {
        let name = p.name();
        bar.set_message(name.clone());
        let t0 = Instant::now();
        let missing: Vec<usize> = (0..runs)
            .filter(|r| !done.contains_key(&(name.clone(), *r)))
            .collect();
        let record = |s: &RunSummary| {
            study.journal.append(&RunRecord {
                planner: name.clone(),
                summary: *s,
            });
            bar.inc(1);
        };
        for s in monte_carlo_runs(&scenario.problem, p.as_ref(), &settings, &missing, &record)? {
            done.insert((name.clone(), s.run), s);
        }
        let rows = (0..runs).map(|r| done[&(name.clone(), r)]).collect();
        results.push((
            name.clone(),
            MonteCarloResult {
                planner: name,
                runs: rows,
                wall_time: t0.elapsed(),
            },
        ));
    }
    study.journal.finish().map_err(lift)?;
    bar.finish_and_clear();
    let refs: Vec<(&str, &MonteCarloResult)> =
        results.iter().map(|(n, m)| (n.as_str(), m)).collect();
    let csv = args.out.join("runs.csv");
    report::monte_carlo_table(&refs)
        .write_csv(&csv)
        .map_err(lift)?;
    let title = format!(
        "Monte Carlo, {} runs × {} steps (H = {})",
        args.runs, args.steps, scenario.problem.horizon
    );
    let [png, svg] = report::cdf_chart(&title, &refs)
        .render(&args.out.join("cdf"))
        .map_err(lift)?;
    let rows: Vec<_> = results
        .iter()
        .map(|(n, m)| {
            let s = report::Stats::of(&m.mean_errors());
            json!({
                "solver": n,
                "runs": m.runs.len(),
                "mean_error_m": s.mean,
                "median_error_m": s.median,
                "p90_error_m": s.p90,
                "mean_ospa_m": m.mean_ospa(),
                "mean_swaps": m.mean_swaps(),
                "mean_missed_share": m.mean_missed_share(),
                "mean_false_updates": m.mean_false_updates(),
                "mean_plan_time_s": m.mean_plan_time().as_secs_f64(),
                "wall_time_s": m.wall_time.as_secs_f64(),
            })
        })
        .collect();
    if args.json {
        let out = json!({
            "scenario": scenario.name,
            "horizon": scenario.problem.horizon,
            "runs": args.runs,
            "steps": args.steps,
            "seed": seed,
            "planner_view": args.blind.view().name(),
            "time_limit_s": time_limit.map(|t| t.as_secs_f64()),
            "resumed_runs": resumed,
            "planners": rows,
            "files": [csv, png, svg],
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "scenario {} (H = {}), {} runs × {} steps, seed {}",
            scenario.name, scenario.problem.horizon, args.runs, args.steps, seed
        );
        if resumed > 0 {
            println!(
                "resumed: {resumed} runs taken from {}",
                args.out.join(resume::JOURNAL_FILE).display()
            );
        }
        println!(
            "{:<14} {:>12} {:>12} {:>12} {:>14} {:>10}",
            "solver", "mean err m", "median m", "p90 m", "plan ms/step", "wall s"
        );
        for (n, m) in &results {
            let s = report::Stats::of(&m.mean_errors());
            println!(
                "{:<14} {:>12.3} {:>12.3} {:>12.3} {:>14.3} {:>10.2}",
                n,
                s.mean,
                s.median,
                s.p90,
                m.mean_plan_time().as_secs_f64() * 1e3,
                m.wall_time.as_secs_f64()
            );
        }
        println!(
            "wrote {}, {}, {}",
            csv.display(),
            png.display(),
            svg.display()
        );
    }
    Ok(())
}

/// The arguments that fix the study's numbers: the scenario's content
/// (SHA-256 of its parsed form, after `--horizon`), the planners and every
/// planner setting, runs, steps, warm start, seed and `--blind` /
/// `--blind-to`.
fn manifest(args: &Args, scenario: &Scenario, planners: &[Box<dyn Planner>]) -> Manifest {
    let names: Vec<String> = planners.iter().map(|p| p.name()).collect();
    let m = Manifest::new()
        .with("command", "montecarlo")
        .with(
            "scenario_sha256",
            resume::sha256_hex(format!("{scenario:?}").as_bytes()),
        )
        .with("scenario", &scenario.name)
        .with("planners", names.join(","))
        .with_fields("planner", &args.planner)
        .without("planner.solver")
        .with("runs", args.runs)
        .with("steps", args.steps)
        .with("warm_start", !args.no_warm_start)
        .with("seed", args.planner.seed);
    // Recorded only when blind, so the studies of earlier versions resume.
    match args.blind.view() {
        PlannerView::Aware => m,
        view => m.with("planner_view", view.name()),
    }
}
