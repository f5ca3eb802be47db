//! `waldo batch MANIFEST` (docs/commands.md): many recordings through calibrate → track
//! → plan on every core. The work is `waldo_pipeline::batch`'s; this prints.
//!
//! One outcome per item, in the manifest's order. A failed item is reported on its own
//! line (and in the JSON) and the others run on; the exit code is 1 when any item failed,
//! the last line on stderr saying how many.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Args;
use serde_json::json;
use waldo_pipeline::batch::{read_manifest, run_batch};

use crate::output::print_json;

#[derive(Args)]
pub struct BatchArgs {
    /// The manifest: a CSV with `name,calibration,demo,scene` and optionally `rods`,
    /// `robot` (docs/commands.md); relative paths start at its folder.
    pub manifest: PathBuf,
    /// Folder for every item's `NAME_hand.json`, `NAME_trajectory.csv` and
    /// `NAME_program.json` (created when missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Print one JSON document: `{"items": [...], "ok": N, "failed": N}`.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: BatchArgs) -> Result<()> {
    let items = read_manifest(&a.manifest)?;
    if a.jobs == Some(0) {
        bail!("--jobs must be at least 1 (leave it out for one per core)");
    }
    // A progress bar on stderr, only for a person at a terminal.
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = indicatif::ProgressBar::new(items.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} items, {elapsed} ({eta} left) {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let outcomes = run_batch(&items, &a.out, a.jobs, &|o| {
        if let Some(b) = &bar {
            if o.result.is_err() {
                b.set_message(format!("{} failed", o.name));
            }
            b.inc(1);
        }
    })?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let failed = outcomes.iter().filter(|o| o.result.is_err()).count();
    if a.json {
        print_json(&json!({
            "items": outcomes.iter().map(|o| o.to_json()).collect::<Vec<_>>(),
            "ok": outcomes.len() - failed,
            "failed": failed,
        }))?;
    } else {
        for o in &outcomes {
            match &o.result {
                Ok(s) => outln!(
                    "{}: calibrated to {:.3} mm RMS, tracked {} records, {} program samples; wrote {}",
                    o.name,
                    s.calibration_rms_mm,
                    s.tracked_rows,
                    s.plan["samples"],
                    s.files.program.display()
                )?,
                Err(e) => outln!("{}: failed: {e}", o.name)?,
            }
        }
    }
    if failed > 0 {
        bail!(
            "{failed} of {} items failed ({}); the others were written to {}",
            outcomes.len(),
            outcomes.iter().filter(|o| o.result.is_err()).map(|o| o.name.as_str()).collect::<Vec<_>>().join(", "),
            a.out.display()
        );
    }
    Ok(())
}
