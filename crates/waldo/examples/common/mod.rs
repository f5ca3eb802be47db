//! What the wearer examples share: the hand calibrated as `waldo demo` does it, and one
//! demonstration tracked against its truth.

use std::path::Path;

use waldo_calib::{calibrate, CalibOptions};
use waldo_hand::{GloveRecording, HandProfile};
use waldo_io::{layout, DemoFile, DemoFolder};
use waldo_scene::{compare, TrajectoryErrors};
use waldo_scene::{Scene, Trajectory};
use waldo_track::run::track_rows;
use waldo_track::{TrackModel, TrackOptions};

/// The profile calibrated from a set's pinches and rods (the rods fit the held length).
pub fn calibrated(dir: &Path) -> HandProfile {
    let mut rows = GloveRecording::read(&dir.join(layout::CALIBRATION)).unwrap().rows;
    rows.extend(GloveRecording::read(&dir.join(layout::SEPARATION)).unwrap().rows);
    calibrate(&rows, &HandProfile::default(), &CalibOptions { rods_scale: true, ..Default::default() }).unwrap().profile
}

/// Demonstration `name` of the set in `dir` tracked under `profile`: its errors against
/// the truth, and the steps in which a finger slid.
pub fn track(dir: &Path, name: &str, profile: &HandProfile, options: TrackOptions) -> (TrajectoryErrors, u64) {
    let folder = DemoFolder::new(dir);
    let scene = Scene::read(&folder.demo(name, DemoFile::Scene)).unwrap();
    let rec = GloveRecording::read(&folder.demo(name, DemoFile::Glove)).unwrap();
    let truth = Trajectory::read(&folder.demo(name, DemoFile::Truth)).unwrap();
    let run = track_rows(&TrackModel::new(scene, *profile, options), &rec.rows).unwrap();
    let est: Vec<_> = run.trajectory.rows.iter().map(|r| r.pose).collect();
    let tru: Vec<_> = truth.rows.iter().map(|r| r.pose).collect();
    (compare(&est, &tru), run.stats.slides)
}
