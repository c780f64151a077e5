//! Packed symmetric 4×4 covariance and the Kalman steps on it.
//!
//! Every Kalman step of the program (objective, tree, bound, export, closed
//! loop) runs the prediction and the update on the 10 distinct entries of
//! the covariance: written out this way they take about half the
//! instructions of the same steps on dense `Matrix4` storage, and the
//! results are exactly symmetric.

use crate::filter::ObjectiveKind;
use crate::model::Sym2;
use nalgebra::{Matrix4, Matrix4x2};

/// Kalman gain `K` (4×2).
pub type Gain = Matrix4x2<f64>;

/// Packed symmetric 4×4 matrix: the upper triangle row by row,
/// `(00, 01, 02, 03, 11, 12, 13, 22, 23, 33)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sym4(pub [f64; 10]);

/// Index of entry `(r, c)` of a [`Sym4`].
#[inline]
pub(crate) const fn sym_index(r: usize, c: usize) -> usize {
    let (r, c) = if r <= c { (r, c) } else { (c, r) };
    // Row offsets of the packed upper triangle: 0, 4, 7, 9.
    const OFF: [usize; 4] = [0, 4, 7, 9];
    OFF[r] + (c - r)
}

impl Sym4 {
    /// Packs the upper triangle of `m`.
    pub fn from_matrix(m: &Matrix4<f64>) -> Self {
        let mut s = [0.0; 10];
        for r in 0..4 {
            for c in r..4 {
                s[sym_index(r, c)] = m[(r, c)];
            }
        }
        Sym4(s)
    }

    /// The full matrix.
    pub fn to_matrix(&self) -> Matrix4<f64> {
        Matrix4::from_fn(|r, c| self.0[sym_index(r, c)])
    }

    /// Entry `(r, c)`.
    #[inline]
    pub fn get(&self, r: usize, c: usize) -> f64 {
        self.0[sym_index(r, c)]
    }

    /// Prediction `F P Fᵀ + Q` for `F = [[I, T I], [0, I]]`.
    #[inline]
    pub fn predict(&self, dt: f64, q: &Sym4) -> Sym4 {
        let p = &self.0;
        let q = &q.0;
        let t2 = dt * dt;
        Sym4([
            p[0] + 2.0 * dt * p[2] + t2 * p[7] + q[0],
            p[1] + dt * (p[3] + p[5]) + t2 * p[8] + q[1],
            p[2] + dt * p[7] + q[2],
            p[3] + dt * p[8] + q[3],
            p[4] + 2.0 * dt * p[6] + t2 * p[9] + q[4],
            p[5] + dt * p[8] + q[5],
            p[6] + dt * p[9] + q[6],
            p[7] + q[7],
            p[8] + q[8],
            p[9] + q[9],
        ])
    }

    /// Measurement update of the prior `self` with the effective measurement
    /// covariance `r_eff` of the position ([`crate::filter::Fusion`]):
    /// `P = Pp − K G Pp`, `K = Pp Gᵀ (G Pp Gᵀ + R_eff)⁻¹`; `None` (no UAV
    /// sees the target) leaves the prior unchanged.
    #[inline]
    pub fn update(&self, r_eff: Option<Sym2>) -> Sym4 {
        match r_eff {
            Some(r) => self.update_with_gain_of(r).0,
            None => *self,
        }
    }

    /// [`Sym4::update`], also returning the gain `K` (zero without update).
    #[inline]
    pub fn update_with_gain(&self, r_eff: Option<Sym2>) -> (Sym4, Gain) {
        match r_eff {
            Some(r) => self.update_with_gain_of(r),
            None => (*self, Gain::zeros()),
        }
    }

    #[inline]
    fn update_with_gain_of(&self, r: Sym2) -> (Sym4, Gain) {
        let p = &self.0;
        let s00 = p[0] + r[0];
        let s01 = p[1] + r[1];
        let s11 = p[4] + r[2];
        let inv = 1.0 / (s00 * s11 - s01 * s01);
        let (i00, i01, i11) = (s11 * inv, -s01 * inv, s00 * inv);
        // Column 0 and 1 of Pp (rows 0..4).
        let c0 = [p[0], p[1], p[2], p[3]];
        let c1 = [p[1], p[4], p[5], p[6]];
        // Gain rows K_r = (c0_r, c1_r) · S⁻¹.
        let mut k0 = [0.0; 4];
        let mut k1 = [0.0; 4];
        for r in 0..4 {
            k0[r] = c0[r] * i00 + c1[r] * i01;
            k1[r] = c0[r] * i01 + c1[r] * i11;
        }
        let e = |r: usize, c: usize, v: f64| v - (k0[r] * c0[c] + k1[r] * c1[c]);
        let post = Sym4([
            e(0, 0, p[0]),
            e(0, 1, p[1]),
            e(0, 2, p[2]),
            e(0, 3, p[3]),
            e(1, 1, p[4]),
            e(1, 2, p[5]),
            e(1, 3, p[6]),
            e(2, 2, p[7]),
            e(2, 3, p[8]),
            e(3, 3, p[9]),
        ]);
        let gain = Gain::new(k0[0], k1[0], k0[1], k1[1], k0[2], k1[2], k0[3], k1[3]);
        (post, gain)
    }

    /// Cost `c(P)` of the objective kind: `tr(P)` or `tr(G P Gᵀ)` (the one
    /// evaluation of the objective's cost).
    #[inline]
    pub fn cost(&self, kind: ObjectiveKind) -> f64 {
        let p = &self.0;
        match kind {
            ObjectiveKind::Trace => p[0] + p[4] + p[7] + p[9],
            ObjectiveKind::Position => p[0] + p[4],
        }
    }
}
