//! Range/bearing position sensor (spec §2).
//!
//! Each UAV measures every target's ground position `z = G χ + w`,
//! `w ~ N(0, R)`. With `d = p − (x, y)` the ground offset UAV → target and
//! `ρ² = |d|² + h²` the slant range squared,
//!
//! ```text
//! σ_a = floor + range_noise   · ρ      (along the line of sight)
//! σ_c = floor + bearing_noise · ρ      (across it)
//! R   = σ_c² I + (σ_a² − σ_c²) d dᵀ / ρ²
//! ```
//!
//! `R` is isotropic when the UAV is directly above the target; its smallest
//! eigenvalue is at least `min(σ_a, σ_c)²`.
//!
//! **Sensing limits (spec §10).** A sensor may have a [`Footprint`] (a
//! ground range and an angular sector around an axis fixed to the UAV's
//! heading) and a detection probability `Pd`: it *covers* a target inside
//! its footprint, and detects a covered target with probability `Pd`. The
//! planning model adds the expected information `Pd R⁻¹` of a covering
//! sensor and nothing of another; the closed loop draws the detections
//! and the false alarms (`clutter_rate` per scan in the footprint).

use nalgebra::{Matrix2, Vector2};
use std::f64::consts::{PI, TAU};

/// The ground footprint of a sensor (spec §10): the targets within ground
/// range `max_range` whose bearing, relative to the axis `heading +
/// fov_center`, lies within `± fov / 2`. The default covers everything.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    /// Largest ground range `|d|` (m; `+∞`: unlimited).
    pub max_range: f64,
    /// Full angular width (rad, in `(0, 2π]`; `2π`: every direction).
    pub fov: f64,
    /// Axis of the sector relative to the heading (rad, counter-clockwise;
    /// 0 looks ahead, `π/2` to the left).
    pub fov_center: f64,
}

impl Default for Footprint {
    /// Unlimited: every range, every direction.
    fn default() -> Self {
        Self {
            max_range: f64::INFINITY,
            fov: TAU,
            fov_center: 0.0,
        }
    }
}

impl Footprint {
    /// Whether the footprint covers every ground position (no range limit,
    /// a full circle).
    #[inline]
    pub fn is_unlimited(&self) -> bool {
        self.max_range == f64::INFINITY && !self.has_sector()
    }

    /// Whether the angular width is less than a full circle.
    #[inline]
    pub fn has_sector(&self) -> bool {
        self.fov < TAU
    }

    /// Bearing of the ground offset `d` (UAV → target) relative to the
    /// footprint's axis for a UAV of heading `heading` (rad, in `(−π, π]`):
    /// `atan2` of `d` in the frame of the axis. A target directly below
    /// (`d = 0`) is at bearing 0.
    #[inline]
    pub fn relative_bearing(&self, d: Vector2<f64>, heading: f64) -> f64 {
        let (sn, cs) = (heading + self.fov_center).sin_cos();
        let along = cs * d.x + sn * d.y;
        let across = cs * d.y - sn * d.x;
        let b = across.atan2(along);
        // atan2 returns −π for (−0, negative x); the spec's wrap is (−π, π].
        if b == -PI { PI } else { b }
    }

    /// Whether a UAV of heading `heading` (rad) covers a target at ground
    /// offset `d` (UAV → target, m): `|d| ≤ max_range` and the relative
    /// bearing within `± fov / 2` (spec §10; the edges are inside). The
    /// line of sight (spec §9) is the physics' test, not this one.
    #[inline]
    pub fn covers(&self, d: Vector2<f64>, heading: f64) -> bool {
        if self.max_range < f64::INFINITY && d.norm() > self.max_range {
            return false;
        }
        !self.has_sector() || self.relative_bearing(d, heading).abs() <= 0.5 * self.fov
    }
}

/// Parameters of one sensor: its noise (spec §2), footprint and detection
/// (spec §10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorParams {
    /// Along-line-of-sight standard deviation per metre of slant range.
    pub range_noise: f64,
    /// Across-line-of-sight standard deviation per metre of slant range (≈ rad).
    pub bearing_noise: f64,
    /// Standard deviation floor (m).
    pub floor: f64,
    /// The ground footprint (default: unlimited).
    pub footprint: Footprint,
    /// Probability `Pd` of detecting a covered target at a scan, in `(0, 1]`
    /// (default 1).
    pub detection_probability: f64,
    /// Mean number of false alarms per scan, uniform over the footprint
    /// (closed loop only; default 0).
    pub clutter_rate: f64,
}

impl Default for SensorParams {
    /// The spec's defaults: 0.1, 0.0314, 1.0 m; no sensing limit.
    fn default() -> Self {
        Self {
            range_noise: 0.1,
            bearing_noise: 0.0314,
            floor: 1.0,
            footprint: Footprint::default(),
            detection_probability: 1.0,
            clutter_rate: 0.0,
        }
    }
}

/// A symmetric 2×2 matrix packed as `(m₀₀, m₀₁, m₁₁)` (the sensor's `R`
/// and `R⁻¹`, the fused `R_eff`).
pub type Sym2 = [f64; 3];

impl SensorParams {
    /// Whether the sensor may miss a target it would see: a footprint or
    /// `Pd < 1` (spec §10).
    #[inline]
    pub fn is_limited(&self) -> bool {
        !self.footprint.is_unlimited() || self.detection_probability < 1.0
    }

    /// Standard deviations `(σ_a, σ_c)` at slant range `rho`.
    #[inline]
    pub fn sigmas(&self, rho: f64) -> (f64, f64) {
        (
            self.floor + self.range_noise * rho,
            self.floor + self.bearing_noise * rho,
        )
    }

    /// The measurement covariance `R` (m², packed) for ground offset `d`
    /// (UAV → target, m) at altitude `h` (m): the one computation of `R`.
    #[inline]
    pub fn noise(&self, d: Vector2<f64>, h: f64) -> Sym2 {
        let rho2 = d.norm_squared() + h * h;
        let (sa, sc) = self.sigmas(rho2.sqrt());
        let a = sc * sc;
        let m = (sa * sa - a) / rho2;
        [a + m * d.x * d.x, m * d.x * d.y, a + m * d.y * d.y]
    }

    /// The information `R⁻¹` (1/m², packed) for ground offset `d` at
    /// altitude `h`.
    #[inline]
    pub fn information(&self, d: Vector2<f64>, h: f64) -> Sym2 {
        inverse_sym2(self.noise(d, h))
    }

    /// [`Self::noise`] as a full matrix.
    #[inline]
    pub fn covariance(&self, d: Vector2<f64>, h: f64) -> Matrix2<f64> {
        unpack2(self.noise(d, h))
    }

    /// Gradient of a scalar `J` with respect to the offset `d`, given
    /// `R̄ = ∂J/∂R` (symmetric).
    ///
    /// With `R = a(ρ) I + m(ρ) d dᵀ`, `a = σ_c²`, `m = (σ_a² − σ_c²)/ρ²`:
    /// `∂J/∂d = (tr(R̄) a′ + dᵀR̄d m′) d/ρ + 2 m R̄ d`.
    #[inline]
    pub fn covariance_adjoint(&self, d: Vector2<f64>, h: f64, rbar: &Matrix2<f64>) -> Vector2<f64> {
        let rho2 = d.norm_squared() + h * h;
        let rho = rho2.sqrt();
        let (sa, sc) = self.sigmas(rho);
        let m = (sa * sa - sc * sc) / rho2;
        let da = 2.0 * sc * self.bearing_noise;
        let dm = (2.0 * sa * self.range_noise - 2.0 * sc * self.bearing_noise) / rho2
            - 2.0 * (sa * sa - sc * sc) / (rho2 * rho);
        let rd = rbar * d;
        let s = (rbar.trace() * da + d.dot(&rd) * dm) / rho;
        d * s + rd * (2.0 * m)
    }

    /// Upper bounds `(a⁺, b⁺)` of the eigenvalues of `R⁻¹` across and
    /// along the line of sight over every ground distance `|d| ≥ dmin`, at
    /// altitude² `h2`: `a⁺ = 1 / σ_c²` and `b⁺ = ρ² / (σ_c² h² + σ_a² d²)`
    /// when `range_noise ≥ bearing_noise` (else `1 / σ_a²`), at
    /// `ρ² = dmin² + h²` (both decrease with the distance). The bounds of
    /// the tree search and of the global solver are built on them.
    #[inline]
    pub fn information_eigen_bounds(&self, h2: f64, dmin: f64) -> (f64, f64) {
        self.information_eigen_at(h2, dmin, true)
    }

    /// Lower bounds `(a⁻, b⁻)` of the same eigenvalues over every ground
    /// distance `|d| ≤ dmax`: the expressions of
    /// [`Self::information_eigen_bounds`] at `dmax`, except that for
    /// `range_noise < bearing_noise` the along-sight one is `1 / σ_c²`
    /// (`λ_∥` is a weighted mean of `σ_c²` and `σ_a²`, so at most `σ_c²`).
    #[inline]
    pub fn information_eigen_lower_bounds(&self, h2: f64, dmax: f64) -> (f64, f64) {
        self.information_eigen_at(h2, dmax, false)
    }

    /// `(1/σ_c², 1/λ_∥)` at ground distance `d`, or, where
    /// `range_noise < bearing_noise`, `1/σ_a²` (`upper`) or `1/σ_c²` in place
    /// of the second.
    #[inline]
    fn information_eigen_at(&self, h2: f64, d: f64, upper: bool) -> (f64, f64) {
        let rho2 = d * d + h2;
        let rho = rho2.sqrt();
        let (sa, sc) = self.sigmas(rho);
        let a = 1.0 / (sc * sc);
        let b = if self.range_noise >= self.bearing_noise {
            rho2 / (sc * sc * h2 + sa * sa * d * d)
        } else if upper {
            1.0 / (sa * sa)
        } else {
            a
        };
        (a, b)
    }
}

/// Inverse of a packed symmetric positive definite 2×2 matrix by the
/// adjugate (no pivoting needed for the SPD matrices this crate inverts).
#[inline]
pub(crate) fn inverse_sym2(w: Sym2) -> Sym2 {
    let inv = 1.0 / (w[0] * w[2] - w[1] * w[1]);
    [w[2] * inv, -w[1] * inv, w[0] * inv]
}

/// The full matrix of a packed symmetric 2×2.
#[inline]
pub fn unpack2(w: Sym2) -> Matrix2<f64> {
    Matrix2::new(w[0], w[1], w[1], w[2])
}

/// Packs a symmetric 2×2 matrix as `(m₀₀, m₀₁, m₁₁)`.
#[inline]
pub fn pack2(m: &Matrix2<f64>) -> Sym2 {
    [m[(0, 0)], m[(0, 1)], m[(1, 1)]]
}
