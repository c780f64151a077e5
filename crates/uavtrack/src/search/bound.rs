//! Admissible lower bounds on the cost still to come below a node.
//!
//! **Monotonicity.** The covariance step
//! `Φ(P, W) = ((F P Fᵀ + Q)⁻¹ + Gᵀ W G)⁻¹` is monotone (Loewner order):
//! larger `P` gives a larger result, more information `W` a smaller one.
//! If `W ⪯ ι I` and `P ⪰ P̲`, then `Φ(P, W) ⪰ Φ(P̲, ι I)`, and the costs
//! `tr` and `tr(G · Gᵀ)` are monotone too. So any upper bound `ι` on the
//! information of every reachable measurement bounds every later
//! covariance — hence the rest of the objective — from below.
//!
//! **Information bound.** With `d̂` the ground direction UAV → target,
//! `R⁻¹ = a (I − d̂d̂ᵀ) + b d̂d̂ᵀ` with `a = 1/σ_c²` (across the line of
//! sight) and `b = 1/λ_∥`, `λ_∥ = (σ_c² h² + σ_a² |d|²)/ρ²` (along it).
//! Both grow as the UAV gets closer (`σ_a, σ_c` increase with the slant
//! range `ρ`, and `λ_∥` with `|d|` when `range_noise ≥ bearing_noise`;
//! otherwise `λ_∥ ≥ σ_a²`), so over a reachable set at ground distance at
//! least `D⁻` they are at most `a⁺, b⁺` evaluated there, and
//! `R⁻¹ ⪯ a⁺ (I − d̂d̂ᵀ) + b⁺ d̂d̂ᵀ`. When the set is a disc of radius `r`
//! seen from the target at distance `D > r`, the direction `d̂` lies in a
//! cone of half-angle `γ = asin(r / D)` around the direction `d̂₀` to the
//! disc's centre. With `G₀ = (a⁺ + b⁺)/2`, `G₁ = (a⁺ − b⁺)/2`, every such
//! matrix is dominated by
//!
//! ```text
//! U = u₁ d̂₀d̂₀ᵀ + u₂ (I − d̂₀d̂₀ᵀ),   u₁,₂ = G₀ + |G₁| sin 2γ ∓ G₁ cos 2γ
//! ```
//!
//! (for `γ < π/4`; writing `xᵀ R⁻¹ x = G₀ − G₁ cos 2(χ − ψ)` for unit `x`
//! at angle `χ` and `d̂` at angle `ψ`, `xᵀ U x − xᵀ R⁻¹ x =
//! |G₁| sin 2γ + Re[(G₁ e^{iβ} − G₁ cos 2γ) e^{iφ}] ≥ 0` for every
//! `|β| ≤ 2γ`); for `γ ≥ π/4`, or a disc containing the target, by the
//! isotropic `max(a⁺, b⁺) I`. At `γ = 0` the bound is exact. The fused
//! information of all UAVs is at most `Σ_j U_j`.
//!
//! **Reachable set.** From a UAV state `s_e` (depth `e`) the position at
//! step `e + 1` is known; later speeds lie in intervals
//! `[V⁻_m, V⁺_m]` (the extreme acceleration levels, clamped) and headings in
//! `θ_e + [L_m, U_m]` (the extreme bank levels over the extreme speeds). The
//! position at step `k` then lies in the disc of centre
//! `c_k = p_{e+1} + Σ_{m=e+1}^{k−1} V̂_m T u(θ_e + μ_m)` and radius
//! `r_k = Σ T (ΔV_m + V̂_m · 2 sin(min(w_m, π)/2))`, where `V̂, ΔV` are the
//! mid-point and half-width of the speed interval, `μ, w` those of the
//! heading interval and `u(θ) = (cos θ, sin θ)`:
//! `|V u(θ) − V̂ u(θ̂)| ≤ |V − V̂| + V̂ |u(θ) − u(θ̂)|`. The distance to a
//! target's nominal position is at least `|p − c_k| − r_k`.
//!
//! **Occlusion.** A blocked pair adds no information, so the bound above,
//! which assumes every pair sees, stays admissible with occluders. Where
//! the whole reachable disc of a UAV lies in an occluder's shadow seen
//! from a target ([`crate::model::Physics::shadowed`]) its bound is no
//! information at all.
//!
//! **Footprints and detection (spec §10).** A covering sensor adds
//! `Pd R⁻¹ ⪯ Pd U` and another nothing, so `Pd U` bounds every reachable
//! measurement (`U` itself when `Pd = 1`). A footprint only removes
//! information; the bound is no information at all where no reachable
//! state can cover the target:
//!
//! * *range*: the whole disc lies beyond `max_range` of the target
//!   (`|v| − r > max_range`, `v` the offset centre → target);
//! * *sector*: the heading at step `k` lies in `θ_e + [L_k, U_k]` (the
//!   interval above, one turn further), so the footprint's axis lies within
//!   `w = (U_k − L_k)/2` of `α = θ_e + (L_k + U_k)/2 + fov_center`: every
//!   covering state sees the target in a direction `d̂` (UAV → target) of
//!   the arc `A = α ± (w + fov/2)`. The directions from the disc lie in the
//!   cone `ψ ± γ` (`ψ = arg v`, `γ = asin(r / |v|)`, `|v| > r`), so by the
//!   triangle inequality on the circle a covering state needs
//!   `|wrap(ψ − α)| ≤ γ + w + fov/2`; when that fails (and
//!   `γ + w + fov/2 < π`) no reachable state covers (`sector_cover`).
//!
//!   Otherwise, when `A` is narrower than `π`, the covering positions lie
//!   in the disc cut by the convex wedge `K = p_target − cone(A)` drawn
//!   back from the target, and the bound uses that set (`Cover`): the
//!   directions of `d̂` lie in the arc `A ∩ (ψ ± γ)`, and the ground
//!   distance is at least `|v| − r` when `ψ ∈ A`, else the entry distance
//!   of the edge ray of `K` nearest to `ψ` (at angle `β` from `ψ`):
//!   `t = |v| cos β − √(r² − |v|² sin² β)`. (Over the convex set
//!   `disc ∩ K` the distance to the apex is least at the disc's nearest
//!   point when that lies in `K`, else on an edge ray, where the entry
//!   point is nearest and the entry distance grows with the ray's angle
//!   from `ψ`.) `U` is then built from `a⁺, b⁺` at that distance and the
//!   cone of that arc (`cone_info_bound`; isotropic for a half-width of
//!   `π/4` or more): both only shrink the set the bound ranges over, so
//!   it stays admissible; its distance is never smaller and its arc never
//!   wider than the disc's (the matrix itself need not lie below the
//!   disc's in the Loewner order: the arcs have different centres). A target
//!   inside the disc keeps the disc's bound (distance 0, isotropic). The
//!   exact searches use this cover; the beam ([`super::beam`]), which
//!   ranks nodes by cost plus bound, keeps the disc's bound
//!   (`sector_may_cover` and `info_bound`), so its plans are those it
//!   returned before the cover.
//!
//!   A finer split of the reachable set (the heading of step `k` cut into
//!   sub-intervals, each bounding the earlier headings from behind, so
//!   that each part has a smaller disc and a narrower wedge) was measured
//!   and left out: on `paper` H = 10 with a side-looking 60° sector it
//!   saves up to 43 % of the expansions (241 → 180 with 2 parts, 137 with
//!   8) but costs more time than it saves (2.3 → 2.5 and 5.3 ms in one
//!   series), and saves nothing on the `camera` and `team` cases
//!   (`bench/notes/bound26.md`).
//!
//! **Blind subtrees.** Where every information bound below a node is
//! "no information" (no reachable state of any UAV covers or sees any
//! target), no leaf below takes a measurement and all share one `J`: the
//! predictions alone. Branch-and-bound then offers the first leaf below
//! (actions 0) with that `J`, computed with the arithmetic of the
//! expansion (`ActionTree::blind_objective`), instead of expanding the
//! subtree (only with a limited sensor and without constraints, whose
//! feasibility would tell the leaves apart).
//!
//! Without a sector the tree keeps the look-ahead and the bounds start at
//! step `e + 2`; with one a node at depth `e` carries `P_e`, and the bound
//! of step `e + 1` is that of the known position `p_{e+1}` (a disc of
//! radius 0) with the heading interval of one turn.

use super::tree::{ActionTree, Sym4};
use crate::model::sensor::inverse_sym2;
use crate::model::{SensorParams, UavState};
use nalgebra::Vector2;

/// Safety margin subtracted from every distance bound (m): the positions
/// of the tree are computed in floating point.
const DISTANCE_MARGIN: f64 = 1e-9;

/// Safety margin (rad) added to the angular test of a sector footprint: the
/// headings of the tree are computed in floating point.
const ANGLE_MARGIN: f64 = 1e-9;

/// The information bound of a pair no reachable position sees (and the
/// fused bound when no UAV does): no update.
pub(crate) const NO_INFORMATION: [f64; 3] = [0.0; 3];

/// Relative margin of every bound test: a node is pruned only when its
/// bound exceeds the incumbent by more than this (so rounding can never
/// discard an optimal leaf).
pub(crate) const PRUNE_MARGIN: f64 = 1e-12;

impl ActionTree {
    /// Information bounds of UAV `j` in state `s` at depth `e` (its
    /// position at step `e + 1` is `next`): writes the packed bound `U_{ij}(k)`
    /// for `k = e + 1 + lead ..= H` into `out[(k − e − 1 − lead) · n_target + i]`
    /// ([`ActionTree::lead`]). With `wedge`, a sector's bound is that of its
    /// wedge cover, else that of the whole disc (module docs).
    pub(crate) fn info_bounds(
        &self,
        j: usize,
        s: &UavState,
        next: Vector2<f64>,
        e: usize,
        wedge: bool,
        out: &mut [[f64; 3]],
    ) {
        let (h, dt, nt) = (self.h, self.dt, self.targets.len());
        let u = &self.uavs[j];
        let lim = &u.limits;
        let (amin, amax) = self.accel_range;
        let (tlo, thi) = self.turn_range;
        let sensor = &u.sensor;
        let h2 = u.altitude * u.altitude;
        let (mut lo, mut hi) = (s.speed, s.speed);
        let (mut l, mut up) = (0.0f64, 0.0f64);
        let mut c = next;
        let mut r = 0.0f64;
        let occluded = self.physics.has_occluders();
        // Heading offsets one turn after the interval `(l, up)` at speeds
        // `[lo, hi]` (the heading interval of the next step).
        let turned = |l: f64, up: f64, lo: f64, hi: f64| {
            (
                l + tlo / if tlo >= 0.0 { hi } else { lo },
                up + thi / if thi >= 0.0 { lo } else { hi },
            )
        };
        let limited = sensor.is_limited();
        if !self.lookahead && e < h {
            // Step e + 1: the known position, the heading after one turn.
            let (hl, hu) = turned(l, up, lo, hi);
            let rr = DISTANCE_MARGIN * (1.0 + c.norm());
            let row = &mut out[..nt];
            for (i, t) in self.targets.iter().enumerate() {
                let tp = t.positions[e];
                row[i] = self.pair_bound(j, h2, tp, c, rr, (s.heading + hl, s.heading + hu), wedge);
            }
        }
        let first = e + 1 + self.lead();
        for m in (e + 1)..h {
            // Intervals of heading offset and speed at step m.
            (l, up) = turned(l, up, lo, hi);
            lo = lim.speed_after(lo, amin, dt).0;
            hi = lim.speed_after(hi, amax, dt).0;
            let (sn, cs) = (s.heading + 0.5 * (l + up)).sin_cos();
            let w = (0.5 * (up - l)).min(std::f64::consts::PI);
            let (vh, dv) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            // The centre moves with the displacement of the mid-point speed
            // and heading (the one position update of the physics).
            c += self.physics.displacement(vh, sn, cs);
            r += dt * (dv + vh * 2.0 * (0.5 * w).sin());
            let k = m + 1;
            let rr = r + DISTANCE_MARGIN * (1.0 + c.norm());
            let row = &mut out[(k - first) * nt..(k - first + 1) * nt];
            if limited {
                // The heading at step k: one more turn.
                let (hl, hu) = turned(l, up, lo, hi);
                let headings = (s.heading + hl, s.heading + hu);
                for (i, t) in self.targets.iter().enumerate() {
                    row[i] = self.pair_bound(j, h2, t.positions[k - 1], c, rr, headings, wedge);
                }
                continue;
            }
            for (i, t) in self.targets.iter().enumerate() {
                let tp = t.positions[k - 1];
                // A reachable disc wholly in an occluder's shadow gets no
                // information at all (`Physics::shadowed`).
                row[i] = if occluded && self.physics.shadowed(c, rr, tp) {
                    NO_INFORMATION
                } else {
                    info_bound(sensor, h2, tp - c, rr)
                };
            }
        }
    }

    /// Information bound of UAV `j` (with a footprint or `Pd < 1`, or at
    /// step `e + 1` of a sector tree) over the positions of the disc of
    /// centre `c` and radius `rr` (margins included) and the headings in
    /// `headings` (rad, absolute), for a target at `tp`: no information
    /// where the disc lies in an occluder's shadow, beyond `max_range` or
    /// where no heading's sector can hold the target (see the module docs),
    /// else `Pd U` (with `wedge` and a sector: `U` of the wedge cover,
    /// [`sector_cover`]).
    #[inline]
    #[allow(clippy::too_many_arguments)] // hot internal kernel; a struct would only add copies
    fn pair_bound(
        &self,
        j: usize,
        h2: f64,
        tp: Vector2<f64>,
        c: Vector2<f64>,
        rr: f64,
        headings: (f64, f64),
        wedge: bool,
    ) -> [f64; 3] {
        let sensor = &self.uavs[j].sensor;
        let fp = &sensor.footprint;
        let v = tp - c;
        if self.physics.has_occluders() && self.physics.shadowed(c, rr, tp) {
            return NO_INFORMATION;
        }
        if fp.max_range < f64::INFINITY && v.norm() - rr > fp.max_range * (1.0 + 1e-12) {
            return NO_INFORMATION;
        }
        let w = if fp.has_sector() && !wedge {
            if !sector_may_cover(fp, v, rr, headings) {
                return NO_INFORMATION;
            }
            info_bound(sensor, h2, v, rr)
        } else if fp.has_sector() {
            let Some(cover) = sector_cover(fp, v, rr, headings) else {
                return NO_INFORMATION;
            };
            if cover.dmin > fp.max_range * (1.0 + 1e-12) {
                return NO_INFORMATION;
            }
            if cover.cut {
                cone_info_bound(sensor, h2, &cover)
            } else {
                info_bound(sensor, h2, v, rr)
            }
        } else {
            info_bound(sensor, h2, v, rr)
        };
        let pd = sensor.detection_probability;
        if pd < 1.0 { w.map(|x| x * pd) } else { w }
    }

    /// Lower bound of `J` over the leaves below a node at depth `e` with
    /// cost `g` and posteriors `posts` (`P_{e+lead}`), given the
    /// information bounds `info(k, i)` of target `i` at step `k`
    /// (`k = e + 1 + lead ..= H`).
    ///
    /// Per step and target the larger of the node's own bound `c(P̲_k)` and
    /// the root's `root.step` is used (both are lower bounds of `c(P_k)`
    /// for every leaf below). The evaluation stops as soon as the partial
    /// sum plus the root's bound of the remaining steps exceeds `thr`; the
    /// returned value is then still a valid lower bound (`> thr`).
    #[inline]
    #[allow(clippy::too_many_arguments)] // hot internal kernel; a struct would only add copies
    pub(crate) fn bound_below(
        &self,
        e: usize,
        g: f64,
        posts: &[Sym4],
        info: impl Fn(usize, usize) -> [f64; 3],
        root: &RootBound,
        thr: f64,
        scratch: &mut [Sym4],
    ) -> f64 {
        let nt = self.targets.len();
        scratch[..nt].copy_from_slice(&posts[..nt]);
        let mut lb = g;
        for k in (e + 1 + self.lead())..=self.h {
            for (i, t) in self.targets.iter().enumerate() {
                let w = info(k, i);
                let p = scratch[i]
                    .predict(self.dt, &t.q)
                    .update((w != NO_INFORMATION).then(|| inverse_sym2(w)));
                lb += p.cost(self.kind).max(root.step[k * nt + i]);
                scratch[i] = p;
            }
            let with_tail = lb + root.tail[k + 1];
            if with_tail > thr {
                return with_tail;
            }
        }
        lb
    }
}

/// Upper bound (packed, Loewner order) of `R⁻¹` of a sensor at altitude²
/// `h2` over UAV positions in a disc of radius `r` whose centre is at
/// offset `v` from the target (`v = p_target − centre`).
#[inline]
pub(crate) fn info_bound(sensor: &SensorParams, h2: f64, v: Vector2<f64>, r: f64) -> [f64; 3] {
    let dist2 = v.norm_squared();
    let dist = dist2.sqrt();
    let dmin = (dist - r).max(0.0);
    let (a, b) = sensor.information_eigen_bounds(h2, dmin);
    // Cone of directions: sin γ = r / D; γ < π/4 ⇔ 2 r² < D².
    let r2 = r * r;
    if 2.0 * r2 >= dist2 {
        let m = a.max(b);
        return [m, 0.0, m];
    }
    let sin_g2 = r2 / dist2;
    let s2 = 2.0 * (sin_g2 * (1.0 - sin_g2)).sqrt();
    let c2 = 1.0 - 2.0 * sin_g2;
    let (g0, g1) = (0.5 * (a + b), 0.5 * (a - b));
    let h0 = g0 + g1.abs() * s2;
    let h1 = -g1 * c2;
    let (u1, u2) = (h0 + h1, h0 - h1);
    let (dx, dy) = (v.x / dist, v.y / dist);
    let du = u1 - u2;
    [u2 + du * dx * dx, du * dx * dy, u2 + du * dy * dy]
}

/// Whether a sector footprint `fp` on a UAV somewhere in the disc of
/// radius `r` whose centre is at offset `v` from the target
/// (`v = p_target − centre`), with a heading in `headings` (rad), may cover
/// the target (module docs: `false` only when no such state does).
// `!(x > y)` is meant: a NaN must take the safe branch (may cover).
#[allow(clippy::neg_cmp_op_on_partial_ord)]
#[inline]
pub(crate) fn sector_may_cover(
    fp: &crate::model::sensor::Footprint,
    v: Vector2<f64>,
    r: f64,
    headings: (f64, f64),
) -> bool {
    use std::f64::consts::{PI, TAU};
    let dist = v.norm();
    if !(dist > r) {
        return true;
    }
    let gamma = (r / dist).asin();
    let slack = 0.5 * (headings.1 - headings.0) + gamma + 0.5 * fp.fov + ANGLE_MARGIN;
    if !(slack < PI) {
        return true;
    }
    let axis = 0.5 * (headings.0 + headings.1) + fp.fov_center;
    let mut diff = (v.y.atan2(v.x) - axis).rem_euclid(TAU);
    if diff > PI {
        diff = TAU - diff;
    }
    !(diff > slack)
}

/// Where a sector sensor may cover a target from a set of states: a lower
/// bound `dmin` of the ground distance of every covering state and an arc
/// holding the direction UAV → target of every covering state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Cover {
    /// Lower bound of `|d|` (m).
    pub dmin: f64,
    /// `(centre, half-width)` of the arc of directions of `d` (rad); `None`:
    /// any direction.
    pub arc: Option<(f64, f64)>,
    /// Whether the wedge cuts the disc (a larger `dmin` or a narrower arc
    /// than the disc's own); when not, the disc's bound [`info_bound`]
    /// applies as it is.
    pub cut: bool,
}

/// `x` wrapped to `(−π, π]`.
#[inline]
fn wrap(x: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let y = (x + PI).rem_euclid(TAU) - PI;
    if y == -PI { PI } else { y }
}

/// Where a sector footprint `fp` on a UAV somewhere in the disc of radius
/// `r` whose centre is at offset `v` from the target (`v = p_target −
/// centre`), with a heading in `headings` (rad), may cover the target:
/// `None` when no such state does, else the [`Cover`] of the covering
/// states (module docs). The range limit is not tested.
// `!(x > y)` is meant: a NaN must take the safe branch (may cover).
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub(crate) fn sector_cover(
    fp: &crate::model::sensor::Footprint,
    v: Vector2<f64>,
    r: f64,
    headings: (f64, f64),
) -> Option<Cover> {
    use std::f64::consts::{FRAC_PI_2, PI};
    let dist = v.norm();
    let any = Some(Cover {
        dmin: 0.0,
        arc: None,
        cut: false,
    });
    if !(dist > r) {
        return any;
    }
    let gamma = (r / dist).asin();
    let psi = v.y.atan2(v.x);
    let cone = Cover {
        dmin: dist - r,
        arc: Some((psi, gamma)),
        cut: false,
    };
    // Directions the footprint may look at: [off − half, off + half]
    // relative to ψ.
    let half = 0.5 * (headings.1 - headings.0) + 0.5 * fp.fov + ANGLE_MARGIN;
    if !(half + gamma < PI) {
        return Some(cone);
    }
    let off = wrap(0.5 * (headings.0 + headings.1) + fp.fov_center - psi);
    if off.abs() > half + gamma {
        return None;
    }
    if !(half < FRAC_PI_2) {
        // The directions span half a turn or more: the covering positions
        // are not convex; the disc's own bounds.
        return Some(cone);
    }
    let (a1, a2) = (off - half, off + half);
    if a1 <= -gamma && a2 >= gamma {
        // The wedge holds the whole cone of the disc.
        return Some(cone);
    }
    let (lo, hi) = (a1.max(-gamma), a2.min(gamma));
    if lo > hi {
        return None;
    }
    // Nearest covering point: the disc's nearest point when the direction
    // to the centre is one the footprint may look at, else the entry of the
    // edge ray nearest to ψ (the set of covering positions is the disc cut
    // by a convex wedge with apex at the target).
    let mut dmin = dist - r;
    if a1 > 0.0 || a2 < 0.0 {
        let beta = if a1 > 0.0 { a1 } else { a2 };
        let (sb, cb) = beta.sin_cos();
        let t = dist * cb - (r * r - dist * dist * sb * sb).max(0.0).sqrt();
        if t > dmin {
            dmin = t;
        }
    }
    Some(Cover {
        dmin,
        arc: Some((psi + 0.5 * (lo + hi), 0.5 * (hi - lo))),
        cut: true,
    })
}

/// Upper bound (packed, Loewner order) of `R⁻¹` over ground distances of
/// at least `cover.dmin` and directions UAV → target in `cover.arc` (the
/// `U` of the module docs; isotropic without an arc or for a half-width of
/// `π/4` or more).
#[inline]
pub(crate) fn cone_info_bound(sensor: &SensorParams, h2: f64, cover: &Cover) -> [f64; 3] {
    let (a, b) = sensor.information_eigen_bounds(h2, cover.dmin.max(0.0));
    let (psi, g) = match cover.arc {
        Some((psi, g)) if g < std::f64::consts::FRAC_PI_4 => (psi, g.max(0.0)),
        _ => {
            let m = a.max(b);
            return [m, 0.0, m];
        }
    };
    let (s2, c2) = (2.0 * g).sin_cos();
    let (g0, g1) = (0.5 * (a + b), 0.5 * (a - b));
    let h0 = g0 + g1.abs() * s2;
    let h1 = -g1 * c2;
    let (u1, u2) = (h0 + h1, h0 - h1);
    let (dy, dx) = psi.sin_cos();
    let du = u1 - u2;
    [u2 + du * dx * dx, du * dx * dy, u2 + du * dy * dy]
}

/// Per-depth bound from the root, valid for every node of a depth.
#[derive(Debug, Clone)]
pub(crate) struct RootBound {
    /// `rest[d]`: lower bound of `Σ_{k=d+1+lead..H} c(P_k)` for every node
    /// at depth `d` (0 for `d ≥` [`ActionTree::final_depth`]).
    pub rest: Vec<f64>,
    /// `step[k n_target + i]`: lower bound of `c(P_{i,k})` for every leaf
    /// (`k = 1 + lead..=H`; 0 below).
    pub step: Vec<f64>,
    /// `tail[k] = Σ_{k' ≥ k} Σ_i step[k' n_target + i]` (`k = 0..=H + 1`).
    pub tail: Vec<f64>,
}

impl RootBound {
    /// Bounds from the root's reachable sets: `P̲_1 = P_1` (exact; with a
    /// sector footprint `P̲_0 = P_0`), then `P̲_k = Φ(P̲_{k−1}, U_k)` with
    /// `U_k` the information bound over every position reachable from the
    /// root at step `k` (a sector's with its wedge cover).
    pub(crate) fn new(tree: &ActionTree) -> Self {
        Self::with_wedge(tree, true)
    }

    /// [`Self::new`]; `wedge = false`: a sector's bound over the whole
    /// reachable disc (the beam's ranking; see the module docs).
    pub(crate) fn with_wedge(tree: &ActionTree, wedge: bool) -> Self {
        let (h, nt, lead) = (tree.h, tree.targets.len(), tree.lead());
        let steps = tree.final_depth();
        let mut iota = vec![[0.0; 3]; steps * nt];
        let mut scratch = vec![[0.0; 3]; steps * nt];
        let roots: Vec<(UavState, Vector2<f64>)> = tree
            .uavs
            .iter()
            .map(|u| (u.init, tree.next_position(&u.init)))
            .collect();
        for (j, (s, next)) in roots.iter().enumerate() {
            tree.info_bounds(j, s, *next, 0, wedge, &mut scratch);
            for (a, b) in iota.iter_mut().zip(&scratch) {
                for (x, y) in a.iter_mut().zip(b) {
                    *x += y;
                }
            }
        }
        let mut step = vec![0.0; (h + 1) * nt];
        for (i, t) in tree.targets.iter().enumerate() {
            let mut p = if tree.lookahead {
                let r1 =
                    tree.effective_r(|j| tree.sensor_term(j, roots[j].1, roots[j].0.heading, i, 1));
                t.p0.predict(tree.dt, &t.q).update(r1)
            } else {
                t.p0
            };
            for k in (1 + lead)..=h {
                let w = iota[(k - 1 - lead) * nt + i];
                p = p
                    .predict(tree.dt, &t.q)
                    .update((w != NO_INFORMATION).then(|| inverse_sym2(w)));
                step[k * nt + i] = p.cost(tree.kind);
            }
        }
        let mut tail = vec![0.0; h + 2];
        for k in (0..=h).rev() {
            tail[k] = tail[k + 1] + step[k * nt..(k + 1) * nt].iter().sum::<f64>();
        }
        let rest = (0..=h)
            .map(|d| {
                if d + 1 + lead <= h {
                    tail[d + 1 + lead]
                } else {
                    0.0
                }
            })
            .collect();
        Self { rest, step, tail }
    }
}
