//! Kalman filter for the targets (spec §3).
//!
//! Measurement matrix `G = [I 0]` (the sensor sees ground position). With
//! every UAV's measurement fused (noises independent across UAVs) the
//! posterior is
//!
//! ```text
//! P = (Pp⁻¹ + Σ_j Gᵀ R_j⁻¹ G)⁻¹ = Pp − K G Pp,   K = Pp Gᵀ (G Pp Gᵀ + R_eff)⁻¹
//! ```
//!
//! with `R_eff = (Σ_j R_j⁻¹)⁻¹`; the second, algebraically equivalent form
//! inverts only 2×2 matrices.

pub mod sym4;

pub use sym4::Sym4;

use nalgebra::{Matrix2, Matrix4, Matrix4x2, Vector2, Vector4};

/// Scalar cost `c(P)` summed by the objective (spec §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ObjectiveKind {
    /// `c(P) = tr(P)` (the default).
    #[default]
    Trace,
    /// `c(P) = tr(G P Gᵀ)`: position variance only.
    Position,
}

impl ObjectiveKind {
    /// `c(P)`.
    #[inline]
    pub fn cost(self, p: &Matrix4<f64>) -> f64 {
        match self {
            ObjectiveKind::Trace => p.trace(),
            ObjectiveKind::Position => p[(0, 0)] + p[(1, 1)],
        }
    }

    /// `∂c/∂P` (a constant diagonal matrix).
    #[inline]
    pub fn weight(self) -> Matrix4<f64> {
        match self {
            ObjectiveKind::Trace => Matrix4::identity(),
            ObjectiveKind::Position => Matrix4::from_diagonal(&Vector4::new(1.0, 1.0, 0.0, 0.0)),
        }
    }

    /// Name used in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            ObjectiveKind::Trace => "trace",
            ObjectiveKind::Position => "position",
        }
    }
}

/// Posterior of a measurement update and its gain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Update {
    /// Posterior covariance `P`.
    pub cov: Matrix4<f64>,
    /// Kalman gain `K` (4×2).
    pub gain: Matrix4x2<f64>,
}

/// Measurement update of the prior covariance `pp` with the effective
/// measurement covariance `r_eff` (`R` of one sensor, or `(Σ R_j⁻¹)⁻¹`).
#[inline]
pub fn update_cov(pp: &Matrix4<f64>, r_eff: &Matrix2<f64>) -> Update {
    // Column-major storage: m[c][r]; Pp is symmetric, so m[c][r] = m[r][c].
    let m = &pp.data.0;
    let w00 = m[0][0] + r_eff[(0, 0)];
    let w01 = m[1][0] + 0.5 * (r_eff[(0, 1)] + r_eff[(1, 0)]);
    let w11 = m[1][1] + r_eff[(1, 1)];
    let inv_det = 1.0 / (w00 * w11 - w01 * w01);
    let (i00, i01, i11) = (w11 * inv_det, -w01 * inv_det, w00 * inv_det);
    // K = Pp Gᵀ W⁻¹; row r of Pp Gᵀ is (Pp[r][0], Pp[r][1]).
    let mut k = [[0.0; 2]; 4];
    for (r, kr) in k.iter_mut().enumerate() {
        let (g0, g1) = (m[0][r], m[1][r]);
        *kr = [g0 * i00 + g1 * i01, g0 * i01 + g1 * i11];
    }
    // P = Pp − K (G Pp): the upper triangle, mirrored, so P is exactly symmetric.
    let mut cov = [[0.0; 4]; 4];
    for c in 0..4 {
        let (g0, g1) = (m[0][c], m[1][c]);
        for r in 0..=c {
            let v = m[c][r] - k[r][0] * g0 - k[r][1] * g1;
            cov[c][r] = v;
            cov[r][c] = v;
        }
    }
    Update {
        cov: Matrix4::from_data(nalgebra::ArrayStorage(cov)),
        gain: Matrix4x2::new(
            k[0][0], k[0][1], k[1][0], k[1][1], k[2][0], k[2][1], k[3][0], k[3][1],
        ),
    }
}

/// Measurement update of a mean with measurement `z` and gain `gain`.
#[inline]
pub fn update_mean(prior: &Vector4<f64>, gain: &Matrix4x2<f64>, z: &Vector2<f64>) -> Vector4<f64> {
    let innovation = z - prior.fixed_rows::<2>(0);
    prior + gain * innovation
}
