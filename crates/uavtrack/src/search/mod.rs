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
//!   local solver; the result is never worse than the best discrete plan.
//!
//! The [`crate::outcome::Planner`]s `tree`, `prune-a`, `prune-b`, `beam`
//! and `hybrid` are [`exact::TreePlanner`], [`prune::PrunePlanner`],
//! [`beam::BeamPlanner`] and [`hybrid::HybridPlanner`]. Every search takes a
//! [`crate::outcome::Deadline`], checked at every node expansion (pruning
//! and beam: at every parent whose children are generated); on expiry
//! branch-and-bound returns its incumbent, and pruning and beam complete
//! their remaining depths greedily (`K = 1`) — status `time_limit` in both
//! cases.
//!
//! Every search refuses, before allocating, a problem that exceeds its
//! budget (full enumeration: [`DEFAULT_NODE_BUDGET`] nodes by default) with
//! an input error that names the budget and the alternatives; the
//! statistics ([`SearchStats`]) and the pre-computation and solve times
//! are reported separately.
//!
//! **Feasibility** (spec §9). With no-fly discs or a minimum separation, a
//! node whose UAV positions violate one is removed with its subtree:
//! enumeration and branch-and-bound skip it, pruning and beam rank by the
//! path's violation first (so the feasible nodes kept are those of the
//! rules applied to the feasible children alone), and the MINLP export
//! keeps only feasible nodes. Without a feasible leaf, the exact search
//! returns [`ActionTree`]'s greedy least-violating leaf (status
//! `heuristic`) and pruning and beam their least-violating kept leaf; the
//! caller reports `feasible: false`. Without constraints no test is made.
//!
//! Ties between leaves of equal `J` — every node at depth `H − 1` has `B`
//! leaves of equal `J`, since the last action moves a UAV only after the
//! last measurement — are broken by the lexicographic joint action sequence
//! (spec §4), so every method returns the same plan for the same optimum;
//! the last step's action comes out as action 0.
//!
//! **Sensing limits** (spec §10). Every search plans with the exact `J` of
//! §10 (a covering UAV adds `Pd R⁻¹`, another nothing), coverage decided at
//! each node's own position and heading. Range limits and `Pd < 1` keep the
//! tree as above; with a sector footprint the last action turns the UAV
//! before the last measurement, so the tree drops its look-ahead and its
//! leaves are the nodes at depth `H` ([`tree`]). The bounds of [`bound`]
//! stay admissible (a footprint only removes information; with a sector
//! they range over the reachable states the wedge can see from), and
//! branch-and-bound then visits children by bound (siblings share their
//! position, so their partial costs tie) and resolves a subtree without
//! any reachable measurement by its first leaf. The MINLP
//! export decides coverage per node of the written tree; the certified
//! `global` solver refuses sensing limits, naming the key.

pub mod beam;
pub mod bound;
pub mod exact;
mod expand;
pub mod hybrid;
pub mod prune;
pub mod tree;

#[cfg(test)]
mod tests;

pub use tree::{ActionTree, DEFAULT_NODE_BUDGET, Sym4};

use crate::outcome::{PlanOutcome, SolveStatus, SolverStats, TreeStats};
use crate::plan::Plan;
use crate::problem::Problem;
use std::time::{Duration, Instant};

/// Default `K` (nodes kept per depth) of `prune-a`, `prune-b` and `beam`.
pub const DEFAULT_K: usize = 10;

/// Leaves of a search with their objectives: `(joint actions, J)`, best
/// first.
pub type Leaves = Vec<(Vec<usize>, f64)>;

/// Node counts of a tree search.
///
/// A node at depth `H − 1` stands for its `B` leaves, which share its
/// objective: they are counted as generated and evaluated when it is
/// (with a sector footprint, spec §10, the leaves at depth `H` are nodes
/// of their own).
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
    /// The typed statistics of the search (`k`, `weight`: of pruning and
    /// beam).
    pub fn tree_stats(&self, k: Option<usize>, weight: Option<f64>) -> TreeStats {
        TreeStats {
            method: self.method.clone(),
            counts: self.stats,
            warm_start: self.warm_stats,
            k,
            weight,
        }
    }
}

/// Builds the tree of `problem`, timing it.
pub(crate) fn tree_of(problem: &Problem) -> crate::error::Result<(ActionTree, Duration)> {
    let t0 = Instant::now();
    let tree = ActionTree::new(problem)?;
    Ok((tree, t0.elapsed()))
}

/// The outcome of a search (`setup` is added to the pre-computation time).
pub(crate) fn outcome(
    solver: &str,
    plan: Plan,
    r: SearchResult,
    setup: Duration,
    k: Option<usize>,
    weight: Option<f64>,
) -> PlanOutcome {
    PlanOutcome {
        solver: solver.into(),
        plan,
        objective: r.objective,
        status: r.status,
        precompute_time: r.precompute_time + setup,
        solve_time: r.solve_time,
        stats: SolverStats::Tree(r.tree_stats(k, weight)),
    }
}
