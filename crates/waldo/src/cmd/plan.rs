//! `waldo plan` and `waldo execute`: a demonstration → a robot program → its simulated run.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::json;
use waldo_hand::GloveRecording;
use waldo_plan::hand::{
    execute_hand, plan_hand, report as hand_report, GaitCause, HandDemonstration, HandExecuteOptions, HandExecution,
    HandPlan, HandPlanOptions, HandReport, RobotHand, ShippedHand,
};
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
    /// Robot: `dexter`, `explorer`, a description file, or a multi-fingered hand that
    /// ships with waldo (`allegro`, `leap`, `shadow`).
    #[arg(long, default_value = "dexter")]
    pub robot: String,
    #[command(flatten)]
    pub urdf: UrdfHandArgs,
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
    /// A robot hand's program also run on the rapier physics engine (a 50 g object,
    /// sprung fingertips, 1 ms steps): drops, slips and the object's motion against the
    /// plan. Needs waldo built with `--features rapier`.
    #[arg(long)]
    pub rapier: bool,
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

/// A multi-fingered hand described by URDF, for `plan`, `demo` and `export`.
#[derive(Args, Clone, Default)]
pub struct UrdfHandArgs {
    /// A robot hand described by a URDF file (instead of `--robot`).
    #[arg(long, value_name = "HAND.urdf")]
    pub urdf: Option<PathBuf>,
    /// With `--urdf`: the fingertip links, thumb first (default: a shipped hand's, when
    /// the URDF's robot name is one's).
    #[arg(long, value_delimiter = ',', value_name = "LINK")]
    pub tips: Vec<String>,
    /// With `--urdf`: the fingertip spheres' radius (mm; default: a shipped hand's, else 10).
    #[arg(long, value_name = "MM")]
    pub tip_radius: Option<f64>,
}

/// The multi-fingered hand that `--urdf` or `--robot` names, if either does.
pub fn load_hand(robot: &str, u: &UrdfHandArgs) -> Result<Option<RobotHand>> {
    if let Some(path) = &u.urdf {
        let model = waldo_robot::read_urdf(path)?;
        let shipped = ShippedHand::find(&model.name);
        let tips: Vec<String> = if !u.tips.is_empty() {
            u.tips.clone()
        } else if let Some(h) = shipped {
            h.tips.iter().map(|s| s.to_string()).collect()
        } else {
            bail!(
                "{}: --tips: name the fingertip links, thumb first (the URDF's robot `{}` is not a shipped hand)",
                path.display(),
                model.name
            )
        };
        let radius = u.tip_radius.or(shipped.map(|h| h.tip_radius_mm)).unwrap_or(10.0);
        return Ok(Some(RobotHand::new(model, &tips, radius).with_context(|| path.display().to_string())?));
    }
    if !u.tips.is_empty() || u.tip_radius.is_some() {
        bail!("--tips and --tip-radius go with --urdf");
    }
    match ShippedHand::find(robot) {
        Some(h) => Ok(Some(h.hand()?)),
        None => Ok(None),
    }
}

/// The demonstration for a multi-fingered hand from files: the human fingertips at the
/// recording's first record through the hand profile.
pub fn hand_demonstration_files(
    trajectory: &Path,
    scene: &Path,
    demo: &Path,
    hand: Option<&Path>,
) -> Result<HandDemonstration> {
    let traj = Trajectory::read(trajectory)?;
    let scene = Scene::read(scene)?;
    let rec = GloveRecording::read(demo)?;
    let Some(first) = rec.rows.first() else { bail!("{}: the recording has no rows", demo.display()) };
    let model = waldo_hand::HandModel::new(load_profile(hand)?);
    let mut data = waldo_hand::HandData::new();
    waldo_hand::forward_kinematics_record(&model, &mut data, &first.record);
    HandDemonstration::from_trajectory(&traj, &scene, &data.tips()).with_context(|| trajectory.display().to_string())
}

/// Plan for a multi-fingered hand, run the program on the tracker's object model (and,
/// with `rapier`, on the rapier physics engine), and report both.
pub fn plan_and_run_hand(
    demo: &HandDemonstration,
    hand: &RobotHand,
    squeeze: f64,
    rapier: bool,
) -> Result<(HandPlan, HandExecution, HandReport)> {
    if !(squeeze.is_finite() && squeeze > 0.0 && squeeze < hand.tip_radius) {
        bail!("--squeeze: {squeeze} mm is not between 0 and the fingertip radius {} mm", hand.tip_radius);
    }
    if rapier && !cfg!(feature = "rapier") {
        bail!("--rapier: this waldo was built without the rapier engine; build it with `cargo build --release --features rapier`");
    }
    let opts = HandPlanOptions { squeeze_mm: squeeze, ..HandPlanOptions::default() };
    let plan = plan_hand(demo, hand, &opts)?;
    let run = execute_hand(
        &plan.program,
        hand,
        &demo.shape,
        plan.motion.planned[0],
        &HandExecuteOptions { friction: demo.friction, stiffness: demo.stiffness },
    )?;
    #[allow(unused_mut)]
    let mut r = hand_report(hand, &plan, &run);
    #[cfg(feature = "rapier")]
    if rapier {
        use waldo_plan::hand::dynamic::{dynamic_report, execute_hand_rapier, touching_at_start, HandDynamicOptions};
        let o = HandDynamicOptions::new(demo.friction, demo.stiffness);
        let at = touching_at_start(&plan);
        let d = execute_hand_rapier(&plan.program, hand, &demo.shape, plan.motion.planned[0], &at, &o)?;
        r.dynamic = Some(dynamic_report(&plan, &d, &o));
    }
    Ok((plan, run, r))
}

/// The view layer of a hand's run (`waldo view DIR` lays it over the hand playing its
/// program): per sample, the object where the run moved it (the hand's root frame, mm),
/// and while a finger gaits a label saying which and when.
pub fn hand_run_layer(hand: &RobotHand, plan: &HandPlan, run: &HandExecution) -> waldo_view::Session {
    let mut layer = waldo_view::Session::new(&format!("the {} hand's run", hand.name()));
    let times: Vec<f64> = plan.program.samples.iter().map(|s| s.t).collect();
    let at = |k: usize| times.get(k).copied().unwrap_or(f64::NAN);
    for (k, &t) in times.iter().enumerate() {
        let mut f = waldo_view::Frame::new(t);
        f.robot_object = run.poses.get(k).map(waldo_view::pose7);
        let swinging: Vec<String> = plan
            .motion
            .gaits
            .iter()
            .filter(|g| (g.lift..=g.pressed).contains(&k))
            .map(|g| {
                format!(
                    "{} gaits: lets go at {:.2} s, lands at {:.2} s",
                    hand.fingers[g.finger].name,
                    at(g.lift),
                    at(g.land)
                )
            })
            .collect();
        if !swinging.is_empty() {
            f.label = Some(swinging.join("; "));
        }
        layer.frames.push(f);
    }
    if let Some(t) = run.dropped_at {
        layer.header.sources.push(format!("the hand drops the object at t = {t:.2} s"));
    }
    layer
}

/// The text report of a multi-fingered plan and its run, each line after `indent`.
pub fn print_hand_report(r: &HandReport, indent: &str) -> Result<()> {
    let (p, run) = (&r.plan, &r.run);
    let vf: Vec<String> = p.virtual_fingers.iter().map(|v| format!("{} ← {}", v.finger, v.human.join("+"))).collect();
    match &p.added_for_gaits {
        Some(f) => outln!(
            "{indent}grasp by virtual fingers (Sec. 7.2.2): {}, and {f} added so that the others hold while one gaits",
            vf.join(", ")
        )?,
        None => outln!("{indent}grasp by virtual fingers (Sec. 7.2.2): {}", vf.join(", "))?,
    }
    outln!(
        "{indent}   Ferrari–Canny ε {:.4} (at the human contacts: {}); {} of {} candidates feasible; it carries {} of {} samples before a joint limit",
        p.epsilon,
        p.epsilon_initial.map_or("not feasible".to_string(), |e| format!("{e:.4}")),
        p.feasible,
        p.candidates,
        p.carried_samples,
        p.samples
    )?;
    if p.smoothing.window_s > 0.0 {
        outln!(
            "{indent}the tracked demonstration smoothed over {} s before planning: it moved {:.3} mm, {:.4} rad RMS",
            p.smoothing.window_s,
            p.smoothing.rms_mm,
            p.smoothing.rms_rad
        )?;
    }
    if p.deviating_samples == 0 {
        outln!("{indent}motion: every finger follows the demonstration ({} samples, rolling fingertips)", p.samples)?;
    } else {
        outln!(
            "{indent}motion: {} samples deviate from t = {:.2} s, RMS {:.2} mm, {:.4} rad (max {:.2} mm, {:.4} rad)",
            p.deviating_samples,
            p.deviation_first_t.unwrap_or(0.0),
            p.deviation_rms_mm,
            p.deviation_rms_rad,
            p.deviation_max_mm,
            p.deviation_max_rad
        )?;
        for d in &p.deviations {
            outln!("{indent}   {} cannot follow from t = {:.2} s ({} samples)", d.finger, d.from_t, d.samples)?;
        }
    }
    if let Some(c) = &p.closest_tips {
        let overlap = if c.gap_mm < 0.0 {
            " (the spheres overlap: fingertips are kept apart where the grasp is chosen, where a finger lands and where a finger rests, not along the rolling)"
        } else {
            ""
        };
        outln!(
            "{indent}closest fingertips over the motion: {} and {}, {:.1} mm beyond touching at t = {:.2} s{overlap}",
            c.fingers[0],
            c.fingers[1],
            c.gap_mm,
            c.t
        )?;
    }
    for g in &p.gaits {
        let what = match g.cause {
            GaitCause::Demonstrated => "as the demonstration regrasps",
            GaitCause::Limit => "before a joint limit",
            GaitCause::Join => "joining so that the others hold while one lifts",
        };
        let moved = g.moved_mm.map_or("from free space".to_string(), |m| format!("its contact moved {m:.1} mm"));
        outln!(
            "{indent}gait (Sec. 7.2.1): {} {what}: {:.2} → {:.2} s, {moved}; ε {:.4} while it swings, {:.4} after",
            g.finger,
            g.lift_t,
            g.land_t,
            g.holding_epsilon,
            g.landed_epsilon
        )?;
    }
    for k in &p.skipped_gaits {
        outln!("{indent}no gait of {} at t = {:.2} s: {}", k.finger, k.lift_t, k.reason)?;
    }
    match run.dropped_at {
        Some(t) => outln!("{indent}run: the object was DROPPED at t = {t:.2} s")?,
        None => outln!("{indent}run: the object was held through all {} samples", run.samples_run)?,
    }
    let (a, f) = (&run.against_demonstration, &run.against_demonstration_where_followed);
    outln!(
        "{indent}   object vs the demonstration: {:.4} mm, {:.5} rad RMS; where the hand follows ({} samples): {:.4} mm, {:.5} rad",
        a.rms_mm,
        a.rms_rad,
        f.samples,
        f.rms_mm,
        f.rms_rad
    )?;
    outln!(
        "{indent}   minimum Ferrari–Canny ε {:.4}; {} samples with a slide; fingertip forces up to {:.2} N",
        run.min_epsilon,
        run.slides,
        run.max_force_n
    )?;
    for (finger, t) in &run.lost {
        outln!("{indent}   {finger} lost contact at t = {t:.2} s")?;
    }
    if let Some(d) = &r.dynamic {
        match d.dropped_at {
            Some(t) => outln!(
                "{indent}rapier ({} kg object, {} ms steps): DROPPED at t = {t:.2} s",
                d.object_mass_kg,
                d.physics_step_ms
            )?,
            None => outln!(
                "{indent}rapier ({} kg object, {} ms steps): held through all {} samples",
                d.object_mass_kg,
                d.physics_step_ms,
                d.samples_run
            )?,
        }
        outln!(
            "{indent}   object vs the plan: {:.3} mm, {:.4} rad RMS; {} samples with a slip (fastest {:.1} mm/s); fingertip forces up to {:.2} N",
            d.against_plan.rms_mm,
            d.against_plan.rms_rad,
            d.slips,
            d.max_slip_mm_s,
            d.max_force_n
        )?;
        for (finger, t) in &d.lost {
            outln!("{indent}   {finger} lost contact at t = {t:.2} s")?;
        }
    }
    Ok(())
}

pub fn run_plan(a: PlanArgs) -> Result<()> {
    if let Some(hand) = load_hand(&a.robot, &a.urdf)? {
        let demo = hand_demonstration_files(&a.trajectory, &a.scene, &a.demo, a.hand.as_deref())?;
        let (plan, _, r) = plan_and_run_hand(&demo, &hand, a.squeeze, a.rapier)?;
        plan.program.write_urdf(&a.out, &hand.model)?;
        if a.json {
            return print_json(&json!(r));
        }
        outln!(
            "program for {} written to {} ({} samples of {} joints)",
            hand.name(),
            a.out.display(),
            plan.program.samples.len(),
            plan.program.joints.len()
        )?;
        return print_hand_report(&r, "");
    }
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
