//! Feasible sets of the continuous solvers and their exact Euclidean
//! projections.
//!
//! # The speed tube
//!
//! In the speeds parametrisation ([`crate::Parametrization::Speeds`]) the
//! decision vector of UAV `j` holds the speeds `V_1..V_H` after each step and
//! the banks `φ_0..φ_{H-1}`. The clamped model can fly exactly the speed
//! sequences of the *speed tube*
//!
//! ```text
//! 𝒱 = { V ∈ ℝ^H : V_min ≤ V_k ≤ V_max,  |V_k − V_{k−1}| ≤ c },  c = a_max T,
//! ```
//!
//! with `V_0` the current speed, so the feasible set is `𝒱 × [−φ_max, φ_max]^H`
//! per UAV. Its Euclidean projection is the chain-structured QP
//! `min_{V∈𝒱} Σ_k (V_k − y_k)²`, solved exactly by dynamic programming over
//! convex piecewise-quadratic value functions:
//!
//! ```text
//! f_1(v) = (v − y_1)²                      on D_1 = [V_min, V_max] ∩ [V_0 − c, V_0 + c]
//! f_k(v) = (v − y_k)² + min_{|u−v|≤c} f_{k−1}(u)   on D_k = [V_min, V_max] ∩ (D_{k−1} ± c)
//! ```
//!
//! If `m_{k−1}` minimises `f_{k−1}`, the inner minimum is `f_{k−1}(v + c)`
//! left of `m_{k−1} − c`, `f_{k−1}(m_{k−1})` on `[m_{k−1} − c, m_{k−1} + c]` and
//! `f_{k−1}(v − c)` to the right: the derivative of `f_k` is piecewise linear
//! and non-decreasing, with at most two new breakpoints per stage. Then
//! `V_H = m_H` and `V_{k−1} = clamp(m_{k−1}, V_k − c, V_k + c)`. The cost is
//! `O(H²)` in the worst case (`O(H)` breakpoints per stage), no iteration and
//! no tolerance: the result is the exact minimiser up to rounding. A point
//! already in the tube is returned unchanged after an `O(H)` check.
//!
//! # Faces
//!
//! The local solvers also need the face of the feasible set a point lies on
//! ([`FeasibleSet::face`]): which variables can move and which move
//! together. In the tube, speeds linked by an active difference constraint
//! `|V_k − V_{k−1}| = c` form a block that moves rigidly; a block touching a
//! speed bound, or linked to the fixed `V_0`, cannot move. The face's
//! tangent space is spanned by the indicator vectors of the free groups.

use std::cell::RefCell;

use crate::problem::Problem;

/// Relative tolerance for deciding that a constraint is active at a point
/// returned by a projection (the projection lands on constraints up to a few
/// rounding errors).
const ACTIVE_TOL: f64 = 1e-9;

/// Group id of a variable that cannot move on the current face.
pub(crate) const FIXED: usize = usize::MAX;

/// A closed convex set with an exact Euclidean projection and face
/// identification, as used by the local solvers.
pub trait FeasibleSet {
    /// Dimension of the vectors the set lives in.
    fn dim(&self) -> usize;

    /// Replaces `x` by its Euclidean projection onto the set.
    fn project(&self, x: &mut [f64]);

    /// Describes the face of the set that the (feasible) point `x` lies on:
    /// writes into `groups[i]` the group of variable `i` (variables of one
    /// group move together by the same amount) or `usize::MAX` for a
    /// variable that cannot move, and returns the number of groups.
    /// Variables that the objective ignores are reported fixed as well.
    fn face(&self, x: &[f64], groups: &mut [usize]) -> usize;

    /// Whether the objective ignores variable `i` (the last step's control
    /// or speed: `J` only sees the positions `1..=H`).
    fn is_ignored(&self, i: usize) -> bool;
}

/// The speed tube of one UAV (module docs): `V_min ≤ V_k ≤ V_max`,
/// `|V_k − V_{k−1}| ≤ c`, `V_0` given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedTube {
    /// Current speed `V_0` (m/s), inside `[lo, hi]`.
    pub v0: f64,
    /// Minimum speed `V_min` (m/s).
    pub lo: f64,
    /// Maximum speed `V_max` (m/s).
    pub hi: f64,
    /// Largest speed change per step `c = a_max T` (m/s).
    pub c: f64,
}

/// One piece of the derivative of a value function: `f'(v) = a v + b` from
/// `start` to the next piece's start.
#[derive(Debug, Clone, Copy, Default)]
struct Piece {
    start: f64,
    a: f64,
    b: f64,
}

/// Scratch memory of [`SpeedTube::project_strided`], sized for one horizon and
/// reused across calls.
#[derive(Debug, Clone, Default)]
pub(crate) struct TubeWorkspace {
    cur: Vec<Piece>,
    next: Vec<Piece>,
    mins: Vec<f64>,
}

impl TubeWorkspace {
    /// Workspace for horizons up to `h` (grows on demand).
    pub fn new(h: usize) -> Self {
        Self {
            cur: Vec::with_capacity(2 * h + 2),
            next: Vec::with_capacity(2 * h + 2),
            mins: Vec::with_capacity(h),
        }
    }
}

/// Minimiser over `[pieces[0].start, end]` of the convex function whose
/// derivative is described by `pieces` (non-decreasing, slopes > 0).
fn argmin(pieces: &[Piece], end: f64) -> f64 {
    for (i, p) in pieces.iter().enumerate() {
        let e = pieces.get(i + 1).map_or(end, |q| q.start);
        if p.a * p.start + p.b >= 0.0 {
            return p.start;
        }
        if p.a * e + p.b > 0.0 {
            return (-p.b / p.a).clamp(p.start, e);
        }
    }
    end
}

impl SpeedTube {
    /// The tube of UAV `j` of `problem`.
    pub fn of_uav(problem: &Problem, j: usize) -> Self {
        let u = &problem.uavs[j];
        Self {
            v0: u.state.speed,
            lo: u.limits.speed_min,
            hi: u.limits.speed_max,
            c: u.limits.accel_max * problem.dt,
        }
    }

    /// Whether `v` (strided: `v[k * stride]`, `k < h`) lies in the tube up to
    /// `tol`.
    pub fn contains(&self, v: &[f64], h: usize, stride: usize, tol: f64) -> bool {
        let mut prev = self.v0;
        (0..h).all(|k| {
            let x = v[k * stride];
            let ok = x >= self.lo - tol && x <= self.hi + tol && (x - prev).abs() <= self.c + tol;
            prev = x;
            ok
        })
    }

    /// Projects the `h` speeds `y[k * stride]` onto the tube, in place.
    pub(crate) fn project_strided(
        &self,
        y: &mut [f64],
        h: usize,
        stride: usize,
        ws: &mut TubeWorkspace,
    ) {
        if h == 0 || self.contains(y, h, stride, 0.0) {
            return;
        }
        let c = self.c;
        let TubeWorkspace { cur, next, mins } = ws;
        cur.clear();
        mins.clear();
        // Stage 1.
        let mut lo = self.lo.max(self.v0 - c);
        let mut hi = self.hi.min(self.v0 + c);
        cur.push(Piece {
            start: lo,
            a: 2.0,
            b: -2.0 * y[0],
        });
        let mut m = argmin(cur, hi);
        mins.push(m);
        for k in 1..h {
            // Derivative of min_{|u−v|≤c} f_{k−1}(u): the part left of m
            // shifted by −c, a flat piece, the part right of m shifted by +c.
            next.clear();
            for (i, p) in cur.iter().enumerate() {
                let e = cur.get(i + 1).map_or(hi, |q| q.start);
                if p.start < m {
                    next.push(Piece {
                        start: p.start - c,
                        a: p.a,
                        b: p.b + p.a * c,
                    });
                }
                if e <= m {
                    continue;
                }
                if p.start <= m {
                    next.push(Piece {
                        start: m - c,
                        a: 0.0,
                        b: 0.0,
                    });
                }
                next.push(Piece {
                    start: p.start.max(m) + c,
                    a: p.a,
                    b: p.b - p.a * c,
                });
            }
            if m >= hi {
                next.push(Piece {
                    start: m - c,
                    a: 0.0,
                    b: 0.0,
                });
            }
            // Add (v − y_k)², restrict to D_k.
            let (nlo, nhi) = (self.lo.max(lo - c), self.hi.min(hi + c));
            cur.clear();
            for (i, p) in next.iter().enumerate() {
                let e = next.get(i + 1).map_or(hi + c, |q| q.start);
                if e <= nlo || p.start >= nhi || e <= p.start {
                    continue;
                }
                cur.push(Piece {
                    start: p.start.max(nlo),
                    a: p.a + 2.0,
                    b: p.b - 2.0 * y[k * stride],
                });
            }
            if cur.is_empty() {
                // Only reachable through rounding on a degenerate tube
                // (D_k a single point).
                cur.push(Piece {
                    start: nlo,
                    a: 2.0,
                    b: -2.0 * y[k * stride],
                });
            }
            lo = nlo;
            hi = nhi;
            m = argmin(cur, hi);
            mins.push(m);
        }
        // Backtrack.
        let mut v = mins[h - 1];
        y[(h - 1) * stride] = v;
        for k in (0..h - 1).rev() {
            v = mins[k].clamp(v - c, v + c);
            y[k * stride] = v;
        }
    }
}

/// The feasible set of the speeds parametrisation: every UAV's speed tube
/// times the box of its banks (flat layout of [`crate::objective`]).
#[derive(Debug, Clone)]
pub struct SpeedsSet {
    h: usize,
    tubes: Vec<SpeedTube>,
    bank_max: Vec<f64>,
    ws: RefCell<TubeWorkspace>,
}

impl SpeedsSet {
    /// The set of `problem`.
    pub fn new(problem: &Problem) -> Self {
        Self::with_bank_scale(problem, 1.0)
    }

    /// The set of `problem` with every bank multiplied by `bank_scale`
    /// (the banks' box becomes `±bank_scale · φ_max`).
    pub fn with_bank_scale(problem: &Problem, bank_scale: f64) -> Self {
        let h = problem.horizon;
        Self {
            h,
            tubes: (0..problem.uavs.len())
                .map(|j| SpeedTube::of_uav(problem, j))
                .collect(),
            bank_max: problem
                .uavs
                .iter()
                .map(|u| bank_scale * u.limits.bank_max)
                .collect(),
            ws: RefCell::new(TubeWorkspace::new(h)),
        }
    }

    /// Whether `z` is feasible up to `tol`.
    pub fn contains(&self, z: &[f64], tol: f64) -> bool {
        let h = self.h;
        self.tubes.iter().enumerate().all(|(j, t)| {
            let zj = &z[2 * h * j..2 * h * (j + 1)];
            t.contains(zj, h, 2, tol)
                && (0..h).all(|k| zj[2 * k + 1].abs() <= self.bank_max[j] + tol)
        })
    }
}

impl FeasibleSet for SpeedsSet {
    fn dim(&self) -> usize {
        2 * self.h * self.tubes.len()
    }

    fn project(&self, z: &mut [f64]) {
        let h = self.h;
        let mut ws = self.ws.borrow_mut();
        for (j, t) in self.tubes.iter().enumerate() {
            let zj = &mut z[2 * h * j..2 * h * (j + 1)];
            t.project_strided(zj, h, 2, &mut ws);
            let b = self.bank_max[j];
            for k in 0..h {
                zj[2 * k + 1] = zj[2 * k + 1].clamp(-b, b);
            }
        }
    }

    fn is_ignored(&self, i: usize) -> bool {
        (i / 2) % self.h.max(1) + 1 == self.h
    }

    fn face(&self, z: &[f64], groups: &mut [usize]) -> usize {
        let h = self.h;
        let mut n = 0;
        for (j, t) in self.tubes.iter().enumerate() {
            let base = 2 * h * j;
            let tol = ACTIVE_TOL * (1.0 + t.hi.abs());
            let b = self.bank_max[j];
            // Banks: free unless at a bound; the last one does not enter J.
            for k in 0..h {
                let i = base + 2 * k + 1;
                groups[i] = if k + 1 < h && z[i].abs() < b * (1.0 - 1e-12) {
                    n += 1;
                    n - 1
                } else {
                    FIXED
                };
            }
            // Speeds: blocks of linked speeds; the last speed does not enter J.
            let mut k = 0;
            let mut prev = t.v0;
            let last = h.saturating_sub(1);
            while k < last {
                let start = k;
                let mut fixed = (z[base + 2 * k] - prev).abs() >= t.c - tol;
                loop {
                    let v = z[base + 2 * k];
                    if v <= t.lo + tol || v >= t.hi - tol {
                        fixed = true;
                    }
                    let linked = k + 1 < last && (z[base + 2 * (k + 1)] - v).abs() >= t.c - tol;
                    if !linked {
                        break;
                    }
                    k += 1;
                }
                let id = if fixed {
                    FIXED
                } else {
                    n += 1;
                    n - 1
                };
                for kk in start..=k {
                    groups[base + 2 * kk] = id;
                }
                prev = z[base + 2 * k];
                k += 1;
            }
            if h > 0 {
                groups[base + 2 * last] = FIXED;
            }
        }
        n
    }
}

/// The plain control box `|a_k| ≤ a_max`, `|φ_k| ≤ φ_max` of the controls
/// parametrisation (projection = clamping).
#[derive(Debug, Clone)]
pub struct ControlBox {
    h: usize,
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl ControlBox {
    /// The box of `problem`.
    pub fn new(problem: &Problem) -> Self {
        Self::with_bank_scale(problem, 1.0)
    }

    /// The box of `problem` with every bank multiplied by `bank_scale`.
    pub fn with_bank_scale(problem: &Problem, bank_scale: f64) -> Self {
        let (mut lo, mut hi) = problem.control_bounds();
        for i in (1..lo.len()).step_by(2) {
            lo[i] *= bank_scale;
            hi[i] *= bank_scale;
        }
        Self {
            h: problem.horizon,
            lo,
            hi,
        }
    }
}

impl FeasibleSet for ControlBox {
    fn dim(&self) -> usize {
        self.lo.len()
    }

    fn project(&self, x: &mut [f64]) {
        for ((x, l), u) in x.iter_mut().zip(&self.lo).zip(&self.hi) {
            *x = x.clamp(*l, *u);
        }
    }

    fn is_ignored(&self, i: usize) -> bool {
        (i / 2) % self.h.max(1) + 1 == self.h
    }

    fn face(&self, x: &[f64], groups: &mut [usize]) -> usize {
        let mut n = 0;
        for i in 0..x.len() {
            let step = (i / 2) % self.h.max(1);
            let width = self.hi[i] - self.lo[i];
            let tol = 1e-12 * width;
            groups[i] = if step + 1 < self.h && x[i] > self.lo[i] + tol && x[i] < self.hi[i] - tol {
                n += 1;
                n - 1
            } else {
                FIXED
            };
        }
        n
    }
}

/// Stationarity measure `‖x − P(x − ∇f(x))‖_∞` of a feasible point `x`
/// (zero exactly at the first-order critical points); `scratch` has the
/// length of `x`.
pub fn projected_gradient_norm(
    set: &impl FeasibleSet,
    x: &[f64],
    grad: &[f64],
    scratch: &mut [f64],
) -> f64 {
    for ((s, x), g) in scratch.iter_mut().zip(x).zip(grad) {
        *s = x - g;
    }
    set.project(scratch);
    scratch
        .iter()
        .zip(x)
        .fold(0.0, |m, (s, x)| m.max((s - x).abs()))
}
