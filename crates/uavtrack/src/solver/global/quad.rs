//! Second-order Taylor models over a box: quadratic polynomials with an
//! interval remainder, rigorous in floating point, for the Taylor bound of
//! [`super::taylor`].
//!
//! As in [`super::affine`], the box of `n ≤ N` variables is written
//! `x_i = m_i + r_i ε_i`, `ε ∈ [−1, 1]^N`. A model [`Quad`] `(c, a, B, R)`
//! encloses a quantity `f` when
//!
//! ```text
//! f(ε) ∈ c + Σ_i a_i ε_i + Σ_{i ≤ j} b_ij ε_i ε_j + R
//! ```
//!
//! for every `ε` of the unit box. Where the affine form of
//! [`super::affine::Aff`] sends every second-order effect into `R`, bounded
//! by products of the operands' `Σ |a_i|` (an overestimate that grows along
//! a long computation such as the Kalman recursion), this model keeps the
//! second-order terms exactly, so that they cancel where the exact
//! computation cancels them; only third- and higher-order effects and
//! rounding go into `R`, which shrinks like `w³` over a box of width `w`.
//!
//! **Range.** The polynomial part is enclosed separably: each
//! `a_i t + b_ii t²` over `t ∈ [−1, 1]` exactly (its vertex or an
//! end-point), and the cross terms by `±Σ_{i<j} |b_ij|`.
//!
//! **Rounding** follows [`super::affine`]: coefficients in round-to-nearest,
//! and each operation adds `ε Σ |partial terms|` with a factor of at least
//! two over the rounding bound (three for the coefficients of degree two,
//! which take up to seven roundings) to `R` through outward-rounded
//! interval arithmetic.
//!
//! **Nonlinear functions** `f(c + δ)`, `δ` the deviation of the argument
//! from its centre, use Lagrange's form of degree three,
//! `f(c) + f′(c) δ + ½ f″(c) δ² + ⅙ f‴(ξ) δ³` with `ξ` in the argument's
//! range: `δ²` is the model's own square, and `⅙ f‴` is enclosed over the
//! range, here `c ± (Σ|a_i| + Σ|b_ij| + e)` (cheaper than the separable
//! range, and as good for these remainders).
//!
//! The packed index of `b_ij` (`i ≤ j`) is `j (j + 1) / 2 + i`;
//! `M = N (N + 1) / 2`. A model also records the number `n` of leading
//! variables it depends on, so that the coefficients of the others (the
//! controls of later steps, in the kinematics and the first Kalman steps)
//! form a tail of zeros the operations skip.

// `!(x > y)` is meant: it is also true for NaN, which must take the safe
// branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// The coefficient loops run over several arrays at once.
#![allow(clippy::needless_range_loop)]

use super::affine::confine;
use super::interval::{ClampShape, Iv, clamp_shape};

const EPS: f64 = f64::EPSILON;

/// Absolute error allowance of one rounded product against underflow.
const TINY: f64 = f64::MIN_POSITIVE;

/// A quadratic polynomial with a symmetric remainder over `N` unit
/// variables (module docs); `M = N (N + 1) / 2` packed coefficients of
/// degree two.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Quad<const N: usize, const M: usize> {
    /// Centre `c`.
    pub c: f64,
    /// Linear coefficients `a_i`.
    a: [f64; N],
    /// Coefficients `b_ij` of degree two, packed (module docs).
    b: [f64; M],
    /// Radius `e ≥ 0` of the remainder.
    pub e: f64,
    /// `Σ |a_i|`, rounded upwards.
    la: f64,
    /// `Σ |b_ij|`, rounded upwards.
    lb: f64,
    /// Every coefficient of a variable `≥ n` is zero (the loops stop
    /// there).
    n: usize,
}

/// A sum of `n` non-negative terms from its float sum `s`, rounded up.
#[inline]
fn up_sum(s: f64, n: usize) -> f64 {
    s * (1.0 + (n as f64 + 2.0) * EPS)
}

/// A sum of a few non-negative rounded products and sums, rounded upwards
/// (each of the at most 16 roundings on the way is below a relative `u`).
#[inline]
fn upward(x: f64) -> f64 {
    x * (1.0 + 16.0 * EPS) + TINY
}

/// `[−e, e]`.
#[inline]
fn sym(e: f64) -> Iv {
    Iv::new(-e, e)
}

/// The range of `a t + b t²` over `t ∈ [−1, 1]`, rounded outwards: the
/// vertex where it lies inside (the comparisons are exact), else the
/// end-points.
#[inline]
fn parabola(a: f64, b: f64) -> Iv {
    let (ia, ib) = (Iv::point(a.abs()), Iv::point(b));
    let ends = Iv::new((ib - ia).lo, (ib + ia).hi);
    if b > 0.0 && a.abs() < 2.0 * b {
        let v = Iv::point(a).sqr() * Iv::point(4.0 * b).recip();
        Iv::new(-v.hi, ends.hi)
    } else if b < 0.0 && a.abs() < -2.0 * b {
        let v = Iv::point(a).sqr() * Iv::point(-4.0 * b).recip();
        Iv::new(ends.lo, v.hi)
    } else {
        ends
    }
}

impl<const N: usize, const M: usize> Quad<N, M> {
    const SHAPE_OK: () = assert!(M == N * (N + 1) / 2, "M must be N (N + 1) / 2");

    /// The constant `x` (exact).
    #[inline]
    pub fn constant(x: f64) -> Self {
        #[allow(clippy::let_unit_value)]
        let _ = Self::SHAPE_OK;
        Self {
            c: x,
            a: [0.0; N],
            b: [0.0; M],
            e: 0.0,
            la: 0.0,
            lb: 0.0,
            n: 0,
        }
    }

    /// A constant known to lie in `x`.
    #[inline]
    pub fn from_iv(x: Iv) -> Self {
        Self::constant(0.0).with_remainder(x)
    }

    /// `self` with the remainder `r` added: its mid-point moves into the
    /// centre.
    #[inline]
    fn with_remainder(mut self, r: Iv) -> Self {
        self.add_remainder(r);
        self
    }

    /// Adds the remainder `r` in place (its mid-point into the centre).
    #[inline]
    fn add_remainder(&mut self, r: Iv) {
        let m = 0.5 * r.lo + 0.5 * r.hi;
        let m = if m.is_finite() { m } else { 0.0 };
        let cm = Iv::point(self.c) + Iv::point(m);
        let c = 0.5 * cm.lo + 0.5 * cm.hi;
        let rest = (cm - Iv::point(c)) + (r - Iv::point(m));
        self.c = c;
        self.e += rest.lo.abs().max(rest.hi.abs());
    }

    /// Variable `i` over `[lo, hi]`: `m + r ε_i` with `m` the mid-point and
    /// `r` rounded up so that `[m − r, m + r] ⊇ [lo, hi]`.
    #[inline]
    pub fn variable(lo: f64, hi: f64, i: usize) -> Self {
        let (m, r) = super::affine::Aff::<1>::centre_radius(lo, hi);
        let mut x = Self::constant(m);
        x.a[i] = r;
        x.la = r;
        x.n = i + 1;
        x
    }

    /// Index of the diagonal coefficient `b_ii`.
    #[inline]
    fn diag(i: usize) -> usize {
        i * (i + 1) / 2 + i
    }

    /// Number of packed coefficients of degree two among the first `n`
    /// variables.
    #[inline]
    fn packed(n: usize) -> usize {
        n * (n + 1) / 2
    }

    /// `Σ_{i<j} |b_ij|`, rounded upwards.
    pub fn cross_sum(&self) -> f64 {
        let mut s = 0.0;
        for j in 1..self.n {
            let base = Self::packed(j);
            for k in base..base + j {
                s += self.b[k].abs();
            }
        }
        up_sum(s, M)
    }

    /// An interval that contains the polynomial part (without `c` and the
    /// remainder) for every `ε` (module docs).
    pub fn poly_range(&self) -> Iv {
        let mut r = Iv::ZERO;
        for i in 0..self.n {
            let (a, b) = (self.a[i], self.b[Self::diag(i)]);
            if a != 0.0 || b != 0.0 {
                r += parabola(a, b);
            }
        }
        r + sym(self.cross_sum())
    }

    /// An interval that contains the quantity for every `ε`.
    #[inline]
    pub fn range(&self) -> Iv {
        Iv::point(self.c) + self.deviation()
    }

    /// The range of the deviation from the centre.
    #[inline]
    fn deviation(&self) -> Iv {
        self.poly_range() + sym(self.e)
    }

    /// A cheaper, wider enclosure of the deviation: `±(Σ|a| + Σ|b| + e)`
    /// (for the remainders of nonlinear functions, where the separable
    /// range gains little: measured, docs/research/global-bound.md).
    #[inline]
    fn rough_deviation(&self) -> Iv {
        sym(upward(self.la + self.lb + self.e))
    }

    /// `c − (Σ|a| + Σ|b| + e)` rounded down: a lower bound of the
    /// quantity without the separable range's pass over the variables.
    #[inline]
    pub fn rough_lo(&self) -> f64 {
        (Iv::point(self.c) + self.rough_deviation()).lo
    }

    /// Whether every number of the model is finite (the coefficients past
    /// `n` are zero).
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.c.is_finite()
            && self.e.is_finite()
            && self.la.is_finite()
            && self.lb.is_finite()
            && self.a[..self.n].iter().all(|x| x.is_finite())
            && self.b[..Self::packed(self.n)].iter().all(|x| x.is_finite())
    }

    /// The sums `Σ|a|`, `Σ|b|` recomputed, rounded upwards.
    #[inline]
    fn fill_sums(&mut self) {
        let n = self.n;
        self.la = up_sum(self.a[..n].iter().map(|x| x.abs()).sum(), N);
        self.lb = up_sum(self.b[..Self::packed(n)].iter().map(|x| x.abs()).sum(), M);
    }

    /// `self + y`.
    pub fn add(&self, y: &Self) -> Self {
        let mut out = *self;
        out.add_mut(y, 1.0);
        out
    }

    /// `self += k y` in place: each coefficient takes two roundings, below
    /// `u` of the product and of the sum.
    #[inline]
    pub fn add_scaled(&mut self, y: &Self, k: f64) {
        let ka = k.abs();
        let e = self.e + ka * y.e;
        let sy = ka * (y.c.abs() + y.la + y.lb);
        self.axpy(y, k);
        self.e =
            upward(e + EPS * (sy + self.c.abs() + self.la + self.lb) + (N + M + 1) as f64 * TINY);
    }

    /// `self += y` in place.
    #[inline]
    pub fn add_assign(&mut self, y: &Self) {
        self.add_mut(y, 1.0);
    }

    /// `self += k` in place for a constant `k`.
    #[inline]
    pub fn add_const_assign(&mut self, k: f64) {
        self.c += k;
        self.e = upward(self.e + EPS * self.c.abs());
    }

    /// Lowers the model below itself for every `ε`: the centre by
    /// `e + extra` (rounded down), and no remainder.
    #[inline]
    pub fn lower_by(&mut self, extra: f64) {
        let shift = upward(self.e + extra);
        self.c = (Iv::point(self.c) - Iv::point(shift)).lo;
        self.e = 0.0;
    }

    /// `self += s y` for `s = ±1` (exact products).
    #[inline]
    fn add_mut(&mut self, y: &Self, s: f64) {
        debug_assert!(s == 1.0 || s == -1.0);
        let e = self.e + y.e;
        self.axpy(y, s);
        self.e = upward(e + EPS * (self.c.abs() + self.la + self.lb));
    }

    /// `self += k y` on the centre and the coefficients (with the sums
    /// and `n`), leaving the remainder to the caller.
    #[inline]
    fn axpy(&mut self, y: &Self, k: f64) {
        self.c += k * y.c;
        let n = self.n.max(y.n);
        self.n = n;
        for i in 0..n {
            self.a[i] += k * y.a[i];
        }
        for t in 0..Self::packed(n) {
            self.b[t] += k * y.b[t];
        }
        self.fill_sums();
    }

    /// `self − y`.
    #[inline]
    pub fn sub(&self, y: &Self) -> Self {
        let mut out = *self;
        out.add_mut(y, -1.0);
        out
    }

    /// `−self` (exact).
    #[inline]
    pub fn neg(&self) -> Self {
        let mut out = *self;
        out.c = -out.c;
        for x in &mut out.a[..self.n] {
            *x = -*x;
        }
        for x in &mut out.b[..Self::packed(self.n)] {
            *x = -*x;
        }
        out
    }

    /// `self + k` for a constant `k`.
    #[inline]
    pub fn add_const(&self, k: f64) -> Self {
        let mut out = *self;
        out.add_const_assign(k);
        out
    }

    /// `k · self` for a constant `k`.
    pub fn scale(&self, k: f64) -> Self {
        let mut out = *self;
        out.scale_mut(k);
        out
    }

    /// `self *= k`.
    #[inline]
    fn scale_mut(&mut self, k: f64) {
        let e = k.abs() * self.e;
        self.c *= k;
        let n = self.n;
        for x in &mut self.a[..n] {
            *x *= k;
        }
        for x in &mut self.b[..Self::packed(n)] {
            *x *= k;
        }
        self.fill_sums();
        self.e = upward(e + EPS * (self.c.abs() + self.la + self.lb) + (N + M + 1) as f64 * TINY);
    }

    /// `self · y`: the terms up to degree two exactly; the terms of degree
    /// three and four (`A_x Q_y + A_y Q_x + Q_x Q_y`, `A` and `Q` the parts
    /// of degree one and two) and the remainders' products bounded by the
    /// coefficient sums.
    pub fn mul(&self, y: &Self) -> Self {
        let (cx, cy) = (self.c, y.c);
        let (ax, ay, bx, by) = (self.la, y.la, self.lb, y.lb);
        let c = cx * cy;
        let n = self.n.max(y.n);
        // Built in place (no copies of the coefficient arrays).
        let mut out = Self::constant(c);
        out.n = n;
        let (a, b) = (&mut out.a, &mut out.b);
        for i in 0..n {
            a[i] = cx * y.a[i] + cy * self.a[i];
        }
        for k in 0..Self::packed(n) {
            b[k] = cx * y.b[k] + cy * self.b[k];
        }
        for j in 0..n {
            let base = Self::packed(j);
            let (xj, yj) = (self.a[j], y.a[j]);
            for i in 0..j {
                b[base + i] += self.a[i] * yj + xj * y.a[i];
            }
            b[base + j] += xj * yj;
        }
        // Rounding: each linear coefficient takes three roundings of at
        // most `u (|c_x b_i| + |c_y a_i|)`, each quadratic one at most
        // `3 u` times the sum of its terms' magnitudes, whose sum over all
        // coefficients is `|c_x| Σ|b_y| + |c_y| Σ|b_x| + Σ|a_x| Σ|a_y|`.
        let (kx, ky) = (cx.abs(), cy.abs());
        let s = c.abs() + 2.0 * (kx * ay + ky * ax) + 3.0 * (kx * by + ky * bx + ax * ay);
        let e = ax * by
            + ay * bx
            + bx * by
            + self.e * (ky + ay + by)
            + y.e * (kx + ax + bx)
            + self.e * y.e
            + EPS * s
            + (3 * (N + M) + 1) as f64 * TINY;
        out.e = upward(e);
        out.fill_sums();
        out
    }

    /// `self −= x y + u v` in one pass (the Kalman update's entries),
    /// with the remainders of [`Self::mul`] for both products.
    #[inline]
    pub fn sub_products_assign(&mut self, x: &Self, y: &Self, u: &Self, v: &Self) {
        self.add_products::<true>(x, y, u, v);
    }

    /// `self += x y + u v` in one pass (the Kalman gain's entries, from
    /// zero), with the remainders of [`Self::mul`] for both products.
    #[inline]
    pub fn add_products_assign(&mut self, x: &Self, y: &Self, u: &Self, v: &Self) {
        self.add_products::<false>(x, y, u, v);
    }

    /// `self −= x y + u v` (`SUB`) or `self += x y + u v`.
    #[inline(always)]
    fn add_products<const SUB: bool>(&mut self, x: &Self, y: &Self, u: &Self, v: &Self) {
        let out = self;
        let acc = |t: &mut f64, x: f64| {
            if SUB { *t -= x } else { *t += x }
        };
        let n = out.n.max(x.n).max(y.n).max(u.n).max(v.n);
        out.n = n;
        let mut e = out.e;
        let mut s = out.c.abs() + out.la + out.lb;
        for (p, q) in [(x, y), (u, v)] {
            let (pc, qc) = (p.c, q.c);
            acc(&mut out.c, pc * qc);
            for i in 0..n {
                acc(&mut out.a[i], pc * q.a[i] + qc * p.a[i]);
            }
            for k in 0..Self::packed(n) {
                acc(&mut out.b[k], pc * q.b[k] + qc * p.b[k]);
            }
            for j in 0..n {
                let base = Self::packed(j);
                let (pj, qj) = (p.a[j], q.a[j]);
                for i in 0..j {
                    acc(&mut out.b[base + i], p.a[i] * qj + pj * q.a[i]);
                }
                acc(&mut out.b[base + j], pj * qj);
            }
            let (ap, aq, bp, bq) = (p.la, q.la, p.lb, q.lb);
            let (kp, kq) = (pc.abs(), qc.abs());
            e += ap * bq
                + aq * bp
                + bp * bq
                + p.e * (kq + aq + bq)
                + q.e * (kp + ap + bp)
                + p.e * q.e;
            s += (pc * qc).abs() + kp * aq + kq * ap + kp * bq + kq * bp + ap * aq;
        }
        out.fill_sums();
        // Each coefficient takes at most sixteen roundings, each below `u`
        // times the sum of its terms' magnitudes (whose total is `s`);
        // twice that is allowed.
        out.e = upward(e + 16.0 * EPS * s + (8 * (N + M) + 1) as f64 * TINY);
    }

    /// `self · k` for a constant known to lie in `k`.
    #[inline]
    pub fn mul_iv(&self, k: Iv) -> Self {
        let Some((m, rest)) = self.split_factor(k) else {
            return Self::poisoned();
        };
        let mut out = self.scale(m);
        out.add_remainder(rest);
        out
    }

    /// `x k = x m + x (k − m)` for `m` the mid-point of `k`: `m` and an
    /// enclosure of `x (k − m)` (`None` where `m` is not finite). `k − m`
    /// is as narrow as `k`, so the coarse range of `x` serves.
    #[inline]
    fn split_factor(&self, k: Iv) -> Option<(f64, Iv)> {
        let m = 0.5 * k.lo + 0.5 * k.hi;
        m.is_finite().then(|| {
            (
                m,
                (Iv::point(self.c) + self.rough_deviation()) * (k - Iv::point(m)),
            )
        })
    }

    /// `self += y k` in place for a constant known to lie in `k` (as
    /// [`Self::mul_iv`]).
    #[inline]
    pub fn add_scaled_iv(&mut self, y: &Self, k: Iv) {
        let Some((m, rest)) = y.split_factor(k) else {
            *self = Self::poisoned();
            return;
        };
        self.add_scaled(y, m);
        self.add_remainder(rest);
    }

    /// `self²` (tighter than `self · self`: `Q²` is non-negative).
    pub fn sqr(&self) -> Self {
        let c = self.c * self.c;
        let n = self.n;
        let mut out = Self::constant(c);
        out.n = n;
        let (a, b) = (&mut out.a, &mut out.b);
        for i in 0..n {
            a[i] = 2.0 * (self.c * self.a[i]);
        }
        let c2 = 2.0 * self.c;
        for k in 0..Self::packed(n) {
            b[k] = c2 * self.b[k];
        }
        for j in 0..n {
            let base = Self::packed(j);
            let xj = self.a[j];
            let x2 = 2.0 * xj;
            for i in 0..j {
                b[base + i] += self.a[i] * x2;
            }
            b[base + j] += xj * xj;
        }
        let (ax, bx) = (self.la, self.lb);
        let k = self.c.abs();
        // Rounding as in `mul`.
        let s = c.abs() + 2.0 * k * ax + 3.0 * (2.0 * k * bx + ax * ax);
        let cross = upward(2.0 * ax * bx);
        let quartic = upward(bx * bx);
        let rest = upward(
            2.0 * (k + ax + bx) * self.e
                + self.e * self.e
                + EPS * s
                + (2 * (N + M) + 1) as f64 * TINY,
        );
        out.fill_sums();
        out.add_remainder(Iv::new(-cross, cross + quartic) + sym(rest));
        out
    }

    /// `f(self)` from enclosures of `f(c)`, `f′(c)`, `½ f″(c)` and of
    /// `⅙ f‴` over the range (module docs); `dr` the range of the
    /// deviation, [`Self::deviation`].
    fn compose(&self, dr: Iv, f0: Iv, f1: Iv, half_f2: Iv, sixth_f3: Iv) -> Self {
        let mut d = *self;
        d.c = 0.0;
        let d2 = d.sqr();
        let cubic = dr * dr.sqr();
        self.compose_with(&d, &d2, dr, f0, f1, half_f2, sixth_f3 * cubic)
    }

    /// `f(self)` by the quadratic that interpolates `f` at the Chebyshev
    /// points `c + t (−√3/2, 0, √3/2)` of the deviation's range `c ± t`:
    /// `f(c + δ) − q(δ) = ⅙ f‴(ξ) δ (δ² − τ²)` (`τ` the outer node), whose
    /// factor `|δ (δ² − τ²)|` is at most a quarter of the `|δ|³` of
    /// Lagrange's form. `f` encloses the function on an interval,
    /// `sixth_f3` encloses `⅙ f‴` over the range `c + dr`.
    fn interpolated(&self, dr: Iv, f: impl Fn(Iv) -> Iv, sixth_f3: Iv) -> Self {
        let h = dr.hi;
        let tau = h * 0.866_025_403_784_438_6;
        if !(tau > 0.0 && tau < h) {
            return Self::poisoned();
        }
        let (c, t) = (Iv::point(self.c), Iv::point(tau));
        let (f0, f1, f2) = (f(c - t), f(c), f(c + t));
        let two = Iv::point(2.0);
        let slope = (f2 - f0) * (two * t).recip();
        let curv = (f2 + f0 - two * f1) * (two * t.sqr()).recip();
        // max |δ (δ² − τ²)| over |δ| ≤ h: at δ = h or at δ = τ/√3.
        let hh = Iv::point(h);
        let at_end = hh * (hh.sqr() - t.sqr());
        let at_crit = two * t * t.sqr() * (Iv::point(3.0) * Iv::point(3.0).sqrt()).recip();
        let w = at_end.hi.abs().max(at_end.lo.abs()).max(at_crit.hi);
        let mut d = *self;
        d.c = 0.0;
        let d2 = d.sqr();
        self.compose_with(&d, &d2, dr, f1, slope, curv, sixth_f3 * Iv::new(-w, w))
    }

    /// [`Self::compose`] with the deviation `d` and its square `d2`, and
    /// the range `cubic` of the term of degree three.
    #[allow(clippy::too_many_arguments)]
    fn compose_with(
        &self,
        d: &Self,
        d2: &Self,
        dr: Iv,
        f0: Iv,
        f1: Iv,
        half_f2: Iv,
        cubic: Iv,
    ) -> Self {
        let mid = |x: Iv| {
            let m = 0.5 * x.lo + 0.5 * x.hi;
            if m.is_finite() { m } else { 0.0 }
        };
        let (s0, s1, s2) = (mid(f0), mid(f1), mid(half_f2));
        let r = (f0 - Iv::point(s0))
            + (f1 - Iv::point(s1)) * dr
            + (half_f2 - Iv::point(s2)) * dr.sqr()
            + cubic;
        let mut out = *d;
        out.scale_mut(s1);
        out.add_scaled(d2, s2);
        out.add_const_assign(s0);
        out.add_remainder(r);
        out
    }

    /// `1 / self` (not finite when the range contains 0).
    pub fn recip(&self) -> Self {
        let dr = self.rough_deviation();
        let x = Iv::point(self.c) + dr;
        if !(x.lo > 0.0 || x.hi < 0.0) {
            return Self::poisoned();
        }
        // ⅙ f‴ = −1/x⁴.
        let sixth_f3 = -x.recip().sqr().sqr();
        // (Interpolation only where the range is wide enough for its
        // divided differences.)
        if dr.hi > 1e-6 * self.c.abs() {
            return self.interpolated(dr, Iv::recip, sixth_f3);
        }
        let f0 = Iv::point(self.c).recip();
        let f1 = -f0.sqr();
        let half_f2 = f0 * f0.sqr();
        self.compose(dr, f0, f1, half_f2, sixth_f3)
    }

    /// `√self` (not finite unless the range is positive).
    pub fn sqrt(&self) -> Self {
        let dr = self.rough_deviation();
        let x = Iv::point(self.c) + dr;
        if !(x.lo > 0.0) {
            return Self::poisoned();
        }
        // ⅙ f‴ = 1/(16 x^{5/2}).
        let sixth_f3 = Iv::point(0.0625) * (x.sqr() * x.sqrt()).recip();
        if dr.hi > 1e-6 * self.c.abs() {
            return self.interpolated(dr, Iv::sqrt, sixth_f3);
        }
        let p = Iv::point(self.c);
        let f0 = p.sqrt();
        let f1 = Iv::point(0.5) * f0.recip();
        // ½ f″ = −1/(8 c^{3/2}).
        let half_f2 = -(Iv::point(0.125) * (p * f0).recip());
        self.compose(dr, f0, f1, half_f2, sixth_f3)
    }

    /// `(sin self, cos self)`.
    pub fn sin_cos(&self) -> (Self, Self) {
        let dr = self.rough_deviation();
        let x = Iv::point(self.c) + dr;
        let (s0, c0) = Iv::point(self.c).sin_cos();
        let (sx, cx) = x.sin_cos();
        let half = Iv::point(0.5);
        let sixth = Iv::point(1.0 / 6.0) * Iv::new(1.0 - EPS, 1.0 + EPS);
        let mut d = *self;
        d.c = 0.0;
        let d2 = d.sqr();
        let cubic = dr * dr.sqr();
        (
            self.compose_with(&d, &d2, dr, s0, c0, -(half * s0), -(sixth * cx) * cubic),
            self.compose_with(&d, &d2, dr, c0, -s0, -(half * c0), sixth * sx * cubic),
        )
    }

    /// `tan self` over a range inside `(−π/2, π/2)` (not finite otherwise).
    pub fn tan(&self) -> Self {
        let dr = self.rough_deviation();
        let x = Iv::point(self.c) + dr;
        let tx = x.tan();
        if !tx.is_finite() {
            return Self::poisoned();
        }
        let t0 = Iv::point(self.c).tan();
        let f1 = Iv::ONE + t0.sqr();
        let half_f2 = t0 * f1;
        // ⅙ f‴ = (1 + t²)(1 + 3 t²)/3.
        let t2 = tx.sqr();
        let third = Iv::point(1.0 / 3.0) * Iv::new(1.0 - EPS, 1.0 + EPS);
        let sixth_f3 = (Iv::ONE + t2) * (Iv::ONE + Iv::point(3.0) * t2) * third;
        self.compose(dr, t0, f1, half_f2, sixth_f3)
    }

    /// `clamp(self, lo, hi)` (`lo ≤ hi`): the identity or a constant where
    /// the range lies on one side of the limits, else the chord
    /// `α x + [d⁻, d⁺]` (as [`super::affine::Aff::clamp`]).
    pub fn clamp(&self, lo: f64, hi: f64) -> Self {
        match clamp_shape(self.range(), lo, hi) {
            ClampShape::Unknown => Self::poisoned(),
            ClampShape::Identity => *self,
            ClampShape::Constant(k) => Self::constant(k),
            ClampShape::Chord(alpha, d) => self.scale(alpha).with_remainder(d),
        }
    }

    /// Drops the remainder: the polynomial part alone.
    #[inline]
    pub fn clear_remainder(&mut self) {
        self.e = 0.0;
    }

    /// A model that is not finite.
    #[inline]
    fn poisoned() -> Self {
        Self {
            c: f64::NAN,
            e: f64::NAN,
            ..Self::constant(0.0)
        }
    }

    /// The cut of [`super::taylor::TaylorBound::bound_and_cut`]: every
    /// point of the box with a value below `t` has, for each variable `i`,
    /// `a_i ε_i + b_ii ε_i² < s_i = t − c + e + Σ_{j<k} |b_jk| − L_i`, `L_i`
    /// the separable lower bound of the other variables' parts; for
    /// `b_ii > 0` that confines `ε_i` between the roots, otherwise
    /// (`b_ii ε_i² ≥ b_ii`) to one side of `(s_i − b_ii) / a_i`. `syms[i]`
    /// is the model variable of box variable `i` (`usize::MAX`: none).
    pub fn cut(
        &self,
        lo: &[f64],
        hi: &[f64],
        syms: &[usize],
        t: f64,
        clo: &mut [f64],
        chi: &mut [f64],
    ) -> bool {
        let mut parts = [Iv::ZERO; N];
        let mut total = Iv::ZERO;
        for i in 0..self.n {
            parts[i] = parabola(self.a[i], self.b[Self::diag(i)]);
            total += parts[i];
        }
        let base =
            Iv::point(t) - Iv::point(self.c) + Iv::point(self.e) + Iv::point(self.cross_sum());
        let mut shrunk = false;
        for (v, &i) in syms.iter().enumerate() {
            if i >= self.n || !(hi[v] > lo[v]) {
                continue;
            }
            let (a, b) = (self.a[i], self.b[Self::diag(i)]);
            if a == 0.0 && b == 0.0 {
                continue;
            }
            // The others' lower bound: the total's less this part's.
            let others = Iv::point(total.lo) - Iv::point(parts[i].lo);
            let s = (base - Iv::new(others.lo, others.lo)).hi;
            let (tlo, thi) = if b > 0.0 {
                let disc = Iv::point(a).sqr() + Iv::point(4.0 * b) * Iv::point(s);
                if !(disc.hi >= 0.0) {
                    continue;
                }
                let root = Iv::new(disc.lo.max(0.0), disc.hi).sqrt();
                let inv = Iv::point(2.0 * b).recip();
                (
                    ((-Iv::point(a) - root) * inv).lo,
                    ((-Iv::point(a) + root) * inv).hi,
                )
            } else {
                let slack = (Iv::point(s) - Iv::point(b)).hi;
                let q = Iv::point(slack) * Iv::point(a).recip();
                if a > 0.0 {
                    (-1.0, q.hi)
                } else if a < 0.0 {
                    (q.lo, 1.0)
                } else {
                    continue;
                }
            };
            shrunk |= confine(lo[v], hi[v], tlo, thi, &mut clo[v], &mut chi[v]);
        }
        shrunk
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uniform(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The model's value at `ε` contains `exact`.
    fn contains<const N: usize, const M: usize>(
        m: &Quad<N, M>,
        eps: &[f64; N],
        exact: f64,
    ) -> bool {
        let mut v = Iv::point(m.c);
        let mut k = 0;
        for j in 0..N {
            v += Iv::point(m.a[j]) * Iv::point(eps[j]);
            for i in 0..=j {
                v += Iv::point(m.b[k]) * Iv::point(eps[i]) * Iv::point(eps[j]);
                k += 1;
            }
        }
        let v = v + sym(m.e);
        let tol = 1e-14 * exact.abs();
        v.lo - tol <= exact && exact <= v.hi + tol && m.range().lo - tol <= exact
    }

    #[test]
    fn operations_enclose_sampled_values() {
        let mut s = 7u64;
        let (lo, hi) = ([0.3, -1.2, 2.0], [0.5, -1.1, 2.3]);
        type Q = Quad<3, 6>;
        let x = |i: usize| Q::variable(lo[i], hi[i], i);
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
                (
                    x0.mul(&x1).mul(&x2).sqr().sqrt().sin_cos().1,
                    (v[0] * v[1] * v[2]).abs().cos(),
                ),
                (x0.mul(&x1).tan().recip(), 1.0 / (v[0] * v[1]).tan()),
                (
                    {
                        let mut m = x2;
                        m.sub_products_assign(&x0, &x1.sqr(), &x1.recip(), &x2);
                        m
                    },
                    v[2] - v[0] * v[1] * v[1] - v[2] / v[1],
                ),
                (
                    {
                        let mut m = Q::constant(0.0);
                        m.add_products_assign(&x0.sqr(), &x1, &x2.recip(), &x0);
                        m
                    },
                    v[0] * v[0] * v[1] + v[0] / v[2],
                ),
                // The in-place forms.
                (
                    {
                        let mut m = x0.mul(&x2);
                        m.add_scaled(&x1.sqr(), -2.5);
                        m.add_assign(&x2.recip());
                        m.add_const_assign(0.1);
                        m.sub_products_assign(&x0, &x1, &x2, &x2);
                        m.add_scaled_iv(&x1.recip(), Iv::new(1.5, 1.5));
                        m
                    },
                    v[0] * v[2] - 2.5 * v[1] * v[1] + 1.0 / v[2] + 0.1 - v[0] * v[1] - v[2] * v[2]
                        + 1.5 / v[1],
                ),
            ];
            for (k, (m, exact)) in checks.iter().enumerate() {
                assert!(m.is_finite(), "check {k} not finite");
                assert!(contains(m, &e, *exact), "check {k}: {m:?} misses {exact}");
            }
        }
    }

    #[test]
    fn wide_ranges_enclose_sampled_values() {
        // Ranges of a factor of three and more, where the interpolated
        // quadratics of `1/x` and `√x` differ most from Lagrange's form.
        let mut s = 9u64;
        type Q = Quad<2, 3>;
        for (lo, hi) in [(1.0, 3.0), (0.2, 1.0), (650.0, 1170.0), (1e-3, 2e-3)] {
            let x0 = Q::variable(lo, hi, 0);
            let x1 = Q::variable(-1.0, 1.0, 1);
            let y = x0.add(&x1.sqr().scale(0.1 * lo));
            for _ in 0..2000 {
                let e = [2.0 * uniform(&mut s) - 1.0, 2.0 * uniform(&mut s) - 1.0];
                let v0 = x0.c + x0.a[0] * e[0];
                let v = v0 + 0.1 * lo * e[1] * e[1];
                for (m, exact) in [
                    (x0.recip(), 1.0 / v0),
                    (x0.sqrt(), v0.sqrt()),
                    (y.recip(), 1.0 / v),
                    (y.sqrt(), v.sqrt()),
                ] {
                    assert!(m.is_finite());
                    assert!(
                        contains(&m, &e, exact),
                        "[{lo}, {hi}]: {m:?} misses {exact}"
                    );
                }
            }
        }
    }

    #[test]
    fn remainder_shrinks_cubically() {
        // f = 1/(1 + x0 x1) over boxes of half-width w around (1, 2).
        let rem = |w: f64| {
            let x0 = Quad::<2, 3>::variable(1.0 - w, 1.0 + w, 0);
            let x1 = Quad::<2, 3>::variable(2.0 - w, 2.0 + w, 1);
            x0.mul(&x1).add_const(1.0).recip().e
        };
        let (a, b) = (rem(1e-2), rem(1e-3));
        assert!(b < a / 500.0, "remainder {a} at 1e-2, {b} at 1e-3");
    }

    #[test]
    fn parabola_is_exact_and_outward() {
        let mut s = 3u64;
        for _ in 0..2000 {
            let (a, b) = (4.0 * uniform(&mut s) - 2.0, 4.0 * uniform(&mut s) - 2.0);
            let r = parabola(a, b);
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for k in 0..=2000 {
                let t = -1.0 + k as f64 / 1000.0;
                let v = a * t + b * t * t;
                lo = lo.min(v);
                hi = hi.max(v);
            }
            assert!(r.lo <= lo + 1e-15 && r.hi >= hi - 1e-15);
            // Tight: within the sampling resolution.
            assert!(
                lo - r.lo < 1e-5 && r.hi - hi < 1e-5,
                "{a} {b}: {r:?} {lo} {hi}"
            );
        }
    }

    #[test]
    fn cut_keeps_every_point_below_the_threshold() {
        let mut s = 11u64;
        type Q = Quad<2, 3>;
        let (lo, hi) = ([0.0, -1.0], [2.0, 1.0]);
        for _ in 0..200 {
            let k = uniform(&mut s);
            // f = (x0 − 1 − k/2)² + 0.3 x1 − 0.5 x0 x1 + 1.
            let x0 = Q::variable(lo[0], hi[0], 0);
            let x1 = Q::variable(lo[1], hi[1], 1);
            let f = x0
                .add_const(-1.0 - 0.5 * k)
                .sqr()
                .add(&x1.scale(0.3))
                .sub(&x0.mul(&x1).scale(0.5))
                .add_const(1.0);
            let t = 1.0 + uniform(&mut s);
            let (mut clo, mut chi) = (lo, hi);
            f.cut(&lo, &hi, &[0, 1], t, &mut clo, &mut chi);
            for _ in 0..2000 {
                let p = [
                    lo[0] + uniform(&mut s) * (hi[0] - lo[0]),
                    lo[1] + uniform(&mut s) * (hi[1] - lo[1]),
                ];
                let v = (p[0] - 1.0 - 0.5 * k).powi(2) + 0.3 * p[1] - 0.5 * p[0] * p[1] + 1.0;
                if v < t {
                    assert!(
                        (clo[0]..=chi[0]).contains(&p[0]) && (clo[1]..=chi[1]).contains(&p[1]),
                        "{p:?} (f = {v} < {t}) cut away: {clo:?} {chi:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn outside_domain_is_not_finite() {
        let x = Quad::<1, 1>::variable(-0.5, 0.5, 0);
        assert!(!x.recip().is_finite());
        assert!(!x.sqrt().is_finite());
        assert!(!x.scale(4.0).tan().is_finite());
    }
}
