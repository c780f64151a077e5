//! Hybrid planner: a discrete search whose best leaves seed the continuous
//! local solver.
//!
//! 1. The discretised problem is solved exactly by branch-and-bound
//!    ([`super::exact::solve_top`]), keeping its `L` best leaves (distinct
//!    objective values: different action sequences can fly the same
//!    trajectory where the speed clamp binds). If the search stops before
//!    proving optimality, a beam ([`super::beam`]) is run too and the `L`
//!    best leaves of both are taken. The search stops
//!    * with a time limit: when its share of the time
//!      ([`HybridSettings::discrete_share`], default half) is up — there is
//!      no expansion cap then; the beam gets half of what is left and the
//!      refinement the rest;
//!    * without one: at [`HybridSettings::max_expansions`], a deterministic
//!      guard against searches of unbounded time (depth-first
//!      branch-and-bound needs no memory beyond `O(H B)`), so the result
//!      does not depend on the machine's load. Its default,
//!      [`DEFAULT_HYBRID_EXPANSIONS`] (5 million, seconds to a minute), is
//!      large enough to solve the `paper` tree with accelerations
//!      `{−5, 0, 5}` at `H = 12` exactly (J = 235.1989, about 1.1 million
//!      expansions while keeping the 5 best leaves; the 200 000 of earlier
//!      versions stopped it at 236.03).
//! 2. Each leaf's plan (and the warm plan, when one is given) starts the
//!    local solver ([`crate::solver::LocalSolver`], one workspace for all
//!    starts, kept across calls).
//! 3. The best refined plan is returned — unless it is not better than the
//!    best discrete plan, which is then kept: the result is never worse
//!    than the discrete optimum. Both are scored with the same
//!    [`NboObjective`].
//!
//! The status is `time_limit` if the deadline stopped any phase, else the
//! chosen refinement's status, or `heuristic` when the discrete plan is
//! kept.

use super::beam;
use super::exact::{self, ExactSettings};
use crate::error::{InputError, Result};
use crate::limits::{MAX_HYBRID_LEAVES, MAX_K, check_size};
use crate::objective::{NboObjective, Parametrization};
use crate::outcome::{
    Deadline, HybridStats, PlanOutcome, Planner, ProblemShape, SeedRecord, SolveStatus,
    SolverStats, check_time_limit,
};
use crate::plan::Plan;
use crate::problem::Problem;
use crate::solver::local::local_solver;
use crate::solver::{LocalSettings, LocalSolver};
use std::time::{Duration, Instant};

/// Default expansion cap of the discrete search without a time limit.
pub const DEFAULT_HYBRID_EXPANSIONS: u64 = 5_000_000;

/// Settings of the hybrid planner.
#[derive(Debug, Clone, PartialEq)]
pub struct HybridSettings {
    /// Number `L` of discrete leaves refined (1 to [`MAX_HYBRID_LEAVES`];
    /// default 5).
    pub leaves: usize,
    /// Node expansions of branch-and-bound before the beam is used too,
    /// when no time limit is set (default [`DEFAULT_HYBRID_EXPANSIONS`]).
    pub max_expansions: u64,
    /// Share of the time limit given to branch-and-bound, in `(0, 1]`
    /// (default `0.5`).
    pub discrete_share: f64,
    /// Width of the fallback beam (default 128).
    pub beam_k: usize,
    /// Settings of the exact search.
    pub exact: ExactSettings,
    /// Settings of the local solver.
    pub local: LocalSettings,
    /// Wall-clock limit of one planning call; default none.
    pub time_limit: Option<Duration>,
}

impl Default for HybridSettings {
    fn default() -> Self {
        Self {
            leaves: 5,
            max_expansions: DEFAULT_HYBRID_EXPANSIONS,
            discrete_share: 0.5,
            beam_k: 128,
            exact: ExactSettings::default(),
            local: LocalSettings::default(),
            time_limit: None,
        }
    }
}

impl HybridSettings {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), InputError> {
        check_size("leaves", self.leaves as u64, MAX_HYBRID_LEAVES as u64)?;
        check_size("beam_k", self.beam_k as u64, MAX_K as u64)?;
        if self.max_expansions == 0 {
            return Err(InputError::new("max_expansions", "must be >= 1"));
        }
        if !(self.discrete_share > 0.0 && self.discrete_share <= 1.0) {
            return Err(InputError::new(
                "discrete_share",
                format!("must be in (0, 1], got {}", self.discrete_share),
            ));
        }
        check_time_limit("time_limit", self.time_limit)?;
        self.exact.validate()?;
        self.local.validate()
    }
}

/// `hybrid`: discrete search, then continuous refinement of its best leaves.
#[derive(Debug, Default)]
pub struct HybridPlanner {
    settings: HybridSettings,
    workspace: Option<(ProblemShape, LocalSolver)>,
}

impl HybridPlanner {
    /// A planner with `settings`.
    pub fn new(settings: HybridSettings) -> Self {
        Self {
            settings,
            workspace: None,
        }
    }

    /// The settings.
    pub fn settings(&self) -> &HybridSettings {
        &self.settings
    }
}

impl Planner for HybridPlanner {
    fn name(&self) -> String {
        "hybrid".into()
    }

    fn fresh(&self) -> Box<dyn Planner> {
        Box::new(Self::new(self.settings.clone()))
    }

    fn plan(&mut self, problem: &Problem, warm: Option<&Plan>) -> Result<PlanOutcome> {
        let s = &self.settings;
        s.validate()?;
        let deadline = Deadline::after(s.time_limit);
        let t0 = Instant::now();
        let (tree, setup) = super::tree_of(problem)?;
        // 1. Discrete search.
        let (exact_settings, disc_deadline) = if deadline.is_set() {
            (
                ExactSettings {
                    max_expansions: None,
                    time_limit: None,
                    ..s.exact.clone()
                },
                deadline.share(s.discrete_share),
            )
        } else {
            (
                ExactSettings {
                    max_expansions: Some(s.max_expansions),
                    ..s.exact.clone()
                },
                Deadline::NONE,
            )
        };
        let (mut disc, mut leaves) =
            exact::solve_top_until(&tree, &exact_settings, s.leaves, disc_deadline)?;
        let mut timed_out = disc.status == SolveStatus::TimeLimit;
        let mut discrete_method = disc.method.clone();
        if disc.status != SolveStatus::Optimal {
            let (b, more) = beam::solve_top_until(&tree, s.beam_k, s.leaves, deadline.share(0.5))?;
            timed_out |= b.status == SolveStatus::TimeLimit;
            leaves.extend(more);
            leaves.sort_by(|x, y| x.1.total_cmp(&y.1).then_with(|| x.0.cmp(&y.0)));
            leaves.dedup_by(|x, y| x.1 == y.1);
            leaves.truncate(s.leaves);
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
        let local = local_solver(&mut self.workspace, problem, &s.local)?;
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
        // Violation of a flat plan (spec §9; 0 without constraints, where
        // this costs nothing). A refined plan is ranked by (violation, J):
        // it never replaces a feasible discrete plan by an infeasible one.
        let n_uav = problem.uavs.len();
        let violation = |x: &[f64]| problem.violation(&Plan::from_flat(x, n_uav));
        let discrete_v = violation(&discrete_flat);
        let better = |a: (f64, f64), b: (f64, f64)| a.0 < b.0 || (a.0 == b.0 && a.1 < b.1);
        let mut best: Option<(f64, Vec<f64>, SolveStatus, usize, f64)> = None;
        let (mut iterations, mut evaluations) = (0u64, 0u64);
        let mut per_seed = Vec::with_capacity(starts.len());
        for (t, (label, x0)) in starts.iter().enumerate() {
            if deadline.expired() {
                timed_out = true;
                break;
            }
            let start_j = obj.value(x0, Parametrization::Controls);
            let r = local.solve_until(x0, deadline);
            timed_out |= r.status == SolveStatus::TimeLimit;
            iterations += r.iterations as u64;
            evaluations += r.evaluations as u64;
            let j = obj.value(&r.x, Parametrization::Controls);
            per_seed.push(SeedRecord {
                label: label.clone(),
                start_objective: start_j,
                refined_objective: j,
                status: r.status,
                iterations: r.iterations,
            });
            let v = violation(&r.x);
            if j.is_finite() && best.as_ref().is_none_or(|b| better((v, j), (b.4, b.0))) {
                best = Some((j, r.x, r.status, t, v));
            }
        }
        let refine_time = t1.elapsed();
        let (objective, x, status, chosen) = match best {
            Some((j, x, st, t, v)) if better((v, j), (discrete_v, discrete_j)) => {
                (j, x, st, starts[t].0.clone())
            }
            _ => (
                discrete_j,
                discrete_flat,
                SolveStatus::Heuristic,
                "discrete".to_string(),
            ),
        };
        let status = if timed_out {
            SolveStatus::TimeLimit
        } else {
            status
        };
        let precompute_time = disc.precompute_time + setup;
        let solve_time = disc.solve_time + refine_time;
        debug_assert!(t0.elapsed() >= setup);
        let mut discrete = disc.tree_stats(None, None);
        discrete.method = discrete_method;
        Ok(PlanOutcome {
            solver: "hybrid".into(),
            plan: Plan::from_flat(&x, problem.uavs.len()),
            objective,
            status,
            precompute_time,
            solve_time,
            stats: SolverStats::Hybrid(HybridStats {
                discrete,
                discrete_objective: discrete_j,
                discrete_status: disc.status,
                chosen,
                seeds: per_seed,
                refine_time,
                iterations,
                evaluations,
            }),
        })
    }
}
