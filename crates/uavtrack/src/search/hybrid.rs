//! Hybrid planner: a discrete search whose best leaves seed the continuous
//! local solver.
//!
//! 1. The discretised problem is solved exactly by branch-and-bound
//!    ([`super::exact::solve_top`]), keeping its `L` best leaves (distinct
//!    objective values: different action sequences can fly the same
//!    trajectory where the speed clamp binds). If the search reaches
//!    [`HybridSettings::max_expansions`] before proving optimality, a beam
//!    ([`super::beam`]) is run too and the `L` best leaves of both are
//!    taken. The limit counts expansions, not time, so the result does not
//!    depend on the machine's load.
//! 2. Each leaf's plan (and the warm plan, when one is given) starts the
//!    local solver ([`crate::solver::LocalSolver`], one workspace for all
//!    starts).
//! 3. The best refined plan is returned — unless it is not better than the
//!    best discrete plan, which is then kept: the result is never worse
//!    than the discrete optimum. Both are scored with the same
//!    [`NboObjective`].

use super::beam;
use super::exact::{self, ExactSettings};
use super::tree::ActionTree;
use crate::error::{InputError, Result};
use crate::objective::{NboObjective, Parametrization};
use crate::plan::Plan;
use crate::planner::{PlanOutcome, Planner, SolveStatus};
use crate::problem::Problem;
use crate::solver::{LocalSettings, LocalSolver};
use serde_json::{Value, json};
use std::time::Instant;

/// Settings of the hybrid planner.
#[derive(Debug, Clone, PartialEq)]
pub struct HybridSettings {
    /// Number `L` of discrete leaves refined (default 5).
    pub seeds: usize,
    /// Node expansions of branch-and-bound before the beam is used too
    /// (default 200 000, 0.2–2 s: the `paper` tree is solved exactly up to
    /// `H = 16` within it, with accelerations {−5, 0, 5} up to `H = 10`).
    pub max_expansions: u64,
    /// Width of that beam (default 128).
    pub beam_k: usize,
    /// Settings of the exact search.
    pub exact: ExactSettings,
    /// Settings of the local solver.
    pub local: LocalSettings,
}

impl Default for HybridSettings {
    fn default() -> Self {
        Self {
            seeds: 5,
            max_expansions: 200_000,
            beam_k: 128,
            exact: ExactSettings::default(),
            local: LocalSettings::default(),
        }
    }
}

impl HybridSettings {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), InputError> {
        if self.seeds == 0 {
            return Err(InputError::new("seeds", "must be >= 1"));
        }
        if self.beam_k == 0 {
            return Err(InputError::new("k", "must be >= 1"));
        }
        if self.max_expansions == 0 {
            return Err(InputError::new("max_expansions", "must be >= 1"));
        }
        self.exact.validate()?;
        self.local.validate()
    }
}

/// `hybrid`: discrete search, then continuous refinement of its best leaves.
#[derive(Debug, Clone, Default)]
pub struct HybridPlanner {
    /// Settings.
    pub settings: HybridSettings,
}

impl Planner for HybridPlanner {
    fn name(&self) -> String {
        "hybrid".into()
    }

    fn plan(&self, problem: &Problem, warm: Option<&Plan>) -> Result<PlanOutcome> {
        let s = &self.settings;
        s.validate()?;
        let t0 = Instant::now();
        let tree = ActionTree::new(problem)?;
        let setup = t0.elapsed();
        // 1. Discrete search.
        let exact_settings = ExactSettings {
            max_expansions: Some(s.max_expansions),
            ..s.exact.clone()
        };
        let (mut disc, mut leaves) = exact::solve_top(&tree, &exact_settings, s.seeds)?;
        let mut discrete_method = disc.method.clone();
        if disc.status != SolveStatus::Optimal {
            let (b, more) = beam::solve_top(&tree, s.beam_k, s.seeds)?;
            leaves.extend(more);
            leaves.sort_by(|x, y| x.1.total_cmp(&y.1).then_with(|| x.0.cmp(&y.0)));
            leaves.dedup_by(|x, y| x.1 == y.1);
            leaves.truncate(s.seeds);
            disc.solve_time += b.solve_time;
            disc.stats.nodes_generated += b.stats.nodes_generated;
            disc.stats.nodes_expanded += b.stats.nodes_expanded;
            disc.stats.leaves += b.stats.leaves;
            disc.stats.bound_evaluations += b.stats.bound_evaluations;
            discrete_method = format!("{}+beam", disc.method);
        }
        // 2. Refinement of every seed.
        let t1 = Instant::now();
        let mut obj = NboObjective::new(problem);
        let mut local = LocalSolver::try_new(problem, s.local.clone())?;
        let mut starts: Vec<(String, Vec<f64>)> = leaves
            .iter()
            .enumerate()
            .map(|(r, (actions, _))| (format!("leaf {r}"), tree.plan_of(actions).to_flat()))
            .collect();
        if let Some(w) = warm
            && w.validate(problem).is_ok()
        {
            starts.push(("warm".into(), w.to_flat()));
        }
        let discrete_flat = starts[0].1.clone();
        let discrete_j = obj.value(&discrete_flat, Parametrization::Controls);
        let mut best: Option<(f64, Vec<f64>, SolveStatus, usize)> = None;
        let (mut iterations, mut evaluations) = (0usize, 0usize);
        let mut per_seed = Vec::with_capacity(starts.len());
        for (t, (label, x0)) in starts.iter().enumerate() {
            let start_j = obj.value(x0, Parametrization::Controls);
            let r = local.solve(x0);
            iterations += r.iterations;
            evaluations += r.evaluations;
            let j = obj.value(&r.x, Parametrization::Controls);
            per_seed.push(json!({
                "seed": label,
                "start_objective": start_j,
                "refined_objective": j,
                "status": r.status.name(),
                "iterations": r.iterations,
            }));
            if j.is_finite() && best.as_ref().is_none_or(|b| j < b.0) {
                best = Some((j, r.x, r.status, t));
            }
        }
        let refine_time = t1.elapsed();
        let (objective, x, status, source) = match best {
            Some((j, x, st, t)) if j < discrete_j => (j, x, st, Value::String(starts[t].0.clone())),
            _ => (
                discrete_j,
                discrete_flat,
                SolveStatus::Heuristic,
                Value::String("discrete".into()),
            ),
        };
        let mut details = disc.details();
        details.insert("method".into(), json!("hybrid"));
        details.insert("discrete_method".into(), json!(discrete_method));
        details.insert("discrete_objective".into(), json!(discrete_j));
        details.insert("discrete_status".into(), json!(disc.status.name()));
        details.insert("refined_objective".into(), json!(objective));
        details.insert("chosen".into(), source);
        details.insert("seeds".into(), Value::Array(per_seed));
        details.insert("refine_time_s".into(), json!(refine_time.as_secs_f64()));
        details.insert(
            "precompute_time_s".into(),
            json!((disc.precompute_time + setup).as_secs_f64()),
        );
        details.insert(
            "solve_time_s".into(),
            json!((disc.solve_time + refine_time).as_secs_f64()),
        );
        Ok(PlanOutcome {
            solver: "hybrid".into(),
            plan: Plan::from_flat(&x, problem.uavs.len()),
            objective,
            status,
            iterations,
            evaluations: evaluations + disc.stats.leaves.min(usize::MAX as u64) as usize,
            precompute_time: disc.precompute_time + setup,
            solve_time: disc.solve_time + refine_time,
            details,
        })
    }
}
