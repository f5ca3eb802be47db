//! Typed errors of the hand crate. Every message is one line and names the file, line and
//! field it is about, so the binary can print it as it is.

use std::path::PathBuf;

use thiserror::Error;

/// Errors reading, validating or writing profiles and glove recordings.
#[derive(Debug, Error)]
pub enum HandError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid JSON (or not a JSON object).
    #[error("{}: line {line}, column {column}: {msg}", path.display())]
    Json { path: PathBuf, line: usize, column: usize, msg: String },
    /// A profile field has a value the model cannot use.
    #[error("{}field `{field}`: {msg}", origin(path))]
    Profile { path: Option<PathBuf>, field: String, msg: String },
    /// A glove CSV file is malformed. `line` is the 1-based line of the file (header = 1).
    #[error("{}: line {line}, column `{column}`: {msg}", path.display())]
    Csv { path: PathBuf, line: u64, column: String, msg: String },
}

fn origin(path: &Option<PathBuf>) -> String {
    match path {
        Some(p) => format!("{}: ", p.display()),
        None => String::new(),
    }
}

impl HandError {
    /// Attach a file path to a profile error raised before the file was known.
    pub fn in_file(self, file: &std::path::Path) -> Self {
        match self {
            HandError::Profile { path: None, field, msg } => {
                HandError::Profile { path: Some(file.to_path_buf()), field, msg }
            }
            other => other,
        }
    }
}
