//! A small driver for instruction counts of the physics hot paths
//! (`valgrind --tool=callgrind`, load-independent; see BENCHMARKS.md).
//!
//! `physics_count MODE N`: evaluates `N` times, on the `paper` preset at
//! H = 10 with the plan of `benches/core.rs`, one of
//! `j` (J), `grad` (J + ∇J), `bnb` (branch-and-bound of the tree, H = 8);
//! `team-j`, `team-grad`, `team-bnb` (H = 6) do the same on `team`;
//! `env-j`, `env-grad`, `env-bnb` on `paper` in an environment (wind, two
//! occluding discs, one of them no-fly, a third disc only no-fly);
//! `urban-j`, `urban-grad`, `urban-viol` (the violation of the plan),
//! `urban-bnb` on the `urban` preset (H = 6), and `blind-*` the same on
//! `urban` without its environment.
//! The per-call count is the difference of two runs with different `N`
//! divided by the difference of the `N`.

use std::hint::black_box;
use uavtrack::search::ActionTree;
use uavtrack::search::exact::{self, ExactSettings};
use uavtrack::{NboObjective, Parametrization, Scenario};

#[path = "../benches/common/mod.rs"]
mod common;

use common::plan;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map_or("j", String::as_str);
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let urban = mode.strip_prefix("urban-");
    let blind = mode.strip_prefix("blind-");
    let (preset, mode, bnb_h, env) = match (mode.strip_prefix("team-"), mode.strip_prefix("env-")) {
        (Some(m), _) => ("team", m, 6, false),
        (_, Some(m)) => ("paper", m, 8, true),
        _ => match urban.or(blind) {
            Some(m) => ("urban", m, 6, false),
            None => ("paper", mode, 8, false),
        },
    };
    let mut s = Scenario::preset(preset).unwrap();
    if blind.is_some() {
        s.problem = s.problem.without_environment();
    }
    if env {
        let text = format!(
            "{}\n[wind]\nvx = 2.0\nvy = -1.0\n\
             [[obstacle]]\nx = 30.0\ny = 20.0\nradius = 6.0\nno_fly = false\n\
             [[obstacle]]\nx = 60.0\ny = 30.0\nradius = 5.0\n\
             [[obstacle]]\nx = 80.0\ny = -20.0\nradius = 10.0\noccludes = false\n",
            uavtrack::scenario::presets::toml(preset).unwrap()
        );
        s = Scenario::from_toml_str(&text).unwrap();
    }
    let mut acc = 0.0;
    match mode {
        "j" | "grad" => {
            let mut obj = NboObjective::new(&s.problem);
            let x = plan(obj.dim());
            let mut g = vec![0.0; obj.dim()];
            for _ in 0..n {
                acc += if mode == "j" {
                    obj.value(black_box(&x), Parametrization::Controls)
                } else {
                    obj.value_and_gradient(black_box(&x), Parametrization::Controls, &mut g)
                };
            }
        }
        "viol" => {
            let x = plan(s.problem.dim());
            let pl = uavtrack::Plan::from_flat(&x, s.problem.uavs.len());
            for _ in 0..n {
                acc += s.problem.violation(black_box(&pl));
            }
        }
        "bnb" => {
            let s = s.with_horizon(bnb_h).unwrap();
            let tree = ActionTree::new(&s.problem).unwrap();
            for _ in 0..n {
                acc += exact::solve(black_box(&tree), &ExactSettings::default())
                    .unwrap()
                    .objective;
            }
        }
        other => panic!("unknown mode {other}"),
    }
    println!("{acc}");
}
