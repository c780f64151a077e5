//! Continuous solvers of the NBO problem (local and multi-start).
