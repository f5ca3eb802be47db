//! `waldo retarget`: human hand motion onto a URDF robot hand, with a dex-retargeting
//! config, every output inside the joint limits.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::json;
use waldo_retarget::{read_landmarks, HumanFrame, RetargetConfig, Retargeter};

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
    let model = r.model.clone();
    let mut times = Vec::with_capacity(frames.len());
    let mut text = String::with_capacity(64 + frames.len() * model.movable.len() * 24);
    text.push_str("frame,t");
    for &j in &model.movable {
        text.push(',');
        text.push_str(&model.joints[j].name);
    }
    text.push('\n');
    let mut values = Vec::with_capacity(model.movable.len());
    let mut violations = 0usize;
    let mut iterations = 0usize;
    for f in &frames {
        let start = Instant::now();
        let filtered = r.retarget(f).to_vec();
        times.push(start.elapsed().as_secs_f64() * 1e6);
        iterations += r.last_report.iterations;
        let q = if a.no_filter { r.solution().to_vec() } else { filtered };
        model.movable_values(&q, &mut values);
        let _ = write!(text, "{},{}", f.frame, f.t);
        for (&j, v) in model.movable.iter().zip(&values) {
            let joint = &model.joints[j];
            let out = joint.to_file_unit(*v);
            if !(joint.file_lower <= out && out <= joint.file_upper && out.is_finite()) {
                violations += 1;
            }
            let _ = write!(text, ",{out}");
        }
        text.push('\n');
    }
    if violations > 0 {
        bail!("{violations} joint values fell outside their limits: nothing written");
    }
    waldo_io::write_atomic(&a.out, text.as_bytes()).with_context(|| a.out.display().to_string())?;
    times.sort_by(f64::total_cmp);
    let (median, p95) = (quantile(&times, 0.5), quantile(&times, 0.95));
    if a.json {
        return print_json(&json!({
            "frames": frames.len(),
            "us_per_frame": {"median": median, "p95": p95},
            "limit_violations": violations,
            "iterations_per_frame": iterations as f64 / frames.len().max(1) as f64,
            "robot": model.name,
            "dof": model.dof(),
            "out": a.out.display().to_string(),
        }));
    }
    outln!(
        "retargeted {} frames onto {} ({} coordinates): {:.1} µs per frame median, {:.1} µs p95; every joint inside its limits; wrote {}",
        frames.len(),
        model.name,
        model.dof(),
        median,
        p95,
        a.out.display()
    )?;
    Ok(())
}
