//! The planner for multi-fingered robot hands described by URDF (thesis Sec. 7.2):
//! a tracked demonstration → the robot's grasp → joint trajectories for every finger →
//! a `waldo-program/1` file → its simulated run on the tracker's object model.
//!
//! | stage | in ⇒ out | file |
//! |---|---|---|
//! | hand | URDF, fingertip links, fingertip radius ⇒ [`RobotHand`] | [`model`] |
//! | IK | fingertip target ⇒ one finger's joints, inside the limits | [`ik`] |
//! | 1. grasp | human contacts at the first frame ⇒ robot contacts, squeezes, placement (Sec. 7.2.2) | [`grasp`], [`fit`] |
//! | 2. motion | tracked object poses (smoothed, [`smooth_poses`]) ⇒ joints per sample, rolling contacts, deviations (Sec. 7.2.1) | [`motion`] |
//! | gaits | a demonstrated regrasp or a joint limit ⇒ a finger lifts and lands on a new contact (Sec. 7.2.1) | [`gait`] |
//! | program | joints ⇒ `waldo-program/1`, URDF joint names and units | here |
//! | 3. execute | program ⇒ object motion on the tracker's model, ε per sample, drops, slides | [`execute`] |
//! | 3. dynamically | program ⇒ object motion on the rapier physics engine, drops, slips (feature `rapier`) | `dynamic` |
//! | report | plan, run ⇒ the figures `waldo plan` and `waldo demo` print | [`report`] |
//!
//! The demonstration is the tracker's output (the tracked poses and contacts, and the
//! human fingertips at the first frame through the calibrated hand), never the
//! simulator's truth. Units mm and rad inside; a program holds radians (metres for a
//! prismatic joint) as the URDF does.
//!
//! Not done here: collisions of the links other than the fingertips with the object
//! (a swinging finger included); the plan itself is quasi-static (the `rapier` feature
//! checks its program dynamically).

#[cfg(feature = "rapier")]
pub mod dynamic;
pub mod execute;
pub mod fit;
pub mod gait;
pub mod grasp;
pub mod ik;
pub mod model;
pub mod motion;
pub mod report;

use nalgebra::{Isometry3, Point3};
use waldo_scene::{Scene, Shape, Surface, Trajectory};

pub use execute::{execute_hand, HandExecuteError, HandExecuteOptions, HandExecution};
pub use gait::{Gait, GaitCause, GaitWindow, SkippedGait};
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
    /// Per frame, which human digits touch the object (the tracker's contacts): where
    /// the digits of a robot finger all leave and come back, the robot finger gaits
    /// ([`gait::demonstrated_windows`]). Empty: no regrasp is demonstrated.
    pub touching: Vec<[bool; 5]>,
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
            touching: traj.rows.iter().map(|r| r.contacts).collect(),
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
    /// The demonstration is smoothed over this window (s, centred) before it is planned
    /// ([`smooth_poses`]); 0: followed as tracked.
    pub smooth_s: f64,
}

impl Default for HandPlanOptions {
    fn default() -> Self {
        HandPlanOptions {
            squeeze_mm: 2.0,
            placement_weight: 2.0,
            follow_tolerance_mm: 1e-3,
            priority_mm: 1.0,
            priority_rot: 1.0,
            smooth_s: 0.1,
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
    /// How far the smoothed demonstration the plan follows is from the tracked one.
    pub smoothing: Smoothing,
}

/// The demonstration's smoothing ([`HandPlanOptions::smooth_s`]) and how far it moved
/// the poses: RMS over the frames.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Smoothing {
    pub window_s: f64,
    pub rms_mm: f64,
    pub rms_rad: f64,
}

/// The poses smoothed by a centred moving average over `window_s` (the window shrinks
/// symmetrically at the ends, which stay where they are): the positions' mean, and the
/// rotations' normalised mean quaternion (each taken in the centre's hemisphere).
/// A window shorter than one step leaves them as they are.
pub fn smooth_poses(t: &[f64], poses: &[Isometry3<f64>], window_s: f64) -> Vec<Isometry3<f64>> {
    let n = poses.len();
    let rate = gait::samples_per_s(t);
    let half = if window_s.is_finite() && window_s > 0.0 { (0.5 * window_s * rate).round() as usize } else { 0 };
    (0..n)
        .map(|i| {
            let h = half.min(i).min(n - 1 - i);
            if h == 0 {
                return poses[i];
            }
            let centre = poses[i].rotation.coords;
            let (mut p, mut q) = (nalgebra::Vector3::zeros(), nalgebra::Vector4::zeros());
            for x in &poses[i - h..=i + h] {
                p += x.translation.vector;
                let c = x.rotation.coords;
                q += if c.dot(&centre) < 0.0 { -c } else { c };
            }
            let m = (2 * h + 1) as f64;
            let rot = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::from(q / m));
            Isometry3::from_parts(nalgebra::Translation3::from(p / m), rot)
        })
        .collect()
}

impl HandPlan {
    /// The grasping fingers' names (fingertip links).
    pub fn finger_names(&self, hand: &RobotHand) -> Vec<String> {
        self.placed.grasp.fingers.iter().map(|&k| hand.fingers[k].name.clone()).collect()
    }
}

/// Stage 2 with the demonstration's regrasps, then with a gait before each joint limit
/// that stops a finger (planned again from the start with the window added), kept when
/// its landing carries the motion past the limit and the motion planned with it leaves
/// the demonstration on fewer samples.
fn plan_with_gaits(
    hand: &RobotHand,
    ws: &mut IkData,
    demo: &HandDemonstration,
    placed: &Placed,
    choice: &Choice,
    opts: &HandPlanOptions,
) -> HandMotion {
    let mut windows = gait::demonstrated_windows(demo, &placed.grasp.fingers, &choice.virtual_fingers);
    let mut motion = motion::plan_motion(hand, ws, demo, placed, opts, &windows);
    let rate = gait::samples_per_s(&demo.t);
    let (gait_len, lead) = ((gait::LIMIT_GAIT_S * rate).round() as usize, (gait::LIMIT_LEAD_S * rate).round() as usize);
    let mut searched_from = 0;
    let mut skipped = Vec::new();
    for _ in 0..gait::MAX_LIMIT_GAITS {
        let Some((blocked_at, finger)) = motion.first_block(searched_from) else { break };
        // Past this block of the finger, whatever comes of it.
        searched_from = (blocked_at..motion.blocked.len())
            .find(|&s| motion.blocked[s] & (1 << finger) == 0)
            .unwrap_or(motion.blocked.len());
        let Some(lift) = blocked_at.checked_sub(gait_len + lead).filter(|l| *l >= 1) else { continue };
        let land = lift + gait_len;
        // Not over another gait of the finger, nor within `lead` of any other gait.
        let busy = windows.iter().any(|w| w.finger == finger && w.lift <= land && lift <= w.land)
            || motion.gaits.iter().any(|g| g.lift <= land + lead && lift <= g.land + lead);
        if busy {
            continue;
        }
        let w = GaitWindow { finger, lift, land, cause: GaitCause::Limit };
        let mut trial_windows = windows.clone();
        trial_windows.push(w);
        let trial = motion::plan_motion(hand, ws, demo, placed, opts, &trial_windows);
        let done = trial.gaits.iter().find(|g| g.lift == lift && g.finger == finger).cloned();
        // Kept when the motion planned with it leaves the demonstration on fewer samples.
        let fewer = trial.deviation.samples_deviating < motion.deviation.samples_deviating;
        match done {
            Some(g) if g.carries_to > blocked_at + 1 && fewer => {
                windows = trial_windows;
                motion = trial;
                searched_from = searched_from.max(land);
                continue;
            }
            Some(g) if g.carries_to > blocked_at + 1 => skipped.push(SkippedGait {
                window: w,
                reason: "the motion with it would leave the demonstration on more samples".into(),
            }),
            Some(_) => {
                skipped.push(SkippedGait { window: w, reason: "no landing carries the motion past the limit".into() })
            }
            None => {
                let reason = trial
                    .skipped
                    .iter()
                    .find(|k| k.window == w)
                    .map_or("it was not carried out".to_string(), |k| k.reason.clone());
                skipped.push(SkippedGait { window: w, reason });
            }
        }
        // Not tried again for the finger within a gait's length.
        searched_from = searched_from.max(blocked_at + gait_len);
    }
    motion.skipped.extend(skipped);
    motion.skipped.sort_by_key(|k| k.window.lift);
    motion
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
    if let Some(k) = (1..demo.t.len()).find(|&k| !(demo.t[k] > demo.t[k - 1])) {
        return Err(HandPlanError::Time { row: k + 1, t: demo.t[k] });
    }
    for (i, (t, p)) in demo.t.iter().zip(&demo.poses).enumerate() {
        let ok = t.is_finite()
            && p.translation.vector.iter().all(|v| v.is_finite())
            && p.rotation.coords.iter().all(|v| v.is_finite());
        if !ok {
            return Err(HandPlanError::NotFinite(i));
        }
    }
    // The program follows the demonstration smoothed (zero phase), not the glove's
    // frame-to-frame noise the tracker passes on.
    let smoothed = HandDemonstration { poses: smooth_poses(&demo.t, &demo.poses, opts.smooth_s), ..demo.clone() };
    let smoothing = {
        let n = demo.poses.len() as f64;
        let (mut mm, mut rad) = (0.0, 0.0);
        for (a, b) in demo.poses.iter().zip(&smoothed.poses) {
            mm += (a.translation.vector - b.translation.vector).norm_squared();
            rad += a.rotation.angle_to(&b.rotation).powi(2);
        }
        Smoothing { window_s: opts.smooth_s, rms_mm: (mm / n).sqrt(), rms_rad: (rad / n).sqrt() }
    };
    let demo = &smoothed;
    let mut ws = IkData::new(hand);
    let (mut placed, mut choice) = grasp::choose(hand, &mut ws, demo, opts, grasp::Spare::ForRegrasps)?;
    let mut motion = plan_with_gaits(hand, &mut ws, demo, &placed, &choice, opts);
    // A grasp a joint limit stops: with a spare finger from the start, a finger can gait
    // before the limit with the others in force closure; kept when its motion deviates
    // from the demonstration on fewer samples.
    if placed.carried < demo.poses.len() && choice.added_for_gaits.is_none() {
        if let Ok((p2, c2)) = grasp::choose(hand, &mut ws, demo, opts, grasp::Spare::Always) {
            if c2.added_for_gaits.is_some() {
                let m2 = plan_with_gaits(hand, &mut ws, demo, &p2, &c2, opts);
                if m2.deviation.samples_deviating < motion.deviation.samples_deviating {
                    (placed, choice, motion) = (p2, c2, m2);
                }
            }
        }
    }
    // The fingers that neither grasp nor gait rest clear of the others and the object.
    let resting: Vec<usize> = (0..hand.fingers.len())
        .filter(|k| !placed.grasp.fingers.contains(k) && !motion.gaits.iter().any(|g| g.finger == *k))
        .collect();
    motion::rest_clear(hand, &mut ws, &demo.shape, &mut motion, &resting);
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
    let mut events: Vec<Event> = placed
        .grasp
        .fingers
        .iter()
        .map(|&k| Event { t: 0.0, kind: EventKind::Grasp, finger: hand.fingers[k].name.clone() })
        .collect();
    for g in &motion.gaits {
        let name = &hand.fingers[g.finger].name;
        // Released where it starts to let go (its share fading out), grasping where it
        // presses with its whole share on the new contact (or at the last sample, where
        // a landing near the end leaves its fade unfinished).
        if g.from.is_some() {
            events.push(Event { t: demo.t[g.lift] - t0, kind: EventKind::Release, finger: name.clone() });
        }
        events.push(Event { t: demo.t[g.pressed] - t0, kind: EventKind::Grasp, finger: name.clone() });
    }
    events.sort_by(|a, b| a.t.total_cmp(&b.t));
    let program = Program {
        format: PROGRAM_FORMAT.into(),
        robot: hand.name().into(),
        joints: hand.joint_names(),
        samples,
        events,
        squeeze_mm: opts.squeeze_mm,
        object: None,
    };
    Ok(HandPlan { program, placed, choice, motion, smoothing })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    #[test]
    fn smoothing_keeps_a_steady_motion_and_the_ends_and_removes_jitter() {
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
        let axis = Vector3::new(0.2, 1.0, 0.1).normalize();
        let steady: Vec<Isometry3<f64>> = t
            .iter()
            .map(|&s| {
                Isometry3::from_parts(Translation3::new(10.0 * s, -3.0 * s, 1.0), UnitQuaternion::new(axis * 0.4 * s))
            })
            .collect();
        // A constant-rate motion is its own moving average (the rotation's to the
        // chord's second order); the ends stay.
        let sm = smooth_poses(&t, &steady, 0.1);
        for (a, b) in steady.iter().zip(&sm) {
            assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
            assert!(a.rotation.angle_to(&b.rotation) < 1e-6);
        }
        assert_eq!((sm[0], sm[99]), (steady[0], steady[99]));
        // Frame-to-frame jitter of ±0.2 mm and ±0.003 rad, with the quaternions' signs
        // flipped on every third frame (the same rotations): reduced about √11 times.
        let jittery: Vec<Isometry3<f64>> = steady
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let s = if i % 2 == 0 { 1.0 } else { -1.0 };
                let r = p.rotation * UnitQuaternion::new(Vector3::x() * 0.003 * s);
                let r = if i % 3 == 0 { UnitQuaternion::new_unchecked(-r.into_inner()) } else { r };
                Isometry3::from_parts(Translation3::from(p.translation.vector + Vector3::y() * 0.2 * s), r)
            })
            .collect();
        let sm = smooth_poses(&t, &jittery, 0.1);
        let (mut mm, mut rad) = (0.0f64, 0.0f64);
        for (a, b) in steady.iter().zip(&sm).skip(5).take(90) {
            mm = mm.max((a.translation.vector - b.translation.vector).norm());
            rad = rad.max(a.rotation.angle_to(&b.rotation));
        }
        assert!(mm < 0.2 / 5.0 && rad < 0.003 / 5.0, "{mm} {rad}");
        // No window, no change.
        assert_eq!(smooth_poses(&t, &jittery, 0.0), jittery);
    }
}
