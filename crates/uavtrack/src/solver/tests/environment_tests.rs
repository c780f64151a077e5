//! The continuous solvers with occluders, no-fly discs and a separation
//! (spec §9): every result is checked against the exact model.

use super::solver_tests::{assert_same_starts, problem};
use crate::model::environment::{Environment, Obstacle};
use crate::objective::{NboObjective, Parametrization};
use crate::plan::Plan;
use crate::problem::Problem;
use crate::scenario::Scenario;
use crate::solver::*;
use nalgebra::Vector2;

fn disc(x: f64, y: f64, radius: f64, no_fly: bool, occludes: bool) -> Obstacle {
    Obstacle {
        center: Vector2::new(x, y),
        radius,
        no_fly,
        occludes,
    }
}

fn with_env(p: &Problem, obstacles: Vec<Obstacle>, min_separation: f64) -> Problem {
    p.clone()
        .with_environment(Environment {
            wind: Vector2::zeros(),
            obstacles,
            min_separation,
        })
        .unwrap()
}

/// The result's objective is the exact `J` of its plan, its violation the
/// problem's own (spec §9), a converged solve is feasible, and a plan said
/// to keep the margin keeps it (every test here uses the default margin).
fn check_exact(p: &Problem, r: &LocalResult) {
    let plan = Plan::from_flat(&r.x, p.uavs.len());
    plan.validate(p).unwrap();
    let mut obj = NboObjective::new(p);
    assert_eq!(r.objective, obj.value(&r.x, Parametrization::Controls));
    assert_eq!(r.violation, p.violation(&plan));
    assert_eq!(r.feasible(), p.violation(&plan) == 0.0);
    if r.status == SolveStatus::Converged {
        assert!(r.feasible(), "converged but violating by {} m", r.violation);
        // The converged stage keeps δ/2, so the plan returned does too
        // (such plans rank first).
        assert!(r.keeps_margin);
    }
    if r.keeps_margin {
        let half = 0.5 * LocalSettings::default().constraint_margin;
        let env = &p.environment;
        let at = |k: usize| -> Vec<Vector2<f64>> {
            (0..p.uavs.len())
                .map(|j| {
                    let s = obj.trajectory(j)[k];
                    Vector2::new(s.x, s.y)
                })
                .collect()
        };
        // The segments of every step (spec §9, v3).
        for k in 0..p.horizon {
            let (from, to) = (at(k), at(k + 1));
            for (a, b) in from.iter().zip(&to) {
                if let Some(c) = env.path_clearance(*a, *b) {
                    assert!(c >= half, "clearance {c}");
                }
            }
            if let Some(m) = env.separation_margin(&from, &to) {
                assert!(m >= half, "separation margin {m}");
            }
        }
    }
}

fn solve(p: &Problem, settings: &LocalSettings) -> LocalResult {
    let mut s = LocalSolver::new(p, settings.clone());
    s.solve(&vec![0.0; p.dim()])
}

/// A no-fly disc on the unconstrained optimum's path: the unconstrained
/// plan violates it, the constrained solve goes around it (both
/// algorithms), at a cost no smaller than the unconstrained optimum.
#[test]
fn the_local_solver_goes_around_a_no_fly_disc_on_the_free_optimum() {
    let free = problem("paper");
    for algorithm in [Algorithm::Pqn, Algorithm::Panoc] {
        let settings = LocalSettings {
            algorithm,
            ..Default::default()
        };
        let r0 = solve(&free, &settings);
        let mut obj = NboObjective::new(&free);
        obj.value(&r0.x, Parametrization::Controls);
        let mid = obj.trajectory(0)[5];
        let p = with_env(&free, vec![disc(mid.x, mid.y + 2.0, 8.0, true, false)], 0.0);
        assert!(p.violation(&Plan::from_flat(&r0.x, 1)) > 1.0);
        let r = solve(&p, &settings);
        check_exact(&p, &r);
        assert!(r.feasible(), "{algorithm}: violation {}", r.violation);
        // PANOC's own residual tolerance (0.1 × 1e-8) is not always met
        // on the penalised objective within 1000 iterations; `pqn` meets
        // it, or ends on the progress test (`stall_tolerance`).
        if algorithm == Algorithm::Pqn {
            assert!(
                matches!(r.status, SolveStatus::Converged | SolveStatus::Stalled),
                "{:?}",
                r.status
            );
            // Without the progress test it converges.
            let strict = LocalSettings {
                stall_tolerance: 0.0,
                ..settings.clone()
            };
            let rs = solve(&p, &strict);
            assert!(rs.feasible());
            assert_eq!(rs.status, SolveStatus::Converged);
            assert!(rs.objective >= r0.objective * (1.0 - 1e-9));
            // The progress test costs little in J here.
            assert!(
                r.objective <= rs.objective * (1.0 + 1e-6),
                "{} {}",
                r.objective,
                rs.objective
            );
        }
        assert!(r.objective >= r0.objective * (1.0 - 1e-9));
        assert!(r.stages > 1);
    }
}

/// Two UAVs after one target: unconstrained they close in on it together;
/// with a separation the multi-start keeps them apart, and its best start
/// is the best feasible one.
#[test]
fn the_multistart_keeps_the_separation_and_returns_the_best_feasible_start() {
    let text = r#"
name = "pair"
dt = 1.0
horizon = 8
[objective]
kind = "trace"
[[uav]]
x = 0.0
y = -40.0
speed = 10.0
heading_deg = 0.0
altitude = 50.0
speed_min = 5.0
speed_max = 15.0
accel_max = 3.0
bank_max_deg = 25.0
[[uav]]
x = 0.0
y = 40.0
speed = 10.0
heading_deg = 0.0
altitude = 50.0
speed_min = 5.0
speed_max = 15.0
accel_max = 3.0
bank_max_deg = 25.0
[[target]]
x = 70.0
y = 0.0
vx = 0.5
vy = 0.0
process_noise = 0.5
pos_std = 10.0
vel_std = 2.0
"#;
    let free = Scenario::from_toml_str(text).unwrap().problem;
    let ms = MultistartSettings {
        starts: 6,
        ..Default::default()
    };
    let r0 = multistart(&free, &ms, None);
    let p = with_env(&free, vec![], 75.0);
    assert!(p.violation(&Plan::from_flat(&r0.best_result().x, 2)) > 1.0);
    let r = multistart(&p, &ms, None);
    let best = r.best_result();
    check_exact(&p, best);
    assert!(best.feasible(), "violation {}", best.violation);
    for st in &r.starts {
        check_exact(&p, &st.result);
        if st.result.feasible() {
            assert!(best.objective <= st.result.objective);
        }
    }
    assert!(best.objective >= r0.best_result().objective * (1.0 - 1e-9));
}

/// A target hidden behind an occluder: the smoothed stages find a detour
/// that the exact, piecewise-constant visibility gives no gradient for.
#[test]
fn smoothed_occlusion_finds_a_better_plan_than_the_exact_visibility() {
    let free = problem("paper");
    let p = with_env(&free, vec![disc(25.0, 22.0, 12.0, false, true)], 0.0);
    let exact = LocalSettings {
        smoothing_stages: 0,
        ..Default::default()
    };
    let smoothed = LocalSettings::default();
    let r_exact = solve(&p, &exact);
    let r_smooth = solve(&p, &smoothed);
    check_exact(&p, &r_exact);
    check_exact(&p, &r_smooth);
    assert!(
        r_smooth.objective < r_exact.objective * (1.0 - 1e-3),
        "smoothed {} vs exact {}",
        r_smooth.objective,
        r_exact.objective
    );
}

/// Every start of a multi-start on an environment of every kind returns
/// its exact objective and honest feasibility; the results do not depend
/// on the thread count.
#[test]
fn environment_results_are_exact_and_thread_independent() {
    let mut p = problem("team");
    p = p
        .with_environment(Environment {
            wind: Vector2::new(2.0, -1.0),
            obstacles: vec![
                disc(70.0, 5.0, 25.0, true, true),
                disc(110.0, 120.0, 20.0, false, true),
                disc(60.0, 110.0, 15.0, true, true),
            ],
            min_separation: 30.0,
        })
        .unwrap();
    let ms = |threads| MultistartSettings {
        starts: 4,
        threads,
        ..Default::default()
    };
    let a = multistart(&p, &ms(1), None);
    let b = multistart(&p, &ms(2), None);
    assert_eq!(a.best_result().x, b.best_result().x);
    assert_eq!(a.best_result().objective, b.best_result().objective);
    for st in &a.starts {
        check_exact(&p, &st.result);
    }
    assert!(a.best_result().feasible());
}

/// The multipliers of the step before, shifted by one step: per UAV and
/// disc block and per pair block, step k + 1's multiplier moves to step k,
/// the last step keeps its own.
#[test]
fn multipliers_shift_by_one_step() {
    let p = Scenario::preset("urban").unwrap().problem;
    let obj = NboObjective::new(&p);
    let c = obj.constraints();
    let (h, nu) = (p.horizon, p.uavs.len());
    let nd = p.environment.obstacles.iter().filter(|o| o.no_fly).count();
    assert_eq!(c.len(), h * (nu * nd + 1));
    let mut lambda: Vec<f64> = (0..c.len()).map(|i| i as f64).collect();
    c.shift_multipliers(&mut lambda);
    for j in 0..nu {
        for k in 0..h {
            for o in 0..nd {
                let from = (j * h + (k + 1).min(h - 1)) * nd + o;
                assert_eq!(lambda[(j * h + k) * nd + o], from as f64);
            }
        }
    }
    let base = nu * h * nd;
    for k in 0..h {
        assert_eq!(lambda[base + k], (base + (k + 1).min(h - 1)) as f64);
    }
}

/// The screening of a warm plan's last controls: on `urban`, flying
/// straight enters a no-fly disc; screening never raises the violation,
/// changes only the last two steps' banks, and leaves a feasible plan as
/// it is.
#[test]
fn screening_the_last_controls_never_raises_the_violation() {
    use crate::model::Control;
    use crate::solver::local::screen_last_controls;
    let p = Scenario::preset("urban").unwrap().problem;
    let straight = Plan {
        controls: vec![vec![Control::default(); p.horizon]; 2],
    };
    let v = p.violation(&straight);
    assert!(v > 0.0);
    let s = screen_last_controls(&p, &straight);
    assert!(p.violation(&s) <= v);
    for (a, b) in s.controls.iter().zip(&straight.controls) {
        assert_eq!(a[..p.horizon - 2], b[..p.horizon - 2]);
        assert!(a.iter().all(|u| u.accel == 0.0));
    }
    let free = p.without_environment();
    assert_eq!(screen_last_controls(&free, &straight), straight);
    let mut ms = MultistartPlanner::default();
    let out = crate::planner::Planner::plan(&mut ms, &p, None).unwrap();
    if p.violation(&out.plan) == 0.0 {
        assert_eq!(screen_last_controls(&p, &out.plan), out.plan);
    }
}

/// The shared exact-visibility polish of the best starts: on `urban` the
/// best plan ranks no worse than without it, keeps every line of sight off
/// an occluder's edge, and is the same with one or two threads.
#[test]
fn polish_of_the_best_starts_helps_and_keeps_off_edges() {
    let p = Scenario::preset("urban").unwrap().problem;
    let ms = |polished_starts, threads| MultistartSettings {
        starts: 6,
        threads,
        polished_starts,
        ..Default::default()
    };
    let before = multistart(&p, &ms(0, 1), None);
    let after = multistart(&p, &ms(2, 1), None);
    let (b, a) = (before.best_result(), after.best_result());
    check_exact(&p, a);
    assert!(
        !b.better_than(a),
        "polished {} vs {}",
        a.objective,
        b.objective
    );
    let mut obj = NboObjective::new(&p);
    obj.exact_value(&a.x, Parametrization::Controls);
    assert!(obj.last_sight_graze() >= SIGHT_GRAZE);
    let two = multistart(&p, &ms(2, 2), None);
    assert_eq!(two.best_result().x, a.x);
    assert!(after.total_iterations > before.total_iterations);
}

/// The default polish: a one-shot multi-start (no first start) polishes
/// its best starts — on `urban` a strictly better exact `J` than without,
/// the same bit for bit with one and two threads — while one given a first
/// start (a receding-horizon step) polishes none: bit for bit the run with
/// no polish at all, unless `warm_polished_starts` asks for it.
#[test]
fn one_shot_plans_are_polished_by_default_and_warm_ones_are_not() {
    let p = Scenario::preset("urban").unwrap().problem;
    let d = MultistartSettings {
        starts: 6,
        threads: 1,
        ..Default::default()
    };
    assert!(d.polished_starts > 0);
    assert_eq!(d.warm_polished_starts, 0);
    let none = MultistartSettings {
        polished_starts: 0,
        ..d.clone()
    };
    let a = multistart(&p, &d, None);
    let b = multistart(&p, &none, None);
    check_exact(&p, a.best_result());
    assert!(
        a.best_result().better_than(b.best_result()),
        "polished {} vs {}",
        a.best_result().objective,
        b.best_result().objective
    );
    assert!(a.total_evaluations > b.total_evaluations);
    let two = multistart(
        &p,
        &MultistartSettings {
            threads: 2,
            ..d.clone()
        },
        None,
    );
    assert_same_starts(&a, &two, "1 vs 2 threads");
    assert_eq!(two.best_result().x, a.best_result().x);
    assert_eq!(two.total_evaluations, a.total_evaluations);
    // A first start given: the default polishes none.
    let first = vec![0.0; p.dim()];
    let w = multistart(&p, &d, Some(&first));
    let w0 = multistart(&p, &none, Some(&first));
    assert_eq!(w.best, w0.best);
    assert_eq!(w.best_result().x, w0.best_result().x);
    assert_eq!(w.total_evaluations, w0.total_evaluations);
    let wp = MultistartSettings {
        warm_polished_starts: 2,
        ..d.clone()
    };
    let w2 = multistart(&p, &wp, Some(&first));
    assert!(w2.total_evaluations > w.total_evaluations);
    assert!(!w.best_result().better_than(w2.best_result()));
    // Without occluders or footprints nothing is polished.
    let open = p.without_environment();
    let o = multistart(&open, &d, None);
    let o0 = multistart(&open, &none, None);
    assert_eq!(o.best_result().x, o0.best_result().x);
    assert_eq!(o.total_evaluations, o0.total_evaluations);
}

/// A receding-horizon step ([`Planner::plan_step`], what the closed loop
/// calls) polishes `warm_polished_starts` even without a warm plan (a
/// closed loop's first step): bit for bit the plan of a one-shot call
/// with no polish, where a one-shot [`Planner::plan`] polishes.
#[test]
fn receding_steps_polish_the_warm_count_even_without_a_warm_plan() {
    use crate::outcome::Planner;
    use crate::solver::MultistartPlanner;
    let p = Scenario::preset("urban").unwrap().problem;
    let d = MultistartSettings {
        starts: 4,
        threads: 1,
        ..Default::default()
    };
    let none = MultistartSettings {
        polished_starts: 0,
        ..d.clone()
    };
    let step = MultistartPlanner::new(d.clone())
        .plan_step(&p, None)
        .unwrap();
    let unpolished = MultistartPlanner::new(none).plan(&p, None).unwrap();
    let one_shot = MultistartPlanner::new(d.clone()).plan(&p, None).unwrap();
    assert_eq!(step.plan, unpolished.plan);
    assert_eq!(step.objective.to_bits(), unpolished.objective.to_bits());
    assert_eq!(step.evaluations(), unpolished.evaluations());
    assert!(one_shot.evaluations() > step.evaluations());
    // With `warm_polished_starts` the step polishes.
    let polished_step = MultistartPlanner::new(MultistartSettings {
        warm_polished_starts: d.polished_starts,
        ..d.clone()
    })
    .plan_step(&p, None)
    .unwrap();
    assert_eq!(polished_step.plan, one_shot.plan);
}

/// `screen_iter = None` screens with the staged solve's own steering
/// stage (`stage_iter`), bit for bit `Some(stage_iter)`, and resuming a
/// start screened so gives the staged solve's result; a shorter screening
/// stage is also independent of the thread count (one and two threads).
#[test]
fn screen_iter_none_is_the_staged_solves_own_stage() {
    let p = Scenario::preset("urban").unwrap().problem;
    let first = vec![0.0; p.dim()];
    let base = MultistartSettings::default();
    let run = |threads: usize, screen_iter: Option<usize>| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let s = MultistartSettings {
            screen_iter,
            ..base.clone()
        };
        pool.install(|| multistart(&p, &s, Some(&first)))
    };
    let summary = |r: &MultistartResult| {
        let starts: Vec<_> = r
            .starts
            .iter()
            .map(|s| {
                (
                    s.index,
                    s.result.x.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    s.result.objective.to_bits(),
                    s.result.iterations,
                    s.result.evaluations,
                    s.result.stages,
                )
            })
            .collect();
        (r.best, starts)
    };
    let none = run(1, None);
    assert_eq!(
        summary(&none),
        summary(&run(1, Some(base.local.stage_iter)))
    );
    let short = run(1, Some(3));
    assert_ne!(summary(&none), summary(&short));
    // The screened starts of the short screening ran at most 3 iterations.
    let screened: Vec<_> = short
        .starts
        .iter()
        .filter(|s| s.index > 0 && s.result.stages == 1)
        .collect();
    assert!(!screened.is_empty());
    assert!(screened.iter().all(|s| s.result.iterations <= 3));
    assert_eq!(summary(&short), summary(&run(2, Some(3))));
    // Resuming a start screened with `stage_iter` is the staged solve.
    let mut solver = LocalSolver::new(&p, base.local.clone());
    let x0 = start_points(&p, &base, Some(&first)).remove(3);
    let no_deadline = crate::outcome::Deadline::NONE;
    let st = solver.screen(&x0, no_deadline, SCREEN_STAGES, base.local.stage_iter);
    let resumed = solver.resume(st, no_deadline);
    let whole = solver.solve(&x0);
    assert_eq!(resumed.x, whole.x);
    assert_eq!(resumed.evaluations, whole.evaluations);
    assert_eq!(resumed.objective.to_bits(), whole.objective.to_bits());
}

/// The screening of the random starts of a warm multi-start with an
/// environment (`refined_starts`): the same result bit for bit with one,
/// two and three threads, fewer evaluations than refining every start,
/// the exact `J` of every reported plan, and the best no worse than the
/// warm start's own solve.
#[test]
fn screened_multistart_is_exact_and_independent_of_threads() {
    let p = Scenario::preset("urban").unwrap().problem;
    let first = vec![0.0; p.dim()];
    let ms = MultistartSettings::default();
    assert!(ms.refined_starts > 0 && ms.refined_starts + 1 < ms.starts);
    let run = |threads: usize, refined: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let s = MultistartSettings {
            refined_starts: refined,
            ..ms.clone()
        };
        pool.install(|| multistart(&p, &s, Some(&first)))
    };
    let a = run(1, ms.refined_starts);
    for threads in [2, 3] {
        let b = run(threads, ms.refined_starts);
        assert_same_starts(&a, &b, &format!("{threads} threads"));
    }
    // The screened starts end after their first stage.
    let screened = a
        .starts
        .iter()
        .filter(|s| s.index > 0 && s.result.stages == 1)
        .count();
    assert!(screened >= ms.starts - 1 - ms.refined_starts, "{screened}");
    // Their steering stage ran at most `screen_iter` iterations.
    let cap = ms.screen_iter.unwrap_or(ms.local.stage_iter);
    for s in a
        .starts
        .iter()
        .filter(|s| s.index > 0 && s.result.stages == 1)
    {
        assert!(s.result.iterations <= cap, "start {}", s.index);
    }
    let all = run(1, 0);
    let evals = |r: &MultistartResult| r.starts.iter().map(|s| s.result.evaluations).sum::<usize>();
    assert!(evals(&a) < evals(&all), "{} vs {}", evals(&a), evals(&all));
    // Every reported objective is the exact J of its plan.
    let mut obj = NboObjective::new(&p);
    for s in &a.starts {
        let j = obj.exact_value(&s.result.x, Parametrization::Controls);
        assert_eq!(
            j.to_bits(),
            s.result.objective.to_bits(),
            "start {}",
            s.index
        );
    }
    let warm = a.starts.iter().find(|s| s.index == 0).unwrap();
    assert!(!warm.result.better_than(a.best_result()));
}
