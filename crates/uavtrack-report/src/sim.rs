//! CSV files and plots of closed-loop runs and Monte Carlo studies.

use crate::plot::{Chart, Legend, Series, Style, ecdf_steps};
use crate::table::{Table, num};
use uavtrack::sim::{MonteCarloResult, RunResult};

/// Heading in degrees, wrapped into `[0, 360)`.
fn heading_deg(rad: f64) -> f64 {
    rad.to_degrees().rem_euclid(360.0)
}

/// The columns of the sensing metrics (spec §10), last in the per-step and
/// the per-run tables: the OSPA distance (m; per run its mean over steps
/// `1..=N`), the swaps (per step 0 or 1, per run the number of steps with
/// one), the share of the covered (UAV, target) pairs whose detection was
/// missed (empty where no pair was covered, e.g. at step 0) and the number
/// of false alarms that updated a track.
pub const SENSING_COLUMNS: [&str; 4] = ["ospa_m", "swaps", "missed_share", "false_updates"];

/// The per-step table of one run: step, time, per target truth / estimate /
/// `tr(P)` / error, per UAV state and applied control, the planner's `J`,
/// status and planning time, then the constraint margins of a scenario
/// with constraints (spec §9) and the [`SENSING_COLUMNS`] (spec §10). Row 0
/// is the initial state (no decision).
pub fn run_table(run: &RunResult, dt: f64) -> Table {
    let first = &run.records[0];
    let (nt, nu) = (first.targets.len(), first.uavs.len());
    let mut header = vec!["step".to_string(), "time_s".into()];
    for i in 0..nt {
        for c in [
            "truth_x_m",
            "truth_y_m",
            "truth_vx_mps",
            "truth_vy_mps",
            "est_x_m",
            "est_y_m",
            "est_vx_mps",
            "est_vy_mps",
            "cov_trace",
            "error_m",
        ] {
            header.push(format!("target{i}_{c}"));
        }
    }
    for j in 0..nu {
        for c in [
            "x_m",
            "y_m",
            "speed_mps",
            "heading_deg",
            "accel_mps2",
            "bank_deg",
        ] {
            header.push(format!("uav{j}_{c}"));
        }
    }
    header.extend(["mean_error_m", "planned_objective", "status", "plan_time_s"].map(String::from));
    // Spec §9: only for a scenario with the constraint.
    let clearance = first.clearance.is_some();
    let separation = first.separation_margin.is_some();
    if clearance {
        header.push("clearance_m".into());
    }
    if separation {
        header.push("separation_margin_m".into());
    }
    // Spec §10: in every scenario.
    header.extend(SENSING_COLUMNS.map(String::from));
    let mut t = Table {
        header,
        rows: Vec::with_capacity(run.records.len()),
    };
    for rec in &run.records {
        let mut row = vec![rec.step.to_string(), num(rec.step as f64 * dt)];
        for tr in &rec.targets {
            row.extend(tr.truth.iter().map(|v| num(*v)));
            row.extend(tr.estimate.iter().map(|v| num(*v)));
            row.push(num(tr.cov_trace()));
            row.push(num(tr.position_error()));
        }
        for (j, u) in rec.uavs.iter().enumerate() {
            row.extend([
                num(u.x),
                num(u.y),
                num(u.speed),
                num(heading_deg(u.heading)),
            ]);
            match &rec.decision {
                Some(d) => row.extend([
                    num(d.controls[j].accel),
                    num(d.controls[j].bank.to_degrees()),
                ]),
                None => row.extend([String::new(), String::new()]),
            }
        }
        row.push(num(rec.mean_error()));
        match &rec.decision {
            Some(d) => row.extend([
                num(d.objective),
                d.status.name().to_string(),
                num(d.plan_time.as_secs_f64()),
            ]),
            None => row.extend([String::new(), String::new(), String::new()]),
        }
        if clearance {
            row.push(rec.clearance.map(num).unwrap_or_default());
        }
        if separation {
            row.push(rec.separation_margin.map(num).unwrap_or_default());
        }
        row.extend([
            num(rec.ospa),
            u8::from(rec.swap).to_string(),
            rec.scans.missed_share().map(num).unwrap_or_default(),
            rec.scans.false_updates.to_string(),
        ]);
        t.push(row);
    }
    t
}

/// Trajectory plot (the seed paper's Fig. 4): the UAV paths of each
/// labelled run and the true target paths (drawn from the first run; runs
/// with the same seed share the target truth).
pub fn trajectory_chart(title: &str, runs: &[(&str, &RunResult)]) -> Chart {
    let mut chart = Chart {
        equal_aspect: true,
        legend: Legend::Right,
        size: (1100, 800),
        ..Chart::new(title, "east x (m)", "north y (m)")
    };
    let mut color = 0;
    if let Some((_, r0)) = runs.first() {
        let nt = r0.records[0].targets.len();
        for i in 0..nt {
            let pts = r0
                .records
                .iter()
                .map(|r| (r.targets[i].truth[0], r.targets[i].truth[1]))
                .collect();
            let name = if nt == 1 {
                "target (truth)".to_string()
            } else {
                format!("target {i} (truth)")
            };
            chart
                .series
                .push(Series::new(name, pts, Style::Line).color(6));
        }
    }
    for (name, run) in runs {
        let nu = run.records[0].uavs.len();
        for j in 0..nu {
            let pts: Vec<(f64, f64)> = run
                .records
                .iter()
                .map(|r| (r.uavs[j].x, r.uavs[j].y))
                .collect();
            let label = if nu == 1 {
                format!("UAV, {name}")
            } else {
                format!("UAV {j}, {name}")
            };
            chart
                .series
                .push(Series::new(label, pts.clone(), Style::Line).color(color));
            // Start marker.
            chart
                .series
                .push(Series::new("", pts[..1].to_vec(), Style::Points).color(color));
            color += 1;
        }
    }
    chart
}

/// The per-run table of one or more Monte Carlo studies (one row per
/// planner and run).
pub fn monte_carlo_table(results: &[(&str, &MonteCarloResult)]) -> Table {
    let mut t = Table::new(&[
        "planner",
        "run",
        "seed",
        "mean_error_m",
        "final_error_m",
        "mean_cov_trace",
        "mean_plan_time_s",
        "max_plan_time_s",
        "wall_time_s",
        "min_clearance_m",
        "min_separation_margin_m",
        "ospa_m",
        "swaps",
        "missed_share",
        "false_updates",
    ]);
    for (name, mc) in results {
        for r in &mc.runs {
            t.push(vec![
                name.to_string(),
                r.run.to_string(),
                r.seed.to_string(),
                num(r.mean_error),
                num(r.final_error),
                num(r.mean_cov_trace),
                num(r.mean_plan_time.as_secs_f64()),
                num(r.max_plan_time.as_secs_f64()),
                num(r.wall_time.as_secs_f64()),
                r.min_clearance.map(num).unwrap_or_default(),
                r.min_separation_margin.map(num).unwrap_or_default(),
                num(r.mean_ospa),
                r.swaps.to_string(),
                r.missed_share.map(num).unwrap_or_default(),
                r.false_updates.to_string(),
            ]);
        }
    }
    t
}

/// CDF plot of the runs' mean target-location errors (the seed paper's
/// Fig. 5), one staircase per labelled study, each with its own colour and
/// line pattern; a study whose runs end with the same errors as an earlier
/// one says so in its legend entry.
pub fn cdf_chart(title: &str, results: &[(&str, &MonteCarloResult)]) -> Chart {
    cdf_chart_with(title, results, &[])
}

/// [`cdf_chart`] with the studies `paper` (indices) drawn thick and listed
/// first — the pair the paper compares — and the others thin, as extras.
pub fn cdf_chart_with(
    title: &str,
    results: &[(&str, &MonteCarloResult)],
    paper: &[usize],
) -> Chart {
    let mut chart = Chart {
        legend: Legend::Right,
        y_range: Some((0.0, 1.02)),
        size: (1100, 600),
        ..Chart::new(
            title,
            "mean target-location error of a run (m)",
            "empirical CDF (fraction of runs)",
        )
    };
    let order: Vec<usize> = paper
        .iter()
        .copied()
        .filter(|&i| i < results.len())
        .chain((0..results.len()).filter(|i| !paper.contains(i)))
        .collect();
    for (slot, &i) in order.iter().enumerate() {
        let (name, mc) = results[i];
        let errs = mc.mean_errors();
        let same = order[..slot].iter().map(|&j| results[j]).find(|(_, o)| {
            let e = o.mean_errors();
            e.len() == errs.len()
                && e.iter()
                    .zip(&errs)
                    .all(|(a, b)| (a - b).abs() <= 1e-9 * b.abs().max(1.0))
        });
        let mut label = name.to_string();
        if !paper.is_empty() && !paper.contains(&i) {
            label.push_str(" (extra)");
        }
        if let Some((other, _)) = same {
            label.push_str(&format!(" — same runs as {other}, curves coincide"));
        }
        let emphasis = paper.is_empty() || paper.contains(&i);
        chart.series.push(
            Series::new(label, ecdf_steps(&errs), Style::Line)
                .styled(i)
                .width(if paper.is_empty() {
                    2
                } else if emphasis {
                    3
                } else {
                    1
                }),
        );
    }
    chart
}

/// Summary statistics of a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stats {
    /// Number of finite values.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// 10 % quantile.
    pub p10: f64,
    /// 90 % quantile.
    pub p90: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

impl Stats {
    /// Statistics of the finite values of `v` (quantiles by linear
    /// interpolation between order statistics).
    pub fn of(v: &[f64]) -> Self {
        let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        s.sort_by(f64::total_cmp);
        let n = s.len();
        if n == 0 {
            return Self {
                n,
                mean: f64::NAN,
                median: f64::NAN,
                p10: f64::NAN,
                p90: f64::NAN,
                min: f64::NAN,
                max: f64::NAN,
            };
        }
        let q = |p: f64| {
            let x = p * (n - 1) as f64;
            let (i, f) = (x.floor() as usize, x - x.floor());
            if i + 1 < n {
                s[i] * (1.0 - f) + s[i + 1] * f
            } else {
                s[n - 1]
            }
        };
        Self {
            n,
            mean: s.iter().sum::<f64>() / n as f64,
            median: q(0.5),
            p10: q(0.1),
            p90: q(0.9),
            min: s[0],
            max: s[n - 1],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_of_a_small_sample() {
        let s = Stats::of(&[4.0, 1.0, 3.0, 2.0, f64::NAN]);
        assert_eq!(s.n, 4);
        assert_eq!(s.mean, 2.5);
        assert_eq!(s.median, 2.5);
        assert!((s.p10 - 1.3).abs() < 1e-12);
        assert_eq!((s.min, s.max), (1.0, 4.0));
    }
}
