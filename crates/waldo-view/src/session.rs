//! The session: everything the view draws, frame by frame — the `waldo-session/1` JSON
//! that the server sends to the page, and that other commands may write as a *layer
//! file* beside their outputs (see the crate docs for the schema).
//!
//! Units mm and s; poses are `[x, y, z, qw, qx, qy, qz]` (object → hand base frame, or
//! for the robot's pieces robot frame → robot frame); all points are in the hand's base
//! frame except the robot's, which are in the robot's own frame and placed in the view by
//! [`RobotInfo::placement`], and a URDF robot hand's link poses, which are in the hand's
//! root frame and placed by [`RobotHandInfo::placement`].

use std::path::Path;

use nalgebra::{Isometry3, Point3, Vector3};
use serde::{Deserialize, Serialize};
use waldo_hand::data::finger_frame;
use waldo_hand::HandData;
use waldo_scene::unit_quaternion;

use crate::error::ViewError;

/// The `format` string of a session document.
pub const SESSION_FORMAT: &str = "waldo-session/1";

/// The virtual object's shape, as in a `waldo-scene/1` file's `object`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase")]
pub enum ObjectShape {
    Sphere {
        radius: f64,
    },
    Ellipsoid {
        radii: [f64; 3],
    },
    /// About the object's z axis, flat caps.
    Cylinder {
        radius: f64,
        half_length: f64,
    },
    /// Outer half sizes, edges rounded with `corner_radius`.
    Box {
        half_extents: [f64; 3],
        #[serde(default)]
        corner_radius: f64,
    },
    /// A planar object: a closed outline in the object's x–y plane (flat `[x0, y0, x1,
    /// y1, …]`, counter-clockwise), extruded ±`half_length` along z.
    Outline {
        points: Vec<f64>,
        half_length: f64,
    },
}

impl From<&waldo_scene::Shape> for ObjectShape {
    fn from(s: &waldo_scene::Shape) -> Self {
        use waldo_scene::Shape;
        match s {
            Shape::Sphere(s) => ObjectShape::Sphere { radius: s.radius },
            Shape::Ellipsoid(e) => ObjectShape::Ellipsoid { radii: e.radii },
            Shape::Cylinder(c) => ObjectShape::Cylinder { radius: c.radius, half_length: c.half_length },
            Shape::Box(b) => ObjectShape::Box { half_extents: b.half_extents, corner_radius: b.corner_radius },
        }
    }
}

impl ObjectShape {
    /// Sizes, which must be finite and non-negative (an outline's points are checked
    /// apart).
    fn numbers(&self) -> Vec<f64> {
        match self {
            ObjectShape::Sphere { radius } => vec![*radius],
            ObjectShape::Ellipsoid { radii } => radii.to_vec(),
            ObjectShape::Cylinder { radius, half_length } => vec![*radius, *half_length],
            ObjectShape::Box { half_extents, corner_radius } => {
                let mut v = half_extents.to_vec();
                v.push(*corner_radius);
                v
            }
            ObjectShape::Outline { half_length, .. } => vec![*half_length],
        }
    }

    /// An outline's points: finite, whole pairs, at least three of them.
    fn check_points(&self) -> Result<(), String> {
        if let ObjectShape::Outline { points, .. } = self {
            if !points.chunks_exact(2).remainder().is_empty()
                || points.len() < 6
                || !points.iter().all(|v| v.is_finite())
            {
                return Err(
                    "field `object.points`: an outline is a flat list of at least three finite x, y pairs".into()
                );
            }
        }
        Ok(())
    }
}

/// The robot hand shown beside the human hand (Ch. 7's reproduction).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotInfo {
    /// The robot model's name (`dexter`).
    pub name: String,
    /// Finger names, in the order of each frame's `robot` polylines.
    #[serde(default)]
    pub fingers: Vec<String>,
    /// Fingertip radius per finger (mm), drawn as a ball on each chain's last point.
    #[serde(default)]
    pub tip_radius: Vec<f64>,
    /// Radius of the drawn links (mm).
    #[serde(default = "default_link_radius")]
    pub link_radius: f64,
    /// Robot frame → view (hand base) frame, `[x, y, z, qw, qx, qy, qz]`. A planar robot
    /// works in its x–y plane.
    #[serde(default = "default_placement")]
    pub placement: [f64; 7],
    /// Radius of the round object the robot holds (a ball in the view); without it the
    /// robot's object takes the header's `object` shape.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub object_radius: Option<f64>,
    /// A palm in the robot's plane: the segment `[x0, y0, x1, y1]` (robot frame) objects
    /// rest on, drawn as a slab below it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub palm: Option<[f64; 4]>,
}

fn default_link_radius() -> f64 {
    5.0
}

/// Where a planar robot stands unless a session says otherwise: beside the hand, 200 mm
/// beyond the little finger (−z) and 40 mm back along x, its working plane (robot x–y)
/// turned to face the viewer as the palm does — robot y (up its fingers) along the
/// hand's x (up the fingers), robot x along the hand's z.
pub fn default_placement() -> [f64; 7] {
    // −120° about (1, 1, 1): x → z, y → x, z → y.
    [-40.0, 0.0, -200.0, 0.5, -0.5, -0.5, -0.5]
}

/// Where a URDF robot hand stands unless a session says otherwise: beside the hand,
/// 200 mm beyond the little finger (−z), its root frame taken as MediaPipe's wrist frame
/// (the convention of dex-retargeting's hands: root z up the fingers, x out of the palm,
/// y toward the thumb) and turned onto the view's (x up the fingers, y out of the palm,
/// z toward the thumb).
pub fn default_hand_placement() -> [f64; 7] {
    // +120° about (1, 1, 1): x → y, y → z, z → x.
    [0.0, 0.0, -200.0, 0.5, 0.5, 0.5, 0.5]
}

fn identity_pose() -> [f64; 7] {
    [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
}

fn unit_scale() -> [f64; 3] {
    [1.0; 3]
}

/// The file format of a robot hand's mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MeshFormat {
    /// Wavefront OBJ (its `mtllib` materials are not read).
    Obj,
    /// STL, binary or ASCII.
    Stl,
}

impl MeshFormat {
    /// The format of a file by its extension (`.obj`, `.stl`, any case).
    pub fn of(path: &Path) -> Option<MeshFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Some(MeshFormat::Obj),
            "stl" => Some(MeshFormat::Stl),
            _ => None,
        }
    }

    /// The HTTP content type the server sends it with.
    pub fn content_type(self) -> &'static str {
        match self {
            MeshFormat::Obj => "model/obj",
            MeshFormat::Stl => "model/stl",
        }
    }
}

/// What a robot hand's visual looks like, in its own frame (mm). As in URDF: a box is
/// centred on its frame; a cylinder and a capsule lie along z, centred, `length` being the
/// cylinder's (a capsule adds a half ball of `radius` on each end).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "lowercase")]
pub enum HandGeometry {
    /// A mesh file the view's server serves at `url` (a path on the server, `/mesh/…`).
    Mesh {
        url: String,
        format: MeshFormat,
        /// From the file's units to mm, per axis (a URDF's `scale` × 1000: URDF meshes are
        /// in metres).
        #[serde(default = "unit_scale")]
        scale: [f64; 3],
        /// The file as the URDF names it, for the reader.
        #[serde(default, skip_serializing_if = "String::is_empty")]
        file: String,
    },
    /// Full sizes along x, y, z.
    Box {
        size: [f64; 3],
    },
    Cylinder {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
    Capsule {
        radius: f64,
        length: f64,
    },
}

impl HandGeometry {
    /// Sizes (must be finite and non-negative) and mesh scales (finite).
    fn numbers(&self) -> (Vec<f64>, Vec<f64>) {
        match self {
            HandGeometry::Mesh { scale, .. } => (vec![], scale.to_vec()),
            HandGeometry::Box { size } => (size.to_vec(), vec![]),
            HandGeometry::Cylinder { radius, length } | HandGeometry::Capsule { radius, length } => {
                (vec![*radius, *length], vec![])
            }
            HandGeometry::Sphere { radius } => (vec![*radius], vec![]),
        }
    }
}

/// One visual element of a robot hand's link: a geometry placed in the link's frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HandVisual {
    #[serde(flatten)]
    pub geometry: HandGeometry,
    /// Visual frame → link frame, `[x, y, z, qw, qx, qy, qz]`.
    #[serde(default = "identity_pose")]
    pub origin: [f64; 7],
}

/// One link of a robot hand.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HandLink {
    pub name: String,
    /// Its parent link (index into [`RobotHandInfo::links`]); absent for the root.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parent: Option<usize>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub visuals: Vec<HandVisual>,
}

/// A robot hand read from a URDF file, drawn link by link: each frame's `robot_hand`
/// gives every link's pose, in [`links`](Self::links) order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotHandInfo {
    /// The URDF's robot name (`allegro_right`).
    pub name: String,
    /// The hand's root frame → view (hand base) frame, `[x, y, z, qw, qx, qy, qz]`;
    /// default [`default_hand_placement`].
    #[serde(default = "default_hand_placement")]
    pub placement: [f64; 7],
    #[serde(default)]
    pub links: Vec<HandLink>,
}

/// The parts of a session that do not change from frame to frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub format: String,
    #[serde(default)]
    pub title: String,
    /// What each layer was made from, for the reader (shown on the page).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sources: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub object: Option<ObjectShape>,
    /// Radius of the virtual fingertips' caps (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fingertip_radius: Option<f64>,
    /// Unit of the contact forces (`N`, or `mm` for the virtual spring's k·depth with
    /// k = 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_unit: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<RobotInfo>,
    /// A robot hand read from URDF, beside the human hand.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot_hand: Option<RobotHandInfo>,
}

impl Default for Header {
    fn default() -> Self {
        Header {
            format: SESSION_FORMAT.into(),
            title: String::new(),
            sources: vec![],
            object: None,
            fingertip_radius: None,
            force_unit: None,
            robot: None,
            robot_hand: None,
        }
    }
}

/// A contact of one finger (human or robot) with an object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// `thumb`, `index`, … or a robot finger's name.
    pub finger: String,
    /// The contact point (mm; hand base frame, or robot frame for a robot's contact).
    pub point: [f64; 3],
    /// The force the finger applies to the object at that point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force: Option<[f64; 3]>,
}

/// One instant of a session. Every field but `t` may be absent (the page then hides that
/// layer for the frame).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Frame {
    /// Time (s).
    pub t: f64,
    /// The commanded hand (Sec. 6.2's solid black lines): polylines of joint positions,
    /// each a flat `[x0, y0, z0, x1, …]` (thumb, index, middle, ring, little, then the
    /// palm's knuckle line).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub commanded: Vec<Vec<f64>>,
    /// The virtual hand: cylispheres `[ax, ay, az, bx, by, bz, r]` (a cylinder of radius
    /// r from a to b with a ball of radius r on each end).
    #[serde(rename = "virtual", default, skip_serializing_if = "Vec::is_empty")]
    pub virtual_hand: Vec<[f64; 7]>,
    /// The object's pose (tracked when a tracked trajectory exists).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub object: Option<[f64; 7]>,
    /// The object's true pose (simulated wearer's ground truth), drawn as a ghost.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truth: Option<[f64; 7]>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub contacts: Vec<Contact>,
    /// The robot: one polyline per finger (base, joints, tip), robot frame.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub robot: Vec<Vec<f64>>,
    /// The object the robot holds, robot frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot_object: Option<[f64; 7]>,
    /// The robot fingers' contacts with its object, robot frame.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub robot_contacts: Vec<Contact>,
    /// The URDF robot hand: every link's pose (link frame → the hand's root frame), in
    /// the order of the header's `robot_hand.links`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub robot_hand: Vec<[f64; 7]>,
    /// Where the robot believes its object is (an estimate, robot frame): the frame the
    /// measured outline is drawn in, beside `robot_object`'s true pose.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot_estimate: Option<[f64; 7]>,
    /// Points of the outline the robot has measured (flat `[x0, y0, …]`, in the frame of
    /// `robot_estimate`) added since the previous frame: the outline at frame k is the
    /// previous frame's, less all but its first `measured_keep` points when that is
    /// given, then these.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub measured: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measured_keep: Option<usize>,
    /// Features the robot found on its object (flat `[x0, y0, …]` in the frame of
    /// `robot_estimate`: the crests of ridges), drawn as dots.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub features: Vec<f64>,
    /// A line of text shown with the frame (what the command is doing: a phase, an
    /// event).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
}

/// A whole session: header and frames.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Session {
    #[serde(flatten)]
    pub header: Header,
    #[serde(default)]
    pub frames: Vec<Frame>,
}

/// Round to 0.01 (mm): the view needs no more, and the JSON stays small.
#[inline]
pub fn round2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

#[inline]
fn round5(v: f64) -> f64 {
    (v * 1e5).round() / 1e5
}

/// A pose as `[x, y, z, qw, qx, qy, qz]`.
pub fn pose7(pose: &Isometry3<f64>) -> [f64; 7] {
    let t = pose.translation.vector;
    let q = pose.rotation;
    [round2(t.x), round2(t.y), round2(t.z), round5(q.w), round5(q.i), round5(q.j), round5(q.k)]
}

/// A point as `[x, y, z]`, rounded.
pub fn point3(p: &Point3<f64>) -> [f64; 3] {
    [round2(p.x), round2(p.y), round2(p.z)]
}

/// A vector as `[x, y, z]`, rounded.
pub fn vector3(v: &Vector3<f64>) -> [f64; 3] {
    [round2(v.x), round2(v.y), round2(v.z)]
}

fn push_point(line: &mut Vec<f64>, p: &Point3<f64>) {
    let q = point3(p);
    let n = line.len();
    if n >= 3 && line[n - 3..] == q {
        return;
    }
    line.extend_from_slice(&q);
}

/// The commanded hand of one pose as polylines (see [`Frame::commanded`]): every digit
/// from the base origin through each joint frame's origin to its tip, and the knuckle
/// line index → little.
pub fn commanded_polylines(data: &HandData) -> Vec<Vec<f64>> {
    let origin = Point3::origin();
    let mut out = Vec::with_capacity(6);
    let mut thumb = Vec::with_capacity(18);
    push_point(&mut thumb, &origin);
    for f in &data.thumb {
        push_point(&mut thumb, &Point3::from(f.translation.vector));
    }
    out.push(thumb);
    for chain in &data.fingers {
        let mut line = Vec::with_capacity(18);
        push_point(&mut line, &origin);
        for f in chain {
            push_point(&mut line, &Point3::from(f.translation.vector));
        }
        out.push(line);
    }
    let mut palm = Vec::with_capacity(12);
    for chain in &data.fingers {
        push_point(&mut palm, &Point3::from(chain[finger_frame::ABD].translation.vector));
    }
    out.push(palm);
    out
}

/// Number of line segments in a set of polylines.
pub fn segment_count(lines: &[Vec<f64>]) -> usize {
    lines.iter().map(|l| (l.len() / 3).saturating_sub(1)).sum()
}

impl Frame {
    /// An empty frame at time `t`.
    pub fn new(t: f64) -> Frame {
        Frame { t, ..Frame::default() }
    }

    /// Set the commanded hand from a pose's frames.
    pub fn with_commanded(mut self, data: &HandData) -> Frame {
        self.commanded = commanded_polylines(data);
        self
    }

    /// Set the object's pose.
    pub fn with_object(mut self, pose: &Isometry3<f64>) -> Frame {
        self.object = Some(pose7(pose));
        self
    }

    /// Set the object's true pose.
    pub fn with_truth(mut self, pose: &Isometry3<f64>) -> Frame {
        self.truth = Some(pose7(pose));
        self
    }

    /// Add a cylisphere of the virtual hand from `a` to `b` with radius `r`.
    pub fn add_cylisphere(&mut self, a: &Point3<f64>, b: &Point3<f64>, r: f64) {
        let (a, b) = (point3(a), point3(b));
        self.virtual_hand.push([a[0], a[1], a[2], b[0], b[1], b[2], round2(r)]);
    }

    /// Add a contact (human hand, base frame) with an optional force on the object.
    pub fn add_contact(&mut self, finger: &str, point: &Point3<f64>, force: Option<&Vector3<f64>>) {
        self.contacts.push(Contact { finger: finger.into(), point: point3(point), force: force.map(vector3) });
    }

    /// Add one robot finger's chain (base, joints, tip) in the robot's frame.
    pub fn add_robot_chain(&mut self, points: impl IntoIterator<Item = Point3<f64>>) {
        let mut line = Vec::new();
        for p in points {
            line.extend_from_slice(&point3(&p));
        }
        self.robot.push(line);
    }

    /// Replace every layer that `layer` has (a non-empty list or a present value); `t`
    /// stays.
    pub fn overlay(&mut self, layer: &Frame) {
        if !layer.commanded.is_empty() {
            self.commanded = layer.commanded.clone();
        }
        if !layer.virtual_hand.is_empty() {
            self.virtual_hand = layer.virtual_hand.clone();
        }
        if layer.object.is_some() {
            self.object = layer.object;
        }
        if layer.truth.is_some() {
            self.truth = layer.truth;
        }
        if !layer.contacts.is_empty() {
            self.contacts = layer.contacts.clone();
        }
        if !layer.robot.is_empty() {
            self.robot = layer.robot.clone();
        }
        if layer.robot_object.is_some() {
            self.robot_object = layer.robot_object;
        }
        if !layer.robot_contacts.is_empty() {
            self.robot_contacts = layer.robot_contacts.clone();
        }
        if !layer.robot_hand.is_empty() {
            self.robot_hand = layer.robot_hand.clone();
        }
        if layer.robot_estimate.is_some() {
            self.robot_estimate = layer.robot_estimate;
        }
        if !layer.measured.is_empty() || layer.measured_keep.is_some() {
            self.measured = layer.measured.clone();
            self.measured_keep = layer.measured_keep;
        }
        if !layer.features.is_empty() {
            self.features = layer.features.clone();
        }
        if layer.label.is_some() {
            self.label = layer.label.clone();
        }
    }

    fn check(&self, k: usize, hand_links: Option<usize>) -> Result<(), String> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !self.t.is_finite() {
            return Err(format!("frames[{k}].t: not a finite number"));
        }
        for (name, lines) in [("commanded", &self.commanded), ("robot", &self.robot)] {
            for (i, l) in lines.iter().enumerate() {
                if l.len() % 3 != 0 || !finite(l) {
                    return Err(format!(
                        "frames[{k}].{name}[{i}]: a polyline is a flat list of finite x, y, z triples"
                    ));
                }
            }
        }
        for (i, c) in self.virtual_hand.iter().enumerate() {
            if !finite(c) || c[6] < 0.0 {
                return Err(format!(
                    "frames[{k}].virtual[{i}]: a cylisphere is [ax, ay, az, bx, by, bz, r] with r ≥ 0"
                ));
            }
        }
        for (name, list) in [("measured", &self.measured), ("features", &self.features)] {
            if !list.chunks_exact(2).remainder().is_empty() || !finite(list) {
                return Err(format!("frames[{k}].{name}: a flat list of finite x, y pairs"));
            }
        }
        for (name, p) in [
            ("object", &self.object),
            ("truth", &self.truth),
            ("robot_object", &self.robot_object),
            ("robot_estimate", &self.robot_estimate),
        ] {
            if let Some(p) = p {
                if !finite(p) || unit_quaternion([p[3], p[4], p[5], p[6]]).is_err() {
                    return Err(format!(
                        "frames[{k}].{name}: a pose is [x, y, z, qw, qx, qy, qz] with a non-zero quaternion"
                    ));
                }
            }
        }
        for (name, list) in [("contacts", &self.contacts), ("robot_contacts", &self.robot_contacts)] {
            for (i, c) in list.iter().enumerate() {
                if !finite(&c.point) || !c.force.map(|f| finite(&f)).unwrap_or(true) {
                    return Err(format!("frames[{k}].{name}[{i}]: point and force must be finite"));
                }
            }
        }
        if !self.robot_hand.is_empty() {
            match hand_links {
                None => return Err(format!("frames[{k}].robot_hand: the header has no `robot_hand` to pose")),
                Some(n) if n != self.robot_hand.len() => {
                    return Err(format!(
                        "frames[{k}].robot_hand: {} poses for the {n} links of the header's `robot_hand`",
                        self.robot_hand.len()
                    ))
                }
                Some(_) => {}
            }
            for (i, p) in self.robot_hand.iter().enumerate() {
                check_pose(p).map_err(|m| format!("frames[{k}].robot_hand[{i}]: {m}"))?;
            }
        }
        Ok(())
    }
}

/// A pose `[x, y, z, qw, qx, qy, qz]`: finite, with a quaternion that can be made unit.
fn check_pose(p: &[f64; 7]) -> Result<(), String> {
    if !p.iter().all(|v| v.is_finite()) || unit_quaternion([p[3], p[4], p[5], p[6]]).is_err() {
        return Err("a pose is [x, y, z, qw, qx, qy, qz] with a non-zero quaternion".into());
    }
    Ok(())
}

impl RobotHandInfo {
    /// The placement, every link's parent and every visual's origin, sizes and mesh URL.
    fn check(&self) -> Result<(), String> {
        check_pose(&self.placement).map_err(|m| format!("field `robot_hand.placement`: {m}"))?;
        let n = self.links.len();
        for (i, l) in self.links.iter().enumerate() {
            let at = format!("robot_hand.links[{i}]");
            if let Some(p) = l.parent {
                if p >= n || p == i {
                    return Err(format!("field `{at}.parent`: {p} is not another link (0..{n})"));
                }
            }
            for (j, v) in l.visuals.iter().enumerate() {
                let at = format!("{at}.visuals[{j}]");
                check_pose(&v.origin).map_err(|m| format!("field `{at}.origin`: {m}"))?;
                let (sizes, scales) = v.geometry.numbers();
                if !sizes.iter().all(|x| x.is_finite() && *x >= 0.0) || !scales.iter().all(|x| x.is_finite()) {
                    return Err(format!("field `{at}`: sizes must be finite and non-negative, scales finite"));
                }
                if let HandGeometry::Mesh { url, .. } = &v.geometry {
                    if !url.starts_with('/') || url.starts_with("//") || url.chars().any(|c| c.is_whitespace()) {
                        return Err(format!(
                            "field `{at}.url`: `{url}` is not a path on the view's server (`/mesh/…`)"
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

impl Session {
    /// An empty session with a title.
    pub fn new(title: &str) -> Session {
        Session { header: Header { title: title.into(), ..Header::default() }, frames: vec![] }
    }

    /// Check the format and every frame (finite numbers, whole triples, unit-able
    /// quaternions); the message names the offending entry.
    pub fn validate(&self) -> Result<(), String> {
        if self.header.format != SESSION_FORMAT {
            return Err(format!(
                "field `format`: unknown format `{}` (expected `{SESSION_FORMAT}`)",
                self.header.format
            ));
        }
        if let Some(o) = &self.header.object {
            if o.numbers().iter().any(|v| !v.is_finite() || *v < 0.0) {
                return Err("field `object`: sizes must be finite and non-negative".into());
            }
            o.check_points()?;
        }
        if let Some(r) = &self.header.robot {
            let p = &r.placement;
            if !p.iter().all(|v| v.is_finite()) || unit_quaternion([p[3], p[4], p[5], p[6]]).is_err() {
                return Err(
                    "field `robot.placement`: a pose [x, y, z, qw, qx, qy, qz] with a non-zero quaternion".into()
                );
            }
            if !r.palm.map_or(true, |p| p.iter().all(|v| v.is_finite())) {
                return Err("field `robot.palm`: a segment [x0, y0, x1, y1] of finite numbers".into());
            }
        }
        if let Some(h) = &self.header.robot_hand {
            h.check()?;
        }
        let hand_links = self.header.robot_hand.as_ref().map(|h| h.links.len());
        for (k, f) in self.frames.iter().enumerate() {
            f.check(k, hand_links)?;
        }
        Ok(())
    }

    /// Read and validate a session (or layer) file.
    pub fn read(path: &Path) -> Result<Session, ViewError> {
        let err = |msg: String| ViewError::Session { path: path.to_path_buf(), msg };
        let text = waldo_io::read_text(path)?;
        let text = waldo_io::strip_bom(&text);
        let mut s: Session = serde_json::from_str(text).map_err(|e| waldo_io::FileError::json(path, text, &e))?;
        s.validate().map_err(err)?;
        s.normalise_quaternions();
        Ok(s)
    }

    /// Make every pose's quaternion unit, whatever its scale (a layer written by hand
    /// may carry [2, 0, 0, 0] or [1e160, 0, 0, 0]); call after [`Session::validate`].
    pub fn normalise_quaternions(&mut self) {
        let unit = |p: &mut [f64; 7]| {
            if let Ok(u) = unit_quaternion([p[3], p[4], p[5], p[6]]) {
                p[3..].copy_from_slice(&[u.w, u.i, u.j, u.k]);
            }
        };
        if let Some(r) = &mut self.header.robot {
            unit(&mut r.placement);
        }
        if let Some(h) = &mut self.header.robot_hand {
            unit(&mut h.placement);
            for v in h.links.iter_mut().flat_map(|l| l.visuals.iter_mut()) {
                unit(&mut v.origin);
            }
        }
        for f in &mut self.frames {
            for p in [&mut f.object, &mut f.truth, &mut f.robot_object, &mut f.robot_estimate].into_iter().flatten() {
                unit(p);
            }
            for p in &mut f.robot_hand {
                unit(p);
            }
        }
    }

    /// Write atomically, compact JSON.
    pub fn write(&self, path: &Path) -> Result<(), ViewError> {
        let text =
            serde_json::to_string(self).map_err(|source| ViewError::Encode { path: path.to_path_buf(), source })?;
        Ok(waldo_io::write_atomic(path, text.as_bytes())?)
    }

    /// Lay a layer session over this one: frame k of the layer overlays frame k here
    /// ([`Frame::overlay`]); frames beyond this session's end are appended; the layer's
    /// object, fingertip radius, force unit, robot and robot hand replace this session's
    /// when given, and its sources are added.
    pub fn overlay(&mut self, layer: &Session) {
        let h = &layer.header;
        if h.object.is_some() {
            self.header.object = h.object.clone();
        }
        if h.fingertip_radius.is_some() {
            self.header.fingertip_radius = h.fingertip_radius;
        }
        if h.force_unit.is_some() {
            self.header.force_unit = h.force_unit.clone();
        }
        if h.robot.is_some() {
            self.header.robot = h.robot.clone();
        }
        if h.robot_hand.is_some() {
            self.header.robot_hand = h.robot_hand.clone();
        }
        self.header.sources.extend(h.sources.iter().cloned());
        for (k, f) in layer.frames.iter().enumerate() {
            match self.frames.get_mut(k) {
                Some(mine) => mine.overlay(f),
                None => self.frames.push(f.clone()),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use waldo_hand::{forward_kinematics, HandModel, HandProfile};

    #[test]
    fn commanded_hand_has_every_bone() {
        let model = HandModel::new(HandProfile::default());
        let mut data = HandData::new();
        forward_kinematics(&model, &mut data, &Default::default());
        let lines = commanded_polylines(&data);
        assert_eq!(lines.len(), 6);
        // Thumb: origin (= TR), ABD, MPJ, IJ, tip; each finger: origin, knuckle (ABD =
        // MPJ), PIJ, DIJ, tip; the palm line: four knuckles.
        assert_eq!(segment_count(&lines), 4 + 4 * 4 + 3);
        let idx = &lines[1];
        let tip = &idx[idx.len() - 3..];
        assert!((tip[0] - (88.0 + 43.5 + 24.7 + 19.7)).abs() < 0.01);
    }

    #[test]
    fn json_round_trip_and_schema_names() {
        let mut f = Frame::new(0.5).with_object(&Isometry3::translation(1.0, 2.0, 3.0));
        f.add_cylisphere(&Point3::origin(), &Point3::new(10.0, 0.0, 0.0), 8.0);
        f.add_contact("index", &Point3::new(1.0, 2.0, 3.0), Some(&Vector3::new(0.0, -1.0, 0.0)));
        let mut s = Session::new("t");
        s.header.object = Some(ObjectShape::Sphere { radius: 25.0 });
        s.frames.push(f);
        let text = serde_json::to_string(&s).unwrap();
        assert!(
            text.contains(r#""format":"waldo-session/1""#)
                && text.contains(r#""virtual":[[0.0,0.0,0.0,10.0,0.0,0.0,8.0]]"#),
            "{text}"
        );
        assert!(text.contains(r#""object":{"shape":"sphere","radius":25.0}"#), "{text}");
        let back: Session = serde_json::from_str(&text).unwrap();
        assert_eq!(back, s);
        back.validate().unwrap();
    }

    #[test]
    fn validation_names_the_entry() {
        let mut s = Session::new("t");
        s.frames.push(Frame::new(0.0));
        s.frames.push(Frame { commanded: vec![vec![1.0, 2.0]], ..Frame::new(0.1) });
        assert!(s.validate().unwrap_err().contains("frames[1].commanded[0]"));
        s.frames[1].commanded.clear();
        s.frames[1].object = Some([0.0; 7]);
        assert!(s.validate().unwrap_err().contains("frames[1].object"));
        s.header.format = "waldo-session/9".into();
        assert!(s.validate().unwrap_err().contains("format"));
    }

    #[test]
    fn quaternions_of_any_scale_read_as_unit() {
        let mut s = Session::new("t");
        s.frames.push(Frame { object: Some([0.0, 0.0, 0.0, 1e160, 0.0, 0.0, 0.0]), ..Frame::new(0.0) });
        s.frames.push(Frame { object: Some([0.0, 0.0, 0.0, 0.0, 1e-20, 0.0, 1e-20]), ..Frame::new(0.1) });
        s.validate().unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.json");
        let text = serde_json::to_string(&s).unwrap();
        std::fs::write(&path, format!("\u{feff}{text}")).unwrap();
        let back = Session::read(&path).unwrap();
        assert_eq!(back.frames[0].object.unwrap()[3..], [1.0, 0.0, 0.0, 0.0]);
        let q = back.frames[1].object.unwrap();
        assert!((q[4] - 0.5f64.sqrt()).abs() < 1e-15 && (q[6] - 0.5f64.sqrt()).abs() < 1e-15, "{q:?}");
        s.frames[1].object = Some([0.0, 0.0, 0.0, 0.0, -0.0, 0.0, 0.0]);
        assert!(s.validate().unwrap_err().contains("frames[1].object"));
    }

    #[test]
    fn a_planar_robots_outline_estimate_and_measured_points_are_checked() {
        let mut s = Session::new("explore");
        s.header.object = Some(ObjectShape::Outline { points: vec![0.0, 0.0, 10.0, 0.0, 0.0, 10.0], half_length: 5.0 });
        s.header.robot = Some(RobotInfo {
            name: "explorer".into(),
            fingers: vec![],
            tip_radius: vec![],
            link_radius: 3.0,
            placement: default_placement(),
            object_radius: None,
            palm: Some([-50.0, 0.0, 50.0, 0.0]),
        });
        s.frames.push(Frame {
            robot_estimate: Some([1.0, 2.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
            measured: vec![1.0, 2.0, 3.0, 4.0],
            label: Some("phase 1".into()),
            ..Frame::new(0.0)
        });
        s.frames.push(Frame { measured_keep: Some(1), ..Frame::new(0.01) });
        s.validate().unwrap();
        let text = serde_json::to_string(&s).unwrap();
        assert!(
            text.contains(r#""object":{"shape":"outline","points":[0.0,0.0,10.0,0.0,0.0,10.0],"half_length":5.0}"#),
            "{text}"
        );
        assert!(text.contains(r#""palm":[-50.0,0.0,50.0,0.0]"#) && text.contains(r#""measured_keep":1"#), "{text}");
        assert_eq!(serde_json::from_str::<Session>(&text).unwrap(), s);
        let bad = |f: &dyn Fn(&mut Session)| {
            let mut b = s.clone();
            f(&mut b);
            b.validate().unwrap_err()
        };
        assert!(bad(&|b| b.frames[1].measured = vec![1.0, 2.0, 3.0]).contains("frames[1].measured"));
        assert!(bad(&|b| b.frames[0].measured[0] = f64::NAN).contains("frames[0].measured"));
        assert!(bad(&|b| b.frames[0].features = vec![1.0]).contains("frames[0].features"));
        assert!(bad(&|b| b.frames[0].robot_estimate = Some([0.0; 7])).contains("frames[0].robot_estimate"));
        let outline = |points: Vec<f64>, half_length: f64| Some(ObjectShape::Outline { points, half_length });
        assert!(bad(&|b| b.header.object = outline(vec![0.0, 0.0, 1.0, 0.0], 5.0)).contains("object.points"));
        assert!(bad(&|b| b.header.object = outline(vec![0.0, 0.0, 1.0, 0.0, 1.0], 5.0)).contains("object.points"));
        assert!(bad(&|b| b.header.object = outline(vec![0.0, 0.0, 1.0, 0.0, 1.0, f64::INFINITY], 5.0))
            .contains("object.points"));
        assert!(bad(&|b| b.header.object = outline(vec![0.0, 0.0, 1.0, 0.0, 1.0, 1.0], -1.0)).contains("object"));
        assert!(
            bad(&|b| b.header.robot.as_mut().unwrap().palm = Some([0.0, f64::NAN, 1.0, 0.0])).contains("robot.palm")
        );
        // A layer's estimate, measured points and label replace the frame's.
        let mut base = s.clone();
        let mut layer = Session::new("layer");
        layer.frames.push(Frame {
            robot_estimate: Some([5.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
            measured_keep: Some(0),
            label: Some("phase 2".into()),
            ..Frame::new(0.0)
        });
        base.overlay(&layer);
        let f = &base.frames[0];
        assert_eq!((f.robot_estimate.unwrap()[0], f.measured.len(), f.measured_keep), (5.0, 0, Some(0)));
        assert_eq!(f.label.as_deref(), Some("phase 2"));
        assert_eq!(base.frames[1].measured_keep, Some(1), "frames the layer has not are kept");
    }

    #[test]
    fn overlay_replaces_present_layers_and_appends() {
        let mut base = Session::new("base");
        base.frames.push(Frame::new(0.0).with_object(&Isometry3::identity()));
        let mut layer = Session::new("layer");
        let mut f = Frame::new(0.0);
        f.add_robot_chain([Point3::origin(), Point3::new(0.0, 100.0, 0.0)]);
        layer.frames.push(f);
        layer.frames.push(Frame::new(0.01).with_object(&Isometry3::translation(1.0, 0.0, 0.0)));
        base.overlay(&layer);
        assert_eq!(base.frames.len(), 2);
        assert!(base.frames[0].object.is_some() && base.frames[0].robot.len() == 1);
        assert_eq!(base.frames[1].object.unwrap()[0], 1.0);
    }
}
