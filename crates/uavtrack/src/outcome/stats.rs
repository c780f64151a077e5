//! Typed statistics of a planning call ([`SolverStats`]); the CLI and the
//! report turn them into JSON and tables.

use super::SolveStatus;
use crate::plan::Plan;
use crate::search::SearchStats;
use crate::solver::Algorithm;
use std::time::Duration;

/// Statistics of one planning call, one variant per kind of solver.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum SolverStats {
    /// No statistics (planners outside the library).
    #[default]
    None,
    /// `local`.
    Local(LocalStats),
    /// `multistart`.
    Multistart(MultistartStats),
    /// `tree`, `prune-a`, `prune-b`, `beam`.
    Tree(TreeStats),
    /// `hybrid`.
    Hybrid(HybridStats),
    /// `global`.
    Global(Box<GlobalOutcomeStats>),
}

impl SolverStats {
    /// Iterations (local solvers, summed over starts) or nodes expanded.
    pub fn iterations(&self) -> u64 {
        match self {
            SolverStats::None => 0,
            SolverStats::Local(s) => s.iterations as u64,
            SolverStats::Multistart(s) => s.iterations,
            SolverStats::Tree(s) => s.counts.nodes_expanded,
            SolverStats::Hybrid(s) => s.iterations,
            SolverStats::Global(s) => s.search.nodes_expanded,
        }
    }

    /// Objective evaluations (local solvers) or leaves evaluated (tree).
    pub fn evaluations(&self) -> u64 {
        match self {
            SolverStats::None => 0,
            SolverStats::Local(s) => s.evaluations as u64,
            SolverStats::Multistart(s) => s.evaluations,
            SolverStats::Tree(s) => s.counts.leaves,
            SolverStats::Hybrid(s) => s.evaluations.saturating_add(s.discrete.counts.leaves),
            SolverStats::Global(s) => s.search.nodes_created,
        }
    }
}

/// Statistics of a `global` solve: the certificate and the search.
#[derive(Debug, Clone, PartialEq)]
pub struct GlobalOutcomeStats {
    /// Proven lower bound of `J` over every plan in the control box.
    pub lower_bound: f64,
    /// `(objective − lower_bound) / objective` of the returned plan.
    pub gap: f64,
    /// The gap target of the settings.
    pub gap_target: f64,
    /// How the search ended (`optimal`, `time_limit`, `node_limit`,
    /// `resolution_limit`: [`crate::solver::global::GlobalStatus::name`]).
    pub global_status: &'static str,
    /// Branching rule.
    pub branching: &'static str,
    /// Bytes of one open box (the unit of the node budget).
    pub bytes_per_node: usize,
    /// Node counts, times and the bound history.
    pub search: crate::solver::global::GlobalStats,
}

/// Statistics of one local solve.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalStats {
    /// Algorithm.
    pub algorithm: Algorithm,
    /// Stationarity tolerance of the settings.
    pub tolerance: f64,
    /// Iteration limit of the settings.
    pub max_iter: usize,
    /// Iterations.
    pub iterations: usize,
    /// Evaluations of `J` (with or without gradient).
    pub evaluations: usize,
    /// Final stationarity (see [`crate::solver::LocalResult::stationarity`]).
    pub stationarity: f64,
    /// Stages of the solve (see [`crate::solver::LocalResult::stages`]).
    pub stages: usize,
}

/// One start of a multi-start solve.
#[derive(Debug, Clone, PartialEq)]
pub struct StartRecord {
    /// Start index (0: the warm plan or the zero plan).
    pub index: usize,
    /// The starting plan.
    pub initial: Plan,
    /// `J` of the start's local solution.
    pub objective: f64,
    /// Status of its local solve.
    pub status: SolveStatus,
    /// Iterations of its local solve.
    pub iterations: usize,
    /// Evaluations of its local solve.
    pub evaluations: usize,
    /// Final stationarity of its local solve.
    pub stationarity: f64,
    /// Time of its local solve.
    pub time: Duration,
    /// Violation (m) of its plan (spec §9; 0: feasible).
    pub violation: f64,
}

/// Statistics of a multi-start solve.
#[derive(Debug, Clone, PartialEq)]
pub struct MultistartStats {
    /// The best start's local solve.
    pub local: LocalStats,
    /// Master seed of the random starts.
    pub seed: u64,
    /// Starts requested.
    pub starts_requested: usize,
    /// Starts solved (fewer than requested when the time limit tripped).
    pub starts_run: usize,
    /// Index of the best start.
    pub best_start: usize,
    /// Iterations over all starts.
    pub iterations: u64,
    /// Evaluations over all starts.
    pub evaluations: u64,
    /// The first [`crate::limits::MAX_START_RECORDS`] starts, in order.
    pub records: Vec<StartRecord>,
}

/// Statistics of a tree search.
#[derive(Debug, Clone, PartialEq)]
pub struct TreeStats {
    /// Method (`bnb`, `best-first`, `enumerate`, `prune-a`, `prune-b`, `beam`).
    pub method: String,
    /// Node counts.
    pub counts: SearchStats,
    /// Node counts of the beam that supplied branch-and-bound's first
    /// incumbent, if any.
    pub warm_start: Option<SearchStats>,
    /// `K` of pruning and beam.
    pub k: Option<usize>,
    /// Weight of PrunMethod-B.
    pub weight: Option<f64>,
}

/// One refined leaf of the hybrid planner.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedRecord {
    /// `leaf r` (the `r`-th best discrete leaf) or `warm`.
    pub label: String,
    /// `J` of the start.
    pub start_objective: f64,
    /// `J` after refinement.
    pub refined_objective: f64,
    /// Status of the refinement.
    pub status: SolveStatus,
    /// Iterations of the refinement.
    pub iterations: usize,
}

/// Statistics of the hybrid planner.
#[derive(Debug, Clone, PartialEq)]
pub struct HybridStats {
    /// The discrete search (method `bnb`, or `bnb+beam` when the beam
    /// supplied leaves too).
    pub discrete: TreeStats,
    /// `J` of the best discrete plan.
    pub discrete_objective: f64,
    /// Status of the discrete search.
    pub discrete_status: SolveStatus,
    /// Which start the returned plan came from (`leaf r`, `warm` or
    /// `discrete`).
    pub chosen: String,
    /// Every refinement, in order.
    pub seeds: Vec<SeedRecord>,
    /// Time of the refinements.
    pub refine_time: Duration,
    /// Local iterations over all refinements.
    pub iterations: u64,
    /// Local evaluations over all refinements.
    pub evaluations: u64,
}
