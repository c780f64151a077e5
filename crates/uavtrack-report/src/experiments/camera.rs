//! Beyond the paper: limited footprints, missed detections and clutter
//! (spec §10, issue 26).
//!
//! * On the `camera` preset (a UAV with a forward-looking 90° camera of
//!   400 m ground range, `Pd < 1`, clutter, two cars whose roads cross,
//!   global-nearest-neighbour association) the closed loop is flown twice
//!   with the same planner (the beam search over the preset's action
//!   set): *aware* — it plans with the footprint and the
//!   detection probability — and *blind* — it plans as if its sensor saw
//!   every target with `Pd = 1` ([`PlannerView::BlindSensing`]). The truth is the same in
//!   both: a target outside the footprint is not seen, a covered one is
//!   detected with probability `Pd`, the scans hold false alarms. Run `r`
//!   of both studies sees the same truth and noise draws, so their runs
//!   compare in pairs.
//! * On the `paper` preset, the closed loop of the exact discrete planner
//!   as the detection probability falls from 1 to 0.5 (the planner knows
//!   `Pd`; the same seeds at every level).
//!
//! Outputs: the trajectories of run 0 of both loops on `camera` with the
//! footprint wedges drawn at a few steps
//! (`camera_trajectories_{aware,blind}`), their per-step CSV, the per-run
//! CSV (mean error, OSPA, swaps, missed share, false updates), the summary
//! table, the CDFs of the runs' mean error and mean OSPA, and the `Pd`
//! sweep (`camera_pd_sweep.csv`, `camera_pd_sweep.png`).

use super::{Extent, Outputs, PlannerConfig, Progress, ReproduceConfig, config, paper_problem};
use crate::ReportError;
use crate::experiments::environment::environment_chart;
use crate::plot::{Chart, Legend, Series, Style, ecdf_steps};
use crate::sim::{Stats, cdf_chart, monte_carlo_table, run_table};
use crate::table::{Table, num};
use std::time::Instant;
use uavtrack::sim::{
    MonteCarloResult, MonteCarloSettings, PlannerView, RunResult, RunSummary, SimSettings,
    monte_carlo, monte_carlo_runs, simulate,
};
use uavtrack::{Planner, Problem, Scenario};

/// The preset of the footprint study.
pub const PRESET: &str = "camera";

/// One Monte Carlo study on `camera`.
#[derive(Debug, Clone)]
pub struct CameraStudy {
    /// Legend label.
    pub label: String,
    /// `aware` or `blind` (file names).
    pub view: &'static str,
    /// What the planner knew of the sensing limits.
    pub planner_view: PlannerView,
    /// Per-run summaries (run order) and the study's wall time.
    pub result: MonteCarloResult,
}

impl CameraStudy {
    /// Statistics of the runs' mean errors.
    pub fn stats(&self) -> Stats {
        Stats::of(&self.result.mean_errors())
    }

    /// The runs' mean OSPA distances (run order).
    pub fn ospas(&self) -> Vec<f64> {
        self.result.runs.iter().map(|r| r.mean_ospa).collect()
    }
}

/// One level of the `Pd` sweep on `paper`.
#[derive(Debug, Clone)]
pub struct PdLevel {
    /// Detection probability of the sensor (truth and planner).
    pub pd: f64,
    /// The Monte Carlo study.
    pub result: MonteCarloResult,
}

/// Everything the section needs.
#[derive(Debug, Clone)]
pub struct CameraResult {
    /// The `camera` problem.
    pub problem: Problem,
    /// Steps per run.
    pub steps: usize,
    /// Runs per study (and per `Pd` level).
    pub runs: usize,
    /// The planner of both studies.
    pub config: PlannerConfig,
    /// Its name in the report (`beam K = 16`).
    pub planner_label: String,
    /// Run 0 of each study (label, run).
    pub trajectories: Vec<(String, RunResult)>,
    /// The aware and the blind study, in that order.
    pub studies: Vec<CameraStudy>,
    /// Horizon of the `Pd` sweep's loop on `paper`.
    pub pd_horizon: usize,
    /// The planner of the `Pd` sweep.
    pub pd_config: PlannerConfig,
    /// The `Pd` sweep, in the order of [`ReproduceConfig::pd_levels`].
    pub pd_levels: Vec<PdLevel>,
}

impl CameraResult {
    /// The study with view `view` (`aware`, `blind`).
    pub fn study(&self, view: &str) -> Option<&CameraStudy> {
        self.studies.iter().find(|s| s.view == view)
    }
}

/// The `camera` problem.
pub fn camera_problem() -> Result<Problem, ReportError> {
    Ok(Scenario::preset(PRESET)?.problem)
}

/// Runs `0..runs` of a study of `planner` (run 0 in full, for its
/// trajectory; the others in parallel through
/// [`monte_carlo_runs`], which gives run `r` the same numbers whatever
/// runs are run with it).
fn study(
    problem: &Problem,
    planner: &dyn Planner,
    sim: &SimSettings,
    runs: usize,
    seed: u64,
    progress: &dyn Progress,
) -> Result<(MonteCarloResult, RunResult), ReportError> {
    let t0 = Instant::now();
    let settings = MonteCarloSettings {
        runs,
        sim: *sim,
        seed,
        threads: 0,
    };
    let first = simulate(problem, planner.fresh().as_mut(), sim, seed, 0)?;
    progress.inc(1);
    let rest: Vec<usize> = (1..runs).collect();
    let mut summaries = vec![RunSummary::from(&first)];
    summaries.extend(monte_carlo_runs(
        problem,
        planner,
        &settings,
        &rest,
        &|_| progress.inc(1),
    )?);
    let result = MonteCarloResult {
        planner: planner.name(),
        runs: summaries,
        wall_time: t0.elapsed(),
    };
    Ok((result, first))
}

/// Runs the experiment and writes its files.
pub fn run(
    cfg: &ReproduceConfig,
    out: &mut Outputs,
    progress: &dyn Progress,
) -> Result<CameraResult, ReportError> {
    let problem = camera_problem()?;
    // The beam search over the preset's action set: it scores every child
    // with the exact J at its own heading (spec §10), so it sees the
    // footprint as it is, and is cheap enough per step for the loop.
    let pc = PlannerConfig {
        k: cfg.camera_beam_k,
        ..config("beam", cfg.seed)
    };
    let planner_label = format!("beam K = {}", cfg.camera_beam_k);
    let planner = pc.build()?;
    let mut studies = Vec::new();
    let mut trajectories = Vec::new();
    for (view, planner_view) in [
        ("aware", PlannerView::Aware),
        ("blind", PlannerView::BlindSensing),
    ] {
        let sim = SimSettings {
            steps: cfg.camera_steps,
            planner_view,
            ..SimSettings::default()
        };
        let label = format!("{planner_label}, {view}");
        progress.stage(
            &format!("Sensing (camera): {label}"),
            cfg.camera_runs as u64,
        );
        let (result, first) = study(
            &problem,
            planner.as_ref(),
            &sim,
            cfg.camera_runs,
            cfg.seed,
            progress,
        )?;
        trajectories.push((label.clone(), first));
        studies.push(CameraStudy {
            label,
            view,
            planner_view,
            result,
        });
    }
    // The Pd sweep on `paper`: the exact discrete planner of Fig. 5.
    let pd_config = PlannerConfig {
        node_budget: cfg.node_budget,
        ..config("tree", cfg.seed)
    };
    let tree = pd_config.build()?;
    let base = paper_problem(cfg.closed_horizon)?;
    let mut pd_levels = Vec::new();
    for &pd in &cfg.pd_levels {
        let mut p = base.clone();
        for u in &mut p.uavs {
            u.sensor.detection_probability = pd;
        }
        p.validate()?;
        progress.stage(
            &format!("Sensing (paper): Pd = {pd}"),
            cfg.camera_runs as u64,
        );
        let settings = MonteCarloSettings {
            runs: cfg.camera_runs,
            sim: SimSettings {
                steps: cfg.camera_steps,
                ..SimSettings::default()
            },
            seed: cfg.seed,
            threads: 0,
        };
        let result = monte_carlo(&p, tree.as_ref(), &settings, &|_| progress.inc(1))?;
        pd_levels.push(PdLevel { pd, result });
    }
    let res = CameraResult {
        problem,
        steps: cfg.camera_steps,
        runs: cfg.camera_runs,
        config: pc,
        planner_label,
        trajectories,
        studies,
        pd_horizon: cfg.closed_horizon,
        pd_config,
        pd_levels,
    };
    write(&res, out)?;
    Ok(res)
}

/// The first step `k ≥ 1` at which the nominal tracks of targets 0 and 1
/// (constant velocity from their prior means) have crossed: the sign of
/// their offset along the line between their starts has changed (`None`
/// with fewer than two targets, or no crossing within `steps`).
pub fn crossing_step(problem: &Problem, steps: usize) -> Option<usize> {
    let [a, b] = [problem.targets.first()?, problem.targets.get(1)?].map(|t| t.mean);
    let axis = nalgebra::Vector2::new(a[0] - b[0], a[1] - b[1]);
    let offset = |k: usize| {
        let t = k as f64 * problem.dt;
        let d = nalgebra::Vector2::new(
            a[0] - b[0] + t * (a[2] - b[2]),
            a[1] - b[1] + t * (a[3] - b[3]),
        );
        d.dot(&axis)
    };
    (1..=steps).find(|&k| offset(k - 1) > 0.0 && offset(k) <= 0.0)
}

/// Steps shown in the trajectory charts (the crossing at step 38 and
/// what follows it).
pub const TRAJECTORY_WINDOW: usize = 60;

/// Steps between the footprint wedges drawn.
pub const WEDGE_EVERY: usize = 15;

/// Points of UAV `j`'s footprint at `rec` (the UAV's position, then the
/// arc at `max_range` from one edge of the sector to the other), closed by
/// the chart; empty for an unlimited footprint, a disc for a 360° one.
pub fn wedge(problem: &Problem, j: usize, u: &uavtrack::model::UavState) -> Vec<(f64, f64)> {
    let f = &problem.uavs[j].sensor.footprint;
    if f.max_range == f64::INFINITY {
        return Vec::new();
    }
    let axis = u.heading + f.fov_center;
    let n = 36;
    let arc = (0..=n).map(|i| {
        let a = axis - 0.5 * f.fov + f.fov * i as f64 / n as f64;
        (u.x + f.max_range * a.cos(), u.y + f.max_range * a.sin())
    });
    if f.has_sector() {
        std::iter::once((u.x, u.y)).chain(arc).collect()
    } else {
        arc.take(n).collect()
    }
}

/// Steps `0, WEDGE_EVERY, …` up to `window` at which wedges are drawn.
fn wedge_steps(window: usize) -> Vec<usize> {
    (0..=window).step_by(WEDGE_EVERY).collect()
}

/// Bounding box of the UAV paths, true target tracks and wedges of steps
/// `0..=window` of the runs.
fn extent(
    problem: &Problem,
    runs: &[(String, RunResult)],
    window: usize,
) -> ((f64, f64), (f64, f64)) {
    let mut e = Extent::new();
    e.add_runs(runs, window);
    let marks = wedge_steps(window);
    for (_, r) in runs {
        for rec in r.records.iter().take(window + 1) {
            if marks.contains(&rec.step) {
                for (j, u) in rec.uavs.iter().enumerate() {
                    wedge(problem, j, u)
                        .into_iter()
                        .for_each(|(x, y)| e.add(x, y));
                }
            }
        }
    }
    e.ranges(0.0)
}

/// Trajectory chart of steps `0..=window` of one run on `camera`: the
/// true car tracks, the UAV path with its time marks, and the footprint
/// wedges at steps `0, WEDGE_EVERY, …`.
pub fn camera_chart(
    title: &str,
    problem: &Problem,
    run: &RunResult,
    ranges: ((f64, f64), (f64, f64)),
    window: usize,
) -> Chart {
    let mut chart = environment_chart(title, &problem.environment, run, ranges, window);
    let marks = wedge_steps(window);
    let mut wedges = Vec::new();
    for rec in run.records.iter().take(window + 1) {
        if !marks.contains(&rec.step) {
            continue;
        }
        for (j, u) in rec.uavs.iter().enumerate() {
            let pts = wedge(problem, j, u);
            if pts.is_empty() {
                continue;
            }
            let name = if wedges.is_empty() {
                let steps: Vec<String> = marks.iter().map(|k| k.to_string()).collect();
                format!("footprint at steps {}", steps.join(", "))
            } else {
                String::new()
            };
            wedges.push(Series::new(name, pts, Style::Filled).color(j));
        }
    }
    // Under the paths.
    chart.series.splice(0..0, wedges);
    chart.legend = Legend::Right;
    chart
}

/// Per-study summary table (also `camera_summary.csv`).
pub fn summary_table(res: &CameraResult) -> Table {
    let mut t = Table::new(&[
        "planner",
        "runs",
        "mean_error_m",
        "median_error_m",
        "p90_error_m",
        "mean_ospa_m",
        "mean_swaps",
        "missed_share",
        "mean_false_updates",
        "mean_plan_time_s",
        "wall_time_s",
    ]);
    for s in &res.studies {
        let st = s.stats();
        let r = &s.result;
        t.push(vec![
            s.label.clone(),
            st.n.to_string(),
            num(st.mean),
            num(st.median),
            num(st.p90),
            num(r.mean_ospa()),
            num(r.mean_swaps()),
            r.mean_missed_share().map(num).unwrap_or_default(),
            num(r.mean_false_updates()),
            num(s.result.mean_plan_time().as_secs_f64()),
            num(s.result.wall_time.as_secs_f64()),
        ]);
    }
    t
}

/// Mean and standard error of the paired differences `a[i] − b[i]`
/// (`report::mean_se` of the differences).
pub fn paired(a: &[f64], b: &[f64]) -> (f64, f64) {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let (m, se, _) = super::report::mean_se(&d);
    (m, se)
}

impl CameraResult {
    /// The level of the sweep the others are compared with: `Pd = 1` if
    /// swept, else the first.
    pub fn pd_reference(&self) -> Option<&PdLevel> {
        self.pd_levels
            .iter()
            .find(|l| l.pd == 1.0)
            .or(self.pd_levels.first())
    }
}

/// The `Pd` sweep table (also `camera_pd_sweep.csv`): per level the runs'
/// mean error and its paired difference to the reference level.
pub fn pd_table(res: &CameraResult) -> Table {
    let mut t = Table::new(&[
        "detection_probability",
        "runs",
        "mean_error_m",
        "median_error_m",
        "diff_to_reference_m",
        "diff_se_m",
        "missed_share",
        "mean_plan_time_s",
    ]);
    let reference = res.pd_reference().map(|l| l.result.mean_errors());
    for l in &res.pd_levels {
        let e = l.result.mean_errors();
        let st = Stats::of(&e);
        let (d, se) = reference
            .as_ref()
            .map_or((f64::NAN, f64::NAN), |r| paired(&e, r));
        t.push(vec![
            num(l.pd),
            st.n.to_string(),
            num(st.mean),
            num(st.median),
            num(d),
            num(se),
            l.result.mean_missed_share().map(num).unwrap_or_default(),
            num(l.result.mean_plan_time().as_secs_f64()),
        ]);
    }
    t
}

fn pd_chart(res: &CameraResult) -> Chart {
    let mut chart = Chart {
        legend: Legend::Right,
        size: (1000, 600),
        ..Chart::new(
            format!(
                "paper, H = {}: mean target-location error against Pd, {} runs × {} steps per level",
                res.pd_horizon, res.runs, res.steps
            ),
            "detection probability Pd",
            "mean target-location error (m)",
        )
    };
    let mean: Vec<(f64, f64)> = res
        .pd_levels
        .iter()
        .map(|l| (l.pd, Stats::of(&l.result.mean_errors()).mean))
        .collect();
    let median: Vec<(f64, f64)> = res
        .pd_levels
        .iter()
        .map(|l| (l.pd, Stats::of(&l.result.mean_errors()).median))
        .collect();
    chart.series.push(
        Series::new(
            "mean over runs (tree, exact discrete)",
            mean,
            Style::LinePoints,
        )
        .color(0),
    );
    chart
        .series
        .push(Series::new("median over runs", median, Style::LinePoints).color(1));
    chart
}

/// CDF of the runs' mean OSPA distance, one curve per study.
fn ospa_cdf_chart(res: &CameraResult) -> Chart {
    let mut chart = Chart {
        legend: Legend::Right,
        y_range: Some((0.0, 1.02)),
        size: (1100, 600),
        ..Chart::new(
            format!(
                "camera: CDF of the mean OSPA distance (p = 2, c = {} m), {} runs × {} steps",
                uavtrack::sim::metrics::OSPA_CUTOFF,
                res.runs,
                res.steps
            ),
            "mean OSPA distance of a run (m)",
            "empirical CDF (fraction of runs)",
        )
    };
    for (i, s) in res.studies.iter().enumerate() {
        chart.series.push(
            Series::new(s.label.clone(), ecdf_steps(&s.ospas()), Style::Line)
                .styled(i)
                .width(2),
        );
    }
    chart
}

fn write(res: &CameraResult, out: &mut Outputs) -> Result<(), ReportError> {
    let dt = res.problem.dt;
    // Per-step table of run 0 of both studies, a `planner` column first.
    let mut steps: Option<Table> = None;
    for (label, run) in &res.trajectories {
        let t = run_table(run, dt);
        let all = steps.get_or_insert_with(|| {
            let mut h = vec!["planner".to_string()];
            h.extend(t.header.iter().cloned());
            Table {
                header: h,
                rows: Vec::new(),
            }
        });
        for row in t.rows {
            let mut r = vec![label.clone()];
            r.extend(row);
            all.push(r);
        }
    }
    if let Some(t) = steps {
        out.csv("camera_trajectories", &t)?;
    }
    let window = TRAJECTORY_WINDOW.min(res.steps);
    let ranges = extent(&res.problem, &res.trajectories, window);
    for ((label, run), s) in res.trajectories.iter().zip(&res.studies) {
        let chart = camera_chart(
            &format!(
                "camera, run 0: {label} (steps 0–{window} of {}, H = {})",
                res.steps, res.problem.horizon
            ),
            &res.problem,
            run,
            ranges,
            window,
        );
        out.chart(&format!("camera_trajectories_{}", s.view), &chart)?;
    }
    let studies: Vec<(&str, &MonteCarloResult)> = res
        .studies
        .iter()
        .map(|s| (s.label.as_str(), &s.result))
        .collect();
    out.csv("camera_monte_carlo_runs", &monte_carlo_table(&studies))?;
    out.csv("camera_summary", &summary_table(res))?;
    let chart = cdf_chart(
        &format!(
            "camera: CDF of the mean target-location error, {} runs × {} steps",
            res.runs, res.steps
        ),
        &studies,
    );
    out.chart("camera_cdf", &chart)?;
    out.chart("camera_ospa_cdf", &ospa_cdf_chart(res))?;
    out.csv("camera_pd_sweep", &pd_table(res))?;
    out.chart("camera_pd_sweep", &pd_chart(res))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wedge_is_the_sector_of_the_footprint() {
        let p = camera_problem().unwrap();
        let f = p.uavs[0].sensor.footprint;
        let u = uavtrack::model::UavState {
            x: 10.0,
            y: -5.0,
            speed: 6.0,
            heading: 0.3,
        };
        let w = wedge(&p, 0, &u);
        assert_eq!(w[0], (10.0, -5.0));
        for &(x, y) in &w[1..] {
            let d = nalgebra::Vector2::new(x - u.x, y - u.y);
            assert!((d.norm() - f.max_range).abs() < 1e-9);
            // On the arc: inside the sector up to rounding at its edges.
            let b = f.relative_bearing(d, u.heading);
            assert!(b.abs() <= 0.5 * f.fov + 1e-9);
        }
        // The arc runs from one edge to the other.
        let first = nalgebra::Vector2::new(w[1].0 - u.x, w[1].1 - u.y);
        let last = nalgebra::Vector2::new(w[w.len() - 1].0 - u.x, w[w.len() - 1].1 - u.y);
        assert!((f.relative_bearing(first, u.heading) + 0.5 * f.fov).abs() < 1e-9);
        assert!((f.relative_bearing(last, u.heading) - 0.5 * f.fov).abs() < 1e-9);
        // No wedge for an unlimited footprint.
        assert!(wedge(&p.without_sensing_limits(), 0, &u).is_empty());
    }

    #[test]
    fn the_cars_of_camera_cross_between_steps_37_and_38() {
        let p = camera_problem().unwrap();
        assert_eq!(crossing_step(&p, 100), Some(38));
        assert_eq!(crossing_step(&p, 37), None);
        assert_eq!(crossing_step(&paper_problem(6).unwrap(), 100), None);
    }

    /// Issue 26, done-when: on `camera`, the footprint-aware planner's mean
    /// error is below the footprint-blind one's over 20 paired runs (the
    /// section's planner and sizes; about 4 s of CPU in release).
    #[test]
    fn issue_26_the_aware_beam_beats_the_blind_one_on_camera() {
        let p = camera_problem().unwrap();
        let cfg = ReproduceConfig::full();
        let planner = PlannerConfig {
            k: cfg.camera_beam_k,
            ..config("beam", cfg.seed)
        }
        .build()
        .unwrap();
        let errors = |planner_view| {
            let settings = MonteCarloSettings {
                runs: cfg.camera_runs,
                sim: SimSettings {
                    steps: cfg.camera_steps,
                    planner_view,
                    ..SimSettings::default()
                },
                seed: cfg.seed,
                threads: 0,
            };
            monte_carlo(&p, planner.as_ref(), &settings, &|_| {})
                .unwrap()
                .mean_errors()
        };
        let aware = errors(PlannerView::Aware);
        let blind = errors(PlannerView::BlindSensing);
        assert_eq!((aware.len(), blind.len()), (20, 20));
        let (d, se) = paired(&aware, &blind);
        assert!(d < 0.0, "aware − blind = {d} ± {se} m");
    }

    #[test]
    fn paired_differences() {
        let (m, se) = paired(&[3.0, 5.0, 4.0], &[1.0, 2.0, 3.0]);
        assert!((m - 2.0).abs() < 1e-12);
        assert!((se - (1.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert!(paired(&[], &[]).0.is_nan());
    }
}
