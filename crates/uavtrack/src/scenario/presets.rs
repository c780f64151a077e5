//! Built-in scenarios, embedded in the binary as TOML text.

/// `(name, description, TOML)` of every preset.
pub const PRESETS: &[(&str, &str, &str)] = &[
    (
        "paper",
        "1 UAV, 1 target, H = 10: the seed problem's set-up (many local optima)",
        include_str!("presets/paper.toml"),
    ),
    (
        "paper-hard",
        "1 UAV, 1 target behind it, 30 deg bank limit: local optima far apart",
        include_str!("presets/paper-hard.toml"),
    ),
    (
        "team",
        "2 UAVs, 3 targets, H = 10: fusion across UAVs",
        include_str!("presets/team.toml"),
    ),
    (
        "urban",
        "2 UAVs, 2 targets, H = 6 in a town: wind, buildings, a no-fly park, 40 m separation",
        include_str!("presets/urban.toml"),
    ),
    (
        "camera",
        "1 UAV with a forward camera (90 deg, 400 m, Pd 0.8, clutter), 2 crossing cars, GNN, H = 6",
        include_str!("presets/camera.toml"),
    ),
];

/// The TOML text of preset `name`.
pub fn toml(name: &str) -> Option<&'static str> {
    PRESETS.iter().find(|p| p.0 == name).map(|p| p.2)
}

/// Names of all presets.
pub fn names() -> Vec<&'static str> {
    PRESETS.iter().map(|p| p.0).collect()
}
