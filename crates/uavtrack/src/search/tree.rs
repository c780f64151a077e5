//! The action tree of the discretised problem (spec §4) and its
//! pre-computations.
//!
//! Each UAV has `A = M N` actions per step (`M` accelerations × `N` banks,
//! accelerations outer, see [`crate::problem::DiscreteActions::action`]); with `n` UAVs a
//! node branches `B = A^n` ways over the *joint* actions, numbered
//! lexicographically with UAV 0 most significant:
//! `b = a_0 A^{n−1} + a_1 A^{n−2} + … + a_{n−1}`.
//!
//! A node at depth `k` is a joint action sequence `b_0 … b_{k−1}`; it
//! carries the UAV states `s_k` after those actions and, per (UAV, target)
//! pair, the measurement covariance `R_k` at the UAVs' positions and the
//! targets' nominal positions `G ξ_k`.
//!
//! **One-step delay.** Position and heading are updated with the speed and
//! heading *before* the step (spec §1), so the position at step `k` depends
//! on the actions `b_0 … b_{k−2}` only: all children of a node share their
//! position, their `R` and their posterior covariance. A node at depth `d`
//! therefore already determines the posterior `P_{d+1}` of its children;
//! the searches carry this *look-ahead* posterior with the node and the
//! cost `g = Σ_{k=1..d+1} c(P_k)`. For a node at depth `H − 1`, `g` is the
//! objective `J` of each of its `B` leaves (the last action never changes
//! `J`; among these tied leaves the lexicographically first, last action
//! 0, is reported).
//!
//! The covariances are kept packed ([`Sym4`]) and propagated with the
//! structure of `F = [[I, T I], [0, I]]`; the UAV step, the sensor model,
//! the fusion and the Kalman step are the ones of
//! [`crate::objective::NboObjective`] ([`crate::model::Physics`],
//! [`crate::filter::Fusion`], [`Sym4`]), so the objective of a leaf agrees
//! with `NboObjective::value` of its plan to rounding (≈ 1e-15 relative).

use crate::error::InputError;
use crate::filter::{Fusion, ObjectiveKind};
use crate::model::{Control, Physics, SensorParams, Sym2, UavLimits, UavState};
use crate::plan::Plan;
use crate::problem::Problem;
use nalgebra::Vector2;

/// Default node budget of the trees that are materialised or fully
/// enumerated: 50 million nodes (`Σ_{k=1..H} B^k`). The paper tree at
/// `H = 9` (12.1 M nodes) fits, `H = 10` (72.6 M) does not.
pub const DEFAULT_NODE_BUDGET: u64 = 50_000_000;

pub use crate::filter::sym4::Sym4;

/// A UAV of the tree.
#[derive(Debug, Clone)]
pub(crate) struct TreeUav {
    pub init: UavState,
    pub limits: UavLimits,
    pub altitude: f64,
    pub sensor: SensorParams,
}

/// A target of the tree.
#[derive(Debug, Clone)]
pub(crate) struct TreeTarget {
    /// Process noise `Q`, packed.
    pub q: Sym4,
    /// Prior covariance `P_0`, packed.
    pub p0: Sym4,
    /// Nominal positions `G ξ_k` at steps `1..=H` (index `k − 1`).
    pub positions: Vec<Vector2<f64>>,
}

/// The discretised problem: the action levels, the UAVs, the targets'
/// nominal trajectories, and the arithmetic every tree search shares.
#[derive(Debug, Clone)]
pub struct ActionTree {
    pub(crate) h: usize,
    pub(crate) dt: f64,
    /// The UAV step and the sensor observation.
    pub(crate) physics: Physics,
    /// How the UAVs' measurements are fused.
    pub(crate) fusion: Fusion,
    pub(crate) kind: ObjectiveKind,
    /// Actions per UAV, `A = M N`.
    pub(crate) n_act: usize,
    /// Joint actions per node, `B = A^n`.
    pub(crate) branching: usize,
    /// Controls of the per-UAV actions.
    pub(crate) controls: Vec<Control>,
    /// `g T tan φ` per action (the heading change is this over the speed).
    pub(crate) turn: Vec<f64>,
    /// Smallest and largest acceleration level.
    pub(crate) accel_range: (f64, f64),
    /// `g T tan φ` of the smallest and largest bank level.
    pub(crate) turn_range: (f64, f64),
    pub(crate) uavs: Vec<TreeUav>,
    pub(crate) targets: Vec<TreeTarget>,
    /// Per joint action, the per-UAV action indices (`B × n`).
    pub(crate) joint: Vec<u32>,
    /// No-fly discs and separation (spec §9).
    pub(crate) env: crate::model::environment::Environment,
    /// Whether `env` constrains positions; when not, no feasibility test is
    /// made anywhere (the searches run as without an environment).
    pub(crate) constrained: bool,
}

/// Largest number of joint actions per node the searches accept (their
/// per-depth buffers hold one entry per joint action).
pub const MAX_BRANCHING: usize = 1 << 20;

/// Largest memory the nodes a search or the MINLP export stores, and the
/// tree's own tables, may take (4 GiB). Every size is computed with checked
/// arithmetic and compared with this before anything is allocated.
pub const MAX_NODE_MEMORY: u64 = 4 << 30;

/// A byte count for messages (`> 1.8e19 B` when it overflowed).
pub(crate) fn fmt_bytes(b: u64) -> String {
    if b == u64::MAX {
        return "more than 1.8e19 bytes".into();
    }
    let gib = b as f64 / (1u64 << 30) as f64;
    if gib >= 0.1 {
        format!("{gib:.1} GiB")
    } else {
        format!("{:.1} MiB", b as f64 / (1u64 << 20) as f64)
    }
}

/// `nodes × bytes_per_node` if it does not overflow and is at most
/// [`MAX_NODE_MEMORY`]; otherwise an [`InputError`] naming `node_budget`
/// with the numbers (`what` says what the nodes are).
pub(crate) fn check_node_memory(
    nodes: u64,
    bytes_per_node: u64,
    what: &str,
) -> Result<u64, InputError> {
    match nodes.checked_mul(bytes_per_node) {
        Some(b) if b <= MAX_NODE_MEMORY => Ok(b),
        b => Err(InputError::new(
            "node_budget",
            format!(
                "{what}: {} nodes of {bytes_per_node} bytes need {}, more than the limit of {} GiB; lower --node-budget, the horizon or the number of action levels",
                super::exact::fmt_count(nodes),
                fmt_bytes(b.unwrap_or(u64::MAX)),
                MAX_NODE_MEMORY >> 30
            ),
        )),
    }
}

impl ActionTree {
    /// The tree of `problem`; needs its `[discrete]` section.
    pub fn new(problem: &Problem) -> Result<Self, InputError> {
        let disc = problem.discrete.as_ref().ok_or_else(|| {
            InputError::new(
                "discrete",
                "the tree solvers need a [discrete] section with the action levels (accels, banks_deg)",
            )
        })?;
        if disc.accels.is_empty() {
            return Err(InputError::new("discrete.accels", "must not be empty"));
        }
        if disc.banks.is_empty() {
            return Err(InputError::new("discrete.banks_deg", "must not be empty"));
        }
        if problem.horizon == 0 {
            return Err(InputError::new("horizon", "must be >= 1, got 0"));
        }
        if problem.uavs.is_empty() || problem.targets.is_empty() {
            return Err(InputError::new(
                "uav",
                "the tree needs at least one UAV and one target",
            ));
        }
        if let Some(j) = problem
            .uavs
            .iter()
            .position(|u| u.sensor.footprint.has_sector())
        {
            return Err(InputError::new(
                format!("uav[{j}].sensor.fov_deg"),
                "the tree solvers do not support a field of view narrower than 360 degrees yet (the coverage at step k turns on the heading after the action of step k - 1); use a continuous solver",
            ));
        }
        let n = problem.uavs.len();
        let a = disc.len();
        let branching = (a as u64)
            .checked_pow(u32::try_from(n).unwrap_or(u32::MAX))
            .filter(|&b| b <= MAX_BRANCHING as u64)
            .ok_or_else(|| {
                InputError::new(
                    "discrete",
                    format!(
                        "{a} actions per UAV and {n} UAVs give {a}^{n} joint actions per node, more than the {MAX_BRANCHING} the tree searches accept; use fewer levels"
                    ),
                )
            })? as usize;
        // The tree's own tables: the targets' nominal positions (H per
        // target) and the joint-action table (B × n), checked before
        // anything is allocated.
        let nt = problem.targets.len() as u64;
        let table_bytes = (problem.horizon as u64)
            .checked_mul(nt)
            .and_then(|x| x.checked_mul(16 + 32))
            .and_then(|x| x.checked_add((branching as u64).checked_mul(n as u64)?.checked_mul(4)?));
        match table_bytes {
            Some(b) if b <= MAX_NODE_MEMORY => {}
            b => {
                return Err(InputError::new(
                    "horizon",
                    format!(
                        "H = {} with {} target(s) and {branching} joint actions per node needs {} for the tree's tables, more than the limit of {} GiB",
                        problem.horizon,
                        nt,
                        fmt_bytes(b.unwrap_or(u64::MAX)),
                        MAX_NODE_MEMORY >> 30
                    ),
                ));
            }
        }
        let physics = problem.physics();
        let dt = physics.dt;
        let controls: Vec<Control> = (0..a).map(|i| disc.action(i)).collect();
        let turn = controls
            .iter()
            .map(|c| physics.turn(c.bank.tan()))
            .collect();
        let fold = |v: &[f64]| {
            v.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                    (lo.min(x), hi.max(x))
                })
        };
        let accel_range = fold(&disc.accels);
        let bank_range = fold(&disc.banks);
        let turn_range = (
            physics.turn(bank_range.0.tan()),
            physics.turn(bank_range.1.tan()),
        );
        let uavs = problem
            .uavs
            .iter()
            .map(|u| TreeUav {
                init: u.state,
                limits: u.limits,
                altitude: u.altitude,
                sensor: u.sensor,
            })
            .collect();
        let targets = (0..problem.targets.len())
            .map(|i| {
                let model = problem.target_model(i);
                TreeTarget {
                    q: *model.q(),
                    p0: Sym4::from_matrix(&problem.targets[i].cov),
                    positions: problem.nominal_positions(i),
                }
            })
            .collect();
        let mut joint = Vec::with_capacity(branching * n);
        for b in 0..branching {
            let mut rest = b;
            let start = joint.len();
            joint.resize(start + n, 0);
            for j in (0..n).rev() {
                joint[start + j] = (rest % a) as u32;
                rest /= a;
            }
        }
        Ok(Self {
            h: problem.horizon,
            dt,
            physics,
            fusion: Fusion::new(n),
            kind: problem.objective,
            n_act: a,
            branching,
            controls,
            turn,
            accel_range,
            turn_range,
            uavs,
            targets,
            joint,
            env: problem.environment.clone(),
            constrained: problem.environment.has_constraints(),
        })
    }

    /// Horizon `H` (depth of the leaves).
    pub fn horizon(&self) -> usize {
        self.h
    }

    /// Joint actions per node `B = (M N)^n`.
    pub fn branching(&self) -> usize {
        self.branching
    }

    /// Number of UAVs.
    pub fn n_uav(&self) -> usize {
        self.uavs.len()
    }

    /// Number of targets.
    pub fn n_target(&self) -> usize {
        self.targets.len()
    }

    /// Bytes of one node held by value by a search (UAV states and next
    /// positions, look-ahead posteriors, cost and depth, the action prefix
    /// of up to `H` steps and the bookkeeping of a heap entry), saturating.
    pub fn node_bytes(&self) -> u64 {
        let (n, nt, h) = (self.n_uav() as u64, self.n_target() as u64, self.h as u64);
        n.saturating_mul(48)
            .saturating_add(nt.saturating_mul(80))
            .saturating_add(h.saturating_mul(8))
            .saturating_add(3 * 24 + 8 + 8 + 40)
    }

    /// Whether the scenario has a no-fly disc or a separation (then the
    /// searches test every node's feasibility).
    pub fn is_constrained(&self) -> bool {
        self.constrained
    }

    /// Violation of one step (spec §9, v3) from the UAV positions `from`
    /// at its start to `to` at its end: the UAVs' segments against the
    /// no-fly discs and the pairs' closest approach during the step (0 when
    /// feasible, always 0 without constraints).
    #[inline]
    pub(crate) fn step_violation(&self, from: &[Vector2<f64>], to: &[Vector2<f64>]) -> f64 {
        if self.constrained {
            self.env.violation(from, to)
        } else {
            0.0
        }
    }

    /// Violation (spec §9) of a joint action sequence: the largest over the
    /// steps `0..H−1` of the violation of the step's segments (0 without
    /// constraints).
    pub fn violation_of(&self, actions: &[usize]) -> f64 {
        if !self.constrained {
            return 0.0;
        }
        let n = self.uavs.len();
        let mut states: Vec<UavState> = self.uavs.iter().map(|u| u.init).collect();
        let mut v: f64 = 0.0;
        for &b in actions.iter().take(self.h) {
            let from: Vec<Vector2<f64>> = states.iter().map(|s| Vector2::new(s.x, s.y)).collect();
            let next: Vec<Vector2<f64>> = states.iter().map(|s| self.next_position(s)).collect();
            v = v.max(self.env.violation(&from, &next));
            for j in 0..n {
                states[j] = self.step(&states[j], next[j], j, self.uav_action(b, j));
            }
        }
        v
    }

    /// Nodes at depth `k`, `B^k` (saturating at `u64::MAX`).
    pub fn nodes_at_depth(&self, k: usize) -> u64 {
        sat_pow(self.branching as u64, k)
    }

    /// Nodes of the full tree below the root, `Σ_{k=1..H} B^k` (saturating).
    pub fn total_nodes(&self) -> u64 {
        (1..=self.h).fold(0u64, |s, k| s.saturating_add(self.nodes_at_depth(k)))
    }

    /// Leaves of the full tree, `B^H` (saturating).
    pub fn total_leaves(&self) -> u64 {
        self.nodes_at_depth(self.h)
    }

    /// Action of UAV `j` in joint action `b`.
    #[inline]
    pub fn uav_action(&self, b: usize, j: usize) -> usize {
        self.joint[b * self.uavs.len() + j] as usize
    }

    /// The plan of a joint action sequence (`H` joint actions, one per step).
    pub fn plan_of(&self, actions: &[usize]) -> Plan {
        let controls = (0..self.uavs.len())
            .map(|j| {
                actions
                    .iter()
                    .map(|&b| self.controls[self.uav_action(b, j)])
                    .collect()
            })
            .collect();
        Plan { controls }
    }

    /// UAV state after one step with action `a` from `s`, whose next
    /// position is `next` ([`Physics::complete_step`] with the clamped speed
    /// and `g T tan φ` pre-computed).
    #[inline]
    pub(crate) fn step(&self, s: &UavState, next: Vector2<f64>, j: usize, a: usize) -> UavState {
        let lim = &self.uavs[j].limits;
        let (v, _) = lim.speed_after(s.speed, self.controls[a].accel, self.dt);
        self.physics.complete_step(s, next, v, self.turn[a])
    }

    /// Position one step after `s` (it does not depend on the action).
    #[inline]
    pub(crate) fn next_position(&self, s: &UavState) -> Vector2<f64> {
        self.physics.next_position(s).0
    }

    /// The planning covariance (spec §10: `R / Pd`, packed) of UAV `j` at
    /// `pos` with heading `heading` for target `i` at step `k` (1-based), or
    /// `None` when the UAV does not cover the target.
    #[inline]
    fn planning_noise(
        &self,
        j: usize,
        pos: Vector2<f64>,
        heading: f64,
        i: usize,
        k: usize,
    ) -> Option<Sym2> {
        let u = &self.uavs[j];
        self.physics
            .observe(
                &u.sensor,
                u.altitude,
                pos,
                heading,
                self.targets[i].positions[k - 1],
            )
            .map(|r| Physics::expected_noise(&u.sensor, r))
    }

    /// Sensor term ([`Fusion::term`]) of UAV `j` at `pos` with heading
    /// `heading` for target `i` at step `k` (1-based): `R / Pd` when there
    /// is one UAV, `Pd R⁻¹` otherwise (packed), `None` when the UAV does not
    /// cover the target. (The tree refuses sector footprints, so the
    /// heading does not change the coverage; callers pass the heading they
    /// have.)
    #[inline]
    pub(crate) fn sensor_term(
        &self,
        j: usize,
        pos: Vector2<f64>,
        heading: f64,
        i: usize,
        k: usize,
    ) -> Option<Sym2> {
        self.fusion.term(self.planning_noise(j, pos, heading, i, k))
    }

    /// Effective measurement covariance ([`Fusion::r_eff`]) from the
    /// per-UAV sensor terms of [`Self::sensor_term`] (`terms(j)` for UAV `j`).
    #[inline]
    pub(crate) fn effective_r(&self, terms: impl Fn(usize) -> Option<Sym2>) -> Option<Sym2> {
        self.fusion.r_eff((0..self.uavs.len()).map(terms))
    }

    /// Information `Σ_j Pd_j R_j⁻¹` (packed) of UAV states `pos(j)`
    /// (position, heading) for target `i` at step `k` (what the MINLP export
    /// adds through the binaries); UAVs that do not cover the target add
    /// nothing.
    pub(crate) fn information(
        &self,
        pos: impl Fn(usize) -> (Vector2<f64>, f64),
        i: usize,
        k: usize,
    ) -> Sym2 {
        let mut w = [0.0; 3];
        for j in 0..self.uavs.len() {
            let (p, heading) = pos(j);
            if let Some(r) = self.planning_noise(j, p, heading, i, k) {
                let t = crate::model::sensor::inverse_sym2(r);
                w[0] += t[0];
                w[1] += t[1];
                w[2] += t[2];
            }
        }
        w
    }

    /// `Σ_{j,i} tr(R_{ij})` of UAV states `pos(j)` (position, heading) at
    /// step `k`, over the covering pairs and with the planning covariance
    /// `R / Pd` (spec §10): the score of the pruning rules.
    pub(crate) fn trace_r(&self, pos: impl Fn(usize) -> (Vector2<f64>, f64), k: usize) -> f64 {
        let mut s = 0.0;
        for j in 0..self.uavs.len() {
            let (p, heading) = pos(j);
            for i in 0..self.targets.len() {
                if let Some(r) = self.planning_noise(j, p, heading, i, k) {
                    s += r[0] + r[2];
                }
            }
        }
        s
    }

    /// Objective `J` of a joint action sequence by a direct forward pass
    /// (the tree's own arithmetic; used by tests and the hybrid solver).
    pub fn objective_of(&self, actions: &[usize]) -> f64 {
        let n = self.uavs.len();
        let mut states: Vec<UavState> = self.uavs.iter().map(|u| u.init).collect();
        let mut posts: Vec<Sym4> = self.targets.iter().map(|t| t.p0).collect();
        let mut j_total = 0.0;
        for k in 1..=self.h {
            // Positions at step k from the states at k − 1, then the action
            // of step k − 1 moves speed and heading.
            let next: Vec<Vector2<f64>> = states.iter().map(|s| self.next_position(s)).collect();
            let b = actions[k - 1];
            for j in 0..n {
                states[j] = self.step(&states[j], next[j], j, self.uav_action(b, j));
            }
            for (i, t) in self.targets.iter().enumerate() {
                let r = self.effective_r(|j| self.sensor_term(j, next[j], states[j].heading, i, k));
                posts[i] = posts[i].predict(self.dt, &t.q).update(r);
                j_total += posts[i].cost(self.kind);
            }
        }
        j_total
    }
}

/// `b^k`, saturating at `u64::MAX`.
pub(crate) fn sat_pow(b: u64, k: usize) -> u64 {
    let mut r: u64 = 1;
    for _ in 0..k {
        r = r.saturating_mul(b);
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objective::{NboObjective, Parametrization};
    use crate::scenario::Scenario;

    #[test]
    fn joint_actions_are_lexicographic_uav0_most_significant() {
        let s = Scenario::preset("team").unwrap();
        let t = ActionTree::new(&s.problem).unwrap();
        assert_eq!(t.branching(), 9);
        let pairs: Vec<(usize, usize)> = (0..9)
            .map(|b| (t.uav_action(b, 0), t.uav_action(b, 1)))
            .collect();
        assert_eq!(pairs[0], (0, 0));
        assert_eq!(pairs[1], (0, 1));
        assert_eq!(pairs[3], (1, 0));
        assert_eq!(pairs[8], (2, 2));
    }

    #[test]
    fn objective_of_matches_nbo_objective() {
        for name in ["paper", "team"] {
            let s = Scenario::preset(name).unwrap();
            let t = ActionTree::new(&s.problem).unwrap();
            let mut obj = NboObjective::new(&s.problem);
            for seed in 0..5usize {
                let actions: Vec<usize> = (0..t.horizon())
                    .map(|k| (k * 7 + seed * 3 + k * k) % t.branching())
                    .collect();
                let plan = t.plan_of(&actions);
                let jn = obj.value(&plan.to_flat(), Parametrization::Controls);
                let jt = t.objective_of(&actions);
                assert!((jn - jt).abs() <= 1e-12 * jn, "{name}: {jn} vs {jt}");
            }
        }
    }

    #[test]
    fn huge_sizes_are_refused_before_allocating() {
        // A horizon whose tables cannot be held: an input error naming the
        // horizon, not a capacity-overflow panic.
        let mut s = Scenario::preset("paper").unwrap();
        s.problem.horizon = 1 << 62;
        let e = ActionTree::new(&s.problem).unwrap_err();
        assert_eq!(e.key, "horizon", "{e}");
        // Node memory: checked product, overflow included.
        assert!(check_node_memory(1000, 300, "x").is_ok());
        let e = check_node_memory(u64::MAX, 300, "the export").unwrap_err();
        assert_eq!(e.key, "node_budget");
        assert!(e.message.contains("1.8e19"), "{}", e.message);
        let e = check_node_memory(MAX_NODE_MEMORY, 2, "x").unwrap_err();
        assert_eq!(e.key, "node_budget");
        // The search buffers of a long horizon overflow nothing either.
        let mut s = Scenario::preset("team").unwrap();
        s.problem.horizon = 1 << 40;
        let t = ActionTree::new(&s.problem);
        if let Ok(t) = t {
            assert!(crate::search::expand::check_buffers(&t, t.horizon() - 1).is_err());
        }
        // The MINLP export with an unlimited node budget refuses by memory.
        let s = Scenario::preset("paper").unwrap().with_horizon(30).unwrap();
        let opts = crate::minlp::ExportOptions {
            node_budget: u64::MAX,
            ..crate::minlp::ExportOptions::default()
        };
        let e = crate::minlp::minlp_lp(&s.problem, &opts).unwrap_err();
        match e {
            crate::Error::Input(e) => assert_eq!(e.key, "node_budget", "{e}"),
            other => panic!("expected an input error, got {other}"),
        }
    }

    #[test]
    fn missing_discrete_section_is_an_input_error() {
        let mut s = Scenario::preset("paper").unwrap();
        s.problem.discrete = None;
        let e = ActionTree::new(&s.problem).unwrap_err();
        assert_eq!(e.key, "discrete");
    }
}
