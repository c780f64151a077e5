//! Typed settings of every planner and the registry that builds them.

use super::Planner;
use crate::error::InputError;
use crate::search::beam::{BeamPlanner, BeamSettings};
use crate::search::exact::{ExactSettings, TreePlanner};
use crate::search::hybrid::{HybridPlanner, HybridSettings};
use crate::search::prune::{PrunePlanner, PruneRule, PruneSettings};
use crate::solver::global::{GlobalPlanner, GlobalSettings};
use crate::solver::{
    Algorithm, LocalPlanner, LocalSettings, MultistartPlanner, MultistartSettings,
};
use std::time::Duration;

/// Names of every solver the registry knows, in the order of
/// [`PlannerSettings`]' variants.
pub const SOLVERS: &[&str] = &[
    "local",
    "multistart",
    "tree",
    "prune-a",
    "prune-b",
    "beam",
    "hybrid",
    "global",
];

/// The settings of one planner: one variant per solver, each holding that
/// solver's settings struct (whose `Default` defines its defaults, once).
/// Every settings struct has a `time_limit` (wall clock per planning call,
/// default none), reached for any variant through
/// [`PlannerSettings::time_limit`] / [`PlannerSettings::with_time_limit`].
///
/// A new solver adds a variant here and an arm to each `match` of this
/// file (see the [module docs](super)).
#[derive(Debug, Clone, PartialEq)]
pub enum PlannerSettings {
    /// `local`: one local solve from the warm plan or the zero plan.
    Local(LocalSettings),
    /// `multistart`: local solves from the warm plan and seeded random starts.
    Multistart(MultistartSettings),
    /// `tree`: the exact optimum of the discretised problem.
    Tree(ExactSettings),
    /// `prune-a` / `prune-b` (by [`PruneSettings::rule`]).
    Prune(PruneSettings),
    /// `beam`: `K` nodes per depth ranked by cost plus lower bound.
    Beam(BeamSettings),
    /// `hybrid`: discrete search, then local refinement of its best leaves.
    Hybrid(HybridSettings),
    /// `global`: certified global optimum of the continuous problem.
    Global(GlobalSettings),
}

impl PlannerSettings {
    /// The default settings of the solver called `name` (one of [`SOLVERS`]).
    pub fn default_for(name: &str) -> Result<Self, InputError> {
        Ok(match name {
            "local" => PlannerSettings::Local(LocalSettings::default()),
            "multistart" => PlannerSettings::Multistart(MultistartSettings::default()),
            "tree" => PlannerSettings::Tree(ExactSettings::default()),
            "prune-a" => PlannerSettings::Prune(PruneSettings::default()),
            "prune-b" => PlannerSettings::Prune(PruneSettings {
                rule: PruneRule::B {
                    weight: PruneRule::DEFAULT_WEIGHT,
                },
                ..PruneSettings::default()
            }),
            "beam" => PlannerSettings::Beam(BeamSettings::default()),
            "hybrid" => PlannerSettings::Hybrid(HybridSettings::default()),
            "global" => PlannerSettings::Global(GlobalSettings::default()),
            other => {
                return Err(InputError::new(
                    "solver",
                    format!(
                        "unknown solver '{other}'; available: {}",
                        SOLVERS.join(", ")
                    ),
                ));
            }
        })
    }

    /// The solver's name (one of [`SOLVERS`]).
    pub fn name(&self) -> &'static str {
        match self {
            PlannerSettings::Local(_) => "local",
            PlannerSettings::Multistart(_) => "multistart",
            PlannerSettings::Tree(_) => "tree",
            PlannerSettings::Prune(s) => s.rule.name(),
            PlannerSettings::Beam(_) => "beam",
            PlannerSettings::Hybrid(_) => "hybrid",
            PlannerSettings::Global(_) => "global",
        }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), InputError> {
        match self {
            PlannerSettings::Local(s) => s.validate(),
            PlannerSettings::Multistart(s) => s.validate(),
            PlannerSettings::Tree(s) => s.validate(),
            PlannerSettings::Prune(s) => s.validate(),
            PlannerSettings::Beam(s) => s.validate(),
            PlannerSettings::Hybrid(s) => s.validate(),
            PlannerSettings::Global(s) => s.validate(),
        }
    }

    /// Builds the planner (after [`PlannerSettings::validate`]).
    pub fn build(&self) -> Result<Box<dyn Planner>, InputError> {
        self.validate()?;
        let planner: Box<dyn Planner> = match self {
            PlannerSettings::Local(s) => Box::new(LocalPlanner::new(s.clone())),
            PlannerSettings::Multistart(s) => Box::new(MultistartPlanner::new(s.clone())),
            PlannerSettings::Tree(s) => Box::new(TreePlanner::new(s.clone())),
            PlannerSettings::Prune(s) => Box::new(PrunePlanner::new(s.clone())),
            PlannerSettings::Beam(s) => Box::new(BeamPlanner::new(s.clone())),
            PlannerSettings::Hybrid(s) => Box::new(HybridPlanner::new(s.clone())),
            PlannerSettings::Global(s) => Box::new(GlobalPlanner::new(s.clone())),
        };
        Ok(Box::new(super::snapped::Snapped(planner)))
    }

    /// The time limit of one planning call.
    pub fn time_limit(&self) -> Option<Duration> {
        match self {
            PlannerSettings::Local(s) => s.time_limit,
            PlannerSettings::Multistart(s) => s.time_limit,
            PlannerSettings::Tree(s) => s.time_limit,
            PlannerSettings::Prune(s) => s.time_limit,
            PlannerSettings::Beam(s) => s.time_limit,
            PlannerSettings::Hybrid(s) => s.time_limit,
            PlannerSettings::Global(s) => s.time_limit,
        }
    }

    /// Sets the time limit of one planning call.
    pub fn with_time_limit(mut self, limit: Option<Duration>) -> Self {
        match &mut self {
            PlannerSettings::Local(s) => s.time_limit = limit,
            PlannerSettings::Multistart(s) => s.time_limit = limit,
            PlannerSettings::Tree(s) => s.time_limit = limit,
            PlannerSettings::Prune(s) => s.time_limit = limit,
            PlannerSettings::Beam(s) => s.time_limit = limit,
            PlannerSettings::Hybrid(s) => s.time_limit = limit,
            PlannerSettings::Global(s) => s.time_limit = limit,
        }
        self
    }

    /// Sets the local algorithm of the solvers that have one (`local`,
    /// `multistart`, `hybrid`); the others are returned unchanged. The
    /// `with_*` setters below work the same way: they let a caller apply
    /// common options to whichever solver was chosen by name.
    pub fn with_algorithm(mut self, algorithm: Algorithm) -> Self {
        match &mut self {
            PlannerSettings::Local(s) => s.algorithm = algorithm,
            PlannerSettings::Multistart(s) => s.local.algorithm = algorithm,
            PlannerSettings::Hybrid(s) => s.local.algorithm = algorithm,
            PlannerSettings::Global(s) => s.local.algorithm = algorithm,
            _ => {}
        }
        self
    }

    /// Sets the seed of the random starts (`multistart`, the root
    /// multi-start of `global`).
    pub fn with_seed(mut self, seed: u64) -> Self {
        match &mut self {
            PlannerSettings::Multistart(s) => s.seed = seed,
            PlannerSettings::Global(s) => s.seed = seed,
            _ => {}
        }
        self
    }

    /// Sets the number of starts (`multistart`, the root multi-start of
    /// `global`).
    pub fn with_starts(mut self, starts: usize) -> Self {
        match &mut self {
            PlannerSettings::Multistart(s) => s.starts = starts,
            PlannerSettings::Global(s) => s.root_starts = starts,
            _ => {}
        }
        self
    }

    /// Sets the relative gap target (`global`).
    pub fn with_gap(mut self, gap: f64) -> Self {
        if let PlannerSettings::Global(s) = &mut self {
            s.gap = gap;
        }
        self
    }

    /// Sets `K`, the nodes kept per depth (`prune-a`, `prune-b`, `beam`).
    pub fn with_k(mut self, k: usize) -> Self {
        match &mut self {
            PlannerSettings::Prune(s) => s.k = k,
            PlannerSettings::Beam(s) => s.k = k,
            _ => {}
        }
        self
    }

    /// Sets the weight `w` of PrunMethod-B (`prune-b`).
    pub fn with_weight(mut self, weight: f64) -> Self {
        if let PlannerSettings::Prune(s) = &mut self
            && let PruneRule::B { weight: w } = &mut s.rule
        {
            *w = weight;
        }
        self
    }

    /// Sets the node budget of the tree solvers (`tree`, `prune-a`,
    /// `prune-b`, `beam`, and the discrete search of `hybrid`).
    pub fn with_node_budget(mut self, budget: u64) -> Self {
        match &mut self {
            PlannerSettings::Tree(s) => s.node_budget = budget,
            PlannerSettings::Prune(s) => s.node_budget = budget,
            PlannerSettings::Beam(s) => s.node_budget = budget,
            PlannerSettings::Hybrid(s) => s.exact.node_budget = budget,
            PlannerSettings::Global(s) => s.node_budget = budget,
            _ => {}
        }
        self
    }
}
