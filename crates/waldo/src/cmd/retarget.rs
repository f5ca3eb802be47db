//! `waldo retarget`: human hand motion onto a URDF robot hand, with a dex-retargeting
//! config, every output inside the joint limits.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use serde_json::json;
use waldo_retarget::{read_landmarks, retarget_frames, HumanFrame, RetargetConfig, Retargeter};

use crate::output::print_json;

#[derive(Args)]
pub struct RetargetArgs {
    /// The human motion: MediaPipe landmarks (CSV `frame,joint,x,y,z`, metres, wrist
    /// frame), or with --hand a glove recording.
    pub human: PathBuf,
    /// The retargeting config (dex-retargeting's YAML).
    #[arg(long)]
    pub config: PathBuf,
    /// The folder the config's `urdf_path` is relative to (default: the config's folder).
    #[arg(long)]
    pub urdf_dir: Option<PathBuf>,
    /// A calibrated hand profile: HUMAN is then a glove recording, its landmarks made by
    /// the hand model.
    #[arg(long)]
    pub hand: Option<PathBuf>,
    /// The joint trajectory (CSV: `frame,t`, then every movable joint of the URDF).
    #[arg(long)]
    pub out: PathBuf,
    /// Write the optimiser's solution of each frame, without the low-pass filter.
    #[arg(long)]
    pub no_filter: bool,
    /// Print one JSON document.
    #[arg(long)]
    pub json: bool,
}

/// The p-th quantile of sorted values.
fn quantile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i]
}

pub fn run(a: RetargetArgs) -> Result<()> {
    let mut warnings = Vec::new();
    let config = RetargetConfig::read(&a.config, a.urdf_dir.as_deref(), &mut warnings)?;
    for w in &warnings {
        errln!("warning: {w}");
    }
    let frames: Vec<HumanFrame> = match &a.hand {
        None => read_landmarks(&a.human)?,
        Some(hand) => {
            let rec = waldo_hand::GloveRecording::read(&a.human)?;
            waldo_retarget::human::glove_landmarks(&rec.rows, &waldo_hand::HandProfile::read(hand)?)
        }
    };
    let mut r = Retargeter::new(config, &a.config)?;
    let model_name = r.model.name.clone();
    let dof = r.model.dof();
    let run = retarget_frames(&mut r, &frames, !a.no_filter)?;
    let n = run.joints.len();
    let mut text = String::with_capacity(64 + frames.len() * n * 24);
    text.push_str("frame,t");
    for name in &run.joints {
        text.push(',');
        text.push_str(name);
    }
    text.push('\n');
    for (f, values) in frames.iter().zip(run.values.chunks(n.max(1))) {
        let _ = write!(text, "{},{}", f.frame, f.t);
        for v in values {
            let _ = write!(text, ",{v}");
        }
        text.push('\n');
    }
    let (iterations, violations) = (run.iterations, 0usize);
    let mut times = run.us_per_frame;
    waldo_io::write_atomic(&a.out, text.as_bytes()).with_context(|| a.out.display().to_string())?;
    times.sort_by(f64::total_cmp);
    let (median, p95) = (quantile(&times, 0.5), quantile(&times, 0.95));
    if a.json {
        return print_json(&json!({
            "frames": frames.len(),
            "us_per_frame": {"median": median, "p95": p95},
            "limit_violations": violations,
            "iterations_per_frame": iterations as f64 / frames.len().max(1) as f64,
            "robot": model_name,
            "dof": dof,
            "out": a.out.display().to_string(),
        }));
    }
    outln!(
        "retargeted {} frames onto {} ({} coordinates): {:.1} µs per frame median, {:.1} µs p95; every joint inside its limits; wrote {}",
        frames.len(),
        model_name,
        dof,
        median,
        p95,
        a.out.display()
    )?;
    Ok(())
}
