//! Local and multi-start solvers through their public API.

use crate::objective::{NboObjective, Parametrization};
use crate::outcome::SolveStatus;
use crate::plan::Plan;
use crate::planner::{PlannerSettings, SolverStats};
use crate::problem::Problem;
use crate::scenario::Scenario;
use crate::solver::projection::SpeedsSet;
use crate::solver::*;
use std::time::Duration;

/// A distant target ahead: the optimum accelerates at `a_max` and then flies
/// at `V_max`, where the speed clamp binds.
pub(crate) const CHASE: &str = r#"
name = "chase"
dt = 1.0
horizon = 10
[objective]
kind = "trace"
[[uav]]
x = 0.0
y = 0.0
speed = 8.0
heading_deg = 0.0
altitude = 50.0
speed_min = 5.0
speed_max = 12.0
accel_max = 2.0
bank_max_deg = 10.0
[[target]]
x = 400.0
y = 30.0
vx = 6.0
vy = 0.0
process_noise = 0.5
pos_std = 10.0
vel_std = 2.0
"#;

/// A target behind a fast UAV: the optimum brakes to `V_min` (the lower
/// clamp binds) and turns.
const BRAKE: &str = r#"
name = "brake"
dt = 1.0
horizon = 8
[objective]
kind = "position"
[[uav]]
x = 0.0
y = 0.0
speed = 14.0
heading_deg = 0.0
altitude = 40.0
speed_min = 6.0
speed_max = 15.0
accel_max = 4.0
bank_max_deg = 25.0
[[target]]
x = 30.0
y = 5.0
vx = 0.0
vy = 0.0
process_noise = 0.2
pos_std = 8.0
vel_std = 1.0
"#;

/// Two multi-start runs of one problem and settings (on different thread
/// counts) are the same start by start: index, initial plan, final plan,
/// objective bits, iterations, evaluations and status, and the same best.
pub(crate) fn assert_same_starts(a: &MultistartResult, b: &MultistartResult, what: &str) {
    assert_eq!(a.best, b.best, "{what}");
    assert_eq!(a.starts.len(), b.starts.len(), "{what}");
    for (sa, sb) in a.starts.iter().zip(&b.starts) {
        assert_eq!(sa.index, sb.index, "{what}");
        assert_eq!(sa.initial, sb.initial, "{what}");
        assert_eq!(sa.result.x, sb.result.x, "{what}");
        assert_eq!(
            sa.result.objective.to_bits(),
            sb.result.objective.to_bits(),
            "{what}"
        );
        assert_eq!(sa.result.iterations, sb.result.iterations, "{what}");
        assert_eq!(sa.result.evaluations, sb.result.evaluations, "{what}");
        assert_eq!(sa.result.status, sb.result.status, "{what}");
    }
}

pub(crate) fn problem(name: &str) -> Problem {
    match name {
        "chase" => Scenario::from_toml_str(CHASE).unwrap().problem,
        "brake" => Scenario::from_toml_str(BRAKE).unwrap().problem,
        p => Scenario::preset(p).unwrap().problem,
    }
}

fn settings(algorithm: Algorithm) -> LocalSettings {
    LocalSettings {
        algorithm,
        ..Default::default()
    }
}

/// Speeds flown by the clamped model under controls `x` (UAV 0).
fn speeds(p: &Problem, x: &[f64]) -> Vec<f64> {
    let mut obj = NboObjective::new(p);
    obj.value(x, Parametrization::Controls);
    obj.trajectory(0).iter().map(|s| s.speed).collect()
}

/// Independent local-optimality check: no small feasible perturbation (in
/// the speeds formulation, projected onto the tube) decreases `J`.
fn assert_local_minimum(p: &Problem, x: &[f64]) {
    let mut obj = NboObjective::new(p);
    let n = p.dim();
    let mut z = vec![0.0; n];
    obj.controls_to_speeds(x, &mut z);
    let f0 = obj.value(&z, Parametrization::Speeds);
    let set = SpeedsSet::new(p);
    let mut rng = 0x2545f4914f6cdd1du64;
    for step in [1e-3, 1e-4] {
        for _ in 0..200 {
            let mut y = z.clone();
            for (i, v) in y.iter_mut().enumerate() {
                rng ^= rng << 13;
                rng ^= rng >> 7;
                rng ^= rng << 17;
                let u = (rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                // Banks in rad vary less than speeds in m/s.
                *v += 2.0 * u * step * if i % 2 == 1 { 0.05 } else { 1.0 };
            }
            projection::FeasibleSet::project(&set, &mut y);
            let f = obj.value(&y, Parametrization::Speeds);
            assert!(
                f >= f0 - 1e-9 * f0.abs(),
                "J decreased from {f0} to {f} at step {step}"
            );
        }
    }
}

fn check_result(p: &Problem, r: &LocalResult) {
    // Valid plan, objective = J of the returned controls.
    let plan = Plan::from_flat(&r.x, p.uavs.len());
    plan.validate(p).unwrap();
    let mut obj = NboObjective::new(p);
    assert_eq!(r.objective, obj.value(&r.x, Parametrization::Controls));
    assert!(r.evaluations >= r.iterations);
}

#[test]
fn both_algorithms_converge_from_zero_on_every_scenario() {
    for name in ["paper", "team", "chase", "brake"] {
        let p = problem(name);
        for alg in [Algorithm::Panoc, Algorithm::Pqn] {
            let mut solver = LocalSolver::new(&p, settings(alg));
            let r = solver.solve(&vec![0.0; p.dim()]);
            assert_eq!(r.status, SolveStatus::Converged, "{name} {alg}: {r:?}");
            // PANOC stops on its own residual (documented): allow a small
            // multiple of the tolerance.
            let tol = if alg == Algorithm::Panoc { 2e-7 } else { 1e-8 };
            assert!(
                r.stationarity <= tol,
                "{name} {alg}: stationarity {}",
                r.stationarity
            );
            check_result(&p, &r);
            assert_local_minimum(&p, &r.x);
        }
    }
}

#[test]
fn the_clamp_binds_at_the_optimum_of_chase_and_brake() {
    let p = problem("chase");
    let lim = p.uavs[0].limits;
    for alg in [Algorithm::Panoc, Algorithm::Pqn] {
        let r = LocalSolver::new(&p, settings(alg)).solve(&vec![0.0; p.dim()]);
        let v = speeds(&p, &r.x);
        // Climb at a_max, then stay at V_max (the last speed does not enter J).
        assert!(
            (v[1] - 10.0).abs() < 1e-9 && (v[2] - 12.0).abs() < 1e-9,
            "{alg}: {v:?}"
        );
        for (k, s) in v.iter().enumerate().take(p.horizon).skip(2) {
            assert!((s - lim.speed_max).abs() < 1e-9, "{alg}: V_{k} = {s}");
        }
    }
    let p = problem("brake");
    let lim = p.uavs[0].limits;
    for alg in [Algorithm::Panoc, Algorithm::Pqn] {
        let r = LocalSolver::new(&p, settings(alg)).solve(&vec![0.0; p.dim()]);
        let v = speeds(&p, &r.x);
        assert!(
            v.iter().any(|s| (s - lim.speed_min).abs() < 1e-9),
            "{alg}: V_min never reached: {v:?}"
        );
    }
}

#[test]
fn algorithms_reach_the_same_best_value_on_paper() {
    let p = problem("paper");
    let mut bests = Vec::new();
    for alg in [Algorithm::Panoc, Algorithm::Pqn] {
        let ms = MultistartSettings {
            local: settings(alg),
            starts: 10,
            seed: 1,
            threads: 0,
            time_limit: None,
            polished_starts: 2,
            warm_polished_starts: 0,
            refined_starts: 3,
            screen_iter: None,
        };
        let res = multistart(&p, &ms, None);
        bests.push(res.best_result().objective);
    }
    assert!((bests[0] - bests[1]).abs() <= 1e-9 * bests[0], "{bests:?}");
    // Reference: the best of 10 IPOPT runs (exact Hessian, speeds
    // formulation) on this preset is 214.542082.
    assert!(
        bests[1] <= 214.542083 && bests[1] >= 214.542081,
        "{bests:?}"
    );
}

#[test]
fn multistart_is_bit_identical_with_one_and_two_threads() {
    let p = problem("team");
    let ms = MultistartSettings {
        starts: 6,
        seed: 42,
        ..Default::default()
    };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| multistart(&p, &ms, None))
    };
    let (a, b) = (run(1), run(2));
    assert_same_starts(&a, &b, "1 vs 2 threads");
    // The settings' own pool gives the same answer.
    let c = multistart(
        &p,
        &MultistartSettings {
            threads: 2,
            ..ms.clone()
        },
        None,
    );
    assert_eq!(c.best_result().x, a.best_result().x);
}

#[test]
fn multistart_best_is_no_worse_than_any_start() {
    let p = problem("paper");
    let first: Vec<f64> = (0..p.dim())
        .map(|i| if i % 2 == 1 { -0.05 } else { 1.0 })
        .collect();
    let ms = MultistartSettings {
        starts: 8,
        seed: 3,
        ..Default::default()
    };
    let res = multistart(&p, &ms, Some(&first));
    assert_eq!(res.starts.len(), 8);
    assert_eq!(res.starts[0].initial, first);
    let best = res.best_result().objective;
    for (i, s) in res.starts.iter().enumerate() {
        assert!(best <= s.result.objective);
        if s.result.objective == best {
            assert!(res.best <= i, "ties go to the lowest index");
        }
        check_result(&p, &s.result);
        // Random starts lie in the box.
        Plan::from_flat(&s.initial, 1).validate(&p).unwrap();
    }
    // Start 0 is the given plan: a local solve from it gives its result.
    let r0 = LocalSolver::new(&p, LocalSettings::default()).solve(&first);
    assert_eq!(r0.x, res.starts[0].result.x);
    // Without a plan, start 0 is the all-zero plan; the other starts only
    // depend on the seed.
    let res2 = multistart(&p, &ms, None);
    assert!(res2.starts[0].initial.iter().all(|v| *v == 0.0));
    assert_eq!(res2.starts[1].initial, res.starts[1].initial);
    let other = multistart(
        &p,
        &MultistartSettings {
            seed: 4,
            ..ms.clone()
        },
        None,
    );
    assert_ne!(other.starts[1].initial, res.starts[1].initial);
}

#[test]
fn workspace_reuse_does_not_change_results() {
    let p = problem("team");
    // A short iteration budget keeps the (slow) box baseline cheap; results
    // must still be identical.
    let starts = start_points(
        &p,
        &MultistartSettings {
            starts: 3,
            seed: 9,
            ..Default::default()
        },
        None,
    );
    for alg in Algorithm::ALL {
        let s = LocalSettings {
            max_iter: 60,
            ..settings(*alg)
        };
        let fresh = |x0: &[f64]| LocalSolver::new(&p, s.clone()).solve(x0);
        let mut reused = LocalSolver::new(&p, s.clone());
        let _ = reused.solve(&starts[1]);
        let _ = reused.solve(&starts[2]);
        let a = reused.solve(&starts[0]);
        let b = fresh(&starts[0]);
        assert_eq!(a.x, b.x, "{alg}");
        assert_eq!(a.iterations, b.iterations, "{alg}");
        assert_eq!(a.evaluations, b.evaluations, "{alg}");
    }
}

#[test]
fn box_baseline_returns_valid_plans_and_is_not_better_than_the_speeds_formulation() {
    let p = problem("paper");
    let starts = start_points(&p, &MultistartSettings::default(), None);
    let mut boxed = LocalSolver::new(&p, settings(Algorithm::Box));
    let best_box = starts
        .iter()
        .map(|x0| {
            let r = boxed.solve(x0);
            check_result(&p, &r);
            r.objective
        })
        .fold(f64::INFINITY, f64::min);
    let best = multistart(&p, &MultistartSettings::default(), None)
        .best_result()
        .objective;
    assert!(best <= best_box + 1e-9, "{best} vs box {best_box}");
}

#[test]
fn limits_and_bad_starts_are_statuses_not_panics() {
    let p = problem("paper");
    let n = p.dim();
    for alg in Algorithm::ALL {
        // Iteration limit.
        let r = LocalSolver::new(
            &p,
            LocalSettings {
                max_iter: 2,
                ..settings(*alg)
            },
        )
        .solve(&vec![0.0; n]);
        assert_eq!(r.status, SolveStatus::IterationLimit, "{alg}");
        check_result(&p, &r);
        // Time limit.
        let r = LocalSolver::new(
            &p,
            LocalSettings {
                time_limit: Some(Duration::from_nanos(1)),
                ..settings(*alg)
            },
        )
        .solve(&vec![0.0; n]);
        assert_eq!(r.status, SolveStatus::TimeLimit, "{alg}");
        check_result(&p, &r);
        // Non-finite and out-of-box starts are clamped into the box.
        let mut x0 = vec![f64::NAN; n];
        x0[0] = 1e9;
        x0[1] = -1e9;
        let r = LocalSolver::new(&p, settings(*alg)).solve(&x0);
        check_result(&p, &r);
        assert!(r.objective.is_finite());
    }
}

#[test]
fn settings_are_validated() {
    assert!(LocalSettings::default().validate().is_ok());
    let bad = [
        LocalSettings {
            tolerance: 0.0,
            ..Default::default()
        },
        LocalSettings {
            tolerance: f64::NAN,
            ..Default::default()
        },
        LocalSettings {
            max_iter: 0,
            ..Default::default()
        },
        LocalSettings {
            lbfgs_memory: 0,
            ..Default::default()
        },
        LocalSettings {
            time_limit: Some(Duration::ZERO),
            ..Default::default()
        },
        LocalSettings {
            occlusion_smoothing: 0.0,
            ..Default::default()
        },
        LocalSettings {
            smoothing_stages: MAX_SMOOTHING_STAGES + 1,
            ..Default::default()
        },
        LocalSettings {
            constraint_margin: -1.0,
            ..Default::default()
        },
        LocalSettings {
            penalty_initial: f64::INFINITY,
            ..Default::default()
        },
        LocalSettings {
            polish_iter: 0,
            ..Default::default()
        },
        LocalSettings {
            max_stages: 0,
            ..Default::default()
        },
        LocalSettings {
            stage_iter: 0,
            ..Default::default()
        },
    ];
    let keys = [
        "tolerance",
        "tolerance",
        "max_iter",
        "lbfgs_memory",
        "time_limit",
        "occlusion_smoothing",
        "smoothing_stages",
        "constraint_margin",
        "penalty_initial",
        "polish_iter",
        "max_stages",
        "stage_iter",
    ];
    for (s, key) in bad.iter().zip(keys) {
        assert_eq!(s.validate().unwrap_err().key, key);
        assert!(LocalSolver::try_new(&problem("paper"), s.clone()).is_err());
    }
    let ms = MultistartSettings {
        starts: 0,
        ..Default::default()
    };
    assert_eq!(ms.validate().unwrap_err().key, "starts");
    let ms = MultistartSettings {
        screen_iter: Some(0),
        ..Default::default()
    };
    assert_eq!(ms.validate().unwrap_err().key, "screen_iter");
    let mut planner: Box<dyn crate::Planner> = Box::new(MultistartPlanner::new(ms));
    let e = planner.plan(&problem("paper"), None).unwrap_err();
    assert!(e.to_string().contains("screen_iter"), "{e}");
    for ok in [None, Some(1), Some(1000)] {
        let ms = MultistartSettings {
            screen_iter: ok,
            ..Default::default()
        };
        assert!(ms.validate().is_ok(), "{ok:?}");
    }
    // Names round-trip; unknown names are input errors naming the key.
    for a in Algorithm::ALL {
        assert_eq!(a.name().parse::<Algorithm>().unwrap(), *a);
    }
    let e = "fmincon".parse::<Algorithm>().unwrap_err();
    assert_eq!(e.key, "algorithm");
    assert!(e.message.contains("panoc") && e.message.contains("pqn"));
}

#[test]
fn planners_report_plans_and_per_start_details() {
    let p = problem("paper");
    let cfg = PlannerSettings::default_for("multistart")
        .unwrap()
        .with_algorithm(Algorithm::Pqn)
        .with_starts(4)
        .with_seed(5);
    let mut planner = cfg.build().unwrap();
    assert_eq!(planner.name(), "multistart");
    let out = planner.plan(&p, None).unwrap();
    out.plan.validate(&p).unwrap();
    let mut obj = NboObjective::new(&p);
    assert_eq!(
        out.objective,
        obj.value(&out.plan.to_flat(), Parametrization::Controls)
    );
    let SolverStats::Multistart(ms) = &out.stats else {
        panic!("multistart statistics")
    };
    let starts = &ms.records;
    assert_eq!(starts.len(), 4);
    assert_eq!((ms.starts_requested, ms.starts_run, ms.seed), (4, 4, 5));
    let best = ms.best_start;
    assert_eq!(starts[best].objective, out.objective);
    assert_eq!(
        ms.iterations,
        starts.iter().map(|s| s.iterations as u64).sum::<u64>()
    );
    for (i, s) in starts.iter().enumerate() {
        assert_eq!(s.index, i);
        assert!(s.objective.is_finite() && s.evaluations >= s.iterations);
        s.initial.validate(&p).unwrap();
    }
    assert_eq!(ms.local.algorithm, Algorithm::Pqn);
    // The same planner again (its workspace reused) gives the same answer.
    let again = planner.plan(&p, None).unwrap();
    assert_eq!(again.plan, out.plan);
    assert_eq!(again.objective, out.objective);

    // The local planner starts from the warm plan.
    let mut local = PlannerSettings::default_for("local")
        .unwrap()
        .with_algorithm(Algorithm::Panoc)
        .build()
        .unwrap();
    let warm = starts[2].initial.clone();
    let out = local.plan(&p, Some(&warm)).unwrap();
    let SolverStats::Local(ls) = &out.stats else {
        panic!("local statistics")
    };
    assert_eq!(ls.algorithm, Algorithm::Panoc);
    let direct = LocalSolver::new(&p, settings(Algorithm::Panoc)).solve(&warm.to_flat());
    assert_eq!(out.plan.to_flat(), direct.x);
    // A warm plan of the wrong shape is bad input.
    let wrong = Plan::zeros(&problem("team"));
    assert!(local.plan(&p, Some(&wrong)).is_err());
    // A problem of another shape rebuilds the workspace: same answer as a
    // fresh planner.
    let team = problem("team");
    let a = local.plan(&team, None).unwrap();
    let b = local.fresh().plan(&team, None).unwrap();
    assert_eq!(a.plan, b.plan);
    // Unknown solvers are rejected by the registry.
    let e = PlannerSettings::default_for("sqp").err().unwrap();
    assert_eq!(e.key, "solver");
}

#[test]
#[should_panic(expected = "J decreased")]
fn the_local_minimum_check_rejects_a_non_stationary_plan() {
    let p = problem("paper");
    assert_local_minimum(&p, &vec![0.0; p.dim()]);
}

#[test]
fn short_horizons_converge() {
    for h in [1, 2, 3] {
        let p = Scenario::preset("team")
            .unwrap()
            .with_horizon(h)
            .unwrap()
            .problem;
        for alg in Algorithm::ALL {
            let r = LocalSolver::new(&p, settings(*alg)).solve(&vec![0.1; p.dim()]);
            assert_eq!(r.status, SolveStatus::Converged, "H={h} {alg}: {r:?}");
            check_result(&p, &r);
        }
    }
}

#[test]
fn panoc_guard_rejects_points_far_outside_the_domain() {
    use crate::solver::panoc::Guard;
    let p = problem("team");
    let guard = Guard::new(&p);
    let mut z = vec![0.0; p.dim()];
    NboObjective::new(&p).controls_to_speeds(&vec![0.0; p.dim()], &mut z);
    assert!(guard.inside(&z));
    // Slightly outside the tube is still evaluated as it is.
    z[0] = p.uavs[0].limits.speed_min * 0.5;
    z[1] = 1.5;
    assert!(guard.inside(&z));
    for (i, v) in [
        (0, 0.0),
        (0, -3.0),
        (1, 89.5f64.to_radians()),
        (2 * p.horizon + 1, -1.6),
        (0, f64::NAN),
    ] {
        let mut y = z.clone();
        y[i] = v;
        assert!(!guard.inside(&y), "{i} = {v}");
    }
}

/// `pqn` stops with `stalled`, apart from `numerical_trouble`, when no
/// decrease is possible: here the reported gradient claims descent but `J`
/// jumps up at any move (finite values throughout).
#[test]
fn no_possible_decrease_is_stalled_not_numerical_trouble() {
    use crate::solver::projection::ControlBox;
    use crate::solver::qn::{QnLimits, QnWorkspace};
    let p = problem("paper");
    let n = p.dim();
    let set = ControlBox::new(&p);
    let mut eval = |x: &[f64], g: &mut [f64]| {
        g.iter_mut().for_each(|v| *v = 1.0);
        if x.iter().all(|v| *v == 0.0) {
            1.0
        } else {
            2.0
        }
    };
    let mut x = vec![0.0; n];
    let limits = QnLimits {
        tolerance: 1e-8,
        max_iter: 100,
        deadline: crate::outcome::Deadline::NONE,
        stall: 0.0,
    };
    let rep = QnWorkspace::new(n).solve(&set, &mut eval, &mut x, limits);
    assert_eq!(rep.status, SolveStatus::Stalled);
    assert_eq!(rep.status.name(), "stalled");
    assert!(x.iter().all(|v| *v == 0.0), "the start is kept");
    // Non-finite values are numerical trouble.
    let mut nan = |_: &[f64], g: &mut [f64]| {
        g.iter_mut().for_each(|v| *v = 1.0);
        f64::NAN
    };
    let rep = QnWorkspace::new(n).solve(&set, &mut nan, &mut x, limits);
    assert_eq!(rep.status, SolveStatus::NumericalTrouble);
}

/// The line search asks a [`crate::solver::qn::QnObjective`] for the
/// gradient only at the trial points whose value passes its tests: the
/// same iterates, bit for bit, as with the gradient at every trial point,
/// with fewer gradients (here on `urban`'s working objective: the
/// smoothed coverage and the penalty, in the speeds parametrisation, from
/// a plan that starts inside a no-fly disc).
#[test]
fn deferred_gradients_give_the_same_iterates() {
    use crate::objective::constraints::Penalty;
    use crate::solver::qn::{QnLimits, QnObjective, QnWorkspace};
    struct Deferred<'a> {
        obj: &'a mut NboObjective,
        values: usize,
        gradients: usize,
    }
    impl QnObjective for Deferred<'_> {
        fn value(&mut self, w: &[f64], _g: &mut [f64]) -> f64 {
            self.values += 1;
            self.obj.value_keeping_adjoint(w, Parametrization::Speeds)
        }
        fn gradient(&mut self, g: &mut [f64]) {
            self.gradients += 1;
            self.obj.gradient_of_last(Parametrization::Speeds, g);
        }
    }
    let p = Scenario::preset("urban").unwrap().problem;
    let n = p.dim();
    let working = || {
        let mut obj = NboObjective::new(&p);
        obj.set_smoothing(Some(0.4));
        let nc = obj.constraints().len();
        obj.set_penalty(Some(Penalty {
            rho: 10.0,
            margin: 1e-3,
            lambda: vec![0.5; nc],
        }));
        obj
    };
    let set = SpeedsSet::new(&p);
    let mut x0 = vec![0.0; n];
    working().controls_to_speeds(&vec![0.0; n], &mut x0);
    let limits = QnLimits {
        tolerance: 1e-10,
        max_iter: 200,
        deadline: crate::outcome::Deadline::NONE,
        stall: 0.0,
    };
    let mut eager_obj = working();
    let mut eager_values = 0;
    let mut eager = |w: &[f64], g: &mut [f64]| {
        eager_values += 1;
        eager_obj.value_and_gradient(w, Parametrization::Speeds, g)
    };
    let mut xa = x0.clone();
    let ra = QnWorkspace::new(n).solve(&set, &mut eager, &mut xa, limits);
    let mut obj = working();
    let mut lazy = Deferred {
        obj: &mut obj,
        values: 0,
        gradients: 0,
    };
    let mut xb = x0.clone();
    let rb = QnWorkspace::new(n).solve(&set, &mut lazy, &mut xb, limits);
    assert_eq!(ra.status, rb.status);
    assert_eq!(ra.iterations, rb.iterations);
    assert_eq!(ra.stationarity.to_bits(), rb.stationarity.to_bits());
    let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&xa), bits(&xb));
    assert_eq!(eager_values, lazy.values);
    assert!(ra.iterations > 10, "{}", ra.iterations);
    assert!(
        lazy.gradients < lazy.values,
        "{} gradients, {} values",
        lazy.gradients,
        lazy.values
    );
    // The two halves are `value_and_gradient`, to the last bit.
    let (mut a, mut b) = (working(), working());
    let (mut ga, mut gb) = (vec![0.0; n], vec![0.0; n]);
    for x in [&x0, &xa] {
        let ja = a.value_and_gradient(x, Parametrization::Speeds, &mut ga);
        let jb = b.value_keeping_adjoint(x, Parametrization::Speeds);
        b.gradient_of_last(Parametrization::Speeds, &mut gb);
        assert_eq!(ja.to_bits(), jb.to_bits());
        assert_eq!(bits(&ga), bits(&gb));
    }
}

/// Starts are drawn lazily in batches: more starts than a batch give the
/// same result on one and two threads, the per-start records are capped,
/// and the best is the minimum over every start.
#[test]
fn lazy_starts_are_thread_independent_and_records_capped() {
    use crate::limits::MAX_START_RECORDS;
    let p = Scenario::preset("paper")
        .unwrap()
        .with_horizon(4)
        .unwrap()
        .problem;
    let ms = MultistartSettings {
        starts: MAX_START_RECORDS + 300,
        seed: 3,
        ..Default::default()
    };
    let solve = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| multistart(&p, &ms, None))
    };
    let (a, b) = (solve(1), solve(2));
    assert_eq!(a.best, b.best);
    assert_eq!(a.best_result().x, b.best_result().x);
    assert_eq!(a.total_evaluations, b.total_evaluations);
    assert_eq!(a.starts_run, ms.starts);
    assert_eq!(a.starts.len(), MAX_START_RECORDS);
    assert!(!a.timed_out);
    // The streamed starts are the ones `start_points` lists.
    let all = start_points(&p, &ms, None);
    for s in &a.starts {
        assert_eq!(s.initial, all[s.index]);
    }
    // The best over every start (records cover only the first ones).
    let mut solver = LocalSolver::new(&p, ms.local.clone());
    let best = all
        .iter()
        .map(|x| solver.solve(x).objective)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(a.best_result().objective, best);
}

/// With a time limit the multi-start stops between and inside starts and
/// still returns start 0's solve at least, with the J of its plan.
#[test]
fn multistart_time_limit_returns_the_best_so_far() {
    let p = problem("paper");
    let ms = MultistartSettings {
        starts: crate::limits::MAX_STARTS,
        time_limit: Some(Duration::from_millis(50)),
        ..Default::default()
    };
    let t0 = std::time::Instant::now();
    let r = multistart(&p, &ms, None);
    assert!(t0.elapsed() < Duration::from_secs(5));
    assert!(r.timed_out);
    assert_eq!(r.status(), SolveStatus::TimeLimit);
    assert!(r.starts_run >= 1 && r.starts_run < ms.starts);
    check_result(&p, r.best_result());
    let mut obj = NboObjective::new(&p);
    assert_eq!(
        r.best_result().objective,
        obj.value(&r.best_result().x, Parametrization::Controls)
    );
    // An expired deadline still evaluates the start.
    let mut solver = LocalSolver::new(&p, ms.local.clone());
    let x0 = vec![0.0; p.dim()];
    let expired = crate::outcome::Deadline::at(std::time::Instant::now());
    let r = solver.solve_until(&x0, expired);
    assert_eq!(r.status, SolveStatus::TimeLimit);
    assert_eq!(r.x, x0);
    assert_eq!(r.objective, obj.value(&x0, Parametrization::Controls));
}
