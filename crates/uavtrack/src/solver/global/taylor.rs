//! A second-order-accurate lower bound of `J` over a box: `J` itself as a
//! first-order Taylor model (module `affine`) of the controls.
//!
//! The objective is evaluated once over the box in the arithmetic of
//! `Aff`: every control `x_i ∈ [ℓ_i, υ_i]` is the model `m_i + r_i ε_i`,
//! and the kinematics (spec §1), the sensor's `R` (spec §2), the fusion of
//! several UAVs and the Kalman steps of every target (spec §3) follow the
//! objective's own formulas operation by operation. The result encloses
//! `J(ε) ∈ c + Σ a_i ε_i + R` for every plan of the box, so
//!
//! ```text
//! J ≥ c − Σ_i |a_i| + min R
//! ```
//!
//! over the box. Unlike the mean-value bound of [`super::slope`], whose
//! enclosure of the gradient loses every correlation between the factors
//! of the adjoint, the model keeps the first-order dependence of every
//! covariance entry on every control: the large terms that cancel in the
//! exact `J` cancel in the model. Its error is the remainder, quadratic in
//! the box's width.
//!
//! The speed clamp `V' = clamp(V + a T)` is the identity or a constant where
//! the speed's range lies on one side of a limit, and otherwise its chord
//! with an interval offset (`Aff::clamp`): the model stays valid across
//! the kink.
//!
//! Where a value is not finite (a range that contains 0 under a division,
//! a bank range reaching 90°) the bound is `None` and the search keeps the
//! others.

use super::affine::Aff;
use super::bound::{BoxBound, TargetData};
use super::interval::Iv;
use crate::problem::{Problem, Uav};

/// Evaluator of the Taylor bound for one problem.
#[derive(Debug, Clone)]
pub struct TaylorBound {
    h: usize,
    dim: usize,
    dt: f64,
    g: f64,
    weight: [f64; 4],
    uavs: Vec<Uav>,
    targets: Vec<TargetData>,
    /// A fault of the tests: every remainder is dropped (the bound is then
    /// the minimum of the linear part alone, too high where `J` curves
    /// down).
    drop_remainders: bool,
}

impl TaylorBound {
    /// The evaluator of `problem`.
    pub fn new(problem: &Problem) -> Self {
        let bb = BoxBound::new(problem);
        Self {
            h: problem.horizon,
            dim: problem.dim(),
            dt: problem.dt,
            g: problem.gravity,
            weight: problem.objective.weight(),
            uavs: bb.uavs.clone(),
            targets: bb.targets.clone(),
            drop_remainders: false,
        }
    }

    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) fn with_dropped_remainders(mut self) -> Self {
        self.drop_remainders = true;
        self
    }

    /// The lower bound of `J` over the box `[lo, hi]` (module docs), or
    /// `None` where the model is not finite or the problem has more than
    /// 64 controls.
    pub fn bound(&self, lo: &[f64], hi: &[f64]) -> Option<f64> {
        match self.dim {
            0..=4 => self.eval::<4>(lo, hi),
            5..=8 => self.eval::<8>(lo, hi),
            9..=12 => self.eval::<12>(lo, hi),
            13..=16 => self.eval::<16>(lo, hi),
            17..=20 => self.eval::<20>(lo, hi),
            21..=24 => self.eval::<24>(lo, hi),
            25..=32 => self.eval::<32>(lo, hi),
            33..=48 => self.eval::<48>(lo, hi),
            49..=64 => self.eval::<64>(lo, hi),
            _ => None,
        }
    }

    fn eval<const N: usize>(&self, lo: &[f64], hi: &[f64]) -> Option<f64> {
        let (h, dt) = (self.h, self.dt);
        let nu = self.uavs.len();
        let gt = Iv::point(self.g) * Iv::point(dt);
        // Positions at steps 1..=H of every UAV, at [j h + k].
        let mut pos: Vec<[Aff<N>; 2]> = Vec::with_capacity(nu * h);
        for (j, u) in self.uavs.iter().enumerate() {
            let lim = &u.limits;
            let mut v = Aff::<N>::constant(u.state.speed);
            let mut th = Aff::<N>::constant(u.state.heading);
            let mut x = [Aff::constant(u.state.x), Aff::constant(u.state.y)];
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
                let tanp = Aff::<N>::variable(lo[ib], hi[ib], ib).tan();
                th = th.add(&tanp.mul_iv(gt).mul(&v.recip()));
                let accel = Aff::<N>::variable(lo[ia], hi[ia], ia);
                v = v.add(&accel.scale(dt)).clamp(lim.speed_min, lim.speed_max);
            }
        }
        let t2 = Iv::point(dt) * Iv::point(dt);
        let mut total = Aff::<N>::constant(0.0);
        for t in &self.targets {
            let mut p: [Aff<N>; 10] = t.p0.0.map(Aff::constant);
            for k in 0..h {
                p = predict(&p, dt, t2, &t.q.0);
                let tk = t.positions[k];
                let r = if nu == 1 {
                    noise(&self.uavs[0], &pos[k], [tk.x, tk.y])
                } else {
                    let mut w = [Aff::constant(0.0); 3];
                    for (j, u) in self.uavs.iter().enumerate() {
                        let wj = inverse2(&noise(u, &pos[j * h + k], [tk.x, tk.y]));
                        for (a, b) in w.iter_mut().zip(&wj) {
                            *a = a.add(b);
                        }
                    }
                    inverse2(&w)
                };
                let r = if self.drop_remainders {
                    r.map(|x| x.without_remainder())
                } else {
                    lowered::<N, 2, 3>(&r)
                };
                p = update(&p, &r)?;
                for (idx, wt) in [0, 4, 7, 9].into_iter().zip(self.weight) {
                    if wt != 0.0 {
                        total = total.add(&p[idx].scale(wt));
                    }
                }
                p = if self.drop_remainders {
                    p.map(|x| x.without_remainder())
                } else {
                    lowered::<N, 4, 10>(&p)
                };
            }
        }
        if !total.is_finite() {
            return None;
        }
        if self.drop_remainders {
            total = total.without_remainder();
        }
        let lb = total.range().lo;
        lb.is_finite().then_some(lb)
    }
}

/// `F P Fᵀ + Q` on the packed entries (as [`crate::filter::Sym4::predict`]).
fn predict<const N: usize>(p: &[Aff<N>; 10], dt: f64, t2: Iv, q: &[f64; 10]) -> [Aff<N>; 10] {
    let lin = |base: usize, terms: &[(usize, f64)], sq: Option<usize>, qi: usize| {
        let mut s = p[base];
        for &(i, k) in terms {
            s = s.add(&p[i].scale(k));
        }
        if let Some(i) = sq {
            s = s.add(&p[i].mul_iv(t2));
        }
        s.add_const(q[qi])
    };
    let two_dt = 2.0 * dt;
    [
        lin(0, &[(2, two_dt)], Some(7), 0),
        lin(1, &[(3, dt), (5, dt)], Some(8), 1),
        lin(2, &[(7, dt)], None, 2),
        lin(3, &[(8, dt)], None, 3),
        lin(4, &[(6, two_dt)], Some(9), 4),
        lin(5, &[(8, dt)], None, 5),
        lin(6, &[(9, dt)], None, 6),
        lin(7, &[], None, 7),
        lin(8, &[], None, 8),
        lin(9, &[], None, 9),
    ]
}

/// The measurement update with covariance `r` (packed), as
/// [`crate::filter::Sym4::update`]: `P = Pp − K G Pp`; `None` unless the
/// innovation covariance `S = G Pp Gᵀ + R` is positive definite for every
/// plan of the box.
fn update<const N: usize>(p: &[Aff<N>; 10], r: &[Aff<N>; 3]) -> Option<[Aff<N>; 10]> {
    let s00 = p[0].add(&r[0]);
    let s01 = p[1].add(&r[1]);
    let s11 = p[4].add(&r[2]);
    let det = s00.mul(&s11).sub(&s01.sqr());
    if !(s00.range().lo > 0.0 && det.range().lo > 0.0) {
        return None;
    }
    let inv = det.recip();
    let (i00, i01, i11) = (s11.mul(&inv), s01.mul(&inv).neg(), s00.mul(&inv));
    let c0 = [p[0], p[1], p[2], p[3]];
    let c1 = [p[1], p[4], p[5], p[6]];
    let k0: [Aff<N>; 4] = std::array::from_fn(|r| c0[r].mul(&i00).add(&c1[r].mul(&i01)));
    let k1: [Aff<N>; 4] = std::array::from_fn(|r| c0[r].mul(&i01).add(&c1[r].mul(&i11)));
    let e = |r: usize, c: usize, v: &Aff<N>| v.sub(&k0[r].mul(&c0[c]).add(&k1[r].mul(&c1[c])));
    Some([
        e(0, 0, &p[0]),
        e(0, 1, &p[1]),
        e(0, 2, &p[2]),
        e(0, 3, &p[3]),
        e(1, 1, &p[4]),
        e(1, 2, &p[5]),
        e(1, 3, &p[6]),
        e(2, 2, &p[7]),
        e(2, 3, &p[8]),
        e(3, 3, &p[9]),
    ])
}

/// A model of a symmetric `D × D` matrix (packed upper triangle, `M`
/// entries) below `m` in Loewner order for every plan, without remainder:
/// the linear parts of `m`, with each diagonal entry lowered by the radii
/// `e_rc` of the remainders of its row, `Σ_c e_rc` (the true matrix minus
/// the model is then diagonally dominant with a non-negative diagonal,
/// hence positive semidefinite).
///
/// The Kalman update is monotone in the prior and in `R` (its derivatives
/// are `A dP Aᵀ` and `K dR Kᵀ`, `A = I − K G`, wherever `S` is positive
/// definite), so a lowered input gives a lower posterior. Lowering every
/// step keeps the remainders from compounding: a remainder carried into the
/// next step would enter both terms of `Pp − K G Pp` and grow by
/// `(1 + |K|)²` per step, where the exact step contracts it by `A`.
fn lowered<const N: usize, const D: usize, const M: usize>(m: &[Aff<N>; M]) -> [Aff<N>; M] {
    // Row r of the packed upper triangle starts at r D − r (r − 1) / 2.
    let index = |r: usize, c: usize| {
        let (r, c) = if r <= c { (r, c) } else { (c, r) };
        r * D - r * r.saturating_sub(1) / 2 + (c - r)
    };
    let mut out = *m;
    for x in &mut out {
        x.e = 0.0;
    }
    for r in 0..D {
        let mut off = 0.0;
        for c in 0..D {
            if c != r {
                off += m[index(r, c)].e;
            }
        }
        // A sum of non-negative terms, rounded upwards.
        let off = off * (1.0 + 8.0 * f64::EPSILON);
        out[index(r, r)] = m[index(r, r)].lowered_by(off);
    }
    out
}

/// The inverse of a packed symmetric 2×2 by the adjugate.
fn inverse2<const N: usize>(w: &[Aff<N>; 3]) -> [Aff<N>; 3] {
    let inv = w[0].mul(&w[2]).sub(&w[1].sqr()).recip();
    [w[2].mul(&inv), w[1].mul(&inv).neg(), w[0].mul(&inv)]
}

/// The sensor's `R` (spec §2, packed) of UAV `u` at ground position `pos`
/// for a target at `target`, written as in [`super::slope`]:
/// `R = σ_c² I + m d dᵀ` with `m = (σ_a² − σ_c²)/ρ² =
/// (range − bearing)(2 floor / ρ + range + bearing)`.
fn noise<const N: usize>(u: &Uav, pos: &[Aff<N>; 2], target: [f64; 2]) -> [Aff<N>; 3] {
    let s = &u.sensor;
    let d = [
        pos[0].neg().add_const(target[0]),
        pos[1].neg().add_const(target[1]),
    ];
    let (d0s, d1s) = (d[0].sqr(), d[1].sqr());
    let h2 = Iv::point(u.altitude) * Iv::point(u.altitude);
    let rho = d0s.add(&d1s).add(&Aff::from_iv(h2)).sqrt();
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
