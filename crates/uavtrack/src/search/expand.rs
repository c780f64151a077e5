//! Node expansion: the kernel every search shares.
//!
//! A node at depth `d` is held as its UAV states `s_d`, the UAVs' positions
//! at step `d + 1` (fixed by `s_d`), its posteriors `P_{d+ℓ}` (one per
//! target; `ℓ` = [`ActionTree::lead`]: 1, the look-ahead posterior, or 0
//! with a sector footprint) and its cost `g = Σ_{k=1..d+ℓ} c(P_k)` (see
//! [`super::tree`]). Expanding it generates its `B` children at depth
//! `d + 1` with their posteriors `P_{d+1+ℓ}`: the sensor terms at the
//! children's positions at step `d + 2` (look-ahead), or at step `d + 1`
//! from each child's own position and heading (sector footprints). The
//! per-UAV parts (kinematics, sensor terms, reachable sets) are computed
//! once per UAV action and combined per joint action, and the prediction
//! `F P_{d+ℓ} Fᵀ + Q` is shared by all children.

use super::bound::{NO_INFORMATION, RootBound};
use super::tree::{ActionTree, Sym4};
use crate::model::{Sym2, UavState};
use nalgebra::Vector2;

/// The children of one node, with their look-ahead posteriors and costs.
#[derive(Debug, Clone)]
pub(crate) struct Children {
    /// Depth of the children.
    pub depth: usize,
    /// Per-UAV child states, index `j A + a`.
    pub ustate: Vec<UavState>,
    /// Their positions at step `depth + 1`.
    pub unext: Vec<Vector2<f64>>,
    /// Sensor terms at step `depth + lead`, index `(j A + a) n_target + i`.
    uterm: Vec<Option<Sym2>>,
    /// Information bounds, index `((j A + a) S + (k − depth − 1 − lead)) n_target + i`
    /// with `S = H − depth − lead` future steps.
    uiota: Vec<[f64; 3]>,
    iota_ready: bool,
    /// Prediction of the parent's look-ahead posteriors (per target).
    preds: Vec<Sym4>,
    /// Posteriors `P_{depth+lead}` per joint child, index `b n_target + i`.
    pub posts: Vec<Sym4>,
    /// Costs `g` per joint child.
    pub g: Vec<f64>,
    /// Lower bounds per joint child (NaN until computed).
    pub lb: Vec<f64>,
    /// Whether `lb` was evaluated to the end (not stopped early).
    pub lb_complete: Vec<bool>,
    /// Scratch posteriors of the bound (per target).
    scratch: Vec<Sym4>,
    /// Visiting order (joint action indices).
    pub order: Vec<u32>,
    /// Violation (spec §9) of the path to each joint child, its positions
    /// at step `depth + 1` included (at most step `H`): the parent's
    /// violation or more; all 0 without constraints. A child with a
    /// violation `> 0` is infeasible, and so is its subtree.
    pub viol: Vec<f64>,
    /// Scratch positions of one joint child.
    pos: Vec<Vector2<f64>>,
    /// Whether the bounds of a sector use its wedge cover (default; the
    /// beam sets `false` and ranks by the bound over the whole reachable
    /// disc, see [`super::bound`]).
    pub wedge: bool,
}

/// Largest memory the per-depth child buffers of a search may take (1 GiB).
pub(crate) const MAX_BUFFER_BYTES: u64 = 1 << 30;

/// Bytes of one [`Children`] buffer of `tree` (checked arithmetic:
/// `u64::MAX` when the count overflows).
pub(crate) fn children_bytes(tree: &ActionTree) -> u64 {
    let (n, a, nt, b, h) = (
        tree.n_uav() as u64,
        tree.n_act as u64,
        tree.n_target() as u64,
        tree.branching as u64,
        tree.h as u64,
    );
    let bytes = || -> Option<u64> {
        // State, position, sensor terms and the information bounds of the
        // remaining steps, per UAV action.
        let per_uav_action = h
            .checked_mul(nt)?
            .checked_mul(24)?
            .checked_add(nt.checked_mul(32)?)?
            .checked_add(48)?;
        // Look-ahead posteriors, cost, bound, flag and order, per child.
        let per_child = nt.checked_mul(80)?.checked_add(21)?;
        n.checked_mul(a)?
            .checked_mul(per_uav_action)?
            .checked_add(b.checked_mul(per_child)?)
    };
    bytes().unwrap_or(u64::MAX)
}

/// Refuses a search needing `levels` child buffers over [`MAX_BUFFER_BYTES`]
/// (before any of them is allocated).
pub(crate) fn check_buffers(
    tree: &ActionTree,
    levels: usize,
) -> Result<(), crate::error::InputError> {
    let bytes = children_bytes(tree).saturating_mul(levels as u64);
    if bytes > MAX_BUFFER_BYTES {
        return Err(crate::error::InputError::new(
            "discrete",
            format!(
                "{} joint actions per node over H = {} need {} of search buffers (limit {} GiB); use fewer action levels or UAVs, or a shorter horizon",
                tree.branching,
                tree.h,
                super::tree::fmt_bytes(bytes),
                MAX_BUFFER_BYTES >> 30
            ),
        ));
    }
    Ok(())
}

impl Children {
    /// Buffers for the children of one node of `tree`.
    pub fn new(tree: &ActionTree) -> Self {
        let (n, a, nt, b, h) = (
            tree.n_uav(),
            tree.n_act,
            tree.n_target(),
            tree.branching,
            tree.h,
        );
        Self {
            depth: 0,
            ustate: vec![tree.uavs[0].init; n * a],
            unext: vec![Vector2::zeros(); n * a],
            uterm: vec![None; n * a * nt],
            uiota: vec![[0.0; 3]; n * a * h * nt],
            iota_ready: false,
            preds: vec![Sym4::default(); nt],
            posts: vec![Sym4::default(); b * nt],
            g: vec![0.0; b],
            lb: vec![f64::NAN; b],
            lb_complete: vec![false; b],
            scratch: vec![Sym4::default(); nt],
            order: (0..b as u32).collect(),
            viol: vec![0.0; b],
            pos: vec![Vector2::zeros(); n],
            wedge: true,
        }
    }

    /// Copies child `b` into `node`.
    pub fn node(&self, tree: &ActionTree, b: usize, node: &mut Node) {
        let (n, a, nt) = (tree.n_uav(), tree.n_act, tree.n_target());
        for j in 0..n {
            let idx = j * a + tree.uav_action(b, j);
            node.states[j] = self.ustate[idx];
            node.next[j] = self.unext[idx];
        }
        node.posts
            .copy_from_slice(&self.posts[b * nt..(b + 1) * nt]);
        node.g = self.g[b];
        node.viol = self.viol[b];
        node.depth = self.depth;
    }
}

/// One node held by value (the root, or a node of a beam).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Node {
    /// Depth `d`.
    pub depth: usize,
    /// UAV states `s_d`.
    pub states: Vec<UavState>,
    /// UAV positions at step `d + 1`.
    pub next: Vec<Vector2<f64>>,
    /// Posteriors `P_{d+lead}` per target.
    pub posts: Vec<Sym4>,
    /// `g = Σ_{k=1..d+lead} c(P_k)`.
    pub g: f64,
    /// Violation (spec §9) of the steps `0..=d` (the segments up to the
    /// positions at step `d + 1`, at most `H`); 0 when feasible or without
    /// constraints.
    pub viol: f64,
}

impl ActionTree {
    /// The root (depth 0) with its look-ahead posteriors `P_1`, or `P_0`
    /// with a sector footprint.
    pub(crate) fn root(&self) -> Node {
        let states: Vec<UavState> = self.uavs.iter().map(|u| u.init).collect();
        let next: Vec<Vector2<f64>> = states.iter().map(|s| self.next_position(s)).collect();
        let mut g = 0.0;
        let posts = if self.lookahead {
            self.targets
                .iter()
                .enumerate()
                .map(|(i, t)| {
                    let r =
                        self.effective_r(|j| self.sensor_term(j, next[j], states[j].heading, i, 1));
                    let p = t.p0.predict(self.dt, &t.q).update(r);
                    g += p.cost(self.kind);
                    p
                })
                .collect()
        } else {
            self.targets.iter().map(|t| t.p0).collect()
        };
        let from: Vec<Vector2<f64>> = states.iter().map(|s| Vector2::new(s.x, s.y)).collect();
        let viol = self.step_violation(&from, &next);
        Node {
            depth: 0,
            states,
            next,
            posts,
            g,
            viol,
        }
    }

    /// Generates the children of `node` (depth `d <` [`Self::final_depth`])
    /// into `out`.
    pub(crate) fn expand(&self, node: &Node, out: &mut Children) {
        let (n, a, nt) = (self.n_uav(), self.n_act, self.n_target());
        let d = node.depth;
        debug_assert!(d < self.final_depth());
        out.depth = d + 1;
        out.iota_ready = false;
        for j in 0..n {
            for act in 0..a {
                let idx = j * a + act;
                let s = self.step(&node.states[j], node.next[j], j, act);
                let next = self.next_position(&s);
                out.ustate[idx] = s;
                out.unext[idx] = next;
                if self.lookahead {
                    for i in 0..nt {
                        out.uterm[idx * nt + i] = self.sensor_term(j, next, s.heading, i, d + 2);
                    }
                } else {
                    // The child's own measurement at step d + 1: its
                    // position (the parent's next) and its heading.
                    for i in 0..nt {
                        out.uterm[idx * nt + i] =
                            self.sensor_term(j, node.next[j], s.heading, i, d + 1);
                    }
                }
            }
        }
        for (i, t) in self.targets.iter().enumerate() {
            out.preds[i] = node.posts[i].predict(self.dt, &t.q);
        }
        for b in 0..self.branching {
            let mut g = node.g;
            // Per-UAV actions of joint action `b`, looked up once.
            let joint = &self.joint[b * n..(b + 1) * n];
            for i in 0..nt {
                let r = self.fusion.r_eff(
                    joint
                        .iter()
                        .enumerate()
                        .map(|(j, &aj)| out.uterm[(j * a + aj as usize) * nt + i]),
                );
                let p = out.preds[i].update(r);
                g += p.cost(self.kind);
                out.posts[b * nt + i] = p;
            }
            out.g[b] = g;
            out.lb[b] = f64::NAN;
        }
        if self.constrained && d + 1 == self.h {
            // Leaves at depth H (sector footprints): no step after them.
            out.viol[..self.branching].fill(node.viol);
        } else if self.constrained {
            for b in 0..self.branching {
                let joint = &self.joint[b * n..(b + 1) * n];
                for (j, &aj) in joint.iter().enumerate() {
                    out.pos[j] = out.unext[j * a + aj as usize];
                }
                out.viol[b] = node.viol.max(self.env.violation(&node.next, &out.pos));
            }
        }
    }

    /// The least-violating leaf found greedily: from the root, the child of
    /// smallest violation, then smallest `g` (ties: the lowest joint
    /// action), down to [`Self::final_depth`]; returns its actions (padded
    /// with action 0 to `H`), `J` and violation. What a search returns when
    /// it found no feasible leaf.
    pub(crate) fn least_violating(&self) -> (Vec<usize>, f64, f64) {
        let mut node = self.root();
        let mut path = Vec::with_capacity(self.h);
        if self.final_depth() >= 1 {
            let mut ch = Children::new(self);
            loop {
                let d = node.depth;
                self.expand(&node, &mut ch);
                let key = |b: usize| (ch.viol[b], ch.g[b]);
                let best = (0..self.branching).fold(0, |m, b| {
                    let (x, y) = (key(b), key(m));
                    if x.0 < y.0 || (x.0 == y.0 && x.1 < y.1) {
                        b
                    } else {
                        m
                    }
                });
                path.push(best);
                ch.node(self, best, &mut node);
                if d + 1 == self.final_depth() {
                    break;
                }
            }
        }
        path.resize(self.h, 0);
        (path, node.g, node.viol)
    }

    /// Lower bound of `J` over the leaves below child `b` of `ch` (see
    /// [`ActionTree::bound_below`]; the evaluation may stop early once the
    /// bound exceeds `thr`). Cached per child: a cached bound is returned
    /// when it is complete or already exceeds `thr`.
    pub(crate) fn child_bound(
        &self,
        ch: &mut Children,
        b: usize,
        root: &RootBound,
        thr: f64,
    ) -> f64 {
        let lb = ch.lb[b];
        if !lb.is_nan() && (ch.lb_complete[b] || lb > thr) {
            return lb;
        }
        let (n, a, nt) = (self.n_uav(), self.n_act, self.n_target());
        let d = ch.depth;
        if d >= self.final_depth() {
            ch.lb[b] = ch.g[b];
            ch.lb_complete[b] = true;
            return ch.g[b];
        }
        let (lead, steps) = (self.lead(), self.final_depth() - d);
        if !ch.iota_ready {
            for idx in 0..n * a {
                let j = idx / a;
                let (s, next) = (ch.ustate[idx], ch.unext[idx]);
                let base = idx * steps * nt;
                self.info_bounds(
                    j,
                    &s,
                    next,
                    d,
                    ch.wedge,
                    &mut ch.uiota[base..base + steps * nt],
                );
            }
            ch.iota_ready = true;
        }
        let uiota = &ch.uiota;
        let joint = &self.joint[b * n..(b + 1) * n];
        let info = |k: usize, i: usize| {
            if n == 1 {
                return uiota[(joint[0] as usize * steps + (k - d - 1 - lead)) * nt + i];
            }
            let mut s = [0.0; 3];
            for (j, &aj) in joint.iter().enumerate() {
                let w = uiota[(((j * a) + aj as usize) * steps + (k - d - 1 - lead)) * nt + i];
                s[0] += w[0];
                s[1] += w[1];
                s[2] += w[2];
            }
            s
        };
        let lb = self.bound_below(
            d,
            ch.g[b],
            &ch.posts[b * nt..(b + 1) * nt],
            info,
            root,
            thr,
            &mut ch.scratch,
        );
        ch.lb[b] = lb;
        ch.lb_complete[b] = lb <= thr;
        lb
    }

    /// Whether no leaf below child `b` of `ch` (its bound evaluated) gets
    /// any measurement: every information bound of its UAVs over the
    /// remaining steps is [`NO_INFORMATION`] (no reachable state covers or
    /// sees any target). Then every leaf below has the objective
    /// [`Self::blind_objective`].
    pub(crate) fn blind_below(&self, ch: &Children, b: usize) -> bool {
        let (n, a, nt) = (self.n_uav(), self.n_act, self.n_target());
        let d = ch.depth;
        if !ch.iota_ready || d >= self.final_depth() {
            return false;
        }
        let len = (self.final_depth() - d) * nt;
        let joint = &self.joint[b * n..(b + 1) * n];
        joint.iter().enumerate().all(|(j, &aj)| {
            let base = (j * a + aj as usize) * len;
            ch.uiota[base..base + len]
                .iter()
                .all(|w| *w == NO_INFORMATION)
        })
    }

    /// `J` of every leaf below a node at depth `d` with cost `g` and
    /// posteriors `posts` when no measurement is taken below it
    /// ([`Self::blind_below`]): the predictions alone, with the arithmetic
    /// of [`Self::expand`] (so the value is that of each such leaf, bit for
    /// bit).
    pub(crate) fn blind_objective(&self, d: usize, g: f64, posts: &[Sym4]) -> f64 {
        let mut g = g;
        let mut p = posts.to_vec();
        for _ in (d + 1 + self.lead())..=self.h {
            for (i, t) in self.targets.iter().enumerate() {
                p[i] = p[i].predict(self.dt, &t.q).update(None);
                g += p[i].cost(self.kind);
            }
        }
        g
    }

    /// Complete lower bound of `J` over the leaves below `node`.
    #[cfg(test)]
    pub(crate) fn node_bound(&self, node: &Node, root: &RootBound) -> f64 {
        let (n, nt) = (self.n_uav(), self.n_target());
        let d = node.depth;
        if d >= self.final_depth() {
            return node.g;
        }
        let (lead, steps) = (self.lead(), self.final_depth() - d);
        let mut iota = vec![[0.0; 3]; steps * nt];
        let mut scratch = vec![[0.0; 3]; steps * nt];
        for j in 0..n {
            self.info_bounds(j, &node.states[j], node.next[j], d, true, &mut scratch);
            for (x, y) in iota.iter_mut().zip(&scratch) {
                for (p, q) in x.iter_mut().zip(y) {
                    *p += q;
                }
            }
        }
        let mut posts = vec![Sym4::default(); nt];
        self.bound_below(
            d,
            node.g,
            &node.posts,
            |k, i| iota[(k - d - 1 - lead) * nt + i],
            root,
            f64::INFINITY,
            &mut posts,
        )
    }
}
