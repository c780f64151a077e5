//! The closed loop on `urban`, aware and blind side by side, for the
//! planning-time measurements of the environment (BENCHMARKS.md; also a
//! driver for `valgrind --tool=callgrind`, whose counts do not depend on
//! the load).
//!
//! `urban_loop SOLVER STEPS [VIEW]`: `SOLVER` is `multistart` or `local`
//! (default settings, one thread), `STEPS` closed-loop steps (seed 1, run
//! 0, warm start), `VIEW` `aware`, `blind` or `both` (the default). Prints,
//! per view, the mean and median planning time per step, the mean
//! target-location error, the smallest clearance and separation margin
//! (spec §9 v3: over the segments flown), the steps with an incursion or a
//! breach, and the mean local iterations, evaluations and stages per step.
//! The environment variables `URBAN_STAGE_ITER`, `URBAN_POLISH`,
//! `URBAN_MARGIN`, `URBAN_STAGES`, `URBAN_POLISH_ITER`, `URBAN_SMOOTHING`,
//! `URBAN_STALL` and `URBAN_TOL` override [`LocalSettings::stage_iter`],
//! [`LocalSettings::polish`], [`LocalSettings::constraint_margin`],
//! [`LocalSettings::smoothing_stages`], [`LocalSettings::polish_iter`],
//! [`LocalSettings::occlusion_smoothing`], [`LocalSettings::stall_tolerance`]
//! and [`LocalSettings::tolerance`], `URBAN_REFINED`
//! [`MultistartSettings::refined_starts`], `URBAN_SCREEN_ITER`
//! [`MultistartSettings::screen_iter`] (`0`: `None`); `URBAN_RUN` picks
//! the run index, `URBAN_PRESET` another preset than `urban`;
//! with `URBAN_TRACE` set every step's planning time, evaluations, stages,
//! status and `J` (to the last bit), the steps with an incursion or a
//! breach, and the mean error to the last bit go to stderr (a check that
//! a change is exact: the same trace without the times).

use std::time::Duration;
use uavtrack::planner::{PlanOutcome, SolverStats};
use uavtrack::sim::{PlannerView, SimSettings, simulate};
use uavtrack::solver::{LocalPlanner, LocalSettings, MultistartPlanner, MultistartSettings};
use uavtrack::{Plan, Planner, Problem, Scenario};

/// A planner that counts the work of the planner it wraps.
struct Counting {
    inner: Box<dyn Planner>,
    iterations: u64,
    evaluations: u64,
    stages: u64,
    calls: u64,
    warm_best: u64,
    /// Evaluations of start 0 (the warm start) and of the other starts.
    warm_evaluations: u64,
    random_evaluations: u64,
}

impl Planner for Counting {
    fn name(&self) -> String {
        self.inner.name()
    }

    fn plan(&mut self, problem: &Problem, warm: Option<&Plan>) -> uavtrack::Result<PlanOutcome> {
        let t0 = std::time::Instant::now();
        let out = self.inner.plan(problem, warm)?;
        Ok(self.count(t0, out))
    }

    fn plan_step(
        &mut self,
        problem: &Problem,
        warm: Option<&Plan>,
    ) -> uavtrack::Result<PlanOutcome> {
        let t0 = std::time::Instant::now();
        let out = self.inner.plan_step(problem, warm)?;
        Ok(self.count(t0, out))
    }

    fn fresh(&self) -> Box<dyn Planner> {
        self.inner.fresh()
    }
}

impl Counting {
    /// Adds the work of `out` (planned since `t0`) to the counts.
    fn count(&mut self, t0: std::time::Instant, out: PlanOutcome) -> PlanOutcome {
        self.calls += 1;
        if std::env::var_os("URBAN_TRACE").is_some() {
            let (evaluations, stages) = match &out.stats {
                SolverStats::Multistart(m) => (m.evaluations, m.local.stages as u64),
                SolverStats::Local(l) => (l.evaluations as u64, l.stages as u64),
                _ => (0, 0),
            };
            eprintln!(
                "step {}: {:.3} ms, {evaluations} evaluations, {stages} stages, {:?}, J {:e}",
                self.calls - 1,
                t0.elapsed().as_secs_f64() * 1e3,
                out.status,
                out.objective
            );
        }
        match &out.stats {
            SolverStats::Multistart(m) => {
                self.iterations += m.iterations;
                self.evaluations += m.evaluations;
                self.stages += m.local.stages as u64;
                self.warm_best += u64::from(m.best_start == 0);
                for r in &m.records {
                    if r.index == 0 {
                        self.warm_evaluations += r.evaluations as u64;
                    } else {
                        self.random_evaluations += r.evaluations as u64;
                    }
                }
            }
            SolverStats::Local(l) => {
                self.iterations += l.iterations as u64;
                self.evaluations += l.evaluations as u64;
                self.stages += l.stages as u64;
            }
            _ => {}
        }
        out
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let solver = args.get(1).map_or("multistart", String::as_str);
    let steps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(100);
    let views = match args.get(3).map_or("both", String::as_str) {
        "aware" => vec![PlannerView::Aware],
        "blind" => vec![PlannerView::Blind],
        _ => vec![PlannerView::Aware, PlannerView::Blind],
    };
    let preset = std::env::var("URBAN_PRESET").unwrap_or_else(|_| "urban".into());
    let p = match Scenario::preset(&preset) {
        Ok(s) => s.problem,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    // Overrides of the local settings, for experiments.
    let mut local = LocalSettings::default();
    if let Some(v) = std::env::var("URBAN_STAGE_ITER")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        local.stage_iter = v;
    }
    if let Some(v) = std::env::var("URBAN_MARGIN")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        local.constraint_margin = v;
    }
    if let Some(v) = std::env::var("URBAN_POLISH")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        local.polish = v;
    }
    if let Some(v) = std::env::var("URBAN_STAGES")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        local.smoothing_stages = v;
    }
    if let Some(v) = std::env::var("URBAN_POLISH_ITER")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        local.polish_iter = v;
    }
    if let Some(v) = std::env::var("URBAN_SMOOTHING")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        local.occlusion_smoothing = v;
    }
    if let Some(v) = std::env::var("URBAN_STALL")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        local.stall_tolerance = v;
    }
    let refined = std::env::var("URBAN_REFINED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(MultistartSettings::default().refined_starts);
    let screen_iter = match std::env::var("URBAN_SCREEN_ITER")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    {
        Some(0) => None,
        Some(n) => Some(n),
        None => MultistartSettings::default().screen_iter,
    };
    if let Some(v) = std::env::var("URBAN_TOL").ok().and_then(|v| v.parse().ok()) {
        local.tolerance = v;
    }
    for view in views {
        let inner: Box<dyn Planner> = match solver {
            "local" => Box::new(LocalPlanner::new(local.clone())),
            _ => Box::new(MultistartPlanner::new(MultistartSettings {
                local: local.clone(),
                threads: 1,
                refined_starts: refined,
                screen_iter,
                ..MultistartSettings::default()
            })),
        };
        let mut planner = Counting {
            inner,
            iterations: 0,
            evaluations: 0,
            stages: 0,
            calls: 0,
            warm_best: 0,
            warm_evaluations: 0,
            random_evaluations: 0,
        };
        let settings = SimSettings {
            steps,
            planner_view: view,
            ..SimSettings::default()
        };
        let run = std::env::var("URBAN_RUN")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(0);
        let r = simulate(&p, &mut planner, &settings, 1, run).unwrap();
        let mut times: Vec<Duration> = r.plan_times().collect();
        times.sort();
        let incursions = r
            .records
            .iter()
            .filter(|x| x.clearance.is_some_and(|c| c < 0.0))
            .count();
        let breaches = r
            .records
            .iter()
            .filter(|x| x.separation_margin.is_some_and(|c| c < 0.0))
            .count();
        if std::env::var_os("URBAN_TRACE").is_some() {
            for (k, x) in r.records.iter().enumerate() {
                if x.clearance.is_some_and(|c| c < 0.0)
                    || x.separation_margin.is_some_and(|c| c < 0.0)
                {
                    eprintln!(
                        "record {k}: clearance {:?}, separation margin {:?}",
                        x.clearance, x.separation_margin
                    );
                }
            }
        }
        if std::env::var_os("URBAN_TRACE").is_some() {
            eprintln!("mean error to the last bit: {:e} m", r.mean_error());
        }
        let n = planner.calls.max(1) as f64;
        println!(
            "{solver} {}: mean {:.3} ms, median {:.3} ms, max {:.3} ms per step; mean error {:.4} m; \
             min clearance {:.4} m, min separation margin {:.4} m; incursion steps {incursions}, breach steps {breaches}; \
             per step: {:.1} iterations, {:.1} evaluations, {:.2} stages (best start); the warm start best at {} steps; \
             evaluations per step: {:.1} of the warm start, {:.1} of the others",
            view.name(),
            r.mean_plan_time().as_secs_f64() * 1e3,
            times[times.len() / 2].as_secs_f64() * 1e3,
            r.max_plan_time().as_secs_f64() * 1e3,
            r.mean_error(),
            r.min_clearance().unwrap_or(f64::NAN),
            r.min_separation_margin().unwrap_or(f64::NAN),
            planner.iterations as f64 / n,
            planner.evaluations as f64 / n,
            planner.stages as f64 / n,
            planner.warm_best,
            planner.warm_evaluations as f64 / n,
            planner.random_evaluations as f64 / n,
        );
    }
}
