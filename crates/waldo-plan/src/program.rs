//! The robot program file (`waldo-program/1` JSON): a robot model's name and joint
//! names, a time-stamped joint trajectory, and grasp / release events.
//!
//! Reading validates everything a robot controller must be able to trust: the format,
//! finite numbers, strictly increasing time, one value per joint, every sample inside
//! the robot's joint ranges, events at times the trajectory covers. A program that fails
//! any of these is refused with a one-line error naming the file and the offending entry.

use std::path::Path;

use serde::{Deserialize, Serialize};
use waldo_robot::{RobotModel, TreeModel};
use waldo_scene::{MAX_LENGTH_MM, MAX_POSITION_MM, MIN_LENGTH_MM};

/// The `format` string of a program file.
pub const PROGRAM_FORMAT: &str = "waldo-program/1";

/// The largest magnitude of the object's planar orientation θ in a program (rad). The
/// planner writes θ within a turn or so of zero; far beyond any turning, an angle
/// difference of two such values would have no digits left below a radian.
pub const MAX_OBJECT_TURN_RAD: f64 = 1e6;

/// What happens at an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EventKind {
    /// The named robot finger closes on the object (contact acquired).
    Grasp,
    /// The named robot finger lets go.
    Release,
}

impl EventKind {
    /// The kind as the program file spells it: `grasp` or `release`.
    pub fn as_str(self) -> &'static str {
        match self {
            EventKind::Grasp => "grasp",
            EventKind::Release => "release",
        }
    }
}

/// A grasp or release of one robot finger.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    pub t: f64,
    pub kind: EventKind,
    pub finger: String,
}

/// One joint-space sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Time (s) from the program's start.
    pub t: f64,
    /// Joint angles (rad), in the order of [`Program::joints`].
    pub q: Vec<f64>,
}

/// A robot program.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Program {
    pub format: String,
    /// The robot model's name (`dexter`, `explorer`, or a description file's `name`).
    pub robot: String,
    /// Joint names, finger by finger, as the robot model lists them.
    pub joints: Vec<String>,
    pub samples: Vec<Sample>,
    #[serde(default)]
    pub events: Vec<Event>,
    /// The grip squeeze the robot keeps on the object (mm of commanded penetration per
    /// finger in contact): its internal grasp force through the impedance control.
    #[serde(default)]
    pub squeeze_mm: f64,
    /// Optional: the object the program is for and the motion it should produce, for a
    /// simulated run to check against.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub object: Option<ProgramObject>,
}

/// The object a program handles, in the robot's plane.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProgramObject {
    /// Radius of the round object in the plane (mm).
    pub radius: f64,
    /// Per sample: [x, y, θ] the program should move the object to (mm, rad).
    pub planned: Vec<[f64; 3]>,
    /// Per sample: [x, y, θ] of the demonstration brought into the plane.
    pub demonstrated: Vec<[f64; 3]>,
}

/// Why a program was refused.
#[derive(Debug, thiserror::Error)]
pub enum ProgramError {
    /// The file could not be read, parsed or written.
    #[error(transparent)]
    File(#[from] waldo_io::FileError),
    /// The program does not fit the robot or breaks a rule of the format; `msg` names the
    /// field.
    #[error("{file}: {msg}")]
    Invalid { file: String, msg: String },
}

impl Program {
    /// The program as a ROS 2 recording exports it: its joints, samples and events.
    pub fn joint_program(&self) -> waldo_export::JointProgram<'_> {
        waldo_export::JointProgram {
            robot: &self.robot,
            joints: &self.joints,
            samples: self.samples.iter().map(|s| (s.t, s.q.as_slice())).collect(),
            events: self
                .events
                .iter()
                .map(|e| waldo_export::ProgramEvent { t: e.t, kind: e.kind.as_str(), finger: &e.finger })
                .collect(),
        }
    }

    /// Validate against the robot model (see the module docs).
    pub fn validate(&self, robot: &RobotModel, file: &str) -> Result<(), ProgramError> {
        let bad = |msg: String| Err(ProgramError::Invalid { file: file.into(), msg });
        if let Err(msg) = waldo_io::check_format_name(&self.format, PROGRAM_FORMAT) {
            return bad(format!("field `format`: {msg}"));
        }
        if self.robot != robot.name {
            return bad(format!("field `robot`: the program is for `{}`, the model is `{}`", self.robot, robot.name));
        }
        let names = robot.joint_names();
        if self.joints != names {
            return bad(format!("field `joints`: expected {names:?}, got {:?}", self.joints));
        }
        if self.samples.is_empty() {
            return bad("field `samples`: a program needs at least one sample".into());
        }
        if !self.squeeze_mm.is_finite() || self.squeeze_mm < 0.0 {
            return bad(format!("field `squeeze_mm`: must be a finite non-negative number, got {}", self.squeeze_mm));
        }
        let mut last_t = f64::NEG_INFINITY;
        for (i, s) in self.samples.iter().enumerate() {
            if let Err(msg) = check_sample(i, s, last_t, names.len()) {
                return bad(msg);
            }
            last_t = s.t;
            let mut k = 0;
            for f in &robot.fingers {
                for j in &f.joints {
                    let v = s.q[k];
                    if !v.is_finite() {
                        return bad(format!("samples[{i}].q[{k}] ({}): not a finite number", j.name));
                    }
                    if v < j.min - 1e-9 || v > j.max + 1e-9 {
                        return bad(format!(
                            "samples[{i}].q[{k}] ({}): {:.4} rad is outside the joint range [{:.4}, {:.4}]",
                            j.name, v, j.min, j.max
                        ));
                    }
                    k += 1;
                }
            }
        }
        if let Some(o) = &self.object {
            if !(o.radius.is_finite() && o.radius > 0.0) {
                return bad(format!("field `object.radius`: must be positive, got {}", o.radius));
            }
            if !(MIN_LENGTH_MM..=MAX_LENGTH_MM).contains(&o.radius) {
                return bad(format!(
                    "field `object.radius`: {:e} mm is outside the sizes an object may have ({MIN_LENGTH_MM} to {MAX_LENGTH_MM:e} mm)",
                    o.radius
                ));
            }
            for (name, path) in [("planned", &o.planned), ("demonstrated", &o.demonstrated)] {
                if path.len() != self.samples.len() {
                    return bad(format!(
                        "field `object.{name}`: {} poses for {} samples",
                        path.len(),
                        self.samples.len()
                    ));
                }
                if let Some(i) = path.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
                    return bad(format!("object.{name}[{i}]: not finite"));
                }
                if let Some(i) = path.iter().position(|p| p[0].abs().max(p[1].abs()) > MAX_POSITION_MM) {
                    return bad(format!(
                        "object.{name}[{i}]: a position beyond {MAX_POSITION_MM:e} mm, where the errors would overflow"
                    ));
                }
                if let Some(i) = path.iter().position(|p| p[2].abs() > MAX_OBJECT_TURN_RAD) {
                    return bad(format!(
                        "object.{name}[{i}]: an orientation beyond ±{MAX_OBJECT_TURN_RAD:e} rad, where the angle errors lose every digit"
                    ));
                }
            }
        }
        let (t0, t1) = (self.samples[0].t, last_t);
        for (i, e) in self.events.iter().enumerate() {
            if !e.t.is_finite() || e.t < t0 - 1e-9 || e.t > t1 + 1e-9 {
                return bad(format!("events[{i}].t: {} is outside the trajectory's [{t0}, {t1}] s", e.t));
            }
            if robot.finger(&e.finger).is_none() {
                return bad(format!("events[{i}].finger: the robot has no finger `{}`", e.finger));
            }
        }
        Ok(())
    }

    /// Validate against a URDF robot (a [`TreeModel`]): the format, `robot` the URDF's
    /// name, `joints` its movable joints in URDF order (mimic joints included), finite
    /// strictly increasing times, and every value inside its joint's URDF range exactly
    /// (the file's units: rad, or metres for a prismatic joint; no tolerance), every
    /// mimic joint equal to multiplier · master + offset (to 1e-9 of the value's size);
    /// events name links of the robot (its fingertips). `object` is for planar hands
    /// and must be absent.
    pub fn validate_urdf(&self, robot: &TreeModel, file: &str) -> Result<(), ProgramError> {
        let bad = |msg: String| Err(ProgramError::Invalid { file: file.into(), msg });
        if let Err(msg) = waldo_io::check_format_name(&self.format, PROGRAM_FORMAT) {
            return bad(format!("field `format`: {msg}"));
        }
        if self.robot != robot.name {
            return bad(format!("field `robot`: the program is for `{}`, the model is `{}`", self.robot, robot.name));
        }
        let names: Vec<&str> = robot.movable.iter().map(|&j| robot.joints[j].name.as_str()).collect();
        if self.joints.iter().map(String::as_str).ne(names.iter().copied()) {
            return bad(format!("field `joints`: expected {names:?}, got {:?}", self.joints));
        }
        if self.samples.is_empty() {
            return bad("field `samples`: a program needs at least one sample".into());
        }
        if !self.squeeze_mm.is_finite() || self.squeeze_mm < 0.0 {
            return bad(format!("field `squeeze_mm`: must be a finite non-negative number, got {}", self.squeeze_mm));
        }
        if self.object.is_some() {
            return bad("field `object`: a planar object has no meaning for a URDF hand".into());
        }
        let column: std::collections::HashMap<&str, usize> = names.iter().enumerate().map(|(i, n)| (*n, i)).collect();
        let mut last_t = f64::NEG_INFINITY;
        for (i, s) in self.samples.iter().enumerate() {
            if let Err(msg) = check_sample(i, s, last_t, names.len()) {
                return bad(msg);
            }
            last_t = s.t;
            for (k, &j) in robot.movable.iter().enumerate() {
                let joint = &robot.joints[j];
                let v = s.q[k];
                if !v.is_finite() {
                    return bad(format!("samples[{i}].q[{k}] ({}): not a finite number", joint.name));
                }
                if v < joint.file_lower || v > joint.file_upper {
                    return bad(format!(
                        "samples[{i}].q[{k}] ({}): {v} is outside the joint's URDF range [{}, {}]",
                        joint.name, joint.file_lower, joint.file_upper
                    ));
                }
                if let Some(m) = &joint.mimic {
                    let master = s.q[column[m.joint.as_str()]];
                    let want = m.multiplier * master + m.file_offset;
                    if (v - want).abs() > 1e-9 * want.abs().max(1.0) {
                        return bad(format!(
                            "samples[{i}].q[{k}] ({}): {v} is not its mimic value {want} ({} × {} + {})",
                            joint.name, m.multiplier, m.joint, m.file_offset
                        ));
                    }
                }
            }
        }
        let (t0, t1) = (self.samples[0].t, last_t);
        for (i, e) in self.events.iter().enumerate() {
            if !e.t.is_finite() || e.t < t0 - 1e-9 || e.t > t1 + 1e-9 {
                return bad(format!("events[{i}].t: {} is outside the trajectory's [{t0}, {t1}] s", e.t));
            }
            if robot.link(&e.finger).is_none() {
                return bad(format!("events[{i}].finger: the robot has no link `{}`", e.finger));
            }
        }
        Ok(())
    }

    /// Read and validate a program file against a URDF robot.
    pub fn read_urdf(path: &Path, robot: &TreeModel) -> Result<Self, ProgramError> {
        let text = waldo_io::read_text(path)?;
        let text = waldo_io::strip_bom(&text);
        let p: Program = serde_json::from_str(text).map_err(|e| waldo_io::FileError::json(path, text, &e))?;
        p.validate_urdf(robot, &path.display().to_string())?;
        Ok(p)
    }

    /// Validate against a URDF robot, then write atomically (pretty JSON).
    pub fn write_urdf(&self, path: &Path, robot: &TreeModel) -> Result<(), ProgramError> {
        self.validate_urdf(robot, &path.display().to_string())?;
        let mut text = serde_json::to_string_pretty(self).expect("a program serialises");
        text.push('\n');
        Ok(waldo_io::write_atomic(path, text.as_bytes())?)
    }

    /// Read and validate a program file against a robot model.
    pub fn read(path: &Path, robot: &RobotModel) -> Result<Self, ProgramError> {
        let text = waldo_io::read_text(path)?;
        Self::from_json_str(&text, path, robot)
    }

    /// [`read`](Self::read) from text; `path` names it in errors.
    pub fn from_json_str(text: &str, path: &Path, robot: &RobotModel) -> Result<Self, ProgramError> {
        let text = waldo_io::strip_bom(text);
        let p: Program = serde_json::from_str(text).map_err(|e| waldo_io::FileError::json(path, text, &e))?;
        p.validate(robot, &path.display().to_string())?;
        Ok(p)
    }

    /// Validate, then the file's text (pretty JSON, a final newline); `file` names the
    /// program in errors.
    pub fn to_json_string(&self, robot: &RobotModel, file: &str) -> Result<String, ProgramError> {
        self.validate(robot, file)?;
        let mut text = serde_json::to_string_pretty(self).expect("a program serialises");
        text.push('\n');
        Ok(text)
    }

    /// Validate, then write atomically.
    pub fn write(&self, path: &Path, robot: &RobotModel) -> Result<(), ProgramError> {
        let text = self.to_json_string(robot, &path.display().to_string())?;
        Ok(waldo_io::write_atomic(path, text.as_bytes())?)
    }
}

/// A sample's time (finite, within range, after `last_t`) and its number of values.
fn check_sample(i: usize, s: &Sample, last_t: f64, joints: usize) -> Result<(), String> {
    if !s.t.is_finite() {
        return Err(format!("samples[{i}].t: not a finite number"));
    }
    if s.t.abs() > waldo_io::MAX_TIME_S {
        return Err(format!("samples[{i}].t: a time of {:e} s is beyond ±{:e} s", s.t, waldo_io::MAX_TIME_S));
    }
    if s.t <= last_t {
        return Err(format!("samples[{i}].t: time {} does not follow {} (time must increase)", s.t, last_t));
    }
    if s.q.len() != joints {
        return Err(format!("samples[{i}].q: {} values for {} joints", s.q.len(), joints));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn program() -> Program {
        let robot = RobotModel::dexter();
        let q = vec![-0.3, -0.6, 0.3, 0.6];
        Program {
            format: PROGRAM_FORMAT.into(),
            robot: robot.name.clone(),
            joints: robot.joint_names(),
            samples: vec![Sample { t: 0.0, q: q.clone() }, Sample { t: 0.01, q }],
            events: vec![Event { t: 0.0, kind: EventKind::Grasp, finger: "left".into() }],
            squeeze_mm: 2.0,
            object: None,
        }
    }

    #[test]
    fn a_valid_program_round_trips() {
        let robot = RobotModel::dexter();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.json");
        program().write(&path, &robot).unwrap();
        assert_eq!(Program::read(&path, &robot).unwrap(), program());
    }

    #[test]
    fn a_leading_byte_order_mark_is_skipped() {
        let robot = RobotModel::dexter();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.json");
        program().write(&path, &robot).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, format!("\u{feff}{text}")).unwrap();
        assert_eq!(Program::read(&path, &robot).unwrap(), program());
    }

    #[test]
    fn limits_time_order_and_nan_are_refused() {
        let robot = RobotModel::dexter();
        let mut p = program();
        p.samples[1].q[1] = 1.0; // left distal is ≤ 0
        let e = p.validate(&robot, "p.json").unwrap_err().to_string();
        assert!(e.contains("samples[1].q[1]") && e.contains("left_distal") && e.contains("outside"), "{e}");
        let mut p = program();
        p.samples[1].t = 0.0;
        let e = p.validate(&robot, "p.json").unwrap_err().to_string();
        assert!(e.contains("samples[1].t") && e.contains("increase"), "{e}");
        let mut p = program();
        p.samples[0].q[2] = f64::NAN;
        assert!(p.validate(&robot, "p.json").unwrap_err().to_string().contains("finite"));
        let mut p = program();
        p.events[0].finger = "thumb".into();
        assert!(p.validate(&robot, "p.json").is_err());
        let mut p = program();
        p.robot = "explorer".into();
        assert!(p.validate(&robot, "p.json").is_err());
        // Nothing is written for an invalid program.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.json");
        let mut p = program();
        p.samples[0].t = f64::INFINITY;
        assert!(p.write(&path, &robot).is_err());
        assert!(!path.exists());
        // JSON cannot carry NaN: a file with a null or a string there is refused.
        std::fs::write(&path, serde_json::to_string(&program()).unwrap().replace("-0.3", "null")).unwrap();
        assert!(Program::read(&path, &robot).is_err());
    }
    /// A finger of two joints, the second a mimic of the first (× 0.5 + 0.1).
    fn mimic_tree() -> TreeModel {
        let urdf = r#"<robot name="pinch">
          <link name="palm"/><link name="a"/><link name="tip"/>
          <joint name="j1" type="revolute"><parent link="palm"/><child link="a"/>
            <axis xyz="0 0 1"/><limit lower="-1.0" upper="1.0"/></joint>
          <joint name="j2" type="revolute"><parent link="a"/><child link="tip"/>
            <origin xyz="0.05 0 0"/><axis xyz="0 0 1"/><limit lower="-0.5" upper="0.6"/>
            <mimic joint="j1" multiplier="0.5" offset="0.1"/></joint>
        </robot>"#;
        waldo_robot::parse_urdf(urdf, "pinch.urdf".as_ref()).unwrap()
    }

    fn tree_program(q: Vec<Vec<f64>>) -> Program {
        Program {
            format: PROGRAM_FORMAT.into(),
            robot: "pinch".into(),
            joints: vec!["j1".into(), "j2".into()],
            samples: q.into_iter().enumerate().map(|(i, q)| Sample { t: i as f64 * 0.01, q }).collect(),
            events: vec![Event { t: 0.0, kind: EventKind::Grasp, finger: "tip".into() }],
            squeeze_mm: 2.0,
            object: None,
        }
    }

    #[test]
    fn a_urdf_program_is_held_to_the_exact_limits_and_its_mimic_joints() {
        let tree = mimic_tree();
        // At the limits exactly, the mimic at its master's image: valid, and it round-trips.
        let good = tree_program(vec![vec![1.0, 0.6], vec![-1.0, -0.4], vec![0.2, 0.2]]);
        good.validate_urdf(&tree, "p.json").unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.json");
        good.write_urdf(&path, &tree).unwrap();
        assert_eq!(Program::read_urdf(&path, &tree).unwrap(), good);
        // One ulp beyond a limit is refused (no tolerance), naming the sample and joint.
        let over = tree_program(vec![vec![1.0f64.next_up_compat(), 0.6]]);
        let e = over.validate_urdf(&tree, "p.json").unwrap_err().to_string();
        assert!(e.contains("samples[0].q[0] (j1)") && e.contains("URDF range"), "{e}");
        // A mimic joint off its master's image.
        let off = tree_program(vec![vec![0.2, 0.25]]);
        let e = off.validate_urdf(&tree, "p.json").unwrap_err().to_string();
        assert!(e.contains("samples[0].q[1] (j2)") && e.contains("mimic"), "{e}");
        // Joints in another order, an unknown fingertip, a planar object, NaN.
        let mut p = good.clone();
        p.joints.swap(0, 1);
        assert!(p.validate_urdf(&tree, "p.json").unwrap_err().to_string().contains("field `joints`"));
        let mut p = good.clone();
        p.events[0].finger = "thumb".into();
        assert!(p.validate_urdf(&tree, "p.json").unwrap_err().to_string().contains("no link `thumb`"));
        let mut p = good.clone();
        p.object = Some(ProgramObject { radius: 25.0, planned: vec![], demonstrated: vec![] });
        assert!(p.validate_urdf(&tree, "p.json").unwrap_err().to_string().contains("field `object`"));
        let mut p = good;
        p.samples[1].q[0] = f64::NAN;
        assert!(p.validate_urdf(&tree, "p.json").unwrap_err().to_string().contains("finite"));
        assert!(p.write_urdf(&dir.path().join("q.json"), &tree).is_err() && !dir.path().join("q.json").exists());
    }

    /// `f64::next_up` (Rust 1.86) for the workspace's minimum Rust.
    trait NextUp {
        fn next_up_compat(self) -> f64;
    }

    impl NextUp for f64 {
        fn next_up_compat(self) -> f64 {
            f64::from_bits(self.to_bits() + 1)
        }
    }
}
