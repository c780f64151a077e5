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

use crate::filter::Sym4;
use nalgebra::{Matrix4, Vector4};

/// Transition and process noise of one target for a step `dt`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetModel {
    /// Step length `T` (s).
    dt: f64,
    /// Process noise covariance `Q`, packed.
    q: Sym4,
}

impl TargetModel {
    /// The model for step `dt` (s) and noise intensity `q` (m²/s³).
    pub fn new(dt: f64, q: f64) -> Self {
        let (a, b, c) = (dt.powi(3) / 3.0 * q, dt * dt / 2.0 * q, dt * q);
        // Packed upper triangle (00, 01, 02, 03, 11, 12, 13, 22, 23, 33).
        let q = Sym4([a, 0.0, b, 0.0, a, 0.0, b, c, 0.0, c]);
        Self { dt, q }
    }

    /// Step length `T` (s).
    #[inline]
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Process noise `Q`, packed.
    #[inline]
    pub fn q(&self) -> &Sym4 {
        &self.q
    }

    /// State transition `F` as a full matrix (for the adjoint and the export).
    pub fn f(&self) -> Matrix4<f64> {
        let mut f = Matrix4::identity();
        f[(0, 2)] = self.dt;
        f[(1, 3)] = self.dt;
        f
    }

    /// Noise-free propagation of a state or mean, `F χ`.
    #[inline]
    pub fn propagate(&self, mean: &Vector4<f64>) -> Vector4<f64> {
        Vector4::new(
            mean[0] + self.dt * mean[2],
            mean[1] + self.dt * mean[3],
            mean[2],
            mean[3],
        )
    }

    /// The one covariance prediction `F P Fᵀ + Q` ([`Sym4::predict`]).
    #[inline]
    pub fn predict(&self, p: &Sym4) -> Sym4 {
        p.predict(self.dt, &self.q)
    }
}
