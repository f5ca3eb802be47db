//! The virtual hand (Sec. 6.2): the hand model that touches the object, kept apart
//! from the commanded hand that the glove measures.
//!
//! Its fingers are cylispheres — capsules of radius r over the bones between the joint
//! frames — of which only the fingertip's spherical cap (radius r about the fingertip
//! point) touches the object (`scene-and-trajectory.md`); the other capsules are for
//! display. Its posture comes from the inverse kinematics of Sec. 4.3 for the virtual
//! fingertip point: unique for the index..pinky (DIJ = 2/3 PIJ), and for the redundant
//! thumb the posture nearest a reference (the previous virtual posture).

use nalgebra::{Matrix3, Point3};
use waldo_hand::{Finger, FingerJoints, HandData, HandJoints, HandModel, ThumbIkOptions, ThumbJoints};

/// The fingertip orientation (base frame) and posture that put `f`'s tip at `tip`,
/// or `None` when it is out of reach. `reference` supplies the thumb's reference posture
/// and the abduction kept at a degenerate parallel-finger target; `scratch` is the
/// thumb IK's workspace.
pub fn place_tip(
    model: &HandModel,
    f: Finger,
    tip: &Point3<f64>,
    reference: &HandJoints,
    thumb_opts: &ThumbIkOptions,
    scratch: &mut HandData,
) -> Option<(Matrix3<f64>, Posture)> {
    match f.parallel_index() {
        None => {
            let ik = model.thumb_ik(tip, &reference.thumb, thumb_opts, scratch).ok()?;
            // thumb_ik leaves the frames of its answer in `scratch`.
            let rot = *scratch.thumb[4].rotation.matrix();
            Some((rot, Posture::Thumb(ik.joints)))
        }
        Some(k) => {
            let ik = model.finger_ik(f, tip, reference.fingers[k].abd).ok()?;
            let frame = waldo_hand::ik::finger_tip_frame(model, f, &ik.joints);
            Some((*frame.rotation.matrix(), Posture::Finger(ik.joints)))
        }
    }
}

/// One digit's joint angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Posture {
    Thumb(ThumbJoints),
    Finger(FingerJoints),
}

impl Posture {
    /// Write these angles into a whole-hand posture.
    pub fn store(&self, f: Finger, into: &mut HandJoints) {
        match (self, f.parallel_index()) {
            (Posture::Thumb(j), None) => into.thumb = *j,
            (Posture::Finger(j), Some(k)) => into.fingers[k] = *j,
            _ => {}
        }
    }
}

/// A capsule: the segment from `a` to `b` swept by a ball of `radius`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    pub a: Point3<f64>,
    pub b: Point3<f64>,
    pub radius: f64,
}

/// The cylisphere fingers of a posture (Sec. 6.2): per digit, thumb first, the capsules
/// over its bones from the base — for the thumb TR→ABD→MPJ→IJ→tip, for the others the
/// metacarpal (base → knuckle) and the three phalanges. The last capsule of each digit
/// ends in the fingertip cap, the only part that touches the object.
pub fn cylispheres(model: &HandModel, joints: &HandJoints, r: f64, data: &mut HandData) -> [[Capsule; 4]; 5] {
    model.forward(data, joints);
    let o = |fr: &waldo_hand::Frame| Point3::from(fr.translation.vector);
    let cap = |a, b| Capsule { a, b, radius: r };
    let t = &data.thumb;
    let mut out = [[cap(Point3::origin(), Point3::origin()); 4]; 5];
    out[0] = [cap(o(&t[0]), o(&t[1])), cap(o(&t[1]), o(&t[2])), cap(o(&t[2]), o(&t[3])), cap(o(&t[3]), o(&t[4]))];
    for k in 0..4 {
        let fr = &data.fingers[k];
        let base = Point3::new(0.0, 0.0, fr[0].translation.vector.z);
        out[k + 1] = [cap(base, o(&fr[0])), cap(o(&fr[1]), o(&fr[2])), cap(o(&fr[2]), o(&fr[3])), cap(o(&fr[3]), o(&fr[4]))];
    }
    out
}
