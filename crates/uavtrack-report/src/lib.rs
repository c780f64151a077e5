//! Report layer of uavtrack: tables, CSV files, plots and Markdown reports
//! built from the library's results. The library computes; this crate
//! writes.

#![deny(missing_docs)]

pub mod atomic;

pub use atomic::write_atomic;
