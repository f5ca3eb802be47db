//! Errors of the view crate: one line each, naming the file or address they are about.

use std::path::PathBuf;

use thiserror::Error;

/// An error assembling a session, reading a layer file or starting the server.
#[derive(Debug, Error)]
pub enum ViewError {
    #[error("{}: {msg}", path.display())]
    Folder { path: PathBuf, msg: String },
    #[error(transparent)]
    Hand(#[from] waldo_hand::HandError),
    /// A file of the folder could not be read, parsed or written.
    #[error(transparent)]
    File(#[from] waldo_io::FileError),
    #[error(transparent)]
    Robot(#[from] waldo_robot::RobotError),
    #[error(transparent)]
    Program(#[from] waldo_plan::ProgramError),
    #[error(transparent)]
    Plot(#[from] waldo_plot::PlotError),
    /// A `waldo-session/1` file that does not parse or breaks the schema.
    /// A session file that breaks a rule of the format (`msg` names the entry).
    #[error("{}: {msg}", path.display())]
    Session { path: PathBuf, msg: String },
    /// A session that cannot be written as JSON.
    #[error("{}: {source}", path.display())]
    Encode {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    #[error("cannot listen on {addr}")]
    Bind {
        addr: String,
        #[source]
        source: std::io::Error,
    },
}
