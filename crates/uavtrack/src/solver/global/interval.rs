//! Outward-rounded interval arithmetic for the gradient enclosure of
//! [`super::slope`].
//!
//! An [`Iv`] `[lo, hi]` stands for a set of real numbers; every operation
//! returns an interval that contains the exact result for every choice of
//! real operands in its inputs. The four basic operations and `sqrt` are
//! correctly rounded in IEEE 754, so moving each end-point one ulp outwards
//! (`next_down` / `next_up`) is enough; `sin`, `cos` and `tan` come from the
//! platform's libm, which is accurate to about one ulp, and are widened by
//! four ulps plus the smallest normal number. A NaN end-point stays NaN and
//! marks the result unusable ([`Iv::is_finite`]); the caller then falls back
//! to a bound that does not need the enclosure.
//!
//! Hand-written: the interval crate of the Rust ecosystem (`inari`) needs a
//! configured target CPU and GMP/MPFR for its trigonometric functions; the
//! enclosure needs only these few operations.

// `!(x < y)` is meant: it is also true for NaN, which must take the safe
// branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::ops::{Add, AddAssign, Mul, Neg, Sub};

/// A closed interval `[lo, hi]` of reals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Iv {
    pub lo: f64,
    pub hi: f64,
}

/// The next representable number above `x` (`f64::next_up`, written out
/// for the crate's minimum Rust version).
#[inline]
fn up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1);
    }
    let b = x.to_bits();
    f64::from_bits(if x > 0.0 { b + 1 } else { b - 1 })
}

/// The next representable number below `x`.
#[inline]
fn down(x: f64) -> f64 {
    -up(-x)
}

/// Relative widening of the results of libm's transcendental functions.
const LIBM_ULPS: f64 = 4.0 * f64::EPSILON;

impl Iv {
    pub const ZERO: Iv = Iv { lo: 0.0, hi: 0.0 };
    pub const ONE: Iv = Iv { lo: 1.0, hi: 1.0 };
    /// `[0, 1]`: the derivative of a clamp at its kink.
    pub const UNIT: Iv = Iv { lo: 0.0, hi: 1.0 };

    /// The point `x` (exact).
    #[inline]
    pub fn point(x: f64) -> Iv {
        Iv { lo: x, hi: x }
    }

    /// `[lo, hi]` (the caller guarantees `lo ≤ hi`).
    #[inline]
    pub fn new(lo: f64, hi: f64) -> Iv {
        Iv { lo, hi }
    }

    /// Both end-points finite (false when either is NaN or infinite).
    #[inline]
    pub fn is_finite(self) -> bool {
        self.lo.is_finite() && self.hi.is_finite()
    }

    /// The square `{x² : x ∈ self}` (tighter than `self * self`).
    #[inline]
    pub fn sqr(self) -> Iv {
        let (a, b) = (self.lo.abs(), self.hi.abs());
        let (m, big) = (a.min(b), a.max(b));
        let small = if self.lo <= 0.0 && self.hi >= 0.0 {
            0.0
        } else {
            down(m * m).max(0.0)
        };
        Iv::new(small, up(big * big))
    }

    /// `√x` over the non-negative part (the argument is non-negative by
    /// construction where it is used).
    #[inline]
    pub fn sqrt(self) -> Iv {
        Iv::new(down(self.lo.max(0.0).sqrt()).max(0.0), up(self.hi.sqrt()))
    }

    /// `1 / x`; `[−∞, ∞]` when the interval contains 0.
    #[inline]
    pub fn recip(self) -> Iv {
        if self.lo > 0.0 || self.hi < 0.0 {
            Iv::new(down(1.0 / self.hi), up(1.0 / self.lo))
        } else {
            Iv::new(f64::NEG_INFINITY, f64::INFINITY)
        }
    }

    /// `self / y`.
    #[inline]
    pub fn div(self, y: Iv) -> Iv {
        self * y.recip()
    }

    /// The intersection with `other` (both contain the same value, so it is
    /// never empty in exact arithmetic; if rounding made it empty, `self`).
    #[inline]
    pub fn meet(self, other: Iv) -> Iv {
        let (lo, hi) = (self.lo.max(other.lo), self.hi.min(other.hi));
        if lo <= hi { Iv::new(lo, hi) } else { self }
    }

    /// `clamp(x, a, b)` (exact: no rounding).
    #[inline]
    pub fn clamp(self, a: f64, b: f64) -> Iv {
        Iv::new(self.lo.clamp(a, b), self.hi.clamp(a, b))
    }

    /// Widening of a libm result `[f(lo), f(hi)]` (already ordered).
    #[inline]
    fn libm(lo: f64, hi: f64) -> Iv {
        Iv::new(
            lo - (LIBM_ULPS * lo.abs() + f64::MIN_POSITIVE),
            hi + (LIBM_ULPS * hi.abs() + f64::MIN_POSITIVE),
        )
    }

    /// `(sin x, cos x)` over the interval.
    pub fn sin_cos(self) -> (Iv, Iv) {
        let (a, b) = (self.lo, self.hi);
        if !(b - a < PI) || !a.is_finite() || !b.is_finite() {
            let u = Iv::new(-1.0, 1.0);
            return (u, u);
        }
        let (sa, ca) = a.sin_cos();
        let (sb, cb) = b.sin_cos();
        let s = Iv::libm(sa.min(sb), sa.max(sb));
        let c = Iv::libm(ca.min(cb), ca.max(cb));
        let s = Iv::new(
            if contains_angle(a, b, -FRAC_PI_2) {
                -1.0
            } else {
                s.lo.max(-1.0)
            },
            if contains_angle(a, b, FRAC_PI_2) {
                1.0
            } else {
                s.hi.min(1.0)
            },
        );
        let c = Iv::new(
            if contains_angle(a, b, PI) {
                -1.0
            } else {
                c.lo.max(-1.0)
            },
            if contains_angle(a, b, 0.0) {
                1.0
            } else {
                c.hi.min(1.0)
            },
        );
        (s, c)
    }

    /// `tan x` over an interval inside `(−π/2, π/2)` (bank angles below
    /// 90°, spec §1; `tan` is increasing there).
    pub fn tan(self) -> Iv {
        if self.lo > -FRAC_PI_2 && self.hi < FRAC_PI_2 {
            Iv::libm(self.lo.tan(), self.hi.tan())
        } else {
            Iv::new(f64::NEG_INFINITY, f64::INFINITY)
        }
    }
}

/// `a + b` rounded to nearest and the sign of its rounding error (TwoSum,
/// exact for finite values without overflow).
#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// `a · b` rounded to nearest and its rounding error (Dekker's TwoProduct
/// with Veltkamp's splitting; exact for finite values far from overflow and
/// underflow).
#[inline]
fn two_product(a: f64, b: f64) -> (f64, f64) {
    let split = |x: f64| {
        let c = 134_217_729.0 * x;
        let h = c - (c - x);
        (h, x - h)
    };
    let p = a * b;
    let (ah, al) = split(a);
    let (bh, bl) = split(b);
    (p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
}

/// Rounds a result with known error `e` (exact value `x + e`) down.
#[inline]
fn lower(x: f64, e: f64) -> f64 {
    if e < 0.0 || !e.is_finite() {
        down(x)
    } else {
        x
    }
}

/// Rounds a result with known error `e` up.
#[inline]
fn upper(x: f64, e: f64) -> f64 {
    if e > 0.0 || !e.is_finite() { up(x) } else { x }
}

impl Iv {
    /// `self + y` without widening where the sum is exact (error-free
    /// transformations; for the few places where one ulp matters: the
    /// speed `V + a T` meeting its limit exactly).
    pub fn add_tight(self, y: Iv) -> Iv {
        let (l, el) = two_sum(self.lo, y.lo);
        let (h, eh) = two_sum(self.hi, y.hi);
        Iv::new(lower(l, el), upper(h, eh))
    }

    /// `self · c` for a constant `c ≥ 0`, without widening where the
    /// product is exact.
    pub fn mul_tight_nonneg(self, c: f64) -> Iv {
        if !(c >= 0.0) || !self.is_finite() {
            return self * Iv::point(c);
        }
        let (l, el) = two_product(self.lo, c);
        let (h, eh) = two_product(self.hi, c);
        if l.abs() > 1e300
            || h.abs() > 1e300
            || (l != 0.0 && l.abs() < 1e-290)
            || (h != 0.0 && h.abs() < 1e-290)
        {
            return self * Iv::point(c);
        }
        Iv::new(lower(l, el), upper(h, eh))
    }
}

/// Whether `[a, b]` (width below π) may contain an angle `phi + 2πn`: a
/// conservative test, true also when rounding leaves it in doubt.
fn contains_angle(a: f64, b: f64, phi: f64) -> bool {
    let eta = 1e-12 * (1.0 + a.abs() + b.abs());
    let n = ((a - phi) / TAU).floor() - 1.0;
    (0..4).any(|m| {
        let x = phi + (n + m as f64) * TAU;
        x >= a - eta && x <= b + eta
    })
}

impl Add for Iv {
    type Output = Iv;
    #[inline]
    fn add(self, y: Iv) -> Iv {
        Iv::new(down(self.lo + y.lo), up(self.hi + y.hi))
    }
}

impl AddAssign for Iv {
    #[inline]
    fn add_assign(&mut self, y: Iv) {
        *self = *self + y;
    }
}

impl Sub for Iv {
    type Output = Iv;
    #[inline]
    fn sub(self, y: Iv) -> Iv {
        Iv::new(down(self.lo - y.hi), up(self.hi - y.lo))
    }
}

impl Neg for Iv {
    type Output = Iv;
    #[inline]
    fn neg(self) -> Iv {
        Iv::new(-self.hi, -self.lo)
    }
}

impl Mul for Iv {
    type Output = Iv;
    #[inline]
    fn mul(self, y: Iv) -> Iv {
        if self.lo == self.hi && self.lo == 0.0 || y.lo == y.hi && y.lo == 0.0 {
            // An exact zero (a derivative that does not exist) stays zero,
            // whatever the other factor.
            return Iv::ZERO;
        }
        let p = [
            self.lo * y.lo,
            self.lo * y.hi,
            self.hi * y.lo,
            self.hi * y.hi,
        ];
        let mut lo = p[0];
        let mut hi = p[0];
        for &v in &p[1..] {
            // NaN (0 · ∞) propagates: `min`/`max` would drop it.
            if v.is_nan() {
                return Iv::new(f64::NAN, f64::NAN);
            }
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if p[0].is_nan() {
            return Iv::new(f64::NAN, f64::NAN);
        }
        Iv::new(down(lo), up(hi))
    }
}

/// How `clamp(x, lo, hi)` acts on a quantity with range `x` (`lo ≤ hi`),
/// for the Taylor models' speed clamp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum ClampShape {
    /// The range is not finite.
    Unknown,
    /// The range lies within the limits: the identity.
    Identity,
    /// The range lies on one side of the limits: a constant.
    Constant(f64),
    /// Otherwise the chord `α x + d`, `d` in the interval: `clamp(x) − α x`
    /// is piecewise linear with kinks only at the limits, so its range is
    /// that of its values at the range's end-points and at the limits
    /// inside it.
    Chord(f64, Iv),
}

/// The [`ClampShape`] of `clamp(·, lo, hi)` over the range `x`.
pub(crate) fn clamp_shape(x: Iv, lo: f64, hi: f64) -> ClampShape {
    if !x.is_finite() {
        return ClampShape::Unknown;
    }
    if x.lo >= lo && x.hi <= hi {
        return ClampShape::Identity;
    }
    if x.hi <= lo {
        return ClampShape::Constant(lo);
    }
    if x.lo >= hi {
        return ClampShape::Constant(hi);
    }
    let g = |v: f64| v.clamp(lo, hi);
    let alpha = ((g(x.hi) - g(x.lo)) / (x.hi - x.lo)).clamp(0.0, 1.0);
    let alpha = if alpha.is_finite() { alpha } else { 0.0 };
    let (mut dlo, mut dhi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in [x.lo, x.hi, lo, hi] {
        if v < x.lo || v > x.hi {
            continue;
        }
        let d = Iv::point(g(v)) - Iv::point(alpha) * Iv::point(v);
        dlo = dlo.min(d.lo);
        dhi = dhi.max(d.hi);
    }
    ClampShape::Chord(alpha, Iv::new(dlo, dhi))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn rand_iv(rng: &mut ChaCha8Rng, scale: f64) -> Iv {
        let a = rng.random_range(-scale..scale);
        let w = rng.random_range(0.0..scale) * if rng.random_bool(0.2) { 0.0 } else { 1.0 };
        Iv::new(a, a + w)
    }

    fn sample(rng: &mut ChaCha8Rng, x: Iv) -> f64 {
        if rng.random_bool(0.2) {
            if rng.random_bool(0.5) { x.lo } else { x.hi }
        } else {
            rng.random_range(x.lo..=x.hi)
        }
    }

    fn contains(x: Iv, v: f64) -> bool {
        x.lo <= v && v <= x.hi
    }

    /// Every operation contains its sampled results (in floating point, the
    /// sampled result is itself rounded, so containment of the rounded
    /// value is what can be checked; the outward rounding makes the exact
    /// value's containment hold by construction).
    #[test]
    fn operations_contain_sampled_results() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..20_000 {
            let scale = 10f64.powi(rng.random_range(-3..4));
            let (x, y) = (rand_iv(&mut rng, scale), rand_iv(&mut rng, scale));
            let (a, b) = (sample(&mut rng, x), sample(&mut rng, y));
            assert!(contains(x + y, a + b));
            assert!(contains(x - y, a - b));
            assert!(contains(x * y, a * b));
            assert!(contains(x.sqr(), a * a));
            assert!(contains(-x, -a));
            if y.lo > 0.0 || y.hi < 0.0 {
                assert!(contains(x.div(y), a / b), "{x:?}/{y:?} {a}/{b}");
            }
            let pos = Iv::new(x.lo.abs().min(x.hi.abs()), x.lo.abs().max(x.hi.abs()));
            let c = sample(&mut rng, pos);
            assert!(contains(pos.sqrt(), c.sqrt()));
            let t = Iv::new(x.lo, x.lo + (x.hi - x.lo).min(3.0));
            let d = sample(&mut rng, t);
            let (s, co) = t.sin_cos();
            assert!(contains(s, d.sin()), "sin {t:?} at {d}");
            assert!(contains(co, d.cos()), "cos {t:?} at {d}");
            let ph = Iv::new(
                (x.lo / scale).clamp(-1.5, 1.5),
                (x.hi / scale).clamp(-1.5, 1.5),
            );
            let e = sample(&mut rng, ph);
            assert!(contains(ph.tan(), e.tan()));
        }
    }

    /// The extrema inside an interval are found (sin over [1, 2] reaches 1).
    #[test]
    fn trigonometric_extrema() {
        let (s, c) = Iv::new(1.0, 2.0).sin_cos();
        assert_eq!(s.hi, 1.0);
        assert!(c.hi > 2f64.cos() && c.lo < 1f64.cos());
        let (_, c) = Iv::new(-0.1, 0.1).sin_cos();
        assert_eq!(c.hi, 1.0);
        let (s, c) = Iv::new(3.0, 3.5).sin_cos();
        assert_eq!(c.lo, -1.0);
        assert!(s.lo < 3.5f64.sin() && s.hi > 3f64.sin());
        let (s, _) = Iv::new(-7.0, -4.0).sin_cos();
        assert_eq!(s.hi, 1.0); // −3π/2 ≈ −4.71
    }

    #[test]
    fn tight_operations_are_exact_where_exact_and_contain_otherwise() {
        let v = Iv::new(10.0, 10.0);
        let a = Iv::new(-5.0, 5.0).mul_tight_nonneg(1.0);
        assert_eq!(v.add_tight(a), Iv::new(5.0, 15.0));
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..10_000 {
            let x = rand_iv(&mut rng, 100.0);
            let y = rand_iv(&mut rng, 100.0);
            let c = rng.random_range(0.0..10.0);
            let (p, q) = (sample(&mut rng, x), sample(&mut rng, y));
            // The exact sum lies in the tight sum's enclosure: compare with
            // the outward one, which contains it.
            let t = x.add_tight(y);
            let o = x + y;
            assert!(t.lo >= o.lo && t.hi <= o.hi && contains(t, p + q));
            let t = x.mul_tight_nonneg(c);
            let o = x * Iv::point(c);
            assert!(t.lo >= o.lo && t.hi <= o.hi && contains(t, p * c));
            // Rounded, not exact: the tight result is not a point.
            let s = Iv::point(0.1).add_tight(Iv::point(0.2));
            assert!(s.lo < s.hi);
        }
    }

    #[test]
    fn next_representable_numbers() {
        for x in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            1e-310,
            -1e-310,
            1e300,
            f64::MAX,
            -f64::MAX,
        ] {
            assert_eq!(up(x), x.next_up(), "{x}");
            assert_eq!(down(x), x.next_down(), "{x}");
        }
        assert_eq!(up(f64::INFINITY), f64::INFINITY);
        assert_eq!(down(f64::NEG_INFINITY), f64::NEG_INFINITY);
    }

    #[test]
    fn zero_times_anything_finite_is_zero_and_nan_propagates() {
        let inf = Iv::new(f64::NEG_INFINITY, f64::INFINITY);
        assert_eq!(Iv::ZERO * inf, Iv::ZERO);
        assert!(!(Iv::new(0.0, 1.0) * inf).is_finite());
        assert!(!(Iv::new(f64::NAN, 1.0) * Iv::ONE).is_finite());
        assert!(!Iv::new(-1.0, 1.0).recip().is_finite());
    }
}
