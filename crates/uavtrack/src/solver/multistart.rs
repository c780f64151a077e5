//! Multi-start: local solves from many starting plans, in parallel.
//!
//! Start 0 is the given plan (or the all-zero plan); starts `1..N` are
//! uniform random plans in the control box, drawn in order from a
//! `ChaCha8` generator seeded with [`MultistartSettings::seed`] before any
//! solve begins. The starts are solved in parallel on the current rayon
//! pool (or on a pool of [`MultistartSettings::threads`] threads), each
//! worker with its own [`LocalSolver`] workspace; results are collected in
//! start order and the best is the smallest objective (ties: the lowest
//! index). Each local solve depends only on its start, so the output is
//! bit-identical whatever the number of threads, as long as no time limit
//! is set.

use super::local::{LocalResult, LocalSettings, LocalSolver};
use crate::error::InputError;
use crate::problem::Problem;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// Settings of the multi-start solver.
#[derive(Debug, Clone, PartialEq)]
pub struct MultistartSettings {
    /// Settings of every local solve. Default [`LocalSettings::default`].
    pub local: LocalSettings,
    /// Number of starts `N` (≥ 1). Default `10`.
    pub starts: usize,
    /// Seed of the random starts. Default `1`.
    pub seed: u64,
    /// Worker threads; `0` (the default) runs on the current rayon pool.
    pub threads: usize,
}

impl Default for MultistartSettings {
    fn default() -> Self {
        Self {
            local: LocalSettings::default(),
            starts: 10,
            seed: 1,
            threads: 0,
        }
    }
}

impl MultistartSettings {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), InputError> {
        self.local.validate()?;
        if self.starts == 0 {
            return Err(InputError::new("starts", "must be >= 1, got 0"));
        }
        Ok(())
    }
}

/// One start and its local solve.
#[derive(Debug, Clone, PartialEq)]
pub struct StartResult {
    /// The starting controls (flat layout of [`crate::Plan::to_flat`]).
    pub initial: Vec<f64>,
    /// The local solve from it.
    pub result: LocalResult,
}

/// Result of a multi-start solve.
#[derive(Debug, Clone, PartialEq)]
pub struct MultistartResult {
    /// Index of the best start in [`MultistartResult::starts`].
    pub best: usize,
    /// Every start, in start order.
    pub starts: Vec<StartResult>,
    /// Wall-clock time of the whole solve.
    pub time: Duration,
}

impl MultistartResult {
    /// The best start's local result.
    pub fn best_result(&self) -> &LocalResult {
        &self.starts[self.best].result
    }

    /// Total iterations over all starts.
    pub fn iterations(&self) -> usize {
        self.starts.iter().map(|s| s.result.iterations).sum()
    }

    /// Total evaluations of `J` over all starts.
    pub fn evaluations(&self) -> usize {
        self.starts.iter().map(|s| s.result.evaluations).sum()
    }
}

/// The `settings.starts` starting points: `first` (or zeros), then uniform
/// random controls in the box from `settings.seed`.
///
/// # Panics
/// If `first` has the wrong length.
pub fn start_points(
    problem: &Problem,
    settings: &MultistartSettings,
    first: Option<&[f64]>,
) -> Vec<Vec<f64>> {
    let n = problem.dim();
    let (lo, hi) = problem.control_bounds();
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let mut out = Vec::with_capacity(settings.starts);
    if settings.starts > 0 {
        out.push(match first {
            Some(x) => {
                assert_eq!(x.len(), n, "first start has the wrong length");
                x.to_vec()
            }
            None => vec![0.0; n],
        });
    }
    for _ in 1..settings.starts {
        out.push(
            lo.iter()
                .zip(&hi)
                .map(|(l, h)| rng.random_range(*l..=*h))
                .collect(),
        );
    }
    out
}

/// Runs the multi-start solver (see the module docs). `settings` should be
/// valid ([`MultistartSettings::validate`]).
///
/// # Panics
/// If `settings` are invalid or `first` has the wrong length.
pub fn multistart(
    problem: &Problem,
    settings: &MultistartSettings,
    first: Option<&[f64]>,
) -> MultistartResult {
    if let Err(e) = settings.validate() {
        panic!("invalid multi-start settings: {e}");
    }
    let t0 = Instant::now();
    let initial = start_points(problem, settings, first);
    let run = || -> Vec<LocalResult> {
        initial
            .par_iter()
            .map_init(
                || LocalSolver::new(problem, settings.local.clone()),
                |solver, x0| solver.solve(x0),
            )
            .collect()
    };
    let results = if settings.threads > 0 {
        match rayon::ThreadPoolBuilder::new()
            .num_threads(settings.threads)
            .build()
        {
            Ok(pool) => pool.install(run),
            // No pool could be created: the ambient pool gives the same results.
            Err(_) => run(),
        }
    } else {
        run()
    };
    let starts: Vec<StartResult> = initial
        .into_iter()
        .zip(results)
        .map(|(initial, result)| StartResult { initial, result })
        .collect();
    let best = starts.iter().enumerate().fold(0, |b, (i, s)| {
        if s.result.objective < starts[b].result.objective
            || !starts[b].result.objective.is_finite() && s.result.objective.is_finite()
        {
            i
        } else {
            b
        }
    });
    MultistartResult {
        best,
        starts,
        time: t0.elapsed(),
    }
}
