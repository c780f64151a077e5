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

    /// The term of a UAV whose measurement covariance is `r` and whose
    /// information is weighted by `weight > 0` (the smoothed visibility of
    /// [`crate::model::Physics::observe_smoothed`]): `R / weight` with one
    /// UAV, `weight R⁻¹` with several.
    #[inline]
    pub fn weighted_term(self, r: Sym2, weight: f64) -> Sym2 {
        if self.single {
            r.map(|e| e / weight)
        } else {
            inverse_sym2(r).map(|e| e * weight)
        }
    }

    /// The one fusion of the planning model: `R_eff` of the terms (from
    /// [`Self::term`]) of the UAVs; `None` when no UAV sees the target.
    #[inline]
    pub fn r_eff(self, terms: impl IntoIterator<Item = Option<Sym2>>) -> Option<Sym2> {
        let mut it = terms.into_iter();
        if self.single {
            // One UAV: its term is `R` itself.
            return it.next()?;
        }
        let mut w = [0.0; 3];
        let mut seen = false;
        // A plain loop: `Iterator::flatten` costs measurably more here.
        #[allow(clippy::manual_flatten)]
        for t in it {
            if let Some(t) = t {
                w[0] += t[0];
                w[1] += t[1];
                w[2] += t[2];
                seen = true;
            }
        }
        seen.then(|| inverse_sym2(w))
    }

    /// The fusion of the tracker: `R_eff` ([`Self::r_eff`] of the same
    /// terms) and `z_eff = R_eff Σ_j R_j⁻¹ z_j` of the terms and
    /// measurements `z_j` of the UAVs; `None` when no UAV sees the target.
    pub fn fuse_measurements(
        self,
        terms: &[(Option<Sym2>, Vector2<f64>)],
    ) -> Option<(Sym2, Vector2<f64>)> {
        let r = self.r_eff(terms.iter().map(|(t, _)| *t))?;
        if self.single {
            return terms.first().map(|&(_, z)| (r, z));
        }
        let mut wz = Vector2::zeros();
        for (t, z) in terms {
            if let Some(t) = t {
                wz += Vector2::new(t[0] * z.x + t[1] * z.y, t[1] * z.x + t[2] * z.y);
            }
        }
        Some((
            r,
            Vector2::new(r[0] * wz.x + r[1] * wz.y, r[1] * wz.x + r[2] * wz.y),
        ))
    }
}

/// Mean update `ξ = ξp + K (z − G ξp)` with the gain of
/// [`Sym4::update_with_gain`].
#[inline]
pub fn update_mean(prior: &Vector4<f64>, gain: &Gain, z: &Vector2<f64>) -> Vector4<f64> {
    let innovation = z - prior.fixed_rows::<2>(0);
    prior + gain * innovation
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::TargetModel;
    use nalgebra::{Matrix2, Matrix4};

    fn prior() -> Matrix4<f64> {
        #[rustfmt::skip]
        let m = Matrix4::new(
            25.0, 3.0, 2.0, -1.5,
            3.0, 16.0, 0.5, 1.0,
            2.0, 0.5, 4.0, 0.3,
            -1.5, 1.0, 0.3, 2.0,
        );
        m
    }

    /// Reference: the information form `(Pp⁻¹ + Gᵀ W G)⁻¹` of spec §3 with
    /// dense nalgebra inverses.
    fn information_form(pp: &Matrix4<f64>, w: &Matrix2<f64>) -> Matrix4<f64> {
        let mut a = pp.try_inverse().unwrap();
        for r in 0..2 {
            for c in 0..2 {
                a[(r, c)] += w[(r, c)];
            }
        }
        a.try_inverse().unwrap()
    }

    #[test]
    fn packed_prediction_and_update_match_the_dense_formulas() {
        let model = TargetModel::new(0.7, 0.3);
        let p = prior();
        let f = model.f();
        let pp_dense = f * p * f.transpose() + model.q().to_matrix();
        let pp = model.predict(&Sym4::from_matrix(&p));
        assert!((pp.to_matrix() - pp_dense).abs().max() <= 1e-13 * pp_dense.abs().max());
        let r = Matrix2::new(4.0, 0.7, 0.7, 2.5);
        let expected = information_form(&pp_dense, &r.try_inverse().unwrap());
        let (post, gain) = pp.update_with_gain(Some([4.0, 0.7, 2.5]));
        assert!((post.to_matrix() - expected).abs().max() <= 1e-12 * expected.abs().max());
        // K = P Gᵀ R⁻¹ (posterior form of the gain).
        let k_ref = expected.fixed_columns::<2>(0) * r.try_inverse().unwrap();
        assert!((gain - k_ref).abs().max() <= 1e-12 * k_ref.abs().max());
        // No sensor sees the target: no update.
        let (same, zero) = pp.update_with_gain(None);
        assert_eq!(same, pp);
        assert_eq!(zero, Gain::zeros());
    }

    #[test]
    fn fusion_equals_sequential_updates() {
        let pp = Sym4::from_matrix(&prior());
        let rs = [[4.0, 0.7, 2.5], [9.0, -1.2, 3.0], [2.0, 0.1, 6.0]];
        let zs = [
            Vector2::new(1.0, -2.0),
            Vector2::new(0.5, 0.3),
            Vector2::new(-1.0, 1.5),
        ];
        let fusion = Fusion::new(rs.len());
        let (r_eff, z_eff) = fusion
            .fuse_measurements(
                &rs.iter()
                    .zip(&zs)
                    .map(|(r, z)| (fusion.term(Some(*r)), *z))
                    .collect::<Vec<_>>(),
            )
            .unwrap();
        let mean = Vector4::new(0.2, -0.1, 1.0, 0.5);
        let (post, gain) = pp.update_with_gain(Some(r_eff));
        let fused_mean = update_mean(&mean, &gain, &z_eff);
        // One UAV after the other.
        let (mut p, mut m) = (pp, mean);
        for (r, z) in rs.iter().zip(&zs) {
            let (q, k) = p.update_with_gain(Some(*r));
            m = update_mean(&m, &k, z);
            p = q;
        }
        assert!(
            (post.to_matrix() - p.to_matrix()).abs().max() <= 1e-12 * p.to_matrix().abs().max()
        );
        assert!((fused_mean - m).abs().max() <= 1e-12 * m.abs().max());
        assert_eq!(
            fusion.r_eff(rs.iter().map(|r| fusion.term(Some(*r)))),
            Some(r_eff)
        );
        // Invisible UAVs add nothing; none visible: no update.
        let partial = fusion.r_eff([None, fusion.term(Some(rs[0])), None]);
        let single = Fusion::SINGLE.r_eff([Some(rs[0])]).unwrap();
        let a = partial.unwrap();
        assert!((0..3).all(|e| (a[e] - single[e]).abs() <= 1e-12 * single[0]));
        assert_eq!(fusion.r_eff([None, None, None]), None);
    }
}
