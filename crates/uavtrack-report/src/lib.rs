//! Report layer of uavtrack: tables, CSV files, plots and Markdown reports
//! built from the library's results. The library computes; this crate
//! writes. Every file is written atomically ([`write::atomic_write`]).
//!
//! * [`table`] — value grids as CSV or Markdown;
//! * [`plot`] — line/point charts to PNG and SVG (embedded font);
//! * [`resume`] — output-directory lock, argument manifest and the
//!   append-only journal that lets interrupted studies resume;
//! * [`sim`] — CSV files and plots of closed-loop runs and Monte Carlo studies;
//! * [`soak`] — long closed-loop runs that keep summaries, not records;
//! * [`experiments`] — the seed paper's experiments and the resolution
//!   study, each written as CSV + PNG + SVG, and the Markdown report.

#![deny(missing_docs)]

pub mod experiments;
pub mod json;
pub mod plot;
pub mod resume;
pub mod sim;
pub mod soak;
pub mod table;
pub mod write;

use std::path::{Path, PathBuf};
use thiserror::Error;

/// Errors of the report layer.
#[derive(Debug, Error)]
pub enum ReportError {
    /// A file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A chart could not be drawn.
    #[error("plot {path}: {message}")]
    Plot {
        /// The image file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// CSV encoding failed.
    #[error("csv: {0}")]
    Csv(String),
    /// The library failed (bad input or a numerical failure).
    #[error(transparent)]
    Library(#[from] uavtrack::Error),
}

impl ReportError {
    /// I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// Plotting error on `path`.
    pub fn plot(path: &Path, message: impl Into<String>) -> Self {
        Self::Plot {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
}

impl From<uavtrack::InputError> for ReportError {
    fn from(e: uavtrack::InputError) -> Self {
        Self::Library(e.into())
    }
}
