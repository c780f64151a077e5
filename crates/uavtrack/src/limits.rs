//! Size limits of everything a user can ask for (flags, scenario keys,
//! library settings), checked before any work starts.
//!
//! A size above its limit is bad input ([`crate::InputError`] naming the
//! key or flag and the limit); a size below it is served — if it would take
//! very long, a time limit ([`crate::planner::Deadline`]) stops it. The
//! limits are chosen so that no accepted size can exhaust memory on its
//! own: each notes what it bounds.

use crate::error::InputError;

/// Largest horizon `H` (steps). The dense BFGS model of the local solver
/// holds `(2 H n_uav)²` numbers: at `H = 1000` and one UAV, 32 MB.
pub const MAX_HORIZON: usize = 1000;

/// Largest number of starts of the multi-start solver. Starts are drawn
/// lazily in batches, so memory does not grow with the count; this bounds
/// only the time of a run without a time limit (about a minute at the
/// `paper` preset's `H = 6`).
pub const MAX_STARTS: usize = 1_000_000;

/// Per-start records a multi-start outcome keeps (the first ones, in start
/// order); the best start is always reported.
pub const MAX_START_RECORDS: usize = 1000;

/// Largest number of discrete leaves the `hybrid` planner refines.
pub const MAX_HYBRID_LEAVES: usize = 10_000;

/// Largest `K` (nodes kept per depth) of `prune-a`, `prune-b` and `beam`.
pub const MAX_K: usize = 10_000_000;

/// Largest node budget of the tree solvers.
pub const MAX_NODE_BUDGET: u64 = 1_000_000_000_000;

/// Largest number of worker threads.
pub const MAX_THREADS: usize = 1024;

/// Largest number of closed-loop steps of one run (a run keeps one record
/// per step, a few hundred bytes each: about 40 MB at the limit).
pub const MAX_STEPS: usize = 100_000;

/// Largest number of Monte Carlo runs of a study (one summary per run).
pub const MAX_RUNS: usize = 1_000_000;

/// Largest time limit of one planning call (s).
pub const MAX_TIME_LIMIT_S: f64 = 1e9;

/// Checks `1 <= value <= max` for the size called `key`.
pub fn check_size(key: &str, value: u64, max: u64) -> Result<(), InputError> {
    if value == 0 {
        return Err(InputError::new(key, "must be >= 1, got 0"));
    }
    if value > max {
        return Err(InputError::new(
            key,
            format!("must be at most {max}, got {value}"),
        ));
    }
    Ok(())
}
