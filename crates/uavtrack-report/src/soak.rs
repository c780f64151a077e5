//! Long closed-loop runs that keep summaries, not records.
//!
//! [`uavtrack::sim::simulate`] keeps the record of every step (the
//! `simulate` command writes them all). A soak run of 10⁶ steps must not:
//! [`soak`] drives the same loop ([`ClosedLoop::advance`] with the noise of
//! [`uavtrack::sim::simulate_seeded`], drawn in the same order, so step
//! `k` is the same as in `simulate_seeded` with the same seed) and keeps
//! only running summaries and one [`Checkpoint`] every
//! [`SoakSettings::every`] steps: the steps so far, the time per step over
//! the last interval, the resident memory of the process, the largest
//! asymmetry `max |P − Pᵀ|` and the smallest eigenvalue of every posterior
//! covariance `P` seen so far.
//!
//! Memory flat means the resident set does not grow after warm-up; time
//! flat means the per-step time of late intervals is that of early ones.

use crate::ReportError;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::time::{Duration, Instant};
use uavtrack::sim::noise::standard_normal4;
use uavtrack::sim::{ClosedLoop, StepNoise, StepRecord};
use uavtrack::{InputError, Planner, Problem};

/// Settings of a soak run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SoakSettings {
    /// Closed-loop steps (default 10⁶).
    pub steps: usize,
    /// Steps between checkpoints (default 10⁵).
    pub every: usize,
    /// Seed of the run's generator (default 1).
    pub seed: u64,
    /// Warm-start each solve with the shifted previous plan (default true).
    pub warm_start: bool,
}

impl Default for SoakSettings {
    fn default() -> Self {
        Self {
            steps: 1_000_000,
            every: 100_000,
            seed: 1,
            warm_start: true,
        }
    }
}

impl SoakSettings {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), InputError> {
        if self.steps == 0 {
            return Err(InputError::new("steps", "must be >= 1, got 0"));
        }
        if self.every == 0 {
            return Err(InputError::new("every", "must be >= 1, got 0"));
        }
        Ok(())
    }
}

/// The state of a soak run after some steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Checkpoint {
    /// Steps done.
    pub step: usize,
    /// Wall-clock time since the start.
    pub elapsed: Duration,
    /// Mean wall-clock time per step since the previous checkpoint.
    pub step_time: Duration,
    /// Resident set size of the process (KiB; `None` where
    /// `/proc/self/status` cannot be read).
    pub rss_kib: Option<u64>,
    /// Largest `|P_ij − P_ji|` over every covariance so far.
    pub max_asymmetry: f64,
    /// Smallest eigenvalue of every (symmetrised) covariance so far.
    pub min_eigenvalue: f64,
    /// Mean target-location error over steps `1..=step` (m).
    pub mean_error: f64,
    /// Target-location error at this step (m).
    pub error: f64,
    /// Whether every state value so far was finite.
    pub finite: bool,
}

/// What a soak run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct SoakResult {
    /// One checkpoint every [`SoakSettings::every`] steps, and one at the
    /// last step.
    pub checkpoints: Vec<Checkpoint>,
    /// Wall-clock time of the run.
    pub wall_time: Duration,
}

impl SoakResult {
    /// The last checkpoint.
    pub fn last(&self) -> Option<&Checkpoint> {
        self.checkpoints.last()
    }
}

/// Resident set size of this process in KiB (`VmRSS` of
/// `/proc/self/status`), `None` where there is no such file.
pub fn rss_kib() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Running summaries of the covariances and errors.
struct Acc {
    max_asym: f64,
    min_eig: f64,
    err_sum: f64,
    finite: bool,
}

impl Acc {
    fn add(&mut self, rec: &StepRecord) {
        for t in &rec.targets {
            let p = &t.cov;
            let asym = (p - p.transpose()).amax();
            let sym = (p + p.transpose()) * 0.5;
            let eig = sym.symmetric_eigenvalues().min();
            self.max_asym = self.max_asym.max(asym);
            self.min_eig = self.min_eig.min(eig);
            self.finite &= p
                .iter()
                .chain(t.estimate.iter())
                .chain(t.truth.iter())
                .all(|v| v.is_finite());
        }
        self.err_sum += rec.mean_error();
    }
}

/// Runs `settings.steps` closed-loop steps of `planner` from `initial`,
/// keeping only summaries; `on_checkpoint` sees every checkpoint as it is
/// taken (for progress).
pub fn soak(
    initial: &Problem,
    planner: &mut dyn Planner,
    settings: &SoakSettings,
    on_checkpoint: &mut dyn FnMut(&Checkpoint),
) -> Result<SoakResult, ReportError> {
    settings.validate()?;
    let t0 = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let draws: Vec<_> = initial
        .targets
        .iter()
        .map(|_| standard_normal4(&mut rng))
        .collect();
    let mut cl = ClosedLoop::new(initial, &draws, settings.warm_start)?;
    let sensors: Vec<_> = initial.uavs.iter().map(|u| u.sensor).collect();
    let mut noise = StepNoise::for_sensors(initial.targets.len(), &sensors);
    let mut acc = Acc {
        max_asym: 0.0,
        min_eig: f64::INFINITY,
        err_sum: 0.0,
        finite: true,
    };
    let mut checkpoints = Vec::with_capacity(settings.steps / settings.every + 2);
    let (mut t_prev, mut k_prev) = (Instant::now(), 0usize);
    for k in 1..=settings.steps {
        noise.fill(&mut rng);
        let rec = cl.advance(planner, &noise).map_err(ReportError::Library)?;
        acc.add(&rec);
        if k % settings.every == 0 || k == settings.steps {
            let now = Instant::now();
            let cp = Checkpoint {
                step: k,
                elapsed: now - t0,
                step_time: (now - t_prev) / (k - k_prev).max(1) as u32,
                rss_kib: rss_kib(),
                max_asymmetry: acc.max_asym,
                min_eigenvalue: acc.min_eig,
                mean_error: acc.err_sum / k as f64,
                error: rec.mean_error(),
                finite: acc.finite,
            };
            on_checkpoint(&cp);
            checkpoints.push(cp);
            (t_prev, k_prev) = (now, k);
        }
    }
    Ok(SoakResult {
        checkpoints,
        wall_time: t0.elapsed(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use uavtrack::sim::{SimSettings, simulate_seeded};

    #[test]
    fn the_soak_loop_is_the_simulation_loop() {
        let problem = crate::experiments::paper_problem(4).unwrap();
        let mut planner = crate::experiments::config("prune-a", 1).build().unwrap();
        let sim = SimSettings {
            steps: 25,
            warm_start: true,
            ..SimSettings::default()
        };
        let run = simulate_seeded(&problem, planner.as_mut(), &sim, 7).unwrap();
        let s = SoakSettings {
            steps: 25,
            every: 5,
            seed: 7,
            warm_start: true,
        };
        let res = soak(&problem, planner.as_mut(), &s, &mut |_| {}).unwrap();
        assert_eq!(res.checkpoints.len(), 5);
        let last = res.last().unwrap();
        assert_eq!(last.step, 25);
        assert_eq!(last.error.to_bits(), run.final_error().to_bits());
        assert!((last.mean_error - run.mean_error()).abs() <= 1e-12 * run.mean_error());
        for cp in &res.checkpoints {
            let rec = &run.records[cp.step];
            assert_eq!(cp.error.to_bits(), rec.mean_error().to_bits());
        }
        assert!(SoakSettings { every: 0, ..s }.validate().is_err());
    }
}
