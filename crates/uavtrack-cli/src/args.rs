//! Arguments shared by several commands and their validation.

use anyhow::Context;
use std::path::PathBuf;
use std::time::Duration;
use uavtrack::limits::{MAX_HORIZON, MAX_RUNS, MAX_STEPS};
use uavtrack::planner::PlannerOptions;
use uavtrack::{InputError, Plan, PlannerSettings, Scenario};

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
    /// Override the scenario's horizon H (steps, 1 to 1000).
    #[arg(long, value_name = "H")]
    pub horizon: Option<u64>,
}

impl ScenarioArgs {
    /// Loads and validates the scenario.
    pub fn load(&self) -> anyhow::Result<Scenario> {
        if let Some(h) = self.horizon {
            check_flag("--horizon", h, MAX_HORIZON as u64)?;
        }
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
            Some(h) => Ok(scenario.with_horizon(h as usize).context("--horizon")?),
            None => Ok(scenario),
        }
    }
}

/// Reads a text file; failure is bad input naming the file.
///
/// A file larger than the largest input the parsers accept
/// (`scenario::limits::MAX_PLAN_BYTES`) is refused before it is read.
pub fn read_text(path: &std::path::Path, what: &str) -> anyhow::Result<String> {
    let max = uavtrack::scenario::limits::MAX_PLAN_BYTES as u64;
    if let Ok(meta) = std::fs::metadata(path)
        && meta.is_file()
        && meta.len() > max
    {
        return Err(BadInput::new(format!(
            "{what} file {}: {} bytes, more than the {max} bytes any input may have",
            path.display(),
            meta.len()
        ))
        .into());
    }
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

/// Checks a size flag: `1 <= value <= max`, else bad input naming the
/// flag and the limit.
pub fn check_flag(flag: &str, value: u64, max: u64) -> anyhow::Result<()> {
    if value == 0 {
        return Err(BadInput::new(format!("{flag}: must be >= 1, got 0")).into());
    }
    if value > max {
        return Err(BadInput::new(format!("{flag}: must be at most {max}, got {value}")).into());
    }
    Ok(())
}

/// What the planner of the closed loop is blind to (`--blind`,
/// `--blind-to`; spec §9, §10). The truth keeps everything either way.
#[derive(Debug, Clone, clap::Args)]
pub struct BlindArgs {
    /// Plan blind to the environment: the planner is given the scenario
    /// without wind, obstacles or separation, while the truth (the UAVs'
    /// motion in the wind, occlusion, clearance and separation margins)
    /// keeps them. The same as `--blind-to environment`.
    #[arg(long, conflicts_with = "blind_to")]
    pub blind: bool,
    /// Plan blind to: `environment` (as `--blind`), `sensing` (the planner
    /// is given the scenario without sensing limits: unlimited footprints,
    /// detection probability 1, while the scans keep their footprints,
    /// missed detections and false alarms; spec §10) or `all` (both).
    #[arg(long, value_name = "WHAT", value_parser = ["environment", "sensing", "all"])]
    pub blind_to: Option<String>,
}

impl BlindArgs {
    /// The planner's view of the problem.
    pub fn view(&self) -> uavtrack::sim::PlannerView {
        use uavtrack::sim::PlannerView;
        match self.blind_to.as_deref() {
            Some(w) => PlannerView::blind_to(w).unwrap_or(PlannerView::Aware),
            None => PlannerView::blind_if(self.blind),
        }
    }
}

/// Checks `--steps` (closed-loop steps per run).
pub fn check_steps(steps: u64) -> anyhow::Result<usize> {
    check_flag("--steps", steps, MAX_STEPS as u64)?;
    Ok(steps as usize)
}

/// Checks `--runs` (Monte Carlo runs).
pub fn check_runs(runs: u64) -> anyhow::Result<usize> {
    check_flag("--runs", runs, MAX_RUNS as u64)?;
    Ok(runs as usize)
}

/// Solver selection and options (shared by `plan`, `simulate`, `montecarlo`).
///
/// The defaults of the per-solver options are the library's (each
/// solver's settings struct); a flag given overrides them.
#[derive(Debug, Clone, clap::Args)]
pub struct PlannerArgs {
    /// Solver: local, multistart, tree, prune-a, prune-b, beam, hybrid.
    #[arg(long, default_value = "multistart", value_name = "NAME")]
    pub solver: String,
    /// Local algorithm of the continuous solvers: pqn (projected quasi-Newton),
    /// panoc (OpEn), box (plain control box, a baseline).
    #[arg(long, default_value = "pqn", value_name = "NAME")]
    pub algorithm: String,
    /// Number of starts of the multi-start solver (default 10; at most
    /// 1000000).
    #[arg(long, value_name = "N")]
    pub starts: Option<u64>,
    /// Master seed of every random number.
    #[arg(long, default_value_t = 1, value_name = "S")]
    pub seed: u64,
    /// Nodes kept per depth of prune-a, prune-b, beam (default 10; at most
    /// 10000000).
    #[arg(long, value_name = "K")]
    pub k: Option<u64>,
    /// Weight w of PrunMethod-B (in [0, 1]; default 0.5).
    #[arg(long, value_name = "W")]
    pub weight: Option<f64>,
    /// Node budget of the tree solvers (default 50000000; at most 1e12).
    #[arg(long, value_name = "NODES")]
    pub node_budget: Option<u64>,
    /// Exact method of `tree`: bnb (branch-and-bound), best-first, enumerate.
    #[arg(long, default_value = "bnb", value_name = "NAME")]
    pub tree_method: String,
    /// Discrete leaves refined by `hybrid` (default 5; at most 10000).
    /// `--seeds` is an old name of this flag.
    #[arg(long = "hybrid-leaves", alias = "seeds", value_name = "L")]
    pub hybrid_leaves: Option<u64>,
    /// Best starts of a `multistart` call polished on a finer smoothing
    /// stage and the exact visibility, with occluders or footprints (0 to
    /// 1000000). Default: 2 for a one-shot `plan` (without `--plan`), 0
    /// for a call given a warm plan (`--plan`) and at every step of a
    /// closed loop (`simulate`, `montecarlo`); the flag sets every call's.
    #[arg(long, value_name = "N")]
    pub polished_starts: Option<u64>,
    /// Target relative gap of `global`, (objective - lower_bound) /
    /// objective, in [0, 1) (default 1e-4).
    #[arg(long, value_name = "G")]
    pub gap: Option<f64>,
    /// Wall-clock limit of each planning call, in seconds (finite, > 0).
    /// On expiry the solver returns its best plan so far with status
    /// time_limit.
    #[arg(long, value_name = "SECONDS")]
    pub time_limit: Option<f64>,
}

impl PlannerArgs {
    /// The options as the library's [`PlannerOptions`].
    pub fn options(&self) -> PlannerOptions {
        PlannerOptions {
            algorithm: Some(self.algorithm.clone()),
            starts: self.starts,
            seed: Some(self.seed),
            k: self.k,
            weight: self.weight,
            node_budget: self.node_budget,
            tree_method: Some(self.tree_method.clone()),
            hybrid_leaves: self.hybrid_leaves,
            polished_starts: self.polished_starts,
            gap: self.gap,
            time_limit: self.time_limit,
        }
    }

    /// The checked `--time-limit`.
    pub fn time_limit(&self) -> anyhow::Result<Option<Duration>> {
        Ok(self.options().checked_time_limit_with(&flag_name)?)
    }

    /// The checked settings of the solver of `--solver`.
    pub fn settings(&self) -> anyhow::Result<PlannerSettings> {
        self.settings_for(&self.solver)
    }

    /// The checked settings of the solver `name` with the other options of
    /// these arguments (errors name the flag).
    pub fn settings_for(&self, name: &str) -> anyhow::Result<PlannerSettings> {
        Ok(self.options().settings_with(name, &flag_name)?)
    }
}

/// The flag of a library option name (`node_budget` → `--node-budget`).
fn flag_name(option: &str) -> String {
    format!("--{}", option.replace('_', "-"))
}
