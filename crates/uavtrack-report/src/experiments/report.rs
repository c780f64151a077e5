//! The Markdown report of a reproduction. Each section states what the
//! seed paper found (quoted numbers and claims) and what this run found
//! (numbers computed from the results passed in, never typed in).

use super::ReproduceConfig;
use super::closed::{ClosedResult, Study};
use super::discrete::DiscreteResult;
use super::local::{HIT_TOLERANCE, LocalResult};
use super::resolution::{ClosedStudy, Kind, ResolutionResult, set_label};
use crate::sim::Stats;
use crate::table::{Table, fixed, secs, sig};
use std::fmt::Write;
use std::path::PathBuf;
use std::time::Duration;

/// Results collected for the report.
pub struct Report<'a> {
    cfg: &'a ReproduceConfig,
    /// Figs. 1–3 and Table I, with the time they took.
    pub local: Option<(LocalResult, Duration)>,
    /// Figs. 4–5.
    pub closed: Option<(ClosedResult, Duration)>,
    /// Figs. 7–8.
    pub discrete: Option<(DiscreteResult, Duration)>,
    /// The resolution study.
    pub resolution: Option<(ResolutionResult, Duration)>,
}

/// Embeds chart `file` (PNG) with links to its SVG and to the CSV `data`.
fn img(out: &mut String, file: &str, data: &str, alt: &str) {
    let _ = writeln!(out, "![{alt}]({file}.png)\n");
    let _ = writeln!(
        out,
        "*{alt}* — data: [`{data}.csv`]({data}.csv) · vector: [`{file}.svg`]({file}.svg)\n"
    );
}

fn missing_note(out: &mut String, missing: &[String]) {
    let mut missing = missing.to_vec();
    missing.sort();
    missing.dedup();
    if !missing.is_empty() {
        let _ = writeln!(
            out,
            "> Not run: {} (planner not available in this build).\n",
            missing.join(", ")
        );
    }
}

fn median(v: &[f64]) -> f64 {
    Stats::of(v).median
}

/// Fraction of `a[i] < b[i]` (paired runs with the same seeds).
fn paired_wins(a: &Study, b: &Study) -> (usize, usize) {
    let n = a.result.runs.len().min(b.result.runs.len());
    let wins = (0..n)
        .filter(|&i| a.result.runs[i].mean_error < b.result.runs[i].mean_error)
        .count();
    (wins, n)
}

/// Mean of the first `n` runs' mean errors.
fn mean_first(s: &Study, n: usize) -> f64 {
    let v: Vec<f64> = s.result.runs.iter().take(n).map(|r| r.mean_error).collect();
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// `a` relative to `b`: "3.4 % lower than", "2.1 % higher than" or
/// "equal to" (within 0.05 %).
fn compare(a: f64, b: f64) -> String {
    let r = 100.0 * (a / b - 1.0);
    if !r.is_finite() {
        "not comparable with".into()
    } else if r.abs() < 0.05 {
        "equal to".into()
    } else if r < 0.0 {
        format!("{:.1} % lower than", -r)
    } else {
        format!("{r:.1} % higher than")
    }
}

impl<'a> Report<'a> {
    /// Empty report for `cfg`.
    pub fn new(cfg: &'a ReproduceConfig) -> Self {
        Self {
            cfg,
            local: None,
            closed: None,
            discrete: None,
            resolution: None,
        }
    }

    /// The headline table (paper vs this run), also the README sample.
    pub fn headline_table(&self) -> String {
        let mut t = Table::new(&["Experiment", "Seed paper", "This run"]);
        if let Some((l, _)) = &self.local {
            let mut parts = Vec::new();
            for m in &l.methods {
                let js: Vec<f64> = m.solves.iter().map(|s| s.objective).collect();
                let hits = js
                    .iter()
                    .filter(|j| **j <= l.best_known * (1.0 + HIT_TOLERANCE))
                    .count();
                parts.push(format!(
                    "{} {} ({hits}/{})",
                    m.label,
                    sig(Stats::of(&js).mean),
                    js.len()
                ));
            }
            t.push(vec![
                format!(
                    "Figs. 1–2: mean final J over {} random initial plans (H = 10; in brackets: solves reaching the best known J)",
                    self.cfg.inits
                ),
                "knitro clearly below fmincon; multi-start (n = 10) lowest".into(),
                parts.join("; "),
            ]);
            if !l.table.is_empty() {
                let paper: std::collections::HashMap<usize, &str> = [
                    (1, "18.07"),
                    (3, "15.08"),
                    (5, "12.2"),
                    (10, "12.2"),
                    (20, "12.2"),
                ]
                .into_iter()
                .collect();
                let ns: Vec<String> = l.table.iter().map(|r| r.starts.to_string()).collect();
                let pv: Vec<String> = l
                    .table
                    .iter()
                    .map(|r| paper.get(&r.starts).copied().unwrap_or("–").to_string())
                    .collect();
                let ours: Vec<String> = l.table.iter().map(|r| sig(r.mean)).collect();
                t.push(vec![
                    format!("Table I: J vs starts n = {}", ns.join(" / ")),
                    format!("{} (fmincon 95)", pv.join(" / ")),
                    format!(
                        "{} (mean of {} repetitions; local from zero plan: {})",
                        ours.join(" / "),
                        l.repeats,
                        l.zero_start
                            .iter()
                            .map(|(a, s)| format!("{a} {}", sig(s.objective)))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ]);
            }
        }
        if let Some((c, _)) = &self.closed {
            let parts: Vec<String> = c
                .studies
                .iter()
                .map(|s| format!("{} {} m", s.label, fixed(s.stats().mean, 2)))
                .collect();
            t.push(vec![
                format!(
                    "Fig. 5: mean target-location error, {} runs × {} steps (H = {})",
                    c.runs, c.steps, c.horizon
                ),
                "knitro has a statistical edge over fmincon".into(),
                parts.join("; "),
            ]);
        }
        if let Some((d, _)) = &self.discrete {
            let mut parts = Vec::new();
            if let Some(s) = &d.tree {
                parts.push(format!(
                    "tree {} ({})",
                    sig(s.objective),
                    secs(s.time.as_secs_f64())
                ));
            }
            if let Some((k, s)) = d.prune_b.last() {
                parts.push(format!("prune-B K={k} {}", sig(s.objective)));
            }
            if let Some((k, s)) = d.prune_a.last() {
                parts.push(format!("prune-A K={k} {}", sig(s.objective)));
            }
            if let Some(s) = &d.multistart {
                parts.push(format!("continuous multi-start {}", sig(s.objective)));
            }
            t.push(vec![
                format!(
                    "Figs. 7–8: J of the discretised problem (H = {}, a = 0, 6 banks)",
                    d.horizon
                ),
                "pruning is much faster but loses optimality; the MINLP does not beat fmincon"
                    .into(),
                parts.join("; "),
            ]);
        }
        if let Some((r, _)) = &self.resolution {
            t.push(vec![
                format!(
                    "Beyond: closed-loop error with finer actions ({} runs)",
                    r.runs
                ),
                "proposed (finer resolution should beat local solvers), not run".into(),
                resolution_headline(r),
            ]);
        }
        t.to_markdown()
    }

    /// The whole report.
    pub fn markdown(&self, wall: Duration, files: &[PathBuf]) -> String {
        let cfg = self.cfg;
        let mut s = String::new();
        let _ = writeln!(s, "# uavtrack — the seed paper's experiments, reproduced\n");
        let _ = writeln!(
            s,
            "Generated by `uavtrack reproduce{}` with master seed {} in {:.1} s using {} worker thread{}. \
             Every number in the *This run* parts and in the tables was computed by this run; the *Seed paper* parts quote \
             the paper (Ragi & Mittelmann, *Mixed-Integer Nonlinear Programming Formulation of a UAV Path Optimization Problem*).\n",
            if cfg.quick { " --quick" } else { "" },
            cfg.seed,
            wall.as_secs_f64(),
            rayon::current_num_threads(),
            if rayon::current_num_threads() == 1 {
                ""
            } else {
                "s"
            },
        );
        if cfg.quick {
            let _ = writeln!(
                s,
                "> **Quick run**: sizes shrunk ({} initial plans, {} Monte Carlo runs × {} steps, K up to {}); \
                 run `uavtrack reproduce` for the paper's sizes.\n",
                cfg.inits,
                cfg.runs,
                cfg.steps,
                cfg.prune_ks.iter().max().unwrap_or(&0)
            );
        }
        let _ = writeln!(
            s,
            "The set-up is the `paper` preset: one UAV (start at the origin, 10 m/s, speed 5–15 m/s, |a| ≤ 5 m/s², \
             |bank| ≤ 5°, altitude 50 m) tracking one target (start (40, 40) m, velocity (1, 0.5) m/s, prior std 10 m / 2 m/s), \
             with the models of the uavtrack specification. The paper does not publish its sensor or target parameters, and used \
             MATLAB's fmincon and knitro; here the local solvers are uavtrack's own ({}). Absolute objective values are therefore \
             not expected to match the paper's; its *findings* are what is compared.\n",
            cfg.local_algorithms.join(", ")
        );
        let _ = writeln!(s, "## Summary\n\n{}", self.headline_table());
        if let Some((l, t)) = &self.local {
            self.local_sections(&mut s, l, *t);
        }
        if let Some((c, t)) = &self.closed {
            self.closed_section(&mut s, c, *t);
        }
        if let Some((d, t)) = &self.discrete {
            self.discrete_section(&mut s, d, *t);
        }
        if let Some((r, t)) = &self.resolution {
            self.resolution_section(&mut s, r, *t);
        }
        let _ = writeln!(s, "## Method notes\n");
        let _ = writeln!(
            s,
            "- Objective: J = Σ_{{k=1..H}} tr(P_k), the sum of the posterior covariance traces along the nominal belief (units m² for \
             the position and m²/s² for the velocity terms).\n\
             - Closed loop: at each step the planner solves the NBO problem from the current belief and UAV state, warm-started with \
             the previous plan shifted by one step; the first control is applied. The true target starts at a draw from the prior, \
             moves with process noise; the UAV measures it with noise R(true position); the Kalman filter updates with R at the \
             predicted position. A run's metric is the mean over its steps 1..N of the target-location error |G(χ_k − ξ_k)|.\n\
             - Seeds: run r of a Monte Carlo study uses the generator seeded with master ⊕ splitmix64(r), independent of the \
             number of threads; all planners see the same truth and noise draws in run r, so their runs can be compared in pairs.\n\
             - Times are wall-clock times of single solves (minimum of {} repetitions for the open-loop discrete experiments) on \
             this machine; closed-loop planning times are per step, with the Monte Carlo runs in parallel.\n\
             - A solve \"hits\" the best known objective when its J is within {} % of the smallest J found in that experiment.\n",
            cfg.timing_repeats,
            HIT_TOLERANCE * 100.0
        );
        let _ = writeln!(s, "## Files\n");
        for f in files {
            let _ = writeln!(s, "- [`{0}`]({0})", f.display());
        }
        s
    }

    fn local_sections(&self, s: &mut String, l: &LocalResult, took: Duration) {
        let _ = writeln!(
            s,
            "## Figs. 1–2 — local solvers from random initial plans (H = 10)\n"
        );
        let _ = writeln!(
            s,
            "**Seed paper.** From 50 random initial plans (one UAV, one target, H = 10, a_max = 5, φ_max = 5), knitro \
             outperforms fmincon \"by a clear margin\", suggesting fmincon does not reach the global optimum; knitro with \
             multi-start (n_MS = 10) is best (Figs. 1–2).\n"
        );
        missing_note(s, &l.missing);
        let mut t = Table::new(&[
            "method",
            "median J",
            "best J",
            "worst J",
            "hits of best known",
            "median time",
        ]);
        for m in &l.methods {
            let js: Vec<f64> = m.solves.iter().map(|x| x.objective).collect();
            let st = Stats::of(&js);
            let hits = js
                .iter()
                .filter(|j| **j <= l.best_known * (1.0 + HIT_TOLERANCE))
                .count();
            let times: Vec<f64> = m.solves.iter().map(|x| x.time.as_secs_f64()).collect();
            t.push(vec![
                m.label.clone(),
                sig(st.median),
                sig(st.min),
                sig(st.max),
                format!("{hits} / {}", js.len()),
                secs(median(&times)),
            ]);
        }
        let _ = writeln!(
            s,
            "**This run** ({} initial plans drawn uniformly from the control box; best known J = {}; {:.1} s):\n\n{}",
            self.cfg.inits,
            sig(l.best_known),
            took.as_secs_f64(),
            t.to_markdown()
        );
        // Computed verdict: rank the local algorithms by median J.
        let means: Vec<(String, f64)> = l
            .methods
            .iter()
            .map(|m| {
                (
                    m.label.clone(),
                    Stats::of(&m.solves.iter().map(|x| x.objective).collect::<Vec<_>>()).mean,
                )
            })
            .collect();
        if means.len() >= 2 {
            let nl = l.algorithms.len().min(means.len());
            let locals = &means[..nl];
            let hits = |m: &super::local::Method| {
                m.solves
                    .iter()
                    .filter(|x| x.objective <= l.best_known * (1.0 + HIT_TOLERANCE))
                    .count()
            };
            if let (Some(best), Some(worst)) = (
                locals.iter().min_by(|a, b| a.1.total_cmp(&b.1)),
                locals.iter().max_by(|a, b| a.1.total_cmp(&b.1)),
            ) {
                let ratio = worst.1 / best.1;
                let worst_local = l.methods[..nl]
                    .iter()
                    .flat_map(|m| m.solves.iter().map(|x| x.objective))
                    .fold(f64::NEG_INFINITY, f64::max);
                if ratio >= 1.2 {
                    let _ = write!(
                        s,
                        "The local algorithms differ as the paper's two solvers do: the mean final objective of {} is {} \
                         against {} for {} ({ratio:.1}× higher).",
                        best.0,
                        sig(best.1),
                        sig(worst.1),
                        worst.0,
                    );
                } else {
                    let _ = write!(
                        s,
                        "The local algorithms end close to each other — mean {} for {} against {} for {} ({:.1} % \
                         higher) — a much smaller gap than the paper's (fmincon 95 against knitro 18.07, Table I): in \
                         this scenario every local optimum found lies within {:.1} % of the best known objective.",
                        sig(best.1),
                        best.0,
                        sig(worst.1),
                        worst.0,
                        100.0 * (ratio - 1.0),
                        100.0 * (worst_local / l.best_known - 1.0)
                    );
                }
            }
            let per_alg: Vec<String> = l.methods[..nl]
                .iter()
                .map(|m| format!("{} {} of {}", m.label, hits(m), m.solves.len()))
                .collect();
            let _ = write!(
                s,
                " Solves reaching the best known objective: {}",
                per_alg.join(", ")
            );
            if l.methods.len() > nl {
                let m = &l.methods[l.methods.len() - 1];
                let _ = write!(s, "; {} {} of {}", m.label, hits(m), m.solves.len());
            }
            s.push_str(".\n\n");
        }
        img(
            s,
            "fig1_objective_vs_init",
            "fig1_objective_vs_init",
            "Fig. 1 — final objective vs initialisation index",
        );
        img(
            s,
            "fig2_objective_comparison",
            "fig2_objective_comparison",
            "Fig. 2 — final objectives, sorted, per method",
        );

        let _ = writeln!(s, "## Fig. 3 — execution time\n");
        let _ = writeln!(
            s,
            "**Seed paper.** knitro with multi-start \"may seem computationally more demanding\" than fmincon; run in \
             parallel its cost is almost the same (Fig. 3, §IV).\n"
        );
        let tm: Vec<(String, f64)> = l
            .methods
            .iter()
            .map(|m| {
                (
                    m.label.clone(),
                    median(
                        &m.solves
                            .iter()
                            .map(|x| x.time.as_secs_f64())
                            .collect::<Vec<_>>(),
                    ),
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "**This run.** Median wall-clock time per solve: {}.{}\n",
            tm.iter()
                .map(|(n, t)| format!("{n} {}", secs(*t)))
                .collect::<Vec<_>>()
                .join(", "),
            if tm.len() > l.algorithms.len() && !l.algorithms.is_empty() {
                let ms = tm[tm.len() - 1].1;
                let loc = tm[0].1;
                format!(
                    " The multi-start ({} starts) costs {:.1}× the first local algorithm's time.",
                    l.starts,
                    ms / loc
                )
            } else {
                String::new()
            }
        );
        img(
            s,
            "fig3_execution_time",
            "fig3_execution_time",
            "Fig. 3 — execution time per solve",
        );

        let _ = writeln!(s, "## Table I — final objective vs number of starts\n");
        let _ = writeln!(
            s,
            "**Seed paper.** fmincon 95; knitro with n_MS = 1: 18.07, n_MS = 3: 15.08, n_MS = 5, 10, 20: 12.2 — the objective \
             saturates for n_MS ≥ 5, suggesting the global optimum is found with 5 starts.\n"
        );
        let paper = |n: usize| match n {
            1 => "18.07",
            3 => "15.08",
            5 | 10 | 20 => "12.2",
            _ => "–",
        };
        let mut t = Table::new(&[
            "solver",
            "paper J",
            "J (repetition 0)",
            "mean J",
            "worst J",
            "hits of best known",
            "mean time",
        ]);
        for (a, z) in &l.zero_start {
            t.push(vec![
                format!("local ({a}), zero initial plan"),
                "95 (fmincon)".into(),
                sig(z.objective),
                sig(z.objective),
                sig(z.objective),
                if z.objective <= l.best_known * (1.0 + HIT_TOLERANCE) {
                    "1 / 1".into()
                } else {
                    "0 / 1".into()
                },
                secs(z.time.as_secs_f64()),
            ]);
        }
        for r in &l.table {
            t.push(vec![
                format!("multi-start n = {}", r.starts),
                paper(r.starts).into(),
                sig(r.first),
                sig(r.mean),
                sig(r.worst),
                format!(
                    "{} / {}",
                    (r.hit_rate * l.repeats as f64).round() as usize,
                    l.repeats
                ),
                secs(r.mean_time.as_secs_f64()),
            ]);
        }
        let _ = writeln!(
            s,
            "**This run** ({} repetitions per row: repetition r starts from random plan r, the multi-start adding n − 1 \
             random starts of its own; best known J = {}):\n\n{}",
            l.repeats,
            sig(l.best_known),
            t.to_markdown()
        );
        // Saturation: the smallest n from which every row hits the best
        // known objective in every repetition.
        let sat = (0..l.table.len())
            .find(|&i| l.table[i..].iter().all(|r| r.hit_rate >= 1.0))
            .map(|i| l.table[i].starts);
        if let (Some(first), Some(last)) = (l.table.first(), l.table.last()) {
            let trend = format!(
                "The mean J is {} with n = {} and {} with n = {}; the worst repetition {} and {}.",
                sig(first.mean),
                first.starts,
                sig(last.mean),
                last.starts,
                sig(first.worst),
                sig(last.worst)
            );
            let _ = writeln!(
                s,
                "{} {trend}\n",
                match sat {
                    Some(n) => format!(
                        "The objective saturates: from n = {n} starts on, every repetition reaches the best known \
                         objective (the paper: n = 5)."
                    ),
                    None =>
                        "No number of starts reaches the best known objective in every repetition."
                            .into(),
                }
            );
        }
        img(
            s,
            "table1_starts",
            "table1_starts",
            "Table I — objective vs number of starts",
        );
    }

    fn closed_section(&self, s: &mut String, c: &ClosedResult, took: Duration) {
        let _ = writeln!(
            s,
            "## Figs. 4–5 — receding-horizon closed loop (H = {})\n",
            c.horizon
        );
        let _ = writeln!(
            s,
            "**Seed paper.** A UAV tracks one target with receding-horizon control (H = 6): Fig. 4 shows the trajectories \
             with fmincon and knitro; over a 100-run Monte Carlo simulation the CDF of the average target-location error shows \
             that \"knitro has a statistical edge over fmincon\" (Fig. 5).\n"
        );
        missing_note(s, &c.missing);
        if !c.fig4.is_empty() {
            let parts: Vec<String> = c
                .fig4
                .iter()
                .map(|(l, r)| {
                    format!(
                        "{l}: mean error {} m, {} per step",
                        fixed(r.mean_error(), 2),
                        secs(r.mean_plan_time().as_secs_f64())
                    )
                })
                .collect();
            let _ = writeln!(
                s,
                "**This run — Fig. 4** (run 0, {} steps): {}.\n",
                c.steps,
                parts.join("; ")
            );
            img(
                s,
                "fig4_trajectories",
                "fig4_trajectories",
                "Fig. 4 — UAV trajectories and the true target path",
            );
        }
        let mut t = Table::new(&[
            "planner",
            "mean error",
            "median",
            "10 %",
            "90 %",
            "planning time / step",
            "study time",
        ]);
        for st in &c.studies {
            let x = st.stats();
            t.push(vec![
                st.label.clone(),
                format!("{} m", fixed(x.mean, 3)),
                format!("{} m", fixed(x.median, 3)),
                format!("{} m", fixed(x.p10, 3)),
                format!("{} m", fixed(x.p90, 3)),
                secs(st.result.mean_plan_time().as_secs_f64()),
                secs(st.result.wall_time.as_secs_f64()),
            ]);
        }
        let _ = writeln!(
            s,
            "**This run — Fig. 5** ({} runs × {} steps per planner, runs in parallel; {:.1} s):\n\n{}",
            c.runs,
            c.steps,
            took.as_secs_f64(),
            t.to_markdown()
        );
        let mut lines = Vec::new();
        let ms = c.study("multistart");
        if let Some(ms) = ms {
            for lo in c.studies.iter().filter(|x| x.config.solver == "local") {
                let (w, n) = paired_wins(ms, lo);
                lines.push(format!(
                    "Multi-start's mean error ({} m) is {} {}'s ({} m), and lower in {w} of {n} paired runs (same truth \
                     and noise).",
                    fixed(ms.stats().mean, 3),
                    compare(ms.stats().mean, lo.stats().mean),
                    lo.label,
                    fixed(lo.stats().mean, 3)
                ));
            }
            for d in c
                .studies
                .iter()
                .filter(|x| x.config.solver == "tree" || x.config.solver == "hybrid")
            {
                lines.push(format!(
                    "{} has a mean error of {} m, {} multi-start's.",
                    d.label,
                    fixed(d.stats().mean, 3),
                    compare(d.stats().mean, ms.stats().mean)
                ));
            }
        }
        if !lines.is_empty() {
            let _ = writeln!(s, "{}\n", lines.join(" "));
        }
        img(
            s,
            "fig5_monte_carlo_cdf",
            "fig5_monte_carlo_runs",
            "Fig. 5 — CDF of the runs' mean target-location error",
        );
    }

    fn discrete_section(&self, s: &mut String, d: &DiscreteResult, took: Duration) {
        let _ = writeln!(
            s,
            "## Figs. 7–8 — MINLP: full tree and pruning (H = {})\n",
            d.horizon
        );
        let _ = writeln!(
            s,
            "**Seed paper.** H = 5, acceleration fixed at 0, banks {{−5, −3, −1, 1, 3, 5}}°, solved without pruning and with \
             K = 10, 100, 300, 800. Larger K improves PrunMethod-B; for PrunMethod-A a larger K \"may not guarantee\" a better \
             objective (Fig. 7). Pruning cuts the execution time greatly at the cost of optimality (Fig. 8). fmincon still \
             outperforms the MINLP, which the paper attributes to the coarse discretisation.\n"
        );
        missing_note(s, &d.missing);
        let mut t = Table::new(&["method", "K", "J", "time", "status"]);
        if let Some(x) = &d.tree {
            t.push(vec![
                "full tree (enumeration, exact optimum)".into(),
                "–".into(),
                sig(x.objective),
                secs(x.time.as_secs_f64()),
                x.status.name().into(),
            ]);
        }
        if let Some(x) = &d.bnb {
            t.push(vec![
                "exact optimum by branch-and-bound".into(),
                "–".into(),
                sig(x.objective),
                secs(x.time.as_secs_f64()),
                x.status.name().into(),
            ]);
        }
        for (name, v) in [
            ("PrunMethod-A", &d.prune_a),
            ("PrunMethod-B (w = 0.5)", &d.prune_b),
        ] {
            for (k, x) in v {
                t.push(vec![
                    name.into(),
                    k.to_string(),
                    sig(x.objective),
                    secs(x.time.as_secs_f64()),
                    x.status.name().into(),
                ]);
            }
        }
        if let Some(x) = &d.multistart {
            t.push(vec![
                format!("continuous multi-start n = {}", self.cfg.starts),
                "–".into(),
                sig(x.objective),
                secs(x.time.as_secs_f64()),
                x.status.name().into(),
            ]);
        }
        if let Some(x) = &d.local {
            t.push(vec![
                "continuous local, zero initial plan".into(),
                "–".into(),
                sig(x.objective),
                secs(x.time.as_secs_f64()),
                x.status.name().into(),
            ]);
        }
        let _ = writeln!(
            s,
            "**This run** ({:.1} s):\n\n{}",
            took.as_secs_f64(),
            t.to_markdown()
        );
        let monotone = |v: &[(usize, super::Solve)]| {
            v.windows(2)
                .all(|w| w[1].1.objective <= w[0].1.objective * (1.0 + 1e-12))
        };
        let mut lines = Vec::new();
        if d.prune_b.len() >= 2 {
            lines.push(format!(
                "PrunMethod-B's objective {} as K grows ({} at K = {} → {} at K = {}).",
                if monotone(&d.prune_b) {
                    "never gets worse"
                } else {
                    "is not monotone"
                },
                sig(d.prune_b[0].1.objective),
                d.prune_b[0].0,
                sig(d.prune_b[d.prune_b.len() - 1].1.objective),
                d.prune_b[d.prune_b.len() - 1].0
            ));
        }
        if d.prune_a.len() >= 2 {
            lines.push(format!(
                "PrunMethod-A's {} ({} at K = {} → {} at K = {}).",
                if monotone(&d.prune_a) {
                    "never gets worse either"
                } else {
                    "is not monotone in K, as in the paper"
                },
                sig(d.prune_a[0].1.objective),
                d.prune_a[0].0,
                sig(d.prune_a[d.prune_a.len() - 1].1.objective),
                d.prune_a[d.prune_a.len() - 1].0
            ));
        }
        if let (Some(tr), Some((k, pb))) = (&d.tree, d.prune_b.first()) {
            lines.push(format!(
                "The full tree takes {} against {} for PrunMethod-B with K = {k} ({:.0}× faster), whose J is {:.1} % above the \
                 exact optimum.",
                secs(tr.time.as_secs_f64()),
                secs(pb.time.as_secs_f64()),
                tr.time.as_secs_f64() / pb.time.as_secs_f64().max(1e-12),
                100.0 * (pb.objective / tr.objective - 1.0)
            ));
        }
        if let (Some(tr), Some(ms)) = (&d.tree, &d.multistart) {
            lines.push(format!(
                "The exact optimum of the discretised problem (J = {}) is {} the continuous multi-start's J = {}{}.",
                sig(tr.objective),
                compare(tr.objective, ms.objective),
                sig(ms.objective),
                match &d.local {
                    Some(lo) => format!(" and {} the continuous local solver's J = {} from the zero plan", compare(tr.objective, lo.objective), sig(lo.objective)),
                    None => String::new(),
                }
            ));
        }
        let _ = writeln!(s, "{}\n", lines.join(" "));
        img(
            s,
            "fig7_objective",
            "fig7_fig8_tree_and_pruning",
            "Fig. 7 — final objective vs pruning size",
        );
        img(
            s,
            "fig8_time",
            "fig7_fig8_tree_and_pruning",
            "Fig. 8 — execution time vs pruning size",
        );
    }

    fn resolution_section(&self, s: &mut String, r: &ResolutionResult, took: Duration) {
        let _ = writeln!(
            s,
            "## Beyond the paper — resolution of the action set, and the speed control\n"
        );
        let _ = writeln!(
            s,
            "**Seed paper.** The MINLP \"is losing the optimality in the control space discretization step\"; \"by \
             increasing the resolution of the control space discretization\" it should find the global optimum, or at \
             least outperform the local solvers. The paper does not run this study, and its discrete experiments keep the \
             acceleration at 0 (fixed speed).\n"
        );
        missing_note(s, &r.missing);
        let mut t = Table::new(&[
            "action set",
            "actions",
            "full tree nodes",
            "exact J",
            "exact time",
            "hybrid J",
            "hybrid time",
        ]);
        for c in &r.grid {
            let exact_j = match (&c.exact, &c.exact_note) {
                (Some(x), None) => sig(x.objective),
                (Some(x), Some(n)) => format!("{} ({n})", sig(x.objective)),
                (None, Some(n)) => n.clone(),
                (None, None) => "–".into(),
            };
            t.push(vec![
                set_label(c.accels, c.banks),
                (c.accels * c.banks).to_string(),
                format!("{:.2e}", c.nodes as f64),
                exact_j,
                c.exact
                    .as_ref()
                    .map(|x| secs(x.time.as_secs_f64()))
                    .unwrap_or_else(|| "–".into()),
                c.hybrid
                    .as_ref()
                    .map(|x| sig(x.objective))
                    .unwrap_or_else(|| "–".into()),
                c.hybrid
                    .as_ref()
                    .map(|x| secs(x.time.as_secs_f64()))
                    .unwrap_or_else(|| "–".into()),
            ]);
        }
        for (name, x) in [
            (
                format!("continuous multi-start n = {}", self.cfg.starts),
                &r.multistart,
            ),
            (
                "continuous multi-start, fixed speed (a = 0)".to_string(),
                &r.multistart_fixed,
            ),
            ("continuous local, zero initial plan".to_string(), &r.local),
        ] {
            if let Some(x) = x {
                t.push(vec![
                    name,
                    "∞".into(),
                    "–".into(),
                    sig(x.objective),
                    secs(x.time.as_secs_f64()),
                    "–".into(),
                    "–".into(),
                ]);
            }
        }
        let _ = writeln!(
            s,
            "**This run — open loop** (H = {}, the problem of Figs. 7–8 from its initial state; bank levels evenly spaced \
             over ±5°, acceleration levels over ±5 m/s²; exact = branch-and-bound optimum of the discretised problem, which \
             equals the full tree's; {:.1} s for the whole study):\n\n{}",
            r.open_horizon,
            took.as_secs_f64(),
            t.to_markdown()
        );
        let mut lines = Vec::new();
        let exact_of = |m: usize| -> Vec<(usize, f64, Duration)> {
            r.grid
                .iter()
                .filter(|c| c.accels == m && c.exact_note.is_none())
                .filter_map(|c| c.exact.as_ref().map(|x| (c.banks, x.objective, x.time)))
                .collect()
        };
        let fixed_exact = exact_of(1);
        if let (Some(first), Some(last)) = (fixed_exact.first(), fixed_exact.last()) {
            lines.push(format!(
                "At fixed speed the exact discrete optimum is J = {} with {} banks and J = {} with {} banks ({} → {}){}.",
                sig(first.1),
                first.0,
                sig(last.1),
                last.0,
                secs(first.2.as_secs_f64()),
                secs(last.2.as_secs_f64()),
                match &r.multistart_fixed {
                    Some(x) => format!(
                        "; the continuous fixed-speed optimum found by multi-start is J = {} ({:+.2} %)",
                        sig(x.objective),
                        100.0 * (last.1 / x.objective - 1.0)
                    ),
                    None => String::new(),
                }
            ));
        }
        if let Some(ms) = &r.multistart {
            for &m in self.cfg.accel_levels.iter().filter(|&&m| m > 1) {
                let v = exact_of(m);
                if let Some(best) = v.iter().min_by(|a, b| a.1.total_cmp(&b.1)) {
                    lines.push(format!(
                        "With {m} acceleration levels the best exact optimum is J = {} ({} banks, {}), {:+.2} % from the \
                         continuous multi-start's J = {} ({}).",
                        sig(best.1),
                        best.0,
                        secs(best.2.as_secs_f64()),
                        100.0 * (best.1 / ms.objective - 1.0),
                        sig(ms.objective),
                        secs(ms.time.as_secs_f64())
                    ));
                }
            }
        }
        let _ = writeln!(s, "{}\n", lines.join(" "));
        img(
            s,
            "resolution_objective",
            "resolution_open_loop",
            "Resolution study — objective vs bank levels",
        );
        img(
            s,
            "resolution_time",
            "resolution_open_loop",
            "Resolution study — solve time vs bank levels",
        );

        let mut t = Table::new(&[
            "planner",
            "runs",
            "mean error",
            "median",
            "90 %",
            "planning time / step",
        ]);
        for c in &r.closed {
            let x = c.study.stats();
            t.push(vec![
                c.study.label.clone(),
                x.n.to_string(),
                format!("{} m", fixed(x.mean, 3)),
                format!("{} m", fixed(x.median, 3)),
                format!("{} m", fixed(x.p90, 3)),
                secs(c.study.result.mean_plan_time().as_secs_f64()),
            ]);
        }
        let _ = writeln!(
            s,
            "**This run — closed loop** ({} runs × {} steps per planner unless stated, H = {}, the same seeds as Fig. 5; the \
             finer sets are flown by a beam search of width {} because the exact optimum costs up to seconds per step \
             there):\n\n{}",
            r.runs,
            r.steps,
            r.closed_horizon,
            r.beam_k,
            t.to_markdown()
        );
        img(
            s,
            "resolution_closed_loop_cdf",
            "resolution_closed_loop_runs",
            "Resolution study — CDF of the runs' mean error",
        );
        let _ = writeln!(s, "**Answer.** {}\n", resolution_answer(r));
    }
}

/// The numbers the resolution verdict rests on.
struct Verdict<'r> {
    paper: Option<&'r ClosedStudy>,
    /// Fixed-speed discrete studies, coarsest and finest bank sets.
    fixed_coarse: Option<&'r ClosedStudy>,
    fixed_fine: Option<&'r ClosedStudy>,
    /// Best fixed-speed discrete study.
    fixed_best: Option<&'r ClosedStudy>,
    /// Best discrete study with acceleration levels.
    speed_best: Option<&'r ClosedStudy>,
    /// Exact studies with acceleration levels flown on fewer runs.
    speed_exact_few: Vec<&'r ClosedStudy>,
    cont: Option<&'r ClosedStudy>,
    cont_fixed: Option<&'r ClosedStudy>,
}

impl<'r> Verdict<'r> {
    fn of(r: &'r ResolutionResult) -> Self {
        // Studies over every run; the ones on fewer runs are compared on
        // their own runs only.
        let full = |c: &&ClosedStudy| c.study.result.runs.len() == r.runs;
        let discrete = |c: &&ClosedStudy| matches!(c.kind, Kind::Exact | Kind::Beam) && full(c);
        let banks = |c: &&ClosedStudy| c.set.map_or(0, |x| x.1);
        let by_err = |a: &&ClosedStudy, b: &&ClosedStudy| a.error().total_cmp(&b.error());
        let fixed: Vec<&ClosedStudy> = r
            .closed
            .iter()
            .filter(discrete)
            .filter(|c| c.fixed_speed())
            .collect();
        let speed: Vec<&ClosedStudy> = r
            .closed
            .iter()
            .filter(discrete)
            .filter(|c| !c.fixed_speed())
            .collect();
        Self {
            paper: r.closed.iter().find(|c| c.kind == Kind::PaperPruned),
            fixed_coarse: fixed.iter().copied().min_by_key(banks),
            fixed_fine: fixed.iter().copied().max_by_key(banks),
            fixed_best: fixed.iter().copied().min_by(by_err),
            speed_best: speed.iter().copied().min_by(by_err),
            speed_exact_few: r
                .closed
                .iter()
                .filter(|c| c.kind == Kind::Exact && !c.fixed_speed() && !full(c))
                .collect(),
            cont: r.closed.iter().find(|c| c.kind == Kind::Continuous),
            cont_fixed: r
                .closed
                .iter()
                .find(|c| c.kind == Kind::ContinuousFixedSpeed),
        }
    }
}

/// One-line summary for the headline table.
fn resolution_headline(r: &ResolutionResult) -> String {
    let v = Verdict::of(r);
    let mut parts = Vec::new();
    let mut push = |name: &str, c: Option<&ClosedStudy>| {
        if let Some(c) = c {
            parts.push(format!("{name} {} m", fixed(c.error(), 2)));
        }
    };
    push("fixed speed: paper's prune-B K=10", v.paper);
    if let Some(c) = v.fixed_fine {
        push(
            &format!("finest banks ({})", c.set.map_or(0, |x| x.1)),
            Some(c),
        );
    }
    push("continuous", v.cont_fixed);
    push("with speed levels: best discrete", v.speed_best);
    push("continuous multi-start", v.cont);
    parts.join("; ")
}

/// The computed answer to "does a fine discretisation beat the local
/// solvers, and is it the speed control?".
fn resolution_answer(r: &ResolutionResult) -> String {
    let v = Verdict::of(r);
    let Some(cont) = v.cont else {
        return "The continuous multi-start did not run, so there is nothing to compare against."
            .into();
    };
    let e_ms = cont.error();
    let mut out = Vec::new();
    let exact_js = |m1: bool| -> Vec<f64> {
        r.grid
            .iter()
            .filter(|c| (c.accels == 1) == m1 && c.exact_note.is_none())
            .filter_map(|c| c.exact.as_ref().map(|x| x.objective))
            .collect()
    };
    let (fj, sj) = (Stats::of(&exact_js(true)), Stats::of(&exact_js(false)));
    if fj.n > 0 && sj.n > 0 {
        let range = |st: &Stats| {
            if sig(st.min) == sig(st.max) {
                format!("J = {}", sig(st.min))
            } else {
                format!("J = {} to {}", sig(st.min), sig(st.max))
            }
        };
        out.push(format!(
            "In the open loop, the exact discrete optimum at fixed speed is {} for every bank resolution tried{}, \
             while every action set with acceleration levels gives {}{}.",
            range(&fj),
            r.multistart_fixed.as_ref().map_or(String::new(), |x| format!(
                " (the continuous fixed-speed optimum: {})",
                sig(x.objective)
            )),
            range(&sj),
            r.multistart.as_ref().map_or(String::new(), |x| format!(
                " (continuous multi-start: {})",
                sig(x.objective)
            )),
        ));
    }
    if let Some(p) = v.paper {
        out.push(format!(
            "The paper's configuration (fixed speed, 6 banks, PrunMethod-B with K = 10) has a mean error of {} m against {} \
             m for the continuous multi-start.",
            fixed(p.error(), 2),
            fixed(e_ms, 2)
        ));
    }
    if let (Some(c), Some(f)) = (v.fixed_coarse, v.fixed_fine) {
        out.push(format!(
            "Refining the banks at fixed speed changes it from {} m ({}) to {} m ({}){}.",
            fixed(c.error(), 2),
            c.study.label,
            fixed(f.error(), 2),
            f.study.label,
            match v.cont_fixed {
                Some(x) => format!(
                    "; even the continuous multi-start, restricted to fixed speed, gets {} m",
                    fixed(x.error(), 2)
                ),
                None => String::new(),
            }
        ));
    }
    if let Some(b) = v.speed_best {
        let (w, n) = paired_wins(&b.study, &cont.study);
        out.push(format!(
            "With acceleration levels added, the best discrete planner ({}) gets {} m, {} the continuous multi-start's {} \
             m (lower in {w} of {n} paired runs), at {} per step against {}.",
            b.study.label,
            fixed(b.error(), 2),
            compare(b.error(), e_ms),
            fixed(e_ms, 2),
            secs(b.study.result.mean_plan_time().as_secs_f64()),
            secs(cont.study.result.mean_plan_time().as_secs_f64())
        ));
    }
    for x in &v.speed_exact_few {
        let n = x.study.result.runs.len();
        let (w, n2) = paired_wins(&x.study, &cont.study);
        out.push(format!(
            "The exact discrete optimum with acceleration levels ({}), flown on runs 0–{} only, gets {} m against {} m \
             for the continuous multi-start on the same runs (lower in {w} of {n2}), at {} per step.",
            x.study.label,
            n - 1,
            fixed(x.error(), 2),
            fixed(mean_first(&cont.study, n), 2),
            secs(x.study.result.mean_plan_time().as_secs_f64())
        ));
    }
    let fixed_best = v.fixed_best.map_or(f64::NAN, |c| c.error());
    let speed_best = v.speed_best.map_or(f64::NAN, |c| c.error());
    let fixed_cont = v.cont_fixed.map_or(f64::NAN, |c| c.error());
    if fixed_best.is_finite() && speed_best.is_finite() {
        let bank_gain = v.fixed_coarse.map_or(0.0, |c| c.error()) - fixed_best;
        let speed_gain = fixed_best - speed_best;
        let verdict = if speed_best <= 1.05 * e_ms && fixed_best > 1.2 * e_ms {
            format!(
                "So a finer bank resolution does not make the discretised planner competitive — no fixed-speed planner \
                 is{} — while adding speed levels does: the speed control, not the bank resolution, is what the paper's \
                 MINLP lacked.",
                if fixed_cont > 1.2 * e_ms {
                    ", not even a continuous one"
                } else {
                    ""
                }
            )
        } else if fixed_best <= 1.05 * e_ms {
            "So at fixed speed a fine enough bank resolution already matches the continuous solver: the bank resolution \
             explains the paper's gap."
                .to_string()
        } else {
            "So in this run neither refinement alone closes the gap to the continuous solver."
                .to_string()
        };
        out.push(format!(
            "Finer banks lowered the best fixed-speed error by {} m; speed levels lowered it by a further {} m. {verdict}",
            fixed(bank_gain, 2),
            fixed(speed_gain, 2)
        ));
    }
    out.join(" ")
}
