//! Discrete solvers: the action tree of spec §4, exact search and pruning.
