//! Figs. 7–8 of the seed paper (§III.C): the discretised problem with
//! H = 5, acceleration fixed at 0 and banks {−5, −3, −1, 1, 3, 5}°, solved
//! by the full tree and by PrunMethod-A / PrunMethod-B for several pruning
//! sizes K, with the continuous multi-start optimum as a reference.

use super::PlannerConfig;
use super::{
    Outputs, Progress, ReproduceConfig, Solve, config, levels, paper_problem, timed_solve,
};
use crate::ReportError;
use crate::plot::{Chart, Legend, Series, Style};
use crate::table::{Table, num};
use uavtrack::problem::DiscreteActions;
use uavtrack::search::exact::TreePlanner;
use uavtrack::search::exact::{ExactMethod, ExactSettings};
use uavtrack::{Plan, Problem};

/// Everything Figs. 7–8 need.
#[derive(Debug, Clone)]
pub struct DiscreteResult {
    /// Horizon.
    pub horizon: usize,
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
    /// Planners that were not available.
    pub missing: Vec<String>,
}

/// The seed paper's discrete problem: `paper` preset, horizon `h`,
/// accelerations {0}, six banks over ±bank_max.
pub fn paper_discrete_problem(h: usize) -> Result<Problem, ReportError> {
    let mut p = paper_problem(h)?;
    let bmax = p.uavs[0].limits.bank_max;
    p.discrete = Some(DiscreteActions {
        accels: vec![0.0],
        banks: levels(6, bmax),
    });
    Ok(p)
}

/// Builds and runs `pc` if the planner exists; `None` (and a note in
/// `missing`) otherwise.
pub fn try_solve(
    pc: &PlannerConfig,
    label: &str,
    problem: &Problem,
    warm: Option<&Plan>,
    repeats: usize,
    missing: &mut Vec<String>,
) -> Result<Option<Solve>, ReportError> {
    match pc.build() {
        Ok(p) => Ok(Some(timed_solve(p.as_ref(), problem, warm, repeats)?)),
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
    let problem = paper_discrete_problem(cfg.discrete_horizon)?;
    let reps = cfg.timing_repeats;
    let mut missing = Vec::new();
    progress.stage(
        "Figs. 7-8: tree and pruning",
        (3 + 2 * cfg.prune_ks.len()) as u64,
    );
    let full = TreePlanner::new(ExactSettings {
        method: ExactMethod::Enumerate,
        node_budget: cfg.node_budget,
        ..ExactSettings::default()
    });
    let tree = Some(timed_solve(&full, &problem, None, reps)?);
    let tree_cfg = PlannerConfig {
        node_budget: cfg.node_budget,
        ..config("tree", cfg.seed)
    };
    let bnb = try_solve(&tree_cfg, "tree", &problem, None, reps, &mut missing)?;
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
            if let Some(s) = try_solve(&pc, name, &problem, None, reps, &mut missing)? {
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
    let multistart = try_solve(&ms_cfg, "multistart", &problem, None, reps, &mut missing)?;
    progress.inc(1);
    let local_cfg = PlannerConfig {
        algorithm: alg,
        ..config("local", cfg.seed)
    };
    let zero = Plan::zeros(&problem);
    let local = try_solve(
        &local_cfg,
        "local",
        &problem,
        Some(&zero),
        reps,
        &mut missing,
    )?;
    progress.inc(1);
    let res = DiscreteResult {
        horizon: cfg.discrete_horizon,
        tree,
        bnb,
        prune_a,
        prune_b,
        multistart,
        local,
        missing,
    };
    write(&res, cfg, out)?;
    Ok(res)
}

fn write(
    res: &DiscreteResult,
    cfg: &ReproduceConfig,
    out: &mut Outputs,
) -> Result<(), ReportError> {
    let mut t = Table::new(&["method", "k", "objective", "time_s", "status", "iterations"]);
    let mut push = |method: &str, k: Option<usize>, s: &Solve| {
        t.push(vec![
            method.to_string(),
            k.map(|k| k.to_string()).unwrap_or_default(),
            num(s.objective),
            num(s.time.as_secs_f64()),
            s.status.name().to_string(),
            s.iterations.to_string(),
        ]);
    };
    if let Some(s) = &res.tree {
        push("tree", None, s);
    }
    if let Some(s) = &res.bnb {
        push("tree (branch-and-bound)", None, s);
    }
    for (k, s) in &res.prune_a {
        push("prune-a", Some(*k), s);
    }
    for (k, s) in &res.prune_b {
        push("prune-b", Some(*k), s);
    }
    if let Some(s) = &res.multistart {
        push("multistart (continuous)", None, s);
    }
    if let Some(s) = &res.local {
        push("local from zero plan (continuous)", None, s);
    }
    out.csv("fig7_fig8_tree_and_pruning", &t)?;
    let (k0, k1) = (
        *cfg.prune_ks.iter().min().unwrap_or(&1) as f64,
        *cfg.prune_ks.iter().max().unwrap_or(&1) as f64,
    );
    let hline = |name: &str, v: f64, c: usize| {
        Series::new(name, vec![(k0, v), (k1, v)], Style::Dashed).color(c)
    };
    let curve = |v: &[(usize, Solve)], f: &dyn Fn(&Solve) -> f64| {
        v.iter().map(|(k, s)| (*k as f64, f(s))).collect::<Vec<_>>()
    };
    let obj = |s: &Solve| s.objective;
    let ms_time = |s: &Solve| s.time.as_secs_f64() * 1e3;
    let mut c7 = Chart {
        log_x: true,
        x_ticks: Some(cfg.prune_ks.iter().map(|&k| k as f64).collect()),
        ..Chart::new(
            format!(
                "Fig. 7: final objective, MINLP with and without pruning (H = {})",
                res.horizon
            ),
            "pruning size K (nodes kept per level)",
            "final objective J (sum of tr P)",
        )
    };
    c7.series
        .push(Series::new("PrunMethod-A", curve(&res.prune_a, &obj), Style::LinePoints).color(0));
    c7.series.push(
        Series::new(
            "PrunMethod-B (w = 0.5)",
            curve(&res.prune_b, &obj),
            Style::LinePoints,
        )
        .color(1),
    );
    if let Some(s) = &res.tree {
        c7.series
            .push(hline("full tree (no pruning)", s.objective, 2));
    }
    if let Some(s) = &res.multistart {
        c7.series.push(hline(
            &format!("continuous multi-start n = {}", cfg.starts),
            s.objective,
            6,
        ));
    }
    if let Some(s) = &res.local {
        c7.series
            .push(hline("continuous local, zero start", s.objective, 3));
    }
    out.chart("fig7_objective", &c7)?;
    let mut c8 = Chart {
        log_x: true,
        x_ticks: Some(cfg.prune_ks.iter().map(|&k| k as f64).collect()),
        log_y: true,
        legend: Legend::LowerRight,
        ..Chart::new(
            format!(
                "Fig. 8: execution time, MINLP with and without pruning (H = {})",
                res.horizon
            ),
            "pruning size K (nodes kept per level)",
            "wall-clock time (ms)",
        )
    };
    c8.series.push(
        Series::new(
            "PrunMethod-A",
            curve(&res.prune_a, &ms_time),
            Style::LinePoints,
        )
        .color(0),
    );
    c8.series.push(
        Series::new(
            "PrunMethod-B (w = 0.5)",
            curve(&res.prune_b, &ms_time),
            Style::LinePoints,
        )
        .color(1),
    );
    if let Some(s) = &res.tree {
        c8.series
            .push(hline("full tree (no pruning)", ms_time(s), 2));
    }
    if let Some(s) = &res.bnb {
        c8.series
            .push(hline("exact by branch-and-bound", ms_time(s), 3));
    }
    if let Some(s) = &res.multistart {
        c8.series.push(hline(
            &format!("continuous multi-start n = {}", cfg.starts),
            ms_time(s),
            6,
        ));
    }
    out.chart("fig8_time", &c8)?;
    Ok(())
}
