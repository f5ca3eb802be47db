//! Printing helpers shared by the commands.

use std::io::Write;

/// An error chain as one line: `error: outer: inner: cause`, newlines folded, a cause
/// that a message already spells out not repeated.
pub fn one_line(e: &anyhow::Error) -> String {
    let e: &(dyn std::error::Error + 'static) = e.as_ref();
    format!("error: {}", waldo_io::one_line(e))
}

/// Print one JSON document on stdout.
pub fn print_json(v: &serde_json::Value) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    serde_json::to_writer(&mut out, v)?;
    writeln!(out)?;
    Ok(())
}
