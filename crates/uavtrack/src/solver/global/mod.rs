//! A certified global optimum of the continuous problem: spatial
//! branch-and-bound over the controls (`--solver global`).
//!
//! The problem is `min J(u)` over the box of controls (spec §3), or over a
//! sub-box of it ([`solve_in_box`]: controls fixed or restricted). The search
//! keeps a set of open boxes that together cover every plan not yet
//! excluded; each box carries a lower bound of `J` over it, valid in
//! floating point ([`bound`]): reachable discs of positions from interval
//! arithmetic on the kinematics, an information bound over each disc, and
//! the monotone covariance recursion. The best incumbent plan comes from
//!
//! * the warm start (the closed loop's shifted plan) and the all-zero plan,
//! * a multi-start of the local solver at the root
//!   ([`GlobalSettings::root_starts`]),
//! * the discrete tree at the root ([`GlobalSettings::discrete_beam`]): a
//!   beam search over the scenario's `[discrete]` bank levels with the
//!   speed levels `{−a_max, 0, a_max}` added to its accelerations, and a
//!   local solve from its best leaf,
//! * the centre of every child box (one evaluation of `J` each), and
//! * a local solve started at the centre of every
//!   [`GlobalSettings::local_every`]-th expanded box.
//!
//! **Bounds.** Every box gets the first-order bound of [`bound`]. Near
//! pruning, a second-order one follows: the Taylor model of `J`
//! ([`taylor`], which may also cut the box down to the part where `J` can
//! lie below the pruning threshold), and, with
//! [`GlobalSettings::mean_value`] (off by default), the mean-value form
//! with its monotonicity test ([`slope`]); the box keeps the largest
//! bound, and a child's bound is at least its parent's.
//!
//! **Clamp reduction.** A plan whose speed update `V_k + a_k T` leaves
//! the speed limits at some step flies the same path as the plan with the
//! effective acceleration `(V_{k+1} − V_k) / T` there, which is also in
//! the control box; so `J` has plateaus (on `paper`, every `a_k ≥ 0` once
//! the speed is at its maximum) and its minimum is attained at an
//! *unclamped* plan. With [`GlobalSettings::unclamped_only`] the search
//! covers the unclamped plans only: every box is contracted to the
//! smallest box that holds them ([`BoxBound::contract_unclamped`]; a box
//! without any is dropped), and the Taylor model drops the clamp, exact on
//! them. The first-order and mean-value bounds and the monotonicity test
//! below hold for every plan of a box, so they hold for its unclamped
//! ones; a box the test drops holds no minimiser at all.
//!
//! **Search.** Best bound first: the box with the smallest bound is split
//! into [`GlobalSettings::children`] equal parts along the variable the
//! [`Branching`] rule picks; a child whose bound reaches the incumbent is
//! pruned. A box within [`GlobalSettings::taylor_within`] of pruning is
//! first bounded (and cut) again by the Taylor model, and goes back to the
//! open set unsplit when that changed it: the costly bound is spent only on
//! the boxes that hold the proven bound down. A box cut deeply is bounded
//! and cut again at once ([`GlobalSettings::taylor_recut`]), since the
//! model of the smaller box is tighter. The proven lower bound is the
//! smallest bound of the open boxes (or the incumbent, when none is
//! left); the search stops with
//! [`GlobalStatus::Optimal`] when the relative gap
//! `(J_inc − lb) / J_inc` is at most [`GlobalSettings::gap`], and only
//! then. A box too narrow to split (below the resolution of the bound) is
//! closed with its bound, which still counts towards the proven bound; when
//! no box is left to split and the gap target is not met, the search stops
//! with [`GlobalStatus::ResolutionLimit`].
//!
//! **Parallelism and determinism.** Boxes are expanded in batches of
//! [`GlobalSettings::batch`] best boxes; a batch's expansions run in
//! parallel, handed out one at a time to whichever thread is free (one
//! with a Taylor model costs tens of times one without; by recorded
//! expansion times, a static split of the batch would lose 5 % against
//! this on two cores), and depend only on their box; their results are
//! merged in order. The batch size, not the thread count, fixes the sequence of
//! boxes, so the result is bit-identical for any number of threads unless
//! a time limit stops the search.
//!
//! **Memory.** Every open box costs [`GlobalResult::bytes_per_node`]
//! bytes; before each batch the search checks that the open set plus the
//! batch's children stays within [`GlobalSettings::node_budget`] boxes and
//! otherwise stops with [`GlobalStatus::NodeLimit`], returning its bound.

mod affine;
pub mod bound;
mod interval;
mod node;
pub mod planner;
mod quad;
pub mod slope;
pub mod taylor;

pub use bound::{BoxBound, Disc, info_bound};
pub use node::Branching;
pub use planner::GlobalPlanner;
pub use slope::SlopeBound;
pub use taylor::TaylorBound;

use crate::error::{InputError, Result};
use crate::objective::{NboObjective, Parametrization};
use crate::outcome::Deadline;
use crate::problem::Problem;
use crate::solver::local::{LocalSettings, LocalSolver};
use crate::solver::multistart::{MultistartSettings, multistart};
use node::Node;
use rayon::prelude::*;
use std::collections::BinaryHeap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering as AtomicOrdering};
use std::time::{Duration, Instant};

/// Settings of the global solver. Every field has a documented default.
#[derive(Debug, Clone, PartialEq)]
pub struct GlobalSettings {
    /// Target relative gap `(J_inc − lb) / J_inc`. Default `1e-4`.
    pub gap: f64,
    /// Wall-clock limit of the search (checked before every box is
    /// expanded); `None` (the default) for none.
    pub time_limit: Option<Duration>,
    /// Worker threads; `0` (the default) runs on the current rayon pool.
    /// The result does not depend on it.
    pub threads: usize,
    /// Largest number of open boxes (the memory guard; a box takes
    /// [`GlobalResult::bytes_per_node`] bytes). Default `1_000_000`.
    pub node_budget: u64,
    /// Largest number of boxes expanded; `None` (the default) for none.
    pub max_nodes: Option<u64>,
    /// Branching rule. Default [`Branching::Widest`].
    pub branching: Branching,
    /// Parts a box is split into (≥ 2). Default `2` (bisection).
    pub children: usize,
    /// Boxes expanded per batch (≥ 1; fixes the search order, see the
    /// module docs). Default `16`.
    pub batch: usize,
    /// Starts of the root multi-start (0: none). Default `10`.
    pub root_starts: usize,
    /// Seed of the root multi-start. Default `1`.
    pub seed: u64,
    /// Width `K` of the beam search over the discrete tree at the root (see
    /// the module docs; 0: none, and none when the problem has no
    /// `[discrete]` section). Default `0` (measured: on `paper` it never
    /// improved on the multi-start, docs/research/global-bound.md).
    pub discrete_beam: usize,
    /// A local solve from the centre of every `local_every`-th expanded
    /// box (0: never). Default `512`.
    pub local_every: u64,
    /// Also bound boxes the first-order bound does not prune with the
    /// mean-value form ([`slope`]), keep the larger, and apply its
    /// monotonicity test. Default `false` (measured, docs/research/global-bound.md: with
    /// the clamp reduction and the Taylor model, it saves 0–7 % of a
    /// search's boxes and costs 2–54 % more instructions).
    pub mean_value: bool,
    /// The mean-value form is tried on a box whose first-order bound lies
    /// within this fraction of the incumbent below the pruning threshold
    /// (`f64::INFINITY`: on every box). It costs about twenty first-order
    /// bounds and only pays on small boxes, where the first-order bound is
    /// already close. Default `3e-3` (measured, docs/research/global-bound.md: against
    /// `1e-3` and `1e-2`, and against every box, which made `paper` at
    /// H ≥ 5 slower).
    pub mean_value_within: f64,
    /// Also bound boxes with the Taylor model of `J` ([`taylor`]), and keep
    /// the larger bound: a box that comes up for expansion is bounded
    /// again first (if that raises its bound it goes back to the open set
    /// unsplit, [`Self::taylor_within`]), and so is a child close to
    /// pruning when it is created ([`Self::taylor_child_within`]; before
    /// the mean-value form: a box the model prunes needs no more). Default
    /// `true`.
    pub taylor: bool,
    /// A box that comes up for expansion is bounded with the Taylor model
    /// when its bound lies within this fraction of the incumbent below the
    /// pruning threshold. The model costs about five to ten first-order bounds
    /// (degree 1) or fifteen to thirty (degree 2) and pays only on boxes
    /// small enough for its remainder. Default `3e-2` (measured,
    /// docs/research/global-bound.md: with the clamp reduction, against `1e-2` and `2e-2`).
    pub taylor_within: f64,
    /// A child is bounded with the Taylor model when it is created, if
    /// its first-order bound lies within this fraction of the incumbent
    /// below the pruning threshold (a child the model prunes is never
    /// stored). Default `3e-3` (measured, docs/research/global-bound.md).
    pub taylor_child_within: f64,
    /// A box that comes up for expansion and that the Taylor model cuts
    /// deeply ([`Self::taylor_recut_depth`]) without pruning it is bounded
    /// and cut again at once, at most this many more times (at most 64):
    /// the model of the smaller box is tighter (the first-order bound of
    /// the box as cut is tried first). Default `2` (measured,
    /// docs/research/global-bound.md, with the default depth: `paper` at H = 5 to 1e-6
    /// with 36 % fewer boxes and 20 % fewer instructions; `paper-hard` at
    /// H = 5 and `team` at H = 3 with 17 % and 9 % fewer boxes, 5 % and
    /// 1.5 % fewer instructions; more re-cuts after shallower cuts save a
    /// little more there and leave `paper` at H = 6 with a wider gap
    /// after 10 s).
    pub taylor_recut: usize,
    /// A cut is deep when it (with the contraction to the unclamped plans)
    /// divides the box's volume by at least `e^taylor_recut_depth`.
    /// Default `1.0` (a factor 2.7; measured, docs/research/global-bound.md, against 0,
    /// 0.25, 0.5, 0.7 and 1.5).
    pub taylor_recut_depth: f64,
    /// Degree of the Taylor models: 1 (affine forms) or 2 (quadratic
    /// polynomials, [`taylor::TaylorBound::with_degree`]). Default `2`
    /// (measured, docs/research/global-bound.md: `paper` at H = 5 certified in a third of
    /// the time, with a sixth of the boxes).
    pub taylor_degree: usize,
    /// Search the unclamped plans only (the clamp reduction of the module
    /// docs): every box is contracted to its unclamped plans
    /// ([`BoxBound::contract_unclamped`]) and the Taylor model drops the
    /// speed clamp ([`TaylorBound::with_unclamped`]). Default `true`
    /// (measured, docs/research/global-bound.md: `paper` at H = 5 certified to 1e-6 with
    /// 46 % fewer boxes, where the plans that hold the speed at its limit
    /// form plateaus of `J` that no bound can prune).
    pub unclamped_only: bool,
    /// Settings of every local solve. Default [`LocalSettings::default`].
    pub local: LocalSettings,
}

impl Default for GlobalSettings {
    fn default() -> Self {
        Self {
            gap: 1e-4,
            time_limit: None,
            threads: 0,
            node_budget: 1_000_000,
            max_nodes: None,
            branching: Branching::Widest,
            children: 2,
            batch: 16,
            root_starts: 10,
            seed: 1,
            discrete_beam: 0,
            local_every: 512,
            mean_value: false,
            mean_value_within: 3e-3,
            taylor: true,
            taylor_within: 3e-2,
            taylor_child_within: 3e-3,
            taylor_recut: 2,
            taylor_recut_depth: 1.0,
            taylor_degree: 2,
            unclamped_only: true,
            local: LocalSettings::default(),
        }
    }
}

impl GlobalSettings {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), InputError> {
        if !(self.gap.is_finite() && self.gap >= 0.0 && self.gap < 1.0) {
            return Err(InputError::new(
                "gap",
                format!("must be finite and in [0, 1), got {}", self.gap),
            ));
        }
        if self.time_limit.is_some_and(|t| t.is_zero()) {
            return Err(InputError::new("time_limit", "must be > 0"));
        }
        if self.node_budget == 0 {
            return Err(InputError::new("node_budget", "must be >= 1, got 0"));
        }
        if self.max_nodes == Some(0) {
            return Err(InputError::new("max_nodes", "must be >= 1, got 0"));
        }
        if !(2..=64).contains(&self.children) {
            return Err(InputError::new(
                "children",
                format!("must be in 2..=64, got {}", self.children),
            ));
        }
        if self.batch == 0 {
            return Err(InputError::new("batch", "must be >= 1, got 0"));
        }
        if self.taylor_recut > 64 {
            return Err(InputError::new(
                "taylor_recut",
                format!("must be in 0..=64, got {}", self.taylor_recut),
            ));
        }
        if !(1..=2).contains(&self.taylor_degree) {
            return Err(InputError::new(
                "taylor_degree",
                format!("must be 1 or 2, got {}", self.taylor_degree),
            ));
        }
        for (key, v) in [
            ("mean_value_within", self.mean_value_within),
            ("taylor_within", self.taylor_within),
            ("taylor_child_within", self.taylor_child_within),
            ("taylor_recut_depth", self.taylor_recut_depth),
        ] {
            if v.is_nan() || v < 0.0 {
                return Err(InputError::new(key, format!("must be >= 0, got {v}")));
            }
        }
        self.local.validate()
    }
}

/// How the global search ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GlobalStatus {
    /// The gap target was reached: the plan is certified within it.
    Optimal,
    /// The time limit (or deadline) stopped the search.
    TimeLimit,
    /// The node budget (open boxes) or the expansion limit stopped it.
    NodeLimit,
    /// No box is left to split: every box whose bound is more than the
    /// gap target below the incumbent is narrower than the resolution of
    /// the bound (`RESOLUTION`: splitting it would not move its reachable
    /// positions by more than 1e-10 m), and those boxes hold the proven
    /// bound above the gap target. The bound is valid; the first-order
    /// bound is too loose there to certify the target (e.g. a sensor so
    /// anisotropic that its information is bounded isotropically).
    ResolutionLimit,
}

impl GlobalStatus {
    /// Name in JSON: `optimal`, `time_limit`, `node_limit`,
    /// `resolution_limit`.
    pub fn name(self) -> &'static str {
        match self {
            GlobalStatus::Optimal => "optimal",
            GlobalStatus::TimeLimit => "time_limit",
            GlobalStatus::NodeLimit => "node_limit",
            GlobalStatus::ResolutionLimit => "resolution_limit",
        }
    }

    /// The planner status ([`crate::SolveStatus`]); `NodeLimit` becomes
    /// `IterationLimit`.
    pub fn solve_status(self) -> crate::SolveStatus {
        match self {
            GlobalStatus::Optimal => crate::SolveStatus::Optimal,
            GlobalStatus::TimeLimit => crate::SolveStatus::TimeLimit,
            GlobalStatus::NodeLimit => crate::SolveStatus::IterationLimit,
            GlobalStatus::ResolutionLimit => crate::SolveStatus::ResolutionLimit,
        }
    }
}

/// One point of the bound history (the gap-against-time curve).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundPoint {
    /// Seconds since the start of the solve.
    pub time_s: f64,
    /// Boxes expanded so far.
    pub nodes: u64,
    /// Proven lower bound.
    pub lower_bound: f64,
    /// Incumbent `J`.
    pub objective: f64,
}

impl BoundPoint {
    /// Relative gap `(objective − lower_bound) / objective`.
    pub fn gap(&self) -> f64 {
        relative_gap(self.objective, self.lower_bound)
    }
}

/// Statistics of a global solve.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GlobalStats {
    /// Boxes expanded (split).
    pub nodes_expanded: u64,
    /// Boxes created (children).
    pub nodes_created: u64,
    /// Children pruned (bound at or above the incumbent, or within the gap
    /// target of it).
    pub nodes_pruned: u64,
    /// Children dropped by the monotonicity test (no global minimiser in
    /// them, [`slope`]) or by the clamp reduction (no unclamped plan in
    /// them, [`GlobalSettings::unclamped_only`]).
    pub nodes_discarded: u64,
    /// Boxes whose bound the Taylor model raised when they came up for
    /// expansion ([`taylor`]); each went back to the open set unsplit, or
    /// was pruned.
    pub nodes_refined: u64,
    /// Largest number of open boxes.
    pub max_open: u64,
    /// Deepest box.
    pub max_depth: u32,
    /// Local solves (root multi-start included).
    pub local_solves: u64,
    /// Best `J` of the root multi-start (`NaN` without one).
    pub root_objective: f64,
    /// Bound of the root box.
    pub root_bound: f64,
    /// Time to the first incumbent.
    pub time_to_first_incumbent: Duration,
    /// Time to the final incumbent.
    pub time_to_best_incumbent: Duration,
    /// Wall-clock time of the solve.
    pub time: Duration,
    /// Bound and incumbent over time: a point at the start, at every
    /// improvement of the incumbent, whenever the gap has shrunk by 5 %
    /// since the last point, and at the end.
    pub history: Vec<BoundPoint>,
}

/// Result of a global solve.
#[derive(Debug, Clone, PartialEq)]
pub struct GlobalResult {
    /// The incumbent: flat controls inside the box.
    pub x: Vec<f64>,
    /// `J(x)`.
    pub objective: f64,
    /// Proven lower bound of `J` over every plan in the control box.
    pub lower_bound: f64,
    /// `(objective − lower_bound) / objective`.
    pub gap: f64,
    /// How the search ended.
    pub status: GlobalStatus,
    /// Node statistics and the bound history.
    pub stats: GlobalStats,
    /// Bytes of one open box (the unit of the node budget).
    pub bytes_per_node: usize,
}

/// `(ub − lb) / ub` (absolute when `ub ≤ 0`, never negative).
pub fn relative_gap(ub: f64, lb: f64) -> f64 {
    let d = (ub - lb).max(0.0);
    if ub > 0.0 { d / ub } else { d }
}

/// Per-thread workspace.
struct Worker {
    bound: BoxBound,
    slope: SlopeBound,
    taylor: TaylorBound,
    obj: NboObjective,
    local: Option<LocalSolver>,
    problem: Problem,
    local_settings: LocalSettings,
    scores: Vec<f64>,
    x: Vec<f64>,
}

impl Worker {
    fn new(problem: &Problem, settings: &GlobalSettings) -> Self {
        let local = &settings.local;
        Self {
            bound: BoxBound::new(problem),
            slope: SlopeBound::new(problem),
            taylor: TaylorBound::new(problem)
                .with_degree(settings.taylor_degree)
                .with_unclamped(settings.unclamped_only),
            obj: NboObjective::new(problem),
            local: None,
            problem: problem.clone(),
            local_settings: local.clone(),
            scores: vec![0.0; problem.dim()],
            x: vec![0.0; problem.dim()],
        }
    }
}

/// What one expansion produced.
enum Expansion {
    /// The deadline had passed: the box is returned unexpanded.
    Unexpanded(Node),
    /// The box is below the resolution of the bound: its bound is final.
    Leaf(f64),
    /// The Taylor model raised the box's bound or cut the box down: it goes
    /// back to the open set (or is pruned) unsplit; the threshold of the
    /// cut (`J` is at least that on the part cut away; `∞`: no cut), and
    /// whether the change counts for the model's record ([`Taylor`]).
    Refined(Node, f64, bool),
    /// Children `(lb, data, hint)` and candidate incumbents `(J, x)` below
    /// the batch's incumbent; `discarded` children the monotonicity test
    /// removed; `cut` the smallest threshold of a Taylor cut of a child
    /// (`∞`: none), a bound of the parts cut away.
    Split {
        children: Vec<(f64, Box<[f64]>, u32)>,
        discarded: u64,
        candidates: Vec<(f64, Vec<f64>)>,
        local: bool,
        cut: f64,
        /// The Taylor model's tries and hits on this box and its children.
        taylor: (u32, u32),
    },
}

/// The bound a box must reach to be within the relative gap `gap` of the
/// incumbent `ub`.
fn pruning_threshold(ub: f64, gap: f64) -> f64 {
    ub - gap * ub.abs()
}

/// Shared, read-only context of an expansion.
struct Ctx<'a> {
    dim: usize,
    h: usize,
    dt: f64,
    g: f64,
    settings: &'a GlobalSettings,
    deadline: Option<Instant>,
    ub: f64,
    /// Whether the Taylor model is tried in this batch (it is switched off
    /// where it rarely changes a box, see [`Taylor`]).
    taylor: bool,
    /// The control box.
    blo: &'a [f64],
    bhi: &'a [f64],
}

impl Ctx<'_> {
    /// The pruning threshold: a box whose bound reaches it is within the
    /// gap target of the incumbent.
    fn threshold(&self) -> f64 {
        pruning_threshold(self.ub, self.settings.gap)
    }

    /// The threshold of the Taylor cuts: they remove parts of boxes where
    /// `J` is at least this, a little above the pruning threshold so that
    /// the bound they leave behind stays strictly within the gap target
    /// after rounding.
    fn cut_at(&self) -> f64 {
        pruning_threshold(self.ub, 0.99 * self.settings.gap)
    }
}

/// The Taylor model's record: of the boxes it bounded, how many it changed
/// enough: a child [`significant`]ly, a box refined before its expansion
/// by pruning it or cutting more than a tenth off an interval. (Where the
/// open set is a plateau of boxes all within the refinement window, as on
/// `team` at H = 4 with gap 1e-2, refinements that only raise bounds
/// would be tried on every box in turn before any is split.) The model
/// costs five to thirty first-order bounds, and on some problems it rarely
/// beats them; after a first 512 tries it is used in a batch only while
/// it changed at least one box in eight, and in every 64th batch to keep
/// the record current. The record follows the merged results in order, so
/// the search stays deterministic.
#[derive(Debug, Default)]
struct Taylor {
    tries: u64,
    hits: u64,
}

impl Taylor {
    fn active(&self, batch: u64) -> bool {
        self.tries < 512 || 8 * self.hits >= self.tries || batch % 64 == 0
    }
}

/// Radius contribution (m) below which a variable is not split.
const RESOLUTION: f64 = 1e-10;

fn expand(ctx: &Ctx<'_>, w: &mut Worker, node: Node, index: u64) -> Expansion {
    if ctx.deadline.map_or(Deadline::NONE, Deadline::at).expired() {
        return Expansion::Unexpanded(node);
    }
    let dim = ctx.dim;
    let (threshold, cut_at) = (ctx.threshold(), ctx.cut_at());
    let mut tries = 0u32;
    let mut hits = 0u32;
    if ctx.taylor
        && !node.refined
        && threshold - node.lb <= ctx.settings.taylor_within * threshold.abs()
    {
        let mut node = node;
        node.refined = true;
        let (lo, rest) = node.data.split_at_mut(dim);
        let (hi, terms) = rest.split_at_mut(dim);
        let t = taylor_cut(ctx, w, lo, hi, terms, true);
        if let Some(TaylorCut {
            lb: t,
            shrunk,
            much,
            empty,
        }) = t
        {
            if t > node.lb || shrunk {
                // A refinement counts when it prunes the box or cuts it by
                // more than a tenth (raising a bound alone can cost a whole
                // sweep of refinements over a flat open set, see `Taylor`).
                let hit = much || t >= threshold;
                node.lb = node.lb.max(t);
                if empty {
                    // No unclamped plan left in the box as cut.
                    node.lb = f64::INFINITY;
                }
                let cut = if shrunk { cut_at } else { f64::INFINITY };
                return Expansion::Refined(node, cut, hit);
            }
        }
        // A try that changed nothing: the expansion proceeds as without it.
        let mut e = expand(ctx, w, node, index);
        if let Expansion::Split { taylor, .. } = &mut e {
            taylor.0 += 1;
        }
        return e;
    }
    let (lo, hi, terms) = (node.lo(dim), node.hi(dim), node.terms(dim));
    node::scores(lo, hi, ctx.h, ctx.dt, ctx.g, &mut w.scores);
    let best = argmax(&w.scores);
    if w.scores[best] <= RESOLUTION {
        return Expansion::Leaf(node.lb);
    }
    let parts = ctx.settings.children;
    let mut candidates = Vec::new();
    let hinted = (node.hint as usize) < dim && hi[node.hint as usize] > lo[node.hint as usize];
    let var = if hinted {
        node.hint as usize
    } else {
        match ctx.settings.branching {
            node::Branching::Widest => best,
            node::Branching::Earliest => {
                let top = w.scores[best];
                let mut pick = best;
                for k in 0..ctx.h {
                    let (mut bi, mut bs) = (usize::MAX, 0.0);
                    for j in 0..dim / (2 * ctx.h) {
                        for v in 0..2 {
                            let i = (j * ctx.h + k) * 2 + v;
                            if w.scores[i] > bs {
                                (bi, bs) = (i, w.scores[i]);
                            }
                        }
                    }
                    if bi != usize::MAX && bs >= 0.1 * top {
                        pick = bi;
                        break;
                    }
                }
                pick
            }
        }
    };
    let mut children = Vec::with_capacity(parts);
    let mut discarded = 0u64;
    let mut cut = f64::INFINITY;
    for p in 0..parts {
        let (mut clo, mut chi) = split(lo, hi, var, p, parts);
        if !contract(ctx.settings, &w.bound, &mut clo, &mut chi) {
            // No unclamped plan in the child.
            discarded += 1;
            continue;
        }
        let mut data = vec![0.0; node.data.len()].into_boxed_slice();
        // The parent's bound holds for every sub-box.
        let mut lb = w
            .bound
            .bound(&clo, &chi, Some(terms), &mut data[2 * dim..])
            .max(node.lb);
        let mut hint = u32::MAX;
        // The Taylor model first: it costs less than the mean-value form,
        // and a box it prunes needs no more; it may also cut the box down.
        // (Its bound holds for the box as cut, and as the monotonicity
        // test may shrink it.)
        let within = ctx.settings.taylor_child_within * threshold.abs();
        if ctx.taylor && lb < threshold && threshold - lb <= within {
            tries += 1;
            let terms = &mut data[2 * dim..];
            if let Some(TaylorCut {
                lb: t,
                shrunk,
                much,
                empty,
            }) = taylor_cut(ctx, w, &mut clo, &mut chi, terms, false)
            {
                hits += significant(lb, t, threshold, much) as u32;
                lb = lb.max(t);
                if shrunk {
                    cut = cut.min(cut_at);
                }
                if empty {
                    // No unclamped plan left in the child as cut.
                    discarded += 1;
                    continue;
                }
            }
        }
        let within = ctx.settings.mean_value_within * threshold.abs();
        if ctx.settings.mean_value && lb < threshold && threshold - lb <= within {
            match mean_value(ctx, w, &mut clo, &mut chi, terms, &mut data[2 * dim..], lb) {
                MeanValue::Discard => {
                    discarded += 1;
                    continue;
                }
                MeanValue::Bound {
                    lb: m,
                    hint: h,
                    binding,
                } => {
                    lb = lb.max(m);
                    if binding {
                        hint = h;
                    }
                }
                MeanValue::None { lb: m } => lb = lb.max(m),
            }
        }
        data[..dim].copy_from_slice(&clo);
        data[dim..2 * dim].copy_from_slice(&chi);
        // The child's centre as a candidate incumbent.
        for ((x, l), u) in w.x.iter_mut().zip(&clo).zip(&chi) {
            *x = 0.5 * (l + u);
        }
        let j = w.obj.value(&w.x, Parametrization::Controls);
        if j.is_finite() && j < ctx.ub {
            candidates.push((j, w.x.clone()));
        }
        children.push((lb, data, hint));
    }
    let every = ctx.settings.local_every;
    let local = every > 0 && index % every == 0 && index > 0;
    if local {
        for ((x, l), u) in w.x.iter_mut().zip(lo).zip(hi) {
            *x = 0.5 * (l + u);
        }
        let solver = w
            .local
            .get_or_insert_with(|| LocalSolver::new(&w.problem, w.local_settings.clone()));
        let until = ctx.deadline.map_or(Deadline::NONE, Deadline::at);
        let r = solver.solve_until(&w.x, until);
        if r.objective.is_finite() && r.objective < ctx.ub {
            candidates.push((r.objective, r.x));
        }
    }
    Expansion::Split {
        children,
        discarded,
        candidates,
        local,
        cut,
        taylor: (tries, hits),
    }
}

/// What [`taylor_cut`] found.
struct TaylorCut {
    /// The Taylor bound of the box as cut.
    lb: f64,
    /// Whether the box was cut (the caller counts the threshold of the
    /// cut as a bound of the parts cut away).
    shrunk: bool,
    /// Whether some cut took more than a tenth off some interval.
    much: bool,
    /// The box as cut holds no unclamped plan (clamp reduction).
    empty: bool,
}

/// The Taylor bound and cut of the box `[lo, hi]` (first-order terms
/// `terms`, the floors of the model) at [`Ctx::cut_at`], the box
/// contracted to its unclamped plans after every cut. A box refined as
/// it comes up for expansion (`refine`) also takes the first-order bound
/// of the box as cut (which updates `terms`); and while a cut (with its
/// contraction) divides its volume by at least
/// `e^`[`GlobalSettings::taylor_recut_depth`] and its bound stays below
/// [`Ctx::threshold`], the box as cut is bounded and cut again, at most
/// [`GlobalSettings::taylor_recut`] more times: the model of the smaller
/// box has a smaller remainder and is centred on what is left. Each bound
/// holds for the box it was computed on, hence for the smaller box that
/// results; the largest is kept. `None` where the first model is not
/// finite.
fn taylor_cut(
    ctx: &Ctx<'_>,
    w: &mut Worker,
    lo: &mut [f64],
    hi: &mut [f64],
    terms: &mut [f64],
    refine: bool,
) -> Option<TaylorCut> {
    let (threshold, cut_at) = (ctx.threshold(), ctx.cut_at());
    let (recut, depth) = if refine {
        (ctx.settings.taylor_recut, ctx.settings.taylor_recut_depth)
    } else {
        (0, 0.0)
    };
    let mut before: Vec<f64> = if recut > 0 {
        lo.iter().zip(hi.iter()).map(|(l, u)| u - l).collect()
    } else {
        Vec::new()
    };
    let (t, shrunk, much) = w.taylor.bound_and_cut(lo, hi, Some(terms), cut_at)?;
    let mut r = TaylorCut {
        lb: t,
        shrunk,
        much,
        empty: false,
    };
    let mut left = recut;
    let mut cut = shrunk;
    while cut {
        if !contract(ctx.settings, &w.bound, lo, hi) {
            r.empty = true;
            break;
        }
        if refine {
            // The first-order bound of the box as cut (its terms at least
            // those of the box before).
            let floor = terms.to_vec();
            r.lb = r.lb.max(w.bound.bound(lo, hi, Some(&floor), terms));
        }
        if left == 0 || r.lb >= threshold || log_shrink(&before, lo, hi) < depth {
            break;
        }
        left -= 1;
        for ((b, l), u) in before.iter_mut().zip(lo.iter()).zip(hi.iter()) {
            *b = u - l;
        }
        let Some((t, shrunk, much)) = w.taylor.bound_and_cut(lo, hi, Some(terms), cut_at) else {
            break;
        };
        r.lb = r.lb.max(t);
        r.much |= much;
        cut = shrunk;
    }
    Some(r)
}

/// `ln` of the volume ratio of a box with widths `before` to the box
/// `[lo, hi]` inside it, over the variables of positive width before
/// (`∞` where one was cut to a point).
fn log_shrink(before: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
    let mut s = 0.0;
    for ((b, l), u) in before.iter().zip(lo).zip(hi) {
        if *b > 0.0 {
            let a = u - l;
            s += if a > 0.0 { (b / a).ln() } else { f64::INFINITY };
        }
    }
    s
}

/// With [`GlobalSettings::unclamped_only`], contracts the box `[lo, hi]`
/// to its unclamped plans ([`BoxBound::contract_unclamped`]); whether it
/// still holds plans to search.
fn contract(settings: &GlobalSettings, bound: &BoxBound, lo: &mut [f64], hi: &mut [f64]) -> bool {
    !settings.unclamped_only || bound.contract_unclamped(lo, hi)
}

/// Whether the Taylor model changed a box enough to count for its record
/// ([`Taylor`]): its bound `t` covered a quarter of the way from the bound
/// `lb` to the pruning threshold, or its cut took more than a tenth off
/// some variable's interval (`much`).
fn significant(lb: f64, t: f64, threshold: f64, much: bool) -> bool {
    much || t - lb >= 0.25 * (threshold - lb)
}

/// Counts the bound `lb` of a box (or of a part cut away) that leaves the
/// open set towards the proven bound, unless it reaches the incumbent `ub`.
fn close(closed_lb: &mut f64, lb: f64, ub: f64) {
    if lb < ub {
        *closed_lb = closed_lb.min(lb);
    }
}

/// What the gradient enclosure of a box says.
enum MeanValue {
    /// `J` is strictly monotone in a variable towards a face inside the
    /// control box: no global minimiser lies in the box.
    Discard,
    /// The mean-value bound (after any shrinking), the variable of the
    /// largest smear to split next, and whether the mean-value bound is
    /// above the first-order one.
    Bound { lb: f64, hint: u32, binding: bool },
    /// No finite enclosure; `lb` is the first-order bound (of the box as
    /// shrunk, if it was).
    None { lb: f64 },
}

/// The monotonicity test, the mean-value bound and the smear branching
/// hint for the child box `[lo, hi]` (whose first-order bound and terms
/// `t` were just computed; `floor` the parent's terms).
///
/// **Monotonicity** (the classical test of interval global optimisation):
/// where `∂J/∂x_i > 0` over the whole box and its lower face `x_i = ℓ_i`
/// lies inside the control box, every point of the box has a neighbour
/// with smaller `J` in the control box, so no global minimiser is in the
/// box and it is dropped; where the face is on the control box's
/// boundary, the box shrinks to it (and likewise for `∂J/∂x_i < 0`). A
/// global minimiser therefore always stays in some open or pruned box,
/// and the proven bound remains one.
///
/// **Smear** (branching): the next split is along the variable with the
/// largest `(υ_i − ℓ_i) max |G_i|`, the term that dominates the mean-value
/// bound's error.
fn mean_value(
    ctx: &Ctx<'_>,
    w: &mut Worker,
    lo: &mut [f64],
    hi: &mut [f64],
    floor: &[f64],
    t: &mut [f64],
    first: f64,
) -> MeanValue {
    let mut lb = f64::NEG_INFINITY;
    // Test, shrink and bound the shrunken box again, at most twice.
    for _ in 0..2 {
        if w.slope.gradient(&w.bound, lo, hi).is_none() {
            return MeanValue::None { lb };
        }
        let mut shrunk = false;
        // The direct enclosure holds Clarke's generalised gradient over the
        // closed box (the clamp's kink included).
        let g = w.slope.last_gradient();
        for (i, gi) in g.iter().enumerate() {
            if hi[i] <= lo[i] {
                continue;
            }
            if gi.lo > 0.0 {
                if lo[i] > ctx.blo[i] {
                    return MeanValue::Discard;
                }
                hi[i] = lo[i];
                shrunk = true;
            } else if gi.hi < 0.0 {
                if hi[i] < ctx.bhi[i] {
                    return MeanValue::Discard;
                }
                lo[i] = hi[i];
                shrunk = true;
            }
        }
        if !shrunk {
            break;
        }
        // The shrunken box's own bounds (the gradient above still encloses
        // it: it is a sub-box).
        lb = w.bound.bound(lo, hi, Some(floor), t);
    }
    let mv = w.slope.mean_value(lo, hi);
    let g = w.slope.last_gradient();
    let mut hint = u32::MAX;
    let mut best = 0.0;
    for (i, gi) in g.iter().enumerate() {
        let s = (hi[i] - lo[i]) * gi.lo.abs().max(gi.hi.abs());
        if s > best {
            best = s;
            hint = i as u32;
        }
    }
    match mv {
        Some(m) => MeanValue::Bound {
            lb: m.max(lb),
            hint,
            binding: m > lb.max(first),
        },
        None => MeanValue::None { lb },
    }
}

/// The box `[lo, hi]` with variable `v` restricted to part `p` of `parts`.
fn split(lo: &[f64], hi: &[f64], v: usize, p: usize, parts: usize) -> (Vec<f64>, Vec<f64>) {
    let (mut a, mut b) = (lo.to_vec(), hi.to_vec());
    let (l, u) = (lo[v], hi[v]);
    let at = |q: usize| {
        if q == 0 {
            l
        } else if q == parts {
            u
        } else {
            l + (u - l) * (q as f64 / parts as f64)
        }
    };
    a[v] = at(p);
    b[v] = at(p + 1);
    (a, b)
}

fn argmax(v: &[f64]) -> usize {
    let mut best = 0;
    for (i, x) in v.iter().enumerate() {
        if *x > v[best] {
            best = i;
        }
    }
    best
}

/// Checks the problem's shape for the global solver.
fn check_problem(problem: &Problem) -> Result<(), InputError> {
    if problem.horizon == 0 {
        return Err(InputError::new("horizon", "must be >= 1, got 0"));
    }
    if problem.uavs.is_empty() {
        return Err(InputError::new("uav", "at least one UAV is needed"));
    }
    if problem.targets.is_empty() {
        return Err(InputError::new("target", "at least one target is needed"));
    }
    // The interval bounds above model neither wind, occlusion nor the
    // constraints of spec §9: a certificate would not be one.
    let env = &problem.environment;
    let refuse = |key: &str, what: &str| {
        Err(InputError::new(
            key,
            format!(
                "the certified global solver does not support {what} yet (spec §9); use another solver"
            ),
        ))
    };
    if env.wind != nalgebra::Vector2::zeros() {
        return refuse("wind", "wind");
    }
    if !env.obstacles.is_empty() {
        return refuse("obstacle", "obstacles (occlusion, no-fly discs)");
    }
    if env.min_separation > 0.0 {
        return refuse("constraints.min_separation", "a minimum separation");
    }
    // Spec §10: a footprint or `Pd < 1` changes the information the bounds
    // assume; refused rather than certified wrongly.
    for (j, u) in problem.uavs.iter().enumerate() {
        let sp = &u.sensor;
        let limit = if sp.footprint.max_range < f64::INFINITY {
            Some("max_range")
        } else if sp.footprint.has_sector() {
            Some("fov_deg")
        } else if sp.detection_probability < 1.0 {
            Some("detection_probability")
        } else {
            None
        };
        if let Some(k) = limit {
            return Err(InputError::new(
                format!("uav[{j}].sensor.{k}"),
                "the certified global solver does not support sensing limits (footprints, detection probability < 1; spec §10) yet; use another solver",
            ));
        }
    }
    Ok(())
}

/// The plan `x` clamped into `[lo, hi]`; a non-finite value becomes 0
/// clamped into its interval.
fn clamp_into(x: &[f64], lo: &[f64], hi: &[f64]) -> Vec<f64> {
    x.iter()
        .zip(lo.iter().zip(hi))
        .map(|(v, (l, u))| {
            let v = if v.is_finite() { *v } else { 0.0 };
            v.clamp(*l, *u)
        })
        .collect()
}

/// `(j, x)` when the plan `x` lies in `[lo, hi]`, else the plan clamped
/// into it ([`clamp_into`]) with its own `J`.
fn into_box(obj: &mut NboObjective, lo: &[f64], hi: &[f64], j: f64, x: &[f64]) -> (f64, Vec<f64>) {
    let inside = x
        .iter()
        .zip(lo.iter().zip(hi))
        .all(|(v, (l, u))| l <= v && v <= u);
    if inside {
        return (j, x.to_vec());
    }
    let xc = clamp_into(x, lo, hi);
    (obj.value(&xc, Parametrization::Controls), xc)
}

/// Checks the sub-box `[lo, hi]` of [`solve_in_box`].
fn check_box(problem: &Problem, lo: &[f64], hi: &[f64]) -> Result<()> {
    let dim = problem.dim();
    for (key, v) in [("box.lo", lo), ("box.hi", hi)] {
        if v.len() != dim {
            return Err(InputError::new(
                key,
                format!("expected {dim} values (2 H per UAV), got {}", v.len()),
            )
            .into());
        }
    }
    let (clo, chi) = problem.control_bounds();
    for i in 0..dim {
        let (l, u) = (lo[i], hi[i]);
        if !(l.is_finite() && u.is_finite()) {
            return Err(InputError::new(
                "box",
                format!("control {i}: bounds must be finite, got [{l}, {u}]"),
            )
            .into());
        }
        if l > u {
            return Err(InputError::new(
                "box",
                format!("control {i}: lower bound {l} above upper bound {u}"),
            )
            .into());
        }
        if l < clo[i] || u > chi[i] {
            return Err(InputError::new(
                "box",
                format!(
                    "control {i}: [{l}, {u}] leaves the control box [{}, {}]",
                    clo[i], chi[i]
                ),
            )
            .into());
        }
    }
    Ok(())
}

/// The discrete tree as a source of an incumbent: a beam of width
/// [`GlobalSettings::discrete_beam`] over the scenario's `[discrete]` levels
/// with the speed levels `{−a_max, 0, a_max}` (the smallest `a_max` of the
/// UAVs) added to its accelerations, then a local solve from the beam's
/// best leaf. Returns the better of the two `(J, x)`, or `None` without a
/// `[discrete]` section.
fn discrete_incumbent(
    problem: &Problem,
    settings: &GlobalSettings,
    deadline: Option<Instant>,
) -> Result<Option<(f64, Vec<f64>)>> {
    let Some(disc) = &problem.discrete else {
        return Ok(None);
    };
    let a = problem
        .uavs
        .iter()
        .map(|u| u.limits.accel_max)
        .fold(f64::INFINITY, f64::min);
    let mut accels = disc.accels.clone();
    for v in [-a, 0.0, a] {
        if !accels.iter().any(|x| (x - v).abs() <= 1e-12 * a.max(1.0)) {
            accels.push(v);
        }
    }
    accels.sort_by(f64::total_cmp);
    let mut p = problem.clone();
    p.discrete = Some(crate::problem::DiscreteActions {
        accels,
        banks: disc.banks.clone(),
    });
    let tree = crate::search::ActionTree::new(&p)?;
    let until = deadline.map_or(Deadline::NONE, Deadline::at);
    let res = crate::search::beam::solve_top_until(&tree, settings.discrete_beam, 1, until)?.0;
    let x = tree.plan_of(&res.actions).to_flat();
    let mut obj = NboObjective::new(problem);
    let j = obj.value(&x, Parametrization::Controls);
    let mut solver = LocalSolver::new(problem, settings.local.clone());
    let r = solver.solve_until(&x, until);
    Ok(Some(if r.objective.is_finite() && r.objective < j {
        (r.objective, r.x)
    } else {
        (j, x)
    }))
}

/// Solves `problem` to the gap target (see the module docs).
///
/// `incumbent` (flat controls, e.g. the closed loop's shifted plan) is
/// clamped into the box and used as the first incumbent; `deadline` stops
/// the search like [`GlobalSettings::time_limit`] (the earlier of the two
/// applies). Errors only on bad input (settings, problem shape, the
/// incumbent's length); running out of time or nodes is a status.
pub fn solve(
    problem: &Problem,
    settings: &GlobalSettings,
    incumbent: Option<&[f64]>,
    deadline: Option<Instant>,
) -> Result<GlobalResult> {
    let (lo, hi) = problem.control_bounds();
    solve_in_box(problem, settings, &lo, &hi, incumbent, deadline)
}

/// Solves `problem` over the plans whose flat controls lie in `[lo, hi]`,
/// a sub-box of the control box ([`Problem::control_bounds`]): some
/// controls fixed (`lo_i = hi_i`) or restricted. The result is a
/// certificate for that sub-box: its `lower_bound` holds for every plan
/// in it, and its `x` lies in it (the incumbents of the root multi-start,
/// the discrete tree and the local solves are clamped into it).
///
/// The clamp reduction ([`GlobalSettings::unclamped_only`]) replaces a
/// plan by one with a smaller acceleration where the speed meets its
/// limit, which stays in the sub-box only when every acceleration
/// interval holds 0; otherwise it is not applied. Errors, besides those of
/// [`solve`], when `lo`, `hi` have the wrong length, are not finite, or
/// leave the control box, or when `lo_i > hi_i`.
pub fn solve_in_box(
    problem: &Problem,
    settings: &GlobalSettings,
    lo: &[f64],
    hi: &[f64],
    incumbent: Option<&[f64]>,
    deadline: Option<Instant>,
) -> Result<GlobalResult> {
    settings.validate()?;
    check_problem(problem)?;
    check_box(problem, lo, hi)?;
    let t0 = Instant::now();
    let deadline = match (deadline, settings.time_limit.map(|d| t0 + d)) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    };
    let dim = problem.dim();
    let (h, dt, g) = (problem.horizon, problem.dt, problem.gravity);
    let (blo, bhi) = (lo.to_vec(), hi.to_vec());
    let reducible = (0..dim).step_by(2).all(|i| blo[i] <= 0.0 && bhi[i] >= 0.0);
    let own;
    let settings = if settings.unclamped_only && !reducible {
        own = GlobalSettings {
            unclamped_only: false,
            ..settings.clone()
        };
        &own
    } else {
        settings
    };
    let mut stats = GlobalStats {
        root_objective: f64::NAN,
        ..Default::default()
    };
    let mut obj = NboObjective::new(problem);

    // Incumbents: the warm start, the zero plan, the root multi-start.
    let mut ub = f64::INFINITY;
    let mut xbest = vec![0.0; dim];
    let mut first_inc: Option<Duration> = None;
    let mut offer = |j: f64, x: &[f64], ub: &mut f64, xbest: &mut Vec<f64>| {
        if j.is_finite() && j < *ub {
            *ub = j;
            xbest.copy_from_slice(x);
            first_inc.get_or_insert(t0.elapsed());
            true
        } else {
            false
        }
    };
    let mut warm = None;
    if let Some(x) = incumbent {
        if x.len() != dim {
            return Err(InputError::new(
                "incumbent",
                format!("expected {dim} values (2 H per UAV), got {}", x.len()),
            )
            .into());
        }
        let xc = clamp_into(x, &blo, &bhi);
        let j = obj.value(&xc, Parametrization::Controls);
        offer(j, &xc, &mut ub, &mut xbest);
        warm = Some(xc);
    }
    let zero = clamp_into(&vec![0.0; dim], &blo, &bhi);
    let j0 = obj.value(&zero, Parametrization::Controls);
    offer(j0, &zero, &mut ub, &mut xbest);
    if settings.root_starts > 0 {
        let ms = MultistartSettings {
            local: settings.local.clone(),
            starts: settings.root_starts,
            seed: settings.seed,
            threads: settings.threads,
            // The root multi-start shares the search's deadline.
            time_limit: deadline.map(|d| {
                d.saturating_duration_since(Instant::now())
                    .max(Duration::from_micros(1))
            }),
            ..MultistartSettings::default()
        };
        let res = multistart(problem, &ms, warm.as_deref());
        stats.local_solves += res.starts_run as u64;
        let best = res.best_result();
        stats.root_objective = best.objective;
        let (j, x) = into_box(&mut obj, &blo, &bhi, best.objective, &best.x);
        offer(j, &x, &mut ub, &mut xbest);
    }
    if settings.discrete_beam > 0 {
        if let Some((j, x)) = discrete_incumbent(problem, settings, deadline)? {
            stats.local_solves += 1;
            let (j, x) = into_box(&mut obj, &blo, &bhi, j, &x);
            offer(j, &x, &mut ub, &mut xbest);
        }
    }
    let mut best_time = t0.elapsed();

    // Root box.
    let mut worker0 = Worker::new(problem, settings);
    let nterms = worker0.bound.n_terms();
    let len = 2 * dim + nterms;
    let bytes_per_node = Node::bytes(len);
    let mut data = vec![0.0; len].into_boxed_slice();
    let (mut rlo, mut rhi) = (blo.clone(), bhi.clone());
    // The all-zero plan is unclamped (the initial speeds are within their
    // limits) and, with the clamp reduction, in the box (every
    // acceleration interval holds 0): the contracted root is never empty.
    contract(settings, &worker0.bound, &mut rlo, &mut rhi);
    data[..dim].copy_from_slice(&rlo);
    data[dim..2 * dim].copy_from_slice(&rhi);
    let root_lb = {
        let (_, t) = data.split_at_mut(2 * dim);
        worker0.bound.bound(&rlo, &rhi, None, t)
    };
    stats.root_bound = root_lb;
    let mut heap = BinaryHeap::new();
    heap.push(Node {
        lb: root_lb,
        id: 0,
        depth: 0,
        hint: u32::MAX,
        refined: false,
        data,
    });
    let mut next_id = 1u64;
    let mut closed_lb = f64::INFINITY;
    let gap = settings.gap;
    let threads = if settings.threads == 0 {
        rayon::current_num_threads()
    } else {
        settings.threads
    };
    let pool = if settings.threads > 0 {
        rayon::ThreadPoolBuilder::new()
            .num_threads(settings.threads)
            .build()
            .ok()
    } else {
        None
    };
    let nworkers = threads.clamp(1, settings.batch);
    let mut workers: Vec<Worker> = std::iter::once(worker0)
        .chain((1..nworkers).map(|_| Worker::new(problem, settings)))
        .collect();
    let global_lb = |heap: &BinaryHeap<Node>, closed: f64, ub: f64| {
        heap.peek()
            .map_or(f64::INFINITY, |n| n.lb)
            .min(closed)
            .min(ub)
    };
    let record = |hist: &mut Vec<BoundPoint>, nodes: u64, lb: f64, ub: f64, force: bool| {
        let p = BoundPoint {
            time_s: t0.elapsed().as_secs_f64(),
            nodes,
            lower_bound: lb,
            objective: ub,
        };
        let keep = force
            || hist
                .last()
                .is_none_or(|q| p.objective < q.objective || p.gap() < 0.95 * q.gap());
        if keep {
            hist.push(p);
        }
    };
    let mut history = Vec::new();
    record(&mut history, 0, global_lb(&heap, closed_lb, ub), ub, true);
    let mut taylor = Taylor::default();
    let mut batches = 0u64;

    let status = loop {
        let lb = global_lb(&heap, closed_lb, ub);
        record(&mut history, stats.nodes_expanded, lb, ub, false);
        if relative_gap(ub, lb) <= gap {
            break GlobalStatus::Optimal;
        }
        if heap.is_empty() {
            // Every box left is a leaf below the resolution of the bound
            // (or was pruned), and the leaves hold the proven bound more
            // than the gap target below the incumbent.
            break GlobalStatus::ResolutionLimit;
        }
        if deadline.map_or(Deadline::NONE, Deadline::at).expired() {
            break GlobalStatus::TimeLimit;
        }
        if settings
            .max_nodes
            .is_some_and(|m| stats.nodes_expanded >= m)
        {
            break GlobalStatus::NodeLimit;
        }
        let room = (settings.batch * settings.children) as u64;
        if heap.len() as u64 + room > settings.node_budget.max(room + 1) {
            break GlobalStatus::NodeLimit;
        }
        // The batch: the best boxes not yet within the gap target.
        let threshold = pruning_threshold(ub, gap);
        let mut batch = Vec::with_capacity(settings.batch);
        while batch.len() < settings.batch {
            match heap.peek() {
                Some(n) if n.lb < threshold => batch.push(heap.pop().expect("peeked")),
                _ => break,
            }
        }
        if batch.is_empty() {
            // Every open box is within the gap target of the incumbent, so
            // leaves below the bound's resolution hold the proven bound
            // down (the gap was checked above).
            break GlobalStatus::ResolutionLimit;
        }
        let base = stats.nodes_expanded;
        let ctx = Ctx {
            dim,
            h,
            dt,
            g,
            settings,
            deadline,
            ub,
            taylor: settings.taylor && taylor.active(batches),
            blo: &blo,
            bhi: &bhi,
        };
        batches += 1;
        let depths: Vec<u32> = batch.iter().map(|n| n.depth).collect();
        let results: Vec<Expansion> = if workers.len() == 1 {
            let w = &mut workers[0];
            batch
                .into_iter()
                .enumerate()
                .map(|(i, n)| expand(&ctx, w, n, base + i as u64))
                .collect()
        } else {
            // Boxes are handed out one at a time to whichever worker is
            // free (their costs differ by tens of times: a Taylor model or
            // none); each expansion depends only on its box and index, and
            // the results are put back in the batch's order.
            let next = AtomicUsize::new(0);
            let slots: Vec<Mutex<Option<Node>>> =
                batch.into_iter().map(|n| Mutex::new(Some(n))).collect();
            let run = |workers: &mut [Worker]| -> Vec<Vec<(usize, Expansion)>> {
                workers
                    .par_iter_mut()
                    .map(|w| {
                        let mut done = Vec::new();
                        loop {
                            let i = next.fetch_add(1, AtomicOrdering::Relaxed);
                            let Some(slot) = slots.get(i) else {
                                break;
                            };
                            let n = slot
                                .lock()
                                .expect("no expansion panics")
                                .take()
                                .expect("every box is taken once");
                            done.push((i, expand(&ctx, w, n, base + i as u64)));
                        }
                        done
                    })
                    .collect()
            };
            let out = match &pool {
                Some(p) => p.install(|| run(&mut workers)),
                None => run(&mut workers),
            };
            let mut done: Vec<(usize, Expansion)> = out.into_iter().flatten().collect();
            done.sort_by_key(|&(i, _)| i);
            done.into_iter().map(|(_, e)| e).collect()
        };
        // Merge in order.
        for (res, depth) in results.into_iter().zip(depths) {
            match res {
                Expansion::Unexpanded(n) => heap.push(n),
                Expansion::Refined(n, cut, hit) => {
                    stats.nodes_refined += 1;
                    taylor.tries += 1;
                    taylor.hits += hit as u64;
                    close(&mut closed_lb, cut, ub);
                    if n.lb >= pruning_threshold(ub, gap) {
                        stats.nodes_pruned += 1;
                        close(&mut closed_lb, n.lb, ub);
                    } else {
                        heap.push(n);
                    }
                }
                Expansion::Leaf(lb) => {
                    stats.nodes_expanded += 1;
                    closed_lb = closed_lb.min(lb);
                }
                Expansion::Split {
                    children,
                    discarded,
                    candidates,
                    local,
                    cut,
                    taylor: (tries, hits),
                } => {
                    taylor.tries += tries as u64;
                    taylor.hits += hits as u64;
                    close(&mut closed_lb, cut, ub);
                    stats.nodes_expanded += 1;
                    stats.nodes_discarded += discarded;
                    stats.local_solves += local as u64;
                    for (j, x) in candidates {
                        let (j, x) = into_box(&mut obj, &blo, &bhi, j, &x);
                        if offer(j, &x, &mut ub, &mut xbest) {
                            best_time = t0.elapsed();
                        }
                    }
                    let threshold = pruning_threshold(ub, gap);
                    for (lb, data, hint) in children {
                        stats.nodes_created += 1;
                        if lb >= threshold {
                            // Within the gap target of the incumbent: its
                            // bound still counts towards the proven bound.
                            stats.nodes_pruned += 1;
                            close(&mut closed_lb, lb, ub);
                            continue;
                        }
                        stats.max_depth = stats.max_depth.max(depth + 1);
                        heap.push(Node {
                            lb,
                            id: next_id,
                            depth: depth + 1,
                            hint,
                            refined: false,
                            data,
                        });
                        next_id += 1;
                    }
                }
            }
        }
        stats.max_open = stats.max_open.max(heap.len() as u64);
    };
    let objective = obj.value(&xbest, Parametrization::Controls);
    let lower_bound = global_lb(&heap, closed_lb, objective);
    record(
        &mut history,
        stats.nodes_expanded,
        lower_bound,
        objective,
        true,
    );
    let gap_found = relative_gap(objective, lower_bound);
    // `optimal` only with the gap target met (the incumbent's `J` is
    // evaluated again above; it is the same number).
    let status = if status == GlobalStatus::Optimal && (gap_found > gap || gap_found.is_nan()) {
        GlobalStatus::ResolutionLimit
    } else {
        status
    };
    stats.time_to_first_incumbent = first_inc.unwrap_or_default();
    stats.time_to_best_incumbent = best_time;
    stats.time = t0.elapsed();
    stats.history = history;
    Ok(GlobalResult {
        gap: gap_found,
        x: xbest,
        objective,
        lower_bound,
        status,
        stats,
        bytes_per_node,
    })
}

#[cfg(test)]
mod tests;
