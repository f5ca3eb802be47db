//! `waldo simulate`: a complete simulated data set in a folder (the simulated glove
//! wearer of `waldo-glove`): the true hand, calibration and separation recordings,
//! demonstrations with scenes and true trajectories, and a README line per file.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use waldo_glove::set::WearerKind;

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
    let s = waldo_glove::set::simulate_set(&a.out, &opts)?;
    if a.json {
        return print_json(&s.to_json(&opts, wearer));
    }
    outln!("waldo simulate: seed {}, the {} wearer, into {}", a.seed, wearer.name(), a.out.display())?;
    for f in &s.files {
        outln!("  {:<26} {}", f.name, f.about)?;
    }
    Ok(())
}
