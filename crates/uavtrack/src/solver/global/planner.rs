//! The `global` planner: [`super::solve`] behind the [`Planner`] seam.

use super::{GlobalSettings, solve};
use crate::error::Result;
use crate::plan::Plan;
use crate::planner::{PlanOutcome, Planner};
use crate::problem::Problem;
use serde_json::{Map, Value, json};
use std::time::Duration;

/// Certified global optimum by spatial branch-and-bound; the details carry
/// `lower_bound`, `gap`, the node statistics and the bound history.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GlobalPlanner {
    /// Settings of the search.
    pub settings: GlobalSettings,
}

impl Planner for GlobalPlanner {
    fn name(&self) -> String {
        "global".into()
    }

    fn plan(&self, problem: &Problem, warm: Option<&Plan>) -> Result<PlanOutcome> {
        self.settings.validate()?;
        let warm = match warm {
            Some(p) => {
                p.validate(problem)?;
                Some(p.to_flat())
            }
            None => None,
        };
        let r = solve(problem, &self.settings, warm.as_deref(), None)?;
        let s = &r.stats;
        let mut d = Map::new();
        d.insert("lower_bound".into(), json!(r.lower_bound));
        d.insert("gap".into(), json!(r.gap));
        d.insert("gap_target".into(), json!(self.settings.gap));
        d.insert("global_status".into(), json!(r.status.name()));
        d.insert("branching".into(), json!(self.settings.branching.name()));
        d.insert("nodes_expanded".into(), json!(s.nodes_expanded));
        d.insert("nodes_created".into(), json!(s.nodes_created));
        d.insert("nodes_pruned".into(), json!(s.nodes_pruned));
        d.insert("max_open".into(), json!(s.max_open));
        d.insert("max_depth".into(), json!(s.max_depth));
        d.insert("local_solves".into(), json!(s.local_solves));
        d.insert("root_bound".into(), json!(s.root_bound));
        d.insert(
            "root_objective".into(),
            if s.root_objective.is_finite() {
                json!(s.root_objective)
            } else {
                Value::Null
            },
        );
        d.insert(
            "time_to_first_incumbent_s".into(),
            json!(s.time_to_first_incumbent.as_secs_f64()),
        );
        d.insert(
            "time_to_best_incumbent_s".into(),
            json!(s.time_to_best_incumbent.as_secs_f64()),
        );
        d.insert("bytes_per_node".into(), json!(r.bytes_per_node));
        d.insert(
            "bound_history".into(),
            Value::Array(
                s.history
                    .iter()
                    .map(|p| {
                        json!({
                            "time_s": p.time_s,
                            "nodes": p.nodes,
                            "lower_bound": p.lower_bound,
                            "objective": p.objective,
                            "gap": p.gap(),
                        })
                    })
                    .collect(),
            ),
        );
        Ok(PlanOutcome {
            solver: self.name(),
            plan: Plan::from_flat(&r.x, problem.uavs.len()),
            objective: r.objective,
            status: r.status.solve_status(),
            iterations: s.nodes_expanded as usize,
            evaluations: s.nodes_created as usize,
            precompute_time: Duration::ZERO,
            solve_time: s.time,
            details: d,
        })
    }
}
