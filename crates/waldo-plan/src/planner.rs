//! The first planner: a demonstrated object motion → a program for a planar
//! two-fingered robot hand (thesis Sec. 7.2).
//!
//! 1. **Grasp mapping** (the virtual finger of Sec. 7.2.2): the thumb becomes the robot's
//!    first finger; the opposing human fingers, whatever their number, act as one
//!    virtual finger, the robot's second. The robot holds the object across the line of
//!    its two fingers, as the human held it across the grasp axis.
//! 2. **Into the robot's plane**: the demonstration's dominant rotation axis is the
//!    plane normal n (for the Sec. 6.4.2 demonstration, the palm normal y); the grasp
//!    axis projected on the plane is the robot's x. Translation along n and rotation
//!    about other axes cannot be done by a planar hand: they are dropped and reported.
//! 3. **Into the workspace**: the object's start is placed where the whole motion keeps
//!    both fingers farthest inside their joint ranges (a grid search).
//! 4. **Rolling fingertips**: with two joints a finger's tip orientation follows its
//!    position, so, as for the human fingers of Sec. 6.3.4, pure rolling fixes the contact:
//!    in the plane it is holonomic, R·Δβ_obj + r·Δα_tip = 0 (arc on the object equals arc
//!    on the fingertip, opposite senses), solved per pose. A three-joint finger instead
//!    keeps its contact fixed on object and fingertip (orientation turning with the object).
//! 5. **The best alternative** (Sec. 7.2.1's coffee-cup question): where the demonstrated
//!    pose needs joints outside their ranges, the planner takes the feasible pose nearest
//!    it under per-axis priority weights (x, y in mm; rotation as arc length at the
//!    object's surface, R·Δθ), and reports where and by how much it deviates.

use nalgebra::{Isometry3, Matrix3, Point2, SymmetricEigen, UnitQuaternion, Vector2, Vector3};
use waldo_robot::{wrap, RobotFinger, RobotModel};

use crate::program::{Event, EventKind, Program, Sample, PROGRAM_FORMAT};

/// What the planner needs of a demonstration.
#[derive(Debug, Clone)]
pub struct Demonstration {
    /// Time of each frame (s), increasing.
    pub t: Vec<f64>,
    /// The object's pose per frame, in the hand's base frame.
    pub poses: Vec<Isometry3<f64>>,
    /// Which human digits touch the object per frame (thumb, index, middle, ring, pinky).
    pub contacts: Vec<[bool; 5]>,
    /// The object's radius in the plane of the robot (a sphere's, or a cylinder's whose
    /// axis is the plane normal).
    pub radius: f64,
    /// At the start: from the thumb's contact toward the opposing fingers' resultant.
    pub grasp_axis: Vector3<f64>,
}

impl Demonstration {
    /// A demonstration from a tracked (or true) object trajectory, its scene, and the
    /// fingertip points at the first frame (the commanded hand's, thumb first), from
    /// which the grasp axis is taken: thumb toward the mean of the other digits in
    /// contact. The object must be round in the plane it turns in: a sphere, or a
    /// cylinder turning about its axis.
    pub fn from_trajectory(
        traj: &waldo_scene::Trajectory,
        scene: &waldo_scene::Scene,
        first_tips: &[nalgebra::Point3<f64>; 5],
    ) -> Result<Self, PlanError> {
        use waldo_scene::Shape;
        let radius = match &scene.object {
            Shape::Sphere(s) => s.radius,
            Shape::Cylinder(c) => c.radius,
            other => return Err(PlanError::Shape(other.name().into())),
        };
        if traj.rows.is_empty() {
            return Err(PlanError::Empty);
        }
        // A program's samples follow each other in time: so must the demonstration's.
        if let Some(k) = (1..traj.rows.len()).find(|&k| !(traj.rows[k].t > traj.rows[k - 1].t)) {
            return Err(PlanError::Time { row: k + 1, t: traj.rows[k].t, previous: traj.rows[k - 1].t });
        }
        let c0 = traj.rows[0].contacts;
        let others: Vec<_> = (1..5).filter(|k| c0[*k]).map(|k| first_tips[k].coords).collect();
        if !c0[0] || others.is_empty() {
            return Err(PlanError::NoGrasp);
        }
        let mean = others.iter().sum::<Vector3<f64>>() / others.len() as f64;
        Ok(Demonstration {
            t: traj.rows.iter().map(|r| r.t).collect(),
            poses: traj.rows.iter().map(|r| r.pose).collect(),
            contacts: traj.rows.iter().map(|r| r.contacts).collect(),
            radius,
            grasp_axis: mean - first_tips[0].coords,
        })
    }
}

/// Per-axis priority weights of the alternative trajectory (Sec. 7.2.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Priority {
    pub x: f64,
    pub y: f64,
    /// Weight of the rotation, measured as arc length at the object's surface.
    pub rot: f64,
}

impl Default for Priority {
    fn default() -> Self {
        Priority { x: 1.0, y: 1.0, rot: 1.0 }
    }
}

/// Planner options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanOptions {
    pub priority: Priority,
    /// Commanded penetration of each fingertip into the object (mm): the grip.
    pub squeeze_mm: f64,
    /// Where to put the object's start in the robot plane; `None`: searched.
    pub start: Option<Point2<f64>>,
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions { priority: Priority::default(), squeeze_mm: 2.0, start: None }
    }
}

/// An object pose in the robot's plane; in a file, `[x, y, θ]`.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(from = "[f64; 3]", into = "[f64; 3]")]
pub struct Pose2 {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

impl From<[f64; 3]> for Pose2 {
    fn from([x, y, theta]: [f64; 3]) -> Self {
        Pose2 { x, y, theta }
    }
}

impl From<Pose2> for [f64; 3] {
    fn from(p: Pose2) -> Self {
        [p.x, p.y, p.theta]
    }
}

impl Pose2 {
    /// The pose in the base frame: at (x, y, 0), turned by θ about the plane's normal z.
    pub fn isometry(&self) -> Isometry3<f64> {
        Isometry3::new(Vector3::new(self.x, self.y, 0.0), Vector3::z() * self.theta)
    }
}

/// How the demonstration was brought into the robot's plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneMapping {
    /// The plane normal (base frame).
    pub normal: Vector3<f64>,
    /// The robot's x (from its first finger toward its second) in the base frame.
    pub e1: Vector3<f64>,
    /// The robot's y in the base frame.
    pub e2: Vector3<f64>,
    /// The object's start in the robot plane.
    pub start: Point2<f64>,
    /// RMS of the dropped translation along the normal (mm).
    pub out_of_plane_rms_mm: f64,
    /// RMS of the dropped rotation about in-plane axes (rad).
    pub off_axis_rotation_rms_rad: f64,
}

/// Where and by how much the planned motion leaves the demonstrated one.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Deviation {
    pub rms_x_mm: f64,
    pub rms_y_mm: f64,
    pub rms_rot_rad: f64,
    pub max_x_mm: f64,
    pub max_y_mm: f64,
    pub max_rot_rad: f64,
    /// Frames where the demonstration could not be followed exactly.
    pub frames_deviating: usize,
    /// Time of the first such frame.
    pub first_deviation_t: Option<f64>,
}

/// A plan: the program and everything that explains it.
#[derive(Debug, Clone)]
pub struct Plan {
    pub program: Program,
    pub mapping: PlaneMapping,
    /// The demonstrated motion in the robot plane.
    pub demo: Vec<Pose2>,
    /// The motion the program asks of the object.
    pub planned: Vec<Pose2>,
    /// Contact angle on the object (world, rad) of each robot finger per frame.
    pub contact_angles: Vec<[f64; 2]>,
    pub deviation: Deviation,
}

/// Why no plan was made.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum PlanError {
    #[error("the planner needs a robot with two fingers, `{0}` has {1}")]
    FingerCount(String, usize),
    #[error("the demonstration is empty or its columns disagree in length")]
    Empty,
    #[error("trajectory row {row}: time {t} s does not follow {previous} s (a demonstration's times must increase)")]
    Time { row: usize, t: f64, previous: f64 },
    #[error("the demonstration has a non-finite value at frame {0}")]
    NotFinite(usize),
    #[error("the thumb and an opposing finger must hold the object in the first frame")]
    NoGrasp,
    #[error("the object cannot be grasped anywhere in the robot's workspace: {0}")]
    NoPlacement(String),
    #[error("the object radius must be positive, got {0}")]
    Radius(f64),
    #[error("the demonstration's motion has no principal plane (the eigen solver did not converge)")]
    Degenerate,
    #[error("the first planner handles round objects (a sphere, or a cylinder turning about its axis), not {0}")]
    Shape(String),
}

/// One robot finger's rolling contact.
#[derive(Debug, Clone, Copy)]
struct ContactState {
    /// Contact angle on the object, in the object frame, at the start.
    beta_obj0: f64,
    /// Contact angle on the fingertip relative to the last link, at the start.
    alpha0: f64,
    /// Current world contact angle.
    beta: f64,
}

struct Hand<'a> {
    fingers: [&'a RobotFinger; 2],
    radius: f64,
    squeeze: f64,
}

#[inline]
fn u(a: f64) -> Vector2<f64> {
    Vector2::new(a.cos(), a.sin())
}

impl Hand<'_> {
    /// Fingertip centre for a contact at world angle `beta` on the object at `c`.
    fn tip_centre(&self, k: usize, c: Point2<f64>, beta: f64, squeeze: f64) -> Point2<f64> {
        c + u(beta) * (self.radius + self.fingers[k].tip_radius - squeeze)
    }

    /// The joints of finger k with its tip at p (continuing `prev`), ignoring the ranges,
    /// and how infeasible that is: joint range excess (rad) plus reach excess, one
    /// radian per link length of distance beyond the annulus the links sweep.
    fn pose_of(&self, k: usize, p: Point2<f64>, prev: &[f64]) -> Option<([f64; 3], usize, f64)> {
        let f = self.fingers[k];
        let (q, reach_excess) = f.ik_unlimited(p, prev)?;
        let excess = f.limit_excess(&q) + reach_excess / f.links[0];
        Some(([q[0], q[1], 0.0], 2, excess))
    }

    /// Solve the planar rolling constraint (module docs, step 4) of a two-joint finger
    /// for the contact angle, from the previous one. Returns (beta, joints of the
    /// commanded tip, limit excess).
    fn roll(&self, k: usize, pose: Pose2, st: &ContactState, prev_q: &[f64]) -> Option<(f64, [f64; 3], [f64; 6])> {
        let f = self.fingers[k];
        let c = Point2::new(pose.x, pose.y);
        let r_obj = self.radius;
        let r_tip = f.tip_radius;
        // The finger stands where it is commanded (the pad takes up the squeeze), so its
        // orientation is that of the commanded tip's joints: the same model the
        // execution replays.
        let g = |beta: f64| -> Option<f64> {
            let p = self.tip_centre(k, c, beta, self.squeeze);
            let (q, n, _) = self.pose_of(k, p, prev_q)?;
            let phi = f.base_angle + q[..n].iter().sum::<f64>();
            let alpha = wrap(beta + std::f64::consts::PI - phi);
            Some(r_obj * wrap(beta - pose.theta - st.beta_obj0) + r_tip * wrap(alpha - st.alpha0))
        };
        let mut beta = st.beta;
        let h = 1e-7;
        for _ in 0..30 {
            let gb = g(beta)?;
            if gb.abs() < 1e-10 {
                break;
            }
            let d = (g(beta + h)? - g(beta - h)?) / (2.0 * h);
            if d.abs() < 1e-12 {
                return None;
            }
            let step = (gb / d).clamp(-0.2, 0.2);
            beta -= step;
        }
        let p_cmd = self.tip_centre(k, c, beta, self.squeeze);
        let (q, _, _) = self.pose_of(k, p_cmd, prev_q)?;
        // Signed feasibility margins, all ≤ 0 when feasible: each joint against its
        // range (rad), the tip against the annulus the links sweep (per link length).
        let mut cons = [0.0; 6];
        for (j, lim) in f.joints.iter().enumerate().take(2) {
            cons[2 * j] = q[j] - lim.max;
            cons[2 * j + 1] = lim.min - q[j];
        }
        let r = (p_cmd - f.base).norm();
        let (l1, l2) = (f.links[0], f.links[1]);
        cons[4] = (r - (l1 + l2)) / l1;
        cons[5] = ((l1 - l2).abs() - r) / l1;
        Some((beta, q, cons))
    }
}

/// Plan a program for `robot` from a demonstration.
pub fn plan(demo: &Demonstration, robot: &RobotModel, opts: &PlanOptions) -> Result<Plan, PlanError> {
    let n = demo.t.len();
    if n == 0 || demo.poses.len() != n || demo.contacts.len() != n {
        return Err(PlanError::Empty);
    }
    if robot.fingers.len() != 2 {
        return Err(PlanError::FingerCount(robot.name.clone(), robot.fingers.len()));
    }
    if !(demo.radius.is_finite() && demo.radius > 0.0) {
        return Err(PlanError::Radius(demo.radius));
    }
    for (i, (t, p)) in demo.t.iter().zip(&demo.poses).enumerate() {
        let v = p.translation.vector;
        if !t.is_finite() || !v.iter().all(|x| x.is_finite()) || !p.rotation.coords.iter().all(|x| x.is_finite()) {
            return Err(PlanError::NotFinite(i));
        }
    }
    let c0 = demo.contacts[0];
    if !c0[0] || !c0[1..].iter().any(|c| *c) {
        return Err(PlanError::NoGrasp);
    }
    if robot.fingers.iter().any(|f| f.dof() != 2) {
        // The three-joint explorer needs the fixed-contact mode; not in this first planner.
        return Err(PlanError::FingerCount(
            format!("{} (two joints per finger expected)", robot.name),
            robot.fingers.len(),
        ));
    }

    // Step 2: the plane.
    let (mapping_axes, demo2, out_rms, off_rms) = project_to_plane(demo)?;
    let hand = Hand { fingers: [&robot.fingers[0], &robot.fingers[1]], radius: demo.radius, squeeze: opts.squeeze_mm };

    // Step 3: placement.
    let start = match opts.start {
        Some(s) => s,
        None => place(&hand, &demo2)?,
    };
    let demo_pose: Vec<Pose2> =
        demo2.iter().map(|p| Pose2 { x: start.x + p.x, y: start.y + p.y, theta: p.theta }).collect();

    // Initial contacts: the first finger on the object's −x side, the second on +x.
    let mut prev_q: [Vec<f64>; 2] = [hand.fingers[0].mid_range(), hand.fingers[1].mid_range()];
    let mut states = [
        ContactState { beta_obj0: std::f64::consts::PI, alpha0: 0.0, beta: std::f64::consts::PI },
        ContactState { beta_obj0: 0.0, alpha0: 0.0, beta: 0.0 },
    ];
    let c = Point2::new(start.x, start.y);
    for k in 0..2 {
        let p = hand.tip_centre(k, c, states[k].beta, hand.squeeze);
        let (q, m, _) = hand
            .pose_of(k, p, &prev_q[k])
            .ok_or_else(|| PlanError::NoPlacement("the start grasp is out of reach".into()))?;
        let phi = hand.fingers[k].base_angle + q[..m].iter().sum::<f64>();
        states[k].alpha0 = wrap(states[k].beta + std::f64::consts::PI - phi);
        prev_q[k] = q[..m].to_vec();
    }

    let w = opts.priority;
    let mut planned = Vec::with_capacity(n);
    let mut angles = Vec::with_capacity(n);
    let mut samples = Vec::with_capacity(n);
    let mut dev = Deviation::default();
    let mut last = demo_pose[0];
    for (i, want) in demo_pose.iter().enumerate() {
        let eval = |pose: Pose2, states: &[ContactState; 2], prev_q: &[Vec<f64>; 2]| {
            let mut cons = [0.0; CONS];
            let mut out = [(0.0, [0.0; 3]); 2];
            for k in 0..2 {
                let (b, q, c) = hand.roll(k, pose, &states[k], &prev_q[k])?;
                cons[6 * k..6 * k + 6].copy_from_slice(&c);
                out[k] = (b, q);
            }
            Some((cons, out))
        };
        let feasible =
            |pose: Pose2| matches!(eval(pose, &states, &prev_q), Some((c, _)) if c.iter().all(|v| *v <= -SAFE));
        let mut pose = *want;
        if !feasible(pose) {
            // `last` is feasible (it was planned so, and rolling is holonomic), so the
            // search only ever accepts feasible poses.
            pose = nearest_feasible(*want, last, &w, demo.radius, &|p| eval(p, &states, &prev_q).map(|(c, _)| c));
        }
        let (_, sol) = eval(pose, &states, &prev_q).expect("a feasible pose evaluates");
        let mut q = Vec::with_capacity(4);
        for k in 0..2 {
            states[k].beta = sol[k].0;
            let m = hand.fingers[k].dof();
            prev_q[k] = sol[k].1[..m].to_vec();
            q.extend_from_slice(&sol[k].1[..m]);
        }
        let (dx, dy, dr) = (pose.x - want.x, pose.y - want.y, wrap(pose.theta - want.theta));
        if dx.abs() > 1e-6 || dy.abs() > 1e-6 || dr.abs() > 1e-8 {
            dev.frames_deviating += 1;
            dev.first_deviation_t.get_or_insert(demo.t[i]);
        }
        dev.rms_x_mm += dx * dx;
        dev.rms_y_mm += dy * dy;
        dev.rms_rot_rad += dr * dr;
        dev.max_x_mm = dev.max_x_mm.max(dx.abs());
        dev.max_y_mm = dev.max_y_mm.max(dy.abs());
        dev.max_rot_rad = dev.max_rot_rad.max(dr.abs());
        planned.push(pose);
        angles.push([states[0].beta, states[1].beta]);
        samples.push(Sample { t: demo.t[i] - demo.t[0], q });
        last = pose;
    }
    let nf = n as f64;
    dev.rms_x_mm = (dev.rms_x_mm / nf).sqrt();
    dev.rms_y_mm = (dev.rms_y_mm / nf).sqrt();
    dev.rms_rot_rad = (dev.rms_rot_rad / nf).sqrt();

    let events = grasp_events(demo, robot);
    let program = Program {
        format: PROGRAM_FORMAT.into(),
        robot: robot.name.clone(),
        joints: robot.joint_names(),
        samples,
        events,
        squeeze_mm: opts.squeeze_mm,
        object: Some(crate::program::ProgramObject {
            radius: demo.radius,
            planned: planned.iter().map(|p| [p.x, p.y, p.theta]).collect(),
            demonstrated: demo_pose.iter().map(|p| [p.x, p.y, p.theta]).collect(),
        }),
    };
    let mapping = PlaneMapping {
        normal: mapping_axes.0,
        e1: mapping_axes.1,
        e2: mapping_axes.2,
        start,
        out_of_plane_rms_mm: out_rms,
        off_axis_rotation_rms_rad: off_rms,
    };
    Ok(Plan { program, mapping, demo: demo_pose, planned, contact_angles: angles, deviation: dev })
}

/// Grasp at the start; a robot finger releases when every human digit mapped to it has
/// let go, and grasps again when one of them returns.
fn grasp_events(demo: &Demonstration, robot: &RobotModel) -> Vec<Event> {
    let names = [robot.fingers[0].name.clone(), robot.fingers[1].name.clone()];
    let held = |c: &[bool; 5]| [c[0], c[1..].iter().any(|x| *x)];
    let mut events = Vec::new();
    let mut prev = [false; 2];
    for (i, c) in demo.contacts.iter().enumerate() {
        let h = held(c);
        for k in 0..2 {
            if h[k] != prev[k] {
                let kind = if h[k] { EventKind::Grasp } else { EventKind::Release };
                events.push(Event { t: demo.t[i] - demo.t[0], kind, finger: names[k].clone() });
            }
        }
        prev = h;
    }
    events
}

type Axes = (Vector3<f64>, Vector3<f64>, Vector3<f64>);

/// The most sweeps the (iterative) symmetric eigen solver may take on a 3 × 3 matrix.
const EIGEN_ITERATIONS: usize = 1000;

/// Step 2 of the module docs: the plane, the demonstration in it (relative to its start),
/// and the RMS of what the plane drops.
fn project_to_plane(demo: &Demonstration) -> Result<(Axes, Vec<Pose2>, f64, f64), PlanError> {
    let p0 = demo.poses[0];
    let r0 = p0.rotation;
    // Dominant rotation axis: principal direction of the rotation vectors of the motion.
    let mut cov = Matrix3::zeros();
    for p in &demo.poses {
        let w = (p.rotation * r0.inverse()).scaled_axis();
        cov += w * w.transpose();
    }
    let normal = if cov.trace() > 1e-10 {
        let eig = SymmetricEigen::try_new(cov, f64::EPSILON, EIGEN_ITERATIONS).ok_or(PlanError::Degenerate)?;
        let (imax, _) =
            eig.eigenvalues.iter().enumerate().fold((0, f64::MIN), |a, (i, v)| if *v > a.1 { (i, *v) } else { a });
        eig.eigenvectors.column(imax).into_owned()
    } else {
        // No rotation: the plane of the translation (smallest spread is the normal), or
        // the palm normal when nothing moves.
        let mean = demo.poses.iter().map(|p| p.translation.vector).sum::<Vector3<f64>>() / demo.poses.len() as f64;
        let mut c = Matrix3::zeros();
        for p in &demo.poses {
            let d = p.translation.vector - mean;
            c += d * d.transpose();
        }
        if c.trace() > 1e-10 {
            let eig = SymmetricEigen::try_new(c, f64::EPSILON, EIGEN_ITERATIONS).ok_or(PlanError::Degenerate)?;
            let (imin, _) =
                eig.eigenvalues.iter().enumerate().fold((0, f64::MAX), |a, (i, v)| if *v < a.1 { (i, *v) } else { a });
            eig.eigenvectors.column(imin).into_owned()
        } else {
            Vector3::y()
        }
    };
    let mut g = demo.grasp_axis - normal * demo.grasp_axis.dot(&normal);
    if g.norm() < 1e-9 {
        // The grasp axis along the normal: any in-plane direction will do.
        g = normal.cross(&Vector3::x());
        if g.norm() < 1e-9 {
            g = normal.cross(&Vector3::z());
        }
    }
    let e1 = g.normalize();
    let e2 = normal.cross(&e1);
    let mut out2 = 0.0;
    let mut off2 = 0.0;
    let poses = demo
        .poses
        .iter()
        .map(|p| {
            let d = p.translation.vector - p0.translation.vector;
            let dr: UnitQuaternion<f64> = p.rotation * r0.inverse();
            let a = dr * e1;
            let theta = (a.dot(&e2)).atan2(a.dot(&e1));
            out2 += d.dot(&normal).powi(2);
            off2 += (dr * normal).angle(&normal).powi(2);
            Pose2 { x: d.dot(&e1), y: d.dot(&e2), theta }
        })
        .collect();
    let nf = demo.poses.len() as f64;
    Ok(((normal, e1, e2), poses, (out2 / nf).sqrt(), (off2 / nf).sqrt()))
}

/// Step 3: the start that keeps the (translated) demonstration farthest inside the
/// joint ranges, with contacts held at their start angles (the rolling correction is
/// small next to the workspace).
fn place(hand: &Hand, demo: &[Pose2]) -> Result<Point2<f64>, PlanError> {
    let f = hand.fingers;
    let centre = Point2::from((f[0].base.coords + f[1].base.coords) * 0.5);
    let reach = f[0].links.iter().sum::<f64>().max(f[1].links.iter().sum());
    let stride = (demo.len() / 60).max(1);
    let margin_of = |k: usize, q: &[f64]| -> f64 {
        hand.fingers[k].joints.iter().zip(q).map(|(j, v)| (v - j.min).min(j.max - v)).fold(f64::INFINITY, f64::min)
    };
    // The start itself must be feasible, even where the motion later is not.
    let first_ok = |s: Point2<f64>| {
        let c = Point2::new(s.x + demo[0].x, s.y + demo[0].y);
        (0..2).all(|k| {
            let beta = if k == 0 { std::f64::consts::PI } else { 0.0 };
            let tip = hand.tip_centre(k, c, beta, hand.squeeze);
            let prev = hand.fingers[k].mid_range();
            matches!(hand.pose_of(k, tip, &prev), Some((q, m, e)) if e == 0.0 && margin_of(k, &q[..m]) >= 0.0)
        })
    };
    let mut best: Option<(f64, Point2<f64>)> = None;
    let steps = 40;
    for iy in 0..=steps {
        for ix in 0..=steps {
            let s = Point2::new(
                centre.x + reach * (ix as f64 / steps as f64 - 0.5),
                centre.y + reach * (iy as f64 / steps as f64) * 1.2 - 0.1 * reach,
            );
            let mut worst = f64::INFINITY;
            let mut prev = [f[0].mid_range(), f[1].mid_range()];
            for p in demo.iter().step_by(stride) {
                let c = Point2::new(s.x + p.x, s.y + p.y);
                for k in 0..2 {
                    let beta = if k == 0 { std::f64::consts::PI } else { 0.0 };
                    let tip = hand.tip_centre(k, c, beta, hand.squeeze);
                    match hand.pose_of(k, tip, &prev[k]) {
                        Some((q, m, 0.0)) => {
                            worst = worst.min(margin_of(k, &q[..m]));
                            prev[k] = q[..m].to_vec();
                        }
                        Some((q, m, _)) => {
                            // Reach excess shows as a negative margin through the ranges
                            // only when it is a joint range; count reach as infeasible.
                            worst = worst.min(margin_of(k, &q[..m]).min(-1.0));
                            prev[k] = q[..m].to_vec();
                        }
                        None => worst = f64::NEG_INFINITY,
                    }
                }
                if worst == f64::NEG_INFINITY {
                    break;
                }
            }
            if worst > f64::NEG_INFINITY && first_ok(s) && best.map(|(b, _)| worst > b).unwrap_or(true) {
                best = Some((worst, s));
            }
        }
    }
    match best {
        Some((_, s)) => Ok(s),
        _ => Err(PlanError::NoPlacement(format!("no start within {reach:.0} mm of the fingers holds the object"))),
    }
}

/// Number of feasibility margins: per finger, two per joint and two for the reach.
const CONS: usize = 12;

/// How far inside every margin a pose must be to count as feasible (rad): the rolling
/// solve converges to ~1e-10, so a pose re-evaluated later must not cross a limit.
const SAFE: f64 = 1e-6;

/// Step 5: the feasible pose nearest `want` under the priority weights, by sequential
/// quadratic programming from `last` (feasible): each step minimises the weighted
/// distance subject to the margins linearised by finite differences (the QP solved by
/// enumerating active sets of up to three margins, as there are three unknowns), then
/// backtracks until the true margins hold.
fn nearest_feasible(
    want: Pose2,
    last: Pose2,
    w: &Priority,
    radius: f64,
    cons: &dyn Fn(Pose2) -> Option<[f64; CONS]>,
) -> Pose2 {
    let wd = Vector3::new(w.x.max(0.0), w.y.max(0.0), w.rot.max(0.0) * radius * radius).map(|v| v + 1e-9);
    let objective = |p: Pose2| {
        wd[0] * (p.x - want.x).powi(2) + wd[1] * (p.y - want.y).powi(2) + wd[2] * wrap(p.theta - want.theta).powi(2)
    };
    let shift = |p: Pose2, d: &Vector3<f64>| Pose2 { x: p.x + d[0], y: p.y + d[1], theta: p.theta + d[2] };
    let ok = |p: Pose2| matches!(cons(p), Some(c) if c.iter().all(|v| *v <= -SAFE));
    // The feasible set is not convex: start from `last` and from the farthest feasible
    // points toward `want` along the straight line, in rotation alone and in translation
    // alone; keep the best local optimum.
    let toward = |to: Pose2| {
        let lerp = |t: f64| Pose2 {
            x: last.x + t * (to.x - last.x),
            y: last.y + t * (to.y - last.y),
            theta: last.theta + t * wrap(to.theta - last.theta),
        };
        let (mut lo, mut hi) = (0.0, 1.0);
        if ok(lerp(1.0)) {
            return lerp(1.0);
        }
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if ok(lerp(mid)) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lerp(lo)
    };
    let starts = [
        last,
        toward(want),
        toward(Pose2 { theta: want.theta, ..last }),
        toward(Pose2 { x: want.x, y: want.y, theta: last.theta }),
    ];
    let mut best_x = last;
    for s0 in starts {
        let x = sqp_from(s0, &wd, &objective, &shift, &ok, cons, want);
        if objective(x) < objective(best_x) {
            best_x = x;
        }
    }
    best_x
}

fn sqp_from(
    start: Pose2,
    wd: &Vector3<f64>,
    objective: &dyn Fn(Pose2) -> f64,
    shift: &dyn Fn(Pose2, &Vector3<f64>) -> Pose2,
    ok: &dyn Fn(Pose2) -> bool,
    cons: &dyn Fn(Pose2) -> Option<[f64; CONS]>,
    want: Pose2,
) -> Pose2 {
    use nalgebra::{DMatrix, DVector};
    let mut x = start;
    for _ in 0..30 {
        let Some(g) = cons(x) else { break };
        let h = [1e-5, 1e-5, 1e-7];
        let mut a = [[0.0; 3]; CONS];
        for k in 0..3 {
            let mut e = Vector3::zeros();
            e[k] = h[k];
            let (Some(gp), Some(gm)) = (cons(shift(x, &e)), cons(shift(x, &(-e)))) else { return x };
            for j in 0..CONS {
                a[j][k] = (gp[j] - gm[j]) / (2.0 * h[k]);
            }
        }
        let c = Vector3::new(wd[0] * (x.x - want.x), wd[1] * (x.y - want.y), wd[2] * wrap(x.theta - want.theta));
        // Candidates: margins within reach of this step.
        let near: Vec<usize> = (0..CONS).filter(|j| g[*j] > -0.2).collect();
        let mut best: Option<(f64, Vector3<f64>)> = None;
        let mut subset = Vec::with_capacity(3);
        let mut try_subset = |set: &[usize]| {
            let m = set.len();
            let mut kkt = DMatrix::<f64>::zeros(3 + m, 3 + m);
            let mut rhs = DVector::<f64>::zeros(3 + m);
            for i in 0..3 {
                kkt[(i, i)] = wd[i];
                rhs[i] = -c[i];
            }
            for (r, &j) in set.iter().enumerate() {
                for k in 0..3 {
                    kkt[(3 + r, k)] = a[j][k];
                    kkt[(k, 3 + r)] = a[j][k];
                }
                rhs[3 + r] = -g[j] - SAFE;
            }
            let Some(sol) = kkt.lu().solve(&rhs) else { return };
            let d = Vector3::new(sol[0], sol[1], sol[2]);
            if (0..m).any(|r| sol[3 + r] < -1e-12) {
                return; // a multiplier of the wrong sign: not this active set
            }
            let lin_ok = (0..CONS)
                .all(|j| g[j] + a[j][0] * d[0] + a[j][1] * d[1] + a[j][2] * d[2] <= 1e-9 || !near.contains(&j));
            if !lin_ok {
                return;
            }
            let val = 0.5 * (d[0] * d[0] * wd[0] + d[1] * d[1] * wd[1] + d[2] * d[2] * wd[2]) + c.dot(&d);
            if best.map(|(b, _)| val < b).unwrap_or(true) {
                best = Some((val, d));
            }
        };
        try_subset(&subset);
        for i in 0..near.len() {
            subset.clear();
            subset.push(near[i]);
            try_subset(&subset);
            for j in i + 1..near.len() {
                subset.truncate(1);
                subset.push(near[j]);
                try_subset(&subset);
                for k in j + 1..near.len() {
                    subset.truncate(2);
                    subset.push(near[k]);
                    try_subset(&subset);
                }
            }
        }
        let Some((_, d)) = best else { break };
        if d.norm() < 1e-9 {
            break;
        }
        // Backtrack to a feasible point that is no worse.
        let f0 = objective(x);
        let mut t = 1.0;
        let mut moved = false;
        for _ in 0..30 {
            let cand = shift(x, &(d * t));
            if ok(cand) && objective(cand) <= f0 {
                x = cand;
                moved = true;
                break;
            }
            t *= 0.5;
        }
        if !moved {
            break;
        }
    }
    x
}
