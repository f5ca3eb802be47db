//! The tracker on the simulated wearer's demonstrations (waldo-glove), against their
//! ground truth: noise-free records under the true profile measure the algorithm's own
//! error, every demonstration to 0.5 mm and 0.01 rad RMS, unfiltered and with the default
//! (zero-lag) filter alike: the filter is there for glove noise, and has no lag to add on
//! noise-free records (the critical filter's 2τ = 20 ms cost 0.016 rad on the pencil's
//! roll of up to 1.9 rad/s). The regrasp must keep the object still while the finger is
//! away, and the slide must move the finger and not the object.

use waldo_glove::set::{write_set, SetOptions};
use waldo_hand::{Finger, GloveRecording, HandProfile};
use waldo_scene::{compare, TrajectoryErrors};
use waldo_scene::{Scene, Surface, Trajectory};
use waldo_track::run::{track_rows, TrackRun};
use waldo_track::{TipFilter, TrackModel, TrackOptions};

fn track(dir: &std::path::Path, name: &str, options: TrackOptions) -> (TrackRun, Trajectory) {
    let profile = HandProfile::read(&dir.join("truth_hand.json")).unwrap();
    let scene = Scene::read(&dir.join(format!("demo_{name}_scene.json"))).unwrap();
    let rec = GloveRecording::read(&dir.join(format!("demo_{name}.csv"))).unwrap();
    let truth = Trajectory::read(&dir.join(format!("demo_{name}_truth.csv"))).unwrap();
    let model = TrackModel::new(scene, profile, options);
    (track_rows(&model, &rec.rows).unwrap(), truth)
}

fn errors(run: &TrackRun, truth: &Trajectory) -> TrajectoryErrors {
    assert_eq!(run.trajectory.rows.len(), truth.rows.len());
    let est: Vec<_> = run.trajectory.rows.iter().map(|r| r.pose).collect();
    let tru: Vec<_> = truth.rows.iter().map(|r| r.pose).collect();
    compare(&est, &tru)
}

const NAMES: [&str; 5] = ["sphere", "pencil", "regrasp", "slide", "brisk"];

#[test]
fn noise_free_demonstrations_under_the_true_hand() {
    let dir = tempfile::tempdir().unwrap();
    write_set(dir.path(), &SetOptions::new(3, true)).unwrap();
    let unfiltered = TrackOptions { filter: TipFilter::None, ..TrackOptions::default() };
    for name in NAMES {
        let (run, truth) = track(dir.path(), name, unfiltered);
        let e = errors(&run, &truth);
        eprintln!(
            "{name}: {:.3} mm, {:.4} rad; from the start {:.3} mm, {:.4} rad",
            e.rms_all_mm, e.rms_rad, e.motion_rms_all_mm, e.motion_rms_rad
        );
        assert!(e.rms_all_mm <= 0.5 && e.rms_rad <= 0.01, "{name}: {:.3} mm, {:.4} rad", e.rms_all_mm, e.rms_rad);
        assert!(
            e.motion_rms_all_mm <= 0.5 && e.motion_rms_rad <= 0.01,
            "{name}: {:.3} mm, {:.4} rad from the start",
            e.motion_rms_all_mm,
            e.motion_rms_rad
        );
        // With the default filter.
        let (run, truth) = track(dir.path(), name, TrackOptions::default());
        let e = errors(&run, &truth);
        eprintln!("{name}, filtered: {:.3} mm, {:.4} rad", e.rms_all_mm, e.rms_rad);
        assert!(
            e.rms_all_mm <= 0.5 && e.rms_rad <= 0.01,
            "{name} (filtered): {:.3} mm, {:.4} rad",
            e.rms_all_mm,
            e.rms_rad
        );
    }
    // The regrasp: while the middle finger is away, the object stays where it was.
    let (run, truth) = track(dir.path(), "regrasp", TrackOptions::default());
    let tracked = &run.trajectory;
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

/// The slide: the middle's contact travels millimetres over the sphere, where the true
/// one does, while the object stays where thumb and index hold it.
#[test]
fn the_slide_moves_the_finger_and_not_the_object() {
    let dir = tempfile::tempdir().unwrap();
    write_set(dir.path(), &SetOptions::new(3, true)).unwrap();
    let scene = Scene::read(&dir.path().join("demo_slide_scene.json")).unwrap();
    let tips = waldo_scene::truth::read_true_tips(&dir.path().join("demo_slide_truth.csv")).unwrap();
    let (run, truth) = track(dir.path(), "slide", TrackOptions::default());
    let m = Finger::Middle.index();
    let start = run.records[0].pose;
    let contact0 = start.inverse_transform_point(&run.records[0].contact_points[m]);
    let (mut travel, mut off_truth, mut moved, mut turned): (f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0);
    for (k, r) in run.records.iter().enumerate() {
        assert!(r.contacts[..3].iter().all(|c| *c), "thumb, index and middle stay in contact");
        let c = r.pose.inverse_transform_point(&r.contact_points[m]);
        travel = travel.max((c - contact0).norm());
        let p = truth.rows[k].pose;
        let true_c = scene.object.closest(&p.inverse_transform_point(&tips[k][m])).point;
        off_truth = off_truth.max((c - true_c).norm());
        moved = moved.max((r.pose.translation.vector - start.translation.vector).norm());
        turned = turned.max(r.pose.rotation.angle_to(&start.rotation));
    }
    eprintln!(
        "slide: {} slides; the middle's contact travelled up to {travel:.2} mm on the object ({off_truth:.4} mm from the true one at most); the object moved {moved:.2e} mm, turned {turned:.2e} rad at most",
        run.stats.slides
    );
    assert!(run.stats.slides > 100 && travel > 5.0, "the contact should slide: {travel} mm");
    // Off the true contact by the filter's transient at most, where the slide starts and
    // stops (the zero-lag filter has no lag at a steady 9 mm/s; it over- and undershoots
    // for about 2τ = 100 ms when the speed changes).
    assert!(off_truth <= 0.2, "{off_truth}");
    // Still, as the regrasp's object must be (≤ 0.1 mm): what moves it at all is the
    // filter's transient where the slide starts and stops (unfiltered: below 1e-4 mm).
    assert!(moved <= 0.1 && turned <= 0.005, "the object moved {moved} mm, turned {turned} rad");
    assert_eq!(run.stats.grasp_loop_caps, 0);
}

/// The glove's imperfections under the true hand (the tracker's own handling of noise,
/// apart from the calibration's): the sphere, the regrasp and the slide within 2 mm and
/// 0.05 rad of motion. The pencil is not: its 7 mm roll turns 0.14 rad per mm of the
/// tips' relative motion, and the glove's relative tip error left by the filter is
/// 0.3 mm RMS. Averaging the still start (`start_window_s`) keeps the first record's
/// noise out of the offsets for the whole run: without it the regrasp and the slide are
/// further off.
#[test]
fn noisy_demonstrations_under_the_true_hand() {
    let dir = tempfile::tempdir().unwrap();
    write_set(dir.path(), &SetOptions::new(1, false)).unwrap();
    for name in ["sphere", "regrasp", "slide"] {
        let (run, truth) = track(dir.path(), name, TrackOptions::default());
        let e = errors(&run, &truth);
        assert!(
            e.motion_rms_all_mm <= 2.0 && e.motion_rms_rad <= 0.05,
            "{name}: {:.3} mm, {:.4} rad",
            e.motion_rms_all_mm,
            e.motion_rms_rad
        );
        let (run0, _) = track(dir.path(), name, TrackOptions { start_window_s: 0.0, ..TrackOptions::default() });
        let e0 = errors(&run0, &truth);
        if name != "sphere" {
            assert!(
                e.motion_rms_all_mm < 0.7 * e0.motion_rms_all_mm,
                "{name}: {:.3} mm with the averaged start, {:.3} without",
                e.motion_rms_all_mm,
                e0.motion_rms_all_mm
            );
        }
    }
}
