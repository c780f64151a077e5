//! Continuous solvers of the NBO problem (local and multi-start).
//!
//! The continuous problem is `min J(u)` over the box of controls
//! `|a_k| ≤ a_max`, `|φ_k| ≤ φ_max` (spec §3). Because the speed clamp
//! `V_{k+1} = clamp(V_k + a_k T, V_min, V_max)` makes `J` non-smooth in the
//! controls exactly where optima tend to lie, the default algorithms solve
//! the equivalent smooth problem in the speeds `V_1..V_H` and banks over
//! the *speed tube* `V_min ≤ V_k ≤ V_max`, `|V_k − V_{k−1}| ≤ a_max T`
//! ([`projection`]), then map back to controls with
//! `a_k = (V_{k+1} − V_k) / T`.
//!
//! * [`local`] — [`LocalSolver`]: one local solve with a selectable
//!   [`Algorithm`] (`panoc`: OpEn's PANOC with the exact tube projection;
//!   `pqn`: an active-set projected quasi-Newton method, [`qn`]; `box`: the
//!   naive formulation on the control box, a baseline);
//! * [`multistart`](mod@multistart) — many local solves from seeded random
//!   starts drawn lazily, in parallel, deterministic whatever the thread
//!   count;
//! * [`global`] — spatial branch-and-bound over the controls with a proven
//!   lower bound (`--solver global`, [`global::GlobalPlanner`]).
//!
//! The `local` and `multistart` [`crate::Planner`]s are
//! [`LocalPlanner`] and [`MultistartPlanner`].

pub mod global;
pub mod local;
pub mod multistart;
pub mod panoc;
pub mod projection;
pub mod qn;

pub use crate::outcome::SolveStatus;
pub use local::{
    Algorithm, LOCAL_PLANNER_STALL, LocalPlanner, LocalResult, LocalSettings, LocalSolver,
    MAX_SMOOTHING_STAGES, SIGHT_GRAZE, Staged, local_stats,
};
pub use multistart::{
    MultistartPlanner, MultistartResult, MultistartSettings, SCREEN_STAGES, StartResult,
    StartStream, multistart, start_points,
};

#[cfg(test)]
mod tests;
