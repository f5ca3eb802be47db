//! Typed errors of the glove crate. Messages are one line.

use thiserror::Error;

use waldo_io::FileError;

/// Errors of the simulation and of writing its files.
#[derive(Debug, Error)]
pub enum GloveError {
    #[error(transparent)]
    Hand(#[from] waldo_hand::HandError),
    /// A file could not be read, parsed or written (scenes, trajectories, truth files).
    #[error(transparent)]
    File(#[from] FileError),
    #[error(transparent)]
    Source(#[from] crate::source::SourceError),
    /// A scripted motion that this hand cannot perform.
    #[error("simulation: {0}")]
    Simulation(String),
    /// A true posture whose glove record the true profile cannot make.
    #[error("simulation: the true profile cannot be inverted: {0}")]
    Invert(#[from] waldo_hand::sensors::SensorInverseError),
    /// Writing a whole set failed (`waldo simulate`): nothing was put in `out`.
    #[error("simulating into {}", out.display())]
    Simulating {
        out: std::path::PathBuf,
        #[source]
        source: Box<GloveError>,
    },
    /// A scripted fingertip that the hand's inverse kinematics cannot reach.
    #[error("simulation: {what}: {source}")]
    Ik {
        what: String,
        #[source]
        source: waldo_hand::IkError,
    },
}
