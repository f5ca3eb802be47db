//! Finger gaiting (Sec. 7.2.1, "change the grasp configuration"): a grasping finger
//! lifts off the object, swings over it and lands on a new contact while the others
//! hold it, so that the demonstrated motion can go on past a finger's workspace edge,
//! or as the person's own regrasp did.
//!
//! A gait is asked for by a [`GaitWindow`]: which robot finger, the sample where it
//! lifts and the sample where it presses again, and why:
//!
//! - [`GaitCause::Demonstrated`]: every human digit the robot finger stands for (its
//!   virtual finger) leaves the object in the tracked demonstration and comes back; the
//!   robot finger lifts and lands over the same samples ([`demonstrated_windows`]);
//! - [`GaitCause::Limit`]: the motion planned without it stops a finger at a joint
//!   limit; the finger lifts [`LIMIT_LEAD_S`] + [`LIMIT_GAIT_S`] before, and lands
//!   [`LIMIT_LEAD_S`] before, where it can carry the motion further
//!   ([`super::plan_hand`] plans again with the window added).
//!
//! The motion ([`super::motion`]) carries the window out at its lift sample:
//!
//! 1. **The holding grasp**: the grasping fingers without the one that lifts must hold
//!    the object on their own, in force closure (Ferrari–Canny ε > 0) with balanced
//!    springs ([`holds`]). When they do not and a robot finger is free, that finger
//!    first joins the grasp ([`JOIN_S`] before the lift, a swing from where it is to a
//!    contact chosen so that the grasp without the lifting finger holds, best ε; its
//!    candidates spread around the surface point nearest its fingertip and around the
//!    lifting finger's contact), so that force closure is kept at every sample. A window whose holding grasp would
//!    not be in force closure is still carried out when demonstrated (the person did
//!    it; the report's minimum ε says so), not when asked for by a limit.
//! 2. **The new contact** ([`choose_landing`]): candidates on the surface around the
//!    finger's contact ([`LANDING_SHIFTS`] × the bounding radius in eight tangent
//!    directions; the contact itself is not one), each kept when the grasp it makes holds ([`holds`]), the finger
//!    reaches along its swing, its fingertip passes and lands clear of the holding
//!    fingertips ([`clear_of`]), and every finger of the grasp it makes reaches at the
//!    landing, and scored as the grasp's choice
//!    scores (how far it carries the demonstrated motion with fixed contacts, then ε).
//! 3. **The fades**: from the lift sample the finger's share of the squeeze fades to 0
//!    over [`FADE_S`] ([`super::grasp::balance_pressing`]: the springs stay balanced at
//!    every share, the others taking the load over), and after the landing it fades in
//!    again over as long.
//! 4. **The swing** ([`swing_point`], object frame): lift along the normal to
//!    [`clearance`] above the touching position (beyond the object model's release
//!    distance of 2r), move over the object at that clearance (turning about its
//!    origin, pushed out where the surface comes nearer), come down along the new
//!    normal to touch; the next sample presses with the re-balanced springs. Each phase
//!    is a smoothstep in time, a quarter, a half and a quarter of the swing (from the
//!    sample it leaves to the one before its landing). A window must span at least
//!    [`MIN_WINDOW_SAMPLES`].

use nalgebra::{Isometry3, Point3, Unit, Vector3};
use waldo_grasp::GraspData;
use waldo_scene::{tangent_basis, Shape, Surface};

use super::fit::FitGrasp;
use super::grasp::{balance, epsilon_of, VirtualFinger, MAX_FRICTION_SHARE, MIN_DEPTH_FRACTION, TIP_GAP_MM};
use super::ik::{solve, IkData, IkOptions};
use super::model::RobotHand;
use super::{HandDemonstration, HandPlanOptions};

/// Why a finger gaits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GaitCause {
    /// The person's own fingers lifted and came back there.
    Demonstrated,
    /// A joint limit would have stopped the finger.
    Limit,
    /// A free finger joins the grasp so that the others hold while one lifts.
    Join,
}

/// A gait asked for: robot finger `finger` leaves its contact at sample `lift` and
/// presses on its new contact at sample `land`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaitWindow {
    pub finger: usize,
    pub lift: usize,
    pub land: usize,
    pub cause: GaitCause,
}

/// A gait carried out.
#[derive(Debug, Clone, PartialEq)]
pub struct Gait {
    pub finger: usize,
    /// The sample its share starts to fade out, the one it leaves the contact (its share
    /// 0 the sample before), the one it presses on its new contact, and the one its
    /// share is whole again.
    pub lift: usize,
    pub leave: usize,
    pub land: usize,
    pub pressed: usize,
    pub cause: GaitCause,
    /// The contact it left (object frame; `None` for a finger joining from free space)
    /// and the one it landed on.
    pub from: Option<Point3<f64>>,
    pub to: Point3<f64>,
    /// ε of the fingers that held the object during the swing (0 when not in force
    /// closure) and of the grasp after the landing.
    pub holding_epsilon: f64,
    pub landed_epsilon: f64,
    /// The sample the grasp after landing carries the motion to (contacts fixed).
    pub carries_to: usize,
}

/// A window not carried out, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct SkippedGait {
    pub window: GaitWindow,
    pub reason: String,
}

/// How long a limit's gait takes, and how long before the limit it lands (s).
pub const LIMIT_GAIT_S: f64 = 1.0;
pub const LIMIT_LEAD_S: f64 = 0.2;
/// How long a finger's share of the squeeze takes to fade out before it lifts off, and
/// to fade in after it lands (s; at most a quarter of the window): the others take its
/// load over continuously, and the object model sees no jump.
pub const FADE_S: f64 = 0.2;
/// How long a free finger's join takes before the lift it makes possible (s).
pub const JOIN_S: f64 = 0.5;
/// The demonstrated windows shorter than this are the tracker's flicker, not a regrasp.
pub const MIN_DEMONSTRATED_S: f64 = 0.1;
/// The fewest samples a gait's window may span (from its lift to its landing), so that
/// its fades and its swing (lift, passage, descent) each have samples of their own.
pub const MIN_WINDOW_SAMPLES: usize = 12;
/// Candidate landings: shifts along the surface, fractions of the bounding radius.
pub const LANDING_SHIFTS: [f64; 3] = [0.2, 0.4, 0.6];
/// The most limit-driven gaits one plan makes.
pub const MAX_LIMIT_GAITS: usize = 4;

/// How far inside the touching position a swing ends (mm): the object model takes the
/// finger into contact there, at the landing point itself (its commanded point's
/// projection), one sample before it presses.
pub const TOUCH_MM: f64 = 0.01;

/// How far above the touching position a swinging fingertip centre passes (mm): the
/// fingertip radius and 3 mm more, so that the commanded tip is beyond 2r from the
/// surface, where the object model releases it.
pub fn clearance(r: f64) -> f64 {
    r + 3.0
}

/// Samples of a swing checked against the holding fingertips.
const SWING_CHECKS: usize = 32;

/// Whether the swing from `start` to touch `to` keeps the swinging fingertip clear of the
/// holding fingertip centres `others` (object frame): every centre at least
/// 2r + [`TIP_GAP_MM`] from it along the swing and at the landing, or, for one already
/// nearer at the start, never nearer than there.
#[allow(clippy::too_many_arguments)]
pub fn clear_of(
    shape: &Shape,
    r: f64,
    start: &Point3<f64>,
    start_normal: Option<&Vector3<f64>>,
    to: &Point3<f64>,
    to_normal: &Vector3<f64>,
    others: &[Point3<f64>],
) -> bool {
    let apart = 2.0 * r + TIP_GAP_MM;
    let at = |tau: f64| swing_point(shape, r, start, start_normal, to, to_normal, tau);
    let first = at(0.0);
    let landed = to + to_normal * r;
    others.iter().all(|o| {
        let floor = apart.min((first - o).norm() - 1e-9);
        (landed - o).norm() >= apart
            && (1..=SWING_CHECKS).all(|k| (at(k as f64 / SWING_CHECKS as f64) - o).norm() >= floor)
    })
}

/// The samples per second of a demonstration, from its median step.
pub fn samples_per_s(t: &[f64]) -> f64 {
    let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    if dt.is_empty() {
        return 100.0;
    }
    dt.sort_by(f64::total_cmp);
    1.0 / dt[dt.len() / 2]
}

/// The demonstration's own regrasps: for each robot finger of the grasp, the spans where
/// every human digit it stands for is off the object and touches again later.
pub fn demonstrated_windows(
    demo: &HandDemonstration,
    grasp_fingers: &[usize],
    vf: &[VirtualFinger],
) -> Vec<GaitWindow> {
    let n = demo.touching.len();
    let mut out = Vec::new();
    if n < 3 {
        return out;
    }
    let min_len = (MIN_DEMONSTRATED_S * samples_per_s(&demo.t)).ceil() as usize;
    for v in vf.iter().filter(|v| grasp_fingers.contains(&v.robot)) {
        let off = |s: usize| v.human.iter().all(|&d| !demo.touching[s][d]);
        let mut s = 1;
        while s < n {
            if !off(s) {
                s += 1;
                continue;
            }
            let a = s;
            while s < n && off(s) {
                s += 1;
            }
            if s < n && s - a >= min_len {
                out.push(GaitWindow { finger: v.robot, lift: a, land: s, cause: GaitCause::Demonstrated });
            }
        }
    }
    out.sort_by_key(|w| w.lift);
    out
}

/// The samples from a swing's lift to its τ = 1, the sample before its landing.
pub fn swing_span(lift: usize, land: usize) -> f64 {
    (land.saturating_sub(lift + 1)).max(1) as f64
}

fn smoothstep(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
}

/// The swinging fingertip centre at τ ∈ [0, 1] of its window (object frame): from `start`
/// (the touching fingertip centre over `start_normal`, or a free fingertip when `None`)
/// to touch `to` (outward normal `to_normal`, [`TOUCH_MM`] deep), passing [`clearance`]
/// above the surface. τ = 1 is the sample before the landing.
pub fn swing_point(
    shape: &Shape,
    r: f64,
    start: &Point3<f64>,
    start_normal: Option<&Vector3<f64>>,
    to: &Point3<f64>,
    to_normal: &Vector3<f64>,
    tau: f64,
) -> Point3<f64> {
    let h = clearance(r);
    let lifted = start_normal.map_or(*start, |n| start + n * h);
    let touch = to + to_normal * (r - TOUCH_MM);
    let above = to + to_normal * (r + h);
    if tau < 0.25 {
        return start + (lifted - start) * smoothstep(tau / 0.25);
    }
    if tau > 0.75 {
        return above + (touch - above) * smoothstep((tau - 0.75) / 0.25);
    }
    // Around the object's origin: the direction turned and the distance changed
    // evenly, then pushed out to the clearance where the shape comes nearer.
    let u = smoothstep((tau - 0.25) / 0.5);
    let (a, b) = (lifted.coords, above.coords);
    let p = match (Unit::try_new(a, 1e-9), Unit::try_new(b, 1e-9)) {
        (Some(da), Some(db)) => match da.try_slerp(&db, u, 1e-9) {
            Some(d) => Point3::from(d.into_inner() * (a.norm() + (b.norm() - a.norm()) * u)),
            None => lifted + (above - lifted) * u,
        },
        _ => lifted + (above - lifted) * u,
    };
    let sp = shape.closest(&p);
    if sp.distance < r + h {
        sp.point + sp.normal * (r + h)
    } else {
        p
    }
}

/// Whether fingertips touching `points` (outward `normals`) hold the object: balanced
/// springs each pressing with at least [`MIN_DEPTH_FRACTION`] of the squeeze within
/// [`MAX_FRICTION_SHARE`] of μ; and their ε (0 when not in force closure).
pub fn holds(
    points: &[Point3<f64>],
    normals: &[Vector3<f64>],
    r: f64,
    opts: &HandPlanOptions,
    friction: f64,
    gdata: &mut GraspData,
) -> (bool, f64) {
    if points.len() < 2 {
        return (false, 0.0);
    }
    let tips: Vec<Point3<f64>> = points.iter().zip(normals).map(|(p, n)| p + n * r).collect();
    let b = balance(&tips, normals, opts.squeeze_mm);
    let balanced = b.depths.iter().all(|d| *d >= MIN_DEPTH_FRACTION * opts.squeeze_mm)
        && b.friction_ratio <= MAX_FRICTION_SHARE * friction;
    (balanced, epsilon_of(points, normals, friction, gdata))
}

/// The last sample (exclusive) to which fingers `g` holding their commanded points carry
/// the demonstrated motion over `samples` (from its start, with configuration `q0`
/// there; `wanted` gives the object's pose per sample): every
/// [`super::grasp::CARRY_STRIDE`]th sample and the last, exact IK.
pub fn carry_from(
    hand: &RobotHand,
    ws: &mut IkData,
    wanted: &dyn Fn(usize) -> Isometry3<f64>,
    samples: std::ops::Range<usize>,
    g: &FitGrasp,
    q0: &[f64],
    tolerance_mm: f64,
) -> usize {
    let (from, n) = (samples.start, samples.end);
    let mut q = q0.to_vec();
    let ik = IkOptions { tolerance_mm, ..IkOptions::default() };
    let mut i = from;
    let mut last_ok = from;
    while i < n {
        let x = wanted(i);
        for (&k, c) in g.fingers.iter().zip(g.commanded) {
            if !solve(hand, ws, k, &(x * c), &mut q, &ik).converged {
                return last_ok;
            }
        }
        last_ok = i + 1;
        if i + 1 == n {
            break;
        }
        i = (i + super::grasp::CARRY_STRIDE).min(n - 1);
    }
    n
}

/// What [`choose_landing`] needs to know of the moment.
pub struct LandingQuery<'a> {
    /// The fingers that keep holding, their contacts and normals (object frame).
    pub holding: &'a [usize],
    pub points: &'a [Point3<f64>],
    pub normals: &'a [Vector3<f64>],
    /// The finger that swings, where its swing starts (object frame), and the points
    /// whose nearest surface points its candidates spread around.
    pub finger: usize,
    pub start: Point3<f64>,
    pub start_normal: Option<Vector3<f64>>,
    pub around: &'a [Point3<f64>],
    /// The window, the object's wanted pose per sample, the samples, the joints now.
    pub lift: usize,
    pub land: usize,
    pub wanted: &'a dyn Fn(usize) -> Isometry3<f64>,
    pub n: usize,
    pub q: &'a [f64],
    /// Score by ε of the grasp without `without` (a finger about to lift), not by the
    /// landed grasp's carry: for a join.
    pub without: Option<usize>,
    /// Keep the `around` surface points themselves as candidates (a join); a regrasp
    /// moves.
    pub include_around: bool,
}

/// A landing chosen: the contact and normal, the carry and ε of the grasp it makes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landing {
    pub point: Point3<f64>,
    pub normal: Vector3<f64>,
    pub carries_to: usize,
    pub epsilon: f64,
    /// ε of the grasp without [`LandingQuery::without`] (a join's purpose).
    pub epsilon_without: f64,
}

/// Step 2 of the module docs: the best landing, or `None` when no candidate holds and
/// is reached.
pub fn choose_landing(
    hand: &RobotHand,
    ws: &mut IkData,
    shape: &Shape,
    demo_friction: f64,
    opts: &HandPlanOptions,
    qy: &LandingQuery,
    gdata: &mut GraspData,
) -> Option<Landing> {
    let r = hand.tip_radius;
    let radius = shape.bounding_radius();
    let mut candidates = Vec::with_capacity(qy.around.len() * (1 + 8 * LANDING_SHIFTS.len()));
    for p in qy.around {
        let around = shape.closest(p);
        let (e1, e2) = tangent_basis(&around.normal);
        if qy.include_around {
            candidates.push(around);
        }
        for f in LANDING_SHIFTS {
            for a in 0..8 {
                let ang = a as f64 * std::f64::consts::FRAC_PI_4;
                let d = e1 * ang.cos() + e2 * ang.sin();
                candidates.push(shape.closest(&(around.point + d * (f * radius))));
            }
        }
    }
    let &first = candidates.first()?;
    let ik = IkOptions { tolerance_mm: opts.follow_tolerance_mm, ..IkOptions::default() };
    let mut best: Option<Landing> = None;
    let mut pts = qy.points.to_vec();
    let mut nrm = qy.normals.to_vec();
    let mut fingers = qy.holding.to_vec();
    pts.push(first.point);
    nrm.push(first.normal);
    fingers.push(qy.finger);
    let last = pts.len() - 1;
    let others: Vec<Point3<f64>> = qy.points.iter().zip(qy.normals).map(|(p, n)| p + n * r).collect();
    for c in candidates {
        if !clear_of(shape, r, &qy.start, qy.start_normal.as_ref(), &c.point, &c.normal, &others) {
            continue;
        }
        pts[last] = c.point;
        nrm[last] = c.normal;
        let (ok, eps) = holds(&pts, &nrm, r, opts, demo_friction, gdata);
        if !ok || eps <= 0.0 {
            continue;
        }
        let eps_without = match qy.without.and_then(|w| fingers.iter().position(|&f| f == w)) {
            Some(i) => {
                let (p2, n2): (Vec<_>, Vec<_>) =
                    pts.iter().zip(&nrm).enumerate().filter(|(j, _)| *j != i).map(|(_, (p, n))| (*p, *n)).unzip();
                let (ok2, e2) = holds(&p2, &n2, r, opts, demo_friction, gdata);
                if !ok2 || e2 <= 0.0 {
                    continue;
                }
                e2
            }
            None => eps,
        };
        // The swing reaches over the object and down to the touch, and the landed
        // grasp's commanded points are reached at the landing.
        let mut q = qy.q.to_vec();
        let span = swing_span(qy.lift, qy.land);
        let reached = [0.25, 0.5, 0.75, 1.0].iter().all(|&tau| {
            let s = qy.lift + (tau * span).round() as usize;
            let p = swing_point(shape, r, &qy.start, qy.start_normal.as_ref(), &c.point, &c.normal, tau);
            let o = solve(hand, ws, qy.finger, &((qy.wanted)(s.min(qy.n - 1)) * p), &mut q, &ik);
            o.converged
        });
        if !reached {
            continue;
        }
        let tips: Vec<Point3<f64>> = pts.iter().zip(&nrm).map(|(p, n)| p + n * r).collect();
        let b = balance(&tips, &nrm, opts.squeeze_mm);
        let commanded: Vec<Point3<f64>> = tips.iter().zip(&b.offsets).map(|(t, d)| t + d).collect();
        let g = FitGrasp { fingers: &fingers, commanded: &commanded };
        let carries_to = carry_from(hand, ws, qy.wanted, qy.land.min(qy.n - 1)..qy.n, &g, &q, opts.follow_tolerance_mm);
        // Every finger of the landed grasp reaches its commanded point at the landing.
        if carries_to <= qy.land {
            continue;
        }
        let cand = Landing { point: c.point, normal: c.normal, carries_to, epsilon: eps, epsilon_without: eps_without };
        let key = |l: &Landing| {
            if qy.without.is_some() {
                (l.epsilon_without, l.carries_to as f64)
            } else {
                (l.carries_to as f64, l.epsilon)
            }
        };
        if best.as_ref().map_or(true, |b| key(&cand) > key(b)) {
            best = Some(cand);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use waldo_scene::Shape;

    /// A swing over the top of a 30 mm sphere from one side to the other passes through
    /// a fingertip held on top, and not one held beneath; a landing beside a holding
    /// fingertip is refused, one clear of it accepted.
    #[test]
    fn a_swing_must_pass_and_land_clear_of_the_holding_fingertips() {
        let shape = Shape::Sphere(waldo_scene::Sphere { radius: 30.0 });
        let r = 10.0;
        let on = |v: Vector3<f64>| (Point3::from(v.normalize() * 30.0), v.normalize());
        let (from, n_from) = on(Vector3::new(1.0, 0.0, 0.2));
        let (to, n_to) = on(Vector3::new(-1.0, 0.0, 0.2));
        let start = from + n_from * r;
        let tip = |v: Vector3<f64>| on(v).0 + on(v).1 * r;
        let top = tip(Vector3::new(0.0, 0.0, 1.0));
        let beneath = tip(Vector3::new(0.0, 0.0, -1.0));
        assert!(!clear_of(&shape, r, &start, Some(&n_from), &to, &n_to, &[top]));
        assert!(clear_of(&shape, r, &start, Some(&n_from), &to, &n_to, &[beneath]));
        // Landing 15 mm (tip centres) from a holding fingertip: the spheres overlap.
        let beside = tip(Vector3::new(-1.0, 0.4, 0.2));
        assert!((beside - (to + n_to * r)).norm() < 2.0 * r);
        assert!(!clear_of(&shape, r, &start, Some(&n_from), &to, &n_to, &[beneath, beside]));
    }

    #[test]
    fn the_swing_leaves_along_the_normal_clears_the_surface_and_lands_touching() {
        let shape = Shape::Sphere(waldo_scene::Sphere { radius: 25.0 });
        let r = 10.0;
        let n0 = Vector3::x();
        let start = Point3::from(n0 * (25.0 + r));
        let n1 = Vector3::new(-1.0, 1.0, 0.0).normalize();
        let to = Point3::from(n1 * 25.0);
        let at = |tau| swing_point(&shape, r, &start, Some(&n0), &to, &n1, tau);
        assert!((at(0.0) - start).norm() < 1e-12);
        assert!((at(1.0) - (to + n1 * (r - TOUCH_MM))).norm() < 1e-12);
        // The top of the lift, beyond 2r from the surface, where the object model
        // releases a finger; and the whole passage over the object at the clearance.
        assert!((at(0.25) - (start + n0 * clearance(r))).norm() < 1e-12);
        for i in 0..=100 {
            let tau = 0.25 + 0.5 * i as f64 / 100.0;
            let d = shape.closest(&at(tau)).distance;
            assert!(d >= r + clearance(r) - 1e-9, "τ {tau}: {d}");
        }
        // Continuous: no jump between neighbouring instants.
        for i in 0..1000 {
            let (a, b) = (i as f64 / 1000.0, (i + 1) as f64 / 1000.0);
            assert!((at(a) - at(b)).norm() < 0.5, "{a}");
        }
    }

    #[test]
    fn a_demonstrated_regrasp_is_the_span_its_digits_are_off_the_object() {
        let n = 50;
        let mut touching = vec![[true, true, true, false, false]; n];
        for row in touching.iter_mut().take(35).skip(20) {
            row[2] = false;
        }
        // A flicker of one sample on the index is not a regrasp; a digit that never
        // comes back is a release, not a regrasp.
        touching[10][1] = false;
        for row in touching.iter_mut().skip(45) {
            row[0] = false;
        }
        let demo = HandDemonstration {
            t: (0..n).map(|i| i as f64 * 0.01).collect(),
            poses: vec![Isometry3::identity(); n],
            shape: Shape::Sphere(waldo_scene::Sphere { radius: 25.0 }),
            friction: 1.0,
            stiffness: 1.0,
            human_contacts: [None; 5],
            touching,
        };
        let vf = vec![
            VirtualFinger { robot: 0, human: vec![0] },
            VirtualFinger { robot: 1, human: vec![1] },
            VirtualFinger { robot: 2, human: vec![2] },
        ];
        let w = demonstrated_windows(&demo, &[0, 1, 2], &vf);
        assert_eq!(w, vec![GaitWindow { finger: 2, lift: 20, land: 35, cause: GaitCause::Demonstrated }]);
        // A virtual finger of two digits gaits only when both are off.
        let vf2 = vec![VirtualFinger { robot: 0, human: vec![0] }, VirtualFinger { robot: 1, human: vec![1, 2] }];
        assert!(demonstrated_windows(&demo, &[0, 1], &vf2).is_empty());
    }
}
