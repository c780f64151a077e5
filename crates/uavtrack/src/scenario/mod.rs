//! Scenario files (spec §6) and built-in presets.
//!
//! A scenario is TOML; [`Scenario::from_toml_str`] parses and validates it.
//! Every unknown key, missing key, wrong type, non-finite number or value
//! outside its domain is an [`InputError`] naming the key, e.g.
//! `uav[0].speed_min: must be > 0, got 0`. Angles are degrees in the file,
//! radians in the returned [`Problem`].

pub mod limits;
mod parse;
pub mod presets;

pub use parse::SENSOR_KEYS;
pub(crate) use parse::num as parse_num;

use crate::error::InputError;
use crate::problem::Problem;

/// A validated scenario: a name and the initial planning problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Scenario name.
    pub name: String,
    /// The initial problem (UAV states, target priors, horizon, ...).
    pub problem: Problem,
}

impl Scenario {
    /// Parses and validates scenario TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self, InputError> {
        parse::parse(text)
    }

    /// A built-in preset by name (see [`presets::PRESETS`]).
    pub fn preset(name: &str) -> Result<Self, InputError> {
        let text = presets::toml(name).ok_or_else(|| {
            InputError::new(
                "preset",
                format!(
                    "unknown preset '{name}'; available: {}",
                    presets::names().join(", ")
                ),
            )
        })?;
        Self::from_toml_str(text)
    }

    /// Replaces the horizon (the `--horizon` override), checked against
    /// the same limits as the file's `horizon` ([`limits::MAX_HORIZON`],
    /// [`limits::MAX_PAIR_STEPS`], and [`limits::MAX_SENSOR_ANISOTROPY`]
    /// over the ranges the longer horizon reaches).
    pub fn with_horizon(mut self, horizon: usize) -> Result<Self, InputError> {
        if horizon == 0 {
            return Err(InputError::new("horizon", "must be >= 1, got 0"));
        }
        if horizon > limits::MAX_HORIZON {
            return Err(InputError::new("horizon", parse::horizon_message(horizon)));
        }
        parse::check_pair_steps(horizon, self.problem.uavs.len(), self.problem.targets.len())?;
        self.problem.horizon = horizon;
        parse::check_sensor_conditioning(&self.problem)?;
        Ok(self)
    }
}

#[cfg(test)]
mod tests;
