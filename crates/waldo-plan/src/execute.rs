//! Simulated execution of a robot program: the robot's fingertips drive a quasi-static
//! object, and the object motion that results is compared with the demonstration.
//!
//! The object model is quasi-static, as the tracker's (Sec. 6.3), in the robot's plane:
//! each fingertip that presses into the object pushes it with a virtual spring along the
//! contact normal (springs only push), the normal forces balance, and fingers that do
//! not slide roll on the object (R·Δβ_obj + r·Δα_tip = 0) with friction carrying the
//! tangential force. Two pinching fingers alone leave the object's sideways position
//! undetermined by the springs (the "watermelon seed" direction of Sec. 6.3.1); the
//! rolling contacts fix it. A finger that stops pressing has let go, the object is
//! dropped, and the run stops there and says when (Sec. 7.2.1: the robot should notice a
//! drop and call the human). Where the two rolling contacts cannot agree on the
//! rotation, a finger slips; the slip is reported.

use nalgebra::{Point2, Vector2};
use waldo_robot::{wrap, RobotModel};

use crate::planner::Pose2;
use crate::program::Program;

/// The outcome of running a program.
#[derive(Debug, Clone)]
pub struct Execution {
    /// The object's pose per sample (up to a drop).
    pub poses: Vec<Pose2>,
    /// Time of the drop, if the grasp was lost.
    pub dropped_at: Option<f64>,
    /// Largest disagreement of the two rolling contacts about the rotation (rad).
    pub max_slip_rad: f64,
}

/// Compare an executed motion with the demonstrated one (in the robot plane).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reproduction {
    pub rms_mm: f64,
    pub rms_rad: f64,
    pub max_mm: f64,
    pub max_rad: f64,
}

/// RMS and worst position and rotation error of `got` against `want`, frame by frame
/// over the frames both have.
pub fn compare(got: &[Pose2], want: &[Pose2]) -> Reproduction {
    let n = got.len().min(want.len());
    let mut r = Reproduction::default();
    if n == 0 {
        return r;
    }
    for (a, b) in got.iter().zip(want) {
        let d = ((a.x - b.x).powi(2) + (a.y - b.y).powi(2)).sqrt();
        let t = wrap(a.theta - b.theta).abs();
        r.rms_mm += d * d;
        r.rms_rad += t * t;
        r.max_mm = r.max_mm.max(d);
        r.max_rad = r.max_rad.max(t);
    }
    r.rms_mm = (r.rms_mm / n as f64).sqrt();
    r.rms_rad = (r.rms_rad / n as f64).sqrt();
    r
}

/// Run `program` on `robot` holding a round object of `radius` that starts at `start`.
pub fn execute(program: &Program, robot: &RobotModel, radius: f64, start: Pose2) -> Execution {
    let fingers = &robot.fingers;
    let mut c = Point2::new(start.x, start.y);
    let mut theta = start.theta;
    let mut poses = Vec::with_capacity(program.samples.len());
    let mut beta_obj0 = [0.0; 2];
    let mut alpha0 = [0.0; 2];
    let mut max_slip = 0.0_f64;
    let mut dropped_at = None;
    for (i, s) in program.samples.iter().enumerate() {
        // Commanded fingertips and their last-link directions (forward kinematics).
        let mut tips = [Point2::origin(); 2];
        let mut phis = [0.0; 2];
        let mut off = 0;
        for (k, f) in fingers.iter().take(2).enumerate() {
            let (p, phi) = f.tip(&s.q[off..off + f.dof()]);
            tips[k] = p;
            phis[k] = phi;
            off += f.dof();
        }
        // The object's pose: each finger presses along its contact normal with the same
        // force (the springs' normal balance, s_left = s_right), and each rolls without
        // slipping, which ties the object's rotation to that finger's motion; friction
        // carries the tangential part. Unknown: the centre c; two equations:
        //   θ_left(c) = θ_right(c),   |c − p_left| − r_left = |c − p_right| − r_right.
        let reach = |k: usize| radius + fingers[k].tip_radius;
        let theta_of = |c: Point2<f64>, k: usize, b0: &[f64; 2], a0: &[f64; 2]| -> f64 {
            let d = tips[k] - c;
            let beta = d.y.atan2(d.x);
            let alpha = wrap(beta + std::f64::consts::PI - phis[k]);
            // R (β − θ − β_obj0) + r (α − α0) = 0  ⇒  θ
            beta - b0[k] + fingers[k].tip_radius / radius * wrap(alpha - a0[k])
        };
        if i == 0 {
            for k in 0..2 {
                let d = tips[k] - c;
                let beta = d.y.atan2(d.x);
                beta_obj0[k] = wrap(beta - theta);
                alpha0[k] = wrap(beta + std::f64::consts::PI - phis[k]);
            }
        }
        let resid = |c: Point2<f64>| -> Vector2<f64> {
            Vector2::new(
                wrap(theta_of(c, 0, &beta_obj0, &alpha0) - theta_of(c, 1, &beta_obj0, &alpha0)) * radius,
                ((c - tips[0]).norm() - reach(0)) - ((c - tips[1]).norm() - reach(1)),
            )
        };
        for _ in 0..30 {
            let r = resid(c);
            if r.norm() < 1e-11 {
                break;
            }
            let h = 1e-6;
            let jx = (resid(c + Vector2::new(h, 0.0)) - resid(c - Vector2::new(h, 0.0))) / (2.0 * h);
            let jy = (resid(c + Vector2::new(0.0, h)) - resid(c - Vector2::new(0.0, h))) / (2.0 * h);
            let j = nalgebra::Matrix2::from_columns(&[jx, jy]);
            let Some(step) = j.try_inverse().map(|inv| inv * r) else { break };
            let n = step.norm();
            c -= if n > 5.0 { step * (5.0 / n) } else { step };
        }
        let slip = resid(c)[0].abs() / radius;
        max_slip = max_slip.max(slip);
        let depth = [reach(0) - (c - tips[0]).norm(), reach(1) - (c - tips[1]).norm()];
        if depth.iter().any(|d| *d <= 0.0) || !c.coords.iter().all(|v| v.is_finite()) {
            dropped_at = Some(s.t);
            break;
        }
        let th = theta_of(c, 0, &beta_obj0, &alpha0);
        if i > 0 {
            // Keep θ continuous across the ±π seam.
            theta += wrap(th - theta);
        }
        poses.push(Pose2 { x: c.x, y: c.y, theta });
    }
    Execution { poses, dropped_at, max_slip_rad: max_slip }
}
