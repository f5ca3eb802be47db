//! `waldo export`: a robot program as an MCAP recording for ROS 2.

use std::path::PathBuf;

use anyhow::{anyhow, Context, Result};
use clap::Args;
use serde_json::json;
use waldo_export::write_program_mcap;
use waldo_plan::hand::ShippedHand;
use waldo_plan::Program;

use crate::cmd::plan::load_robot;
use crate::output::print_json;

#[derive(Args)]
pub struct ExportArgs {
    /// The robot program (`waldo-program/1`).
    pub program: PathBuf,
    /// Write an MCAP file (ROS 2 profile: /joint_trajectory, /joint_states and
    /// /grasp_events, CDR).
    #[arg(long, value_name = "OUT.mcap")]
    pub mcap: PathBuf,
    /// The robot the program is checked against: a shipped robot's name (`dexter`,
    /// `explorer`, `allegro`, `leap`, `shadow` or a shipped hand's URDF name) or a
    /// description file (default: the program's own `robot`).
    #[arg(long)]
    pub robot: Option<String>,
    /// Check the program against a robot hand described by this URDF file (its movable
    /// joints and their limits, exactly) instead of `--robot`.
    #[arg(long, value_name = "HAND.urdf", conflicts_with = "robot")]
    pub urdf: Option<PathBuf>,
    /// Print one JSON document.
    #[arg(long)]
    pub json: bool,
}

/// The program's own `robot` field, read loosely (the full check follows).
fn robot_named_in(path: &std::path::Path) -> Result<String> {
    let text = waldo_io::read_text(path)?;
    let v: serde_json::Value =
        serde_json::from_str(waldo_io::strip_bom(&text)).map_err(|e| waldo_io::FileError::json(path, &text, &e))?;
    v.get("robot")
        .and_then(|r| r.as_str())
        .map(str::to_string)
        .ok_or_else(|| anyhow!("{}: field `robot`: missing (the program names its robot)", path.display()))
}

/// The program read and checked against its robot: a URDF hand (`--urdf`, or a
/// shipped hand by name) or a planar one.
fn read_checked(a: &ExportArgs) -> Result<Program> {
    if let Some(path) = &a.urdf {
        let model = waldo_robot::read_urdf(path)?;
        return Ok(Program::read_urdf(&a.program, &model)?);
    }
    let spec = match &a.robot {
        Some(r) => r.clone(),
        None => robot_named_in(&a.program)?,
    };
    if let Some(h) = ShippedHand::find(&spec) {
        return Ok(Program::read_urdf(&a.program, &h.hand()?.model)?);
    }
    let robot = match &a.robot {
        Some(r) => load_robot(r)?,
        None => load_robot(&spec).with_context(|| {
            format!(
                "{}: the program's robot `{spec}` is not a shipped robot; give its description with --robot or --urdf",
                a.program.display()
            )
        })?,
    };
    Ok(Program::read(&a.program, &robot)?)
}

pub fn run(a: ExportArgs) -> Result<()> {
    let prog = read_checked(&a)?;
    let s = write_program_mcap(&a.mcap, &prog.joint_program()).map_err(|e| match e {
        waldo_export::ExportError::File(f) => anyhow!(f),
        other => anyhow!("{}: {other}", a.program.display()),
    })?;
    if a.json {
        return print_json(&json!({
            "mcap": a.mcap.display().to_string(),
            "robot": prog.robot,
            "joints": prog.joints,
            "joint_states": s.joint_states,
            "events": s.events,
            "duration_s": prog.samples.last().map(|l| l.t).unwrap_or(0.0),
            "bytes": s.bytes,
        }));
    }
    outln!(
        "{}: {} samples of {} joints ({}), {:.2} s, and {} grasp and release events, as /joint_trajectory, /joint_states and /grasp_events ({} bytes)",
        a.mcap.display(),
        s.joint_states,
        prog.joints.len(),
        prog.robot,
        prog.samples.last().map(|l| l.t).unwrap_or(0.0),
        s.events,
        s.bytes
    )?;
    Ok(())
}
