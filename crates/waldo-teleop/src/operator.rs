//! The simulated operator: a person wearing the glove (`waldo-glove`'s simulated wearer:
//! a true hand drawn within the biological ranges, the glove's noise and quantisation)
//! who feels the CyberGrasp's tension and acts on it, so that the loop is closed.
//!
//! The person pinches thumb against middle finger along one path of postures (open to
//! touching, joints interpolated; the true thumb–middle distance along it tabulated
//! once). What the person decides rests only on what a person has:
//!
//! - the tension the cables deliver to the fingers, felt after a reaction delay with a
//!   Weber fraction and an absolute floor of noise;
//! - their own finger separation, by proprioception, with a just-noticeable difference
//!   of 3 % (Tan et al., quoted in Sec. 5.1.2.1): each judgment carries Gaussian noise
//!   of 3 %/0.954, so that two separations 3 % apart are told apart 75 % of the time;
//! - the monitor's force reading (Sec. 5.1.2.2), the robot's sensed force shown at 10 Hz
//!   and seen after a visual delay;
//! - a small physiological tremor of the fingers.
//!
//! Never the robot's or the object's true state. [`Behaviour`] is what the person is
//! asked to do; [`OperatorSource`] streams the resulting glove records as a
//! [`GloveSource`], at the glove's rate, reading what the person feels from a shared
//! [`Feel`] that the servo writes.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::rolling::RollPath;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use waldo_glove::pinch::{self, PinchOptions};
use waldo_glove::{GloveSource, Imperfections, ProfileDraw, SourceError, TimedRecord, Wearer};
use waldo_hand::{
    forward_kinematics, joints_from_sensors, sensors_from_joints, Finger, FingerJoints, HandData, HandJoints,
    HandModel, ThumbJoints,
};

/// What a person feels and sees, written by the servo, read by the person (lock-free).
#[derive(Debug, Default)]
pub struct Feel {
    thumb: AtomicU64,
    middle: AtomicU64,
    display: AtomicU64,
    scene: AtomicU64,
    touching: std::sync::atomic::AtomicBool,
    over: std::sync::atomic::AtomicBool,
}

impl Feel {
    /// The delivered tensions (N) and the monitor's force reading (N).
    pub fn set(&self, thumb: f64, middle: f64, display: f64) {
        self.thumb.store(thumb.to_bits(), Ordering::Relaxed);
        self.middle.store(middle.to_bits(), Ordering::Relaxed);
        self.display.store(display.to_bits(), Ordering::Relaxed);
    }

    /// What the person sees of the object: its angle (rad; the knob's mark) and whether
    /// both fingertips touch it.
    pub fn set_scene(&self, angle: f64, touching: bool) {
        self.scene.store(angle.to_bits(), Ordering::Relaxed);
        self.touching.store(touching, Ordering::Relaxed);
    }

    pub fn scene(&self) -> (f64, bool) {
        (f64::from_bits(self.scene.load(Ordering::Relaxed)), self.touching.load(Ordering::Relaxed))
    }

    /// The experimenter ends the trial (the task is done, or failed): the person's
    /// glove stream ends.
    pub fn end_task(&self) {
        self.over.store(true, Ordering::Relaxed);
    }

    pub fn task_over(&self) -> bool {
        self.over.load(Ordering::Relaxed)
    }

    pub fn get(&self) -> (f64, f64, f64) {
        let f = |a: &AtomicU64| f64::from_bits(a.load(Ordering::Relaxed));
        (f(&self.thumb), f(&self.middle), f(&self.display))
    }
}

/// The person's perception and motor model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perception {
    /// Just-noticeable difference of finger separation (fraction, 75 % correct).
    pub separation_jnd: f64,
    /// Force perception: Weber fraction and absolute noise (N), per perceived sample.
    pub force_weber: f64,
    pub force_floor_n: f64,
    /// Reaction delays (s): haptic and visual.
    pub haptic_delay_s: f64,
    pub visual_delay_s: f64,
    /// The monitor's refresh (Hz).
    pub display_hz: f64,
    /// Tremor: standard deviation of the finger separation (mm) and its correlation
    /// time (s).
    pub tremor_mm: f64,
    pub tremor_s: f64,
}

impl Default for Perception {
    fn default() -> Self {
        Perception {
            separation_jnd: 0.03,
            force_weber: 0.07,
            force_floor_n: 0.05,
            haptic_delay_s: 0.1,
            visual_delay_s: 0.25,
            display_hz: 10.0,
            tremor_mm: 0.1,
            tremor_s: 0.1,
        }
    }
}

/// What the person is asked to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Behaviour {
    /// Grasp and release in cycles: close until contact is felt, squeeze to `target_n`
    /// felt, hold `hold_s`, open; without feedback, "just pinch as hard as possible"
    /// (Sec. 5.2.5) to touching fingers.
    Squeeze { target_n: f64, hold_s: f64 },
    /// Close until contact is felt, keep squeezing to `target_n`, and note the perceived
    /// separation at the moment of contact (size discrimination, Sec. 5.1.2.1).
    Size { target_n: f64 },
    /// Hold `target_n` as steadily as possible, on the felt tension when it is there and
    /// on the monitor (force regulation, Sec. 5.1.2.2).
    Regulate { target_n: f64 },
    /// Press into the object until `to_n` is felt, noting the felt force against the
    /// perceived separation (stiffness discrimination, Sec. 5.1.2.3).
    Press { to_n: f64 },
    /// Turn the knob clockwise by `turn_rad` between thumb and index (knob turning,
    /// Sec. 5.2.4.2), in strokes: close on the knob (with feedback until `target_n` is
    /// felt and held; without, "as hard as possible"), roll the pads past each other,
    /// open, roll back, again, until the knob is seen to have turned.
    Roll { target_n: f64, turn_rad: f64 },
    /// Grasp while [`Operator::grasp`] is set, open to `open_mm` while it is not (block
    /// stacking, Sec. 5.2.4.1: a task-level plan sets it). With feedback: close until
    /// contact is felt, then regulate the felt tension to `target_n`; without: close at
    /// full speed until the fingers touch ("just pinch as hard as possible").
    Grip { target_n: f64, open_mm: f64 },
}

/// The posture path of the pinch and its true separations.
#[derive(Debug, Clone)]
struct PinchPath {
    open: HandJoints,
    closed: HandJoints,
    /// True thumb–middle distance at a = k/(N−1), a from touching (0) to open (1).
    table: Vec<f64>,
}

const TABLE_N: usize = 201;

/// Joints interpolated from `a` (s = 0) to `b` (s = 1).
pub(crate) fn lerp(a: &HandJoints, b: &HandJoints, s: f64) -> HandJoints {
    let l = |x: f64, y: f64| x + (y - x) * s;
    let th = ThumbJoints {
        tr: l(a.thumb.tr, b.thumb.tr),
        abd: l(a.thumb.abd, b.thumb.abd),
        mctwist: l(a.thumb.mctwist, b.thumb.mctwist),
        mpj: l(a.thumb.mpj, b.thumb.mpj),
        ij: l(a.thumb.ij, b.thumb.ij),
    };
    let mut fingers = a.fingers;
    for k in 0..4 {
        let (p, q) = (a.fingers[k], b.fingers[k]);
        fingers[k] =
            FingerJoints { abd: l(p.abd, q.abd), mpj: l(p.mpj, q.mpj), pij: l(p.pij, q.pij), dij: l(p.dij, q.dij) };
    }
    HandJoints { thumb: th, fingers }
}

/// A posture as the true sensor model reproduces it (the unsensed MCtwist from TR, ABD).
pub(crate) fn canonical(model: &HandModel, j: &HandJoints) -> Option<HandJoints> {
    let s = sensors_from_joints(model.profile(), j, [0.0; 3]).ok()?;
    Some(joints_from_sensors(model.profile(), &s))
}

/// The two ends of a person's pinch of the thumb against `finger`: touching (one of the
/// wearer's own calibration pinches, `waldo-glove`, the one with the finger least
/// flexed, so the hand has room to open from it) and open (thumb and finger extended).
pub(crate) fn pinch_ends(
    wearer: &Wearer,
    model: &HandModel,
    finger: Finger,
) -> Result<(HandJoints, HandJoints), String> {
    let k = finger.parallel_index().ok_or("the thumb does not pinch itself")?;
    let opts = PinchOptions { poses_per_pair: 6, pairs: vec![finger], ..PinchOptions::default() };
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let set = pinch::calibration(wearer, &opts, &mut rng).map_err(|e| e.to_string())?;
    let closed = set
        .motion
        .postures
        .iter()
        .map(|p| p.joints)
        .min_by(|a, b| {
            let f = |j: &HandJoints| j.fingers[k].mpj + j.fingers[k].pij;
            f(a).total_cmp(&f(b))
        })
        .ok_or_else(|| format!("no pinch of thumb and {finger}"))?;
    let mut open = closed;
    open.thumb = ThumbJoints { tr: 0.25, abd: -0.1, mctwist: 0.0, mpj: 0.0, ij: 0.05 };
    open.fingers[k] = FingerJoints { abd: 0.0, mpj: 0.05, pij: 0.1, dij: 0.07 };
    let open = canonical(model, &open).ok_or("the open posture has no glove reading")?;
    Ok((closed, open))
}

impl PinchPath {
    fn new(wearer: &Wearer) -> Result<Self, String> {
        let model = HandModel::new(wearer.profile);
        let mut data = HandData::new();
        let (closed, open) = pinch_ends(wearer, &model, Finger::Middle)?;
        let mut table = Vec::with_capacity(TABLE_N);
        for k in 0..TABLE_N {
            let j = canonical(&model, &lerp(&closed, &open, k as f64 / (TABLE_N - 1) as f64))
                .ok_or("a pinch posture has no glove reading")?;
            forward_kinematics(&model, &mut data, &j);
            table.push((data.tip(Finger::Thumb) - data.tip(Finger::Middle)).norm());
        }
        // The separation must grow along the path for the person to move along it.
        for k in 1..TABLE_N {
            if table[k] < table[k - 1] {
                table[k] = table[k - 1] + 1e-6;
            }
        }
        Ok(PinchPath { open, closed, table })
    }

    /// The posture at true separation `s` (mm), clamped to the path.
    fn posture(&self, s: f64) -> HandJoints {
        let t = &self.table;
        let s = s.clamp(t[0], t[TABLE_N - 1]);
        let k = t.partition_point(|v| *v < s).clamp(1, TABLE_N - 1);
        let f = (s - t[k - 1]) / (t[k] - t[k - 1]);
        lerp(&self.closed, &self.open, ((k - 1) as f64 + f) / (TABLE_N - 1) as f64)
    }

    fn widest(&self) -> f64 {
        self.table[TABLE_N - 1]
    }
}

/// Samples kept for the reaction delays (at the glove's rate).
const HISTORY: usize = 64;

/// What the person judged during a run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Judgment {
    /// Perceived separation (mm) when contact was first felt.
    pub contact_mm: Option<f64>,
    /// Perceived separation (mm) when the target force was first felt.
    pub target_mm: Option<f64>,
}

/// The person: hand, perception, behaviour and state.
pub struct Operator {
    pub wearer: Wearer,
    pub perception: Perception,
    pub behaviour: Behaviour,
    /// Whether the cables render (the person knows whether the feedback is on).
    pub feedback: bool,
    path: PinchPath,
    rng: ChaCha8Rng,
    /// Intended true separation (mm), tremor (mm).
    sep: f64,
    tremor: f64,
    phase: Phase,
    phase_t: f64,
    /// Felt force and displayed force histories (ring at the glove rate).
    felt: [f64; HISTORY],
    seen: [f64; HISTORY],
    head: usize,
    last_display: (f64, f64),
    pub judgment: Judgment,
    /// The roll: the postures, the shear (mm), the knob's angle as seen (ring), the time
    /// the grip has been steady (s), the stroke's extent (mm).
    roll: Option<RollPath>,
    shear: f64,
    scene: [f64; HISTORY],
    steady_s: f64,
    stroke_mm: f64,
    /// The knob's angle and whether both fingertips touch it, as the servo last showed
    /// them; and the touching as seen (ring).
    pub scene_now: (f64, bool),
    touch_seen: [bool; HISTORY],
    /// The person has finished the task (the source ends).
    pub finished: bool,
    /// [`Behaviour::Grip`]: whether the person means to hold the object.
    pub grasp: bool,
    /// The tension the person felt at the last step (delayed, with noise; N).
    pub felt_n: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Opening,
    Closing,
    Holding,
    /// The roll: the grip settling, a stroke, the task seen done.
    Gripping,
    Stroke,
    Done,
}

/// Closing speed (mm/s) before contact and the felt force taken as contact (N).
const CLOSE_MM_S: f64 = 30.0;
const CONTACT_N: f64 = 0.4;
/// Force regulation: separation rate per newton of error (mm/s/N), speed limit (mm/s).
const REGULATE_GAIN: f64 = 12.0;
const MAX_SPEED_MM_S: f64 = 60.0;
/// The roll: the separation the person opens to around the knob (its 50 mm and room
/// either side, mm), the shear speed of a stroke and of the return (mm/s), how long the
/// felt grip must stay within a quarter of its target before a stroke (s), the noise of
/// the knob's angle as seen (rad).
const ROLL_OPEN_MM: f64 = 64.0;
const STROKE_MM_S: f64 = 8.0;
const RETURN_MM_S: f64 = 30.0;
const GRIP_STEADY_S: f64 = 0.3;
const SEEN_ANGLE_RAD: f64 = 0.035;
/// Without feedback: how much further the person closes the fingers once the robot's
/// are seen to touch the knob, to hold it firmly (mm).
const SQUEEZE_MM: f64 = 8.0;
/// How far past the asked turn the person turns to be sure (rad, 10°).
const SURE_RAD: f64 = 0.175;
/// The separation the person shows the ends of their roll at, for the mapping: their
/// fingers as far apart as around the 50 mm knob (mm).
pub const ROLL_CALIBRATION_MM: f64 = 50.0;

impl Operator {
    /// A person with a hand drawn from `seed` (the glove's imperfections on).
    pub fn new(seed: u64, behaviour: Behaviour, feedback: bool) -> Result<Self, String> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut wearer = Wearer::draw(&ProfileDraw::default(), &mut rng);
        wearer.imperfections = Imperfections { deformation: false, ..Imperfections::ideal() };
        let path = PinchPath::new(&wearer)?;
        let roll = match behaviour {
            Behaviour::Roll { .. } => Some(RollPath::new(&wearer)?),
            _ => None,
        };
        // Pressing one finger against a wall starts nearer: the robot's reach on that side.
        let start = if matches!(behaviour, Behaviour::Press { .. }) { 95.0 } else { 110.0 };
        let sep = match &roll {
            Some(r) => ROLL_OPEN_MM.min(r.widest()),
            None => (path.widest() * 0.9).min(start),
        };
        let shear = roll.as_ref().map_or(0.0, |r| -0.9 * r.shear_at(sep)[0]);
        Ok(Operator {
            wearer,
            perception: Perception::default(),
            behaviour,
            feedback,
            path,
            rng,
            sep,
            tremor: 0.0,
            phase: Phase::Opening,
            phase_t: 0.0,
            felt: [0.0; HISTORY],
            seen: [0.0; HISTORY],
            head: 0,
            last_display: (f64::NEG_INFINITY, 0.0),
            judgment: Judgment::default(),
            roll,
            shear,
            scene: [0.0; HISTORY],
            steady_s: 0.0,
            stroke_mm: 0.0,
            scene_now: (0.0, false),
            touch_seen: [false; HISTORY],
            finished: false,
            grasp: false,
            felt_n: 0.0,
        })
    }

    /// The same person (hand) with another stream of perception and motor noise.
    pub fn with_noise_seed(mut self, seed: u64) -> Self {
        self.rng = ChaCha8Rng::seed_from_u64(seed ^ 0x0be5_e12d);
        self
    }

    /// The person's glove calibrated the way a person's is (Sec. 4.2, `waldo-calib`):
    /// 40 thumb-to-index and 40 thumb-to-middle pinches recorded through the glove
    /// (noise and quantisation on), fitted from the default hand. The mapping uses this fitted hand,
    /// never the wearer's true one.
    pub fn calibrated_hand(&self, seed: u64) -> Result<waldo_hand::HandProfile, String> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xca11b);
        let opts =
            PinchOptions { poses_per_pair: 40, pairs: vec![Finger::Index, Finger::Middle], ..PinchOptions::default() };
        let set = pinch::calibration(&self.wearer, &opts, &mut rng).map_err(|e| e.to_string())?;
        let mut rows = Vec::with_capacity(set.motion.postures.len());
        for p in &set.motion.postures {
            let record = self.wearer.record(&p.joints, &mut rng).map_err(|e| e.to_string())?;
            rows.push(waldo_hand::GloveRow { t: Some(p.t), pair: p.pair, separation_mm: None, record, line: 0 });
        }
        let fit =
            waldo_calib::calibrate(&rows, &waldo_hand::HandProfile::default(), &waldo_calib::CalibOptions::default())
                .map_err(|e| format!("calibrating the simulated wearer's glove: {e}"))?;
        Ok(fit.profile)
    }

    /// The true separation (mm) and the posture at fraction `a` of the pinch path (0
    /// touching, 1 open).
    pub fn path_point(&self, a: f64) -> (f64, HandJoints) {
        let k = ((a.clamp(0.0, 1.0) * (TABLE_N - 1) as f64).round()) as usize;
        (self.path.table[k], lerp(&self.path.closed, &self.path.open, k as f64 / (TABLE_N - 1) as f64))
    }

    /// The widest separation of the person's pinch (mm).
    pub fn widest_mm(&self) -> f64 {
        self.path.widest()
    }

    fn gauss(&mut self) -> f64 {
        self.rng.sample(StandardNormal)
    }

    /// The glove posture of the touching pinch (for the mapping's zero): of the thumb
    /// and the middle finger, or for the roll the index.
    pub fn touching(&self) -> HandJoints {
        match &self.roll {
            Some(r) => r.posture(r.narrowest(), 0.0),
            None => self.path.closed,
        }
    }

    /// The postures of the two ends of the person's roll at the separation they roll at
    /// (for the roll mapping), `None` without a roll.
    pub fn roll_ends(&self) -> Option<[HandJoints; 2]> {
        let r = self.roll.as_ref()?;
        let w = ROLL_CALIBRATION_MM;
        let [lo, hi] = r.shear_at(w);
        Some([r.posture(w, -0.9 * lo), r.posture(w, 0.9 * hi)])
    }

    /// Perceived own separation (one judgment, with the JND's noise; mm).
    pub fn judge_separation(&mut self) -> f64 {
        let sd = self.perception.separation_jnd / 0.954;
        let g = self.gauss();
        self.sep.max(0.0) * (1.0 + sd * g)
    }

    /// One glove period `dt` at time `t`, feeling `(thumb, middle, display)`: the
    /// person's posture for this record.
    pub fn step(&mut self, t: f64, dt: f64, feel: (f64, f64, f64)) -> HandJoints {
        let p = self.perception;
        // What the fingers feel now, perceived later: the stronger of the two cables.
        let felt_now = feel.0.max(feel.1);
        let noise = self.gauss() * (p.force_weber * felt_now + p.force_floor_n);
        self.felt[self.head] = (felt_now + noise).max(0.0);
        if t - self.last_display.0 >= 1.0 / p.display_hz {
            self.last_display = (t, (feel.2 * 100.0).round() / 100.0);
        }
        self.seen[self.head] = self.last_display.1;
        self.scene[self.head] = self.scene_now.0;
        self.touch_seen[self.head] = self.scene_now.1;
        let lag = |d: f64| ((d / dt).round() as usize).min(HISTORY - 1);
        let felt = self.felt[(self.head + HISTORY - lag(p.haptic_delay_s)) % HISTORY];
        let seen = self.seen[(self.head + HISTORY - lag(p.visual_delay_s)) % HISTORY];
        let seen_angle = self.scene[(self.head + HISTORY - lag(p.visual_delay_s)) % HISTORY];
        let seen_touch = self.touch_seen[(self.head + HISTORY - lag(p.visual_delay_s)) % HISTORY];
        self.head = (self.head + 1) % HISTORY;
        self.felt_n = felt;
        self.phase_t += dt;
        let open = (self.path.widest() * 0.9).min(110.0);
        let mut v = 0.0;
        match self.behaviour {
            Behaviour::Squeeze { target_n, hold_s } => match self.phase {
                Phase::Opening => {
                    v = if self.sep < open { MAX_SPEED_MM_S } else { 0.0 };
                    if self.sep >= open && self.phase_t > 1.0 {
                        self.phase = Phase::Closing;
                        self.phase_t = 0.0;
                    }
                }
                Phase::Closing | Phase::Holding | Phase::Gripping | Phase::Stroke | Phase::Done => {
                    if self.feedback {
                        v = if felt < CONTACT_N && self.phase == Phase::Closing {
                            -CLOSE_MM_S
                        } else {
                            self.phase = Phase::Holding;
                            REGULATE_GAIN * (felt - target_n)
                        };
                    } else {
                        v = -CLOSE_MM_S;
                        if self.sep <= 0.0 {
                            self.phase = Phase::Holding;
                        }
                    }
                    if self.phase == Phase::Holding && self.phase_t > hold_s + 3.0 {
                        self.phase = Phase::Opening;
                        self.phase_t = 0.0;
                    }
                }
            },
            Behaviour::Size { target_n } | Behaviour::Press { to_n: target_n } => {
                if felt < CONTACT_N {
                    v = -CLOSE_MM_S * 0.5;
                } else {
                    if self.judgment.contact_mm.is_none() {
                        self.judgment.contact_mm = Some(self.judge_separation());
                    }
                    if felt < target_n {
                        v = -CLOSE_MM_S * 0.3;
                    } else if self.judgment.target_mm.is_none() {
                        self.judgment.target_mm = Some(self.judge_separation());
                    }
                }
            }
            Behaviour::Roll { target_n, turn_rad } => {
                let Some(roll) = &self.roll else { unreachable!("a roll has its postures") };
                let (narrowest, reach) = (roll.narrowest(), roll.shear_at(self.sep));
                let open = ROLL_OPEN_MM.min(roll.widest());
                let g = self.gauss();
                // The knob's mark as seen: turned clockwise, the angle falls. The person
                // turns on until sure it has gone all the way round.
                if self.phase != Phase::Done && seen_angle + SEEN_ANGLE_RAD * g <= -(turn_rad + SURE_RAD) {
                    self.phase = Phase::Done;
                    self.phase_t = 0.0;
                }
                let squeeze = |felt: f64| REGULATE_GAIN * (felt - target_n);
                match self.phase {
                    Phase::Opening | Phase::Holding => {
                        v = if self.sep < open { MAX_SPEED_MM_S } else { 0.0 };
                        // Clear of the knob, the pads roll back.
                        if self.sep >= open - 2.0 {
                            let back = -0.9 * reach[0];
                            self.shear = (self.shear - RETURN_MM_S * dt).max(back);
                            if self.sep >= open - 0.5 && self.shear <= back + 1e-9 {
                                self.phase = Phase::Closing;
                                self.phase_t = 0.0;
                            }
                        }
                    }
                    Phase::Closing => {
                        v = -CLOSE_MM_S;
                        if self.feedback && felt >= CONTACT_N {
                            self.phase = Phase::Gripping;
                            self.steady_s = 0.0;
                        } else if !self.feedback && (seen_touch || self.sep <= narrowest + 1e-9) {
                            // Seen to touch: squeeze on, firmly, by the fingers' closure.
                            self.phase = Phase::Gripping;
                            self.steady_s = self.sep - SQUEEZE_MM;
                        }
                    }
                    Phase::Gripping if self.feedback => {
                        v = squeeze(felt);
                        self.steady_s =
                            if (felt - target_n).abs() <= 0.25 * target_n { self.steady_s + dt } else { 0.0 };
                        if self.steady_s >= GRIP_STEADY_S {
                            self.phase = Phase::Stroke;
                            self.stroke_mm = 0.9 * reach[1];
                        }
                    }
                    Phase::Gripping => {
                        // Without feedback `steady_s` holds the separation squeezed to.
                        v = -CLOSE_MM_S;
                        if self.sep <= self.steady_s.max(narrowest) + 1e-9 {
                            self.phase = Phase::Stroke;
                            self.stroke_mm = 0.9 * reach[1];
                        }
                    }
                    Phase::Stroke => {
                        v = if self.feedback { squeeze(felt) } else { 0.0 };
                        self.shear += STROKE_MM_S * dt;
                        if self.shear >= self.stroke_mm {
                            self.phase = Phase::Opening;
                            self.phase_t = 0.0;
                        }
                    }
                    Phase::Done => {
                        v = MAX_SPEED_MM_S;
                        if self.phase_t > 0.5 {
                            self.finished = true;
                        }
                    }
                }
            }
            Behaviour::Grip { target_n, open_mm } => {
                if !self.grasp {
                    self.phase = Phase::Opening;
                    v = ((open_mm - self.sep) / dt).clamp(-MAX_SPEED_MM_S, MAX_SPEED_MM_S);
                } else if !self.feedback {
                    v = -MAX_SPEED_MM_S;
                } else if self.phase == Phase::Opening && felt < CONTACT_N {
                    v = -CLOSE_MM_S;
                } else {
                    self.phase = Phase::Holding;
                    v = REGULATE_GAIN * (felt - target_n);
                }
            }
            Behaviour::Regulate { target_n } => {
                let sensed = if self.feedback { 0.5 * (felt + seen) } else { seen };
                v = if self.phase == Phase::Opening && sensed < CONTACT_N {
                    -CLOSE_MM_S * 0.5
                } else {
                    self.phase = Phase::Holding;
                    REGULATE_GAIN * (sensed - target_n)
                };
            }
        }
        // Tremor: an Ornstein–Uhlenbeck process on the separation.
        let a = (-dt / p.tremor_s).exp();
        let g = self.gauss();
        self.tremor = a * self.tremor + (1.0 - a * a).sqrt() * p.tremor_mm * g;
        let v = v.clamp(-MAX_SPEED_MM_S, MAX_SPEED_MM_S);
        match &self.roll {
            Some(r) => {
                self.sep = (self.sep + v * dt).clamp(r.narrowest(), r.widest());
                r.posture(self.sep + self.tremor, self.shear)
            }
            None => {
                self.sep = (self.sep + v * dt).clamp(0.0, self.path.widest());
                self.path.posture(self.sep + self.tremor)
            }
        }
    }
}

/// The operator as a glove source: one record per glove period, through the wearer's
/// glove; paced on the wall clock when `realtime`.
pub struct OperatorSource {
    pub operator: Operator,
    pub feel: Arc<Feel>,
    /// Glove period (s).
    pub period: f64,
    t: f64,
    rng: ChaCha8Rng,
    start: Option<Instant>,
    /// Records before the run: the person touching thumb to middle (for the zero).
    pub touch_records: usize,
}

impl OperatorSource {
    pub fn new(operator: Operator, feel: Arc<Feel>, rate_hz: f64, seed: u64, realtime: bool) -> Self {
        OperatorSource {
            operator,
            feel,
            period: 1.0 / rate_hz,
            t: 0.0,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5eed),
            start: realtime.then(Instant::now),
            touch_records: 0,
        }
    }

    /// Glove records of the touching pinch (for the mapping's zero offset).
    pub fn touching_records(&mut self, n: usize) -> Vec<waldo_hand::GloveRecord> {
        let j = self.operator.touching();
        (0..n).filter_map(|_| self.operator.wearer.record(&j, &mut self.rng).ok()).collect()
    }

    /// Glove records of the two ends of the person's roll, `n` of each (for the roll
    /// mapping's frame); empty without a roll.
    pub fn roll_end_records(&mut self, n: usize) -> [Vec<waldo_hand::GloveRecord>; 2] {
        let Some(ends) = self.operator.roll_ends() else { return [Vec::new(), Vec::new()] };
        ends.map(|j| (0..n).filter_map(|_| self.operator.wearer.record(&j, &mut self.rng).ok()).collect())
    }
}

impl GloveSource for OperatorSource {
    fn next_record(&mut self) -> Result<Option<TimedRecord>, SourceError> {
        if let Some(start) = self.start {
            let due = start + Duration::from_secs_f64(self.t);
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
        if self.operator.finished || self.feel.task_over() {
            return Ok(None);
        }
        self.operator.scene_now = self.feel.scene();
        let joints = self.operator.step(self.t, self.period, self.feel.get());
        let record = self
            .operator
            .wearer
            .record(&joints, &mut self.rng)
            .map_err(|e| SourceError::Failed { source_name: "simulated wearer".into(), source: Box::new(e) })?;
        let r = TimedRecord::new(self.t, record);
        self.t += self.period;
        Ok(Some(r))
    }

    fn name(&self) -> &str {
        "simulated wearer"
    }
}
