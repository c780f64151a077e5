//! Measured runs of the global solver: one CSV row per (preset, H) with
//! the gap reached at given times, from the bound history.
//!
//! `cargo run --release -p uavtrack --example global_sweep -- PRESET H_FROM H_TO GAP LIMIT_S [BRANCHING] [CHILDREN] [THREADS] [DISCRETE_BEAM] [NODE_BUDGET] [WITHIN] [TAYLOR] [TAYLOR_WITHIN] [MEAN_VALUE] [TAYLOR_DEGREE] [UNCLAMPED] [TAYLOR_CHILD_WITHIN] [TAYLOR_RECUT] [TAYLOR_RECUT_DEPTH]`
//!
//! `WITHIN` is [`GlobalSettings::mean_value_within`], `TAYLOR` (`0`/`1`)
//! [`GlobalSettings::taylor`], `TAYLOR_WITHIN`
//! [`GlobalSettings::taylor_within`], `MEAN_VALUE` (`0`/`1`)
//! [`GlobalSettings::mean_value`], `TAYLOR_DEGREE` (`1`/`2`)
//! [`GlobalSettings::taylor_degree`], `UNCLAMPED` (`0`/`1`)
//! [`GlobalSettings::unclamped_only`], `TAYLOR_CHILD_WITHIN`
//! [`GlobalSettings::taylor_child_within`], `TAYLOR_RECUT` and
//! `TAYLOR_RECUT_DEPTH` [`GlobalSettings::taylor_recut`] and
//! [`GlobalSettings::taylor_recut_depth`]. With `SWEEP_HISTORY` set in the
//! environment, the bound history goes to stderr (`H time_s boxes gap`).

use std::time::Duration;
use uavtrack::Scenario;
use uavtrack::solver::global::{Branching, GlobalSettings, solve};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let preset = a.get(1).map_or("paper", |s| s.as_str());
    let num = |i: usize, default: f64| a.get(i).and_then(|s| s.parse().ok()).unwrap_or(default);
    let count = |i: usize, default: usize| a.get(i).and_then(|s| s.parse().ok()).unwrap_or(default);
    let flag = |i: usize, default: bool| a.get(i).map_or(default, |s| s != "0");
    let d = GlobalSettings::default();
    let h0 = count(2, 4);
    let h1 = count(3, h0);
    let gap = num(4, 1e-4);
    let limit = num(5, 10.0);
    let branching = match a.get(6).map(|s| s.as_str()) {
        Some("earliest") => Branching::Earliest,
        _ => Branching::Widest,
    };
    let children = count(7, 2);
    let threads = count(8, 0);
    let discrete_beam = count(9, 0);
    let node_budget: u64 = a
        .get(10)
        .and_then(|s| s.parse().ok())
        .unwrap_or(d.node_budget);
    let within = num(11, d.mean_value_within);
    let taylor = flag(12, d.taylor);
    let taylor_within = num(13, d.taylor_within);
    let mean_value = flag(14, d.mean_value);
    let taylor_degree = count(15, d.taylor_degree);
    let unclamped_only = flag(16, d.unclamped_only);
    let taylor_child_within = num(17, d.taylor_child_within);
    let taylor_recut = count(18, d.taylor_recut);
    let taylor_recut_depth = num(19, d.taylor_recut_depth);
    println!(
        "preset,H,branching,children,threads,status,objective,lower_bound,gap,nodes,max_open,time_s,root_objective,time_to_best_incumbent_s,gap_at_0.1s,gap_at_1s,gap_at_10s,gap_at_60s"
    );
    for h in h0..=h1 {
        let p = Scenario::preset(preset)
            .expect("preset")
            .with_horizon(h)
            .expect("horizon")
            .problem;
        let s = GlobalSettings {
            gap,
            time_limit: Some(Duration::from_secs_f64(limit)),
            branching,
            children,
            threads,
            discrete_beam,
            node_budget,
            mean_value,
            mean_value_within: within,
            taylor,
            taylor_within,
            taylor_degree,
            unclamped_only,
            taylor_child_within,
            taylor_recut,
            taylor_recut_depth,
            ..Default::default()
        };
        let r = solve(&p, &s, None, None).expect("solve");
        if std::env::var_os("SWEEP_HISTORY").is_some() {
            for q in &r.stats.history {
                eprintln!("H {:.3} {} {:.3e}", q.time_s, q.nodes, q.gap());
            }
            let st = &r.stats;
            eprintln!(
                "S expanded {} created {} pruned {} discarded {} refined {} local {}",
                st.nodes_expanded,
                st.nodes_created,
                st.nodes_pruned,
                st.nodes_discarded,
                st.nodes_refined,
                st.local_solves
            );
        }
        let at = |t: f64| {
            r.stats
                .history
                .iter()
                .take_while(|q| q.time_s <= t)
                .last()
                .map_or(f64::NAN, |q| q.gap())
        };
        println!(
            "{preset},{h},{},{children},{threads},{},{:.9},{:.9},{:.3e},{},{},{:.3},{:.9},{:.4},{:.3e},{:.3e},{:.3e},{:.3e}",
            branching.name(),
            r.status.name(),
            r.objective,
            r.lower_bound,
            r.gap,
            r.stats.nodes_expanded,
            r.stats.max_open,
            r.stats.time.as_secs_f64(),
            r.stats.root_objective,
            r.stats.time_to_best_incumbent.as_secs_f64(),
            at(0.1),
            at(1.0),
            at(10.0),
            at(60.0),
        );
    }
}
