//! Typed errors of the scene crate. Every message is one line and names the file and the
//! field (JSON) or the line and column (CSV) it is about.

use std::path::PathBuf;

use thiserror::Error;

/// Errors reading or writing scenes and trajectories.
#[derive(Debug, Error)]
pub enum SceneError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid JSON.
    #[error("{}: line {line}, column {column}: {msg}", path.display())]
    Json { path: PathBuf, line: usize, column: usize, msg: String },
    /// A scene field is missing or has a value the tracker cannot use.
    #[error("{}: field `{field}`: {msg}", path.display())]
    Field { path: PathBuf, field: String, msg: String },
    /// A trajectory CSV file is malformed. `line` is 1-based (header = 1).
    #[error("{}: line {line}, column `{column}`: {msg}", path.display())]
    Csv { path: PathBuf, line: u64, column: String, msg: String },
    /// Writing failed.
    #[error(transparent)]
    Write(#[from] waldo_hand::HandError),
}
