use super::*;

#[test]
fn paper_preset_has_the_documented_numbers() {
    let s = Scenario::preset("paper").unwrap();
    let p = &s.problem;
    assert_eq!((p.dt, p.horizon, p.gravity), (1.0, 10, 9.81));
    assert_eq!(p.uavs.len(), 1);
    let u = &p.uavs[0];
    assert_eq!(
        (u.state.x, u.state.y, u.state.speed, u.state.heading),
        (0.0, 0.0, 10.0, 0.0)
    );
    assert_eq!(
        (u.limits.speed_min, u.limits.speed_max, u.limits.accel_max),
        (5.0, 15.0, 5.0)
    );
    assert!((u.limits.bank_max - 5f64.to_radians()).abs() < 1e-15);
    assert_eq!(u.sensor, crate::model::SensorParams::default());
    let t = &p.targets[0];
    assert_eq!(t.mean.as_slice(), &[40.0, 40.0, 1.0, 0.5]);
    assert_eq!(t.cov[(0, 0)], 100.0);
    assert_eq!(t.cov[(3, 3)], 4.0);
    let d = p.discrete.as_ref().unwrap();
    assert_eq!(d.len(), 6);
    assert!((d.banks[0] + 5f64.to_radians()).abs() < 1e-15);
}

#[test]
fn team_preset_parses_with_two_uavs_and_three_targets() {
    let p = Scenario::preset("team").unwrap().problem;
    assert_eq!((p.uavs.len(), p.targets.len()), (2, 3));
    assert!((p.uavs[1].state.heading - 225f64.to_radians()).abs() < 1e-15);
    assert_eq!(p.targets[2].process_noise, 0.1);
}

#[test]
fn optional_sections_take_their_defaults() {
    let text = "dt = 0.5\nhorizon = 3\n[[uav]]\nx = 0\ny = 0\nspeed = 10\nheading_deg = 90\naltitude = 30\nspeed_min = 5\nspeed_max = 15\naccel_max = 1\nbank_max_deg = 10\n[uav.sensor]\nfloor = 2.0\n[[target]]\nx = 1\ny = 2\nvx = 0\nvy = 0\nprocess_noise = 0\npos_std = 1\nvel_std = 1\n";
    let s = Scenario::from_toml_str(text).unwrap();
    assert_eq!(s.name, "scenario");
    assert_eq!(s.problem.gravity, 9.81);
    assert_eq!(s.problem.objective, crate::filter::ObjectiveKind::Trace);
    assert!(s.problem.discrete.is_none());
    assert_eq!(s.problem.uavs[0].sensor.floor, 2.0);
    assert_eq!(s.problem.uavs[0].sensor.range_noise, 0.1);
}

#[test]
fn errors_name_the_key() {
    let base = presets::toml("team").unwrap();
    let err = |from: &str, to: &str| {
        assert!(base.contains(from));
        Scenario::from_toml_str(&base.replacen(from, to, 1))
            .unwrap_err()
            .to_string()
    };
    assert_eq!(
        err("speed_max = 18.0", "speed_max = 4.0"),
        "uav[1].speed_max: must be >= speed_min (5), got 4"
    );
    assert_eq!(
        err("accel_max = 3.0", "accel_max = -3.0"),
        "uav[1].accel_max: must be >= 0, got -3"
    );
    assert_eq!(
        err("process_noise = 0.1", "process_noise = \"low\""),
        "target[2].process_noise: expected a number, got a string"
    );
    assert_eq!(
        err("gravity = 9.81", "gravity = 0.0"),
        "gravity: must be > 0, got 0"
    );
    assert!(
        err("bank_max_deg = 20.0", "bank_max_deg = 4.0")
            .starts_with("discrete.banks_deg[0]: |-5| exceeds uav[1].bank_max_deg")
    );
    assert_eq!(
        err(
            "bank_max_deg = 20.0",
            "bank_max_deg = 20.0\n[uav.sensor]\nrange = 1"
        ),
        "uav[1].sensor.range: unknown key"
    );
}

#[test]
fn every_limit_is_an_error_naming_the_key_and_the_limit() {
    let base = presets::toml("team").unwrap();
    let cases: &[(&str, &str, &str, &str)] = &[
        ("horizon = 10", "horizon = 1001", "horizon", "<= 1000"),
        ("dt = 1.0", "dt = 1e-7", "dt", ">= 1e-6"),
        ("dt = 1.0", "dt = 1e5", "dt", "<= 10000"),
        ("gravity = 9.81", "gravity = 1e4", "gravity", "<= 1000"),
        ("x = 0.0", "x = -2e9", "uav[0].x", "±1e9"),
        ("y = 150.0", "y = 1e300", "uav[1].y", "±1e9"),
        (
            "speed_min = 5.0",
            "speed_min = 1e-4",
            "uav[0].speed_min",
            ">= 0.001",
        ),
        (
            "speed_max = 15.0",
            "speed_max = 2e4",
            "uav[0].speed_max",
            "<= 10000",
        ),
        (
            "heading_deg = 0.0",
            "heading_deg = 2e6",
            "uav[0].heading_deg",
            "±1e6",
        ),
        (
            "altitude = 50.0",
            "altitude = 1e-7",
            "uav[0].altitude",
            ">= 1e-6",
        ),
        (
            "altitude = 50.0",
            "altitude = 2e9",
            "uav[0].altitude",
            "<= 1e9",
        ),
        (
            "accel_max = 5.0",
            "accel_max = 1e5",
            "uav[0].accel_max",
            "<= 10000",
        ),
        (
            "bank_max_deg = 5.0",
            "bank_max_deg = 89.995",
            "uav[0].bank_max_deg",
            "<= 89.99",
        ),
        ("x = 40.0", "x = 1e10", "target[0].x", "±1e9"),
        ("vx = 1.0", "vx = 1e5", "target[0].vx", "±10000"),
        ("vy = 0.5", "vy = -1e5", "target[0].vy", "±10000"),
        (
            "process_noise = 0.5",
            "process_noise = 1e13",
            "target[0].process_noise",
            "<= 1e12",
        ),
        (
            "pos_std = 10.0",
            "pos_std = 1e300",
            "target[0].pos_std",
            "<= 1e12",
        ),
        (
            "pos_std = 10.0",
            "pos_std = 1e-13",
            "target[0].pos_std",
            ">= 1e-12",
        ),
        (
            "vel_std = 2.0",
            "vel_std = 1e13",
            "target[0].vel_std",
            "<= 1e12",
        ),
        (
            "bank_max_deg = 5.0",
            "bank_max_deg = 5.0\n[uav.sensor]\nrange_noise = 1e13",
            "uav[0].sensor.range_noise",
            "<= 1e12",
        ),
        (
            "bank_max_deg = 5.0",
            "bank_max_deg = 5.0\n[uav.sensor]\nrange_noise = 0\nfloor = 1e-300",
            "uav[0].sensor.floor",
            "MIN_SENSOR_STD",
        ),
        (
            "name = \"team\"",
            "name = \"a\\nb\"",
            "name",
            "control characters",
        ),
        (
            "bank_max_deg = 5.0",
            "bank_max_deg = 5.0\n[uav.sensor]\nrange_noise = 0\nbearing_noise = 1e12\nfloor = 1e-12",
            "uav[0].sensor",
            "MAX_SENSOR_ANISOTROPY",
        ),
    ];
    for (from, to, key, needle) in cases {
        assert!(base.contains(from), "{from}");
        let e = Scenario::from_toml_str(&base.replacen(from, to, 1)).unwrap_err();
        assert_eq!(&e.key, key, "{to}: {e}");
        assert!(e.message.contains(needle), "{to}: {e}");
    }
    // The values at the limits are accepted.
    for (from, to) in [
        ("horizon = 10", "horizon = 1000"),
        ("dt = 1.0", "dt = 1e4"),
        ("x = 0.0", "x = -1e9"),
        ("bank_max_deg = 5.0", "bank_max_deg = 89.99"),
        ("pos_std = 10.0", "pos_std = 1e-12"),
    ] {
        let text = base.replacen(from, to, 1);
        if let Err(e) = Scenario::from_toml_str(&text) {
            panic!("{to}: {e}");
        }
    }
}

#[test]
fn sizes_are_limited_before_the_work_starts() {
    let paper = presets::toml("paper").unwrap();
    let (head, uav_and_target) = paper.split_at(paper.find("[[uav]]").unwrap());
    let (uav, target) = uav_and_target.split_at(uav_and_target.find("[[target]]").unwrap());
    // 1001 UAVs.
    let text = format!("{head}{}{target}", uav.repeat(limits::MAX_UAVS + 1));
    let e = Scenario::from_toml_str(&text).unwrap_err();
    assert_eq!(e.key, "uav");
    assert!(e.message.contains("at most 1000"), "{e}");
    // 1001 targets.
    let text = format!("{head}{uav}{}", target.repeat(limits::MAX_TARGETS + 1));
    let e = Scenario::from_toml_str(&text).unwrap_err();
    assert_eq!(e.key, "target");
    // H x UAVs x targets over MAX_PAIR_STEPS, in the file and through with_horizon.
    // 40 x 40 pairs: 625 steps are 1e6 pair-steps, the limit.
    let text = format!("{head}{}{}", uav.repeat(40), target.repeat(40))
        .replace("horizon = 10", "horizon = 626");
    let e = Scenario::from_toml_str(&text).unwrap_err();
    assert_eq!(e.key, "horizon");
    assert!(e.message.contains("MAX_PAIR_STEPS"), "{e}");
    let ok = Scenario::from_toml_str(&text.replace("horizon = 626", "horizon = 625")).unwrap();
    let e = ok.clone().with_horizon(626).unwrap_err();
    assert!(e.message.contains("MAX_PAIR_STEPS"), "{e}");
    assert_eq!(ok.with_horizon(625).unwrap().problem.horizon, 625);
    // 1025 levels.
    let levels = vec!["0.0"; limits::MAX_LEVELS + 1].join(", ");
    let text = paper.replace("accels = [0.0]", &format!("accels = [{levels}]"));
    let e = Scenario::from_toml_str(&text).unwrap_err();
    assert_eq!(e.key, "discrete.accels");
    assert!(e.message.contains("1024"), "{e}");
    // The name and the text.
    let text = paper.replace(
        "name = \"paper\"",
        &format!("name = \"{}\"", "n".repeat(257)),
    );
    assert_eq!(Scenario::from_toml_str(&text).unwrap_err().key, "name");
    let text = format!("{paper}\n#{}", "x".repeat(limits::MAX_SCENARIO_BYTES));
    assert_eq!(Scenario::from_toml_str(&text).unwrap_err().key, "scenario");
    // A long unknown key is shown shortened.
    let text = format!("{paper}\n{} = 1", "k".repeat(5000));
    let e = Scenario::from_toml_str(&text).unwrap_err();
    assert_eq!(e.message, "unknown key");
    assert!(e.key.len() < 80, "{}", e.key);
}

#[test]
fn deep_nesting_is_an_input_error() {
    let paper = presets::toml("paper").unwrap();
    for extra in [
        format!("a = {}1{}", "[".repeat(100_000), "]".repeat(100_000)),
        format!("a = {}1{}", "{b = ".repeat(100_000), "}".repeat(100_000)),
        format!("{} = 1", vec!["a"; 100_000].join(".")),
        format!("[{}]", vec!["a"; 100_000].join(".")),
    ] {
        let text = format!("{paper}\n{extra}\n");
        let e = Scenario::from_toml_str(&text[..text.len().min(limits::MAX_SCENARIO_BYTES)])
            .unwrap_err();
        assert!(!e.key.is_empty(), "{e}");
    }
}

/// The team preset with `extra` TOML appended.
fn team_with(extra: &str) -> Result<Scenario, InputError> {
    Scenario::from_toml_str(&format!("{}\n{extra}", presets::toml("team").unwrap()))
}

#[test]
fn environment_sections_parse_with_their_defaults() {
    let s = team_with(
        "[wind]\nvx = 2.0\n[constraints]\nmin_separation = 30\n[[obstacle]]\nx = 120\ny = 60\nradius = 25\n[[obstacle]]\nx = -50\ny = 0\nradius = 5\nno_fly = false\n[[obstacle]]\nx = 0\ny = -80\nradius = 1\noccludes = false\n",
    )
    .unwrap();
    let env = &s.problem.environment;
    assert_eq!((env.wind.x, env.wind.y), (2.0, 0.0));
    assert_eq!(env.min_separation, 30.0);
    assert_eq!(env.obstacles.len(), 3);
    let o = &env.obstacles;
    assert_eq!(
        (o[0].center.x, o[0].center.y, o[0].radius),
        (120.0, 60.0, 25.0)
    );
    assert!(o[0].no_fly && o[0].occludes);
    assert!(!o[1].no_fly && o[1].occludes);
    assert!(o[2].no_fly && !o[2].occludes);
    // Without the sections: the empty environment, the problem unchanged.
    let plain = Scenario::preset("team").unwrap();
    assert!(plain.problem.environment.is_empty());
    let empty = team_with("[wind]\n[constraints]\n").unwrap();
    assert_eq!(empty.problem, plain.problem);
}

#[test]
fn environment_errors_name_the_key() {
    let err = |extra: &str| team_with(extra).unwrap_err();
    let cases = [
        ("[wind]\nvz = 1\n", "wind.vz"),
        ("[wind]\nvx = \"fast\"\n", "wind.vx"),
        ("[wind]\nvx = 1e5\n", "wind.vx"),
        ("[wind]\nvy = nan\n", "wind.vy"),
        (
            "[constraints]\nmin_separation = -1\n",
            "constraints.min_separation",
        ),
        (
            "[constraints]\nmin_separation = 1e10\n",
            "constraints.min_separation",
        ),
        ("[constraints]\nmax_speed = 1\n", "constraints.max_speed"),
        ("[[obstacle]]\nx = 500\ny = 0\n", "obstacle[0].radius"),
        (
            "[[obstacle]]\nx = 500\ny = 0\nradius = 0\n",
            "obstacle[0].radius",
        ),
        (
            "[[obstacle]]\nx = 500\ny = 0\nradius = inf\n",
            "obstacle[0].radius",
        ),
        (
            "[[obstacle]]\nx = 2e9\ny = 0\nradius = 1\n",
            "obstacle[0].x",
        ),
        ("[[obstacle]]\nx = 500\nradius = 1\n", "obstacle[0].y"),
        (
            "[[obstacle]]\nx = 500\ny = 0\nradius = 1\nno_fly = 1\n",
            "obstacle[0].no_fly",
        ),
        (
            "[[obstacle]]\nx = 500\ny = 0\nradius = 1\nocludes = true\n",
            "obstacle[0].ocludes",
        ),
        (
            "[[obstacle]]\nx = 500\ny = 0\nradius = 1\n[[obstacle]]\nx = 500\ny = 0\nradius = -1\n",
            "obstacle[1].radius",
        ),
    ];
    for (extra, key) in cases {
        let e = err(extra);
        assert_eq!(e.key, key, "{extra}: {e}");
    }
    for (top, key) in [("wind = 3\n", "wind"), ("obstacle = 1\n", "obstacle")] {
        let text = format!("{top}{}", presets::toml("team").unwrap());
        assert_eq!(Scenario::from_toml_str(&text).unwrap_err().key, key);
    }
    let many: String = (0..=limits::MAX_OBSTACLES)
        .map(|i| format!("[[obstacle]]\nx = {}\ny = 1000\nradius = 1\n", i * 10))
        .collect();
    let e = err(&many);
    assert_eq!(e.key, "obstacle");
    assert!(e.to_string().contains("MAX_OBSTACLES"), "{e}");
}

#[test]
fn an_infeasible_start_names_the_uav_and_the_obstacle_or_pair() {
    // uav[1] starts at (200, 150): inside a no-fly disc of radius 10 there.
    let e = team_with(
        "[[obstacle]]\nx = 500\ny = 0\nradius = 5\n[[obstacle]]\nx = 195\ny = 150\nradius = 10\n",
    )
    .unwrap_err();
    assert_eq!(e.key, "uav[1]");
    assert!(e.to_string().contains("obstacle[1]"), "{e}");
    // The same disc, only occluding: fine.
    assert!(team_with("[[obstacle]]\nx = 195\ny = 150\nradius = 10\nno_fly = false\n").is_ok());
    // The UAVs start 250 m apart.
    let e = team_with("[constraints]\nmin_separation = 300\n").unwrap_err();
    assert_eq!(e.key, "uav[0]");
    assert!(e.to_string().contains("uav[1]"), "{e}");
    assert!(team_with("[constraints]\nmin_separation = 250\n").is_ok());
}

/// Issue 12: the `urban` preset has every part of the environment, starts
/// feasible, and flying straight on is not an option.
#[test]
fn urban_preset_has_every_part_and_starts_feasible() {
    use nalgebra::Vector2;
    let s = Scenario::preset("urban").unwrap();
    assert_eq!(s.name, "urban");
    let p = &s.problem;
    assert_eq!((p.uavs.len(), p.targets.len(), p.horizon), (2, 2, 6));
    let env = &p.environment;
    assert!(env.wind.norm() > 0.0);
    assert!(env.min_separation > 0.0);
    let o = &env.obstacles;
    assert!(o.len() >= 3);
    assert!(o.iter().filter(|o| o.no_fly && o.occludes).count() >= 2);
    assert!(o.iter().any(|o| !o.no_fly && o.occludes));
    assert!(o.iter().any(|o| o.no_fly && !o.occludes));
    // Feasible at the start, with room to spare.
    let starts: Vec<Vector2<f64>> = p
        .uavs
        .iter()
        .map(|u| Vector2::new(u.state.x, u.state.y))
        .collect();
    assert_eq!(env.violation(&starts, &starts), 0.0);
    assert!(starts.iter().all(|q| env.clearance(*q).unwrap() > 10.0));
    assert!(env.separation_margin(&starts, &starts).unwrap() > 10.0);
    // Building obstacle[0] hides target 0 from UAV 0 at the start.
    let t0 = Vector2::new(p.targets[0].mean[0], p.targets[0].mean[1]);
    assert!(!env.sees(starts[0], t0));
    assert!(env.sees(starts[1], t0));
    // Straight flight: UAV 0 enters obstacle[0] and, pushed by the wind,
    // UAV 1 the restricted airspace obstacle[3] (no-fly, not occluding).
    let straight = crate::plan::Plan {
        controls: vec![vec![crate::model::Control::default(); p.horizon]; 2],
    };
    assert!(p.violation(&straight) > 10.0);
    let at5 = &p.plan_positions(&straight)[4];
    assert!((at5[0] - o[0].center).norm() < o[0].radius);
    assert!((at5[1] - o[3].center).norm() < o[3].radius);
    // The discrete levels fit both UAVs (checked by the parser) and the
    // preset is listed.
    assert!(p.discrete.is_some());
    assert!(presets::names().contains(&"urban"));
}

/// The `team` preset with `extra` appended to UAV 0's `[uav.sensor]` (a
/// table the preset does not have) and `tail` at the end of the file.
fn team_with_sensing(extra: &str, tail: &str) -> String {
    let base = super::presets::toml("team").unwrap();
    let at = base.find("[[uav]]").unwrap();
    let second = at + 7 + base[at + 7..].find("[[uav]]").unwrap();
    format!(
        "{}[uav.sensor]\n{extra}\n{}\n{tail}\n",
        &base[..second],
        &base[second..]
    )
}

#[test]
fn sensing_keys_parse_into_the_footprint_and_the_tracker() {
    let text = team_with_sensing(
        "max_range = 400.0\nfov_deg = 90\nfov_center_deg = -30\ndetection_probability = 0.9\nclutter_rate = 2.0",
        "[tracker]\nassociation = \"gnn\"\ngate_probability = 0.95",
    );
    let p = Scenario::from_toml_str(&text).unwrap().problem;
    let s = &p.uavs[0].sensor;
    assert_eq!(s.footprint.max_range, 400.0);
    assert!((s.footprint.fov - 90f64.to_radians()).abs() < 1e-15);
    assert!((s.footprint.fov_center + 30f64.to_radians()).abs() < 1e-15);
    assert_eq!((s.detection_probability, s.clutter_rate), (0.9, 2.0));
    assert_eq!(p.tracker.association, crate::problem::Association::Gnn);
    assert_eq!(p.tracker.gate_probability, 0.95);
    // UAV 1 keeps the defaults.
    assert!(!p.uavs[1].sensor.is_limited());
    assert!(p.has_sensing_limits());
    // Without the keys nothing changes; the defaults written out are the same.
    let plain = Scenario::preset("team").unwrap().problem;
    assert!(!plain.has_sensing_limits());
    assert_eq!(plain.tracker, crate::problem::TrackerSettings::default());
    let explicit = team_with_sensing(
        "fov_deg = 360\nfov_center_deg = 0\ndetection_probability = 1\nclutter_rate = 0",
        "[tracker]\nassociation = \"known\"\ngate_probability = 0.99",
    );
    assert_eq!(Scenario::from_toml_str(&explicit).unwrap().problem, plain);
}

#[test]
fn bad_sensing_keys_name_the_key() {
    let cases = [
        ("max_range = 0", "", "uav[0].sensor.max_range", "> 0"),
        ("max_range = -5", "", "uav[0].sensor.max_range", "> 0"),
        ("fov_deg = 0", "", "uav[0].sensor.fov_deg", "(0, 360]"),
        ("fov_deg = 360.5", "", "uav[0].sensor.fov_deg", "(0, 360]"),
        (
            "fov_center_deg = 1e9",
            "",
            "uav[0].sensor.fov_center_deg",
            "±360",
        ),
        (
            "detection_probability = 0",
            "",
            "uav[0].sensor.detection_probability",
            "(0, 1]",
        ),
        (
            "detection_probability = 1.01",
            "",
            "uav[0].sensor.detection_probability",
            "(0, 1]",
        ),
        (
            "clutter_rate = -1",
            "",
            "uav[0].sensor.clutter_rate",
            ">= 0",
        ),
        (
            "clutter_rate = nan",
            "",
            "uav[0].sensor.clutter_rate",
            "finite",
        ),
        (
            "clutter_rate = inf",
            "",
            "uav[0].sensor.clutter_rate",
            "finite",
        ),
        (
            "clutter_rate = 1",
            "[tracker]\nassociation = \"gnn\"",
            "uav[0].sensor.clutter_rate",
            "max_range",
        ),
        (
            "max_range = 100\nclutter_rate = 1",
            "",
            "uav[0].sensor.clutter_rate",
            "gnn",
        ),
        (
            "max_range = 100\nclutter_rate = 1",
            "[tracker]\nassociation = \"known\"",
            "uav[0].sensor.clutter_rate",
            "gnn",
        ),
        (
            "",
            "[tracker]\ngate_probability = 1",
            "tracker.gate_probability",
            "(0, 1)",
        ),
        (
            "",
            "[tracker]\ngate_probability = 0",
            "tracker.gate_probability",
            "(0, 1)",
        ),
        (
            "",
            "[tracker]\nassociation = \"jpda\"",
            "tracker.association",
            "\"known\" or \"gnn\"",
        ),
        (
            "",
            "[tracker]\nassociation = 3",
            "tracker.association",
            "string",
        ),
        ("", "[tracker]\ngate = 0.9", "tracker.gate", "unknown"),
        ("fov = 90", "", "uav[0].sensor.fov", "unknown"),
    ];
    for (sensor, tail, key, needle) in cases {
        let text = team_with_sensing(sensor, tail);
        let e = Scenario::from_toml_str(&text).unwrap_err();
        assert_eq!(&e.key, key, "{sensor} {tail}: {e}");
        assert!(e.message.contains(needle), "{sensor} {tail}: {e}");
    }
    // The edges of the domains are accepted.
    for (sensor, tail) in [
        ("fov_deg = 360", ""),
        ("fov_deg = 1e-3", ""),
        ("detection_probability = 1e-6", ""),
        ("max_range = 1e-3\nclutter_rate = 0", ""),
        (
            "max_range = 10\nclutter_rate = 5",
            "[tracker]\nassociation = \"gnn\"",
        ),
        ("", "[tracker]\ngate_probability = 0.999999"),
    ] {
        let text = team_with_sensing(sensor, tail);
        Scenario::from_toml_str(&text).unwrap_or_else(|e| panic!("{sensor} {tail}: {e}"));
    }
}
