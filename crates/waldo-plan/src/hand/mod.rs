//! The planner for multi-fingered robot hands described by URDF (thesis Sec. 7.2):
//! a tracked demonstration → the robot's grasp → joint trajectories for every finger →
//! a `waldo-program/1` file → its simulated run on the tracker's object model.
//!
//! | stage | in ⇒ out | file |
//! |---|---|---|
//! | hand | URDF, fingertip links, fingertip radius ⇒ [`RobotHand`] | [`model`] |
//! | IK | fingertip target ⇒ one finger's joints, inside the limits | [`ik`] |
//! | 1. grasp | human contacts at the first frame ⇒ robot contacts, squeezes, placement (Sec. 7.2.2) | [`grasp`], [`fit`] |
//! | 2. motion | tracked object poses ⇒ joints per sample, rolling contacts, deviations (Sec. 7.2.1) | [`motion`] |
//! | program | joints ⇒ `waldo-program/1`, URDF joint names and units | here |
//! | 3. execute | program ⇒ object motion on the tracker's model, ε per sample, drops, slides | [`execute`] |
//! | report | plan, run ⇒ the figures `waldo plan` and `waldo demo` print | [`report`] |
//!
//! The demonstration is the tracker's output (the tracked poses and contacts, and the
//! human fingertips at the first frame through the calibrated hand), never the
//! simulator's truth. Units mm and rad inside; a program holds radians (metres for a
//! prismatic joint) as the URDF does.
//!
//! Not done here: finger gaiting and regrasps (a finger that reaches its limit makes
//! the object deviate, and the deviation is reported), collisions of the links other
//! than the fingertips with the object, and dynamics (the run is quasi-static).

pub mod execute;
pub mod fit;
pub mod grasp;
pub mod ik;
pub mod model;
pub mod motion;
pub mod report;

use nalgebra::{Isometry3, Point3};
use waldo_scene::{Scene, Shape, Surface, Trajectory};

pub use execute::{execute_hand, HandExecuteError, HandExecuteOptions, HandExecution};
pub use grasp::{Choice, HandGrasp, Placed, VirtualFinger};
pub use ik::{IkData, IkOptions, IkOutcome};
pub use model::{HandError, HandFinger, RobotHand, ShippedHand, SHIPPED_HANDS};
pub use motion::{FingerDeviation, HandDeviation, HandMotion};
pub use report::{report, HandReport, MotionErrors, PlanReport, RunReport};

use crate::program::{Event, EventKind, Program, Sample, PROGRAM_FORMAT};

/// What the planner needs of a demonstration.
#[derive(Debug, Clone)]
pub struct HandDemonstration {
    /// Time per frame (s), increasing.
    pub t: Vec<f64>,
    /// The tracked object pose per frame (object → the human hand's base frame).
    pub poses: Vec<Isometry3<f64>>,
    pub shape: Shape,
    /// μ of the scene.
    pub friction: f64,
    /// k of the scene (N/mm).
    pub stiffness: f64,
    /// Per human digit (thumb first): its contact on the object at the first frame
    /// (object frame), when it touches then.
    pub human_contacts: [Option<Point3<f64>>; 5],
}

impl HandDemonstration {
    /// From a tracked trajectory, its scene, and the human fingertip points at the
    /// first frame (the commanded hand's, base frame, thumb first): each digit the first
    /// row has in contact touches the object at the surface point nearest its fingertip.
    pub fn from_trajectory(
        traj: &Trajectory,
        scene: &Scene,
        first_tips: &[Point3<f64>; 5],
    ) -> Result<Self, HandPlanError> {
        let first = traj.rows.first().ok_or(HandPlanError::Empty)?;
        if let Some(k) = (1..traj.rows.len()).find(|&k| !(traj.rows[k].t > traj.rows[k - 1].t)) {
            return Err(HandPlanError::Time { row: k + 1, t: traj.rows[k].t });
        }
        let inv = first.pose.inverse();
        let mut human_contacts = [None; 5];
        for d in 0..5 {
            if first.contacts[d] {
                let p = first_tips[d];
                if !p.coords.iter().all(|v| v.is_finite()) {
                    return Err(HandPlanError::NotFinite(0));
                }
                human_contacts[d] = Some(scene.object.closest(&(inv * p)).point);
            }
        }
        Ok(HandDemonstration {
            t: traj.rows.iter().map(|r| r.t).collect(),
            poses: traj.rows.iter().map(|r| r.pose).collect(),
            shape: scene.object,
            friction: scene.friction,
            stiffness: scene.stiffness,
            human_contacts,
        })
    }
}

/// Planner options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandPlanOptions {
    /// The nominal commanded penetration per fingertip (mm), before balancing.
    pub squeeze_mm: f64,
    /// The placement's joint regulariser (mm per rad from mid-range, [`fit`]).
    pub placement_weight: f64,
    /// A finger follows when its IK reaches its commanded point within this (mm).
    pub follow_tolerance_mm: f64,
    /// Priority weights of the nearest feasible pose: position (per mm) and rotation
    /// (per mm of arc at the object's bounding radius).
    pub priority_mm: f64,
    pub priority_rot: f64,
}

impl Default for HandPlanOptions {
    fn default() -> Self {
        HandPlanOptions {
            squeeze_mm: 2.0,
            placement_weight: 2.0,
            follow_tolerance_mm: 1e-3,
            priority_mm: 1.0,
            priority_rot: 1.0,
        }
    }
}

/// Why no plan was made.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum HandPlanError {
    #[error("the demonstration is empty")]
    Empty,
    #[error("trajectory row {row}: time {t} s does not follow the row before (a demonstration's times must increase)")]
    Time { row: usize, t: f64 },
    #[error("the demonstration has a non-finite value at frame {0}")]
    NotFinite(usize),
    #[error("the thumb and an opposing finger must hold the object in the first frame")]
    NoGrasp,
    #[error(
        "no grasp near the human one is in force closure and within the robot's reach ({candidates} candidates tried)"
    )]
    NoReach { candidates: usize },
}

/// A plan: the program and what explains it.
#[derive(Debug, Clone)]
pub struct HandPlan {
    pub program: Program,
    pub placed: Placed,
    pub choice: Choice,
    pub motion: HandMotion,
}

impl HandPlan {
    /// The grasping fingers' names (fingertip links).
    pub fn finger_names(&self, hand: &RobotHand) -> Vec<String> {
        self.placed.grasp.fingers.iter().map(|&k| hand.fingers[k].name.clone()).collect()
    }
}

/// Stages 1 and 2 and the program.
pub fn plan_hand(
    demo: &HandDemonstration,
    hand: &RobotHand,
    opts: &HandPlanOptions,
) -> Result<HandPlan, HandPlanError> {
    if demo.t.is_empty() || demo.poses.len() != demo.t.len() {
        return Err(HandPlanError::Empty);
    }
    for (i, (t, p)) in demo.t.iter().zip(&demo.poses).enumerate() {
        let ok = t.is_finite()
            && p.translation.vector.iter().all(|v| v.is_finite())
            && p.rotation.coords.iter().all(|v| v.is_finite());
        if !ok {
            return Err(HandPlanError::NotFinite(i));
        }
    }
    let mut ws = IkData::new(hand);
    let (placed, choice) = grasp::choose(hand, &mut ws, demo, opts)?;
    let motion = motion::plan_motion(hand, &mut ws, demo, &placed, opts);
    let t0 = demo.t[0];
    let mut values = Vec::new();
    let samples = motion
        .q
        .iter()
        .zip(&demo.t)
        .map(|(q, t)| {
            hand.joint_values(q, &mut values);
            Sample { t: t - t0, q: values.clone() }
        })
        .collect();
    let events = placed
        .grasp
        .fingers
        .iter()
        .map(|&k| Event { t: 0.0, kind: EventKind::Grasp, finger: hand.fingers[k].name.clone() })
        .collect();
    let program = Program {
        format: PROGRAM_FORMAT.into(),
        robot: hand.name().into(),
        joints: hand.joint_names(),
        samples,
        events,
        squeeze_mm: opts.squeeze_mm,
        object: None,
    };
    Ok(HandPlan { program, placed, choice, motion })
}
