//! Planner registry: builds any [`Planner`] from a [`PlannerConfig`], so the
//! CLI, the closed loop and the experiments select solvers by name.

use crate::error::InputError;
use crate::planner::Planner;

/// Every option a planner may take; each planner reads the ones it needs.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerConfig {
    /// Solver name: `local`, `multistart`, `tree`, `prune-a`, `prune-b`,
    /// `beam`, `hybrid`.
    pub solver: String,
    /// Local algorithm name (`panoc`, ...).
    pub algorithm: String,
    /// Number of starts of the multi-start solver.
    pub starts: usize,
    /// Master seed of every random number.
    pub seed: u64,
    /// Nodes kept per depth (pruning, beam).
    pub k: usize,
    /// Weight `w` of PrunMethod-B.
    pub weight: f64,
    /// Node budget of the full tree enumeration.
    pub node_budget: u64,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            solver: "multistart".into(),
            algorithm: "panoc".into(),
            starts: 10,
            seed: 1,
            k: 10,
            weight: 0.5,
            node_budget: 50_000_000,
        }
    }
}

/// Names of every solver [`build`] knows.
pub const SOLVERS: &[&str] = &[];

/// Builds the planner named by `cfg.solver`.
pub fn build(cfg: &PlannerConfig) -> Result<Box<dyn Planner>, InputError> {
    #[allow(clippy::match_single_binding)]
    match cfg.solver.as_str() {
        other => Err(InputError::new(
            "solver",
            format!("unknown solver '{other}'; available: {}", SOLVERS.join(", ")),
        )),
    }
}
