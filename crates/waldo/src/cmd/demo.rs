//! `waldo demo`: the whole path on the simulated glove wearer, as a new user runs it.
//!
//! A simulated person (a hidden true hand) calibrates the glove with thumb–finger
//! pinches, demonstrates the Sec. 6.4.2 manipulation of a 50 mm sphere, the tracker
//! infers the object motion, the planner turns it into a program for Dexter, and the
//! program runs in simulation. Every intermediate file lands in the output folder; the
//! report gives the figures the tests check.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::json;
use waldo_calib::{calibrate, separation_test, CalibOptions, SeparationFile, SeparationSeries};
use waldo_glove::demo::DEMO_NAMES;
use waldo_glove::set::{write_set, SetOptions};
use waldo_hand::{GloveRecording, HandProfile};
use waldo_io::{layout, DemoFile, DemoFolder, StagedDir};
use waldo_plan::{run_program, PlanOptions};
use waldo_robot::RobotModel;
use waldo_scene::compare;
use waldo_scene::{Scene, Trajectory};
use waldo_track::{TrackModel, TrackOptions};

use crate::cmd::plan::plan_files;
use crate::output::print_json;

#[derive(Args)]
pub struct DemoArgs {
    /// Folder for every intermediate file.
    #[arg(long, default_value = "waldo-demo")]
    pub out: PathBuf,
    /// Seed of the simulated wearer.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub seed: u64,
    /// Which demonstration to plan for the robot.
    #[arg(long, default_value = "sphere")]
    pub demonstration: String,
    /// Print one JSON document (the report) on stdout.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub live: crate::cmd::view::LiveViewArgs,
}

/// The figures of one run of the demo.
#[derive(Debug, Clone, serde::Serialize)]
pub struct DemoReport {
    pub out: String,
    pub seed: u64,
    /// The true hand's own closure of the pinches (the data's noise floor), mm RMS.
    pub calibration_truth_rms_mm: f64,
    /// The calibrated profile's closure of the pinches, mm RMS, overall and per pair.
    pub calibration_rms_mm: f64,
    pub calibration_pairs: Vec<(String, f64)>,
    pub calibration_iterations: usize,
    pub calibration_converged: bool,
    /// Rod test under the calibrated profile: slope through the origin.
    pub separation_slope: Option<f64>,
    /// Tracking against the true object motion.
    pub tracking_rms_mm: f64,
    pub tracking_rms_rad: f64,
    pub tracking_motion_rms_mm: f64,
    pub tracking_motion_rms_rad: f64,
    pub us_per_step: f64,
    /// Planner: frames where the demonstration could not be followed, and the plane's drops.
    pub plan_frames_deviating: usize,
    pub plan_out_of_plane_rms_mm: f64,
    /// The robot's object motion against the demonstration brought into its plane.
    pub robot_rms_mm: f64,
    pub robot_rms_rad: f64,
    pub robot_dropped_at: Option<f64>,
    /// Steps in which a robot fingertip slid, and the largest fingertip force (N).
    pub robot_slides: u64,
    pub robot_max_force_n: f64,
    /// Wall time per stage (s).
    pub seconds: Vec<(String, f64)>,
    /// The plots written (SVG).
    pub plots: Vec<String>,
}

struct Stages {
    bar: Option<indicatif::ProgressBar>,
    times: Vec<(String, f64)>,
    start: Instant,
}

impl Stages {
    fn new(n: u64) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(n);
            b.set_style(
                indicatif::ProgressStyle::with_template("{spinner} [{pos}/{len}] {msg}").expect("a valid template"),
            );
            b.enable_steady_tick(std::time::Duration::from_millis(100));
            b
        });
        Stages { bar, times: Vec::new(), start: Instant::now() }
    }
    fn begin(&mut self, what: &str) {
        if let Some(b) = &self.bar {
            b.set_message(what.to_string());
        }
        self.start = Instant::now();
    }
    fn end(&mut self, what: &str) {
        self.times.push((what.to_string(), self.start.elapsed().as_secs_f64()));
        if let Some(b) = &self.bar {
            b.inc(1);
        }
    }
    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// Run the whole path into `out`.
/// With `view`, the tracking stage is shown in the live view as it runs, paced at the
/// recording's time; the view is returned to keep serving.
pub fn run_demo(
    out: &Path,
    seed: u64,
    demonstration: &str,
    view: Option<&crate::cmd::view::LiveViewArgs>,
) -> Result<(DemoReport, Option<crate::cmd::view::LiveTrack>)> {
    if !DEMO_NAMES.contains(&demonstration) {
        bail!(
            "--demonstration: no demonstration `{demonstration}` (the simulated wearer's are {})",
            DEMO_NAMES.join(", ")
        );
    }
    // Every file goes to a staging folder beside `out`, moved into it only when the whole
    // path has run: a failed demo leaves nothing.
    let stage = StagedDir::new(out)?;
    let work = stage.path().to_path_buf();
    let mut st = Stages::new(6);

    st.begin("simulating the glove wearer");
    let set = write_set(&work, &SetOptions::new(seed, false)).context("simulating the wearer")?;
    st.end("simulate");

    st.begin("calibrating the hand from the pinches (Sec. 4.2.2.4)");
    // The pinches, and the rod test that gives the hand its scale (pinches alone fix it
    // only through the one length held, here at the defaults' 88 mm).
    let folder = DemoFolder::new(&work);
    let cal_rec = GloveRecording::read(&folder.file(layout::CALIBRATION))?;
    let sep = GloveRecording::read(&folder.file(layout::SEPARATION))?;
    let mut rows = cal_rec.rows.clone();
    rows.extend(sep.rows.iter().copied());
    let opts = CalibOptions { rods_scale: true, ..CalibOptions::default() };
    let fit = calibrate(&rows, &HandProfile::default(), &opts).context("calibrating")?;
    let hand_path = folder.file(layout::HAND);
    fit.profile.write(&hand_path)?;
    waldo_io::write_atomic(
        &folder.file(layout::CALIBRATION_REPORT),
        format!("{}\n", serde_json::to_string_pretty(&fit.report.to_json())?).as_bytes(),
    )?;
    // The rod test under the calibrated hand and under the true one, for the plots.
    let separation = separation_test(&sep.rows, &fit.profile).context("the rod test of the calibrated hand")?;
    let truth_separation = separation_test(&sep.rows, &set.profile).context("the rod test of the true hand")?;
    let mut report = SeparationFile::new(layout::SEPARATION);
    report.series.push(SeparationSeries {
        label: format!("calibrated ({})", layout::HAND),
        hand: layout::HAND.into(),
        report: separation.clone(),
    });
    report.series.push(SeparationSeries {
        label: format!("true hand ({})", layout::TRUTH_HAND),
        hand: layout::TRUTH_HAND.into(),
        report: truth_separation,
    });
    report.write(&folder.file(layout::SEPARATION_REPORT))?;
    st.end("calibrate");

    st.begin("tracking the demonstration (Ch. 6)");
    let demo_csv = folder.demo(demonstration, DemoFile::Glove);
    let scene_path = folder.demo(demonstration, DemoFile::Scene);
    let truth_path = folder.demo(demonstration, DemoFile::Truth);
    let scene = Scene::read(&scene_path)?;
    let rec = GloveRecording::read(&demo_csv)?;
    let mut live = match view {
        Some(v) => Some(crate::cmd::view::LiveTrack::start(v, &format!("waldo demo: {demonstration}"), &scene)?),
        None => None,
    };
    let model = TrackModel::new(scene, fit.profile, TrackOptions::default());
    // The virtual hand and the contact forces go into a layer file for `waldo view`.
    let mut layer = waldo_view::Session::new(&format!("virtual hand and contacts: {demonstration}"));
    let mut scratch = waldo_hand::HandData::new();
    let run = waldo_track::run::track_rows_with(&model, &rec.rows, &mut |k, state, r| {
        let t = rec.rows[k].t.unwrap_or(k as f64 / 100.0);
        layer.frames.push(crate::cmd::view::tracker_frame(&model, t, state, r, &mut scratch));
        if let Some(v) = live.as_mut() {
            v.push(&model, &rec.rows[k], k, state, r);
        }
    })
    .with_context(|| demo_csv.display().to_string())?;
    layer.write(&folder.demo(demonstration, DemoFile::Session))?;
    let tracked_path = folder.demo(demonstration, DemoFile::Tracked);
    run.trajectory.write(&tracked_path)?;
    let truth = Trajectory::read(&truth_path)?;
    let est: Vec<_> = run.trajectory.rows.iter().map(|r| r.pose).collect();
    let tru: Vec<_> = truth.rows.iter().map(|r| r.pose).collect();
    let errors = compare(&est, &tru);
    st.end("track");

    st.begin("planning for Dexter (Ch. 7)");
    let robot = RobotModel::dexter();
    let plan = plan_files(&tracked_path, &scene_path, &demo_csv, Some(&hand_path), &robot, &PlanOptions::default())?;
    let program_path = folder.demo(demonstration, DemoFile::Program);
    plan.program.write(&program_path, &robot)?;
    st.end("plan");

    st.begin("running the program in simulation");
    let exec = run_program(&plan.program, &robot).context("running the program")?;
    exec.write(&folder.demo(demonstration, DemoFile::Execution))?;
    st.end("execute");

    st.begin("drawing the plots");
    let opts = waldo_view::FolderOptions { demo: Some(demonstration.to_string()), ..Default::default() };
    let plots = waldo_view::plots::write_folder_plots(&work, &opts, &folder.plots()).context("plots")?;
    let plots: Vec<PathBuf> = plots.iter().map(|p| stage.final_path(p)).collect();
    stage.commit()?;
    st.end("plots");
    st.finish();

    let r = &fit.report;
    let report = DemoReport {
        out: out.display().to_string(),
        seed,
        calibration_truth_rms_mm: set.calibration_truth_rms_mm,
        calibration_rms_mm: r.rms_mm,
        calibration_pairs: r.pairs.iter().map(|(name, p)| (name.clone(), p.rms_mm)).collect(),
        calibration_iterations: r.iterations,
        calibration_converged: r.converged,
        separation_slope: separation.slope,
        tracking_rms_mm: errors.rms_all_mm,
        tracking_rms_rad: errors.rms_rad,
        tracking_motion_rms_mm: errors.motion_rms_all_mm,
        tracking_motion_rms_rad: errors.motion_rms_rad,
        us_per_step: run.us_per_step,
        plan_frames_deviating: plan.deviation.frames_deviating,
        plan_out_of_plane_rms_mm: plan.mapping.out_of_plane_rms_mm,
        robot_rms_mm: exec.against_demonstration.rms_mm,
        robot_rms_rad: exec.against_demonstration.rms_rad,
        robot_dropped_at: exec.run.dropped_at,
        robot_slides: exec.run.slides,
        robot_max_force_n: exec.run.max_force_n,
        seconds: st.times.clone(),
        plots: plots.iter().map(|p| p.display().to_string()).collect(),
    };
    Ok((report, live))
}

pub fn run(a: DemoArgs) -> Result<()> {
    let (r, live) = run_demo(&a.out, a.seed, &a.demonstration, a.live.view.then_some(&a.live))?;
    let printed = if a.json { print_json(&json!(r)) } else { print_report(&a, &r) };
    if let Some(v) = live {
        v.finish_and_wait();
    }
    printed
}

fn print_report(a: &DemoArgs, r: &DemoReport) -> Result<()> {
    outln!("waldo demo (seed {}): every file is in {}", r.seed, r.out)?;
    outln!()?;
    outln!("1. calibration (thumb against index, middle, ring; Sec. 4.2.2.4)")?;
    let pairs: Vec<String> = r.calibration_pairs.iter().map(|(p, v)| format!("{p} {v:.2}")).collect();
    outln!(
        "   RMS tip closure {:.2} mm ({}), {} iterations{}; the true hand's own: {:.2} mm",
        r.calibration_rms_mm,
        pairs.join(", "),
        r.calibration_iterations,
        if r.calibration_converged { "" } else { ", NOT converged" },
        r.calibration_truth_rms_mm
    )?;
    if let Some(s) = r.separation_slope {
        outln!("   rod test: computed/known separation slope {s:.3} (Figure 4-2)")?;
    }
    outln!("2. tracking the {} demonstration (Ch. 6), {:.1} µs per step", a.demonstration, r.us_per_step)?;
    outln!(
        "   against the true object: {:.2} mm, {:.3} rad RMS; motion from the start: {:.2} mm, {:.3} rad RMS",
        r.tracking_rms_mm,
        r.tracking_rms_rad,
        r.tracking_motion_rms_mm,
        r.tracking_motion_rms_rad
    )?;
    outln!(
        "3. program for Dexter (Ch. 7): {} frames off the demonstration, {:.2} mm RMS out of its plane dropped",
        r.plan_frames_deviating,
        r.plan_out_of_plane_rms_mm
    )?;
    match r.robot_dropped_at {
        Some(t) => outln!("4. the robot DROPPED the object at t = {t:.2} s")?,
        None => outln!(
            "4. the robot reproduces the demonstration to {:.2} mm, {:.3} rad RMS on the tracker's object model; {} slides, fingertip forces up to {:.2} N",
            r.robot_rms_mm, r.robot_rms_rad, r.robot_slides, r.robot_max_force_n
        )?,
    }
    let times: Vec<String> = r.seconds.iter().map(|(s, t)| format!("{s} {t:.2} s")).collect();
    outln!("time: {}", times.join(", "))?;
    outln!("plots: {}", r.plots.join(", "))?;
    outln!("see it: waldo view {}", r.out)?;
    Ok(())
}
