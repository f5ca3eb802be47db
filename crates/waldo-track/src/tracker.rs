//! The integrated algorithm of Sec. 6.3.5 (Fig. 6-6) as named stages over
//! (`TrackModel`, `TrackState`), in the manner of MuJoCo's `mj_step`:
//!
//! | stage | in ⇒ out | thesis |
//! |---|---|---|
//! | [`commanded_hand`] | glove record ⇒ filtered record, commanded joints, commanded tips | 6.2, 4.1 |
//! | [`solve_pose`] (A) | start pose, virtual tips on the object, commanded tips, contacts ⇒ pose, pushing, forces | 6.3.1, Eq. 6-1, 6-2 |
//! | [`update_contacts`] (B) | pose, commanded tips ⇒ contacts acquired / released | 6.3.2, Fig. 6-3 |
//! | [`slide`] (C) | pose, forces, normals ⇒ at most one finger moved to its cone's edge (ψ = atan μ, pose solved again) or to ψ = 0 | 6.3.3, Eq. 6-3, 6-4 |
//! | D | any grasp change in B or C ⇒ back to A (at most `max_grasp_loops` times) | 6.3.5 |
//! | [`roll`] (E) | start contacts, new pose, finger IK ⇒ rolled contacts | 6.3.4, Eq. 6-5..6-14 |
//! | [`finish`] (F) | contacts ⇒ virtual postures, virtual tips, forces; checked finite | 6.3.5 |
//!
//! [`step`] runs them. The state is allocated once; a step allocates nothing.
//!
//! Choices beyond the thesis, each with the thesis's behaviour one option away:
//! - the commanded hand is filtered ([`TipFilter`]; `TipFilter::None` is the thesis);
//! - A and E are repeated `roll_passes` times (A E A E by default; 1 is the thesis):
//!   the thesis solves the pose with the contacts of the previous step and rolls after,
//!   so the pose lags the rolling by a step (a geometric factor r/(R + r) per step for a
//!   fingertip of radius r on a sphere of radius R); repeating the pair solves the step's
//!   pose and contacts together, and the first pass starts from the contacts moved on
//!   by the last step's rolling ([`TrackOptions::predict_rolling`]);
//! - a finger that slides stops on the edge of its friction cone, Coulomb's kinetic
//!   friction, instead of relaxing to ψ = 0 ([`SlideTo`]), so the pull of a finger
//!   dragged over the object stays balanced by the others and the object stays still;
//! - the first record's unbalanced spring displacements are removed
//!   ([`TrackOptions::compensate_offsets`]).

use nalgebra::{Isometry3, Matrix2, Matrix3, Point3, Vector2, Vector3};
use waldo_hand::{Finger, GloveRecord, HandData, HandJoints, HandModel, HandProfile, ThumbIkOptions, SENSOR_NAMES};
use waldo_scene::{Scene, Surface, SurfacePoint};

use crate::error::TrackError;
use crate::filter::{FilterState, TipFilter};
use crate::hand::{place_tip, FingerSolver, Posture};
use crate::pose::equilibrium_motion;
use crate::roll::{roll_contact, RollOptions, RollReference};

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
    /// first record has zero offsets, so this changes nothing there. On by default;
    /// off is the thesis.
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
    /// ([`step_commanded`]) and the virtual postures are not kept.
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
    /// [`step_commanded`]): the same object model (A–F), with the fingertip frames for
    /// rolling from `frames`. Digits that `options.fingers` leaves out never touch.
    pub fn with_tip_frames(scene: Scene, options: TrackOptions, frames: std::sync::Arc<dyn TipFrames>) -> Self {
        let mut m = TrackModel::new(scene, HandProfile::default(), options);
        m.tip_frames = Some(frames);
        m
    }
}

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
type IkCached = (Point3<f64>, Matrix3<f64>, Posture);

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
    /// (Step B, the spec's "commanded fingertip point"), so the filter's lag never
    /// delays a touch or a let-go; the springs use the filtered `commanded`.
    pub measured: [Point3<f64>; 5],
    /// The virtual hand: its posture and fingertip points (base frame).
    pub virtual_joints: HandJoints,
    pub virtual_tips: [Point3<f64>; 5],
    /// D → A returns in the last step.
    pub grasp_loops: usize,
    pub stats: TrackStats,
    start_pose: Isometry3<f64>,
    start_fingers: [FingerState; 5],
    start_virtual_joints: HandJoints,
    /// Per finger, subtracted from the commanded tip (see `compensate_offsets`).
    pub offsets: [Vector3<f64>; 5],
    filter: FilterState,
    cmd_data: HandData,
    scratch: HandData,
    ik_cache: [Option<IkCached>; 5],
    initialised: bool,
    /// Set before the first step: the record whose commanded hand places the initial
    /// contacts and offsets and starts the filter, instead of the first record's own
    /// (see [`TrackOptions::start_window_s`]). The first step then tracks its record
    /// from there.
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

/// A numerical margin for the pushing test inside the pose solve, so that a spring
/// relaxed to zero length (a single finger pushing the object along) does not flip the
/// active set by rounding.
const PUSH_TOL: f64 = 1e-7;

/// One glove record through the whole algorithm (Fig. 6-6). `dt` is the time since the
/// previous record (s). On error the state is left as before the step.
pub fn step(m: &TrackModel, d: &mut TrackState, record: &GloveRecord, dt: f64) -> Result<(), TrackError> {
    // Inputs are checked at the boundary (cf. MuJoCo's mj_checkPos): no NaN gets in.
    if let Some(k) = record.0.iter().position(|v| !v.is_finite()) {
        return Err(TrackError::NonFiniteRecord { sensor: SENSOR_NAMES[k], value: record.0[k] });
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(TrackError::BadTimeStep(dt));
    }
    let mut started = false;
    if !d.initialised {
        d.filter.reset();
        if let Some(start) = d.start_record {
            if let Some(k) = start.0.iter().position(|v| !v.is_finite()) {
                return Err(TrackError::NonFiniteRecord { sensor: SENSOR_NAMES[k], value: start.0[k] });
            }
            // The start's commanded hand places the grasp and is the filter's first
            // input; the record itself follows it through the filter.
            commanded_hand(m, d, &start, dt)?;
            initial_contacts(m, d);
            d.initialised = true;
            started = true;
        }
    }
    if let Err(e) = commanded_hand(m, d, record, dt) {
        if started {
            d.initialised = false; // the next step starts over
        }
        return Err(e);
    }
    run_stages(m, d)
}

/// The same step with the commanded fingertip points given directly (base frame)
/// instead of a glove record: for experiments and comparisons on the same inputs. The
/// commanded joints (the IK reference of the first step) stay as they were.
pub fn step_commanded(m: &TrackModel, d: &mut TrackState, commanded: &[Point3<f64>; 5]) -> Result<(), TrackError> {
    if let Some(f) = commanded.iter().position(|p| !p.coords.iter().all(|v| v.is_finite())) {
        return Err(TrackError::NonFiniteTip { finger: Finger::ALL[f].name() });
    }
    d.commanded = *commanded;
    d.measured = *commanded;
    run_stages(m, d)
}

/// Stages A..F after the commanded hand is known.
fn run_stages(m: &TrackModel, d: &mut TrackState) -> Result<(), TrackError> {
    if !d.initialised {
        initial_contacts(m, d);
        d.initialised = true;
    }
    // How far each rolling contact moved on the object in the last step.
    let mut rolled_by = [None; 5];
    if m.options.roll_passes > 1 && m.options.predict_rolling {
        for i in 0..5 {
            let (s0, st) = (&d.start_fingers[i], &d.fingers[i]);
            if st.rolled && s0.contact && st.contact {
                rolled_by[i] = Some(st.tip_obj - s0.tip_obj);
            }
        }
    }
    begin_step(d);
    predict_rolling(m, d, &rolled_by);
    let mut loops = 0;
    loop {
        solve_pose(m, d); // A
        let mut changed = update_contacts(m, d); // B
        changed |= slide(m, d); // C
        if !changed {
            break;
        }
        if loops >= m.options.max_grasp_loops {
            d.stats.grasp_loop_caps += 1;
            break;
        }
        loops += 1; // D: the grasp changed, solve the pose again
    }
    d.grasp_loops = loops;
    let passes = m.options.roll_passes.max(1);
    // The passes that a later one refines need not be tight.
    let rough = RollOptions { tolerance_mm: m.options.roll.tolerance_mm.max(1e-4), ..m.options.roll };
    for pass in 0..passes {
        d.stats.roll_passes += 1;
        if pass + 1 == passes {
            roll(m, d); // E
            break;
        }
        roll_with(m, d, &rough);
        // A again with the rolled contacts; stop once the pose no longer moves.
        let before = d.pose;
        solve_pose(m, d);
        let moved = (d.pose.translation.vector - before.translation.vector).norm();
        if moved < 1e-7 && d.pose.rotation.angle_to(&before.rotation) < 1e-9 {
            d.pose = before; // the pose the contacts were rolled for (within 0.1 nm)
            break;
        }
    }
    if let Err(e) = finish(m, d) {
        // Keep the state of before the step.
        d.pose = d.start_pose;
        d.fingers = d.start_fingers;
        d.virtual_joints = d.start_virtual_joints;
        return Err(e);
    }
    d.stats.steps += 1;
    Ok(())
}

/// The first pass's guess of the step's contacts (see [`TrackOptions::predict_rolling`]):
/// each contact that rolled in the last step moved on by as much again, on the offset
/// surface. Only Step A reads the guess; the rolling (E) starts from the step's start
/// contacts, so the passes converge to the same contacts and pose, from nearer.
fn predict_rolling(m: &TrackModel, d: &mut TrackState, rolled_by: &[Option<Vector3<f64>>; 5]) {
    let r = m.scene.fingertip_radius;
    for (st, by) in d.fingers.iter_mut().zip(rolled_by) {
        if let Some(by) = by {
            let sp = m.scene.object.closest(&(st.tip_obj + by));
            st.contact_obj = sp.point;
            st.normal_obj = sp.normal;
            st.tip_obj = sp.point + sp.normal * r;
        }
    }
}

/// The commanded hand: record ⇒ filtered record ⇒ commanded joints ⇒ commanded tips
/// (forward kinematics under the calibrated profile, Sec. 6.2).
pub fn commanded_hand(m: &TrackModel, d: &mut TrackState, record: &GloveRecord, dt: f64) -> Result<(), TrackError> {
    let filtered = d.filter.apply(&m.options.filter, record, dt);
    waldo_hand::forward_kinematics_record(&m.hand, &mut d.cmd_data, &filtered);
    let mut tips = [Point3::origin(); 5];
    for f in Finger::ALL {
        let p = d.cmd_data.tip(f);
        if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
            return Err(TrackError::NonFiniteTip { finger: f.name() });
        }
        tips[f.index()] = p - d.offsets[f.index()];
    }
    d.commanded_record = filtered;
    d.commanded_joints = d.cmd_data.joints;
    d.commanded = tips;
    if m.options.filter == TipFilter::None {
        d.measured = tips;
    } else {
        waldo_hand::forward_kinematics_record(&m.hand, &mut d.scratch, record);
        for f in Finger::ALL {
            let p = d.scratch.tip(f);
            if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
                return Err(TrackError::NonFiniteTip { finger: f.name() });
            }
            d.measured[f.index()] = p - d.offsets[f.index()];
        }
    }
    Ok(())
}

/// Place a finger in contact where its commanded tip projects onto the offset surface
/// (the nearest place where its cap touches the object): object frame.
fn touch_at(f: &mut FingerState, sp: &SurfacePoint, r: f64) {
    f.contact_obj = sp.point;
    f.normal_obj = sp.normal;
    f.tip_obj = sp.point + sp.normal * r;
    f.roll_b = Vector2::zeros();
    f.roll_jac = -Matrix2::identity();
}

/// The first record: the object at the scene's pose, each taking-part finger in
/// contact when the scene lists it, or (no list) when its commanded tip is within r of
/// the surface.
fn initial_contacts(m: &TrackModel, d: &mut TrackState) {
    let r = m.scene.fingertip_radius;
    d.pose = m.scene.pose;
    d.virtual_joints = d.commanded_joints;
    for f in Finger::ALL {
        let i = f.index();
        let local = d.pose.inverse_transform_point(&d.commanded[i]);
        let sp = m.scene.object.closest(&local);
        let st = &mut d.fingers[i];
        *st = FingerState::default();
        let wanted = match m.scene.contacts {
            Some(list) => list[i],
            None => sp.distance <= r,
        };
        if m.options.fingers[i] && wanted {
            st.contact = true;
            st.acquired = true;
            touch_at(st, &sp, r);
        }
    }
    balance_initial_contacts(m, d);
    if m.options.compensate_offsets {
        initial_offsets(m, d);
    }
    // Postures for the fingers in contact, and the fingertip contact points.
    d.start_virtual_joints = d.virtual_joints;
    d.start_pose = d.pose;
    place_virtual_fingers(m, d, true);
}

/// The initial contacts are placed so that the scene's pose is the equilibrium of the
/// first record's commanded tips: the object starts at rest where the scene puts it
/// (Sec. 6.4.1 places the model's fingers "in the same grasp configuration as the
/// user's hand"). The commanded tips alone do not say where on the object the fingers
/// touch — the projection onto the offset surface is right only for a squeeze along
/// the normals — so each contact is moved along the offset surface, as little as
/// possible (minimum-norm Gauss–Newton from the projections), until the net spring
/// force and moment (Eq. 6-1, 6-2) at the scene's pose vanish. With three contacts
/// that is six equations in six unknowns; with more, the least displacement; with one
/// nothing is done (one finger cannot hold an object at rest). If a finger would move
/// by more than its commanded tip's depth, the projections are kept.
fn balance_initial_contacts(m: &TrackModel, d: &mut TrackState) {
    use nalgebra::{SMatrix, SVector};
    let r = m.scene.fingertip_radius;
    let shape = &m.scene.object;
    let mut idx = [0usize; 5];
    let mut n = 0;
    let mut comm = [Point3::origin(); 5];
    for i in 0..5 {
        comm[i] = d.pose.inverse_transform_point(&d.commanded[i]);
        if d.fingers[i].contact && shape.sdf(&comm[i]) < r {
            idx[n] = i;
            n += 1;
        }
    }
    if n < 2 {
        return;
    }
    let scale = 1.0 / shape.bounding_radius().max(1.0);
    let base: [Point3<f64>; 5] = d.fingers.map(|f| f.tip_obj);
    let basis: [(Vector3<f64>, Vector3<f64>); 5] = d.fingers.map(|f| waldo_scene::tangent_basis(&f.normal_obj));
    let place = |k: usize, b: &SVector<f64, 10>| -> SurfacePoint {
        let i = idx[k];
        let (e1, e2) = basis[i];
        shape.closest(&(base[i] + e1 * b[2 * k] + e2 * b[2 * k + 1]))
    };
    let residual = |b: &SVector<f64, 10>| -> SVector<f64, 6> {
        let (mut force, mut moment) = (Vector3::zeros(), Vector3::zeros());
        for k in 0..n {
            let sp = place(k, b);
            let a = sp.point + sp.normal * r;
            let spring = comm[idx[k]] - a;
            force += spring;
            moment += a.coords.cross(&spring) * scale;
        }
        SVector::<f64, 6>::new(force.x, force.y, force.z, moment.x, moment.y, moment.z)
    };
    let mut b = SVector::<f64, 10>::zeros();
    let mut res = residual(&b);
    let start = res.norm();
    for _ in 0..20 {
        if res.norm() <= 1e-11 * (1.0 + start) {
            break;
        }
        let mut jac = SMatrix::<f64, 6, 10>::zeros();
        let h = 1e-6;
        for j in 0..2 * n {
            let mut bp = b;
            bp[j] += h;
            let mut bm = b;
            bm[j] -= h;
            jac.set_column(j, &((residual(&bp) - residual(&bm)) / (2.0 * h)));
        }
        // Minimum-norm step: Δ = −Jᵀ (J Jᵀ + εI)⁻¹ R (ε guards rank loss, e.g. the
        // moment about the line of two contacts, which is always zero).
        let jjt = jac * jac.transpose() + SMatrix::<f64, 6, 6>::identity() * 1e-12;
        let Some(inv) = jjt.pseudo_inverse(1e-10).ok() else { break };
        let step = -(jac.transpose() * (inv * res));
        let next = b + step;
        let next_res = residual(&next);
        if !(next_res.norm() < res.norm()) {
            break;
        }
        b = next;
        res = next_res;
    }
    // Accept only a correction of the size of the squeeze: a finger moves along the
    // surface by no more than its commanded tip's depth into the offset surface (the
    // tangential part of a squeeze is smaller than the squeeze). A larger one means the
    // first record cannot be a grasp at rest here (a loose grip, a poor profile).
    let small = (0..n).all(|k| b[2 * k].hypot(b[2 * k + 1]) <= (r - shape.sdf(&comm[idx[k]])).max(0.0));
    if !small || !(res.norm() < start) {
        return;
    }
    for k in 0..n {
        let sp = place(k, &b);
        touch_at(&mut d.fingers[idx[k]], &sp, r);
    }
}

/// The offsets of [`TrackOptions::compensate_offsets`]: with w_f = d_comm − d_curr the
/// first record's spring displacements of the fingers in contact (base frame, at the
/// scene's pose), u = the nearest balanced set (Σ u_f = 0, Σ (d_curr − centroid) × u_f
/// = 0, the orthogonal projection of w onto that subspace: a squeeze), and the offset
/// o_f = w_f − u_f is subtracted from the finger's commanded tip from then on. A
/// consistent first record (already balanced) gives zero offsets.
fn initial_offsets(m: &TrackModel, d: &mut TrackState) {
    use nalgebra::{SMatrix, SVector};
    let mut idx = [0usize; 5];
    let mut n = 0;
    for i in 0..5 {
        if d.fingers[i].contact {
            idx[n] = i;
            n += 1;
        }
    }
    if n < 2 {
        return;
    }
    let tips: [Point3<f64>; 5] = d.fingers.map(|f| d.pose * f.tip_obj);
    let mut g = Vector3::zeros();
    for k in 0..n {
        g += tips[idx[k]].coords;
    }
    g /= n as f64;
    let scale = 1.0 / m.scene.object.bounding_radius().max(1.0);
    let mut jac = SMatrix::<f64, 6, 15>::zeros();
    let mut w = SVector::<f64, 15>::zeros();
    for k in 0..n {
        let i = idx[k];
        let lever = (tips[i].coords - g) * scale;
        for a in 0..3 {
            jac[(a, 3 * k + a)] = 1.0;
        }
        // moment rows: lever × u = [lever]× u
        let cx = lever.cross_matrix();
        for a in 0..3 {
            for b in 0..3 {
                jac[(3 + a, 3 * k + b)] = cx[(a, b)];
            }
        }
        let wf = d.commanded[i] - tips[i];
        w.fixed_rows_mut::<3>(3 * k).copy_from(&wf);
    }
    let jjt = jac * jac.transpose();
    let Ok(inv) = jjt.pseudo_inverse(1e-9) else { return };
    let unbalanced = jac.transpose() * (inv * (jac * w));
    for k in 0..n {
        let o = unbalanced.fixed_rows::<3>(3 * k).into_owned();
        let i = idx[k];
        d.offsets[i] = o;
        d.commanded[i] -= o;
        d.measured[i] -= o;
    }
}

/// Start of a step: (state) ⇒ (saved start pose, contacts, postures). Rolling works
/// from them, and every pass through A solves from the saved pose.
pub fn begin_step(d: &mut TrackState) {
    d.start_pose = d.pose;
    for f in d.fingers.iter_mut() {
        f.acquired = false;
        f.released = false;
        f.slid = false;
        f.rolled = false;
    }
    d.start_fingers = d.fingers;
    d.start_virtual_joints = d.virtual_joints;
}

/// Whether a commanded tip (base frame) pushes on the object at `pose`: its cap
/// overlaps the object, i.e. the fingertip point is nearer than r (± margin) to the surface.
#[inline]
fn pushes(m: &TrackModel, pose: &Isometry3<f64>, c: &Point3<f64>, margin: f64) -> bool {
    let local = pose.inverse_transform_point(c);
    m.scene.object.sdf(&local) < m.scene.fingertip_radius + margin
}

/// Step A, the quasi-static pose solve (Sec. 6.3.1): (start pose, virtual tips fixed on
/// the object, commanded tips, contacts) ⇒ (pose, pushing, forces). The pose of zero
/// net spring force and moment (Eq. 6-1, 6-2) over the fingers that push; the pushing
/// set is evaluated at the solved pose and the solve repeated until it settles.
pub fn solve_pose(m: &TrackModel, d: &mut TrackState) {
    let mut active = [false; 5];
    for i in 0..5 {
        active[i] = d.fingers[i].contact && pushes(m, &d.start_pose, &d.commanded[i], -PUSH_TOL);
    }
    let p = d.fingers.map(|f| d.start_pose * f.tip_obj);
    let mut pose = d.start_pose;
    let mut settled = false;
    for _ in 0..8 {
        pose = equilibrium_motion(&p, &d.commanded, &active) * d.start_pose;
        let mut next = [false; 5];
        for i in 0..5 {
            let margin = if active[i] { PUSH_TOL } else { -PUSH_TOL };
            next[i] = d.fingers[i].contact && pushes(m, &pose, &d.commanded[i], margin);
        }
        if next == active {
            settled = true;
            break;
        }
        active = next;
    }
    if !settled {
        d.stats.pose_unsettled += 1;
    }
    d.pose = pose;
    for i in 0..5 {
        let st = &mut d.fingers[i];
        st.pushing = active[i];
        st.force = if active[i] {
            (d.commanded[i] - pose * st.tip_obj) * m.scene.stiffness // Eq. 6-1 term
        } else {
            Vector3::zeros()
        };
    }
}

/// Step B, contact acquisition and release (Sec. 6.3.2, Fig. 6-3), on the commanded
/// fingertip point of the record itself (unfiltered, [`TrackState::measured`]) against
/// the object at its new pose: a free finger comes into
/// contact when that point is inside the object or within r of its surface; a finger
/// in contact is released when it is farther than 2r. Between r and 2r nothing
/// changes (the hysteresis against chatter). Returns whether the grasp changed.
pub fn update_contacts(m: &TrackModel, d: &mut TrackState) -> bool {
    let r = m.scene.fingertip_radius;
    let mut changed = false;
    for i in 0..5 {
        if !m.options.fingers[i] {
            continue;
        }
        // The hysteresis on the record's own fingertip point (no filter lag); the
        // contact is placed where the filtered one touches.
        let measured = m.scene.object.closest(&d.pose.inverse_transform_point(&d.measured[i]));
        let local = d.pose.inverse_transform_point(&d.commanded[i]);
        let sp = m.scene.object.closest(&local);
        let st = &mut d.fingers[i];
        if !st.contact && measured.distance <= r {
            st.contact = true;
            st.acquired = true;
            touch_at(st, &sp, r);
            d.stats.acquisitions += 1;
            changed = true;
        } else if st.contact && measured.distance > 2.0 * r {
            st.contact = false;
            st.pushing = false;
            st.released = true;
            st.force = Vector3::zeros();
            d.stats.releases += 1;
            changed = true;
        }
    }
    changed
}

/// Step C, sliding (Sec. 6.3.3): a pushing finger whose spring force leaves the
/// friction cone, ψ > atan μ with ψ the angle between the force and the inward normal
/// (Eq. 6-3), may slide; only the one with the largest tangential force
/// k‖d_comm − d_curr‖ sin ψ slides (Eq. 6-4 — the text prints cos ψ, which is the
/// normal part). The thesis moves it to the nearest place where it touches the object
/// with ψ = 0: where its commanded tip projects onto the offset surface
/// ([`SlideTo::Normal`]); by default it stops on the way there where ψ = atan μ
/// ([`SlideTo::ConeEdge`], see `slide_to_cone_edge`; the pose is then solved again
/// for it). Returns whether one slid.
pub fn slide(m: &TrackModel, d: &mut TrackState) -> bool {
    let cone = m.scene.friction.atan();
    let mut best: Option<(usize, f64)> = None;
    for i in 0..5 {
        let st = &d.fingers[i];
        if !(st.contact && st.pushing) {
            continue;
        }
        let spring = d.commanded[i] - d.pose * st.tip_obj;
        let len = spring.norm();
        if !(len > 1e-12) {
            continue;
        }
        let inward = -(d.pose.rotation * st.normal_obj);
        let cos_psi = (spring.dot(&inward) / len).clamp(-1.0, 1.0); // Eq. 6-3
        let psi = cos_psi.acos();
        if psi > cone + 1e-12 {
            let tangential = m.scene.stiffness * len * psi.sin(); // Eq. 6-4 (sin ψ)
            #[allow(clippy::unnecessary_map_or)] // is_none_or needs Rust 1.82
            if best.map_or(true, |(_, t)| tangential > t) {
                best = Some((i, tangential));
            }
        }
    }
    let Some((i, _)) = best else { return false };
    let local = d.pose.inverse_transform_point(&d.commanded[i]);
    let r = m.scene.fingertip_radius;
    let sp = m.scene.object.closest(&local);
    match m.options.slide_to {
        SlideTo::Normal => touch_at(&mut d.fingers[i], &sp, r),
        SlideTo::ConeEdge => {
            if !slide_to_cone_edge(m, d, i, cone, &sp) {
                return false;
            }
        }
    }
    let st = &mut d.fingers[i];
    st.slid = true;
    st.force = if st.pushing || m.options.slide_to == SlideTo::Normal {
        (d.commanded[i] - d.pose * st.tip_obj) * m.scene.stiffness
    } else {
        Vector3::zeros()
    };
    d.stats.slides += 1;
    true
}

/// The angle ψ between finger i's spring and the inward normal (Eq. 6-3) at the current
/// pose; 0 for a spring of zero length.
fn spring_psi(d: &TrackState, i: usize) -> f64 {
    let st = &d.fingers[i];
    let spring = d.commanded[i] - d.pose * st.tip_obj;
    let len = spring.norm();
    if !(len > 1e-12) {
        return 0.0;
    }
    let inward = -(d.pose.rotation * st.normal_obj);
    (spring.dot(&inward) / len).clamp(-1.0, 1.0).acos()
}

/// [`SlideTo::ConeEdge`]: finger i slides from where it is toward `normal_place` (its
/// ψ = 0 place at the current pose, object frame), along the chord between the two
/// fingertip points projected onto the offset surface (on a sphere, a great circle),
/// to the place where, with the pose solved again (Step A), its spring is on the
/// friction cone's edge: g(λ) = ψ − atan μ = 0 for the fraction λ of the way. That is
/// the fixed point which repeated returns from D to A would approach (each return
/// shrinking the excess by a constant factor, about a half on the simulated wearer's
/// slide, so some forty returns to reach rounding); a bracketed root search (regula
/// falsi, Illinois variant) on g reaches it in a few pose solves. g(0) > 0 after Step
/// A (else the finger need not slide: `false`, the finger where it was and the pose
/// solved); g(1) < 0 in all but odd cases (if not, the finger stays at the ψ = 0 place, λ = 1,
/// as the thesis's rule puts it). Ends with
/// the finger placed inside the cone (ψ ≤ atan μ, by at most 1e-10 rad) and the pose
/// solved for it; a finger that no longer pushes there ends the search.
fn slide_to_cone_edge(m: &TrackModel, d: &mut TrackState, i: usize, cone: f64, normal_place: &SurfacePoint) -> bool {
    const TOL: f64 = 1e-10;
    let r = m.scene.fingertip_radius;
    let from = d.fingers[i].tip_obj;
    let to = normal_place.point + normal_place.normal * r;
    let eval = |d: &mut TrackState, lambda: f64| -> f64 {
        let sp = m.scene.object.closest(&(from + (to - from) * lambda));
        touch_at(&mut d.fingers[i], &sp, r);
        solve_pose(m, d);
        if d.fingers[i].pushing {
            spring_psi(d, i) - cone
        } else {
            -cone
        }
    };
    let saved = d.fingers[i];
    let g0 = eval(d, 0.0);
    if g0 <= 1e-12 {
        d.fingers[i] = saved;
        solve_pose(m, d);
        return false;
    }
    let (mut a, mut ga) = (0.0_f64, g0);
    let (mut b, mut gb) = (1.0_f64, eval(d, 1.0));
    if gb > 0.0 {
        // Outside the cone even at the ψ = 0 place (the pose moved with it): a finger
        // slides no farther than that place (the thesis's rule; the next pass through C
        // may slide it on). A search beyond it could put the finger across the object
        // from where it was: on a noisy record, a 14 mm jump of the object in one step.
        return true;
    }
    let mut at = b;
    let mut inside = gb; // g(b) itself; gb is the working value Illinois may halve
    let mut kept = 0i8; // which end the last step replaced: 1 the outside, −1 the inside
    for _ in 0..40 {
        if inside > -TOL || (b - a).abs() < 1e-15 {
            break;
        }
        let c = b - gb * (b - a) / (gb - ga);
        let gc = eval(d, c);
        at = c;
        if gc > 0.0 {
            (a, ga) = (c, gc);
            if kept == 1 {
                gb *= 0.5;
            }
            kept = 1;
        } else {
            (b, gb, inside) = (c, gc, gc);
            if kept == -1 {
                ga *= 0.5;
            }
            kept = -1;
        }
    }
    if at != b {
        eval(d, b);
    }
    true
}

/// Step E, rolling (Sec. 6.3.4): each finger that was in contact at the start of the
/// step and has neither slid nor lost (or newly gained) contact rolls from its start
/// contact to the one consistent with the object's new pose and the finger's IK
/// (the thumb's resolved nearest its previous virtual posture). Contacts that cannot
/// roll (IK out of reach) stay where they are on the object.
pub fn roll(m: &TrackModel, d: &mut TrackState) {
    roll_with(m, d, &m.options.roll);
}

/// [`roll`] with given search options (a looser tolerance for the passes that a later
/// pass refines).
fn roll_with(m: &TrackModel, d: &mut TrackState, roll_opts: &RollOptions) {
    let r = m.scene.fingertip_radius;
    let pose = d.pose;
    let rot_t = *pose.rotation.to_rotation_matrix().matrix();
    for f in Finger::ALL {
        let i = f.index();
        let s0 = d.start_fingers[i];
        let st = d.fingers[i];
        if !(s0.contact && st.contact && !st.slid && !st.acquired && !st.released) {
            continue;
        }
        let reference =
            RollReference { tip: s0.tip_obj, contact: s0.contact_obj, normal: s0.normal_obj, tip_rot: s0.tip_rot_obj };
        let refj = &ik_reference(m, d);
        let (hand, solver, opts) = (&m.hand, &m.fingers_ik, &m.options.thumb_ik);
        let scratch = &mut d.scratch;
        let cache = &mut d.ik_cache[i];
        let frames = m.tip_frames.as_deref();
        let commanded = d.commanded[i];
        let orient = |a: &Point3<f64>| -> Option<Matrix3<f64>> {
            let world = pose * a;
            if let Some(frames) = frames {
                return Some(rot_t.transpose() * frames.tip_rotation(i, &world, &commanded)?);
            }
            let (rot_w, posture) = place_tip(hand, solver, f, &world, refj, opts, scratch)?;
            *cache = Some((world, rot_w, posture));
            Some(rot_t.transpose() * rot_w)
        };
        let mut jac = st.roll_jac;
        let out = roll_contact(&m.scene.object, r, &reference, st.roll_b, &mut jac, roll_opts, orient);
        d.fingers[i].roll_jac = jac;
        match out {
            Some(out) => {
                let st = &mut d.fingers[i];
                st.tip_obj = out.tip;
                st.contact_obj = out.contact;
                st.normal_obj = out.normal;
                st.tip_rot_obj = out.tip_rot;
                st.roll_b = out.b;
                st.rolled = true;
                d.stats.rolls += 1;
                d.stats.roll_iterations += out.iterations as u64;
                if !out.converged {
                    d.stats.roll_unconverged += 1;
                }
            }
            None => {
                // Cannot roll: the contact stays where it was on the object.
                let st = &mut d.fingers[i];
                st.tip_obj = s0.tip_obj;
                st.contact_obj = s0.contact_obj;
                st.normal_obj = s0.normal_obj;
                st.roll_b = Vector2::zeros();
                d.stats.roll_failures += 1;
            }
        }
    }
}

/// The virtual postures for the final contacts, the virtual tips and the fingertip
/// contact points; free fingers follow the commanded hand.
fn place_virtual_fingers(m: &TrackModel, d: &mut TrackState, initial: bool) {
    let r = m.scene.fingertip_radius;
    let rot_t = *d.pose.rotation.to_rotation_matrix().matrix();
    if let Some(frames) = m.tip_frames.as_deref() {
        place_given_fingers(m, d, frames);
        return;
    }
    for f in Finger::ALL {
        let i = f.index();
        if d.fingers[i].contact {
            let world = d.pose * d.fingers[i].tip_obj;
            let reference = if initial { d.commanded_joints } else { ik_reference(m, d) };
            // The rolling search's last IK is usually for this very point.
            let cached = match d.ik_cache[i] {
                Some((tip, rot_w, posture)) if !initial && d.fingers[i].rolled && tip == world => {
                    Some((rot_w, posture))
                }
                _ => None,
            };
            let placed = cached.or_else(|| {
                place_tip(&m.hand, &m.fingers_ik, f, &world, &reference, &m.options.thumb_ik, &mut d.scratch)
            });
            d.ik_cache[i] = None;
            match placed {
                Some((rot_w, posture)) => {
                    posture.store(f, &mut d.virtual_joints);
                    d.fingers[i].tip_rot_obj = rot_t.transpose() * rot_w;
                }
                None => {
                    // Out of reach: keep the previous posture (its orientation, carried
                    // along with the object).
                    d.stats.ik_failures += 1;
                    copy_digit(f, &d.start_virtual_joints, &mut d.virtual_joints);
                    if d.fingers[i].acquired || d.fingers[i].slid {
                        let rot_cmd = *d.cmd_data.tip_frame(f).rotation.matrix();
                        d.fingers[i].tip_rot_obj = rot_t.transpose() * rot_cmd;
                    }
                }
            }
            d.virtual_tips[i] = world;
            let st = &mut d.fingers[i];
            // Eq. 6-5: the contact point in the fingertip frame.
            st.contact_tip = Point3::from(st.tip_rot_obj.transpose() * (-st.normal_obj * r));
        } else {
            copy_digit(f, &d.commanded_joints, &mut d.virtual_joints);
            d.virtual_tips[i] = d.commanded[i];
            let rot_cmd = *d.cmd_data.tip_frame(f).rotation.matrix();
            d.fingers[i].tip_rot_obj = rot_t.transpose() * rot_cmd;
        }
    }
}

/// [`place_virtual_fingers`] for fingertip frames given by another hand: the virtual
/// tips, their orientations (kept from before where the hand cannot reach) and the
/// fingertip contact points; free digits follow their commanded tips.
fn place_given_fingers(m: &TrackModel, d: &mut TrackState, frames: &dyn TipFrames) {
    let r = m.scene.fingertip_radius;
    let rot_t = *d.pose.rotation.to_rotation_matrix().matrix();
    for i in 0..5 {
        let world = if d.fingers[i].contact { d.pose * d.fingers[i].tip_obj } else { d.commanded[i] };
        match frames.tip_rotation(i, &world, &d.commanded[i]) {
            Some(rot_w) => d.fingers[i].tip_rot_obj = rot_t.transpose() * rot_w,
            None if d.fingers[i].contact => d.stats.ik_failures += 1,
            None => {}
        }
        d.virtual_tips[i] = world;
        let st = &mut d.fingers[i];
        // Eq. 6-5: the contact point in the fingertip frame.
        st.contact_tip = Point3::from(st.tip_rot_obj.transpose() * (-st.normal_obj * r));
    }
}

/// The reference posture of the virtual hand's IK in this step.
fn ik_reference(m: &TrackModel, d: &TrackState) -> HandJoints {
    let mut j = d.start_virtual_joints;
    if m.options.thumb_reference == ThumbReference::Commanded {
        j.thumb = d.commanded_joints.thumb;
    }
    j
}

fn copy_digit(f: Finger, from: &HandJoints, to: &mut HandJoints) {
    match f.parallel_index() {
        None => to.thumb = from.thumb,
        Some(k) => to.fingers[k] = from.fingers[k],
    }
}

/// Step F: virtual postures and tips for the final contacts, the pushing set and the
/// spring forces at the final pose; everything checked finite.
pub fn finish(m: &TrackModel, d: &mut TrackState) -> Result<(), TrackError> {
    place_virtual_fingers(m, d, false);
    for i in 0..5 {
        let c = d.commanded[i];
        let pushing = d.fingers[i].contact && pushes(m, &d.pose, &c, 0.0);
        let st = &mut d.fingers[i];
        st.pushing = pushing;
        st.force = if pushing { (c - d.virtual_tips[i]) * m.scene.stiffness } else { Vector3::zeros() };
    }
    let t = d.pose.translation.vector;
    let q = d.pose.rotation.quaternion();
    if !(t.iter().all(|v| v.is_finite()) && q.coords.iter().all(|v| v.is_finite())) {
        return Err(TrackError::NonFiniteState { what: "object pose" });
    }
    for i in 0..5 {
        if !d.virtual_tips[i].coords.iter().all(|v| v.is_finite()) {
            return Err(TrackError::NonFiniteState { what: "virtual fingertip" });
        }
        if !d.fingers[i].force.iter().all(|v| v.is_finite()) {
            return Err(TrackError::NonFiniteState { what: "fingertip force" });
        }
    }
    Ok(())
}
