//! Report section "Global optimality": the certified lower bound of the
//! continuous problem against the multi-start (Table I with a certificate).

use super::img;
use crate::experiments::global::GlobalResult;
use crate::table::{Table, secs, sig};
use std::fmt::Write;
use std::time::Duration;

/// Row of the headline table.
pub(super) fn headline(g: &GlobalResult, t: &mut Table) {
    let certified: Vec<String> = g
        .rows
        .iter()
        .filter(|r| r.gap <= g.gap_target)
        .map(|r| format!("{} H = {}", r.preset, r.horizon))
        .collect();
    let worst = g.rows.iter().map(|r| r.gap).fold(0.0, f64::max);
    t.push(vec![
        "Global optimality of the continuous problem (paper, paper-hard)".into(),
        "the aim of the paper; no certificate in it".into(),
        format!(
            "certified to {:.0e}: {}; largest gap reached {:.2e}",
            g.gap_target,
            if certified.is_empty() {
                "none".to_string()
            } else {
                certified.join(", ")
            },
            worst
        ),
        "– (beyond the paper)".into(),
    ]);
}

pub(super) fn section(s: &mut String, g: &GlobalResult, took: Duration) {
    let _ = writeln!(s, "## Global optimality (`--solver global`)\n");
    let _ = writeln!(
        s,
        "The seed paper asks for the global optimum of the continuous NBO problem but can only compare local \
         solvers. Here a spatial branch-and-bound over the controls proves a lower bound on J over every plan \
         within the bounds (valid in floating point), with a time limit of {} per horizon on `paper` (H ≥ {}) and \
         {} on `paper-hard` and at the horizons it certifies (H ≤ {}), and a gap target of {:.0e}. The search's incumbent (its best plan) is seeded by a multi-start of the local solver at the \
         root (as many starts as the multi-start of Figs. 1–3), the zero plan and a beam search of the discrete tree, and \
         improved by local solves in the boxes it splits; it is *certified* only where the status is `optimal`, otherwise it \
         is just the best plan found (the *incumbent*). A multi-start *reaches* the optimum (or the incumbent) when its J is at \
         most the solver's J; its proven gap is (J − lower bound) / J. The gap plot's time axis is logarithmic.\n",
        secs(g.time_limit.as_secs_f64()),
        crate::experiments::global::CERTIFIED_HORIZON + 1,
        secs(g.hard_time_limit.as_secs_f64()),
        crate::experiments::global::CERTIFIED_HORIZON,
        g.gap_target
    );
    let mut header = vec![
        "preset".to_string(),
        "H".into(),
        "lower bound".into(),
        "J (certified, or incumbent if not optimal)".into(),
        "gap".into(),
        "status".into(),
        "time".into(),
    ];
    if let Some(r) = g.rows.first() {
        for m in &r.multistarts {
            header.push(format!("multi-start({})", m.starts));
        }
    }
    let mut t = Table::new(&header);
    for r in &g.rows {
        let mut row = vec![
            format!("`{}`", r.preset),
            r.horizon.to_string(),
            sig(r.lower_bound),
            if r.status == "optimal" {
                format!("{} certified", sig(r.objective))
            } else {
                format!("{} incumbent (not certified)", sig(r.objective))
            },
            format!("{:.2e}", r.gap),
            r.status.to_string(),
            secs(r.time.as_secs_f64()),
        ];
        for m in &r.multistarts {
            let optimal = r.status == "optimal";
            row.push(format!(
                "{} ({}; gap ≤ {:.1e})",
                sig(m.objective),
                match (m.reaches, optimal) {
                    (true, true) => "reaches the optimum",
                    (true, false) => "reaches the incumbent",
                    (false, _) => "short",
                },
                m.proven_gap
            ));
        }
        t.push(row);
    }
    s.push_str(&t.to_markdown());
    s.push('\n');
    img(
        s,
        "global_gap_vs_time",
        "global_optimality",
        "Certified gap against time, one curve per horizon",
    );
    let _ = writeln!(
        s,
        "Where the status is `optimal`, the certified J is the global optimum within the gap, so a multi-start \
         marked *reaches the optimum* found the global optimum; where it is not, *reaches the incumbent* says only that it is as good as the best plan found. Where it is `time_limit` or `node_limit` (the memory guard), the bound proves how far from \
         optimal any plan can be at most. (Experiment time {}.)\n",
        secs(took.as_secs_f64())
    );
    hard_verdict(s, g);
}

/// Which optimum of `paper-hard` is global, from its rows: a certified
/// horizon names the global optimum; an uncertified one bounds how far the
/// best plan found, and every multi-start's, can be from it.
fn hard_verdict(s: &mut String, g: &GlobalResult) {
    let rows: Vec<_> = g.rows.iter().filter(|r| r.preset == "paper-hard").collect();
    if rows.is_empty() {
        return;
    }
    let _ = write!(
        s,
        "**Which optimum is global on `paper-hard`.** Its local optima lie far apart (section *Figs. 1–2 on \
         `paper-hard`*)."
    );
    for r in rows {
        let reach: Vec<String> = r
            .multistarts
            .iter()
            .map(|m| {
                format!(
                    "n = {} {}",
                    m.starts,
                    if m.reaches {
                        "reaches it".to_string()
                    } else {
                        format!(
                            "ends at {} ({:.1} % above)",
                            sig(m.objective),
                            100.0 * (m.objective / r.objective - 1.0)
                        )
                    }
                )
            })
            .collect();
        if r.gap <= g.gap_target {
            let _ = write!(
                s,
                " At H = {} (a shorter horizon than the H = 10 of Figs. 1–2) the certificate proves the plan found, \
                 J = {:.4}, globally optimal within {:.1e} (lower bound {:.4}, {} boxes, {}): at this horizon the \
                 local optima at that J are the global one and every local optimum above {:.4} is not. Multi-start: {}.",
                r.horizon,
                r.objective,
                r.gap,
                r.lower_bound,
                r.nodes,
                secs(r.time.as_secs_f64()),
                r.objective * (1.0 + g.gap_target),
                reach.join(", ")
            );
        } else {
            let _ = write!(
                s,
                " At H = {} the search stops at its limit ({}, {} boxes, status `{}`) with the lower bound {:.4} and the \
                 incumbent {:.4} (gap {:.1} %): no plan has J below {:.4}, so the best plan found is within {:.1} % of \
                 the global optimum and every local optimum more than {:.1} % above the lower bound is not global; \
                 whether a better optimum lies below the incumbent the bound does not yet decide. Multi-start: {}.",
                r.horizon,
                secs(r.time.as_secs_f64()),
                r.nodes,
                r.status,
                r.lower_bound,
                r.objective,
                100.0 * r.gap,
                r.lower_bound,
                100.0 * r.gap,
                100.0 * (r.objective / r.lower_bound - 1.0),
                reach.join(", ")
            );
        }
    }
    s.push_str("\n\n");
}
