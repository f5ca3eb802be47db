//! The 22-sensor CyberGlove record and the sensor → joint model (Eq. 4-10, 4-12, B-3;
//! docs/hand.md and docs/formats.md).

use serde::{Deserialize, Serialize};

use crate::profile::HandProfile;

/// The 22 CyberGlove sensors, in the glove CSV's order (docs/formats.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(usize)]
pub enum Sensor {
    ThumbRotation,
    ThumbMpj,
    ThumbIj,
    ThumbIndexAbduction,
    IndexMpj,
    IndexPij,
    IndexDij,
    MiddleMpj,
    MiddlePij,
    MiddleDij,
    MiddleIndexAbduction,
    RingMpj,
    RingPij,
    RingDij,
    RingMiddleAbduction,
    PinkyMpj,
    PinkyPij,
    PinkyDij,
    PinkyRingAbduction,
    PalmArch,
    WristPitch,
    WristYaw,
}

/// Number of glove sensors.
pub const SENSOR_COUNT: usize = 22;

/// The largest magnitude of a raw sensor value waldo reads. A CyberGlove reports bytes or
/// 12-bit counts; far beyond them, a joint angle θ + g·s stays finite under any profile
/// ([`crate::MAX_PROFILE_ANGLE`] bounds θ and g), and so does every position made of it.
pub const MAX_RAW_SENSOR: f64 = 1e9;

/// The largest known fingertip separation of a separation test (mm): ten metres, beyond
/// any rod a hand holds; the regression's sums of squares stay finite below it.
pub const MAX_SEPARATION_MM: f64 = 1e4;

/// Column names of the sensors, in [`Sensor`] order.
pub const SENSOR_NAMES: [&str; SENSOR_COUNT] = [
    "thumb_rotation",
    "thumb_mpj",
    "thumb_ij",
    "thumb_index_abduction",
    "index_mpj",
    "index_pij",
    "index_dij",
    "middle_mpj",
    "middle_pij",
    "middle_dij",
    "middle_index_abduction",
    "ring_mpj",
    "ring_pij",
    "ring_dij",
    "ring_middle_abduction",
    "pinky_mpj",
    "pinky_pij",
    "pinky_dij",
    "pinky_ring_abduction",
    "palm_arch",
    "wrist_pitch",
    "wrist_yaw",
];

impl Sensor {
    /// Every sensor, in order.
    pub const ALL: [Sensor; SENSOR_COUNT] = [
        Sensor::ThumbRotation,
        Sensor::ThumbMpj,
        Sensor::ThumbIj,
        Sensor::ThumbIndexAbduction,
        Sensor::IndexMpj,
        Sensor::IndexPij,
        Sensor::IndexDij,
        Sensor::MiddleMpj,
        Sensor::MiddlePij,
        Sensor::MiddleDij,
        Sensor::MiddleIndexAbduction,
        Sensor::RingMpj,
        Sensor::RingPij,
        Sensor::RingDij,
        Sensor::RingMiddleAbduction,
        Sensor::PinkyMpj,
        Sensor::PinkyPij,
        Sensor::PinkyDij,
        Sensor::PinkyRingAbduction,
        Sensor::PalmArch,
        Sensor::WristPitch,
        Sensor::WristYaw,
    ];

    /// The sensor's CSV column name.
    pub fn name(self) -> &'static str {
        SENSOR_NAMES[self as usize]
    }

    /// The sensor with this column name.
    pub fn from_name(name: &str) -> Option<Sensor> {
        SENSOR_NAMES.iter().position(|n| *n == name).map(|i| Sensor::ALL[i])
    }

    /// The flexion sensors (mpj, pij, dij) of parallel finger `k` (index 0 .. pinky 3).
    pub fn flexion(k: usize) -> [Sensor; 3] {
        let base = [4, 7, 11, 15][k];
        [Sensor::ALL[base], Sensor::ALL[base + 1], Sensor::ALL[base + 2]]
    }
}

/// One glove record: the 22 raw sensor values. Raw values have no natural zero.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct GloveRecord(pub [f64; SENSOR_COUNT]);

impl GloveRecord {
    /// The raw value of one sensor.
    #[inline]
    pub fn get(&self, s: Sensor) -> f64 {
        self.0[s as usize]
    }
    /// Set one sensor's raw value.
    #[inline]
    pub fn set(&mut self, s: Sensor, v: f64) {
        self.0[s as usize] = v;
    }
}

/// Thumb joint angles (rad): TR, ABD, the unsensed MCtwist, MPJ, IJ (the chain order of
/// Appendix A.1).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ThumbJoints {
    pub tr: f64,
    pub abd: f64,
    pub mctwist: f64,
    pub mpj: f64,
    pub ij: f64,
}

impl ThumbJoints {
    /// As an array in chain order (tr, abd, mctwist, mpj, ij).
    pub fn to_array(self) -> [f64; 5] {
        [self.tr, self.abd, self.mctwist, self.mpj, self.ij]
    }
    /// From an array in chain order.
    pub fn from_array(a: [f64; 5]) -> Self {
        ThumbJoints { tr: a[0], abd: a[1], mctwist: a[2], mpj: a[3], ij: a[4] }
    }
}

/// Joint angles of a parallel finger (rad), chain order of Appendix A.2.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FingerJoints {
    pub abd: f64,
    pub mpj: f64,
    pub pij: f64,
    pub dij: f64,
}

impl FingerJoints {
    /// As an array in chain order (abd, mpj, pij, dij).
    pub fn to_array(self) -> [f64; 4] {
        [self.abd, self.mpj, self.pij, self.dij]
    }
    /// From an array in chain order.
    pub fn from_array(a: [f64; 4]) -> Self {
        FingerJoints { abd: a[0], mpj: a[1], pij: a[2], dij: a[3] }
    }
}

/// Every joint angle of the hand: the thumb and the four parallel fingers (index first).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct HandJoints {
    pub thumb: ThumbJoints,
    pub fingers: [FingerJoints; 4],
}

impl HandJoints {
    /// Whether every angle is finite.
    pub fn is_finite(&self) -> bool {
        self.thumb.to_array().iter().all(|v| v.is_finite())
            && self.fingers.iter().all(|f| f.to_array().iter().all(|v| v.is_finite()))
    }
}

const RING: usize = 2;

/// The sensor → joint model (Eq. 4-10, 4-12 and B-3 as corrected in docs/thesis-corrections.md):
/// the thumb's cross gains, the unsensed MCtwist, and the abduction chain from the ring.
pub fn joints_from_sensors(p: &HandProfile, s: &GloveRecord) -> HandJoints {
    use Sensor::*;
    let decoupled;
    let s = if p.coupling.is_zero() {
        s
    } else {
        decoupled = decouple(p, s);
        &decoupled
    };
    let t = &p.thumb;
    let s_tr = s.get(ThumbRotation);
    let s_abd = s.get(ThumbIndexAbduction);
    let thumb = ThumbJoints {
        tr: t.offset.tr + t.gain.tr * s_tr + t.cross.tr_abd * s_abd,
        abd: t.offset.abd + t.gain.abd * s_abd + t.cross.abd_tr * s_tr, // B-3, corrected
        mctwist: t.offset.mctwist + t.cross.mctwist_abd * s_abd + t.cross.mctwist_tr * s_tr,
        mpj: t.offset.mpj + t.gain.mpj * s.get(ThumbMpj),
        ij: t.offset.ij + t.gain.ij * s.get(ThumbIj),
    };
    let fp = [&p.index, &p.middle, &p.ring, &p.pinky];
    let mut fingers = [FingerJoints::default(); 4];
    for (k, f) in fp.iter().enumerate() {
        let [m, pi, d] = Sensor::flexion(k);
        fingers[k].mpj = f.offset.mpj + f.gain.mpj * s.get(m);
        fingers[k].pij = f.offset.pij + f.gain.pij * s.get(pi);
        fingers[k].dij = f.offset.dij + f.gain.dij * s.get(d);
    }
    // Sec. 4.2.2.2: the ring's abduction is absolute, the others chain from it.
    let s_pr = s.get(PinkyRingAbduction);
    let ring_abd = p.ring.offset.abd + p.ring.gain.abd * s_pr;
    let middle_abd = ring_abd + p.middle.offset.abd + p.middle.gain.abd * s.get(RingMiddleAbduction);
    fingers[0].abd = middle_abd + p.index.offset.abd + p.index.gain.abd * s.get(MiddleIndexAbduction);
    fingers[1].abd = middle_abd;
    fingers[RING].abd = ring_abd;
    fingers[3].abd = ring_abd + p.pinky.offset.abd + p.pinky.gain.abd * s_pr;
    HandJoints { thumb, fingers }
}

/// The abduction sensors and the MPJ sensors whose mean each reads (the thumb–index
/// sensor the index's alone), in [`crate::GloveCoupling`] order.
pub const COUPLED_SENSORS: [(Sensor, [Sensor; 2]); 4] = [
    (Sensor::ThumbIndexAbduction, [Sensor::IndexMpj, Sensor::IndexMpj]),
    (Sensor::MiddleIndexAbduction, [Sensor::IndexMpj, Sensor::MiddleMpj]),
    (Sensor::RingMiddleAbduction, [Sensor::MiddleMpj, Sensor::RingMpj]),
    (Sensor::PinkyRingAbduction, [Sensor::RingMpj, Sensor::PinkyMpj]),
];

/// The record the linear sensor model reads under a profile's glove coupling: each
/// abduction sensor less its coupling times the mean of its neighbours' MPJ sensors
/// (docs/hand.md, "Glove coupling"). The identity when the coupling is zero.
pub fn decouple(p: &HandProfile, s: &GloveRecord) -> GloveRecord {
    let mut out = *s;
    for ((abd, [a, b]), c) in COUPLED_SENSORS.iter().zip(p.coupling.as_array()) {
        out.set(*abd, s.get(*abd) - c * 0.5 * (s.get(*a) + s.get(*b)));
    }
    out
}

/// The inverse of [`decouple`]: the raw record whose decoupled values are `s`.
pub fn recouple(p: &HandProfile, s: &GloveRecord) -> GloveRecord {
    let mut out = *s;
    for ((abd, [a, b]), c) in COUPLED_SENSORS.iter().zip(p.coupling.as_array()) {
        out.set(*abd, s.get(*abd) + c * 0.5 * (s.get(*a) + s.get(*b)));
    }
    out
}

/// Each sensor's joint angle per raw unit under a profile, in magnitude: its own gain
/// (the thumb's diagonal ones, without the cross gains), the abduction sensors' the
/// gain of the joint they chain into (Sec. 4.2.2.2), 1 for the sensors the model does
/// not use and for a zero gain.
pub fn sensor_gains(p: &HandProfile) -> [f64; SENSOR_COUNT] {
    use Sensor::*;
    let mut g = [1.0; SENSOR_COUNT];
    g[ThumbRotation as usize] = p.thumb.gain.tr;
    g[ThumbMpj as usize] = p.thumb.gain.mpj;
    g[ThumbIj as usize] = p.thumb.gain.ij;
    g[ThumbIndexAbduction as usize] = p.thumb.gain.abd;
    for (k, f) in [&p.index, &p.middle, &p.ring, &p.pinky].iter().enumerate() {
        let [m, pi, d] = Sensor::flexion(k);
        g[m as usize] = f.gain.mpj;
        g[pi as usize] = f.gain.pij;
        g[d as usize] = f.gain.dij;
    }
    g[MiddleIndexAbduction as usize] = p.index.gain.abd;
    g[RingMiddleAbduction as usize] = p.middle.gain.abd;
    g[PinkyRingAbduction as usize] = p.ring.gain.abd;
    g.map(|x: f64| if x.abs() > 1e-9 { x.abs() } else { 1.0 })
}

/// Why joint angles cannot be turned back into sensor values.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SensorInverseError {
    #[error("the profile's gain `{0}` is zero, so that joint cannot be inverted")]
    ZeroGain(&'static str),
    #[error("the thumb's TR and ABD gains and cross gains are singular (gain_tr·gain_abd = tr_abd·abd_tr)")]
    SingularThumb,
}

/// The inverse of [`joints_from_sensors`] for the sensed degrees of freedom: the sensor
/// values that produce these joint angles under the profile. The thumb's MCtwist and the
/// pinky's abduction are functions of other sensors and are not free: the joints given
/// for them are ignored (the result reproduces the model's own values). The palm arch and
/// wrist sensors, which the model does not use, are set to `unused`.
pub fn sensors_from_joints(
    p: &HandProfile,
    j: &HandJoints,
    unused: [f64; 3],
) -> Result<GloveRecord, SensorInverseError> {
    use Sensor::*;
    let mut s = GloveRecord::default();
    let t = &p.thumb;
    // [tr - θtr; abd - θabd] = [[g_tr, g_tr_abd], [g_abd_tr, g_abd]] [s_tr; s_abd]
    let det = t.gain.tr * t.gain.abd - t.cross.tr_abd * t.cross.abd_tr;
    if det == 0.0 || !det.is_finite() {
        return Err(SensorInverseError::SingularThumb);
    }
    let a = j.thumb.tr - t.offset.tr;
    let b = j.thumb.abd - t.offset.abd;
    s.set(ThumbRotation, (t.gain.abd * a - t.cross.tr_abd * b) / det);
    s.set(ThumbIndexAbduction, (t.gain.tr * b - t.cross.abd_tr * a) / det);
    let inv = |v: f64, off: f64, g: f64, name: &'static str| {
        if g == 0.0 {
            Err(SensorInverseError::ZeroGain(name))
        } else {
            Ok((v - off) / g)
        }
    };
    s.set(ThumbMpj, inv(j.thumb.mpj, t.offset.mpj, t.gain.mpj, "thumb.gain.mpj")?);
    s.set(ThumbIj, inv(j.thumb.ij, t.offset.ij, t.gain.ij, "thumb.gain.ij")?);
    const NAMES: [[&str; 4]; 4] = [
        ["index.gain.mpj", "index.gain.pij", "index.gain.dij", "index.gain.abd"],
        ["middle.gain.mpj", "middle.gain.pij", "middle.gain.dij", "middle.gain.abd"],
        ["ring.gain.mpj", "ring.gain.pij", "ring.gain.dij", "ring.gain.abd"],
        ["pinky.gain.mpj", "pinky.gain.pij", "pinky.gain.dij", "pinky.gain.abd"],
    ];
    let fp = [&p.index, &p.middle, &p.ring, &p.pinky];
    for (k, f) in fp.iter().enumerate() {
        let [m, pi, d] = Sensor::flexion(k);
        let fj = &j.fingers[k];
        s.set(m, inv(fj.mpj, f.offset.mpj, f.gain.mpj, NAMES[k][0])?);
        s.set(pi, inv(fj.pij, f.offset.pij, f.gain.pij, NAMES[k][1])?);
        s.set(d, inv(fj.dij, f.offset.dij, f.gain.dij, NAMES[k][2])?);
    }
    let ring_abd = j.fingers[RING].abd;
    let middle_abd = j.fingers[1].abd;
    let index_abd = j.fingers[0].abd;
    s.set(PinkyRingAbduction, inv(ring_abd, p.ring.offset.abd, p.ring.gain.abd, NAMES[2][3])?);
    s.set(RingMiddleAbduction, inv(middle_abd - ring_abd, p.middle.offset.abd, p.middle.gain.abd, NAMES[1][3])?);
    s.set(MiddleIndexAbduction, inv(index_abd - middle_abd, p.index.offset.abd, p.index.gain.abd, NAMES[0][3])?);
    s.set(PalmArch, unused[0]);
    s.set(WristPitch, unused[1]);
    s.set(WristYaw, unused[2]);
    Ok(if p.coupling.is_zero() { s } else { recouple(p, &s) })
}

/// The MCtwist that the sensor model ties to given TR and ABD angles (Eq. 4-12): both
/// sensors follow from (TR, ABD) through the 2 × 2 gain matrix, and MCtwist from the
/// sensors. Returns (mctwist, ∂/∂tr, ∂/∂abd), or `None` when the gain matrix is singular.
pub fn thumb_mctwist_of(p: &HandProfile, tr: f64, abd: f64) -> Option<(f64, f64, f64)> {
    let t = &p.thumb;
    let det = t.gain.tr * t.gain.abd - t.cross.tr_abd * t.cross.abd_tr;
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let (a, b) = (tr - t.offset.tr, abd - t.offset.abd);
    let s_tr = (t.gain.abd * a - t.cross.tr_abd * b) / det;
    let s_abd = (t.gain.tr * b - t.cross.abd_tr * a) / det;
    let tw = t.offset.mctwist + t.cross.mctwist_abd * s_abd + t.cross.mctwist_tr * s_tr;
    let d_tr = (t.cross.mctwist_tr * t.gain.abd - t.cross.mctwist_abd * t.cross.abd_tr) / det;
    let d_abd = (t.cross.mctwist_abd * t.gain.tr - t.cross.mctwist_tr * t.cross.tr_abd) / det;
    Some((tw, d_tr, d_abd))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn some_profile() -> HandProfile {
        let mut p = HandProfile::default();
        p.thumb.cross = crate::profile::ThumbCross { tr_abd: 0.11, abd_tr: -0.07, mctwist_abd: 0.3, mctwist_tr: -0.2 };
        p.middle.offset.abd = -0.05;
        p.ring.gain.abd = 0.9;
        p
    }

    #[test]
    fn names_are_the_spec_order() {
        assert_eq!(Sensor::ALL.len(), SENSOR_COUNT);
        for (i, s) in Sensor::ALL.iter().enumerate() {
            assert_eq!(*s as usize, i);
            assert_eq!(Sensor::from_name(s.name()), Some(*s));
        }
        assert_eq!(Sensor::flexion(2), [Sensor::RingMpj, Sensor::RingPij, Sensor::RingDij]);
    }

    #[test]
    fn thumb_cross_gains_and_abduction_chain() {
        let p = some_profile();
        let mut s = GloveRecord::default();
        s.set(Sensor::ThumbRotation, 0.5);
        s.set(Sensor::ThumbIndexAbduction, 0.25);
        s.set(Sensor::PinkyRingAbduction, 0.1);
        s.set(Sensor::RingMiddleAbduction, 0.2);
        s.set(Sensor::MiddleIndexAbduction, 0.3);
        let j = joints_from_sensors(&p, &s);
        let t = &p.thumb;
        assert_eq!(j.thumb.tr, t.offset.tr + t.gain.tr * 0.5 + 0.11 * 0.25);
        assert_eq!(j.thumb.abd, t.offset.abd + t.gain.abd * 0.25 - 0.07 * 0.5);
        assert_eq!(j.thumb.mctwist, t.offset.mctwist + 0.3 * 0.25 - 0.2 * 0.5);
        let ring = p.ring.offset.abd + 0.9 * 0.1;
        let middle = ring + p.middle.offset.abd + p.middle.gain.abd * 0.2;
        let index = middle + p.index.offset.abd + p.index.gain.abd * 0.3;
        let pinky = ring + p.pinky.offset.abd + p.pinky.gain.abd * 0.1;
        assert_eq!(j.fingers[2].abd, ring);
        assert_eq!(j.fingers[1].abd, middle);
        assert_eq!(j.fingers[0].abd, index);
        assert_eq!(j.fingers[3].abd, pinky);
    }

    #[test]
    fn sensor_joint_sensor_round_trip() {
        let p = some_profile();
        let mut s = GloveRecord::default();
        for (i, v) in s.0.iter_mut().enumerate() {
            *v = 0.37 * i as f64 - 2.0 + (i as f64).sin();
        }
        let j = joints_from_sensors(&p, &s);
        let unused = [s.0[19], s.0[20], s.0[21]];
        let back = sensors_from_joints(&p, &j, unused).unwrap();
        for i in 0..SENSOR_COUNT {
            assert!((back.0[i] - s.0[i]).abs() < 1e-12, "{}: {} vs {}", SENSOR_NAMES[i], back.0[i], s.0[i]);
        }
        // And joint → sensor → joint for the sensed joints.
        assert!((joints_from_sensors(&p, &back).thumb.mctwist - j.thumb.mctwist).abs() < 1e-12);
    }
}
