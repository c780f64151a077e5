//! The command-line contract (spec §7) through the real binary: output
//! shapes, exit statuses and the misuse cases.

mod common;
use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_uavtrack"))
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn json(o: &Output) -> Value {
    assert!(o.status.success(), "failed: {}", stderr(o));
    serde_json::from_slice(&o.stdout).expect("stdout is one JSON object")
}

/// A fresh scratch directory unique to the test ([`common::scratch`]).
fn scratch(name: &str) -> PathBuf {
    common::scratch(&format!("cli-{name}"))
}

fn paper_toml() -> String {
    String::from_utf8(run(&["preset", "paper"]).stdout).unwrap()
}

/// Runs `evaluate` on a modified paper scenario and returns the output.
fn evaluate_modified(name: &str, from: &str, to: &str) -> Output {
    let text = paper_toml();
    assert!(text.contains(from), "{from} not in preset");
    let path = scratch(name).join("s.toml");
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    run(&["evaluate", "--scenario", path.to_str().unwrap(), "--json"])
}

fn assert_bad_input(o: &Output, needle: &str) {
    assert_eq!(
        o.status.code(),
        Some(2),
        "expected exit 2, stderr: {}",
        stderr(o)
    );
    let e = stderr(o);
    assert!(e.contains(needle), "stderr does not name {needle:?}: {e}");
    assert!(!e.contains("panicked"), "panic: {e}");
    assert!(o.stdout.is_empty(), "partial output on stdout");
}

#[test]
fn evaluate_defaults_to_paper_and_reports_step_costs() {
    let v = json(&run(&["evaluate", "--json"]));
    assert_eq!(v["scenario"], "paper");
    let j = v["objective"].as_f64().unwrap();
    let steps: Vec<f64> = v["step_costs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(steps.len(), 10);
    assert!((steps.iter().sum::<f64>() - j).abs() < 1e-9 * j);
}

#[test]
fn evaluate_reads_a_plan_and_horizon_override() {
    let dir = scratch("plan");
    let plan = dir.join("p.json");
    let items: Vec<String> = (0..6)
        .map(|k| format!("{{\"accel\": 0.5, \"bank_deg\": {}}}", k as f64 - 2.5))
        .collect();
    std::fs::write(&plan, format!("{{\"controls\": [[{}]]}}", items.join(","))).unwrap();
    let v = json(&run(&[
        "evaluate",
        "--horizon",
        "6",
        "--plan",
        plan.to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(v["horizon"], 6);
    assert_eq!(v["controls"][0][5]["bank_deg"].as_f64().unwrap(), 2.5);
    // The same plan at the paper's H = 10 has the wrong shape.
    let o = run(&["evaluate", "--plan", plan.to_str().unwrap(), "--json"]);
    assert_bad_input(&o, "controls[0]");
}

#[test]
fn preset_lists_and_prints() {
    let o = run(&["preset"]);
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.contains("paper") && s.contains("team") && s.contains("urban"));
    assert!(paper_toml().contains("banks_deg = [-5.0, -3.0, -1.0, 1.0, 3.0, 5.0]"));
    assert_bad_input(&run(&["preset", "nope"]), "unknown preset 'nope'");
}

#[test]
fn scenario_errors_name_the_key() {
    let cases = [
        (
            "speed_min = 5.0",
            "speed_min = 0",
            "uav[0].speed_min: must be > 0, got 0",
        ),
        (
            "speed_min = 5.0",
            "speed_min = 5.0\nwingspan = 3",
            "uav[0].wingspan: unknown key",
        ),
        (
            "altitude = 50.0\n",
            "",
            "uav[0].altitude: missing required key",
        ),
        ("dt = 1.0", "dt = \"one\"", "dt: expected a number"),
        ("dt = 1.0", "dt = nan", "dt: must be finite"),
        (
            "pos_std = 10.0",
            "pos_std = inf",
            "target[0].pos_std: must be finite",
        ),
        (
            "vel_std = 2.0",
            "vel_std = -2.0",
            "target[0].vel_std: must be > 0",
        ),
        (
            "bank_max_deg = 5.0",
            "bank_max_deg = 90.0",
            "uav[0].bank_max_deg: must be in [0, 90)",
        ),
        (
            "speed = 10.0",
            "speed = 20.0",
            "uav[0].speed: must be within",
        ),
        ("horizon = 10", "horizon = 0", "horizon: must be >= 1"),
        (
            "horizon = 10",
            "horizon = 2.5",
            "horizon: expected an integer",
        ),
        ("kind = \"trace\"", "kind = \"det\"", "objective.kind"),
        (
            "banks_deg = [-5.0,",
            "banks_deg = [-7.0,",
            "discrete.banks_deg[0]",
        ),
        (
            "accels = [0.0]",
            "accels = []",
            "discrete.accels: must not be empty",
        ),
        ("[[target]]", "[[targets]]", "targets: unknown key"),
    ];
    for (i, (from, to, needle)) in cases.iter().enumerate() {
        let o = evaluate_modified(&format!("case{i}"), from, to);
        assert_bad_input(&o, needle);
    }
}

#[test]
fn plan_file_errors_are_bad_input() {
    let dir = scratch("badplans");
    let good_item = "{\"accel\": 0.0, \"bank_deg\": 0.0}";
    let row = [good_item; 10].join(",");
    let cases = [
        ("not json", "invalid JSON".to_string()),
        ("{}", "controls: missing key".to_string()),
        (
            &*format!("{{\"controls\": [[{row}], [{row}]]}}"),
            "one list per UAV".to_string(),
        ),
        (
            &*format!(
                "{{\"controls\": [[{}]]}}",
                row.replacen("\"bank_deg\": 0.0", "\"bank_deg\": 6.0", 1)
            ),
            "controls[0][0].bank_deg".to_string(),
        ),
        (
            &*format!(
                "{{\"controls\": [[{}]]}}",
                row.replacen("\"accel\": 0.0", "\"accel\": -9.0", 1)
            ),
            "controls[0][0].accel".to_string(),
        ),
        (
            &*format!(
                "{{\"controls\": [[{}]]}}",
                row.replacen("\"accel\": 0.0", "\"accel\": 1e999", 1)
            ),
            "plan".to_string(),
        ),
        (
            &*format!(
                "{{\"controls\": [[{}]]}}",
                row.replacen("\"accel\": 0.0", "\"accel\": \"x\"", 1)
            ),
            "controls[0][0].accel: expected a number".to_string(),
        ),
        (
            &*format!(
                "{{\"controls\": [[{}]]}}",
                row.replacen("\"accel\": 0.0", "\"acc\": 0.0", 1)
            ),
            "controls[0][0].acc: unknown key".to_string(),
        ),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let p = dir.join(format!("p{i}.json"));
        std::fs::write(&p, text).unwrap();
        let o = run(&["evaluate", "--plan", p.to_str().unwrap(), "--json"]);
        assert_bad_input(&o, needle);
    }
}

#[test]
fn missing_files_and_bad_flags_are_bad_input() {
    assert_bad_input(
        &run(&["evaluate", "--scenario", "/nonexistent/s.toml"]),
        "/nonexistent/s.toml",
    );
    assert_bad_input(
        &run(&["evaluate", "--plan", "/nonexistent/p.json"]),
        "/nonexistent/p.json",
    );
    assert_bad_input(&run(&["evaluate", "--horizon", "0"]), "horizon");
    assert_bad_input(
        &run(&["plan", "--solver", "simplex"]),
        "unknown solver 'simplex'",
    );
    assert_bad_input(&run(&["plan", "--starts", "0"]), "--starts");
    assert_bad_input(&run(&["plan", "--weight", "1.5"]), "--weight");
    assert_bad_input(&run(&["--threads", "0", "evaluate"]), "--threads");
    // Usage errors from the argument parser also exit with 2.
    assert_eq!(run(&["evaluate", "--no-such-flag"]).status.code(), Some(2));
}

/// Removes every timing field, recursively, so outputs can be compared.
fn strip_times(v: &mut Value) {
    match v {
        Value::Object(m) => {
            m.retain(|k, _| !k.ends_with("time_s"));
            m.values_mut().for_each(strip_times);
        }
        Value::Array(a) => a.iter_mut().for_each(strip_times),
        _ => {}
    }
}

#[test]
fn multistart_is_identical_with_one_or_two_threads() {
    let mut outs: Vec<Value> = ["1", "2"]
        .iter()
        .map(|t| {
            json(&run(&[
                "--threads",
                t,
                "plan",
                "--preset",
                "team",
                "--solver",
                "multistart",
                "--starts",
                "6",
                "--seed",
                "7",
                "--json",
            ]))
        })
        .collect();
    outs.iter_mut().for_each(strip_times);
    assert_eq!(outs[0], outs[1]);
    assert_eq!(outs[0]["starts"].as_array().unwrap().len(), 6);
}

#[test]
fn plan_output_follows_the_contract_and_evaluates_back() {
    let v = json(&run(&["plan", "--solver", "local", "--json"]));
    assert_eq!(v["solver"], "local");
    let dir = scratch("roundtrip");
    let p = dir.join("plan.json");
    std::fs::write(
        &p,
        serde_json::to_string(&serde_json::json!({"controls": v["controls"]})).unwrap(),
    )
    .unwrap();
    let e = json(&run(&["evaluate", "--plan", p.to_str().unwrap(), "--json"]));
    let (a, b) = (
        v["objective"].as_f64().unwrap(),
        e["objective"].as_f64().unwrap(),
    );
    assert!(
        ((a - b) / b).abs() < 1e-12,
        "plan says {a}, evaluate says {b}"
    );
}

/// `--solver global` reports a certificate: the proven bound, the gap it
/// reached, the node statistics (boxes dropped by the monotonicity test
/// among them) and the bound history; its plan evaluates back to its J.
#[test]
fn global_solver_reports_its_certificate() {
    let v = json(&run(&[
        "--threads",
        "1",
        "plan",
        "--horizon",
        "3",
        "--solver",
        "global",
        "--gap",
        "1e-6",
        "--json",
    ]));
    assert_eq!(v["solver"], "global");
    assert_eq!(v["global_status"], "optimal");
    let (j, lb, gap) = (
        v["objective"].as_f64().unwrap(),
        v["lower_bound"].as_f64().unwrap(),
        v["gap"].as_f64().unwrap(),
    );
    assert!(lb <= j && gap <= 1e-6, "J {j}, bound {lb}, gap {gap}");
    assert!(((j - lb) / j - gap).abs() < 1e-12);
    for key in [
        "nodes_expanded",
        "nodes_pruned",
        "nodes_discarded",
        "nodes_refined",
        "max_open",
    ] {
        assert!(v[key].as_u64().is_some(), "{key} missing");
    }
    assert!(!v["bound_history"].as_array().unwrap().is_empty());
    let dir = scratch("global");
    let p = dir.join("plan.json");
    std::fs::write(
        &p,
        serde_json::to_string(&serde_json::json!({"controls": v["controls"]})).unwrap(),
    )
    .unwrap();
    let e = json(&run(&[
        "evaluate",
        "--horizon",
        "3",
        "--plan",
        p.to_str().unwrap(),
        "--json",
    ]));
    let b = e["objective"].as_f64().unwrap();
    assert!(
        ((j - b) / b).abs() < 1e-12,
        "plan says {j}, evaluate says {b}"
    );
}

/// A valid scenario on which the global search runs out of boxes it can
/// split before its bound meets the gap target (dt = 1 ms, banks of at
/// most 0.001°, accelerations of at most 1e-6 m/s², a sensor whose range
/// noise is 10⁴ times its bearing noise): the status says so, never
/// `optimal` with a gap above the target, and the bound is still one.
#[test]
fn global_solver_never_claims_optimal_above_its_gap_target() {
    let mut text = paper_toml();
    for (from, to) in [
        ("dt = 1.0", "dt = 0.001"),
        ("accel_max = 5.0", "accel_max = 1e-6"),
        (
            "banks_deg = [-5.0, -3.0, -1.0, 1.0, 3.0, 5.0]",
            "banks_deg = [-0.001, 0.001]",
        ),
        (
            "bank_max_deg = 5.0",
            "bank_max_deg = 0.001\n[uav.sensor]\nrange_noise = 1.0\nbearing_noise = 0.0001\nfloor = 0.000001",
        ),
    ] {
        assert!(text.contains(from), "{from} not in preset");
        text = text.replacen(from, to, 1);
    }
    let path = scratch("global-resolution").join("s.toml");
    std::fs::write(&path, text).unwrap();
    let v = json(&run(&[
        "--threads",
        "1",
        "plan",
        "--scenario",
        path.to_str().unwrap(),
        "--horizon",
        "4",
        "--solver",
        "global",
        "--json",
    ]));
    let (j, lb, gap) = (
        v["objective"].as_f64().unwrap(),
        v["lower_bound"].as_f64().unwrap(),
        v["gap"].as_f64().unwrap(),
    );
    assert!(gap > 1e-4, "gap {gap}");
    assert_eq!(v["status"], "resolution_limit", "gap {gap}");
    assert_eq!(v["global_status"], "resolution_limit");
    assert!(lb <= j, "bound {lb} above J {j}");
}

/// Spec §10 through the binary: on a side-looking sector with `Pd < 1` the
/// tree solvers plan (the reported objective is `evaluate`'s exact J of the
/// plan, and the MINLP export's best leaf is the tree's optimum), while the
/// certified solver refuses with exit 2, naming the key, nothing on stdout.
#[test]
fn tree_plans_a_sector_footprint_and_global_refuses_it() {
    let dir = common::scratch("sector");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("s.toml");
    std::fs::write(
        &path,
        "name = \"side\"\ndt = 1.0\nhorizon = 4\n[objective]\nkind = \"trace\"\n\
         [discrete]\naccels = [0.0]\nbanks_deg = [-5.0, -3.0, -1.0, 1.0, 3.0, 5.0]\n\
         [[uav]]\nx = 0.0\ny = 0.0\nspeed = 10.0\nheading_deg = 0.0\naltitude = 50.0\n\
         speed_min = 5.0\nspeed_max = 15.0\naccel_max = 5.0\nbank_max_deg = 5.0\n\
         [uav.sensor]\nmax_range = 150.0\nfov_deg = 60.0\nfov_center_deg = 90.0\n\
         detection_probability = 0.8\n\
         [[target]]\nx = 40.0\ny = 40.0\nvx = 1.0\nvy = 0.5\nprocess_noise = 0.5\n\
         pos_std = 10.0\nvel_std = 2.0\n",
    )
    .unwrap();
    let s = path.to_str().unwrap();
    let mut objectives = Vec::new();
    for solver in ["tree", "beam", "prune-b"] {
        let o = run(&["plan", "--scenario", s, "--solver", solver, "--json"]);
        assert!(o.status.success(), "{solver}: {}", stderr(&o));
        let v: Value = serde_json::from_slice(&o.stdout).unwrap();
        let plan = dir.join(format!("{solver}.json"));
        std::fs::write(
            &plan,
            serde_json::json!({"controls": v["controls"]}).to_string(),
        )
        .unwrap();
        let o = run(&[
            "evaluate",
            "--scenario",
            s,
            "--plan",
            plan.to_str().unwrap(),
            "--json",
        ]);
        let e: Value = serde_json::from_slice(&o.stdout).unwrap();
        let (jp, je) = (
            v["objective"].as_f64().unwrap(),
            e["objective"].as_f64().unwrap(),
        );
        assert!((jp - je).abs() <= 1e-9 * je, "{solver}: {jp} vs {je}");
        objectives.push(jp);
    }
    // The exact optimum is never beaten by the heuristics.
    assert!(objectives[1..].iter().all(|&j| j >= objectives[0]));
    let lp = dir.join("m.lp");
    let o = run(&[
        "export-minlp",
        "--scenario",
        s,
        "--out",
        lp.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&lp).unwrap();
    let best = text
        .lines()
        .find_map(|l| l.strip_prefix("\\ best leaf of this tree: J = "))
        .unwrap();
    let best: f64 = best.trim().parse().unwrap();
    assert!((best - objectives[0]).abs() <= 1e-9 * best);
    let o = run(&["plan", "--scenario", s, "--solver", "global", "--json"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.is_empty());
    assert!(
        stderr(&o).contains("uav[0].sensor.max_range"),
        "{}",
        stderr(&o)
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A reader that goes away (`uavtrack plan --json | head -1`) ends the
/// process quietly by SIGPIPE, never with a panic.
///
/// The read end of the pipe is closed before the child starts, so the
/// child's write always meets a pipe without a reader. (Closing it after
/// `spawn` raced with the child: a loaded machine could let the child
/// write into the pipe buffer first and exit 0.)
#[cfg(unix)]
#[test]
fn closed_stdout_ends_quietly() {
    use std::os::fd::{FromRawFd, OwnedFd};
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    let mut fds = [0 as libc::c_int; 2];
    // Close-on-exec, so that a child another test spawns meanwhile cannot
    // inherit the read end and keep the pipe open.
    // SAFETY: `fds` has room for the two descriptors `pipe` writes; `fcntl`
    // only sets a flag on descriptors this call owns.
    unsafe {
        assert_eq!(libc::pipe(fds.as_mut_ptr()), 0, "pipe failed");
        for fd in fds {
            assert_eq!(
                libc::fcntl(fd, libc::F_SETFD, libc::FD_CLOEXEC),
                0,
                "fcntl failed"
            );
        }
    }
    // SAFETY: both descriptors were just created by `pipe` and are owned
    // by nothing else.
    let (reader, writer) = unsafe { (OwnedFd::from_raw_fd(fds[0]), OwnedFd::from_raw_fd(fds[1])) };
    drop(reader);
    let child = bin()
        .args(["plan", "--preset", "paper", "--solver", "tree", "--json"])
        .stdout(Stdio::from(writer))
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "stderr: {stderr}");
    // SIGPIPE is 13 on Linux, macOS and the BSDs.
    assert_eq!(out.status.signal(), Some(13), "{:?}", out.status);
}
