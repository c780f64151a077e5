//! Fuzzing of the scenario (TOML) and plan (JSON) parsers on the stable
//! toolchain, as part of the test suite.
//!
//! Every input must end as
//!
//! - a parsed scenario whose numbers are all finite and within
//!   [`uavtrack::scenario::limits`], and whose objective and gradient are
//!   finite at the zero plan and at both corners of the control box (a
//!   finite value whose use overflows is bad input, so the parser must have
//!   refused it), or
//! - a typed [`InputError`] whose key names a key of the file (or
//!   `scenario` / `plan` for the text as a whole),
//!
//! never a panic. The inputs are byte-level mutations of the presets and of
//! the 33 scenario files of `tests/data/reference_objective.json`, and
//! structure-aware generations of out-of-domain values (see
//! `fuzz_support`). The quick tests run a few thousand inputs; the ignored
//! `long_run` runs a million (`UAVTRACK_FUZZ_ITERS` sets the count,
//! `UAVTRACK_FUZZ_SEED` the seed):
//!
//! ```text
//! cargo test --release -p uavtrack --test fuzz_parsers -- --ignored --nocapture
//! ```
//!
//! Every input that once failed is kept in `tests/data/fuzz_regressions/`
//! with its expected outcome in that folder's `EXPECT` file.

mod fuzz_support;

use rand::RngExt;
use rayon::prelude::*;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;
use uavtrack::scenario::limits;
use uavtrack::scenario::presets::PRESETS;
use uavtrack::{InputError, NboObjective, Parametrization, Plan, Problem, Scenario};

/// Top-level keys an error may name.
const TOP_KEYS: &[&str] = &[
    "scenario",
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
];

/// First segment of a dotted key path (`uav[0].sensor.floor` → `uav`).
fn head(key: &str) -> &str {
    let end = key.find(['.', '[']).unwrap_or(key.len());
    &key[..end]
}

/// How one input ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outcome {
    Parsed,
    Refused,
}

/// Checks that an error names a key.
fn check_error(e: &InputError, top: &[&str]) -> Result<(), String> {
    if e.key.is_empty() || e.message.is_empty() {
        return Err(format!("error without key or message: {e:?}"));
    }
    if e.message == "unknown key" || top.contains(&head(&e.key)) {
        Ok(())
    } else {
        Err(format!("error does not name a known key: {e}"))
    }
}

fn all_finite(xs: impl IntoIterator<Item = f64>) -> bool {
    xs.into_iter().all(f64::is_finite)
}

/// Checks an accepted problem: finite, within the limits, and a finite
/// objective and gradient at three plans (when cheap enough to evaluate).
fn check_problem(p: &Problem) -> Result<(), String> {
    let (nu, nt) = (p.uavs.len(), p.targets.len());
    if p.horizon == 0 || p.horizon > limits::MAX_HORIZON {
        return Err(format!("accepted horizon {}", p.horizon));
    }
    if nu == 0 || nu > limits::MAX_UAVS || nt == 0 || nt > limits::MAX_TARGETS {
        return Err(format!("accepted {nu} UAVs and {nt} targets"));
    }
    if p.horizon * nu * nt > limits::MAX_PAIR_STEPS {
        return Err("accepted more pair-steps than MAX_PAIR_STEPS".into());
    }
    let mut nums = vec![p.dt, p.gravity];
    for u in &p.uavs {
        let s = &u.state;
        let l = &u.limits;
        let q = &u.sensor;
        nums.extend([s.x, s.y, s.speed, s.heading, u.altitude]);
        nums.extend([l.speed_min, l.speed_max, l.accel_max, l.bank_max]);
        nums.extend([q.range_noise, q.bearing_noise, q.floor]);
        if !(l.speed_min > 0.0 && l.bank_max < std::f64::consts::FRAC_PI_2 && u.altitude > 0.0) {
            return Err(format!("accepted an out-of-domain UAV: {u:?}"));
        }
    }
    for t in &p.targets {
        nums.extend(t.mean.iter().copied());
        nums.extend(t.cov.iter().copied());
        nums.push(t.process_noise);
    }
    if let Some(d) = &p.discrete {
        if d.accels.is_empty() || d.banks.is_empty() {
            return Err("accepted empty discrete levels".into());
        }
        nums.extend(d.accels.iter().chain(&d.banks).copied());
    }
    if !all_finite(nums) {
        return Err("accepted a non-finite number".into());
    }
    if p.horizon * nu * nt <= 20_000 {
        let mut obj = NboObjective::new(p);
        let (lo, hi) = p.control_bounds();
        let zero = vec![0.0; p.dim()];
        let mut grad = vec![0.0; p.dim()];
        for (name, x) in [("zero", &zero), ("lower", &lo), ("upper", &hi)] {
            let j = obj.value_and_gradient(x, Parametrization::Controls, &mut grad);
            if !j.is_finite() || !all_finite(grad.iter().copied()) {
                return Err(format!(
                    "accepted scenario has J = {j} or a non-finite gradient at the {name} plan"
                ));
            }
        }
    }
    Ok(())
}

/// Parses scenario bytes (lossy UTF-8, as a file reader would refuse
/// invalid UTF-8 before the parser) and checks the outcome.
fn check_scenario(bytes: &[u8]) -> Result<(Outcome, Option<Scenario>), String> {
    let text = String::from_utf8_lossy(bytes);
    let parsed = catch_unwind(AssertUnwindSafe(|| Scenario::from_toml_str(&text)))
        .map_err(|_| "the scenario parser panicked".to_string())?;
    match parsed {
        Ok(s) => {
            catch_unwind(AssertUnwindSafe(|| check_problem(&s.problem)))
                .map_err(|_| "evaluating an accepted scenario panicked".to_string())??;
            Ok((Outcome::Parsed, Some(s)))
        }
        Err(e) => {
            check_error(&e, TOP_KEYS)?;
            Ok((Outcome::Refused, None))
        }
    }
}

/// Parses plan bytes, validates the plan against `problem` and checks the
/// outcome (a validated plan must have a finite objective).
fn check_plan(bytes: &[u8], problem: &Problem) -> Result<Outcome, String> {
    let text = String::from_utf8_lossy(bytes);
    let parsed = catch_unwind(AssertUnwindSafe(|| {
        Plan::from_json_str(&text).and_then(|p| p.validate(problem).map(|()| p))
    }))
    .map_err(|_| "the plan parser panicked".to_string())?;
    match parsed {
        Ok(plan) => {
            let x = plan.to_flat();
            if !all_finite(x.iter().copied()) {
                return Err("accepted a non-finite control".into());
            }
            let mut obj = NboObjective::new(problem);
            let j = obj.value(&x, Parametrization::Controls);
            if !j.is_finite() {
                return Err(format!("accepted plan has J = {j}"));
            }
            Ok(Outcome::Parsed)
        }
        Err(e) => {
            check_error(&e, &["plan", "controls"])?;
            Ok(Outcome::Refused)
        }
    }
}

/// The seed files: presets, the reference scenarios, the regressions.
struct Corpus {
    scenarios: Vec<String>,
    /// (scenario, plan JSON text) pairs.
    plans: Vec<(Problem, String)>,
}

fn corpus() -> Corpus {
    let mut scenarios: Vec<String> = PRESETS.iter().map(|p| p.2.to_string()).collect();
    let mut plans = Vec::new();
    let reference: serde_json::Value =
        serde_json::from_str(include_str!("data/reference_objective.json")).unwrap();
    for case in reference.as_array().unwrap() {
        let toml = case["scenario_toml"].as_str().unwrap().to_string();
        let problem = Scenario::from_toml_str(&toml).unwrap().problem;
        let plan = serde_json::json!({"controls": case["controls"]}).to_string();
        plans.push((problem, plan));
        scenarios.push(toml);
    }
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz_regressions");
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            scenarios.push(String::from_utf8_lossy(&std::fs::read(&path).unwrap()).into_owned());
        }
    }
    Corpus { scenarios, plans }
}

/// Input `i` of the loop seeded by `seed`: what kind, and its bytes.
fn input(corpus: &Corpus, seed: u64, i: u64) -> (u8, Vec<u8>, usize) {
    let mut rng = fuzz_support::rng(seed ^ i.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let c = &corpus.scenarios;
    match rng.random_range(0..10) {
        0..=3 => {
            let a = &c[rng.random_range(0..c.len())];
            let b = &c[rng.random_range(0..c.len())];
            (
                0,
                fuzz_support::mutate_bytes(&mut rng, a.as_bytes(), b.as_bytes()),
                0,
            )
        }
        4..=6 => (1, fuzz_support::scenario(&mut rng).into_bytes(), 0),
        7 | 8 => {
            let k = rng.random_range(0..corpus.plans.len());
            let (_, text) = &corpus.plans[k];
            let other = &corpus.plans[rng.random_range(0..corpus.plans.len())].1;
            (
                2,
                fuzz_support::mutate_bytes(&mut rng, text.as_bytes(), other.as_bytes()),
                k,
            )
        }
        _ => {
            let k = rng.random_range(0..corpus.plans.len());
            let p = &corpus.plans[k].0;
            (
                3,
                fuzz_support::plan(&mut rng, p.uavs.len(), p.horizon).into_bytes(),
                k,
            )
        }
    }
}

/// Counts per input kind: (parsed, refused).
#[derive(Debug, Default, Clone, Copy)]
struct Tally {
    counts: [[u64; 2]; 4],
}

impl Tally {
    fn add(&mut self, kind: u8, o: Outcome) {
        self.counts[kind as usize][usize::from(o == Outcome::Refused)] += 1;
    }
    fn merge(mut self, o: Tally) -> Tally {
        for k in 0..4 {
            for j in 0..2 {
                self.counts[k][j] += o.counts[k][j];
            }
        }
        self
    }
}

/// Runs inputs `0..n` of the loop seeded by `seed`; panics on the first
/// failure with the input saved to a temporary file.
fn run_loop(seed: u64, n: u64) -> Tally {
    let corpus = corpus();
    let failures = Mutex::new(Vec::new());
    let tally = (0..n)
        .into_par_iter()
        .fold(Tally::default, |mut t, i| {
            let (kind, bytes, k) = input(&corpus, seed, i);
            let r = if kind < 2 {
                check_scenario(&bytes).map(|(o, _)| o)
            } else {
                check_plan(&bytes, &corpus.plans[k].0)
            };
            match r {
                Ok(o) => t.add(kind, o),
                Err(msg) => failures.lock().unwrap().push((i, kind, msg, bytes)),
            }
            t
        })
        .reduce(Tally::default, Tally::merge);
    let failures = failures.into_inner().unwrap();
    if let Some((i, kind, msg, bytes)) = failures.iter().min_by_key(|f| f.0) {
        let dir = std::env::temp_dir().join("uavtrack-fuzz-failures");
        std::fs::create_dir_all(&dir).unwrap();
        let ext = if *kind < 2 { "toml" } else { "json" };
        let path = dir.join(format!("seed{seed}-input{i}.{ext}"));
        std::fs::write(&path, bytes).unwrap();
        panic!(
            "{} of {n} inputs failed; first: input {i} (seed {seed}): {msg}; saved to {}",
            failures.len(),
            path.display()
        );
    }
    tally
}

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

#[test]
fn mutated_and_generated_inputs_parse_or_name_the_key() {
    let seed = env_u64("UAVTRACK_FUZZ_SEED", 20261215);
    let t = run_loop(seed, env_u64("UAVTRACK_FUZZ_QUICK", 4_000));
    // The loop must exercise both outcomes of every input kind, or it
    // tests nothing.
    for (k, [parsed, refused]) in t.counts.iter().enumerate() {
        assert!(
            *parsed > 0 && *refused > 0,
            "kind {k}: {parsed} parsed, {refused} refused"
        );
    }
}

/// The million-input run recorded in BENCHMARKS.md.
#[test]
#[ignore = "long run (3 to 11 minutes in release on 2 cores); see BENCHMARKS.md"]
fn long_run() {
    let seed = env_u64("UAVTRACK_FUZZ_SEED", 1);
    let n = env_u64("UAVTRACK_FUZZ_ITERS", 1_000_000);
    let start = Instant::now();
    let t = run_loop(seed, n);
    let names = [
        "mutated scenario",
        "generated scenario",
        "mutated plan",
        "generated plan",
    ];
    println!(
        "fuzz long run: seed {seed}, {n} inputs in {:.1} s",
        start.elapsed().as_secs_f64()
    );
    for (name, [parsed, refused]) in names.iter().zip(t.counts) {
        println!("  {name:<20} {parsed:>9} parsed {refused:>9} refused");
    }
}

/// Every input that once failed, with its expected outcome: `ok`, or the
/// key of the expected error (`EXPECT`, one `file outcome` per line).
/// Plans (`.json`) are checked against the `paper` preset.
#[test]
fn regressions() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz_regressions");
    let manifest = std::fs::read_to_string(dir.join("EXPECT")).unwrap();
    let paper = Scenario::preset("paper").unwrap().problem;
    let mut n = 0;
    for line in manifest.lines() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (file, expect) = line.split_once(char::is_whitespace).unwrap();
        let expect = expect.trim();
        let bytes = std::fs::read(dir.join(file)).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        let got = if file.ends_with(".json") {
            check_plan(&bytes, &paper).unwrap_or_else(|m| panic!("{file}: {m}"));
            Plan::from_json_str(&text).and_then(|p| p.validate(&paper))
        } else {
            check_scenario(&bytes).unwrap_or_else(|m| panic!("{file}: {m}"));
            Scenario::from_toml_str(&text).map(|_| ())
        };
        match (expect, got) {
            ("ok", Ok(())) => {}
            ("ok", Err(e)) => panic!("{file}: expected ok, got {e}"),
            (key, Ok(())) => panic!("{file}: expected an error on {key}, got ok"),
            (key, Err(e)) => assert_eq!(e.key, key, "{file}: {e}"),
        }
        n += 1;
    }
    let files = std::fs::read_dir(&dir).unwrap().count() - 1;
    assert_eq!(
        n, files,
        "every file of fuzz_regressions/ is listed in EXPECT"
    );
}

/// Every magnitude limit of `scenario::limits` at its extreme, in every
/// combination: the objective and its gradient stay finite (the claim of
/// the limits' documentation). The noise-like values (prior stds, process
/// and sensor noises) share one scale per case, all smallest or all
/// largest: mixing 1e-12 with 1e12 is ill-conditioning, not overflow (see
/// the limits' documentation and `tests/hostile.rs` of the CLI).
#[test]
fn scenarios_at_every_limit_stay_finite() {
    let mut rng = fuzz_support::rng(7);
    let pick = |rng: &mut rand_chacha::ChaCha8Rng, lo: f64, hi: f64| {
        if rng.random_bool(0.5) { lo } else { hi }
    };
    for case in 0..400 {
        let large = rng.random_bool(0.5);
        let (std, q, floor, noise) = if large {
            (
                limits::MAX_STD,
                limits::MAX_NOISE,
                limits::MAX_NOISE,
                limits::MAX_NOISE,
            )
        } else {
            (limits::MIN_STD, 0.0, limits::MIN_SENSOR_STD, 0.0)
        };
        let dt = pick(&mut rng, limits::MIN_DT, limits::MAX_DT);
        let g = pick(&mut rng, 1e-300, limits::MAX_GRAVITY);
        let h = [1usize, 2, 50][case % 3];
        let mut s = format!("dt = {dt:e}\nhorizon = {h}\ngravity = {g:e}\n");
        s.push_str(["", "[objective]\nkind = \"position\"\n"][case % 2]);
        for _ in 0..rng.random_range(1..=2) {
            let pos = limits::MAX_POSITION;
            let (x, y) = (pick(&mut rng, -pos, pos), pick(&mut rng, -pos, pos));
            let vmin = pick(&mut rng, limits::MIN_SPEED, limits::MAX_SPEED);
            let vmax = pick(&mut rng, vmin, limits::MAX_SPEED);
            let alt = pick(&mut rng, limits::MIN_ALTITUDE, limits::MAX_ALTITUDE);
            s.push_str(&format!(
                "[[uav]]\nx = {x:e}\ny = {y:e}\nspeed = {vmin:e}\nheading_deg = {:e}\naltitude = {alt:e}\nspeed_min = {vmin:e}\nspeed_max = {vmax:e}\naccel_max = {:e}\nbank_max_deg = {:e}\n[uav.sensor]\nrange_noise = {noise:e}\nbearing_noise = {noise:e}\nfloor = {floor:e}\n",
                pick(&mut rng, -limits::MAX_HEADING_DEG, limits::MAX_HEADING_DEG),
                pick(&mut rng, 0.0, limits::MAX_ACCEL),
                pick(&mut rng, 0.0, limits::MAX_BANK_DEG),
            ));
        }
        for _ in 0..rng.random_range(1..=2) {
            let pos = limits::MAX_POSITION;
            let v = limits::MAX_SPEED;
            s.push_str(&format!(
                "[[target]]\nx = {:e}\ny = {:e}\nvx = {:e}\nvy = {:e}\nprocess_noise = {q:e}\npos_std = {std:e}\nvel_std = {std:e}\n",
                pick(&mut rng, -pos, pos),
                pick(&mut rng, -pos, pos),
                pick(&mut rng, -v, v),
                pick(&mut rng, -v, v),
            ));
        }
        let s = Scenario::from_toml_str(&s).unwrap_or_else(|e| panic!("case {case}: {e}\n{s}"));
        check_problem(&s.problem).unwrap_or_else(|m| panic!("case {case}: {m}\n{s:?}"));
    }
}

/// The limits named in the issue: the horizon of `--horizon 4611686018427387904`
/// and `pos_std = 1e300` are input errors naming the key and the limit.
#[test]
fn the_issue_examples_are_input_errors() {
    let paper = uavtrack::scenario::presets::toml("paper").unwrap();
    let e =
        Scenario::from_toml_str(&paper.replace("horizon = 10", "horizon = 4611686018427387904"))
            .unwrap_err();
    assert_eq!(
        e.to_string(),
        "horizon: must be <= 1000 (scenario::limits::MAX_HORIZON), got 4611686018427387904"
    );
    let e = Scenario::preset("paper")
        .unwrap()
        .with_horizon(4611686018427387904)
        .unwrap_err();
    assert_eq!(e.key, "horizon");
    assert!(e.message.contains("1000"), "{e}");
    let e =
        Scenario::from_toml_str(&paper.replace("pos_std = 10.0", "pos_std = 1e300")).unwrap_err();
    assert_eq!(e.key, "target[0].pos_std");
    assert!(e.message.contains("<= 1e12"), "{e}");
}
