//! `waldo plan` and `waldo execute`: a demonstration → a robot program → its simulated run.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::json;
use waldo_hand::GloveRecording;
use waldo_plan::{plan, run_program, Plan, PlanOptions, Priority, Program};
use waldo_robot::RobotModel;
use waldo_scene::{Scene, Trajectory};

use crate::cmd::hand::load_profile;
use crate::output::print_json;

/// A shipped robot by name, or a description file.
pub fn load_robot(spec: &str) -> Result<RobotModel> {
    Ok(waldo_pipeline::load_robot(spec)?)
}

/// `x=1,y=1,rot=10`: the per-axis priority weights.
pub fn parse_priority(s: &str) -> Result<Priority> {
    let mut p = Priority::default();
    for part in s.split(',').filter(|p| !p.trim().is_empty()) {
        let (k, v) = part.split_once('=').with_context(|| format!("--priority: `{part}` is not AXIS=WEIGHT"))?;
        let v: f64 = v
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite() && *v >= 0.0)
            .with_context(|| format!("--priority: `{v}` is not a non-negative number"))?;
        match k.trim() {
            "x" => p.x = v,
            "y" => p.y = v,
            "rot" | "theta" => p.rot = v,
            other => bail!("--priority: unknown axis `{other}` (x, y or rot)"),
        }
    }
    Ok(p)
}

#[derive(Args)]
pub struct PlanArgs {
    /// Object trajectory (CSV, from `waldo track`, or a true trajectory).
    pub trajectory: PathBuf,
    /// The scene the trajectory was made in.
    #[arg(long)]
    pub scene: PathBuf,
    /// The demonstration's glove recording (for the grasp at the first frame).
    #[arg(long)]
    pub demo: PathBuf,
    /// Hand profile of the demonstrator (default: the defaults).
    #[arg(long)]
    pub hand: Option<PathBuf>,
    /// Robot: `dexter`, `explorer`, or a description file.
    #[arg(long, default_value = "dexter")]
    pub robot: String,
    /// Output program (JSON).
    #[arg(long)]
    pub out: PathBuf,
    /// Priority weights where the demonstration cannot be followed: x=W,y=W,rot=W
    /// (x, y in mm; rotation as arc length at the object's surface).
    #[arg(long, default_value = "x=1,y=1,rot=1")]
    pub priority: String,
    /// Grip squeeze: commanded penetration per fingertip (mm).
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    pub squeeze: f64,
    /// Print one JSON document.
    #[arg(long)]
    pub json: bool,
}

/// Plan from files; shared with `waldo demo`.
pub fn plan_files(
    trajectory: &Path,
    scene: &Path,
    demo: &Path,
    hand: Option<&Path>,
    robot: &RobotModel,
    opts: &PlanOptions,
) -> Result<Plan> {
    let traj = Trajectory::read(trajectory)?;
    let scene = Scene::read(scene)?;
    let rec = GloveRecording::read(demo)?;
    let Some(first) = rec.rows.first() else { bail!("{}: the recording has no rows", demo.display()) };
    let d = waldo_pipeline::demonstration(&traj, &scene, &load_profile(hand)?, &first.record)
        .with_context(|| trajectory.display().to_string())?;
    Ok(plan(&d, robot, opts)?)
}

pub fn plan_json(p: &Plan) -> serde_json::Value {
    waldo_pipeline::plan_summary(p)
}

pub fn run_plan(a: PlanArgs) -> Result<()> {
    let robot = load_robot(&a.robot)?;
    let opts = waldo_pipeline::plan_options(parse_priority(&a.priority)?, a.squeeze)?;
    let p = plan_files(&a.trajectory, &a.scene, &a.demo, a.hand.as_deref(), &robot, &opts)?;
    p.program.write(&a.out, &robot)?;
    if a.json {
        return print_json(&plan_json(&p));
    }
    let d = &p.deviation;
    outln!(
        "program for {} written to {} ({} samples, {} events)",
        robot.name,
        a.out.display(),
        p.program.samples.len(),
        p.program.events.len()
    )?;
    outln!(
        "plane normal ({:.3}, {:.3}, {:.3}); dropped: {:.2} mm out of plane, {:.4} rad about other axes (RMS)",
        p.mapping.normal.x,
        p.mapping.normal.y,
        p.mapping.normal.z,
        p.mapping.out_of_plane_rms_mm,
        p.mapping.off_axis_rotation_rms_rad
    )?;
    if d.frames_deviating == 0 {
        outln!("the demonstration is followed exactly in the plane")?;
    } else {
        outln!(
            "deviates in {} frames from t = {:.2} s: RMS x {:.2} mm, y {:.2} mm, rotation {:.4} rad (max {:.2}, {:.2} mm, {:.4} rad)",
            d.frames_deviating, d.first_deviation_t.unwrap_or(0.0), d.rms_x_mm, d.rms_y_mm, d.rms_rot_rad, d.max_x_mm, d.max_y_mm, d.max_rot_rad
        )?;
    }
    Ok(())
}

#[derive(Args)]
pub struct ExecuteArgs {
    /// Robot program (JSON, from `waldo plan`).
    pub program: PathBuf,
    /// Robot: `dexter`, `explorer`, or a description file.
    #[arg(long, default_value = "dexter")]
    pub robot: String,
    /// Where to record the run (`waldo-execution/1` JSON; default: beside the program,
    /// `NAME_program.json` → `NAME_execution.json`).
    #[arg(long, value_name = "EXECUTION.json")]
    pub out: Option<PathBuf>,
    /// Print one JSON document.
    #[arg(long)]
    pub json: bool,
}

pub fn run_execute(a: ExecuteArgs) -> Result<()> {
    let robot = load_robot(&a.robot)?;
    let prog = Program::read(&a.program, &robot)?;
    let record = run_program(&prog, &robot).with_context(|| a.program.display().to_string())?;
    let out = a.out.clone().unwrap_or_else(|| waldo_io::layout::execution_beside(&a.program));
    record.write(&out)?;
    let (run, vs_plan, vs_demo) = (&record.run, &record.against_plan, &record.against_demonstration);
    if a.json {
        let mut v = waldo_pipeline::execution_summary(&record);
        v["out"] = json!(out.display().to_string());
        return print_json(&v);
    }
    match run.dropped_at {
        Some(t) => outln!("the robot lost the object at t = {t:.2} s: a human should take over here")?,
        None => outln!("the robot held the object through all {} samples", run.poses.len())?,
    }
    outln!(
        "object vs the plan: RMS {:.3} mm, {:.4} rad (max {:.3} mm, {:.4} rad)",
        vs_plan.rms_mm,
        vs_plan.rms_rad,
        vs_plan.max_mm,
        vs_plan.max_rad
    )?;
    outln!(
        "object vs the demonstration: RMS {:.3} mm, {:.4} rad (max {:.3} mm, {:.4} rad)",
        vs_demo.rms_mm,
        vs_demo.rms_rad,
        vs_demo.max_mm,
        vs_demo.max_rad
    )?;
    outln!("the run is recorded in {}", out.display())?;
    Ok(())
}
