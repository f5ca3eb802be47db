//! The flat hand: the person lays the hand flat on a table, fingers together and the
//! thumb alongside the index, and holds it still for a second.
//!
//! Its geometry is not zero and not known (fingers hyperextend, the thumb rests where
//! it rests), but it repeats: the same person's flat hand is the same posture to about
//! half a degree at the fingers and a degree and a half at the thumb. That is what a
//! re-zero needs: the flat hand recorded once in the calibration session and again at
//! the start of a later one shows how far each sensor has moved in between
//! (`waldo_calib::rezero`).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use waldo_hand::{FingerJoints, HandJoints, ThumbJoints};

use crate::simulated::{Motion, Posture};

/// The flat hand of the default wearer (rad).
pub const FLAT: HandJoints = HandJoints {
    thumb: ThumbJoints { tr: 0.15, abd: -0.3, mctwist: 0.0, mpj: 0.1, ij: 0.1 },
    fingers: [
        FingerJoints { abd: 0.04, mpj: -0.02, pij: 0.05, dij: 0.03 },
        FingerJoints { abd: 0.0, mpj: -0.02, pij: 0.05, dij: 0.03 },
        FingerJoints { abd: -0.03, mpj: -0.02, pij: 0.05, dij: 0.03 },
        FingerJoints { abd: -0.06, mpj: -0.02, pij: 0.05, dij: 0.03 },
    ],
};

/// How a person's flat hand is drawn and how well it repeats.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatOptions {
    /// A person's own flat hand differs from [`FLAT`] by up to this, per joint (degrees).
    pub person_deg: f64,
    /// One repetition differs from the person's own by this standard deviation, per
    /// finger joint and per thumb joint (degrees).
    pub repeat_deg: (f64, f64),
    /// How long the flat hand is held (s) and the glove's rate (Hz).
    pub seconds: f64,
    pub rate_hz: f64,
}

impl Default for FlatOptions {
    fn default() -> Self {
        FlatOptions { person_deg: 4.0, repeat_deg: (0.5, 1.5), seconds: 1.0, rate_hz: 100.0 }
    }
}

/// A person's own flat hand: [`FLAT`] with each joint moved by up to `person_deg`.
pub fn draw_flat(opts: &FlatOptions, rng: &mut ChaCha8Rng) -> HandJoints {
    let mut j = FLAT;
    let d = opts.person_deg.to_radians();
    let mut u = || rng.gen_range(-d..=d);
    j.thumb.tr += u();
    j.thumb.abd += u();
    j.thumb.mpj += u();
    j.thumb.ij += u();
    for f in j.fingers.iter_mut() {
        f.abd += 0.5 * u();
        f.mpj += u();
        f.pij += 0.5 * u();
        f.dij += 0.5 * u();
    }
    j
}

/// One repetition of the flat hand held still: the person's `flat` moved by the
/// repetition's scatter, `seconds` of records at `rate_hz`.
pub fn flat_motion(flat: &HandJoints, opts: &FlatOptions, rng: &mut ChaCha8Rng) -> Motion {
    let (fd, td) = (opts.repeat_deg.0.to_radians(), opts.repeat_deg.1.to_radians());
    let mut g = |sd: f64| -> f64 {
        let z: f64 = StandardNormal.sample(rng);
        sd * z
    };
    let mut j = *flat;
    j.thumb.tr += g(td);
    j.thumb.abd += g(td);
    j.thumb.mpj += g(td);
    j.thumb.ij += g(td);
    for f in j.fingers.iter_mut() {
        f.abd += g(fd);
        f.mpj += g(fd);
        f.pij += g(fd);
        f.dij += g(fd);
    }
    let n = (opts.seconds * opts.rate_hz).round().max(1.0) as usize;
    let postures =
        (0..n).map(|k| Posture { t: k as f64 / opts.rate_hz, joints: j, pair: None, separation_mm: None }).collect();
    Motion { postures }
}
