//! `uavtrack._uavtrack`: the native module of the `uavtrack` Python package.
//!
//! A thin layer (as Clarabel and polars bind Rust): every function converts
//! its Python inputs into owned Rust values, runs the library call on a
//! worker thread with the GIL released (`Python::detach`), polls for Ctrl-C
//! while it waits, and converts the result back into numpy arrays and plain
//! dicts. Every call into the library goes through `core.rs`. The public,
//! documented Python API is in `python/uavtrack/` (this module is private).

mod core;

use crate::core::{CoreError, CoreResult, LoopOptions, Options, ScenarioData};
use numpy::ndarray::IxDyn;
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyType};
use serde_json::Value;
use std::panic::AssertUnwindSafe;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{RecvTimeoutError, channel};
use std::time::Duration;

// ------------------------------------------------------------------ errors

/// The exception class `name` of `uavtrack._errors` raised with `msg`.
fn py_error(py: Python<'_>, name: &str, msg: String) -> PyErr {
    match py
        .import("uavtrack._errors")
        .and_then(|m| m.getattr(name))
        .and_then(|c| c.cast_into::<PyType>().map_err(PyErr::from))
    {
        Ok(cls) => PyErr::from_type(cls, msg),
        Err(e) => e,
    }
}

fn to_py(py: Python<'_>, e: CoreError) -> PyErr {
    match e {
        CoreError::Input(m) => py_error(py, "InputError", m),
        CoreError::Numerical(m) => py_error(py, "NumericalError", m),
        CoreError::Cancelled => pyo3::exceptions::PyKeyboardInterrupt::new_err("cancelled"),
    }
}

fn input_err(py: Python<'_>, key: &str, msg: impl std::fmt::Display) -> PyErr {
    py_error(py, "InputError", format!("{key}: {msg}"))
}

/// How often the waiting thread takes the GIL back to let Python handle
/// signals and asynchronous exceptions.
const POLL: Duration = Duration::from_millis(20);

/// How long, after an interrupt, the waiting thread waits for the
/// computation to stop (it stops at its next deadline check, within
/// milliseconds) before returning without it.
const STOP_WAIT: Duration = Duration::from_secs(2);

/// Runs `f` on a worker of a pool of `threads` threads (`core::Pool`)
/// with the GIL released; every [`POLL`] the GIL is taken back briefly to
/// let Python handle signals (Ctrl-C) and a `KeyboardInterrupt` raised in
/// this thread from Python. On an interrupt the pool's cancel flag (the
/// argument of `f`) is raised: the solvers inside `f` see it at their next
/// deadline check and return; this function waits for that (at most
/// [`STOP_WAIT`]) and re-raises the exception, so no computation outlives
/// the call. A panic in the library becomes `uavtrack.InternalError`.
fn run_detached<T: Send + 'static>(
    py: Python<'_>,
    threads: Option<usize>,
    f: impl FnOnce(&Arc<AtomicBool>) -> CoreResult<T> + Send + 'static,
) -> PyResult<T> {
    let mut pool = core::Pool::checkout(threads).map_err(|e| to_py(py, e))?;
    let (tx, rx) = channel();
    let flag = pool.flag().clone();
    pool.spawn(move || {
        let r = std::panic::catch_unwind(AssertUnwindSafe(|| f(&flag)));
        let _ = tx.send(r);
    });
    let mut rx = rx;
    loop {
        let (back, got) = py.detach(move || {
            let g = rx.recv_timeout(POLL);
            (rx, g)
        });
        rx = back;
        match got {
            Ok(Ok(r)) => return r.map_err(|e| to_py(py, e)),
            Ok(Err(panic)) => {
                let msg = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown panic".into());
                return Err(py_error(
                    py,
                    "InternalError",
                    format!("internal error in uavtrack: {msg}"),
                ));
            }
            Err(RecvTimeoutError::Timeout) => {
                if let Err(e) = interrupted(py) {
                    pool.flag().store(true, Ordering::Relaxed);
                    let stopped = py.detach(move || rx.recv_timeout(STOP_WAIT).is_ok());
                    if !stopped {
                        pool.discard();
                    }
                    return Err(e);
                }
            }
            Err(RecvTimeoutError::Disconnected) => {
                pool.discard();
                return Err(py_error(
                    py,
                    "InternalError",
                    "the worker thread ended without a result".into(),
                ));
            }
        }
    }
}

/// A pending signal (Ctrl-C, main thread) or an asynchronous exception
/// raised in this thread (`PyThreadState_SetAsyncExc`, e.g. a
/// `KeyboardInterrupt` sent from another Python thread): the latter is
/// delivered only while Python code runs, so a no-op Python function is
/// called.
fn interrupted(py: Python<'_>) -> PyResult<()> {
    py.check_signals()?;
    py.import("uavtrack._errors")?
        .getattr("_checkpoint")?
        .call0()?;
    Ok(())
}

// ------------------------------------------------------------- conversions

fn array<'py>(py: Python<'py>, v: Vec<f64>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, v).reshape(IxDyn(shape))?.into_any())
}

fn owned(a: &PyReadonlyArrayDyn<'_, f64>) -> (Vec<f64>, Vec<usize>) {
    (a.as_array().iter().copied().collect(), a.shape().to_vec())
}

fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(json_to_py(py, x)?)?;
            }
            l.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

fn get<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?
        .ok_or_else(|| PyTypeError::new_err(format!("missing option '{key}'")))
}

fn count(py: Python<'_>, d: &Bound<'_, PyDict>, key: &str) -> PyResult<usize> {
    let v: i128 = get(d, key)?
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("{key}: expected an integer")))?;
    usize::try_from(v).map_err(|_| input_err(py, key, format!("must be >= 0, got {v}")))
}

/// The planner options of the Python call (every key is passed by the
/// Python layer).
fn options(py: Python<'_>, d: &Bound<'_, PyDict>) -> PyResult<Options> {
    let known = [
        "solver",
        "algorithm",
        "starts",
        "seed",
        "k",
        "weight",
        "node_budget",
        "tree_method",
        "leaves",
        "time_limit",
        "gap",
        "threads",
    ];
    for k in d.keys() {
        let k: String = k.extract()?;
        if !known.contains(&k.as_str()) {
            return Err(PyTypeError::new_err(format!("unknown option '{k}'")));
        }
    }
    let seed: i128 = get(d, "seed")?
        .extract()
        .map_err(|_| PyTypeError::new_err("seed: expected an integer"))?;
    let seed = u64::try_from(seed)
        .map_err(|_| input_err(py, "seed", format!("must be in [0, 2^64), got {seed}")))?;
    let weight: f64 = get(d, "weight")?
        .extract()
        .map_err(|_| PyTypeError::new_err("weight: expected a number"))?;
    let node_budget = match get(d, "node_budget")? {
        v if v.is_none() => None,
        _ => Some(count(py, d, "node_budget")? as u64),
    };
    let time_limit = match get(d, "time_limit")? {
        v if v.is_none() => None,
        v => Some(
            v.extract::<f64>()
                .map_err(|_| PyTypeError::new_err("time_limit: expected a number of seconds"))?,
        ),
    };
    // `gap` is optional in the dict (older callers do not pass it).
    let gap = match d.get_item("gap")? {
        Some(v) if !v.is_none() => Some(
            v.extract::<f64>()
                .map_err(|_| PyTypeError::new_err("gap: expected a number"))?,
        ),
        _ => None,
    };
    let threads = match get(d, "threads")? {
        v if v.is_none() => None,
        _ => Some(count(py, d, "threads")?),
    };
    let text = |key: &str| -> PyResult<String> {
        get(d, key)?
            .extract()
            .map_err(|_| PyTypeError::new_err(format!("{key}: expected a string")))
    };
    Ok(Options {
        solver: text("solver")?,
        algorithm: text("algorithm")?,
        starts: count(py, d, "starts")?,
        seed,
        k: count(py, d, "k")?,
        weight,
        node_budget,
        tree_method: text("tree_method")?,
        leaves: count(py, d, "leaves")?,
        time_limit,
        gap,
        threads,
    })
}

// --------------------------------------------------------------- scenarios

/// A validated scenario (the native half of `uavtrack.Scenario`).
#[pyclass(frozen, module = "uavtrack._uavtrack", name = "NativeScenario")]
struct NativeScenario {
    data: ScenarioData,
}

fn wrap(py: Python<'_>, r: CoreResult<ScenarioData>) -> PyResult<NativeScenario> {
    r.map(|data| NativeScenario { data })
        .map_err(|e| to_py(py, e))
}

#[pymethods]
impl NativeScenario {
    #[staticmethod]
    fn from_toml(py: Python<'_>, text: &str) -> PyResult<Self> {
        wrap(py, core::scenario_from_toml(text))
    }

    #[staticmethod]
    fn from_table_json(py: Python<'_>, text: &str) -> PyResult<Self> {
        wrap(py, core::scenario_from_table_json(text))
    }

    fn table_json(&self, py: Python<'_>) -> PyResult<String> {
        core::scenario_table_json(&self.data).map_err(|e| to_py(py, e))
    }

    #[staticmethod]
    fn load(py: Python<'_>, path: &str) -> PyResult<Self> {
        wrap(py, core::scenario_load(path))
    }

    #[staticmethod]
    fn preset_text(py: Python<'_>, name: &str) -> PyResult<&'static str> {
        core::preset_text(name).map_err(|e| to_py(py, e))
    }

    #[staticmethod]
    fn preset_names() -> Vec<&'static str> {
        core::preset_names()
    }

    fn to_toml(&self) -> String {
        core::scenario_to_toml(&self.data)
    }

    fn with_horizon(&self, py: Python<'_>, horizon: i128) -> PyResult<Self> {
        let h = usize::try_from(horizon)
            .map_err(|_| input_err(py, "horizon", format!("must be >= 1, got {horizon}")))?;
        wrap(py, core::scenario_with_horizon(&self.data, h))
    }

    /// New UAV states `(n_uavs, 4)` `[x, y, speed, heading_rad]` and/or
    /// target means `(n_targets, 4)` and covariances `(n_targets, 4, 4)`.
    #[pyo3(signature = (uav_states=None, target_means=None, target_covs=None))]
    fn with_state(
        &self,
        py: Python<'_>,
        uav_states: Option<PyReadonlyArrayDyn<'_, f64>>,
        target_means: Option<PyReadonlyArrayDyn<'_, f64>>,
        target_covs: Option<PyReadonlyArrayDyn<'_, f64>>,
    ) -> PyResult<Self> {
        let facts = core::scenario_facts(&self.data);
        let uavs = match uav_states {
            None => None,
            Some(a) => {
                let (v, s) = owned(&a);
                if s.len() != 2 || s[1] != 4 {
                    return Err(input_err(
                        py,
                        "uav_states",
                        format!("expected shape (n_uavs, 4), got {s:?}"),
                    ));
                }
                Some(
                    v.chunks(4)
                        .map(|c| [c[0], c[1], c[2], c[3]])
                        .collect::<Vec<_>>(),
                )
            }
        };
        let targets = match (target_means, target_covs) {
            (None, None) => None,
            (Some(m), Some(c)) => {
                let (mv, ms) = owned(&m);
                let (cv, cs) = owned(&c);
                if ms.len() != 2 || ms[1] != 4 {
                    return Err(input_err(
                        py,
                        "target_means",
                        format!("expected shape (n_targets, 4), got {ms:?}"),
                    ));
                }
                if cs.len() != 3 || cs[1] != 4 || cs[2] != 4 || cs[0] != ms[0] {
                    return Err(input_err(
                        py,
                        "target_covs",
                        format!("expected shape ({}, 4, 4), got {cs:?}", ms[0]),
                    ));
                }
                Some(
                    mv.chunks(4)
                        .zip(cv.chunks(16))
                        .map(|(m, c)| {
                            let mut cc = [0.0; 16];
                            cc.copy_from_slice(c);
                            ([m[0], m[1], m[2], m[3]], cc)
                        })
                        .collect::<Vec<_>>(),
                )
            }
            _ => {
                return Err(input_err(
                    py,
                    "target_covs",
                    "target_means and target_covs go together",
                ));
            }
        };
        let _ = facts;
        wrap(
            py,
            core::scenario_with_state(&self.data, uavs.as_deref(), targets.as_deref()),
        )
    }

    /// Exact current state: `(uav_states (n, 4) with heading in rad,
    /// target_means (m, 4), target_covs (m, 4, 4))`.
    fn state<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let p = &self.data.scenario.problem;
        let u: Vec<f64> = p
            .uavs
            .iter()
            .flat_map(|u| [u.state.x, u.state.y, u.state.speed, u.state.heading])
            .collect();
        let f = core::scenario_facts(&self.data);
        let m: Vec<f64> = f.targets.iter().flat_map(|t| t.0).collect();
        let c: Vec<f64> = f.targets.iter().flat_map(|t| t.1).collect();
        let (nu, nt) = (f.n_uavs, f.n_targets);
        Ok((
            array(py, u, &[nu, 4])?,
            array(py, m, &[nt, 4])?,
            array(py, c, &[nt, 4, 4])?,
        ))
    }

    /// Every fixed figure of the scenario as a dict of numbers and arrays.
    fn facts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let f = core::scenario_facts(&self.data);
        let d = PyDict::new(py);
        d.set_item("name", &f.name)?;
        d.set_item("horizon", f.horizon)?;
        d.set_item("dt", f.dt)?;
        d.set_item("gravity", f.gravity)?;
        d.set_item("n_uavs", f.n_uavs)?;
        d.set_item("n_targets", f.n_targets)?;
        d.set_item("objective_kind", f.objective_kind)?;
        let nu = f.n_uavs;
        let nt = f.n_targets;
        d.set_item(
            "uav_limits",
            array(
                py,
                f.uav_limits.iter().flatten().copied().collect(),
                &[nu, 5],
            )?,
        )?;
        d.set_item(
            "uav_states",
            array(
                py,
                f.uav_states.iter().flatten().copied().collect(),
                &[nu, 4],
            )?,
        )?;
        d.set_item(
            "uav_sensors",
            array(
                py,
                f.uav_sensors.iter().flatten().copied().collect(),
                &[nu, 3],
            )?,
        )?;
        d.set_item(
            "uav_footprints",
            array(
                py,
                f.uav_footprints.iter().flatten().copied().collect(),
                &[nu, 5],
            )?,
        )?;
        d.set_item("association", f.association)?;
        d.set_item("gate_probability", f.gate_probability)?;
        match &f.discrete {
            Some((a, b)) => {
                d.set_item("discrete_accels", PyArray1::from_vec(py, a.clone()))?;
                d.set_item("discrete_banks_deg", PyArray1::from_vec(py, b.clone()))?;
            }
            None => {
                d.set_item("discrete_accels", py.None())?;
                d.set_item("discrete_banks_deg", py.None())?;
            }
        }
        d.set_item("wind", PyArray1::from_vec(py, f.wind.to_vec()))?;
        let obstacles = PyList::empty(py);
        for (x, y, radius, no_fly, occludes) in &f.obstacles {
            let o = PyDict::new(py);
            o.set_item("x", x)?;
            o.set_item("y", y)?;
            o.set_item("radius", radius)?;
            o.set_item("no_fly", no_fly)?;
            o.set_item("occludes", occludes)?;
            obstacles.append(o)?;
        }
        d.set_item("obstacles", obstacles)?;
        d.set_item("min_separation", f.min_separation)?;
        d.set_item(
            "process_noise",
            array(py, f.targets.iter().map(|t| t.2).collect(), &[nt])?,
        )?;
        Ok(d)
    }

    #[getter]
    fn name(&self) -> String {
        self.data.scenario.name.clone()
    }
    #[getter]
    fn horizon(&self) -> usize {
        self.data.scenario.problem.horizon
    }
    #[getter]
    fn dt(&self) -> f64 {
        self.data.scenario.problem.dt
    }
    #[getter]
    fn n_uavs(&self) -> usize {
        self.data.scenario.problem.uavs.len()
    }
    #[getter]
    fn n_targets(&self) -> usize {
        self.data.scenario.problem.targets.len()
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<NativeScenario>()
            .map(|o| o.get().data == self.data)
            .unwrap_or(false)
    }
}

// --------------------------------------------------------------- functions

/// One planning call; returns a dict of the result's fields.
#[pyfunction]
#[pyo3(signature = (scenario, options, initial=None))]
fn plan<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, NativeScenario>,
    options: &Bound<'py, PyDict>,
    initial: Option<PyReadonlyArrayDyn<'py, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let opts = self::options(py, options)?;
    let problem = scenario.get().data.scenario.problem.clone();
    let warm = match initial {
        None => None,
        Some(a) => {
            let (v, s) = owned(&a);
            Some(core::plan_from_array(&problem, &v, &s).map_err(|e| to_py(py, e))?)
        }
    };
    opts.check().map_err(|e| to_py(py, e))?;
    let threads = opts.threads;
    let r = run_detached(py, threads, move |c| {
        core::plan(&problem, &opts, warm.as_ref(), c)
    })?;
    let d = PyDict::new(py);
    d.set_item("solver", &r.solver)?;
    d.set_item("status", r.status)?;
    d.set_item("objective", r.objective)?;
    d.set_item("controls", array(py, r.controls, &r.shape)?)?;
    let h = r.step_costs.len();
    d.set_item("step_costs", array(py, r.step_costs, &[h])?)?;
    d.set_item("solve_time_s", r.solve_time_s)?;
    set_eval(py, &d, &r.eval)?;
    d.set_item("info", json_to_py(py, &Value::Object(r.info))?)?;
    Ok(d)
}

/// The path, covariances and feasibility of an evaluated plan.
fn set_eval(py: Python<'_>, d: &Bound<'_, PyDict>, e: &core::EvalData) -> PyResult<()> {
    let [nu, nt, h] = e.dims;
    d.set_item("feasible", e.violation == 0.0)?;
    d.set_item("violation", e.violation)?;
    d.set_item("uav_path", array(py, e.uav_path.clone(), &[nu, h + 1, 4])?)?;
    d.set_item(
        "posterior_covs",
        array(py, e.posterior_covs.clone(), &[nt, h, 4, 4])?,
    )?;
    Ok(())
}

/// The evaluation of a `(n_uavs, H, 2)` plan: a dict of `objective`,
/// `step_costs`, `feasible`, `violation`, `uav_path`, `posterior_covs`.
#[pyfunction]
fn evaluate<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, NativeScenario>,
    controls: PyReadonlyArrayDyn<'py, f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let problem = &scenario.get().data.scenario.problem;
    let (v, s) = owned(&controls);
    let plan = core::plan_from_array(problem, &v, &s).map_err(|e| to_py(py, e))?;
    let e = py
        .detach(|| core::evaluate(problem, &plan))
        .map_err(|e| to_py(py, e))?;
    let d = PyDict::new(py);
    d.set_item("objective", e.objective)?;
    let h = e.step_costs.len();
    d.set_item("step_costs", array(py, e.step_costs.clone(), &[h])?)?;
    set_eval(py, &d, &e)?;
    Ok(d)
}

/// One closed-loop run; returns a dict of arrays and summary figures.
#[pyfunction]
#[pyo3(signature = (scenario, options, steps, run, warm_start, blind=None))]
fn simulate<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, NativeScenario>,
    options: &Bound<'py, PyDict>,
    steps: i128,
    run: i128,
    warm_start: bool,
    blind: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let opts = self::options(py, options)?;
    let steps = usize::try_from(steps)
        .map_err(|_| input_err(py, "steps", format!("must be >= 1, got {steps}")))?;
    let run = usize::try_from(run)
        .map_err(|_| input_err(py, "run", format!("must be >= 0, got {run}")))?;
    let problem = scenario.get().data.scenario.problem.clone();
    let lo = LoopOptions {
        steps,
        warm_start,
        view: planner_view(py, blind.as_ref())?,
    };
    let threads = opts.threads;
    let r = run_detached(py, threads, move |c| {
        core::simulate(&problem, &opts, lo, run, c)
    })?;
    let [n, nt, nu] = r.dims;
    let d = PyDict::new(py);
    d.set_item("solver", &r.solver)?;
    d.set_item("run", r.run)?;
    d.set_item("run_seed", r.run_seed)?;
    d.set_item("time_s", array(py, r.time_s, &[n + 1])?)?;
    d.set_item("truth", array(py, r.truth, &[n + 1, nt, 4])?)?;
    d.set_item("estimate", array(py, r.estimate, &[n + 1, nt, 4])?)?;
    d.set_item("cov", array(py, r.cov, &[n + 1, nt, 4, 4])?)?;
    d.set_item("error_m", array(py, r.error, &[n + 1, nt])?)?;
    d.set_item("uav_states", array(py, r.uav, &[n + 1, nu, 4])?)?;
    d.set_item("controls", array(py, r.controls, &[n, nu, 2])?)?;
    d.set_item("planned_objective", array(py, r.planned_objective, &[n])?)?;
    d.set_item("status", r.status)?;
    d.set_item("plan_time_s", array(py, r.plan_time_s, &[n])?)?;
    d.set_item("clearance_m", array(py, r.clearance_m, &[n + 1])?)?;
    d.set_item(
        "separation_margin_m",
        array(py, r.separation_margin_m, &[n + 1])?,
    )?;
    d.set_item("ospa_m", array(py, r.ospa_m, &[n + 1])?)?;
    d.set_item("swaps", PyArray1::from_vec(py, r.swaps))?;
    d.set_item("missed_share", array(py, r.missed_share, &[n + 1])?)?;
    d.set_item("false_updates", PyArray1::from_vec(py, r.false_updates))?;
    d.set_item("min_clearance_m", r.min_clearance_m)?;
    d.set_item("min_separation_margin_m", r.min_separation_margin_m)?;
    d.set_item("mean_ospa_m", r.mean_ospa_m)?;
    d.set_item("total_swaps", r.total_swaps)?;
    d.set_item("run_missed_share", r.run_missed_share)?;
    d.set_item("total_false_updates", r.total_false_updates)?;
    d.set_item("mean_error_m", r.mean_error_m)?;
    d.set_item("final_error_m", r.final_error_m)?;
    d.set_item("mean_cov_trace", r.mean_cov_trace)?;
    d.set_item("wall_time_s", r.wall_time_s)?;
    Ok(d)
}

/// The Monte Carlo table's columns of `rows` (the CLI's `runs.csv`).
fn run_columns<'py>(py: Python<'py>, rows: &[core::RunRow]) -> PyResult<Bound<'py, PyDict>> {
    let n = rows.len();
    let d = PyDict::new(py);
    let col = |f: fn(&core::RunRow) -> f64| -> PyResult<Bound<'py, PyAny>> {
        array(py, rows.iter().map(f).collect(), &[n])
    };
    d.set_item(
        "run",
        PyArray1::from_vec(py, rows.iter().map(|r| r.run as i64).collect()),
    )?;
    d.set_item(
        "seed",
        PyArray1::from_vec(py, rows.iter().map(|r| r.seed).collect()),
    )?;
    d.set_item("mean_error_m", col(|r| r.mean_error_m)?)?;
    d.set_item("final_error_m", col(|r| r.final_error_m)?)?;
    d.set_item("mean_cov_trace", col(|r| r.mean_cov_trace)?)?;
    d.set_item("mean_plan_time_s", col(|r| r.mean_plan_time_s)?)?;
    d.set_item("max_plan_time_s", col(|r| r.max_plan_time_s)?)?;
    d.set_item("wall_time_s", col(|r| r.wall_time_s)?)?;
    d.set_item("min_clearance_m", col(|r| r.min_clearance_m)?)?;
    d.set_item(
        "min_separation_margin_m",
        col(|r| r.min_separation_margin_m)?,
    )?;
    d.set_item("ospa_m", col(|r| r.ospa_m)?)?;
    d.set_item(
        "swaps",
        PyArray1::from_vec(py, rows.iter().map(|r| r.swaps as i64).collect()),
    )?;
    d.set_item("missed_share", col(|r| r.missed_share)?)?;
    d.set_item(
        "false_updates",
        PyArray1::from_vec(py, rows.iter().map(|r| r.false_updates as i64).collect()),
    )?;
    Ok(d)
}

/// The planner's view of a front end's `blind`: `None` / `False` (aware),
/// `True` (blind to the environment, the CLI's `--blind`) or the CLI's
/// `--blind-to` values `"environment"`, `"sensing"`, `"all"`.
fn planner_view(
    py: Python<'_>,
    blind: Option<&Bound<'_, PyAny>>,
) -> PyResult<uavtrack::sim::PlannerView> {
    use uavtrack::sim::PlannerView;
    let Some(b) = blind.filter(|b| !b.is_none()) else {
        return Ok(PlannerView::Aware);
    };
    if let Ok(flag) = b.extract::<bool>() {
        return Ok(PlannerView::blind_if(flag));
    }
    let what = b.extract::<String>().ok();
    what.as_deref()
        .and_then(PlannerView::blind_to)
        .ok_or_else(|| {
            input_err(
                py,
                "blind",
                format!(
                    "must be False, True, 'environment', 'sensing' or 'all', got {}",
                    b.repr().map_or_else(|_| "?".into(), |r| r.to_string())
                ),
            )
        })
}

fn loop_options(
    py: Python<'_>,
    steps: i128,
    warm_start: bool,
    blind: Option<&Bound<'_, PyAny>>,
) -> PyResult<LoopOptions> {
    let steps = usize::try_from(steps)
        .map_err(|_| input_err(py, "steps", format!("must be >= 1, got {steps}")))?;
    Ok(LoopOptions {
        steps,
        warm_start,
        view: planner_view(py, blind)?,
    })
}

/// Runs the given run indices of a Monte Carlo study; returns the planner
/// name, a dict of columns (the CLI's `runs.csv`) and, with `per_step`, a
/// dict of the per-step columns (`run`, `step`, `time_s`, `error_m`,
/// `cov_trace`, `ospa_m`, `swaps`, `missed_share`, `false_updates`; `None`
/// without).
#[pyfunction]
#[pyo3(signature = (scenario, options, steps, warm_start, runs, blind=None, per_step=false))]
#[allow(clippy::too_many_arguments)]
fn montecarlo_runs<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, NativeScenario>,
    options: &Bound<'py, PyDict>,
    steps: i128,
    warm_start: bool,
    runs: Vec<i128>,
    blind: Option<Bound<'py, PyAny>>,
    per_step: bool,
) -> PyResult<(String, Bound<'py, PyDict>, Option<Bound<'py, PyDict>>)> {
    let opts = self::options(py, options)?;
    let lo = loop_options(py, steps, warm_start, blind.as_ref())?;
    let runs = runs
        .into_iter()
        .map(|r| {
            usize::try_from(r).map_err(|_| input_err(py, "runs", format!("bad run index {r}")))
        })
        .collect::<PyResult<Vec<usize>>>()?;
    let name = core::planner_name(&opts).map_err(|e| to_py(py, e))?;
    let problem = scenario.get().data.scenario.problem.clone();
    let threads = opts.threads;
    let outs = run_detached(py, threads, move |c| {
        core::monte_carlo_runs(&problem, &opts, lo, &runs, per_step, &|_| {}, c)
    })?;
    let rows: Vec<core::RunRow> = outs.iter().map(core::RunOut::row).collect();
    let d = run_columns(py, &rows)?;
    let steps = if per_step {
        let all: Vec<(usize, core::StepRow)> = outs
            .iter()
            .flat_map(|o| o.steps.iter().map(move |s| (o.summary.run, *s)))
            .collect();
        let n = all.len();
        let t = PyDict::new(py);
        t.set_item(
            "run",
            PyArray1::from_vec(py, all.iter().map(|(r, _)| *r as i64).collect()),
        )?;
        t.set_item(
            "step",
            PyArray1::from_vec(py, all.iter().map(|(_, s)| s.step as i64).collect()),
        )?;
        t.set_item(
            "time_s",
            array(py, all.iter().map(|(_, s)| s.time_s).collect(), &[n])?,
        )?;
        t.set_item(
            "error_m",
            array(py, all.iter().map(|(_, s)| s.error_m).collect(), &[n])?,
        )?;
        t.set_item(
            "cov_trace",
            array(py, all.iter().map(|(_, s)| s.cov_trace).collect(), &[n])?,
        )?;
        t.set_item(
            "ospa_m",
            array(py, all.iter().map(|(_, s)| s.ospa_m).collect(), &[n])?,
        )?;
        t.set_item(
            "swaps",
            PyArray1::from_vec(py, all.iter().map(|(_, s)| s.swaps as i64).collect()),
        )?;
        t.set_item(
            "missed_share",
            array(py, all.iter().map(|(_, s)| s.missed_share).collect(), &[n])?,
        )?;
        t.set_item(
            "false_updates",
            PyArray1::from_vec(
                py,
                all.iter().map(|(_, s)| s.false_updates as i64).collect(),
            ),
        )?;
        Some(t)
    } else {
        None
    };
    Ok((name, d, steps))
}

/// A Monte Carlo study of every planner of `options_list` recorded in the
/// folder `out` (resumable, as the CLI's `--out` / `--resume`); returns
/// the planner names, one dict of columns per planner, the number of runs
/// taken from the journal and the files written.
#[pyfunction]
#[pyo3(signature = (scenario, options_list, steps, warm_start, runs, out, resume, blind=None))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn montecarlo_study<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, NativeScenario>,
    options_list: Vec<Bound<'py, PyDict>>,
    steps: i128,
    warm_start: bool,
    runs: i128,
    out: &str,
    resume: bool,
    blind: Option<Bound<'py, PyAny>>,
) -> PyResult<(Vec<String>, Vec<Bound<'py, PyDict>>, usize, Vec<String>)> {
    let opts = options_list
        .iter()
        .map(|d| self::options(py, d))
        .collect::<PyResult<Vec<_>>>()?;
    let lo = loop_options(py, steps, warm_start, blind.as_ref())?;
    let runs = usize::try_from(runs)
        .map_err(|_| input_err(py, "runs", format!("must be >= 1, got {runs}")))?;
    let data = scenario.get().data.clone();
    let dir = std::path::PathBuf::from(out);
    let threads = opts.first().and_then(|o| o.threads);
    let r = run_detached(py, threads, move |c| {
        core::monte_carlo_study(
            &data,
            &data.scenario.problem,
            &opts,
            lo,
            runs,
            &dir,
            resume,
            c,
        )
    })?;
    let mut names = Vec::new();
    let mut cols = Vec::new();
    for (name, summaries) in &r.planners {
        names.push(name.clone());
        let rows: Vec<core::RunRow> = summaries.iter().map(core::row_of).collect();
        cols.push(run_columns(py, &rows)?);
    }
    Ok((names, cols, r.resumed, r.files))
}

/// Checks planner options without running anything (parse → validate).
#[pyfunction]
fn check_options(py: Python<'_>, options: &Bound<'_, PyDict>) -> PyResult<String> {
    let opts = self::options(py, options)?;
    core::planner_name(&opts).map_err(|e| to_py(py, e))
}

/// The seed of run `run` of a study with master seed `master`.
#[pyfunction]
fn run_seed(master: u64, run: usize) -> u64 {
    core::run_seed(master, run)
}

/// A panic inside the native code, for testing that it becomes an
/// exception rather than a crash.
#[pyfunction]
fn _panic_for_test(py: Python<'_>) -> PyResult<()> {
    run_detached(py, Some(1), |_| -> CoreResult<()> {
        panic!("deliberate test panic")
    })
}

#[pymodule]
fn _uavtrack(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeScenario>()?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo_runs, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo_study, m)?)?;
    m.add_function(wrap_pyfunction!(check_options, m)?)?;
    m.add_function(wrap_pyfunction!(run_seed, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("SENSOR_KEYS", uavtrack::scenario::SENSOR_KEYS.to_vec())?;
    Ok(())
}
