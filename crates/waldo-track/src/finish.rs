//! Step F of Sec. 6.3.5: final contacts ⇒ virtual postures (the finger IK of Sec. 4.3,
//! or another hand's [`TipFrames`]), virtual tips, fingertip contact points (ᵗⁱᵖc of
//! Eq. 6-5), the pushing set and the spring forces (Eq. 6-1) at the final pose; the
//! pose, tips and forces checked finite before the step is published
//! ([`TrackState::record`]).

use nalgebra::{Point3, Vector3};
use waldo_hand::{Finger, HandJoints};

use crate::error::TrackError;
use crate::hand::{ik_reference, place_tip};
use crate::model::{TipFrames, TrackModel};
use crate::pose::pushes;
use crate::state::TrackState;

/// Step F: virtual postures and tips for the final contacts, the pushing set and the
/// spring forces at the final pose; everything checked finite.
pub fn finish(m: &TrackModel, d: &mut TrackState) -> Result<(), TrackError> {
    place_virtual_fingers(m, d, false);
    for i in 0..5 {
        let c = d.commanded[i];
        let pushing = d.fingers[i].contact && pushes(m, &d.pose, &c, 0.0);
        let st = &mut d.fingers[i];
        st.pushing = pushing;
        st.force = if pushing { (c - d.virtual_tips[i]) * m.scene.stiffness } else { Vector3::zeros() };
    }
    let t = d.pose.translation.vector;
    let q = d.pose.rotation.quaternion();
    if !(t.iter().all(|v| v.is_finite()) && q.coords.iter().all(|v| v.is_finite())) {
        return Err(TrackError::NonFiniteState { what: "object pose" });
    }
    for i in 0..5 {
        if !d.virtual_tips[i].coords.iter().all(|v| v.is_finite()) {
            return Err(TrackError::NonFiniteState { what: "virtual fingertip" });
        }
        if !d.fingers[i].force.iter().all(|v| v.is_finite()) {
            return Err(TrackError::NonFiniteState { what: "fingertip force" });
        }
    }
    Ok(())
}

/// The virtual postures for the final contacts, the virtual tips and the fingertip
/// contact points; free fingers follow the commanded hand.
pub(crate) fn place_virtual_fingers(m: &TrackModel, d: &mut TrackState, initial: bool) {
    let r = m.scene.fingertip_radius;
    let rot_t = *d.pose.rotation.to_rotation_matrix().matrix();
    if let Some(frames) = m.tip_frames.as_deref() {
        place_given_fingers(m, d, frames);
        return;
    }
    for f in Finger::ALL {
        let i = f.index();
        if d.fingers[i].contact {
            let world = d.pose * d.fingers[i].tip_obj;
            let reference = if initial { d.commanded_joints } else { ik_reference(m, d) };
            // The rolling search's last IK is usually for this very point.
            let cached = match d.ik_cache[i] {
                Some((tip, rot_w, posture)) if !initial && d.fingers[i].rolled && tip == world => {
                    Some((rot_w, posture))
                }
                _ => None,
            };
            let placed = cached.or_else(|| {
                place_tip(&m.hand, &m.fingers_ik, f, &world, &reference, &m.options.thumb_ik, &mut d.scratch)
            });
            d.ik_cache[i] = None;
            match placed {
                Some((rot_w, posture)) => {
                    posture.store(f, &mut d.virtual_joints);
                    d.fingers[i].tip_rot_obj = rot_t.transpose() * rot_w;
                }
                None => {
                    // Out of reach: keep the previous posture (its orientation, carried
                    // along with the object).
                    d.stats.ik_failures += 1;
                    copy_digit(f, &d.start_virtual_joints, &mut d.virtual_joints);
                    if d.fingers[i].acquired || d.fingers[i].slid {
                        let rot_cmd = *d.cmd_data.tip_frame(f).rotation.matrix();
                        d.fingers[i].tip_rot_obj = rot_t.transpose() * rot_cmd;
                    }
                }
            }
            d.virtual_tips[i] = world;
            let st = &mut d.fingers[i];
            // Eq. 6-5: the contact point in the fingertip frame.
            st.contact_tip = Point3::from(st.tip_rot_obj.transpose() * (-st.normal_obj * r));
        } else {
            copy_digit(f, &d.commanded_joints, &mut d.virtual_joints);
            d.virtual_tips[i] = d.commanded[i];
            let rot_cmd = *d.cmd_data.tip_frame(f).rotation.matrix();
            d.fingers[i].tip_rot_obj = rot_t.transpose() * rot_cmd;
        }
    }
}

/// [`place_virtual_fingers`] for fingertip frames given by another hand: the virtual
/// tips, their orientations (kept from before where the hand cannot reach) and the
/// fingertip contact points; free digits follow their commanded tips.
fn place_given_fingers(m: &TrackModel, d: &mut TrackState, frames: &dyn TipFrames) {
    let r = m.scene.fingertip_radius;
    let rot_t = *d.pose.rotation.to_rotation_matrix().matrix();
    for i in 0..5 {
        let world = if d.fingers[i].contact { d.pose * d.fingers[i].tip_obj } else { d.commanded[i] };
        match frames.tip_rotation(i, &world, &d.commanded[i]) {
            Some(rot_w) => d.fingers[i].tip_rot_obj = rot_t.transpose() * rot_w,
            None if d.fingers[i].contact => d.stats.ik_failures += 1,
            None => {}
        }
        d.virtual_tips[i] = world;
        let st = &mut d.fingers[i];
        // Eq. 6-5: the contact point in the fingertip frame.
        st.contact_tip = Point3::from(st.tip_rot_obj.transpose() * (-st.normal_obj * r));
    }
}

fn copy_digit(f: Finger, from: &HandJoints, to: &mut HandJoints) {
    match f.parallel_index() {
        None => to.thumb = from.thumb,
        Some(k) => to.fingers[k] = from.fingers[k],
    }
}
