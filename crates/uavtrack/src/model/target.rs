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
        let mut out = Matrix4::zeros();
        for r in 0..2 {
            for c in r..2 {
                // B + Bᵀ uses B[r][c] = P[r][c+2] and B[c][r] = P[c][r+2].
                let a = p[(r, c)] + t * (p[(r, c + 2)] + p[(c, r + 2)]) + t * t * p[(r + 2, c + 2)];
                out[(r, c)] = a + self.q[(r, c)];
                out[(c, r)] = out[(r, c)];
                let cc = p[(r + 2, c + 2)] + self.q[(r + 2, c + 2)];
                out[(r + 2, c + 2)] = cc;
                out[(c + 2, r + 2)] = cc;
            }
            for c in 0..2 {
                let b = p[(r, c + 2)] + t * p[(r + 2, c + 2)] + self.q[(r, c + 2)];
                out[(r, c + 2)] = b;
                out[(c + 2, r)] = b;
            }
        }
        out
    }
}
