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
//! Position and heading use the speed *before* the step.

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

impl UavState {
    /// The state after one step of length `dt` under `u` (gravity `g`).
    #[inline]
    pub fn step(&self, u: Control, limits: &UavLimits, dt: f64, g: f64) -> UavState {
        let (s, c) = self.heading.sin_cos();
        UavState {
            x: self.x + self.speed * dt * c,
            y: self.y + self.speed * dt * s,
            speed: (self.speed + u.accel * dt).clamp(limits.speed_min, limits.speed_max),
            heading: self.heading + g * dt * u.bank.tan() / self.speed,
        }
    }

    /// The state after one step flown at an explicitly given next speed
    /// (the speeds-as-variables formulation: no clamp, the next speed is a
    /// decision variable).
    #[inline]
    pub fn step_to_speed(&self, next_speed: f64, bank: f64, dt: f64, g: f64) -> UavState {
        let (s, c) = self.heading.sin_cos();
        UavState {
            x: self.x + self.speed * dt * c,
            y: self.y + self.speed * dt * s,
            speed: next_speed,
            heading: self.heading + g * dt * bank.tan() / self.speed,
        }
    }
}

impl UavLimits {
    /// Whether `u` lies inside the control box.
    pub fn contains(&self, u: Control) -> bool {
        u.accel.abs() <= self.accel_max && u.bank.abs() <= self.bank_max
    }
}
