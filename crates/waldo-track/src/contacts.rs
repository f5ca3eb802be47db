//! Step B of Sec. 6.3.5, contact acquisition and release (Sec. 6.3.2, Fig. 6-3): pose,
//! commanded tips ⇒ contacts acquired / released, with the hysteresis between r and 2r
//! against chatter; and `touch_at`, the placement of a finger that comes into contact
//! (also for the initial contacts and a slide).

use nalgebra::{Matrix2, Vector2, Vector3};
use waldo_scene::{Surface, SurfacePoint};

use crate::model::TrackModel;
use crate::state::{FingerState, TrackState};

/// Step B, contact acquisition and release (Sec. 6.3.2, Fig. 6-3), on the commanded
/// fingertip point of the record itself (unfiltered, [`TrackState::measured`]) against
/// the object at its new pose: a free finger comes into
/// contact when that point is inside the object or within r of its surface; a finger
/// in contact is released when it is farther than 2r. Between r and 2r nothing
/// changes (the hysteresis against chatter). Returns whether the grasp changed.
pub fn update_contacts(m: &TrackModel, d: &mut TrackState) -> bool {
    let r = m.scene.fingertip_radius;
    let mut changed = false;
    for i in 0..5 {
        if !m.options.fingers[i] {
            continue;
        }
        // The hysteresis on the record's own fingertip point (no filter lag); the
        // contact is placed where the filtered one touches.
        let measured = m.scene.object.closest_posed(&d.pose, &d.measured[i]);
        let local = d.pose.inverse_transform_point(&d.commanded[i]);
        let sp = m.scene.object.closest(&local);
        let st = &mut d.fingers[i];
        if !st.contact && measured.distance <= r {
            st.contact = true;
            st.acquired = true;
            touch_at(st, &sp, r);
            d.stats.acquisitions += 1;
            changed = true;
        } else if st.contact && measured.distance > 2.0 * r {
            st.contact = false;
            st.pushing = false;
            st.released = true;
            st.force = Vector3::zeros();
            d.stats.releases += 1;
            changed = true;
        }
    }
    changed
}

/// Place a finger in contact where its commanded tip projects onto the offset surface
/// (the nearest place where its cap touches the object): object frame.
pub(crate) fn touch_at(f: &mut FingerState, sp: &SurfacePoint, r: f64) {
    f.contact_obj = sp.point;
    f.normal_obj = sp.normal;
    f.tip_obj = sp.point + sp.normal * r;
    f.roll_b = Vector2::zeros();
    f.roll_jac = -Matrix2::identity();
}
