//! Errors of the plotting crate: only writing can fail; drawing never does (non-finite
//! inputs are skipped, empty inputs give an empty, labelled panel).

use thiserror::Error;

/// An error writing a plot.
#[derive(Debug, Error)]
pub enum PlotError {
    /// The SVG file could not be written.
    #[error(transparent)]
    Write(#[from] waldo_io::FileError),
}
