//! Stage 1: the robot's grasp from the demonstration's (Sec. 7.2.2).
//!
//! 1. **Virtual fingers** (Iberall and MacKenzie, as Sec. 7.2.2 proposes): the robot's
//!    thumb takes the human thumb's contact; the robot's other fingers take the human
//!    fingers that touch the object at the first frame, in order (index first). With
//!    more human fingers than robot fingers, consecutive human fingers form one virtual
//!    finger, whose contact is the surface point nearest their contacts' mean; with
//!    fewer, the robot's last fingers stay out of the grasp. When the demonstration
//!    regrasps with a finger (its digits leave the object and come back, [`super::gait`])
//!    and the others alone would hold without force closure (two point contacts cannot
//!    resist a torque about their line), the first robot finger left out joins the
//!    grasp from the start, its contact continuing the row of fingers (the last
//!    finger's contact moved on by the step from the one before it); when no such grasp
//!    is within reach, the grasp is made without it.
//! 2. **The commanded points**: a fingertip sphere touching the object at surface point
//!    p (outward normal n) has its centre at p + r·n; it is commanded to that centre
//!    plus a spring displacement d_k, and presses with k·d_k (the tracker's spring,
//!    Eq. 6-1). The displacements are the nominal push (the squeeze s along −n) changed
//!    as little as possible, tangential changes costing more than normal ones, so that
//!    the springs exert no net force and no net torque on the object ([`balance`]): the
//!    object's equilibrium is where the plan puts it. A grasp whose balance needs a
//!    finger to press with less than [`MIN_DEPTH_FRACTION`] of the squeeze, or a
//!    tangential push beyond [`MAX_FRICTION_SHARE`] of μ, is not a candidate.
//! 3. **Placement**: the robot's palm is placed relative to the object (not from the
//!    simulator, from the grasp alone): the object pose and the fingers' joints are
//!    solved together ([`super::fit`], mid-range regulariser) from the rigid fit
//!    (Kabsch) of the commanded points onto the fingertips at the middle of their ranges;
//!    then each finger's exact IK. The demonstration's object motion is carried into
//!    the robot's frame by the same rigid map (robot base ← human base) that takes the
//!    object's first tracked pose to its placed pose: the robot holds the object where
//!    its fingers are most comfortable and moves it as the human hand moved it.
//! 4. **Candidates and choice**: from the virtual fingers' contacts, a local search
//!    moves one finger's contact at a time along the surface (±[`SHIFT_RAD`] times the
//!    object's bounding radius, in the two tangent directions) and keeps a move when the
//!    grasp gets better, up to [`SEARCH_ROUNDS`] rounds. A grasp is better when it can
//!    be carried further into the demonstrated motion before a joint limit stops a
//!    finger (contacts held fixed on the object, every [`CARRY_STRIDE`]th sample, exact
//!    IK), then when its Ferrari–Canny ε (L1, `waldo_grasp`, the scene's friction) is
//!    larger. A grasp that is not in force closure, whose fingertip spheres would
//!    overlap (two centres closer than 2r + [`TIP_GAP_MM`]), or that a finger cannot
//!    reach at the first frame, is not a candidate. Robot fingertips are fatter than a
//!    person's: when the virtual fingers' own grasp overlaps, the search starts from its
//!    contacts spread apart along the surface ([`spread`]).

use nalgebra::{DMatrix, Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use waldo_grasp::{epsilon_l1, Contact, Grasp, GraspData};
use waldo_robot::forward_kinematics;
use waldo_scene::{tangent_basis, Shape, Surface};

use super::fit::{fit, FitGrasp, Regulariser};
use super::gait::carry_from;
use super::ik::{solve_restarts, IkData, IkOptions};
use super::model::RobotHand;
use super::{HandDemonstration, HandPlanError, HandPlanOptions};

/// How far apart two fingertip spheres stay beyond touching (mm): grasps, landings and
/// swings keep every two fingertip centres of the grasp 2r + this apart.
pub const TIP_GAP_MM: f64 = 1.0;

/// Whether fingertip centres `tips` of radius `r` are all at least 2r + [`TIP_GAP_MM`]
/// apart.
pub fn tips_apart(tips: &[Point3<f64>], r: f64) -> bool {
    let apart = 2.0 * r + TIP_GAP_MM;
    tips.iter().enumerate().all(|(a, ta)| tips[a + 1..].iter().all(|tb| (ta - tb).norm() >= apart))
}

/// A contact shift of the local search, as a fraction of the bounding radius (≈ 11°).
pub const SHIFT_RAD: f64 = 0.2;
/// Rounds of the local search.
pub const SEARCH_ROUNDS: usize = 3;
/// The carry test looks at every this many samples (and always the last).
pub const CARRY_STRIDE: usize = 5;

/// Which human digits (thumb 0 … pinky 4) a robot finger stands for.
#[derive(Debug, Clone, PartialEq)]
pub struct VirtualFinger {
    /// The robot finger (index into [`RobotHand::fingers`]).
    pub robot: usize,
    /// The human digits it stands for.
    pub human: Vec<usize>,
}

/// Step 1 of the module docs.
pub fn virtual_fingers(robot_fingers: usize, human_in_contact: &[usize]) -> Vec<VirtualFinger> {
    let mut out = vec![VirtualFinger { robot: 0, human: vec![0] }];
    let others: Vec<usize> = human_in_contact.iter().copied().filter(|d| *d != 0).collect();
    let r = robot_fingers - 1;
    if others.len() >= r {
        for i in 0..r {
            let (a, b) = (i * others.len() / r, (i + 1) * others.len() / r);
            out.push(VirtualFinger { robot: i + 1, human: others[a..b].to_vec() });
        }
    } else {
        for (i, d) in others.iter().enumerate() {
            out.push(VirtualFinger { robot: i + 1, human: vec![*d] });
        }
    }
    out
}

/// A robot grasp: the grasping fingers and their contacts in the object frame.
#[derive(Debug, Clone, PartialEq)]
pub struct HandGrasp {
    pub fingers: Vec<usize>,
    /// Contact points on the object's surface (object frame, mm).
    pub points: Vec<Point3<f64>>,
    /// Outward unit normals there.
    pub normals: Vec<Vector3<f64>>,
}

impl HandGrasp {
    /// The fingertip centres touching the contacts (object frame).
    pub fn tips(&self, r: f64) -> Vec<Point3<f64>> {
        self.points.iter().zip(&self.normals).map(|(p, n)| p + n * r).collect()
    }

    /// The Ferrari–Canny ε (L1) of the grasp, `waldo_grasp`'s definition (docs/formats.md,
    /// the grasp file: 8 cone edges, torques about the contacts' centroid scaled by the
    /// largest distance from it), normals into the object; 0 when not in force closure
    /// or degenerate.
    pub fn epsilon(&self, friction: f64, data: &mut GraspData) -> f64 {
        epsilon_of(&self.points, &self.normals, friction, data)
    }
}

/// ε of contacts given with outward normals (see [`HandGrasp::epsilon`]).
pub fn epsilon_of(points: &[Point3<f64>], outward: &[Vector3<f64>], friction: f64, data: &mut GraspData) -> f64 {
    let contacts = points.iter().zip(outward).map(|(p, n)| Contact { point: p.coords, normal: -n }).collect();
    match epsilon_l1(&Grasp::new(contacts, friction), data) {
        Ok((true, e)) if e.is_finite() => e,
        _ => 0.0,
    }
}

/// How much more a tangential spring displacement costs than a normal one in
/// [`balance`].
pub const TANGENTIAL_COST: f64 = 4.0;

/// The spring displacements that hold the object still (step 2).
#[derive(Debug, Clone, PartialEq)]
pub struct Balance {
    /// Per finger, commanded point − fingertip centre (object frame, mm).
    pub offsets: Vec<Vector3<f64>>,
    /// Their depths along the inward normal (mm).
    pub depths: Vec<f64>,
    /// The largest tangential / normal ratio (what friction must hold).
    pub friction_ratio: f64,
}

/// Step 2: per finger the spring displacement d_k (commanded point − fingertip centre
/// `tips[k]`, outward normal `outward[k]`) nearest the nominal push d⁰_k = −s·n_k under
/// the metric n nᵀ + [`TANGENTIAL_COST`]·(I − n nᵀ) such that the springs' forces k·d_k,
/// applied at the fingertip centres, have no net force and no net torque: the object's
/// equilibrium under the tracker's springs (Eq. 6-1, 6-2) is then where the plan puts
/// it. Closed form: d = d⁰ − W⁻¹Gᵀ(GW⁻¹Gᵀ)⁺Gd⁰, with G the 6 × 3m map to the net
/// wrench (torques scaled by the largest lever).
pub fn balance(tips: &[Point3<f64>], outward: &[Vector3<f64>], nominal: f64) -> Balance {
    balance_pressing(tips, outward, nominal, None)
}

/// [`balance`] with finger k pressing by a share `press[k]` ∈ [0, 1]: its nominal push
/// is press·s along −n and its displacement's freedom (W⁻¹) is scaled by press, so that
/// at 0 it carries nothing (d_k = 0, the fingertip touching without force) and the
/// others balance alone, and at 1 it is [`balance`]. The springs' net wrench is zero at
/// every share: a finger lifts off or lands by its share going to 0 or from it, the
/// others taking its load over continuously.
pub fn balance_pressing(
    tips: &[Point3<f64>],
    outward: &[Vector3<f64>],
    nominal: f64,
    press: Option<&[f64]>,
) -> Balance {
    let m = tips.len();
    let scale = tips.iter().map(|p| p.coords.norm()).fold(1.0, f64::max);
    let mut g = DMatrix::<f64>::zeros(6, 3 * m);
    let mut winv = DMatrix::<f64>::zeros(3 * m, 3 * m);
    let mut d0 = nalgebra::DVector::<f64>::zeros(3 * m);
    for k in 0..m {
        let n = outward[k];
        let lever = (tips[k].coords / scale).cross_matrix();
        let nn = n * n.transpose();
        let share = press.map_or(1.0, |p| p[k].clamp(0.0, 1.0));
        let wk = (nn + (Matrix3::identity() - nn) / TANGENTIAL_COST) * share;
        for a in 0..3 {
            g[(a, 3 * k + a)] = 1.0;
            d0[3 * k + a] = -nominal * share * n[a];
            for b in 0..3 {
                g[(3 + a, 3 * k + b)] = lever[(a, b)];
                winv[(3 * k + a, 3 * k + b)] = wk[(a, b)];
            }
        }
    }
    let gw = &g * &winv;
    let inner = (&gw * g.transpose()).pseudo_inverse(1e-12).unwrap_or_else(|_| DMatrix::zeros(6, 6));
    let d = &d0 - gw.transpose() * (inner * (&g * &d0));
    let mut out = Balance { offsets: Vec::with_capacity(m), depths: Vec::with_capacity(m), friction_ratio: 0.0 };
    for k in 0..m {
        let v = Vector3::new(d[3 * k], d[3 * k + 1], d[3 * k + 2]);
        let depth = -v.dot(&outward[k]);
        let tangential = (v + outward[k] * depth).norm();
        out.friction_ratio = out.friction_ratio.max(if depth > 0.0 { tangential / depth } else { f64::INFINITY });
        out.offsets.push(v);
        out.depths.push(depth);
    }
    out
}

/// The smallest depth a balanced finger may press with, as a fraction of the nominal
/// squeeze, and the largest share of μ its tangential push may use, for the grasp to be
/// a candidate: the springs then hold the object with a margin before a finger lets go
/// or slides.
pub const MIN_DEPTH_FRACTION: f64 = 0.25;
pub const MAX_FRICTION_SHARE: f64 = 0.7;

/// The rigid map that takes points `a` onto points `b` best (Kabsch), with the
/// shortest-arc rotation of the first pair's difference when the points are fewer than
/// three or collinear.
pub fn kabsch(a: &[Point3<f64>], b: &[Point3<f64>]) -> Isometry3<f64> {
    let n = a.len() as f64;
    let ca = a.iter().map(|p| p.coords).sum::<Vector3<f64>>() / n;
    let cb = b.iter().map(|p| p.coords).sum::<Vector3<f64>>() / n;
    let mut h = Matrix3::zeros();
    for (p, q) in a.iter().zip(b) {
        h += (p.coords - ca) * (q.coords - cb).transpose();
    }
    let svd = h.svd(true, true);
    let rot = match (svd.u, svd.v_t) {
        (Some(u), Some(vt)) if svd.singular_values[1] > 1e-9 * svd.singular_values[0].max(1e-300) => {
            let v = vt.transpose();
            let d = (v * u.transpose()).determinant().signum();
            let dm = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d));
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(v * dm * u.transpose()))
        }
        _ => {
            let (da, db) = (a[a.len() - 1] - a[0], b[b.len() - 1] - b[0]);
            UnitQuaternion::rotation_between(&da, &db).unwrap_or_else(UnitQuaternion::identity)
        }
    };
    Isometry3::from_parts(Translation3::from(cb - rot * ca), rot)
}

/// A grasp placed in the robot's frame.
#[derive(Debug, Clone)]
pub struct Placed {
    pub grasp: HandGrasp,
    /// The springs' balance at the start.
    pub balance: Balance,
    /// The object's pose in the robot's base frame at the first sample.
    pub start: Isometry3<f64>,
    /// The configuration holding it there.
    pub q: Vec<f64>,
    /// Robot base ← human base: the demonstration carried into the robot's frame.
    pub transfer: Isometry3<f64>,
    pub epsilon: f64,
    /// Samples of the demonstration the grasp carries before a joint limit stops a
    /// finger (all of them when none does).
    pub carried: usize,
}

/// Step 3, then the carry test and ε: `None` when a finger cannot reach at the start
/// or the grasp is not in force closure.
pub fn place(
    hand: &RobotHand,
    ws: &mut IkData,
    demo: &HandDemonstration,
    grasp: &HandGrasp,
    opts: &HandPlanOptions,
    gdata: &mut GraspData,
) -> Option<Placed> {
    let epsilon = grasp.epsilon(demo.friction, gdata);
    if !(epsilon > 0.0) {
        return None;
    }
    let r = hand.tip_radius;
    let tips = grasp.tips(r);
    if !tips_apart(&tips, r) {
        return None;
    }
    let balance = balance(&tips, &grasp.normals, opts.squeeze_mm);
    let holds = balance.depths.iter().all(|d| *d >= MIN_DEPTH_FRACTION * opts.squeeze_mm)
        && balance.friction_ratio <= MAX_FRICTION_SHARE * demo.friction;
    if !holds {
        return None;
    }
    let commanded: Vec<Point3<f64>> = tips.iter().zip(&balance.offsets).map(|(t, d)| t + d).collect();
    let mut q = hand.mid_range();
    for (i, v) in q.iter_mut().enumerate() {
        if !hand.fingers.iter().any(|f| f.coords.contains(&i)) {
            *v = hand.neutral[i];
        }
    }
    forward_kinematics(&hand.model, &mut ws.data, &q);
    let at_mid: Vec<Point3<f64>> = grasp.fingers.iter().map(|&k| hand.tip(&ws.data, k)).collect();
    let mut x = kabsch(&commanded, &at_mid);
    let g = FitGrasp { fingers: &grasp.fingers, commanded: &commanded };
    fit(hand, ws, &g, &Regulariser::MidRange { weight: opts.placement_weight }, &mut x, &mut q, 200);
    // Each finger's exact IK at the placement.
    let ik = IkOptions::default();
    for (&k, c) in grasp.fingers.iter().zip(&commanded) {
        let o = solve_restarts(hand, ws, k, &(x * c), &mut q, &ik);
        if !o.converged {
            return None;
        }
    }
    let transfer = x * demo.poses[0].inverse();
    // The samples the grasp carries (contacts fixed on the object) before a finger's IK
    // cannot reach within the follow tolerance.
    let wanted = |i: usize| transfer * demo.poses[i];
    let carried = carry_from(hand, ws, &wanted, 0..demo.poses.len(), &g, &q, opts.follow_tolerance_mm);
    Some(Placed { grasp: grasp.clone(), balance, start: x, q, transfer, epsilon, carried })
}

/// When a robot finger joins the grasp from the start.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spare {
    /// When the demonstration regrasps with a finger whose partners alone would hold the
    /// object without force closure (two point contacts cannot resist a torque about
    /// their line).
    ForRegrasps,
    /// Whenever there is one (so that a finger can gait before a joint limit).
    Always,
}

/// A robot finger to add to the grasp from the start (`when`): the first robot finger
/// the virtual fingers leave out, if any, and only to a grasp of three or more.
fn spare_finger(
    hand: &RobotHand,
    demo: &HandDemonstration,
    vf: &[VirtualFinger],
    g: &HandGrasp,
    opts: &HandPlanOptions,
    gdata: &mut GraspData,
    when: Spare,
) -> Option<usize> {
    let spare = (0..hand.fingers.len()).find(|k| !g.fingers.contains(k))?;
    if g.fingers.len() < 3 {
        return None;
    }
    if when == Spare::Always {
        return Some(spare);
    }
    let windows = super::gait::demonstrated_windows(demo, &g.fingers, vf);
    let weak = windows.iter().any(|w| {
        let (p, n): (Vec<_>, Vec<_>) = g
            .fingers
            .iter()
            .zip(g.points.iter().zip(&g.normals))
            .filter(|(k, _)| **k != w.finger)
            .map(|(_, (p, n))| (*p, *n))
            .unzip();
        let (ok, eps) = super::gait::holds(&p, &n, hand.tip_radius, opts, demo.friction, gdata);
        !ok || eps <= 0.0
    });
    weak.then_some(spare)
}

fn better(a: &Placed, b: &Placed) -> bool {
    (a.carried, a.epsilon) > (b.carried, b.epsilon)
}

/// The grasp's contacts from the virtual fingers (step 1).
pub fn initial_grasp(shape: &Shape, demo: &HandDemonstration, vf: &[VirtualFinger]) -> HandGrasp {
    let mut g = HandGrasp { fingers: Vec::new(), points: Vec::new(), normals: Vec::new() };
    for v in vf {
        let pts: Vec<Point3<f64>> = v.human.iter().filter_map(|d| demo.human_contacts[*d]).collect();
        if pts.is_empty() {
            continue;
        }
        let mean = Point3::from(pts.iter().map(|p| p.coords).sum::<Vector3<f64>>() / pts.len() as f64);
        let sp = shape.closest(&mean);
        g.fingers.push(v.robot);
        g.points.push(sp.point);
        g.normals.push(sp.normal);
    }
    g
}

/// What the choice looked at.
#[derive(Debug, Clone, PartialEq)]
pub struct Choice {
    pub virtual_fingers: Vec<VirtualFinger>,
    /// Grasps placed and scored (the infeasible ones included).
    pub candidates: usize,
    /// Candidates that were feasible (reachable at the start, force closure).
    pub feasible: usize,
    /// ε and samples carried of the virtual fingers' own grasp (when feasible).
    pub initial: Option<(f64, usize)>,
    /// A robot finger no human digit maps to, added to the grasp so that the others
    /// hold the object in force closure while one gaits ([`Spare`]).
    pub added_for_gaits: Option<usize>,
}

/// Steps 1–4: the chosen grasp, placed.
pub fn choose(
    hand: &RobotHand,
    ws: &mut IkData,
    demo: &HandDemonstration,
    opts: &HandPlanOptions,
    spare: Spare,
) -> Result<(Placed, Choice), HandPlanError> {
    let in_contact: Vec<usize> = (0..5).filter(|d| demo.human_contacts[*d].is_some()).collect();
    if !in_contact.contains(&0) || in_contact.len() < 2 {
        return Err(HandPlanError::NoGrasp);
    }
    let vf = virtual_fingers(hand.fingers.len(), &in_contact);
    let shape = &demo.shape;
    let mut gdata = GraspData::new();
    let g0 = initial_grasp(shape, demo, &vf);
    let mut tried = (0, 0);
    // With a spare finger added first (`spare`), and without it when that grasp is out
    // of reach.
    if let Some(j) = spare_finger(hand, demo, &vf, &g0, opts, &mut gdata, spare) {
        // The row of fingers continued: from the last finger's contact by the step from
        // the one before it to it.
        let mut g = g0.clone();
        let m = g.points.len();
        let step = g.points[m - 1] - g.points[m - 2];
        let sp = shape.closest(&(g.points[m - 1] + step));
        g.fingers.push(j);
        g.points.push(sp.point);
        g.normals.push(sp.normal);
        let (best, candidates, feasible, initial) = search(hand, ws, demo, g, opts, &mut gdata);
        if let Some(chosen) = best {
            let choice = Choice { virtual_fingers: vf, candidates, feasible, initial, added_for_gaits: Some(j) };
            return Ok((chosen, choice));
        }
        tried = (candidates, feasible);
    }
    let (best, candidates, feasible, initial) = search(hand, ws, demo, g0, opts, &mut gdata);
    let (candidates, feasible) = (candidates + tried.0, feasible + tried.1);
    let chosen = best.ok_or(HandPlanError::NoReach { candidates })?;
    Ok((chosen, Choice { virtual_fingers: vf, candidates, feasible, initial, added_for_gaits: None }))
}

/// `g`'s contacts moved apart along the surface, two at a time, until every two of its
/// fingertip spheres are 2r + [`TIP_GAP_MM`] apart and half a millimetre more (at most
/// 50 passes).
pub fn spread(shape: &Shape, g: &HandGrasp, r: f64) -> HandGrasp {
    let apart = 2.0 * r + TIP_GAP_MM + 0.5;
    let mut g = g.clone();
    for _ in 0..50 {
        let tips = g.tips(r);
        let mut moved = false;
        for a in 0..tips.len() {
            for b in a + 1..tips.len() {
                let d = tips[b] - tips[a];
                let len = d.norm();
                if len >= apart {
                    continue;
                }
                let dir = if len > 1e-9 { d / len } else { tangent_basis(&g.normals[a]).0 };
                let push = dir * ((apart - len) / 2.0 + 0.01);
                for (k, sign) in [(a, -1.0), (b, 1.0)] {
                    let sp = shape.closest(&(g.points[k] + push * sign));
                    g.points[k] = sp.point;
                    g.normals[k] = sp.normal;
                }
                moved = true;
            }
        }
        if !moved {
            break;
        }
    }
    g
}

/// Step 4 from `g0`: the best grasp found, the candidates placed and the feasible ones,
/// and `g0`'s own ε and carry when it is feasible.
fn search(
    hand: &RobotHand,
    ws: &mut IkData,
    demo: &HandDemonstration,
    g0: HandGrasp,
    opts: &HandPlanOptions,
    gdata: &mut GraspData,
) -> (Option<Placed>, usize, usize, Option<(f64, usize)>) {
    let shape = &demo.shape;
    let mut candidates = 1;
    let mut feasible = 0;
    let mut best = place(hand, ws, demo, &g0, opts, gdata);
    let initial = best.as_ref().map(|p| (p.epsilon, p.carried));
    feasible += best.is_some() as usize;
    // Fingertips fatter than the person's: the contacts spread apart first, so that the
    // search starts from a grasp whose fingertips do not overlap.
    let g0 = if best.is_none() && !tips_apart(&g0.tips(hand.tip_radius), hand.tip_radius) {
        let g = spread(shape, &g0, hand.tip_radius);
        candidates += 1;
        best = place(hand, ws, demo, &g, opts, gdata);
        feasible += best.is_some() as usize;
        g
    } else {
        g0
    };
    let step = SHIFT_RAD * shape.bounding_radius();
    let mut current = g0;
    for _ in 0..SEARCH_ROUNDS {
        let mut round_best: Option<Placed> = None;
        for i in 0..current.fingers.len() {
            let (e1, e2) = tangent_basis(&current.normals[i]);
            for d in [e1, -e1, e2, -e2] {
                let mut g = current.clone();
                let sp = shape.closest(&(current.points[i] + d * step));
                g.points[i] = sp.point;
                g.normals[i] = sp.normal;
                candidates += 1;
                if let Some(p) = place(hand, ws, demo, &g, opts, gdata) {
                    feasible += 1;
                    if round_best.as_ref().map_or(true, |b| better(&p, b)) {
                        round_best = Some(p);
                    }
                }
            }
        }
        match (round_best, &best) {
            (Some(rb), Some(b)) if better(&rb, b) => {
                current = rb.grasp.clone();
                best = Some(rb);
            }
            (Some(rb), None) => {
                current = rb.grasp.clone();
                best = Some(rb);
            }
            _ => break,
        }
    }
    (best, candidates, feasible, initial)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two contacts 5 mm apart on a 25 mm sphere, for 10 mm fingertips: the spheres
    /// overlap, and spreading moves both until they are 2r + the gap apart, the third
    /// contact far from them left where it is.
    #[test]
    fn overlapping_fingertips_are_spread_apart_along_the_surface() {
        let shape = Shape::Sphere(waldo_scene::Sphere { radius: 25.0 });
        let on = |v: Vector3<f64>| shape.closest(&Point3::from(v.normalize() * 25.0));
        let cs = [on(Vector3::new(1.0, 0.1, 0.0)), on(Vector3::new(1.0, -0.1, 0.0)), on(Vector3::new(-1.0, 0.0, 0.0))];
        let g = HandGrasp {
            fingers: vec![0, 1, 2],
            points: cs.iter().map(|c| c.point).collect(),
            normals: cs.iter().map(|c| c.normal).collect(),
        };
        let r = 10.0;
        assert!(!tips_apart(&g.tips(r), r));
        let s = spread(&shape, &g, r);
        assert!(tips_apart(&s.tips(r), r), "{:?}", s.tips(r));
        for (p, n) in s.points.iter().zip(&s.normals) {
            assert!((p.coords.norm() - 25.0).abs() < 1e-9 && (n - p.coords / 25.0).norm() < 1e-9);
        }
        assert!((s.points[2] - g.points[2]).norm() < 1e-9);
    }

    #[test]
    fn virtual_fingers_pair_thumb_with_thumb_and_group_the_rest() {
        // Three human fingers on a four-fingered robot: one each, the ring left out.
        let v = virtual_fingers(4, &[0, 1, 2]);
        assert_eq!(
            v,
            vec![
                VirtualFinger { robot: 0, human: vec![0] },
                VirtualFinger { robot: 1, human: vec![1] },
                VirtualFinger { robot: 2, human: vec![2] },
            ]
        );
        // Four human fingers on a two-fingered robot: one virtual finger of all four.
        let v = virtual_fingers(2, &[0, 1, 2, 3, 4]);
        assert_eq!(v[1], VirtualFinger { robot: 1, human: vec![1, 2, 3, 4] });
        // Four on three: two virtual fingers of two.
        let v = virtual_fingers(3, &[0, 1, 2, 3, 4]);
        assert_eq!((v[1].human.clone(), v[2].human.clone()), (vec![1, 2], vec![3, 4]));
    }

    #[test]
    fn balanced_springs_hold_the_object_with_no_net_wrench() {
        // Thumb opposite two fingers at ±40° on a 25 mm sphere, fingertips of 10 mm.
        let dirs = [Vector3::new(-1.0, 0.0, 0.0), Vector3::new(0.766, 0.643, 0.0), Vector3::new(0.766, -0.643, 0.0)];
        let dirs = dirs.map(|d| d.normalize());
        let tips: Vec<Point3<f64>> = dirs.iter().map(|d| Point3::from(d * 35.0)).collect();
        let b = balance(&tips, &dirs, 2.0);
        let wrench = |offsets: &[Vector3<f64>]| {
            let f: Vector3<f64> = offsets.iter().sum();
            let t: Vector3<f64> = tips.iter().zip(offsets).map(|(p, d)| p.coords.cross(d)).sum();
            (f.norm(), t.norm())
        };
        let (f, t) = wrench(&b.offsets);
        assert!(f < 1e-9 && t < 1e-9, "{f} {t}");
        assert!(b.friction_ratio < 0.1 && b.depths.iter().all(|d| *d > 1.0), "{b:?}");
        // It is the nearest balanced displacement: no worse than pure pushes that balance
        // (the fingers at the nominal 2 mm, the thumb as hard as both along x).
        let cost = |offsets: &[Vector3<f64>]| -> f64 {
            offsets
                .iter()
                .zip(&dirs)
                .map(|(d, n)| {
                    let e = d + n * 2.0;
                    let en = e.dot(n);
                    en * en + TANGENTIAL_COST * (e - n * en).norm_squared()
                })
                .sum()
        };
        let pushes = [dirs[0] * -(2.0 * 2.0 * dirs[1].x), dirs[1] * -2.0, dirs[2] * -2.0];
        let (f, t) = wrench(&pushes);
        assert!(f < 1e-9 && t < 1e-9);
        assert!(cost(&b.offsets) <= cost(&pushes) + 1e-12, "{} > {}", cost(&b.offsets), cost(&pushes));
        // All three on one side of y = 0: no pure pushes balance, the tangential parts do.
        let dirs = [Vector3::new(-0.9, 0.36, 0.22), Vector3::new(0.92, 0.18, 0.37), Vector3::new(0.86, 0.12, -0.51)];
        let dirs = dirs.map(|d| d.normalize());
        let tips: Vec<Point3<f64>> = dirs.iter().map(|d| Point3::from(d * 35.0)).collect();
        let b = balance(&tips, &dirs, 2.0);
        let f: Vector3<f64> = b.offsets.iter().sum();
        let t: Vector3<f64> = tips.iter().zip(&b.offsets).map(|(p, d)| p.coords.cross(d)).sum();
        assert!(f.norm() < 1e-9 && t.norm() < 1e-9, "{b:?}");
        assert!(b.friction_ratio > 0.05 && b.depths.iter().all(|d| *d > 0.5), "{b:?}");
    }

    #[test]
    fn a_finger_whose_share_fades_carries_nothing_at_zero_and_the_springs_stay_balanced() {
        // Thumb opposite three fingers on a 25 mm sphere, fingertips of 10 mm.
        let dirs = [
            Vector3::new(-1.0, 0.1, 0.0),
            Vector3::new(0.8, 0.5, 0.3),
            Vector3::new(0.8, -0.5, 0.3),
            Vector3::new(0.7, 0.0, -0.7),
        ]
        .map(|d| d.normalize());
        let tips: Vec<Point3<f64>> = dirs.iter().map(|d| Point3::from(d * 35.0)).collect();
        let wrench = |offsets: &[Vector3<f64>]| {
            let f: Vector3<f64> = offsets.iter().sum();
            let t: Vector3<f64> = tips.iter().zip(offsets).map(|(p, d)| p.coords.cross(d)).sum();
            f.norm() + t.norm()
        };
        let full = balance(&tips, &dirs, 2.0);
        assert_eq!(balance_pressing(&tips, &dirs, 2.0, Some(&[1.0; 4])), full);
        // At share 0 the last finger carries nothing and the others are their own balance.
        let off = balance_pressing(&tips, &dirs, 2.0, Some(&[1.0, 1.0, 1.0, 0.0]));
        assert!(off.offsets[3].norm() < 1e-12, "{:?}", off.offsets[3]);
        let three = balance(&tips[..3], &dirs[..3], 2.0);
        for k in 0..3 {
            assert!((off.offsets[k] - three.offsets[k]).norm() < 1e-9);
        }
        // Balanced at every share, the finger's push shrinking as its share does.
        let mut last = full.depths[3] + 1e-12;
        for i in 0..=10 {
            let w = 1.0 - i as f64 / 10.0;
            let b = balance_pressing(&tips, &dirs, 2.0, Some(&[1.0, 1.0, 1.0, w]));
            assert!(wrench(&b.offsets) < 1e-9, "share {w}: {}", wrench(&b.offsets));
            assert!(b.depths[3] <= last, "share {w}: {} > {last}", b.depths[3]);
            last = b.depths[3];
        }
    }

    #[test]
    fn kabsch_recovers_a_rigid_map() {
        let a = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(30.0, 0.0, 0.0),
            Point3::new(0.0, 20.0, 5.0),
            Point3::new(3.0, 4.0, 9.0),
        ];
        let t = Isometry3::new(Vector3::new(10.0, -5.0, 40.0), Vector3::new(0.3, -0.5, 1.1));
        let b: Vec<Point3<f64>> = a.iter().map(|p| t * p).collect();
        let k = kabsch(&a, &b);
        for (p, q) in a.iter().zip(&b) {
            assert!((k * p - q).norm() < 1e-9);
        }
    }
}
