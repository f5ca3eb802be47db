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

use waldo_grasp::GraspData;

use super::fit::{fit, FitGrasp, Regulariser};
use super::gait::{
    choose_landing, holds, samples_per_s, swing_point, swing_span, Gait, GaitCause, GaitWindow, Landing, LandingQuery,
    SkippedGait, FADE_S, JOIN_S, MIN_WINDOW_SAMPLES,
};
use super::grasp::{balance_pressing, Placed};
use super::ik::{solve, IkData, IkOptions};
use super::model::{RobotHand, MAX_FINGERS};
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

/// A finger in contact at a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Held {
    /// The robot finger (index into the hand's fingers).
    pub finger: usize,
    pub contact: RollingContact,
    /// Its share of the squeeze: 1 holding, between 0 and 1 while it lifts off or lands
    /// ([`super::gait`]).
    pub press: f64,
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
    /// Per sample, the fingers in contact and their contacts.
    pub contacts: Vec<Vec<Held>>,
    pub deviation: HandDeviation,
    /// Per sample, whether the plan follows the demonstration there.
    pub follows: Vec<bool>,
    /// Per sample, one bit per robot finger (bit k for finger k) that could not reach.
    pub blocked: Vec<u32>,
    /// The gaits carried out ([`super::gait`]), and the windows that were not.
    pub gaits: Vec<Gait>,
    pub skipped: Vec<SkippedGait>,
}

impl HandMotion {
    /// The first sample at or after `from` where a finger in contact could not reach,
    /// and that finger.
    pub fn first_block(&self, from: usize) -> Option<(usize, usize)> {
        (from..self.blocked.len())
            .find(|&s| self.blocked[s] != 0)
            .map(|s| (s, self.blocked[s].trailing_zeros() as usize))
    }
}

/// The fingertip link's orientation (base frame) at the last forward kinematics.
fn tip_rotation(hand: &RobotHand, ws: &IkData, k: usize) -> Matrix3<f64> {
    *ws.data.link_poses[hand.fingers[k].link].rotation.to_rotation_matrix().matrix()
}

/// A finger in contact during the motion.
#[derive(Debug, Clone)]
struct Slot {
    finger: usize,
    c: RollingContact,
    jac: Matrix2<f64>,
    /// A fade of its share of the squeeze: from this sample, over this many, out
    /// (lifting off) or in (landing).
    fade: Option<(usize, usize, bool)>,
}

impl Slot {
    /// Whether it is letting go (its share fading out before it lifts).
    fn fading_out(&self) -> bool {
        matches!(self.fade, Some((_, _, true)))
    }

    /// Its share of the squeeze at sample `s`.
    fn press(&self, s: usize) -> f64 {
        match self.fade {
            None => 1.0,
            Some((from, len, out)) => {
                let u = ((s + 1).saturating_sub(from) as f64 / len as f64).clamp(0.0, 1.0);
                if out {
                    1.0 - u
                } else {
                    u
                }
            }
        }
    }
}

/// A finger between two contacts.
#[derive(Debug, Clone)]
struct Swing {
    window: GaitWindow,
    /// The sample it leaves its contact (its fade out done; the lift for a join).
    leave: usize,
    /// Where its swing starts (object frame) and the normal it lifts along, known when
    /// it leaves.
    start: Point3<f64>,
    start_normal: Option<Vector3<f64>>,
    from: Option<Point3<f64>>,
    landing: Landing,
    holding_epsilon: f64,
}

/// Stage 2 (module docs), with the gaits of `windows` ([`super::gait`]).
pub fn plan_motion(
    hand: &RobotHand,
    ws: &mut IkData,
    demo: &HandDemonstration,
    placed: &Placed,
    opts: &HandPlanOptions,
    windows: &[GaitWindow],
) -> HandMotion {
    let n = demo.poses.len();
    let r = hand.tip_radius;
    let g = &placed.grasp;
    let shape = &demo.shape;
    let ik = IkOptions::default();
    let roll_opts = RollOptions::default();
    let wanted = |i: usize| placed.transfer * demo.poses[i];
    let mut gdata = GraspData::new();
    let mut q = placed.q.clone();
    // The contacts at the start.
    forward_kinematics(&hand.model, &mut ws.data, &q);
    let x0 = placed.start;
    let rot0 = *x0.rotation.to_rotation_matrix().matrix();
    let mut active: Vec<Slot> = (0..g.fingers.len())
        .map(|i| Slot {
            finger: g.fingers[i],
            c: RollingContact {
                tip: g.points[i] + g.normals[i] * r,
                contact: g.points[i],
                normal: g.normals[i],
                tip_rot: rot0.transpose() * tip_rotation(hand, ws, g.fingers[i]),
            },
            jac: -Matrix2::identity(),
            fade: None,
        })
        .collect();
    let mut out = HandMotion {
        q: Vec::with_capacity(n),
        planned: Vec::with_capacity(n),
        wanted: Vec::with_capacity(n),
        contacts: Vec::with_capacity(n),
        deviation: HandDeviation::default(),
        follows: Vec::with_capacity(n),
        blocked: Vec::with_capacity(n),
        gaits: Vec::new(),
        skipped: Vec::new(),
    };
    let rate = samples_per_s(&demo.t);
    let join_len = (JOIN_S * rate).round() as usize;
    let mut pending: Vec<GaitWindow> = Vec::new();
    for w in windows {
        if w.lift >= 1 && w.land < n && w.land >= w.lift + MIN_WINDOW_SAMPLES {
            pending.push(*w);
        } else {
            out.skipped.push(SkippedGait {
                window: *w,
                reason: format!("the window is shorter than {MIN_WINDOW_SAMPLES} samples or outside the demonstration"),
            });
        }
    }
    pending.sort_by_key(|w| w.lift);
    let join_at = |w: &GaitWindow| w.lift.saturating_sub(join_len).max(1);
    // The fades: FADE_S, and no more than a quarter of the window.
    let fade_len = |w: GaitWindow| ((FADE_S * rate).round() as usize).min((w.land - w.lift) / 4).max(1);
    let mut swings: Vec<Swing> = Vec::new();
    let mut last_x = x0;
    let mut blocked_from: Vec<Option<(usize, usize)>> = vec![None; MAX_FINGERS];
    let (mut sum_mm, mut sum_rad) = (0.0, 0.0);
    let t0 = demo.t[0];
    for s in 0..n {
        let want = wanted(s);
        // Fades done: a finger that has faded out leaves its contact; one faded in holds.
        for a in active.iter_mut() {
            if matches!(a.fade, Some((from, len, false)) if s >= from + len) {
                a.fade = None;
            }
        }
        for sw in swings.iter_mut().filter(|sw| sw.leave == s && sw.window.cause != GaitCause::Join) {
            if let Some(ai) = active.iter().position(|a| a.finger == sw.window.finger) {
                let c = active.remove(ai).c;
                sw.start = c.tip;
                sw.start_normal = Some(c.normal);
                sw.from = Some(c.contact);
            }
        }
        // Landings: the finger touches its new contact (the sample before) and presses
        // on it from this sample on, its share fading in.
        let mut i = 0;
        while i < swings.len() {
            if swings[i].window.land != s {
                i += 1;
                continue;
            }
            let sw = swings.remove(i);
            let k = sw.window.finger;
            forward_kinematics(&hand.model, &mut ws.data, &q);
            let rot = *last_x.rotation.to_rotation_matrix().matrix();
            let l = sw.landing;
            active.push(Slot {
                finger: k,
                c: RollingContact {
                    tip: l.point + l.normal * r,
                    contact: l.point,
                    normal: l.normal,
                    tip_rot: rot.transpose() * tip_rotation(hand, ws, k),
                },
                jac: -Matrix2::identity(),
                fade: Some((s, fade_len(sw.window), false)),
            });
            out.gaits.push(Gait {
                finger: k,
                lift: sw.window.lift,
                leave: sw.leave,
                land: s,
                pressed: (s + fade_len(sw.window) - 1).min(n - 1),
                cause: sw.window.cause,
                from: sw.from,
                to: l.point,
                holding_epsilon: sw.holding_epsilon,
                landed_epsilon: l.epsilon,
                carries_to: l.carries_to,
            });
        }
        let swinging = |k: usize, swings: &[Swing]| swings.iter().any(|w| w.window.finger == k);
        // Joins: a free finger comes in where the grasp without a finger about to lift
        // would not hold on its own.
        for w in pending.iter().filter(|w| join_at(w) == s && w.lift >= s + 4) {
            let holding: Vec<&Slot> = active.iter().filter(|a| a.finger != w.finger && !a.fading_out()).collect();
            let pts: Vec<Point3<f64>> = holding.iter().map(|a| a.c.contact).collect();
            let nrm: Vec<Vector3<f64>> = holding.iter().map(|a| a.c.normal).collect();
            let (ok, eps) = holds(&pts, &nrm, r, opts, demo.friction, &mut gdata);
            if ok && eps > 0.0 {
                continue;
            }
            let staying: Vec<&Slot> = active.iter().filter(|a| !a.fading_out()).collect();
            let all_pts: Vec<Point3<f64>> = staying.iter().map(|a| a.c.contact).collect();
            let all_nrm: Vec<Vector3<f64>> = staying.iter().map(|a| a.c.normal).collect();
            // During the join every finger in contact holds.
            let holding_epsilon = holds(&all_pts, &all_nrm, r, opts, demo.friction, &mut gdata).1;
            let all_fingers: Vec<usize> = staying.iter().map(|a| a.finger).collect();
            let x_inv = last_x.inverse();
            let Some(lifting) = active.iter().find(|a| a.finger == w.finger && a.fade.is_none()).map(|a| a.c) else {
                continue;
            };
            let join = |j: usize| GaitWindow { finger: j, lift: s, land: w.lift, cause: GaitCause::Join };
            let mut best: Option<(usize, Landing, Point3<f64>)> = None;
            for j in 0..hand.fingers.len() {
                if active.iter().any(|a| a.finger == j) || swinging(j, &swings) {
                    continue;
                }
                forward_kinematics(&hand.model, &mut ws.data, &q);
                let tip = x_inv * hand.tip(&ws.data, j);
                let qy = LandingQuery {
                    holding: &all_fingers,
                    points: &all_pts,
                    normals: &all_nrm,
                    finger: j,
                    start: tip,
                    start_normal: None,
                    around: &[tip, lifting.contact],
                    lift: s,
                    land: w.lift,
                    wanted: &wanted,
                    n,
                    q: &q,
                    without: Some(w.finger),
                    include_around: true,
                };
                let Some(l) = choose_landing(hand, ws, shape, demo.friction, opts, &qy, &mut gdata) else {
                    continue;
                };
                // Only a join that makes the lift possible: the lifting finger must find
                // a landing with the joined finger holding (as things are now).
                let (mut hf, mut hp, mut hn) = (Vec::new(), Vec::new(), Vec::new());
                for a in active.iter().filter(|a| a.finger != w.finger && !a.fading_out()) {
                    hf.push(a.finger);
                    hp.push(a.c.contact);
                    hn.push(a.c.normal);
                }
                hf.push(j);
                hp.push(l.point);
                hn.push(l.normal);
                let leave = w.lift + fade_len(*w);
                let lift_q = LandingQuery {
                    holding: &hf,
                    points: &hp,
                    normals: &hn,
                    finger: w.finger,
                    start: lifting.tip,
                    start_normal: Some(lifting.normal),
                    around: &[lifting.contact],
                    lift: leave,
                    land: w.land,
                    wanted: &wanted,
                    n,
                    q: &q,
                    without: None,
                    include_around: false,
                };
                if choose_landing(hand, ws, shape, demo.friction, opts, &lift_q, &mut gdata).is_none() {
                    continue;
                }
                if best.as_ref().map_or(true, |b| l.epsilon_without > b.1.epsilon_without) {
                    best = Some((j, l, tip));
                }
            }
            if let Some((j, landing, tip)) = best {
                swings.push(Swing {
                    window: join(j),
                    leave: s,
                    start: tip,
                    start_normal: None,
                    from: None,
                    landing,
                    holding_epsilon,
                });
            }
        }
        // Lifts: the finger's share fades out and it leaves its contact, if the others
        // hold and a landing is found.
        let due: Vec<GaitWindow> = pending.iter().copied().filter(|w| w.lift == s).collect();
        for w in due {
            let skip = |reason: &str, out: &mut HandMotion| {
                out.skipped.push(SkippedGait { window: w, reason: reason.into() });
            };
            let Some(ai) = active.iter().position(|a| a.finger == w.finger && a.fade.is_none()) else {
                skip("the finger is not holding the object then", &mut out);
                continue;
            };
            let holding: Vec<&Slot> = active.iter().filter(|a| a.finger != w.finger && !a.fading_out()).collect();
            let pts: Vec<Point3<f64>> = holding.iter().map(|a| a.c.contact).collect();
            let nrm: Vec<Vector3<f64>> = holding.iter().map(|a| a.c.normal).collect();
            let fingers: Vec<usize> = holding.iter().map(|a| a.finger).collect();
            let (ok, eps) = holds(&pts, &nrm, r, opts, demo.friction, &mut gdata);
            if !ok {
                skip("the other fingers' springs cannot hold the object on their own", &mut out);
                continue;
            }
            if eps <= 0.0 && w.cause == GaitCause::Limit {
                skip("the other fingers are not in force closure on their own", &mut out);
                continue;
            }
            let c = active[ai].c;
            let leave = s + fade_len(w);
            let qy = LandingQuery {
                holding: &fingers,
                points: &pts,
                normals: &nrm,
                finger: w.finger,
                start: c.tip,
                start_normal: Some(c.normal),
                around: &[c.contact],
                lift: leave,
                land: w.land,
                wanted: &wanted,
                n,
                q: &q,
                without: None,
                include_around: false,
            };
            let Some(landing) = choose_landing(hand, ws, shape, demo.friction, opts, &qy, &mut gdata) else {
                skip("no landing near the contact holds, is reached and is clear of the other fingertips", &mut out);
                continue;
            };
            active[ai].fade = Some((s, fade_len(w), true));
            swings.push(Swing {
                window: w,
                leave,
                start: c.tip,
                start_normal: None,
                from: None,
                landing,
                holding_epsilon: eps,
            });
        }
        let fingers: Vec<usize> = active.iter().map(|a| a.finger).collect();
        let m = active.len();
        let mut x = want;
        let reference: Vec<RollingContact> = active.iter().map(|a| a.c).collect();
        let press: Vec<f64> = active.iter().map(|a| a.press(s)).collect();
        let press = Some(press.as_slice());
        let q_prev = q.clone();
        // Can every finger reach its commanded point at the wanted pose (contacts as
        // they were)? If not, the nearest feasible pose.
        let commanded = commanded_pressing(&reference, press, opts.squeeze_mm);
        let mut blocked = vec![false; m];
        for i in 0..m {
            let o = solve(hand, ws, fingers[i], &(x * commanded[i]), &mut q, &ik);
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
            fit(hand, ws, &FitGrasp { fingers: &fingers, commanded: &commanded }, &reg, &mut x, &mut q, 100);
            for i in 0..m {
                solve(hand, ws, fingers[i], &(x * commanded[i]), &mut q, &ik);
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
                    let current: Vec<RollingContact> = active.iter().map(|a| a.c).collect();
                    let commanded = commanded_pressing(&current, press, opts.squeeze_mm);
                    let mut moved: f64 = 0.0;
                    for i in 0..m {
                        let k = fingers[i];
                        let c = active[i].c;
                        solve(hand, ws, k, &(x * commanded[i]), &mut q, &ik);
                        let orient = rot_t.transpose() * tip_rotation(hand, ws, k);
                        let rf = &reference[i];
                        let rref =
                            RollReference { tip: rf.tip, contact: rf.contact, normal: rf.normal, tip_rot: rf.tip_rot };
                        let Some(o) =
                            roll_contact(shape, r, &rref, Vector2::zeros(), &mut active[i].jac, &roll_opts, |_| {
                                Some(orient)
                            })
                        else {
                            continue;
                        };
                        moved = moved.max((o.tip - c.tip).norm());
                        active[i].c =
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
                let current: Vec<RollingContact> = active.iter().map(|a| a.c).collect();
                let commanded = commanded_pressing(&current, press, opts.squeeze_mm);
                let mut miss: f64 = 0.0;
                for i in 0..m {
                    let k = fingers[i];
                    let o = solve(hand, ws, k, &(x * commanded[i]), &mut q, &ik);
                    if o.error_mm > opts.follow_tolerance_mm {
                        blocked[i] = true;
                    }
                    miss = miss.max(if o.converged { 0.0 } else { o.error_mm });
                    active[i].c.tip_rot = rot_t.transpose() * tip_rotation(hand, ws, k);
                }
                if miss <= opts.follow_tolerance_mm || attempt == REFITS {
                    out.deviation.max_tip_miss_mm = out.deviation.max_tip_miss_mm.max(miss);
                    break;
                }
                follows = false;
                fit(hand, ws, &FitGrasp { fingers: &fingers, commanded: &commanded }, &reg, &mut x, &mut q, 100);
            }
        }
        // The swinging fingers, over the object where it now is.
        for sw in swings.iter().filter(|sw| s >= sw.leave) {
            let tau = ((s - sw.leave) as f64 / swing_span(sw.leave, sw.window.land)).min(1.0);
            let l = &sw.landing;
            let p = swing_point(shape, r, &sw.start, sw.start_normal.as_ref(), &l.point, &l.normal, tau);
            solve(hand, ws, sw.window.finger, &(x * p), &mut q, &ik);
        }
        let mut bits = 0u32;
        for i in 0..m {
            if blocked[i] {
                let e = blocked_from[fingers[i]].get_or_insert((s, 0));
                e.1 += 1;
                bits |= 1 << fingers[i];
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
        out.contacts.push(active.iter().map(|a| Held { finger: a.finger, contact: a.c, press: a.press(s) }).collect());
        out.follows.push(follows);
        out.blocked.push(bits);
        last_x = x;
    }
    out.deviation.rms_mm = (sum_mm / n as f64).sqrt();
    out.deviation.rms_rad = (sum_rad / n as f64).sqrt();
    for (k, b) in blocked_from.iter().enumerate() {
        if let Some((from, count)) = b {
            out.deviation.fingers.push(FingerDeviation {
                finger: hand.fingers[k].name.clone(),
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
    commanded_pressing(contacts, None, squeeze_mm)
}

/// [`commanded_of`] with each finger pressing by its share ([`balance_pressing`]).
pub fn commanded_pressing(contacts: &[RollingContact], press: Option<&[f64]>, squeeze_mm: f64) -> Vec<Point3<f64>> {
    let tips: Vec<Point3<f64>> = contacts.iter().map(|c| c.tip).collect();
    let normals: Vec<Vector3<f64>> = contacts.iter().map(|c| c.normal).collect();
    let b = balance_pressing(&tips, &normals, squeeze_mm, press);
    tips.iter().zip(&b.offsets).map(|(t, d)| t + d).collect()
}

/// The largest distance of the fingertips in contact from their commanded points over a
/// motion (mm).
pub fn max_reach_error(hand: &RobotHand, ws: &mut IkData, motion: &HandMotion, squeeze_mm: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for ((q, x), held) in motion.q.iter().zip(&motion.planned).zip(&motion.contacts) {
        forward_kinematics(&hand.model, &mut ws.data, q);
        let contacts: Vec<RollingContact> = held.iter().map(|h| h.contact).collect();
        let press: Vec<f64> = held.iter().map(|h| h.press).collect();
        for (h, c) in held.iter().zip(commanded_pressing(&contacts, Some(&press), squeeze_mm)) {
            worst = worst.max((hand.tip(&ws.data, h.finger) - x * c).norm());
        }
    }
    worst
}

/// A resting finger's posture must clear the others by this much more than its current
/// one to replace it (mm).
const REST_BETTER_MM: f64 = 1.0;

/// The fingers that neither grasp nor gait (`resting`) moved to where they keep clearest
/// of the other fingertips and of the object over the planned motion: each is tried with
/// its coordinates at the middle of their ranges (where placement leaves it), at their
/// lower and upper limits and at the quarter points, and scored by the nearest it comes
/// to another fingertip (beyond touching, 2r) or to the object (beyond 2r, where the
/// object model would take it into contact); the middle is kept unless another posture
/// scores [`REST_BETTER_MM`] more. A resting finger's joints stay fixed over the motion,
/// so the grasp, the object's motion and the events are unchanged. Returns the nearest
/// each resting finger then comes (mm).
pub fn rest_clear(
    hand: &RobotHand,
    ws: &mut IkData,
    shape: &dyn Surface,
    motion: &mut HandMotion,
    resting: &[usize],
) -> Vec<f64> {
    let r = hand.tip_radius;
    let n = motion.q.len();
    if n == 0 || resting.is_empty() {
        return Vec::new();
    }
    // The other fingertips at every sample (the resting ones move only with their own
    // coordinates, which no other finger's tip depends on).
    let others: Vec<usize> = (0..hand.fingers.len()).filter(|k| !resting.contains(k)).collect();
    let mut tips: Vec<Vec<Point3<f64>>> = Vec::with_capacity(n);
    for q in &motion.q {
        forward_kinematics(&hand.model, &mut ws.data, q);
        tips.push(others.iter().map(|&k| hand.tip(&ws.data, k)).collect());
    }
    let mut out = Vec::with_capacity(resting.len());
    for &k in resting {
        let coords = hand.fingers[k].coords.clone();
        let score = |values: &[f64], ws: &mut IkData| {
            let mut q = motion.q[0].clone();
            for (c, v) in coords.iter().zip(values) {
                q[*c] = *v;
            }
            forward_kinematics(&hand.model, &mut ws.data, &q);
            let tip = hand.tip(&ws.data, k);
            let mut nearest = f64::INFINITY;
            for s in 0..n {
                for o in &tips[s] {
                    nearest = nearest.min((tip - o).norm() - 2.0 * r);
                }
                nearest = nearest.min(shape.sdf(&(motion.planned[s].inverse() * tip)) - 2.0 * r);
            }
            nearest
        };
        let at = |u: f64| -> Vec<f64> {
            coords
                .iter()
                .map(|&c| {
                    let [lo, hi] = hand.limits[c];
                    if lo.is_finite() && hi.is_finite() {
                        lo + (hi - lo) * u
                    } else {
                        motion.q[0][c]
                    }
                })
                .collect()
        };
        let current: Vec<f64> = coords.iter().map(|&c| motion.q[0][c]).collect();
        let mut best = (score(&current, ws), current);
        for u in [0.0, 0.25, 0.75, 1.0] {
            let values = at(u);
            let s = score(&values, ws);
            if s > best.0 + REST_BETTER_MM {
                best = (s, values);
            }
        }
        for q in &mut motion.q {
            for (c, v) in coords.iter().zip(&best.1) {
                q[*c] = *v;
            }
        }
        out.push(best.0);
    }
    out
}
