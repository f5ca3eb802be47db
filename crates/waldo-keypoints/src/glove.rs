//! Fitted joint angles as a glove's recording: a hand profile whose sensor model gives
//! back the fitted joints exactly, and the sensor values of each frame under it
//! (docs/keypoints.md).
//!
//! Under the profile every sensed joint is its own sensor (offset 0, gain 1, no cross
//! gains), except where the glove's sensor model ties joints (docs/hand.md, "Sensor model: from glove sensors to joint angles"):
//! MCtwist = c0 + c_tr·TR + c_abd·ABD (its offset and two cross gains), and the abduction
//! chain from the ring, whose own abduction is held (gain 0, offset the held angle) so
//! that the pinky–ring sensor carries the little finger's abduction alone.

use std::fmt::Write as _;

use waldo_hand::{Finger, GloveRecord, HandJoints, HandProfile, Sensor, SENSOR_NAMES};

/// The profile with `geometry`'s lengths and base_z whose sensor model maps
/// [`glove_record`]'s values back to the fitted joints.
pub fn exact_profile(geometry: &HandProfile, mctwist: [f64; 3], ring_abd: f64) -> HandProfile {
    let mut p = *geometry;
    let t = &mut p.thumb;
    t.offset.tr = 0.0;
    t.offset.abd = 0.0;
    t.offset.mpj = 0.0;
    t.offset.ij = 0.0;
    t.offset.mctwist = mctwist[0];
    t.gain.tr = 1.0;
    t.gain.abd = 1.0;
    t.gain.mpj = 1.0;
    t.gain.ij = 1.0;
    t.cross.tr_abd = 0.0;
    t.cross.abd_tr = 0.0;
    t.cross.mctwist_tr = mctwist[1];
    t.cross.mctwist_abd = mctwist[2];
    for f in Finger::PARALLEL {
        let fp = p.finger_mut(f);
        fp.offset.mpj = 0.0;
        fp.offset.pij = 0.0;
        fp.offset.dij = 0.0;
        fp.offset.abd = 0.0;
        fp.gain.mpj = 1.0;
        fp.gain.pij = 1.0;
        fp.gain.dij = 1.0;
        fp.gain.abd = 1.0;
    }
    p.ring.offset.abd = ring_abd;
    p.ring.gain.abd = 0.0;
    p
}

/// The sensor values of fitted joints under [`exact_profile`] (`ring_abd` the held ring
/// abduction). The palm arch and wrist sensors, which the model does not use, are 0.
pub fn glove_record(j: &HandJoints, ring_abd: f64) -> GloveRecord {
    use Sensor::*;
    let mut s = GloveRecord::default();
    s.set(ThumbRotation, j.thumb.tr);
    s.set(ThumbIndexAbduction, j.thumb.abd);
    s.set(ThumbMpj, j.thumb.mpj);
    s.set(ThumbIj, j.thumb.ij);
    for k in 0..4 {
        let [m, p, d] = Sensor::flexion(k);
        s.set(m, j.fingers[k].mpj);
        s.set(p, j.fingers[k].pij);
        s.set(d, j.fingers[k].dij);
    }
    let [index, middle, _, pinky] = j.fingers.map(|f| f.abd);
    s.set(PinkyRingAbduction, pinky - ring_abd);
    s.set(RingMiddleAbduction, middle - ring_abd);
    s.set(MiddleIndexAbduction, index - middle);
    s
}

/// One row of a glove-equivalent recording.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GloveLine {
    /// The keypoint frame's number and time (s).
    pub frame: u64,
    pub t: f64,
    pub record: GloveRecord,
    /// Whether the frame was a tracker jump (its joints are the previous frame's).
    pub rejected: bool,
    /// The fit's RMS keypoint error (mm), when fitted.
    pub rms_mm: Option<f64>,
}

/// The glove CSV text (docs/formats.md): `frame,t`, the 22 sensors in order, then
/// `rejected` (0 or 1) and `fit_rms_mm` (empty for a rejected frame), numbers in Rust's
/// shortest round-trip form. Glove readers ignore the extra columns.
pub fn glove_csv(lines: &[GloveLine]) -> String {
    let mut s = String::with_capacity(64 + lines.len() * 400);
    s.push_str("frame,t");
    for n in SENSOR_NAMES {
        s.push(',');
        s.push_str(n);
    }
    s.push_str(",rejected,fit_rms_mm\n");
    for l in lines {
        let _ = write!(s, "{},{}", l.frame, l.t);
        for v in l.record.0 {
            let _ = write!(s, ",{v}");
        }
        let _ = write!(s, ",{},", u8::from(l.rejected));
        if let Some(r) = l.rms_mm {
            let _ = write!(s, "{r}");
        }
        s.push('\n');
    }
    s
}
