//! The first-order and the mean-value bound of the global solver on boxes
//! of shrinking width around the best multi-start plan, and the width of
//! the gradient enclosure against the range of sampled gradients (the
//! table "relative width f" of docs/research/global-bound.md).
//!
//! `cargo run --release -p uavtrack --example slope_probe -- [PRESET] [H]`

use uavtrack::objective::{NboObjective, Parametrization};
use uavtrack::scenario::Scenario;
use uavtrack::solver::global::{BoxBound, SlopeBound, TaylorBound};
use uavtrack::solver::multistart::multistart;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("paper", |s| s.as_str());
    let h: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(5);
    let p = Scenario::preset(name)
        .expect("preset")
        .with_horizon(h)
        .expect("horizon")
        .problem;
    let (blo, bhi) = p.control_bounds();
    let best = multistart(&p, &Default::default(), None);
    let (xs, js) = (best.best_result().x.clone(), best.best_result().objective);
    println!("{name} H = {h}: best multi-start J* = {js}");
    println!(
        "f,first_order_gap,mean_value_gap,taylor_gap,sampled_min_gap,max_enclosure_width,max_sampled_range"
    );
    let mut obj = NboObjective::new(&p);
    let mut bb = BoxBound::new(&p);
    let mut sb = SlopeBound::new(&p);
    let tb = TaylorBound::new(&p);
    let mut terms = vec![0.0; bb.n_terms()];
    let mut grad = vec![0.0; p.dim()];
    // A fixed linear congruential sequence: the same samples every run.
    let mut state = 12345u64;
    let mut uniform = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for f in [0.3, 0.1, 0.03, 0.01, 0.003, 0.001] {
        let half = |i: usize| 0.5 * f * (bhi[i] - blo[i]);
        let lo: Vec<f64> = (0..p.dim())
            .map(|i| (xs[i] - half(i)).max(blo[i]))
            .collect();
        let hi: Vec<f64> = (0..p.dim())
            .map(|i| (xs[i] + half(i)).min(bhi[i]))
            .collect();
        let first = bb.bound(&lo, &hi, None, &mut terms);
        let enclosure = sb.gradient_enclosure(&bb, &lo, &hi);
        let mv = sb.bound(&bb, &lo, &hi).unwrap_or(f64::NAN);
        let tay = tb.bound(&lo, &hi, None).unwrap_or(f64::NAN);
        if std::env::var("PROBE_TIME").is_ok() {
            let n = 2000;
            let t0 = std::time::Instant::now();
            let mut acc = 0.0;
            for _ in 0..n {
                acc += tb.bound(&lo, &hi, None).unwrap_or(0.0);
            }
            let tt = t0.elapsed().as_secs_f64() / n as f64;
            let t0 = std::time::Instant::now();
            for _ in 0..n {
                acc += sb.bound(&bb, &lo, &hi).unwrap_or(0.0);
            }
            let ts = t0.elapsed().as_secs_f64() / n as f64;
            let t0 = std::time::Instant::now();
            for _ in 0..n {
                acc += bb.bound(&lo, &hi, None, &mut terms);
            }
            let tf = t0.elapsed().as_secs_f64() / n as f64;
            eprintln!(
                "f {f}: taylor {:.1} us, mean-value {:.1} us, first-order {:.1} us ({acc:.0})",
                tt * 1e6,
                ts * 1e6,
                tf * 1e6
            );
        }
        let (mut gmin, mut gmax) = (
            vec![f64::INFINITY; p.dim()],
            vec![f64::NEG_INFINITY; p.dim()],
        );
        let mut jmin = f64::INFINITY;
        for _ in 0..500 {
            let x: Vec<f64> = (0..p.dim())
                .map(|i| lo[i] + uniform() * (hi[i] - lo[i]))
                .collect();
            jmin = jmin.min(obj.value_and_gradient(&x, Parametrization::Controls, &mut grad));
            for i in 0..p.dim() {
                gmin[i] = gmin[i].min(grad[i]);
                gmax[i] = gmax[i].max(grad[i]);
            }
        }
        let width = enclosure.iter().map(|(a, b)| b - a).fold(0.0, f64::max);
        let range = (0..p.dim()).map(|i| gmax[i] - gmin[i]).fold(0.0, f64::max);
        let gap = |lb: f64| (js - lb) / js;
        println!(
            "{f},{:.3e},{:.3e},{:.3e},{:.3e},{width:.3e},{range:.3e}",
            gap(first),
            gap(mv),
            gap(tay),
            gap(jmin)
        );
    }
}
