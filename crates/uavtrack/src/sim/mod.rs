//! Closed loop (receding horizon) and Monte Carlo (spec §5).
//!
//! * [`closed_loop`] — truth, tracker and UAVs advanced one step at a time:
//!   plan, apply the first control, move the targets, measure, filter;
//! * [`mod@monte_carlo`] — independent runs in parallel, each seeded from the
//!   master seed and its index, with a progress observer;
//! * [`noise`] — seeds and the standard-normal draws of a step.
//!
//! The metric of a run is the mean over its steps of the target-location
//! error `|G (χ_k − ξ_k)|` (m), averaged over the targets when there are
//! several.

pub mod closed_loop;
pub mod metrics;
pub mod monte_carlo;
pub mod noise;

pub use closed_loop::{
    ClosedLoop, Decision, PlannerView, RunResult, ScanCounts, SimSettings, StepRecord, TargetRecord,
    shift,
    simulate, simulate_seeded,
};
pub use monte_carlo::{
    MonteCarloResult, MonteCarloSettings, RunSummary, monte_carlo, monte_carlo_runs,
};
pub use noise::{StepNoise, run_seed, splitmix64};

#[cfg(test)]
mod tests;
