//! Per-stage tests of the integrated algorithm (Sec. 6.3.5): each stage on a state
//! whose commanded tips are set by hand.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use waldo_scene::Surface;
use waldo_track::synth::{make_demo, sphere_grasp, SynthOptions};
use waldo_track::*;

const R: f64 = 8.0;

/// A model and a state holding the 50 mm sphere in thumb, index and middle at rest.
fn held() -> (TrackModel, TrackState) {
    let grasp = sphere_grasp(false);
    let opts = SynthOptions { seconds: 0.01, ..SynthOptions::default() };
    let demo = make_demo(&grasp, &opts).unwrap();
    let model = TrackModel::new(demo.scene.clone(), grasp.profile.clone(), TrackOptions { filter: TipFilter::None, ..TrackOptions::default() });
    let mut state = TrackState::new(&model);
    step(&model, &mut state, &demo.records[0], 0.01).unwrap();
    assert_eq!(state.fingers.map(|f| f.contact), [true, true, true, false, false]);
    assert!(state.fingers[..3].iter().all(|f| f.pushing));
    (model, state)
}

/// A point at signed distance `dist` from the surface along the outward normal of
/// finger `i`'s contact (base frame).
fn along_normal(m: &TrackModel, d: &TrackState, i: usize, dist: f64) -> Point3<f64> {
    let f = &d.fingers[i];
    let sp = m.scene.object.closest(&(f.contact_obj + f.normal_obj));
    d.pose * (sp.point + sp.normal * dist)
}

#[test]
fn a_rigid_motion_of_the_commanded_tips_moves_the_object_by_exactly_that_motion() {
    let (m, mut d) = held();
    let start = d.pose;
    let v = Vector3::new(1.3, -0.7, 2.1);
    for c in d.commanded.iter_mut() {
        *c += v;
    }
    begin_step(&mut d);
    solve_pose(&m, &mut d);
    assert!((d.pose.translation.vector - (start.translation.vector + v)).norm() < 1e-9);
    assert!(d.pose.rotation.angle_to(&start.rotation) < 1e-12);
    // With three contacts a rotation is determined too, and recovered exactly.
    let motion = Isometry3::from_parts(Translation3::new(-0.4, 0.9, 0.3), UnitQuaternion::from_euler_angles(0.05, -0.1, 0.08));
    let (m, mut d) = held();
    let start = d.pose;
    for c in d.commanded.iter_mut() {
        *c = motion * *c;
    }
    begin_step(&mut d);
    solve_pose(&m, &mut d);
    let want = motion * start;
    assert!((d.pose.translation.vector - want.translation.vector).norm() < 1e-9);
    assert!(d.pose.rotation.angle_to(&want.rotation) < 1e-9);
}

#[test]
fn two_contacts_leave_the_rotation_about_their_line_at_zero() {
    let (m, mut d) = held();
    d.fingers[2].contact = false; // the middle lets go
    let start = d.pose;
    d.commanded[0] += Vector3::new(0.5, 1.5, -1.0);
    d.commanded[1] += Vector3::new(-1.0, 0.3, 2.0);
    begin_step(&mut d);
    solve_pose(&m, &mut d);
    let delta = d.pose * start.inverse();
    let line = (start * d.fingers[1].tip_obj - start * d.fingers[0].tip_obj).normalize();
    let about_line = delta.rotation.scaled_axis().dot(&line);
    assert!(delta.rotation.angle() > 1e-3, "the test should turn the object");
    assert!(about_line.abs() < 1e-12, "{about_line}");
}

#[test]
fn hysteresis_enter_within_r_stay_between_r_and_2r_release_beyond_2r() {
    let (m, mut d) = held();
    // The index, in contact: it stays up to 2r and is released beyond.
    for (dist, contact) in [(0.5 * R, true), (1.5 * R, true), (1.99 * R, true), (2.01 * R, false)] {
        d.commanded[1] = along_normal(&m, &d, 1, dist);
        update_contacts(&m, &mut d);
        assert_eq!(d.fingers[1].contact, contact, "in contact, at {dist}");
    }
    // Now free: it stays free down to r and comes into contact within r, or inside.
    for (dist, contact) in [(1.99 * R, false), (1.2 * R, false), (1.01 * R, false), (0.99 * R, true)] {
        d.commanded[1] = along_normal(&m, &d, 1, dist);
        let changed = update_contacts(&m, &mut d);
        assert_eq!(d.fingers[1].contact, contact, "free, at {dist}");
        assert_eq!(changed, contact);
    }
    d.fingers[1].contact = false;
    d.commanded[1] = along_normal(&m, &d, 1, -3.0); // inside the object
    assert!(update_contacts(&m, &mut d) && d.fingers[1].contact);
    // A newly acquired finger touches at the commanded tip's projection.
    let tip = d.pose * d.fingers[1].tip_obj;
    assert!((m.scene.object.sdf(&d.pose.inverse_transform_point(&tip)) - R).abs() < 1e-9);
}

#[test]
fn springs_only_push() {
    let (m, mut d) = held();
    // The index's commanded tip backs off to 1.5 r: still in contact, but no force.
    d.commanded[1] = along_normal(&m, &d, 1, 1.5 * R);
    begin_step(&mut d);
    solve_pose(&m, &mut d);
    assert!(d.fingers[1].contact && !d.fingers[1].pushing);
    assert_eq!(d.fingers[1].force, Vector3::zeros());
    // The two that push balance along their line: zero net force.
    let net: Vector3<f64> = d.fingers.iter().map(|f| f.force).sum();
    assert!(net.norm() < 1e-9, "{net}");
    assert!(d.fingers[0].force.norm() > 0.1 && d.fingers[2].force.norm() > 0.1);
}

#[test]
fn a_force_inside_the_friction_cone_never_slides_outside_only_the_largest_slides() {
    let (m, mut d) = held();
    // Inside the cone (μ = 1, 45°): 3 mm in, 2 mm sideways for every finger.
    for i in 0..3 {
        let f = d.fingers[i];
        let (e1, _) = waldo_scene::tangent_basis(&f.normal_obj);
        d.commanded[i] = d.pose * (f.tip_obj - f.normal_obj * 3.0 + e1 * 2.0);
    }
    d.fingers.iter_mut().for_each(|f| f.pushing = f.contact);
    assert!(!slide(&m, &mut d));
    // Outside the cone for two fingers: index 3 mm sideways, middle 5 mm; 2 mm in.
    let (m, mut d) = held();
    for (i, side) in [(1usize, 3.0), (2, 5.0)] {
        let f = d.fingers[i];
        let (e1, _) = waldo_scene::tangent_basis(&f.normal_obj);
        d.commanded[i] = d.pose * (f.tip_obj - f.normal_obj * 2.0 + e1 * side);
    }
    d.fingers.iter_mut().for_each(|f| f.pushing = f.contact);
    let before = d.fingers;
    assert!(slide(&m, &mut d));
    assert!(d.fingers[2].slid && !d.fingers[1].slid && !d.fingers[0].slid);
    assert_eq!(d.fingers[1].tip_obj, before[1].tip_obj);
    // The slid finger now pushes along the normal: ψ = 0.
    let f = d.fingers[2];
    let spring = d.commanded[2] - d.pose * f.tip_obj;
    let inward = -(d.pose.rotation * f.normal_obj);
    assert!(spring.normalize().dot(&inward) > 1.0 - 1e-12);
    // The next pass slides the other one.
    assert!(slide(&m, &mut d));
    assert!(d.fingers[1].slid);
    assert!(!slide(&m, &mut d));
}

#[test]
fn a_non_finite_record_is_refused_and_the_state_kept() {
    let (m, mut d) = held();
    let before = (d.pose, d.fingers);
    let mut r = d.commanded_record;
    r.0[4] = f64::NAN;
    let e = step(&m, &mut d, &r, 0.01).unwrap_err();
    assert!(e.to_string().contains("index_mpj"), "{e}");
    assert_eq!((d.pose, d.fingers), before);
    let ok = d.commanded_record;
    assert!(step(&m, &mut d, &ok, 0.0).is_err());
}

#[test]
fn a_held_still_hand_keeps_the_object_still() {
    let (m, mut d) = held();
    let start = d.pose;
    let rec = d.commanded_record;
    for _ in 0..200 {
        step(&m, &mut d, &rec, 0.01).unwrap();
    }
    assert!((d.pose.translation.vector - start.translation.vector).norm() < 1e-9);
    assert!(d.pose.rotation.angle_to(&start.rotation) < 1e-10);
}
