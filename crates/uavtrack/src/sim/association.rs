//! Global-nearest-neighbour association of an unlabelled scan (spec §10).
//!
//! Track `i` has the predicted measurement `G ξp_i` and the innovation
//! covariance `S_i = G Pp_i Gᵀ + R(G ξp_i, UAV)`. Measurement `z_k` falls
//! in its gate when `d²_ik = (z_k − G ξp_i)ᵀ S_i⁻¹ (z_k − G ξp_i) ≤ γ`,
//! `γ = χ²₂(P_G) = −2 ln(1 − P_G)` ([`gate`]). The assignment (each track
//! at most one measurement, each measurement at most one track, only gated
//! pairs) minimises
//!
//! ```text
//! Σ_assigned (d²_ik + ln det S_i) + Σ_unassigned tracks (γ + ln det S_i)
//! ```
//!
//! solved exactly ([`gnn`]) as a rectangular linear assignment with one
//! dummy column per track ([`super::metrics::assignment`]).

use super::metrics::assignment;
use crate::model::sensor::Sym2;
use nalgebra::Vector2;

/// The gate `γ = χ²₂(P_G) = −2 ln(1 − P_G)` of a gate probability
/// `P_G ∈ (0, 1)` (the chi-square quantile with two degrees of freedom).
pub fn gate(gate_probability: f64) -> f64 {
    -2.0 * (-gate_probability).ln_1p()
}

/// A track as the association sees it: its predicted measurement `G ξp`
/// and innovation covariance `S` (packed, positive definite).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackGate {
    /// Predicted position `G ξp` (m).
    pub position: Vector2<f64>,
    /// Innovation covariance `S = G Pp Gᵀ + R` (m², packed).
    pub s: Sym2,
}

impl TrackGate {
    /// `ln det S`.
    pub fn log_det(&self) -> f64 {
        let s = &self.s;
        (s[0] * s[2] - s[1] * s[1]).ln()
    }

    /// The squared Mahalanobis distance `d² = νᵀ S⁻¹ ν` of `z`
    /// (`ν = z − G ξp`).
    pub fn distance2(&self, z: Vector2<f64>) -> f64 {
        let s = &self.s;
        let nu = z - self.position;
        let det = s[0] * s[2] - s[1] * s[1];
        (s[2] * nu.x * nu.x - 2.0 * s[1] * nu.x * nu.y + s[0] * nu.y * nu.y) / det
    }
}

/// The cost of one track's choice: `d² + ln det S` for a gated measurement
/// (`None` outside the gate), `γ + ln det S` for none.
fn pair_cost(t: &TrackGate, z: Vector2<f64>, gamma: f64) -> Option<f64> {
    let d2 = t.distance2(z);
    (d2 <= gamma).then(|| d2 + t.log_det())
}

/// The cost of an association `a` (track `i` takes measurement `a[i]` or
/// none); `None` when `a` pairs a track with a measurement outside its gate
/// or uses a measurement twice.
pub fn association_cost(
    tracks: &[TrackGate],
    measurements: &[Vector2<f64>],
    gamma: f64,
    a: &[Option<usize>],
) -> Option<f64> {
    let mut used = vec![false; measurements.len()];
    let mut total = 0.0;
    for (t, &k) in tracks.iter().zip(a) {
        match k {
            Some(k) => {
                if std::mem::replace(used.get_mut(k)?, true) {
                    return None;
                }
                total += pair_cost(t, measurements[k], gamma)?;
            }
            None => total += gamma + t.log_det(),
        }
    }
    Some(total)
}

/// The optimal global-nearest-neighbour association of the scan
/// `measurements` with `tracks` under the gate `gamma` (see the module
/// documentation): the measurement of each track, or `None`. Ties are
/// broken by the assignment solver, deterministically.
pub fn gnn(tracks: &[TrackGate], measurements: &[Vector2<f64>], gamma: f64) -> Vec<Option<usize>> {
    let n = tracks.len();
    let mut out = vec![None; n];
    if n == 0 || measurements.is_empty() {
        return out;
    }
    // The gated costs; columns: the measurements some track gates.
    let gated: Vec<Vec<Option<f64>>> = tracks
        .iter()
        .map(|t| {
            measurements
                .iter()
                .map(|&z| pair_cost(t, z, gamma))
                .collect()
        })
        .collect();
    let cols: Vec<usize> = (0..measurements.len())
        .filter(|&k| gated.iter().any(|row| row[k].is_some()))
        .collect();
    if cols.is_empty() {
        return out;
    }
    let dummy: Vec<f64> = tracks.iter().map(|t| gamma + t.log_det()).collect();
    if !dummy.iter().all(|d| d.is_finite()) {
        return out;
    }
    // A forbidden pair costs more than any assignment of allowed pairs can
    // save against "no track takes a measurement" (every allowed cost of
    // row i lies within ± big_i, so an assignment with a forbidden pair
    // costs more than the all-dummy one).
    let big: f64 = (0..n)
        .map(|i| {
            gated[i]
                .iter()
                .flatten()
                .chain(std::iter::once(&dummy[i]))
                .fold(0.0f64, |m, c| m.max(c.abs()))
        })
        .sum::<f64>()
        * 2.0
        + 1.0;
    let m = cols.len();
    let width = m + n;
    let mut cost = vec![big; n * width];
    for i in 0..n {
        for (c, &k) in cols.iter().enumerate() {
            if let Some(v) = gated[i][k] {
                cost[i * width + c] = v;
            }
        }
        cost[i * width + m + i] = dummy[i];
    }
    let Some(a) = assignment(n, width, &cost) else {
        return out;
    };
    for (i, &c) in a.iter().enumerate() {
        if c < m && gated[i][cols[c]].is_some() {
            out[i] = Some(cols[c]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn gate_is_the_chi_square_quantile_of_two_degrees() {
        // χ²₂ quantiles (tables): 0.95 → 5.991465, 0.99 → 9.210340.
        assert!((gate(0.95) - 5.991_464_547_107_979).abs() < 1e-12);
        assert!((gate(0.99) - 9.210_340_371_976_182).abs() < 1e-12);
        // The CDF of χ²₂ is 1 − exp(−x/2).
        for p in [0.1, 0.5, 0.9, 0.999] {
            assert!((1.0 - (-gate(p) / 2.0).exp() - p).abs() < 1e-12);
        }
    }

    /// Every association: each track none or a distinct measurement.
    fn all_associations(n: usize, m: usize) -> Vec<Vec<Option<usize>>> {
        let mut out = vec![Vec::new()];
        for _ in 0..n {
            let mut next = Vec::new();
            for a in &out {
                let mut none = a.clone();
                none.push(None);
                next.push(none);
                for k in 0..m {
                    if !a.contains(&Some(k)) {
                        let mut b = a.clone();
                        b.push(Some(k));
                        next.push(b);
                    }
                }
            }
            out = next;
        }
        out
    }

    fn random_track(rng: &mut ChaCha8Rng) -> TrackGate {
        let (a, b) = (rng.random_range(1.0..30.0), rng.random_range(1.0..30.0));
        let rho = rng.random_range(-0.9..0.9);
        TrackGate {
            position: Vector2::new(rng.random_range(0.0..40.0), rng.random_range(0.0..40.0)),
            s: [a * a, rho * a * b, b * b],
        }
    }

    #[test]
    fn gnn_equals_brute_force_over_all_associations() {
        let mut rng = ChaCha8Rng::seed_from_u64(26);
        let mut assigned = 0;
        for case in 0..400 {
            let n = rng.random_range(1..=4);
            let m = rng.random_range(0..=5);
            let tracks: Vec<TrackGate> = (0..n).map(|_| random_track(&mut rng)).collect();
            let meas: Vec<Vector2<f64>> = (0..m)
                .map(|_| Vector2::new(rng.random_range(-10.0..50.0), rng.random_range(-10.0..50.0)))
                .collect();
            let gamma = gate(rng.random_range(0.5..0.999));
            let a = gnn(&tracks, &meas, gamma);
            let got = association_cost(&tracks, &meas, gamma, &a)
                .unwrap_or_else(|| panic!("case {case}: infeasible {a:?}"));
            let best = all_associations(n, m)
                .iter()
                .filter_map(|b| association_cost(&tracks, &meas, gamma, b))
                .fold(f64::INFINITY, f64::min);
            assert!(
                (got - best).abs() <= 1e-9 * best.abs().max(1.0),
                "case {case}: {got} vs {best}"
            );
            assigned += a.iter().flatten().count();
        }
        // The cases exercise assignments, not only empty ones.
        assert!(assigned > 200, "{assigned}");
    }

    #[test]
    fn gnn_beats_the_track_by_track_greedy_choice() {
        // Track 0 is nearest to z0 and would grab it greedily, leaving
        // track 1 without a gated measurement; the optimum gives z0 to
        // track 1 and z1 to track 0.
        let iso = |x: f64| TrackGate {
            position: Vector2::new(x, 0.0),
            s: [1.0, 0.0, 1.0],
        };
        let tracks = [iso(0.0), iso(2.0)];
        let meas = [Vector2::new(1.2, 0.0), Vector2::new(-1.5, 0.0)];
        let gamma = gate(0.99);
        assert_eq!(gnn(&tracks, &meas, gamma), vec![Some(1), Some(0)]);
        // Outside every gate: nothing assigned.
        let far = [Vector2::new(100.0, 0.0)];
        assert_eq!(gnn(&tracks, &far, gamma), vec![None, None]);
        // Just inside and just outside the gate of a lone track.
        let inside = [Vector2::new(gamma.sqrt() * (1.0 - 1e-9), 0.0)];
        let outside = [Vector2::new(gamma.sqrt() * (1.0 + 1e-9), 0.0)];
        assert_eq!(gnn(&tracks[..1], &inside, gamma), vec![Some(0)]);
        assert_eq!(gnn(&tracks[..1], &outside, gamma), vec![None]);
    }

    #[test]
    fn distance_and_log_det_match_dense_algebra() {
        let t = TrackGate {
            position: Vector2::new(1.0, 2.0),
            s: [4.0, 1.0, 3.0],
        };
        let s = nalgebra::Matrix2::new(4.0, 1.0, 1.0, 3.0);
        let z = Vector2::new(3.0, -1.0);
        let nu = z - t.position;
        let want = nu.dot(&(s.try_inverse().unwrap() * nu));
        assert!((t.distance2(z) - want).abs() < 1e-12);
        assert!((t.log_det() - s.determinant().ln()).abs() < 1e-12);
    }
}
