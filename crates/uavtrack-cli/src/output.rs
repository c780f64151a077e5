//! Human-readable tables and JSON objects of `evaluate` and `plan`.

use serde_json::{Map, Value, json};
use std::fmt::Write;
use uavtrack::model::UavState;
use uavtrack::planner::{LocalStats, TreeStats};
use uavtrack::search::SearchStats;
use uavtrack::{NboObjective, Plan, PlanOutcome, Scenario, SolverStats};

/// What `evaluate` reports: J, its per-step terms and the UAV trajectories.
pub struct Evaluation<'a> {
    scenario: &'a Scenario,
    plan: &'a Plan,
    objective: f64,
    step_costs: Vec<f64>,
    trajectories: Vec<Vec<UavState>>,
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
        s.push('\n');
        s.push_str(&step_table(self.plan, &self.step_costs));
        s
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

fn local_json(m: &mut Map<String, Value>, l: &LocalStats) {
    m.insert("algorithm".into(), json!(l.algorithm.name()));
    m.insert("tolerance".into(), json!(l.tolerance));
    m.insert("max_iter".into(), json!(l.max_iter));
    m.insert("stationarity".into(), json!(l.stationarity));
}

fn counts_json(c: &SearchStats) -> Map<String, Value> {
    let mut m = Map::new();
    m.insert("nodes_generated".into(), json!(c.nodes_generated));
    m.insert("nodes_expanded".into(), json!(c.nodes_expanded));
    m.insert(
        "nodes_pruned_by_bound".into(),
        json!(c.nodes_pruned_by_bound),
    );
    m.insert("nodes_discarded".into(), json!(c.nodes_discarded));
    m.insert("leaves".into(), json!(c.leaves));
    m.insert("leaves_total".into(), json!(c.leaves_total));
    m.insert("bound_evaluations".into(), json!(c.bound_evaluations));
    m
}

fn tree_json(m: &mut Map<String, Value>, t: &TreeStats) {
    m.insert("method".into(), json!(t.method));
    m.extend(counts_json(&t.counts));
    if let Some(w) = &t.warm_start {
        m.insert("warm_start".into(), Value::Object(counts_json(w)));
    }
    if let Some(k) = t.k {
        m.insert("k".into(), json!(k));
    }
    if let Some(w) = t.weight {
        m.insert("weight".into(), json!(w));
    }
}

/// The solver-specific JSON fields of a planning call.
pub fn stats_json(stats: &SolverStats) -> Map<String, Value> {
    let mut m = Map::new();
    match stats {
        SolverStats::None => {}
        SolverStats::Local(l) => local_json(&mut m, l),
        SolverStats::Multistart(ms) => {
            local_json(&mut m, &ms.local);
            m.insert("seed".into(), json!(ms.seed));
            m.insert("n_starts".into(), json!(ms.starts_requested));
            m.insert("starts_run".into(), json!(ms.starts_run));
            m.insert("best_start".into(), json!(ms.best_start));
            let starts: Vec<Value> = ms
                .records
                .iter()
                .map(|s| {
                    json!({
                        "index": s.index,
                        "initial_controls": s.initial.to_json_value(),
                        "objective": s.objective,
                        "status": s.status.name(),
                        "iterations": s.iterations,
                        "evaluations": s.evaluations,
                        "stationarity": s.stationarity,
                        "solve_time_s": s.time.as_secs_f64(),
                    })
                })
                .collect();
            m.insert("starts".into(), Value::Array(starts));
        }
        SolverStats::Tree(t) => tree_json(&mut m, t),
        SolverStats::Hybrid(h) => {
            tree_json(&mut m, &h.discrete);
            m.insert("method".into(), json!("hybrid"));
            m.insert("discrete_method".into(), json!(h.discrete.method));
            m.insert("discrete_objective".into(), json!(h.discrete_objective));
            m.insert("discrete_status".into(), json!(h.discrete_status.name()));
            m.insert("chosen".into(), json!(h.chosen));
            let seeds: Vec<Value> = h
                .seeds
                .iter()
                .map(|s| {
                    json!({
                        "seed": s.label,
                        "start_objective": s.start_objective,
                        "refined_objective": s.refined_objective,
                        "status": s.status.name(),
                        "iterations": s.iterations,
                    })
                })
                .collect();
            m.insert("seeds".into(), Value::Array(seeds));
            m.insert("refine_time_s".into(), json!(h.refine_time.as_secs_f64()));
        }
        SolverStats::Global(g) => {
            let st = &g.search;
            m.insert("lower_bound".into(), json!(g.lower_bound));
            m.insert("gap".into(), json!(g.gap));
            m.insert("gap_target".into(), json!(g.gap_target));
            m.insert("global_status".into(), json!(g.global_status));
            m.insert("branching".into(), json!(g.branching));
            m.insert("nodes_expanded".into(), json!(st.nodes_expanded));
            m.insert("nodes_created".into(), json!(st.nodes_created));
            m.insert("nodes_pruned".into(), json!(st.nodes_pruned));
            m.insert("max_open".into(), json!(st.max_open));
            m.insert("max_depth".into(), json!(st.max_depth));
            m.insert("local_solves".into(), json!(st.local_solves));
            m.insert("root_bound".into(), json!(st.root_bound));
            if st.root_objective.is_finite() {
                m.insert("root_objective".into(), json!(st.root_objective));
            }
            m.insert(
                "time_to_first_incumbent_s".into(),
                json!(st.time_to_first_incumbent.as_secs_f64()),
            );
            m.insert(
                "time_to_best_incumbent_s".into(),
                json!(st.time_to_best_incumbent.as_secs_f64()),
            );
            m.insert("bytes_per_node".into(), json!(g.bytes_per_node));
            let history: Vec<Value> = st
                .history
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
                .collect();
            m.insert("bound_history".into(), Value::Array(history));
        }
    }
    m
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
