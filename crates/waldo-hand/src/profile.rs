//! The hand profile: the calibrated model of one person's hand.
//!
//! A profile holds, per digit, the angular offsets θ, the sensor gains g, the bone
//! lengths L1..L4, the thumb's four cross gains and the z offset of each parallel finger's
//! knuckle (docs/formats.md, hand profile; the defaults are Appendix B, B-7..B-10). Its file,
//! `waldo-hand/1` JSON, is read and written by [`crate::io::profile_json`].
//!
//! Besides the named fields, a profile can be seen as one flat parameter vector `p`
//! (B-1): [`HandProfile::params`], [`ParamId`], [`ParamId::rho`]. Calibration works on
//! that vector; everything else uses the named fields.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::error::HandError;
use crate::finger::Finger;

/// Offsets θ of the thumb joints (rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThumbOffset {
    pub tr: f64,
    pub mpj: f64,
    pub ij: f64,
    pub abd: f64,
    pub mctwist: f64,
}

/// Gains g of the thumb's four sensed joints (rad per sensor unit).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThumbGain {
    pub tr: f64,
    pub mpj: f64,
    pub ij: f64,
    pub abd: f64,
}

/// The thumb's cross gains (Eq. 4-12): `tr_abd` is g_TR^ABD, the gain onto the TR joint
/// from the abduction sensor; `abd_tr` onto ABD from the TR sensor; `mctwist_abd` and
/// `mctwist_tr` onto the unsensed MCtwist from the abduction and TR sensors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThumbCross {
    pub tr_abd: f64,
    pub abd_tr: f64,
    pub mctwist_abd: f64,
    pub mctwist_tr: f64,
}

/// Thumb parameters (B-2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ThumbParams {
    /// L1 (TR to ABD axis), L2 (metacarpal), L3 (proximal), L4 (distal), mm.
    pub lengths: [f64; 4],
    pub offset: ThumbOffset,
    pub gain: ThumbGain,
    pub cross: ThumbCross,
}

/// Offsets θ of a parallel finger's joints (rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FingerOffset {
    pub mpj: f64,
    pub pij: f64,
    pub dij: f64,
    pub abd: f64,
}

/// Gains g of a parallel finger's sensors (rad per sensor unit).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FingerGain {
    pub mpj: f64,
    pub pij: f64,
    pub dij: f64,
    pub abd: f64,
}

/// Parameters of the index, middle, ring or little finger (B-4..B-6).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FingerParams {
    /// L1 (metacarpal, base to knuckle), L2 (proximal), L3 (middle), L4 (distal), mm.
    pub lengths: [f64; 4],
    /// z of the knuckle in the base frame (mm); 0 for the index by definition.
    pub base_z: f64,
    pub offset: FingerOffset,
    pub gain: FingerGain,
}

/// How much each abduction sensor of the glove reads of the flexion beside it, beyond the
/// linear sensor model (docs/hand.md, "Glove coupling"): the value the model uses
/// is the raw one less `c` times the mean raw MPJ value of the knuckles on either side
/// (the index's alone for the thumb–index sensor). All zero (the default) is the linear
/// model itself; `waldo calibrate --coupling` fits them.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GloveCoupling {
    /// thumb_index_abduction, of index_mpj.
    pub thumb_index_abduction: f64,
    /// middle_index_abduction, of the mean of index_mpj and middle_mpj.
    pub middle_index_abduction: f64,
    /// ring_middle_abduction, of the mean of middle_mpj and ring_mpj.
    pub ring_middle_abduction: f64,
    /// pinky_ring_abduction, of the mean of ring_mpj and pinky_mpj.
    pub pinky_ring_abduction: f64,
}

impl GloveCoupling {
    /// The field names, in [`Self::as_array`] order.
    pub const NAMES: [&'static str; 4] =
        ["thumb_index_abduction", "middle_index_abduction", "ring_middle_abduction", "pinky_ring_abduction"];

    pub fn as_array(&self) -> [f64; 4] {
        [self.thumb_index_abduction, self.middle_index_abduction, self.ring_middle_abduction, self.pinky_ring_abduction]
    }

    pub fn from_array(c: [f64; 4]) -> Self {
        GloveCoupling {
            thumb_index_abduction: c[0],
            middle_index_abduction: c[1],
            ring_middle_abduction: c[2],
            pinky_ring_abduction: c[3],
        }
    }

    /// Whether this is the linear sensor model (no coupling).
    pub fn is_zero(&self) -> bool {
        self.as_array().iter().all(|c| *c == 0.0)
    }
}

/// The calibrated model of one person's hand.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HandProfile {
    pub thumb: ThumbParams,
    pub index: FingerParams,
    pub middle: FingerParams,
    pub ring: FingerParams,
    pub pinky: FingerParams,
    /// The glove's abduction–flexion coupling; written only when not zero.
    #[serde(default, skip_serializing_if = "GloveCoupling::is_zero")]
    pub coupling: GloveCoupling,
}

impl Default for HandProfile {
    /// The thesis's Appendix B defaults (B-7..B-10); `base_z` and the little finger are
    /// waldo's (docs/formats.md).
    fn default() -> Self {
        let parallel = |lengths: [f64; 4], base_z: f64| FingerParams {
            lengths,
            base_z,
            offset: FingerOffset { mpj: 0.0, pij: 0.0, dij: 0.0, abd: 0.1 },
            gain: FingerGain { mpj: 0.8, pij: 1.0, dij: 0.8, abd: 1.0 },
        };
        HandProfile {
            thumb: ThumbParams {
                lengths: [10.0, 40.2, 32.1, 28.1],
                offset: ThumbOffset { tr: 0.0, mpj: -0.2, ij: -0.4, abd: -0.4, mctwist: 0.52 },
                gain: ThumbGain { tr: 1.0, mpj: 1.0, ij: 0.7, abd: 1.0 },
                cross: ThumbCross { tr_abd: 0.0, abd_tr: 0.0, mctwist_abd: 0.0, mctwist_tr: 0.0 },
            },
            index: parallel([88.0, 43.5, 24.7, 19.7], 0.0),
            middle: parallel([88.0, 45.1, 29.7, 26.4], -20.0),
            ring: parallel([88.0, 43.5, 24.7, 19.7], -38.0),
            pinky: parallel([80.0, 35.0, 20.0, 18.0], -54.0),
            coupling: GloveCoupling::default(),
        }
    }
}

impl HandProfile {
    /// The parameters of a parallel finger.
    ///
    /// # Panics
    /// For [`Finger::Thumb`], which has [`ThumbParams`] instead.
    pub fn finger(&self, f: Finger) -> &FingerParams {
        match f {
            Finger::Index => &self.index,
            Finger::Middle => &self.middle,
            Finger::Ring => &self.ring,
            Finger::Pinky => &self.pinky,
            Finger::Thumb => panic!("the thumb has ThumbParams, not FingerParams"),
        }
    }

    /// Mutable access to a parallel finger's parameters (panics for the thumb).
    pub fn finger_mut(&mut self, f: Finger) -> &mut FingerParams {
        match f {
            Finger::Index => &mut self.index,
            Finger::Middle => &mut self.middle,
            Finger::Ring => &mut self.ring,
            Finger::Pinky => &mut self.pinky,
            Finger::Thumb => panic!("the thumb has ThumbParams, not FingerParams"),
        }
    }

    /// Check every number: finite, lengths not negative, the index's `base_z` zero.
    pub fn validate(&self) -> Result<(), HandError> {
        for id in ParamId::all() {
            let v = self.param(id);
            if !v.is_finite() {
                return Err(profile_err(id.field(), format!("must be a finite number, got {v}")));
            }
            // A zero length (a bone the hand lacks, or -0.0) is allowed: only negative
            // lengths are refused (docs/formats.md).
            if id.kind() == ParamKind::Length && v < 0.0 {
                return Err(profile_err(id.field(), format!("a length cannot be negative, got {v}")));
            }
            let (max, unit) = match id.kind() {
                ParamKind::Length | ParamKind::BaseZ => (MAX_PROFILE_LENGTH_MM, "mm"),
                ParamKind::Offset => (MAX_PROFILE_ANGLE, "rad"),
                ParamKind::Gain | ParamKind::CrossGain => (MAX_PROFILE_ANGLE, "rad per sensor unit"),
            };
            if v.abs() > max {
                return Err(profile_err(
                    id.field(),
                    format!("{v:e} is beyond the largest magnitude a profile may hold ({max:e} {unit})"),
                ));
            }
        }
        let all_zero = |kind: ParamKind| ParamId::all().filter(|id| id.kind() == kind).all(|id| self.param(id) == 0.0);
        if all_zero(ParamKind::Length) {
            return Err(profile_err("(lengths)".into(), "every bone length is 0: the hand has no size".into()));
        }
        if all_zero(ParamKind::Gain) {
            return Err(profile_err("(gains)".into(), "every gain is 0: no sensor moves any joint".into()));
        }
        for (name, c) in GloveCoupling::NAMES.iter().zip(self.coupling.as_array()) {
            if !(c.is_finite() && c.abs() <= MAX_COUPLING) {
                return Err(profile_err(
                    format!("coupling.{name}"),
                    format!("must be a finite number within ±{MAX_COUPLING}, got {c}"),
                ));
            }
        }
        if self.index.base_z != 0.0 {
            return Err(profile_err(
                "index.base_z".into(),
                format!("is 0 by definition (the base frame sits on the index metacarpal), got {}", self.index.base_z),
            ));
        }
        Ok(())
    }

    /// The value of one parameter of the flat vector p (B-1).
    pub fn param(&self, id: ParamId) -> f64 {
        // A profile is a small Copy value; one field map (param_mut) serves both ways.
        let mut copy = *self;
        *copy.param_mut(id)
    }

    /// Set one parameter of the flat vector p.
    pub fn set_param(&mut self, id: ParamId, v: f64) {
        *self.param_mut(id) = v;
    }

    /// The whole flat parameter vector p, in [`ParamId`] order.
    pub fn params(&self) -> [f64; ParamId::COUNT] {
        let mut p = [0.0; ParamId::COUNT];
        for id in ParamId::all() {
            p[id.0] = self.param(id);
        }
        p
    }

    fn param_mut(&mut self, id: ParamId) -> &mut f64 {
        let i = id.0;
        if i < THUMB_COUNT {
            let t = &mut self.thumb;
            return match i {
                0 => &mut t.offset.tr,
                1 => &mut t.offset.mpj,
                2 => &mut t.offset.ij,
                3 => &mut t.offset.abd,
                4 => &mut t.offset.mctwist,
                5 => &mut t.gain.tr,
                6 => &mut t.gain.mpj,
                7 => &mut t.gain.ij,
                8 => &mut t.gain.abd,
                9..=12 => &mut t.lengths[i - 9],
                13 => &mut t.cross.tr_abd,
                14 => &mut t.cross.abd_tr,
                15 => &mut t.cross.mctwist_abd,
                _ => &mut t.cross.mctwist_tr,
            };
        }
        let j = i - THUMB_COUNT;
        let f = Finger::PARALLEL[j / FINGER_COUNT];
        let p = self.finger_mut(f);
        match j % FINGER_COUNT {
            0 => &mut p.offset.mpj,
            1 => &mut p.offset.pij,
            2 => &mut p.offset.dij,
            3 => &mut p.offset.abd,
            4 => &mut p.gain.mpj,
            5 => &mut p.gain.pij,
            6 => &mut p.gain.dij,
            7 => &mut p.gain.abd,
            k @ 8..=11 => &mut p.lengths[k - 8],
            _ => &mut p.base_z,
        }
    }
}

pub(crate) fn profile_err(field: String, msg: String) -> HandError {
    HandError::Profile { field, msg }
}

/// The largest bone length or knuckle offset a profile may hold (mm): far beyond any
/// hand, small enough that the kinematics' products of lengths stay finite.
pub const MAX_PROFILE_LENGTH_MM: f64 = 1e3;
/// The largest magnitude of an offset (rad) or a gain or cross gain (rad per sensor
/// unit) a profile may hold: far beyond any glove, small enough that the sensor model
/// and the calibration's well stay finite.
pub const MAX_PROFILE_ANGLE: f64 = 1e3;

/// The largest magnitude of a coupling term (raw units per raw unit): a sensor that read
/// more of its neighbours than of its own joint would be no abduction sensor.
pub const MAX_COUPLING: f64 = 1.0;

const THUMB_COUNT: usize = 17;
const FINGER_COUNT: usize = 13;

/// What a parameter is: it decides its unit and its well radius ρ.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ParamKind {
    Offset,
    Gain,
    Length,
    CrossGain,
    BaseZ,
}

/// One entry of the flat parameter vector p (B-1): the thumb's 17 parameters (B-2 order:
/// offsets tr, mpj, ij, abd, mctwist; gains tr, mpj, ij, abd; lengths L1..L4; cross gains
/// tr_abd, abd_tr, mctwist_abd, mctwist_tr), then 13 for each of index, middle, ring and
/// pinky (offsets mpj, pij, dij, abd; gains mpj, pij, dij, abd; lengths L1..L4; base_z).
/// The index's base_z is in the vector but is 0 by definition and never fitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ParamId(pub usize);

impl ParamId {
    /// Length of the flat vector.
    pub const COUNT: usize = THUMB_COUNT + 4 * FINGER_COUNT;

    /// Every parameter, in order.
    pub fn all() -> impl Iterator<Item = ParamId> {
        (0..Self::COUNT).map(ParamId)
    }

    /// The parameters of one digit, in order.
    pub fn of(f: Finger) -> impl Iterator<Item = ParamId> {
        let (start, n) = match f.parallel_index() {
            None => (0, THUMB_COUNT),
            Some(k) => (THUMB_COUNT + k * FINGER_COUNT, FINGER_COUNT),
        };
        (start..start + n).map(ParamId)
    }

    /// Thumb parameter by its B-2 position (0..17).
    pub fn thumb(k: usize) -> ParamId {
        assert!(k < THUMB_COUNT);
        ParamId(k)
    }

    /// Parallel-finger parameter by its B-4 position (0..13).
    pub fn finger(f: Finger, k: usize) -> ParamId {
        assert!(k < FINGER_COUNT);
        ParamId(THUMB_COUNT + f.parallel_index().expect("a parallel finger") * FINGER_COUNT + k)
    }

    /// The thumb's TR gain (`thumb.gain.tr`).
    pub const THUMB_GAIN_TR: ParamId = ParamId(5);
    /// The thumb's length Lk (k = 1..4).
    pub fn thumb_length(k: usize) -> ParamId {
        ParamId::thumb(8 + k)
    }
    /// A parallel finger's length Lk (k = 1..4).
    pub fn finger_length(f: Finger, k: usize) -> ParamId {
        ParamId::finger(f, 7 + k)
    }
    /// A parallel finger's knuckle z offset.
    pub fn base_z(f: Finger) -> ParamId {
        ParamId::finger(f, 12)
    }

    /// The digit this parameter belongs to.
    pub fn digit(self) -> Finger {
        if self.0 < THUMB_COUNT {
            Finger::Thumb
        } else {
            Finger::PARALLEL[(self.0 - THUMB_COUNT) / FINGER_COUNT]
        }
    }

    /// What kind of parameter this is.
    pub fn kind(self) -> ParamKind {
        if self.0 < THUMB_COUNT {
            match self.0 {
                0..=4 => ParamKind::Offset,
                5..=8 => ParamKind::Gain,
                9..=12 => ParamKind::Length,
                _ => ParamKind::CrossGain,
            }
        } else {
            match (self.0 - THUMB_COUNT) % FINGER_COUNT {
                0..=3 => ParamKind::Offset,
                4..=7 => ParamKind::Gain,
                8..=11 => ParamKind::Length,
                _ => ParamKind::BaseZ,
            }
        }
    }

    /// Whether the parameter exists only by definition (the index's base_z).
    pub fn is_definitional(self) -> bool {
        self == ParamId::base_z(Finger::Index)
    }

    /// The acceptable deviation radius ρ of the calibration's potential well (docs/hand.md,
    /// B-17..B-20 without the thesis's duplicated entries). The pinky, which the thesis
    /// does not calibrate, takes the ring's radii.
    pub fn rho(self) -> f64 {
        if self.0 < THUMB_COUNT {
            match self.0 {
                0..=4 => 1.0,
                5..=8 => 0.2,
                9 => 7.0,
                10 => 5.0,
                11 | 12 => 4.0,
                _ => 1.0,
            }
        } else {
            match (self.0 - THUMB_COUNT) % FINGER_COUNT {
                0..=3 => 0.2,
                4..=7 => 0.1,
                8 => 8.0,
                9 => 6.0,
                10 | 11 => 4.0,
                _ => 5.0,
            }
        }
    }

    /// The dotted field name of this parameter in the profile JSON, e.g.
    /// `thumb.cross.mctwist_tr` or `ring.lengths[2]`.
    pub fn field(self) -> String {
        const THUMB: [&str; THUMB_COUNT] = [
            "offset.tr",
            "offset.mpj",
            "offset.ij",
            "offset.abd",
            "offset.mctwist",
            "gain.tr",
            "gain.mpj",
            "gain.ij",
            "gain.abd",
            "lengths[0]",
            "lengths[1]",
            "lengths[2]",
            "lengths[3]",
            "cross.tr_abd",
            "cross.abd_tr",
            "cross.mctwist_abd",
            "cross.mctwist_tr",
        ];
        const FINGER: [&str; FINGER_COUNT] = [
            "offset.mpj",
            "offset.pij",
            "offset.dij",
            "offset.abd",
            "gain.mpj",
            "gain.pij",
            "gain.dij",
            "gain.abd",
            "lengths[0]",
            "lengths[1]",
            "lengths[2]",
            "lengths[3]",
            "base_z",
        ];
        let local = if self.0 < THUMB_COUNT { THUMB[self.0] } else { FINGER[(self.0 - THUMB_COUNT) % FINGER_COUNT] };
        format!("{}.{}", self.digit().name(), local)
    }

    /// Parse a dotted field name (as [`ParamId::field`] writes it; `L1`..`L4` are
    /// accepted for `lengths[0]`..`lengths[3]`).
    pub fn parse(name: &str) -> Option<ParamId> {
        let name = name.trim();
        let (digit, rest) = name.split_once('.')?;
        let f: Finger = digit.parse().ok()?;
        let rest = match rest {
            "L1" => "lengths[0]".to_string(),
            "L2" => "lengths[1]".to_string(),
            "L3" => "lengths[2]".to_string(),
            "L4" => "lengths[3]".to_string(),
            r => r.to_string(),
        };
        ParamId::of(f).find(|id| id.field() == format!("{}.{}", f.name(), rest))
    }
}

impl fmt::Display for ParamId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.field())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn param_vector_is_a_bijection_onto_fields() {
        let mut p = HandProfile::default();
        for id in ParamId::all() {
            p.set_param(id, id.0 as f64 + 1.5);
        }
        for id in ParamId::all() {
            assert_eq!(p.param(id), id.0 as f64 + 1.5, "{id}");
            assert_eq!(ParamId::parse(&id.field()), Some(id));
        }
        assert_eq!(ParamId::parse("thumb.gain.tr"), Some(ParamId::THUMB_GAIN_TR));
        assert_eq!(ParamId::parse("index.L1"), Some(ParamId::finger_length(Finger::Index, 1)));
        assert_eq!(p.thumb.cross.mctwist_tr, 17.5);
        assert_eq!(ParamId::COUNT, 69);
        assert_eq!(ParamId::thumb_length(1).rho(), 7.0);
        assert_eq!(ParamId::finger_length(Finger::Middle, 2).rho(), 6.0);
        assert_eq!(ParamId::base_z(Finger::Ring).rho(), 5.0);
    }
}
