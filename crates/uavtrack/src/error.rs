//! Error types of the library.
//!
//! Bad user input (a scenario file, a plan) is an [`InputError`] that names
//! the offending key; a numerical failure inside a computation is a
//! [`NumericalError`]. Non-convergence of a solver is *not* an error: solvers
//! return their best point with a status (see [`crate::solver::SolveStatus`]).

use thiserror::Error;

/// Invalid user input: the message names the key or element at fault,
/// e.g. `uav[0].speed_min: must be > 0, got 0`.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{key}: {message}")]
pub struct InputError {
    /// Dotted path of the offending key (`uav[0].speed_min`, `controls[1][3].bank_deg`).
    pub key: String,
    /// What is wrong with it.
    pub message: String,
}

impl InputError {
    /// New error for `key`.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            message: message.into(),
        }
    }
}

/// A computation produced a non-finite number or could not proceed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum NumericalError {
    /// A cost, gradient or covariance became NaN or infinite.
    #[error("non-finite value in {0}")]
    NotFinite(&'static str),
    /// A problem would need more memory or nodes than the configured budget.
    #[error("{0}")]
    Budget(String),
}

/// Any error of the library.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// Bad input (exit status 2 in the CLI).
    #[error(transparent)]
    Input(#[from] InputError),
    /// Numerical failure.
    #[error(transparent)]
    Numerical(#[from] NumericalError),
}

/// Result alias of the library.
pub type Result<T, E = Error> = std::result::Result<T, E>;
