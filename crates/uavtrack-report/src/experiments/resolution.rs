//! Beyond the seed paper: the resolution study it proposes but never ran.
//!
//! The seed paper attributes the discrete (MINLP) planner's loss against the
//! local solver to the coarse discretisation of the control space. This
//! experiment refines it — more bank levels (6, 12, 24, 48, …, evenly
//! spaced over ±bank_max; six levels are the paper's set) and acceleration
//! levels added ({0} as in the paper, then {−a, 0, a}, …, `a` = accel_max) —
//! and compares the exact discrete optimum and the hybrid planner with the
//! continuous multi-start solver, in the open loop (objective, time) and in
//! the closed loop (Monte Carlo error). A continuous multi-start restricted
//! to fixed speed (`accel_max = 0`) separates the effect of the speed
//! control from that of the bank resolution.

use super::PlannerConfig;
use super::closed::{ClosedResult, Study, study};
use super::discrete::try_solve;
use super::{Outputs, Progress, ReproduceConfig, Solve, config, levels, paper_problem};
use crate::ReportError;
use crate::plot::{Chart, Legend, Series, Style};
use crate::sim::{cdf_chart, monte_carlo_table};
use crate::table::{Table, num};
use std::time::Duration;
use uavtrack::problem::DiscreteActions;
use uavtrack::search::exact::ExactSettings;
use uavtrack::search::exact::TreePlanner;
use uavtrack::sim::{MonteCarloResult, MonteCarloSettings, SimSettings};
use uavtrack::{Plan, Problem, SolveStatus};

/// The problem with `m` acceleration levels and `n` bank levels; with
/// `fixed_speed` the UAV's acceleration bound is 0 (continuous solvers then
/// fly at constant speed).
pub fn with_actions(base: &Problem, m: usize, n: usize, fixed_speed: bool) -> Problem {
    let mut p = base.clone();
    let lim = p.uavs[0].limits;
    p.discrete = Some(DiscreteActions {
        accels: levels(m, lim.accel_max),
        banks: levels(n, lim.bank_max),
    });
    if fixed_speed {
        for u in &mut p.uavs {
            u.limits.accel_max = 0.0;
        }
    }
    p
}

/// Total nodes of the full tree, `Σ_{k=1..H} (M N)^k` (saturating).
pub fn tree_nodes(actions: usize, h: usize) -> u64 {
    let mut total: u64 = 0;
    let mut level: u64 = 1;
    for _ in 0..h {
        level = level.saturating_mul(actions as u64);
        total = total.saturating_add(level);
    }
    total
}

/// One action set of the open-loop grid.
#[derive(Debug, Clone)]
pub struct Cell {
    /// Acceleration levels `M`.
    pub accels: usize,
    /// Bank levels `N`.
    pub banks: usize,
    /// Nodes of the full tree.
    pub nodes: u64,
    /// Exact discrete optimum (branch-and-bound), if it finished.
    pub exact: Option<Solve>,
    /// Why there is no exact optimum.
    pub exact_note: Option<String>,
    /// Hybrid planner (discrete search, then continuous refinement).
    pub hybrid: Option<Solve>,
}

/// Everything the resolution study reports.
#[derive(Debug, Clone)]
pub struct ResolutionResult {
    /// Horizon of the open-loop grid.
    pub open_horizon: usize,
    /// The open-loop grid, accelerations outer, banks inner.
    pub grid: Vec<Cell>,
    /// Continuous multi-start (full control).
    pub multistart: Option<Solve>,
    /// Continuous multi-start at fixed speed.
    pub multistart_fixed: Option<Solve>,
    /// Continuous local solver from the zero plan.
    pub local: Option<Solve>,
    /// Closed-loop horizon.
    pub closed_horizon: usize,
    /// Closed-loop runs per study (the exact studies other than the
    /// paper's set have [`ResolutionResult::exact_runs`]).
    pub runs: usize,
    /// Runs of the exact closed-loop studies other than the paper's set.
    pub exact_runs: usize,
    /// Closed-loop steps per run.
    pub steps: usize,
    /// Beam width of the closed-loop beam studies.
    pub beam_k: usize,
    /// Closed-loop studies.
    pub closed: Vec<ClosedStudy>,
    /// Planners that were not available.
    pub missing: Vec<String>,
}

/// What a closed-loop study of the resolution study flies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// The seed paper's cheapest MINLP: PrunMethod-B, K = 10.
    PaperPruned,
    /// Exact discrete optimum (`tree`).
    Exact,
    /// Beam search over the discrete set.
    Beam,
    /// Hybrid planner.
    Hybrid,
    /// Continuous multi-start.
    Continuous,
    /// Continuous multi-start at fixed speed.
    ContinuousFixedSpeed,
}

/// One closed-loop study of the resolution study.
#[derive(Debug, Clone)]
pub struct ClosedStudy {
    /// The study.
    pub study: Study,
    /// What it flies.
    pub kind: Kind,
    /// `(acceleration levels, bank levels)` of a discrete planner.
    pub set: Option<(usize, usize)>,
}

impl ClosedStudy {
    /// Mean over runs of the run's mean error (m).
    pub fn error(&self) -> f64 {
        self.study.stats().mean
    }

    /// Whether the planner flies at fixed speed (no acceleration levels).
    pub fn fixed_speed(&self) -> bool {
        match self.kind {
            Kind::ContinuousFixedSpeed => true,
            Kind::Continuous => false,
            _ => self.set.is_some_and(|(m, _)| m == 1),
        }
    }
}

/// Label of a discrete action set.
pub fn set_label(m: usize, n: usize) -> String {
    let acc = match m {
        1 => "a = 0".to_string(),
        3 => "a in {-a_max, 0, a_max}".to_string(),
        m => format!("{m} accel levels"),
    };
    format!("{n} banks, {acc}")
}

/// Runs the study; `closed` (Figs. 4–5) is reused for the planners it
/// already simulated with the same sizes.
pub fn run(
    cfg: &ReproduceConfig,
    closed: Option<&ClosedResult>,
    out: &mut Outputs,
    progress: &dyn Progress,
) -> Result<ResolutionResult, ReportError> {
    let mut missing = Vec::new();
    let h = cfg.discrete_horizon;
    let base = paper_problem(h)?;
    let reps = cfg.timing_repeats;
    let alg = cfg.algorithm.clone();
    let hybrid_cfg = PlannerConfig {
        algorithm: alg.clone(),
        node_budget: cfg.node_budget,
        ..config("hybrid", cfg.seed)
    };
    let ms_cfg = PlannerConfig {
        algorithm: alg.clone(),
        starts: cfg.starts,
        ..config("multistart", cfg.seed)
    };

    // Open loop: the exact optimum by branch-and-bound under a time limit.
    progress.stage(
        "Resolution: open loop",
        (cfg.accel_levels.len() * cfg.bank_levels.len() + 3) as u64,
    );
    let exact = TreePlanner::new(ExactSettings {
        time_limit: Some(Duration::from_secs_f64(cfg.exact_time_limit)),
        ..ExactSettings::default()
    });
    let mut grid = Vec::new();
    for &m in &cfg.accel_levels {
        for &n in &cfg.bank_levels {
            let p = with_actions(&base, m, n, false);
            let nodes = tree_nodes(m * n, h);
            let (exact, exact_note) = match super::timed_solve(&exact, &p, None, reps) {
                Ok(s) => {
                    let note = (s.status != SolveStatus::Optimal)
                        .then(|| format!("stopped after {} s: best found", cfg.exact_time_limit));
                    (Some(s), note)
                }
                Err(ReportError::Library(e)) => (None, Some(e.to_string())),
                Err(e) => return Err(e),
            };
            let hybrid = try_solve(&hybrid_cfg, "hybrid", &p, None, reps, &mut missing)?;
            grid.push(Cell {
                accels: m,
                banks: n,
                nodes,
                exact,
                exact_note,
                hybrid,
            });
            progress.inc(1);
        }
    }
    let multistart = try_solve(&ms_cfg, "multistart", &base, None, reps, &mut missing)?;
    progress.inc(1);
    let fixed = with_actions(&base, 1, 6, true);
    let multistart_fixed = try_solve(&ms_cfg, "multistart", &fixed, None, reps, &mut missing)?;
    progress.inc(1);
    let local_cfg = PlannerConfig {
        algorithm: alg.clone(),
        ..config("local", cfg.seed)
    };
    let local = try_solve(
        &local_cfg,
        "local",
        &base,
        Some(&Plan::zeros(&base)),
        reps,
        &mut missing,
    )?;
    progress.inc(1);

    // Closed loop.
    let ch = cfg.closed_horizon;
    let cbase = paper_problem(ch)?;
    let settings = |runs: usize| MonteCarloSettings {
        runs,
        sim: SimSettings {
            steps: cfg.steps,
            warm_start: true,
            ..SimSettings::default()
        },
        seed: cfg.seed,
        threads: 0,
    };
    let same_sizes = closed
        .is_some_and(|c| c.runs == cfg.resolution_runs && c.steps == cfg.steps && c.horizon == ch);
    let reuse = |solver: &str| -> Option<Study> {
        if same_sizes {
            closed.and_then(|c| c.study(solver)).cloned()
        } else {
            None
        }
    };
    let mut studies: Vec<ClosedStudy> = Vec::new();
    let mut add = |label: String,
                   kind: Kind,
                   pc: &PlannerConfig,
                   p: &Problem,
                   set: Option<(usize, usize)>,
                   runs: usize,
                   reuse_ok: bool,
                   missing: &mut Vec<String>|
     -> Result<(), ReportError> {
        if reuse_ok {
            if let Some(mut study) = reuse(&pc.solver) {
                study.label = label;
                studies.push(ClosedStudy { study, kind, set });
                return Ok(());
            }
        }
        match pc.build() {
            Ok(pl) => {
                let study = study(p, &label, pc, pl.as_ref(), &settings(runs), progress)?;
                studies.push(ClosedStudy { study, kind, set });
            }
            Err(_) => {
                if !missing.contains(&pc.solver) {
                    missing.push(pc.solver.clone());
                }
            }
        }
        Ok(())
    };
    let runs = cfg.resolution_runs;
    // The seed paper's MINLP, pruned as cheaply as it allows (B, K = 10).
    let pb10 = PlannerConfig {
        k: 10,
        weight: 0.5,
        ..config("prune-b", cfg.seed)
    };
    add(
        format!("prune-b K = 10, {}", set_label(1, 6)),
        Kind::PaperPruned,
        &pb10,
        &with_actions(&cbase, 1, 6, false),
        Some((1, 6)),
        runs,
        false,
        &mut missing,
    )?;
    let tree_cfg = PlannerConfig {
        node_budget: cfg.node_budget,
        ..config("tree", cfg.seed)
    };
    for &(m, n) in &cfg.exact_closed {
        // Fig. 5's tree study flew the paper's set: reuse it.
        let paper_set = m == 1 && n == 6;
        let r = if paper_set {
            runs
        } else {
            cfg.exact_runs.min(runs)
        };
        add(
            format!(
                "tree (exact), {}{}",
                set_label(m, n),
                if r < runs {
                    format!(", {r} runs")
                } else {
                    String::new()
                }
            ),
            Kind::Exact,
            &tree_cfg,
            &with_actions(&cbase, m, n, false),
            Some((m, n)),
            r,
            paper_set,
            &mut missing,
        )?;
    }
    let beam_cfg = PlannerConfig {
        k: cfg.closed_beam_k,
        node_budget: cfg.node_budget,
        ..config("beam", cfg.seed)
    };
    for &(m, n) in &cfg.closed_grid {
        add(
            format!("beam K = {}, {}", cfg.closed_beam_k, set_label(m, n)),
            Kind::Beam,
            &beam_cfg,
            &with_actions(&cbase, m, n, false),
            Some((m, n)),
            runs,
            false,
            &mut missing,
        )?;
    }
    add(
        format!("hybrid, {}", set_label(1, 6)),
        Kind::Hybrid,
        &hybrid_cfg,
        &with_actions(&cbase, 1, 6, false),
        Some((1, 6)),
        runs,
        true,
        &mut missing,
    )?;
    add(
        format!("multi-start n = {}, fixed speed (a = 0)", cfg.starts),
        Kind::ContinuousFixedSpeed,
        &ms_cfg,
        &with_actions(&cbase, 1, 6, true),
        None,
        runs,
        false,
        &mut missing,
    )?;
    add(
        format!("multi-start n = {}", cfg.starts),
        Kind::Continuous,
        &ms_cfg,
        &cbase,
        None,
        runs,
        true,
        &mut missing,
    )?;
    let res = ResolutionResult {
        open_horizon: h,
        grid,
        multistart,
        multistart_fixed,
        local,
        closed_horizon: ch,
        runs,
        exact_runs: cfg.exact_runs.min(runs),
        steps: cfg.steps,
        beam_k: cfg.closed_beam_k,
        closed: studies,
        missing,
    };
    write(&res, cfg, out)?;
    Ok(res)
}

fn write(
    res: &ResolutionResult,
    cfg: &ReproduceConfig,
    out: &mut Outputs,
) -> Result<(), ReportError> {
    let mut t = Table::new(&[
        "accel_levels",
        "bank_levels",
        "actions",
        "tree_nodes",
        "exact_objective",
        "exact_time_s",
        "exact_status",
        "hybrid_objective",
        "hybrid_time_s",
        "note",
    ]);
    for c in &res.grid {
        t.push(vec![
            c.accels.to_string(),
            c.banks.to_string(),
            (c.accels * c.banks).to_string(),
            c.nodes.to_string(),
            c.exact
                .as_ref()
                .map(|s| num(s.objective))
                .unwrap_or_default(),
            c.exact
                .as_ref()
                .map(|s| num(s.time.as_secs_f64()))
                .unwrap_or_default(),
            c.exact
                .as_ref()
                .map(|s| s.status.name().to_string())
                .unwrap_or_default(),
            c.hybrid
                .as_ref()
                .map(|s| num(s.objective))
                .unwrap_or_default(),
            c.hybrid
                .as_ref()
                .map(|s| num(s.time.as_secs_f64()))
                .unwrap_or_default(),
            c.exact_note.clone().unwrap_or_default(),
        ]);
    }
    for (name, s) in [
        ("multistart (continuous)", &res.multistart),
        ("multistart fixed speed (continuous)", &res.multistart_fixed),
        ("local from zero plan (continuous)", &res.local),
    ] {
        if let Some(s) = s {
            t.push(vec![
                String::new(),
                String::new(),
                String::new(),
                String::new(),
                num(s.objective),
                num(s.time.as_secs_f64()),
                s.status.name().to_string(),
                String::new(),
                String::new(),
                name.to_string(),
            ]);
        }
    }
    out.csv("resolution_open_loop", &t)?;
    let (b0, b1) = (
        *cfg.bank_levels.iter().min().unwrap_or(&2) as f64,
        *cfg.bank_levels.iter().max().unwrap_or(&2) as f64,
    );
    let hline = |name: String, v: f64, c: usize| {
        Series::new(name, vec![(b0, v), (b1, v)], Style::Dashed).color(c)
    };
    let mut cj = Chart {
        log_x: true,
        x_ticks: Some(cfg.bank_levels.iter().map(|&n| n as f64).collect()),
        ..Chart::new(
            format!(
                "Resolution study: objective of the discretised problem (H = {})",
                res.open_horizon
            ),
            "bank levels N (evenly spaced over ±bank_max)",
            "final objective J = Σ tr P (m², m²/s²)",
        )
    };
    let mut ct = Chart {
        log_x: true,
        x_ticks: Some(cfg.bank_levels.iter().map(|&n| n as f64).collect()),
        log_y: true,
        legend: Legend::Right,
        ..Chart::new(
            format!("Resolution study: solve time (H = {})", res.open_horizon),
            "bank levels N (evenly spaced over ±bank_max)",
            "wall-clock time (ms)",
        )
    };
    for (i, &m) in cfg.accel_levels.iter().enumerate() {
        let cells: Vec<&Cell> = res.grid.iter().filter(|c| c.accels == m).collect();
        let acc = set_label(m, 0).replacen("0 banks, ", "", 1);
        let pts = |f: &dyn Fn(&Solve) -> f64, hy: bool| -> Vec<(f64, f64)> {
            cells
                .iter()
                .filter_map(|c| {
                    if hy {
                        c.hybrid.as_ref()
                    } else {
                        c.exact.as_ref()
                    }
                    .map(|s| (c.banks as f64, f(s)))
                })
                .collect()
        };
        let j = |s: &Solve| s.objective;
        let ms = |s: &Solve| s.time.as_secs_f64() * 1e3;
        cj.series.push(
            Series::new(
                format!("exact discrete, {acc}"),
                pts(&j, false),
                Style::LinePoints,
            )
            .styled(2 * i),
        );
        cj.series.push(
            Series::new(format!("hybrid, {acc}"), pts(&j, true), Style::Points)
                .styled(2 * i + 1)
                .marker_size(3),
        );
        ct.series.push(
            Series::new(
                format!("exact discrete, {acc}"),
                pts(&ms, false),
                Style::LinePoints,
            )
            .styled(2 * i),
        );
        ct.series.push(
            Series::new(format!("hybrid, {acc}"), pts(&ms, true), Style::Points)
                .styled(2 * i + 1)
                .marker_size(3),
        );
    }
    if let Some(s) = &res.multistart {
        cj.series
            .push(hline("continuous multi-start".into(), s.objective, 6));
        ct.series.push(hline(
            "continuous multi-start".into(),
            s.time.as_secs_f64() * 1e3,
            6,
        ));
    }
    if let Some(s) = &res.multistart_fixed {
        cj.series.push(
            hline("continuous multi-start, fixed speed".into(), s.objective, 8)
                .dash(crate::plot::Dash::Dotted),
        );
    }
    out.chart("resolution_objective", &cj)?;
    out.chart("resolution_time", &ct)?;
    let studies: Vec<(&str, &MonteCarloResult)> = res
        .closed
        .iter()
        .map(|c| (c.study.label.as_str(), &c.study.result))
        .collect();
    out.csv("resolution_closed_loop_runs", &monte_carlo_table(&studies))?;
    let only: Vec<Study> = res.closed.iter().map(|c| c.study.clone()).collect();
    out.csv(
        "resolution_closed_loop_summary",
        &super::closed::summary_table(&only),
    )?;
    let chart = cdf_chart(
        &format!(
            "Resolution study: CDF of the mean error, {} runs (H = {})",
            res.runs, res.closed_horizon
        ),
        &studies,
    );
    out.chart("resolution_closed_loop_cdf", &chart)?;
    Ok(())
}
