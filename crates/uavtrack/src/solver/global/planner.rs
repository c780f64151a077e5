//! The `global` planner: [`super::solve`] behind the [`Planner`] seam.

use super::{GlobalSettings, solve};
use crate::error::Result;
use crate::outcome::{GlobalOutcomeStats, PlanOutcome, Planner, SolverStats};
use crate::plan::Plan;
use crate::problem::Problem;
use std::time::Duration;

/// Certified global optimum by spatial branch-and-bound; the statistics
/// ([`SolverStats::Global`]) carry the proven lower bound, the gap, the node
/// counts and the bound history.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GlobalPlanner {
    settings: GlobalSettings,
}

impl GlobalPlanner {
    /// A planner with these settings.
    pub fn new(settings: GlobalSettings) -> Self {
        Self { settings }
    }

    /// The settings.
    pub fn settings(&self) -> &GlobalSettings {
        &self.settings
    }
}

impl Planner for GlobalPlanner {
    fn name(&self) -> String {
        "global".into()
    }

    fn plan(&mut self, problem: &Problem, warm: Option<&Plan>) -> Result<PlanOutcome> {
        self.settings.validate()?;
        let warm = match warm {
            Some(p) => {
                p.validate(problem)?;
                Some(p.to_flat())
            }
            None => None,
        };
        // The time limit of the settings is the search's deadline.
        let r = solve(problem, &self.settings, warm.as_deref(), None)?;
        let solve_time = r.stats.time;
        Ok(PlanOutcome {
            solver: self.name(),
            plan: Plan::from_flat(&r.x, problem.uavs.len()),
            objective: r.objective,
            status: r.status.solve_status(),
            precompute_time: Duration::ZERO,
            solve_time,
            stats: SolverStats::Global(Box::new(GlobalOutcomeStats {
                lower_bound: r.lower_bound,
                gap: r.gap,
                gap_target: self.settings.gap,
                global_status: r.status.name(),
                branching: self.settings.branching.name(),
                bytes_per_node: r.bytes_per_node,
                search: r.stats,
            })),
        })
    }

    fn fresh(&self) -> Box<dyn Planner> {
        Box::new(self.clone())
    }
}
