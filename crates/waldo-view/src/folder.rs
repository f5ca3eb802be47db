//! A session assembled from a folder written by `waldo demo` or `waldo simulate`.
//!
//! What is looked for, for a demonstration `NAME` (each can be given explicitly in
//! [`FolderOptions`] instead; without a name, the first demonstration with a robot
//! program, else with a tracked trajectory, else the first by name):
//!
//! | layer | file (first that exists) |
//! |---|---|
//! | hand profile | `hand.json`, `calibrated_hand.json`, `hand_calibrated.json`, then `truth_hand.json`, else the defaults |
//! | commanded hand | `demo_NAME.csv` (glove), forward kinematics under that profile |
//! | object shape | `demo_NAME_scene.json` |
//! | object pose, contacts | `demo_NAME_tracked.csv`, `demo_NAME_track.csv`, `demo_NAME_traj.csv`, `demo_NAME_trajectory.csv`; else `demo_NAME_truth.csv` |
//! | true object (ghost) | `demo_NAME_truth.csv`, when a tracked trajectory exists too |
//! | robot | `demo_NAME_program.json`, else a shipped hand's `demo_NAME_HAND_program.json` (`waldo demo --robot HAND`), else `program.json` (`waldo-program/1`); a planar robot by name or `robot.json`, a shipped hand by its URDF's name |
//! | robot's object | the program's recorded run beside it: `demo_NAME_execution.json`, `program_execution.json` (`waldo-execution/1`, from `waldo demo` or `waldo execute`); for a hand, the layer `demo_NAME_HAND_session.json` (from `waldo demo --robot HAND`) |
//! | anything else | layer files `demo_NAME_session.json`, then `session.json` (`waldo-session/1`) |
//!
//! The calibrated profile comes first because the commanded hand is what the system
//! believes the hand does (Sec. 6.2: "fit to the calibrated hand model"); the simulated
//! wearer's true hand is the fallback for a folder that holds no calibration yet.
//!
//! Contacts: a finger flagged in contact by the trajectory is drawn at the surface point
//! nearest its commanded fingertip. When no layer gives forces, the force drawn is the
//! virtual spring's push (Eq. 6-1) along the inward normal, k · (r − distance) for a
//! commanded fingertip point closer than the fingertip radius r to the surface, in
//! units of k · mm; a layer file's contacts replace these.
//!
//! Row k of a trajectory or of a layer's frames is frame k (the state after glove record
//! k); a robot program is sampled at each frame's time since the first frame, linearly
//! between its samples.
//!
//! A shipped hand's program is drawn as the URDF hand (its meshes from the hand's URDF
//! folder, [`ShippedHand::urdf_file`]; capsules when this machine has no copy) at
//! [`default_hand_placement`], beside the human hand; the layer of its run gives the
//! object in the hand's root frame.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point2, Point3};
use waldo_hand::{forward_kinematics_record, Finger, GloveRecording, HandData, HandModel, HandProfile};
use waldo_io::{layout, DemoFile};
use waldo_plan::{ExecutionRecord, Program};
use waldo_robot::RobotModel;
use waldo_scene::{Scene, Surface, Trajectory};

use waldo_plan::hand::ShippedHand;

use crate::error::ViewError;
use crate::robot_hand::{hand_layer, link_poses, program_trajectory, MeshFiles};
use crate::session::{default_hand_placement, Frame, RobotInfo, Session, SESSION_FORMAT};

/// Files to use instead of the ones looked for (see the module docs).
#[derive(Debug, Clone, Default)]
pub struct FolderOptions {
    /// Which demonstration (`NAME` of `demo_NAME.csv`); default: [`default_demo`].
    pub demo: Option<String>,
    pub hand: Option<PathBuf>,
    pub glove: Option<PathBuf>,
    pub scene: Option<PathBuf>,
    pub trajectory: Option<PathBuf>,
    pub truth: Option<PathBuf>,
    pub program: Option<PathBuf>,
    pub layer: Option<PathBuf>,
}

/// A folder's session, and what else the folder offers.
#[derive(Debug, Clone)]
pub struct FolderSession {
    pub session: Session,
    /// The demonstration shown.
    pub demo: Option<String>,
    /// Every demonstration the folder holds.
    pub demos: Vec<String>,
    /// Things worth telling the reader (a trajectory shorter than the recording, …).
    pub notes: Vec<String>,
    /// The mesh files of a robot hand drawn: the server's allow-list.
    pub meshes: MeshFiles,
}

/// Stems `NAME` of the folder's `demo_NAME.csv` that are demonstrations, not one of
/// their companions (`demo_NAME_truth.csv` extends `demo_NAME`), sorted.
pub fn demos_in(dir: &Path) -> Result<Vec<String>, ViewError> {
    let io = |e| waldo_io::FileError::io(dir, e);
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io)? {
        // A file name that is not UTF-8 names no demonstration of waldo's.
        if let Ok(name) = entry.map_err(io)?.file_name().into_string() {
            names.push(name);
        }
    }
    Ok(layout::demo_names(names.iter().map(String::as_str)))
}

fn first_existing(dir: &Path, names: &[String]) -> Option<PathBuf> {
    names.iter().map(|n| dir.join(n)).find(|p| p.is_file())
}

fn file_name(p: &Path) -> String {
    p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| p.display().to_string())
}

/// The profile the folder's commanded hand is computed under, and where it came from.
pub fn folder_profile(dir: &Path, explicit: Option<&Path>) -> Result<(HandProfile, String), ViewError> {
    if let Some(p) = explicit {
        return Ok((HandProfile::read(p)?, file_name(p)));
    }
    let names: Vec<String> = layout::HAND_NAMES.iter().chain([&layout::TRUTH_HAND]).map(|s| s.to_string()).collect();
    match first_existing(dir, &names) {
        Some(p) => Ok((HandProfile::read(&p)?, file_name(&p))),
        None => Ok((HandProfile::default(), "the default profile".into())),
    }
}

/// The tracked and true trajectory files of a demonstration, when present.
pub fn trajectory_files(dir: &Path, name: &str) -> (Option<PathBuf>, Option<PathBuf>) {
    let tracked = first_existing(dir, &layout::tracked_names(name));
    let truth = first_existing(dir, &[DemoFile::Truth.name(name)]);
    (tracked, truth)
}

/// The demonstration shown when none is asked for: the first (by name) that has a robot
/// program (Dexter's, or a shipped multi-fingered hand's `demo_NAME_HAND_program.json`),
/// else the first with a tracked trajectory, else the first.
pub fn default_demo(dir: &Path, demos: &[String]) -> Option<String> {
    let has_program = |d: &&String| {
        dir.join(DemoFile::Program.name(d)).is_file()
            || waldo_plan::hand::SHIPPED_HANDS
                .iter()
                .any(|h| dir.join(format!("demo_{d}_{}_program.json", h.name)).is_file())
    };
    let has_tracked = |d: &&String| trajectory_files(dir, d).0.is_some();
    demos.iter().find(has_program).or_else(|| demos.iter().find(has_tracked)).or(demos.first()).cloned()
}

/// The shipped hands' programs of demonstration `name` (`demo_NAME_HAND_program.json`,
/// from `waldo demo --robot HAND`) the folder holds, in the order of
/// [`waldo_plan::hand::SHIPPED_HANDS`].
pub fn hand_program_files(dir: &Path, name: &str) -> Vec<PathBuf> {
    waldo_plan::hand::SHIPPED_HANDS
        .iter()
        .map(|h| dir.join(format!("demo_{name}_{}_program.json", h.name)))
        .filter(|p| p.is_file())
        .collect()
}

/// The planar robot's program of a demonstration: `demo_NAME_program.json`, else
/// `program.json`.
pub fn program_file(dir: &Path, name: Option<&str>) -> Option<PathBuf> {
    let mut names: Vec<String> = name.map(|n| vec![DemoFile::Program.name(n)]).unwrap_or_default();
    names.push(layout::PROGRAM.into());
    first_existing(dir, &names)
}

/// The robot program the view of a demonstration shows: `demo_NAME_program.json`, else
/// the first shipped hand's `demo_NAME_HAND_program.json`, else `program.json`.
pub fn shown_program_file(dir: &Path, name: Option<&str>) -> Option<PathBuf> {
    let named = name.and_then(|n| {
        first_existing(dir, &[DemoFile::Program.name(n)]).or_else(|| hand_program_files(dir, n).into_iter().next())
    });
    named.or_else(|| program_file(dir, None))
}

/// Assemble the session of a folder (see the module docs for what is read).
pub fn session_from_folder(dir: &Path, opts: &FolderOptions) -> Result<FolderSession, ViewError> {
    if !dir.is_dir() {
        return Err(ViewError::Folder { path: dir.to_path_buf(), msg: "not a folder".into() });
    }
    let demos = demos_in(dir)?;
    let demo = match &opts.demo {
        Some(d) if !demos.contains(d) && opts.glove.is_none() => {
            return Err(ViewError::Folder {
                path: dir.to_path_buf(),
                msg: format!(
                    "no demonstration `{d}` ({}); the folder has: {}",
                    DemoFile::Glove.name(d),
                    list_or_none(&demos)
                ),
            })
        }
        Some(d) => Some(d.clone()),
        None => default_demo(dir, &demos),
    };
    let named = |which: DemoFile| demo.as_ref().and_then(|d| first_existing(dir, &[which.name(d)]));
    let glove_path = opts.glove.clone().or_else(|| named(DemoFile::Glove));
    let scene_path = opts.scene.clone().or_else(|| named(DemoFile::Scene));
    let (found_tracked, found_truth) = demo.as_deref().map(|d| trajectory_files(dir, d)).unwrap_or((None, None));
    let tracked_path = opts.trajectory.clone().or(found_tracked);
    let truth_path = opts.truth.clone().or(found_truth);
    let program_path = opts.program.clone().or_else(|| shown_program_file(dir, demo.as_deref()));
    let layer_paths: Vec<PathBuf> = match &opts.layer {
        Some(p) => vec![p.clone()],
        None => {
            [named(DemoFile::Session), first_existing(dir, &[layout::SESSION.into()])].into_iter().flatten().collect()
        }
    };
    if glove_path.is_none() && program_path.is_none() && layer_paths.is_empty() {
        return Err(ViewError::Folder {
            path: dir.to_path_buf(),
            msg: "nothing to show: no demo_NAME.csv, program.json or session.json (a folder written by `waldo demo` or `waldo simulate`)".into(),
        });
    }

    let mut notes = Vec::new();
    let mut session = Session::new(&match &demo {
        Some(d) => format!("demo {d} — {}", file_name(dir)),
        None => file_name(dir),
    });
    let h = &mut session.header;

    // The commanded hand.
    let hand = match &glove_path {
        Some(gp) => {
            let (profile, from) = folder_profile(dir, opts.hand.as_deref())?;
            let rec = GloveRecording::read(gp)?;
            let model = HandModel::new(profile);
            let mut data = HandData::new();
            for (k, row) in rec.rows.iter().enumerate() {
                forward_kinematics_record(&model, &mut data, &row.record);
                // The trajectory's clock when the recording has none: row / 100 (docs/formats.md).
                let t = row.t.unwrap_or(k as f64 / 100.0);
                session.frames.push(Frame::new(t).with_commanded(&data));
            }
            h.sources.push(format!("commanded hand: {} under {from}", file_name(gp)));
            Some((model, rec))
        }
        None => None,
    };

    // The object.
    let scene = match &scene_path {
        Some(p) => {
            let s = Scene::read(p)?;
            h.object = Some((&s.object).into());
            h.fingertip_radius = Some(s.fingertip_radius);
            h.sources.push(format!("object: {}", file_name(p)));
            Some(s)
        }
        None => None,
    };
    let tracked = tracked_path.as_deref().map(Trajectory::read).transpose()?;
    let truth = truth_path.as_deref().map(Trajectory::read).transpose()?;
    let (main, ghost) = match (&tracked, &truth) {
        (Some(a), b) => (Some(a), b.as_ref()),
        (None, Some(b)) => (Some(b), None),
        (None, None) => (None, None),
    };
    if let Some(traj) = main {
        let which = if tracked.is_some() { tracked_path.as_deref() } else { truth_path.as_deref() };
        h.sources.push(format!("object pose and contacts: {}", which.map(file_name).unwrap_or_default()));
        if ghost.is_some() {
            h.sources
                .push(format!("true object (ghost): {}", truth_path.as_deref().map(file_name).unwrap_or_default()));
        }
        if session.frames.is_empty() {
            session.frames = traj.rows.iter().map(|r| Frame::new(r.t)).collect();
        } else if traj.rows.len() != session.frames.len() {
            notes.push(format!(
                "the trajectory has {} rows for {} glove records; frames without a row show no object",
                traj.rows.len(),
                session.frames.len()
            ));
        }
        let mut data = HandData::new();
        let mut derived_force = false;
        for (k, frame) in session.frames.iter_mut().enumerate() {
            let Some(row) = traj.rows.get(k) else { continue };
            *frame = std::mem::take(frame).with_object(&row.pose);
            if let Some(g) = ghost.and_then(|g| g.rows.get(k)) {
                frame.truth = Some(crate::session::pose7(&g.pose));
            }
            if let (Some(scene), Some((model, rec))) = (&scene, &hand) {
                if let Some(grow) = rec.rows.get(k) {
                    forward_kinematics_record(model, &mut data, &grow.record);
                    derived_force |= add_derived_contacts(frame, scene, &row.pose, &row.contacts, &data);
                }
            }
        }
        if derived_force {
            h.force_unit = Some("k·mm (virtual spring, derived)".into());
        }
    }

    // The robot: a planar one, or a shipped hand.
    let mut meshes = MeshFiles::default();
    if let Some(pp) = &program_path {
        match ShippedHand::find(&robot_named(pp)?) {
            Some(hand) => add_robot_hand(pp, hand, &mut session, &mut notes, &mut meshes)?,
            None => add_robot(dir, pp, &mut session, &mut notes)?,
        }
    }
    // The demonstration's other hand programs: say how to see them.
    if let Some(d) = demo.as_deref() {
        for other in hand_program_files(dir, d) {
            if program_path.as_deref() != Some(other.as_path()) {
                notes.push(format!("{} is not shown: `--program {}` shows it", file_name(&other), other.display()));
            }
        }
    }

    // Layer files.
    for lp in &layer_paths {
        let layer = Session::read(lp)?;
        session.overlay(&layer);
        session.header.sources.push(format!("layers: {}", file_name(lp)));
    }
    debug_assert_eq!(session.header.format, SESSION_FORMAT);
    Ok(FolderSession { session, demo, demos, notes, meshes })
}

fn list_or_none(v: &[String]) -> String {
    if v.is_empty() {
        "none".into()
    } else {
        v.join(", ")
    }
}

/// Contacts of the fingers a trajectory row flags, at the surface point nearest each
/// commanded fingertip, with the virtual spring's push when the tip is closer than r.
/// Returns whether any force was added.
fn add_derived_contacts(
    frame: &mut Frame,
    scene: &Scene,
    pose: &Isometry3<f64>,
    flags: &[bool; 5],
    data: &HandData,
) -> bool {
    let mut any = false;
    for (i, f) in Finger::ALL.iter().enumerate() {
        if !flags[i] {
            continue;
        }
        let tip = data.tip(*f);
        let at = scene.object.closest_posed(pose, &tip);
        let (point, normal) = (at.point, at.normal);
        let depth = scene.fingertip_radius - at.distance;
        // Eq. 6-1: the spring between the commanded and the virtual fingertip pushes
        // the object along its inward normal; it never pulls.
        let force = (depth > 0.0).then(|| -normal * (scene.stiffness * depth));
        any |= force.is_some();
        frame.add_contact(f.name(), &point, force.as_ref());
    }
    any
}

/// The values of timed rows at time `t` (linear between rows, clamped at the ends), into
/// `out`; `rows` is not empty and its times increase.
fn values_at(rows: &[(f64, &[f64])], t: f64, out: &mut Vec<f64>) {
    out.clear();
    let i = rows.partition_point(|x| x.0 <= t);
    if i == 0 {
        out.extend_from_slice(rows[0].1);
    } else if i >= rows.len() {
        out.extend_from_slice(rows[rows.len() - 1].1);
    } else {
        let (a, b) = (&rows[i - 1], &rows[i]);
        let u = ((t - a.0) / (b.0 - a.0)).clamp(0.0, 1.0);
        out.extend(a.1.iter().zip(b.1).map(|(x, y)| x + (y - x) * u));
    }
}

/// Whether the program at `pp` is a shipped hand's (by the `robot` it names; a file that
/// cannot be read is not, and its reader says why).
pub fn names_shipped_hand(pp: &Path) -> bool {
    robot_named(pp).is_ok_and(|r| ShippedHand::find(&r).is_some())
}

/// The `robot` a program file names, read loosely (the full check follows).
fn robot_named(pp: &Path) -> Result<String, ViewError> {
    let text = waldo_io::read_text(pp)?;
    let text = waldo_io::strip_bom(&text);
    let value: serde_json::Value = serde_json::from_str(text).map_err(|e| waldo_io::FileError::json(pp, text, &e))?;
    value.get("robot").and_then(|r| r.as_str()).map(str::to_string).ok_or_else(|| {
        waldo_io::FileError::field(pp, "robot", "missing (a waldo-program/1 file names its robot)").into()
    })
}

/// The robot program a folder names and the robot model it is for (a shipped model by
/// name, else the folder's `robot.json`).
pub fn read_program(dir: &Path, pp: &Path) -> Result<(RobotModel, Program), ViewError> {
    let name = robot_named(pp)?;
    let robot = match RobotModel::builtin(&name) {
        Some(r) => r,
        None => {
            let rp = dir.join(layout::ROBOT);
            if !rp.is_file() {
                return Err(ViewError::Folder {
                    path: pp.to_path_buf(),
                    msg: format!("robot `{name}` is not a shipped model and the folder has no robot.json"),
                });
            }
            RobotModel::read(&rp)?
        }
    };
    let program = Program::read(pp, &robot)?;
    Ok((robot, program))
}

/// The recorded run of the program at `pp` (`waldo demo` and `waldo execute` write it
/// beside the program, [`layout::execution_beside`]), when there is one for this robot
/// and program; a note says why there is none.
pub fn read_execution(
    pp: &Path,
    robot: &RobotModel,
    program: &Program,
    notes: &mut Vec<String>,
) -> Result<Option<(PathBuf, ExecutionRecord)>, ViewError> {
    let path = layout::execution_beside(pp);
    if !path.is_file() {
        notes.push(format!(
            "no record of the program's run ({}): `waldo execute {}` writes one",
            file_name(&path),
            file_name(pp)
        ));
        return Ok(None);
    }
    let run = ExecutionRecord::read(&path)?;
    if run.robot != robot.name || run.run.poses.len() > program.samples.len() {
        notes.push(format!(
            "{} is a run of another program ({} on {} samples, the program has {} on {}); not shown",
            file_name(&path),
            run.robot,
            run.run.poses.len(),
            robot.name,
            program.samples.len()
        ));
        return Ok(None);
    }
    Ok(Some((path, run)))
}

/// How far a layer's frame time may be from its program sample's (s).
const FRAME_TIME_TOL_S: f64 = 1e-6;

/// The session's frames for a robot program: the program's samples when the folder gave
/// none; a note when the program ends before them. Returns the first frame's time, from
/// which the program is played.
fn frames_for(session: &mut Session, program: &Program, what: &str, who: &str, notes: &mut Vec<String>) -> f64 {
    if session.frames.is_empty() {
        session.frames = program.samples.iter().map(|s| Frame::new(s.t)).collect();
    }
    let t0 = session.frames.first().map(|f| f.t).unwrap_or(0.0);
    let t_end = program.samples.last().map(|s| s.t).unwrap_or(0.0);
    if session.frames.last().map(|f| f.t - t0).unwrap_or(0.0) > t_end + 1e-9 {
        notes.push(format!("{what} ends at {t_end:.2} s, before the demonstration; {who} holds its last pose"));
    }
    t0
}

/// Index of the last program sample at or before time `t` (0 before the first).
fn sample_at(p: &Program, t: f64) -> usize {
    p.samples.partition_point(|x| x.t <= t).saturating_sub(1)
}

fn add_robot(dir: &Path, pp: &Path, session: &mut Session, notes: &mut Vec<String>) -> Result<(), ViewError> {
    let (robot, program) = read_program(dir, pp)?;
    let run = read_execution(pp, &robot, &program, notes)?;
    session.header.robot = Some(RobotInfo {
        name: robot.name.clone(),
        fingers: robot.fingers.iter().map(|f| f.name.clone()).collect(),
        tip_radius: robot.fingers.iter().map(|f| f.tip_radius).collect(),
        link_radius: 5.0,
        placement: crate::session::default_placement(),
        object_radius: program.object.as_ref().map(|o| o.radius),
        palm: None,
    });
    session.header.sources.push(format!("robot: {} ({})", file_name(pp), robot.name));
    if let Some((path, run)) = &run {
        session.header.sources.push(format!("robot's object: the program's simulated run ({})", file_name(path)));
        if let Some(t) = run.run.dropped_at {
            notes.push(format!("in the simulated run the robot drops the object at t = {t:.2} s"));
        }
    }
    let t0 = frames_for(session, &program, "the robot program", "the robot", notes);
    let mut q = Vec::new();
    let mut pts: Vec<Point2<f64>> = Vec::new();
    let rows: Vec<(f64, &[f64])> = program.samples.iter().map(|s| (s.t, s.q.as_slice())).collect();
    for frame in &mut session.frames {
        let t = frame.t - t0;
        values_at(&rows, t, &mut q);
        let mut k = 0;
        frame.robot.clear();
        for f in &robot.fingers {
            f.points(&q[k..k + f.dof()], &mut pts);
            k += f.dof();
            frame.add_robot_chain(pts.iter().map(|p| Point3::new(p.x, p.y, 0.0)));
        }
        if let Some(p) = run.as_ref().and_then(|(_, r)| r.pose(sample_at(&program, t))) {
            // The object turns by θ about the robot plane's normal.
            frame.robot_object = Some(crate::session::pose7(&p.isometry()));
        }
    }
    Ok(())
}

/// A shipped hand's program drawn as the URDF hand, checked against the hand's URDF as
/// `waldo export` checks it, and the layer of its run laid over it when there is one.
fn add_robot_hand(
    pp: &Path,
    hand: &ShippedHand,
    session: &mut Session,
    notes: &mut Vec<String>,
    meshes: &mut MeshFiles,
) -> Result<(), ViewError> {
    let model = hand
        .hand()
        .map_err(|e| ViewError::Folder { path: pp.to_path_buf(), msg: format!("the {} hand: {e}", hand.name) })?
        .model;
    let program = Program::read_urdf(pp, &model)?;
    let urdf = hand.urdf_file();
    let layer = hand_layer(&model, urdf.as_deref().unwrap_or(Path::new(hand.urdf_path)), default_hand_placement());
    match &urdf {
        Some(_) => notes.extend(layer.notes),
        None => notes.push(format!(
            "the {} hand's URDF folder ({}) is not on this machine: its links are drawn as capsules",
            hand.name, hand.urdf_path
        )),
    }
    session.header.robot_hand = Some(layer.info);
    *meshes = layer.meshes;
    session.header.sources.push(format!("robot hand: {} ({}) playing {}", hand.urdf_path, model.name, file_name(pp)));
    let t0 = frames_for(session, &program, "the hand's program", "the hand", notes);
    let traj = program_trajectory(&program, &model);
    let rows: Vec<(f64, &[f64])> = traj.rows.iter().map(|(t, q)| (*t, q.as_slice())).collect();
    let mut data = waldo_robot::TreeData::new(&model);
    let mut q = Vec::new();
    for frame in &mut session.frames {
        values_at(&rows, frame.t - t0, &mut q);
        waldo_robot::forward_kinematics(&model, &mut data, &q);
        frame.robot_hand = link_poses(&data);
    }
    let run = layout::session_beside(pp);
    if run.is_file() {
        let layer = Session::read(&run)?;
        // The layer's frames are the program's samples; each frame of the folder takes
        // the sample at or before its time, as the hand is posed.
        let aligned = layer.frames.len() <= program.samples.len()
            && layer.frames.iter().zip(&program.samples).all(|(l, p)| (l.t - p.t).abs() <= FRAME_TIME_TOL_S);
        if aligned {
            for frame in &mut session.frames {
                if let Some(l) = layer.frames.get(sample_at(&program, frame.t - t0)) {
                    frame.overlay(l);
                }
            }
            session.header.sources.extend(layer.header.sources.iter().cloned());
            session.header.sources.push(format!("the hand's object: its simulated run ({})", file_name(&run)));
        } else {
            notes.push(format!("{} is not shown: its frames are not the program's samples", file_name(&run)));
        }
    } else {
        notes.push(format!(
            "no record of the hand's run ({}): `waldo demo --robot {}` writes one",
            file_name(&run),
            hand.name
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn demos_are_stems_that_extend_no_other() {
        let dir = tempfile::tempdir().unwrap();
        for n in [
            "demo_roll.csv",
            "demo_roll_truth.csv",
            "demo_roll_tracked.csv",
            "demo_pinch_roll.csv",
            "demo_pinch_roll_truth.csv",
            "notes.csv",
        ] {
            std::fs::write(dir.path().join(n), "").unwrap();
        }
        // pinch_roll extends neither `pinch` (absent) nor `roll`'s prefix `roll_`.
        assert_eq!(demos_in(dir.path()).unwrap(), vec!["pinch_roll".to_string(), "roll".to_string()]);
    }

    #[test]
    fn empty_folder_says_what_it_wants() {
        let dir = tempfile::tempdir().unwrap();
        let e = session_from_folder(dir.path(), &FolderOptions::default()).unwrap_err().to_string();
        assert!(e.contains("nothing to show") && e.contains("waldo demo"), "{e}");
        let e = session_from_folder(&dir.path().join("nope"), &FolderOptions::default()).unwrap_err().to_string();
        assert!(e.contains("not a folder"), "{e}");
    }
}
