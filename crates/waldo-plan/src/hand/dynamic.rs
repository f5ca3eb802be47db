//! Stage 3, dynamically (feature `rapier`): a multi-fingered hand's program run on the
//! rapier physics engine instead of the tracker's quasi-static object model, a check
//! that the program holds the object when it has mass and inertia, and contacts and
//! friction are the engine's own.
//!
//! The object is a dynamic rigid body of the scene's shape
//! (`waldo_track::dynamic_rapier::RapierGrasp`), starting at rest where the plan puts it.
//! Each finger the program's grasp events name is a fingertip ball of the hand's
//! fingertip radius on a spring ([`SprungTips`]): its anchor follows the fingertip
//! sphere's centre and the fingertip link's orientation that forward kinematics gives
//! for each sample (linearly over the physics substeps), its orientation locked to the
//! link's, so it rolls with its finger and slides on the object. The spring is the
//! robot's compliance, the same stiffness k as the plan's springs. No gravity by default,
//! as in the plan.
//!
//! Reported per sample: the object's pose and how many fingertips touch it (a ball
//! within r + 0.1 mm of the surface). A drop is the first sample with fewer than two.
//! A slip is a sample where a touching fingertip's surface slides over the object's
//! faster than [`SLIP_MM_S`]. A lost contact is a finger the program holds (its last
//! event a grasp) that does not touch.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use waldo_robot::{forward_kinematics, TreeData};
use waldo_scene::{Scene, Shape};
use waldo_track::dynamic_rapier::{RapierError, RapierGrasp, RapierParams, SprungTips};

use super::execute::{coords_of, movable_index, HandExecuteError, ProgramFingers};
use super::model::{RobotHand, MAX_FINGERS};
use crate::program::Program;

/// A touching fingertip sliding faster than this over the object slips (mm/s).
pub const SLIP_MM_S: f64 = 2.0;

/// The physical figures of the dynamic run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandDynamicOptions {
    /// μ between the fingertips and the object (the scene's).
    pub friction: f64,
    /// The fingertips' spring k (N/mm; the scene's).
    pub stiffness: f64,
    /// The object's mass (kg) and each fingertip ball's.
    pub mass_kg: f64,
    pub tip_mass_kg: f64,
    /// Physics steps per program sample.
    pub substeps: usize,
    /// Gravity (mm/s²), robot base frame.
    pub gravity: Vector3<f64>,
}

impl HandDynamicOptions {
    /// A 50 g object, 5 g fingertips, 10 physics steps per sample, no gravity.
    pub fn new(friction: f64, stiffness: f64) -> Self {
        HandDynamicOptions {
            friction,
            stiffness,
            mass_kg: 0.05,
            tip_mass_kg: 0.005,
            substeps: 10,
            gravity: Vector3::zeros(),
        }
    }
}

/// The dynamic run.
#[derive(Debug, Clone, PartialEq)]
pub struct HandDynamicRun {
    pub poses: Vec<Isometry3<f64>>,
    /// Fingertips touching the object per sample.
    pub touching: Vec<usize>,
    /// Time (s) of the first sample with fewer than two fingertips touching.
    pub dropped_at: Option<f64>,
    /// Samples with a slip, the first one's time, the fastest slide (mm/s).
    pub slips: usize,
    pub first_slip_t: Option<f64>,
    pub max_slip_mm_s: f64,
    /// Fingers (fingertip links) that stopped touching while the program held them,
    /// with the time.
    pub lost: Vec<(String, f64)>,
    /// The largest fingertip contact force (N).
    pub max_force_n: f64,
    /// The engine disabled the object after its state went non-finite.
    pub quarantined: bool,
}

/// Why the dynamic run could not be made.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum HandDynamicError {
    #[error(transparent)]
    Program(#[from] HandExecuteError),
    #[error(transparent)]
    Rapier(#[from] RapierError),
}

/// Run `program` on `hand` with rapier, the object `shape` starting at `start` (robot
/// base frame), each grasping fingertip's ball at `touching[k]` (base frame; the
/// plan's fingertip centre touching its contact; `None`: on the surface nearest its
/// commanded point).
pub fn execute_hand_rapier(
    program: &Program,
    hand: &RobotHand,
    shape: &Shape,
    start: Isometry3<f64>,
    touching: &[Option<Point3<f64>>; MAX_FINGERS],
    opts: &HandDynamicOptions,
) -> Result<HandDynamicRun, HandDynamicError> {
    if program.joints != hand.joint_names() {
        return Err(HandExecuteError::Joints(hand.name().into()).into());
    }
    let program_fingers = ProgramFingers::of(program, hand)?;
    let taking_part = program_fingers.taking_part;
    let held = |k: usize, t: f64| program_fingers.held(k, t);
    let index = movable_index(hand);
    let scene = Scene {
        object: *shape,
        pose: start,
        fingertip_radius: hand.tip_radius,
        friction: opts.friction,
        stiffness: opts.stiffness,
        contacts: None,
    };
    let params = RapierParams {
        mass_kg: opts.mass_kg,
        substeps: opts.substeps.max(1),
        friction: Some(opts.friction),
        gravity: opts.gravity,
        sprung: Some(SprungTips { stiffness_n_per_mm: opts.stiffness, mass_kg: opts.tip_mass_kg }),
        ..RapierParams::default()
    };
    let mut data = TreeData::new(&hand.model);
    let mut q = hand.neutral.clone();
    // The rapier world has five fingertip slots (the tracker's digits): robot finger k
    // in slot k.
    let mut tips = [Point3::new(0.0, 0.0, -1e4); 5];
    let mut rots = [UnitQuaternion::identity(); 5];
    let mut fingers = [false; 5];
    fingers[..MAX_FINGERS].copy_from_slice(&taking_part);
    let mut grasp: Option<RapierGrasp> = None;
    let mut run = HandDynamicRun {
        poses: Vec::with_capacity(program.samples.len()),
        touching: Vec::with_capacity(program.samples.len()),
        dropped_at: None,
        slips: 0,
        first_slip_t: None,
        max_slip_mm_s: 0.0,
        lost: Vec::new(),
        max_force_n: 0.0,
        quarantined: false,
    };
    let mut last_t = None;
    for s in &program.samples {
        coords_of(hand, &index, &s.q, &mut q);
        forward_kinematics(&hand.model, &mut data, &q);
        for (k, f) in hand.fingers.iter().enumerate() {
            if taking_part[k] {
                tips[k] = hand.tip(&data, k);
                rots[k] = data.link_poses[f.link].rotation;
            }
        }
        match grasp.as_mut() {
            None => {
                let mut balls = tips;
                for (k, b) in touching.iter().enumerate() {
                    if let Some(p) = b {
                        balls[k] = *p;
                    } else if let Some(on) = Some(waldo_scene::Surface::closest_posed(shape, &start, &tips[k])) {
                        if on.distance < hand.tip_radius {
                            balls[k] = on.point + on.normal * hand.tip_radius;
                        }
                    }
                }
                let mut g = RapierGrasp::new_at(&scene, &params, start, &tips, Some(&balls), &fingers)?;
                g.orient(&rots);
                grasp = Some(g);
            }
            Some(g) => {
                let dt = last_t.map_or(0.01, |l: f64| (s.t - l).max(1e-6));
                g.step_oriented(&tips, &rots, dt);
            }
        }
        last_t = Some(s.t);
        let g = grasp.as_ref().expect("made above");
        let touching = g.contacts();
        let count = touching.iter().filter(|t| **t).count();
        for (k, f) in hand.fingers.iter().enumerate() {
            if taking_part[k] && held(k, s.t) && !touching[k] && !run.lost.iter().any(|(n, _)| *n == f.name) {
                run.lost.push((f.name.clone(), s.t));
            }
        }
        let fastest = g.slip_speeds(&touching).iter().flatten().copied().fold(0.0, f64::max);
        run.max_slip_mm_s = run.max_slip_mm_s.max(fastest);
        if fastest > SLIP_MM_S {
            run.slips += 1;
            run.first_slip_t.get_or_insert(s.t);
        }
        run.max_force_n = g.contact_forces().iter().copied().fold(run.max_force_n, f64::max);
        run.poses.push(g.pose());
        run.touching.push(count);
        if count < 2 && run.dropped_at.is_none() {
            run.dropped_at = Some(s.t);
        }
        if g.quarantined() {
            run.quarantined = true;
            run.dropped_at.get_or_insert(s.t);
            break;
        }
    }
    Ok(run)
}

/// The plan's fingertip centres touching their contacts at its first sample (base
/// frame), where [`execute_hand_rapier`] starts the balls.
pub fn touching_at_start(plan: &super::HandPlan) -> [Option<Point3<f64>>; MAX_FINGERS] {
    let mut at = [None; MAX_FINGERS];
    if let (Some(held), Some(x)) = (plan.motion.contacts.first(), plan.motion.planned.first()) {
        for h in held {
            at[h.finger] = Some(x * h.contact.tip);
        }
    }
    at
}

/// The report of a dynamic run of `plan`'s program.
pub fn dynamic_report(
    plan: &super::HandPlan,
    run: &HandDynamicRun,
    opts: &HandDynamicOptions,
) -> super::report::DynamicReport {
    use super::report::MotionErrors;
    let m = &plan.motion;
    let follows = |i: usize| m.follows.get(i).copied().unwrap_or(false);
    let dt = plan.program.samples.windows(2).next().map_or(0.01, |w| w[1].t - w[0].t);
    super::report::DynamicReport {
        object_mass_kg: opts.mass_kg,
        physics_step_ms: 1000.0 * dt / opts.substeps.max(1) as f64,
        samples_run: run.poses.len(),
        dropped_at: run.dropped_at,
        slips: run.slips,
        first_slip_t: run.first_slip_t,
        max_slip_mm_s: run.max_slip_mm_s,
        lost: run.lost.clone(),
        max_force_n: run.max_force_n,
        against_plan: MotionErrors::between(&run.poses, &m.planned, &|_| true),
        against_demonstration_where_followed: MotionErrors::between(&run.poses, &m.wanted, &follows),
    }
}
