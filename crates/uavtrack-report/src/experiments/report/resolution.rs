//! Report section of the resolution study (beyond the paper: finer action
//! sets and the speed control, open and closed loop) and its computed
//! verdict.

use super::{compare, diff_text, img, mean_first, missing_note, paired_wins};
use crate::experiments::ReproduceConfig;
use crate::experiments::resolution::{ClosedStudy, Kind, ResolutionResult, set_label};
use crate::sim::Stats;
use crate::table::{Table, fixed, secs, sig};
use std::fmt::Write;
use std::time::Duration;

/// Row of the headline table: the closed-loop errors the verdict rests on.
pub(super) fn headline(r: &ResolutionResult, t: &mut Table) {
    let v = Verdict::of(r);
    let verdict = match (v.fixed_best, v.speed_best, v.cont) {
        (Some(f), Some(b), Some(c))
            if f.error() > 1.05 * c.error() && b.error() <= 1.05 * c.error() =>
        {
            "no for finer banks alone; yes once speed levels are added".to_string()
        }
        (Some(f), _, Some(c)) if f.error() <= 1.05 * c.error() => {
            "yes: finer banks match the continuous solver".into()
        }
        (Some(_), Some(_), Some(_)) => "no: neither refinement closes the gap".into(),
        _ => "–".into(),
    };
    t.push(vec![
        format!(
            "Beyond: closed-loop error with finer actions ({} runs)",
            r.runs
        ),
        "proposed (finer resolution should beat local solvers), not run".into(),
        resolution_headline(r),
        verdict,
    ]);
    // The exact discrete optimum with speed levels against the continuous
    // multi-start, on the runs it was flown.
    if let Some(cont) = v.cont {
        for x in &v.speed_exact_few {
            let (w, n) = paired_wins(&x.study, &cont.study);
            let nr = x.study.result.runs.len();
            t.push(vec![
                format!(
                    "Beyond: {} against the continuous multi-start, closed loop (runs 0–{})",
                    x.study.label,
                    nr.saturating_sub(1)
                ),
                "the MINLP loses to fmincon (Figs. 7–8)".into(),
                format!(
                    "mean error {} m against {} m; lower in {w} of {n} paired runs",
                    fixed(x.error(), 2),
                    fixed(mean_first(&cont.study, nr), 2)
                ),
                if 2 * w > n {
                    format!("no: with three acceleration levels the exact tree beats the continuous multi-start in {w} of {n} runs")
                } else {
                    format!("yes: the continuous multi-start is as good or better in {} of {n} runs", n - w)
                },
            ]);
        }
    }
}

pub(super) fn section(cfg: &ReproduceConfig, s: &mut String, r: &ResolutionResult, took: Duration) {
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
            format!("continuous multi-start n = {}", cfg.starts),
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
        // Banks of the continuous fixed-speed optimum on the bounds.
        let on_bounds = r.multistart_fixed.as_ref().map(|x| {
            let banks: Vec<f64> = x.plan.controls.iter().flatten().map(|c| c.bank).collect();
            let bmax = banks.iter().map(|b| b.abs()).fold(0.0, f64::max);
            let at = banks
                .iter()
                .filter(|b| (b.abs() - 5f64.to_radians()).abs() <= 1e-6 * bmax.max(1e-12))
                .count();
            (at, banks.len())
        });
        if let (true, Some((at, n)), Some(cont)) =
            (sig(first.1) == sig(last.1), on_bounds, &r.multistart_fixed)
        {
            lines.push(format!(
                "J does not change with the bank resolution on this preset because its fixed-speed optimum lies on the \
                 bounds: {at} of the {n} banks of the continuous fixed-speed optimum are at ±5° (bang-bang), and ±5° is a \
                 level of every set tried (the levels span ±bank_max end to end), so the coarsest set already holds that \
                 plan up to the banks off the bounds, which change J by {:.3} % (exact discrete J with {} banks against the \
                 continuous fixed-speed J); the finer levels in between add nothing the optimum uses.",
                100.0 * (first.1 / cont.objective - 1.0),
                first.0
            ));
        }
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
        for &m in cfg.accel_levels.iter().filter(|&&m| m > 1) {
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
             m (lower in {w} of {n} paired runs; {}), at {} per step against {}.",
            b.study.label,
            fixed(b.error(), 2),
            compare(b.error(), e_ms),
            fixed(e_ms, 2),
            diff_text(&b.study, &cont.study),
            secs(b.study.result.mean_plan_time().as_secs_f64()),
            secs(cont.study.result.mean_plan_time().as_secs_f64())
        ));
    }
    for x in &v.speed_exact_few {
        let n = x.study.result.runs.len();
        let (w, n2) = paired_wins(&x.study, &cont.study);
        out.push(format!(
            "The exact discrete optimum with acceleration levels ({}), flown on runs 0–{} only, gets {} m against {} m \
             for the continuous multi-start on the same runs (lower in {w} of {n2}; {}), at {} per step.",
            x.study.label,
            n - 1,
            fixed(x.error(), 2),
            fixed(mean_first(&cont.study, n), 2),
            diff_text(&x.study, &cont.study),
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
