//! Input generators of the fuzz tests: byte-level mutation of seed files and
//! structure-aware generation of out-of-domain values, for scenario TOML
//! and plan JSON text. Shared by `tests/fuzz_parsers.rs` and the CLI crate's
//! `tests/fuzz_cli.rs` (through `#[path]`), so both fuzz the same inputs.
//!
//! Everything is driven by one seeded [`ChaCha8Rng`]: a failing input is
//! reproduced by its seed and index, and kept in
//! `tests/data/fuzz_regressions/`.

#![allow(dead_code)]

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The generator of every fuzz loop.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Number literals (TOML and JSON spellings) outside every domain.
pub const HOSTILE_NUMBERS: &[&str] = &[
    "nan",
    "+nan",
    "-nan",
    "inf",
    "+inf",
    "-inf",
    "1e300",
    "-1e300",
    "1e308",
    "1.7976931348623157e308",
    "1e309",
    "-1e309",
    "1e-300",
    "5e-324",
    "-5e-324",
    "0",
    "0.0",
    "-0.0",
    "-1",
    "-1e-9",
    "1e-13",
    "1e13",
    "89.999999",
    "90",
    "1e5",
    "100001",
    "9223372036854775807",
    "-9223372036854775808",
    "4611686018427387904",
    "18446744073709551616",
    "0x7fffffffffffffff",
    "0b1",
    "0o7",
    "1_000",
    "1e",
    "--1",
    ".5",
    "5.",
];

/// Non-number values: wrong types, empty and nested arrays, tables.
pub fn hostile_value(rng: &mut ChaCha8Rng) -> String {
    match rng.random_range(0..14) {
        0 => "\"text\"".into(),
        1 => "true".into(),
        2 => "[]".into(),
        3 => "[1.0, 2.0]".into(),
        4 => "{}".into(),
        5 => "{ x = 1 }".into(),
        6 => "1979-05-27T07:32:00Z".into(),
        7 => "''".into(),
        8 => {
            let d = rng.random_range(1..400);
            format!("{}1{}", "[".repeat(d), "]".repeat(d))
        }
        9 => {
            let d = rng.random_range(1..400);
            format!("{}1{}", "{a = ".repeat(d), "}".repeat(d))
        }
        10 => format!("\"{}\"", "x".repeat(rng.random_range(200..5_000))),
        11 => format!(
            "[{}]",
            vec!["1.0"; rng.random_range(1_000..1_100)].join(",")
        ),
        12 => "\"\\u0000\\n\"".into(),
        _ => HOSTILE_NUMBERS[rng.random_range(0..HOSTILE_NUMBERS.len())].into(),
    }
}

/// A hostile number or value.
pub fn hostile(rng: &mut ChaCha8Rng) -> String {
    if rng.random_bool(0.6) {
        HOSTILE_NUMBERS[rng.random_range(0..HOSTILE_NUMBERS.len())].into()
    } else {
        hostile_value(rng)
    }
}

/// Byte-level mutation of `text`: bit flips, inserted and deleted bytes,
/// a splice from `other`, duplicated, deleted and swapped lines. Applies one
/// to four mutations; the result may be invalid UTF-8, so it is returned as
/// bytes.
pub fn mutate_bytes(rng: &mut ChaCha8Rng, text: &[u8], other: &[u8]) -> Vec<u8> {
    let mut b = text.to_vec();
    for _ in 0..rng.random_range(1..=4) {
        let n = b.len();
        match rng.random_range(0..10) {
            0 if n > 0 => {
                let i = rng.random_range(0..n);
                b[i] ^= 1 << rng.random_range(0..8);
            }
            1 => {
                let i = rng.random_range(0..=n);
                let byte = if rng.random_bool(0.5) {
                    b"[]{}=\"'.,#\n-+e0123456789"[rng.random_range(0..24)]
                } else {
                    rng.random()
                };
                b.insert(i, byte);
            }
            2 if n > 0 => {
                let i = rng.random_range(0..n);
                let len = rng.random_range(1..=(n - i).min(16));
                b.drain(i..i + len);
            }
            3 if !other.is_empty() => {
                let i = rng.random_range(0..=n);
                let s = rng.random_range(0..other.len());
                let len = rng.random_range(1..=(other.len() - s).min(200));
                b.splice(i..i, other[s..s + len].iter().copied());
            }
            4..=6 => {
                let mut lines: Vec<Vec<u8>> =
                    b.split(|&c| c == b'\n').map(<[u8]>::to_vec).collect();
                let m = lines.len();
                let i = rng.random_range(0..m);
                match rng.random_range(0..3) {
                    0 => {
                        let l = lines[i].clone();
                        lines.insert(i, l);
                    }
                    1 if m > 1 => {
                        lines.remove(i);
                    }
                    _ => {
                        let j = rng.random_range(0..m);
                        lines.swap(i, j);
                    }
                }
                b = lines.join(&b'\n');
            }
            _ => {
                // Replace one number token with a hostile literal.
                let spans = number_spans(&b);
                if !spans.is_empty() {
                    let (s, e) = spans[rng.random_range(0..spans.len())];
                    let v = hostile(rng);
                    b.splice(s..e, v.bytes());
                }
            }
        }
    }
    b
}

/// Byte ranges of number-like tokens (digits, sign, `.`, `e`).
fn number_spans(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let start_ok = b[i].is_ascii_digit()
            || ((b[i] == b'-' || b[i] == b'+') && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        if start_ok && (i == 0 || !b[i - 1].is_ascii_alphanumeric() && b[i - 1] != b'_') {
            let s = i;
            i += 1;
            while i < b.len()
                && (b[i].is_ascii_digit()
                    || matches!(b[i], b'.' | b'e' | b'E' | b'-' | b'+' | b'_'))
            {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

/// The keys of a scenario, by section, with a valid value each.
const TOP: &[(&str, &str)] = &[
    ("name", "\"gen\""),
    ("dt", "1.0"),
    ("horizon", "4"),
    ("gravity", "9.81"),
];
const UAV: &[(&str, &str)] = &[
    ("x", "0.0"),
    ("y", "0.0"),
    ("speed", "10.0"),
    ("heading_deg", "0.0"),
    ("altitude", "50.0"),
    ("speed_min", "5.0"),
    ("speed_max", "15.0"),
    ("accel_max", "5.0"),
    ("bank_max_deg", "5.0"),
];
const SENSOR: &[(&str, &str)] = &[
    ("range_noise", "0.1"),
    ("bearing_noise", "0.0314"),
    ("floor", "1.0"),
];
const TARGET: &[(&str, &str)] = &[
    ("x", "40.0"),
    ("y", "40.0"),
    ("vx", "1.0"),
    ("vy", "0.5"),
    ("process_noise", "0.5"),
    ("pos_std", "10.0"),
    ("vel_std", "2.0"),
];

/// Writes `key = value` lines, replacing each value by a hostile one with
/// probability `p`, dropping a key or duplicating it now and then, and
/// adding an unknown key.
fn section(rng: &mut ChaCha8Rng, out: &mut String, keys: &[(&str, &str)], p: f64) {
    for (k, v) in keys {
        let r: f64 = rng.random();
        if r < 0.02 {
            continue; // missing key
        }
        let value = if rng.random_bool(p) {
            hostile(rng)
        } else {
            (*v).to_string()
        };
        out.push_str(&format!("{k} = {value}\n"));
        if r > 0.99 {
            out.push_str(&format!("{k} = {value}\n")); // duplicate key
        }
    }
    if rng.random_bool(0.02) {
        let name = if rng.random_bool(0.5) {
            "colour".to_string()
        } else {
            "k".repeat(rng.random_range(1..2_000))
        };
        out.push_str(&format!("{name} = 1\n"));
    }
}

/// A generated scenario: the valid skeleton of the spec with out-of-domain
/// values, missing, duplicate and unknown keys, and sizes (UAVs, targets,
/// levels, horizon) around and beyond the limits.
pub fn scenario(rng: &mut ChaCha8Rng) -> String {
    let mut s = String::new();
    // Each value is hostile with a small probability, so that most
    // scenarios carry one or two faults, some none.
    let p = [0.0, 0.02, 0.05, 0.2][rng.random_range(0..4)];
    section(rng, &mut s, TOP, p);
    if rng.random_bool(0.1) {
        let h = [0u64, 1, 99_999, 100_000, 100_001, 1 << 40, u64::MAX >> 1][rng.random_range(0..7)];
        s.push_str(&format!("horizon = {h}\n"));
    }
    if rng.random_bool(0.7) {
        let kind = ["\"trace\"", "\"position\"", "\"Trace\"", "1", "[]"][rng.random_range(0..5)];
        s.push_str(&format!("[objective]\nkind = {kind}\n"));
    }
    if rng.random_bool(0.7) {
        let levels = |rng: &mut ChaCha8Rng, max: f64| -> String {
            let n = [0usize, 1, 2, 6, 1_024, 1_025][rng.random_range(0..6)];
            let v: Vec<String> = (0..n)
                .map(|i| {
                    if rng.random_bool(p) {
                        hostile(rng)
                    } else {
                        format!("{}", -max + 2.0 * max * i as f64 / n.max(2) as f64)
                    }
                })
                .collect();
            format!("[{}]", v.join(", "))
        };
        s.push_str(&format!(
            "[discrete]\naccels = {}\nbanks_deg = {}\n",
            levels(rng, 5.0),
            levels(rng, 5.0)
        ));
    }
    // Sizes beyond the limits are rare: they cost time, not coverage.
    let count = |rng: &mut ChaCha8Rng| {
        if rng.random_bool(0.005) {
            [1_000usize, 1_001][rng.random_range(0..2)]
        } else {
            [0usize, 1, 1, 1, 2, 3][rng.random_range(0..6)]
        }
    };
    let n_uav = count(rng);
    for _ in 0..n_uav {
        s.push_str("[[uav]]\n");
        section(rng, &mut s, UAV, p);
        if rng.random_bool(0.5) {
            s.push_str("[uav.sensor]\n");
            section(rng, &mut s, SENSOR, p * 2.0);
        }
    }
    let n_target = count(rng);
    for _ in 0..n_target {
        s.push_str("[[target]]\n");
        section(rng, &mut s, TARGET, p);
    }
    if rng.random_bool(0.01) {
        // Deep dotted key / nested tables.
        let d = rng.random_range(10..2_000);
        s.push_str(&format!("{} = 1\n", vec!["a"; d].join(".")));
    }
    s
}

/// A generated plan for a problem with `n_uav` UAVs and horizon `h`: the
/// right shape most of the time, hostile values, wrong shapes, wrong types,
/// extra keys and deep nesting otherwise.
pub fn plan(rng: &mut ChaCha8Rng, n_uav: usize, h: usize) -> String {
    let p = [0.0, 0.05, 0.2][rng.random_range(0..3)];
    let rows = match rng.random_range(0..20) {
        0 => 0,
        1 => n_uav + 1,
        2 if rng.random_bool(0.05) => 1_001,
        _ => n_uav,
    };
    let json_hostile = |rng: &mut ChaCha8Rng| -> String {
        match rng.random_range(0..16) {
            0 => "NaN".into(),
            1 => "Infinity".into(),
            2 => "-Infinity".into(),
            3 => "1e400".into(),
            4 => "-1e400".into(),
            5 => "1e308".into(),
            6 => "null".into(),
            7 => "\"1.0\"".into(),
            8 => "[]".into(),
            9 => "{}".into(),
            10 => "true".into(),
            11 => "90".into(),
            12 => "-90.0".into(),
            13 => {
                let d = rng.random_range(1..300);
                format!("{}0{}", "[".repeat(d), "]".repeat(d))
            }
            14 => "5e-324".into(),
            _ => "-0.0".into(),
        }
    };
    let mut out = String::from("{\"controls\": [");
    for j in 0..rows {
        if j > 0 {
            out.push(',');
        }
        let steps = match rng.random_range(0..1_000) {
            0..=49 => 0,
            50..=99 => h + 1,
            100..=149 => h.saturating_sub(1),
            150 if rows < 10 => 100_001,
            _ => h,
        };
        out.push('[');
        for k in 0..steps {
            if k > 0 {
                out.push(',');
            }
            let a = if rng.random_bool(p) {
                json_hostile(rng)
            } else {
                format!("{}", rng.random_range(-5.0..=5.0))
            };
            let b = if rng.random_bool(p) {
                json_hostile(rng)
            } else {
                format!("{}", rng.random_range(-5.0..=5.0))
            };
            match rng.random_range(0..50) {
                0 => out.push_str(&format!("{{\"accel\": {a}}}")),
                1 => out.push_str(&format!("{{\"accel\": {a}, \"bank_deg\": {b}, \"x\": 1}}")),
                2 => out.push_str(&format!(
                    "{{\"accel\": {a}, \"accel\": {a}, \"bank_deg\": {b}}}"
                )),
                3 => out.push_str(&format!("[{a}, {b}]")),
                _ => out.push_str(&format!("{{\"accel\": {a}, \"bank_deg\": {b}}}")),
            }
        }
        out.push(']');
    }
    out.push_str("]}");
    out
}
