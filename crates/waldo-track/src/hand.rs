//! The virtual hand (Sec. 6.2): the hand model that touches the object, kept apart
//! from the commanded hand that the glove measures.
//!
//! Its fingers are cylispheres — capsules of radius r over the bones between the joint
//! frames — of which only the fingertip's spherical cap (radius r about the fingertip
//! point) touches the object (docs/formats.md, scene); the other capsules are for
//! display. Its posture comes from the inverse kinematics of Sec. 4.3 for the virtual
//! fingertip point: unique for the index..pinky (DIJ = 2/3 PIJ), and for the redundant
//! thumb the posture nearest a reference (the previous virtual posture).

use nalgebra::{Matrix3, Point3};
use waldo_hand::{
    finger_ik, forward_kinematics, thumb_ik, Finger, FingerJoints, HandData, HandJoints, HandModel, ThumbIkOptions,
    ThumbJoints,
};

use crate::model::{ThumbReference, TrackModel};
use crate::state::TrackState;

/// The parallel fingers' inverse kinematics of Sec. 4.3.1 (`waldo_hand::finger_ik`) with
/// the tip frame's orientation the rolling search needs; the rolling search calls it
/// several times per finger and record.
#[derive(Debug, Clone)]
pub struct FingerSolver {
    model: HandModel,
}

impl FingerSolver {
    /// For a hand model.
    pub fn new(model: &HandModel) -> Self {
        FingerSolver { model: model.clone() }
    }

    /// Joints and tip orientation (base frame) for the tip point `tip` of parallel
    /// finger `f`, or `None` when it is out of reach.
    #[inline]
    pub fn solve(&self, f: Finger, tip: &Point3<f64>, last_abd: f64) -> Option<(Matrix3<f64>, FingerJoints)> {
        f.parallel_index()?;
        let ik = finger_ik(&self.model, f, tip, last_abd).ok()?;
        Some((ik.tip_rotation(), ik.joints))
    }
}

/// The fingertip orientation (base frame) and posture that put `f`'s tip at `tip`,
/// or `None` when it is out of reach. `reference` supplies the thumb's reference posture
/// and the abduction kept at a degenerate parallel-finger target; `scratch` is the
/// thumb IK's workspace.
pub fn place_tip(
    model: &HandModel,
    solver: &FingerSolver,
    f: Finger,
    tip: &Point3<f64>,
    reference: &HandJoints,
    thumb_opts: &ThumbIkOptions,
    scratch: &mut HandData,
) -> Option<(Matrix3<f64>, Posture)> {
    match f.parallel_index() {
        None => {
            let ik = thumb_ik(model, tip, &reference.thumb, thumb_opts, scratch).ok()?;
            // thumb_ik leaves the frames of its answer in `scratch`.
            let rot = *scratch.thumb[4].rotation.matrix();
            Some((rot, Posture::Thumb(ik.joints)))
        }
        Some(k) => {
            let (rot, joints) = solver.solve(f, tip, reference.fingers[k].abd)?;
            Some((rot, Posture::Finger(joints)))
        }
    }
}

/// The reference posture of the virtual hand's IK in this step.
pub(crate) fn ik_reference(m: &TrackModel, d: &TrackState) -> HandJoints {
    let mut j = d.start_virtual_joints;
    if m.options.thumb_reference == ThumbReference::Commanded {
        j.thumb = d.commanded_joints.thumb;
    }
    j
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
    forward_kinematics(model, data, joints);
    let o = |fr: &waldo_hand::Frame| Point3::from(fr.translation.vector);
    let cap = |a, b| Capsule { a, b, radius: r };
    let t = &data.thumb;
    let mut out = [[cap(Point3::origin(), Point3::origin()); 4]; 5];
    out[0] = [cap(o(&t[0]), o(&t[1])), cap(o(&t[1]), o(&t[2])), cap(o(&t[2]), o(&t[3])), cap(o(&t[3]), o(&t[4]))];
    for k in 0..4 {
        let fr = &data.fingers[k];
        let base = Point3::new(0.0, 0.0, fr[0].translation.vector.z);
        out[k + 1] =
            [cap(base, o(&fr[0])), cap(o(&fr[1]), o(&fr[2])), cap(o(&fr[2]), o(&fr[3])), cap(o(&fr[3]), o(&fr[4]))];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use waldo_hand::HandProfile;

    #[test]
    fn the_solver_gives_finger_ik_and_its_tip_frame() {
        let model = HandModel::new(HandProfile::default());
        let solver = FingerSolver::new(&model);
        let mut data = HandData::new();
        let mut checked = 0;
        for f in Finger::PARALLEL {
            for i in 0..400 {
                let t = i as f64 * 0.61803398875;
                let j = FingerJoints {
                    abd: 0.5 * (t * 1.3).sin(),
                    mpj: 0.7 + 0.8 * (t * 0.7).sin(),
                    pij: 0.9 + 0.8 * (t * 1.1).cos(),
                    dij: 0.0,
                };
                let j = FingerJoints { dij: j.pij * 2.0 / 3.0, pij: j.pij.max(0.0), ..j };
                let mut hj = HandJoints::default();
                hj.fingers[f.parallel_index().unwrap()] = j;
                forward_kinematics(&model, &mut data, &hj);
                let tip = data.tip(f);
                let Ok(ik) = finger_ik(&model, f, &tip, 0.0) else { continue };
                let frame = waldo_hand::finger_tip_frame(&model, f, &ik.joints);
                let (rot, fast) = solver.solve(f, &tip, 0.0).expect("reachable for finger_ik, so for this");
                let a = ik.joints.to_array();
                let b = fast.to_array();
                for k in 0..4 {
                    assert!((a[k] - b[k]).abs() < 1e-9, "{f} {k}: {} vs {}", a[k], b[k]);
                }
                assert!((frame.rotation.matrix() - rot).norm() < 1e-9);
                checked += 1;
            }
        }
        assert!(checked > 1000);
        assert!(solver.solve(Finger::Index, &Point3::new(400.0, 0.0, 0.0), 0.0).is_none());
    }
}
