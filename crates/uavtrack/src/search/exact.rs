//! Exact solution of the discretised problem: full enumeration and
//! branch-and-bound.
//!
//! Both walk the action tree depth first with the covariances carried down
//! the recursion (memory `O(H B)`, no node is stored), and both return the
//! same leaf: the one with the smallest `J`, ties broken by the
//! lexicographic joint action sequence (spec §4).
//!
//! * [`ExactMethod::Enumerate`] visits every node in lexicographic order —
//!   the full tree of the seed's MINLP (§III.B). Every node's state and
//!   covariance is computed; siblings share their covariance (without a
//!   sector footprint, see [`super::tree`]), which is computed once.
//! * [`ExactMethod::BranchAndBound`] discards a node when an admissible
//!   lower bound of every leaf below it ([`super::bound`]) exceeds the best
//!   leaf found so far. Two tests, cheapest first: the node's exact cost so
//!   far plus a per-depth bound computed once from the root; then the
//!   node's own reachable-set bound from its actual covariances. Children
//!   are visited in the [`ChildOrder`] of the settings (by default by
//!   partial cost, or by bound in a tree without the look-ahead); an optional beam
//!   search supplies the first incumbent.
//!
//! # Limits
//!
//! One check (`Dfs::limit_reached`) runs after every node expansion of
//! both searches: it stops the search at the expansion limit
//! ([`ExactSettings::max_expansions`], status `iteration_limit`) or at the
//! deadline ([`ExactSettings::time_limit`], status `time_limit`), but only
//! once a leaf is known (the first dive reaches one after `H − 1`
//! expansions, `H` with a sector footprint), and returns the incumbent.
//! When both have tripped at the same check, `iteration_limit` wins: it is
//! the deterministic one — the
//! same search without a time limit stops at the same node with the same
//! plan.

use super::beam;
use super::bound::{PRUNE_MARGIN, RootBound};
use super::expand::{Children, Node};
use super::tree::{ActionTree, DEFAULT_NODE_BUDGET};
use super::{Leaves, SearchResult, SearchStats};
use crate::error::{Error, InputError, Result as LibResult};
use crate::limits::{MAX_NODE_BUDGET, check_size};
use crate::outcome::{Deadline, PlanOutcome, Planner, SolveStatus, check_time_limit};
use crate::plan::Plan;
use crate::problem::Problem;
use std::time::{Duration, Instant};

/// How the exact optimum is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ExactMethod {
    /// Every node of the full tree (refused above the node budget).
    Enumerate,
    /// Depth-first branch-and-bound with the reachable-set bound (the default).
    #[default]
    BranchAndBound,
    /// Best-first branch-and-bound: always expands the open node of smallest
    /// bound (same bound; the open nodes are stored, at most `node_budget`).
    BestFirst,
}

impl ExactMethod {
    /// Name used in settings and JSON (`enumerate`, `bnb`).
    pub fn name(self) -> &'static str {
        match self {
            ExactMethod::Enumerate => "enumerate",
            ExactMethod::BranchAndBound => "bnb",
            ExactMethod::BestFirst => "best-first",
        }
    }

    /// Parses a name of [`Self::name`].
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "enumerate" | "enumeration" | "full" => Some(ExactMethod::Enumerate),
            "bnb" | "branch-and-bound" => Some(ExactMethod::BranchAndBound),
            "best-first" => Some(ExactMethod::BestFirst),
            _ => None,
        }
    }
}

/// Order in which branch-and-bound visits the children of a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ChildOrder {
    /// Joint action order.
    Lexicographic,
    /// Increasing exact cost so far `g` (ties in joint action order).
    PartialCost,
    /// Increasing lower bound (ties in joint action order).
    Bound,
    /// [`ChildOrder::PartialCost`] in a tree with the look-ahead,
    /// [`ChildOrder::Bound`] in one without (a sector footprint, spec §10;
    /// the default). Without the look-ahead the children of a node share
    /// their position and their `g` differs only by which targets each
    /// child's heading covers at its own step: the partial cost ties
    /// among most siblings and the first dives, in joint action order,
    /// find poor incumbents (on `paper` H = 10 with a side-looking 60°
    /// sector: 6,967 expansions by partial cost, 241 by bound).
    #[default]
    Auto,
}

impl ChildOrder {
    /// The order used on `tree` ([`ChildOrder::Auto`] resolved).
    pub fn resolved(self, tree: &ActionTree) -> ChildOrder {
        match self {
            ChildOrder::Auto if tree.lookahead => ChildOrder::PartialCost,
            ChildOrder::Auto => ChildOrder::Bound,
            o => o,
        }
    }
}

/// Settings of the exact search.
#[derive(Debug, Clone, PartialEq)]
pub struct ExactSettings {
    /// Enumeration or branch-and-bound (default branch-and-bound).
    pub method: ExactMethod,
    /// Child order of branch-and-bound (default [`ChildOrder::Auto`]).
    pub order: ChildOrder,
    /// Width of the beam search that supplies the first incumbent of
    /// branch-and-bound; 0 disables it (the default: the ordered
    /// depth-first search finds a good incumbent on its first dive).
    pub warm_beam: usize,
    /// Largest full tree (`Σ_{k=1..H} B^k` nodes) that enumeration accepts
    /// (default [`DEFAULT_NODE_BUDGET`]).
    pub node_budget: u64,
    /// Stop after this long with the incumbent (status `TimeLimit`; only
    /// once a leaf is known; see the module docs); default none.
    pub time_limit: Option<Duration>,
    /// Stop after this many node expansions with the incumbent (status
    /// `IterationLimit`; only once a leaf is known; deterministic, unlike
    /// the time limit); default none.
    pub max_expansions: Option<u64>,
}

impl Default for ExactSettings {
    fn default() -> Self {
        Self {
            method: ExactMethod::BranchAndBound,
            order: ChildOrder::Auto,
            warm_beam: 0,
            node_budget: DEFAULT_NODE_BUDGET,
            time_limit: None,
            max_expansions: None,
        }
    }
}

impl ExactSettings {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), InputError> {
        check_size("node_budget", self.node_budget, MAX_NODE_BUDGET)?;
        check_time_limit("time_limit", self.time_limit)?;
        if self.max_expansions == Some(0) {
            return Err(InputError::new("max_expansions", "must be >= 1"));
        }
        Ok(())
    }
}

/// Refuses enumeration of a tree with more nodes than `budget`.
pub(crate) fn check_budget(tree: &ActionTree, budget: u64, what: &str) -> Result<(), InputError> {
    let total = tree.total_nodes();
    if total > budget {
        return Err(InputError::new(
            "node_budget",
            format!(
                "{what} has {} nodes ({} joint actions per node, H = {}), more than the node budget of {budget}; \
                 raise it with --node-budget, or use branch-and-bound (--solver tree, its default method) \
                 or pruning (--solver prune-a / prune-b / beam --k K)",
                fmt_count(total),
                tree.branching(),
                tree.horizon()
            ),
        ));
    }
    Ok(())
}

/// A node count for messages (`≥ 1.8e19` when saturated).
pub(crate) fn fmt_count(n: u64) -> String {
    if n == u64::MAX {
        format!(">= {:.3e}", n as f64)
    } else {
        n.to_string()
    }
}

/// Solves the discretised problem of `tree` exactly.
pub fn solve(tree: &ActionTree, settings: &ExactSettings) -> Result<SearchResult, Error> {
    Ok(solve_top(tree, settings, 1)?.0)
}

/// Solves the discretised problem exactly and also returns the `keep` best
/// leaves of distinct objective values (each the lexicographically first
/// of the leaves with that value, so its last action is 0), best first. Branch-and-bound then
/// prunes against the `keep`-th best leaf found so far; `keep = 1` is
/// [`solve`].
pub fn solve_top(
    tree: &ActionTree,
    settings: &ExactSettings,
    keep: usize,
) -> Result<(SearchResult, Leaves), Error> {
    solve_top_until(tree, settings, keep, Deadline::after(settings.time_limit))
}

/// [`solve_top`] with the deadline given (the earlier of it and the
/// settings' time limit counts).
pub fn solve_top_until(
    tree: &ActionTree,
    settings: &ExactSettings,
    keep: usize,
    deadline: Deadline,
) -> Result<(SearchResult, Leaves), Error> {
    settings.validate()?;
    if keep == 0 {
        return Err(InputError::new("keep", "must be >= 1").into());
    }
    let t0 = Instant::now();
    let deadline = deadline.min(Deadline::after(settings.time_limit));
    let enumerate = settings.method == ExactMethod::Enumerate;
    if enumerate {
        check_budget(tree, settings.node_budget, "the full tree")?;
    }
    let h = tree.horizon();
    let f = tree.final_depth();
    let b = tree.branching();
    super::expand::check_buffers(tree, f)?;
    let mut dfs = Dfs {
        tree,
        levels: (0..f).map(|_| Children::new(tree)).collect(),
        node: tree.root(),
        path: vec![0; h],
        keep,
        top: Vec::with_capacity(keep.min(1024) + 1),
        use_bound: !enumerate,
        order: if enumerate {
            ChildOrder::Lexicographic
        } else {
            settings.order.resolved(tree)
        },
        root: None,
        stats: SearchStats {
            leaves_total: tree.total_leaves(),
            ..SearchStats::default()
        },
        deadline,
        max_expansions: settings.max_expansions.unwrap_or(u64::MAX),
        stop: None,
        blind_cut: !enumerate
            && !tree.constrained
            && tree.uavs.iter().any(|u| u.sensor.is_limited()),
    };
    if dfs.use_bound {
        dfs.root = Some(RootBound::new(tree));
    }
    let mut warm_stats = None;
    if dfs.use_bound && settings.warm_beam > 0 && f >= 1 {
        let w = beam::search(tree, settings.warm_beam, deadline)?;
        // Only a feasible leaf is an incumbent.
        if tree.violation_of(&w.actions) == 0.0 {
            dfs.top.push((w.objective, w.actions));
        }
        warm_stats = Some(w.stats);
    }
    let precompute_time = t0.elapsed();
    let t1 = Instant::now();
    dfs.stats.nodes_expanded = 1;
    if f == 0 {
        // H = 1 with the look-ahead: the root's children are the leaves;
        // they all share J = g(root).
        dfs.stats.nodes_generated = b as u64;
        dfs.stats.leaves = b as u64;
        dfs.top = vec![(dfs.node.g, vec![0])];
    } else {
        let root = dfs.node.clone();
        if settings.method == ExactMethod::BestFirst {
            dfs.stats.nodes_expanded = 0;
            dfs.best_first(root, settings.node_budget)?;
        } else {
            tree.expand(&root, &mut dfs.levels[0]);
            dfs.stats.nodes_generated = b as u64;
            dfs.visit(0);
        }
    }
    let mut status = dfs.stop.unwrap_or(SolveStatus::Optimal);
    if f == 0 && dfs.node.viol > 0.0 {
        // The one position (step 1) is fixed by the initial state and
        // infeasible: every leaf is.
        status = SolveStatus::Heuristic;
    }
    if dfs.top.is_empty() {
        // No feasible leaf (or none found before a limit): the greedy
        // least-violating leaf, reported as a heuristic plan (its
        // `feasible: false` tells the rest).
        let (actions, j, _) = tree.least_violating();
        dfs.top.push((j, actions));
        if status == SolveStatus::Optimal {
            status = SolveStatus::Heuristic;
        }
    }
    let solve_time = t1.elapsed();
    let top: Leaves = dfs.top.into_iter().map(|(j, p)| (p, j)).collect();
    Ok((
        SearchResult {
            method: settings.method.name().into(),
            actions: top[0].0.clone(),
            objective: top[0].1,
            status,
            stats: dfs.stats,
            warm_stats,
            precompute_time,
            solve_time,
        },
        top,
    ))
}

struct Dfs<'a> {
    tree: &'a ActionTree,
    /// `levels[e]`: the children of the current node at depth `e`.
    levels: Vec<Children>,
    /// Scratch node.
    node: Node,
    path: Vec<usize>,
    /// Number of best leaves kept.
    keep: usize,
    /// The best leaves so far `(J, actions)`, sorted by `J` then actions.
    top: Vec<(f64, Vec<usize>)>,
    use_bound: bool,
    order: ChildOrder,
    root: Option<RootBound>,
    stats: SearchStats,
    deadline: Deadline,
    max_expansions: u64,
    /// Why the search stopped early (set once, by [`Dfs::limit_reached`]).
    stop: Option<SolveStatus>,
    /// Whether a subtree without any measurement is resolved without
    /// expanding it (a limited sensor, spec §10, and no constraints: all its
    /// leaves then share one `J`).
    blind_cut: bool,
}

impl Dfs<'_> {
    /// The one limit check, after every node expansion (see the module
    /// docs): whether to stop now. Only once a leaf is known; the
    /// expansion limit is tested first and wins when both have tripped.
    #[inline]
    fn limit_reached(&mut self) -> bool {
        if self.stop.is_some() {
            return true;
        }
        if self.top.is_empty() {
            return false;
        }
        self.stop = self.tripped();
        self.stop.is_some()
    }

    /// Which limit has tripped, if any (the expansion limit first).
    #[inline]
    fn tripped(&self) -> Option<SolveStatus> {
        if self.stats.nodes_expanded >= self.max_expansions {
            Some(SolveStatus::IterationLimit)
        } else if self.deadline.expired() {
            Some(SolveStatus::TimeLimit)
        } else {
            None
        }
    }

    /// Pruning threshold: the `keep`-th best objective so far plus the
    /// rounding margin (∞ while fewer leaves are known).
    #[inline]
    fn threshold(&self) -> f64 {
        if self.top.len() < self.keep {
            return f64::INFINITY;
        }
        let c = self.top[self.keep - 1].0;
        c + PRUNE_MARGIN * c.abs()
    }

    /// Counts a node at the final depth: with the look-ahead it stands for
    /// its `B` leaves (counted as expanded, generated and evaluated), with a
    /// sector footprint it is one leaf.
    #[inline]
    fn count_final(&mut self) {
        if self.tree.lookahead {
            let bn = self.tree.branching() as u64;
            self.stats.nodes_expanded += 1;
            self.stats.nodes_generated += bn;
            self.stats.leaves += bn;
        } else {
            self.stats.leaves += 1;
        }
    }

    /// Offers the leaf `path[..d]`, padded with action 0 to `H`, with
    /// objective `g`.
    fn offer(&mut self, g: f64, d: usize) {
        let better = |j: f64, q: &[usize]| g < j || (g == j && self.path[..d] < q[..d]);
        // Leaves of equal objective count once (different action sequences
        // can fly the same trajectory where the speed clamp binds): the
        // lexicographically first is kept.
        if let Some(t) = self.top.iter().position(|(j, _)| *j == g) {
            if self.path[..d] < self.top[t].1[..d] {
                self.top[t].1[..d].copy_from_slice(&self.path[..d]);
                self.top[t].1[d..].fill(0);
            }
            return;
        }
        if self.top.len() == self.keep {
            let w = &self.top[self.keep - 1];
            if !better(w.0, &w.1) {
                return;
            }
        }
        let pos = self
            .top
            .iter()
            .position(|(j, q)| better(*j, q))
            .unwrap_or(self.top.len());
        let mut p = self.path[..d].to_vec();
        p.resize(self.tree.horizon(), 0);
        self.top.insert(pos, (g, p));
        self.top.truncate(self.keep);
    }

    /// Best-first search from `root` (depth 0, `H ≥ 2`): pops the open node
    /// of smallest bound (ties lexicographic) until that bound exceeds the
    /// threshold. At most `budget` open nodes are stored.
    fn best_first(&mut self, root: Node, budget: u64) -> Result<(), Error> {
        use std::cmp::Reverse;
        use std::collections::BinaryHeap;
        #[derive(PartialEq)]
        struct Key(f64, Vec<usize>, usize);
        impl Eq for Key {}
        impl PartialOrd for Key {
            fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
                Some(self.cmp(o))
            }
        }
        impl Ord for Key {
            fn cmp(&self, o: &Self) -> std::cmp::Ordering {
                self.0.total_cmp(&o.0).then_with(|| self.1.cmp(&o.1))
            }
        }
        let tree = self.tree;
        let (h, f, bn) = (tree.horizon(), tree.final_depth(), tree.branching());
        // The open nodes are held in memory: at most `node_budget` of them,
        // and never more than `MAX_NODE_MEMORY` bytes (checked before each
        // node is stored).
        let node_bytes = tree.node_bytes();
        let by_memory = super::tree::MAX_NODE_MEMORY / node_bytes.max(1);
        let budget = budget.min(by_memory);
        let mut arena: Vec<Option<Node>> = vec![Some(root)];
        let mut free: Vec<usize> = Vec::new();
        let mut open = BinaryHeap::new();
        open.push(Reverse(Key(f64::NEG_INFINITY, Vec::new(), 0)));
        let mut stored = 1u64;
        // The open nodes may take at most MAX_BUFFER_BYTES.
        let node_bytes = (std::mem::size_of::<Node>()
            + tree.n_uav() * (std::mem::size_of::<crate::model::UavState>() + 16)
            + tree.n_target() * std::mem::size_of::<super::Sym4>()
            + h * 8
            + 64) as u64;
        let budget = budget.min(super::expand::MAX_BUFFER_BYTES / node_bytes);
        let root_bound = self.root.take().expect("bounds are set up");
        while let Some(Reverse(Key(lb, prefix, id))) = open.pop() {
            if self.top.is_empty()
                && self.stats.nodes_expanded > 0
                && let Some(reason) = self.tripped()
            {
                // A limit before any leaf (best-first may expand many nodes
                // before its first leaf): dive greedily from the open node
                // of smallest bound for an incumbent, then stop.
                let node = arena[id].take().expect("open node");
                self.path[..prefix.len()].copy_from_slice(&prefix);
                self.greedy_dive(node);
                self.stats.nodes_pruned_by_bound += open.len() as u64;
                self.stop = Some(reason);
                break;
            }
            if lb > self.threshold() {
                self.stats.nodes_pruned_by_bound += 1 + open.len() as u64;
                break;
            }
            let node = arena[id].take().expect("open node");
            free.push(id);
            stored -= 1;
            let d = node.depth;
            tree.expand(&node, &mut self.levels[0]);
            self.stats.nodes_expanded += 1;
            self.stats.nodes_generated += bn as u64;
            self.path[..d].copy_from_slice(&prefix);
            for b in 0..bn {
                if tree.constrained && self.levels[0].viol[b] > 0.0 {
                    // Infeasible: removed with its subtree.
                    self.stats.nodes_discarded += 1;
                    continue;
                }
                let g = self.levels[0].g[b];
                self.path[d] = b;
                if d + 1 == f {
                    self.count_final();
                    self.offer(g, d + 1);
                    continue;
                }
                let thr = self.threshold();
                if g + root_bound.rest[d + 1] > thr {
                    self.stats.nodes_pruned_by_bound += 1;
                    continue;
                }
                let clb = tree.child_bound(&mut self.levels[0], b, &root_bound, thr);
                self.stats.bound_evaluations += 1;
                if clb > thr {
                    self.stats.nodes_pruned_by_bound += 1;
                    continue;
                }
                if stored >= budget {
                    self.root = Some(root_bound);
                    return Err(InputError::new(
                        "node_budget",
                        format!(
                            "best-first search needs more than {budget} open nodes of {node_bytes} bytes ({}; memory limit {} GiB); raise --node-budget or use depth-first branch-and-bound (the default)",
                            super::tree::fmt_bytes(budget.saturating_mul(node_bytes)),
                            super::tree::MAX_NODE_MEMORY >> 30
                        ),
                    )
                    .into());
                }
                let mut child = node.clone();
                self.levels[0].node(tree, b, &mut child);
                let slot = match free.pop() {
                    Some(s) => {
                        arena[s] = Some(child);
                        s
                    }
                    None => {
                        arena.push(Some(child));
                        arena.len() - 1
                    }
                };
                stored += 1;
                open.push(Reverse(Key(clb, self.path[..=d].to_vec(), slot)));
            }
            if self.limit_reached() {
                break;
            }
        }
        self.root = Some(root_bound);
        Ok(())
    }

    /// From `node` (depth `d <` the final depth, its actions in
    /// `path[..d]`), follows the child of smallest `g` (ties: the lowest
    /// joint action) down to the final depth and offers that leaf.
    fn greedy_dive(&mut self, mut node: Node) {
        let tree = self.tree;
        let (f, bn) = (tree.final_depth(), tree.branching());
        loop {
            let d = node.depth;
            tree.expand(&node, &mut self.levels[0]);
            self.stats.nodes_expanded += 1;
            self.stats.nodes_generated += bn as u64;
            let (g, v) = (&self.levels[0].g, &self.levels[0].viol);
            // Feasible children first (all violations are 0 without
            // constraints).
            let b = (0..bn).fold(0, |m, b| {
                if v[b] < v[m] || (v[b] == v[m] && g[b] < g[m]) {
                    b
                } else {
                    m
                }
            });
            if v[b] > 0.0 {
                // No feasible child: no incumbent from this dive.
                return;
            }
            self.path[d] = b;
            if d + 1 == f {
                let gb = g[b];
                self.count_final();
                self.offer(gb, d + 1);
                return;
            }
            self.levels[0].node(tree, b, &mut node);
        }
    }

    /// Visits the children held in `levels[e]` (children at depth `e + 1`).
    fn visit(&mut self, e: usize) {
        let tree = self.tree;
        let (f, bn) = (tree.final_depth(), tree.branching());
        let d = e + 1;
        let order = self.order.resolved(tree);
        {
            let ch = &mut self.levels[e];
            match order {
                ChildOrder::Lexicographic => {
                    for (t, o) in ch.order.iter_mut().enumerate() {
                        *o = t as u32;
                    }
                }
                ChildOrder::PartialCost => {
                    for (t, o) in ch.order.iter_mut().enumerate() {
                        *o = t as u32;
                    }
                    let g = &ch.g;
                    ch.order
                        .sort_by(|&x, &y| g[x as usize].total_cmp(&g[y as usize]));
                }
                ChildOrder::Bound | ChildOrder::Auto => {
                    for (t, o) in ch.order.iter_mut().enumerate() {
                        *o = t as u32;
                    }
                    if d < f {
                        let root = self.root.as_ref().expect("bounds are set up");
                        for b in 0..bn {
                            tree.child_bound(ch, b, root, f64::INFINITY);
                        }
                        self.stats.bound_evaluations += bn as u64;
                        let lb = &ch.lb;
                        ch.order
                            .sort_by(|&x, &y| lb[x as usize].total_cmp(&lb[y as usize]));
                    } else {
                        let g = &ch.g;
                        ch.order
                            .sort_by(|&x, &y| g[x as usize].total_cmp(&g[y as usize]));
                    }
                }
            }
        }
        for t in 0..bn {
            let b = self.levels[e].order[t] as usize;
            if tree.constrained && self.levels[e].viol[b] > 0.0 {
                // Infeasible: removed with its subtree.
                self.stats.nodes_discarded += 1;
                continue;
            }
            let g = self.levels[e].g[b];
            if d == f {
                // A final node: J of its B leaves is g with the look-ahead
                // (its first leaf, last action 0, is the lexicographic
                // candidate); a leaf itself with a sector footprint.
                self.count_final();
                self.path[e] = b;
                self.offer(g, d);
                continue;
            }
            if self.use_bound {
                let thr = self.threshold();
                let root = self.root.as_ref().expect("bounds are set up");
                if g + root.rest[d] > thr {
                    if order == ChildOrder::PartialCost {
                        // Sorted by g: every later child fails this test too.
                        self.stats.nodes_pruned_by_bound += (bn - t) as u64;
                        break;
                    }
                    self.stats.nodes_pruned_by_bound += 1;
                    continue;
                }
                let was = self.levels[e].lb[b].is_nan();
                let lb = tree.child_bound(&mut self.levels[e], b, root, thr);
                if was {
                    self.stats.bound_evaluations += 1;
                }
                if lb > thr {
                    if order == ChildOrder::Bound {
                        // Sorted by bound: every later child is pruned too.
                        self.stats.nodes_pruned_by_bound += (bn - t) as u64;
                        break;
                    }
                    self.stats.nodes_pruned_by_bound += 1;
                    continue;
                }
                if self.blind_cut && tree.blind_below(&self.levels[e], b) {
                    // No measurement below: every leaf has the same J, and
                    // the lexicographically first (actions 0 below) stands
                    // for them.
                    let ch = &self.levels[e];
                    let nt = tree.n_target();
                    let j = tree.blind_objective(d, g, &ch.posts[b * nt..(b + 1) * nt]);
                    self.stats.leaves += 1;
                    self.path[e] = b;
                    self.offer(j, d);
                    continue;
                }
            }
            self.path[e] = b;
            self.levels[e].node(tree, b, &mut self.node);
            let (lo, hi) = self.levels.split_at_mut(d);
            let _ = lo;
            tree.expand(&self.node, &mut hi[0]);
            self.stats.nodes_expanded += 1;
            self.stats.nodes_generated += bn as u64;
            if self.limit_reached() {
                return;
            }
            self.visit(d);
            if self.stop.is_some() {
                return;
            }
        }
    }
}

/// `tree`: the exact optimum of the discretised problem (branch-and-bound
/// by default, or full enumeration). The action tree and its bounds depend
/// on the initial state, so they are rebuilt at every call.
#[derive(Debug, Clone, Default)]
pub struct TreePlanner {
    settings: ExactSettings,
}

impl TreePlanner {
    /// A planner with `settings`.
    pub fn new(settings: ExactSettings) -> Self {
        Self { settings }
    }

    /// The settings.
    pub fn settings(&self) -> &ExactSettings {
        &self.settings
    }
}

impl Planner for TreePlanner {
    fn name(&self) -> String {
        "tree".into()
    }

    fn plan(&mut self, problem: &Problem, _warm: Option<&Plan>) -> LibResult<PlanOutcome> {
        self.settings.validate()?;
        let deadline = Deadline::after(self.settings.time_limit);
        let (tree, setup) = super::tree_of(problem)?;
        let (r, _) = solve_top_until(&tree, &self.settings, 1, deadline)?;
        let plan = tree.plan_of(&r.actions);
        Ok(super::outcome("tree", plan, r, setup, None, None))
    }

    fn fresh(&self) -> Box<dyn Planner> {
        Box::new(self.clone())
    }
}
