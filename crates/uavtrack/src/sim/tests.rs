use super::*;
use crate::model::Control;
use crate::outcome::{PlanOutcome, Planner, SolveStatus};
use crate::plan::Plan;
use crate::problem::Problem;
use crate::scenario::Scenario;
use nalgebra::{Vector2, Vector4};
use std::time::Duration;

/// Always flies the same control (a trivial planner for the tests).
struct FixedPlanner(Control);

impl Planner for FixedPlanner {
    fn name(&self) -> String {
        "fixed".into()
    }
    fn fresh(&self) -> Box<dyn Planner> {
        Box::new(FixedPlanner(self.0))
    }
    fn plan(&mut self, problem: &Problem, _warm: Option<&Plan>) -> crate::Result<PlanOutcome> {
        Ok(PlanOutcome {
            solver: self.name(),
            plan: Plan {
                controls: vec![vec![self.0; problem.horizon]; problem.uavs.len()],
            },
            objective: 0.0,
            status: SolveStatus::Heuristic,
            precompute_time: Duration::ZERO,
            solve_time: Duration::ZERO,
            stats: Default::default(),
        })
    }
}

/// Turns towards the target's current estimate with the full bank (a
/// state-dependent planner, so that the UAV path depends on the noise).
struct PursuitPlanner;

impl Planner for PursuitPlanner {
    fn name(&self) -> String {
        "pursuit".into()
    }
    fn fresh(&self) -> Box<dyn Planner> {
        Box::new(PursuitPlanner)
    }
    fn plan(&mut self, problem: &Problem, _warm: Option<&Plan>) -> crate::Result<PlanOutcome> {
        let t = &problem.targets[0].mean;
        let controls = problem
            .uavs
            .iter()
            .map(|u| {
                let want = (t[1] - u.state.y).atan2(t[0] - u.state.x);
                let mut e = want - u.state.heading;
                e = (e + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
                    - std::f64::consts::PI;
                let bank = u.limits.bank_max * e.signum();
                let accel = if e.abs() > 1.0 {
                    -u.limits.accel_max
                } else {
                    u.limits.accel_max
                };
                vec![Control { accel, bank }; problem.horizon]
            })
            .collect();
        let mut out = FixedPlanner(Control::default()).plan(problem, None)?;
        out.plan = Plan { controls };
        out.solver = self.name();
        Ok(out)
    }
}

fn paper() -> Problem {
    Scenario::preset("paper")
        .unwrap()
        .with_horizon(6)
        .unwrap()
        .problem
}

#[test]
fn hand_computed_step() {
    // One UAV at (31, 40.5) flying east at 10 m/s with zero control reaches
    // (41, 40.5): exactly above the predicted target position, where R is
    // isotropic. The target's truth starts at ξ0 + (10, 0, 0, 0).
    let mut p = paper();
    p.uavs[0].state = crate::model::UavState {
        x: 31.0,
        y: 40.5,
        speed: 10.0,
        heading: 0.0,
    };
    // Initial draws n = (1, 0, 0, 0): χ0 = ξ0 + diag(10, 10, 2, 2) n.
    let mut cl = ClosedLoop::new(&p, &[Vector4::new(1.0, 0.0, 0.0, 0.0)], true).unwrap();
    assert_eq!(cl.truth()[0], Vector4::new(50.0, 40.0, 1.0, 0.5));
    // No process noise; measurement draw (1, 0).
    let mut noise = StepNoise::zeros(1, 1);
    noise.measurement[0] = Vector2::new(1.0, 0.0);
    let rec = cl
        .advance(&mut FixedPlanner(Control::default()), &noise)
        .unwrap();
    assert_eq!(rec.step, 1);
    let u = rec.uavs[0];
    assert_eq!((u.x, u.y, u.speed, u.heading), (41.0, 40.5, 10.0, 0.0));
    let t = rec.targets[0];
    assert_eq!(t.truth, Vector4::new(51.0, 40.5, 1.0, 0.5));
    // Measurement: truth offset from the UAV d = (10, 0), ρ² = 100 + 2500;
    // R(true) = σc² I + (σa² − σc²) d dᵀ/ρ² is diagonal with
    // R_xx = σc² + (σa² − σc²)/26, so z = (51 + √R_xx, 40.5).
    let rho = (100.0f64 + 2500.0).sqrt();
    let (sa, sc) = (1.0 + 0.1 * rho, 1.0 + 0.0314 * rho);
    let z = 51.0 + (sc * sc + (sa * sa - sc * sc) / 26.0).sqrt();
    // Filter: R at the predicted position (41, 40.5), straight below the
    // UAV: R = σc(50)² I, σc(50) = 1 + 0.0314·50 = 2.57.
    let r = 2.57f64 * 2.57;
    // P⁻ = F P0 Fᵀ + Q with P0 = diag(100, 100, 4, 4), q = 0.5, T = 1:
    // pp = 104 + 1/6, pv = 4 + 1/4, vv = 4 + 1/2 (per axis).
    let (pp, pv, vv) = (104.0 + 0.5 / 3.0, 4.25, 4.5);
    let (kp, kv) = (pp / (pp + r), pv / (pp + r));
    let innov = z - 41.0;
    let tol = 1e-12;
    assert!(
        (t.estimate[0] - (41.0 + kp * innov)).abs() < tol,
        "{} vs {}",
        t.estimate[0],
        41.0 + kp * innov
    );
    assert!((t.estimate[1] - 40.5).abs() < tol);
    assert!((t.estimate[2] - (1.0 + kv * innov)).abs() < tol);
    assert!((t.estimate[3] - 0.5).abs() < tol);
    assert!((t.cov[(0, 0)] - (pp - kp * pp)).abs() < 1e-10);
    assert!((t.cov[(0, 2)] - (pv - kp * pv)).abs() < 1e-10);
    assert!((t.cov[(2, 2)] - (vv - kv * pv)).abs() < 1e-10);
    assert!((t.cov[(1, 1)] - t.cov[(0, 0)]).abs() < 1e-10);
    assert!(t.cov[(0, 1)].abs() < 1e-12);
    let err = (51.0 - t.estimate[0]).abs();
    assert!((rec.mean_error() - err).abs() < 1e-12);
    // The loop's problem now holds the posterior and the new UAV state.
    assert_eq!(cl.problem().targets[0].mean, t.estimate);
    assert_eq!(cl.problem().uavs[0].state, u);
    let d = rec.decision.unwrap();
    assert_eq!(d.controls, vec![Control::default()]);
}

#[test]
fn shifted_plan_repeats_the_last_control() {
    let c = |a: f64| Control {
        accel: a,
        bank: 0.0,
    };
    let plan = Plan {
        controls: vec![vec![c(1.0), c(2.0), c(3.0)], vec![c(4.0)]],
    };
    let s = shift(&plan);
    assert_eq!(s.controls, vec![vec![c(2.0), c(3.0), c(3.0)], vec![c(4.0)]]);
}

#[test]
fn monte_carlo_is_identical_for_one_and_two_threads() {
    let p = Scenario::preset("team")
        .unwrap()
        .with_horizon(3)
        .unwrap()
        .problem;
    let mut s = MonteCarloSettings {
        runs: 12,
        seed: 42,
        threads: 1,
        ..Default::default()
    };
    s.sim.steps = 30;
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let obs = |n: usize| {
        assert!((1..=12).contains(&n));
        calls.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    };
    let a = monte_carlo(&p, &PursuitPlanner, &s, &obs).unwrap();
    s.threads = 2;
    let b = monte_carlo(&p, &PursuitPlanner, &s, &obs).unwrap();
    assert_eq!(calls.load(std::sync::atomic::Ordering::SeqCst), 24);
    let key = |m: &MonteCarloResult| -> Vec<(usize, u64, u64, u64)> {
        m.runs
            .iter()
            .map(|r| {
                (
                    r.run,
                    r.seed,
                    r.mean_error.to_bits(),
                    r.final_error.to_bits(),
                )
            })
            .collect()
    };
    assert_eq!(key(&a), key(&b));
    // Runs differ from each other, and a run equals the single simulation.
    assert_ne!(a.runs[0].mean_error, a.runs[1].mean_error);
    let single = simulate(&p, &mut PursuitPlanner, &s.sim, 42, 5).unwrap();
    assert_eq!(
        single.mean_error().to_bits(),
        a.runs[5].mean_error.to_bits()
    );
    // A different master seed changes the numbers.
    s.seed = 43;
    let c = monte_carlo(&p, &PursuitPlanner, &s, &|_| {}).unwrap();
    assert_ne!(key(&a), key(&c));
}

#[test]
fn filter_is_consistent() {
    // Over many runs the NEES of the 4-state filter averages to 4 (its
    // chi-square mean) if the filter's covariance matches its actual errors.
    // R is evaluated at the predicted instead of the true position, a small
    // mismatch, so the band is ±10 %: with 200 runs × 40 steps the sampling
    // error of the mean is about 1 %.
    let p = paper();
    let s = SimSettings {
        steps: 40,
        warm_start: true,
        ..SimSettings::default()
    };
    let (mut sum, mut n) = (0.0, 0.0);
    for run in 0..200 {
        let r = simulate(&p, &mut PursuitPlanner, &s, 9, run).unwrap();
        for rec in &r.records[1..] {
            sum += rec.targets[0].nees();
            n += 1.0;
        }
    }
    let nees = sum / n;
    assert!((3.6..4.4).contains(&nees), "mean NEES {nees}");
}

#[test]
fn measurements_reduce_the_error() {
    // Flying near the target gives a much smaller error than the prior
    // alone would: the prior position std of 10 m grows without updates,
    // while the tracked error should settle at a few metres.
    let p = paper();
    let s = SimSettings {
        steps: 60,
        warm_start: true,
        ..SimSettings::default()
    };
    let errs: Vec<f64> = (0..30)
        .map(|run| {
            simulate(&p, &mut PursuitPlanner, &s, 3, run)
                .unwrap()
                .mean_error()
        })
        .collect();
    let avg = errs.iter().sum::<f64>() / errs.len() as f64;
    // Prior error at step 0: E|G(χ0 − ξ0)| = 10 √(π/2) ≈ 12.5 m.
    assert!(avg < 6.0, "average error {avg}");
    // And the posterior trace shrinks from the prior's 208.
    let r = simulate(&p, &mut PursuitPlanner, &s, 3, 0).unwrap();
    assert!(r.mean_cov_trace() < 100.0);
    assert!(r.records[0].total_cov_trace() > 200.0);
}

#[test]
fn bad_settings_are_input_errors() {
    let p = paper();
    let s = SimSettings {
        steps: 0,
        warm_start: true,
        ..SimSettings::default()
    };
    assert!(matches!(
        simulate(&p, &mut PursuitPlanner, &s, 1, 0),
        Err(crate::Error::Input(e)) if e.key == "steps"
    ));
    let m = MonteCarloSettings {
        runs: 0,
        ..Default::default()
    };
    assert!(m.validate().is_err());
    assert!(ClosedLoop::new(&p, &[], true).is_err());
}

/// Largest relative gap, over every step `k = 1..=H` and target, between
/// the tracker's posterior covariance when the closed loop built from
/// `loop_problem` flies `plan` (zero noise, truth at the beliefs' means)
/// and the objective's posterior `P_k` of `plan` on `problem`; also checks
/// the UAV states against the objective's trajectory and returns the
/// largest gap of those too.
fn closed_loop_vs_objective(problem: &Problem, loop_problem: &Problem, plan: &Plan) -> f64 {
    let mut obj = crate::NboObjective::new(problem);
    obj.value(&plan.to_flat(), crate::Parametrization::Controls);
    let truth: Vec<Vector4<f64>> = loop_problem.targets.iter().map(|t| t.mean).collect();
    let mut cl = ClosedLoop::with_truth(loop_problem, truth, false).unwrap();
    let noise = StepNoise::zeros(problem.targets.len(), problem.uavs.len());
    let mut gap = 0.0f64;
    for k in 1..=problem.horizon {
        let controls: Vec<Control> = plan.controls.iter().map(|row| row[k - 1]).collect();
        cl.apply(&controls, &noise).unwrap();
        for (i, belief) in cl.problem().targets.iter().enumerate() {
            let expected = obj.posterior(i, k);
            let scale = expected.abs().max();
            gap = gap.max((belief.cov - expected).abs().max() / scale);
        }
        for (j, uav) in cl.problem().uavs.iter().enumerate() {
            let s = obj.trajectory(j)[k];
            let d = [
                uav.state.x - s.x,
                uav.state.y - s.y,
                uav.state.speed - s.speed,
                uav.state.heading - s.heading,
            ];
            let scale = s.x.abs().max(s.y.abs()).max(s.speed).max(1.0);
            gap = gap.max(d.iter().fold(0.0f64, |m, v| m.max(v.abs())) / scale);
        }
    }
    gap
}

/// A plan that turns both ways and changes speed until the clamp binds.
fn varied_plan(p: &Problem) -> Plan {
    Plan {
        controls: p
            .uavs
            .iter()
            .enumerate()
            .map(|(j, u)| {
                (0..p.horizon)
                    .map(|k| Control {
                        accel: u.limits.accel_max * (0.9 * ((k + 2 * j) as f64 * 0.8).sin()),
                        bank: u.limits.bank_max * (0.7 * ((k + j) as f64 * 0.5).cos()),
                    })
                    .collect()
            })
            .collect(),
    }
}

#[test]
fn closed_loop_reproduces_the_objectives_posteriors() {
    for name in ["paper", "team"] {
        let p = Scenario::preset(name).unwrap().problem;
        let plan = varied_plan(&p);
        let gap = closed_loop_vs_objective(&p, &p, &plan);
        assert!(gap <= 1e-12, "{name}: relative gap {gap:e}");
    }
}

#[test]
fn closed_loop_agreement_detects_a_perturbed_sensor_or_motion_model() {
    // The comparison of the test above can fail: the same check with the
    // closed loop's R (sensor floor), Q or step length perturbed by 1e-9
    // relative reports a gap far above 1e-12.
    for name in ["paper", "team"] {
        let p = Scenario::preset(name).unwrap().problem;
        let plan = varied_plan(&p);
        let mut r = p.clone();
        r.uavs[0].sensor.floor *= 1.0 + 1e-9;
        let mut q = p.clone();
        q.targets[0].process_noise *= 1.0 + 1e-9;
        let mut g = p.clone();
        g.gravity *= 1.0 + 1e-9;
        for (what, perturbed) in [("R", r), ("Q", q), ("g", g)] {
            let gap = closed_loop_vs_objective(&p, &perturbed, &plan);
            assert!(
                gap > 1e-11,
                "{name}, perturbed {what}: gap {gap:e} not detected"
            );
        }
    }
}

/// Spec §9 in the closed loop: the occlusion test uses the target's *true*
/// position (an occluded UAV gets no measurement and the tracker only
/// predicts), and every record carries the clearance and separation margin.
#[test]
fn occlusion_uses_the_truth_and_margins_are_recorded() {
    use crate::model::environment::{Environment, Obstacle};
    let mut p = paper();
    p.uavs[0].state = crate::model::UavState {
        x: 31.0,
        y: 40.5,
        speed: 10.0,
        heading: 0.0,
    };
    // As in `hand_computed_step`, the UAV reaches (41, 40.5) and the truth
    // (51, 40.5); the predicted position is (41, 40.5), right below it. A
    // disc at (47, 40.5) of radius 2 blocks the view of the truth only.
    let disc = |no_fly| Obstacle {
        center: Vector2::new(47.0, 40.5),
        radius: 2.0,
        no_fly,
        occludes: true,
    };
    let draws = [Vector4::new(1.0, 0.0, 0.0, 0.0)];
    let mut noise = StepNoise::zeros(1, 1);
    noise.measurement[0] = Vector2::new(1.0, 0.0);
    let run = |env: Environment| {
        let q = p.clone().with_environment(env).unwrap();
        let mut cl = ClosedLoop::new(&q, &draws, true).unwrap();
        let first = cl.record();
        let rec = cl
            .advance(&mut FixedPlanner(Control::default()), &noise)
            .unwrap();
        (first, rec)
    };
    let (_, seen) = run(Environment::default());
    let (first, blocked) = run(Environment {
        obstacles: vec![disc(true)],
        ..Default::default()
    });
    assert_eq!(seen.uavs, blocked.uavs);
    assert_eq!(seen.targets[0].truth, blocked.targets[0].truth);
    // No update: the estimate is the prediction ξ0 propagated.
    let xi = p.targets[0].mean;
    let pred = Vector4::new(xi[0] + xi[2], xi[1] + xi[3], xi[2], xi[3]);
    assert_eq!(blocked.targets[0].estimate, pred);
    assert_ne!(seen.targets[0].estimate, pred);
    // P⁻ = F P0 Fᵀ + Q: pp = 104 + 1/6 per axis, untouched by an update.
    assert!((blocked.targets[0].cov[(0, 0)] - (104.0 + 0.5 / 3.0)).abs() < 1e-12);
    assert!(seen.targets[0].cov[(0, 0)] < 50.0);
    // Clearance |p − c| − r: 16 − 2 at the start, 6 − 2 after the step.
    assert_eq!(first.clearance, Some(14.0));
    assert_eq!(blocked.clearance, Some(4.0));
    assert_eq!(blocked.separation_margin, None);
    assert_eq!(seen.clearance, None);
    // An occluder that is not no-fly has no clearance.
    let (_, only_occ) = run(Environment {
        obstacles: vec![disc(false)],
        ..Default::default()
    });
    assert_eq!(only_occ.clearance, None);
    assert_eq!(only_occ.targets[0].estimate, pred);
    let result = RunResult {
        run: 0,
        seed: 0,
        records: vec![first, blocked],
        wall_time: Duration::ZERO,
    };
    assert_eq!(result.min_clearance(), Some(4.0));
    assert_eq!(result.min_separation_margin(), None);
}

/// The records of a run with the planning times (wall clock) set to zero.
fn untimed(r: &RunResult) -> Vec<StepRecord> {
    r.records
        .iter()
        .cloned()
        .map(|mut rec| {
            if let Some(d) = rec.decision.as_mut() {
                d.plan_time = Duration::ZERO;
            }
            rec
        })
        .collect()
}

fn local_planner() -> Box<dyn Planner> {
    crate::planner::PlannerSettings::default_for("local")
        .unwrap()
        .build()
        .unwrap()
}

/// Issue 12: without wind, obstacles or separation the blind planner sees
/// exactly the aware planner's problem, so the runs agree bit for bit.
#[test]
fn a_blind_planner_in_the_empty_environment_is_the_aware_one() {
    let p = Scenario::preset("team")
        .unwrap()
        .with_horizon(4)
        .unwrap()
        .problem;
    assert!(p.environment.is_empty());
    let aware = SimSettings {
        steps: 6,
        ..SimSettings::default()
    };
    let blind = SimSettings {
        planner_view: PlannerView::Blind,
        ..aware
    };
    let a = simulate(&p, local_planner().as_mut(), &aware, 3, 1).unwrap();
    let b = simulate(&p, local_planner().as_mut(), &blind, 3, 1).unwrap();
    assert_eq!(untimed(&a), untimed(&b));
    assert_eq!(a.mean_error().to_bits(), b.mean_error().to_bits());
    assert_eq!(PlannerView::default(), PlannerView::Aware);
    assert_eq!(PlannerView::Blind.name(), "blind");
}

/// Issue 12: a planner blind to the wind plans for the calm problem, but
/// its UAV flies in the wind: every recorded state is the windy step of the
/// applied control, `wind · T` away from the calm step.
#[test]
fn a_blind_planner_plans_without_wind_but_flies_in_it() {
    use crate::model::environment::Environment;
    let calm = paper();
    let wind = Vector2::new(3.0, -2.0);
    let p = calm
        .clone()
        .with_environment(Environment {
            wind,
            ..Default::default()
        })
        .unwrap();
    let aware = SimSettings {
        steps: 8,
        ..SimSettings::default()
    };
    let blind = SimSettings {
        planner_view: PlannerView::Blind,
        ..aware
    };
    let a = simulate(&p, local_planner().as_mut(), &aware, 5, 0).unwrap();
    let b = simulate(&p, local_planner().as_mut(), &blind, 5, 0).unwrap();
    // The first blind decision is the plan for the calm problem (same
    // beliefs and UAV state at step 0); the aware one differs.
    let calm_plan = local_planner().plan(&calm, None).unwrap().plan;
    let first = |r: &RunResult| r.records[1].decision.as_ref().unwrap().controls[0];
    assert_eq!(first(&b), calm_plan.controls[0][0]);
    assert_ne!(first(&a), first(&b));
    assert_ne!(untimed(&a), untimed(&b));
    let (windy, still) = (p.physics(), calm.physics());
    let lim = &p.uavs[0].limits;
    for run in [&a, &b] {
        for k in 1..run.records.len() {
            let s0 = run.records[k - 1].uavs[0];
            let u = run.records[k].decision.as_ref().unwrap().controls[0];
            let s1 = run.records[k].uavs[0];
            assert_eq!(windy.step_control(&s0, u, lim), s1);
            let c = still.step_control(&s0, u, lim);
            let drift = Vector2::new(s1.x - c.x, s1.y - c.y);
            assert!((drift - wind * p.dt).norm() < 1e-9, "step {k}: {drift}");
        }
    }
}

/// The blind loop's margins are those of the real environment: on `urban`
/// the records carry the clearance and separation margin of the true UAV
/// positions, whatever the planner saw.
#[test]
fn a_blind_loop_records_the_real_margins() {
    let p = Scenario::preset("urban").unwrap().problem;
    let s = SimSettings {
        steps: 5,
        planner_view: PlannerView::Blind,
        ..SimSettings::default()
    };
    let r = simulate(&p, &mut FixedPlanner(Control::default()), &s, 2, 0).unwrap();
    let mut from: Vec<Vector2<f64>> = r.records[0]
        .uavs
        .iter()
        .map(|u| Vector2::new(u.x, u.y))
        .collect();
    for rec in &r.records {
        let ps: Vec<Vector2<f64>> = rec.uavs.iter().map(|u| Vector2::new(u.x, u.y)).collect();
        // The segments flown in the step (a point at step 0).
        let want = from
            .iter()
            .zip(&ps)
            .filter_map(|(a, b)| p.environment.path_clearance(*a, *b))
            .reduce(f64::min);
        assert_eq!(rec.clearance, want);
        assert_eq!(
            rec.separation_margin,
            p.environment.separation_margin(&from, &ps)
        );
        from = ps;
    }
    // Flying straight on, UAV 0 enters building obstacle[0] at step 4.
    assert!(r.records[4].clearance.unwrap() < 0.0);
    assert!(r.min_clearance().unwrap() < 0.0);
    assert!(r.min_separation_margin().is_some());
}

/// Issue 12: on `urban` the environment-aware multi-start keeps out of
/// every no-fly disc and keeps the separation in the closed loop (a short
/// run here; the 100-run study is `reproduce --only environment`), where
/// the same planner blind to the environment does not.
#[test]
fn the_aware_multistart_keeps_the_urban_constraints_in_the_closed_loop() {
    let p = Scenario::preset("urban").unwrap().problem;
    let planner = || {
        crate::planner::PlannerSettings::default_for("multistart")
            .unwrap()
            .build()
            .unwrap()
    };
    let aware = SimSettings {
        steps: 30,
        ..SimSettings::default()
    };
    let blind = SimSettings {
        planner_view: PlannerView::Blind,
        ..aware
    };
    for run in 0..2 {
        let r = simulate(&p, planner().as_mut(), &aware, 7, run).unwrap();
        assert!(
            r.min_clearance().unwrap() >= 0.0,
            "run {run}: {:?}",
            r.min_clearance()
        );
        assert!(r.min_separation_margin().unwrap() >= 0.0, "run {run}");
    }
    let b = simulate(&p, planner().as_mut(), &blind, 7, 0).unwrap();
    assert!(b.min_clearance().unwrap() < 0.0 || b.min_separation_margin().unwrap() < 0.0);
}

/// Spec §10: a scenario without sensing keys gives the numbers it gave
/// before sensing limits, detection draws and association existed (the
/// references are the `simulate --json` output of the previous release:
/// `--preset paper --horizon 6 --solver local --steps 10 --seed 1` and
/// `--preset team --horizon 3 --solver local --steps 10 --seed 3 --run 2`).
#[test]
fn runs_without_sensing_keys_are_unchanged() {
    let settings = SimSettings {
        steps: 10,
        ..Default::default()
    };
    let r = simulate(&paper(), local_planner().as_mut(), &settings, 1, 0).unwrap();
    assert_eq!(r.mean_error(), 3.6742298622735463);
    assert_eq!(r.final_error(), 3.115859084169183);
    assert_eq!(r.mean_cov_trace(), 19.349078482684654);
    let team = Scenario::preset("team")
        .unwrap()
        .with_horizon(3)
        .unwrap()
        .problem;
    let r = simulate(&team, local_planner().as_mut(), &settings, 3, 2).unwrap();
    assert_eq!(r.mean_error(), 3.678557735442381);
    assert_eq!(r.final_error(), 4.009912546178239);
    assert_eq!(r.mean_cov_trace(), 93.5409049991262);
    // Every covered pair detected, no false alarm; the metrics are there.
    let scans = r.scans();
    assert_eq!(scans.covered, 10 * 2 * 3);
    assert_eq!(
        (scans.missed, scans.false_alarms, scans.false_updates),
        (0, 0, 0)
    );
    assert_eq!(r.missed_share(), Some(0.0));
    // OSPA: at most the root mean square of the (capped) errors of the
    // labelled pairing, which is one of the assignments it minimises over.
    for rec in &r.records {
        let n = rec.targets.len() as f64;
        let rms = (rec
            .targets
            .iter()
            .map(|t| t.position_error().min(100.0).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        assert!(rec.ospa <= rms + 1e-12, "{} vs {rms}", rec.ospa);
    }
    assert!(r.mean_ospa() > 0.0);
}

/// The team preset with two targets and limited sensors: range 150 m,
/// 240° wide, `Pd = 0.8`, `clutter_rate` false alarms per scan, `gnn`.
fn sensing_team(clutter_rate: f64) -> Problem {
    let mut p = Scenario::preset("team")
        .unwrap()
        .with_horizon(3)
        .unwrap()
        .problem;
    p.targets.truncate(2);
    for u in &mut p.uavs {
        u.sensor.footprint = crate::model::Footprint {
            max_range: 150.0,
            fov: 240f64.to_radians(),
            fov_center: 0.0,
        };
        u.sensor.detection_probability = 0.8;
        u.sensor.clutter_rate = clutter_rate;
    }
    p.with_tracker(crate::problem::TrackerSettings {
        association: crate::problem::Association::Gnn,
        gate_probability: 0.99,
    })
    .unwrap()
}

#[test]
fn closed_loop_with_clutter_is_deterministic_for_one_and_two_threads() {
    let p = sensing_team(3.0);
    let mut s = MonteCarloSettings {
        runs: 6,
        seed: 9,
        threads: 1,
        ..Default::default()
    };
    s.sim.steps = 40;
    let a = monte_carlo(&p, &PursuitPlanner, &s, &|_| {}).unwrap();
    s.threads = 2;
    let b = monte_carlo(&p, &PursuitPlanner, &s, &|_| {}).unwrap();
    let key = |m: &MonteCarloResult| -> Vec<_> {
        m.runs
            .iter()
            .map(|r| {
                (
                    r.run,
                    r.mean_error.to_bits(),
                    r.mean_ospa.to_bits(),
                    r.swaps,
                    r.missed_share.map(f64::to_bits),
                    r.false_updates,
                )
            })
            .collect()
    };
    assert_eq!(key(&a), key(&b));
    // The same seed twice: the same records, step by step.
    let one = simulate(&p, &mut PursuitPlanner, &s.sim, 9, 3).unwrap();
    let two = simulate(&p, &mut PursuitPlanner, &s.sim, 9, 3).unwrap();
    assert_eq!(untimed(&one), untimed(&two));
    assert_eq!(one.mean_ospa().to_bits(), a.runs[3].mean_ospa.to_bits());
    // The scans did hold misses and false alarms.
    let scans = one.scans();
    assert!(scans.covered > 0 && scans.missed > 0, "{scans:?}");
    assert!(scans.false_alarms > 0, "{scans:?}");
    // A different seed changes them.
    let other = simulate(&p, &mut PursuitPlanner, &s.sim, 10, 3).unwrap();
    assert_ne!(untimed(&one), untimed(&other));
}

/// With `Pd = 1`, no clutter and well-separated targets, `gnn` associates
/// every detection with its own track. With one UAV its update is the
/// labelled one; with two, the second UAV's `R` is taken at the track as
/// the first left it (spec §10) instead of the prediction, a small change.
#[test]
fn gnn_without_clutter_matches_the_labelled_tracker() {
    let team = Scenario::preset("team")
        .unwrap()
        .with_horizon(3)
        .unwrap()
        .problem;
    let mut solo = team.clone();
    solo.uavs.truncate(1);
    // A wide gate: a true detection falls outside it with probability 1e-9
    // (the 0.99 gate would miss one of the 90 detections in most runs).
    let gnn_of = |p: &Problem| {
        p.clone()
            .with_tracker(crate::problem::TrackerSettings {
                association: crate::problem::Association::Gnn,
                gate_probability: 1.0 - 1e-9,
            })
            .unwrap()
    };
    let settings = SimSettings {
        steps: 30,
        ..Default::default()
    };
    let fixed = Control {
        accel: 0.0,
        bank: 0.1,
    };
    for (known, tol) in [(&solo, 0.0), (&team, 0.1)] {
        let a = simulate(known, &mut FixedPlanner(fixed), &settings, 4, 0).unwrap();
        let b = simulate(&gnn_of(known), &mut FixedPlanner(fixed), &settings, 4, 0).unwrap();
        for (ra, rb) in a.records.iter().zip(&b.records) {
            for (ta, tb) in ra.targets.iter().zip(&rb.targets) {
                assert_eq!(ta.truth, tb.truth);
                let sd = ta.cov_trace().sqrt();
                let (de, dc) = (
                    (ta.estimate - tb.estimate).abs().max(),
                    (ta.cov - tb.cov).abs().max(),
                );
                assert!(de <= tol * sd, "step {}: {de} vs sd {sd}", ra.step);
                assert!(dc <= tol * sd * sd, "step {}: {dc} vs sd {sd}", ra.step);
            }
            assert_eq!(ra.scans, rb.scans);
            assert_eq!(ra.swap, rb.swap);
        }
        assert_eq!(b.false_updates(), 0);
    }
}

/// The share of missed detections is `1 − Pd` in the long run, and every
/// false alarm lies in its sensor's footprint, area-uniform.
#[test]
fn misses_and_false_alarms_follow_their_laws() {
    let mut p = sensing_team(0.0);
    for u in &mut p.uavs {
        u.sensor.footprint = crate::model::Footprint::default();
        u.sensor.detection_probability = 0.7;
    }
    let settings = SimSettings {
        steps: 300,
        ..Default::default()
    };
    let r = simulate(&p, &mut PursuitPlanner, &settings, 2, 0).unwrap();
    let scans = r.scans();
    // 2 UAVs × 2 targets × 300 steps, all covered; sd of the share 0.013.
    assert_eq!(scans.covered, 1200);
    let share = r.missed_share().unwrap();
    assert!((share - 0.3).abs() < 0.05, "{share}");
    assert_eq!(scans.false_alarms, 0);

    let fp = crate::model::Footprint {
        max_range: 200.0,
        fov: 90f64.to_radians(),
        fov_center: 30f64.to_radians(),
    };
    let sensor = crate::model::SensorParams {
        footprint: fp,
        clutter_rate: 4.0,
        ..Default::default()
    };
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(1);
    let mut noise = StepNoise::for_sensors(1, &[sensor]);
    let (uav, heading) = (Vector2::new(50.0, -20.0), 0.7);
    let (mut count, mut inner) = (0usize, 0usize);
    for _ in 0..2000 {
        noise.fill(&mut rng);
        for uv in &noise.clutter[0] {
            let z = false_alarm(&fp, uav, heading, *uv);
            assert!(fp.covers(z - uav, heading), "{z:?}");
            count += 1;
            inner += usize::from((z - uav).norm() < 200.0 / 2f64.sqrt());
        }
    }
    // Poisson(4) per scan: mean count 8000 (sd 89); half the area inside
    // radius max_range / √2 (sd of the share 0.006).
    assert!((count as f64 - 8000.0).abs() < 400.0, "{count}");
    let half = inner as f64 / count as f64;
    assert!((half - 0.5).abs() < 0.03, "{half}");
}

/// Sensors without limits draw exactly the numbers of [`StepNoise::zeros`]:
/// the generator is left in the same state.
#[test]
fn no_sensing_limit_no_extra_draw() {
    use rand::RngExt;
    let sensors = [crate::model::SensorParams::default(); 2];
    let mut r1 = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(5);
    let mut r2 = r1.clone();
    let mut a = StepNoise::zeros(3, 2);
    let mut b = StepNoise::for_sensors(3, &sensors);
    a.fill(&mut r1);
    b.fill(&mut r2);
    assert_eq!(a, b);
    assert_eq!(r1.random::<u64>(), r2.random::<u64>());
    // With Pd < 1 on one sensor: one more uniform per target.
    let mut limited = sensors;
    limited[1].detection_probability = 0.5;
    let mut c = StepNoise::for_sensors(3, &limited);
    let mut r3 = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(5);
    c.fill(&mut r3);
    assert_eq!(c.process, a.process);
    assert_eq!(c.measurement, a.measurement);
    assert!(c.detection.iter().step_by(2).all(|&u| u == 0.0));
    assert!(
        c.detection
            .iter()
            .skip(1)
            .step_by(2)
            .all(|&u| u > 0.0 && u < 1.0)
    );
}

#[test]
fn false_alarms_need_the_gnn_tracker() {
    let mut p = sensing_team(1.0);
    p.tracker.association = crate::problem::Association::Known;
    let err = ClosedLoop::new(&p, &[Vector4::zeros(); 2], true).unwrap_err();
    assert_eq!(err.key, "uav[0].sensor.clutter_rate");
}

/// A planner blind to sensing plans the problem without sensing limits;
/// the scans keep them. Without limits it is the aware planner.
#[test]
fn a_planner_blind_to_sensing_plans_without_the_limits() {
    let settings = |view| SimSettings {
        steps: 5,
        planner_view: view,
        ..Default::default()
    };
    let p = paper();
    let a = simulate(
        &p,
        local_planner().as_mut(),
        &settings(PlannerView::Aware),
        3,
        0,
    )
    .unwrap();
    let b = simulate(
        &p,
        local_planner().as_mut(),
        &settings(PlannerView::BlindSensing),
        3,
        0,
    )
    .unwrap();
    assert_eq!(untimed(&a), untimed(&b));

    let limited = sensing_team(1.0);
    assert!(limited.has_sensing_limits());
    let free = limited.without_sensing_limits();
    assert!(!free.has_sensing_limits());
    assert_eq!(free.environment, limited.environment);
    let blind = simulate(
        &limited,
        local_planner().as_mut(),
        &settings(PlannerView::BlindSensing),
        3,
        0,
    )
    .unwrap();
    let first = blind.records[1].decision.as_ref().unwrap();
    let plan = local_planner().plan(&free, None).unwrap();
    assert_eq!(first.objective, plan.objective);
    // The scans still miss: Pd = 0.8.
    assert!(blind.scans().missed > 0 || blind.scans().false_alarms > 0);
    assert_eq!(
        PlannerView::blind_to("sensing"),
        Some(PlannerView::BlindSensing)
    );
    assert_eq!(PlannerView::blind_to("all"), Some(PlannerView::BlindAll));
    assert_eq!(
        PlannerView::blind_to("environment"),
        Some(PlannerView::Blind)
    );
    assert_eq!(PlannerView::blind_to("nothing"), None);
    assert!(PlannerView::BlindAll.ignores_environment() && PlannerView::BlindAll.ignores_sensing());
}
