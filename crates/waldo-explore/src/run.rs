//! One exploration run: the simulated world and sensors as the plant, the procedure's
//! cycle of phases with its transitions, and the report; and the scoring of a report
//! against the simulator's truth (for the benchmark only).

use nalgebra::{Isometry2, Point2};
use waldo_robot::RobotModel;

use crate::estimate::coverage;
use crate::phases::{Ending, Event, Mode, Plant, Procedure};
use crate::ridge::find_ridges;
use crate::sensors::{Readings, Sensors};
use crate::shape::ShapeSpec;
use crate::world::{ContactState, TipPose, World, WorldParams};

/// Most phases a run may take, and most simulated seconds.
pub const MAX_PHASES: usize = 80;
pub const MAX_SECONDS: f64 = 900.0;
/// Most fresh grasps of one run (beyond the thesis).
pub const MAX_REGRASPS: usize = 12;

/// How a run is made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    pub seed: u64,
    pub noise: bool,
    pub mode: Mode,
}

/// One row of `phases.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseRow {
    pub t: f64,
    pub phase: u8,
    pub event: Event,
}

/// What a run found, all in the procedure's own object frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    pub contour: Vec<Point2<f64>>,
    pub ridges: Vec<Point2<f64>>,
    pub rows: Vec<PhaseRow>,
    pub circumnavigated: bool,
    pub dropped: bool,
    pub phases: usize,
    pub skips: usize,
    pub slips: usize,
    pub recoveries: usize,
    pub turned_rad: f64,
    pub seconds: f64,
    /// Slips of a holding contact in the simulation (truth, for scoring).
    pub true_slips: usize,
    /// At each row of `rows`, the procedure's estimate of the object's pose less the true
    /// one: x, y (mm) and orientation (rad) (truth, for scoring and diagnosis).
    pub pose_errors: Vec<[f64; 3]>,
}

/// What the run is doing at a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Closing both fingers on the object (the first grasp, and each fresh grasp).
    Grasp,
    /// One of the three phases of Figure 3-1.
    Phase(u8),
    /// Beyond the thesis: after a slip in the phase, tracing back over the outline.
    Retrace(u8),
    /// Beyond the thesis: letting go before a fresh grasp.
    Release,
    /// The run is over (the last row of `rows` says how).
    Ended,
}

/// One control step of a run as a watcher sees it (`explore_with`): the simulator's
/// truth, for display only, beside what the procedure sensed and estimated.
#[derive(Debug, Clone, Copy)]
pub struct StepView<'a> {
    /// Simulated time (s).
    pub t: f64,
    pub stage: Stage,
    /// The rows of `phases.csv` so far.
    pub rows: &'a [PhaseRow],
    /// The object's true pose (object frame → hand) and true outline (object frame):
    /// truth.
    pub object_pose: Isometry2<f64>,
    pub outline: &'a [Point2<f64>],
    /// The fingertips where they are (truth: the commands plus the control error).
    pub tips: [TipPose; 2],
    pub tip_radius: [f64; 2],
    /// Fingertips 0 and 1, then the palm, in the simulation (truth).
    pub contacts: [ContactState; 3],
    /// What the procedure read at this step.
    pub readings: Readings,
    /// The procedure's estimate of the object's pose, and the outline it has measured so
    /// far in its own object frame.
    pub estimate: Isometry2<f64>,
    pub contour: &'a [Point2<f64>],
}

/// What a watched run keeps for its watcher: the procedure's state as last seen.
struct Watch<'w> {
    on_step: &'w mut dyn FnMut(&StepView),
    stage: Stage,
    rows: Vec<PhaseRow>,
    estimate: Isometry2<f64>,
    contour: Vec<Point2<f64>>,
    dt: f64,
    steps: usize,
    readings: Option<Readings>,
}

struct Sim<'w> {
    world: World,
    sensors: Sensors,
    holding_slips: usize,
    was_sliding: bool,
    watch: Option<Watch<'w>>,
}

impl Plant for Sim<'_> {
    fn step(&mut self, cmd: [TipPose; 2]) -> Readings {
        let actual = self.sensors.actuate(cmd);
        self.world.step(actual);
        let sliding = self.world.contacts[2].sliding && self.world.contacts[2].normal_force > 0.05;
        if sliding && !self.was_sliding {
            self.holding_slips += 1;
        }
        self.was_sliding = sliding;
        let r = self.sensors.read(&self.world);
        if let Some(w) = &mut self.watch {
            w.steps += 1;
            w.readings = Some(r);
            show(w, &self.world);
        }
        r
    }

    fn watch(&mut self, proc: &Procedure) {
        if let Some(w) = &mut self.watch {
            see(w, proc);
        }
    }
}

/// The procedure's estimate and what it has measured, as the watcher will show them.
fn see(w: &mut Watch, proc: &Procedure) {
    w.estimate = proc.pose;
    if proc.touches.len() < w.contour.len() {
        w.contour.clear();
    }
    let known = w.contour.len();
    w.contour.extend(proc.touches[known..].iter().map(|t| t.point));
}

fn show(w: &mut Watch, world: &World) {
    let Some(readings) = w.readings else { return };
    let view = StepView {
        // The first step is taken at t = 0, before the procedure's clock starts.
        t: w.steps.saturating_sub(1) as f64 * w.dt,
        stage: w.stage,
        rows: &w.rows,
        object_pose: world.pose,
        outline: &world.outline.points,
        tips: world.tips,
        tip_radius: world.tip_radius,
        contacts: world.contacts,
        readings,
        estimate: w.estimate,
        contour: &w.contour,
    };
    (w.on_step)(&view);
}

impl Sim<'_> {
    /// Tell the watcher (if any) what the run does next and where the procedure stands.
    fn enter(&mut self, stage: Stage, proc: &Procedure, rows: &[PhaseRow]) {
        if let Some(w) = &mut self.watch {
            w.stage = stage;
            w.rows.clear();
            w.rows.extend_from_slice(rows);
            see(w, proc);
        }
    }
}

/// Explore the object with the robot.
pub fn explore(spec: &ShapeSpec, robot: &RobotModel, opts: RunOptions) -> Report {
    run(spec, robot, opts, None)
}

/// Explore the object with the robot, showing `on_step` every control step (a live view
/// or a trace). The run is the same as [`explore`]'s: the watcher only reads.
pub fn explore_with(
    spec: &ShapeSpec,
    robot: &RobotModel,
    opts: RunOptions,
    on_step: &mut impl FnMut(&StepView),
) -> Report {
    run(spec, robot, opts, Some(on_step))
}

fn run(spec: &ShapeSpec, robot: &RobotModel, opts: RunOptions, on_step: Option<&mut dyn FnMut(&StepView)>) -> Report {
    let outline = spec.outline();
    let bound = outline.bounding_radius();
    let radius = [robot.fingers[0].tip_radius, robot.fingers[1].tip_radius];
    // Until the procedure says where its fingers stand open.
    let far = |i: usize| TipPose {
        centre: robot.fingers[i].tip(&robot.fingers[i].mid_range()).0,
        phi: robot.fingers[i].tip(&robot.fingers[i].mid_range()).1,
    };
    // The palm of the description (the caller has checked that there is one).
    let mut params = WorldParams::default();
    if let Some(palm) = robot.palm {
        params.palm_y = 0.5 * (palm.from.y + palm.to.y);
        params.palm_x = [palm.from.x.min(palm.to.x), palm.from.x.max(palm.to.x)];
    }
    let world = World::new(outline, spec.friction, spec.mass_g, params, [far(0), far(1)], radius);
    let palm_y = world.params.palm_y;
    let origin = Point2::from(world.pose.translation.vector);
    // Told: the initial position and a bounding radius (rounded up, "approximately known").
    let told = (bound * 1.05).ceil();
    let mut proc = Procedure::new(opts.mode, robot.clone(), origin, told, palm_y);
    let watch = on_step.map(|on_step| Watch {
        on_step,
        stage: Stage::Grasp,
        rows: Vec::new(),
        estimate: proc.pose,
        contour: Vec::new(),
        dt: proc.params.dt,
        steps: 0,
        readings: None,
    });
    let mut sim =
        Sim { world, sensors: Sensors::new(opts.seed, opts.noise), holding_slips: 0, was_sliding: false, watch };
    let mut now = 0.0;
    // Phase 1 starts at t = 0; every later row is a transition and the start of the phase
    // it names (the contract's events have none for the first start).
    let mut rows = Vec::new();
    let mut skips = 0;
    let mut dropped = false;
    let mut errors = Vec::new();
    // The fingers stand open where the first grasp starts, clear of the object.
    let open = proc.open_pose();
    sim.world.tips = open;
    sim.step(open);
    if let Some(mut r) = proc.approach(&mut sim, &mut now) {
        let mut phase: u8 = 1;
        let mut idle = 0;
        let mut regrasps = 0;
        for _ in 0..MAX_PHASES {
            note(&mut errors, &rows, &proc, &sim);
            sim.enter(Stage::Phase(phase), &proc, &rows);
            let (ending, next) = match phase {
                1 => proc.phase1(&mut sim, r, &mut now),
                2 => proc.explore(0, 1, &mut sim, r, &mut now),
                _ => proc.explore(1, 0, &mut sim, r, &mut now),
            };
            r = next;
            proc.next_pass();
            if ending == Ending::Done || proc.traversed() {
                rows.push(PhaseRow { t: now, phase, event: Event::Done });
                break;
            }
            if ending == Ending::Lost || sim.world.fallen {
                rows.push(PhaseRow { t: now, phase, event: Event::Dropped });
                dropped = true;
                break;
            }
            let mut regrasp = false;
            if ending == Ending::Slip {
                rows.push(PhaseRow { t: now, phase, event: Event::Slip });
                note(&mut errors, &rows, &proc, &sim);
                let explorer = if phase == 2 { 1 } else { 0 };
                sim.enter(Stage::Retrace(phase), &proc, &rows);
                // Found again by tracing back over the outline: the pass goes on.
                if let Some(next) = proc.recover(explorer, &mut sim, r, &mut now) {
                    r = next;
                    rows.push(PhaseRow { t: now, phase, event: Event::Recovered });
                    continue;
                }
                // Otherwise the pass ends and the next phase's grasp is taken afresh.
                regrasp = true;
            }
            // A phase that got nowhere (under 0.5° turned or 1 mm travelled), three times
            // running: no stable grasp is to be had.
            let moved = if phase == 1 { proc.progress > 0.5f64.to_radians() } else { proc.progress > 1.0 };
            idle = if moved { 0 } else { idle + 1 };
            if now > MAX_SECONDS {
                rows.push(PhaseRow { t: now, phase, event: Event::Unstable });
                break;
            }
            let cause =
                if matches!(ending, Ending::Unstable | Ending::Slip) { Event::Unstable } else { Event::Workspace };
            // The cycle 1 → 2 → 3 → 1; a next phase without a stable grasp is skipped.
            let nominal = phase % 3 + 1;
            let after = nominal % 3 + 1;
            let margin = proc.params.next_margin;
            if idle < 3 && proc.grasp_margin(nominal) > margin {
                phase = nominal;
                if regrasp {
                    proc.recoveries += 1;
                    rows.push(PhaseRow { t: now, phase, event: Event::Recovered });
                } else {
                    rows.push(PhaseRow { t: now, phase, event: cause });
                }
            } else if idle < 3 && after != phase && proc.grasp_margin(after) > margin {
                phase = after;
                skips += 1;
                rows.push(PhaseRow { t: now, phase, event: Event::Skip });
            } else if opts.mode == Mode::Recovering && regrasps < MAX_REGRASPS {
                // Beyond the thesis: no stable grasp where the fingers stand; let go, and
                // grasp the object afresh from either side for a phase 1.
                regrasps += 1;
                sim.enter(Stage::Release, &proc, &rows);
                proc.release(&mut sim, r, &mut now);
                sim.enter(Stage::Grasp, &proc, &rows);
                match proc.approach(&mut sim, &mut now) {
                    Some(next) => {
                        r = next;
                        proc.relocate_on_grasp(&r);
                        phase = 1;
                        idle = 0;
                        proc.recoveries += 1;
                        rows.push(PhaseRow { t: now, phase, event: Event::Recovered });
                    }
                    None => {
                        rows.push(PhaseRow { t: now, phase, event: Event::Unstable });
                        break;
                    }
                }
            } else {
                rows.push(PhaseRow { t: now, phase, event: Event::Unstable });
                break;
            }
        }
    } else {
        rows.push(PhaseRow { t: now, phase: 1, event: Event::Unstable });
    }
    note(&mut errors, &rows, &proc, &sim);
    sim.enter(Stage::Ended, &proc, &rows);
    if let Some(w) = &mut sim.watch {
        // The last step once more, with the procedure's final state.
        show(w, &sim.world);
    }
    let contour: Vec<Point2<f64>> = proc.touches.iter().map(|t| t.point).collect();
    let ridges = find_ridges(&proc.touches);
    let circumnavigated = coverage(&contour, 0.05).0;
    let phases =
        1 + rows.iter().filter(|r| matches!(r.event, Event::Workspace | Event::Unstable | Event::Skip)).count();
    Report {
        contour,
        ridges,
        phases,
        rows,
        circumnavigated,
        dropped,
        skips,
        slips: proc.slips,
        recoveries: proc.recoveries,
        turned_rad: proc.turned,
        seconds: now,
        true_slips: sim.holding_slips,
        pose_errors: errors,
    }
}

/// The pose error (estimate less truth) for every row not yet given one.
fn note(errors: &mut Vec<[f64; 3]>, rows: &[PhaseRow], proc: &Procedure, sim: &Sim) {
    let (e, t) = (&proc.pose, &sim.world.pose);
    let d = e.translation.vector - t.translation.vector;
    let a = waldo_robot::wrap(e.rotation.angle() - t.rotation.angle());
    while errors.len() < rows.len() {
        errors.push([d.x, d.y, a]);
    }
}

/// A report scored against the truth: outline RMS (mm) of the measured points from the
/// true outline in the object frame, ridges found within `ridge_mm` of a true crest and
/// reported ridges near none.
pub fn score(spec: &ShapeSpec, report: &Report, ridge_mm: f64) -> (f64, usize, usize) {
    let outline = spec.outline();
    let rms = if report.contour.is_empty() {
        f64::NAN
    } else {
        (report.contour.iter().map(|p| outline.nearest(p).distance.powi(2)).sum::<f64>() / report.contour.len() as f64)
            .sqrt()
    };
    let truth = spec.ridge_points();
    let found = truth.iter().filter(|t| report.ridges.iter().any(|r| (r - *t).norm() < ridge_mm)).count();
    let false_ = report.ridges.iter().filter(|r| truth.iter().all(|t| (*r - t).norm() >= ridge_mm)).count();
    (rms, found, false_)
}

/// The share of the true outline the measured points cover, in the procedure's own object
/// frame (truth, for scoring): the outline sampled every millimetre, a sample covered when
/// a measured point lies within `within_mm` of it. Unlike `circumnavigated`, an outline
/// closed only in a drifted frame does not count.
pub fn true_coverage(spec: &ShapeSpec, report: &Report, within_mm: f64) -> f64 {
    let outline = spec.outline();
    let n = outline.length.ceil().max(1.0) as usize;
    let covered = (0..n)
        .filter(|k| {
            let (p, _) = outline.at_arc(*k as f64 * outline.length / n as f64);
            report.contour.iter().any(|q| (q - p).norm() < within_mm)
        })
        .count();
    covered as f64 / n as f64
}
