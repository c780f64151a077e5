//! The position constraints of spec §9 (v3: the whole path) as piecewise
//! smooth functions of the UAV positions, and the augmented-Lagrangian
//! penalty of the continuous solvers.
//!
//! Within step `k` (`k = 0..H−1`) UAV `j` flies the segment
//! `[p_jk, p_j,k+1]`. Constraint `c` is `g_c(p) ≤ 0` with
//!
//! ```text
//! no-fly disc (centre c, radius r), UAV j, step k:  g = r − dist(c, [p_jk, p_j,k+1])
//! separation d_min, pair j < l, step k:              g = d_min − dist(0, [p_jk − p_lk, p_j,k+1 − p_l,k+1])
//! ```
//!
//! (the second distance is the pair's closest approach during the step:
//! their relative motion is linear). The violation of spec §9 is
//! `max(0, max_c g_c)`. Their order: the discs per UAV and step
//! (`(j H + k) n_discs + o`), then the pairs per step. The positions `p_j0`
//! are fixed (the initial state), so a step-0 constraint depends on
//! `p_j1` only.
//!
//! The distance from a point to a segment is smooth where the nearest
//! point is inside the segment and where it is an end, with gradients
//! `(1 − t) u` and `t u` with respect to the ends (`t` the nearest point's
//! parameter, `u` the unit offset, [`segment_distance_grads`]); at the
//! switch between the two the gradient is continuous (the nearest point
//! moves continuously), so the distance is C¹ away from `d = 0`.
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
//! continuously differentiable in `p` away from zero distances (where the
//! gradient is taken in a fixed direction).

use crate::model::UavState;
use crate::model::environment::{nearest_on_segment, segment_distance_grads};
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

/// The gradients of one constraint: up to four `(position index, ∂g/∂p)`
/// (index `j H + k − 1` of `p_jk`, `k ≥ 1`; the fixed `p_j0` has none).
#[derive(Debug, Clone, Copy)]
struct Grads {
    entries: [(usize, Vector2<f64>); 4],
    len: usize,
}

impl Grads {
    #[inline]
    fn new() -> Self {
        Self {
            entries: [(0, Vector2::zeros()); 4],
            len: 0,
        }
    }

    /// Adds `g` for `p_jk` (nothing at `k = 0`).
    #[inline]
    fn push(&mut self, h: usize, j: usize, k: usize, g: Vector2<f64>) {
        if k > 0 {
            self.entries[self.len] = (j * h + k - 1, g);
            self.len += 1;
        }
    }

    #[inline]
    fn as_slice(&self) -> &[(usize, Vector2<f64>)] {
        &self.entries[..self.len]
    }
}

/// Adds the two gradients of one constraint term (those of the ends of a
/// segment) into the position gradient.
type AddGrads<'a> = &'a dyn Fn(&mut [Vector2<f64>], Vector2<f64>, Vector2<f64>);

/// Whether the point `c` is farther than `reach` (m) from the box
/// `[lo, hi]` by a margin far above the rounding of a point–segment
/// distance: then the distance from `c` to any segment inside the box,
/// as computed by [`segment_distance_grads`], exceeds `reach`, and
/// `reach − d` is negative. A NaN answers `false`.
#[inline]
fn far_from_box(lo: Vector2<f64>, hi: Vector2<f64>, c: Vector2<f64>, reach: f64) -> bool {
    let scale = c.abs().max() + lo.abs().max().max(hi.abs().max());
    let need = reach * (1.0 + 1e-9) + 1e-9 * (1.0 + scale);
    c.x + need < lo.x || c.x - need > hi.x || c.y + need < lo.y || c.y - need > hi.y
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

    /// Position of UAV `j` at step `k` (0..=H) in `states` (the layout of
    /// the objective: `H + 1` states per UAV).
    #[inline]
    fn pos(&self, states: &[UavState], j: usize, k: usize) -> Vector2<f64> {
        let s = &states[j * (self.h + 1) + k];
        Vector2::new(s.x, s.y)
    }

    /// Calls `f(c, g_c, grads)` for every constraint in order, `grads` the
    /// nonzero `(position index, ∂g_c/∂p)` ([`Grads`]); without `GRAD` the
    /// gradients are not computed (`grads` is empty).
    #[inline]
    fn for_each<const GRAD: bool>(
        &self,
        states: &[UavState],
        mut f: impl FnMut(usize, f64, &[(usize, Vector2<f64>)]),
    ) {
        let h = self.h;
        let mut c = 0;
        for j in 0..self.n_uav {
            for k in 0..h {
                let (a, b) = (self.pos(states, j, k), self.pos(states, j, k + 1));
                for &(centre, r) in &self.discs {
                    let (d, ga, gb) = segment_distance_grads(a, b, centre);
                    let mut gr = Grads::new();
                    if GRAD {
                        gr.push(h, j, k, -ga);
                        gr.push(h, j, k + 1, -gb);
                    }
                    f(c, r - d, gr.as_slice());
                    c += 1;
                }
            }
        }
        if self.pairs() > 0 {
            for k in 0..h {
                for j in 0..self.n_uav {
                    let (aj, bj) = (self.pos(states, j, k), self.pos(states, j, k + 1));
                    for l in j + 1..self.n_uav {
                        let (al, bl) = (self.pos(states, l, k), self.pos(states, l, k + 1));
                        let (d, g0, g1) =
                            segment_distance_grads(aj - al, bj - bl, Vector2::zeros());
                        let mut gr = Grads::new();
                        if GRAD {
                            gr.push(h, j, k, -g0);
                            gr.push(h, l, k, g0);
                            gr.push(h, j, k + 1, -g1);
                            gr.push(h, l, k + 1, g1);
                        }
                        f(c, self.min_separation - d, gr.as_slice());
                        c += 1;
                    }
                }
            }
        }
    }

    /// Shifts multipliers (one per constraint, in the order of the module
    /// docs) by one step, for the problem one receding-horizon step later:
    /// the multiplier of step `k + 1` becomes that of step `k`, the last
    /// step keeps its own.
    pub fn shift_multipliers(&self, lambda: &mut [f64]) {
        debug_assert_eq!(lambda.len(), self.len());
        let h = self.h;
        if h < 2 {
            return;
        }
        let nd = self.discs.len();
        // Discs: blocks of H steps of `nd` per UAV.
        for j in 0..self.n_uav {
            let base = j * h * nd;
            lambda.copy_within(base + nd..base + h * nd, base);
        }
        // Pairs: H blocks of `pairs` after the discs.
        let np = self.pairs();
        let base = self.n_uav * h * nd;
        lambda.copy_within(base + np..base + h * np, base);
    }

    /// The values `g_c` (m; > 0: violated) at `states`, into `out`.
    pub fn values(&self, states: &[UavState], out: &mut [f64]) {
        debug_assert_eq!(out.len(), self.len());
        self.for_each::<false>(states, |c, g, _| out[c] = g);
    }

    /// The violation `max(0, max_c g_c)` (m) at `states` (spec §9).
    pub fn violation(&self, states: &[UavState]) -> f64 {
        self.worst(states).max(0.0)
    }

    /// The largest `g_c` (m) at `states`: `−∞` without constraints, ≤ 0
    /// when every constraint holds (its negative is the smallest slack).
    pub fn worst(&self, states: &[UavState]) -> f64 {
        let mut v = f64::NEG_INFINITY;
        self.for_each::<false>(states, |_, g, _| v = v.max(g));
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
        let (h, rho, margin) = (self.h, pen.rho, pen.margin);
        let mut total = 0.0;
        // The term of constraint `c` of value `r − d` (the distance `d` of
        // offset `qc` from the nearest point of parameter `t`); `push` adds
        // its gradients, computed only where the term has one
        // (`segment_distance_grads`). A term of `λ_c = m = 0` is exactly
        // zero and skipped.
        let mut term = |c: usize,
                        r: f64,
                        (t, qc): (f64, Vector2<f64>),
                        grad: &mut Option<&mut [Vector2<f64>]>,
                        push: AddGrads<'_>| {
            let d = qc.norm();
            let lam = pen.lambda[c];
            let m = (lam + rho * ((r - d) + margin)).max(0.0);
            if m == 0.0 && lam == 0.0 {
                return;
            }
            total += (m * m - lam * lam) / (2.0 * rho);
            if m > 0.0 {
                if let Some(gr) = grad.as_deref_mut() {
                    let u = if d > 0.0 {
                        qc / d
                    } else {
                        Vector2::new(1.0, 0.0)
                    };
                    push(gr, -(u * (1.0 - t)) * m, -(u * t) * m);
                }
            }
        };
        let mut c = 0;
        for j in 0..self.n_uav {
            for k in 0..h {
                let (a, b) = (self.pos(states, j, k), self.pos(states, j, k + 1));
                let (lo, hi) = (a.inf(&b), a.sup(&b));
                let push = |gr: &mut [Vector2<f64>], ga: Vector2<f64>, gb: Vector2<f64>| {
                    if k > 0 {
                        gr[j * h + k - 1] += ga;
                    }
                    gr[j * h + k] += gb;
                };
                for &(centre, r) in &self.discs {
                    if !(pen.lambda[c] == 0.0 && far_from_box(lo, hi, centre, r + margin)) {
                        term(c, r, nearest_on_segment(a, b, centre), &mut grad, &push);
                    }
                    c += 1;
                }
            }
        }
        if self.pairs() > 0 {
            for k in 0..h {
                for j in 0..self.n_uav {
                    let (aj, bj) = (self.pos(states, j, k), self.pos(states, j, k + 1));
                    for l in j + 1..self.n_uav {
                        let (al, bl) = (self.pos(states, l, k), self.pos(states, l, k + 1));
                        let push = |gr: &mut [Vector2<f64>], g0: Vector2<f64>, g1: Vector2<f64>| {
                            if k > 0 {
                                gr[j * h + k - 1] += g0;
                                gr[l * h + k - 1] -= g0;
                            }
                            gr[j * h + k] += g1;
                            gr[l * h + k] -= g1;
                        };
                        let near = nearest_on_segment(aj - al, bj - bl, Vector2::zeros());
                        term(c, self.min_separation, near, &mut grad, &push);
                        c += 1;
                    }
                }
            }
        }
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
        self.for_each::<false>(states, |c, g, _| {
            let gh = g + margin;
            worst = worst.max(gh);
            let new = (lambda[c] + rho * gh).max(0.0);
            residual = residual.max((new - lambda[c]).abs() / rho);
            lambda[c] = new;
        });
        (worst, residual)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The penalty of the module docs term by term over every constraint,
    /// the gradients from [`PositionConstraints::for_each`].
    fn reference(
        pc: &PositionConstraints,
        states: &[UavState],
        pen: &Penalty,
        grad: &mut [Vector2<f64>],
    ) -> f64 {
        let mut total = 0.0;
        pc.for_each::<true>(states, |c, g, grads| {
            let lam = pen.lambda[c];
            let m = (lam + pen.rho * (g + pen.margin)).max(0.0);
            total += (m * m - lam * lam) / (2.0 * pen.rho);
            if m > 0.0 {
                for &(i, gi) in grads {
                    grad[i] += gi * m;
                }
            }
        });
        total
    }

    #[test]
    fn penalty_is_its_definition_to_the_last_bit() {
        let (n_uav, h) = (3, 5);
        let pc = PositionConstraints {
            discs: vec![
                (Vector2::new(40.0, 10.0), 12.0),
                (Vector2::new(-30.0, 60.0), 20.0),
                (Vector2::new(300.0, -250.0), 15.0),
            ],
            min_separation: 25.0,
            n_uav,
            h,
        };
        // A small linear congruential generator: paths near and far from
        // the discs and from each other.
        let mut seed = 12345u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for trial in 0..200 {
            let states: Vec<UavState> = (0..n_uav * (h + 1))
                .map(|_| UavState {
                    x: -80.0 + 160.0 * next(),
                    y: -40.0 + 140.0 * next(),
                    speed: 10.0,
                    heading: 0.0,
                })
                .collect();
            let lambda: Vec<f64> = (0..pc.len())
                .map(|_| if next() < 0.6 { 0.0 } else { 3.0 * next() })
                .collect();
            let pen = Penalty {
                rho: 0.5 + 10.0 * next(),
                margin: if trial % 2 == 0 { 0.0 } else { 2.0 * next() },
                lambda,
            };
            let mut g_ref = vec![Vector2::zeros(); n_uav * h];
            let mut g = vec![Vector2::zeros(); n_uav * h];
            let v_ref = reference(&pc, &states, &pen, &mut g_ref);
            assert_eq!(
                pc.penalty(&states, &pen, Some(&mut g)).to_bits(),
                v_ref.to_bits()
            );
            assert_eq!(pc.penalty(&states, &pen, None).to_bits(), v_ref.to_bits());
            for (a, b) in g.iter().zip(&g_ref) {
                assert_eq!(
                    (a.x.to_bits(), a.y.to_bits()),
                    (b.x.to_bits(), b.y.to_bits())
                );
            }
        }
    }
}
