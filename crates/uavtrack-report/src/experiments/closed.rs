//! Figs. 4–5 of the seed paper (§III.A, dynamic setting): the
//! receding-horizon loop with H = 6 — the trajectories of a local and the
//! multi-start planner in one run, and Monte Carlo CDFs of the runs' mean
//! target-location error for the local, multi-start, exact discrete and
//! hybrid planners.

use super::PlannerConfig;
use super::{Outputs, Progress, ReproduceConfig, config, paper_problem};
use crate::ReportError;
use crate::plot::{Chart, Dash, Figure, Marker, Series, Style};
use crate::sim::{Stats, cdf_chart_with, monte_carlo_table};
use crate::table::{Table, num};
use uavtrack::sim::{
    MonteCarloResult, MonteCarloSettings, RunResult, SimSettings, monte_carlo, simulate,
};
use uavtrack::{Planner, Problem};

/// One Monte Carlo study of a planner.
#[derive(Debug, Clone)]
pub struct Study {
    /// Legend label.
    pub label: String,
    /// Planner configuration.
    pub config: PlannerConfig,
    /// The result.
    pub result: MonteCarloResult,
}

impl Study {
    /// Statistics of the runs' mean errors.
    pub fn stats(&self) -> Stats {
        Stats::of(&self.result.mean_errors())
    }
}

/// Everything Figs. 4–5 need.
#[derive(Debug, Clone)]
pub struct ClosedResult {
    /// Horizon of the loop.
    pub horizon: usize,
    /// Steps per run.
    pub steps: usize,
    /// Runs per study.
    pub runs: usize,
    /// The two runs of Fig. 4 (label, run 0).
    pub fig4: Vec<(String, RunResult)>,
    /// The studies of Fig. 5.
    pub studies: Vec<Study>,
    /// Planners that were not available.
    pub missing: Vec<String>,
    /// Process noise intensity q of the target (m²/s³).
    pub process_noise: f64,
}

impl ClosedResult {
    /// The study whose planner is `solver` (first match).
    pub fn study(&self, solver: &str) -> Option<&Study> {
        self.studies.iter().find(|s| s.config.solver == solver)
    }
}

/// Runs one Monte Carlo study with a progress stage of its own.
pub fn study(
    problem: &Problem,
    label: &str,
    cfg: &PlannerConfig,
    planner: &dyn Planner,
    settings: &MonteCarloSettings,
    progress: &dyn Progress,
) -> Result<Study, ReportError> {
    progress.stage(&format!("Monte Carlo: {label}"), settings.runs as u64);
    let tick = |_n: usize| progress.inc(1);
    let result = monte_carlo(problem, planner, settings, &tick)?;
    Ok(Study {
        label: label.to_string(),
        config: cfg.clone(),
        result,
    })
}

/// The planners of Fig. 5: label and configuration.
pub fn fig5_planners(cfg: &ReproduceConfig) -> Vec<(String, PlannerConfig)> {
    let mut v = Vec::new();
    for alg in &cfg.local_algorithms {
        v.push((
            format!("local ({alg})"),
            PlannerConfig {
                algorithm: alg.clone(),
                ..config("local", cfg.seed)
            },
        ));
    }
    let alg = cfg.algorithm.clone();
    v.push((
        format!("multi-start n = {}", cfg.starts),
        PlannerConfig {
            algorithm: alg.clone(),
            starts: cfg.starts,
            ..config("multistart", cfg.seed)
        },
    ));
    v.push((
        "tree (exact, paper action set)".into(),
        PlannerConfig {
            node_budget: cfg.node_budget,
            ..config("tree", cfg.seed)
        },
    ));
    v.push((
        "hybrid (paper action set)".into(),
        PlannerConfig {
            algorithm: alg,
            node_budget: cfg.node_budget,
            ..config("hybrid", cfg.seed)
        },
    ));
    v
}

/// Runs the experiment and writes `fig4` and `fig5`.
pub fn run(
    cfg: &ReproduceConfig,
    out: &mut Outputs,
    progress: &dyn Progress,
) -> Result<ClosedResult, ReportError> {
    let problem = paper_problem(cfg.closed_horizon)?;
    let sim = SimSettings {
        steps: cfg.steps,
        warm_start: true,
        ..SimSettings::default()
    };
    let settings = MonteCarloSettings {
        runs: cfg.runs,
        sim,
        seed: cfg.seed,
        threads: 0,
    };
    let mut missing = Vec::new();
    let mut built = Vec::new();
    for (label, pc) in fig5_planners(cfg) {
        match pc.build() {
            Ok(p) => built.push((label, pc, p)),
            Err(_) => missing.push(label),
        }
    }
    // Fig. 4: run 0 of the first local planner and of the multi-start.
    let mut fig4 = Vec::new();
    progress.stage("Fig. 4: trajectories", 2);
    for (label, pc, p) in &built {
        let first_local = pc.solver == "local" && !fig4.iter().any(|(_, s, _)| s == "local");
        if first_local || pc.solver == "multistart" {
            let r = simulate(&problem, p.fresh().as_mut(), &sim, cfg.seed, 0)?;
            fig4.push((label.clone(), pc.solver.clone(), r));
            progress.inc(1);
        }
    }
    let fig4: Vec<(String, RunResult)> = fig4.into_iter().map(|(l, _, r)| (l, r)).collect();
    let mut studies = Vec::new();
    for (label, pc, p) in &built {
        studies.push(study(&problem, label, pc, p.as_ref(), &settings, progress)?);
    }
    let res = ClosedResult {
        horizon: cfg.closed_horizon,
        steps: cfg.steps,
        runs: cfg.runs,
        fig4,
        studies,
        missing,
        process_noise: problem.targets[0].process_noise,
    };
    write(&res, problem.dt, out)?;
    Ok(res)
}

fn write(res: &ClosedResult, dt: f64, out: &mut Outputs) -> Result<(), ReportError> {
    let mut t = Table::new(&[
        "planner",
        "step",
        "time_s",
        "uav_x_m",
        "uav_y_m",
        "uav_speed_mps",
        "uav_accel_mps2",
        "uav_bank_deg",
        "target_x_m",
        "target_y_m",
        "estimate_x_m",
        "estimate_y_m",
        "error_m",
        "cov_trace",
        "plan_time_s",
    ]);
    for (label, run) in &res.fig4 {
        for r in &run.records {
            let (u, tg) = (&r.uavs[0], &r.targets[0]);
            let (a, b, pt) = match &r.decision {
                Some(d) => (
                    num(d.controls[0].accel),
                    num(d.controls[0].bank.to_degrees()),
                    num(d.plan_time.as_secs_f64()),
                ),
                None => (String::new(), String::new(), String::new()),
            };
            t.push(vec![
                label.clone(),
                r.step.to_string(),
                num(r.step as f64 * dt),
                num(u.x),
                num(u.y),
                num(u.speed),
                a,
                b,
                num(tg.truth[0]),
                num(tg.truth[1]),
                num(tg.estimate[0]),
                num(tg.estimate[1]),
                num(tg.position_error()),
                num(tg.cov_trace()),
                pt,
            ]);
        }
    }
    out.csv("fig4_trajectories", &t)?;
    out.figure("fig4_trajectories", &fig4_figure(res, dt))?;
    let studies: Vec<(&str, &MonteCarloResult)> = res
        .studies
        .iter()
        .map(|s| (s.label.as_str(), &s.result))
        .collect();
    out.csv("fig5_monte_carlo_runs", &monte_carlo_table(&studies))?;
    // The paper's pair: the first local planner (fmincon's stand-in) and
    // the multi-start (knitro with multi-start); the others are extras.
    let pair: Vec<usize> = [
        res.studies.iter().position(|s| s.config.solver == "local"),
        res.studies
            .iter()
            .position(|s| s.config.solver == "multistart"),
    ]
    .into_iter()
    .flatten()
    .collect();
    let chart = cdf_chart_with(
        &format!(
            "Fig. 5: CDF of the mean target-location error, {} runs (H = {})",
            res.runs, res.horizon
        ),
        &studies,
        &pair,
    );
    out.chart("fig5_monte_carlo_cdf", &chart)?;
    out.csv("fig5_summary", &summary_table(&res.studies))?;
    Ok(())
}

/// Steps between the time marks and covariance ellipses of Fig. 4.
pub const FIG4_MARK_EVERY: usize = 10;

/// The 2σ ellipse of the position block of `cov` around `(cx, cy)`.
fn ellipse(cx: f64, cy: f64, cov: &nalgebra::Matrix4<f64>) -> Vec<(f64, f64)> {
    let m = nalgebra::Matrix2::new(cov[(0, 0)], cov[(0, 1)], cov[(1, 0)], cov[(1, 1)]);
    let e = nalgebra::SymmetricEigen::new(m);
    let (a, b) = (
        2.0 * e.eigenvalues[0].max(0.0).sqrt(),
        2.0 * e.eigenvalues[1].max(0.0).sqrt(),
    );
    let (u, v) = (e.eigenvectors.column(0), e.eigenvectors.column(1));
    (0..=40)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / 40.0;
            let (c, s) = (a * t.cos(), b * t.sin());
            (cx + c * u[0] + s * v[0], cy + c * u[1] + s * v[1])
        })
        .collect()
}

/// Fig. 4: the trajectories (UAV paths with start, time and end marks,
/// the true target path, each planner's estimated track with 2σ
/// covariance ellipses every [`FIG4_MARK_EVERY`] steps), and beside them
/// the target-location error and tr(P) against time.
fn fig4_figure(res: &ClosedResult, dt: f64) -> Figure {
    let mut traj = Chart {
        equal_aspect: true,
        size: (1200, 800),
        ..Chart::new(
            format!(
                "Fig. 4: trajectories, receding horizon H = {}, {} steps (run 0)",
                res.horizon, res.steps
            ),
            "east x (m)",
            "north y (m)",
        )
    };
    // The two panels on the right draw each planner as its UAV path on the
    // left (same colour and line pattern), so they need no legend.
    let mut err = Chart {
        legend: crate::plot::Legend::None,
        size: (600, 800),
        ..Chart::new(
            "target-location error, run 0 (lines as the UAVs')",
            "time (s)",
            "error |G(χ − ξ)| (m)",
        )
    };
    let mut tr = Chart {
        log_y: true,
        legend: crate::plot::Legend::None,
        size: (600, 800),
        ..Chart::new(
            "posterior tr P, run 0 (lines as the UAVs')",
            "time (s)",
            "tr P (m², m²/s²)",
        )
    };
    if let Some((_, r0)) = res.fig4.first() {
        let truth: Vec<(f64, f64)> = r0
            .records
            .iter()
            .map(|r| (r.targets[0].truth[0], r.targets[0].truth[1]))
            .collect();
        traj.series
            .push(Series::new("target (truth)", truth.clone(), Style::Line).color(6));
        if let Some(&end) = truth.last() {
            traj.series.push(
                Series::new("", vec![end], Style::Points)
                    .color(6)
                    .marker(Marker::Square)
                    .marker_size(5),
            );
        }
    }
    for (c, (label, run)) in res.fig4.iter().enumerate() {
        let color = c;
        let uav: Vec<(f64, f64)> = run
            .records
            .iter()
            .map(|r| (r.uavs[0].x, r.uavs[0].y))
            .collect();
        traj.series.push(
            Series::new(format!("UAV, {label}"), uav.clone(), Style::Line)
                .color(color)
                .dash(if c == 0 { Dash::Solid } else { Dash::Dashed }),
        );
        let est: Vec<(f64, f64)> = run
            .records
            .iter()
            .map(|r| (r.targets[0].estimate[0], r.targets[0].estimate[1]))
            .collect();
        traj.series.push(
            Series::new(format!("estimate, {label}"), est, Style::Line)
                .color(color)
                .dash(Dash::Dotted)
                .width(1),
        );
        for (i, r) in run.records.iter().enumerate().step_by(FIG4_MARK_EVERY) {
            let t = &r.targets[0];
            traj.series.push(
                Series::new(
                    if i == 0 {
                        format!("2σ ellipses every {FIG4_MARK_EVERY} steps, {label}")
                    } else {
                        String::new()
                    },
                    ellipse(t.estimate[0], t.estimate[1], &t.cov),
                    Style::Line,
                )
                .color(color)
                .width(1),
            );
        }
        let marks: Vec<usize> = (FIG4_MARK_EVERY..run.records.len())
            .step_by(FIG4_MARK_EVERY)
            .collect();
        traj.series.push(
            Series::new(
                if c == 0 {
                    format!("time marks every {} s", FIG4_MARK_EVERY as f64 * dt)
                } else {
                    String::new()
                },
                marks.iter().map(|&i| uav[i]).collect(),
                Style::Points,
            )
            .color(color)
            .marker(Marker::Diamond)
            .marker_size(4),
        );
        if c == 0 {
            traj.series.push(
                Series::text(
                    marks.iter().map(|&i| uav[i]).collect(),
                    marks
                        .iter()
                        .map(|&i| format!("{:.0} s", run.records[i].step as f64 * dt))
                        .collect(),
                )
                .color(color),
            );
        }
        traj.series.push(
            Series::new(
                if c == 0 {
                    "start (circle) / end (square)".to_string()
                } else {
                    String::new()
                },
                uav[..1].to_vec(),
                Style::Points,
            )
            .color(color)
            .marker(Marker::Circle),
        );
        if let Some(&end) = uav.last() {
            traj.series.push(
                Series::new("", vec![end], Style::Points)
                    .color(color)
                    .marker(Marker::Square)
                    .marker_size(5),
            );
        }
        let time = |i: usize| run.records[i].step as f64 * dt;
        err.series.push(
            Series::new(
                label.clone(),
                (0..run.records.len())
                    .map(|i| (time(i), run.records[i].targets[0].position_error()))
                    .collect(),
                Style::Line,
            )
            .styled(color),
        );
        tr.series.push(
            Series::new(
                label.clone(),
                (0..run.records.len())
                    .map(|i| (time(i), run.records[i].targets[0].cov_trace()))
                    .collect(),
                Style::Line,
            )
            .styled(color),
        );
    }
    Figure {
        panels: vec![traj, err, tr],
        cols: 3,
        size: (2400, 800),
    }
}

/// Per-study summary: error statistics and planning time.
pub fn summary_table(studies: &[Study]) -> Table {
    let mut t = Table::new(&[
        "planner",
        "runs",
        "mean_error_m",
        "median_error_m",
        "p10_error_m",
        "p90_error_m",
        "mean_plan_time_s",
        "wall_time_s",
    ]);
    for s in studies {
        let st = s.stats();
        t.push(vec![
            s.label.clone(),
            st.n.to_string(),
            num(st.mean),
            num(st.median),
            num(st.p10),
            num(st.p90),
            num(s.result.mean_plan_time().as_secs_f64()),
            num(s.result.wall_time.as_secs_f64()),
        ]);
    }
    t
}
