//! A second-order-accurate lower bound of `J` over a box: the mean-value
//! form with a rigorous enclosure of the gradient.
//!
//! The bound of [`super::bound`] is first-order accurate: its error shrinks
//! in proportion to the width of the box, so near the optimum, where `J`
//! rises only quadratically, boxes must become very small before they are
//! pruned. This module adds, for the same box `X = [ℓ, υ]`,
//!
//! ```text
//! J(x) ≥ J(c) + Σ_i min { g_i (x_i − c_i) : g_i ∈ G_i, x_i ∈ [ℓ_i, υ_i] }
//! ```
//!
//! where `G ⊇ {∇J(ξ) : ξ ∈ X}` is an interval enclosure of the gradient over
//! the whole box (the mean-value theorem; where the speed clamp makes `J`
//! only Lipschitz, `G` encloses Clarke's generalised gradient, whose
//! derivative of the clamp at its kink is `[0, 1]`, and Lebourg's
//! mean-value theorem gives the same inequality). Its error is the width of
//! `G` times the width of the box: quadratic. The point `c` is Baumann's
//! centre (the one that maximises the bound for the given `G`): `ℓ_i` where
//! `G_i ≥ 0`, `υ_i` where `G_i ≤ 0`, and in between where `G_i` contains 0;
//! `J(c)` is bounded from below by [`BoxBound`] on the point box `{c}`.
//!
//! **The enclosure `G`** follows the adjoint of `J` (the derivation of
//! `objective`), with every factor enclosed over the box:
//!
//! * *kinematics*: forward-mode derivatives of the positions with respect
//!   to the controls, in outward-rounded interval arithmetic, the
//!   positions themselves intersected with the reachable discs;
//! * *covariances*: the posterior `P_k` lies between the Loewner bounds
//!   `P̲_k` (the recursion of [`BoxBound`] with the largest information)
//!   and `P̄_k` (the same recursion, rounded upwards, with a smallest
//!   information `L ⪯ R⁻¹` over each disc); `0 ⪯ P − P̲ ⪯ P̄ − P̲ =: D`
//!   gives `P_rc ∈ P̲_rc ± √(D_rr D_cc)`;
//! * *information*: each `R⁻¹` is the intersection of three enclosures —
//!   the sensor model evaluated on the interval offsets, its centred form
//!   `R⁻¹(d_c) + ∂R⁻¹/∂d (D − d_c)` about the box centre's offset, and the
//!   entries allowed by the Loewner bracket `L ⪯ R⁻¹ ⪯ U` (the upper bounds
//!   of [`BoxBound`] of every shape);
//! * *adjoint*: `∂J/∂W_k = −G P_k Λ_k P_k Gᵀ` with `Λ_H = C` (the weight of
//!   the cost) and `Λ_k = C + Fᵀ A_{k+1}ᵀ Λ_{k+1} A_{k+1} F`,
//!   `A = I − P Gᵀ W G`; each UAV's `R̄ = W_j (G P Λ P Gᵀ) W_j` goes through
//!   the sensor's derivative with respect to the ground offset.
//!
//! Where a value is not finite (a UAV that may pass over a target at
//! altitude 0, a covariance that is not positive definite) the bound is
//! `None` and the search keeps the first-order bound.
//!
//! Measured (docs/research/global-bound.md): the enclosure is one to two orders of
//! magnitude wider than the range of sampled gradients, because near the
//! optimum the gradient is a sum of large terms that nearly cancel and the
//! factors' widths add up. A centred form of the whole gradient
//! (`∇J(c) + H(X)(X − c)` with an interval Hessian from forward-mode
//! interval derivatives of this adjoint) was tried: 50× tighter on the
//! smallest boxes, but six times slower per box than it saved in boxes,
//! so it is not part of the search. The Taylor model of [`super::taylor`]
//! keeps those correlations and is tighter on every box but the smallest
//! ones at a speed kink; the search uses both (and this module's
//! monotonicity test).

// `!(x > y)` is meant: it is also true for NaN, which must take the safe
// branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Small dense matrix products read best with explicit indices.
#![allow(clippy::needless_range_loop)]

use super::bound::BoxBound;
use super::interval::Iv;
use crate::filter::Sym4;
use crate::problem::Problem;

const EPS: f64 = f64::EPSILON;

/// Relative enlargement of positions and distances against rounding (as
/// in [`super::bound`]).
const POSITION_MARGIN: f64 = 1e-9;

/// An interval enclosure of a symmetric 2×2 matrix, packed `(00, 01, 11)`.
type Iv3 = [Iv; 3];

/// A 4×4 interval matrix.
type M4 = [[Iv; 4]; 4];

/// Evaluator of the mean-value bound for one problem.
#[derive(Debug, Clone)]
pub struct SlopeBound {
    h: usize,
    nu: usize,
    nt: usize,
    dt: f64,
    g: f64,
    weight: [f64; 4],
    point: BoxBound,
    point_terms: Vec<f64>,
    /// A fault of the tests: every gradient enclosure is scaled by this
    /// factor (< 1: too narrow, so too high a bound).
    fault: Option<f64>,
    // --- workspace ---
    pos: Vec<[Iv; 2]>,
    /// Positions at the box's centre (thin intervals).
    cpos: Vec<[Iv; 2]>,
    dpos: Vec<[Iv; 2]>,
    djdp: Vec<[Iv; 2]>,
    grad: Vec<Iv>,
    centre: Vec<f64>,
}

/// The sensor's quantities over a set of ground offsets `d`
/// (UAV → target).
struct SensorIv {
    d: [Iv; 2],
    rho: Iv,
    /// `R⁻¹`.
    w: Iv3,
    /// `m = (σ_a² − σ_c²)/ρ²` of `R = σ_c² I + m d dᵀ`.
    m: Iv,
    /// `dσ_c²/dρ`.
    da: Iv,
    /// `dm/dρ`.
    dm: Iv,
}

impl SlopeBound {
    /// The evaluator of `problem`.
    pub fn new(problem: &Problem) -> Self {
        let h = problem.horizon;
        let nu = problem.uavs.len();
        let nt = problem.targets.len();
        let point = BoxBound::new(problem);
        let n = point.n_terms();
        Self {
            h,
            nu,
            nt,
            dt: problem.dt,
            g: problem.gravity,
            weight: problem.objective.weight(),
            point,
            point_terms: vec![0.0; n],
            fault: None,
            pos: vec![[Iv::ZERO; 2]; nu * h],
            cpos: vec![[Iv::ZERO; 2]; nu * h],
            dpos: vec![[Iv::ZERO; 2]; nu * h * 2 * h],
            djdp: vec![[Iv::ZERO; 2]; nu * h],
            grad: vec![Iv::ZERO; problem.dim()],
            centre: vec![0.0; problem.dim()],
        }
    }

    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) fn with_fault(mut self, scale: f64) -> Self {
        self.fault = Some(scale);
        self
    }

    /// The gradient enclosure of the box `[lo, hi]`; `bb` must have just
    /// bounded the same box ([`BoxBound::bound`]), whose reachable discs and
    /// lower posteriors it uses. `None` where a value is not finite.
    pub(crate) fn gradient(&mut self, bb: &BoxBound, lo: &[f64], hi: &[f64]) -> Option<&[Iv]> {
        let (h, nu, nt) = (self.h, self.nu, self.nt);
        for j in 0..nu {
            self.kinematics(bb, j, lo, hi, false);
        }
        for (c, (l, u)) in self.centre.iter_mut().zip(lo.iter().zip(hi)) {
            *c = 0.5 * (l + u);
        }
        let centre = std::mem::take(&mut self.centre);
        for j in 0..nu {
            self.kinematics(bb, j, &centre, &centre, true);
        }
        self.centre = centre;
        for v in &mut self.djdp {
            *v = [Iv::ZERO; 2];
        }
        let mut sensors: Vec<SensorIv> = Vec::with_capacity(nu);
        let mut lower: Vec<Option<[f64; 3]>> = Vec::with_capacity(nu);
        let mut enclosures: Vec<Iv3> = Vec::with_capacity(h);
        let mut pencl: Vec<M4> = Vec::with_capacity(h);
        let mut sens_all: Vec<SensorIv> = Vec::with_capacity(h * nu);
        for i in 0..nt {
            let t = &bb.targets[i];
            // Forward: P̄ and the enclosures of W and P at every step.
            enclosures.clear();
            pencl.clear();
            sens_all.clear();
            let mut pu = t.p0;
            for k in 0..h {
                sensors.clear();
                lower.clear();
                let tk = t.positions[k];
                for j in 0..nu {
                    let u = &bb.uavs[j];
                    let p = self.pos[j * h + k];
                    let d = [Iv::point(tk.x) - p[0], Iv::point(tk.y) - p[1]];
                    sensors.push(sensor_iv(&u.sensor, u.altitude, d));
                    let disc = bb.discs[j * h + k];
                    let l = lower_information(
                        &u.sensor,
                        u.altitude * u.altitude,
                        tk - disc.centre,
                        disc.radius,
                    );
                    // The centred form W(d_c) + ∂W/∂d (d − d_c).
                    {
                        let pc = self.cpos[j * h + k];
                        let dc = [Iv::point(tk.x) - pc[0], Iv::point(tk.y) - pc[1]];
                        let si = sensors.last_mut().expect("pushed");
                        let wc = centred_information(&u.sensor, u.altitude, si, dc);
                        si.w = meet3(si.w, wc);
                    }
                    // The Loewner bracket L ⪯ R⁻¹ ⪯ U bounds the entries too.
                    {
                        let lm = l.unwrap_or([0.0; 3]);
                        let si = sensors.last_mut().expect("pushed");
                        for &t in &super::bound::SHAPES {
                            let um = bb.upper_information(k, i, j, t);
                            si.w = meet3(si.w, bracket2(&lm, &um));
                        }
                    }
                    lower.push(l);
                }
                let mut w = [Iv::ZERO; 3];
                for s in &sensors {
                    for (a, b) in w.iter_mut().zip(&s.w) {
                        *a += *b;
                    }
                }
                let mut l = [0.0; 3];
                let mut any = false;
                for x in lower.iter().flatten() {
                    any = true;
                    for (a, b) in l.iter_mut().zip(x) {
                        *a += b;
                    }
                }
                pu = super::bound::rounded_step(&pu, any.then_some(&l), self.dt, &t.q, true)?;
                let pl = bb.posts[k * nt + i];
                if !bb.post_ok[k * nt + i] {
                    return None;
                }
                pencl.push(bracket(&pl, &pu)?);
                enclosures.push(w);
                sens_all.append(&mut sensors);
            }
            // Backward: Λ_k, then each UAV's share of ∂J/∂p_k.
            let c = diag(self.weight);
            let mut lam = c;
            for k in (0..h).rev() {
                let p = &pencl[k];
                // B = G P Λ P Gᵀ (2×2).
                let mut x = [[Iv::ZERO; 2]; 4];
                for (r, xr) in x.iter_mut().enumerate() {
                    for (n, xv) in xr.iter_mut().enumerate() {
                        let mut s = Iv::ZERO;
                        for q in 0..4 {
                            s += lam[r][q] * p[q][n];
                        }
                        *xv = s;
                    }
                }
                let mut b = [Iv::ZERO; 3];
                for (idx, (m, n)) in [(0, 0), (0, 1), (1, 1)].into_iter().enumerate() {
                    let mut s = Iv::ZERO;
                    for r in 0..4 {
                        s += p[r][m] * x[r][n];
                    }
                    b[idx] = s;
                }
                for j in 0..nu {
                    let s = &sens_all[k * nu + j];
                    let rbar = sandwich(&s.w, &b);
                    let gd = offset_gradient(s, &rbar);
                    let e = &mut self.djdp[j * h + k];
                    // d = target − p: ∂J/∂p = −∂J/∂d.
                    e[0] = e[0] - gd[0];
                    e[1] = e[1] - gd[1];
                }
                if k > 0 {
                    lam = adjoint_step(&c, &lam, p, &enclosures[k], self.dt);
                }
            }
        }
        // Chain rule through the kinematics.
        let nv = 2 * h;
        for j in 0..nu {
            for v in 0..nv {
                let mut s = Iv::ZERO;
                for k in 0..h {
                    let dp = self.dpos[(j * h + k) * nv + v];
                    let e = self.djdp[j * h + k];
                    s += e[0] * dp[0] + e[1] * dp[1];
                }
                if let Some(f) = self.fault {
                    let m = 0.5 * (s.lo + s.hi);
                    let r = 0.5 * (s.hi - s.lo) * f;
                    s = Iv::new(m - r, m + r);
                }
                self.grad[j * nv + v] = s;
            }
        }
        if self.grad.iter().all(|g| g.is_finite()) {
            Some(&self.grad)
        } else {
            None
        }
    }

    /// The mean-value lower bound of `J` over `[lo, hi]` (module docs);
    /// `bb` must have just bounded the same box. `None` where the gradient
    /// enclosure is not finite.
    pub fn bound(&mut self, bb: &BoxBound, lo: &[f64], hi: &[f64]) -> Option<f64> {
        self.gradient(bb, lo, hi)?;
        self.mean_value(lo, hi)
    }

    /// The mean-value bound of `[lo, hi]` from the enclosure of the last
    /// [`Self::gradient`] call (which must have been for the same box or a
    /// larger one).
    pub(crate) fn mean_value(&mut self, lo: &[f64], hi: &[f64]) -> Option<f64> {
        let mut rest = Iv::ZERO;
        for (i, g) in self.grad.iter().enumerate() {
            let (l, u) = (lo[i], hi[i]);
            let c = if !(u > l) || g.lo >= 0.0 {
                l
            } else if g.hi <= 0.0 {
                u
            } else {
                (g.hi * l - g.lo * u) / (g.hi - g.lo)
            };
            let c = if c.is_finite() { c.clamp(l, u) } else { l };
            self.centre[i] = c;
            let dl = Iv::point(l) - Iv::point(c);
            let du = Iv::point(u) - Iv::point(c);
            let delta = Iv::new(dl.lo, du.hi);
            let t = *g * delta;
            rest += Iv::point(t.lo);
        }
        let jc = self
            .point
            .bound(&self.centre, &self.centre, None, &mut self.point_terms);
        let lb = (Iv::point(jc) + rest).lo;
        lb.is_finite().then_some(lb)
    }

    /// The enclosure of the last [`Self::gradient`] call.
    pub(crate) fn last_gradient(&self) -> &[Iv] {
        &self.grad
    }

    /// Interval positions and their derivatives for UAV `j` (local control
    /// index `2k + v`, `v = 0` acceleration, `1` bank).
    fn kinematics(&mut self, bb: &BoxBound, j: usize, lo: &[f64], hi: &[f64], centre: bool) {
        let (h, dt) = (self.h, self.dt);
        let nv = 2 * h;
        let u = &bb.uavs[j];
        let lim = &u.limits;
        let t = Iv::point(dt);
        let gt = Iv::point(self.g) * t;
        let mut v = Iv::point(u.state.speed);
        let mut th = Iv::point(u.state.heading);
        let mut x = [Iv::point(u.state.x), Iv::point(u.state.y)];
        let mut dv = vec![Iv::ZERO; nv];
        let mut dth = vec![Iv::ZERO; nv];
        let mut dx = vec![[Iv::ZERO; 2]; nv];
        for k in 0..h {
            let (s, c) = th.sin_cos();
            let vt = v * t;
            x[0] += vt * c;
            x[1] += vt * s;
            let disc = bb.discs[j * h + k];
            for (a, xa) in x.iter_mut().enumerate() {
                let cen = Iv::point(disc.centre[a]);
                let r = Iv::point(disc.radius);
                *xa = xa.meet(Iv::new((cen - r).lo, (cen + r).hi));
            }
            // Only the controls of earlier steps act on this position.
            for q in 0..if centre { 0 } else { 2 * k } {
                let (a, b) = (dv[q], dth[q]);
                dx[q][0] += t * (c * a) - vt * (s * b);
                dx[q][1] += t * (s * a) + vt * (c * b);
            }
            if centre {
                self.cpos[j * h + k] = x;
            } else {
                self.pos[j * h + k] = x;
                for q in 0..nv {
                    self.dpos[(j * h + k) * nv + q] = dx[q];
                }
            }
            if k + 1 == h {
                break;
            }
            // Heading and speed at step k + 1.
            let ia = 2 * k;
            let ib = ia + 1;
            let (flat_a, flat_b) = ((j * h + k) * 2, (j * h + k) * 2 + 1);
            let tanp = Iv::new(lo[flat_b], hi[flat_b]).tan();
            let inv_v = v.recip();
            let rate = gt * inv_v;
            let ddv = -(gt * tanp * inv_v * inv_v);
            for q in 0..2 * k {
                dth[q] += ddv * dv[q];
            }
            dth[ib] = rate * (Iv::ONE + tanp.sqr());
            th += rate * tanp;
            let un = v.add_tight(Iv::new(lo[flat_a], hi[flat_a]).mul_tight_nonneg(dt));
            let slope = if un.lo > lim.speed_min && un.hi < lim.speed_max {
                Iv::ONE
            } else if un.lo > lim.speed_max || un.hi < lim.speed_min {
                Iv::ZERO
            } else {
                Iv::UNIT
            };
            for q in 0..2 * k {
                dv[q] = slope * dv[q];
            }
            dv[ia] = slope * t;
            v = un.clamp(lim.speed_min, lim.speed_max);
        }
    }
}

/// `diag(w)` as an interval matrix.
fn diag(w: [f64; 4]) -> M4 {
    let mut m = [[Iv::ZERO; 4]; 4];
    for (r, x) in w.into_iter().enumerate() {
        m[r][r] = Iv::point(x);
    }
    m
}

/// `Λ_k = C + Fᵀ Aᵀ Λ_{k+1} A F` with `A = I − P Gᵀ W G` (of step k + 1).
fn adjoint_step(c: &M4, lam: &M4, p: &M4, w: &Iv3, dt: f64) -> M4 {
    let wf = [[w[0], w[1]], [w[1], w[2]]];
    // A: columns 0, 1 are e_c − P[:, 0..2] W[:, c]; columns 2, 3 those of I.
    let mut a = [[Iv::ZERO; 4]; 4];
    for r in 0..4 {
        for c in 0..4 {
            a[r][c] = if r == c { Iv::ONE } else { Iv::ZERO };
        }
        for c in 0..2 {
            a[r][c] = a[r][c] - (p[r][0] * wf[0][c] + p[r][1] * wf[1][c]);
        }
    }
    // Y = Aᵀ Λ A (symmetric: the upper triangle, mirrored).
    let mut la = [[Iv::ZERO; 4]; 4];
    for r in 0..4 {
        for cc in 0..4 {
            let mut s = Iv::ZERO;
            for q in 0..4 {
                s += lam[r][q] * a[q][cc];
            }
            la[r][cc] = s;
        }
    }
    let mut y = [[Iv::ZERO; 4]; 4];
    for r in 0..4 {
        for cc in r..4 {
            let mut s = Iv::ZERO;
            for q in 0..4 {
                s += a[q][r] * la[q][cc];
            }
            y[r][cc] = s;
            y[cc][r] = s;
        }
    }
    // Fᵀ Y F, F = [[I, T I], [0, I]].
    let t = Iv::point(dt);
    let mut yf = y;
    for row in yf.iter_mut() {
        for cc in 2..4 {
            row[cc] += t * row[cc - 2];
        }
    }
    let mut out = yf;
    for r in 2..4 {
        for cc in 0..4 {
            out[r][cc] = yf[r][cc] + t * yf[r - 2][cc];
        }
    }
    for r in 0..4 {
        for cc in 0..4 {
            out[r][cc] += c[r][cc];
        }
    }
    // Symmetrise by intersection (both triangles enclose the same value).
    for r in 0..4 {
        for cc in r + 1..4 {
            let m = out[r][cc].meet(out[cc][r]);
            out[r][cc] = m;
            out[cc][r] = m;
        }
    }
    out
}

/// `W B W` for symmetric 2×2 enclosures (packed).
fn sandwich(w: &Iv3, b: &Iv3) -> Iv3 {
    let wf = [[w[0], w[1]], [w[1], w[2]]];
    let bf = [[b[0], b[1]], [b[1], b[2]]];
    let mut y = [[Iv::ZERO; 2]; 2];
    for r in 0..2 {
        for c in 0..2 {
            y[r][c] = bf[r][0] * wf[0][c] + bf[r][1] * wf[1][c];
        }
    }
    let e = |r: usize, c: usize| wf[r][0] * y[0][c] + wf[r][1] * y[1][c];
    [e(0, 0), e(0, 1).meet(e(1, 0)), e(1, 1)]
}

/// The centred form of `R⁻¹` over the offsets of `s` (whose `w` encloses
/// `R⁻¹` over them): `R⁻¹(d_c) + Σ_a ∂R⁻¹/∂d_a (D) (d_a − d_{c,a})`, with
/// `∂R⁻¹/∂d_a = −R⁻¹ (∂R/∂d_a) R⁻¹` and
/// `∂R/∂d_a = (σ_c²′ I + m′ d dᵀ) d_a/ρ + m (e_a dᵀ + d e_aᵀ)`. Its width
/// is the product of two first-order widths.
fn centred_information(
    sensor: &crate::model::SensorParams,
    altitude: f64,
    s: &SensorIv,
    dc: [Iv; 2],
) -> Iv3 {
    let c = sensor_iv(sensor, altitude, dc);
    let d = s.d;
    let inv_rho = s.rho.recip();
    let mut out = c.w;
    for a in 0..2 {
        let q = d[a] * inv_rho;
        // ∂R/∂d_a, packed.
        let mut dr = [
            (s.da + s.dm * d[0].sqr()) * q,
            (s.dm * d[0] * d[1]) * q,
            (s.da + s.dm * d[1].sqr()) * q,
        ];
        if a == 0 {
            dr[0] += Iv::point(2.0) * s.m * d[0];
            dr[1] += s.m * d[1];
        } else {
            dr[1] += s.m * d[0];
            dr[2] += Iv::point(2.0) * s.m * d[1];
        }
        let dw = sandwich(&s.w, &dr);
        let delta = d[a] - dc[a];
        for (o, x) in out.iter_mut().zip(dw) {
            *o = *o - x * delta;
        }
    }
    out
}

/// Entrywise meet of two enclosures of the same symmetric 2×2 matrix.
fn meet3(a: Iv3, b: Iv3) -> Iv3 {
    [a[0].meet(b[0]), a[1].meet(b[1]), a[2].meet(b[2])]
}

/// Entrywise enclosure of every symmetric 2×2 `W` with `L ⪯ W ⪯ U`
/// (packed): `W − L` is positive semidefinite and below `U − L`, so its
/// diagonal lies in `[0, (U − L)_rr]` and its off-diagonal entry within
/// `±√((U − L)_00 (U − L)_11)`.
fn bracket2(l: &[f64; 3], u: &[f64; 3]) -> Iv3 {
    let d0 = (Iv::point(u[0]) - Iv::point(l[0])).hi.max(0.0);
    let d1 = (Iv::point(u[2]) - Iv::point(l[2])).hi.max(0.0);
    let s = (Iv::point(d0) * Iv::point(d1)).sqrt().hi;
    let off = |c: f64| {
        let lo = Iv::point(c) - Iv::point(s);
        let hi = Iv::point(c) + Iv::point(s);
        Iv::new(lo.lo, hi.hi)
    };
    [
        Iv::new(l[0].min(u[0]), l[0].max(u[0])),
        off(l[1]).meet(off(u[1])),
        Iv::new(l[2].min(u[2]), l[2].max(u[2])),
    ]
}

/// Entrywise enclosure of every symmetric `P` with `P̲ ⪯ P ⪯ P̄`.
fn bracket(pl: &Sym4, pu: &Sym4) -> Option<M4> {
    let mut d = [0.0; 4];
    for r in 0..4 {
        let x = (Iv::point(pu.get(r, r)) - Iv::point(pl.get(r, r))).hi;
        d[r] = x.max(0.0);
    }
    let mut m = [[Iv::ZERO; 4]; 4];
    for r in 0..4 {
        for c in 0..4 {
            m[r][c] = if r == c {
                let (a, b) = (pl.get(r, r), pu.get(r, r));
                Iv::new(a.min(b), a.max(b))
            } else {
                let s = (Iv::point(d[r]) * Iv::point(d[c])).sqrt().hi;
                let lo = Iv::point(pl.get(r, c)) - Iv::point(s);
                let hi = Iv::point(pl.get(r, c)) + Iv::point(s);
                let a = Iv::new(lo.lo, hi.hi);
                let lo = Iv::point(pu.get(r, c)) - Iv::point(s);
                let hi = Iv::point(pu.get(r, c)) + Iv::point(s);
                a.meet(Iv::new(lo.lo, hi.hi))
            };
            if !m[r][c].is_finite() {
                return None;
            }
        }
    }
    Some(m)
}

/// The sensor model (spec §2) over a box of ground offsets `d`.
fn sensor_iv(s: &crate::model::SensorParams, altitude: f64, d: [Iv; 2]) -> SensorIv {
    let (rn, bn, f) = (
        Iv::point(s.range_noise),
        Iv::point(s.bearing_noise),
        Iv::point(s.floor),
    );
    let h2 = Iv::point(altitude) * Iv::point(altitude);
    let dd = d[0].sqr() + d[1].sqr();
    let rho2 = dd + h2;
    let rho = rho2.sqrt();
    let sc = f + bn * rho;
    let a = sc.sqr();
    // m = (σ_a² − σ_c²)/ρ² = (rn − bn)(2 f / ρ + rn + bn).
    let two_f = f * Iv::point(2.0);
    let inv_rho = rho.recip();
    let m = (rn - bn) * (two_f * inv_rho + rn + bn);
    let dm = -((rn - bn) * two_f * inv_rho.sqr());
    let da = Iv::point(2.0) * sc * bn;
    // R⁻¹ = (I − c d dᵀ)/a, c = m / (a + m |d|²).
    let inv_a = a.recip();
    let cc = m.div(a + m * dd);
    let w = [
        (Iv::ONE - cc * d[0].sqr()) * inv_a,
        -(cc * d[0] * d[1]) * inv_a,
        (Iv::ONE - cc * d[1].sqr()) * inv_a,
    ];
    SensorIv {
        d,
        rho,
        w,
        m,
        da,
        dm,
    }
}

/// `∂J/∂d = (tr(R̄) a′ + dᵀR̄d m′) d/ρ + 2 m R̄ d` (the derivation of
/// [`crate::model::SensorParams::covariance_adjoint`]).
fn offset_gradient(e: &SensorIv, rbar: &Iv3) -> [Iv; 2] {
    let d = e.d;
    let rd = [
        rbar[0] * d[0] + rbar[1] * d[1],
        rbar[1] * d[0] + rbar[2] * d[1],
    ];
    let drd = rbar[0] * d[0].sqr() + Iv::point(2.0) * rbar[1] * d[0] * d[1] + rbar[2] * d[1].sqr();
    let s = ((rbar[0] + rbar[2]) * e.da + drd * e.dm).div(e.rho);
    let two_m = Iv::point(2.0) * e.m;
    [d[0] * s + two_m * rd[0], d[1] * s + two_m * rd[1]]
}

/// A lower bound `L ⪯ R⁻¹` (packed) over the disc of radius `r` whose
/// centre lies at offset `v` (centre → target), or `None` (no information
/// is the trivial bound). With `a⁻, b⁻` the eigenvalues of `R⁻¹` across and
/// along the line of sight at the largest distance `|v| + r` (both
/// decrease with the distance; for `range_noise < bearing_noise` the
/// smaller `1/σ_c²` is used along it), every `R⁻¹` is at least
/// `M(ψ) = a⁻ (I − d̂d̂ᵀ) + b⁻ d̂d̂ᵀ` with `ψ ∈ [−γ, γ]` the angle of `d̂`
/// to `v̂`, `sin γ = r / |v|`. In the frame `(v̂, v̂⊥)`, with
/// `Δ = a⁻ − b⁻`, `e = (|Δ|/2) sin 2γ`, `b′ = b⁻ + min(Δ, 0) sin²γ`,
/// `a′ = a⁻ − max(Δ, 0) sin²γ` and `t = √(b′/a′)`, the matrix
/// `diag(b′ − t e, a′ − e/t)` is below every `M(ψ)` (the differences have
/// diagonals `≥ t e`, `≥ e/t` and off-diagonal `≤ e`); when that is not
/// positive definite, `min(a⁻, b⁻) I` is. Lowered by `10⁻¹² tr` against
/// rounding.
fn lower_information(
    s: &crate::model::SensorParams,
    h2: f64,
    v: nalgebra::Vector2<f64>,
    r: f64,
) -> Option<[f64; 3]> {
    let dist = v.norm();
    let r = r + POSITION_MARGIN * (1.0 + dist);
    let dmax = (dist + r) * (1.0 + 4.0 * EPS) + POSITION_MARGIN * (1.0 + dist);
    let (a, b) = s.information_eigen_lower_bounds(h2, dmax);
    let shrink = |m: [f64; 3]| -> Option<[f64; 3]> {
        let tr = m[0] + m[2];
        let e = 1e-12 * tr;
        let out = [m[0] - e, m[1], m[2] - e];
        (out[0] > 0.0 && out[2] > 0.0 && out[0] * out[2] - out[1] * out[1] > 0.0 && tr.is_finite())
            .then_some(out)
    };
    let iso = |x: f64| shrink([x, 0.0, x]);
    if !(dist > 0.0) || !(r < 0.7 * dist) {
        return iso(a.min(b));
    }
    let sin2 = (r / dist) * (r / dist);
    let delta = a - b;
    let e = delta.abs() * (sin2 * (1.0 - sin2)).sqrt();
    let bp = b + delta.min(0.0) * sin2;
    let ap = a - delta.max(0.0) * sin2;
    if !(ap > 0.0 && bp > 0.0 && e * e < 0.25 * ap * bp) {
        return iso(a.min(b));
    }
    let t = (bp / ap).sqrt();
    let l_along = bp - t * e;
    let l_across = ap - e / t;
    let n = [v.x / dist, v.y / dist];
    let du = l_along - l_across;
    shrink([
        l_across + du * n[0] * n[0],
        du * n[0] * n[1],
        l_across + du * n[1] * n[1],
    ])
}

impl SlopeBound {
    /// The gradient enclosure of the box `[lo, hi]` as `(lo, hi)` pairs
    /// (NaN where it is not finite); `bb` must have just bounded the box.
    /// For diagnostics (`docs/research/probes/slope_probe.rs`).
    pub fn gradient_enclosure(&mut self, bb: &BoxBound, lo: &[f64], hi: &[f64]) -> Vec<(f64, f64)> {
        match self.gradient(bb, lo, hi) {
            Some(g) => g.iter().map(|x| (x.lo, x.hi)).collect(),
            None => vec![(f64::NAN, f64::NAN); lo.len()],
        }
    }
}
