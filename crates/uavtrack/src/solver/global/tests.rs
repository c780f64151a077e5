//! Soundness first: every bound component against sampled truth, the whole
//! bound against brute force and the exact tree, the search against the
//! multi-start; then a deliberately wrong component must make these checks
//! fail.

use super::bound::{BoxBound, Fault, info_bound};
use super::*;
use crate::model::{Control, SensorParams};
use crate::objective::{NboObjective, Parametrization};
use crate::scenario::Scenario;
use nalgebra::{Matrix2, Vector2};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn preset(name: &str, h: usize) -> Problem {
    Scenario::preset(name)
        .expect("preset")
        .with_horizon(h)
        .expect("horizon")
        .problem
}

/// Whether `a − b` is positive semidefinite up to `tol · (|a| + |b|)`.
fn dominates(a: [f64; 3], b: Matrix2<f64>, tol: f64) -> bool {
    let d = [a[0] - b[(0, 0)], a[1] - b[(0, 1)], a[2] - b[(1, 1)]];
    let scale = a[0].abs() + a[2].abs() + b.abs().max();
    let t = tol * scale;
    d[0] >= -t && d[2] >= -t && d[0] * d[2] - d[1] * d[1] >= -t * scale
}

/// A random sub-box of the control box of `p`.
fn random_box(p: &Problem, rng: &mut ChaCha8Rng, max_frac: f64) -> (Vec<f64>, Vec<f64>) {
    let (lo, hi) = p.control_bounds();
    let mut a = lo.clone();
    let mut b = hi.clone();
    for i in 0..lo.len() {
        let w = (hi[i] - lo[i]) * rng.random_range(0.0..=max_frac);
        let l = rng.random_range(lo[i]..=hi[i] - w);
        a[i] = l;
        b[i] = l + w;
    }
    (a, b)
}

fn sample_in(lo: &[f64], hi: &[f64], rng: &mut ChaCha8Rng, corner: bool) -> Vec<f64> {
    lo.iter()
        .zip(hi)
        .map(|(l, u)| {
            if corner {
                if rng.random_bool(0.5) { *l } else { *u }
            } else {
                rng.random_range(*l..=*u)
            }
        })
        .collect()
}

// ---------------------------------------------------------------- components

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The information bound dominates `R⁻¹` at every sampled position of
    /// its disc (Loewner order).
    #[test]
    fn info_bound_dominates_sampled_information(
        cx in -300.0..300.0f64, cy in -300.0..300.0f64,
        r in 0.0..150.0f64, alt in 5.0..200.0f64,
        rn in 0.0..0.3f64, bn in 0.0..0.1f64, floor in 0.1..3.0f64,
        seed in 0u64..1000,
    ) {
        let sensor = SensorParams { range_noise: rn, bearing_noise: bn, floor, ..Default::default() };
        let target = Vector2::new(10.0, -20.0);
        let centre = Vector2::new(cx, cy);
        let u = info_bound(&sensor, alt * alt, target - centre, r);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for s in 0..64 {
            // Points inside the disc, on its rim and at its centre.
            let (rad, ang) = match s {
                0 => (0.0, 0.0),
                1..=16 => (r, rng.random_range(0.0..std::f64::consts::TAU)),
                _ => (r * rng.random_range(0.0f64..=1.0).sqrt(), rng.random_range(0.0..std::f64::consts::TAU)),
            };
            let pos = centre + Vector2::new(ang.cos(), ang.sin()) * rad;
            let info = sym2_matrix(sensor.information(target - pos, alt));
            prop_assert!(dominates(u, info, 1e-12), "U = {u:?} does not dominate {info} at {pos}");
        }
    }

    /// The reachable discs contain every sampled trajectory of the box.
    #[test]
    fn reachable_discs_contain_sampled_trajectories(
        seed in 0u64..10_000, team in any::<bool>(), h in 1usize..9, frac in 0.0..1.0f64,
    ) {
        let p = preset(if team { "team" } else { "paper" }, h);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (lo, hi) = random_box(&p, &mut rng, frac);
        let mut bb = BoxBound::new(&p);
        for (j, u) in p.uavs.iter().enumerate() {
            let discs = bb.discs(j, &lo, &hi).to_vec();
            for s in 0..40 {
                let x = sample_in(&lo, &hi, &mut rng, s % 4 == 0);
                let mut st = u.state;
                for (k, d) in discs.iter().enumerate() {
                    let i = (j * h + k) * 2;
                    st = p.physics().step_control(&st, Control { accel: x[i], bank: x[i + 1] }, &u.limits);
                    let dist = (Vector2::new(st.x, st.y) - d.centre).norm();
                    prop_assert!(dist <= d.radius, "step {}: distance {dist} > radius {}", k + 1, d.radius);
                }
            }
        }
    }

    /// The fused information bound of every step dominates the fused
    /// `Σ_j R_j⁻¹` of every sampled plan in the box (discs and sectors).
    #[test]
    fn node_information_dominates_sampled_information(
        seed in 0u64..10_000, team in any::<bool>(), h in 1usize..9, frac in 0.0..1.0f64,
    ) {
        let p = preset(if team { "team" } else { "paper-hard" }, h);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (lo, hi) = random_box(&p, &mut rng, frac);
        let mut bb = BoxBound::new(&p);
        let shapes = [1.0, 0.3, 0.1, 0.03, 0.0];
        let infos: Vec<Vec<[f64; 3]>> = shapes.iter().map(|&t| bb.information(&lo, &hi, t).to_vec()).collect();
        let nt = p.targets.len();
        let pos: Vec<Vec<Vector2<f64>>> = (0..nt).map(|i| p.nominal_positions(i)).collect();
        for s in 0..30 {
            let x = sample_in(&lo, &hi, &mut rng, s % 3 == 0);
            let mut fused = vec![Matrix2::zeros(); h * nt];
            for (j, u) in p.uavs.iter().enumerate() {
                let mut st = u.state;
                for k in 0..h {
                    let i = (j * h + k) * 2;
                    st = p.physics().step_control(&st, Control { accel: x[i], bank: x[i + 1] }, &u.limits);
                    for t in 0..nt {
                        let d = pos[t][k] - Vector2::new(st.x, st.y);
                        fused[k * nt + t] += sym2_matrix(u.sensor.information(d, u.altitude));
                    }
                }
            }
            for (info, t) in infos.iter().zip(shapes) {
                for (w, r) in info.iter().zip(&fused) {
                    prop_assert!(dominates(*w, *r, 1e-12), "shape {t}: {w:?} does not dominate {r}");
                }
            }
        }
    }

    /// The whole bound of a random box is at most `J` of every sampled plan
    /// in it (corners included).
    #[test]
    fn box_bound_below_sampled_objective(
        seed in 0u64..10_000, team in any::<bool>(), h in 1usize..9, frac in 0.0..1.0f64,
    ) {
        let p = preset(if team { "team" } else { "paper" }, h);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (lo, hi) = random_box(&p, &mut rng, frac);
        let mut bb = BoxBound::new(&p);
        let mut terms = vec![0.0; bb.n_terms()];
        let lb = bb.bound(&lo, &hi, None, &mut terms);
        let mut obj = NboObjective::new(&p);
        for s in 0..40 {
            let x = sample_in(&lo, &hi, &mut rng, s % 4 == 0);
            let j = obj.value(&x, Parametrization::Controls);
            prop_assert!(lb <= j, "bound {lb} > J {j}");
            // Per step and target too.
            for k in 1..=h {
                for i in 0..p.targets.len() {
                    let c = crate::filter::Sym4::from_matrix(&obj.posterior(i, k)).cost(p.objective);
                    prop_assert!(terms[(k - 1) * p.targets.len() + i] <= c);
                }
            }
        }
    }
}

/// On a box of zero width the bound is the objective, to the margins.
#[test]
fn point_box_bound_is_tight() {
    for (name, h) in [("paper", 10), ("team", 6)] {
        let p = preset(name, h);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut obj = NboObjective::new(&p);
        let mut bb = BoxBound::new(&p);
        let mut terms = vec![0.0; bb.n_terms()];
        let (lo, hi) = p.control_bounds();
        for _ in 0..20 {
            let x = sample_in(&lo, &hi, &mut rng, false);
            let j = obj.value(&x, Parametrization::Controls);
            let lb = bb.bound(&x, &x, None, &mut terms);
            assert!(lb <= j, "{name}: {lb} > {j}");
            assert!(lb >= j * (1.0 - 1e-7), "{name}: {lb} far below {j}");
        }
    }
}

// ------------------------------------------------------- brute force, tree

/// `J` at every point of a grid over the controls of the first `H − 1`
/// steps (the last step's controls do not change `J`).
fn grid_min(p: &Problem, per_axis: usize) -> f64 {
    let (lo, hi) = p.control_bounds();
    grid_min_in(p, &lo, &hi, per_axis)
}

/// [`grid_min`] over the sub-box `[lo, hi]` (a fixed control, `lo = hi`,
/// takes its one value).
fn grid_min_in(p: &Problem, lo: &[f64], hi: &[f64], per_axis: usize) -> f64 {
    let h = p.horizon;
    let vars: Vec<usize> = (0..p.dim())
        .filter(|&i| (i / 2) % h + 1 < h && hi[i] > lo[i])
        .collect();
    let mut obj = NboObjective::new(p);
    let mut x: Vec<f64> = lo.to_vec();
    let mut idx = vec![0usize; vars.len()];
    let mut best = f64::INFINITY;
    loop {
        for (v, &i) in vars.iter().zip(&idx) {
            x[*v] = lo[*v] + (hi[*v] - lo[*v]) * i as f64 / (per_axis - 1) as f64;
        }
        best = best.min(obj.value(&x, Parametrization::Controls));
        let mut d = 0;
        loop {
            if d == idx.len() {
                return best;
            }
            idx[d] += 1;
            if idx[d] < per_axis {
                break;
            }
            idx[d] = 0;
            d += 1;
        }
    }
}

fn tight(gap: f64) -> GlobalSettings {
    GlobalSettings {
        gap,
        threads: 1,
        ..Default::default()
    }
}

/// The search certified the gap target, its bound is at most the grid's
/// minimum `gmin`, and its incumbent, whose `J` it reports exactly, is
/// within the gap of it. The grid's minimum is at least the true minimum,
/// so these checks are conclusive whatever the grid.
fn assert_certified_below_grid(p: &Problem, r: &GlobalResult, gmin: f64, gap: f64, label: &str) {
    assert_eq!(r.status, GlobalStatus::Optimal, "{label}");
    assert!(
        r.lower_bound <= gmin,
        "{label}: bound {} > grid min {gmin}",
        r.lower_bound
    );
    assert!(
        r.objective <= gmin * (1.0 + 2.0 * gap) + 1e-9,
        "{label}: incumbent {} above grid min {gmin}",
        r.objective
    );
    assert!(r.gap <= gap, "{label}: gap {}", r.gap);
    let mut obj = NboObjective::new(p);
    assert_eq!(
        r.objective,
        obj.value(&r.x, Parametrization::Controls),
        "{label}"
    );
}

#[test]
fn brute_force_grids_h1_to_h3() {
    for (name, h, n) in [
        ("paper", 1, 2),
        ("paper", 2, 201),
        ("paper", 3, 25),
        ("paper-hard", 2, 201),
        ("paper-hard", 3, 25),
        ("team", 2, 15),
    ] {
        let p = preset(name, h);
        let gmin = grid_min(&p, n);
        let gap = 1e-6;
        // The default search, and without the clamp reduction; the
        // mean-value bound and monotonicity test on every box; the Taylor
        // bound alone on every box; neither.
        for (within, mv, taylor, unclamped_only) in [
            (3e-3, true, true, true),
            (3e-3, true, true, false),
            (f64::INFINITY, true, false, true),
            (f64::INFINITY, false, true, true),
            (0.0, false, false, true),
        ] {
            let settings = GlobalSettings {
                mean_value: mv,
                mean_value_within: within,
                taylor,
                taylor_within: within,
                taylor_child_within: within,
                unclamped_only,
                ..tight(gap)
            };
            let r = solve(&p, &settings, None, None).expect("solve");
            assert_certified_below_grid(&p, &r, gmin, gap, &format!("{name} H={h}"));
        }
    }
}

#[test]
fn bound_below_exact_tree_with_fine_levels() {
    use crate::problem::DiscreteActions;
    use crate::search::ActionTree;
    use crate::search::exact::{ExactSettings, solve as solve_exact};
    for (name, h) in [("paper", 3), ("paper", 4), ("paper-hard", 4)] {
        let mut p = preset(name, h);
        let u = &p.uavs[0].limits;
        let levels = |m: f64, n: usize| -> Vec<f64> {
            (0..n)
                .map(|i| -m + 2.0 * m * i as f64 / (n - 1) as f64)
                .collect()
        };
        p.discrete = Some(DiscreteActions {
            accels: levels(u.accel_max, 5),
            banks: levels(u.bank_max, 9),
        });
        let tree = ActionTree::new(&p).expect("tree");
        let tree = solve_exact(&tree, &ExactSettings::default()).expect("tree");
        let r = solve(&p, &tight(1e-6), None, None).expect("solve");
        assert!(
            r.lower_bound <= tree.objective,
            "{name} H={h}: {} > {}",
            r.lower_bound,
            tree.objective
        );
        assert!(r.objective <= tree.objective * (1.0 + 2e-6), "{name} H={h}");
    }
}

#[test]
fn bound_never_above_any_multistart_plan_on_random_scenarios() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for case in 0..12 {
        let mut p = preset(if case % 3 == 2 { "team" } else { "paper" }, 3 + case % 3);
        for u in &mut p.uavs {
            u.state.x = rng.random_range(-150.0..150.0);
            u.state.y = rng.random_range(-150.0..150.0);
            u.state.heading = rng.random_range(-3.0..3.0);
            u.limits.bank_max = rng.random_range(2.0f64..40.0).to_radians();
        }
        for t in &mut p.targets {
            t.mean[0] = rng.random_range(-100.0..100.0);
            t.mean[1] = rng.random_range(-100.0..100.0);
        }
        let ms = crate::solver::multistart(
            &p,
            &MultistartSettings {
                starts: 20,
                seed: case as u64,
                ..Default::default()
            },
            None,
        );
        let settings = GlobalSettings {
            gap: 1e-5,
            max_nodes: Some(20_000),
            threads: 1,
            // Every other case: the mean-value bound, the monotonicity test
            // and the Taylor bound on every box.
            mean_value_within: if case % 2 == 1 { f64::INFINITY } else { 3e-3 },
            taylor_within: if case % 2 == 1 { f64::INFINITY } else { 3e-3 },
            taylor_child_within: if case % 2 == 1 { f64::INFINITY } else { 3e-3 },
            ..Default::default()
        };
        let r = solve(&p, &settings, None, None).expect("solve");
        for s in &ms.starts {
            assert!(r.lower_bound <= s.result.objective, "case {case}");
        }
        assert!(r.objective <= ms.best_result().objective * (1.0 + 1e-12));
        assert!(r.lower_bound <= r.objective);
    }
}

// ----------------------------------------------------- the tests can fail

/// A too-high information component is caught by the sampled check.
#[test]
fn wrong_info_component_is_detected() {
    let p = preset("paper", 6);
    let mut bb = BoxBound::new(&p).with_fault(Fault::InfoScale(0.9));
    let mut obj = NboObjective::new(&p);
    let mut terms = vec![0.0; bb.n_terms()];
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (lo, hi) = p.control_bounds();
    let mut caught = false;
    for _ in 0..50 {
        let x = sample_in(&lo, &hi, &mut rng, false);
        let lb = bb.bound(&x, &x, None, &mut terms);
        caught |= lb > obj.value(&x, Parametrization::Controls);
    }
    assert!(
        caught,
        "a bound with 10 % too little information went unnoticed"
    );
}

/// Reachable sets shrunk to points are caught by the brute-force check.
#[test]
fn wrong_reachable_set_is_detected() {
    let p = preset("paper-hard", 3);
    let gmin = grid_min(&p, 25);
    let mut bb = BoxBound::new(&p).with_fault(Fault::PointDiscs);
    let mut terms = vec![0.0; bb.n_terms()];
    let (lo, hi) = p.control_bounds();
    let lb = bb.bound(&lo, &hi, None, &mut terms);
    assert!(
        lb > gmin,
        "point discs gave {lb} <= grid min {gmin}: the check would not fail"
    );
}

// ------------------------------------------------------ driver behaviour

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let p = preset("paper", 6);
    let base = GlobalSettings {
        gap: 1e-5,
        max_nodes: Some(5_000),
        ..Default::default()
    };
    let r1 = solve(
        &p,
        &GlobalSettings {
            threads: 1,
            ..base.clone()
        },
        None,
        None,
    )
    .expect("1");
    let r2 = solve(&p, &GlobalSettings { threads: 2, ..base }, None, None).expect("2");
    assert_eq!(r1.x, r2.x);
    assert_eq!(r1.lower_bound, r2.lower_bound);
    assert_eq!(r1.stats.nodes_expanded, r2.stats.nodes_expanded);
    assert_eq!(r1.stats.nodes_created, r2.stats.nodes_created);
}

#[test]
fn time_limit_returns_the_incumbent_with_a_valid_bound() {
    let p = preset("team", 8);
    let settings = GlobalSettings {
        gap: 1e-9,
        time_limit: Some(Duration::from_millis(200)),
        ..Default::default()
    };
    let t = Instant::now();
    let r = solve(&p, &settings, None, None).expect("solve");
    assert!(t.elapsed() < Duration::from_secs(5));
    assert_eq!(r.status, GlobalStatus::TimeLimit);
    let mut obj = NboObjective::new(&p);
    assert_eq!(r.objective, obj.value(&r.x, Parametrization::Controls));
    assert!(r.lower_bound <= r.objective);
    assert!(r.gap > 0.0);
    let last = r.stats.history.last().expect("history");
    assert_eq!(last.lower_bound, r.lower_bound);
    // The bound never decreases along the history.
    for w in r.stats.history.windows(2) {
        assert!(w[1].lower_bound >= w[0].lower_bound);
        assert!(w[1].objective <= w[0].objective);
    }
}

#[test]
fn node_budget_stops_without_aborting() {
    let p = preset("paper", 10);
    let settings = GlobalSettings {
        gap: 1e-9,
        node_budget: 200,
        threads: 1,
        ..Default::default()
    };
    let r = solve(&p, &settings, None, None).expect("solve");
    assert_eq!(r.status, GlobalStatus::NodeLimit);
    assert!(r.stats.max_open <= 200 + 32);
    assert!(r.lower_bound <= r.objective);
}

#[test]
fn warm_start_is_used_and_checked() {
    let p = preset("paper", 5);
    let ms = crate::solver::multistart(&p, &MultistartSettings::default(), None);
    let x = ms.best_result().x.clone();
    let settings = GlobalSettings {
        root_starts: 0,
        local_every: 0,
        max_nodes: Some(1),
        threads: 1,
        ..Default::default()
    };
    let r = solve(&p, &settings, Some(&x), None).expect("solve");
    assert!(r.objective <= ms.best_result().objective);
    let err = solve(&p, &settings, Some(&x[1..]), None).unwrap_err();
    assert!(err.to_string().contains("incumbent"), "{err}");
}

/// Sub-boxes of the control box: the banks fixed at their upper limit
/// (every acceleration interval holds 0, so the clamp reduction applies)
/// and random ones whose acceleration intervals may exclude 0 (it does
/// not). The certificate holds for the sub-box: against a grid over it,
/// with the incumbent inside it.
#[test]
fn sub_box_brute_force_grids() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    for (name, h, n) in [
        ("paper", 2, 201),
        ("paper", 3, 25),
        ("paper-hard", 3, 25),
        ("team", 2, 15),
    ] {
        let p = preset(name, h);
        let (clo, chi) = p.control_bounds();
        let mut boxes = Vec::new();
        let (mut lo, hi) = (clo.clone(), chi.clone());
        for i in (1..p.dim()).step_by(2) {
            lo[i] = hi[i];
        }
        boxes.push((lo, hi));
        // Full speed after the first step, and a second acceleration that
        // keeps it there: only clamped plans, whose unclamped equivalents
        // leave the box.
        let (mut lo, hi) = (clo.clone(), chi.clone());
        for u in 0..p.uavs.len() {
            let (a0, a1) = (2 * h * u, 2 * h * u + 2);
            lo[a0] = hi[a0];
            lo[a1] = 0.4 * hi[a1];
        }
        boxes.push((lo, hi));
        for _ in 0..3 {
            boxes.push(random_box(&p, &mut rng, 0.6));
        }
        for (lo, hi) in boxes {
            let gmin = grid_min_in(&p, &lo, &hi, n);
            let gap = 1e-6;
            let r = solve_in_box(&p, &tight(gap), &lo, &hi, None, None).expect("solve");
            // Where an acceleration interval excludes 0, a clamped plan's
            // unclamped equivalent may leave the box: the clamp reduction
            // (the only source of discarded boxes without the mean-value
            // test) must be off.
            if !(0..p.dim())
                .step_by(2)
                .all(|i| lo[i] <= 0.0 && hi[i] >= 0.0)
            {
                assert_eq!(
                    r.stats.nodes_discarded, 0,
                    "{name} H={h}: clamp reduction in {lo:?} {hi:?}"
                );
            }
            assert_certified_below_grid(&p, &r, gmin, gap, &format!("{name} H={h} {lo:?} {hi:?}"));
            for (i, v) in r.x.iter().enumerate() {
                assert!(
                    lo[i] <= *v && *v <= hi[i],
                    "{name} H={h}: control {i} = {v} outside the box"
                );
            }
        }
    }
}

#[test]
fn solve_in_the_whole_control_box_is_solve() {
    let p = preset("paper", 4);
    let (lo, hi) = p.control_bounds();
    let a = solve(&p, &tight(1e-5), None, None).expect("solve");
    let b = solve_in_box(&p, &tight(1e-5), &lo, &hi, None, None).expect("solve");
    assert_eq!(a.x, b.x);
    assert_eq!(a.lower_bound, b.lower_bound);
    assert_eq!(a.stats.nodes_expanded, b.stats.nodes_expanded);
}

#[test]
fn bad_sub_box_is_an_input_error() {
    let p = preset("paper", 3);
    let (lo, hi) = p.control_bounds();
    let mut cases: Vec<(Vec<f64>, Vec<f64>, &str)> = vec![
        (lo[1..].to_vec(), hi.clone(), "expected 6 values"),
        (lo.clone(), hi[1..].to_vec(), "expected 6 values"),
    ];
    let mut l = lo.clone();
    l[2] = 1.0;
    let mut u = hi.clone();
    u[2] = 0.5;
    cases.push((l, u, "lower bound 1 above upper bound 0.5"));
    let mut u = hi.clone();
    u[0] = 2.0 * hi[0];
    cases.push((lo.clone(), u, "leaves the control box"));
    let mut l = lo.clone();
    l[3] = f64::NAN;
    cases.push((l, hi.clone(), "must be finite"));
    for (l, u, msg) in cases {
        let e = solve_in_box(&p, &tight(1e-4), &l, &u, None, None).expect_err(msg);
        let text = e.to_string();
        assert!(text.contains("box") && text.contains(msg), "{text}");
    }
}

#[test]
fn misuse_is_an_input_error() {
    let bad = [
        GlobalSettings {
            gap: -1.0,
            ..Default::default()
        },
        GlobalSettings {
            gap: f64::NAN,
            ..Default::default()
        },
        GlobalSettings {
            gap: 1.0,
            ..Default::default()
        },
        GlobalSettings {
            children: 1,
            ..Default::default()
        },
        GlobalSettings {
            batch: 0,
            ..Default::default()
        },
        GlobalSettings {
            mean_value_within: f64::NAN,
            ..Default::default()
        },
        GlobalSettings {
            mean_value_within: -1.0,
            ..Default::default()
        },
        GlobalSettings {
            taylor_within: f64::NAN,
            ..Default::default()
        },
        GlobalSettings {
            taylor_child_within: -1.0,
            ..Default::default()
        },
        GlobalSettings {
            taylor_recut: 65,
            ..Default::default()
        },
        GlobalSettings {
            taylor_recut_depth: f64::NAN,
            ..Default::default()
        },
        GlobalSettings {
            node_budget: 0,
            ..Default::default()
        },
        GlobalSettings {
            max_nodes: Some(0),
            ..Default::default()
        },
        GlobalSettings {
            time_limit: Some(Duration::ZERO),
            ..Default::default()
        },
    ];
    let p = preset("paper", 3);
    for s in bad {
        assert!(s.validate().is_err(), "{s:?}");
        assert!(solve(&p, &s, None, None).is_err());
    }
    assert!(GlobalSettings::default().validate().is_ok());
}

#[test]
fn every_branching_rule_and_split_certifies() {
    let p = preset("paper", 3);
    let reference = solve(&p, &tight(1e-5), None, None).expect("reference");
    for &branching in Branching::ALL {
        for children in [2, 3] {
            let s = GlobalSettings {
                branching,
                children,
                ..tight(1e-5)
            };
            let r = solve(&p, &s, None, None).expect("solve");
            assert_eq!(r.status, GlobalStatus::Optimal, "{branching:?}/{children}");
            assert!(r.lower_bound <= reference.objective);
            assert!(reference.lower_bound <= r.objective);
        }
    }
}

/// A packed symmetric 2×2 matrix `(m00, m01, m11)` as a matrix.
fn sym2_matrix(a: [f64; 3]) -> nalgebra::Matrix2<f64> {
    nalgebra::Matrix2::new(a[0], a[1], a[1], a[2])
}

#[test]
fn discrete_beam_incumbent_is_a_plan_of_the_problem_and_never_worse_than_its_leaf() {
    // paper-hard: 6 bank levels, accelerations {0} plus the speed levels.
    let p = preset("paper-hard", 4);
    let beam_only = GlobalSettings {
        root_starts: 0,
        local_every: 0,
        max_nodes: Some(1),
        threads: 1,
        discrete_beam: 8,
        ..Default::default()
    };
    let (j, x) = discrete_incumbent(&p, &beam_only, None)
        .expect("beam")
        .expect("the preset has [discrete]");
    let mut obj = NboObjective::new(&p);
    assert_eq!(j, obj.value(&x, Parametrization::Controls));
    let (lo, hi) = p.control_bounds();
    assert!(
        x.iter()
            .zip(lo.iter().zip(&hi))
            .all(|(v, (l, u))| l <= v && v <= u)
    );
    // The leaf itself: the same beam on the tree with the speed levels.
    let mut q = p.clone();
    let d = q.discrete.as_mut().expect("discrete");
    let a = q.uavs[0].limits.accel_max;
    d.accels = vec![-a, 0.0, a];
    let tree = crate::search::ActionTree::new(&q).expect("tree");
    let leaf = crate::search::beam::solve_top_until(&tree, 8, 1, Deadline::NONE)
        .expect("beam")
        .0;
    assert!(j <= leaf.objective);
    // The search keeps a valid bound and uses the incumbent.
    let r = solve(&p, &beam_only, None, None).expect("solve");
    assert!(r.objective <= j);
    assert!(r.lower_bound <= r.objective);
    // Without [discrete] there is no such incumbent.
    let mut none = p.clone();
    none.discrete = None;
    assert!(
        discrete_incumbent(&none, &beam_only, None)
            .expect("ok")
            .is_none()
    );
}

// ------------------------------------------------------ mean-value bound

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// The gradient enclosure of a random box contains the gradient of `J`
    /// at every sampled plan in it, and the mean-value bound is at most `J`
    /// of every sampled plan.
    #[test]
    fn gradient_enclosure_and_mean_value_bound_hold_at_sampled_plans(
        seed in 0u64..10_000, team in any::<bool>(), h in 1usize..9, frac in 0.0..0.3f64,
    ) {
        let p = preset(if team { "team" } else { "paper" }, h);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (lo, hi) = random_box(&p, &mut rng, frac);
        let mut bb = BoxBound::new(&p);
        let mut terms = vec![0.0; bb.n_terms()];
        bb.bound(&lo, &hi, None, &mut terms);
        let mut sb = SlopeBound::new(&p);
        let Some(g) = sb.gradient(&bb, &lo, &hi).map(<[_]>::to_vec) else {
            return Ok(());
        };
        let lb = sb.bound(&bb, &lo, &hi).expect("a finite enclosure gives a bound");
        let mut obj = NboObjective::new(&p);
        let mut grad = vec![0.0; p.dim()];
        for s in 0..40 {
            let x = sample_in(&lo, &hi, &mut rng, s % 4 == 0);
            let j = obj.value_and_gradient(&x, Parametrization::Controls, &mut grad);
            prop_assert!(lb <= j, "bound {lb} > J {j}");
            for (i, (gi, e)) in grad.iter().zip(&g).enumerate() {
                let tol = 1e-9 * (1.0 + gi.abs());
                prop_assert!(e.lo - tol <= *gi && *gi <= e.hi + tol,
                    "var {i}: {gi} not in [{}, {}]", e.lo, e.hi);
            }
        }
    }
}

/// The check above is not vacuous: the enclosure is finite on almost every
/// random box.
#[test]
fn gradient_enclosure_is_finite_on_random_boxes() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut finite = 0;
    for case in 0..100 {
        let p = preset(if case % 2 == 0 { "team" } else { "paper" }, 1 + case % 8);
        let (lo, hi) = random_box(&p, &mut rng, 0.3);
        let mut bb = BoxBound::new(&p);
        let mut terms = vec![0.0; bb.n_terms()];
        bb.bound(&lo, &hi, None, &mut terms);
        finite += SlopeBound::new(&p).gradient(&bb, &lo, &hi).is_some() as usize;
    }
    assert!(finite >= 90, "finite on {finite} of 100 boxes");
}

/// A gradient enclosure shrunk to its midpoint (too narrow) makes the
/// mean-value bound exceed `J` somewhere: the sampled check above can fail.
#[test]
fn wrong_gradient_enclosure_is_detected() {
    let p = preset("paper", 5);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut obj = NboObjective::new(&p);
    let mut bb = BoxBound::new(&p);
    let mut terms = vec![0.0; bb.n_terms()];
    let mut sb = SlopeBound::new(&p).with_fault(0.0);
    let mut caught = false;
    for _ in 0..200 {
        let (lo, hi) = random_box(&p, &mut rng, 0.2);
        bb.bound(&lo, &hi, None, &mut terms);
        let Some(lb) = sb.bound(&bb, &lo, &hi) else {
            continue;
        };
        for _ in 0..20 {
            let x = sample_in(&lo, &hi, &mut rng, false);
            if obj.value(&x, Parametrization::Controls) < lb {
                caught = true;
            }
        }
    }
    assert!(caught, "a too-narrow gradient enclosure went unnoticed");
}

/// The mean-value form and the monotonicity test change the search, not
/// its answer: with and without them (and without the Taylor bound, which
/// would prune many of the boxes first) the certified bounds agree with
/// the incumbent within the gap, and the mean-value search needs fewer
/// boxes.
#[test]
fn mean_value_search_certifies_with_fewer_boxes() {
    let p = preset("paper", 3);
    let with = solve(
        &p,
        &GlobalSettings {
            mean_value: true,
            mean_value_within: f64::INFINITY,
            taylor: false,
            unclamped_only: false,
            ..tight(1e-4)
        },
        None,
        None,
    )
    .expect("solve");
    let without = solve(
        &p,
        &GlobalSettings {
            mean_value: false,
            taylor: false,
            unclamped_only: false,
            ..tight(1e-4)
        },
        None,
        None,
    )
    .expect("solve");
    same_answer_with_fewer_boxes(&with, &without, "paper");
    // The monotonicity test acts, and only with the mean-value bound on.
    assert!(with.stats.nodes_discarded > 0);
    assert_eq!(without.stats.nodes_discarded, 0);
}

// --------------------------------------------------------- Taylor bound

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// The Taylor bound of a random box is at most `J` of every sampled
    /// plan in it (corners included).
    #[test]
    fn taylor_bound_holds_at_sampled_plans(
        seed in 0u64..10_000, which in 0usize..3, h in 1usize..9, frac in 0.0..0.3f64,
        degree in 1usize..3,
    ) {
        let p = preset(["paper", "paper-hard", "team"][which], h);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (lo, hi) = random_box(&p, &mut rng, frac);
        let tb = TaylorBound::new(&p).with_degree(degree);
        // With and without the first-order terms as floors.
        let mut bb = BoxBound::new(&p);
        let mut terms = vec![0.0; bb.n_terms()];
        bb.bound(&lo, &hi, None, &mut terms);
        let mut obj = NboObjective::new(&p);
        for floor in [None, Some(&terms[..])] {
            let Some(lb) = tb.bound(&lo, &hi, floor) else {
                prop_assert!(floor.is_none(), "no bound with a floor");
                continue;
            };
            for s in 0..40 {
                let x = sample_in(&lo, &hi, &mut rng, s % 4 == 0);
                let j = obj.value(&x, Parametrization::Controls);
                prop_assert!(lb <= j, "bound {lb} > J {j}");
            }
        }
    }

    /// The Taylor cut keeps every sampled plan whose `J` is below the
    /// threshold: outside the cut box, `J` is at least the threshold.
    #[test]
    fn taylor_cut_keeps_every_plan_below_the_threshold(
        seed in 0u64..10_000, team in any::<bool>(), h in 2usize..8, frac in 0.0..0.2f64,
        above in 0.0..1.0f64, degree in 1usize..3,
    ) {
        let p = preset(if team { "team" } else { "paper" }, h);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (lo, hi) = random_box(&p, &mut rng, frac);
        let tb = TaylorBound::new(&p).with_degree(degree);
        let Some(lb) = tb.bound(&lo, &hi, None) else {
            return Ok(());
        };
        let mut obj = NboObjective::new(&p);
        let mid: Vec<f64> = lo.iter().zip(&hi).map(|(l, u)| 0.5 * (l + u)).collect();
        // Between the bound and J at the centre, where cuts happen.
        let threshold = lb + above * (obj.value(&mid, Parametrization::Controls) - lb);
        let (mut clo, mut chi) = (lo.clone(), hi.clone());
        tb.bound_and_cut(&mut clo, &mut chi, None, threshold).expect("bounded above");
        for s in 0..60 {
            let x = sample_in(&lo, &hi, &mut rng, s % 4 == 0);
            let inside = x.iter().enumerate().all(|(i, v)| clo[i] <= *v && *v <= chi[i]);
            if !inside {
                let j = obj.value(&x, Parametrization::Controls);
                prop_assert!(j >= threshold, "J {j} < threshold {threshold} outside the cut box");
            }
        }
    }
}

/// The plan flying the same path as `x` with every clamped speed update
/// replaced by the effective acceleration `(V_{k+1} − V_k) / T`, and
/// whether `x` was unclamped already (every update `V_k + a_k T` of the
/// steps `J` depends on within the speed limits).
fn effective_plan(p: &Problem, x: &[f64]) -> (Vec<f64>, bool) {
    let (h, dt) = (p.horizon, p.dt);
    let mut e = x.to_vec();
    let mut unclamped = true;
    for (j, u) in p.uavs.iter().enumerate() {
        let lim = &u.limits;
        let mut v = u.state.speed;
        for k in 0..h {
            let i = (j * h + k) * 2;
            let raw = v + x[i] * dt;
            let next = raw.clamp(lim.speed_min, lim.speed_max);
            if k + 1 < h && next != raw {
                unclamped = false;
                e[i] = (next - v) / dt;
            }
            v = next;
        }
    }
    (e, unclamped)
}

/// `J` of the first of `n` sampled unclamped plans of `[lo, hi]` (corners
/// included) that lies below `lb`, if any.
fn unclamped_below(
    p: &Problem,
    lo: &[f64],
    hi: &[f64],
    lb: f64,
    rng: &mut ChaCha8Rng,
    n: usize,
) -> Option<f64> {
    let mut obj = NboObjective::new(p);
    (0..n).find_map(|s| {
        let x = sample_in(lo, hi, rng, s % 4 == 0);
        let j = effective_plan(p, &x)
            .1
            .then(|| obj.value(&x, Parametrization::Controls))?;
        (j < lb).then_some(j)
    })
}

/// How many of `n` sampled plans of `[lo, hi]` break the clamp reduction:
/// a plan whose effective plan leaves the control box or changes `J`, or
/// an unclamped plan outside the box `contract` leaves (or a box it calls
/// empty).
fn contraction_violations(
    p: &Problem,
    lo: &[f64],
    hi: &[f64],
    rng: &mut ChaCha8Rng,
    n: usize,
    contract: impl Fn(&mut [f64], &mut [f64]) -> bool,
) -> usize {
    let (blo, bhi) = p.control_bounds();
    let (mut clo, mut chi) = (lo.to_vec(), hi.to_vec());
    let nonempty = contract(&mut clo, &mut chi);
    let mut obj = NboObjective::new(p);
    let mut bad = 0;
    for s in 0..n {
        let x = sample_in(lo, hi, rng, s % 4 == 0);
        let (e, unclamped) = effective_plan(p, &x);
        let (jx, je) = (
            obj.value(&x, Parametrization::Controls),
            obj.value(&e, Parametrization::Controls),
        );
        let in_box = e
            .iter()
            .enumerate()
            .all(|(i, v)| blo[i] <= *v && *v <= bhi[i]);
        if !in_box || (jx - je).abs() > 1e-12 * jx.abs() {
            bad += 1;
        }
        if unclamped {
            let kept = x
                .iter()
                .enumerate()
                .all(|(i, v)| clo[i] <= *v && *v <= chi[i]);
            bad += (!nonempty || !kept) as usize;
        }
    }
    bad
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// The clamp reduction: every sampled plan of a random box flies the
    /// path of its effective plan, which is in the control box, and every
    /// unclamped one stays in the contracted box, itself inside the box.
    #[test]
    fn contraction_keeps_every_unclamped_plan(
        seed in 0u64..10_000, which in 0usize..3, h in 1usize..9, frac in 0.0..0.6f64,
    ) {
        let p = preset(["paper", "paper-hard", "team"][which], h);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (lo, hi) = random_box(&p, &mut rng, frac);
        let bb = BoxBound::new(&p);
        let bad = contraction_violations(&p, &lo, &hi, &mut rng, 60, |a, b| {
            bb.contract_unclamped(a, b)
        });
        prop_assert_eq!(bad, 0);
        let (mut clo, mut chi) = (lo.clone(), hi.clone());
        if bb.contract_unclamped(&mut clo, &mut chi) {
            for i in 0..lo.len() {
                prop_assert!(lo[i] <= clo[i] && clo[i] <= chi[i] && chi[i] <= hi[i]);
            }
        }
    }

    /// The Taylor bound of the unclamped plans is at most `J` of every
    /// sampled unclamped plan of a random box, contracted or not.
    #[test]
    fn unclamped_taylor_bound_holds_at_sampled_unclamped_plans(
        seed in 0u64..10_000, which in 0usize..3, h in 1usize..9, frac in 0.0..0.3f64,
        degree in 1usize..3, contract in any::<bool>(),
    ) {
        let p = preset(["paper", "paper-hard", "team"][which], h);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mut lo, mut hi) = random_box(&p, &mut rng, frac);
        if contract && !BoxBound::new(&p).contract_unclamped(&mut lo, &mut hi) {
            return Ok(());
        }
        let tb = TaylorBound::new(&p).with_degree(degree).with_unclamped(true);
        let Some(lb) = tb.bound(&lo, &hi, None) else {
            return Ok(());
        };
        let below = unclamped_below(&p, &lo, &hi, lb, &mut rng, 60);
        prop_assert!(below.is_none(), "bound {lb} > J {below:?}");
    }
}

/// The checks above are not vacuous: a contraction that cuts a tenth of a
/// metre per second too deep is caught on random boxes, and the boxes hold
/// clamped and unclamped plans alike (so the reduction contracts them).
#[test]
fn wrong_contraction_is_detected() {
    let p = preset("paper", 5);
    let bb = BoxBound::new(&p);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut caught, mut contracted) = (0, 0);
    for _ in 0..40 {
        let (lo, hi) = random_box(&p, &mut rng, 0.6);
        let (mut clo, mut chi) = (lo.clone(), hi.clone());
        bb.contract_unclamped(&mut clo, &mut chi);
        contracted += (clo != lo || chi != hi) as usize;
        let too_deep = |a: &mut [f64], b: &mut [f64]| {
            let ok = bb.contract_unclamped(a, b);
            for i in (0..p.dim()).step_by(2) {
                if b[i] > a[i] + 0.2 {
                    b[i] -= 0.1;
                }
            }
            ok
        };
        caught += (contraction_violations(&p, &lo, &hi, &mut rng, 200, too_deep) > 0) as usize;
    }
    assert!(contracted >= 10, "contracted {contracted} of 40 boxes");
    assert!(caught >= 20, "caught on {caught} of 40 boxes");
}

/// The unclamped Taylor bound drops the clamp: on a box of clamped plans
/// only (the speed at its maximum, the next acceleration positive: a
/// plateau of `J`), its bound differs from the clamped model's, and the
/// contraction finds no unclamped plan in the box.
#[test]
fn unclamped_taylor_bound_drops_the_clamp() {
    let p = preset("paper", 4);
    let tb = TaylorBound::new(&p).with_degree(2);
    let free = TaylorBound::new(&p).with_degree(2).with_unclamped(true);
    // Full acceleration first: the speed reaches its maximum (10 + 5 = 15
    // m/s); the second step's acceleration in [1, 2] is clamped.
    let (mut lo, mut hi) = p.control_bounds();
    lo[0] = 4.99;
    hi[0] = 5.0;
    lo[2] = 1.0;
    hi[2] = 2.0;
    let (a, b) = (
        tb.bound(&lo, &hi, None).expect("bound"),
        free.bound(&lo, &hi, None).expect("bound"),
    );
    assert!(a != b, "the clamp makes no difference: {a} and {b}");
    let (mut clo, mut chi) = (lo.clone(), hi.clone());
    assert!(
        !BoxBound::new(&p).contract_unclamped(&mut clo, &mut chi),
        "a box of clamped plans only is not empty after contraction"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// With a threshold, the Taylor evaluation may stop early with the
    /// terms modelled so far and the first-order floors of the others:
    /// that bound too is at most `J` of every sampled plan.
    #[test]
    fn taylor_early_exit_holds_at_sampled_plans(
        seed in 0u64..10_000, which in 0usize..3, h in 1usize..9, frac in 0.0..0.1f64,
        below in 0.0..0.05f64,
    ) {
        let p = preset(["paper", "paper-hard", "team"][which], h);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (lo, hi) = random_box(&p, &mut rng, frac);
        let mut bb = BoxBound::new(&p);
        let mut terms = vec![0.0; bb.n_terms()];
        let first = bb.bound(&lo, &hi, None, &mut terms);
        let tb = TaylorBound::new(&p).with_degree(2).with_unclamped(true);
        let (mut clo, mut chi) = (lo.clone(), hi.clone());
        let threshold = first * (1.0 - below);
        let Some((lb, _, _)) = tb.bound_and_cut(&mut clo, &mut chi, Some(&terms), threshold) else {
            return Ok(());
        };
        let below = unclamped_below(&p, &lo, &hi, lb, &mut rng, 40);
        prop_assert!(below.is_none(), "bound {lb} > J {below:?}");
    }
}

/// The check above is not vacuous: with the threshold at the first-order
/// bound, the evaluation stops early on most boxes (its bound then differs
/// from the full model's, and reaches the threshold).
#[test]
fn taylor_early_exit_happens() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut early = 0;
    for case in 0..40 {
        let p = preset(["paper", "team"][case % 2], 4 + case % 3);
        let (lo, hi) = random_box(&p, &mut rng, 0.05);
        let mut bb = BoxBound::new(&p);
        let mut terms = vec![0.0; bb.n_terms()];
        let first = bb.bound(&lo, &hi, None, &mut terms);
        let tb = TaylorBound::new(&p).with_degree(2);
        let full = tb.bound(&lo, &hi, Some(&terms)).expect("bound");
        let (mut clo, mut chi) = (lo.clone(), hi.clone());
        let (lb, _, _) = tb
            .bound_and_cut(&mut clo, &mut chi, Some(&terms), first)
            .expect("bound");
        early += (lb != full && lb >= first) as usize;
    }
    assert!(early >= 20, "stopped early on {early} of 40 boxes");
}

/// The check above is not vacuous: on small boxes with a threshold a
/// quarter of the way from the bound to `J` at the centre, the cut removes
/// part of most boxes.
#[test]
fn taylor_cut_shrinks_small_boxes() {
    for degree in [1, 2] {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let mut shrunk = 0;
        for case in 0..50 {
            let p = preset(if case % 2 == 0 { "team" } else { "paper" }, 2 + case % 5);
            let (lo, hi) = random_box(&p, &mut rng, 0.02);
            let tb = TaylorBound::new(&p).with_degree(degree);
            let Some(lb) = tb.bound(&lo, &hi, None) else {
                continue;
            };
            let mid: Vec<f64> = lo.iter().zip(&hi).map(|(l, u)| 0.5 * (l + u)).collect();
            let jc = NboObjective::new(&p).value(&mid, Parametrization::Controls);
            let (mut clo, mut chi) = (lo.clone(), hi.clone());
            let (_, s, _) = tb
                .bound_and_cut(&mut clo, &mut chi, None, lb + 0.25 * (jc - lb))
                .expect("bound");
            shrunk += s as usize;
        }
        assert!(shrunk >= 25, "degree {degree}: shrank {shrunk} of 50 boxes");
    }
}

/// The check above is not vacuous: the Taylor bound is finite on most
/// small random boxes, and on boxes of a hundredth of the control box it is
/// closer to `J` than the first-order bound.
#[test]
fn taylor_bound_is_finite_and_tight_on_small_boxes() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut finite, mut tighter) = (0, 0);
    for case in 0..100 {
        let p = preset(if case % 2 == 0 { "team" } else { "paper" }, 2 + case % 6);
        let (blo, bhi) = p.control_bounds();
        let x = sample_in(&blo, &bhi, &mut rng, false);
        let lo: Vec<f64> = (0..p.dim())
            .map(|i| (x[i] - 0.005 * (bhi[i] - blo[i])).max(blo[i]))
            .collect();
        let hi: Vec<f64> = (0..p.dim())
            .map(|i| (x[i] + 0.005 * (bhi[i] - blo[i])).min(bhi[i]))
            .collect();
        let Some(t) = TaylorBound::new(&p).bound(&lo, &hi, None) else {
            continue;
        };
        finite += 1;
        let mut bb = BoxBound::new(&p);
        let mut terms = vec![0.0; bb.n_terms()];
        tighter += (t > bb.bound(&lo, &hi, None, &mut terms)) as usize;
    }
    assert!(finite >= 90, "finite on {finite} of 100 boxes");
    assert!(tighter >= 60, "tighter on {tighter} of {finite} boxes");
}

/// The check above is not vacuous for the quadratic models either: on
/// boxes of a twentieth of the control box they are finite and, on most,
/// tighter than the affine ones.
#[test]
fn quadratic_taylor_bound_is_tighter_than_affine_on_mid_size_boxes() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let (mut finite, mut tighter) = (0, 0);
    for case in 0..60 {
        let p = preset(["paper", "paper-hard", "team"][case % 3], 3 + case % 4);
        let (blo, bhi) = p.control_bounds();
        let x = sample_in(&blo, &bhi, &mut rng, false);
        let lo: Vec<f64> = (0..p.dim())
            .map(|i| (x[i] - 0.025 * (bhi[i] - blo[i])).max(blo[i]))
            .collect();
        let hi: Vec<f64> = (0..p.dim())
            .map(|i| (x[i] + 0.025 * (bhi[i] - blo[i])).min(bhi[i]))
            .collect();
        let one = TaylorBound::new(&p).bound(&lo, &hi, None);
        let Some(two) = TaylorBound::new(&p).with_degree(2).bound(&lo, &hi, None) else {
            continue;
        };
        finite += 1;
        tighter += one.is_none_or(|one| two > one) as usize;
    }
    assert!(finite >= 54, "finite on {finite} of 60 boxes");
    assert!(
        tighter >= 2 * finite / 3,
        "tighter on {tighter} of {finite} boxes"
    );
}

/// Without its remainders the Taylor bound exceeds `J` somewhere: the
/// sampled check above can fail.
#[test]
fn taylor_bound_without_remainders_is_detected() {
    for degree in [1, 2] {
        let p = preset("paper", 5);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut obj = NboObjective::new(&p);
        let tb = TaylorBound::new(&p)
            .with_degree(degree)
            .with_dropped_remainders();
        let mut caught = false;
        for _ in 0..200 {
            let (lo, hi) = random_box(&p, &mut rng, 0.2);
            let Some(lb) = tb.bound(&lo, &hi, None) else {
                continue;
            };
            for s in 0..20 {
                let x = sample_in(&lo, &hi, &mut rng, s % 2 == 0);
                if obj.value(&x, Parametrization::Controls) < lb {
                    caught = true;
                }
            }
        }
        assert!(
            caught,
            "a degree-{degree} Taylor bound without remainders went unnoticed"
        );
    }
}

/// The Taylor bound changes the search, not its answer, and it saves boxes.
#[test]
fn taylor_search_certifies_with_fewer_boxes() {
    let p = preset("paper", 4);
    let run = |taylor: bool| {
        solve(
            &p,
            &GlobalSettings {
                taylor,
                ..tight(1e-6)
            },
            None,
            None,
        )
        .expect("solve")
    };
    same_answer_with_fewer_boxes(&run(true), &run(false), "paper");
}

/// Both searches certified, each one's bound at most the other's
/// incumbent, and `with` expanded fewer boxes than `without`.
fn same_answer_with_fewer_boxes(with: &GlobalResult, without: &GlobalResult, label: &str) {
    assert_eq!(with.status, GlobalStatus::Optimal, "{label}");
    assert_eq!(without.status, GlobalStatus::Optimal, "{label}");
    assert!(
        with.lower_bound <= without.objective && without.lower_bound <= with.objective,
        "{label}"
    );
    assert!(
        with.stats.nodes_expanded < without.stats.nodes_expanded,
        "{label}: {} vs {}",
        with.stats.nodes_expanded,
        without.stats.nodes_expanded
    );
}

/// The re-cut changes the search, not its answer: on `paper` and
/// `paper-hard` at H = 4, with and without it, the certified bounds agree
/// with each other's incumbents within the gap, and re-cutting every cut
/// box (any depth) certifies with fewer boxes.
#[test]
fn taylor_recut_certifies_with_fewer_boxes() {
    for name in ["paper", "paper-hard"] {
        let p = preset(name, 4);
        let run = |recut: usize| {
            solve(
                &p,
                &GlobalSettings {
                    taylor_recut: recut,
                    taylor_recut_depth: 0.0,
                    ..tight(1e-6)
                },
                None,
                None,
            )
            .expect("solve")
        };
        same_answer_with_fewer_boxes(&run(3), &run(0), name);
    }
}

#[test]
fn log_shrink_measures_the_cut() {
    let before = [2.0, 1.0, 0.0];
    assert_eq!(
        super::log_shrink(&before, &[0.0, 0.0, 5.0], &[2.0, 1.0, 5.0]),
        0.0
    );
    let s = super::log_shrink(&before, &[0.5, 0.0, 5.0], &[1.0, 0.25, 5.0]);
    assert!((s - (4.0f64.ln() + 4.0f64.ln())).abs() < 1e-12, "{s}");
    assert_eq!(
        super::log_shrink(&before, &[0.5, 0.5, 5.0], &[0.5, 1.0, 5.0]),
        f64::INFINITY
    );
}

/// `team` with a third UAV: the Taylor model's updates run once per UAV,
/// with the posterior lowered between them.
fn three_uavs(h: usize) -> Problem {
    let text = format!(
        "{}\n[[uav]]\nx = 100.0\ny = -50.0\nspeed = 11.0\nheading_deg = 90.0\naltitude = 55.0\n\
         speed_min = 5.0\nspeed_max = 16.0\naccel_max = 4.0\nbank_max_deg = 10.0\n",
        include_str!("../../scenario/presets/team.toml")
    );
    Scenario::from_toml_str(&text)
        .expect("scenario")
        .with_horizon(h)
        .expect("horizon")
        .problem
}

/// With three UAVs the Taylor bound (both degrees, with and without the
/// clamp reduction's model) is at most `J` at every sampled plan of random
/// boxes, and on a box that is a single plan it is `J` itself to 1e-9: the
/// per-UAV updates fuse every measurement once. (Whether the sampled
/// check can fail is shown on `paper`, where `J` curves down:
/// `taylor_bound_without_remainders_is_detected`.)
#[test]
fn taylor_bound_with_three_uavs_is_sound_and_exact_at_a_point() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for case in 0..60 {
        let p = three_uavs(2 + case % 4);
        assert_eq!(p.uavs.len(), 3);
        let mut obj = NboObjective::new(&p);
        let degree = 1 + case % 2;
        let unclamped = case % 3 == 0;
        let tb = TaylorBound::new(&p)
            .with_degree(degree)
            .with_unclamped(unclamped);
        let (lo, hi) = random_box(&p, &mut rng, 0.25);
        if let Some(lb) = tb.bound(&lo, &hi, None) {
            if unclamped {
                // The unclamped model holds for the unclamped plans.
                let below = unclamped_below(&p, &lo, &hi, lb, &mut rng, 40);
                assert!(below.is_none(), "case {case}: bound {lb} > J {below:?}");
            } else {
                for s in 0..40 {
                    let x = sample_in(&lo, &hi, &mut rng, s % 4 == 0);
                    let j = obj.value(&x, Parametrization::Controls);
                    assert!(lb <= j, "case {case}: bound {lb} > J {j}");
                }
            }
        }
        // A single plan.
        let x = sample_in(&lo, &hi, &mut rng, false);
        let j = obj.value(&x, Parametrization::Controls);
        if let Some(lb) = TaylorBound::new(&p).with_degree(degree).bound(&x, &x, None) {
            assert!(
                lb <= j && lb >= j - 1e-9 * j,
                "case {case}: point bound {lb}, J {j}"
            );
        }
    }
}

// ------------------------------------------------------------ certificates

/// A one-target scenario with every UAV of `uavs` (`(x, y, speed,
/// heading_deg)`), the given step, limits and sensor, and no `[discrete]`
/// section.
#[allow(clippy::too_many_arguments)]
fn odd_scenario(
    dt: f64,
    h: usize,
    gravity: f64,
    uavs: &[(f64, f64, f64, f64)],
    speed_limits: (f64, f64),
    accel_max: f64,
    bank_max_deg: f64,
    altitude: f64,
    sensor: Option<(f64, f64, f64)>,
    target: (f64, f64),
) -> Problem {
    let mut text = format!(
        "name = \"odd\"\ndt = {dt:e}\nhorizon = {h}\ngravity = {gravity:e}\n\n\
         [objective]\nkind = \"trace\"\n"
    );
    for &(x, y, speed, heading) in uavs {
        text += &format!(
            "\n[[uav]]\nx = {x:e}\ny = {y:e}\nspeed = {speed:e}\nheading_deg = {heading:e}\n\
             altitude = {altitude:e}\nspeed_min = {:e}\nspeed_max = {:e}\n\
             accel_max = {accel_max:e}\nbank_max_deg = {bank_max_deg:e}\n",
            speed_limits.0, speed_limits.1
        );
        if let Some((rn, bn, fl)) = sensor {
            text += &format!(
                "[uav.sensor]\nrange_noise = {rn:e}\nbearing_noise = {bn:e}\nfloor = {fl:e}\n"
            );
        }
    }
    text += &format!(
        "\n[[target]]\nx = {:e}\ny = {:e}\nvx = 1.0\nvy = 0.5\nprocess_noise = 0.5\n\
         pos_std = 10.0\nvel_std = 2.0\n",
        target.0, target.1
    );
    Scenario::from_toml_str(&text)
        .unwrap_or_else(|e| panic!("scenario: {e}\n{text}"))
        .problem
}

/// What every global result must satisfy, whatever its status: `optimal`
/// only with the gap target met, the bound at most the incumbent's exact
/// `J` and at most `J` of every sampled plan of the box.
fn assert_honest(p: &Problem, r: &GlobalResult, target: f64, rng: &mut ChaCha8Rng, label: &str) {
    let mut obj = NboObjective::new(p);
    assert_eq!(
        r.objective,
        obj.value(&r.x, Parametrization::Controls),
        "{label}"
    );
    assert!(r.lower_bound <= r.objective, "{label}: bound above J");
    assert_eq!(r.gap, relative_gap(r.objective, r.lower_bound), "{label}");
    if r.status == GlobalStatus::Optimal {
        assert!(
            r.gap <= target,
            "{label}: status optimal with gap {} above the target {target}",
            r.gap
        );
    }
    let (lo, hi) = p.control_bounds();
    for s in 0..16 {
        let x = sample_in(&lo, &hi, rng, s % 2 == 0);
        let j = obj.value(&x, Parametrization::Controls);
        assert!(
            r.lower_bound <= j,
            "{label}: bound {} > J {j}",
            r.lower_bound
        );
    }
}

/// The reported case: dt = 1 ms, banks of at most 0.001°, accelerations of
/// at most 1e-6 m/s² and a sensor whose range noise is 1e4 times its
/// bearing noise. Every box is below the bound's resolution after a few
/// splits, and the anisotropic information is bounded isotropically, so
/// the bound stays 93 % below `J`: the search runs out of boxes and must
/// say so instead of `optimal`.
#[test]
fn no_box_left_to_split_is_not_optimal() {
    let p = odd_scenario(
        1e-3,
        4,
        9.81,
        &[(0.0, 0.0, 10.0, 0.0)],
        (5.0, 15.0),
        1e-6,
        1e-3,
        50.0,
        Some((1.0, 1e-4, 1e-6)),
        (40.0, 40.0),
    );
    let r = solve(&p, &GlobalSettings::default(), None, None).expect("solve");
    assert_eq!(r.status, GlobalStatus::ResolutionLimit, "gap {}", r.gap);
    assert_eq!(r.status.name(), "resolution_limit");
    assert_eq!(r.status.solve_status(), crate::SolveStatus::ResolutionLimit);
    assert!(r.gap > 0.5, "gap {}", r.gap);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    assert_honest(&p, &r, 1e-4, &mut rng, "reported case");
    // The planner reports the same status.
    let mut planner = GlobalPlanner::default();
    let out = crate::outcome::Planner::plan(&mut planner, &p, None).expect("plan");
    assert_eq!(out.status, crate::SolveStatus::ResolutionLimit);
}

/// Odd scenarios (tiny and huge steps, tiny control bounds, anisotropic
/// sensors, several UAVs, strong gravity): whatever the search ends with,
/// `optimal` comes only with the gap target met, and the bound holds.
#[test]
fn optimal_only_within_the_gap_target_on_odd_scenarios() {
    let mut rng = ChaCha8Rng::seed_from_u64(27);
    let mut statuses = std::collections::BTreeMap::new();
    for case in 0..36 {
        let dt = [1e-3, 1e-2, 0.5, 1.0, 20.0, 300.0][case % 6];
        let bank = [1e-3, 0.5, 5.0, 40.0][(case / 6) % 4];
        let accel = [1e-6, 0.1, 5.0][case % 3];
        let nu = 1 + case % 3;
        let uavs: Vec<(f64, f64, f64, f64)> = (0..nu)
            .map(|_| {
                (
                    rng.random_range(-100.0..100.0),
                    rng.random_range(-100.0..100.0),
                    rng.random_range(5.0..15.0),
                    rng.random_range(-180.0..180.0),
                )
            })
            .collect();
        let sensor = match case % 4 {
            0 => None,
            1 => Some((1.0, 1e-4, 1e-6)),
            2 => Some((1e-4, 0.5, 1e-3)),
            _ => Some((0.1, 0.0314, 1e-6)),
        };
        let h = 2 + case % 3;
        let gravity = if case % 5 == 4 { 500.0 } else { 9.81 };
        let target = (rng.random_range(-80.0..80.0), rng.random_range(-80.0..80.0));
        let p = odd_scenario(
            dt,
            h,
            gravity,
            &uavs,
            (5.0, 15.0),
            accel,
            bank,
            rng.random_range(10.0..80.0),
            sensor,
            target,
        );
        let target_gap = [1e-4, 1e-6, 1e-2][case % 3];
        let settings = GlobalSettings {
            gap: target_gap,
            max_nodes: Some(3000),
            root_starts: 3,
            threads: 1,
            ..Default::default()
        };
        let r = solve(&p, &settings, None, None).expect("solve");
        let label = format!("case {case} (dt {dt}, bank {bank}°, accel {accel}, {nu} UAVs, H {h})");
        assert_honest(&p, &r, target_gap, &mut rng, &label);
        *statuses.entry(r.status.name()).or_insert(0) += 1;
    }
    // The cases reach more than one ending (the check is not vacuous).
    assert!(statuses.contains_key("optimal"), "{statuses:?}");
    assert!(statuses.len() >= 2, "{statuses:?}");
}

/// Heading increments of about 1e6 rad per step (strong gravity, long
/// steps, banks near the 89.99° limit): the rounding of the headings grows
/// with their magnitude, and the first-order bound of a box that is a
/// single plan must stay at most that plan's `J`.
#[test]
fn point_box_bound_holds_with_huge_heading_increments() {
    let mut rng = ChaCha8Rng::seed_from_u64(1_000_000);
    for case in 0..48 {
        let dt = [1.0, 10.0, 100.0, 1000.0][case % 4];
        let gravity = [9.81, 1000.0][(case / 4) % 2];
        let tan_max = 89.99f64.to_radians().tan();
        // The speed at which a full bank turns by 1e6 rad in one step.
        let speed = (gravity * dt * tan_max / 1e6).clamp(2e-3, 4e3);
        let h = [8, 60, 200][case % 3];
        let spread = speed * dt;
        // Near the origin (case 0 mod 4): margins relative to the position
        // are smallest there.
        let off = if case % 4 == 0 { 0.0 } else { 2.0 };
        let uavs: Vec<(f64, f64, f64, f64)> = (0..1 + case % 2)
            .map(|_| {
                (
                    rng.random_range(-1.0..1.0) * off * spread,
                    rng.random_range(-1.0..1.0) * off * spread,
                    speed,
                    rng.random_range(-1e6..1e6),
                )
            })
            .collect();
        let p = odd_scenario(
            dt,
            h,
            gravity,
            &uavs,
            (0.5 * speed, 2.0 * speed),
            0.1 * speed / dt,
            89.99,
            rng.random_range(0.01..2.0) * spread,
            // A small floor: the noise scales with the range, so `J` is as
            // sensitive to the positions as it can be.
            Some((0.1, 0.0314, 1e-9 * spread)),
            (
                rng.random_range(-1.0..1.0) * spread,
                rng.random_range(-1.0..1.0) * spread,
            ),
        );
        let mut obj = NboObjective::new(&p);
        let mut bb = BoxBound::new(&p);
        let mut terms = vec![0.0; bb.n_terms()];
        let (lo, hi) = p.control_bounds();
        for s in 0..8 {
            // Banks at or near the limits, accelerations anywhere.
            let mut x = sample_in(&lo, &hi, &mut rng, s % 2 == 0);
            // Every other plan turns one way at full bank (the heading
            // grows by H · 1e6 rad).
            let full = s % 4 < 2;
            for k in (1..x.len()).step_by(2) {
                if full {
                    x[k] = hi[k];
                } else if rng.random_bool(0.7) {
                    x[k] = if rng.random_bool(0.5) { lo[k] } else { hi[k] };
                }
            }
            let j = obj.value(&x, Parametrization::Controls);
            let lb = bb.bound(&x, &x, None, &mut terms);
            assert!(
                lb <= j,
                "case {case} plan {s}: bound {lb} > J {j} ({:e} relative)",
                (lb - j) / j
            );
        }
    }
}
