//! The commanded hand, the first stage of every step (Sec. 6.2, the kinematics of
//! Sec. 4.1): glove record ⇒ filtered record ⇒ commanded joints ⇒ commanded tips
//! (forward kinematics under the calibrated profile, less the initial offsets), and the
//! record's own unfiltered tips, on which Step B decides contact.

use nalgebra::Point3;
use waldo_hand::{Finger, GloveRecord};

use crate::error::TrackError;
use crate::filter::TipFilter;
use crate::model::TrackModel;
use crate::state::TrackState;

/// The commanded hand: record ⇒ filtered record ⇒ commanded joints ⇒ commanded tips
/// (forward kinematics under the calibrated profile, Sec. 6.2).
pub fn commanded_hand(m: &TrackModel, d: &mut TrackState, record: &GloveRecord, dt: f64) -> Result<(), TrackError> {
    let filtered = d.filter.apply(&m.options.filter, record, dt);
    waldo_hand::forward_kinematics_record(&m.hand, &mut d.cmd_data, &filtered);
    let mut tips = [Point3::origin(); 5];
    for f in Finger::ALL {
        let p = d.cmd_data.tip(f);
        if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
            return Err(TrackError::NonFiniteTip { finger: f.name() });
        }
        tips[f.index()] = p - d.offsets[f.index()];
    }
    d.commanded_record = filtered;
    d.commanded_joints = d.cmd_data.joints;
    d.commanded = tips;
    if m.options.filter == TipFilter::None {
        d.measured = tips;
    } else {
        waldo_hand::forward_kinematics_record(&m.hand, &mut d.scratch, record);
        for f in Finger::ALL {
            let p = d.scratch.tip(f);
            if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
                return Err(TrackError::NonFiniteTip { finger: f.name() });
            }
            d.measured[f.index()] = p - d.offsets[f.index()];
        }
    }
    Ok(())
}
