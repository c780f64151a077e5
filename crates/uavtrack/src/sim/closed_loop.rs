//! The receding-horizon closed loop (spec §5).
//!
//! One step `k → k+1` of [`ClosedLoop::advance`]:
//!
//! 1. the planner solves the NBO problem built from the current UAV states
//!    `s_k` and beliefs `(ξ_k, P_k)` (same `dt`, horizon, limits, objective
//!    and discrete levels as the initial problem), warm-started with the
//!    previous plan shifted by one step (its last control repeated);
//! 2. every UAV applies the first control of the plan with the clamped model
//!    `s_{k+1} = ψ(s_k, u_k)` ([`crate::model::Physics::step_control`]);
//! 3. every true target moves, `χ_{k+1} = F χ_k + L_Q n`, `L_Q L_Qᵀ = Q`;
//! 4. every UAV measures every target, `z_j = G χ_{k+1} + L_R n_j` with `R`
//!    evaluated at the *true* target position and UAV `j`'s new position;
//! 5. the tracker predicts, `ξ⁻ = F ξ_k`, `P⁻ = F P_k Fᵀ + Q`, and updates with
//!    all UAVs' measurements at once, each with `R_j` evaluated at the
//!    *predicted* position `G ξ⁻` (the truth is unknown to it). The fused
//!    update uses `R_eff = (Σ_j R_j⁻¹)⁻¹` and `z_eff = R_eff Σ_j R_j⁻¹ z_j`;
//!    for independent measurement noises this is algebraically identical to
//!    updating with each UAV's measurement in turn, and it is exactly the
//!    update the planner's objective predicts ([`crate::objective`]): the
//!    same sensor model, fusion ([`crate::filter::Fusion`]) and packed
//!    Kalman step ([`crate::filter::Sym4`]).
//!
//! **What the planner sees** ([`PlannerView`]): by default the problem of
//! step 1 carries the scenario's environment (wind, obstacles, separation;
//! spec §9), so the planner avoids the no-fly discs and plans for the
//! occlusion and the drift. With [`PlannerView::Blind`] the same planner is
//! given that problem in the empty environment
//! ([`Problem::without_environment`]): it plans as if there were no wind,
//! obstacle or separation. The truth is the same either way: the UAVs fly
//! in the wind, occlusion is decided at the true target positions and the
//! clearance and separation margins are measured against the real
//! environment.
//!
//! Steps 2–5 are [`ClosedLoop::apply`], which can also be driven with given
//! controls: with zero noise and the truth at the beliefs' means it
//! reproduces the objective's posterior covariances of those controls.
//!
//! The step's target-location error is `e_{k+1} = |G (χ_{k+1} − ξ_{k+1})|`
//! (m), averaged over the targets when there are several. The metric of a
//! run ([`RunResult::mean_error`]) is the mean of `e_k` over `k = 1..=N`:
//! the errors after each of the `N` measurement updates (the prior error at
//! `k = 0` does not depend on the planner and is left out).

use super::noise::{StepNoise, cholesky2, run_seed, sqrt_psd4, standard_normal4};
use crate::error::{InputError, NumericalError, Result};
use crate::filter::{Fusion, Sym4, update_mean};
use crate::model::sensor::unpack2;
use crate::model::{Control, Physics, TargetModel, UavState};
use crate::outcome::{Planner, SolveStatus};
use crate::plan::Plan;
use crate::problem::Problem;
use nalgebra::{Matrix4, Vector2, Vector4};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::time::{Duration, Instant};

/// What the planner of the closed loop knows of the environment (spec §9).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlannerView {
    /// The planner solves the problem in the scenario's environment (the
    /// default).
    #[default]
    Aware,
    /// The planner solves the problem without wind, obstacles or separation
    /// ([`Problem::without_environment`]); the truth still has them.
    Blind,
}

impl PlannerView {
    /// [`PlannerView::Blind`] when `blind`, else [`PlannerView::Aware`]
    /// (a front end's `--blind` / `blind=True`).
    pub fn blind_if(blind: bool) -> Self {
        if blind { Self::Blind } else { Self::Aware }
    }

    /// `"aware"` or `"blind"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Aware => "aware",
            Self::Blind => "blind",
        }
    }
}

/// Settings of one closed-loop run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SimSettings {
    /// Number of steps `N` (1 to [`crate::limits::MAX_STEPS`]; default 100).
    pub steps: usize,
    /// Warm-start each solve with the previous plan shifted by one step
    /// (default `true`); `false` passes no initial plan.
    pub warm_start: bool,
    /// What the planner knows of the environment (default
    /// [`PlannerView::Aware`]).
    pub planner_view: PlannerView,
}

impl Default for SimSettings {
    fn default() -> Self {
        Self {
            steps: 100,
            warm_start: true,
            planner_view: PlannerView::Aware,
        }
    }
}

impl SimSettings {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), InputError> {
        crate::limits::check_size("steps", self.steps as u64, crate::limits::MAX_STEPS as u64)
    }
}

/// Truth and tracker state of one target at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetRecord {
    /// True state `χ = (p_x, p_y, v_x, v_y)`.
    pub truth: Vector4<f64>,
    /// Estimate `ξ` (posterior mean).
    pub estimate: Vector4<f64>,
    /// Posterior covariance `P`.
    pub cov: Matrix4<f64>,
}

impl TargetRecord {
    /// Target-location error `|G (χ − ξ)|` (m).
    pub fn position_error(&self) -> f64 {
        let d = self.truth - self.estimate;
        (d[0] * d[0] + d[1] * d[1]).sqrt()
    }

    /// `tr(P)`.
    pub fn cov_trace(&self) -> f64 {
        self.cov.trace()
    }

    /// Normalised estimation error squared `(χ − ξ)ᵀ P⁻¹ (χ − ξ)`; its mean
    /// is 4 for a consistent filter. `NaN` if `P` is not positive definite.
    pub fn nees(&self) -> f64 {
        let d = self.truth - self.estimate;
        match self.cov.cholesky() {
            Some(c) => d.dot(&c.solve(&d)),
            None => f64::NAN,
        }
    }
}

/// The planning decision that led to a step.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// Control applied by each UAV.
    pub controls: Vec<Control>,
    /// `J` of the plan, as the planner reported it (for a blind planner:
    /// `J` in the empty environment).
    pub objective: f64,
    /// How the solve ended.
    pub status: SolveStatus,
    /// Wall-clock time of the planner call.
    pub plan_time: Duration,
}

/// State of the closed loop at one step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRecord {
    /// Step index `k` (0 = initial state).
    pub step: usize,
    /// Per target: truth, estimate, covariance.
    pub targets: Vec<TargetRecord>,
    /// UAV states `s_k`.
    pub uavs: Vec<UavState>,
    /// The decision made at step `k − 1` (`None` at step 0).
    pub decision: Option<Decision>,
    /// Clearance of the step flown from `s_{k−1}` to `s_k`: `min over
    /// no-fly discs and UAVs of dist(c, segment flown) − r` (m, negative
    /// where a path entered a disc; spec §9), `None` without no-fly discs.
    /// At step 0, that of the positions themselves.
    pub clearance: Option<f64>,
    /// Separation margin of the step flown: `smallest pairwise distance
    /// during the step − min_separation` (m; the UAVs move linearly within
    /// the step), `None` without a separation constraint (or with one UAV).
    pub separation_margin: Option<f64>,
}

impl StepRecord {
    /// Target-location error averaged over the targets (m).
    pub fn mean_error(&self) -> f64 {
        self.targets.iter().map(|t| t.position_error()).sum::<f64>() / self.targets.len() as f64
    }

    /// `tr(P)` summed over the targets.
    pub fn total_cov_trace(&self) -> f64 {
        self.targets.iter().map(|t| t.cov_trace()).sum()
    }
}

/// Everything one run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// Run index within its study (0 for a single simulation).
    pub run: usize,
    /// Seed of the run's random generator.
    pub seed: u64,
    /// Records of steps `0..=N`.
    pub records: Vec<StepRecord>,
    /// Wall-clock time of the whole run.
    pub wall_time: Duration,
}

impl RunResult {
    /// The run's metric: mean over steps `1..=N` of the target-location
    /// error (averaged over targets), in m.
    pub fn mean_error(&self) -> f64 {
        let steps = &self.records[1..];
        steps.iter().map(StepRecord::mean_error).sum::<f64>() / steps.len().max(1) as f64
    }

    /// Target-location error at the last step (m).
    pub fn final_error(&self) -> f64 {
        self.records.last().map_or(f64::NAN, StepRecord::mean_error)
    }

    /// Mean over steps `1..=N` of `Σ_targets tr(P_k)`.
    pub fn mean_cov_trace(&self) -> f64 {
        let steps = &self.records[1..];
        steps.iter().map(StepRecord::total_cov_trace).sum::<f64>() / steps.len().max(1) as f64
    }

    /// Planning times of steps `1..=N`.
    pub fn plan_times(&self) -> impl Iterator<Item = Duration> + '_ {
        self.records
            .iter()
            .filter_map(|r| r.decision.as_ref().map(|d| d.plan_time))
    }

    /// Mean planning time per step.
    pub fn mean_plan_time(&self) -> Duration {
        let n = self.records.len().saturating_sub(1).max(1) as u32;
        self.plan_times().sum::<Duration>() / n
    }

    /// Longest planning time of a step.
    pub fn max_plan_time(&self) -> Duration {
        self.plan_times().max().unwrap_or_default()
    }

    /// The run's smallest clearance to a no-fly disc over steps `0..=N`
    /// (m; negative: a UAV entered a disc), `None` without no-fly discs.
    pub fn min_clearance(&self) -> Option<f64> {
        self.records
            .iter()
            .filter_map(|r| r.clearance)
            .reduce(f64::min)
    }

    /// The run's smallest separation margin over steps `0..=N` (m;
    /// negative: two UAVs came closer than `min_separation`), `None`
    /// without a separation constraint.
    pub fn min_separation_margin(&self) -> Option<f64> {
        self.records
            .iter()
            .filter_map(|r| r.separation_margin)
            .reduce(f64::min)
    }
}

/// The UAVs' ground positions in `problem`.
fn positions(problem: &Problem) -> Vec<Vector2<f64>> {
    problem
        .uavs
        .iter()
        .map(|u| Vector2::new(u.state.x, u.state.y))
        .collect()
}

/// The closed loop: truth, tracker and UAVs, advanced one step at a time.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    /// Current UAV states and beliefs, in the form the planner sees.
    problem: Problem,
    models: Vec<TargetModel>,
    /// Square roots of the process-noise covariances.
    q_sqrt: Vec<Matrix4<f64>>,
    truth: Vec<Vector4<f64>>,
    warm: Option<Plan>,
    warm_start: bool,
    view: PlannerView,
    step: usize,
    /// UAV positions at the start of the last step flown (the current ones
    /// before the first step).
    previous: Vec<Vector2<f64>>,
}

impl ClosedLoop {
    /// Starts a loop from `initial` with the given true target states
    /// (one per target).
    pub fn with_truth(
        initial: &Problem,
        truth: Vec<Vector4<f64>>,
        warm_start: bool,
    ) -> Result<Self, InputError> {
        if truth.len() != initial.targets.len() {
            return Err(InputError::new(
                "truth",
                format!(
                    "expected {} target states, got {}",
                    initial.targets.len(),
                    truth.len()
                ),
            ));
        }
        if truth.iter().any(|t| !t.iter().all(|v| v.is_finite())) {
            return Err(InputError::new("truth", "must be finite"));
        }
        let models: Vec<TargetModel> = (0..initial.targets.len())
            .map(|i| initial.target_model(i))
            .collect();
        let q_sqrt = models
            .iter()
            .map(|m| sqrt_psd4(&m.q().to_matrix()))
            .collect();
        Ok(Self {
            problem: initial.clone(),
            models,
            q_sqrt,
            truth,
            warm: None,
            warm_start,
            view: PlannerView::Aware,
            step: 0,
            previous: positions(initial),
        })
    }

    /// The same loop with the planner seeing the problem as `view` says
    /// (see the module documentation); the truth is unchanged.
    pub fn with_planner_view(mut self, view: PlannerView) -> Self {
        self.view = view;
        self
    }

    /// What the planner knows of the environment.
    pub fn planner_view(&self) -> PlannerView {
        self.view
    }

    /// Starts a loop whose true initial target states are
    /// `χ_0 = ξ_0 + L_0 n_i` (`L_0` the lower Cholesky factor of `P_0`,
    /// `n_i` the standard-normal draw of target `i`), i.e. `χ_0 ~ N(ξ_0, P_0)`.
    pub fn new(
        initial: &Problem,
        draws: &[Vector4<f64>],
        warm_start: bool,
    ) -> Result<Self, InputError> {
        if draws.len() != initial.targets.len() {
            return Err(InputError::new(
                "draws",
                format!(
                    "expected {} draws, got {}",
                    initial.targets.len(),
                    draws.len()
                ),
            ));
        }
        let truth = initial
            .targets
            .iter()
            .zip(draws)
            .map(|(t, n)| t.mean + sqrt_psd4(&t.cov) * n)
            .collect();
        Self::with_truth(initial, truth, warm_start)
    }

    /// The current problem (UAV states and beliefs) in the real
    /// environment.
    pub fn problem(&self) -> &Problem {
        &self.problem
    }

    /// Current true target states.
    pub fn truth(&self) -> &[Vector4<f64>] {
        &self.truth
    }

    /// Current step index.
    pub fn step(&self) -> usize {
        self.step
    }

    /// The current state as a record (no decision attached). Its clearance
    /// and separation margin are those of the last step flown (spec §9,
    /// v3: the segments from the positions at its start to the current
    /// ones); before the first step, those of the current positions.
    pub fn record(&self) -> StepRecord {
        let env = &self.problem.environment;
        let now = positions(&self.problem);
        StepRecord {
            step: self.step,
            targets: self
                .problem
                .targets
                .iter()
                .zip(&self.truth)
                .map(|(b, t)| TargetRecord {
                    truth: *t,
                    estimate: b.mean,
                    cov: b.cov,
                })
                .collect(),
            uavs: self.problem.uavs.iter().map(|u| u.state).collect(),
            decision: None,
            clearance: self
                .previous
                .iter()
                .zip(&now)
                .filter_map(|(a, b)| env.path_clearance(*a, *b))
                .reduce(f64::min),
            separation_margin: env.separation_margin(&self.previous, &now),
        }
    }

    /// One step of the loop with the given standard-normal draws (see the
    /// module documentation). Returns the record of the new step.
    /// The planner is called once per step with the current problem and
    /// keeps its workspace between the calls; a step whose planner stopped
    /// at its time limit still applies the first control of the best plan
    /// it returned (the status is in the step's [`Decision`]).
    pub fn advance(&mut self, planner: &mut dyn Planner, noise: &StepNoise) -> Result<StepRecord> {
        let (nu, nt) = (self.problem.uavs.len(), self.problem.targets.len());
        if noise.process.len() != nt || noise.measurement.len() != nt * nu {
            return Err(InputError::new(
                "noise",
                format!("expected {nt} process and {} measurement draws", nt * nu),
            )
            .into());
        }
        // 1. Plan.
        let warm = if self.warm_start {
            self.warm.as_ref()
        } else {
            None
        };
        let blind;
        let seen = match self.view {
            PlannerView::Aware => &self.problem,
            PlannerView::Blind => {
                blind = self.problem.without_environment();
                &blind
            }
        };
        let t0 = Instant::now();
        let outcome = planner.plan(seen, warm)?;
        let plan_time = t0.elapsed();
        let plan = outcome.plan;
        if plan.controls.len() != nu || plan.controls.iter().any(|row| row.is_empty()) {
            return Err(InputError::new(
                "planner",
                format!(
                    "planner '{}' returned a plan of the wrong shape",
                    outcome.solver
                ),
            )
            .into());
        }
        // 2.–5. Apply the first controls, move, measure, filter.
        let first: Vec<Control> = plan.controls.iter().map(|row| row[0]).collect();
        let controls = self.apply(&first, noise)?;
        // Warm start of the next solve: the plan shifted by one step.
        self.warm = Some(shift(&plan));
        self.step += 1;
        let mut rec = self.record();
        rec.decision = Some(Decision {
            controls,
            objective: outcome.objective,
            status: outcome.status,
            plan_time,
        });
        Ok(rec)
    }
}

impl ClosedLoop {
    /// Steps 2–5 of the loop (see the module documentation) with the given
    /// controls, one per UAV: every UAV flies its control (clamped into the
    /// control box), the truth moves, every UAV measures, the tracker
    /// predicts and updates. Returns the controls as applied. Does not
    /// advance the planning state (warm start, step index).
    pub fn apply(&mut self, controls: &[Control], noise: &StepNoise) -> Result<Vec<Control>> {
        let (nu, nt) = (self.problem.uavs.len(), self.problem.targets.len());
        if controls.len() != nu {
            return Err(InputError::new(
                "controls",
                format!("expected {nu} controls, got {}", controls.len()),
            )
            .into());
        }
        if noise.process.len() != nt || noise.measurement.len() != nt * nu {
            return Err(InputError::new(
                "noise",
                format!("expected {nt} process and {} measurement draws", nt * nu),
            )
            .into());
        }
        let physics: Physics = self.problem.physics();
        let fusion = Fusion::new(nu);
        self.previous = positions(&self.problem);
        // 2. Apply the controls (inside the control box).
        let mut applied = Vec::with_capacity(nu);
        for (uav, &u) in self.problem.uavs.iter_mut().zip(controls) {
            if !(u.accel.is_finite() && u.bank.is_finite()) {
                return Err(NumericalError::NotFinite("planned control").into());
            }
            let lim = &uav.limits;
            let u = Control {
                accel: u.accel.clamp(-lim.accel_max, lim.accel_max),
                bank: u.bank.clamp(-lim.bank_max, lim.bank_max),
            };
            uav.state = physics.step_control(&uav.state, u, lim);
            applied.push(u);
        }
        // 3. Truth moves.
        for ((t, m), (l, n)) in self
            .truth
            .iter_mut()
            .zip(&self.models)
            .zip(self.q_sqrt.iter().zip(&noise.process))
        {
            *t = m.propagate(t) + l * n;
        }
        // 4.–5. Measure, predict, update.
        let uavs = &self.problem.uavs;
        for (i, (belief, model)) in self
            .problem
            .targets
            .iter_mut()
            .zip(&self.models)
            .enumerate()
        {
            let mean_p = model.propagate(&belief.mean);
            let cov_p = model.predict(&Sym4::from_matrix(&belief.cov));
            let p_true = Vector2::new(self.truth[i][0], self.truth[i][1]);
            let p_pred = Vector2::new(mean_p[0], mean_p[1]);
            // Each UAV: its measurement of the truth (R at the true
            // position) and its term in the tracker's fusion (R at the
            // predicted position).
            let terms: Vec<_> = uavs
                .iter()
                .enumerate()
                .map(|(j, uav)| {
                    let pos = Vector2::new(uav.state.x, uav.state.y);
                    // Coverage at the true position (spec §9, §10): an
                    // occluded UAV, or one whose footprint misses the
                    // target, gets no measurement.
                    let z = physics
                        .observe(&uav.sensor, uav.altitude, pos, uav.state.heading, p_true)
                        .map(|r| p_true + cholesky2(&unpack2(r)) * noise.measurement[i * nu + j]);
                    match z {
                        Some(z) => {
                            let r = physics.noise(&uav.sensor, uav.altitude, pos, p_pred);
                            (fusion.term(Some(r)), z)
                        }
                        // No measurement: the tracker skips this update.
                        None => (None, Vector2::zeros()),
                    }
                })
                .collect();
            let fused = fusion.fuse_measurements(&terms);
            let (post, gain) = cov_p.update_with_gain(fused.map(|(r, _)| r));
            belief.mean = match fused {
                Some((_, z_eff)) => update_mean(&mean_p, &gain, &z_eff),
                None => mean_p,
            };
            belief.cov = post.to_matrix();
            if !(belief.mean.iter().all(|v| v.is_finite())
                && belief.cov.iter().all(|v| v.is_finite()))
            {
                return Err(NumericalError::NotFinite("tracker state").into());
            }
        }
        Ok(applied)
    }
}

/// The plan advanced by one step: controls `1..H` followed by a copy of the
/// last one.
pub fn shift(plan: &Plan) -> Plan {
    Plan {
        controls: plan
            .controls
            .iter()
            .map(|row| {
                let mut r: Vec<Control> = row.iter().skip(1).copied().collect();
                if let Some(last) = row.last() {
                    r.push(*last);
                }
                r
            })
            .collect(),
    }
}

/// Simulates one run of `settings.steps` steps with every random number
/// drawn from `ChaCha8Rng::seed_from_u64(seed)`: first the initial truth of
/// every target, then per step a [`StepNoise`]. One planner (and its
/// workspace) serves every step.
pub fn simulate_seeded(
    initial: &Problem,
    planner: &mut dyn Planner,
    settings: &SimSettings,
    seed: u64,
) -> Result<RunResult> {
    settings.validate()?;
    let t0 = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let draws: Vec<Vector4<f64>> = initial
        .targets
        .iter()
        .map(|_| standard_normal4(&mut rng))
        .collect();
    let mut cl = ClosedLoop::new(initial, &draws, settings.warm_start)?
        .with_planner_view(settings.planner_view);
    // (`settings.steps` is at most MAX_STEPS; grown as the run goes.)
    let mut records = Vec::with_capacity(settings.steps.min(4096) + 1);
    records.push(cl.record());
    let mut noise = StepNoise::zeros(initial.targets.len(), initial.uavs.len());
    for _ in 0..settings.steps {
        noise.fill(&mut rng);
        records.push(cl.advance(planner, &noise)?);
    }
    Ok(RunResult {
        run: 0,
        seed,
        records,
        wall_time: t0.elapsed(),
    })
}

/// Run `run` of a study with master seed `master`
/// (seed [`run_seed`]`(master, run)`); `simulate(p, pl, s, m, 0)` is the
/// single simulation of the `simulate` command.
pub fn simulate(
    initial: &Problem,
    planner: &mut dyn Planner,
    settings: &SimSettings,
    master: u64,
    run: usize,
) -> Result<RunResult> {
    let mut r = simulate_seeded(initial, planner, settings, run_seed(master, run))?;
    r.run = run;
    Ok(r)
}
