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
    /// Step length `T` (s).
    dt: f64,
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
        Self { f, q: qm, dt }
    }

    /// Noise-free propagation of a mean `F χ`.
    #[inline]
    pub fn propagate(&self, mean: &Vector4<f64>) -> Vector4<f64> {
        self.f * mean
    }

    /// Covariance prediction `F P Fᵀ + Q`.
    ///
    /// Written out by 2×2 blocks, `P = [[A, B], [Bᵀ, C]]`:
    /// `A' = A + T (B + Bᵀ) + T² C`, `B' = B + T C`, `C' = C`, plus `Q`
    /// (about a fifth of the flops of two dense 4×4 products). `P` must be
    /// symmetric; the result is exactly symmetric.
    #[inline]
    pub fn predict_cov(&self, p: &Matrix4<f64>) -> Matrix4<f64> {
        let t = self.dt;
        // Column-major storage: m[c][r].
        let m = &p.data.0;
        let q = &self.q.data.0;
        let (p00, p01, p11) = (m[0][0], m[1][0], m[1][1]);
        let (p02, p03, p12, p13) = (m[2][0], m[3][0], m[2][1], m[3][1]);
        let (p22, p23, p33) = (m[2][2], m[3][2], m[3][3]);
        let a00 = p00 + t * (2.0 * p02 + t * p22) + q[0][0];
        let a01 = p01 + t * (p03 + p12 + t * p23) + q[1][0];
        let a11 = p11 + t * (2.0 * p13 + t * p33) + q[1][1];
        let b02 = p02 + t * p22 + q[2][0];
        let b03 = p03 + t * p23 + q[3][0];
        let b12 = p12 + t * p23 + q[2][1];
        let b13 = p13 + t * p33 + q[3][1];
        let c22 = p22 + q[2][2];
        let c23 = p23 + q[3][2];
        let c33 = p33 + q[3][3];
        #[rustfmt::skip]
        let out = Matrix4::new(
            a00, a01, b02, b03,
            a01, a11, b12, b13,
            b02, b12, c22, c23,
            b03, b13, c23, c33,
        );
        out
    }
}
