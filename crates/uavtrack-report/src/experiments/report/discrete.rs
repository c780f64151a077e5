//! Report section of Figs. 7–8 (the MINLP: full tree and the two pruning
//! methods), with a verdict per finding of the paper.

use super::{compare, img, missing_note};
use crate::experiments::ReproduceConfig;
use crate::experiments::Solve;
use crate::experiments::discrete::{DiscreteResult, Instance};
use crate::table::{Table, secs, sig};
use std::fmt::Write;
use std::time::Duration;

/// Relative tolerance under which two objectives count as equal.
const SAME: f64 = 1e-9;

/// The verdict on one finding of the paper.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Finding {
    /// The paper's claim.
    pub claim: &'static str,
    /// What this run measured.
    pub measured: String,
    /// `yes`, `no` or a qualified answer.
    pub verdict: String,
}

fn monotone(v: &[(usize, Solve)]) -> bool {
    v.windows(2)
        .all(|w| w[1].1.objective <= w[0].1.objective * (1.0 + SAME))
}

fn series(v: &[(usize, Solve)]) -> String {
    v.iter()
        .map(|(k, s)| format!("{:.3} (K = {k})", s.objective))
        .collect::<Vec<_>>()
        .join(" → ")
}

/// The paper's four findings of §III.C, judged on one instance.
pub(super) fn findings(d: &Instance) -> Vec<Finding> {
    let mut out = Vec::new();
    let exact = d.tree.as_ref().map(|t| t.objective);
    if d.prune_b.len() >= 2 {
        let (first, last) = (&d.prune_b[0].1, &d.prune_b[d.prune_b.len() - 1].1);
        let improves = last.objective < first.objective * (1.0 - SAME);
        out.push(Finding {
            claim: "a larger K improves PrunMethod-B",
            measured: format!("PrunMethod-B: {}", series(&d.prune_b)),
            verdict: match (monotone(&d.prune_b), improves) {
                (true, true) => "yes".into(),
                (true, false) => "not shown: J is the same at every K".into(),
                (false, _) => "no: J rises with K somewhere".into(),
            },
        });
    }
    if d.prune_a.len() >= 2 {
        out.push(Finding {
            claim: "for PrunMethod-A a larger K may not give a better J",
            measured: format!("PrunMethod-A: {}", series(&d.prune_a)),
            verdict: if monotone(&d.prune_a) {
                "not shown: J never rises with K here".into()
            } else {
                "yes: J rises with K somewhere".into()
            },
        });
    }
    if let (Some(tr), Some((k, p))) = (&d.tree, d.prune_b.first().or(d.prune_a.first())) {
        let speed = tr.time.as_secs_f64() / p.time.as_secs_f64().max(1e-12);
        let loss = 100.0 * (p.objective / tr.objective - 1.0);
        out.push(Finding {
            claim: "pruning cuts the time greatly at the cost of optimality",
            measured: format!(
                "full tree {} ({} nodes) vs PrunMethod-B K = {k} {} ({} nodes): {speed:.0}× faster, J {loss:.2} % above the exact optimum",
                secs(tr.time.as_secs_f64()),
                tr.iterations,
                secs(p.time.as_secs_f64()),
                p.iterations
            ),
            verdict: match (speed >= 10.0, loss > 1e-7) {
                (true, true) => "yes".into(),
                (true, false) => "half: much faster, but no loss of optimality".into(),
                (false, true) => format!("half: J is lost, but pruning is only {speed:.0}× faster"),
                (false, false) => format!("no: pruning is only {speed:.0}× faster and loses nothing"),
            },
        });
    }
    if let (Some(ex), Some(ms)) = (exact, &d.multistart) {
        // Better by more than a solver tolerance (0.01 %).
        let better = ms.objective < ex * (1.0 - 1e-4);
        out.push(Finding {
            claim: "the continuous solver (fmincon) beats the MINLP",
            measured: format!(
                "continuous multi-start J = {:.3} vs exact discrete J = {:.3} ({} it)",
                ms.objective,
                ex,
                compare(ms.objective, ex)
            ),
            verdict: if better {
                "yes".into()
            } else if ms.objective <= ex {
                "no: the discrete optimum is within 0.01 % of the continuous one".into()
            } else {
                "no: the discrete optimum is better".into()
            },
        });
    }
    out
}

/// "3 of 4" findings reproduced, over the instance where pruning matters.
fn tally(f: &[Finding]) -> String {
    let yes = f
        .iter()
        .filter(|x| x.verdict == "yes" || x.verdict.starts_with("yes:"))
        .count();
    format!("{yes} of {} findings", f.len())
}

/// Row of the headline table: the discretised problem's objectives.
pub(super) fn headline(d: &DiscreteResult, t: &mut Table) {
    let Some(main) = d.instances.first() else {
        return;
    };
    let f = findings(main);
    let mut parts = Vec::new();
    if let Some(s) = &main.tree {
        parts.push(format!(
            "exact {} ({}, {} nodes)",
            sig(s.objective),
            secs(s.time.as_secs_f64()),
            s.iterations
        ));
    }
    if let Some((k, s)) = main.prune_b.first() {
        parts.push(format!(
            "prune-B K={k} {} ({})",
            sig(s.objective),
            secs(s.time.as_secs_f64())
        ));
    }
    if let Some((k, s)) = main.prune_b.last() {
        parts.push(format!("prune-B K={k} {}", sig(s.objective)));
    }
    if let Some(s) = &main.multistart {
        parts.push(format!("continuous multi-start {}", sig(s.objective)));
    }
    t.push(vec![
        format!(
            "Figs. 7–8: J of the discretised problem (H = {}, {})",
            d.horizon, main.label
        ),
        "pruning is much faster but loses optimality; larger K helps B, not always A; fmincon beats the MINLP".into(),
        parts.join("; "),
        format!(
            "{}: {}",
            tally(&f),
            f.iter()
                .map(|x| format!("{} — {}", x.claim, x.verdict))
                .collect::<Vec<_>>()
                .join("; ")
        ),
    ]);
}

fn instance_table(cfg: &ReproduceConfig, d: &Instance) -> Table {
    let mut t = Table::new(&[
        "method",
        "K",
        "J",
        "time (median)",
        "nodes expanded",
        "status",
    ]);
    let mut row = |name: String, k: String, x: &Solve, nodes: bool| {
        t.push(vec![
            name,
            k,
            sig(x.objective),
            secs(x.time.as_secs_f64()),
            if nodes {
                x.iterations.to_string()
            } else {
                "–".into()
            },
            x.status.name().into(),
        ]);
    };
    if let Some(x) = &d.tree {
        row(
            "full tree (enumeration, exact optimum)".into(),
            "–".into(),
            x,
            true,
        );
    }
    if let Some(x) = &d.bnb {
        row(
            "exact optimum by branch-and-bound".into(),
            "–".into(),
            x,
            true,
        );
    }
    for (name, v) in [
        ("PrunMethod-A", &d.prune_a),
        ("PrunMethod-B (w = 0.5)", &d.prune_b),
    ] {
        for (k, x) in v {
            row(name.into(), k.to_string(), x, true);
        }
    }
    if let Some(x) = &d.multistart {
        row(
            format!("continuous multi-start n = {}", cfg.starts),
            "–".into(),
            x,
            false,
        );
    }
    if let Some(x) = &d.local {
        row(
            "continuous local, zero initial plan".into(),
            "–".into(),
            x,
            false,
        );
    }
    t
}

pub(super) fn section(cfg: &ReproduceConfig, s: &mut String, d: &DiscreteResult, took: Duration) {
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
    let _ = writeln!(
        s,
        "**Two instances.** On the paper's own action set (6 banks, a = 0) the optimum is bang-bang, so greedy pruning \
         finds it at every K and the full tree is cheap: none of the pruning findings can show there. The first instance \
         below is therefore the same problem with three acceleration levels {{−5, 0, 5}} m/s² (18 actions per step), where \
         the full tree is expensive and small K loses optimality; the paper's set is kept as the second. Every time is the \
         median of {} solves; node counts are the nodes each search expanded.\n",
        d.repeats
    );
    missing_note(s, &d.missing);
    let _ = writeln!(
        s,
        "**This run** ({:.1} s for the experiment).\n",
        took.as_secs_f64()
    );
    for (i, inst) in d.instances.iter().enumerate() {
        let _ = writeln!(
            s,
            "*Instance {} — {}:*\n\n{}",
            i + 1,
            inst.label,
            instance_table(cfg, inst).to_markdown()
        );
        let f = findings(inst);
        let mut t = Table::new(&["finding of the paper", "this run", "reproduced?"]);
        for x in &f {
            t.push(vec![x.claim.into(), x.measured.clone(), x.verdict.clone()]);
        }
        let _ = writeln!(
            s,
            "Findings on instance {} ({} reproduced):\n\n{}",
            i + 1,
            tally(&f),
            t.to_markdown()
        );
        // Where the two pruning methods keep the same nodes, their curves
        // in Figs. 7–8 lie on top of each other.
        let same: Vec<String> = inst
            .prune_a
            .iter()
            .zip(&inst.prune_b)
            .filter(|((ka, a), (kb, b))| {
                ka == kb && (a.objective - b.objective).abs() <= SAME * b.objective.abs()
            })
            .map(|((k, _), _)| k.to_string())
            .collect();
        if !same.is_empty() {
            let _ = writeln!(
                s,
                "PrunMethod-A and -B return the same J at K = {} on this instance: their curves in Fig. 7 coincide there \
                 (the triangles of B drawn over the discs of A).\n",
                same.join(", ")
            );
        }
    }
    img(
        s,
        "fig7_objective",
        "fig7_fig8_tree_and_pruning",
        "Fig. 7 — final objective vs pruning size (top: 3 acceleration levels; bottom: the paper's set)",
    );
    img(
        s,
        "fig8_time",
        "fig7_fig8_tree_and_pruning",
        "Fig. 8 — median time (left) and nodes expanded (right) vs pruning size, per instance",
    );
}
