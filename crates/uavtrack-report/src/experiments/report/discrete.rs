//! Report section of Figs. 7–8 (the MINLP: full tree and the two pruning
//! methods).

use super::{compare, img, missing_note};
use crate::experiments::ReproduceConfig;
use crate::experiments::discrete::DiscreteResult;
use crate::table::{Table, secs, sig};
use std::fmt::Write;
use std::time::Duration;

/// Row of the headline table: the discretised problem's objectives.
pub(super) fn headline(d: &DiscreteResult, t: &mut Table) {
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
        "pruning is much faster but loses optimality; the MINLP does not beat fmincon".into(),
        parts.join("; "),
    ]);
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
            format!("continuous multi-start n = {}", cfg.starts),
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
    let monotone = |v: &[(usize, crate::experiments::Solve)]| {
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
