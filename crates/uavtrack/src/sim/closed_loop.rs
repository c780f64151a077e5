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
//! environment. [`PlannerView::BlindSensing`] likewise hides the sensing
//! limits of spec §10 ([`Problem::without_sensing_limits`]: the planner
//! expects every UAV to see every visible target with `Pd = 1`) while the
//! scans keep their footprints, misses and false alarms;
//! [`PlannerView::BlindAll`] hides both.
//!
//! **Sensing (spec §10).** Step 4 only measures the targets a UAV covers
//! at their true positions (footprint and line of sight), each detected
//! with probability `Pd` (the step's detection draws), and adds the UAV's
//! false alarms, area-uniform over its footprint. With the `known`
//! association step 5 is the fused update above. With `gnn` each UAV's
//! scan, in UAV order, is associated with the tracks as the previous
//! UAVs' scans left them (chi-square gate, optimal global nearest
//! neighbour; [`super::association`]) and each track with a measurement is
//! updated with it (`R` at the track's position); without sensing limits
//! and with `known` the draws and the numbers are those of spec §5.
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

use super::association::{self, TrackGate};
use super::metrics::{self, OSPA_CUTOFF};
use super::noise::{StepNoise, cholesky2, run_seed, sqrt_psd4, standard_normal4};
use crate::error::{InputError, NumericalError, Result};
use crate::filter::{Fusion, Sym4, update_mean};
use crate::model::sensor::{Sym2, unpack2};
use crate::model::{Control, Footprint, Physics, TargetModel, UavState};
use crate::outcome::{Planner, SolveStatus};
use crate::plan::Plan;
use crate::problem::{Association, Problem};
use nalgebra::{Matrix4, Vector2, Vector4};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::time::{Duration, Instant};

/// What the planner of the closed loop knows of the environment (spec §9)
/// and of the sensing limits (spec §10).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlannerView {
    /// The planner solves the problem as it is (the default).
    #[default]
    Aware,
    /// The planner solves the problem without wind, obstacles or separation
    /// ([`Problem::without_environment`]); the truth still has them.
    Blind,
    /// The planner solves the problem without sensing limits
    /// ([`Problem::without_sensing_limits`]: unlimited footprints, `Pd = 1`);
    /// the scans still have them.
    BlindSensing,
    /// Both: no environment and no sensing limits.
    BlindAll,
}

impl PlannerView {
    /// [`PlannerView::Blind`] when `blind`, else [`PlannerView::Aware`]
    /// (a front end's `--blind` / `blind=True`).
    pub fn blind_if(blind: bool) -> Self {
        if blind { Self::Blind } else { Self::Aware }
    }

    /// `"aware"`, `"blind"` (to the environment), `"blind-sensing"` or
    /// `"blind-all"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Aware => "aware",
            Self::Blind => "blind",
            Self::BlindSensing => "blind-sensing",
            Self::BlindAll => "blind-all",
        }
    }

    /// The view of a front end's `--blind-to` value: `"environment"`,
    /// `"sensing"` or `"all"` (`None` for anything else).
    pub fn blind_to(what: &str) -> Option<Self> {
        match what {
            "environment" => Some(Self::Blind),
            "sensing" => Some(Self::BlindSensing),
            "all" => Some(Self::BlindAll),
            _ => None,
        }
    }

    /// Whether the planner ignores the environment.
    pub fn ignores_environment(self) -> bool {
        matches!(self, Self::Blind | Self::BlindAll)
    }

    /// Whether the planner ignores the sensing limits.
    pub fn ignores_sensing(self) -> bool {
        matches!(self, Self::BlindSensing | Self::BlindAll)
    }

    /// The problem a planner of this view solves for the true `problem`.
    /// `None` for [`PlannerView::Aware`] (the problem itself).
    pub fn seen(self, problem: &Problem) -> Option<Problem> {
        match self {
            Self::Aware => None,
            Self::Blind => Some(problem.without_environment()),
            Self::BlindSensing => Some(problem.without_sensing_limits()),
            Self::BlindAll => Some(problem.without_environment().without_sensing_limits()),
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
    /// OSPA distance (order 2, cut-off [`OSPA_CUTOFF`], m) between the
    /// tracks' positions `G ξ_k` and the true positions `G χ_k` (spec §10).
    pub ospa: f64,
    /// Whether some track is closer to another target's true position than
    /// to its own (spec §10).
    pub swap: bool,
    /// What the scans of the step flown held and did (zero at step 0).
    pub scans: ScanCounts,
}

/// What the UAVs' scans of one step held and did (spec §10).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ScanCounts {
    /// (UAV, target) pairs where the UAV covers the target at its true
    /// position (footprint and line of sight): the detections of a sensor
    /// with `Pd = 1`.
    pub covered: usize,
    /// Covered pairs whose detection was missed (probability `1 − Pd`).
    pub missed: usize,
    /// False alarms in the scans (`Poisson(clutter_rate)` per UAV).
    pub false_alarms: usize,
    /// False alarms that updated a track (association `gnn`).
    pub false_updates: usize,
}

impl ScanCounts {
    /// Missed detections over covered pairs; `None` when no pair was
    /// covered.
    pub fn missed_share(&self) -> Option<f64> {
        (self.covered > 0).then(|| self.missed as f64 / self.covered as f64)
    }
}

impl std::ops::AddAssign for ScanCounts {
    fn add_assign(&mut self, o: Self) {
        self.covered += o.covered;
        self.missed += o.missed;
        self.false_alarms += o.false_alarms;
        self.false_updates += o.false_updates;
    }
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

    /// Mean over steps `1..=N` of the OSPA distance (m; spec §10).
    pub fn mean_ospa(&self) -> f64 {
        let steps = &self.records[1..];
        steps.iter().map(|r| r.ospa).sum::<f64>() / steps.len().max(1) as f64
    }

    /// Number of steps among `1..=N` with a swap (spec §10).
    pub fn swaps(&self) -> usize {
        self.records[1..].iter().filter(|r| r.swap).count()
    }

    /// The scans of steps `1..=N` added up.
    pub fn scans(&self) -> ScanCounts {
        let mut c = ScanCounts::default();
        for r in &self.records[1..] {
            c += r.scans;
        }
        c
    }

    /// Share of the covered (UAV, target) pairs of steps `1..=N` whose
    /// detection was missed; `None` when no pair was ever covered.
    pub fn missed_share(&self) -> Option<f64> {
        self.scans().missed_share()
    }

    /// Number of false alarms that updated a track over steps `1..=N`.
    pub fn false_updates(&self) -> usize {
        self.scans().false_updates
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
    /// The scans of the last step flown (zero before the first step).
    scans: ScanCounts,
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
        initial.validate_tracker()?;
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
            scans: ScanCounts::default(),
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
        let tracks: Vec<Vector2<f64>> = self
            .problem
            .targets
            .iter()
            .map(|b| Vector2::new(b.mean[0], b.mean[1]))
            .collect();
        let truths: Vec<Vector2<f64>> = self
            .truth
            .iter()
            .map(|t| Vector2::new(t[0], t[1]))
            .collect();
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
            ospa: metrics::ospa(&tracks, &truths, OSPA_CUTOFF),
            swap: metrics::has_swap(&tracks, &truths),
            scans: self.scans,
        }
    }

    /// One step of the loop with the given standard-normal draws (see the
    /// module documentation). Returns the record of the new step.
    /// The planner is called once per step ([`Planner::plan_step`]) with the current problem and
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
        let blind = self.view.seen(&self.problem);
        let seen = blind.as_ref().unwrap_or(&self.problem);
        let t0 = Instant::now();
        let outcome = planner.plan_step(seen, warm)?;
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
        if noise.detection.len() != nt * nu || noise.clutter.len() != nu {
            return Err(InputError::new(
                "noise",
                format!("expected {} detection draws and {nu} scans", nt * nu),
            )
            .into());
        }
        let physics: Physics = self.problem.physics();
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
        self.scans = match self.problem.tracker.association {
            Association::Known => self.update_labelled(&physics, noise)?,
            Association::Gnn => self.update_unlabelled(&physics, noise)?,
        };
        Ok(applied)
    }

    /// Whether UAV `j`'s scan detects target `i` it covers: the step's
    /// detection draw below `Pd` (always with `Pd = 1`; spec §10).
    fn detected(&self, noise: &StepNoise, i: usize, j: usize) -> bool {
        let pd = self.problem.uavs[j].sensor.detection_probability;
        pd >= 1.0 || noise.detection[i * self.problem.uavs.len() + j] < pd
    }

    /// Steps 4–5 with labelled measurements (spec §5): each target's
    /// detections fused into one update of its track.
    fn update_labelled(&mut self, physics: &Physics, noise: &StepNoise) -> Result<ScanCounts> {
        let nu = self.problem.uavs.len();
        let fusion = Fusion::new(nu);
        let mut scans = ScanCounts::default();
        let mut terms = Vec::with_capacity(nu);
        for i in 0..self.problem.targets.len() {
            let model = &self.models[i];
            let belief = &self.problem.targets[i];
            let mean_p = model.propagate(&belief.mean);
            let cov_p = model.predict(&Sym4::from_matrix(&belief.cov));
            let p_true = Vector2::new(self.truth[i][0], self.truth[i][1]);
            let p_pred = Vector2::new(mean_p[0], mean_p[1]);
            // Each UAV: its measurement of the truth (R at the true
            // position) and its term in the tracker's fusion (R at the
            // predicted position).
            terms.clear();
            for (j, uav) in self.problem.uavs.iter().enumerate() {
                let pos = Vector2::new(uav.state.x, uav.state.y);
                // Coverage at the true position (spec §9, §10): an
                // occluded UAV, or one whose footprint misses the target,
                // gets no measurement; a covering one detects it with
                // probability Pd.
                let covered =
                    physics.observe(&uav.sensor, uav.altitude, pos, uav.state.heading, p_true);
                let z = match covered {
                    Some(r) => {
                        scans.covered += 1;
                        if self.detected(noise, i, j) {
                            Some(p_true + cholesky2(&unpack2(r)) * noise.measurement[i * nu + j])
                        } else {
                            scans.missed += 1;
                            None
                        }
                    }
                    None => None,
                };
                terms.push(match z {
                    Some(z) => {
                        let r = physics.noise(&uav.sensor, uav.altitude, pos, p_pred);
                        (fusion.term(Some(r)), z)
                    }
                    // No measurement: the tracker skips this update.
                    None => (None, Vector2::zeros()),
                });
            }
            let fused = fusion.fuse_measurements(&terms);
            let (post, gain) = cov_p.update_with_gain(fused.map(|(r, _)| r));
            let belief = &mut self.problem.targets[i];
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
        Ok(scans)
    }

    /// Steps 4–5 with unlabelled scans (spec §10): every track predicted,
    /// then each UAV's scan (its detections and false alarms) associated
    /// by global nearest neighbour with the tracks as the previous UAVs'
    /// scans left them, and each track updated with its measurement.
    fn update_unlabelled(&mut self, physics: &Physics, noise: &StepNoise) -> Result<ScanCounts> {
        let nt = self.problem.targets.len();
        let nu = self.problem.uavs.len();
        let gamma = association::gate(self.problem.tracker.gate_probability);
        let mut means: Vec<Vector4<f64>> = Vec::with_capacity(nt);
        let mut covs: Vec<Sym4> = Vec::with_capacity(nt);
        for (belief, model) in self.problem.targets.iter().zip(&self.models) {
            means.push(model.propagate(&belief.mean));
            covs.push(model.predict(&Sym4::from_matrix(&belief.cov)));
        }
        let mut scans = ScanCounts::default();
        let mut scan: Vec<Vector2<f64>> = Vec::new();
        // The target of each measurement of the scan (`None`: false alarm).
        let mut origin: Vec<Option<usize>> = Vec::new();
        let mut gates: Vec<TrackGate> = Vec::with_capacity(nt);
        let mut noises: Vec<Sym2> = Vec::with_capacity(nt);
        for (j, uav) in self.problem.uavs.iter().enumerate() {
            let pos = Vector2::new(uav.state.x, uav.state.y);
            let heading = uav.state.heading;
            scan.clear();
            origin.clear();
            for i in 0..nt {
                let p_true = Vector2::new(self.truth[i][0], self.truth[i][1]);
                if let Some(r) = physics.observe(&uav.sensor, uav.altitude, pos, heading, p_true) {
                    scans.covered += 1;
                    if self.detected(noise, i, j) {
                        scan.push(p_true + cholesky2(&unpack2(r)) * noise.measurement[i * nu + j]);
                        origin.push(Some(i));
                    } else {
                        scans.missed += 1;
                    }
                }
            }
            for uv in &noise.clutter[j] {
                scan.push(false_alarm(&uav.sensor.footprint, pos, heading, *uv));
                origin.push(None);
                scans.false_alarms += 1;
            }
            if scan.is_empty() {
                continue;
            }
            gates.clear();
            noises.clear();
            for (m, c) in means.iter().zip(&covs) {
                let p = Vector2::new(m[0], m[1]);
                let r = physics.noise(&uav.sensor, uav.altitude, pos, p);
                gates.push(TrackGate {
                    position: p,
                    s: [c.0[0] + r[0], c.0[1] + r[1], c.0[4] + r[2]],
                });
                noises.push(r);
            }
            for (i, k) in association::gnn(&gates, &scan, gamma)
                .into_iter()
                .enumerate()
            {
                let Some(k) = k else { continue };
                let (post, gain) = covs[i].update_with_gain(Some(noises[i]));
                means[i] = update_mean(&means[i], &gain, &scan[k]);
                covs[i] = post;
                if origin[k].is_none() {
                    scans.false_updates += 1;
                }
            }
        }
        for ((belief, m), c) in self.problem.targets.iter_mut().zip(means).zip(covs) {
            belief.mean = m;
            belief.cov = c.to_matrix();
            if !(belief.mean.iter().all(|v| v.is_finite())
                && belief.cov.iter().all(|v| v.is_finite()))
            {
                return Err(NumericalError::NotFinite("tracker state").into());
            }
        }
        Ok(scans)
    }
}

/// The ground position of a false alarm of a sensor with footprint `fp`
/// at ground position `uav` on a UAV of heading `heading` (rad), from its
/// two uniforms `uv` in `[0, 1)` ([`StepNoise::clutter`]): ground range
/// `max_range √u` and bearing `fov (v − ½)` about the footprint's axis, so
/// that the false alarms are area-uniform over the sector (spec §10).
pub fn false_alarm(
    fp: &Footprint,
    uav: Vector2<f64>,
    heading: f64,
    uv: Vector2<f64>,
) -> Vector2<f64> {
    let range = fp.max_range * uv.x.sqrt();
    let bearing = heading + fp.fov_center + fp.fov * (uv.y - 0.5);
    uav + range * Vector2::new(bearing.cos(), bearing.sin())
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
    let sensors: Vec<_> = initial.uavs.iter().map(|u| u.sensor).collect();
    let mut noise = StepNoise::for_sensors(initial.targets.len(), &sensors);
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
