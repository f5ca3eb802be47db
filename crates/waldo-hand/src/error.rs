//! Typed errors of the hand crate. Every message is one line and names the file, line and
//! field it is about, so the binary can print it as it is.

use std::path::Path;

use thiserror::Error;
use waldo_io::FileError;

/// Errors reading, validating or writing profiles and glove recordings.
#[derive(Debug, Error)]
pub enum HandError {
    /// A profile or glove file could not be read, parsed or written (file, line, column
    /// or field named).
    #[error(transparent)]
    File(#[from] FileError),
    /// A profile field has a value the model cannot use, in a profile that came from no
    /// file (one built in memory); [`HandError::in_file`] names the file once known.
    #[error("field `{field}`: {msg}")]
    Profile { field: String, msg: String },
}

impl HandError {
    /// Attach a file path to a profile error raised before the file was known.
    pub fn in_file(self, file: &Path) -> Self {
        match self {
            HandError::Profile { field, msg } => HandError::File(FileError::field(file, field, msg)),
            other => other,
        }
    }
}
