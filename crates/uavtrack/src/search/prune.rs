//! PrunMethod-A and PrunMethod-B: the seed's Algorithms 1 and 2 (§III.C,
//! spec §4).
//!
//! Depth by depth, the children of the nodes kept at the depth above are
//! generated (at depth 1, the `B` children of the root) and scored; the `K`
//! with the smallest score are kept, ties broken by the lexicographic joint
//! action sequence of the node:
//!
//! * **A**: `score = Σ_{j,i} tr(R_{ij})` of the node (its UAVs' positions,
//!   the targets' nominal positions at its depth);
//! * **B**: `score = w Σ tr(R) + (1 − w) branch_cost(parent)`, where
//!   `branch_cost(node) = branch_cost(parent) + Σ tr(R)` sums the traces
//!   from the root (`branch_cost(root) = 0`).
//!
//! Then the branches that end before depth `H` (kept nodes none of whose
//! children were kept) are discarded, the objective of every surviving leaf
//! is evaluated along its path, and the best leaf is returned (ties
//! lexicographic).
//!
//! The deadline is checked before every parent's children are generated;
//! once it has passed, the depth is closed with the children generated so
//! far and the remaining depths keep one node each (a greedy completion),
//! so a leaf is always evaluated and returned (status `time_limit`). The pre-computation time covers building the pruned
//! tree and its measurement covariances; the solve time, the covariance
//! recursion over the surviving paths and the choice of the best leaf.
//!
//! Because the position at depth `k` depends on the actions up to depth
//! `k − 2` (see [`super::tree`]), siblings share their `R`: at depth 1 all
//! children of the root tie, and the `K` kept are the first `K` joint
//! actions.

use super::exact::fmt_count;
use super::tree::{ActionTree, DEFAULT_NODE_BUDGET, Sym4};
use super::{DEFAULT_K, SearchResult, SearchStats};
use crate::error::{Error, InputError, Result as LibResult};
use crate::limits::{MAX_K, MAX_NODE_BUDGET, check_size};
use crate::model::UavState;
use crate::outcome::{Deadline, PlanOutcome, Planner, SolveStatus, check_time_limit};
use crate::plan::Plan;
use crate::problem::Problem;
use nalgebra::Vector2;
use std::time::{Duration, Instant};

/// Scoring rule of the pruning.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PruneRule {
    /// PrunMethod-A: `Σ tr(R)` of the node.
    A,
    /// PrunMethod-B: `w Σ tr(R) + (1 − w) branch_cost(parent)`.
    B {
        /// Weight `w ∈ [0, 1]` (spec default 0.5).
        weight: f64,
    },
}

impl PruneRule {
    /// Default weight `w` of PrunMethod-B (the spec's).
    pub const DEFAULT_WEIGHT: f64 = 0.5;

    /// Name used in JSON (`prune-a`, `prune-b`).
    pub fn name(self) -> &'static str {
        match self {
            PruneRule::A => "prune-a",
            PruneRule::B { .. } => "prune-b",
        }
    }
}

/// Settings of the pruning methods.
#[derive(Debug, Clone, PartialEq)]
pub struct PruneSettings {
    /// Scoring rule (default A).
    pub rule: PruneRule,
    /// Nodes kept per depth `K` (1 to [`MAX_K`]; default [`DEFAULT_K`]).
    pub k: usize,
    /// Largest number of children generated over all depths
    /// (`Σ_k min(K, B^{k−1}) B`) accepted (default [`DEFAULT_NODE_BUDGET`]).
    pub node_budget: u64,
    /// Wall-clock limit of one search (see the module docs); default none.
    pub time_limit: Option<Duration>,
}

impl Default for PruneSettings {
    fn default() -> Self {
        Self {
            rule: PruneRule::A,
            k: DEFAULT_K,
            node_budget: DEFAULT_NODE_BUDGET,
            time_limit: None,
        }
    }
}

impl PruneSettings {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), InputError> {
        check_size("k", self.k as u64, MAX_K as u64)?;
        check_size("node_budget", self.node_budget, MAX_NODE_BUDGET)?;
        check_time_limit("time_limit", self.time_limit)?;
        if let PruneRule::B { weight } = self.rule
            && !(weight.is_finite() && (0.0..=1.0).contains(&weight))
        {
            return Err(InputError::new(
                "weight",
                format!("must be in [0, 1], got {weight}"),
            ));
        }
        Ok(())
    }
}

/// One node of an explicit (pruned or full) tree.
#[derive(Debug, Clone)]
pub(crate) struct PNode {
    /// Index of the parent in the level above (0 for the root's children).
    pub parent: u32,
    /// Joint action leading to this node.
    pub action: u32,
    /// UAV states at this node (their positions are where `R` is taken).
    pub states: Vec<UavState>,
    /// Branch cost `Σ tr(R)` from the root.
    pub branch_cost: f64,
    /// Effective measurement covariance per target (`(Σ_j R_j⁻¹)⁻¹`).
    pub r_eff: Vec<Option<[f64; 3]>>,
    /// Whether the node lies on a root-to-leaf path of length `H`.
    pub survives: bool,
    /// Violation (spec §9) of its positions at steps `1..=depth`; 0 when
    /// feasible (always without constraints).
    pub viol: f64,
}

/// An explicit tree: `levels[k − 1]` holds the kept nodes at depth `k`, in
/// lexicographic order.
#[derive(Debug, Clone)]
pub(crate) struct ExplicitTree {
    pub levels: Vec<Vec<PNode>>,
    /// Children generated over all depths.
    pub generated: u64,
    /// Children discarded by rank.
    pub discarded: u64,
    /// Whether the deadline cut the build short.
    pub timed_out: bool,
}

impl ExplicitTree {
    /// Number of surviving nodes (root excluded).
    pub fn surviving(&self) -> usize {
        self.levels
            .iter()
            .map(|l| l.iter().filter(|n| n.survives).count())
            .sum()
    }

    /// Joint action sequence of node `idx` at depth `k`.
    pub fn path(&self, k: usize, idx: usize) -> Vec<usize> {
        let mut out = vec![0; k];
        let mut i = idx;
        for d in (1..=k).rev() {
            let n = &self.levels[d - 1][i];
            out[d - 1] = n.action as usize;
            i = n.parent as usize;
        }
        out
    }
}

/// Children generated by a pruning of width `k`: `Σ_{k=1..H} min(K, B^{k−1}) B`.
pub(crate) fn generated_count(tree: &ActionTree, k: usize) -> u64 {
    let b = tree.branching() as u64;
    (1..=tree.horizon()).fold(0u64, |s, d| {
        s.saturating_add(tree.nodes_at_depth(d - 1).min(k as u64).saturating_mul(b))
    })
}

/// Builds the pruned tree (`rule = None`: keep everything, the full tree).
/// Marks the surviving nodes.
pub(crate) fn build(tree: &ActionTree, rule: Option<PruneRule>, k: usize) -> ExplicitTree {
    build_until(tree, rule, k, Deadline::NONE)
}

/// [`build`] that stops at `deadline` (see the module docs).
pub(crate) fn build_until(
    tree: &ActionTree,
    rule: Option<PruneRule>,
    k: usize,
    deadline: Deadline,
) -> ExplicitTree {
    let mut k = k;
    let mut timed_out = false;
    let (h, bn, n, nt) = (
        tree.horizon(),
        tree.branching(),
        tree.n_uav(),
        tree.n_target(),
    );
    let root_states: Vec<UavState> = tree.uavs.iter().map(|u| u.init).collect();
    let mut levels: Vec<Vec<PNode>> = Vec::with_capacity(h);
    let mut generated = 0u64;
    let mut discarded = 0u64;
    // Candidates of one depth: (score, parent, action); `pviol` holds the
    // violation per parent index of the depth.
    let mut cands: Vec<(f64, u32, u32)> = Vec::new();
    let mut pviol: Vec<f64> = Vec::new();
    let mut next: Vec<Vec<Vector2<f64>>> = Vec::new();
    let mut tr: Vec<f64> = Vec::new();
    for depth in 1..=h {
        let parents: Vec<(&[UavState], f64, f64)> = if depth == 1 {
            vec![(&root_states[..], 0.0, 0.0)]
        } else {
            levels[depth - 2]
                .iter()
                .map(|p| (&p.states[..], p.branch_cost, p.viol))
                .collect()
        };
        // Per parent: the children's positions (shared) and Σ tr(R) there.
        next.clear();
        tr.clear();
        cands.clear();
        pviol.clear();
        for (p, (states, bc, pv)) in parents.iter().enumerate() {
            if p > 0 && (timed_out || deadline.expired()) {
                // Out of time: close the depth with the children so far.
                timed_out = true;
                break;
            }
            let pos: Vec<Vector2<f64>> = states.iter().map(|s| tree.next_position(s)).collect();
            let t = tree.trace_r(|j| (pos[j], states[j].heading), depth);
            let score = match rule {
                None | Some(PruneRule::A) => t,
                Some(PruneRule::B { weight }) => weight * t + (1.0 - weight) * bc,
            };
            // The children's positions at this depth decide their
            // feasibility; infeasible children rank after every feasible
            // one, so the rule ranks the feasible children only and keeps
            // infeasible ones only when fewer than K feasible exist.
            let from: Vec<Vector2<f64>> = states.iter().map(|s| Vector2::new(s.x, s.y)).collect();
            pviol.push(pv.max(tree.step_violation(&from, &pos)));
            for b in 0..bn {
                cands.push((score, p as u32, b as u32));
            }
            next.push(pos);
            tr.push(t);
        }
        generated += cands.len() as u64;
        if timed_out {
            k = 1;
        }
        // Keep the k smallest by (score, lexicographic position); the
        // candidates are generated in lexicographic order.
        let keep = k.min(cands.len());
        if keep < cands.len() {
            let pv = &pviol;
            cands.select_nth_unstable_by(keep - 1, |x, y| {
                pv[x.1 as usize]
                    .total_cmp(&pv[y.1 as usize])
                    .then(x.0.total_cmp(&y.0))
                    .then(x.1.cmp(&y.1))
                    .then(x.2.cmp(&y.2))
            });
            discarded += (cands.len() - keep) as u64;
            cands.truncate(keep);
            cands.sort_unstable_by(|x, y| x.1.cmp(&y.1).then(x.2.cmp(&y.2)));
        }
        let mut level = Vec::with_capacity(cands.len());
        for &(_, p, b) in &cands {
            let (pstates, pbc, _) = parents[p as usize];
            let pos = &next[p as usize];
            let states: Vec<UavState> = (0..n)
                .map(|j| tree.step(&pstates[j], pos[j], j, tree.uav_action(b as usize, j)))
                .collect();
            let r_eff = (0..nt)
                .map(|i| {
                    tree.effective_r(|j| tree.sensor_term(j, pos[j], states[j].heading, i, depth))
                })
                .collect();
            level.push(PNode {
                parent: p,
                action: b,
                states,
                branch_cost: pbc + tr[p as usize],
                r_eff,
                survives: depth == h,
                viol: pviol[p as usize],
            });
        }
        levels.push(level);
    }
    // Discard the branches that end before depth H.
    for depth in (2..=h).rev() {
        let (above, below) = levels.split_at_mut(depth - 1);
        let parents = &mut above[depth - 2];
        for c in below[0].iter().filter(|c| c.survives) {
            parents[c.parent as usize].survives = true;
        }
    }
    ExplicitTree {
        levels,
        generated,
        discarded,
        timed_out,
    }
}

/// Keeps only the feasible part of `et` (spec §9): a node survives when it
/// lies on a root-to-leaf path of length `H` whose leaf is feasible (then
/// every node on it is). Returns whether any leaf survives.
pub(crate) fn keep_feasible(et: &mut ExplicitTree) -> bool {
    let h = et.levels.len();
    for (d, level) in et.levels.iter_mut().enumerate() {
        for n in level.iter_mut() {
            n.survives = d + 1 == h && n.viol == 0.0;
        }
    }
    for depth in (2..=h).rev() {
        let (above, below) = et.levels.split_at_mut(depth - 1);
        let parents = &mut above[depth - 2];
        for c in below[0].iter().filter(|c| c.survives) {
            parents[c.parent as usize].survives = true;
        }
    }
    et.levels
        .last()
        .is_some_and(|l| l.iter().any(|n| n.survives))
}

/// Evaluates `J` of every surviving leaf (covariance recursion along the
/// surviving paths); returns the index of the best leaf at depth `H` (ties:
/// the lexicographically first) and its `J`.
pub(crate) fn evaluate(tree: &ActionTree, et: &ExplicitTree) -> (usize, f64) {
    let nt = tree.n_target();
    let mut prev_post: Vec<Sym4> = tree.targets.iter().map(|t| t.p0).collect();
    let mut prev_cum = vec![0.0];
    for level in &et.levels {
        let mut post = vec![Sym4::default(); level.len() * nt];
        let mut cum = vec![f64::NAN; level.len()];
        for (idx, node) in level.iter().enumerate() {
            if !node.survives {
                continue;
            }
            let p = node.parent as usize;
            let mut c = prev_cum[p];
            for (i, t) in tree.targets.iter().enumerate() {
                let q = prev_post[p * nt + i]
                    .predict(tree.dt, &t.q)
                    .update(node.r_eff[i]);
                c += q.cost(tree.kind);
                post[idx * nt + i] = q;
            }
            cum[idx] = c;
        }
        prev_post = post;
        prev_cum = cum;
    }
    // Feasible leaves first (violations are all 0 without constraints).
    let last = et.levels.last().map(|l| &l[..]).unwrap_or(&[]);
    let viol = |idx: usize| last.get(idx).map_or(0.0, |n| n.viol);
    let mut best = 0;
    for (idx, &c) in prev_cum.iter().enumerate() {
        if c.is_nan() {
            continue;
        }
        let (v, vb) = (viol(idx), viol(best));
        if prev_cum[best].is_nan() || v < vb || (v == vb && c < prev_cum[best]) {
            best = idx;
        }
    }
    (best, prev_cum[best])
}

/// Runs PrunMethod-A or -B on `tree`.
pub fn solve(tree: &ActionTree, settings: &PruneSettings) -> Result<SearchResult, Error> {
    solve_until(tree, settings, Deadline::after(settings.time_limit))
}

/// [`solve`] that stops at `deadline` (the earlier of it and the settings'
/// time limit; see the module docs).
pub fn solve_until(
    tree: &ActionTree,
    settings: &PruneSettings,
    deadline: Deadline,
) -> Result<SearchResult, Error> {
    settings.validate()?;
    check_generated(tree, settings)?;
    let deadline = deadline.min(Deadline::after(settings.time_limit));
    let t0 = Instant::now();
    let et = build_until(tree, Some(settings.rule), settings.k, deadline);
    let precompute_time = t0.elapsed();
    let t1 = Instant::now();
    let (best, objective) = evaluate(tree, &et);
    let solve_time = t1.elapsed();
    let h = tree.horizon();
    let kept: u64 = et.levels.iter().map(|l| l.len() as u64).sum();
    let stats = SearchStats {
        nodes_generated: et.generated,
        nodes_expanded: 1 + kept - et.levels[h - 1].len() as u64,
        nodes_pruned_by_bound: 0,
        nodes_discarded: et.discarded,
        leaves: et.levels[h - 1].len() as u64,
        leaves_total: tree.total_leaves(),
        bound_evaluations: 0,
    };
    Ok(SearchResult {
        method: settings.rule.name().into(),
        actions: et.path(h, best),
        objective,
        status: if et.timed_out {
            SolveStatus::TimeLimit
        } else if et.discarded == 0 {
            SolveStatus::Optimal
        } else {
            SolveStatus::Heuristic
        },
        stats,
        warm_stats: None,
        precompute_time,
        solve_time,
    })
}

/// Number of nodes of the pruned tree that survive (on a root-to-leaf path
/// of length `H`), for reports.
pub fn surviving_nodes(tree: &ActionTree, settings: &PruneSettings) -> Result<usize, Error> {
    settings.validate()?;
    Ok(build(tree, Some(settings.rule), settings.k).surviving())
}

/// Refuses a pruning that would generate more children than the budget,
/// or whose kept nodes would need more than 1 GiB.
fn check_generated(tree: &ActionTree, settings: &PruneSettings) -> Result<(), InputError> {
    let kept = (1..=tree.horizon()).fold(0u64, |s, d| {
        s.saturating_add(tree.nodes_at_depth(d).min(settings.k as u64))
    });
    let node_bytes = (std::mem::size_of::<PNode>()
        + tree.n_uav() * std::mem::size_of::<UavState>()
        + tree.n_target() * std::mem::size_of::<[f64; 3]>()
        + 32) as u64;
    let bytes = kept.saturating_mul(node_bytes);
    if bytes > super::expand::MAX_BUFFER_BYTES {
        return Err(InputError::new(
            "k",
            format!(
                "pruning with K = {} keeps {} nodes ({:.1} GiB), more than 1 GiB; lower --k or the horizon",
                settings.k,
                fmt_count(kept),
                bytes as f64 / (1u64 << 30) as f64
            ),
        ));
    }
    let total = generated_count(tree, settings.k);
    if total > settings.node_budget {
        return Err(InputError::new(
            "node_budget",
            format!(
                "pruning with K = {} generates {} nodes, more than the node budget of {}; lower --k or raise --node-budget",
                settings.k,
                fmt_count(total),
                settings.node_budget
            ),
        ));
    }
    Ok(())
}

/// `prune-a` / `prune-b`: the seed's pruning rules.
#[derive(Debug, Clone, Default)]
pub struct PrunePlanner {
    settings: PruneSettings,
}

impl PrunePlanner {
    /// A planner with `settings`.
    pub fn new(settings: PruneSettings) -> Self {
        Self { settings }
    }

    /// The settings.
    pub fn settings(&self) -> &PruneSettings {
        &self.settings
    }
}

impl Planner for PrunePlanner {
    fn name(&self) -> String {
        self.settings.rule.name().into()
    }

    fn plan(&mut self, problem: &Problem, _warm: Option<&Plan>) -> LibResult<PlanOutcome> {
        self.settings.validate()?;
        let deadline = Deadline::after(self.settings.time_limit);
        let (tree, setup) = super::tree_of(problem)?;
        let r = solve_until(&tree, &self.settings, deadline)?;
        let plan = tree.plan_of(&r.actions);
        let weight = match self.settings.rule {
            PruneRule::B { weight } => Some(weight),
            PruneRule::A => None,
        };
        Ok(super::outcome(
            self.settings.rule.name(),
            plan,
            r,
            setup,
            Some(self.settings.k),
            weight,
        ))
    }

    fn fresh(&self) -> Box<dyn Planner> {
        Box::new(self.clone())
    }
}
