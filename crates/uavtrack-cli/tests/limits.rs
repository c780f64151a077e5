//! Misuse tests of issue 8: every size flag pushed to absurd values exits
//! with status 2 naming the flag and its limit (or is served), within
//! seconds and without a panic; `--time-limit` stops every solver with
//! status `time_limit` and the J of the returned plan.

mod common;
use serde_json::Value;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn run(args: &[&str]) -> (Output, Duration) {
    let t0 = Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_uavtrack"))
        .args(args)
        .output()
        .expect("binary runs");
    (o, t0.elapsed())
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit 2, the flag and the limit named, nothing on stdout, no panic.
fn assert_refused(args: &[&str], flag: &str, limit: &str) {
    let (o, _) = run(args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: stderr {e}");
    assert!(
        e.contains(flag),
        "{args:?}: stderr does not name {flag}: {e}"
    );
    assert!(
        e.contains(limit),
        "{args:?}: stderr does not give {limit}: {e}"
    );
    assert!(!e.contains("panicked"), "{args:?}: panic: {e}");
    assert!(o.stdout.is_empty(), "{args:?}: partial output");
}

#[test]
fn issue_8_size_commands_are_refused_up_front() {
    assert_refused(
        &["plan", "--horizon", "4611686018427387904"],
        "--horizon",
        "1000",
    );
    assert_refused(
        &["plan", "--starts", "10000000000000"],
        "--starts",
        "1000000",
    );
    assert_refused(
        &["plan", "--solver", "hybrid", "--seeds", "10000000000000"],
        "--hybrid-leaves",
        "10000",
    );
    assert_refused(
        &["plan", "--solver", "hybrid", "--hybrid-leaves", "10001"],
        "--hybrid-leaves",
        "10000",
    );
    assert_refused(
        &["plan", "--preset", "urban", "--polished-starts", "1000001"],
        "--polished-starts",
        "1000000",
    );
    assert_refused(
        &["simulate", "--solver", "local", "--steps", "100000000000"],
        "--steps",
        "100000",
    );
}

#[test]
fn every_size_flag_has_a_limit() {
    let huge = "18446744073709551615";
    assert_refused(
        &["plan", "--solver", "prune-a", "--k", huge],
        "--k",
        "10000000",
    );
    assert_refused(&["plan", "--solver", "beam", "--k", "0"], "--k", ">= 1");
    assert_refused(
        &["plan", "--solver", "tree", "--node-budget", huge],
        "--node-budget",
        "1000000000000",
    );
    assert_refused(&["plan", "--node-budget", "0"], "--node-budget", ">= 1");
    assert_refused(&["--threads", "100000", "plan"], "--threads", "1024");
    assert_refused(
        &["montecarlo", "--runs", "100000000000"],
        "--runs",
        "1000000",
    );
    assert_refused(&["montecarlo", "--steps", huge], "--steps", "100000");
    assert_refused(&["montecarlo", "--runs", "0"], "--runs", ">= 1");
    assert_refused(&["simulate", "--horizon", huge], "--horizon", "1000");
    assert_refused(&["evaluate", "--horizon", "1001"], "--horizon", "1000");
    // Memory of a beam or a pruned tree is refused before allocating.
    assert_refused(
        &[
            "plan",
            "--solver",
            "beam",
            "--k",
            "10000000",
            "--horizon",
            "40",
        ],
        "k",
        "GiB",
    );
    assert_refused(
        &[
            "plan",
            "--solver",
            "prune-a",
            "--k",
            "1000000",
            "--horizon",
            "40",
        ],
        "k",
        "GiB",
    );
    // Values a 64-bit flag cannot hold are usage errors (exit 2 too).
    let (o, _) = run(&["plan", "--starts", "1e99"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn time_limits_are_validated() {
    for bad in ["0", "-1", "nan", "inf", "1e300"] {
        let flag = format!("--time-limit={bad}");
        assert_refused(&["plan", &flag], "--time-limit", "> 0");
        assert_refused(&["simulate", &flag], "--time-limit", "> 0");
        assert_refused(&["montecarlo", &flag], "--time-limit", "> 0");
    }
}

fn plan_json(args: &[&str]) -> (Value, Duration) {
    let (o, t) = run(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    (
        serde_json::from_slice(&o.stdout).expect("one JSON object"),
        t,
    )
}

/// `plan --solver S --time-limit T` on instances that take far longer:
/// status `time_limit`, a valid plan whose J is the reported objective, and
/// back well within the limit plus the documented overshoot (the bound
/// here is loose: the machine is shared).
#[test]
fn every_solver_stops_at_its_time_limit() {
    let cases: &[&[&str]] = &[
        &["--solver", "local", "--preset", "team", "--horizon", "600"],
        &[
            "--solver",
            "local",
            "--algorithm",
            "panoc",
            "--preset",
            "team",
            "--horizon",
            "600",
        ],
        &["--solver", "multistart", "--starts", "1000000"],
        &["--solver", "tree", "--horizon", "40"],
        &[
            "--solver",
            "tree",
            "--tree-method",
            "best-first",
            "--horizon",
            "40",
        ],
        &[
            "--solver",
            "tree",
            "--tree-method",
            "enumerate",
            "--horizon",
            "14",
            "--node-budget",
            "1000000000000",
        ],
        &["--solver", "prune-a", "--k", "100000", "--horizon", "40"],
        &["--solver", "prune-b", "--k", "100000", "--horizon", "40"],
        &["--solver", "beam", "--k", "100000", "--horizon", "40"],
        &["--solver", "hybrid", "--horizon", "40"],
    ];
    for case in cases {
        let mut args = vec!["plan", "--time-limit", "0.5", "--json"];
        args.extend_from_slice(case);
        let (v, t) = plan_json(&args);
        assert_eq!(v["status"], "time_limit", "{case:?}");
        assert!(t < Duration::from_secs(5), "{case:?} took {t:?}");
        // The objective is the J of the returned controls.
        let dir = common::scratch("limits");
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("plan.json");
        std::fs::write(
            &p,
            serde_json::to_string(&serde_json::json!({"controls": v["controls"]})).unwrap(),
        )
        .unwrap();
        let mut eval = vec!["evaluate", "--plan", p.to_str().unwrap(), "--json"];
        for w in case.windows(2) {
            if w[0] == "--preset" || w[0] == "--horizon" {
                eval.extend_from_slice(w);
            }
        }
        let (e, _) = plan_json(&eval);
        let (a, b) = (
            v["objective"].as_f64().unwrap(),
            e["objective"].as_f64().unwrap(),
        );
        assert!(
            ((a - b) / b).abs() < 1e-12,
            "{case:?}: plan {a}, evaluate {b}"
        );
    }
}

/// A limit that does not trip changes nothing.
#[test]
fn a_generous_time_limit_changes_nothing() {
    for solver in ["local", "multistart", "tree", "prune-a", "beam", "hybrid"] {
        let (a, _) = plan_json(&["plan", "--solver", solver, "--horizon", "6", "--json"]);
        let (b, _) = plan_json(&[
            "plan",
            "--solver",
            solver,
            "--horizon",
            "6",
            "--time-limit",
            "100",
            "--json",
        ]);
        assert_eq!(a["controls"], b["controls"], "{solver}");
        assert_eq!(a["objective"], b["objective"], "{solver}");
        assert_eq!(a["status"], b["status"], "{solver}");
        assert_ne!(b["status"], "time_limit");
    }
}

/// In the closed loop every step records its status in `steps.csv`; steps
/// stopped by the limit still fly.
#[test]
fn closed_loop_records_the_status_of_every_step() {
    let dir = common::scratch("limits-sim");
    let (o, _) = run(&[
        "simulate",
        "--solver",
        "tree",
        "--horizon",
        "30",
        "--steps",
        "3",
        "--time-limit",
        "0.05",
        "--out",
        dir.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["steps_time_limit"], 3);
    let mut r = csv::Reader::from_path(dir.join("steps.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = h.iter().position(|c| c == "status").expect("status column");
    let rows: Vec<_> = r.records().map(|x| x.unwrap()).collect();
    assert_eq!(rows.len(), 4);
    assert_eq!(&rows[0][col], "");
    for row in &rows[1..] {
        assert_eq!(&row[col], "time_limit");
    }
    // montecarlo takes the flag per planning call.
    let (o, _) = run(&[
        "montecarlo",
        "--solver",
        "local",
        "--runs",
        "2",
        "--steps",
        "3",
        "--time-limit",
        "10",
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}
