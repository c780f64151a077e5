//! Global optimality on `paper` and `paper-hard`: for each horizon, the
//! certified lower bound of the continuous problem (`--solver global`), its
//! incumbent, and whether the multi-start with `n` starts reaches it
//! (Table I with a certificate); the gap against time of every certified
//! solve. On `paper-hard` (where the local optima lie far apart, see
//! [`super::local`]) the horizons are [`hard_horizons`]: one the solver
//! certifies and the horizon of Table I.

use super::{Outputs, Progress, ReproduceConfig};
use crate::ReportError;
use crate::plot::{Chart, Legend, Series, Style};
use crate::table::Table;
use std::time::Duration;
use uavtrack::Scenario;
use uavtrack::solver::global::{self, BoundPoint, GlobalSettings};
use uavtrack::solver::{MultistartSettings, multistart};

/// Horizons of the `paper-hard` rows: H = 4 (certified in well under a
/// second) and, except with `--quick`, H = 5 (certified in a few seconds,
/// BENCHMARKS.md) and the horizon of Table I.
pub fn hard_horizons(cfg: &ReproduceConfig) -> Vec<usize> {
    if cfg.quick {
        vec![4]
    } else {
        vec![4, 5, super::local::HORIZON]
    }
}

/// The largest horizon the global solver certifies to 1e-4 in about a
/// second on both presets (BENCHMARKS.md: `paper` and `paper-hard` H = 5
/// in 0.5–0.8 s on two threads; H = 6 takes 43–60 s, more than a report
/// row should); rows up to it get the longer time limit
/// ([`ReproduceConfig::global_hard_time_limit`]) on `paper` too.
pub const CERTIFIED_HORIZON: usize = 5;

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

/// One preset and horizon.
#[derive(Debug, Clone, PartialEq)]
pub struct GlobalRow {
    /// The preset.
    pub preset: String,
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
    /// Its time limit.
    pub time_limit: Duration,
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
    /// Time limit of each certified solve on `paper`.
    pub time_limit: Duration,
    /// Time limit of each certified solve on `paper-hard`.
    pub hard_time_limit: Duration,
    /// One row per preset and horizon: `paper` at the configured horizons,
    /// then `paper-hard` at [`hard_horizons`].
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
    let hard_time_limit = Duration::from_secs_f64(cfg.global_hard_time_limit);
    let gap_target = 1e-4;
    let cases: Vec<(&str, usize)> = cfg
        .global_horizons
        .iter()
        .map(|&h| ("paper", h))
        .chain(hard_horizons(cfg).into_iter().map(|h| ("paper-hard", h)))
        .collect();
    progress.stage("global optimality", cases.len() as u64);
    let mut rows = Vec::new();
    for &(preset, h) in &cases {
        let problem = Scenario::preset(preset)?.with_horizon(h)?.problem;
        let limit = if preset == "paper-hard" || h <= CERTIFIED_HORIZON {
            hard_time_limit
        } else {
            time_limit
        };
        let settings = GlobalSettings {
            gap: gap_target,
            time_limit: Some(limit),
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
            preset: preset.to_string(),
            horizon: h,
            lower_bound: g.lower_bound,
            objective: g.objective,
            gap: g.gap,
            status: g.status.name(),
            nodes: g.stats.nodes_expanded,
            time: g.stats.time,
            time_limit: limit,
            history: g.stats.history.clone(),
            multistarts,
        });
        progress.inc(1);
    }
    let mut header = vec![
        "preset".to_string(),
        "horizon".into(),
        "lower_bound".into(),
        "certified_objective".into(),
        "gap".into(),
        "status".into(),
        "boxes_expanded".into(),
        "time_s".into(),
        "time_limit_s".into(),
    ];
    for n in &cfg.table_starts {
        header.push(format!("multistart{n}_objective"));
        header.push(format!("multistart{n}_proven_gap"));
    }
    let mut t = Table::new(&header);
    for r in &rows {
        let mut row = vec![
            r.preset.clone(),
            r.horizon.to_string(),
            format!("{:.10}", r.lower_bound),
            format!("{:.10}", r.objective),
            format!("{:.6e}", r.gap),
            r.status.to_string(),
            r.nodes.to_string(),
            format!("{:.3}", r.time.as_secs_f64()),
            format!("{:.3}", r.time_limit.as_secs_f64()),
        ];
        for m in &r.multistarts {
            row.push(format!("{:.10}", m.objective));
            row.push(format!("{:.6e}", m.proven_gap));
        }
        t.push(row);
    }
    out.csv("global_optimality", &t)?;
    let mut chart = Chart {
        log_x: true,
        log_y: true,
        legend: Legend::Right,
        ..Chart::new(
            "Certified gap against time",
            "time since the start of the solve (s, log scale)",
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
            chart.series.push(
                Series::new(
                    format!("{} H = {}", r.preset, r.horizon),
                    pts,
                    Style::LinePoints,
                )
                .styled(i),
            );
        }
    }
    out.chart("global_gap_vs_time", &chart)?;
    Ok(GlobalResult {
        gap_target,
        time_limit,
        hard_time_limit,
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::super::NoProgress;
    use super::*;

    #[test]
    fn rows_cover_both_presets_with_valid_bounds_and_consistent_verdicts() {
        let cfg = ReproduceConfig {
            global_horizons: vec![2],
            global_time_limit: 5.0,
            table_starts: vec![1, 3],
            ..ReproduceConfig::quick()
        };
        assert_eq!(hard_horizons(&cfg), vec![4]);
        assert_eq!(
            hard_horizons(&ReproduceConfig::full()),
            vec![4, 5, super::super::local::HORIZON]
        );
        let dir = std::env::temp_dir().join(format!("uavtrack-global-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut out = Outputs::new(&dir);
        let g = run(&cfg, &mut out, &NoProgress).expect("run");
        let seen: Vec<(&str, usize)> = g
            .rows
            .iter()
            .map(|r| (r.preset.as_str(), r.horizon))
            .collect();
        assert_eq!(seen, vec![("paper", 2), ("paper-hard", 4)]);
        for r in &g.rows {
            assert!(r.lower_bound <= r.objective, "{r:?}");
            let limit = if r.preset == "paper-hard" || r.horizon <= CERTIFIED_HORIZON {
                cfg.global_hard_time_limit
            } else {
                5.0
            };
            assert_eq!(r.time_limit, Duration::from_secs_f64(limit));
            for m in &r.multistarts {
                // No plan is below the proven bound.
                assert!(m.objective >= r.lower_bound, "{m:?}");
                assert_eq!(m.reaches, m.objective <= r.objective * (1.0 + 1e-9));
            }
        }
        let csv = std::fs::read_to_string(dir.join("global_optimality.csv")).unwrap();
        assert!(csv.starts_with("preset,horizon,"));
        assert!(csv.contains("\npaper-hard,4,"));
        std::fs::remove_dir_all(&dir).ok();
    }
}
