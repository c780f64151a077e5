//! The planning problem: UAVs, target beliefs and the horizon.
//!
//! A [`Problem`] is what every planner solves: the current UAV states and
//! limits, the current Gaussian belief `(ξ, P)` of each target, the step
//! length, horizon and objective. A [`crate::scenario::Scenario`] builds the
//! initial one; the closed loop builds a new one at every step.
//!
//! **Invariants** ([`Problem::validate`], checked by [`Problem::new`] and so
//! by the scenario parser): `H ≥ 1`; at least one UAV and one target;
//! `dt > 0`, `g > 0`, every altitude `> 0`; `0 < V_min ≤ V ≤ V_max`,
//! `a_max ≥ 0`, `0 ≤ φ_max < π/2`; sensor noises `≥ 0` with a non-singular
//! `R`; every value finite; every target covariance symmetric positive
//! definite and every process noise `≥ 0`; the discrete levels, if any,
//! non-empty and inside every UAV's control bounds; the environment
//! ([`Problem::with_environment`], spec §9) finite, with radii `> 0`,
//! `min_separation >= 0` and the initial UAV positions clear of every
//! no-fly disc and the separation. The fields are public
//! for the solvers that read them; code that changes them re-checks with
//! [`Problem::validate`].

use crate::error::InputError;
use crate::filter::ObjectiveKind;
use crate::model::environment::Environment;
use crate::model::{Physics, SensorParams, TargetModel, UavLimits, UavState};
use nalgebra::{Matrix4, Vector4};

/// One UAV: state, altitude, limits and sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct Uav {
    /// Current kinematic state.
    pub state: UavState,
    /// Flight altitude `h` (m), > 0.
    pub altitude: f64,
    /// Control bounds and speed envelope.
    pub limits: UavLimits,
    /// Sensor noise parameters.
    pub sensor: SensorParams,
}

/// Gaussian belief of one target and its motion noise.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetBelief {
    /// Mean `ξ = (p_x, p_y, v_x, v_y)`.
    pub mean: Vector4<f64>,
    /// Covariance `P` (SPD).
    pub cov: Matrix4<f64>,
    /// Process-noise intensity `q` (m²/s³).
    pub process_noise: f64,
}

/// Discrete action levels of the tree solvers (spec §4).
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteActions {
    /// Acceleration levels (m/s²).
    pub accels: Vec<f64>,
    /// Bank levels (rad).
    pub banks: Vec<f64>,
}

impl DiscreteActions {
    /// Number of actions per UAV and step (`M N`).
    pub fn len(&self) -> usize {
        self.accels.len().saturating_mul(self.banks.len())
    }

    /// Whether there are no actions.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Action `i` in the order of the lists: accelerations outer, banks inner.
    pub fn action(&self, i: usize) -> crate::model::Control {
        let nb = self.banks.len();
        crate::model::Control {
            accel: self.accels[i / nb],
            bank: self.banks[i % nb],
        }
    }
}

/// A planning problem (what one NBO solve sees).
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Step length `T` (s).
    pub dt: f64,
    /// Horizon `H` (steps).
    pub horizon: usize,
    /// Gravity `g` (m/s²).
    pub gravity: f64,
    /// Objective kind.
    pub objective: ObjectiveKind,
    /// Discrete action levels, if any.
    pub discrete: Option<DiscreteActions>,
    /// UAVs (at least one).
    pub uavs: Vec<Uav>,
    /// Targets (at least one).
    pub targets: Vec<TargetBelief>,
    /// Wind, obstacles and separation (spec §9); empty by default.
    pub environment: Environment,
    /// The closed loop's tracker (spec §10); labelled measurements by
    /// default.
    pub tracker: TrackerSettings,
}

/// How the closed loop's tracker associates a scan's measurements with its
/// tracks (spec §10).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Association {
    /// Every measurement carries its target's label (spec §5; no false
    /// alarm can exist).
    #[default]
    Known,
    /// An unlabelled scan: chi-square gate, then the optimal
    /// global-nearest-neighbour assignment.
    Gnn,
}

impl Association {
    /// The name of a scenario file (`"known"`, `"gnn"`).
    pub fn name(self) -> &'static str {
        match self {
            Association::Known => "known",
            Association::Gnn => "gnn",
        }
    }
}

/// The `[tracker]` section of a scenario (spec §10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerSettings {
    /// The association of measurements with tracks.
    pub association: Association,
    /// Probability mass `P_G` of the chi-square gate of
    /// [`Association::Gnn`], in `(0, 1)` (default 0.99).
    pub gate_probability: f64,
}

impl Default for TrackerSettings {
    fn default() -> Self {
        Self {
            association: Association::Known,
            gate_probability: 0.99,
        }
    }
}

impl Problem {
    /// A problem with its invariants checked (see the module documentation);
    /// the error names the offending key as a scenario file spells it.
    #[allow(clippy::too_many_arguments)] // one argument per part of the problem
    pub fn new(
        dt: f64,
        horizon: usize,
        gravity: f64,
        objective: ObjectiveKind,
        discrete: Option<DiscreteActions>,
        uavs: Vec<Uav>,
        targets: Vec<TargetBelief>,
    ) -> Result<Self, InputError> {
        let p = Self {
            dt,
            horizon,
            gravity,
            objective,
            discrete,
            uavs,
            targets,
            environment: Environment::default(),
            tracker: TrackerSettings::default(),
        };
        p.validate()?;
        Ok(p)
    }

    /// The problem with the tracker `tracker` (spec §10), with the
    /// invariants re-checked: `gate_probability` in `(0, 1)`, and false
    /// alarms (`clutter_rate > 0`) only with the `gnn` association
    /// ([`Self::validate_tracker`]).
    pub fn with_tracker(mut self, tracker: TrackerSettings) -> Result<Self, InputError> {
        self.tracker = tracker;
        self.validate()?;
        self.validate_tracker()?;
        Ok(self)
    }

    /// Whether some sensor has a footprint or a detection probability below
    /// 1 (spec §10).
    pub fn has_sensing_limits(&self) -> bool {
        self.uavs.iter().any(|u| u.sensor.is_limited())
    }

    /// The problem in the environment `env` (spec §9), with the invariants
    /// re-checked: the environment's values finite, radii `> 0`,
    /// `min_separation >= 0`, and the initial UAV positions clear of every
    /// no-fly disc and the separation (the error names the UAV and the
    /// obstacle or the other UAV of the pair).
    pub fn with_environment(mut self, env: Environment) -> Result<Self, InputError> {
        self.environment = env;
        self.validate()?;
        Ok(self)
    }

    /// The same problem in the empty environment (no wind, obstacle or
    /// separation; spec §1–8): what a planner blind to the environment
    /// sees. Every invariant of `self` still holds.
    pub fn without_environment(&self) -> Self {
        Self {
            environment: Environment::default(),
            ..self.clone()
        }
    }

    /// The same problem with every sensor's sensing limits removed (spec
    /// §10): unlimited footprint, `Pd = 1`, no false alarm — what a planner
    /// blind to sensing sees (it plans as if every UAV saw every visible
    /// target). The noise model, the environment and the tracker are kept;
    /// every invariant of `self` still holds.
    pub fn without_sensing_limits(&self) -> Self {
        let mut p = self.clone();
        for u in &mut p.uavs {
            u.sensor.footprint = crate::model::Footprint::default();
            u.sensor.detection_probability = 1.0;
            u.sensor.clutter_rate = 0.0;
        }
        p
    }

    /// The sensing limits of UAV `j`'s sensor against spec §10.
    fn validate_sensing(&self, j: usize) -> Result<(), InputError> {
        let key = |k: &str| format!("uav[{j}].sensor.{k}");
        let sp = &self.uavs[j].sensor;
        let f = &sp.footprint;
        if f.max_range.is_nan() || f.max_range <= 0.0 {
            return Err(InputError::new(
                key("max_range"),
                format!("must be > 0, got {}", f.max_range),
            ));
        }
        if !(f.fov > 0.0 && f.fov <= std::f64::consts::TAU) {
            return Err(InputError::new(
                key("fov_deg"),
                format!("must be in (0, 360], got {}", f.fov.to_degrees()),
            ));
        }
        if !f.fov_center.is_finite() {
            return Err(InputError::new(
                key("fov_center_deg"),
                format!("must be finite, got {}", f.fov_center),
            ));
        }
        let pd = sp.detection_probability;
        if !(pd > 0.0 && pd <= 1.0) {
            return Err(InputError::new(
                key("detection_probability"),
                format!("must be in (0, 1], got {pd}"),
            ));
        }
        let c = sp.clutter_rate;
        if !(c.is_finite() && c >= 0.0) {
            return Err(InputError::new(
                key("clutter_rate"),
                format!("must be finite and >= 0, got {c}"),
            ));
        }
        if c > 0.0 && f.max_range == f64::INFINITY {
            return Err(InputError::new(
                key("clutter_rate"),
                "false alarms (clutter_rate > 0) need a bounded footprint: set max_range",
            ));
        }
        Ok(())
    }

    /// Checks that the tracker can take the sensors' scans (spec §10):
    /// false alarms (`clutter_rate > 0`) only with [`Association::Gnn`]
    /// (labelled measurements cannot hold a false alarm). The planning
    /// model ignores false alarms; the closed loop and the scenario parser
    /// check this.
    pub fn validate_tracker(&self) -> Result<(), InputError> {
        if self.tracker.association == Association::Known {
            if let Some(j) = self.uavs.iter().position(|u| u.sensor.clutter_rate > 0.0) {
                return Err(InputError::new(
                    format!("uav[{j}].sensor.clutter_rate"),
                    "false alarms (clutter_rate > 0) need unlabelled measurements: set [tracker] association = \"gnn\"",
                ));
            }
        }
        Ok(())
    }

    /// Checks the invariants of the module documentation.
    pub fn validate(&self) -> Result<(), InputError> {
        let g = self.tracker.gate_probability;
        if !(g > 0.0 && g < 1.0) {
            return Err(InputError::new(
                "tracker.gate_probability",
                format!("must be in (0, 1), got {g}"),
            ));
        }
        let bad = |key: String, msg: String| Err(InputError::new(key, msg));
        if self.horizon == 0 {
            return bad("horizon".into(), "must be >= 1, got 0".into());
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return bad(
                "dt".into(),
                format!("must be finite and > 0, got {}", self.dt),
            );
        }
        if !(self.gravity.is_finite() && self.gravity > 0.0) {
            return bad(
                "gravity".into(),
                format!("must be finite and > 0, got {}", self.gravity),
            );
        }
        if self.uavs.is_empty() {
            return bad("uav".into(), "at least one UAV is needed".into());
        }
        if self.targets.is_empty() {
            return bad("target".into(), "at least one target is needed".into());
        }
        for (j, u) in self.uavs.iter().enumerate() {
            let key = |k: &str| format!("uav[{j}].{k}");
            let s = &u.state;
            for (k, v) in [("x", s.x), ("y", s.y), ("heading_deg", s.heading)] {
                if !v.is_finite() {
                    return bad(key(k), format!("must be finite, got {v}"));
                }
            }
            let l = &u.limits;
            if !(l.speed_min.is_finite() && l.speed_min > 0.0) {
                return bad(
                    key("speed_min"),
                    format!("must be > 0, got {}", l.speed_min),
                );
            }
            if !(l.speed_max.is_finite() && l.speed_max >= l.speed_min) {
                return bad(
                    key("speed_max"),
                    format!(
                        "must be finite and >= speed_min ({}), got {}",
                        l.speed_min, l.speed_max
                    ),
                );
            }
            if !(s.speed >= l.speed_min && s.speed <= l.speed_max) {
                return bad(
                    key("speed"),
                    format!(
                        "must be within [speed_min, speed_max] = [{}, {}], got {}",
                        l.speed_min, l.speed_max, s.speed
                    ),
                );
            }
            if !(l.accel_max.is_finite() && l.accel_max >= 0.0) {
                return bad(
                    key("accel_max"),
                    format!("must be finite and >= 0, got {}", l.accel_max),
                );
            }
            if !(l.bank_max >= 0.0 && l.bank_max < std::f64::consts::FRAC_PI_2) {
                return bad(
                    key("bank_max_deg"),
                    format!("must be in [0, 90), got {}", l.bank_max.to_degrees()),
                );
            }
            if !(u.altitude.is_finite() && u.altitude > 0.0) {
                return bad(
                    key("altitude"),
                    format!("must be finite and > 0, got {}", u.altitude),
                );
            }
            let sp = &u.sensor;
            for (k, v) in [
                ("sensor.range_noise", sp.range_noise),
                ("sensor.bearing_noise", sp.bearing_noise),
                ("sensor.floor", sp.floor),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return bad(key(k), format!("must be finite and >= 0, got {v}"));
                }
            }
            // σ_a, σ_c ≥ floor + noise · h must be > 0 for R to be invertible.
            let min_sigma = sp.floor + sp.range_noise.min(sp.bearing_noise) * u.altitude;
            if min_sigma <= 0.0 {
                return bad(
                    key("sensor.floor"),
                    "must be > 0 when range_noise or bearing_noise is 0 (the measurement covariance would be singular)".into(),
                );
            }
            self.validate_sensing(j)?;
        }
        for (i, t) in self.targets.iter().enumerate() {
            let key = |k: &str| format!("target[{i}].{k}");
            if !t.mean.iter().all(|v| v.is_finite()) {
                return bad(key("x"), "the target state must be finite".into());
            }
            if !(t.process_noise.is_finite() && t.process_noise >= 0.0) {
                return bad(
                    key("process_noise"),
                    format!("must be finite and >= 0, got {}", t.process_noise),
                );
            }
            let c = &t.cov;
            let symmetric = (0..4).all(|r| (0..4).all(|k| c[(r, k)] == c[(k, r)]));
            if !(c.iter().all(|v| v.is_finite()) && symmetric && c.cholesky().is_some()) {
                return bad(
                    key("cov"),
                    "the covariance must be finite, symmetric and positive definite".into(),
                );
            }
        }
        self.validate_environment()?;
        if let Some(d) = &self.discrete {
            if d.accels.is_empty() {
                return bad("discrete.accels".into(), "must not be empty".into());
            }
            if d.banks.is_empty() {
                return bad("discrete.banks_deg".into(), "must not be empty".into());
            }
            for (j, u) in self.uavs.iter().enumerate() {
                for (i, &a) in d.accels.iter().enumerate() {
                    if a.is_nan() || a.abs() > u.limits.accel_max {
                        return bad(
                            format!("discrete.accels[{i}]"),
                            format!("|{a}| exceeds uav[{j}].accel_max = {}", u.limits.accel_max),
                        );
                    }
                }
                for (i, &b) in d.banks.iter().enumerate() {
                    if b.is_nan() || b.abs() > u.limits.bank_max {
                        return bad(
                            format!("discrete.banks_deg[{i}]"),
                            format!(
                                "|{}| exceeds uav[{j}].bank_max_deg = {}",
                                b.to_degrees(),
                                u.limits.bank_max.to_degrees()
                            ),
                        );
                    }
                }
            }
        }
        Ok(())
    }

    fn validate_environment(&self) -> Result<(), InputError> {
        let env = &self.environment;
        let bad = |key: String, msg: String| Err(InputError::new(key, msg));
        for (k, v) in [("wind.vx", env.wind.x), ("wind.vy", env.wind.y)] {
            if !v.is_finite() {
                return bad(k.into(), format!("must be finite, got {v}"));
            }
        }
        if !(env.min_separation.is_finite() && env.min_separation >= 0.0) {
            return bad(
                "constraints.min_separation".into(),
                format!("must be finite and >= 0, got {}", env.min_separation),
            );
        }
        for (i, o) in env.obstacles.iter().enumerate() {
            if !(o.center.x.is_finite() && o.center.y.is_finite()) {
                return bad(
                    format!("obstacle[{i}].x"),
                    "the centre must be finite".into(),
                );
            }
            if !(o.radius.is_finite() && o.radius > 0.0) {
                return bad(
                    format!("obstacle[{i}].radius"),
                    format!("must be finite and > 0, got {}", o.radius),
                );
            }
        }
        let starts: Vec<_> = self
            .uavs
            .iter()
            .map(|u| nalgebra::Vector2::new(u.state.x, u.state.y))
            .collect();
        if let Some((j, what)) = env.first_violation(&starts) {
            let detail = if let Some(i) = what
                .strip_prefix("obstacle[")
                .and_then(|r| r.strip_suffix(']'))
                .and_then(|r| r.parse::<usize>().ok())
            {
                let o = &env.obstacles[i];
                format!(
                    "the initial position is inside the no-fly disc {what} (distance {} m to its centre, radius {} m)",
                    (starts[j] - o.center).norm(),
                    o.radius
                )
            } else {
                let l: usize = what
                    .strip_prefix("uav[")
                    .and_then(|r| r.strip_suffix(']'))
                    .and_then(|r| r.parse().ok())
                    .unwrap_or(j);
                format!(
                    "the initial position is {} m from {what}, less than constraints.min_separation = {} m",
                    (starts[j] - starts[l]).norm(),
                    env.min_separation
                )
            };
            return bad(format!("uav[{j}]"), detail);
        }
        Ok(())
    }

    /// Number of decision variables of the continuous problem
    /// (`2 H` per UAV: acceleration and bank per step).
    pub fn dim(&self) -> usize {
        2 * self.horizon * self.uavs.len()
    }

    /// The physics of the problem (step length, gravity, environment): the
    /// one UAV step and sensor observation every solver and the closed loop
    /// use.
    pub fn physics(&self) -> Physics {
        Physics::new(self.dt, self.gravity).with_environment(&self.environment)
    }

    /// UAV positions at steps `1..=H` of `plan` (controls, spec §1), by
    /// step: `positions[k − 1][j]` is UAV `j` after `k` steps, through the
    /// one physics (wind included).
    pub fn plan_positions(&self, plan: &crate::plan::Plan) -> Vec<Vec<nalgebra::Vector2<f64>>> {
        let physics = self.physics();
        let mut states: Vec<UavState> = self.uavs.iter().map(|u| u.state).collect();
        (0..self.horizon)
            .map(|k| {
                for (j, u) in self.uavs.iter().enumerate() {
                    states[j] = physics.step_control(&states[j], plan.controls[j][k], &u.limits);
                }
                states
                    .iter()
                    .map(|s| nalgebra::Vector2::new(s.x, s.y))
                    .collect()
            })
            .collect()
    }

    /// Violation of `plan` (spec §9, v3): the largest over the steps
    /// `k = 0..H−1` of `r − dist(c, [p_jk, p_j,k+1])` over no-fly discs and
    /// UAVs and `d_min − (closest approach of UAVs j and l during step k)`
    /// over pairs, or 0 when the plan is feasible (see
    /// [`crate::model::environment::Environment::violation`]). `plan` must have this
    /// problem's shape ([`crate::plan::Plan::validate`]).
    pub fn violation(&self, plan: &crate::plan::Plan) -> f64 {
        if !self.environment.has_constraints() {
            return 0.0;
        }
        let mut from: Vec<nalgebra::Vector2<f64>> = self
            .uavs
            .iter()
            .map(|u| nalgebra::Vector2::new(u.state.x, u.state.y))
            .collect();
        let mut v: f64 = 0.0;
        for to in self.plan_positions(plan) {
            v = v.max(self.environment.violation(&from, &to));
            from = to;
        }
        v
    }

    /// The motion model of target `i`.
    pub fn target_model(&self, i: usize) -> TargetModel {
        TargetModel::new(self.dt, self.targets[i].process_noise)
    }

    /// Nominal (noise-free) means of target `i` at steps `1..=H`.
    pub fn nominal_means(&self, i: usize) -> Vec<Vector4<f64>> {
        let model = self.target_model(i);
        let mut m = self.targets[i].mean;
        (0..self.horizon)
            .map(|_| {
                m = model.propagate(&m);
                m
            })
            .collect()
    }

    /// Nominal ground positions `G ξ_{i,k}` of target `i` at steps `1..=H`
    /// (where the sensor models are evaluated).
    pub fn nominal_positions(&self, i: usize) -> Vec<nalgebra::Vector2<f64>> {
        self.nominal_means(i)
            .iter()
            .map(|m| nalgebra::Vector2::new(m[0], m[1]))
            .collect()
    }

    /// Lower and upper bounds of the flat control vector (layout of
    /// [`crate::plan::Plan::to_flat`]).
    pub fn control_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let mut lo = Vec::with_capacity(self.dim());
        let mut hi = Vec::with_capacity(self.dim());
        for uav in &self.uavs {
            for _ in 0..self.horizon {
                lo.extend([-uav.limits.accel_max, -uav.limits.bank_max]);
                hi.extend([uav.limits.accel_max, uav.limits.bank_max]);
            }
        }
        (lo, hi)
    }
}

/// Diagonal initial covariance from position and velocity standard deviations.
pub fn initial_cov(pos_std: f64, vel_std: f64) -> Matrix4<f64> {
    Matrix4::from_diagonal(&Vector4::new(
        pos_std * pos_std,
        pos_std * pos_std,
        vel_std * vel_std,
        vel_std * vel_std,
    ))
}

#[cfg(test)]
mod tests {
    use crate::scenario::Scenario;

    #[test]
    fn invariants_are_checked_at_construction() {
        let ok = Scenario::preset("team").unwrap().problem;
        assert!(ok.validate().is_ok());
        type Break = Box<dyn Fn(&mut super::Problem)>;
        let cases: Vec<(&str, Break)> = vec![
            ("horizon", Box::new(|p| p.horizon = 0)),
            ("dt", Box::new(|p| p.dt = 0.0)),
            ("gravity", Box::new(|p| p.gravity = f64::NAN)),
            ("uav", Box::new(|p| p.uavs.clear())),
            ("target", Box::new(|p| p.targets.clear())),
            ("uav[1].altitude", Box::new(|p| p.uavs[1].altitude = -1.0)),
            ("uav[0].speed", Box::new(|p| p.uavs[0].state.speed = 1e3)),
            (
                "uav[0].speed_min",
                Box::new(|p| p.uavs[0].limits.speed_min = 0.0),
            ),
            ("uav[0].x", Box::new(|p| p.uavs[0].state.x = f64::INFINITY)),
            (
                "uav[0].bank_max_deg",
                Box::new(|p| p.uavs[0].limits.bank_max = 2.0),
            ),
            (
                "uav[0].sensor.floor",
                Box::new(|p| {
                    p.uavs[0].sensor.floor = 0.0;
                    p.uavs[0].sensor.range_noise = 0.0;
                }),
            ),
            (
                "target[2].cov",
                Box::new(|p| p.targets[2].cov[(0, 0)] = -1.0),
            ),
            (
                "target[0].cov",
                Box::new(|p| p.targets[0].cov[(0, 1)] = 0.5),
            ),
            (
                "target[0].process_noise",
                Box::new(|p| p.targets[0].process_noise = -0.1),
            ),
            (
                "discrete.banks_deg[0]",
                Box::new(|p| p.discrete.as_mut().unwrap().banks[0] = 1.0),
            ),
            (
                "discrete.accels",
                Box::new(|p| p.discrete.as_mut().unwrap().accels.clear()),
            ),
        ];
        for (key, break_it) in cases {
            let mut p = ok.clone();
            break_it(&mut p);
            let e = p.validate().unwrap_err();
            assert_eq!(e.key, key, "{e}");
            let e = super::Problem::new(
                p.dt,
                p.horizon,
                p.gravity,
                p.objective,
                p.discrete.clone(),
                p.uavs.clone(),
                p.targets.clone(),
            )
            .unwrap_err();
            assert_eq!(e.key, key);
        }
    }
}
