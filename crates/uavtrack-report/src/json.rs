//! JSON of the solvers' typed statistics ([`SolverStats`]): the fields the
//! CLI's `plan --json` and the Python bindings' `info` report, built in one
//! place.

use serde_json::{Map, Value, json};
use uavtrack::SolverStats;
use uavtrack::planner::{LocalStats, TreeStats};
use uavtrack::search::SearchStats;

fn local_json(m: &mut Map<String, Value>, l: &LocalStats) {
    m.insert("algorithm".into(), json!(l.algorithm.name()));
    m.insert("tolerance".into(), json!(l.tolerance));
    m.insert("max_iter".into(), json!(l.max_iter));
    m.insert("stationarity".into(), json!(l.stationarity));
    m.insert("stages".into(), json!(l.stages));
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
                        "feasible": s.violation == 0.0,
                        "violation": s.violation,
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
            m.insert("nodes_discarded".into(), json!(st.nodes_discarded));
            m.insert("nodes_refined".into(), json!(st.nodes_refined));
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
