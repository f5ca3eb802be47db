//! The tracker's model, the immutable half of MuJoCo's model/data pair: the scene, the
//! hand model of the calibrated profile, the options and, for another hand's
//! fingertips, their frames. Built once for a run; no stage writes it.

use nalgebra::{Matrix3, Point3};
use waldo_hand::{HandModel, HandProfile, ThumbIkOptions};
use waldo_scene::Scene;

use crate::filter::TipFilter;
use crate::hand::FingerSolver;
use crate::roll::RollOptions;

/// Options of the tracker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackOptions {
    /// The commanded-hand filter.
    pub filter: TipFilter,
    /// Which digits take part (thumb first); the others never touch the object.
    pub fingers: [bool; 5],
    /// Cap on the returns from D to A within one step.
    pub max_grasp_loops: usize,
    /// How many times the pair (A, E) runs: 1 is the thesis, more solve the step's pose
    /// and rolling together.
    pub roll_passes: usize,
    /// With more than one pass: the first pass's Step A takes the contacts moved on by
    /// the last step's rolling (a guess only Step A reads; the rolling starts from the
    /// step's contacts), so that the passes start nearer their fixed point: the lag
    /// left after the passes is then of the change of the rolling from step to step,
    /// not of the rolling itself. On the simulated wearer's pencil (a 3.5 mm radius
    /// under 8 mm fingertips, where a pass removes only about half of the lag): 0.013
    /// → 0.001 rad RMS with two passes, unfiltered and noise-free (four passes without
    /// it: 0.005). Off is the thesis (with one pass). On by default.
    pub predict_rolling: bool,

    /// The rolling search.
    pub roll: RollOptions,
    /// The thumb's IK.
    pub thumb_ik: ThumbIkOptions,
    /// The posture the redundant thumb's IK stays nearest.
    pub thumb_reference: ThumbReference,
    /// Remove, for the whole run, the part of the first record's spring displacements
    /// that does not balance (see `initial_offsets`): a calibrated profile whose
    /// fingertips are off by millimetres relative to each other then no longer throws
    /// the object at the first record, and the motion is tracked from where the scene
    /// puts it (on the simulated wearer with a rod-calibrated profile: absolute centre
    /// error 6.5 → 0.85 mm on the sphere demo, motion error unchanged). A consistent
    /// first record has zero offsets, so this changes nothing there.
    ///
    /// A finger the scene lists in contact (Sec. 6.4.1) whose commanded fingertip point
    /// misses Step B's pick-up distance (r or more from the surface, up to
    /// [`LISTED_CONTACT_REACH`](crate::initial::LISTED_CONTACT_REACH) = 3r; Sec. 6.3.2)
    /// is taken to press like the fingers that do, as deep as they do on the average,
    /// along its normal; its offset brings it there, the set balanced as above, so it
    /// pushes from the first record on and stays in contact while the hand holds it
    /// there (on the sphere demo with the middle's base off, 3 mm beyond r: 0.82 mm,
    /// 0.010 rad RMS and the object thrown 0.7 mm at the first record → 0.066 mm,
    /// 0.003 rad, not thrown). Off, such a finger starts in contact but pushes only
    /// where its command presses, and Step B releases it beyond 2r. Fingers the scene
    /// does not list are not touched. On by default; off is the thesis.
    pub compensate_offsets: bool,
    /// Where a finger that slides (Step C) comes to rest.
    pub slide_to: SlideTo,
    /// A whole recording ([`crate::run::track_rows`]) starts from the mean of its
    /// records within this many seconds of the first, when the hand holds still over
    /// them ([`crate::run::start_record`]): the initial contacts, the offsets of
    /// `compensate_offsets` and the filter's start come from that mean instead of one
    /// noisy record, whose noise the offsets would otherwise keep for the whole run (on
    /// the simulated wearer's noisy regrasp, 0.66 mm / 0.047 rad → 0.39 mm / 0.023 rad
    /// with the calibrated hand). A start that moves, and any noise-free record, starts
    /// from the first record as before. 0.2 s by default; 0 is the thesis.
    pub start_window_s: f64,
}

/// Where Step C puts a finger whose spring left the friction cone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SlideTo {
    /// On the edge of the cone, ψ = atan μ: the finger slides from where it was toward
    /// the ψ = 0 place only as far as it must. Coulomb's law for a sliding contact (its
    /// force lies on the cone's edge, the kinetic friction μ × normal force opposing the
    /// slip), so a finger dragged along the surface keeps pulling on the object with μ
    /// times its push and the holding fingers' springs keep balancing that pull: the
    /// object stays where it is while the finger slides. (At ψ = 0 the pull vanishes
    /// at every slide and builds up again until the next, so the object is jerked to
    /// and fro by up to μ times the push: on the simulated wearer's slide, 2 mm and
    /// 0.1 rad.) The default.
    ConeEdge,
    /// ψ = 0, where the commanded tip projects onto the offset surface: the thesis
    /// (Sec. 6.3.3), the spring relaxed to a pure push.
    Normal,
}

/// The reference posture of the virtual thumb's IK (the thumb has four sensed joints
/// for a three-dimensional tip, Sec. 4.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ThumbReference {
    /// The previous virtual posture: the smallest joint motion from step to step.
    PreviousVirtual,
    /// The commanded (measured) posture: the measured thumb resolves the redundancy,
    /// so its null-space coordinate cannot drift away from the glove's.
    Commanded,
}

impl Default for TrackOptions {
    fn default() -> Self {
        TrackOptions {
            filter: TipFilter::default(),
            fingers: [true; 5],
            max_grasp_loops: 8,
            roll_passes: 2,
            predict_rolling: true,
            roll: RollOptions::default(),
            thumb_ik: ThumbIkOptions { tolerance_mm: 1e-9, max_iterations: 200 },
            thumb_reference: ThumbReference::PreviousVirtual,
            compensate_offsets: true,
            slide_to: SlideTo::ConeEdge,
            start_window_s: 0.2,
        }
    }
}

/// Fingertip frames from a hand other than the human one (a robot hand, Ch. 7): what
/// the rolling step (E) and Step F need of the virtual hand's kinematics, the
/// orientation of a digit's fingertip frame when its fingertip point (cap centre) is at
/// a given place. The human hand's own is its finger IK (Sec. 4.3), used when a
/// [`TrackModel`] has no `TipFrames`.
pub trait TipFrames: Send + Sync {
    /// The fingertip frame's orientation (base frame) of digit `digit` (thumb = 0) with
    /// its virtual fingertip point at `tip` while commanded to `commanded` (base frame),
    /// or `None` where the digit cannot reach. A rigid finger with a compliant pad
    /// stands where it is commanded, and may answer from `commanded` alone; the human
    /// virtual hand's answer is the posture that puts the fingertip at `tip`. It must
    /// not allocate: it runs inside the step.
    fn tip_rotation(&self, digit: usize, tip: &Point3<f64>, commanded: &Point3<f64>) -> Option<Matrix3<f64>>;
}

/// The immutable model of a tracking run: the scene, the hand model of the calibrated
/// profile, the options, and optionally the fingertip frames of another hand.
#[derive(Clone)]
pub struct TrackModel {
    pub scene: Scene,
    pub hand: HandModel,
    pub options: TrackOptions,
    pub(crate) fingers_ik: FingerSolver,
    /// When set, the virtual fingertips' orientations come from here instead of the
    /// human hand's IK: the commanded tips are then given directly
    /// ([`step_commanded`](crate::step_commanded)) and the virtual postures are not
    /// kept.
    pub tip_frames: Option<std::sync::Arc<dyn TipFrames>>,
}

impl std::fmt::Debug for TrackModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TrackModel")
            .field("scene", &self.scene)
            .field("hand", &self.hand)
            .field("options", &self.options)
            .field("tip_frames", &self.tip_frames.as_ref().map(|_| "given"))
            .finish()
    }
}

impl TrackModel {
    pub fn new(scene: Scene, profile: HandProfile, options: TrackOptions) -> Self {
        let hand = HandModel::new(profile);
        let fingers_ik = FingerSolver::new(&hand);
        TrackModel { scene, hand, options, fingers_ik, tip_frames: None }
    }

    /// A model whose fingertips belong to another hand (a robot's, driven by
    /// [`step_commanded`](crate::step_commanded)): the same object model (A–F), with the
    /// fingertip frames for rolling from `frames`. Digits that `options.fingers` leaves
    /// out never touch.
    pub fn with_tip_frames(scene: Scene, options: TrackOptions, frames: std::sync::Arc<dyn TipFrames>) -> Self {
        let mut m = TrackModel::new(scene, HandProfile::default(), options);
        m.tip_frames = Some(frames);
        m
    }
}
