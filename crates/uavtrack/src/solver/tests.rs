//! Tests of the continuous solvers.

mod projection_tests;
mod solver_tests;
