//! Figs. 1–3 and Table I of the seed paper (§III.A): the continuous NBO
//! problem (one UAV, one target, H = 10) solved by the local algorithms from
//! random initial plans and by the multi-start solver, and the best
//! objective against the number of starts — on the `paper` preset and on
//! `paper-hard` (the same UAV and target with the target behind the UAV and
//! a 30° bank limit, where the local optima lie far apart).

use super::PlannerConfig;
use super::{Outputs, Progress, Solve, config, timed_solve};
use crate::ReportError;
use crate::plot::{Chart, Series, Style, ecdf_steps};
use crate::table::{Table, num};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::time::Duration;
use uavtrack::model::Control;
use uavtrack::sim::run_seed;
use uavtrack::{Plan, Problem, Scenario};

/// Horizon of §III.A.
pub const HORIZON: usize = 10;

/// The presets the experiment runs on, in order; the first one's files keep
/// the names `fig1_objective_vs_init`, …, the others get the suffix
/// [`file_suffix`].
pub const PRESETS: &[&str] = &["paper", "paper-hard"];

/// Suffix of a preset's file names: empty for `paper`, `_paper_hard` for
/// `paper-hard`.
pub fn file_suffix(preset: &str) -> String {
    if preset == PRESETS[0] {
        String::new()
    } else {
        format!("_{}", preset.replace('-', "_"))
    }
}

/// One method of Figs. 1–3.
#[derive(Debug, Clone)]
pub struct Method {
    /// Legend label.
    pub label: String,
    /// One solve per initial plan.
    pub solves: Vec<Solve>,
}

/// One row of Table I.
#[derive(Debug, Clone)]
pub struct StartsRow {
    /// Number of starts `n`.
    pub starts: usize,
    /// `J` with the first repetition's seed.
    pub first: f64,
    /// Mean `J` over the repetitions.
    pub mean: f64,
    /// Best `J`.
    pub best: f64,
    /// Worst `J`.
    pub worst: f64,
    /// Fraction of repetitions within 0.1 % of the best known `J`.
    pub hit_rate: f64,
    /// Mean wall-clock time of a solve.
    pub mean_time: Duration,
}

/// Figs. 1–3 and Table I on every preset of [`PRESETS`].
#[derive(Debug, Clone)]
pub struct LocalResult {
    /// One result per preset, in the order of [`PRESETS`].
    pub presets: Vec<PresetResult>,
}

/// A group of final objectives within [`HIT_TOLERANCE`] of each other
/// (one local optimum, up to the solver's tolerance).
#[derive(Debug, Clone, PartialEq)]
pub struct Optimum {
    /// The smallest `J` of the group.
    pub objective: f64,
    /// Solves ending in the group.
    pub count: usize,
}

impl PresetResult {
    /// Every final objective of Figs. 1–2 (every local algorithm and the
    /// multi-start, all initial plans), grouped into local optima: sorted,
    /// a new group starts where `J` exceeds the group's first value by more
    /// than [`HIT_TOLERANCE`] relative. Best first.
    pub fn optima(&self) -> Vec<Optimum> {
        let mut js: Vec<f64> = self
            .methods
            .iter()
            .flat_map(|m| m.solves.iter().map(|s| s.objective))
            .filter(|j| j.is_finite())
            .collect();
        js.sort_by(f64::total_cmp);
        let mut out: Vec<Optimum> = Vec::new();
        for j in js {
            match out.last_mut() {
                Some(o) if j <= o.objective * (1.0 + HIT_TOLERANCE) => o.count += 1,
                _ => out.push(Optimum {
                    objective: j,
                    count: 1,
                }),
            }
        }
        out
    }
}

/// Everything Figs. 1–3 and Table I need on one preset.
#[derive(Debug, Clone)]
pub struct PresetResult {
    /// The preset's name.
    pub preset: String,
    /// Local algorithms actually run.
    pub algorithms: Vec<String>,
    /// Methods of Figs. 1–3 (local algorithms, then multi-start).
    pub methods: Vec<Method>,
    /// Each local algorithm started from the all-zero plan.
    pub zero_start: Vec<(String, Solve)>,
    /// Table I.
    pub table: Vec<StartsRow>,
    /// Repetitions per row of Table I.
    pub repeats: usize,
    /// Smallest `J` found by any solve of this experiment.
    pub best_known: f64,
    /// Starts of the multi-start of Figs. 1–3.
    pub starts: usize,
    /// Planners or algorithms that were not available.
    pub missing: Vec<String>,
    /// Wall-clock time of this preset's part of the experiment.
    pub time: Duration,
}

/// Relative tolerance of a "hit" of the best known objective.
pub const HIT_TOLERANCE: f64 = 1e-3;

/// A plan with every control drawn uniformly from the control box.
pub fn random_plan(problem: &Problem, rng: &mut ChaCha8Rng) -> Plan {
    Plan {
        controls: problem
            .uavs
            .iter()
            .map(|u| {
                (0..problem.horizon)
                    .map(|_| Control {
                        accel: rng.random_range(-u.limits.accel_max..=u.limits.accel_max),
                        bank: rng.random_range(-u.limits.bank_max..=u.limits.bank_max),
                    })
                    .collect()
            })
            .collect(),
    }
}

/// Runs the experiment on every preset of [`PRESETS`] and writes `fig1`,
/// `fig2`, `fig3` and `table1` for each (see [`file_suffix`]).
pub fn run(
    cfg: &super::ReproduceConfig,
    out: &mut Outputs,
    progress: &dyn Progress,
) -> Result<LocalResult, ReportError> {
    let presets = PRESETS
        .iter()
        .map(|p| run_preset(p, cfg, out, progress))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(LocalResult { presets })
}

fn run_preset(
    preset: &str,
    cfg: &super::ReproduceConfig,
    out: &mut Outputs,
    progress: &dyn Progress,
) -> Result<PresetResult, ReportError> {
    let t0 = std::time::Instant::now();
    let problem = Scenario::preset(preset)?.with_horizon(HORIZON)?.problem;
    let mut missing = Vec::new();
    let mut algorithms = Vec::new();
    let mut locals = Vec::new();
    for alg in &cfg.local_algorithms {
        let c = PlannerConfig {
            algorithm: alg.clone(),
            ..config("local", cfg.seed)
        };
        match c.build() {
            Ok(p) => {
                algorithms.push(alg.clone());
                locals.push(p);
            }
            Err(_) => missing.push(format!("local ({alg})")),
        }
    }
    let ms_alg = cfg.algorithm.clone();
    let ms_cfg = |seed: u64, starts: usize| PlannerConfig {
        algorithm: ms_alg.clone(),
        starts,
        ..config("multistart", seed)
    };
    let have_ms = ms_cfg(cfg.seed, cfg.starts).build().is_ok();
    if !have_ms {
        missing.push("multistart".into());
    }

    // Random initial plans.
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let inits: Vec<Plan> = (0..cfg.inits)
        .map(|_| random_plan(&problem, &mut rng))
        .collect();

    let n_methods = locals.len() + usize::from(have_ms);
    progress.stage(
        &format!("Figs. 1-3 ({preset}): local solvers"),
        (cfg.inits * n_methods) as u64,
    );
    let mut methods: Vec<Method> = algorithms
        .iter()
        .map(|a| Method {
            label: format!("local ({a})"),
            solves: Vec::new(),
        })
        .collect();
    if have_ms {
        methods.push(Method {
            label: format!("multi-start n = {} ({ms_alg})", cfg.starts),
            solves: Vec::new(),
        });
    }
    for (i, init) in inits.iter().enumerate() {
        for (m, p) in locals.iter().enumerate() {
            methods[m]
                .solves
                .push(timed_solve(p.as_ref(), &problem, Some(init), 1)?);
            progress.inc(1);
        }
        if have_ms {
            let p = ms_cfg(run_seed(cfg.seed, i), cfg.starts).build()?;
            methods[locals.len()]
                .solves
                .push(timed_solve(p.as_ref(), &problem, Some(init), 1)?);
            progress.inc(1);
        }
    }
    let zero = Plan::zeros(&problem);
    let mut zero_start = Vec::new();
    for (a, p) in algorithms.iter().zip(&locals) {
        zero_start.push((
            a.clone(),
            timed_solve(p.as_ref(), &problem, Some(&zero), cfg.timing_repeats)?,
        ));
    }

    // Table I: best objective against the number of starts.
    let mut reps: Vec<(usize, Vec<Solve>)> = Vec::new();
    if have_ms {
        progress.stage(
            &format!("Table I ({preset}): multi-start"),
            (cfg.table_starts.len() * cfg.table_repeats) as u64,
        );
        // Repetition r: start 0 is random plan r (drawn like the initial
        // plans of Fig. 1, from a stream of its own), starts 1..n are the
        // multi-start's random starts with seed r.
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0x7AB1E);
        let firsts: Vec<Plan> = (0..cfg.table_repeats)
            .map(|_| random_plan(&problem, &mut rng))
            .collect();
        for &n in &cfg.table_starts {
            let mut v = Vec::new();
            for (r, first) in firsts.iter().enumerate() {
                let p = ms_cfg(run_seed(cfg.seed ^ 0x7AB1E, r), n).build()?;
                v.push(timed_solve(p.as_ref(), &problem, Some(first), 1)?);
                progress.inc(1);
            }
            reps.push((n, v));
        }
    }
    let best_known = methods
        .iter()
        .flat_map(|m| m.solves.iter())
        .chain(zero_start.iter().map(|z| &z.1))
        .chain(reps.iter().flat_map(|r| r.1.iter()))
        .map(|s| s.objective)
        .fold(f64::INFINITY, f64::min);
    let table = reps
        .iter()
        .map(|(n, v)| {
            let js: Vec<f64> = v.iter().map(|s| s.objective).collect();
            StartsRow {
                starts: *n,
                first: js[0],
                mean: js.iter().sum::<f64>() / js.len() as f64,
                best: js.iter().copied().fold(f64::INFINITY, f64::min),
                worst: js.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                hit_rate: js
                    .iter()
                    .filter(|j| **j <= best_known * (1.0 + HIT_TOLERANCE))
                    .count() as f64
                    / js.len() as f64,
                mean_time: v.iter().map(|s| s.time).sum::<Duration>() / v.len() as u32,
            }
        })
        .collect();
    let res = PresetResult {
        preset: preset.to_string(),
        algorithms,
        methods,
        zero_start,
        table,
        repeats: cfg.table_repeats,
        best_known,
        starts: cfg.starts,
        missing,
        time: t0.elapsed(),
    };
    write(&res, cfg, out)?;
    Ok(res)
}

fn write(
    res: &PresetResult,
    cfg: &super::ReproduceConfig,
    out: &mut Outputs,
) -> Result<(), ReportError> {
    let n = cfg.inits;
    let sfx = file_suffix(&res.preset);
    let name = |stem: &str| format!("{stem}{sfx}");
    let on = if sfx.is_empty() {
        String::new()
    } else {
        format!(" ({})", res.preset)
    };
    // Fig. 1: objective against initialisation index.
    let mut header = vec!["init".to_string()];
    header.extend(res.methods.iter().map(|m| format!("{} objective", m.label)));
    let mut t1 = Table {
        header: header.clone(),
        rows: Vec::new(),
    };
    for i in 0..n {
        let mut row = vec![i.to_string()];
        row.extend(res.methods.iter().map(|m| num(m.solves[i].objective)));
        t1.push(row);
    }
    out.csv(&name("fig1_objective_vs_init"), &t1)?;
    let all: Vec<f64> = res
        .methods
        .iter()
        .flat_map(|m| m.solves.iter().map(|s| s.objective))
        .collect();
    let spread =
        all.iter().copied().fold(0.0, f64::max) / all.iter().copied().fold(f64::INFINITY, f64::min);
    let j_label = "final objective J = Σ tr P (m², m²/s²)";
    let mut c1 = Chart {
        log_y: spread > 20.0,
        ..Chart::new(
            format!("Fig. 1{on}: final objective per initial plan (H = {HORIZON})"),
            "initial plan (index of an independent random draw)",
            j_label,
        )
    };
    // Independent trials: markers only, one shape per method; the later
    // methods drawn smaller so that equal values show both markers.
    let nm = res.methods.len();
    for (k, m) in res.methods.iter().enumerate() {
        c1.series.push(
            Series::new(
                m.label.clone(),
                m.solves
                    .iter()
                    .enumerate()
                    .map(|(i, s)| (i as f64, s.objective))
                    .collect(),
                Style::Points,
            )
            .styled(k)
            .marker_size((7 - (3 * k) / nm.max(1)) as u32),
        );
    }
    let best_line = |x0: f64, x1: f64| {
        Series::new(
            format!("best known J = {}", crate::table::sig(res.best_known)),
            vec![(x0, res.best_known), (x1, res.best_known)],
            Style::Dashed,
        )
        .color(6)
        .width(1)
    };
    c1.series.push(best_line(0.0, (n.max(1) - 1) as f64));
    out.chart(&name("fig1_objective_vs_init"), &c1)?;

    // Fig. 2: the same objectives sorted (distribution per method).
    let mut t2 = Table::new(&["rank"]);
    t2.header.extend(
        res.methods
            .iter()
            .map(|m| format!("{} objective (sorted)", m.label)),
    );
    let sorted: Vec<Vec<f64>> = res
        .methods
        .iter()
        .map(|m| {
            let mut v: Vec<f64> = m.solves.iter().map(|s| s.objective).collect();
            v.sort_by(f64::total_cmp);
            v
        })
        .collect();
    for i in 0..n {
        let mut row = vec![(i + 1).to_string()];
        row.extend(sorted.iter().map(|v| num(v[i])));
        t2.push(row);
    }
    out.csv(&name("fig2_objective_comparison"), &t2)?;
    let mut c2 = Chart {
        log_y: spread > 20.0,
        ..Chart::new(
            format!("Fig. 2{on}: final objectives of all initial plans, sorted"),
            "rank of the initial plan (best first)",
            j_label,
        )
    };
    for (k, (m, v)) in res.methods.iter().zip(&sorted).enumerate() {
        c2.series.push(
            Series::new(
                m.label.clone(),
                v.iter()
                    .enumerate()
                    .map(|(i, j)| ((i + 1) as f64, *j))
                    .collect(),
                Style::Points,
            )
            .styled(k)
            .marker_size((7 - (3 * k) / nm.max(1)) as u32),
        );
    }
    c2.series.push(best_line(1.0, n.max(1) as f64));
    out.chart(&name("fig2_objective_comparison"), &c2)?;

    // Fig. 3: execution time.
    let mut t3 = Table::new(&["init"]);
    t3.header
        .extend(res.methods.iter().map(|m| format!("{} time_s", m.label)));
    for i in 0..n {
        let mut row = vec![i.to_string()];
        row.extend(
            res.methods
                .iter()
                .map(|m| num(m.solves[i].time.as_secs_f64())),
        );
        t3.push(row);
    }
    out.csv(&name("fig3_execution_time"), &t3)?;
    let threads = rayon::current_num_threads();
    let mut c3 = Chart {
        log_x: true,
        y_range: Some((0.0, 1.02)),
        ..Chart::new(
            format!(
                "Fig. 3{on}: time per solve, ECDF over {n} initial plans ({threads} thread{})",
                if threads == 1 { "" } else { "s" }
            ),
            "wall-clock time of one solve (ms, log scale)",
            "fraction of solves at most this fast",
        )
    };
    for (k, m) in res.methods.iter().enumerate() {
        let ms: Vec<f64> = m
            .solves
            .iter()
            .map(|s| s.time.as_secs_f64() * 1e3)
            .collect();
        c3.series
            .push(Series::new(m.label.clone(), ecdf_steps(&ms), Style::Line).styled(k));
    }
    out.chart(&name("fig3_execution_time"), &c3)?;

    // Table I.
    let mut t = Table::new(&[
        "solver",
        "starts",
        "objective_first_seed",
        "objective_mean",
        "objective_best",
        "objective_worst",
        "hit_rate",
        "mean_time_s",
    ]);
    for (a, s) in &res.zero_start {
        t.push(vec![
            format!("local ({a}) from the zero plan"),
            "1".into(),
            num(s.objective),
            num(s.objective),
            num(s.objective),
            num(s.objective),
            num(f64::from(u8::from(
                s.objective <= res.best_known * (1.0 + HIT_TOLERANCE),
            ))),
            num(s.time.as_secs_f64()),
        ]);
    }
    for m in res.methods.iter().take(res.algorithms.len()) {
        let js: Vec<f64> = m.solves.iter().map(|s| s.objective).collect();
        let hits = js
            .iter()
            .filter(|j| **j <= res.best_known * (1.0 + HIT_TOLERANCE))
            .count();
        t.push(vec![
            format!("{} from random plans", m.label),
            "1".into(),
            num(js[0]),
            num(js.iter().sum::<f64>() / js.len() as f64),
            num(js.iter().copied().fold(f64::INFINITY, f64::min)),
            num(js.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
            num(hits as f64 / js.len() as f64),
            num(m.solves.iter().map(|s| s.time.as_secs_f64()).sum::<f64>() / js.len() as f64),
        ]);
    }
    for r in &res.table {
        t.push(vec![
            "multistart".into(),
            r.starts.to_string(),
            num(r.first),
            num(r.mean),
            num(r.best),
            num(r.worst),
            num(r.hit_rate),
            num(r.mean_time.as_secs_f64()),
        ]);
    }
    out.csv(&name("table1_starts"), &t)?;
    if !res.table.is_empty() {
        let pts = |f: fn(&StartsRow) -> f64| {
            res.table
                .iter()
                .map(|r| (r.starts as f64, f(r)))
                .collect::<Vec<_>>()
        };
        let (lo, hi) = (
            res.table[0].starts as f64,
            res.table[res.table.len() - 1].starts as f64,
        );
        let mut c = Chart {
            log_x: true,
            x_ticks: Some(res.table.iter().map(|r| r.starts as f64).collect()),
            ..Chart::new(
                format!("Table I{on}: objective vs number of starts"),
                "number of starts n",
                "final objective J = Σ tr P (m², m²/s²)",
            )
        };
        // The fmincon analogue: each local algorithm from one random plan
        // (mean over the initial plans of Fig. 1, and its worst), at n = 1.
        for (k, m) in res.methods.iter().take(res.algorithms.len()).enumerate() {
            let js: Vec<f64> = m.solves.iter().map(|s| s.objective).collect();
            let mean = js.iter().sum::<f64>() / js.len().max(1) as f64;
            let worst = js.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            c.series.push(
                Series::new(
                    format!("{}, one random start: mean, worst", m.label),
                    vec![(lo, mean), (lo, worst)],
                    Style::Points,
                )
                .styled(k + 3)
                .marker_size(6),
            );
        }
        c.series.push(
            Series::new(
                format!("multi-start: mean over {} seeds", res.repeats),
                pts(|r| r.mean),
                Style::LinePoints,
            )
            .styled(0),
        );
        c.series.push(
            Series::new(
                "multi-start: worst seed",
                pts(|r| r.worst),
                Style::LinePoints,
            )
            .styled(1)
            .marker_size(6),
        );
        c.series.push(
            Series::new(
                "multi-start: first seed",
                pts(|r| r.first),
                Style::LinePoints,
            )
            .styled(2)
            .marker_size(3),
        );
        c.series.push(
            Series::new(
                "best known",
                vec![(lo, res.best_known), (hi, res.best_known)],
                Style::Dashed,
            )
            .color(6)
            .width(1),
        );
        out.chart(&name("table1_starts"), &c)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use uavtrack::SolveStatus;

    fn solve(j: f64) -> Solve {
        Solve {
            solver: "local".into(),
            objective: j,
            time: Duration::ZERO,
            status: SolveStatus::Converged,
            iterations: 0,
            plan: Plan { controls: vec![] },
        }
    }

    fn result(js: &[&[f64]]) -> PresetResult {
        PresetResult {
            preset: "paper-hard".into(),
            algorithms: vec!["a".into()],
            methods: js
                .iter()
                .map(|v| Method {
                    label: "m".into(),
                    solves: v.iter().map(|j| solve(*j)).collect(),
                })
                .collect(),
            zero_start: vec![],
            table: vec![],
            repeats: 0,
            best_known: f64::NAN,
            starts: 1,
            missing: vec![],
            time: Duration::ZERO,
        }
    }

    #[test]
    fn optima_group_within_the_hit_tolerance_across_methods() {
        let best = 100.0;
        let near = best * (1.0 + 0.5 * HIT_TOLERANCE);
        let far = best * (1.0 + 2.0 * HIT_TOLERANCE);
        let r = result(&[&[far, best, 150.0], &[near, f64::NAN, 150.0, best]]);
        let o = r.optima();
        assert_eq!(
            o,
            vec![
                Optimum {
                    objective: best,
                    count: 3
                },
                Optimum {
                    objective: far,
                    count: 1
                },
                Optimum {
                    objective: 150.0,
                    count: 2
                },
            ]
        );
        assert!(result(&[&[]]).optima().is_empty());
    }

    #[test]
    fn file_names_keep_the_paper_names() {
        assert_eq!(file_suffix("paper"), "");
        assert_eq!(file_suffix("paper-hard"), "_paper_hard");
        assert_eq!(PRESETS[0], "paper");
        for p in PRESETS {
            Scenario::preset(p).expect("every preset of the experiment exists");
        }
    }
}
