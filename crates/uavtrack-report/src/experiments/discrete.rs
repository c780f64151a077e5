//! Figs. 7–8 of the seed paper (§III.C): the discretised problem with
//! H = 5 and banks {−5, −3, −1, 1, 3, 5}°, solved by the full tree and by
//! PrunMethod-A / PrunMethod-B for several pruning sizes K, with the
//! continuous multi-start optimum as a reference — on two instances:
//!
//! * the paper's own set, acceleration fixed at 0 (6 actions per step):
//!   its optimum is bang-bang, so greedy pruning finds it at every K and
//!   the full tree (9,331 nodes) costs little;
//! * the same problem with three acceleration levels {−a_max, 0, a_max}
//!   (18 actions per step, 111,151 nodes in the full tree), where the full
//!   tree is expensive and small K loses optimality — the setting the
//!   paper's findings are about.
//!
//! Every time is the median of [`ReproduceConfig::discrete_repeats`]
//! solves; node counts are the nodes each search expanded.

use super::PlannerConfig;
use super::{Outputs, Progress, ReproduceConfig, Solve, config, levels, paper_problem};
use crate::ReportError;
use crate::plot::{Chart, Figure, Legend, Marker, Series, Style};
use crate::table::{Table, num};
use std::time::{Duration, Instant};
use uavtrack::problem::DiscreteActions;
use uavtrack::search::exact::TreePlanner;
use uavtrack::search::exact::{ExactMethod, ExactSettings};
use uavtrack::{Plan, Planner, Problem};

/// One instance of Figs. 7–8.
#[derive(Debug, Clone)]
pub struct Instance {
    /// Description for tables.
    pub label: String,
    /// Short description for chart titles.
    pub short: String,
    /// Acceleration levels of the action set (1 = {0}, the paper's).
    pub accel_levels: usize,
    /// Full tree: every node enumerated, as the seed paper solves its MINLP
    /// without pruning.
    pub tree: Option<Solve>,
    /// The same exact optimum by branch-and-bound (the `tree` planner).
    pub bnb: Option<Solve>,
    /// PrunMethod-A per K.
    pub prune_a: Vec<(usize, Solve)>,
    /// PrunMethod-B per K.
    pub prune_b: Vec<(usize, Solve)>,
    /// Continuous multi-start (reference).
    pub multistart: Option<Solve>,
    /// Continuous local solver from the zero plan (reference).
    pub local: Option<Solve>,
}

/// Everything Figs. 7–8 need.
#[derive(Debug, Clone)]
pub struct DiscreteResult {
    /// Horizon.
    pub horizon: usize,
    /// Timed repetitions of every solve (the median is reported).
    pub repeats: usize,
    /// The instances: first the one where pruning matters (three
    /// acceleration levels), then the paper's action set.
    pub instances: Vec<Instance>,
    /// Planners that were not available.
    pub missing: Vec<String>,
}

/// The seed paper's discrete problem: `paper` preset, horizon `h`,
/// accelerations {0}, six banks over ±bank_max.
pub fn paper_discrete_problem(h: usize) -> Result<Problem, ReportError> {
    discrete_problem(h, 1)
}

/// The `paper` preset at horizon `h` with `m` acceleration levels over
/// ±accel_max (1 = {0}) and the paper's six banks.
pub fn discrete_problem(h: usize, m: usize) -> Result<Problem, ReportError> {
    let mut p = paper_problem(h)?;
    let bmax = p.uavs[0].limits.bank_max;
    let amax = p.uavs[0].limits.accel_max;
    p.discrete = Some(DiscreteActions {
        accels: levels(m, amax),
        banks: levels(6, bmax),
    });
    Ok(p)
}

/// Runs `planner` on `problem` `repeats` times and reports the median
/// time (the plan of a deterministic planner does not change between
/// repetitions); a solve slower than [`super::REPEAT_BELOW`] is timed once.
pub fn median_timed_solve(
    planner: &dyn Planner,
    problem: &Problem,
    warm: Option<&Plan>,
    repeats: usize,
) -> Result<Solve, ReportError> {
    let mut times = Vec::new();
    let mut first: Option<Solve> = None;
    for _ in 0..repeats.max(1) {
        let t0 = Instant::now();
        let out = planner.fresh().plan(problem, warm)?;
        let time = t0.elapsed();
        times.push(time);
        if first.is_none() {
            first = Some(Solve {
                solver: out.solver.clone(),
                objective: super::objective_of(problem, &out.plan),
                time,
                status: out.status,
                iterations: out.iterations(),
                plan: out.plan,
            });
        }
        if time > super::REPEAT_BELOW {
            break;
        }
    }
    times.sort();
    let mut s = first.expect("at least one repetition");
    s.time = median_duration(&times);
    Ok(s)
}

fn median_duration(sorted: &[Duration]) -> Duration {
    let n = sorted.len();
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        (sorted[n / 2 - 1] + sorted[n / 2]) / 2
    }
}

/// Builds and runs `pc` if the planner exists; `None` (and a note in
/// `missing`) otherwise. Times are the median of `repeats` solves.
pub fn try_solve(
    pc: &PlannerConfig,
    label: &str,
    problem: &Problem,
    warm: Option<&Plan>,
    repeats: usize,
    missing: &mut Vec<String>,
) -> Result<Option<Solve>, ReportError> {
    match pc.build() {
        Ok(p) => Ok(Some(median_timed_solve(
            p.as_ref(),
            problem,
            warm,
            repeats,
        )?)),
        Err(_) => {
            if !missing.iter().any(|m| m == label) {
                missing.push(label.to_string());
            }
            Ok(None)
        }
    }
}

/// Runs the experiment and writes `fig7` and `fig8`.
pub fn run(
    cfg: &ReproduceConfig,
    out: &mut Outputs,
    progress: &dyn Progress,
) -> Result<DiscreteResult, ReportError> {
    let reps = cfg.discrete_repeats;
    let mut missing = Vec::new();
    progress.stage(
        "Figs. 7-8: tree and pruning",
        (2 * (3 + 2 * cfg.prune_ks.len())) as u64,
    );
    let mut instances = Vec::new();
    for m in [3, 1] {
        let problem = discrete_problem(cfg.discrete_horizon, m)?;
        let label = if m == 1 {
            "paper's set: 6 banks, a = 0".to_string()
        } else {
            format!("6 banks × {m} accelerations {{−a_max, 0, a_max}}")
        };
        let mut inst = run_instance(cfg, &problem, label, m, reps, &mut missing, progress)?;
        inst.short = if m == 1 {
            "paper's 6 actions (a = 0)".into()
        } else {
            format!("{} actions ({m} a × 6 banks)", 6 * m)
        };
        instances.push(inst);
    }
    let res = DiscreteResult {
        horizon: cfg.discrete_horizon,
        repeats: reps,
        instances,
        missing,
    };
    write(&res, cfg, out)?;
    Ok(res)
}

fn run_instance(
    cfg: &ReproduceConfig,
    problem: &Problem,
    label: String,
    accel_levels: usize,
    reps: usize,
    missing: &mut Vec<String>,
    progress: &dyn Progress,
) -> Result<Instance, ReportError> {
    // The full tree of these instances (at most 2.0e6 nodes at H = 5) is
    // enumerated whatever the budget of the larger studies.
    let actions = accel_levels * 6;
    let full = TreePlanner::new(ExactSettings {
        method: ExactMethod::Enumerate,
        node_budget: cfg
            .node_budget
            .max(super::resolution::tree_nodes(actions, problem.horizon)),
        ..ExactSettings::default()
    });
    let tree = Some(median_timed_solve(&full, problem, None, reps)?);
    let tree_cfg = PlannerConfig {
        node_budget: cfg.node_budget,
        ..config("tree", cfg.seed)
    };
    let bnb = try_solve(&tree_cfg, "tree", problem, None, reps, missing)?;
    progress.inc(1);
    let mut prune_a = Vec::new();
    let mut prune_b = Vec::new();
    for &k in &cfg.prune_ks {
        for (name, dst) in [("prune-a", &mut prune_a), ("prune-b", &mut prune_b)] {
            let pc = PlannerConfig {
                k,
                weight: 0.5,
                ..config(name, cfg.seed)
            };
            if let Some(s) = try_solve(&pc, name, problem, None, reps, missing)? {
                dst.push((k, s));
            }
            progress.inc(1);
        }
    }
    let alg = cfg.algorithm.clone();
    let ms_cfg = PlannerConfig {
        algorithm: alg.clone(),
        starts: cfg.starts,
        ..config("multistart", cfg.seed)
    };
    let multistart = try_solve(&ms_cfg, "multistart", problem, None, reps, missing)?;
    progress.inc(1);
    let local_cfg = PlannerConfig {
        algorithm: alg,
        ..config("local", cfg.seed)
    };
    let zero = Plan::zeros(problem);
    let local = try_solve(&local_cfg, "local", problem, Some(&zero), reps, missing)?;
    progress.inc(1);
    Ok(Instance {
        short: label.clone(),
        label,
        accel_levels,
        tree,
        bnb,
        prune_a,
        prune_b,
        multistart,
        local,
    })
}

fn write(
    res: &DiscreteResult,
    cfg: &ReproduceConfig,
    out: &mut Outputs,
) -> Result<(), ReportError> {
    let mut t = Table::new(&[
        "method",
        "k",
        "objective",
        "time_s",
        "status",
        "iterations",
        "instance",
        "accel_levels",
        "timing_repeats",
    ]);
    for inst in &res.instances {
        let mut push = |method: &str, k: Option<usize>, s: &Solve| {
            t.push(vec![
                method.to_string(),
                k.map(|k| k.to_string()).unwrap_or_default(),
                num(s.objective),
                num(s.time.as_secs_f64()),
                s.status.name().to_string(),
                s.iterations.to_string(),
                inst.label.clone(),
                inst.accel_levels.to_string(),
                res.repeats.to_string(),
            ]);
        };
        if let Some(s) = &inst.tree {
            push("tree", None, s);
        }
        if let Some(s) = &inst.bnb {
            push("tree (branch-and-bound)", None, s);
        }
        for (k, s) in &inst.prune_a {
            push("prune-a", Some(*k), s);
        }
        for (k, s) in &inst.prune_b {
            push("prune-b", Some(*k), s);
        }
        if let Some(s) = &inst.multistart {
            push("multistart (continuous)", None, s);
        }
        if let Some(s) = &inst.local {
            push("local from zero plan (continuous)", None, s);
        }
    }
    out.csv("fig7_fig8_tree_and_pruning", &t)?;
    let ks: Vec<f64> = cfg.prune_ks.iter().map(|&k| k as f64).collect();
    let (k0, k1) = (
        ks.iter().copied().fold(f64::INFINITY, f64::min),
        ks.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let hline = |name: &str, v: f64, c: usize| {
        Series::new(name, vec![(k0, v), (k1, v)], Style::Dashed).color(c)
    };
    let curve = |v: &[(usize, Solve)], f: &dyn Fn(&Solve) -> f64| {
        v.iter().map(|(k, s)| (*k as f64, f(s))).collect::<Vec<_>>()
    };
    let pa = |pts| {
        Series::new("PrunMethod-A", pts, Style::LinePoints)
            .color(0)
            .marker(Marker::Circle)
    };
    let pb = |pts| {
        Series::new("PrunMethod-B (w = 0.5)", pts, Style::LinePoints)
            .color(1)
            .marker(Marker::Triangle)
            .dash(crate::plot::Dash::Short)
    };
    let axis = |title: String, y: &str, log_y: bool| Chart {
        log_x: true,
        log_y,
        x_ticks: Some(ks.clone()),
        legend: Legend::Right,
        ..Chart::new(title, "pruning size K (nodes kept per level)", y)
    };
    let obj = |s: &Solve| s.objective;
    let ms_time = |s: &Solve| s.time.as_secs_f64() * 1e3;
    let nodes = |s: &Solve| s.iterations as f64;
    let mut fig7 = Vec::new();
    let mut fig8 = Vec::new();
    for inst in &res.instances {
        let mut c7 = axis(
            format!("Fig. 7: final J, {} (H = {})", inst.short, res.horizon),
            "final J (Σ tr P; m², m²/s²)",
            false,
        );
        c7.series.push(pa(curve(&inst.prune_a, &obj)));
        c7.series.push(pb(curve(&inst.prune_b, &obj)));
        if let Some(s) = &inst.tree {
            c7.series
                .push(hline("exact optimum (full tree)", s.objective, 2));
        }
        if let Some(s) = &inst.multistart {
            c7.series.push(
                hline(
                    &format!("continuous multi-start n = {}", cfg.starts),
                    s.objective,
                    6,
                )
                .dash(crate::plot::Dash::Dotted),
            );
        }
        fig7.push(c7);
        let mut c8 = axis(
            format!("Fig. 8: time (median of {}), {}", res.repeats, inst.short),
            "wall-clock time (ms)",
            true,
        );
        c8.series.push(pa(curve(&inst.prune_a, &ms_time)));
        c8.series.push(pb(curve(&inst.prune_b, &ms_time)));
        if let Some(s) = &inst.tree {
            c8.series
                .push(hline("full tree (no pruning)", ms_time(s), 2));
        }
        if let Some(s) = &inst.bnb {
            c8.series.push(
                hline("exact by branch-and-bound", ms_time(s), 3).dash(crate::plot::Dash::Short),
            );
        }
        if let Some(s) = &inst.multistart {
            c8.series.push(
                hline(
                    &format!("continuous multi-start n = {}", cfg.starts),
                    ms_time(s),
                    6,
                )
                .dash(crate::plot::Dash::Dotted),
            );
        }
        fig8.push(c8);
        let mut cn = axis(
            format!("Fig. 8: nodes expanded, {}", inst.short),
            "nodes expanded",
            true,
        );
        cn.series.push(pa(curve(&inst.prune_a, &nodes)));
        cn.series.push(pb(curve(&inst.prune_b, &nodes)));
        if let Some(s) = &inst.tree {
            cn.series.push(hline("full tree (no pruning)", nodes(s), 2));
        }
        if let Some(s) = &inst.bnb {
            cn.series.push(
                hline("exact by branch-and-bound", nodes(s), 3).dash(crate::plot::Dash::Short),
            );
        }
        fig8.push(cn);
    }
    let n = res.instances.len().max(1) as u32;
    out.figure(
        "fig7_objective",
        &Figure {
            panels: fig7,
            cols: 1,
            size: (1000, 520 * n),
        },
    )?;
    out.figure(
        "fig8_time",
        &Figure {
            panels: fig8,
            cols: 2,
            size: (1700, 520 * n),
        },
    )?;
    Ok(())
}
