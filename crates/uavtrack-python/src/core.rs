//! Every call from the bindings into the `uavtrack` library, in one file.
//!
//! The rest of the crate converts Python values into the plain Rust values
//! of this file ([`Options`], flat `Vec<f64>` arrays) and back; nothing else
//! names a library type. When the library's planner interface changes
//! (typed settings, stateful planners, deadlines on every solver), only this
//! file changes.
//!
//! Everything here is pure Rust: no Python, no GIL.

use rayon::prelude::*;
use serde_json::{Map, Value};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use uavtrack::limits;
use uavtrack::model::{Control, UavState};
use uavtrack::planner::{Planner, PlannerOptions, PlannerSettings};
use uavtrack::sim::{self, RunSummary, SimSettings};
use uavtrack::{NboObjective, Parametrization, Plan, Problem, Scenario};

/// Why a call failed.
#[derive(Debug, Clone, PartialEq)]
pub enum CoreError {
    /// Bad input; the message names the key (as the CLI prints it).
    Input(String),
    /// A numerical failure inside a computation.
    Numerical(String),
    /// The call was cancelled (Ctrl-C in Python).
    Cancelled,
}

impl From<uavtrack::Error> for CoreError {
    fn from(e: uavtrack::Error) -> Self {
        match e {
            uavtrack::Error::Input(i) => CoreError::Input(i.to_string()),
            uavtrack::Error::Numerical(n) => CoreError::Numerical(n.to_string()),
        }
    }
}

impl From<uavtrack::InputError> for CoreError {
    fn from(e: uavtrack::InputError) -> Self {
        CoreError::Input(e.to_string())
    }
}

fn input(key: &str, msg: impl std::fmt::Display) -> CoreError {
    CoreError::Input(format!("{key}: {msg}"))
}

/// Result alias of this file.
pub type CoreResult<T> = Result<T, CoreError>;

// ---------------------------------------------------------------- scenarios

/// A scenario: the validated library scenario and its TOML table (kept so
/// that `to_toml` and pickling reproduce it exactly, whatever sections the
/// library's scenario format grows).
#[derive(Debug, Clone)]
pub struct ScenarioData {
    /// The validated scenario.
    pub scenario: Scenario,
    /// The TOML table it was parsed from (with the current horizon).
    pub table: toml::Table,
}

impl PartialEq for ScenarioData {
    fn eq(&self, other: &Self) -> bool {
        self.scenario == other.scenario
    }
}

/// Parses and validates scenario TOML text.
pub fn scenario_from_toml(text: &str) -> CoreResult<ScenarioData> {
    let scenario = Scenario::from_toml_str(text)?;
    let table: toml::Table = text
        .parse()
        .map_err(|e| input("scenario", format!("invalid TOML: {e}")))?;
    Ok(ScenarioData { scenario, table })
}

/// The TOML text of a built-in preset.
pub fn preset_text(name: &str) -> CoreResult<&'static str> {
    match uavtrack::scenario::presets::toml(name) {
        Some(t) => Ok(t),
        None => {
            // The library's message (names the key `preset` and the choices).
            Err(Scenario::preset(name)
                .err()
                .map(CoreError::from)
                .unwrap_or_else(|| input("preset", format!("unknown preset '{name}'"))))
        }
    }
}

/// Names of the built-in presets.
pub fn preset_names() -> Vec<&'static str> {
    uavtrack::scenario::presets::names()
}

/// Reads a scenario file; errors as the CLI words them.
pub fn scenario_load(path: &str) -> CoreResult<ScenarioData> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CoreError::Input(format!("cannot read scenario file {path}: {e}")))?;
    scenario_from_toml(&text).map_err(|e| match e {
        CoreError::Input(m) => CoreError::Input(format!("scenario {path}: {m}")),
        other => other,
    })
}

/// The scenario with another horizon (the CLI's `--horizon`).
pub fn scenario_with_horizon(s: &ScenarioData, horizon: usize) -> CoreResult<ScenarioData> {
    let scenario = s.scenario.clone().with_horizon(horizon)?;
    let mut table = s.table.clone();
    table.insert(
        "horizon".into(),
        toml::Value::Integer(i64::try_from(horizon).map_err(|_| input("horizon", "too large"))?),
    );
    Ok(ScenarioData { scenario, table })
}

/// The scenario as TOML text (parsing it gives an equal scenario).
pub fn scenario_to_toml(s: &ScenarioData) -> String {
    toml::to_string(&s.table).unwrap_or_default()
}

/// Read-only facts of a scenario.
pub struct ScenarioFacts {
    /// Scenario name.
    pub name: String,
    /// Horizon `H`.
    pub horizon: usize,
    /// Step length (s).
    pub dt: f64,
    /// Number of UAVs.
    pub n_uavs: usize,
    /// Number of targets.
    pub n_targets: usize,
    /// Objective kind (`trace` or `position`).
    pub objective_kind: &'static str,
    /// Per UAV: `[accel_max, bank_max_deg, speed_min, speed_max, altitude]`.
    pub uav_limits: Vec<[f64; 5]>,
    /// Per UAV: `[x, y, speed, heading_deg]`.
    pub uav_states: Vec<[f64; 4]>,
    /// Per UAV: `[range_noise, bearing_noise, floor]`.
    pub uav_sensors: Vec<[f64; 3]>,
    /// Per target: mean `(px, py, vx, vy)`, covariance (row-major 4×4), `q`.
    pub targets: Vec<([f64; 4], [f64; 16], f64)>,
    /// Gravity (m/s²).
    pub gravity: f64,
    /// Discrete action levels `(accels, banks_deg)`, if the scenario has
    /// them.
    pub discrete: Option<(Vec<f64>, Vec<f64>)>,
}

/// The read-only facts of `s`.
pub fn scenario_facts(s: &ScenarioData) -> ScenarioFacts {
    let p = &s.scenario.problem;
    ScenarioFacts {
        name: s.scenario.name.clone(),
        horizon: p.horizon,
        dt: p.dt,
        n_uavs: p.uavs.len(),
        n_targets: p.targets.len(),
        objective_kind: p.objective.name(),
        uav_limits: p
            .uavs
            .iter()
            .map(|u| {
                [
                    u.limits.accel_max,
                    u.limits.bank_max.to_degrees(),
                    u.limits.speed_min,
                    u.limits.speed_max,
                    u.altitude,
                ]
            })
            .collect(),
        uav_states: p
            .uavs
            .iter()
            .map(|u| {
                [
                    u.state.x,
                    u.state.y,
                    u.state.speed,
                    u.state.heading.to_degrees(),
                ]
            })
            .collect(),
        uav_sensors: p
            .uavs
            .iter()
            .map(|u| [u.sensor.range_noise, u.sensor.bearing_noise, u.sensor.floor])
            .collect(),
        targets: p
            .targets
            .iter()
            .map(|t| {
                let mut c = [0.0; 16];
                for r in 0..4 {
                    for q in 0..4 {
                        c[r * 4 + q] = t.cov[(r, q)];
                    }
                }
                (
                    [t.mean[0], t.mean[1], t.mean[2], t.mean[3]],
                    c,
                    t.process_noise,
                )
            })
            .collect(),
        gravity: p.gravity,
        discrete: p.discrete.as_ref().map(|d| {
            (
                d.accels.clone(),
                d.banks.iter().map(|b| b.to_degrees()).collect(),
            )
        }),
    }
}

/// A new current state for the planning problem: UAV states
/// `[x, y, speed, heading_rad]` and target beliefs (mean, row-major
/// covariance). Used by the Stone Soup sensor manager, which plans from a
/// tracker's beliefs rather than the scenario's priors.
pub fn scenario_with_state(
    s: &ScenarioData,
    uavs: Option<&[[f64; 4]]>,
    targets: Option<&[([f64; 4], [f64; 16])]>,
) -> CoreResult<ScenarioData> {
    let mut out = s.clone();
    let p = &mut out.scenario.problem;
    if let Some(u) = uavs {
        if u.len() != p.uavs.len() {
            return Err(input(
                "uav_states",
                format!(
                    "expected {} rows (one per UAV), got {}",
                    p.uavs.len(),
                    u.len()
                ),
            ));
        }
        for (j, (row, uav)) in u.iter().zip(p.uavs.iter_mut()).enumerate() {
            if row.iter().any(|v| !v.is_finite()) {
                return Err(input(&format!("uav_states[{j}]"), "must be finite"));
            }
            let l = &uav.limits;
            if row[2] < l.speed_min || row[2] > l.speed_max {
                return Err(input(
                    &format!("uav_states[{j}].speed"),
                    format!(
                        "must be in [{}, {}] (uav[{j}].speed_min, speed_max), got {}",
                        l.speed_min, l.speed_max, row[2]
                    ),
                ));
            }
            uav.state = UavState {
                x: row[0],
                y: row[1],
                speed: row[2],
                heading: row[3],
            };
        }
    }
    if let Some(t) = targets {
        if t.len() != p.targets.len() {
            return Err(input(
                "target_means",
                format!(
                    "expected {} rows (one per target), got {}",
                    p.targets.len(),
                    t.len()
                ),
            ));
        }
        for (i, ((mean, cov), tb)) in t.iter().zip(p.targets.iter_mut()).enumerate() {
            if mean.iter().chain(cov.iter()).any(|v| !v.is_finite()) {
                return Err(input(&format!("targets[{i}]"), "must be finite"));
            }
            let c = nalgebra_cov(cov);
            if (c - c.transpose()).abs().max() > 1e-9 * c.abs().max().max(1.0) {
                return Err(input(&format!("target_covs[{i}]"), "must be symmetric"));
            }
            if c.cholesky().is_none() {
                return Err(input(
                    &format!("target_covs[{i}]"),
                    "must be positive definite",
                ));
            }
            tb.mean = uavtrack_vec4(mean);
            tb.cov = (c + c.transpose()) * 0.5;
        }
    }
    Ok(out)
}

fn nalgebra_cov(c: &[f64; 16]) -> nalgebra::Matrix4<f64> {
    nalgebra::Matrix4::from_row_slice(c)
}

fn uavtrack_vec4(v: &[f64; 4]) -> nalgebra::Vector4<f64> {
    nalgebra::Vector4::new(v[0], v[1], v[2], v[3])
}

// ----------------------------------------------------------------- planners

/// Every planner option of the CLI (`plan`, `simulate`, `montecarlo`).
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Solver name.
    pub solver: String,
    /// Local algorithm (`pqn`, `panoc`, `box`).
    pub algorithm: String,
    /// Starts of the multi-start.
    pub starts: usize,
    /// Master seed.
    pub seed: u64,
    /// Nodes kept per depth (pruning, beam).
    pub k: usize,
    /// Weight of PrunMethod-B.
    pub weight: f64,
    /// Node budget of the tree solvers (`None`: the library's default).
    pub node_budget: Option<u64>,
    /// Exact method of `tree`.
    pub tree_method: String,
    /// Discrete leaves refined by `hybrid` (the CLI's `--seeds`).
    pub leaves: usize,
    /// Wall-clock limit per planning call (s).
    pub time_limit: Option<f64>,
    /// Relative gap target of `global` (`None`: the library's default).
    pub gap: Option<f64>,
    /// Worker threads (`None`: all cores).
    pub threads: Option<usize>,
}

impl Options {
    /// Checks of the options the library does not see (`threads`).
    pub fn check(&self) -> CoreResult<()> {
        // Every other option is checked by the library's `PlannerOptions`.
        if self.threads == Some(0) {
            return Err(input("threads", "must be >= 1, got 0"));
        }
        Ok(())
    }

    /// The typed settings, checked as the CLI checks its flags (through the
    /// library's [`PlannerOptions`]); errors name the Python keyword.
    fn settings(&self) -> CoreResult<PlannerSettings> {
        if let Some(n) = self.threads {
            limits::check_size("threads", n as u64, limits::MAX_THREADS as u64)?;
        }
        let options = PlannerOptions {
            algorithm: Some(self.algorithm.clone()),
            starts: Some(self.starts as u64),
            seed: Some(self.seed),
            k: Some(self.k as u64),
            weight: Some(self.weight),
            node_budget: self.node_budget,
            tree_method: Some(self.tree_method.clone()),
            hybrid_leaves: Some(self.leaves as u64),
            gap: self.gap,
            time_limit: self.time_limit,
        };
        let keyword = |option: &str| match option {
            "hybrid_leaves" => "leaves".to_string(),
            other => other.to_string(),
        };
        Ok(options.settings_with(&self.solver, &keyword)?)
    }
}

/// Builds the planner of `opts`, as the CLI does (every solver honours
/// `time_limit`).
pub fn build_planner(opts: &Options) -> CoreResult<Box<dyn Planner>> {
    opts.check()?;
    Ok(opts.settings()?.build()?)
}

/// Runs `f` on a pool of `threads` workers (`None`: the global pool, all
/// cores). Results do not depend on the thread count.
pub fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> T {
    match threads {
        Some(n) => match rayon::ThreadPoolBuilder::new().num_threads(n).build() {
            Ok(pool) => pool.install(f),
            Err(_) => f(),
        },
        None => f(),
    }
}

/// What one planning call returns, flattened for the bindings.
#[derive(Debug, Clone)]
pub struct PlanData {
    /// Solver name.
    pub solver: String,
    /// Status name (`converged`, `optimal`, ...).
    pub status: &'static str,
    /// `J` of the returned controls.
    pub objective: f64,
    /// Controls, shape `(n_uavs, H, 2)` row-major: accel (m/s²), bank (deg).
    pub controls: Vec<f64>,
    /// Shape of `controls`.
    pub shape: [usize; 3],
    /// Per-step costs `(H,)`.
    pub step_costs: Vec<f64>,
    /// Solve time (s, without pre-computation).
    pub solve_time_s: f64,
    /// Statistics: iterations, evaluations, pre-computation time and the
    /// solver's own figures (as in the CLI's `plan --json`).
    pub info: Map<String, Value>,
}

/// A plan from a `(n_uavs, H, 2)` array (accel, bank in degrees), checked
/// against the problem as the CLI checks a plan file.
pub fn plan_from_array(problem: &Problem, data: &[f64], shape: &[usize]) -> CoreResult<Plan> {
    if shape.len() != 3 || shape[2] != 2 {
        return Err(input(
            "controls",
            format!("expected an array of shape (n_uavs, H, 2), got shape {shape:?}"),
        ));
    }
    let (nu, h) = (shape[0], shape[1]);
    let mut controls = Vec::with_capacity(nu);
    for j in 0..nu {
        let mut row = Vec::with_capacity(h);
        for k in 0..h {
            let (a, b) = (data[(j * h + k) * 2], data[(j * h + k) * 2 + 1]);
            for (v, name) in [(a, "accel"), (b, "bank_deg")] {
                if !v.is_finite() {
                    return Err(input(
                        &format!("controls[{j}][{k}].{name}"),
                        "must be finite",
                    ));
                }
            }
            row.push(Control {
                accel: a,
                bank: b.to_radians(),
            });
        }
        controls.push(row);
    }
    let plan = Plan { controls };
    plan.validate(problem)?;
    Ok(plan)
}

fn plan_to_array(plan: &Plan) -> (Vec<f64>, [usize; 3]) {
    let nu = plan.controls.len();
    let h = plan.controls.first().map_or(0, Vec::len);
    let mut v = Vec::with_capacity(nu * h * 2);
    for row in &plan.controls {
        for c in row {
            v.push(c.accel);
            v.push(c.bank.to_degrees());
        }
    }
    (v, [nu, h, 2])
}

/// `J` and the per-step costs of a plan.
pub fn evaluate(problem: &Problem, plan: &Plan) -> CoreResult<(f64, Vec<f64>)> {
    let mut obj = NboObjective::new(problem);
    let j = obj.value(&plan.to_flat(), Parametrization::Controls);
    if !j.is_finite() {
        return Err(CoreError::Numerical(
            "the objective is not finite for this plan".into(),
        ));
    }
    Ok((j, obj.step_costs().to_vec()))
}

/// One planning call (the CLI's `plan`), `warm` the initial plan.
pub fn plan(problem: &Problem, opts: &Options, warm: Option<&Plan>) -> CoreResult<PlanData> {
    let mut planner = build_planner(opts)?;
    let outcome = with_threads(opts.threads, || planner.plan(problem, warm))?;
    let (_, step_costs) = evaluate(problem, &outcome.plan)?;
    let (controls, shape) = plan_to_array(&outcome.plan);
    let mut info = Map::new();
    info.insert("iterations".into(), outcome.iterations().into());
    info.insert("evaluations".into(), outcome.evaluations().into());
    info.insert(
        "precompute_time_s".into(),
        outcome.precompute_time.as_secs_f64().into(),
    );
    for (k, v) in uavtrack_report::json::stats_json(&outcome.stats) {
        info.entry(k).or_insert(v);
    }
    // As the CLI's JSON (spec §9): feasibility of the returned plan.
    let violation = problem.violation(&outcome.plan);
    info.insert("feasible".into(), (violation == 0.0).into());
    info.insert("violation".into(), violation.into());
    if matches!(outcome.stats, uavtrack::SolverStats::Hybrid(_)) {
        // As the CLI's JSON: the objective after refinement.
        info.insert("refined_objective".into(), outcome.objective.into());
    }
    Ok(PlanData {
        solver: outcome.solver,
        status: outcome.status.name(),
        objective: outcome.objective,
        controls,
        shape,
        step_costs,
        solve_time_s: outcome.solve_time.as_secs_f64(),
        info,
    })
}

// --------------------------------------------------------------- closed loop

/// One closed-loop run, flattened: arrays over steps `0..=N`.
#[derive(Debug, Clone)]
pub struct SimData {
    /// Solver name.
    pub solver: String,
    /// Run index and the seed of its generator.
    pub run: usize,
    /// Seed of the run's generator.
    pub run_seed: u64,
    /// Steps `N`, targets, UAVs.
    pub dims: [usize; 3],
    /// Time of each record (s), `(N+1,)`.
    pub time_s: Vec<f64>,
    /// True target states `(N+1, n_targets, 4)`.
    pub truth: Vec<f64>,
    /// Estimates `(N+1, n_targets, 4)`.
    pub estimate: Vec<f64>,
    /// Covariances `(N+1, n_targets, 4, 4)`.
    pub cov: Vec<f64>,
    /// Target-location errors `(N+1, n_targets)`.
    pub error: Vec<f64>,
    /// UAV states `(N+1, n_uavs, 4)`: x, y, speed, heading (deg, [0, 360)).
    pub uav: Vec<f64>,
    /// Applied controls `(N, n_uavs, 2)`: accel, bank (deg).
    pub controls: Vec<f64>,
    /// Planned `J` of each step `(N,)`.
    pub planned_objective: Vec<f64>,
    /// Status of each step's solve `(N,)`.
    pub status: Vec<&'static str>,
    /// Planning time of each step (s) `(N,)`.
    pub plan_time_s: Vec<f64>,
    /// Summary figures (as the CLI's `simulate --json`).
    pub mean_error_m: f64,
    /// Error at the last step (m).
    pub final_error_m: f64,
    /// Mean of `Σ tr(P_k)` over steps `1..=N`.
    pub mean_cov_trace: f64,
    /// Wall time of the run (s).
    pub wall_time_s: f64,
}

/// Settings of a closed-loop run.
#[derive(Debug, Clone, Copy)]
pub struct LoopOptions {
    /// Steps per run.
    pub steps: usize,
    /// Warm-start each solve with the previous plan shifted.
    pub warm_start: bool,
    /// Plan blind to the environment (the truth keeps it).
    pub blind: bool,
}

impl LoopOptions {
    fn settings(&self) -> CoreResult<SimSettings> {
        if self.steps == 0 {
            return Err(input("steps", "must be >= 1, got 0"));
        }
        Ok(SimSettings {
            steps: self.steps,
            warm_start: self.warm_start,
            planner_view: uavtrack::sim::PlannerView::blind_if(self.blind),
        })
    }
}

/// Run `run` of the closed loop with master seed `opts.seed` (the CLI's
/// `simulate --run R`).
pub fn simulate(
    problem: &Problem,
    opts: &Options,
    lo: LoopOptions,
    run: usize,
) -> CoreResult<SimData> {
    let settings = lo.settings()?;
    let mut planner = build_planner(opts)?;
    let r = with_threads(opts.threads, || {
        sim::simulate(problem, planner.as_mut(), &settings, opts.seed, run)
    })?;
    let (nt, nu) = (problem.targets.len(), problem.uavs.len());
    let n = r.records.len() - 1;
    let mut d = SimData {
        solver: planner.name(),
        run: r.run,
        run_seed: r.seed,
        dims: [n, nt, nu],
        time_s: Vec::new(),
        truth: Vec::new(),
        estimate: Vec::new(),
        cov: Vec::new(),
        error: Vec::new(),
        uav: Vec::new(),
        controls: Vec::new(),
        planned_objective: Vec::new(),
        status: Vec::new(),
        plan_time_s: Vec::new(),
        mean_error_m: r.mean_error(),
        final_error_m: r.final_error(),
        mean_cov_trace: r.mean_cov_trace(),
        wall_time_s: r.wall_time.as_secs_f64(),
    };
    for rec in &r.records {
        d.time_s.push(rec.step as f64 * problem.dt);
        for t in &rec.targets {
            d.truth.extend(t.truth.iter());
            d.estimate.extend(t.estimate.iter());
            for a in 0..4 {
                for b in 0..4 {
                    d.cov.push(t.cov[(a, b)]);
                }
            }
            d.error.push(t.position_error());
        }
        for u in &rec.uavs {
            d.uav
                .extend([u.x, u.y, u.speed, u.heading.to_degrees().rem_euclid(360.0)]);
        }
        if let Some(dec) = &rec.decision {
            for c in &dec.controls {
                d.controls.extend([c.accel, c.bank.to_degrees()]);
            }
            d.planned_objective.push(dec.objective);
            d.status.push(dec.status.name());
            d.plan_time_s.push(dec.plan_time.as_secs_f64());
        }
    }
    Ok(d)
}

/// One row of the Monte Carlo table (the CLI's `runs.csv`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunRow {
    /// Run index.
    pub run: usize,
    /// Seed of the run's generator.
    pub seed: u64,
    /// Mean target-location error (m).
    pub mean_error_m: f64,
    /// Error at the last step (m).
    pub final_error_m: f64,
    /// Mean of `Σ tr(P_k)`.
    pub mean_cov_trace: f64,
    /// Mean planning time per step (s).
    pub mean_plan_time_s: f64,
    /// Longest planning time of a step (s).
    pub max_plan_time_s: f64,
    /// Wall time of the run (s).
    pub wall_time_s: f64,
    /// Smallest clearance to the no-fly discs (m); NaN without one (the
    /// CLI's empty `min_clearance_m`).
    pub min_clearance_m: f64,
    /// Smallest separation margin (m); NaN without a separation.
    pub min_separation_margin_m: f64,
}

/// The planner name of `opts` (as in the Monte Carlo table).
pub fn planner_name(opts: &Options) -> CoreResult<String> {
    Ok(build_planner(opts)?.name())
}

/// Runs `runs` (indices) of a Monte Carlo study with master seed
/// `opts.seed`, in parallel; run `r` is exactly run `r` of the library's
/// (and the CLI's) `monte_carlo`. `cancel` is polled before every run.
pub fn monte_carlo_runs(
    problem: &Problem,
    opts: &Options,
    lo: LoopOptions,
    runs: &[usize],
    cancel: &AtomicBool,
) -> CoreResult<Vec<RunRow>> {
    let settings = lo.settings()?;
    // Planners are not `Sync`: each worker makes its own from this one.
    let prototype = Mutex::new(build_planner(opts)?);
    with_threads(opts.threads, || {
        runs.par_iter()
            .map_init(
                || match prototype.lock() {
                    Ok(p) => p.fresh(),
                    Err(poisoned) => poisoned.into_inner().fresh(),
                },
                |planner, &r| {
                    if cancel.load(Ordering::Relaxed) {
                        return Err(CoreError::Cancelled);
                    }
                    let res = sim::simulate(problem, planner.as_mut(), &settings, opts.seed, r)?;
                    let s = RunSummary::from(&res);
                    Ok(RunRow {
                        run: s.run,
                        seed: s.seed,
                        mean_error_m: s.mean_error,
                        final_error_m: s.final_error,
                        mean_cov_trace: s.mean_cov_trace,
                        mean_plan_time_s: s.mean_plan_time.as_secs_f64(),
                        max_plan_time_s: s.max_plan_time.as_secs_f64(),
                        wall_time_s: s.wall_time.as_secs_f64(),
                        min_clearance_m: s.min_clearance.unwrap_or(f64::NAN),
                        min_separation_margin_m: s.min_separation_margin.unwrap_or(f64::NAN),
                    })
                },
            )
            .collect()
    })
}

/// The seed of run `run` of a study with master seed `master`.
pub fn run_seed(master: u64, run: usize) -> u64 {
    sim::run_seed(master, run)
}
