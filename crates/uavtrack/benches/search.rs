//! Tree-search benchmarks (discrete solvers).
//!
//! * `tree/…` — exact solution of the `paper` preset's tree (1 UAV, 6 bank
//!   levels, acceleration 0): full enumeration and branch-and-bound at
//!   H = 5 (the seed's set-up), branch-and-bound at H = 8 and H = 10, the
//!   three branch-and-bound strategies (depth-first by partial cost,
//!   depth-first by bound, best-first) at H = 12, and
//!   a bank-resolution sweep at H = 5 (6, 12, 24, 48, 96 levels in ±5°);
//!   the `team` preset (2 UAVs, 3 targets, 9 joint actions) at H = 6;
//! * `tree-sector/…` — branch-and-bound with sensing footprints (spec §10,
//!   [`sector_cases`]): `paper` H = 10 with a side-looking 60° sector, a
//!   forward 90° sector (the target starts at 45°, on its edge, and no
//!   plan ever covers it), a forward 120° sector, a range limit alone (each
//!   with `Pd = 0.8`) and none; the `camera` preset (forward 90° camera, 15 actions) at H = 5;
//!   `team` at H = 6 with a forward 120° sector on UAV 0 and a range limit
//!   with `Pd = 0.6` on UAV 1 (forward 90° is only counted, not timed by
//!   criterion);
//! * `prune/…` — PrunMethod-A/B at H = 5 with the seed's K = 10, 100, 300,
//!   800; `beam/…` — the beam with K = 64.
//!
//! Before the timings the node counts of each exact case are printed
//! (nodes expanded vs leaves of the full tree). Environment variables:
//!
//! * `UAVTRACK_SEARCH_SCALING=1` — instead of the benchmarks, solve the
//!   paper tree by branch-and-bound for H = 10, 11, … and stop after the
//!   first H that takes more than 60 s; likewise the bank resolution at
//!   H = 5 (doubling from 6 levels) past 1 s;
//! * `UAVTRACK_SEARCH_SECTOR=N` — instead of the benchmarks, solve each
//!   case of [`sector_cases`] `N` times by branch-and-bound and print its
//!   node counts and the median time;
//! * `UAVTRACK_SEARCH_ONLY=H` — only solve the paper tree at horizon `H`
//!   once by branch-and-bound and print its statistics (for peak-memory
//!   measurements with `/usr/bin/time -v`).

use criterion::{BenchmarkId, Criterion, criterion_group};
use std::hint::black_box;
use std::time::{Duration, Instant};
use uavtrack::Scenario;
use uavtrack::model::Footprint;
use uavtrack::problem::Problem;
use uavtrack::search::ActionTree;
use uavtrack::search::beam::{self, BeamSettings};
use uavtrack::search::exact::{self, ChildOrder, ExactMethod, ExactSettings};
use uavtrack::search::prune::{self, PruneRule, PruneSettings};

fn paper(h: usize, levels: usize) -> Problem {
    let mut p = Scenario::preset("paper")
        .unwrap()
        .with_horizon(h)
        .unwrap()
        .problem;
    if levels != 6 {
        p.discrete.as_mut().unwrap().banks = (0..levels)
            .map(|l| (-5.0 + 10.0 * l as f64 / (levels - 1) as f64).to_radians())
            .collect();
    }
    p
}

/// `problem` with footprint `(max_range m, fov°, fov_center°)` and `Pd` on
/// UAV `j`.
fn with_footprint(mut p: Problem, j: usize, f: (f64, f64, f64), pd: f64) -> Problem {
    let s = &mut p.uavs[j].sensor;
    s.footprint = Footprint {
        max_range: f.0,
        fov: f.1.to_radians(),
        fov_center: f.2.to_radians(),
    };
    s.detection_probability = pd;
    p
}

/// The branch-and-bound cases with sensing footprints (spec §10), and the
/// paper tree without one for reference.
fn sector_cases() -> Vec<(&'static str, Problem)> {
    let inf = f64::INFINITY;
    let team = Scenario::preset("team")
        .unwrap()
        .with_horizon(6)
        .unwrap()
        .problem;
    let team = with_footprint(team, 0, (inf, 120.0, 0.0), 1.0);
    let team = with_footprint(team, 1, (60.0, 360.0, 0.0), 0.6);
    vec![
        ("paper-H10/none", paper(10, 6)),
        (
            "paper-H10/range",
            with_footprint(paper(10, 6), 0, (50.0, 360.0, 0.0), 0.8),
        ),
        (
            "paper-H10/side60",
            with_footprint(paper(10, 6), 0, (150.0, 60.0, 90.0), 0.8),
        ),
        (
            "paper-H10/forward90",
            with_footprint(paper(10, 6), 0, (150.0, 90.0, 0.0), 0.8),
        ),
        (
            "paper-H10/forward120",
            with_footprint(paper(10, 6), 0, (150.0, 120.0, 0.0), 0.8),
        ),
        (
            "camera-H5",
            Scenario::preset("camera")
                .unwrap()
                .with_horizon(5)
                .unwrap()
                .problem,
        ),
        ("team-H6/sector-range", team),
    ]
}

/// Solves each sector case `n` times by branch-and-bound, with the
/// default child order and by partial cost; prints the counts and the
/// median time.
fn sector_counts(n: usize) {
    println!("branch-and-bound with footprints, median of {n} runs:");
    let orders = [
        ("default", ExactSettings::default()),
        (
            "partial-cost",
            ExactSettings {
                order: ChildOrder::PartialCost,
                ..ExactSettings::default()
            },
        ),
    ];
    for (name, p) in sector_cases() {
        let tree = ActionTree::new(&p).unwrap();
        for (order, s) in &orders {
            let mut times = Vec::with_capacity(n);
            let mut r = None;
            for _ in 0..n.max(1) {
                let t0 = Instant::now();
                r = Some(exact::solve(&tree, s).unwrap());
                times.push(t0.elapsed().as_secs_f64() * 1e3);
            }
            times.sort_by(f64::total_cmp);
            let r = r.unwrap();
            println!(
                "{name:<21} {order:<12} J = {:<18.12} {:?}  expanded {:>8}  leaves {:>8}  bounds {:>8}  median {:>10.3} ms  {:?}",
                r.objective,
                r.status,
                r.stats.nodes_expanded,
                r.stats.leaves,
                r.stats.bound_evaluations,
                times[times.len() / 2],
                r.actions
            );
        }
    }
}

fn enumerate() -> ExactSettings {
    ExactSettings {
        method: ExactMethod::Enumerate,
        ..ExactSettings::default()
    }
}

/// The three branch-and-bound strategies.
fn strategies() -> Vec<(&'static str, ExactSettings)> {
    vec![
        ("bnb-dfs-partial-cost", ExactSettings::default()),
        (
            "bnb-dfs-bound-order",
            ExactSettings {
                order: ChildOrder::Bound,
                ..ExactSettings::default()
            },
        ),
        (
            "bnb-best-first",
            ExactSettings {
                method: ExactMethod::BestFirst,
                ..ExactSettings::default()
            },
        ),
    ]
}

fn report(name: &str, p: &Problem, s: &ExactSettings) {
    let tree = ActionTree::new(p).unwrap();
    let t0 = Instant::now();
    let r = exact::solve(&tree, s).unwrap();
    let t = t0.elapsed();
    println!(
        "{name:<28} {:<9} J = {:<12.6} expanded {:>9}  leaves evaluated {:>10}  pruned {:>9}  bounds {:>9}  leaves of the tree {:>10.3e}  ({:.3} ms)",
        r.method,
        r.objective,
        r.stats.nodes_expanded,
        r.stats.leaves,
        r.stats.nodes_pruned_by_bound,
        r.stats.bound_evaluations,
        r.stats.leaves_total as f64,
        t.as_secs_f64() * 1e3
    );
}

fn print_counts() {
    println!("node counts (one run each):");
    report("paper H=5", &paper(5, 6), &enumerate());
    report("paper H=5", &paper(5, 6), &ExactSettings::default());
    report("paper H=8", &paper(8, 6), &enumerate());
    report("paper H=8", &paper(8, 6), &ExactSettings::default());
    report("paper H=10", &paper(10, 6), &ExactSettings::default());
    for (name, s) in strategies() {
        report(&format!("paper H=12 {name}"), &paper(12, 6), &s);
    }
    for levels in [12, 24, 48, 96] {
        report(
            &format!("paper H=5, {levels} levels"),
            &paper(5, levels),
            &ExactSettings::default(),
        );
    }
    let team = Scenario::preset("team")
        .unwrap()
        .with_horizon(6)
        .unwrap()
        .problem;
    report("team H=6", &team, &ExactSettings::default());
}

fn tree(c: &mut Criterion) {
    let mut g = c.benchmark_group("tree");
    g.measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    let p5 = ActionTree::new(&paper(5, 6)).unwrap();
    g.bench_function("paper-H5/enumerate", |b| {
        b.iter(|| exact::solve(black_box(&p5), &enumerate()).unwrap())
    });
    g.bench_function("paper-H5/bnb", |b| {
        b.iter(|| exact::solve(black_box(&p5), &ExactSettings::default()).unwrap())
    });
    let p8 = ActionTree::new(&paper(8, 6)).unwrap();
    g.bench_function("paper-H8/bnb", |b| {
        b.iter(|| exact::solve(black_box(&p8), &ExactSettings::default()).unwrap())
    });
    let p10 = ActionTree::new(&paper(10, 6)).unwrap();
    g.bench_function("paper-H10/bnb", |b| {
        b.iter(|| exact::solve(black_box(&p10), &ExactSettings::default()).unwrap())
    });
    let p12 = ActionTree::new(&paper(12, 6)).unwrap();
    for (name, s) in strategies() {
        g.bench_function(format!("paper-H12/{name}"), |b| {
            b.iter(|| exact::solve(black_box(&p12), &s).unwrap())
        });
    }
    let team = ActionTree::new(
        &Scenario::preset("team")
            .unwrap()
            .with_horizon(6)
            .unwrap()
            .problem,
    )
    .unwrap();
    g.bench_function("team-H6/bnb", |b| {
        b.iter(|| exact::solve(black_box(&team), &ExactSettings::default()).unwrap())
    });
    g.finish();

    let mut g = c.benchmark_group("tree-sector");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    for (name, p) in sector_cases() {
        if name == "paper-H10/forward90" {
            // 15 s per solve before the blind subtrees were cut: counted
            // only (UAVTRACK_SEARCH_SECTOR).
            continue;
        }
        let t = ActionTree::new(&p).unwrap();
        g.bench_function(name, |b| {
            b.iter(|| exact::solve(black_box(&t), &ExactSettings::default()).unwrap())
        });
    }
    g.finish();

    let mut g = c.benchmark_group("tree-slow");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_secs(1));
    g.bench_function("paper-H8/enumerate", |b| {
        b.iter(|| exact::solve(black_box(&p8), &enumerate()).unwrap())
    });
    g.finish();

    let mut g = c.benchmark_group("tree-resolution-H5");
    g.measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    for levels in [6usize, 12, 24, 48, 96] {
        let t = ActionTree::new(&paper(5, levels)).unwrap();
        g.bench_with_input(BenchmarkId::new("bnb", levels), &t, |b, t| {
            b.iter(|| exact::solve(black_box(t), &ExactSettings::default()).unwrap())
        });
    }
    g.finish();
}

fn heuristics(c: &mut Criterion) {
    let mut g = c.benchmark_group("prune");
    g.measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(500));
    let p5 = ActionTree::new(&paper(5, 6)).unwrap();
    for k in [10usize, 100, 300, 800] {
        for (name, rule) in [("a", PruneRule::A), ("b", PruneRule::B { weight: 0.5 })] {
            let s = PruneSettings {
                rule,
                k,
                ..PruneSettings::default()
            };
            g.bench_with_input(
                BenchmarkId::new(format!("paper-H5/{name}"), k),
                &s,
                |b, s| b.iter(|| prune::solve(black_box(&p5), s).unwrap()),
            );
        }
    }
    g.finish();
    let mut g = c.benchmark_group("beam");
    g.measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(500));
    let p10 = ActionTree::new(&paper(10, 6)).unwrap();
    let team = ActionTree::new(&Scenario::preset("team").unwrap().problem).unwrap();
    let s = BeamSettings {
        k: 64,
        ..BeamSettings::default()
    };
    g.bench_function("paper-H10/k64", |b| {
        b.iter(|| beam::solve(black_box(&p10), &s).unwrap())
    });
    g.bench_function("team-H10/k64", |b| {
        b.iter(|| beam::solve(black_box(&team), &s).unwrap())
    });
    g.finish();
}

criterion_group!(benches, tree, heuristics);

fn scaling() {
    println!("paper tree, branch-and-bound, growing horizon (stops past 60 s):");
    for h in 10.. {
        let tree = ActionTree::new(&paper(h, 6)).unwrap();
        let t0 = Instant::now();
        let r = exact::solve(&tree, &ExactSettings::default()).unwrap();
        let t = t0.elapsed().as_secs_f64();
        println!(
            "H = {h:>2}: {t:>9.3} s  J = {:.6}  expanded {}  leaves evaluated {}  bounds {}  leaves of the tree {:.3e}",
            r.objective,
            r.stats.nodes_expanded,
            r.stats.leaves,
            r.stats.bound_evaluations,
            r.stats.leaves_total as f64
        );
        if t > 60.0 {
            break;
        }
    }
    println!("paper tree, H = 5, branch-and-bound, growing bank resolution (stops past 1 s):");
    let mut levels = 6;
    loop {
        let tree = ActionTree::new(&paper(5, levels)).unwrap();
        let t0 = Instant::now();
        let r = exact::solve(&tree, &ExactSettings::default()).unwrap();
        let t = t0.elapsed().as_secs_f64();
        println!(
            "{levels:>5} levels: {t:>9.4} s  J = {:.6}  expanded {}  leaves evaluated {}  leaves of the tree {:.3e}",
            r.objective, r.stats.nodes_expanded, r.stats.leaves, r.stats.leaves_total as f64
        );
        if t > 1.0 {
            break;
        }
        levels *= 2;
    }
}

fn main() {
    if std::env::var_os("UAVTRACK_SEARCH_SCALING").is_some() {
        scaling();
        return;
    }
    if let Some(n) = std::env::var("UAVTRACK_SEARCH_SECTOR")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    {
        sector_counts(n);
        return;
    }
    if let Some(h) = std::env::var("UAVTRACK_SEARCH_ONLY")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    {
        report(
            &format!("paper H={h}"),
            &paper(h, 6),
            &ExactSettings::default(),
        );
        return;
    }
    print_counts();
    benches();
    Criterion::default().configure_from_args().final_summary();
}
