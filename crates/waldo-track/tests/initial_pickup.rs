//! The first record of an imperfectly calibrated hand (Sec. 6.4.1, 6.3.2): a finger the
//! scene lists in contact, truly held on the object, whose commanded fingertip point
//! sits a few millimetres beyond the pick-up distance r. It must be in contact, and
//! press like the others, from the first record on, with the object where the scene
//! puts it; a finger the scene does not list, as far out, must not be picked up.
//!
//! On the sphere demo (thumb, index and middle squeezing by 3 mm; the consistent demo
//! tracks to 0.003 mm, 0.0001 rad RMS) with the middle's base off along its normal, the
//! middle r + 0.5 / 3 / 6 / 10 mm from the surface, before the listed finger was taken
//! to press: 0.23 / 0.82 / 1.97 / 4.6 mm and 0.016 / 0.010 / 0.017 / 0.12 rad RMS, the
//! object thrown 0.09 / 0.67 / 1.7 / 3.2 mm by the first record, the middle not pushing
//! from record 0 at 3 mm and more and released there at 10 mm; now 0.036 / 0.066 /
//! 0.13 / 1.2 mm and 0.002 / 0.003 / 0.005 / 0.05 rad, the first record at the scene's
//! pose, the middle pressing throughout.

use nalgebra::{Isometry3, Point3, Vector3};
use waldo_hand::{forward_kinematics_record, Finger, HandData, HandModel, HandProfile};
use waldo_scene::{compare, Shape, Sphere, Surface, TrajectoryErrors};
use waldo_track::initial::LISTED_CONTACT_REACH;
use waldo_track::synth::{make_demo, sphere_grasp, SynthDemo, SynthOptions};
use waldo_track::{step, TipFilter, TrackModel, TrackOptions, TrackState};

/// The finger whose calibration is off.
const FINGER: Finger = Finger::Middle;
const M: usize = 2;

/// The sphere demo and a calibrated profile whose middle finger's base (the MCP, at
/// (L1, 0, base_z)) is off along the finger's contact normal by just enough that on the
/// first record its commanded fingertip point is `r + gap` from the surface: a
/// calibration error of that finger alone, the same (base frame) at every record,
/// lifting its pad off the object while the person holds it there.
fn demo_with_middle_out(gap: f64) -> (SynthDemo, HandProfile) {
    let grasp = sphere_grasp(false);
    let demo = make_demo(&grasp, &SynthOptions::default()).unwrap();
    let (pose, r) = (demo.scene.pose, demo.scene.fingertip_radius);
    let Shape::Sphere(Sphere { radius }) = demo.scene.object else { unreachable!() };
    let p = pose.inverse_transform_point(&demo.commanded_tips[0][M]).coords;
    // The outward normal there, in the plane (x, z) that the base can move in.
    let n = pose.rotation * demo.scene.object.closest(&Point3::from(p)).normal;
    assert!(n.y.abs() < 1e-9);
    let e = Vector3::new(n.x, 0.0, n.z).normalize();
    // |p + t e| = R + r + gap (object frame), the root with t > 0.
    let e_obj = pose.inverse_transform_vector(&e);
    let want = radius + r + gap;
    let pe = p.dot(&e_obj);
    let t = -pe + (pe * pe - (p.norm_squared() - want * want)).sqrt();
    let mut profile = grasp.profile;
    profile.middle.lengths[0] += t * e.x;
    profile.middle.base_z += t * e.z;
    // The calibrated hand puts the finger there.
    let mut data = HandData::new();
    forward_kinematics_record(&HandModel::new(profile), &mut data, &demo.records[0]);
    let c = data.tip(FINGER);
    assert!((c - (demo.commanded_tips[0][M] + e * t)).norm() < 1e-6);
    assert!((demo.scene.object.sdf(&pose.inverse_transform_point(&c)) - (r + gap)).abs() < 1e-9);
    (demo, profile)
}

struct Tracked {
    errors: TrajectoryErrors,
    /// Per record: the finger in contact, and pushing.
    contact: Vec<bool>,
    pushing: Vec<bool>,
    first_pose: Isometry3<f64>,
    state: TrackState,
}

/// Track the demo's glove records under `profile`, the scene listing `listed`.
fn track(demo: &SynthDemo, profile: HandProfile, listed: [bool; 5]) -> Tracked {
    let mut scene = demo.scene.clone();
    scene.contacts = Some(listed);
    let options = TrackOptions { filter: TipFilter::None, ..TrackOptions::default() };
    let model = TrackModel::new(scene, profile, options);
    let mut state = TrackState::new(&model);
    let (mut poses, mut contact, mut pushing) = (Vec::new(), Vec::new(), Vec::new());
    for record in &demo.records {
        step(&model, &mut state, record, 0.01).unwrap();
        poses.push(state.pose);
        contact.push(state.fingers[M].contact);
        pushing.push(state.fingers[M].pushing);
    }
    Tracked { errors: compare(&poses, &demo.truth), contact, pushing, first_pose: poses[0], state }
}

fn first_false(v: &[bool]) -> Option<usize> {
    v.iter().position(|c| !*c)
}

#[test]
fn a_listed_finger_just_beyond_the_pick_up_distance_presses_from_the_first_record() {
    let listed = [true, true, true, false, false];
    let grasp = sphere_grasp(false);
    let clean = make_demo(&grasp, &SynthOptions::default()).unwrap();
    let reference = track(&clean, grasp.profile, listed);
    eprintln!("consistent: rms {:.3} mm {:.4} rad", reference.errors.rms_all_mm, reference.errors.rms_rad);
    let mut failures = Vec::new();
    // Just beyond r, well inside (r, 2r], just beyond 2r (r = 8 mm).
    for gap in [0.5, 3.0, 6.0, 10.0] {
        let (demo, profile) = demo_with_middle_out(gap);
        let t = track(&demo, profile, listed);
        let e = &t.errors;
        let thrown = (t.first_pose.translation.vector - demo.scene.pose.translation.vector).norm();
        eprintln!(
            "{FINGER} r + {gap} mm: out of contact from record {:?}, not pushing from {:?}; rms {:.3} mm {:.4} rad, \
             max {:.3} mm {:.4} rad; first record {thrown:.2e} mm from the scene's pose; offset {:.2} mm; {:?}",
            first_false(&t.contact),
            first_false(&t.pushing),
            e.rms_all_mm,
            e.rms_rad,
            e.max_mm,
            e.max_rad,
            t.state.offsets[M].norm(),
            t.state.stats,
        );
        let still = thrown < 1e-9 && t.first_pose.rotation.angle_to(&demo.scene.pose.rotation) < 1e-9;
        // Within 2r, tracked nearly as well as the consistent demo; beyond, the finger's
        // base is 13 mm off and its virtual finger rolls less like the true one.
        let (mm, rad) = if gap <= 8.0 { (0.3, 0.01) } else { (1.5, 0.07) };
        let near = e.rms_all_mm <= reference.errors.rms_all_mm + mm && e.rms_rad <= reference.errors.rms_rad + rad;
        for (ok, what) in [
            (first_false(&t.contact).is_none(), "in contact throughout".to_string()),
            (first_false(&t.pushing).is_none(), "pressing throughout".to_string()),
            (t.state.stats.releases == 0, "never released".to_string()),
            (still, "the first record holds the object where the scene puts it".to_string()),
            (near, format!("tracked within {mm} mm and {rad} rad RMS of the consistent demo")),
        ] {
            if !ok {
                failures.push(format!("{FINGER} r + {gap} mm: {what}"));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn an_unlisted_finger_as_far_out_is_not_picked_up() {
    // Thumb and index listed; the middle hovers beyond r, with no offset. (Nearer, the
    // two fingers' unbalanced start moves the object onto it and Step B picks it up,
    // as it would any finger.)
    let listed = [true, true, false, false, false];
    for gap in [3.0, 6.0] {
        let (demo, profile) = demo_with_middle_out(gap);
        let t = track(&demo, profile, listed);
        assert!(t.contact.iter().all(|c| !*c), "r + {gap} mm: the unlisted {FINGER} is never picked up");
        assert_eq!(t.state.offsets[M], Vector3::zeros(), "r + {gap} mm");
    }
}

#[test]
fn a_listed_finger_farther_than_the_reach_is_left_out() {
    let listed = [true, true, true, false, false];
    let r = sphere_grasp(false).scene.fingertip_radius;
    let (demo, profile) = demo_with_middle_out((LISTED_CONTACT_REACH - 1.0) * r + 1.0);
    let t = track(&demo, profile, listed);
    assert!(!t.contact[0], "a scene error, not a grasp");
    assert_eq!(t.state.offsets[M], Vector3::zeros());
    assert_eq!(t.state.stats.releases, 0, "never in contact, so never released");
}
