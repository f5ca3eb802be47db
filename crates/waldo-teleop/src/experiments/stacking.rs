//! Block stacking (Sec. 5.2.4.1, Figures 5-4, 5-5): four 50 mm blocks at preset places
//! on the table, a target spot; the hand starts in the "safe" area and the time starts
//! when the arm leaves it. For each block the operator moves the arm over it, lowers,
//! grasps with Dexter, lifts, carries it to the tower and places it at the height of the
//! stack (the last block raised within Dexter's workspace, above what the arm reaches),
//! and releases. Twelve trials per operator in the pattern of [`super::timed`].
//!
//! **The world** ([`World`]), in the table's frame (x along Dexter's plane, y across it,
//! z up, mm): the SCARA arm ([`crate::scara`]) carries Dexter with its plane vertical,
//! its fingers hanging from the flange with their pinch line 170 mm below it, pinching
//! along x. Dexter, the block between its fingers and the impedance law are the servo's
//! ([`crate::servo`]), at 1 kHz: the normal forces on the block come from the law and
//! the contact model. The servo's plane model knows nothing of gravity, so the held
//! block is checked quasi-statically every tick: it is carried while friction can carry
//! it, μ (N_left + N_right) ≥ m (g + a_z), a_z the arm's vertical acceleration; its
//! weight (and that acceleration) loads the contacts' stick springs, so the sensors
//! read it and the fingertips sag under it. Otherwise it slips and falls. A block held
//! between the fingers follows the pinch; a block let go, or slipping, rests on what is
//! under it. The loop is that of [`crate::loops`] on simulated time, the arm and the
//! blocks stepped with the servo, each glove record used from the tick it is read
//! (without the serial frame's transport time or the glove's clock drift).
//!
//! Failures: the tower toppling (the centre of mass of the blocks above any block
//! beyond its top face, 25 mm from its centre on either axis), a block dropped onto the
//! tower, a fingertip coming down on a block of the tower or pressing more than 2 mm
//! into one beside it, the held block running into it, a block dropped where the arm
//! cannot reach it, and the time limit. A block dropped within the robot's reach is
//! picked up again. A fingertip coming down on a loose block slides off its nearer
//! edge, pushing the block aside by the overlap.
//!
//! **The operator** ([`Plan`]) is the simulated person of [`crate::operator`] (their
//! hand, glove and grip, behaviour [`Behaviour::Grip`]) with an arm: minimum-jerk reaches
//! (Flash and Hogan) lasting by Fitts' law 0.3 s + 0.15 s·log2(1 + D/5 mm), between places
//! they see. They see the robot hand's pinch, the blocks and the target spot 250 ms
//! late, each look with 1.5 mm of Gaussian noise per axis, and whether the hand still
//! moves; they know their own arm, and the arm's reach in height as a trained user
//! does. They reach toward what they see, wait until the robot hand is seen to have
//! stopped, and correct by the seen error until it is within 5 mm. Feeling the cables
//! (with feedback) they lift once the felt tension reaches 80 % of their 2 N target;
//! without, once their fingers have closed. They raise the pinch within Dexter (an
//! ideal channel at 40 mm/s beside the glove's: the operator's hand model moves along
//! one pinch path only) when the arm cannot lift the block above the tower.

use nalgebra::{Point2, Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use std::sync::Arc;

use waldo_glove::GloveSource;
use waldo_hand::{HandData, HandModel};

use super::timed::{self, SubjectRuns, TimedSummary, TimedTrial};
use super::{chooser, coin, Subject};
use crate::error::TeleopError;
use crate::impedance::STIFFNESS_N_PER_M;
use crate::mapping::{Command, Mapping};
use crate::object::{ObjectSpec, ObjectState};
use crate::operator::{Behaviour, Feel, Operator, OperatorSource};
use crate::robot::tip;
use crate::scara::{self, ScaraModel, ScaraState};
use crate::servo::{refresh_kinematics, servo_tick, ServoData, Setup};
use crate::session::{set_zero, SIM_GLOVE_HZ};

/// The blocks: 50 mm acrylic cubes (1.19 g/cm³: 149 g).
pub const BLOCK_MM: f64 = 50.0;
pub const BLOCK_KG: f64 = 0.149;
/// Gravity (mm/s²).
pub const G_MM_S2: f64 = super::G_M_S2 * 1000.0;
/// The blocks' friction on the table and on each other.
pub const TABLE_MU: f64 = 0.4;
/// A trial that has not finished this long after the arm left the safe area fails (s).
pub const TIME_LIMIT_S: f64 = 120.0;
/// A trial whose arm has not left the safe area by then fails (s).
const START_LIMIT_S: f64 = 30.0;
/// The safe area: the arm within this distance of its start on every axis (mm).
pub const SAFE_MM: f64 = 20.0;
pub use super::timed::TRIALS;
/// The operator's grip: the felt tension aimed at (N) and the opening between blocks
/// (mm of surface distance).
pub const TARGET_FELT_N: f64 = 2.0;
pub const OPEN_MM: f64 = 100.0;
/// Dexter's pinch line below the flange (mm): low in Dexter's workspace, where the
/// fingers open widest (160 mm; at 130 mm, 66 mm).
pub const LINE_MM: f64 = 170.0;
/// The most the pinch is raised within Dexter's plane (mm) and how fast (mm/s).
pub const LIFT_MAX_MM: f64 = 40.0;
pub const LIFT_MM_S: f64 = 40.0;

const HALF: f64 = BLOCK_MM / 2.0;
const DT: f64 = 1e-3;

/// Where things are at the start (the table's frame, mm).
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The blocks' centres, in the order the operator takes them.
    pub blocks: [Vector3<f64>; 4],
    /// The target spot (x, y).
    pub target: Vector2<f64>,
    /// The flange in the safe area.
    pub safe: Vector3<f64>,
}

impl Default for Layout {
    fn default() -> Self {
        Layout {
            blocks: [
                Vector3::new(520.0, 90.0, HALF),
                Vector3::new(520.0, 260.0, HALF),
                Vector3::new(360.0, 90.0, HALF),
                Vector3::new(360.0, 260.0, HALF),
            ],
            target: Vector2::new(760.0, 175.0),
            safe: Vector3::new(150.0, 175.0, ARM_MIN_Z + 175.0),
        }
    }
}

/// The flange's lowest height: the pinch line 12 mm above the table (a tip's 10 mm
/// radius clear of it). The arm's 175 mm of travel puts the highest pinch at 187 mm,
/// below what a block needs to pass over a three-block tower.
pub const ARM_MIN_Z: f64 = 12.0 + LINE_MM;

/// Where a block is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    Table,
    Held,
    Tower,
}

/// One block: its centre and where it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Block {
    pub centre: Vector3<f64>,
    pub place: Place,
}

/// The simulated world: the arm, Dexter and its servo, the blocks, the tower.
pub struct World {
    pub arm_model: ScaraModel,
    pub arm: ScaraState,
    pub blocks: [Block; 4],
    /// The tower, bottom first (block indices).
    pub tower: Vec<usize>,
    pub target: Vector2<f64>,
    pub servo: ServoData,
    /// The servo's set-ups: no object between the fingers, a block resting on
    /// something, a block held.
    none: Setup,
    resting: Setup,
    held_setup: Setup,
    engaged: Option<usize>,
    pub held: Option<usize>,
    /// The held block's centre height minus the pinch line's (mm).
    grip_offset: f64,
    /// Why the trial failed, once it has.
    pub failure: Option<String>,
    /// Blocks dropped within reach (picked up again).
    pub drops: usize,
    tick: u64,
}

/// A point of Dexter's plane (its base frame) in the table's frame, the flange at `p`.
fn world(p: &Vector3<f64>, q: &Point2<f64>) -> Vector3<f64> {
    Vector3::new(p.x + q.x, p.y, p.z - q.y)
}

fn overlap(a: &Vector3<f64>, b: &Vector3<f64>, margin: f64) -> bool {
    (a - b).iter().all(|d| d.abs() < BLOCK_MM - margin)
}

impl World {
    /// The world at the start of a trial: the blocks in their places, the arm in the
    /// safe area, Dexter's fingertips at `start` (its base frame).
    pub fn new(layout: &Layout, start: &Command, seed: u64) -> Result<Self, TeleopError> {
        let spec = ObjectSpec::rigid_block(BLOCK_MM);
        let mut none = Setup::dexter(None, STIFFNESS_N_PER_M, true);
        none.contact.block_kg = BLOCK_KG;
        none.contact.table_friction_n = TABLE_MU * BLOCK_KG * G_MM_S2 * 1e-3;
        let mut resting = none.clone();
        resting.object = Some(spec);
        let mut held_setup = resting.clone();
        held_setup.contact.table_friction_n = 0.0;
        let servo = ServoData::new(&none, start, Point2::new(0.0, LINE_MM), seed).map_err(TeleopError::Options)?;
        let arm_model = ScaraModel::adept(Vector3::new(0.0, 0.0, ARM_MIN_Z));
        Ok(World {
            arm_model,
            arm: ScaraState::at(layout.safe),
            blocks: layout.blocks.map(|c| Block { centre: c, place: Place::Table }),
            tower: Vec::new(),
            target: layout.target,
            servo,
            none,
            resting,
            held_setup,
            engaged: None,
            held: None,
            grip_offset: 0.0,
            failure: None,
            drops: 0,
            tick: 0,
        })
    }

    /// The servo's set-up for the feedback condition.
    pub fn set_feedback(&mut self, on: bool) {
        for s in [&mut self.none, &mut self.resting, &mut self.held_setup] {
            s.feedback = on;
        }
    }

    /// The true fingertip centres, the table's frame.
    pub fn tips(&self) -> [Vector3<f64>; 2] {
        let r = &self.none.robot;
        let p = self.arm.position;
        [world(&p, &tip(r, 0, &self.servo.truth.q[0])), world(&p, &tip(r, 1, &self.servo.truth.q[1]))]
    }

    /// The pinch: the middle between the fingertips.
    pub fn pinch(&self) -> Vector3<f64> {
        let t = self.tips();
        (t[0] + t[1]) / 2.0
    }

    /// The top of the tower (mm; 0 without one).
    pub fn tower_top(&self) -> f64 {
        self.tower.len() as f64 * BLOCK_MM
    }

    /// Whether the four blocks stand in the tower and the fingers have let go.
    pub fn done(&self) -> bool {
        self.tower.len() == 4 && self.held.is_none() && !self.servo.object.touching.iter().any(|t| *t)
    }

    /// The fingertip radius (mm).
    pub fn tip_radius(&self) -> f64 {
        self.none.tip_radius()
    }

    fn fail(&mut self, why: &str) {
        if self.failure.is_none() {
            self.failure = Some(why.to_string());
        }
    }

    /// What block `b` rests on if let go: the top of the tower below it, or the table.
    fn support(&self, b: usize) -> (f64, bool) {
        let c = self.blocks[b].centre;
        match self.tower.last() {
            Some(&top) if top != b && overlap(&c.xy().push(0.0), &self.blocks[top].centre.xy().push(0.0), 0.0) => {
                (self.tower_top(), true)
            }
            _ => (0.0, false),
        }
    }

    /// Block `b` comes to rest on what is under it after falling `fall` mm.
    fn settle(&mut self, b: usize, fall: f64) {
        let (z, on_tower) = self.support(b);
        self.blocks[b].centre.z = z + HALF;
        if on_tower {
            if fall > 5.0 {
                return self.fail("a block dropped onto the tower");
            }
            self.blocks[b].place = Place::Tower;
            self.tower.push(b);
            // Each block's centre of mass of what stands on it within its top face.
            for i in 0..self.tower.len() - 1 {
                let above = &self.tower[i + 1..];
                let com = above.iter().map(|&k| self.blocks[k].centre).sum::<Vector3<f64>>() / above.len() as f64;
                let d = com - self.blocks[self.tower[i]].centre;
                if d.x.abs() > HALF || d.y.abs() > HALF {
                    return self.fail("the tower toppled");
                }
            }
            return;
        }
        self.blocks[b].place = Place::Table;
        let c = self.blocks[b].centre;
        // The tower's first block: placed on the target spot (its centre on the spot's
        // 50 mm square).
        if self.tower.is_empty() && (c.xy() - self.target).iter().all(|d| d.abs() <= HALF) {
            self.blocks[b].place = Place::Tower;
            self.tower.push(b);
            return;
        }
        if fall > 5.0 {
            // Within reach: the pinch can come down over it anywhere in the arm's box.
            let m = &self.arm_model;
            let reach = c.x >= m.min_mm.x && c.x <= m.max_mm.x && c.y >= m.min_mm.y && c.y <= m.max_mm.y;
            if !reach {
                return self.fail("a block dropped beyond the robot's reach");
            }
            self.drops += 1;
        }
    }

    /// The block between the fingertips, its faces level with them: the nearest to the
    /// pinch.
    fn between(&self, tips: &[Vector3<f64>; 2]) -> Option<usize> {
        let p = self.arm.position;
        let z = (tips[0].z + tips[1].z) / 2.0;
        (0..4)
            .filter(|&b| {
                let c = self.blocks[b].centre;
                (c.y - p.y).abs() < HALF
                    && c.x > tips[0].x
                    && c.x < tips[1].x
                    && z > c.z - HALF
                    && z < c.z + HALF
                    && self.blocks[b].place != Place::Held
            })
            .min_by(|a, b| {
                let d = |k: usize| (self.blocks[k].centre.x - p.x).abs();
                d(*a).total_cmp(&d(*b))
            })
    }

    /// A fingertip coming down on a block's top face.
    fn landings(&mut self, tips: &[Vector3<f64>; 2]) {
        let r = self.tip_radius();
        let p = self.arm.position;
        for t in tips {
            for b in 0..4 {
                if Some(b) == self.held || Some(b) == self.engaged {
                    continue;
                }
                let c = self.blocks[b].centre;
                let dx = t.x - c.x;
                let on_top = dx.abs() < HALF && (c.y - p.y).abs() < HALF && t.z - r < c.z + HALF && t.z > c.z;
                if !on_top {
                    continue;
                }
                if self.blocks[b].place == Place::Tower {
                    return self.fail("a fingertip came down on the tower");
                }
                // It slides off the nearer edge, pushing the block aside.
                self.blocks[b].centre.x = t.x - dx.signum() * (HALF + r + 0.5);
            }
        }
    }

    /// One servo tick: the arm steps toward its goal, the servo drives Dexter toward
    /// `cmd` (its base frame), then the blocks. `glove_t` is the record in use.
    pub fn tick(&mut self, cmd: &Command, t: f64, glove_t: f64) -> crate::log::LogRow {
        scara::step(&self.arm_model, &mut self.arm, DT);
        let p = self.arm.position;
        let tips = self.tips();
        let r = self.tip_radius();
        let engaged = match self.held {
            Some(b) => Some(b),
            None => {
                self.landings(&tips);
                self.between(&tips)
            }
        };
        if engaged != self.engaged {
            if let Some(b) = engaged {
                let c = self.blocks[b].centre;
                self.servo.object = ObjectState::new(Point2::new(c.x - p.x, p.z - c.z));
            }
            self.engaged = engaged;
        }
        let setup = match (engaged, self.held) {
            (None, _) => &self.none,
            (Some(_), Some(_)) => &self.held_setup,
            (Some(b), None) => {
                self.servo.object.centre.x = self.blocks[b].centre.x - p.x;
                &self.resting
            }
        };
        // The held block's weight and the arm's vertical acceleration load the
        // contacts' stick springs (quasi-static), within what friction holds.
        let demand = BLOCK_KG * (G_MM_S2 + self.arm.accel.z) * 1e-3;
        if self.held.is_some() {
            let k = setup.contact.stick_n_per_mm;
            for i in 0..2 {
                let n = self.servo.contact[i].x.abs();
                let tan_y = if i == 0 { -1.0 } else { 1.0 };
                let s = -(demand / 2.0) * tan_y / k;
                let lim = setup.contact.mu * n / k;
                self.servo.object.stick[i] = s.clamp(-lim, lim);
            }
        }
        if self.tick.checked_rem(crate::loops::KINEMATICS_EVERY) == Some(0) {
            refresh_kinematics(setup, &mut self.servo);
        }
        let row = servo_tick(setup, &mut self.servo, cmd, t, glove_t);
        self.tick += 1;
        let tips = self.tips();
        let Some(b) = engaged else { return row };
        self.blocks[b].centre.x = p.x + self.servo.object.centre.x;
        let line = (tips[0].z + tips[1].z) / 2.0;
        let both = self.servo.object.touching[0] && self.servo.object.touching[1];
        let n = self.servo.contact[0].x.abs() + self.servo.contact[1].x.abs();
        let carried = both && self.none.contact.mu * n >= demand;
        let (support, _) = self.support(b);
        let rest = support + HALF;
        match self.held {
            None if both => {
                // Resting: the fingers slide along the block until it is carried off.
                let follow = line + self.grip_offset;
                if carried && follow > rest + 0.01 && self.blocks[b].centre.z <= rest + 1e-9 {
                    if self.tower.last() == Some(&b) {
                        self.tower.pop();
                    }
                    self.blocks[b].place = Place::Held;
                    self.held = Some(b);
                    self.blocks[b].centre.z = follow.min(rest + 0.01);
                } else {
                    self.grip_offset = self.blocks[b].centre.z - line;
                }
            }
            None => {}
            Some(_) => {
                let follow = line + self.grip_offset;
                if !carried {
                    // It slips out of the grip and falls.
                    self.held = None;
                    let fall = self.blocks[b].centre.z - rest;
                    self.settle(b, fall);
                } else if follow <= rest {
                    self.held = None;
                    self.settle(b, 0.0);
                    self.grip_offset = self.blocks[b].centre.z - line;
                } else {
                    self.blocks[b].centre.y = p.y;
                    self.blocks[b].centre.z = follow;
                    let c = self.blocks[b].centre;
                    if self.tower.iter().any(|&k| overlap(&c, &self.blocks[k].centre, 2.0)) {
                        self.fail("the held block ran into the tower");
                    }
                }
            }
        }
        // The fingertips against the tower's blocks (other than the one between them).
        for t in &tips {
            for &k in &self.tower {
                if Some(k) == self.engaged {
                    continue;
                }
                let d = t - self.blocks[k].centre;
                if d.x.abs() < HALF + r - 2.0 && d.y.abs() < HALF && d.z.abs() < HALF + r - 2.0 {
                    self.failure.get_or_insert_with(|| "a fingertip knocked the tower".into());
                }
            }
        }
        row
    }
}

/// A minimum-jerk reach of the person's arm (Flash and Hogan 1985).
#[derive(Debug, Clone, Copy)]
struct Reach {
    from: Vector3<f64>,
    to: Vector3<f64>,
    t0: f64,
    duration: f64,
}

impl Reach {
    fn at(&self, t: f64) -> Vector3<f64> {
        if self.duration <= 0.0 {
            return self.to;
        }
        let s = ((t - self.t0) / self.duration).clamp(0.0, 1.0);
        self.from + (self.to - self.from) * (s * s * s * (10.0 - 15.0 * s + 6.0 * s * s))
    }

    fn done(&self, t: f64) -> bool {
        t >= self.t0 + self.duration
    }
}

/// Fitts' law for the reach's duration (s) over `d` mm.
fn fitts(d: f64) -> f64 {
    0.3 + 0.15 * (1.0 + d / 5.0).log2()
}

/// What the person is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stage {
    Over,
    Down,
    Close,
    Up,
    Carry,
    Place,
    Release,
    Retreat,
    Finished,
}

/// The person's view: a snapshot of the world as it was.
#[derive(Debug, Clone, Copy)]
struct View {
    pinch: Vector3<f64>,
    blocks: [Vector3<f64>; 4],
}

/// Looks kept (at the glove's rate).
const VIEWS: usize = 64;
/// Visual delay (s), noise per axis (mm), the correction tolerance (mm) and the speed
/// below which the hand is seen to have stopped (mm/s).
pub const VISUAL_DELAY_S: f64 = 0.25;
pub const VISUAL_NOISE_MM: f64 = 1.5;
pub const TOLERANCE_MM: f64 = 5.0;
pub const STILL_MM_S: f64 = 10.0;

/// The operator's plan of the task: their arm, what they see, what they do next.
pub struct Plan {
    reach: Reach,
    stage: Stage,
    /// The block being moved (index into the order) and the blocks placed.
    block: usize,
    placed: usize,
    views: [Option<View>; VIEWS],
    head: usize,
    /// The pinch's raise within Dexter's plane: wanted and now (mm).
    pub lift_goal: f64,
    pub lift: f64,
    rng: ChaCha8Rng,
    /// The pinch height to carry at, once chosen (mm).
    carry_z: f64,
    /// The held block's seen height above the pinch when it was lifted (mm).
    grip_dz: f64,
}

impl Plan {
    fn new(start: Vector3<f64>, seed: u64) -> Self {
        Plan {
            reach: Reach { from: start, to: start, t0: 0.0, duration: 0.0 },
            stage: Stage::Over,
            block: 0,
            placed: 0,
            views: [None; VIEWS],
            head: 0,
            lift_goal: 0.0,
            lift: 0.0,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x57ac),
            carry_z: 0.0,
            grip_dz: 0.0,
        }
    }

    /// The person's arm (the linkage's reference point) at `t`.
    fn arm(&self, t: f64) -> Vector3<f64> {
        self.reach.at(t)
    }

    fn noise(&mut self) -> Vector3<f64> {
        let mut g = || self.rng.sample::<f64, _>(StandardNormal) * VISUAL_NOISE_MM;
        Vector3::new(g(), g(), g())
    }

    /// The world as seen `VISUAL_DELAY_S` ago, and `dk` looks before that.
    fn seen(&self, dk: usize, dt: f64) -> Option<View> {
        let lag = (VISUAL_DELAY_S / dt).round() as usize + dk;
        self.views[(self.head + VIEWS - 1 - lag.min(VIEWS - 1)) % VIEWS]
    }

    /// Move the arm so that the pinch goes by `by` (mm) from where it was seen.
    fn move_by(&mut self, t: f64, by: Vector3<f64>) {
        let from = self.arm(t);
        self.reach = Reach { from, to: from + by, t0: t, duration: fitts(by.norm()) };
    }

    /// Whether the person's reach is over and the robot hand is seen to have stopped.
    fn settled(&self, t: f64, dt: f64) -> bool {
        let (Some(a), Some(b)) = (self.seen(0, dt), self.seen(10, dt)) else { return false };
        self.reach.done(t) && (a.pinch - b.pinch).norm() / (10.0 * dt) < STILL_MM_S
    }

    /// One look and one decision at the glove's rate; `world` is read only as the
    /// person sees it (delayed, with noise), `op` is the person's grip.
    fn step(&mut self, t: f64, dt: f64, w: &World, op: &mut Operator, order: &[usize; 4]) {
        self.views[self.head] = Some(View { pinch: w.pinch(), blocks: w.blocks.map(|b| b.centre) });
        self.head = (self.head + 1) % VIEWS;
        self.lift += (self.lift_goal - self.lift).clamp(-LIFT_MM_S * dt, LIFT_MM_S * dt);
        let Some(v) = self.seen(0, dt) else { return };
        if self.stage == Stage::Finished || !self.settled(t, dt) && !matches!(self.stage, Stage::Close | Stage::Release)
        {
            return;
        }
        let b = order[self.block.min(3)];
        let noise = self.noise();
        let hand = v.pinch + noise;
        let noise = self.noise();
        let blk = v.blocks[b] + noise;
        let top = self.placed as f64 * BLOCK_MM;
        let clear = |z: f64| z.max(BLOCK_MM) + 30.0;
        let noise = self.noise();
        let target = w.target + noise.xy();
        match self.stage {
            Stage::Over => {
                self.lift_goal = 0.0;
                let err = Vector3::new(blk.x - hand.x, blk.y - hand.y, clear(top) - hand.z);
                if err.xy().norm() > TOLERANCE_MM || err.z.abs() > 10.0 {
                    self.move_by(t, err);
                } else {
                    self.stage = Stage::Down;
                    self.move_by(t, Vector3::new(0.0, 0.0, blk.z - hand.z));
                }
            }
            Stage::Down => {
                let dz = blk.z - hand.z;
                if dz.abs() > 5.0 {
                    self.move_by(t, Vector3::new(0.0, 0.0, dz));
                } else {
                    self.stage = Stage::Close;
                    op.grasp = true;
                }
            }
            Stage::Close => {
                if op.feedback && op.felt_n < 0.4 && op.judge_separation() < 2.0 {
                    // Closed on nothing: open and come down on it again.
                    op.grasp = false;
                    self.stage = Stage::Over;
                    return;
                }
                let ready = if op.feedback { op.felt_n >= 0.8 * TARGET_FELT_N } else { op.judge_separation() < 2.0 };
                if ready {
                    self.stage = Stage::Up;
                    self.grip_dz = blk.z - hand.z;
                    // Carry the block's centre 70 mm over the tower's top, its bottom
                    // 45 mm over it (and over the loose blocks), raising the pinch
                    // within Dexter when the arm cannot.
                    self.carry_z = (top + BLOCK_MM + 20.0).max(2.0 * BLOCK_MM + 10.0) - self.grip_dz;
                    let arm_top = w.arm_model.max_mm.z - LINE_MM;
                    self.lift_goal = (self.carry_z - arm_top + 10.0).clamp(0.0, LIFT_MAX_MM);
                    self.move_by(t, Vector3::new(0.0, 0.0, self.carry_z - hand.z - (self.lift_goal - self.lift)));
                }
            }
            Stage::Up => {
                if blk.z - hand.z < self.grip_dz - 15.0 {
                    // The block stayed behind or fell: let go and take it again.
                    op.grasp = false;
                    self.lift_goal = 0.0;
                    self.stage = Stage::Over;
                } else if (self.carry_z - hand.z).abs() > 10.0 && (self.lift - self.lift_goal).abs() < 1e-9 {
                    self.move_by(t, Vector3::new(0.0, 0.0, self.carry_z - hand.z));
                } else if (self.lift - self.lift_goal).abs() < 1e-9 {
                    self.stage = Stage::Carry;
                    self.move_by(t, Vector3::new(target.x - blk.x, target.y - blk.y, 0.0));
                }
            }
            Stage::Carry => {
                let err = Vector3::new(target.x - blk.x, target.y - blk.y, 0.0);
                if blk.z - hand.z < self.grip_dz - 15.0 {
                    op.grasp = false;
                    self.lift_goal = 0.0;
                    self.stage = Stage::Over;
                } else if err.norm() > TOLERANCE_MM {
                    self.move_by(t, err);
                } else {
                    self.stage = Stage::Place;
                    // Bring the block's bottom onto the tower, 3 mm into it so it rests.
                    self.move_by(t, Vector3::new(0.0, 0.0, top + HALF - blk.z - 3.0));
                }
            }
            Stage::Place => {
                self.stage = Stage::Release;
                op.grasp = false;
            }
            Stage::Release => {
                if op.judge_separation() > OPEN_MM - 10.0 {
                    self.stage = Stage::Retreat;
                    self.placed += 1;
                    self.block += 1;
                    self.move_by(t, Vector3::new(0.0, 0.0, clear(top + BLOCK_MM) - hand.z));
                }
            }
            Stage::Retreat => {
                self.stage = if self.placed == 4 { Stage::Finished } else { Stage::Over };
            }
            Stage::Finished => {}
        }
    }
}

/// One trial's outcome and what happened in it.
#[derive(Debug, Clone, PartialEq)]
pub struct StackingRun {
    pub trial: TimedTrial,
    /// Blocks dropped within reach and picked up again.
    pub drops: usize,
    /// The largest fingertip force sensed (N).
    pub max_force_n: f64,
    /// The tower's blocks' lateral offsets from the block below (mm).
    pub offsets_mm: Vec<f64>,
}

/// One trial of `subject`, with or without feedback, its noise from `noise_seed`, in
/// `layout`.
pub fn trial(subject: &Subject, noise_seed: u64, feedback: bool, layout: &Layout) -> Result<StackingRun, TeleopError> {
    let behaviour = Behaviour::Grip { target_n: TARGET_FELT_N, open_mm: OPEN_MM };
    let mut op =
        Operator::new(subject.seed, behaviour, feedback).map_err(TeleopError::Options)?.with_noise_seed(noise_seed);
    op.grasp = false;
    let feel = Arc::new(Feel::default());
    let mut src = OperatorSource::new(op, feel.clone(), SIM_GLOVE_HZ, noise_seed, false);
    let setup = Setup::dexter(None, STIFFNESS_N_PER_M, feedback);
    let mut mapping = Mapping::new(HandModel::new(subject.hand), setup.tip_radius(), 0.0, LINE_MM);
    mapping.fit_reach(&setup.robot.model);
    // The raised pinch opens less wide: the reach there, interpolated in between.
    let mut raised = mapping.clone();
    raised.line_y = LINE_MM - LIFT_MAX_MM;
    raised.fit_reach(&setup.robot.model);
    let (wide, narrow) = (mapping.max_mm, raised.max_mm);
    set_zero(&mut mapping, &mut src);
    let mut hand = HandData::new();
    let mut cmd = mapping.command(OPEN_MM);
    let mut surface = OPEN_MM;
    let mut w = World::new(layout, &cmd, noise_seed)?;
    w.set_feedback(feedback);
    let mut plan = Plan::new(layout.safe, noise_seed);
    let order = [0, 1, 2, 3];
    let period = src.period;
    let every = (period / DT).round() as u64;
    let (mut started, mut glove_t) = (None::<f64>, 0.0);
    let mut max_force: f64 = 0.0;
    let limit_ticks = ((TIME_LIMIT_S + 30.0) / DT) as u64;
    for k in 0..limit_ticks {
        let t = k as f64 * DT;
        if k % every == 0 {
            // A glove record, used from this tick; the person's arm through the linkage.
            plan.step(t, period, &w, &mut src.operator, &order);
            if let Some(r) = src.next_record()? {
                glove_t = r.t.unwrap_or(t);
                if let Some(d) = mapping.surface_distance(mapping.hand_distance(&mut hand, &r.record)) {
                    surface = d;
                }
            }
            let reach = wide + (narrow - wide) * plan.lift / LIFT_MAX_MM;
            cmd = mapping.command(surface.min(reach));
            for p in &mut cmd {
                p.y -= plan.lift;
            }
            scara::command(&w.arm_model, &mut w.arm, &plan.arm(t));
        }
        let c = cmd;
        let row = w.tick(&c, t, glove_t);
        if !row.is_finite() {
            return Err(TeleopError::NonFinite(t));
        }
        feel.set(row.delivered[0], row.delivered[1], row.display_force());
        max_force = max_force.max(row.force[0].norm()).max(row.force[1].norm());
        if started.is_none() && (w.arm.reported(&w.arm_model) - layout.safe).iter().any(|d| d.abs() > SAFE_MM) {
            started = Some(t);
        }
        let elapsed = started.map_or(0.0, |s| t - s);
        let outcome = if let Some(why) = &w.failure {
            Some(TimedTrial::failed(feedback, why.clone()))
        } else if w.done() {
            Some(TimedTrial::done(feedback, elapsed))
        } else if elapsed > TIME_LIMIT_S {
            Some(TimedTrial::failed(feedback, "time limit"))
        } else if started.is_none() && t > START_LIMIT_S {
            Some(TimedTrial::failed(feedback, "the arm did not leave the safe area"))
        } else {
            None
        };
        if let Some(trial) = outcome {
            let offsets_mm =
                w.tower.windows(2).map(|p| (w.blocks[p[1]].centre - w.blocks[p[0]].centre).xy().norm()).collect();
            return Ok(StackingRun { trial, drops: w.drops, max_force_n: max_force, offsets_mm });
        }
    }
    Ok(StackingRun {
        trial: TimedTrial::failed(feedback, "time limit"),
        drops: w.drops,
        max_force_n: max_force,
        offsets_mm: Vec::new(),
    })
}

/// The protocol on `operators` simulated operators: each does [`TRIALS`] trials in the
/// order of [`timed::order`], the first mode by a coin; the analysis of [`timed`].
pub fn run(operators: usize, seed: u64) -> Result<(Vec<SubjectRuns>, TimedSummary), TeleopError> {
    let mut rng = chooser(seed ^ 0x5747);
    let layout = Layout::default();
    let mut subjects = Vec::with_capacity(operators);
    for k in 0..operators {
        let subject = Subject::new(seed, k)?;
        let first = coin(&mut rng);
        let mut trials = Vec::with_capacity(TRIALS);
        for (j, on) in timed::order(first).into_iter().enumerate() {
            let noise = seed.wrapping_mul(15_485_863).wrapping_add((k * TRIALS + j) as u64 + 1);
            trials.push(trial(&subject, noise, on, &layout)?.trial);
        }
        subjects.push(SubjectRuns::new(k, first, trials));
    }
    let summary = timed::summarise(&subjects, &mut rng);
    Ok((subjects, summary))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dexter's fingertips commanded to a surface distance `d` on the pinch line.
    fn pinch(d: f64) -> Command {
        [Point2::new(-d / 2.0 - 10.0, LINE_MM), Point2::new(d / 2.0 + 10.0, LINE_MM)]
    }

    /// The hand lowered over block 0, its fingers squeezing it by `squeeze` mm (50 mm
    /// block, surface distance 50 − squeeze), then the arm lifting 100 mm.
    fn grasp_and_lift(squeeze: f64) -> World {
        let layout = Layout::default();
        let mut w = World::new(&layout, &pinch(70.0), 3).unwrap();
        let b = layout.blocks[0];
        // The pinch line at the block's centre.
        w.arm = ScaraState::at(Vector3::new(b.x, b.y, b.z + LINE_MM));
        let mut t = 0.0;
        let mut run = |w: &mut World, cmd: &Command, n: usize| {
            for _ in 0..n {
                w.tick(cmd, t, t);
                t += DT;
            }
        };
        run(&mut w, &pinch(70.0), 300);
        run(&mut w, &pinch(BLOCK_MM - squeeze), 1000);
        // The normal force is the impedance law's: each fingertip K·squeeze/2 from its
        // command (the rigid faces, 200 N/mm, add nothing to see).
        let n = w.servo.contact[0].x.abs();
        let want = STIFFNESS_N_PER_M * 1e-3 * squeeze / 2.0;
        assert!((n - want).abs() < 0.05 * want + 0.02, "normal {n} N, law {want} N");
        let goal = w.arm.position + Vector3::new(0.0, 0.0, 100.0);
        let m = w.arm_model;
        scara::command(&m, &mut w.arm, &goal);
        run(&mut w, &pinch(BLOCK_MM - squeeze), 1500);
        w
    }

    /// Friction carries the block while μ·2N ≥ m(g + a): N = K s/2 for a squeeze s, so
    /// the least squeeze is m(g + a)/(μK) = 0.149·(9.81 + 1.0)/(0.8·525) m = 3.8 mm
    /// while the arm accelerates upward at its 1 m/s², 3.5 mm at rest. 4.5 mm carries the
    /// block up with the arm; 3.0 mm leaves it on the table, the fingers sliding off it.
    #[test]
    fn a_block_is_carried_by_a_firm_squeeze_and_left_by_a_light_one() {
        let need = BLOCK_KG * (G_MM_S2 + 1000.0) * 1e-3 / (0.8 * STIFFNESS_N_PER_M * 1e-3);
        assert!((need - 3.84).abs() < 0.01, "{need}");
        let w = grasp_and_lift(4.5);
        assert_eq!(w.held, Some(0));
        assert!((w.blocks[0].centre.z - 125.0).abs() < 3.0, "{:?}", w.blocks[0].centre);
        // The weight loads the sensors' tangential axis: m g / 2 on each fingertip.
        let tangential = w.servo.contact[0].y.abs() + w.servo.contact[1].y.abs();
        assert!((tangential - BLOCK_KG * 9.81).abs() < 0.1, "{tangential}");
        let w = grasp_and_lift(3.0);
        assert_eq!(w.held, None);
        assert_eq!(w.blocks[0].centre.z, HALF);
        assert_eq!(w.drops, 0);
    }

    /// Held aloft, the block falls when the squeeze is eased below what carries it, to
    /// the table within the robot's reach: a drop the operator can pick up.
    #[test]
    fn a_block_eased_in_the_air_slips_and_drops() {
        let mut w = grasp_and_lift(6.0);
        assert_eq!(w.held, Some(0));
        for k in 0..500 {
            w.tick(&pinch(BLOCK_MM - 3.0), 3.0 + k as f64 * DT, 0.0);
        }
        assert_eq!(w.held, None);
        assert_eq!(w.blocks[0].centre.z, HALF);
        assert_eq!((w.drops, w.failure.as_deref()), (1, None));
    }

    /// The tower stands while the centre of mass above every block is over its top
    /// face: two blocks each 20 mm off the one below stand one on one, but the pair's
    /// centre of mass is 30 mm off the base, and the tower falls.
    #[test]
    fn the_tower_topples_when_its_centre_of_mass_leaves_a_face() {
        let layout = Layout::default();
        let mut w = World::new(&layout, &pinch(70.0), 1).unwrap();
        let spot = layout.target;
        let at = |dx: f64, z: f64| Vector3::new(spot.x + dx, spot.y, z);
        w.blocks[0].centre = at(0.0, 100.0);
        w.settle(0, 0.0);
        assert_eq!(w.tower, [0]);
        w.blocks[1].centre = at(20.0, HALF + BLOCK_MM);
        w.settle(1, 0.0);
        assert_eq!((w.tower.len(), w.failure.as_deref()), (2, None));
        w.blocks[2].centre = at(40.0, HALF + 2.0 * BLOCK_MM);
        w.settle(2, 0.0);
        assert_eq!(w.failure.as_deref(), Some("the tower toppled"));
        // Dropped onto the tower from a height: a failure of its own.
        let mut w = World::new(&layout, &pinch(70.0), 1).unwrap();
        w.blocks[0].centre = at(0.0, HALF);
        w.settle(0, 0.0);
        w.blocks[1].centre = at(5.0, 140.0);
        w.settle(1, 65.0);
        assert_eq!(w.failure.as_deref(), Some("a block dropped onto the tower"));
    }

    /// The grip the plan sets: open, the fingers go to the opening; grasping without
    /// feedback, they close until they touch; with feedback, they close while less than
    /// contact is felt and open while more than the 2 N target is felt.
    #[test]
    fn the_grip_opens_closes_and_regulates_on_what_is_felt() {
        let subject = Subject::new(1, 0).unwrap();
        let grip = Behaviour::Grip { target_n: TARGET_FELT_N, open_mm: OPEN_MM };
        let steps = |op: &mut Operator, feel: f64, n: usize| {
            for k in 0..n {
                op.step(k as f64 * 0.01, 0.01, (feel, feel, 0.0));
            }
            op.judge_separation()
        };
        let mut op = Operator::new(subject.seed, grip, false).unwrap();
        assert!((steps(&mut op, 0.0, 200) / OPEN_MM - 1.0).abs() < 0.15);
        op.grasp = true;
        assert_eq!(steps(&mut op, 0.0, 300), 0.0);
        let mut op = Operator::new(subject.seed, grip, true).unwrap();
        let open = steps(&mut op, 0.0, 200);
        op.grasp = true;
        let closing = steps(&mut op, 0.0, 100);
        assert!(closing < open - 20.0, "{open} → {closing}");
        // Contact felt above the target: the squeeze eases (12 mm/s per newton).
        let easing = steps(&mut op, 3.0, 100);
        assert!(easing > closing + 5.0, "{closing} → {easing}");
        let tighter = steps(&mut op, 1.0, 100);
        assert!(tighter < easing - 5.0, "{easing} → {tighter}");
    }

    /// One operator's whole trials, with feedback and without: four blocks stacked in
    /// 35 to 60 s, the tower's blocks within a few millimetres of each other, the
    /// squeeze regulated to a few newtons with feedback and pinched hard without.
    #[test]
    fn one_operator_stacks_four_blocks() {
        let subject = Subject::new(1, 0).unwrap();
        for on in [true, false] {
            let r = trial(&subject, 11, on, &Layout::default()).unwrap();
            let s = r.trial.seconds.unwrap_or_else(|| panic!("{:?}", r.trial.failure));
            assert!((35.0..60.0).contains(&s), "{s} s");
            assert_eq!(r.offsets_mm.len(), 3);
            assert!(r.offsets_mm.iter().all(|o| *o < 10.0), "{:?}", r.offsets_mm);
            if on {
                assert!((1.5..6.0).contains(&r.max_force_n), "{}", r.max_force_n);
            } else {
                assert!(r.max_force_n > 10.0, "{}", r.max_force_n);
            }
        }
    }
}
