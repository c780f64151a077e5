//! The planner registry: every solver of the NBO problem — local,
//! multi-start, tree search, pruning, beam, hybrid, global — is a
//! [`Planner`] built from typed [`PlannerSettings`] by the registry
//! ([`PlannerSettings::build`]). The CLI, the closed loop, the report and
//! the bindings reach the solvers only through this module.
//!
//! Dependencies run one way: this registry builds the solvers
//! ([`crate::solver`], [`crate::search`]), and they implement the
//! [`Planner`] seam and return the [`PlanOutcome`] of [`crate::outcome`],
//! the types they share, which know nothing of the registry. Those types
//! are re-exported here.
//!
//! * [`Planner::plan`] takes `&mut self`: a planner owns its workspace
//!   (objective, BFGS memory, PANOC cache, …) across calls for problems of
//!   the same shape — the receding-horizon loop calls it once per step with
//!   the new initial state (the [`crate::Problem`]) and the warm start — and
//!   rebuilds it when the shape (horizon, UAV and target counts, levels)
//!   changes. The plan never depends on the workspace's history.
//! * [`PlanOutcome`] separates the plan, its objective `J` and the
//!   [`SolveStatus`] from a typed record of statistics ([`SolverStats`]);
//!   the library builds no JSON.
//! * [`Deadline`] is the one clock of every solver (settings field
//!   `time_limit`).
//!
//! # Adding a solver
//!
//! Write its module (settings struct with documented defaults and
//! `validate()`, and a type implementing [`Planner`]), then add one
//! variant to [`PlannerSettings`] and one arm to each of its `match`es in
//! `planner/settings.rs` (name, validate, build, time limit), plus its
//! name to [`SOLVERS`]. If it has statistics of its own, add a variant to
//! [`SolverStats`] (`outcome/stats.rs`). Nothing else changes: the CLI and the report select
//! solvers by name through [`PlannerSettings::default_for`].

mod options;
mod settings;
mod snapped;

pub use options::PlannerOptions;
pub use settings::{PlannerSettings, SOLVERS};

// The types every solver shares live below the solvers, in
// `crate::outcome`; they are re-exported here under their former paths.
pub use crate::outcome::{
    Deadline, GlobalOutcomeStats, HybridStats, LocalStats, MultistartStats, PlanOutcome, Planner,
    ProblemShape, SeedRecord, SolveStatus, SolverStats, StartRecord, TreeStats, cancelled,
    check_time_limit, set_cancel_flag,
};
