//! `waldo demo`: the whole path on the simulated glove wearer.

use anyhow::Result;
use clap::Args;

#[derive(Args)]
pub struct DemoArgs {
    /// Folder for every intermediate file.
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Seed of the simulated wearer.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

pub fn run(_a: DemoArgs) -> Result<()> {
    println!("waldo demo: what exists so far");
    println!("  hand model    waldo tips, waldo ik, waldo hand show   (Ch. 4.1, 4.3, App. A)");
    println!("coming: calibration (Ch. 4.2), the simulated wearer, tracking (Ch. 6), robot programs (Ch. 7)");
    Ok(())
}
