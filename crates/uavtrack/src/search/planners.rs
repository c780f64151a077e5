//! The tree solvers as [`Planner`]s: `tree`, `prune-a`, `prune-b`, `beam`
//! (and `hybrid`, [`super::hybrid::HybridPlanner`]).

use super::SearchResult;
use super::beam::{self, BeamSettings};
use super::exact::{self, ExactSettings};
pub use super::hybrid::HybridPlanner;
use super::prune::{self, PruneRule, PruneSettings};
use super::tree::ActionTree;
use crate::error::Result;
use crate::plan::Plan;
use crate::planner::{PlanOutcome, Planner};
use crate::problem::Problem;
use serde_json::json;
use std::time::{Duration, Instant};

/// Builds the tree of `problem`, timing it.
fn tree_of(problem: &Problem) -> Result<(ActionTree, Duration)> {
    let t0 = Instant::now();
    let tree = ActionTree::new(problem)?;
    Ok((tree, t0.elapsed()))
}

/// The outcome of a search (`setup` is added to the pre-computation time).
pub(crate) fn outcome(
    solver: &str,
    tree: &ActionTree,
    r: SearchResult,
    setup: Duration,
) -> PlanOutcome {
    PlanOutcome {
        solver: solver.into(),
        plan: tree.plan_of(&r.actions),
        objective: r.objective,
        status: r.status,
        iterations: r.stats.nodes_expanded.min(usize::MAX as u64) as usize,
        evaluations: r.stats.leaves.min(usize::MAX as u64) as usize,
        precompute_time: r.precompute_time + setup,
        solve_time: r.solve_time,
        details: {
            let mut d = r.details();
            d.insert(
                "precompute_time_s".into(),
                json!((r.precompute_time + setup).as_secs_f64()),
            );
            d
        },
    }
}

/// `tree`: the exact optimum of the discretised problem (branch-and-bound
/// by default, or full enumeration).
#[derive(Debug, Clone, Default)]
pub struct TreePlanner {
    /// Search settings.
    pub settings: ExactSettings,
}

impl Planner for TreePlanner {
    fn name(&self) -> String {
        "tree".into()
    }

    fn plan(&self, problem: &Problem, _warm: Option<&Plan>) -> Result<PlanOutcome> {
        let (tree, setup) = tree_of(problem)?;
        let r = exact::solve(&tree, &self.settings)?;
        Ok(outcome("tree", &tree, r, setup))
    }
}

/// `prune-a` / `prune-b`: the seed's pruning rules.
#[derive(Debug, Clone, Default)]
pub struct PrunePlanner {
    /// Pruning settings.
    pub settings: PruneSettings,
}

impl Planner for PrunePlanner {
    fn name(&self) -> String {
        self.settings.rule.name().into()
    }

    fn plan(&self, problem: &Problem, _warm: Option<&Plan>) -> Result<PlanOutcome> {
        let (tree, setup) = tree_of(problem)?;
        let r = prune::solve(&tree, &self.settings)?;
        let mut out = outcome(self.settings.rule.name(), &tree, r, setup);
        out.details.insert("k".into(), json!(self.settings.k));
        if let PruneRule::B { weight } = self.settings.rule {
            out.details.insert("weight".into(), json!(weight));
        }
        Ok(out)
    }
}

/// `beam`: `K` nodes per depth ranked by true cost plus lower bound.
#[derive(Debug, Clone, Default)]
pub struct BeamPlanner {
    /// Beam settings.
    pub settings: BeamSettings,
}

impl Planner for BeamPlanner {
    fn name(&self) -> String {
        "beam".into()
    }

    fn plan(&self, problem: &Problem, _warm: Option<&Plan>) -> Result<PlanOutcome> {
        let (tree, setup) = tree_of(problem)?;
        let r = beam::solve(&tree, &self.settings)?;
        let mut out = outcome("beam", &tree, r, setup);
        out.details.insert("k".into(), json!(self.settings.k));
        Ok(out)
    }
}
