//! Monte Carlo studies of the closed loop.
//!
//! Run `r` of a study with master seed `m` is [`super::simulate`]`(…, m, r)`:
//! its generator is seeded with [`super::run_seed`]`(m, r)` and depends on
//! nothing else, so the results are identical whatever the number of
//! threads. Runs execute in parallel on a rayon pool; each worker owns a
//! planner made by [`Planner::fresh`] from the given one, whose workspace
//! serves every step of every run the worker executes (a plan never
//! depends on the workspace's history, so neither do the results).
//! [`monte_carlo_runs`] runs any subset of a study's runs and hands each
//! finished run to a hook, which is what a resumable study records.

use super::closed_loop::{RunResult, SimSettings, simulate};
use crate::error::{InputError, Result};
use crate::outcome::Planner;
use crate::problem::Problem;
use rayon::prelude::*;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// Settings of a Monte Carlo study.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MonteCarloSettings {
    /// Number of independent runs (1 to [`crate::limits::MAX_RUNS`];
    /// default 100).
    pub runs: usize,
    /// Settings of every run (default: 100 steps, warm start).
    pub sim: SimSettings,
    /// Master seed (default 1).
    pub seed: u64,
    /// Worker threads; 0 (the default) uses the current rayon pool.
    pub threads: usize,
}

impl Default for MonteCarloSettings {
    fn default() -> Self {
        Self {
            runs: 100,
            sim: SimSettings::default(),
            seed: 1,
            threads: 0,
        }
    }
}

impl MonteCarloSettings {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), InputError> {
        crate::limits::check_size("runs", self.runs as u64, crate::limits::MAX_RUNS as u64)?;
        if self.threads > crate::limits::MAX_THREADS {
            return Err(InputError::new(
                "threads",
                format!(
                    "must be at most {}, got {}",
                    crate::limits::MAX_THREADS,
                    self.threads
                ),
            ));
        }
        self.sim.validate()
    }
}

/// Summary of one run (what the per-run CSV holds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSummary {
    /// Run index.
    pub run: usize,
    /// Seed of the run's generator.
    pub seed: u64,
    /// Mean target-location error over steps `1..=N` (m).
    pub mean_error: f64,
    /// Target-location error at step `N` (m).
    pub final_error: f64,
    /// Mean of `Σ tr(P_k)` over steps `1..=N`.
    pub mean_cov_trace: f64,
    /// Mean planning time per step.
    pub mean_plan_time: Duration,
    /// Longest planning time of a step.
    pub max_plan_time: Duration,
    /// Wall-clock time of the run.
    pub wall_time: Duration,
    /// Smallest clearance to a no-fly disc (m; spec §9), `None` without
    /// no-fly discs ([`RunResult::min_clearance`]).
    pub min_clearance: Option<f64>,
    /// Smallest separation margin (m), `None` without a separation
    /// constraint ([`RunResult::min_separation_margin`]).
    pub min_separation_margin: Option<f64>,
    /// Mean OSPA distance over steps `1..=N` (m; spec §10,
    /// [`RunResult::mean_ospa`]).
    pub mean_ospa: f64,
    /// Steps with a swap ([`RunResult::swaps`]).
    pub swaps: usize,
    /// Share of the covered (UAV, target) pairs whose detection was missed,
    /// `None` when none was covered ([`RunResult::missed_share`]).
    pub missed_share: Option<f64>,
    /// False alarms that updated a track ([`RunResult::false_updates`]).
    pub false_updates: usize,
}

impl From<&RunResult> for RunSummary {
    fn from(r: &RunResult) -> Self {
        Self {
            run: r.run,
            seed: r.seed,
            mean_error: r.mean_error(),
            final_error: r.final_error(),
            mean_cov_trace: r.mean_cov_trace(),
            mean_plan_time: r.mean_plan_time(),
            max_plan_time: r.max_plan_time(),
            wall_time: r.wall_time,
            min_clearance: r.min_clearance(),
            min_separation_margin: r.min_separation_margin(),
            mean_ospa: r.mean_ospa(),
            swaps: r.swaps(),
            missed_share: r.missed_share(),
            false_updates: r.false_updates(),
        }
    }
}

/// Result of a study: one summary per run, in run order.
#[derive(Debug, Clone, PartialEq)]
pub struct MonteCarloResult {
    /// Name of the planner.
    pub planner: String,
    /// Per-run summaries, `runs[r].run == r`.
    pub runs: Vec<RunSummary>,
    /// Wall-clock time of the study.
    pub wall_time: Duration,
}

impl MonteCarloResult {
    /// The runs' mean target-location errors (m), in run order.
    pub fn mean_errors(&self) -> Vec<f64> {
        self.runs.iter().map(|r| r.mean_error).collect()
    }

    /// Average of the runs' mean errors (m).
    pub fn average_error(&self) -> f64 {
        self.runs.iter().map(|r| r.mean_error).sum::<f64>() / self.runs.len().max(1) as f64
    }

    /// Average of the runs' mean OSPA distances (m; spec §10).
    pub fn mean_ospa(&self) -> f64 {
        self.runs.iter().map(|r| r.mean_ospa).sum::<f64>() / self.runs.len().max(1) as f64
    }

    /// Average number of steps with a swap per run.
    pub fn mean_swaps(&self) -> f64 {
        self.runs.iter().map(|r| r.swaps as f64).sum::<f64>() / self.runs.len().max(1) as f64
    }

    /// Average of the runs' missed shares over the runs that have one
    /// (`None` when none has).
    pub fn mean_missed_share(&self) -> Option<f64> {
        let v: Vec<f64> = self.runs.iter().filter_map(|r| r.missed_share).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    }

    /// Average number of false alarms that updated a track per run.
    pub fn mean_false_updates(&self) -> f64 {
        self.runs
            .iter()
            .map(|r| r.false_updates as f64)
            .sum::<f64>()
            / self.runs.len().max(1) as f64
    }

    /// Average planning time per step over all runs.
    pub fn mean_plan_time(&self) -> Duration {
        self.runs.iter().map(|r| r.mean_plan_time).sum::<Duration>() / self.runs.len().max(1) as u32
    }
}

/// Runs a study. `progress` is called with the number of finished runs each
/// time a run finishes (from worker threads, in completion order).
pub fn monte_carlo(
    initial: &Problem,
    planner: &dyn Planner,
    settings: &MonteCarloSettings,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<MonteCarloResult> {
    let t0 = Instant::now();
    let all: Vec<usize> = (0..settings.runs).collect();
    let done = AtomicUsize::new(0);
    let runs = monte_carlo_runs(initial, planner, settings, &all, &|_| {
        progress(done.fetch_add(1, Ordering::SeqCst) + 1)
    })?;
    Ok(MonteCarloResult {
        planner: planner.name(),
        runs,
        wall_time: t0.elapsed(),
    })
}

/// Runs only the runs `runs` (indices below `settings.runs`) of a study and
/// returns their summaries in the order of `runs`. `on_run` is called with
/// each run's summary as soon as that run finishes (from worker threads, in
/// completion order) — the hook that lets a caller record finished runs
/// and later resume a study by running only the missing ones. Run `r` gives
/// the same numbers whichever other runs are run with it.
pub fn monte_carlo_runs(
    initial: &Problem,
    planner: &dyn Planner,
    settings: &MonteCarloSettings,
    runs: &[usize],
    on_run: &(dyn Fn(&RunSummary) + Sync),
) -> Result<Vec<RunSummary>> {
    settings.validate()?;
    if let Some(&r) = runs.iter().find(|&&r| r >= settings.runs) {
        return Err(InputError::new(
            "runs",
            format!("run {r} is outside the study's {} runs", settings.runs),
        )
        .into());
    }
    // Planners need not be `Sync`: workers make theirs from this one.
    let prototype = Mutex::new(planner.fresh());
    let work = || -> Result<Vec<RunSummary>> {
        runs.par_iter()
            .map_init(
                || match prototype.lock() {
                    Ok(p) => p.fresh(),
                    Err(poisoned) => poisoned.into_inner().fresh(),
                },
                |worker, &r| {
                    let res = simulate(initial, worker.as_mut(), &settings.sim, settings.seed, r)?;
                    let summary = RunSummary::from(&res);
                    on_run(&summary);
                    Ok(summary)
                },
            )
            .collect()
    };
    if settings.threads > 0 {
        match rayon::ThreadPoolBuilder::new()
            .num_threads(settings.threads)
            .build()
        {
            Ok(pool) => pool.install(work),
            // No pool could be made: the current one gives the same numbers.
            Err(_) => work(),
        }
    } else {
        work()
    }
}
