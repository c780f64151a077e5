//! # uavtrack
//!
//! UAV path planning for target tracking by *nominal belief-state
//! optimisation* (NBO). One or more UAVs carry a sensor whose error grows
//! with slant range and depends on the viewing geometry; targets move with a
//! nearly-constant-velocity model; a Kalman filter tracks them. A planner
//! chooses every UAV's acceleration and bank angle over a horizon of `H`
//! steps to minimise
//!
//! ```text
//! J(u) = Σ_{k=1..H} Σ_targets c(P_k),   c = trace (or position trace),
//! ```
//!
//! the predicted posterior covariances along the nominal (noise-free)
//! trajectory of the beliefs.
//!
//! Layers: [`scenario`] reads and validates input, [`model`] and [`filter`]
//! hold the physics, [`objective`] evaluates `J` and its exact gradient,
//! [`solver`] holds the continuous solvers, [`search`] the discrete (tree)
//! solvers, [`minlp`] writes the discretised problem as a MINLP, [`sim`]
//! the closed loop; every solver is a [`planner::Planner`] built from typed
//! [`planner::PlannerSettings`]; [`limits`] bounds every size a user can ask
//! for.
//! The library never prints and never touches files.

#![deny(missing_docs)]

pub mod error;
pub mod filter;
pub mod limits;
pub mod minlp;
pub mod model;
pub mod objective;
pub mod outcome;
pub mod plan;
pub mod planner;
pub mod problem;
pub mod scenario;
pub mod search;
pub mod sim;
pub mod solver;

pub use error::{Error, InputError, NumericalError, Result};
pub use objective::{NboObjective, Parametrization};
pub use plan::Plan;
pub use planner::{Deadline, PlanOutcome, Planner, PlannerSettings, SolveStatus, SolverStats};
pub use problem::Problem;
pub use scenario::Scenario;
