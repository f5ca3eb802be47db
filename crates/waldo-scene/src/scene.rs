//! The scene: one virtual object, its initial pose and the contact parameters
//! (`waldo-scene/1` JSON, docs/formats.md).
//!
//! ```json
//! {
//!   "format": "waldo-scene/1",
//!   "object": {"shape": "sphere", "radius": 25.0},
//!   "pose": {"position": [60.0, 45.0, -10.0], "quaternion": [1.0, 0.0, 0.0, 0.0]},
//!   "fingertip_radius": 8.0,
//!   "friction": 1.0,
//!   "stiffness": 1.0
//! }
//! ```
//!
//! Other fields are allowed and ignored, except one optional field this project adds:
//! `"contacts": ["thumb", "index", ...]`, the fingers that start in contact (Sec. 6.4.1:
//! "the model hand fingers are placed into contact with the virtual object in the same
//! grasp configuration as the user's hand"). Without it, a finger starts in contact when
//! its commanded fingertip at the first record is within `fingertip_radius` of the
//! surface (the acquisition rule of Sec. 6.3.2).

use std::path::Path;

use nalgebra::{Isometry3, Translation3};
use serde_json::{json, Map, Value};
use waldo_hand::Finger;

use crate::error::SceneError;
use crate::quaternion::unit_quaternion;
use crate::shape::{Cylinder, Ellipsoid, RoundedBox, Shape, Sphere};

/// The format tag of a scene file.
pub const SCENE_FORMAT: &str = "waldo-scene/1";

/// The largest length a scene may give (mm): radii, half lengths and extents, the
/// corner radius and the fingertip radius. A kilometre is far beyond any object a hand
/// holds, and the tracker's products of lengths (inertia-like sums, the pose solve's
/// cross-covariance) then stay far from overflow.
pub const MAX_LENGTH_MM: f64 = 1e6;
/// The smallest size of an object or a fingertip (mm): a micrometre. Below it the
/// surface queries divide by squares that underflow.
pub const MIN_LENGTH_MM: f64 = 1e-3;

/// The largest magnitude of a coordinate of the object's initial position (mm).
pub const MAX_POSITION_MM: f64 = 1e9;

/// The largest spring stiffness k a scene may give (N/mm). Steel on steel is about 1e5
/// N/mm; the tracker's forces are k times spring lengths of up to 2·[`MAX_POSITION_MM`],
/// and stay finite with room to spare below this.
pub const MAX_STIFFNESS: f64 = 1e12;

fn too_big(v: f64, max: f64, what: &str) -> String {
    format!("{v:e} mm is beyond the largest {what} a scene may have ({max:e} mm), where the tracker's arithmetic would overflow")
}

/// A virtual environment of one object (Sec. 6.2).
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The object's surface, in the object frame.
    pub object: Shape,
    /// The object's initial pose: object frame → hand base frame.
    pub pose: Isometry3<f64>,
    /// r: the radius of the virtual fingertips' spherical caps (mm).
    pub fingertip_radius: f64,
    /// μ: the Coulomb friction coefficient of Sec. 6.3.3.
    pub friction: f64,
    /// k: the virtual spring of Eq. 6-1, 6-2 (used by the dynamic comparison; the
    /// quasi-static solve does not depend on it).
    pub stiffness: f64,
    /// Optional: the fingers that start in contact (thumb first).
    pub contacts: Option<[bool; 5]>,
}

impl Scene {
    /// Parse scene JSON text; `path` names the source in errors.
    ///
    /// A leading byte-order mark is skipped. Malformed JSON (NaN, 1e999, a stray token)
    /// is an error naming the line, the column and the field being read there.
    pub fn from_json_str(text: &str, path: &Path) -> Result<Scene, SceneError> {
        let text = waldo_io::strip_bom(text);
        let value: Value = serde_json::from_str(text).map_err(|e| SceneError::json(path, text, &e))?;
        let fe = |field: &str, msg: String| SceneError::field(path, field, msg);
        let Value::Object(top) = &value else {
            return Err(fe("(top level)", "a scene is a JSON object".into()));
        };
        waldo_io::check_format(top, SCENE_FORMAT).map_err(|msg| fe("format", msg))?;
        let number = |obj: &Map<String, Value>, key: &str, field: &str| -> Result<f64, SceneError> {
            match obj.get(key) {
                None => Err(fe(field, "missing".into())),
                Some(Value::Number(n)) => match n.as_f64() {
                    Some(v) if v.is_finite() => Ok(v),
                    _ => Err(fe(field, format!("`{n}` is not a finite number"))),
                },
                Some(v) => Err(fe(field, format!("must be a number, got {v}"))),
            }
        };
        let array = |obj: &Map<String, Value>, key: &str, field: &str, n: usize| -> Result<Vec<f64>, SceneError> {
            let Some(v) = obj.get(key) else { return Err(fe(field, "missing".into())) };
            let Value::Array(items) = v else {
                return Err(fe(field, format!("must be an array of {n} numbers, got {v}")));
            };
            if items.len() != n {
                return Err(fe(field, format!("must have {n} numbers, has {}", items.len())));
            }
            items
                .iter()
                .enumerate()
                .map(|(i, x)| match x.as_f64() {
                    Some(v) if v.is_finite() => Ok(v),
                    _ => Err(fe(&format!("{field}[{i}]"), format!("must be a finite number, got {x}"))),
                })
                .collect()
        };
        // A length: positive, and small enough that the tracker's products of lengths
        // stay finite.
        let positive = |v: f64, field: &str| -> Result<f64, SceneError> {
            if !(v > 0.0) {
                Err(fe(field, format!("must be positive, got {v}")))
            } else if v < MIN_LENGTH_MM {
                Err(fe(field, format!("{v:e} mm is below the smallest size a scene may have ({MIN_LENGTH_MM} mm)")))
            } else if v > MAX_LENGTH_MM {
                Err(fe(field, too_big(v, MAX_LENGTH_MM, "size")))
            } else {
                Ok(v)
            }
        };
        let object = match top.get("object") {
            None => return Err(fe("object", "missing".into())),
            Some(Value::Object(o)) => o,
            Some(v) => return Err(fe("object", format!("must be an object, got {v}"))),
        };
        let shape_name = match object.get("shape") {
            None => return Err(fe("object.shape", "missing".into())),
            Some(Value::String(s)) => s.as_str(),
            Some(v) => return Err(fe("object.shape", format!("must be a string, got {v}"))),
        };
        let shape = match shape_name {
            "sphere" => {
                Shape::Sphere(Sphere { radius: positive(number(object, "radius", "object.radius")?, "object.radius")? })
            }
            "ellipsoid" => {
                let r = array(object, "radii", "object.radii", 3)?;
                for (i, v) in r.iter().enumerate() {
                    positive(*v, &format!("object.radii[{i}]"))?;
                }
                Shape::Ellipsoid(Ellipsoid { radii: [r[0], r[1], r[2]] })
            }
            "cylinder" => Shape::Cylinder(Cylinder {
                radius: positive(number(object, "radius", "object.radius")?, "object.radius")?,
                half_length: positive(number(object, "half_length", "object.half_length")?, "object.half_length")?,
            }),
            "box" => {
                let h = array(object, "half_extents", "object.half_extents", 3)?;
                for (i, v) in h.iter().enumerate() {
                    positive(*v, &format!("object.half_extents[{i}]"))?;
                }
                let r = number(object, "corner_radius", "object.corner_radius")?;
                let hmin = h.iter().fold(f64::INFINITY, |m, v| m.min(*v));
                if !(0.0..=hmin).contains(&r) {
                    return Err(fe(
                        "object.corner_radius",
                        format!("must be between 0 and the smallest half extent {hmin}, got {r}"),
                    ));
                }
                Shape::Box(RoundedBox { half_extents: [h[0], h[1], h[2]], corner_radius: r })
            }
            other => {
                return Err(fe(
                    "object.shape",
                    format!("unknown shape `{other}` (expected sphere, ellipsoid, cylinder or box)"),
                ))
            }
        };
        let pose = match top.get("pose") {
            None => return Err(fe("pose", "missing".into())),
            Some(Value::Object(o)) => o,
            Some(v) => return Err(fe("pose", format!("must be an object, got {v}"))),
        };
        let p = array(pose, "position", "pose.position", 3)?;
        for (i, v) in p.iter().enumerate() {
            if v.abs() > MAX_POSITION_MM {
                return Err(fe(&format!("pose.position[{i}]"), too_big(*v, MAX_POSITION_MM, "coordinate")));
            }
        }
        let q = array(pose, "quaternion", "pose.quaternion", 4)?;
        // Normalised whatever its scale; already unit (e.g. a file this crate wrote): kept
        // bit for bit. The components are finite here, so only all-zero is refused.
        let rotation = unit_quaternion([q[0], q[1], q[2], q[3]]).map_err(|_| {
            fe("pose.quaternion", "is zero: a rotation needs a non-zero quaternion [w, x, y, z]".into())
        })?;
        let r = positive(number(top, "fingertip_radius", "fingertip_radius")?, "fingertip_radius")?;
        let mu = number(top, "friction", "friction")?;
        if mu < 0.0 {
            return Err(fe("friction", format!("cannot be negative, got {mu}")));
        }
        let k = number(top, "stiffness", "stiffness")?;
        if !(k > 0.0) {
            return Err(fe("stiffness", format!("must be positive, got {k}")));
        }
        if k > MAX_STIFFNESS {
            return Err(fe("stiffness", format!("{k:e} N/mm is beyond the largest stiffness a scene may have ({MAX_STIFFNESS:e} N/mm), where the forces would overflow")));
        }
        let contacts = match top.get("contacts") {
            None | Some(Value::Null) => None,
            Some(Value::Array(items)) => {
                let mut set = [false; 5];
                for (i, it) in items.iter().enumerate() {
                    let field = format!("contacts[{i}]");
                    let Value::String(s) = it else {
                        return Err(fe(&field, format!("must be a finger name, got {it}")));
                    };
                    let f: Finger = s.parse().map_err(|m: String| fe(&field, m))?;
                    set[f.index()] = true;
                }
                Some(set)
            }
            Some(v) => return Err(fe("contacts", format!("must be an array of finger names, got {v}"))),
        };
        Ok(Scene {
            object: shape,
            pose: Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), rotation),
            fingertip_radius: r,
            friction: mu,
            stiffness: k,
            contacts,
        })
    }

    /// Read and validate a scene file.
    pub fn read(path: &Path) -> Result<Scene, SceneError> {
        let text = waldo_io::read_text(path)?;
        Self::from_json_str(&text, path)
    }

    /// The scene as pretty JSON (`format` first).
    pub fn to_json_string(&self) -> String {
        let object = match &self.object {
            Shape::Sphere(s) => json!({"shape": "sphere", "radius": s.radius}),
            Shape::Ellipsoid(e) => json!({"shape": "ellipsoid", "radii": e.radii}),
            Shape::Cylinder(c) => json!({"shape": "cylinder", "radius": c.radius, "half_length": c.half_length}),
            Shape::Box(b) => json!({"shape": "box", "half_extents": b.half_extents, "corner_radius": b.corner_radius}),
        };
        let t = self.pose.translation.vector;
        let q = self.pose.rotation.quaternion();
        let mut m = Map::new();
        m.insert("format".into(), json!(SCENE_FORMAT));
        m.insert("object".into(), object);
        m.insert("pose".into(), json!({"position": [t.x, t.y, t.z], "quaternion": [q.w, q.i, q.j, q.k]}));
        m.insert("fingertip_radius".into(), json!(self.fingertip_radius));
        m.insert("friction".into(), json!(self.friction));
        m.insert("stiffness".into(), json!(self.stiffness));
        if let Some(c) = self.contacts {
            let names: Vec<&str> = Finger::ALL.iter().filter(|f| c[f.index()]).map(|f| f.name()).collect();
            m.insert("contacts".into(), json!(names));
        }
        let mut s = serde_json::to_string_pretty(&Value::Object(m)).expect("scene serialises");
        s.push('\n');
        s
    }

    /// Write the scene atomically.
    pub fn write(&self, path: &Path) -> Result<(), SceneError> {
        waldo_io::write_atomic(path, self.to_json_string().as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const EXAMPLE: &str = r#"{
      "format": "waldo-scene/1",
      "object": {"shape": "sphere", "radius": 25.0},
      "pose": {"position": [60.0, 45.0, -10.0], "quaternion": [1.0, 0.0, 0.0, 0.0]},
      "fingertip_radius": 8.0,
      "friction": 1.0,
      "stiffness": 1.0
    }"#;

    fn parse(t: &str) -> Result<Scene, SceneError> {
        Scene::from_json_str(t, Path::new("scene.json"))
    }

    #[test]
    fn the_spec_example() {
        let s = parse(EXAMPLE).unwrap();
        assert_eq!(s.object, Shape::Sphere(Sphere { radius: 25.0 }));
        assert_eq!(s.pose.translation.vector, nalgebra::Vector3::new(60.0, 45.0, -10.0));
        assert_eq!((s.fingertip_radius, s.friction, s.stiffness), (8.0, 1.0, 1.0));
        assert_eq!(s.contacts, None);
    }

    #[test]
    fn every_shape_round_trips_and_quaternions_are_normalised() {
        let shapes = [
            r#"{"shape": "ellipsoid", "radii": [30, 20, 12]}"#,
            r#"{"shape": "cylinder", "radius": 4, "half_length": 70}"#,
            r#"{"shape": "box", "half_extents": [20, 15, 10], "corner_radius": 2, "colour": "red"}"#,
        ];
        for sh in shapes {
            let t = EXAMPLE
                .replace(r#"{"shape": "sphere", "radius": 25.0}"#, sh)
                .replace("[1.0, 0.0, 0.0, 0.0]", "[2.0, 0.0, 2.0, 0.0]")
                .replace("\"stiffness\": 1.0", "\"stiffness\": 1.0, \"contacts\": [\"thumb\", \"index\"], \"note\": 3");
            let s = parse(&t).unwrap();
            let q = s.pose.rotation.quaternion();
            assert!((q.w - 0.5f64.sqrt()).abs() < 1e-15 && (q.j - 0.5f64.sqrt()).abs() < 1e-15);
            assert_eq!(s.contacts, Some([true, true, false, false, false]));
            let back = parse(&s.to_json_string()).unwrap();
            assert_eq!(back, s);
        }
    }

    #[test]
    fn errors_name_the_file_and_field() {
        let cases = [
            (EXAMPLE.replace("[1.0, 0.0, 0.0, 0.0]", "[0, 0, 0, 0]"), "pose.quaternion"),
            (EXAMPLE.replace("[1.0, 0.0, 0.0, 0.0]", "[1, 0, 0]"), "pose.quaternion"),
            (EXAMPLE.replace("\"radius\": 25.0", "\"radius\": -1"), "object.radius"),
            (EXAMPLE.replace("\"radius\": 25.0", "\"radius\": \"big\""), "object.radius"),
            (EXAMPLE.replace("\"radius\": 25.0", "\"r\": 25.0"), "object.radius"),
            (EXAMPLE.replace("\"sphere\"", "\"torus\""), "object.shape"),
            (EXAMPLE.replace("\"fingertip_radius\": 8.0,", ""), "fingertip_radius"),
            (EXAMPLE.replace("\"friction\": 1.0", "\"friction\": -0.5"), "friction"),
            (EXAMPLE.replace("\"stiffness\": 1.0", "\"stiffness\": 0"), "stiffness"),
            (EXAMPLE.replace("waldo-scene/1", "waldo-scene/9"), "format"),
            (EXAMPLE.replace("[60.0, 45.0, -10.0]", "[60.0, null, -10.0]"), "pose.position[1]"),
            (
                EXAMPLE.replace(
                    r#"{"shape": "sphere", "radius": 25.0}"#,
                    r#"{"shape": "box", "half_extents": [5, 5, 5], "corner_radius": 6}"#,
                ),
                "object.corner_radius",
            ),
            (EXAMPLE.replace("\"stiffness\": 1.0", "\"stiffness\": 1.0, \"contacts\": [\"elbow\"]"), "contacts[0]"),
        ];
        for (text, field) in cases {
            let e = parse(&text).unwrap_err().to_string();
            assert!(e.contains("scene.json") && e.contains(&format!("`{field}`")), "{field}: {e}");
        }
        let e = parse("{ not json").unwrap_err().to_string();
        assert!(e.contains("scene.json") && e.contains("line 1"), "{e}");
    }

    #[test]
    fn quaternions_of_any_scale_are_normalised() {
        let s = 0.5f64.sqrt();
        for (q, want) in [
            ("[1e160, 0, 0, 0]", [1.0, 0.0, 0.0, 0.0]),
            ("[3e200, 0, 0, 0]", [1.0, 0.0, 0.0, 0.0]),
            ("[1e200, 1e200, 0, 0]", [s, s, 0.0, 0.0]),
            ("[1e154, 1e154, 0, 0]", [s, s, 0.0, 0.0]),
            ("[1e-20, 0, 0, 0]", [1.0, 0.0, 0.0, 0.0]),
            ("[0, 0, 1e-160, -1e-160]", [0.0, 0.0, s, -s]),
            ("[0, 0, 0, 5e-324]", [0.0, 0.0, 0.0, 1.0]),
        ] {
            let sc = parse(&EXAMPLE.replace("[1.0, 0.0, 0.0, 0.0]", q)).unwrap();
            let u = sc.pose.rotation;
            for (got, want) in [u.w, u.i, u.j, u.k].into_iter().zip(want) {
                assert!((got - want).abs() < 1e-15, "{q}: {u:?}");
            }
        }
        for q in ["[0, 0, 0, 0]", "[-0.0, 0, -0.0, 0]"] {
            let e = parse(&EXAMPLE.replace("[1.0, 0.0, 0.0, 0.0]", q)).unwrap_err().to_string();
            assert!(e.contains("`pose.quaternion`") && e.contains("zero"), "{q}: {e}");
        }
    }

    #[test]
    fn sizes_the_tracker_cannot_compute_with_are_refused() {
        let sized = |sh: &str| EXAMPLE.replace(r#"{"shape": "sphere", "radius": 25.0}"#, sh);
        let cases = [
            (EXAMPLE.replace("\"fingertip_radius\": 8.0", "\"fingertip_radius\": 1e155"), "fingertip_radius"),
            (EXAMPLE.replace("\"radius\": 25.0", "\"radius\": 1e20"), "object.radius"),
            (sized(r#"{"shape": "ellipsoid", "radii": [1e300, 25, 25]}"#), "object.radii[0]"),
            (sized(r#"{"shape": "cylinder", "radius": 4, "half_length": 2e6}"#), "object.half_length"),
            (sized(r#"{"shape": "box", "half_extents": [5, 5e7, 5], "corner_radius": 1}"#), "object.half_extents[1]"),
            (EXAMPLE.replace("[60.0, 45.0, -10.0]", "[60.0, 45.0, -1e300]"), "pose.position[2]"),
        ];
        for (text, field) in cases {
            let e = parse(&text).unwrap_err().to_string();
            assert!(e.contains(&format!("`{field}`")) && e.contains("largest") && !e.contains('\n'), "{field}: {e}");
        }
        // At the limits, and big values that are not lengths, still read.
        assert!(parse(&EXAMPLE.replace("\"radius\": 25.0", "\"radius\": 1e6")).is_ok());
        assert!(parse(&EXAMPLE.replace("[60.0, 45.0, -10.0]", "[1e9, -1e9, 0]")).is_ok());
        assert!(parse(&EXAMPLE.replace("\"stiffness\": 1.0", "\"stiffness\": 1e12")).is_ok());
        let e = parse(&EXAMPLE.replace("\"stiffness\": 1.0", "\"stiffness\": 1.7e308")).unwrap_err().to_string();
        assert!(e.contains("`stiffness`") && e.contains("largest") && !e.contains('\n'), "{e}");
    }

    #[test]
    fn malformed_numbers_name_the_field_and_a_bom_is_skipped() {
        for (bad, field) in [
            (EXAMPLE.replace("[60.0, 45.0, -10.0]", "[60.0, NaN, -10.0]"), "pose.position[1]"),
            (EXAMPLE.replace("\"fingertip_radius\": 8.0", "\"fingertip_radius\": 1e999"), "fingertip_radius"),
            (EXAMPLE.replace("\"radius\": 25.0", "\"radius\": Infinity"), "object.radius"),
        ] {
            let e = parse(&bad).unwrap_err().to_string();
            assert!(
                e.contains("scene.json") && e.contains("line ") && e.contains(&format!("`{field}`")),
                "{field}: {e}"
            );
        }
        let s = parse(&format!("\u{feff}{EXAMPLE}")).unwrap();
        assert_eq!(s, parse(EXAMPLE).unwrap());
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bom.json");
        std::fs::write(&path, [b"\xef\xbb\xbf".as_slice(), EXAMPLE.as_bytes()].concat()).unwrap();
        assert_eq!(Scene::read(&path).unwrap(), s);
    }

    #[test]
    fn write_and_read_a_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.json");
        let s = parse(EXAMPLE).unwrap();
        s.write(&path).unwrap();
        assert_eq!(Scene::read(&path).unwrap(), s);
        let e = Scene::read(&dir.path().join("missing.json")).unwrap_err().to_string();
        assert!(e.contains("missing.json"), "{e}");
    }
}
