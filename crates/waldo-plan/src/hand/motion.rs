//! Stage 2: the demonstrated object motion → joint trajectories for every grasping
//! finger, the fingertips rolling on the object.
//!
//! Per sample, the object's wanted pose is the tracked pose carried into the robot's
//! frame ([`super::grasp::Placed::transfer`]). Each grasping finger's fingertip sphere
//! rolls on the object (Sec. 6.3.4, the tracker's own `roll_contact`): the finger
//! stands where it is commanded (the pad takes up the squeeze), so its fingertip
//! orientation is that of its joints, and the rolled contact moves the commanded
//! point, which moves the joints. This fixed point is iterated (rolling with the
//! fingertip orientation of the last IK, then the IK of the rolled contact, each
//! finger's IK warm-started from the previous sample's joints) until no fingertip
//! centre moves by more than 1e-7 mm (at most [`ROLL_ITERATIONS`] passes; the samples
//! that end unconverged are counted); the springs are re-balanced for the rolled
//! contacts on every pass. The execution replays the very same model. Where the rolled
//! contacts take a finger out of reach, the pose is re-fitted as below and rolled again.
//!
//! Where a finger cannot follow (its IK misses the commanded point by more than
//! [`HandPlanOptions::follow_tolerance_mm`](super::HandPlanOptions) at its limits), the
//! object pose is the nearest feasible one ([`super::fit`] with the pose regulariser:
//! the fingers reach, the object as near the wanted pose as the ranges allow, position
//! in mm and rotation as arc length at the bounding radius, weighted by the priority
//! weights), and the deviation is recorded: which finger, from which sample, how far.

use nalgebra::{Isometry3, Matrix2, Matrix3, Point3, Vector2, Vector3};
use waldo_robot::forward_kinematics;
use waldo_scene::Surface;
use waldo_track::roll::{roll_contact, RollOptions, RollReference};

use super::fit::{fit, FitGrasp, Regulariser};
use super::grasp::{balance, Placed};
use super::ik::{solve, IkData, IkOptions};
use super::model::RobotHand;
use super::{HandDemonstration, HandPlanOptions};

/// How many times a sample's pose is re-fitted when the rolled contacts take a finger
/// out of reach.
pub const REFITS: usize = 3;

/// The most passes of a sample's rolling fixed point.
pub const ROLL_ITERATIONS: usize = 40;

/// One grasping finger's contact, in the object frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollingContact {
    pub tip: Point3<f64>,
    pub contact: Point3<f64>,
    /// Outward normal.
    pub normal: Vector3<f64>,
    /// The fingertip link's orientation in the object frame.
    pub tip_rot: Matrix3<f64>,
}

/// Where a finger could not follow the demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct FingerDeviation {
    /// The finger (its fingertip link).
    pub finger: String,
    /// The first sample (and its time from the program's start, s) where it could not.
    pub from_sample: usize,
    pub from_t: f64,
    /// Samples where it could not.
    pub samples: usize,
}

/// How the planned object motion leaves the demonstrated one.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HandDeviation {
    /// Samples whose planned pose is not the demonstrated one.
    pub samples_deviating: usize,
    pub first_t: Option<f64>,
    /// Over every sample: RMS and largest position (mm) and rotation (rad) deviation.
    pub rms_mm: f64,
    pub rms_rad: f64,
    pub max_mm: f64,
    pub max_rad: f64,
    pub fingers: Vec<FingerDeviation>,
    /// The largest fingertip miss left where even the nearest feasible pose could not be
    /// reached exactly (mm; 0 when every finger reached).
    pub max_tip_miss_mm: f64,
    /// Samples whose rolling fixed point had not converged (to 1e-7 mm) after
    /// [`ROLL_ITERATIONS`] passes.
    pub unconverged_rolls: usize,
}

/// The planned motion.
#[derive(Debug, Clone)]
pub struct HandMotion {
    /// The configuration per sample.
    pub q: Vec<Vec<f64>>,
    /// The object pose the program holds it at, and the demonstrated one (robot frame).
    pub planned: Vec<Isometry3<f64>>,
    pub wanted: Vec<Isometry3<f64>>,
    /// Contacts per sample (one per grasping finger).
    pub contacts: Vec<Vec<RollingContact>>,
    pub deviation: HandDeviation,
    /// Per sample, whether the plan follows the demonstration there.
    pub follows: Vec<bool>,
}

/// The fingertip link's orientation (base frame) at the last forward kinematics.
fn tip_rotation(hand: &RobotHand, ws: &IkData, k: usize) -> Matrix3<f64> {
    *ws.data.link_poses[hand.fingers[k].link].rotation.to_rotation_matrix().matrix()
}

/// Stage 2 (module docs).
pub fn plan_motion(
    hand: &RobotHand,
    ws: &mut IkData,
    demo: &HandDemonstration,
    placed: &Placed,
    opts: &HandPlanOptions,
) -> HandMotion {
    let n = demo.poses.len();
    let r = hand.tip_radius;
    let g = &placed.grasp;
    let m = g.fingers.len();
    let shape = &demo.shape;
    let ik = IkOptions::default();
    let roll_opts = RollOptions::default();
    let mut q = placed.q.clone();
    // The contacts at the start.
    forward_kinematics(&hand.model, &mut ws.data, &q);
    let x0 = placed.start;
    let rot0 = *x0.rotation.to_rotation_matrix().matrix();
    let mut contacts: Vec<RollingContact> = (0..m)
        .map(|i| RollingContact {
            tip: g.points[i] + g.normals[i] * r,
            contact: g.points[i],
            normal: g.normals[i],
            tip_rot: rot0.transpose() * tip_rotation(hand, ws, g.fingers[i]),
        })
        .collect();
    let mut out = HandMotion {
        q: Vec::with_capacity(n),
        planned: Vec::with_capacity(n),
        wanted: Vec::with_capacity(n),
        contacts: Vec::with_capacity(n),
        deviation: HandDeviation::default(),
        follows: Vec::with_capacity(n),
    };
    let mut jacs = vec![-Matrix2::identity(); m];
    let mut last_x = x0;
    let mut blocked_from: Vec<Option<(usize, usize)>> = vec![None; m];
    let (mut sum_mm, mut sum_rad) = (0.0, 0.0);
    let t0 = demo.t[0];
    for s in 0..n {
        let want = placed.transfer * demo.poses[s];
        let mut x = want;
        let reference = contacts.clone();
        let q_prev = q.clone();
        // Can every finger reach its commanded point at the wanted pose (contacts as
        // they were)? If not, the nearest feasible pose.
        let commanded = commanded_of(&contacts, opts.squeeze_mm);
        let mut blocked = vec![false; m];
        for i in 0..m {
            let o = solve(hand, ws, g.fingers[i], &(x * commanded[i]), &mut q, &ik);
            blocked[i] = o.error_mm > opts.follow_tolerance_mm;
        }
        let mut follows = !blocked.iter().any(|b| *b);
        let reg = Regulariser::Pose {
            want,
            w_mm: opts.priority_mm,
            w_rot: opts.priority_rot,
            radius: shape.bounding_radius(),
        };
        if !follows {
            q.copy_from_slice(&q_prev);
            x = last_x;
            fit(hand, ws, &FitGrasp { fingers: &g.fingers, commanded: &commanded }, &reg, &mut x, &mut q, 100);
            for i in 0..m {
                solve(hand, ws, g.fingers[i], &(x * commanded[i]), &mut q, &ik);
            }
        }
        // The rolling fixed point at pose x (sample 0 is the placement itself); where
        // the rolled contacts take a finger out of reach, the nearest feasible pose for
        // them and the rolling again, up to REFITS times.
        if s > 0 {
            for attempt in 0..=REFITS {
                let rot_t = *x.rotation.to_rotation_matrix().matrix();
                let mut converged = false;
                for _pass in 0..ROLL_ITERATIONS {
                    let commanded = commanded_of(&contacts, opts.squeeze_mm);
                    let mut moved: f64 = 0.0;
                    for i in 0..m {
                        let k = g.fingers[i];
                        let c = contacts[i];
                        solve(hand, ws, k, &(x * commanded[i]), &mut q, &ik);
                        let orient = rot_t.transpose() * tip_rotation(hand, ws, k);
                        let rf = &reference[i];
                        let rref =
                            RollReference { tip: rf.tip, contact: rf.contact, normal: rf.normal, tip_rot: rf.tip_rot };
                        let Some(o) =
                            roll_contact(shape, r, &rref, Vector2::zeros(), &mut jacs[i], &roll_opts, |_| Some(orient))
                        else {
                            continue;
                        };
                        moved = moved.max((o.tip - c.tip).norm());
                        contacts[i] =
                            RollingContact { tip: o.tip, contact: o.contact, normal: o.normal, tip_rot: o.tip_rot };
                    }
                    if moved < 1e-7 {
                        converged = true;
                        break;
                    }
                }
                if !converged && attempt == 0 {
                    out.deviation.unconverged_rolls += 1;
                }
                // The final joints for the final contacts, and the fingertip frames.
                let commanded = commanded_of(&contacts, opts.squeeze_mm);
                let mut miss: f64 = 0.0;
                for i in 0..m {
                    let k = g.fingers[i];
                    let o = solve(hand, ws, k, &(x * commanded[i]), &mut q, &ik);
                    if o.error_mm > opts.follow_tolerance_mm {
                        blocked[i] = true;
                    }
                    miss = miss.max(if o.converged { 0.0 } else { o.error_mm });
                    contacts[i].tip_rot = rot_t.transpose() * tip_rotation(hand, ws, k);
                }
                if miss <= opts.follow_tolerance_mm || attempt == REFITS {
                    out.deviation.max_tip_miss_mm = out.deviation.max_tip_miss_mm.max(miss);
                    break;
                }
                follows = false;
                fit(hand, ws, &FitGrasp { fingers: &g.fingers, commanded: &commanded }, &reg, &mut x, &mut q, 100);
            }
        }
        for i in 0..m {
            if blocked[i] {
                let e = blocked_from[i].get_or_insert((s, 0));
                e.1 += 1;
            }
        }
        let dmm = (x.translation.vector - want.translation.vector).norm();
        let drad = x.rotation.angle_to(&want.rotation);
        if dmm > 1e-6 || drad > 1e-8 {
            out.deviation.samples_deviating += 1;
            out.deviation.first_t.get_or_insert(demo.t[s] - t0);
        }
        sum_mm += dmm * dmm;
        sum_rad += drad * drad;
        out.deviation.max_mm = out.deviation.max_mm.max(dmm);
        out.deviation.max_rad = out.deviation.max_rad.max(drad);
        out.q.push(q.clone());
        out.planned.push(x);
        out.wanted.push(want);
        out.contacts.push(contacts.clone());
        out.follows.push(follows);
        last_x = x;
    }
    out.deviation.rms_mm = (sum_mm / n as f64).sqrt();
    out.deviation.rms_rad = (sum_rad / n as f64).sqrt();
    for (i, b) in blocked_from.iter().enumerate() {
        if let Some((from, count)) = b {
            out.deviation.fingers.push(FingerDeviation {
                finger: hand.fingers[g.fingers[i]].name.clone(),
                from_sample: *from,
                from_t: demo.t[*from] - t0,
                samples: *count,
            });
        }
    }
    out
}

/// The commanded points (object frame) of rolled contacts: each fingertip centre moved
/// by its balanced spring displacement ([`balance`]).
pub fn commanded_of(contacts: &[RollingContact], squeeze_mm: f64) -> Vec<Point3<f64>> {
    let tips: Vec<Point3<f64>> = contacts.iter().map(|c| c.tip).collect();
    let normals: Vec<Vector3<f64>> = contacts.iter().map(|c| c.normal).collect();
    let b = balance(&tips, &normals, squeeze_mm);
    tips.iter().zip(&b.offsets).map(|(t, d)| t + d).collect()
}

/// The largest distance of the fingertips from their commanded points over a motion
/// (mm).
pub fn max_reach_error(
    hand: &RobotHand,
    ws: &mut IkData,
    motion: &HandMotion,
    placed: &Placed,
    squeeze_mm: f64,
) -> f64 {
    let mut worst: f64 = 0.0;
    for ((q, x), cs) in motion.q.iter().zip(&motion.planned).zip(&motion.contacts) {
        forward_kinematics(&hand.model, &mut ws.data, q);
        for (i, c) in commanded_of(cs, squeeze_mm).iter().enumerate() {
            worst = worst.max((hand.tip(&ws.data, placed.grasp.fingers[i]) - x * c).norm());
        }
    }
    worst
}
