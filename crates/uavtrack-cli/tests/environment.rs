//! `evaluate` in an environment (spec §9) against an independent
//! re-computation written here, straight from the spec's formulas (plain
//! arrays; none of the library's physics, sensor or filter code): J,
//! `feasible` and `violation` on every combination of wind, occluders,
//! no-fly discs and separation.

mod common;
use serde_json::Value;
use std::process::Command;

const DT: f64 = 1.0;
const G: f64 = 9.81;
const H: usize = 6;

struct Uav {
    x: f64,
    y: f64,
    v: f64,
    th: f64,
    h: f64,
}

struct Disc {
    c: [f64; 2],
    r: f64,
    no_fly: bool,
    occludes: bool,
}

/// Scenario TOML of one combination.
fn scenario(wind: bool, occ: bool, nofly: bool, sep: bool) -> (String, Vec<Disc>) {
    let mut t = String::from(
        "name = \"env\"\ndt = 1.0\nhorizon = 6\n\
         [[uav]]\nx = 0.0\ny = 0.0\nspeed = 10.0\nheading_deg = 0.0\naltitude = 30.0\nspeed_min = 5.0\nspeed_max = 15.0\naccel_max = 2.0\nbank_max_deg = 20.0\n\
         [[uav]]\nx = 0.0\ny = 40.0\nspeed = 10.0\nheading_deg = 0.0\naltitude = 40.0\nspeed_min = 5.0\nspeed_max = 15.0\naccel_max = 2.0\nbank_max_deg = 20.0\n\
         [[target]]\nx = 100.0\ny = 0.0\nvx = 0.5\nvy = 0.0\nprocess_noise = 0.1\npos_std = 10.0\nvel_std = 2.0\n\
         [[target]]\nx = 60.0\ny = 70.0\nvx = 0.0\nvy = -1.0\nprocess_noise = 0.05\npos_std = 8.0\nvel_std = 1.0\n",
    );
    let mut discs = Vec::new();
    if wind {
        t.push_str("[wind]\nvx = 2.0\nvy = -1.5\n");
    }
    if sep {
        t.push_str("[constraints]\nmin_separation = 35.0\n");
    }
    if occ {
        // Blocks UAV 0's view of target 0 for the first steps.
        t.push_str("[[obstacle]]\nx = 50.0\ny = 4.0\nradius = 8.0\nno_fly = false\n");
        discs.push(Disc {
            c: [50.0, 4.0],
            r: 8.0,
            no_fly: false,
            occludes: true,
        });
    }
    if nofly {
        t.push_str("[[obstacle]]\nx = 45.0\ny = -7.0\nradius = 10.0\noccludes = false\n");
        discs.push(Disc {
            c: [45.0, -7.0],
            r: 10.0,
            no_fly: true,
            occludes: false,
        });
    }
    if occ && nofly {
        // Both (the defaults), between UAV 1 and target 1.
        t.push_str("[[obstacle]]\nx = 45.0\ny = 55.0\nradius = 6.0\n");
        discs.push(Disc {
            c: [45.0, 55.0],
            r: 6.0,
            no_fly: true,
            occludes: true,
        });
    }
    (t, discs)
}

/// The plan: UAV 0 speeds up straight, UAV 1 turns right towards it.
fn controls() -> [[(f64, f64); H]; 2] {
    let mut u = [[(-0.5, -15.0); H]; 2];
    for (k, a) in u[0].iter_mut().enumerate() {
        *a = (1.0, 2.0 - k as f64);
    }
    u
}

fn seg_dist(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let (abx, aby) = (b[0] - a[0], b[1] - a[1]);
    let l2 = abx * abx + aby * aby;
    let t = if l2 > 0.0 {
        (((c[0] - a[0]) * abx + (c[1] - a[1]) * aby) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((a[0] + t * abx - c[0]).powi(2) + (a[1] + t * aby - c[1]).powi(2)).sqrt()
}

type M4 = [[f64; 4]; 4];

fn inv4(m: M4) -> M4 {
    let mut a = m;
    let mut b = [[0.0; 4]; 4];
    for (i, row) in b.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for col in 0..4 {
        let piv = (col..4)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap();
        a.swap(col, piv);
        b.swap(col, piv);
        let d = a[col][col];
        for k in 0..4 {
            a[col][k] /= d;
            b[col][k] /= d;
        }
        for r in 0..4 {
            if r != col {
                let f = a[r][col];
                for k in 0..4 {
                    a[r][k] -= f * a[col][k];
                    b[r][k] -= f * b[col][k];
                }
            }
        }
    }
    b
}

/// J, feasible, violation straight from spec §1–3 and §9.
fn reference(wind: bool, sep: bool, discs: &[Disc]) -> (f64, bool, f64) {
    let w = if wind { [2.0, -1.5] } else { [0.0, 0.0] };
    let d_min = if sep { 35.0 } else { 0.0 };
    let mut uavs = [
        Uav {
            x: 0.0,
            y: 0.0,
            v: 10.0,
            th: 0.0,
            h: 30.0,
        },
        Uav {
            x: 0.0,
            y: 40.0,
            v: 10.0,
            th: 0.0,
            h: 40.0,
        },
    ];
    let u = controls();
    // UAV positions at steps 1..H.
    let mut pos = [[[0.0; 2]; 2]; H];
    let mut violation: f64 = 0.0;
    for k in 0..H {
        // Positions at the start of step k: the segments flown in it end
        // at pos[k] (spec §9 v3).
        let from: [[f64; 2]; 2] = [[uavs[0].x, uavs[0].y], [uavs[1].x, uavs[1].y]];
        for (j, s) in uavs.iter_mut().enumerate() {
            let (a, bank_deg) = u[j][k];
            let x = s.x + (s.v * s.th.cos() + w[0]) * DT;
            let y = s.y + (s.v * s.th.sin() + w[1]) * DT;
            let th = s.th + G * DT * bank_deg.to_radians().tan() / s.v;
            s.v = (s.v + a * DT).clamp(5.0, 15.0);
            (s.x, s.y, s.th) = (x, y, th);
            pos[k][j] = [x, y];
        }
        for (a, b) in from.iter().zip(&pos[k]) {
            for d in discs.iter().filter(|d| d.no_fly) {
                violation = violation.max(d.r - seg_dist(*a, *b, d.c));
            }
        }
        if d_min > 0.0 {
            // Closest approach: the relative motion is linear, so it is the
            // distance from the origin to the relative segment.
            let r0 = [from[0][0] - from[1][0], from[0][1] - from[1][1]];
            let r1 = [pos[k][0][0] - pos[k][1][0], pos[k][0][1] - pos[k][1][1]];
            violation = violation.max(d_min - seg_dist(r0, r1, [0.0, 0.0]));
        }
    }
    let targets = [
        ([100.0, 0.0, 0.5, 0.0], 0.1, 10.0, 2.0),
        ([60.0, 70.0, 0.0, -1.0], 0.05, 8.0, 1.0),
    ];
    let (range_noise, bearing_noise, floor) = (0.1, 0.0314, 1.0);
    let mut j_total = 0.0;
    for (xi0, q, ps, vs) in targets {
        let mut xi = xi0;
        let mut p: M4 = [[0.0; 4]; 4];
        for (i, s) in [ps * ps, ps * ps, vs * vs, vs * vs].into_iter().enumerate() {
            p[i][i] = s;
        }
        for step_pos in &pos {
            // Pp = F P Fᵀ + Q.
            let f = |m: &M4| -> M4 {
                let mut fm = *m;
                for c in 0..4 {
                    fm[0][c] = m[0][c] + DT * m[2][c];
                    fm[1][c] = m[1][c] + DT * m[3][c];
                }
                let mut out = fm;
                for r in 0..4 {
                    out[r][0] = fm[r][0] + DT * fm[r][2];
                    out[r][1] = fm[r][1] + DT * fm[r][3];
                }
                out
            };
            let mut pp = f(&p);
            let (t3, t2) = (DT.powi(3) / 3.0, DT.powi(2) / 2.0);
            for i in 0..2 {
                pp[i][i] += q * t3;
                pp[i][i + 2] += q * t2;
                pp[i + 2][i] += q * t2;
                pp[i + 2][i + 2] += q * DT;
            }
            xi = [xi[0] + DT * xi[2], xi[1] + DT * xi[3], xi[2], xi[3]];
            let tp = [xi[0], xi[1]];
            let mut info = inv4(pp);
            for (jj, up) in step_pos.iter().enumerate() {
                if discs
                    .iter()
                    .any(|d| d.occludes && seg_dist(*up, tp, d.c) < d.r)
                {
                    continue;
                }
                let d = [tp[0] - up[0], tp[1] - up[1]];
                let h = uavs[jj].h;
                let rho2 = d[0] * d[0] + d[1] * d[1] + h * h;
                let rho = rho2.sqrt();
                let sa = floor + range_noise * rho;
                let sc = floor + bearing_noise * rho;
                let e = (sa * sa - sc * sc) / rho2;
                let r = [
                    [sc * sc + e * d[0] * d[0], e * d[0] * d[1]],
                    [e * d[0] * d[1], sc * sc + e * d[1] * d[1]],
                ];
                let det = r[0][0] * r[1][1] - r[0][1] * r[1][0];
                let ri = [
                    [r[1][1] / det, -r[0][1] / det],
                    [-r[1][0] / det, r[0][0] / det],
                ];
                for a in 0..2 {
                    for b in 0..2 {
                        info[a][b] += ri[a][b];
                    }
                }
            }
            p = inv4(info);
            j_total += (0..4).map(|i| p[i][i]).sum::<f64>();
        }
    }
    (j_total, violation <= 0.0, violation.max(0.0))
}

#[test]
fn evaluate_matches_an_independent_recomputation_in_every_environment() {
    let dir = common::scratch("env");
    std::fs::create_dir_all(&dir).unwrap();
    let u = controls();
    let rows: Vec<String> = u
        .iter()
        .map(|row| {
            let items: Vec<String> = row
                .iter()
                .map(|(a, b)| format!("{{\"accel\": {a}, \"bank_deg\": {b}}}"))
                .collect();
            format!("[{}]", items.join(","))
        })
        .collect();
    let plan = dir.join("plan.json");
    std::fs::write(&plan, format!("{{\"controls\": [{}]}}", rows.join(","))).unwrap();
    let (mut infeasible, mut occlusion_mattered) = (0, false);
    let mut plain_j = std::collections::HashMap::new();
    for mask in 0..16u32 {
        let (wind, occ, nofly, sep) = (mask & 1 > 0, mask & 2 > 0, mask & 4 > 0, mask & 8 > 0);
        let (text, discs) = scenario(wind, occ, nofly, sep);
        let path = dir.join(format!("s{mask}.toml"));
        std::fs::write(&path, text).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_uavtrack"))
            .args(["evaluate", "--scenario", path.to_str().unwrap()])
            .args(["--plan", plan.to_str().unwrap(), "--json"])
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{mask}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let v: Value = serde_json::from_slice(&o.stdout).unwrap();
        let (j, feasible, violation) = reference(wind, sep, &discs);
        let got = v["objective"].as_f64().unwrap();
        let what = format!("wind {wind}, occluders {occ}, no-fly {nofly}, separation {sep}");
        assert!(
            ((got - j) / j).abs() <= 1e-9,
            "{what}: J = {got}, reference {j}"
        );
        assert_eq!(v["feasible"].as_bool(), Some(feasible), "{what}");
        let gv = v["violation"].as_f64().unwrap();
        assert!(
            (gv - violation).abs() <= 1e-9,
            "{what}: violation {gv} vs {violation}"
        );
        if !feasible {
            infeasible += 1;
        }
        if !occ {
            plain_j.insert((wind, nofly, sep), got);
        } else if (plain_j[&(wind, nofly, sep)] - got).abs() > 1e-6 * got {
            occlusion_mattered = true;
        }
    }
    // The cases exercise what they claim: occlusion changes J, and both
    // constraints are violated somewhere (and respected elsewhere).
    assert!(occlusion_mattered);
    assert!(infeasible > 0 && infeasible < 16, "{infeasible} infeasible");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn plan_reports_feasibility_and_global_refuses_environments() {
    let dir = common::scratch("env-plan");
    std::fs::create_dir_all(&dir).unwrap();
    let (text, _) = scenario(true, true, true, true);
    let path = dir.join("s.toml");
    std::fs::write(&path, text).unwrap();
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_uavtrack"))
            .args(args)
            .output()
            .unwrap()
    };
    let o = run(&[
        "plan",
        "--scenario",
        path.to_str().unwrap(),
        "--solver",
        "local",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    // The local solver goes around the no-fly disc and keeps the
    // separation (augmented Lagrangian, checked on the exact model).
    assert_eq!(v["feasible"].as_bool(), Some(true), "{v}");
    assert_eq!(v["violation"].as_f64(), Some(0.0));
    // `evaluate` of the returned plan reports the same.
    let plan = dir.join("p.json");
    std::fs::write(
        &plan,
        serde_json::json!({"controls": v["controls"]}).to_string(),
    )
    .unwrap();
    let o = run(&["evaluate", "--scenario", path.to_str().unwrap()]
        .into_iter()
        .chain(["--plan", plan.to_str().unwrap(), "--json"])
        .collect::<Vec<_>>());
    let e: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(e["violation"], v["violation"]);
    assert_eq!(e["objective"], v["objective"]);
    // The table prints the feasibility line.
    let o = run(&["evaluate", "--scenario", path.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("feasible"));
    // The certified solver refuses: exit 2, naming the section, nothing on stdout.
    let o = run(&[
        "plan",
        "--scenario",
        path.to_str().unwrap(),
        "--solver",
        "global",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.is_empty());
    assert!(String::from_utf8_lossy(&o.stderr).contains("wind"));
    // A plain scenario has the keys too: feasible, violation 0.
    let o = run(&["evaluate", "--json"]);
    let e: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(e["feasible"].as_bool(), Some(true));
    assert_eq!(e["violation"].as_f64(), Some(0.0));
    std::fs::remove_dir_all(&dir).ok();
}

/// `plan --polished-starts`: a one-shot multi-start on `urban` polishes 2
/// starts by default, to an exact J no worse than with `--polished-starts
/// 0` (and `evaluate` of its plan gives the J it reports); given a first
/// plan (`--plan`, as a receding-horizon step) it polishes none unless the
/// flag asks.
#[test]
fn plan_polishes_one_shot_multistarts_only() {
    let dir = common::scratch("env-polish");
    std::fs::create_dir_all(&dir).unwrap();
    let plan_json = |extra: &[&str]| -> Value {
        let o = Command::new(env!("CARGO_BIN_EXE_uavtrack"))
            .args([
                "plan",
                "--preset",
                "urban",
                "--starts",
                "4",
                "--threads",
                "1",
                "--json",
            ])
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let default = plan_json(&[]);
    let none = plan_json(&["--polished-starts", "0"]);
    let j = |v: &Value| v["objective"].as_f64().unwrap();
    assert!(j(&default) <= j(&none), "{} vs {}", j(&default), j(&none));
    assert_eq!(default["feasible"].as_bool(), Some(true));
    let plan = dir.join("p.json");
    std::fs::write(
        &plan,
        serde_json::json!({"controls": default["controls"]}).to_string(),
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_uavtrack"))
        .args(["evaluate", "--preset", "urban", "--json", "--plan"])
        .arg(&plan)
        .output()
        .unwrap();
    let e: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(e["objective"], default["objective"]);
    let p = plan.to_str().unwrap();
    let warm = plan_json(&["--plan", p]);
    let warm_none = plan_json(&["--plan", p, "--polished-starts", "0"]);
    assert_eq!(warm["controls"], warm_none["controls"]);
    assert_eq!(warm["objective"], warm_none["objective"]);
    let warm_flag = plan_json(&["--plan", p, "--polished-starts", "3"]);
    assert!(
        j(&warm_flag) <= j(&warm),
        "{} vs {}",
        j(&warm_flag),
        j(&warm)
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Every plan infeasible (the position at step 1, fixed by the initial
/// state, is inside a no-fly disc): every discrete and continuous solver
/// still returns a plan, exit 0, with `"feasible": false` and its
/// violation; with the disc out of the way the same solvers return a
/// feasible plan.
#[test]
fn discrete_solvers_return_an_honest_plan_when_no_leaf_is_feasible() {
    let dir = common::scratch("env-infeasible");
    std::fs::create_dir_all(&dir).unwrap();
    let text = |disc_x: f64| {
        format!(
            "name = \"blocked\"\ndt = 1.0\nhorizon = 3\n\
             [discrete]\naccels = [-1.0, 0.0, 1.0]\nbanks_deg = [-15.0, 0.0, 15.0]\n\
             [[uav]]\nx = 0.0\ny = 0.0\nspeed = 10.0\nheading_deg = 0.0\naltitude = 30.0\nspeed_min = 5.0\nspeed_max = 15.0\naccel_max = 2.0\nbank_max_deg = 20.0\n\
             [[target]]\nx = 60.0\ny = 20.0\nvx = 0.5\nvy = 0.0\nprocess_noise = 0.1\npos_std = 10.0\nvel_std = 2.0\n\
             [[obstacle]]\nx = {disc_x}\ny = 0.0\nradius = 5.0\n"
        )
    };
    for (disc_x, feasible) in [(12.0, false), (-30.0, true)] {
        let path = dir.join(format!("s{feasible}.toml"));
        std::fs::write(&path, text(disc_x)).unwrap();
        for solver in [
            "tree",
            "prune-a",
            "prune-b",
            "beam",
            "hybrid",
            "local",
            "multistart",
        ] {
            let o = Command::new(env!("CARGO_BIN_EXE_uavtrack"))
                .args([
                    "plan",
                    "--scenario",
                    path.to_str().unwrap(),
                    "--solver",
                    solver,
                    "--json",
                ])
                .output()
                .unwrap();
            assert!(
                o.status.success(),
                "{solver}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            let v: Value = serde_json::from_slice(&o.stdout).unwrap();
            assert_eq!(v["feasible"].as_bool(), Some(feasible), "{solver}: {v}");
            let violation = v["violation"].as_f64().unwrap();
            if feasible {
                assert_eq!(violation, 0.0, "{solver}");
            } else {
                // Step 1 is at (10, 0), 2 m from the centre: 3 m inside.
                assert!(violation >= 3.0 - 1e-9, "{solver}: {violation}");
            }
            assert!(v["objective"].as_f64().unwrap().is_finite());
        }
    }
}

/// `simulate --blind` and `montecarlo --blind`: the planner is blind to the
/// environment, the truth is not. On `urban` the aware beam search keeps out
/// of the no-fly discs, the blind one enters one; a study made blind does
/// not resume as an aware one.
#[test]
fn blind_closed_loops_fly_in_the_real_environment() {
    let dir = common::scratch("env-blind");
    std::fs::create_dir_all(&dir).unwrap();
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_uavtrack"))
            .args(args)
            .output()
            .unwrap()
    };
    let sim = |blind: bool| {
        let out = dir.join(format!("sim-{blind}"));
        let mut args = vec![
            "simulate",
            "--preset",
            "urban",
            "--solver",
            "beam",
            "--steps",
            "20",
            "--json",
            "--out",
            out.to_str().unwrap(),
        ];
        if blind {
            args.push("--blind");
        }
        let o = run(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice::<Value>(&o.stdout).unwrap()
    };
    let aware = sim(false);
    let blind = sim(true);
    assert_eq!(aware["planner_view"], "aware");
    assert_eq!(blind["planner_view"], "blind");
    assert!(aware["min_clearance_m"].as_f64().unwrap() >= 0.0, "{aware}");
    assert!(blind["min_clearance_m"].as_f64().unwrap() < 0.0, "{blind}");
    let mc = dir.join("mc");
    let mc_args = |extra: &[&'static str]| {
        let mut a = vec![
            "montecarlo",
            "--preset",
            "urban",
            "--solver",
            "beam",
            "--runs",
            "2",
            "--steps",
            "5",
            "--quiet",
            "--json",
            "--out",
            mc.to_str().unwrap(),
        ];
        a.extend_from_slice(extra);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let o = Command::new(env!("CARGO_BIN_EXE_uavtrack"))
        .args(mc_args(&["--blind"]))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["planner_view"], "blind");
    let o = Command::new(env!("CARGO_BIN_EXE_uavtrack"))
        .args(mc_args(&["--resume"]))
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("planner_view"));
    std::fs::remove_dir_all(&dir).ok();
}

/// Spec §9 v3 in the closed loop: on `urban`, the environment-aware
/// planners (the default multi-start, the local solver and the beam) never
/// fly a segment into a no-fly disc nor let the UAVs come closer than the
/// separation between two samples, recomputed here from the positions in
/// `steps.csv` (the straight segments between them, the pair's linear
/// relative motion); the file's own `clearance_m` and
/// `separation_margin_m` are those of the segments flown.
#[test]
fn urban_closed_loops_keep_whole_paths_out_of_discs_and_apart() {
    let dir = common::scratch("env-urban-path");
    std::fs::create_dir_all(&dir).unwrap();
    // urban.toml's no-fly discs and separation.
    let no_fly = [
        ([70.0, 30.0], 20.0),
        ([170.0, 95.0], 22.0),
        ([230.0, 30.0], 20.0),
        ([60.0, 110.0], 30.0),
    ];
    let d_min = 40.0;
    for solver in ["multistart", "local", "beam"] {
        let out = dir.join(solver);
        let o = Command::new(env!("CARGO_BIN_EXE_uavtrack"))
            .args([
                "simulate",
                "--preset",
                "urban",
                "--solver",
                solver,
                "--steps",
                "30",
                "--threads",
                "1",
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let mut r = csv::Reader::from_path(out.join("steps.csv")).unwrap();
        let header = r.headers().unwrap().clone();
        let col = |name: &str| header.iter().position(|h| h == name).unwrap();
        let (x0, y0, x1, y1) = (
            col("uav0_x_m"),
            col("uav0_y_m"),
            col("uav1_x_m"),
            col("uav1_y_m"),
        );
        let (cc, sc) = (col("clearance_m"), col("separation_margin_m"));
        let rows: Vec<csv::StringRecord> = r.records().map(|r| r.unwrap()).collect();
        assert_eq!(rows.len(), 31);
        let f = |row: &csv::StringRecord, c: usize| row[c].parse::<f64>().unwrap();
        let pos = |row: &csv::StringRecord| [[f(row, x0), f(row, y0)], [f(row, x1), f(row, y1)]];
        let mut min_clear = f64::INFINITY;
        let mut min_sep = f64::INFINITY;
        for k in 1..rows.len() {
            let (a, b) = (pos(&rows[k - 1]), pos(&rows[k]));
            let mut clear = f64::INFINITY;
            for j in 0..2 {
                for (c, radius) in no_fly {
                    clear = clear.min(seg_dist(a[j], b[j], c) - radius);
                }
            }
            let r0 = [a[0][0] - a[1][0], a[0][1] - a[1][1]];
            let r1 = [b[0][0] - b[1][0], b[0][1] - b[1][1]];
            let sep = seg_dist(r0, r1, [0.0, 0.0]) - d_min;
            assert!((f(&rows[k], cc) - clear).abs() < 1e-9, "{solver} step {k}");
            assert!((f(&rows[k], sc) - sep).abs() < 1e-9, "{solver} step {k}");
            min_clear = min_clear.min(clear);
            min_sep = min_sep.min(sep);
        }
        assert!(
            min_clear >= 0.0,
            "{solver}: a path entered a disc by {} m",
            -min_clear
        );
        assert!(
            min_sep >= 0.0,
            "{solver}: the UAVs came {} m too close",
            -min_sep
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
