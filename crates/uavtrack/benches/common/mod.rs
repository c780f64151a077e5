//! What the benchmarks (and the instruction-count drivers
//! `examples/physics_count.rs` and the research probe
//! `docs/research/probes/bound_cost.rs`) share, so
//! that their figures are of the same evaluations. (Each includer uses
//! some of these.)
#![allow(dead_code)]

/// A fixed, non-trivial plan of `n` entries (flat controls): gentle turns
/// and speed changes.
pub fn plan(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            if i % 2 == 0 {
                0.5 * ((i as f64) * 0.7).sin()
            } else {
                0.04 * ((i as f64) * 0.3).cos()
            }
        })
        .collect()
}

/// The box a quarter of the control box `[lo, hi]` wide around its
/// centre (the global solver's box bounds are measured on it).
pub fn centre_box(lo: &[f64], hi: &[f64]) -> (Vec<f64>, Vec<f64>) {
    lo.iter()
        .zip(hi)
        .map(|(l, u)| {
            (
                0.5 * (l + u) - 0.125 * (u - l),
                0.5 * (l + u) + 0.125 * (u - l),
            )
        })
        .unzip()
}

/// The problem of preset `name` at horizon `h`.
pub fn preset(name: &str, h: usize) -> uavtrack::Problem {
    uavtrack::Scenario::preset(name)
        .expect("a built-in preset")
        .with_horizon(h)
        .expect("a valid horizon")
        .problem
}

/// Benchmarks `J/{name}` and `J+grad/{name}` of `obj` at the fixed plan
/// [`plan`] (controls), in `group`; returns that plan.
pub fn bench_objective(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    obj: &mut uavtrack::NboObjective,
) -> Vec<f64> {
    use std::hint::black_box;
    use uavtrack::Parametrization;
    let x = plan(obj.dim());
    let mut g = vec![0.0; obj.dim()];
    group.bench_function(format!("J/{name}"), |b| {
        b.iter(|| obj.value(black_box(&x), Parametrization::Controls))
    });
    group.bench_function(format!("J+grad/{name}"), |b| {
        b.iter(|| obj.value_and_gradient(black_box(&x), Parametrization::Controls, &mut g))
    });
    x
}
