//! The planner seam: every solver of the NBO problem — local, multi-start,
//! tree search, pruning, hybrid — is a [`Planner`]. The CLI, the closed loop
//! and the experiments only see this trait, so a new planner plugs in
//! without touching them.

use crate::error::Result;
use crate::plan::Plan;
use crate::problem::Problem;
use serde_json::{Map, Value};
use std::time::Duration;

/// How a solve ended. Non-convergence is a status, not an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolveStatus {
    /// First-order optimality reached within tolerance (local solvers).
    Converged,
    /// Stopped at the iteration limit; the best point so far is returned.
    IterationLimit,
    /// Stopped at the time limit; the best point so far is returned.
    TimeLimit,
    /// A non-finite value stopped the solver; the best finite point is returned.
    NumericalTrouble,
    /// Proven optimum of the discrete problem (tree search).
    Optimal,
    /// Best of a heuristic search (pruning, beam); no optimality claim.
    Heuristic,
}

impl SolveStatus {
    /// Name used in JSON and tables.
    pub fn name(self) -> &'static str {
        match self {
            SolveStatus::Converged => "converged",
            SolveStatus::IterationLimit => "iteration_limit",
            SolveStatus::TimeLimit => "time_limit",
            SolveStatus::NumericalTrouble => "numerical_trouble",
            SolveStatus::Optimal => "optimal",
            SolveStatus::Heuristic => "heuristic",
        }
    }
}

/// Result of one planning call.
#[derive(Debug, Clone)]
pub struct PlanOutcome {
    /// Name of the planner that produced it (`local`, `multistart`, `tree`, ...).
    pub solver: String,
    /// The plan (one list of `H` controls per UAV).
    pub plan: Plan,
    /// `J` of the plan.
    pub objective: f64,
    /// How the solve ended.
    pub status: SolveStatus,
    /// Iterations (local solvers) or nodes expanded (tree search).
    pub iterations: usize,
    /// Objective (or objective + gradient) evaluations.
    pub evaluations: usize,
    /// Time spent on pre-computation (tree: measurement covariances).
    pub precompute_time: Duration,
    /// Time spent solving (excluding pre-computation).
    pub solve_time: Duration,
    /// Planner-specific statistics (node counts, per-start results, ...),
    /// reported verbatim in the CLI's JSON.
    pub details: Map<String, Value>,
}

/// A solver of the NBO problem.
pub trait Planner: Send + Sync {
    /// Short name (`local`, `multistart`, `tree`, ...).
    fn name(&self) -> String;

    /// Plans for `problem`; `warm` is an optional initial plan (local
    /// solvers start from it; the closed loop passes the shifted previous
    /// plan).
    fn plan(&self, problem: &Problem, warm: Option<&Plan>) -> Result<PlanOutcome>;
}
