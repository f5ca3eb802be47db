//! The exploratory procedure of Sec. 3.3 (Figure 3-1): phase 1 turns the object clockwise
//! between the two fingers, phase 2 holds it between the left finger and the palm while
//! the right finger rolls and slides over it, phase 3 holds it with the right finger while
//! the left explores. A phase ends at a workspace limit or when its grasp would become
//! unstable; when the next phase's grasp is not stable it is skipped (transitions (4));
//! with no stable grasp left the procedure stops. Beyond the thesis, [`Mode::Recovering`]
//! watches the holding finger's force for a slip, finds the object again by laying fresh
//! touches onto the outline measured so far, and resumes.
//!
//! The procedure sees only [`Readings`]; its object frame is its own estimate.

use std::f64::consts::PI;

use nalgebra::{Isometry2, Point2, Vector2};
use waldo_robot::{wrap, RobotFinger, RobotModel, MAX_JOINTS};

use crate::estimate::{relocate, PathTracker, Touch};
use crate::rolling::{rolled_tip, LocalSurface};
use crate::sensors::Readings;
use crate::stability::{stability_margin, Contact};
use crate::world::TipPose;

/// The thesis's procedure alone, or with the slip states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Thesis,
    Recovering,
}

/// An event of `phases.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event {
    Workspace,
    Unstable,
    Skip,
    Slip,
    Recovered,
    Dropped,
    Done,
}

impl Event {
    pub fn name(self) -> &'static str {
        match self {
            Event::Workspace => "workspace",
            Event::Unstable => "unstable",
            Event::Skip => "skip",
            Event::Slip => "slip",
            Event::Recovered => "recovered",
            Event::Dropped => "dropped",
            Event::Done => "done",
        }
    }
}

/// The procedure's constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProcedureParams {
    /// Friction the procedure assumes (the thesis: 1.0 for rubber tips).
    pub mu_assumed: f64,
    /// Stability margin a grasp must keep while turning (rad), and that the next phase's
    /// grasp must have to be taken.
    pub margin: f64,
    pub next_margin: f64,
    /// Stability margin of the next phase's grasp at which an exploring finger has reached
    /// "a location that will allow it to hold the object in the next phase" (rad).
    pub placed_margin: f64,
    /// Squeeze of a holding grasp and contact force of an exploring tip (N).
    pub grasp_n: f64,
    pub explore_n: f64,
    /// The tips' normal stiffness as the procedure knows it (N/mm).
    pub tip_stiffness: f64,
    /// Exploring step along the surface (mm) and turning step of phase 1 (rad).
    pub step_mm: f64,
    pub turn_step: f64,
    /// Share of the pure-rolling travel of a contact in phase 1 (0 none, 1 tip in place).
    pub roll_share: f64,
    /// Control period (s).
    pub dt: f64,
}

impl Default for ProcedureParams {
    fn default() -> Self {
        ProcedureParams {
            mu_assumed: 1.0,
            margin: 0.08,
            next_margin: 0.03,
            placed_margin: 0.45,
            grasp_n: 2.0,
            explore_n: 0.25,
            tip_stiffness: 1.0,
            step_mm: 0.25,
            turn_step: 0.4f64.to_radians(),
            roll_share: 0.5,
            dt: 0.01,
        }
    }
}

/// A finger's place in the workspace heuristic: four regions of its reachable area, each
/// with the fingertip orientation that leaves its joints the most room.
pub struct Regions {
    centre: Point2<f64>,
    preferred: [f64; 4],
}

impl Regions {
    /// Sample the finger's reachable area and find each quadrant's preferred orientation.
    pub fn of(f: &RobotFinger, palm_y: f64) -> Self {
        let mid = f.mid_range();
        let mut q = vec![0.0; f.dof()];
        let mut pts = Vec::new();
        for ix in -16..=16 {
            for iy in 0..=28 {
                let p = Point2::new(ix as f64 * 5.0, palm_y + 8.0 + iy as f64 * 5.0);
                if f.ik(p, &mid, &mut q).is_ok() {
                    pts.push(p);
                }
            }
        }
        let n = pts.len().max(1) as f64;
        let centre = Point2::from(pts.iter().fold(Vector2::zeros(), |a, p| a + p.coords) / n);
        let mut preferred = [0.0; 4];
        for (r, slot) in preferred.iter_mut().enumerate() {
            let here: Vec<&Point2<f64>> = pts.iter().filter(|p| quadrant(&centre, p) == r).collect();
            let c = if here.is_empty() {
                centre
            } else {
                Point2::from(here.iter().fold(Vector2::zeros(), |a, p| a + p.coords) / here.len() as f64)
            };
            let best = roomiest(f, &c);
            *slot = best.1;
        }
        Regions { centre, preferred }
    }

    pub fn preferred(&self, p: &Point2<f64>) -> f64 {
        self.preferred[quadrant(&self.centre, p)]
    }
}

/// The fingertip orientation at `c` that leaves the finger the most room to turn its
/// tip either way: the middle of the widest run of orientations (sampled every 2°) that
/// the finger reaches there within its joint ranges; and that run's width (rad, −∞ when
/// none).
pub fn roomiest(f: &RobotFinger, c: &Point2<f64>) -> (f64, f64) {
    const N: usize = 180;
    let mid = f.mid_range();
    let mut q = vec![0.0; f.dof()];
    let phi = |k: usize| -PI + k as f64 * 2.0 * PI / N as f64;
    let mut ok = [false; N];
    for (k, slot) in ok.iter_mut().enumerate() {
        *slot = f.ik_pose(*c, phi(k), &mid, &mut q).is_ok();
    }
    if ok.iter().all(|v| *v) {
        return (2.0 * PI, -PI / 2.0);
    }
    let Some(gap) = ok.iter().position(|v| !*v) else { return (f64::NEG_INFINITY, -PI / 2.0) };
    // Runs of feasible samples, walking once round from a gap.
    let (mut best, mut run) = ((0usize, 0usize), 0usize);
    for step in 1..=N {
        let k = (gap + step) % N;
        if ok[k] {
            run += 1;
            if run > best.1 {
                best = (k, run);
            }
        } else {
            run = 0;
        }
    }
    if best.1 == 0 {
        return (f64::NEG_INFINITY, -PI / 2.0);
    }
    let centre = (best.0 + N - (best.1 - 1) / 2) % N;
    (best.1 as f64 * 2.0 * PI / N as f64, wrap(phi(centre)))
}

fn quadrant(c: &Point2<f64>, p: &Point2<f64>) -> usize {
    match (p.x >= c.x, p.y >= c.y) {
        (true, true) => 0,
        (false, true) => 1,
        (false, false) => 2,
        (true, false) => 3,
    }
}

/// The procedure's state: its estimate of the object, what it has measured, its fingers.
pub struct Procedure {
    pub mode: Mode,
    pub params: ProcedureParams,
    robot: RobotModel,
    regions: [Regions; 2],
    /// Joint angles of each finger's last solve (the first `dof` entries).
    q: [[f64; MAX_JOINTS]; 2],
    dof: [usize; 2],
    radius: [f64; 2],
    palm_y: f64,
    /// Bounding radius it was told (mm).
    pub bound: f64,
    /// Object frame → world, as estimated.
    pub pose: Isometry2<f64>,
    pub turned: f64,
    pub touches: Vec<Touch>,
    trackers: [PathTracker; 2],
    /// Each finger's latest contact (object frame) and normal angle.
    last: [Option<(Point2<f64>, f64)>; 2],
    curvature: [f64; 2],
    pass: usize,
    pub slips: usize,
    pub recoveries: usize,
    /// How far the object is lifted above where it will be set down (mm).
    lifted: f64,
    /// The tips' heights when phase 1 started turning.
    tip_y: [f64; 2],
    /// How far the last phase got: rad turned or mm travelled.
    pub progress: f64,
    /// Each tip's height at its last reached command: a tip below the palm's clearance
    /// may rise, not sink.
    low_y: [f64; 2],
}

/// What a phase's step loop asks of the simulation.
pub trait Plant {
    /// Command the fingertips, advance one control period, read the sensors.
    fn step(&mut self, cmd: [TipPose; 2]) -> Readings;
    /// Shown the procedure after a step that changed its estimate of the object (for a
    /// live view or a trace; it must not change the run). Nothing by default.
    fn watch(&mut self, _proc: &Procedure) {}
}

/// How a phase ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    Workspace,
    Unstable,
    Slip,
    Lost,
    Done,
}

/// Most turning of one phase 1 (rad).
const MAX_TURN: f64 = 100.0 * PI / 180.0;
/// Share of the friction cone past which a holding contact is taken to be giving.
const CONE_SHARE: f64 = 0.8;
/// Surface normal directions (world) where the exploring fingers stop: the right finger
/// on the upper right, the left finger on the lower left, ready for the next grasps.
const END_RIGHT: f64 = 70.0 * PI / 180.0;
const END_LEFT: f64 = -110.0 * PI / 180.0;
/// Room to turn the tip either way that phase 1 keeps for the next phase (rad).
const PHASE1_ROOM: f64 = 0.12;
/// How a fresh grasp's force directions weigh against its tips' stand-offs when it finds
/// the object again (mm of stand-off a radian of normal).
const NORMAL_MM_PER_RAD: f64 = 3.0;

impl Procedure {
    pub fn new(mode: Mode, robot: RobotModel, origin: Point2<f64>, bound: f64, palm_y: f64) -> Self {
        let regions = [Regions::of(&robot.fingers[0], palm_y), Regions::of(&robot.fingers[1], palm_y)];
        let dof = [robot.fingers[0].dof(), robot.fingers[1].dof()];
        let mut q = [[0.0; MAX_JOINTS]; 2];
        for i in 0..2 {
            q[i][..dof[i]].copy_from_slice(&robot.fingers[i].mid_range());
        }
        let radius = [robot.fingers[0].tip_radius, robot.fingers[1].tip_radius];
        Procedure {
            mode,
            params: ProcedureParams::default(),
            robot,
            regions,
            q,
            dof,
            radius,
            palm_y,
            bound,
            pose: Isometry2::new(origin.coords, 0.0),
            turned: 0.0,
            touches: Vec::new(),
            trackers: [PathTracker::default(), PathTracker::default()],
            last: [None, None],
            curvature: [1.0 / bound, 1.0 / bound],
            pass: 0,
            slips: 0,
            recoveries: 0,
            lifted: 0.0,
            tip_y: [0.0; 2],
            progress: 0.0,
            low_y: [f64::INFINITY; 2],
        }
    }

    /// Whether the fingertip pose is in the finger's workspace (and clear of the palm);
    /// on success the joint angles are kept as the next solve's start.
    fn reach(&mut self, i: usize, t: &TipPose, free_orientation: bool) -> bool {
        // Lifted, the tips keep clear of the palm for the set-down to come; one already
        // lower may rise but not sink.
        let floor = if self.lifted > 0.0 {
            (self.palm_y + self.radius[i] + self.lifted + 5.0).min(self.tip_y[i] - 0.5)
        } else {
            let clear = self.palm_y + self.radius[i] + 0.5;
            if self.mode == Mode::Recovering {
                clear.min(self.low_y[i])
            } else {
                clear
            }
        };
        if t.centre.y < floor {
            return false;
        }
        let f = &self.robot.fingers[i];
        let n = self.dof[i];
        let prev = self.q[i];
        let mut q = prev;
        let mut ok = f.ik_pose(t.centre, t.phi, &prev[..n], &mut q[..n]).is_ok()
            || (free_orientation && f.ik(t.centre, &prev[..n], &mut q[..n]).is_ok());
        if ok && self.lifted > 0.0 {
            // Lifted, the tip must also be able to set the object down from there: straight
            // down by the lift, turning as it must.
            let mut down = q;
            let below = t.centre - Vector2::new(0.0, self.lifted);
            ok = f.ik(below, &q[..n], &mut down[..n]).is_ok();
        }
        if ok {
            self.q[i] = q;
            self.low_y[i] = t.centre.y;
        }
        ok
    }

    /// [`reach`](Self::reach) with room to turn the tip by `margin` either way.
    fn reach_with_room(&mut self, i: usize, t: &TipPose, margin: f64) -> bool {
        let f = &self.robot.fingers[i];
        let n = self.dof[i];
        let prev = self.q[i];
        let mut q = prev;
        let room = [-margin, margin].iter().all(|d| f.ik_pose(t.centre, t.phi + d, &prev[..n], &mut q[..n]).is_ok());
        room && self.reach(i, t, false)
    }

    /// How far (rad, in steps of 0.1 up to 0.8) the finger could turn its tip either way
    /// at the pose; 0 when the pose itself is out of reach.
    fn turn_room(&self, i: usize, t: &TipPose) -> f64 {
        let f = &self.robot.fingers[i];
        let n = self.dof[i];
        let prev = self.q[i];
        let mut q = prev;
        if f.ik_pose(t.centre, t.phi, &prev[..n], &mut q[..n]).is_err() {
            return 0.0;
        }
        let mut room = 0.0;
        for k in 1..=8 {
            let d = 0.1 * k as f64;
            if [-d, d].iter().any(|e| f.ik_pose(t.centre, t.phi + e, &prev[..n], &mut q[..n]).is_err()) {
                break;
            }
            room = d;
        }
        room
    }

    /// The finger's orientation after a solve (the free-orientation fallback may change it).
    fn phi_of(&self, i: usize) -> f64 {
        self.robot.fingers[i].tip(&self.q[i][..self.dof[i]]).1
    }

    /// The outline has been traversed: the touches leave no gap longer than 4 % of the
    /// outline's length (the report's criterion is 5 %).
    pub fn traversed(&self) -> bool {
        let pts: Vec<Point2<f64>> = self.touches.iter().map(|t| t.point).collect();
        crate::estimate::coverage(&pts, 0.04).0
    }

    /// A finger's contact as the procedure believes it (world).
    fn contact(&self, i: usize) -> Option<Contact> {
        self.last[i]
            .map(|(p, a)| Contact { point: self.pose * p, normal: self.pose.rotation * Vector2::new(a.cos(), a.sin()) })
    }

    /// Where the object rests on the palm, as far as the procedure can tell.
    fn palm_contact(&self) -> Contact {
        let low = self.touches.iter().map(|t| self.pose * t.point).min_by(|a, b| a.y.total_cmp(&b.y));
        let point = match low {
            Some(p) if p.y < self.palm_y + 2.0 => Point2::new(p.x, self.palm_y),
            _ => Point2::new(self.pose.translation.x, self.palm_y),
        };
        Contact { point, normal: Vector2::new(0.0, -1.0) }
    }

    /// The stability margin of the grasp of phase `phase` as things stand.
    pub fn grasp_margin(&self, phase: u8) -> f64 {
        let mu = self.params.mu_assumed;
        match phase {
            1 => match (self.contact(0), self.contact(1)) {
                (Some(a), Some(b)) => stability_margin(&a, &b, mu),
                _ => -PI,
            },
            2 => self.contact(0).map_or(-PI, |a| stability_margin(&a, &self.palm_contact(), mu)),
            _ => self.contact(1).map_or(-PI, |a| stability_margin(&a, &self.palm_contact(), mu)),
        }
    }

    fn record(&mut self, i: usize, r: &Readings, normal_force: f64) {
        let local = self.pose.inverse_transform_point(&r.tips[i].centre);
        self.trackers[i].push(local, normal_force);
        if let Some((p, a, c)) = self.trackers[i].contact(self.radius[i], self.params.tip_stiffness) {
            self.last[i] = Some((p, a));
            self.touches.push(Touch { point: p, normal_angle: a, pass: self.pass, centre: c });
        }
        if let Some(k) = self.trackers[i].curvature(self.radius[i]) {
            self.curvature[i] = k;
        }
    }

    /// Beyond the thesis: let go of the object and take the fingers back to where a grasp
    /// from either side at the height of its origin starts, each first easing off its contact
    /// slowly with its orientation held (sideways where the palm is in the way), then backing
    /// away, then out sideways, then to that height, so that a fresh
    /// [`approach`](Self::approach) can follow. The object is taken to stay where it is set.
    pub fn release(&mut self, plant: &mut impl Plant, r0: Readings, now: &mut f64) {
        let p = self.params;
        let mut r = r0;
        let mut cmd = r.tips;
        let o = self.pose.translation.vector;
        let y = o.y.max(self.palm_y + self.radius[0] + 2.0);
        let side = [o.x - self.bound - self.radius[0] - 6.0, o.x + self.bound + self.radius[1] + 6.0];
        let out_dir: [Vector2<f64>; 2] = std::array::from_fn(|i| {
            r.force[i].try_normalize(1e-9).unwrap_or(Vector2::new(if i == 0 { -1.0 } else { 1.0 }, 0.0))
        });
        // Ease off first, slowly and without turning the tips (a tip that turns while it still
        // presses rolls the object with it): 3 mm along each force, 0.1 mm a step.
        for _ in 0..30 {
            for i in 0..2 {
                // Along the force, or where that is out of reach (a tip low by the palm),
                // straight out sideways.
                let side_dir = Vector2::new(out_dir[i].x.signum(), 0.0);
                for dir in [out_dir[i], side_dir] {
                    let next = TipPose { centre: cmd[i].centre + dir * 0.1, ..cmd[i] };
                    if self.reach(i, &next, false) {
                        cmd[i] = next;
                        break;
                    }
                }
            }
            r = plant.step(cmd);
            *now += p.dt;
        }
        let mut go = |this: &mut Self, to: [Point2<f64>; 2], cmd: &mut [TipPose; 2], r: &mut Readings| {
            for _ in 0..400 {
                let mut moved = false;
                for i in 0..2 {
                    let d = to[i] - cmd[i].centre;
                    if d.norm() < 1e-6 {
                        continue;
                    }
                    let next = TipPose { centre: cmd[i].centre + d * (0.5 / d.norm()).min(1.0), ..cmd[i] };
                    if this.reach(i, &next, true) {
                        cmd[i] = TipPose { phi: this.phi_of(i), ..next };
                        moved = true;
                    }
                }
                if !moved {
                    break;
                }
                *r = plant.step(*cmd);
                *now += p.dt;
            }
        };
        let away: [Point2<f64>; 2] = std::array::from_fn(|i| cmd[i].centre + out_dir[i] * 6.0);
        go(self, away, &mut cmd, &mut r);
        let out = [Point2::new(side[0], cmd[0].centre.y), Point2::new(side[1], cmd[1].centre.y)];
        go(self, out, &mut cmd, &mut r);
        go(self, [Point2::new(side[0], y), Point2::new(side[1], y)], &mut cmd, &mut r);
        self.last = [None, None];
        self.trackers[0].clear();
        self.trackers[1].clear();
        self.pass += 1;
    }

    /// Beyond the thesis: after a fresh grasp, find the object again. The object let go
    /// rolls on the rubber palm (a circle is in neutral balance on it; an ellipse or a
    /// polygon set down tilted tips back): turning by δθ about its contact with the palm
    /// moves its origin sideways by −h δθ, h the origin's height above the palm. The
    /// outline measured so far, so rolled and shifted, must stand off each tip's centre by
    /// the tip's radius less its compression, its normal there along the tip's force. Both
    /// a roll and a slide along the palm without turning are fitted (each with a small
    /// drop); the roll is taken unless the slide fits better by 0.1 mm, if the one taken
    /// leaves under 0.7 mm; otherwise the estimate stands. Returns whether the pose was
    /// changed.
    pub fn relocate_on_grasp(&mut self, r: &Readings) -> bool {
        let p = self.params;
        // The outline measured so far, thinned to about a millimetre, with its normals.
        let mut model: Vec<(Point2<f64>, f64)> = Vec::new();
        for t in &self.touches {
            if model.last().map_or(true, |q| (q.0 - t.point).norm() >= 1.0) {
                model.push((t.point, t.normal_angle));
            }
        }
        if model.len() < 40 {
            return false;
        }
        let stand = [0, 1].map(|i| self.radius[i] - r.force[i].norm() / p.tip_stiffness);
        // Each tip is pushed out along the surface normal (the squeeze is light on friction).
        let pushed = [0, 1].map(|i| r.force[i].y.atan2(r.force[i].x));
        let (o, angle) = (self.pose.translation.vector, self.pose.rotation.angle());
        let h = (o.y - self.palm_y).max(1.0);
        // The pose after a sideways move dx and a drop dy, rolled (δθ = −dx / h) or not.
        let moved = |dx: f64, dy: f64, roll: bool| {
            let turn = if roll { -dx / h } else { 0.0 };
            Isometry2::new(o + Vector2::new(dx, dy), angle + turn)
        };
        // Per tip: its stand-off from the nearest point of the outline against the expected
        // one, and that point's normal against the force's direction (3 mm a radian).
        let residual = |pose: &Isometry2<f64>| -> f64 {
            (0..2)
                .map(|i| {
                    let (d, a) = model
                        .iter()
                        .map(|q| ((r.tips[i].centre - pose * q.0).norm(), q.1))
                        .fold((f64::INFINITY, 0.0), |best, x| if x.0 < best.0 { x } else { best });
                    let turn = wrap(a + pose.rotation.angle() - pushed[i]);
                    (d - stand[i]).powi(2) + (NORMAL_MM_PER_RAD * turn).powi(2)
                })
                .sum()
        };
        let fit = |roll: bool| -> (f64, f64, f64) {
            // Sideways first, coarse to fine, then sideways and down together.
            let (mut bx, mut by, mut be) = (0.0, 0.0, residual(&moved(0.0, 0.0, roll)));
            for step in [2.0, 0.5, 0.1, 0.02] {
                let centre = bx;
                for k in -12..=12 {
                    let x = centre + k as f64 * step;
                    let e = residual(&moved(x, 0.0, roll));
                    if e < be {
                        (bx, be) = (x, e);
                    }
                }
            }
            for step in [0.5, 0.1, 0.02] {
                let (cx, cy) = (bx, by);
                for i in -4..=4 {
                    for j in -4..=4 {
                        let (x, y) = (cx + i as f64 * step, cy + j as f64 * step);
                        // The tips, beside the object, hardly see its height: a drop
                        // costs as if its every 3 mm were 1 mm of misfit.
                        let e = residual(&moved(x, y, roll)) + (y / 3.0).powi(2);
                        if e < be {
                            (bx, by, be) = (x, y, e);
                        }
                    }
                }
            }
            (bx, by, (residual(&moved(bx, by, roll)) / 2.0).sqrt())
        };
        // Rolled, unless sliding fits clearly better (a circle fits both alike).
        let (rolled, slid) = (fit(true), fit(false));
        let (dx, dy, roll, misfit) = if rolled.2 <= slid.2 + 0.1 {
            (rolled.0, rolled.1, true, rolled.2)
        } else {
            (slid.0, slid.1, false, slid.2)
        };
        if !(misfit < 0.7) {
            return false;
        }
        let pose = moved(dx, dy, roll);
        self.turned += wrap(pose.rotation.angle() - angle);
        self.pose = pose;
        // The contacts the grasp holds, in the corrected frame.
        for i in 0..2 {
            let n = r.force[i].try_normalize(1e-9).unwrap_or(Vector2::x());
            let c = r.tips[i].centre - n * stand[i];
            let local_n = self.pose.rotation.inverse() * n;
            self.last[i] = Some((self.pose.inverse_transform_point(&c), local_n.y.atan2(local_n.x)));
        }
        true
    }

    /// Where a grasp from either side starts: each tip 6 mm outside the bounding circle
    /// about the estimated origin, at the origin's height (or just above the palm), turned
    /// to where it has the most room.
    pub fn open_pose(&self) -> [TipPose; 2] {
        let o = self.pose.translation.vector;
        let y = o.y.max(self.palm_y + self.radius[0] + 2.0);
        let centre = [
            Point2::new(o.x - self.bound - self.radius[0] - 6.0, y),
            Point2::new(o.x + self.bound + self.radius[1] + 6.0, y),
        ];
        std::array::from_fn(|i| TipPose { centre: centre[i], phi: roomiest(&self.robot.fingers[i], &centre[i]).1 })
    }

    /// Close both fingers on the object from either side at the height of its origin.
    pub fn approach(&mut self, plant: &mut impl Plant, now: &mut f64) -> Option<Readings> {
        let mut cmd = self.open_pose();
        for i in 0..2 {
            if !self.reach(i, &cmd[i], true) {
                return None;
            }
            cmd[i].phi = self.phi_of(i);
        }
        let mut r = plant.step(cmd);
        let mut touching = [false; 2];
        // The last three force readings of each tip: a touch is their mean over 0.3 N, well
        // clear of the sensors' noise.
        let mut recent = [[Vector2::zeros(); 3]; 2];
        for k in 0..4000 {
            *now += self.params.dt;
            for i in 0..2 {
                let inward = if i == 0 { 1.0 } else { -1.0 };
                let f = r.force[i].norm();
                recent[i][k % 3] = r.force[i];
                if k >= 2 && (recent[i].iter().sum::<Vector2<f64>>() / 3.0).norm() > 0.3 {
                    touching[i] = true;
                }
                // A tip that touches first waits for the other (pressing on alone, it would
                // push the object along the palm), then both squeeze to the grasp force.
                let err = match (touching[i], touching[1 - i]) {
                    (false, _) => 0.1,
                    (true, false) => 0.0,
                    (true, true) => (self.params.grasp_n - f) / self.params.tip_stiffness,
                };
                let centre = cmd[i].centre + Vector2::new(inward * err.clamp(-0.25, 0.25), 0.0);
                // A touching tip keeps its orientation: one that turns while it presses rolls
                // the object with it.
                let phi = if touching[i] { cmd[i].phi } else { roomiest(&self.robot.fingers[i], &centre).1 };
                let next = TipPose { centre, phi };
                if self.reach(i, &next, !touching[i]) {
                    cmd[i] = TipPose { phi: self.phi_of(i), ..next };
                }
            }
            r = plant.step(cmd);
            if touching.iter().all(|t| *t) && (0..2).all(|i| (r.force[i].norm() - self.params.grasp_n).abs() < 0.1) {
                break;
            }
        }
        if !touching.iter().all(|t| *t) {
            return None;
        }
        for i in 0..2 {
            let n = r.force[i].try_normalize(1e-9).unwrap_or(Vector2::x());
            let depth = r.force[i].norm() / self.params.tip_stiffness;
            let c = r.tips[i].centre - n * (self.radius[i] - depth);
            let local_n = self.pose.rotation.inverse() * n;
            self.last[i] = Some((self.pose.inverse_transform_point(&c), local_n.y.atan2(local_n.x)));
        }
        Some(r)
    }

    /// Phase 1: lift the object clear of the palm, turn it clockwise between the fingers by
    /// pure rolling as far as workspace and stability allow, set it down again.
    pub fn phase1(&mut self, plant: &mut impl Plant, r0: Readings, now: &mut f64) -> (Ending, Readings) {
        let p = self.params;
        let mut r = r0;
        let mut cmd = r.tips;
        // Squeeze: each tip pushes towards the other's contact until it holds the grasp force.
        let (Some(c0), Some(c1)) = (self.contact(0), self.contact(1)) else { return (Ending::Unstable, r) };
        let line = (c1.point - c0.point).try_normalize(1e-9).unwrap_or(Vector2::x());
        for _ in 0..60 {
            let mut settled = true;
            for (i, u) in [(0usize, line), (1, -line)] {
                let err = p.grasp_n + r.force[i].dot(&u);
                settled &= err.abs() < 0.15;
                let next =
                    TipPose { centre: cmd[i].centre + u * (err / p.tip_stiffness * 0.25).clamp(-0.1, 0.1), ..cmd[i] };
                if self.reach(i, &next, false) {
                    cmd[i] = next;
                }
            }
            r = plant.step(cmd);
            *now += p.dt;
            if settled {
                break;
            }
        }
        if (0..2).any(|i| r.force[i].norm() < 0.5 * p.grasp_n) {
            self.progress = 0.0;
            return (Ending::Unstable, r);
        }
        // Lift until the bounding circle about the origin clears the palm.
        let lift = (self.bound + 1.5 - (self.pose.translation.y - self.palm_y)).max(0.0);
        let steps = (lift / 0.2).ceil() as usize;
        let mut raised = 0.0;
        for _ in 0..steps {
            let up = Vector2::new(0.0, lift / steps as f64);
            let next =
                [TipPose { centre: cmd[0].centre + up, ..cmd[0] }, TipPose { centre: cmd[1].centre + up, ..cmd[1] }];
            if !(self.reach(0, &next[0], false) && self.reach(1, &next[1], false)) {
                break;
            }
            cmd = next;
            raised += up.y;
            self.pose = Isometry2::new(self.pose.translation.vector + up, self.pose.rotation.angle());
            r = plant.step(cmd);
            plant.watch(self);
            *now += p.dt;
        }
        let lift = raised;
        self.lifted = lift.max(1e-6);
        // The weight the tips carry, lifted (the object pushes down on them).
        let load = |r: &Readings| -(r.force[0].y + r.force[1].y);
        let mut lifted_load = 0.0;
        for _ in 0..5 {
            r = plant.step(cmd);
            *now += p.dt;
            lifted_load += load(&r) / 5.0;
        }
        self.tip_y = [cmd[0].centre.y, cmd[1].centre.y];
        let start_pose = self.pose;
        let theta0 = start_pose.rotation.angle();
        let mut surf = [LocalSurface { point: Point2::origin(), normal_angle: 0.0, curvature: 0.0 }; 2];
        let mut phi0 = [0.0; 2];
        for i in 0..2 {
            let Some((pt, a)) = self.last[i] else {
                self.lifted = 0.0;
                return (Ending::Unstable, r);
            };
            let k = self.curvature[i].clamp(0.0, crate::estimate::MAX_CURVATURE);
            surf[i] = LocalSurface { point: pt, normal_angle: a, curvature: k };
            phi0[i] = cmd[i].phi;
        }
        let offset = [self.radius[0] - p.grasp_n / p.tip_stiffness, self.radius[1] - p.grasp_n / p.tip_stiffness];
        // Where each tip stands now against where the plan puts it before any turning (the
        // squeeze and the lift have moved it), in the contact's normal and tangent: the plan
        // carries that difference along, so that its first command does not jump.
        let mut bias = [(0.0, 0.0); 2];
        for i in 0..2 {
            let (c, _) = rolled_tip(&surf[i], 0.0, &start_pose, theta0, phi0[i], offset[i], offset[i]);
            let b = start_pose.rotation * Vector2::new(surf[i].normal_angle.cos(), surf[i].normal_angle.sin());
            let d = cmd[i].centre - c;
            if self.mode == Mode::Recovering {
                bias[i] = (d.dot(&b), b.perp(&d));
            }
        }
        let carried = |i: usize, si: f64, pose: &Isometry2<f64>, c: Point2<f64>| {
            let (_, b) = surf[i].at(si);
            let n = pose.rotation * Vector2::new(b.cos(), b.sin());
            c + n * bias[i].0 + Vector2::new(-n.y, n.x) * bias[i].1
        };
        let mut s = [0.0; 2];
        let mut turned: f64 = 0.0;
        let mut ending = Ending::Workspace;
        let centre = Point2::from(start_pose.translation.vector);
        // The internal force is regulated along the line between the contacts (Sec. 3.3.2).
        let mut squeeze = [0.0f64; 2];
        for k in 0..((MAX_TURN / p.turn_step) as usize) {
            let dtheta = -p.turn_step;
            let pose = Isometry2::rotation_wrt_point(nalgebra::UnitComplex::new(turned + dtheta), centre) * start_pose;
            let mut next = cmd;
            let mut ns = s;
            let mut reached = true;
            for i in 0..2 {
                let rho = if surf[i].curvature > 1e-6 { (1.0 / surf[i].curvature).min(self.bound) } else { self.bound };
                let mut found = false;
                if self.mode == Mode::Recovering {
                    // Beyond the thesis: of the shares of rolling travel, the one that leaves
                    // the finger the most room, both to turn its tip and above the palm, with
                    // a preference for the left contact riding up with the object (towards
                    // where it will hold it in phase 2) and the right one rolling in place.
                    let mut best: Option<(f64, TipPose, f64)> = None;
                    for k in 0..=10 {
                        let share = k as f64 / 10.0;
                        let si = s[i] - share * dtheta * rho;
                        let (c, phi) = rolled_tip(&surf[i], si, &pose, theta0, phi0[i], offset[i], offset[i]);
                        let c = carried(i, si, &pose, c);
                        let t = TipPose { centre: c, phi };
                        let room = self.turn_room(i, &t);
                        if room < PHASE1_ROOM {
                            continue;
                        }
                        let height = c.y - (self.palm_y + self.radius[i] + self.lifted + 5.0);
                        let prefer = if i == 0 { 1.0 - share } else { share };
                        let score = (room / 0.6).min(1.0).min(height / 6.0) + 0.15 * prefer;
                        if best.map_or(true, |b| score > b.0) {
                            best = Some((score, t, si));
                        }
                    }
                    if let Some((_, t, si)) = best {
                        if self.reach(i, &t, false) {
                            next[i] = t;
                            ns[i] = si;
                            found = true;
                        }
                    }
                } else {
                    // The share of rolling travel that keeps the finger in its workspace, the
                    // planned one first; the left contact rides up with the object rather
                    // (phase 1 is "to bring the left finger into a suitable location for
                    // holding the object").
                    let shares = if i == 0 {
                        [0.0, 0.1, 0.3, p.roll_share, 0.7, 0.9, 1.0]
                    } else {
                        [p.roll_share, 0.7, 0.3, 0.9, 0.1, 1.0, 0.0]
                    };
                    for share in shares {
                        let si = s[i] - share * dtheta * rho;
                        let (c, phi) = rolled_tip(&surf[i], si, &pose, theta0, phi0[i], offset[i], offset[i]);
                        let c = carried(i, si, &pose, c);
                        let t = TipPose { centre: c, phi };
                        if self.reach_with_room(i, &t, PHASE1_ROOM) {
                            next[i] = t;
                            ns[i] = si;
                            found = true;
                            break;
                        }
                    }
                }
                reached &= found;
            }
            if !reached {
                break;
            }
            // Both tips move by the same amount, oppositely, so the squeeze does not push the
            // object about.
            let u = (next[1].centre - next[0].centre).try_normalize(1e-9).unwrap_or(Vector2::x());
            let along = 0.5 * (-r.force[0].dot(&u) + r.force[1].dot(&u));
            squeeze[0] = (squeeze[0] + (p.grasp_n - along) / p.tip_stiffness * 0.2).clamp(-3.0, 3.0);
            next[0].centre += u * squeeze[0];
            next[1].centre -= u * squeeze[0];
            // The grasp after this step, from the rolled contacts.
            let contact = |i: usize| {
                let (pt, b) = surf[i].at(ns[i]);
                Contact { point: pose * pt, normal: pose.rotation * Vector2::new(b.cos(), b.sin()) }
            };
            if stability_margin(&contact(0), &contact(1), p.mu_assumed) < p.margin {
                ending = Ending::Unstable;
                break;
            }
            cmd = next;
            s = ns;
            turned += dtheta;
            self.pose = pose;
            r = plant.step(cmd);
            plant.watch(self);
            *now += p.dt;
            // The force sensors tell a contact near the edge of its friction cone: the grasp
            // is starting to give.
            let giving = (0..2).any(|i| {
                let (_, b) = surf[i].at(s[i]);
                let n = pose.rotation * Vector2::new(b.cos(), b.sin());
                let fn_ = r.force[i].dot(&n);
                let ft = r.force[i].perp(&n).abs();
                fn_ < 0.3 * p.grasp_n || ft > CONE_SHARE * p.mu_assumed * fn_
            });
            for i in 0..2 {
                let (pt, b) = surf[i].at(s[i]);
                self.last[i] = Some((pt, b));
                let c = pose.inverse_transform_point(&r.tips[i].centre);
                self.touches.push(Touch { point: pt, normal_angle: b, pass: self.pass, centre: c });
            }
            if giving && k >= 5 {
                ending = Ending::Unstable;
                break;
            }
        }
        self.turned += turned;
        self.progress = -turned;
        self.pass += 1;
        self.lifted = 0.0;
        // Set it down: lower by the lift, then on (up to 3 mm, the object having sagged in
        // the grasp) until the palm takes most of the weight the tips carried.
        let steps = (lift / 0.1).ceil() as usize;
        let mut recent = [lifted_load; 5];
        for k in 0..steps + 30 {
            if k >= steps && (lifted_load < 0.2 || recent.iter().sum::<f64>() / 5.0 < 0.3 * lifted_load) {
                break;
            }
            let down = Vector2::new(0.0, -(lift / steps.max(1) as f64).min(0.1));
            let next = [
                TipPose { centre: cmd[0].centre + down, ..cmd[0] },
                TipPose { centre: cmd[1].centre + down, ..cmd[1] },
            ];
            // Its orientation kept where it can be (a tip that turns while it presses rolls
            // the object), else turning as it must.
            if !(self.reach(0, &next[0], true) && self.reach(1, &next[1], true)) {
                break;
            }
            cmd = [TipPose { phi: self.phi_of(0), ..next[0] }, TipPose { phi: self.phi_of(1), ..next[1] }];
            if k < steps {
                self.pose = Isometry2::new(self.pose.translation.vector + down, self.pose.rotation.angle());
            }
            r = plant.step(cmd);
            plant.watch(self);
            *now += p.dt;
            recent[k % 5] = load(&r);
        }
        (ending, r)
    }

    /// Phases 2 and 3: finger `hold` presses the object onto the palm, finger `explore`
    /// rolls and slides counter-clockwise over it, its orientation interpolated towards the
    /// preferred one of the region where it is expected to end.
    pub fn explore(
        &mut self,
        hold: usize,
        explore: usize,
        plant: &mut impl Plant,
        r0: Readings,
        now: &mut f64,
    ) -> (Ending, Readings) {
        let p = self.params;
        let mut r = r0;
        let mut cmd = r.tips;
        let palm = self.palm_contact();
        let Some(hc) = self.contact(hold) else { return (Ending::Unstable, r) };
        // The holding finger squeezes along the line of internal force, from its contact to
        // the palm's (Nakamura's test put that line inside both friction cones).
        let push = if self.mode == Mode::Recovering {
            (palm.point - hc.point).try_normalize(1e-9).unwrap_or(-hc.normal)
        } else {
            -hc.normal
        };
        self.trackers[explore].clear();
        // Settle the holding squeeze along the line to the palm.
        for _ in 0..30 {
            let along = -r.force[hold].dot(&push);
            let held = TipPose {
                centre: cmd[hold].centre + push * ((p.grasp_n - along) / p.tip_stiffness * 0.5).clamp(-0.2, 0.2),
                ..cmd[hold]
            };
            if self.mode == Mode::Thesis || self.reach(hold, &held, false) {
                cmd[hold] = held;
            }
            let f = r.force[explore].norm();
            let n = r.force[explore].try_normalize(1e-9).unwrap_or(Vector2::y());
            let eased = TipPose {
                centre: cmd[explore].centre + n * ((f - p.explore_n) / p.tip_stiffness * 0.5).clamp(-0.2, 0.2),
                ..cmd[explore]
            };
            if self.mode == Mode::Thesis || self.reach(explore, &eased, false) {
                cmd[explore] = eased;
            }
            r = plant.step(cmd);
            *now += p.dt;
        }
        let hold_force = r.force[hold];
        // The orientation plan: where the tip should be after a quarter of the outline.
        let plan_len = (0.5 * PI * self.bound).min(60.0);
        let phi_start = cmd[explore].phi;
        let end_guess = {
            let (pt, a) = self.last[explore].unwrap_or((Point2::origin(), 0.0));
            let k = self.curvature[explore].clamp(0.0, 0.5);
            let surf = LocalSurface { point: pt, normal_angle: a, curvature: k };
            rolled_tip(&surf, plan_len, &self.pose, 0.0, 0.0, self.radius[explore], self.radius[explore]).0
        };
        let phi_goal = self.regions[explore].preferred(&end_guess);
        let turn = wrap(phi_goal - phi_start);
        let mut travelled = 0.0;
        self.progress = 0.0;
        let mut lost = 0;
        // The surface normal under the tip: from the path once it is long enough, before
        // that the contact's last known normal (a force's direction is tilted by friction).
        let mut last_normal = self
            .contact(explore)
            .map(|c| c.normal)
            .or_else(|| r.force[explore].try_normalize(1e-9))
            .unwrap_or(Vector2::x());
        for step in 0..20_000 {
            let f = r.force[explore];
            if let Some(n) = self.trackers[explore].normal() {
                last_normal = self.pose.rotation * n;
            }
            let normal = last_normal;
            let fn_ = f.dot(&normal).max(0.0);
            let tangent = Vector2::new(-normal.y, normal.x);
            let mut next = cmd[explore];
            if fn_ < 0.05 {
                lost += 1;
                if lost > 60 {
                    return (Ending::Lost, r);
                }
                next.centre += -normal * 0.2 + tangent * 0.05;
            } else {
                lost = 0;
                self.record(explore, &r, fn_);
                let k0 = {
                    let k = self.curvature[explore].max(0.0);
                    k / (1.0 + self.radius[explore] * k)
                };
                let bend = nalgebra::Rotation2::new(0.5 * k0 * p.step_mm) * tangent;
                let fmag = f.norm();
                if fmag > 2.0 * p.explore_n {
                    // Guarded: pressed too hard (a bump, a corner met early), back off along
                    // the force without advancing.
                    let dir = f / fmag;
                    next.centre = r.tips[explore].centre
                        + dir * ((fmag - p.explore_n) / p.tip_stiffness).min(0.5)
                        + bend * (0.5 * p.step_mm);
                    travelled += 0.5 * p.step_mm;
                } else {
                    next.centre = r.tips[explore].centre + bend * p.step_mm
                        - normal * ((p.explore_n - fn_) / p.tip_stiffness * 0.4);
                    travelled += p.step_mm;
                }
            }
            next.phi = phi_start + turn * (travelled / plan_len).min(1.0);
            // The holding finger keeps its squeeze along the line to the palm.
            let along = -r.force[hold].dot(&push);
            let held = TipPose {
                centre: cmd[hold].centre + push * ((p.grasp_n - along) / p.tip_stiffness * 0.3).clamp(-0.1, 0.1),
                phi: cmd[hold].phi,
            };
            if self.reach(hold, &held, true) {
                cmd[hold] = TipPose { phi: self.phi_of(hold), ..held };
            }
            let other = cmd[hold].centre;
            if (next.centre - other).norm() < self.radius[0] + self.radius[1] + 4.0 {
                return (Ending::Workspace, r);
            }
            // Far enough round for the next grasps: the right finger on the upper right,
            // the left on the lower left.
            let smooth = self.trackers[explore].normal_over(8.0).map_or(normal, |n| self.pose.rotation * n);
            let a = smooth.y.atan2(smooth.x);
            let placed = if explore == 1 { (END_RIGHT..=PI).contains(&a) } else { (END_LEFT..=0.0).contains(&a) };
            if placed && travelled > 2.0 {
                return (Ending::Workspace, r);
            }
            // The right finger also stops where it will hold the object with the palm in
            // phase 3 with room to spare (Sec. 3.3.1): going on towards the top would leave
            // the left finger, low on the left after phase 3, no grasp with it for phase 1.
            // (The left finger goes as low as it can: phase 1 carries it up again.) The
            // contact's normal is smoothed over the last 8 mm of path, or noise would end
            // the pass early.
            if explore == 1 && travelled > 2.0 {
                if let Some(c) = self.contact(explore) {
                    let here = Contact { point: c.point, normal: smooth };
                    if stability_margin(&here, &self.palm_contact(), p.mu_assumed) > p.placed_margin {
                        return (Ending::Workspace, r);
                    }
                }
            }
            if !self.reach(explore, &next, self.mode == Mode::Recovering) {
                return (Ending::Workspace, r);
            }
            next.phi = self.phi_of(explore);
            cmd[explore] = next;
            self.progress = travelled;
            r = plant.step(cmd);
            plant.watch(self);
            *now += p.dt;
            if step % 40 == 0 && self.traversed() && travelled > 5.0 {
                return (Ending::Done, r);
            }
            // Beyond the thesis: the holding finger's force jumping means the object moved.
            if self.mode == Mode::Recovering && (r.force[hold] - hold_force).norm() > 0.35 * hold_force.norm() + 0.4 {
                self.slips += 1;
                return (Ending::Slip, r);
            }
            if r.force[hold].norm() < 0.05 && lost > 10 {
                return (Ending::Lost, r);
            }
        }
        (Ending::Workspace, r)
    }

    /// Beyond the thesis: after a slip, hold still, trace back over the outline already
    /// measured and lay the fresh touches onto it to find the object again.
    pub fn recover(&mut self, explore: usize, plant: &mut impl Plant, r0: Readings, now: &mut f64) -> Option<Readings> {
        // The last touches before the slip was noticed may already be off.
        let keep = self.touches.len().saturating_sub(20);
        let r = self.retrace(explore, keep, plant, r0, now)?;
        self.recoveries += 1;
        Some(r)
    }

    fn retrace(
        &mut self,
        explore: usize,
        keep: usize,
        plant: &mut impl Plant,
        r0: Readings,
        now: &mut f64,
    ) -> Option<Readings> {
        let p = self.params;
        let model: Vec<Point2<f64>> = self.touches[..keep].iter().map(|t| t.point).collect();
        let mut r = r0;
        let mut cmd = r.tips;
        let mut probe = Vec::new();
        let mut tracker = PathTracker::default();
        // Back clockwise over what was measured, then forward again, touches recorded.
        for k in 0..120 {
            let forward = k >= 60;
            let f = r.force[explore];
            let Some(fdir) = f.try_normalize(1e-9) else { break };
            let n = if forward { tracker.normal().unwrap_or(fdir) } else { fdir };
            let fn_ = f.dot(&n).max(0.0);
            if forward {
                tracker.push(r.tips[explore].centre, fn_);
                if let Some((c, _, _)) = tracker.contact(self.radius[explore], p.tip_stiffness) {
                    probe.push(c);
                }
            }
            let along = if forward { Vector2::new(-n.y, n.x) } else { Vector2::new(n.y, -n.x) };
            let next = TipPose {
                centre: r.tips[explore].centre + along * p.step_mm - n * ((p.explore_n - fn_) / p.tip_stiffness * 0.6),
                phi: cmd[explore].phi,
            };
            if !self.reach(explore, &next, true) {
                break;
            }
            cmd[explore] = TipPose { phi: self.phi_of(explore), ..next };
            r = plant.step(cmd);
            *now += p.dt;
        }
        let fit = relocate(&model, &probe, &self.pose);
        let (pose, rms) = fit?;
        if rms > 1.0 {
            return None;
        }
        self.turned += wrap(pose.rotation.angle() - self.pose.rotation.angle());
        self.pose = pose;
        self.pass += 1;
        self.trackers[explore].clear();
        Some(r)
    }

    pub fn next_pass(&mut self) {
        self.pass += 1;
    }
}
