//! UAV kinematics (spec §1).
//!
//! State `s = (x, y, V, θ)`: ground position (m), speed (m/s), heading (rad,
//! 0 = +x, counter-clockwise). Control `u = (a, φ)`: along-track acceleration
//! (m/s²) and bank angle (rad). One step of length `T`:
//!
//! ```text
//! x' = x + V T cos θ
//! y' = y + V T sin θ
//! θ' = θ + g T tan φ / V
//! V' = clamp(V + a T, V_min, V_max)
//! ```
//!
//! Position and heading use the speed *before* the step. The step itself
//! is [`crate::model::Physics::step`] (the one copy, shared by every part of
//! the program); this file holds the state and control types.

/// Kinematic state of one UAV.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UavState {
    /// East position (m).
    pub x: f64,
    /// North position (m).
    pub y: f64,
    /// Speed (m/s).
    pub speed: f64,
    /// Heading (rad, 0 = +x axis, counter-clockwise positive).
    pub heading: f64,
}

/// Control bounds and speed envelope of one UAV.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UavLimits {
    /// Minimum speed (m/s), > 0.
    pub speed_min: f64,
    /// Maximum speed (m/s).
    pub speed_max: f64,
    /// Bound on |a| (m/s²).
    pub accel_max: f64,
    /// Bound on |φ| (rad), < π/2.
    pub bank_max: f64,
}

/// One step's control of one UAV.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Control {
    /// Along-track acceleration (m/s²).
    pub accel: f64,
    /// Bank angle (rad).
    pub bank: f64,
}

impl UavLimits {
    /// Whether `u` lies inside the control box.
    pub fn contains(&self, u: Control) -> bool {
        u.accel.abs() <= self.accel_max && u.bank.abs() <= self.bank_max
    }
}
