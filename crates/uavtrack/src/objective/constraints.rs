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
//! parameter, `u` the unit offset,
//! [`segment_distance_grads`](crate::model::environment::segment_distance_grads)); at the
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
use crate::model::environment::nearest_on_segment;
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

/// One constraint as [`PositionConstraints::for_each`] hands it over:
/// its value, the nearest point it comes from, and the positions its
/// gradient goes to, the gradient itself computed only on request
/// ([`Term::add_grad`]).
#[derive(Debug, Clone, Copy)]
struct Term {
    /// Index of the constraint (the order of the module docs).
    c: usize,
    /// `g_c = r − d` (m): the disc's radius or the separation minus `d`.
    g: f64,
    /// The distance `d = |q − c|` (m) from the centre (or the origin of
    /// the relative motion) to the segment, `q` its nearest point.
    d: f64,
    /// The nearest point's parameter `t ∈ [0, 1]` on the segment.
    t: f64,
    /// The offset `q − c`.
    qc: Vector2<f64>,
    /// Steps of the objective.
    h: usize,
    /// UAV `j` and step `k`: the segment `[p_jk, p_j,k+1]`.
    j: usize,
    k: usize,
    /// The other UAV `l > j` of a separation pair (the segment is that of
    /// `p_j − p_l`); `None` for a disc.
    l: Option<usize>,
}

impl Term {
    /// Adds `s ∂g_c/∂p` into `grad` (index `j H + k − 1` of `p_jk`, as the
    /// objective's position adjoints; the fixed `p_j0` has none): with the
    /// unit offset `u = (q − c)/d` (`(1, 0)` at `d = 0`), `−s (1 − t) u`
    /// for `p_jk` and `−s t u` for `p_j,k+1` (the gradients of
    /// [`segment_distance_grads`](crate::model::environment::segment_distance_grads)),
    /// and the opposite for the other UAV of a pair.
    #[inline]
    fn add_grad(&self, grad: &mut [Vector2<f64>], s: f64) {
        let u = if self.d > 0.0 {
            self.qc / self.d
        } else {
            Vector2::new(1.0, 0.0)
        };
        let (ga, gb) = (-(u * (1.0 - self.t)) * s, -(u * self.t) * s);
        let (h, k) = (self.h, self.k);
        if k > 0 {
            grad[self.j * h + k - 1] += ga;
        }
        grad[self.j * h + k] += gb;
        if let Some(l) = self.l {
            if k > 0 {
                grad[l * h + k - 1] -= ga;
            }
            grad[l * h + k] -= gb;
        }
    }
}

/// The gradient of a penalty kept by
/// [`PositionConstraints::penalty_keeping_gradient`]: its terms that have
/// one, with their weights `m`.
#[derive(Debug, Clone, Default)]
pub struct PenaltyGradient {
    terms: Vec<(Term, f64)>,
}

impl PenaltyGradient {
    /// Adds the kept `∂Ψ/∂p` into `grad` (index `j H + k − 1`, as the
    /// objective's position adjoints), term by term in the order of
    /// [`PositionConstraints::penalty`] with `grad`: the same sums, to
    /// the last bit.
    pub fn add_to(&self, grad: &mut [Vector2<f64>]) {
        for (term, m) in &self.terms {
            term.add_grad(grad, *m);
        }
    }
}

/// Whether the point `c` is farther than `need` (m) from the box
/// `[lo, hi]` along an axis. With `need = reach (1 + 10⁻⁹) + 10⁻⁹ (1 +
/// scale)`, `scale` at least the largest `|x|, |y|` of `c`, `lo` and `hi`,
/// the margin is far above the rounding of a point–segment distance: then
/// the distance from `c` to any segment inside the box, as computed by
/// [`nearest_on_segment`], exceeds `reach`, and `reach − d` is negative.
/// A NaN answers `false`.
#[inline(always)]
fn outside_box(lo: Vector2<f64>, hi: Vector2<f64>, c: Vector2<f64>, need: f64) -> bool {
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

    /// Calls `f` with the [`Term`] of every constraint in order, except
    /// the no-fly discs that `skip` lets it leave out: where `skip(c)` is
    /// `Some(δ)`, disc constraint `c` (of radius `r`) is left out when its
    /// centre is farther than `r + δ` from the bounding box of the
    /// segment, so that certainly `g_c + δ < 0` ([`outside_box`]); with
    /// `None` it is visited. The one loop of [`values`](Self::values),
    /// [`worst`](Self::worst), [`penalty`](Self::penalty) and
    /// [`update_multipliers`](Self::update_multipliers).
    #[inline]
    fn for_each(
        &self,
        states: &[UavState],
        skip: impl Fn(usize) -> Option<f64>,
        mut f: impl FnMut(Term),
    ) {
        let h = self.h;
        // The `outside_box` test of disc `c`, `reach = r + m` against every
        // segment with one scale for all: the largest `|x|, |y|` of the
        // centres and positions, at least the scale of each test (a margin
        // as large or larger; the rounding of the sum is far below it).
        let scale = self
            .discs
            .iter()
            .fold(0.0f64, |s, (c, _)| s.max(c.abs().max()))
            + states[..self.n_uav * (h + 1)]
                .iter()
                .fold(0.0f64, |s, st| s.max(st.x.abs()).max(st.y.abs()));
        let tail = 1e-9 * (1.0 + scale);
        let mut c = 0;
        for j in 0..self.n_uav {
            for k in 0..h {
                let (a, b) = (self.pos(states, j, k), self.pos(states, j, k + 1));
                let (lo, hi) = (a.inf(&b), a.sup(&b));
                for &(centre, r) in &self.discs {
                    if !skip(c)
                        .is_some_and(|m| outside_box(lo, hi, centre, (r + m) * (1.0 + 1e-9) + tail))
                    {
                        let (t, qc) = nearest_on_segment(a, b, centre);
                        let d = qc.norm();
                        let (g, l) = (r - d, None);
                        f(Term {
                            c,
                            g,
                            d,
                            t,
                            qc,
                            h,
                            j,
                            k,
                            l,
                        });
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
                        let (t, qc) = nearest_on_segment(aj - al, bj - bl, Vector2::zeros());
                        let d = qc.norm();
                        let (g, l) = (self.min_separation - d, Some(l));
                        f(Term {
                            c,
                            g,
                            d,
                            t,
                            qc,
                            h,
                            j,
                            k,
                            l,
                        });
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
        self.for_each(states, |_| None, |term| out[term.c] = term.g);
    }

    /// The violation `max(0, max_c g_c)` (m) at `states` (spec §9).
    pub fn violation(&self, states: &[UavState]) -> f64 {
        self.worst(states).max(0.0)
    }

    /// The largest `g_c` (m) at `states`: `−∞` without constraints, ≤ 0
    /// when every constraint holds (its negative is the smallest slack).
    pub fn worst(&self, states: &[UavState]) -> f64 {
        let mut v = f64::NEG_INFINITY;
        self.for_each(states, |_| None, |term| v = v.max(term.g));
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
        self.penalty_with(
            states,
            pen,
            #[inline(always)]
            |term, m| {
                if let Some(gr) = grad.as_deref_mut() {
                    term.add_grad(gr, m);
                }
            },
        )
    }

    /// The penalty `Ψ(p; λ, ρ)` at `states`, as [`Self::penalty`], keeping
    /// in `kept` what its gradient needs (the terms that have one, in
    /// order) for [`PenaltyGradient::add_to`]: the value and the gradient
    /// of `penalty` with `grad`, to the last bit, without a second pass
    /// over the constraints.
    pub fn penalty_keeping_gradient(
        &self,
        states: &[UavState],
        pen: &Penalty,
        kept: &mut PenaltyGradient,
    ) -> f64 {
        kept.terms.clear();
        let terms = &mut kept.terms;
        self.penalty_with(
            states,
            pen,
            #[inline(always)]
            |term, m| terms.push((term, m)),
        )
    }

    /// The one loop of [`Self::penalty`] and
    /// [`Self::penalty_keeping_gradient`]: the value, calling `active`
    /// with each term of `m > 0` (its gradient is `m ∂g_c/∂p`) in order.
    #[inline(always)]
    fn penalty_with(
        &self,
        states: &[UavState],
        pen: &Penalty,
        mut active: impl FnMut(Term, f64),
    ) -> f64 {
        debug_assert_eq!(pen.lambda.len(), self.len());
        let (rho, margin) = (pen.rho, pen.margin);
        let lambda = &pen.lambda;
        let mut total = 0.0;
        // A term of `λ_c = m = 0` is exactly zero: left out, and so are the
        // far discs of `λ_c = 0` (`ĝ_c < 0`, so `m = 0`); its gradient only
        // where it has one (`m > 0`).
        self.for_each(
            states,
            |c| (lambda[c] == 0.0).then_some(margin),
            // Inlined into both loops (the separation's too).
            #[inline(always)]
            |term| {
                let lam = lambda[term.c];
                let m = (lam + rho * (term.g + margin)).max(0.0);
                if m == 0.0 && lam == 0.0 {
                    return;
                }
                total += (m * m - lam * lam) / (2.0 * rho);
                if m > 0.0 {
                    active(term, m);
                }
            },
        );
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
        self.for_each(
            states,
            |_| None,
            |Term { c, g, .. }| {
                let gh = g + margin;
                worst = worst.max(gh);
                let new = (lambda[c] + rho * gh).max(0.0);
                residual = residual.max((new - lambda[c]).abs() / rho);
                lambda[c] = new;
            },
        );
        (worst, residual)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::environment::segment_distance_grads;

    /// Every constraint in the order of the module docs, straight from
    /// [`segment_distance_grads`]: `g_c` and its `(position index,
    /// ∂g_c/∂p)` (index `j H + k − 1` of `p_jk`; none for the fixed `p_j0`).
    #[allow(clippy::type_complexity)]
    fn definition(
        pc: &PositionConstraints,
        states: &[UavState],
    ) -> Vec<(f64, Vec<(usize, Vector2<f64>)>)> {
        let (h, n) = (pc.h, pc.n_uav);
        let pos = |j: usize, k: usize| {
            let s = &states[j * (h + 1) + k];
            Vector2::new(s.x, s.y)
        };
        let grads = |entries: &[(usize, usize, Vector2<f64>)]| {
            entries
                .iter()
                .filter(|&&(_, k, _)| k > 0)
                .map(|&(j, k, g)| (j * h + k - 1, g))
                .collect::<Vec<_>>()
        };
        let mut out = Vec::new();
        for j in 0..n {
            for k in 0..h {
                for &(centre, r) in &pc.discs {
                    let (d, ga, gb) = segment_distance_grads(pos(j, k), pos(j, k + 1), centre);
                    out.push((r - d, grads(&[(j, k, -ga), (j, k + 1, -gb)])));
                }
            }
        }
        if pc.min_separation > 0.0 {
            for k in 0..h {
                for j in 0..n {
                    for l in j + 1..n {
                        let (d, g0, g1) = segment_distance_grads(
                            pos(j, k) - pos(l, k),
                            pos(j, k + 1) - pos(l, k + 1),
                            Vector2::zeros(),
                        );
                        let g = [(j, k, -g0), (l, k, g0), (j, k + 1, -g1), (l, k + 1, g1)];
                        out.push((pc.min_separation - d, grads(&g)));
                    }
                }
            }
        }
        out
    }

    /// The penalty of the module docs term by term over every constraint
    /// of [`definition`], its gradient added into `grad`.
    fn reference(
        pc: &PositionConstraints,
        states: &[UavState],
        pen: &Penalty,
        grad: &mut [Vector2<f64>],
    ) -> f64 {
        let mut total = 0.0;
        for (c, (g, grads)) in definition(pc, states).into_iter().enumerate() {
            let lam = pen.lambda[c];
            let m = (lam + pen.rho * (g + pen.margin)).max(0.0);
            total += (m * m - lam * lam) / (2.0 * pen.rho);
            if m > 0.0 {
                for (i, gi) in grads {
                    grad[i] += gi * m;
                }
            }
        }
        total
    }

    /// Seeded random cases: three UAVs over five steps near and far from
    /// three discs (one always far) and from each other, with and without
    /// the separation, some of them all far from the discs; multipliers
    /// zero or not, margins zero or not.
    fn cases() -> Vec<(PositionConstraints, Vec<UavState>, Penalty)> {
        let (n_uav, h) = (3, 5);
        // A small linear congruential generator.
        let mut seed = 12345u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..200)
            .map(|trial| {
                let pc = PositionConstraints {
                    discs: vec![
                        (Vector2::new(40.0, 10.0), 12.0),
                        (Vector2::new(-30.0, 60.0), 20.0),
                        (Vector2::new(300.0, -250.0), 15.0),
                    ],
                    min_separation: if trial % 4 == 3 { 0.0 } else { 25.0 },
                    n_uav,
                    h,
                };
                let shift = if trial % 5 == 4 { 1000.0 } else { 0.0 };
                let states: Vec<UavState> = (0..n_uav * (h + 1))
                    .map(|_| UavState {
                        x: shift - 80.0 + 160.0 * next(),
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
                (pc, states, pen)
            })
            .collect()
    }

    #[test]
    fn penalty_is_its_definition_to_the_last_bit() {
        for (pc, states, pen) in cases() {
            let n = pc.n_uav * pc.h;
            let mut g_ref = vec![Vector2::zeros(); n];
            let mut g = vec![Vector2::zeros(); n];
            let v_ref = reference(&pc, &states, &pen, &mut g_ref);
            assert_eq!(
                pc.penalty(&states, &pen, Some(&mut g)).to_bits(),
                v_ref.to_bits()
            );
            assert_eq!(pc.penalty(&states, &pen, None).to_bits(), v_ref.to_bits());
            // The value with its gradient kept, then the gradient: the same.
            let mut kept = PenaltyGradient::default();
            assert_eq!(
                pc.penalty_keeping_gradient(&states, &pen, &mut kept)
                    .to_bits(),
                v_ref.to_bits()
            );
            let mut g_kept = vec![Vector2::zeros(); n];
            kept.add_to(&mut g_kept);
            for (a, b) in g.iter().chain(&g_kept).zip(g_ref.iter().cycle()) {
                assert_eq!(
                    (a.x.to_bits(), a.y.to_bits()),
                    (b.x.to_bits(), b.y.to_bits())
                );
            }
        }
    }

    #[test]
    fn values_and_multipliers_are_their_definition_to_the_last_bit() {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for (pc, states, mut pen) in cases() {
            let g_ref: Vec<f64> = definition(&pc, &states).into_iter().map(|t| t.0).collect();
            let mut g = vec![f64::NAN; pc.len()];
            pc.values(&states, &mut g);
            assert_eq!(bits(&g), bits(&g_ref));
            let worst = g_ref.iter().fold(f64::NEG_INFINITY, |w, &x| w.max(x));
            assert_eq!(pc.worst(&states).to_bits(), worst.to_bits());
            assert_eq!(pc.violation(&states).to_bits(), worst.max(0.0).to_bits());
            // The update of its doc comment, constraint by constraint.
            let (mut lambda, mut worst, mut residual) =
                (pen.lambda.clone(), f64::NEG_INFINITY, 0.0f64);
            for (c, gc) in g_ref.iter().enumerate() {
                let gh = gc + pen.margin;
                worst = worst.max(gh);
                let new = (lambda[c] + pen.rho * gh).max(0.0);
                residual = residual.max((new - lambda[c]).abs() / pen.rho);
                lambda[c] = new;
            }
            let (w, r) = pc.update_multipliers(&states, &mut pen);
            assert_eq!(
                (w.to_bits(), r.to_bits()),
                (worst.to_bits(), residual.to_bits())
            );
            assert_eq!(bits(&pen.lambda), bits(&lambda));
        }
    }
}
