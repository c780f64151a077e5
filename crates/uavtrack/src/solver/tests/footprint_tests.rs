//! The continuous solvers with sensing footprints (spec §10): the smoothed
//! coverage steers the solve, and the plans returned are scored by the
//! exact J.

use super::solver_tests::problem;
use crate::model::Control;
use crate::objective::{NboObjective, Parametrization};
use crate::plan::Plan;
use crate::problem::Problem;
use crate::solver::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `p` with footprints `(max_range m, fov deg, fov_center deg)` per UAV.
fn with_footprints(mut p: Problem, feet: &[(f64, f64, f64)]) -> Problem {
    for (u, &(range, fov, center)) in p.uavs.iter_mut().zip(feet) {
        u.sensor.footprint.max_range = range;
        u.sensor.footprint.fov = fov.to_radians();
        u.sensor.footprint.fov_center = center.to_radians();
        u.sensor.detection_probability = 0.9;
    }
    p
}

/// The footprint scenarios: "paper" with a forward sector of ±30° and a
/// 70 m range (the target starts 45° to the left, outside it: the UAV has
/// to turn to see it), and "team" with that sector on the first UAV and a
/// left-looking 90° sector of 130 m on the second.
fn scenarios() -> Vec<(&'static str, Problem)> {
    vec![
        (
            "paper",
            with_footprints(problem("paper"), &[(70.0, 60.0, 0.0)]),
        ),
        (
            "team",
            with_footprints(problem("team"), &[(70.0, 60.0, 0.0), (130.0, 90.0, 90.0)]),
        ),
    ]
}

/// The smallest exact J of `n` plans with every control drawn uniformly
/// from the control box (all feasible: no no-fly disc, no separation).
fn best_random(p: &Problem, n: usize, seed: u64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut obj = NboObjective::new(p);
    let mut best = f64::INFINITY;
    for _ in 0..n {
        let plan = Plan {
            controls: p
                .uavs
                .iter()
                .map(|u| {
                    (0..p.horizon)
                        .map(|_| Control {
                            accel: rng.random_range(-u.limits.accel_max..=u.limits.accel_max),
                            bank: rng.random_range(-u.limits.bank_max..=u.limits.bank_max),
                        })
                        .collect()
                })
                .collect(),
        };
        plan.validate(p).unwrap();
        best = best.min(obj.value(&plan.to_flat(), Parametrization::Controls));
    }
    best
}

/// The result's objective is the exact J of its plan, and the plan is
/// within the control box.
fn check_exact(p: &Problem, r: &LocalResult) {
    let plan = Plan::from_flat(&r.x, p.uavs.len());
    plan.validate(p).unwrap();
    let mut obj = NboObjective::new(p);
    assert_eq!(r.objective, obj.value(&r.x, Parametrization::Controls));
    assert!(r.feasible());
}

/// The local solver (from the zero plan) and the multi-start reach at
/// least the best of 200 random plans' exact J on the footprint scenarios,
/// and report the exact J of their plans.
#[test]
fn continuous_solvers_with_footprints_beat_random_plans() {
    for (name, p) in scenarios() {
        let random = best_random(&p, 200, 26);
        let mut s = LocalSolver::new(&p, LocalSettings::default());
        assert!(s.has_coverage_edges());
        let local = s.solve(&vec![0.0; p.dim()]);
        check_exact(&p, &local);
        assert!(
            local.objective <= random,
            "{name}: local {} vs best random {random}",
            local.objective
        );
        let ms = multistart(&p, &MultistartSettings::default(), None);
        for st in &ms.starts {
            check_exact(&p, &st.result);
        }
        let best = ms.best_result();
        assert!(
            best.objective <= random && best.objective <= local.objective * (1.0 + 1e-9),
            "{name}: multistart {} vs best random {random}, local {}",
            best.objective,
            local.objective
        );
    }
}

/// On the footprint scenarios the smoothed coverage finds a plan at least
/// as good as the exact coverage alone (whose gradient does not see the
/// footprint's edges), and strictly better on "paper", where the target
/// starts outside the sector.
#[test]
fn smoothed_footprints_help_the_local_solver() {
    for (name, p) in scenarios() {
        let exact = LocalSettings {
            smoothing_stages: 0,
            ..Default::default()
        };
        let x0 = vec![0.0; p.dim()];
        let r_exact = LocalSolver::new(&p, exact).solve(&x0);
        let r_smooth = LocalSolver::new(&p, LocalSettings::default()).solve(&x0);
        check_exact(&p, &r_exact);
        check_exact(&p, &r_smooth);
        let strict = if name == "paper" { 1e-3 } else { 0.0 };
        assert!(
            r_smooth.objective <= r_exact.objective * (1.0 - strict),
            "{name}: smoothed {} vs exact {}",
            r_smooth.objective,
            r_exact.objective
        );
    }
}
