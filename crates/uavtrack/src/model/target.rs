//! Nearly-constant-velocity target model (spec §1).
//!
//! State `χ = (p_x, p_y, v_x, v_y)`;
//!
//! ```text
//! χ' = F χ + v,   v ~ N(0, Q)
//! F = [[I, T I], [0, I]]
//! Q = q [[T³/3 I, T²/2 I], [T²/2 I, T I]]
//! ```
//!
//! with `q` the process-noise intensity (m²/s³).

use nalgebra::{Matrix4, Vector4};

/// Transition matrix and process noise of one target for a step `dt`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetModel {
    /// State transition `F`.
    pub f: Matrix4<f64>,
    /// Process noise covariance `Q`.
    pub q: Matrix4<f64>,
}

impl TargetModel {
    /// The model for step `dt` (s) and noise intensity `q` (m²/s³).
    pub fn new(dt: f64, q: f64) -> Self {
        let mut f = Matrix4::identity();
        f[(0, 2)] = dt;
        f[(1, 3)] = dt;
        let (a, b, c) = (dt.powi(3) / 3.0 * q, dt * dt / 2.0 * q, dt * q);
        #[rustfmt::skip]
        let qm = Matrix4::new(
            a, 0.0, b, 0.0,
            0.0, a, 0.0, b,
            b, 0.0, c, 0.0,
            0.0, b, 0.0, c,
        );
        Self { f, q: qm }
    }

    /// Noise-free propagation of a mean `F χ`.
    #[inline]
    pub fn propagate(&self, mean: &Vector4<f64>) -> Vector4<f64> {
        self.f * mean
    }

    /// Covariance prediction `F P Fᵀ + Q`.
    #[inline]
    pub fn predict_cov(&self, p: &Matrix4<f64>) -> Matrix4<f64> {
        self.f * p * self.f.transpose() + self.q
    }
}
