//! How tight the global solver's bounds are on boxes around a good plan:
//! for boxes of half-width `f` (a share of every control's range) centred
//! on the best plan a short global solve finds, the relative gap of the
//! first-order bound ([`BoxBound`]) and of the Taylor bounds of degree 1
//! and 2 ([`TaylorBound`], on the box contracted to its unclamped plans,
//! as the search uses them), and the first-order bound's slack per target.
//!
//! `cargo run --release -p uavtrack --example bound_quality -- [PRESET] [H]`

use std::time::Duration;
use uavtrack::Scenario;
use uavtrack::objective::{NboObjective, Parametrization};
use uavtrack::solver::global::{BoxBound, GlobalSettings, TaylorBound, solve};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let preset = a.get(1).map_or("team", |s| s.as_str());
    let h: usize = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(6);
    let p = Scenario::preset(preset)
        .expect("preset")
        .with_horizon(h)
        .expect("horizon")
        .problem;
    let s = GlobalSettings {
        gap: 1e-1,
        time_limit: Some(Duration::from_secs(3)),
        ..Default::default()
    };
    let x = solve(&p, &s, None, None).expect("solve").x;
    let mut obj = NboObjective::new(&p);
    let j = obj.value(&x, Parametrization::Controls);
    let nt = p.targets.len();
    let per_target: Vec<f64> = (0..nt)
        .map(|i| (1..=h).map(|k| obj.posterior(i, k).trace()).sum())
        .collect();
    println!("{preset} H = {h}: J = {j:.4}, per target {per_target:.3?}");
    println!("f,first_order_gap,taylor1_gap,taylor2_gap,first_order_slack_per_target");
    let (blo, bhi) = p.control_bounds();
    let mut bb = BoxBound::new(&p);
    let t1 = TaylorBound::new(&p).with_unclamped(true);
    let t2 = TaylorBound::new(&p).with_degree(2).with_unclamped(true);
    let mut terms = vec![0.0; bb.n_terms()];
    for f in [1.0, 0.5, 0.25, 0.1, 0.03, 0.01] {
        let mut lo: Vec<f64> = (0..x.len())
            .map(|i| (x[i] - f * (bhi[i] - blo[i])).max(blo[i]))
            .collect();
        let mut hi: Vec<f64> = (0..x.len())
            .map(|i| (x[i] + f * (bhi[i] - blo[i])).min(bhi[i]))
            .collect();
        if !bb.contract_unclamped(&mut lo, &mut hi) {
            continue;
        }
        let lb = bb.bound(&lo, &hi, None, &mut terms);
        let gap = |b: Option<f64>| b.map_or(f64::NAN, |b| (j - b) / j);
        let slack: Vec<f64> = (0..nt)
            .map(|i| per_target[i] - (0..h).map(|k| terms[k * nt + i]).sum::<f64>())
            .collect();
        println!(
            "{f},{:.3e},{:.3e},{:.3e},{slack:.2?}",
            gap(Some(lb)),
            gap(t1.bound(&lo, &hi, Some(&terms))),
            gap(t2.bound(&lo, &hi, Some(&terms))),
        );
    }
}
