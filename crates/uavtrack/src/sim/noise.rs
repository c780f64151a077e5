//! Seeds and Gaussian draws of the closed loop.
//!
//! Every random number of a simulated run comes from one
//! [`rand_chacha::ChaCha8Rng`] seeded by [`run_seed`]`(master, run)`, so run
//! `r` of a Monte Carlo study gives the same numbers whatever the number of
//! threads or the order in which runs are scheduled.
//!
//! The draws of one step are *standard* normals in a fixed order and count
//! ([`StepNoise`]); they are scaled by the lower Cholesky factor of the
//! relevant covariance only when used. Two planners simulated with the same
//! seed therefore see the same initial truth, the same process noise and the
//! same standardised measurement noise (common random numbers), which makes
//! their comparison sharper.

use crate::model::SensorParams;
use nalgebra::{Matrix2, Matrix4, Vector2, Vector4};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Poisson, StandardNormal};

/// The SplitMix64 finaliser: a bijective 64-bit mixing function.
#[inline]
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Seed of run `run` of a study with master seed `master`:
/// `master XOR splitmix64(run)`. Distinct runs get distinct seeds for any
/// master seed (splitmix64 is a bijection).
#[inline]
pub fn run_seed(master: u64, run: usize) -> u64 {
    master ^ splitmix64(run as u64)
}

/// The random draws of one closed-loop step: standard normals for the
/// process and measurement noise and, only for sensors with sensing limits
/// (spec §10), the uniforms of the detections and the false alarms.
#[derive(Debug, Clone, PartialEq)]
pub struct StepNoise {
    /// Process noise, one standard-normal 4-vector per target
    /// (scaled by the Cholesky factor of `Q`).
    pub process: Vec<Vector4<f64>>,
    /// Measurement noise, one standard-normal 2-vector per (target `i`,
    /// UAV `j`) at index `i n_uav + j` (scaled by the Cholesky factor of `R`
    /// at the true target position).
    pub measurement: Vec<Vector2<f64>>,
    /// Detection draws, uniform in `[0, 1)`, one per (target `i`, UAV `j`)
    /// at index `i n_uav + j`: a covering UAV detects the target when its
    /// draw is below `Pd`. Drawn only for UAVs with `Pd < 1`; the others'
    /// stay 0 (always detected).
    pub detection: Vec<f64>,
    /// The false alarms of each UAV's scan, each as two uniforms `(u, v)`
    /// in `[0, 1)` that the loop places in the footprint (ground range
    /// `max_range √u`, bearing `fov (v − ½)` about the footprint's axis:
    /// area-uniform over the sector). Drawn only for UAVs with
    /// `clutter_rate > 0` (a `Poisson(clutter_rate)` count, then the
    /// pairs); empty for the others.
    pub clutter: Vec<Vec<Vector2<f64>>>,
    /// The UAVs whose detections are drawn (`Pd < 1`).
    detecting: Vec<usize>,
    /// The clutter rate of each UAV (0: no false alarm drawn).
    clutter_rates: Vec<f64>,
}

impl StepNoise {
    /// All-zero draws (noise-free truth and measurements, every covered
    /// target detected, no false alarm); [`Self::fill`] then draws the
    /// normals only, as for sensors without sensing limits.
    pub fn zeros(n_targets: usize, n_uavs: usize) -> Self {
        Self {
            process: vec![Vector4::zeros(); n_targets],
            measurement: vec![Vector2::zeros(); n_targets * n_uavs],
            detection: vec![0.0; n_targets * n_uavs],
            clutter: vec![Vec::new(); n_uavs],
            detecting: Vec::new(),
            clutter_rates: vec![0.0; n_uavs],
        }
    }

    /// All-zero draws for `n_targets` targets and the UAVs of sensors
    /// `sensors`: [`Self::fill`] also draws the detections of the sensors
    /// with `Pd < 1` and the false alarms of those with `clutter_rate > 0`
    /// (spec §10). With no sensing limit this is [`Self::zeros`]: the same
    /// draws, in the same order.
    pub fn for_sensors(n_targets: usize, sensors: &[SensorParams]) -> Self {
        let mut n = Self::zeros(n_targets, sensors.len());
        n.detecting = (0..sensors.len())
            .filter(|&j| sensors[j].detection_probability < 1.0)
            .collect();
        n.clutter_rates = sensors.iter().map(|s| s.clutter_rate).collect();
        n
    }

    /// Overwrites every draw with fresh ones from `rng`: the process noise
    /// of all targets, then the measurements in index order (standard
    /// normals), then per UAV in order: its detections (one uniform per
    /// target, only with `Pd < 1`) and its false alarms (a Poisson count
    /// and two uniforms each, only with `clutter_rate > 0`).
    pub fn fill(&mut self, rng: &mut ChaCha8Rng) {
        for v in &mut self.process {
            *v = standard_normal4(rng);
        }
        for v in &mut self.measurement {
            *v = Vector2::new(rng.sample(StandardNormal), rng.sample(StandardNormal));
        }
        let nu = self.clutter.len();
        let nt = self.process.len();
        for j in 0..nu {
            if self.detecting.contains(&j) {
                for i in 0..nt {
                    self.detection[i * nu + j] = rng.random::<f64>();
                }
            }
            let rate = self.clutter_rates.get(j).copied().unwrap_or(0.0);
            let scan = &mut self.clutter[j];
            scan.clear();
            if rate > 0.0 {
                // `rate` is finite and at most MAX_CLUTTER_RATE (validated).
                let count = Poisson::new(rate).map_or(0.0, |p| rng.sample(p)) as usize;
                for _ in 0..count {
                    scan.push(Vector2::new(rng.random::<f64>(), rng.random::<f64>()));
                }
            }
        }
    }
}

/// A standard-normal 4-vector.
pub fn standard_normal4(rng: &mut ChaCha8Rng) -> Vector4<f64> {
    Vector4::new(
        rng.sample(StandardNormal),
        rng.sample(StandardNormal),
        rng.sample(StandardNormal),
        rng.sample(StandardNormal),
    )
}

/// A square root `L` of a symmetric positive semi-definite 4×4 matrix
/// (`L Lᵀ = M`): the lower Cholesky factor when `M` is positive definite,
/// otherwise `V Λ^{1/2}` from its eigen-decomposition with negative
/// eigenvalues (rounding) set to zero.
pub fn sqrt_psd4(m: &Matrix4<f64>) -> Matrix4<f64> {
    if let Some(c) = m.cholesky() {
        return c.l();
    }
    let e = m.symmetric_eigen();
    let mut l = e.eigenvectors;
    for c in 0..4 {
        let s = e.eigenvalues[c].max(0.0).sqrt();
        l.column_mut(c).scale_mut(s);
    }
    l
}

/// Lower Cholesky factor of a symmetric positive-definite 2×2 matrix
/// (the sensor covariances, whose smallest eigenvalue is at least
/// `floor²`); a non-positive pivot (impossible for a valid sensor) gives
/// zeros in its column.
#[inline]
pub fn cholesky2(m: &Matrix2<f64>) -> Matrix2<f64> {
    let l11 = m[(0, 0)].max(0.0).sqrt();
    let l21 = if l11 > 0.0 { m[(1, 0)] / l11 } else { 0.0 };
    let l22 = (m[(1, 1)] - l21 * l21).max(0.0).sqrt();
    Matrix2::new(l11, 0.0, l21, l22)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn run_seeds_are_distinct_and_stable() {
        let seeds: Vec<u64> = (0..1000).map(|r| run_seed(7, r)).collect();
        let mut sorted = seeds.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), seeds.len());
        // Reference value of SplitMix64 at 0 (first output of the generator
        // seeded with 0, as published with the algorithm).
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn square_roots_reproduce_the_matrix() {
        let a = Matrix4::new(
            4.0, 1.0, 0.5, 0.0, 1.0, 3.0, 0.0, 0.2, 0.5, 0.0, 2.0, 0.1, 0.0, 0.2, 0.1, 1.0,
        );
        let l = sqrt_psd4(&a);
        assert!((l * l.transpose() - a).norm() < 1e-12);
        // Singular PSD matrix: rank one.
        let v = Vector4::new(1.0, 2.0, -1.0, 0.5);
        let s = v * v.transpose();
        let l = sqrt_psd4(&s);
        assert!((l * l.transpose() - s).norm() < 1e-9);
        let r = Matrix2::new(5.0, 1.5, 1.5, 2.0);
        let l = cholesky2(&r);
        assert!((l * l.transpose() - r).norm() < 1e-12);
        assert_eq!(l[(0, 1)], 0.0);
    }

    #[test]
    fn draws_have_unit_variance() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut noise = StepNoise::zeros(2, 3);
        let (mut s, mut s2, mut n) = (0.0, 0.0, 0.0);
        for _ in 0..5000 {
            noise.fill(&mut rng);
            for v in noise.process.iter().flat_map(|v| v.iter()) {
                s += v;
                s2 += v * v;
                n += 1.0;
            }
            for v in noise.measurement.iter().flat_map(|v| v.iter()) {
                s += v;
                s2 += v * v;
                n += 1.0;
            }
        }
        let mean = s / n;
        let var = s2 / n - mean * mean;
        // n = 70 000 draws: standard error of the mean 0.004, of the variance 0.005.
        assert!(mean.abs() < 0.02, "mean {mean}");
        assert!((var - 1.0).abs() < 0.03, "variance {var}");
    }
}
