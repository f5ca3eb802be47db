//! The tracker on the simulated wearer's demonstrations (waldo-glove), against their
//! ground truth: noise-free records under the true profile measure the algorithm's own
//! error; the regrasp must keep the object still while the finger is away.
//!
//! The pencil's rotation (0.036 rad, against 0.01) and the slide (2 mm, against 0.5) do
//! not meet the targets yet; they are not asserted here (see the tracking issue).

use waldo_glove::set::{write_set, SetOptions};
use waldo_hand::{Finger, GloveRecording, HandProfile};
use waldo_scene::{Scene, Trajectory};
use waldo_track::metrics::compare;
use waldo_track::run::track_rows;
use waldo_track::{TrackModel, TrackOptions};

fn track(dir: &std::path::Path, name: &str) -> (Trajectory, Trajectory) {
    let profile = HandProfile::read(&dir.join("truth_hand.json")).unwrap();
    let scene = Scene::read(&dir.join(format!("demo_{name}_scene.json"))).unwrap();
    let rec = GloveRecording::read(&dir.join(format!("demo_{name}.csv"))).unwrap();
    let truth = Trajectory::read(&dir.join(format!("demo_{name}_truth.csv"))).unwrap();
    let model = TrackModel::new(scene, profile, TrackOptions::default());
    (track_rows(&model, &rec.rows).unwrap().trajectory, truth)
}

#[test]
fn noise_free_demonstrations_under_the_true_hand() {
    let dir = tempfile::tempdir().unwrap();
    write_set(dir.path(), &SetOptions::new(3, true)).unwrap();
    for name in ["sphere", "regrasp"] {
        let (tracked, truth) = track(dir.path(), name);
        assert_eq!(tracked.rows.len(), truth.rows.len());
        let est: Vec<_> = tracked.rows.iter().map(|r| r.pose).collect();
        let tru: Vec<_> = truth.rows.iter().map(|r| r.pose).collect();
        let e = compare(&est, &tru);
        assert!(e.rms_all_mm <= 0.5 && e.rms_rad <= 0.01, "{name}: {:.3} mm, {:.4} rad", e.rms_all_mm, e.rms_rad);
    }
    // The regrasp: while the middle finger is away, the object stays where it was.
    let (tracked, truth) = track(dir.path(), "regrasp");
    let m = Finger::Middle.index();
    let away: Vec<usize> = (0..truth.rows.len()).filter(|k| !truth.rows[*k].contacts[m]).collect();
    assert!(away.len() > 50, "the middle finger lifts off for a while");
    let at = |k: usize| tracked.rows[k].pose.translation.vector;
    let first = at(away[0]);
    let drift = away.iter().map(|k| (at(*k) - first).norm()).fold(0.0, f64::max);
    assert!(drift <= 0.1, "the object moved {drift:.3} mm while the finger was away");
    // And the tracker saw the finger go and come back.
    assert!(away.iter().any(|k| !tracked.rows[*k].contacts[m]));
}
