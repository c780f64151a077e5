use super::beam::{self, BeamSettings};
use super::exact::{self, ChildOrder, ExactMethod, ExactSettings};
use super::expand::{Children, Node};
use super::prune::{self, PruneRule, PruneSettings};
use super::tree::ActionTree;
use crate::error::Error;
use crate::model::UavState;
use crate::objective::{NboObjective, Parametrization};
use crate::outcome::Planner;
use crate::problem::Problem;
use crate::scenario::Scenario;
use proptest::prelude::*;

/// A random scenario with a `[discrete]` section: `nu` UAVs, `nt` targets,
/// horizon `h`, `na` acceleration levels (0 = only 0 m/s²) and `nb` bank
/// levels, built from the seed vector `r` (values in [0, 1)). Speeds start
/// near their bounds so the clamp binds for some acceleration sequences.
pub(crate) fn random_problem(
    nu: usize,
    nt: usize,
    h: usize,
    na: usize,
    nb: usize,
    r: &[f64],
) -> Problem {
    let kind = if r[0] < 0.3 { "position" } else { "trace" };
    let accels: Vec<String> = match na {
        0 | 1 => vec!["0.0".into()],
        2 => vec![
            format!("{:.3}", -2.0 - r[1]),
            format!("{:.3}", 1.0 + 2.0 * r[2]),
        ],
        _ => vec![
            format!("{:.3}", -3.0 * r[1]),
            "0.0".into(),
            format!("{:.3}", 3.0 * r[2]),
        ],
    };
    // Bank span from a few degrees (narrow reachable cones, tight bounds)
    // to 25 degrees.
    let span = 2.0 + 23.0 * r[9];
    let banks: Vec<String> = (0..nb)
        .map(|l| {
            format!(
                "{:.3}",
                span * (2.0 * (l as f64 + r[3 + l]) / nb as f64 - 1.0)
            )
        })
        .collect();
    let mut text = format!(
        "name = \"rnd\"\ndt = {}\nhorizon = {h}\n[objective]\nkind = \"{kind}\"\n[discrete]\naccels = [{}]\nbanks_deg = [{}]\n",
        0.5 + r[8],
        accels.join(", "),
        banks.join(", ")
    );
    for j in 0..nu {
        let o = 10 + 6 * j;
        let speed = if r[o + 2] < 0.5 {
            5.5 + r[o + 2]
        } else {
            19.0 + r[o + 2]
        };
        text += &format!(
            "[[uav]]\nx = {}\ny = {}\nspeed = {}\nheading_deg = {}\naltitude = {}\nspeed_min = 5.0\nspeed_max = 20.0\naccel_max = 3.0\nbank_max_deg = 30.0\n",
            200.0 * r[o] - 100.0,
            200.0 * r[o + 1] - 100.0,
            speed,
            360.0 * r[o + 3],
            20.0 + 80.0 * r[o + 4]
        );
        if r[o + 5] < 0.3 {
            text += &format!(
                "[uav.sensor]\nrange_noise = {}\nbearing_noise = {}\nfloor = {}\n",
                0.05 + 0.1 * r[o + 5],
                0.02 + 0.05 * r[o + 4],
                0.5 + r[o + 3]
            );
        }
    }
    for i in 0..nt {
        let o = 24 + 6 * i;
        text += &format!(
            "[[target]]\nx = {}\ny = {}\nvx = {}\nvy = {}\nprocess_noise = {}\npos_std = {}\nvel_std = 2.0\n",
            150.0 * r[o] - 75.0,
            150.0 * r[o + 1] - 75.0,
            4.0 * r[o + 2] - 2.0,
            4.0 * r[o + 3] - 2.0,
            r[o + 4],
            3.0 + 20.0 * r[o + 5]
        );
    }
    Scenario::from_toml_str(&text).unwrap().problem
}

/// Every leaf of `tree` in lexicographic order with its `J` (tree arithmetic).
fn all_leaves(tree: &ActionTree) -> Vec<(Vec<usize>, f64)> {
    let (h, b) = (tree.horizon(), tree.branching());
    let total = b.pow(h as u32);
    (0..total)
        .map(|mut idx| {
            let mut seq = vec![0; h];
            for k in (0..h).rev() {
                seq[k] = idx % b;
                idx /= b;
            }
            let j = tree.objective_of(&seq);
            (seq, j)
        })
        .collect()
}

/// The lexicographically first minimiser.
fn argmin(leaves: &[(Vec<usize>, f64)]) -> (Vec<usize>, f64) {
    let mut best = 0;
    for (t, l) in leaves.iter().enumerate() {
        if l.1 < leaves[best].1 {
            best = t;
        }
    }
    leaves[best].clone()
}

fn enumerate(tree: &ActionTree) -> super::SearchResult {
    exact::solve(
        tree,
        &ExactSettings {
            method: ExactMethod::Enumerate,
            ..ExactSettings::default()
        },
    )
    .unwrap()
}

fn nbo_value(problem: &Problem, tree: &ActionTree, actions: &[usize]) -> f64 {
    let mut obj = NboObjective::new(problem);
    obj.value(&tree.plan_of(actions).to_flat(), Parametrization::Controls)
}

/// The node reached by `prefix` from the root.
fn node_of(tree: &ActionTree, prefix: &[usize]) -> Node {
    let mut node = tree.root();
    let mut ch = Children::new(tree);
    for &b in prefix {
        tree.expand(&node, &mut ch);
        let mut next = node.clone();
        ch.node(tree, b, &mut next);
        node = next;
    }
    node
}

/// Every leaf's J in the tree is the NBO objective of its plan (to 1e-12
/// relative), and enumeration returns the first minimiser over the leaves.
/// Returns the leaves ([`all_leaves`]), that minimiser with its J, and
/// enumeration's result.
#[allow(clippy::type_complexity)]
fn check_leaves_and_enumeration(
    p: &crate::problem::Problem,
    tree: &ActionTree,
) -> Result<
    (
        Vec<(Vec<usize>, f64)>,
        (Vec<usize>, f64),
        super::SearchResult,
    ),
    TestCaseError,
> {
    let leaves = all_leaves(tree);
    let mut obj = NboObjective::new(p);
    for (s, j) in &leaves {
        let jn = obj.value(&tree.plan_of(s).to_flat(), Parametrization::Controls);
        prop_assert!(
            (jn - j).abs() <= 1e-12 * jn,
            "{:?}: tree {} vs NBO {}",
            s,
            j,
            jn
        );
    }
    let (seq, j) = argmin(&leaves);
    let reference = enumerate(tree);
    prop_assert_eq!(&reference.actions, &seq);
    prop_assert_eq!(reference.objective, j);
    Ok((leaves, (seq, j), reference))
}

/// Every node of every depth up to the final one: its bound, and its
/// partial cost plus the root's bound on the rest, at most the best leaf
/// beneath it; at the final depth the partial cost is that leaf's J.
/// `leaves` are all leaves in action order ([`all_leaves`]), `h` the
/// horizon.
fn check_bounds_below_leaves(
    tree: &ActionTree,
    leaves: &[(Vec<usize>, f64)],
    h: usize,
) -> Result<(), TestCaseError> {
    let root = super::bound::RootBound::new(tree);
    let b = tree.branching();
    for d in 0..=tree.final_depth() {
        for chunk in leaves.chunks(b.pow((h - d) as u32)) {
            let best = chunk.iter().map(|l| l.1).fold(f64::INFINITY, f64::min);
            let node = node_of(tree, &chunk[0].0[..d]);
            let lb = tree.node_bound(&node, &root);
            prop_assert!(
                lb <= best * (1.0 + 1e-13),
                "depth {}: bound {} > best {}",
                d,
                lb,
                best
            );
            prop_assert!(node.g + root.rest[d] <= best * (1.0 + 1e-13));
            if d == tree.final_depth() {
                prop_assert_eq!(node.g, best);
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    /// Enumeration returns the lexicographically first minimiser over every
    /// leaf, and its J is the NBO objective of its plan.
    #[test]
    fn enumeration_equals_brute_force(
        nu in 1usize..=2, nt in 1usize..=3, h in 1usize..=4, na in 0usize..=3, nb in 2usize..=3,
        r in proptest::collection::vec(0.0f64..1.0, 48),
    ) {
        let p = random_problem(nu, nt, h, na, nb, &r);
        let tree = ActionTree::new(&p).unwrap();
        prop_assume!(tree.total_leaves() <= 6000);
        let leaves = all_leaves(&tree);
        let (seq, j) = argmin(&leaves);
        let res = enumerate(&tree);
        prop_assert_eq!(&res.actions, &seq);
        prop_assert_eq!(res.objective, j);
        prop_assert_eq!(*res.actions.last().unwrap(), 0);
        // Brute force with the NBO objective itself.
        let mut obj = NboObjective::new(&p);
        let best_nbo = leaves
            .iter()
            .map(|(s, _)| obj.value(&tree.plan_of(s).to_flat(), Parametrization::Controls))
            .fold(f64::INFINITY, f64::min);
        let jn = nbo_value(&p, &tree, &res.actions);
        prop_assert!((jn - res.objective).abs() <= 1e-12 * jn, "{} vs {}", jn, res.objective);
        prop_assert!((best_nbo - res.objective).abs() <= 1e-12 * best_nbo);
        // Every node is counted.
        prop_assert_eq!(res.stats.leaves, tree.total_leaves());
        prop_assert_eq!(res.stats.nodes_generated, tree.total_nodes());
        prop_assert_eq!(res.stats.nodes_pruned_by_bound, 0);
    }

    /// Branch-and-bound (every child order, with and without a beam
    /// incumbent) returns exactly the leaf of enumeration.
    #[test]
    fn branch_and_bound_equals_enumeration(
        nu in 1usize..=2, nt in 1usize..=3, h in 1usize..=5, na in 0usize..=3, nb in 2usize..=4,
        r in proptest::collection::vec(0.0f64..1.0, 48),
    ) {
        let p = random_problem(nu, nt, h, na, nb, &r);
        let tree = ActionTree::new(&p).unwrap();
        prop_assume!(tree.total_nodes() <= 200_000);
        let reference = enumerate(&tree);
        for order in [ChildOrder::Lexicographic, ChildOrder::PartialCost, ChildOrder::Bound] {
            for warm_beam in [0, 1, 3] {
                let s = ExactSettings { method: ExactMethod::BranchAndBound, order, warm_beam, ..ExactSettings::default() };
                let res = exact::solve(&tree, &s).unwrap();
                prop_assert_eq!(&res.actions, &reference.actions, "{:?} warm {}", order, warm_beam);
                prop_assert_eq!(res.objective, reference.objective);
                prop_assert!(res.stats.leaves <= reference.stats.leaves);
            }
        }
        // The best `keep` leaves agree too.
        let keep = 1 + (r[47] * 4.0) as usize;
        let enum_settings = ExactSettings { method: ExactMethod::Enumerate, ..ExactSettings::default() };
        let (_, top_e) = exact::solve_top(&tree, &enum_settings, keep).unwrap();
        for order in [ChildOrder::PartialCost, ChildOrder::Bound] {
            let s = ExactSettings { order, warm_beam: 2, ..ExactSettings::default() };
            let (best, top_b) = exact::solve_top(&tree, &s, keep).unwrap();
            prop_assert_eq!(&top_b, &top_e);
            prop_assert_eq!(&best.actions, &reference.actions);
        }
        for warm_beam in [0, 2] {
            let s = ExactSettings { method: ExactMethod::BestFirst, warm_beam, ..ExactSettings::default() };
            let (best, top_b) = exact::solve_top(&tree, &s, keep).unwrap();
            prop_assert_eq!(&top_b, &top_e);
            prop_assert_eq!(&best.actions, &reference.actions);
            prop_assert_eq!(best.objective, reference.objective);
        }
    }

    /// The best `keep` leaves of enumeration are the `keep` best distinct
    /// depth H − 1 nodes of brute force.
    #[test]
    fn top_leaves_equal_brute_force(
        nu in 1usize..=2, nt in 1usize..=2, h in 1usize..=4, na in 0usize..=2, nb in 2usize..=3, keep in 1usize..=6,
        r in proptest::collection::vec(0.0f64..1.0, 48),
    ) {
        let p = random_problem(nu, nt, h, na, nb, &r);
        let tree = ActionTree::new(&p).unwrap();
        prop_assume!(tree.total_leaves() <= 6000);
        let leaves = all_leaves(&tree);
        let mut groups: Vec<(Vec<usize>, f64)> = leaves.into_iter().filter(|(s, _)| *s.last().unwrap() == 0).collect();
        groups.sort_by(|x, y| x.1.total_cmp(&y.1).then(x.0.cmp(&y.0)));
        // Distinct objective values, the lexicographically first of each.
        groups.dedup_by(|x, y| x.1 == y.1);
        groups.truncate(keep);
        let (_, top) = exact::solve_top(&tree, &ExactSettings { method: ExactMethod::Enumerate, ..ExactSettings::default() }, keep).unwrap();
        prop_assert_eq!(&top, &groups);
        let (_, top) = exact::solve_top(&tree, &ExactSettings::default(), keep).unwrap();
        prop_assert_eq!(&top, &groups);
    }

    /// The bounds are admissible: for every node of a small tree, the
    /// node's bound and the root's per-depth bound are at most the best
    /// leaf below it.
    #[test]
    fn bounds_are_admissible(
        nu in 1usize..=2, nt in 1usize..=2, h in 2usize..=7, na in 0usize..=2, nb in 2usize..=3,
        r in proptest::collection::vec(0.0f64..1.0, 48),
    ) {
        let p = random_problem(nu, nt, h, na, nb, &r);
        let tree = ActionTree::new(&p).unwrap();
        prop_assume!(tree.total_leaves() <= 4000);
        let leaves = all_leaves(&tree);
        let root = super::bound::RootBound::new(&tree);
        let b = tree.branching();
        for d in 0..h {
            let group = b.pow((h - d) as u32);
            for (g, chunk) in leaves.chunks(group).enumerate() {
                let best = chunk.iter().map(|l| l.1).fold(f64::INFINITY, f64::min);
                let prefix = &chunk[0].0[..d];
                let node = node_of(&tree, prefix);
                let lb = tree.node_bound(&node, &root);
                prop_assert!(lb <= best * (1.0 + 1e-13), "depth {} node {}: bound {} > best {}", d, g, lb, best);
                prop_assert!(node.g + root.rest[d] <= best * (1.0 + 1e-13));
                if d + 1 == h {
                    prop_assert_eq!(node.g, best);
                }
            }
        }
    }

    /// With wind and an occluder between the first UAV and the first
    /// target: enumeration is the brute-force optimum of the NBO objective
    /// (which sees the same occlusion), branch-and-bound returns it, and
    /// every bound stays admissible (an occluded pair only loses
    /// information, so bounds built from information upper bounds still
    /// hold).
    #[test]
    fn exact_search_is_exact_with_wind_and_occlusion(
        nu in 1usize..=2, nt in 1usize..=2, h in 2usize..=5, na in 0usize..=2, nb in 2usize..=3,
        r in proptest::collection::vec(0.0f64..1.0, 48),
    ) {
        let p = random_problem(nu, nt, h, na, nb, &r);
        let (u, t) = (&p.uavs[0].state, &p.targets[0].mean);
        let env = crate::model::environment::Environment {
            wind: nalgebra::Vector2::new(6.0 * r[44] - 3.0, 6.0 * r[45] - 3.0),
            obstacles: vec![crate::model::environment::Obstacle {
                center: nalgebra::Vector2::new(0.5 * (u.x + t[0]), 0.5 * (u.y + t[1])),
                radius: 5.0 + 25.0 * r[46],
                no_fly: false,
                occludes: true,
            }],
            min_separation: 0.0,
        };
        let p = p.with_environment(env).unwrap();
        let tree = ActionTree::new(&p).unwrap();
        prop_assume!(tree.total_leaves() <= 3000);
        let (leaves, _, reference) = check_leaves_and_enumeration(&p, &tree)?;
        for order in [ChildOrder::Lexicographic, ChildOrder::PartialCost, ChildOrder::Bound] {
            let s = ExactSettings { method: ExactMethod::BranchAndBound, order, warm_beam: 1, ..ExactSettings::default() };
            let res = exact::solve(&tree, &s).unwrap();
            prop_assert_eq!(&res.actions, &reference.actions, "{:?}", order);
            prop_assert_eq!(res.objective, reference.objective);
        }
        check_bounds_below_leaves(&tree, &leaves, h)?;
    }

    /// PrunMethod-A and -B agree with a direct implementation of the
    /// seed's Algorithms 1 and 2 on the model primitives.
    #[test]
    fn pruning_matches_reference(
        nu in 1usize..=2, nt in 1usize..=3, h in 1usize..=5, na in 0usize..=2, nb in 2usize..=3,
        k in 1usize..=12, wsel in 0usize..=3,
        r in proptest::collection::vec(0.0f64..1.0, 48),
    ) {
        let p = random_problem(nu, nt, h, na, nb, &r);
        let tree = ActionTree::new(&p).unwrap();
        prop_assume!(tree.branching() <= 36);
        for rule in [PruneRule::A, PruneRule::B { weight: [0.0, 0.3, 0.5, 1.0][wsel] }] {
            let res = prune::solve(&tree, &PruneSettings { rule, k, ..PruneSettings::default() }).unwrap();
            let (seq, j) = reference_prune(&p, &tree, rule, k);
            prop_assert_eq!(&res.actions, &seq, "{:?}", rule);
            prop_assert!((res.objective - j).abs() <= 1e-12 * j);
        }
    }

    /// With K at least the width of the tree, pruning and beam keep every
    /// node and return the exact optimum.
    #[test]
    fn full_width_pruning_and_beam_are_exact(
        nu in 1usize..=2, nt in 1usize..=2, h in 1usize..=4, na in 0usize..=2, nb in 2usize..=3,
        r in proptest::collection::vec(0.0f64..1.0, 48),
    ) {
        let p = random_problem(nu, nt, h, na, nb, &r);
        let tree = ActionTree::new(&p).unwrap();
        prop_assume!(tree.total_nodes() <= 50_000);
        let reference = enumerate(&tree);
        let k = tree.total_leaves() as usize;
        for rule in [PruneRule::A, PruneRule::B { weight: 0.5 }] {
            let res = prune::solve(&tree, &PruneSettings { rule, k, ..PruneSettings::default() }).unwrap();
            prop_assert_eq!(&res.actions, &reference.actions);
            prop_assert_eq!(res.objective, reference.objective);
            prop_assert_eq!(res.status, crate::outcome::SolveStatus::Optimal);
        }
        let res = beam::solve(&tree, &BeamSettings { k, ..BeamSettings::default() }).unwrap();
        prop_assert_eq!(&res.actions, &reference.actions);
        prop_assert_eq!(res.objective, reference.objective);
        prop_assert_eq!(res.status, crate::outcome::SolveStatus::Optimal);
    }
}

/// Direct implementation of PrunMethod-A/B (spec §4) over explicit action
/// sequences: positions by rolling out [`crate::model::Physics::step_control`], scores from
/// [`crate::model::SensorParams::covariance`] over the covering pairs
/// ([`crate::model::Physics::covers`] at the node's own position and
/// heading), divided by `Pd` (spec §10), leaves scored by [`NboObjective`].
fn reference_prune(p: &Problem, tree: &ActionTree, rule: PruneRule, k: usize) -> (Vec<usize>, f64) {
    let disc = p.discrete.as_ref().unwrap();
    let (a, n, h) = (disc.len(), p.uavs.len(), p.horizon);
    let b = a.pow(n as u32);
    let means: Vec<_> = (0..p.targets.len()).map(|i| p.nominal_means(i)).collect();
    let position = |seq: &[usize], j: usize| -> UavState {
        let u = &p.uavs[j];
        let mut s = u.state;
        for &act in seq {
            let aj = (act / a.pow((n - 1 - j) as u32)) % a;
            s = p.physics().step_control(&s, disc.action(aj), &u.limits);
        }
        s
    };
    let trace_r = |seq: &[usize]| -> f64 {
        let depth = seq.len();
        let mut t = 0.0;
        for j in 0..n {
            let s = position(seq, j);
            let u = &p.uavs[j];
            for m in &means {
                let tp = nalgebra::Vector2::new(m[depth - 1][0], m[depth - 1][1]);
                let pos = nalgebra::Vector2::new(s.x, s.y);
                if !p.physics().covers(&u.sensor, pos, s.heading, tp) {
                    continue;
                }
                let r = u.sensor.covariance(tp - pos, u.altitude);
                let pd = u.sensor.detection_probability;
                t += if pd < 1.0 {
                    r[(0, 0)] / pd + r[(1, 1)] / pd
                } else {
                    r[(0, 0)] + r[(1, 1)]
                };
            }
        }
        t
    };
    let mut kept: Vec<(Vec<usize>, f64)> = vec![(Vec::new(), 0.0)];
    for _depth in 1..=h {
        let mut cands: Vec<(f64, Vec<usize>, f64)> = Vec::new();
        for (seq, bc) in &kept {
            for act in 0..b {
                let mut child = seq.clone();
                child.push(act);
                let t = trace_r(&child);
                let score = match rule {
                    PruneRule::A => t,
                    PruneRule::B { weight } => weight * t + (1.0 - weight) * bc,
                };
                cands.push((score, child, bc + t));
            }
        }
        cands.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        cands.truncate(k);
        cands.sort_by(|x, y| x.1.cmp(&y.1));
        kept = cands.into_iter().map(|(_, s, bc)| (s, bc)).collect();
    }
    let mut obj = NboObjective::new(p);
    let mut best: Option<(Vec<usize>, f64)> = None;
    for (seq, _) in kept {
        let j = obj.value(&tree.plan_of(&seq).to_flat(), Parametrization::Controls);
        if best.as_ref().is_none_or(|b| j < b.1) {
            best = Some((seq, j));
        }
    }
    best.unwrap()
}

/// Siblings share their position, so every rule keeps the first `K`
/// actions at depth 1; with `K = 1` both rules follow action 0 throughout.
#[test]
fn pruning_hand_checked_cases() {
    let s = Scenario::preset("paper").unwrap().with_horizon(5).unwrap();
    let tree = ActionTree::new(&s.problem).unwrap();
    for rule in [PruneRule::A, PruneRule::B { weight: 0.5 }] {
        let r = prune::solve(
            &tree,
            &PruneSettings {
                rule,
                k: 1,
                ..PruneSettings::default()
            },
        )
        .unwrap();
        assert_eq!(r.actions, vec![0; 5]);
        assert_eq!(r.stats.nodes_generated, 5 * 6);
        assert_eq!(r.stats.leaves, 1);
        let et = prune::build(&tree, Some(rule), 4);
        let first: Vec<u32> = et.levels[0].iter().map(|n| n.action).collect();
        assert_eq!(first, vec![0, 1, 2, 3]);
        assert!(et.levels.iter().all(|l| l.len() == 4));
    }
    // K = B with rule A: each depth keeps all children of the parent whose
    // next position has the smallest tr(R) — greedy in tr(R).
    let et = prune::build(&tree, Some(PruneRule::A), 6);
    for level in &et.levels {
        assert!(level.iter().all(|n| n.parent == level[0].parent));
    }
}

#[test]
fn enumeration_over_the_node_budget_is_refused() {
    let s = Scenario::preset("paper").unwrap(); // H = 10: 72.6 M nodes
    let tree = ActionTree::new(&s.problem).unwrap();
    let e = exact::solve(
        &tree,
        &ExactSettings {
            method: ExactMethod::Enumerate,
            ..ExactSettings::default()
        },
    )
    .unwrap_err();
    match e {
        Error::Input(e) => {
            assert_eq!(e.key, "node_budget");
            assert!(e.message.contains("--node-budget"), "{}", e.message);
            assert!(e.message.contains("--solver tree"), "{}", e.message);
            assert!(e.message.contains("prune"), "{}", e.message);
        }
        other => panic!("unexpected {other:?}"),
    }
    // A horizon whose node count overflows u64 is refused too.
    let big = Scenario::preset("paper").unwrap().with_horizon(40).unwrap();
    let tree = ActionTree::new(&big.problem).unwrap();
    assert_eq!(tree.total_nodes(), u64::MAX);
    assert!(
        exact::solve(
            &tree,
            &ExactSettings {
                method: ExactMethod::Enumerate,
                ..ExactSettings::default()
            }
        )
        .is_err()
    );
    assert!(
        prune::solve(
            &tree,
            &PruneSettings {
                k: usize::MAX,
                ..PruneSettings::default()
            }
        )
        .is_err()
    );
}

#[test]
fn paper_tree_methods_agree_and_match_the_objective() {
    let s = Scenario::preset("paper").unwrap().with_horizon(5).unwrap();
    let tree = ActionTree::new(&s.problem).unwrap();
    let e = enumerate(&tree);
    let b = exact::solve(&tree, &ExactSettings::default()).unwrap();
    assert_eq!(e.actions, b.actions);
    assert_eq!(e.objective, b.objective);
    assert_eq!(e.stats.leaves, 7776);
    assert_eq!(e.stats.nodes_generated, 6 + 36 + 216 + 1296 + 7776);
    assert_eq!(e.stats.nodes_expanded, 1 + 6 + 36 + 216 + 1296);
    assert!(b.stats.nodes_expanded < e.stats.nodes_expanded);
    let jn = nbo_value(&s.problem, &tree, &b.actions);
    assert!((jn - b.objective).abs() <= 1e-12 * jn);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// `R⁻¹ ⪯ U` for every UAV position in the disc (random sensors, both
    /// orders of range and bearing noise, discs near and far).
    #[test]
    fn information_bound_dominates_every_position_in_the_disc(
        rn in 0.0f64..0.3, bn in 0.0f64..0.3, floor in 0.1f64..3.0, alt in 5.0f64..150.0,
        cx in -300.0f64..300.0, cy in -300.0f64..300.0, r in 0.0f64..200.0,
        samples in proptest::collection::vec((0.0f64..1.0, 0.0f64..std::f64::consts::TAU), 64),
    ) {
        let sensor = crate::model::SensorParams { range_noise: rn, bearing_noise: bn, floor, ..Default::default() };
        let target = nalgebra::Vector2::new(10.0, -20.0);
        let centre = nalgebra::Vector2::new(cx, cy);
        let u = super::bound::info_bound(&sensor, alt * alt, target - centre, r);
        let um = nalgebra::Matrix2::new(u[0], u[1], u[1], u[2]);
        for &(t, ang) in &samples {
            // Points in the disc, including its boundary.
            let rad = r * t.sqrt().max(if t > 0.9 { 1.0 } else { 0.0 });
            let pos = centre + nalgebra::Vector2::new(ang.cos(), ang.sin()) * rad;
            let info = crate::model::sensor::unpack2(sensor.information(target - pos, alt));
            let diff = um - info;
            let eig = diff.symmetric_eigenvalues();
            let scale = info.norm();
            prop_assert!(eig.min() >= -1e-12 * scale, "U − R⁻¹ has eigenvalue {} (scale {})", eig.min(), scale);
        }
    }
}

/// A parsed constraint of an exported LP: linear terms, products, rhs.
#[derive(Debug)]
struct LpRow {
    name: String,
    linear: Vec<(f64, String)>,
    products: Vec<(String, String)>,
    rhs: f64,
}

/// Objective terms, constraints, bounds and binaries of a parsed LP.
type ParsedLp = (
    Vec<(f64, String)>,
    Vec<LpRow>,
    std::collections::HashMap<String, (f64, f64)>,
    Vec<String>,
);

/// Minimal reader of the LP text written by the export (its own layout);
/// asserts the structure on the way.
fn parse_lp(text: &str) -> ParsedLp {
    assert!(!text.contains('^'), "powers are not allowed");
    let mut section = "";
    let mut order = Vec::new();
    let mut stmt = String::new();
    let mut obj = Vec::new();
    let mut rows = Vec::new();
    let mut bounds = std::collections::HashMap::new();
    let mut bins = Vec::new();
    let flush_row = |stmt: &str, rows: &mut Vec<LpRow>| {
        let (name, body) = stmt.split_once(':').expect("named constraint");
        let (lhs, rhs) = body.rsplit_once(" = ").expect("equality");
        let toks: Vec<&str> = lhs.split_whitespace().collect();
        let mut row = LpRow {
            name: name.trim().into(),
            linear: vec![],
            products: vec![],
            rhs: rhs.trim().parse().unwrap(),
        };
        let mut t = 0;
        let mut in_bracket = false;
        while t < toks.len() {
            match toks[t] {
                "[" => {
                    in_bracket = true;
                    t += 1;
                }
                "]" => {
                    in_bracket = false;
                    t += 1;
                }
                "+" | "-" if in_bracket => {
                    assert_eq!(toks[t], "+");
                    assert_eq!(toks[t + 2], "*");
                    row.products.push((toks[t + 1].into(), toks[t + 3].into()));
                    t += 4;
                }
                "+" | "-" => {
                    let sign = if toks[t] == "-" { -1.0 } else { 1.0 };
                    if let Ok(c) = toks[t + 1].parse::<f64>() {
                        row.linear.push((sign * c, toks[t + 2].into()));
                        t += 3;
                    } else {
                        row.linear.push((sign, toks[t + 1].into()));
                        t += 2;
                    }
                }
                other => panic!("unexpected token {other:?} in {stmt}"),
            }
        }
        assert!(!in_bracket, "unbalanced brackets in {stmt}");
        rows.push(row);
    };
    for line in text.lines() {
        if line.starts_with('\\') {
            continue;
        }
        match line {
            "Minimize" | "Subject To" | "Bounds" | "Binaries" | "End" => {
                if section == "Subject To" && !stmt.is_empty() {
                    flush_row(&stmt, &mut rows);
                    stmt.clear();
                }
                section = line;
                order.push(line.to_string());
                continue;
            }
            _ => {}
        }
        match section {
            "Minimize" => {
                let body = line.trim_start().strip_prefix("obj:").unwrap_or(line);
                let toks: Vec<&str> = body.split_whitespace().collect();
                for pair in toks.chunks(2) {
                    assert_eq!(pair[0], "+");
                    obj.push((1.0, pair[1].to_string()));
                }
            }
            "Subject To" => {
                if line.starts_with("   ") {
                    stmt.push_str(line);
                } else {
                    if !stmt.is_empty() {
                        flush_row(&stmt, &mut rows);
                    }
                    stmt = line.to_string();
                }
            }
            "Bounds" => {
                let t: Vec<&str> = line.split_whitespace().collect();
                assert_eq!((t.len(), t[1], t[3]), (5, "<=", "<="), "{line}");
                let (l, u): (f64, f64) = (t[0].parse().unwrap(), t[4].parse().unwrap());
                assert!(l.is_finite() && u.is_finite() && l <= u, "{line}");
                assert!(
                    bounds.insert(t[2].to_string(), (l, u)).is_none(),
                    "duplicate bound {line}"
                );
            }
            "Binaries" => bins.extend(line.split_whitespace().map(String::from)),
            _ => panic!("text outside a section: {line}"),
        }
    }
    assert_eq!(
        order,
        ["Minimize", "Subject To", "Bounds", "Binaries", "End"]
    );
    (obj, rows, bounds, bins)
}

/// The export is well-formed, every variable is declared, and the optimal
/// leaf's exact solution satisfies every constraint with objective J*.
#[test]
fn exported_minlp_is_well_formed_and_contains_the_optimum() {
    use crate::minlp::{ExportMethod, ExportOptions, minlp_lp_with_summary};
    use std::collections::HashMap;
    let mut cases: Vec<(Problem, ExportMethod)> = Vec::new();
    let mut paper = Scenario::preset("paper")
        .unwrap()
        .with_horizon(3)
        .unwrap()
        .problem;
    paper.discrete.as_mut().unwrap().banks.truncate(3);
    cases.push((paper.clone(), ExportMethod::Full));
    cases.push((
        Scenario::preset("paper")
            .unwrap()
            .with_horizon(4)
            .unwrap()
            .problem,
        ExportMethod::PruneB { k: 5, w: 0.5 },
    ));
    cases.push((
        Scenario::preset("team")
            .unwrap()
            .with_horizon(2)
            .unwrap()
            .problem,
        ExportMethod::Full,
    ));
    let mut pos = Scenario::preset("team")
        .unwrap()
        .with_horizon(3)
        .unwrap()
        .problem;
    pos.objective = crate::filter::ObjectiveKind::Position;
    cases.push((pos, ExportMethod::PruneA { k: 4 }));
    // Footprints (spec §10): a side-looking sector with Pd < 1 on paper,
    // and on team a forward sector on one UAV and a range limit that some
    // nodes exceed on the other.
    let mut side = Scenario::preset("paper")
        .unwrap()
        .with_horizon(4)
        .unwrap()
        .problem;
    side.uavs[0].sensor.footprint.fov = 60f64.to_radians();
    side.uavs[0].sensor.footprint.fov_center = 90f64.to_radians();
    side.uavs[0].sensor.detection_probability = 0.8;
    cases.push((side.clone(), ExportMethod::Full));
    cases.push((side, ExportMethod::PruneB { k: 7, w: 0.5 }));
    let mut team = Scenario::preset("team")
        .unwrap()
        .with_horizon(3)
        .unwrap()
        .problem;
    team.uavs[0].sensor.footprint.fov = 120f64.to_radians();
    team.uavs[1].sensor.footprint.max_range = 60.0;
    team.uavs[1].sensor.detection_probability = 0.6;
    cases.push((team, ExportMethod::Full));
    for (p, method) in cases {
        let (text, summary) = minlp_lp_with_summary(&p, &ExportOptions::new(method)).unwrap();
        let (obj, rows, bounds, bins) = parse_lp(&text);
        let tree = ActionTree::new(&p).unwrap();
        let expected = match method {
            ExportMethod::Full => enumerate(&tree),
            ExportMethod::PruneA { k } => prune::solve(
                &tree,
                &PruneSettings {
                    rule: PruneRule::A,
                    k,
                    ..PruneSettings::default()
                },
            )
            .unwrap(),
            ExportMethod::PruneB { k, w } => prune::solve(
                &tree,
                &PruneSettings {
                    rule: PruneRule::B { weight: w },
                    k,
                    ..PruneSettings::default()
                },
            )
            .unwrap(),
        };
        assert_eq!(summary.tree_optimum, expected.objective);
        assert_eq!(summary.actions, expected.actions);
        assert_eq!(bins.len(), summary.binaries);
        assert_eq!(rows.len(), summary.constraints);
        // Every variable is declared exactly once.
        let declared: std::collections::HashSet<&String> =
            bounds.keys().chain(bins.iter()).collect();
        assert_eq!(declared.len(), bounds.len() + bins.len());
        for row in &rows {
            for (_, v) in &row.linear {
                assert!(declared.contains(v), "{v} undeclared ({})", row.name);
            }
            for (x, y) in &row.products {
                assert!(declared.contains(x) && declared.contains(y));
                assert_ne!(x, y, "squares are not written");
            }
        }
        // The solution of the best leaf.
        let mut val: HashMap<String, f64> = HashMap::new();
        for b in &bins {
            val.insert(b.clone(), 0.0);
        }
        val.insert("v_0_0".into(), 1.0);
        // Node indices along the best path: re-derive from the binaries'
        // names via the pruned tree.
        let rule = match method {
            ExportMethod::Full => None,
            ExportMethod::PruneA { .. } => Some(PruneRule::A),
            ExportMethod::PruneB { w, .. } => Some(PruneRule::B { weight: w }),
        };
        let k = match method {
            ExportMethod::Full => usize::MAX,
            ExportMethod::PruneA { k } | ExportMethod::PruneB { k, .. } => k,
        };
        let et = prune::build(&tree, rule, k);
        let h = p.horizon;
        let mut path_idx = vec![0usize; h];
        {
            // Walk down the surviving nodes following the actions.
            let mut parent = 0usize;
            for (d, slot) in path_idx.iter_mut().enumerate() {
                let level = &et.levels[d];
                let idx = level
                    .iter()
                    .position(|n| {
                        n.survives
                            && n.parent as usize == parent
                            && n.action as usize == expected.actions[d]
                    })
                    .unwrap();
                *slot = idx;
                parent = idx;
            }
        }
        let mut states: Vec<UavState> = p.uavs.iter().map(|u| u.state).collect();
        for d in 0..h {
            let level = &et.levels[d];
            let new_id = level[..path_idx[d]].iter().filter(|n| n.survives).count();
            val.insert(format!("v_{}_{new_id}", d + 1), 1.0);
            let node = &level[path_idx[d]];
            for (j, u) in p.uavs.iter().enumerate() {
                states[j] = p.physics().step_control(
                    &states[j],
                    p.discrete
                        .as_ref()
                        .unwrap()
                        .action(tree.uav_action(node.action as usize, j)),
                    &u.limits,
                );
            }
            assert_eq!(states, node.states);
        }
        const RC: [&str; 10] = ["00", "01", "02", "03", "11", "12", "13", "22", "23", "33"];
        let mut j_total = 0.0;
        for i in 0..p.targets.len() {
            let model = p.target_model(i);
            let means = p.nominal_means(i);
            let mut cov = p.targets[i].cov;
            for k in 1..=h {
                let f = model.f();
                let pp = f * cov * f.transpose() + model.q().to_matrix();
                let m = pp.try_inverse().unwrap();
                let node = &et.levels[k - 1][path_idx[k - 1]];
                let mut w = nalgebra::Matrix2::zeros();
                for (j, u) in p.uavs.iter().enumerate() {
                    // Spec §10: covering UAVs add Pd R⁻¹ (at the node's
                    // own position and heading), the others nothing.
                    let s = &node.states[j];
                    let (tp, pos) = (
                        nalgebra::Vector2::new(means[k - 1][0], means[k - 1][1]),
                        nalgebra::Vector2::new(s.x, s.y),
                    );
                    if !p.physics().covers(&u.sensor, pos, s.heading, tp) {
                        continue;
                    }
                    let info =
                        crate::model::sensor::unpack2(u.sensor.information(tp - pos, u.altitude));
                    w += info * u.sensor.detection_probability;
                }
                let mut a = m;
                for r in 0..2 {
                    for c in 0..2 {
                        a[(r, c)] += w[(r, c)];
                    }
                }
                cov = a.try_inverse().unwrap();
                j_total += match p.objective {
                    crate::filter::ObjectiveKind::Trace => cov.trace(),
                    crate::filter::ObjectiveKind::Position => cov[(0, 0)] + cov[(1, 1)],
                };
                for rc in RC.iter() {
                    let (r, c) = (rc.as_bytes()[0] - b'0', rc.as_bytes()[1] - b'0');
                    let (r, c) = (r as usize, c as usize);
                    val.insert(format!("P_{i}_{k}_{rc}"), cov[(r, c)]);
                    val.insert(format!("A_{i}_{k}_{rc}"), a[(r, c)]);
                    if k >= 2 {
                        val.insert(format!("Pp_{i}_{k}_{rc}"), pp[(r, c)]);
                        val.insert(format!("M_{i}_{k}_{rc}"), m[(r, c)]);
                    }
                }
            }
        }
        assert!((j_total - expected.objective).abs() <= 1e-9 * j_total);
        assert_eq!(val.len(), declared.len(), "a value for every variable");
        let objective: f64 = obj.iter().map(|(c, v)| c * val[v]).sum();
        assert!(
            (objective - expected.objective).abs() <= 1e-9 * objective,
            "{objective} vs {}",
            expected.objective
        );
        for row in &rows {
            let lhs: f64 = row.linear.iter().map(|(c, v)| c * val[v]).sum::<f64>()
                + row
                    .products
                    .iter()
                    .map(|(x, y)| val[x] * val[y])
                    .sum::<f64>();
            let scale = 1.0
                + row
                    .linear
                    .iter()
                    .map(|(c, v)| (c * val[v]).abs())
                    .sum::<f64>()
                + row
                    .products
                    .iter()
                    .map(|(x, y)| (val[x] * val[y]).abs())
                    .sum::<f64>();
            assert!(
                (lhs - row.rhs).abs() <= 1e-9 * scale,
                "{}: {lhs} vs {}",
                row.name,
                row.rhs
            );
        }
        for (v, (l, u)) in &bounds {
            assert!(
                val[v] >= *l && val[v] <= *u,
                "{v} = {} outside [{l}, {u}]",
                val[v]
            );
        }
    }
}

#[test]
fn export_over_the_node_budget_is_refused() {
    use crate::minlp::{ExportMethod, ExportOptions, minlp_lp};
    let p = Scenario::preset("paper").unwrap().problem;
    let e = minlp_lp(&p, &ExportOptions::new(ExportMethod::Full)).unwrap_err();
    assert!(
        matches!(&e, Error::Input(i) if i.key == "node_budget" && i.message.contains("--node-budget")),
        "{e}"
    );
    assert!(
        minlp_lp(
            &p,
            &ExportOptions::new(ExportMethod::PruneB { k: 10, w: 0.5 })
        )
        .is_ok()
    );
}

/// Every tree solver builds from the registry and reports its statistics;
/// the hybrid is never worse than the discrete optimum, scored by the NBO
/// objective.
#[test]
fn planners_report_statistics_and_hybrid_never_loses_to_the_tree() {
    use crate::planner::{PlannerSettings, SolverStats};
    let s = Scenario::preset("paper").unwrap().with_horizon(6).unwrap();
    let p = &s.problem;
    let mut obj = NboObjective::new(p);
    let mut results = std::collections::HashMap::new();
    for name in ["tree", "prune-a", "prune-b", "beam", "hybrid"] {
        let cfg = PlannerSettings::default_for(name).unwrap().with_k(20);
        let mut planner = cfg.build().unwrap();
        assert_eq!(planner.name(), name);
        let out = planner.plan(p, None).unwrap();
        out.plan.validate(p).unwrap();
        let j = obj.value(&out.plan.to_flat(), Parametrization::Controls);
        assert!(
            (j - out.objective).abs() <= 1e-12 * j,
            "{name}: {j} vs {}",
            out.objective
        );
        let ts = match &out.stats {
            SolverStats::Tree(t) => t.clone(),
            SolverStats::Hybrid(h) => h.discrete.clone(),
            other => panic!("{name}: unexpected statistics {other:?}"),
        };
        assert!(!ts.method.is_empty(), "{name}: no method");
        assert!(ts.counts.nodes_generated > 0 && ts.counts.nodes_expanded > 0);
        assert!(ts.counts.leaves > 0 && ts.counts.leaves_total >= ts.counts.leaves);
        assert_eq!(out.iterations() as u64, out.stats.iterations());
        if name.starts_with("prune") || name == "beam" {
            assert_eq!(ts.k, Some(20));
        }
        if name == "prune-b" {
            assert_eq!(ts.weight, Some(0.5));
        }
        results.insert(name, out);
    }
    let tree_j = results["tree"].objective;
    for name in ["prune-a", "prune-b", "beam"] {
        assert!(
            results[name].objective >= tree_j,
            "{name} beats the exact optimum"
        );
    }
    let hybrid = &results["hybrid"];
    assert!(hybrid.objective <= tree_j);
    let SolverStats::Hybrid(hs) = &hybrid.stats else {
        panic!("hybrid statistics")
    };
    assert_eq!(
        hs.discrete_objective,
        obj.value(&results["tree"].plan.to_flat(), Parametrization::Controls)
    );
    assert_eq!(hs.seeds.len(), 5);
    // With a warm plan, it is refined too.
    let PlannerSettings::Hybrid(mut hsettings) = PlannerSettings::default_for("hybrid").unwrap()
    else {
        panic!("hybrid settings")
    };
    hsettings.leaves = 2;
    let warm = crate::plan::Plan::zeros(p);
    let out = PlannerSettings::Hybrid(hsettings)
        .build()
        .unwrap()
        .plan(p, Some(&warm))
        .unwrap();
    let SolverStats::Hybrid(hs) = &out.stats else {
        panic!("hybrid statistics")
    };
    assert_eq!(hs.seeds.len(), 3);
    assert!(out.objective <= tree_j);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// The hybrid's result is never worse than the best discrete leaf.
    #[test]
    fn hybrid_is_never_worse_than_the_discrete_optimum(
        nu in 1usize..=2, nt in 1usize..=2, h in 2usize..=4, na in 0usize..=2, nb in 2usize..=3,
        r in proptest::collection::vec(0.0f64..1.0, 48),
    ) {
        let p = random_problem(nu, nt, h, na, nb, &r);
        let tree = ActionTree::new(&p).unwrap();
        let exact = exact::solve(&tree, &ExactSettings::default()).unwrap();
        let out = super::hybrid::HybridPlanner::default().plan(&p, None).unwrap();
        prop_assert!(out.status != crate::outcome::SolveStatus::TimeLimit);
        let discrete = nbo_value(&p, &tree, &exact.actions);
        prop_assert!(out.objective <= discrete, "{} > {}", out.objective, discrete);
        let mut obj = NboObjective::new(&p);
        prop_assert_eq!(out.objective, obj.value(&out.plan.to_flat(), Parametrization::Controls));
        out.plan.validate(&p).unwrap();
    }
}

/// When branch-and-bound reaches its expansion limit the hybrid adds the
/// beam's leaves, with the same guarantee against the best of them.
#[test]
fn hybrid_falls_back_to_the_beam_on_large_trees() {
    use super::hybrid::{HybridPlanner, HybridSettings};
    let p = Scenario::preset("paper")
        .unwrap()
        .with_horizon(10)
        .unwrap()
        .problem;
    let mut planner = HybridPlanner::new(HybridSettings {
        max_expansions: 20,
        beam_k: 8,
        leaves: 3,
        ..HybridSettings::default()
    });
    let out = planner.plan(&p, None).unwrap();
    assert_eq!(out.solver, "hybrid");
    let crate::outcome::SolverStats::Hybrid(hs) = &out.stats else {
        panic!("hybrid statistics")
    };
    assert_eq!(hs.discrete.method, "bnb+beam");
    let tree = ActionTree::new(&p).unwrap();
    let limited = ExactSettings {
        max_expansions: Some(20),
        ..ExactSettings::default()
    };
    let (e, etop) = exact::solve_top(&tree, &limited, 3).unwrap();
    assert_eq!(e.status, crate::outcome::SolveStatus::IterationLimit);
    assert!(e.stats.nodes_expanded >= 20 && e.stats.nodes_expanded < 40);
    assert_eq!(etop.len(), 3);
    // Stopped before any leaf is known, it finishes the first dive.
    let tiny = ExactSettings {
        max_expansions: Some(1),
        ..ExactSettings::default()
    };
    let (t, _) = exact::solve_top(&tree, &tiny, 1).unwrap();
    assert!(t.objective.is_finite());
    let (b, top) = beam::solve_top(&tree, 8, 3).unwrap();
    assert_eq!(top.len(), 3);
    assert_eq!(b.actions, top[0].0);
    assert!(top.windows(2).all(|w| w[0].1 <= w[1].1));
    let best = if etop[0].1 <= top[0].1 {
        &etop[0].0
    } else {
        &top[0].0
    };
    let discrete = nbo_value(&p, &tree, best);
    assert_eq!(hs.discrete_objective, discrete);
    assert!(out.objective <= discrete);
}

/// Trees whose per-depth buffers would exceed the memory limit are refused
/// before the search allocates them.
#[test]
fn searches_with_oversized_buffers_are_refused() {
    let mut p = Scenario::preset("team").unwrap().problem; // 2 UAVs, 3 targets, H = 10
    let d = p.discrete.as_mut().unwrap();
    d.accels = (0..10).map(|i| -3.0 + 6.0 * i as f64 / 9.0).collect();
    d.banks = (0..100)
        .map(|i| (-5.0 + 10.0 * i as f64 / 99.0).to_radians())
        .collect();
    let tree = ActionTree::new(&p).unwrap();
    assert_eq!(tree.branching(), 1_000_000);
    match exact::solve(&tree, &ExactSettings::default()).unwrap_err() {
        Error::Input(e) => assert_eq!(e.key, "discrete", "{e}"),
        other => panic!("unexpected {other:?}"),
    }
    // Three UAVs of 1000 actions: 10^9 joint actions, refused by the tree.
    p.uavs.push(p.uavs[0].clone());
    assert!(ActionTree::new(&p).is_err());
}

/// Issue 8: one limit check in the exact search. When the expansion limit
/// and the deadline have both tripped, `iteration_limit` (the
/// deterministic one) wins; the deadline alone gives `time_limit`; both
/// return the incumbent with its J.
#[test]
fn exact_search_has_one_limit_check_and_iteration_limit_wins() {
    use crate::outcome::{Deadline, SolveStatus};
    let p = Scenario::preset("paper")
        .unwrap()
        .with_horizon(12)
        .unwrap()
        .problem;
    let tree = ActionTree::new(&p).unwrap();
    let expired = Deadline::at(std::time::Instant::now());
    for method in [
        ExactMethod::BranchAndBound,
        ExactMethod::BestFirst,
        ExactMethod::Enumerate,
    ] {
        let both = ExactSettings {
            method,
            max_expansions: Some(1),
            node_budget: crate::limits::MAX_NODE_BUDGET,
            ..ExactSettings::default()
        };
        let (r, _) = exact::solve_top_until(&tree, &both, 1, expired).unwrap();
        assert_eq!(r.status, SolveStatus::IterationLimit, "{method:?}");
        assert_eq!(r.objective, nbo_value(&p, &tree, &r.actions), "{method:?}");
        let time_only = ExactSettings {
            max_expansions: None,
            ..both
        };
        let (r, _) = exact::solve_top_until(&tree, &time_only, 1, expired).unwrap();
        assert_eq!(r.status, SolveStatus::TimeLimit, "{method:?}");
        assert_eq!(r.objective, nbo_value(&p, &tree, &r.actions), "{method:?}");
    }
    // Pruning and beam complete greedily on expiry.
    let pr = prune::solve_until(&tree, &PruneSettings::default(), expired).unwrap();
    assert_eq!(pr.status, SolveStatus::TimeLimit);
    assert_eq!(pr.actions.len(), 12);
    assert_eq!(pr.objective, nbo_value(&p, &tree, &pr.actions));
    let (b, _) = beam::solve_top_until(&tree, 64, 1, expired).unwrap();
    assert_eq!(b.status, SolveStatus::TimeLimit);
    assert_eq!(b.objective, nbo_value(&p, &tree, &b.actions));
}

/// Issue 10: with acceleration levels at H = 12 the hybrid's discrete
/// search is exact (it stopped at 200 000 expansions and returned 236.03
/// where the tree proves 235.20).
#[test]
fn hybrid_solves_the_accel_levels_tree_exactly() {
    use crate::outcome::{Planner, SolveStatus, SolverStats};
    let mut p = Scenario::preset("paper")
        .unwrap()
        .with_horizon(12)
        .unwrap()
        .problem;
    p.discrete.as_mut().unwrap().accels = vec![-5.0, 0.0, 5.0];
    let tree = ActionTree::new(&p).unwrap();
    let exact = exact::solve(&tree, &ExactSettings::default()).unwrap();
    assert_eq!(exact.status, SolveStatus::Optimal);
    assert!(
        (exact.objective - 235.1988623978).abs() < 1e-6,
        "{}",
        exact.objective
    );
    let out = super::hybrid::HybridPlanner::default()
        .plan(&p, None)
        .unwrap();
    let SolverStats::Hybrid(h) = &out.stats else {
        panic!("hybrid statistics")
    };
    assert_eq!(h.discrete_status, SolveStatus::Optimal);
    assert_eq!(h.discrete.method, "bnb");
    assert!(out.objective <= exact.objective);
}

/// `p` with a no-fly disc ahead of UAV 0 (and, with two UAVs, a minimum
/// separation below their initial distance), from `r[40..48]`; `None` when
/// the initial positions are not clear.
fn constrained_problem(p: Problem, r: &[f64]) -> Option<Problem> {
    use crate::model::environment::{Environment, Obstacle};
    let u = p.uavs[0].state;
    let ahead = u.speed * p.dt * (2.0 + 3.0 * r[40]);
    let c = nalgebra::Vector2::new(
        u.x + ahead * (u.heading + r[41] - 0.5).cos(),
        u.y + ahead * (u.heading + r[41] - 0.5).sin(),
    );
    let min_separation = if p.uavs.len() == 2 && r[43] < 0.7 {
        let v = &p.uavs[1].state;
        let d = ((u.x - v.x).powi(2) + (u.y - v.y).powi(2)).sqrt();
        d * (0.2 + 0.6 * r[44])
    } else {
        0.0
    };
    let env = Environment {
        wind: nalgebra::Vector2::zeros(),
        obstacles: vec![Obstacle {
            center: c,
            radius: 3.0 + 0.6 * ahead * r[42],
            no_fly: true,
            occludes: r[45] < 0.3,
        }],
        min_separation,
    };
    p.with_environment(env).ok()
}

/// Brute force over the full tree: the feasible leaves (violation by
/// [`Problem::violation`], the model's own rollout) with their `J`.
fn feasible_leaves(p: &Problem, tree: &ActionTree) -> Vec<(Vec<usize>, f64)> {
    all_leaves(tree)
        .into_iter()
        .filter(|(s, _)| p.violation(&tree.plan_of(s)) == 0.0)
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// With no-fly discs and a separation, enumeration and
    /// branch-and-bound (depth-first in every child order, best-first)
    /// return the best feasible leaf of the brute force; without a feasible
    /// leaf they return a plan (the least-violating greedy leaf) with
    /// status `heuristic`, never panicking. Full-width pruning and beam are
    /// exact on the feasible tree too, and the MINLP export holds exactly
    /// the feasible nodes.
    #[test]
    fn exact_tree_equals_brute_force_over_feasible_leaves(
        nu in 1usize..=2, nt in 1usize..=2, h in 2usize..=4, na in 0usize..=2, nb in 2usize..=3,
        r in proptest::collection::vec(0.0f64..1.0, 48),
    ) {
        let p = random_problem(nu, nt, h, na, nb, &r);
        let p = constrained_problem(p, &r);
        prop_assume!(p.is_some());
        let p = p.unwrap();
        let tree = ActionTree::new(&p).unwrap();
        prop_assume!(tree.total_leaves() <= 3000);
        let feasible = feasible_leaves(&p, &tree);
        let mut results = vec![enumerate(&tree)];
        for order in [ChildOrder::Auto, ChildOrder::Lexicographic, ChildOrder::PartialCost, ChildOrder::Bound] {
            for warm_beam in [0, 2] {
                let s = ExactSettings { method: ExactMethod::BranchAndBound, order, warm_beam, ..ExactSettings::default() };
                results.push(exact::solve(&tree, &s).unwrap());
            }
        }
        let s = ExactSettings { method: ExactMethod::BestFirst, ..ExactSettings::default() };
        results.push(exact::solve(&tree, &s).unwrap());
        let k = tree.total_leaves() as usize;
        for rule in [PruneRule::A, PruneRule::B { weight: 0.5 }] {
            results.push(prune::solve(&tree, &PruneSettings { rule, k, ..PruneSettings::default() }).unwrap());
        }
        results.push(beam::solve(&tree, &BeamSettings { k, ..BeamSettings::default() }).unwrap());
        if feasible.is_empty() {
            for res in &results {
                prop_assert!(p.violation(&tree.plan_of(&res.actions)) > 0.0);
                prop_assert_eq!(res.objective, tree.objective_of(&res.actions));
            }
            for res in &results[..8] {
                prop_assert_eq!(res.status, crate::outcome::SolveStatus::Heuristic, "{}", res.method);
            }
            let e = crate::minlp::minlp_lp(&p, &crate::minlp::ExportOptions::default());
            prop_assert!(e.is_err());
        } else {
            let (seq, j) = argmin(&feasible);
            for res in &results {
                prop_assert_eq!(&res.actions, &seq, "{}", res.method);
                prop_assert_eq!(res.objective, j);
            }
            // Feasible nodes: the distinct prefixes of feasible leaves.
            let mut prefixes = std::collections::HashSet::new();
            for (s, _) in &feasible {
                for d in 1..=h {
                    prefixes.insert(s[..d].to_vec());
                }
            }
            let free = Problem { environment: Default::default(), ..p.clone() };
            let opts = crate::minlp::ExportOptions::default();
            let (_, all) = crate::minlp::minlp_lp_with_summary(&free, &opts).unwrap();
            let (_, kept) = crate::minlp::minlp_lp_with_summary(&p, &opts).unwrap();
            prop_assert_eq!(all.binaries - tree.total_nodes() as usize, kept.binaries - prefixes.len());
            prop_assert_eq!(kept.tree_optimum, j);
            prop_assert_eq!(&kept.actions, &seq);
        }
    }

    /// Pruning (any K) and beam never return an infeasible plan when a
    /// feasible leaf survives in the tree they keep: checked against the
    /// pruned tree itself, whose kept leaves are re-tested by the model's
    /// rollout.
    #[test]
    fn pruning_and_beam_return_feasible_plans_when_they_keep_one(
        nu in 1usize..=2, nt in 1usize..=2, h in 2usize..=5, na in 0usize..=2, nb in 2usize..=3,
        k in 1usize..=8,
        r in proptest::collection::vec(0.0f64..1.0, 48),
    ) {
        let p = random_problem(nu, nt, h, na, nb, &r);
        let p = constrained_problem(p, &r);
        prop_assume!(p.is_some());
        let p = p.unwrap();
        let tree = ActionTree::new(&p).unwrap();
        prop_assume!(tree.branching() <= 36);
        for rule in [PruneRule::A, PruneRule::B { weight: 0.5 }] {
            let et = prune::build(&tree, Some(rule), k);
            let kept_feasible = et.levels[h - 1]
                .iter()
                .enumerate()
                .any(|(idx, _)| p.violation(&tree.plan_of(&et.path(h, idx))) == 0.0);
            let res = prune::solve(&tree, &PruneSettings { rule, k, ..PruneSettings::default() }).unwrap();
            let v = p.violation(&tree.plan_of(&res.actions));
            prop_assert!(!kept_feasible || v == 0.0, "{:?}: violation {}", rule, v);
            prop_assert_eq!(res.objective, tree.objective_of(&res.actions));
        }
        let (level, _, _, _) = beam::run(&tree, k, crate::outcome::Deadline::NONE);
        let kept_feasible = level
            .paths
            .iter()
            .any(|s| {
                let mut s = s.clone();
                s.push(0);
                p.violation(&tree.plan_of(&s)) == 0.0
            });
        let res = beam::solve(&tree, &BeamSettings { k, ..BeamSettings::default() }).unwrap();
        let v = p.violation(&tree.plan_of(&res.actions));
        prop_assert!(!kept_feasible || v == 0.0, "beam: violation {}", v);
    }
}

/// Spec §9 v3 by hand: a no-fly disc centred between two samples of the
/// unconstrained optimum, smaller than half their distance, leaves every
/// sample of that leaf outside but its segment through the disc. The tree
/// (enumeration, branch-and-bound, best-first, pruning with full width,
/// beam, the MINLP export) drops the leaf and returns the best leaf whose
/// whole path stays out, found by brute force.
#[test]
fn the_tree_keeps_segments_between_clear_samples_out_of_a_disc() {
    use crate::model::environment::{Environment, Obstacle};
    let mut r: Vec<f64> = (0..48)
        .map(|i| ((i * 37 + 11) % 100) as f64 / 100.0)
        .collect();
    // The widest bank span: the leaves spread.
    r[9] = 1.0;
    let free = random_problem(1, 1, 4, 3, 3, &r);
    let tree = ActionTree::new(&free).unwrap();
    let (best, _) = argmin(&all_leaves(&tree));
    let pos = free.plan_positions(&tree.plan_of(&best));
    let (a, b) = (pos[1][0], pos[2][0]);
    let step = (b - a).norm();
    let centre = (a + b) * 0.5;
    let env = Environment {
        obstacles: vec![Obstacle {
            center: centre,
            radius: 0.3 * step,
            no_fly: true,
            occludes: false,
        }],
        ..Default::default()
    };
    let p = free.clone().with_environment(env).unwrap();
    // Every sample of the free optimum is outside the disc, its segment
    // from step 2 to step 3 is not.
    let start = p.uavs[0].state;
    let samples =
        std::iter::once(nalgebra::Vector2::new(start.x, start.y)).chain(pos.iter().map(|ps| ps[0]));
    for q in samples {
        assert!((q - centre).norm() > 0.3 * step);
    }
    assert!(p.violation(&tree.plan_of(&best)) >= 0.3 * step - 1e-9);
    let tree = ActionTree::new(&p).unwrap();
    assert!(tree.violation_of(&best) > 0.0);
    let feasible = feasible_leaves(&p, &tree);
    assert!(!feasible.is_empty());
    let (seq, j) = argmin(&feasible);
    assert_ne!(seq, best);
    let mut results = vec![enumerate(&tree)];
    for method in [ExactMethod::BranchAndBound, ExactMethod::BestFirst] {
        let s = ExactSettings {
            method,
            ..ExactSettings::default()
        };
        results.push(exact::solve(&tree, &s).unwrap());
    }
    let k = tree.total_leaves() as usize;
    results.push(
        prune::solve(
            &tree,
            &PruneSettings {
                k,
                ..PruneSettings::default()
            },
        )
        .unwrap(),
    );
    results.push(
        beam::solve(
            &tree,
            &BeamSettings {
                k,
                ..BeamSettings::default()
            },
        )
        .unwrap(),
    );
    for res in &results {
        assert_eq!(res.actions, seq, "{}", res.method);
        assert_eq!(res.objective, j, "{}", res.method);
        assert_eq!(tree.violation_of(&res.actions), 0.0);
    }
    let (_, kept) =
        crate::minlp::minlp_lp_with_summary(&p, &crate::minlp::ExportOptions::default()).unwrap();
    assert_eq!(kept.actions, seq);
    assert_eq!(kept.tree_optimum, j);
}

/// Spec §9 v3 by hand: two UAVs whose every sample keeps the separation
/// but whose straight flight crosses between two samples break it; the
/// tree's feasibility and the problem's violation agree on every leaf.
#[test]
fn the_tree_sees_two_uavs_crossing_between_samples() {
    let text = "name = \"cross\"\ndt = 2.0\nhorizon = 2\n[discrete]\naccels = [0.0]\nbanks_deg = [-20.0, 0.0, 20.0]\n[constraints]\nmin_separation = 10.0\n\
        [[uav]]\nx = -20.0\ny = 0.0\nspeed = 20.0\nheading_deg = 0.0\naltitude = 50.0\nspeed_min = 5.0\nspeed_max = 25.0\naccel_max = 3.0\nbank_max_deg = 30.0\n\
        [[uav]]\nx = 20.0\ny = 2.0\nspeed = 20.0\nheading_deg = 180.0\naltitude = 50.0\nspeed_min = 5.0\nspeed_max = 25.0\naccel_max = 3.0\nbank_max_deg = 30.0\n\
        [[target]]\nx = 0.0\ny = 100.0\nvx = 0.0\nvy = 0.0\nprocess_noise = 0.5\npos_std = 10.0\nvel_std = 2.0\n";
    let p = Scenario::from_toml_str(text).unwrap().problem;
    // Step 0 flies both UAVs straight (the heading is the state's): they
    // pass 2 m apart at t = 1 s, while the samples are 40 m apart.
    let tree = ActionTree::new(&p).unwrap();
    let pos = p.plan_positions(&tree.plan_of(&[0, 0]));
    assert!((pos[0][0] - pos[0][1]).norm() > 10.0);
    assert!((nalgebra::Vector2::new(-20.0, 0.0) - nalgebra::Vector2::new(20.0, 2.0)).norm() > 10.0);
    for (s, _) in all_leaves(&tree) {
        let v = p.violation(&tree.plan_of(&s));
        assert!((v - 8.0).abs() < 1e-9, "{s:?}: {v}");
        assert_eq!(tree.violation_of(&s), v);
    }
    // No feasible leaf: every search returns a violating plan, flagged.
    let res = exact::solve(&tree, &ExactSettings::default()).unwrap();
    assert!(tree.violation_of(&res.actions) > 0.0);
    assert_eq!(res.status, crate::planner::SolveStatus::Heuristic);
}

/// Random sensing limits (spec §10) on every UAV of `p` from `f` (values in
/// [0, 1), 6 per UAV): a sector (30° to 270°, any axis) with probability
/// `sector` (UAV 0 always when `sector = 1`), a range limit of 40 to 240 m
/// and `Pd` in [0.3, 1) each with probability 0.6.
pub(crate) fn with_footprints(mut p: Problem, f: &[f64], sector: f64) -> Problem {
    use crate::model::sensor::Footprint;
    for (j, u) in p.uavs.iter_mut().enumerate() {
        let o = 6 * j;
        let fov = if f[o] < sector {
            (30.0 + 240.0 * f[o + 1]).to_radians()
        } else {
            std::f64::consts::TAU
        };
        let max_range = if f[o + 2] < 0.6 {
            40.0 + 200.0 * f[o + 3]
        } else {
            f64::INFINITY
        };
        u.sensor.footprint = Footprint {
            max_range,
            fov,
            fov_center: (360.0 * f[o + 4] - 180.0).to_radians(),
        };
        if f[o + 5] < 0.6 {
            u.sensor.detection_probability = 0.3 + 0.7 * f[o + 5] / 0.6;
        }
    }
    p
}

/// Brute force's best `keep` leaves of distinct objective: with the
/// look-ahead only leaves whose last action is 0 (the tied leaves' first),
/// with a sector footprint every leaf.
fn brute_top(
    tree: &ActionTree,
    leaves: &[(Vec<usize>, f64)],
    keep: usize,
) -> Vec<(Vec<usize>, f64)> {
    let mut groups: Vec<(Vec<usize>, f64)> = leaves
        .iter()
        .filter(|(s, _)| tree.lead() == 0 || *s.last().unwrap() == 0)
        .cloned()
        .collect();
    groups.sort_by(|x, y| x.1.total_cmp(&y.1).then(x.0.cmp(&y.0)));
    groups.dedup_by(|x, y| x.1 == y.1);
    groups.truncate(keep);
    groups
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// With footprints (sectors, range limits) and `Pd < 1` on one or two
    /// UAVs: every leaf's tree objective is the NBO objective of its plan;
    /// enumeration is the brute-force optimum over every action sequence;
    /// branch-and-bound (every child order, with and without a beam
    /// incumbent, best-first) returns its leaf and the same best leaves;
    /// every node's bound and the root's per-depth bound are at most the
    /// best leaf below it; full-width pruning and beam are exact.
    #[test]
    fn exact_search_is_exact_with_footprints(
        nu in 1usize..=2, nt in 1usize..=2, h in 1usize..=4, na in 0usize..=2, nb in 2usize..=3,
        sector in prop_oneof![Just(1.0f64), Just(0.7), Just(0.0)], keep in 1usize..=4,
        r in proptest::collection::vec(0.0f64..1.0, 48),
        f in proptest::collection::vec(0.0f64..1.0, 12),
    ) {
        let p = with_footprints(random_problem(nu, nt, h, na, nb, &r), &f, sector);
        let tree = ActionTree::new(&p).unwrap();
        let sectored = p.uavs.iter().any(|u| u.sensor.footprint.has_sector());
        prop_assert_eq!(tree.lead(), usize::from(!sectored));
        prop_assume!(tree.total_leaves() <= 3000);
        let (leaves, (seq, j), reference) = check_leaves_and_enumeration(&p, &tree)?;
        prop_assert_eq!(reference.stats.leaves, tree.total_leaves());
        prop_assert_eq!(reference.stats.nodes_generated, tree.total_nodes());
        let top = brute_top(&tree, &leaves, keep);
        let enum_settings = ExactSettings { method: ExactMethod::Enumerate, ..ExactSettings::default() };
        prop_assert_eq!(&exact::solve_top(&tree, &enum_settings, keep).unwrap().1, &top);
        for order in [ChildOrder::Auto, ChildOrder::Lexicographic, ChildOrder::PartialCost, ChildOrder::Bound] {
            for warm_beam in [0, 2] {
                let s = ExactSettings { method: ExactMethod::BranchAndBound, order, warm_beam, ..ExactSettings::default() };
                let (res, t) = exact::solve_top(&tree, &s, keep).unwrap();
                prop_assert_eq!(&res.actions, &seq, "{:?} warm {}", order, warm_beam);
                prop_assert_eq!(res.objective, j);
                prop_assert_eq!(&t, &top);
                prop_assert!(res.stats.leaves <= reference.stats.leaves);
            }
        }
        let s = ExactSettings { method: ExactMethod::BestFirst, warm_beam: 1, ..ExactSettings::default() };
        let (res, t) = exact::solve_top(&tree, &s, keep).unwrap();
        prop_assert_eq!(&res.actions, &seq);
        prop_assert_eq!(&t, &top);
        // Bounds: every node of every depth up to the final one.
        check_bounds_below_leaves(&tree, &leaves, h)?;
        // Full width: pruning and beam keep everything.
        let k = tree.total_leaves() as usize;
        for rule in [PruneRule::A, PruneRule::B { weight: 0.5 }] {
            let res = prune::solve(&tree, &PruneSettings { rule, k, ..PruneSettings::default() }).unwrap();
            prop_assert_eq!(&res.actions, &seq);
            prop_assert_eq!(res.objective, j);
        }
        let res = beam::solve(&tree, &BeamSettings { k, ..BeamSettings::default() }).unwrap();
        prop_assert_eq!(&res.actions, &seq);
        prop_assert_eq!(res.objective, j);
        prop_assert_eq!(res.status, crate::outcome::SolveStatus::Optimal);
    }

    /// PrunMethod-A and -B with footprints agree with the direct
    /// implementation scoring each node at its own position and heading
    /// (covering pairs only, `R / Pd`).
    #[test]
    fn pruning_matches_reference_with_footprints(
        nu in 1usize..=2, nt in 1usize..=2, h in 1usize..=5, na in 0usize..=2, nb in 2usize..=3,
        k in 1usize..=12, wsel in 0usize..=3,
        r in proptest::collection::vec(0.0f64..1.0, 48),
        f in proptest::collection::vec(0.0f64..1.0, 12),
    ) {
        let p = with_footprints(random_problem(nu, nt, h, na, nb, &r), &f, 0.8);
        let tree = ActionTree::new(&p).unwrap();
        prop_assume!(tree.branching() <= 36);
        for rule in [PruneRule::A, PruneRule::B { weight: [0.0, 0.3, 0.5, 1.0][wsel] }] {
            let res = prune::solve(&tree, &PruneSettings { rule, k, ..PruneSettings::default() }).unwrap();
            let (seq, j) = reference_prune(&p, &tree, rule, k);
            prop_assert_eq!(&res.actions, &seq, "{:?}", rule);
            prop_assert!((res.objective - j).abs() <= 1e-12 * j);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The sector cover of the bound never rules out a covering state and
    /// holds every covering state: for random sectors, discs and heading
    /// intervals, every sampled state (position in the disc, heading in the
    /// interval; headings aimed at the target half the time) that covers
    /// the target has a cover, a ground distance of at least its `dmin`, a
    /// direction in its arc, and an information `R⁻¹ ⪯ U`
    /// ([`super::bound::cone_info_bound`]).
    #[test]
    fn sector_cover_holds_every_covering_state(
        fov in 0.1f64..6.2, centre_axis in -3.2f64..3.2, cx in -300.0f64..300.0, cy in -300.0f64..300.0,
        r in 0.0f64..150.0, h0 in -10.0f64..10.0, hw in 0.0f64..1.5,
        rn in 0.0f64..0.3, bn in 0.0f64..0.3, floor in 0.1f64..3.0, alt in 5.0f64..150.0,
        samples in proptest::collection::vec((0.0f64..1.0, 0.0f64..std::f64::consts::TAU, 0.0f64..1.0, 0.0f64..1.0), 128),
    ) {
        let fp = crate::model::sensor::Footprint { max_range: f64::INFINITY, fov, fov_center: centre_axis };
        let sensor = crate::model::SensorParams { range_noise: rn, bearing_noise: bn, floor, footprint: fp, ..Default::default() };
        let target = nalgebra::Vector2::new(10.0, -20.0);
        let centre = nalgebra::Vector2::new(cx, cy);
        let headings = (h0, h0 + hw);
        let cover = super::bound::sector_cover(&fp, target - centre, r, headings);
        // The bound used (the disc's own when the wedge does not cut it)
        // and the cone bound of the cover.
        let used = cover.map(|c| if c.cut {
            super::bound::cone_info_bound(&sensor, alt * alt, &c)
        } else {
            super::bound::info_bound(&sensor, alt * alt, target - centre, r)
        });
        let coned = cover.map(|c| super::bound::cone_info_bound(&sensor, alt * alt, &c));
        for &(t, ang, hsel, aim) in &samples {
            let rad = r * if t > 0.8 { 1.0 } else { t.sqrt() };
            let pos = centre + nalgebra::Vector2::new(ang.cos(), ang.sin()) * rad;
            let d = target - pos;
            let heading = if aim < 0.5 {
                // Aimed: the sector's axis within its half-width of d.
                let want = d.y.atan2(d.x) - centre_axis + fov * (aim - 0.25) * 1.9;
                let k = ((want - h0 - 0.5 * hw) / std::f64::consts::TAU).round();
                (want - k * std::f64::consts::TAU).clamp(h0, h0 + hw)
            } else if hsel > 0.9 { headings.1 } else if hsel < 0.1 { headings.0 } else { h0 + hw * hsel };
            if !fp.covers(d, heading) {
                continue;
            }
            let c = cover.expect("a covering state without a cover");
            prop_assert!(d.norm() >= c.dmin - 1e-9 * (1.0 + d.norm()), "distance {} below dmin {}", d.norm(), c.dmin);
            if let Some((mid, half)) = c.arc {
                if d.norm() > 1e-9 {
                    let off = (d.y.atan2(d.x) - mid + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
                    prop_assert!(off.abs() <= half + 1e-9, "direction off the arc by {} (half-width {})", off, half);
                }
            }
            let info = crate::model::sensor::unpack2(sensor.information(d, alt));
            for u in [used.unwrap(), coned.unwrap()] {
                let um = nalgebra::Matrix2::new(u[0], u[1], u[1], u[2]);
                let eig = (um - info).symmetric_eigenvalues();
                prop_assert!(eig.min() >= -1e-12 * info.norm(), "U − R⁻¹ has eigenvalue {} (cut {})", eig.min(), c.cut);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    /// Deeper trees (H up to 6) with a sector on every UAV, some with a
    /// range limit and `Pd < 1`: every node's bound and the root's
    /// per-depth bound are at most the best leaf below it, and
    /// branch-and-bound in every child order (the default included: by
    /// bound here) and best-first return brute force's best leaves.
    #[test]
    fn sector_trees_bounds_are_admissible_and_exact(
        nu in 1usize..=2, nt in 1usize..=2, h in 3usize..=6, na in 0usize..=2, nb in 2usize..=3,
        keep in 1usize..=3,
        r in proptest::collection::vec(0.0f64..1.0, 48),
        f in proptest::collection::vec(0.0f64..1.0, 12),
    ) {
        let p = with_footprints(random_problem(nu, nt, h, na, nb, &r), &f, 1.0);
        let tree = ActionTree::new(&p).unwrap();
        prop_assume!(tree.total_leaves() <= 6000);
        let leaves = all_leaves(&tree);
        let top = brute_top(&tree, &leaves, keep);
        for order in [ChildOrder::Auto, ChildOrder::Lexicographic, ChildOrder::PartialCost, ChildOrder::Bound] {
            let s = ExactSettings { order, ..ExactSettings::default() };
            let (res, t) = exact::solve_top(&tree, &s, keep).unwrap();
            prop_assert_eq!(&t, &top, "{:?}", order);
            prop_assert_eq!(&res.actions, &top[0].0);
            prop_assert_eq!(res.objective, top[0].1);
        }
        let s = ExactSettings { method: ExactMethod::BestFirst, ..ExactSettings::default() };
        prop_assert_eq!(&exact::solve_top(&tree, &s, keep).unwrap().1, &top);
        check_bounds_below_leaves(&tree, &leaves, h)?;
    }
}

/// A subtree without any measurement is resolved without expanding it: on
/// `paper` with a forward 90° sector (the target starts on its edge, at
/// 45°, and no plan ever covers it), branch-and-bound expands only the
/// root and returns enumeration's leaf and `J` (all leaves tie; actions 0),
/// bit for bit.
#[test]
fn blind_subtrees_are_resolved_without_expansion() {
    let mut p = Scenario::preset("paper")
        .unwrap()
        .with_horizon(5)
        .unwrap()
        .problem;
    p.uavs[0].sensor.footprint = crate::model::sensor::Footprint {
        max_range: 150.0,
        fov: 90f64.to_radians(),
        fov_center: 0.0,
    };
    p.uavs[0].sensor.detection_probability = 0.8;
    let tree = ActionTree::new(&p).unwrap();
    let e = enumerate(&tree);
    let leaves = all_leaves(&tree);
    assert!(leaves.iter().all(|l| l.1 == e.objective));
    for order in [ChildOrder::Auto, ChildOrder::PartialCost] {
        let b = exact::solve(
            &tree,
            &ExactSettings {
                order,
                ..ExactSettings::default()
            },
        )
        .unwrap();
        assert_eq!((&b.actions, b.objective), (&e.actions, e.objective));
        assert_eq!(b.actions, vec![0; 5]);
        assert_eq!(b.stats.nodes_expanded, 1);
    }
}

/// The paper tree with a side-looking 60° sector (its axis 90° left of the
/// heading; the target starts ahead on the left, at 45°), a 150 m range and
/// `Pd = 0.8`: the tree drops the look-ahead, branch-and-bound and
/// best-first return the leaf of enumeration (brute force over every action
/// sequence, scored by the NBO objective) with fewer expansions, the
/// optimum differs from the one without footprint (which the footprint
/// makes worse), and every search's statistics count the `B^H` leaves of
/// the full tree.
#[test]
fn paper_tree_with_a_side_looking_sector() {
    let s = Scenario::preset("paper").unwrap().with_horizon(4).unwrap();
    let free = s.problem.clone();
    let mut p = s.problem;
    p.uavs[0].sensor.footprint = crate::model::sensor::Footprint {
        max_range: 150.0,
        fov: 60f64.to_radians(),
        fov_center: 90f64.to_radians(),
    };
    p.uavs[0].sensor.detection_probability = 0.8;
    let tree = ActionTree::new(&p).unwrap();
    assert_eq!((tree.lead(), tree.final_depth()), (0, 4));
    let leaves = all_leaves(&tree);
    let mut obj = NboObjective::new(&p);
    let nbo: Vec<f64> = leaves
        .iter()
        .map(|(s, _)| obj.value(&tree.plan_of(s).to_flat(), Parametrization::Controls))
        .collect();
    let best = (0..leaves.len()).fold(0, |m, t| if nbo[t] < nbo[m] { t } else { m });
    let e = enumerate(&tree);
    assert_eq!(e.actions, leaves[best].0);
    assert!((e.objective - nbo[best]).abs() <= 1e-12 * nbo[best]);
    assert_eq!(e.stats.leaves, 6u64.pow(4));
    assert_eq!(e.stats.nodes_generated, 6 + 36 + 216 + 1296);
    assert_eq!(e.stats.nodes_expanded, 1 + 6 + 36 + 216);
    let b = exact::solve(&tree, &ExactSettings::default()).unwrap();
    assert_eq!((&b.actions, b.objective), (&e.actions, e.objective));
    assert!(b.stats.nodes_expanded < e.stats.nodes_expanded);
    let bf = exact::solve(
        &tree,
        &ExactSettings {
            method: ExactMethod::BestFirst,
            ..ExactSettings::default()
        },
    )
    .unwrap();
    assert_eq!((&bf.actions, bf.objective), (&e.actions, e.objective));
    // The footprint changes the plan; the free optimum is worse under it.
    let f = enumerate(&ActionTree::new(&free).unwrap());
    assert_ne!(f.actions, e.actions);
    assert!(e.objective > f.objective);
    assert!(tree.objective_of(&f.actions) > e.objective);
    assert_eq!(b.stats.leaves_total, 6u64.pow(4));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// With footprints (sectors, range limits, `Pd < 1`), with and without
    /// no-fly discs and a separation: pruning (A and B, any K) and beam
    /// return a plan whose reported objective is its exact `J` (the tree's
    /// forward pass, the NBO objective), never below the brute-force
    /// optimum over the feasible leaves when the plan is feasible, and a
    /// feasible plan whenever the tree they keep holds a feasible leaf;
    /// branch-and-bound returns the brute-force optimum over the feasible
    /// leaves.
    #[test]
    fn pruning_and_beam_with_footprints_are_feasible_and_never_beat_the_optimum(
        nu in 1usize..=2, nt in 1usize..=2, h in 1usize..=4, na in 0usize..=2, nb in 2usize..=3,
        k in 1usize..=8, constrained in proptest::bool::ANY,
        r in proptest::collection::vec(0.0f64..1.0, 48),
        f in proptest::collection::vec(0.0f64..1.0, 12),
    ) {
        let p = with_footprints(random_problem(nu, nt, h, na, nb, &r), &f, 0.7);
        let p = if constrained { constrained_problem(p, &r) } else { Some(p) };
        prop_assume!(p.is_some());
        let p = p.unwrap();
        let tree = ActionTree::new(&p).unwrap();
        prop_assume!(tree.total_leaves() <= 3000);
        let feasible = feasible_leaves(&p, &tree);
        let optimum = feasible.iter().map(|l| l.1).fold(f64::INFINITY, f64::min);
        let exact = exact::solve(&tree, &ExactSettings::default()).unwrap();
        if feasible.is_empty() {
            prop_assert!(p.violation(&tree.plan_of(&exact.actions)) > 0.0);
        } else {
            prop_assert_eq!(&exact.actions, &argmin(&feasible).0);
            prop_assert_eq!(exact.objective, optimum);
        }
        let mut obj = NboObjective::new(&p);
        let mut check = |name: &str, res: &super::SearchResult, kept_feasible: bool| -> Result<(), TestCaseError> {
            prop_assert_eq!(res.actions.len(), h);
            prop_assert_eq!(res.objective, tree.objective_of(&res.actions), "{}", name);
            let jn = obj.value(&tree.plan_of(&res.actions).to_flat(), Parametrization::Controls);
            prop_assert!((jn - res.objective).abs() <= 1e-12 * jn, "{}: {} vs NBO {}", name, res.objective, jn);
            let v = p.violation(&tree.plan_of(&res.actions));
            prop_assert!(!kept_feasible || v == 0.0, "{}: violation {}", name, v);
            if v == 0.0 {
                prop_assert!(res.objective >= optimum, "{}: {} below the optimum {}", name, res.objective, optimum);
            }
            Ok(())
        };
        for rule in [PruneRule::A, PruneRule::B { weight: 0.5 }] {
            let et = prune::build(&tree, Some(rule), k);
            let kept_feasible = (0..et.levels[h - 1].len())
                .any(|idx| p.violation(&tree.plan_of(&et.path(h, idx))) == 0.0);
            let res = prune::solve(&tree, &PruneSettings { rule, k, ..PruneSettings::default() }).unwrap();
            check(rule.name(), &res, kept_feasible)?;
        }
        let (level, _, _, _) = beam::run(&tree, k, crate::outcome::Deadline::NONE);
        let kept_feasible = level.paths.iter().any(|s| {
            let mut s = s.clone();
            s.resize(h, 0);
            p.violation(&tree.plan_of(&s)) == 0.0
        });
        let res = beam::solve(&tree, &BeamSettings { k, ..BeamSettings::default() }).unwrap();
        check("beam", &res, kept_feasible)?;
    }
}
