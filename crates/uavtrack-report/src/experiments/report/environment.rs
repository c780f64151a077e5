//! Report section "Beyond the paper: obstacles, occlusion and wind": the
//! `urban` closed loop with an environment-aware planner and the same
//! planner blind to the environment.

use super::{compare, img};
use crate::experiments::environment::{EnvStudy, EnvironmentResult};
use crate::table::{Table, fixed, secs};
use std::fmt::Write;
use std::time::Duration;
use uavtrack::sim::PlannerView;

/// A clearance or separation margin: in m to the centimetre, or in mm when
/// it is below a centimetre (a margin the solver keeps on purpose, which
/// `0.00 m` would hide; negative margins are breaches).
fn margin(v: Option<f64>) -> String {
    v.map_or_else(
        || "–".into(),
        |m| {
            if m.abs() < 0.01 && m != 0.0 {
                format!("{} mm", fixed(1e3 * m, 2))
            } else {
                format!("{} m", fixed(m, 2))
            }
        },
    )
}

fn brief(s: &EnvStudy, runs: usize) -> String {
    format!(
        "{}: {} m, no-fly incursions in {}/{runs} runs, separation breaches in {}/{runs}",
        s.view.name(),
        fixed(s.stats().mean, 2),
        s.incursion_runs(),
        s.breach_runs()
    )
}

/// Row of the headline table.
pub(super) fn headline(e: &EnvironmentResult, t: &mut Table) {
    let parts: Vec<String> = e.studies.iter().map(|s| brief(s, e.runs)).collect();
    t.push(vec![
        format!(
            "Beyond: obstacles, occlusion and wind on `urban`, mean target-location error, {} runs × {} steps (H = {})",
            e.runs, e.steps, e.horizon
        ),
        "not studied (the NBO papers it builds on fly in such a world)".into(),
        parts.join("; "),
    ]);
}

/// Paired runs (same truth and noise) in which `a` has the lower mean error.
fn paired_wins(a: &EnvStudy, b: &EnvStudy) -> (usize, usize) {
    let n = a.result.runs.len().min(b.result.runs.len());
    let w = (0..n)
        .filter(|&i| a.result.runs[i].mean_error < b.result.runs[i].mean_error)
        .count();
    (w, n)
}

pub(super) fn section(s: &mut String, e: &EnvironmentResult, took: Duration) {
    let env = &e.environment;
    let kind = |nf: bool, occ: bool| {
        env.obstacles
            .iter()
            .filter(|o| o.no_fly == nf && o.occludes == occ)
            .count()
    };
    let _ = writeln!(s, "## Beyond the paper: obstacles, occlusion and wind\n");
    let _ = writeln!(
        s,
        "**Set-up.** The `urban` preset: two UAVs track two ground vehicles through a town with a wind of \
         ({}, {}) m/s, {} buildings that are no-fly and block the line of sight, {} obstacle(s) that only block it \
         (a tree line, which may be overflown), {} no-fly disc(s) that block nothing (restricted airspace over a \
         park), and a minimum separation of {} m between the UAVs (spec §9). The closed loop (H = {}, {} steps, \
         {} Monte Carlo runs) is flown with the multi-start planner (n = {}) twice: **aware**, planning in the \
         scenario's environment, and **blind**, planning the same problem without wind, obstacles or separation. \
         The truth is the same for both: the UAVs drift in the wind, a UAV whose line of sight to the *true* \
         target position crosses an occluder gets no measurement (the tracker skips that update), and every step \
         records the clearance of the segments flown to the no-fly discs and the separation margin at the pair's \
         closest approach during the step (the constraints hold on the whole path, not only at the samples). Run r of both studies sees the same \
         truth and noise. Whether a planner keeps the constraints is measured here, not assumed.\n",
        env.wind.x,
        env.wind.y,
        kind(true, true),
        kind(false, true),
        kind(true, false),
        env.min_separation,
        e.horizon,
        e.steps,
        e.runs,
        e.starts
    );
    for (st, (label, run)) in e.studies.iter().zip(&e.trajectories) {
        let _ = writeln!(
            s,
            "**Run 0, {label}:** mean error {} m, smallest clearance {}, smallest separation margin {}.\n",
            fixed(run.mean_error(), 2),
            margin(run.min_clearance()),
            margin(run.min_separation_margin())
        );
        let file = format!("environment_trajectories_{}", st.view.name());
        img(
            s,
            &file,
            "environment_trajectories",
            &format!(
                "Trajectories of run 0, {} planner — filled: no-fly buildings; hatched: no-fly, view clear; outlined: blocks the view only",
                st.view.name()
            ),
        );
    }
    let mut t = Table::new(&[
        "planner",
        "mean error",
        "median",
        "runs with a no-fly incursion",
        "incursion steps",
        "runs with a separation breach",
        "breach steps",
        "min clearance",
        "min separation margin",
        "lines of sight blocked",
        "planning time / step",
    ]);
    for st in &e.studies {
        let x = st.stats();
        t.push(vec![
            st.label.clone(),
            format!("{} m", fixed(x.mean, 3)),
            format!("{} m", fixed(x.median, 3)),
            format!("{} / {}", st.incursion_runs(), x.n),
            st.incursion_steps().to_string(),
            format!("{} / {}", st.breach_runs(), x.n),
            st.breach_steps().to_string(),
            margin(st.min_clearance()),
            margin(st.min_separation_margin()),
            format!("{:.1} %", 100.0 * st.hidden_share()),
            secs(st.result.mean_plan_time().as_secs_f64()),
        ]);
    }
    let _ = writeln!(
        s,
        "**This run** ({} runs × {} steps per planner, runs in parallel; {:.1} s; min clearance and margin over \
         every step of every run, negative = inside a no-fly disc / closer than the separation):\n\n{}",
        e.runs,
        e.steps,
        took.as_secs_f64(),
        t.to_markdown()
    );
    if let (Some(a), Some(b)) = (e.study(PlannerView::Aware), e.study(PlannerView::Blind)) {
        let (w, n) = paired_wins(a, b);
        let _ = writeln!(
            s,
            "The aware planner's mean error ({} m) is {} the blind planner's ({} m), and lower in {w} of {n} paired \
             runs; the blind planner entered a no-fly disc in {} runs ({} steps) against {} ({} steps) for the aware \
             one.\n",
            fixed(a.stats().mean, 3),
            compare(a.stats().mean, b.stats().mean),
            fixed(b.stats().mean, 3),
            b.incursion_runs(),
            b.incursion_steps(),
            a.incursion_runs(),
            a.incursion_steps()
        );
    }
    img(
        s,
        "environment_cdf",
        "environment_monte_carlo_runs",
        "CDF of the runs' mean target-location error on urban, aware and blind planner",
    );
    let _ = writeln!(
        s,
        "Summary table: [`environment_summary.csv`](environment_summary.csv).\n"
    );
}

#[cfg(test)]
mod tests {
    use super::margin;

    #[test]
    fn small_margins_are_shown_in_millimetres() {
        assert_eq!(margin(Some(0.00052)), "0.52 mm");
        assert_eq!(margin(Some(-0.004)), "-4.00 mm");
        assert_eq!(margin(Some(0.0)), "0.00 m");
        assert_eq!(margin(Some(33.054)), "33.05 m");
        assert_eq!(margin(Some(-21.704)), "-21.70 m");
        assert_eq!(margin(None), "–");
    }
}
