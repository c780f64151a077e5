//! What the benchmarks (and the instruction-count driver
//! `examples/physics_count.rs`) share, so that their figures are of the
//! same evaluations.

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
