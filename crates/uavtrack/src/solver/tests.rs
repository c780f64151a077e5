//! Tests of the continuous solvers.

mod environment_tests;
mod footprint_tests;
mod projection_tests;
mod solver_tests;
