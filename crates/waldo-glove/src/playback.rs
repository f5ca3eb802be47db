//! Playing a script on the wearer's true hand, from a grasp: named stages over
//! ([`Player`], [`PlayState`]), in the manner of the tracker's step. Playing makes the
//! script physical:
//!
//! 1. the true fingertips roll on the object without slipping (the fine-step
//!    integration of the `rolling` module), or follow their scripted path while sliding
//!    or in the air; an object held by two digits only does not spin about the line
//!    through their fingertip points (nothing the fingers do resists or drives that
//!    spin), so the scripted rotation loses that component (`SpinFree`);
//! 2. the measured (commanded) fingertips are the true ones pushed into the object by a
//!    grip squeeze whose forces and moments balance (the `grip` module), so the true pose
//!    is the equilibrium of the tracker's virtual springs (Eq. 6-1, 6-2); a sliding
//!    finger drags with Coulomb's kinetic friction, its force on the cone's edge, and
//!    the holding fingers' pads carry the drag;
//! 3. the commanded joints come from the inverse kinematics of the commanded tips
//!    (Sec. 4.3; the thumb nearest its true posture), and the glove records from the
//!    wearer's sensor model.
//!
//! | stage | when | in ⇒ out | thesis |
//! |---|---|---|---|
//! | [`start`] | once | grasp ⇒ the contact digits at its postures, rolling; the rolling integrator | 6.4.1 |
//! | [`enter_phases`] | each substep | step, contacts at t ⇒ digits that start or end a slide or a regrasp | 6.3.2, 6.3.3 |
//! | [`spin_free`] | each substep | the scripted motion, the held fingertips at t ⇒ the object's true motion over the substep | 6.3.1 |
//! | [`roll_tips`] | each substep | rolling digits at t, the object's motion ⇒ their q at t + h, the pose at t + h | 6.3.4 |
//! | [`follow_paths`] | each substep | the pose at t + h ⇒ sliding and airborne digits at their scripted points | 6.3.2, 6.3.3 |
//! | [`measure_rolling`] | each substep | rolling contacts at t + h ⇒ their path lengths on both surfaces, gaps | Eq. 6-11 |
//! | [`true_hand`] | each record | digits' q ⇒ true joints (checked in range), true fingertip points | 4.1 |
//! | [`touch`] | each record | true tips, the object's pose ⇒ normals, touching digits; clearances | 6.2 |
//! | [`grip_squeeze`] | each record | touching tips, normals ⇒ each tip's squeeze (balanced), friction use | Eq. 6-1..6-3 |
//! | [`commanded_hand`] | each record | true joints, squeezed tips ⇒ commanded joints by IK, commanded tips | 4.3 |
//! | [`contact_flags`] | each record | commanded tips, the object's pose ⇒ contact flags by hysteresis | 6.3.2 |
//! | [`record`] | each record | pose, flags, true and commanded hands ⇒ a truth row, a posture; checked finite | |
//! | [`finish`] | once | the records ⇒ the [`Demo`]: scene, motion, truth, report | |
//!
//! [`run`] drives them: a record's substeps (of the fine step h) carry the digits from the
//! last record's time to this one's, then the record's stages read them.
//!
//! The truth is a trajectory CSV with the true fingertip points as further columns (the
//! truth CSV of `docs/formats.md`); `contact_*` follows the scene's contact hysteresis
//! (`docs/formats.md`, Sec. 6.3.2) applied to the commanded tips and the true object,
//! i.e. what a perfect tracker reports.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3, Vector4};
use waldo_hand::{
    forward_kinematics, thumb_mctwist_of, Finger, FingerLimits, HandData, HandJoints, HandModel, IkError,
    ThumbIkOptions,
};

use crate::digit::{finger_q, thumb_q};
use crate::error::GloveError;
use crate::grasp::Grasp;
use crate::grip::{squeeze, tan_psi, Chord};
use crate::hand::thumb_in_range;
use crate::rolling::{tip_motion, Rolling};
use crate::script::{drag, in_contact_band, offset_point, radial, ramp, scriptable, wave_pose, PhaseKind, Script};
use crate::simulated::{Motion, Posture};
use crate::spin::{unit_rotation, SpinFree};
use crate::true_hand::{HandQuirks, PinkyWander, TrueHand};
use waldo_scene::{Scene, Surface, Trajectory, TrajectoryRow};

/// Options of a demonstration run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemoOptions {
    /// Glove record rate (Hz).
    pub rate_hz: f64,
    /// Integration substeps per record (10 at 100 Hz: a 1 ms step).
    pub substeps: usize,
    /// Fingertip radius r (mm).
    pub fingertip_radius: f64,
    /// How the person's squeeze varies over the grasp (none: the script's own).
    pub squeeze: Option<SqueezeVariation>,
    /// Where the person's hand departs from the model's kinematics in this grasp (the
    /// model's own hand by default).
    pub hand: HandQuirks,
    /// The little finger's own abduction over the grasp (none: it moves with the ring's).
    pub pinky: Option<PinkyWander>,
}

impl Default for DemoOptions {
    fn default() -> Self {
        DemoOptions {
            rate_hz: 100.0,
            substeps: 10,
            fingertip_radius: 8.0,
            squeeze: None,
            hand: HandQuirks::model(),
            pinky: None,
        }
    }
}

/// A person's grip squeeze is not the script's: it is firmer or looser from one grasp
/// to the next and wanders slowly while holding. The whole squeeze (every chord, push
/// and drag) is scaled by one positive factor at each record, which keeps it balanced
/// (zero net force and moment, so the object's true motion is unchanged) and keeps each
/// contact's friction use tan ψ; only how far the measured fingertips sit inside the
/// object changes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SqueezeVariation {
    /// This grasp's squeeze relative to the script's.
    pub factor: f64,
    /// Relative amplitude of the slow wander (three sines of 0.3–1.4 Hz, weights 0.5,
    /// 0.3, 0.2, so |wander| ≤ this).
    pub wander: f64,
    /// The sines' phases (rad).
    pub phases: [f64; 3],
}

impl SqueezeVariation {
    /// The squeeze factor at time t (s), never below a tenth of `factor`.
    pub fn at(&self, t: f64) -> f64 {
        use std::f64::consts::TAU;
        let [a, b, c] = self.phases;
        let w = 0.5 * (TAU * 0.31 * t + a).sin() + 0.3 * (TAU * 0.73 * t + b).sin() + 0.2 * (TAU * 1.37 * t + c).sin();
        self.factor * (1.0 + self.wander * w).max(0.1)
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

/// Play a script on a wearer's true hand: the grasp candidates of [`crate::grasp`] in
/// order, the first that plays through (every pose reachable, joints in range).
pub(crate) fn play(script: &Script, model: &HandModel, opts: &DemoOptions) -> Result<Demo, GloveError> {
    check_inputs(model, opts)?;
    let hand = TrueHand::new(model, opts.hand);
    let grasps = crate::grasp::candidates(script, hand, opts.fingertip_radius);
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

/// Run a script from a grasp on a wearer's true hand: the stages of the table above.
pub(crate) fn run(script: &Script, grasp: &Grasp, model: &HandModel, opts: &DemoOptions) -> Result<Demo, GloveError> {
    let (p, mut s) = start(script, grasp, TrueHand::new(model, opts.hand), opts)?;
    for k in 0..p.records {
        // The substeps from the last record to this one.
        if k > 0 {
            for j in 0..opts.substeps {
                let step = (k - 1) * opts.substeps + j;
                let t = p.time_of(step);
                let p0 = p.true_pose(t, &s.offset);
                enter_phases(&p, &mut s, step, &p0)?;
                let spin = spin_free(&p, &s, t, &p0);
                let p1 = roll_tips(&p, &mut s, step, spin.as_ref())?;
                follow_paths(&p, &mut s, step, &p1)?;
                measure_rolling(&p, &mut s, &p1)?;
            }
        }
        // The record: the object's true pose, the true and the commanded hands.
        let t = k as f64 / opts.rate_hz;
        let pose = p.true_pose(t, &s.offset);
        let (joints, tips) = true_hand(&p, &mut s, t)?;
        let (normals, touching) = touch(&p, &mut s, t, &pose, &tips)?;
        let w = grip_squeeze(&p, &mut s, t, &tips, &normals, &touching)?;
        let (commanded, cmd_tips) = commanded_hand(&p, &mut s, t, &joints, &tips, &w)?;
        contact_flags(&p, &mut s, &pose, &cmd_tips);
        record(&p, &mut s, t, pose, joints, commanded, tips)?;
    }
    Ok(finish(&p, s))
}

/// What stays fixed while a script plays.
struct Player<'a> {
    script: &'a Script,
    /// The wearer's true hand: the model's kinematics with the hand's departures.
    hand: TrueHand<'a>,
    /// Fingertip radius r.
    r: f64,
    /// The object's pose at the start (the grasp's).
    initial: Isometry3<f64>,
    roll: Rolling<'a>,
    limits: FingerLimits,
    thumb_opts: ThumbIkOptions,
    /// Glove records of the demonstration.
    records: usize,
    /// Substeps per second and the substep h (s).
    steps_per_s: f64,
    h: f64,
    /// The person's squeeze variation.
    squeeze: Option<SqueezeVariation>,
    /// The little finger's own abduction.
    pinky: Option<PinkyWander>,
}

impl Player<'_> {
    fn sim(&self, m: String) -> GloveError {
        GloveError::Simulation(format!("{}: {m}", self.script.name))
    }

    fn ik(&self, what: String) -> impl FnOnce(IkError) -> GloveError + '_ {
        move |source| GloveError::Ik { what: format!("{}: {what}", self.script.name), source }
    }

    /// The little finger's own abduction at t (rad).
    fn pinky_at(&self, t: f64) -> f64 {
        self.pinky.map_or(0.0, |w| w.at(t))
    }

    fn time_of(&self, step: usize) -> f64 {
        step as f64 / self.steps_per_s
    }

    fn step_of(&self, t: f64) -> usize {
        (t * self.steps_per_s).round() as usize
    }

    /// The scripted pose S(t).
    fn scripted(&self, t: f64) -> Isometry3<f64> {
        wave_pose(&self.initial, &self.script.waves, t)
    }

    /// The true pose P(t) = S(t) K, the scripted one right-multiplied by an offset K
    /// (object frame): K is the identity until a two-digit hold removes a spin.
    fn true_pose(&self, t: f64, offset: &Option<Isometry3<f64>>) -> Isometry3<f64> {
        match offset {
            None => self.scripted(t),
            Some(k) => unit_rotation(self.scripted(t) * k),
        }
    }
}

/// What a contact digit is doing.
enum Mode {
    Roll,
    Slide { n0: Vector3<f64>, axis: Vector3<f64>, angle: f64, t0: f64, t1: f64 },
    Air { n0: Vector3<f64>, axis: Vector3<f64>, angle: f64, lift: f64, t0: f64, t1: f64 },
}

/// A contact digit of the script (in the script's contact order).
struct DigitState {
    finger: Finger,
    q: Vector4<f64>,
    axial: f64,
    mode: Mode,
    /// The last rolling contact (object frame, tip frame), for path lengths.
    last: Option<(Point3<f64>, Vector3<f64>)>,
    path: RollingPath,
}

/// What the stages carry from one to the next.
struct PlayState {
    digits: Vec<DigitState>,
    /// The offset K of the true pose (see [`Player::true_pose`]).
    offset: Option<Isometry3<f64>>,
    data: HandData,
    /// The contact flags of the last record (the hysteresis's state).
    contact_flag: [bool; 5],
    report: DemoReport,
    motion: Motion,
    truth: Trajectory,
    true_tips: Vec<[Point3<f64>; 5]>,
    true_joints: Vec<HandJoints>,
}

/// The start: (script, grasp) ⇒ (the contact digits at the grasp's postures, rolling;
/// the rolling integrator). The tips are at distance r from the surface, every digit of
/// the script in contact (Sec. 6.4.1: the fingers placed in the grasp); the thumb's
/// reference for the integrator's null-space pull is its grasp posture.
fn start<'a>(
    script: &'a Script,
    grasp: &Grasp,
    hand: TrueHand<'a>,
    opts: &DemoOptions,
) -> Result<(Player<'a>, PlayState), GloveError> {
    let r = opts.fingertip_radius;
    if !scriptable(&script.shape) {
        return Err(GloveError::Simulation(format!("{}: only spheres and cylinders can be scripted", script.name)));
    }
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
    let roll = Rolling { hand, shape: script.shape, r, thumb_ref, thumb_pull: 0.5, stab: 20.0 };
    let records = (script.duration * opts.rate_hz).round() as usize + 1;
    let steps_per_s = opts.rate_hz * opts.substeps as f64;
    let player = Player {
        script,
        hand,
        r,
        initial: grasp.initial,
        roll,
        limits: FingerLimits::default(),
        thumb_opts: ThumbIkOptions::default(),
        records,
        steps_per_s,
        h: 1.0 / steps_per_s,
        squeeze: opts.squeeze,
        pinky: opts.pinky,
    };
    let mut contact_flag = [false; 5];
    for d in &digits {
        contact_flag[d.finger.index()] = true;
    }
    let report = DemoReport {
        max_gap_mm: 0.0,
        rolling: Vec::new(),
        max_tan_psi: 0.0,
        squeeze_range_mm: (f64::INFINITY, 0.0),
        min_tip_separation_mm: f64::INFINITY,
        min_free_clearance_mm: f64::INFINITY,
        max_ik_residual_mm: 0.0,
    };
    let state = PlayState {
        digits,
        offset: None,
        data: HandData::new(),
        contact_flag,
        report,
        motion: Motion::default(),
        truth: Trajectory { rows: Vec::with_capacity(records) },
        true_tips: Vec::with_capacity(records),
        true_joints: Vec::with_capacity(records),
    };
    Ok((player, state))
}

/// Phases: (step, contacts at t on the object at `p0`) ⇒ (each digit's mode). A digit
/// whose phase starts at this step slides over the surface (Sec. 6.3.3) or lifts off (a
/// regrasp, Sec. 6.3.2), moving along the great circle through its contact and another
/// digit's; one whose phase ends rolls again. Phases begin and end on the step grid.
fn enter_phases(p: &Player, s: &mut PlayState, step: usize, p0: &Isometry3<f64>) -> Result<(), GloveError> {
    let radials: Vec<Vector3<f64>> =
        s.digits.iter().map(|d| radial(&p.script.shape, &p.roll.contact(d.finger, &d.q, p0).on_object)).collect();
    let contacts = &p.script.contacts;
    for (i, c) in contacts.iter().enumerate() {
        for ph in &c.phases {
            if step == p.step_of(ph.t0) {
                let (away_from, angle) = match ph.kind {
                    PhaseKind::Slide { away_from, angle } | PhaseKind::Regrasp { away_from, angle, .. } => {
                        (away_from, angle)
                    }
                };
                let other = contacts
                    .iter()
                    .position(|c| c.finger == away_from)
                    .ok_or_else(|| p.sim(format!("the {away_from} does not touch the object")))?;
                let n0 = radials[i];
                let axis = radials[other].cross(&n0).normalize();
                s.digits[i].mode = match ph.kind {
                    PhaseKind::Slide { .. } => Mode::Slide { n0, axis, angle, t0: ph.t0, t1: ph.t1 },
                    PhaseKind::Regrasp { lift, .. } => Mode::Air { n0, axis, angle, lift, t0: ph.t0, t1: ph.t1 },
                };
                s.digits[i].last = None;
            }
            if step == p.step_of(ph.t1) {
                s.digits[i].mode = Mode::Roll;
                s.digits[i].last = None;
            }
        }
    }
    Ok(())
}

/// The object's motion: (scripted motion, fingertip points on the object at t) ⇒ (the
/// true motion over the substep [t, t + h]). The scripted one, except that an object
/// held by two digits does not spin about the line through their fingertip points
/// ([`SpinFree`]; `None`: the true pose follows the script and the offset K).
fn spin_free(p: &Player, s: &PlayState, t: f64, p0: &Isometry3<f64>) -> Option<SpinFree> {
    let held: Vec<Point3<f64>> = s
        .digits
        .iter()
        .filter(|d| !matches!(d.mode, Mode::Air { .. }))
        .map(|d| tip_motion(&p.hand, d.finger, &d.q).tip)
        .collect();
    match held[..] {
        [a, b] => SpinFree::new(&|t| p.scripted(t), t, p.h, p0, &a, &b),
        _ => None,
    }
}

/// Rolling: (rolling digits' q at t, the object's motion over the substep) ⇒ (their q
/// at t + h, the pose at t + h). One Runge–Kutta step of the no-slip constraint
/// (Sec. 6.3.4); after a spin-free hold, the offset K that continues the pose.
fn roll_tips(
    p: &Player,
    s: &mut PlayState,
    step: usize,
    spin: Option<&SpinFree>,
) -> Result<Isometry3<f64>, GloveError> {
    let t = p.time_of(step);
    let offset = s.offset;
    let pose = |tau: f64| match spin {
        Some(sf) => sf.at(&p.scripted(tau)),
        None => p.true_pose(tau, &offset),
    };
    let rolling: Vec<usize> = (0..s.digits.len()).filter(|&i| matches!(s.digits[i].mode, Mode::Roll)).collect();
    let fingers: Vec<Finger> = rolling.iter().map(|&i| s.digits[i].finger).collect();
    let mut qs: Vec<Vector4<f64>> = rolling.iter().map(|&i| s.digits[i].q).collect();
    p.roll.rk4_step(&pose, t, p.h, &fingers, &mut qs).map_err(|m| p.sim(m))?;
    for (slot, &i) in rolling.iter().enumerate() {
        s.digits[i].q = qs[slot];
    }
    let t1 = p.time_of(step + 1);
    let p1 = pose(t1);
    if spin.is_some() {
        s.offset = Some(unit_rotation(p.scripted(t1).inverse() * p1));
    }
    Ok(p1)
}

/// Scripted paths: (pose at t + h) ⇒ (q of the sliding and airborne digits). A sliding
/// digit at its scripted point on the surface, its normal turned along its great circle
/// (Sec. 6.3.3); an airborne one lifted above it (a regrasp, Sec. 6.3.2); by IK, the
/// thumb nearest its current posture.
fn follow_paths(p: &Player, s: &mut PlayState, step: usize, p1: &Isometry3<f64>) -> Result<(), GloveError> {
    let (hand, r) = (p.hand, p.r);
    let t1 = p.time_of(step + 1);
    for d in s.digits.iter_mut() {
        let target = match d.mode {
            Mode::Roll => None,
            Mode::Slide { n0, axis, angle, t0, t1: te } => {
                let n = UnitQuaternion::from_scaled_axis(axis * (angle * ramp((t1 - t0) / (te - t0)))) * n0;
                Some(p1 * offset_point(&p.script.shape, &n, d.axial, r))
            }
            Mode::Air { n0, axis, angle, lift, t0, t1: te } => {
                let tau = (t1 - t0) / (te - t0);
                let n = UnitQuaternion::from_scaled_axis(axis * (angle * ramp(tau))) * n0;
                let up = lift * (std::f64::consts::PI * tau.clamp(0.0, 1.0)).sin().powi(2);
                Some(p1 * offset_point(&p.script.shape, &n, d.axial, r + up))
            }
        };
        if let Some(tip) = target {
            d.q = match d.finger.parallel_index() {
                None => {
                    let (reference, _, _) = hand.thumb_joints(&d.q);
                    thumb_q(
                        &hand
                            .thumb_ik(&tip, &reference, &p.thumb_opts, &mut s.data)
                            .map_err(p.ik("the scripted thumb".into()))?
                            .joints,
                    )
                }
                Some(_) => finger_q(
                    &hand.finger_ik(d.finger, &tip, d.q[0]).map_err(p.ik(format!("the scripted {}", d.finger)))?.joints,
                ),
            };
        }
    }
    Ok(())
}

/// Path lengths: (rolling contacts at t + h) ⇒ (their paths on the object and on the
/// fingertip, equal for pure rolling (Eq. 6-11); the largest gap from r).
fn measure_rolling(p: &Player, s: &mut PlayState, p1: &Isometry3<f64>) -> Result<(), GloveError> {
    for d in s.digits.iter_mut() {
        if let Mode::Roll = d.mode {
            let cp = p.roll.contact(d.finger, &d.q, p1);
            s.report.max_gap_mm = s.report.max_gap_mm.max(cp.gap.abs());
            if let Some((o, tp)) = d.last {
                d.path.on_object_mm += (cp.on_object - o).norm();
                d.path.on_tip_mm += (cp.on_tip - tp).norm();
            }
            d.last = Some((cp.on_object, cp.on_tip));
        }
    }
    Ok(())
}

/// The true hand: (digits' q) ⇒ (true joints, true fingertip points, Sec. 4.1). The
/// script's rest posture for the digits off the object; the unsensed joints (the
/// pinky's abduction, the thumb's MCtwist) as the sensor model of the true profile makes
/// them, so noise-free records decode to this hand; every joint checked in its range.
fn true_hand(p: &Player, s: &mut PlayState, t: f64) -> Result<(HandJoints, [Point3<f64>; 5]), GloveError> {
    let hand = p.hand;
    let mut joints = p.script.rest;
    // The fingers at rest curl at the hand's own ratios too.
    for (k, f) in joints.fingers.iter_mut().enumerate() {
        f.dij = hand.ratio(k) * f.pij;
    }
    for d in &s.digits {
        match d.finger.parallel_index() {
            None => joints.thumb = hand.thumb_joints(&d.q).0,
            Some(i) => joints.fingers[i] = hand.finger_joints(i, &d.q),
        }
        let ok = match d.finger.parallel_index() {
            None => thumb_in_range(&joints.thumb),
            Some(i) => p.limits.violations(&joints.fingers[i]).is_empty(),
        };
        if !ok {
            let q = d.q;
            return Err(p.sim(format!(
                "the true {} leaves its joint ranges at t = {t:.2} s (q = {:.3}, {:.3}, {:.3}, {:.3})",
                d.finger, q[0], q[1], q[2], q[3]
            )));
        }
    }
    let joints = hand.posture(&joints, p.pinky_at(t)).map_err(|m| p.sim(m))?;
    forward_kinematics(hand.model, &mut s.data, &joints);
    Ok((joints, s.data.tips()))
}

/// Touch: (true tips, the object's pose) ⇒ (outward normals, touching digits). A contact
/// digit touches when its fingertip point is at r from the surface (Sec. 6.2), its
/// contact within the surface's contact band; the fingers off the object keep their
/// clearance (a resting finger 2r away), the touching tips their separation.
fn touch(
    p: &Player,
    s: &mut PlayState,
    t: f64,
    pose: &Isometry3<f64>,
    tips: &[Point3<f64>; 5],
) -> Result<([Vector3<f64>; 5], [bool; 5]), GloveError> {
    let (shape, r, report) = (&p.script.shape, p.r, &mut s.report);
    let mut normals = [Vector3::zeros(); 5];
    let mut touching = [false; 5];
    for d in &s.digits {
        let at = shape.closest_posed(pose, &tips[d.finger.index()]);
        let (n, gap) = (at.normal, at.distance);
        normals[d.finger.index()] = n;
        touching[d.finger.index()] = (gap - r).abs() < 1e-6;
        if touching[d.finger.index()] && !in_contact_band(shape, pose, &(tips[d.finger.index()] - n * r)) {
            return Err(p.sim(format!("the {} contact left the object's surface at t = {t:.2} s", d.finger)));
        }
    }
    for f in Finger::ALL {
        if !touching[f.index()] {
            let gap = shape.sdf_posed(pose, &tips[f.index()]);
            report.min_free_clearance_mm = report.min_free_clearance_mm.min(gap);
            let scripted = p.script.contacts.iter().any(|c| c.finger == f);
            if !scripted && gap <= 2.0 * r {
                return Err(p.sim(format!("the resting {f} comes within {gap:.1} mm of the object at t = {t:.2} s")));
            }
        }
        for g in Finger::ALL {
            if g > f && touching[f.index()] && touching[g.index()] {
                report.min_tip_separation_mm =
                    report.min_tip_separation_mm.min((tips[f.index()] - tips[g.index()]).norm());
            }
        }
    }
    Ok((normals, touching))
}

/// The grip's squeeze: (touching tips, normals, t) ⇒ (each tip's squeeze w, commanded
/// minus true). The script's chords and push with zero net force and moment (the
/// springs' equilibrium, Eq. 6-1, 6-2), a sliding pusher's drag on its cone's edge
/// (Eq. 6-3); the friction use tan ψ and the squeeze range go to the report.
fn grip_squeeze(
    p: &Player,
    s: &mut PlayState,
    t: f64,
    tips: &[Point3<f64>; 5],
    normals: &[Vector3<f64>; 5],
    touching: &[bool; 5],
) -> Result<[Vector3<f64>; 5], GloveError> {
    let script = p.script;
    // Only touching fingers can carry the squeeze.
    let chords: Vec<Chord> =
        script.chords.iter().map(|c| Chord { a: c.a, b: c.b, mm: c.value(t) }).filter(|c| c.mm > 0.0).collect();
    for c in &chords {
        if !(touching[c.a.index()] && touching[c.b.index()]) {
            return Err(p.sim(format!(
                "a squeeze between the {} and the {} while one is off the object at t = {t:.2} s (touching {touching:?})",
                c.a, c.b
            )));
        }
    }
    let mut w = squeeze(tips, normals, &chords, script.push, drag(script, t, normals))
        .map_err(|m| p.sim(format!("{m} at t = {t:.2} s")))?;
    if let Some(v) = p.squeeze {
        let f = v.at(t);
        w.iter_mut().for_each(|wi| *wi *= f);
    }
    let report = &mut s.report;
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
    Ok(w)
}

/// The commanded hand: (true joints, true tips, squeeze w) ⇒ (commanded joints,
/// commanded tips). IK of the commanded tips tip + w (Sec. 4.3; the thumb nearest its
/// true posture), the unsensed joints from the sensor model; the IK's residual goes to
/// the report.
fn commanded_hand(
    p: &Player,
    s: &mut PlayState,
    t: f64,
    joints: &HandJoints,
    tips: &[Point3<f64>; 5],
    w: &[Vector3<f64>; 5],
) -> Result<(HandJoints, [Point3<f64>; 5]), GloveError> {
    let hand = p.hand;
    let mut commanded = *joints;
    for d in &s.digits {
        let f = d.finger;
        let wi = w[f.index()];
        if wi.norm() == 0.0 {
            continue;
        }
        let tip = tips[f.index()] + wi;
        match f.parallel_index() {
            None => {
                let ik = hand
                    .thumb_ik(&tip, &joints.thumb, &p.thumb_opts, &mut s.data)
                    .map_err(p.ik(format!("commanded hand at t = {t:.2} s")))?;
                commanded.thumb = ik.joints;
            }
            Some(i) => {
                commanded.fingers[i] = hand
                    .finger_ik(f, &tip, joints.fingers[i].abd)
                    .map_err(p.ik(format!("commanded hand at t = {t:.2} s")))?
                    .joints;
            }
        }
    }
    let commanded = hand.posture(&commanded, p.pinky_at(t)).map_err(|m| p.sim(m))?;
    forward_kinematics(hand.model, &mut s.data, &commanded);
    let cmd_tips = s.data.tips();
    for f in Finger::ALL {
        let want = tips[f.index()] + w[f.index()];
        s.report.max_ik_residual_mm = s.report.max_ik_residual_mm.max((cmd_tips[f.index()] - want).norm());
    }
    Ok((commanded, cmd_tips))
}

/// Contact flags: (commanded tips, the object's pose) ⇒ (contact flags). The hysteresis
/// of Sec. 6.3.2 (in at r, out beyond 2r) on the commanded tips: what a perfect tracker
/// reports.
fn contact_flags(p: &Player, s: &mut PlayState, pose: &Isometry3<f64>, cmd_tips: &[Point3<f64>; 5]) {
    let (r, flag) = (p.r, &mut s.contact_flag);
    for f in Finger::ALL {
        let gap = p.script.shape.sdf_posed(pose, &cmd_tips[f.index()]);
        let i = f.index();
        if !flag[i] && gap <= r {
            flag[i] = true;
        } else if flag[i] && gap > 2.0 * r {
            flag[i] = false;
        }
    }
}

/// The records: (pose, flags, true and commanded hands) ⇒ (a truth row, true tips and
/// joints, a commanded posture of the motion); every value checked finite.
fn record(
    p: &Player,
    s: &mut PlayState,
    t: f64,
    pose: Isometry3<f64>,
    joints: HandJoints,
    commanded: HandJoints,
    tips: [Point3<f64>; 5],
) -> Result<(), GloveError> {
    let finite = |p: &Point3<f64>| p.iter().all(|v| v.is_finite());
    if !joints.is_finite() || !commanded.is_finite() || !tips.iter().all(finite) {
        return Err(p.sim(format!("a non-finite value at t = {t:.2} s")));
    }
    s.truth.rows.push(TrajectoryRow { t, pose, contacts: s.contact_flag });
    s.true_tips.push(tips);
    s.motion.postures.push(Posture { t, joints: commanded, pair: None, separation_mm: None });
    s.true_joints.push(joints);
    Ok(())
}

/// The end: (records) ⇒ ([`Demo`]). The scene at the grasp's pose with the script's
/// digits in contact, the motion, the truth, the report with the rolling paths.
fn finish(p: &Player, s: PlayState) -> Demo {
    let script = p.script;
    let mut report = s.report;
    report.rolling = s.digits.iter().map(|d| d.path).collect();
    let mut start = [false; 5];
    for c in &script.contacts {
        start[c.finger.index()] = true;
    }
    let scene = Scene {
        object: script.shape,
        pose: p.initial,
        fingertip_radius: p.r,
        friction: script.friction,
        stiffness: 1.0,
        contacts: Some(start),
    };
    Demo {
        name: script.name.into(),
        description: script.description.into(),
        scene,
        motion: s.motion,
        truth: s.truth,
        true_tips: s.true_tips,
        true_joints: s.true_joints,
        report,
    }
}
