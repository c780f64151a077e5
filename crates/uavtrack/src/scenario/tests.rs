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
