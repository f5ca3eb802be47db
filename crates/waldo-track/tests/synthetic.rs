//! End-to-end: synthetic demonstrations with ground truth (a 50 mm sphere in the
//! thumb, index and middle, Sec. 6.4.2) tracked from their glove records.

use waldo_scene::compare;
use waldo_track::synth::{make_demo, pencil_grasp, sphere_grasp, SynthOptions};
use waldo_track::{step, TipFilter, TrackModel, TrackOptions, TrackState};

fn track(
    demo: &waldo_track::synth::SynthDemo,
    profile: waldo_hand::HandProfile,
    options: TrackOptions,
) -> (Vec<nalgebra::Isometry3<f64>>, TrackState) {
    let model = TrackModel::new(demo.scene.clone(), profile, options);
    let mut state = TrackState::new(&model);
    let mut poses = Vec::new();
    for r in &demo.records {
        step(&model, &mut state, r, 0.01).unwrap();
        poses.push(state.pose);
    }
    (poses, state)
}

#[test]
fn noise_free_tracking_follows_the_truth() {
    let grasp = sphere_grasp(false);
    let demo = make_demo(&grasp, &SynthOptions::default()).unwrap();
    for (name, filter, passes, mm, rad) in [
        ("raw (2 passes, the default)", TipFilter::None, 2, 0.05, 0.002),
        ("raw, 3 passes", TipFilter::None, 3, 0.05, 0.002),
        ("raw, the thesis's order (1 pass)", TipFilter::None, 1, 0.05, 0.002),
        ("filtered (default)", TipFilter::default(), 2, 0.5, 0.01),
    ] {
        let opts = TrackOptions { filter, roll_passes: passes, ..TrackOptions::default() };
        let (poses, state) = track(&demo, grasp.profile, opts);
        let e = compare(&poses, &demo.truth);
        println!(
            "{name}: rms {:.4} mm (x {:.4} y {:.4} z {:.4}), {:.5} rad; max {:.4} mm {:.5} rad; stats {:?}",
            e.rms_all_mm, e.rms_mm[0], e.rms_mm[1], e.rms_mm[2], e.rms_rad, e.max_mm, e.max_rad, state.stats
        );
        assert!(e.rms_all_mm <= mm && e.rms_rad <= rad, "{name}: {e:?}");
        assert_eq!(state.stats.releases + state.stats.slides, 0, "{name}: {:?}", state.stats);
        assert_eq!(state.fingers.map(|f| f.contact), [true, true, true, false, false]);
    }
}

#[test]
fn glove_noise_neither_drops_the_grasp_nor_slides_a_finger() {
    // 0.5° of joint noise (about 1 mm of fingertip jitter), the true profile.
    let grasp = sphere_grasp(false);
    let demo =
        make_demo(&grasp, &SynthOptions { noise_deg: 0.5, seconds: 6.0, seed: 7, ..SynthOptions::default() }).unwrap();
    let mut figures = Vec::new();
    for (name, filter) in [
        ("unfiltered", TipFilter::None),
        ("filtered (default)", TipFilter::default()),
        ("filtered (critical, τ = 20 ms)", TipFilter::Critical { tau_s: 0.020 }),
    ] {
        let opts = TrackOptions { filter, ..TrackOptions::default() };
        let (poses, state) = track(&demo, grasp.profile, opts);
        let e = compare(&poses, &demo.truth);
        println!(
            "{name}: rms {:.3} mm {:.4} rad; motion from start {:.3} mm {:.4} rad; max {:.3} mm; slides {} releases {}",
            e.rms_all_mm,
            e.rms_rad,
            e.motion_rms_all_mm,
            e.motion_rms_rad,
            e.max_mm,
            state.stats.slides,
            state.stats.releases
        );
        assert_eq!(state.stats.releases, 0, "{name}");
        assert_eq!(state.fingers.map(|f| f.contact), [true, true, true, false, false], "{name}");
        assert!(e.motion_rms_all_mm <= 2.0 && e.motion_rms_rad <= 0.05, "{name}: {e:?}");
        figures.push((e, state.stats.slides));
    }
    // The filter helps: less error, and no noise-driven slides.
    assert!(figures[1].0.rms_all_mm < figures[0].0.rms_all_mm);
    assert_eq!(figures[1].1, 0);
}

#[test]
fn a_pencil_rolled_between_thumb_and_index() {
    // Radius 4 mm under fingertips of 8 mm: the pencil turns ±0.8 rad about its axis.
    let grasp = pencil_grasp();
    let opts = SynthOptions { amplitude_rad: 0.8, amplitude_mm: [1.0, 1.0], ..SynthOptions::default() };
    let demo = make_demo(&grasp, &opts).unwrap();
    for (passes, mm, rad) in [(1, 0.5, 0.05), (2, 0.5, 0.03), (3, 0.5, 0.02)] {
        let o = TrackOptions { filter: TipFilter::None, roll_passes: passes, ..TrackOptions::default() };
        let (poses, state) = track(&demo, grasp.profile, o);
        let e = compare(&poses, &demo.truth);
        println!(
            "pencil, {passes} pass(es): rms {:.4} mm, {:.4} rad; max {:.4} rad; {:?}",
            e.rms_all_mm, e.rms_rad, e.max_rad, state.stats
        );
        assert_eq!(state.fingers.map(|f| f.contact), [true, true, false, false, false]);
        assert!(e.rms_all_mm <= mm && e.rms_rad <= rad, "{passes}: {e:?}");
    }
}
