//! # waldo-pipeline
//!
//! The steps from a glove recording to a robot program that the command line, the
//! Python package and batches share, so that each says the same thing the same way:
//!
//! - [`finite_tips`]: the five fingertips of one record, refused when a profile's
//!   lengths or gains overflow them (`waldo tips`);
//! - [`check_reach`] and [`track_options`]: what the tracker is given (`waldo track`);
//! - [`demonstration`], [`plan_summary`], [`execution_summary`]: the demonstration
//!   at the recording's first record and the figures of a plan and of its run
//!   (`waldo plan`, `waldo execute`);
//! - [`load_robot`]: a shipped robot by name, or a description file;
//! - [`batch`]: many recordings through calibrate → track → plan on every core, one
//!   outcome per item, a failure reported in its item without stopping the others
//!   (`waldo batch`, docs/commands.md).

pub mod batch;

use std::path::Path;

use nalgebra::Point3;
use serde_json::{json, Value};
use waldo_hand::{forward_kinematics_record, Finger, GloveRecord, HandData, HandModel, HandProfile};
use waldo_plan::{Demonstration, ExecutionRecord, Plan, PlanError, PlanOptions, Priority};
use waldo_robot::{RobotError, RobotModel};
use waldo_scene::{Scene, Trajectory, MAX_POSITION_MM};
use waldo_track::{TipFilter, TrackOptions};

/// The five fingertips (thumb first) of one record, or the first digit whose tip is not
/// a finite point (a profile whose lengths or gains overflow the computation).
pub fn finite_tips(model: &HandModel, data: &mut HandData, record: &GloveRecord) -> Result<[Point3<f64>; 5], Finger> {
    forward_kinematics_record(model, data, record);
    let t = data.tips();
    match Finger::ALL.into_iter().find(|f| !t[f.index()].coords.iter().all(|v| v.is_finite())) {
        Some(f) => Err(f),
        None => Ok(t),
    }
}

/// A digit's reach beyond what the tracker computes with.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the {finger}'s reach of {reach_mm:e} mm (its lengths and |base_z|) is beyond the {MAX_POSITION_MM:e} mm the tracker computes with")]
pub struct ReachError {
    pub finger: Finger,
    pub reach_mm: f64,
}

/// Every fingertip lies within its digit's reach of the base frame's origin (the sum
/// of its lengths plus its knuckle's |base_z|), whatever the glove reads. A profile
/// whose reach exceeds what a scene may hold ([`MAX_POSITION_MM`]) would overflow the
/// tracker's products of positions: refused with the digit named.
pub fn check_reach(profile: &HandProfile) -> Result<(), ReachError> {
    for f in Finger::ALL {
        let (lengths, base_z) = match f {
            Finger::Thumb => (profile.thumb.lengths, 0.0),
            _ => (profile.finger(f).lengths, profile.finger(f).base_z),
        };
        let reach = lengths.iter().sum::<f64>() + base_z.abs();
        if reach.is_nan() || reach > MAX_POSITION_MM {
            return Err(ReachError { finger: f, reach_mm: reach });
        }
    }
    Ok(())
}

/// The commanded-hand filter by name (`none`, `critical`, `zero-lag`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FilterKind {
    /// Raw glove records (the thesis).
    None,
    /// Critically damped second-order low-pass (lags a ramp by about 2τ).
    Critical,
    /// Brown's double exponential smoothing: no lag on a ramp (the default).
    #[default]
    ZeroLag,
}

impl FilterKind {
    pub const NAMES: [&'static str; 3] = ["none", "critical", "zero-lag"];

    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "none" => Some(FilterKind::None),
            "critical" => Some(FilterKind::Critical),
            "zero-lag" => Some(FilterKind::ZeroLag),
            _ => None,
        }
    }
}

/// The tracker's settings as a person gives them (`waldo track`'s options).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackSettings {
    pub filter: FilterKind,
    /// The filter's time constant (ms; `None`: 50 for zero-lag, 10 for critical).
    pub filter_ms: Option<f64>,
    /// Pose-solve/rolling passes per record (1 = the thesis).
    pub roll_passes: usize,
    /// Subtract the first record's unbalanced spring displacements (`compensate`).
    pub compensate_offsets: bool,
    /// The still start's window (ms; 0: from the first record, the thesis).
    pub start_ms: f64,
}

impl Default for TrackSettings {
    fn default() -> Self {
        let o = TrackOptions::default();
        TrackSettings {
            filter: FilterKind::ZeroLag,
            filter_ms: None,
            roll_passes: o.roll_passes,
            compensate_offsets: o.compensate_offsets,
            start_ms: o.start_window_s * 1000.0,
        }
    }
}

/// Settings the tracker cannot run with, named by `waldo track`'s option.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct SettingsError(pub String);

/// The tracker's options from [`TrackSettings`], checked.
pub fn track_options(s: &TrackSettings) -> Result<TrackOptions, SettingsError> {
    let filter_ms = s.filter_ms.unwrap_or(if s.filter == FilterKind::Critical { 10.0 } else { 50.0 });
    if !(filter_ms.is_finite() && filter_ms > 0.0) {
        return Err(SettingsError(format!("--filter-ms must be a positive number of milliseconds, got {filter_ms}")));
    }
    if s.roll_passes == 0 {
        return Err(SettingsError("--roll-passes must be at least 1".into()));
    }
    if !(s.start_ms.is_finite() && s.start_ms >= 0.0) {
        return Err(SettingsError(format!(
            "--start-ms must be zero or a positive number of milliseconds, got {}",
            s.start_ms
        )));
    }
    let filter = match s.filter {
        FilterKind::None => TipFilter::None,
        FilterKind::Critical => TipFilter::Critical { tau_s: filter_ms / 1000.0 },
        FilterKind::ZeroLag => TipFilter::ZeroLag { tau_s: filter_ms / 1000.0 },
    };
    Ok(TrackOptions {
        filter,
        roll_passes: s.roll_passes,
        compensate_offsets: s.compensate_offsets,
        start_window_s: s.start_ms / 1000.0,
        ..TrackOptions::default()
    })
}

/// The planner's options, checked: the priority weights where the demonstration cannot
/// be followed (x, y in mm; rotation as arc length at the object's surface) and the
/// grip's squeeze (mm).
pub fn plan_options(priority: Priority, squeeze_mm: f64) -> Result<PlanOptions, SettingsError> {
    for v in [priority.x, priority.y, priority.rot] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(SettingsError(format!("--priority: `{v}` is not a non-negative number")));
        }
    }
    if !(squeeze_mm.is_finite() && squeeze_mm >= 0.0) {
        return Err(SettingsError("--squeeze: must be a non-negative number of mm".into()));
    }
    Ok(PlanOptions { priority, squeeze_mm, start: None })
}

/// A shipped robot by name (`dexter`, `explorer`), or a description file.
pub fn load_robot(spec: &str) -> Result<RobotModel, RobotError> {
    match RobotModel::builtin(spec) {
        Some(r) => Ok(r),
        None => RobotModel::read(Path::new(spec)),
    }
}

/// The demonstration of a tracked trajectory: the grasp is the hand's at the
/// recording's first record (Ch. 7).
pub fn demonstration(
    trajectory: &Trajectory,
    scene: &Scene,
    profile: &HandProfile,
    first: &GloveRecord,
) -> Result<Demonstration, PlanError> {
    let model = HandModel::new(*profile);
    let mut data = HandData::new();
    forward_kinematics_record(&model, &mut data, first);
    Demonstration::from_trajectory(trajectory, scene, &data.tips())
}

/// The figures of a plan (`waldo plan --json`).
pub fn plan_summary(p: &Plan) -> Value {
    let d = &p.deviation;
    let m = &p.mapping;
    json!({
        "robot": p.program.robot,
        "samples": p.program.samples.len(),
        "events": p.program.events.len(),
        "plane_normal": [m.normal.x, m.normal.y, m.normal.z],
        "robot_x": [m.e1.x, m.e1.y, m.e1.z],
        "start": [m.start.x, m.start.y],
        "dropped": {"out_of_plane_rms_mm": m.out_of_plane_rms_mm, "off_axis_rotation_rms_rad": m.off_axis_rotation_rms_rad},
        "deviation": {
            "rms_mm": {"x": d.rms_x_mm, "y": d.rms_y_mm},
            "max_mm": {"x": d.max_x_mm, "y": d.max_y_mm},
            "rms_rad": d.rms_rot_rad,
            "max_rad": d.max_rot_rad,
            "frames": d.frames_deviating,
            "first_t": d.first_deviation_t,
        }
    })
}

/// The figures of a program's simulated run (`waldo execute --json`, without `out`).
pub fn execution_summary(record: &ExecutionRecord) -> Value {
    let run = &record.run;
    json!({
        "samples": run.poses.len(),
        "dropped_at": run.dropped_at,
        "slides": run.slides,
        "first_slide_t": run.first_slide_t,
        "max_force_n": run.max_force_n,
        "max_out_of_plane_mm": run.max_out_of_plane_mm,
        "vs_plan": record.against_plan,
        "vs_demonstration": record.against_demonstration,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tips_of_the_defaults_are_finite_and_an_overflowing_profile_names_its_digit() {
        let model = HandModel::new(HandProfile::default());
        let mut data = HandData::new();
        let t = finite_tips(&model, &mut data, &GloveRecord::default()).unwrap();
        forward_kinematics_record(&model, &mut data, &GloveRecord::default());
        assert_eq!(t, data.tips());
        let mut p = HandProfile::default();
        p.middle.lengths[1] = f64::MAX;
        p.middle.lengths[2] = f64::MAX;
        let model = HandModel::new(p);
        assert_eq!(finite_tips(&model, &mut data, &GloveRecord::default()), Err(Finger::Middle));
    }

    #[test]
    fn reach_beyond_the_scene_limit_is_refused_with_the_digit() {
        assert!(check_reach(&HandProfile::default()).is_ok());
        let mut p = HandProfile::default();
        p.ring.base_z = -2.0 * MAX_POSITION_MM;
        let e = check_reach(&p).unwrap_err();
        assert_eq!(e.finger, Finger::Ring);
        assert!(e.to_string().starts_with("the ring's reach of "), "{e}");
    }

    #[test]
    fn settings_are_checked_and_the_default_filter_constants_apply() {
        let o = track_options(&TrackSettings::default()).unwrap();
        assert_eq!(o.filter, TipFilter::ZeroLag { tau_s: 0.05 });
        assert_eq!(o.roll_passes, TrackOptions::default().roll_passes);
        let c = TrackSettings { filter: FilterKind::Critical, ..TrackSettings::default() };
        assert_eq!(track_options(&c).unwrap().filter, TipFilter::Critical { tau_s: 0.01 });
        let bad = TrackSettings { filter_ms: Some(-1.0), ..TrackSettings::default() };
        assert_eq!(track_options(&bad).unwrap_err().0, "--filter-ms must be a positive number of milliseconds, got -1");
        let bad = TrackSettings { roll_passes: 0, ..TrackSettings::default() };
        assert!(track_options(&bad).is_err());
        let bad = TrackSettings { start_ms: f64::NAN, ..TrackSettings::default() };
        assert!(track_options(&bad).is_err());
        for n in FilterKind::NAMES {
            assert!(FilterKind::parse(n).is_some());
        }
    }
}
