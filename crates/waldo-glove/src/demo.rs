//! Manipulation demonstrations: a real object held by the fingertips, its true
//! trajectory, and the glove's view of the hand that holds it.
//!
//! Each demonstration is a script: the object's motion (a smooth pose function), which
//! fingers touch it where, when a finger slides or lifts off and lands elsewhere, and how
//! hard the person squeezes. Playing a script makes it physical:
//!
//! 1. the true fingertips roll on the object without slipping (the fine-step
//!    integration of the private `rolling` module), or follow their scripted path while sliding or
//!    in the air; an object held by two digits only does not spin about the line
//!    through their fingertip points (nothing the fingers do resists or drives that
//!    spin), so the scripted rotation loses that component (`SpinFree`);
//! 2. the measured (commanded) fingertips are the true ones pushed into the object by a
//!    grip squeeze whose forces and moments balance (the private `grip` module), so the true pose
//!    is the equilibrium of the tracker's virtual springs (Eq. 6-1, 6-2); a sliding
//!    finger drags with Coulomb's kinetic friction, its force on the cone's edge, and
//!    the holding fingers' pads carry the drag;
//! 3. the commanded joints come from the inverse kinematics of the commanded tips
//!    (Sec. 4.3; the thumb nearest its true posture), and the glove records from the
//!    wearer's sensor model.
//!
//! The truth is a trajectory CSV (spec `scene-and-trajectory.md`) with the true
//! fingertip points as further columns; `contact_*` follows the spec's hysteresis
//! (Sec. 6.3.2) applied to the commanded tips and the true object, i.e. what a perfect
//! tracker reports.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3, Vector4};
use waldo_hand::{
    finger_ik, forward_kinematics, thumb_ik, thumb_mctwist_of, Finger, FingerLimits, HandData, HandJoints, HandModel,
    ThumbIkOptions,
};

use crate::digit::{finger_joints, finger_q, thumb_joints, thumb_q};
use crate::error::GloveError;
use crate::grasp::Grasp;
use crate::grip::{squeeze, tan_psi, Chord};
use crate::hand::{canonical, thumb_in_range};
use crate::rolling::{tip_motion, Rolling};
use crate::script::{ramp, wave_pose, PhaseKind, Script, GRIP_FADE};
use crate::simulated::{Motion, Posture};
use crate::surface::{Placed, Surface};
use waldo_scene::{Scene, Trajectory, TrajectoryRow};

/// Options of a demonstration run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemoOptions {
    /// Glove record rate (Hz).
    pub rate_hz: f64,
    /// Integration substeps per record (10 at 100 Hz: a 1 ms step).
    pub substeps: usize,
    /// Fingertip radius r (mm).
    pub fingertip_radius: f64,
}

impl Default for DemoOptions {
    fn default() -> Self {
        DemoOptions { rate_hz: 100.0, substeps: 10, fingertip_radius: 8.0 }
    }
}

/// The length of one contact's path on each surface while it rolled (Eq. 6-11: equal
/// for pure rolling).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollingPath {
    pub finger: Finger,
    /// Distance the contact travelled on the object (object frame, mm).
    pub on_object_mm: f64,
    /// Distance it travelled on the fingertip (tip frame, mm).
    pub on_tip_mm: f64,
}

impl RollingPath {
    /// |object − tip| / max(object, tip); 0 for a contact that did not move.
    pub fn mismatch(&self) -> f64 {
        let m = self.on_object_mm.max(self.on_tip_mm);
        if m == 0.0 {
            0.0
        } else {
            (self.on_object_mm - self.on_tip_mm).abs() / m
        }
    }
}

/// Figures of a demonstration run, for tests and the README.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DemoReport {
    /// Largest |distance of a touching true fingertip point from the surface − r| (mm).
    pub max_gap_mm: f64,
    /// Rolling path lengths per contact (sliding and airborne stretches excluded).
    pub rolling: Vec<RollingPath>,
    /// Largest tan ψ of a squeezing, non-sliding contact (to compare with μ).
    pub max_tan_psi: f64,
    /// Smallest and largest squeeze into the object of a gripping finger (mm).
    pub squeeze_range_mm: (f64, f64),
    /// Smallest distance between two fingertip points touching the object (mm; ≥ 2r
    /// means the fingertip caps do not overlap).
    pub min_tip_separation_mm: f64,
    /// Smallest distance of a non-touching fingertip point from the object surface (mm).
    pub min_free_clearance_mm: f64,
    /// Largest distance between a commanded tip and the tip its IK posture reaches (mm).
    pub max_ik_residual_mm: f64,
}

/// One demonstration: the scene, the measured hand per record, and the truth.
#[derive(Debug, Clone)]
pub struct Demo {
    /// Short name (`sphere`, `pencil`, `regrasp`, `slide`).
    pub name: String,
    /// One line on what the person does.
    pub description: String,
    /// The scene, with the object's true initial pose.
    pub scene: Scene,
    /// The measured (commanded) hand per glove record.
    pub motion: Motion,
    /// The object's true trajectory, one row per glove record.
    pub truth: Trajectory,
    /// The true fingertip points per record (thumb first): where the tracker's virtual
    /// fingertips should be.
    pub true_tips: Vec<[Point3<f64>; 5]>,
    /// The true hand's joints per record.
    pub true_joints: Vec<HandJoints>,
    pub report: DemoReport,
}

impl Demo {
    /// The truth file ([`waldo_scene::truth`]): the trajectory's columns, then the true
    /// fingertip points.
    pub fn truth_csv_string(&self) -> String {
        waldo_scene::truth::truth_csv_string(&self.truth, &self.true_tips)
    }

    /// Write the truth file atomically.
    pub fn write_truth(&self, path: &std::path::Path) -> Result<(), GloveError> {
        Ok(waldo_scene::truth::write_truth(path, &self.truth, &self.true_tips)?)
    }
}

enum Mode {
    Roll,
    Slide { n0: Vector3<f64>, axis: Vector3<f64>, angle: f64, t0: f64, t1: f64 },
    Air { n0: Vector3<f64>, axis: Vector3<f64>, angle: f64, lift: f64, t0: f64, t1: f64 },
}

struct DigitState {
    finger: Finger,
    q: Vector4<f64>,
    axial: f64,
    mode: Mode,
    /// The last rolling contact (object frame, tip frame), for path lengths.
    last: Option<(Point3<f64>, Vector3<f64>)>,
    path: RollingPath,
}

/// Play a script on a wearer's true hand: the grasp candidates of [`crate::grasp`] in
/// order, the first that plays through (every pose reachable, joints in range).
pub(crate) fn play(script: &Script, model: &HandModel, opts: &DemoOptions) -> Result<Demo, GloveError> {
    check_inputs(model, opts)?;
    let grasps = crate::grasp::candidates(script, model, opts.fingertip_radius);
    let mut last = GloveError::Simulation(format!("{}: no grasp of the object suits this hand", script.name));
    for g in grasps.iter().take(MAX_GRASP_TRIES) {
        match run(script, g, model, opts) {
            Ok(d) => return Ok(d),
            Err(e) => last = e,
        }
    }
    Err(last)
}

/// Refuse a hand or options the scripts cannot use (instead of failing deep inside).
fn check_inputs(model: &HandModel, opts: &DemoOptions) -> Result<(), GloveError> {
    model.profile().validate()?;
    if thumb_mctwist_of(model.profile(), 0.0, 0.0).is_none() {
        return Err(GloveError::Simulation("the hand's thumb TR/ABD gain matrix is singular".into()));
    }
    if !(opts.rate_hz.is_finite()
        && opts.rate_hz > 0.0
        && opts.substeps > 0
        && opts.fingertip_radius.is_finite()
        && opts.fingertip_radius > 0.0)
    {
        return Err(GloveError::Simulation(format!("bad demonstration options {opts:?}")));
    }
    Ok(())
}

/// How many grasp candidates [`play`] tries.
const MAX_GRASP_TRIES: usize = 16;

/// Run a script from a grasp on a wearer's true hand.
pub(crate) fn run(script: &Script, grasp: &Grasp, model: &HandModel, opts: &DemoOptions) -> Result<Demo, GloveError> {
    let sim = |m: String| GloveError::Simulation(format!("{}: {m}", script.name));
    let ik = |what: String| move |source| GloveError::Ik { what: format!("{}: {what}", script.name), source };
    let r = opts.fingertip_radius;
    let surface = Surface::of(&script.shape).ok_or_else(|| sim("only spheres and cylinders can be scripted".into()))?;
    let initial = grasp.initial;
    // The true pose is the scripted one right-multiplied by an offset K (object frame),
    // P(t) = S(t) K: K is the identity until a two-digit hold removes a spin (below).
    let scripted = |t: f64| wave_pose(&initial, &script.waves, t);
    let mut offset: Option<Isometry3<f64>> = None;
    let truth_at = |t: f64, offset: &Option<Isometry3<f64>>| match offset {
        None => scripted(t),
        Some(k) => unit_rotation(scripted(t) * k),
    };
    let limits = FingerLimits::default();
    let mut data = HandData::new();
    let thumb_opts = ThumbIkOptions::default();

    // Initial contacts: the grasp's postures (the tips at distance r from the surface).
    let mut digits: Vec<DigitState> = Vec::new();
    let mut thumb_ref = thumb_q(&script.thumb_reference);
    for (c, q) in script.contacts.iter().zip(&grasp.q) {
        if c.finger == Finger::Thumb {
            thumb_ref = *q;
        }
        digits.push(DigitState {
            finger: c.finger,
            q: *q,
            axial: c.axial,
            mode: Mode::Roll,
            last: None,
            path: RollingPath { finger: c.finger, on_object_mm: 0.0, on_tip_mm: 0.0 },
        });
    }
    let roll = Rolling { model, surface, r, thumb_ref, thumb_pull: 0.5, stab: 20.0 };

    let n_rec = (script.duration * opts.rate_hz).round() as usize + 1;
    let steps_per_s = opts.rate_hz * opts.substeps as f64;
    let h = 1.0 / steps_per_s;
    let time_of = |step: usize| step as f64 / steps_per_s;
    let step_of = |t: f64| (t * steps_per_s).round() as usize;

    let mut report = DemoReport {
        max_gap_mm: 0.0,
        rolling: Vec::new(),
        max_tan_psi: 0.0,
        squeeze_range_mm: (f64::INFINITY, 0.0),
        min_tip_separation_mm: f64::INFINITY,
        min_free_clearance_mm: f64::INFINITY,
        max_ik_residual_mm: 0.0,
    };
    let mut motion = Motion::default();
    let mut truth = Trajectory { rows: Vec::with_capacity(n_rec) };
    let mut true_tips = Vec::with_capacity(n_rec);
    let mut true_joints = Vec::with_capacity(n_rec);
    let mut contact_flag = [false; 5];
    for d in &digits {
        contact_flag[d.finger.index()] = true;
    }

    for k in 0..n_rec {
        if k > 0 {
            for j in 0..opts.substeps {
                let step = (k - 1) * opts.substeps + j;
                let t = time_of(step);
                // Enter and leave phases on the step grid.
                let p0 = truth_at(t, &offset);
                let radials: Vec<Vector3<f64>> = digits
                    .iter()
                    .map(|d| roll.contact(d.finger, &d.q, &p0).map(|cp| radial(&surface, &cp.on_object)))
                    .collect::<Result<_, _>>()
                    .map_err(sim)?;
                for (i, c) in script.contacts.iter().enumerate() {
                    for ph in &c.phases {
                        if step == step_of(ph.t0) {
                            let (away_from, angle) = match ph.kind {
                                PhaseKind::Slide { away_from, angle } | PhaseKind::Regrasp { away_from, angle, .. } => {
                                    (away_from, angle)
                                }
                            };
                            let other = script
                                .contacts
                                .iter()
                                .position(|c| c.finger == away_from)
                                .ok_or_else(|| sim(format!("the {away_from} does not touch the object")))?;
                            let n0 = radials[i];
                            let axis = radials[other].cross(&n0).normalize();
                            digits[i].mode = match ph.kind {
                                PhaseKind::Slide { .. } => Mode::Slide { n0, axis, angle, t0: ph.t0, t1: ph.t1 },
                                PhaseKind::Regrasp { lift, .. } => {
                                    Mode::Air { n0, axis, angle, lift, t0: ph.t0, t1: ph.t1 }
                                }
                            };
                            digits[i].last = None;
                        }
                        if step == step_of(ph.t1) {
                            digits[i].mode = Mode::Roll;
                            digits[i].last = None;
                        }
                    }
                }
                // The object's motion over the substep: the scripted one, except that an
                // object held by two digits does not spin about the line through their
                // fingertip points (see `spin_free`).
                let held: Vec<Point3<f64>> = digits
                    .iter()
                    .filter(|d| !matches!(d.mode, Mode::Air { .. }))
                    .map(|d| tip_motion(model, d.finger, &d.q).tip)
                    .collect();
                let spin = match held[..] {
                    [a, b] => SpinFree::new(&scripted, t, h, &p0, &a, &b),
                    _ => None,
                };
                let pose = |tau: f64| match &spin {
                    Some(sf) => sf.at(&scripted(tau)),
                    None => truth_at(tau, &offset),
                };
                // Roll the rolling digits, place the others.
                let rolling: Vec<usize> = (0..digits.len()).filter(|&i| matches!(digits[i].mode, Mode::Roll)).collect();
                let fingers: Vec<Finger> = rolling.iter().map(|&i| digits[i].finger).collect();
                let mut qs: Vec<Vector4<f64>> = rolling.iter().map(|&i| digits[i].q).collect();
                roll.rk4_step(&pose, t, h, &fingers, &mut qs).map_err(sim)?;
                for (slot, &i) in rolling.iter().enumerate() {
                    digits[i].q = qs[slot];
                }
                let t1 = time_of(step + 1);
                let p1 = pose(t1);
                if spin.is_some() {
                    offset = Some(unit_rotation(scripted(t1).inverse() * p1));
                }
                for d in digits.iter_mut() {
                    let target = match d.mode {
                        Mode::Roll => None,
                        Mode::Slide { n0, axis, angle, t0, t1: te } => {
                            let n = UnitQuaternion::from_scaled_axis(axis * (angle * ramp((t1 - t0) / (te - t0)))) * n0;
                            Some(p1 * surface.offset_point(&n, d.axial, r))
                        }
                        Mode::Air { n0, axis, angle, lift, t0, t1: te } => {
                            let tau = (t1 - t0) / (te - t0);
                            let n = UnitQuaternion::from_scaled_axis(axis * (angle * ramp(tau))) * n0;
                            let up = lift * (std::f64::consts::PI * tau.clamp(0.0, 1.0)).sin().powi(2);
                            Some(p1 * surface.offset_point(&n, d.axial, r + up))
                        }
                    };
                    if let Some(tip) = target {
                        d.q = match d.finger.parallel_index() {
                            None => {
                                let (reference, _, _) = thumb_joints(model, &d.q);
                                thumb_q(
                                    &thumb_ik(model, &tip, &reference, &thumb_opts, &mut data)
                                        .map_err(ik("the scripted thumb".into()))?
                                        .joints,
                                )
                            }
                            Some(_) => finger_q(
                                &finger_ik(model, d.finger, &tip, d.q[0])
                                    .map_err(ik(format!("the scripted {}", d.finger)))?
                                    .joints,
                            ),
                        };
                    }
                }
                // Path lengths and gaps of the rolling contacts.
                for d in digits.iter_mut() {
                    if let Mode::Roll = d.mode {
                        let cp = roll.contact(d.finger, &d.q, &p1).map_err(sim)?;
                        report.max_gap_mm = report.max_gap_mm.max(cp.gap.abs());
                        if let Some((o, tp)) = d.last {
                            d.path.on_object_mm += (cp.on_object - o).norm();
                            d.path.on_tip_mm += (cp.on_tip - tp).norm();
                        }
                        d.last = Some((cp.on_object, cp.on_tip));
                    }
                }
            }
        }
        let t = k as f64 / opts.rate_hz;
        let p = truth_at(t, &offset);
        let placed = Placed { surface: &surface, pose: &p };
        // The true hand.
        let mut joints = script.rest;
        for d in &digits {
            match d.finger.parallel_index() {
                None => joints.thumb = thumb_joints(model, &d.q).0,
                Some(i) => joints.fingers[i] = finger_joints(&d.q),
            }
            let ok = match d.finger.parallel_index() {
                None => thumb_in_range(&joints.thumb),
                Some(i) => limits.violations(&joints.fingers[i]).is_empty(),
            };
            if !ok {
                let q = d.q;
                return Err(sim(format!(
                    "the true {} leaves its joint ranges at t = {t:.2} s (q = {:.3}, {:.3}, {:.3}, {:.3})",
                    d.finger, q[0], q[1], q[2], q[3]
                )));
            }
        }
        // The unsensed joints (the pinky's abduction, the thumb's MCtwist) as the sensor
        // model of the true profile makes them, so noise-free records decode to this hand.
        let joints = canonical(model, &joints).map_err(sim)?;
        forward_kinematics(model, &mut data, &joints);
        let tips = data.tips();
        let mut normals = [Vector3::zeros(); 5];
        let mut touching = [false; 5];
        for d in &digits {
            let (n, gap) =
                placed.normal_and_distance(&tips[d.finger.index()]).ok_or_else(|| sim("a tip at the centre".into()))?;
            normals[d.finger.index()] = n;
            touching[d.finger.index()] = (gap - r).abs() < 1e-6;
            if touching[d.finger.index()]
                && !surface.in_contact_band(&p.inverse_transform_point(&(tips[d.finger.index()] - n * r)))
            {
                return Err(sim(format!("the {} contact left the object's surface at t = {t:.2} s", d.finger)));
            }
        }
        for f in Finger::ALL {
            if !touching[f.index()] {
                if let Some((_, gap)) = placed.normal_and_distance(&tips[f.index()]) {
                    report.min_free_clearance_mm = report.min_free_clearance_mm.min(gap);
                    let scripted = script.contacts.iter().any(|c| c.finger == f);
                    if !scripted && gap <= 2.0 * r {
                        return Err(sim(format!(
                            "the resting {f} comes within {gap:.1} mm of the object at t = {t:.2} s"
                        )));
                    }
                }
            }
            for g in Finger::ALL {
                if g > f && touching[f.index()] && touching[g.index()] {
                    report.min_tip_separation_mm =
                        report.min_tip_separation_mm.min((tips[f.index()] - tips[g.index()]).norm());
                }
            }
        }
        // The grip squeeze (only touching fingers can carry it).
        let chords: Vec<Chord> =
            script.chords.iter().map(|c| Chord { a: c.a, b: c.b, mm: c.value(t) }).filter(|c| c.mm > 0.0).collect();
        for c in &chords {
            if !(touching[c.a.index()] && touching[c.b.index()]) {
                return Err(sim(format!(
                    "a squeeze between the {} and the {} while one is off the object at t = {t:.2} s (touching {touching:?})",
                    c.a, c.b
                )));
            }
        }
        let w = squeeze(&tips, &normals, &chords, script.push, drag(script, t, &normals))
            .map_err(|m| sim(format!("{m} at t = {t:.2} s")))?;
        for f in Finger::ALL {
            let wi = w[f.index()];
            if wi.norm() > 0.0 {
                let push = -wi.dot(&normals[f.index()]);
                report.squeeze_range_mm.0 = report.squeeze_range_mm.0.min(push);
                report.squeeze_range_mm.1 = report.squeeze_range_mm.1.max(push);
                if script.push.map(|p| p.finger) != Some(f) {
                    report.max_tan_psi = report.max_tan_psi.max(tan_psi(&wi, &normals[f.index()]));
                }
            }
        }
        // The commanded hand: IK of the commanded tips, the thumb nearest its true posture.
        let mut commanded = joints;
        for d in &digits {
            let f = d.finger;
            let wi = w[f.index()];
            if wi.norm() == 0.0 {
                continue;
            }
            let tip = tips[f.index()] + wi;
            match f.parallel_index() {
                None => {
                    let ik = thumb_ik(model, &tip, &joints.thumb, &thumb_opts, &mut data)
                        .map_err(ik(format!("commanded hand at t = {t:.2} s")))?;
                    commanded.thumb = ik.joints;
                }
                Some(i) => {
                    commanded.fingers[i] = finger_ik(model, f, &tip, joints.fingers[i].abd)
                        .map_err(ik(format!("commanded hand at t = {t:.2} s")))?
                        .joints;
                }
            }
        }
        let commanded = canonical(model, &commanded).map_err(sim)?;
        forward_kinematics(model, &mut data, &commanded);
        let cmd_tips = data.tips();
        for f in Finger::ALL {
            let want = tips[f.index()] + w[f.index()];
            report.max_ik_residual_mm = report.max_ik_residual_mm.max((cmd_tips[f.index()] - want).norm());
        }
        // Contact flags: the spec's hysteresis on the commanded tips (Sec. 6.3.2).
        for f in Finger::ALL {
            if let Some((_, gap)) = placed.normal_and_distance(&cmd_tips[f.index()]) {
                let i = f.index();
                if !contact_flag[i] && gap <= r {
                    contact_flag[i] = true;
                } else if contact_flag[i] && gap > 2.0 * r {
                    contact_flag[i] = false;
                }
            }
        }
        let finite = |p: &Point3<f64>| p.iter().all(|v| v.is_finite());
        if !joints.is_finite() || !commanded.is_finite() || !tips.iter().all(finite) {
            return Err(sim(format!("a non-finite value at t = {t:.2} s")));
        }
        truth.rows.push(TrajectoryRow { t, pose: p, contacts: contact_flag });
        true_tips.push(tips);
        motion.postures.push(Posture { t, joints: commanded, pair: None, separation_mm: None });
        true_joints.push(joints);
    }
    report.rolling = digits.iter().map(|d| d.path).collect();
    let mut start = [false; 5];
    for c in &script.contacts {
        start[c.finger.index()] = true;
    }
    let scene = Scene {
        object: script.shape,
        pose: initial,
        fingertip_radius: r,
        friction: script.friction,
        stiffness: 1.0,
        contacts: Some(start),
    };
    Ok(Demo {
        name: script.name.into(),
        description: script.description.into(),
        scene,
        motion,
        truth,
        true_tips,
        true_joints,
        report,
    })
}

/// The motion over one integration substep [t, t + h] of an object held by two digits.
///
/// Two fingertips (spheres about their fingertip points) hold an object in every way but
/// one: turning it about the line through the two fingertip points keeps both at their
/// distance from the surface (a rotation about an axis through a point does not change
/// the point's distance from the object), so nothing the fingers do resists or causes
/// that spin, and a light object held so does not spin (the tracker's pose solve makes
/// the same choice for two contacts, Sec. 6.3.1). Over the substep the scripted
/// increment D(τ) = S(τ) S(t)⁻¹ keeps its rotation vector less the component along the
/// line (as it is at t), and moves the line's midpoint as the script does.
struct SpinFree {
    s0_inv: Isometry3<f64>,
    u: Vector3<f64>,
    mid: Point3<f64>,
    p0: Isometry3<f64>,
}

impl SpinFree {
    /// For fingertip points `a`, `b` and the pose `p0` at t; `None` when the scripted
    /// motion over the substep has no spin about their line to remove.
    fn new(
        scripted: &dyn Fn(f64) -> Isometry3<f64>,
        t: f64,
        h: f64,
        p0: &Isometry3<f64>,
        a: &Point3<f64>,
        b: &Point3<f64>,
    ) -> Option<Self> {
        let u = (b - a).try_normalize(1e-12)?;
        let s0_inv = scripted(t).inverse();
        if (scripted(t + h) * s0_inv).rotation.scaled_axis().dot(&u) == 0.0 {
            return None;
        }
        Some(SpinFree { s0_inv, u, mid: Point3::from((a.coords + b.coords) * 0.5), p0: *p0 })
    }

    /// The true pose at τ in the substep, from the scripted pose S(τ).
    fn at(&self, scripted_tau: &Isometry3<f64>) -> Isometry3<f64> {
        let d = scripted_tau * self.s0_inv;
        let phi = d.rotation.scaled_axis();
        let rot = UnitQuaternion::from_scaled_axis(phi - self.u * phi.dot(&self.u));
        let moved = d * self.mid;
        unit_rotation(Isometry3::from_parts(Translation3::from(moved.coords - rot * self.mid.coords), rot) * self.p0)
    }
}

/// The pose with its rotation renormalised (products of unit quaternions drift from
/// unit length by rounding, and the truth file keeps only unit ones bit for bit).
fn unit_rotation(p: Isometry3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(p.translation, UnitQuaternion::new_normalize(p.rotation.into_inner()))
}

/// The pusher's tangential squeeze at t (base frame, mm): Coulomb's kinetic friction
/// while it slides, μ times its normal push along its motion over the object (the
/// force on the cone's edge, Eq. 6-3), taken up in the [`GRIP_FADE`] before a slide
/// and let go in the one after while the finger sticks (inside the cone).
fn drag(script: &Script, t: f64, normals: &[Vector3<f64>; 5]) -> Vector3<f64> {
    let Some(p) = script.push else { return Vector3::zeros() };
    let Some(c) = script.contacts.iter().find(|c| c.finger == p.finger) else { return Vector3::zeros() };
    let mut best = (0.0, Vector3::zeros());
    for ph in &c.phases {
        let PhaseKind::Slide { away_from, angle } = ph.kind else { continue };
        let g = if t < ph.t0 {
            ramp((t - (ph.t0 - GRIP_FADE)) / GRIP_FADE)
        } else if t <= ph.t1 {
            1.0
        } else {
            1.0 - ramp((t - ph.t1) / GRIP_FADE)
        };
        if g > best.0 {
            // The slide turns the normal about n_other × n, by `angle` away from the other.
            let n = normals[p.finger.index()];
            let along = normals[away_from.index()].cross(&n).cross(&n) * angle.signum();
            best = (g, along.try_normalize(1e-12).unwrap_or_else(Vector3::zeros));
        }
    }
    best.1 * (script.friction * p.mm * best.0)
}

/// The object-frame outward direction of a surface point (sphere: from the centre;
/// cylinder: from the axis).
fn radial(surface: &Surface, p: &Point3<f64>) -> Vector3<f64> {
    match surface {
        Surface::Sphere { .. } => p.coords.normalize(),
        Surface::Cylinder { .. } => Vector3::new(p.x, p.y, 0.0).normalize(),
    }
}

/// The names of the scripted demonstrations, in file order.
pub const DEMO_NAMES: [&str; 4] = ["sphere", "pencil", "regrasp", "slide"];

/// (a) Sec. 6.4.2: a 50 mm sphere held by thumb, index and middle, rotated about y both
/// ways and translated in x and z, for 30 s.
pub fn sphere(model: &HandModel, opts: &DemoOptions) -> Result<Demo, GloveError> {
    play(&crate::scripts::sphere(), model, opts)
}

/// (b) A pencil (7 mm cylinder) pinched between the thumb's pad and the index's side and
/// rolled about its axis both ways while it moves across the fingertips.
pub fn pencil(model: &HandModel, opts: &DemoOptions) -> Result<Demo, GloveError> {
    play(&crate::scripts::pencil(), model, opts)
}

/// (c) A regrasp: the sphere in thumb, index and middle; the middle lifts off, moves and
/// lands on a new contact while thumb and index hold.
pub fn regrasp(model: &HandModel, opts: &DemoOptions) -> Result<Demo, GloveError> {
    play(&crate::scripts::regrasp(), model, opts)
}

/// (d) A slide: the sphere held still by thumb and index; the middle slides along its
/// surface and back, pushing along its normal.
pub fn slide(model: &HandModel, opts: &DemoOptions) -> Result<Demo, GloveError> {
    play(&crate::scripts::slide(), model, opts)
}

/// Every demonstration, in [`DEMO_NAMES`] order.
pub fn all(model: &HandModel, opts: &DemoOptions) -> Result<Vec<Demo>, GloveError> {
    crate::scripts::all().iter().map(|s| play(s, model, opts)).collect()
}
