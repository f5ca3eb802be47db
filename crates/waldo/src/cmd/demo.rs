//! `waldo demo`: the whole path on the simulated glove wearer, as a new user runs it.
//!
//! A simulated person (a hidden true hand) calibrates the glove with thumb–finger
//! pinches, demonstrates the Sec. 6.4.2 manipulation of a 50 mm sphere, the tracker
//! infers the object motion, the planner turns it into a program for Dexter (or, with
//! `--robot allegro|leap|shadow` or `--urdf`, for a multi-fingered hand), and the
//! program runs in simulation. Every intermediate file lands in the output folder; the
//! report gives the figures the tests check.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::json;
use waldo_calib::{
    calibrate, calibrate_coupled, rezero, separation_test, CalibOptions, CouplingOptions, SeparationFile,
    SeparationSeries,
};
use waldo_glove::demo::DEMO_NAMES;
use waldo_glove::set::{rms, write_set, SetOptions, WearerKind};
use waldo_hand::{Finger, GloveRecording, HandProfile};
use waldo_io::{layout, DemoFile, DemoFolder, StagedDir};
use waldo_plan::{run_program, PlanOptions};
use waldo_robot::RobotModel;
use waldo_scene::compare;
use waldo_scene::{Scene, Trajectory};
use waldo_track::{TrackModel, TrackOptions};

use crate::cmd::plan::{
    hand_demonstration_files, hand_run_layer, load_hand, plan_and_run_hand, plan_files, print_hand_report,
};
use crate::output::print_json;
use waldo_plan::hand::ShippedHand;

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
    /// The simulated wearer: `realistic` (every imperfection of a person in a real
    /// glove), `ideal` (a glove that the calibration's linear model describes), or
    /// `noise-free`.
    #[arg(long, default_value = "realistic", value_parser = parse_wearer_arg)]
    pub wearer: WearerKind,
    /// Imperfections of the realistic wearer to switch off, e.g. `drift,reseat` (names:
    /// noise, quantisation, tr-saturation, soft-tips, coupling, nonlinearity,
    /// hysteresis, drift, reseat, tremor, squeeze-variation, dij-ratio, thumb-twist,
    /// pinky-abduction).
    #[arg(long, value_delimiter = ',', value_name = "NAME")]
    pub without: Vec<String>,
    /// Track with the calibrated profile as it is, without re-zeroing it from the flat
    /// hands for the demonstration's session.
    #[arg(long)]
    pub no_rezero: bool,
    /// Calibrate from the pinches alone (the thesis's method, Sec. 4.2.2.4), without the
    /// rods that give the hand its size.
    #[arg(long)]
    pub pinches_only: bool,
    /// Fit the glove's abduction–flexion coupling with the hand (as `waldo calibrate
    /// --coupling`): the profiles then carry a `coupling` block, which the linear sensor
    /// model of docs/hand.md does not have.
    #[arg(long, conflicts_with = "no_coupling")]
    pub coupling: bool,
    /// Calibrate with the linear sensor model alone (the default).
    #[arg(long)]
    pub no_coupling: bool,
    /// The robot the demonstration is programmed for: `dexter` (planar, two fingers), or
    /// a multi-fingered hand that ships with waldo (`allegro`, `leap`, `shadow`; their
    /// URDFs are built into waldo from the repository's `fixtures/robots`).
    #[arg(long, default_value = "dexter")]
    pub robot: String,
    #[command(flatten)]
    pub urdf: crate::cmd::plan::UrdfHandArgs,
    /// Print one JSON document (the report) on stdout.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub live: crate::cmd::view::LiveViewArgs,
}

pub(crate) fn parse_wearer_arg(s: &str) -> Result<WearerKind, String> {
    WearerKind::from_name(s)
}

/// The set options of a demo run: the wearer, with `without`'s imperfections off.
pub fn wearer_options(seed: u64, wearer: WearerKind, without: &[String]) -> Result<SetOptions> {
    wearer.options_without(seed, without).map_err(|e| anyhow::anyhow!("--without: {e}"))
}

/// The figures of one run of the demo.
#[derive(Debug, Clone, serde::Serialize)]
pub struct DemoReport {
    pub out: String,
    pub seed: u64,
    /// The simulated wearer and the imperfections switched on.
    pub wearer: String,
    pub imperfections: Vec<String>,
    /// The true hand's own closure of the pinches (the data's noise floor), mm RMS.
    pub calibration_truth_rms_mm: f64,
    /// The calibrated profile's closure of the pinches, mm RMS, overall and per pair.
    pub calibration_rms_mm: f64,
    pub calibration_pairs: Vec<(String, f64)>,
    pub calibration_iterations: usize,
    /// The glove coupling fitted with the hand (by abduction sensor, docs/hand.md),
    /// and the closure the linear model alone reached (mm RMS); only with `--coupling`.
    pub calibration_coupling: Option<[f64; 4]>,
    pub calibration_linear_rms_mm: Option<f64>,
    /// The two-fingered calibration of Sec. 4.2.1 (thumb–index pinches alone, no rods):
    /// its closure, and the true hand's closure of the same rows (mm RMS).
    pub calibration_two_finger_rms_mm: f64,
    pub calibration_two_finger_truth_rms_mm: f64,
    pub calibration_converged: bool,
    /// The rod test held out from the fit (a later session, re-zeroed unless
    /// `--no-rezero`): slope through the origin, RMS residual about it and RMS error (mm).
    pub separation_slope: Option<f64>,
    pub separation_residual_mm: f64,
    pub separation_error_mm: f64,
    /// The same under the true hand (the glove's own floor).
    pub separation_truth_slope: Option<f64>,
    pub separation_truth_error_mm: f64,
    /// The rods that were fitted, under the calibrated hand: not an evaluation.
    pub separation_fitted_slope: Option<f64>,
    /// The re-zero of the demonstration's session: the largest offset change (degrees).
    pub rezero_max_shift_deg: Option<f64>,
    /// Tracking against the true object motion.
    pub tracking_rms_mm: f64,
    pub tracking_rms_rad: f64,
    pub tracking_motion_rms_mm: f64,
    pub tracking_motion_rms_rad: f64,
    pub us_per_step: f64,
    /// Every demonstration's tracking, the chosen one among them.
    pub tracking: Vec<DemoTracking>,
    /// The robot programmed (`dexter`, or the URDF's robot name).
    pub robot: String,
    /// Planner: frames where the demonstration could not be followed, and the plane's drops.
    pub plan_frames_deviating: usize,
    /// (Dexter's: a planar robot's; `null` for a hand in space.)
    pub plan_out_of_plane_rms_mm: Option<f64>,
    /// The robot's object motion against the demonstration brought into its plane.
    pub robot_rms_mm: f64,
    pub robot_rms_rad: f64,
    pub robot_dropped_at: Option<f64>,
    /// Steps in which a robot fingertip slid, and the largest fingertip force (N).
    pub robot_slides: u64,
    pub robot_max_force_n: f64,
    /// For a multi-fingered hand: the plan and its run in full (grasp, ε, deviations,
    /// the object motion where the hand follows); `null` for Dexter.
    pub hand: Option<waldo_plan::hand::HandReport>,
    /// Wall time per stage (s).
    pub seconds: Vec<(String, f64)>,
    /// The plots written (SVG).
    pub plots: Vec<String>,
}

/// The tracking of one demonstration against its true object motion.
#[derive(Debug, Clone, serde::Serialize)]
pub struct DemoTracking {
    pub demonstration: String,
    /// Absolute (mm RMS over every frame, rad RMS).
    pub rms_mm: f64,
    pub rms_rad: f64,
    /// The motion from the start (the thesis's measure, Sec. 6.4.2).
    pub motion_rms_mm: f64,
    pub motion_rms_rad: f64,
    /// The motion from the start under the true hand profile, as the glove reads it.
    pub truth_motion_rms_mm: f64,
    pub truth_motion_rms_rad: f64,
}

/// How `waldo demo` runs.
#[derive(Debug, Clone)]
pub struct DemoSettings {
    /// The simulated wearer.
    pub set: SetOptions,
    /// Re-zero the calibrated hand for each recording of the later session.
    pub rezero: bool,
    /// Calibrate from the pinches alone (the thesis's method), without the rods.
    pub pinches_only: bool,
    /// Fit the glove's coupling with the hand.
    pub coupling: bool,
    /// The multi-fingered hand to program instead of Dexter.
    pub hand: Option<waldo_plan::hand::RobotHand>,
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

/// What the robot stage gives the report.
struct RobotOutcome {
    robot: String,
    frames_deviating: usize,
    out_of_plane_rms_mm: Option<f64>,
    rms_mm: f64,
    rms_rad: f64,
    dropped_at: Option<f64>,
    slides: u64,
    max_force_n: f64,
    hand: Option<waldo_plan::hand::HandReport>,
}

/// Run the whole path into `out`.
/// With `view`, the tracking stage is shown in the live view as it runs, paced at the
/// recording's time; the view is returned to keep serving.
pub fn run_demo(
    out: &Path,
    settings: &DemoSettings,
    demonstration: &str,
    view: Option<&crate::cmd::view::LiveViewArgs>,
) -> Result<(DemoReport, Option<crate::cmd::view::LiveTrack>)> {
    let set_opts = &settings.set;
    let seed = set_opts.seed;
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
    let mut st = Stages::new(if settings.hand.is_some() { 5 } else { 6 });

    st.begin("simulating the glove wearer");
    let set = write_set(&work, set_opts).context("simulating the wearer")?;
    st.end("simulate");

    st.begin("calibrating the hand from the pinches (Sec. 4.2.2.4)");
    // The pinches, and the rod test that gives the hand its scale (pinches alone fix it
    // only through the one length held, here at the defaults' 88 mm).
    let folder = DemoFolder::new(&work);
    let cal_rec = GloveRecording::read(&folder.file(layout::CALIBRATION))?;
    let sep = GloveRecording::read(&folder.file(layout::SEPARATION))?;
    let mut rows = cal_rec.rows.clone();
    if !settings.pinches_only {
        rows.extend(sep.rows.iter().copied());
    }
    let opts = CalibOptions { rods_scale: !settings.pinches_only, ..CalibOptions::default() };
    let (fit, coupling) = if settings.coupling {
        let (fit, c) = calibrate_coupled(&rows, &HandProfile::default(), &opts, &CouplingOptions::default())
            .context("calibrating")?;
        (fit, Some(c))
    } else {
        (calibrate(&rows, &HandProfile::default(), &opts).context("calibrating")?, None)
    };
    let hand_path = folder.file(layout::HAND);
    fit.profile.write(&hand_path)?;
    waldo_io::write_atomic(
        &folder.file(layout::CALIBRATION_REPORT),
        format!("{}\n", serde_json::to_string_pretty(&fit.report.to_json())?).as_bytes(),
    )?;
    // The two-fingered calibration of Sec. 4.2.1 (thumb and index pinches alone), for its
    // closure; and the true hand's closure of the same rows.
    let index_rows: Vec<_> = cal_rec.rows.iter().filter(|r| r.pair == Some(Finger::Index)).copied().collect();
    let two = calibrate(&index_rows, &HandProfile::default(), &CalibOptions::default())
        .context("the two-finger calibration")?;
    let truth_two = rms(waldo_hand::pair_distances(&set.profile, &index_rows).iter().map(|d| d.1));
    // The rods that were fitted, and the held-out rod test of the later session (the
    // evaluation), under the calibrated hand re-zeroed for that session, and the true one.
    let fitted = separation_test(&sep.rows, &fit.profile).context("the rod test of the calibrated hand")?;
    let reference = GloveRecording::read(&folder.file(layout::FLAT))?;
    let rezeroed = |flat: &Path, out: &Path| -> Result<(HandProfile, Option<f64>)> {
        if !settings.rezero {
            fit.profile.write(out)?;
            return Ok((fit.profile, None));
        }
        let now = GloveRecording::read(flat)?;
        let (p, r) = rezero(&fit.profile, &reference.rows, &now.rows)
            .with_context(|| format!("re-zeroing {} for {}", layout::HAND, flat.display()))?;
        p.write(out)?;
        Ok((p, Some(r.max_shift_deg)))
    };
    let (hold_hand, _) = rezeroed(&folder.file(layout::SEPARATION_HOLDOUT_FLAT), &folder.file(layout::HAND_HOLDOUT))?;
    let hold = GloveRecording::read(&folder.file(layout::SEPARATION_HOLDOUT))?;
    let separation = separation_test(&hold.rows, &hold_hand).context("the held-out rod test")?;
    let truth_separation = separation_test(&hold.rows, &set.profile).context("the rod test of the true hand")?;
    let mut report = SeparationFile::new(layout::SEPARATION_HOLDOUT);
    report.series.push(SeparationSeries {
        label: format!("calibrated, held-out session ({})", layout::HAND_HOLDOUT),
        hand: layout::HAND_HOLDOUT.into(),
        report: separation.clone(),
    });
    report.series.push(SeparationSeries {
        label: format!("true hand ({})", layout::TRUTH_HAND),
        hand: layout::TRUTH_HAND.into(),
        report: truth_separation.clone(),
    });
    report.write(&folder.file(layout::SEPARATION_REPORT))?;
    st.end("calibrate");

    st.begin("tracking the demonstrations (Ch. 6)");
    // Every demonstration under the calibrated hand re-zeroed for it, and under the true
    // hand (the glove's own floor); the chosen one also into the view layer and the live
    // view.
    let mut tracking = Vec::new();
    let mut live = None;
    let (mut errors, mut us_per_step, mut rezero_shift) = (None, 0.0, None);
    for name in DEMO_NAMES {
        let chosen = name == demonstration;
        let demo_csv = folder.demo(name, DemoFile::Glove);
        let scene = Scene::read(&folder.demo(name, DemoFile::Scene))?;
        let rec = GloveRecording::read(&demo_csv)?;
        let truth = Trajectory::read(&folder.demo(name, DemoFile::Truth))?;
        let tru: Vec<_> = truth.rows.iter().map(|r| r.pose).collect();
        if chosen {
            if let Some(v) = view {
                live = Some(crate::cmd::view::LiveTrack::start(v, &format!("waldo demo: {name}"), &scene)?);
            }
        }
        let (demo_hand, shift) = rezeroed(&folder.demo(name, DemoFile::Flat), &folder.demo(name, DemoFile::Hand))?;
        let model = TrackModel::new(scene.clone(), demo_hand, TrackOptions::default());
        // The virtual hand and the contact forces go into a layer file for `waldo view`.
        let mut layer = waldo_view::Session::new(&format!("virtual hand and contacts: {name}"));
        let mut scratch = waldo_hand::HandData::new();
        let run = waldo_track::run::track_rows_with(&model, &rec.rows, &mut |k, state, r| {
            if !chosen {
                return;
            }
            let t = rec.rows[k].t.unwrap_or(k as f64 / 100.0);
            layer.frames.push(crate::cmd::view::tracker_frame(&model, t, state, r, &mut scratch));
            if let Some(v) = live.as_mut() {
                v.push(&model, &rec.rows[k], k, state, r);
            }
        })
        .with_context(|| demo_csv.display().to_string())?;
        run.trajectory.write(&folder.demo(name, DemoFile::Tracked))?;
        let est: Vec<_> = run.trajectory.rows.iter().map(|r| r.pose).collect();
        let e = compare(&est, &tru);
        let floor = TrackModel::new(scene, set.profile, TrackOptions::default());
        let floor_run = waldo_track::run::track_rows(&floor, &rec.rows)
            .with_context(|| format!("{} under the true hand", demo_csv.display()))?;
        let est: Vec<_> = floor_run.trajectory.rows.iter().map(|r| r.pose).collect();
        let f = compare(&est, &tru);
        tracking.push(DemoTracking {
            demonstration: name.into(),
            rms_mm: e.rms_all_mm,
            rms_rad: e.rms_rad,
            motion_rms_mm: e.motion_rms_all_mm,
            motion_rms_rad: e.motion_rms_rad,
            truth_motion_rms_mm: f.motion_rms_all_mm,
            truth_motion_rms_rad: f.motion_rms_rad,
        });
        if chosen {
            layer.write(&folder.demo(name, DemoFile::Session))?;
            errors = Some(e);
            us_per_step = run.us_per_step;
            rezero_shift = shift;
        }
    }
    let errors = errors.expect("the chosen demonstration is one of DEMO_NAMES");
    let demo_csv = folder.demo(demonstration, DemoFile::Glove);
    let scene_path = folder.demo(demonstration, DemoFile::Scene);
    let tracked_path = folder.demo(demonstration, DemoFile::Tracked);
    st.end("track");

    let demo_hand_path = folder.demo(demonstration, DemoFile::Hand);
    let outcome = match &settings.hand {
        None => {
            st.begin("planning for Dexter (Ch. 7)");
            let robot = RobotModel::dexter();
            let plan = plan_files(
                &tracked_path,
                &scene_path,
                &demo_csv,
                Some(&demo_hand_path),
                &robot,
                &PlanOptions::default(),
            )?;
            let program_path = folder.demo(demonstration, DemoFile::Program);
            plan.program.write(&program_path, &robot)?;
            st.end("plan");
            st.begin("running the program in simulation");
            let exec = run_program(&plan.program, &robot).context("running the program")?;
            exec.write(&folder.demo(demonstration, DemoFile::Execution))?;
            st.end("execute");
            RobotOutcome {
                robot: robot.name.clone(),
                frames_deviating: plan.deviation.frames_deviating,
                out_of_plane_rms_mm: Some(plan.mapping.out_of_plane_rms_mm),
                rms_mm: exec.against_demonstration.rms_mm,
                rms_rad: exec.against_demonstration.rms_rad,
                dropped_at: exec.run.dropped_at,
                slides: exec.run.slides,
                max_force_n: exec.run.max_force_n,
                hand: None,
            }
        }
        Some(hand) => {
            // The multi-fingered planner: its program beside Dexter's name, so that the
            // folder's views of the planar program are not confused by it.
            st.begin("planning for the hand and running it (Ch. 7)");
            let demo = hand_demonstration_files(&tracked_path, &scene_path, &demo_csv, Some(&demo_hand_path))?;
            let (plan, run, r) = plan_and_run_hand(&demo, hand, PlanOptions::default().squeeze_mm, false)?;
            let name = ShippedHand::find(hand.name()).map_or(hand.name(), |h| h.name);
            let program_path = folder.file(&format!("demo_{demonstration}_{name}_program.json"));
            plan.program.write_urdf(&program_path, &hand.model)?;
            // The run, for the view: `demo_NAME_HAND_session.json`.
            hand_run_layer(hand, &plan, &run).write(&waldo_io::layout::session_beside(&program_path))?;
            st.end("plan");
            RobotOutcome {
                robot: hand.name().into(),
                frames_deviating: r.plan.deviating_samples,
                out_of_plane_rms_mm: None,
                rms_mm: r.run.against_demonstration.rms_mm,
                rms_rad: r.run.against_demonstration.rms_rad,
                dropped_at: r.run.dropped_at,
                slides: r.run.slides as u64,
                max_force_n: r.run.max_force_n,
                hand: Some(r),
            }
        }
    };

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
        wearer: set_opts.wearer_kind().name().into(),
        imperfections: set_opts.imperfections.on().into_iter().map(String::from).collect(),
        calibration_truth_rms_mm: set.calibration_truth_rms_mm,
        calibration_rms_mm: r.rms_mm,
        calibration_pairs: r.pairs.iter().map(|(name, p)| (name.clone(), p.rms_mm)).collect(),
        calibration_iterations: r.iterations,
        calibration_coupling: coupling.as_ref().map(|c| c.coupling.as_array()),
        calibration_linear_rms_mm: coupling.as_ref().map(|c| c.linear_rms_mm),
        calibration_two_finger_rms_mm: two.report.rms_mm,
        calibration_two_finger_truth_rms_mm: truth_two,
        calibration_converged: r.converged,
        separation_slope: separation.slope,
        separation_residual_mm: separation.rms_residual_mm,
        separation_error_mm: separation.rms_error_mm,
        separation_truth_slope: truth_separation.slope,
        separation_truth_error_mm: truth_separation.rms_error_mm,
        separation_fitted_slope: fitted.slope,
        rezero_max_shift_deg: rezero_shift,
        tracking_rms_mm: errors.rms_all_mm,
        tracking_rms_rad: errors.rms_rad,
        tracking_motion_rms_mm: errors.motion_rms_all_mm,
        tracking_motion_rms_rad: errors.motion_rms_rad,
        us_per_step,
        tracking,
        robot: outcome.robot,
        plan_frames_deviating: outcome.frames_deviating,
        plan_out_of_plane_rms_mm: outcome.out_of_plane_rms_mm,
        robot_rms_mm: outcome.rms_mm,
        robot_rms_rad: outcome.rms_rad,
        robot_dropped_at: outcome.dropped_at,
        robot_slides: outcome.slides,
        robot_max_force_n: outcome.max_force_n,
        hand: outcome.hand,
        seconds: st.times.clone(),
        plots: plots.iter().map(|p| p.display().to_string()).collect(),
    };
    Ok((report, live))
}

pub fn run(a: DemoArgs) -> Result<()> {
    let settings = DemoSettings {
        set: wearer_options(a.seed, a.wearer, &a.without)?,
        rezero: !a.no_rezero,
        pinches_only: a.pinches_only,
        coupling: a.coupling,
        hand: if a.robot == "dexter" && a.urdf.urdf.is_none() {
            None
        } else {
            Some(load_hand(&a.robot, &a.urdf)?.with_context(|| {
                format!(
                    "--robot: `{}` is neither dexter nor a shipped hand (allegro, leap, shadow); or give --urdf",
                    a.robot
                )
            })?)
        },
    };
    let (r, live) = run_demo(&a.out, &settings, &a.demonstration, a.live.view.then_some(&a.live))?;
    let printed = if a.json { print_json(&json!(r)) } else { print_report(&a, &r) };
    if let Some(v) = live {
        v.finish_and_wait();
    }
    printed
}

fn print_report(a: &DemoArgs, r: &DemoReport) -> Result<()> {
    outln!("waldo demo (seed {}, the {} wearer): every file is in {}", r.seed, r.wearer, r.out)?;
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
    if let (Some(c), Some(linear)) = (r.calibration_coupling, r.calibration_linear_rms_mm) {
        outln!(
            "   with the glove's abduction–flexion coupling fitted ({:.3}, {:.3}, {:.3}, {:.3}): {:.2} mm with the linear sensor model alone",
            c[0],
            c[1],
            c[2],
            c[3],
            linear
        )?;
    }
    outln!(
        "   two-finger calibration (thumb–index pinches alone, Sec. 4.2.1): {:.2} mm; the true hand's own: {:.2} mm",
        r.calibration_two_finger_rms_mm,
        r.calibration_two_finger_truth_rms_mm
    )?;
    if let Some(s) = r.separation_slope {
        outln!(
            "   held-out rod test (a later session{}): slope {s:.3}, residual {:.2} mm, error {:.2} mm RMS (Figure 4-2); the true hand's error {:.2} mm",
            if r.rezero_max_shift_deg.is_some() { ", re-zeroed" } else { "" },
            r.separation_residual_mm,
            r.separation_error_mm,
            r.separation_truth_error_mm
        )?;
    }
    outln!("2. tracking the {} demonstration (Ch. 6), {:.1} µs per step", a.demonstration, r.us_per_step)?;
    outln!(
        "   against the true object: {:.2} mm, {:.3} rad RMS; motion from the start: {:.2} mm, {:.3} rad RMS",
        r.tracking_rms_mm,
        r.tracking_rms_rad,
        r.tracking_motion_rms_mm,
        r.tracking_motion_rms_rad
    )?;
    let others: Vec<String> = r
        .tracking
        .iter()
        .filter(|t| t.demonstration != a.demonstration)
        .map(|t| format!("{} {:.2} mm, {:.3} rad", t.demonstration, t.motion_rms_mm, t.motion_rms_rad))
        .collect();
    outln!("   the other demonstrations, motion from the start: {}", others.join("; "))?;
    if let Some(h) = &r.hand {
        outln!("3. program for {} (Ch. 7), run on the tracker's object model", r.robot)?;
        print_hand_report(h, "   ")?;
        let times: Vec<String> = r.seconds.iter().map(|(s, t)| format!("{s} {t:.2} s")).collect();
        outln!("time: {}", times.join(", "))?;
        outln!("plots: {}", r.plots.join(", "))?;
        return Ok(());
    }
    outln!(
        "3. program for Dexter (Ch. 7): {} frames off the demonstration, {:.2} mm RMS out of its plane dropped",
        r.plan_frames_deviating,
        r.plan_out_of_plane_rms_mm.unwrap_or(0.0)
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
