//! `waldo tips`, `waldo ik` and `waldo hand …`: the hand model from the command line.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use serde_json::{json, Value};
use waldo_hand::{
    finger_ik, forward_kinematics_record, joints_from_sensors, thumb_ik, Finger, FingerLimits, GloveRecording,
    HandData, HandModel, HandProfile, ParamId, ThumbIkOptions,
};

use crate::output::print_json;

/// Read `--hand`, or the defaults when it is absent.
pub fn load_profile(path: Option<&Path>) -> Result<HandProfile> {
    match path {
        Some(p) => Ok(HandProfile::read(p)?),
        None => Ok(HandProfile::default()),
    }
}

#[derive(Args)]
pub struct TipsArgs {
    /// Glove recording (glove CSV, docs/formats.md).
    pub recording: PathBuf,
    /// Hand profile (default: the defaults).
    #[arg(long)]
    pub hand: Option<PathBuf>,
    /// Print one JSON document.
    #[arg(long)]
    pub json: bool,
}

fn pt(p: &nalgebra::Point3<f64>) -> Value {
    json!([p.x, p.y, p.z])
}

pub fn tips(a: TipsArgs) -> Result<()> {
    let profile = load_profile(a.hand.as_deref())?;
    let rec = GloveRecording::read(&a.recording)?;
    let model = HandModel::new(profile);
    let mut data = HandData::new();
    // Every tip first: a result that overflowed (huge lengths or gains) is an error
    // naming the row and the finger, never a null or NaN in the output.
    let mut tips = Vec::with_capacity(rec.rows.len());
    for r in &rec.rows {
        let t = waldo_pipeline::finite_tips(&model, &mut data, &r.record);
        let t = match t {
            Ok(t) => t,
            Err(f) => bail!(
                "{}: line {}: the {f} fingertip is not a finite point under the profile{} (its lengths or gains overflow the computation)",
                a.recording.display(),
                r.line,
                profile_origin(a.hand.as_deref())
            ),
        };
        tips.push(t);
    }
    if a.json {
        let rows: Vec<Value> = tips
            .iter()
            .map(|t| Value::Object(Finger::ALL.iter().map(|f| (f.name().to_string(), pt(&t[f.index()]))).collect()))
            .collect();
        print_json(&json!({ "rows": rows }))
    } else {
        outln!("row  {:>26}  {:>26}  {:>26}  {:>26}  {:>26}", "thumb", "index", "middle", "ring", "pinky")?;
        for (i, t) in tips.iter().enumerate() {
            let cells: Vec<String> = t.iter().map(|p| format!("{:8.2} {:8.2} {:8.2}", p.x, p.y, p.z)).collect();
            outln!("{:<4} {}", i + 1, cells.join("  "))?;
        }
        Ok(())
    }
}

/// ` HAND.json` for messages about a `--hand` profile, or ` (the defaults)`.
fn profile_origin(hand: Option<&Path>) -> String {
    match hand {
        Some(p) => format!(" {}", p.display()),
        None => " (the defaults)".into(),
    }
}

#[derive(Args)]
pub struct IkArgs {
    /// index, middle, ring or pinky (Sec. 4.3); also thumb, resolved nearest a reference.
    #[arg(long)]
    pub finger: String,
    /// Target tip point X,Y,Z in the base frame (mm); negative values work.
    #[arg(long, allow_hyphen_values = true)]
    pub tip: String,
    /// Hand profile (default: the defaults).
    #[arg(long)]
    pub hand: Option<PathBuf>,
    /// Abduction to keep when the tip is straight above or below the knuckle (rad).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub last_abd: f64,
    /// Refuse solutions outside the biological joint ranges instead of warning.
    #[arg(long)]
    pub strict_limits: bool,
    /// Print one JSON document.
    #[arg(long)]
    pub json: bool,
}

fn parse_point(s: &str) -> Result<nalgebra::Point3<f64>> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        bail!("--tip: expected X,Y,Z (three numbers separated by commas), got `{s}`");
    }
    let mut v = [0.0; 3];
    for (i, p) in parts.iter().enumerate() {
        v[i] = p
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .with_context(|| format!("--tip: `{p}` is not a finite number"))?;
    }
    Ok(nalgebra::Point3::new(v[0], v[1], v[2]))
}

pub fn ik(a: IkArgs) -> Result<()> {
    let finger: Finger = a.finger.parse().map_err(|e: String| anyhow::anyhow!("--finger: {e}"))?;
    let tip = parse_point(&a.tip)?;
    let model = HandModel::new(load_profile(a.hand.as_deref())?);
    if finger == Finger::Thumb {
        let mut data = HandData::new();
        let reference = joints_from_sensors(model.profile(), &Default::default()).thumb;
        let s = thumb_ik(&model, &tip, &reference, &ThumbIkOptions::default(), &mut data)?;
        let j = s.joints;
        if ![j.tr, j.abd, j.mctwist, j.mpj, j.ij].iter().all(|v| v.is_finite()) {
            bail!(not_finite(finger, a.hand.as_deref()));
        }
        if a.json {
            return print_json(&json!({"tr": j.tr, "abd": j.abd, "mctwist": j.mctwist, "mpj": j.mpj, "ij": j.ij}));
        }
        outln!(
            "thumb: tr {:.6}  abd {:.6}  mctwist {:.6}  mpj {:.6}  ij {:.6} rad",
            j.tr,
            j.abd,
            j.mctwist,
            j.mpj,
            j.ij
        )?;
        return Ok(());
    }
    let s = finger_ik(&model, finger, &tip, a.last_abd)?;
    let j = s.joints;
    if ![j.abd, j.mpj, j.pij, j.dij].iter().all(|v| v.is_finite()) {
        bail!(not_finite(finger, a.hand.as_deref()));
    }
    let bad = FingerLimits::default().violations(&j);
    if !bad.is_empty() {
        let msg = format!("the {finger} solution is outside the biological range of: {}", bad.join(", "));
        if a.strict_limits {
            bail!(msg);
        }
        errln!("warning: {msg}");
    }
    if a.json {
        print_json(&json!({"abd": j.abd, "mpj": j.mpj, "pij": j.pij, "dij": j.dij}))
    } else {
        outln!(
            "{finger}: abd {:.6}  mpj {:.6}  pij {:.6}  dij {:.6} rad{}",
            j.abd,
            j.mpj,
            j.pij,
            j.dij,
            if s.degenerate { "  (abduction indeterminate: kept --last-abd)" } else { "" }
        )?;
        Ok(())
    }
}

fn not_finite(finger: Finger, hand: Option<&Path>) -> String {
    format!(
        "the {finger} solution is not finite under the profile{} (its lengths overflow the computation)",
        profile_origin(hand)
    )
}

#[derive(Subcommand)]
pub enum HandCommand {
    /// Show a profile: every parameter, its default, its well radius ρ and how far it
    /// sits from the default in units of ρ, and the fingertips at a reference pose.
    Show {
        /// Profile (default: the defaults).
        hand: Option<PathBuf>,
        /// Print the complete, normalised profile as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Write the default profile, a starting point for calibration.
    Init {
        #[arg(long)]
        out: PathBuf,
    },
}

pub fn hand(c: HandCommand) -> Result<()> {
    match c {
        HandCommand::Show { hand, json } => {
            let p = load_profile(hand.as_deref())?;
            if json {
                let v: Value = serde_json::from_str(&p.to_json_string())?;
                return print_json(&v);
            }
            let d = HandProfile::default();
            outln!("{:<24} {:>12} {:>12} {:>8} {:>10}", "parameter", "value", "default", "rho", "dev/rho")?;
            for id in ParamId::all() {
                if id.is_definitional() {
                    continue;
                }
                let (v, dv) = (p.param(id), d.param(id));
                let dev = (v - dv) / id.rho();
                let flag = if dev.abs() >= 1.0 { "  *" } else { "" };
                outln!("{:<24} {:>12.5} {:>12.5} {:>8.2} {:>+10.3}{flag}", id.field(), v, dv, id.rho(), dev)?;
            }
            let model = HandModel::new(p);
            let mut data = HandData::new();
            forward_kinematics_record(&model, &mut data, &Default::default());
            outln!("\nfingertips with all sensors at 0 (not a rest posture; raw sensors have no natural zero):")?;
            for f in Finger::ALL {
                let t = data.tip(f);
                outln!("  {:<7} ({:8.2}, {:8.2}, {:8.2}) mm", f.name(), t.x, t.y, t.z)?;
            }
            Ok(())
        }
        HandCommand::Init { out } => {
            HandProfile::default().write(&out)?;
            errln!("wrote the default profile to {}", out.display());
            Ok(())
        }
    }
}
