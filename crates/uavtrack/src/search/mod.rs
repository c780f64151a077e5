//! Discrete solvers: the action tree of spec §4, exact search and pruning.
//!
//! The seed's MINLP chooses one root-to-leaf path of the tree of joint
//! action sequences ([`tree`]); its optimum is the leaf with the smallest
//! objective `J`. This module solves it directly:
//!
//! * [`exact`] — the exact optimum, by full enumeration (the seed's
//!   method, §III.B) or by branch-and-bound with an admissible
//!   reachable-set bound ([`bound`]); both return the identical leaf;
//! * [`prune`] — PrunMethod-A and PrunMethod-B (the seed's Algorithms 1
//!   and 2, §III.C), which keep `K` nodes per depth by scores built from
//!   `tr(R)`;
//! * [`beam`] — a beam of `K` nodes ranked by true cost plus lower bound;
//! * the seed's MINLP of the full or pruned tree in CPLEX LP format, for an
//!   external MINLP solver, is written by [`crate::minlp`];
//! * [`hybrid`] — the discrete search's best leaves seed the continuous
//!   local solver; the result is never worse than the best discrete plan;
//! * [`planners`] — the [`crate::planner::Planner`]s `tree`, `prune-a`,
//!   `prune-b`, `beam` and `hybrid`.
//!
//! Every search refuses, before allocating, a problem that exceeds its
//! budget (full enumeration: [`DEFAULT_NODE_BUDGET`] nodes by default) with
//! an input error that names the budget and the alternatives; the
//! statistics ([`SearchStats`]) and the pre-computation and solve times
//! are reported separately.
//!
//! Ties between leaves of equal `J` — every node at depth `H − 1` has `B`
//! leaves of equal `J`, since the last action moves a UAV only after the
//! last measurement — are broken by the lexicographic joint action sequence
//! (spec §4), so every method returns the same plan for the same optimum;
//! the last step's action comes out as action 0.

pub mod beam;
pub mod bound;
pub mod exact;
mod expand;
pub mod hybrid;
pub mod planners;
pub mod prune;
pub mod tree;

#[cfg(test)]
mod tests;

pub use tree::{ActionTree, DEFAULT_NODE_BUDGET, Sym4};

use crate::planner::SolveStatus;
use serde_json::{Map, Value, json};
use std::time::Duration;

/// Leaves of a search with their objectives: `(joint actions, J)`, best
/// first.
pub type Leaves = Vec<(Vec<usize>, f64)>;

/// Node counts of a tree search.
///
/// A node at depth `H − 1` stands for its `B` leaves, which share its
/// objective: they are counted as generated and evaluated when it is.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SearchStats {
    /// Nodes whose state and covariances were computed (leaves included).
    pub nodes_generated: u64,
    /// Nodes whose children were generated (the root included).
    pub nodes_expanded: u64,
    /// Nodes discarded because a lower bound exceeded the incumbent
    /// (branch-and-bound).
    pub nodes_pruned_by_bound: u64,
    /// Nodes discarded by rank (pruning rules, beam).
    pub nodes_discarded: u64,
    /// Leaves whose objective was evaluated.
    pub leaves: u64,
    /// Leaves of the full tree, `B^H` (saturating at `u64::MAX`).
    pub leaves_total: u64,
    /// Lower-bound evaluations.
    pub bound_evaluations: u64,
}

impl SearchStats {
    /// The counts as JSON fields.
    pub fn to_json(&self) -> Map<String, Value> {
        let mut m = Map::new();
        m.insert("nodes_generated".into(), json!(self.nodes_generated));
        m.insert("nodes_expanded".into(), json!(self.nodes_expanded));
        m.insert(
            "nodes_pruned_by_bound".into(),
            json!(self.nodes_pruned_by_bound),
        );
        m.insert("nodes_discarded".into(), json!(self.nodes_discarded));
        m.insert("leaves".into(), json!(self.leaves));
        m.insert("leaves_total".into(), json!(self.leaves_total));
        m.insert("bound_evaluations".into(), json!(self.bound_evaluations));
        m
    }
}

/// Outcome of a tree search.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchResult {
    /// Method that produced it (`enumerate`, `bnb`, `prune-a`, `prune-b`, `beam`).
    pub method: String,
    /// The leaf: one joint action index per step (`H` of them).
    pub actions: Vec<usize>,
    /// `J` of the leaf.
    pub objective: f64,
    /// `Optimal` (exact methods, or a search that discarded nothing),
    /// `Heuristic`, or `TimeLimit`.
    pub status: SolveStatus,
    /// Node counts.
    pub stats: SearchStats,
    /// Node counts of the beam that supplied branch-and-bound's first
    /// incumbent, if any.
    pub warm_stats: Option<SearchStats>,
    /// Pre-computation time (bounds; the pruned tree and its `R`).
    pub precompute_time: Duration,
    /// Solve time (the search proper).
    pub solve_time: Duration,
}

impl SearchResult {
    /// The `details` map of a [`crate::planner::PlanOutcome`]: method,
    /// node counts, times.
    pub fn details(&self) -> Map<String, Value> {
        let mut m = Map::new();
        m.insert("method".into(), json!(self.method));
        m.extend(self.stats.to_json());
        if let Some(w) = &self.warm_stats {
            m.insert("warm_start".into(), Value::Object(w.to_json()));
        }
        m.insert(
            "precompute_time_s".into(),
            json!(self.precompute_time.as_secs_f64()),
        );
        m.insert("solve_time_s".into(), json!(self.solve_time.as_secs_f64()));
        m
    }
}
