//! Report section of Figs. 4–5 (the receding-horizon closed loop and its
//! Monte Carlo CDF).

use super::{compare, diff_text, img, missing_note, paired_wins, significantly_lower};
use crate::experiments::closed::ClosedResult;
use crate::table::{Table, fixed, secs};
use std::fmt::Write;
use std::time::Duration;

/// Row of the headline table: mean target-location error per planner.
pub(super) fn headline(c: &ClosedResult, t: &mut Table) {
    let parts: Vec<String> = c
        .studies
        .iter()
        .map(|s| format!("{} {} m", s.label, fixed(s.stats().mean, 2)))
        .collect();
    let verdict = match (c.study("local"), c.study("multistart")) {
        (Some(lo), Some(ms)) => format!(
            "{}: {}",
            if significantly_lower(ms, lo) {
                "yes"
            } else {
                "not significant"
            },
            diff_text(ms, lo)
        ),
        _ => "–".into(),
    };
    t.push(vec![
        format!(
            "Fig. 5: mean target-location error, {} runs × {} steps (H = {})",
            c.runs, c.steps, c.horizon
        ),
        "knitro has a statistical edge over fmincon".into(),
        parts.join("; "),
        verdict,
    ]);
}

pub(super) fn section(s: &mut String, c: &ClosedResult, took: Duration) {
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
            "**This run — Fig. 4** (run 0, {} steps): {}. The true target does not follow the nominal track (from \
             (40, 40) m at (1, 0.5) m/s): its start is drawn from the prior (std 10 m, 2 m/s), and its motion model is a random \
             walk in velocity (white acceleration noise of intensity q = {} m²/s³), so each step adds an independent random \
             velocity change and the path drifts and curves, differently in every run. \
             Left: the UAV paths (circle: start; diamonds: every {} steps; square: end), the true target path (black) and \
             each planner's estimated track (dotted) with its 2σ position ellipses; right: the target-location error and \
             tr P against time.\n",
            c.steps,
            parts.join("; "),
            c.process_noise,
            crate::experiments::closed::FIG4_MARK_EVERY
        );
        img(
            s,
            "fig4_trajectories",
            "fig4_trajectories",
            "Fig. 4 — UAV trajectories, true and estimated target track with 2σ ellipses; error and tr P against time",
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
                    "Multi-start's mean error ({} m) is {} {}'s ({} m), lower in {w} of {n} paired runs (same truth \
                     and noise); paired difference {}, {}.",
                    fixed(ms.stats().mean, 3),
                    compare(ms.stats().mean, lo.stats().mean),
                    lo.label,
                    fixed(lo.stats().mean, 3),
                    diff_text(ms, lo),
                    if significantly_lower(ms, lo) {
                        "more than two standard errors below zero"
                    } else {
                        "within two standard errors of zero"
                    }
                ));
        }
        for d in c
            .studies
            .iter()
            .filter(|x| x.config.solver == "tree" || x.config.solver == "hybrid")
        {
            lines.push(format!(
                "{} has a mean error of {} m, {} multi-start's ({}).",
                d.label,
                fixed(d.stats().mean, 3),
                compare(d.stats().mean, ms.stats().mean),
                diff_text(d, ms)
            ));
        }
    }
    // Studies whose runs end with the same errors draw one curve.
    for (i, a) in c.studies.iter().enumerate() {
        if let Some(b) = c.studies[..i].iter().find(|b| {
            let (x, y) = (a.result.mean_errors(), b.result.mean_errors());
            x.len() == y.len()
                && x.iter()
                    .zip(&y)
                    .all(|(p, q)| (p - q).abs() <= 1e-9 * q.abs().max(1.0))
        }) {
            lines.push(format!(
                "{} and {} end every run with the same error: their curves coincide in Fig. 5.",
                b.label, a.label
            ));
        }
    }
    if !lines.is_empty() {
        let _ = writeln!(s, "{}\n", lines.join(" "));
    }
    let _ = writeln!(
        s,
        "In Fig. 5 the paper's pair — the first local planner (fmincon's stand-in) and the multi-start (knitro with \
         multi-start) — is drawn thick; the other planners are thin extras. Differences are given as mean ± standard error \
         of the paired per-run differences.\n"
    );
    img(
        s,
        "fig5_monte_carlo_cdf",
        "fig5_monte_carlo_runs",
        "Fig. 5 — CDF of the runs' mean target-location error",
    );
}
