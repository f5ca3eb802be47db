//! Printing helpers shared by the commands: standard output written without panicking
//! (a closed pipe ends the command quietly, a full disk is a one-line error), standard
//! error likewise, JSON documents, and an error chain as one line.

use std::fmt;
use std::io::Write;

/// Standard output could not be written.
#[derive(Debug, thiserror::Error)]
#[error("writing to standard output: {source}")]
pub struct StdoutError {
    #[source]
    pub source: std::io::Error,
}

impl StdoutError {
    /// The reader went away (`waldo tips … | head -1`): not a failure of the command.
    pub fn is_closed_pipe(&self) -> bool {
        self.source.kind() == std::io::ErrorKind::BrokenPipe
    }
}

/// Write to standard output; use [`outln!`] and [`out!`].
pub fn write_stdout(args: fmt::Arguments) -> Result<(), StdoutError> {
    std::io::stdout().lock().write_fmt(args).map_err(|source| StdoutError { source })
}

/// Write to standard error, ignoring a closed or failing stderr (there is nowhere left to
/// say so); use [`errln!`].
pub fn write_stderr(args: fmt::Arguments) {
    let _ = std::io::stderr().lock().write_fmt(args);
}

/// `println!` for the commands: returns a [`StdoutError`] instead of panicking.
macro_rules! outln {
    () => { $crate::output::write_stdout(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::output::write_stdout(format_args!("{}\n", format_args!($($arg)*))) };
}

/// `print!` for the commands: returns a [`StdoutError`] instead of panicking.
macro_rules! out {
    ($($arg:tt)*) => { $crate::output::write_stdout(format_args!($($arg)*)) };
}

/// `eprintln!` that never panics.
macro_rules! errln {
    ($($arg:tt)*) => { $crate::output::write_stderr(format_args!("{}\n", format_args!($($arg)*))) };
}

/// An error chain as one line: `error: outer: inner: cause`, newlines folded, a cause
/// that a message already spells out not repeated.
pub fn one_line(e: &anyhow::Error) -> String {
    let e: &(dyn std::error::Error + 'static) = e.as_ref();
    format!("error: {}", waldo_io::one_line(e))
}

/// Whether a command's failure is only its reader closing standard output.
pub fn is_closed_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| c.downcast_ref::<StdoutError>().is_some_and(StdoutError::is_closed_pipe))
}

/// Print one JSON document on stdout.
pub fn print_json(v: &serde_json::Value) -> anyhow::Result<()> {
    let mut text = serde_json::to_string(v)?;
    text.push('\n');
    Ok(write_stdout(format_args!("{text}"))?)
}
