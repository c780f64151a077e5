//! Control plans and their JSON form (spec §7).
//!
//! A [`Plan`] holds one list of `H` controls per UAV. The flat layout used by
//! the objective and the solvers is `x[(j H + k) 2 + 0] = a` (m/s²) and
//! `x[(j H + k) 2 + 1] = φ` (rad) for UAV `j`, step `k`.
//!
//! JSON (degrees for angles):
//! `{"controls": [[{"accel": 0.0, "bank_deg": 3.0}, ...], ...]}`.

use crate::error::InputError;
use crate::model::Control;
use crate::problem::Problem;
use crate::scenario::limits::{MAX_ACCEL, MAX_HORIZON, MAX_PAIR_STEPS, MAX_PLAN_BYTES, MAX_UAVS};
use serde_json::Value;

/// Name of a JSON value's type, for messages (never the value itself,
/// which may be arbitrarily long).
fn json_type(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// A plan: `controls[j][k]` is UAV `j`'s control at step `k`.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// One list of controls per UAV.
    pub controls: Vec<Vec<Control>>,
}

impl Plan {
    /// The all-zero plan for `problem` (straight, constant-speed flight).
    pub fn zeros(problem: &Problem) -> Self {
        Self {
            controls: vec![vec![Control::default(); problem.horizon]; problem.uavs.len()],
        }
    }

    /// Plan from a flat vector with `n_uav` UAVs.
    pub fn from_flat(x: &[f64], n_uav: usize) -> Self {
        let h = x.len() / (2 * n_uav.max(1));
        let controls = (0..n_uav)
            .map(|j| {
                (0..h)
                    .map(|k| Control {
                        accel: x[(j * h + k) * 2],
                        bank: x[(j * h + k) * 2 + 1],
                    })
                    .collect()
            })
            .collect();
        Self { controls }
    }

    /// The flat vector of this plan.
    pub fn to_flat(&self) -> Vec<f64> {
        self.controls
            .iter()
            .flat_map(|row| row.iter().flat_map(|c| [c.accel, c.bank]))
            .collect()
    }

    /// Checks the plan's shape and bounds against `problem`.
    pub fn validate(&self, problem: &Problem) -> Result<(), InputError> {
        if self.controls.len() != problem.uavs.len() {
            return Err(InputError::new(
                "controls",
                format!(
                    "expected one list per UAV ({} UAVs), got {} lists",
                    problem.uavs.len(),
                    self.controls.len()
                ),
            ));
        }
        for (j, (row, uav)) in self.controls.iter().zip(&problem.uavs).enumerate() {
            if row.len() != problem.horizon {
                return Err(InputError::new(
                    format!("controls[{j}]"),
                    format!(
                        "expected {} steps (the horizon), got {}",
                        problem.horizon,
                        row.len()
                    ),
                ));
            }
            for (k, c) in row.iter().enumerate() {
                let lim = &uav.limits;
                // Tolerate rounding from the degree conversion at the bound.
                let tol = 1e-12;
                if c.accel.abs() > lim.accel_max * (1.0 + tol) {
                    return Err(InputError::new(
                        format!("controls[{j}][{k}].accel"),
                        format!(
                            "must be within ±{} (uav[{j}].accel_max), got {}",
                            lim.accel_max, c.accel
                        ),
                    ));
                }
                if c.bank.abs() > lim.bank_max * (1.0 + tol) {
                    return Err(InputError::new(
                        format!("controls[{j}][{k}].bank_deg"),
                        format!(
                            "must be within ±{} (uav[{j}].bank_max_deg), got {}",
                            lim.bank_max.to_degrees(),
                            c.bank.to_degrees()
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Parses plan JSON text. Shape and bounds against a problem are
    /// checked separately by [`Plan::validate`]; here the sizes and
    /// magnitudes of [`crate::scenario::limits`] (text length, number of
    /// lists and steps, `|accel| <= MAX_ACCEL`, `|bank_deg| < 90`).
    pub fn from_json_str(text: &str) -> Result<Self, InputError> {
        if text.len() > MAX_PLAN_BYTES {
            return Err(InputError::new(
                "plan",
                format!(
                    "the text is {} bytes, more than the {MAX_PLAN_BYTES} accepted (scenario::limits::MAX_PLAN_BYTES)",
                    text.len()
                ),
            ));
        }
        let v: Value = serde_json::from_str(text)
            .map_err(|e| InputError::new("plan", format!("invalid JSON: {e}")))?;
        Self::from_json_value(&v)
    }

    /// Parses the plan from a JSON value holding a `"controls"` array.
    pub fn from_json_value(v: &Value) -> Result<Self, InputError> {
        let obj = v
            .as_object()
            .ok_or_else(|| InputError::new("plan", "expected a JSON object with \"controls\""))?;
        let rows = obj
            .get("controls")
            .ok_or_else(|| InputError::new("controls", "missing key"))?
            .as_array()
            .ok_or_else(|| InputError::new("controls", "expected an array of arrays"))?;
        if rows.len() > MAX_UAVS {
            return Err(InputError::new(
                "controls",
                format!(
                    "at most {MAX_UAVS} lists (one per UAV, scenario::limits::MAX_UAVS) are accepted, got {}",
                    rows.len()
                ),
            ));
        }
        let mut total = 0usize;
        let mut controls = Vec::with_capacity(rows.len());
        for (j, row) in rows.iter().enumerate() {
            let row = row.as_array().ok_or_else(|| {
                InputError::new(
                    format!("controls[{j}]"),
                    format!("expected an array, got {}", json_type(row)),
                )
            })?;
            if row.len() > MAX_HORIZON {
                return Err(InputError::new(
                    format!("controls[{j}]"),
                    format!(
                        "at most {MAX_HORIZON} steps (scenario::limits::MAX_HORIZON) are accepted, got {}",
                        row.len()
                    ),
                ));
            }
            total += row.len();
            if total > MAX_PAIR_STEPS {
                return Err(InputError::new(
                    format!("controls[{j}]"),
                    format!(
                        "more than {MAX_PAIR_STEPS} controls in all (scenario::limits::MAX_PAIR_STEPS)"
                    ),
                ));
            }
            let mut out = Vec::with_capacity(row.len());
            for (k, item) in row.iter().enumerate() {
                let key = format!("controls[{j}][{k}]");
                let item = item.as_object().ok_or_else(|| {
                    InputError::new(
                        &key,
                        format!(
                            "expected an object {{\"accel\", \"bank_deg\"}}, got {}",
                            json_type(item)
                        ),
                    )
                })?;
                for name in item.keys() {
                    if name != "accel" && name != "bank_deg" {
                        let shown: String = name.chars().take(40).collect();
                        let more = if shown.len() < name.len() { "..." } else { "" };
                        return Err(InputError::new(
                            format!("{key}.{shown}{more}"),
                            "unknown key",
                        ));
                    }
                }
                let num = |name: &str, max: f64| -> Result<f64, InputError> {
                    let v = item
                        .get(name)
                        .ok_or_else(|| InputError::new(format!("{key}.{name}"), "missing key"))?;
                    let x = v.as_f64().ok_or_else(|| {
                        InputError::new(
                            format!("{key}.{name}"),
                            format!("expected a number, got {}", json_type(v)),
                        )
                    })?;
                    if !x.is_finite() {
                        return Err(InputError::new(format!("{key}.{name}"), "must be finite"));
                    }
                    if x.abs() > max {
                        return Err(InputError::new(
                            format!("{key}.{name}"),
                            format!(
                                "must be within ±{}, got {}",
                                crate::scenario::parse_num(max),
                                crate::scenario::parse_num(x)
                            ),
                        ));
                    }
                    Ok(x)
                };
                let accel = num("accel", MAX_ACCEL)?;
                let bank_deg = num("bank_deg", 90.0)?;
                if bank_deg.abs() == 90.0 {
                    return Err(InputError::new(
                        format!("{key}.bank_deg"),
                        "must be strictly within ±90",
                    ));
                }
                out.push(Control {
                    accel,
                    bank: bank_deg.to_radians(),
                });
            }
            controls.push(out);
        }
        Ok(Self { controls })
    }

    /// Makes every bank exactly the value that its degrees read back as
    /// (`bank.to_degrees().to_radians()`, repeated until it is stable), so
    /// that the plan written as JSON ([`Plan::to_json_value`], banks in
    /// degrees) and read back ([`Plan::from_json_value`]) is this plan bit
    /// for bit. Returns whether a bank changed.
    ///
    /// `J` is discontinuous where a line of sight touches an occluder, so
    /// a plan on such an edge can change `J` in its last bit; the registry
    /// applies this to every returned plan before evaluating it.
    pub fn snap_to_degrees(&mut self) -> bool {
        let mut changed = false;
        for c in self.controls.iter_mut().flatten() {
            for _ in 0..8 {
                let back = c.bank.to_degrees().to_radians();
                if back.to_bits() == c.bank.to_bits() || !back.is_finite() {
                    break;
                }
                c.bank = back;
                changed = true;
            }
        }
        changed
    }

    /// The plan as JSON (the `"controls"` array, degrees for banks).
    pub fn to_json_value(&self) -> Value {
        Value::Array(
            self.controls
                .iter()
                .map(|row| {
                    Value::Array(
                        row.iter()
                            .map(|c| serde_json::json!({"accel": c.accel, "bank_deg": c.bank.to_degrees()}))
                            .collect(),
                    )
                })
                .collect(),
        )
    }
}
