//! `waldo track` (docs/commands.md): the object motion a glove recording
//! intends, by the integrated algorithm of Sec. 6.3.5. The maths is in `waldo-track`.
//!
//! With `--json` stdout carries one document:
//! `{"rows": N, "rms_mm": {"x", "y", "z", "all"}, "rms_rad": .., "us_per_step": ..,
//! "motion_rms_mm": {..}, "motion_rms_rad": .., "contacts": {"acquisitions", "releases",
//! "slides"}}`; without `--truth` the error fields are `null`.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use serde_json::{json, Value};
use waldo_hand::GloveRecording;
use waldo_pipeline::{FilterKind, TrackSettings};
use waldo_scene::{compare, TrajectoryErrors};
use waldo_scene::{Scene, Trajectory};
use waldo_track::run::track_rows;
use waldo_track::{TrackModel, TrackOptions};

use crate::cmd::hand::load_profile;
use crate::output::print_json;

/// The commanded-hand filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FilterArg {
    /// Raw glove records (the thesis).
    None,
    /// Critically damped second-order low-pass (lags a ramp by about 2τ).
    Critical,
    /// Brown's double exponential smoothing: no lag on a ramp (default).
    ZeroLag,
}

/// What to do with the first record's unbalanced spring displacements.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum OffsetsArg {
    Compensate,
    Keep,
}

#[derive(Args)]
pub struct TrackArgs {
    /// Glove recording (glove CSV, docs/formats.md).
    #[arg(required_unless_present = "glove", conflicts_with = "glove")]
    pub recording: Option<PathBuf>,
    /// Instead of a recording, a demonstration recorded from the glove on this serial
    /// port (serial:PATH[@BAUD]) until --seconds pass, Ctrl-C, or the glove is unplugged,
    /// then tracked.
    #[arg(long, value_name = "serial:PATH")]
    pub glove: Option<String>,
    /// With --glove: how long to record (s).
    #[arg(long, requires = "glove", allow_negative_numbers = true)]
    pub seconds: Option<f64>,
    /// With --glove: also keep the demonstration's recording as a glove CSV.
    #[arg(long, value_name = "REC.csv", requires = "glove")]
    pub save_recording: Option<PathBuf>,
    /// The virtual object (waldo-scene/1 JSON).
    #[arg(long)]
    pub scene: PathBuf,
    /// Hand profile (default: the defaults).
    #[arg(long)]
    pub hand: Option<PathBuf>,
    /// Where to write the object trajectory (CSV).
    #[arg(long)]
    pub out: PathBuf,
    /// A true trajectory to report the tracking error against.
    #[arg(long)]
    pub truth: Option<PathBuf>,
    /// The commanded-hand filter.
    #[arg(long, value_enum, default_value_t = FilterArg::ZeroLag)]
    pub filter: FilterArg,
    /// The filter's time constant (ms; default 50 for zero-lag, 10 for critical).
    #[arg(long, allow_negative_numbers = true)]
    pub filter_ms: Option<f64>,
    /// Pose-solve/rolling passes per record (1 = the thesis).
    #[arg(long, default_value_t = TrackOptions::default().roll_passes, allow_negative_numbers = true)]
    pub roll_passes: usize,
    /// The first record's unbalanced spring displacements (a profile's relative
    /// fingertip errors): `compensate` subtracts them from every record (default), and
    /// a finger the scene lists whose commanded fingertip misses the surface (by up to
    /// 2r) is brought in to press like the others; `keep` leaves them (the thesis).
    #[arg(long, value_enum, default_value_t = OffsetsArg::Compensate)]
    pub initial_offsets: OffsetsArg,
    /// When the hand holds still over the recording's first this many milliseconds,
    /// the grasp, the offsets and the filter start from the mean of those records
    /// rather than from the first alone (0: from the first, the thesis).
    #[arg(long, default_value_t = TrackOptions::default().start_window_s * 1000.0, allow_negative_numbers = true)]
    pub start_ms: f64,
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub live: crate::cmd::view::LiveViewArgs,
}

fn axes(e: &TrajectoryErrors, motion: bool) -> Value {
    let (v, all) = if motion { (e.motion_rms_mm, e.motion_rms_all_mm) } else { (e.rms_mm, e.rms_all_mm) };
    json!({"x": v[0], "y": v[1], "z": v[2], "all": all})
}

/// `--glove`: record the demonstration from the serial glove (until `--seconds`, Ctrl-C
/// or an unplug), keep it if asked, and hand it to the tracker.
fn record_demonstration(a: &TrackArgs, glove: &str) -> Result<GloveRecording> {
    if let Some(s) = a.seconds {
        if !(s > 0.0 && s <= 1e7) {
            bail!("--seconds: {s} is not a duration between 0 and 1e7 s");
        }
    }
    let outputs: Vec<&std::path::Path> =
        std::iter::once(&a.out).chain(a.save_recording.as_ref()).map(|p| p.as_path()).collect();
    let (spec, mut device, interrupt) = crate::cmd::record::open_glove(glove, &outputs, std::time::Duration::ZERO)?;
    errln!(
        "{}: a {}-sensor glove; recording the demonstration{} (Ctrl-C ends it and tracks it)",
        spec.name(),
        device.sensors(),
        a.seconds.map(|s| format!(" for {s} s")).unwrap_or_default()
    );
    let rec = waldo_device::record(&mut device, a.seconds, &interrupt);
    if let Some(path) = &a.save_recording {
        waldo_device::recorder::write_csv(&rec.recording, path)?;
    }
    if rec.ended == waldo_device::Ended::Disconnected {
        errln!(
            "{}: the glove was disconnected; tracking the {} records received",
            spec.name(),
            rec.recording.rows.len()
        );
    }
    if rec.recording.rows.is_empty() {
        bail!("{}: no record arrived from the glove; nothing to track", spec.name());
    }
    Ok(rec.recording)
}

pub fn run(a: TrackArgs) -> Result<()> {
    let options = waldo_pipeline::track_options(&TrackSettings {
        filter: match a.filter {
            FilterArg::None => FilterKind::None,
            FilterArg::Critical => FilterKind::Critical,
            FilterArg::ZeroLag => FilterKind::ZeroLag,
        },
        filter_ms: a.filter_ms,
        roll_passes: a.roll_passes,
        compensate_offsets: a.initial_offsets == OffsetsArg::Compensate,
        start_ms: a.start_ms,
    })?;
    let profile = load_profile(a.hand.as_deref())?;
    waldo_pipeline::check_reach(&profile).with_context(|| {
        a.hand.as_deref().map(|p| p.display().to_string()).unwrap_or_else(|| "the hand profile".into())
    })?;
    let scene = Scene::read(&a.scene)?;
    let (recording, source) = match (&a.recording, &a.glove) {
        (Some(path), _) => (GloveRecording::read(path)?, path.display().to_string()),
        (None, Some(glove)) => (record_demonstration(&a, glove)?, format!("the demonstration from {glove}")),
        (None, None) => bail!("give a glove recording or --glove serial:PATH"),
    };
    let truth = match &a.truth {
        Some(p) => {
            let t = Trajectory::read(p)?;
            if t.rows.len() != recording.rows.len() {
                bail!(
                    "{}: the truth has {} rows, the recording {} has {}",
                    p.display(),
                    t.rows.len(),
                    source,
                    recording.rows.len()
                );
            }
            Some(t)
        }
        None => None,
    };
    let model = TrackModel::new(scene, profile, options);
    let mut live = if a.live.view {
        Some(crate::cmd::view::LiveTrack::start(&a.live, &format!("waldo track {source}"), &model.scene)?)
    } else {
        None
    };
    let result = match live.as_mut() {
        Some(v) => waldo_track::run::track_rows_with(&model, &recording.rows, &mut |k, state, rec| {
            v.push(&model, &recording.rows[k], k, state, rec)
        }),
        None => track_rows(&model, &recording.rows),
    }
    .with_context(|| source.clone())?;
    result.trajectory.write(&a.out)?;
    let errors = truth.as_ref().map(|t| {
        let est: Vec<_> = result.trajectory.rows.iter().map(|r| r.pose).collect();
        let tru: Vec<_> = t.rows.iter().map(|r| r.pose).collect();
        compare(&est, &tru)
    });
    let s = &result.stats;
    if a.json {
        let (rms_mm, rms_rad, motion_mm, motion_rad) = match &errors {
            Some(e) => (axes(e, false), json!(e.rms_rad), axes(e, true), json!(e.motion_rms_rad)),
            None => (Value::Null, Value::Null, Value::Null, Value::Null),
        };
        print_json(&json!({
            "rows": result.trajectory.rows.len(),
            "rms_mm": rms_mm,
            "rms_rad": rms_rad,
            "us_per_step": result.us_per_step,
            "motion_rms_mm": motion_mm,
            "motion_rms_rad": motion_rad,
            "contacts": {"acquisitions": s.acquisitions, "releases": s.releases, "slides": s.slides},
        }))?;
        if let Some(v) = live {
            v.finish_and_wait();
        }
        Ok(())
    } else {
        outln!(
            "tracked {} records ({:.1} µs per step): {} acquisitions, {} releases, {} slides; wrote {}",
            result.trajectory.rows.len(),
            result.us_per_step,
            s.acquisitions,
            s.releases,
            s.slides,
            a.out.display()
        )?;
        if let Some(e) = errors {
            outln!(
                "error against the truth: centre RMS {:.3} mm (x {:.3}, y {:.3}, z {:.3}), rotation RMS {:.4} rad",
                e.rms_all_mm,
                e.rms_mm[0],
                e.rms_mm[1],
                e.rms_mm[2],
                e.rms_rad
            )?;
            outln!(
                "motion from the start: centre RMS {:.3} mm (x {:.3}, y {:.3}, z {:.3}), rotation RMS {:.4} rad",
                e.motion_rms_all_mm,
                e.motion_rms_mm[0],
                e.motion_rms_mm[1],
                e.motion_rms_mm[2],
                e.motion_rms_rad
            )?;
        }
        if let Some(v) = live {
            v.finish_and_wait();
        }
        Ok(())
    }
}
