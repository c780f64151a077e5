//! Beam search: at each depth keep the `K` nodes whose *true* cost so far
//! plus admissible lower bound of the rest ([`super::bound`]) is smallest.
//!
//! Unlike the seed's pruning rules, which rank nodes by the trace of the
//! measurement covariance alone, the beam ranks by a lower bound of the
//! objective of the best leaf below each node: the exact cost
//! `g = Σ_{k=1..d+1} c(P_k)` of the node's covariances plus the reachable-
//! set bound of the steps still to come. With `K` at least the width of
//! the tree it is exact. Ties are broken by the lexicographic joint action
//! sequence, so results are deterministic.
//!
//! Memory is `O(K)` nodes: the `K` best children of a depth are selected
//! with a bounded heap while the parents are expanded one at a time, then
//! the parents of the selected children are expanded again to materialise
//! them.
//!
//! The deadline is checked before every parent's expansion; once it has
//! passed, the depth is closed with the children scored so far and the
//! remaining depths keep one node each (a greedy completion, `B` children
//! per depth), so a leaf is always returned (status `time_limit`).

use super::bound::RootBound;
use super::expand::{Children, Node};
use super::tree::{ActionTree, DEFAULT_NODE_BUDGET};
use super::{DEFAULT_K, Leaves, SearchResult, SearchStats};
use crate::error::{Error, InputError, Result as LibResult};
use crate::limits::{MAX_K, MAX_NODE_BUDGET, check_size};
use crate::outcome::{Deadline, PlanOutcome, Planner, SolveStatus, check_time_limit};
use crate::plan::Plan;
use crate::problem::Problem;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::time::{Duration, Instant};

/// Settings of the beam search.
#[derive(Debug, Clone, PartialEq)]
pub struct BeamSettings {
    /// Nodes kept per depth (1 to [`MAX_K`]; default [`DEFAULT_K`]).
    pub k: usize,
    /// Largest `K` accepted: the beam holds `2 K` nodes (default
    /// [`DEFAULT_NODE_BUDGET`]).
    pub node_budget: u64,
    /// Wall-clock limit of one search (see the module docs); default none.
    pub time_limit: Option<Duration>,
}

impl Default for BeamSettings {
    fn default() -> Self {
        Self {
            k: DEFAULT_K,
            node_budget: DEFAULT_NODE_BUDGET,
            time_limit: None,
        }
    }
}

impl BeamSettings {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), InputError> {
        check_size("k", self.k as u64, MAX_K as u64)?;
        check_size("node_budget", self.node_budget, MAX_NODE_BUDGET)?;
        check_time_limit("time_limit", self.time_limit)?;
        if self.k as u64 > self.node_budget {
            return Err(InputError::new(
                "k",
                format!(
                    "K = {} nodes per depth exceeds the node budget of {}; lower --k or raise --node-budget",
                    self.k, self.node_budget
                ),
            ));
        }
        Ok(())
    }
}

/// Beam search on `tree`.
pub fn solve(tree: &ActionTree, settings: &BeamSettings) -> Result<SearchResult, Error> {
    settings.validate()?;
    search(tree, settings.k, Deadline::after(settings.time_limit))
}

/// A candidate child: its score and its lexicographic key (rank of the
/// parent in the current level, which is in lexicographic order, and the
/// joint action).
#[derive(Debug, Clone, Copy)]
struct Cand {
    /// Violation of the path (0: feasible); ranked first, so infeasible
    /// nodes are kept only when fewer than `K` feasible ones exist, and
    /// their (infeasible) subtrees never displace a feasible node.
    viol: f64,
    score: f64,
    parent: u32,
    action: u32,
}

impl PartialEq for Cand {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Cand {}
impl PartialOrd for Cand {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Cand {
    fn cmp(&self, other: &Self) -> Ordering {
        self.viol
            .total_cmp(&other.viol)
            .then(self.score.total_cmp(&other.score))
            .then(self.parent.cmp(&other.parent))
            .then(self.action.cmp(&other.action))
    }
}

/// The final level of a beam: nodes at the final depth (`H − 1`, or `H`
/// with a sector footprint; their `g` is the objective of their leaves)
/// with their action sequences, in lexicographic order.
pub(crate) struct BeamLevel {
    pub nodes: Vec<Node>,
    pub paths: Vec<Vec<usize>>,
}

/// Beam search of width `k` (no settings check).
pub(crate) fn search(
    tree: &ActionTree,
    k: usize,
    deadline: Deadline,
) -> Result<SearchResult, Error> {
    Ok(solve_top_until(tree, k, 1, deadline)?.0)
}

/// Beam search of width `k`; also returns the `keep` best leaves of the
/// final level with distinct objective values (the lexicographically first
/// of each, padded with action 0 to `H`), best first.
pub fn solve_top(
    tree: &ActionTree,
    k: usize,
    keep: usize,
) -> Result<(SearchResult, Leaves), Error> {
    solve_top_until(tree, k, keep, Deadline::NONE)
}

/// [`solve_top`] that stops at `deadline` (see the module docs).
pub fn solve_top_until(
    tree: &ActionTree,
    k: usize,
    keep: usize,
    deadline: Deadline,
) -> Result<(SearchResult, Leaves), Error> {
    if k == 0 || keep == 0 {
        return Err(InputError::new("k", "must be >= 1").into());
    }
    super::expand::check_buffers(tree, 1)?;
    let node_bytes = (tree.n_uav() * 48 + tree.n_target() * 80 + 64 + tree.horizon() * 8) as u64;
    if (k as u64).saturating_mul(2 * node_bytes) > super::expand::MAX_BUFFER_BYTES {
        return Err(InputError::new(
            "k",
            format!("K = {k} nodes per depth need more than 1 GiB; lower --k"),
        )
        .into());
    }
    let t0 = Instant::now();
    let (level, stats, exact, timed_out) = run(tree, k, deadline);
    let mut order: Vec<usize> = (0..level.nodes.len()).collect();
    // Stable: equal objectives stay in lexicographic order.
    // Feasible leaves first (violations are all 0 without constraints).
    let key = |t: usize| (level.nodes[t].viol, level.nodes[t].g);
    order.sort_by(|&x, &y| {
        let (a, b) = (key(x), key(y));
        a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1))
    });
    // Distinct objective values (the first, lexicographically, of each).
    order.dedup_by(|x, y| key(*x) == key(*y));
    let top: Leaves = order
        .iter()
        .take(keep)
        .map(|&t| {
            let mut a = level.paths[t].clone();
            a.resize(tree.horizon(), 0);
            (a, level.nodes[t].g)
        })
        .collect();
    Ok((
        SearchResult {
            method: "beam".into(),
            actions: top[0].0.clone(),
            objective: top[0].1,
            status: if timed_out {
                SolveStatus::TimeLimit
            } else if exact {
                SolveStatus::Optimal
            } else {
                SolveStatus::Heuristic
            },
            stats,
            warm_stats: None,
            precompute_time: std::time::Duration::ZERO,
            solve_time: t0.elapsed(),
        },
        top,
    ))
}

/// Runs the beam; returns the final level, the statistics, whether no
/// node was ever discarded (then the result is exact) and whether the
/// deadline stopped it.
pub(crate) fn run(
    tree: &ActionTree,
    k: usize,
    deadline: Deadline,
) -> (BeamLevel, SearchStats, bool, bool) {
    let (f, bn) = (tree.final_depth(), tree.branching());
    let mut stats = SearchStats {
        leaves_total: tree.total_leaves(),
        ..SearchStats::default()
    };
    let mut nodes = vec![tree.root()];
    let mut paths: Vec<Vec<usize>> = vec![Vec::new()];
    let mut ch = Children::new(tree);
    // The beam ranks by the bound of the whole reachable disc (its plans
    // stay those it returned before the wedge cover of the bounds).
    ch.wedge = false;
    let mut exact = true;
    let mut heap: BinaryHeap<Cand> = BinaryHeap::with_capacity(k.min(4096) + 1);
    let mut scratch = tree.root();
    let root = RootBound::with_wedge(tree, false);
    let mut k = k;
    let mut timed_out = false;
    for _depth in 1..=f {
        // Score every child of every kept node; keep the k best.
        heap.clear();
        for (p, node) in nodes.iter().enumerate() {
            if p > 0 && !timed_out && deadline.expired() {
                timed_out = true;
            }
            if timed_out && p > 0 {
                // Out of time: close the depth with the children scored so
                // far (the unexpanded parents are discarded).
                let rest = (nodes.len() - p) as u64;
                stats.nodes_discarded += rest;
                exact = false;
                break;
            }
            tree.expand(node, &mut ch);
            stats.nodes_expanded += 1;
            stats.nodes_generated += bn as u64;
            for b in 0..bn {
                let score = tree.child_bound(&mut ch, b, &root, f64::INFINITY);
                stats.bound_evaluations += 1;
                let c = Cand {
                    viol: ch.viol[b],
                    score,
                    parent: p as u32,
                    action: b as u32,
                };
                if heap.len() < k {
                    heap.push(c);
                } else if c < *heap.peek().expect("heap is full") {
                    heap.pop();
                    heap.push(c);
                    stats.nodes_discarded += 1;
                    exact = false;
                } else {
                    stats.nodes_discarded += 1;
                    exact = false;
                }
            }
        }
        if timed_out && k > 1 {
            // Greedy completion: keep the best child only from here on.
            while heap.len() > 1 {
                heap.pop();
                stats.nodes_discarded += 1;
            }
            k = 1;
        }
        // Materialise the survivors in lexicographic order.
        let mut keep: Vec<Cand> = heap.drain().collect();
        keep.sort_by(|x, y| x.parent.cmp(&y.parent).then(x.action.cmp(&y.action)));
        let mut new_nodes = Vec::with_capacity(keep.len());
        let mut new_paths = Vec::with_capacity(keep.len());
        let mut current = u32::MAX;
        for c in &keep {
            if c.parent != current {
                tree.expand(&nodes[c.parent as usize], &mut ch);
                current = c.parent;
            }
            ch.node(tree, c.action as usize, &mut scratch);
            new_nodes.push(scratch.clone());
            let mut path = paths[c.parent as usize].clone();
            path.push(c.action as usize);
            new_paths.push(path);
        }
        nodes = new_nodes;
        paths = new_paths;
    }
    if tree.lookahead {
        // Every kept node at depth H − 1 stands for its B leaves.
        stats.nodes_expanded += nodes.len() as u64;
        stats.nodes_generated += (nodes.len() * bn) as u64;
        stats.leaves = (nodes.len() * bn) as u64;
    } else {
        stats.leaves = nodes.len() as u64;
    }
    (BeamLevel { nodes, paths }, stats, exact, timed_out)
}

/// `beam`: `K` nodes per depth ranked by true cost plus lower bound.
#[derive(Debug, Clone, Default)]
pub struct BeamPlanner {
    settings: BeamSettings,
}

impl BeamPlanner {
    /// A planner with `settings`.
    pub fn new(settings: BeamSettings) -> Self {
        Self { settings }
    }

    /// The settings.
    pub fn settings(&self) -> &BeamSettings {
        &self.settings
    }
}

impl Planner for BeamPlanner {
    fn name(&self) -> String {
        "beam".into()
    }

    fn plan(&mut self, problem: &Problem, _warm: Option<&Plan>) -> LibResult<PlanOutcome> {
        self.settings.validate()?;
        let deadline = Deadline::after(self.settings.time_limit);
        let (tree, setup) = super::tree_of(problem)?;
        let r = search(&tree, self.settings.k, deadline)?;
        let plan = tree.plan_of(&r.actions);
        Ok(super::outcome(
            "beam",
            plan,
            r,
            setup,
            Some(self.settings.k),
            None,
        ))
    }

    fn fresh(&self) -> Box<dyn Planner> {
        Box::new(self.clone())
    }
}
