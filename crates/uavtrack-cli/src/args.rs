//! Arguments shared by several commands and their validation.

use anyhow::Context;
use std::path::PathBuf;
use uavtrack::planners::PlannerConfig;
use uavtrack::{InputError, Plan, Scenario};

/// Bad input found by the CLI itself (unreadable file, bad flag value).
/// Exit status 2.
#[derive(Debug)]
pub struct BadInput(pub String);

impl BadInput {
    /// New error with `msg`.
    pub fn new(msg: impl Into<String>) -> Self {
        Self(msg.into())
    }
}

impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadInput {}

/// Whether the error (anywhere in its chain) is bad user input.
pub fn is_bad_input(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.is::<BadInput>()
            || c.is::<InputError>()
            || matches!(
                c.downcast_ref::<uavtrack::Error>(),
                Some(uavtrack::Error::Input(_))
            )
    })
}

/// Which scenario to use: a file, a preset, or the embedded default `paper`.
#[derive(Debug, Clone, clap::Args)]
pub struct ScenarioArgs {
    /// Scenario file (TOML, spec §6).
    #[arg(long, value_name = "FILE", conflicts_with = "preset")]
    pub scenario: Option<PathBuf>,
    /// Built-in scenario (see `uavtrack preset`); default `paper`.
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    /// Override the scenario's horizon H (steps).
    #[arg(long, value_name = "H")]
    pub horizon: Option<usize>,
}

impl ScenarioArgs {
    /// Loads and validates the scenario.
    pub fn load(&self) -> anyhow::Result<Scenario> {
        let scenario = match (&self.scenario, &self.preset) {
            (Some(path), _) => {
                let text = read_text(path, "scenario")?;
                Scenario::from_toml_str(&text)
                    .with_context(|| format!("scenario {}", path.display()))?
            }
            (None, Some(name)) => Scenario::preset(name)?,
            (None, None) => Scenario::preset("paper")?,
        };
        match self.horizon {
            Some(h) => Ok(scenario.with_horizon(h).context("--horizon")?),
            None => Ok(scenario),
        }
    }
}

/// Reads a text file; failure is bad input naming the file.
pub fn read_text(path: &std::path::Path, what: &str) -> anyhow::Result<String> {
    std::fs::read_to_string(path).map_err(|e| {
        BadInput::new(format!("cannot read {what} file {}: {e}", path.display())).into()
    })
}

/// Reads and validates a plan file against the scenario's problem.
pub fn load_plan(path: &std::path::Path, scenario: &Scenario) -> anyhow::Result<Plan> {
    let text = read_text(path, "plan")?;
    let plan = Plan::from_json_str(&text).with_context(|| format!("plan {}", path.display()))?;
    plan.validate(&scenario.problem)
        .with_context(|| format!("plan {}", path.display()))?;
    Ok(plan)
}

/// Solver selection and options (shared by `plan`, `simulate`, `montecarlo`).
#[derive(Debug, Clone, clap::Args)]
pub struct PlannerArgs {
    /// Solver: local, multistart, tree, prune-a, prune-b, beam, hybrid, global.
    #[arg(long, default_value = "multistart", value_name = "NAME")]
    pub solver: String,
    /// Local algorithm of the continuous solvers: pqn (projected quasi-Newton),
    /// panoc (OpEn), box (plain control box, a baseline).
    #[arg(long, default_value = "pqn", value_name = "NAME")]
    pub algorithm: String,
    /// Number of starts of the multi-start solver.
    #[arg(long, default_value_t = 10, value_name = "N")]
    pub starts: usize,
    /// Master seed of every random number.
    #[arg(long, default_value_t = 1, value_name = "S")]
    pub seed: u64,
    /// Nodes kept per depth (prune-a, prune-b, beam).
    #[arg(long, default_value_t = 10, value_name = "K")]
    pub k: usize,
    /// Weight w of PrunMethod-B (in [0, 1]).
    #[arg(long, default_value_t = 0.5, value_name = "W")]
    pub weight: f64,
    /// Largest full tree (nodes) the enumeration accepts.
    #[arg(long, value_name = "NODES")]
    pub node_budget: Option<u64>,
    /// Exact method of `tree`: bnb (branch-and-bound), best-first, enumerate.
    #[arg(long, default_value = "bnb", value_name = "NAME")]
    pub tree_method: String,
    /// Discrete leaves refined by `hybrid`.
    #[arg(long, default_value_t = 5, value_name = "L")]
    pub seeds: usize,
    /// Target relative gap of `global` ((objective - lower_bound) / objective).
    #[arg(long, default_value_t = 1e-4, value_name = "G")]
    pub gap: f64,
    /// Wall-clock limit of one planning call (s); honoured by `global`.
    #[arg(long, value_name = "SECONDS")]
    pub time_limit: Option<f64>,
}

impl PlannerArgs {
    /// The checked planner configuration.
    pub fn config(&self) -> anyhow::Result<PlannerConfig> {
        if self.starts == 0 {
            return Err(BadInput::new("--starts: must be >= 1, got 0").into());
        }
        if self.seeds == 0 {
            return Err(BadInput::new("--seeds: must be >= 1, got 0").into());
        }
        if self.k == 0 {
            return Err(BadInput::new("--k: must be >= 1, got 0").into());
        }
        if !(0.0..=1.0).contains(&self.weight) {
            return Err(
                BadInput::new(format!("--weight: must be in [0, 1], got {}", self.weight)).into(),
            );
        }
        if !(self.gap.is_finite() && (0.0..1.0).contains(&self.gap)) {
            return Err(
                BadInput::new(format!("--gap: must be in [0, 1), got {}", self.gap)).into(),
            );
        }
        if let Some(t) = self.time_limit {
            if !(t.is_finite() && t > 0.0) {
                return Err(
                    BadInput::new(format!("--time-limit: must be > 0 seconds, got {t}")).into(),
                );
            }
        }
        let mut cfg = PlannerConfig {
            solver: self.solver.clone(),
            algorithm: self.algorithm.clone(),
            starts: self.starts,
            seed: self.seed,
            k: self.k,
            weight: self.weight,
            tree_method: self.tree_method.clone(),
            hybrid_seeds: self.seeds,
            gap: self.gap,
            time_limit: self.time_limit,
            ..PlannerConfig::default()
        };
        if let Some(b) = self.node_budget {
            cfg.node_budget = b;
        }
        Ok(cfg)
    }
}
