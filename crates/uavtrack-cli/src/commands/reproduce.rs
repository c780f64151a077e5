//! `uavtrack reproduce`: every experiment of the seed paper, and the
//! resolution study it proposes, written as CSV + PNG + SVG with a
//! self-contained `DIR/report.md`.
//!
//! `DIR` is locked while the command runs (a second process on it is
//! refused, exit 2). Each finished experiment leaves a checkpoint in
//! `DIR/.resume/`; `--resume` skips the experiments whose checkpoint has the
//! same arguments and whose files are unchanged, and refuses (exit 2) a
//! checkpoint made with other arguments. Without `--resume` every selected
//! experiment runs and earlier checkpoints are removed.

use super::montecarlo::progress_bar;
use super::simulate::lift;
use crate::args::BadInput;
use indicatif::ProgressBar;
use std::path::PathBuf;
use uavtrack_report::experiments::{self, EXPERIMENTS, Progress, ReproduceConfig};

/// Arguments of `reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output directory (CSV, PNG, SVG files and report.md).
    #[arg(long, default_value = "results", value_name = "DIR")]
    pub out: PathBuf,
    /// Shrink every experiment so the whole run takes well under a minute.
    #[arg(long)]
    pub quick: bool,
    /// Master seed of every random number.
    #[arg(long, default_value_t = 1, value_name = "S")]
    pub seed: u64,
    /// Monte Carlo runs of Fig. 5, the resolution study and the environment
    /// study (default: 100, or the quick size; the sensing study `camera`
    /// keeps its 20 runs per planner and per Pd level).
    #[arg(long, value_name = "R")]
    pub runs: Option<usize>,
    /// Closed-loop steps per run of Fig. 5, the environment study and the
    /// sensing study (default: 100, or the quick size).
    #[arg(long, value_name = "N")]
    pub steps: Option<usize>,
    /// Run only these experiments (comma-separated: local, closed,
    /// discrete, resolution, global, environment, camera).
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    pub only: Vec<String>,
    /// Skip the experiments an earlier, interrupted run into --out finished
    /// with the same arguments (their files must be unchanged).
    #[arg(long)]
    pub resume: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// The progress bar as the experiments' observer.
struct Bar(ProgressBar);

impl Progress for Bar {
    fn stage(&self, name: &str, total: u64) {
        self.0.set_message(name.to_string());
        self.0.set_length(total);
        self.0.set_position(0);
        self.0.reset_eta();
    }
    fn inc(&self, n: u64) {
        self.0.inc(n);
    }
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let mut cfg = if args.quick {
        ReproduceConfig::quick()
    } else {
        ReproduceConfig::full()
    };
    cfg.seed = args.seed;
    if let Some(r) = args.runs {
        cfg.runs = r;
        cfg.resolution_runs = r;
        cfg.environment_runs = r;
    }
    if let Some(n) = args.steps {
        cfg.steps = n;
        cfg.environment_steps = n;
        cfg.camera_steps = n;
    }
    if !args.only.is_empty() {
        for n in &args.only {
            if !EXPERIMENTS.contains(&n.as_str()) {
                return Err(BadInput::new(format!(
                    "--only: unknown experiment '{n}'; available: {}",
                    EXPERIMENTS.join(", ")
                ))
                .into());
            }
        }
        cfg.only = Some(args.only.clone());
    }
    cfg.validate()?;
    let bar = Bar(progress_bar(1, args.quiet));
    let rep = experiments::reproduce_with(&cfg, &args.out, &bar, args.resume).map_err(lift)?;
    bar.0.finish_and_clear();
    if !rep.resumed.is_empty() {
        println!(
            "resumed: {} (finished by an earlier run)",
            rep.resumed.join(", ")
        );
    }
    println!(
        "wrote {} files to {} in {:.1} s; report: {}",
        rep.files.len(),
        args.out.display(),
        rep.wall_time.as_secs_f64(),
        args.out.join("report.md").display()
    );
    Ok(())
}
