//! The profile file, `waldo-hand/1` JSON (docs/formats.md): reading with
//! defaults for what is missing and errors that name the field, and writing every field,
//! atomically.

use std::path::Path;

use serde_json::Value;
use waldo_io::FileError;

use crate::error::HandError;
use crate::finger::Finger;
use crate::profile::{profile_err, HandProfile, ParamId, ParamKind};

/// The `format` string of a profile file.
pub const PROFILE_FORMAT: &str = "waldo-hand/1";

impl HandProfile {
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
        // The glove coupling (docs/hand.md, "Glove coupling"): optional, every term
        // defaulting to 0.
        if let Some(v) = obj.get("coupling").filter(|v| !v.is_null()) {
            let default = serde_json::to_value(crate::profile::GloveCoupling::default()).expect("coupling serialises");
            if let Value::Object(o) = v {
                if let Some(k) = o.keys().find(|k| !crate::profile::GloveCoupling::NAMES.contains(&k.as_str())) {
                    return Err(profile_err(format!("coupling.{k}"), "unknown field".into()).in_file(path));
                }
            }
            check_shape(v, &default, "coupling").map_err(|e| e.in_file(path))?;
            let mut c = default;
            merge(&mut c, v);
            m.insert("coupling".into(), c);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_matches_the_documented_defaults() {
        let documented = r#"{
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
        assert_eq!(HandProfile::from_json_str(documented).unwrap(), HandProfile::default());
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
        // No coupling: no coupling field, as in a profile of the linear sensor model.
        assert!(!p.to_json_string().contains("coupling"));
        p.coupling.middle_index_abduction = 0.0731;
        p.coupling.thumb_index_abduction = -0.012;
        let text = p.to_json_string();
        assert!(text.contains("\"coupling\""));
        assert_eq!(HandProfile::from_json_str(&text).unwrap(), p);
    }

    #[test]
    fn coupling_fields_are_checked() {
        let base = r#"{"format": "waldo-hand/1", "coupling": "#;
        let e = err_of(&format!("{base}{{\"ring_middle_abduction\": 0.1, \"pinky_ring\": 0.2}}}}"));
        assert!(e.contains("coupling.pinky_ring") && e.contains("unknown field"), "{e}");
        let e = err_of(&format!("{base}{{\"ring_middle_abduction\": \"a\"}}}}"));
        assert!(e.contains("coupling.ring_middle_abduction"), "{e}");
        let e = err_of(&format!("{base}{{\"ring_middle_abduction\": 3.0}}}}"));
        assert!(e.contains("coupling.ring_middle_abduction") && e.contains("within"), "{e}");
        let p = HandProfile::from_json_str(&format!("{base}{{\"ring_middle_abduction\": 0.1}}}}")).unwrap();
        assert_eq!(p.coupling.ring_middle_abduction, 0.1);
        assert_eq!(p.coupling.thumb_index_abduction, 0.0);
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
        // docs/formats.md refuses only negative lengths: 0 and -0.0 are lengths of nothing.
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
