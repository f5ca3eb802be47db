//! A URDF robot hand in the view: its links and visuals for the session's header, the
//! mesh files the server may send, a joint trajectory read strictly against the URDF, and
//! the session of a hand playing that trajectory beside a human hand's landmarks.
//!
//! **Visuals.** Each `<visual>` of a link becomes a [`HandVisual`]: a box, cylinder, sphere
//! or capsule as the URDF gives it (mm), or a mesh (OBJ or STL) that the server sends.
//! A link with no visual at all is drawn as a capsule along each of its child joints
//! (from the link's origin to the joint's); a mesh that cannot be drawn (no such file, a
//! format other than OBJ and STL, a file over [`MAX_MESH_BYTES`]) falls back to the same
//! capsules (or a ball when the link has no child joint), and a note says so.
//!
//! **Mesh files.** A mesh's `filename` is resolved as ROS tools resolve it:
//! `package://NAME/rest` by searching the URDF's folder and each folder above it for
//! `NAME/rest`, then `rest`; `file:///abs/path` and absolute paths as they are; anything
//! else relative to the URDF's folder. The files found make the [`MeshFiles`] allow-list,
//! built once with the session: the server answers `/mesh/K/NAME` with file K of that list
//! and nothing else. No part of a request is ever used as a path, so no request reaches a
//! file the URDF does not name.
//!
//! **Joint trajectory** ([`read_joint_trajectory`]): what `waldo retarget` writes — CSV
//! `frame,t`, then movable joints of the URDF by name, radians (metres for a prismatic
//! joint), one row per instant, time increasing. Every coordinate (movable joint that is
//! not a mimic joint) must have its column; a mimic joint's column may be left out, and
//! when given must agree with its master. Every value is finite and inside its joint's
//! URDF limits; anything else is one error naming the file, line and column. A JSON file
//! in its place is read as the hand's program (`waldo-program/1`, what `waldo plan` and
//! `waldo demo --robot` write for a URDF hand), checked against the URDF as `waldo
//! export` checks it, and its samples are played ([`read_joints_or_program`]).
//!
//! **Human landmarks** ([`landmark_polylines`]): MediaPipe's 21 points (mm, its wrist
//! frame: z from the wrist to the middle knuckle, x out of the palm, y toward the thumb)
//! drawn as the commanded hand's bones — wrist to each finger's base and along each
//! finger, and the knuckle line — turned into the view's frame by the same rotation as
//! [`default_hand_placement`], at the origin.

use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use waldo_io::{finite_field, CsvRecords, FileError};
use waldo_robot::{forward_kinematics, Geometry, JointKind, TreeData, TreeModel};

use crate::error::ViewError;
use crate::session::{
    default_hand_placement, pose7, round2, Frame, HandGeometry, HandLink, HandVisual, MeshFormat, RobotHandInfo,
    Session,
};

/// The largest mesh file the view sends (bytes); a larger one is drawn as capsules.
pub const MAX_MESH_BYTES: u64 = 64 * 1024 * 1024;

/// Radius of the capsules drawn for a link without a drawable visual (mm): 15 % of the
/// capsule's length, within these bounds.
const FALLBACK_RADIUS: [f64; 2] = [3.0, 9.0];

/// One mesh file the server may send.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MeshFile {
    /// Its route on the server: `/mesh/K/NAME`.
    pub url: String,
    /// The file (canonical: symbolic links resolved).
    pub path: PathBuf,
    pub format: MeshFormat,
}

/// The mesh files a session names: the only files the server sends besides its own page.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MeshFiles {
    files: Vec<MeshFile>,
}

impl MeshFiles {
    /// The file served at a request's path (its query already cut off), if the list has
    /// one there; `None` for any other path.
    pub fn get(&self, url: &str) -> Option<&MeshFile> {
        self.files.iter().find(|f| f.url == url)
    }

    /// Every file, in the order they were added.
    pub fn files(&self) -> &[MeshFile] {
        &self.files
    }

    pub fn len(&self) -> usize {
        self.files.len()
    }

    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }

    /// Add a file (canonicalised) and return its URL; a file already listed keeps its URL.
    pub fn add(&mut self, path: &Path) -> Result<&MeshFile, String> {
        let path = path.canonicalize().map_err(|e| format!("{}: {e}", path.display()))?;
        let format = MeshFormat::of(&path).ok_or_else(|| "not an OBJ or STL file".to_string())?;
        let meta = std::fs::metadata(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        if !meta.is_file() {
            return Err("not a file".into());
        }
        if meta.len() > MAX_MESH_BYTES {
            return Err(format!("{} bytes, more than the view sends ({MAX_MESH_BYTES})", meta.len()));
        }
        if let Some(i) = self.files.iter().position(|f| f.path == path) {
            return Ok(&self.files[i]);
        }
        let name: String = path
            .file_name()
            .map(|n| n.to_string_lossy())
            .unwrap_or_default()
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') { c } else { '_' })
            .collect();
        let url = format!("/mesh/{}/{name}", self.files.len());
        self.files.push(MeshFile { url, path, format });
        Ok(self.files.last().expect("just pushed"))
    }
}

/// Where a URDF's mesh `filename` is (see the module docs), if it names an existing
/// file; `urdf_dir` is the URDF's folder.
pub fn resolve_mesh(urdf_dir: &Path, filename: &str) -> Option<PathBuf> {
    let exists = |p: PathBuf| p.is_file().then_some(p);
    if let Some(rest) = filename.strip_prefix("package://") {
        let (package, inner) = rest.split_once('/')?;
        let inner = relative(inner)?;
        let start = urdf_dir.canonicalize().unwrap_or_else(|_| urdf_dir.to_path_buf());
        for dir in start.ancestors() {
            if let Some(p) = (!package.is_empty()).then(|| exists(dir.join(package).join(&inner))).flatten() {
                return Some(p);
            }
            if let Some(p) = exists(dir.join(&inner)) {
                return Some(p);
            }
        }
        return None;
    }
    if let Some(abs) = filename.strip_prefix("file://") {
        return exists(PathBuf::from(abs));
    }
    exists(urdf_dir.join(filename))
}

/// A `package://` path's part after the package name, as a relative path without `..`,
/// so that the search stays under the folder it looks in.
fn relative(inner: &str) -> Option<PathBuf> {
    let p = Path::new(inner);
    let ok = p.components().all(|c| matches!(c, Component::Normal(_) | Component::CurDir));
    (ok && !inner.is_empty()).then(|| p.to_path_buf())
}

/// The robot hand of a session: what the header says of it, the mesh files it names, and
/// notes for the reader (meshes drawn as capsules).
#[derive(Debug, Clone)]
pub struct HandLayer {
    pub info: RobotHandInfo,
    pub meshes: MeshFiles,
    pub notes: Vec<String>,
}

/// The header's robot hand for `model`, read from the URDF at `urdf` (its folder resolves
/// the meshes), placed at `placement`.
pub fn hand_layer(model: &TreeModel, urdf: &Path, placement: [f64; 7]) -> HandLayer {
    let dir = urdf.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut meshes = MeshFiles::default();
    // Missing or refused mesh → (why, links that fell back), in first-seen order.
    let mut fallbacks: Vec<(String, String, Vec<String>)> = Vec::new();
    let mut links = Vec::with_capacity(model.links.len());
    for (i, link) in model.links.iter().enumerate() {
        let parent = link.parent_joint.map(|j| model.joints[j].parent);
        let children: Vec<Vector3<f64>> = model
            .joints
            .iter()
            .filter(|j| j.parent == i)
            .map(|j| j.origin.translation.vector)
            .filter(|v| v.norm() > 0.5)
            .collect();
        let mut visuals = Vec::new();
        let mut fell_back = false;
        for v in &link.visuals {
            let geometry = match &v.geometry {
                Geometry::Mesh { filename, scale } => {
                    let found = match resolve_mesh(dir, filename) {
                        Some(p) => meshes.add(&p).map(|f| (f.url.clone(), f.format)),
                        None => Err("no such file".into()),
                    };
                    match found {
                        Ok((url, format)) => {
                            HandGeometry::Mesh { url, format, scale: scale.map(|s| s * 1000.0), file: filename.clone() }
                        }
                        Err(why) => {
                            match fallbacks.iter_mut().find(|(f, ..)| f == filename) {
                                Some((.., names)) => names.push(link.name.clone()),
                                None => fallbacks.push((filename.clone(), why, vec![link.name.clone()])),
                            }
                            if !fell_back {
                                fell_back = true;
                                visuals.extend(capsules(&children, Some(&v.origin)));
                            }
                            continue;
                        }
                    }
                }
                Geometry::Box { size } => HandGeometry::Box { size: size.map(round2) },
                Geometry::Cylinder { radius, length } => {
                    HandGeometry::Cylinder { radius: round2(*radius), length: round2(*length) }
                }
                Geometry::Sphere { radius } => HandGeometry::Sphere { radius: round2(*radius) },
                Geometry::Capsule { radius, length } => {
                    HandGeometry::Capsule { radius: round2(*radius), length: round2(*length) }
                }
            };
            visuals.push(HandVisual { geometry, origin: pose7(&v.origin) });
        }
        if link.visuals.is_empty() {
            visuals.extend(capsules(&children, None));
        }
        links.push(HandLink { name: link.name.clone(), parent, visuals });
    }
    let notes = fallbacks
        .into_iter()
        .map(|(file, why, names)| format!("mesh `{file}` of link {} ({why}): drawn as a capsule", names.join(", ")))
        .collect();
    HandLayer { info: RobotHandInfo { name: model.name.clone(), placement, links }, meshes, notes }
}

/// Capsules from a link's origin to each child joint's; with none, a ball at `at` (a
/// visual's origin) when given.
fn capsules(children: &[Vector3<f64>], at: Option<&Isometry3<f64>>) -> Vec<HandVisual> {
    if children.is_empty() {
        return at
            .map(|o| HandVisual {
                geometry: HandGeometry::Capsule { radius: FALLBACK_RADIUS[1] * 2.0 / 3.0, length: 0.0 },
                origin: pose7(o),
            })
            .into_iter()
            .collect();
    }
    children
        .iter()
        .map(|b| {
            let len = b.norm();
            let turn = UnitQuaternion::rotation_between(&Vector3::z(), b)
                .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
            let origin = Isometry3::from_parts(Translation3::from(b * 0.5), turn);
            let radius = round2((0.15 * len).clamp(FALLBACK_RADIUS[0], FALLBACK_RADIUS[1]));
            HandVisual { geometry: HandGeometry::Capsule { radius, length: round2(len) }, origin: pose7(&origin) }
        })
        .collect()
}

/// Every link's pose (link → root frame) after [`forward_kinematics`], as a frame's
/// `robot_hand`.
pub fn link_poses(data: &TreeData) -> Vec<[f64; 7]> {
    data.link_poses.iter().map(pose7).collect()
}

/// A joint trajectory read against a URDF.
#[derive(Debug, Clone, PartialEq)]
pub struct JointTrajectory {
    /// Per row: its time (s) and the configuration (one value per coordinate,
    /// [`TreeModel::coords`], mm and rad inside).
    pub rows: Vec<(f64, Vec<f64>)>,
}

/// Read a joint trajectory for `model` strictly (see the module docs).
pub fn read_joint_trajectory(path: &Path, model: &TreeModel) -> Result<JointTrajectory, FileError> {
    let bytes = waldo_io::read_bytes(path)?;
    parse_joint_trajectory(&bytes, path, model)
}

/// [`read_joint_trajectory`] from bytes; `path` names them in errors.
pub fn parse_joint_trajectory(bytes: &[u8], path: &Path, model: &TreeModel) -> Result<JointTrajectory, FileError> {
    let bad = |p: waldo_io::CsvProblem| FileError::csv(path, p);
    let mut csv = CsvRecords::new(bytes).map_err(bad)?;
    let headers: Vec<String> = csv.headers().iter().map(str::to_string).collect();
    let (mut frame_col, mut t_col) = (None, None);
    // Per column: the joint it gives.
    let mut joint_cols: Vec<(usize, usize)> = Vec::new();
    let mut seen: HashMap<&str, usize> = HashMap::new();
    for (c, h) in headers.iter().enumerate() {
        if let Some(first) = seen.insert(h.as_str(), c) {
            return Err(bad(
                csv.header_problem(h, format!("a second column of this name (the first is column {})", first + 1))
            ));
        }
        match h.as_str() {
            "frame" => frame_col = Some(c),
            "t" => t_col = Some(c),
            name => match model.joint(name) {
                Some(j) if model.joints[j].kind.is_movable() => joint_cols.push((c, j)),
                Some(_) => {
                    return Err(bad(
                        csv.header_problem(name, format!("a fixed joint of `{}`, which does not move", model.name))
                    ))
                }
                None if name.is_empty() => {
                    return Err(bad(csv.header_problem(&format!("(column {})", c + 1), "a column without a name")))
                }
                None => {
                    return Err(bad(csv.header_problem(
                        name,
                        format!("not a joint of `{}` (columns: frame, t, then its movable joints by name)", model.name),
                    )))
                }
            },
        }
    }
    let Some(t_col) = t_col else {
        return Err(bad(csv.header_problem("t", "the column is missing from the header (frame, t, then the joints)")));
    };
    for &j in &model.coords {
        if !joint_cols.iter().any(|(_, jj)| *jj == j) {
            let name = &model.joints[j].name;
            return Err(bad(
                csv.header_problem(name, format!("the column of joint `{name}` is missing from the header"))
            ));
        }
    }
    let mut rows: Vec<(f64, Vec<f64>)> = Vec::new();
    let mut file_values = vec![0.0; model.joints.len()];
    while let Some((line, rec)) = csv.next_record().map_err(bad)? {
        let problem =
            |column: &str, msg: String| FileError::Csv { path: path.to_path_buf(), line, column: column.into(), msg };
        if let Some(c) = frame_col {
            rec[c].parse::<u64>().map_err(|_| problem("frame", format!("`{}` is not a frame number", &rec[c])))?;
        }
        let t = finite_field(&rec[t_col]).map_err(|m| problem("t", m))?;
        if let Some((prev, _)) = rows.last() {
            if t <= *prev {
                return Err(problem("t", format!("t = {t} s does not follow the row before (t = {prev} s)")));
            }
        }
        for &(c, j) in &joint_cols {
            let joint = &model.joints[j];
            let v = finite_field(&rec[c]).map_err(|m| problem(&headers[c], m))?;
            if !(joint.file_lower <= v && v <= joint.file_upper) {
                let unit = if joint.kind == JointKind::Prismatic { "m" } else { "rad" };
                return Err(problem(
                    &headers[c],
                    format!("{v} {unit} is outside the joint's limits [{}, {}]", joint.file_lower, joint.file_upper),
                ));
            }
            file_values[j] = v;
        }
        let unit = |j: usize| if model.joints[j].kind == JointKind::Prismatic { 1000.0 } else { 1.0 };
        let q: Vec<f64> = model.coords.iter().map(|&j| file_values[j] * unit(j)).collect();
        // A mimic joint's column agrees with its master's image.
        for &(c, j) in &joint_cols {
            let joint = &model.joints[j];
            let Some(m) = &joint.mimic else { continue };
            let want = joint.to_file_unit(joint.value(&q));
            if (want - file_values[j]).abs() > 1e-6 {
                return Err(problem(
                    &headers[c],
                    format!(
                        "{} does not follow its master `{}` ({} · {} + {} = {want})",
                        file_values[j], m.joint, m.multiplier, m.joint, m.file_offset
                    ),
                ));
            }
        }
        rows.push((t, q));
    }
    if rows.is_empty() {
        return Err(FileError::Csv { path: path.to_path_buf(), line: 1, column: "(row)".into(), msg: "no row".into() });
    }
    Ok(JointTrajectory { rows })
}

/// MediaPipe landmarks of one instant: 21 points, mm, MediaPipe's wrist frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landmarks {
    /// Time (s).
    pub t: f64,
    pub points: [Point3<f64>; 21],
}

/// MediaPipe's wrist frame → the view's frame: z → x, x → y, y → z.
fn from_mediapipe(p: &Point3<f64>) -> Point3<f64> {
    Point3::new(p.z, p.x, p.y)
}

/// The bones of a hand's landmarks as the commanded hand's polylines, in the view's
/// frame: thumb, index, middle, ring and little finger from the wrist to the tip, then
/// the knuckle line index → little.
pub fn landmark_polylines(points: &[Point3<f64>; 21]) -> Vec<Vec<f64>> {
    let line = |idx: &[usize]| -> Vec<f64> {
        idx.iter()
            .flat_map(|&i| {
                let p = from_mediapipe(&points[i]);
                [round2(p.x), round2(p.y), round2(p.z)]
            })
            .collect()
    };
    let mut out: Vec<Vec<f64>> = (0..5).map(|f| line(&[0, 1 + 4 * f, 2 + 4 * f, 3 + 4 * f, 4 + 4 * f])).collect();
    out.push(line(&[5, 9, 13, 17]));
    out
}

/// A URDF hand's program (`waldo-program/1`: its movable joints in URDF order and units,
/// mimic joints included) as a joint trajectory: one row a sample, at its time. The
/// program must have been checked against `model` (`Program::read_urdf` or
/// `validate_urdf`): its samples are indexed by the model's joints.
pub fn program_trajectory(program: &waldo_plan::Program, model: &TreeModel) -> JointTrajectory {
    let column: HashMap<usize, usize> = model.movable.iter().enumerate().map(|(k, &j)| (j, k)).collect();
    let unit = |j: usize| if model.joints[j].kind == JointKind::Prismatic { 1000.0 } else { 1.0 };
    let rows = program
        .samples
        .iter()
        .map(|s| (s.t, model.coords.iter().map(|&j| s.q[column[&j]] * unit(j)).collect()))
        .collect();
    JointTrajectory { rows }
}

/// The joint trajectory of `path` for `model`: a `Q.csv` ([`read_joint_trajectory`]), or
/// a JSON file, read as the hand's `waldo-program/1` and checked against it (its joints,
/// their order, limits and mimic images) before its samples are played.
pub fn read_joints_or_program(path: &Path, model: &TreeModel) -> Result<JointTrajectory, ViewError> {
    let bytes = std::fs::read(path).map_err(|e| FileError::io(path, e))?;
    let text = String::from_utf8_lossy(&bytes);
    if waldo_io::strip_bom(&text).trim_start().starts_with('{') {
        let program = waldo_plan::Program::read_urdf(path, model)?;
        Ok(program_trajectory(&program, model))
    } else {
        Ok(parse_joint_trajectory(&bytes, path, model)?)
    }
}

/// What [`session_from_urdf`] shows.
#[derive(Debug, Clone)]
pub struct UrdfOptions<'a> {
    /// The robot hand.
    pub urdf: &'a Path,
    /// Its joint trajectory ([`read_joint_trajectory`]) or program
    /// ([`read_joints_or_program`]).
    pub joints: &'a Path,
    /// A human hand's landmarks beside it, and the file they came from (for the sources).
    pub human: Option<(&'a [Landmarks], &'a Path)>,
    /// Where the hand stands (default [`default_hand_placement`]).
    pub placement: Option<[f64; 7]>,
}

/// A robot hand's session and the mesh files it names.
#[derive(Debug, Clone)]
pub struct UrdfSession {
    pub session: Session,
    /// The server's allow-list ([`crate::serve_with_meshes`]).
    pub meshes: MeshFiles,
    /// Things worth telling the reader (meshes drawn as capsules, times that do not
    /// meet).
    pub notes: Vec<String>,
}

fn file_name(p: &Path) -> String {
    p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| p.display().to_string())
}

/// The session of a robot hand playing a joint trajectory (one frame per row, at its
/// time), with a human hand's landmarks at each frame's time when given (the last
/// landmarks at or before it).
pub fn session_from_urdf(opts: &UrdfOptions<'_>) -> Result<UrdfSession, ViewError> {
    let model = waldo_robot::read_urdf(opts.urdf)?;
    let traj = read_joints_or_program(opts.joints, &model)?;
    let layer = hand_layer(&model, opts.urdf, opts.placement.unwrap_or_else(default_hand_placement));
    let mut notes = layer.notes;
    let mut session = Session::new(&format!("{} — {}", model.name, file_name(opts.joints)));
    let h = &mut session.header;
    let drawn =
        layer.info.links.iter().flat_map(|l| &l.visuals).filter(|v| matches!(v.geometry, HandGeometry::Mesh { .. }));
    h.sources.push(format!(
        "robot hand: {} ({}, {} links, {} meshes in {} files) playing {}",
        file_name(opts.urdf),
        model.name,
        model.links.len(),
        drawn.count(),
        layer.meshes.len(),
        file_name(opts.joints)
    ));
    h.robot_hand = Some(layer.info);
    let mut data = TreeData::new(&model);
    for (t, q) in &traj.rows {
        forward_kinematics(&model, &mut data, q);
        session.frames.push(Frame { robot_hand: link_poses(&data), ..Frame::new(*t) });
    }
    if let Some((human, from)) = opts.human {
        session.header.sources.push(format!("commanded hand: {} (MediaPipe landmarks)", file_name(from)));
        let tol = 1e-9;
        for f in &mut session.frames {
            let i = human.partition_point(|l| l.t <= f.t + tol);
            if i > 0 {
                f.commanded = landmark_polylines(&human[i - 1].points);
            }
        }
        let (first, last) = (session.frames[0].t, session.frames[session.frames.len() - 1].t);
        if let (Some(h0), Some(h1)) = (human.first(), human.last()) {
            if first + tol < h0.t {
                notes.push(format!(
                    "{} starts at t = {:.3} s, the joints at {first:.3} s: the frames before show no human hand",
                    file_name(from),
                    h0.t
                ));
            }
            if last > h1.t + 0.5 {
                notes.push(format!(
                    "{} ends at t = {:.3} s, the joints at {last:.3} s: the human hand holds its last pose",
                    file_name(from),
                    h1.t
                ));
            }
        }
    }
    Ok(UrdfSession { session, meshes: layer.meshes, notes })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn landmark_bones_are_turned_into_the_view() {
        let mut p = [Point3::origin(); 21];
        p[9] = Point3::new(0.0, 0.0, 90.0); // middle knuckle: up the fingers
        p[5] = Point3::new(0.0, 20.0, 85.0); // index knuckle: toward the thumb
        let lines = landmark_polylines(&p);
        assert_eq!(lines.len(), 6);
        assert_eq!(crate::session::segment_count(&lines), 5 * 4 + 3);
        assert_eq!(&lines[2][3..6], &[90.0, 0.0, 0.0]);
        assert_eq!(&lines[1][3..6], &[85.0, 0.0, 20.0]);
    }

    #[test]
    fn package_paths_stay_inside_the_folder_searched() {
        assert_eq!(relative("meshes/a.obj"), Some(PathBuf::from("meshes/a.obj")));
        for bad in ["../a.obj", "meshes/../../a.obj", "/etc/passwd", ""] {
            assert_eq!(relative(bad), None, "{bad}");
        }
    }
}
