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
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use uavtrack::limits;
use uavtrack::model::{Control, UavState};
use uavtrack::planner::{Planner, PlannerOptions, PlannerSettings, set_cancel_flag};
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

/// Builds a scenario from its table given as JSON text (the scenario TOML
/// format's keys and values; the Python builder's records), validated
/// exactly as TOML text is.
pub fn scenario_from_table_json(text: &str) -> CoreResult<ScenarioData> {
    let value: Value =
        serde_json::from_str(text).map_err(|e| input("scenario", format!("invalid table: {e}")))?;
    let table: toml::Table = toml::Table::try_from(value)
        .map_err(|e| input("scenario", format!("not a TOML table: {e}")))?;
    let text =
        toml::to_string(&table).map_err(|e| input("scenario", format!("not a TOML table: {e}")))?;
    let scenario = Scenario::from_toml_str(&text)?;
    Ok(ScenarioData { scenario, table })
}

/// The scenario's table as JSON text (every TOML value of a scenario has a
/// JSON form).
pub fn scenario_table_json(s: &ScenarioData) -> CoreResult<String> {
    serde_json::to_string(&s.table).map_err(|e| CoreError::Numerical(e.to_string()))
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
    /// Per UAV: `[max_range, fov_deg, fov_center_deg, detection_probability,
    /// clutter_rate]` (`max_range` infinite when unlimited; spec §10).
    pub uav_footprints: Vec<[f64; 5]>,
    /// The closed loop's data association (`known` or `gnn`).
    pub association: &'static str,
    /// The chi-square gate probability of `gnn`.
    pub gate_probability: f64,
    /// Per target: mean `(px, py, vx, vy)`, covariance (row-major 4×4), `q`.
    pub targets: Vec<([f64; 4], [f64; 16], f64)>,
    /// Gravity (m/s²).
    pub gravity: f64,
    /// Discrete action levels `(accels, banks_deg)`, if the scenario has
    /// them.
    pub discrete: Option<(Vec<f64>, Vec<f64>)>,
    /// Constant wind `(vx, vy)` (m/s).
    pub wind: [f64; 2],
    /// Obstacles `(x, y, radius, no_fly, occludes)`, in scenario order.
    pub obstacles: Vec<(f64, f64, f64, bool, bool)>,
    /// Minimum distance between every pair of UAVs (m; 0: none).
    pub min_separation: f64,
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
        uav_footprints: p
            .uavs
            .iter()
            .map(|u| {
                let f = &u.sensor.footprint;
                [
                    f.max_range,
                    f.fov.to_degrees(),
                    f.fov_center.to_degrees(),
                    u.sensor.detection_probability,
                    u.sensor.clutter_rate,
                ]
            })
            .collect(),
        association: p.tracker.association.name(),
        gate_probability: p.tracker.gate_probability,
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
        wind: [p.environment.wind[0], p.environment.wind[1]],
        obstacles: p
            .environment
            .obstacles
            .iter()
            .map(|o| (o.center[0], o.center[1], o.radius, o.no_fly, o.occludes))
            .collect(),
        min_separation: p.environment.min_separation,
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
            polished_starts: None,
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

/// The worker threads of one call: a rayon pool whose every thread
/// carries the pool's cancel flag (see
/// [`uavtrack::planner::set_cancel_flag`]), checked out of a per-process
/// cache of idle pools for the length of the call and returned to it after.
///
/// Never rayon's global pool: a process made by `fork` has none of its
/// parent's threads, so a pool built before the fork would wait forever in
/// the child for workers that do not exist. The cache belongs to the
/// process that built it: a child (another pid) starts a new one and
/// forgets its parent's pools without touching them.
pub struct Pool {
    pool: Option<rayon::ThreadPool>,
    flag: Arc<AtomicBool>,
    threads: Option<usize>,
    /// Whether the pool is idle and may serve another call.
    reusable: bool,
}

type Idle = (Option<usize>, rayon::ThreadPool, Arc<AtomicBool>);

/// Idle pools of this process: `(pid, pools)`.
static IDLE: Mutex<(u32, Vec<Idle>)> = Mutex::new((0, Vec::new()));

/// At most this many idle pools are kept.
const MAX_IDLE: usize = 4;

fn idle_pools() -> std::sync::MutexGuard<'static, (u32, Vec<Idle>)> {
    let mut g = IDLE.lock().unwrap_or_else(|p| p.into_inner());
    let pid = std::process::id();
    if g.0 != pid {
        // A forked child: its parent's pools have no threads here.
        std::mem::forget(std::mem::take(&mut g.1));
        g.0 = pid;
    }
    g
}

impl Pool {
    /// A pool of `threads` workers (`None`: rayon's default, all cores or
    /// `RAYON_NUM_THREADS`), its cancel flag lowered.
    pub fn checkout(threads: Option<usize>) -> CoreResult<Pool> {
        if let Some(n) = threads {
            if n == 0 {
                return Err(input("threads", "must be >= 1, got 0"));
            }
            limits::check_size("threads", n as u64, limits::MAX_THREADS as u64)?;
        }
        let cached = {
            let mut g = idle_pools();
            g.1.iter()
                .position(|(t, _, _)| *t == threads)
                .map(|i| g.1.swap_remove(i))
        };
        let (pool, flag) = match cached {
            Some((_, pool, flag)) => (pool, flag),
            None => {
                let flag = Arc::new(AtomicBool::new(false));
                let carried = flag.clone();
                let mut builder = rayon::ThreadPoolBuilder::new()
                    .thread_name(|i| format!("uavtrack-{i}"))
                    .start_handler(move |_| {
                        set_cancel_flag(Some(carried.clone()));
                    });
                if let Some(n) = threads {
                    builder = builder.num_threads(n);
                }
                let pool = builder.build().map_err(|e| {
                    CoreError::Numerical(format!("cannot start the worker threads: {e}"))
                })?;
                (pool, flag)
            }
        };
        flag.store(false, Ordering::Relaxed);
        Ok(Pool {
            pool: Some(pool),
            flag,
            threads,
            reusable: true,
        })
    }

    /// The cancel flag every worker of the pool carries.
    pub fn flag(&self) -> &Arc<AtomicBool> {
        &self.flag
    }

    /// Runs `f` on one of the pool's workers (its parallel iterators use
    /// the pool) without waiting for it.
    pub fn spawn(&self, f: impl FnOnce() + Send + 'static) {
        if let Some(p) = &self.pool {
            p.spawn(f);
        }
    }

    /// The pool may still be busy (a call did not stop in time): it is not
    /// returned to the cache.
    pub fn discard(&mut self) {
        self.reusable = false;
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        if let Some(pool) = self.pool.take() {
            if self.reusable {
                let mut g = idle_pools();
                if g.1.len() < MAX_IDLE {
                    g.1.push((self.threads, pool, self.flag.clone()));
                }
            }
        }
    }
}

/// Runs `f` (on a worker of a [`Pool`], whose flag is `cancel`) and
/// reports [`CoreError::Cancelled`] when the flag was raised meanwhile:
/// the solvers inside stopped early and their result is not the answer.
pub fn with_threads<T>(cancel: &AtomicBool, f: impl FnOnce() -> T) -> CoreResult<T> {
    let out = f();
    if cancel.load(Ordering::Relaxed) {
        return Err(CoreError::Cancelled);
    }
    Ok(out)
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
    /// The plan evaluated: path, posterior covariances, feasibility.
    pub eval: EvalData,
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

/// What evaluating a plan gives (the CLI's `evaluate --json`, plus the
/// predicted covariances).
#[derive(Debug, Clone)]
pub struct EvalData {
    /// `J` of the plan.
    pub objective: f64,
    /// Per-step costs `(H,)`.
    pub step_costs: Vec<f64>,
    /// Largest violation of the scenario's constraints by the plan (0:
    /// feasible), as the CLI's JSON reports it.
    pub violation: f64,
    /// Predicted UAV states `(n_uavs, H+1, 4)`: x, y, speed, heading (deg).
    pub uav_path: Vec<f64>,
    /// Predicted posterior covariances `(n_targets, H, 4, 4)` of steps
    /// `1..=H`.
    pub posterior_covs: Vec<f64>,
    /// `[n_uavs, n_targets, H]`.
    pub dims: [usize; 3],
}

/// `J`, the per-step costs, the feasibility, the predicted UAV path and
/// the posterior covariances of a plan.
pub fn evaluate(problem: &Problem, plan: &Plan) -> CoreResult<EvalData> {
    let mut obj = NboObjective::new(problem);
    let j = obj.value(&plan.to_flat(), Parametrization::Controls);
    if !j.is_finite() {
        return Err(CoreError::Numerical(
            "the objective is not finite for this plan".into(),
        ));
    }
    let (nu, nt, h) = (problem.uavs.len(), problem.targets.len(), problem.horizon);
    let mut uav_path = Vec::with_capacity(nu * (h + 1) * 4);
    for jj in 0..nu {
        for s in obj.trajectory(jj) {
            uav_path.extend([s.x, s.y, s.speed, s.heading.to_degrees()]);
        }
    }
    let mut posterior_covs = Vec::with_capacity(nt * h * 16);
    for i in 0..nt {
        for k in 1..=h {
            let c = obj.posterior(i, k);
            for r in 0..4 {
                for q in 0..4 {
                    posterior_covs.push(c[(r, q)]);
                }
            }
        }
    }
    Ok(EvalData {
        objective: j,
        step_costs: obj.step_costs().to_vec(),
        violation: problem.violation(plan),
        uav_path,
        posterior_covs,
        dims: [nu, nt, h],
    })
}

/// One planning call (the CLI's `plan`), `warm` the initial plan.
pub fn plan(
    problem: &Problem,
    opts: &Options,
    warm: Option<&Plan>,
    cancel: &Arc<AtomicBool>,
) -> CoreResult<PlanData> {
    let mut planner = build_planner(opts)?;
    let outcome = with_threads(cancel, || planner.plan(problem, warm))??;
    let eval = evaluate(problem, &outcome.plan)?;
    let step_costs = eval.step_costs.clone();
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
    let violation = eval.violation;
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
        eval,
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
    /// Clearance to the no-fly discs of each record `(N+1,)` (m; NaN
    /// without no-fly discs).
    pub clearance_m: Vec<f64>,
    /// Separation margin of each record `(N+1,)` (m; NaN without a
    /// separation constraint).
    pub separation_margin_m: Vec<f64>,
    /// OSPA distance of each record `(N+1,)` (m; spec §10).
    pub ospa_m: Vec<f64>,
    /// Swap (1) or not (0) at each record `(N+1,)`.
    pub swaps: Vec<i64>,
    /// Missed share of each record `(N+1,)` (NaN where no pair was covered,
    /// e.g. at step 0).
    pub missed_share: Vec<f64>,
    /// False alarms that updated a track at each record `(N+1,)`.
    pub false_updates: Vec<i64>,
    /// Smallest clearance over the run (NaN without no-fly discs).
    pub min_clearance_m: f64,
    /// Smallest separation margin over the run (NaN without one).
    pub min_separation_margin_m: f64,
    /// Summary figures (as the CLI's `simulate --json`).
    pub mean_error_m: f64,
    /// Error at the last step (m).
    pub final_error_m: f64,
    /// Mean of `Σ tr(P_k)` over steps `1..=N`.
    pub mean_cov_trace: f64,
    /// Mean OSPA distance over steps `1..=N` (m).
    pub mean_ospa_m: f64,
    /// Steps with a swap.
    pub total_swaps: usize,
    /// Missed share of the run (NaN where no pair was covered).
    pub run_missed_share: f64,
    /// False alarms that updated a track over the run.
    pub total_false_updates: usize,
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
    /// What the planner is blind to (the truth keeps everything).
    pub view: uavtrack::sim::PlannerView,
}

impl LoopOptions {
    fn settings(&self) -> CoreResult<SimSettings> {
        if self.steps == 0 {
            return Err(input("steps", "must be >= 1, got 0"));
        }
        Ok(SimSettings {
            steps: self.steps,
            warm_start: self.warm_start,
            planner_view: self.view,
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
    cancel: &Arc<AtomicBool>,
) -> CoreResult<SimData> {
    let settings = lo.settings()?;
    let mut planner = build_planner(opts)?;
    let r = with_threads(cancel, || {
        sim::simulate(problem, planner.as_mut(), &settings, opts.seed, run)
    })??;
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
        clearance_m: Vec::new(),
        separation_margin_m: Vec::new(),
        ospa_m: Vec::new(),
        swaps: Vec::new(),
        missed_share: Vec::new(),
        false_updates: Vec::new(),
        mean_ospa_m: r.mean_ospa(),
        total_swaps: r.swaps(),
        run_missed_share: r.missed_share().unwrap_or(f64::NAN),
        total_false_updates: r.false_updates(),
        min_clearance_m: r.min_clearance().unwrap_or(f64::NAN),
        min_separation_margin_m: r.min_separation_margin().unwrap_or(f64::NAN),
        mean_error_m: r.mean_error(),
        final_error_m: r.final_error(),
        mean_cov_trace: r.mean_cov_trace(),
        wall_time_s: r.wall_time.as_secs_f64(),
    };
    for rec in &r.records {
        d.time_s.push(rec.step as f64 * problem.dt);
        d.clearance_m.push(rec.clearance.unwrap_or(f64::NAN));
        d.separation_margin_m
            .push(rec.separation_margin.unwrap_or(f64::NAN));
        d.ospa_m.push(rec.ospa);
        d.swaps.push(i64::from(rec.swap));
        d.missed_share
            .push(rec.scans.missed_share().unwrap_or(f64::NAN));
        d.false_updates.push(rec.scans.false_updates as i64);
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
    /// Mean OSPA distance (m; spec §10).
    pub ospa_m: f64,
    /// Steps with a swap.
    pub swaps: usize,
    /// Share of the covered (UAV, target) pairs missed; NaN where none was
    /// covered (the CLI's empty `missed_share`).
    pub missed_share: f64,
    /// False alarms that updated a track.
    pub false_updates: usize,
}

/// The planner name of `opts` (as in the Monte Carlo table).
pub fn planner_name(opts: &Options) -> CoreResult<String> {
    Ok(build_planner(opts)?.name())
}

/// The Monte Carlo table's row of a run summary.
pub fn row_of(s: &RunSummary) -> RunRow {
    RunRow {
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
        ospa_m: s.mean_ospa,
        swaps: s.swaps,
        missed_share: s.missed_share.unwrap_or(f64::NAN),
        false_updates: s.false_updates,
    }
}

/// One record of a run's per-step table: step `k = 0..=N`, its time (s),
/// the target-location error averaged over the targets (m),
/// `Σ_targets tr(P_k)` and the sensing metrics of spec §10.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRow {
    /// Step index.
    pub step: usize,
    /// Time (s).
    pub time_s: f64,
    /// Mean target-location error (m).
    pub error_m: f64,
    /// Sum of the covariance traces.
    pub cov_trace: f64,
    /// OSPA distance (m; spec §10).
    pub ospa_m: f64,
    /// Swap (1) or not (0).
    pub swaps: usize,
    /// Missed share (NaN where no pair was covered).
    pub missed_share: f64,
    /// False alarms that updated a track.
    pub false_updates: usize,
}

/// One finished run: its summary and, when asked, its per-step table.
#[derive(Debug, Clone)]
pub struct RunOut {
    /// The summary (the row of `runs.csv`).
    pub summary: RunSummary,
    /// The per-step table, `N + 1` rows (empty unless asked for).
    pub steps: Vec<StepRow>,
}

impl RunOut {
    /// The row of the Monte Carlo table.
    pub fn row(&self) -> RunRow {
        row_of(&self.summary)
    }
}

/// Runs `runs` (indices) of a Monte Carlo study with master seed
/// `opts.seed`, in parallel; run `r` is exactly run `r` of the library's
/// (and the CLI's) `monte_carlo`. `cancel` is polled before every run, and
/// a run during which it was raised is dropped (its plans were cut short):
/// `on_run` sees only complete runs.
pub fn monte_carlo_runs(
    problem: &Problem,
    opts: &Options,
    lo: LoopOptions,
    runs: &[usize],
    per_step: bool,
    on_run: &(dyn Fn(&RunSummary) + Sync),
    cancel: &Arc<AtomicBool>,
) -> CoreResult<Vec<RunOut>> {
    let settings = lo.settings()?;
    // Planners are not `Sync`: each worker makes its own from this one.
    let prototype = Mutex::new(build_planner(opts)?);
    let dt = problem.dt;
    with_threads(cancel, || {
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
                    if cancel.load(Ordering::Relaxed) {
                        return Err(CoreError::Cancelled);
                    }
                    let summary = RunSummary::from(&res);
                    on_run(&summary);
                    let steps = if per_step {
                        res.records
                            .iter()
                            .map(|rec| StepRow {
                                step: rec.step,
                                time_s: rec.step as f64 * dt,
                                error_m: rec.mean_error(),
                                cov_trace: rec.total_cov_trace(),
                                ospa_m: rec.ospa,
                                swaps: usize::from(rec.swap),
                                missed_share: rec.scans.missed_share().unwrap_or(f64::NAN),
                                false_updates: rec.scans.false_updates,
                            })
                            .collect()
                    } else {
                        Vec::new()
                    };
                    Ok(RunOut { summary, steps })
                },
            )
            .collect()
    })?
}

/// A Monte Carlo study recorded in a folder, as the CLI's `montecarlo
/// --out DIR [--resume]` records it: `DIR` locked for the call,
/// `manifest.json` (the arguments that fix the numbers), `runs.jsonl` (each
/// finished run appended at once), then `runs.csv` and `cdf.png` / `.svg`.
/// With `resume`, the runs recorded by an earlier, interrupted call with
/// the same arguments are taken from the journal and only the missing ones
/// run; other arguments are refused naming them.
pub struct StudyOut {
    /// Per planner: its name and the summaries of runs `0..runs`.
    pub planners: Vec<(String, Vec<RunSummary>)>,
    /// Runs taken from the journal.
    pub resumed: usize,
    /// The files written.
    pub files: Vec<String>,
}

fn report_err(e: uavtrack_report::ReportError) -> CoreError {
    match e {
        uavtrack_report::ReportError::Library(l) => l.into(),
        other => input("out", other),
    }
}

/// Runs (or resumes) the study of every planner of `opts` in `dir`.
#[allow(clippy::too_many_arguments)]
pub fn monte_carlo_study(
    scenario: &ScenarioData,
    problem: &Problem,
    opts: &[Options],
    lo: LoopOptions,
    runs: usize,
    dir: &std::path::Path,
    resume: bool,
    cancel: &Arc<AtomicBool>,
) -> CoreResult<StudyOut> {
    use std::collections::HashMap;
    use uavtrack_report::resume::{self, DirLock, Manifest, Mode, RunRecord};
    if runs == 0 {
        return Err(input("runs", "must be >= 1, got 0"));
    }
    lo.settings()?;
    let names = opts
        .iter()
        .map(planner_name)
        .collect::<CoreResult<Vec<_>>>()?;
    let first = opts
        .first()
        .ok_or_else(|| input("solver", "expected a solver"))?;
    let _lock = DirLock::acquire(dir).map_err(report_err)?;
    // The arguments that fix the numbers (the planner settings of the
    // first planner stand for all: they differ only in `solver`).
    let mut manifest = Manifest::new()
        .with("command", "montecarlo (python)")
        .with(
            "scenario_sha256",
            resume::sha256_hex(format!("{:?}", scenario.scenario).as_bytes()),
        )
        .with("scenario", &scenario.scenario.name)
        .with("planners", names.join(","))
        .with_fields("planner", first)
        .without("planner.solver")
        .without("planner.threads")
        .with("runs", runs)
        .with("steps", lo.steps)
        .with("warm_start", lo.warm_start)
        .with("seed", first.seed);
    if lo.view != uavtrack::sim::PlannerView::Aware {
        manifest = manifest.with("planner_view", lo.view.name());
    }
    let mode = if resume { Mode::Resume } else { Mode::Fresh };
    let study = resume::open_study(dir, &manifest, runs * opts.len(), mode).map_err(report_err)?;
    let mut done: HashMap<(String, usize), RunSummary> = study
        .done
        .into_iter()
        .map(|r| ((r.planner, r.summary.run), r.summary))
        .collect();
    let resumed = done.len();
    let mut planners = Vec::new();
    for (o, name) in opts.iter().zip(&names) {
        let missing: Vec<usize> = (0..runs)
            .filter(|r| !done.contains_key(&(name.clone(), *r)))
            .collect();
        let record = |s: &RunSummary| {
            study.journal.append(&RunRecord {
                planner: name.clone(),
                summary: *s,
            });
        };
        for out in monte_carlo_runs(problem, o, lo, &missing, false, &record, cancel)? {
            done.insert((name.clone(), out.summary.run), out.summary);
        }
        planners.push((
            name.clone(),
            (0..runs)
                .map(|r| done[&(name.clone(), r)])
                .collect::<Vec<_>>(),
        ));
    }
    study.journal.finish().map_err(report_err)?;
    let results: Vec<(String, sim::MonteCarloResult)> = planners
        .iter()
        .map(|(n, rs)| {
            (
                n.clone(),
                sim::MonteCarloResult {
                    planner: n.clone(),
                    runs: rs.clone(),
                    wall_time: std::time::Duration::ZERO,
                },
            )
        })
        .collect();
    let refs: Vec<(&str, &sim::MonteCarloResult)> =
        results.iter().map(|(n, m)| (n.as_str(), m)).collect();
    let csv = dir.join("runs.csv");
    uavtrack_report::sim::monte_carlo_table(&refs)
        .write_csv(&csv)
        .map_err(report_err)?;
    let title = format!(
        "Monte Carlo, {runs} runs × {} steps (H = {})",
        lo.steps, problem.horizon
    );
    let [png, svg] = uavtrack_report::sim::cdf_chart(&title, &refs)
        .render(&dir.join("cdf"))
        .map_err(report_err)?;
    Ok(StudyOut {
        planners,
        resumed,
        files: [csv, png, svg]
            .iter()
            .map(|p| p.display().to_string())
            .collect(),
    })
}

/// The seed of run `run` of a study with master seed `master`.
pub fn run_seed(master: u64, run: usize) -> u64 {
    sim::run_seed(master, run)
}
