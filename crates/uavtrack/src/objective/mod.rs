//! The NBO objective and its exact gradient (spec §3).
//!
//! ```text
//! J(u) = Σ_{k=1..H} Σ_i c(P_{i,k}),
//! Pp_{i,k} = F_i P_{i,k-1} F_iᵀ + Q_i,
//! P_{i,k}  = (Pp_{i,k}⁻¹ + Σ_j Gᵀ R_{ij,k}⁻¹ G)⁻¹,
//! ```
//!
//! where `R_{ij,k}` is the sensor covariance of UAV `j` for target `i` at the
//! target's nominal position `G ξ_{i,k}` (`ξ_{i,k} = F^k ξ_{i,0}`) and UAV
//! `j`'s position after `k` steps of the plan.
//!
//! [`NboObjective`] owns a workspace sized once per problem; every
//! evaluation reuses it (no allocation in the hot loop). The gradient is a
//! hand-derived reverse-mode (adjoint) pass: with `P̄ = ∂J/∂P`,
//!
//! ```text
//! S̄ = −(P Gᵀ)ᵀ P̄ (P Gᵀ),   P̄p = Lᵀ P̄ L  (L = P Pp⁻¹ = I − K G),
//! P̄_{k−1} = c′ + Fᵀ P̄p F,   R̄_j = −R_j⁻¹ S̄ R_j⁻¹,
//! ```
//!
//! then through the sensor model to the UAV positions and back through the
//! kinematics to the controls. It costs about three evaluations of `J`.
//!
//! **Environment (spec §9).** The wind enters every position update as the
//! constant drift `w T` ([`crate::model::Physics::displacement`]); it does
//! not depend on the controls, so the adjoint is unchanged. With occluders,
//! a blocked pair `(i, j, k)` has no `R_{ij,k}⁻¹` term: `J` is the exact,
//! piecewise-smooth objective of the spec, discontinuous where a line of
//! sight touches a disc. The gradient returned is that of the smooth piece
//! the plan lies in: visibility is held constant (a pair blocked at `u`
//! contributes nothing to `∇J`), which is exact away from the switching
//! surfaces and does not see them. The same holds for the sensing limits
//! (spec §10): a pair outside a footprint has no term, a covering one the
//! term `Pd R⁻¹` (the adjoint divides `R̄` by `Pd`).
//!
//! **Working objective of the continuous solvers.** Two optional
//! augmentations turn `J` into the objective the gradient-based solvers
//! iterate on ([`NboObjective::set_smoothing`],
//! [`NboObjective::set_penalty`]); with neither set (the default) `value`
//! and `value_and_gradient` are the exact `J`, and
//! [`NboObjective::exact_value`] always is:
//!
//! * *smoothed coverage* (with occluders or footprints,
//!   [`NboObjective::has_coverage_edges`]): the information `R_{ij,k}⁻¹`
//!   of every pair is weighted by `v_{ij,k} = Pd · v_fp · Π_o σ(β (d_o −
//!   r_o))` ([`crate::model::Physics::observe_smoothed`]: the smoothed
//!   visibility and the smoothed footprint
//!   [`crate::model::Footprint::smoothed`]) instead of the exact 0/1 (times
//!   `Pd`), so that `J_β` is smooth and its gradient sees the occluders and
//!   the footprints' edges (a detour that clears a line of sight, a turn
//!   that brings a target into the sector lowers `J_β`); with `W = v R⁻¹`
//!   and `S̄ = ∂J/∂W`, the adjoint gains `R̄ = −W S̄ W / v` and
//!   `∂J/∂v = ⟨S̄, W⟩ / v`, which reaches the UAV's position through
//!   `∂v/∂(x, y)` and, for a footprint, its heading at the observing step
//!   through `∂v/∂θ` (the kinematics' backward pass adds it to the
//!   heading's adjoint);
//! * *constraint penalty*: the augmented-Lagrangian term of the no-fly
//!   discs and the separation ([`constraints`]), added to `J` with its
//!   gradient through the same position adjoints.
//!
//! Two parametrisations of the decision vector are supported
//! ([`Parametrization`]): the controls `(a_k, φ_k)` of the spec, where the
//! speed clamp makes `J` non-smooth where the clamp starts to bind, and the
//! speeds `(V_{k+1}, φ_k)`, in which `J` is smooth and the speed envelope
//! becomes linear constraints (see [`crate::solver`]).

pub mod constraints;

use crate::filter::{Fusion, Gain, ObjectiveKind, Sym4};
use crate::model::sensor::{inverse_sym2, unpack2};
use crate::model::{Physics, Sym2, TargetModel, UavState};
use crate::problem::{Problem, Uav};
use constraints::{Penalty, PenaltyGradient, PositionConstraints};
use nalgebra::{Matrix4, Matrix4x2, Vector2};

/// Meaning of the flat decision vector `x` (pairs per UAV `j` and step `k`,
/// index `(j H + k) 2`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Parametrization {
    /// `x = (a_k, φ_k)`: acceleration (m/s²) and bank (rad); speeds follow
    /// the clamped model `V_{k+1} = clamp(V_k + a_k T)`.
    Controls,
    /// `x = (V_{k+1}, φ_k)`: the speed after step `k` (m/s) and bank (rad);
    /// the dynamics use the speeds as given (no clamp).
    Speeds,
}

#[derive(Debug, Clone)]
struct TargetData {
    model: TargetModel,
    /// `F` (for the adjoint).
    f: Matrix4<f64>,
    /// `P_0`, packed.
    cov0: Sym4,
    /// Nominal positions at steps 1..=H.
    positions: Vec<Vector2<f64>>,
}

/// The NBO objective of one problem with its evaluation workspace.
#[derive(Debug, Clone)]
pub struct NboObjective {
    h: usize,
    physics: Physics,
    fusion: Fusion,
    kind: ObjectiveKind,
    weight: Matrix4<f64>,
    uavs: Vec<Uav>,
    targets: Vec<TargetData>,
    // --- workspace ---
    /// UAV states, `(H+1)` per UAV.
    states: Vec<UavState>,
    /// Whether the clamp was inactive in step k (per UAV, H).
    free: Vec<bool>,
    /// `(sin θ_k, cos θ_k, tan φ_k)` of step k (per UAV, H), for the adjoint.
    trig: Vec<[f64; 3]>,
    /// Offsets `d = p − (x, y)`, per (target, step, UAV).
    offsets: Vec<Vector2<f64>>,
    /// Sensor terms ([`Fusion::term`]) per (target, step, UAV).
    terms: Vec<Option<Sym2>>,
    /// Posteriors per (target, step).
    posts: Vec<Sym4>,
    /// Gains per (target, step).
    gains: Vec<Gain>,
    /// Per-step cost `Σ_i c(P_{i,k})`.
    step_costs: Vec<f64>,
    /// `∂J/∂(x, y)` per UAV and step 1..=H (index k-1).
    pos_bar: Vec<Vector2<f64>>,
    /// `∂J/∂θ` through the smoothed footprints per UAV and step 1..=H
    /// (index k-1; written only by the smoothed adjoint).
    head_bar: Vec<f64>,
    // --- working objective (module docs) ---
    /// Sharpness `β` (1/m) of the smoothed coverage; `None`: exact.
    smoothing: Option<f64>,
    /// The no-fly discs and separation.
    constraints: PositionConstraints,
    /// The augmented-Lagrangian penalty of the constraints; `None`: none.
    penalty: Option<Penalty>,
    /// The penalty's gradient at the last [`Self::value_keeping_adjoint`].
    penalty_grad: PenaltyGradient,
    /// Smoothed weight `v`, `∂v/∂p_uav` and `∂v/∂θ_uav` per (target,
    /// step, UAV).
    vis: Vec<(f64, Vector2<f64>, f64)>,
    /// Whether some pair's coverage can switch: occluders (spec §9) or
    /// footprints (spec §10); the smoothing applies only then.
    edges: bool,
    /// Whether some pair may not observe, or observes with `Pd < 1`:
    /// occluders, footprints or detection probabilities (spec §9, §10).
    limited: bool,
}

/// Smoothed visibilities below this are taken as no measurement (the
/// information `v R⁻¹` is then negligible against any prior).
const MIN_VISIBILITY: f64 = 1e-12;

/// The sensor term ([`Fusion::term`]) of UAV `u` at `pos` for a target at
/// `tp` (UAV heading `heading`): with `SMOOTH` the smoothed one of
/// sharpness `beta` (module docs), writing the weight `v` (smoothed
/// coverage times `Pd`), `∂v/∂pos` and `∂v/∂heading` into `vis[idx]` for
/// the adjoint; else the exact one, with the coverage test (line of sight,
/// footprint) and `Pd` when `OCCLUSION` (`vis` untouched).
#[inline(always)]
fn sensor_term<const OCCLUSION: bool, const SMOOTH: bool>(
    physics: &Physics,
    fusion: Fusion,
    u: &Uav,
    (pos, heading, tp): (Vector2<f64>, f64, Vector2<f64>),
    beta: f64,
    vis: &mut [(f64, Vector2<f64>, f64)],
    idx: usize,
) -> Option<Sym2> {
    if SMOOTH {
        let o = physics.observe_smoothed(&u.sensor, u.altitude, pos, heading, tp, beta);
        // Spec §10: the expected information is `Pd` times.
        let pd = u.sensor.detection_probability;
        let (v, dv, dh) = if pd < 1.0 {
            (o.coverage * pd, o.d_position * pd, o.d_heading * pd)
        } else {
            (o.coverage, o.d_position, o.d_heading)
        };
        vis[idx] = (v, dv, dh);
        (v >= MIN_VISIBILITY).then(|| fusion.weighted_term(o.noise, v))
    } else if OCCLUSION {
        // Spec §10: a covering UAV adds `Pd R⁻¹`, another nothing.
        fusion.term(
            physics
                .observe(&u.sensor, u.altitude, pos, heading, tp)
                .map(|r| Physics::expected_noise(&u.sensor, r)),
        )
    } else {
        fusion.term(Some(physics.noise(&u.sensor, u.altitude, pos, tp)))
    }
}

impl NboObjective {
    /// Objective of `problem`; allocates the workspace once.
    pub fn new(problem: &Problem) -> Self {
        let h = problem.horizon;
        let (nu, nt) = (problem.uavs.len(), problem.targets.len());
        let uavs = problem.uavs.clone();
        let targets = (0..nt)
            .map(|i| {
                let model = problem.target_model(i);
                TargetData {
                    f: model.f(),
                    model,
                    cov0: Sym4::from_matrix(&problem.targets[i].cov),
                    positions: problem.nominal_positions(i),
                }
            })
            .collect();
        Self {
            h,
            physics: problem.physics(),
            fusion: Fusion::new(nu),
            kind: problem.objective,
            weight: Matrix4::from_diagonal(&problem.objective.weight().into()),
            uavs,
            targets,
            states: vec![problem.uavs[0].state; nu * (h + 1)],
            free: vec![true; nu * h],
            trig: vec![[0.0; 3]; nu * h],
            offsets: vec![Vector2::zeros(); nt * h * nu],
            terms: vec![None; nt * h * nu],
            posts: vec![Sym4::default(); nt * h],
            gains: vec![Gain::zeros(); nt * h],
            step_costs: vec![0.0; h],
            pos_bar: vec![Vector2::zeros(); nu * h],
            head_bar: vec![0.0; nu * h],
            smoothing: None,
            constraints: PositionConstraints::new(problem),
            penalty: None,
            penalty_grad: PenaltyGradient::default(),
            vis: Vec::new(),
            limited: problem.physics().has_occluders()
                || problem.uavs.iter().any(|u| u.sensor.is_limited()),
            edges: problem.physics().has_occluders()
                || problem
                    .uavs
                    .iter()
                    .any(|u| !u.sensor.footprint.is_unlimited()),
        }
    }

    /// The position constraints of the problem (spec §9).
    pub fn constraints(&self) -> &PositionConstraints {
        &self.constraints
    }

    /// Whether some obstacle occludes.
    pub fn has_occluders(&self) -> bool {
        self.physics.has_occluders()
    }

    /// Whether the coverage of some pair can switch along a plan: some
    /// obstacle occludes (spec §9) or some sensor has a footprint (spec
    /// §10). Only then does [`Self::set_smoothing`] change the working
    /// objective.
    pub fn has_coverage_edges(&self) -> bool {
        self.edges
    }

    /// Sets the smoothed coverage of the working objective (module docs):
    /// sharpness `β` (1/m, finite and > 0), or `None` for the exact
    /// coverage. Without occluders and footprints
    /// ([`Self::has_coverage_edges`]) it changes nothing.
    pub fn set_smoothing(&mut self, beta: Option<f64>) {
        debug_assert!(beta.is_none_or(|b| b.is_finite() && b > 0.0));
        self.smoothing = beta;
        if beta.is_some() && self.vis.is_empty() {
            self.vis = vec![(1.0, Vector2::zeros(), 0.0); self.terms.len()];
        }
    }

    /// Sets the constraint penalty of the working objective (module docs);
    /// `None` for none.
    ///
    /// # Panics
    /// If the multipliers are not one per constraint.
    pub fn set_penalty(&mut self, penalty: Option<Penalty>) {
        if let Some(p) = &penalty {
            assert_eq!(
                p.lambda.len(),
                self.constraints.len(),
                "one multiplier per constraint"
            );
        }
        self.penalty = penalty;
    }

    /// The constraint penalty, if set.
    pub fn penalty(&self) -> Option<&Penalty> {
        self.penalty.as_ref()
    }

    /// The constraint penalty, if set, for the multiplier update.
    pub fn penalty_mut(&mut self) -> Option<&mut Penalty> {
        self.penalty.as_mut()
    }

    /// The exact `J(x)` of spec §3 and §9, whatever augmentation is set.
    pub fn exact_value(&mut self, x: &[f64], param: Parametrization) -> f64 {
        let (beta, pen) = (self.smoothing.take(), self.penalty.take());
        let j = self.value(x, param);
        (self.smoothing, self.penalty) = (beta, pen);
        j
    }

    /// The violation (m) of the constraints at the trajectories of the last
    /// evaluation (spec §9; 0 when feasible).
    pub fn last_violation(&self) -> f64 {
        self.constraints.violation(&self.states)
    }

    /// The smallest [`Physics::coverage_graze`] (m) over the measurements
    /// (every UAV, target and step) at the trajectories of the last
    /// evaluation: how near a line of sight passes an occluder's edge or a
    /// target lies to a footprint's edge; `+∞` without occluders and
    /// footprints.
    pub fn last_sight_graze(&self) -> f64 {
        let h = self.h;
        let mut g = f64::INFINITY;
        if !self.edges {
            return g;
        }
        for t in &self.targets {
            for (k, tp) in t.positions.iter().enumerate().take(h) {
                for (j, u) in self.uavs.iter().enumerate() {
                    let s = &self.states[j * (h + 1) + k + 1];
                    let p = Vector2::new(s.x, s.y);
                    g = g.min(self.physics.coverage_graze(&u.sensor, p, s.heading, *tp));
                }
            }
        }
        g
    }

    /// The smallest slack `min_c (−g_c)` (m) of the constraints at the
    /// trajectories of the last evaluation: ≥ 0 when feasible, `+∞`
    /// without constraints.
    pub fn last_slack(&self) -> f64 {
        -self.constraints.worst(&self.states)
    }

    /// The multiplier update of the penalty at the trajectories of the last
    /// evaluation ([`PositionConstraints::update_multipliers`]); returns
    /// the largest tightened constraint value and the residual (m), or
    /// `None` without a penalty.
    pub fn update_multipliers(&mut self) -> Option<(f64, f64)> {
        let pen = self.penalty.as_mut()?;
        Some(self.constraints.update_multipliers(&self.states, pen))
    }

    fn smoothed(&self) -> Option<f64> {
        self.smoothing.filter(|_| self.edges)
    }

    /// The penalty at the last rollout, adding its position gradient into
    /// `pos_bar` when `adjoint`.
    fn penalty_term(&mut self, adjoint: bool) -> f64 {
        match &self.penalty {
            None => 0.0,
            Some(pen) => self.constraints.penalty(
                &self.states,
                pen,
                adjoint.then_some(&mut self.pos_bar[..]),
            ),
        }
    }

    /// Length of the decision vector (`2 H` per UAV).
    pub fn dim(&self) -> usize {
        2 * self.h * self.uavs.len()
    }

    /// Horizon `H`.
    pub fn horizon(&self) -> usize {
        self.h
    }

    /// Per-step costs `Σ_i c(P_{i,k})`, `k = 1..=H`, of the last evaluation.
    pub fn step_costs(&self) -> &[f64] {
        &self.step_costs
    }

    /// UAV states `s_0..s_H` of UAV `j` from the last evaluation.
    pub fn trajectory(&self, j: usize) -> &[UavState] {
        &self.states[j * (self.h + 1)..(j + 1) * (self.h + 1)]
    }

    /// Posterior covariance of target `i` at step `k` (1..=H) from the last
    /// evaluation.
    pub fn posterior(&self, i: usize, k: usize) -> Matrix4<f64> {
        self.posts[i * self.h + k - 1].to_matrix()
    }

    /// `J(x)` (the working objective when an augmentation is set; module
    /// docs).
    pub fn value(&mut self, x: &[f64], param: Parametrization) -> f64 {
        debug_assert_eq!(x.len(), self.dim());
        self.rollout(x, param, false);
        let j = self.filter_forward(false);
        j + self.penalty_term(false)
    }

    /// `J(x)`, writing `∇J(x)` into `grad` (the working objective when an
    /// augmentation is set; module docs).
    ///
    /// Where the speed clamp binds (controls parametrisation) the gradient
    /// is the one-sided derivative with the clamp's derivative taken as 1
    /// when `V + a T` lies in `[V_min, V_max]` and 0 outside.
    pub fn value_and_gradient(
        &mut self,
        x: &[f64],
        param: Parametrization,
        grad: &mut [f64],
    ) -> f64 {
        debug_assert_eq!(x.len(), self.dim());
        debug_assert_eq!(grad.len(), self.dim());
        self.rollout(x, param, true);
        let j = self.filter_forward(true);
        self.filter_backward();
        let j = j + self.penalty_term(true);
        self.kinematics_backward(param, grad);
        j
    }

    /// [`Self::value_and_gradient`] in two halves, for a line search that
    /// needs the gradient only at the points it accepts: `J(x)` (the
    /// working objective, as [`Self::value`]), keeping the forward pass for
    /// [`Self::gradient_of_last`]. The two together compute the same value
    /// and gradient as `value_and_gradient`, to the last bit.
    pub fn value_keeping_adjoint(&mut self, x: &[f64], param: Parametrization) -> f64 {
        debug_assert_eq!(x.len(), self.dim());
        self.rollout(x, param, true);
        let j = self.filter_forward(true);
        j + match &self.penalty {
            None => 0.0,
            Some(pen) => {
                self.constraints
                    .penalty_keeping_gradient(&self.states, pen, &mut self.penalty_grad)
            }
        }
    }

    /// `∇J` at the point of the last [`Self::value_keeping_adjoint`] (with
    /// the same `param`, no evaluation in between), written into `grad`.
    pub fn gradient_of_last(&mut self, param: Parametrization, grad: &mut [f64]) {
        debug_assert_eq!(grad.len(), self.dim());
        self.filter_backward();
        // The penalty's value is the one already added; its gradient, kept
        // by that pass, goes into the position adjoints after the filter's,
        // as in `value_and_gradient`.
        if self.penalty.is_some() {
            self.penalty_grad.add_to(&mut self.pos_bar);
        }
        self.kinematics_backward(param, grad);
    }

    /// Converts a control vector into the speeds parametrisation (the speeds
    /// the clamped model flies).
    pub fn controls_to_speeds(&self, u: &[f64], z: &mut [f64]) {
        let h = self.h;
        for (j, uav) in self.uavs.iter().enumerate() {
            let mut v = uav.state.speed;
            for k in 0..h {
                let i = (j * h + k) * 2;
                v = uav.limits.speed_after(v, u[i], self.physics.dt).0;
                z[i] = v;
                z[i + 1] = u[i + 1];
            }
        }
    }

    /// Converts a speeds vector into controls: `a_k = (V_{k+1} − V_k)/T`,
    /// clamped into `±accel_max` against rounding.
    pub fn speeds_to_controls(&self, z: &[f64], u: &mut [f64]) {
        let h = self.h;
        for (j, uav) in self.uavs.iter().enumerate() {
            let mut v = uav.state.speed;
            let amax = uav.limits.accel_max;
            for k in 0..h {
                let i = (j * h + k) * 2;
                u[i] = ((z[i] - v) / self.physics.dt).clamp(-amax, amax);
                u[i + 1] = z[i + 1];
                v = z[i];
            }
        }
    }

    /// The UAV trajectories of `x`; `adjoint` also keeps the clamp states
    /// and the trigonometry for the backward pass.
    fn rollout(&mut self, x: &[f64], param: Parametrization, adjoint: bool) {
        let (h, dt) = (self.h, self.physics.dt);
        for (j, uav) in self.uavs.iter().enumerate() {
            let base = j * (h + 1);
            let mut s = uav.state;
            self.states[base] = s;
            for k in 0..h {
                let i = (j * h + k) * 2;
                let tb = x[i + 1].tan();
                let next_speed = match param {
                    Parametrization::Controls => {
                        let (v, free) = uav.limits.speed_after(s.speed, x[i], dt);
                        if adjoint {
                            self.free[j * h + k] = free;
                        }
                        v
                    }
                    Parametrization::Speeds => x[i],
                };
                let (next, trig) = self.physics.step(&s, next_speed, tb);
                if adjoint {
                    self.trig[j * h + k] = [trig.sin_heading, trig.cos_heading, tb];
                }
                s = next;
                self.states[base + k + 1] = s;
            }
        }
    }

    /// Forward Kalman recursion; `adjoint` also stores the gains for the
    /// backward pass.
    fn filter_forward(&mut self, adjoint: bool) -> f64 {
        // Two instances: without occluders every pair observes, and the
        // compiler drops the fusion's `None` paths.
        if let Some(beta) = self.smoothed() {
            self.filter_forward_in::<true, true>(adjoint, beta)
        } else if self.limited {
            self.filter_forward_in::<true, false>(adjoint, 0.0)
        } else {
            self.filter_forward_in::<false, false>(adjoint, 0.0)
        }
    }

    /// [`Self::filter_forward`]; `OCCLUSION`: some obstacle may block a
    /// line of sight or some sensor has a footprint or `Pd < 1` (spec §10); `SMOOTH`: with the smoothed visibility of sharpness
    /// `beta` (module docs).
    fn filter_forward_in<const OCCLUSION: bool, const SMOOTH: bool>(
        &mut self,
        adjoint: bool,
        beta: f64,
    ) -> f64 {
        let (h, nu) = (self.h, self.uavs.len());
        self.step_costs.iter_mut().for_each(|c| *c = 0.0);
        let mut total = 0.0;
        for (ti, t) in self.targets.iter().enumerate() {
            let mut p = t.cov0;
            for k in 0..h {
                let pp = t.model.predict(&p);
                let tp = t.positions[k];
                let base = (ti * h + k) * nu;
                // The sensor terms of the UAVs (see `Fusion`): `R` with one
                // UAV, `R⁻¹` with several, `None` where a UAV does not see
                // the target; kept with the offsets for the adjoint.
                let r_eff = if nu == 1 {
                    // `self.fusion` is `Fusion::SINGLE` here; the constant
                    // lets the compiler drop the fusion's branches.
                    let fusion = Fusion::SINGLE;
                    let (u, s) = (&self.uavs[0], &self.states[k + 1]);
                    let pos = Vector2::new(s.x, s.y);
                    let term = sensor_term::<OCCLUSION, SMOOTH>(
                        &self.physics,
                        fusion,
                        u,
                        (pos, s.heading, tp),
                        beta,
                        &mut self.vis,
                        base,
                    );
                    if adjoint {
                        self.offsets[base] = tp - pos;
                        self.terms[base] = term;
                    }
                    fusion.r_eff(std::iter::once(term))
                } else {
                    let (physics, fusion) = (&self.physics, self.fusion);
                    let (states, offsets, terms, vis) = (
                        &self.states,
                        &mut self.offsets,
                        &mut self.terms,
                        &mut self.vis,
                    );
                    fusion.r_eff(self.uavs.iter().enumerate().map(|(j, u)| {
                        let s = &states[j * (h + 1) + k + 1];
                        let pos = Vector2::new(s.x, s.y);
                        let term = sensor_term::<OCCLUSION, SMOOTH>(
                            physics,
                            fusion,
                            u,
                            (pos, s.heading, tp),
                            beta,
                            vis,
                            base + j,
                        );
                        offsets[base + j] = tp - pos;
                        terms[base + j] = term;
                        term
                    }))
                };
                let (post, gain) = pp.update_with_gain(r_eff);
                p = post;
                self.posts[ti * h + k] = p;
                if adjoint {
                    self.gains[ti * h + k] = gain;
                }
                let c = p.cost(self.kind);
                self.step_costs[k] += c;
                total += c;
            }
        }
        total
    }

    fn filter_backward(&mut self) {
        let (h, nu) = (self.h, self.uavs.len());
        let smooth = self.smoothed().is_some();
        self.pos_bar.iter_mut().for_each(|v| *v = Vector2::zeros());
        if smooth {
            self.head_bar.iter_mut().for_each(|v| *v = 0.0);
        }
        for (ti, t) in self.targets.iter().enumerate() {
            let f = &t.f;
            let mut pbar = Matrix4::zeros();
            for k in (0..h).rev() {
                pbar += self.weight;
                let p = self.posts[ti * h + k].to_matrix();
                let gain = &self.gains[ti * h + k];
                // S̄ = −(P Gᵀ)ᵀ P̄ (P Gᵀ)
                let pg: Matrix4x2<f64> = p.fixed_columns::<2>(0).into_owned();
                let sbar = -(pg.transpose() * pbar * pg);
                for j in 0..nu {
                    let idx = (ti * h + k) * nu + j;
                    // A UAV that does not see the target has no `R` term.
                    let Some(term) = self.terms[idx] else {
                        continue;
                    };
                    let rinv = unpack2(if self.fusion.is_single() {
                        inverse_sym2(term)
                    } else {
                        term
                    });
                    let u = &self.uavs[j];
                    if smooth {
                        // W = v R⁻¹ (`rinv` here): R̄ = −W S̄ W / v and
                        // ∂J/∂v = ⟨S̄, W⟩ / v (module docs).
                        let (v, dv, dh) = self.vis[idx];
                        let rbar = -(rinv * sbar * rinv) / v;
                        let gd = u
                            .sensor
                            .covariance_adjoint(self.offsets[idx], u.altitude, &rbar);
                        let vbar = sbar.component_mul(&rinv).sum() / v;
                        self.pos_bar[j * h + k] += dv * vbar - gd;
                        self.head_bar[j * h + k] += dh * vbar;
                    } else {
                        // With `Pd < 1` the term is `W = Pd R⁻¹` (spec §10):
                        // `R̄ = −W S̄ W / Pd`.
                        let pd = u.sensor.detection_probability;
                        let mut rbar = -(rinv * sbar * rinv);
                        if pd < 1.0 {
                            rbar /= pd;
                        }
                        let gd = u
                            .sensor
                            .covariance_adjoint(self.offsets[idx], u.altitude, &rbar);
                        // d = p_target − p_uav
                        self.pos_bar[j * h + k] -= gd;
                    }
                }
                // P̄p = Lᵀ P̄ L, L = I − K G
                let mut l = Matrix4::identity();
                {
                    let mut c = l.fixed_columns_mut::<2>(0);
                    c -= gain;
                }
                let ppbar = l.transpose() * pbar * l;
                pbar = f.transpose() * ppbar * f;
            }
        }
    }

    fn kinematics_backward(&self, param: Parametrization, grad: &mut [f64]) {
        let (h, dt, g) = (self.h, self.physics.dt, self.physics.gravity);
        // The smoothed footprints see the heading of the observing state.
        let heading_seen = self.smoothed().is_some();
        for j in 0..self.uavs.len() {
            let (mut xb, mut yb, mut thb, mut vb) = (0.0, 0.0, 0.0, 0.0);
            for k in (0..h).rev() {
                // Step k → k+1; state k+1 observes.
                let pb = self.pos_bar[j * h + k];
                xb += pb.x;
                yb += pb.y;
                if heading_seen {
                    thb += self.head_bar[j * h + k];
                }
                let s = &self.states[j * (h + 1) + k];
                let i = (j * h + k) * 2;
                let [sn, cs, tb] = self.trig[j * h + k];
                let v = s.speed;
                grad[i + 1] = thb * g * dt * (1.0 + tb * tb) / v;
                let vb_kin = dt * (cs * xb + sn * yb) - thb * g * dt * tb / (v * v);
                match param {
                    Parametrization::Controls => {
                        let pass = if self.free[j * h + k] { vb } else { 0.0 };
                        grad[i] = pass * dt;
                        vb = vb_kin + pass;
                    }
                    Parametrization::Speeds => {
                        grad[i] = vb;
                        vb = vb_kin;
                    }
                }
                thb += v * dt * (cs * yb - sn * xb);
            }
        }
    }
}

#[cfg(test)]
mod tests;
