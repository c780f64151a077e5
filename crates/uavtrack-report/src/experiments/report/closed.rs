//! Report section of Figs. 4–5 (the receding-horizon closed loop and its
//! Monte Carlo CDF).

use super::{compare, img, missing_note, paired_wins};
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
    t.push(vec![
        format!(
            "Fig. 5: mean target-location error, {} runs × {} steps (H = {})",
            c.runs, c.steps, c.horizon
        ),
        "knitro has a statistical edge over fmincon".into(),
        parts.join("; "),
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
