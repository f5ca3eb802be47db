//! The force-based dynamic virtual object on a real physics engine (rapier3d-f64),
//! behind the `rapier` feature: the comparison of [`dynamic`](crate::dynamic) without
//! its hand-written springs.
//!
//! The object is a dynamic rigid body with the scene's shape (sphere, cylinder, rounded
//! box; an ellipsoid as the convex hull of 314 of its surface points), the mass `mass_kg`
//! and the inertia of [`dynamic::inertia`](crate::dynamic::inertia) (a solid of uniform
//! density). Each taking-part finger is a position-based kinematic ball of the
//! fingertip radius whose centre is driven to its commanded tip, linearly over the
//! record's substeps from the previous command. Contact, penetration recovery and
//! Coulomb friction (the scene's coefficient) are rapier's: this is the force-based
//! grasp of Sec. 6.3.1 with the engine's contact model in place of the tracker's
//! virtual springs, so a commanded tip inside the object is a rigid finger inside a
//! rigid object that the solver pushes apart.
//!
//! Units are the tracker's (mm, kg, s: the engine's forces are in mN, reported in N);
//! no gravity by default, as in the quasi-static solve and [`dynamic`](crate::dynamic).
//! Rapier's tolerances scale with its `length_unit`, which its documentation sets to
//! the typical object size: here the
//! object's diameter (2 × bounding radius) unless [`RapierParams::length_unit_mm`] says
//! otherwise; for the 50 mm sphere that is 0.25 mm allowed penetration, 150 mm/s largest
//! penetration-recovery speed and 20 m/s largest speed.
//!
//! [`follow`] runs a glove recording through the quasi-static tracker and feeds the
//! tracker's commanded hand (filtered, offsets compensated) to the rapier object, so both
//! see exactly the same fingertip commands; `tests/dynamic_rapier.rs` measures the
//! comparison, tabulated in `docs/dynamic.md`.

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::dynamics::{
    CoefficientCombineRule, GenericJointBuilder, IntegrationParameters, JointAxesMask, JointAxis, MassProperties,
    MotorModel, RigidBodyBuilder, RigidBodyHandle,
};
use rapier3d_f64::geometry::{ColliderBuilder, ColliderHandle, Group, InteractionGroups, InteractionTestMode};
use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::pipeline::PhysicsWorld;
use waldo_hand::GloveRow;
use waldo_scene::{Scene, Shape, Surface};

use crate::dynamic::inertia;
use crate::model::TrackModel;
use crate::run::{track_rows_with, RunError, TrackRun, NOMINAL_DT};

/// A fingertip ball this near the surface (beyond r) still counts as touching (mm).
pub const TOUCH_MM: f64 = 0.1;

/// Parameters of the rapier object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RapierParams {
    /// Object mass (kg).
    pub mass_kg: f64,
    /// Physics steps per glove record (each one rapier `step`).
    pub substeps: usize,
    /// Solver iterations per physics step (rapier's default 4).
    pub solver_iterations: usize,
    /// Coulomb friction between fingertips and object; `None`: the scene's.
    pub friction: Option<f64>,
    /// Gravity (mm/s²) in the base frame.
    pub gravity: Vector3<f64>,
    /// Rapier's `length_unit` (mm); `None`: the object's diameter.
    pub length_unit_mm: Option<f64>,
    /// Compliant fingertips: `None`, each fingertip ball is kinematic and goes exactly
    /// where it is commanded (a rigid finger); `Some`, each is a dynamic ball held to its
    /// commanded point by a spring ([`SprungTips`]), as a robot's fingertip pad or its
    /// impedance control holds it; a ball commanded into the object starts touching its
    /// surface.
    pub sprung: Option<SprungTips>,
}

/// A fingertip ball on a spring: a dynamic ball of `mass_kg` whose centre a joint's
/// linear motors (force-based, stiffness `stiffness_n_per_mm`, critically damped) pull
/// to a kinematic anchor at the commanded point; its orientation locked to the anchor's,
/// which the caller sets (a rigid fingertip's link), so that it rolls with its finger
/// and slides on the object rather than spinning freely. The balls touch the object
/// only, not one another.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SprungTips {
    pub stiffness_n_per_mm: f64,
    pub mass_kg: f64,
}

impl Default for RapierParams {
    /// 50 g, 10 physics steps per record (1 ms at the glove's 100 Hz), rapier's 4 solver
    /// iterations, the scene's friction, no gravity.
    fn default() -> Self {
        RapierParams {
            mass_kg: 0.05,
            substeps: 10,
            solver_iterations: 4,
            friction: None,
            gravity: Vector3::zeros(),
            length_unit_mm: None,
            sprung: None,
        }
    }
}

/// A shape rapier could not be given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RapierError {
    #[error("rapier could not build a convex hull for the {0}")]
    Shape(&'static str),
    #[error("the object's mass must be positive and finite, not {0} kg")]
    Mass(f64),
}

/// The rapier world of one grasp: the object and the kinematic fingertips.
pub struct RapierGrasp {
    world: PhysicsWorld,
    object: RigidBodyHandle,
    object_collider: ColliderHandle,
    tips: [Option<(RigidBodyHandle, ColliderHandle)>; 5],
    /// The kinematic anchors of sprung tips.
    anchors: [Option<RigidBodyHandle>; 5],
    last: [Point3<f64>; 5],
    last_rot: [UnitQuaternion<f64>; 5],
    /// Whether the fingertips have been turned to a first orientation ([`Self::orient`]).
    oriented: bool,
    substeps: usize,
    quarantined: bool,
    shape: Shape,
    radius: f64,
}

fn vec_in(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

fn vec_out(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

fn pose_in(p: &Isometry3<f64>) -> Pose {
    let q = p.rotation.quaternion();
    Pose::from_parts(vec_in(&p.translation.vector), Rotation::from_xyzw(q.i, q.j, q.k, q.w).normalize())
}

fn pose_out(p: &Pose) -> Isometry3<f64> {
    let q = p.rotation;
    let rot = UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z));
    Isometry3::from_parts(Translation3::from(vec_out(p.translation)), rot)
}

/// The scene's shape as a rapier collider (object frame).
fn object_collider(shape: &Shape) -> Result<ColliderBuilder, RapierError> {
    Ok(match shape {
        Shape::Sphere(s) => ColliderBuilder::ball(s.radius),
        // waldo's cylinder runs along z, rapier's along y.
        Shape::Cylinder(c) => ColliderBuilder::cylinder(c.half_length, c.radius)
            .position(Pose::from_parts(Vector::ZERO, Rotation::from_rotation_x(std::f64::consts::FRAC_PI_2))),
        Shape::Box(b) => {
            let r = b.corner_radius;
            let [x, y, z] = b.half_extents.map(|h| (h - r).max(0.0));
            if r > 0.0 {
                ColliderBuilder::round_cuboid(x, y, z, r)
            } else {
                ColliderBuilder::cuboid(x, y, z)
            }
        }
        Shape::Ellipsoid(e) => {
            let [a, b, c] = e.radii;
            let mut pts = vec![Vector::new(0.0, 0.0, c), Vector::new(0.0, 0.0, -c)];
            for i in 1..13 {
                let th = std::f64::consts::PI * i as f64 / 13.0;
                for j in 0..26 {
                    let ph = std::f64::consts::TAU * j as f64 / 26.0;
                    pts.push(Vector::new(a * th.sin() * ph.cos(), b * th.sin() * ph.sin(), c * th.cos()));
                }
            }
            ColliderBuilder::convex_hull(&pts).ok_or(RapierError::Shape("ellipsoid"))?
        }
    })
}

impl RapierGrasp {
    /// The object at rest at `pose`, a kinematic fingertip ball for each of `fingers` at
    /// its commanded tip.
    pub fn new(
        scene: &Scene,
        params: &RapierParams,
        pose: Isometry3<f64>,
        commanded: &[Point3<f64>; 5],
        fingers: &[bool; 5],
    ) -> Result<Self, RapierError> {
        Self::new_at(scene, params, pose, commanded, None, fingers)
    }

    /// [`new`](Self::new) with sprung balls starting at `balls` (base frame) rather than
    /// where [`RapierParams::sprung`] puts them: where a plan has its fingertips touch.
    pub fn new_at(
        scene: &Scene,
        params: &RapierParams,
        pose: Isometry3<f64>,
        commanded: &[Point3<f64>; 5],
        balls: Option<&[Point3<f64>; 5]>,
        fingers: &[bool; 5],
    ) -> Result<Self, RapierError> {
        if !(params.mass_kg > 0.0 && params.mass_kg.is_finite()) {
            return Err(RapierError::Mass(params.mass_kg));
        }
        let mut world = PhysicsWorld::new();
        world.gravity = vec_in(&params.gravity);
        let lu = params.length_unit_mm.unwrap_or(2.0 * scene.object.bounding_radius());
        world.integration_parameters = IntegrationParameters {
            length_unit: lu,
            num_solver_iterations: params.solver_iterations.max(1),
            ..IntegrationParameters::default()
        };
        let mu = params.friction.unwrap_or(scene.friction);
        let i = inertia(&scene.object, params.mass_kg);
        let body = RigidBodyBuilder::dynamic()
            .pose(pose_in(&pose))
            .additional_mass_properties(MassProperties::new(Vector::ZERO, params.mass_kg, vec_in(&i)))
            .can_sleep(false);
        let collider = object_collider(&scene.object)?
            .density(0.0)
            .friction(mu)
            .friction_combine_rule(CoefficientCombineRule::Average)
            .restitution(0.0);
        let (object, object_collider) = world.insert(body, collider);
        let mut tips = [None; 5];
        let mut anchors = [None; 5];
        // The balls touch the object only.
        let groups = InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And);
        for f in 0..5 {
            if !fingers[f] {
                continue;
            }
            let ball =
                ColliderBuilder::ball(scene.fingertip_radius).friction(mu).restitution(0.0).collision_groups(groups);
            let at = vec_in(&commanded[f].coords);
            match params.sprung {
                None => {
                    let body = RigidBodyBuilder::kinematic_position_based().translation(at);
                    tips[f] = Some(world.insert(body, ball));
                }
                Some(sp) => {
                    let anchor = world.insert_body(RigidBodyBuilder::kinematic_position_based().translation(at));
                    let m = sp.mass_kg.max(1e-6);
                    // A ball commanded into the object starts on its surface, its spring
                    // loaded.
                    let on = scene.object.closest_posed(&pose, &commanded[f]);
                    let start = match balls {
                        Some(b) => b[f],
                        None if on.distance < scene.fingertip_radius => on.point + on.normal * scene.fingertip_radius,
                        None => commanded[f],
                    };
                    let body = RigidBodyBuilder::dynamic()
                        .translation(vec_in(&start.coords))
                        .additional_mass_properties(MassProperties::new(
                            Vector::ZERO,
                            m,
                            Vector::splat(0.4 * m * scene.fingertip_radius.powi(2)),
                        ))
                        .can_sleep(false);
                    let handles = world.insert(body, ball.density(0.0));
                    // N/mm → kg/s² in mm, kg, s; critical damping 2√(k m).
                    let k = sp.stiffness_n_per_mm * 1000.0;
                    let c = 2.0 * (k * m).sqrt();
                    let mut joint = GenericJointBuilder::new(JointAxesMask::ANG_AXES);
                    for axis in [JointAxis::LinX, JointAxis::LinY, JointAxis::LinZ] {
                        joint = joint.motor_model(axis, MotorModel::ForceBased).motor_position(axis, 0.0, k, c);
                    }
                    world.insert_impulse_joint(anchor, handles.0, joint.build());
                    tips[f] = Some(handles);
                    anchors[f] = Some(anchor);
                }
            }
        }
        Ok(RapierGrasp {
            world,
            object,
            object_collider,
            tips,
            anchors,
            last: *commanded,
            last_rot: [UnitQuaternion::identity(); 5],
            oriented: false,
            substeps: params.substeps.max(1),
            quarantined: false,
            shape: scene.object,
            radius: scene.fingertip_radius,
        })
    }

    /// One glove record's worth of time `dt` (s): the fingertips move linearly from the
    /// last command to `commanded` over the substeps.
    pub fn step(&mut self, commanded: &[Point3<f64>; 5], dt: f64) {
        let rot = self.last_rot;
        self.step_oriented(commanded, &rot, dt);
    }

    /// [`step`](Self::step) with the fingertips' orientations too (base frame; they
    /// matter for sprung tips, whose balls turn with their anchors), each turned from the
    /// last over the substeps. The first call, unless [`orient`](Self::orient) came
    /// before, takes `rotations` as where the fingertips start.
    pub fn step_oriented(&mut self, commanded: &[Point3<f64>; 5], rotations: &[UnitQuaternion<f64>; 5], dt: f64) {
        if !self.oriented {
            self.orient(rotations);
        }
        let n = self.substeps;
        self.world.integration_parameters.dt = dt / n as f64;
        for j in 1..=n {
            let s = j as f64 / n as f64;
            for f in 0..5 {
                let p = self.last[f] + (commanded[f] - self.last[f]) * s;
                let r = self.last_rot[f].slerp(&rotations[f], s);
                let driven = self.anchors[f].or(self.tips[f].map(|t| t.0));
                if let Some(h) = driven {
                    let mut pose = pose_in(&Isometry3::from_parts(Translation3::from(p.coords), r));
                    if self.anchors[f].is_none() {
                        // A kinematic ball keeps its own orientation (a sphere's does not matter).
                        pose.rotation = *self.world.bodies[h].rotation();
                    }
                    self.world.bodies[h].set_next_kinematic_position(pose);
                }
            }
            self.world.step();
            self.quarantined |= !self.world.quarantine().is_empty();
        }
        self.last = *commanded;
        self.last_rot = *rotations;
    }

    /// Turn the fingertips to `rotations` (base frame) at once: sprung balls then start
    /// turned with their anchors rather than turning from the identity in a step.
    pub fn orient(&mut self, rotations: &[UnitQuaternion<f64>; 5]) {
        for f in 0..5 {
            let q = rotations[f].quaternion();
            let r = Rotation::from_xyzw(q.i, q.j, q.k, q.w).normalize();
            for h in [self.anchors[f], self.anchors[f].and(self.tips[f].map(|t| t.0))].into_iter().flatten() {
                let b = &mut self.world.bodies[h];
                let mut p = *b.position();
                p.rotation = r;
                b.set_position(p, true);
            }
        }
        self.last_rot = *rotations;
        self.oriented = true;
    }

    /// Per finger touching the object (`touching`, as [`contacts`](Self::contacts) gives
    /// it), the speed (mm/s) at which the ball's surface slides over the object's at their
    /// contact point: the tangential part of the difference of the two bodies'
    /// velocities there.
    pub fn slip_speeds(&self, touching: &[bool; 5]) -> [Option<f64>; 5] {
        let pose = self.pose();
        let object = &self.world.bodies[self.object];
        let mut out = [None; 5];
        for f in 0..5 {
            let Some((h, _)) = self.tips[f] else { continue };
            if !touching[f] {
                continue;
            }
            let ball = &self.world.bodies[h];
            let centre = Point3::from(vec_out(ball.translation()));
            let sp = self.shape.closest_posed(&pose, &centre);
            let c = sp.point;
            let v = vec_out(ball.velocity_at_point(vec_in(&c.coords)))
                - vec_out(object.velocity_at_point(vec_in(&c.coords)));
            out[f] = Some((v - sp.normal * v.dot(&sp.normal)).norm());
        }
        out
    }

    /// The object's pose (object frame → base frame).
    pub fn pose(&self) -> Isometry3<f64> {
        pose_out(self.world.bodies[self.object].position())
    }

    /// Whether rapier has disabled a body whose state went non-finite (NaN or infinite):
    /// the object is then frozen at its last finite pose.
    pub fn quarantined(&self) -> bool {
        self.quarantined || !self.world.bodies[self.object].is_enabled()
    }

    /// The object's linear (mm/s) and angular (rad/s) velocity, base frame.
    pub fn velocity(&self) -> (Vector3<f64>, Vector3<f64>) {
        let b = &self.world.bodies[self.object];
        (vec_out(b.linvel()), vec_out(b.angvel()))
    }

    /// Per finger, whether its ball touches the object: its centre within r + 0.1 mm of
    /// the scene's surface at the object's pose. (Geometric rather than rapier's "active"
    /// contacts, which include speculative ones up to its prediction distance.)
    pub fn contacts(&self) -> [bool; 5] {
        let pose = self.pose();
        self.tips.map(|t| {
            t.is_some_and(|(h, _)| {
                let c = Point3::from(vec_out(self.world.bodies[h].translation()));
                self.shape.sdf_posed(&pose, &c) <= self.radius + TOUCH_MM
            })
        })
    }

    /// Per finger, the magnitude of the contact force of the last physics step (N).
    pub fn contact_forces(&self) -> [f64; 5] {
        let h = self.world.integration_parameters.dt;
        self.tips.map(|t| {
            t.and_then(|(_, c)| self.world.narrow_phase.contact_pair(c, self.object_collider))
                .map_or(0.0, |p| p.total_impulse_magnitude() / h * 1e-3) // kg·mm/s² = mN
        })
    }
}

/// A recording through the quasi-static tracker and the rapier object side by side.
#[derive(Debug, Clone)]
pub struct RapierRun {
    /// The quasi-static tracker's run.
    pub quasi_static: TrackRun,
    /// The rapier object's pose and contacts ([`RapierGrasp::contacts`]), one per record
    /// (the first: the scene's pose).
    pub poses: Vec<Isometry3<f64>>,
    pub contacts: Vec<[bool; 5]>,
    /// Rapier disabled the object after its state went non-finite.
    pub quarantined: bool,
}

/// Why [`follow`] stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FollowError {
    #[error(transparent)]
    Track(#[from] RunError),
    #[error(transparent)]
    Rapier(#[from] RapierError),
}

/// Track `rows` with the quasi-static tracker and drive the rapier object, starting at
/// the scene's pose, with the tracker's commanded fingertips of every record (the
/// fingers of `model.options.fingers`); time steps as in [`track_rows`](crate::run::track_rows).
pub fn follow(model: &TrackModel, rows: &[GloveRow], params: &RapierParams) -> Result<RapierRun, FollowError> {
    let mut grasp: Option<Result<RapierGrasp, RapierError>> = None;
    let (mut poses, mut contacts) = (Vec::with_capacity(rows.len()), Vec::with_capacity(rows.len()));
    let mut prev_t: Option<f64> = None;
    let quasi_static = track_rows_with(model, rows, &mut |k, state, _| {
        let t = rows[k].t.unwrap_or(k as f64 / 100.0);
        let dt = match prev_t {
            Some(p) if t - p > 0.0 && (t - p).is_finite() => t - p,
            _ => NOMINAL_DT,
        };
        prev_t = Some(t);
        match &mut grasp {
            None => {
                grasp = Some(RapierGrasp::new(
                    &model.scene,
                    params,
                    model.scene.pose,
                    &state.commanded,
                    &model.options.fingers,
                ))
            }
            Some(Ok(g)) => g.step(&state.commanded, dt),
            Some(Err(_)) => return,
        }
        if let Some(Ok(g)) = &grasp {
            poses.push(g.pose());
            contacts.push(g.contacts());
        }
    })?;
    match grasp {
        Some(Err(e)) => Err(e.into()),
        g => Ok(RapierRun { quasi_static, poses, contacts, quarantined: matches!(g, Some(Ok(g)) if g.quarantined()) }),
    }
}

/// How many taking-part commanded fingertips are within `2 r` of the object's surface at
/// `pose` (the tracker's release distance): fewer than two, and the object is out of
/// the grasp.
pub fn within_reach(scene: &Scene, pose: &Isometry3<f64>, commanded: &[Point3<f64>; 5], fingers: &[bool; 5]) -> usize {
    (0..5)
        .filter(|f| fingers[*f] && scene.object.sdf_posed(pose, &commanded[*f]) <= 2.0 * scene.fingertip_radius)
        .count()
}
