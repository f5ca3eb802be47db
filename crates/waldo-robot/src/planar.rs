//! Planar robot hands from a small description file (`waldo-robot/1` JSON): fingers that
//! are serial chains of revolute joints in one plane, each with joint limits, a round
//! fingertip, and optionally a passive palm. Two hands of the thesis ship with the crate
//! ([`RobotModel::dexter`], Sec. 5.2.2.1, and [`RobotModel::explorer`], the exploration
//! hand of Ch. 3); their files are in `robots/` and document every figure the thesis does
//! not give.
//!
//! Kinematics are in the robot's plane (x, y; angles counter-clockwise from +x, mm and
//! rad): forward kinematics of every link point, the tip Jacobian, inverse kinematics
//! (analytic for two links; for three, analytic for a given tip orientation, with the
//! orientation chosen nearest a previous one when only the position is asked), limits and
//! workspace checks. The model is immutable; joint vectors are plain slices.

use std::f64::consts::PI;
use std::path::Path;

use nalgebra::{Point2, Vector2};
use serde::{Deserialize, Serialize};

use crate::error::RobotError;

/// The `format` string of a robot description.
pub const ROBOT_FORMAT: &str = "waldo-robot/1";

/// Most joints a finger may have.
pub const MAX_JOINTS: usize = 4;

/// The largest link, fingertip or base coordinate a description may give (mm).
pub const MAX_SIZE_MM: f64 = 1e4;
/// The widest joint range a description may give (degrees either side of zero).
pub const MAX_JOINT_DEG: f64 = 3600.0;
/// The fastest servo rate a description may give (Hz).
pub const MAX_SERVO_HZ: f64 = 1e6;

/// A joint's range (rad).
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimit {
    pub name: String,
    pub min: f64,
    pub max: f64,
}

/// One planar finger: a base point and direction, links, joints, a round tip.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotFinger {
    pub name: String,
    /// Position of the first joint in the hand plane (mm).
    pub base: Point2<f64>,
    /// Direction of the first link at zero joint angles (rad from +x).
    pub base_angle: f64,
    /// Link lengths (mm), base to tip.
    pub links: Vec<f64>,
    pub joints: Vec<JointLimit>,
    /// Radius of the round fingertip centred on the tip point (mm).
    pub tip_radius: f64,
}

/// A passive palm: a straight segment objects can rest on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Palm {
    pub from: Point2<f64>,
    pub to: Point2<f64>,
}

/// A planar robot hand.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel {
    pub name: String,
    pub about: String,
    pub fingers: Vec<RobotFinger>,
    pub palm: Option<Palm>,
    /// Fingertip force sensor range and accuracy (N).
    pub force_max_n: f64,
    pub force_accuracy_n: f64,
    pub servo_hz: f64,
}

// ---- description file -------------------------------------------------------------

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct JointFile {
    name: String,
    min_deg: f64,
    max_deg: f64,
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct FingerFile {
    name: String,
    base: [f64; 2],
    base_angle_deg: f64,
    links: Vec<f64>,
    joints: Vec<JointFile>,
    tip_radius: f64,
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct PalmFile {
    from: [f64; 2],
    to: [f64; 2],
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct ForceFile {
    max_n: f64,
    accuracy_n: f64,
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RobotFile {
    format: String,
    name: String,
    #[serde(default)]
    about: String,
    fingers: Vec<FingerFile>,
    #[serde(default)]
    palm: Option<PalmFile>,
    force_sensor: ForceFile,
    servo_hz: f64,
}

impl RobotModel {
    /// Dexter, the two-fingered hand of Sec. 5.2.2.1 (the shipped `robots/dexter.json`).
    pub fn dexter() -> Self {
        Self::from_json_str(include_str!("../robots/dexter.json"), "robots/dexter.json")
            .expect("the shipped Dexter description is valid")
    }

    /// The exploration hand of Ch. 3 (the shipped `robots/explorer.json`).
    pub fn explorer() -> Self {
        Self::from_json_str(include_str!("../robots/explorer.json"), "robots/explorer.json")
            .expect("the shipped explorer description is valid")
    }

    /// A shipped robot by name.
    pub fn builtin(name: &str) -> Option<Self> {
        match name {
            "dexter" => Some(Self::dexter()),
            "explorer" => Some(Self::explorer()),
            _ => None,
        }
    }

    /// Read a description file.
    pub fn read(path: &Path) -> Result<Self, RobotError> {
        let text = waldo_io::read_text(path)?;
        Self::from_json_str(&text, &path.display().to_string())
    }

    /// Parse and validate a description; `file` names the source in errors.
    pub fn from_json_str(text: &str, file: &str) -> Result<Self, RobotError> {
        let path = Path::new(file);
        let text = waldo_io::strip_bom(text);
        let f: RobotFile = serde_json::from_str(text).map_err(|e| waldo_io::FileError::json(path, text, &e))?;
        let field = |field: String, msg: String| RobotError::from(waldo_io::FileError::field(path, field, msg));
        waldo_io::check_format_name(&f.format, ROBOT_FORMAT).map_err(|msg| field("format".into(), msg))?;
        if f.fingers.is_empty() {
            return Err(field("fingers".into(), "a hand needs at least one finger".into()));
        }
        let finite = |v: f64, name: String| {
            if v.is_finite() {
                Ok(v)
            } else {
                Err(field(name, format!("must be a finite number, got {v}")))
            }
        };
        let mut fingers = Vec::new();
        for (i, ff) in f.fingers.iter().enumerate() {
            let at = |s: &str| format!("fingers[{i}].{s}");
            if ff.links.is_empty() || ff.links.len() > MAX_JOINTS {
                return Err(field(
                    at("links"),
                    format!("a finger has 1 to {MAX_JOINTS} links, got {}", ff.links.len()),
                ));
            }
            if ff.joints.len() != ff.links.len() {
                return Err(field(
                    at("joints"),
                    format!("one joint per link: {} links, {} joints", ff.links.len(), ff.joints.len()),
                ));
            }
            for (k, l) in ff.links.iter().enumerate() {
                if !(l.is_finite() && *l > 0.0) {
                    return Err(field(at(&format!("links[{k}]")), format!("a link length must be positive, got {l}")));
                }
                if *l > MAX_SIZE_MM {
                    return Err(field(at(&format!("links[{k}]")), format!("{l:e} mm is beyond {MAX_SIZE_MM:e} mm")));
                }
            }
            let mut joints = Vec::new();
            for (k, j) in ff.joints.iter().enumerate() {
                let min = finite(j.min_deg, at(&format!("joints[{k}].min_deg")))?;
                let max = finite(j.max_deg, at(&format!("joints[{k}].max_deg")))?;
                if min.abs().max(max.abs()) > MAX_JOINT_DEG {
                    return Err(field(
                        at(&format!("joints[{k}]")),
                        format!("a joint range within ±{MAX_JOINT_DEG}° is expected, got [{min}, {max}]"),
                    ));
                }
                if min > max {
                    return Err(field(at(&format!("joints[{k}]")), format!("min_deg {min} is above max_deg {max}")));
                }
                joints.push(JointLimit { name: j.name.clone(), min: min.to_radians(), max: max.to_radians() });
            }
            let tip_radius = finite(ff.tip_radius, at("tip_radius"))?;
            if tip_radius < 0.0 {
                return Err(field(at("tip_radius"), format!("cannot be negative, got {tip_radius}")));
            }
            if tip_radius > MAX_SIZE_MM {
                return Err(field(at("tip_radius"), format!("{tip_radius:e} mm is beyond {MAX_SIZE_MM:e} mm")));
            }
            for (k, v) in ff.base.iter().enumerate() {
                if v.abs() > MAX_SIZE_MM {
                    return Err(field(at(&format!("base[{k}]")), format!("{v:e} mm is beyond {MAX_SIZE_MM:e} mm")));
                }
            }
            fingers.push(RobotFinger {
                name: ff.name.clone(),
                base: Point2::new(finite(ff.base[0], at("base[0]"))?, finite(ff.base[1], at("base[1]"))?),
                base_angle: finite(ff.base_angle_deg, at("base_angle_deg"))?.to_radians(),
                links: ff.links.clone(),
                joints,
                tip_radius,
            });
        }
        let palm = match &f.palm {
            Some(p) => Some(Palm {
                from: Point2::new(finite(p.from[0], "palm.from[0]".into())?, finite(p.from[1], "palm.from[1]".into())?),
                to: Point2::new(finite(p.to[0], "palm.to[0]".into())?, finite(p.to[1], "palm.to[1]".into())?),
            }),
            None => None,
        };
        let positive = |v: f64, name: &str| {
            let v = finite(v, name.into())?;
            if v > 0.0 {
                Ok(v)
            } else {
                Err(field(name.into(), format!("must be positive, got {v}")))
            }
        };
        let force_accuracy_n = finite(f.force_sensor.accuracy_n, "force_sensor.accuracy_n".into())?;
        if force_accuracy_n < 0.0 {
            return Err(field("force_sensor.accuracy_n".into(), format!("cannot be negative, got {force_accuracy_n}")));
        }
        let servo_hz = positive(f.servo_hz, "servo_hz")?;
        if servo_hz > MAX_SERVO_HZ {
            return Err(field("servo_hz".into(), format!("{servo_hz:e} Hz is beyond {MAX_SERVO_HZ:e} Hz")));
        }
        Ok(RobotModel {
            name: f.name,
            about: f.about,
            fingers,
            palm,
            force_max_n: positive(f.force_sensor.max_n, "force_sensor.max_n")?,
            force_accuracy_n,
            servo_hz,
        })
    }

    /// The finger with this name.
    pub fn finger(&self, name: &str) -> Option<&RobotFinger> {
        self.fingers.iter().find(|f| f.name == name)
    }

    /// Every joint name, finger by finger (the column order of a robot program).
    pub fn joint_names(&self) -> Vec<String> {
        self.fingers.iter().flat_map(|f| f.joints.iter().map(|j| j.name.clone())).collect()
    }

    /// Total number of joints.
    pub fn dof(&self) -> usize {
        self.fingers.iter().map(|f| f.joints.len()).sum()
    }
}

// ---- kinematics ---------------------------------------------------------------------

/// Wrap an angle into (−π, π].
pub fn wrap(a: f64) -> f64 {
    let mut a = a % (2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    } else if a <= -PI {
        a += 2.0 * PI;
    }
    a
}

#[inline]
fn dir(a: f64) -> Vector2<f64> {
    Vector2::new(a.cos(), a.sin())
}

/// A joint the IK solution would put outside its range.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitViolation {
    pub joint: String,
    pub value: f64,
    pub min: f64,
    pub max: f64,
}

impl RobotFinger {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The tip point and the last link's direction for joint angles `q`.
    pub fn tip(&self, q: &[f64]) -> (Point2<f64>, f64) {
        let mut p = self.base;
        let mut a = self.base_angle;
        for (l, qi) in self.links.iter().zip(q) {
            a += qi;
            p += dir(a) * *l;
        }
        (p, a)
    }

    /// The base, every joint and the tip, in order (`links.len() + 1` points).
    pub fn points(&self, q: &[f64], out: &mut Vec<Point2<f64>>) {
        out.clear();
        let mut p = self.base;
        let mut a = self.base_angle;
        out.push(p);
        for (l, qi) in self.links.iter().zip(q) {
            a += qi;
            p += dir(a) * *l;
            out.push(p);
        }
    }

    /// d tip / d q (2 × n, columns per joint): each joint swings the rest of the chain.
    pub fn jacobian(&self, q: &[f64]) -> [[f64; 2]; MAX_JOINTS] {
        let (tip, _) = self.tip(q);
        let mut cols = [[0.0; 2]; MAX_JOINTS];
        let mut p = self.base;
        let mut a = self.base_angle;
        for (k, (l, qi)) in self.links.iter().zip(q).enumerate() {
            a += qi;
            let r = tip - p;
            cols[k] = [-r.y, r.x]; // ẑ × r
            p += dir(a) * *l;
        }
        cols
    }

    /// The joints outside their ranges.
    pub fn violations(&self, q: &[f64]) -> Vec<LimitViolation> {
        self.joints
            .iter()
            .zip(q)
            .filter(|(j, v)| **v < j.min - 1e-9 || **v > j.max + 1e-9 || !v.is_finite())
            .map(|(j, v)| LimitViolation { joint: j.name.clone(), value: *v, min: j.min, max: j.max })
            .collect()
    }

    /// Whether `q` respects every joint range.
    pub fn within_limits(&self, q: &[f64]) -> bool {
        self.violations(q).is_empty()
    }

    /// Two-link IK of the chain from joint `first` (its origin at `origin`, the chain
    /// direction before it `a0`) to `target`: both elbow branches, each as (q_first,
    /// q_second).
    fn two_link(&self, first: usize, origin: Point2<f64>, a0: f64, target: Point2<f64>) -> Option<[(f64, f64); 2]> {
        let (l1, l2) = (self.links[first], self.links[first + 1]);
        let d = target - origin;
        let r2 = d.norm_squared();
        let c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if !(-1.0 - 1e-12..=1.0 + 1e-12).contains(&c2) {
            return None;
        }
        let c2 = c2.clamp(-1.0, 1.0);
        let s2 = (1.0 - c2 * c2).sqrt();
        let phi = d.y.atan2(d.x);
        let branch = |s: f64| {
            let q2 = s.atan2(c2);
            let q1 = wrap(phi - (l2 * s).atan2(l1 + l2 * c2) - a0);
            (q1, q2)
        };
        Some([branch(s2), branch(-s2)])
    }

    /// Two-link IK ignoring the joint ranges, for planners that measure how far a target
    /// is from feasible: the elbow branch nearest `prev`, and how far (mm) the target
    /// lies outside the annulus the links reach (0 inside; outside, the straight or
    /// folded chain pointing at the target). `None` for other than two joints.
    pub fn ik_unlimited(&self, target: Point2<f64>, prev: &[f64]) -> Option<([f64; 2], f64)> {
        if self.dof() != 2 || !(target.x.is_finite() && target.y.is_finite()) {
            return None;
        }
        let (l1, l2) = (self.links[0], self.links[1]);
        let r = (target - self.base).norm();
        let (lo, hi) = ((l1 - l2).abs(), l1 + l2);
        let excess = (r - hi).max(lo - r).max(0.0);
        let reachable =
            if excess > 0.0 && r > 0.0 { self.base + (target - self.base) * (r.clamp(lo, hi) / r) } else { target };
        let sols = self.two_link(0, self.base, self.base_angle, reachable)?;
        let d = |c: &(f64, f64)| wrap(c.0 - prev[0]).powi(2) + wrap(c.1 - prev[1]).powi(2);
        let best = if d(&sols[0]) <= d(&sols[1]) { sols[0] } else { sols[1] };
        Some(([best.0, best.1], excess))
    }

    /// How far joint angles are outside their ranges (rad, summed over joints; 0 inside).
    pub fn limit_excess(&self, q: &[f64]) -> f64 {
        self.joints.iter().zip(q).map(|(j, v)| (j.min - v).max(0.0) + (v - j.max).max(0.0)).sum()
    }

    /// Inverse kinematics for a tip position: the solution within limits nearest `prev`
    /// (two links: the elbow branch; three links: the tip orientation nearest the one
    /// `prev` had, searched outward from it). Writes `q`; errors when no solution inside
    /// the limits exists.
    pub fn ik(&self, target: Point2<f64>, prev: &[f64], q: &mut [f64]) -> Result<(), RobotError> {
        let unreachable =
            |why: String| RobotError::Unreachable { finger: self.name.clone(), x: target.x, y: target.y, why };
        if !(target.x.is_finite() && target.y.is_finite()) {
            return Err(unreachable("the target is not finite".into()));
        }
        let reach: f64 = self.links.iter().sum();
        if (target - self.base).norm() > reach + 1e-9 {
            return Err(unreachable(format!(
                "{:.2} mm from the base, beyond the reach of {reach:.2} mm",
                (target - self.base).norm()
            )));
        }
        match self.dof() {
            1 => {
                let d = target - self.base;
                if (d.norm() - self.links[0]).abs() > 1e-6 {
                    return Err(unreachable("a one-link finger reaches only its circle".into()));
                }
                q[0] = wrap(d.y.atan2(d.x) - self.base_angle);
                if !self.within_limits(&q[..1]) {
                    return Err(unreachable("outside the joint range".into()));
                }
                Ok(())
            }
            2 => {
                let sols = self
                    .two_link(0, self.base, self.base_angle, target)
                    .ok_or_else(|| unreachable("outside the annulus of the two links".into()))?;
                let mut best: Option<(f64, [f64; 2])> = None;
                for (a, b) in sols {
                    let cand = [a, b];
                    if self.within_limits(&cand) {
                        let d = (a - prev[0]).powi(2) + (b - prev[1]).powi(2);
                        if best.map(|(bd, _)| d < bd).unwrap_or(true) {
                            best = Some((d, cand));
                        }
                    }
                }
                let (_, c) = best.ok_or_else(|| unreachable("reachable only outside the joint ranges".into()))?;
                q[..2].copy_from_slice(&c);
                Ok(())
            }
            _ => {
                // Three or more: the last link's direction is searched outward from its
                // previous value, each candidate solved exactly by `ik_pose`.
                let (_, prev_dir) = self.tip(prev);
                let steps = 720;
                for i in 0..=steps {
                    // 0, +δ, −δ, +2δ, ... up to ±π
                    let k = (i + 1) / 2;
                    let sign = if i % 2 == 1 { 1.0 } else { -1.0 };
                    let phi = prev_dir + sign * k as f64 * 2.0 * PI / steps as f64;
                    if self.ik_pose(target, phi, prev, q).is_ok() {
                        return Ok(());
                    }
                }
                Err(unreachable("no tip orientation reaches it inside the joint ranges".into()))
            }
        }
    }

    /// IK of a three-link (or longer) finger for a tip position and last-link direction
    /// (the fingertip orientation the rolling contact asks for). Joints before the last
    /// three keep `prev`.
    pub fn ik_pose(&self, target: Point2<f64>, tip_dir: f64, prev: &[f64], q: &mut [f64]) -> Result<(), RobotError> {
        let n = self.dof();
        let unreachable =
            |why: String| RobotError::Unreachable { finger: self.name.clone(), x: target.x, y: target.y, why };
        if n < 3 {
            return Err(unreachable("a tip orientation needs three joints".into()));
        }
        let fixed = n - 3;
        let mut origin = self.base;
        let mut a = self.base_angle;
        for k in 0..fixed {
            a += prev[k];
            origin += dir(a) * self.links[k];
            q[k] = prev[k];
        }
        let wrist = target - dir(tip_dir) * self.links[n - 1];
        let sols = self
            .two_link(fixed, origin, a, wrist)
            .ok_or_else(|| unreachable("the wrist point is out of reach".into()))?;
        let mut best: Option<(f64, [f64; 3])> = None;
        for (qa, qb) in sols {
            let cand = [qa, qb, wrap(tip_dir - a - qa - qb)];
            let mut full = [0.0; MAX_JOINTS];
            full[..fixed].copy_from_slice(&q[..fixed]);
            full[fixed..n].copy_from_slice(&cand);
            if self.within_limits(&full[..n]) {
                let d: f64 = cand.iter().zip(&prev[fixed..n]).map(|(x, y)| (x - y).powi(2)).sum();
                if best.map(|(bd, _)| d < bd).unwrap_or(true) {
                    best = Some((d, cand));
                }
            }
        }
        let (_, c) = best.ok_or_else(|| unreachable("reachable only outside the joint ranges".into()))?;
        q[fixed..n].copy_from_slice(&c);
        Ok(())
    }

    /// Whether some joint angles within the limits put the tip at `target`.
    pub fn reachable(&self, target: Point2<f64>) -> bool {
        let mid: Vec<f64> = self.joints.iter().map(|j| 0.5 * (j.min + j.max)).collect();
        let mut q = vec![0.0; self.dof()];
        self.ik(target, &mid, &mut q).is_ok()
    }

    /// A joint vector in the middle of every range.
    pub fn mid_range(&self) -> Vec<f64> {
        self.joints.iter().map(|j| 0.5 * (j.min + j.max)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn shipped_hands_parse_and_match_the_thesis() {
        let d = RobotModel::dexter();
        assert_eq!(d.fingers.len(), 2);
        for f in &d.fingers {
            assert_eq!(f.links, vec![100.0, 100.0]);
            for j in &f.joints {
                assert!(j.max - j.min > 120f64.to_radians(), "{}: over 120° per joint", j.name);
            }
        }
        assert_eq!(d.force_max_n, 5.0);
        assert_eq!(d.force_accuracy_n, 0.1);
        let e = RobotModel::explorer();
        assert!(e.fingers.iter().all(|f| f.dof() == 3));
        assert!(e.palm.is_some());
        assert_eq!(d.joint_names(), vec!["left_proximal", "left_distal", "right_proximal", "right_distal"]);
    }

    #[test]
    fn bad_descriptions_name_the_field() {
        let text = include_str!("../robots/dexter.json");
        let e =
            RobotModel::from_json_str(&text.replace("\"links\": [100.0, 100.0]", "\"links\": [100.0, -1.0]"), "d.json")
                .unwrap_err();
        assert!(e.to_string().contains("fingers[0].links[1]"), "{e}");
        let e = RobotModel::from_json_str(&text.replace("waldo-robot/1", "waldo-robot/9"), "d.json").unwrap_err();
        assert!(e.to_string().contains("format"), "{e}");
        let e =
            RobotModel::from_json_str(&text.replace("\"min_deg\": -80.0", "\"min_deg\": 80.0"), "d.json").unwrap_err();
        assert!(e.to_string().contains("fingers[0].joints[0]"), "{e}");
        assert!(RobotModel::from_json_str("{", "d.json").unwrap_err().to_string().starts_with("d.json"));
    }

    #[test]
    fn a_leading_byte_order_mark_is_skipped() {
        let text = include_str!("../robots/dexter.json");
        let m = RobotModel::from_json_str(&format!("\u{feff}{text}"), "d.json").unwrap();
        assert_eq!(m, RobotModel::dexter());
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        for m in [RobotModel::dexter(), RobotModel::explorer()] {
            for f in &m.fingers {
                let q: Vec<f64> = f.mid_range();
                let j = f.jacobian(&q);
                for k in 0..f.dof() {
                    let h = 1e-6;
                    let mut a = q.clone();
                    let mut b = q.clone();
                    a[k] += h;
                    b[k] -= h;
                    let fd = (f.tip(&a).0 - f.tip(&b).0) / (2.0 * h);
                    assert!((fd.x - j[k][0]).abs() < 1e-5 && (fd.y - j[k][1]).abs() < 1e-5);
                }
            }
        }
    }

    #[test]
    fn unreachable_and_limit_bound_targets_are_refused() {
        let d = RobotModel::dexter();
        let f = &d.fingers[0];
        let mut q = [0.0; 2];
        let e = f.ik(Point2::new(0.0, 500.0), &[0.0, 0.0], &mut q).unwrap_err();
        assert!(e.to_string().contains("unreachable"));
        // Straight down through the palm side needs the proximal joint far past its range.
        assert!(f.ik(Point2::new(-30.0, -150.0), &[0.0, 0.0], &mut q).is_err());
        assert!(!f.within_limits(&[2.0, 0.0]));
        assert_eq!(f.violations(&[2.0, 0.0])[0].joint, "left_proximal");
    }

    proptest! {
        #[test]
        fn fk_of_ik_is_the_identity(u in prop::collection::vec(0.05..0.95f64, 6), which in 0usize..2, robot in 0usize..2) {
            let m = if robot == 0 { RobotModel::dexter() } else { RobotModel::explorer() };
            let f = &m.fingers[which];
            let q: Vec<f64> = f.joints.iter().zip(&u).map(|(j, t)| j.min + t * (j.max - j.min)).collect();
            let (tip, tip_dir) = f.tip(&q);
            let mut back = vec![0.0; f.dof()];
            f.ik(tip, &q, &mut back).unwrap();
            prop_assert!(f.within_limits(&back));
            prop_assert!((f.tip(&back).0 - tip).norm() < 1e-9);
            // From the exact previous posture the same posture comes back.
            prop_assert!(back.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-6), "{back:?} vs {q:?}");
            if f.dof() == 3 {
                f.ik_pose(tip, tip_dir, &q, &mut back).unwrap();
                prop_assert!((f.tip(&back).0 - tip).norm() < 1e-9);
                prop_assert!(wrap(f.tip(&back).1 - tip_dir).abs() < 1e-9);
            }
        }
    }
}
