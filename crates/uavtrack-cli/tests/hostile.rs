//! Valid but hostile scenarios through every solver, driving the binary.
//!
//! Targets on top of the UAV (zero ground range), UAVs at their speed
//! limits, a tiny altitude, noises from 1e-12 to 1e12, positions at 1e7 m,
//! a bank limit of 89.9°, a single action level, horizon 1. For every
//! solver each run must end with
//!
//! - exit 0, a finite objective equal to `evaluate` of the returned
//!   controls, finite controls within the bounds and a documented status;
//! - or exit 1 with a numerical error on stderr, or exit 2 naming a key;
//!
//! never a panic, an abort, a signal, `NaN` or `null` in the output.

mod common;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const SOLVERS: &[&[&str]] = &[
    &["--solver", "local"],
    &["--solver", "multistart", "--starts", "3"],
    &["--solver", "tree"],
    &["--solver", "prune-a", "--k", "4"],
    &["--solver", "prune-b", "--k", "4"],
    &["--solver", "beam", "--k", "4"],
    &["--solver", "hybrid", "--seeds", "2"],
];

const STATUSES: &[&str] = &[
    "converged",
    "iteration_limit",
    "time_limit",
    "numerical_trouble",
    "optimal",
    "heuristic",
    "stalled",
    "resolution_limit",
];

/// A fresh scratch directory unique to the test ([`common::scratch`]).
fn scratch(name: &str) -> PathBuf {
    common::scratch(&format!("hostile-{name}"))
}

/// The paper scenario with horizon 4 and `edits` (`from`, `to`) applied.
fn scenario(name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = uavtrack::scenario::presets::toml("paper")
        .unwrap()
        .replace("horizon = 10", "horizon = 4");
    for (from, to) in edits {
        assert!(text.contains(from), "{name}: {from:?} not in the scenario");
        text = text.replacen(from, to, 1);
    }
    let path = scratch(name).join("scenario.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_uavtrack"))
        .args(args)
        .output()
        .expect("binary runs")
}

/// Every number in `v`, with its path; `null`s are reported as failures.
fn numbers(v: &Value, path: &str, out: &mut Vec<(String, f64)>, nulls: &mut Vec<String>) {
    match v {
        Value::Number(n) => out.push((path.to_string(), n.as_f64().unwrap())),
        Value::Null => nulls.push(path.to_string()),
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                numbers(x, &format!("{path}[{i}]"), out, nulls);
            }
        }
        Value::Object(m) => {
            for (k, x) in m {
                numbers(x, &format!("{path}.{k}"), out, nulls);
            }
        }
        _ => {}
    }
}

/// Runs `plan` with `solver` on `path`; returns a description of what is
/// wrong, or `None`.
fn check(path: &Path, solver: &[&str]) -> Option<String> {
    let p = path.to_str().unwrap();
    let mut args = vec!["plan", "--scenario", p, "--json"];
    args.extend_from_slice(solver);
    let o = run(&args);
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    if stderr.contains("panicked") {
        return Some(format!("panic: {stderr}"));
    }
    match o.status.code() {
        Some(0) => {}
        Some(1) => {
            let numerical = ["finite", "numerical", "NaN"]
                .iter()
                .any(|w| stderr.contains(w));
            return (!numerical || !o.stdout.is_empty())
                .then(|| format!("exit 1 without a numerical error or with output: {stderr}"));
        }
        Some(2) => {
            return (!o.stdout.is_empty() || !stderr.contains(':'))
                .then(|| format!("exit 2 with output or without a key: {stderr}"));
        }
        other => return Some(format!("exit {other:?}: {stderr}")),
    }
    if stdout.contains("NaN") {
        return Some(format!("NaN in the output: {stdout}"));
    }
    let v: Value = match serde_json::from_str(&stdout) {
        Ok(v) => v,
        Err(e) => return Some(format!("stdout is not JSON ({e}): {stdout}")),
    };
    let (mut nums, mut nulls) = (Vec::new(), Vec::new());
    numbers(&v, "", &mut nums, &mut nulls);
    if !nulls.is_empty() {
        return Some(format!(
            "null (a non-finite number) at {nulls:?}; status {}",
            v["status"]
        ));
    }
    let status = v["status"].as_str().unwrap_or("");
    if !STATUSES.contains(&status) {
        return Some(format!("undocumented status {status:?}"));
    }
    let objective = v["objective"].as_f64()?;
    // The objective is the J of the returned controls.
    let plan = path.with_file_name(format!("plan-{}.json", solver[1]));
    std::fs::write(
        &plan,
        serde_json::json!({"controls": v["controls"]}).to_string(),
    )
    .unwrap();
    let e = run(&[
        "evaluate",
        "--scenario",
        p,
        "--plan",
        plan.to_str().unwrap(),
        "--json",
    ]);
    if !e.status.success() {
        return Some(format!(
            "evaluate of the returned plan fails: {}",
            String::from_utf8_lossy(&e.stderr)
        ));
    }
    let ev: Value = serde_json::from_slice(&e.stdout).unwrap();
    let j = ev["objective"].as_f64().unwrap();
    if (j - objective).abs() > 1e-9 * j.abs().max(1e-300) {
        return Some(format!(
            "reported objective {objective} but evaluate gives {j}"
        ));
    }
    None
}

/// Runs every solver on the scenario; `known` lists solvers with a known,
/// reported bug (tested by an ignored test below). Panics with every
/// failure.
fn every_solver(name: &str, edits: &[(&str, &str)], known: &[&str]) {
    let path = scenario(name, edits);
    let failures: Vec<String> = SOLVERS
        .iter()
        .filter(|s| !known.contains(&s[1]))
        .filter_map(|s| check(&path, s).map(|m| format!("{name} / {}: {m}", s[1])))
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

const UAV_XY: (&str, &str) = ("x = 0.0\ny = 0.0\nspeed", "x = 40.0\ny = 40.0\nspeed");

#[test]
fn target_on_top_of_the_uav() {
    every_solver("zero-range", &[UAV_XY], &[]);
}

#[test]
fn target_on_top_of_the_uav_at_a_tiny_altitude() {
    every_solver(
        "zero-range-low",
        &[UAV_XY, ("altitude = 50.0", "altitude = 1e-6")],
        &[],
    );
}

#[test]
fn uav_at_its_speed_limits() {
    every_solver("speed-min", &[("speed = 10.0", "speed = 5.0")], &[]);
    every_solver("speed-max", &[("speed = 10.0", "speed = 15.0")], &[]);
    every_solver(
        "speed-pinned",
        &[
            ("speed = 10.0", "speed = 7.0"),
            ("speed_min = 5.0", "speed_min = 7.0"),
            ("speed_max = 15.0", "speed_max = 7.0"),
        ],
        &[],
    );
}

#[test]
fn tiny_noises() {
    every_solver(
        "noise-tiny",
        &[
            (
                "bank_max_deg = 5.0",
                "bank_max_deg = 5.0\n[uav.sensor]\nrange_noise = 1e-12\nbearing_noise = 1e-12\nfloor = 1e-12",
            ),
            ("process_noise = 0.5", "process_noise = 1e-12"),
            ("pos_std = 10.0", "pos_std = 1e-12"),
            ("vel_std = 2.0", "vel_std = 1e-12"),
        ],
        &[],
    );
}

#[test]
fn huge_noises() {
    every_solver(
        "noise-huge",
        &[
            (
                "bank_max_deg = 5.0",
                "bank_max_deg = 5.0\n[uav.sensor]\nrange_noise = 1e12\nbearing_noise = 1e12\nfloor = 1e12",
            ),
            ("process_noise = 0.5", "process_noise = 1e12"),
            ("pos_std = 10.0", "pos_std = 1e12"),
            ("vel_std = 2.0", "vel_std = 1e12"),
        ],
        &[],
    );
}

#[test]
fn huge_prior_and_tiny_sensor_noise() {
    every_solver(
        "noise-mixed",
        &[
            (
                "bank_max_deg = 5.0",
                "bank_max_deg = 5.0\n[uav.sensor]\nrange_noise = 1e-12\nbearing_noise = 1e-12\nfloor = 1e-12",
            ),
            ("process_noise = 0.5", "process_noise = 1e12"),
            ("pos_std = 10.0", "pos_std = 1e12"),
            ("vel_std = 2.0", "vel_std = 1e12"),
        ],
        &[],
    );
}

#[test]
fn positions_at_1e7_m() {
    every_solver(
        "far-both",
        &[
            ("x = 0.0\ny = 0.0\nspeed", "x = 1e7\ny = -1e7\nspeed"),
            ("x = 40.0\ny = 40.0", "x = 10000040.0\ny = -9999960.0"),
        ],
        &[],
    );
    every_solver(
        "far-apart",
        &[("x = 40.0\ny = 40.0", "x = 1e7\ny = 1e7")],
        &[],
    );
}

#[test]
fn bank_limit_of_89_9_degrees() {
    every_solver(
        "bank-89.9",
        &[
            ("bank_max_deg = 5.0", "bank_max_deg = 89.9"),
            (
                "banks_deg = [-5.0, -3.0, -1.0, 1.0, 3.0, 5.0]",
                "banks_deg = [-89.9, -45.0, 0.0, 45.0, 89.9]",
            ),
        ],
        &[],
    );
}

#[test]
fn a_single_action_level() {
    every_solver(
        "single-level",
        &[(
            "banks_deg = [-5.0, -3.0, -1.0, 1.0, 3.0, 5.0]",
            "banks_deg = [0.0]",
        )],
        &[],
    );
    every_solver(
        "single-extreme-level",
        &[
            ("accels = [0.0]", "accels = [5.0]"),
            (
                "banks_deg = [-5.0, -3.0, -1.0, 1.0, 3.0, 5.0]",
                "banks_deg = [5.0]",
            ),
        ],
        &[],
    );
}

#[test]
fn horizon_1() {
    every_solver("horizon-1", &[("horizon = 4", "horizon = 1")], &[]);
}

#[test]
fn no_acceleration_and_no_bank_allowed() {
    every_solver(
        "no-control",
        &[
            ("accel_max = 5.0", "accel_max = 0.0"),
            ("bank_max_deg = 5.0", "bank_max_deg = 0.0"),
            (
                "banks_deg = [-5.0, -3.0, -1.0, 1.0, 3.0, 5.0]",
                "banks_deg = [0.0]",
            ),
        ],
        &[],
    );
}

#[test]
fn anisotropic_sensors() {
    // Along-LOS std 1e-3 m next to an across-LOS std of metres: valid.
    every_solver(
        "aniso-valid",
        &[(
            "bank_max_deg = 5.0",
            "bank_max_deg = 5.0\n[uav.sensor]\nrange_noise = 0\nbearing_noise = 0.0314\nfloor = 1e-3",
        )],
        &[],
    );
    // A ratio of 1e25 would lose R's smaller eigenvalue to rounding: exit 2
    // naming uav[0].sensor (checked by `check` for every solver).
    let path = scenario(
        "aniso-refused",
        &[(
            "bank_max_deg = 5.0",
            "bank_max_deg = 5.0\n[uav.sensor]\nrange_noise = 0\nbearing_noise = 1e12\nfloor = 1e-12",
        )],
    );
    let o = run(&[
        "plan",
        "--scenario",
        path.to_str().unwrap(),
        "--solver",
        "local",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("uav[0].sensor: the ratio"));
}
