//! Active-set projected quasi-Newton method (`pqn`).
//!
//! Minimises a smooth `f` over a closed convex set `C` with an exact
//! projection `P` and cheap face identification ([`FeasibleSet`]). One
//! iteration from a feasible `x` with gradient `g` and a dense BFGS model
//! `B ≈ ∇²f`:
//!
//! 1. *Gradient projection* `y = P(x − γ g)`, `γ` the Barzilai–Borwein step
//!    `sᵀs / sᵀy` of the last iteration. The face of `C` at `y` predicts the
//!    active constraints (constraints with the wrong multiplier sign are
//!    released by this step, new ones are picked up).
//! 2. *Subspace step* on that face: with `Z` the indicator vectors of the
//!    face's free groups, minimise the model
//!    `gᵀ(p − x) + ½ (p − x)ᵀ B (p − x)` over `p = y + Z w`:
//!    `(Zᵀ B Z) w = −Zᵀ (g + B (y − x))` (Cholesky), then `p = P(y + Z w)`.
//! 3. *Line search* on the feasible segment `x + t (p − x)`, `t ∈ (0, 1]`
//!    (Armijo, safeguarded quadratic backtracking; near a minimiser, where
//!    decreases drown in rounding, the approximate Wolfe conditions of
//!    Hager and Zhang; a trial point's gradient is asked for only when its
//!    value passes one of the two tests, `QnObjective`); if `p − x` is not a
//!    descent direction, or the search fails, the gradient-projection step
//!    `y − x` (always a descent direction) is used instead; if that fails
//!    too, the model is reset to a scaled identity once before giving up.
//! 4. Powell-damped BFGS update of `B` (keeps `B` positive definite on a
//!    nonconvex `f`), scaled by `yᵀy / sᵀy` on the first update.
//!
//! Once the active face is identified, steps 2–3 are BFGS steps on the face,
//! so the method converges superlinearly to a stationary point; it stops
//! when `‖x − P(x − ∇f(x))‖_∞ ≤ tolerance`.

use super::projection::{FIXED, FeasibleSet, projected_gradient_norm};
use crate::outcome::{Deadline, SolveStatus};

/// Sufficient-decrease constant of the Armijo test.
const ARMIJO: f64 = 1e-4;
/// Relative size of rounding noise in `f` for the approximate Wolfe test.
const NOISE: f64 = 1e-12;
/// `δ` of the approximate Wolfe test: `φ'(t) ≤ (1 − 2δ) |φ'(0)|`.
const WOLFE_DELTA: f64 = 0.1;
/// Trials of one line search.
const MAX_BACKTRACKS: usize = 40;

/// Stopping rules of one run.
#[derive(Debug, Clone, Copy)]
pub(crate) struct QnLimits {
    pub tolerance: f64,
    pub max_iter: usize,
    /// Checked before every iteration and every line-search evaluation.
    pub deadline: Deadline,
    /// Progress test: the run stops ([`SolveStatus::Stalled`]) when the
    /// last [`STALL_WINDOW`] iterations lowered `f` by at most
    /// `stall · max(1, |f|)` in all; `0` never stops on it.
    pub stall: f64,
}

/// Iterations over which [`QnLimits::stall`] measures the progress.
pub(crate) const STALL_WINDOW: usize = 5;

/// The function the method minimises. A closure
/// `|w, g| -> f` (value, writing the gradient) is one; an objective whose
/// gradient costs a separate pass can defer it: the line search asks for
/// the gradient of a trial point ([`QnObjective::gradient`]) only when the
/// point passes the value test, so a rejected trial costs one value.
pub(crate) trait QnObjective {
    /// `f(w)`; may write `∇f(w)` into `g` now, or leave it to
    /// [`QnObjective::gradient`].
    fn value(&mut self, w: &[f64], g: &mut [f64]) -> f64;
    /// Completes `∇f` at the point of the last [`QnObjective::value`] in
    /// `g` (nothing when `value` wrote it).
    fn gradient(&mut self, g: &mut [f64]);
}

impl<F: FnMut(&[f64], &mut [f64]) -> f64> QnObjective for F {
    fn value(&mut self, w: &[f64], g: &mut [f64]) -> f64 {
        self(w, g)
    }

    fn gradient(&mut self, _g: &mut [f64]) {}
}

/// Outcome of one line search.
enum Search {
    /// A point was accepted with this value.
    Accepted(f64),
    /// No acceptable point within the trials.
    Failed,
    /// The deadline passed.
    OutOfTime,
}

/// How one run ended.
#[derive(Debug, Clone, Copy)]
pub(crate) struct QnReport {
    pub status: SolveStatus,
    pub iterations: usize,
    pub stationarity: f64,
}

/// Workspace of the method for one dimension `n`, reused across runs.
#[derive(Debug, Clone)]
pub(crate) struct QnWorkspace {
    n: usize,
    /// `B`, row-major `n × n`.
    b: Vec<f64>,
    g: Vec<f64>,
    xt: Vec<f64>,
    gt: Vec<f64>,
    ypt: Vec<f64>,
    cand: Vec<f64>,
    d: Vec<f64>,
    s: Vec<f64>,
    yv: Vec<f64>,
    bs: Vec<f64>,
    ghat: Vec<f64>,
    groups: Vec<usize>,
    /// Indices of the free variables of the current face.
    free: Vec<usize>,
    /// Whether the objective ignores variable `i` (cached per solve).
    ignored: Vec<bool>,
    rg: Vec<f64>,
    rh: Vec<f64>,
    scratch: Vec<f64>,
}

/// In-place Cholesky factorisation `A = L Lᵀ` of the leading `m × m` block
/// (row-major); false if `A` is not numerically positive definite, or if
/// `deadline` passes (checked every 64 columns: on large faces one
/// factorisation is the longest step of an iteration).
fn cholesky(a: &mut [f64], m: usize, deadline: Deadline) -> bool {
    let scale = (0..m).fold(0.0f64, |s, i| s.max(a[i * m + i].abs()));
    for j in 0..m {
        if j % 64 == 63 && deadline.expired() {
            return false;
        }
        let mut d = a[j * m + j];
        for k in 0..j {
            d -= a[j * m + k] * a[j * m + k];
        }
        // (Also rejects NaN.)
        if d.partial_cmp(&(1e-13 * scale)) != Some(std::cmp::Ordering::Greater) {
            return false;
        }
        let d = d.sqrt();
        a[j * m + j] = d;
        for i in j + 1..m {
            let mut v = a[i * m + j];
            for k in 0..j {
                v -= a[i * m + k] * a[j * m + k];
            }
            a[i * m + j] = v / d;
        }
    }
    true
}

/// Solves `L Lᵀ x = b` in place with the factor from [`cholesky`].
fn cholesky_solve(l: &[f64], m: usize, b: &mut [f64]) {
    for i in 0..m {
        let mut v = b[i];
        for k in 0..i {
            v -= l[i * m + k] * b[k];
        }
        b[i] = v / l[i * m + i];
    }
    for i in (0..m).rev() {
        let mut v = b[i];
        for k in i + 1..m {
            v -= l[k * m + i] * b[k];
        }
        b[i] = v / l[i * m + i];
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl QnWorkspace {
    /// Workspace for dimension `n`.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            b: vec![0.0; n * n],
            g: vec![0.0; n],
            xt: vec![0.0; n],
            gt: vec![0.0; n],
            ypt: vec![0.0; n],
            cand: vec![0.0; n],
            d: vec![0.0; n],
            s: vec![0.0; n],
            yv: vec![0.0; n],
            bs: vec![0.0; n],
            ghat: vec![0.0; n],
            groups: vec![FIXED; n],
            free: Vec::with_capacity(n),
            ignored: vec![false; n],
            rg: vec![0.0; n],
            rh: vec![0.0; n * n],
            scratch: vec![0.0; n],
        }
    }

    /// `B = diag` times the identity (1 on the ignored variables).
    fn reset_model(&mut self, diag: f64) {
        let n = self.n;
        self.b.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..n {
            self.b[i * n + i] = if self.ignored[i] { 1.0 } else { diag };
        }
    }

    /// `out = B v`.
    fn b_times(b: &[f64], n: usize, v: &[f64], out: &mut [f64]) {
        for i in 0..n {
            out[i] = dot(&b[i * n..(i + 1) * n], v);
        }
    }

    /// Backtracking line search along `d` from `x` (value `f`, slope
    /// `gᵀd < 0`); on success `xt`, `gt` hold the new point and its
    /// gradient and the new value is returned. Stops without a point
    /// ([`Search::OutOfTime`]) when `deadline` passes before an evaluation.
    fn line_search(
        &mut self,
        eval: &mut impl QnObjective,
        x: &[f64],
        f: f64,
        slope: f64,
        deadline: Deadline,
    ) -> Search {
        let mut t = 1.0;
        for _ in 0..MAX_BACKTRACKS {
            if deadline.expired() {
                return Search::OutOfTime;
            }
            for ((xt, x), d) in self.xt.iter_mut().zip(x).zip(&self.d) {
                *xt = x + t * d;
            }
            let ft = eval.value(&self.xt, &mut self.gt);
            // A point is accepted with a finite value and gradient: by
            // Armijo's test, or, near a minimiser, where the decrease
            // drowns in rounding, by the approximate Wolfe conditions of
            // Hager and Zhang (value within noise, directional derivative
            // not overshooting). The gradient is completed only for a
            // point whose value passes one of the two tests.
            if ft.is_finite() {
                let armijo = ft <= f + ARMIJO * t * slope;
                if armijo || ft <= f + NOISE * f.abs() {
                    eval.gradient(&mut self.gt);
                    if all_finite(&self.gt)
                        && (armijo
                            || dot(&self.gt, &self.d) <= (1.0 - 2.0 * WOLFE_DELTA) * (-slope))
                    {
                        return Search::Accepted(ft);
                    }
                }
            }
            // Minimiser of the quadratic through f, slope and ft, safeguarded.
            let next = if ft.is_finite() {
                let denom = 2.0 * (ft - f - slope * t);
                if denom > 0.0 {
                    -slope * t * t / denom
                } else {
                    0.5 * t
                }
            } else {
                0.1 * t
            };
            t = next.clamp(0.1 * t, 0.5 * t);
        }
        Search::Failed
    }

    /// Minimises `eval` ([`QnObjective`]) over `set` from `x`
    /// (projected first); `x` holds the last iterate on return.
    pub fn solve(
        &mut self,
        set: &impl FeasibleSet,
        eval: &mut impl QnObjective,
        x: &mut [f64],
        limits: QnLimits,
    ) -> QnReport {
        let n = self.n;
        debug_assert_eq!(x.len(), n);
        for (i, ig) in self.ignored.iter_mut().enumerate() {
            *ig = set.is_ignored(i);
        }
        set.project(x);
        let mut f = eval.value(x, &mut self.g);
        eval.gradient(&mut self.g);
        let report = |status, iterations, stationarity| QnReport {
            status,
            iterations,
            stationarity,
        };
        if !f.is_finite() || !all_finite(&self.g) {
            return report(SolveStatus::NumericalTrouble, 0, f64::INFINITY);
        }
        // Initial model B = I / γ: the first step is a projected gradient
        // step of length at most 0.1 in the largest gradient component.
        let gmax = self.g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut gamma = if gmax > 0.0 {
            (0.1 / gmax).min(1.0)
        } else {
            1.0
        };
        self.reset_model(1.0 / gamma);
        let mut scaled = false;
        let mut fresh_model = true;
        // The values of the last `STALL_WINDOW` iterates (a ring).
        let mut history = [f; STALL_WINDOW];
        for it in 0..limits.max_iter {
            // 1. Gradient projection point.
            for ((y, x), g) in self.ypt.iter_mut().zip(x.iter()).zip(&self.g) {
                *y = x - gamma * g;
            }
            set.project(&mut self.ypt);
            // Stationarity: t ↦ ‖x − P(x − t g)‖ is non-decreasing and
            // t ↦ ‖x − P(x − t g)‖ / t non-increasing, so the step to ypt
            // bounds the unit-step measure; it is computed (one more
            // projection) only when the bounds cannot decide.
            let step = self
                .ypt
                .iter()
                .zip(x.iter())
                .fold(0.0f64, |m, (y, x)| m.max((y - x).abs()));
            let (lower, upper) = if gamma >= 1.0 {
                (step / gamma, step)
            } else {
                (step, step / gamma)
            };
            let stationarity = if lower > limits.tolerance || upper <= limits.tolerance {
                upper
            } else {
                projected_gradient_norm(set, x, &self.g, &mut self.scratch)
            };
            if stationarity <= limits.tolerance {
                let exact = projected_gradient_norm(set, x, &self.g, &mut self.scratch);
                return report(SolveStatus::Converged, it, exact);
            }
            if limits.deadline.expired() {
                let exact = projected_gradient_norm(set, x, &self.g, &mut self.scratch);
                return report(SolveStatus::TimeLimit, it, exact);
            }
            // 2. Subspace quasi-Newton step on the face of ypt.
            let m = set.face(&self.ypt, &mut self.groups);
            for ((s, y), x) in self.s.iter_mut().zip(&self.ypt).zip(x.iter()) {
                *s = y - x;
            }
            Self::b_times(&self.b, n, &self.s, &mut self.ghat);
            for (gh, g) in self.ghat.iter_mut().zip(&self.g) {
                *gh += g;
            }
            self.cand.copy_from_slice(&self.ypt);
            if m > 0 {
                self.free.clear();
                self.free
                    .extend((0..n).filter(|&i| self.groups[i] != FIXED));
                self.rg[..m].iter_mut().for_each(|v| *v = 0.0);
                self.rh[..m * m].iter_mut().for_each(|v| *v = 0.0);
                for &i in &self.free {
                    let a = self.groups[i];
                    self.rg[a] -= self.ghat[i];
                    let row = &self.b[i * n..(i + 1) * n];
                    let rh_row = &mut self.rh[a * m..(a + 1) * m];
                    for &j in &self.free {
                        rh_row[self.groups[j]] += row[j];
                    }
                }
                if cholesky(&mut self.rh[..m * m], m, limits.deadline) {
                    cholesky_solve(&self.rh[..m * m], m, &mut self.rg[..m]);
                    for &i in &self.free {
                        self.cand[i] += self.rg[self.groups[i]];
                    }
                    set.project(&mut self.cand);
                }
            }
            // 3. Line search, quasi-Newton direction first.
            let mut accepted = None;
            for attempt in 0..2 {
                let target = if attempt == 0 { &self.cand } else { &self.ypt };
                for ((d, t), x) in self.d.iter_mut().zip(target).zip(x.iter()) {
                    *d = t - x;
                }
                let slope = dot(&self.g, &self.d);
                if slope < 0.0 {
                    match self.line_search(eval, x, f, slope, limits.deadline) {
                        Search::Accepted(ft) => {
                            accepted = Some(ft);
                            break;
                        }
                        Search::Failed => {}
                        Search::OutOfTime => {
                            // x is still the last accepted iterate (with
                            // its value f and gradient g).
                            let exact = projected_gradient_norm(set, x, &self.g, &mut self.scratch);
                            return report(SolveStatus::TimeLimit, it, exact);
                        }
                    }
                }
            }
            let Some(ft) = accepted else {
                if !fresh_model {
                    // Restart from a scaled-identity model once.
                    fresh_model = true;
                    self.reset_model(1.0 / gamma);
                    continue;
                }
                // No decrease is possible in floating point from here.
                let exact = projected_gradient_norm(set, x, &self.g, &mut self.scratch);
                return report(SolveStatus::Stalled, it, exact);
            };
            fresh_model = false;
            // 4. BFGS update with s = xt − x, y = gt − g.
            for (i, xi) in x.iter().enumerate() {
                let ignored = self.ignored[i];
                self.s[i] = if ignored { 0.0 } else { self.xt[i] - xi };
                self.yv[i] = if ignored { 0.0 } else { self.gt[i] - self.g[i] };
            }
            let sy = dot(&self.s, &self.yv);
            let ss = dot(&self.s, &self.s);
            if sy > 0.0 {
                gamma = (ss / sy).clamp(1e-12, 1e12);
                if !scaled {
                    scaled = true;
                    self.reset_model(dot(&self.yv, &self.yv) / sy);
                }
            }
            Self::b_times(&self.b, n, &self.s, &mut self.bs);
            let sbs = dot(&self.s, &self.bs);
            if sbs > 0.0 && ss > 0.0 {
                // Powell damping: r = θ y + (1 − θ) B s with sᵀr ≥ 0.2 sᵀBs.
                let theta = if sy >= 0.2 * sbs {
                    1.0
                } else {
                    0.8 * sbs / (sbs - sy)
                };
                for (r, (y, bs)) in self.ghat.iter_mut().zip(self.yv.iter().zip(&self.bs)) {
                    *r = theta * y + (1.0 - theta) * bs;
                }
                let sr = theta * sy + (1.0 - theta) * sbs;
                for i in 0..n {
                    let (ci, di) = (self.ghat[i] / sr, self.bs[i] / sbs);
                    let row = &mut self.b[i * n..(i + 1) * n];
                    for ((b, rj), bsj) in row.iter_mut().zip(&self.ghat).zip(&self.bs) {
                        *b += ci * rj - di * bsj;
                    }
                }
            }
            x.copy_from_slice(&self.xt);
            self.g.copy_from_slice(&self.gt);
            f = ft;
            // `history[it % W]` holds the value `W` iterations back.
            let slot = it % STALL_WINDOW;
            if limits.stall > 0.0
                && it + 1 >= STALL_WINDOW
                && history[slot] - f <= limits.stall * f.abs().max(1.0)
            {
                let exact = projected_gradient_norm(set, x, &self.g, &mut self.scratch);
                let status = if exact <= limits.tolerance {
                    SolveStatus::Converged
                } else {
                    SolveStatus::Stalled
                };
                return report(status, it + 1, exact);
            }
            history[slot] = f;
        }
        let stationarity = projected_gradient_norm(set, x, &self.g, &mut self.scratch);
        let status = if stationarity <= limits.tolerance {
            SolveStatus::Converged
        } else {
            SolveStatus::IterationLimit
        };
        report(status, limits.max_iter, stationarity)
    }
}
