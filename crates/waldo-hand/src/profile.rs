//! The hand profile (`waldo-hand/1`): the calibrated model of one person's hand.
//!
//! A profile holds, per digit, the angular offsets θ, the sensor gains g, the bone
//! lengths L1..L4, the thumb's four cross gains and the z offset of each parallel finger's
//! knuckle (spec `hand-model.md` §5; the defaults are Appendix B, B-7..B-10).
//!
//! Besides the named fields, a profile can be seen as one flat parameter vector `p`
//! (B-1): [`HandProfile::params`], [`ParamId`], [`ParamId::rho`]. Calibration works on
//! that vector; everything else uses the named fields.

use std::fmt;
use std::path::Path;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::error::HandError;
use crate::finger::Finger;
use waldo_io::FileError;

/// The `format` string of a profile file.
pub const PROFILE_FORMAT: &str = "waldo-hand/1";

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

/// The calibrated model of one person's hand.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HandProfile {
    pub thumb: ThumbParams,
    pub index: FingerParams,
    pub middle: FingerParams,
    pub ring: FingerParams,
    pub pinky: FingerParams,
}

impl Default for HandProfile {
    /// The seed's Appendix B defaults (B-7..B-10); `base_z` and the little finger are
    /// the spec's.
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
            // lengths are refused (spec §5).
            if id.kind() == ParamKind::Length && v < 0.0 {
                return Err(profile_err(id.field(), format!("a length cannot be negative, got {v}")));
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

    /// Parse a profile from JSON text. Missing fingers, and missing fields inside a
    /// finger, take their defaults; unknown top-level fields are ignored (files may carry
    /// extra information), unknown fields inside a finger are refused (likely typos).
    pub fn from_json_str(text: &str) -> Result<Self, HandError> {
        Self::parse(text, Path::new("<profile>"))
    }

    fn parse(text: &str, path: &Path) -> Result<Self, HandError> {
        // A leading byte-order mark is not part of the JSON.
        let text = waldo_io::strip_bom(text);
        // Name the field being read when the text broke (NaN, 1e999, a stray token).
        let value: Value = serde_json::from_str(text).map_err(|e| FileError::json(path, text, &e))?;
        let Value::Object(obj) = &value else {
            return Err(FileError::field(path, "(top level)", "a profile is a JSON object").into());
        };
        waldo_io::check_format(obj, PROFILE_FORMAT).map_err(|msg| FileError::field(path, "format", msg))?;
        // Defaults under, the file's values over: a missing field keeps its default.
        let mut merged = serde_json::to_value(HandProfile::default()).expect("profile serialises");
        let Value::Object(m) = &mut merged else { unreachable!() };
        for f in Finger::ALL {
            if let Some(v) = obj.get(f.name()) {
                if v.is_null() {
                    continue;
                }
                check_shape(v, m.get(f.name()).expect("default finger"), f.name()).map_err(|e| e.in_file(path))?;
                merge(m.get_mut(f.name()).expect("default finger"), v);
            }
        }
        let mut profile: HandProfile =
            serde_json::from_value(merged).map_err(|e| FileError::field(path, "(profile)", e.to_string()))?;
        // -0.0 is the length 0 (x + 0.0 turns -0.0 into +0.0 and leaves every other x).
        for id in ParamId::all().filter(|id| id.kind() == ParamKind::Length) {
            let v = profile.param(id);
            profile.set_param(id, v + 0.0);
        }
        profile.validate().map_err(|e| e.in_file(path))?;
        Ok(profile)
    }

    /// Read and validate a profile file.
    pub fn read(path: &Path) -> Result<Self, HandError> {
        let text = waldo_io::read_text(path)?;
        Self::parse(&text, path)
    }

    /// The profile as pretty JSON, every field present, `format` first.
    pub fn to_json_string(&self) -> String {
        let mut obj = serde_json::Map::new();
        obj.insert("format".into(), Value::String(PROFILE_FORMAT.into()));
        let Value::Object(body) = serde_json::to_value(self).expect("profile serialises") else { unreachable!() };
        obj.extend(body);
        let mut s = serde_json::to_string_pretty(&Value::Object(obj)).expect("json");
        s.push('\n');
        s
    }

    /// Validate, then write atomically: a temporary file in the same folder, renamed over
    /// `path`, so a reader never sees half a profile.
    pub fn write(&self, path: &Path) -> Result<(), HandError> {
        self.validate().map_err(|e| e.in_file(path))?;
        Ok(waldo_io::write_atomic(path, self.to_json_string().as_bytes())?)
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

fn profile_err(field: String, msg: String) -> HandError {
    HandError::Profile { field, msg }
}

/// Refuse values of the wrong JSON type early, naming the field, so serde's messages
/// about untagged positions never reach a user.
fn check_shape(v: &Value, default: &Value, field: &str) -> Result<(), HandError> {
    match (default, v) {
        (Value::Object(d), Value::Object(o)) => {
            for (k, sub) in o {
                let name = format!("{field}.{k}");
                match d.get(k) {
                    Some(dsub) => check_shape(sub, dsub, &name)?,
                    // Extra information beside a finger's parameters is allowed; inside
                    // offset, gain or cross the names are a closed set, so a stranger
                    // there is a typo.
                    None if !field.contains('.') => {}
                    None => return Err(profile_err(name, "unknown field".into())),
                }
            }
            Ok(())
        }
        (Value::Array(d), Value::Array(a)) => {
            if a.len() != d.len() {
                return Err(profile_err(field.into(), format!("must have {} entries, got {}", d.len(), a.len())));
            }
            for (i, (sub, dsub)) in a.iter().zip(d).enumerate() {
                check_shape(sub, dsub, &format!("{field}[{i}]"))?;
            }
            Ok(())
        }
        (Value::Number(_), Value::Number(n)) => match n.as_f64() {
            Some(x) if x.is_finite() => Ok(()),
            _ => Err(profile_err(field.into(), format!("must be a finite number, got {n}"))),
        },
        (Value::Object(_), other) => Err(profile_err(field.into(), format!("must be an object, got {other}"))),
        (Value::Array(_), other) => Err(profile_err(field.into(), format!("must be an array, got {other}"))),
        (_, other) => Err(profile_err(field.into(), format!("must be a number, got {other}"))),
    }
}

fn merge(base: &mut Value, over: &Value) {
    match (base, over) {
        (Value::Object(b), Value::Object(o)) => {
            for (k, v) in o {
                match b.get_mut(k) {
                    Some(bv) => merge(bv, v),
                    None => {
                        b.insert(k.clone(), v.clone());
                    }
                }
            }
        }
        (b, o) => *b = o.clone(),
    }
}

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

    /// The acceptable deviation radius ρ of the calibration's potential well (spec §5,
    /// B-17..B-20 without the seed's duplicated entries). The pinky, which the seed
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
    fn default_matches_the_spec_text() {
        let spec = r#"{
  "format": "waldo-hand/1",
  "thumb": {
    "lengths": [10.0, 40.2, 32.1, 28.1],
    "offset": {"tr": 0.0, "mpj": -0.2, "ij": -0.4, "abd": -0.4, "mctwist": 0.52},
    "gain":   {"tr": 1.0, "mpj": 1.0, "ij": 0.7, "abd": 1.0},
    "cross":  {"tr_abd": 0.0, "abd_tr": 0.0, "mctwist_abd": 0.0, "mctwist_tr": 0.0}
  },
  "index":  {"lengths": [88.0, 43.5, 24.7, 19.7], "base_z": 0.0,
             "offset": {"mpj": 0.0, "pij": 0.0, "dij": 0.0, "abd": 0.1},
             "gain":   {"mpj": 0.8, "pij": 1.0, "dij": 0.8, "abd": 1.0}},
  "middle": {"lengths": [88.0, 45.1, 29.7, 26.4], "base_z": -20.0,
             "offset": {"mpj": 0.0, "pij": 0.0, "dij": 0.0, "abd": 0.1},
             "gain":   {"mpj": 0.8, "pij": 1.0, "dij": 0.8, "abd": 1.0}},
  "ring":   {"lengths": [88.0, 43.5, 24.7, 19.7], "base_z": -38.0,
             "offset": {"mpj": 0.0, "pij": 0.0, "dij": 0.0, "abd": 0.1},
             "gain":   {"mpj": 0.8, "pij": 1.0, "dij": 0.8, "abd": 1.0}},
  "pinky":  {"lengths": [80.0, 35.0, 20.0, 18.0], "base_z": -54.0,
             "offset": {"mpj": 0.0, "pij": 0.0, "dij": 0.0, "abd": 0.1},
             "gain":   {"mpj": 0.8, "pij": 1.0, "dij": 0.8, "abd": 1.0}}
}"#;
        assert_eq!(HandProfile::from_json_str(spec).unwrap(), HandProfile::default());
    }

    #[test]
    fn missing_fields_take_defaults() {
        let p = HandProfile::from_json_str(r#"{"format":"waldo-hand/1","middle":{"offset":{"pij":0.3}}}"#).unwrap();
        let mut want = HandProfile::default();
        want.middle.offset.pij = 0.3;
        assert_eq!(p, want);
        // The middle's own defaults, not the index's.
        assert_eq!(p.middle.lengths, [88.0, 45.1, 29.7, 26.4]);
        assert_eq!(p.middle.base_z, -20.0);
    }

    #[test]
    fn round_trip_through_json() {
        let mut p = HandProfile::default();
        p.thumb.cross.mctwist_tr = 0.123456789012345;
        p.ring.lengths[2] = 25.000000000001;
        let q = HandProfile::from_json_str(&p.to_json_string()).unwrap();
        assert_eq!(p, q);
    }

    fn err_of(text: &str) -> String {
        HandProfile::from_json_str(text).unwrap_err().to_string()
    }

    #[test]
    fn bad_profiles_name_the_field() {
        let e = err_of(r#"{"format":"waldo-hand/2"}"#);
        assert!(e.contains("format") && e.contains("waldo-hand/2"), "{e}");
        let e = err_of(r#"{"thumb":{}}"#);
        assert!(e.contains("format") && e.contains("missing"), "{e}");
        let e = err_of(r#"{"format":"waldo-hand/1","ring":{"lengths":[88,43.5,-1,19.7]}}"#);
        assert!(e.contains("ring.lengths[2]") && e.contains("negative"), "{e}");
        let e = err_of(r#"{"format":"waldo-hand/1","thumb":{"gain":{"tr":"x"}}}"#);
        assert!(e.contains("thumb.gain.tr"), "{e}");
        let e = err_of(r#"{"format":"waldo-hand/1","index":{"base_z":3}}"#);
        assert!(e.contains("index.base_z"), "{e}");
        let e = err_of(r#"{"format":"waldo-hand/1","index":{"offset":{"mjp":0}}}"#);
        assert!(e.contains("index.offset.mjp") && e.contains("unknown"), "{e}");
        let e = err_of(r#"{"format":"waldo-hand/1","thumb":{"lengths":[1e999,1,1,1]}}"#);
        assert!(e.contains("line 1") && e.contains("thumb.lengths[0]"), "{e}");
        let e = err_of("{\"format\":\"waldo-hand/1\",\n \"ring\": {\"gain\": {\"mpj\": 0.8, \"pij\": NaN}}}");
        assert!(e.contains("line 2") && e.contains("ring.gain.pij"), "{e}");
        // Extra fields beside a finger's parameters are carried along, not refused.
        assert!(HandProfile::from_json_str(r#"{"format":"waldo-hand/1","ring":{"note":"left out"}}"#).is_ok());
        let e = err_of(r#"{"format":"waldo-hand/1","thumb":{"lengths":[1,1,1]}}"#);
        assert!(e.contains("thumb.lengths") && e.contains("4 entries"), "{e}");
    }

    #[test]
    fn zero_lengths_are_allowed_negative_ones_refused() {
        // Spec §5 refuses only negative lengths: 0 and -0.0 are lengths of nothing.
        for zero in ["0", "-0.0", "0e0"] {
            let p = HandProfile::from_json_str(&format!(
                r#"{{"format":"waldo-hand/1","ring":{{"lengths":[88,43.5,{zero},19.7]}}}}"#
            ))
            .unwrap();
            assert_eq!(p.ring.lengths[2], 0.0);
            assert!(p.ring.lengths[2].is_sign_positive(), "-0.0 reads as 0");
            assert_eq!(HandProfile::from_json_str(&p.to_json_string()).unwrap(), p);
        }
        let e = err_of(r#"{"format":"waldo-hand/1","thumb":{"lengths":[10,40,-1e-300,28]}}"#);
        assert!(e.contains("thumb.lengths[2]") && e.contains("negative"), "{e}");
    }

    #[test]
    fn a_leading_byte_order_mark_is_skipped() {
        let p = HandProfile::from_json_str("\u{feff}{\"format\":\"waldo-hand/1\",\"ring\":{\"base_z\":-37}}").unwrap();
        assert_eq!(p.ring.base_z, -37.0);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bom.json");
        let mut bytes = b"\xef\xbb\xbf".to_vec();
        bytes.extend_from_slice(HandProfile::default().to_json_string().as_bytes());
        std::fs::write(&path, bytes).unwrap();
        assert_eq!(HandProfile::read(&path).unwrap(), HandProfile::default());
        // Errors after a byte-order mark still name the field.
        let e = err_of("\u{feff}{\"format\":\"waldo-hand/1\",\"ring\":{\"gain\":{\"pij\":NaN}}}");
        assert!(e.contains("ring.gain.pij") && e.contains("line 1"), "{e}");
    }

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

    #[test]
    fn write_is_atomic_and_readable() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("hand.json");
        let p = HandProfile::default();
        p.write(&path).unwrap();
        assert_eq!(HandProfile::read(&path).unwrap(), p);
        let mut bad = p;
        bad.thumb.lengths[0] = f64::NAN;
        assert!(bad.write(&path).is_err());
        // The good file is still there, untouched.
        assert_eq!(HandProfile::read(&path).unwrap(), p);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode, 0o644, "an ordinary file, not the temporary file's 0600");
        }
    }
}
