//! Typed errors of the glove crate. Messages are one line.

use std::path::PathBuf;

use thiserror::Error;

use waldo_scene::SceneError;

/// Errors of the simulation and of writing its files.
#[derive(Debug, Error)]
pub enum GloveError {
    #[error(transparent)]
    Hand(#[from] waldo_hand::HandError),
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Source(#[from] crate::source::SourceError),
    #[error("{}: {err}", path.display())]
    Io { path: PathBuf, err: std::io::Error },
    /// A scripted motion could not be built (a pose out of reach, a singular contact
    /// Jacobian): a bug of the script or a hand too far from the defaults.
    #[error("simulation: {0}")]
    Simulation(String),
}
