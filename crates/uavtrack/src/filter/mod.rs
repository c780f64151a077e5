//! Kalman filter for the targets (spec §3): the one prediction and the one
//! measurement update, on packed covariances ([`Sym4`]).
//!
//! Measurement matrix `G = [I 0]` (the sensor sees ground position). With
//! the measurements of every UAV that sees a target fused (noises
//! independent across UAVs) the posterior is
//!
//! ```text
//! P = (Pp⁻¹ + Σ_j Gᵀ R_j⁻¹ G)⁻¹ = Pp − K G Pp,   K = Pp Gᵀ (G Pp Gᵀ + R_eff)⁻¹
//! ξ = ξp + K (z_eff − G ξp)
//! ```
//!
//! with `R_eff = (Σ_j R_j⁻¹)⁻¹` and `z_eff = R_eff Σ_j R_j⁻¹ z_j`
//! ([`Fusion`]); the second, algebraically equivalent form inverts only 2×2
//! matrices. When no UAV sees the target there is no update: `P = Pp`,
//! `K = 0`.
//!
//! Every part of the program runs these steps: the objective's forward pass
//! and its adjoint, the tree search and its bound, the MINLP export's
//! bounds and the closed loop's tracker.

pub mod sym4;

pub use sym4::{Gain, Sym4};

use crate::model::Sym2;
use crate::model::sensor::inverse_sym2;
use nalgebra::{Vector2, Vector4};

/// Scalar cost `c(P)` summed by the objective (spec §3); evaluated by
/// [`Sym4::cost`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ObjectiveKind {
    /// `c(P) = tr(P)` (the default).
    #[default]
    Trace,
    /// `c(P) = tr(G P Gᵀ)`: position variance only.
    Position,
}

impl ObjectiveKind {
    /// `∂c/∂P`: the diagonal of the constant weight matrix.
    #[inline]
    pub fn weight(self) -> [f64; 4] {
        match self {
            ObjectiveKind::Trace => [1.0; 4],
            ObjectiveKind::Position => [1.0, 1.0, 0.0, 0.0],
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

/// How the measurements of several UAVs of one target are fused into the
/// effective covariance `R_eff = (Σ_j R_j⁻¹)⁻¹` of the update.
///
/// Each UAV contributes a *term* ([`Fusion::term`]): with one UAV in the
/// problem the term is `R` itself and `R_eff = R` (no inversion at all);
/// with several it is `R_j⁻¹` and the terms are summed and inverted once.
/// A UAV that does not see the target contributes no term (`None`); with no
/// term at all there is no update.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fusion {
    single: bool,
}

impl Fusion {
    /// The fusion of a problem with one UAV.
    pub const SINGLE: Fusion = Fusion { single: true };

    /// The fusion of a problem with `n_sensors` UAVs.
    pub fn new(n_sensors: usize) -> Self {
        Self {
            single: n_sensors == 1,
        }
    }

    /// Whether the terms are covariances (one UAV) rather than informations.
    #[inline]
    pub fn is_single(self) -> bool {
        self.single
    }

    /// The term of a UAV whose measurement covariance is `r` (`None`: it
    /// does not see the target).
    #[inline]
    pub fn term(self, r: Option<Sym2>) -> Option<Sym2> {
        if self.single { r } else { r.map(inverse_sym2) }
    }

    /// The one fusion: `R_eff` and `z_eff = R_eff Σ_j R_j⁻¹ z_j` of the terms
    /// (from [`Self::term`]) and measurements `z_j` of the UAVs; `None` when
    /// no UAV sees the target.
    #[inline]
    pub fn fuse_measurements(
        self,
        terms: impl IntoIterator<Item = (Option<Sym2>, Vector2<f64>)>,
    ) -> Option<(Sym2, Vector2<f64>)> {
        let mut it = terms.into_iter();
        if self.single {
            // One UAV: its term is `R` itself.
            let (t, z) = it.next()?;
            return t.map(|t| (t, z));
        }
        let mut w = [0.0; 3];
        let mut wz = Vector2::zeros();
        let mut any = false;
        for (t, z) in it {
            if let Some(t) = t {
                w[0] += t[0];
                w[1] += t[1];
                w[2] += t[2];
                wz += Vector2::new(t[0] * z.x + t[1] * z.y, t[1] * z.x + t[2] * z.y);
                any = true;
            }
        }
        if !any {
            return None;
        }
        let r = inverse_sym2(w);
        Some((
            r,
            Vector2::new(r[0] * wz.x + r[1] * wz.y, r[1] * wz.x + r[2] * wz.y),
        ))
    }

    /// `R_eff` of the terms alone (the planning model, which has no
    /// measurements): [`Self::fuse_measurements`] without the `z`.
    #[inline]
    pub fn r_eff(self, terms: impl IntoIterator<Item = Option<Sym2>>) -> Option<Sym2> {
        self.fuse_measurements(terms.into_iter().map(|t| (t, Vector2::zeros())))
            .map(|(r, _)| r)
    }
}

/// Mean update `ξ = ξp + K (z − G ξp)` with the gain of
/// [`Sym4::update_with_gain`].
#[inline]
pub fn update_mean(prior: &Vector4<f64>, gain: &Gain, z: &Vector2<f64>) -> Vector4<f64> {
    let innovation = z - prior.fixed_rows::<2>(0);
    prior + gain * innovation
}
