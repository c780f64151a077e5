//! The registry's wrapper of every planner: the returned plan is exactly
//! the plan that its JSON (banks in degrees) reads back as, and its
//! objective is that plan's `J`.
//!
//! Without it, `evaluate` of a printed plan could differ from the
//! `objective` that `plan` printed: banks are radians inside and degrees in
//! every file, the conversion rounds, and `J` is discontinuous where a line
//! of sight touches an occluder (spec §9), so a plan whose line of sight
//! grazes an edge can change `J` in the last bit of a bank.

use crate::error::Result;
use crate::objective::{NboObjective, Parametrization};
use crate::outcome::{PlanOutcome, Planner};
use crate::plan::Plan;
use crate::problem::Problem;

/// A planner whose plans are snapped to their degrees
/// ([`Plan::snap_to_degrees`]) and re-evaluated.
pub(crate) struct Snapped(pub(crate) Box<dyn Planner>);

impl Planner for Snapped {
    fn name(&self) -> String {
        self.0.name()
    }

    fn plan(&mut self, problem: &Problem, warm: Option<&Plan>) -> Result<PlanOutcome> {
        let out = self.0.plan(problem, warm)?;
        Ok(snap(problem, out))
    }

    fn plan_step(&mut self, problem: &Problem, warm: Option<&Plan>) -> Result<PlanOutcome> {
        let out = self.0.plan_step(problem, warm)?;
        Ok(snap(problem, out))
    }

    fn fresh(&self) -> Box<dyn Planner> {
        Box::new(Snapped(self.0.fresh()))
    }
}

/// `out` with its plan snapped to its degrees and, if that moved it, the
/// objective re-evaluated.
fn snap(problem: &Problem, mut out: PlanOutcome) -> PlanOutcome {
    if out.plan.snap_to_degrees() {
        let j = NboObjective::new(problem).value(&out.plan.to_flat(), Parametrization::Controls);
        if j.is_finite() {
            out.objective = j;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use crate::plan::Plan;
    use crate::planner::PlannerSettings;
    use crate::scenario::Scenario;
    use crate::{NboObjective, Parametrization};

    /// Every solver's plan reads back from its JSON bit for bit, and its
    /// objective is the `J` that `evaluate` computes from that JSON.
    #[test]
    fn returned_plans_round_trip_through_their_json() {
        for preset in ["paper", "urban"] {
            let scenario = Scenario::preset(preset).unwrap();
            let mut problem = scenario.problem.clone();
            problem.horizon = problem.horizon.min(4);
            for name in ["local", "multistart", "tree", "prune-b", "beam", "hybrid"] {
                if problem.discrete.is_none() && name != "local" && name != "multistart" {
                    continue;
                }
                let mut planner = PlannerSettings::default_for(name).unwrap().build().unwrap();
                let out = planner.plan(&problem, None).unwrap();
                let text = serde_json::json!({"controls": out.plan.to_json_value()}).to_string();
                let back = Plan::from_json_str(&text).unwrap();
                assert_eq!(back, out.plan, "{preset} {name}");
                let j =
                    NboObjective::new(&problem).value(&back.to_flat(), Parametrization::Controls);
                assert_eq!(j.to_bits(), out.objective.to_bits(), "{preset} {name}");
            }
        }
    }

    #[test]
    fn snapping_is_stable_and_changes_only_the_last_bits() {
        let mut plan = Plan::from_flat(&[0.5, 0.0123456789, -1.0, -0.0871, 0.0, 1e-300], 1);
        let before = plan.clone();
        plan.snap_to_degrees();
        assert!(!plan.clone().snap_to_degrees(), "a snapped plan is stable");
        for (a, b) in plan.to_flat().iter().zip(before.to_flat()) {
            assert!((a - b).abs() <= 4.0 * f64::EPSILON * b.abs(), "{a} vs {b}");
        }
    }
}
