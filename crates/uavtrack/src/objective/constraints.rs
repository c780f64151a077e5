//! The position constraints of spec §9 as smooth functions of the UAV
//! positions, and the augmented-Lagrangian penalty of the continuous
//! solvers.
//!
//! Constraint `c` is `g_c(p) ≤ 0` with
//!
//! ```text
//! no-fly disc (centre c, radius r), UAV j, step k:  g = r − |p_jk − c|
//! separation d_min, pair j < l, step k:              g = d_min − |p_jk − p_lk|
//! ```
//!
//! for `k = 1..H` (the violation of spec §9 is `max(0, max_c g_c)`). Their
//! order: the discs per UAV and step (`(j H + k − 1) n_discs + o`), then the
//! pairs per step.
//!
//! The penalty of [`PositionConstraints::penalty`] is the augmented
//! Lagrangian term of inequality constraints (as in OpEn's ALM, or
//! Birgin & Martínez's PHR form) on the constraints tightened by a margin
//! `δ ≥ 0`, `ĝ_c = g_c + δ`:
//!
//! ```text
//! Ψ(p; λ, ρ) = (ρ/2) Σ_c [ max(0, ĝ_c + λ_c/ρ)² − (λ_c/ρ)² ],
//! ∂Ψ/∂p      = Σ_c max(0, λ_c + ρ ĝ_c) ∂g_c/∂p,
//! ```
//!
//! continuously differentiable in `p` (the distances are smooth away from
//! coincident points, where the gradient is taken in a fixed direction).

use crate::model::UavState;
use crate::problem::Problem;
use nalgebra::Vector2;

/// The no-fly discs and the separation of a problem, for `H` steps.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PositionConstraints {
    /// No-fly discs `(centre, radius)`.
    discs: Vec<(Vector2<f64>, f64)>,
    /// Minimum separation (m); 0: none.
    min_separation: f64,
    n_uav: usize,
    h: usize,
}

/// The multipliers and penalty parameter of the augmented Lagrangian.
#[derive(Debug, Clone, PartialEq)]
pub struct Penalty {
    /// Penalty parameter `ρ > 0`.
    pub rho: f64,
    /// Margin `δ ≥ 0` (m) by which the constraints are tightened.
    pub margin: f64,
    /// Multipliers `λ_c ≥ 0`, one per constraint.
    pub lambda: Vec<f64>,
}

/// Unit vector from `b` to `a`, and `|a − b|`; a fixed direction when they
/// coincide.
#[inline]
fn direction(a: Vector2<f64>, b: Vector2<f64>) -> (Vector2<f64>, f64) {
    let d = a - b;
    let n = d.norm();
    if n > 0.0 {
        (d / n, n)
    } else {
        (Vector2::new(1.0, 0.0), 0.0)
    }
}

impl PositionConstraints {
    /// The constraints of `problem` (its no-fly discs and separation) over
    /// its horizon.
    pub fn new(problem: &Problem) -> Self {
        let env = &problem.environment;
        let n_uav = problem.uavs.len();
        Self {
            discs: env
                .obstacles
                .iter()
                .filter(|o| o.no_fly)
                .map(|o| (o.center, o.radius))
                .collect(),
            min_separation: if n_uav > 1 { env.min_separation } else { 0.0 },
            n_uav,
            h: problem.horizon,
        }
    }

    /// Whether there is no constraint.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn pairs(&self) -> usize {
        if self.min_separation > 0.0 {
            self.n_uav * (self.n_uav - 1) / 2
        } else {
            0
        }
    }

    /// Number of constraints.
    pub fn len(&self) -> usize {
        self.h * (self.n_uav * self.discs.len() + self.pairs())
    }

    /// Position of UAV `j` at step `k` (1..=H) in `states` (the layout of
    /// the objective: `H + 1` states per UAV).
    #[inline]
    fn pos(&self, states: &[UavState], j: usize, k: usize) -> Vector2<f64> {
        let s = &states[j * (self.h + 1) + k];
        Vector2::new(s.x, s.y)
    }

    /// Calls `f(c, g_c, (j, ∂g/∂p_j), (l, ∂g/∂p_l))` for every constraint
    /// in order (`l` only for pairs), with the step index `k − 1` folded
    /// into the UAV indices as `j H + k − 1`.
    #[inline]
    fn for_each(
        &self,
        states: &[UavState],
        mut f: impl FnMut(usize, f64, (usize, Vector2<f64>), Option<(usize, Vector2<f64>)>),
    ) {
        let h = self.h;
        let mut c = 0;
        for j in 0..self.n_uav {
            for k in 1..=h {
                let p = self.pos(states, j, k);
                for &(centre, r) in &self.discs {
                    let (u, d) = direction(p, centre);
                    f(c, r - d, (j * h + k - 1, -u), None);
                    c += 1;
                }
            }
        }
        if self.pairs() > 0 {
            for k in 1..=h {
                for j in 0..self.n_uav {
                    for l in j + 1..self.n_uav {
                        let (u, d) = direction(self.pos(states, j, k), self.pos(states, l, k));
                        f(
                            c,
                            self.min_separation - d,
                            (j * h + k - 1, -u),
                            Some((l * h + k - 1, u)),
                        );
                        c += 1;
                    }
                }
            }
        }
    }

    /// The values `g_c` (m; > 0: violated) at `states`, into `out`.
    pub fn values(&self, states: &[UavState], out: &mut [f64]) {
        debug_assert_eq!(out.len(), self.len());
        self.for_each(states, |c, g, _, _| out[c] = g);
    }

    /// The violation `max(0, max_c g_c)` (m) at `states` (spec §9).
    pub fn violation(&self, states: &[UavState]) -> f64 {
        self.worst(states).max(0.0)
    }

    /// The largest `g_c` (m) at `states`: `−∞` without constraints, ≤ 0
    /// when every constraint holds (its negative is the smallest slack).
    pub fn worst(&self, states: &[UavState]) -> f64 {
        let mut v = f64::NEG_INFINITY;
        self.for_each(states, |_, g, _, _| v = v.max(g));
        v
    }

    /// The penalty `Ψ(p; λ, ρ)` at `states` (module docs); with `grad`,
    /// adds `∂Ψ/∂p` into it (index `j H + k − 1`, as the objective's
    /// position adjoints).
    pub fn penalty(
        &self,
        states: &[UavState],
        pen: &Penalty,
        mut grad: Option<&mut [Vector2<f64>]>,
    ) -> f64 {
        debug_assert_eq!(pen.lambda.len(), self.len());
        let rho = pen.rho;
        let mut total = 0.0;
        self.for_each(states, |c, g, (a, ga), b| {
            let lam = pen.lambda[c];
            let m = (lam + rho * (g + pen.margin)).max(0.0);
            total += (m * m - lam * lam) / (2.0 * rho);
            if m > 0.0 {
                if let Some(gr) = grad.as_deref_mut() {
                    gr[a] += ga * m;
                    if let Some((l, gl)) = b {
                        gr[l] += gl * m;
                    }
                }
            }
        });
        total
    }

    /// The multiplier update `λ_c ← max(0, λ_c + ρ ĝ_c)` at `states`;
    /// returns `max_c ĝ_c` (m; ≤ 0: the tightened constraints hold) and the
    /// ALM residual `max_c |Δλ_c| / ρ = max_c |max(ĝ_c, −λ_c/ρ)|` (m; 0
    /// without constraints).
    pub fn update_multipliers(&self, states: &[UavState], pen: &mut Penalty) -> (f64, f64) {
        let (mut worst, mut residual) = (f64::NEG_INFINITY, 0.0f64);
        let (rho, margin) = (pen.rho, pen.margin);
        let lambda = &mut pen.lambda;
        self.for_each(states, |c, g, _, _| {
            let gh = g + margin;
            worst = worst.max(gh);
            let new = (lambda[c] + rho * gh).max(0.0);
            residual = residual.max((new - lambda[c]).abs() / rho);
            lambda[c] = new;
        });
        (worst, residual)
    }
}
