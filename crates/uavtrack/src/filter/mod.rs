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

use crate::model::sensor::inverse2;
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
    let pg: Matrix4x2<f64> = pp.fixed_columns::<2>(0).into_owned();
    let w = pp.fixed_view::<2, 2>(0, 0) + r_eff;
    let gain = pg * inverse2(&w);
    // P = Pp − K (G Pp): the upper triangle, mirrored, so P is exactly symmetric.
    let mut cov = Matrix4::zeros();
    for c in 0..4 {
        for r in 0..=c {
            let v = pp[(r, c)] - gain[(r, 0)] * pg[(c, 0)] - gain[(r, 1)] * pg[(c, 1)];
            cov[(r, c)] = v;
            cov[(c, r)] = v;
        }
    }
    Update { cov, gain }
}

/// Measurement update of a mean with measurement `z` and gain `gain`.
#[inline]
pub fn update_mean(prior: &Vector4<f64>, gain: &Matrix4x2<f64>, z: &Vector2<f64>) -> Vector4<f64> {
    let innovation = z - prior.fixed_rows::<2>(0);
    prior + gain * innovation
}
