//! The local solver: one run of a selectable algorithm from one start.
//!
//! The problem is `min J(u)` over the control box. The speed clamp of the
//! kinematics makes `J` non-smooth in the controls exactly where optima tend
//! to lie (speeds at `V_min` or `V_max`), so the smooth algorithms work in the
//! speeds parametrisation ([`crate::Parametrization::Speeds`]) over the speed
//! tube (see [`super::projection`]): the clamped model flies exactly the
//! speed sequences of the tube, and `J` is smooth there. Starts are given in
//! controls and mapped to the speeds the clamped model flies; results are
//! mapped back with `a_k = (V_{k+1} − V_k) / T`, clamped into `±a_max`
//! against rounding, and `J` is re-evaluated on the returned controls.
//!
//! # Environment: occluders, no-fly discs, separation (spec §9), footprints (spec §10)
//!
//! Without them a solve is one run of the algorithm on `J`. With them it is
//! a sequence of *stages* ([`LocalSolver::solve_until`]), each a run of the
//! algorithm from the previous stage's point on the working objective of
//! [`crate::objective`]:
//!
//! * **continuation on the coverage.** With occluders or footprints, the
//!   [`LocalSettings::smoothing_stages`] smoothing stages use the smoothed
//!   visibility `σ((d − r)/w)` and the smoothed footprint (the same
//!   logistic of the margins to its range and its edge rays,
//!   [`crate::model::Footprint::smoothed`]) of widths `w = w₀, w₀/4,
//!   w₀/16, …` ([`LocalSettings::occlusion_smoothing`] `= w₀`), so that
//!   the gradient sees the occluders and the footprints' edges from afar
//!   and a detour that clears a line of sight, or a turn that brings a
//!   target into the footprint, can be found. The stages before the last
//!   kind only steer: at most [`LocalSettings::stage_iter`] iterations
//!   each. The last kind of stage
//!   is the finest smoothing stage, or, with [`LocalSettings::polish`], the
//!   exact visibility (on the piecewise-constant visibility a quasi-Newton
//!   run polishes within one piece, mostly in failing line searches); each
//!   of its runs is limited to [`LocalSettings::polish_iter`] iterations;
//! * **augmented Lagrangian on the constraints.** With no-fly discs or a
//!   separation, every stage minimises `J + Ψ(p; λ, ρ)`
//!   ([`crate::objective::constraints`]: the UAVs' segments against the
//!   discs and the pairs' closest approach in every step) on the
//!   constraints tightened by [`LocalSettings::constraint_margin`] `δ`;
//!   after each stage the multipliers are updated, `λ ← max(0, λ + ρ ĝ)`,
//!   and `ρ` grows tenfold when the largest tightened violation has not
//!   fallen to a quarter.
//!
//! The inner tolerance of the steering stages tightens tenfold per stage
//! from `1e-4`, as in OpEn's ALM: they need not be solved accurately; the
//! last kind of stage is solved to [`LocalSettings::tolerance`]. Every
//! stage also ends on the progress test of
//! [`LocalSettings::stall_tolerance`] (five iterations that lower the
//! working objective by a negligible fraction). The solve ends at the
//! first stage of the last kind after which the tightened constraints hold
//! to `δ/2` (that stage's plan keeps a margin of at least `δ/2` from every
//! constraint) or the multipliers have settled, `max_c |Δλ_c| / ρ ≤ δ/2`,
//! with that run's status, or after [`LocalSettings::max_stages`] stages
//! with status `iteration_limit`.
//!
//! **Receding horizon.** [`LocalSolver::solve_warm`] starts from the
//! multipliers and `ρ` of the solve one step before, shifted by one step,
//! and goes straight to the last kind of stage: with a warm plan (the
//! previous plan shifted) the multipliers are nearly settled and one stage
//! usually ends the solve. When the warm solve ends infeasible (the shifted
//! plan can start deep inside a constraint) the cold continuation runs from
//! the same start and the better result is kept.
//!
//! After every stage the plan is checked against the exact model: its exact
//! `J` and its violation (spec §9). The result is the best plan met —
//! the start and every stage's — ranked feasible first (those keeping
//! `δ/2` from every constraint before those that only touch one), then by
//! exact `J` (infeasible ones by violation), so a penalty method that stops with the
//! constraints still violated is reported as such
//! ([`LocalResult::violation`]), never as feasible.
//!
//! # Scaling
//!
//! The algorithms iterate in scaled variables `w = d ∘ z`: speeds (or
//! accelerations) as they are, banks multiplied by `g T` in the speeds
//! formulation (by `g` in the controls formulation). A bank change `δφ`
//! turns the heading by `g T δφ / V` per step and so displaces the later
//! positions by about `g T² δφ` per step, as a speed change `δV` displaces
//! them by `T δV`: in these units the curvatures of `J` along speeds and
//! banks are closer (at the best plan of the `paper` preset the typical
//! diagonal entry of `∇²J` is about 10³ times larger for banks in radians
//! than for speeds, and about 10 times after scaling), which makes gradient
//! steps, PANOC's step size and the first BFGS model sensible: scaling cut
//! the median iterations of `pqn` on `paper` from 55 to 28 and of `panoc`
//! from 770 to 80.

use super::panoc::{self, Guard};
use super::projection::{ControlBox, FeasibleSet, SpeedsSet, projected_gradient_norm};
use super::qn::{QnLimits, QnObjective, QnWorkspace};
use crate::error::InputError;
use crate::error::Result as LibResult;
use crate::objective::constraints::Penalty;
use crate::objective::{NboObjective, Parametrization};
use crate::outcome::{
    Deadline, LocalStats, PlanOutcome, Planner, ProblemShape, SolveStatus, SolverStats,
    check_time_limit,
};
use crate::plan::Plan;
use crate::problem::Problem;
use optimization_engine::panoc::PANOCCache;
use std::fmt;
use std::str::FromStr;
use std::time::{Duration, Instant};

/// The smallest [`LocalSettings::stall_tolerance`] of the `local` planner
/// ([`LocalPlanner`]), whose single start gets the full iteration budget
/// on its last stages: in the receding-horizon loop on `urban` (runs 0–11
/// of 100 steps, one thread) `1e-5` cut its evaluations per step from
/// about 1800 (no progress test) and 220 (`1e-7`) to 51 at the same mean
/// error, 2.46 m (BENCHMARKS.md, "Fast constrained planning").
pub const LOCAL_PLANNER_STALL: f64 = 1e-5;

/// PANOC's fixed-point residual `‖w − P(w − γ∇J)‖₂` is compared with this
/// fraction of [`LocalSettings::tolerance`] (its step `γ ≈ 0.95 / L` is
/// below one on these problems, so its residual is smaller than the unit-step
/// stationarity).
const PANOC_TOLERANCE_FACTOR: f64 = 0.1;

/// Local optimisation algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Algorithm {
    /// `panoc`: OpEn's PANOC (forward–backward envelope with L-BFGS
    /// directions) on the speeds parametrisation, with the exact speed-tube
    /// projection.
    Panoc,
    /// `pqn`: active-set projected quasi-Newton (gradient projection for the
    /// face, dense damped BFGS on the face) on the speeds parametrisation;
    /// see [`super::qn`].
    Pqn,
    /// `box`: the same quasi-Newton method directly on the control box with
    /// the clamped model (non-smooth where the clamp binds): the naive
    /// formulation, a baseline.
    Box,
}

impl Algorithm {
    /// Every algorithm, in the order of [`Algorithm::name`] listings.
    pub const ALL: &'static [Algorithm] = &[Algorithm::Panoc, Algorithm::Pqn, Algorithm::Box];

    /// Name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Panoc => "panoc",
            Algorithm::Pqn => "pqn",
            Algorithm::Box => "box",
        }
    }

    /// One-line description.
    pub fn description(self) -> &'static str {
        match self {
            Algorithm::Panoc => {
                "OpEn PANOC on the speeds formulation with the exact speed-tube projection"
            }
            Algorithm::Pqn => {
                "active-set projected quasi-Newton (dense BFGS) on the speeds formulation"
            }
            Algorithm::Box => {
                "projected quasi-Newton on the plain control box with the speed clamp (baseline)"
            }
        }
    }

    /// The parametrisation the algorithm iterates in.
    pub fn parametrization(self) -> Parametrization {
        match self {
            Algorithm::Panoc | Algorithm::Pqn => Parametrization::Speeds,
            Algorithm::Box => Parametrization::Controls,
        }
    }
}

impl fmt::Display for Algorithm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Algorithm {
    type Err = InputError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Algorithm::ALL
            .iter()
            .copied()
            .find(|a| a.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Algorithm::ALL.iter().map(|a| a.name()).collect();
                InputError::new(
                    "algorithm",
                    format!(
                        "unknown local algorithm '{s}'; available: {}",
                        names.join(", ")
                    ),
                )
            })
    }
}

/// Settings of the local solver.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalSettings {
    /// Algorithm. Default [`Algorithm::Pqn`].
    pub algorithm: Algorithm,
    /// Stationarity tolerance. `pqn` and `box` have converged when
    /// `‖w − P(w − ∇J(w))‖_∞ ≤ tolerance` in the algorithm's scaled
    /// variables `w` (module docs; `P` the projection onto the feasible
    /// set). `panoc` stops on its own fixed-point residual
    /// `‖w − P(w − γ ∇J(w))‖₂ ≤ 0.1 · tolerance` (`γ` its step), which
    /// typically leaves the unit-step measure within a small multiple of
    /// `tolerance`; [`LocalResult::stationarity`] reports it. Default `1e-8`.
    pub tolerance: f64,
    /// Iteration limit. Default `1000`.
    pub max_iter: usize,
    /// Wall-clock limit of one solve; `None` (the default) for none. It is
    /// checked before every iteration and every line-search evaluation
    /// (`pqn`, `box`) or once per PANOC iteration (`panoc`); on expiry the
    /// better of the last iterate and the start is returned with status
    /// [`SolveStatus::TimeLimit`]. A time limit makes results depend on
    /// the machine's speed.
    pub time_limit: Option<Duration>,
    /// L-BFGS memory of `panoc`. Default `10`.
    pub lbfgs_memory: usize,
    /// Width `w₀` (m) of the first smoothed-occlusion stage (module docs):
    /// finite, > 0. Default `10`.
    pub occlusion_smoothing: f64,
    /// Smoothed-occlusion stages before the exact ones (widths `w₀`,
    /// `w₀/4`, …); `0` solves on the exact visibility only. Default `3`.
    pub smoothing_stages: usize,
    /// Margin `δ` (m) by which the solver tightens the no-fly discs and the
    /// separation: finite, ≥ 0. A converged solve keeps at least `δ/2`
    /// from every constraint. Default `1e-3`.
    pub constraint_margin: f64,
    /// Initial penalty parameter `ρ` of the augmented Lagrangian (per m² of
    /// violation): finite, > 0. Default `1`.
    pub penalty_initial: f64,
    /// Iteration limit of every run of the last kind of stage with an
    /// environment (the finest smoothing stage, or the exact visibility
    /// with [`Self::polish`]; the smaller of it and [`Self::max_iter`]):
    /// the steering stages brought the plan near a solution, and on the
    /// exact visibility `J` is only piecewise smooth (a run polishes within
    /// one piece). At least `1`. Default `100`.
    pub polish_iter: usize,
    /// Progress test of the stages with an environment (`pqn`, `box`): a
    /// run also ends (status [`SolveStatus::Stalled`] unless it meets the
    /// tolerance) when its last five iterations lowered the working
    /// objective by at most `stall_tolerance · max(1, |f|)` in all; `0`
    /// turns it off. Finite, ≥ 0. Default `1e-7`: on the finest smoothing
    /// stage and near an active constraint the projected quasi-Newton
    /// steps can zig-zag between faces for hundreds of evaluations at
    /// relative decreases of `1e-10` per iteration. Without an environment
    /// (one run on `J`) it is not used. The `local` planner
    /// ([`LocalPlanner`]) uses at least [`LOCAL_PLANNER_STALL`] (unless
    /// `0`).
    pub stall_tolerance: f64,
    /// Stages at most (smoothing stages and multiplier updates) with an
    /// environment: at least `1`. Default `20`.
    pub max_stages: usize,
    /// Iteration limit of the intermediate stages (the smoothing stages
    /// before the last kind of stage; the smaller of it and
    /// [`Self::max_iter`]): they only steer the continuation and the
    /// multipliers, and need not converge. At least `1`. Default `20`.
    pub stage_iter: usize,
    /// Whether an occluded scenario's solve ends with stages on the exact
    /// visibility (each limited to [`Self::polish_iter`] iterations);
    /// `false` (the default) ends it on the finest smoothing stage. On the
    /// exact, piecewise-constant visibility a quasi-Newton run polishes
    /// within one piece, mostly in failing line searches; the reported
    /// objective is the exact `J` either way.
    pub polish: bool,
}

impl Default for LocalSettings {
    fn default() -> Self {
        Self {
            algorithm: Algorithm::Pqn,
            tolerance: 1e-8,
            max_iter: 1000,
            time_limit: None,
            lbfgs_memory: 10,
            occlusion_smoothing: 10.0,
            smoothing_stages: 3,
            constraint_margin: 1e-3,
            penalty_initial: 1.0,
            polish_iter: 100,
            stall_tolerance: 1e-7,
            max_stages: 20,
            stage_iter: 20,
            polish: false,
        }
    }
}

impl LocalSettings {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), InputError> {
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(InputError::new(
                "tolerance",
                format!("must be finite and > 0, got {}", self.tolerance),
            ));
        }
        if self.max_iter == 0 {
            return Err(InputError::new("max_iter", "must be >= 1, got 0"));
        }
        check_time_limit("time_limit", self.time_limit)?;
        if self.lbfgs_memory == 0 {
            return Err(InputError::new("lbfgs_memory", "must be >= 1, got 0"));
        }
        if !(self.occlusion_smoothing.is_finite() && self.occlusion_smoothing > 0.0) {
            return Err(InputError::new(
                "occlusion_smoothing",
                format!("must be finite and > 0 m, got {}", self.occlusion_smoothing),
            ));
        }
        if self.smoothing_stages > MAX_SMOOTHING_STAGES {
            return Err(InputError::new(
                "smoothing_stages",
                format!(
                    "must be at most {MAX_SMOOTHING_STAGES}, got {}",
                    self.smoothing_stages
                ),
            ));
        }
        if !(self.constraint_margin.is_finite() && self.constraint_margin >= 0.0) {
            return Err(InputError::new(
                "constraint_margin",
                format!("must be finite and >= 0 m, got {}", self.constraint_margin),
            ));
        }
        if !(self.penalty_initial.is_finite() && self.penalty_initial > 0.0) {
            return Err(InputError::new(
                "penalty_initial",
                format!("must be finite and > 0, got {}", self.penalty_initial),
            ));
        }
        if !(self.stall_tolerance.is_finite() && self.stall_tolerance >= 0.0) {
            return Err(InputError::new(
                "stall_tolerance",
                format!("must be finite and >= 0, got {}", self.stall_tolerance),
            ));
        }
        if self.polish_iter == 0 {
            return Err(InputError::new("polish_iter", "must be >= 1, got 0"));
        }
        if self.max_stages == 0 {
            return Err(InputError::new("max_stages", "must be >= 1, got 0"));
        }
        if self.stage_iter == 0 {
            return Err(InputError::new("stage_iter", "must be >= 1, got 0"));
        }
        Ok(())
    }
}

/// Smoothing stages at most (the width shrinks fourfold per stage; beyond
/// this it would underflow any scenario's scale).
pub const MAX_SMOOTHING_STAGES: usize = 30;

/// Inner tolerance of the first stage with an environment (module docs).
const STAGE_TOLERANCE_START: f64 = 1e-4;

/// Growth of the penalty parameter when the violation has not fallen to a
/// quarter.
const PENALTY_GROWTH: f64 = 10.0;

/// Largest penalty parameter.
const PENALTY_MAX: f64 = 1e10;

/// Result of one local solve.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalResult {
    /// The best point, as controls (flat layout of [`crate::Plan::to_flat`]),
    /// inside the control box.
    pub x: Vec<f64>,
    /// `J(x)` of the returned controls.
    pub objective: f64,
    /// How the solve ended: [`SolveStatus::Converged`],
    /// [`SolveStatus::IterationLimit`], [`SolveStatus::TimeLimit`],
    /// [`SolveStatus::Stalled`] (`pqn`, `box`: no decrease possible in
    /// floating point before the tolerance was met) or
    /// [`SolveStatus::NumericalTrouble`] (a non-finite value). The point is
    /// the best one reached in every case.
    pub status: SolveStatus,
    /// Iterations of the algorithm.
    pub iterations: usize,
    /// Evaluations of `J` (with or without gradient).
    pub evaluations: usize,
    /// Final stationarity `‖w − P(w − ∇J(w))‖_∞` in the algorithm's scaled
    /// variables (see [`LocalSettings::tolerance`]).
    pub stationarity: f64,
    /// Wall-clock time of the solve.
    pub time: Duration,
    /// Violation (m) of the no-fly discs and the separation at `x`
    /// (spec §9): 0 when the plan is feasible.
    pub violation: f64,
    /// Stages run (module docs): 1 without an environment.
    pub stages: usize,
    /// Whether the plan keeps at least half the solver's
    /// [`LocalSettings::constraint_margin`] from every constraint (always
    /// without constraints): such plans rank before feasible plans that
    /// only touch a constraint ([`LocalResult::better_than`]).
    pub keeps_margin: bool,
}

impl LocalResult {
    /// Whether the plan keeps every constraint (spec §9).
    pub fn feasible(&self) -> bool {
        self.violation == 0.0
    }

    /// Whether this result is better than `other`: feasible plans that
    /// keep the margin ([`LocalResult::keeps_margin`]) first, then the
    /// other feasible ones, then infeasible ones; within the first two by
    /// the smaller objective, infeasible ones by the smaller violation,
    /// then objective; a finite objective beats a non-finite one. Ties are
    /// not better.
    pub fn better_than(&self, other: &LocalResult) -> bool {
        better(
            Rank::of(self.objective, self.violation, self.keeps_margin),
            Rank::of(other.objective, other.violation, other.keeps_margin),
        )
    }

    /// The result of two solves of one start run one after the other:
    /// `other` if it is [better](Self::better_than), else `self`, with the
    /// iterations, evaluations, stages and time of both.
    fn or_better(self, other: LocalResult) -> LocalResult {
        let (iterations, evaluations, stages, time) = (
            self.iterations + other.iterations,
            self.evaluations + other.evaluations,
            self.stages + other.stages,
            self.time + other.time,
        );
        let mut best = if other.better_than(&self) {
            other
        } else {
            self
        };
        best.iterations = iterations;
        best.evaluations = evaluations;
        best.stages = stages;
        best.time = time;
        best
    }
}

/// What [`LocalResult::better_than`] compares.
#[derive(Debug, Clone, Copy)]
struct Rank {
    /// 0: feasible with the margin, 1: feasible, 2: infeasible.
    tier: u8,
    violation: f64,
    objective: f64,
}

impl Rank {
    fn of(objective: f64, violation: f64, keeps_margin: bool) -> Self {
        let tier = if violation != 0.0 {
            2
        } else if !keeps_margin {
            1
        } else {
            0
        };
        Self {
            tier,
            violation,
            objective,
        }
    }
}

/// [`LocalResult::better_than`] on ranks.
fn better(a: Rank, b: Rank) -> bool {
    if a.tier != b.tier {
        return a.tier < b.tier;
    }
    if a.tier == 2 && a.violation != b.violation {
        return a.violation < b.violation || b.violation.is_nan();
    }
    a.objective < b.objective || !b.objective.is_finite() && a.objective.is_finite()
}

/// Distance (m) from an occluder's edge below which a line of sight of a
/// polished plan counts as touching it ([`LocalSolver::polish`]).
pub const SIGHT_GRAZE: f64 = 1e-6;

/// Where a staged solve begins.
#[derive(Debug, Clone, Copy)]
enum Begin<'a> {
    /// The first smoothing stage, a fresh penalty.
    Cold,
    /// The last kind of stage, the penalty of the solve one
    /// receding-horizon step before, shifted by one step.
    Warm(&'a Penalty),
    /// The exact visibility, the penalty of an earlier solve of the same
    /// problem (not shifted) or a fresh one.
    Polish(Option<&'a Penalty>),
    /// The smoothing stage one finer than the finest of the continuation
    /// (width `w₀ / 4^S`, `S` = [`LocalSettings::smoothing_stages`]) as the
    /// last kind of stage, with a penalty as [`Begin::Polish`]: the first
    /// part of [`LocalSolver::polish`].
    FinePolish(Option<&'a Penalty>),
}

/// A staged solve between two of its stages (module docs): the point, the
/// penalty, the best plan met so far and the counters, so that it can be
/// resumed on any [`LocalSolver`] of the same problem
/// ([`LocalSolver::screen`], [`LocalSolver::resume`]).
#[derive(Debug, Clone)]
pub struct Staged {
    /// The current point (controls).
    x: Vec<f64>,
    /// The penalty at the current point; `None` without constraints.
    penalty: Option<Penalty>,
    /// The best plan met (the start's and every stage's) and its rank.
    best: (Vec<f64>, Rank),
    /// Smoothing stages of the problem, the first and the last kind of
    /// stage (module docs).
    stages: usize,
    first: usize,
    last: usize,
    /// Iteration limit of the last kind of stage.
    last_iter: usize,
    /// Stages run.
    run: usize,
    iterations: usize,
    evaluations: usize,
    status: SolveStatus,
    stationarity: f64,
    /// The largest tightened violation after the previous stage (for the
    /// growth of `ρ`).
    prev_worst: f64,
    /// The working objective at the current point.
    value: f64,
    /// Whether the solve has ended.
    done: bool,
    time: Duration,
}

impl Staged {
    /// The working objective (smoothed `J` plus the penalty of the stage
    /// just run) at the current point: `+∞` before the first stage.
    pub fn value(&self) -> f64 {
        self.value
    }

    /// Whether the solve has ended (a time limit, numerical trouble, or
    /// its end was reached before the pause).
    pub fn done(&self) -> bool {
        self.done
    }

    /// The solve stopped where it is: its best plan so far (the start's
    /// and every stage's, ranked as [`LocalResult::better_than`]), with
    /// status [`SolveStatus::IterationLimit`] unless it ended with its own,
    /// and its penalty (multipliers, `ρ`; `None` without constraints).
    pub fn into_result(self) -> (LocalResult, Option<Penalty>) {
        let (x, rank) = self.best;
        let r = LocalResult {
            x,
            objective: rank.objective,
            violation: rank.violation,
            keeps_margin: rank.tier == 0,
            status: self.status,
            iterations: self.iterations,
            evaluations: self.evaluations,
            stationarity: self.stationarity,
            time: self.time,
            stages: self.run,
        };
        (r, self.penalty)
    }
}

/// A local solver for one problem: the objective and every algorithm's
/// workspace, allocated once and reused by every [`LocalSolver::solve`].
pub struct LocalSolver {
    settings: LocalSettings,
    obj: NboObjective,
    /// The control box in physical units (starts and results).
    control_box: ControlBox,
    /// The feasible set in the algorithm's scaled variables.
    speeds: SpeedsSet,
    scaled_box: ControlBox,
    /// Variable scales `d` (solver variable `w = d ∘ z`).
    scale: Vec<f64>,
    guard: Guard,
    qn: QnWorkspace,
    panoc: PANOCCache,
    /// Point in physical units (speeds or controls).
    z: Vec<f64>,
    /// Point in scaled units.
    w: Vec<f64>,
    grad: Vec<f64>,
    scratch: Vec<f64>,
    /// The start (controls inside the box), kept for the time limit.
    start: Vec<f64>,
    /// The penalty (multipliers, `ρ`) at the end of the last staged solve.
    last_penalty: Option<Penalty>,
}

impl fmt::Debug for LocalSolver {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("LocalSolver")
            .field("settings", &self.settings)
            .field("dim", &self.z.len())
            .finish_non_exhaustive()
    }
}

impl LocalSolver {
    /// Solver of `problem` with `settings`.
    ///
    /// # Panics
    /// If `settings.validate()` fails (validate user input first, or use
    /// [`LocalSolver::try_new`]).
    pub fn new(problem: &Problem, settings: LocalSettings) -> Self {
        match Self::try_new(problem, settings) {
            Ok(s) => s,
            Err(e) => panic!("invalid local solver settings: {e}"),
        }
    }

    /// Solver of `problem`, checking `settings` first.
    pub fn try_new(problem: &Problem, settings: LocalSettings) -> Result<Self, InputError> {
        settings.validate()?;
        let n = problem.dim();
        let bank_scale = match settings.algorithm.parametrization() {
            Parametrization::Speeds => problem.gravity * problem.dt,
            Parametrization::Controls => problem.gravity,
        };
        let bank_scale = if bank_scale.is_finite() && bank_scale > 0.0 {
            bank_scale
        } else {
            1.0
        };
        Ok(Self {
            obj: NboObjective::new(problem),
            control_box: ControlBox::new(problem),
            speeds: SpeedsSet::with_bank_scale(problem, bank_scale),
            scaled_box: ControlBox::with_bank_scale(problem, bank_scale),
            scale: (0..n)
                .map(|i| if i % 2 == 1 { bank_scale } else { 1.0 })
                .collect(),
            guard: Guard::new(problem),
            qn: QnWorkspace::new(n),
            panoc: PANOCCache::new(n, settings.tolerance, settings.lbfgs_memory),
            z: vec![0.0; n],
            w: vec![0.0; n],
            grad: vec![0.0; n],
            scratch: vec![0.0; n],
            start: vec![0.0; n],
            last_penalty: None,
            settings,
        })
    }

    /// Points the solver at `problem` (a new initial state, same or other
    /// shape). With the same dimension the algorithms' workspaces (the
    /// `pqn` BFGS matrix, the PANOC cache, every buffer) are kept — each
    /// solve re-initialises them, so results do not depend on earlier
    /// solves — and only the problem data (objective, feasible sets) are
    /// rebuilt; otherwise everything is.
    pub fn reset(&mut self, problem: &Problem) {
        if problem.dim() != self.dim() {
            *self = match Self::try_new(problem, self.settings.clone()) {
                Ok(s) => s,
                // The settings were checked when the solver was made.
                Err(e) => panic!("invalid local solver settings: {e}"),
            };
            return;
        }
        let bank_scale = self.scale.get(1).copied().unwrap_or(1.0);
        self.obj = NboObjective::new(problem);
        self.control_box = ControlBox::new(problem);
        self.speeds = SpeedsSet::with_bank_scale(problem, bank_scale);
        self.scaled_box = ControlBox::with_bank_scale(problem, bank_scale);
        self.guard = Guard::new(problem);
    }

    /// The statistics of a result of this solver.
    pub fn stats(&self, r: &LocalResult) -> LocalStats {
        local_stats(&self.settings, r)
    }

    /// The settings.
    pub fn settings(&self) -> &LocalSettings {
        &self.settings
    }

    /// The penalty (multipliers and `ρ`) at the end of the last solve with
    /// constraints, for a warm start of the next receding-horizon step
    /// ([`LocalSolver::solve_warm`]); `None` before one or without
    /// constraints.
    pub fn last_penalty(&self) -> Option<&Penalty> {
        self.last_penalty.as_ref()
    }

    /// Whether the problem has occluders or footprints (its staged solve
    /// then has smoothing stages, module docs;
    /// [`NboObjective::has_coverage_edges`]).
    pub fn has_coverage_edges(&self) -> bool {
        self.obj.has_coverage_edges()
    }

    /// Whether the problem makes its solve staged: occluders or limited
    /// footprints (smoothing stages), no-fly discs or a separation
    /// (penalty stages; module docs).
    pub fn is_staged(&self) -> bool {
        self.obj.has_coverage_edges() || !self.obj.constraints().is_empty()
    }

    /// Length of the decision vector.
    pub fn dim(&self) -> usize {
        self.z.len()
    }

    /// Solves from the controls `x0` (flat layout; projected onto the box
    /// first) within the settings' time limit. Never fails: trouble is
    /// reported in the status.
    ///
    /// # Panics
    /// If `x0.len() != self.dim()`.
    pub fn solve(&mut self, x0: &[f64]) -> LocalResult {
        self.solve_until(x0, Deadline::NONE)
    }

    /// [`LocalSolver::solve`] that also stops at `deadline` (the earlier of
    /// it and the settings' time limit). On expiry the better of the last
    /// iterate and the start is returned (status
    /// [`SolveStatus::TimeLimit`]), with its `J`.
    ///
    /// # Panics
    /// If `x0.len() != self.dim()`.
    pub fn solve_until(&mut self, x0: &[f64], deadline: Deadline) -> LocalResult {
        self.solve_warm(x0, deadline, None)
    }

    /// [`LocalSolver::solve_until`] warm-started from the penalty of an
    /// earlier solve ([`LocalSolver::last_penalty`]) of the problem one
    /// receding-horizon step before: its multipliers, shifted by one step
    /// ([`crate::objective::constraints::PositionConstraints::shift_multipliers`]),
    /// and its penalty parameter; the continuation then starts at its last
    /// kind of stage (module docs) instead of the first smoothing stage.
    /// A penalty of the wrong length is ignored (a cold solve). Without an
    /// environment this is `solve_until`.
    ///
    /// # Panics
    /// If `x0.len() != self.dim()`.
    pub fn solve_warm(
        &mut self,
        x0: &[f64],
        deadline: Deadline,
        warm: Option<&Penalty>,
    ) -> LocalResult {
        assert_eq!(x0.len(), self.dim(), "start has the wrong length");
        let deadline = deadline.min(Deadline::after(self.settings.time_limit));
        if self.obj.has_coverage_edges() || !self.obj.constraints().is_empty() {
            let begin = warm.map(Begin::Warm).unwrap_or(Begin::Cold);
            let r = self.solve_staged(x0, deadline, begin, self.settings.polish_iter);
            if warm.is_none() || r.feasible() || deadline.expired() {
                return r;
            }
            // The warm multipliers led to no feasible plan (the shifted
            // plan can start deep inside a constraint): the cold
            // continuation from the same start, its last stages with the
            // full iteration budget, the better of both kept.
            let cold = self.solve_staged(x0, deadline, Begin::Cold, self.settings.max_iter);
            r.or_better(cold)
        } else {
            let s = &self.settings;
            let (tolerance, max_iter) = (s.tolerance, s.max_iter);
            self.solve_stage(x0, deadline, tolerance, max_iter, 0.0)
        }
    }

    /// The first `stages` stages of the cold staged solve from `x0` (module
    /// docs; the whole solve without an environment), paused so that it
    /// can be resumed with [`LocalSolver::resume`] — or stopped there, its
    /// best plan so far taken with [`Staged::into_result`]: the
    /// multi-start screens its random starts so
    /// ([`super::MultistartSettings::refined_starts`]). The steering stages
    /// among them (the stages before the last kind, module docs) run at
    /// most `stage_iter` iterations each (and at most
    /// [`LocalSettings::max_iter`]); with `stage_iter` =
    /// [`LocalSettings::stage_iter`], resuming gives the same result as
    /// [`LocalSolver::solve_until`] from `x0`.
    ///
    /// # Panics
    /// If `x0.len() != self.dim()` or `stage_iter` is 0.
    pub fn screen(
        &mut self,
        x0: &[f64],
        deadline: Deadline,
        stages: usize,
        stage_iter: usize,
    ) -> Staged {
        assert!(stage_iter > 0, "stage_iter must be at least 1");
        assert_eq!(x0.len(), self.dim(), "start has the wrong length");
        let deadline = deadline.min(Deadline::after(self.settings.time_limit));
        if !self.is_staged() {
            let r = self.solve_until(x0, deadline);
            let rank = Rank::of(r.objective, r.violation, r.keeps_margin);
            return Staged {
                x: r.x.clone(),
                penalty: None,
                best: (r.x, rank),
                stages: 0,
                first: 0,
                last: 0,
                last_iter: 0,
                run: r.stages,
                iterations: r.iterations,
                evaluations: r.evaluations,
                status: r.status,
                stationarity: r.stationarity,
                prev_worst: 0.0,
                value: r.objective,
                done: true,
                time: r.time,
            };
        }
        let mut st = self.staged_start(x0, Begin::Cold, self.settings.polish_iter);
        self.staged_run(&mut st, deadline, Some(stages.max(1)), stage_iter);
        st
    }

    /// Resumes a staged solve paused by [`LocalSolver::screen`] (of this
    /// problem) until it ends; its result (and [`LocalSolver::last_penalty`]
    /// its penalty).
    pub fn resume(&mut self, mut st: Staged, deadline: Deadline) -> LocalResult {
        let deadline = deadline.min(Deadline::after(self.settings.time_limit));
        if !st.done {
            self.staged_run(&mut st, deadline, None, self.settings.stage_iter);
        }
        self.staged_end(st)
    }

    /// The polish of a plan found by an earlier solve of this problem:
    /// from the controls `x0`, with the earlier solve's penalty `penalty`
    /// (its [`LocalSolver::last_penalty`], not shifted; `None`: a fresh
    /// one), stages on the smoothed coverage one smoothing stage finer
    /// than the continuation's finest (width `w₀ / 4^S`, `S` =
    /// [`LocalSettings::smoothing_stages`]) until the multipliers settle,
    /// then, from their plan and penalty, stages on the exact visibility
    /// until they settle again, as the last stages of a solve with
    /// [`LocalSettings::polish`]; each run is limited to
    /// [`LocalSettings::polish_iter`] iterations. The finer stage moves
    /// lines of sight onto an occluder's edge smoothly, which the
    /// piecewise-constant exact visibility cannot (on the IPOPT side by
    /// side it is what closed the gap to IPOPT's `J`, whose continuation
    /// has that stage; bench/notes/ipopt25.md). The result is the best
    /// plan met, `x0` included (ranked as [`LocalResult::better_than`]);
    /// with `S = 0` only the exact stages run, and without occluders or
    /// footprints it is the staged solve from `x0` without smoothing
    /// stages. The multi-start polishes
    /// its best starts with it ([`super::MultistartSettings::polished_starts`]).
    ///
    /// # Panics
    /// If `x0.len() != self.dim()`.
    pub fn polish(
        &mut self,
        x0: &[f64],
        deadline: Deadline,
        penalty: Option<&Penalty>,
    ) -> LocalResult {
        assert_eq!(x0.len(), self.dim(), "start has the wrong length");
        let deadline = deadline.min(Deadline::after(self.settings.time_limit));
        let t0 = Instant::now();
        let iter = self.settings.polish_iter;
        let mut r = if self.obj.has_coverage_edges() && self.settings.smoothing_stages > 0 {
            // One finer smoothing stage first (it moves the lines of sight
            // to the occluders' edges smoothly, where the exact visibility
            // cannot), then the exact visibility from its plan and penalty.
            let fine = self.solve_staged(x0, deadline, Begin::FinePolish(penalty), iter);
            if deadline.expired() || fine.status == SolveStatus::NumericalTrouble {
                fine
            } else {
                let pen = self.last_penalty.take();
                let exact = self.solve_staged(&fine.x, deadline, Begin::Polish(pen.as_ref()), iter);
                exact.or_better(fine)
            }
        } else {
            self.solve_staged(x0, deadline, Begin::Polish(penalty), iter)
        };
        self.off_sight_edge(&mut r, x0);
        r.time = t0.elapsed();
        r
    }

    /// Moves the plan of `r` off a visibility edge, if it is on one: the
    /// exact-visibility stages tend to end where a line of sight touches an
    /// occluder (`J` drops up to the edge), so that the last bits of the
    /// plan decide whether a measurement counts. When the smallest
    /// [`crate::objective::NboObjective::last_sight_graze`] at `r.x` is
    /// below [`SIGHT_GRAZE`], the first plan `r.x + t (x0 − r.x)`,
    /// `t = 10⁻⁶, 10⁻⁵, …, 10⁻¹`, whose lines of sight keep
    /// [`SIGHT_GRAZE`] from every edge and which still ranks before `x0`
    /// replaces it (its exact `J` and violation); if none does, `r` stays.
    fn off_sight_edge(&mut self, r: &mut LocalResult, x0: &[f64]) {
        let s = &self.settings;
        let margin = s.constraint_margin;
        self.obj.exact_value(&r.x, Parametrization::Controls);
        r.evaluations += 1;
        if self.obj.last_sight_graze() >= SIGHT_GRAZE {
            return;
        }
        let mut start = x0.to_vec();
        self.control_box.project(&mut start);
        let j0 = self.obj.exact_value(&start, Parametrization::Controls);
        let rank0 = Rank::of(
            j0,
            self.obj.last_violation(),
            self.obj.last_slack() >= 0.5 * margin,
        );
        r.evaluations += 1;
        for e in 1..=6 {
            let t = 10f64.powi(e - 7);
            let mut x: Vec<f64> =
                r.x.iter()
                    .zip(&start)
                    .map(|(a, b)| a + t * (b - a))
                    .collect();
            self.control_box.project(&mut x);
            let j = self.obj.exact_value(&x, Parametrization::Controls);
            r.evaluations += 1;
            let rank = Rank::of(
                j,
                self.obj.last_violation(),
                self.obj.last_slack() >= 0.5 * margin,
            );
            if self.obj.last_sight_graze() >= SIGHT_GRAZE && better(rank, rank0) {
                r.x = x;
                r.objective = rank.objective;
                r.violation = rank.violation;
                r.keeps_margin = rank.tier == 0;
                return;
            }
        }
    }

    /// The staged solve of a problem with an environment (module docs).
    fn solve_staged(
        &mut self,
        x0: &[f64],
        deadline: Deadline,
        begin: Begin<'_>,
        last_iter: usize,
    ) -> LocalResult {
        let mut st = self.staged_start(x0, begin, last_iter);
        self.staged_run(&mut st, deadline, None, self.settings.stage_iter);
        self.staged_end(st)
    }

    /// The state of a staged solve from `x0` before its first stage: the
    /// stages to run and the penalty to start from (module docs).
    fn staged_start(&mut self, x0: &[f64], begin: Begin<'_>, last_iter: usize) -> Staged {
        let t0 = Instant::now();
        let s = &self.settings;
        let fine = matches!(begin, Begin::FinePolish(_)) && s.smoothing_stages > 0;
        let stages = if self.obj.has_coverage_edges() {
            s.smoothing_stages + usize::from(fine)
        } else {
            0
        };
        let polish_only = matches!(begin, Begin::Polish(_) | Begin::FinePolish(_));
        // The last kind of stage: the exact visibility (stage `stages`)
        // with polishing or without occluders, else the finest smoothing
        // (the one finer than the continuation's for `FinePolish`).
        let last = if stages > 0 && (!s.polish && !polish_only || fine) {
            stages - 1
        } else {
            stages
        };
        let nc = self.obj.constraints().len();
        let usable = |w: &&Penalty| w.lambda.len() == nc && w.rho > 0.0 && w.rho.is_finite();
        // The penalty to start from and whether to shift it by one step.
        let (warm, shift) = match begin {
            Begin::Cold => (None, false),
            Begin::Warm(w) => (Some(w).filter(usable), true),
            Begin::Polish(w) | Begin::FinePolish(w) => (w.filter(usable), false),
        };
        let first = if warm.is_some() || polish_only {
            last
        } else {
            0
        };
        let penalty = (nc > 0).then(|| match warm {
            Some(w) => {
                let mut lambda = w.lambda.clone();
                if shift {
                    self.obj.constraints().shift_multipliers(&mut lambda);
                }
                Penalty {
                    rho: w.rho,
                    margin: s.constraint_margin,
                    lambda,
                }
            }
            None => Penalty {
                rho: s.penalty_initial,
                margin: s.constraint_margin,
                lambda: vec![0.0; nc],
            },
        });
        // The start as every stage sees it: finite, inside the box.
        let mut x: Vec<f64> = x0
            .iter()
            .map(|v| if v.is_finite() { *v } else { 0.0 })
            .collect();
        self.control_box.project(&mut x);
        let margin = s.constraint_margin;
        let j0 = self.obj.exact_value(&x, Parametrization::Controls);
        let rank = Rank::of(
            j0,
            self.obj.last_violation(),
            self.obj.last_slack() >= 0.5 * margin,
        );
        Staged {
            best: (x.clone(), rank),
            x,
            penalty,
            stages,
            first,
            last,
            last_iter,
            run: 0,
            iterations: 0,
            evaluations: 1,
            status: SolveStatus::IterationLimit,
            stationarity: f64::NAN,
            prev_worst: f64::INFINITY,
            value: f64::INFINITY,
            done: false,
            time: t0.elapsed(),
        }
    }

    /// Runs the stages of `st` until the solve ends (`st.done`) or, with
    /// `pause = Some(n)`, until `n` stages have run in all; the steering
    /// stages run at most `stage_iter` iterations each (and at most
    /// [`LocalSettings::max_iter`]).
    fn staged_run(
        &mut self,
        st: &mut Staged,
        deadline: Deadline,
        pause: Option<usize>,
        stage_iter: usize,
    ) {
        let t0 = Instant::now();
        let s = self.settings.clone();
        self.obj.set_penalty(st.penalty.take());
        let keeps = |obj: &NboObjective| obj.last_slack() >= 0.5 * s.constraint_margin;
        let (stages, last) = (st.stages, st.last);
        let stop = pause.unwrap_or(s.max_stages).min(s.max_stages);
        while st.run < stop {
            let stage = (st.first + st.run).min(last);
            st.run += 1;
            let run = st.run;
            self.obj.set_smoothing(
                (stage < stages).then(|| 4f64.powi(stage as i32) / s.occlusion_smoothing),
            );
            // The steering stages stop early; every run of the last kind
            // polishes within a budget (on the exact visibility `J` is only
            // piecewise smooth; a repeated stage starts near its
            // predecessor's point).
            let max_iter = if stage < last {
                s.max_iter.min(stage_iter)
            } else {
                s.max_iter.min(st.last_iter)
            };
            // The inner tolerance of the intermediate stages tightens
            // tenfold per stage from `STAGE_TOLERANCE_START` (as in OpEn's
            // ALM): they need not be solved accurately. The last kind of
            // stage is solved to the settings' tolerance.
            let tolerance = if stage < last {
                (STAGE_TOLERANCE_START * 0.1f64.powi(run as i32 - 1)).max(s.tolerance)
            } else {
                s.tolerance
            };
            let r = self.solve_stage(&st.x, deadline, tolerance, max_iter, s.stall_tolerance);
            st.iterations += r.iterations;
            st.evaluations += r.evaluations + 1;
            st.stationarity = r.stationarity;
            st.value = r.objective;
            st.x = r.x;
            // The exact model at the stage's plan (its rollout also serves
            // the multiplier update).
            let j = self.obj.exact_value(&st.x, Parametrization::Controls);
            let rank = Rank::of(j, self.obj.last_violation(), keeps(&self.obj));
            if better(rank, st.best.1) {
                st.best = (st.x.clone(), rank);
            }
            if matches!(
                r.status,
                SolveStatus::TimeLimit | SolveStatus::NumericalTrouble
            ) || deadline.expired()
            {
                st.status = if r.status == SolveStatus::NumericalTrouble {
                    r.status
                } else {
                    SolveStatus::TimeLimit
                };
                st.done = true;
                break;
            }
            let (worst, residual) = self
                .obj
                .update_multipliers()
                .unwrap_or((f64::NEG_INFINITY, 0.0));
            // On the last kind of stage the solve ends, with the run's own
            // status (a run that could not converge on the piecewise-smooth
            // J would not from the same point again), once the tightened
            // constraints hold to `δ/2` (the plan keeps `δ/2` from every
            // constraint) or the multipliers have settled.
            let half = 0.5 * s.constraint_margin.max(f64::EPSILON);
            if stage == last && (worst <= half || residual <= half) {
                st.status = r.status;
                st.done = true;
                break;
            }
            if worst > 0.0 && worst > 0.25 * st.prev_worst {
                if let Some(pen) = self.obj.penalty_mut() {
                    pen.rho = (pen.rho * PENALTY_GROWTH).min(PENALTY_MAX);
                }
            }
            st.prev_worst = worst.max(0.0);
        }
        if st.run >= s.max_stages {
            st.done = true;
        }
        self.obj.set_smoothing(None);
        st.penalty = self.obj.penalty().cloned();
        self.obj.set_penalty(None);
        st.time += t0.elapsed();
    }

    /// The result of a staged solve (ended or paused): its best plan; its
    /// penalty becomes [`LocalSolver::last_penalty`].
    fn staged_end(&mut self, st: Staged) -> LocalResult {
        let (r, penalty) = st.into_result();
        self.last_penalty = penalty;
        r
    }

    /// One run of the algorithm on the current (working) objective from the
    /// controls `x0` (module docs); `J` and the status are those of the
    /// working objective.
    fn solve_stage(
        &mut self,
        x0: &[f64],
        deadline: Deadline,
        tolerance: f64,
        max_iter: usize,
        stall: f64,
    ) -> LocalResult {
        let start = Instant::now();
        let s = &self.settings;
        let param = s.algorithm.parametrization();
        // Start: the controls clamped into the box (non-finite → 0), then
        // mapped to the speeds the clamped model flies.
        for (u, v) in self.scratch.iter_mut().zip(x0) {
            *u = if v.is_finite() { *v } else { 0.0 };
        }
        self.control_box.project(&mut self.scratch);
        self.start.copy_from_slice(&self.scratch);
        match param {
            Parametrization::Speeds => self.obj.controls_to_speeds(&self.scratch, &mut self.z),
            Parametrization::Controls => self.z.copy_from_slice(&self.scratch),
        }
        for ((w, z), d) in self.w.iter_mut().zip(&self.z).zip(&self.scale) {
            *w = z * d;
        }
        let (status, iterations, evaluations, stationarity) = match s.algorithm {
            Algorithm::Panoc => {
                // PANOC stops on its own step-scaled residual
                // ‖w − P(w − γ∇J)‖₂ ≤ PANOC_TOLERANCE_FACTOR · tolerance; the
                // unit-step stationarity is evaluated afterwards (one more
                // gradient) and reported.
                let run = panoc::run(
                    &mut self.obj,
                    &self.speeds,
                    &self.guard,
                    &self.scale,
                    &mut self.panoc,
                    &mut self.w,
                    &mut self.z,
                    &mut self.grad,
                    PANOC_TOLERANCE_FACTOR * tolerance,
                    max_iter,
                    deadline,
                );
                for ((z, w), d) in self.z.iter_mut().zip(&self.w).zip(&self.scale) {
                    *z = w / d;
                }
                self.obj.value_and_gradient(&self.z, param, &mut self.grad);
                for (g, d) in self.grad.iter_mut().zip(&self.scale) {
                    *g /= d;
                }
                let r =
                    projected_gradient_norm(&self.speeds, &self.w, &self.grad, &mut self.scratch);
                (run.status, run.iterations, run.evaluations + 1, r)
            }
            Algorithm::Pqn | Algorithm::Box => {
                let limits = QnLimits {
                    tolerance,
                    max_iter,
                    deadline,
                    stall,
                };
                let mut eval = Scaled {
                    obj: &mut self.obj,
                    z: &mut self.z,
                    scale: &self.scale,
                    param,
                    evaluations: 0,
                };
                let rep = if param == Parametrization::Speeds {
                    self.qn.solve(&self.speeds, &mut eval, &mut self.w, limits)
                } else {
                    self.qn
                        .solve(&self.scaled_box, &mut eval, &mut self.w, limits)
                };
                (
                    rep.status,
                    rep.iterations,
                    eval.evaluations,
                    rep.stationarity,
                )
            }
        };
        let mut evaluations = evaluations;
        for ((z, w), d) in self.z.iter_mut().zip(&self.w).zip(&self.scale) {
            *z = w / d;
        }
        let mut x = vec![0.0; self.dim()];
        match param {
            Parametrization::Speeds => self.obj.speeds_to_controls(&self.z, &mut x),
            Parametrization::Controls => x.copy_from_slice(&self.z),
        }
        self.control_box.project(&mut x);
        let mut objective = self.obj.value(&x, Parametrization::Controls);
        evaluations += 1;
        let trouble = !objective.is_finite();
        if status == SolveStatus::TimeLimit || trouble {
            // Stopped early: never return worse than the start.
            let j0 = self.obj.value(&self.start, Parametrization::Controls);
            evaluations += 1;
            if j0 < objective || !objective.is_finite() && j0.is_finite() {
                objective = j0;
                x.copy_from_slice(&self.start);
            }
        }
        let status = if trouble {
            SolveStatus::NumericalTrouble
        } else {
            status
        };
        LocalResult {
            x,
            objective,
            status,
            iterations,
            evaluations,
            stationarity,
            time: start.elapsed(),
            violation: 0.0,
            stages: 1,
            keeps_margin: true,
        }
    }
}

/// The working objective in the algorithm's scaled variables `w = d ∘ z`
/// for the quasi-Newton method: the value at a trial point, its gradient
/// (one more pass, [`NboObjective::gradient_of_last`]) only when the line
/// search asks for it; counts the evaluations (values).
struct Scaled<'a> {
    obj: &'a mut NboObjective,
    /// The point in physical units (speeds or controls).
    z: &'a mut [f64],
    scale: &'a [f64],
    param: Parametrization,
    evaluations: usize,
}

impl QnObjective for Scaled<'_> {
    fn value(&mut self, w: &[f64], _g: &mut [f64]) -> f64 {
        self.evaluations += 1;
        for ((z, w), d) in self.z.iter_mut().zip(w).zip(self.scale) {
            *z = w / d;
        }
        self.obj.value_keeping_adjoint(self.z, self.param)
    }

    fn gradient(&mut self, g: &mut [f64]) {
        self.obj.gradient_of_last(self.param, g);
        for (g, d) in g.iter_mut().zip(self.scale) {
            *g /= d;
        }
    }
}

/// `local`: one local solve from the warm plan (or the all-zero plan). The
/// planner keeps its [`LocalSolver`] (objective, BFGS memory, PANOC cache)
/// across calls.
#[derive(Debug)]
pub struct LocalPlanner {
    settings: LocalSettings,
    workspace: Option<(ProblemShape, LocalSolver)>,
}

impl LocalPlanner {
    /// A planner with `settings` (checked at the first [`Planner::plan`]).
    pub fn new(settings: LocalSettings) -> Self {
        Self {
            settings,
            workspace: None,
        }
    }

    /// The settings.
    pub fn settings(&self) -> &LocalSettings {
        &self.settings
    }
}

impl Default for LocalPlanner {
    fn default() -> Self {
        Self::new(LocalSettings::default())
    }
}

/// The statistics of a local result obtained with `settings`.
pub fn local_stats(settings: &LocalSettings, r: &LocalResult) -> LocalStats {
    LocalStats {
        algorithm: settings.algorithm,
        tolerance: settings.tolerance,
        max_iter: settings.max_iter,
        iterations: r.iterations,
        evaluations: r.evaluations,
        stationarity: r.stationarity,
        stages: r.stages,
    }
}

/// The warm plan as a flat start, checked against `problem`. With no-fly
/// discs or a separation, its last controls are screened first
/// ([`screen_last_controls`]).
pub(crate) fn warm_start(problem: &Problem, warm: Option<&Plan>) -> LibResult<Option<Vec<f64>>> {
    match warm {
        Some(p) => {
            p.validate(problem)?;
            Ok(Some(screen_last_controls(problem, p).to_flat()))
        }
        None => Ok(None),
    }
}

/// Cheap feasibility screening of a warm plan: in a receding horizon the
/// warm plan is the previous plan shifted by one step, whose last control
/// is a guess (the previous last one repeated) that may fly into a no-fly
/// disc or towards another UAV. Every joint choice of the UAVs' bank for
/// the last two steps (the last position depends on the control before
/// the last) among the plan's last, `0` and `±bank_max` (accelerations as
/// planned) is rolled out, and the least-violating plan is kept (ties: the earlier
/// choice, the plan itself first). Without constraints, or when the plan
/// is feasible, it is returned as it is.
pub fn screen_last_controls(problem: &Problem, plan: &Plan) -> Plan {
    let n = plan.controls.len();
    if !problem.environment.has_constraints() || n == 0 || n > 4 {
        return plan.clone();
    }
    let mut best = plan.clone();
    let mut best_v = problem.violation(plan);
    if best_v == 0.0 {
        return best;
    }
    let banks: Vec<[f64; 4]> = plan
        .controls
        .iter()
        .zip(&problem.uavs)
        .map(|(row, u)| {
            let own = row.last().map_or(0.0, |c| c.bank);
            [own, 0.0, u.limits.bank_max, -u.limits.bank_max]
        })
        .collect();
    let mut cand = plan.clone();
    for choice in 1..4usize.pow(n as u32) {
        let mut c = choice;
        for (j, row) in cand.controls.iter_mut().enumerate() {
            // The last position depends on the control before the last.
            let h = row.len();
            for u in &mut row[h.saturating_sub(2)..] {
                u.bank = banks[j][c % 4];
            }
            c /= 4;
        }
        let v = problem.violation(&cand);
        if v < best_v {
            best_v = v;
            best = cand.clone();
            if v == 0.0 {
                break;
            }
        }
    }
    best
}

/// The solver of `slot` pointed at `problem`: reused when the shape is the
/// same, rebuilt otherwise.
pub(crate) fn local_solver<'a>(
    slot: &'a mut Option<(ProblemShape, LocalSolver)>,
    problem: &Problem,
    settings: &LocalSettings,
) -> Result<&'a mut LocalSolver, InputError> {
    let shape = ProblemShape::of(problem);
    match slot {
        Some((s, solver)) if *s == shape => solver.reset(problem),
        _ => *slot = Some((shape, LocalSolver::try_new(problem, settings.clone())?)),
    }
    Ok(&mut slot.as_mut().expect("just set").1)
}

impl Planner for LocalPlanner {
    fn name(&self) -> String {
        "local".into()
    }

    fn plan(&mut self, problem: &Problem, warm: Option<&Plan>) -> LibResult<PlanOutcome> {
        self.settings.validate()?;
        let deadline = Deadline::after(self.settings.time_limit);
        let x0 = warm_start(problem, warm)?.unwrap_or_else(|| vec![0.0; problem.dim()]);
        // A single start has no other start to fall back on: without
        // polishing on the exact visibility its last stages get the full
        // iteration budget (the multi-start limits them to `polish_iter`).
        let mut settings = self.settings.clone();
        if !settings.polish {
            settings.polish_iter = settings.max_iter;
        }
        // That budget is mostly spent crawling along an active constraint
        // or the finest smoothed occlusion edge: the progress test stops
        // it sooner (module docs, `LOCAL_PLANNER_STALL`).
        if settings.stall_tolerance > 0.0 {
            settings.stall_tolerance = settings.stall_tolerance.max(LOCAL_PLANNER_STALL);
        }
        let solver = local_solver(&mut self.workspace, problem, &settings)?;
        // With a warm plan (the previous plan shifted, in a receding
        // horizon) the multipliers of the previous solve warm-start this one.
        let pen = warm.and(solver.last_penalty().cloned());
        let r = solver.solve_warm(&x0, deadline, pen.as_ref());
        Ok(PlanOutcome {
            solver: "local".into(),
            plan: Plan::from_flat(&r.x, problem.uavs.len()),
            objective: r.objective,
            status: r.status,
            precompute_time: Duration::ZERO,
            solve_time: r.time,
            stats: SolverStats::Local(solver.stats(&r)),
        })
    }

    fn fresh(&self) -> Box<dyn Planner> {
        Box::new(Self::new(self.settings.clone()))
    }
}
