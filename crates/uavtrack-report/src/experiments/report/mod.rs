//! The Markdown report of a reproduction. Each section states what the
//! seed paper found (quoted numbers and claims) and what this run found
//! (numbers computed from the results passed in, never typed in).

//!
//! One file per experiment renders its headline row and its section;
//! this file assembles `report.md`:
//!
//! * `local.rs` — Figs. 1–3 and Table I;
//! * `closed.rs` — Figs. 4–5;
//! * `discrete.rs` — Figs. 7–8;
//! * `resolution.rs` — the resolution study and its verdict;
//! * `global.rs` — the certified global optimum;
//! * `environment.rs` — obstacles, occlusion and wind on `urban`;
//! * `camera.rs` — limited footprints, missed detections and clutter on
//!   `camera`, and the mean error on `paper` as `Pd` falls.

mod camera;
mod closed;
mod discrete;
mod environment;
mod global;
mod local;
mod resolution;

use super::ReproduceConfig;
use super::closed::{ClosedResult, Study};
use super::discrete::DiscreteResult;
use super::local::{HIT_TOLERANCE, LocalResult};
use super::resolution::ResolutionResult;
use crate::sim::Stats;
use crate::table::Table;
use serde::{Deserialize, Serialize};
use std::fmt::Write;
use std::path::PathBuf;
use std::time::Duration;

/// One experiment's part of the report, rendered when the experiment
/// finishes: its rows of the headline table and its section. Parts can be
/// stored and reused by a resumed reproduction (`reproduce --resume`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Part {
    /// Experiment name (one of [`super::EXPERIMENTS`]).
    pub experiment: String,
    /// Rows of the headline table.
    pub headline: Vec<Vec<String>>,
    /// The Markdown section(s).
    pub section: String,
}

/// The report being assembled, one [`Part`] per experiment in run order.
pub struct Report<'a> {
    cfg: &'a ReproduceConfig,
    /// The rendered experiments.
    pub parts: Vec<Part>,
}

/// Columns of the headline table.
const HEADLINE: [&str; 4] = ["Experiment", "Seed paper", "This run", "Reproduced?"];

/// Wilson score interval (95 %) of `k` successes in `n` trials, as
/// fractions `(low, high)`.
pub(super) fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (k, n) = (k as f64, n as f64);
    let z = 1.959_963_984_540_054_f64;
    let p = k / n;
    let d = 1.0 + z * z / n;
    let c = (p + z * z / (2.0 * n)) / d;
    let h = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / d;
    ((c - h).max(0.0), (c + h).min(1.0))
}

/// `k / n` with its 95 % Wilson interval: `7 / 10 (40–89 %)`.
pub(super) fn hits_ci(k: usize, n: usize) -> String {
    let (lo, hi) = wilson(k, n);
    format!("{k} / {n} ({:.0}–{:.0} %)", 100.0 * lo, 100.0 * hi)
}

/// Mean and standard error of the paired differences `a[i] − b[i]` of the
/// runs' mean errors (the first `min(len)` runs, same seeds).
pub(super) fn paired_diff(a: &Study, b: &Study) -> (f64, f64, usize) {
    let n = a.result.runs.len().min(b.result.runs.len());
    let d: Vec<f64> = (0..n)
        .map(|i| a.result.runs[i].mean_error - b.result.runs[i].mean_error)
        .collect();
    mean_se(&d)
}

/// Mean, standard error and size of a sample.
pub(super) fn mean_se(d: &[f64]) -> (f64, f64, usize) {
    let n = d.len();
    if n == 0 {
        return (f64::NAN, f64::NAN, 0);
    }
    let m = d.iter().sum::<f64>() / n as f64;
    let var = if n > 1 {
        d.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1) as f64
    } else {
        f64::NAN
    };
    (m, (var / n as f64).sqrt(), n)
}

/// `a − b = 0.92 ± 0.15 m` (mean ± standard error of paired differences).
pub(super) fn diff_text(a: &Study, b: &Study) -> String {
    let (m, se, n) = paired_diff(a, b);
    format!(
        "{} − {} = {:+.2} ± {:.2} m ({n} paired runs)",
        a.label, b.label, m, se
    )
}

/// Whether the paired difference `a − b` is below zero by more than two
/// standard errors.
pub(super) fn significantly_lower(a: &Study, b: &Study) -> bool {
    let (m, se, n) = paired_diff(a, b);
    n >= 2 && m < 0.0 && m.abs() > 2.0 * se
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

/// The glossary of solver names, at the top of the report.
fn glossary(cfg: &ReproduceConfig) -> String {
    let mut t = Table::new(&["name in this report", "what it is", "stands in for"]);
    let rows: [(&str, String, &str); 9] = [
        (
            "local (box)",
            "one local solve from one initial plan: quasi-Newton directly on the control box with the clamped (non-smooth) speed model, the naive formulation".into(),
            "fmincon (the paper's weaker local solver)",
        ),
        (
            "local (pqn)",
            "one local solve: active-set projected quasi-Newton on the speeds parametrisation, the speed limits exact (the default)".into(),
            "knitro (one start)",
        ),
        (
            "local (panoc)",
            "one local solve: OpEn's PANOC on the speeds parametrisation, with the exact speed-tube projection".into(),
            "knitro (one start), a second algorithm",
        ),
        (
            "multi-start n = N",
            format!(
                "the best of N local solves ({}) from random initial plans (the first from the given plan)",
                cfg.algorithm
            ),
            "knitro with multi-start (n_MS = N)",
        ),
        (
            "tree",
            "the exact optimum of the discretised problem (branch-and-bound over the action tree)".into(),
            "the paper's MINLP without pruning",
        ),
        (
            "full tree",
            "the same optimum by enumerating every node".into(),
            "the paper's MINLP without pruning",
        ),
        (
            "prune-a / prune-b (K)",
            "PrunMethod-A / PrunMethod-B of the paper: keep K nodes per depth".into(),
            "the paper's pruned MINLP",
        ),
        (
            "hybrid",
            "the L (default 5) best leaves of the exact discrete tree search, each refined by a continuous local solve; the discrete plan is kept if no refinement beats it".into(),
            "— (beyond the paper)",
        ),
        (
            "global",
            "spatial branch-and-bound over the continuous controls with a proven lower bound; its incumbent (best plan) is seeded by a multi-start of the local solver at the root, and is certified only where the status is `optimal`".into(),
            "— (beyond the paper)",
        ),
    ];
    for (a, b, c) in rows {
        t.push(vec![format!("`{a}`"), b, c.into()]);
    }
    format!("## Glossary\n\n{}", t.to_markdown())
}

impl<'a> Report<'a> {
    /// Empty report for `cfg`.
    pub fn new(cfg: &'a ReproduceConfig) -> Self {
        Self {
            cfg,
            parts: Vec::new(),
        }
    }

    fn part(experiment: &str, t: Table, section: String) -> Part {
        Part {
            experiment: experiment.into(),
            headline: t.rows,
            section,
        }
    }

    /// Renders Figs. 1–3 and Table I (`took`: the experiment's time).
    pub fn local(&self, l: &LocalResult, took: Duration) -> Part {
        let (mut t, mut s) = (Table::new(&HEADLINE), String::new());
        local::headline(self.cfg, l, &mut t);
        local::sections(self.cfg, &mut s, l, took);
        Self::part("local", t, s)
    }

    /// Renders the global-optimality section.
    pub fn global(&self, g: &crate::experiments::global::GlobalResult, took: Duration) -> Part {
        let (mut t, mut s) = (Table::new(&HEADLINE), String::new());
        global::headline(g, &mut t);
        global::section(&mut s, g, took);
        Self::part("global", t, s)
    }

    /// Renders Figs. 4–5.
    pub fn closed(&self, c: &ClosedResult, took: Duration) -> Part {
        let (mut t, mut s) = (Table::new(&HEADLINE), String::new());
        closed::headline(c, &mut t);
        closed::section(&mut s, c, took);
        Self::part("closed", t, s)
    }

    /// Renders Figs. 7–8.
    pub fn discrete(&self, d: &DiscreteResult, took: Duration) -> Part {
        let (mut t, mut s) = (Table::new(&HEADLINE), String::new());
        discrete::headline(d, &mut t);
        discrete::section(self.cfg, &mut s, d, took);
        Self::part("discrete", t, s)
    }

    /// Renders the environment study on `urban`.
    pub fn environment(
        &self,
        e: &crate::experiments::environment::EnvironmentResult,
        took: Duration,
    ) -> Part {
        let (mut t, mut s) = (Table::new(&HEADLINE), String::new());
        environment::headline(e, &mut t);
        environment::section(&mut s, e, took);
        Self::part("environment", t, s)
    }

    /// Renders the sensing study on `camera` and the `Pd` sweep.
    pub fn camera(&self, c: &crate::experiments::camera::CameraResult, took: Duration) -> Part {
        let (mut t, mut s) = (Table::new(&HEADLINE), String::new());
        camera::headline(c, &mut t);
        camera::section(&mut s, c, took);
        Self::part("camera", t, s)
    }

    /// Renders the resolution study.
    pub fn resolution(&self, r: &ResolutionResult, took: Duration) -> Part {
        let (mut t, mut s) = (Table::new(&HEADLINE), String::new());
        resolution::headline(r, &mut t);
        resolution::section(self.cfg, &mut s, r, took);
        Self::part("resolution", t, s)
    }

    /// The headline table (paper vs this run), also the README sample.
    pub fn headline_table(&self) -> String {
        let mut t = Table::new(&HEADLINE);
        for p in &self.parts {
            for row in &p.headline {
                t.push(row.clone());
            }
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
        let _ = writeln!(s, "{}", glossary(cfg));
        let _ = writeln!(
            s,
            "## Summary\n\nThe last column says, per finding of the paper, whether this run reproduces it (the sections \
             below give the numbers).\n\n{}",
            self.headline_table()
        );
        for p in &self.parts {
            s.push_str(&p.section);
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
             - Times are wall-clock times of single solves on this machine: the median of {} repetitions in Figs. 7–8 and of {} in \
             the resolution study's open loop, the minimum of {} for the zero-plan rows of Table I, one solve elsewhere; \
             closed-loop planning times are per step, with the Monte Carlo runs in parallel.\n\
             - A solve \"hits\" the best known objective when its J is within {} % of the smallest J found in that experiment.\n",
            cfg.discrete_repeats,
            cfg.timing_repeats,
            cfg.timing_repeats,
            HIT_TOLERANCE * 100.0
        );
        let _ = writeln!(s, "## Files\n");
        for f in files {
            let _ = writeln!(s, "- [`{0}`]({0})", f.display());
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_matches_the_formula() {
        // 7 of 10: the 95 % Wilson interval is 0.3968 to 0.8922.
        let (lo, hi) = wilson(7, 10);
        assert!(
            (lo - 0.3968).abs() < 1e-4 && (hi - 0.8922).abs() < 1e-4,
            "{lo} {hi}"
        );
        assert_eq!(wilson(0, 0), (0.0, 1.0));
        let (lo, hi) = wilson(3, 3);
        assert!(lo > 0.4 && (hi - 1.0).abs() < 1e-12);
        assert_eq!(hits_ci(7, 10), "7 / 10 (40–89 %)");
    }

    #[test]
    fn mean_and_standard_error() {
        let (m, se, n) = mean_se(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!((m, n), (2.5, 4));
        assert!((se - (1.666_666_666_666_666_7f64 / 4.0).sqrt()).abs() < 1e-12);
        assert!(mean_se(&[]).0.is_nan());
    }
}
