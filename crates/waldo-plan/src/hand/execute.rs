//! Stage 3: a multi-fingered hand's program run against the tracker's own quasi-static
//! object model (`waldo_track`, Sec. 6.3), as [`crate::execute`] runs Dexter's.
//!
//! Per program sample: the joints (read back from the program's values, in the URDF's
//! units) → forward kinematics → each grasping finger's fingertip sphere centre, the
//! tracker's commanded tip of digit k for robot finger k (thumb 0, …; the tracker's
//! cap radius is the robot's fingertip radius). A rigid finger stands where its joints
//! put it, the pad taking up the squeeze: its fingertip frame for the rolling step is
//! the fingertip link's orientation at those joints ([`JointTipFrames`]). The object
//! starts where the plan puts it at the first sample, the grasping fingers in contact;
//! no offsets are compensated and no filter runs (they are a glove's); six rolling passes
//! a step (the tracker's default two leave the plan by 0.01–0.02 mm and 0.002 rad RMS on
//! the sphere demonstration); the tracker's other options are its defaults.
//!
//! The fingers that take part are those the program's grasp events name; those grasped
//! at its start start in contact, the others (joining later by a gait) come into
//! contact when the object model's contact rule (Step B) finds them touching, and a
//! released finger leaves when its fingertip is lifted beyond it.
//!
//! Reported: the object's poses; a drop (the first sample where fewer than two grasping
//! fingers push, or the tracker refuses the step); the samples in which a finger slid
//! and which fingers lost contact while the program holds them (its last event a
//! grasp); per sample the Ferrari–Canny ε of the contacts the tracker holds (points and
//! normals on the object, object frame), and its minimum.

use std::sync::{Arc, Mutex};

use nalgebra::{Isometry3, Matrix3, Point3};
use waldo_grasp::GraspData;
use waldo_robot::{forward_kinematics, JointKind, TreeData};
use waldo_scene::{Scene, Shape};
use waldo_track::{step_commanded, TipFrames, TrackModel, TrackOptions, TrackState};

use super::grasp::epsilon_of;
use super::model::{RobotHand, MAX_FINGERS};
use crate::program::Program;

/// The fingertip frames of the robot at the joints of the sample being run: set before
/// each step, read by the tracker's rolling step (E) and Step F.
pub struct JointTipFrames {
    rotations: Mutex<[Matrix3<f64>; MAX_FINGERS]>,
}

impl JointTipFrames {
    fn new() -> Self {
        JointTipFrames { rotations: Mutex::new([Matrix3::identity(); MAX_FINGERS]) }
    }
    fn set(&self, r: [Matrix3<f64>; MAX_FINGERS]) {
        *self.rotations.lock().unwrap_or_else(|e| e.into_inner()) = r;
    }
}

impl TipFrames for JointTipFrames {
    fn tip_rotation(&self, digit: usize, _tip: &Point3<f64>, _commanded: &Point3<f64>) -> Option<Matrix3<f64>> {
        self.rotations.lock().unwrap_or_else(|e| e.into_inner()).get(digit).copied()
    }
}

/// The physical figures of the simulated run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandExecuteOptions {
    /// μ between the fingertips and the object (the scene's).
    pub friction: f64,
    /// The fingertips' impedance k (N/mm).
    pub stiffness: f64,
}

/// The simulated run.
#[derive(Debug, Clone, PartialEq)]
pub struct HandExecution {
    pub poses: Vec<Isometry3<f64>>,
    /// Time (s) of the first sample where the object was no longer held.
    pub dropped_at: Option<f64>,
    /// Samples in which a grasping finger slid, and the first one's time.
    pub slides: usize,
    pub first_slide_t: Option<f64>,
    /// Fingers (fingertip links) that stopped pushing at some sample, with that time.
    pub lost: Vec<(String, f64)>,
    /// Ferrari–Canny ε per sample run, and its minimum.
    pub epsilon: Vec<f64>,
    pub min_epsilon: f64,
    pub max_force_n: f64,
}

/// Why a program cannot be run.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum HandExecuteError {
    #[error("the program's joints are not the robot `{0}`'s")]
    Joints(String),
    #[error("the program grasps with a finger `{0}` the robot does not have")]
    Fingers(String),
    #[error("the program grasps the object with {0} fingers at its start; a run needs two or more")]
    TooFewFingers(usize),
}

/// Per joint of the hand's model, the index of its value in a program sample (the
/// movable joints in URDF order; `usize::MAX` for a fixed joint), for [`coords_of`].
pub fn movable_index(hand: &RobotHand) -> Vec<usize> {
    let mut index = vec![usize::MAX; hand.model.joints.len()];
    for (i, &j) in hand.model.movable.iter().enumerate() {
        index[j] = i;
    }
    index
}

/// The configuration (coordinates) of a program sample: each coordinate's joint value,
/// from the file's unit.
pub fn coords_of(hand: &RobotHand, index: &[usize], values: &[f64], q: &mut [f64]) {
    for (c, &j) in hand.model.coords.iter().enumerate() {
        let v = values[index[j]];
        q[c] = if hand.model.joints[j].kind == JointKind::Prismatic { v * 1000.0 } else { v };
    }
}

/// Which fingers a program grasps with, and when (its events).
pub(crate) struct ProgramFingers {
    /// Every finger a grasp event names, and those grasping at the first sample.
    pub taking_part: [bool; MAX_FINGERS],
    pub at_start: [bool; MAX_FINGERS],
    /// (t, finger, grasp or release), in time order.
    events: Vec<(f64, usize, bool)>,
}

impl ProgramFingers {
    pub fn of(program: &Program, hand: &RobotHand) -> Result<Self, HandExecuteError> {
        let t0 = program.samples.first().map_or(0.0, |s| s.t);
        let mut out =
            ProgramFingers { taking_part: [false; MAX_FINGERS], at_start: [false; MAX_FINGERS], events: Vec::new() };
        for e in &program.events {
            let k = hand
                .fingers
                .iter()
                .position(|f| f.name == e.finger)
                .ok_or_else(|| HandExecuteError::Fingers(e.finger.clone()))?;
            let grasp = e.kind == crate::program::EventKind::Grasp;
            if grasp {
                out.taking_part[k] = true;
                out.at_start[k] |= e.t <= t0 + 1e-9;
            }
            out.events.push((e.t, k, grasp));
        }
        out.events.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(out)
    }

    /// Whether the program holds finger k on the object at time t: its last event by
    /// then is a grasp.
    pub fn held(&self, k: usize, t: f64) -> bool {
        self.events.iter().rfind(|e| e.1 == k && e.0 <= t + 1e-9).is_some_and(|e| e.2)
    }
}

/// Run `program` on `hand`, the object `shape` starting at `start` (robot base frame),
/// the fingers those of the program's grasp events (module docs).
pub fn execute_hand(
    program: &Program,
    hand: &RobotHand,
    shape: &Shape,
    start: Isometry3<f64>,
    opts: &HandExecuteOptions,
) -> Result<HandExecution, HandExecuteError> {
    if program.joints != hand.joint_names() {
        return Err(HandExecuteError::Joints(hand.name().into()));
    }
    let fingers = ProgramFingers::of(program, hand)?;
    let (grasping, at_start) = (fingers.taking_part, fingers.at_start);
    let count = at_start.iter().filter(|g| **g).count();
    if count < 2 {
        return Err(HandExecuteError::TooFewFingers(count));
    }
    let held = |k: usize, t: f64| fingers.held(k, t);
    let index = movable_index(hand);
    let frames = Arc::new(JointTipFrames::new());
    let scene = Scene {
        object: *shape,
        pose: start,
        fingertip_radius: hand.tip_radius,
        friction: opts.friction,
        stiffness: opts.stiffness,
        contacts: Some(at_start),
    };
    let options =
        TrackOptions { fingers: grasping, compensate_offsets: false, roll_passes: 6, ..TrackOptions::default() };
    let model = TrackModel::with_tip_frames(scene, options, frames.clone());
    let mut state = TrackState::new(&model);
    let mut data = TreeData::new(&hand.model);
    let mut q = hand.neutral.clone();
    let mut tips = [Point3::new(0.0, 0.0, -1e4); 5];
    let mut gdata = GraspData::new();
    let mut run = HandExecution {
        poses: Vec::with_capacity(program.samples.len()),
        dropped_at: None,
        slides: 0,
        first_slide_t: None,
        lost: Vec::new(),
        epsilon: Vec::with_capacity(program.samples.len()),
        min_epsilon: f64::INFINITY,
        max_force_n: 0.0,
    };
    let mut pts = Vec::with_capacity(MAX_FINGERS);
    let mut normals = Vec::with_capacity(MAX_FINGERS);
    for s in &program.samples {
        coords_of(hand, &index, &s.q, &mut q);
        forward_kinematics(&hand.model, &mut data, &q);
        let mut rot = [Matrix3::identity(); MAX_FINGERS];
        for (k, f) in hand.fingers.iter().enumerate() {
            if grasping[k] {
                tips[k] = hand.tip(&data, k);
                rot[k] = *data.link_poses[f.link].rotation.to_rotation_matrix().matrix();
            }
        }
        frames.set(rot);
        if step_commanded(&model, &mut state, &tips).is_err() {
            run.dropped_at = Some(s.t);
            break;
        }
        let rec = state.record();
        let pushing = (0..MAX_FINGERS).filter(|k| grasping[*k] && rec.pushing[*k]).count();
        for k in 0..MAX_FINGERS {
            let lost = grasping[k] && held(k, s.t) && !rec.pushing[k];
            if lost && !run.lost.iter().any(|(n, _)| *n == hand.fingers[k].name) {
                run.lost.push((hand.fingers[k].name.clone(), s.t));
            }
        }
        if (0..MAX_FINGERS).any(|k| grasping[k] && rec.slid[k]) {
            run.slides += 1;
            run.first_slide_t.get_or_insert(s.t);
        }
        // ε of the contacts held, in the object frame.
        pts.clear();
        normals.clear();
        let inv = rec.pose.inverse();
        for k in 0..MAX_FINGERS {
            if grasping[k] && rec.pushing[k] {
                pts.push(inv * rec.contact_points[k]);
                normals.push(inv.rotation * rec.normals[k]);
                run.max_force_n = run.max_force_n.max(rec.forces[k].norm());
            }
        }
        let eps = if pts.len() >= 2 { epsilon_of(&pts, &normals, opts.friction, &mut gdata) } else { 0.0 };
        run.epsilon.push(eps);
        run.min_epsilon = run.min_epsilon.min(eps);
        run.poses.push(rec.pose);
        if pushing < 2 {
            run.dropped_at = Some(s.t);
            break;
        }
    }
    if !run.min_epsilon.is_finite() {
        run.min_epsilon = 0.0;
    }
    Ok(run)
}
