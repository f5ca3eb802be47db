//! Forward kinematics of the hand (Appendix A): every frame of every digit from the
//! joint angles, written into a [`HandData`] (Pinocchio's `forwardKinematics`).

use nalgebra::{Matrix3, Rotation3, Translation3};

use crate::data::{Frame, HandData};
use crate::finger::Finger;
use crate::io::GloveRow;
use crate::model::HandModel;
use crate::profile::HandProfile;
use crate::sensors::{joints_from_sensors, FingerJoints, GloveRecord, HandJoints, ThumbJoints};

#[inline]
fn rot(m: Matrix3<f64>) -> Rotation3<f64> {
    Rotation3::from_matrix_unchecked(m)
}

#[inline]
fn rz(c: f64, s: f64) -> Matrix3<f64> {
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

#[inline]
fn along_x(l: f64, r: Matrix3<f64>) -> Frame {
    Frame::from_parts(Translation3::new(l, 0.0, 0.0), rot(r))
}

/// All frames of all digits for the given joint angles (A-2..A-10, A-21..A-29).
#[inline]
pub fn forward_kinematics(model: &HandModel, data: &mut HandData, joints: &HandJoints) {
    data.joints = *joints;
    thumb_chain(model, &mut data.thumb, &joints.thumb);
    for (k, f) in Finger::PARALLEL.iter().enumerate() {
        finger_chain(model, *f, &mut data.fingers[k], &joints.fingers[k]);
    }
}

/// Joint angles (the sensor model: `docs/hand.md`, "Sensor model") and all frames of a glove record.
#[inline]
pub fn forward_kinematics_record(model: &HandModel, data: &mut HandData, record: &GloveRecord) {
    let j = joints_from_sensors(model.profile(), record);
    forward_kinematics(model, data, &j);
}

/// The thumb's joint angles and frames alone (A-2..A-10); the other digits' are kept.
#[inline]
pub fn thumb_forward_kinematics(model: &HandModel, data: &mut HandData, j: &ThumbJoints) {
    data.joints.thumb = *j;
    thumb_chain(model, &mut data.thumb, j);
}

/// One parallel finger's joint angles and frames alone (A-21..A-29); the other digits'
/// are kept.
#[inline]
pub fn finger_forward_kinematics(model: &HandModel, data: &mut HandData, f: Finger, j: &FingerJoints) {
    let k = f.parallel_index().expect("a parallel finger; see thumb_forward_kinematics");
    data.joints.fingers[k] = *j;
    finger_chain(model, f, &mut data.fingers[k], j);
}

/// The tip frame a parallel finger would have with these joints (for callers that need
/// the fingertip orientation after IK without a [`HandData`], as the rolling step does).
pub fn finger_tip_frame(model: &HandModel, f: Finger, j: &FingerJoints) -> Frame {
    let mut frames = [Frame::identity(); 5];
    finger_chain(model, f, &mut frames, j);
    frames[4]
}

/// The thumb chain (A-2..A-10).
#[inline]
fn thumb_chain(model: &HandModel, frames: &mut [Frame; 5], j: &ThumbJoints) {
    let l = &model.profile().thumb.lengths;
    let (s_tr, c_tr) = j.tr.sin_cos();
    // a change of axes and the TR rotation.
    let tr = Frame::from_parts(
        Translation3::identity(),
        rot(Matrix3::new(0.0, 0.0, -1.0, s_tr, c_tr, 0.0, c_tr, -s_tr, 0.0)),
    );
    let (s_ab, c_ab) = j.abd.sin_cos();
    //
    let tr_abd = along_x(l[0], Matrix3::new(c_ab, -s_ab, 0.0, 0.0, 0.0, 1.0, -s_ab, -c_ab, 0.0));
    let (s_tw, c_tw) = j.mctwist.sin_cos();
    let (s_m, c_m) = j.mpj.sin_cos();
    // T(L2 x) · Rx(mctwist) · Rz(mpj)
    let abd_mpj =
        along_x(l[1], Matrix3::new(c_m, -s_m, 0.0, s_m * c_tw, c_m * c_tw, -s_tw, s_m * s_tw, c_m * s_tw, c_tw));
    let (s_i, c_i) = j.ij.sin_cos();
    let mpj_ij = along_x(l[2], rz(c_i, s_i));
    frames[0] = tr;
    frames[1] = frames[0] * tr_abd;
    frames[2] = frames[1] * abd_mpj;
    frames[3] = frames[2] * mpj_ij;
    frames[4] = frames[3] * Translation3::new(l[3], 0.0, 0.0);
}

/// One parallel finger's chain (A-21..A-29).
#[inline]
fn finger_chain(model: &HandModel, f: Finger, frames: &mut [Frame; 5], j: &FingerJoints) {
    let p = model.profile().finger(f);
    let l = &p.lengths;
    let (s_a, c_a) = j.abd.sin_cos();
    // T([L1, 0, base_z]) · Ry(abd)
    frames[0] = Frame::from_parts(
        Translation3::new(l[0], 0.0, p.base_z),
        rot(Matrix3::new(c_a, 0.0, s_a, 0.0, 1.0, 0.0, -s_a, 0.0, c_a)),
    );
    let (s_m, c_m) = j.mpj.sin_cos();
    let (s_p, c_p) = j.pij.sin_cos();
    let (s_d, c_d) = j.dij.sin_cos();
    frames[1] = frames[0] * rot(rz(c_m, s_m));
    frames[2] = frames[1] * along_x(l[1], rz(c_p, s_p));
    frames[3] = frames[2] * along_x(l[2], rz(c_d, s_d));
    frames[4] = frames[3] * Translation3::new(l[3], 0.0, 0.0);
}

/// The distance between the thumb's tip and its `pair` finger's tip (the closure of
/// Eq. 4-2) of every row that names a pair, in file order, with the row's pair and its
/// known separation: the figure of merit of calibration and of the rod test.
pub fn pair_distances(profile: &HandProfile, rows: &[GloveRow]) -> Vec<(Finger, f64, Option<f64>)> {
    let model = HandModel::new(*profile);
    let mut data = HandData::new();
    rows.iter()
        .filter_map(|r| {
            let pair = r.pair?;
            forward_kinematics_record(&model, &mut data, &r.record);
            Some((pair, (data.tip(Finger::Thumb) - data.tip(pair)).norm(), r.separation_mm))
        })
        .collect()
}
