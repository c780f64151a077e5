//! The seed paper's experiments, and the resolution study it proposes, run
//! from one call ([`reproduce`]), each written as CSV + PNG + SVG, with a
//! self-contained Markdown report (`report.md`) stating for every figure
//! and table what the paper found and what this run found. Every number of
//! the report is computed by the run; only the paper's own numbers are
//! quoted text.
//!
//! * [`local`] — Figs. 1–3 and Table I: local solvers from random initial
//!   plans, multi-start, and the best objective against the number of starts;
//! * [`closed`] — Figs. 4–5: the receding-horizon loop and its Monte Carlo
//!   CDFs;
//! * [`discrete`] — Figs. 7–8: the full tree and the two pruning methods;
//! * [`resolution`] — beyond the paper: finer bank and acceleration levels
//!   against the continuous solvers, open and closed loop;
//! * [`global`] — the certified global optimum against the multi-start;
//! * [`environment`] — beyond the paper: obstacles, occlusion and wind on
//!   `urban`, an environment-aware planner against the same planner blind;
//! * [`camera`] — beyond the paper: a forward-looking footprint, missed
//!   detections and clutter on `camera`, a footprint-aware planner against
//!   the same planner blind, and the mean error on `paper` as `Pd` falls.

pub mod camera;
pub mod closed;
pub mod discrete;
pub mod environment;
pub mod global;
pub mod local;
pub mod report;
pub mod resolution;

use crate::ReportError;
use crate::resume::{DirLock, Manifest, sha256_hex};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use uavtrack::PlannerSettings;
use uavtrack::planner::SOLVERS;
use uavtrack::search::DEFAULT_NODE_BUDGET;
use uavtrack::solver::MultistartSettings;
use uavtrack::{
    InputError, NboObjective, Parametrization, Plan, Planner, Problem, Scenario, SolveStatus,
};

/// Names of the experiments, in report order.
pub const EXPERIMENTS: &[&str] = &[
    "local",
    "closed",
    "discrete",
    "resolution",
    "global",
    "environment",
    "camera",
];

/// Sizes of every experiment. [`ReproduceConfig::full`] are the paper's
/// sizes; [`ReproduceConfig::quick`] shrinks them to run in well under a
/// minute.
#[derive(Debug, Clone, PartialEq)]
pub struct ReproduceConfig {
    /// Master seed of every random number (default 1).
    pub seed: u64,
    /// Whether these are the `--quick` sizes (stated in the report).
    pub quick: bool,
    /// Random initial plans of Figs. 1–3 (paper: 50).
    pub inits: usize,
    /// The local algorithms compared in Figs. 1–3 and 5 (the first is the
    /// local planner of Fig. 4; default: `box`, the plain projected
    /// quasi-Newton on the control box, then `pqn` and `panoc`).
    pub local_algorithms: Vec<String>,
    /// Local algorithm of the multi-start, hybrid and reference solves
    /// (default `pqn`).
    pub algorithm: String,
    /// Starts of the multi-start solver wherever it is used (paper: 10).
    pub starts: usize,
    /// Numbers of starts of Table I (paper: 1, 3, 5, 10, 20).
    pub table_starts: Vec<usize>,
    /// Independent repetitions (seeds) per row of Table I.
    pub table_repeats: usize,
    /// Horizon of the closed loop (paper: 6).
    pub closed_horizon: usize,
    /// Steps of each closed-loop run (default 100).
    pub steps: usize,
    /// Monte Carlo runs of Fig. 5 (paper: 100).
    pub runs: usize,
    /// Horizon of the discrete experiments (paper: 5).
    pub discrete_horizon: usize,
    /// Pruning sizes of Figs. 7–8 (paper: 10, 100, 300, 800).
    pub prune_ks: Vec<usize>,
    /// Repetitions of each timed open-loop solve outside Figs. 7–8 (the
    /// minimum is reported for the zero-plan rows of Table I, the median in
    /// the resolution study).
    pub timing_repeats: usize,
    /// Repetitions of each timed solve of Figs. 7–8 (the median is
    /// reported).
    pub discrete_repeats: usize,
    /// Bank levels of the resolution study (6 = the paper's set).
    pub bank_levels: Vec<usize>,
    /// Acceleration level counts of the resolution study (1 = {0}, the
    /// paper's; 3 = {−a, 0, a}; 5 = {−a, −a/2, 0, a/2, a}).
    pub accel_levels: Vec<usize>,
    /// Largest full tree (nodes) the exact discrete solver may enumerate.
    pub node_budget: u64,
    /// Monte Carlo runs per planner of the resolution study's closed loop.
    pub resolution_runs: usize,
    /// Action sets `(acceleration levels, bank levels)` flown in the
    /// resolution study's closed loop by the beam search (`K` =
    /// [`Self::closed_beam_k`]), which is cheap enough per step for fine sets.
    pub closed_grid: Vec<(usize, usize)>,
    /// Beam width of the resolution study's closed loop (default 16).
    pub closed_beam_k: usize,
    /// Action sets flown in the closed loop by the exact discrete optimum
    /// (`tree`, branch-and-bound); the paper's set reuses Fig. 5.
    pub exact_closed: Vec<(usize, usize)>,
    /// Monte Carlo runs of the exact closed-loop studies other than the
    /// paper's set (they cost tens of ms per step; runs 0..R share their
    /// seeds with every other study).
    pub exact_runs: usize,
    /// Time limit of each exact solve of the open-loop grid (s); a solve
    /// stopped by it reports its incumbent with status `time_limit`.
    pub exact_time_limit: f64,
    /// Horizons of the global-optimality experiment (default 5..=10).
    pub global_horizons: Vec<usize>,
    /// Time limit of each certified global solve on `paper` above
    /// [`global::CERTIFIED_HORIZON`] (s).
    pub global_time_limit: f64,
    /// Time limit of each certified global solve on `paper-hard`, and on
    /// `paper` up to [`global::CERTIFIED_HORIZON`] (s; longer: those
    /// solves end when certified, in a few seconds).
    pub global_hard_time_limit: f64,
    /// Monte Carlo runs per planner of the environment experiment on
    /// `urban` (default 100).
    pub environment_runs: usize,
    /// Steps of each closed-loop run of the environment experiment
    /// (default 100, as the closed loop of Figs. 4–5).
    pub environment_steps: usize,
    /// Monte Carlo runs per planner of the sensing experiment on `camera`,
    /// and per detection probability of its `Pd` sweep on `paper` (default
    /// 20; not changed by `reproduce --runs`).
    pub camera_runs: usize,
    /// Steps of each closed-loop run of the sensing experiment (default
    /// 100).
    pub camera_steps: usize,
    /// Beam width of the planner of the sensing experiment on `camera`
    /// (default 16, as the resolution study's closed loop).
    pub camera_beam_k: usize,
    /// Detection probabilities of the sweep on `paper` (default 1, 0.9, …,
    /// 0.5; each in `(0, 1]`).
    pub pd_levels: Vec<f64>,
    /// Run only these experiments (names of [`EXPERIMENTS`]); `None` = all.
    pub only: Option<Vec<String>>,
}

impl ReproduceConfig {
    /// The paper's sizes.
    pub fn full() -> Self {
        Self {
            seed: 1,
            quick: false,
            inits: 50,
            local_algorithms: vec!["box".into(), "pqn".into(), "panoc".into()],
            algorithm: "pqn".into(),
            starts: 10,
            table_starts: vec![1, 3, 5, 10, 20],
            table_repeats: 20,
            closed_horizon: 6,
            steps: 100,
            runs: 100,
            discrete_horizon: 5,
            prune_ks: vec![10, 100, 300, 800],
            timing_repeats: 3,
            discrete_repeats: 7,
            bank_levels: vec![6, 12, 24, 48],
            accel_levels: vec![1, 3, 5],
            node_budget: 50_000_000,
            resolution_runs: 100,
            closed_grid: vec![(1, 6), (1, 24), (1, 48), (3, 6), (3, 24)],
            closed_beam_k: 16,
            exact_closed: vec![(1, 6), (3, 6)],
            exact_runs: 30,
            exact_time_limit: 30.0,
            global_horizons: (5..=10).collect(),
            global_time_limit: 10.0,
            global_hard_time_limit: 60.0,
            environment_runs: 100,
            environment_steps: 100,
            camera_runs: 20,
            camera_steps: 100,
            camera_beam_k: 16,
            pd_levels: vec![1.0, 0.9, 0.8, 0.7, 0.6, 0.5],
            only: None,
        }
    }

    /// Sizes that run in well under a minute (same experiments, fewer
    /// initialisations, runs and steps).
    pub fn quick() -> Self {
        Self {
            quick: true,
            inits: 10,
            table_starts: vec![1, 3, 5, 10],
            table_repeats: 3,
            steps: 30,
            runs: 8,
            prune_ks: vec![10, 100, 300, 800],
            timing_repeats: 1,
            discrete_repeats: 3,
            bank_levels: vec![6, 12],
            accel_levels: vec![1, 3],
            node_budget: 2_000_000,
            resolution_runs: 8,
            closed_grid: vec![(1, 6), (1, 12), (3, 6)],
            exact_runs: 4,
            exact_time_limit: 2.0,
            global_horizons: vec![3, 4, 5],
            global_time_limit: 0.5,
            global_hard_time_limit: 0.5,
            environment_runs: 4,
            environment_steps: 20,
            camera_runs: 4,
            camera_steps: 20,
            pd_levels: vec![1.0, 0.7, 0.5],
            ..Self::full()
        }
    }

    /// Checks the sizes.
    pub fn validate(&self) -> Result<(), InputError> {
        let pos = |v: usize, key: &str| {
            if v == 0 {
                Err(InputError::new(key, "must be >= 1, got 0"))
            } else {
                Ok(())
            }
        };
        pos(self.inits, "inits")?;
        pos(self.starts, "starts")?;
        pos(self.table_repeats, "table_repeats")?;
        pos(self.closed_horizon, "closed_horizon")?;
        pos(self.steps, "steps")?;
        pos(self.runs, "runs")?;
        pos(self.discrete_horizon, "discrete_horizon")?;
        pos(self.timing_repeats, "timing_repeats")?;
        pos(self.discrete_repeats, "discrete_repeats")?;
        pos(self.resolution_runs, "resolution_runs")?;
        pos(self.environment_runs, "environment_runs")?;
        pos(self.environment_steps, "environment_steps")?;
        pos(self.camera_runs, "camera_runs")?;
        pos(self.camera_steps, "camera_steps")?;
        pos(self.camera_beam_k, "camera_beam_k")?;
        if self.pd_levels.is_empty() || !self.pd_levels.iter().all(|&p| p > 0.0 && p <= 1.0) {
            return Err(InputError::new(
                "pd_levels",
                "must be a non-empty list of probabilities in (0, 1]",
            ));
        }
        for (list, key) in [
            (&self.table_starts, "table_starts"),
            (&self.prune_ks, "prune_ks"),
            (&self.bank_levels, "bank_levels"),
            (&self.accel_levels, "accel_levels"),
        ] {
            if list.is_empty() || list.contains(&0) {
                return Err(InputError::new(
                    key,
                    "must be a non-empty list of positive numbers",
                ));
            }
        }
        if self.bank_levels.contains(&1) {
            return Err(InputError::new(
                "bank_levels",
                "need at least 2 levels to span ±bank_max",
            ));
        }
        pos(self.closed_beam_k, "closed_beam_k")?;
        pos(self.exact_runs, "exact_runs")?;
        if !(self.exact_time_limit.is_finite() && self.exact_time_limit > 0.0) {
            return Err(InputError::new(
                "exact_time_limit",
                "must be finite and > 0",
            ));
        }
        if !(self.global_time_limit.is_finite() && self.global_time_limit > 0.0) {
            return Err(InputError::new(
                "global_time_limit",
                "must be finite and > 0",
            ));
        }
        if !(self.global_hard_time_limit.is_finite() && self.global_hard_time_limit > 0.0) {
            return Err(InputError::new(
                "global_hard_time_limit",
                "must be finite and > 0",
            ));
        }
        if self.global_horizons.iter().any(|&h| h == 0 || h > 30) {
            return Err(InputError::new(
                "global_horizons",
                "every horizon must be in 1..=30",
            ));
        }
        if self
            .closed_grid
            .iter()
            .chain(&self.exact_closed)
            .any(|&(a, b)| a == 0 || b < 2)
        {
            return Err(InputError::new(
                "closed_grid",
                "needs >= 1 acceleration and >= 2 bank levels",
            ));
        }
        if self.local_algorithms.is_empty() {
            return Err(InputError::new(
                "local_algorithms",
                "must name at least one algorithm",
            ));
        }
        if let Some(only) = &self.only {
            for name in only {
                if !EXPERIMENTS.contains(&name.as_str()) {
                    return Err(InputError::new(
                        "only",
                        format!(
                            "unknown experiment '{name}'; available: {}",
                            EXPERIMENTS.join(", ")
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Whether experiment `name` runs.
    pub fn runs_experiment(&self, name: &str) -> bool {
        self.only
            .as_ref()
            .is_none_or(|o| o.iter().any(|n| n == name))
    }
}

/// Progress of a reproduction (the CLI turns it into a progress bar).
pub trait Progress: Sync {
    /// A new stage with `total` units of work begins.
    fn stage(&self, name: &str, total: u64);
    /// `n` units of the current stage are done.
    fn inc(&self, n: u64);
}

/// Progress that reports nothing.
pub struct NoProgress;

impl Progress for NoProgress {
    fn stage(&self, _name: &str, _total: u64) {}
    fn inc(&self, _n: u64) {}
}

/// One timed open-loop solve, with `J` re-evaluated from the returned plan.
#[derive(Debug, Clone)]
pub struct Solve {
    /// Planner name.
    pub solver: String,
    /// `J` of the returned plan, evaluated independently of the planner.
    pub objective: f64,
    /// Wall-clock time of the planner call (minimum or median over
    /// repetitions, as the experiment states).
    pub time: Duration,
    /// How the solve ended.
    pub status: SolveStatus,
    /// Iterations or nodes expanded.
    pub iterations: usize,
    /// The plan.
    pub plan: Plan,
}

/// Solves slower than this are timed once.
pub const REPEAT_BELOW: Duration = Duration::from_millis(500);

/// `J` of `plan` for `problem`.
pub fn objective_of(problem: &Problem, plan: &Plan) -> f64 {
    NboObjective::new(problem).value(&plan.to_flat(), Parametrization::Controls)
}

/// Runs `planner` on `problem` up to `repeats` times and keeps the fastest
/// time (the results of a deterministic planner do not change between
/// repeats); a solve slower than [`REPEAT_BELOW`] is not repeated.
pub fn timed_solve(
    planner: &dyn Planner,
    problem: &Problem,
    warm: Option<&Plan>,
    repeats: usize,
) -> Result<Solve, ReportError> {
    let mut best: Option<Solve> = None;
    for _ in 0..repeats.max(1) {
        let t0 = Instant::now();
        let out = planner.fresh().plan(problem, warm)?;
        let time = t0.elapsed();
        let slow = time > REPEAT_BELOW;
        match &mut best {
            Some(b) => b.time = b.time.min(time),
            None => {
                best = Some(Solve {
                    solver: out.solver.clone(),
                    objective: objective_of(problem, &out.plan),
                    time,
                    status: out.status,
                    iterations: out.iterations(),
                    plan: out.plan,
                })
            }
        }
        if slow {
            break;
        }
    }
    Ok(best.expect("at least one repetition"))
}

/// Whether the registry knows `solver`.
pub fn available(solver: &str) -> bool {
    SOLVERS.contains(&solver)
}

/// The options an experiment sets on a planner chosen by name; turned
/// into the library's typed [`PlannerSettings`] once, by
/// [`PlannerConfig::settings`]. Defaults are the library's.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerConfig {
    /// Solver name (one of the registry's).
    pub solver: String,
    /// Local algorithm name (`local`, `multistart`, `hybrid`).
    pub algorithm: String,
    /// Starts of `multistart`.
    pub starts: usize,
    /// Seed of `multistart`'s random starts.
    pub seed: u64,
    /// `K` of pruning and beam.
    pub k: usize,
    /// Weight of PrunMethod-B.
    pub weight: f64,
    /// Node budget of the tree solvers.
    pub node_budget: u64,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            solver: "multistart".into(),
            algorithm: "pqn".into(),
            starts: MultistartSettings::default().starts,
            seed: 1,
            k: uavtrack::search::DEFAULT_K,
            weight: uavtrack::search::prune::PruneRule::DEFAULT_WEIGHT,
            node_budget: DEFAULT_NODE_BUDGET,
        }
    }
}

impl PlannerConfig {
    /// The typed settings (bad input for an unknown solver or algorithm).
    pub fn settings(&self) -> Result<PlannerSettings, InputError> {
        uavtrack::planner::PlannerOptions {
            algorithm: Some(self.algorithm.clone()),
            starts: Some(self.starts as u64),
            seed: Some(self.seed),
            k: Some(self.k as u64),
            weight: Some(self.weight),
            node_budget: Some(self.node_budget),
            ..Default::default()
        }
        .settings(&self.solver)
    }

    /// The planner.
    pub fn build(&self) -> Result<Box<dyn Planner>, InputError> {
        self.settings()?.build()
    }
}

/// A planner configuration from the defaults with the given solver.
pub fn config(solver: &str, seed: u64) -> PlannerConfig {
    PlannerConfig {
        solver: solver.into(),
        seed,
        ..PlannerConfig::default()
    }
}

/// `n` levels evenly spaced over `[-max, max]` (both ends included; for
/// `n = 1` the single level 0). Six bank levels over ±5° give the seed
/// paper's set {−5, −3, −1, 1, 3, 5}°.
pub fn levels(n: usize, max: f64) -> Vec<f64> {
    if n <= 1 {
        return vec![0.0];
    }
    (0..n)
        .map(|i| -max + 2.0 * max * i as f64 / (n - 1) as f64)
        .collect()
}

/// The seed problem (`paper` preset) with horizon `h`.
pub fn paper_problem(h: usize) -> Result<Problem, ReportError> {
    Ok(Scenario::preset("paper")?.with_horizon(h)?.problem)
}

/// Bounding box of the points of a trajectory chart, for its ranges.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Extent {
    x: (f64, f64),
    y: (f64, f64),
}

impl Extent {
    /// The empty box.
    pub(crate) fn new() -> Self {
        Self {
            x: (f64::MAX, f64::MIN),
            y: (f64::MAX, f64::MIN),
        }
    }

    /// Adds the point `(x, y)` if both coordinates are finite.
    pub(crate) fn add(&mut self, x: f64, y: f64) {
        if x.is_finite() && y.is_finite() {
            self.x = (self.x.0.min(x), self.x.1.max(x));
            self.y = (self.y.0.min(y), self.y.1.max(y));
        }
    }

    /// Adds every UAV and true target position of steps `0..=window` of
    /// the runs.
    pub(crate) fn add_runs(&mut self, runs: &[(String, uavtrack::sim::RunResult)], window: usize) {
        for (_, r) in runs {
            for rec in r.records.iter().take(window + 1) {
                rec.uavs.iter().for_each(|u| self.add(u.x, u.y));
                rec.targets
                    .iter()
                    .for_each(|t| self.add(t.truth[0], t.truth[1]));
            }
        }
    }

    /// The chart ranges: the box with a margin of 5 % of each side (at
    /// least 0.05 m), and `top` times the height more above the data.
    pub(crate) fn ranges(&self, top: f64) -> ((f64, f64), (f64, f64)) {
        let ((x0, x1), (y0, y1)) = (self.x, self.y);
        let (mx, my) = (0.05 * (x1 - x0).max(1.0), 0.05 * (y1 - y0).max(1.0));
        (
            (x0 - mx, x1 + mx),
            (y0 - my, y1 + my + top * (y1 - y0).max(0.0)),
        )
    }
}

/// Records the files an experiment wrote.
#[derive(Debug, Default)]
pub struct Outputs {
    /// Output directory.
    pub dir: PathBuf,
    /// Every file written, relative to `dir`.
    pub files: Vec<PathBuf>,
}

impl Outputs {
    /// Outputs under `dir`.
    pub fn new(dir: &Path) -> Self {
        Self {
            dir: dir.to_path_buf(),
            files: Vec::new(),
        }
    }

    /// Writes `table` as `<name>.csv`.
    pub fn csv(&mut self, name: &str, table: &crate::table::Table) -> Result<(), ReportError> {
        let rel = PathBuf::from(format!("{name}.csv"));
        table.write_csv(&self.dir.join(&rel))?;
        self.files.push(rel);
        Ok(())
    }

    /// Renders `figure` (panels side by side) as `<name>.png` and
    /// `<name>.svg`.
    pub fn figure(&mut self, name: &str, figure: &crate::plot::Figure) -> Result<(), ReportError> {
        figure.render(&self.dir.join(name))?;
        self.files.push(PathBuf::from(format!("{name}.png")));
        self.files.push(PathBuf::from(format!("{name}.svg")));
        Ok(())
    }

    /// Renders `chart` as `<name>.png` and `<name>.svg`.
    pub fn chart(&mut self, name: &str, chart: &crate::plot::Chart) -> Result<(), ReportError> {
        chart.render(&self.dir.join(name))?;
        self.files.push(PathBuf::from(format!("{name}.png")));
        self.files.push(PathBuf::from(format!("{name}.svg")));
        Ok(())
    }
}

/// What [`reproduce`] produced.
#[derive(Debug)]
pub struct Reproduction {
    /// Every file written, relative to the output directory (`report.md`
    /// last).
    pub files: Vec<PathBuf>,
    /// Wall-clock time of the whole reproduction.
    pub wall_time: Duration,
    /// The README sample: the headline table of the report (Markdown).
    pub headline: String,
    /// Experiments taken from an earlier, interrupted reproduction
    /// (`--resume`) instead of being run again.
    pub resumed: Vec<String>,
}

/// Folder of the per-experiment checkpoints inside the output directory.
pub const CHECKPOINT_DIR: &str = ".resume";

/// What a finished experiment leaves for a resumed reproduction: the
/// arguments it ran with, its rendered part of the report and the SHA-256
/// of each file it wrote.
#[derive(Debug, Serialize, Deserialize)]
struct Checkpoint {
    manifest: Manifest,
    part: report::Part,
    files: Vec<(PathBuf, String)>,
}

/// The arguments of experiment `name`: every size of `cfg` (the selection
/// `only` aside, which does not change an experiment's numbers).
fn experiment_manifest(cfg: &ReproduceConfig, name: &str) -> Manifest {
    Manifest::new()
        .with("experiment", name)
        .with_fields("config", cfg)
        .without("config.only")
}

fn file_sha(path: &Path) -> Option<String> {
    std::fs::read(path).ok().map(|b| sha256_hex(&b))
}

/// The checkpoint of `name` if it matches `manifest` and every file it
/// lists is still there unchanged; `None` when the experiment has to run
/// (no checkpoint, or files missing or changed). A checkpoint recorded with
/// other arguments is refused.
fn load_checkpoint(
    out: &Path,
    name: &str,
    manifest: &Manifest,
) -> Result<Option<Checkpoint>, ReportError> {
    let path = out.join(CHECKPOINT_DIR).join(format!("{name}.json"));
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(None);
    };
    let Ok(ck) = serde_json::from_str::<Checkpoint>(&text) else {
        return Ok(None);
    };
    if let Some(e) = ck.manifest.refusal(manifest, out) {
        return Err(e.into());
    }
    let intact = ck
        .files
        .iter()
        .all(|(f, sha)| file_sha(&out.join(f)).as_deref() == Some(sha.as_str()));
    Ok(intact.then_some(ck))
}

fn save_checkpoint(
    out: &Path,
    name: &str,
    manifest: Manifest,
    part: &report::Part,
    files: &[PathBuf],
) -> Result<(), ReportError> {
    let files = files
        .iter()
        .map(|f| {
            let p = out.join(f);
            file_sha(&p)
                .map(|sha| (f.clone(), sha))
                .ok_or_else(|| ReportError::io(&p, std::io::Error::other("cannot read back")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let ck = Checkpoint {
        manifest,
        part: part.clone(),
        files,
    };
    let text = serde_json::to_string_pretty(&ck).map_err(|e| ReportError::Csv(e.to_string()))?;
    crate::write::atomic_write(
        &out.join(CHECKPOINT_DIR).join(format!("{name}.json")),
        text.as_bytes(),
    )
}

/// Runs every experiment selected by `cfg`, writing CSV + PNG + SVG files
/// and `report.md` into `out` (see [`reproduce_with`]; never resumes).
pub fn reproduce(
    cfg: &ReproduceConfig,
    out: &Path,
    progress: &dyn Progress,
) -> Result<Reproduction, ReportError> {
    reproduce_with(cfg, out, progress, false)
}

/// Runs every experiment selected by `cfg`, writing CSV + PNG + SVG files
/// and `report.md` into `out`.
///
/// `out` is locked for the whole run ([`DirLock`]; a second process is
/// refused). After each experiment, its rendered part of the report and
/// the hashes of its files are saved in `out/.resume/<name>.json`. With
/// `resume`, an experiment whose checkpoint has the same arguments and
/// whose files are unchanged is not run again; one recorded with other
/// arguments is refused (an [`InputError`] naming them). Without `resume`,
/// earlier checkpoints are removed first and everything runs.
pub fn reproduce_with(
    cfg: &ReproduceConfig,
    out: &Path,
    progress: &dyn Progress,
    resume: bool,
) -> Result<Reproduction, ReportError> {
    cfg.validate()?;
    let _lock = DirLock::acquire(out)?;
    let ckdir = out.join(CHECKPOINT_DIR);
    if !resume && ckdir.exists() {
        std::fs::remove_dir_all(&ckdir).map_err(|e| ReportError::io(&ckdir, e))?;
    }
    let t0 = Instant::now();
    let mut outputs = Outputs::new(out);
    let mut rep = report::Report::new(cfg);
    let mut resumed = Vec::new();
    let mut closed_result: Option<closed::ClosedResult> = None;
    // Wall-clock time of every section run (`None`: resumed).
    let mut timings: Vec<(&str, Option<Duration>)> = Vec::new();
    for &name in EXPERIMENTS.iter().filter(|n| cfg.runs_experiment(n)) {
        let manifest = experiment_manifest(cfg, name);
        if resume {
            if let Some(ck) = load_checkpoint(out, name, &manifest)? {
                outputs.files.extend(ck.files.into_iter().map(|(f, _)| f));
                rep.parts.push(ck.part);
                resumed.push(name.to_string());
                timings.push((name, None));
                continue;
            }
        }
        let before = outputs.files.len();
        let t = Instant::now();
        let part = match name {
            "local" => {
                let r = local::run(cfg, &mut outputs, progress)?;
                rep.local(&r, t.elapsed())
            }
            "closed" => {
                let r = closed::run(cfg, &mut outputs, progress)?;
                let p = rep.closed(&r, t.elapsed());
                closed_result = Some(r);
                p
            }
            "discrete" => {
                let r = discrete::run(cfg, &mut outputs, progress)?;
                rep.discrete(&r, t.elapsed())
            }
            "global" => {
                let r = global::run(cfg, &mut outputs, progress)?;
                rep.global(&r, t.elapsed())
            }
            "environment" => {
                let r = environment::run(cfg, &mut outputs, progress)?;
                rep.environment(&r, t.elapsed())
            }
            "camera" => {
                let r = camera::run(cfg, &mut outputs, progress)?;
                rep.camera(&r, t.elapsed())
            }
            _ => {
                let r = resolution::run(cfg, closed_result.as_ref(), &mut outputs, progress)?;
                rep.resolution(&r, t.elapsed())
            }
        };
        timings.push((name, Some(t.elapsed())));
        save_checkpoint(out, name, manifest, &part, &outputs.files[before..])?;
        rep.parts.push(part);
    }
    let wall_time = t0.elapsed();
    let headline = rep.headline_table();
    let mut text = rep.markdown(wall_time, &outputs.files);
    text.push_str(&timings_section(&timings, wall_time));
    crate::write::atomic_write(&out.join("report.md"), text.as_bytes())?;
    outputs.files.push(PathBuf::from("report.md"));
    Ok(Reproduction {
        files: outputs.files,
        wall_time,
        headline,
        resumed,
    })
}

/// The report's closing section: the wall-clock time of every section of
/// this run (resumed ones were not run) and of the whole run.
fn timings_section(timings: &[(&str, Option<Duration>)], wall: Duration) -> String {
    let mut t = crate::table::Table {
        header: vec!["Section".into(), "Time".into()],
        rows: Vec::new(),
    };
    for (name, took) in timings {
        let time = match took {
            Some(d) => format!("{:.1} s", d.as_secs_f64()),
            None => "resumed (not run)".into(),
        };
        t.push(vec![(*name).to_string(), time]);
    }
    t.push(vec![
        "**whole run**".into(),
        format!("{:.1} s", wall.as_secs_f64()),
    ]);
    format!(
        "\n## Time per section\n\nWall-clock time of each section of this run, in run order (the machine and its load \
         are not recorded here).\n\n{}",
        t.to_markdown()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn six_levels_are_the_paper_set() {
        let l = levels(6, 5.0);
        let want = [-5.0, -3.0, -1.0, 1.0, 3.0, 5.0];
        for (a, b) in l.iter().zip(want) {
            assert!((a - b).abs() < 1e-12);
        }
        assert_eq!(levels(1, 5.0), vec![0.0]);
        assert_eq!(levels(3, 5.0), vec![-5.0, 0.0, 5.0]);
    }

    #[test]
    fn configs_validate() {
        ReproduceConfig::full().validate().unwrap();
        ReproduceConfig::quick().validate().unwrap();
        let bad = ReproduceConfig {
            only: Some(vec!["nope".into()]),
            ..ReproduceConfig::quick()
        };
        assert_eq!(bad.validate().unwrap_err().key, "only");
        for pd in [vec![], vec![1.0, 0.0], vec![1.2], vec![f64::NAN]] {
            let bad = ReproduceConfig {
                pd_levels: pd,
                ..ReproduceConfig::quick()
            };
            assert_eq!(bad.validate().unwrap_err().key, "pd_levels");
        }
    }
}
