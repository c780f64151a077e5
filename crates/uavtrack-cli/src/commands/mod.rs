//! One module per subcommand.

pub mod evaluate;
pub mod export;
pub mod montecarlo;
pub mod plan;
pub mod preset;
pub mod reproduce;
pub mod simulate;
