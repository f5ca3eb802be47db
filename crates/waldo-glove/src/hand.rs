//! What the pinches, the grasp placement and the playback share about the wearer's hand:
//! the thumb's joint ranges, the hand's common length factor, and postures as the
//! wearer's sensor model reproduces them.

use waldo_hand::{HandJoints, HandModel, HandProfile, ParamId, ParamKind, ThumbJoints};

/// The thumb's biological joint ranges as the scripts use them (rad): TR, ABD, MPJ, IJ.
/// The thesis gives none; these bound the thumb postures of every script.
pub const THUMB_RANGES: [(f64, f64); 4] = [(-0.35, 1.75), (-0.65, 1.3), (-0.4, 1.3), (-0.4, 1.5)];

/// Whether thumb joints lie in [`THUMB_RANGES`].
pub fn thumb_in_range(j: &ThumbJoints) -> bool {
    let v = [j.tr, j.abd, j.mpj, j.ij];
    v.iter().zip(THUMB_RANGES.iter()).all(|(x, (lo, hi))| *x >= *lo && *x <= *hi)
}

/// The common length factor of a profile relative to the defaults (geometric mean of the
/// bone length ratios).
pub fn hand_scale(profile: &HandProfile) -> f64 {
    let d = HandProfile::default();
    let mut s = 0.0;
    let mut n = 0.0;
    for id in ParamId::all() {
        if id.kind() == ParamKind::Length {
            s += (profile.param(id) / d.param(id)).ln();
            n += 1.0;
        }
    }
    (s / n).exp()
}

/// A posture as the sensor model of the profile reproduces it: the sensed joints as
/// they are, the unsensed ones (MCtwist, the pinky's abduction) from the sensors.
pub(crate) fn canonical(model: &HandModel, joints: &HandJoints) -> Result<HandJoints, String> {
    let p = model.profile();
    let s = waldo_hand::sensors_from_joints(p, joints, [0.0; 3]).map_err(|e| e.to_string())?;
    Ok(waldo_hand::joints_from_sensors(p, &s))
}
