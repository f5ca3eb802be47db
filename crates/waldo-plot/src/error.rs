//! Errors of the plotting crate: only writing can fail; drawing never does (non-finite
//! inputs are skipped, empty inputs give an empty, labelled panel).

use std::path::PathBuf;

use thiserror::Error;

/// An error writing a plot.
#[derive(Debug, Error)]
pub enum PlotError {
    #[error("{}: {source}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: waldo_hand::HandError,
    },
}
