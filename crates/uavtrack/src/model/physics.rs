//! The one copy of the physics: the UAV step (spec §1) and what a sensor
//! observes (spec §2), shared by the objective, the tree search and its
//! bound, the MINLP export and the closed loop.
//!
//! One step of length `T` of a UAV in state `s = (x, y, V, θ)` flying to
//! the next speed `V'` with bank `φ`:
//!
//! ```text
//! (x', y') = (x, y) + Δ(V, θ),   Δ(V, θ) = V T (cos θ, sin θ) + w T
//! θ'       = θ + τ(φ) / V,        τ(φ)    = g T tan φ
//! ```
//!
//! (position and heading use the speed *before* the step; `w` is the
//! constant wind of spec §9, `θ` the air-relative heading). The two
//! parametrisations of the speed both end here: the clamped controls give
//! `V' = clamp(V + a T, V_min, V_max)` ([`UavLimits::speed_after`]), the
//! speeds formulation gives `V'` directly.
//!
//! The step is split into its two halves because the tree search shares the
//! first among all children of a node: [`Physics::next_position`] (the
//! position at the next step depends on the state only) and
//! [`Physics::complete_step`] (speed and heading); [`Physics::step`] is
//! their composition. Every position update goes through
//! [`Physics::displacement`], and every sensor evaluation through
//! [`Physics::observe`]: an environment term (a constant wind in the
//! displacement, a line-of-sight test in the observation) enters there and
//! nowhere else.

use super::environment::{
    Environment, Obstacle, SMOOTH_VISIBILITY_ONE, nearest_on_segment, segment_distance,
    smooth_visibility,
};
use super::sensor::{SensorParams, Sym2};
use super::uav::{Control, UavLimits, UavState};
use nalgebra::Vector2;
use std::sync::Arc;

/// Step length, gravity and the environment: everything the motion and
/// sensing of every UAV share.
///
/// The environment part is cheap when empty: the wind enters as the
/// precomputed drift `w T` (zero by default; adding `+0.0` leaves every
/// position bit-identical), the occluders as a shared slice that
/// [`Physics::observe`] skips when empty. Cloning shares the slice.
#[derive(Debug, Clone, PartialEq)]
pub struct Physics {
    /// Step length `T` (s), > 0.
    pub dt: f64,
    /// Gravity `g` (m/s²).
    pub gravity: f64,
    /// Drift of one step, `w T` (m).
    drift: Vector2<f64>,
    /// The occluding obstacles (the others never block a line of sight).
    occluders: Arc<[Obstacle]>,
}

/// The trigonometry of the heading *before* a step, kept for the adjoint
/// (`∂Δ/∂V = T (cos θ, sin θ)`, `∂Δ/∂θ = V T (−sin θ, cos θ)`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepTrig {
    /// `sin θ`.
    pub sin_heading: f64,
    /// `cos θ`.
    pub cos_heading: f64,
}

/// What [`Physics::observe_smoothed`] returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothedObservation {
    /// The measurement covariance `R` (packed).
    pub noise: Sym2,
    /// The smoothed coverage `v` in `[0, 1]` (occlusion and footprint).
    pub coverage: f64,
    /// `∂v/∂(x, y)` of the UAV.
    pub d_position: Vector2<f64>,
    /// `∂v/∂θ` of the UAV.
    pub d_heading: f64,
}

impl Physics {
    /// Physics of step `dt` (s) under gravity `gravity` (m/s²).
    /// (No wind, no obstacle.)
    pub fn new(dt: f64, gravity: f64) -> Self {
        Self {
            dt,
            gravity,
            drift: Vector2::zeros(),
            occluders: Arc::from(Vec::new()),
        }
    }

    /// The same physics in the environment `env`: its wind drifts every
    /// position update, its occluding discs block observations.
    pub fn with_environment(mut self, env: &Environment) -> Self {
        self.drift = env.wind * self.dt;
        let occ: Vec<Obstacle> = env
            .obstacles
            .iter()
            .filter(|o| o.occludes)
            .copied()
            .collect();
        self.occluders = Arc::from(occ);
        self
    }

    /// The wind drift of one step, `w T` (m).
    pub fn drift(&self) -> Vector2<f64> {
        self.drift
    }

    /// Whether some obstacle blocks lines of sight.
    pub fn has_occluders(&self) -> bool {
        !self.occluders.is_empty()
    }

    /// Ground displacement over one step at speed `speed` (m/s) and heading
    /// with sine `sin` and cosine `cos`: `Δ = V T (cos θ, sin θ) + w T` (m).
    /// The wind is a constant: `∂Δ/∂V`, `∂Δ/∂θ` do not depend on it.
    #[inline]
    pub fn displacement(&self, speed: f64, sin: f64, cos: f64) -> Vector2<f64> {
        let vt = speed * self.dt;
        Vector2::new(vt * cos + self.drift.x, vt * sin + self.drift.y)
    }

    /// Heading-change numerator `τ = g T tan φ` of a bank with tangent
    /// `tan_bank` (the heading changes by `τ / V`).
    #[inline]
    pub fn turn(&self, tan_bank: f64) -> f64 {
        self.gravity * self.dt * tan_bank
    }

    /// Position one step after `s` (it does not depend on the control) and
    /// the trigonometry of `s`'s heading.
    #[inline]
    pub fn next_position(&self, s: &UavState) -> (Vector2<f64>, StepTrig) {
        let (sin, cos) = s.heading.sin_cos();
        let p = Vector2::new(s.x, s.y) + self.displacement(s.speed, sin, cos);
        (
            p,
            StepTrig {
                sin_heading: sin,
                cos_heading: cos,
            },
        )
    }

    /// The state after `s` given its next position `next` (from
    /// [`Self::next_position`]), the next speed and the turn `τ`
    /// ([`Self::turn`]): `θ' = θ + τ / V`.
    #[inline]
    pub fn complete_step(
        &self,
        s: &UavState,
        next: Vector2<f64>,
        next_speed: f64,
        turn: f64,
    ) -> UavState {
        UavState {
            x: next.x,
            y: next.y,
            speed: next_speed,
            heading: s.heading + turn / s.speed,
        }
    }

    /// The one UAV step: the state after `s` flown to `next_speed` with a
    /// bank of tangent `tan_bank`, and the trigonometry the adjoint needs.
    #[inline]
    pub fn step(&self, s: &UavState, next_speed: f64, tan_bank: f64) -> (UavState, StepTrig) {
        let (next, trig) = self.next_position(s);
        (
            self.complete_step(s, next, next_speed, self.turn(tan_bank)),
            trig,
        )
    }

    /// The step under the control `u` with the clamped speed model
    /// `V' = clamp(V + a T, V_min, V_max)` of spec §1.
    #[inline]
    pub fn step_control(&self, s: &UavState, u: Control, limits: &UavLimits) -> UavState {
        let (v, _) = limits.speed_after(s.speed, u.accel, self.dt);
        self.step(s, v, u.bank.tan()).0
    }

    /// What a sensor at ground position `uav` (altitude `altitude`, UAV
    /// heading `heading`, rad) observes of a target at ground position
    /// `target`: its measurement covariance `R` (packed), or `None` when it
    /// does not cover the target ([`Self::covers`]: outside its footprint,
    /// spec §10, or behind an occluder, spec §9). Never `None` without
    /// occluders and footprints. The detection probability is not applied
    /// here: the planning model weights the information by it, the closed
    /// loop draws the detection.
    #[inline]
    pub fn observe(
        &self,
        sensor: &SensorParams,
        altitude: f64,
        uav: Vector2<f64>,
        heading: f64,
        target: Vector2<f64>,
    ) -> Option<Sym2> {
        if !self.covers(sensor, uav, heading, target) {
            return None;
        }
        Some(self.noise(sensor, altitude, uav, target))
    }

    /// Whether a sensor at `uav` on a UAV of heading `heading` (rad) covers
    /// a target at `target`: inside the sensor's footprint (spec §10) and
    /// with a clear line of sight (spec §9): the ground segment from `uav`
    /// to `target` does not pass through an occluding disc,
    /// `dist(c, [uav, target]) < r` (a grazing line of sight is clear).
    #[inline]
    pub fn covers(
        &self,
        sensor: &SensorParams,
        uav: Vector2<f64>,
        heading: f64,
        target: Vector2<f64>,
    ) -> bool {
        (sensor.footprint.is_unlimited() || sensor.footprint.covers(target - uav, heading))
            && (self.occluders.is_empty() || self.sees(uav, target))
    }

    /// The planning model's sensor term of a covering sensor (spec §10): the
    /// covariance `R / Pd` of the expected information `Pd R⁻¹`, `R` itself
    /// when `Pd = 1`.
    #[inline]
    pub fn expected_noise(sensor: &SensorParams, r: Sym2) -> Sym2 {
        let pd = sensor.detection_probability;
        if pd < 1.0 { r.map(|e| e / pd) } else { r }
    }

    /// The measurement covariance `R` (packed) of a sensor at `uav` for a
    /// target at `target`, without the line-of-sight test: what a tracker
    /// fuses for a measurement it did receive ([`Self::observe`] decided
    /// that at the target's true position).
    #[inline]
    pub fn noise(
        &self,
        sensor: &SensorParams,
        altitude: f64,
        uav: Vector2<f64>,
        target: Vector2<f64>,
    ) -> Sym2 {
        sensor.noise(target - uav, altitude)
    }

    /// The smoothed observation of the gradient-based solvers: the
    /// measurement covariance `R` (packed) of a sensor at `uav`, on a UAV
    /// of heading `heading` (rad), for a target at `target`, and the
    /// smoothed coverage `v = v_fp · Π_o σ(β (dist(c_o, [uav, target]) −
    /// r_o))` with its derivatives in the UAV's position and heading: the
    /// product over the occluders (spec §9; `σ` of [`smooth_visibility`])
    /// and the sensor's smoothed footprint `v_fp`
    /// ([`crate::model::Footprint::smoothed`], spec §10; 1 when unlimited).
    /// The information of the measurement is weighted by `v` (`v R⁻¹`; the
    /// detection probability is the planning model's, as in
    /// [`Self::observe`]); as `β → ∞`, `v` tends to the exact 0/1 coverage
    /// of [`Self::covers`] away from grazing lines of sight and the
    /// footprint's edges.
    // Inlined into the objective's forward pass (one call per UAV,
    // target and step).
    #[inline(always)]
    pub fn observe_smoothed(
        &self,
        sensor: &SensorParams,
        altitude: f64,
        uav: Vector2<f64>,
        heading: f64,
        target: Vector2<f64>,
        beta: f64,
    ) -> SmoothedObservation {
        let mut v = 1.0;
        // Σ_o σ'(z_o)/σ(z_o) ∂d_o/∂uav; ∂v/∂uav = v times it.
        let mut dlog = Vector2::zeros();
        for o in self.occluders.iter() {
            // `segment_distance_grad`, its gradient only where it is used.
            let (t, qc) = nearest_on_segment(uav, target, o.center);
            let d = qc.norm();
            // Far from the occluder `σ` rounds to 1 and `σ'` to 0 exactly
            // (`e^{−z} < 2⁻⁵³` for `z > 37`): its factor changes nothing.
            if beta * (d - o.radius) > SMOOTH_VISIBILITY_ONE {
                continue;
            }
            let dd = if d > 0.0 {
                qc * ((1.0 - t) / d)
            } else {
                Vector2::zeros()
            };
            let (sig, dsig) = smooth_visibility(d - o.radius, beta);
            v *= sig;
            if sig > 0.0 {
                dlog += dd * (dsig / sig);
            }
        }
        let noise = self.noise(sensor, altitude, uav, target);
        let dv = dlog * v;
        let fp = &sensor.footprint;
        if fp.is_unlimited() {
            return SmoothedObservation {
                noise,
                coverage: v,
                d_position: dv,
                d_heading: 0.0,
            };
        }
        let c = fp.smoothed(target - uav, heading, beta);
        SmoothedObservation {
            noise,
            coverage: v * c.value,
            // d = target − uav: ∂/∂uav = −∂/∂d.
            d_position: dv * c.value - c.d_offset * v,
            d_heading: v * c.d_heading,
        }
    }

    /// How near the coverage of a target at `target` by a sensor at `uav`
    /// on a UAV of heading `heading` is to switching: the smaller of
    /// [`Self::sight_graze`] and the footprint's
    /// [`crate::model::Footprint::edge_margin`] (m; `+∞` without occluders
    /// and footprint).
    #[inline]
    pub fn coverage_graze(
        &self,
        sensor: &SensorParams,
        uav: Vector2<f64>,
        heading: f64,
        target: Vector2<f64>,
    ) -> f64 {
        let fp = &sensor.footprint;
        let m = if fp.is_unlimited() {
            f64::INFINITY
        } else {
            fp.edge_margin(target - uav, heading)
        };
        m.min(self.sight_graze(uav, target))
    }

    /// Whether no position in the disc of centre `center` and radius
    /// `radius` sees a target at `target`: some occluder (centre `c`, radius
    /// `r`, `D = |c − target|`) contains the target, or the disc lies in its
    /// shadow — inside the cone of half-angle `asin(r / D)` from the target
    /// around `c`, and no nearer to the target than `D`. Every segment from
    /// such a position to the target then passes at `D sin β < r` from `c`
    /// (`β` its angle to the cone's axis; its nearest point to `c`, at
    /// `D cos β ≤ D` from the target, lies on the segment; with `β < α < π/2`
    /// the distance of the disc's centre to the cone's edge is
    /// `l sin(α − β)`, `l` its distance to the target). The tests keep
    /// margins far above the rounding of their own computation, so `true`
    /// is never returned for a disc with a visible point; `false` claims
    /// nothing.
    // `!(x > y)` is meant: a NaN must take the safe branch (not shadowed).
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn shadowed(&self, center: Vector2<f64>, radius: f64, target: Vector2<f64>) -> bool {
        const MARGIN: f64 = 1e-9;
        self.occluders.iter().any(|o| {
            let axis = o.center - target;
            let d = axis.norm();
            if d < o.radius * (1.0 - MARGIN) - MARGIN {
                return true;
            }
            if !(d > o.radius * (1.0 + MARGIN) + MARGIN) {
                return false;
            }
            let v = center - target;
            let l = v.norm();
            if !(l - radius >= d * (1.0 + MARGIN) + MARGIN) {
                return false;
            }
            // The disc is inside the cone when its centre, at angle β from
            // the axis, is at least `radius` from the cone's edge:
            // `l sin(α − β) = sin α (v·â) − cos α |v × â| ≥ radius`
            // (`sin α = r / D`; no trigonometric call).
            let (sin_a, unit) = (o.radius / d, axis / d);
            let cos_a = (1.0 - sin_a * sin_a).sqrt();
            let along = v.dot(&unit);
            let across = (v.x * unit.y - v.y * unit.x).abs();
            sin_a * along - cos_a * across >= radius * (1.0 + MARGIN) + MARGIN * (1.0 + l)
        })
    }

    /// How near the line of sight from `uav` to `target` passes an
    /// occluder's edge: `min_o |dist(c_o, [uav, target]) − r_o|` (m; `+∞`
    /// without occluders). Near 0 the exact visibility of [`Self::sees`]
    /// turns on the last bits of the positions.
    #[inline]
    pub fn sight_graze(&self, uav: Vector2<f64>, target: Vector2<f64>) -> f64 {
        self.occluders
            .iter()
            .map(|o| (segment_distance(uav, target, o.center) - o.radius).abs())
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether a UAV at `uav` sees a target at `target` (the line-of-sight
    /// test of [`Environment::sees`]).
    #[inline]
    pub fn sees(&self, uav: Vector2<f64>, target: Vector2<f64>) -> bool {
        self.occluders
            .iter()
            .all(|o| segment_distance(uav, target, o.center) >= o.radius)
    }
}

impl UavLimits {
    /// Speed after one step of acceleration `accel` from `speed`:
    /// `clamp(V + a T, V_min, V_max)`, and whether the clamp was inactive
    /// (`V + a T` inside the envelope; the derivative of the clamp is then 1).
    #[inline]
    pub fn speed_after(&self, speed: f64, accel: f64, dt: f64) -> (f64, bool) {
        let pre = speed + accel * dt;
        (
            pre.clamp(self.speed_min, self.speed_max),
            pre >= self.speed_min && pre <= self.speed_max,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::environment::Environment;

    /// No point of a disc `shadowed` reports sees the target (points on
    /// the rim and inside, from discs drawn behind the occluder so that the
    /// test holds often); and a disc around a visible point is never
    /// reported.
    #[test]
    fn shadowed_discs_have_no_visible_point() {
        let mut rng = 0x9e37_79b9_7f4a_7c15u64;
        let mut uniform = move || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        // A random occluder, its physics and a random target.
        let draw = |uniform: &mut dyn FnMut() -> f64| {
            let o = Obstacle {
                center: Vector2::new(200.0 * uniform() - 100.0, 200.0 * uniform() - 100.0),
                radius: 1.0 + 30.0 * uniform(),
                no_fly: false,
                occludes: true,
            };
            let env = Environment {
                obstacles: vec![o],
                ..Default::default()
            };
            let t = Vector2::new(200.0 * uniform() - 100.0, 200.0 * uniform() - 100.0);
            (o, Physics::new(1.0, 9.81).with_environment(&env), t)
        };
        let mut shadowed = 0;
        for _ in 0..4000 {
            let (o, ph, t) = draw(&mut uniform);
            let axis = o.center - t;
            let turn = 0.4 * (uniform() - 0.5);
            let (sn, cs) = turn.sin_cos();
            let dir = Vector2::new(cs * axis.x - sn * axis.y, sn * axis.x + cs * axis.y);
            let centre = t + dir * (1.0 + 2.0 * uniform());
            let radius = 0.3 * o.radius * uniform();
            if !ph.shadowed(centre, radius, t) {
                continue;
            }
            shadowed += 1;
            for m in 0..64 {
                let a = std::f64::consts::TAU * m as f64 / 64.0;
                let rim = centre + Vector2::new(a.cos(), a.sin()) * radius;
                let inner = centre + Vector2::new(a.cos(), a.sin()) * radius * uniform();
                assert!(!ph.sees(rim, t), "rim point {rim:?} sees {t:?}");
                assert!(!ph.sees(inner, t), "inner point {inner:?} sees {t:?}");
            }
            // Without the occluder nothing is shadowed.
            assert!(!Physics::new(1.0, 9.81).shadowed(centre, radius, t));
        }
        assert!(shadowed > 500, "only {shadowed} shadowed discs drawn");
        // A disc at a visible point is never shadowed.
        for _ in 0..4000 {
            let (_, ph, t) = draw(&mut uniform);
            let p = Vector2::new(300.0 * uniform() - 150.0, 300.0 * uniform() - 150.0);
            if ph.sees(p, t) {
                assert!(!ph.shadowed(p, 0.0, t) && !ph.shadowed(p, 5.0 * uniform(), t));
            }
        }
    }

    #[test]
    fn step_follows_the_spec_equations() {
        let ph = Physics::new(0.5, 9.81);
        let lim = UavLimits {
            speed_min: 10.0,
            speed_max: 30.0,
            accel_max: 3.0,
            bank_max: 0.7,
        };
        let s = UavState {
            x: 1.0,
            y: -2.0,
            speed: 20.0,
            heading: 0.3,
        };
        let u = Control {
            accel: 2.0,
            bank: 0.2,
        };
        let n = ph.step_control(&s, u, &lim);
        assert_eq!(n.x, 1.0 + 20.0 * 0.5 * 0.3f64.cos());
        assert_eq!(n.y, -2.0 + 20.0 * 0.5 * 0.3f64.sin());
        assert_eq!(n.speed, 21.0);
        assert!((n.heading - (0.3 + 9.81 * 0.5 * 0.2f64.tan() / 20.0)).abs() < 1e-15);
        // The clamp binds at the top of the envelope.
        let fast = UavState { speed: 29.5, ..s };
        assert_eq!(ph.step_control(&fast, u, &lim).speed, 30.0);
        assert_eq!(lim.speed_after(29.5, 2.0, 0.5), (30.0, false));
        assert_eq!(lim.speed_after(20.0, 2.0, 0.5), (21.0, true));
    }
}
