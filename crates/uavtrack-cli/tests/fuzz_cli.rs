//! Fuzzing the command line: the built binary on mutated argv and mutated
//! scenario and plan files.
//!
//! Every run must end within a timeout with exit 0 or 2 — never 1 (an
//! accepted input that fails), 101 (panic), 134 (abort) or a signal — and
//! never print `NaN` (nor `null` where JSON holds a number). On exit 2 the
//! output is empty and stderr names a flag (`--...`), a key of the file, or
//! the subcommand. The inputs come from the same generators as the
//! library's parser fuzzing (`uavtrack/tests/fuzz_support`).
//!
//! `UAVTRACK_FUZZ_CLI_RUNS` sets the number of runs (default 150),
//! `UAVTRACK_FUZZ_SEED` the seed.

mod common;
#[path = "../../uavtrack/tests/fuzz_support/mod.rs"]
mod fuzz_support;

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use std::io::Read;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Longest a single run may take (the machine may be loaded).
const TIMEOUT: Duration = Duration::from_secs(60);

/// What one run printed and how it ended.
struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    timed_out: bool,
}

/// Runs the binary with `args`, killing it after [`TIMEOUT`].
fn run(args: &[String]) -> Run {
    let mut child = Command::new(env!("CARGO_BIN_EXE_uavtrack"))
        .args(args)
        .env("RAYON_NUM_THREADS", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("binary starts");
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let t_out = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = out.read_to_end(&mut s);
        s
    });
    let t_err = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = err.read_to_end(&mut s);
        s
    });
    let start = Instant::now();
    let mut timed_out = false;
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > TIMEOUT {
            timed_out = true;
            let _ = child.kill();
            break child.wait().unwrap();
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    Run {
        code: status.code(),
        stdout: String::from_utf8_lossy(&t_out.join().unwrap()).into_owned(),
        stderr: String::from_utf8_lossy(&t_err.join().unwrap()).into_owned(),
        timed_out,
    }
}

/// Words a message on exit 2 may name: flags, keys, the subcommand.
const NAMES: &[&str] = &[
    "--",
    "scenario",
    "plan",
    "controls",
    "name",
    "dt",
    "horizon",
    "gravity",
    "objective",
    "discrete",
    "uav",
    "target",
    "wind",
    "constraints",
    "obstacle",
    "subcommand",
    "unknown key",
    "preset",
    "solver",
    "algorithm",
    "tree_method",
    "node_budget",
];

/// Checks one run; returns what is wrong.
fn check(r: &Run) -> Option<String> {
    if r.timed_out {
        return Some(format!("no end within {TIMEOUT:?}"));
    }
    if r.stderr.contains("panicked") {
        return Some(format!("panic: {}", r.stderr));
    }
    match r.code {
        Some(0) => {
            if r.stdout.contains("NaN") || r.stdout.contains("null") {
                return Some(format!("NaN or null in the output: {}", r.stdout));
            }
            None
        }
        Some(2) => {
            if !r.stdout.is_empty() {
                return Some(format!("exit 2 with output on stdout: {}", r.stdout));
            }
            if !NAMES.iter().any(|n| r.stderr.contains(n)) {
                return Some(format!("exit 2 names no flag or key: {}", r.stderr));
            }
            None
        }
        other => Some(format!("exit {other:?}: {}", r.stderr)),
    }
}

/// Values a mutated flag may take. Huge counts of the flags whose limits
/// are the planner settings' (starts, seeds, k, steps, node budget) are in
/// [`size_flags_pushed_to_absurd_values`] instead.
const VALUES: &[&str] = &[
    "",
    "0",
    "-1",
    "1",
    "2",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e309",
    "0.5",
    "-0",
    "x",
    "--json",
    "-",
    "é",
    "100001",
    "18446744073709551616",
    "local",
    "multistart",
    "prune-a",
    "prune-b",
    "beam",
    "panoc",
    "box",
    "best-first",
    "enumerate",
    "paper",
    "team",
    "nope",
];

/// Flags a mutation may insert.
const FLAGS: &[&str] = &[
    "--scenario",
    "--preset",
    "--horizon",
    "--plan",
    "--solver",
    "--algorithm",
    "--json",
    "--weight",
    "--tree-method",
    "--seed",
    "--bogus",
    "-h",
    "--version",
];

/// The command templates: fast solvers only (tree search with a mutated,
/// longer horizon could run for long; `tests/hostile.rs` runs every solver
/// on fixed scenarios). The continuous solvers use `panoc`, whose memory
/// is linear in the horizon: `pqn` keeps dense `n × n` matrices, and a
/// mutated horizon of a few thousand would allocate gigabytes (see
/// [`pqn_refuses_a_horizon_it_cannot_serve`]).
fn templates(scenario: &str, plan: &str, out: &str) -> Vec<Vec<String>> {
    let t: &[&[&str]] = &[
        &["evaluate", "--scenario", scenario, "--json"],
        &["evaluate", "--scenario", scenario, "--plan", plan, "--json"],
        &["evaluate", "--scenario", scenario, "--plan", plan],
        &[
            "plan",
            "--scenario",
            scenario,
            "--solver",
            "local",
            "--algorithm",
            "panoc",
            "--json",
        ],
        &[
            "plan",
            "--scenario",
            scenario,
            "--solver",
            "local",
            "--algorithm",
            "panoc",
            "--plan",
            plan,
            "--json",
        ],
        &[
            "plan",
            "--scenario",
            scenario,
            "--solver",
            "multistart",
            "--algorithm",
            "panoc",
            "--starts",
            "2",
            "--json",
        ],
        &[
            "plan",
            "--scenario",
            scenario,
            "--solver",
            "prune-a",
            "--k",
            "3",
            "--json",
        ],
        &[
            "plan",
            "--scenario",
            scenario,
            "--solver",
            "prune-b",
            "--k",
            "3",
            "--weight",
            "0.3",
        ],
        &[
            "plan",
            "--scenario",
            scenario,
            "--solver",
            "beam",
            "--k",
            "3",
            "--json",
        ],
        &[
            "plan",
            "--preset",
            "team",
            "--horizon",
            "3",
            "--solver",
            "local",
            "--json",
        ],
        &[
            "export-minlp",
            "--scenario",
            scenario,
            "--solver",
            "prune-a",
            "--k",
            "2",
            "--out",
            out,
            "--json",
        ],
        &["preset", "paper"],
    ];
    t.iter()
        .map(|a| a.iter().map(|s| s.to_string()).collect())
        .collect()
}

/// Mutates argv: drops, duplicates, swaps, replaces values and flags,
/// inserts flags.
fn mutate_args(rng: &mut ChaCha8Rng, mut a: Vec<String>) -> Vec<String> {
    for _ in 0..rng.random_range(0..=2) {
        let n = a.len();
        match rng.random_range(0..6) {
            0 if n > 1 => {
                a.remove(rng.random_range(1..n));
            }
            1 => {
                let i = rng.random_range(0..n);
                let x = a[i].clone();
                a.insert(i, x);
            }
            2 if n > 2 => {
                let (i, j) = (rng.random_range(1..n), rng.random_range(1..n));
                a.swap(i, j);
            }
            3 | 4 => {
                // Replace a flag's value (never the file paths: those are
                // mutated through the files).
                let values: Vec<usize> = (1..n)
                    .filter(|&i| !a[i].starts_with("--") && a[i - 1].starts_with("--"))
                    .filter(|&i| !matches!(a[i - 1].as_str(), "--scenario" | "--plan" | "--out"))
                    .collect();
                if !values.is_empty() {
                    let i = values[rng.random_range(0..values.len())];
                    a[i] = VALUES[rng.random_range(0..VALUES.len())].to_string();
                }
            }
            _ => {
                let i = rng.random_range(1..=n);
                let f = FLAGS[rng.random_range(0..FLAGS.len())].to_string();
                a.insert(i, f);
                if rng.random_bool(0.7) {
                    a.insert(i + 1, VALUES[rng.random_range(0..VALUES.len())].to_string());
                }
            }
        }
    }
    a
}

/// A fresh scratch directory unique to the test ([`common::scratch`]).
fn scratch(name: &str) -> PathBuf {
    common::scratch(&format!("fuzz-cli-{name}"))
}

/// The scenario and plan seed files.
fn seeds() -> (Vec<String>, Vec<String>) {
    let presets = uavtrack::scenario::presets::PRESETS;
    let scenarios: Vec<String> = presets.iter().map(|p| p.2.to_string()).collect();
    let paper = uavtrack::Scenario::preset("paper").unwrap();
    let zeros = uavtrack::Plan::zeros(&paper.problem);
    let mut plans = vec![serde_json::json!({"controls": zeros.to_json_value()}).to_string()];
    plans.push(
        "{\"controls\": [[{\"accel\": 1.0, \"bank_deg\": 5.0}, {\"accel\": -5.0, \"bank_deg\": -5.0}, {\"accel\": 0.0, \"bank_deg\": 2.5}, {\"accel\": 0.0, \"bank_deg\": 0.0}, {\"accel\": 0.0, \"bank_deg\": 0.0}, {\"accel\": 0.0, \"bank_deg\": 0.0}, {\"accel\": 0.0, \"bank_deg\": 0.0}, {\"accel\": 0.0, \"bank_deg\": 0.0}, {\"accel\": 0.0, \"bank_deg\": 0.0}, {\"accel\": 0.0, \"bank_deg\": 0.0}]]}".to_string(),
    );
    (scenarios, plans)
}

#[test]
fn mutated_argv_and_files_end_with_exit_0_or_2() {
    let seed = std::env::var("UAVTRACK_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20261215u64);
    let runs: u64 = std::env::var("UAVTRACK_FUZZ_CLI_RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(150);
    let dir = scratch("loop");
    let (scenarios, plans) = seeds();
    let mut failures = Vec::new();
    let mut codes = [0u32; 3];
    for i in 0..runs {
        let mut rng = fuzz_support::rng(seed ^ i.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let s_path = dir.join(format!("s{i}.toml"));
        let p_path = dir.join(format!("p{i}.json"));
        let s = &scenarios[rng.random_range(0..scenarios.len())];
        let s_bytes = match rng.random_range(0..3) {
            0 => s.clone().into_bytes(),
            1 => fuzz_support::mutate_bytes(&mut rng, s.as_bytes(), scenarios[0].as_bytes()),
            _ => fuzz_support::scenario(&mut rng).into_bytes(),
        };
        let p = &plans[rng.random_range(0..plans.len())];
        let p_bytes = match rng.random_range(0..3) {
            0 => p.clone().into_bytes(),
            1 => fuzz_support::mutate_bytes(&mut rng, p.as_bytes(), plans[0].as_bytes()),
            _ => fuzz_support::plan(&mut rng, 1, 10).into_bytes(),
        };
        std::fs::write(&s_path, &s_bytes).unwrap();
        std::fs::write(&p_path, &p_bytes).unwrap();
        let out = dir.join(format!("o{i}.lp"));
        let t = templates(
            s_path.to_str().unwrap(),
            p_path.to_str().unwrap(),
            out.to_str().unwrap(),
        );
        let args = t[rng.random_range(0..t.len())].clone();
        let args = if rng.random_bool(0.5) {
            mutate_args(&mut rng, args)
        } else {
            args
        };
        let r = run(&args);
        match r.code {
            Some(0) => codes[0] += 1,
            Some(2) => codes[2] += 1,
            _ => codes[1] += 1,
        }
        if let Some(m) = check(&r) {
            let keep = dir.join(format!("failure{i}"));
            std::fs::create_dir_all(&keep).unwrap();
            std::fs::write(keep.join("scenario.toml"), &s_bytes).unwrap();
            std::fs::write(keep.join("plan.json"), &p_bytes).unwrap();
            failures.push(format!(
                "run {i} {args:?}: {m} (files in {})",
                keep.display()
            ));
        }
    }
    println!(
        "{runs} runs (seed {seed}): {} exit 0, {} exit 2, {} other",
        codes[0], codes[2], codes[1]
    );
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
    // Both outcomes must occur, or the loop tests nothing.
    assert!(
        codes[0] > 0 && codes[2] > 0,
        "exit codes 0/other/2: {codes:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs `args` and checks the run ends with exit 2 naming `needle`.
fn assert_refused(args: &[&str], needle: &str) {
    let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
    let r = run(&args);
    if let Some(m) = check(&r) {
        panic!("{args:?}: {m}");
    }
    assert_eq!(r.code, Some(2), "{args:?}: {}", r.stderr);
    assert!(r.stderr.contains(needle), "{args:?}: {}", r.stderr);
}

/// Regression: `plan --horizon 4611686018427387904` panicked with a
/// capacity overflow (exit 101).
#[test]
fn huge_horizon_flag_is_refused() {
    assert_refused(
        &[
            "plan",
            "--horizon",
            "4611686018427387904",
            "--solver",
            "local",
        ],
        "--horizon: must be at most 1000",
    );
    assert_refused(
        &["evaluate", "--horizon", "1001"],
        "--horizon: must be at most 1000",
    );
    // The largest horizon is served by the objective.
    let r = run(&[
        "evaluate",
        "--preset",
        "team",
        "--horizon",
        "1000",
        "--json",
    ]
    .map(String::from));
    assert!(check(&r).is_none() && r.code == Some(0), "{}", r.stderr);
}

/// Regression: the `pqn` local algorithm keeps two dense `n × n` matrices
/// (`n = 2 H n_uav`); at a horizon of 100000 `plan --solver local` asked for
/// 1.28e12 bytes and aborted. The one horizon limit (`limits::MAX_HORIZON`)
/// keeps the model within a few hundred MB, and the largest horizon is
/// served within its time limit.
#[test]
fn pqn_serves_the_largest_horizon() {
    let r = run(&["plan", "--horizon", "100000", "--solver", "local", "--json"].map(String::from));
    assert!(check(&r).is_none() && r.code == Some(2), "{}", r.stderr);
    let r = run(&[
        "plan",
        "--preset",
        "team",
        "--horizon",
        "1000",
        "--solver",
        "local",
        "--time-limit",
        "1",
        "--json",
    ]
    .map(String::from));
    assert!(check(&r).is_none() && r.code == Some(0), "{}", r.stderr);
}

/// Regression: a scenario with `pos_std = 1e300` passed parsing and
/// `evaluate` failed with exit 1 ("the objective is not finite").
#[test]
fn overflowing_scenario_values_are_refused() {
    let dir = scratch("overflow");
    let paper = uavtrack::scenario::presets::toml("paper").unwrap();
    for (from, to, key) in [
        ("pos_std = 10.0", "pos_std = 1e300", "target[0].pos_std"),
        ("vel_std = 2.0", "vel_std = 1e200", "target[0].vel_std"),
        (
            "process_noise = 0.5",
            "process_noise = 1e300",
            "target[0].process_noise",
        ),
        ("x = 40.0", "x = 1e300", "target[0].x"),
        ("speed_min = 5.0", "speed_min = 1e-320", "uav[0].speed_min"),
        ("altitude = 50.0", "altitude = 1e-200", "uav[0].altitude"),
        (
            "bank_max_deg = 5.0",
            "bank_max_deg = 89.9999999999",
            "uav[0].bank_max_deg",
        ),
        ("dt = 1.0", "dt = 1e300", "dt"),
    ] {
        let path = dir.join("s.toml");
        std::fs::write(&path, paper.replacen(from, to, 1)).unwrap();
        assert_refused(&["evaluate", "--scenario", path.to_str().unwrap()], key);
    }
}

/// Every size flag of the planner settings pushed to absurd values (the
/// commands of issue 8 §2 and more): exit 2 naming the flag, or a normal
/// end, within the timeout. Regression: `--starts`, `--seeds` and
/// `--steps` aborted (memory allocation failed, exit 134) and `--solver
/// tree --horizon 40` had no way to be bounded (now `--time-limit`).
#[test]
fn size_flags_pushed_to_absurd_values() {
    let huge = "10000000000000";
    let cases: &[&[&str]] = &[
        &["plan", "--solver", "multistart", "--starts", huge, "--json"],
        &["plan", "--solver", "hybrid", "--seeds", huge, "--json"],
        &["plan", "--solver", "prune-a", "--k", huge, "--json"],
        &["plan", "--solver", "beam", "--k", huge, "--json"],
        &[
            "plan",
            "--solver",
            "tree",
            "--node-budget",
            "18446744073709551615",
            "--json",
        ],
        &[
            "plan",
            "--solver",
            "tree",
            "--horizon",
            "40",
            "--time-limit",
            "1",
            "--json",
        ],
        &[
            "simulate",
            "--solver",
            "local",
            "--steps",
            "100000000000",
            "--out",
        ],
        &[
            "montecarlo",
            "--solver",
            "local",
            "--runs",
            huge,
            "--steps",
            "2",
            "--out",
        ],
    ];
    let dir = scratch("sizes");
    let mut failures = Vec::new();
    for c in cases {
        let mut args: Vec<String> = c.iter().map(|s| s.to_string()).collect();
        if args.last().is_some_and(|a| a == "--out") {
            args.push(dir.join("out").to_str().unwrap().to_string());
        }
        let r = run(&args);
        if let Some(m) = check(&r) {
            failures.push(format!("{args:?}: {m}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Regression: `--threads N` was not bounded, so `--threads 100001` made
/// rayon spawn 100 001 threads and the run did not end within a minute
/// (found by the argv fuzz loop, seed 5, run 1697: `plan --threads 100001
/// --preset team --horizon 3 --solver local --json`). It is now refused
/// above `limits::MAX_THREADS` (exit 2).
#[test]
fn threads_flag_is_bounded() {
    let r = run(&["--threads", "100001", "preset", "paper"].map(String::from));
    assert!(check(&r).is_none(), "{}", check(&r).unwrap());
}

/// A path that does not exist, a directory, and a file that is not UTF-8
/// are bad input naming the file.
#[test]
fn unreadable_files_are_bad_input() {
    let dir = scratch("files");
    let bin = dir.join("binary.toml");
    std::fs::write(&bin, [0xff, 0xfe, 0x00, 0x41]).unwrap();
    for p in [dir.join("missing.toml"), dir.clone(), bin] {
        assert_refused(&["evaluate", "--scenario", p.to_str().unwrap()], "scenario");
    }
}
