//! Whether `J` decreases (or increases) in the bank angles over the whole
//! control box, how far the gradient enclosure of the global solver is
//! from proving it, and what a proof would buy: the search over the whole
//! box against the search over the sub-box with those banks fixed at the
//! limit they point to ([`solve_in_box`]). The second certifies the
//! optimum of the sub-box only; it is the optimum of the problem exactly
//! when the sampled sign holds everywhere, which nothing here proves
//! (docs/research/global-bound.md, "What the open targets need").
//!
//! `cargo run --release -p uavtrack --example bank_sign -- [PRESET] [H] [GAP] [LIMIT_S] [THREADS] [SAMPLES]`

use std::time::Duration;
use uavtrack::objective::{NboObjective, Parametrization};
use uavtrack::scenario::Scenario;
use uavtrack::solver::global::{
    BoxBound, GlobalResult, GlobalSettings, SlopeBound, solve, solve_in_box,
};
use uavtrack::solver::multistart::multistart;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let name = a.get(1).map_or("paper", |s| s.as_str());
    let h: usize = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(6);
    let gap: f64 = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(1e-4);
    let limit: f64 = a.get(4).and_then(|s| s.parse().ok()).unwrap_or(60.0);
    let threads: usize = a.get(5).and_then(|s| s.parse().ok()).unwrap_or(2);
    let samples: usize = a.get(6).and_then(|s| s.parse().ok()).unwrap_or(200_000);
    let p = Scenario::preset(name)
        .expect("preset")
        .with_horizon(h)
        .expect("horizon")
        .problem;
    let dim = p.dim();
    let (blo, bhi) = p.control_bounds();
    let mut obj = NboObjective::new(&p);
    let mut grad = vec![0.0; dim];
    // A fixed linear congruential sequence: the same samples every run.
    let mut state = 12345u64;
    let mut uniform = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };

    // 1. The sign of ∂J/∂φ over the whole control box.
    let banks: Vec<usize> = (1..dim).step_by(2).collect();
    let (mut neg, mut pos) = (vec![0usize; dim], vec![0usize; dim]);
    let (mut gmin, mut gmax) = (vec![f64::INFINITY; dim], vec![f64::NEG_INFINITY; dim]);
    for _ in 0..samples {
        let x: Vec<f64> = (0..dim)
            .map(|i| blo[i] + uniform() * (bhi[i] - blo[i]))
            .collect();
        obj.value_and_gradient(&x, Parametrization::Controls, &mut grad);
        for &i in &banks {
            neg[i] += usize::from(grad[i] < 0.0);
            pos[i] += usize::from(grad[i] > 0.0);
            gmin[i] = gmin[i].min(grad[i]);
            gmax[i] = gmax[i].max(grad[i]);
        }
    }
    println!("{name} H = {h}: dJ/dphi at {samples} random plans of the control box (per rad)");
    println!("uav,step,share_negative,share_positive,min,max");
    let mut fixed = Vec::new();
    for &i in &banks {
        let (u, k) = (i / (2 * h), (i / 2) % h);
        println!(
            "{u},{k},{:.4},{:.4},{:.2},{:.2}",
            neg[i] as f64 / samples as f64,
            pos[i] as f64 / samples as f64,
            gmin[i],
            gmax[i]
        );
        // The last step's bank, which J ignores, has a zero gradient and
        // is not fixed.
        if neg[i] == samples {
            fixed.push((i, bhi[i]));
        } else if pos[i] == samples {
            fixed.push((i, blo[i]));
        }
    }

    // 2. The gradient enclosure against sampled gradients on boxes of
    // half-width f (a share of each range) around the best plan.
    let best = multistart(&p, &Default::default(), None);
    let xs = best.best_result().x.clone();
    let mut bb = BoxBound::new(&p);
    let mut sb = SlopeBound::new(&p);
    let mut terms = vec![0.0; bb.n_terms()];
    println!(
        "enclosure of dJ/dphi (SlopeBound) against 2000 sampled gradients, boxes of half-width f around the best plan"
    );
    println!("f,uav,step,enclosure_lo,enclosure_hi,sampled_min,sampled_max");
    for f in [0.01, 0.03, 0.1, 0.3, 1.0] {
        let lo: Vec<f64> = (0..dim)
            .map(|i| (xs[i] - f * (bhi[i] - blo[i])).max(blo[i]))
            .collect();
        let hi: Vec<f64> = (0..dim)
            .map(|i| (xs[i] + f * (bhi[i] - blo[i])).min(bhi[i]))
            .collect();
        bb.bound(&lo, &hi, None, &mut terms);
        let enclosure = sb.gradient_enclosure(&bb, &lo, &hi);
        let (mut smin, mut smax) = (vec![f64::INFINITY; dim], vec![f64::NEG_INFINITY; dim]);
        for _ in 0..2000 {
            let x: Vec<f64> = (0..dim)
                .map(|i| lo[i] + uniform() * (hi[i] - lo[i]))
                .collect();
            obj.value_and_gradient(&x, Parametrization::Controls, &mut grad);
            for &i in &banks {
                smin[i] = smin[i].min(grad[i]);
                smax[i] = smax[i].max(grad[i]);
            }
        }
        for &i in &banks {
            let (u, k) = (i / (2 * h), (i / 2) % h);
            println!(
                "{f},{u},{k},{:.4e},{:.4e},{:.4e},{:.4e}",
                enclosure[i].0, enclosure[i].1, smin[i], smax[i]
            );
        }
    }

    // 3. The search over the whole box and over the sub-box.
    let settings = GlobalSettings {
        gap,
        threads,
        time_limit: Some(Duration::from_secs_f64(limit)),
        ..Default::default()
    };
    let (mut lo, mut hi) = (blo.clone(), bhi.clone());
    for &(i, v) in &fixed {
        lo[i] = v;
        hi[i] = v;
    }
    println!("search to gap {gap} in {limit} s on {threads} threads");
    println!("box,fixed_banks,status,objective,lower_bound,gap,boxes,time_s");
    let row = |label: &str, n: usize, r: &GlobalResult| {
        println!(
            "{label},{n},{},{:.6},{:.6},{:.3e},{},{:.3}",
            r.status.name(),
            r.objective,
            r.lower_bound,
            r.gap,
            r.stats.nodes_expanded,
            r.stats.time.as_secs_f64()
        );
    };
    let sub = solve_in_box(&p, &settings, &lo, &hi, None, None).expect("solve");
    row("banks fixed", fixed.len(), &sub);
    let whole = solve(&p, &settings, None, None).expect("solve");
    row("whole", 0, &whole);
}
