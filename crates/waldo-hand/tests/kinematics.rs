//! Forward kinematics, Jacobians and inverse kinematics against independent references:
//! closed-form poses, central finite differences (of the tip point, and of the tip
//! frame's rotation for the angular Jacobians), and FK(IK(x)) = x.

use nalgebra::{Matrix3, Point3, Vector3};
use proptest::prelude::*;
use waldo_hand::{
    finger_angular_jacobian, finger_ik, finger_ik_ratio, finger_joint_jacobian, forward_kinematics,
    forward_kinematics_record, length_jacobian, thumb_angular_jacobian, thumb_ik, thumb_ik_with, thumb_joint_jacobian,
    thumb_mctwist_of, tip_param_jacobian, Finger, FingerJoints, GloveCoupling, GloveRecord, HandData, HandJoints,
    HandModel, HandProfile, ParamId, ThumbIkOptions, ThumbJoints, SENSOR_COUNT,
};

/// A profile perturbed from the defaults by up to `scale`·ρ per parameter.
fn perturbed_profile(u: &[f64]) -> HandProfile {
    let mut p = HandProfile::default();
    for (id, x) in ParamId::all().zip(u.iter().cycle()) {
        if id.is_definitional() {
            continue;
        }
        p.set_param(id, p.param(id) + 0.8 * x * id.rho());
    }
    p
}

fn unit_vec(n: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-1.0..1.0f64, n)
}

fn record_from(u: &[f64]) -> GloveRecord {
    let mut r = GloveRecord::default();
    for k in 0..SENSOR_COUNT {
        r.0[k] = 1.2 * u[k];
    }
    r
}

fn joints_from(u: &[f64]) -> HandJoints {
    let t = ThumbJoints { tr: 1.5 * u[0], abd: 1.5 * u[1], mctwist: 1.5 * u[2], mpj: 1.5 * u[3], ij: 1.5 * u[4] };
    let mut fingers = [FingerJoints::default(); 4];
    for (k, f) in fingers.iter_mut().enumerate() {
        let b = 5 + 4 * k;
        *f = FingerJoints { abd: 0.6 * u[b], mpj: 1.5 * u[b + 1], pij: 1.5 * u[b + 2], dij: 1.5 * u[b + 3] };
    }
    HandJoints { thumb: t, fingers }
}

fn assert_close(a: Vector3<f64>, b: Vector3<f64>, scale: f64, what: &str) {
    let d = (a - b).norm();
    assert!(d <= 1e-6 * scale.max(1.0), "{what}: analytic {a:?} vs finite difference {b:?} (|Δ| = {d:e})");
}

/// The angular velocity of a frame whose rotation is r, from central differences of it
/// (rp at +h, rm at −h): the skew part of dR/dθ · Rᵀ.
fn angular_velocity(rp: &Matrix3<f64>, rm: &Matrix3<f64>, r: &Matrix3<f64>, h: f64) -> Vector3<f64> {
    let w = (rp - rm) / (2.0 * h) * r.transpose();
    Vector3::new(w[(2, 1)] - w[(1, 2)], w[(0, 2)] - w[(2, 0)], w[(1, 0)] - w[(0, 1)]) * 0.5
}

#[test]
fn zero_pose_puts_the_index_tip_on_the_x_axis() {
    let p = HandProfile::default();
    let m = HandModel::new(p);
    let mut d = HandData::new();
    forward_kinematics(&m, &mut d, &HandJoints::default());
    let l = p.index.lengths;
    let tip = d.tip(Finger::Index);
    assert!((tip - Point3::new(l.iter().sum(), 0.0, 0.0)).norm() < 1e-12, "{tip:?}");
    // The middle finger sits at its base_z, the thumb's TR x axis along the base z.
    let mid = d.tip(Finger::Middle);
    assert!((mid - Point3::new(p.middle.lengths.iter().sum(), 0.0, -20.0)).norm() < 1e-12);
    let lt = p.thumb.lengths;
    // All thumb angles 0: TR x → base z; ABD x ∥ TR x; the whole thumb lies along base z.
    let th = d.tip(Finger::Thumb);
    assert!((th - Point3::new(0.0, 0.0, lt.iter().sum())).norm() < 1e-12, "{th:?}");
}

#[test]
fn flexion_moves_the_tip_toward_the_palm_side() {
    let m = HandModel::new(HandProfile::default());
    let mut d = HandData::new();
    let mut j = HandJoints::default();
    j.fingers[0].mpj = std::f64::consts::FRAC_PI_2;
    forward_kinematics(&m, &mut d, &j);
    let l = HandProfile::default().index.lengths;
    let tip = d.tip(Finger::Index);
    assert!((tip - Point3::new(l[0], l[1] + l[2] + l[3], 0.0)).norm() < 1e-12, "{tip:?}");
    // Positive abduction turns the finger toward −z.
    let mut j = HandJoints::default();
    j.fingers[0].abd = 0.3;
    forward_kinematics(&m, &mut d, &j);
    assert!(d.tip(Finger::Index).z < 0.0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn joint_and_length_jacobians_equal_finite_differences(pu in unit_vec(69), ju in unit_vec(21)) {
        let profile = perturbed_profile(&pu);
        let m = HandModel::new(profile);
        let joints = joints_from(&ju);
        let mut d = HandData::new();
        forward_kinematics(&m, &mut d, &joints);
        let h = 1e-6;
        let mut dp = HandData::new();
        let mut dm = HandData::new();
        // Thumb joints.
        let jt = thumb_joint_jacobian(&m, &d);
        for c in 0..5 {
            let mut a = joints.thumb.to_array();
            let mut b = a;
            a[c] += h;
            b[c] -= h;
            let (mut jp, mut jm) = (joints, joints);
            jp.thumb = ThumbJoints::from_array(a);
            jm.thumb = ThumbJoints::from_array(b);
            forward_kinematics(&m, &mut dp, &jp);
            forward_kinematics(&m, &mut dm, &jm);
            let fd = (dp.tip(Finger::Thumb) - dm.tip(Finger::Thumb)) / (2.0 * h);
            assert_close(jt.column(c).into_owned(), fd, fd.norm(), &format!("thumb joint {c}"));
        }
        for f in Finger::PARALLEL {
            let k = f.parallel_index().unwrap();
            let jf = finger_joint_jacobian(&m, &d, f);
            for c in 0..4 {
                let mut a = joints.fingers[k].to_array();
                let mut b = a;
                a[c] += h;
                b[c] -= h;
                let (mut jp, mut jm) = (joints, joints);
                jp.fingers[k] = FingerJoints::from_array(a);
                jm.fingers[k] = FingerJoints::from_array(b);
                forward_kinematics(&m, &mut dp, &jp);
                forward_kinematics(&m, &mut dm, &jm);
                let fd = (dp.tip(f) - dm.tip(f)) / (2.0 * h);
                assert_close(jf.column(c).into_owned(), fd, fd.norm(), &format!("{f} joint {c}"));
            }
        }
        // Bone lengths: through the profile.
        for f in Finger::ALL {
            let jl = length_jacobian(&m, &d, f);
            for c in 0..4 {
                let id = match f {
                    Finger::Thumb => ParamId::thumb_length(c + 1),
                    _ => ParamId::finger_length(f, c + 1),
                };
                let (mut pp, mut pm) = (profile, profile);
                pp.set_param(id, profile.param(id) + h);
                pm.set_param(id, profile.param(id) - h);
                forward_kinematics(&HandModel::new(pp), &mut dp, &joints);
                forward_kinematics(&HandModel::new(pm), &mut dm, &joints);
                let fd = (dp.tip(f) - dm.tip(f)) / (2.0 * h);
                assert_close(jl.column(c).into_owned(), fd, 1.0, &format!("{f} L{}", c + 1));
            }
        }
    }

    #[test]
    fn angular_jacobians_equal_finite_differences(pu in unit_vec(69), ju in unit_vec(21)) {
        let profile = perturbed_profile(&pu);
        let m = HandModel::new(profile);
        let joints = joints_from(&ju);
        let mut d = HandData::new();
        forward_kinematics(&m, &mut d, &joints);
        let h = 1e-6;
        let mut dp = HandData::new();
        let mut dm = HandData::new();
        let rot = |data: &HandData, f: Finger| *data.tip_frame(f).rotation.matrix();
        // Thumb joints TR, ABD, MCtwist, MPJ, IJ.
        let jw = thumb_angular_jacobian(&m, &d);
        for c in 0..5 {
            let mut a = joints.thumb.to_array();
            let mut b = a;
            a[c] += h;
            b[c] -= h;
            let (mut jp, mut jm) = (joints, joints);
            jp.thumb = ThumbJoints::from_array(a);
            jm.thumb = ThumbJoints::from_array(b);
            forward_kinematics(&m, &mut dp, &jp);
            forward_kinematics(&m, &mut dm, &jm);
            let fd = angular_velocity(&rot(&dp, Finger::Thumb), &rot(&dm, Finger::Thumb), &rot(&d, Finger::Thumb), h);
            assert_close(jw.column(c).into_owned(), fd, 1.0, &format!("thumb joint {c} (angular)"));
        }
        // Parallel finger joints ABD, MPJ, PIJ, DIJ.
        for f in Finger::PARALLEL {
            let k = f.parallel_index().unwrap();
            let jw = finger_angular_jacobian(&m, &d, f);
            for c in 0..4 {
                let mut a = joints.fingers[k].to_array();
                let mut b = a;
                a[c] += h;
                b[c] -= h;
                let (mut jp, mut jm) = (joints, joints);
                jp.fingers[k] = FingerJoints::from_array(a);
                jm.fingers[k] = FingerJoints::from_array(b);
                forward_kinematics(&m, &mut dp, &jp);
                forward_kinematics(&m, &mut dm, &jm);
                let fd = angular_velocity(&rot(&dp, f), &rot(&dm, f), &rot(&d, f), h);
                assert_close(jw.column(c).into_owned(), fd, 1.0, &format!("{f} joint {c} (angular)"));
            }
        }
    }

    #[test]
    fn parameter_jacobian_equals_finite_differences(pu in unit_vec(69), su in unit_vec(22), cu in unit_vec(4)) {
        // A glove coupling too: the gains multiply the decoupled values.
        let mut profile = perturbed_profile(&pu);
        profile.coupling = GloveCoupling::from_array([cu[0] * 0.2, cu[1] * 0.2, cu[2] * 0.2, cu[3] * 0.2]);
        let record = record_from(&su);
        let m = HandModel::new(profile);
        let mut d = HandData::new();
        forward_kinematics_record(&m, &mut d, &record);
        let mut dp = HandData::new();
        let mut dm = HandData::new();
        for f in Finger::ALL {
            let cols = tip_param_jacobian(&m, &d, &record, f);
            for id in ParamId::all() {
                if id.is_definitional() {
                    continue;
                }
                // Step relative to the parameter's scale.
                let h = 1e-6 * id.rho();
                let (mut pp, mut pm) = (profile, profile);
                pp.set_param(id, profile.param(id) + h);
                pm.set_param(id, profile.param(id) - h);
                forward_kinematics_record(&HandModel::new(pp), &mut dp, &record);
                forward_kinematics_record(&HandModel::new(pm), &mut dm, &record);
                let fd = (dp.tip(f) - dm.tip(f)) / (2.0 * h);
                let an = cols.get(id);
                let scale = fd.norm().max(an.norm());
                assert!((an - fd).norm() <= 1e-6 * scale.max(1.0),
                    "{f} tip / {id}: analytic {an:?} vs fd {fd:?}");
            }
        }
    }

    #[test]
    fn finger_fk_of_ik_is_the_identity(pu in unit_vec(69), abd in -0.5..0.5f64, mpj in -0.6..1.6f64, g in 0.0..0.6f64) {
        let profile = perturbed_profile(&pu);
        let m = HandModel::new(profile);
        let mut d = HandData::new();
        for f in Finger::PARALLEL {
            let k = f.parallel_index().unwrap();
            let mut j = HandJoints::default();
            j.fingers[k] = FingerJoints { abd, mpj, pij: 3.0 * g, dij: 2.0 * g };
            forward_kinematics(&m, &mut d, &j);
            let target = d.tip(f);
            let sol = finger_ik(&m, f, &target, 0.0).unwrap();
            prop_assert!(!sol.degenerate);
            let mut back = HandJoints::default();
            back.fingers[k] = sol.joints;
            forward_kinematics(&m, &mut d, &back);
            let err = (d.tip(f) - target).norm();
            prop_assert!(err < 1e-9, "{f}: |FK(IK(x)) − x| = {err:e} mm");
            prop_assert!((sol.joints.dij - 2.0 / 3.0 * sol.joints.pij).abs() < 1e-12);
            // The solution is the one that made the point (the valid branch).
            prop_assert!((sol.joints.pij - 3.0 * g).abs() < 1e-6, "pij {} vs {}", sol.joints.pij, 3.0 * g);
            prop_assert!((sol.joints.mpj - mpj).abs() < 1e-6);
            // Abduction turns about the knuckle's y axis: it is known to the rounding of
            // the tip over the tip's distance h from that axis, so the check is on the arc
            // h·Δabd (a finger curled back over its knuckle has h of micrometres).
            let pf = profile.finger(f);
            let h = (target.x - pf.lengths[0]).hypot(target.z - pf.base_z);
            prop_assert!((sol.joints.abd - abd).abs() * h < 1e-9, "abd {} vs {abd} at h = {h:e} mm", sol.joints.abd);
        }
    }

    #[test]
    fn finger_ik_at_any_dij_ratio_inverts_fk(pu in unit_vec(69), abd in -0.5..0.5f64, mpj in -0.6..1.6f64,
                                            pij in 0.0..1.6f64, k in 0.5..0.9f64) {
        let profile = perturbed_profile(&pu);
        let m = HandModel::new(profile);
        let mut d = HandData::new();
        for f in Finger::PARALLEL {
            let i = f.parallel_index().unwrap();
            let mut j = HandJoints::default();
            j.fingers[i] = FingerJoints { abd, mpj, pij, dij: k * pij };
            forward_kinematics(&m, &mut d, &j);
            let target = d.tip(f);
            let sol = finger_ik_ratio(&m, f, &target, 0.0, k).unwrap();
            let mut back = HandJoints::default();
            back.fingers[i] = sol.joints;
            forward_kinematics(&m, &mut d, &back);
            let err = (d.tip(f) - target).norm();
            prop_assert!(err < 1e-9, "{f} at k = {k}: |FK(IK(x)) − x| = {err:e} mm");
            prop_assert!((sol.joints.dij - k * sol.joints.pij).abs() < 1e-12);
            prop_assert!((sol.joints.pij - pij).abs() < 1e-6, "pij {} vs {pij}", sol.joints.pij);
            prop_assert!((sol.joints.mpj - mpj).abs() < 1e-6);
            // At the model's ratio it is the model's IK.
            let a = finger_ik(&m, f, &target, 0.0).unwrap().joints;
            let b = finger_ik_ratio(&m, f, &target, 0.0, 2.0 / 3.0).unwrap().joints;
            prop_assert!((a.pij - b.pij).abs() < 1e-9 && (a.mpj - b.mpj).abs() < 1e-9 && (a.abd - b.abd).abs() < 1e-12);
        }
    }

    #[test]
    fn thumb_ik_with_a_bent_twist_reaches_its_target(pu in unit_vec(69), ju in unit_vec(5), c in -0.15..0.15f64) {
        let profile = perturbed_profile(&pu);
        let m = HandModel::new(profile);
        let mut d = HandData::new();
        // A twist that departs from the sensor model's quadratically in TR.
        let twist = |tr: f64, abd: f64| {
            let (tw, dtr, dabd) = thumb_mctwist_of(&profile, tr, abd)?;
            Some((tw + c * (tr - 0.8).powi(2), dtr + 2.0 * c * (tr - 0.8), dabd))
        };
        let (tr, abd, mpj, ij) = (0.8 * ju[0], -0.4 + 0.6 * ju[1], 0.5 + 0.3 * ju[2], 0.45 + 0.3 * ju[3]);
        let truth = ThumbJoints { tr, abd, mctwist: twist(tr, abd).unwrap().0, mpj, ij };
        let mut j = HandJoints { thumb: truth, ..Default::default() };
        forward_kinematics(&m, &mut d, &j);
        let target = d.tip(Finger::Thumb);
        let reference = ThumbJoints { tr: tr + 0.03, abd: abd - 0.03, mctwist: 0.0, mpj: mpj + 0.03, ij };
        let sol = thumb_ik_with(&m, &twist, &target, &reference, &ThumbIkOptions::default(), &mut d).unwrap();
        j.thumb = sol.joints;
        forward_kinematics(&m, &mut d, &j);
        prop_assert!((d.tip(Finger::Thumb) - target).norm() < 1e-9);
        prop_assert!((twist(sol.joints.tr, sol.joints.abd).unwrap().0 - sol.joints.mctwist).abs() < 1e-12);
    }

    #[test]
    fn thumb_ik_reaches_and_stays_near_the_reference(pu in unit_vec(69), ju in unit_vec(5), du in unit_vec(4)) {
        let profile = perturbed_profile(&pu);
        let m = HandModel::new(profile);
        let mut d = HandData::new();
        // A reachable target: the tip of some thumb posture consistent with the sensor model.
        // A flexed thumb, as in a pinch: near the straight thumb the MPJ and IJ columns line
        // up and the solution curve folds, with a second nearest point beyond the fold.
        let (tr, abd, mpj, ij) = (0.8 * ju[0], -0.4 + 0.6 * ju[1], 0.5 + 0.3 * ju[2], 0.45 + 0.3 * ju[3]);
        let (tw, _, _) = thumb_mctwist_of(m.profile(), tr, abd).unwrap();
        let truth = ThumbJoints { tr, abd, mctwist: tw, mpj, ij };
        let mut j = HandJoints { thumb: truth, ..Default::default() };
        forward_kinematics(&m, &mut d, &j);
        let target = d.tip(Finger::Thumb);
        // A reference near the truth (the virtual hand's last posture, say). Far from it,
        // the solution curve may hold several local nearest points; near it, one.
        let reference = ThumbJoints { tr: tr + 0.05 * du[0], abd: abd + 0.05 * du[1], mctwist: 0.0, mpj: mpj + 0.05 * du[2], ij: ij + 0.05 * du[3] };
        let sol = thumb_ik(&m, &target, &reference, &ThumbIkOptions::default(), &mut d).unwrap();
        j.thumb = sol.joints;
        forward_kinematics(&m, &mut d, &j);
        let err = (d.tip(Finger::Thumb) - target).norm();
        prop_assert!(err < 1e-9, "thumb residual {err:e}");
        // MCtwist obeys the sensor model.
        let (tw2, _, _) = thumb_mctwist_of(m.profile(), sol.joints.tr, sol.joints.abd).unwrap();
        prop_assert!((tw2 - sol.joints.mctwist).abs() < 1e-12);
        // Nearest the reference: no farther than the truth, which also reaches the target.
        let dist = |a: &ThumbJoints| ((a.tr - reference.tr).powi(2) + (a.abd - reference.abd).powi(2)
            + (a.mpj - reference.mpj).powi(2) + (a.ij - reference.ij).powi(2)).sqrt();
        prop_assert!(dist(&sol.joints) <= dist(&truth) + 1e-9, "{} > {}", dist(&sol.joints), dist(&truth));
    }
}

#[test]
fn unreachable_and_degenerate_targets() {
    let m = HandModel::new(HandProfile::default());
    let err = finger_ik(&m, Finger::Index, &Point3::new(300.0, 0.0, 0.0), 0.0).unwrap_err();
    assert!(err.to_string().contains("unreachable"), "{err}");
    // Too close to the knuckle to reach with DIJ = 2/3 PIJ.
    let err = finger_ik(&m, Finger::Middle, &Point3::new(88.0, 1.0, -20.0), 0.0).unwrap_err();
    assert!(err.to_string().contains("closer"), "{err}");
    // Straight "above" the knuckle (on its y line): abduction indeterminate, keep the last.
    let l = HandProfile::default().ring.lengths;
    let mut j = HandJoints::default();
    j.fingers[2] = FingerJoints { abd: 0.2, mpj: 1.4, pij: 0.3, dij: 0.2 };
    let mut d = HandData::new();
    forward_kinematics(&m, &mut d, &j);
    let target = Point3::new(l[0], d.tip(Finger::Ring).y, -38.0);
    let sol = finger_ik(&m, Finger::Ring, &target, 0.25).unwrap();
    assert!(sol.degenerate);
    assert_eq!(sol.joints.abd, 0.25);
    assert!(finger_ik(&m, Finger::Index, &Point3::new(f64::NAN, 0.0, 0.0), 0.0).is_err());
    assert!(thumb_ik(&m, &Point3::new(0.0, 0.0, 500.0), &ThumbJoints::default(), &ThumbIkOptions::default(), &mut d)
        .is_err());
}

/// A case the property above once drew: the middle finger, its phalanges lengthened,
/// curled (MPJ 0.41, PIJ 1.68, DIJ 1.12) until its tip lies within micrometres of the
/// knuckle's abduction axis. The tip is still reached exactly; the abduction only to
/// the rounding of the tip over that distance.
#[test]
fn a_finger_curled_over_its_knuckle_is_reached() {
    let mut p = HandProfile::default();
    for (k, x) in [(2, 0.3010366908133707), (3, -0.08704814464020573), (4, 0.534561879393858)] {
        let id = ParamId::finger_length(Finger::Middle, k);
        p.set_param(id, p.param(id) + 0.8 * x * id.rho());
    }
    let m = HandModel::new(p);
    let (abd, mpj, g) = (-0.42440586915764383, 0.41173924310827864, 0.5595599717557234);
    let mut j = HandJoints::default();
    j.fingers[1] = FingerJoints { abd, mpj, pij: 3.0 * g, dij: 2.0 * g };
    let mut d = HandData::new();
    forward_kinematics(&m, &mut d, &j);
    let target = d.tip(Finger::Middle);
    let h = (target.x - p.middle.lengths[0]).hypot(target.z - p.middle.base_z);
    assert!(h < 1e-3, "the tip is near the axis: h = {h} mm");
    let sol = finger_ik(&m, Finger::Middle, &target, 0.0).unwrap();
    let mut back = HandJoints::default();
    back.fingers[1] = sol.joints;
    forward_kinematics(&m, &mut d, &back);
    assert!((d.tip(Finger::Middle) - target).norm() < 1e-9);
    assert!((sol.joints.mpj - mpj).abs() < 1e-6 && (sol.joints.pij - 3.0 * g).abs() < 1e-6);
    assert!((sol.joints.abd - abd).abs() * h < 1e-9);
}

proptest! {
    /// The glove coupling: recouple inverts decouple, and sensors_from_joints inverts
    /// joints_from_sensors on a coupled profile (the model's own joints back).
    #[test]
    fn coupled_sensor_model_inverts(pu in unit_vec(69), su in unit_vec(22), cu in unit_vec(4)) {
        let mut p = perturbed_profile(&pu);
        p.coupling = GloveCoupling::from_array([cu[0] * 0.3, cu[1] * 0.3, cu[2] * 0.3, cu[3] * 0.3]);
        let s = record_from(&su);
        let back = waldo_hand::recouple(&p, &waldo_hand::decouple(&p, &s));
        for k in 0..SENSOR_COUNT {
            prop_assert!((back.0[k] - s.0[k]).abs() < 1e-12);
        }
        let j = waldo_hand::joints_from_sensors(&p, &s);
        let s2 = waldo_hand::sensors_from_joints(&p, &j, [s.0[19], s.0[20], s.0[21]]).unwrap();
        let j2 = waldo_hand::joints_from_sensors(&p, &s2);
        prop_assert!((j2.fingers[0].abd - j.fingers[0].abd).abs() < 1e-12);
        prop_assert!((j2.thumb.abd - j.thumb.abd).abs() < 1e-12 && (j2.thumb.tr - j.thumb.tr).abs() < 1e-12);
        for k in 0..SENSOR_COUNT {
            prop_assert!((s2.0[k] - s.0[k]).abs() < 1e-9, "sensor {k}: {} vs {}", s2.0[k], s.0[k]);
        }
        // The coupling moves the abductions: a profile without it decodes otherwise.
        if p.coupling.middle_index_abduction.abs() > 0.01 && (s.get(waldo_hand::Sensor::IndexMpj) + s.get(waldo_hand::Sensor::MiddleMpj)).abs() > 0.1 {
            let mut q = p;
            q.coupling = GloveCoupling::default();
            let jq = waldo_hand::joints_from_sensors(&q, &s);
            prop_assert!((jq.fingers[0].abd - j.fingers[0].abd).abs() > 1e-6);
        }
    }
}
