//! What every solver shares, below the solvers and the registry that
//! builds them ([`crate::planner`]): the [`Planner`] seam, its
//! [`PlanOutcome`] with the [`SolveStatus`] and the typed statistics
//! ([`SolverStats`]), and the one clock, [`Deadline`]. The solvers import
//! these; nothing here imports the registry. (The statistics name the
//! data types their solvers report: the local [`crate::solver::Algorithm`],
//! the tree's [`crate::search::SearchStats`] and the global search's
//! [`crate::solver::global::GlobalStats`].)
//!
//! * [`Planner::plan`] takes `&mut self`: a planner owns its workspace
//!   (objective, BFGS memory, PANOC cache, …) across calls for problems of
//!   the same shape ([`ProblemShape`]) and rebuilds it when the shape
//!   changes. The plan never depends on the workspace's history.
//! * [`PlanOutcome`] separates the plan, its objective `J` and the
//!   [`SolveStatus`] from a typed record of statistics ([`SolverStats`]);
//!   the library builds no JSON.
//! * [`Deadline`] is the one clock of every solver (settings field
//!   `time_limit`).

mod deadline;
mod stats;

pub use deadline::{Deadline, cancelled, check_time_limit, set_cancel_flag};
pub use stats::{
    GlobalOutcomeStats, HybridStats, LocalStats, MultistartStats, SeedRecord, SolverStats,
    StartRecord, TreeStats,
};

use crate::error::Result;
use crate::plan::Plan;
use crate::problem::Problem;
use std::time::Duration;

/// How a solve ended (spec §8). Non-convergence is a status, not an error:
/// every status comes with the best plan found and its `J`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SolveStatus {
    /// `converged`: first-order optimality within tolerance (local solvers).
    Converged,
    /// `iteration_limit`: stopped at the iteration (or expansion) limit.
    IterationLimit,
    /// `time_limit`: stopped by the time limit; the best plan so far is
    /// returned.
    TimeLimit,
    /// `stalled`: no decrease of `J` possible from the current point (the
    /// line search fails in floating point, a stationarity plateau) before
    /// the tolerance was met; the point is returned.
    Stalled,
    /// `numerical_trouble`: a non-finite value stopped the solver; the best
    /// finite point is returned.
    NumericalTrouble,
    /// `optimal`: proven optimum of the discrete problem (exact tree
    /// search), or of the continuous problem within the gap target
    /// (`global`: only when the proven gap meets the target).
    Optimal,
    /// `heuristic`: best of a heuristic search (pruning, beam); no
    /// optimality claim.
    Heuristic,
    /// `resolution_limit`: the certified global search has no box left
    /// that it can split (every one is below the resolution of its bound)
    /// and the proven gap is above its target; the plan and a valid lower
    /// bound are returned (`global`).
    ResolutionLimit,
}

impl SolveStatus {
    /// Every status.
    pub const ALL: &'static [SolveStatus] = &[
        SolveStatus::Converged,
        SolveStatus::IterationLimit,
        SolveStatus::TimeLimit,
        SolveStatus::Stalled,
        SolveStatus::NumericalTrouble,
        SolveStatus::Optimal,
        SolveStatus::Heuristic,
        SolveStatus::ResolutionLimit,
    ];

    /// Name used in JSON, tables and CSV files.
    pub fn name(self) -> &'static str {
        match self {
            SolveStatus::Converged => "converged",
            SolveStatus::IterationLimit => "iteration_limit",
            SolveStatus::TimeLimit => "time_limit",
            SolveStatus::Stalled => "stalled",
            SolveStatus::NumericalTrouble => "numerical_trouble",
            SolveStatus::Optimal => "optimal",
            SolveStatus::Heuristic => "heuristic",
            SolveStatus::ResolutionLimit => "resolution_limit",
        }
    }
}

impl std::fmt::Display for SolveStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Result of one planning call.
#[derive(Debug, Clone)]
pub struct PlanOutcome {
    /// Name of the planner that produced it (`local`, `multistart`, `tree`, ...).
    pub solver: String,
    /// The plan (one list of `H` controls per UAV).
    pub plan: Plan,
    /// `J` of [`PlanOutcome::plan`] (always the returned plan's, whatever
    /// the status).
    pub objective: f64,
    /// How the solve ended.
    pub status: SolveStatus,
    /// Time spent on pre-computation (tree: measurement covariances, bounds).
    pub precompute_time: Duration,
    /// Time spent solving (excluding pre-computation).
    pub solve_time: Duration,
    /// Solver-specific statistics.
    pub stats: SolverStats,
}

impl PlanOutcome {
    /// Iterations (local solvers, summed over starts) or nodes expanded
    /// (tree search).
    pub fn iterations(&self) -> usize {
        usize::try_from(self.stats.iterations()).unwrap_or(usize::MAX)
    }

    /// Objective (or objective + gradient) evaluations, or leaves evaluated.
    pub fn evaluations(&self) -> usize {
        usize::try_from(self.stats.evaluations()).unwrap_or(usize::MAX)
    }
}

/// What a planner's workspace depends on: problems of the same shape share
/// a workspace (their initial states and beliefs may differ).
#[derive(Debug, Clone, PartialEq)]
pub struct ProblemShape {
    /// Horizon `H`.
    pub horizon: usize,
    /// Number of UAVs.
    pub uavs: usize,
    /// Number of targets.
    pub targets: usize,
    /// Discrete levels (accelerations, banks), if any.
    pub levels: Option<(Vec<f64>, Vec<f64>)>,
}

impl ProblemShape {
    /// The shape of `problem`.
    pub fn of(problem: &Problem) -> Self {
        Self {
            horizon: problem.horizon,
            uavs: problem.uavs.len(),
            targets: problem.targets.len(),
            levels: problem
                .discrete
                .as_ref()
                .map(|d| (d.accels.clone(), d.banks.clone())),
        }
    }
}

/// A solver of the NBO problem that keeps its workspace across calls.
///
/// Planners are `Send` (a worker thread may own one) but not necessarily
/// `Sync` (a workspace is mutable state): a parallel study gives each
/// worker its own planner from [`Planner::fresh`].
pub trait Planner: Send {
    /// Short name (`local`, `multistart`, `tree`, ...).
    fn name(&self) -> String;

    /// Plans for `problem` (its UAV states and beliefs are the initial
    /// state); `warm` is an optional initial plan (local solvers start from
    /// it; the closed loop passes the shifted previous plan). Reuses the
    /// workspace of the previous call when `problem` has the same shape.
    fn plan(&mut self, problem: &Problem, warm: Option<&Plan>) -> Result<PlanOutcome>;

    /// Plans one step of a receding horizon: the closed loop
    /// ([`crate::sim`]) calls this at every step, the first included, with
    /// the shifted previous plan as `warm` when it has one. A planner may
    /// spend less here than on a one-shot [`Planner::plan`], since the plan
    /// is applied for one step and replanned at the next (the multi-start
    /// polishes [`crate::solver::MultistartSettings::warm_polished_starts`]
    /// starts at every step instead of
    /// [`crate::solver::MultistartSettings::polished_starts`]). Default:
    /// [`Planner::plan`]. A planner that wraps another forwards this to
    /// the inner planner's `plan_step`.
    fn plan_step(&mut self, problem: &Problem, warm: Option<&Plan>) -> Result<PlanOutcome> {
        self.plan(problem, warm)
    }

    /// A planner with the same settings and an empty workspace (one per
    /// worker of a parallel study).
    fn fresh(&self) -> Box<dyn Planner>;
}
