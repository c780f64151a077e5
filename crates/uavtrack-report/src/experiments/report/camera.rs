//! Report section "Beyond the paper: limited footprints, missed
//! detections and clutter": the `camera` closed loop with a
//! footprint-aware planner and the same planner blind to its sensing
//! limits, and the mean error on `paper` as `Pd` falls.

use super::{compare, img};
use crate::experiments::camera::{CameraResult, CameraStudy, crossing_step, paired};
use crate::sim::Stats;
use crate::table::{Table, fixed, secs};
use std::fmt::Write;
use std::time::Duration;

fn brief(s: &CameraStudy) -> String {
    format!("{}: {} m", s.view, fixed(s.stats().mean, 2))
}

/// Row of the headline table.
pub(super) fn headline(c: &CameraResult, t: &mut Table) {
    let mut parts: Vec<String> = c.studies.iter().map(brief).collect();
    if let (Some(a), Some(b)) = (c.study("aware"), c.study("blind")) {
        let (m, se) = paired(&a.result.mean_errors(), &b.result.mean_errors());
        parts.push(format!("aware − blind = {m:+.2} ± {se:.2} m"));
    }
    t.push(vec![
        format!(
            "Beyond: a forward camera (footprint, Pd < 1, clutter) on `camera`, mean target-location error, {} runs × {} steps (H = {})",
            c.runs, c.steps, c.problem.horizon
        ),
        "not studied (its sensor sees every target at every step)".into(),
        parts.join("; "),
        "– (beyond the paper)".into(),
    ]);
}

pub(super) fn section(s: &mut String, c: &CameraResult, took: Duration) {
    let p = &c.problem;
    let u = &p.uavs[0];
    let f = &u.sensor.footprint;
    let _ = writeln!(
        s,
        "## Beyond the paper: limited footprints, missed detections and clutter\n"
    );
    let _ = writeln!(
        s,
        "**Set-up.** The `camera` preset (spec §10): {} UAV(s) at {} m altitude and {}–{} m/s, each with a \
         forward-looking camera whose footprint is a {}° wedge about the heading out to {} m of ground range; a car \
         inside it is detected with probability Pd = {} per scan, and each scan holds on average {} false alarm(s) \
         uniform in the wedge. The detections carry no label: the tracker associates them by global nearest \
         neighbour inside a {} % gate. Two cars drive east on roads that cross ({}). The closed loop (H = {}, {} steps, {} Monte Carlo runs) is flown with the `{}` planner \
         (the beam search over the preset's {} actions per step, every child scored with the exact J at its own \
         heading) twice: **aware**, planning with the footprint and Pd (the planning model's expected \
         information Pd·R⁻¹ for a covered target, nothing for one outside), and **blind**, planning the same \
         problem as if the camera saw all around with Pd = 1. The truth is the same for both; run r of both \
         studies sees the same truth and noise, so the runs are compared in pairs.\n",
        p.uavs.len(),
        u.altitude,
        u.limits.speed_min,
        u.limits.speed_max,
        fixed(f.fov.to_degrees(), 0),
        f.max_range,
        u.sensor.detection_probability,
        u.sensor.clutter_rate,
        fixed(100.0 * p.tracker.gate_probability, 0),
        crossing_step(p, c.steps).map_or_else(
            || format!("not within the {} steps", c.steps),
            |k| format!("their nominal tracks cross between steps {} and {k}", k - 1)
        ),
        p.horizon,
        c.steps,
        c.runs,
        c.planner_label,
        p.discrete.as_ref().map_or(0, |d| d.len())
    );
    for (st, (label, run)) in c.studies.iter().zip(&c.trajectories) {
        let _ = writeln!(
            s,
            "**Run 0, {label}:** mean error {} m, final error {} m.\n",
            fixed(run.mean_error(), 2),
            fixed(run.final_error(), 2)
        );
        img(
            s,
            &format!("camera_trajectories_{}", st.view),
            "camera_trajectories",
            &format!(
                "Trajectories of run 0, {} planner, with the camera's footprint (shaded wedges) at a few steps",
                st.view
            ),
        );
    }
    let mut t = Table::new(&[
        "planner",
        "mean error",
        "median",
        "90 % quantile",
        "mean OSPA",
        "swap steps / run",
        "detections missed",
        "false alarms that updated a track / run",
        "planning time / step",
    ]);
    for st in &c.studies {
        let x = st.stats();
        let r = &st.result;
        t.push(vec![
            st.label.clone(),
            format!("{} m", fixed(x.mean, 3)),
            format!("{} m", fixed(x.median, 3)),
            format!("{} m", fixed(x.p90, 3)),
            format!("{} m", fixed(r.mean_ospa(), 3)),
            fixed(r.mean_swaps(), 2),
            r.mean_missed_share()
                .map_or_else(|| "–".into(), |m| format!("{} %", fixed(100.0 * m, 1))),
            fixed(r.mean_false_updates(), 2),
            secs(r.mean_plan_time().as_secs_f64()),
        ]);
    }
    let _ = writeln!(
        s,
        "**This run** ({} runs × {} steps per planner, runs in parallel; the whole section {:.1} s; OSPA of order 2 \
         with a 100 m cut-off between the tracks and the true positions, averaged over steps 1..N; a swap step is one \
         at which some track is closer to the other car than to its own; *detections missed* is the share of the \
         covered (UAV, car) pairs that went undetected):\n\n{}",
        c.runs,
        c.steps,
        took.as_secs_f64(),
        t.to_markdown()
    );
    if let (Some(a), Some(b)) = (c.study("aware"), c.study("blind")) {
        let (ea, eb) = (a.result.mean_errors(), b.result.mean_errors());
        let wins = ea.iter().zip(&eb).filter(|(x, y)| x < y).count();
        let (m, se) = paired(&ea, &eb);
        let _ = writeln!(
            s,
            "The aware planner's mean error ({} m) is {} the blind planner's ({} m), and lower in {wins} of {} \
             paired runs (aware − blind = {m:+.2} ± {se:.2} m, mean ± standard error of the paired differences).\n",
            fixed(a.stats().mean, 3),
            compare(a.stats().mean, b.stats().mean),
            fixed(b.stats().mean, 3),
            ea.len().min(eb.len())
        );
        paired_table(s, a, b);
    }
    img(
        s,
        "camera_cdf",
        "camera_monte_carlo_runs",
        "CDF of the runs' mean target-location error on camera, aware and blind planner",
    );
    img(
        s,
        "camera_ospa_cdf",
        "camera_monte_carlo_runs",
        "CDF of the runs' mean OSPA distance on camera, aware and blind planner",
    );
    let _ = writeln!(
        s,
        "Summary table: [`camera_summary.csv`](camera_summary.csv).\n"
    );
    pd_sweep(s, c);
}

/// The paired differences aware − blind of every per-run metric.
fn paired_table(s: &mut String, a: &CameraStudy, b: &CameraStudy) {
    type Metric = fn(&uavtrack::sim::RunSummary) -> Option<f64>;
    let metrics: [(&str, &str, Metric); 4] = [
        ("mean target-location error", " m", |r| Some(r.mean_error)),
        ("mean OSPA", " m", |r| Some(r.mean_ospa)),
        ("swap steps", "", |r| Some(r.swaps as f64)),
        ("detections missed (share)", "", |r| r.missed_share),
    ];
    let mut t = Table::new(&[
        "per-run metric",
        "aware",
        "blind",
        "aware − blind (mean ± s.e.)",
        "pairs",
    ]);
    for (name, unit, f) in metrics {
        let (xa, xb): (Vec<f64>, Vec<f64>) = a
            .result
            .runs
            .iter()
            .zip(&b.result.runs)
            .filter_map(|(x, y)| Some((f(x)?, f(y)?)))
            .unzip();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let (m, se) = paired(&xa, &xb);
        t.push(vec![
            name.into(),
            format!("{}{unit}", fixed(mean(&xa), 3)),
            format!("{}{unit}", fixed(mean(&xb), 3)),
            if m.is_finite() {
                format!("{m:+.3} ± {}{unit}", fixed(se, 3))
            } else {
                "–".into()
            },
            xa.len().to_string(),
        ]);
    }
    let _ = writeln!(
        s,
        "Paired differences over the runs (run r of both studies has the same truth and noise):\n\n{}",
        t.to_markdown()
    );
}

fn pd_sweep(s: &mut String, c: &CameraResult) {
    let Some(reference) = c.pd_reference() else {
        return;
    };
    let r = reference.result.mean_errors();
    let mut t = Table::new(&[
        "Pd",
        "mean error",
        "median",
        &format!("paired difference to Pd = {}", reference.pd),
        "detections missed",
        "planning time / step",
    ]);
    for l in &c.pd_levels {
        let e = l.result.mean_errors();
        let x = Stats::of(&e);
        let (d, se) = paired(&e, &r);
        t.push(vec![
            format!("{}", l.pd),
            format!("{} m", fixed(x.mean, 3)),
            format!("{} m", fixed(x.median, 3)),
            if l.pd == reference.pd {
                "–".into()
            } else {
                format!("{d:+.2} ± {se:.2} m")
            },
            l.result
                .mean_missed_share()
                .map_or_else(|| "–".into(), |m| format!("{} %", fixed(100.0 * m, 1))),
            secs(l.result.mean_plan_time().as_secs_f64()),
        ]);
    }
    let _ = writeln!(
        s,
        "**Missed detections on `paper`.** The closed loop of Figs. 4–5 (H = {}, {} steps, {} runs per level, the \
         same seeds at every level) with the exact discrete planner (`tree`, paper action set), as the sensor's \
         detection probability falls; the planner plans with the Pd of its sensor (expected information Pd·R⁻¹) and \
         the loop detects the target with probability Pd at each step (a missed step has no update). Paired \
         differences are mean ± standard error over the runs:\n\n{}",
        c.pd_horizon,
        c.steps,
        c.runs,
        t.to_markdown()
    );
    img(
        s,
        "camera_pd_sweep",
        "camera_pd_sweep",
        "Mean and median over the runs of the mean target-location error on paper against the detection probability",
    );
}
