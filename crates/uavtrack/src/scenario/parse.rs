//! TOML → validated [`Scenario`], with errors that name the key.

use super::Scenario;
use super::limits::{self, *};
use crate::error::InputError;
use crate::filter::ObjectiveKind;
use crate::model::environment::{Environment, Obstacle};
use crate::model::{Footprint, SensorParams, UavLimits, UavState};
use crate::problem::{
    Association, DiscreteActions, Problem, TargetBelief, TrackerSettings, Uav, initial_cov,
};
use nalgebra::{Vector2, Vector4};
use toml::{Table, Value};

/// The keys of a `[uav.sensor]` table (the noise model and the footprint
/// keys of spec §10), in the order of the spec.
pub const SENSOR_KEYS: &[&str] = &[
    "range_noise",
    "bearing_noise",
    "floor",
    "max_range",
    "fov_deg",
    "fov_center_deg",
    "detection_probability",
    "clutter_rate",
];

/// Reads keys of one TOML table, remembering which were used so unknown keys
/// can be reported.
struct Section<'a> {
    path: String,
    table: &'a Table,
    used: Vec<&'static str>,
}

impl<'a> Section<'a> {
    fn new(path: impl Into<String>, table: &'a Table) -> Self {
        Self {
            path: path.into(),
            table,
            used: Vec::new(),
        }
    }

    fn key(&self, name: &str) -> String {
        if self.path.is_empty() {
            name.to_string()
        } else {
            format!("{}.{name}", self.path)
        }
    }

    fn err(&self, name: &str, msg: impl Into<String>) -> InputError {
        InputError::new(self.key(name), msg)
    }

    fn get(&mut self, name: &'static str) -> Option<&'a Value> {
        self.used.push(name);
        self.table.get(name)
    }

    fn opt_f64(&mut self, name: &'static str) -> Result<Option<f64>, InputError> {
        match self.get(name) {
            None => Ok(None),
            Some(v) => {
                let x = match v {
                    Value::Float(x) => *x,
                    Value::Integer(i) => *i as f64,
                    other => {
                        return Err(
                            self.err(name, format!("expected a number, got {}", type_name(other)))
                        );
                    }
                };
                if !x.is_finite() {
                    return Err(self.err(name, format!("must be finite, got {x}")));
                }
                Ok(Some(x))
            }
        }
    }

    fn f64(&mut self, name: &'static str) -> Result<f64, InputError> {
        self.opt_f64(name)?
            .ok_or_else(|| self.err(name, "missing required key"))
    }

    fn f64_where(
        &mut self,
        name: &'static str,
        ok: impl Fn(f64) -> bool,
        domain: &str,
    ) -> Result<f64, InputError> {
        let x = self.f64(name)?;
        self.check(name, x, ok, domain)
    }

    fn check(
        &self,
        name: &str,
        x: f64,
        ok: impl Fn(f64) -> bool,
        domain: &str,
    ) -> Result<f64, InputError> {
        if ok(x) {
            Ok(x)
        } else {
            Err(self.err(name, format!("must be {domain}, got {x}")))
        }
    }

    /// Checks `lo <= x <= hi`, a limit of [`limits`] (named `what` in the
    /// message, with the reason `why`).
    fn within(
        &self,
        name: &str,
        x: f64,
        (lo, hi): (f64, f64),
        why: &str,
    ) -> Result<f64, InputError> {
        if x < lo {
            Err(self.err(
                name,
                format!("must be >= {} ({why}), got {}", num(lo), num(x)),
            ))
        } else if x > hi {
            Err(self.err(
                name,
                format!("must be <= {} ({why}), got {}", num(hi), num(x)),
            ))
        } else {
            Ok(x)
        }
    }

    /// Checks `|x| <= max`, a limit of [`limits`].
    fn magnitude(&self, name: &str, x: f64, max: f64, why: &str) -> Result<f64, InputError> {
        if x.abs() <= max {
            Ok(x)
        } else {
            Err(self.err(
                name,
                format!("must be within ±{} ({why}), got {}", num(max), num(x)),
            ))
        }
    }

    fn opt_bool(&mut self, name: &'static str) -> Result<Option<bool>, InputError> {
        match self.get(name) {
            None => Ok(None),
            Some(Value::Boolean(b)) => Ok(Some(*b)),
            Some(other) => Err(self.err(
                name,
                format!("expected a boolean, got {}", type_name(other)),
            )),
        }
    }

    fn opt_table(&mut self, name: &'static str) -> Result<Option<&'a Table>, InputError> {
        match self.get(name) {
            None => Ok(None),
            Some(Value::Table(t)) => Ok(Some(t)),
            Some(other) => {
                Err(self.err(name, format!("expected a table, got {}", type_name(other))))
            }
        }
    }

    fn f64_list(&mut self, name: &'static str) -> Result<Vec<f64>, InputError> {
        let v = self
            .get(name)
            .ok_or_else(|| self.err(name, "missing required key"))?;
        let arr = v.as_array().ok_or_else(|| {
            self.err(
                name,
                format!("expected an array of numbers, got {}", type_name(v)),
            )
        })?;
        if arr.is_empty() {
            return Err(self.err(name, "must not be empty"));
        }
        if arr.len() > MAX_LEVELS {
            return Err(self.err(
                name,
                format!(
                    "at most {MAX_LEVELS} levels are accepted (scenario::limits::MAX_LEVELS), got {}",
                    arr.len()
                ),
            ));
        }
        arr.iter()
            .enumerate()
            .map(|(i, v)| {
                let x = match v {
                    Value::Float(x) => *x,
                    Value::Integer(i) => *i as f64,
                    other => {
                        return Err(self.err(
                            &format!("{name}[{i}]"),
                            format!("expected a number, got {}", type_name(other)),
                        ));
                    }
                };
                if x.is_finite() {
                    Ok(x)
                } else {
                    Err(self.err(&format!("{name}[{i}]"), format!("must be finite, got {x}")))
                }
            })
            .collect()
    }

    /// Errors on the first key not in `known` (checked before any other
    /// key, so a misspelt key is reported as such rather than as a missing
    /// one).
    fn known(&self, known: &[&str]) -> Result<(), InputError> {
        for k in self.table.keys() {
            if !known.contains(&k.as_str()) {
                return Err(InputError::new(self.key(&shown(k)), "unknown key"));
            }
        }
        Ok(())
    }

    /// Errors on the first key that was never asked for.
    fn finish(self) -> Result<(), InputError> {
        for k in self.table.keys() {
            if !self.used.iter().any(|u| u == k) {
                return Err(InputError::new(self.key(&shown(k)), "unknown key"));
            }
        }
        Ok(())
    }
}

fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a datetime",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

fn array_of_tables<'a>(
    top: &mut Section<'a>,
    name: &'static str,
    max: usize,
    max_name: &str,
) -> Result<Vec<&'a Table>, InputError> {
    let v = top.get(name).ok_or_else(|| {
        top.err(
            name,
            format!("missing required key (at least one [[{name}]])"),
        )
    })?;
    let arr = v.as_array().ok_or_else(|| {
        top.err(
            name,
            format!(
                "expected an array of tables [[{name}]], got {}",
                type_name(v)
            ),
        )
    })?;
    if arr.is_empty() {
        return Err(top.err(name, format!("at least one [[{name}]] is required")));
    }
    if arr.len() > max {
        return Err(top.err(
            name,
            format!(
                "at most {max} [[{name}]] tables are accepted (scenario::limits::{max_name}), got {}",
                arr.len()
            ),
        ));
    }
    arr.iter()
        .enumerate()
        .map(|(i, v)| {
            v.as_table().ok_or_else(|| {
                InputError::new(
                    format!("{name}[{i}]"),
                    format!("expected a table, got {}", type_name(v)),
                )
            })
        })
        .collect()
}

const POS: &str = "> 0";
const NONNEG: &str = ">= 0";

/// Why positions are bounded (the message of [`MAX_POSITION`]).
const WHY_POSITION: &str =
    "scenario::limits::MAX_POSITION; larger positions overflow the sensor model";
/// Why speeds are bounded.
const WHY_SPEED: &str =
    "scenario::limits::MAX_SPEED; the distance flown over the horizon must stay bounded";
/// Why noises and standard deviations are bounded.
const WHY_NOISE: &str = "their squares and products over the horizon must stay finite";

pub(super) fn parse(text: &str) -> Result<Scenario, InputError> {
    if text.len() > MAX_SCENARIO_BYTES {
        return Err(InputError::new(
            "scenario",
            format!(
                "the text is {} bytes, more than the {MAX_SCENARIO_BYTES} accepted (scenario::limits::MAX_SCENARIO_BYTES)",
                text.len()
            ),
        ));
    }
    let table: Table = text.parse().map_err(|e: toml::de::Error| {
        let msg = e.message().to_string();
        InputError::new("scenario", format!("invalid TOML: {msg}"))
    })?;
    let mut top = Section::new("", &table);
    top.known(&[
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
        "tracker",
    ])?;

    let name = match top.get("name") {
        None => "scenario".to_string(),
        Some(Value::String(s)) => {
            if s.len() > MAX_NAME_BYTES {
                return Err(top.err(
                    "name",
                    format!(
                        "at most {MAX_NAME_BYTES} bytes are accepted (scenario::limits::MAX_NAME_BYTES), got {}",
                        s.len()
                    ),
                ));
            }
            if s.chars().any(char::is_control) {
                return Err(top.err(
                    "name",
                    "must not contain control characters (newlines, tabs, ...)",
                ));
            }
            s.clone()
        }
        Some(other) => {
            return Err(top.err(
                "name",
                format!("expected a string, got {}", type_name(other)),
            ));
        }
    };
    let dt = top.f64_where("dt", |x| x > 0.0, POS)?;
    let dt = top.within(
        "dt",
        dt,
        (MIN_DT, MAX_DT),
        "scenario::limits::MIN_DT, MAX_DT",
    )?;
    let horizon = match top.get("horizon") {
        None => return Err(top.err("horizon", "missing required key")),
        Some(Value::Integer(h)) if *h > MAX_HORIZON as i64 => {
            return Err(top.err("horizon", horizon_message(*h)));
        }
        Some(Value::Integer(h)) if *h >= 1 => *h as usize,
        Some(Value::Integer(h)) => return Err(top.err("horizon", format!("must be >= 1, got {h}"))),
        Some(other) => {
            return Err(top.err(
                "horizon",
                format!("expected an integer, got {}", type_name(other)),
            ));
        }
    };
    let gravity = match top.opt_f64("gravity")? {
        None => 9.81,
        Some(g) => {
            let g = top.check("gravity", g, |x| x > 0.0, POS)?;
            top.within(
                "gravity",
                g,
                (0.0, MAX_GRAVITY),
                "scenario::limits::MAX_GRAVITY",
            )?
        }
    };

    let objective = match top.opt_table("objective")? {
        None => ObjectiveKind::Trace,
        Some(t) => {
            let mut s = Section::new("objective", t);
            s.known(&["kind"])?;
            let kind = match s.get("kind") {
                None => ObjectiveKind::Trace,
                Some(Value::String(k)) if k == "trace" => ObjectiveKind::Trace,
                Some(Value::String(k)) if k == "position" => ObjectiveKind::Position,
                Some(Value::String(k)) => {
                    return Err(s.err(
                        "kind",
                        format!("must be \"trace\" or \"position\", got \"{k}\""),
                    ));
                }
                Some(other) => {
                    return Err(s.err(
                        "kind",
                        format!("expected a string, got {}", type_name(other)),
                    ));
                }
            };
            s.finish()?;
            kind
        }
    };

    let discrete_table = top.opt_table("discrete")?;
    let uav_tables = array_of_tables(&mut top, "uav", MAX_UAVS, "MAX_UAVS")?;
    let target_tables = array_of_tables(&mut top, "target", MAX_TARGETS, "MAX_TARGETS")?;
    let wind_table = top.opt_table("wind")?;
    let constraints_table = top.opt_table("constraints")?;
    let tracker_table = top.opt_table("tracker")?;
    let obstacle_tables = if table.contains_key("obstacle") {
        array_of_tables(&mut top, "obstacle", MAX_OBSTACLES, "MAX_OBSTACLES")?
    } else {
        Vec::new()
    };
    top.finish()?;
    check_pair_steps(horizon, uav_tables.len(), target_tables.len())?;

    let mut uavs = Vec::with_capacity(uav_tables.len());
    for (j, t) in uav_tables.iter().enumerate() {
        let mut s = Section::new(format!("uav[{j}]"), t);
        s.known(&[
            "x",
            "y",
            "speed",
            "heading_deg",
            "altitude",
            "speed_min",
            "speed_max",
            "accel_max",
            "bank_max_deg",
            "sensor",
        ])?;
        let x = s.f64("x")?;
        let x = s.magnitude("x", x, MAX_POSITION, WHY_POSITION)?;
        let y = s.f64("y")?;
        let y = s.magnitude("y", y, MAX_POSITION, WHY_POSITION)?;
        let speed_min = s.f64_where("speed_min", |v| v > 0.0, POS)?;
        let speed_min = s.within(
            "speed_min",
            speed_min,
            (MIN_SPEED, MAX_SPEED),
            "scenario::limits::MIN_SPEED, MAX_SPEED; the turn rate g T tan(bank) / speed must stay finite",
        )?;
        let speed_max = s.f64_where(
            "speed_max",
            |v| v >= speed_min,
            &format!(">= speed_min ({speed_min})"),
        )?;
        let speed_max = s.within("speed_max", speed_max, (0.0, MAX_SPEED), WHY_SPEED)?;
        let speed = s.f64_where(
            "speed",
            |v| v >= speed_min && v <= speed_max,
            &format!("within [speed_min, speed_max] = [{speed_min}, {speed_max}]"),
        )?;
        let heading_deg = s.f64("heading_deg")?;
        let heading = s
            .magnitude(
                "heading_deg",
                heading_deg,
                MAX_HEADING_DEG,
                "scenario::limits::MAX_HEADING_DEG",
            )?
            .to_radians();
        let altitude = s.f64_where("altitude", |v| v > 0.0, POS)?;
        let altitude = s.within(
            "altitude",
            altitude,
            (MIN_ALTITUDE, MAX_ALTITUDE),
            "scenario::limits::MIN_ALTITUDE, MAX_ALTITUDE; the slant range and its powers must stay finite",
        )?;
        let accel_max = s.f64_where("accel_max", |v| v >= 0.0, NONNEG)?;
        let accel_max = s.within(
            "accel_max",
            accel_max,
            (0.0, MAX_ACCEL),
            "scenario::limits::MAX_ACCEL",
        )?;
        let bank_max_deg =
            s.f64_where("bank_max_deg", |v| (0.0..90.0).contains(&v), "in [0, 90)")?;
        let bank_max_deg = s.within(
            "bank_max_deg",
            bank_max_deg,
            (0.0, MAX_BANK_DEG),
            "scenario::limits::MAX_BANK_DEG; tan(bank) must stay bounded",
        )?;
        let sensor = match s.opt_table("sensor")? {
            None => SensorParams::default(),
            Some(st) => {
                let d = SensorParams::default();
                let mut ss = Section::new(format!("uav[{j}].sensor"), st);
                ss.known(SENSOR_KEYS)?;
                let read = |ss: &mut Section,
                            name: &'static str,
                            default: f64|
                 -> Result<f64, InputError> {
                    match ss.opt_f64(name)? {
                        None => Ok(default),
                        Some(v) => {
                            let v = ss.check(name, v, |v| v >= 0.0, NONNEG)?;
                            ss.within(
                                name,
                                v,
                                (0.0, MAX_NOISE),
                                &format!("scenario::limits::MAX_NOISE; {WHY_NOISE}"),
                            )
                        }
                    }
                };
                let range_noise = read(&mut ss, "range_noise", d.range_noise)?;
                let bearing_noise = read(&mut ss, "bearing_noise", d.bearing_noise)?;
                let floor = read(&mut ss, "floor", d.floor)?;
                if floor == 0.0 && (range_noise == 0.0 || bearing_noise == 0.0) {
                    return Err(ss.err(
                        "floor",
                        "must be > 0 when range_noise or bearing_noise is 0 (the measurement covariance would be singular)",
                    ));
                }
                let sigma_min = floor + range_noise.min(bearing_noise) * altitude;
                if sigma_min < MIN_SENSOR_STD {
                    return Err(ss.err(
                        "floor",
                        format!(
                            "the smallest measurement std, floor + min(range_noise, bearing_noise) * altitude = {} m, must be >= {} m (scenario::limits::MIN_SENSOR_STD; the measurement covariance must stay invertible)",
                            num(sigma_min),
                            num(MIN_SENSOR_STD)
                        ),
                    ));
                }
                let (footprint, detection_probability, clutter_rate) = parse_sensing(&mut ss)?;
                ss.finish()?;
                SensorParams {
                    range_noise,
                    bearing_noise,
                    floor,
                    footprint,
                    detection_probability,
                    clutter_rate,
                }
            }
        };
        s.finish()?;
        uavs.push(Uav {
            state: UavState {
                x,
                y,
                speed,
                heading,
            },
            altitude,
            limits: UavLimits {
                speed_min,
                speed_max,
                accel_max,
                bank_max: bank_max_deg.to_radians(),
            },
            sensor,
        });
    }

    let mut targets = Vec::with_capacity(target_tables.len());
    for (i, t) in target_tables.iter().enumerate() {
        let mut s = Section::new(format!("target[{i}]"), t);
        s.known(&["x", "y", "vx", "vy", "process_noise", "pos_std", "vel_std"])?;
        let x = s.f64("x")?;
        let x = s.magnitude("x", x, MAX_POSITION, WHY_POSITION)?;
        let y = s.f64("y")?;
        let y = s.magnitude("y", y, MAX_POSITION, WHY_POSITION)?;
        let vx = s.f64("vx")?;
        let vx = s.magnitude("vx", vx, MAX_SPEED, WHY_SPEED)?;
        let vy = s.f64("vy")?;
        let vy = s.magnitude("vy", vy, MAX_SPEED, WHY_SPEED)?;
        let process_noise = s.f64_where("process_noise", |v| v >= 0.0, NONNEG)?;
        let process_noise = s.within(
            "process_noise",
            process_noise,
            (0.0, MAX_NOISE),
            &format!("scenario::limits::MAX_NOISE; {WHY_NOISE}"),
        )?;
        let std_why = format!("scenario::limits::MIN_STD, MAX_STD; {WHY_NOISE}");
        let pos_std = s.f64_where("pos_std", |v| v > 0.0, POS)?;
        let pos_std = s.within("pos_std", pos_std, (MIN_STD, MAX_STD), &std_why)?;
        let vel_std = s.f64_where("vel_std", |v| v > 0.0, POS)?;
        let vel_std = s.within("vel_std", vel_std, (MIN_STD, MAX_STD), &std_why)?;
        s.finish()?;
        targets.push(TargetBelief {
            mean: Vector4::new(x, y, vx, vy),
            cov: initial_cov(pos_std, vel_std),
            process_noise,
        });
    }

    let discrete = match discrete_table {
        None => None,
        Some(t) => {
            let mut s = Section::new("discrete", t);
            s.known(&["accels", "banks_deg"])?;
            let accels = s.f64_list("accels")?;
            let banks_deg = s.f64_list("banks_deg")?;
            s.finish()?;
            for (j, uav) in uavs.iter().enumerate() {
                for (i, a) in accels.iter().enumerate() {
                    if a.abs() > uav.limits.accel_max {
                        return Err(InputError::new(
                            format!("discrete.accels[{i}]"),
                            format!(
                                "|{a}| exceeds uav[{j}].accel_max = {}",
                                uav.limits.accel_max
                            ),
                        ));
                    }
                }
                let bank_max_deg = uav.limits.bank_max.to_degrees();
                for (i, b) in banks_deg.iter().enumerate() {
                    if b.abs() > bank_max_deg * (1.0 + 1e-12) {
                        return Err(InputError::new(
                            format!("discrete.banks_deg[{i}]"),
                            format!("|{b}| exceeds uav[{j}].bank_max_deg = {bank_max_deg}"),
                        ));
                    }
                }
            }
            Some(DiscreteActions {
                accels,
                banks: banks_deg.iter().map(|b| b.to_radians()).collect(),
            })
        }
    };

    let environment = parse_environment(wind_table, constraints_table, &obstacle_tables)?;
    let tracker = parse_tracker(tracker_table)?;
    let problem = Problem::new(dt, horizon, gravity, objective, discrete, uavs, targets)?
        .with_environment(environment)?
        .with_tracker(tracker)?;
    check_sensor_conditioning(&problem)?;
    Ok(Scenario { name, problem })
}

/// The sensing limits of a `[uav.sensor]` section (spec §10): footprint,
/// detection probability and clutter rate. (Their combination with the
/// tracker is checked by [`Problem::with_tracker`].)
fn parse_sensing(ss: &mut Section) -> Result<(Footprint, f64, f64), InputError> {
    let d = Footprint::default();
    let max_range = match ss.opt_f64("max_range")? {
        None => d.max_range,
        Some(r) => {
            let r = ss.check("max_range", r, |v| v > 0.0, POS)?;
            ss.within(
                "max_range",
                r,
                (0.0, MAX_DISTANCE),
                "scenario::limits::MAX_DISTANCE",
            )?
        }
    };
    let fov = match ss.opt_f64("fov_deg")? {
        None => d.fov,
        Some(f) => ss
            .check("fov_deg", f, |v| v > 0.0 && v <= 360.0, "in (0, 360]")?
            .to_radians(),
    };
    let fov_center = match ss.opt_f64("fov_center_deg")? {
        None => d.fov_center,
        Some(c) => ss
            .magnitude("fov_center_deg", c, 360.0, "one turn either way")?
            .to_radians(),
    };
    let pd = match ss.opt_f64("detection_probability")? {
        None => 1.0,
        Some(p) => ss.check(
            "detection_probability",
            p,
            |v| v > 0.0 && v <= 1.0,
            "in (0, 1]",
        )?,
    };
    let clutter = match ss.opt_f64("clutter_rate")? {
        None => 0.0,
        Some(c) => {
            let c = ss.check("clutter_rate", c, |v| v >= 0.0, NONNEG)?;
            ss.within(
                "clutter_rate",
                c,
                (0.0, MAX_CLUTTER_RATE),
                "scenario::limits::MAX_CLUTTER_RATE; the false alarms of one scan are held in memory",
            )?
        }
    };
    Ok((
        Footprint {
            max_range,
            fov,
            fov_center,
        },
        pd,
        clutter,
    ))
}

/// The `[tracker]` section (spec §10): the association and its gate.
fn parse_tracker(t: Option<&Table>) -> Result<TrackerSettings, InputError> {
    let mut out = TrackerSettings::default();
    let Some(t) = t else {
        return Ok(out);
    };
    let mut s = Section::new("tracker", t);
    s.known(&["association", "gate_probability"])?;
    match s.get("association") {
        None => {}
        Some(Value::String(a)) => {
            out.association = match a.as_str() {
                "known" => Association::Known,
                "gnn" => Association::Gnn,
                other => {
                    return Err(s.err(
                        "association",
                        format!("must be \"known\" or \"gnn\", got {}", shown(other)),
                    ));
                }
            }
        }
        Some(other) => {
            return Err(s.err(
                "association",
                format!("expected a string, got {}", type_name(other)),
            ));
        }
    }
    if let Some(g) = s.opt_f64("gate_probability")? {
        out.gate_probability =
            s.check("gate_probability", g, |v| v > 0.0 && v < 1.0, "in (0, 1)")?;
    }
    s.finish()?;
    Ok(out)
}

/// The `[wind]`, `[constraints]` and `[[obstacle]]` sections (spec §9).
fn parse_environment(
    wind: Option<&Table>,
    constraints: Option<&Table>,
    obstacles: &[&Table],
) -> Result<Environment, InputError> {
    let mut env = Environment::default();
    if let Some(t) = wind {
        let mut s = Section::new("wind", t);
        s.known(&["vx", "vy"])?;
        let vx = s.opt_f64("vx")?.unwrap_or(0.0);
        let vx = s.magnitude("vx", vx, MAX_SPEED, WHY_SPEED)?;
        let vy = s.opt_f64("vy")?.unwrap_or(0.0);
        let vy = s.magnitude("vy", vy, MAX_SPEED, WHY_SPEED)?;
        s.finish()?;
        env.wind = Vector2::new(vx, vy);
    }
    if let Some(t) = constraints {
        let mut s = Section::new("constraints", t);
        s.known(&["min_separation"])?;
        let d = s.opt_f64("min_separation")?.unwrap_or(0.0);
        let d = s.check("min_separation", d, |v| v >= 0.0, NONNEG)?;
        env.min_separation = s.within(
            "min_separation",
            d,
            (0.0, MAX_DISTANCE),
            "scenario::limits::MAX_DISTANCE",
        )?;
        s.finish()?;
    }
    for (i, t) in obstacles.iter().enumerate() {
        let mut s = Section::new(format!("obstacle[{i}]"), t);
        s.known(&["x", "y", "radius", "no_fly", "occludes"])?;
        let x = s.f64("x")?;
        let x = s.magnitude("x", x, MAX_POSITION, WHY_POSITION)?;
        let y = s.f64("y")?;
        let y = s.magnitude("y", y, MAX_POSITION, WHY_POSITION)?;
        let radius = s.f64_where("radius", |v| v > 0.0, POS)?;
        let radius = s.within(
            "radius",
            radius,
            (0.0, MAX_DISTANCE),
            "scenario::limits::MAX_DISTANCE",
        )?;
        let no_fly = s.opt_bool("no_fly")?.unwrap_or(true);
        let occludes = s.opt_bool("occludes")?.unwrap_or(true);
        s.finish()?;
        env.obstacles.push(Obstacle {
            center: Vector2::new(x, y),
            radius,
            no_fly,
            occludes,
        });
    }
    Ok(env)
}

/// Checks every sensor's std ratio against [`MAX_SENSOR_ANISOTROPY`] at
/// the nearest (the altitude) and the farthest slant range the horizon can
/// reach; the ratio is monotone in between. The error names `uav[j].sensor`.
pub(super) fn check_sensor_conditioning(p: &Problem) -> Result<(), InputError> {
    let reach = p.dt * p.horizon as f64;
    for (j, u) in p.uavs.iter().enumerate() {
        let far = p
            .targets
            .iter()
            .map(|t| {
                let d = ((t.mean[0] - u.state.x).powi(2) + (t.mean[1] - u.state.y).powi(2)).sqrt();
                let wind = p.environment.wind.norm();
                d + (u.limits.speed_max + wind + t.mean[2].hypot(t.mean[3])) * reach
            })
            .fold(0.0, f64::max);
        let h = u.altitude;
        for rho in [h, far.hypot(h)] {
            let (sa, sc) = u.sensor.sigmas(rho);
            let ratio = (sa / sc).max(sc / sa);
            if ratio > MAX_SENSOR_ANISOTROPY {
                return Err(InputError::new(
                    format!("uav[{j}].sensor"),
                    format!(
                        "the ratio of the along- and across-line-of-sight stds reaches {} at a slant range of {} m; it must be <= {} (scenario::limits::MAX_SENSOR_ANISOTROPY) so that the measurement covariance keeps its smaller eigenvalue (raise floor or bring range_noise and bearing_noise closer)",
                        num(ratio),
                        num(rho),
                        num(MAX_SENSOR_ANISOTROPY)
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The message for a horizon above [`MAX_HORIZON`].
pub(super) fn horizon_message(h: impl std::fmt::Display) -> String {
    format!("must be <= {MAX_HORIZON} (scenario::limits::MAX_HORIZON), got {h}")
}

/// Checks `H · n_uav · n_target <= MAX_PAIR_STEPS` (the objective's
/// workspace); the error names `horizon`.
pub(super) fn check_pair_steps(h: usize, n_uav: usize, n_target: usize) -> Result<(), InputError> {
    let pairs = h.saturating_mul(n_uav).saturating_mul(n_target);
    if pairs > limits::MAX_PAIR_STEPS {
        return Err(InputError::new(
            "horizon",
            format!(
                "horizon x UAVs x targets = {h} x {n_uav} x {n_target} = {pairs} exceeds {} (scenario::limits::MAX_PAIR_STEPS, the objective's workspace); use a shorter horizon or fewer UAVs or targets",
                limits::MAX_PAIR_STEPS
            ),
        ));
    }
    Ok(())
}

/// A user's key as shown in a message: at most 64 characters.
fn shown(key: &str) -> String {
    if key.chars().count() <= 64 {
        key.to_string()
    } else {
        format!("{}...", key.chars().take(64).collect::<String>())
    }
}

/// A number in a message: plain when readable, in exponent form when very
/// large or small (`1e12`, not `1000000000000`).
pub(crate) fn num(x: f64) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}
