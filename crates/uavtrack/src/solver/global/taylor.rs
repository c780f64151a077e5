//! A lower bound of `J` over a box from a Taylor model of `J` in the
//! controls: affine forms (degree 1, module `affine`) or quadratic
//! polynomials (degree 2, module `quad`), each with a rigorous interval
//! remainder.
//!
//! The objective is evaluated once over the box in the models' arithmetic:
//! every control `x_i ∈ [ℓ_i, υ_i]` is the model `m_i + r_i ε_i`, and the
//! kinematics (spec §1), the sensor's `R` (spec §2) and the Kalman steps of
//! every target (spec §3) follow the objective's own formulas operation by
//! operation, except that the measurements of several UAVs are fused by
//! one update per UAV, each with its own `R` (algebraically the fused
//! update, the noises being independent). The fused form needs the
//! inverses of every `R_j` and of their sum, three divisions by strongly
//! varying determinants whose remainders went into the lowered `R`;
//! measured on `team` at H = 6 (docs/research/global-bound.md), the sequential form
//! brings the bound of a box of ±3 % of the ranges around the best plan
//! from 2.3e-3 to 6.4e-4 of `J` below it. Of degree 1, the
//! result encloses `J(ε) ∈ c + Σ a_i ε_i + [−e, e]` for every plan of the
//! box, so
//!
//! ```text
//! J ≥ c − Σ_i |a_i| − e
//! ```
//!
//! over the box; of degree 2 the model has the terms `Σ b_ij ε_i ε_j` too,
//! bounded separably (module `quad`). Unlike the mean-value bound of
//! [`super::slope`], whose enclosure of the gradient loses every
//! correlation between the factors of the adjoint, the models keep the
//! dependence of every covariance entry on every control: the large terms
//! that cancel in the exact `J` cancel in the model. The error of degree 1
//! is its remainder, quadratic in the box's width (docs/research/global-bound.md: at a
//! hundredth of the control box around the optimum of `paper` at H = 5,
//! 4.1e-5 of `J` against 3.7e-4 for the mean-value bound and 2.0e-3 for
//! the first-order one). On the wider boxes that hold a search's bound
//! down, the affine remainders (second-order effects bounded by products
//! of coefficient sums, through some sixty operations per Kalman step)
//! overestimate the true curvature of `J` tens of times; degree 2 keeps
//! those effects exact and leaves only third-order ones to its remainder
//! (docs/research/global-bound.md: on the lowest boxes of a `paper` H = 5 search, bounds
//! 2.0–4.4e-3 of `J` below the box's sampled minimum where degree 1 is
//! 7.2–9.6e-3 below it, enough to prune half of them). The
//! last step's controls do not enter `J` and are not model variables; the
//! others are numbered step by step, every UAV's together, so that early
//! steps' models have trailing zero coefficients that the quadratic
//! operations skip.
//!
//! **Loewner lowering.** A remainder carried from one Kalman step into the
//! next would enter both terms of `Pp − K G Pp` and grow by about
//! `(1 + |K|)²` per step, where the exact step contracts it. The update is
//! monotone in the prior and in `R` (its derivatives are `A dP Aᵀ` and
//! `K dR Kᵀ`, `A = I − K G`, wherever `S = G P Gᵀ + R` is positive
//! definite), so every `R` and every posterior is replaced by a model
//! below it in Loewner order that has no remainder (its diagonal lowered by
//! the remainders of its row), and each step's result stays a lower
//! bound (so is the posterior between two UAVs' updates of a step).
//! Positive definiteness of `S` is checked over the whole box.
//!
//! **Floors.** Each term `c(P_k)` of a target is bounded by the model or by
//! the first-order bound of the same term (the box's `terms`), whichever
//! is higher; where the model stops being finite (its `S` not provably
//! positive definite on a wide box), the remaining terms of that target
//! take the first-order bound. The bound is then never below the
//! first-order one.
//!
//! **Cuts.** The linear minorant `c + Σ a_i ε_i − e` also says where `J`
//! is at least a threshold `t` (the incumbent less the gap target): every
//! point with `J < t` has `a_i ε_i < t − c + e + Σ_{j ≠ i} |a_j|`, which
//! bounds each `ε_i` from one side ([`TaylorBound::bound_and_cut`]). The
//! search cuts boxes down to that part and counts `t` as a bound of what
//! it removed. With a threshold the evaluation also stops early, target
//! by target and step by step, once the terms modelled so far and the
//! first-order floors of the others reach it: the box is then pruned, and
//! the later (and costlier) Kalman steps are never modelled.
//!
//! The speed clamp `V' = clamp(V + a T)` is the identity or a constant where
//! the speed's range lies on one side of a limit, and otherwise its chord
//! with an interval offset (`Aff::clamp`): the model stays valid across
//! the kink. An evaluator for the unclamped plans only
//! ([`TaylorBound::with_unclamped`], as the search uses it) drops the
//! clamp.
//!
//! Where a value is not finite (a range that contains 0 under a division,
//! a bank range reaching 90°) without a floor, the bound is `None` and the
//! search keeps the others.

// `!(x > y)` is meant: it is also true for NaN, which must take the safe
// branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::affine::Aff;
use super::bound::{BoxBound, TargetData};
use super::interval::Iv;
use super::quad::Quad;
use crate::problem::{Problem, Uav};

/// The arithmetic the bound is evaluated in: the first-order models of
/// [`super::affine`] or the second-order ones of [`super::quad`].
trait Model: Copy {
    fn constant(x: f64) -> Self;
    fn from_iv(x: Iv) -> Self;
    fn variable(lo: f64, hi: f64, i: usize) -> Self;
    fn add(&self, y: &Self) -> Self;
    fn sub(&self, y: &Self) -> Self;
    fn neg(&self) -> Self;
    fn add_const(&self, k: f64) -> Self;
    fn scale(&self, k: f64) -> Self;
    fn mul(&self, y: &Self) -> Self;
    fn mul_iv(&self, k: Iv) -> Self;
    fn sqr(&self) -> Self;
    fn recip(&self) -> Self;
    fn sqrt(&self) -> Self;
    fn sin_cos(&self) -> (Self, Self);
    fn tan(&self) -> Self;
    fn clamp(&self, lo: f64, hi: f64) -> Self;
    fn range(&self) -> Iv;
    /// A lower bound of the quantity, at most `range().lo`, that may be
    /// cheaper (a test that passes on it needs no [`Self::range`]).
    fn rough_lo(&self) -> f64 {
        self.range().lo
    }
    fn is_finite(&self) -> bool;
    /// Radius of the remainder.
    fn remainder(&self) -> f64;
    /// The model lowered below itself for every `ε`: the centre lowered
    /// by the remainder and `extra`, and no remainder.
    fn lower_by(&mut self, extra: f64);
    /// The remainder dropped (the fault of the tests, and after a
    /// lowering).
    fn clear_remainder(&mut self);
    /// `self += x y + u v`.
    fn add_products_assign(&mut self, x: &Self, y: &Self, u: &Self, v: &Self) {
        *self = self.add(&x.mul(y).add(&u.mul(v)));
    }
    /// `self −= x y + u v`.
    fn sub_products_assign(&mut self, x: &Self, y: &Self, u: &Self, v: &Self) {
        *self = self.sub(&x.mul(y).add(&u.mul(v)));
    }
    // In place (the quadratic models' copies cost a fifth of their time).
    /// `self += k y`.
    fn add_scaled(&mut self, y: &Self, k: f64) {
        *self = self.add(&y.scale(k));
    }
    /// `self += y k` for a constant known to lie in `k`.
    fn add_scaled_iv(&mut self, y: &Self, k: Iv) {
        *self = self.add(&y.mul_iv(k));
    }
    /// `self += y`.
    fn add_assign(&mut self, y: &Self) {
        *self = self.add(y);
    }
    /// `self += k`.
    fn add_const_assign(&mut self, k: f64) {
        *self = self.add_const(k);
    }
    /// The cut of [`TaylorBound::bound_and_cut`] of the box `[lo, hi]`
    /// into `[clo, chi]` (`syms[v]` the model variable of box variable
    /// `v`); whether anything was cut.
    fn cut(
        &self,
        lo: &[f64],
        hi: &[f64],
        syms: &[usize],
        t: f64,
        clo: &mut [f64],
        chi: &mut [f64],
    ) -> bool;
}

/// Forwards the [`Model`] operations to a type's inherent methods.
macro_rules! forward_model {
    () => {
        fn constant(x: f64) -> Self {
            Self::constant(x)
        }
        fn from_iv(x: Iv) -> Self {
            Self::from_iv(x)
        }
        fn variable(lo: f64, hi: f64, i: usize) -> Self {
            Self::variable(lo, hi, i)
        }
        fn add(&self, y: &Self) -> Self {
            Self::add(self, y)
        }
        fn sub(&self, y: &Self) -> Self {
            Self::sub(self, y)
        }
        fn neg(&self) -> Self {
            Self::neg(self)
        }
        fn add_const(&self, k: f64) -> Self {
            Self::add_const(self, k)
        }
        fn scale(&self, k: f64) -> Self {
            Self::scale(self, k)
        }
        fn mul(&self, y: &Self) -> Self {
            Self::mul(self, y)
        }
        fn mul_iv(&self, k: Iv) -> Self {
            Self::mul_iv(self, k)
        }
        fn sqr(&self) -> Self {
            Self::sqr(self)
        }
        fn recip(&self) -> Self {
            Self::recip(self)
        }
        fn sqrt(&self) -> Self {
            Self::sqrt(self)
        }
        fn sin_cos(&self) -> (Self, Self) {
            Self::sin_cos(self)
        }
        fn tan(&self) -> Self {
            Self::tan(self)
        }
        fn clamp(&self, lo: f64, hi: f64) -> Self {
            Self::clamp(self, lo, hi)
        }
        fn range(&self) -> Iv {
            Self::range(self)
        }
        fn is_finite(&self) -> bool {
            Self::is_finite(self)
        }
        fn remainder(&self) -> f64 {
            self.e
        }
        fn lower_by(&mut self, extra: f64) {
            Self::lower_by(self, extra)
        }
        fn clear_remainder(&mut self) {
            Self::clear_remainder(self)
        }
        fn cut(
            &self,
            lo: &[f64],
            hi: &[f64],
            syms: &[usize],
            t: f64,
            clo: &mut [f64],
            chi: &mut [f64],
        ) -> bool {
            Self::cut(self, lo, hi, syms, t, clo, chi)
        }
    };
}

impl<const N: usize> Model for Aff<N> {
    forward_model!();
}

impl<const N: usize, const M: usize> Model for Quad<N, M> {
    forward_model!();
    fn add_products_assign(&mut self, x: &Self, y: &Self, u: &Self, v: &Self) {
        Quad::add_products_assign(self, x, y, u, v)
    }
    fn sub_products_assign(&mut self, x: &Self, y: &Self, u: &Self, v: &Self) {
        Quad::sub_products_assign(self, x, y, u, v)
    }
    fn add_scaled(&mut self, y: &Self, k: f64) {
        Quad::add_scaled(self, y, k)
    }
    fn add_assign(&mut self, y: &Self) {
        Quad::add_assign(self, y)
    }
    fn add_scaled_iv(&mut self, y: &Self, k: Iv) {
        Quad::add_scaled_iv(self, y, k)
    }
    fn add_const_assign(&mut self, k: f64) {
        Quad::add_const_assign(self, k)
    }
    fn rough_lo(&self) -> f64 {
        Quad::rough_lo(self)
    }
}

/// Evaluator of the Taylor bound for one problem.
#[derive(Debug, Clone)]
pub struct TaylorBound {
    h: usize,
    /// Degree of the models: 1 ([`super::affine`]) or 2 ([`super::quad`]).
    degree: usize,
    /// The model variable of every control (`usize::MAX` for the last
    /// step's, which `J` does not depend on), and their number.
    syms: Vec<usize>,
    nsym: usize,
    dt: f64,
    g: f64,
    weight: [f64; 4],
    uavs: Vec<Uav>,
    targets: Vec<TargetData>,
    /// A fault of the tests: every remainder is dropped (the bound is then
    /// the minimum of the linear part alone, too high where `J` curves
    /// down).
    drop_remainders: bool,
    /// Only unclamped plans are bounded ([`Self::with_unclamped`]).
    unclamped: bool,
}

impl TaylorBound {
    /// The evaluator of `problem`.
    pub fn new(problem: &Problem) -> Self {
        let bb = BoxBound::new(problem);
        let h = problem.horizon;
        let nu = problem.uavs.len();
        // Step by step (every UAV's controls of a step together), so that
        // the models of the early steps depend on leading variables only.
        let syms: Vec<usize> = (0..problem.dim())
            .map(|i| {
                let (j, k, v) = (i / (2 * h), (i / 2) % h, i % 2);
                if k + 1 < h {
                    (k * nu + j) * 2 + v
                } else {
                    usize::MAX
                }
            })
            .collect();
        Self {
            h,
            degree: 1,
            nsym: nu * 2 * h.saturating_sub(1),
            syms,
            dt: problem.dt,
            g: problem.gravity,
            weight: problem.objective.weight(),
            uavs: bb.uavs.clone(),
            targets: bb.targets.clone(),
            drop_remainders: false,
            unclamped: false,
        }
    }

    /// The evaluator with models of degree `degree` (1: affine forms, the
    /// default; 2: quadratic, whose remainder shrinks like the cube of the
    /// box's width, at a cost that grows with the square of the number of
    /// controls).
    pub fn with_degree(mut self, degree: usize) -> Self {
        self.degree = degree.clamp(1, 2);
        self
    }

    /// The evaluator that bounds `J` over the box's unclamped plans only
    /// (those whose every speed update `V_k + a_k T` lies within the speed
    /// limits, see [`BoxBound::contract_unclamped`]): the speed model is
    /// `V_k + a_k T` without the clamp, exact on them, wherever its range
    /// stays positive (elsewhere the clamp's chord, valid for every plan).
    /// The chord's offset is the largest part of the remainder on a box
    /// whose speeds reach a limit (docs/research/global-bound.md). `false` (the default)
    /// bounds every plan.
    pub fn with_unclamped(mut self, unclamped: bool) -> Self {
        self.unclamped = unclamped;
        self
    }

    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) fn with_dropped_remainders(mut self) -> Self {
        self.drop_remainders = true;
        self
    }

    /// The lower bound of `J` over the box `[lo, hi]` (module docs), with
    /// the first-order bounds `floor` of its terms (`[k n_t + i]`, as
    /// [`BoxBound::bound`] writes them) if given; `None` where the model is
    /// not finite and there is no floor, or the problem has more than 64
    /// controls that `J` depends on (beyond 24, degree 2 falls back to
    /// degree 1).
    pub fn bound(&self, lo: &[f64], hi: &[f64], floor: Option<&[f64]>) -> Option<f64> {
        self.dispatch(lo, hi, floor, None).map(|(lb, _)| lb)
    }

    /// [`Self::bound`] of `[lo, hi]`, and the box cut down to the part
    /// where the model's linear minorant `c + Σ a_i ε_i − e` stays below
    /// `threshold`: everywhere else `J ≥ threshold`. For a variable with
    /// `a_i > 0`, every kept point has
    /// `a_i ε_i < threshold − c + e + Σ_{j ≠ i} |a_j|`, which bounds `ε_i`
    /// from above (from below for `a_i < 0`); the new end-points are
    /// rounded outwards. Returns the bound, whether the box shrank (the
    /// caller must then count `threshold` as a bound of the part cut away)
    /// and whether the cut took more than a tenth off some variable's
    /// interval. A bound of at least `threshold` may be found before the
    /// last term (module docs: early exit); the box is then not cut.
    pub fn bound_and_cut(
        &self,
        lo: &mut [f64],
        hi: &mut [f64],
        floor: Option<&[f64]>,
        threshold: f64,
    ) -> Option<(f64, bool, bool)> {
        let (l0, h0) = (lo.to_vec(), hi.to_vec());
        let (lb, shrunk) = self.dispatch(&l0, &h0, floor, Some((threshold, lo, hi)))?;
        let much = (0..lo.len()).any(|i| hi[i] - lo[i] < 0.9 * (h0[i] - l0[i]));
        Some((lb, shrunk, much))
    }

    fn dispatch(
        &self,
        lo: &[f64],
        hi: &[f64],
        floor: Option<&[f64]>,
        cut: Cut<'_>,
    ) -> Option<(f64, bool)> {
        if self.degree == 2 {
            return match self.nsym {
                0..=2 => self.eval::<Quad<2, 3>>(lo, hi, floor, cut),
                3..=4 => self.eval::<Quad<4, 10>>(lo, hi, floor, cut),
                5..=6 => self.eval::<Quad<6, 21>>(lo, hi, floor, cut),
                7..=8 => self.eval::<Quad<8, 36>>(lo, hi, floor, cut),
                9..=10 => self.eval::<Quad<10, 55>>(lo, hi, floor, cut),
                11..=12 => self.eval::<Quad<12, 78>>(lo, hi, floor, cut),
                13..=14 => self.eval::<Quad<14, 105>>(lo, hi, floor, cut),
                15..=16 => self.eval::<Quad<16, 136>>(lo, hi, floor, cut),
                17..=18 => self.eval::<Quad<18, 171>>(lo, hi, floor, cut),
                19..=20 => self.eval::<Quad<20, 210>>(lo, hi, floor, cut),
                21..=24 => self.eval::<Quad<24, 300>>(lo, hi, floor, cut),
                // Beyond 24 variables the quadratic models cost too much:
                // the affine ones stand in.
                _ => self.affine(lo, hi, floor, cut),
            };
        }
        self.affine(lo, hi, floor, cut)
    }

    fn affine(
        &self,
        lo: &[f64],
        hi: &[f64],
        floor: Option<&[f64]>,
        cut: Cut<'_>,
    ) -> Option<(f64, bool)> {
        match self.nsym {
            0..=4 => self.eval::<Aff<4>>(lo, hi, floor, cut),
            5..=8 => self.eval::<Aff<8>>(lo, hi, floor, cut),
            9..=12 => self.eval::<Aff<12>>(lo, hi, floor, cut),
            13..=16 => self.eval::<Aff<16>>(lo, hi, floor, cut),
            17..=20 => self.eval::<Aff<20>>(lo, hi, floor, cut),
            21..=24 => self.eval::<Aff<24>>(lo, hi, floor, cut),
            25..=32 => self.eval::<Aff<32>>(lo, hi, floor, cut),
            33..=48 => self.eval::<Aff<48>>(lo, hi, floor, cut),
            49..=64 => self.eval::<Aff<64>>(lo, hi, floor, cut),
            _ => None,
        }
    }

    fn eval<T: Model>(
        &self,
        lo: &[f64],
        hi: &[f64],
        floor: Option<&[f64]>,
        cut: Cut<'_>,
    ) -> Option<(f64, bool)> {
        let early = cut.as_ref().map_or(f64::INFINITY, |c| c.0);
        let total = match self.model::<T>(lo, hi, floor, early)? {
            Built::Model(total) => total,
            Built::Above(lb) => return Some((lb, false)),
        };
        let lb = total.range().lo;
        if !lb.is_finite() {
            return None;
        }
        let shrunk = match cut {
            Some((t, clo, chi)) if lb < t => total.cut(lo, hi, &self.syms, t, clo, chi),
            _ => false,
        };
        Some((lb, shrunk))
    }

    /// The model of `J` over the box `[lo, hi]` (each term at least its
    /// floor); `None` where it is not finite. Where the terms modelled so
    /// far and the floors of the others (0 without floors: every term is
    /// non-negative) already bound `J` from below by at least `early`,
    /// the evaluation stops with that bound.
    fn model<T: Model>(
        &self,
        lo: &[f64],
        hi: &[f64],
        floor: Option<&[f64]>,
        early: f64,
    ) -> Option<Built<T>> {
        let (h, dt) = (self.h, self.dt);
        let nu = self.uavs.len();
        let gt = Iv::point(self.g) * Iv::point(dt);
        // Positions at steps 1..=H of every UAV, at [j h + k].
        let mut pos: Vec<[T; 2]> = Vec::with_capacity(nu * h);
        for (j, u) in self.uavs.iter().enumerate() {
            let lim = &u.limits;
            let mut v = T::constant(u.state.speed);
            let mut th = T::constant(u.state.heading);
            let mut x = [T::constant(u.state.x), T::constant(u.state.y)];
            for k in 0..h {
                let (s, c) = th.sin_cos();
                let vt = v.scale(dt);
                x = [x[0].add(&vt.mul(&c)), x[1].add(&vt.mul(&s))];
                pos.push(x);
                if k + 1 == h {
                    break;
                }
                let ia = (j * h + k) * 2;
                let ib = ia + 1;
                let tanp = T::variable(lo[ib], hi[ib], self.syms[ib]).tan();
                th = th.add(&tanp.mul_iv(gt).mul(&v.recip()));
                let accel = T::variable(lo[ia], hi[ia], self.syms[ia]);
                let next = v.add(&accel.scale(dt));
                v = if self.unclamped && next.range().lo > 0.0 {
                    next
                } else {
                    next.clamp(lim.speed_min, lim.speed_max)
                };
            }
        }
        let t2 = Iv::point(dt) * Iv::point(dt);
        let nt = self.targets.len();
        let mut total = T::constant(0.0);
        // The floors of the terms after each one, in the order below
        // (targets, then steps), summed and rounded down.
        let early = if self.drop_remainders {
            f64::INFINITY
        } else {
            early
        };
        let mut rest = Vec::new();
        if early.is_finite() {
            rest.resize(h * nt, 0.0);
            if let Some(f) = floor {
                for q in (1..h * nt).rev() {
                    let (i, k) = (q / h, q % h);
                    rest[q - 1] = (Iv::point(rest[q]) + Iv::point(f[k * nt + i].max(0.0))).lo;
                }
            }
        }
        for (i, t) in self.targets.iter().enumerate() {
            // The prior, then the posterior, in place; `alive` while it is
            // a model.
            let mut p: [T; 10] = t.p0.0.map(T::constant);
            let mut alive = true;
            for k in 0..h {
                let term_floor = floor.map_or(f64::NEG_INFINITY, |f| f[k * nt + i]);
                let target = [t.positions[k].x, t.positions[k].y];
                alive = alive && self.step(&mut p, &pos, k, target, t2, &t.q.0);
                let cost = alive
                    .then(|| {
                        let mut c = T::constant(0.0);
                        for (idx, wt) in [0, 4, 7, 9].into_iter().zip(self.weight) {
                            if wt != 0.0 {
                                c.add_scaled(&p[idx], wt);
                            }
                        }
                        c.is_finite().then_some(c)
                    })
                    .flatten();
                if alive {
                    self.settle::<T, 4, 10>(&mut p);
                }
                match cost {
                    // The model, unless the first-order bound of this term
                    // is higher.
                    Some(c) if !(term_floor > c.rough_lo()) || !(term_floor > c.range().lo) => {
                        total.add_assign(&c)
                    }
                    _ => {
                        if cost.is_none() {
                            // No model from here on for this target.
                            alive = false;
                        }
                        if !(term_floor > f64::NEG_INFINITY) {
                            return None;
                        }
                        total.add_const_assign(term_floor.max(0.0));
                    }
                }
                if early.is_finite() {
                    let lb = (Iv::point(total.range().lo) + Iv::point(rest[i * h + k])).lo;
                    if lb >= early {
                        return Some(Built::Above(lb));
                    }
                }
            }
        }
        if !total.is_finite() {
            return None;
        }
        if self.drop_remainders {
            total.clear_remainder();
        }
        Some(Built::Model(total))
    }
}

/// What [`TaylorBound`]'s evaluation built: the model of `J`, or a bound
/// at least the early-exit threshold, found before the last term.
enum Built<T> {
    Model(T),
    Above(f64),
}

impl TaylorBound {
    /// One Kalman step of a target at `target` on the prior model `p`
    /// (the lowered posterior of the step before), in place: `p` becomes
    /// the posterior model at step `k + 1`; whether it is finite.
    fn step<T: Model>(
        &self,
        p: &mut [T; 10],
        pos: &[[T; 2]],
        k: usize,
        target: [f64; 2],
        t2: Iv,
        q: &[f64; 10],
    ) -> bool {
        let h = self.h;
        predict(p, self.dt, t2, q);
        // One update per UAV (independent noises: the same posterior as
        // the fused update of spec §3). Each takes the UAV's own `R`;
        // between two, the posterior is lowered like the prior of the
        // next step (the update is monotone in its prior).
        for (j, u) in self.uavs.iter().enumerate() {
            if j > 0 {
                self.settle::<T, 4, 10>(p);
            }
            let mut r = noise(u, &pos[j * h + k], target);
            self.settle::<T, 2, 3>(&mut r);
            if !(update(p, &r) && p.iter().all(T::is_finite)) {
                return false;
            }
        }
        true
    }

    /// The Loewner lowering of the matrix model `m` ([`lower`]), or, with
    /// the tests' fault, its remainders dropped.
    fn settle<T: Model, const D: usize, const M: usize>(&self, m: &mut [T; M]) {
        if self.drop_remainders {
            m.iter_mut().for_each(T::clear_remainder);
        } else {
            lower::<T, D, M>(m);
        }
    }
}

/// What [`TaylorBound::bound_and_cut`] asks for: the threshold and the box
/// to cut.
type Cut<'a> = Option<(f64, &'a mut [f64], &'a mut [f64])>;

/// One entry of the prediction: the entries added with their factors, and
/// the one added times `T²`.
type Row<'a> = (&'a [(usize, f64)], Option<usize>);

/// `F P Fᵀ + Q` on the packed entries (as [`crate::filter::Sym4::predict`]),
/// in place: each entry reads only entries of larger index, so they are
/// updated in increasing order.
fn predict<T: Model>(p: &mut [T; 10], dt: f64, t2: Iv, q: &[f64; 10]) {
    let two_dt = 2.0 * dt;
    let rows: [Row<'_>; 10] = [
        (&[(2, two_dt)], Some(7)),
        (&[(3, dt), (5, dt)], Some(8)),
        (&[(7, dt)], None),
        (&[(8, dt)], None),
        (&[(6, two_dt)], Some(9)),
        (&[(8, dt)], None),
        (&[(9, dt)], None),
        (&[], None),
        (&[], None),
        (&[], None),
    ];
    for (k, (terms, sq)) in rows.into_iter().enumerate() {
        let (head, tail) = p.split_at_mut(k + 1);
        let s = &mut head[k];
        for &(i, f) in terms {
            s.add_scaled(&tail[i - k - 1], f);
        }
        if let Some(i) = sq {
            s.add_scaled_iv(&tail[i - k - 1], t2);
        }
        s.add_const_assign(q[k]);
    }
}

/// The measurement update with covariance `r` (packed), as
/// [`crate::filter::Sym4::update`]: `P = Pp − K G Pp`; `None` unless the
/// innovation covariance `S = G Pp Gᵀ + R` is positive definite for every
/// plan of the box (then `p` is left as it was).
fn update<T: Model>(p: &mut [T; 10], r: &[T; 3]) -> bool {
    let s00 = p[0].add(&r[0]);
    let s01 = p[1].add(&r[1]);
    let s11 = p[4].add(&r[2]);
    let det = s00.mul(&s11).sub(&s01.sqr());
    let positive = |x: &T| x.rough_lo() > 0.0 || x.range().lo > 0.0;
    if !(positive(&s00) && positive(&det)) {
        return false;
    }
    let inv = det.recip();
    let (i00, i01, i11) = (s11.mul(&inv), s01.mul(&inv).neg(), s00.mul(&inv));
    // The prior's columns of `G Pp` (its first seven entries), kept while
    // `p` is updated in place.
    let prior: [T; 7] = std::array::from_fn(|i| p[i]);
    let c0 = |r: usize| &prior[r];
    let c1 = |r: usize| &prior[[1, 4, 5, 6][r]];
    let (mut k0, mut k1) = ([T::constant(0.0); 4], [T::constant(0.0); 4]);
    for r in 0..4 {
        k0[r].add_products_assign(c0(r), &i00, c1(r), &i01);
        k1[r].add_products_assign(c0(r), &i01, c1(r), &i11);
    }
    let entries = [
        (0, 0),
        (0, 1),
        (0, 2),
        (0, 3),
        (1, 1),
        (1, 2),
        (1, 3),
        (2, 2),
        (2, 3),
        (3, 3),
    ];
    for (x, (r, c)) in p.iter_mut().zip(entries) {
        x.sub_products_assign(&k0[r], c0(c), &k1[r], c1(c));
    }
    true
}

/// A model of a symmetric `D × D` matrix (packed upper triangle, `M`
/// entries) below `m` in Loewner order for every plan, without remainder:
/// the linear parts of `m`, with each diagonal entry lowered by the radii
/// `e_rc` of the remainders of its row, `Σ_c e_rc` (the true matrix minus
/// the model is then diagonally dominant with a non-negative diagonal,
/// hence positive semidefinite).
/// (The Loewner lowering of the module docs.)
fn lower<T: Model, const D: usize, const M: usize>(m: &mut [T; M]) {
    // Row r of the packed upper triangle starts at r D − r (r − 1) / 2.
    let index = |r: usize, c: usize| {
        let (r, c) = if r <= c { (r, c) } else { (c, r) };
        r * D - r * r.saturating_sub(1) / 2 + (c - r)
    };
    let mut off = [0.0; D];
    for (r, o) in off.iter_mut().enumerate() {
        for c in 0..D {
            if c != r {
                *o += m[index(r, c)].remainder();
            }
        }
    }
    for (r, o) in off.into_iter().enumerate() {
        // A sum of non-negative terms, rounded upwards.
        m[index(r, r)].lower_by(o * (1.0 + 8.0 * f64::EPSILON));
    }
    for x in m.iter_mut() {
        x.clear_remainder();
    }
}

/// The sensor's `R` (spec §2, packed) of UAV `u` at ground position `pos`
/// for a target at `target`, written as in [`super::slope`]:
/// `R = σ_c² I + m d dᵀ` with `m = (σ_a² − σ_c²)/ρ² =
/// (range − bearing)(2 floor / ρ + range + bearing)`.
fn noise<T: Model>(u: &Uav, pos: &[T; 2], target: [f64; 2]) -> [T; 3] {
    let s = &u.sensor;
    let d = [
        pos[0].neg().add_const(target[0]),
        pos[1].neg().add_const(target[1]),
    ];
    let (d0s, d1s) = (d[0].sqr(), d[1].sqr());
    let h2 = Iv::point(u.altitude) * Iv::point(u.altitude);
    let rho = d0s.add(&d1s).add(&T::from_iv(h2)).sqrt();
    let sc = rho.scale(s.bearing_noise).add_const(s.floor);
    let a = sc.sqr();
    let m = rho
        .recip()
        .scale(2.0 * s.floor)
        .add_const(s.range_noise)
        .add_const(s.bearing_noise)
        .mul_iv(Iv::point(s.range_noise) - Iv::point(s.bearing_noise));
    [
        a.add(&m.mul(&d0s)),
        m.mul(&d[0].mul(&d[1])),
        a.add(&m.mul(&d1s)),
    ]
}
