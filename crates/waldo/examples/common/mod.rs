//! What the wearer examples share: the hand calibrated as `waldo demo` does it, and one
//! demonstration tracked against its truth.

use std::path::Path;

use waldo_calib::{calibrate, CalibOptions};
use waldo_hand::{GloveRecording, HandProfile};
use waldo_scene::{Scene, Trajectory};
use waldo_track::metrics::{compare, TrackingErrors};
use waldo_track::run::track_rows;
use waldo_track::{TrackModel, TrackOptions};

/// The profile calibrated from a set's pinches and rods (the rods fit the held length).
pub fn calibrated(dir: &Path) -> HandProfile {
    let mut rows = GloveRecording::read(&dir.join("calibration.csv")).unwrap().rows;
    rows.extend(GloveRecording::read(&dir.join("separation.csv")).unwrap().rows);
    calibrate(&rows, &HandProfile::default(), &CalibOptions { rods_scale: true, ..Default::default() }).unwrap().profile
}

/// Demonstration `name` of the set in `dir` tracked under `profile`: its errors against
/// the truth, and the steps in which a finger slid.
pub fn track(dir: &Path, name: &str, profile: &HandProfile, options: TrackOptions) -> (TrackingErrors, u64) {
    let scene = Scene::read(&dir.join(format!("demo_{name}_scene.json"))).unwrap();
    let rec = GloveRecording::read(&dir.join(format!("demo_{name}.csv"))).unwrap();
    let truth = Trajectory::read(&dir.join(format!("demo_{name}_truth.csv"))).unwrap();
    let run = track_rows(&TrackModel::new(scene, *profile, options), &rec.rows).unwrap();
    let est: Vec<_> = run.trajectory.rows.iter().map(|r| r.pose).collect();
    let tru: Vec<_> = truth.rows.iter().map(|r| r.pose).collect();
    (compare(&est, &tru), run.stats.slides)
}
