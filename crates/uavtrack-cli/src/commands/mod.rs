//! One module per subcommand.

pub mod evaluate;
pub mod plan;
pub mod preset;
