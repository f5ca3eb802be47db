//! Printing helpers shared by the commands.

use std::io::Write;

/// An error chain as one line: `error: outer: inner: cause`, newlines folded.
pub fn one_line(e: &anyhow::Error) -> String {
    let msg = format!("error: {e:#}");
    msg.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Print one JSON document on stdout.
pub fn print_json(v: &serde_json::Value) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    serde_json::to_writer(&mut out, v)?;
    writeln!(out)?;
    Ok(())
}
