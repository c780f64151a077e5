//! Beyond the paper: obstacles, occlusion and wind (spec §9, issue 12).
//!
//! On the `urban` preset (two UAVs, two targets, wind, occluding buildings,
//! a tree line, a no-fly park and a minimum separation) the closed loop is
//! flown twice with the same multi-start planner: *aware* — it plans in the
//! scenario's environment — and *blind* — it plans as if there were no
//! wind, obstacle or separation ([`PlannerView::Blind`]). The truth is the
//! same in both: the UAVs drift in the wind, a UAV whose line of sight to
//! the true target position crosses an occluder gets no measurement, and
//! every step records the clearance of the segments flown to the no-fly
//! discs and the separation margin at the closest approach during the step
//! (spec §9 v3: the whole path). Run `r` of both studies sees the same truth and noise draws.
//!
//! Outputs: the trajectories of run 0 of both loops with the obstacles
//! drawn (`environment_trajectories_{aware,blind}`), the per-run CSV, the
//! summary table and the CDF of the runs' mean target-location error.

use super::{Extent, Outputs, PlannerConfig, Progress, ReproduceConfig, config};
use crate::ReportError;
use crate::plot::{Chart, Legend, Series, Style};
use crate::sim::{Stats, cdf_chart, monte_carlo_table};
use crate::table::{Table, num};
use nalgebra::Vector2;
use rayon::prelude::*;
use std::sync::Mutex;
use std::time::Instant;
use uavtrack::model::environment::{Environment, Obstacle};
use uavtrack::sim::{
    MonteCarloResult, PlannerView, RunResult, RunSummary, SimSettings, StepRecord, simulate,
};
use uavtrack::{InputError, Planner, Problem, Scenario};

/// The preset the experiment runs on.
pub const PRESET: &str = "urban";

/// What one run did against the environment, beyond its [`RunSummary`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EnvCounts {
    /// Steps `1..=N` at which a UAV was inside a no-fly disc.
    pub incursion_steps: usize,
    /// Steps `1..=N` at which two UAVs were closer than `min_separation`.
    pub breach_steps: usize,
    /// (step, UAV, target) triples of steps `1..=N` whose line of sight to
    /// the true target position was blocked.
    pub hidden: usize,
    /// All (step, UAV, target) triples of steps `1..=N`.
    pub pairs: usize,
}

impl EnvCounts {
    /// The counts of a finished run in `env`. A measurement of step `k`
    /// is taken from the UAV positions and true target positions of record
    /// `k`, so visibility is re-evaluated from them exactly as the loop
    /// decided it.
    pub fn of(run: &RunResult, env: &Environment) -> Self {
        let mut c = Self::default();
        for rec in run.records.iter().skip(1) {
            c.incursion_steps += usize::from(rec.clearance.is_some_and(|v| v < 0.0));
            c.breach_steps += usize::from(rec.separation_margin.is_some_and(|v| v < 0.0));
            for u in &rec.uavs {
                let a = Vector2::new(u.x, u.y);
                for t in &rec.targets {
                    c.pairs += 1;
                    c.hidden += usize::from(!env.sees(a, Vector2::new(t.truth[0], t.truth[1])));
                }
            }
        }
        c
    }
}

/// One Monte Carlo study: a planner and what it saw of the environment.
#[derive(Debug, Clone)]
pub struct EnvStudy {
    /// Legend label.
    pub label: String,
    /// What the planner knew of the environment.
    pub view: PlannerView,
    /// Planner configuration.
    pub config: PlannerConfig,
    /// Per-run summaries (run order) and the study's wall time.
    pub result: MonteCarloResult,
    /// Per-run environment counts (run order).
    pub counts: Vec<EnvCounts>,
}

impl EnvStudy {
    /// Statistics of the runs' mean errors.
    pub fn stats(&self) -> Stats {
        Stats::of(&self.result.mean_errors())
    }

    /// Runs with at least one step inside a no-fly disc.
    pub fn incursion_runs(&self) -> usize {
        self.counts.iter().filter(|c| c.incursion_steps > 0).count()
    }

    /// Steps inside a no-fly disc, over all runs.
    pub fn incursion_steps(&self) -> usize {
        self.counts.iter().map(|c| c.incursion_steps).sum()
    }

    /// Runs with at least one separation breach.
    pub fn breach_runs(&self) -> usize {
        self.counts.iter().filter(|c| c.breach_steps > 0).count()
    }

    /// Steps with a separation breach, over all runs.
    pub fn breach_steps(&self) -> usize {
        self.counts.iter().map(|c| c.breach_steps).sum()
    }

    /// Smallest clearance to a no-fly disc over all runs (m).
    pub fn min_clearance(&self) -> Option<f64> {
        self.result
            .runs
            .iter()
            .filter_map(|r| r.min_clearance)
            .reduce(f64::min)
    }

    /// Smallest separation margin over all runs (m).
    pub fn min_separation_margin(&self) -> Option<f64> {
        self.result
            .runs
            .iter()
            .filter_map(|r| r.min_separation_margin)
            .reduce(f64::min)
    }

    /// Share of UAV–target lines of sight blocked at the measurements.
    pub fn hidden_share(&self) -> f64 {
        let (h, n) = self
            .counts
            .iter()
            .fold((0, 0), |(h, n), c| (h + c.hidden, n + c.pairs));
        h as f64 / n.max(1) as f64
    }
}

/// Everything the section needs.
#[derive(Debug, Clone)]
pub struct EnvironmentResult {
    /// The scenario's environment.
    pub environment: Environment,
    /// Horizon of the loop.
    pub horizon: usize,
    /// Steps per run.
    pub steps: usize,
    /// Runs per study.
    pub runs: usize,
    /// Starts of the multi-start planner.
    pub starts: usize,
    /// Run 0 of each study (label, run).
    pub trajectories: Vec<(String, RunResult)>,
    /// The aware and the blind study, in that order.
    pub studies: Vec<EnvStudy>,
}

impl EnvironmentResult {
    /// The study with planner view `view`.
    pub fn study(&self, view: PlannerView) -> Option<&EnvStudy> {
        self.studies.iter().find(|s| s.view == view)
    }
}

/// The `urban` problem.
pub fn urban_problem() -> Result<Problem, ReportError> {
    Ok(Scenario::preset(PRESET)?.problem)
}

/// Runs runs `0..runs` of a study of `planner` with `sim`, in parallel
/// (each worker owns a planner made by [`Planner::fresh`]; run `r` depends
/// only on its seed, so the results do not depend on the threads), and
/// keeps run 0's records.
fn study(
    problem: &Problem,
    planner: &dyn Planner,
    sim: &SimSettings,
    runs: usize,
    seed: u64,
    progress: &dyn Progress,
) -> Result<(MonteCarloResult, Vec<EnvCounts>, RunResult), ReportError> {
    let t0 = Instant::now();
    let prototype = Mutex::new(planner.fresh());
    let results: Vec<(RunSummary, EnvCounts, Option<RunResult>)> = (0..runs)
        .into_par_iter()
        .map_init(
            || match prototype.lock() {
                Ok(p) => p.fresh(),
                Err(poisoned) => poisoned.into_inner().fresh(),
            },
            |worker, r| -> Result<_, ReportError> {
                let res = simulate(problem, worker.as_mut(), sim, seed, r)?;
                progress.inc(1);
                let counts = EnvCounts::of(&res, &problem.environment);
                Ok((RunSummary::from(&res), counts, (r == 0).then_some(res)))
            },
        )
        .collect::<Result<_, _>>()?;
    let mut first = None;
    let mut summaries = Vec::with_capacity(runs);
    let mut counts = Vec::with_capacity(runs);
    for (s, c, r) in results {
        summaries.push(s);
        counts.push(c);
        if r.is_some() {
            first = r;
        }
    }
    let first =
        first.ok_or_else(|| ReportError::from(InputError::new("runs", "must be >= 1, got 0")))?;
    let result = MonteCarloResult {
        planner: planner.name(),
        runs: summaries,
        wall_time: t0.elapsed(),
    };
    Ok((result, counts, first))
}

/// Runs the experiment and writes its files.
pub fn run(
    cfg: &ReproduceConfig,
    out: &mut Outputs,
    progress: &dyn Progress,
) -> Result<EnvironmentResult, ReportError> {
    let problem = urban_problem()?;
    let pc = PlannerConfig {
        algorithm: cfg.algorithm.clone(),
        starts: cfg.starts,
        ..config("multistart", cfg.seed)
    };
    let planner = pc.build()?;
    let mut studies = Vec::new();
    let mut trajectories = Vec::new();
    for view in [PlannerView::Aware, PlannerView::Blind] {
        let label = format!("multi-start n = {}, {}", cfg.starts, view.name());
        progress.stage(
            &format!("Environment (urban): {label}"),
            cfg.environment_runs as u64,
        );
        let sim = SimSettings {
            steps: cfg.environment_steps,
            warm_start: true,
            planner_view: view,
        };
        let (result, counts, first) = study(
            &problem,
            planner.as_ref(),
            &sim,
            cfg.environment_runs,
            cfg.seed,
            progress,
        )?;
        trajectories.push((label.clone(), first));
        studies.push(EnvStudy {
            label,
            view,
            config: pc.clone(),
            result,
            counts,
        });
    }
    let res = EnvironmentResult {
        environment: problem.environment.clone(),
        horizon: problem.horizon,
        steps: cfg.environment_steps,
        runs: cfg.environment_runs,
        starts: cfg.starts,
        trajectories,
        studies,
    };
    write(&res, problem.dt, out)?;
    Ok(res)
}

/// Points of a circle (closed by the chart).
fn circle(c: Vector2<f64>, r: f64) -> Vec<(f64, f64)> {
    (0..72)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / 72.0;
            (c.x + r * a.cos(), c.y + r * a.sin())
        })
        .collect()
}

/// Hatching of a disc: chords at 45° every `gap` m, as segment pairs.
fn hatching(c: Vector2<f64>, r: f64, gap: f64) -> Vec<(f64, f64)> {
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let (t, n) = (Vector2::new(s, s), Vector2::new(s, -s));
    let mut pts = Vec::new();
    let mut d = -r + 0.5 * gap;
    while d < r {
        let h = (r * r - d * d).sqrt();
        let (a, b) = (c + n * d - t * h, c + n * d + t * h);
        pts.extend([(a.x, a.y), (b.x, b.y)]);
        d += gap;
    }
    pts
}

/// Colour indices of the palette ([`crate::plot::palette`]).
const BUILDING: usize = 9;
const TREES: usize = 8;
const TARGET: usize = 6;
const WIND: usize = 11;

/// The obstacles as chart series: no-fly occluders (buildings) filled,
/// no-fly discs that do not occlude hatched, occluders that may be flown
/// over outlined; one legend entry per kind.
fn obstacle_series(env: &Environment) -> Vec<Series> {
    let mut v = Vec::new();
    let mut named = [false; 3];
    let mut name = |kind: usize, text: &str| {
        if named[kind] {
            String::new()
        } else {
            named[kind] = true;
            text.to_string()
        }
    };
    for o in &env.obstacles {
        let Obstacle {
            center,
            radius,
            no_fly,
            occludes,
        } = *o;
        let ring = circle(center, radius);
        match (no_fly, occludes) {
            (true, true) => v.push(
                Series::new(name(0, "no-fly, blocks the view"), ring, Style::Filled)
                    .color(BUILDING),
            ),
            (true, false) => {
                v.push(
                    Series::new("", hatching(center, radius, radius / 4.0), Style::Segments)
                        .color(BUILDING),
                );
                let mut closed = ring.clone();
                closed.push(ring[0]);
                v.push(
                    Series::new(
                        name(1, "no-fly (hatched), view clear"),
                        closed,
                        Style::Dashed,
                    )
                    .color(BUILDING),
                );
            }
            (false, _) => {
                let mut closed = ring.clone();
                closed.push(ring[0]);
                v.push(
                    Series::new(
                        name(2, "blocks the view, may be overflown"),
                        closed,
                        Style::Line,
                    )
                    .color(TREES),
                );
            }
        }
    }
    v
}

/// The wind as an arrow of `secs` seconds of drift from `at`.
fn wind_arrow(w: Vector2<f64>, at: Vector2<f64>, secs: f64) -> Vec<(f64, f64)> {
    let tip = at + w * secs;
    let len = (w * secs).norm();
    if len == 0.0 {
        return Vec::new();
    }
    let back = -(w / w.norm()) * (0.25 * len);
    let rot = |v: Vector2<f64>, a: f64| {
        Vector2::new(v.x * a.cos() - v.y * a.sin(), v.x * a.sin() + v.y * a.cos())
    };
    let (h1, h2) = (tip + rot(back, 0.45), tip + rot(back, -0.45));
    vec![
        (at.x, at.y),
        (tip.x, tip.y),
        (tip.x, tip.y),
        (h1.x, h1.y),
        (tip.x, tip.y),
        (h2.x, h2.y),
    ]
}

/// Bounding box of every UAV and true target position of the runs and of
/// the obstacles.
fn extent(
    runs: &[(String, RunResult)],
    env: &Environment,
    window: usize,
) -> ((f64, f64), (f64, f64)) {
    let mut e = Extent::new();
    e.add_runs(runs, window);
    for o in &env.obstacles {
        e.add(o.center.x - o.radius, o.center.y - o.radius);
        e.add(o.center.x + o.radius, o.center.y + o.radius);
    }
    // Room above the data for the wind arrow (the legend is beside the plot).
    e.ranges(0.2)
}

/// Steps shown in the trajectory charts (a readable window: over 100
/// steps the orbits overlap into a tangle).
pub const TRAJECTORY_WINDOW: usize = 25;

/// Steps between the time marks of the trajectory charts.
const MARK_EVERY: usize = 5;

/// Trajectory chart of steps `0..=window` of one run in its environment:
/// obstacles, the true target tracks, the UAV paths (start, time marks
/// every few steps, end) and the wind.
pub fn environment_chart(
    title: &str,
    env: &Environment,
    run: &RunResult,
    ranges: ((f64, f64), (f64, f64)),
    window: usize,
) -> Chart {
    let recs = &run.records[..run.records.len().min(window + 1)];
    let ((x0, x1), (y0, y1)) = ranges;
    let mut chart = Chart {
        equal_aspect: true,
        legend: Legend::Right,
        size: (1300, 800),
        x_range: Some((x0, x1)),
        y_range: Some((y0, y1)),
        ..Chart::new(title, "east x (m)", "north y (m)")
    };
    chart.series.extend(obstacle_series(env));
    let first = &recs[0];
    for i in 0..first.targets.len() {
        let pts = recs
            .iter()
            .map(|r| (r.targets[i].truth[0], r.targets[i].truth[1]))
            .collect();
        chart.series.push(
            Series::new(format!("target {i} (truth)"), pts, Style::Dashed).color(TARGET + i * 4),
        );
    }
    for j in 0..first.uavs.len() {
        let pts: Vec<(f64, f64)> = recs.iter().map(|r| (r.uavs[j].x, r.uavs[j].y)).collect();
        chart
            .series
            .push(Series::new(format!("UAV {j}"), pts.clone(), Style::Line).color(j));
        chart
            .series
            .push(Series::new("", pts[..1].to_vec(), Style::Points).color(j));
        let marks: Vec<usize> = (MARK_EVERY..pts.len()).step_by(MARK_EVERY).collect();
        chart.series.push(
            Series::new(
                if j == 0 {
                    format!("UAVs every {MARK_EVERY} steps (end: square)")
                } else {
                    String::new()
                },
                marks.iter().map(|&i| pts[i]).collect(),
                Style::Points,
            )
            .color(j)
            .marker(crate::plot::Marker::Diamond),
        );
        chart.series.push(
            Series::text(
                marks.iter().map(|&i| pts[i]).collect(),
                marks.iter().map(|&i| format!("{}", recs[i].step)).collect(),
            )
            .color(j),
        );
        if let Some(&end) = pts.last() {
            chart.series.push(
                Series::new("", vec![end], Style::Points)
                    .color(j)
                    .marker(crate::plot::Marker::Square)
                    .marker_size(5),
            );
        }
    }
    let w = env.wind;
    if w.norm() > 0.0 {
        // Upper left, above the data; the arrow's length is the drift
        // over `secs` seconds.
        let secs = (0.12 * (x1 - x0) / w.norm()).round().max(1.0);
        let len = w.norm() * secs;
        let at = Vector2::new(
            x0 + 0.03 * (x1 - x0) + (-w.x).max(0.0) * secs,
            y1 - 0.04 * (y1 - y0) - w.y.max(0.0) * secs,
        );
        let arrow = wind_arrow(w, at, secs);
        let name = format!(
            "wind {:.1} m/s (arrow: {secs:.0} s of drift, {len:.0} m)",
            w.norm()
        );
        // Shaft, then a solid triangular head (tip and the two barbs).
        chart
            .series
            .push(Series::new(name, arrow[..2].to_vec(), Style::Line).color(WIND));
        if arrow.len() == 6 {
            chart.series.push(
                Series::new("", vec![arrow[1], arrow[3], arrow[5]], Style::Solid).color(WIND),
            );
        }
    }
    chart
}

/// The per-step table of the trajectories.
fn trajectory_table(res: &EnvironmentResult, dt: f64) -> Table {
    let Some((_, r0)) = res.trajectories.first() else {
        return Table::new(&["planner"]);
    };
    let (nu, nt) = (r0.records[0].uavs.len(), r0.records[0].targets.len());
    let mut header = vec!["planner".to_string(), "step".into(), "time_s".into()];
    for j in 0..nu {
        header.extend([format!("uav{j}_x_m"), format!("uav{j}_y_m")]);
    }
    for i in 0..nt {
        header.extend([
            format!("target{i}_x_m"),
            format!("target{i}_y_m"),
            format!("target{i}_error_m"),
        ]);
    }
    header.extend(
        [
            "mean_error_m",
            "clearance_m",
            "separation_margin_m",
            "hidden_pairs",
        ]
        .map(String::from),
    );
    let mut t = Table {
        header,
        rows: Vec::new(),
    };
    for (label, run) in &res.trajectories {
        for rec in &run.records {
            t.push(trajectory_row(label, rec, dt, &res.environment));
        }
    }
    t
}

fn trajectory_row(label: &str, rec: &StepRecord, dt: f64, env: &Environment) -> Vec<String> {
    let mut row = vec![
        label.to_string(),
        rec.step.to_string(),
        num(rec.step as f64 * dt),
    ];
    for u in &rec.uavs {
        row.extend([num(u.x), num(u.y)]);
    }
    let mut hidden = 0;
    for tr in &rec.targets {
        row.extend([num(tr.truth[0]), num(tr.truth[1]), num(tr.position_error())]);
        let p = Vector2::new(tr.truth[0], tr.truth[1]);
        hidden += rec
            .uavs
            .iter()
            .filter(|u| !env.sees(Vector2::new(u.x, u.y), p))
            .count();
    }
    row.extend([
        num(rec.mean_error()),
        rec.clearance.map(num).unwrap_or_default(),
        rec.separation_margin.map(num).unwrap_or_default(),
        hidden.to_string(),
    ]);
    row
}

/// Per-study summary table (also `environment_summary.csv`).
pub fn summary_table(res: &EnvironmentResult) -> Table {
    let mut t = Table::new(&[
        "planner",
        "runs",
        "mean_error_m",
        "median_error_m",
        "runs_with_incursion",
        "incursion_steps",
        "runs_with_separation_breach",
        "breach_steps",
        "min_clearance_m",
        "min_separation_margin_m",
        "hidden_share",
        "mean_plan_time_s",
        "wall_time_s",
    ]);
    for s in &res.studies {
        let st = s.stats();
        t.push(vec![
            s.label.clone(),
            st.n.to_string(),
            num(st.mean),
            num(st.median),
            s.incursion_runs().to_string(),
            s.incursion_steps().to_string(),
            s.breach_runs().to_string(),
            s.breach_steps().to_string(),
            s.min_clearance().map(num).unwrap_or_default(),
            s.min_separation_margin().map(num).unwrap_or_default(),
            num(s.hidden_share()),
            num(s.result.mean_plan_time().as_secs_f64()),
            num(s.result.wall_time.as_secs_f64()),
        ]);
    }
    t
}

fn write(res: &EnvironmentResult, dt: f64, out: &mut Outputs) -> Result<(), ReportError> {
    out.csv("environment_trajectories", &trajectory_table(res, dt))?;
    let window = TRAJECTORY_WINDOW.min(res.steps);
    let ranges = extent(&res.trajectories, &res.environment, window);
    for ((label, run), s) in res.trajectories.iter().zip(&res.studies) {
        let chart = environment_chart(
            &format!(
                "urban, run 0: {label} (steps 0–{window} of {}, H = {})",
                res.steps, res.horizon
            ),
            &res.environment,
            run,
            ranges,
            window,
        );
        out.chart(
            &format!("environment_trajectories_{}", s.view.name()),
            &chart,
        )?;
    }
    let studies: Vec<(&str, &MonteCarloResult)> = res
        .studies
        .iter()
        .map(|s| (s.label.as_str(), &s.result))
        .collect();
    let mut runs = monte_carlo_table(&studies);
    runs.header
        .extend(["incursion_steps", "breach_steps", "hidden_pairs", "pairs"].map(String::from));
    let counts = res.studies.iter().flat_map(|s| s.counts.iter());
    for (row, c) in runs.rows.iter_mut().zip(counts) {
        row.extend([
            c.incursion_steps.to_string(),
            c.breach_steps.to_string(),
            c.hidden.to_string(),
            c.pairs.to_string(),
        ]);
    }
    out.csv("environment_monte_carlo_runs", &runs)?;
    out.csv("environment_summary", &summary_table(res))?;
    let chart = cdf_chart(
        &format!(
            "urban: CDF of the mean target-location error, {} runs × {} steps",
            res.runs, res.steps
        ),
        &studies,
    );
    out.chart("environment_cdf", &chart)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::NoProgress;

    #[test]
    fn hatching_and_arrow_stay_in_their_shapes() {
        let c = Vector2::new(10.0, -5.0);
        let h = hatching(c, 8.0, 2.0);
        assert!(h.len() >= 8 && h.len() % 2 == 0);
        for &(x, y) in &h {
            assert!(((Vector2::new(x, y) - c).norm() - 8.0).abs() < 1e-9);
        }
        let a = wind_arrow(Vector2::new(3.0, -4.0), Vector2::zeros(), 2.0);
        assert_eq!(a.len(), 6);
        assert_eq!(a[1], (6.0, -8.0));
        assert!(wind_arrow(Vector2::zeros(), c, 1.0).is_empty());
    }

    #[test]
    fn counts_follow_the_records() {
        let problem = urban_problem().unwrap();
        // A straight-flying planner: UAV 0 enters building obstacle[0].
        let planner = crate::experiments::config("beam", 1).build().unwrap();
        let sim = SimSettings {
            steps: 6,
            planner_view: PlannerView::Blind,
            ..SimSettings::default()
        };
        let (mc, counts, first) =
            study(&problem, planner.as_ref(), &sim, 3, 4, &NoProgress).unwrap();
        assert_eq!(mc.runs.len(), 3);
        assert_eq!(counts.len(), 3);
        assert_eq!(first.records.len(), 7);
        assert_eq!(counts[0], EnvCounts::of(&first, &problem.environment));
        for (s, c) in mc.runs.iter().zip(&counts) {
            assert_eq!(c.pairs, 6 * 2 * 2);
            assert!(c.hidden <= c.pairs);
            // Negative minimum clearance exactly when a step was inside.
            assert_eq!(s.min_clearance.unwrap() < 0.0, c.incursion_steps > 0);
            assert_eq!(s.min_separation_margin.unwrap() < 0.0, c.breach_steps > 0);
        }
        // The aware beam search keeps only feasible nodes and the planner's
        // motion model is the truth's (wind included): its loop never
        // enters a no-fly disc nor breaks the separation.
        let aware = SimSettings {
            planner_view: PlannerView::Aware,
            ..sim
        };
        let (_, safe, _) = study(&problem, planner.as_ref(), &aware, 3, 4, &NoProgress).unwrap();
        assert!(
            safe.iter()
                .all(|c| c.incursion_steps == 0 && c.breach_steps == 0)
        );
        // Same seeds, one thread or two: the same numbers.
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| {
                let p = crate::experiments::config("beam", 1).build().unwrap();
                study(&problem, p.as_ref(), &sim, 3, 4, &NoProgress).unwrap()
            });
        assert_eq!(one.0.mean_errors(), mc.mean_errors());
        assert_eq!(one.1, counts);
    }
}
