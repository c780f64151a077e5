//! Lower bounds of `J` over a box of controls, valid in floating point.
//!
//! A node of the search is a box `[ℓ, υ]` of the flat control vector
//! (accelerations and banks of every UAV and step). Its bound is built from
//! three components, each tested on its own in `tests.rs`:
//!
//! **1. Reachable sets of positions.** Per UAV, interval arithmetic on the
//! kinematics (spec §1): the speed interval `[V⁻_k, V⁺_k]` is exact
//! (`V_{k+1} = clamp(V_k + a_k T)` is monotone in both arguments), the
//! heading interval follows
//! `θ_{k+1} ∈ θ_k + g T [tan φ⁻_k, tan φ⁺_k] ⊗ [1/V⁺_k, 1/V⁻_k]`, and every
//! step's displacement `V_k T u(θ_k)` (`u(θ) = (cos θ, sin θ)`) lies in the
//! disc of centre `V̂ T u(θ̂)` and radius `T (ΔV + V̂ · 2 sin(min(w, π)/2))`
//! (`V̂, ΔV` the mid-point and half-width of the speed interval, `θ̂, w`
//! those of the heading interval): `|V u(θ) − V̂ u(θ̂)| ≤ |V − V̂| + V̂
//! |u(θ) − u(θ̂)|`. The position at step `k` lies in the Minkowski sum of
//! these discs — a disc `(c_k, r_k)`. At step 1 the disc is a point.
//!
//! **2. Information bound.** Over a disc at ground distance at least
//! `D⁻ = |p − c| − r` from the target's nominal position `p`, every
//! `R⁻¹` is dominated in Loewner order by the matrix `U` of
//! [`info_bound`] (the derivation is the one of `search::bound`: the two
//! eigenvalues of `R⁻¹` are largest at the smallest distance, and the
//! direction UAV → target lies in a cone of half-angle `asin(r / |p − c|)`).
//! The fused information of all UAVs is at most `Σ_j U_j`.
//!
//! **3. Monotone covariance recursion.** `Φ(P, W) = ((F P Fᵀ + Q)⁻¹ +
//! Gᵀ W G)⁻¹` is monotone in `P` and antitone in `W`, and `c` is monotone:
//! with `P̲_0 = P_0` and `P̲_k = Φ(P̲_{k−1}, Σ_j U_{j,k})`, every plan in
//! the box has `c(P_k) ≥ c(P̲_k)` at every step, so `Σ_k c(P̲_k) ≤ J`.
//!
//! # Floating point
//!
//! Every component is made valid for the exact (real-number) `J` by a
//! margin that dominates the rounding of its own computation:
//!
//! * kinematics: the speed and heading intervals are rounded outward at
//!   every step by margins relative to the magnitudes of the operands, not
//!   of the result: `V⁻ ← V⁻ + a⁻ T − 4 ε (|V⁻| + |a⁻ T|)` (then clamped;
//!   the clamp is exact), and `θ⁻ ← θ⁻ + Δ⁻ − 16 ε (|θ⁻ + Δ⁻| + |θ⁻| +
//!   |Δ⁻|)` with `Δ⁻ = g T tan φ⁻ / V` (likewise upwards). The sum of a
//!   heading of `10⁸` rad and an increment of `10⁶` rad is rounded to
//!   `1.5·10⁻⁸` rad, far above what a margin relative to the position
//!   covers when the UAV circles near the origin; the margin covers the
//!   rounding of the sum, of `tan`, of the product and of the quotient
//!   (each at most `ε` of its operands) with a factor ≥ 2 to spare, for the
//!   real-number trajectory and for the one the objective computes;
//! * positions: each disc radius is enlarged by
//!   `10⁻⁹ (1 + |c_k| + r_k + V̂ T)` per step (the accumulated rounding of
//!   the centre, of `sin_cos` and of the step `V̂ T u(θ̂)` is a few `ε` of
//!   these magnitudes), and the distance to the target by a further
//!   `10⁻⁹ (1 + |p − c|)`;
//! * information: `U` is enlarged by `10⁻¹² tr(U) I` (its entries are
//!   computed to a few ulps of `tr U`);
//! * `R = W⁻¹` is computed and scaled by `1 − 64 ε κ²` (`κ = tr² / det ≥`
//!   the condition number of `W`, `ε` the machine epsilon) — a first-order
//!   bound of the error of the adjugate inverse with a factor ≥ 8 to
//!   spare — or replaced by the always smaller `I / tr(W)` when that
//!   factor would not be positive;
//! * each Kalman step's result is lowered by `δ I`,
//!   `δ = ε m (256 + 16 (1 + T)² + 128 κ_S²)` with `m` the largest
//!   diagonal entry of the prior and `κ_S = tr² / det` of the innovation
//!   covariance `S`: a first-order bound of the error of the packed
//!   update (the gain carries the relative error `≈ κ_S ε` of `S⁻¹`, times
//!   `|P Gᵀ| |S⁻¹| |G P| ≤ 2 κ_S m` per entry; the prediction adds at
//!   most `16 (1 + T)² ε m`), times 4 for the spectral norm, with a
//!   factor ≥ 4 to spare; since the recursion is monotone, lowering every
//!   step keeps every later step a lower bound;
//! * the sum of the per-step costs is scaled by `1 − 4 n ε` (`n` terms).
//!
//! Where a value would be non-finite or a prior not positive definite, the
//! bound of that step falls back to 0 (trivially valid).

// `!(x > 0.0)` is meant: it is also true for NaN, which must take the safe
// branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::filter::{ObjectiveKind, Sym4};
use crate::model::SensorParams;
use crate::problem::{Problem, Uav};
use nalgebra::Vector2;

const EPS: f64 = f64::EPSILON;

/// Relative enlargement of every position disc per step (module docs).
const POSITION_MARGIN: f64 = 1e-9;

/// Relative enlargement of every information bound (module docs).
const INFO_MARGIN: f64 = 1e-12;

/// Outward rounding of every heading end-point per step, relative to the
/// magnitudes of the operands (module docs).
const HEADING_ROUNDING: f64 = 16.0 * EPS;

/// Outward rounding of every speed end-point per step, relative to the
/// magnitudes of the operands (module docs).
const SPEED_ROUNDING: f64 = 4.0 * EPS;

/// A disc of UAV positions: centre and radius (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disc {
    /// Centre.
    pub centre: Vector2<f64>,
    /// Radius (≥ 0), margins included.
    pub radius: f64,
}

#[derive(Debug, Clone)]
pub(super) struct TargetData {
    pub(super) q: Sym4,
    pub(super) p0: Sym4,
    pub(super) positions: Vec<Vector2<f64>>,
}

/// A deliberately wrong bound component, for the tests that check that the
/// soundness tests can fail.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(not(test), allow(dead_code))]
pub(crate) enum Fault {
    /// Multiply every information bound by this factor (< 1: too little
    /// information, so too high a bound).
    InfoScale(f64),
    /// Shrink every reachable disc to its centre.
    PointDiscs,
}

/// Evaluator of node bounds for one problem (data copied once).
#[derive(Debug, Clone)]
pub struct BoxBound {
    h: usize,
    dt: f64,
    g: f64,
    kind: ObjectiveKind,
    pub(super) uavs: Vec<Uav>,
    pub(super) targets: Vec<TargetData>,
    fault: Option<Fault>,
    // --- workspace ---
    pub(super) discs: Vec<Disc>,
    sectors: Vec<Sector>,
    geos: Vec<Geo>,
    info: Vec<[f64; 3]>,
    /// The lower posteriors `P̲_k` of the last bound, at `[(k − 1) n_t + i]`,
    /// and whether each is valid (a step that fell back to 0 is not).
    pub(super) posts: Vec<Sym4>,
    pub(super) post_ok: Vec<bool>,
}

/// The shapes `t` of the information bound tried at every step (0: the
/// isotropic `max(a⁺, b⁺) I`); see [`Geo::matrix`].
pub(super) const SHAPES: [f64; 5] = [1.0, 0.3, 0.1, 0.03, 0.0];

/// What the information bound of one (UAV, target, step) needs: the
/// largest eigenvalues `a⁺` (across the line of sight) and `b⁺` (along
/// it) over the set, the cone of directions (`sin² γ` around the unit
/// vector `n`).
#[derive(Debug, Clone, Copy, Default)]
struct Geo {
    n: [f64; 2],
    a: f64,
    b: f64,
    sin2: f64,
}

impl Geo {
    /// An upper bound (Loewner order) of `R⁻¹` over the set, one of a
    /// family with parameter `t > 0`. In the frame `(n, n⊥)`, with
    /// `Δ = a⁺ − b⁺` and `ψ ∈ [−γ, γ]` the angle of the direction,
    /// `R⁻¹ ⪯ M(ψ) = [[b⁺ + Δ sin²ψ, −(Δ/2) sin 2ψ], [·, a⁺ − Δ sin²ψ]]`;
    /// `U = diag(b⁺ + Δ⁺ sin²γ + t e, a⁺ + Δ⁻ sin²γ + e / t)`,
    /// `e = (|Δ|/2) sin 2γ`, dominates every `M(ψ)`: its diagonal
    /// differences are at least `t e` and `e / t`, whose product `e²`
    /// bounds the squared off-diagonal. `t = 1` is the bound of
    /// `search::bound`; small `t` adds less information along the line of
    /// sight (where the sensor is weak) and more across. `t = 0` gives
    /// `max(a⁺, b⁺) I`.
    #[inline]
    fn matrix(&self, t: f64) -> [f64; 3] {
        if t <= 0.0 || self.sin2 >= 1.0 {
            let m = self.a.max(self.b);
            return [m, 0.0, m];
        }
        let d = self.a - self.b;
        let s2 = 2.0 * (self.sin2 * (1.0 - self.sin2)).max(0.0).sqrt();
        let e = 0.5 * d.abs() * s2;
        let u1 = self.b + d.max(0.0) * self.sin2 + t * e;
        let u2 = self.a + (-d).max(0.0) * self.sin2 + e / t;
        let du = u1 - u2;
        let n = self.n;
        [
            u2 + du * n[0] * n[0],
            du * n[0] * n[1],
            u2 + du * n[1] * n[1],
        ]
    }
}

/// The displacement set `{T V u(θ) : V ∈ [v_lo, v_hi], θ ∈ [t_lo, t_hi]}`
/// of one step (an annular sector), with the unit vectors of its end
/// headings.
#[derive(Debug, Clone, Copy, Default)]
struct Sector {
    v_lo: f64,
    v_hi: f64,
    t_lo: f64,
    t_hi: f64,
    u_lo: [f64; 2],
    u_hi: [f64; 2],
}

impl Sector {
    /// Support function `max V n·u(θ)` over the sector (without `T`),
    /// for the unit vector `n` at angle `psi`.
    #[inline]
    fn support(&self, n: [f64; 2], psi: f64) -> f64 {
        use std::f64::consts::TAU;
        let a = self.t_lo - psi;
        let j = (a / TAU).ceil();
        let c = if j * TAU <= self.t_hi - psi {
            1.0
        } else {
            (n[0] * self.u_lo[0] + n[1] * self.u_lo[1])
                .max(n[0] * self.u_hi[0] + n[1] * self.u_hi[1])
        };
        if c >= 0.0 {
            self.v_hi * c
        } else {
            self.v_lo * c
        }
    }
}

impl BoxBound {
    /// The evaluator of `problem`.
    pub fn new(problem: &Problem) -> Self {
        let h = problem.horizon;
        let nu = problem.uavs.len();
        let nt = problem.targets.len();
        Self {
            h,
            dt: problem.dt,
            g: problem.gravity,
            kind: problem.objective,
            uavs: problem.uavs.clone(),
            targets: (0..nt)
                .map(|i| {
                    let m = problem.target_model(i);
                    TargetData {
                        q: *m.q(),
                        p0: Sym4::from_matrix(&problem.targets[i].cov),
                        positions: problem.nominal_positions(i),
                    }
                })
                .collect(),
            fault: None,
            discs: vec![
                Disc {
                    centre: Vector2::zeros(),
                    radius: 0.0
                };
                nu * h
            ],
            sectors: vec![Sector::default(); nu * h],
            geos: vec![Geo::default(); nu * nt * h],
            info: vec![[0.0; 3]; nt * h],
            posts: vec![Sym4::default(); nt * h],
            post_ok: vec![false; nt * h],
        }
    }

    /// Contracts the box `[lo, hi]` (flat control layout) in place to the
    /// smallest box that holds every *unclamped* plan of it, one whose
    /// every speed update `V_k + a_k T` already lies within the speed
    /// limits; `false` if it holds none.
    ///
    /// A plan whose speed is clamped at some step flies the same path as
    /// the plan with that step's acceleration replaced by the effective
    /// one, `(V_{k+1} − V_k) / T`, which is in the control box (it lies
    /// between 0 and `a_k`, the speed `V_k` being within the limits: the
    /// initial speed by validation, every later one by the clamp): the
    /// minimum of `J` over the control box is attained at an unclamped
    /// plan, and a search may drop every clamped one. Step by step, with
    /// `[V⁻_k, V⁺_k]` the speeds the contracted box reaches, an unclamped
    /// plan has `(v_min − V⁺_k)/T ≤ a_k ≤ (v_max − V⁻_k)/T`; the limits are
    /// widened by `10⁻⁹ (1 + v_max)` against the rounding of the speeds.
    /// The last step's acceleration, which `J` ignores, is left as it is.
    pub fn contract_unclamped(&self, lo: &mut [f64], hi: &mut [f64]) -> bool {
        let (h, dt) = (self.h, self.dt);
        for (j, u) in self.uavs.iter().enumerate() {
            let lim = &u.limits;
            let m = 1e-9 * (1.0 + lim.speed_max);
            let (mut vlo, mut vhi) = (u.state.speed, u.state.speed);
            for k in 0..h.saturating_sub(1) {
                let i = (j * h + k) * 2;
                let top = (lim.speed_max + m - vlo) / dt;
                let bottom = (lim.speed_min - m - vhi) / dt;
                if top < hi[i] {
                    hi[i] = top;
                }
                if bottom > lo[i] {
                    lo[i] = bottom;
                }
                if !(lo[i] <= hi[i]) {
                    return false;
                }
                vlo = (vlo + lo[i] * dt).clamp(lim.speed_min, lim.speed_max);
                vhi = (vhi + hi[i] * dt).clamp(lim.speed_min, lim.speed_max);
            }
        }
        true
    }

    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) fn with_fault(mut self, fault: Fault) -> Self {
        self.fault = Some(fault);
        self
    }

    /// Horizon `H`.
    pub fn horizon(&self) -> usize {
        self.h
    }

    /// Number of per-step terms of a bound (`H · n_targets`).
    pub fn n_terms(&self) -> usize {
        self.h * self.targets.len()
    }

    /// The reachable discs of UAV `j` at steps `1..=H` (index `k − 1`) for
    /// the box `[lo, hi]` (flat control layout), margins included.
    pub fn discs(&mut self, j: usize, lo: &[f64], hi: &[f64]) -> &[Disc] {
        self.propagate(j, lo, hi);
        &self.discs[j * self.h..(j + 1) * self.h]
    }

    /// Interval propagation of UAV `j` into `self.discs`.
    fn propagate(&mut self, j: usize, lo: &[f64], hi: &[f64]) {
        let (h, dt, g) = (self.h, self.dt, self.g);
        let u = &self.uavs[j];
        let lim = &u.limits;
        let (mut vlo, mut vhi) = (u.state.speed, u.state.speed);
        let (mut tlo, mut thi) = (u.state.heading, u.state.heading);
        let mut c = Vector2::new(u.state.x, u.state.y);
        let mut r = 0.0f64;
        let point = self.fault == Some(Fault::PointDiscs);
        for k in 0..h {
            let i = (j * h + k) * 2;
            // Position at step k + 1 from speed and heading at step k.
            let th = 0.5 * (tlo + thi);
            let w = (0.5 * (thi - tlo)).min(std::f64::consts::PI);
            let (vh, dv) = (0.5 * (vlo + vhi), 0.5 * (vhi - vlo));
            let (sn, cs) = th.sin_cos();
            let (s_lo, c_lo) = tlo.sin_cos();
            let (s_hi, c_hi) = thi.sin_cos();
            self.sectors[j * h + k] = Sector {
                v_lo: vlo,
                v_hi: vhi,
                t_lo: tlo,
                t_hi: thi,
                u_lo: [c_lo, s_lo],
                u_hi: [c_hi, s_hi],
            };
            c += Vector2::new(cs, sn) * (vh * dt);
            r += dt * (dv + vh * 2.0 * (0.5 * w).sin());
            r += POSITION_MARGIN * (1.0 + c.norm() + r + vh * dt);
            self.discs[j * h + k] = Disc {
                centre: c,
                radius: if point { 0.0 } else { r },
            };
            // Speed and heading at step k + 1.
            let (tan_lo, tan_hi) = (lo[i + 1].tan(), hi[i + 1].tan());
            let inc_lo = if tan_lo >= 0.0 {
                tan_lo / vhi
            } else {
                tan_lo / vlo
            };
            let inc_hi = if tan_hi >= 0.0 {
                tan_hi / vlo
            } else {
                tan_hi / vhi
            };
            // Rounded outward by margins relative to the magnitudes of
            // the operands (module docs): a heading of 1e8 rad carries an
            // ulp of 1.5e-8 rad, whatever the position.
            let (d_lo, d_hi) = (g * dt * inc_lo, g * dt * inc_hi);
            let (t_lo, t_hi) = (tlo + d_lo, thi + d_hi);
            tlo = t_lo - HEADING_ROUNDING * (t_lo.abs() + tlo.abs() + d_lo.abs());
            thi = t_hi + HEADING_ROUNDING * (t_hi.abs() + thi.abs() + d_hi.abs());
            let (a_lo, a_hi) = (lo[i] * dt, hi[i] * dt);
            let v_lo = vlo + a_lo - SPEED_ROUNDING * (vlo.abs() + a_lo.abs());
            let v_hi = vhi + a_hi + SPEED_ROUNDING * (vhi.abs() + a_hi.abs());
            vlo = v_lo.clamp(lim.speed_min, lim.speed_max);
            vhi = v_hi.clamp(lim.speed_min, lim.speed_max);
        }
    }

    /// Lower bounds of `c(P_{i,k})` over the box `[lo, hi]`, written into
    /// `terms[(k − 1) n_t + i]`; returns their sum, scaled for rounding
    /// (module docs). Where `floor` is given (a parent's terms, valid for
    /// every sub-box), each term is the larger of the two.
    pub fn bound(
        &mut self,
        lo: &[f64],
        hi: &[f64],
        floor: Option<&[f64]>,
        terms: &mut [f64],
    ) -> f64 {
        let (h, nt) = (self.h, self.targets.len());
        debug_assert_eq!(terms.len(), h * nt);
        self.fill_info(lo, hi);
        self.recursion(floor, terms)
    }

    /// The fused information bounds `Σ_j U_{ij,k}` over the box for the
    /// shape `t` (one of those the bound tries: 1, 0.3, 0.1, 0.03, 0 for
    /// isotropic), packed, at `[(k − 1) n_t + i]` (before the margin).
    pub fn information(&mut self, lo: &[f64], hi: &[f64], t: f64) -> &[[f64; 3]] {
        self.fill_info(lo, hi);
        let nu = self.uavs.len();
        for (w, g) in self.info.iter_mut().zip(self.geos.chunks(nu)) {
            *w = fuse(g, t);
        }
        &self.info
    }

    fn fill_info(&mut self, lo: &[f64], hi: &[f64]) {
        let (h, nt, nu) = (self.h, self.targets.len(), self.uavs.len());
        for j in 0..nu {
            self.propagate(j, lo, hi);
        }
        let support = self.fault != Some(Fault::PointDiscs);
        for (j, u) in self.uavs.iter().enumerate() {
            let h2 = u.altitude * u.altitude;
            let p0 = Vector2::new(u.state.x, u.state.y);
            let sectors = &self.sectors[j * h..(j + 1) * h];
            let mut reach = 0.0;
            for k in 0..h {
                let d = self.discs[j * h + k];
                reach += self.dt * sectors[k].v_hi;
                for (i, t) in self.targets.iter().enumerate() {
                    let v = t.positions[k] - d.centre;
                    let mut g = disc_geo(&u.sensor, h2, v, d.radius);
                    if support && k > 0 && d.radius > 0.0 {
                        let margin = POSITION_MARGIN
                            * (1.0 + t.positions[k].norm() + p0.norm() + reach)
                            * (k + 1) as f64;
                        if let Some(c) = sector_geo(
                            &u.sensor,
                            h2,
                            &sectors[..=k],
                            self.dt,
                            p0,
                            t.positions[k],
                            v,
                            margin,
                        ) {
                            let (mc, mg) = (c.matrix(1.0), g.matrix(1.0));
                            if mc[0] + mc[2] < mg[0] + mg[2] {
                                g = c;
                            }
                        }
                    }
                    self.geos[(k * nt + i) * nu + j] = g;
                }
            }
        }
    }

    /// The upper bound `U ⪰ R⁻¹` (packed, margin included) of UAV `j`,
    /// target `i`, step `k + 1` over the box of the last bound, of the shape
    /// `t` (see [`Geo::matrix`]).
    pub(super) fn upper_information(&self, k: usize, i: usize, j: usize, t: f64) -> [f64; 3] {
        let nu = self.uavs.len();
        let nt = self.targets.len();
        let mut m = self.geos[(k * nt + i) * nu + j].matrix(t);
        let tr = m[0] + m[2];
        m[0] += INFO_MARGIN * tr;
        m[2] += INFO_MARGIN * tr;
        m
    }

    fn recursion(&mut self, floor: Option<&[f64]>, terms: &mut [f64]) -> f64 {
        let (h, nt) = (self.h, self.targets.len());
        let scale = match self.fault {
            Some(Fault::InfoScale(s)) => s,
            _ => 1.0,
        };
        for (i, t) in self.targets.iter().enumerate() {
            let mut p = t.p0;
            let mut ok = true;
            for k in 0..h {
                let idx = k * nt + i;
                let nu = self.uavs.len();
                let geos = &self.geos[idx * nu..(idx + 1) * nu];
                // Every shape gives a valid bound; the largest cost is kept.
                let mut best: Option<Sym4> = None;
                let mut val = 0.0f64;
                if ok {
                    for &shape in &SHAPES {
                        let mut w = fuse(geos, shape);
                        let tr = w[0] + w[2];
                        w[0] += INFO_MARGIN * tr;
                        w[2] += INFO_MARGIN * tr;
                        for x in &mut w {
                            *x *= scale;
                        }
                        if let Some(next) = rounded_step(&p, Some(&w), self.dt, &t.q, false) {
                            let c = next.cost(self.kind);
                            if c.is_finite() && (best.is_none() || c > val) {
                                best = Some(next);
                                val = c;
                            }
                        }
                    }
                }
                match best {
                    Some(next) => p = next,
                    None => {
                        ok = false;
                        val = 0.0;
                    }
                }
                self.posts[idx] = p;
                self.post_ok[idx] = ok;
                let val = if val.is_finite() { val.max(0.0) } else { 0.0 };
                terms[idx] = match floor {
                    Some(f) => val.max(f[idx]),
                    None => val,
                };
            }
        }
        let n = terms.len() as f64;
        terms.iter().sum::<f64>() * (1.0 - 4.0 * (n + 1.0) * EPS)
    }
}

/// Information bound over the Minkowski sum of the sectors (the exact
/// reachable set of the interval model, tighter than its disc): with `n`
/// the direction of `v` (disc centre → target) and `n⊥` its normal, every
/// position `z` has `n·(t − z) ≥ D = n·t − h(n)` and
/// `|n⊥·(t − z)| ≤ s = max(|n⊥·t − h(n⊥)|, |n⊥·t + h(−n⊥)|)`, `h` the
/// support function (a sum over the steps). So the distance is at least
/// `D` and the direction to the target lies within `atan(s / D)` of `n`.
/// `None` when `D ≤ 0` (the disc bound is used).
#[allow(clippy::too_many_arguments)]
fn sector_geo(
    sensor: &SensorParams,
    h2: f64,
    sectors: &[Sector],
    dt: f64,
    p0: Vector2<f64>,
    t: Vector2<f64>,
    v: Vector2<f64>,
    margin: f64,
) -> Option<Geo> {
    let norm = v.norm();
    if !(norm > 0.0) {
        return None;
    }
    let n = [v.x / norm, v.y / norm];
    let np = [-n[1], n[0]];
    let psi = n[1].atan2(n[0]);
    let psi_p = psi + std::f64::consts::FRAC_PI_2;
    let psi_m = psi - std::f64::consts::FRAC_PI_2;
    let (mut hn, mut hp, mut hm) = (0.0, 0.0, 0.0);
    for s in sectors {
        hn += s.support(n, psi);
        hp += s.support(np, psi_p);
        hm += s.support([-np[0], -np[1]], psi_m);
    }
    let dot = |a: [f64; 2], b: Vector2<f64>| a[0] * b.x + a[1] * b.y;
    let dpar = dot(n, t) - (dot(n, p0) + dt * hn) - margin;
    if !(dpar > 0.0) {
        return None;
    }
    let lo = dot(np, t) - (dot(np, p0) + dt * hp);
    let hi = dot(np, t) + (-dot(np, p0) + dt * hm);
    let sp = lo.abs().max(hi.abs()) + margin;
    let (a, b) = sensor.information_eigen_bounds(h2, dpar);
    Some(Geo {
        n,
        a,
        b,
        sin2: sp * sp / (dpar * dpar + sp * sp),
    })
}

/// `Σ_j U_j` of the shape `t`.
#[inline]
fn fuse(geos: &[Geo], t: f64) -> [f64; 3] {
    let mut w = [0.0; 3];
    for g in geos {
        let m = g.matrix(t);
        for (x, y) in w.iter_mut().zip(m) {
            *x += y;
        }
    }
    w
}

/// The bound's inputs over a disc of radius `r` whose centre lies at
/// offset `v` from the target (see [`info_bound`]).
fn disc_geo(sensor: &SensorParams, h2: f64, v: Vector2<f64>, r: f64) -> Geo {
    let dist2 = v.norm_squared();
    let dist = dist2.sqrt();
    let r = r + POSITION_MARGIN * (1.0 + dist);
    let dmin = (dist - r).max(0.0);
    let (a, b) = sensor.information_eigen_bounds(h2, dmin);
    let r2 = r * r;
    if r2 >= dist2 || !(dist > 0.0) {
        return Geo {
            n: [1.0, 0.0],
            a,
            b,
            sin2: 1.0,
        };
    }
    Geo {
        n: [v.x / dist, v.y / dist],
        a,
        b,
        sin2: r2 / dist2,
    }
}

/// One Kalman step `P̲' = Φ(P̲, W) − δ I` (module docs), or, with `upward`,
/// `P̄' = Φ(P̄, W) + δ I` with `R` made larger than `W⁻¹` (a step of an
/// upper bound, for a `W` below the information); `None` for `W` is the
/// prediction alone. `None` when the prior is not positive definite or a
/// value is non-finite (and, upwards, when `W` is too ill-conditioned to be
/// inverted safely: the caller then has no bound).
pub(super) fn rounded_step(
    p: &Sym4,
    w: Option<&[f64; 3]>,
    dt: f64,
    q: &Sym4,
    upward: bool,
) -> Option<Sym4> {
    let pp = p.predict(dt, q);
    let m = [pp.0[0], pp.0[4], pp.0[7], pp.0[9]]
        .iter()
        .fold(0.0f64, |a, &b| a.max(b));
    if !(pp.0[0] > 0.0 && pp.0[4] > 0.0 && pp.0[7] > 0.0 && pp.0[9] > 0.0 && m.is_finite()) {
        return None;
    }
    let sign = if upward { 1.0 } else { -1.0 };
    let Some(w) = w else {
        let delta = EPS * m * (256.0 + 16.0 * (1.0 + dt) * (1.0 + dt));
        let mut post = pp;
        for d in [0, 4, 7, 9] {
            post.0[d] += sign * delta;
        }
        return post.0.iter().all(|x| x.is_finite()).then_some(post);
    };
    // R = W⁻¹, made smaller (downward) or larger (upward) than the exact
    // inverse.
    let tr = w[0] + w[2];
    let det = w[0] * w[2] - w[1] * w[1];
    if !(tr > 0.0 && det > 0.0 && tr.is_finite()) {
        return None;
    }
    let kappa = tr * tr / det;
    let factor = 1.0 + sign * 64.0 * EPS * kappa * kappa;
    let r = if factor > 0.5 && factor < 1.5 && factor.is_finite() {
        let inv = factor / det;
        [w[2] * inv, -w[1] * inv, w[0] * inv]
    } else if !upward {
        let s = 1.0 / (tr * (1.0 + 1e-12));
        [s, 0.0, s]
    } else {
        return None;
    };
    let s00 = pp.0[0] + r[0];
    let s11 = pp.0[4] + r[2];
    let s01 = pp.0[1] + r[1];
    let sdet = s00 * s11 - s01 * s01;
    if !(sdet > 0.0) {
        return None;
    }
    let ks = (s00 + s11) * (s00 + s11) / sdet;
    let delta = EPS * m * (256.0 + 16.0 * (1.0 + dt) * (1.0 + dt) + 128.0 * ks * ks);
    let mut post = pp.update(Some(r));
    for d in [0, 4, 7, 9] {
        post.0[d] += sign * delta;
    }
    if post.0.iter().all(|x| x.is_finite()) && delta.is_finite() {
        Some(post)
    } else {
        None
    }
}

/// Upper bound (packed `(w00, w01, w11)`, Loewner order) of `R⁻¹` of a
/// sensor at altitude² `h2` over the UAV positions of a disc of radius `r`
/// whose centre lies at offset `v = p_target − centre`.
///
/// With `d̂` the direction UAV → target, `R⁻¹ = a (I − d̂d̂ᵀ) + b d̂d̂ᵀ`,
/// `a = 1/σ_c²`, `b = 1/λ_∥`, `λ_∥ = (σ_c² h² + σ_a² |d|²)/ρ²`. Both are
/// largest at the smallest distance `D⁻ = max(|v| − r, 0)` (for `b` when
/// `range_noise ≥ bearing_noise`; otherwise `λ_∥ ≥ σ_a²` is used). With
/// the cone half-angle `γ = asin(r / |v|) < π/4`, `G₀ = (a⁺ + b⁺)/2`,
/// `G₁ = (a⁺ − b⁺)/2` the bound is
/// `U = u₁ v̂v̂ᵀ + u₂ (I − v̂v̂ᵀ)`, `u₁,₂ = G₀ + |G₁| sin 2γ ∓ G₁ cos 2γ`; for
/// `γ ≥ π/4` it is `max(a⁺, b⁺) I`. The distance is lowered by
/// `10⁻⁹ (1 + |v|)` against rounding, and the result is not yet enlarged
/// by the information margin (see [`BoxBound::bound`]).
pub fn info_bound(sensor: &SensorParams, h2: f64, v: Vector2<f64>, r: f64) -> [f64; 3] {
    let g = disc_geo(sensor, h2, v, r);
    if g.sin2 >= 0.5 {
        g.matrix(0.0)
    } else {
        g.matrix(1.0)
    }
}
