//! The exact tube projection against an exhaustive active-set enumeration
//! (short horizons) and the variational characterisation of a projection.

use crate::solver::projection::*;
use proptest::prelude::*;

/// Exact reference by enumeration of active sets (small `H`): every
/// choice of active constraints gives an equality-constrained least-squares
/// point; the feasible one of least cost is the projection.
fn brute_force(t: &SpeedTube, y: &[f64]) -> Vec<f64> {
    use nalgebra::{DMatrix, DVector};
    let h = y.len();
    let mut best: Option<(f64, Vec<f64>)> = None;
    let total = 9usize.pow(h as u32);
    for code in 0..total {
        // Per k: bound state (0 free, 1 lo, 2 hi), difference state
        // (0 free, 1 = −c, 2 = +c).
        let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
        let mut r = code;
        for k in 0..h {
            let bound = r % 3;
            let diff = (r / 3) % 3;
            r /= 9;
            let mut e = vec![0.0; h];
            e[k] = 1.0;
            match bound {
                1 => rows.push((e.clone(), t.lo)),
                2 => rows.push((e.clone(), t.hi)),
                _ => {}
            }
            if diff > 0 {
                let s = if diff == 1 { -t.c } else { t.c };
                let mut a = vec![0.0; h];
                a[k] = 1.0;
                if k == 0 {
                    rows.push((a, t.v0 + s));
                } else {
                    a[k - 1] = -1.0;
                    rows.push((a, s));
                }
            }
        }
        let yv = DVector::from_column_slice(y);
        let x = if rows.is_empty() {
            yv.clone()
        } else {
            let a = DMatrix::from_fn(rows.len(), h, |i, j| rows[i].0[j]);
            let b = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.1));
            let aat = &a * a.transpose();
            let Some(lu) = aat.clone().try_inverse() else {
                continue;
            };
            if (aat * &lu - DMatrix::identity(rows.len(), rows.len())).amax() > 1e-9 {
                continue;
            }
            &yv - a.transpose() * (lu * (&a * &yv - b))
        };
        let x: Vec<f64> = x.iter().copied().collect();
        if !t.contains(&x, h, 1, 1e-10) {
            continue;
        }
        let c = cost(&x, y);
        if best.as_ref().is_none_or(|b| c < b.0) {
            best = Some((c, x));
        }
    }
    best.expect("the tube is non-empty").1
}

fn cost(p: &[f64], y: &[f64]) -> f64 {
    p.iter().zip(y).map(|(a, b)| (a - b).powi(2)).sum()
}

fn tube_strategy() -> impl Strategy<Value = (SpeedTube, Vec<f64>)> {
    (
        1.0..20.0f64,
        0.0..15.0f64,
        0.0..1.0f64,
        0.05..6.0f64,
        1usize..12,
    )
        .prop_flat_map(|(lo, width, s, c, h)| {
            let hi = lo + width;
            let t = SpeedTube {
                v0: lo + s * width,
                lo,
                hi,
                c,
            };
            (Just(t), prop::collection::vec(lo - 10.0..hi + 10.0, h))
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn tube_projection_is_feasible_and_optimal((t, y) in tube_strategy()) {
        let h = y.len();
        let mut p = y.clone();
        let mut ws = TubeWorkspace::new(h);
        t.project_strided(&mut p, h, 1, &mut ws);
        prop_assert!(t.contains(&p, h, 1, 1e-12), "infeasible {p:?}");
        if h <= 4 {
            // Same minimiser as the enumeration (the QP is strictly convex).
            let d = brute_force(&t, &y);
            for k in 0..h {
                prop_assert!((p[k] - d[k]).abs() < 1e-9, "k={k}: dp {} vs enumeration {}", p[k], d[k]);
            }
        }
        // Variational inequality (y − p)ᵀ(x − p) ≤ 0 for random feasible x.
        let vi = |x: &[f64]| -> f64 { (0..h).map(|k| (y[k] - p[k]) * (x[k] - p[k])).sum() };
        let mut rng = 0x9e3779b97f4a7c15u64;
        for _ in 0..50 {
            let mut x = Vec::with_capacity(h);
            let mut prev = t.v0;
            for _ in 0..h {
                rng ^= rng << 13; rng ^= rng >> 7; rng ^= rng << 17;
                let u = (rng >> 11) as f64 / (1u64 << 53) as f64;
                let (a, b) = ((prev - t.c).max(t.lo), (prev + t.c).min(t.hi));
                prev = a + u * (b - a);
                x.push(prev);
            }
            prop_assert!(vi(&x) <= 1e-9 * (1.0 + cost(&y, &p)));
        }
    }

    #[test]
    fn feasible_points_are_fixed_points((t, y) in tube_strategy()) {
        let h = y.len();
        let mut p = y.clone();
        let mut ws = TubeWorkspace::new(h);
        t.project_strided(&mut p, h, 1, &mut ws);
        let mut q = p.clone();
        t.project_strided(&mut q, h, 1, &mut ws);
        for k in 0..h {
            prop_assert!((p[k] - q[k]).abs() <= 1e-12 * (1.0 + p[k].abs()));
        }
    }
}

#[test]
fn projection_of_a_far_point_climbs_at_the_largest_rate() {
    // From 10 m/s, c = 2, V_max = 15: the speeds closest to 100 m/s.
    let t = SpeedTube {
        v0: 10.0,
        lo: 5.0,
        hi: 15.0,
        c: 2.0,
    };
    let mut y = vec![100.0; 5];
    t.project_strided(&mut y, 5, 1, &mut TubeWorkspace::new(5));
    let expect = [12.0, 14.0, 15.0, 15.0, 15.0];
    for (a, b) in y.iter().zip(expect) {
        assert!((a - b).abs() < 1e-12, "{y:?}");
    }
}

#[test]
fn strided_projection_leaves_other_entries_alone() {
    let t = SpeedTube {
        v0: 10.0,
        lo: 5.0,
        hi: 15.0,
        c: 1.0,
    };
    let mut y = vec![20.0, -7.0, 0.0, 3.0, 11.0, 0.5];
    t.project_strided(&mut y, 3, 2, &mut TubeWorkspace::new(3));
    assert_eq!([y[1], y[3], y[5]], [-7.0, 3.0, 0.5]);
    assert!(t.contains(&y, 3, 2, 1e-12));
    let exact = brute_force(&t, &[20.0, 0.0, 11.0]);
    for (k, d) in exact.iter().enumerate() {
        assert!((d - y[2 * k]).abs() < 1e-12, "{y:?} vs {exact:?}");
    }
}

#[test]
fn speeds_set_faces_group_linked_speeds() {
    let s = crate::scenario::Scenario::preset("paper").unwrap();
    let set = SpeedsSet::new(&s.problem);
    let h = s.problem.horizon;
    // Speeds 10 → 15 then 15 ... : V_1 = 15 is at the bound (and linked to
    // V_0 since c = 5): fixed. Banks at zero: free except the last one.
    let mut z = vec![0.0; 2 * h];
    for k in 0..h {
        z[2 * k] = if k < 3 { 15.0 } else { 8.0 + 0.1 * k as f64 };
    }
    z[2 * 4] = 7.0; // |V_4 − V_3| = 5 = c: linked with V_3 (12.3).
    z[2 * 3] = 12.0;
    let mut groups = vec![0; 2 * h];
    let n = set.face(&z, &mut groups);
    assert_eq!(groups[0], FIXED);
    assert_eq!(groups[2], FIXED);
    assert_eq!(groups[4], FIXED);
    assert_ne!(groups[6], FIXED);
    assert_eq!(groups[6], groups[8]);
    assert_ne!(groups[10], groups[8]);
    assert_eq!(groups[2 * (h - 1)], FIXED);
    assert_eq!(groups[2 * (h - 1) + 1], FIXED);
    // Banks 0..H−2 free, speeds: {V_4,V_5} one block, V_6..V_9 one each.
    assert_eq!(n, (h - 1) + 1 + (h - 1 - 5));
}
