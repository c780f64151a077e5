//! One Taylor bound of degree 2 (the box a quarter of the control box
//! wide around its centre, as in `benches/global.rs`) evaluated `REPS`
//! times, for instruction counts that do not depend on the machine's load:
//!
//! `valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/bound_cost PRESET H REPS`
//!
//! The difference of two counts (`REPS` = 101 and 1) over 100 is the cost
//! of one bound (docs/research/global-bound.md).

#[path = "../../../crates/uavtrack/benches/common/mod.rs"]
mod common;

use common::{centre_box, preset};
use uavtrack::solver::global::{BoxBound, TaylorBound};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let name = a.get(1).map_or("paper", |s| s.as_str());
    let h: usize = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(5);
    let reps: usize = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(200);
    let p = preset(name, h);
    let mut bb = BoxBound::new(&p);
    let (lo, hi) = p.control_bounds();
    let (lo2, hi2) = centre_box(&lo, &hi);
    let mut terms = vec![0.0; bb.n_terms()];
    bb.bound(&lo2, &hi2, None, &mut terms);
    let tb2 = TaylorBound::new(&p).with_degree(2);
    let mut acc = 0.0;
    for _ in 0..reps {
        acc += tb2
            .bound(
                std::hint::black_box(&lo2),
                std::hint::black_box(&hi2),
                Some(&terms),
            )
            .unwrap_or(0.0);
    }
    println!("{acc:.12e}");
}
