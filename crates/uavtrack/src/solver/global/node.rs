//! Nodes of the spatial branch-and-bound and the branching rule.
//!
//! A node is a box `[ℓ, υ]` of the flat control vector with its lower bound
//! and per-step bound terms (inherited as floors by its children). Nodes
//! are ordered best bound first (smallest bound; ties by creation order, so
//! the search is deterministic).

use std::cmp::Ordering;

/// One open node.
#[derive(Debug, Clone)]
pub(crate) struct Node {
    /// Lower bound of `J` over the box.
    pub lb: f64,
    /// Creation index (tie-break; unique).
    pub id: u64,
    /// Depth in the search tree (root 0).
    pub depth: u32,
    /// The variable to split next, chosen when the box was bounded
    /// (`u32::MAX`: the [`Branching`] rule decides).
    pub hint: u32,
    /// Whether the box was bounded again with the Taylor model when it
    /// first came up for expansion.
    pub refined: bool,
    /// `[lo (dim), hi (dim), terms (H n_t)]`.
    pub data: Box<[f64]>,
}

impl Node {
    pub fn lo(&self, dim: usize) -> &[f64] {
        &self.data[..dim]
    }
    pub fn hi(&self, dim: usize) -> &[f64] {
        &self.data[dim..2 * dim]
    }
    pub fn terms(&self, dim: usize) -> &[f64] {
        &self.data[2 * dim..]
    }
    /// Bytes one node of this shape occupies (heap entry and data), for
    /// the memory estimate of the node budget.
    pub fn bytes(len: usize) -> usize {
        std::mem::size_of::<Node>() + len * std::mem::size_of::<f64>()
    }
}

impl PartialEq for Node {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Node {}
impl PartialOrd for Node {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Node {
    /// Reversed so that `BinaryHeap` (a max-heap) pops the smallest bound,
    /// then the oldest node.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .lb
            .total_cmp(&self.lb)
            .then_with(|| other.id.cmp(&self.id))
    }
}

/// Branching rule: which variable of a box to split.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Branching {
    /// `widest`: the variable whose interval contributes most to the radii
    /// of the reachable discs (its half-width times the lever arm
    /// `Σ_{n>k+1} (n − k − 1)` of the later steps, accelerations through
    /// `T²`, banks through `g T² (tan φ⁺ − tan φ⁻)/2`); ties to the
    /// earliest step. The default.
    Widest,
    /// `earliest`: the earliest step with a variable whose score (as for
    /// `widest`) is at least a tenth of the largest; of its two variables
    /// the one with the larger score.
    Earliest,
}

impl Branching {
    /// Every rule.
    pub const ALL: &'static [Branching] = &[Branching::Widest, Branching::Earliest];

    /// Name in settings and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Branching::Widest => "widest",
            Branching::Earliest => "earliest",
        }
    }
}

/// Lever arm `Σ_{n=k+2}^{H} (n − k − 1)` of the controls of step `k`:
/// how many later position steps their effect accumulates over.
pub(crate) fn lever(h: usize, k: usize) -> f64 {
    if k + 2 > h {
        0.0
    } else {
        let m = (h - k - 1) as f64;
        0.5 * m * (m + 1.0)
    }
}

/// Scores of every variable of the box (0 for variables `J` ignores: the
/// last step's controls), written into `out`.
pub(crate) fn scores(lo: &[f64], hi: &[f64], h: usize, dt: f64, g: f64, out: &mut [f64]) {
    for (i, s) in out.iter_mut().enumerate() {
        let k = (i / 2) % h;
        let l = lever(h, k);
        *s = if i % 2 == 0 {
            0.5 * (hi[i] - lo[i]) * dt * dt * l
        } else {
            0.5 * g * dt * dt * (hi[i].tan() - lo[i].tan()) * l
        };
    }
}
