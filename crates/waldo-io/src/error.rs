//! One error type for a file that could not be read, parsed or written, and the one-line
//! form of any error chain that the command line prints.
//!
//! An error's message is whole on its own (`to_string()` says everything, cause
//! included), and the cause is also kept as [`std::error::Error::source`] for callers that
//! look at it. [`one_line`] prints a chain once: a cause already spelled out in the message
//! is not repeated.

use std::error::Error;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// A file that could not be read, parsed or written. Every message is one line that
/// names the file and, where it can, the line and column or the field.
#[derive(Debug, Error)]
pub enum FileError {
    /// The file system refused (missing file, no permission, full disk); the cause is
    /// the [`std::io::Error`].
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Malformed JSON: `line` and `column` are 1-based, as the JSON parser counts them;
    /// `msg` names the field being read where the text broke.
    #[error("{}: line {line}, column {column}: {msg}", path.display())]
    Json { path: PathBuf, line: usize, column: usize, msg: String },
    /// A CSV problem: `line` is the 1-based line of the file (the header is line 1),
    /// `column` the column's name (`(header)` or `(row)` when no one column is).
    #[error("{}: line {line}, column `{column}`: {msg}", path.display())]
    Csv { path: PathBuf, line: u64, column: String, msg: String },
    /// A well-formed file with a field whose value cannot be used (`format`, a negative
    /// length, a non-finite number); `field` is its dotted path (`thumb.gain.tr`).
    #[error("{}: field `{field}`: {msg}", path.display())]
    Field { path: PathBuf, field: String, msg: String },
}

impl FileError {
    /// An I/O failure on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        FileError::Io { path: path.to_path_buf(), source }
    }

    /// A field problem in `path`.
    pub fn field(path: &Path, field: impl Into<String>, msg: impl Into<String>) -> Self {
        FileError::Field { path: path.to_path_buf(), field: field.into(), msg: msg.into() }
    }

    /// Malformed JSON text of `path`, with the field being read where it broke; a text
    /// that is not JSON at all (a CSV given for a profile) is said to be so.
    pub fn json(path: &Path, text: &str, e: &serde_json::Error) -> Self {
        let mut msg = crate::json::json_error_message(text, e);
        if let Some(start) = crate::json::not_json(text) {
            msg = format!("not a JSON document (it starts with `{start}`): {msg}");
        }
        FileError::Json { path: path.to_path_buf(), line: e.line(), column: e.column(), msg }
    }

    /// A CSV problem found in `path`.
    pub fn csv(path: &Path, p: crate::CsvProblem) -> Self {
        FileError::Csv { path: path.to_path_buf(), line: p.line, column: p.column, msg: p.msg }
    }

    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            FileError::Io { path, .. }
            | FileError::Json { path, .. }
            | FileError::Csv { path, .. }
            | FileError::Field { path, .. } => path,
        }
    }
}

/// Read a whole file as text.
pub fn read_text(path: &Path) -> Result<String, FileError> {
    std::fs::read_to_string(path).map_err(|e| FileError::io(path, e))
}

/// Read a whole file as bytes.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, FileError> {
    std::fs::read(path).map_err(|e| FileError::io(path, e))
}

/// An error and its chain of causes as one line, `outer: inner: cause`, with every run of
/// white space (newlines included) folded to one space. A cause whose text the line
/// already holds (an error that spells out its source) is not repeated, and a cause that
/// repeats the whole line so far (a wrapper that names only the file its cause names)
/// takes its place.
pub fn one_line(e: &(dyn Error + 'static)) -> String {
    let fold = |s: String| s.split_whitespace().collect::<Vec<_>>().join(" ");
    let mut line = fold(e.to_string());
    let mut cause = e.source();
    while let Some(c) = cause {
        let text = fold(c.to_string());
        if text.contains(&line) {
            line = text;
        } else if !line.contains(&text) {
            line.push_str(": ");
            line.push_str(&text);
        }
        cause = c.source();
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_io_error_reads_once_with_its_cause() {
        let e = read_text(Path::new("/no/such/file.json")).unwrap_err();
        assert!(e.to_string().starts_with("/no/such/file.json: "), "{e}");
        assert!(std::error::Error::source(&e).is_some());
        let line = one_line(&e);
        assert!(line.starts_with("/no/such/file.json: "), "{line}");
        assert_eq!(line.matches("os error").count(), 1, "{line}");
    }

    #[test]
    fn a_cause_already_in_the_message_is_not_repeated() {
        #[derive(Debug, Error)]
        #[error("outer: {source}")]
        struct Repeats {
            #[source]
            source: std::io::Error,
        }
        let e = Repeats { source: std::io::Error::other("disk\nfull") };
        assert_eq!(one_line(&e), "outer: disk full");

        #[derive(Debug, Error)]
        #[error("a.csv")]
        struct NamesTheFile {
            #[source]
            source: FileError,
        }
        let inner = FileError::Csv { path: "a.csv".into(), line: 3, column: "t".into(), msg: "bad".into() };
        assert_eq!(one_line(&NamesTheFile { source: inner }), "a.csv: line 3, column `t`: bad");

        #[derive(Debug, Error)]
        #[error("reading the set")]
        struct Adds {
            #[source]
            source: std::io::Error,
        }
        assert_eq!(one_line(&Adds { source: std::io::Error::other("gone") }), "reading the set: gone");
    }
}
