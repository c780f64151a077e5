//! First-order Taylor models over a box: affine forms with an interval
//! remainder, rigorous in floating point, for the Taylor bound of
//! [`super::taylor`].
//!
//! The box `X = [ℓ, υ]` of `n ≤ N` variables is written `x_i = m_i + r_i ε_i`
//! with `ε ∈ [−1, 1]^N`. A model [`Aff`] `(c, a, R)` stands for a function of
//! `ε`: it *encloses* a quantity `f` when `f(ε) ∈ c + Σ_i a_i ε_i + R` for
//! every `ε` in the unit box, with the stored floating-point numbers taken as
//! exact reals. The linear part keeps the first-order dependence of every
//! intermediate on every variable, so terms that cancel in the exact
//! computation cancel in the model too; only second-order effects and
//! rounding go into the interval `R`. Over a box of width `w`, the
//! remainder of a smooth computation shrinks like `w²`, where interval
//! arithmetic's overestimation shrinks only like `w`.
//!
//! **Rounding.** The coefficients are computed in round-to-nearest; the
//! error of each rounded operation is at most `u |result|` (`u = ε/2`, the
//! unit roundoff, `ε` the machine epsilon) for sums and, for products, plus
//! the smallest normal number against underflow. Every operation adds
//! `ε Σ |rounded results|` (twice that where a coefficient takes two
//! roundings) to `R` through outward-rounded interval arithmetic: a factor
//! ≥ 2 over the rounding bound, which also covers the rounding of that sum
//! itself (relative error below `(N + 2) u ≪ 1`).
//!
//! **Nonlinear functions** `f(c + δ)`, `δ = Σ a_i ε_i + R ∈ Δ`, use
//! Lagrange's form `f(c) + f′(c) δ + ½ f″(ξ) δ²` with `ξ ∈ c + Δ`: the
//! model's new centre and slope are the mid-points of interval enclosures
//! `F₀ ∋ f(c)` and `F₁ ∋ f′(c)`, and the remainder is
//! `(F₀ − c′) + (F₁ − s) Σ a_i ε_i + F₁ R + ½ f″(c + Δ) Δ²`.
//!
//! Hand-written: the Taylor-model libraries of the field (COSY INFINITY,
//! the Julia `TaylorModels.jl`, the C++ `MC++`) have no Rust counterpart;
//! the bound needs these few operations on a fixed number of variables.

// `!(x > y)` is meant: it is also true for NaN, which must take the safe
// branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// The coefficient loops run over several arrays at once.
#![allow(clippy::needless_range_loop)]

use super::interval::{ClampShape, Iv, clamp_shape};

const EPS: f64 = f64::EPSILON;

/// Absolute error allowance of one rounded product against underflow.
const TINY: f64 = f64::MIN_POSITIVE;

/// An affine form with a symmetric remainder over `N` unit variables
/// (module docs): the quantity lies in `c + Σ a_i ε_i + [−e, e]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Aff<const N: usize> {
    /// Centre `c`.
    pub c: f64,
    /// Linear coefficients `a_i`.
    a: [f64; N],
    /// Radius `e ≥ 0` of the remainder.
    pub e: f64,
    /// `Σ |a_i|`, rounded upwards.
    l: f64,
}

/// `Σ |a_i|` from its float sum `s` (non-negative terms: the float sum is
/// within a relative `N u` of the exact one).
#[inline]
fn up_sum<const N: usize>(s: f64) -> f64 {
    s * (1.0 + (N as f64 + 2.0) * EPS)
}

/// A sum of a few non-negative rounded products and sums, rounded upwards:
/// each of the at most 16 roundings on the way is below a relative `u`.
#[inline]
fn upward(x: f64) -> f64 {
    x * (1.0 + 16.0 * EPS) + TINY
}

/// `[−e, e]` for an error allowance `e ≥ 0`.
#[inline]
fn sym(e: f64) -> Iv {
    Iv::new(-e, e)
}

impl<const N: usize> Aff<N> {
    /// The constant `x` (exact).
    #[inline]
    pub fn constant(x: f64) -> Self {
        Self {
            c: x,
            a: [0.0; N],
            e: 0.0,
            l: 0.0,
        }
    }

    /// A constant known to lie in `x`.
    #[inline]
    pub fn from_iv(x: Iv) -> Self {
        Self::constant(0.0).with_remainder(x)
    }

    /// The linear part of `self` with the remainder `r` added: its
    /// mid-point moves into the centre.
    #[inline]
    fn with_remainder(&self, r: Iv) -> Self {
        let m = 0.5 * r.lo + 0.5 * r.hi;
        let m = if m.is_finite() { m } else { 0.0 };
        let cm = Iv::point(self.c) + Iv::point(m);
        let c = 0.5 * cm.lo + 0.5 * cm.hi;
        // Everything the new centre misses, rounded outwards.
        let rest = (cm - Iv::point(c)) + (r - Iv::point(m));
        Self {
            c,
            a: self.a,
            e: self.e + rest.lo.abs().max(rest.hi.abs()),
            l: self.l,
        }
    }

    /// The mid-point `m` and radius `r` of [`Self::variable`].
    #[inline]
    pub fn centre_radius(lo: f64, hi: f64) -> (f64, f64) {
        let m = 0.5 * lo + 0.5 * hi;
        let r = (Iv::point(hi) - Iv::point(m))
            .hi
            .max((Iv::point(m) - Iv::point(lo)).hi)
            .max(0.0);
        (m, r)
    }

    /// Variable `i` over `[lo, hi]`: `m + r ε_i` with `m` the mid-point and
    /// `r` rounded up so that `[m − r, m + r] ⊇ [lo, hi]`.
    #[inline]
    pub fn variable(lo: f64, hi: f64, i: usize) -> Self {
        let (m, r) = Self::centre_radius(lo, hi);
        let mut a = [0.0; N];
        a[i] = r;
        Self {
            c: m,
            a,
            e: 0.0,
            l: r,
        }
    }

    /// `[−Σ|a_i|, Σ|a_i|]`: the range of the linear part.
    #[inline]
    pub fn linear_range(&self) -> Iv {
        sym(self.l)
    }

    /// An interval that contains the quantity for every `ε`.
    #[inline]
    pub fn range(&self) -> Iv {
        Iv::point(self.c) + self.deviation()
    }

    /// Whether every number of the model is finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.c.is_finite()
            && self.e.is_finite()
            && self.l.is_finite()
            && self.a.iter().all(|x| x.is_finite())
    }

    /// `self + y`.
    #[inline]
    pub fn add(&self, y: &Self) -> Self {
        let c = self.c + y.c;
        let mut s = 0.0;
        let mut a = [0.0; N];
        for i in 0..N {
            a[i] = self.a[i] + y.a[i];
            s += a[i].abs();
        }
        Self {
            c,
            a,
            e: upward(self.e + y.e + EPS * (c.abs() + s)),
            l: up_sum::<N>(s),
        }
    }

    /// `self − y`.
    #[inline]
    pub fn sub(&self, y: &Self) -> Self {
        self.add(&y.neg())
    }

    /// `−self` (exact).
    #[inline]
    pub fn neg(&self) -> Self {
        let mut a = self.a;
        for x in &mut a {
            *x = -*x;
        }
        Self {
            c: -self.c,
            a,
            e: self.e,
            l: self.l,
        }
    }

    /// `self + k` for a constant `k`.
    #[inline]
    pub fn add_const(&self, k: f64) -> Self {
        let c = self.c + k;
        Self {
            c,
            a: self.a,
            e: upward(self.e + EPS * c.abs()),
            l: self.l,
        }
    }

    /// `k · self` for a constant `k`.
    #[inline]
    pub fn scale(&self, k: f64) -> Self {
        let c = k * self.c;
        let mut s = 0.0;
        let mut a = [0.0; N];
        for i in 0..N {
            a[i] = k * self.a[i];
            s += a[i].abs();
        }
        Self {
            c,
            a,
            e: upward(k.abs() * self.e + EPS * (c.abs() + s) + (N as f64 + 1.0) * TINY),
            l: up_sum::<N>(s),
        }
    }

    /// `self · y`: the product of the linear parts' first-order terms, and
    /// `|Σ a_i ε_i| |Σ b_i ε_i| ≤ A B` with the remainders' products.
    pub fn mul(&self, y: &Self) -> Self {
        let c = self.c * y.c;
        let mut s = c.abs();
        let mut la = 0.0;
        let mut a = [0.0; N];
        for i in 0..N {
            let p = self.c * y.a[i];
            let q = y.c * self.a[i];
            a[i] = p + q;
            s += 2.0 * (p.abs() + q.abs());
            la += a[i].abs();
        }
        let (ax, ay) = (self.l, y.l);
        let e = ax * ay
            + ax * y.e
            + ay * self.e
            + self.e * y.e
            + self.c.abs() * y.e
            + y.c.abs() * self.e
            + EPS * s
            + (2.0 * N as f64 + 1.0) * TINY;
        Self {
            c,
            a,
            e: upward(e),
            l: up_sum::<N>(la),
        }
    }

    /// `self · k` for a constant known to lie in `k`.
    #[inline]
    pub fn mul_iv(&self, k: Iv) -> Self {
        self.mul(&Self::from_iv(k))
    }

    /// `self²` (tighter than `self · self`: the diagonal part of the
    /// quadratic term is non-negative).
    pub fn sqr(&self) -> Self {
        let c = self.c * self.c;
        let mut la = 0.0;
        let mut a = [0.0; N];
        let mut s2 = 0.0;
        for i in 0..N {
            // 2 c a_i: one rounding (the doubling is exact).
            a[i] = 2.0 * (self.c * self.a[i]);
            la += a[i].abs();
            s2 += self.a[i] * self.a[i];
        }
        let s = c.abs() + la;
        let ax = self.l;
        // Σ_i a_i² ε_i² ∈ [0, S₂], the cross terms within ±(A² − S₂).
        let s2_lo = (s2 * (1.0 - (N as f64 + 2.0) * EPS) - N as f64 * TINY).max(0.0);
        let a2 = (Iv::point(ax) * Iv::point(ax)).hi;
        let cross = (Iv::point(a2) - Iv::point(s2_lo)).hi.max(0.0);
        let rest = upward(
            2.0 * (self.c.abs() + ax) * self.e
                + self.e * self.e
                + EPS * s
                + (N as f64 + 1.0) * TINY,
        );
        let out = Self {
            c,
            a,
            e: 0.0,
            l: up_sum::<N>(la),
        };
        out.with_remainder(Iv::new(-cross, a2) + sym(rest))
    }

    /// The range `Δ` of the deviation `δ = Σ a_i ε_i + [−e, e]` from the
    /// centre.
    #[inline]
    fn deviation(&self) -> Iv {
        sym(upward(self.l + self.e))
    }

    /// `f(self)` from enclosures of `f(c)`, `f′(c)` and of `½ f″` over the
    /// range (module docs).
    #[inline]
    fn compose(&self, f0: Iv, f1: Iv, half_f2: Iv) -> Self {
        let dev = self.deviation();
        let s = 0.5 * f1.lo + 0.5 * f1.hi;
        let mut sum = 0.0;
        let mut a = [0.0; N];
        for i in 0..N {
            a[i] = s * self.a[i];
            sum += a[i].abs();
        }
        let r = f0
            + (f1 - Iv::point(s)) * self.linear_range()
            + f1 * sym(self.e)
            + half_f2 * dev.sqr()
            + sym(upward(EPS * sum + N as f64 * TINY));
        Self {
            c: 0.0,
            a,
            e: 0.0,
            l: up_sum::<N>(sum),
        }
        .with_remainder(r)
    }

    /// `1 / self` (not finite when the range contains 0).
    pub fn recip(&self) -> Self {
        let x = self.range();
        if !(x.lo > 0.0 || x.hi < 0.0) {
            return Self::poisoned();
        }
        let p = Iv::point(self.c);
        let f0 = p.recip();
        let f1 = -f0.sqr();
        // ½ f″ = 1/x³.
        let ix = x.recip();
        let half_f2 = ix * ix.sqr();
        self.compose(f0, f1, half_f2)
    }

    /// `√self` (not finite unless the range is positive).
    pub fn sqrt(&self) -> Self {
        let x = self.range();
        if !(x.lo > 0.0) {
            return Self::poisoned();
        }
        let p = Iv::point(self.c);
        let f0 = p.sqrt();
        let f1 = Iv::point(0.5) * f0.recip();
        // ½ f″ = −1/(8 x^{3/2}).
        let half_f2 = -(Iv::point(0.125) * (x * x.sqrt()).recip());
        self.compose(f0, f1, half_f2)
    }

    /// `(sin self, cos self)`.
    pub fn sin_cos(&self) -> (Self, Self) {
        let x = self.range();
        let (s0, c0) = Iv::point(self.c).sin_cos();
        let (sx, cx) = x.sin_cos();
        let half = Iv::point(0.5);
        (
            self.compose(s0, c0, -(half * sx)),
            self.compose(c0, -s0, -(half * cx)),
        )
    }

    /// `tan self` over a range inside `(−π/2, π/2)` (not finite otherwise).
    pub fn tan(&self) -> Self {
        let x = self.range();
        let tx = x.tan();
        if !tx.is_finite() {
            return Self::poisoned();
        }
        let t0 = Iv::point(self.c).tan();
        let f1 = Iv::ONE + t0.sqr();
        // ½ f″ = tan (1 + tan²).
        let half_f2 = tx * (Iv::ONE + tx.sqr());
        self.compose(t0, f1, half_f2)
    }

    /// `clamp(self, lo, hi)` (`lo ≤ hi`): the identity or a constant where
    /// the range lies on one side of the limits, else the chord
    /// `α x + [d⁻, d⁺]` with `d = clamp(x) − α x` bounded at the range's
    /// end-points and the limits inside it (`d` is piecewise linear with
    /// kinks only there).
    pub fn clamp(&self, lo: f64, hi: f64) -> Self {
        match clamp_shape(self.range(), lo, hi) {
            ClampShape::Unknown => Self::poisoned(),
            ClampShape::Identity => *self,
            ClampShape::Constant(k) => Self::constant(k),
            ClampShape::Chord(alpha, d) => self.scale(alpha).with_remainder(d),
        }
    }

    /// Lowers the model below itself for every `ε`: the centre by
    /// `e + extra` (rounded down), and no remainder (for the Loewner
    /// lowering of [`super::taylor`]).
    #[inline]
    pub fn lower_by(&mut self, extra: f64) {
        let shift = upward(self.e + extra);
        // The exact lowered centre lies in this interval; rounding its
        // lower end down keeps the model below.
        self.c = (Iv::point(self.c) - Iv::point(shift)).lo;
        self.e = 0.0;
    }

    /// Drops the remainder: the linear part alone.
    #[inline]
    pub fn clear_remainder(&mut self) {
        self.e = 0.0;
    }

    /// The cut of [`super::taylor::TaylorBound::bound_and_cut`]: every
    /// point of the box with a value below `t` has, for each variable `i`,
    /// `a_i ε_i < t − c + e + Σ_{j ≠ i} |a_j|`, which bounds `ε_i` from one
    /// side. `syms[v]` is the model variable of box variable `v`
    /// (`usize::MAX`: none); `[clo, chi]` is cut; whether anything was.
    pub fn cut(
        &self,
        lo: &[f64],
        hi: &[f64],
        syms: &[usize],
        t: f64,
        clo: &mut [f64],
        chi: &mut [f64],
    ) -> bool {
        // threshold − c + e + Σ|a_j|, rounded up.
        let base = Iv::point(t) - Iv::point(self.c) + Iv::point(self.e) + Iv::point(self.l);
        let mut shrunk = false;
        for (v, &i) in syms.iter().enumerate() {
            if i >= N {
                continue;
            }
            let a = self.a[i];
            if a == 0.0 || !(hi[v] > lo[v]) {
                continue;
            }
            let slack = (base - Iv::point(a.abs())).hi;
            let e = Iv::point(slack) * Iv::point(a).recip();
            let (tlo, thi) = if a > 0.0 { (-1.0, e.hi) } else { (e.lo, 1.0) };
            shrunk |= confine(lo[v], hi[v], tlo, thi, &mut clo[v], &mut chi[v]);
        }
        shrunk
    }

    /// A model that is not finite (the caller's bound is then unusable).
    #[inline]
    fn poisoned() -> Self {
        Self {
            c: f64::NAN,
            a: [0.0; N],
            e: f64::NAN,
            l: f64::NAN,
        }
    }
}

/// Confines a variable of the box interval `[lo, hi]`, written
/// `m + r ε` as [`Aff::variable`] writes it, to `ε ∈ [tlo, thi]` (rounded
/// outwards) within its cut interval `[clo, chi]`; whether it shrank. The
/// cuts of both model degrees end here.
pub(crate) fn confine(lo: f64, hi: f64, tlo: f64, thi: f64, clo: &mut f64, chi: &mut f64) -> bool {
    let (mid, rad) = Aff::<1>::centre_radius(lo, hi);
    let mut shrunk = false;
    if thi < 1.0 {
        let x = (Iv::point(mid) + Iv::point(rad) * Iv::point(thi)).hi;
        if x < *chi {
            *chi = x.max(*clo);
            shrunk = true;
        }
    }
    if tlo > -1.0 {
        let x = (Iv::point(mid) + Iv::point(rad) * Iv::point(tlo)).lo;
        if x > *clo {
            *clo = x.min(*chi);
            shrunk = true;
        }
    }
    shrunk
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fixed linear congruential sequence in `[0, 1)`.
    fn uniform(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The model's value at `ε` contains `exact` (within the remainder).
    fn contains<const N: usize>(m: &Aff<N>, eps: &[f64; N], exact: f64) -> bool {
        let mut v = Iv::point(m.c);
        for i in 0..N {
            v += Iv::point(m.a[i]) * Iv::point(eps[i]);
        }
        let v = v + sym(m.e);
        // The sampled exact value carries its own few ulps.
        let tol = 1e-14 * exact.abs();
        v.lo - tol <= exact && exact <= v.hi + tol
    }

    #[test]
    fn operations_enclose_sampled_values() {
        let mut s = 7u64;
        let (lo, hi) = ([0.3, -1.2, 2.0], [0.5, -1.1, 2.3]);
        let x = |i: usize| Aff::<3>::variable(lo[i], hi[i], i);
        for _ in 0..2000 {
            let e: [f64; 3] = std::array::from_fn(|_| 2.0 * uniform(&mut s) - 1.0);
            let v: [f64; 3] = std::array::from_fn(|i| {
                let m = x(i);
                m.c + m.a[i] * e[i]
            });
            let (x0, x1, x2) = (x(0), x(1), x(2));
            let checks = [
                (x0.add(&x1), v[0] + v[1]),
                (x0.sub(&x2), v[0] - v[2]),
                (x0.mul(&x1), v[0] * v[1]),
                (x1.sqr(), v[1] * v[1]),
                (x2.recip(), 1.0 / v[2]),
                (x2.sqrt(), v[2].sqrt()),
                (x1.sin_cos().0, v[1].sin()),
                (x1.sin_cos().1, v[1].cos()),
                (x0.tan(), v[0].tan()),
                (x2.scale(-3.5), -3.5 * v[2]),
                (x0.add(&x2).clamp(2.5, 2.7), (v[0] + v[2]).clamp(2.5, 2.7)),
                (
                    x0.mul(&x1).add(&x2).recip().mul(&x0.sqr()),
                    v[0] * v[0] / (v[0] * v[1] + v[2]),
                ),
            ];
            for (k, (m, exact)) in checks.iter().enumerate() {
                assert!(m.is_finite(), "check {k} not finite");
                assert!(contains(m, &e, *exact), "check {k}: {m:?} misses {exact}");
            }
        }
    }

    #[test]
    fn remainder_shrinks_quadratically() {
        // f = 1/(1 + x0 x1) over boxes of half-width w around (1, 2).
        let rem = |w: f64| {
            let x0 = Aff::<2>::variable(1.0 - w, 1.0 + w, 0);
            let x1 = Aff::<2>::variable(2.0 - w, 2.0 + w, 1);
            let f = x0.mul(&x1).add_const(1.0).recip();
            f.e
        };
        let (a, b) = (rem(1e-2), rem(1e-3));
        assert!(b < a / 50.0, "remainder {a} at 1e-2, {b} at 1e-3");
    }

    #[test]
    fn outside_domain_is_not_finite() {
        let x = Aff::<1>::variable(-0.5, 0.5, 0);
        assert!(!x.recip().is_finite());
        assert!(!x.sqrt().is_finite());
        assert!(!x.scale(4.0).tan().is_finite());
    }
}
