//! The tracker's state, the mutable half of MuJoCo's model/data pair: the object's
//! pose, the fingers and their contacts, the commanded and virtual hands, the counters
//! and the stages' workspaces. Allocated once ([`TrackState::new`]) and reused by every
//! step; [`TrackState::record`] publishes it ([`StepRecord`]).

use nalgebra::{Isometry3, Matrix2, Matrix3, Point3, Vector2, Vector3};
use waldo_hand::{GloveRecord, HandData, HandJoints};

use crate::filter::FilterState;
use crate::hand::Posture;
use crate::model::TrackModel;

/// One finger of the virtual hand and its contact, in the object frame where it is
/// fixed on the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerState {
    /// In contact (the hysteresis state of Sec. 6.3.2).
    pub contact: bool,
    /// In contact and pushing: the commanded fingertip's cap overlaps the object (its
    /// fingertip point is nearer than r to the surface). Only these exert force.
    pub pushing: bool,
    /// What happened to the finger in the last step.
    pub acquired: bool,
    pub released: bool,
    pub slid: bool,
    pub rolled: bool,
    /// The virtual fingertip point (cap centre), object frame (d_curr of Eq. 6-1).
    pub tip_obj: Point3<f64>,
    /// The contact point on the object surface, object frame (ᵒᵇʲc of Eq. 6-5).
    pub contact_obj: Point3<f64>,
    /// The object's outward normal at the contact, object frame.
    pub normal_obj: Vector3<f64>,
    /// The virtual fingertip frame's orientation in the object frame.
    pub tip_rot_obj: Matrix3<f64>,
    /// The contact point in the fingertip frame (ᵗⁱᵖc of Eq. 6-5).
    pub contact_tip: Point3<f64>,
    /// The spring force on the object (base frame), k(d_comm − d_curr) when pushing.
    pub force: Vector3<f64>,
    /// The rolling displacement found last (warm start of the next search) and the
    /// search's Jacobian estimate.
    pub roll_b: Vector2<f64>,
    pub roll_jac: Matrix2<f64>,
}

impl Default for FingerState {
    fn default() -> Self {
        FingerState {
            contact: false,
            pushing: false,
            acquired: false,
            released: false,
            slid: false,
            rolled: false,
            tip_obj: Point3::origin(),
            contact_obj: Point3::origin(),
            normal_obj: Vector3::z(),
            tip_rot_obj: Matrix3::identity(),
            contact_tip: Point3::origin(),
            force: Vector3::zeros(),
            roll_b: Vector2::zeros(),
            roll_jac: -Matrix2::identity(),
        }
    }
}

/// Counters over a run (for reports; never read by the algorithm).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrackStats {
    pub steps: u64,
    pub acquisitions: u64,
    pub releases: u64,
    pub slides: u64,
    /// Steps whose D loop hit `max_grasp_loops`.
    pub grasp_loop_caps: u64,
    /// Pose solves whose pushing set did not settle.
    pub pose_unsettled: u64,
    /// Rolls that could not start (IK out of reach) and kept the contact fixed.
    pub roll_failures: u64,
    /// Rolls that ended above tolerance.
    pub roll_unconverged: u64,
    /// Rolling searches run and their iterations in all (each one IK).
    pub rolls: u64,
    pub roll_iterations: u64,
    /// A–E passes run in all.
    pub roll_passes: u64,
    /// Virtual postures that IK could not place (the previous posture was kept).
    pub ik_failures: u64,
}

/// The last IK of a rolling search: (fingertip point, orientation, posture), base frame.
pub(crate) type IkCached = (Point3<f64>, Matrix3<f64>, Posture);

/// The tracker's mutable state (the "data" of the model/data pair).
#[derive(Debug, Clone)]
pub struct TrackState {
    /// The object's pose: object frame → base frame.
    pub pose: Isometry3<f64>,
    /// Per digit, thumb first.
    pub fingers: [FingerState; 5],
    /// The commanded hand: the filtered record, its joints and fingertip points.
    pub commanded_record: GloveRecord,
    pub commanded_joints: HandJoints,
    pub commanded: [Point3<f64>; 5],
    /// The commanded fingertip points of the record itself, unfiltered (the same as
    /// `commanded` with the filter off): contact is acquired and released on these
    /// (Step B, the scene's "commanded fingertip point", docs/formats.md), so the filter's lag never
    /// delays a touch or a let-go; the springs use the filtered `commanded`.
    pub measured: [Point3<f64>; 5],
    /// The virtual hand: its posture and fingertip points (base frame).
    pub virtual_joints: HandJoints,
    pub virtual_tips: [Point3<f64>; 5],
    /// D → A returns in the last step.
    pub grasp_loops: usize,
    pub stats: TrackStats,
    pub(crate) start_pose: Isometry3<f64>,
    pub(crate) start_fingers: [FingerState; 5],
    pub(crate) start_virtual_joints: HandJoints,
    /// Per finger, subtracted from the commanded tip (see `compensate_offsets`).
    pub offsets: [Vector3<f64>; 5],
    pub(crate) filter: FilterState,
    pub(crate) cmd_data: HandData,
    pub(crate) scratch: HandData,
    pub(crate) ik_cache: [Option<IkCached>; 5],
    pub(crate) initialised: bool,
    /// Set before the first step: the record whose commanded hand places the initial
    /// contacts and offsets and starts the filter, instead of the first record's own
    /// (see [`TrackOptions::start_window_s`](crate::TrackOptions::start_window_s)). The
    /// first step then tracks its record from there.
    pub start_record: Option<GloveRecord>,
}

impl TrackState {
    /// A fresh state at the scene's pose; the first step places the fingers.
    pub fn new(model: &TrackModel) -> Self {
        TrackState {
            pose: model.scene.pose,
            fingers: [FingerState::default(); 5],
            commanded_record: GloveRecord::default(),
            commanded_joints: HandJoints::default(),
            commanded: [Point3::origin(); 5],
            measured: [Point3::origin(); 5],
            virtual_joints: HandJoints::default(),
            virtual_tips: [Point3::origin(); 5],
            grasp_loops: 0,
            stats: TrackStats::default(),
            start_pose: model.scene.pose,
            start_fingers: [FingerState::default(); 5],
            start_virtual_joints: HandJoints::default(),
            offsets: [Vector3::zeros(); 5],
            filter: FilterState::default(),
            cmd_data: HandData::new(),
            scratch: HandData::new(),
            ik_cache: [None; 5],
            initialised: false,
            start_record: None,
        }
    }

    /// Start over: the next step is treated as the first record.
    pub fn reset(&mut self, model: &TrackModel) {
        *self = TrackState::new(model);
    }

    /// The state after the last step, as published (Step F).
    pub fn record(&self) -> StepRecord {
        let rot = self.pose.rotation;
        StepRecord {
            pose: self.pose,
            contacts: self.fingers.map(|f| f.contact),
            pushing: self.fingers.map(|f| f.pushing),
            contact_points: self.fingers.map(|f| self.pose * f.contact_obj),
            normals: self.fingers.map(|f| rot * f.normal_obj),
            forces: self.fingers.map(|f| f.force),
            virtual_tips: self.virtual_tips,
            commanded_tips: self.commanded,
            slid: self.fingers.map(|f| f.slid),
            acquired: self.fingers.map(|f| f.acquired),
            released: self.fingers.map(|f| f.released),
            grasp_loops: self.grasp_loops,
        }
    }
}

/// What Step F publishes: everything a trajectory file or a viewer needs (base frame).
/// Contact points and normals are meaningful for fingers in contact only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRecord {
    pub pose: Isometry3<f64>,
    pub contacts: [bool; 5],
    pub pushing: [bool; 5],
    pub contact_points: [Point3<f64>; 5],
    pub normals: [Vector3<f64>; 5],
    pub forces: [Vector3<f64>; 5],
    pub virtual_tips: [Point3<f64>; 5],
    pub commanded_tips: [Point3<f64>; 5],
    pub slid: [bool; 5],
    pub acquired: [bool; 5],
    pub released: [bool; 5],
    pub grasp_loops: usize,
}
