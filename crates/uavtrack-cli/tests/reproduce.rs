//! `reproduce --quick`, `simulate` and `montecarlo` through the real
//! binary: every expected file exists and parses, the report references
//! only files that exist, Monte Carlo results do not depend on the thread
//! count, and bad input exits with status 2.

mod common;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_uavtrack"))
        .args(args)
        .output()
        .expect("binary runs")
}

/// A fresh scratch directory unique to the test ([`common::scratch`]).
fn scratch(name: &str) -> PathBuf {
    common::scratch(&format!("repro-{name}"))
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}\nstdout: {}\nstderr: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Parses a CSV file: a header and at least `min_rows` rows, all as long as
/// the header; returns the records.
fn csv_rows(path: &Path, min_rows: usize) -> (Vec<String>, Vec<csv::StringRecord>) {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let rows: Vec<csv::StringRecord> = r
        .records()
        .map(|x| x.unwrap_or_else(|e| panic!("{}: {e}", path.display())))
        .collect();
    assert!(
        rows.len() >= min_rows,
        "{}: {} rows",
        path.display(),
        rows.len()
    );
    for row in &rows {
        assert_eq!(row.len(), header.len(), "{}", path.display());
    }
    (header, rows)
}

/// A complete PNG: signature, IHDR with a non-zero size, IEND at the end.
fn check_png(path: &Path) {
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
    assert_eq!(&b[12..16], b"IHDR");
    let w = u32::from_be_bytes(b[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(b[20..24].try_into().unwrap());
    assert!(w >= 400 && h >= 300, "{}: {w}x{h}", path.display());
    assert_eq!(
        &b[b.len() - 8..b.len() - 4],
        b"IEND",
        "{} is truncated",
        path.display()
    );
}

/// A complete SVG with axis text.
fn check_svg(path: &Path) {
    let t = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(t.trim_start().starts_with("<svg"), "{}", path.display());
    assert!(
        t.trim_end().ends_with("</svg>"),
        "{} is truncated",
        path.display()
    );
    assert!(t.contains("<text"), "{} has no text", path.display());
}

/// One `<text>` element of an SVG: its attributes and its content.
struct SvgText {
    attrs: Vec<(String, String)>,
    text: String,
}

impl SvgText {
    fn attr(&self, k: &str) -> &str {
        self.attrs
            .iter()
            .find(|(a, _)| a == k)
            .map_or("", |(_, v)| v.as_str())
    }
}

/// Every `<text>` element of an SVG written by plotters.
fn svg_texts(svg: &str) -> Vec<SvgText> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(i) = rest.find("<text ") {
        rest = &rest[i + 6..];
        let end = rest.find('>').expect("tag ends");
        let tag = &rest[..end];
        let mut attrs = Vec::new();
        let mut t = tag;
        while let Some(eq) = t.find("=\"") {
            let key = t[..eq].trim().rsplit(' ').next().unwrap_or("").to_string();
            let v0 = eq + 2;
            let v1 = v0 + t[v0..].find('"').expect("attribute ends");
            attrs.push((key, t[v0..v1].to_string()));
            t = &t[v1 + 1..];
        }
        let body = &rest[end + 1..];
        let close = body.find("</text>").expect("text closes");
        out.push(SvgText {
            attrs,
            text: body[..close].trim().to_string(),
        });
        rest = &body[close..];
    }
    out
}

/// The axes of an SVG chart can be read: on every axis, no two adjacent
/// tick labels are equal and none is empty, and every axis with tick
/// labels has a description (the y descriptions are the rotated texts,
/// the x descriptions the centred texts above the bottom edge).
fn check_svg_axes(path: &Path) {
    let t = std::fs::read_to_string(path).unwrap();
    let texts = svg_texts(&t);
    let num = |s: &str| s.parse::<f64>().unwrap_or(f64::NAN);
    let mut groups: std::collections::BTreeMap<(bool, String, String), Vec<(f64, String)>> =
        Default::default();
    for x in &texts {
        let (anchor, dy) = (x.attr("text-anchor"), x.attr("dy"));
        if !x.attr("transform").is_empty() {
            continue;
        }
        if anchor == "end" && dy == "0.5ex" {
            // A y tick label: grouped by its axis (x position, font size).
            groups
                .entry((false, x.attr("x").into(), x.attr("font-size").into()))
                .or_default()
                .push((num(x.attr("y")), x.text.clone()));
        } else if anchor == "middle" && dy == "0.76em" {
            // An x tick label (or a title: a group of its own).
            groups
                .entry((true, x.attr("y").into(), x.attr("font-size").into()))
                .or_default()
                .push((num(x.attr("x")), x.text.clone()));
        }
    }
    let (mut x_axes, mut y_axes) = (0, 0);
    for ((is_x, _, _), mut labels) in groups {
        if labels.len() < 2 {
            continue;
        }
        labels.sort_by(|a, b| a.0.total_cmp(&b.0));
        // Panels stacked (or side by side) put their labels on one line:
        // a new axis starts where the values stop running the axis' way
        // (x: growing to the right; y: shrinking downwards).
        let mut axes = 1;
        for w in labels.windows(2) {
            let (a, b) = (num(&w[0].1), num(&w[1].1));
            if (is_x && b < a) || (!is_x && b > a) {
                axes += 1;
                continue;
            }
            assert!(
                !w[0].1.is_empty() && w[0].1 != w[1].1,
                "{}: adjacent {} tick labels {:?} and {:?}",
                path.display(),
                if is_x { "x" } else { "y" },
                w[0].1,
                w[1].1
            );
        }
        if is_x {
            x_axes += axes;
        } else {
            y_axes += axes;
        }
    }
    let y_desc = texts
        .iter()
        .filter(|x| x.attr("transform").starts_with("rotate(270") && !x.text.is_empty())
        .count();
    let x_desc = texts
        .iter()
        .filter(|x| {
            x.attr("text-anchor") == "middle" && x.attr("dy") == "-0.5ex" && !x.text.is_empty()
        })
        .count();
    assert!(
        y_axes >= 1 && y_desc >= y_axes,
        "{}: {y_axes} y axes with tick labels, {y_desc} y axis descriptions",
        path.display()
    );
    assert!(
        x_desc >= 1 && x_desc >= y_axes,
        "{}: {x_axes} x axes with tick labels, {x_desc} x axis descriptions",
        path.display()
    );
}

fn check_chart(dir: &Path, name: &str) {
    check_png(&dir.join(format!("{name}.png")));
    check_svg(&dir.join(format!("{name}.svg")));
}

#[test]
fn quick_reproduce_writes_every_file_and_a_consistent_report() {
    let dir = scratch("quick");
    let o = run(&[
        "reproduce",
        "--quick",
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
    ]);
    ok(&o);
    // Every experiment: CSV + PNG + SVG.
    for name in [
        "fig1_objective_vs_init",
        "fig2_objective_comparison",
        "fig3_execution_time",
        "table1_starts",
        "fig4_trajectories",
    ] {
        csv_rows(&dir.join(format!("{name}.csv")), 3);
        check_chart(&dir, name);
    }
    for name in ["fig5_monte_carlo_cdf", "fig7_objective", "fig8_time"] {
        check_chart(&dir, name);
    }
    let (_, fig5) = csv_rows(&dir.join("fig5_monte_carlo_runs.csv"), 6);
    let (h5, _) = csv_rows(&dir.join("fig5_summary.csv"), 2);
    assert!(h5.contains(&"mean_error_m".to_string()));
    let planners: std::collections::BTreeSet<&str> =
        fig5.iter().map(|r| r.get(0).unwrap()).collect();
    assert!(
        planners.len() >= 2,
        "Fig. 5 compares planners: {planners:?}"
    );
    for r in &fig5 {
        let e: f64 = r.get(3).unwrap().parse().unwrap();
        assert!(e.is_finite() && e > 0.0);
    }
    // Figs. 7–8: the tree, both pruning methods and the continuous reference.
    let (_, d) = csv_rows(&dir.join("fig7_fig8_tree_and_pruning.csv"), 4);
    let methods: Vec<&str> = d.iter().map(|r| r.get(0).unwrap()).collect();
    for m in ["tree", "prune-a", "prune-b", "multistart (continuous)"] {
        assert!(
            methods.contains(&m),
            "{m} missing from Figs. 7-8: {methods:?}"
        );
    }
    // Resolution study.
    csv_rows(&dir.join("resolution_open_loop.csv"), 3);
    csv_rows(&dir.join("resolution_closed_loop_runs.csv"), 4);
    csv_rows(&dir.join("resolution_closed_loop_summary.csv"), 3);
    for name in [
        "resolution_objective",
        "resolution_time",
        "resolution_closed_loop_cdf",
    ] {
        check_chart(&dir, name);
    }
    // Environment on `urban`: aware and blind planner, per-run counts.
    let (hs, sum) = csv_rows(&dir.join("environment_summary.csv"), 2);
    for col in [
        "runs_with_incursion",
        "min_clearance_m",
        "min_separation_margin_m",
    ] {
        assert!(hs.contains(&col.to_string()), "{col} missing: {hs:?}");
    }
    assert!(sum.iter().any(|r| r.get(0).unwrap().ends_with("blind")));
    let (hr, runs) = csv_rows(&dir.join("environment_monte_carlo_runs.csv"), 2);
    assert!(hr.contains(&"incursion_steps".to_string()));
    assert!(runs.iter().all(|r| !r.get(9).unwrap().is_empty()));
    csv_rows(&dir.join("environment_trajectories.csv"), 4);
    for name in [
        "environment_trajectories_aware",
        "environment_trajectories_blind",
        "environment_cdf",
    ] {
        check_chart(&dir, name);
    }
    // Sensing on `camera`: aware and blind planner with the footprint
    // wedges; the Pd sweep on `paper`, one row per level of the quick
    // sizes (1, 0.7, 0.5).
    let (hs, sum) = csv_rows(&dir.join("camera_summary.csv"), 2);
    for col in ["mean_error_m", "mean_ospa_m", "mean_swaps", "missed_share"] {
        assert!(hs.contains(&col.to_string()), "{col} missing: {hs:?}");
    }
    let labels: Vec<&str> = sum.iter().map(|r| r.get(0).unwrap()).collect();
    assert!(labels[0].ends_with("aware") && labels[1].ends_with("blind"));
    csv_rows(&dir.join("camera_monte_carlo_runs.csv"), 8);
    csv_rows(&dir.join("camera_trajectories.csv"), 2 * 21);
    let (hp, pd) = csv_rows(&dir.join("camera_pd_sweep.csv"), 3);
    assert_eq!(hp[0], "detection_probability");
    let levels: Vec<f64> = pd
        .iter()
        .map(|r| r.get(0).unwrap().parse().unwrap())
        .collect();
    assert_eq!(levels, [1.0, 0.7, 0.5]);
    for name in [
        "camera_trajectories_aware",
        "camera_trajectories_blind",
        "camera_cdf",
        "camera_ospa_cdf",
        "camera_pd_sweep",
    ] {
        check_chart(&dir, name);
    }
    let wedges = std::fs::read_to_string(dir.join("camera_trajectories_aware.svg")).unwrap();
    assert!(
        wedges.contains("footprint at steps 0, 15"),
        "no wedge legend"
    );
    // The report: every section, the paper's Table I numbers, links to
    // files that exist, and no experiment left out for a missing planner.
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for needle in [
        "## Summary",
        "## Figs. 1–2",
        "## Fig. 3",
        "## Table I",
        "## Figs. 4–5",
        "## Figs. 7–8",
        "## Beyond the paper",
        "## Beyond the paper: obstacles, occlusion and wind",
        "## Beyond the paper: limited footprints, missed detections and clutter",
        "**Missed detections on `paper`.**",
        "**Answer.**",
        "18.07",
        "15.08",
        "12.2",
    ] {
        assert!(report.contains(needle), "report lacks {needle:?}");
    }
    assert!(
        !report.contains("Not run:"),
        "a planner was missing:\n{report}"
    );
    assert!(
        !report.contains("NaN") && !report.contains("inf "),
        "non-finite number in the report"
    );
    let mut links = 0;
    for part in report.split("](").skip(1) {
        let target = &part[..part.find(')').unwrap()];
        assert!(
            dir.join(target).is_file(),
            "report links to missing {target}"
        );
        links += 1;
    }
    assert!(links >= 30, "only {links} links");
    // Every chart's axes are readable (tick labels, descriptions).
    let mut svgs = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "svg") {
            check_svg_axes(&p);
            svgs += 1;
        }
    }
    assert!(svgs >= 24, "only {svgs} SVG files");
    // No temporary file left behind.
    for e in std::fs::read_dir(&dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp."), "temporary file {name} left");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn svg_axis_check_catches_repeated_tick_labels_and_missing_descriptions() {
    // The check itself: a chart with a repeated y label and one with no
    // x description are refused.
    let dir = scratch("svgcheck");
    std::fs::create_dir_all(&dir).unwrap();
    let tick = |x: i32, y: i32, t: &str| {
        format!(
            "<text x=\"{x}\" y=\"{y}\" dy=\"0.5ex\" text-anchor=\"end\" font-size=\"11\">\n{t}\n</text>\n"
        )
    };
    let xtick = |x: i32, t: &str| {
        format!(
            "<text x=\"{x}\" y=\"544\" dy=\"0.76em\" text-anchor=\"middle\" font-size=\"11\">{t}</text>\n"
        )
    };
    let ydesc = "<text x=\"14\" y=\"287\" dy=\"0.76em\" text-anchor=\"middle\" font-size=\"13\" transform=\"rotate(270, 14, 287)\">J</text>\n";
    let xdesc = "<text x=\"489\" y=\"586\" dy=\"-0.5ex\" text-anchor=\"middle\" font-size=\"13\">n</text>\n";
    let good = format!(
        "<svg>{}{}{}{}{ydesc}{xdesc}</svg>",
        tick(82, 100, "214.6"),
        tick(82, 200, "214.5"),
        xtick(100, "1"),
        xtick(200, "3")
    );
    let p = dir.join("good.svg");
    std::fs::write(&p, &good).unwrap();
    check_svg_axes(&p);
    for bad in [
        good.replace("214.5", "214.6"),
        good.replace(xdesc, ""),
        good.replace(ydesc, ""),
        good.replace(">3<", ">1<"),
    ] {
        let p = dir.join("bad.svg");
        std::fs::write(&p, &bad).unwrap();
        let r = std::panic::catch_unwind(|| check_svg_axes(&p));
        assert!(r.is_err(), "accepted:\n{bad}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn simulate_writes_a_step_table_and_a_trajectory_plot() {
    let dir = scratch("simulate");
    let o = run(&[
        "simulate",
        "--horizon",
        "4",
        "--solver",
        "local",
        "--steps",
        "12",
        "--json",
        "--out",
        dir.to_str().unwrap(),
    ]);
    ok(&o);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["steps"], 12);
    let (header, rows) = csv_rows(&dir.join("steps.csv"), 13);
    assert_eq!(rows.len(), 13, "initial state + 12 steps");
    for col in [
        "target0_truth_x_m",
        "target0_est_x_m",
        "target0_cov_trace",
        "uav0_x_m",
        "uav0_bank_deg",
        "plan_time_s",
    ] {
        assert!(header.iter().any(|h| h == col), "missing column {col}");
    }
    // The mean error of the summary is the mean of the per-step errors.
    let idx = header.iter().position(|h| h == "mean_error_m").unwrap();
    let errs: Vec<f64> = rows[1..]
        .iter()
        .map(|r| r.get(idx).unwrap().parse().unwrap())
        .collect();
    let mean = errs.iter().sum::<f64>() / errs.len() as f64;
    assert!((mean - v["mean_error_m"].as_f64().unwrap()).abs() < 1e-9);
    check_chart(&dir, "trajectory");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn monte_carlo_is_identical_with_one_or_two_threads() {
    let mut outs = Vec::new();
    for threads in ["1", "2"] {
        let dir = scratch(&format!("mc{threads}"));
        let o = run(&[
            "--threads",
            threads,
            "montecarlo",
            "--horizon",
            "4",
            "--solvers",
            "local,multistart",
            "--starts",
            "3",
            "--runs",
            "6",
            "--steps",
            "10",
            "--quiet",
            "--out",
            dir.to_str().unwrap(),
        ]);
        ok(&o);
        let (_, rows) = csv_rows(&dir.join("runs.csv"), 12);
        // planner, run, seed, mean_error_m, final_error_m, mean_cov_trace
        let key: Vec<Vec<String>> = rows
            .iter()
            .map(|r| (0..6).map(|i| r.get(i).unwrap().to_string()).collect())
            .collect();
        outs.push(key);
        check_chart(&dir, "cdf");
        std::fs::remove_dir_all(&dir).unwrap();
    }
    assert_eq!(outs[0], outs[1]);
}

#[test]
fn bad_input_exits_with_status_2() {
    let dir = scratch("bad");
    let d = dir.to_str().unwrap();
    for args in [
        vec!["simulate", "--steps", "0", "--out", d],
        vec!["simulate", "--solver", "nope", "--out", d],
        vec!["montecarlo", "--runs", "0", "--out", d],
        vec!["montecarlo", "--solvers", "local,nope", "--out", d],
        vec!["reproduce", "--only", "nope", "--out", d],
        vec!["reproduce", "--quick", "--steps", "0", "--out", d],
    ] {
        let o = run(&args);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(!o.stderr.is_empty());
    }
    // Nothing was written for bad input.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    std::fs::remove_dir_all(&dir).unwrap();
}
