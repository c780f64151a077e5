//! Resume-safe output directories: a lock, a manifest of the arguments and
//! an append-only journal of finished work.
//!
//! A long study writes into its output directory `DIR`:
//!
//! * `DIR/.lock` — held with an exclusive advisory lock (`flock`, through
//!   the `fs4` crate) for the whole life of the process, and holding its
//!   pid. A second process asking for the same directory is refused at
//!   once ([`DirLock::acquire`]). The kernel drops the lock when its holder
//!   exits, however it exits (SIGKILL included), so a killed process never
//!   leaves a stale lock; the file stays behind with the last holder's pid,
//!   which is harmless. (Advisory locks on network file systems are only as
//!   good as the server's support for them.)
//! * `DIR/manifest.json` — every argument that changes the numbers
//!   ([`Manifest`]), written atomically before any work starts. A resume
//!   whose arguments differ is refused, naming each differing argument.
//! * `DIR/runs.jsonl` — one line per finished run, appended and `fsync`'d
//!   as soon as the run finishes ([`Journal`]). Each line carries a CRC-32
//!   of its JSON text, so a line cut short by a kill (or otherwise
//!   damaged) is detected; it and anything after it are dropped and those
//!   runs are done again.
//!
//! Floating-point values are stored as Rust's shortest round-trip decimal
//! text and durations as integer nanoseconds, so a resumed study's per-run
//! table is byte-for-byte the table of an uninterrupted one (the timing
//! columns excepted: runs done by the second process have their own times).

use crate::ReportError;
use crate::write::{atomic_write, ensure_parent};
use fs4::fs_std::FileExt;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::{BTreeMap, HashSet};
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Duration;
use uavtrack::InputError;
use uavtrack::sim::RunSummary;

/// Name of the lock file inside a locked directory.
pub const LOCK_FILE: &str = ".lock";
/// Name of the manifest inside a study's directory.
pub const MANIFEST_FILE: &str = "manifest.json";
/// Name of the journal of finished runs.
pub const JOURNAL_FILE: &str = "runs.jsonl";

/// Manifest key of the number of records of a finished study.
pub const RECORDS_KEY: &str = "records";

/// An exclusive lock on an output directory, held until dropped (or until
/// the process ends).
#[derive(Debug)]
pub struct DirLock {
    _file: File,
    path: PathBuf,
}

impl DirLock {
    /// Creates `dir` if needed and locks it. Another live process holding
    /// the lock is bad input (`--out`, exit 2 in the CLI) naming its pid.
    pub fn acquire(dir: &Path) -> Result<Self, ReportError> {
        std::fs::create_dir_all(dir).map_err(|e| ReportError::io(dir, e))?;
        let path = dir.join(LOCK_FILE);
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|e| ReportError::io(&path, e))?;
        let got = FileExt::try_lock_exclusive(&file).map_err(|e| ReportError::io(&path, e))?;
        if !got {
            let mut pid = String::new();
            let _ = file.read_to_string(&mut pid);
            let pid = pid.trim();
            return Err(InputError::new(
                "--out",
                format!(
                    "{} is in use by another uavtrack process{}; wait for it to finish or choose \
                     another directory",
                    dir.display(),
                    if pid.is_empty() {
                        String::new()
                    } else {
                        format!(" (pid {pid})")
                    }
                ),
            )
            .into());
        }
        let io = |e| ReportError::io(&path, e);
        file.set_len(0).map_err(io)?;
        file.seek(SeekFrom::Start(0)).map_err(io)?;
        writeln!(file, "{}", std::process::id()).map_err(io)?;
        file.sync_data().map_err(io)?;
        Ok(Self { _file: file, path })
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// The arguments of a study that change its numbers, as ordered
/// `key = value` text pairs.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Manifest {
    /// Argument name → value.
    pub args: BTreeMap<String, String>,
}

impl Manifest {
    /// Empty manifest.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds (or replaces) `key = value`.
    pub fn with(mut self, key: &str, value: impl ToString) -> Self {
        self.args.insert(key.to_string(), value.to_string());
        self
    }

    /// Adds every top-level field of `value`'s pretty `Debug` form as
    /// `prefix.field` (nested values kept whole), so that a settings struct
    /// enters the manifest field by field, including fields added later.
    pub fn with_fields(mut self, prefix: &str, value: &impl std::fmt::Debug) -> Self {
        for (k, v) in debug_fields(&format!("{value:#?}")) {
            self.args.insert(format!("{prefix}.{k}"), v);
        }
        self
    }

    /// Removes `key`.
    pub fn without(mut self, key: &str) -> Self {
        self.args.remove(key);
        self
    }

    /// The arguments that differ between `self` (the earlier run) and
    /// `now`: `(key, earlier, now)`, a missing side as `(none)`.
    pub fn diff(&self, now: &Manifest) -> Vec<(String, String, String)> {
        let none = || "(none)".to_string();
        let keys: std::collections::BTreeSet<&String> =
            self.args.keys().chain(now.args.keys()).collect();
        keys.into_iter()
            .filter_map(|k| {
                let (a, b) = (self.args.get(k), now.args.get(k));
                (a != b).then(|| {
                    (
                        k.clone(),
                        a.cloned().unwrap_or_else(none),
                        b.cloned().unwrap_or_else(none),
                    )
                })
            })
            .collect()
    }

    /// Reads `path`; `None` if it does not exist or cannot be parsed.
    pub fn read(path: &Path) -> Option<Self> {
        let text = std::fs::read_to_string(path).ok()?;
        serde_json::from_str(&text).ok()
    }

    /// Writes the manifest to `path` atomically.
    pub fn write(&self, path: &Path) -> Result<(), ReportError> {
        let text =
            serde_json::to_string_pretty(self).map_err(|e| ReportError::Csv(e.to_string()))?;
        atomic_write(path, format!("{text}\n").as_bytes())
    }

    /// The refusal of a resume whose arguments differ from the recorded
    /// ones (`None` when they agree).
    pub fn refusal(&self, now: &Manifest, dir: &Path) -> Option<InputError> {
        let d = self.diff(now);
        if d.is_empty() {
            return None;
        }
        let list: Vec<String> = d
            .iter()
            .map(|(k, a, b)| format!("{k}: recorded {a}, now {b}"))
            .collect();
        Some(InputError::new(
            "--resume",
            format!(
                "the arguments differ from those of the study recorded in {} ({}); rerun with the \
                 recorded arguments, or choose another --out",
                dir.display(),
                list.join("; ")
            ),
        ))
    }
}

/// Top-level `field: value` pairs of a pretty-printed `Debug` struct.
fn debug_fields(text: &str) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = Vec::new();
    let lines: Vec<&str> = text.lines().collect();
    // Skip the `Name {` and `}` lines.
    for line in lines.iter().skip(1).take(lines.len().saturating_sub(2)) {
        let depth = line.len() - line.trim_start().len();
        let body = line.trim();
        match (depth, body.split_once(": ")) {
            (4, Some((k, v))) => out.push((k.to_string(), v.to_string())),
            _ => {
                if let Some(last) = out.last_mut() {
                    last.1.push(' ');
                    last.1.push_str(body);
                }
            }
        }
    }
    for f in &mut out {
        if f.1.ends_with(',') {
            f.1.pop();
        }
    }
    out
}

/// SHA-256 of `bytes` in lower-case hex (for the scenario content hash).
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// One finished run of one planner.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    /// Planner name.
    pub planner: String,
    /// The run's summary.
    pub summary: RunSummary,
}

/// The journal line of a record (floats as round-trip text, durations in
/// nanoseconds).
#[derive(Debug, Serialize, Deserialize)]
struct Line {
    planner: String,
    run: usize,
    seed: u64,
    mean_error: String,
    final_error: String,
    mean_cov_trace: String,
    mean_plan_time_ns: u64,
    max_plan_time_ns: u64,
    wall_time_ns: u64,
    /// Absent in journals of scenarios without no-fly discs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    min_clearance: Option<String>,
    /// Absent in journals of scenarios without a separation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    min_separation_margin: Option<String>,
    /// The sensing metrics (spec §10).
    mean_ospa: String,
    swaps: usize,
    /// Absent when no (UAV, target) pair was covered.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    missed_share: Option<String>,
    false_updates: usize,
}

fn nanos(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

impl RunRecord {
    /// The record as one journal line: JSON, a tab, the CRC-32 of the JSON
    /// text in hex, a newline.
    pub fn to_line(&self) -> String {
        let s = &self.summary;
        let line = Line {
            planner: self.planner.clone(),
            run: s.run,
            seed: s.seed,
            mean_error: format!("{}", s.mean_error),
            final_error: format!("{}", s.final_error),
            mean_cov_trace: format!("{}", s.mean_cov_trace),
            mean_plan_time_ns: nanos(s.mean_plan_time),
            max_plan_time_ns: nanos(s.max_plan_time),
            wall_time_ns: nanos(s.wall_time),
            min_clearance: s.min_clearance.map(|v| format!("{v}")),
            min_separation_margin: s.min_separation_margin.map(|v| format!("{v}")),
            mean_ospa: format!("{}", s.mean_ospa),
            swaps: s.swaps,
            missed_share: s.missed_share.map(|v| format!("{v}")),
            false_updates: s.false_updates,
        };
        let json = serde_json::to_string(&line).unwrap_or_default();
        let crc = crc32fast::hash(json.as_bytes());
        format!("{json}\t{crc:08x}\n")
    }

    /// Parses one journal line (without its newline); `None` if it is
    /// damaged (bad checksum, bad JSON, bad number).
    pub fn from_line(text: &str) -> Option<Self> {
        let (json, crc) = text.rsplit_once('\t')?;
        if u32::from_str_radix(crc, 16).ok()? != crc32fast::hash(json.as_bytes()) || crc.len() != 8
        {
            return None;
        }
        let l: Line = serde_json::from_str(json).ok()?;
        Some(Self {
            planner: l.planner,
            summary: RunSummary {
                run: l.run,
                seed: l.seed,
                mean_error: l.mean_error.parse().ok()?,
                final_error: l.final_error.parse().ok()?,
                mean_cov_trace: l.mean_cov_trace.parse().ok()?,
                mean_plan_time: Duration::from_nanos(l.mean_plan_time_ns),
                max_plan_time: Duration::from_nanos(l.max_plan_time_ns),
                wall_time: Duration::from_nanos(l.wall_time_ns),
                min_clearance: match l.min_clearance {
                    Some(v) => Some(v.parse().ok()?),
                    None => None,
                },
                min_separation_margin: match l.min_separation_margin {
                    Some(v) => Some(v.parse().ok()?),
                    None => None,
                },
                mean_ospa: l.mean_ospa.parse().ok()?,
                swaps: l.swaps,
                missed_share: match l.missed_share {
                    Some(v) => Some(v.parse().ok()?),
                    None => None,
                },
                false_updates: l.false_updates,
            },
        })
    }
}

/// Reads the intact records at the head of the journal `path` and the
/// byte length of that intact prefix. A missing file has none.
pub fn read_journal(path: &Path) -> Result<(Vec<RunRecord>, u64), ReportError> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((Vec::new(), 0)),
        Err(e) => return Err(ReportError::io(path, e)),
    };
    let mut records = Vec::new();
    let mut good = 0usize;
    let mut seen = HashSet::new();
    while let Some(end) = bytes[good..].iter().position(|&b| b == b'\n') {
        let Ok(text) = std::str::from_utf8(&bytes[good..good + end]) else {
            break;
        };
        let Some(rec) = RunRecord::from_line(text) else {
            break;
        };
        if seen.insert((rec.planner.clone(), rec.summary.run)) {
            records.push(rec);
        }
        good += end + 1;
    }
    Ok((records, good as u64))
}

/// The append-only journal of finished runs, shared by worker threads.
#[derive(Debug)]
pub struct Journal {
    file: Mutex<File>,
    path: PathBuf,
    error: Mutex<Option<std::io::Error>>,
}

impl Journal {
    /// Opens `path` for appending after cutting it to its first `keep`
    /// bytes (the intact prefix found by [`read_journal`]; 0 starts it
    /// afresh).
    pub fn open(path: &Path, keep: u64) -> Result<Self, ReportError> {
        ensure_parent(path)?;
        let io = |e| ReportError::io(path, e);
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(io)?;
        file.set_len(keep).map_err(io)?;
        file.sync_all().map_err(io)?;
        Ok(Self {
            file: Mutex::new(file),
            path: path.to_path_buf(),
            error: Mutex::new(None),
        })
    }

    /// Appends `record` as one line and syncs it to disk before returning.
    /// A failure is kept and returned by [`Journal::finish`] (workers cannot
    /// stop the study).
    pub fn append(&self, record: &RunRecord) {
        let line = record.to_line();
        let res = match self.file.lock() {
            Ok(mut f) => f.write_all(line.as_bytes()).and_then(|()| f.sync_data()),
            Err(_) => Err(std::io::Error::other("journal lock poisoned")),
        };
        if let Err(e) = res {
            if let Ok(mut slot) = self.error.lock() {
                slot.get_or_insert(e);
            }
        }
    }

    /// The first append failure, if any.
    pub fn finish(self) -> Result<(), ReportError> {
        match self.error.into_inner().ok().flatten() {
            Some(e) => Err(ReportError::io(&self.path, e)),
            None => Ok(()),
        }
    }
}

/// How [`open_study`] treats records already in the directory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Start a new study. Refused when the directory holds an unfinished
    /// study's records (they would be lost); a finished study is replaced.
    Fresh,
    /// Continue the recorded study: its arguments must be the same; with no
    /// records yet, starts a new one.
    Resume,
}

/// A study opened for recording: the runs already done and the journal to
/// append the others to.
#[derive(Debug)]
pub struct Study {
    /// Records of runs finished earlier (one per planner and run).
    pub done: Vec<RunRecord>,
    /// The journal new runs are appended to.
    pub journal: Journal,
}

/// Opens the study of `manifest` in `dir` (which the caller has locked),
/// expecting `total` records when finished. See [`Mode`] for the rules;
/// refusals are [`InputError`]s (`--out`, `--resume`).
pub fn open_study(
    dir: &Path,
    manifest: &Manifest,
    total: usize,
    mode: Mode,
) -> Result<Study, ReportError> {
    let (mpath, jpath) = (dir.join(MANIFEST_FILE), dir.join(JOURNAL_FILE));
    // The expected number of records is part of the manifest, so that a
    // later fresh start can tell whether the recorded study finished.
    let manifest = &manifest.clone().with(RECORDS_KEY, total);
    let (records, keep) = read_journal(&jpath)?;
    let recorded = Manifest::read(&mpath);
    let resume = match (mode, records.is_empty()) {
        // Nothing recorded: nothing to mix, start afresh.
        (_, true) => false,
        (Mode::Resume, false) => match &recorded {
            Some(m) => {
                if let Some(e) = m.refusal(manifest, dir) {
                    return Err(e.into());
                }
                true
            }
            None => {
                return Err(InputError::new(
                    "--resume",
                    format!(
                        "{} holds run records but no readable {MANIFEST_FILE}; cannot tell which \
                         arguments they belong to",
                        dir.display()
                    ),
                )
                .into());
            }
        },
        (Mode::Fresh, false) => {
            let expected = recorded
                .as_ref()
                .and_then(|m| m.args.get(RECORDS_KEY))
                .and_then(|v| v.parse::<usize>().ok());
            if expected.is_none_or(|n| records.len() < n) {
                return Err(InputError::new(
                    "--out",
                    format!(
                        "{} holds {} finished runs of an unfinished study; pass --resume to \
                         finish it, or remove {} (or choose another --out) to start anew",
                        dir.display(),
                        records.len(),
                        jpath.display()
                    ),
                )
                .into());
            }
            false
        }
    };
    if resume {
        let journal = Journal::open(&jpath, keep)?;
        Ok(Study {
            done: records,
            journal,
        })
    } else {
        // Old records first, so that a kill in between never pairs them
        // with the new manifest.
        let journal = Journal::open(&jpath, 0)?;
        manifest.write(&mpath)?;
        Ok(Study {
            done: Vec::new(),
            journal,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(run: usize) -> RunSummary {
        RunSummary {
            run,
            seed: 0xdead_beef ^ run as u64,
            mean_error: 0.1 + 1.0 / 3.0 * run as f64,
            final_error: f64::NAN,
            mean_cov_trace: 1e-300,
            mean_plan_time: Duration::from_nanos(123_456_789),
            max_plan_time: Duration::from_secs(2),
            wall_time: Duration::from_nanos(1),
            min_clearance: (run % 2 == 1).then_some(-0.25 * run as f64),
            min_separation_margin: None,
            mean_ospa: 0.7 * run as f64,
            swaps: run,
            missed_share: (run % 3 != 0).then_some(1.0 / 7.0),
            false_updates: 2 * run,
        }
    }

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("uavtrack-resume-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_subset_of_runs_gives_the_study_s_rows() {
        use uavtrack::sim::{MonteCarloSettings, SimSettings, monte_carlo, monte_carlo_runs};
        let problem = crate::experiments::paper_problem(4).unwrap();
        let planner = crate::experiments::config("prune-a", 1).build().unwrap();
        let settings = MonteCarloSettings {
            runs: 6,
            sim: SimSettings {
                steps: 8,
                warm_start: true,
                ..SimSettings::default()
            },
            ..MonteCarloSettings::default()
        };
        let all = monte_carlo(&problem, planner.as_ref(), &settings, &|_| {}).unwrap();
        let seen = Mutex::new(Vec::new());
        let part = monte_carlo_runs(&problem, planner.as_ref(), &settings, &[4, 1], &|s| {
            seen.lock().unwrap().push(s.run)
        })
        .unwrap();
        assert_eq!(part.len(), 2);
        for s in &part {
            let a = &all.runs[s.run];
            assert_eq!(
                (a.seed, a.mean_error.to_bits()),
                (s.seed, s.mean_error.to_bits())
            );
        }
        let mut seen = seen.into_inner().unwrap();
        seen.sort();
        assert_eq!(seen, [1, 4]);
        assert!(monte_carlo_runs(&problem, planner.as_ref(), &settings, &[6], &|_| {}).is_err());
    }

    #[test]
    fn records_round_trip_exactly() {
        let r = RunRecord {
            planner: "local\t\"x\"".into(),
            summary: summary(7),
        };
        let line = r.to_line();
        assert!(line.ends_with('\n'));
        let back = RunRecord::from_line(line.trim_end_matches('\n')).unwrap();
        assert_eq!(back.planner, r.planner);
        assert_eq!(
            back.summary.mean_error.to_bits(),
            r.summary.mean_error.to_bits()
        );
        assert!(back.summary.final_error.is_nan());
        assert_eq!(back.summary.mean_plan_time, r.summary.mean_plan_time);
        // Every cut of the line is rejected.
        let body = line.trim_end_matches('\n');
        for n in 0..body.len() {
            if body.is_char_boundary(n) {
                assert!(RunRecord::from_line(&body[..n]).is_none(), "cut at {n}");
            }
        }
    }

    #[test]
    fn a_truncated_tail_is_dropped_and_cut_off() {
        let d = tmp("tail");
        let p = d.join(JOURNAL_FILE);
        let j = Journal::open(&p, 0).unwrap();
        for r in 0..3 {
            j.append(&RunRecord {
                planner: "beam".into(),
                summary: summary(r),
            });
        }
        j.finish().unwrap();
        let full = std::fs::read(&p).unwrap();
        std::fs::write(&p, &full[..full.len() - 7]).unwrap();
        let (recs, keep) = read_journal(&p).unwrap();
        assert_eq!(recs.len(), 2);
        let j = Journal::open(&p, keep).unwrap();
        j.append(&RunRecord {
            planner: "beam".into(),
            summary: summary(2),
        });
        j.finish().unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), full);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn manifests_name_the_differences() {
        #[derive(Debug)]
        #[allow(dead_code)]
        struct S {
            a: u32,
            b: Vec<u8>,
        }
        let m1 = Manifest::new().with("runs", 10).with_fields(
            "planner",
            &S {
                a: 1,
                b: vec![1, 2],
            },
        );
        let m2 = Manifest::new().with("runs", 12).with_fields(
            "planner",
            &S {
                a: 1,
                b: vec![1, 3],
            },
        );
        assert_eq!(m1.args["planner.b"], "[ 1, 2, ]");
        assert_eq!(m1.args["planner.a"], "1");
        let d: Vec<String> = m1.diff(&m2).into_iter().map(|x| x.0).collect();
        assert_eq!(d, ["planner.b", "runs"]);
        let e = m1.refusal(&m2, Path::new("out")).unwrap();
        assert_eq!(e.key, "--resume");
        assert!(
            e.message.contains("runs: recorded 10, now 12"),
            "{}",
            e.message
        );
        assert!(m1.refusal(&m1.clone(), Path::new("out")).is_none());
    }

    #[test]
    fn a_second_lock_is_refused_and_released_on_drop() {
        let d = tmp("lock");
        let a = DirLock::acquire(&d).unwrap();
        let e = DirLock::acquire(&d).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("--out") && msg.contains(&std::process::id().to_string()),
            "{msg}"
        );
        drop(a);
        let _b = DirLock::acquire(&d).unwrap();
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn study_rules() {
        let d = tmp("study");
        let m = Manifest::new().with("runs", 2);
        let s = open_study(&d, &m, 2, Mode::Fresh).unwrap();
        assert!(s.done.is_empty());
        s.journal.append(&RunRecord {
            planner: "p".into(),
            summary: summary(0),
        });
        s.journal.finish().unwrap();
        // Unfinished: a fresh start is refused, a resume continues.
        let e = open_study(&d, &m, 2, Mode::Fresh).unwrap_err();
        assert!(e.to_string().contains("--resume"), "{e}");
        let other = Manifest::new().with("runs", 3);
        let e = open_study(&d, &other, 3, Mode::Resume).unwrap_err();
        assert!(e.to_string().contains("runs: recorded 2, now 3"), "{e}");
        let s = open_study(&d, &m, 2, Mode::Resume).unwrap();
        assert_eq!(s.done.len(), 1);
        s.journal.append(&RunRecord {
            planner: "p".into(),
            summary: summary(1),
        });
        s.journal.finish().unwrap();
        // Finished: a fresh start replaces it.
        let s = open_study(&d, &other, 3, Mode::Fresh).unwrap();
        assert!(s.done.is_empty());
        assert_eq!(read_journal(&d.join(JOURNAL_FILE)).unwrap().0.len(), 0);
        assert_eq!(
            Manifest::read(&d.join(MANIFEST_FILE)).unwrap(),
            other.with(RECORDS_KEY, 3)
        );
        std::fs::remove_dir_all(&d).unwrap();
    }
}
