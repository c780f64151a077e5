//! Assignment and the multi-target metrics of the closed loop (spec §10).
//!
//! * [`assignment`] — the optimal linear assignment of a rectangular cost
//!   matrix (the Jonker–Volgenant shortest augmenting path of SciPy's
//!   `linear_sum_assignment`, from the `lsap` crate): the one solver of the
//!   tracker's global-nearest-neighbour association
//!   ([`super::association`]) and of the OSPA distance;
//! * [`ospa`] — the OSPA distance of order `p = 2` with cut-off `c` between
//!   two sets of positions of equal size;
//! * [`has_swap`] — whether some track is closer to another target than to
//!   its own.

use nalgebra::Vector2;

/// Cut-off `c` of the OSPA distance the closed loop records (m; spec §10).
pub const OSPA_CUTOFF: f64 = 100.0;

/// The optimal assignment of the `rows × cols` cost matrix `cost`
/// (row-major, `rows ≤ cols`, every entry finite): the column of each row,
/// distinct columns, minimising the sum of the assigned costs. `None` when
/// `rows > cols` or an entry is not finite.
pub fn assignment(rows: usize, cols: usize, cost: &[f64]) -> Option<Vec<usize>> {
    if rows > cols || cost.len() != rows * cols || !cost.iter().all(|c| c.is_finite()) {
        return None;
    }
    if rows == 0 {
        return Some(Vec::new());
    }
    let cost = cost.to_vec();
    let (r, c) = lsap::solve(rows, cols, &cost, false).ok()?;
    // `lsap` returns the rows in increasing order, each row once.
    if r.len() != rows || r.iter().enumerate().any(|(i, &ri)| ri != i) {
        return None;
    }
    Some(c)
}

/// OSPA distance of order 2 with cut-off `c` between the track positions
/// `tracks` and the true positions `truths` (equal numbers `n ≥ 1`):
/// `sqrt(min over assignments π of (1/n) Σ_i min(c, |x_i − y_π(i)|)²)`
/// (Schuhmacher, Vo & Vo 2008; with equal cardinalities the cardinality
/// term vanishes). 0 for empty sets.
pub fn ospa(tracks: &[Vector2<f64>], truths: &[Vector2<f64>], c: f64) -> f64 {
    let n = tracks.len();
    if n == 0 || truths.len() != n {
        return if n == truths.len() { 0.0 } else { c };
    }
    let cost: Vec<f64> = tracks
        .iter()
        .flat_map(|x| truths.iter().map(move |y| (x - y).norm().min(c).powi(2)))
        .collect();
    let total: f64 = match assignment(n, n, &cost) {
        Some(cols) => cols.iter().enumerate().map(|(i, &j)| cost[i * n + j]).sum(),
        // Non-finite positions: the worst distance.
        None => c * c * n as f64,
    };
    (total / n as f64).sqrt()
}

/// Whether some track `i` is strictly closer to another target's true
/// position than to its own (`tracks[i]` is the track of `truths[i]`).
pub fn has_swap(tracks: &[Vector2<f64>], truths: &[Vector2<f64>]) -> bool {
    tracks.iter().zip(truths).enumerate().any(|(i, (x, own))| {
        let d = (x - own).norm();
        truths
            .iter()
            .enumerate()
            .any(|(k, y)| k != i && (x - y).norm() < d)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Every injective map of `rows` rows into `cols` columns.
    fn injections(rows: usize, cols: usize) -> Vec<Vec<usize>> {
        fn rec(rows: usize, cols: usize, cur: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
            if cur.len() == rows {
                out.push(cur.clone());
                return;
            }
            for c in 0..cols {
                if !cur.contains(&c) {
                    cur.push(c);
                    rec(rows, cols, cur, out);
                    cur.pop();
                }
            }
        }
        let mut out = Vec::new();
        rec(rows, cols, &mut Vec::new(), &mut out);
        out
    }

    pub(crate) fn brute_force(rows: usize, cols: usize, cost: &[f64]) -> f64 {
        injections(rows, cols)
            .iter()
            .map(|a| a.iter().enumerate().map(|(i, &j)| cost[i * cols + j]).sum())
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn assignment_equals_brute_force_on_random_matrices() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..300 {
            let rows = rng.random_range(1..=4);
            let cols = rng.random_range(rows..=6);
            let cost: Vec<f64> = (0..rows * cols)
                .map(|_| rng.random_range(-5.0..20.0))
                .collect();
            let a = assignment(rows, cols, &cost).unwrap();
            let mut seen = a.clone();
            seen.sort_unstable();
            seen.dedup();
            assert_eq!(seen.len(), rows);
            let got: f64 = a.iter().enumerate().map(|(i, &j)| cost[i * cols + j]).sum();
            let best = brute_force(rows, cols, &cost);
            assert!(
                (got - best).abs() <= 1e-9 * best.abs().max(1.0),
                "{got} vs {best}"
            );
        }
        assert_eq!(assignment(2, 1, &[0.0, 1.0]), None);
        assert_eq!(assignment(1, 2, &[0.0, f64::INFINITY]), None);
        assert_eq!(assignment(0, 3, &[]), Some(vec![]));
    }

    #[test]
    fn ospa_equals_brute_force_over_permutations() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..200 {
            let n = rng.random_range(1..=5);
            let pts = |rng: &mut ChaCha8Rng| -> Vec<Vector2<f64>> {
                (0..n)
                    .map(|_| {
                        Vector2::new(rng.random_range(0.0..200.0), rng.random_range(0.0..200.0))
                    })
                    .collect()
            };
            let (x, y) = (pts(&mut rng), pts(&mut rng));
            let c = 100.0;
            let best = injections(n, n)
                .iter()
                .map(|p| {
                    p.iter()
                        .enumerate()
                        .map(|(i, &j)| (x[i] - y[j]).norm().min(c).powi(2))
                        .sum::<f64>()
                })
                .fold(f64::INFINITY, f64::min);
            let want = (best / n as f64).sqrt();
            let got = ospa(&x, &y, c);
            assert!(
                (got - want).abs() <= 1e-12 * want.max(1.0),
                "{got} vs {want}"
            );
            assert!(got <= c);
        }
        // Hand case: two tracks swapped onto each other's targets.
        let a = [Vector2::new(0.0, 0.0), Vector2::new(10.0, 0.0)];
        let b = [Vector2::new(10.0, 0.0), Vector2::new(0.0, 3.0)];
        assert!((ospa(&a, &b, 100.0) - (9.0f64 / 2.0).sqrt()).abs() < 1e-12);
        // Beyond the cut-off: c.
        let far = [Vector2::new(1e4, 0.0), Vector2::new(-1e4, 0.0)];
        assert_eq!(ospa(&a, &far, 100.0), 100.0);
    }

    #[test]
    fn swaps_on_hand_cases() {
        let truths = [Vector2::new(0.0, 0.0), Vector2::new(10.0, 0.0)];
        // Each track nearest its own target.
        assert!(!has_swap(
            &[Vector2::new(1.0, 0.0), Vector2::new(9.0, 1.0)],
            &truths
        ));
        // Track 1 has drifted past the midpoint towards target 0.
        assert!(has_swap(
            &[Vector2::new(1.0, 0.0), Vector2::new(4.0, 0.0)],
            &truths
        ));
        // Exactly at the midpoint: not strictly closer, no swap.
        assert!(!has_swap(
            &[Vector2::new(0.0, 0.0), Vector2::new(5.0, 0.0)],
            &truths
        ));
        // One target: never a swap.
        assert!(!has_swap(&[Vector2::new(50.0, 0.0)], &truths[..1]));
    }
}
