//! Report sections of Figs. 1–3 and Table I (local solvers, multi-start,
//! objective against the number of starts).

use super::{img, median, missing_note};
use crate::experiments::ReproduceConfig;
use crate::experiments::local::{HIT_TOLERANCE, LocalResult};
use crate::sim::Stats;
use crate::table::{Table, secs, sig};
use std::fmt::Write;
use std::time::Duration;

/// Table I of the seed paper: the final objective of knitro with `n_MS`
/// starts, `(n_MS, J)`, as printed there (the figures are quoted text, kept
/// as the paper prints them).
pub(super) const PAPER_TABLE_I: &[(usize, &str)] = &[
    (1, "18.07"),
    (3, "15.08"),
    (5, "12.2"),
    (10, "12.2"),
    (20, "12.2"),
];

/// fmincon's final objective in the seed paper's Table I.
pub(super) const PAPER_FMINCON: &str = "95";

/// The paper's Table I objective with `n` starts, `–` if it has no such row.
fn paper_j(n: usize) -> &'static str {
    PAPER_TABLE_I
        .iter()
        .find(|(k, _)| *k == n)
        .map_or("–", |(_, j)| j)
}

/// The paper's Table I as a sentence: `fmincon 95; knitro with n_MS = 1:
/// 18.07, …, n_MS = 5, 10, 20: 12.2` (rows with equal J grouped).
fn paper_table_sentence() -> String {
    let mut groups: Vec<(Vec<String>, &str)> = Vec::new();
    for (n, j) in PAPER_TABLE_I {
        match groups.last_mut() {
            Some((ns, last)) if last == j => ns.push(n.to_string()),
            _ => groups.push((vec![n.to_string()], j)),
        }
    }
    let rows: Vec<String> = groups
        .iter()
        .map(|(ns, j)| format!("n_MS = {}: {j}", ns.join(", ")))
        .collect();
    format!("fmincon {PAPER_FMINCON}; knitro with {}", rows.join(", "))
}

/// Row of the headline table: mean final objectives of Figs. 1–2 and the
/// Table I comparison.
pub(super) fn headline(cfg: &ReproduceConfig, l: &LocalResult, t: &mut Table) {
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
                    cfg.inits
                ),
                "knitro clearly below fmincon; multi-start (n = 10) lowest".into(),
                parts.join("; "),
            ]);
    if !l.table.is_empty() {
        let ns: Vec<String> = l.table.iter().map(|r| r.starts.to_string()).collect();
        let pv: Vec<String> = l
            .table
            .iter()
            .map(|r| paper_j(r.starts).to_string())
            .collect();
        let ours: Vec<String> = l.table.iter().map(|r| sig(r.mean)).collect();
        t.push(vec![
            format!("Table I: J vs starts n = {}", ns.join(" / ")),
            format!("{} (fmincon {PAPER_FMINCON})", pv.join(" / ")),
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

pub(super) fn sections(cfg: &ReproduceConfig, s: &mut String, l: &LocalResult, took: Duration) {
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
        cfg.inits,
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
        let hits = |m: &crate::experiments::local::Method| {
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
                         higher) — a much smaller gap than the paper's (fmincon {PAPER_FMINCON} against knitro {}, Table I): in \
                         this scenario every local optimum found lies within {:.1} % of the best known objective.",
                    sig(best.1),
                    best.0,
                    sig(worst.1),
                    worst.0,
                    100.0 * (ratio - 1.0),
                    paper_j(1),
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
        "**Seed paper.** {} — the objective saturates for n_MS ≥ 5, suggesting the global optimum is found with 5 \
             starts.\n",
        paper_table_sentence()
    );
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
            format!("{PAPER_FMINCON} (fmincon)"),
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
            paper_j(r.starts).into(),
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
                None => "No number of starts reaches the best known objective in every repetition."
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
