//! The `local` and `multistart` planners (the [`Planner`] seam over
//! [`LocalSolver`] and [`multistart`]).

use super::local::{LocalResult, LocalSettings, LocalSolver};
use super::multistart::{MultistartSettings, multistart};
use crate::error::Result;
use crate::plan::Plan;
use crate::planner::{PlanOutcome, Planner};
use crate::problem::Problem;
use serde_json::{Map, Value, json};
use std::time::Duration;

/// One local solve from the warm plan (or the all-zero plan).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LocalPlanner {
    /// Settings of the solve.
    pub settings: LocalSettings,
}

/// Multi-start local solves; the best is returned, every start's result is
/// reported in the details.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MultistartPlanner {
    /// Settings of the multi-start solve.
    pub settings: MultistartSettings,
}

fn warm_start(problem: &Problem, warm: Option<&Plan>) -> Result<Option<Vec<f64>>> {
    match warm {
        Some(p) => {
            p.validate(problem)?;
            Ok(Some(p.to_flat()))
        }
        None => Ok(None),
    }
}

fn local_details(settings: &LocalSettings, r: &LocalResult) -> Map<String, Value> {
    let mut d = Map::new();
    d.insert("algorithm".into(), json!(settings.algorithm.name()));
    d.insert("tolerance".into(), json!(settings.tolerance));
    d.insert("max_iter".into(), json!(settings.max_iter));
    d.insert("stationarity".into(), json!(r.stationarity));
    d
}

impl Planner for LocalPlanner {
    fn name(&self) -> String {
        "local".into()
    }

    fn plan(&self, problem: &Problem, warm: Option<&Plan>) -> Result<PlanOutcome> {
        self.settings.validate()?;
        let x0 = warm_start(problem, warm)?.unwrap_or_else(|| vec![0.0; problem.dim()]);
        let mut solver = LocalSolver::new(problem, self.settings.clone());
        let r = solver.solve(&x0);
        Ok(PlanOutcome {
            solver: self.name(),
            plan: Plan::from_flat(&r.x, problem.uavs.len()),
            objective: r.objective,
            status: r.status,
            iterations: r.iterations,
            evaluations: r.evaluations,
            precompute_time: Duration::ZERO,
            solve_time: r.time,
            details: local_details(&self.settings, &r),
        })
    }
}

impl Planner for MultistartPlanner {
    fn name(&self) -> String {
        "multistart".into()
    }

    fn plan(&self, problem: &Problem, warm: Option<&Plan>) -> Result<PlanOutcome> {
        self.settings.validate()?;
        let first = warm_start(problem, warm)?;
        let res = multistart(problem, &self.settings, first.as_deref());
        let n_uav = problem.uavs.len();
        let best = res.best_result();
        let mut details = local_details(&self.settings.local, best);
        details.insert("seed".into(), json!(self.settings.seed));
        details.insert("n_starts".into(), json!(res.starts.len()));
        details.insert("best_start".into(), json!(res.best));
        let starts: Vec<Value> = res
            .starts
            .iter()
            .enumerate()
            .map(|(i, s)| {
                json!({
                    "index": i,
                    "initial_controls": Plan::from_flat(&s.initial, n_uav).to_json_value(),
                    "objective": s.result.objective,
                    "status": s.result.status.name(),
                    "iterations": s.result.iterations,
                    "evaluations": s.result.evaluations,
                    "stationarity": s.result.stationarity,
                    "solve_time_s": s.result.time.as_secs_f64(),
                })
            })
            .collect();
        details.insert("starts".into(), Value::Array(starts));
        Ok(PlanOutcome {
            solver: self.name(),
            plan: Plan::from_flat(&best.x, n_uav),
            objective: best.objective,
            status: best.status,
            iterations: res.iterations(),
            evaluations: res.evaluations(),
            precompute_time: Duration::ZERO,
            solve_time: res.time,
            details,
        })
    }
}
