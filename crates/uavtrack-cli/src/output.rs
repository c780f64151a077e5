//! Human-readable tables and JSON objects of `evaluate` and `plan`.

use serde_json::{Map, Value, json};
use std::fmt::Write;
use uavtrack::model::UavState;
use uavtrack::{NboObjective, Plan, PlanOutcome, Scenario, SolverStats};
use uavtrack_report::json::stats_json;

/// What `evaluate` reports: J, its per-step terms and the UAV trajectories.
pub struct Evaluation<'a> {
    scenario: &'a Scenario,
    plan: &'a Plan,
    objective: f64,
    step_costs: Vec<f64>,
    trajectories: Vec<Vec<UavState>>,
    violation: f64,
}

impl<'a> Evaluation<'a> {
    /// Collects the figures of the last evaluation of `obj` (which must have
    /// evaluated `plan`).
    pub fn new(scenario: &'a Scenario, plan: &'a Plan, obj: &NboObjective, objective: f64) -> Self {
        Self {
            scenario,
            plan,
            objective,
            step_costs: obj.step_costs().to_vec(),
            trajectories: (0..scenario.problem.uavs.len())
                .map(|j| obj.trajectory(j).to_vec())
                .collect(),
            violation: scenario.problem.violation(plan),
        }
    }

    /// JSON object: objective, step costs, controls, UAV states.
    pub fn json(&self) -> Value {
        let p = &self.scenario.problem;
        json!({
            "scenario": self.scenario.name,
            "horizon": p.horizon,
            "objective_kind": p.objective.name(),
            "objective": self.objective,
            "feasible": self.violation == 0.0,
            "violation": self.violation,
            "step_costs": self.step_costs,
            "controls": self.plan.to_json_value(),
            "uav_states": self.trajectories.iter().map(|t| t.iter().map(state_json).collect::<Vec<_>>()).collect::<Vec<_>>(),
        })
    }

    /// Readable table.
    pub fn table(&self) -> String {
        let mut s = header(self.scenario);
        let _ = writeln!(
            s,
            "objective  {:.6}  (sum over steps of {})",
            self.objective,
            cost_name(self.scenario)
        );
        s.push_str(&feasibility_line(self.scenario, self.violation));
        s.push('\n');
        s.push_str(&step_table(self.plan, &self.step_costs));
        s
    }
}

/// The feasibility line of a table (spec §9), only for a scenario with
/// constraints (no-fly discs or a separation).
fn feasibility_line(scenario: &Scenario, violation: f64) -> String {
    if !scenario.problem.environment.has_constraints() {
        return String::new();
    }
    if violation == 0.0 {
        "feasible   yes (every no-fly disc and the separation respected at steps 1..H)\n".into()
    } else {
        format!("feasible   NO (violation {violation:.6} m)\n")
    }
}

fn state_json(s: &UavState) -> Value {
    json!({"x": s.x, "y": s.y, "speed": s.speed, "heading_deg": s.heading.to_degrees()})
}

fn cost_name(scenario: &Scenario) -> &'static str {
    match scenario.problem.objective {
        uavtrack::filter::ObjectiveKind::Trace => "tr(P_k)",
        uavtrack::filter::ObjectiveKind::Position => "tr(G P_k G^T)",
    }
}

fn header(scenario: &Scenario) -> String {
    let p = &scenario.problem;
    format!(
        "scenario   {} ({} UAV{}, {} target{}, H = {}, dt = {} s)\n",
        scenario.name,
        p.uavs.len(),
        if p.uavs.len() == 1 { "" } else { "s" },
        p.targets.len(),
        if p.targets.len() == 1 { "" } else { "s" },
        p.horizon,
        p.dt
    )
}

/// Per-step table: cost of the step and every UAV's control.
fn step_table(plan: &Plan, step_costs: &[f64]) -> String {
    let mut s = String::new();
    let _ = write!(s, "{:>4}  {:>12}", "step", "cost");
    for j in 0..plan.controls.len() {
        let _ = write!(
            s,
            "  {:>10} {:>10}",
            format!("a{j} m/s2"),
            format!("bank{j} deg")
        );
    }
    s.push('\n');
    for (k, c) in step_costs.iter().enumerate() {
        let _ = write!(s, "{:>4}  {:>12.6}", k + 1, c);
        for row in &plan.controls {
            let u = row[k];
            let _ = write!(s, "  {:>10.4} {:>10.4}", u.accel, u.bank.to_degrees());
        }
        s.push('\n');
    }
    s
}

/// What `plan` reports.
pub struct PlanReport<'a> {
    /// The scenario planned for.
    pub scenario: &'a Scenario,
    /// The planner's outcome.
    pub outcome: &'a PlanOutcome,
    /// Per-step costs of the returned plan.
    pub step_costs: Vec<f64>,
    /// The time limit of the call, if any.
    pub time_limit: Option<std::time::Duration>,
}

impl PlanReport<'_> {
    /// JSON object: the common fields, then the planner's details.
    pub fn json(&self) -> Value {
        let o = self.outcome;
        let p = &self.scenario.problem;
        let mut m = Map::new();
        m.insert("scenario".into(), json!(self.scenario.name));
        m.insert("horizon".into(), json!(p.horizon));
        m.insert("objective_kind".into(), json!(p.objective.name()));
        m.insert("solver".into(), json!(o.solver));
        m.insert("status".into(), json!(o.status.name()));
        m.insert("objective".into(), json!(o.objective));
        let violation = p.violation(&o.plan);
        m.insert("feasible".into(), json!(violation == 0.0));
        m.insert("violation".into(), json!(violation));
        m.insert("step_costs".into(), json!(self.step_costs));
        m.insert("controls".into(), o.plan.to_json_value());
        m.insert("iterations".into(), json!(o.iterations()));
        m.insert("evaluations".into(), json!(o.evaluations()));
        m.insert(
            "precompute_time_s".into(),
            json!(o.precompute_time.as_secs_f64()),
        );
        m.insert("solve_time_s".into(), json!(o.solve_time.as_secs_f64()));
        m.insert(
            "time_s".into(),
            json!((o.precompute_time + o.solve_time).as_secs_f64()),
        );
        if let Some(t) = self.time_limit {
            m.insert("time_limit_s".into(), json!(t.as_secs_f64()));
        }
        for (k, v) in stats_json(&o.stats) {
            m.entry(k).or_insert(v);
        }
        if matches!(o.stats, SolverStats::Hybrid(_)) {
            m.insert("refined_objective".into(), json!(o.objective));
        }
        Value::Object(m)
    }

    /// Readable table.
    pub fn table(&self) -> String {
        let o = self.outcome;
        let mut s = header(self.scenario);
        let _ = writeln!(s, "solver     {}", describe(o));
        let _ = writeln!(s, "status     {}", o.status.name());
        let _ = writeln!(
            s,
            "objective  {:.6}  (sum over steps of {})",
            o.objective,
            cost_name(self.scenario)
        );
        s.push_str(&feasibility_line(
            self.scenario,
            self.scenario.problem.violation(&o.plan),
        ));
        let _ = writeln!(
            s,
            "time       {} solve + {} pre-computation; {} iterations, {} evaluations",
            fmt_duration(o.solve_time),
            fmt_duration(o.precompute_time),
            o.iterations(),
            o.evaluations()
        );
        if let SolverStats::Global(g) = &o.stats {
            let _ = writeln!(
                s,
                "bound      {:.6}  (proven lower bound over all continuous controls)",
                g.lower_bound
            );
            let _ = writeln!(
                s,
                "gap        {:.3e}  (target {:.1e}; {} boxes expanded, {} pruned)",
                g.gap, g.gap_target, g.search.nodes_expanded, g.search.nodes_pruned
            );
        }
        s.push('\n');
        s.push_str(&step_table(&o.plan, &self.step_costs));
        if let SolverStats::Multistart(ms) = &o.stats {
            s.push('\n');
            let _ = writeln!(
                s,
                "{:>5}  {:>14}  {:>16}  {:>6}  {:>10}",
                "start", "objective", "status", "iters", "time"
            );
            for st in &ms.records {
                let _ = writeln!(
                    s,
                    "{:>5}  {:>14.6}  {:>16}  {:>6}  {:>10}",
                    st.index,
                    st.objective,
                    st.status.name(),
                    st.iterations,
                    fmt_duration(st.time),
                );
            }
            if ms.starts_run > ms.records.len() {
                let _ = writeln!(
                    s,
                    "({} more starts not listed; best start {})",
                    ms.starts_run - ms.records.len(),
                    ms.best_start
                );
            }
        }
        s
    }
}

fn describe(o: &PlanOutcome) -> String {
    let mut parts = Vec::new();
    let fields = stats_json(&o.stats);
    for key in ["algorithm", "method", "k", "weight", "n_starts", "seed"] {
        if let Some(v) = fields.get(key) {
            let v = match v {
                Value::String(s) => s.clone(),
                other => other.to_string(),
            };
            parts.push(format!("{key} {v}"));
        }
    }
    if parts.is_empty() {
        o.solver.clone()
    } else {
        format!("{} ({})", o.solver, parts.join(", "))
    }
}

/// Formats a duration with a sensible unit.
pub fn fmt_duration(d: std::time::Duration) -> String {
    let s = d.as_secs_f64();
    if s >= 1.0 {
        format!("{s:.3} s")
    } else if s >= 1e-3 {
        format!("{:.3} ms", s * 1e3)
    } else {
        format!("{:.1} µs", s * 1e6)
    }
}
