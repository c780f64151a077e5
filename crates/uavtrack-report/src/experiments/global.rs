//! Global optimality on `paper`: for each horizon, the certified lower
//! bound of the continuous problem (`--solver global`), its incumbent, and
//! whether the multi-start with `n` starts reaches it (Table I with a
//! certificate); the gap against time of every certified solve.

use super::{Outputs, Progress, ReproduceConfig, paper_problem};
use crate::ReportError;
use crate::plot::{Chart, Legend, Series, Style};
use crate::table::Table;
use std::time::Duration;
use uavtrack::solver::global::{self, BoundPoint, GlobalSettings};
use uavtrack::solver::{MultistartSettings, multistart};

/// The multi-start with `starts` starts at one horizon.
#[derive(Debug, Clone, PartialEq)]
pub struct MultistartRow {
    /// Number of starts.
    pub starts: usize,
    /// Its best `J`.
    pub objective: f64,
    /// Its proven relative gap `(J − lower_bound) / J`.
    pub proven_gap: f64,
    /// Whether it is at least as good as the certified incumbent (relative
    /// tolerance 1e-9).
    pub reaches: bool,
}

/// One horizon.
#[derive(Debug, Clone, PartialEq)]
pub struct GlobalRow {
    /// Horizon `H`.
    pub horizon: usize,
    /// Proven lower bound of `J` over all controls in the bounds.
    pub lower_bound: f64,
    /// The certified solve's incumbent `J`.
    pub objective: f64,
    /// Its relative gap.
    pub gap: f64,
    /// `optimal`, `time_limit` or `node_limit`.
    pub status: &'static str,
    /// Boxes expanded.
    pub nodes: u64,
    /// Wall time of the certified solve.
    pub time: Duration,
    /// The bound history (gap against time).
    pub history: Vec<BoundPoint>,
    /// The multi-starts.
    pub multistarts: Vec<MultistartRow>,
}

/// The experiment's result.
#[derive(Debug, Clone, PartialEq)]
pub struct GlobalResult {
    /// Gap target of the certified solves.
    pub gap_target: f64,
    /// Time limit of each certified solve.
    pub time_limit: Duration,
    /// One row per horizon.
    pub rows: Vec<GlobalRow>,
}

/// Runs the experiment and writes `global_optimality.csv` and the
/// `global_gap_vs_time` chart.
pub fn run(
    cfg: &ReproduceConfig,
    out: &mut Outputs,
    progress: &dyn Progress,
) -> Result<GlobalResult, ReportError> {
    let time_limit = Duration::from_secs_f64(cfg.global_time_limit);
    let gap_target = 1e-4;
    progress.stage("global optimality", cfg.global_horizons.len() as u64);
    let mut rows = Vec::new();
    for &h in &cfg.global_horizons {
        let problem = paper_problem(h)?;
        let settings = GlobalSettings {
            gap: gap_target,
            time_limit: Some(time_limit),
            seed: cfg.seed,
            root_starts: cfg.starts,
            threads: 1,
            ..GlobalSettings::default()
        };
        let g = global::solve(&problem, &settings, None, None)?;
        let multistarts = cfg
            .table_starts
            .iter()
            .map(|&n| {
                let ms = MultistartSettings {
                    starts: n,
                    seed: cfg.seed,
                    threads: 1,
                    local: uavtrack::solver::LocalSettings {
                        algorithm: cfg.algorithm.parse()?,
                        ..Default::default()
                    },
                    ..MultistartSettings::default()
                };
                let j = multistart(&problem, &ms, None).best_result().objective;
                Ok(MultistartRow {
                    starts: n,
                    objective: j,
                    proven_gap: global::relative_gap(j, g.lower_bound),
                    reaches: j <= g.objective * (1.0 + 1e-9),
                })
            })
            .collect::<Result<Vec<_>, ReportError>>()?;
        rows.push(GlobalRow {
            horizon: h,
            lower_bound: g.lower_bound,
            objective: g.objective,
            gap: g.gap,
            status: g.status.name(),
            nodes: g.stats.nodes_expanded,
            time: g.stats.time,
            history: g.stats.history.clone(),
            multistarts,
        });
        progress.inc(1);
    }
    let mut header = vec![
        "horizon".to_string(),
        "lower_bound".into(),
        "certified_objective".into(),
        "gap".into(),
        "status".into(),
        "boxes_expanded".into(),
        "time_s".into(),
    ];
    for n in &cfg.table_starts {
        header.push(format!("multistart{n}_objective"));
        header.push(format!("multistart{n}_proven_gap"));
    }
    let mut t = Table::new(&header);
    for r in &rows {
        let mut row = vec![
            r.horizon.to_string(),
            format!("{:.10}", r.lower_bound),
            format!("{:.10}", r.objective),
            format!("{:.6e}", r.gap),
            r.status.to_string(),
            r.nodes.to_string(),
            format!("{:.3}", r.time.as_secs_f64()),
        ];
        for m in &r.multistarts {
            row.push(format!("{:.10}", m.objective));
            row.push(format!("{:.6e}", m.proven_gap));
        }
        t.push(row);
    }
    out.csv("global_optimality", &t)?;
    let mut chart = Chart {
        log_y: true,
        legend: Legend::UpperRight,
        ..Chart::new(
            "Certified gap against time (paper)",
            "time (s)",
            "relative gap (J − lower bound) / J",
        )
    };
    for (i, r) in rows.iter().enumerate() {
        let pts: Vec<(f64, f64)> = r
            .history
            .iter()
            .map(|p| (p.time_s.max(1e-6), p.gap().max(1e-9)))
            .collect();
        if !pts.is_empty() {
            chart
                .series
                .push(Series::new(format!("H = {}", r.horizon), pts, Style::LinePoints).color(i));
        }
    }
    out.chart("global_gap_vs_time", &chart)?;
    Ok(GlobalResult {
        gap_target,
        time_limit,
        rows,
    })
}
