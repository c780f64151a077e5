//! `montecarlo --resume` and the output-directory lock through the real
//! binary: a study killed (SIGKILL) at seeded random moments and resumed
//! gives the per-run table of an uninterrupted study; a damaged last record
//! is redone; a resume with other arguments, a fresh start over an
//! unfinished study and a second process on a locked directory are refused
//! with exit 2.

mod common;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_uavtrack"))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh scratch directory unique to the test ([`common::scratch`]).
fn scratch(name: &str) -> PathBuf {
    common::scratch(&format!("resume-{name}"))
}

const RUNS: usize = 40;

/// The study of these tests: 40 runs × 40 steps of the local planner,
/// about a second on two threads.
fn study(out: &Path, extra: &[&str]) -> Command {
    let mut c = bin();
    c.args(["--threads", "2", "montecarlo", "--solver", "local"])
        .args([
            "--runs",
            &RUNS.to_string(),
            "--steps",
            "40",
            "--quiet",
            "--json",
        ])
        .arg("--out")
        .arg(out)
        .args(extra);
    c
}

fn finish(out: &Path, extra: &[&str]) -> Value {
    let o = study(out, extra).output().unwrap();
    assert!(o.status.success(), "failed: {}", stderr(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// `runs.csv` without its timing columns (the only ones that may differ
/// between two processes).
fn deterministic_table(out: &Path) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_path(out.join("runs.csv")).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !header[i].ends_with("time_s"))
        .collect();
    assert!(keep.len() >= 6, "{header:?}");
    let mut rows = vec![keep.iter().map(|&i| header[i].clone()).collect::<Vec<_>>()];
    for rec in r.records() {
        let rec = rec.unwrap();
        rows.push(keep.iter().map(|&i| rec[i].to_string()).collect());
    }
    rows
}

fn journal_lines(out: &Path) -> usize {
    std::fs::read_to_string(out.join("runs.jsonl"))
        .map(|t| t.lines().count())
        .unwrap_or(0)
}

/// SplitMix64, for the seeded kill moments.
fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Starts the study and kills it (SIGKILL) after `after`; returns whether
/// it was still running when killed.
fn kill_after(out: &Path, extra: &[&str], after: Duration) -> bool {
    let mut child = study(out, extra)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(after);
    let running = child.try_wait().unwrap().is_none();
    let _ = child.kill();
    let _ = child.wait();
    running
}

#[test]
fn killed_studies_resume_to_the_uninterrupted_table() {
    let base = scratch("base");
    let t0 = Instant::now();
    let v = finish(&base, &[]);
    let wall = t0.elapsed();
    assert_eq!(v["resumed_runs"], 0);
    let want = deterministic_table(&base);
    assert_eq!(want.len(), RUNS + 1);
    assert_eq!(journal_lines(&base), RUNS);

    // Kill moments: at once, very early, and seeded random ones over the
    // study's length; each study is killed twice (the second time while
    // resuming) before it is resumed to the end.
    let mut rng = 0x5eed_u64;
    let span = wall.as_millis().max(50) as u64;
    let mut moments = vec![(0, 0), (3, span / 3)];
    for _ in 0..4 {
        let a = splitmix(&mut rng) % span;
        let b = splitmix(&mut rng) % span;
        moments.push((a, b));
    }
    let mut interrupted = 0;
    for (i, (a, b)) in moments.into_iter().enumerate() {
        let dir = scratch(&format!("kill{i}"));
        let mut was_running = kill_after(&dir, &[], Duration::from_millis(a));
        let first = journal_lines(&dir);
        was_running |= kill_after(&dir, &["--resume"], Duration::from_millis(b));
        let before = journal_lines(&dir);
        assert!(
            before >= first.min(RUNS),
            "records lost: {first} then {before}"
        );
        let v = finish(&dir, &["--resume"]);
        let resumed = v["resumed_runs"].as_u64().unwrap() as usize;
        assert!(
            resumed <= before && resumed + 1 >= before.min(RUNS),
            "kill {i}: {resumed} of {before}"
        );
        assert_eq!(
            deterministic_table(&dir),
            want,
            "kill {i} at {a} ms, {b} ms"
        );
        assert_eq!(journal_lines(&dir), RUNS, "kill {i}: journal");
        if was_running && resumed > 0 && resumed < RUNS {
            interrupted += 1;
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
    // At least one kill landed mid-study (records kept, others missing).
    assert!(interrupted >= 1, "no kill interrupted a study mid-way");
    std::fs::remove_dir_all(&base).unwrap();
}

#[test]
fn a_damaged_last_record_is_redone() {
    let dir = scratch("damaged");
    finish(&dir, &[]);
    let want = std::fs::read_to_string(dir.join("runs.jsonl")).unwrap();
    let table = deterministic_table(&dir);
    // Cut the last record in the middle, as a kill during the write would.
    let cut = want.len() - 20;
    std::fs::write(dir.join("runs.jsonl"), &want[..cut]).unwrap();
    let v = finish(&dir, &["--resume"]);
    assert_eq!(v["resumed_runs"], RUNS - 1);
    assert_eq!(deterministic_table(&dir), table);
    let lines = std::fs::read_to_string(dir.join("runs.jsonl")).unwrap();
    assert_eq!(lines.lines().count(), RUNS);
    // A resume of a finished study runs nothing and rewrites the same table.
    let v = finish(&dir, &["--resume"]);
    assert_eq!(v["resumed_runs"], RUNS);
    assert_eq!(deterministic_table(&dir), table);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn resume_with_other_arguments_is_refused() {
    let dir = scratch("differ");
    kill_after(&dir, &[], Duration::from_millis(300));
    if journal_lines(&dir) == 0 {
        // Too slow a machine to record anything: record one run by hand.
        finish(&dir, &[]);
        let t = std::fs::read_to_string(dir.join("runs.jsonl")).unwrap();
        let first = t.lines().next().unwrap();
        std::fs::write(dir.join("runs.jsonl"), format!("{first}\n")).unwrap();
    }
    let before = std::fs::read(dir.join("runs.jsonl")).unwrap();
    for (extra, key) in [
        (vec!["--steps", "41"], "steps: recorded 40, now 41"),
        (vec!["--seed", "2"], "seed: recorded 1, now 2"),
        (vec!["--horizon", "5"], "scenario_sha256"),
        (vec!["--starts", "3"], "planner.starts"),
    ] {
        let mut c = bin();
        c.args([
            "montecarlo",
            "--solver",
            "local",
            "--runs",
            "40",
            "--quiet",
            "--resume",
        ])
        .arg("--out")
        .arg(&dir)
        .args(if extra[0] == "--steps" {
            vec![]
        } else {
            vec!["--steps", "40"]
        })
        .args(&extra);
        let o = c.output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains("--resume") && e.contains(key), "{extra:?}: {e}");
        assert_eq!(std::fs::read(dir.join("runs.jsonl")).unwrap(), before);
    }
    // Without --resume, the unfinished study is not overwritten.
    let o = study(&dir, &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("unfinished"), "{}", stderr(&o));
    assert_eq!(std::fs::read(dir.join("runs.jsonl")).unwrap(), before);
    // --resume with no records starts afresh.
    let fresh = scratch("fresh");
    let v = finish(&fresh, &["--resume"]);
    assert_eq!(v["resumed_runs"], 0);
    // Without --resume, a finished study is replaced by a new one.
    let v = finish(&fresh, &["--seed", "3"]);
    assert_eq!(v["resumed_runs"], 0);
    assert_eq!(v["seed"], 3);
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&fresh).unwrap();
}

#[test]
fn a_second_process_on_the_same_directory_is_refused() {
    let dir = scratch("lock");
    let mut long = bin()
        .args([
            "montecarlo",
            "--solver",
            "local",
            "--runs",
            "100000",
            "--steps",
            "40",
        ])
        .args(["--quiet", "--out"])
        .arg(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let pid = long.id().to_string();
    let t0 = Instant::now();
    while std::fs::read_to_string(dir.join(".lock")).map_or(true, |t| t.trim() != pid) {
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "the lock never appeared"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    for extra in [&[][..], &["--resume"][..]] {
        let o = study(&dir, extra).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains("in use") && e.contains(&pid), "{e}");
    }
    assert!(
        long.try_wait().unwrap().is_none(),
        "the first process was disturbed"
    );
    while journal_lines(&dir) == 0 {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "no run was recorded"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    long.kill().unwrap();
    long.wait().unwrap();
    // The killed holder leaves no stale lock: the directory can be used at
    // once. Its study is unfinished, so a fresh start is refused (its records
    // are kept); after they are removed, a new study runs.
    let o = study(&dir, &[]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("unfinished"), "{}", stderr(&o));
    std::fs::remove_file(dir.join("runs.jsonl")).unwrap();
    finish(&dir, &[]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `reproduce --quick` into `out` with extra arguments.
fn reproduce(out: &Path, extra: &[&str]) -> Output {
    bin()
        .args(["--threads", "2", "reproduce", "--quick", "--quiet"])
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

/// `report.md` without its first paragraph (which states the wall time)
/// and its closing section of times per section.
fn report_body(out: &Path) -> String {
    let t = std::fs::read_to_string(out.join("report.md")).unwrap();
    let t = t.split("\n## Time per section").next().unwrap();
    t.lines()
        .filter(|l| !l.starts_with("Generated by"))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn reproduce_resume_skips_finished_experiments() {
    let dir = scratch("reproduce");
    let only = ["--only", "local,discrete"];
    let o = reproduce(&dir, &only);
    assert!(o.status.success(), "{}", stderr(&o));
    let body = report_body(&dir);
    // Everything finished: a resume runs nothing and writes the same report.
    let o = reproduce(&dir, &[&only[..], &["--resume"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(out.contains("resumed: local, discrete"), "{out}");
    assert_eq!(report_body(&dir), body);
    // The closing section times every section, here resumed ones.
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let times = report.split("## Time per section").nth(1).unwrap();
    assert!(times.contains("| local | resumed (not run) |"), "{times}");
    assert!(
        times.contains("| discrete | resumed (not run) |"),
        "{times}"
    );
    assert!(times.contains("**whole run**"), "{times}");
    // A changed output file makes its experiment run again.
    std::fs::remove_file(dir.join("fig1_objective_vs_init.csv")).unwrap();
    let o = reproduce(&dir, &[&only[..], &["--resume"]].concat());
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        out.contains("resumed: discrete") && !out.contains("local,"),
        "{out}"
    );
    assert!(dir.join("fig1_objective_vs_init.csv").exists());
    // Other arguments are refused, naming them; nothing is written.
    let before = std::fs::read(dir.join("report.md")).unwrap();
    let o = reproduce(&dir, &[&only[..], &["--resume", "--seed", "2"]].concat());
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("config.seed: recorded 1, now 2"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(dir.join("report.md")).unwrap(), before);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_killed_reproduction_resumes_after_its_last_finished_experiment() {
    let dir = scratch("reproduce-kill");
    let mut child = bin()
        .args(["--threads", "2", "reproduce", "--quick", "--quiet"])
        .args(["--only", "local,closed"])
        .arg("--out")
        .arg(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !dir.join(".resume/local.json").exists() && child.try_wait().unwrap().is_none() {
        assert!(t0.elapsed() < Duration::from_secs(120));
        std::thread::sleep(Duration::from_millis(2));
    }
    let _ = child.kill();
    let _ = child.wait();
    let o = reproduce(&dir, &["--only", "local,closed", "--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(out.contains("resumed: local"), "{out}");
    for f in [
        "report.md",
        "fig1_objective_vs_init.csv",
        "fig5_monte_carlo_runs.csv",
    ] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let body = report_body(&dir);
    assert!(body.contains("## Figs. 1–2") && body.contains("## Figs. 4–5"));
    std::fs::remove_dir_all(&dir).unwrap();
}
