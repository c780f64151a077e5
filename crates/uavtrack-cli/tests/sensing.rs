//! The closed loop with sensing limits (spec §10) through the CLI: the
//! sensing columns of `steps.csv` and `runs.csv`, `--blind-to`, and a
//! Monte Carlo study with clutter and `gnn` identical for 1 and 2 threads.

mod common;
use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

const SCENARIO: &str = "name = \"sensing\"\ndt = 1.0\nhorizon = 3\n\
     [[uav]]\nx = 0.0\ny = 0.0\nspeed = 10.0\nheading_deg = 0.0\naltitude = 30.0\nspeed_min = 5.0\nspeed_max = 15.0\naccel_max = 2.0\nbank_max_deg = 20.0\n\
     [uav.sensor]\nmax_range = 150.0\nfov_deg = 240.0\ndetection_probability = 0.8\nclutter_rate = 2.0\n\
     [[uav]]\nx = 0.0\ny = 40.0\nspeed = 10.0\nheading_deg = 0.0\naltitude = 40.0\nspeed_min = 5.0\nspeed_max = 15.0\naccel_max = 2.0\nbank_max_deg = 20.0\n\
     [uav.sensor]\nmax_range = 150.0\ndetection_probability = 0.9\nclutter_rate = 1.0\n\
     [[target]]\nx = 60.0\ny = 0.0\nvx = 0.5\nvy = 0.0\nprocess_noise = 0.1\npos_std = 10.0\nvel_std = 2.0\n\
     [[target]]\nx = 40.0\ny = 50.0\nvx = 0.0\nvy = -1.0\nprocess_noise = 0.05\npos_std = 8.0\nvel_std = 1.0\n\
     [tracker]\nassociation = \"gnn\"\ngate_probability = 0.99\n";

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_uavtrack"))
        .args(args)
        .output()
        .unwrap()
}

fn ok(o: &Output) -> Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The rows of a CSV file, without the columns named in `skip`.
fn rows(path: &Path, skip: &[&str]) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let keep: Vec<bool> = header.iter().map(|h| !skip.contains(&h.as_str())).collect();
    let body = lines
        .map(|l| {
            l.split(',')
                .zip(&keep)
                .filter(|(_, k)| **k)
                .map(|(v, _)| v.to_string())
                .collect()
        })
        .collect();
    (header, body)
}

#[test]
fn closed_loop_with_clutter_through_the_cli() {
    let dir = common::scratch("sensing");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("sensing.toml");
    std::fs::write(&file, SCENARIO).unwrap();
    let f = file.to_str().unwrap();
    let out = |n: &str| dir.join(n).to_str().unwrap().to_string();

    // simulate: the sensing columns last, the scans' misses and false alarms.
    let (o1, o2) = (out("sim"), out("sim-blind"));
    let base = [
        "simulate",
        "--scenario",
        f,
        "--solver",
        "local",
        "--steps",
        "25",
        "--json",
    ];
    let aware = ok(&run(&[&base[..], &["--out", &o1]].concat()));
    assert_eq!(aware["planner_view"], "aware");
    let (header, body) = rows(&dir.join("sim/steps.csv"), &[]);
    assert_eq!(
        header[header.len() - 4..],
        ["ospa_m", "swaps", "missed_share", "false_updates"]
    );
    assert_eq!(body.len(), 26);
    // Step 0: no scan yet, an empty missed share.
    assert_eq!(body[0][header.len() - 2], "");
    let ospa: f64 = aware["ospa_m"].as_f64().unwrap();
    assert!(ospa > 0.0 && ospa <= 100.0, "{aware}");
    let missed = aware["missed_share"].as_f64().unwrap();
    assert!(missed > 0.0 && missed < 0.5, "{aware}");
    let blind = ok(&run(
        &[&base[..], &["--out", &o2, "--blind-to", "sensing"]].concat()
    ));
    assert_eq!(blind["planner_view"], "blind-sensing");
    // --blind and --blind-to together, or a bad value: exit 2.
    let both = run(&[&base[..], &["--out", &o2, "--blind", "--blind-to", "all"]].concat());
    assert_eq!(both.status.code(), Some(2));
    let bad = run(&[&base[..], &["--out", &o2, "--blind-to", "wind"]].concat());
    assert_eq!(bad.status.code(), Some(2));

    // montecarlo: the same numbers for 1 and 2 threads.
    let timing = ["mean_plan_time_s", "max_plan_time_s", "wall_time_s"];
    let mut tables = Vec::new();
    for threads in ["1", "2"] {
        let o = out(&format!("mc{threads}"));
        let v = ok(&run(&[
            "--threads",
            threads,
            "montecarlo",
            "--scenario",
            f,
            "--solver",
            "local",
            "--runs",
            "4",
            "--steps",
            "15",
            "--quiet",
            "--json",
            "--blind-to",
            "all",
            "--out",
            &o,
        ]));
        assert_eq!(v["planner_view"], "blind-all");
        tables.push(rows(&Path::new(&o).join("runs.csv"), &timing));
    }
    assert_eq!(tables[0], tables[1]);
    let (header, body) = &tables[0];
    assert_eq!(
        header[header.len() - 4..],
        ["ospa_m", "swaps", "missed_share", "false_updates"]
    );
    assert_eq!(body.len(), 4);
    std::fs::remove_dir_all(&dir).ok();
}
