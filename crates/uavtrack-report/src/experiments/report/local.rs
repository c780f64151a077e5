//! Report sections of Figs. 1–3 and Table I (local solvers, multi-start,
//! objective against the number of starts), on `paper` and on `paper-hard`.

use super::{hits_ci, img, median, missing_note};
use crate::experiments::ReproduceConfig;
use crate::experiments::local::{HIT_TOLERANCE, LocalResult, PresetResult, file_suffix};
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

/// Rows of the headline table: mean final objectives of Figs. 1–2 and the
/// Table I comparison on `paper`, and the spread of the local optima on the
/// other presets.
pub(super) fn headline(cfg: &ReproduceConfig, l: &LocalResult, t: &mut Table) {
    for (i, p) in l.presets.iter().enumerate() {
        if i == 0 {
            headline_paper(cfg, p, t);
        } else {
            headline_spread(cfg, p, t);
        }
    }
}

/// The spread of the local optima of one preset (headline row).
fn headline_spread(cfg: &ReproduceConfig, l: &PresetResult, t: &mut Table) {
    let optima = l.optima();
    let (Some(best), Some(worst)) = (optima.first(), optima.last()) else {
        return;
    };
    let ms = l.table.last().map_or(String::new(), |r| {
        format!(
            "; multi-start n = {}: mean {}, {} repetitions at the best",
            r.starts,
            sig(r.mean),
            hits_ci((r.hit_rate * l.repeats as f64).round() as usize, l.repeats)
        )
    });
    t.push(vec![
        format!(
            "`{}`: local optima of {} random initial plans (H = {})",
            l.preset,
            cfg.inits,
            crate::experiments::local::HORIZON
        ),
        format!(
            "far apart (fmincon {PAPER_FMINCON} against knitro {})",
            paper_j(5)
        ),
        format!(
            "{} distinct final J from {} to {} ({:.1} % apart), {} of {} solves at the best{ms}",
            optima.len(),
            sig(best.objective),
            sig(worst.objective),
            100.0 * (worst.objective / best.objective - 1.0),
            best.count,
            optima.iter().map(|o| o.count).sum::<usize>()
        ),
        if worst.objective > 1.2 * best.objective {
            format!(
                "yes: local optima up to {:.0} % apart",
                100.0 * (worst.objective / best.objective - 1.0)
            )
        } else {
            "no: the local optima lie close together".into()
        },
    ]);
}

fn headline_paper(cfg: &ReproduceConfig, l: &PresetResult, t: &mut Table) {
    let mut parts = Vec::new();
    for m in &l.methods {
        let js: Vec<f64> = m.solves.iter().map(|s| s.objective).collect();
        let hits = js
            .iter()
            .filter(|j| **j <= l.best_known * (1.0 + HIT_TOLERANCE))
            .count();
        parts.push(format!(
            "{} {} ({})",
            m.label,
            sig(Stats::of(&js).mean),
            hits_ci(hits, js.len())
        ));
    }
    let means: Vec<f64> = l
        .methods
        .iter()
        .map(|m| Stats::of(&m.solves.iter().map(|s| s.objective).collect::<Vec<_>>()).mean)
        .collect();
    let nl = l.algorithms.len().min(means.len());
    let (lo, hi) = (
        means[..nl].iter().copied().fold(f64::INFINITY, f64::min),
        means[..nl]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max),
    );
    let ms_lowest = means.len() > nl && means[nl..].iter().all(|m| *m <= lo);
    let verdict = match (ms_lowest, hi >= 1.2 * lo) {
        (true, true) => "yes".to_string(),
        (true, false) => format!(
            "partly: multi-start lowest, but the local solvers end within {:.1} % of each other (the paper: {PAPER_FMINCON} against {})",
            100.0 * (hi / lo - 1.0),
            paper_j(1)
        ),
        (false, true) => {
            "partly: the local solvers differ clearly, but multi-start is not lowest".into()
        }
        (false, false) => "no".into(),
    };
    t.push(vec![
                format!(
                    "Figs. 1–2: mean final J over {} random initial plans (H = 10; in brackets: solves reaching the best known J, 95 % Wilson interval)",
                    cfg.inits
                ),
                "knitro clearly below fmincon; multi-start (n = 10) lowest".into(),
                parts.join("; "),
                verdict,
            ]);
    if !l.table.is_empty() {
        let ns: Vec<String> = l.table.iter().map(|r| r.starts.to_string()).collect();
        let pv: Vec<String> = l
            .table
            .iter()
            .map(|r| paper_j(r.starts).to_string())
            .collect();
        let ours: Vec<String> = l.table.iter().map(|r| sig(r.mean)).collect();
        let verdict = match saturation(l) {
            Some(n) if n == l.table[0].starts => format!(
                "partly: saturated already at n = {n} (the paper: n = 5; no gain from more starts to show)"
            ),
            Some(n) => format!("yes: saturates from n = {n} (the paper: n = 5)"),
            None => "no: no n reaches the best known J in every repetition".into(),
        };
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
            verdict,
        ]);
    }
}

/// The smallest n from which every row of Table I hits the best known
/// objective in every repetition.
fn saturation(l: &PresetResult) -> Option<usize> {
    (0..l.table.len())
        .find(|&i| l.table[i..].iter().all(|r| r.hit_rate >= 1.0))
        .map(|i| l.table[i].starts)
}

pub(super) fn sections(cfg: &ReproduceConfig, s: &mut String, l: &LocalResult, _took: Duration) {
    for (i, p) in l.presets.iter().enumerate() {
        sections_preset(cfg, s, p, i == 0);
    }
}

/// The sections of one preset; `paper` is the seed's set-up (with Fig. 3),
/// the others get their own titles, the table of local optima and no
/// Fig. 3 (its times are the same solves').
fn sections_preset(cfg: &ReproduceConfig, s: &mut String, l: &PresetResult, paper: bool) {
    let took = l.time;
    let sfx = file_suffix(&l.preset);
    let file = |stem: &str| format!("{stem}{sfx}");
    let on = if paper {
        String::new()
    } else {
        format!(" on `{}`", l.preset)
    };
    let _ = writeln!(
        s,
        "## Figs. 1–2{on} — local solvers from random initial plans (H = 10)\n"
    );
    if paper {
        let _ = writeln!(
            s,
            "**Seed paper.** From 50 random initial plans (one UAV, one target, H = 10, a_max = 5, φ_max = 5), knitro \
                 outperforms fmincon \"by a clear margin\", suggesting fmincon does not reach the global optimum; knitro with \
                 multi-start (n_MS = 10) is best (Figs. 1–2).\n"
        );
    } else {
        let _ = writeln!(
            s,
            "**The preset.** `{}` is the seed's single UAV and target set up so that the local optima lie far apart, \
                 as the paper's did (fmincon {PAPER_FMINCON} against knitro {}): the target starts behind the UAV, at \
                 (−60, 10) m, and the bank limit is 30°, so the UAV may turn either way or loop. Which of its optima is \
                 global is the question of the section *Global optimality* below.\n",
            l.preset,
            paper_j(5)
        );
    }
    missing_note(s, &l.missing);
    let mut t = Table::new(&[
        "method",
        "median J",
        "best J",
        "worst J",
        "hits of best known (95 % Wilson CI)",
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
            hits_ci(hits, js.len()),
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
            } else if !paper {
                let _ = write!(
                    s,
                    "The mean final objective is {} for {} against {} for {} ({:.1} % higher); the local optima \
                         found lie up to {:.1} % above the best known objective (the table below).",
                    sig(best.1),
                    best.0,
                    sig(worst.1),
                    worst.0,
                    100.0 * (ratio - 1.0),
                    100.0 * (worst_local / l.best_known - 1.0)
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
    if !paper {
        optima_table(s, l);
    }
    img(
        s,
        &file("fig1_objective_vs_init"),
        &file("fig1_objective_vs_init"),
        &format!("Fig. 1{on} — final objective vs initialisation index"),
    );
    img(
        s,
        &file("fig2_objective_comparison"),
        &file("fig2_objective_comparison"),
        &format!("Fig. 2{on} — final objectives, sorted, per method"),
    );
    if paper {
        fig3_section(s, l);
    }
    table1_section(s, l, &on, &file("table1_starts"));
}

/// How far apart the local optima lie: every distinct final objective of
/// Figs. 1–2 (grouped within the hit tolerance), with its share of solves.
fn optima_table(s: &mut String, l: &PresetResult) {
    let optima = l.optima();
    let Some(best) = optima.first().map(|o| o.objective) else {
        return;
    };
    let total: usize = optima.iter().map(|o| o.count).sum();
    let mut t = Table::new(&[
        "local optimum",
        "J",
        "above the best",
        "solves ending there",
    ]);
    const SHOWN: usize = 12;
    for (i, o) in optima.iter().enumerate().take(SHOWN) {
        t.push(vec![
            (i + 1).to_string(),
            sig(o.objective),
            format!("{:.1} %", 100.0 * (o.objective / best - 1.0)),
            format!("{} / {total}", o.count),
        ]);
    }
    if optima.len() > SHOWN {
        let rest = &optima[SHOWN..];
        let worst = rest[rest.len() - 1].objective;
        t.push(vec![
            format!("{}–{}", SHOWN + 1, optima.len()),
            format!("{} – {}", sig(rest[0].objective), sig(worst)),
            format!(
                "{:.1} – {:.1} %",
                100.0 * (rest[0].objective / best - 1.0),
                100.0 * (worst / best - 1.0)
            ),
            format!("{} / {total}", rest.iter().map(|o| o.count).sum::<usize>()),
        ]);
    }
    let worst = optima[optima.len() - 1].objective;
    let _ = writeln!(
        s,
        "**How far apart the local optima lie.** The {total} final objectives above (every method, every initial plan), \
         grouped within {} % of each other: {} distinct local optima from {} to {} ({:.1} % apart).\n\n{}",
        HIT_TOLERANCE * 100.0,
        optima.len(),
        sig(best),
        sig(worst),
        100.0 * (worst / best - 1.0),
        t.to_markdown()
    );
}

fn fig3_section(s: &mut String, l: &PresetResult) {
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
}

fn table1_section(s: &mut String, l: &PresetResult, on: &str, file: &str) {
    let _ = writeln!(s, "## Table I{on} — final objective vs number of starts\n");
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
        "hits of best known (95 % Wilson CI)",
        "mean time",
    ]);
    // The fmincon analogue: one local solve from each random plan of
    // Figs. 1–2 (the paper's fmincon row, from its random initial plans).
    for m in l.methods.iter().take(l.algorithms.len()) {
        let js: Vec<f64> = m.solves.iter().map(|x| x.objective).collect();
        let st = Stats::of(&js);
        let hits = js
            .iter()
            .filter(|j| **j <= l.best_known * (1.0 + HIT_TOLERANCE))
            .count();
        let mt =
            m.solves.iter().map(|x| x.time.as_secs_f64()).sum::<f64>() / js.len().max(1) as f64;
        t.push(vec![
            format!("{}, one random start ({} plans)", m.label, js.len()),
            format!("{PAPER_FMINCON} (fmincon)"),
            sig(js[0]),
            sig(st.mean),
            sig(st.max),
            hits_ci(hits, js.len()),
            secs(mt),
        ]);
    }
    for (a, z) in &l.zero_start {
        t.push(vec![
            format!("local ({a}), zero initial plan"),
            "–".into(),
            sig(z.objective),
            sig(z.objective),
            sig(z.objective),
            hits_ci(
                usize::from(z.objective <= l.best_known * (1.0 + HIT_TOLERANCE)),
                1,
            ),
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
            hits_ci((r.hit_rate * l.repeats as f64).round() as usize, l.repeats),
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
    let sat = saturation(l);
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
        file,
        file,
        &format!("Table I{on} — objective vs number of starts"),
    );
}
