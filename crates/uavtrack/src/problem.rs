//! The planning problem: UAVs, target beliefs and the horizon.
//!
//! A [`Problem`] is what every planner solves: the current UAV states and
//! limits, the current Gaussian belief `(ξ, P)` of each target, the step
//! length, horizon and objective. A [`crate::scenario::Scenario`] builds the
//! initial one; the closed loop builds a new one at every step.

use crate::filter::ObjectiveKind;
use crate::model::{Physics, SensorParams, TargetModel, UavLimits, UavState};
use nalgebra::{Matrix4, Vector4};

/// One UAV: state, altitude, limits and sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct Uav {
    /// Current kinematic state.
    pub state: UavState,
    /// Flight altitude `h` (m), > 0.
    pub altitude: f64,
    /// Control bounds and speed envelope.
    pub limits: UavLimits,
    /// Sensor noise parameters.
    pub sensor: SensorParams,
}

/// Gaussian belief of one target and its motion noise.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetBelief {
    /// Mean `ξ = (p_x, p_y, v_x, v_y)`.
    pub mean: Vector4<f64>,
    /// Covariance `P` (SPD).
    pub cov: Matrix4<f64>,
    /// Process-noise intensity `q` (m²/s³).
    pub process_noise: f64,
}

/// Discrete action levels of the tree solvers (spec §4).
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteActions {
    /// Acceleration levels (m/s²).
    pub accels: Vec<f64>,
    /// Bank levels (rad).
    pub banks: Vec<f64>,
}

impl DiscreteActions {
    /// Number of actions per UAV and step (`M N`).
    pub fn len(&self) -> usize {
        self.accels.len().saturating_mul(self.banks.len())
    }

    /// Whether there are no actions.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Action `i` in the order of the lists: accelerations outer, banks inner.
    pub fn action(&self, i: usize) -> crate::model::Control {
        let nb = self.banks.len();
        crate::model::Control {
            accel: self.accels[i / nb],
            bank: self.banks[i % nb],
        }
    }
}

/// A planning problem (what one NBO solve sees).
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Step length `T` (s).
    pub dt: f64,
    /// Horizon `H` (steps).
    pub horizon: usize,
    /// Gravity `g` (m/s²).
    pub gravity: f64,
    /// Objective kind.
    pub objective: ObjectiveKind,
    /// Discrete action levels, if any.
    pub discrete: Option<DiscreteActions>,
    /// UAVs (at least one).
    pub uavs: Vec<Uav>,
    /// Targets (at least one).
    pub targets: Vec<TargetBelief>,
}

impl Problem {
    /// Number of decision variables of the continuous problem
    /// (`2 H` per UAV: acceleration and bank per step).
    pub fn dim(&self) -> usize {
        2 * self.horizon * self.uavs.len()
    }

    /// The physics of the problem (step length, gravity, environment): the
    /// one UAV step and sensor observation every solver and the closed loop
    /// use.
    pub fn physics(&self) -> Physics {
        Physics::new(self.dt, self.gravity)
    }

    /// The motion model of target `i`.
    pub fn target_model(&self, i: usize) -> TargetModel {
        TargetModel::new(self.dt, self.targets[i].process_noise)
    }

    /// Nominal (noise-free) means of target `i` at steps `1..=H`.
    pub fn nominal_means(&self, i: usize) -> Vec<Vector4<f64>> {
        let model = self.target_model(i);
        let mut m = self.targets[i].mean;
        (0..self.horizon)
            .map(|_| {
                m = model.propagate(&m);
                m
            })
            .collect()
    }

    /// Nominal ground positions `G ξ_{i,k}` of target `i` at steps `1..=H`
    /// (where the sensor models are evaluated).
    pub fn nominal_positions(&self, i: usize) -> Vec<nalgebra::Vector2<f64>> {
        self.nominal_means(i)
            .iter()
            .map(|m| nalgebra::Vector2::new(m[0], m[1]))
            .collect()
    }

    /// Lower and upper bounds of the flat control vector (layout of
    /// [`crate::plan::Plan::to_flat`]).
    pub fn control_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let mut lo = Vec::with_capacity(self.dim());
        let mut hi = Vec::with_capacity(self.dim());
        for uav in &self.uavs {
            for _ in 0..self.horizon {
                lo.extend([-uav.limits.accel_max, -uav.limits.bank_max]);
                hi.extend([uav.limits.accel_max, uav.limits.bank_max]);
            }
        }
        (lo, hi)
    }
}

/// Diagonal initial covariance from position and velocity standard deviations.
pub fn initial_cov(pos_std: f64, vel_std: f64) -> Matrix4<f64> {
    Matrix4::from_diagonal(&Vector4::new(
        pos_std * pos_std,
        pos_std * pos_std,
        vel_std * vel_std,
        vel_std * vel_std,
    ))
}
