//! Closed loop (receding horizon) and Monte Carlo (spec §5).
//!
//! * [`closed_loop`] — truth, tracker and UAVs advanced one step at a time:
//!   plan, apply the first control, move the targets, measure, filter;
//! * [`mod@monte_carlo`] — independent runs in parallel, each seeded from the
//!   master seed and its index, with a progress observer;
//! * [`noise`] — seeds and the random draws of a step;
//! * [`association`] — the gate and the global-nearest-neighbour
//!   association of unlabelled scans (spec §10);
//! * [`metrics`] — the optimal assignment, the OSPA distance and the swaps
//!   of the multi-target metrics (spec §10).
//!
//! The metric of a run is the mean over its steps of the target-location
//! error `|G (χ_k − ξ_k)|` (m), averaged over the targets when there are
//! several; every run also records the OSPA distance, the swaps, the share
//! of missed detections and the false alarms that updated a track
//! (spec §10).

pub mod association;
pub mod closed_loop;
pub mod metrics;
pub mod monte_carlo;
pub mod noise;

pub use closed_loop::{
    ClosedLoop, Decision, PlannerView, RunResult, ScanCounts, SimSettings, StepRecord,
    TargetRecord, false_alarm, shift, simulate, simulate_seeded,
};
pub use monte_carlo::{
    MonteCarloResult, MonteCarloSettings, RunSummary, monte_carlo, monte_carlo_runs,
};
pub use noise::{StepNoise, run_seed, splitmix64};

#[cfg(test)]
mod tests;
