//! Per-stage tests of the integrated algorithm (Sec. 6.3.5): each stage on a state
//! whose commanded tips are set by hand.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use waldo_scene::Surface;
use waldo_track::SlideTo;
use waldo_track::*;

const R: f64 = 8.0;

/// A model and a state holding the 50 mm sphere in thumb, index and middle at rest.
fn held() -> (TrackModel, TrackState) {
    let (model, state) = waldo_track::synth::held_sphere([true; 5]);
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
    let motion =
        Isometry3::from_parts(Translation3::new(-0.4, 0.9, 0.3), UnitQuaternion::from_euler_angles(0.05, -0.1, 0.08));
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
        d.measured[1] = d.commanded[1];
        update_contacts(&m, &mut d);
        assert_eq!(d.fingers[1].contact, contact, "in contact, at {dist}");
    }
    // Now free: it stays free down to r and comes into contact within r, or inside.
    for (dist, contact) in [(1.99 * R, false), (1.2 * R, false), (1.01 * R, false), (0.99 * R, true)] {
        d.commanded[1] = along_normal(&m, &d, 1, dist);
        d.measured[1] = d.commanded[1];
        let changed = update_contacts(&m, &mut d);
        assert_eq!(d.fingers[1].contact, contact, "free, at {dist}");
        assert_eq!(changed, contact);
    }
    d.fingers[1].contact = false;
    d.commanded[1] = along_normal(&m, &d, 1, -3.0); // inside the object
    d.measured[1] = d.commanded[1];
    assert!(update_contacts(&m, &mut d) && d.fingers[1].contact);
    // A newly acquired finger touches at the commanded tip's projection.
    let tip = d.pose * d.fingers[1].tip_obj;
    assert!((m.scene.object.sdf(&d.pose.inverse_transform_point(&tip)) - R).abs() < 1e-9);
}

#[test]
fn contact_is_decided_on_the_records_own_fingertip_not_the_filtered_one() {
    // The filter lags: the filtered tip (commanded) may still be beyond r when the
    // record's own (measured) is within it, and the other way round on the way out.
    let (m, mut d) = held();
    d.fingers[1].contact = false;
    d.commanded[1] = along_normal(&m, &d, 1, 1.2 * R);
    d.measured[1] = along_normal(&m, &d, 1, 0.9 * R);
    assert!(update_contacts(&m, &mut d) && d.fingers[1].contact, "acquired on the record's tip");
    d.commanded[1] = along_normal(&m, &d, 1, 1.9 * R);
    d.measured[1] = along_normal(&m, &d, 1, 2.1 * R);
    assert!(update_contacts(&m, &mut d) && !d.fingers[1].contact, "released on the record's tip");
    // With the filter off the two are one point.
    let (_, d) = held();
    assert_eq!(d.measured, d.commanded);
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
    // (Step C on its own, with the thesis's rule: the default rule solves the pose
    // again, see the next test.)
    let (mut m, mut d) = held();
    m.options.slide_to = SlideTo::Normal;
    {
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
        let f = d.fingers[2];
        let spring = d.commanded[2] - d.pose * f.tip_obj;
        let inward = -(d.pose.rotation * f.normal_obj);
        let psi = spring.normalize().dot(&inward).clamp(-1.0, 1.0).acos();
        // The thesis: the slid finger now pushes along the normal, ψ = 0.
        assert!(psi < 1e-6, "{psi}");
        // The next pass slides the other one.
        assert!(slide(&m, &mut d));
        assert!(d.fingers[1].slid);
        assert!(!slide(&m, &mut d));
    }
}

/// The default rule (Coulomb): a finger dragged out of its cone slides only until its
/// force, with the pose solved again, is on the cone's edge; the others' springs
/// balance its pull, and Step A again finds the same pose.
#[test]
fn a_sliding_finger_stops_on_the_cone_edge_and_the_pose_is_its_equilibrium() {
    let (m, mut d) = held();
    assert_eq!(m.options.slide_to, SlideTo::ConeEdge);
    let cone = m.scene.friction.atan();
    let mut c = pair_hold(&m, &d, 3.0);
    // The middle 1 mm in and 2 mm sideways in the plane of the three fingertips
    // (across it the object would turn with the middle: a rotation about the
    // thumb–index line meets no spring but the middle's): tan ψ = 2 > μ = 1.
    let f = d.fingers[2];
    let (pt, pi) = (d.fingers[0].tip_obj, d.fingers[1].tip_obj);
    let across = (pt - f.tip_obj).cross(&(pi - f.tip_obj));
    let e1 = across.cross(&f.normal_obj).normalize();
    c[2] = d.pose * (f.tip_obj - f.normal_obj * 1.0 + e1 * 2.0);
    d.commanded = c;
    begin_step(&mut d);
    let start = d.pose;
    solve_pose(&m, &mut d);
    let psi = |d: &TrackState| {
        let f = d.fingers[2];
        let s = d.commanded[2] - d.pose * f.tip_obj;
        (s.normalize().dot(&-(d.pose.rotation * f.normal_obj))).clamp(-1.0, 1.0).acos()
    };
    assert!(psi(&d) > cone + 0.1);
    assert!(slide(&m, &mut d));
    assert!(d.fingers[2].slid && d.fingers[2].pushing);
    assert!(psi(&d) <= cone + 1e-12 && psi(&d) > cone - 1e-9, "{}", psi(&d));
    let pose = d.pose;
    solve_pose(&m, &mut d);
    assert!((d.pose.translation.vector - pose.translation.vector).norm() < 1e-12);
    assert!(!slide(&m, &mut d));
    // The object moved only as far as the holding springs must stretch to take up the
    // pull of μ × 1 mm (a fraction of a millimetre), not with the finger.
    let moved = (d.pose.translation.vector - start.translation.vector).norm();
    assert!(moved < 1.0, "{moved}");
    // With the thesis's rule the same finger ends at ψ = 0.
    let (mut m, mut d) = held();
    m.options.slide_to = SlideTo::Normal;
    d.commanded = c;
    begin_step(&mut d);
    solve_pose(&m, &mut d);
    assert!(slide(&m, &mut d));
    assert!(psi(&d) < 1e-6);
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

/// Thumb and index squeezed toward each other (a balanced pair), the middle just
/// touching (its commanded tip at its virtual tip: in contact, no force).
fn pair_hold(m: &TrackModel, d: &TrackState, squeeze: f64) -> [Point3<f64>; 5] {
    let (t, i) = (d.virtual_tips[0], d.virtual_tips[1]);
    let u = (i - t).normalize();
    let mut c = d.commanded;
    c[0] = t + u * squeeze;
    c[1] = i - u * squeeze;
    c[2] = d.virtual_tips[2];
    let _ = m;
    c
}

#[test]
fn a_regrasp_keeps_the_object_still_while_the_finger_is_away() {
    let (m, mut d) = held();
    let hold = pair_hold(&m, &d, 3.0);
    for _ in 0..5 {
        step_commanded(&m, &mut d, &hold).unwrap();
    }
    let still = d.pose;
    let away_dir = d.pose.rotation * d.fingers[2].normal_obj;
    let touch = hold[2];
    let mut worst: f64 = 0.0;
    let mut released_at = None;
    // The middle lifts 3r away over 30 records, waits, and comes back to touch.
    for k in 0..120 {
        let lift = match k {
            0..=29 => 3.0 * R * k as f64 / 30.0,
            30..=59 => 3.0 * R,
            60..=89 => 3.0 * R * (90 - k) as f64 / 30.0,
            _ => 0.0,
        };
        let mut c = hold;
        c[2] = touch + away_dir * lift;
        step_commanded(&m, &mut d, &c).unwrap();
        if !d.fingers[2].contact && released_at.is_none() {
            released_at = Some(k);
        }
        worst = worst.max((d.pose.translation.vector - still.translation.vector).norm());
        worst = worst.max(d.pose.rotation.angle_to(&still.rotation) * 25.0);
    }
    println!("regrasp: released at record {released_at:?}, worst motion {worst:.2e} mm");
    assert!(released_at.is_some(), "the middle should let go beyond 2r");
    assert!(d.fingers[2].contact, "and touch again on the way back");
    assert!(worst <= 0.1, "{worst}");
}

#[test]
fn a_slide_moves_the_finger_not_the_object() {
    let (m, mut d) = held();
    let hold = pair_hold(&m, &d, 3.0);
    for _ in 0..5 {
        step_commanded(&m, &mut d, &hold).unwrap();
    }
    let still = d.pose;
    let start_contact = d.pose * d.fingers[2].contact_obj;
    // The middle presses 1 mm and moves 15 mm along the surface, on the great circle
    // in the plane of the grasp. (Across that plane the object would turn with it: a
    // rotation about the thumb–index line meets no spring but the middle's.)
    let n = d.pose.rotation * d.fingers[2].normal_obj;
    let centre = d.pose.translation.vector;
    let axis = Vector3::y();
    let mut worst: f64 = 0.0;
    for k in 0..=100 {
        let angle = (15.0 / 33.0) * k as f64 / 100.0;
        let rot = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
        let mut c = hold;
        c[2] = Point3::from(centre + rot * (n * (33.0 - 1.0)));
        step_commanded(&m, &mut d, &c).unwrap();
        worst = worst.max((d.pose.translation.vector - still.translation.vector).norm());
    }
    let moved = (d.pose * d.fingers[2].contact_obj - start_contact).norm();
    println!("slide: {} slides, the contact moved {moved:.2} mm, the object at most {worst:.3} mm", d.stats.slides);
    assert!(d.stats.slides > 0 && moved > 10.0);
    assert!(d.fingers.iter().take(3).all(|f| f.contact));
    // While it sticks (until the tangential pull reaches μ × 1 mm) the finger drags
    // the object a little; it never goes far.
    assert!(worst < 1.0, "{worst}");
}
