//! `waldo simulate`: a complete simulated data set in a folder (the simulated glove
//! wearer of `waldo-glove`): the true hand, calibration and separation recordings,
//! demonstrations with scenes and true trajectories, and a README line per file.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use serde_json::json;
use waldo_glove::set::{write_set, WearerKind};

use crate::output::print_json;

#[derive(Args)]
pub struct SimulateArgs {
    /// Folder for the files (created if missing; files of the same names are replaced).
    #[arg(long)]
    pub out: PathBuf,
    /// Seed of the simulated wearer: the same seed gives the same bytes.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub seed: u64,
    /// The simulated wearer: `realistic` (every imperfection of a person in a real
    /// glove), `ideal` (a glove that the calibration's linear model describes), or
    /// `noise-free`.
    #[arg(long, default_value = "realistic", value_parser = crate::cmd::demo::parse_wearer_arg)]
    pub wearer: WearerKind,
    /// Imperfections to switch off, e.g. `drift,reseat` (see `waldo demo --help`).
    #[arg(long, value_delimiter = ',', value_name = "NAME")]
    pub without: Vec<String>,
    /// The same as `--wearer noise-free`.
    #[arg(long, conflicts_with = "wearer")]
    pub noise_free: bool,
    /// Print one JSON document (the files and the truth's figures) on stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: SimulateArgs) -> Result<()> {
    let wearer = if a.noise_free { WearerKind::NoiseFree } else { a.wearer };
    let opts = crate::cmd::demo::wearer_options(a.seed, wearer, &a.without)?;
    // The whole set, or nothing: written into a staging folder, moved into place at the end.
    let stage = waldo_io::StagedDir::new(&a.out)?;
    let mut s = write_set(stage.path(), &opts).with_context(|| format!("simulating into {}", a.out.display()))?;
    stage.commit()?;
    s.dir = a.out.clone();
    if a.json {
        let demos: Vec<_> = s
            .demos
            .iter()
            .map(|d| {
                json!({
                    "name": d.name,
                    "records": d.truth.rows.len(),
                    "max_gap_mm": d.report.max_gap_mm,
                    "max_tan_psi": d.report.max_tan_psi,
                    "rolling": d.report.rolling.iter().map(|p| json!({
                        "finger": p.finger.name(), "on_object_mm": p.on_object_mm, "on_tip_mm": p.on_tip_mm,
                    })).collect::<Vec<_>>(),
                })
            })
            .collect();
        return print_json(&json!({
            "out": a.out.display().to_string(),
            "seed": a.seed,
            "noise_free": wearer == WearerKind::NoiseFree,
            "wearer": wearer.name(),
            "imperfections": opts.imperfections.on(),
            "files": s.files.iter().map(|f| f.name.clone()).collect::<Vec<_>>(),
            "calibration_truth_rms_mm": s.calibration_truth_rms_mm,
            "separation_truth_rms_mm": s.separation_truth_rms_mm,
            "holdout_truth_rms_mm": s.holdout_truth_rms_mm,
            "demos": demos,
        }));
    }
    outln!("waldo simulate: seed {}, the {} wearer, into {}", a.seed, wearer.name(), a.out.display())?;
    for f in &s.files {
        outln!("  {:<26} {}", f.name, f.about)?;
    }
    Ok(())
}
