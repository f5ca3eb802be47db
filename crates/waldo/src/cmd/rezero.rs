//! `waldo rezero`: a calibrated hand brought to a later session of the glove, from the
//! flat hand recorded in the calibration session and again in the new one.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use serde_json::json;
use waldo_hand::{GloveRecording, HandProfile};

use crate::output::print_json;

#[derive(Args)]
pub struct RezeroArgs {
    /// The calibrated hand profile.
    pub hand: PathBuf,
    /// The flat hand recorded in the calibration session (glove CSV).
    #[arg(long, value_name = "FLAT.csv")]
    pub reference: PathBuf,
    /// The flat hand recorded at the start of the new session (glove CSV).
    #[arg(long, value_name = "FLAT.csv")]
    pub flat: PathBuf,
    /// Where the re-zeroed profile goes.
    #[arg(long)]
    pub out: PathBuf,
    /// Print one JSON document (the report) on stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: RezeroArgs) -> Result<()> {
    let hand = HandProfile::read(&a.hand)?;
    let reference = GloveRecording::read(&a.reference)?;
    let now = GloveRecording::read(&a.flat)?;
    let (profile, report) = waldo_calib::rezero(&hand, &reference.rows, &now.rows)
        .with_context(|| format!("{} against {}", a.flat.display(), a.reference.display()))?;
    profile.write(&a.out)?;
    if a.json {
        return print_json(&json!({ "out": a.out.display().to_string(), "report": report }));
    }
    outln!(
        "waldo rezero: {} → {} ({} and {} flat-hand records; largest offset change {:.2}°, spread ≤ {:.2}°)",
        a.hand.display(),
        a.out.display(),
        report.reference_records,
        report.records,
        report.max_shift_deg,
        report.max_spread_deg
    )?;
    for (name, d) in &report.shifts_deg {
        outln!("  {name:<22} {d:+.2}°")?;
    }
    Ok(())
}
