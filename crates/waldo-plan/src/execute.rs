//! Simulated execution of a robot program: the robot's fingertips drive the tracker's
//! own quasi-static object model (`waldo_track`, Sec. 6.3), and the object motion that
//! results is compared with the demonstration.
//!
//! The robot's plane is the x–y plane of the base frame (z = 0); its fingertips are the
//! tracker's commanded tips (digit 0 ← robot finger 0, digit 1 ← robot finger 1, the
//! other digits never touch), placed by the program's joints through forward
//! kinematics, so the squeeze the program commands presses them into the object. Every
//! stage of the tracker then runs unchanged: the pose solve of zero net spring force and
//! moment (A, Eq. 6-1, 6-2; springs only push, two contacts do not turn the object about
//! their line), contact release (B), sliding out of the friction cone (C, Eq. 6-3, 6-4)
//! and rolling (E, Eq. 6-5..6-14), with the fingertip frames from the robot's own
//! inverse kinematics ([`RobotTipFrames`]) in place of the human finger IK. The planner
//! computes its joints with a planar rolling model of its own; this run checks it against
//! the independent three-dimensional model.
//!
//! A finger that stops pressing has let go: the object is dropped, and the run stops
//! there and says when (Sec. 7.2.1: the robot should notice a drop and call the human).
//! Slides are counted and the first one's time reported.

use std::sync::Arc;

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use waldo_robot::{wrap, RobotFinger, RobotModel};
use waldo_scene::{Scene, Shape, Sphere, TrajectoryErrors};
use waldo_track::{step_commanded, TipFrames, TrackModel, TrackOptions, TrackState};

use crate::planner::Pose2;
use crate::program::Program;

/// The outcome of running a program.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Execution {
    /// The object's pose in the robot's plane per sample (up to a drop); in a file,
    /// `[x, y, θ]` (mm, rad).
    pub poses: Vec<Pose2>,
    /// Time of the drop, if the grasp was lost.
    pub dropped_at: Option<f64>,
    /// Steps in which a fingertip slid on the object, and the first one's time.
    pub slides: u64,
    pub first_slide_t: Option<f64>,
    /// Largest distance of the object's centre from the robot's plane (mm) and largest
    /// tilt of its plane normal (rad): zero for a planar hand, up to rounding.
    pub max_out_of_plane_mm: f64,
    pub max_tilt_rad: f64,
    /// Largest fingertip force over the run (N), to hold against the robot's sensor range.
    pub max_force_n: f64,
}

/// The errors of an executed motion against a planned or demonstrated one, in the robot's
/// plane, frame by frame over the frames both have: [`waldo_scene::compare`] of the
/// poses as rotations about the plane's normal (`rms_all_mm`, `rms_rad`, `max_mm`,
/// `max_rad` are the planar figures).
pub fn planar_errors(got: &[Pose2], want: &[Pose2]) -> TrajectoryErrors {
    let poses = |p: &[Pose2]| p.iter().map(Pose2::isometry).collect::<Vec<_>>();
    waldo_scene::compare(&poses(got), &poses(want))
}

/// The physical figures of a simulated run that the program does not carry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExecuteOptions {
    /// μ between the robot's fingertips and the object (rubber pads: 1).
    pub friction: f64,
    /// The fingertips' impedance k (N/mm): a squeeze of s mm presses with k·s N.
    pub stiffness: f64,
}

impl Default for ExecuteOptions {
    fn default() -> Self {
        ExecuteOptions { friction: 1.0, stiffness: 0.5 }
    }
}

/// Why a program cannot be run.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ExecuteError {
    #[error("robot {robot}: the simulated run needs two fingers of two joints each and equal fingertip radii ({why})")]
    Robot { robot: String, why: String },
    #[error("the object's radius {0} mm is not a positive number")]
    Radius(f64),
    #[error("sample {sample} (t = {t} s): {source}")]
    Step {
        sample: usize,
        t: f64,
        #[source]
        source: waldo_track::TrackError,
    },
}

/// The fingertip frames of a planar robot hand for the tracker's rolling step: the
/// finger is rigid and stands where its joints put it, the pad taking up the squeeze,
/// so a digit's fingertip frame is that of its commanded tip, by the finger's two-link
/// IK (the elbow branch nearest the middle of the joint ranges, the one the ranges
/// allow); the frame turns with the last link about the plane normal z.
pub struct RobotTipFrames {
    fingers: [RobotFinger; 2],
    mid: [[f64; 2]; 2],
}

impl RobotTipFrames {
    pub fn new(robot: &RobotModel) -> Result<Self, ExecuteError> {
        let bad = |why: String| ExecuteError::Robot { robot: robot.name.clone(), why };
        if robot.fingers.len() != 2 {
            return Err(bad(format!("it has {} fingers", robot.fingers.len())));
        }
        if let Some(f) = robot.fingers.iter().find(|f| f.dof() != 2) {
            return Err(bad(format!("finger {} has {} joints", f.name, f.dof())));
        }
        let (r0, r1) = (robot.fingers[0].tip_radius, robot.fingers[1].tip_radius);
        if (r0 - r1).abs() > 1e-12 {
            return Err(bad(format!("fingertip radii {r0} and {r1} mm")));
        }
        let mid = |f: &RobotFinger| {
            let m = f.mid_range();
            [m[0], m[1]]
        };
        Ok(RobotTipFrames {
            mid: [mid(&robot.fingers[0]), mid(&robot.fingers[1])],
            fingers: [robot.fingers[0].clone(), robot.fingers[1].clone()],
        })
    }
}

impl TipFrames for RobotTipFrames {
    fn tip_rotation(&self, digit: usize, _tip: &Point3<f64>, commanded: &Point3<f64>) -> Option<Matrix3<f64>> {
        let f = self.fingers.get(digit)?;
        // The finger stands where its joints put it (the pad takes up the squeeze).
        let (q, excess) = f.ik_unlimited(nalgebra::Point2::new(commanded.x, commanded.y), &self.mid[digit])?;
        if excess > 1e-6 {
            return None;
        }
        let phi = f.base_angle + q[0] + q[1];
        Some(*UnitQuaternion::from_axis_angle(&Vector3::z_axis(), phi).to_rotation_matrix().matrix())
    }
}

fn planar(pose: &Isometry3<f64>) -> Pose2 {
    let r = pose.rotation.to_rotation_matrix();
    let m = r.matrix();
    Pose2 { x: pose.translation.x, y: pose.translation.y, theta: m[(1, 0)].atan2(m[(0, 0)]) }
}

/// Run `program` on `robot` holding a round object of `radius` that starts at `start`.
pub fn execute(program: &Program, robot: &RobotModel, radius: f64, start: Pose2) -> Result<Execution, ExecuteError> {
    execute_with(program, robot, radius, start, &ExecuteOptions::default())
}

/// [`execute`] with the physical figures given.
pub fn execute_with(
    program: &Program,
    robot: &RobotModel,
    radius: f64,
    start: Pose2,
    opts: &ExecuteOptions,
) -> Result<Execution, ExecuteError> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(ExecuteError::Radius(radius));
    }
    let frames = RobotTipFrames::new(robot)?;
    let scene = Scene {
        object: Shape::Sphere(Sphere { radius }),
        pose: Isometry3::from_parts(
            Translation3::new(start.x, start.y, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), start.theta),
        ),
        fingertip_radius: robot.fingers[0].tip_radius,
        friction: opts.friction,
        stiffness: opts.stiffness,
        contacts: Some([true, true, false, false, false]),
    };
    // The robot's fingertips are where its joints put them: no glove filter, and no
    // first-record offsets to remove (those are a calibrated human hand's).
    let options = TrackOptions {
        fingers: [true, true, false, false, false],
        compensate_offsets: false,
        ..TrackOptions::default()
    };
    let model = TrackModel::with_tip_frames(scene, options, Arc::new(frames));
    let mut state = TrackState::new(&model);
    // The digits that take no part stay far from the object.
    let mut tips = [Point3::new(0.0, 0.0, -1e4); 5];
    let mut run = Execution {
        poses: Vec::with_capacity(program.samples.len()),
        dropped_at: None,
        slides: 0,
        first_slide_t: None,
        max_out_of_plane_mm: 0.0,
        max_tilt_rad: 0.0,
        max_force_n: 0.0,
    };
    let mut theta = start.theta;
    for (i, s) in program.samples.iter().enumerate() {
        let mut off = 0;
        for (k, f) in robot.fingers.iter().enumerate() {
            let (p, _) = f.tip(&s.q[off..off + f.dof()]);
            tips[k] = Point3::new(p.x, p.y, 0.0);
            off += f.dof();
        }
        step_commanded(&model, &mut state, &tips).map_err(|source| ExecuteError::Step { sample: i, t: s.t, source })?;
        let rec = state.record();
        if !(rec.pushing[0] && rec.pushing[1]) {
            run.dropped_at = Some(s.t);
            break;
        }
        if rec.slid[0] || rec.slid[1] {
            run.slides += 1;
            run.first_slide_t.get_or_insert(s.t);
        }
        run.max_out_of_plane_mm = run.max_out_of_plane_mm.max(rec.pose.translation.z.abs());
        run.max_tilt_rad = run.max_tilt_rad.max((rec.pose.rotation * Vector3::z()).angle(&Vector3::z()));
        run.max_force_n = run.max_force_n.max(rec.forces[0].norm()).max(rec.forces[1].norm());
        let p = planar(&rec.pose);
        // Keep θ continuous across the ±π seam.
        theta += wrap(p.theta - theta);
        run.poses.push(Pose2 { theta, ..p });
    }
    Ok(run)
}
