//! Planner registry: builds any [`Planner`] from a [`PlannerConfig`], so the
//! CLI, the closed loop and the experiments select solvers by name.

use crate::error::InputError;
use crate::planner::Planner;

/// Every option a planner may take; each planner reads the ones it needs.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerConfig {
    /// Solver name: `local`, `multistart`, `tree`, `prune-a`, `prune-b`,
    /// `beam`, `hybrid`, `global`.
    pub solver: String,
    /// Local algorithm name (`panoc`, ...).
    pub algorithm: String,
    /// Number of starts of the multi-start solver.
    pub starts: usize,
    /// Master seed of every random number.
    pub seed: u64,
    /// Nodes kept per depth (pruning, beam).
    pub k: usize,
    /// Weight `w` of PrunMethod-B.
    pub weight: f64,
    /// Node budget of the tree solvers: the full tree of `tree` with
    /// `tree_method = "enumerate"` (default 50 M nodes), the children generated
    /// by `prune-a`/`prune-b`, the width of `beam`.
    pub node_budget: u64,
    /// Exact method of the `tree` solver: `bnb` (branch-and-bound, the
    /// default), `best-first` or `enumerate` (every node of the full tree).
    pub tree_method: String,
    /// Discrete leaves refined by the `hybrid` solver (its `L`).
    pub hybrid_seeds: usize,
    /// Target relative gap of the `global` solver.
    pub gap: f64,
    /// Wall-clock limit (s) of the `global` solver's search.
    pub time_limit: Option<f64>,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            solver: "multistart".into(),
            algorithm: "pqn".into(),
            starts: 10,
            seed: 1,
            k: 10,
            weight: 0.5,
            node_budget: 50_000_000,
            tree_method: "bnb".into(),
            hybrid_seeds: 5,
            gap: 1e-4,
            time_limit: None,
        }
    }
}

/// Names of every solver [`build`] knows.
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

/// Builds the planner named by `cfg.solver`.
pub fn build(cfg: &PlannerConfig) -> Result<Box<dyn Planner>, InputError> {
    #[allow(clippy::match_single_binding)]
    match cfg.solver.as_str() {
        "local" => {
            let settings = crate::solver::LocalSettings {
                algorithm: cfg.algorithm.parse()?,
                ..Default::default()
            };
            settings.validate()?;
            Ok(Box::new(crate::solver::LocalPlanner { settings }))
        }
        "multistart" => {
            let settings = crate::solver::MultistartSettings {
                local: crate::solver::LocalSettings {
                    algorithm: cfg.algorithm.parse()?,
                    ..Default::default()
                },
                starts: cfg.starts,
                seed: cfg.seed,
                threads: 0,
            };
            settings.validate()?;
            Ok(Box::new(crate::solver::MultistartPlanner { settings }))
        }
        "tree" => {
            let method = crate::search::exact::ExactMethod::from_name(&cfg.tree_method)
                .ok_or_else(|| {
                    InputError::new(
                        "tree_method",
                        format!(
                            "unknown tree method '{}'; available: bnb, enumerate, best-first",
                            cfg.tree_method
                        ),
                    )
                })?;
            let settings = crate::search::exact::ExactSettings {
                method,
                node_budget: cfg.node_budget,
                ..Default::default()
            };
            settings.validate()?;
            Ok(Box::new(crate::search::planners::TreePlanner { settings }))
        }
        "prune-a" | "prune-b" => {
            let rule = if cfg.solver == "prune-a" {
                crate::search::prune::PruneRule::A
            } else {
                crate::search::prune::PruneRule::B { weight: cfg.weight }
            };
            let settings = crate::search::prune::PruneSettings {
                rule,
                k: cfg.k,
                node_budget: cfg.node_budget,
            };
            settings.validate()?;
            Ok(Box::new(crate::search::planners::PrunePlanner { settings }))
        }
        "beam" => {
            let settings = crate::search::beam::BeamSettings {
                k: cfg.k,
                node_budget: cfg.node_budget,
            };
            settings.validate()?;
            Ok(Box::new(crate::search::planners::BeamPlanner { settings }))
        }
        "hybrid" => {
            let settings = crate::search::hybrid::HybridSettings {
                seeds: cfg.hybrid_seeds,
                local: crate::solver::LocalSettings {
                    algorithm: cfg.algorithm.parse()?,
                    ..Default::default()
                },
                ..Default::default()
            };
            settings.validate()?;
            Ok(Box::new(crate::search::planners::HybridPlanner {
                settings,
            }))
        }
        "global" => {
            let time_limit = match cfg.time_limit {
                Some(t) if t.is_finite() && t > 0.0 => Some(std::time::Duration::from_secs_f64(t)),
                Some(t) => {
                    return Err(InputError::new(
                        "time_limit",
                        format!("must be finite and > 0, got {t}"),
                    ));
                }
                None => None,
            };
            let settings = crate::solver::global::GlobalSettings {
                gap: cfg.gap,
                time_limit,
                seed: cfg.seed,
                root_starts: cfg.starts,
                local: crate::solver::LocalSettings {
                    algorithm: cfg.algorithm.parse()?,
                    ..Default::default()
                },
                ..Default::default()
            };
            settings.validate()?;
            Ok(Box::new(crate::solver::global::GlobalPlanner { settings }))
        }
        other => Err(InputError::new(
            "solver",
            format!(
                "unknown solver '{other}'; available: {}",
                SOLVERS.join(", ")
            ),
        )),
    }
}
