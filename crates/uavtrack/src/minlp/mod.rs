//! The seed's MINLP (§III.B–C) of the full or pruned tree as a
//! mixed-integer program with bilinear equality constraints, in CPLEX LP
//! format (readable by SCIP and Gurobi).
//!
//! This module writes a model; it does not search. The tree it writes is
//! built by [`crate::search`] (the same UAV step, sensor model and Kalman
//! step as the objective), and the bounds of its variables come from the
//! same packed Kalman step ([`Sym4`]).
//!
//! For a tree whose surviving nodes at depth `k` are `n ∈ N_k`, each with a
//! pre-computed information `W_{n,i} = Σ_j R_{j,n,i}⁻¹` per target `i` (the
//! UAVs' positions at that node, the target's nominal position), the
//! program is
//!
//! ```text
//! minimise    Σ_i Σ_{k=1..H} c(P_{i,k})
//! subject to  v_root = 1,   Σ_{c ∈ children(n)} v_c = v_n       (every internal node n)
//!             Σ_{n ∈ N_k} v_n = 1                                (every depth; implied)
//!             Pp_{i,k} = F P_{i,k−1} Fᵀ + Q_i                    (k ≥ 2; linear)
//!             Pp_{i,k} M_{i,k} = I                               (k ≥ 2; bilinear)
//!             A_{i,k} = M_{i,k} + Gᵀ (Σ_{n ∈ N_k} W_{n,i} v_n) G  (linear in the binaries)
//!             A_{i,k} P_{i,k} = I                                (bilinear)
//!             v_n ∈ {0, 1}
//! ```
//!
//! with `M_{i,1} = (F P_{i,0} Fᵀ + Q_i)⁻¹` a constant (`P_{i,0}` is known).
//! The symmetric 4×4 matrices `P, Pp, M, A` are continuous variables (upper
//! triangle, named `P_i_k_rc`, `Pp_i_k_rc`, `M_i_k_rc`, `A_i_k_rc`); the
//! binaries are `v_k_j` (node `j` of depth `k`, root `v_0_0`). Products are
//! written `[ x * y ]`.
//!
//! **Bounds.** Every continuous variable gets finite bounds derived from the
//! pre-computed information only: with `w⁻_k, w⁺_k` the smallest and largest
//! eigenvalue of `W_{n,i}` over the nodes of depth `k`, the covariance
//! recursion is monotone, so `P̲_k = Φ(P̲_{k−1}, w⁺_k I) ⪯ P_k ⪯
//! Φ(P̄_{k−1}, w⁻_k I) = P̄_k` (Loewner order), and likewise for `Pp`, `M`
//! and `A` (inversion reverses the order). An interval `L ⪯ X ⪯ U` gives
//! `X_aa ∈ [L_aa, U_aa]` and `|X_ab − L_ab| ≤ √((U − L)_aa (U − L)_bb)`,
//! `|X_ab| ≤ √(U_aa U_bb)`; the bounds are widened by a relative `1e−6`.
//! Without finite bounds a spatial branch-and-bound has no relaxation of the
//! bilinear terms.

use crate::error::{Error, InputError};
use crate::filter::ObjectiveKind;
use crate::filter::sym4::sym_index;
use crate::problem::Problem;
use crate::search::exact::fmt_count;
use crate::search::prune::{self, ExplicitTree, PruneRule};
use crate::search::tree::{ActionTree, Sym4, check_node_memory};
use nalgebra::{Matrix2, Matrix4};
use std::fmt::Write;

/// Default largest number of tree nodes an export accepts (1 million;
/// the LP text grows by roughly 100 bytes per node and target).
pub const DEFAULT_EXPORT_NODE_BUDGET: u64 = 1_000_000;

/// Bytes per node of the export that do not depend on the targets: the
/// node's record (parent, action, cost, flags, vector headers), its binary's
/// name and its tree constraint.
const EXPORT_BYTES_PER_NODE: u64 = 128;

/// Bytes per node and target: the fused information (`R_eff`, `Σ R⁻¹`) and
/// its three terms in the LP text (about 100 characters).
const EXPORT_BYTES_PER_NODE_AND_TARGET: u64 = 32 + 24 + 100;

/// Which tree to export.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ExportMethod {
    /// The full tree (seed §III.B).
    Full,
    /// The tree pruned by PrunMethod-A with `k` nodes per depth.
    PruneA {
        /// Nodes kept per depth.
        k: usize,
    },
    /// The tree pruned by PrunMethod-B with `k` nodes per depth and weight `w`.
    PruneB {
        /// Nodes kept per depth.
        k: usize,
        /// Weight `w ∈ [0, 1]`.
        w: f64,
    },
}

/// Options of [`minlp_lp`].
#[derive(Debug, Clone, PartialEq)]
pub struct ExportOptions {
    /// Full or pruned tree (default full).
    pub method: ExportMethod,
    /// Largest number of nodes accepted (default [`DEFAULT_EXPORT_NODE_BUDGET`]):
    /// for the full tree `Σ_{k=1..H} B^k`, for a pruned one the children
    /// generated while pruning.
    pub node_budget: u64,
}

impl Default for ExportOptions {
    fn default() -> Self {
        Self {
            method: ExportMethod::Full,
            node_budget: DEFAULT_EXPORT_NODE_BUDGET,
        }
    }
}

impl ExportOptions {
    /// Options for `method` with the default node budget.
    pub fn new(method: ExportMethod) -> Self {
        Self {
            method,
            ..Self::default()
        }
    }
}

/// Summary of an exported program.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportSummary {
    /// Binary variables (tree nodes, root included).
    pub binaries: usize,
    /// Continuous variables.
    pub continuous: usize,
    /// Constraints.
    pub constraints: usize,
    /// Objective of the best leaf of the exported tree (what an exact
    /// MINLP solver must find).
    pub tree_optimum: f64,
    /// Its joint action sequence.
    pub actions: Vec<usize>,
}

/// The MINLP of `problem`'s tree (full or pruned) in CPLEX LP format.
pub fn minlp_lp(problem: &Problem, options: &ExportOptions) -> Result<String, Error> {
    Ok(minlp_lp_with_summary(problem, options)?.0)
}

/// [`minlp_lp`] and a summary of the program.
pub fn minlp_lp_with_summary(
    problem: &Problem,
    options: &ExportOptions,
) -> Result<(String, ExportSummary), Error> {
    let tree = ActionTree::new(problem)?;
    let (rule, k) = match options.method {
        ExportMethod::Full => (None, usize::MAX),
        ExportMethod::PruneA { k } => (Some(PruneRule::A), k),
        ExportMethod::PruneB { k, w } => (Some(PruneRule::B { weight: w }), k),
    };
    if k == 0 {
        return Err(InputError::new("k", "must be >= 1").into());
    }
    if let Some(PruneRule::B { weight }) = rule
        && !(weight.is_finite() && (0.0..=1.0).contains(&weight))
    {
        return Err(InputError::new("weight", format!("must be in [0, 1], got {weight}")).into());
    }
    let nodes = match rule {
        None => tree.total_nodes(),
        Some(_) => prune::generated_count(&tree, k),
    };
    if nodes > options.node_budget {
        return Err(InputError::new(
            "node_budget",
            format!(
                "the {} has {} nodes, more than the export's node budget of {}; raise it with --node-budget, \
                 lower the horizon or the number of action levels, or export a pruned tree (--solver prune-a|prune-b --k K)",
                if rule.is_none() { "full tree" } else { "pruning" },
                fmt_count(nodes),
                options.node_budget
            ),
        )
        .into());
    }
    // Memory of the explicit tree and of the LP text, estimated before
    // anything is allocated (checked arithmetic: no overflow for any size).
    let (n, nt) = (tree.n_uav() as u64, tree.n_target() as u64);
    let per_node = n
        .saturating_mul(32)
        .saturating_add(nt.saturating_mul(EXPORT_BYTES_PER_NODE_AND_TARGET))
        .saturating_add(EXPORT_BYTES_PER_NODE);
    check_node_memory(
        nodes,
        per_node,
        &format!(
            "the MINLP export of {} nodes (node_budget {})",
            fmt_count(nodes),
            options.node_budget
        ),
    )?;
    let mut et = prune::build(&tree, rule, k);
    // Only feasible nodes are exported (spec §9).
    if tree.is_constrained() && !prune::keep_feasible(&mut et) {
        return Err(InputError::new(
            "constraints",
            "no leaf of the exported tree keeps outside the no-fly discs and the minimum separation at every step: there is no feasible node path to export",
        )
        .into());
    }
    let (best, optimum) = prune::evaluate(&tree, &et);
    let actions = et.path(tree.horizon(), best);
    let mut out = String::new();
    let counts = write_lp(&tree, &et, problem, optimum, &actions, &mut out)
        .expect("writing to a String cannot fail");
    Ok((
        out,
        ExportSummary {
            binaries: counts.0,
            continuous: counts.1,
            constraints: counts.2,
            tree_optimum: optimum,
            actions,
        },
    ))
}

/// Number formatting: shortest round-trip text in exponent form.
fn num(x: f64) -> String {
    format!("{x:e}")
}

/// Writes a linear expression `Σ coef · name` with line wrapping.
struct Expr<'a> {
    out: &'a mut String,
    terms: usize,
}

impl<'a> Expr<'a> {
    fn new(out: &'a mut String) -> Self {
        Self { out, terms: 0 }
    }

    fn wrap(&mut self) {
        if self.terms > 0 && self.terms % 8 == 0 {
            self.out.push_str("\n   ");
        }
        self.terms += 1;
    }

    fn term(&mut self, coef: f64, name: &str) {
        if coef == 0.0 {
            return;
        }
        self.wrap();
        let sign = if coef < 0.0 { '-' } else { '+' };
        let a = coef.abs();
        if a == 1.0 {
            let _ = write!(self.out, " {sign} {name}");
        } else {
            let _ = write!(self.out, " {sign} {} {name}", num(a));
        }
    }

    fn product(&mut self, x: &str, y: &str) {
        self.wrap();
        let _ = write!(self.out, " + {x} * {y}");
    }
}

/// Loewner interval of a family of symmetric matrices → entry bounds.
fn entry_bounds(lo: &Matrix4<f64>, hi: &Matrix4<f64>) -> [(f64, f64); 10] {
    let mut b = [(0.0, 0.0); 10];
    let d = hi - lo;
    for r in 0..4 {
        for c in r..4 {
            let (l, u) = if r == c {
                (lo[(r, r)], hi[(r, r)])
            } else {
                let w = (d[(r, r)].max(0.0) * d[(c, c)].max(0.0)).sqrt();
                let m = (hi[(r, r)].max(0.0) * hi[(c, c)].max(0.0)).sqrt();
                ((lo[(r, c)] - w).max(-m), (lo[(r, c)] + w).min(m))
            };
            let pad = 1e-6 * (l.abs() + u.abs()) + 1e-9;
            b[sym_index(r, c)] = (l - pad, u + pad);
        }
    }
    b
}

fn inv4(m: &Matrix4<f64>) -> Matrix4<f64> {
    let i = m
        .try_inverse()
        .unwrap_or_else(|| Matrix4::from_element(f64::NAN));
    0.5 * (i + i.transpose())
}

fn eig2(w: &[f64; 3]) -> (f64, f64) {
    let e = Matrix2::new(w[0], w[1], w[1], w[2]).symmetric_eigenvalues();
    (e.min(), e.max())
}

/// Writes the program; returns (binaries, continuous, constraints).
fn write_lp(
    tree: &ActionTree,
    et: &ExplicitTree,
    problem: &Problem,
    optimum: f64,
    actions: &[usize],
    out: &mut String,
) -> Result<(usize, usize, usize), std::fmt::Error> {
    let (h, nt) = (tree.horizon(), tree.n_target());
    // Surviving nodes per depth, re-indexed.
    let mut ids: Vec<Vec<usize>> = Vec::with_capacity(h);
    let mut maps: Vec<Vec<usize>> = Vec::with_capacity(h);
    for level in &et.levels {
        let mut map = vec![usize::MAX; level.len()];
        let mut list = Vec::new();
        for (idx, n) in level.iter().enumerate() {
            if n.survives {
                map[idx] = list.len();
                list.push(idx);
            }
        }
        ids.push(list);
        maps.push(map);
    }
    // Information of every surviving node per target.
    let info: Vec<Vec<[f64; 3]>> = et
        .levels
        .iter()
        .zip(&ids)
        .enumerate()
        .map(|(k0, (level, list))| {
            list.iter()
                .flat_map(|&idx| {
                    let n = &level[idx];
                    (0..nt).map(move |i| {
                        tree.information(
                            |j| {
                                let s = &n.states[j];
                                (nalgebra::Vector2::new(s.x, s.y), s.heading)
                            },
                            i,
                            k0 + 1,
                        )
                    })
                })
                .collect()
        })
        .collect();
    let models: Vec<_> = (0..nt).map(|i| problem.target_model(i)).collect();
    let g = |r: usize, c: usize| r < 2 && c < 2;

    writeln!(
        out,
        "\\ uavtrack: MINLP of the NBO tree (seed problem, CPLEX LP format)"
    )?;
    writeln!(
        out,
        "\\ H = {h}, {} joint actions per node, {} UAV(s), {nt} target(s), {} nodes in the tree (root excluded)",
        tree.branching(),
        tree.n_uav(),
        ids.iter().map(|l| l.len()).sum::<usize>()
    )?;
    writeln!(out, "\\ best leaf of this tree: J = {}", num(optimum))?;
    writeln!(
        out,
        "\\ its joint actions: {}",
        actions
            .iter()
            .map(|a| a.to_string())
            .collect::<Vec<_>>()
            .join(" ")
    )?;
    let kind = problem.objective;
    let name = |m: &str, i: usize, k: usize, e: usize| -> String {
        const RC: [&str; 10] = ["00", "01", "02", "03", "11", "12", "13", "22", "23", "33"];
        format!("{m}_{i}_{k}_{}", RC[e])
    };
    let pairs = |r: usize, c: usize| sym_index(r, c);

    // Objective.
    writeln!(out, "Minimize")?;
    write!(out, " obj:")?;
    {
        let mut e = Expr::new(out);
        for i in 0..nt {
            for k in 1..=h {
                let diag: &[usize] = match kind {
                    ObjectiveKind::Trace => &[0, 1, 2, 3],
                    ObjectiveKind::Position => &[0, 1],
                };
                for &a in diag {
                    e.term(1.0, &name("P", i, k, pairs(a, a)));
                }
            }
        }
    }
    writeln!(out)?;
    writeln!(out, "Subject To")?;
    let mut ncons = 0usize;
    // Tree structure.
    writeln!(out, " root: + v_0_0 = 1")?;
    ncons += 1;
    for k in 0..h {
        // Children of each surviving node at depth k (root for k = 0).
        let parents = if k == 0 { 1 } else { ids[k - 1].len() };
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); parents];
        for (new, &idx) in ids[k].iter().enumerate() {
            let p = et.levels[k][idx].parent as usize;
            let p_new = if k == 0 { 0 } else { maps[k - 1][p] };
            children[p_new].push(new);
        }
        for (p, list) in children.iter().enumerate() {
            write!(out, " tree_{k}_{p}:")?;
            {
                let mut e = Expr::new(out);
                for &c in list {
                    e.term(1.0, &format!("v_{}_{c}", k + 1));
                }
                e.term(-1.0, &format!("v_{k}_{p}"));
            }
            writeln!(out, " = 0")?;
            ncons += 1;
        }
    }
    // One node per depth (implied by the above; stated as in the seed's
    // pruned formulation, it helps propagation).
    for (k, list) in ids.iter().enumerate() {
        write!(out, " depth_{}:", k + 1)?;
        {
            let mut e = Expr::new(out);
            for n in 0..list.len() {
                e.term(1.0, &format!("v_{}_{n}", k + 1));
            }
        }
        writeln!(out, " = 1")?;
        ncons += 1;
    }
    // Covariance recursion per target.
    let mut bounds: Vec<(String, (f64, f64))> = Vec::new();
    for i in 0..nt {
        let f = models[i].f();
        let q = models[i].q().to_matrix();
        let p0 = Sym4::from_matrix(&problem.targets[i].cov);
        let mut p_lo = p0;
        let mut p_hi = p0;
        for k in 1..=h {
            let (mut wl, mut wh) = (f64::INFINITY, 0.0f64);
            for n in 0..ids[k - 1].len() {
                let (a, b) = eig2(&info[k - 1][n * nt + i]);
                wl = wl.min(a);
                wh = wh.max(b);
            }
            // The one Kalman step, at the extreme informations.
            let pp_lo_s = models[i].predict(&p_lo);
            let pp_hi_s = models[i].predict(&p_hi);
            let new_lo_s = pp_lo_s.update(Some([1.0 / wh, 0.0, 1.0 / wh]));
            let new_hi_s = pp_hi_s.update((wl > 0.0).then_some([1.0 / wl, 0.0, 1.0 / wl]));
            let (pp_lo, pp_hi) = (pp_lo_s.to_matrix(), pp_hi_s.to_matrix());
            let (new_lo, new_hi) = (new_lo_s.to_matrix(), new_hi_s.to_matrix());
            let pb = entry_bounds(&new_lo, &new_hi);
            let ab = entry_bounds(&inv4(&new_hi), &inv4(&new_lo));
            for e in 0..10 {
                bounds.push((name("P", i, k, e), pb[e]));
                bounds.push((name("A", i, k, e), ab[e]));
            }
            let m_const = if k == 1 { Some(inv4(&pp_lo)) } else { None };
            if k >= 2 {
                let ppb = entry_bounds(&pp_lo, &pp_hi);
                let mb = entry_bounds(&inv4(&pp_hi), &inv4(&pp_lo));
                for e in 0..10 {
                    bounds.push((name("Pp", i, k, e), ppb[e]));
                    bounds.push((name("M", i, k, e), mb[e]));
                }
                // Prediction: Pp − F P_{k−1} Fᵀ = Q.
                for r in 0..4 {
                    for c in r..4 {
                        let mut coef = [0.0f64; 10];
                        for a in 0..4 {
                            for b in 0..4 {
                                coef[sym_index(a, b)] += f[(r, a)] * f[(c, b)];
                            }
                        }
                        write!(out, " pred_{i}_{k}_{r}{c}:")?;
                        {
                            let mut ex = Expr::new(out);
                            ex.term(1.0, &name("Pp", i, k, sym_index(r, c)));
                            for (e, &cf) in coef.iter().enumerate() {
                                ex.term(-cf, &name("P", i, k - 1, e));
                            }
                        }
                        writeln!(out, " = {}", num(q[(r, c)]))?;
                        ncons += 1;
                    }
                }
                // Pp M = I.
                for r in 0..4 {
                    for c in 0..4 {
                        write!(out, " pinv_{i}_{k}_{r}{c}: [")?;
                        {
                            let mut ex = Expr::new(out);
                            for m in 0..4 {
                                ex.product(
                                    &name("Pp", i, k, sym_index(r, m)),
                                    &name("M", i, k, sym_index(m, c)),
                                );
                            }
                        }
                        writeln!(out, " ] = {}", if r == c { 1 } else { 0 })?;
                        ncons += 1;
                    }
                }
            }
            // Information: A − M − Gᵀ(Σ W v)G = 0 (M constant at k = 1).
            for r in 0..4 {
                for c in r..4 {
                    let e = sym_index(r, c);
                    write!(out, " info_{i}_{k}_{r}{c}:")?;
                    {
                        let mut ex = Expr::new(out);
                        ex.term(1.0, &name("A", i, k, e));
                        if m_const.is_none() {
                            ex.term(-1.0, &name("M", i, k, e));
                        }
                        if g(r, c) {
                            let wi = match (r, c) {
                                (0, 0) => 0,
                                (0, 1) => 1,
                                _ => 2,
                            };
                            for n in 0..ids[k - 1].len() {
                                ex.term(-info[k - 1][n * nt + i][wi], &format!("v_{k}_{n}"));
                            }
                        }
                    }
                    let rhs = m_const.map_or(0.0, |m| m[(r, c)]);
                    writeln!(out, " = {}", num(rhs))?;
                    ncons += 1;
                }
            }
            // A P = I.
            for r in 0..4 {
                for c in 0..4 {
                    write!(out, " post_{i}_{k}_{r}{c}: [")?;
                    {
                        let mut ex = Expr::new(out);
                        for m in 0..4 {
                            ex.product(
                                &name("A", i, k, sym_index(r, m)),
                                &name("P", i, k, sym_index(m, c)),
                            );
                        }
                    }
                    writeln!(out, " ] = {}", if r == c { 1 } else { 0 })?;
                    ncons += 1;
                }
            }
            p_lo = new_lo_s;
            p_hi = new_hi_s;
        }
    }
    writeln!(out, "Bounds")?;
    for (n, (l, u)) in &bounds {
        writeln!(out, " {} <= {n} <= {}", num(*l), num(*u))?;
    }
    writeln!(out, "Binaries")?;
    let mut nbin = 0usize;
    {
        let mut names = vec!["v_0_0".to_string()];
        for (k, list) in ids.iter().enumerate() {
            for n in 0..list.len() {
                names.push(format!("v_{}_{n}", k + 1));
            }
        }
        for chunk in names.chunks(10) {
            writeln!(out, " {}", chunk.join(" "))?;
        }
        nbin += names.len();
    }
    writeln!(out, "End")?;
    Ok((nbin, bounds.len(), ncons))
}
